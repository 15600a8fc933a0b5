r"""The estimator alone, fed the input you applied: :class:`AdaptiveEstimator`.

    ``step = est.step(y, u_prev, g)``

takes the measured output :math:`y_t`, the input :math:`u_{t-1}` that was applied before it (by another
controller, an operator, an identification experiment) and the known bound :math:`g_t` (7); forms
:math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]` (18), runs the law's update (for the paper's law
(15)-(24)) and returns the new estimate with the one-step prediction

.. math::

    \hat y_t = \theta_{t-1}^T \phi(x_{t-1}) + b_{t-1} u_{t-1}, \qquad \bar e_t = y_t - \hat y_t \qquad (16).

The first call records :math:`y_0` and does not update (t = 0 of :func:`symadapt.estimate_offline`),
so fed the rows of a log it returns :func:`~symadapt.estimate_offline`'s estimates bit for
bit. Adaptation can be frozen (the estimate is kept, the predictions go on) and resumed, and
the estimate can be set between calls. The CASADI backend evaluates the basis' and the law's
CasADi Functions; the C backend runs the law's update through the C that
:mod:`symadapt.codegen` generates for it (``What.UPDATE``), with phi (2) and the prediction
evaluated by CasADi: the same numbers.
"""

from __future__ import annotations

import copy
import ctypes
import math
import threading
from dataclasses import dataclass
from functools import cached_property

import casadi as cs
import numpy as np

from . import _validate as val
from ._evaluator import Evaluator
from ._history import DEFAULT_HISTORY, History
from .basis import Basis
from .controller import Controller
from .errors import SymadaptError, ValidationError
from .law import terms
from .law.protocol import DIAGNOSTICS, EstimatorLaw
from .offline import EstimationResult
from .online import ControllerBackend, StepDiagnostics, _Online

# the columns of a history row
_COLS = ("y", "u", "g", "yhat", *DIAGNOSTICS[:-1])


class EstimatorFault(SymadaptError, ArithmeticError):
    r"""An estimator step overflowed: its new estimate or a diagnostic (such as :math:`\|w_t\|^2` (20)) is not finite.

    The rule of the generated C (``STATUS_OVERFLOW``), with either backend, whether or not
    adaptation is frozen: the step is not applied and the state is unchanged.

    Attributes
    ----------
    t : int
        The step that failed.
    """

    def __init__(self, t: int):
        self.t = t
        super().__init__(f"step t = {t} not applied: the new estimate or a diagnostic is not finite in double "
                         "precision (overflow); the state is unchanged")


@dataclass(frozen=True)
class EstimatorStep:
    r"""What one call of :meth:`AdaptiveEstimator.step` produced.

    Attributes
    ----------
    t : int
        The call's time (0 for the first call).
    estimate : numpy.ndarray
        The estimate after the call, :math:`[\theta, b, D, \varepsilon]` (19) and any extra state (a copy).
    yhat : float
        The one-step prediction :math:`\hat y_t = \theta_{t-1}^T \phi(x_{t-1}) + b_{t-1} u_{t-1}` (NaN at t = 0).
    ebar : float
        :math:`\bar e_t` (16) as the law computes it (NaN at t = 0).
    gamma, f0, D0 : float
        :math:`\gamma_t` (25), :math:`f_0` (15), :math:`D_0(t)` (21) of the law.
    active : bool
        True when the law moves the estimate (outside the dead zone).
    adapted : bool
        True when the estimate was moved: active and adaptation not frozen.
    """

    t: int
    estimate: np.ndarray
    yhat: float
    ebar: float
    gamma: float
    f0: float
    D0: float
    active: bool
    adapted: bool


