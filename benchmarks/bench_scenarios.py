"""Scenario generation against the simulation it feeds: the plain construction, paper_scenarios, the metrics path.

Measured in one run, CPU time of this process (all its threads), on the Section 5 signals
(T = ``--steps``):

  - "plain construction": the Section 5 scenario built one seed at a time the plain way
    (numpy's ``SeedSequence`` and two ``default_rng`` per seed, the 10-bit LFSR stepped bit
    by bit in Python, the rows stacked by ``ScenarioBatch.from_scenarios``), the way
    ``paper_scenario`` computed it before it was vectorized; kept here as the baseline;
  - ``paper_scenario`` (one seed per call) and ``paper_scenarios`` (``--seeds`` seeds at
    once), which must give the plain construction's arrays bit for bit (checked before
    timing, on the first 64 seeds);
  - ``simulate_batch(record="metrics")`` of the same batch on one thread: the time the
    scenarios are generated for.

Prints the table, ms per scenario and the ratio to the simulation, and writes
build/bench/scenarios.{csv,json,png}.

    python -m benchmarks scenarios [--seeds 20000] [--steps 1000] [--repeat 3] [--calls 200]
                                   [--plain-seeds N]
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

import symadapt as sa
from benchmarks import machine
from symadapt import paper, signals

OUT = Path("build/bench")


def plain_lfsr_bits(nbits: int, length: int, state: int) -> np.ndarray:
    """The register stepped one bit at a time (the definition of ``symadapt.lfsr.lfsr_bits``)."""
    taps, mask = signals.LFSR_TAPS[nbits], (1 << nbits) - 1
    out, s = np.empty(length, dtype=np.int8), int(state)
    for i in range(length):
        out[i] = s & 1
        fb = 0
        for tap in taps:
            fb ^= (s >> (nbits - tap)) & 1
        s = ((s >> 1) | (fb << (nbits - 1))) & mask
    return out


def plain_scenario(seed: int, steps: int) -> sa.Scenario:
    """The Section 5 scenario of ``seed``, built with one generator object at a time."""
    n = steps + 1
    s_prbs, s_delta = (int(c.generate_state(1)[0]) for c in np.random.SeedSequence(int(seed)).spawn(2))
    state = int(np.random.default_rng(s_prbs).integers(1, 1 << paper.PRBS_BITS))
    v = paper.PRBS_AMPLITUDE * (2.0 * plain_lfsr_bits(paper.PRBS_BITS, n, state) - 1.0)
    delta = np.random.default_rng(s_delta).uniform(*paper.DELTA_RANGE, n)
    g = np.abs(paper.G * np.sin(paper.OMEGA * np.arange(n)))
    ystar = signals.piecewise(n, [p for p in paper.SETPOINTS if p[0] < n])
    return sa.Scenario(ystar=ystar, v=v, Delta=delta * g, g=g, eps_bound=abs(paper.PRBS_AMPLITUDE),
                       D_bound=paper.DELTA_RANGE[1], name=f"section5-seed{seed}")


def plain_scenarios(seeds, steps: int) -> sa.ScenarioBatch:
    """:func:`plain_scenario` of every seed, stacked."""
    return sa.ScenarioBatch.from_scenarios([plain_scenario(s, steps) for s in seeds])


def _same_bits(a, b) -> bool:
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def _best(fn, repeat: int) -> tuple[float, float]:
    """(min CPU s, min wall s) over ``repeat`` runs of ``fn``."""
    runs = [machine.cpu_seconds(fn) for _ in range(max(1, repeat))]
    return min(r[0] for r in runs), min(r[1] for r in runs)


def main(argv=None) -> int:
    """Run the benchmark.

    Parameters
    ----------
    argv : list of str, optional
        The options (``--help`` lists them).

    Returns
    -------
    int
        0, or 1 when ``paper_scenarios`` did not give the plain construction's arrays.
    """
    ap = argparse.ArgumentParser(prog="python -m benchmarks scenarios",
                                 description="Scenario generation: plain construction, paper_scenarios, simulation.")
    ap.add_argument("--seeds", type=int, default=20_000, help="scenarios per batch (default 20000)")
    ap.add_argument("--steps", type=int, default=1000, help="the horizon T (default 1000)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions of the fast paths, the best kept (default 3)")
    ap.add_argument("--calls", type=int, default=200, help="paper_scenario calls per measurement (default 200)")
    ap.add_argument("--plain-seeds", type=int, default=None,
                    help="seeds of the plain construction's batch, timed once (default --seeds; fewer: scaled)")
    args = ap.parse_args(argv)
    S, T, R = args.seeds, args.steps, args.repeat
    S_plain = S if args.plain_seeds is None else max(1, min(args.plain_seeds, S))
    ex = sa.paper_example(seed=0, steps=T)

    check = sa.paper_scenarios(range(64), steps=T)
    ref = plain_scenarios(range(64), T)
    same = all(_same_bits(getattr(check, k), getattr(ref, k)) for k in ("ystar", "v", "Delta", "g"))
    one = sa.paper_scenario(seed=7, steps=T)
    same = same and all(_same_bits(getattr(one, k), getattr(plain_scenario(7, T), k)) for k in ("v", "Delta"))
    print(f"{machine.describe()}; T = {T}; CPU time of this process, best of {R}")
    print(f"paper_scenarios = plain construction, bit for bit (64 seeds): {'yes' if same else 'NO'}")

    rows = []

    def add(what, path, runs, cpu, wall, note=""):
        rows.append(dict(what=what, path=path, runs=runs, steps=T, cpu_s=cpu, wall_s=wall,
                         ms_per_scenario=cpu / runs * 1e3, ns_per_step=cpu / (runs * T) * 1e9, note=note))

    n_plain = max(1, args.calls // 4)
    cpu, wall = _best(lambda: [plain_scenario(s, T) for s in range(n_plain)], 1)
    add("one scenario per call", "plain construction", n_plain, cpu, wall, f"{n_plain} calls")
    cpu, wall = _best(lambda: [sa.paper_scenario(seed=s, steps=T) for s in range(args.calls)], R)
    add("one scenario per call", "paper_scenario", args.calls, cpu, wall, f"{args.calls} calls")

    cpu, wall = machine.cpu_seconds(lambda: plain_scenarios(range(S_plain), T))
    scale = S / S_plain
    add(f"batch of {S}", "plain construction", S, cpu * scale, wall * scale,
        "timed once" + ("" if S_plain == S else f", {S_plain} seeds scaled x{scale:g}"))
    cpu, wall = _best(lambda: sa.paper_scenarios(range(S), steps=T), R)
    add(f"batch of {S}", "paper_scenarios", S, cpu, wall)
    batch = sa.paper_scenarios(range(S), steps=T)
    sa.simulate_batch(ex.plant, ex.law, batch[0], ex.initial, record="metrics")  # compile outside the timing
    cpu, wall = _best(lambda: sa.simulate_batch(ex.plant, ex.law, batch, ex.initial, record="metrics", threads=1), R)
    add(f"batch of {S}", "simulate_batch metrics (1 thread)", S, cpu, wall, "the simulation of that batch")

    print(f"{'what':24s} {'path':36s} {'runs':>7s} {'CPU s':>9s} {'wall s':>9s} {'ms/scenario':>12s} "
          f"{'ns/step':>9s}  note")
    for r in rows:
        print(f"{r['what']:24s} {r['path']:36s} {r['runs']:7d} {r['cpu_s']:9.4f} {r['wall_s']:9.4f} "
              f"{r['ms_per_scenario']:12.4f} {r['ns_per_step']:9.2f}  {r['note']}")
    by = {(r["what"], r["path"]): r for r in rows}
    per_plain, per_new = by[("one scenario per call", "plain construction")], by[("one scenario per call",
                                                                                  "paper_scenario")]
    b_plain, b_new = by[(f"batch of {S}", "plain construction")], by[(f"batch of {S}", "paper_scenarios")]
    sim = by[(f"batch of {S}", "simulate_batch metrics (1 thread)")]
    summary = dict(
        speedup_one=per_plain["cpu_s"] / per_plain["runs"] / (per_new["cpu_s"] / per_new["runs"]),
        speedup_batch=b_plain["cpu_s"] / b_new["cpu_s"],
        generation_over_simulation=b_new["cpu_s"] / sim["cpu_s"],
        plain_over_simulation=b_plain["cpu_s"] / sim["cpu_s"])
    print(f"paper_scenario: {summary['speedup_one']:.1f}x the plain construction per scenario; paper_scenarios({S}): "
          f"{summary['speedup_batch']:.0f}x; generating the batch takes {summary['generation_over_simulation']:.2f}x "
          f"the time of simulating it on the metrics path (the plain construction "
          f"{summary['plain_over_simulation']:.0f}x)")
    met = summary["generation_over_simulation"] < 1.0
    print(f"target paper_scenarios({S}, steps={T}) in less time than simulating them (metrics path): "
          f"{'met' if met else 'NOT met'} ({b_new['cpu_s']:.3f} s vs {sim['cpu_s']:.3f} s)")

    OUT.mkdir(parents=True, exist_ok=True)
    with (OUT / "scenarios.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (OUT / "scenarios.json").write_text(json.dumps(dict(machine=machine.info(), rows=rows, summary=summary,
                                                        bit_for_bit=same, target_met=met), indent=1))
    _plot(rows, S, OUT / "scenarios.png")
    return 0 if same else 1


def _plot(rows, S, path):
    from matplotlib.figure import Figure

    batch = [r for r in rows if r["what"] == f"batch of {S}"]
    fig = Figure(figsize=(8, 2.6))
    ax = fig.add_subplot()
    ax.barh(range(len(batch)), [r["cpu_s"] for r in batch], color=["tab:gray", "tab:blue", "tab:green"][:len(batch)])
    ax.set_yticks(range(len(batch)), [r["path"] for r in batch], fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    for i, r in enumerate(batch):
        ax.text(r["cpu_s"], i, f" {r['cpu_s']:.3g} s", va="center", fontsize=8)
    ax.set_xlabel(f"CPU seconds for {S} scenarios of T = {batch[0]['steps']} (log; lower is faster)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
