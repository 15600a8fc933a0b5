r"""The adaptive controller as a stateful object for a real loop: :class:`AdaptiveController`.

    ``u = ctrl.step(y, ystar_next, g)``

takes the measured output :math:`y_t`, the target :math:`y^*_{t+1}` that the next output :math:`y_{t+1}` should reach
and the known bound :math:`g_t` (7); updates the estimate with :math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]`
(18) (the law (15)-(24) for the paper's law), keeps the past outputs, and returns :math:`u_t` of
(11), limited to the actuator's range and rate when limits are given (the law then learns
from the applied u). On the first call there is no update (t = 0 in :func:`symadapt.simulate`).
It is the controller half of the one loop (:class:`symadapt.controller.Controller`): the
CasADi backend evaluates its ``step_function`` / ``init_function``, the C backend the code
:mod:`symadapt.codegen` generates from them, so both return the numbers a simulated run
computes, and fail on the same steps.
"""

from __future__ import annotations

import copy
import ctypes
import enum
import math
import threading
from dataclasses import dataclass

import numpy as np

from . import _validate as val
from ._evaluator import Evaluator
from ._history import DEFAULT_HISTORY, History, history_capacity
from .basis import Basis
from .controller import ActuatorLimits, Controller
from .errors import ParameterTypeError, SymadaptError, ValidationError
from .law.protocol import EstimatorLaw
from .offline import EstimationResult


class ControllerBackend(enum.Enum):
    """What evaluates the steps of :class:`AdaptiveController` and :class:`~symadapt.AdaptiveEstimator`
    (the numbers are the same)."""

    CASADI = "casadi"
    """CasADi's evaluation of the controller's step Function (no compiler needed)."""
    C = "c"
    """The C that ``symadapt.codegen`` generates from that Function, compiled once and called
    through ctypes."""


#: status bits of a failed step, as the generated C reports them (docs/codegen.md)
STATUS_BITS = {1: "nonfinite input", 2: "invalid input (g < 0 or b = 0)",
               4: "overflow (the new estimate, u_t or a diagnostic such as ||w_t||^2 (20) is not finite)",
               8: "singular control (b_t = 0 after the update: (11) is undefined)"}
_OVERFLOW, _SINGULAR = 4, 8
_DIAGNOSTICS = ("gamma", "ebar", "f0", "D0", "active", "norm2")


class ControllerFault(SymadaptError, ArithmeticError):
    r"""A controller step could not produce a finite, defined control; the state is unchanged.

    Raised by :meth:`AdaptiveController.step` when the new estimate, :math:`u_t` or a diagnostic is
    not finite (status 4: for the paper's law :math:`\|w_t\|^2` (20) beyond the largest double would
    make the update silently zero) or the control (11) is singular (:math:`b_t = 0`, status 8), with
    either backend, by the rules of the generated C: the step is not applied, so the
    controller can be stepped again (for example with a corrected measurement) or
    :meth:`~AdaptiveController.reset`.

    Attributes
    ----------
    t : int
        The step that failed.
    status : int
        The status bit mask (:data:`STATUS_BITS`).
    """

    def __init__(self, t: int, status: int):
        self.t, self.status = t, status
        names = ", ".join(text for bit, text in STATUS_BITS.items() if status & bit)
        super().__init__(f"step t = {t} not applied: {names} (status {status}); the state is unchanged")


@dataclass(frozen=True)
class StepDiagnostics:
    r"""The diagnostics of the last call of :meth:`AdaptiveController.step`.

    Attributes
    ----------
    t : int
        The call's time (0 for the first call).
    gamma, ebar, f0, D0 : float
        :math:`\gamma_t` (25), :math:`\bar e_t` (16), :math:`f_0` (15), :math:`D_0(t)` (21); at t = 0 the law's values
        without an
        update (:math:`\bar e_0` NaN), as in :class:`~symadapt.SimulationResult`.
    active : bool
        True when the estimate moved.
    """

    t: int
    gamma: float
    ebar: float
    f0: float
    D0: float
    active: bool


# the columns of a history row
_COLS = ("y", "ystar", "ystar_next", "g", "u", "gamma", "ebar", "f0", "D0", "active")


