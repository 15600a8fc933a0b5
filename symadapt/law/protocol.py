r"""The protocol every estimator law satisfies, and the one result type of its step.

A law is a pure map of CasADi expressions, in the style of (20),

.. math::

    (\mathrm{estimate}_{t-1}, \chi_{t-1}, g_t, y_t) \mapsto \mathrm{estimate}_t \text{ and diagnostics}

whose state starts with the estimate layout of (19), :math:`[\theta_1, \dots, \theta_d, b, D, \varepsilon]`
(docs/conventions.md), optionally followed by law-specific entries (the covariance of RLS,
the integrator of a fixed-gain controller). Subclass :class:`EstimatorLaw`, implement
:meth:`EstimatorLaw.expressions` (compose it from :mod:`symadapt.law.terms`), and the law
runs through :func:`symadapt.simulate`, :func:`symadapt.simulate_batch`, the generated C
and the checks of ``proofs_checks`` without being registered anywhere.

Two more hooks let a law change the controller half of the loop
(:class:`symadapt.controller.Controller`): :meth:`EstimatorLaw.controller_expressions`
(the update as the controller sees it, with the set-point) and
:meth:`EstimatorLaw.control` (default: the certainty-equivalence control (11)).
"""

from __future__ import annotations

import abc
import copy
from dataclasses import dataclass
from functools import cached_property

import casadi as cs
import numpy as np

from .. import _validate as v
from ..errors import NumericalOverflowError, ShapeError, ValidationError
from . import terms

#: inputs of a law's step Function, in order
INPUTS = ("estimate", "chi", "g", "y")
#: outputs every law's ``expressions`` provides, in the order of its step Function
EXPRESSION_KEYS = ("estimate_next", "gamma", "ebar", "f0", "D0", "active", "norm2")
#: diagnostics of a step (every output but the new estimate)
DIAGNOSTICS = EXPRESSION_KEYS[1:]
#: the diagnostics that have a value at t = 0, where there is no update (ebar_0 and the
#: normalization need chi_{-1}, which does not exist: they are NaN in results)
INITIAL_DIAGNOSTICS = ("gamma", "f0", "D0", "active")


@dataclass(frozen=True)
class LawStep:
    r"""One evaluated step of a law (numeric); returned by every law's ``step``.

    Attributes
    ----------
    estimate : numpy.ndarray
        The new state: the estimate :math:`[\theta, b, D, \varepsilon]` (19) and any extra entries.
    gamma : float
        :math:`\gamma_t` (25) (0 for a law that does not adapt).
    ebar : float
        The identification error :math:`\bar e_t` (16).
    f0 : float
        The dead-zone output (15) (:math:`|\bar e_t|` for the baseline laws without a dead zone, 0
        for a fixed-gain controller).
    D0 : float
        The dead-zone size (21) (0 for laws without a dead zone).
    active : bool
        True when the law reports an update (:math:`f_0 \ne 0` for the dead-zone laws, :math:`\bar e_t \ne 0`
        for the laws without one), False inside the dead zone.
    norm2 : float
        The normalization of the update: :math:`\|w_t\|^2` (20) for the paper's law (its printed
        form for printed variants), :math:`1 + \|\chi\|^2` for the gradient laws, the RLS
        denominator, 1 for a law that does not normalize.
    """

    estimate: np.ndarray
    gamma: float
    ebar: float
    f0: float
    D0: float
    active: bool
    norm2: float

    @property
    def in_dead_zone(self) -> bool:
        """True when the step did not move the estimate."""
        return not self.active


