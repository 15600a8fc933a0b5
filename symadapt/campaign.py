"""Monte Carlo campaigns: every law and baseline over sweeps of plants and scenarios.

``run(config)`` simulates each cell (plant x scenario x law) for ``runs`` seeded runs with
:func:`symadapt.simulate_batch` (compiled C), computes per-run metrics, aggregates them
with confidence intervals and returns a :class:`CampaignResult` (CSV/JSON/PNG writers and a
printed law x scenario table). Work is split into tasks of ``chunk_size`` runs handed to a
``concurrent.futures.Executor`` (processes by default, threads, or a Dask distributed
client). Run r of a scenario uses the seed SeedSequence([seed, scenario, r]) whatever the
executor, worker count or chunking, and every law sees the same signals (common random
numbers), so results are bitwise identical across all of them.

Command line: ``symadapt campaign CONFIG`` and ``symadapt compare`` (built-in campaign),
in :mod:`symadapt.cli.campaign`.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
import warnings
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from .campaign_config import (
    CampaignConfig,
    CampaignSettings,
    ConfigError,
    ExecutorKind,
    LawKind,
    LawSpec,
    PlantSpec,
    ScenarioSpec,
    load_config,
    loads_config,
    parse_config,
)
from .campaign_metrics import METRICS, aggregate, run_metrics

__all__ = [
    "CampaignResult",
    "build_law",
    "build_scenario",
    "compare_config",
    "load_config",
    "loads_config",
    "make_executor",
    "parse_config",
    "run",
    "with_settings",
]


# -- building laws and signals -----------------------------------------------------------------


def build_law(spec: LawSpec, plant: PlantSpec, scenario: ScenarioSpec):
    """The law object of a cell. Bounds 'known in advance' (fixed dead zone) are the
    scenario's true eps = amplitude and D = delta_max; sigma-modification leaks toward the
    initial estimate; fixed-gain designs use the initial estimates ('initial') or the true
    plant ('true', an oracle) as the nominal model, linearized at the first set-point."""
    from .gain import FixedGain, SingularityAvoidingGain
    from .law import AdaptiveLaw

    kind, o = spec.kind, spec.opts
    d = plant.d
    init = np.array(scenario.initial)
    if kind is LawKind.PAPER:
        gain = SingularityAvoidingGain(
            **{k: o[k] for k in ("nominal", "gamma_min", "gamma_max", "rho") if k in o}
        )
        return AdaptiveLaw(d, gain=gain)
    if kind is LawKind.PAPER_FIXED_GAIN:
        return AdaptiveLaw(d, gain=FixedGain(o.get("gamma", 1.0)))
    from .baselines import laws as bl

    if kind is LawKind.GRADIENT:
        return bl.NormalizedGradient(d, gain=FixedGain(o.get("gamma", 1.0)))
    if kind is LawKind.DEAD_ZONE:
        return bl.FixedDeadZone(
            d, eps_bound=scenario.amplitude, D_bound=scenario.delta_max, gain=FixedGain(o.get("gamma", 1.0))
        )
    if kind is LawKind.SIGMA:
        return bl.SigmaModification(
            d, reference=tuple(init[: d + 1]), sigma=o.get("sigma", 0.01), gain=FixedGain(o.get("gamma", 1.0))
        )
    if kind is LawKind.PROJECTION:
        if "box_margin" in o:
            m = float(o["box_margin"])
            true = np.array([*plant.theta, plant.b])
            lower, upper = true - m, true + m
            # the b interval must keep the sign of b (projection assumes it known)
            if plant.b > 0:
                lower[d] = max(lower[d], 1e-3 * abs(plant.b))
            else:
                upper[d] = min(upper[d], -1e-3 * abs(plant.b))
        else:
            lower, upper = o.get("lower"), o.get("upper")
        return bl.BoxProjection(d, lower=tuple(lower), upper=tuple(upper), gamma=o.get("gamma", 1.0))
    if kind is LawKind.RLS:
        return bl.RLS(d, **{k: o[k] for k in ("forgetting", "p0", "trace_max") if k in o})
    from .baselines import linearized as lz

    design = {
        LawKind.POLE_PLACEMENT: lz.Design.POLE_PLACEMENT,
        LawKind.LQR_INTEGRAL: lz.Design.LQR_INTEGRAL,
        LawKind.DEADBEAT: lz.Design.DEADBEAT,
    }[kind]
    p = plant.build()
    model = {} if o.get("model", "initial") == "true" else dict(theta=init[:d], b=init[d])
    extra = {}
    if "poles" in o:
        extra["poles"] = list(o["poles"])
    if "R" in o:
        extra["R"] = o["R"]
    return lz.design_controller(design, p, y_op=scenario.setpoints[0][1], **model, **extra)


@lru_cache(maxsize=64)
def _prbs_period(nbits: int) -> np.ndarray:
    from .signals import lfsr_bits, lfsr_period

    n = lfsr_period(nbits)
    return 2.0 * lfsr_bits(nbits, n).astype(float) - 1.0


@lru_cache(maxsize=256)
def _deterministic_signals(spec: ScenarioSpec, n: int):
    """g_t = |G sin(omega t)| and the set-point schedule: the same for every run."""
    from .signals import piecewise

    g = np.abs(spec.G * np.sin(spec.omega * np.arange(n)))
    ystar = piecewise(n, [p for p in spec.setpoints if p[0] < n])
    g.setflags(write=False)
    ystar.setflags(write=False)
    return g, ystar


def _random_signals(spec: ScenarioSpec, n: int, seed: int, scenario_index: int, run: int):
    """v_t and delta_t of one run, seeded by SeedSequence([seed, scenario_index, run])."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, scenario_index, run]))
    period = _prbs_period(spec.prbs_bits)
    start = int(rng.integers(period.shape[0]))
    v = spec.amplitude * np.take(period, np.arange(start, start + n), mode="wrap")
    delta = rng.uniform(0.0, spec.delta_max, n)
    return v, delta


