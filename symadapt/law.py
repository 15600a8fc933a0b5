"""The adaptive law (15)-(24): an adjustable dead zone learning eps and D.

With estimate ``p = [theta_1..theta_d, b, D, eps]`` (19), regressor chi_{t-1} =
[phi(x_{t-1}), u_{t-1}] (18), known bound g_t and output y_t, one step is

    ebar_t = y_t - theta_{t-1}^T phi(x_{t-1}) - b_{t-1} u_{t-1}           (16)
    D0(t)  = eps_{t-1} + D_{t-1} g_t                                      (21)
    f0     = |ebar_t| - D0(t) if |ebar_t| >= D0(t), else 0                (15), corrected
    w_t    = [chi_{t-1} sign(ebar_t), g_t, 1]                             (17)
    p_t    = p_{t-1} + gamma_t f0 / ||w_t||^2 w_t                         (20), (22)-(24)

This is the law written once; every other form (numeric step, batch simulation, C, proof
objects, python-control systems) is derived from :meth:`AdaptiveLaw.expressions`.

The printed paper differs in two places, kept as selectable :class:`Variant` members:
(15) prints ``D0 - |e|`` (a non-positive value, so the update moves away from the
solution set of (14)), and (22)-(24) print the normalization ``1 + ||chi||^2 + g_t``
instead of ||w_t||^2 = 1 + ||chi||^2 + g_t^2. See docs/errata.md and proofs_checks.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import cached_property

import casadi as cs
import numpy as np

from . import _validate as v
from .errors import ParameterTypeError, ValidationError
from .gain import FixedGain, SingularityAvoidingGain

GainPolicy = FixedGain | SingularityAvoidingGain


class Variant(enum.Enum):
    """Which form of (15) and (22)-(24) the law uses."""

    CORRECTED = "corrected"
    """f0 = |ebar| - D0 and the normalization ||w||^2 = 1 + ||chi||^2 + g^2 (the default)."""
    PRINTED_DEAD_ZONE = "printed-dead-zone"
    """f0 = D0 - |ebar| as printed in (15); normalization corrected."""
    PRINTED_NORMALIZATION = "printed-normalization"
    """Normalization 1 + ||chi||^2 + g as printed in (22)-(24); dead zone corrected."""
    PRINTED = "printed"
    """Both printed forms."""

    @property
    def printed_dead_zone(self) -> bool:
        return self in (Variant.PRINTED_DEAD_ZONE, Variant.PRINTED)

    @property
    def printed_normalization(self) -> bool:
        return self in (Variant.PRINTED_NORMALIZATION, Variant.PRINTED)


@dataclass(frozen=True)
class LawStep:
    """One evaluated step of the law (numeric)."""

    estimate: np.ndarray
    """The new estimate [theta, b, D, eps] (19)."""
    gamma: float
    ebar: float
    f0: float
    D0: float
    active: bool
    """True when the estimate moved (f0 != 0), False inside the dead zone."""
    norm2: float
    """The normalization used, ||w_t||^2 (or the printed form for printed variants)."""

    @property
    def in_dead_zone(self) -> bool:
        return not self.active


_INPUTS = ("estimate", "chi", "g", "y")
_OUTPUTS = ("estimate_next", "gamma", "ebar", "f0", "D0", "active", "norm2")


class AdaptiveLaw:
    """The estimator (15)-(24) for a d-dimensional basis.

    Parameters
    ----------
    d : int
        Number of basis functions; the estimate has length d + 3.
    variant : Variant
        Corrected (default) or one of the printed forms.
    gain : FixedGain or SingularityAvoidingGain
        The gamma_t policy (25); default ``SingularityAvoidingGain()``.
    """

    def __init__(self, d: int, *, variant: Variant = Variant.CORRECTED, gain: GainPolicy | None = None):
        self.d = v.positive_int("d", d)
        self.variant = v.enum_member("variant", variant, Variant)
        if gain is None:
            gain = SingularityAvoidingGain()
        if not isinstance(gain, (FixedGain, SingularityAvoidingGain)):
            raise ParameterTypeError("gain", "a FixedGain or SingularityAvoidingGain", gain)
        self.gain = gain

    def __repr__(self):
        return f"AdaptiveLaw(d={self.d}, variant={self.variant}, gain={self.gain!r})"

    @property
    def n_estimate(self) -> int:
        return self.d + 3

    def expressions(self, estimate: cs.SX, chi: cs.SX, g: cs.SX, y: cs.SX) -> dict[str, cs.SX]:
        """The law as CasADi expressions of (estimate, chi, g, y); keys as in the Function."""
        d = self.d
        theta0 = estimate[: d + 1]  # [theta, b]   (13)
        D_prev, eps_prev = estimate[d + 1], estimate[d + 2]
        ebar = y - cs.dot(theta0, chi)  # ebar_t = y_t - theta^T phi - b u   (16)
        D0 = eps_prev + D_prev * g  # D0(t) = eps_{t-1} + D_{t-1} g_t   (21)
        a = cs.fabs(ebar)
        if self.variant.printed_dead_zone:
            f0 = cs.if_else(a >= D0, D0 - a, 0)  # (15) as printed: non-positive
        else:
            f0 = cs.if_else(a >= D0, a - D0, 0)  # (15) corrected: |e| - D0 >= 0, errata 1
        s = cs.sign(ebar)
        w = cs.vertcat(chi * s, g, 1)  # w_t = [chi sign(ebar), g, 1]   (17)
        chi2 = cs.sumsqr(chi)
        if self.variant.printed_normalization:
            norm2 = 1 + chi2 + g  # (22)-(24) as printed, errata 2
        else:
            norm2 = 1 + chi2 + g ** 2  # ||w_t||^2 of (20)
        step = f0 / norm2
        c = step * w[d]  # b_t(gamma) = b_{t-1} + gamma c_t
        gamma = self.gain.expression(estimate[d], c)  # (25)
        estimate_next = estimate + gamma * step * w  # (20), (22)-(24)
        active = f0 != 0
        return dict(estimate_next=estimate_next, gamma=gamma, ebar=ebar, f0=f0, D0=D0,
                    active=active, norm2=norm2)

    @cached_property
    def symbols(self) -> dict[str, cs.SX]:
        d = self.d
        return dict(estimate=cs.SX.sym("estimate", d + 3), chi=cs.SX.sym("chi", d + 1),
                    g=cs.SX.sym("g"), y=cs.SX.sym("y"))

    @cached_property
    def _function(self) -> cs.Function:
        sym = self.symbols
        out = self.expressions(**sym)
        return cs.Function("adaptive_law_update", [sym[k] for k in _INPUTS],
                           [out[k] for k in _OUTPUTS], list(_INPUTS), list(_OUTPUTS))

    def casadi_function(self) -> cs.Function:
        """The CasADi Function of one step: (estimate, chi, g, y) -> (estimate_next, gamma,
        ebar, f0, D0, active, norm2)."""
        return self._function

    def step(self, estimate, chi, g, y) -> LawStep:
        """Evaluate one step numerically (pure: no state is kept)."""
        estimate = v.finite_array("estimate", estimate, shape=(self.d + 3,))
        chi = v.finite_array("chi", chi, shape=(self.d + 1,))
        g = v.real_scalar("g", g)
        if g < 0:
            raise ValidationError("g", "a non-negative bound g_t >= 0 (7)", g)
        y = v.real_scalar("y", y)
        res = self._function(estimate=estimate, chi=chi, g=g, y=y)
        return LawStep(estimate=np.array(res["estimate_next"]).ravel(),
                       gamma=float(res["gamma"]), ebar=float(res["ebar"]), f0=float(res["f0"]),
                       D0=float(res["D0"]), active=bool(float(res["active"])),
                       norm2=float(res["norm2"]))
