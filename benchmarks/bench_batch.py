"""Closed-loop throughput of the Section 5 loop, every path side by side (``make bench``).

One table, the same closed loop (plant, paper's law, T steps per run), steps/s (wall clock)
and ns per step per core (CPU time of this process, all its threads, divided by the steps),
the minimum and the median of ``--repeat`` repetitions, and the CPU it ran on:

  - python-control ``input_output_response`` on the interop system (python-control stepping
    the project's CasADi Functions), and on a plain-Python ``nlsys`` of the same loop
    (benchmarks/plain_loop.py, cross-checked against ``simulate`` first): the two
    python-control baselines, each one short run, scaled; the ratios to both are printed
  - ``simulate`` (CasADi's evaluator, step by step; one run, scaled)
  - ``simulate_batch`` record="full" (fresh arrays, and reused ``out=`` buffers), a subset
    ("y", "u", "b") and "metrics", on 1 and 2 threads (B x T steps, a ScenarioBatch)
  - the CasADi map/mapaccum fallback (fewer runs, scaled)
  - a campaign of ``--campaign-runs`` x T steps end to end (a thread pool and a process
    pool of 2 workers, started inside the timing, aggregates included; CPU time of the
    campaign's process and its workers) and ``symadapt check --no-cache`` (every claim proved
    afresh, wall and CPU time; the proof cache is timed by ``python -m benchmarks check``)

with two reference lines computed from measured instruction throughput (benchmarks/limits.py,
a C micro-benchmark built with the same compiler and flags, timed in thread CPU time): the divider limit (the step's
divisions x ns per vector division) and the bandwidth limit of full records (bytes per step /
single-core store bandwidth). Writes build/bench/batch.{csv,json,png}; exit status 1 when a
target printed is not met.

    python -m benchmarks batch [--runs 1000] [--steps 1000] [--repeat 7] [--campaign-runs 100000]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import symadapt as sa
from benchmarks import limits, machine, plain_loop
from symadapt import interop
from symadapt.controller import closed_loop

OUT = Path("build/bench")


def _times(fn, repeat):
    """(CPU seconds, wall seconds) of each of ``repeat`` runs of ``fn``."""
    return [machine.cpu_seconds(fn) for _ in range(repeat)]


def _children_cpu() -> float:
    """CPU seconds of the finished child processes (and their waited-for children)."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _campaign_config_text(runs, steps, chunk):
    return f"""
[campaign]
name = "bench"
runs = {runs}
steps = {steps}
chunk_size = {chunk}
[[plants]]
theta = [-0.5]
b = 4.0
[[scenarios]]
name = "section5"
[[laws]]
kind = "paper"
"""


_CAMPAIGN = """
import resource, sys, time
from symadapt import campaign as C
from symadapt.campaign import ExecutorKind, loads_config
cfg = loads_config(sys.argv[1])
t0 = time.perf_counter()
with C.make_executor(ExecutorKind(sys.argv[2]), workers=int(sys.argv[3])) as ex:
    res = C.run(cfg, executor=ex, progress=False)
wall = time.perf_counter() - t0
cpu = sum(getattr(resource.getrusage(who), f) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
          for f in ("ru_utime", "ru_stime"))
print(wall, cpu, len(res.runs["run"]))
"""