class EstimatorLaw(abc.ABC):
    r"""Abstract estimator law on the conventions of docs/conventions.md.

    Subclasses set ``d`` (number of basis functions) and implement :meth:`expressions`.
    ``n_extra`` (default 0) is the number of state entries after :math:`[\theta, b, D, \varepsilon]`.
    A law that uses a gain policy (25) keeps it in ``gain`` (a
    :class:`symadapt.gain.GainPolicy`); the checks read it from there.

    Attributes
    ----------
    d : int
        Number of basis functions.
    label : str
        A short name used in tables (and, made a C identifier, in :attr:`function_name`).
    requires : tuple of str
        The prior knowledge the law needs (shown in tables).

    Examples
    --------
    A law of one's own runs through :func:`symadapt.simulate` unregistered; this one never
    adapts:

    >>> import casadi as cs
    >>> import symadapt as sa
    >>> from symadapt.law import terms
    >>> class Frozen(sa.EstimatorLaw):
    ...     label = "frozen"
    ...     def __init__(self, d):
    ...         self.d = d
    ...     def expressions(self, estimate, chi, g, y):
    ...         ebar = terms.identification_error(terms.parameters(estimate, self.d), chi, y)
    ...         zero = cs.SX(0)
    ...         return dict(estimate_next=estimate, gamma=zero, ebar=ebar, f0=zero, D0=zero, active=zero,
    ...                     norm2=cs.SX(1))
    >>> ex = sa.paper_example(steps=10)
    >>> r = sa.simulate(ex.plant, Frozen(1), ex.scenario, ex.initial)
    >>> r.status, bool((r.estimate == ex.initial).all()), float(r.gamma[0])
    ('completed 10 steps', True, 0.0)
    """

    d: int
    label: str = "law"
    requires: tuple[str, ...] = ()

    # -- layout ----------------------------------------------------------------------------
    @property
    def n_extra(self) -> int:
        r"""Number of law-specific state entries after :math:`[\theta, b, D, \varepsilon]`."""
        return 0

    @property
    def n_estimate(self) -> int:
        """Length of the law's state: d + 3 + n_extra."""
        return self.d + 3 + self.n_extra

    @property
    def nominal_gain(self) -> float:
        r""":math:`\gamma_0` reported at t = 0 (no update): ``gain.nominal``, or 0 for a law without ``gain``.

        Override where the law has a gain of another kind.
        """
        gain = getattr(self, "gain", None)
        return float(gain.nominal) if gain is not None else 0.0

    # -- the expressions ---------------------------------------------------------------------
    @abc.abstractmethod
    def expressions(self, estimate: cs.SX, chi: cs.SX, g: cs.SX, y: cs.SX) -> dict[str, cs.SX]:
        r"""The update as CasADi expressions.

        Parameters
        ----------
        estimate : casadi.SX
            The state at t - 1 (length :attr:`n_estimate`).
        chi : casadi.SX
            :math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]` (18), length d + 1.
        g : casadi.SX
            The known bound :math:`g_t \ge 0` (7).
        y : casadi.SX
            The output :math:`y_t`.

        Returns
        -------
        dict
            Expressions for every key of :data:`EXPRESSION_KEYS`.
        """

    def dead_zone_size(self, estimate: cs.SX, g: cs.SX) -> cs.SX:
        """D0 as the law defines it, reported at t = 0 where there is no update (default 0).

        Parameters
        ----------
        estimate : casadi.SX
            The state at t = 0.
        g : casadi.SX
            g_0.

        Returns
        -------
        casadi.SX
            The scalar :math:`D_0(0)`: ``casadi.SX(0)`` unless a law overrides it.
        """
        return cs.SX(0)

    def initial_expressions(self, estimate: cs.SX, g: cs.SX) -> dict[str, cs.SX]:
        r"""The diagnostics at t = 0, where there is no update (docs/conventions.md).

        Keys :data:`INITIAL_DIAGNOSTICS`: :math:`\gamma_0` the nominal gain, :math:`f_0 = 0`, inactive,
        :math:`D_0(0)` from :meth:`dead_zone_size`. (:math:`\bar e_0` does not exist: there is no
        :math:`\chi_{-1}`.)

        Parameters
        ----------
        estimate : casadi.SX
            The initial state.
        g : casadi.SX
            g_0.

        Returns
        -------
        dict of str to casadi.SX
            ``gamma`` (:attr:`nominal_gain`), ``f0`` (0), ``D0`` and ``active`` (0).
        """
        return dict(gamma=cs.SX(self.nominal_gain), f0=cs.SX(0), D0=self.dead_zone_size(estimate, g),
                    active=cs.SX(0))

    def controller_expressions(self, estimate: cs.SX, chi: cs.SX, g: cs.SX, y: cs.SX,
                               ystar_next: cs.SX) -> dict[str, cs.SX]:
        """The update as the controller runs it (with the set-point at hand).

        Default: :meth:`expressions` (the set-point is not used). A law whose state holds
        controller memory (an integrator of y - y*) overrides this.

        Parameters
        ----------
        estimate, chi, g, y : casadi.SX
            As for :meth:`expressions`.
        ystar_next : casadi.SX
            :math:`y^*_{t+1}`, the target the control :math:`u_t` steers the next output to.

        Returns
        -------
        dict
            Expressions for every key of :data:`EXPRESSION_KEYS`.
        """
        return self.expressions(estimate, chi, g, y)

    def control_floor(self, estimate: cs.SX) -> cs.SX | None:
        r""":math:`F \le |b_t|` for every step from the state ``estimate`` at t - 1, or None (the default).

        The controller passes it to :meth:`control` as ``b_floor`` when the method takes
        that keyword (an override with the four positional arguments keeps its own
        division). The control then divides by :math:`b_t` written as :math:`\pm\max(|b_t|, F)`, the same
        value, whose distance from zero a static analyser sees (``make analyze``;
        :func:`terms.certainty_equivalence`).
        """
        return None

    def control(self, estimate: cs.SX, phi_x: cs.SX, x: cs.SX, ystar_next: cs.SX, *,
                b_floor: cs.SX | None = None) -> tuple[cs.SX, cs.SX]:
        r""":math:`u_t` from the state at t: default the certainty-equivalence control (11).

        Parameters
        ----------
        estimate : casadi.SX
            The state at t.
        phi_x : casadi.SX
            :math:`\phi(x_t)`.
        x : casadi.SX
            :math:`x_t = [y_t, \dots, y_{t-N+1}]`.
        ystar_next : casadi.SX
            :math:`y^*_{t+1}`, the target of the next output.
        b_floor : casadi.SX, optional
            :meth:`control_floor` of the state at t - 1 (given only when it is not None).

        Returns
        -------
        u, singular : casadi.SX
            The control and the flag that it is undefined (see :func:`terms.certainty_equivalence`).
            The default reads :math:`\theta_t` = ``estimate[:d]`` and :math:`b_t` = ``estimate[d]``; ``x`` is
            not used.
        """
        d = self.d
        return terms.certainty_equivalence(estimate[:d], estimate[d], phi_x, ystar_next, b_floor=b_floor)

    # -- derived forms -------------------------------------------------------------------------
    def __getstate__(self) -> dict:
        """Pickle (and deep-copy) the law's parameters only: its symbols and Functions, cached
        on first use, are CasADi objects that do not pickle and are rebuilt on demand."""
        cached = _cached_names(type(self))
        return {k: v for k, v in self.__dict__.items() if k not in cached}

    def copy_with(self, **changes) -> EstimatorLaw:
        """A shallow copy of the law with the attributes ``changes`` set, and none of its caches.

        The copy has the same class, so its own code (overridden methods included) builds
        its symbols and Functions again from its attributes on first use. The attributes are
        set even on a frozen dataclass and are not validated: this is how the checks put a
        free symbol in the place of the gain (:func:`with_gain`) or build the law at another
        d (``proofs_checks.dimfree``). A law of fixed configuration is better built anew
        (``dataclasses.replace``, which validates).

        Parameters
        ----------
        **changes
            New values of existing attributes, by name.

        Returns
        -------
        EstimatorLaw
            The copy; the law itself is unchanged.

        Raises
        ------
        ValidationError
            A name in ``changes`` that is not an attribute of the law.

        Examples
        --------
        >>> import symadapt as sa
        >>> law = sa.AdaptiveLaw(1)
        >>> twin = law.copy_with(d=2)
        >>> twin.d, twin.casadi_function().size1_in(1), law.casadi_function().size1_in(1)
        (2, 3, 2)
        """
        for name in changes:
            if not hasattr(self, name):
                raise ValidationError(name, f"an attribute of {type(self).__name__}", "an unknown name")
        twin = copy.copy(self)
        for name, value in changes.items():
            object.__setattr__(twin, name, value)
        for name in _cached_names(type(self)):
            twin.__dict__.pop(name, None)
        return twin

    @cached_property
    def symbols(self) -> dict[str, cs.SX]:
        """The input symbols ``estimate, chi, g, y`` of the step Function, by name (built once)."""
        return dict(estimate=cs.SX.sym("estimate", self.n_estimate), chi=cs.SX.sym("chi", self.d + 1),
                    g=cs.SX.sym("g"), y=cs.SX.sym("y"))

    @property
    def function_name(self) -> str:
        """Name of the step Function (a C identifier): :attr:`label`, non-alphanumerics as ``_``, + ``_update``."""
        return "".join(ch if ch.isalnum() else "_" for ch in self.label) + "_update"

    @cached_property
    def _function(self) -> cs.Function:
        sym = self.symbols
        out = self.expressions(**sym)
        missing = [k for k in EXPRESSION_KEYS if k not in out]
        if missing:
            raise ShapeError("law", f"{type(self).__name__}.expressions returning every key of {EXPRESSION_KEYS}",
                             f"missing {missing}")
        exprs = [cs.SX(out[k]) for k in EXPRESSION_KEYS]
        if exprs[0].shape != (self.n_estimate, 1):
            raise ShapeError("law", f"estimate_next of length n_estimate = {self.n_estimate}",
                             f"an expression of shape {exprs[0].shape}")
        for k, e in zip(EXPRESSION_KEYS[1:], exprs[1:]):
            if e.numel() != 1:
                raise ShapeError("law", f"a scalar {k}", f"an expression of shape {e.shape}")
        return cs.Function(self.function_name, [sym[k] for k in INPUTS], exprs, list(INPUTS), list(EXPRESSION_KEYS))

    def casadi_function(self) -> cs.Function:
        """The CasADi Function of one step: (estimate, chi, g, y) -> :data:`EXPRESSION_KEYS`.

        Built once from :meth:`expressions` on :attr:`symbols` and cached.

        Returns
        -------
        casadi.Function
            Named :attr:`function_name`, with named inputs and outputs (docs/conventions.md).

        Raises
        ------
        ShapeError
            :meth:`expressions` misses a key, returns an ``estimate_next`` not of length
            :attr:`n_estimate`, or a non-scalar diagnostic.
        """
        return self._function

    @cached_property
    def _initial_function(self) -> cs.Function:
        est, g = cs.SX.sym("estimate", self.n_estimate), cs.SX.sym("g")
        out = self.initial_expressions(est, g)
        return cs.Function(f"{self.function_name}_initial", [est, g], [cs.SX(out[k]) for k in INITIAL_DIAGNOSTICS],
                           ["estimate", "g"], list(INITIAL_DIAGNOSTICS))

    def initial_function(self) -> cs.Function:
        """The CasADi Function of the t = 0 diagnostics: (estimate, g) -> :data:`INITIAL_DIAGNOSTICS`.

        Built once from :meth:`initial_expressions` and cached.

        Returns
        -------
        casadi.Function
            Named ``f"{function_name}_initial"``.
        """
        return self._initial_function

    def step(self, estimate, chi, g, y) -> LawStep:
        r"""Evaluate one step numerically (pure: no state is kept).

        Parameters
        ----------
        estimate : array_like
            The state at t - 1 (length :attr:`n_estimate`).
        chi : array_like
            :math:`\chi_{t-1}` (length d + 1).
        g : float
            :math:`g_t \ge 0`.
        y : float
            :math:`y_t`.

        Returns
        -------
        LawStep
            The new state and the step's diagnostics.

        Raises
        ------
        ParameterTypeError
            An input that is not real.
        ShapeError
            ``estimate`` or ``chi`` of the wrong length (or a malformed :meth:`expressions`,
            see :meth:`casadi_function`).
        NonFiniteError
            An input holding NaN or infinity.
        NumericalOverflowError
            Every input finite but an output is not (an overflow in double precision, e.g.
            :math:`g_t = 10^{155}` makes :math:`\|w_t\|^2` infinite): never a silent no-update or an infinity.
        ValidationError
            ``g < 0``.

        Examples
        --------
        >>> import symadapt as sa
        >>> st = sa.AdaptiveLaw(1).step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)
        >>> st.active, st.norm2, st.estimate.round(6).tolist()    # ||w||^2 = 1 + 1.25 + 4
        (True, 6.25, [0.628, 2.064, 0.556, 0.228])
        """
        estimate = v.finite_array("estimate", estimate, shape=(self.n_estimate,))
        chi = v.finite_array("chi", chi, shape=(self.d + 1,))
        g = v.real_scalar("g", g)
        if g < 0:
            raise ValidationError("g", "a non-negative bound g_t >= 0 (7)", g)
        y = v.real_scalar("y", y)
        res = self._function(estimate=estimate, chi=chi, g=g, y=y)
        bad = [k for k in EXPRESSION_KEYS if not np.all(np.isfinite(np.array(res[k], float)))]
        if bad:
            _overflow(bad, estimate=estimate, chi=chi, g=g, y=y)
        return LawStep(estimate=np.array(res["estimate_next"]).ravel(), gamma=float(res["gamma"]),
                       ebar=float(res["ebar"]), f0=float(res["f0"]), D0=float(res["D0"]),
                       active=bool(float(res["active"])), norm2=float(res["norm2"]))

    def describe(self) -> str:
        """A one-line, reproducible description (used in generated code and reports).

        Returns
        -------
        str
            ``repr(self)`` when the class defines a repr (a dataclass does), else the class
            name with d, the state length and the gain policy's description.
        """
        if type(self).__repr__ is not object.__repr__:
            return repr(self)
        gain = getattr(self, "gain", None)
        return (f"{type(self).__name__}(d={self.d}, n_estimate={self.n_estimate}"
                + (f", gain={gain.describe()}" if gain is not None else "") + ")")

    # -- initial states ----------------------------------------------------------------------
    def extend_initial(self, initial) -> np.ndarray:
        r"""The full initial state from an initial estimate :math:`[\theta, b, D, \varepsilon]` (d + 3).

        The law's extra entries are appended (zeros by default; a law overrides
        ``_initial_extra``, as RLS does with :math:`P_0 = p_0 I`). Nothing but finiteness and the
        last axis is checked: use :meth:`check_initial` for the admissibility of :math:`b, D, \varepsilon`.

        Parameters
        ----------
        initial : array_like
            A (d + 3,) estimate or a (B, d + 3) array of them; a full state (last axis of
            length :attr:`n_estimate`) is returned unchanged.

        Returns
        -------
        numpy.ndarray
            The float64 state(s), last axis of length :attr:`n_estimate`.

        Raises
        ------
        ParameterTypeError, NonFiniteError
            ``initial`` is not a finite real array.
        ShapeError
            The last axis is neither d + 3 nor :attr:`n_estimate`.
        """
        arr = v.finite_array("initial", initial)
        if arr.shape[-1] == self.n_estimate:
            return arr
        if arr.shape[-1] != self.d + 3:
            raise ShapeError("initial",
                             f"an estimate of length d + 3 = {self.d + 3} or a full state of length {self.n_estimate}",
                             f"shape {arr.shape}")
        extra = np.broadcast_to(self._initial_extra(arr), arr.shape[:-1] + (self.n_extra,))
        return np.concatenate([arr, extra], axis=-1)

    def _initial_extra(self, initial: np.ndarray) -> np.ndarray:
        return np.zeros(self.n_extra)

    def check_extra(self, name: str, extra: np.ndarray, where: str = "") -> None:
        r"""Validate the law-specific part of an initial state; the default accepts any finite values.

        Called by :meth:`check_initial` for each row of a law with extra state.

        Parameters
        ----------
        name : str
            The parameter name for the error message.
        extra : numpy.ndarray
            The entries after :math:`[\theta, b, D, \varepsilon]` (already checked finite).
        where : str
            A suffix naming the row of a batch, e.g. ``" (row 2)"``.

        Raises
        ------
        ValidationError
            In an override, when the entries are not admissible.
        """
        return None

    def check_initial(self, initial, name: str = "initial", *, batch: bool = False) -> np.ndarray:
        r"""Validate an initial estimate :math:`[\theta, b, D, \varepsilon]` (:math:`b \ne 0` and not subnormal,
        :math:`D \ge 0`, :math:`\varepsilon \ge 0`).

        With ``batch`` also a (B, d + 3) array of them. For a law with a longer state the
        law's extra entries follow; an estimate of length d + 3 is extended by
        :meth:`extend_initial`, and the extra entries of every row are checked by
        :meth:`check_extra`.

        Parameters
        ----------
        initial : array_like
            The estimate, or the full state of length :attr:`n_estimate`.
        name : str
            The parameter name used in error messages.
        batch : bool
            Also accept a 2-D array of one estimate per row.

        Returns
        -------
        numpy.ndarray
            The full initial state(s), float64.

        Raises
        ------
        ParameterTypeError
            ``initial`` is not an array of real numbers.
        ShapeError
            The wrong number of dimensions or the wrong length.
        NonFiniteError
            NaN or infinity.
        ValidationError
            :math:`b_0 = 0` (12), :math:`b_0` subnormal (:math:`|b_0| < 2.2 \cdot 10^{-308}`), :math:`D_0 < 0` or
            :math:`\varepsilon_0 < 0`, or extra state refused by
            :meth:`check_extra`; the message names ``name`` and, for a batch, the row.

        Examples
        --------
        >>> import symadapt as sa
        >>> sa.AdaptiveLaw(1).check_initial([1.5, 0.0, 0.0, 0.0])  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        symadapt.errors.ValidationError: initial: expected a nonzero initial b_0 (12), received ...
        """
        d = self.d
        arr = v.finite_array(name, initial)
        extra = self.n_estimate != d + 3
        if extra and arr.ndim in ((1, 2) if batch else (1,)) and arr.shape[-1] == d + 3:
            arr = self.extend_initial(arr)
        if arr.ndim not in ((1, 2) if batch else (1,)) or arr.shape[-1] != self.n_estimate:
            want = f"[theta_1..theta_{d}, b, D, eps] of length d + 3 = {d + 3}"
            if extra:
                want += f" (or the full state of length {self.n_estimate})"
            raise ShapeError(name, want + (" (or a (B, d + 3) array)" if batch else ""),
                             f"an array of shape {arr.shape}")
        for i, row in enumerate(np.atleast_2d(arr)):
            where = "" if arr.ndim == 1 else f" (row {i})"
            if row[d] == 0.0:
                raise ValidationError(name, f"a nonzero initial b_0{where} (12)", row[d])
            if abs(row[d]) < _TINY:
                raise ValidationError(name, f"a normal (not subnormal) initial b_0{where}, |b_0| >= {_TINY!r} "
                                      "(u_0 = (11) would overflow)", row[d])
            if row[d + 1] < 0:
                raise ValidationError(name, f"a non-negative initial D_0{where}", row[d + 1])
            if row[d + 2] < 0:
                raise ValidationError(name, f"a non-negative initial eps_0{where}", row[d + 2])
            if extra:
                self.check_extra(name, row[d + 3:], where)
        return arr


