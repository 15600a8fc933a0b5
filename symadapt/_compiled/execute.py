"""Running a batch: chunks of runs over threads, the record outputs, the CasADi fallback.

Every run is computed alone (the lanes never mix), so how runs are split into chunks and
threads changes nothing in the results. The fallback evaluates the same ``closed_loop_step``
with CasADi's ``mapaccum`` over time and ``map`` over runs: the same operations in the same
order, so it agrees with the lane kernel and with :func:`symadapt.simulate` bit for bit.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..signals import next_targets
from .jobs import SIGNALS, BatchInputs, signal_rows

#: per-step arrays of a trajectory besides the estimate (as :data:`symadapt.results.TRAJECTORY`)
TRAJECTORY = ("y", "u", "gamma", "ebar", "f0", "D0", "active")
_DIAG = ("gamma", "ebar", "f0", "D0", "active")
_DIAG0 = ("gamma", "f0", "D0", "active")  # ebar_0 does not exist (no chi_{-1}): NaN


def chunks(B: int, width: int, threads: int | None, chunk_size: int | None) -> tuple[int, list]:
    """How a batch is split: the thread count and the (r0, r1) ranges of the tasks.

    Parameters
    ----------
    B : int
        Runs.
    width : int
        The lane count (default chunks are multiples of it, so lanes stay full).
    threads : int or None
        Worker threads (default: all cores).
    chunk_size : int or None
        Runs per task (default: about four tasks per thread).

    Returns
    -------
    (int, list of (int, int))
        The thread count and the ranges.
    """
    nthreads = threads or os.cpu_count() or 1
    if chunk_size is None:
        chunk_size = -(-max(1, -(-B // (4 * nthreads))) // width) * width
    return nthreads, [(r, min(B, r + chunk_size)) for r in range(0, B, chunk_size)]


def run_chunks(lib, params, B: int, threads: int | None, chunk_size: int | None, bar) -> None:
    """Run every run of a call, in chunks, on a thread pool (the library releases the GIL).

    Parameters
    ----------
    lib : symadapt._compiled.native.LaneLibrary
        The library.
    params : symadapt._compiled.layout.Params
        The call's parameters.
    B : int
        Runs.
    threads, chunk_size : int or None
        As for :func:`chunks`.
    bar : symadapt._progress.Progress or None
        Advanced by each finished chunk.
    """
    nthreads, bounds = chunks(B, lib.width, threads, chunk_size)

    def work(rng):
        lib.run(params, rng[0], rng[1])
        if bar is not None:
            bar.add(rng[1] - rng[0])

    if nthreads == 1 or len(bounds) == 1:
        for rng in bounds:
            work(rng)
    else:
        with ThreadPoolExecutor(max_workers=min(nthreads, len(bounds))) as pool:
            list(pool.map(work, bounds))


def empty_outputs(B: int, T: int, NE: int, names=(*TRAJECTORY, "estimate")) -> dict[str, np.ndarray]:
    """Uninitialized output arrays of a batch of B runs of T steps.

    Parameters
    ----------
    B : int
        Number of runs.
    T : int
        Steps per run.
    NE : int
        Length of the law's state.
    names : iterable of str
        The arrays wanted (trajectory names and ``estimate``).

    Returns
    -------
    dict of str to numpy.ndarray
        ``y, u, gamma, ebar, f0, D0, active`` (B, T + 1), ``estimate`` (B, T + 1, NE) among
        ``names``, and ``diverged`` (B,) int64.
    """
    out = {k: np.empty((B, T + 1)) for k in names if k != "estimate"}
    if "estimate" in names:
        out["estimate"] = np.empty((B, T + 1, NE))
    out["diverged"] = np.empty(B, dtype=np.int64)
    return out


def record_channels(arrays: dict, parts: dict, B: int, T: int, NE: int, d: int) -> dict:
    """The driver's channels writing ``arrays`` (trajectory names, ``estimate``) and ``parts``.

    Parameters
    ----------
    arrays : dict
        (B, T + 1) trajectory arrays and the (B, T + 1, NE) ``estimate``, when recorded.
    parts : dict
        Estimate parts recorded alone: ``theta`` (B, T + 1, d), ``b``, ``D``, ``eps``
        (B, T + 1).
    B, T, NE, d : int
        Runs, horizon, state length, basis size.

    Returns
    -------
    dict
        Channel name -> (array, offset, row stride, time stride), see
        :func:`symadapt._compiled.jobs.record_params`.
    """
    n = T + 1
    ch = {k: (a, 0, n, 1) for k, a in arrays.items() if k in TRAJECTORY}
    if "estimate" in arrays:
        ch.update({f"estimate_{k}": (arrays["estimate"], k, n * NE, NE) for k in range(NE)})
    if "theta" in parts:
        ch.update({f"estimate_{k}": (parts["theta"], k, n * d, d) for k in range(d)})
    for j, name in enumerate(("b", "D", "eps")):
        if name in parts:
            ch[f"estimate_{d + j}"] = (parts[name], 0, n, 1)
    return ch


def casadi_batch(cl, inputs: BatchInputs, chunk_size: int | None, bar) -> dict:
    """The fallback: mapaccum over time, map over runs, evaluated by CasADi.

    Parameters
    ----------
    cl : symadapt.controller.ClosedLoop
        The closed loop.
    inputs : BatchInputs
        The batch.
    chunk_size : int or None
        Runs per evaluation (default: all).
    bar : symadapt._progress.Progress or None
        Advanced per chunk.

    Returns
    -------
    dict
        The arrays of :func:`empty_outputs` (every trajectory array), filled; a run that
        stops holds NaN from its stop on.
    """
    from ..controller import STEP_OUTPUTS

    B, T, NE = inputs.B, inputs.T, cl.n_estimate
    traj = cl.step_function.mapaccum("closed_loop_traj", T, 3)
    out = empty_outputs(B, T, NE)
    sig = {k: signal_rows(inputs.signals[k], B, T) for k in SIGNALS}
    init, x0 = inputs.initials, inputs.x0
    chunk = chunk_size or B
    bad = np.zeros((B, T + 1), dtype=bool)
    for r0 in range(0, B, chunk):
        r1 = min(B, r0 + chunk)
        n = r1 - r0
        rows = np.arange(r0, r1)
        P0 = init[rows] if init.shape[0] > 1 else np.repeat(init, n, axis=0)
        X0 = x0[rows] if x0.shape[0] > 1 else np.repeat(x0, n, axis=0)
        ys, vs, ds, gs = (np.ascontiguousarray(sig[k][r0:r1]) for k in SIGNALS)
        ys = next_targets(ys)  # the step at t (and the start) steers to y*_{t+1}
        start = cl.init_function.map(n)(estimate=P0.T, x=X0.T, ystar_next=ys[:, 0][None, :], g=gs[:, 0][None, :])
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