def build_scenario(spec: ScenarioSpec, steps: int, seed: int, scenario_index: int, run: int):
    """The signals of run ``run`` of a scenario (length steps + 1), seeded by
    SeedSequence([seed, scenario_index, run]): v_t a PRBS of +-amplitude (the LFSR sequence
    from a seeded start), delta_t uniform on [0, delta_max], g_t = |G sin(omega t)|,
    Delta_t = delta_t g_t (Section 5 construction)."""
    from .signals import Scenario

    n = steps + 1
    v, delta = _random_signals(spec, n, seed, scenario_index, run)
    g, ystar = _deterministic_signals(spec, n)
    return Scenario(ystar=ystar, v=v, Delta=delta * g, g=g, eps_bound=spec.amplitude, D_bound=spec.delta_max,
                    name=f"{spec.name}-run{run}")


def build_scenarios(spec: ScenarioSpec, steps: int, seed: int, scenario_index: int, r0: int, r1: int):
    """Runs r0..r1-1 as one ScenarioBatch; row j equals ``build_scenario(..., r0 + j)``."""
    from .signals import ScenarioBatch

    n = steps + 1
    B = r1 - r0
    v = np.empty((B, n))
    delta = np.empty((B, n))
    for j in range(B):
        v[j], delta[j] = _random_signals(spec, n, seed, scenario_index, r0 + j)
    g, ystar = _deterministic_signals(spec, n)
    return ScenarioBatch(ystar=np.broadcast_to(ystar, (B, n)), v=v, Delta=delta * g, g=np.broadcast_to(g, (B, n)),
                         eps_bound=spec.amplitude, D_bound=spec.delta_max)


# -- the worker ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Task:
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
    """Plant, law and compiled closed loop of a cell, built once per process (CasADi graph
    construction is serialized: threads share this process)."""
    key = (task.plant, task.scenario, task.law)
    with _BUILD_LOCK:
        hit = _BUILT.get(key)
        if hit is None:
            from .controller import closed_loop
            from .errors import CompilerUnavailable
            from .simulation import compiled

            plant = task.plant.build()
            law = build_law(task.law, task.plant, task.scenario)
            cl = closed_loop(plant, law)
            try:
                compiled(cl)
            except CompilerUnavailable:
                pass
            hit = (plant, law)
            _BUILT[key] = hit
    return hit


