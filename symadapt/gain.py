r"""Relaxation gain policies :math:`\gamma_t` (25) that keep :math:`b_t` away from zero (12).

A policy builds :math:`\gamma_t` as a CasADi expression of the previous estimate :math:`b_{t-1}` and
the :math:`b`-increment per unit gain :math:`c_t`, where the update (22) gives

.. math::

    b_t(\gamma) = b_{t-1} + \gamma c_t, \qquad
    c_t = \frac{f_0}{\|w_t\|^2} \operatorname{sign}(\bar e_t) u_{t-1}.

:class:`GainPolicy` is the public base: a policy written in a user's own script (a
subclass, registered nowhere) runs through ``simulate``, ``simulate_batch``,
``codegen.generate`` and ``proofs_checks`` unchanged. The checks read what a policy
declares (:attr:`GainPolicy.gamma_min`, :attr:`GainPolicy.gamma_max`,
:attr:`GainPolicy.guarantee`, :attr:`GainPolicy.selection_ratio`, and the parameter domain
:attr:`GainPolicy.PARAMETERS` / :meth:`GainPolicy.parameter_conditions`) and prove it on
the policy's own expression.

Optional hooks make a guarantee exact in floating point (docs/checks.md, "Floating point"):
:meth:`GainPolicy.select` sees ``b_next(gamma)``, the :math:`b_t` the law's update computes for a
gain; :meth:`GainPolicy.accepts` is an exact test of a computed :math:`b_t`, :meth:`GainPolicy.guard`
keeps :math:`b_{t-1}` where it fails, and :meth:`GainPolicy.accepted_floor` bounds the stored
:math:`|b_t|` from below for the control's division. :class:`SingularityAvoidingGain` uses them all.
"""

from __future__ import annotations

import abc
import copy
import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Callable

import casadi as cs
import numpy as np

from . import _validate as v
from .errors import ParameterTypeError, ShapeError, ValidationError


