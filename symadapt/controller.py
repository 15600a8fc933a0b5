r"""The closed loop, assembled once: the adaptive controller (law + (11)) and the plant.

.. math::

    u_t = b_t^{-1} [y^*_{t+1} - \theta_t^T \phi(x_t)] \qquad (11)

:class:`Controller` is the controller half: from the measured output :math:`y_t` it forms the
regressor :math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]` (18), runs the law (15)-(24), shifts the past
outputs and computes :math:`u_t` from the new estimate. Its step Function is what the generated C
controller runs (``symadapt.codegen``) and what python-control's controller system wraps
(``symadapt.interop``). :class:`ClosedLoop` puts the plant (3) in front of it: the closed
loop's step Function *calls* the controller's, so the simulated, the proved and the
generated loop are one CasADi graph. Nothing else in the package builds a loop.

The time convention (docs/conventions.md): the plant produces :math:`y_t` from :math:`x_{t-1}`, :math:`u_{t-1}`,
:math:`v_t`, :math:`\Delta_t`; the law updates with :math:`\chi_{t-1}`, :math:`g_t`, :math:`y_t`; then :math:`u_t` uses
the new estimate
to steer :math:`y_{t+1}` to its target :math:`y^*_{t+1}` (the input ``ystar_next``). At t = 0 there is no
update: :math:`u_0` comes from (11) with the initial estimate. Hence :math:`e_t = y^*_t - y_t = -\bar e_t` for
:math:`t \ge 1`, (8) with (11) and (16), whatever the reference.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import casadi as cs
import numpy as np

from ._compiled.cache import function_key
from .basis import Basis
from .errors import ParameterTypeError, ShapeError, ValidationError
from .law.protocol import DIAGNOSTICS, INITIAL_DIAGNOSTICS, EstimatorLaw
from .plant import Plant

#: inputs and outputs of :attr:`Controller.step_function`
CONTROLLER_INPUTS = ("estimate", "x", "u", "y", "g", "ystar_next")
CONTROLLER_OUTPUTS = ("estimate_next", "x_next", "u_next", *DIAGNOSTICS, "singular")
#: inputs and outputs of :attr:`Controller.init_function`
INIT_INPUTS = ("estimate", "x", "ystar_next")
INIT_OUTPUTS = ("u", "singular")
#: the inputs of :attr:`Controller.free_step_function`: the step with phi(x_{t-1}), phi(x_t) given
FREE_INPUTS = ("estimate", "phi", "u", "y", "g", "ystar_next", "phi_next", "x_next")
#: the inputs of :attr:`Controller.free_init_function`
FREE_INIT_INPUTS = ("estimate", "phi", "x", "ystar_next")
#: inputs and outputs of :attr:`ClosedLoop.step_function`. The first three outputs are the
#: carried state, in the order of the first three inputs, so the Function chains with mapaccum.
STEP_INPUTS = ("estimate", "x", "u", "ystar_next", "v", "Delta", "g")
STEP_OUTPUTS = ("estimate_next", "x_next", "u_next", "y", "gamma", "ebar", "f0", "D0", "active", "singular")
#: inputs and outputs of :attr:`ClosedLoop.init_function` (t = 0)
START_INPUTS = ("estimate", "x", "ystar_next", "g")
START_OUTPUTS = ("u", "singular", *INITIAL_DIAGNOSTICS)


@dataclass(frozen=True)
class ActuatorLimits:
    r"""Actuator limits: :math:`u_t \in [\mathrm{lo}, \mathrm{hi}]` and :math:`|u_t - u_{t-1}| \le \mathrm{du\_max}`.

    The controller applies the limited value of (11),

    .. math::

        \begin{aligned}
        u_t = \operatorname{clip}\bigl(u_t^{(11)}, \; &\max(\mathrm{lo}, u_{t-1} - \mathrm{du\_max}), \\
        &\min(\mathrm{hi}, u_{t-1} + \mathrm{du\_max})\bigr),
        \end{aligned}

    (at t = 0 only [lo, hi]: there is no :math:`u_{t-1}`) and the estimator's regressor :math:`\chi_t` (18)
    holds that applied :math:`u_t`, so the law learns from what the plant received. A bound that
    is infinite adds nothing to the graph; a NaN control stays NaN (the run stops as without
    limits), +-inf is clipped to the finite bound.

    Parameters
    ----------
    lo, hi : float
        The range of u (default -inf, inf); lo < hi.
    du_max : float
        The largest change per step, > 0 (default inf).

    Raises
    ------
    ParameterTypeError
        A bound that is not a real number.
    ValidationError
        NaN, ``lo >= hi``, ``du_max <= 0``, ``lo = +inf`` or ``hi = -inf``.

    Examples
    --------
    >>> from symadapt.controller import ActuatorLimits
    >>> ActuatorLimits(-1.0, 1.0).limited
    True
    >>> ActuatorLimits.of(None, None) is None
    True
    """

    lo: float = -math.inf
    hi: float = math.inf
    du_max: float = math.inf

    def __post_init__(self):
        for name in ("lo", "hi", "du_max"):
            object.__setattr__(self, name, _bound(name, getattr(self, name)))
        if not self.lo < self.hi or self.lo == math.inf or self.hi == -math.inf:
            raise ValidationError("u_limits", "(lo, hi) with lo < hi", (self.lo, self.hi))
        if not self.du_max > 0:
            raise ValidationError("du_max", "a positive largest change per step (or inf)", self.du_max)

    @classmethod
    def of(cls, u_limits=None, du_max=None) -> "ActuatorLimits | None":
        """The limits of the ``u_limits=(lo, hi)`` and ``du_max=`` options, or None when neither is given.

        Parameters
        ----------
        u_limits : tuple of float, ActuatorLimits or None
            (lo, hi); an ActuatorLimits is returned as is (``du_max`` must then be None).
        du_max : float or None
            The rate limit.

        Returns
        -------
        ActuatorLimits or None

        Raises
        ------
        ParameterTypeError, ValidationError
            ``u_limits`` not a pair of numbers, or bounds refused by the class.
        """
        if isinstance(u_limits, ActuatorLimits):
            if du_max is not None:
                raise ValidationError("du_max", "None when u_limits is an ActuatorLimits (it carries its own)", du_max)
            return u_limits
        if u_limits is None and du_max is None:
            return None
        lo, hi = -math.inf, math.inf
        if u_limits is not None:
            if isinstance(u_limits, (str, bytes)) or not hasattr(u_limits, "__len__") or len(u_limits) != 2:
                raise ParameterTypeError("u_limits", "a pair (lo, hi) of numbers", u_limits)
            lo, hi = (_bound("u_limits", b) for b in u_limits)  # the option's name in the message
        return cls(lo, hi, math.inf if du_max is None else _bound("du_max", du_max))

    @property
    def limited(self) -> bool:
        """Whether any bound is finite."""
        return math.isfinite(self.lo) or math.isfinite(self.hi) or math.isfinite(self.du_max)

    def apply(self, u: cs.SX, u_prev: cs.SX | None = None) -> cs.SX:
        """The limited control: u clipped to [lo, hi], and to u_prev +- du_max when ``u_prev`` is given.

        Parameters
        ----------
        u : casadi.SX
            The control of (11).
        u_prev : casadi.SX, optional
            :math:`u_{t-1}`, the previous applied control (None at t = 0).

        Returns
        -------
        casadi.SX
            The applied control (NaN stays NaN; an infinite bound adds no operation).
        """
        lo = None if self.lo == -math.inf else cs.SX(self.lo)
        hi = None if self.hi == math.inf else cs.SX(self.hi)
        if u_prev is not None and math.isfinite(self.du_max):
            down, up = u_prev - self.du_max, u_prev + self.du_max
            lo = down if lo is None else cs.if_else(down > lo, down, lo)  # max(lo, u_{t-1} - du_max)
            hi = up if hi is None else cs.if_else(up < hi, up, hi)  # min(hi, u_{t-1} + du_max)
        if hi is not None:
            u = cs.if_else(u > hi, hi, u)
        if lo is not None:
            u = cs.if_else(u < lo, lo, u)
        return u

    def describe(self) -> str:
        """One line: ``u in [lo, hi], |du| <= du_max`` (the finite parts)."""
        parts = []
        if math.isfinite(self.lo) or math.isfinite(self.hi):
            parts.append(f"u in [{self.lo:g}, {self.hi:g}]")
        if math.isfinite(self.du_max):
            parts.append(f"|u_t - u_(t-1)| <= {self.du_max:g}")
        return ", ".join(parts) or "no limits"


def _bound(name: str, value) -> float:
    """A bound of ActuatorLimits: a real number, +-inf allowed, NaN refused."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterTypeError(name, "a real number (or +-inf)", value)
    value = float(value)
    if math.isnan(value):
        raise ValidationError(name, "a bound that is not NaN", value)
    return value


