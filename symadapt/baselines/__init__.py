"""Comparison laws and python-control linearized baselines.

Every law here is an :class:`symadapt.law.EstimatorLaw` composed from the terms of
:mod:`symadapt.law.terms`, so it simulates through ``simulate`` / ``simulate_batch``
unchanged and generates to C like the paper's law. Modules: :mod:`~symadapt.baselines.laws`
(RLS, normalized gradient, fixed dead zone, sigma-modification, box projection) and
:mod:`~symadapt.baselines.linearized` (python-control designs on the linearized nominal
model, frozen-parameter analysis).
"""

from __future__ import annotations

from ..errors import MissingBoundError
from ..law.protocol import EXPRESSION_KEYS, EstimatorLaw
from .laws import RLS, BoxProjection, FixedDeadZone, NormalizedGradient, SigmaModification
from .linearized import (
    Design,
    FixedGainController,
    design_controller,
    frozen_pole,
    frozen_pole_grid,
    linearize,
    plot_frozen_poles,
)

__all__ = ["BoxProjection", "Design", "EXPRESSION_KEYS", "EstimatorLaw", "FixedDeadZone", "FixedGainController",
           "MissingBoundError", "NormalizedGradient", "RLS", "SigmaModification", "design_controller", "frozen_pole",
           "frozen_pole_grid", "linearize", "plot_frozen_poles"]