class GainPolicy(abc.ABC):
    r"""A rule for the relaxation gain :math:`\gamma_t` of (25).

    Subclasses provide :meth:`expression` (or :meth:`select`) and the declared range
    ``gamma_min``, ``gamma_max`` (with :math:`0 < \gamma_{\min} \le \gamma_{\max} < 2`, as (25) requires),
    the ``nominal`` gain and the ``guarantee`` they promise. ``proofs_checks`` proves the
    declarations on the expression itself (claims ``gain-25``, ``gain-12``,
    ``gain-nearest``); nothing is taken on trust.

    Attributes
    ----------
    gamma_min, gamma_max : float
        The range of :math:`\gamma_t` the policy declares (25).
    nominal : float
        The gain used whenever nothing forces another one (reported at :math:`t = 0`).
    guarantee : float or None
        The :math:`\rho` of :math:`|b_t| \ge \rho |b_{t-1}|` (hence :math:`b_t \ne 0` if :math:`b_{t-1} \ne 0`),
        or None.
    PARAMETERS : tuple of str
        The names of the numeric attributes the policy's expression reads (default none).
        With :meth:`parameter_conditions` they let the checks prove the policy for every
        admissible parameter value, not only for the instance (:meth:`symbolic_twin`).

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
    PARAMETERS: tuple[str, ...] = ()

    @property
    def guarantee(self) -> float | None:
        r"""The :math:`\rho` of :math:`|b_t| \ge \rho |b_{t-1}|` (12) that the policy promises, or None (the
        default)."""
        return None

    @property
    def selection_ratio(self) -> float | None:
        r"""The ratio of the nearest-gain rule, or None (the default: no such rule declared).

        A policy declaring :math:`r` promises: :math:`\gamma_t` is at least as near to ``nominal`` as every
        :math:`\gamma \in [\gamma_{\min}, \gamma_{\max}]` with :math:`|b_{t-1} + \gamma c_t| \ge r |b_{t-1}|` (claim
        ``gain-nearest``).
        """
        return None

    @abc.abstractmethod
    def expression(self, b_prev: cs.SX, c: cs.SX) -> cs.SX:
        r""":math:`\gamma_t` as a CasADi expression of :math:`b_{t-1}` and the increment per unit gain :math:`c_t`.

        Parameters
        ----------
        b_prev : casadi.SX
            :math:`b_{t-1}`.
        c : casadi.SX
            :math:`c_t`, so that :math:`b_t(\gamma) = b_{t-1} + \gamma c_t` (22).

        Returns
        -------
        casadi.SX
            The scalar :math:`\gamma_t`.
        """

    def select(self, b_prev: cs.SX, c: cs.SX, b_next: Callable[[object], cs.SX]) -> cs.SX:
        r""":math:`\gamma_t`, given also ``b_next(gamma)``: the :math:`b_t` the law's update computes for a gain.

        ``b_next`` builds the same CasADi operations as the law's update of :math:`b`, so a test on
        ``b_next(gamma)`` is a test on the :math:`b_t` the evaluated graph produces for that gain
        (bit for bit in IEEE arithmetic). The default ignores it and returns
        :meth:`expression`.

        Parameters
        ----------
        b_prev, c : casadi.SX
            As for :meth:`expression`.
        b_next : callable
            :math:`\gamma` (a number or an SX scalar) :math:`\mapsto` the SX expression of :math:`b_t(\gamma)`.

        Returns
        -------
        casadi.SX
            The scalar :math:`\gamma_t`.
        """
        return self.expression(b_prev, c)

    def accepts(self, b_prev: cs.SX, b_next: cs.SX) -> cs.SX | None:
        r"""An exact floating-point test that ``b_next`` keeps the promise, or None (the default).

        Parameters
        ----------
        b_prev, b_next : casadi.SX
            :math:`b_{t-1}` and a computed :math:`b_t`.

        Returns
        -------
        casadi.SX or None
            A 0/1 expression, true where :math:`b_t` keeps :math:`|b_t| \ge \rho |b_{t-1}|` exactly; None
            when the policy has no such test.
        """
        return None

    def accepted_floor(self, b_prev: cs.SX) -> cs.SX | None:
        r""":math:`F(b_{t-1}) \le |b_t|` for the :math:`b_t` :meth:`guard` stores, in any IEEE arithmetic, or None.

        :math:`F \le |b_{t-1}|`, and :math:`|X| \ge F` for every :math:`X` that :meth:`accepts`. The controller
        then divides by :math:`b_t` written as ``+-max(|b_t|, F)`` (the same value), which a static
        analyser sees is at least :math:`F` away from zero (``make analyze``). Default: None.
        """
        return None

    def proof_cases(self, b_prev: cs.SX, c: cs.SX) -> list:
        """0/1 expressions of :math:`b_{t-1}`, :math:`c_t` the proofs of the policy split on (default: none).

        Only a hint to the solver: each condition doubles the cases, and the split is proved
        to cover the hypotheses, so no hint can make a false claim pass.
        """
        return []

    def parameter_conditions(self) -> list:
        """The validation rules of the policy's parameters, as conditions on its attributes.

        On the instance they are Python booleans (all true); on :meth:`symbolic_twin`, CasADi
        expressions of the parameter symbols: the domain the checks prove the policy over.

        Returns
        -------
        list
            Conditions (bool or casadi.SX).
        """
        return []

    def symbolic_twin(self) -> tuple[GainPolicy, dict[str, cs.SX], list] | None:
        """A copy of the policy with the attributes :attr:`PARAMETERS` replaced by SX symbols.

        Only for the proofs (validation bypassed): the policy's own code on symbols.

        Returns
        -------
        tuple or None
            (twin, {name: symbol}, the twin's :meth:`parameter_conditions`), or None when
            the policy declares no parameters.
        """
        if not self.PARAMETERS:
            return None
        twin = copy.copy(self)
        syms = {name: cs.SX.sym(name) for name in self.PARAMETERS}
        for name, sym in syms.items():
            object.__setattr__(twin, name, sym)
        return twin, syms, twin.parameter_conditions()

    def _entry(self):
        """:meth:`select` or :meth:`expression`, whichever the most derived class defines."""
        for klass in type(self).__mro__:
            if "select" in klass.__dict__:
                return "select"
            if "expression" in klass.__dict__:
                return "expression"
        return "select"  # pragma: no cover - GainPolicy defines select

    def gamma_expression(self, b_prev: cs.SX, c: cs.SX, b_next: Callable[[object], cs.SX] | None = None) -> cs.SX:
        r""":math:`\gamma_t` from :meth:`select` (or :meth:`expression`), checked to be one scalar expression.

        A Python int or float returned by the policy is wrapped as ``casadi.SX``. The laws
        call this, not :meth:`expression`.

        Parameters
        ----------
        b_prev : casadi.SX
            :math:`b_{t-1}`.
        c : casadi.SX
            :math:`c_t`, the :math:`b`-increment per unit gain.
        b_next : callable, optional
            :math:`\gamma \mapsto b_t(\gamma)` as the law's update computes it (see :meth:`select`);
            default ``b_prev + gamma c``.

        Returns
        -------
        casadi.SX
            The scalar :math:`\gamma_t` (25).

        Raises
        ------
        ParameterTypeError
            The policy returned something that is not a CasADi expression or a number.
        ShapeError
            The policy returned a non-scalar expression.
        """
        if b_next is None:
            def b_next(gamma):
                return b_prev + gamma * c
        if self._entry() == "select":
            out = self.select(b_prev, c, b_next)
        else:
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

    def guard(self, b_prev: cs.SX, b_next: cs.SX) -> cs.SX:
        """:math:`b_t` as the law stores it: ``b_next`` where :meth:`accepts` holds, else :math:`b_{t-1}`.

        Without a test (:meth:`accepts` returns None) ``b_next`` itself.

        Parameters
        ----------
        b_prev, b_next : casadi.SX
            :math:`b_{t-1}` and the :math:`b_t` the update computed.

        Returns
        -------
        casadi.SX
            The guarded :math:`b_t`.
        """
        ok = self.accepts(b_prev, b_next)
        return b_next if ok is None else cs.if_else(ok, b_next, b_prev)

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


def _abs(x: cs.SX) -> cs.SX:
    """:math:`|x|` as ``if_else(x < 0, -x, x)``: exact in IEEE arithmetic like fabs (NaN stays NaN), and a
    branch the sympy translation handles inside nested branches (its ``Abs`` of a Piecewise
    does not always evaluate)."""
    return cs.if_else(x < 0, -x, x)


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


def declared_rho(subject, *, default: float = 0.0) -> float:
    r"""The :math:`\rho` of :math:`|b_t| \ge \rho |b_{t-1}|` (12) that a policy declares, or ``default``.

    Parameters
    ----------
    subject : GainPolicy, EstimatorLaw or None
        A policy (its :attr:`GainPolicy.guarantee`), or a law whose ``gain`` is read; a law
        without a gain, or a policy without a guarantee, declares nothing.
    default : float
        The ratio where nothing is declared: 0 (the default: only :math:`b_t \ne 0` is
        claimed), or for a search that needs a ratio the default policy's,
        ``SingularityAvoidingGain.rho``.

    Returns
    -------
    float
        The declared ratio as a float, else ``default``.

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.gain import declared_rho
    >>> declared_rho(sa.AdaptiveLaw(1, gain=sa.SingularityAvoidingGain(rho=0.25)))
    0.25
    >>> declared_rho(sa.FixedGain(1.0)), declared_rho(sa.FixedGain(1.0), default=sa.SingularityAvoidingGain.rho)
    (0.0, 0.5)
    """
    policy = subject if isinstance(subject, GainPolicy) else getattr(subject, "gain", None)
    rho = getattr(policy, "guarantee", None)
    return float(default) if rho is None else float(rho)


def _gamma_bounds(gamma_min, gamma_max):
    lo = v.in_open_interval("gamma_min", gamma_min, 0.0, 2.0)
    hi = v.in_open_interval("gamma_max", gamma_max, 0.0, 2.0)
    if lo > hi:
        raise ValidationError("gamma_min", f"gamma_min <= gamma_max = {hi:g}", gamma_min)
    return lo, hi


@dataclass(frozen=True)
class FixedGain(GainPolicy):
    r""":math:`\gamma_t = \gamma` for every t (25), with :math:`\gamma_{\min} = \gamma_{\max} = \gamma`.

    Makes no promise about :math:`b_t` (``guarantee`` is None): with a fixed gain :math:`b_t` can land on
    zero, and (11) is then singular. Use :class:`SingularityAvoidingGain` to rule that out.

    Parameters
    ----------
    gamma : float
        The gain, in the open interval :math:`(0, 2)`.

    Raises
    ------
    ParameterTypeError
        ``gamma`` is not a real number.
    NonFiniteError
        ``gamma`` is NaN or infinite.
    ValidationError
        ``gamma`` outside :math:`(0, 2)`.

    Examples
    --------
    >>> import symadapt as sa
    >>> pol = sa.FixedGain(0.5)
    >>> pol.gamma_min, pol.gamma_max, pol.nominal, pol.guarantee
    (0.5, 0.5, 0.5, None)
    """

    gamma: float = 1.0
    PARAMETERS = ("gamma",)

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

    def parameter_conditions(self) -> list:
        r"""The validation rule :math:`0 < \gamma < 2` (as conditions on ``gamma``)."""
        return [0 < self.gamma, self.gamma < 2]

    def expression(self, b_prev: cs.SX, c: cs.SX) -> cs.SX:
        r""":math:`\gamma_t = \gamma`, the constant ``casadi.SX(gamma)``; ``b_prev`` and ``c`` are not used."""
        return cs.SX(self.gamma)


# -- the floating-point constants of the exact test ------------------------------------------
# Numbers chosen so that every step of SingularityAvoidingGain's test is exact or rounds the
# safe way in binary64 and in binary32 (docs/checks.md, "Floating point").

#: The policy places the edge of the forbidden interval with rho_sel = rho + SELECT_MARGIN
#: (rho_max - rho), so it passes the exact test (rho < rho_test < rho_sel) far above
#: rounding; rho_sel < rho_max keeps the edge inside [gamma_min, gamma_max].
SELECT_MARGIN = 1e-3
#: rho_test is the smallest binary32 number >= rho (1 + TEST_MARGIN): one constant that is
#: exact in the double and in the float build, and large enough that fl(rho_test x) >= rho x
#: for every normal product x in binary64 (rounding 2^-53) and binary32 (2^-24).
TEST_MARGIN = 2.0 ** -21
#: |b_{t-1}| below SMALL_B is scaled by SCALE before the test, so the product
#: rho_test |b_{t-1}| is a normal number even for subnormal b_{t-1}.
SMALL_B = 2.0 ** -60
#: 2^64: exact, representable in binary32; |b| 2^64 >= 2^-1010 in binary64 (2^-85 in binary32).
SCALE = 2.0 ** 64
#: The smallest admissible rho: rho_test |b| SCALE >= 2^-12 2^-1010 = 2^-1022 stays normal for
#: every nonzero binary64 |b| (binary32 needs only rho >= 2^-41).
RHO_MIN = 2.0 ** -12


def rho_test_of(rho: float) -> float:
    r"""The ratio of the exact test: the smallest binary32 value :math:`\ge \rho (1 + 2^{-21})`.

    The margin is :data:`TEST_MARGIN`. The value is exact in binary32 and binary64, so the
    float and the double builds use the same constant; for every normal product :math:`x`,
    :math:`\mathrm{fl}(\rho_{test} x) \ge \rho x` in both formats (rounding loses at most a
    factor :math:`1 - 2^{-24}`).

    Parameters
    ----------
    rho : float
        The promised ratio (:math:`0 < \rho < 1`).

    Returns
    -------
    float
        :math:`\rho_{test}`.

    Examples
    --------
    >>> from symadapt.gain import rho_test_of
    >>> 0.5 < rho_test_of(0.5) < 0.5 * (1 + 2**-20)
    True
    """
    target = Fraction(rho) * (1 + Fraction(TEST_MARGIN))
    r = np.float32(float(target))
    while Fraction(float(r)) < target:
        r = np.nextafter(r, np.float32(np.inf))
    return float(r)


def quotient_floor_of(rho_select: float, gamma_max: float) -> float:
    r""":math:`q` of the bounded quotient: the largest power of two :math:`\le (1 - \rho_{select}) / (4 \gamma_{\max})`.

    The policy's divisor of :math:`\gamma_0 = -b_{t-1}/c_t` is :math:`c_t` with its magnitude
    raised to :math:`q |b_{t-1}|` (:meth:`SingularityAvoidingGain.select`), so
    :math:`|\gamma_0| \le 1/q` (:math:`c_t \ne 0`): a power of two (exact in binary32 and
    binary64, and :math:`|b| q` is exact unless it underflows) with
    :math:`q \gamma_{\max} \le (1 - \rho_{select}) / 4`, which leaves the clamped edge unchanged.

    Parameters
    ----------
    rho_select : float
        The policy's selection ratio (:math:`< 1`).
    gamma_max : float
        Its largest gain (:math:`> 0`).

    Returns
    -------
    float
        :math:`q`.

    Examples
    --------
    >>> from symadapt.gain import quotient_floor_of
    >>> quotient_floor_of(0.5004, 1.9)
    0.0625
    """
    return math.ldexp(1.0, math.frexp((1 - rho_select) / (4 * gamma_max))[1] - 1)


@dataclass(frozen=True)
class SingularityAvoidingGain(GainPolicy):
    r""":math:`\gamma_t` nearest to ``nominal`` such that :math:`|b_t| \ge \rho |b_{t-1}|`   (12), (25).

    :math:`b_t(\gamma) = b_{t-1} + \gamma c_t` is linear in :math:`\gamma`, so the forbidden set
    :math:`\{\gamma : |b_t(\gamma)| < \rho |b_{t-1}|\}` is the open interval :math:`\gamma_0 (1 \mp \rho)`
    around :math:`\gamma_0 = -b_{t-1}/c_t`. For
    :math:`0 < \rho < \rho_{\max} = (\gamma_{\max} - \gamma_{\min})/(\gamma_{\max} + \gamma_{\min})`
    that interval cannot cover :math:`[\gamma_{\min}, \gamma_{\max}]`, so a :math:`\gamma` outside it
    always exists. The policy keeps ``nominal`` when the :math:`b_t` it gives passes the exact test
    :math:`|b_t| \ge \rho_{test} |b_{t-1}|` (:meth:`accepts`), and otherwise takes the nearest edge of
    the interval computed with :math:`\rho_{select}` (:math:`\rho < \rho_{test} < \rho_{select} < \rho_{\max}`)
    that lies in :math:`[\gamma_{\min}, \gamma_{\max}]`, clamped to :math:`[\gamma_{\min}, \gamma_{\max}]`. The
    law (:class:`~symadapt.law.AdaptiveLaw`) applies :meth:`guard` to the :math:`b_t` it computes:
    :math:`b_t` is kept only if it passes the same exact test, else :math:`b_{t-1}` is kept.

    Guarantee in exact arithmetic (proved in proofs_checks, claims ``gain-25``,
    ``gain-12``, ``gain-nearest``, for the instance and for every admissible parameter
    value): :math:`\gamma_{\min} \le \gamma_t \le \gamma_{\max}`, :math:`|b_t| \ge \rho |b_{t-1}|` (so
    :math:`b_t \ne 0` for all :math:`t` when :math:`b_0 \ne 0`), the guard never acts, and :math:`\gamma_t` is
    the gain nearest to ``nominal`` among those with :math:`|b_t(\gamma)| \ge \rho_{select} |b_{t-1}|`. Not
    guaranteed: a uniform lower bound on :math:`|b_t|` (it may shrink by the factor :math:`\rho` at every
    step; claim ``gain-no-uniform``).

    Guarantee in IEEE-754 floating point (binary64 as CasADi and the double C build
    evaluate it, binary32 in the float C build, both without fused multiply-add): for every
    input (any finite :math:`b_{t-1} \ne 0`, subnormal included, any other inputs, even non-finite
    ones), the law's :math:`b_t` satisfies :math:`b_t \ne 0` and :math:`|b_t| \ge \rho |b_{t-1}|` exactly (as
    real numbers), and :math:`\gamma_t` lies in :math:`[\gamma_{\min}, \gamma_{\max}]`; :math:`b_t` may be
    infinite only when the step overflowed, which the law reports (claims ``gain-12-fp64``,
    ``gain-12-fp32``: z3's floating-point theory on the guard's operations). Where rounding or
    underflow makes the computed :math:`b_t` fail the test (e.g. :math:`f_0/\|w\|^2` underflowing),
    :math:`b_t = b_{t-1}`: the :math:`b` component of that step is not updated.

    Parameters
    ----------
    nominal : float
        The preferred gain, in :math:`[\gamma_{\min}, \gamma_{\max}]`.
    gamma_min, gamma_max : float
        The range (25), :math:`0 < \gamma_{\min} \le \gamma_{\max} < 2`.
    rho : float
        The promised ratio, :math:`2^{-12} \le \rho < \rho_{\max}`, with room for the floating-point test
        (:math:`\rho_{test} < \rho_{select}`, i.e. :math:`\rho` not within about 0.06 % of :math:`\rho_{\max}`).

    Attributes
    ----------
    rho_test : float
        The ratio of the exact test (:func:`rho_test_of`).

    Raises
    ------
    ParameterTypeError
        A parameter is not a real number.
    NonFiniteError
        A parameter is NaN or infinite.
    ValidationError
        A parameter outside its admissible range (the message names it): ``gamma_min`` or
        ``gamma_max`` outside :math:`(0, 2)`, :math:`\gamma_{\min} > \gamma_{\max}`, ``nominal`` outside
        :math:`[\gamma_{\min}, \gamma_{\max}]`, ``rho`` outside :math:`(0, \rho_{\max})`, below :math:`2^{-12}`
        or too close to :math:`\rho_{\max}`.

    Examples
    --------
    With :math:`b_{t-1} = 1` and :math:`c_t = -1` the nominal gain 1 would put :math:`b_t` on 0; the policy
    takes the lower edge :math:`\gamma_0 (1 - \rho_{select})` of the forbidden interval instead:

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
    rho_test: float = field(init=False, repr=False, compare=False)
    quotient_floor: float = field(init=False, repr=False, compare=False)
    PARAMETERS = ("nominal", "gamma_min", "gamma_max", "rho", "rho_test", "quotient_floor")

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
        if rho < RHO_MIN:
            raise ValidationError("rho", f"rho >= 2^-12 = {RHO_MIN:.6g} (the floating-point test needs rho |b| "
                                  "normal)", self.rho)
        object.__setattr__(self, "rho", rho)
        object.__setattr__(self, "rho_test", rho_test_of(rho))
        object.__setattr__(self, "quotient_floor", quotient_floor_of(self.rho_select, hi))
        if not self.rho_test < self.rho_select:
            raise ValidationError("rho", f"rho with room below rho_max = {rmax:.6g} for the floating-point test "
                                  f"(rho_test = {self.rho_test!r} < rho_select = {self.rho_select!r})", self.rho)

    @property
    def guarantee(self) -> float:
        r""":math:`\rho`: the policy promises :math:`|b_t| \ge \rho |b_{t-1}|` (12)."""
        return self.rho

    @property
    def selection_ratio(self):
        r""":math:`\rho_{select}`: :math:`\gamma_t` is the gain nearest to ``nominal`` with
        :math:`|b_t(\gamma)| \ge \rho_{select} |b_{t-1}|` (or ``nominal`` itself when it passes the test)."""
        return self.rho_select

    @property
    def rho_max(self):
        r""":math:`(\gamma_{\max} - \gamma_{\min}) / (\gamma_{\max} + \gamma_{\min})`: the supremum of admissible
        :math:`\rho`."""
        return (self.gamma_max - self.gamma_min) / (self.gamma_max + self.gamma_min)

    @property
    def rho_select(self):
        r"""The :math:`\rho` used to place the edge: :math:`\rho` + ``SELECT_MARGIN`` :math:`(\rho_{\max} - \rho)`."""
        return self.rho + SELECT_MARGIN * (self.rho_max - self.rho)

    def parameter_conditions(self) -> list:
        r"""The validation rules as conditions on the parameters (:math:`\rho_{test}` a parameter of its own).

        :math:`0 < \gamma_{\min} \le \gamma_{\max} < 2`, :math:`\gamma_{\min} \le \text{nominal} \le \gamma_{\max}`,
        :math:`2^{-12} \le \rho < \rho_{\max}` and :math:`\rho < \rho_{test} < \rho_{select}`.
        """
        return [0 < self.gamma_min, self.gamma_min <= self.gamma_max, self.gamma_max < 2,
                self.gamma_min <= self.nominal, self.nominal <= self.gamma_max,
                RHO_MIN <= self.rho, self.rho < self.rho_max,
                self.rho < self.rho_test, self.rho_test < self.rho_select,
                0 < self.quotient_floor, self.quotient_floor * self.gamma_max <= 1 - self.rho_select]

    def proof_cases(self, b_prev: cs.SX, c: cs.SX) -> list:
        r"""The bounded quotient's two branches, :math:`|c_t| \ge q |b_{t-1}|` or not (:meth:`select`)."""
        return [_abs(c) >= _abs(b_prev) * self.quotient_floor]

    def accepts(self, b_prev: cs.SX, b_next: cs.SX) -> cs.SX:
        r"""The exact floating-point test :math:`|b_{next}| \ge \rho_{test} |b_{t-1}|` (and :math:`b_{next} \ne 0`).

        Both sides are scaled by :math:`2^{64}` (exact: a power of two) when :math:`|b_{t-1}| < 2^{-60}`,
        :math:`|b_{next}|` first capped at 1 (which passes the test anyway there), so the one rounded
        operation, :math:`\mathrm{fl}(\rho_{test} A)`, has a normal result for every nonzero :math:`b_{t-1}`
        (:math:`\rho \ge 2^{-12}`) and no product overflows; then :math:`\mathrm{fl}(\rho_{test} A) \ge \rho A`
        and the test implies :math:`|b_{next}| \ge \rho |b_{t-1}|` exactly, in binary64 and binary32. NaN fails
        the test. In exact arithmetic it is :math:`|b_{next}| \ge \rho_{test} |b_{t-1}|` and
        (:math:`b_{next} \ne 0` or :math:`b_{t-1} = 0`).
        """
        a, an = _abs(b_prev), _abs(b_next)
        small = a < SMALL_B
        capped = cs.if_else(an > 1, 1, an)  # NaN stays NaN
        big_a, big_an = cs.if_else(small, a * SCALE, a), cs.if_else(small, capped * SCALE, an)
        return cs.logic_and(big_an >= self.rho_test * big_a, cs.logic_or(b_next != 0, b_prev == 0))

    def accepted_floor(self, b_prev: cs.SX) -> cs.SX:
        r""":math:`F = \mathrm{fl}(\rho_{test} |b_{t-1}|)`, or 0 where :math:`|b_{t-1}| < 2^{-60}` (there
        :meth:`accepts` scales).

        An accepted :math:`X` has :math:`|X| \ge F` (the test, and rounding is monotone), and
        :math:`F \le |b_{t-1}|` (:math:`\rho_{test} < 1`), so :math:`|b_t| \ge F` for the stored :math:`b_t` either
        way: proved in binary64
        and binary32 with the guarantee (claims gain-12-fp64/fp32).
        """
        a = _abs(b_prev)
        return cs.if_else(a < SMALL_B, 0, self.rho_test * a)

    def select(self, b_prev: cs.SX, c: cs.SX, b_next: Callable[[object], cs.SX]) -> cs.SX:
        r""":math:`\gamma_t`: ``nominal`` when ``b_next(nominal)`` passes :meth:`accepts`, else an edge; clamped.

        The edges are :math:`\gamma_0 (1 \mp \rho_{select})`, :math:`\gamma_0 = -b_{t-1}/c_t`; the lower one is
        taken when it is :math:`\ge \gamma_{\min}` and either the upper one exceeds :math:`\gamma_{\max}` or the
        lower one is at least as near to ``nominal``, otherwise the upper one. :math:`c_t = 0` is
        always safe (the division is guarded so the unused branch stays finite). The edge is
        clamped to :math:`[\gamma_{\min}, \gamma_{\max}]`: nothing changes in exact arithmetic (proved), and
        :math:`\gamma_t` stays in range under rounding (a NaN edge fails the comparison and becomes
        :math:`\gamma_{\min}`; ``nominal`` is in range by validation).
        """
        gn, gmin, gmax = self.nominal, self.gamma_min, self.gamma_max
        rs = self.rho_select
        keep_nominal = self.accepts(b_prev, b_next(gn))
        # gamma0 = -b_{t-1}/c_t, the gain that would put b_t on zero, with the divisor's
        # magnitude raised to q |b_{t-1}| where |c_t| is smaller: there |gamma0| > 1/q >=
        # gamma_max / (1 - rho_select), so both quotients give the same clamped edge
        # (gamma_max for gamma0 > 0, gamma_min for gamma0 < 0), and the quotient stays
        # bounded by 1/q: no division overflows. c_t = 0 (then b_t = b_{t-1} passes the test
        # and the edge is not used) divides by 1, as a NaN c_t does.
        mag = _abs(c)
        floor = _abs(b_prev) * self.quotient_floor
        mag = cs.if_else(mag >= floor, mag, floor)
        gamma0 = -b_prev / cs.if_else(c < 0, -mag, cs.if_else(c > 0, mag, 1))
        lo = gamma0 * (1 - rs)
        hi = gamma0 * (1 + rs)
        # take the lower edge when it is admissible and either the upper one is not or the
        # lower one is at least as near to the nominal gain; otherwise the upper edge
        lo_ok = lo >= gmin
        hi_ok = hi <= gmax
        take_lo = cs.logic_and(lo_ok, cs.logic_or(cs.logic_not(hi_ok), (gn - lo) <= (hi - gn)))
        edge = cs.if_else(take_lo, lo, hi)
        edge = cs.if_else(edge >= gmin, edge, gmin)  # a NaN edge fails the test: gamma_min
        edge = cs.if_else(edge <= gmax, edge, gmax)
        return cs.if_else(keep_nominal, gn, edge)

    def expression(self, b_prev: cs.SX, c: cs.SX) -> cs.SX:
        r""":meth:`select` with :math:`b_t(\gamma) = b_{t-1} + \gamma c_t` (for a law that passes no ``b_next``)."""
        return self.select(b_prev, c, lambda gamma: b_prev + gamma * c)
