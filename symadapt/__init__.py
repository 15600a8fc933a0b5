"""symadapt: singularity-free adaptive control of nonlinear discrete-time LP plants.

The plant (3), the adaptive law (15)-(24) and the certainty-equivalence control (11) are
defined once as CasADi expressions; simulation, batch runs, checks, C code and
python-control systems are derived from them. docs/architecture.md maps the modules,
docs/conventions.md states the conventions outside code relies on.
"""

from .basis import Basis
from .controller import ClosedLoop, Controller
from .errors import (
    CompilerUnavailable,
    CompilerWarning,
    MissingBoundError,
    NonFiniteError,
    ParameterTypeError,
    ShapeError,
    SymadaptError,
    SymadaptWarning,
    ValidationError,
)
from .gain import FixedGain, GainPolicy, SingularityAvoidingGain
from .law import AdaptiveLaw, EstimatorLaw, LawStep, Variant
from .metrics import BatchMetrics
from .paper import PaperExample, paper_example, paper_scenario, paper_scenarios
from .plant import Plant
from .results import Backend, BatchResult, SimulationResult
from .signals import Scenario, ScenarioBatch
from .simulation import simulate, simulate_batch

__version__ = "0.1.0"

__all__ = [
    "AdaptiveLaw", "Backend", "Basis", "BatchMetrics", "BatchResult", "ClosedLoop", "CompilerUnavailable",
    "CompilerWarning", "Controller", "EstimatorLaw", "FixedGain", "GainPolicy", "LawStep", "MissingBoundError",
    "NonFiniteError",
    "PaperExample", "ParameterTypeError", "Plant", "Scenario", "ScenarioBatch", "ShapeError", "SimulationResult",
    "SingularityAvoidingGain", "SymadaptError", "SymadaptWarning", "ValidationError", "Variant", "paper_example",
    "paper_scenario", "paper_scenarios", "simulate", "simulate_batch",
]
