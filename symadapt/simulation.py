"""Closed-loop simulation: :func:`simulate` for one run, :func:`simulate_batch` for many.

Both evaluate the Functions of one closed loop (:class:`symadapt.controller.ClosedLoop`):
``simulate`` through CasADi's own evaluator, step by step; ``simulate_batch`` through the
same Functions generated to C and compiled (or, without a C compiler, through CasADi's
``mapaccum``/``map``). Time runs t = 0..T with no update at t = 0 (docs/conventions.md).
"""

from __future__ import annotations

import os
import warnings
from concurrent.futures import ThreadPoolExecutor
from typing import Sequence

import numpy as np

from . import _compiled
from . import _validate as val
from ._progress import Progress
from .controller import START_OUTPUTS, STEP_OUTPUTS, ClosedLoop, closed_loop
from .errors import CompilerUnavailable, CompilerWarning, ParameterTypeError, ShapeError
from .growth import warn_if_not_c1
from .law.protocol import EstimatorLaw
from .plant import Plant
from .results import TRAJECTORY, Backend, BatchResult, SimulationResult, make_result
from .signals import Scenario, ScenarioBatch

_SIGNALS = ("ystar", "v", "Delta", "g")
_DIAG = ("gamma", "ebar", "f0", "D0", "active")
_DIAG0 = ("gamma", "f0", "D0", "active")  # ebar_0 does not exist (no chi_{-1}): NaN


def simulate(plant: Plant, law: EstimatorLaw, scenario: Scenario, initial, *, x0=None) -> SimulationResult:
    """Simulate one closed-loop run: plant (3), the law (the paper's: (15)-(24)), control (11).

    Evaluates :attr:`ClosedLoop.init_function` at t = 0 (no update, u_0 from (11)) and
    :attr:`ClosedLoop.step_function` for t = 1..T with CasADi's own evaluator
    (docs/conventions.md).

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d`` must equal ``plant.d``): the paper's
        :class:`~symadapt.law.AdaptiveLaw`, any baseline of :mod:`symadapt.baselines` or a
        user's own EstimatorLaw runs the same way.
    scenario : Scenario
        ystar, v, Delta, g of length T + 1.
    initial : array_like
        The initial estimate [theta, b, D, eps] (b != 0, D >= 0, eps >= 0), or the law's
        full state of length ``law.n_estimate``.
    x0 : array_like, optional
        Initial past outputs [y_0, ..., y_{1-N}] (default zeros).

    Returns
    -------
    SimulationResult
        A run whose state (estimate, u, y) becomes non-finite, or whose control becomes
        singular (b_t = 0), stops there: ``diverged_at`` is that step and the arrays end
        before it (empty when u_0 already fails).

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
        ``initial`` with b_0 = 0, D_0 < 0 or eps_0 < 0 (or extra state the law refuses).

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
    """
    cl = closed_loop(plant, law)
    warn_if_not_c1(plant.basis)  # (C2): the paper's stability result does not cover this loop
    if not isinstance(scenario, Scenario):
        raise ParameterTypeError("scenario", "a symadapt.Scenario (argument order: plant, law, scenario, initial)",
                                 scenario)
    p = law.check_initial(initial)
    x = val.past_outputs("x0", x0, plant.N)
    T = scenario.T
    est = np.full((T + 1, law.n_estimate), np.nan)
    traj = {k: np.full(T + 1, np.nan) for k in TRAJECTORY}
    ys, vs, ds, gs = (getattr(scenario, k) for k in _SIGNALS)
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


def _why(finite: bool) -> str:
    """Why a run stopped: a singular control when every value was finite, else an overflow (the
    inputs of every step are finite, so a non-finite value is an overflow)."""
    return ("singular control (b_t = 0)" if finite else
            "overflow (a value of the step was not finite in double precision: state, u or y)")