def build_task(task: Task) -> None:
    """Build (compile or load) a cell's closed loop in the executing worker."""
    _built(task)


def run_task(task: Task) -> dict:
    """Simulate runs r0..r1-1 of one cell and return their metrics (and traces)."""
    from .simulation import simulate_batch

    plant, law = _built(task)
    s = task.settings
    scenarios = build_scenarios(task.scenario, s.steps, s.seed, task.scenario_index, task.r0, task.r1)
    batch = simulate_batch(plant, law, scenarios, np.array(task.scenario.initial), threads=1)
    out = run_metrics(batch, plant, tail=s.tail, threshold=s.divergence_threshold, points=s.trace_points)
    out["cell"] = task.cell
    out["r0"] = task.r0
    return out


# -- executors ----------------------------------------------------------------------------------


def make_executor(kind: ExecutorKind, *, workers: int | None = None, scheduler: str | None = None):
    """A context manager yielding a concurrent.futures.Executor (None for SERIAL)."""
    return _ExecutorContext(kind, workers, scheduler)


class _ExecutorContext:
    def __init__(self, kind, workers, scheduler):
        if not isinstance(kind, ExecutorKind):
            from .errors import ParameterTypeError

            raise ParameterTypeError("executor", "an ExecutorKind", kind)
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
            raise ConfigError(
                "scheduler", "the dask extra installed (pip install 'symadapt[dask]')", str(exc)
            ) from None
        if self.scheduler is None:  # a LocalCluster on loopback, owned (and closed) here
            cluster = LocalCluster(
                n_workers=w, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
            )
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


