"""Closed-loop steps per second for the Section 5 plant (issue: core benchmark).

Measured in one run, on the same closed loop:
  - simulate_batch, compiled C, 1 thread and 2 threads (B x T steps; scenarios given as a
    ScenarioBatch, and once as a list of Scenario objects, which adds the stacking)
  - simulate_batch, CasADi map/mapaccum fallback (fewer runs, scaled)
  - a Python loop calling the CasADi step Function once per step (fewer steps, scaled)
  - python-control input_output_response on the interop system (fewer steps, scaled)
Prints a table with ratios and writes build/bench/batch.{csv,json}.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import time
from pathlib import Path

import numpy as np

import symadapt as sa
from symadapt import interop
from symadapt.controller import closed_loop

OUT = Path("build/bench")


def _best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks batch")
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    B, T = args.runs, args.steps
    ex = sa.paper_example(seed=0, steps=T)
    scenario_list = [sa.paper_scenario(seed=s, steps=T) for s in range(B)]
    scenarios = sa.ScenarioBatch.from_scenarios(scenario_list)  # stacked once, as a Monte Carlo study would
    plant, law = ex.plant, ex.law
    # warm-up: compile (or load from the cache) once, outside the timings
    sa.simulate_batch(plant, law, scenario_list[:2], ex.initial, backend=sa.Backend.COMPILED)

    rows = []

    def add(name, steps, seconds, note=""):
        rows.append(dict(method=name, steps=steps, seconds=seconds, steps_per_s=steps / seconds, note=note))

    for threads in (1, 2):
        s = _best(lambda n=threads: sa.simulate_batch(plant, law, scenarios, ex.initial,
                                                      backend=sa.Backend.COMPILED, threads=n), args.repeat)
        add(f"simulate_batch compiled, {threads} thread{'s' if threads > 1 else ''}", B * T, s,
            f"B={B} x T={T}")
    s = _best(lambda: sa.simulate_batch(plant, law, scenario_list, ex.initial, backend=sa.Backend.COMPILED,
                                        threads=1), args.repeat)
    add("simulate_batch compiled, 1 thread, list of Scenarios", B * T, s, "includes stacking the list")
    Bf = max(1, B // 50)
    s = _best(lambda: sa.simulate_batch(plant, law, scenario_list[:Bf], ex.initial, backend=sa.Backend.CASADI), 1)
    add("simulate_batch CasADi fallback (map/mapaccum)", Bf * T, s, f"B={Bf} x T={T}, scaled")
    Tl = max(10, T // 5)
    F = closed_loop(plant, law).step_function
    sc = scenario_list[0]

    def py_loop():
        p, x, u = ex.initial, np.zeros(1), 0.0
        for t in range(1, Tl + 1):
            out = F(p, x, u, sc.ystar[t], sc.v[t], sc.Delta[t], sc.g[t])
            p, x, u = out[0], out[1], out[2]

    s = _best(py_loop, 1)
    add("Python loop, CasADi Function per step", Tl, s, f"T={Tl}, scaled")
    short = sa.paper_scenario(seed=0, steps=Tl)
    sysc = interop.to_nlsys(plant, law)
    s = _best(lambda: interop.response(plant, law, short, ex.initial, system=sysc), 1)
    add("python-control input_output_response (interop)", Tl, s, f"T={Tl}, scaled")

    ref = {r["method"]: r["steps_per_s"] for r in rows}
    pc = ref["python-control input_output_response (interop)"]
    one = ref["simulate_batch compiled, 1 thread"]
    print(f"Section 5 closed loop, {os.cpu_count()} cores; best of {args.repeat} for the compiled path")
    print(f"{'method':56s} {'steps':>9s} {'seconds':>9s} {'steps/s':>11s} {'vs python-control':>18s}")
    for r in rows:
        print(f"{r['method']:56s} {r['steps']:9d} {r['seconds']:9.4f} {r['steps_per_s']:11.3e} "
              f"{r['steps_per_s'] / pc:17.1f}x   {r['note']}")
    print(f"targets: compiled 1 thread >= 2e7 steps/s: {'met' if one >= 2e7 else 'NOT met'} ({one:.3e}); "
          f">= 500x python-control: {'met' if one / pc >= 500 else 'NOT met'} ({one / pc:.0f}x)")
    OUT.mkdir(parents=True, exist_ok=True)
    with (OUT / "batch.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (OUT / "batch.json").write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
