"""Comparison laws and python-control linearized baselines.

Every law here is a CasADi expression on the interfaces of :class:`symadapt.AdaptiveLaw`
(see :mod:`symadapt.baselines.base`), so it simulates through ``simulate`` /
``simulate_batch`` unchanged. Submodules: ``laws`` (RLS, gradient, fixed dead zone,
sigma-modification, projection), ``linearized`` (python-control designs, frozen-parameter
analysis; imported on first use).
"""

from __future__ import annotations

import importlib

from .base import EXPRESSION_KEYS, EstimatorLaw, MissingBoundError

_LAZY = {
    "RLS": "laws",
    "NormalizedGradient": "laws",
    "FixedDeadZone": "laws",
    "SigmaModification": "laws",
    "BoxProjection": "laws",
    "linearize": "linearized",
    "FixedGainController": "linearized",
    "Design": "linearized",
    "design_controller": "linearized",
    "frozen_pole": "linearized",
    "frozen_pole_grid": "linearized",
}

__all__ = ["EXPRESSION_KEYS", "EstimatorLaw", "MissingBoundError", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