@dataclass(frozen=True, eq=False)
class CampaignResult:
    """Per-run metrics (``runs``: dict of arrays, one entry per run, cells in order) and
    per-cell aggregates (``cells``: list of dicts), plus mean traces for the plots."""

    config: CampaignConfig
    runs: dict
    cells: list
    traces: dict
    elapsed: float

    def table(self, metric: str = "rms_e") -> str:
        """The law x scenario summary: median of ``metric`` and the failure rate."""
        cfg = self.config
        multi_plant = len(cfg.plants) > 1
        cols = [(pi, si) for pi in range(len(cfg.plants)) for si in range(len(cfg.scenarios))]
        names = [
            (cfg.plants[pi].name + "/" if multi_plant else "") + cfg.scenarios[si].name for pi, si in cols
        ]
        by = {(c["plant_index"], c["scenario_index"], c["law_index"]): c for c in self.cells}
        w0 = max(len("law"), *(len(law.label) for law in cfg.laws))
        widths = [max(len(n), 16) for n in names]
        lines = [
            f"{metric} median (failure rate, {cfg.settings.runs} runs per cell)",
            "  ".join(["law".ljust(w0)] + [n.rjust(w) for n, w in zip(names, widths, strict=False)]),
        ]
        for li, law in enumerate(cfg.laws):
            row = [law.label.ljust(w0)]
            for (pi, si), w in zip(cols, widths, strict=False):
                c = by[(pi, si, li)]
                med = c[metric]["median"]
                val = "-" if not np.isfinite(med) else f"{med:.3g}"
                row.append(f"{val} ({100 * c['failure_rate']:.0f}%)".rjust(w))
            lines.append("  ".join(row))
        return "\n".join(lines)

    def markdown(self, metric: str = "tail_max_e") -> str:
        """Markdown tables (one per plant), laws x scenarios: median of ``metric`` with its
        95 % distribution-free interval, and the failure rate with its Clopper-Pearson
        interval when nonzero."""
        cfg = self.config
        by = {(c["plant_index"], c["scenario_index"], c["law_index"]): c for c in self.cells}
        out = []
        for pi, plant in enumerate(cfg.plants):
            out.append(f"\n**plant {plant.name}**: {metric}, median [95% CI of the median]; failure rate "
                       f"[Clopper-Pearson 95%] when nonzero ({cfg.settings.runs} runs per cell)\n")
            out.append("| law | " + " | ".join(s.name for s in cfg.scenarios) + " |")
            out.append("|---|" + "---|" * len(cfg.scenarios))
            for li, law in enumerate(cfg.laws):
                row = []
                for si in range(len(cfg.scenarios)):
                    c = by[(pi, si, li)]
                    m = c[metric]
                    fr, (lo, hi) = c["failure_rate"], c["failure_ci"]
                    fail = f"fail {100 * fr:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]"
                    if not np.isfinite(m["median"]):
                        row.append(fail)
                    else:
                        row.append(f"{m['median']:.3g} [{m['median_ci_low']:.3g}, {m['median_ci_high']:.3g}]"
                                   + (", " + fail if fr else ""))
                out.append(f"| {law.label} | " + " | ".join(row) + " |")
        return "\n".join(out) + "\n"

    def to_json(self, path) -> Path:
        path = Path(path)
        doc = {
            "name": self.config.settings.name,
            "settings": _jsonable(self.config.settings.__dict__),
            "elapsed_s": self.elapsed,
            "cells": _jsonable(self.cells),
        }
        path.write_text(json.dumps(doc, indent=1))
        return path

    def write(self, out_dir, *, plots: bool = True) -> dict:
        """runs.csv, cells.csv, summary.json and (with ``plots``) PNGs in ``out_dir``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        files = {"runs": out / "runs.csv", "cells": out / "cells.csv", "summary": out / "summary.json",
                 "markdown": out / "tables.md"}
        _write_runs_csv(self, files["runs"])
        _write_cells_csv(self, files["cells"])
        self.to_json(files["summary"])
        files["markdown"].write_text("".join(self.markdown(m) for m in ("tail_max_e", "rms_e", "max_abs_u")))
        if plots:
            files.update(_plots(self, out))
        return files


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(val) for k, val in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(x) for x in obj]
    if isinstance(obj, (np.floating, float)):
        return None if not np.isfinite(obj) else float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if hasattr(obj, "value") and hasattr(obj, "name"):
        return obj.value
    return obj


def _tasks(config: CampaignConfig) -> list[Task]:
    s = config.settings
    tasks = []
    for cell, (pi, si, li) in enumerate(config.cells):
        for r0 in range(0, s.runs, s.chunk_size):
            tasks.append(
                Task(
                    cell=cell,
                    plant=config.plants[pi],
                    scenario=config.scenarios[si],
                    scenario_index=si,
                    law=config.laws[li],
                    r0=r0,
                    r1=min(s.runs, r0 + s.chunk_size),
                    settings=s,
                )
            )
    return tasks


class _Progress:
    def __init__(self, total: int, enabled: bool, stream=None):
        self.total, self.enabled, self.done = total, enabled, 0
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()

    def update(self):
        self.done += 1
        if not self.enabled:
            return
        frac = self.done / self.total
        bar = "#" * int(30 * frac)
        el = time.perf_counter() - self.t0
        eta = el / frac - el if frac > 0 else 0.0
        self.stream.write(
            f"\rcampaign [{bar:<30}] {self.done}/{self.total} tasks  {el:5.1f} s  eta {eta:5.1f} s"
        )
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def run(
    config: CampaignConfig, *, executor: Executor | None = None, progress: bool | None = None,
    precompile: bool = True,
) -> CampaignResult:
    """Run a campaign. ``executor``: any concurrent.futures.Executor (None = in this
    process). ``progress`` (default: when stderr is a terminal and there are > 20 tasks).
    ``precompile``: with an executor, first have the workers build each cell's compiled loop
    once (one build task per cell, spread over the workers), so that workers sharing the
    compile cache load it instead of compiling it again (no effect on results)."""
    if not isinstance(config, CampaignConfig):
        from .errors import ParameterTypeError

        raise ParameterTypeError("config", "a CampaignConfig (see load_config / parse_config)", config)
    tasks = _tasks(config)
    if progress is None:
        progress = sys.stderr.isatty() and len(tasks) > 20
    bar = _Progress(len(tasks), progress)
    t0 = time.perf_counter()
    results = [None] * len(tasks)
    if executor is None:
        for i, task in enumerate(tasks):
            results[i] = run_task(task)
            bar.update()
    else:
        if precompile:
            for f in [executor.submit(build_task, task) for task in tasks if task.r0 == 0]:
                f.result()
        futures = [executor.submit(run_task, task) for task in tasks]
        from concurrent.futures import as_completed

        index = {id(f): i for i, f in enumerate(futures)}
        try:
            for f in as_completed(futures):
                results[index[id(f)]] = f.result()
                bar.update()
        except Exception:
            for f in futures:
                f.cancel()
            raise
    elapsed = time.perf_counter() - t0
    return _assemble(config, results, elapsed)


def _assemble(config, results, elapsed) -> CampaignResult:
    cells_meta = config.cells
    runs = {k: np.concatenate([r[k] for r in results]) for k in METRICS}
    cell_of_run = np.concatenate([np.full(len(r["rms_e"]), r["cell"]) for r in results])
    run_index = np.concatenate([np.arange(r["r0"], r["r0"] + len(r["rms_e"])) for r in results])
    runs["cell"] = cell_of_run
    runs["run"] = run_index
    traces = {"t": results[0]["trace_t"]}
    norm_tr = np.concatenate([r["trace_norm"] for r in results])
    err_tr = np.concatenate([r["trace_abs_e"] for r in results])
    cells = []
    for cell, (pi, si, li) in enumerate(cells_meta):
        sel = cell_of_run == cell
        agg = aggregate({k: runs[k][sel] for k in METRICS})
        agg.update(
            cell=cell,
            plant_index=pi,
            scenario_index=si,
            law_index=li,
            plant=config.plants[pi].name,
            scenario=config.scenarios[si].name,
            law=config.laws[li].label,
        )
        cells.append(agg)
        with warnings.catch_warnings():  # cells whose runs all diverged have all-NaN traces
            warnings.simplefilter("ignore", RuntimeWarning)
            traces[cell] = {
                "norm_median": np.nanmedian(norm_tr[sel], axis=0) if sel.any() else None,
                "abs_e_median": np.nanmedian(err_tr[sel], axis=0) if sel.any() else None,
            }
    return CampaignResult(config=config, runs=runs, cells=cells, traces=traces, elapsed=elapsed)


# -- writers -----------------------------------------------------------------------------------


def _write_runs_csv(res: CampaignResult, path: Path):
    import csv

    cfg = res.config
    cells = cfg.cells
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["plant", "scenario", "law", "run", *METRICS])
        for i in range(len(res.runs["run"])):
            pi, si, li = cells[int(res.runs["cell"][i])]
            w.writerow(
                [
                    cfg.plants[pi].name,
                    cfg.scenarios[si].name,
                    cfg.laws[li].label,
                    int(res.runs["run"][i]),
                    *(repr(float(res.runs[k][i])) for k in METRICS),
                ]
            )


def _write_cells_csv(res: CampaignResult, path: Path):
    import csv

    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        head = [
            "plant",
            "scenario",
            "law",
            "n",
            "failures",
            "failure_rate",
            "failure_ci_low",
            "failure_ci_high",
        ]
        stats = ["mean", "ci_low", "ci_high", "median", "median_ci_low", "median_ci_high", "p95", "max"]
        head += [f"{m}_{s}" for m in METRICS if m != "diverged" for s in stats]
        w.writerow(head)
        for c in res.cells:
            row = [
                c["plant"],
                c["scenario"],
                c["law"],
                c["n"],
                c["failures"],
                c["failure_rate"],
                c["failure_ci"][0],
                c["failure_ci"][1],
            ]
            row += [c[m][s] for m in METRICS if m != "diverged" for s in stats]
            w.writerow(row)


def _plots(res: CampaignResult, out: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = res.config
    files = {}
    n_s = len(cfg.plants) * len(cfg.scenarios)
    fig, axes = plt.subplots(n_s, 1, figsize=(8, 2.2 * n_s + 0.6), squeeze=False)
    for k, (pi, si) in enumerate([(p, s) for p in range(len(cfg.plants)) for s in range(len(cfg.scenarios))]):
        ax = axes[k, 0]
        data, labels = [], []
        for cell, (a, b, li) in enumerate(cfg.cells):
            if (a, b) == (pi, si):
                vals = res.runs["rms_e"][(res.runs["cell"] == cell) & (res.runs["diverged"] == 0)]
                data.append(vals if vals.size else [np.nan])
                labels.append(cfg.laws[li].label)
        ax.boxplot(data, showfliers=False)
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7, rotation=20)
        ax.set_yscale("log")
        ax.set_ylabel("RMS e")
        ax.set_title(f"{cfg.plants[pi].name} / {cfg.scenarios[si].name} (diverged runs excluded)", fontsize=8)
    fig.tight_layout()
    files["errors_png"] = out / "error_distribution.png"
    fig.savefig(files["errors_png"], dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(n_s, 1, figsize=(8, 2.2 * n_s + 0.6), squeeze=False)
    t = res.traces["t"]
    for k, (pi, si) in enumerate([(p, s) for p in range(len(cfg.plants)) for s in range(len(cfg.scenarios))]):
        ax = axes[k, 0]
        for cell, (a, b, li) in enumerate(cfg.cells):
            if (a, b) == (pi, si) and not cfg.laws[li].kind.is_fixed_gain:
                tr = res.traces[cell]["norm_median"]
                if tr is not None:
                    ax.plot(t, tr, lw=1, label=cfg.laws[li].label)
        ax.set_ylabel("median ||estimate||")
        ax.set_title(f"{cfg.plants[pi].name} / {cfg.scenarios[si].name}", fontsize=8)
        ax.legend(fontsize=6, ncol=4)
    axes[-1, 0].set_xlabel("t")
    fig.tight_layout()
    files["drift_png"] = out / "estimate_norm.png"
    fig.savefig(files["drift_png"], dpi=100)
    plt.close(fig)
    return files


# -- the built-in comparison -------------------------------------------------------------------


def compare_config(*, runs: int = 50, steps: int = 300, seed: int = 0) -> CampaignConfig:
    """The built-in comparison: the Section 5 plant, a b < 0 variant and a small-gain
    variant b = 0.2 (the initial b = 0.5 overestimates it: b_t must shrink toward the
    singularity, where the gamma policy (25) matters); the Section 5 scenario, larger
    disturbances, G = 3, and a wrong-sign initial b; every law and baseline (fixed-gain
    designs on the initial estimates, linearized at y* = 1)."""
    text = f"""
