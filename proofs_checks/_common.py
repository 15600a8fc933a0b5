"""Shared helpers for the claim modules: gain facts, witness search, result assembly."""

from __future__ import annotations

import time
from fractions import Fraction
from typing import Callable

import numpy as np

from symadapt import AdaptiveLaw, SingularityAvoidingGain, Variant

from . import _smt
from .report import Expect, Method, Result, Verdict


def gain_range(law: AdaptiveLaw) -> tuple[float, float]:
    """(gamma_min, gamma_max) declared by the law's gain policy (25)."""
    g = law.gain
    return float(g.gamma_min), float(g.gamma_max)


def variant_name(law: AdaptiveLaw) -> str:
    return law.variant.value


def timed(fn: Callable[[], Result]) -> Result:
    t0 = time.perf_counter()
    r = fn()
    return _replace(r, seconds=time.perf_counter() - t0)


def _replace(r: Result, **kw) -> Result:
    from dataclasses import replace

    return replace(r, **kw)


def candidate_points(law: AdaptiveLaw):
    """Deterministic readable candidate points (estimate, chi, g, y) for counterexamples:
    simple estimates, regressors and bounds, the kind a reader can recompute by hand."""
    d = law.d
    for g in (2.0, 3.0, 0.0, 0.5, 1.0, 5.0):
        for u in (0.0, 0.5, 1.0):
            for y in (1.0, 2.0, 10.0):
                for b in (1.0, -1.0):
                    est = [0.0] * d + [b, 0.0, 0.0]
                    chi = [0.0] * d + [u]
                    yield est, chi, g, y


def fraction_dict(model: dict) -> dict:
    return {k: (float(v) if isinstance(v, Fraction) else v) for k, v in model.items()}


def as_float_list(xs) -> list[float]:
    return [float(x) for x in np.asarray(xs, float).ravel()]


def is_printed(law: AdaptiveLaw) -> bool:
    return law.variant is not Variant.CORRECTED


def default_gain_kind(law: AdaptiveLaw) -> str:
    return "singularity-avoiding" if isinstance(law.gain, SingularityAvoidingGain) else "fixed"


__all__ = [
    "Expect",
    "Method",
    "Result",
    "Verdict",
    "_smt",
    "gain_range",
    "variant_name",
    "timed",
    "candidate_points",
    "fraction_dict",
    "as_float_list",
    "is_printed",
]
