"""Estimator laws: the terms (16)-(24), the law protocol, and the paper's law.

- :mod:`symadapt.law.terms`: pure CasADi pieces, one per equation;
- :mod:`symadapt.law.protocol`: :class:`EstimatorLaw`, the protocol every law satisfies,
  and :class:`LawStep`, the result of every law's ``step``;
- :mod:`symadapt.law.adaptive`: :class:`AdaptiveLaw` (15)-(24) and its :class:`Variant`.
"""

from __future__ import annotations

from . import terms
from .adaptive import AdaptiveLaw, Variant
from .protocol import DIAGNOSTICS, EXPRESSION_KEYS, INITIAL_DIAGNOSTICS, INPUTS, EstimatorLaw, LawStep, with_gain

__all__ = ["AdaptiveLaw", "DIAGNOSTICS", "EXPRESSION_KEYS", "INITIAL_DIAGNOSTICS", "EstimatorLaw", "INPUTS", "LawStep",
           "Variant", "terms", "with_gain"]