def _campaign_end_to_end(runs, steps, chunk, workers, kind):
    """(CPU s, wall s) from the config to the CampaignResult (aggregates included), the pool
    started inside, in a fresh interpreter (spawned workers import only what a campaign
    needs); the CPU time is the interpreter's and its workers', start-up included."""
    text = _campaign_config_text(runs, steps, chunk)
    proc = subprocess.run([sys.executable, "-c", _CAMPAIGN, text, kind, str(workers)], capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-2000:])
    wall, cpu, n = proc.stdout.split()
    assert int(n) == runs
    return float(cpu), float(wall)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks batch")
    ap.add_argument("--runs", type=int, default=1000, help="runs B of the batch paths (default 1000)")
    ap.add_argument("--steps", type=int, default=1000, help="steps T per run (default 1000)")
    ap.add_argument("--repeat", type=int, default=7, help="repetitions of the batch paths (default 7)")
    ap.add_argument("--campaign-runs", type=int, default=100_000, help="runs of the campaign (default 100000)")
    ap.add_argument("--no-campaign", action="store_true", help="do not time the campaign")
    ap.add_argument("--no-check", action="store_true", help="do not time symadapt check --no-cache")
    args = ap.parse_args(argv)
    B, T, R = args.runs, args.steps, args.repeat
    ex = sa.paper_example(seed=0, steps=T)
    plant, law = ex.plant, ex.law
    scenarios = sa.paper_scenarios(range(B), steps=T)
    cl = closed_loop(plant, law)
    sa.simulate_batch(plant, law, scenarios[0], ex.initial, backend=sa.Backend.COMPILED)  # compile outside timings
    rows = []

    def add(name, threads, steps, times, note=""):
        cpu, wall = [t[0] for t in times], [t[1] for t in times]
        rows.append(dict(method=name, threads=threads, steps=steps, seconds_min=min(wall),
                         seconds_median=float(np.median(wall)), cpu_seconds_min=min(cpu),
                         cpu_seconds_median=float(np.median(cpu)), steps_per_s=steps / min(wall),
                         steps_per_s_median=steps / float(np.median(wall)),
                         ns_per_step_core=min(cpu) / steps * 1e9, note=note))

    Tpc = max(10, T // 5)
    short = sa.paper_scenario(seed=0, steps=Tpc)
    sysc = interop.to_nlsys(plant, law)
    add("python-control input_output_response", 1, Tpc,
        _times(lambda: interop.response(plant, law, short, ex.initial, system=sysc), 3),
        f"T={Tpc}, scaled; the CasADi-wrapped interop system")
    plain_err = plain_loop.cross_check(plant, law, short, ex.initial)
    sysp = plain_loop.plain_nlsys(plant, law)
    add("python-control, plain-Python nlsys", 1, Tpc,
        _times(lambda: plain_loop.plain_response(plant, law, short, ex.initial, system=sysp), 3),
        f"T={Tpc}, scaled; agrees with simulate to {plain_err:.1e}")
    Ts = max(10, T)
    one = sa.paper_scenario(seed=0, steps=Ts)
    add("simulate (CasADi evaluator, per step)", 1, Ts, _times(lambda: sa.simulate(plant, law, one, ex.initial), 3),
        f"T={Ts}")

    def batch(record="full", out=None, threads=1):
        return lambda: sa.simulate_batch(plant, law, scenarios, ex.initial, record=record, out=out, threads=threads)

    # the batch paths are timed round-robin (one repetition of each per round), so that every
    # path sees the same moments of a shared machine and the minimum compares like with like
    suite = []
    for th in (1, 2):
        suite.append(("simulate_batch full, fresh arrays", th, batch(threads=th), f"B={B} x T={T}"))
        for name, record in (("full, out= buffers", "full"), ("subset (y, u, b), out=", ("y", "u", "b")),
                             ("metrics", "metrics")):
            suite.append((f"simulate_batch {name}", th, batch(record, batch(record, threads=th)(), th), ""))
    times = [[] for _ in suite]
    for _ in range(R):
        for k, (_, _, fn, _) in enumerate(suite):
            times[k].append(machine.cpu_seconds(fn))
    for (name, th, _, note), ts in zip(suite, times):
        add(name, th, B * T, ts, note)
    Bf = max(1, B // 50)
    few = sa.paper_scenarios(range(Bf), steps=T)
    add("simulate_batch CasADi fallback (map/mapaccum)", 1, Bf * T,
        _times(lambda: sa.simulate_batch(plant, law, few, ex.initial, backend=sa.Backend.CASADI), 3),
        f"B={Bf} x T={T}, scaled")
    campaign_s = None
    if not args.no_campaign:
        for kind in ("thread", "process"):
            _campaign_end_to_end(8, T, 4, 2, kind)  # the compile cache is warm: time the run, not a build
            times = [_campaign_end_to_end(args.campaign_runs, T, 2000, 2, kind) for _ in range(2)]
            best = min(t[1] for t in times)
            campaign_s = best if campaign_s is None else min(campaign_s, best)
            add(f"campaign end to end ({kind} pool, 2 workers)", 2, args.campaign_runs * T, times,
                f"{args.campaign_runs} runs x T={T}, pool start and aggregates included")
    check_s = None
    if not args.no_check:
        t0, c0 = time.perf_counter(), _children_cpu()
        proc = subprocess.run([sys.executable, "-m", "symadapt.cli", "check", "--quiet", "--no-cache"],
                              capture_output=True, text=True)
        check_s, check_cpu = time.perf_counter() - t0, _children_cpu() - c0
        note = proc.stdout.strip().splitlines()[-1] if proc.stdout else ""
        rows.append(dict(method="symadapt check --no-cache", threads=os.cpu_count(), steps=0, seconds_min=check_s,
                         seconds_median=check_s, cpu_seconds_min=check_cpu, cpu_seconds_median=check_cpu,
                         steps_per_s=float("nan"), steps_per_s_median=float("nan"), ns_per_step_core=float("nan"),
                         note=note))

    lim = limits.measure()
    counts = limits.step_counts(cl)
    vec = None
    if sa._compiled.toolchain().family == "gcc":
        vec = sa._compiled.vectorization_report(cl.step_function, cl.init_function, law.d)
    rec_bytes = 8 * (len(sa.results.TRAJECTORY) + cl.n_estimate)
    divider_ns = counts["divisions"] * lim["div_ns"]
    bandwidth_ns = rec_bytes / lim["nt_store_gbs"] + 32 / lim["read_gbs"]
    bandwidth_rfo_ns = rec_bytes / lim["store_gbs"] + 32 / lim["read_gbs"]
    ref = {(r["method"], r["threads"]): r for r in rows}
    pc = ref[("python-control input_output_response", 1)]["ns_per_step_core"]
    pc_plain = ref[("python-control, plain-Python nlsys", 1)]["ns_per_step_core"]
    for r in rows:  # per core: python-control's CPU time per step over this row's
        r["x_python_control"] = pc / r["ns_per_step_core"]
        r["x_python_control_plain"] = pc_plain / r["ns_per_step_core"]
    load = machine.load_average()
    print(f"Section 5 closed loop on {machine.describe()}; kernel {lim['isa']} ({lim['flags'] or 'portable'}); "
          f"min and median of {R} repetitions; ns/step/core = CPU time / steps")
    print(f"{'method':48s} {'thr':>3s} {'steps':>10s} {'min s':>8s} {'median s':>8s} {'CPU s':>8s} {'steps/s':>10s} "
          f"{'ns/step/core':>12s} {'x p-c':>8s} {'x plain':>8s}  note")
    for r in rows:
        print(f"{r['method']:48s} {r['threads']:3d} {r['steps']:10d} {r['seconds_min']:8.4f} "
              f"{r['seconds_median']:8.4f} {r['cpu_seconds_min']:8.3f} {r['steps_per_s']:10.3e} "
              f"{r['ns_per_step_core']:12.2f} {r['x_python_control']:8.3g} {r['x_python_control_plain']:8.3g}  "
              f"{r['note']}")
    print("x p-c: per core, against python-control stepping the CasADi-wrapped interop system; x plain: against "
          "python-control stepping the loop written in plain Python")
    print(f"reference: one step = {counts['flops']} flops with {counts['divisions']} divisions; a division "
          f"{lim['div_ns']:.3f} ns -> divider limit {divider_ns:.2f} ns/step/core "
          f"({1e9 / divider_ns:.2e} steps/s/core)")
    if vec is not None:
        print(f"gcc -fopt-info-vec on the lane kernel: {vec['step_loop'] or 'NOT vectorized'} "
              f"(rewritten statements: {vec['rewritten']})")
    print(f"reference: full record {rec_bytes} B/step + 32 B/step of signals; stores {lim['store_gbs']:.1f} GB/s, "
          f"non-temporal {lim['nt_store_gbs']:.1f} GB/s, reads {lim['read_gbs']:.1f} GB/s per core -> bandwidth "
          f"limit {bandwidth_ns:.2f} ns/step/core ({bandwidth_rfo_ns:.2f} with ordinary stores)")
    m1 = ref[("simulate_batch metrics", 1)]
    f1 = ref[("simulate_batch full, out= buffers", 1)]
    targets = [("metrics path <= 10 ns/step/core", m1["ns_per_step_core"] <= 10, f"{m1['ns_per_step_core']:.2f} ns"),
               ("full records with out= <= 15 ns/step/core", f1["ns_per_step_core"] <= 15,
                f"{f1['ns_per_step_core']:.2f} ns"),
               ("metrics >= 2000x python-control (per core)", m1["x_python_control"] >= 2000,
                f"{m1['x_python_control']:.0f}x; {m1['x_python_control_plain']:.0f}x the plain-Python nlsys")]
    if campaign_s is not None:
        targets.append((f"campaign {args.campaign_runs} x {T} end to end <= 2 s wall", campaign_s <= 2,
                        f"{campaign_s:.2f} s"))
    if check_s is not None:
        targets.append(("symadapt check --no-cache (cold) <= 40 s wall", check_s <= 40,
                        f"{check_s:.1f} s, {check_cpu:.1f} s CPU"))
    for name, ok, val in targets:
        print(f"target {name}: {'met' if ok else 'NOT met'} ({val})")
    OUT.mkdir(parents=True, exist_ok=True)
    with (OUT / "batch.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    doc = dict(rows=rows, limits=dict(lim, **counts, divider_ns=divider_ns, bandwidth_ns=bandwidth_ns,
                                      bandwidth_rfo_ns=bandwidth_rfo_ns, record_bytes=rec_bytes),
               vectorization=None if vec is None else vec["step_loop"],
               targets=[dict(target=n, met=bool(ok), value=v) for n, ok, v in targets], load=load,
               machine=machine.info())
    (OUT / "batch.json").write_text(json.dumps(doc, indent=1))
    _plot(rows, divider_ns, bandwidth_ns, OUT / "batch.png")
    return 0 if all(ok for _, ok, _ in targets) else 1  # python -m benchmarks: 1 when a target is not met


def _plot(rows, divider_ns, bandwidth_ns, path):
    from matplotlib.figure import Figure

    rows = [r for r in rows if np.isfinite(r["ns_per_step_core"])]
    fig = Figure(figsize=(9, 0.45 * len(rows) + 1.5))
    ax = fig.add_subplot()
    labels = [f"{r['method']} ({r['threads']}t)" for r in rows]
    ax.barh(range(len(rows)), [r["ns_per_step_core"] for r in rows], color="tab:blue")
    ax.set_yticks(range(len(rows)), labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.axvline(divider_ns, color="tab:red", ls="--", label=f"divider limit {divider_ns:.1f} ns")
    ax.axvline(bandwidth_ns, color="tab:green", ls=":", label=f"bandwidth limit (full record) {bandwidth_ns:.1f} ns")
    ax.set_xlabel("ns per step per core (CPU time, min of repetitions; lower is faster)")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