class _Online:
    """What :class:`AdaptiveController` and :class:`~symadapt.AdaptiveEstimator` share: the
    checked configuration, the lock and copies through the pickled state.

    A subclass sets ``kind`` (the default name's last word), defines ``_build`` (its buffers
    and evaluators), ``reset``, ``__getstate__`` and ``__setstate__``, and calls
    :meth:`_configure` from its constructor. (Its properties stay on each class, where the API
    reference lists them.)
    """

    kind = "object"

    def _configure(self, ctrl: Controller, initial, x0, backend, history, name) -> None:
        """Check and keep the configuration (in the order the errors are documented), then build and reset."""
        from .growth import warn_if_not_c1

        self._ctrl = ctrl
        self._backend = val.enum_member("backend", backend, ControllerBackend)
        self._p0 = ctrl.law.check_initial(initial)
        self._x0 = val.past_outputs("x0", x0, ctrl.basis.N)
        self._capacity = history_capacity(history)
        if name is not None and not isinstance(name, str):
            raise ParameterTypeError("name", "a string (the title of figures)", name)
        self.name = name or f"{ctrl.basis.name} {self.kind}"
        warn_if_not_c1(ctrl.basis)
        self._lock = threading.Lock()
        self._build()
        self.reset()

    def __copy__(self):
        """An independent object in the same state (the basis and law are shared: they are immutable)."""
        new = object.__new__(type(self))
        new.__setstate__(self.__getstate__())
        return new


