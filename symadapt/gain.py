"""Relaxation gain policies gamma_t (25) that keep b_t away from zero (12).

A policy builds gamma_t as a CasADi expression of the previous estimate b_{t-1} and the
b-increment per unit gain c_t, where the update (22) gives

    b_t(gamma) = b_{t-1} + gamma c_t,     c_t = f0 / ||w_t||^2 * sign(ebar_t) u_{t-1}.

:class:`GainPolicy` is the public base: a policy written in a user's own script (a
subclass, registered nowhere) runs through ``simulate``, ``simulate_batch``,
``codegen.generate`` and ``proofs_checks`` unchanged. The checks read what a policy
declares (:attr:`GainPolicy.gamma_min`, :attr:`GainPolicy.gamma_max`,
:attr:`GainPolicy.guarantee`) and prove it on the policy's own expression.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import casadi as cs

from . import _validate as v
from .errors import ParameterTypeError, ShapeError, ValidationError

# The singularity-avoiding policy moves gamma to the edge of the forbidden interval computed
# with rho_sel = rho + SELECT_MARGIN * (rho_max - rho) rather than rho itself, so the
# guarantee |b_t| >= rho |b_{t-1}| holds with a strict margin after floating-point rounding.
# rho_sel < rho_max keeps the edge inside [gamma_min, gamma_max] (see rho_max).
SELECT_MARGIN = 1e-3


class GainPolicy(abc.ABC):
    """A rule for the relaxation gain gamma_t of (25).

    Subclasses provide :meth:`expression` and the declared range ``gamma_min``,
    ``gamma_max`` (with 0 < gamma_min <= gamma_max < 2, as (25) requires), the ``nominal``
    gain and the ``guarantee`` they promise. ``proofs_checks`` proves the declarations on
    the expression itself (claims ``gain-25`` and ``gain-12``); nothing is taken on trust.

    Attributes
    ----------
    gamma_min, gamma_max : float
        The range of gamma_t the policy declares (25).
    nominal : float
        The gain used whenever nothing forces another one (reported at t = 0).
    guarantee : float or None
        The rho of the promise |b_t| >= rho |b_{t-1}| (hence b_t != 0 whenever
        b_{t-1} != 0 when rho > 0), or None when the policy promises nothing about b_t.

    Examples
    --------
    A policy of one's own (here a constant gain) needs only the declarations and
    :meth:`expression`:

    >>> import casadi as cs
    >>> import symadapt as sa
    >>> class Half(sa.GainPolicy):
    ...     gamma_min = gamma_max = nominal = 0.5
    ...     def expression(self, b_prev, c):
    ...         return cs.SX(0.5)
    >>> law = sa.AdaptiveLaw(1, gain=Half())
    >>> law.step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0).gamma
    0.5
    """

    gamma_min: float
    gamma_max: float
    nominal: float

    @property
    def guarantee(self) -> float | None:
        """The rho of |b_t| >= rho |b_{t-1}| (12) that the policy promises, or None (the default)."""
        return None

    @abc.abstractmethod
    def expression(self, b_prev: cs.SX, c: cs.SX) -> cs.SX:
        """gamma_t as a CasADi expression of b_{t-1} and the increment per unit gain c_t.

        Parameters
        ----------
        b_prev : casadi.SX
            b_{t-1}.
        c : casadi.SX
            c_t, so that b_t(gamma) = b_{t-1} + gamma c_t (22).

        Returns
        -------
        casadi.SX
            The scalar gamma_t.
        """

    def gamma_expression(self, b_prev: cs.SX, c: cs.SX) -> cs.SX:
        """:meth:`expression`, checked to be one scalar CasADi expression.

        A Python int or float returned by :meth:`expression` is wrapped as ``casadi.SX``.
        The laws call this, not :meth:`expression`.

        Parameters
        ----------
        b_prev : casadi.SX
            b_{t-1}.
        c : casadi.SX
            c_t, the b-increment per unit gain.

        Returns
        -------
        casadi.SX
            The scalar gamma_t (25).

        Raises
        ------
        ParameterTypeError
            The policy returned something that is not a CasADi expression or a number.
        ShapeError
            The policy returned a non-scalar expression.
        """
        out = self.expression(b_prev, c)
        if isinstance(out, (int, float)) and not isinstance(out, bool):
            out = cs.SX(out)
        if not isinstance(out, cs.SX):
            raise ParameterTypeError("gain", f"{type(self).__name__}.expression returning a CasADi SX scalar",
                                     type(out).__name__)
        if out.numel() != 1:
            raise ShapeError("gain", f"{type(self).__name__}.expression returning one scalar gamma_t",
                             f"an expression of shape {out.shape}")
        return out

    def describe(self) -> str:
        """A one-line, reproducible description (used in generated code and reports).

        Returns
        -------
        str
            ``repr(self)`` when the class defines a repr (a dataclass does), else the class
            name with the declared range, nominal gain and guarantee.
        """
        if type(self).__repr__ is not object.__repr__:
            return repr(self)
        return (f"{type(self).__name__}(gamma_min={self.gamma_min!r}, gamma_max={self.gamma_max!r}, "
                f"nominal={self.nominal!r}, guarantee={self.guarantee!r})")


def check_gain(gain, *, default: GainPolicy | None = None) -> GainPolicy:
    """Return ``gain`` (or ``default`` when it is None) if it is a :class:`GainPolicy`.

    Parameters
    ----------
    gain : GainPolicy or None
        The policy given by the user.
    default : GainPolicy, optional
        Used when ``gain`` is None; when both are None, ``SingularityAvoidingGain()``.

    Returns
    -------
    GainPolicy
        The policy (not copied).

    Raises
    ------
    ParameterTypeError
        ``gain`` is not a GainPolicy.
    """
    if gain is None:
        return default if default is not None else SingularityAvoidingGain()
    if not isinstance(gain, GainPolicy):
        raise ParameterTypeError("gain", "a FixedGain or SingularityAvoidingGain (or another symadapt.GainPolicy)",
                                 gain)
    return gain


def _gamma_bounds(gamma_min, gamma_max):
    lo = v.in_open_interval("gamma_min", gamma_min, 0.0, 2.0)
    hi = v.in_open_interval("gamma_max", gamma_max, 0.0, 2.0)
    if lo > hi:
        raise ValidationError("gamma_min", f"gamma_min <= gamma_max = {hi:g}", gamma_min)
    return lo, hi


@dataclass(frozen=True)
class FixedGain(GainPolicy):
    """gamma_t = gamma for every t (25) with gamma_min = gamma_max = gamma.

    Makes no promise about b_t (``guarantee`` is None): with a fixed gain b_t can land on
    zero, and (11) is then singular. Use :class:`SingularityAvoidingGain` to rule that out.

    Parameters
    ----------
    gamma : float
        The gain, in the open interval (0, 2).

    Raises
    ------
    ParameterTypeError
        ``gamma`` is not a real number.
    NonFiniteError
        ``gamma`` is NaN or infinite.
    ValidationError
        ``gamma`` outside (0, 2).

    Examples
    --------
    >>> import symadapt as sa
    >>> pol = sa.FixedGain(0.5)
    >>> pol.gamma_min, pol.gamma_max, pol.nominal, pol.guarantee
    (0.5, 0.5, 0.5, None)
    """

    gamma: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "gamma", v.in_open_interval("gamma", self.gamma, 0.0, 2.0))

    @property
    def gamma_min(self) -> float:
        """The lower end of the declared range (25): ``gamma``."""
        return self.gamma

    @property
    def gamma_max(self) -> float:
        """The upper end of the declared range (25): ``gamma``."""
        return self.gamma

    @property
    def nominal(self) -> float:
        """The gain used whenever nothing forces another (here: always)."""
        return self.gamma

    def expression(self, b_prev: cs.SX, c: cs.SX) -> cs.SX:
        """gamma_t = gamma, the constant ``casadi.SX(gamma)``; ``b_prev`` and ``c`` are not used."""
        return cs.SX(self.gamma)


@dataclass(frozen=True)
class SingularityAvoidingGain(GainPolicy):
    """gamma_t nearest to ``nominal`` such that |b_t| >= rho |b_{t-1}|   (12), (25).

    b_t(gamma) = b_{t-1} + gamma c_t is linear in gamma, so the forbidden set
    {gamma : |b_t(gamma)| < rho |b_{t-1}|} is the open interval gamma0 (1 -+ rho) around
    gamma0 = -b_{t-1}/c_t. For 0 < rho < rho_max = (gamma_max - gamma_min)/(gamma_max +
    gamma_min) that interval cannot cover [gamma_min, gamma_max], so a gamma outside it
    always exists. The policy keeps ``nominal`` when it is outside the interval, and
    otherwise takes the nearest edge (computed with a slightly larger rho, SELECT_MARGIN)
    that lies in [gamma_min, gamma_max].

    Guarantee (proved in proofs_checks, claim ``gain-12``): gamma_min <= gamma_t <=
    gamma_max and |b_t| >= rho |b_{t-1}|, hence b_t != 0 for all t when b_0 != 0. Not
    guaranteed: a uniform lower bound on |b_t| (it may shrink by the factor rho at every
    step; claim ``gain-no-uniform``).

    Parameters
    ----------
    nominal : float
        The preferred gain, in [gamma_min, gamma_max].
    gamma_min, gamma_max : float
        The range (25), 0 < gamma_min <= gamma_max < 2.
    rho : float
        The promised ratio, 0 < rho < rho_max.

    Raises
    ------
    ParameterTypeError
        A parameter is not a real number.
    NonFiniteError
        A parameter is NaN or infinite.
    ValidationError
        A parameter outside its admissible range (the message names it): gamma_min or
        gamma_max outside (0, 2), gamma_min > gamma_max, nominal outside [gamma_min,
        gamma_max], rho outside (0, rho_max).

    Examples
    --------
    With b_{t-1} = 1 and c_t = -1 the nominal gain 1 would put b_t on 0; the policy takes
    the lower edge gamma0 (1 - rho_select) of the forbidden interval instead:

    >>> import casadi as cs
    >>> import symadapt as sa
    >>> pol = sa.SingularityAvoidingGain()
    >>> b, c = cs.SX.sym("b"), cs.SX.sym("c")
    >>> gamma = cs.Function("gamma", [b, c], [pol.gamma_expression(b, c)])
    >>> round(float(gamma(1.0, -1.0)), 6), float(gamma(1.0, 0.5)), round(pol.rho_max, 6)
    (0.4996, 1.0, 0.9)
    """

    nominal: float = 1.0
    gamma_min: float = 0.1
    gamma_max: float = 1.9
    rho: float = 0.5

    def __post_init__(self):
        lo, hi = _gamma_bounds(self.gamma_min, self.gamma_max)
        object.__setattr__(self, "gamma_min", lo)
        object.__setattr__(self, "gamma_max", hi)
        nominal = v.real_scalar("nominal", self.nominal)
        if not (lo <= nominal <= hi):
            raise ValidationError("nominal", f"a gain in [gamma_min, gamma_max] = [{lo:g}, {hi:g}]", self.nominal)
        object.__setattr__(self, "nominal", nominal)
        rmax = (hi - lo) / (hi + lo)
        rho = v.real_scalar("rho", self.rho)
        if not (0.0 < rho < rmax):
            raise ValidationError(
                "rho", f"0 < rho < (gamma_max - gamma_min)/(gamma_max + gamma_min) = {rmax:.6g}", self.rho)
        object.__setattr__(self, "rho", rho)

    @property
    def guarantee(self) -> float:
        """rho: the policy promises |b_t| >= rho |b_{t-1}| (12)."""
        return self.rho

    @property
    def rho_max(self) -> float:
        """(gamma_max - gamma_min) / (gamma_max + gamma_min): the supremum of admissible rho."""
        return (self.gamma_max - self.gamma_min) / (self.gamma_max + self.gamma_min)

    @property
    def rho_select(self) -> float:
        """The rho used to place the edge: rho + SELECT_MARGIN (rho_max - rho)."""
        return self.rho + SELECT_MARGIN * (self.rho_max - self.rho)

    def expression(self, b_prev: cs.SX, c: cs.SX) -> cs.SX:
        """gamma_t: ``nominal`` when |b_{t-1} + nominal c_t| >= rho |b_{t-1}|, else an edge.

        The edges are gamma0 (1 -+ rho_select), gamma0 = -b_{t-1}/c_t; the lower one is
        taken when it is >= gamma_min and either the upper one exceeds gamma_max or the
        lower one is at least as near to ``nominal``, otherwise the upper one. c_t = 0 is
        always safe (the division is guarded so the unused branch stays finite).
        """
        gn, gmin, gmax = self.nominal, self.gamma_min, self.gamma_max
        rs = self.rho_select
        # nominal is safe when |b_{t-1} + gamma_nom c_t| >= rho |b_{t-1}|
        safe = cs.fabs(b_prev + gn * c) >= self.rho * cs.fabs(b_prev)
        # gamma0 = -b_{t-1}/c_t, the gain that would put b_t on zero (guarded: c_t = 0 is
        # always safe, the guard only keeps the unused branch free of a division by zero)
        c_safe = cs.if_else(c == 0, 1, c)
        gamma0 = -b_prev / c_safe
        lo = gamma0 * (1 - rs)
        hi = gamma0 * (1 + rs)
        # take the lower edge when it is admissible and either the upper one is not or the
        # lower one is at least as near to the nominal gain; otherwise the upper edge
        lo_ok = lo >= gmin
        hi_ok = hi <= gmax
        take_lo = cs.logic_and(lo_ok, cs.logic_or(cs.logic_not(hi_ok), (gn - lo) <= (hi - gn)))
        edge = cs.if_else(take_lo, lo, hi)
        return cs.if_else(safe, gn, edge)
