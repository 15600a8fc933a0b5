"""symadapt: singularity-free adaptive control of nonlinear discrete-time LP plants.

The plant (3), the adaptive law (15)-(24) and the certainty-equivalence control (11) are
defined once as CasADi expressions; simulation, batch runs, checks, C code and
python-control systems are derived from them. docs/architecture.md maps the modules,
docs/conventions.md states the conventions outside code relies on.
"""

from ._version import __version__
from .basis import Basis
from .controller import ActuatorLimits, ClosedLoop, Controller
from .errors import (
    BuildError,
    CacheWarning,
    CompilerError,
    CompilerUnavailable,
    CompilerWarning,
    MissingBoundError,
    NonFiniteError,
    NumericalError,
    NumericalOverflowError,
    ParameterTypeError,
    ShapeError,
    SymadaptError,
    SymadaptWarning,
    ValidationError,
)
from .estimator import AdaptiveEstimator, EstimatorFault, EstimatorStep
from .gain import FixedGain, GainPolicy, SingularityAvoidingGain
from .growth import GrowthWarning
from .law import AdaptiveLaw, EstimatorLaw, LawStep, Variant
from .metrics import BatchMetrics
from .model import Model, load_model, loads_model
from .offline import EstimationResult, InitialEstimateWarning, InitialFit, estimate_offline, initial_from_data
from .online import AdaptiveController, ControllerBackend, ControllerFault
from .paper import PaperExample, paper_example, paper_scenario, paper_scenarios
from .plant import Plant
from .results import Backend, BatchResult, SimulationResult
from .signals import Scenario, ScenarioBatch
from .simulation import simulate, simulate_batch

__all__ = [
    "ActuatorLimits", "AdaptiveController", "AdaptiveEstimator", "AdaptiveLaw", "Backend", "Basis", "BatchMetrics",
    "BatchResult", "BuildError", "CacheWarning", "ClosedLoop", "CompilerError", "CompilerUnavailable",
    "CompilerWarning", "Controller", "ControllerBackend", "ControllerFault", "EstimationResult", "EstimatorFault",
    "EstimatorLaw", "EstimatorStep", "FixedGain", "GainPolicy", "GrowthWarning", "InitialEstimateWarning",
    "InitialFit", "LawStep", "MissingBoundError", "Model", "NonFiniteError", "NumericalError",
    "NumericalOverflowError", "PaperExample", "ParameterTypeError", "Plant", "Scenario", "ScenarioBatch",
    "ShapeError", "SimulationResult", "SingularityAvoidingGain", "SymadaptError", "SymadaptWarning",
    "ValidationError", "Variant", "estimate_offline", "initial_from_data", "load_model", "loads_model",
    "paper_example", "paper_scenario", "paper_scenarios", "simulate", "simulate_batch", "__version__",
]
