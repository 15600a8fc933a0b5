"""Running a campaign: tasks of ``chunk_size`` runs, executors, and :func:`run`.

Each cell (plant x scenario x law) is split into tasks of ``chunk_size`` runs handed to a
``concurrent.futures.Executor`` (processes, threads, a Dask distributed client) or run in
this process. A worker builds (compiles or loads) a cell's closed loop once, generates its
runs' signals at once (:func:`symadapt.campaign.signals.campaign_inputs`), runs them
through the compiled loop recording only per-run metrics
(:func:`symadapt.simulation.simulate_metrics`, the path of ``simulate_batch(...,
record="metrics")``) and returns them; results are assembled in task order, so they are
bitwise identical whatever the executor, worker count or chunking (the signals of a run
depend only on its seed and number, :mod:`symadapt.campaign.signals`).
"""

from __future__ import annotations

import enum
import os
import sys
import threading
import time
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np

from .._progress import Progress
from ..errors import ParameterTypeError
from ..growth import warn_if_not_c1
from .config import ConfigError
from .metrics import V_ABS, V_REL, run_metrics, trace_times
from .result import CampaignResult, assemble
from .signals import _deterministic_signals, campaign_inputs
from .spec import CampaignConfig, CampaignSettings, LawSpec, PlantSpec, ScenarioSpec, build_law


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
    """Plant and law of a cell with its compiled closed loop, built once per process (CasADi
    graph construction is serialized: threads share this process)."""
    key = (task.plant, task.scenario, task.law)
    with _BUILD_LOCK:
        hit = _BUILT.get(key)
        if hit is None:
            from ..controller import closed_loop
            from ..errors import CompilerUnavailable
            from ..simulation import compiled

            plant = task.plant.build()
            law = build_law(task.law, task.plant, task.scenario, built_plant=plant)
            try:
                compiled(closed_loop(plant, law))
            except CompilerUnavailable:
                pass
            hit = (plant, law)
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
    from ..simulation import simulate_metrics

    plant, law = _built(task)
    s, sc = task.settings, task.scenario
    true = plant.true_extended(sc.amplitude, sc.delta_max)
    inputs = campaign_inputs(sc, s.steps, s.seed, task.scenario_index, task.r0, task.r1,
                             law.check_initial(np.array(sc.initial)), true, plant.N)
    request = MetricsRequest(tail=s.tail, V_rtol=V_REL, V_atol=V_ABS,
                             sample_times=tuple(int(t) for t in trace_times(s.steps, s.trace_points)))
    metrics = simulate_metrics(plant, law, inputs, request, threads=1)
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
        if k is ExecutorKind.THREAD:
            ex = ThreadPoolExecutor(max_workers=w)
            self._close.append(ex.shutdown)
            return ex
        if k is ExecutorKind.PROCESS:
            import multiprocessing

            ex = ProcessPoolExecutor(max_workers=w, mp_context=multiprocessing.get_context("spawn"))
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
            client = Client(self.scheduler)
        self._close.insert(0, client.close)
        # pure=False: every submission runs (Dask would otherwise reuse the result of an
        # identical earlier task, e.g. when a campaign is repeated for timing)
        return client.get_executor(pure=False)

    def __exit__(self, *exc):
        for close in self._close:
            close()
        return False


# -- running -----------------------------------------------------------------------------------


def run(config: CampaignConfig, *, executor: Executor | None = None, progress: bool | None = None,
        precompile: bool = True) -> CampaignResult:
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

    Returns
    -------
    CampaignResult
        Per-run metrics, per-cell aggregates and traces.

    Raises
    ------
    ParameterTypeError
        ``config`` is not a CampaignConfig.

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
    bar = Progress(len(todo), label="campaign", unit="tasks", enabled=progress)
    t0 = time.perf_counter()
    results = [None] * len(todo)
    if executor is None:
        for i, task in enumerate(todo):
            results[i] = run_task(task)
            bar.add()
    else:
        if precompile:
            for f in [executor.submit(build_task, task) for task in todo if task.r0 == 0]:
                f.result()
        futures = [executor.submit(run_task, task) for task in todo]
        index = {id(f): i for i, f in enumerate(futures)}
        try:
            for f in as_completed(futures):
                results[index[id(f)]] = f.result()
                bar.add()
        except Exception:
            for f in futures:
                f.cancel()
            raise
    return assemble(config, results, time.perf_counter() - t0)