def _broadcast(plant, law, scenarios, initials, x0):
    if isinstance(scenarios, Scenario):
        scenarios = ScenarioBatch.from_scenarios((scenarios,))
    elif not isinstance(scenarios, ScenarioBatch):
        if isinstance(scenarios, (str, bytes)) or not hasattr(scenarios, "__iter__"):
            raise ParameterTypeError("scenarios", "a Scenario, a ScenarioBatch or a sequence of Scenarios", scenarios)
        scenarios = ScenarioBatch.from_scenarios(scenarios)
    init = np.atleast_2d(law.check_initial(initials, "initials", batch=True))
    nx = plant.N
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
                   chunk_size: int | None = None, progress: bool = False) -> BatchResult:
    """Simulate many closed-loop runs: one per scenario and/or initial estimate.

    The number of runs B is the common count of scenarios, rows of ``initials`` and rows
    of ``x0``, where a count of 1 broadcasts; with S > 1 scenarios run i uses scenario
    ``i % S``.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (as in :func:`simulate`).
    scenarios : Scenario, ScenarioBatch or sequence of Scenario
        Signals of one horizon T (a ScenarioBatch avoids stacking them on every call).
    initials : array_like
        One estimate (d + 3) or a (B, d + 3) array (or full states of length
        ``law.n_estimate``), each checked as in :func:`simulate`.
    x0 : array_like, optional
        One (N,) or (B, N) array of initial past outputs (default zeros).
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

    Returns
    -------
    BatchResult
        Singletons broadcast to B runs; every run equals :func:`simulate` of the same
        inputs, and a run that stops holds NaN from ``diverged_at[i]`` on.

    Raises
    ------
    CompilerUnavailable
        ``backend=Backend.COMPILED`` and no working C compiler (or compilation failed).
    ParameterTypeError
        As :func:`simulate`; also ``backend`` not a Backend, ``scenarios`` neither a
        Scenario, a ScenarioBatch nor a non-empty sequence of Scenarios, or ``threads`` /
        ``chunk_size`` not an integer.
    ShapeError
        As :func:`simulate`; also scenarios of different horizons, ``x0`` without N
        columns, or row counts that neither agree nor are 1.
    NonFiniteError, ValidationError
        As :func:`simulate` (the row is named); ValidationError also for ``threads`` or
        ``chunk_size`` < 1.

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
    """
    cl = closed_loop(plant, law)
    warn_if_not_c1(plant.basis)  # (C2): the paper's stability result does not cover this loop
    backend = val.enum_member("backend", backend, Backend)
    scenarios, init, x0, B = _broadcast(plant, law, scenarios, initials, x0)
    if threads is not None:
        threads = val.positive_int("threads", threads)
    if chunk_size is not None:
        chunk_size = val.positive_int("chunk_size", chunk_size)
    T, S = scenarios.T, len(scenarios)
    sig = {k: getattr(scenarios, k) for k in _SIGNALS}
    scenario_index = np.arange(B) % S if S > 1 else np.zeros(B, dtype=int)
    bar = Progress(B, label="simulate_batch", unit="runs", per_item=T) if progress else None
    lib = None
    if backend is not Backend.CASADI:
        try:
            lib = compiled(cl)
        except CompilerUnavailable as exc:
            if backend is Backend.COMPILED:
                raise
            warnings.warn(f"no working C compiler ({str(exc).splitlines()[0]}); using CasADi map/mapaccum "
                          "(slower)", CompilerWarning, stacklevel=2)
    if lib is not None:
        out = _compiled_batch(lib, cl, T, B, init, x0, sig, S, threads, chunk_size, bar)
        used = Backend.COMPILED
    else:
        out = _casadi_batch(cl, T, B, init, x0, sig, S, chunk_size, bar)
        used = Backend.CASADI
    ystar = sig["ystar"] if S == B else np.broadcast_to(sig["ystar"], (B, T + 1))
    return BatchResult(ystar=ystar, estimate=out["estimate"], **{k: out[k] for k in TRAJECTORY},
                       diverged_at=out["diverged"], backend=used, plant=plant, scenarios=scenarios,
                       scenario_index=scenario_index)


_COMPILED_CACHE: dict[str, _compiled.CompiledLoop] = {}


def compiled(cl: ClosedLoop) -> _compiled.CompiledLoop:
    """The compiled batch library of a closed loop (built once per process and cached on disk).

    Parameters
    ----------
    cl : ClosedLoop
        The closed loop; its :attr:`~symadapt.controller.ClosedLoop.key` identifies the
        library in the per-process cache.

    Returns
    -------
    symadapt._compiled.CompiledLoop
        The loaded library of its step, init and block Functions.

    Raises
    ------
    CompilerUnavailable
        No C compiler was found, or compiling failed.
    """
    lib = _COMPILED_CACHE.get(cl.key)
    if lib is None:
        lib = _compiled.compiled_loop(cl.step_function, cl.init_function, cl.block_function(_compiled.BLOCK))
        _COMPILED_CACHE[cl.key] = lib
    return lib