def _check_limits(limits) -> ActuatorLimits | None:
    if limits is not None and not isinstance(limits, ActuatorLimits):
        raise ParameterTypeError("limits", "a symadapt.ActuatorLimits or None", limits)
    return limits if limits is not None and limits.limited else None


def _check_law(law) -> EstimatorLaw:
    if not isinstance(law, EstimatorLaw):
        raise ParameterTypeError(
            "law", "a symadapt.AdaptiveLaw or another symadapt.EstimatorLaw (a baseline, your own)", law)
    return law


def control_expression(law: EstimatorLaw, phi_x: cs.SX, estimate: cs.SX, ystar_next: cs.SX, *,
                       x: cs.SX | None = None) -> cs.SX:
    r""":math:`u_t = b_t^{-1} [y^*_{t+1} - \theta_t^T \phi(x_t)]`   (11): ``law``'s control from the estimate at t.

    The law's :meth:`~symadapt.law.EstimatorLaw.control` hook with the ``singular`` flag
    dropped. The default hook, (11), reads :math:`\phi(x_t)` only; a law whose control reads :math:`x_t`
    itself (a fixed-gain controller) needs ``x``.

    Parameters
    ----------
    law : EstimatorLaw
        The law whose control hook is used.
    phi_x : casadi.SX
        :math:`\phi(x_t)`.
    estimate : casadi.SX
        The state at t.
    ystar_next : casadi.SX
        :math:`y^*_{t+1}`, the target of the next output.
    x : casadi.SX, optional
        :math:`x_t`, for laws whose control reads it.

    Returns
    -------
    casadi.SX
        :math:`u_t` (guarded at :math:`b_t = 0`, see :func:`symadapt.law.terms.certainty_equivalence`).

    Raises
    ------
    ParameterTypeError
        ``law`` is not an EstimatorLaw.
    """
    return _check_law(law).control(estimate, phi_x, x, ystar_next)[0]


