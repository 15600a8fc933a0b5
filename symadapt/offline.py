r"""The estimator over recorded data: :func:`estimate_offline` and its result, :class:`EstimationResult`.

No plant and no controller: given the recorded outputs :math:`y_t`, controls :math:`u_t` and bounds :math:`g_t` of a
loop (any loop: the paper's controller, a PID, a person at the valve), the law runs over
them as it would have online,

.. math::

    \chi_{t-1} = [\phi(x_{t-1}), u_{t-1}] \quad (18), \qquad
    \mathrm{estimate}_t = \mathrm{law}(\mathrm{estimate}_{t-1}, \chi_{t-1}, g_t, y_t),

with :math:`x_{t-1} = [y_{t-1}, \dots, y_{t-N}]` from the recorded outputs (and ``x0`` before t = 0).
:math:`\phi` is the basis's own Function (2) and the update the law's own Function (for the paper's
law (15)-(24)), evaluated by CasADi: CasADi's ``map`` over the recorded regressors, then its
``mapaccum`` of the law over time. Fed the y, u, g of a :func:`symadapt.simulate` run, the
estimates are that run's, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _validate as val
from .basis import Basis
from .controller import Controller
from .errors import ParameterTypeError, ShapeError, SymadaptWarning, ValidationError
from .law.protocol import EXPRESSION_KEYS, INITIAL_DIAGNOSTICS, EstimatorLaw
from .results import _EstimateViews, estimate_labels, time_response, write_columns

#: the per-step diagnostics of a result, in the order of :attr:`EstimationResult.columns`
DIAGNOSTICS = ("gamma", "ebar", "f0", "D0", "active")


@dataclass(frozen=True, eq=False)
class EstimationResult(_EstimateViews):
    r"""The estimates of a law over recorded data (or over the calls of an online controller).

    Returned by :func:`estimate_offline` and :meth:`symadapt.AdaptiveController.history`;
    frozen. The views ``theta`` (n, d), ``b``, ``D`` and ``eps`` read the columns of
    ``estimate`` in the order :math:`[\theta, b, D, \varepsilon]` (19).

    Attributes
    ----------
    t : numpy.ndarray
        The times of the rows: 0..n-1 (the last calls kept, for an online object's
        bounded history).
    y, u, g : numpy.ndarray
        The data the law ran on: outputs, controls and bounds :math:`g_t` (length n).
    estimate : numpy.ndarray
        (n, n_estimate): row t is the estimate after :math:`y_t` (row 0 the initial estimate: no
        update at t = 0), ordered :math:`[\theta, b, D, \varepsilon]` (19), then any extra state of the law.
    gamma, ebar, f0, D0 : numpy.ndarray
        The law's diagnostics (25), (16), (15), (21); at t = 0 as in
        :class:`~symadapt.SimulationResult` (:math:`\bar e_0` NaN).
    active : numpy.ndarray
        Bool: True where the estimate moved.
    d : int
        Number of basis functions.
    T : int
        The last time of the data (n - 1 unless the estimate stopped early).
    diverged_at : int or None
        The first step whose estimate was not finite (the arrays stop before it), or None.
    ystar : numpy.ndarray or None
        :math:`y^*_t`, the target of :math:`y_t`, when known (the online controller's history: the target
        given at the call t - 1, NaN at t = 0), else None.
    ystar_next : numpy.ndarray or None
        The targets as given (the online controller's history): entry t is the :math:`y^*_{t+1}`
        passed at call t, so ``ctrl.step(y[t], ystar_next[t], g[t])`` replays the calls; else None.
    yhat : numpy.ndarray or None
        The one-step predictions :math:`\hat y_t = \theta_{0,t-1}^T \chi_{t-1}` (an
        :class:`~symadapt.AdaptiveEstimator`'s history), else None.
    limits : ActuatorLimits or None
        The controller's actuator limits (an online controller's history), for figures.
    true_vector : numpy.ndarray or None
        True [theta, b, D, eps] when known (for reference lines in figures), else None.
    name : str
        A name for titles (default ``"estimate"``).

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(steps=5)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> est = sa.estimate_offline(ex.plant.basis, ex.law, r.y, r.u, r.g, ex.initial)
    >>> bool((est.estimate == r.estimate).all()), est.status
    (True, 'estimated over 5 steps')
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    g: np.ndarray
    estimate: np.ndarray
    gamma: np.ndarray
    ebar: np.ndarray
    f0: np.ndarray
    D0: np.ndarray
    active: np.ndarray
    d: int
    T: int
    diverged_at: int | None = None
    ystar: np.ndarray | None = None
    ystar_next: np.ndarray | None = None
    yhat: np.ndarray | None = None
    limits: object = None
    true_vector: np.ndarray | None = None
    name: str = "estimate"

    @property
    def e(self) -> np.ndarray | None:
        """The tracking error :math:`e_t = y^*_t - y_t` (8) when the targets are known, else None."""
        return None if self.ystar is None else self.ystar - self.y

    @property
    def status(self) -> str:
        """One line: ``"estimated over T steps"``, or where the estimate stopped."""
        if self.diverged_at is None:
            return f"estimated over {self.T} steps"
        return (f"stopped at step {self.diverged_at} of {self.T}: the estimate became non-finite; "
                f"data kept for t = 0..{self.diverged_at - 1}")

    def columns(self) -> dict[str, np.ndarray]:
        """The result as named 1-D columns.

        Returns
        -------
        dict of str to numpy.ndarray
            ``t, y, u``, ``ystar``, ``ystar_next`` and ``yhat`` when known, ``g``, ``theta``
            (``theta_1``.. for d > 1),
            ``b, D, eps, gamma, ebar, f0, D0`` and ``active`` (0/1 ints); a law's extra state
            is not included.
        """
        cols = {"t": self.t, "y": self.y, "u": self.u}
        if self.ystar is not None:
            cols["ystar"] = self.ystar
        if self.ystar_next is not None:
            cols["ystar_next"] = self.ystar_next
        if self.yhat is not None:
            cols["yhat"] = self.yhat
        cols["g"] = self.g
        cols.update(zip(estimate_labels(self.d), self.estimate[:, : self.d + 3].T))
        cols.update(gamma=self.gamma, ebar=self.ebar, f0=self.f0, D0=self.D0,
                    active=self.active.astype(int))
        return cols

    def plot(self, *, true=None, title: str | None = None):
        """The default figure: :func:`symadapt.plotting.overview_figure` (output and target,
        control, estimates with their true values, the dead zone).

        Returns
        -------
        matplotlib.figure.Figure
            Save it with ``fig.savefig(path)`` or :func:`symadapt.plotting.save`.
        """
        from .plotting import overview_figure

        return overview_figure(self, true=true, title=title)

    def to_response(self):
        """The result as a ``control.TimeResponseData`` with named signals.

        Outputs ``y``, ``yhat`` (when known) and the estimate (:func:`~symadapt.results.estimate_labels`:
        ``theta`` or ``theta_1``.., ``b``, ``D``, ``eps``, ``extra_1``..); inputs ``u``, ``g``, and
        ``ystar`` when known (the target of :math:`y_t`). The labels are those of
        :meth:`SimulationResult.to_response` and of :mod:`symadapt.interop`.

        Returns
        -------
        control.TimeResponseData
            Time :attr:`t`; ``title`` and ``sysname`` the result's name.

        Examples
        --------
        >>> import symadapt as sa
        >>> ex = sa.paper_example(steps=5)
        >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
        >>> resp = sa.estimate_offline(ex.plant.basis, ex.law, r.y, r.u, r.g, ex.initial).to_response()
        >>> resp.output_labels, resp.input_labels
        (['y', 'theta', 'b', 'D', 'eps'], ['u', 'g'])
        """
        outputs = {"y": self.y}
        if self.yhat is not None:
            outputs["yhat"] = self.yhat
        outputs.update(zip(estimate_labels(self.d, self.estimate.shape[1]), self.estimate.T))
        inputs = {"u": self.u, "g": self.g}
        if self.ystar is not None:
            inputs["ystar"] = self.ystar
        ok = self.diverged_at is None
        return time_response(self.t, outputs, inputs, title=self.name, success=ok,
                             message=None if ok else self.status)

    def to_csv(self, path) -> Path:
        """Write :meth:`columns` as CSV (floats by ``repr``: exact round trip; t, active as integers).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (overwritten).

        Returns
        -------
        pathlib.Path
            ``path``.
        """
        return write_columns(path, self.columns())


def _series(name: str, value, n: int | None) -> np.ndarray:
    arr = val.finite_array(name, value)
    if arr.ndim != 1 or arr.size < 1:
        raise ShapeError(name, "a 1-D array of recorded values (one per t = 0..T)", f"an array of shape {arr.shape}")
    if n is not None and arr.size != n:
        raise ShapeError(name, f"{n} values, one per t = 0..T like y", f"{arr.size} values")
    return arr


def recorded_data(y, u, g) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Check recorded y, u, g: finite 1-D arrays of one length T + 1, :math:`g \ge 0`.

    Parameters
    ----------
    y, u, g : array_like
        Outputs, controls and bounds :math:`g_t`, indexed by t = 0..T.

    Returns
    -------
    y, u, g : numpy.ndarray
        float64 copies.

    Raises
    ------
    ParameterTypeError, NonFiniteError
        Not a finite real array (the message names the array and the first bad index).
    ShapeError
        Not 1-D, empty, or of different lengths.
    ValidationError
        Some :math:`g_t < 0`.
    """
    y = _series("y", y, None)
    u = _series("u", u, y.size)
    g = _series("g", g, y.size)
    if (g < 0).any():
        k = int(np.argmax(g < 0))
        raise ValidationError("g", "non-negative bounds g_t >= 0 (7)", f"{float(g[k])!r} at index {k}")
    return y, u, g


def _past(y: np.ndarray, x0: np.ndarray, N: int, T: int) -> np.ndarray:
    """(T, N): row t-1 is x_{t-1} = [y_{t-1}, ..., y_{t-N}] for t = 1..T (x0[1:] before t = 0)."""
    history = np.concatenate([x0[1:][::-1], y[:T]])  # y_{1-N} .. y_{T-1}, oldest first
    cols = [history[N - 1 - j: N - 1 - j + T] for j in range(N)]  # column j: y_{t-1-j}
    return np.stack(cols, axis=1)


def first_estimate(basis: Basis, y, u, initial=None, *, x0=None) -> InitialFit:
    """The first estimate of a run on recorded data, with its warnings.

    ``initial`` None: :func:`initial_from_data`, warning (:class:`InitialEstimateWarning`)
    when the samples are not informative. ``initial`` given: returned as the estimate; when an
    informative fit's b has the other sign than ``initial``'s :math:`b_0`, the warning says so.

    Returns
    -------
    InitialFit
        The fit (``estimate`` replaced by ``initial`` when given).
    """
    import warnings

    fit = initial_from_data(basis, y, u, x0=x0)
    d = basis.d
    if initial is None:
        if not fit.informative:
            warnings.warn(f"initial estimate: {fit.reason}; starting from theta = 0, b = 1, D = eps = 0, which "
                          "assumes b > 0: give the initial estimate (--initial) with the sign of the true b",
                          InitialEstimateWarning, stacklevel=3)
        return fit
    p = np.asarray(initial, dtype=float)
    if fit.informative and np.sign(p[d]) != np.sign(fit.estimate[d]):
        warnings.warn(f"initial estimate: b_0 = {p[d]:.4g} has the opposite sign of the least-squares fit "
                      f"b = {fit.estimate[d]:.4g} (+- {fit.b_stderr:.2g}) on the first {fit.samples} samples; the law "
                      "keeps the sign of b_0 (the estimate never crosses 0)", InitialEstimateWarning, stacklevel=3)
    return InitialFit(p, fit.samples, fit.informative, fit.reason, fit.b_stderr)


#: samples the least-squares first estimate uses by default: 10 (d + 1), at least 20
FIT_SAMPLES_PER_PARAMETER, FIT_MIN_SAMPLES = 10, 20
#: the regressors of the fit are informative when their condition number is below this
FIT_MAX_CONDITION = 1e8


class InitialEstimateWarning(SymadaptWarning):
    """The first estimate on recorded data is a guess: the data do not determine it, or a given
    :math:`b_0` has the opposite sign of what they show."""


@dataclass(frozen=True)
class InitialFit:
    r"""A first estimate from the first samples of a log: least squares on (3) without :math:`v`, :math:`\Delta`.

    Attributes
    ----------
    estimate : numpy.ndarray
        :math:`[\theta, b, D, \varepsilon]` with :math:`D = \varepsilon = 0` (the dead zone learns the bounds); the
        fallback
        :math:`\theta = 0`, :math:`b = 1` when not ``informative``.
    samples : int
        The steps t = 1..samples that were fitted.
    informative : bool
        The regressors :math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]` have full rank d + 1, condition
        number below :data:`FIT_MAX_CONDITION`, and the fitted b differs from 0 by more than
        two standard errors (so its sign is what the data show).
    reason : str
        Why not informative ("" when informative).
    b_stderr : float
        The standard error of the fitted b (NaN when not computed).
    """

    estimate: np.ndarray
    samples: int
    informative: bool
    reason: str = ""
    b_stderr: float = float("nan")


def initial_from_data(basis: Basis, y, u, *, x0=None, samples: int | None = None) -> InitialFit:
    r"""Least squares of :math:`y_t = \theta^T \phi(x_{t-1}) + b u_{t-1}` (3) on the first samples of a log.

    Parameters
    ----------
    basis : Basis
        The basis :math:`\phi` (2).
    y, u : array_like
        The recorded outputs and controls, t = 0..T (as :func:`estimate_offline`).
    x0 : array_like, optional
        Past outputs :math:`[y_0, \dots, y_{1-N}]` (only ``x0[1:]`` is read; default zeros).
    samples : int, optional
        Fit the steps t = 1..samples (default :math:`\min(T, \max(20, 10 (d + 1)))`).

    Returns
    -------
    InitialFit
        The estimate :math:`[\theta, b, 0, 0]`; when the samples are not informative (rank, condition,
        b indistinguishable from 0), ``informative`` is False, ``reason`` says why and the
        estimate is the fallback :math:`\theta = 0`, :math:`b = 1`.

    Raises
    ------
    ParameterTypeError, ShapeError, NonFiniteError, ValidationError
        Bad data (as :func:`estimate_offline`), ``samples`` not an integer in 1..T.

    Examples
    --------
    >>> import casadi as cs, numpy as np, symadapt as sa
    >>> u = np.random.default_rng(0).uniform(-1, 1, 201)
    >>> y = np.zeros(201)
    >>> for t in range(200):
    ...     y[t + 1] = 0.6 * np.sin(y[t]) - 1.3 * u[t]
    >>> fit = sa.initial_from_data(sa.Basis.from_callable(lambda x: [cs.sin(x[0])], N=1), y, u)
    >>> fit.informative, fit.samples, np.round(fit.estimate, 6).tolist()
    (True, 20, [0.6, -1.3, 0.0, 0.0])
    """
    if not isinstance(basis, Basis):
        raise ParameterTypeError("basis", "a symadapt.Basis", basis)
    y, u, _ = recorded_data(y, u, np.zeros(np.shape(y)))  # g plays no part in the fit
    x0 = val.past_outputs("x0", x0, basis.N)
    T, d = y.size - 1, basis.d
    if samples is None:
        n = min(T, max(FIT_MIN_SAMPLES, FIT_SAMPLES_PER_PARAMETER * (d + 1)))
    else:
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)):
            raise ParameterTypeError("samples", "an integer number of steps", samples)
        if not 1 <= samples <= T:
            raise ValidationError("samples", f"a number of steps in 1..{T} (the log's T)", samples)
        n = int(samples)
    fallback = np.r_[np.zeros(d), 1.0, 0.0, 0.0]
    if n < 1:
        return InitialFit(fallback, 0, False, "the log has no step t >= 1")
    X = _past(y, x0, basis.N, n)
    phi = np.array(basis.function.map(n)(X.T)).reshape(d, n)
    A = np.vstack([phi, u[None, :n]]).T  # rows chi_{t-1}, t = 1..n   (18)
    rhs = y[1:n + 1]
    if not np.all(np.isfinite(A)):
        return InitialFit(fallback, n, False, "phi is not finite on these samples")
    sv = np.linalg.svd(A, compute_uv=False)
    rank = int(np.sum(sv > sv[0] * 1e-12)) if sv.size and sv[0] > 0 else 0
    if rank < d + 1:
        return InitialFit(fallback, n, False, f"the regressors [phi(x_t-1), u_t-1] of {n} samples have rank {rank} "
                          f"< {d + 1} (u or the outputs do not vary enough)")
    cond = sv[0] / sv[-1]
    if cond > FIT_MAX_CONDITION:
        return InitialFit(fallback, n, False, f"the regressors of {n} samples are ill-conditioned "
                          f"(condition number {cond:.3g} > {FIT_MAX_CONDITION:g})")
    coef, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    resid = rhs - A @ coef
    dof = n - (d + 1)
    s2 = float(resid @ resid) / dof if dof > 0 else float("nan")
    cov = s2 * np.linalg.inv(A.T @ A) if dof > 0 else np.full((d + 1, d + 1), np.nan)
    se_b = float(np.sqrt(max(cov[d, d], 0.0))) if dof > 0 else float("nan")
    b = float(coef[d])
    if not (dof > 0 and abs(b) > 2.0 * se_b) or b == 0.0:
        why = (f"the fitted b = {b:.4g} is within two standard errors ({se_b:.3g}) of 0" if dof > 0
               else f"{n} samples leave no degree of freedom to tell b from 0 (need more than {d + 1})")
        return InitialFit(fallback, n, False, why, se_b)
    return InitialFit(np.r_[coef, 0.0, 0.0], n, True, "", se_b)


def estimate_offline(basis: Basis, law: EstimatorLaw, y, u, g, initial=None, *, x0=None,
                     name: str = "estimate") -> EstimationResult:
    r"""Run the estimator over recorded data: no plant, no controller.

    For t = 1..T the law updates with chi_{t-1} = [phi(x_{t-1}), u_{t-1}] (18), g_t and
    y_t, exactly as the closed loop does (docs/conventions.md); at t = 0 there is no update.
    The basis's Function phi (2) is mapped over the recorded regressors and the law's step
    Function accumulated over time, both by CasADi: the result equals the estimates of a
    :func:`symadapt.simulate` run fed its own y, u, g, bit for bit.

    Parameters
    ----------
    basis : Basis
        The basis phi of the model (2).
    law : EstimatorLaw
        The law (``law.d == basis.d``): the paper's :class:`~symadapt.AdaptiveLaw`, a
        baseline estimator of :mod:`symadapt.baselines.laws` (RLS, gradient, ...) or your
        own.
    y, u, g : array_like
        The recorded outputs :math:`y_t`, controls :math:`u_t` and bounds :math:`g_t \ge 0` for t = 0..T (one
        length; :math:`u_T` and :math:`g_0` enter only the diagnostics of t = 0 and nothing, as in a run).
    initial : array_like, optional
        The initial estimate :math:`[\theta, b, D, \varepsilon]` (:math:`b \ne 0`, :math:`D \ge 0`, :math:`\varepsilon
        \ge 0`), or the law's
        full state. Default: the least-squares fit of :func:`initial_from_data` on the first
        samples (10 (d + 1), at least 20), with :math:`D = \varepsilon = 0`; when those samples do not
        determine it (rank, condition, b within two standard errors of 0) :math:`\theta = 0`, :math:`b = 1`
        and an :class:`InitialEstimateWarning` says so. A given :math:`b_0` whose sign is the
        opposite of an informative fit's also gets that warning (the law keeps the sign of
        :math:`b_0`: the estimate cannot cross :math:`b = 0`).
    x0 : array_like, optional
        The past outputs :math:`[y_0, y_{-1}, \dots, y_{1-N}]` as in :func:`symadapt.simulate`; :math:`y_0` is
        ``y[0]``, so only ``x0[1:]`` is read (default zeros).
    name : str
        A name for titles of figures of the result.

    Returns
    -------
    EstimationResult
        The estimates and diagnostics for t = 0..T; an estimate that becomes non-finite (a
        printed variant diverging) stops there (``diverged_at``).

    Raises
    ------
    ParameterTypeError
        ``basis`` is not a Basis, ``law`` not an EstimatorLaw, or data / ``initial`` / ``x0``
        not real arrays.
    ShapeError
        ``law.d != basis.d``; ``y``, ``u``, ``g`` not 1-D arrays of one length; ``initial``
        or ``x0`` of the wrong length.
    NonFiniteError
        NaN or infinity in the data, ``initial`` or ``x0`` (the message names the index).
    ValidationError
        Some :math:`g_t < 0`; ``initial`` with :math:`b_0 = 0`, :math:`D_0 < 0` or :math:`\varepsilon_0 < 0`; a law
        whose update
        reads the set-point (a fixed-gain controller of :mod:`symadapt.baselines.linearized`).

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.baselines.laws import RLS
    >>> ex = sa.paper_example(steps=30)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> est = sa.estimate_offline(ex.plant.basis, RLS(1), r.y, r.u, r.g, ex.initial)
    >>> est.estimate.shape       # [theta, b, D, eps] and the upper triangle of RLS's 2 x 2 covariance
    (31, 7)
    """
    ctrl = Controller(basis, law)  # checks basis, law and their d
    if type(law).controller_expressions is not EstimatorLaw.controller_expressions:
        raise ValidationError("law", "an estimator whose update needs no set-point (this law's state follows y*_t, "
                              "as a fixed-gain controller's integrator does: run it in a loop, AdaptiveController "
                              "or simulate)", type(law).__name__)
    y, u, g = recorded_data(y, u, g)
    x0 = val.past_outputs("x0", x0, basis.N)
    p0 = law.check_initial(first_estimate(basis, y, u, initial, x0=x0).estimate if initial is None else initial)
    if initial is not None:
        first_estimate(basis, y, u, p0, x0=x0)  # warns when b_0 has the sign opposite to the data's
    if not isinstance(name, str):
        raise ParameterTypeError("name", "a string (the title of figures)", name)
    T, NE, d = y.size - 1, ctrl.n_estimate, basis.d
    start = law.initial_function()(estimate=p0, g=g[0])
    est = np.empty((T + 1, NE))
    est[0] = p0
    diag = {k: np.empty(T + 1) for k in DIAGNOSTICS}
    for k in INITIAL_DIAGNOSTICS:
        diag[k][0] = float(start[k])
    diag["ebar"][0] = np.nan  # there is no chi_{-1}
    if T > 0:
        X = _past(y, x0, basis.N, T)
        phi = np.array(basis.function.map(T)(X.T)).reshape(d, T)  # phi(x_{t-1}), t = 1..T   (2)
        chi = np.vstack([phi, u[None, :T]])  # chi_{t-1} = [phi(x_{t-1}), u_{t-1}]   (18)
        F = law.casadi_function().mapaccum(f"{law.function_name}_offline", T, 1)
        out = dict(zip(EXPRESSION_KEYS, F(p0, chi, g[None, 1:], y[None, 1:])))
        est[1:] = np.array(out["estimate_next"]).T
        for k in DIAGNOSTICS:
            diag[k][1:] = np.array(out[k]).ravel()
    bad = ~np.isfinite(est).all(axis=1)
    stop = int(np.argmax(bad)) if bad.any() else None
    n = T + 1 if stop is None else stop
    return EstimationResult(
        t=np.arange(n), y=y[:n], u=u[:n], g=g[:n], estimate=est[:n], gamma=diag["gamma"][:n],
        ebar=diag["ebar"][:n], f0=diag["f0"][:n], D0=diag["D0"][:n], active=diag["active"][:n].astype(bool),
        d=d, T=T, diverged_at=stop, name=name)
