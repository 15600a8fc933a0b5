"""Running a campaign: tasks of ``chunk_size`` runs, executors, and :func:`run`.

Each cell (plant x scenario x law) is split into tasks of ``chunk_size`` runs handed to a
``concurrent.futures.Executor`` (processes, threads, a Dask distributed client) or run in
this process. A worker builds (compiles or loads) a cell's closed loop once, generates its
runs' signals at once (:func:`symadapt.campaign.signals.campaign_inputs`), runs them
through the compiled loop recording only per-run metrics (the path of
:func:`symadapt.simulation.simulate_metrics` and ``simulate_batch(...,
record="metrics")``, entered with the loop built and checked once per cell) and returns
them; results are assembled in task order, so they are bitwise identical whatever the
executor, worker count or chunking (the signals of a run depend only on its seed and
number, :mod:`symadapt.campaign.signals`).
"""

from __future__ import annotations

import enum
import os
import sys
import threading
import time
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

import numpy as np

from .. import _lifetime
from .._progress import Progress
from ..errors import ParameterTypeError, SymadaptError
from ..growth import warn_if_not_c1
from .checkpoint import Checkpoint
from .config import ConfigError
from .metrics import V_ABS, V_REL, run_metrics, trace_times
from .result import CampaignResult, assemble
from .signals import _deterministic_signals, campaign_inputs
from .spec import CampaignConfig, CampaignSettings, LawSpec, PlantSpec, ScenarioSpec, build_law

#: seconds to wait for an existing Dask scheduler to answer
SCHEDULER_TIMEOUT = 10.0
#: how often the tasks left when a worker process died are run again in a new pool, before
#: each of them is run alone (a task that kills its worker then fails alone)
POOL_RETRIES = 1
#: seconds the workers of a stopped process pool get to clean up before they are killed
STOP_GRACE = 2.0


class CampaignTaskError(SymadaptError, RuntimeError):
    """Some tasks of a campaign failed (their worker process died); the others completed.

    With a checkpoint directory the completed tasks are saved: ``symadapt campaign CFG
    --resume`` (or ``run(..., checkpoint=DIR, resume=True)``) runs only the failed ones.

    Parameters
    ----------
    failed : list of int
        The indices of the failed tasks (:func:`tasks`).
    total : int
        The number of tasks.
    """

    def __init__(self, failed: list, total: int):
        self.failed = list(failed)
        shown = ", ".join(str(i) for i in self.failed[:10]) + (", ..." if len(self.failed) > 10 else "")
        super().__init__(f"{len(self.failed)} of {total} campaign tasks failed (their worker process died): "
                         f"tasks {shown}; the other tasks completed")


class ExecutorKind(enum.Enum):
    """Where the runs of a campaign execute (see :func:`make_executor`)."""

    PROCESS = "process"
    """A pool of spawned worker processes."""
    THREAD = "thread"
    """A thread pool in this process (the compiled loop releases the GIL)."""
    DASK = "dask"
    """A Dask distributed cluster: a LocalCluster on loopback, or an existing scheduler."""
    SERIAL = "serial"
    """In this process, one task after the other."""


# -- the worker ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Task:
    """Runs r0..r1-1 of one cell.

    Parameters
    ----------
    cell : int
        The cell's index in ``CampaignConfig.cells``.
    plant : PlantSpec
        The cell's plant.
    scenario : ScenarioSpec
        The cell's scenario.
    scenario_index : int
        The scenario's index (it seeds the signals).
    law : LawSpec
        The cell's law.
    r0, r1 : int
        The runs r0 <= r < r1.
    settings : CampaignSettings
        The campaign settings.
    """

    cell: int
    plant: PlantSpec
    scenario: ScenarioSpec
    scenario_index: int
    law: LawSpec
    r0: int
    r1: int
    settings: CampaignSettings


_BUILD_LOCK = threading.Lock()
_BUILT: dict = {}


def _built(task: Task):
    """The closed loop of a cell (its plant and law built, checked once) with its compiled
    library, built once per process (CasADi graph construction is serialized: threads share
    this process)."""
    key = (task.plant, task.scenario, task.law)
    with _BUILD_LOCK:
        hit = _BUILT.get(key)
        if hit is None:
            from ..controller import closed_loop
            from ..errors import BuildError
            from ..simulation import compiled

            plant = task.plant.build()
            law = build_law(task.law, task.plant, task.scenario, built_plant=plant)
            hit = closed_loop(plant, law, task.law.limits)
            try:
                compiled(hit)
            except BuildError:
                pass
            _BUILT[key] = hit
    return hit