def _compiled_batch(lib, cl, T, B, init, x0, sig, S, threads, chunk_size, bar):
    NE, NX = cl.n_estimate, cl.N
    out = _compiled.empty_outputs(B, T, NE)
    init_c = np.ascontiguousarray(init)
    x0_c = np.ascontiguousarray(x0)
    nthreads = threads or os.cpu_count() or 1
    chunk = chunk_size or max(1, -(-B // (4 * nthreads)))
    bounds = [(r, min(B, r + chunk)) for r in range(0, B, chunk)]

    def work(rng):
        lib.run(rng[0], rng[1], T, NE, NX, init_c, NE if init.shape[0] > 1 else 0,
                x0_c, NX if x0.shape[0] > 1 else 0, sig, (T + 1) if S > 1 else 0, out)
        if bar is not None:
            bar.add(rng[1] - rng[0])

    if nthreads == 1 or len(bounds) == 1:
        for rng in bounds:
            work(rng)
    else:
        with ThreadPoolExecutor(max_workers=nthreads) as pool:
            list(pool.map(work, bounds))
    return out


def _casadi_batch(cl: ClosedLoop, T, B, init, x0, sig, S, chunk_size, bar):
    """The fallback: mapaccum over time, map over runs, evaluated by CasADi."""
    NE = cl.n_estimate
    traj = cl.step_function.mapaccum("closed_loop_traj", T, 3)
    out = _compiled.empty_outputs(B, T, NE)
    chunk = chunk_size or B
    bad = np.zeros((B, T + 1), dtype=bool)
    for r0 in range(0, B, chunk):
        r1 = min(B, r0 + chunk)
        n = r1 - r0
        rows = np.arange(r0, r1)
        P0 = init[rows % init.shape[0]] if init.shape[0] > 1 else np.repeat(init, n, axis=0)
        X0 = x0[rows % x0.shape[0]] if x0.shape[0] > 1 else np.repeat(x0, n, axis=0)
        ys, vs, ds, gs = (sig[k][rows % S] for k in _SIGNALS)
        start = cl.init_function.map(n)(estimate=P0.T, x=X0.T, ystar=ys[:, 0][None, :], g=gs[:, 0][None, :])
        start = {k: np.array(v).reshape(n) for k, v in start.items()}
        # inputs of the mapped trajectory: per run, signals laid out as 1 x T rows side by side
        res = traj.map(n)(P0.T, X0.T, start["u"][None, :], *(a[:, 1:].reshape(1, n * T) for a in (ys, vs, ds, gs)))
        res = dict(zip(STEP_OUTPUTS, res))
        out["estimate"][r0:r1, 0] = P0
        out["estimate"][r0:r1, 1:] = np.array(res["estimate_next"]).reshape(NE, n, T).transpose(1, 2, 0)
        out["y"][r0:r1, 0] = X0[:, 0]
        out["u"][r0:r1, 0] = start["u"]
        out["u"][r0:r1, 1:] = np.array(res["u_next"]).reshape(n, T)
        out["y"][r0:r1, 1:] = np.array(res["y"]).reshape(n, T)
        out["ebar"][r0:r1, 0] = np.nan
        for k in _DIAG:
            out[k][r0:r1, 0] = start[k] if k in _DIAG0 else np.nan
            out[k][r0:r1, 1:] = np.array(res[k]).reshape(n, T)
        bad[r0:r1, 0] = start["singular"] != 0
        bad[r0:r1, 1:] = np.array(res["singular"]).reshape(n, T) != 0
        if bar is not None:
            bar.add(n)
    # stop each run at its first non-finite state or singular control, as the compiled driver does
    bad |= ~np.isfinite(out["estimate"]).all(axis=2) | ~np.isfinite(out["u"]) | ~np.isfinite(out["y"])
    first = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
    out["diverged"][:] = first
    for i in np.flatnonzero(first >= 0):
        k = first[i]
        for name in TRAJECTORY:
            out[name][i, k:] = np.nan
        out["estimate"][i, k:] = np.nan
    return out
