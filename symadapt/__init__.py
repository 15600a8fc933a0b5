"""symadapt: singularity-free adaptive control of nonlinear discrete-time LP plants.

The plant (3), the adaptive law (15)-(24) and the certainty-equivalence control (11) are
defined once as CasADi expressions; simulation, batch runs, checks, C code and
python-control systems are derived from them.
"""

from .basis import Basis
from .controller import ClosedLoop
from .errors import CompilerUnavailable, NonFiniteError, ParameterTypeError, ShapeError, SymadaptError, ValidationError
from .gain import FixedGain, SingularityAvoidingGain
from .law import AdaptiveLaw, LawStep, Variant
from .paper import PaperExample, paper_example, paper_scenario, paper_scenarios
from .plant import Plant
from .signals import Scenario, ScenarioBatch
from .simulate import Backend, BatchResult, SimulationResult, simulate, simulate_batch

__version__ = "0.1.0"

__all__ = [
    "AdaptiveLaw", "Backend", "Basis", "BatchResult", "ClosedLoop", "CompilerUnavailable",
    "FixedGain", "LawStep", "NonFiniteError", "PaperExample", "ParameterTypeError", "Plant",
    "Scenario", "ScenarioBatch", "ShapeError", "SimulationResult", "SingularityAvoidingGain", "SymadaptError",
    "ValidationError", "Variant", "paper_example", "paper_scenario", "paper_scenarios", "simulate",
    "simulate_batch",
]
