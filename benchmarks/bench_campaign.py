"""Campaign throughput (runs x steps / s): 1e5 runs of 1e3 steps of the Section 5 loop
(paper's law), in this process (serial), on a thread pool, on a process pool and on a Dask
LocalCluster (loopback), all in the same run; results checked bitwise identical. "startup"
is the executor start plus a small warm-up campaign (workers import symadapt and load the
compiled loop); "run" is the timed campaign alone. Each task generates its runs' signals at
once and streams per-run metrics in the compiled loop (record="metrics"): nothing of size
T leaves a worker. The end-to-end time of one campaign, pool start included, is a row of
``python -m benchmarks batch``.

    python -m benchmarks campaign            # full size
    python -m benchmarks.bench_campaign --runs 20000 --steps 500 --workers 2
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import time
from pathlib import Path

import numpy as np

OUT = Path("build/bench")


def _config(runs, steps, chunk):
    from symadapt.campaign import loads_config

    return loads_config(f"""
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
""")


def main(argv) -> int:
    from symadapt import campaign as C
    from symadapt.campaign import ExecutorKind

    ap = argparse.ArgumentParser(prog="bench_campaign")
    ap.add_argument("--runs", type=int, default=100_000)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--chunk", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--repeat", type=int, default=2, help="timed campaigns per executor (best and worst reported)")
    args = ap.parse_args(argv)
    cfg = _config(args.runs, args.steps, args.chunk)
    C.run(_config(4, args.steps, 4))  # compile (cached) outside the timings
    kinds = [ExecutorKind.SERIAL, ExecutorKind.THREAD, ExecutorKind.PROCESS]
    try:
        import distributed  # noqa: F401

        kinds.append(ExecutorKind.DASK)
    except ImportError:
        print("(dask not installed: the Dask LocalCluster row is skipped)")
    rows, ref = [], None
    for kind in kinds:
        t0 = time.perf_counter()
        with C.make_executor(kind, workers=args.workers) as ex:
            # startup: start the workers and let each build (or load) the compiled loop
            C.run(_config(4 * args.workers, args.steps, 1), executor=ex, progress=False)
            t1 = time.perf_counter()
            times = []
            for _ in range(args.repeat):
                res = C.run(cfg, executor=ex, progress=False)
                times.append(res.elapsed)
        if ref is None:
            ref = res
        same = all(np.array_equal(ref.runs[k], res.runs[k], equal_nan=True) for k in ref.runs)
        steps = args.runs * args.steps
        best, worst = min(times), max(times)
        rows.append(dict(executor=kind.value, workers=1 if kind is ExecutorKind.SERIAL else args.workers,
                         startup_s=t1 - t0, run_s_best=best, run_s_worst=worst,
                         steps_per_s=steps / best, steps_per_s_worst=steps / worst,
                         steps_per_s_with_startup=steps / (t1 - t0 + best), identical=same))
    try:
        load = " load average %.2f" % os.getloadavg()[0]
    except OSError:
        load = ""
    print(f"campaign throughput: {args.runs} runs x {args.steps} steps, chunk {args.chunk}, "
          f"{os.cpu_count()} cores,{load}, best/worst of {args.repeat}")
    print(f"{'executor':<9} {'workers':>7} {'startup s':>9} {'run s best':>10} {'worst':>6} {'steps/s best':>13} "
          f"{'worst':>8} {'incl. startup':>13} {'identical':>9}")
    for r in rows:
        print(f"{r['executor']:<9} {r['workers']:>7} {r['startup_s']:>9.2f} {r['run_s_best']:>10.2f} "
              f"{r['run_s_worst']:>6.2f} {r['steps_per_s']:>13.3g} {r['steps_per_s_worst']:>8.3g} "
              f"{r['steps_per_s_with_startup']:>13.3g} {str(r['identical']):>9}")
    OUT.mkdir(parents=True, exist_ok=True)
    with (OUT / "campaign.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (OUT / "campaign.json").write_text(json.dumps(rows, indent=1))
    return 0 if all(r["identical"] for r in rows) else 1


if __name__ == "__main__":
    import sys

    sys.exit(main(sys.argv[1:]))
