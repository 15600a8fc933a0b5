r"""Comparison estimator laws, each an EstimatorLaw composed from :mod:`symadapt.law.terms`.

All of them use the identification error (16) and the regressor (18) of the paper,

.. math::

    \begin{aligned}
    \bar e_t &= y_t - \theta_{t-1}^T \phi(x_{t-1}) - b_{t-1} u_{t-1} && (16) \\
    \chi_{t-1} &= [\phi(x_{t-1}), u_{t-1}] && (18)
    \end{aligned}

and drive the same certainty-equivalence control (11). The state starts with
:math:`[\theta, b, D, \varepsilon]` (19); the laws that do not learn bounds carry :math:`D` and :math:`\varepsilon`
unchanged.
The gain :math:`\gamma_t` comes from the same policies as the paper's law (25) (``FixedGain`` or
``SingularityAvoidingGain``), applied to the b-increment, so a comparison can hold the
singularity protection fixed and vary only the update.

What each law needs to know in advance (``requires``):

========================  ==========================================================
law                       prior knowledge
========================  ==========================================================
NormalizedGradient        none (no robustness to disturbances: drifts, see docs)
FixedDeadZone             the true bounds :math:`\varepsilon` (6) and :math:`D` (7b)
SigmaModification         a reference (nominal) parameter vector and the leakage :math:`\sigma`
BoxProjection             a box [lower, upper] holding :math:`[\theta, b]`, b's sign known
RLS                       none (initial covariance, optional forgetting)
AdaptiveLaw (the paper)   none: learns :math:`\varepsilon` and :math:`D` (15)-(24)
========================  ==========================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as cs
import numpy as np

from .. import _validate as v
from ..errors import MissingBoundError, ValidationError
from ..gain import FixedGain, GainPolicy, check_gain
from ..law import terms
from ..law.protocol import EstimatorLaw


def _gain(gain):
    return check_gain(gain, default=FixedGain(1.0))


def _d(d):
    return v.positive_int("d", d)


def _no_dead_zone(ebar, norm2) -> dict:
    """The diagnostics of a law without a dead zone: f0 = |ebar|, D0 = 0, active when ebar != 0."""
    return dict(ebar=ebar, f0=cs.fabs(ebar), D0=cs.SX(0), active=ebar != 0, norm2=norm2)


@dataclass(frozen=True, eq=False)
class NormalizedGradient(EstimatorLaw):
    r"""Normalized gradient: the paper's update (20)/(22) without the dead zone.

    .. math::

        \theta_{0,t} = \theta_{0,t-1} + \gamma_t \frac{\bar e_t \chi_{t-1}}{1 + \|\chi_{t-1}\|^2}

    i.e. (22) with :math:`f_0 = |\bar e_t|` (:math:`D_0 = 0`, no dead zone). Needs no bounds, and is not robust:
    with a bounded disturbance and a non-persistently exciting regressor the estimate can
    drift without bound (docs/results.md). :math:`D` and :math:`\varepsilon` are carried unchanged.

    Parameters
    ----------
    d : int
        Number of basis functions.
    gain : GainPolicy, optional
        :math:`\gamma_t` (25), computed from :math:`b_{t-1}` and the b-increment
        :math:`c_t = \bar e_t u_{t-1} / (1 + \|\chi_{t-1}\|^2)` and applied to the whole :math:`\theta_0` step; default
        ``FixedGain(1.0)``.

    Raises
    ------
    ParameterTypeError
        ``d`` is not an integer, ``gain`` not a GainPolicy.
    ValidationError
        ``d < 1``.

    Examples
    --------
    >>> from symadapt.baselines import NormalizedGradient
    >>> st = NormalizedGradient(1).step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)
    >>> st.f0, st.D0, st.norm2, st.estimate.round(6).tolist()    # ebar = 1.5, 1 + ||chi||^2 = 2.25
    (1.5, 0.0, 2.25, [1.166667, 2.333333, 0.3, 0.1])
    """

    d: int
    gain: GainPolicy | None = None
    label: str = field(default="gradient", init=False)
    requires: tuple = field(default=(), init=False)

    def __post_init__(self):
        object.__setattr__(self, "d", _d(self.d))
        object.__setattr__(self, "gain", _gain(self.gain))

    def expressions(self, estimate, chi, g, y):
        r""":math:`\theta_{0,t} = \theta_{0,t-1} + \gamma_t \bar e_t \chi_{t-1} / (1 + \|\chi_{t-1}\|^2)`; :math:`D`,
        :math:`\varepsilon` carried.

        Diagnostics: :math:`f_0 = |\bar e_t|`, :math:`D_0 = 0`, active = (:math:`\bar e_t \ne 0`), norm2 = :math:`1 +
        \|\chi\|^2`.
        """
        d = self.d
        theta0 = terms.parameters(estimate, d)
        ebar = terms.identification_error(theta0, chi, y)  # (16)
        n2 = terms.gradient_normalization(chi)
        step = ebar / n2  # ebar / (1 + ||chi||^2), (22) without (15)
        gamma = self.gain.gamma_expression(estimate[d], step * chi[d])  # (25) on b_t = b + gamma c
        nxt = terms.with_parameters(estimate, terms.relaxed_update(theta0, gamma, step, chi), d)
        return dict(estimate_next=nxt, gamma=gamma, **_no_dead_zone(ebar, n2))


@dataclass(frozen=True, eq=False)
class FixedDeadZone(EstimatorLaw):
    r"""Classical dead zone with the bounds known in advance (Goodwin and Sin; Ortega and Lozano):

    .. math::

        \begin{aligned}
        D_0(t) &= \varepsilon + D g_t && (21) \\
        f_0 &= |\bar e_t| - D_0(t) \text{ if } |\bar e_t| \ge D_0(t), \text{ else } 0 && (15) \\
        \theta_{0,t} &= \theta_{0,t-1}
        + \gamma_t \frac{f_0 \operatorname{sign}(\bar e_t) \chi_{t-1}}{1 + \|\chi_{t-1}\|^2}
        \end{aligned}

    with the true :math:`\varepsilon`, :math:`D` fixed and the corrected sign of (15). The :math:`D` and
    :math:`\varepsilon` entries of the state are carried unchanged (set them to the bounds).

    Parameters
    ----------
    d : int
        Number of basis functions.
    eps_bound, D_bound : float
        The known bounds :math:`\varepsilon` (6) and :math:`D` (7b), both required.
    gain : GainPolicy, optional
        :math:`\gamma_t` (25); default ``FixedGain(1.0)``.

    Raises
    ------
    MissingBoundError
        A bound was not given.
    ParameterTypeError
        ``d`` is not an integer, ``gain`` not a GainPolicy.
        Also a bound that is not a real number.
    NonFiniteError
        A bound is NaN or infinite.
    ValidationError
        ``d < 1`` or a negative bound.

    Examples
    --------
    >>> from symadapt.baselines import FixedDeadZone
    >>> law = FixedDeadZone(1, eps_bound=0.5, D_bound=1.0)
    >>> st = law.step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)    # |ebar| = 1.5 < 0.5 + 1.0 * 2
    >>> st.D0, st.active, st.estimate.tolist()
    (2.5, False, [0.5, 2.0, 0.3, 0.1])
    """

    d: int
    eps_bound: float | None = None
    D_bound: float | None = None
    gain: GainPolicy | None = None
    label: str = field(default="dead-zone", init=False)
    requires: tuple = field(default=("eps_bound", "D_bound"), init=False)

    def __post_init__(self):
        object.__setattr__(self, "d", _d(self.d))
        for name in ("eps_bound", "D_bound"):
            value = getattr(self, name)
            if value is None:
                raise MissingBoundError(
                    name, f"the known bound {name} (the fixed dead zone needs eps (6) and D (7b) in advance)", None)
            value = v.real_scalar(name, value)
            if value < 0:
                raise ValidationError(name, "a non-negative bound", value)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "gain", _gain(self.gain))

    def dead_zone_size(self, estimate, g):
        r""":math:`D_0(t) = \varepsilon + D g_t` (21) with the known bounds ``eps_bound``, ``D_bound`` (the estimate is
        not read)."""
        return terms.dead_zone_size(self.eps_bound, self.D_bound, g)

    def expressions(self, estimate, chi, g, y):
        r""":math:`\theta_{0,t} = \theta_{0,t-1} + \gamma_t f_0 \operatorname{sign}(\bar e_t) \chi_{t-1} / (1 +
        \|\chi_{t-1}\|^2)`, fixed :math:`D_0`.

        :math:`f_0` is (15) (corrected) with :math:`D_0(t) = \varepsilon + D g_t` of the known bounds; :math:`D` and
        :math:`\varepsilon` of the state are carried. Diagnostics: active = (:math:`f_0 \ne 0`), norm2 = :math:`1 +
        \|\chi\|^2`.
        """
        d = self.d
        theta0 = terms.parameters(estimate, d)
        ebar = terms.identification_error(theta0, chi, y)  # (16)
        n2 = terms.gradient_normalization(chi)
        D0 = self.dead_zone_size(estimate, g)  # (21) with the true bounds
        f0 = terms.dead_zone(ebar, D0)  # (15), corrected sign
        step = f0 * cs.sign(ebar) / n2
        gamma = self.gain.gamma_expression(estimate[d], step * chi[d])
        nxt = terms.with_parameters(estimate, terms.relaxed_update(theta0, gamma, step, chi), d)
        return dict(estimate_next=nxt, gamma=gamma, ebar=ebar, f0=f0, D0=D0, active=f0 != 0, norm2=n2)


def _param_vector(name, value, d):
    if value is None:
        return None
    arr = v.finite_array(name, np.atleast_1d(np.asarray(value, dtype=float)), shape=(d + 1,))
    return tuple(float(x) for x in arr)


@dataclass(frozen=True, eq=False)
class SigmaModification(EstimatorLaw):
    r""":math:`\sigma`-modification (leakage, Ioannou and Kokotovic) of the normalized gradient:

    .. math::

        \begin{aligned}
        \theta_{0,t} = \theta_{0,t-1} &- \sigma (\theta_{0,t-1} - \theta_{0,\mathrm{ref}}) \\
        &+ \gamma_t \frac{\bar e_t \chi_{t-1}}{1 + \|\chi_{t-1}\|^2}
        \end{aligned}

    Leakage is toward ``reference`` (a nominal :math:`[\theta, b]` with :math:`b \ne 0`), not toward zero,
    which would pull :math:`b_t` onto the singularity of (11). Robust to bounded disturbances (no
    drift) at the price of a bias toward the reference that does not vanish.

    Parameters
    ----------
    d : int
        Number of basis functions.
    reference : sequence of float
        The nominal :math:`[\theta, b]` (length d + 1, :math:`b \ne 0`); required.
    sigma : float
        The leakage :math:`\sigma`, in (0, 1).
    gain : GainPolicy, optional
        :math:`\gamma_t` (25); default ``FixedGain(1.0)``.

    Raises
    ------
    MissingBoundError
        No reference given.
    ParameterTypeError
        ``d`` is not an integer, ``gain`` not a GainPolicy.
    ShapeError, NonFiniteError
        ``reference`` not of length d + 1, or not finite.
    ValidationError
        ``d < 1``, the reference's b is 0, or ``sigma`` outside (0, 1).
    """

    d: int
    reference: tuple | None = None
    sigma: float = 0.01
    gain: GainPolicy | None = None
    label: str = field(default="sigma-mod", init=False)
    requires: tuple = field(default=("reference",), init=False)

    def __post_init__(self):
        object.__setattr__(self, "d", _d(self.d))
        if self.reference is None:
            raise MissingBoundError(
                "reference", f"a nominal parameter vector [theta, b] of length {self.d + 1} to leak toward", None)
        ref = _param_vector("reference", self.reference, self.d)
        if ref[self.d] == 0:
            raise ValidationError("reference", "a nominal b != 0 (leakage toward b = 0 makes (11) singular)", ref)
        object.__setattr__(self, "reference", ref)
        object.__setattr__(self, "sigma", v.in_open_interval("sigma", self.sigma, 0.0, 1.0))
        object.__setattr__(self, "gain", _gain(self.gain))

    def expressions(self, estimate, chi, g, y):
        r"""The leaked normalized-gradient update of :math:`\theta_0`; :math:`D`, :math:`\varepsilon` carried.

        :math:`\gamma_t` is the policy's expression of the leaked :math:`b_{t-1} - \sigma (b_{t-1} - b_\mathrm{ref})`
        and :math:`c_t = \bar e_t u_{t-1} / (1 + \|\chi\|^2)`. Diagnostics as
        :class:`NormalizedGradient`.
        """
        d = self.d
        theta0 = terms.parameters(estimate, d)
        ebar = terms.identification_error(theta0, chi, y)  # (16)
        n2 = terms.gradient_normalization(chi)
        step = ebar / n2
        leak = -self.sigma * (theta0 - cs.DM(self.reference))  # -sigma (theta0 - theta0_ref)
        # b_t(gamma) = b_{t-1} + leak_b + gamma c: the policy sees the leaked b as its base
        gamma = self.gain.gamma_expression(estimate[d] + leak[d], step * chi[d])
        nxt = terms.with_parameters(estimate, theta0 + leak + gamma * step * chi, d)
        return dict(estimate_next=nxt, gamma=gamma, **_no_dead_zone(ebar, n2))


@dataclass(frozen=True, eq=False)
class BoxProjection(EstimatorLaw):
    r"""Normalized gradient with projection onto a known box (Goodwin and Sin, Sec. 3.3):

    .. math::

        \theta_{0,t} = \operatorname{Proj}_{[\mathrm{lower}, \mathrm{upper}]}\Bigl(\theta_{0,t-1}
        + \gamma \frac{\bar e_t \chi_{t-1}}{1 + \|\chi_{t-1}\|^2}\Bigr)

    componentwise clipping. The b interval must not contain 0 (the sign of b known), which
    keeps (11) non-singular.

    Parameters
    ----------
    d : int
        Number of basis functions.
    lower, upper : sequence of float
        The box corners for :math:`[\theta, b]` (length d + 1), both required.
    gamma : float
        The fixed gain, in (0, 2).

    Raises
    ------
    MissingBoundError
        A corner was not given.
    ParameterTypeError
        ``d`` is not an integer, a corner or ``gamma`` not real.
    ShapeError, NonFiniteError
        A corner not of length d + 1, or not finite.
    ValidationError
        ``d < 1``, lower > upper somewhere, the b interval contains 0, or ``gamma``
        outside (0, 2).

    Notes
    -----
    The law has no gain policy (no ``gain`` attribute): gamma is fixed, and the
    singularity is kept away by the box.
    """

    d: int
    lower: tuple | None = None
    upper: tuple | None = None
    gamma: float = 1.0
    label: str = field(default="projection", init=False)
    requires: tuple = field(default=("lower", "upper"), init=False)

    def __post_init__(self):
        object.__setattr__(self, "d", _d(self.d))
        d = self.d
        for name in ("lower", "upper"):
            if getattr(self, name) is None:
                raise MissingBoundError(name, f"the {name} corner of a known box for [theta, b] (length {d + 1})",
                                        None)
            object.__setattr__(self, name, _param_vector(name, getattr(self, name), d))
        lo, hi = np.array(self.lower), np.array(self.upper)
        if np.any(lo > hi):
            i = int(np.argmax(lo > hi))
            raise ValidationError("lower", f"lower <= upper componentwise (upper[{i}] = {hi[i]:g})", lo[i])
        if lo[d] <= 0 <= hi[d]:
            raise ValidationError("lower", "a b interval [lower_b, upper_b] not containing 0 (sign of b known)",
                                  (lo[d], hi[d]))
        object.__setattr__(self, "gamma", v.in_open_interval("gamma", self.gamma, 0.0, 2.0))

    @property
    def nominal_gain(self) -> float:
        r""":math:`\gamma_0` reported at t = 0: the fixed ``gamma`` (the law has no gain policy)."""
        return self.gamma

    def expressions(self, estimate, chi, g, y):
        r"""The normalized-gradient step with the fixed :math:`\gamma`, clipped to [lower, upper]; :math:`D`,
        :math:`\varepsilon` carried.

        Diagnostics as :class:`NormalizedGradient`, with :math:`\gamma_t` = the fixed ``gamma``.
        """
        d = self.d
        theta0 = terms.parameters(estimate, d)
        ebar = terms.identification_error(theta0, chi, y)  # (16)
        n2 = terms.gradient_normalization(chi)
        raw = theta0 + self.gamma * ebar / n2 * chi
        proj = cs.fmin(cs.fmax(raw, cs.DM(self.lower)), cs.DM(self.upper))  # Proj onto the box
        return dict(estimate_next=terms.with_parameters(estimate, proj, d), gamma=cs.SX(self.gamma),
                    **_no_dead_zone(ebar, n2))


@dataclass(frozen=True, eq=False)
class RLS(EstimatorLaw):
    r"""Recursive least squares with certainty equivalence (Goodwin and Sin, 3.3.54):

    .. math::

        \begin{aligned}
        k_t &= \frac{P_{t-1} \chi_{t-1}}{\lambda + \chi_{t-1}^T P_{t-1} \chi_{t-1}} \\
        \theta_{0,t} &= \theta_{0,t-1} + \gamma_t k_t \bar e_t \\
        P_t &= (P_{t-1} - k_t \chi_{t-1}^T P_{t-1}) / \lambda
        \end{aligned}

    with :math:`P_t` symmetrized, :math:`(P_t + P_t^T)/2`, and scaled down to
    :math:`\operatorname{trace}(P_t) \le` ``trace_max`` when larger. With :math:`\lambda < 1` and a
    non-exciting regressor :math:`P` grows (windup); the trace clamp keeps it
    bounded. The state is :math:`[\theta, b, D, \varepsilon, \operatorname{vech}(P)]` (upper triangle of P row by row,
    (d+1)(d+2)/2 entries); an estimate of length d + 3 is extended with :math:`P_0 = p_0 I`.

    Parameters
    ----------
    d : int
        Number of basis functions.
    forgetting : float
        :math:`\lambda` in (0, 1].
    p0 : float
        :math:`P_0 = p_0 I`, :math:`p_0 > 0`.
    trace_max : float
        The clamp, :math:`\ge p_0 (d + 1)`.
    gain : GainPolicy, optional
        :math:`\gamma_t` (25), from :math:`b_{t-1}` and :math:`c_t = k_t[b] \, \bar e_t`; default ``FixedGain(1.0)``
        (plain RLS).

    Raises
    ------
    ParameterTypeError
        ``d`` is not an integer, ``gain`` not a GainPolicy, or a number not real.
    NonFiniteError
        A number is NaN or infinite.
    ValidationError
        ``d < 1``, ``forgetting`` outside (0, 1], ``p0 <= 0`` or ``trace_max < p0 (d + 1)``.

    Examples
    --------
    >>> from symadapt.baselines import RLS
    >>> law = RLS(1, p0=10.0, trace_max=100.0)
    >>> law.n_extra, law.extend_initial([1.5, 0.5, 0.0, 0.0]).tolist()   # vech(P_0) = [10, 0, 10]
    (3, [1.5, 0.5, 0.0, 0.0, 10.0, 0.0, 10.0])
    """

    d: int
    forgetting: float = 1.0
    p0: float = 100.0
    trace_max: float = 1e4
    gain: GainPolicy | None = None
    label: str = field(default="rls", init=False)
    requires: tuple = field(default=(), init=False)

    def __post_init__(self):
        object.__setattr__(self, "d", _d(self.d))
        lam = v.real_scalar("forgetting", self.forgetting)
        if not (0.0 < lam <= 1.0):
            raise ValidationError("forgetting", "a forgetting factor lambda in (0, 1]", self.forgetting)
        object.__setattr__(self, "forgetting", lam)
        p0 = v.real_scalar("p0", self.p0)
        if p0 <= 0:
            raise ValidationError("p0", "a positive initial covariance scale p0 > 0", self.p0)
        object.__setattr__(self, "p0", p0)
        tmax = v.real_scalar("trace_max", self.trace_max)
        if tmax < p0 * (self.d + 1):
            raise ValidationError(
                "trace_max", f"trace_max >= trace(P_0) = p0 (d + 1) = {p0 * (self.d + 1):g}", self.trace_max)
        object.__setattr__(self, "trace_max", tmax)
        object.__setattr__(self, "gain", _gain(self.gain))

    @property
    def n_extra(self) -> int:
        r"""Number of entries of :math:`\operatorname{vech}(P)`: (d + 1)(d + 2) / 2."""
        m = self.d + 1
        return m * (m + 1) // 2

    def _upper(self):
        m = self.d + 1
        return [(i, j) for i in range(m) for j in range(i, m)]

    def _unpack(self, vech):
        m = self.d + 1
        idx = {}
        for k, (i, j) in enumerate(self._upper()):
            idx[(i, j)] = idx[(j, i)] = k
        return cs.vertcat(*[cs.horzcat(*[vech[idx[(i, j)]] for j in range(m)]) for i in range(m)])

    def _pack(self, P):
        return cs.vertcat(*[P[i, j] for i, j in self._upper()])

    def _initial_extra(self, initial):
        return np.array([self.p0 if i == j else 0.0 for i, j in self._upper()])

    def check_extra(self, name, extra, where=""):
        r"""Check that :math:`\operatorname{vech}(P_0)` (the extra entries of a full initial state) gives a positive
        definite :math:`P_0`.

        Raises
        ------
        ValidationError
            An eigenvalue of :math:`P_0` is :math:`\le 0`.
        """
        m = self.d + 1
        P = np.zeros((m, m))
        P[np.triu_indices(m)] = extra
        P = P + np.triu(P, 1).T
        if np.any(np.linalg.eigvalsh(P) <= 0):
            raise ValidationError(name, f"a positive definite initial covariance P_0{where}", P.tolist())

    def expressions(self, estimate, chi, g, y):
        r"""The RLS step of the class docstring on :math:`\theta_0` and :math:`\operatorname{vech}(P)`; :math:`D`,
        :math:`\varepsilon` carried.

        Diagnostics: :math:`f_0 = |\bar e_t|`, :math:`D_0 = 0`, active = (:math:`\bar e_t \ne 0`), norm2 =
        :math:`\lambda + \chi_{t-1}^T P_{t-1} \chi_{t-1}`.
        """
        d = self.d
        m = d + 1
        theta0 = terms.parameters(estimate, d)
        ebar = terms.identification_error(theta0, chi, y)  # (16)
        P = self._unpack(estimate[d + 3: d + 3 + self.n_extra])
        Pchi = cs.mtimes(P, chi)
        den = self.forgetting + cs.dot(chi, Pchi)
        k = Pchi / den  # k_t = P chi / (lambda + chi^T P chi)
        gamma = self.gain.gamma_expression(estimate[d], k[d] * ebar)
        theta_next = theta0 + gamma * k * ebar
        Pn = (P - cs.mtimes(k, Pchi.T)) / self.forgetting  # P_t = (P - k chi^T P) / lambda
        Pn = (Pn + Pn.T) / 2  # keep P symmetric
        Pn = Pn * cs.fmin(1, self.trace_max / cs.trace(Pn))  # bound: trace(P_t) <= trace_max
        nxt = cs.vertcat(theta_next, estimate[m: m + 2], self._pack(Pn))
        return dict(estimate_next=nxt, gamma=gamma, **_no_dead_zone(ebar, den))


__all__ = ["BoxProjection", "FixedDeadZone", "NormalizedGradient", "RLS", "SigmaModification"]