def build_task(task: Task) -> None:
    """Build (compile or load) a cell's closed loop in the executing worker.

    Parameters
    ----------
    task : Task
        Any task of the cell.
    """
    _built(task)


def run_task(task: Task) -> dict:
    """Simulate the runs of one task.

    Parameters
    ----------
    task : Task
        The task.

    Returns
    -------
    dict
        The metrics and traces of :func:`symadapt.campaign.metrics.run_metrics`, with
        ``cell`` and ``r0``.
    """
    from .._compiled import MetricsRequest
    from ..results import Backend
    from ..simulation import _metrics

    cl = _built(task)  # checked when built; run() has issued the growth warning
    plant, law = cl.plant, cl.law
    s, sc = task.settings, task.scenario
    true = plant.true_extended(sc.amplitude, sc.delta_max)
    inputs = campaign_inputs(sc, s.steps, s.seed, task.scenario_index, task.r0, task.r1,
                             law.check_initial(np.array(sc.initial)), true, plant.N, reuse=True)
    request = MetricsRequest(tail=s.tail, V_rtol=V_REL, V_atol=V_ABS,
                             sample_times=tuple(int(t) for t in trace_times(s.steps, s.trace_points)))
    metrics = _metrics(cl, inputs, request, backend=Backend.AUTO, threads=1, chunk_size=None, progress=False,
                       out=None, scenario_index=None)
    _, ystar = _deterministic_signals(sc, s.steps + 1)
    out = run_metrics(metrics, plant, threshold=s.divergence_threshold, ystar=ystar)
    out["cell"] = task.cell
    out["r0"] = task.r0
    return out


def tasks(config: CampaignConfig) -> list[Task]:
    """The tasks of a campaign, cell after cell, ``chunk_size`` runs each.

    Parameters
    ----------
    config : CampaignConfig
        The campaign.

    Returns
    -------
    list of Task
        The tasks, in the order their results are assembled.
    """
    s = config.settings
    return [Task(cell=cell, plant=config.plants[pi], scenario=config.scenarios[si], scenario_index=si,
                 law=config.laws[li], r0=r0, r1=min(s.runs, r0 + s.chunk_size), settings=s)
            for cell, (pi, si, li) in enumerate(config.cells) for r0 in range(0, s.runs, s.chunk_size)]