class _Dimensions:
    """N and the state length of a loop part holding ``basis`` and ``law``."""

    basis: Basis
    law: EstimatorLaw

    @property
    def N(self) -> int:
        """Number of past outputs in x."""
        return self.basis.N

    @property
    def n_estimate(self) -> int:
        """Length of the law's state."""
        return self.law.n_estimate


def _takes_floor(law: EstimatorLaw) -> bool:
    """Whether ``law.control`` accepts the keyword ``b_floor`` (the base class's does)."""
    try:
        params = inspect.signature(law.control).parameters
    except (TypeError, ValueError):
        return False
    return "b_floor" in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


class Controller(_Dimensions):
    r"""The adaptive controller: a basis :math:`\phi` (2) and a law, as CasADi Functions of one step.

    From :math:`x_{t-1}`, :math:`u_{t-1}` and the measured :math:`y_t` it forms :math:`\chi_{t-1}` (18), runs the law's
    update, shifts the past outputs to :math:`x_t` and computes :math:`u_t` from the new estimate (11).
    Its Functions are the ones the generated C and the python-control controller run.

    Parameters
    ----------
    basis : Basis
        The basis the law's regressor is built from.
    law : EstimatorLaw
        The estimator (``law.d`` must equal ``basis.d``).
    limits : ActuatorLimits, optional
        Actuator limits: :math:`u_t` is the limited value of (11), and :math:`\chi_t` (18) holds it.

    Raises
    ------
    ParameterTypeError
        ``basis`` is not a Basis, ``law`` is not an EstimatorLaw or ``limits`` not an
        ActuatorLimits.
    ShapeError
        ``law.d != basis.d``.

    Examples
    --------
    >>> import symadapt as sa
    >>> ctrl = sa.Controller(sa.Basis.paper(), sa.AdaptiveLaw(1))
    >>> ctrl.init_function(estimate=[1.5, 0.5, 0.0, 0.0], x=[0.0], ystar_next=1.0)["u"]   # (1 - 0) / 0.5
    DM(2)
    """

    def __init__(self, basis: Basis, law: EstimatorLaw, *, limits: ActuatorLimits | None = None):
        if not isinstance(basis, Basis):
            raise ParameterTypeError("basis", "a symadapt.Basis", basis)
        law = _check_law(law)
        if basis.d != law.d:
            raise ShapeError("basis", f"a basis with d = {law.d} functions (the law's)", f"d = {basis.d}")
        self._set(basis, law, _check_limits(limits))

    def _set(self, basis: Basis, law: EstimatorLaw, limits: ActuatorLimits | None) -> None:
        self.basis = basis
        self.law = law
        self.limits = limits

    @classmethod
    def _of_checked(cls, basis: Basis, law: EstimatorLaw, limits: ActuatorLimits | None) -> Controller:
        """The controller of parts already checked (:func:`_checked_loop`): nothing is checked again."""
        self = cls.__new__(cls)
        self._set(basis, law, limits)
        return self

    def expressions(self, estimate: cs.SX, x: cs.SX, u: cs.SX, y: cs.SX, g: cs.SX, ystar_next: cs.SX) -> dict:
        r"""One controller step t-1 -> t as expressions (keys :data:`CONTROLLER_OUTPUTS`).

        :math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]` (18); the law's
        :meth:`~symadapt.law.EstimatorLaw.controller_expressions` (for the paper's law
        (15)-(24)); :math:`x_t` = :meth:`Basis.shift` :math:`(x_{t-1}, y_t)`; :math:`u_t` and ``singular`` from the
        law's :meth:`~symadapt.law.EstimatorLaw.control` with the new estimate (11), limited
        by :attr:`limits` when given (:meth:`ActuatorLimits.apply` with :math:`u_{t-1}`).

        Parameters
        ----------
        estimate : casadi.SX
            The law's state at t - 1 (length :attr:`n_estimate`).
        x : casadi.SX
            :math:`x_{t-1} = [y_{t-1}, \dots, y_{t-N}]`.
        u : casadi.SX
            :math:`u_{t-1}`.
        y : casadi.SX
            The measured output :math:`y_t`.
        g : casadi.SX
            The known bound :math:`g_t` (7).
        ystar_next : casadi.SX
            :math:`y^*_{t+1}`, the target :math:`u_t` steers the next output :math:`y_{t+1}` to.

        Returns
        -------
        dict of str to casadi.SX
            ``estimate_next, x_next, u_next``, the law's diagnostics ``gamma, ebar, f0, D0,
            active, norm2`` and ``singular``.
        """
        basis = self.basis
        x_next = basis.shift(x, y)  # x_t
        out = self.free_expressions(estimate, basis.at(x), u, y, g, ystar_next, basis.at(x_next), x_next)
        return dict(out, x_next=x_next)

    def free_expressions(self, estimate: cs.SX, phi: cs.SX, u: cs.SX, y: cs.SX, g: cs.SX, ystar_next: cs.SX,
                         phi_next: cs.SX, x_next: cs.SX) -> dict:
        r"""One controller step as expressions of the basis values: :meth:`expressions` with
        :math:`\phi(x_{t-1})` = ``phi`` and :math:`\phi(x_t)` = ``phi_next`` given (the step reads the basis only
        there).

        :meth:`expressions` is this step with ``phi = basis.at(x)``, ``phi_next =
        basis.at(x_next)``; with the values left free it is the step of every basis at once
        (the guard claim ``controller-11`` is proved on it for a model's basis).

        Parameters
        ----------
        estimate, u, y, g, ystar_next : casadi.SX
            As in :meth:`expressions`.
        phi : casadi.SX
            :math:`\phi(x_{t-1})` (length d).
        phi_next : casadi.SX
            :math:`\phi(x_t)` (length d).
        x_next : casadi.SX
            :math:`x_t` (length N), for a law whose control reads :math:`x_t`.

        Returns
        -------
        dict of str to casadi.SX
            The outputs of :meth:`expressions` but ``x_next``.
        """
        law = self.law
        chi = cs.vertcat(phi, u)  # chi_{t-1} = [phi(x_{t-1}), u_{t-1}]   (18)
        out = dict(law.controller_expressions(estimate, chi, g, y, ystar_next))  # (15)-(24)
        # a lower bound of |b_t| for the division's analysis, to a control that takes it (a
        # law that overrides control(estimate, phi_x, x, ystar_next) keeps its own division)
        floor = law.control_floor(estimate) if _takes_floor(law) else None
        extra = {} if floor is None else {"b_floor": floor}
        u_next, singular = law.control(out["estimate_next"], phi_next, x_next, ystar_next, **extra)  # (11)
        if self.limits is not None:
            u_next = self.limits.apply(u_next, u)  # the applied u_t: clip to [lo, hi] and u_{t-1} +- du_max
        return dict(out, u_next=u_next, singular=singular)

    def free_init_expressions(self, estimate: cs.SX, phi: cs.SX, x: cs.SX, ystar_next: cs.SX) -> tuple:
        r""":math:`u_0` and ``singular`` at t = 0 with :math:`\phi(x_0)` = ``phi`` given (:meth:`free_expressions` for
        the init step).

        Parameters
        ----------
        estimate : casadi.SX
            The initial estimate.
        phi : casadi.SX
            :math:`\phi(x_0)` (length d).
        x : casadi.SX
            :math:`x_0` (length N), for a law whose control reads it.
        ystar_next : casadi.SX
            :math:`y^*_1`.

        Returns
        -------
        tuple of casadi.SX
            (u, singular).
        """
        u, singular = self.law.control(estimate, phi, x, ystar_next)  # (11) at t = 0
        if self.limits is not None:
            u = self.limits.apply(u)  # [lo, hi] only: there is no u_{-1}
        return u, singular

    @cached_property
    def step_function(self) -> cs.Function:
        """controller_step(estimate, x, u, y, g, ystar_next) -> :data:`CONTROLLER_OUTPUTS` (:meth:`expressions`)."""
        sym = dict(estimate=cs.SX.sym("estimate", self.n_estimate), x=cs.SX.sym("x", self.N),
                   **{k: cs.SX.sym(k) for k in ("u", "y", "g", "ystar_next")})
        out = self.expressions(**sym)
        return cs.Function("controller_step", [sym[k] for k in CONTROLLER_INPUTS],
                           [out[k] for k in CONTROLLER_OUTPUTS], list(CONTROLLER_INPUTS), list(CONTROLLER_OUTPUTS))

    @cached_property
    def init_function(self) -> cs.Function:
        """controller_init(estimate, x, ystar_next) -> (u, singular): u_0 at t = 0 (no update), steering y_1 to y*_1."""
        est, x, ystar_next = cs.SX.sym("estimate", self.n_estimate), cs.SX.sym("x", self.N), cs.SX.sym("ystar_next")
        u, singular = self.free_init_expressions(est, self.basis.at(x), x, ystar_next)
        return cs.Function("controller_init", [est, x, ystar_next], [u, singular], list(INIT_INPUTS),
                           list(INIT_OUTPUTS))

    @cached_property
    def free_step_function(self) -> cs.Function:
        """controller_free_step(:data:`FREE_INPUTS`) -> :data:`CONTROLLER_OUTPUTS` but x_next
        (:meth:`free_expressions`)."""
        d = self.basis.d
        sym = dict(estimate=cs.SX.sym("estimate", self.n_estimate), phi=cs.SX.sym("phi", d),
                   **{k: cs.SX.sym(k) for k in ("u", "y", "g", "ystar_next")}, phi_next=cs.SX.sym("phi_next", d),
                   x_next=cs.SX.sym("x_next", self.N))
        out = self.free_expressions(**sym)
        names = [k for k in CONTROLLER_OUTPUTS if k != "x_next"]
        return cs.Function("controller_free_step", [sym[k] for k in FREE_INPUTS], [out[k] for k in names],
                           list(FREE_INPUTS), names)

    @cached_property
    def free_init_function(self) -> cs.Function:
        """controller_free_init(:data:`FREE_INIT_INPUTS`) -> (u, singular) (:meth:`free_init_expressions`)."""
        sym = dict(estimate=cs.SX.sym("estimate", self.n_estimate), phi=cs.SX.sym("phi", self.basis.d),
                   x=cs.SX.sym("x", self.N), ystar_next=cs.SX.sym("ystar_next"))
        u, singular = self.free_init_expressions(**sym)
        return cs.Function("controller_free_init", [sym[k] for k in FREE_INIT_INPUTS], [u, singular],
                           list(FREE_INIT_INPUTS), list(INIT_OUTPUTS))