[campaign]
name = "compare"
runs = {runs}
steps = {steps}
seed = {seed}

[[plants]]
name = "b=+4"
basis = "paper"
theta = [-0.5]
b = 4.0

[[plants]]
name = "b=-4"
basis = "paper"
theta = [-0.5]
b = -4.0

[[plants]]
name = "b=+0.2"
basis = "paper"
theta = [-0.5]
b = 0.2

[[scenarios]]
name = "section5"

[[scenarios]]
name = "large-dist"
amplitude = 1.5
delta_max = 2.0

[[scenarios]]
name = "G=3"
G = 3.0

[[scenarios]]
name = "wrong-sign-b0"
initial = [1.5, -0.5, 0.0, 0.0]

[[laws]]
kind = "paper"
[[laws]]
kind = "paper-fixed-gain"
[[laws]]
kind = "gradient"
[[laws]]
kind = "dead-zone"
[[laws]]
kind = "sigma-mod"
[[laws]]
kind = "projection"
box_margin = 2.0
[[laws]]
kind = "rls"
[[laws]]
kind = "rls"
forgetting = 0.98
label = "rls-forget"
[[laws]]
kind = "pole-placement"
[[laws]]
kind = "lqr-integral"
[[laws]]
kind = "deadbeat"
[[laws]]
kind = "lqr-integral"
model = "true"
label = "lqr-oracle"
"""
    return loads_config(text)


def with_settings(config: CampaignConfig, **changes) -> CampaignConfig:
    """A copy of ``config`` with campaign settings replaced (dataclasses.replace)."""
    return replace(config, settings=replace(config.settings, **changes))
