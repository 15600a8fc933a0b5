"""Worst-case falsifier: seconds per objective, on the known violations and on the corrected law.

Runs :func:`proofs_checks.falsify` with its default search (T = 30, 256 Monte Carlo runs,
4 IPOPT starts, iteration caps 10, 40, 120) on the printed-paper cases it must break (the
printed normalization at G = 3, the printed dead-zone sign, a fixed gain on a small-gain
plant with a wrong-sign b_0) and on the corrected law for every objective, and reports the
re-simulated worst value, whether the claim broke and the wall time. Writes
build/bench/falsify.csv and falsify.json.

    python -m benchmarks falsify [--steps 30] [--out build/bench]
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

# (label, objective, arguments, expected violation)
CASES = (
    ("printed normalization, G = 3, b0 = 4", "v-increase", dict(variant="printed-normalization", G=3.0, b0=4.0),
     True),
    ("printed dead-zone sign", "v-increase", dict(variant="printed-dead-zone"), True),
    ("printed dead-zone sign", "tail-error", dict(variant="printed-dead-zone"), True),
    ("FixedGain(1), b = 0.2, b0 = -0.5", "min-b", dict(gain="fixed:1", b=0.2, b0=-0.5), True),
    ("corrected, G = 3, b0 = 4", "v-increase", dict(G=3.0, b0=4.0), False),
    ("corrected, G = 3, b0 = 4", "min-b", dict(G=3.0, b0=4.0), False),
    ("corrected, G = 3, b0 = 4", "tail-error", dict(G=3.0, b0=4.0), False),
    ("corrected, G = 3, b0 = 4", "estimate-norm", dict(G=3.0, b0=4.0), False),
    ("corrected, b = 0.2, b0 = -0.5", "min-b", dict(b=0.2, b0=-0.5), False),
)


def main(argv) -> int:
    """Run the cases; 0 when each found (or did not find) a violation as expected.

    Parameters
    ----------
    argv : list of str
        ``--steps T``, ``--out DIR``.

    Returns
    -------
    int
    """
    import proofs_checks

    p = argparse.ArgumentParser(prog="bench_falsify")
    p.add_argument("--steps", type=int, default=30)
    p.add_argument("--out", default="build/bench")
    a = p.parse_args(argv)
    rows = []
    head = f"{'case':38s} {'objective':14s} {'worst':>12s} {'MC best':>12s} {'violation':>9s} {'seconds':>8s}"
    print(head)
    print("-" * len(head))
    for label, objective, kwargs, expected in CASES:
        r = proofs_checks.falsify(objective, steps=a.steps, **kwargs)
        rows.append(dict(case=label, objective=objective, worst=r.worst, mc_best=r.mc_best, t=r.t,
                         violation=r.violation, expected=expected, margin=r.margin, seconds=r.seconds))
        print(f"{label:38s} {objective:14s} {r.worst:12.4g} {r.mc_best:12.4g} {str(r.violation):>9s} "
              f"{r.seconds:8.2f}", flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "falsify.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (out / "falsify.json").write_text(json.dumps(dict(steps=a.steps, rows=rows), indent=2))
    print(f"wrote {out / 'falsify.csv'} and {out / 'falsify.json'}")
    bad = [r for r in rows if r["violation"] != r["expected"]]
    for r in bad:
        print(f"  not as expected: {r['case']} {r['objective']}: violation {r['violation']}")
    return 0 if not bad else 1