class ClosedLoop(_Dimensions):
    """The plant (3) and the adaptive controller as CasADi Functions of one step.

    The step Function computes :math:`y_t` (3) and calls :attr:`Controller.step_function` on it,
    so the simulated, proved and generated loops are one graph. Build it with
    :func:`closed_loop` to share the cached instance.

    Parameters
    ----------
    plant : Plant
        The plant; its basis is the controller's.
    law : EstimatorLaw
        The estimator (``law.d`` must equal ``plant.d``).
    limits : ActuatorLimits, optional
        The controller's actuator limits (:class:`Controller`).

    Raises
    ------
    ParameterTypeError
        ``plant`` is not a Plant, ``law`` is not an EstimatorLaw or ``limits`` not an
        ActuatorLimits.
    ShapeError
        ``law.d != plant.d`` (the error names ``law``).

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.controller import closed_loop
    >>> ex = sa.paper_example()
    >>> cl = closed_loop(ex.plant, ex.law)
    >>> cl.step_function.name_in()
    ['estimate', 'x', 'u', 'ystar_next', 'v', 'Delta', 'g']
    >>> closed_loop(ex.plant, ex.law) is cl
    True
    """

    def __init__(self, plant: Plant, law: EstimatorLaw, *, limits: ActuatorLimits | None = None):
        self._set(*_checked_loop(plant, law, limits))

    def _set(self, plant: Plant, law: EstimatorLaw, limits: ActuatorLimits | None) -> None:
        self.plant = plant
        self.basis = plant.basis
        self.law = law
        self.controller = Controller._of_checked(plant.basis, law, limits)

    @classmethod
    def _of_checked(cls, plant: Plant, law: EstimatorLaw, limits: ActuatorLimits | None) -> ClosedLoop:
        """The loop of parts already checked (:func:`_checked_loop`): nothing is checked again."""
        self = cls.__new__(cls)
        self._set(plant, law, limits)
        return self

    @property
    def limits(self) -> ActuatorLimits | None:
        """The controller's actuator limits (None: none)."""
        return self.controller.limits

    @cached_property
    def step_function(self) -> cs.Function:
        """closed_loop_step(estimate, x, u, ystar_next, v, Delta, g) -> :data:`STEP_OUTPUTS`.

        ``x`` = x_{t-1} = [y_{t-1}..y_{t-N}], ``u`` = u_{t-1}, the signals v, Delta, g at
        time t and ``ystar_next`` = y*_{t+1}, the target of u_t (:func:`~symadapt.signals.next_targets`). The plant's
        y_t (3) fed to :attr:`Controller.step_function` (called, so the graph is the
        controller's own).
        """
        est = cs.SX.sym("estimate", self.n_estimate)
        x = cs.SX.sym("x", self.N)
        u, ystar_next, vt, delta, g = (cs.SX.sym(n) for n in ("u", "ystar_next", "v", "Delta", "g"))
        y = self.plant.output_expression(x, u, vt, delta)  # (3)
        ctrl = self.controller.step_function(estimate=est, x=x, u=u, y=y, g=g, ystar_next=ystar_next)
        outs = dict(ctrl, y=y)
        # common subexpressions (phi(x_{t-1}) appears in the plant and in chi) merged once
        exprs = cs.cse([outs[k] for k in STEP_OUTPUTS])
        return cs.Function("closed_loop_step", [est, x, u, ystar_next, vt, delta, g], exprs, list(STEP_INPUTS),
                           list(STEP_OUTPUTS))

    @cached_property
    def init_function(self) -> cs.Function:
        """closed_loop_init(estimate, x, ystar_next, g) -> :data:`START_OUTPUTS`: t = 0.

        u_0 from :attr:`Controller.init_function` (11), steering y_1 to ``ystar_next`` =
        y*_1, and the law's t = 0 diagnostics
        (:meth:`EstimatorLaw.initial_expressions`: no update at t = 0).
        """
        est, x = cs.SX.sym("estimate", self.n_estimate), cs.SX.sym("x", self.N)
        ystar_next, g = cs.SX.sym("ystar_next"), cs.SX.sym("g")
        u = self.controller.init_function(estimate=est, x=x, ystar_next=ystar_next)
        diag = self.law.initial_function()(estimate=est, g=g)
        outs = dict(u, **diag)
        return cs.Function("closed_loop_init", [est, x, ystar_next, g], [outs[k] for k in START_OUTPUTS],
                           list(START_INPUTS), list(START_OUTPUTS))

    @cached_property
    def key(self) -> str:
        """The SHA-256 hex digest of the serialized step and init Functions (identifies compiled code)."""
        return function_key(self.step_function, self.init_function)