#: the smallest normal double: a subnormal b_0 is refused (check_initial)
_TINY = float(np.finfo(np.float64).tiny)


def _overflow(bad: list[str], **inputs) -> None:
    """Raise :class:`NumericalOverflowError` for finite ``inputs`` whose outputs ``bad`` are
    not finite, naming the input of largest magnitude (the likely cause)."""
    name, value = max(((k, float(np.max(np.abs(np.atleast_1d(a))))) for k, a in inputs.items()),
                      key=lambda kv: kv[1])
    raise NumericalOverflowError(name, "inputs whose step is finite in double precision",
                                 f"max |{name}| = {value!r}, non-finite {', '.join(bad)}")


def with_gain(law: EstimatorLaw, gain) -> EstimatorLaw:
    r"""A copy of ``law`` (same class, same expressions) with its gain policy replaced.

    The proofs use it to put a free symbol in the place of :math:`\gamma_t` while keeping every
    other part of the law's own code, overridden methods included:
    :meth:`EstimatorLaw.copy_with` ``(gain=gain)`` (a shallow copy without its cached
    Functions and symbols, ``gain`` set even on a frozen dataclass). ``gain`` is not checked.

    Parameters
    ----------
    law : EstimatorLaw
        A law with a ``gain`` attribute.
    gain : object
        The new gain policy (a :class:`~symadapt.gain.GainPolicy`, or any object with the
        same interface).

    Returns
    -------
    EstimatorLaw
        The copy; ``law`` is unchanged.

    Raises
    ------
    ValidationError
        ``law`` has no ``gain`` attribute.

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.law import with_gain
    >>> with_gain(sa.AdaptiveLaw(1), sa.FixedGain(0.5))
    AdaptiveLaw(d=1, variant=Variant.CORRECTED, gain=FixedGain(gamma=0.5))
    """
    if not hasattr(law, "gain"):
        raise ValidationError("law", "a law with a gain policy (attribute 'gain')", type(law).__name__)
    return law.copy_with(gain=gain)


def _cached_names(kind: type) -> set[str]:
    """The attributes ``kind`` caches on first use (its ``cached_property`` attributes, inherited included)."""
    return {k for klass in kind.__mro__ for k, v in vars(klass).items() if isinstance(v, cached_property)}
