"""The adaptive controller as a stateful object for a real loop: :class:`AdaptiveController`.

    u_t = ctrl.step(y_t, ystar_t, g_t)

takes the measured output y_t, the set-point y*_t that the next output y_{t+1} should reach
and the known bound g_t (7); updates the estimate with chi_{t-1} = [phi(x_{t-1}), u_{t-1}]
(18) (the law (15)-(24) for the paper's law), keeps the past outputs, and returns u_t of
(11). On the first call there is no update (t = 0 in :func:`symadapt.simulate`). It is the
controller half of the one loop (:class:`symadapt.controller.Controller`): the CasADi
backend evaluates its ``step_function`` / ``init_function``, the C backend the code
:mod:`symadapt.codegen` generates from them, so both return the numbers a simulated run
computes.
"""

from __future__ import annotations

import ctypes
import enum
import math
from dataclasses import dataclass

import casadi as cs
import numpy as np

from . import _validate as val
from .basis import Basis
from .controller import Controller
from .errors import ParameterTypeError, SymadaptError, ValidationError
from .law.protocol import EstimatorLaw
from .offline import DIAGNOSTICS, EstimationResult


class ControllerBackend(enum.Enum):
    """What evaluates :class:`AdaptiveController`'s steps (the numbers are the same)."""

    CASADI = "casadi"
    """CasADi's evaluation of the controller's step Function (no compiler needed)."""
    C = "c"
    """The C that ``symadapt.codegen`` generates from that Function, compiled once and called
    through ctypes."""


#: status bits of a failed step, as the generated C reports them (docs/codegen.md)
STATUS_BITS = {1: "nonfinite input", 2: "invalid input (g < 0 or b = 0)",
               4: "overflow (a result or the norm (20) is not finite)",
               8: "singular control (b_t = 0 after the update: (11) is undefined)"}