# -- executors ----------------------------------------------------------------------------------


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes that leave Ctrl-C to the main process and die with it.

    Each worker ignores SIGINT (Ctrl-C at a terminal reaches the whole process group; the
    main process stops the pool, :func:`stop`), cleans up and exits on SIGTERM, and exits
    when the main process ends, however it ends (:func:`symadapt._lifetime.worker_init`).

    Parameters
    ----------
    workers : int
        The process count.

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
        The pool.
    """
    import multiprocessing

    return _Pool(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                 initializer=_lifetime.worker_init)


class _Pool(ProcessPoolExecutor):
    """A process pool whose workers start with SIGINT blocked (:func:`symadapt._lifetime.sigint_blocked`)."""

    def _spawn_process(self):
        with _lifetime.sigint_blocked():
            super()._spawn_process()


def stop(executor) -> None:
    """Cancel the pending work of ``executor`` and stop it at once.

    The processes of a pool get SIGTERM (each kills the compilers it runs and removes its
    temporaries), are killed after :data:`STOP_GRACE` seconds if still alive, and are
    joined; the pool's manager thread is then released (:func:`_release`), so that neither
    this call nor the interpreter's exit waits on a worker that died halfway through
    sending a result.

    Parameters
    ----------
    executor : concurrent.futures.Executor or None
        The executor (others than thread and process pools are left alone).
    """
    if isinstance(executor, ProcessPoolExecutor):
        procs = list((getattr(executor, "_processes", None) or {}).values())
        queues = (getattr(executor, "_result_queue", None), getattr(executor, "_call_queue", None))
        manager = getattr(executor, "_executor_manager_thread", None)
        executor.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        deadline = time.monotonic() + STOP_GRACE
        for proc in procs:
            proc.join(max(0.0, deadline - time.monotonic()))
        for proc in procs:
            if proc.is_alive():
                proc.kill()
        for proc in procs:
            proc.join(5)
        _release(manager, *queues)
    elif isinstance(executor, ThreadPoolExecutor):
        executor.shutdown(wait=False, cancel_futures=True)


def _release(manager, results, calls) -> None:
    """Let the manager thread of a process pool whose workers are dead end, or forget it.

    A worker killed while writing a result leaves the manager thread blocked reading the
    rest, which never comes: this process also holds the pipe's write end. Closing this
    process's ends of the result and call pipes gives it end-of-file (and the feeder
    thread a broken pipe), so it ends as for a broken pool. Should it still not end within
    :data:`STOP_GRACE` seconds, it is dropped from the threads the interpreter joins at exit.
    """
    if manager is None or not manager.is_alive():
        return
    for conn in (getattr(results, "_writer", None), getattr(calls, "_reader", None)):
        try:
            if conn is not None:
                conn.close()
        except OSError:
            pass
    manager.join(STOP_GRACE)
    if manager.is_alive():
        import concurrent.futures.process as cfp

        getattr(cfp, "_threads_wakeups", {}).pop(manager, None)


def make_executor(kind: ExecutorKind, *, workers: int | None = None, scheduler: str | None = None):
    """A context manager yielding a ``concurrent.futures.Executor`` (None for SERIAL).

    The pools and clusters it creates are closed on exit; with ``scheduler`` it only
    connects a client to an existing Dask scheduler and disconnects it on exit.

    Parameters
    ----------
    kind : ExecutorKind
        Where the runs execute.
    workers : int, optional
        Worker count (default: all cores).
    scheduler : str, optional
        The address of a running Dask scheduler (DASK only; default: a LocalCluster on
        loopback).

    Returns
    -------
    context manager
        Its ``__enter__`` returns the executor.

    Raises
    ------
    ParameterTypeError
        ``kind`` is not an ExecutorKind.
    ConfigError
        DASK without the dask extra installed (on entering).
    """
    if not isinstance(kind, ExecutorKind):
        raise ParameterTypeError("executor", "an ExecutorKind", kind)
    return _ExecutorContext(kind, workers, scheduler)


class _ExecutorContext:
    def __init__(self, kind, workers, scheduler):
        self.kind, self.workers, self.scheduler = kind, workers, scheduler
        self._close = []

    def __enter__(self) -> Executor | None:
        k, w = self.kind, self.workers or os.cpu_count() or 1
        if k is ExecutorKind.SERIAL:
            return None
        if k in (ExecutorKind.THREAD, ExecutorKind.PROCESS):
            ex = ThreadPoolExecutor(max_workers=w) if k is ExecutorKind.THREAD else process_pool(w)
            self._pool = ex
            self._close.append(ex.shutdown)
            return ex
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:
            raise ConfigError("scheduler", "the dask extra installed (pip install 'symadapt[dask]')",
                              str(exc)) from None
        if self.scheduler is None:  # a LocalCluster on loopback, owned (and closed) here
            cluster = LocalCluster(n_workers=w, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                   processes=True)
            self._close.append(cluster.close)
            client = Client(cluster)
        else:  # an existing scheduler: connect, and only disconnect on exit
            from ._scheduler import NotAScheduler, probe

            expected = f"the address of a Dask scheduler answering within {SCHEDULER_TIMEOUT:g} s"
            try:  # the handshake bounded in time and size first: Client bounds only the connect
                probe(self.scheduler, SCHEDULER_TIMEOUT)
            except (NotAScheduler, ValueError) as exc:  # ValueError: not an address
                raise ConfigError("--scheduler", expected, f"{self.scheduler} ({exc})") from None
            try:
                client = Client(self.scheduler, timeout=SCHEDULER_TIMEOUT)
            except MemoryError:
                raise ConfigError("--scheduler", expected, f"{self.scheduler} (an answer that is not a Dask "
                                  "handshake)") from None
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError("--scheduler", f"the address of a Dask scheduler answering within "
                                  f"{SCHEDULER_TIMEOUT:g} s", f"{self.scheduler} ({type(exc).__name__}: "
                                  f"{str(exc).splitlines()[0] if str(exc) else ''})") from None
        self._close.insert(0, client.close)
        # pure=False: every submission runs (Dask would otherwise reuse the result of an
        # identical earlier task, e.g. when a campaign is repeated for timing)
        return client.get_executor(pure=False)

    def __exit__(self, exc_type, *exc):
        if exc_type is not None and getattr(self, "_pool", None) is not None:
            stop(self._pool)  # interrupted or failed: pending work is cancelled, workers stopped
        for close in self._close:
            close()
        return False


# -- running -----------------------------------------------------------------------------------


def run(config: CampaignConfig, *, executor: Executor | None = None, progress: bool | None = None,
        precompile: bool = True, checkpoint=None, resume: bool = False) -> CampaignResult:
    """Run a campaign.

    Parameters
    ----------
    config : CampaignConfig
        The campaign (see :func:`~symadapt.campaign.config.load_config`).
    executor : concurrent.futures.Executor, optional
        Where the tasks run (None: in this process, one after the other).
    progress : bool, optional
        Show a progress line on stderr (default: when stderr is a terminal and there are
        more than 20 tasks).
    precompile : bool
        With an executor, first have the workers build each cell's compiled loop once (one
        build task per cell, spread over the workers), so that workers sharing the compile
        cache load it instead of compiling it again (no effect on results).
    checkpoint : str or os.PathLike, optional
        A directory where each task's result is written as soon as it finishes
        (:mod:`symadapt.campaign.checkpoint`; default: none).
    resume : bool
        With ``checkpoint``: keep the results of this campaign found there and run only
        the other tasks (the result is identical to an uninterrupted run). Without it the
        directory's task files are removed first.

    Returns
    -------
    CampaignResult
        Per-run metrics, per-cell aggregates and traces.

    Raises
    ------
    ParameterTypeError
        ``config`` is not a CampaignConfig.
    CampaignTaskError
        Tasks whose worker process died twice (once in a shared pool, once alone); every
        other task completed (and is in ``checkpoint``).
    KeyboardInterrupt
        Ctrl-C (or SIGTERM turned into it by the command line): pending tasks are cancelled
        and a process pool's workers stopped; finished tasks are in ``checkpoint``.

    Warns
    -----
    GrowthWarning
        Once per basis, in this process, when a plant's basis is not (C1).
    """
    if not isinstance(config, CampaignConfig):
        raise ParameterTypeError("config", "a CampaignConfig (see load_config / parse_config)", config)
    for plant in config.plants:  # once, here, whatever executor the runs go to
        warn_if_not_c1(plant.build().basis)
    todo = tasks(config)
    if progress is None:
        progress = sys.stderr.isatty() and len(todo) > 20
    store = Checkpoint(checkpoint, config, resume=resume) if checkpoint is not None else None
    results = [store.load(i, cell=t.cell, r0=t.r0, runs=t.r1 - t.r0) if store is not None and resume else None
               for i, t in enumerate(todo)]
    bar = Progress(len(todo), label="campaign", unit="tasks", enabled=progress)
    bar.add(sum(r is not None for r in results))
    t0 = time.perf_counter()

    def finished(i, result):
        results[i] = result
        if store is not None:
            store.save(i, result)
        bar.add()

    pending = [i for i, r in enumerate(results) if r is None]
    if executor is None:
        for i in pending:
            finished(i, run_task(todo[i]))
    else:
        failed = _run_pool(executor, todo, pending, finished, precompile)
        if failed:
            raise CampaignTaskError(failed, len(todo))
    return assemble(config, results, time.perf_counter() - t0)


def _submit_all(executor, todo, pending, finished, precompile) -> list:
    """Run the tasks ``pending`` on ``executor``; the indices left when its process pool broke."""
    futures, done = {}, set()
    try:
        if precompile:
            for f in [executor.submit(build_task, todo[i]) for i in pending if todo[i].r0 == 0]:
                f.result()
        futures = {executor.submit(run_task, todo[i]): i for i in pending}
        for f in as_completed(futures):
            finished(futures[f], f.result())
            done.add(futures[f])
    except BrokenProcessPool:
        return [i for i in pending if i not in done]
    except BaseException:
        for f in futures:
            f.cancel()
        stop(executor)
        raise
    return []


def _run_pool(executor, todo, pending, finished, precompile) -> list:
    """Run ``pending``; after a worker process died, the tasks left run again in a new pool
    (:data:`POOL_RETRIES` times), then each alone; returns the tasks that failed alone."""
    left = _submit_all(executor, todo, pending, finished, precompile)
    if not left:
        return []
    workers = getattr(executor, "_max_workers", None) or os.cpu_count() or 1
    for _ in range(POOL_RETRIES):
        with process_pool(workers) as pool:
            left = _submit_all(pool, todo, left, finished, precompile)
        if not left:
            return []
    failed = []
    for i in left:
        with process_pool(1) as pool:
            if _submit_all(pool, todo, [i], finished, precompile=False):
                failed.append(i)
    return failed