class AdaptiveController(_Online):
    r"""The adaptive controller (law + (11)) as a stateful numeric object.

    Parameters
    ----------
    basis : Basis
        The basis phi (2) of the model.
    law : EstimatorLaw
        The law (``law.d == basis.d``): :class:`~symadapt.AdaptiveLaw`, a baseline, yours.
    initial : array_like
        The initial estimate :math:`[\theta, b, D, \varepsilon]` (:math:`b \ne 0`, :math:`D \ge 0`, :math:`\varepsilon
        \ge 0`) or the law's
        full state.
    x0 : array_like, optional
        Past outputs :math:`[y_0, y_{-1}, \dots, y_{1-N}]` as in :func:`symadapt.simulate`; the first
        call measures :math:`y_0`, so only ``x0[1:]`` is read (default zeros).
    backend : ControllerBackend
        ``ControllerBackend.CASADI`` (default) or ``ControllerBackend.C`` (the generated C,
        compiled on first use and cached; needs a C compiler).
    u_limits : tuple of float or ActuatorLimits, optional
        The actuator's range (lo, hi): :math:`u_t` is the limited value of (11), and the estimate
        learns from that applied u (:class:`~symadapt.ActuatorLimits`).
    du_max : float, optional
        The actuator's rate limit :math:`|u_t - u_{t-1}| \le \mathrm{du\_max}`.
    history : None, int or "all"
        What :meth:`history` keeps: the last ``history`` calls (default 10 000, a fixed
        amount of memory however long the controller runs), ``"all"`` or None (nothing).
    name : str, optional
        A name for the titles of figures of :meth:`history` (default ``"<basis> controller"``).

    Raises
    ------
    ParameterTypeError
        ``basis`` / ``law`` of the wrong type, ``backend`` not a ControllerBackend (a
        string such as ``"c"`` included), ``initial`` or ``x0`` not real arrays, ``name``
        not a string, ``history`` neither None, an int nor ``"all"``.
    ShapeError, NonFiniteError, ValidationError
        ``law.d != basis.d``, ``initial`` / ``x0`` not admissible (as in simulate), limits
        with ``lo >= hi`` or ``du_max <= 0``, ``history < 1``.
    CompilerUnavailable
        ``backend=ControllerBackend.C`` and no working C compiler.

    Warns
    -----
    GrowthWarning
        Once per basis, when the basis is not (C1) (:mod:`symadapt.growth`).

    Notes
    -----
    Calls from several threads are serialized by a lock (each call sees the state of the
    one before it). ``copy.copy``, ``copy.deepcopy`` and pickling give an independent
    controller in the same state (its history included); a C backend is loaded again from
    the compile cache.

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(steps=20)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial)
    >>> u = [ctrl.step(y, ys, g) for y, ys, g in zip(r.y, ex.scenario.ystar_next, r.g)]
    >>> bool((u == r.u).all()), bool((ctrl.history().estimate == r.estimate).all())
    (True, True)
    """

    kind = "controller"

    def __init__(self, basis: Basis, law: EstimatorLaw, initial, *, x0=None,
                 backend: ControllerBackend = ControllerBackend.CASADI, u_limits=None, du_max=None,
                 history=DEFAULT_HISTORY, name: str | None = None):
        self._configure(Controller(basis, law, limits=ActuatorLimits.of(u_limits, du_max)), initial, x0, backend,
                        history, name)

    def _build(self) -> None:
        """The buffers and the evaluators (or the C library) of the steps; rebuilt after a copy."""
        ne, N = self._ctrl.n_estimate, self._ctrl.N
        # [estimate, x, u]: the layout of the generated C's state struct (x = x_{t-1}, u = u_{t-1});
        # two buffers, current and next, swapped per step
        self._bufs = (np.zeros(ne + N + 1), np.zeros(ne + N + 1))
        self._ptrs = tuple(b.ctypes.data for b in self._bufs)
        parts = [dict(estimate=b[:ne], x=b[ne:ne + N], u=b[ne + N:]) for b in self._bufs]
        # step k reads buffer k and writes buffer 1 - k; init writes the estimate's buffer's u
        self._steps = tuple(Evaluator(self._ctrl.step_function, dict(
            parts[k], estimate_next=parts[1 - k]["estimate"], x_next=parts[1 - k]["x"],
            u_next=parts[1 - k]["u"])) for k in (0, 1))
        self._inits = tuple(Evaluator(self._ctrl.init_function, parts[k]) for k in (0, 1))
        self._t0 = self.law.initial_function()
        self._lib = None
        if self._backend is ControllerBackend.C:
            from . import _ccontroller

            self._lib = _ccontroller.load(self._ctrl)
            self._diag = _ccontroller.Diag()
            self._diag_ptr = ctypes.addressof(self._diag)

    # -- state --------------------------------------------------------------------------------
    @property
    def basis(self) -> Basis:
        """The basis phi (2)."""
        return self._ctrl.basis

    @property
    def law(self) -> EstimatorLaw:
        """The law."""
        return self._ctrl.law

    @property
    def backend(self) -> ControllerBackend:
        """The backend evaluating the steps."""
        return self._backend

    @property
    def t(self) -> int | None:
        """The time of the last call (0 after the first), None before any call."""
        return self._t

    @property
    def last(self) -> StepDiagnostics | None:
        r""":math:`\gamma_t`, :math:`\bar e_t`, :math:`f_0`, :math:`D_0` and ``active`` of the last call (None before
        the first)."""
        return self._last

    @property
    def limits(self) -> ActuatorLimits | None:
        """The actuator limits (None: none)."""
        return self._ctrl.limits

    @property
    def estimate(self) -> np.ndarray:
        r"""The current estimate :math:`[\theta, b, D, \varepsilon]` (19) (and any extra state): a copy."""
        return self._state[: self._ctrl.n_estimate].copy()

    @property
    def past_outputs(self) -> np.ndarray:
        """x_t = [y_t, ..., y_{t-N+1}] after the last call (before the first: ``x0`` as given): a copy."""
        return self._state[self._ctrl.n_estimate: -1].copy() if self._t is not None else self._x0.copy()

    @property
    def _state(self) -> np.ndarray:
        return self._bufs[self._cur]

    def reset(self) -> None:
        """Back to the initial estimate and ``x0``, before the first call; the history is cleared."""
        for b in self._bufs:
            b[:] = 0.0
        self._cur = 0
        self._bufs[0][: self._ctrl.n_estimate] = self._p0
        self._t = None
        self._last = None
        self._target = math.nan  # y*_t of the next measurement: the ystar_next of the last call
        self._hist = History(len(_COLS), self._ctrl.n_estimate, self._capacity)

    # -- the step -------------------------------------------------------------------------------
    def step(self, y, ystar_next, g) -> float:
        r"""One controller step: measure y_t, update (not on the first call), return u_t (11).

        Parameters
        ----------
        y : float
            The measured output :math:`y_t`.
        ystar_next : float
            :math:`y^*_{t+1}`, the target the next output :math:`y_{t+1}` should reach (:math:`u_t` steers to it).
        g : float
            The known bound :math:`g_t \ge 0` on the unmodeled term (7).

        Returns
        -------
        float
            :math:`u_t`, to be applied until the next call (within the actuator limits when given).

        Raises
        ------
        ParameterTypeError
            An argument that is not a real number.
        NonFiniteError
            ``y``, ``ystar_next`` or ``g`` is NaN or infinite (the state is unchanged).
        ValidationError
            ``g < 0`` (the state is unchanged).
        ControllerFault
            The new estimate or u_t is not finite, or the control is singular (b_t = 0): the
            step is not applied and the state is unchanged.
        """
        y = val.real_scalar("y", y)
        ystar = val.real_scalar("ystar_next", ystar_next)
        g = val.real_scalar("g", g)
        if g < 0:
            raise ValidationError("g", "a non-negative bound g_t >= 0 (7)", g)
        with self._lock:
            if self._t is None:
                return self._first(y, ystar, g)
            return self._update(y, ystar, g)

    def _update(self, y: float, ystar: float, g: float) -> float:
        t = self._t + 1
        cur, other = self._cur, 1 - self._cur
        if self._lib is not None:
            status = self._lib.step(self._ptrs[cur], y, g, ystar, self._ptrs[other], self._diag_ptr)
            if status:
                raise ControllerFault(t, status)
            dg = self._diag
            diag = (dg.gamma, dg.ebar, dg.f0, dg.D0, dg.active == 1)
        else:
            ev = self._steps[cur]
            a, r = ev.args, ev.res
            a["y"][0], a["g"][0], a["ystar_next"][0] = y, g, ystar
            ev.evaluate()  # reads buffer cur, writes estimate, x, u of buffer other
            # the rule of the generated C: the new state and every diagnostic finite
            if not (all(map(math.isfinite, self._bufs[other].tolist()))
                    and all(math.isfinite(r[k][0]) for k in _DIAGNOSTICS)):
                raise ControllerFault(t, _OVERFLOW)
            if r["singular"][0]:
                raise ControllerFault(t, _SINGULAR)
            diag = (float(r["gamma"][0]), float(r["ebar"][0]), float(r["f0"][0]), float(r["D0"][0]),
                    bool(r["active"][0]))
        self._cur = other
        return self._record(t, y, ystar, g, diag)

    def _first(self, y: float, ystar: float, g: float) -> float:
        """t = 0: x_0 = [y_0, x0[1:]], u_0 from (11) with the initial estimate, no update."""
        ne, N = self._ctrl.n_estimate, self._ctrl.N
        other = 1 - self._cur
        s = self._bufs[other]
        s[:ne] = self._p0
        s[ne:ne + N] = np.concatenate([[y], self._x0[1:]])  # x_0
        if self._lib is not None:
            status = self._lib.init(self._ptrs[other], ystar)
            if status:
                raise ControllerFault(0, status)
        else:
            ev = self._inits[other]
            ev.args["ystar_next"][0] = ystar
            ev.evaluate()  # u_0 into buffer other
            if not math.isfinite(s[ne + N]):
                raise ControllerFault(0, _OVERFLOW)
            if ev.res["singular"][0]:
                raise ControllerFault(0, _SINGULAR)
        start = dict(zip(("gamma", "f0", "D0", "active"), self._t0(s[:ne], g)))
        diag = (float(start["gamma"]), float("nan"), float(start["f0"]), float(start["D0"]),
                bool(float(start["active"])))
        self._cur = other
        return self._record(0, y, ystar, g, diag)

    def _record(self, t, y, ystar, g, diag) -> float:
        state = self._state
        u = float(state[-1])
        self._t = t
        self._hist.append((y, self._target, ystar, g, u, *diag), state[: self._ctrl.n_estimate])
        self._target = ystar
        self._last = StepDiagnostics(t, *diag)
        return u

    # -- the record ------------------------------------------------------------------------------
    def history(self) -> EstimationResult:
        """The calls kept (the ``history`` option) as arrays, oldest first: :math:`y`, :math:`y^*`, :math:`g`,
        :math:`u`, estimates, diagnostics.

        Returns
        -------
        EstimationResult
            ``t`` the times of the calls kept; ``ystar``: :math:`y^*_t`, the target of :math:`y_t`, is the
            ``ystar_next`` of the call at t - 1 (NaN at t = 0, where no target was given), so
            ``e`` is the tracking error of a simulated run; ``ystar_next`` as given, so
            ``ctrl.step(h.y[k], h.ystar_next[k], h.g[k])`` replays the calls;
            :func:`symadapt.estimate_offline` on its y, u, g reproduces its estimates. Empty
            arrays before the first call.
        """
        with self._lock:
            first, rows, est = self._hist.arrays()
            t_last = -1 if self._t is None else self._t
        y, ystar, ystar_next, g, u, gamma, ebar, f0, D0, active = rows.T
        return EstimationResult(t=np.arange(first, first + rows.shape[0]), y=y, u=u, g=g, estimate=est, gamma=gamma,
                                ebar=ebar, f0=f0, D0=D0, active=active.astype(bool), d=self.basis.d,
                                T=max(t_last, 0), ystar=ystar, ystar_next=ystar_next, name=self.name,
                                limits=self.limits)

    # -- copies and pickling ----------------------------------------------------------------------
    def __getstate__(self) -> dict:
        with self._lock:
            state = {k: self.__dict__[k] for k in _STATE}
            state.update(basis=self.basis, law=self.law, limits=self.limits, current=self._state.copy(),
                         hist=copy.deepcopy(self._hist))
            return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        basis, law, limits = state.pop("basis"), state.pop("law"), state.pop("limits")
        current, hist = state.pop("current"), state.pop("hist")
        self.__dict__.update(state)
        self._ctrl = Controller(basis, law, limits=limits)
        self._lock = threading.Lock()
        self._build()
        self._cur = 0
        self._bufs[0][:] = current
        self._hist = hist

    def __repr__(self) -> str:
        """``AdaptiveController(basis=..., law=..., backend=..., t=...)``."""
        lim = "" if self.limits is None else f", limits={self.limits.describe()!r}"
        return (f"AdaptiveController(basis={self.basis!r}, law={self.law.describe()}, "
                f"backend=ControllerBackend.{self._backend.name}{lim}, t={self._t})")


# what a copy carries besides the current state buffer: configuration and state (the Functions,
# buffers and library are rebuilt)
_STATE = ("_backend", "_p0", "_x0", "_capacity", "name", "_t", "_last", "_target")