class ControllerFault(SymadaptError, ArithmeticError):
    """A controller step could not produce a finite, defined control; the state is unchanged.

    Raised by :meth:`AdaptiveController.step` when the update or the control overflows
    (status 4) or the control (11) is singular (b_t = 0, status 8): the step is not applied,
    so the controller can be stepped again (for example with a corrected measurement) or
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
    """The diagnostics of the last call of :meth:`AdaptiveController.step`.

    Attributes
    ----------
    t : int
        The call's time (0 for the first call).
    gamma, ebar, f0, D0 : float
        gamma_t (25), ebar_t (16), f0 (15), D0(t) (21); at t = 0 the law's values without an
        update (ebar_0 NaN), as in :class:`~symadapt.SimulationResult`.
    active : bool
        True when the estimate moved.
    """

    t: int
    gamma: float
    ebar: float
    f0: float
    D0: float
    active: bool


class _Evaluator:
    """Numeric evaluation of a CasADi Function on fixed float64 arrays, by name.

    ``args[name]`` and ``res[name]`` are arrays of the inputs' and outputs' sizes (those
    named in ``bind`` are the given arrays, e.g. views of a state buffer, the others are
    new); :meth:`evaluate` runs the Function on ``args`` into ``res`` through CasADi's
    ``Function.buffer`` (no conversion per call) or, on a CasADi without it, a plain call.
    """

    def __init__(self, fn: cs.Function, bind: dict | None = None):
        bind = bind or {}
        self.fn = fn
        self.args = {n: bind.get(n, np.zeros(fn.nnz_in(i))) for i, n in enumerate(fn.name_in())}
        self.res = {n: bind.get(n, np.zeros(fn.nnz_out(i))) for i, n in enumerate(fn.name_out())}
        self._eval = None
        if hasattr(fn, "buffer"):
            buf, self._eval = fn.buffer()
            for i, a in enumerate(self.args.values()):
                buf.set_arg(i, memoryview(a))
            for i, r in enumerate(self.res.values()):
                buf.set_res(i, memoryview(r))
            self._buffer = buf  # keeps the buffer alive with the arrays bound to it

    def evaluate(self) -> None:
        """Evaluate the Function on :attr:`args`, writing :attr:`res`."""
        if self._eval is not None:
            self._eval()
            return
        out = self.fn.call(dict(self.args))
        for k, r in self.res.items():
            r[:] = np.array(out[k]).ravel()


class AdaptiveController:
    """The adaptive controller (law + (11)) as a stateful numeric object.

    Parameters
    ----------
    basis : Basis
        The basis phi (2) of the model.
    law : EstimatorLaw
        The law (``law.d == basis.d``): :class:`~symadapt.AdaptiveLaw`, a baseline, yours.
    initial : array_like
        The initial estimate [theta, b, D, eps] (b != 0, D >= 0, eps >= 0) or the law's
        full state.
    x0 : array_like, optional
        Past outputs [y_0, y_{-1}, ..., y_{1-N}] as in :func:`symadapt.simulate`; the first
        call measures y_0, so only ``x0[1:]`` is read (default zeros).
    backend : ControllerBackend
        ``ControllerBackend.CASADI`` (default) or ``ControllerBackend.C`` (the generated C,
        compiled on first use and cached; needs a C compiler).
    name : str, optional
        A name for the titles of figures of :meth:`history` (default ``"<basis> controller"``).

    Raises
    ------
    ParameterTypeError
        ``basis`` / ``law`` of the wrong type, ``backend`` not a ControllerBackend (a
        string such as ``"c"`` included), ``initial`` or ``x0`` not real arrays, ``name``
        not a string.
    ShapeError, NonFiniteError, ValidationError
        ``law.d != basis.d``, or ``initial`` / ``x0`` not admissible (as in simulate).
    CompilerUnavailable
        ``backend=ControllerBackend.C`` and no working C compiler.

    Warns
    -----
    GrowthWarning
        Once per basis, when the basis is not (C1) (:mod:`symadapt.growth`).

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(steps=20)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial)
    >>> u = [ctrl.step(y, ys, g) for y, ys, g in zip(r.y, r.ystar, r.g)]
    >>> bool((u == r.u).all()), bool((ctrl.history().estimate == r.estimate).all())
    (True, True)
    """

    def __init__(self, basis: Basis, law: EstimatorLaw, initial, *, x0=None,
                 backend: ControllerBackend = ControllerBackend.CASADI, name: str | None = None):
        from .growth import warn_if_not_c1

        self._ctrl = Controller(basis, law)
        self._backend = val.enum_member("backend", backend, ControllerBackend)
        self._p0 = law.check_initial(initial)
        self._x0 = val.past_outputs("x0", x0, basis.N)
        if name is not None and not isinstance(name, str):
            raise ParameterTypeError("name", "a string (the title of figures)", name)
        self.name = name or f"{basis.name} controller"
        warn_if_not_c1(basis)
        ne, N = self._ctrl.n_estimate, self._ctrl.N
        # [estimate, x, u]: the layout of the generated C's state struct (x = x_{t-1}, u = u_{t-1});
        # two buffers, current and next, swapped per step
        self._bufs = (np.zeros(ne + N + 1), np.zeros(ne + N + 1))
        self._ptrs = tuple(b.ctypes.data for b in self._bufs)
        parts = [dict(estimate=b[:ne], x=b[ne:ne + N], u=b[ne + N:]) for b in self._bufs]
        # step k reads buffer k and writes buffer 1 - k; init writes the estimate's buffer's u
        self._steps = tuple(_Evaluator(self._ctrl.step_function, dict(
            parts[k], estimate_next=parts[1 - k]["estimate"], x_next=parts[1 - k]["x"],
            u_next=parts[1 - k]["u"])) for k in (0, 1))
        self._inits = tuple(_Evaluator(self._ctrl.init_function, parts[k]) for k in (0, 1))
        self._t0 = law.initial_function()
        self._lib = None
        if self._backend is ControllerBackend.C:
            from . import _ccontroller

            self._lib = _ccontroller.load(self._ctrl)
            self._diag = _ccontroller.Diag()
            self._diag_ptr = ctypes.addressof(self._diag)
        self.reset()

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
    def estimate(self) -> np.ndarray:
        """The current estimate [theta, b, D, eps] (19) (and any extra state): a copy."""
        return self._state[: self._ctrl.n_estimate].copy()

    @property
    def past_outputs(self) -> np.ndarray:
        """x_t = [y_t, ..., y_{t-N+1}] after the last call (before the first: ``x0`` as given): a copy."""
        return self._state[self._ctrl.n_estimate: -1].copy() if self._t is not None else self._x0.copy()

    @property
    def last(self) -> StepDiagnostics | None:
        """gamma, ebar, f0, D0, active of the last call (None before the first)."""
        if self._t is None:
            return None
        return StepDiagnostics(self._t, *self._rows[-1][4:])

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
        self._rows: list[tuple] = []
        self._est_rows: list[np.ndarray] = []

    # -- the step -------------------------------------------------------------------------------
    def step(self, y, ystar, g) -> float:
        """One controller step: measure y_t, update (not on the first call), return u_t (11).

        Parameters
        ----------
        y : float
            The measured output y_t.
        ystar : float
            The set-point y*_t, the value the next output y_{t+1} should reach.
        g : float
            The known bound g_t >= 0 on the unmodeled term (7).

        Returns
        -------
        float
            u_t, to be applied until the next call.

        Raises
        ------
        ParameterTypeError
            An argument that is not a real number.
        NonFiniteError
            ``y``, ``ystar`` or ``g`` is NaN or infinite (the state is unchanged).
        ValidationError
            ``g < 0`` (the state is unchanged).
        ControllerFault
            The update or the control overflowed or the control is singular (b_t = 0): the
            step is not applied and the state is unchanged.
        """
        y = val.real_scalar("y", y)
        ystar = val.real_scalar("ystar", ystar)
        g = val.real_scalar("g", g)
        if g < 0:
            raise ValidationError("g", "a non-negative bound g_t >= 0 (7)", g)
        if self._t is None:
            return self._first(y, ystar, g)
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
            a["y"][0], a["g"][0], a["ystar"][0] = y, g, ystar
            ev.evaluate()  # reads buffer cur, writes estimate, x, u of buffer other
            if not all(map(math.isfinite, self._bufs[other].tolist())):
                raise ControllerFault(t, 4)
            if r["singular"][0]:
                raise ControllerFault(t, 8)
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
            ev.args["ystar"][0] = ystar
            ev.evaluate()  # u_0 into buffer other
            if not math.isfinite(s[ne + N]):
                raise ControllerFault(0, 4)
            if ev.res["singular"][0]:
                raise ControllerFault(0, 8)
        start = dict(zip(("gamma", "f0", "D0", "active"), self._t0(s[:ne], g)))
        diag = (float(start["gamma"]), float("nan"), float(start["f0"]), float(start["D0"]),
                bool(float(start["active"])))
        self._cur = other
        return self._record(0, y, ystar, g, diag)

    def _record(self, t, y, ystar, g, diag) -> float:
        ne, u = self._ctrl.n_estimate, float(self._state[-1])
        self._t = t
        self._rows.append((y, ystar, g, u, *diag))
        self._est_rows.append(self._state[:ne].copy())
        return u

    # -- the record ------------------------------------------------------------------------------
    def history(self) -> EstimationResult:
        """Every call so far as arrays (t = 0..t): y, y*, g, u, the estimates and diagnostics.

        Returns
        -------
        EstimationResult
            With ``ystar`` set; :func:`symadapt.estimate_offline` on its y, u, g reproduces
            its estimates. Empty arrays before the first call.
        """
        n, ne = len(self._rows), self._ctrl.n_estimate
        cols = np.array(self._rows, dtype=float).reshape(n, 4 + len(DIAGNOSTICS))
        y, ystar, g, u, gamma, ebar, f0, D0, active = cols.T
        est = np.array(self._est_rows).reshape(n, ne)
        return EstimationResult(t=np.arange(n), y=y, u=u, g=g, estimate=est, gamma=gamma, ebar=ebar, f0=f0, D0=D0,
                                active=active.astype(bool), d=self._ctrl.basis.d, T=max(n - 1, 0), ystar=ystar,
                                name=self.name)

    def __repr__(self) -> str:
        """``AdaptiveController(basis=..., law=..., backend=..., t=...)``."""
        return (f"AdaptiveController(basis={self.basis!r}, law={self.law.describe()}, "
                f"backend=ControllerBackend.{self._backend.name}, t={self._t})")