class AdaptiveEstimator(_Online):
    r"""The law as a stateful estimator over inputs you apply: ``step(y, u_prev, g)``.

    Parameters
    ----------
    basis : Basis
        The basis phi (2) of the model.
    law : EstimatorLaw
        The law (``law.d == basis.d``): :class:`~symadapt.AdaptiveLaw`, a baseline estimator
        (RLS, gradient, ...) or your own; a law whose update needs the set-point (a
        fixed-gain controller's integrator) is refused.
    initial : array_like
        The initial estimate :math:`[\theta, b, D, \varepsilon]` (:math:`b \ne 0`, :math:`D \ge 0`, :math:`\varepsilon
        \ge 0`) or the law's
        full state.
    x0 : array_like, optional
        Past outputs :math:`[y_0, y_{-1}, \dots, y_{1-N}]`; the first call measures :math:`y_0`, so only
        ``x0[1:]`` is read (default zeros).
    backend : ControllerBackend
        ``ControllerBackend.CASADI`` (default) or ``ControllerBackend.C`` (the law's update
        through its generated C, compiled on first use and cached; needs a C compiler).
    history : None, int or "all"
        What :meth:`history` keeps: the last ``history`` calls (default 10 000, a fixed
        amount of memory), ``"all"`` or None (nothing).
    name : str, optional
        A name for titles of figures (default ``"<basis> estimator"``).

    Raises
    ------
    ParameterTypeError, ShapeError, NonFiniteError, ValidationError
        As :class:`~symadapt.AdaptiveController`; ValidationError also for a law whose
        update reads the set-point.
    CompilerUnavailable, CompilerError
        ``backend=ControllerBackend.C`` without a working C compiler.

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(steps=30)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> est = sa.AdaptiveEstimator(ex.plant.basis, ex.law, ex.initial)
    >>> steps = [est.step(r.y[t], r.u[t - 1] if t else None, r.g[t]) for t in range(r.T + 1)]
    >>> off = sa.estimate_offline(ex.plant.basis, ex.law, r.y, r.u, r.g, ex.initial)
    >>> bool((est.history().estimate == off.estimate).all()), bool(steps[5].yhat == r.y[5] - steps[5].ebar)
    (True, True)
    """

    kind = "estimator"

    def __init__(self, basis: Basis, law: EstimatorLaw, initial, *, x0=None,
                 backend: ControllerBackend = ControllerBackend.CASADI, history=DEFAULT_HISTORY,
                 name: str | None = None):
        ctrl = Controller(basis, law)
        if type(law).controller_expressions is not EstimatorLaw.controller_expressions:
            raise ValidationError("law", "an estimator whose update needs no set-point (this law's state follows "
                                  "y*_t, as a fixed-gain controller's integrator does: run it in a loop)",
                                  type(law).__name__)
        self._configure(ctrl, initial, x0, backend, history, name)

    # -- the Functions (rebuilt after unpickling) -----------------------------------------------
    def _build(self) -> None:
        ne, N, d = self._ctrl.n_estimate, self._ctrl.N, self._ctrl.basis.d
        self._est = np.zeros(ne)
        self._est_next = np.zeros(ne)
        self._x = np.zeros(N)  # x_{t-1} before a call, x_t after it
        self._chi = np.zeros(d + 1)
        self._reg = Evaluator(self._regressor_function, dict(x=self._x, chi=self._chi))
        self._pred = Evaluator(self._prediction_function, dict(estimate=self._est, chi=self._chi))
        self._law = Evaluator(self.law.casadi_function(), dict(estimate=self._est, chi=self._chi,
                                                                estimate_next=self._est_next))
        self._t0 = self.law.initial_function()
        self._lib = None
        if self._backend is ControllerBackend.C:
            from . import _ccontroller

            self._lib = _ccontroller.load_update(self.law)
            self._diag = _ccontroller.Diag()
            self._diag_ptr = ctypes.addressof(self._diag)
            self._chi_ptr = self._chi.ctypes.data
            self._est_ptr, self._next_ptr = self._est.ctypes.data, self._est_next.ctypes.data

    @cached_property
    def _regressor_function(self) -> cs.Function:
        """regressor(x, u) -> chi = [phi(x), u]   (18)."""
        x, u = cs.SX.sym("x", self._ctrl.N), cs.SX.sym("u")
        return cs.Function("regressor", [x, u], [cs.vertcat(self.basis.at(x), u)], ["x", "u"], ["chi"])

    @cached_property
    def _prediction_function(self) -> cs.Function:
        """prediction(estimate, chi) -> yhat = theta0^T chi, so that ebar = y - yhat   (16)."""
        d = self._ctrl.basis.d
        est, chi = cs.SX.sym("estimate", self._ctrl.n_estimate), cs.SX.sym("chi", d + 1)
        return cs.Function("prediction", [est, chi], [cs.dot(terms.parameters(est, d), chi)], ["estimate", "chi"],
                           ["yhat"])

    # -- state ------------------------------------------------------------------------------------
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
        """The backend evaluating the law's update."""
        return self._backend

    @property
    def t(self) -> int | None:
        """The time of the last call (0 after the first), None before any call."""
        return self._t

    @property
    def estimate(self) -> np.ndarray:
        r"""The current estimate :math:`[\theta, b, D, \varepsilon]` (19) (and any extra state): a copy."""
        return self._est.copy()

    @property
    def past_outputs(self) -> np.ndarray:
        """x_t = [y_t, ..., y_{t-N+1}] after the last call (before the first: ``x0`` as given): a copy."""
        return self._x.copy() if self._t is not None else self._x0.copy()

    @property
    def adapting(self) -> bool:
        """Whether a call moves the estimate (False after :meth:`freeze`)."""
        return self._adapting

    @property
    def last(self) -> StepDiagnostics | None:
        r""":math:`\gamma_t`, :math:`\bar e_t`, :math:`f_0`, :math:`D_0` and ``active`` of the last call (None before
        the first)."""
        return self._last

    def freeze(self) -> None:
        """Stop adapting: later calls keep the estimate (and still predict and shift the past outputs)."""
        self._adapting = False

    def resume(self) -> None:
        """Adapt again from the estimate as it is."""
        self._adapting = True

    def set_estimate(self, estimate) -> None:
        r"""Replace the estimate between calls (checked as ``initial``: :math:`b \ne 0`, :math:`D \ge 0`,
        :math:`\varepsilon \ge 0`).

        Parameters
        ----------
        estimate : array_like
            :math:`[\theta, b, D, \varepsilon]` or the law's full state.

        Raises
        ------
        ParameterTypeError, ShapeError, NonFiniteError, ValidationError
            As ``initial``.
        """
        p = self.law.check_initial(estimate, "estimate")
        with self._lock:
            self._est[:] = p

    def reset(self) -> None:
        """Back to the initial estimate and ``x0``, adapting, before the first call; the history is cleared."""
        self._est[:] = self._p0
        self._x[:] = 0.0
        self._t = None
        self._adapting = True
        self._last = None
        self._hist = History(len(_COLS), self._ctrl.n_estimate, self._capacity)

    # -- the step -----------------------------------------------------------------------------------
    def step(self, y, u_prev, g) -> EstimatorStep:
        r"""Measure :math:`y_t` with the input :math:`u_{t-1}` applied before it; update (not on the first call).

        Parameters
        ----------
        y : float
            The measured output :math:`y_t`.
        u_prev : float or None
            :math:`u_{t-1}`, the input applied from t - 1 to t (ignored on the first call, where it
            may be None).
        g : float
            The known bound :math:`g_t \ge 0` of (7).

        Returns
        -------
        EstimatorStep
            The estimate after the call, :math:`\hat y_t`, :math:`\bar e_t` and the law's diagnostics.

        Raises
        ------
        ParameterTypeError
            An argument that is not a real number.
        NonFiniteError
            ``y``, ``u_prev`` or ``g`` is NaN or infinite (the state is unchanged).
        ValidationError
            ``g < 0`` (the state is unchanged).
        EstimatorFault
            The new estimate or a diagnostic is not finite: not applied, the state is unchanged.
        """
        y = val.real_scalar("y", y)
        g = val.real_scalar("g", g)
        if g < 0:
            raise ValidationError("g", "a non-negative bound g_t >= 0 (7)", g)
        with self._lock:
            if self._t is None:
                if u_prev is not None:
                    val.real_scalar("u_prev", u_prev)
                return self._first(y, g)
            u = val.real_scalar("u_prev", u_prev)
            return self._update(y, u, g)

    def _first(self, y: float, g: float) -> EstimatorStep:
        self._x[:] = np.concatenate([[y], self._x0[1:]])  # x_0
        start = dict(zip(("gamma", "f0", "D0", "active"), self._t0(self._est, g)))
        diag = (float(start["gamma"]), math.nan, float(start["f0"]), float(start["D0"]),
                bool(float(start["active"])))
        self._t = 0
        return self._finish(y, g, math.nan, diag, adapted=False)

    def _update(self, y: float, u: float, g: float) -> EstimatorStep:
        t = self._t + 1
        reg = self._reg
        reg.args["u"][0] = u
        reg.evaluate()  # chi_{t-1} = [phi(x_{t-1}), u_{t-1}]   (18)
        self._pred.evaluate()  # yhat_t = theta0_{t-1}^T chi_{t-1}
        yhat = float(self._pred.res["yhat"][0])
        law = self._law
        if self._lib is not None:
            if self._lib.step(self._est_ptr, self._chi_ptr, g, y, self._next_ptr, self._diag_ptr):
                raise EstimatorFault(t)  # inputs are finite and g >= 0 here: the status is an overflow
            dg = self._diag
            diag = (dg.gamma, dg.ebar, dg.f0, dg.D0, dg.active == 1)
        else:
            law.args["g"][0], law.args["y"][0] = g, y
            law.evaluate()
            r = law.res
            # the rule of the generated C: the new estimate and every diagnostic finite
            finite = all(map(math.isfinite, self._est_next.tolist()))
            if not (finite and all(math.isfinite(r[k][0]) for k in DIAGNOSTICS)):
                raise EstimatorFault(t)
            diag = (float(r["gamma"][0]), float(r["ebar"][0]), float(r["f0"][0]), float(r["D0"][0]),
                    bool(r["active"][0]))
        if self._adapting:
            self._est[:] = self._est_next
        self._hist.set_last(1, u)  # u_{t-1} belongs to the row of t - 1
        self._x[:] = np.concatenate([[y], self._x[:-1]])  # x_t   (Basis.shift)
        self._t = t
        return self._finish(y, g, yhat, diag, adapted=self._adapting and diag[4])

    def _finish(self, y, g, yhat, diag, *, adapted) -> EstimatorStep:
        self._hist.append((y, math.nan, g, yhat, *diag), self._est)
        self._last = StepDiagnostics(self._t, *diag)
        return EstimatorStep(self._t, self._est.copy(), yhat, diag[1], diag[0], diag[2], diag[3], diag[4],
                             bool(adapted))

    def predict(self, u) -> float:
        """yhat_{t+1} = theta_t^T phi(x_t) + b_t u: the output the current estimate expects after input u.

        Parameters
        ----------
        u : float
            A candidate :math:`u_t`.

        Returns
        -------
        float
            The prediction of y_{t+1} (with x_t = :attr:`past_outputs`).

        Raises
        ------
        ParameterTypeError, NonFiniteError
            ``u`` not a finite real.
        """
        u = val.real_scalar("u", u)
        with self._lock:
            x = self.past_outputs
            chi = np.array(self._regressor_function(x, u)).ravel()
            return float(self._prediction_function(self._est, chi))

    # -- the record -------------------------------------------------------------------------------
    def history(self) -> EstimationResult:
        """The calls kept (:attr:`history` of the constructor) as arrays, oldest first.

        Returns
        -------
        EstimationResult
            t, y, u (u_t of the row of t is the ``u_prev`` of the call at t + 1: NaN for the
            last call), g, the estimates and diagnostics, and ``yhat`` as an extra column of
            :meth:`EstimationResult.columns`. :func:`symadapt.estimate_offline` on the same
            data gives the same estimates.
        """
        with self._lock:
            first, rows, est = self._hist.arrays()
            t_last = -1 if self._t is None else self._t
        y, u, g, yhat, gamma, ebar, f0, D0, active = rows.T
        return EstimationResult(t=np.arange(first, first + rows.shape[0]), y=y, u=u, g=g, estimate=est,
                                gamma=gamma, ebar=ebar, f0=f0, D0=D0, active=active.astype(bool), d=self.basis.d,
                                T=max(t_last, 0), yhat=yhat, name=self.name)

    # -- copies and pickling ----------------------------------------------------------------------------
    def __getstate__(self) -> dict:
        with self._lock:
            state = {k: self.__dict__[k] for k in _STATE}
            state.update(basis=self.basis, law=self.law, est=self._est.copy(), x=self._x.copy(),
                         hist=copy.deepcopy(self._hist))
            return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        basis, law, est, x, hist = (state.pop(k) for k in ("basis", "law", "est", "x", "hist"))
        self.__dict__.update(state)
        self._ctrl = Controller(basis, law)
        self._lock = threading.Lock()
        self._build()
        self._est[:], self._x[:] = est, x
        self._hist = hist

    def __repr__(self) -> str:
        """``AdaptiveEstimator(basis=..., law=..., backend=..., t=..., adapting=...)``."""
        return (f"AdaptiveEstimator(basis={self.basis!r}, law={self.law.describe()}, "
                f"backend=ControllerBackend.{self._backend.name}, t={self._t}, adapting={self._adapting})")


# what a copy carries: configuration and state (the Functions and buffers are rebuilt)
_STATE = ("_backend", "_p0", "_x0", "_capacity", "name", "_t", "_adapting", "_last")
