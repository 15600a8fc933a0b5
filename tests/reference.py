"""An independent, plain-Python reference of the corrected law, kept on purpose to cross-check
the CasADi definition in symadapt/law.py (it shares no code with it)."""

from __future__ import annotations

import math


def dead_zone(e: float, D0: float) -> float:
    """(15), corrected: |e| - D0 when |e| >= D0, else 0."""
    return abs(e) - D0 if abs(e) >= D0 else 0.0


def reference_step(estimate, chi, g, y, gamma):
    """One step of (16), (21), (15), (17), (20) with a given gamma (no policy)."""
    d = len(chi) - 1
    theta0 = estimate[: d + 1]
    D, eps = estimate[d + 1], estimate[d + 2]
    ebar = y - sum(a * b for a, b in zip(theta0, chi))
    D0 = eps + D * g
    f0 = dead_zone(ebar, D0)
    s = math.copysign(1.0, ebar) if ebar != 0 else 0.0
    w = [c * s for c in chi] + [g, 1.0]
    norm2 = 1.0 + sum(c * c for c in chi) + g * g
    new = [p + gamma * f0 / norm2 * wi for p, wi in zip(estimate, w)]
    return dict(estimate=new, ebar=ebar, D0=D0, f0=f0, w=w, norm2=norm2)