def closed_loop(plant: Plant, law: EstimatorLaw, limits: ActuatorLimits | None = None) -> ClosedLoop:
    """The (cached) :class:`ClosedLoop` of a plant and a law (and actuator limits).

    Up to 64 loops are kept, keyed by the plant, the law (both hash by identity unless
    a law defines its own hash) and the limits; a law that is not hashable gets a new,
    uncached loop.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law, ``law.d == plant.d``.
    limits : ActuatorLimits, optional
        The controller's actuator limits.

    Returns
    -------
    ClosedLoop
        The loop; the same object for the same (hashable) plant, law and limits.

    Raises
    ------
    ParameterTypeError
        ``plant`` is not a Plant, ``law`` is not an EstimatorLaw or ``limits`` not an
        ActuatorLimits.
    ShapeError
        ``law.d != plant.d``.
    """
    plant, law, limits = _checked_loop(plant, law, limits)
    try:
        hash(law)
    except TypeError:  # a law that is not hashable (a user's mutable dataclass): built, not cached
        return ClosedLoop._of_checked(plant, law, limits)
    return _closed_loop(plant, law, limits)


def _checked_loop(plant, law, limits) -> tuple[Plant, EstimatorLaw, ActuatorLimits | None]:
    """The one check of a loop's parts: ``plant`` a Plant, ``law`` an EstimatorLaw of its d, and
    ``limits`` an ActuatorLimits or None (None also for limits that limit nothing)."""
    if not isinstance(plant, Plant):
        raise ParameterTypeError("plant", "a symadapt.Plant", plant)
    law = _check_law(law)
    if plant.d != law.d:
        raise ShapeError("law", f"a law for d = {plant.d} basis functions (the plant's)", f"a law with d = {law.d}")
    return plant, law, _check_limits(limits)


@lru_cache(maxsize=64)
def _closed_loop(plant: Plant, law: EstimatorLaw, limits: ActuatorLimits | None) -> ClosedLoop:
    return ClosedLoop._of_checked(plant, law, limits)
