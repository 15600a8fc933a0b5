"""Soak: AdaptiveController over 10^7 steps of a closed loop; resident memory stays flat.

The Section 5 plant y_{t+1} = -0.5 y^3/(1 + y^2) + 4 u_t + v_{t+1} (v uniform in +-0.5, a
square-wave set-point of period 200) is stepped in plain Python around
``AdaptiveController`` (CASADI backend, the default bounded history of 10 000 calls). The
resident set size (``/proc/self/statm``) is sampled every ``--every`` steps; the benchmark
fails (exit 1) when it grows by more than ``--max-growth-mb`` between the first sample after
the history filled and the last one. Prints the samples, writes
build/bench/soak.{csv,json} and build/bench/soak.png (RSS against t).

    python -m benchmarks soak                          # 10^7 steps (a few minutes)
    python -m benchmarks.bench_soak --steps 200000     # shorter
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

OUT = Path("build/bench")


def _rss_mb() -> float:
    """The resident set size of this process, MiB."""
    with open("/proc/self/statm") as fh:
        pages = int(fh.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def main(argv: list[str] | None = None) -> int:
    """Run the soak.

    Parameters
    ----------
    argv : list of str
        ``--steps`` (default 10^7), ``--every`` (default steps / 20), ``--max-growth-mb``
        (default 16).

    Returns
    -------
    int
        0 when the RSS stayed within the allowed growth and the loop stayed bounded, else 1.
    """
    ap = argparse.ArgumentParser(prog="python -m benchmarks soak")
    ap.add_argument("--steps", type=int, default=10_000_000, help="controller calls (default 10^7)")
    ap.add_argument("--every", type=int, default=0, help="sample the RSS every this many calls (default steps/20)")
    ap.add_argument("--max-growth-mb", type=float, default=16.0, help="allowed RSS growth after the history filled")
    args = ap.parse_args(argv or [])
    steps, every = args.steps, args.every or max(1, args.steps // 20)
    ex = sa.paper_example(steps=10)
    ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial)
    rng = np.random.default_rng(0)
    block = 100_000
    rows, y, worst = [], 0.0, 0.0
    t0, c0 = time.perf_counter(), time.process_time()
    for start in range(0, steps, block):
        noise = rng.uniform(-0.5, 0.5, block).tolist()
        for k in range(min(block, steps - start)):
            t = start + k
            u = ctrl.step(y, 1.0 if ((t + 1) // 100) % 2 == 0 else 2.0, 1.0)
            y = -0.5 * y**3 / (1 + y * y) + 4.0 * u + noise[k]
            worst = max(worst, abs(y))
            if (t + 1) % every == 0 or t == 0:
                rows.append({"t": t + 1, "rss_mb": round(_rss_mb(), 2), "cpu_s": round(time.process_time() - c0, 2),
                             "max_abs_y": round(worst, 4)})
                print(f"t = {t + 1:>10d}   RSS {rows[-1]['rss_mb']:8.2f} MiB   CPU {rows[-1]['cpu_s']:8.1f} s   "
                      f"max|y| {worst:.3f}", flush=True)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    filled = [r for r in rows if r["t"] >= 2 * 10_000] or rows
    growth = filled[-1]["rss_mb"] - filled[0]["rss_mb"]
    ok = growth <= args.max_growth_mb and np.isfinite(worst)
    summary = {"steps": steps, "history": 10_000, "rss_first_mb": filled[0]["rss_mb"],
               "rss_last_mb": filled[-1]["rss_mb"], "growth_mb": round(growth, 2),
               "allowed_growth_mb": args.max_growth_mb, "cpu_s": round(cpu, 1), "wall_s": round(wall, 1),
               "us_per_step_cpu": round(cpu / steps * 1e6, 2), "max_abs_y": worst, "ok": bool(ok)}
    print(f"\n{steps} steps: RSS {filled[0]['rss_mb']:.2f} -> {filled[-1]['rss_mb']:.2f} MiB after the history "
          f"filled (growth {growth:+.2f} MiB, allowed {args.max_growth_mb}), {summary['us_per_step_cpu']} us CPU "
          f"per step (plant and controller), max|y| {worst:.3f}: {'OK' if ok else 'FAILED'}")
    OUT.mkdir(parents=True, exist_ok=True)
    with (OUT / "soak.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (OUT / "soak.json").write_text(json.dumps({"summary": summary, "samples": rows}, indent=2))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot([r["t"] for r in rows], [r["rss_mb"] for r in rows], "o-")
    ax.set_xlabel("controller calls t")
    ax.set_ylabel("resident memory (MiB)")
    ax.set_title(f"AdaptiveController soak: {steps:.0e} steps, history = 10 000 calls")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT / "soak.png", dpi=100)
    plt.close(fig)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main(__import__("sys").argv[1:]))
