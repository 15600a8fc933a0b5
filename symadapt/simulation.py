r"""Closed-loop simulation: :func:`simulate` for one run, :func:`simulate_batch` for many.

Both evaluate the Functions of one closed loop (:class:`symadapt.controller.ClosedLoop`):
``simulate`` through CasADi's own evaluator, step by step; ``simulate_batch`` through the
same Functions generated to C, rewritten to run over SIMD lanes and compiled for this CPU
(:mod:`symadapt._compiled`; without a C compiler, through CasADi's ``mapaccum``/``map``).
All of them agree bit for bit. ``simulate_batch`` records full trajectories, a subset of
them, or per-run metrics streamed inside the loop (:mod:`symadapt.metrics`). Time runs
:math:`t = 0, \dots, T` with no update at :math:`t = 0`; the step at :math:`t` steers :math:`y_{t+1}` to
:math:`y^*_{t+1}`, so :math:`e_t = y^*_t - y_t = -\bar e_t` for :math:`t \ge 1` (docs/conventions.md).
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np

from . import _compiled
from . import _validate as val
from ._progress import Progress
from .controller import START_OUTPUTS, STEP_OUTPUTS, ActuatorLimits, ClosedLoop, closed_loop
from .errors import BuildError, CompilerWarning, ParameterTypeError, ShapeError, ValidationError
from .growth import warn_if_not_c1
from .law.protocol import EstimatorLaw
from .metrics import RUN_ARRAYS, BatchMetrics, batch_metrics, metrics_from_trajectories
from .plant import Plant
from .results import RECORDABLE, TRAJECTORY, Backend, BatchResult, SimulationResult, make_result
from .signals import Scenario, ScenarioBatch

_SIGNALS = ("ystar", "v", "Delta", "g")
_DIAG = ("gamma", "ebar", "f0", "D0", "active")
_DIAG0 = ("gamma", "f0", "D0", "active")  # ebar_0 does not exist (no chi_{-1}): NaN


def simulate(plant: Plant, law: EstimatorLaw, scenario: Scenario, initial, *, x0=None, u_limits=None,
             du_max=None) -> SimulationResult:
    r"""Simulate one closed-loop run: plant (3), the law (the paper's: (15)-(24)), control (11).

    Evaluates :attr:`ClosedLoop.init_function` at :math:`t = 0` (no update, :math:`u_0` from (11)) and
    :attr:`ClosedLoop.step_function` for :math:`t = 1, \dots, T` with CasADi's own evaluator; the step at
    :math:`t` reads :math:`v_t`, :math:`\Delta_t`, :math:`g_t` and the target :math:`y^*_{t+1}` of the control
    :math:`u_t`
    (:attr:`Scenario.ystar_next`, docs/conventions.md).

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d`` must equal ``plant.d``): the paper's
        :class:`~symadapt.law.AdaptiveLaw`, any baseline of :mod:`symadapt.baselines` or a
        user's own EstimatorLaw runs the same way.
    scenario : Scenario
        ``ystar``, ``v``, ``Delta``, ``g`` of length :math:`T + 1` (:math:`y^*_t` the target of :math:`y_t`).
    initial : array_like
        The initial estimate :math:`[\theta, b, D, \varepsilon]` (:math:`b \ne 0`, :math:`D \ge 0`,
        :math:`\varepsilon \ge 0`), or the law's full state of length ``law.n_estimate``.
    x0 : array_like, optional
        Initial past outputs :math:`[y_0, \dots, y_{1-N}]` (default zeros).
    u_limits : tuple of float or ActuatorLimits, optional
        Actuator range ``(lo, hi)``: :math:`u_t` is the limited value of (11), and the law's regressor
        holds that applied :math:`u` (:class:`~symadapt.ActuatorLimits`).
    du_max : float, optional
        Actuator rate limit, :math:`|u_t - u_{t-1}| \le` ``du_max``.

    Returns
    -------
    SimulationResult
        A run whose state (estimate, u, y) becomes non-finite, or whose control becomes
        singular (:math:`b_t = 0`), stops there: ``diverged_at`` is that step and the arrays end
        before it (empty when :math:`u_0` already fails).

    Raises
    ------
    ParameterTypeError
        ``plant`` is not a Plant, ``law`` not an EstimatorLaw, ``scenario`` not a
        Scenario, or ``initial`` / ``x0`` not real arrays.
    ShapeError
        ``law.d != plant.d``, or ``initial`` / ``x0`` of the wrong length.
    NonFiniteError
        ``initial`` or ``x0`` holds NaN or infinity.
    ValidationError
        ``initial`` with :math:`b_0 = 0`, :math:`D_0 < 0` or :math:`\varepsilon_0 < 0` (or extra state the law
        refuses); limits with ``lo >= hi`` or ``du_max <= 0``.

    Warns
    -----
    GrowthWarning
        Once per basis, when the plant's basis is not (C1) (:mod:`symadapt.growth`).

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(seed=0)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> r.status, r.estimate.shape, r.V_increases()
    ('completed 100 steps', (101, 4), 0)
    >>> bool(abs(r.e[1:] + r.ebar[1:]).max() < 1e-12)     # e_t = -ebar_t (8), (11), (16)
    True
    >>> sat = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial, u_limits=(-1.0, 1.0))
    >>> float(abs(sat.u).max())
    1.0
    """
    cl = _loop(plant, law, ActuatorLimits.of(u_limits, du_max))
    if not isinstance(scenario, Scenario):
        raise ParameterTypeError("scenario", "a symadapt.Scenario (argument order: plant, law, scenario, initial)",
                                 scenario)
    p = law.check_initial(initial)
    x = val.past_outputs("x0", x0, plant.N)
    T = scenario.T
    est = np.full((T + 1, law.n_estimate), np.nan)
    traj = {k: np.full(T + 1, np.nan) for k in TRAJECTORY}
    ys = scenario.ystar_next  # y*_{t+1}: what u_t steers to
    vs, ds, gs = scenario.v, scenario.Delta, scenario.g
    start = dict(zip(START_OUTPUTS, cl.init_function(p, x, ys[0], gs[0])))
    u = float(start["u"])
    stop = None if np.isfinite(u) and not float(start["singular"]) else 0
    reason = None if stop is None else _why(bool(np.isfinite(u)))
    if stop is None:
        est[0] = p
        traj["y"][0] = x[0]
        traj["u"][0] = u
        for k in _DIAG0:
            traj[k][0] = float(start[k])
    step = cl.step_function
    i = {k: j for j, k in enumerate(STEP_OUTPUTS)}
    for t in range(1, T + 1) if stop is None else ():
        out = step(p, x, u, ys[t], vs[t], ds[t], gs[t])
        p_next = np.array(out[i["estimate_next"]]).ravel()
        u = float(out[i["u_next"]])
        y = float(out[i["y"]])
        finite = bool(np.all(np.isfinite(p_next)) and np.isfinite(u) and np.isfinite(y))
        if not finite or float(out[i["singular"]]):
            stop, reason = t, _why(finite)
            break
        p, x = p_next, np.array(out[i["x_next"]]).ravel()
        est[t] = p
        traj["u"][t] = u
        traj["y"][t] = y
        for k in _DIAG:
            traj[k][t] = float(out[i[k]])
    n = T + 1 if stop is None else stop
    return make_result(plant, scenario, est[:n], {k: a[:n] for k, a in traj.items()}, stop, reason)


def _loop(plant, law, limits) -> ClosedLoop:
    """The one entry of a user's loop: plant, law and limits checked once (:func:`closed_loop`),
    the growth warning issued once; everything after takes the returned loop as it is."""
    cl = closed_loop(plant, law, limits)
    warn_if_not_c1(plant.basis, stacklevel=4)  # (C2): the paper's stability result does not cover this loop
    return cl


def _why(finite: bool) -> str:
    """Why a run stopped: a singular control when every value was finite, else an overflow (the
    inputs of every step are finite, so a non-finite value is an overflow)."""
    return ("singular control (b_t = 0)" if finite else
            "overflow (a value of the step was not finite in double precision: state, u or y)")


def _broadcast(cl: ClosedLoop, scenarios, initials, x0):
    """The scenarios, initial states and past outputs of a batch, checked against the loop ``cl``,
    and the number of runs :math:`B`."""
    law = cl.law
    if isinstance(scenarios, Scenario):
        scenarios = ScenarioBatch.from_scenarios((scenarios,))
    elif not isinstance(scenarios, ScenarioBatch):
        if isinstance(scenarios, (str, bytes)) or not hasattr(scenarios, "__iter__"):
            raise ParameterTypeError("scenarios", "a Scenario, a ScenarioBatch or a sequence of Scenarios", scenarios)
        scenarios = ScenarioBatch.from_scenarios(scenarios)
    init = np.atleast_2d(law.check_initial(initials, "initials", batch=True))
    nx = cl.N
    x0 = np.zeros((1, nx)) if x0 is None else np.atleast_2d(val.finite_array("x0", x0))
    if x0.ndim != 2 or x0.shape[1] != nx:
        raise ShapeError("x0", f"initial past outputs of length N = {nx} (or a (B, N) array)", f"shape {x0.shape}")
    counts = {len(scenarios), init.shape[0], x0.shape[0]} - {1}
    if len(counts) > 1:
        raise ShapeError("initials", "as many rows as scenarios (or one, to broadcast)",
                         f"{init.shape[0]} rows for {len(scenarios)} scenarios and {x0.shape[0]} x0 rows")
    B = counts.pop() if counts else 1
    return scenarios, init, x0, B


def simulate_batch(plant: Plant, law: EstimatorLaw, scenarios: Scenario | ScenarioBatch | Sequence[Scenario],
                   initials, *, x0=None, backend: Backend = Backend.AUTO, threads: int | None = None,
                   chunk_size: int | None = None, progress: bool = False, record="full", tail: float | None = None,
                   V_rtol: float | None = None, V_atol: float | None = None, samples=None,
                   out=None, u_limits=None, du_max=None) -> BatchResult | BatchMetrics:
    r"""Simulate many closed-loop runs: one per scenario and/or initial estimate.

    The number of runs :math:`B` is the common count of scenarios, rows of ``initials`` and rows
    of ``x0``, where a count of 1 broadcasts; with :math:`S > 1` scenarios run :math:`i` uses scenario
    ``i % S``. The compiled path runs CasADi's generated step over SIMD lanes (several
    runs per instruction); every run equals :func:`simulate` of the same inputs bit for
    bit, whatever the backend, ``record``, ``threads`` and ``chunk_size``.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (as in :func:`simulate`).
    scenarios : Scenario, ScenarioBatch or sequence of Scenario
        Signals of one horizon :math:`T` (a ScenarioBatch avoids stacking them on every call).
    initials : array_like
        One estimate (:math:`d + 3`) or a :math:`(B, d + 3)` array (or full states of length
        ``law.n_estimate``), each checked as in :func:`simulate`.
    x0 : array_like, optional
        One :math:`(N,)` or :math:`(B, N)` array of initial past outputs (default zeros).
    backend : Backend
        ``Backend.AUTO`` (default): compiled C, falling back to CasADi's ``mapaccum``/``map``
        with a :class:`~symadapt.errors.CompilerWarning`; ``Backend.COMPILED``: compiled C
        only; ``Backend.CASADI``: CasADi only.
    threads : int, optional
        Worker threads of the compiled path (default: all cores); the CasADi path ignores it.
    chunk_size : int, optional
        Runs per task; results are bitwise identical whatever ``threads`` and ``chunk_size``.
    progress : bool
        Show a one-line progress bar on stderr.
    record : str or sequence of str
        ``"full"`` (default): every trajectory (:class:`BatchResult`); a subset of
        :data:`~symadapt.results.RECORDABLE` such as ``("y", "u", "b")``: only those
        arrays (a :class:`BatchResult` whose other arrays are None; less memory and
        bandwidth); ``"metrics"``: per-run metrics computed inside the loop, nothing of
        size :math:`T` kept (:class:`~symadapt.metrics.BatchMetrics`).
    tail : float, optional
        ``record="metrics"``: the fraction of the horizon of the tail metrics, in :math:`(0, 1]`
        (default 0.2: the tail is :math:`t = k_0, \dots, T`,
        :math:`k_0 = T + 1 - \max(1, \lceil \text{tail} \cdot T \rceil)`).
    V_rtol, V_atol : float, optional
        ``record="metrics"``: :math:`V_t` counts as an increase when
        :math:`V_t > V_{t-1} (1 + V_{rtol}) + V_{atol}` (default 0, 0).
    samples : sequence of int, optional
        ``record="metrics"``: times :math:`0, \dots, T` at which :math:`y`, :math:`u` and the estimate are kept.
    out : BatchResult or BatchMetrics, optional
        A result of an earlier call with the same ``record``, :math:`B`, :math:`T` and law: its arrays are
        overwritten and shared by the returned result (no new memory for callers that run
        many batches).
    u_limits, du_max : optional
        Actuator limits, as in :func:`simulate`.

    Returns
    -------
    BatchResult or BatchMetrics
        Singletons broadcast to :math:`B` runs; a run that stops holds NaN from ``diverged_at[i]``
        on (metrics: over the steps it completed).

    Raises
    ------
    BuildError
        ``backend=Backend.COMPILED`` and no working C compiler (CompilerUnavailable) or a
        compilation that failed (CompilerError).
    ParameterTypeError
        As :func:`simulate`; also ``backend`` not a Backend, ``scenarios`` neither a
        Scenario, a ScenarioBatch nor a non-empty sequence of Scenarios, ``threads`` /
        ``chunk_size`` not an integer, ``record`` neither a string nor a sequence of names,
        ``out`` not a result of the right kind.
    ShapeError
        As :func:`simulate`; also scenarios of different horizons, ``x0`` without :math:`N`
        columns, row counts that neither agree nor are 1, or ``out`` of other shapes.
    NonFiniteError, ValidationError
        As :func:`simulate` (the row is named); ValidationError also for ``threads`` or
        ``chunk_size`` :math:`< 1`, an unknown ``record`` name, metric options without
        ``record="metrics"`` or out of range.

    Warns
    -----
    GrowthWarning
        Once per basis (and process), when the plant's basis is not (C1).

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(steps=20)
    >>> batch = sa.paper_scenarios(range(4), steps=20)
    >>> res = sa.simulate_batch(ex.plant, ex.law, batch, ex.initial, backend=sa.Backend.CASADI)
    >>> one = sa.simulate(ex.plant, ex.law, batch[2], ex.initial)
    >>> res.B, bool((res.run(2).y == one.y).all())
    (4, True)
    >>> m = sa.simulate_batch(ex.plant, ex.law, batch, ex.initial, record="metrics", backend=sa.Backend.CASADI)
    >>> bool(m.max_abs_u[2] == abs(one.u).max())
    True
    """
    cl = _loop(plant, law, ActuatorLimits.of(u_limits, du_max))
    backend = val.enum_member("backend", backend, Backend)
    scenarios, init, x0, B = _broadcast(cl, scenarios, initials, x0)
    threads, chunk_size = _threads_chunks(threads, chunk_size)
    names = _record(record)
    T, S = scenarios.T, len(scenarios)
    request = _request(names, T, tail, V_rtol, V_atol, samples)
    inputs = _compiled.BatchInputs(
        B=B, T=T, signals={k: getattr(scenarios, k) for k in _SIGNALS}, initials=np.ascontiguousarray(init),
        x0=np.ascontiguousarray(x0), true_vectors=_true_vectors(plant, scenarios.eps_bound, scenarios.D_bound))
    scenario_index = np.arange(B) % S if S > 1 else np.zeros(B, dtype=int)
    if names == "metrics":
        return _metrics(cl, inputs, request, backend=backend, threads=threads, chunk_size=chunk_size,
                        progress=progress, out=out, scenario_index=scenario_index)
    bar = Progress(B, label="simulate_batch", unit="runs", per_item=T) if progress else None
    lib = _library(cl, backend)
    full = names is None
    wanted = TRAJECTORY + ("estimate",) if full else names
    arrays, parts = _record_outputs(out, full, wanted, B, T, cl.n_estimate, law.d)
    if lib is not None:
        channels = _compiled.record_channels(arrays, parts, B, T, cl.n_estimate, law.d)
        params = _compiled.record_params(lib, inputs, channels, arrays["diverged"])
        _compiled.run_chunks(lib, params, B, threads, chunk_size, bar)
        used = Backend.COMPILED
    else:
        res = _compiled.casadi_batch(cl, inputs, chunk_size, bar)
        for k, a in arrays.items():
            a[...] = res[k]
        for k, a in parts.items():
            a[...] = _part_of(res["estimate"], k, law.d)
        used = Backend.CASADI
    ystar = scenarios.ystar if S == B else np.broadcast_to(scenarios.ystar, (B, T + 1))
    return BatchResult(ystar=ystar, estimate=arrays.get("estimate"), **{k: arrays.get(k) for k in TRAJECTORY},
                       diverged_at=arrays["diverged"], backend=used, plant=plant, scenarios=scenarios,
                       scenario_index=scenario_index, recorded=None if full else tuple(names),
                       parts=parts or None)


def simulate_metrics(plant: Plant, law: EstimatorLaw, inputs: _compiled.BatchInputs,
                     request: _compiled.MetricsRequest, *, backend: Backend = Backend.AUTO,
                     threads: int | None = None, chunk_size: int | None = None, progress: bool = False,
                     out: BatchMetrics | None = None, scenario_index: np.ndarray | None = None,
                     limits: ActuatorLimits | None = None) -> BatchMetrics:
    r"""The per-run metrics of a batch given as driver inputs (``simulate_batch(record="metrics")``).

    For callers that build the signals themselves (the campaigns): the arrays of
    ``inputs`` are read as they are (any non-negative strides, e.g. time-major signals),
    checked for shape, dtype and layout only.

    Parameters
    ----------
    plant : Plant
        The plant (its true :math:`[\theta, b]` for the parameter error).
    law : EstimatorLaw
        The law.
    inputs : symadapt._compiled.BatchInputs
        Signals, initial states, true vectors.
    request : symadapt._compiled.MetricsRequest
        Tail, :math:`V` tolerances, sample times.
    backend, threads, chunk_size, progress, out
        As for :func:`simulate_batch`.
    scenario_index : numpy.ndarray, optional
        :math:`(B,)` the scenario of each run (default zeros).
    limits : ActuatorLimits, optional
        The controller's actuator limits.

    Returns
    -------
    BatchMetrics
        The metrics.

    Raises
    ------
    BuildError
        ``backend=Backend.COMPILED`` without a working compiler (CompilerUnavailable) or with
        one that failed (CompilerError).
    ParameterTypeError, ShapeError
        An input or ``out`` array of the wrong type, shape or layout.
    """
    cl = _loop(plant, law, limits)
    threads, chunk_size = _threads_chunks(threads, chunk_size)
    return _metrics(cl, inputs, request, backend=val.enum_member("backend", backend, Backend), threads=threads,
                    chunk_size=chunk_size, progress=progress, out=out, scenario_index=scenario_index)


def _metrics(cl: ClosedLoop, inputs: _compiled.BatchInputs, request: _compiled.MetricsRequest, *, backend: Backend,
             threads, chunk_size, progress, out, scenario_index) -> BatchMetrics:
    """:func:`simulate_metrics` on a loop already built and checked (:func:`_loop`): trusted as it is."""
    plant, law = cl.plant, cl.law
    B, T, NE = inputs.B, inputs.T, cl.n_estimate
    bounds = inputs.true_vectors is not None
    arrays = _metric_outputs(out, B, NE, bounds, len(request.sample_times))
    true_param = np.concatenate([plant.theta, [plant.b]]).astype(float)
    bar = Progress(B, label="simulate_batch", unit="runs", per_item=T) if progress else None
    lib = _library(cl, backend)
    k0 = request.tail_start(T)
    if lib is not None:
        params = _compiled.metrics_params(lib, inputs, request, true_param, arrays)
        _compiled.run_chunks(lib, params, B, threads, chunk_size, bar)
        used = Backend.COMPILED
    else:
        full = _compiled.casadi_batch(cl, inputs, chunk_size, bar)
        tv = None if not bounds else np.broadcast_to(inputs.true_vectors, (B, inputs.true_vectors.shape[1]))
        ref = metrics_from_trajectories(
            estimate=full["estimate"], y=full["y"], u=full["u"], active=full["active"], diverged=full["diverged"],
            ystar=_compiled.signal_rows(inputs.signals["ystar"], B, T),
            g=_compiled.signal_rows(inputs.signals["g"], B, T), d=law.d, k0=k0, true_param=true_param,
            true_vectors=tv, V_rtol=request.V_rtol, V_atol=request.V_atol, sample_times=request.sample_times)
        for k, a in arrays.items():
            if a is not None:
                a[...] = ref[k]
        used = Backend.CASADI
    index = np.zeros(B, dtype=int) if scenario_index is None else scenario_index
    return batch_metrics(arrays, tail=request.tail, tail_start=k0, T=T, sample_times=request.sample_times,
                         backend=used, plant=plant, scenario_index=index)


def _threads_chunks(threads, chunk_size):
    if threads is not None:
        threads = val.positive_int("threads", threads)
    if chunk_size is not None:
        chunk_size = val.positive_int("chunk_size", chunk_size)
    return threads, chunk_size


def _record(record):
    """None for "full", "metrics", or the tuple of names of a subset."""
    if isinstance(record, str):
        if record in ("full", "metrics"):
            return None if record == "full" else "metrics"
        record = (record,)
    if isinstance(record, bytes) or not hasattr(record, "__iter__"):
        raise ParameterTypeError("record", "'full', 'metrics' or a sequence of signal names", record)
    names = tuple(record)
    if not names or not all(isinstance(n, str) for n in names):
        raise ParameterTypeError("record", "'full', 'metrics' or a non-empty sequence of signal names", record)
    unknown = [n for n in names if n not in RECORDABLE]
    if unknown:
        raise ValidationError("record", f"'full', 'metrics' or names among {', '.join(RECORDABLE)}", unknown[0])
    return tuple(dict.fromkeys(names))


def _request(names, T, tail, V_rtol, V_atol, samples):
    given = {k: v for k, v in (("tail", tail), ("V_rtol", V_rtol), ("V_atol", V_atol), ("samples", samples))
             if v is not None}
    if names != "metrics":
        if given:
            name = next(iter(given))
            raise ValidationError(name, "an option of record='metrics' only", given[name])
        return None
    tail = 0.2 if tail is None else val.real_scalar("tail", tail)
    if not 0 < tail <= 1:
        raise ValidationError("tail", "a fraction of the horizon in (0, 1]", tail)
    tol = []
    for name, value in (("V_rtol", V_rtol), ("V_atol", V_atol)):
        value = 0.0 if value is None else val.real_scalar(name, value)
        if value < 0:
            raise ValidationError(name, "a non-negative tolerance", value)
        tol.append(value)
    times = ()
    if samples is not None:
        arr = np.asarray(samples)
        if arr.ndim != 1 or arr.dtype.kind not in "iu":
            raise ParameterTypeError("samples", "a sequence of integer times", samples)
        if arr.size and (arr.min() < 0 or arr.max() > T):
            raise ValidationError("samples", f"times in 0..T = 0..{T}", samples)
        times = tuple(int(t) for t in np.unique(arr))
    return _compiled.MetricsRequest(tail=tail, V_rtol=tol[0], V_atol=tol[1], sample_times=times)


def _true_vectors(plant, eps_bound, D_bound):
    r""":math:`(S, d + 3)` true :math:`[\theta, b, D, \varepsilon]` per scenario (the layout of
    ``Plant.true_extended``)."""
    if eps_bound is None or D_bound is None:
        return None
    d = plant.d
    out = np.tile(plant.true_extended(0.0, 0.0), (len(eps_bound), 1))
    out[:, d + 1] = D_bound
    out[:, d + 2] = eps_bound
    return out


def _library(cl, backend):
    if backend is Backend.CASADI:
        return None
    try:
        return compiled(cl)
    except BuildError as exc:
        if backend is Backend.COMPILED:
            raise
        warnings.warn(f"no working C compiler ({str(exc).splitlines()[0]}); using CasADi map/mapaccum "
                      "(slower)", CompilerWarning, stacklevel=3)
    return None


def _part_of(estimate, name, d):
    j = {"b": d, "D": d + 1, "eps": d + 2}
    return estimate[..., :d] if name == "theta" else estimate[..., j[name]]


def _record_outputs(out, full, wanted, B, T, NE, d):
    """The arrays a record call writes: fresh, or those of ``out`` (checked)."""
    part_names = [n for n in wanted if n in ("theta", "b", "D", "eps")] if "estimate" not in wanted else []
    names = [n for n in wanted if n in TRAJECTORY or n == "estimate"]
    if out is None:
        arrays = _compiled.empty_outputs(B, T, NE, names)
        parts = {n: np.empty((B, T + 1, d) if n == "theta" else (B, T + 1)) for n in part_names}
        return arrays, parts
    if not isinstance(out, BatchResult):
        raise ParameterTypeError("out", "a BatchResult of an earlier simulate_batch call with the same record", out)
    recorded = None if full else tuple(wanted)
    if out.recorded != recorded:
        raise ValidationError("out", f"a batch recorded with record={recorded or 'full'!r}", out.recorded or "full")
    arrays = {n: _compiled.c_array(f"out.{n}", getattr(out, n), (B, T + 1, NE) if n == "estimate" else (B, T + 1),
                                   writable=True) for n in names}
    arrays["diverged"] = _compiled.c_array("out.diverged_at", out.diverged_at, (B,), np.int64, writable=True)
    parts = {n: _compiled.c_array(f"out.{n}", (out.parts or {}).get(n), (B, T + 1, d) if n == "theta" else (B, T + 1),
                                  writable=True) for n in part_names}
    return arrays, parts


def _metric_outputs(out, B, NE, bounds, P):
    if out is None:
        return _compiled.empty_metrics(B, NE, bounds, P)
    if not isinstance(out, BatchMetrics):
        raise ParameterTypeError("out", "a BatchMetrics of an earlier simulate_batch(record='metrics') call", out)
    arrays = {k: getattr(out, k) for k in RUN_ARRAYS if k != "diverged_at"}
    arrays["diverged"] = out.diverged_at
    if (out.V_increases is not None) != bounds:
        raise ValidationError("out", "a BatchMetrics of runs with the same bounds (known or not)", out.V_increases)
    if len(out.sample_times) != P:
        raise ShapeError("out", f"{P} sample times", f"{len(out.sample_times)}")
    if P:
        arrays.update(sample_y=out.samples["y"], sample_u=out.samples["u"], sample_estimate=out.samples["estimate"])
    return arrays


_COMPILED_CACHE: dict[str, _compiled.LaneLibrary] = {}


def compiled(cl: ClosedLoop) -> _compiled.LaneLibrary:
    """The compiled lane library of a closed loop (built once per process and cached on disk).

    Parameters
    ----------
    cl : ClosedLoop
        The closed loop; its :attr:`~symadapt.controller.ClosedLoop.key` identifies the
        library in the per-process cache.

    Returns
    -------
    symadapt._compiled.LaneLibrary
        The loaded library of its step and init Functions.

    Raises
    ------
    BuildError
        No C compiler was found (CompilerUnavailable), or compiling failed (CompilerError).
    """
    lib = _COMPILED_CACHE.get(cl.key)
    if lib is None:
        lib = _compiled.compiled_loop(cl.step_function, cl.init_function, cl.law.d)
        _COMPILED_CACHE[cl.key] = lib
    return lib
