"""SMT proof time of the Lyapunov decrease (27) against the dimension d.

For d = 1..5 (default) and the corrected law, times the z3 proof of (27a) (first
inequality), (28) and the per-step monotonicity (Lemma a)), each the median of R repeats,
and, in the same run, (27a) without the hand case split (one query), to show what the
split buys. Writes build/bench/proofs.csv and proofs.json.

    python -m benchmarks proofs
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import time
from pathlib import Path

import symadapt as sa

# per-query timeout of the no-split comparison (ms); beyond it the row reports "timeout"
NOSPLIT_TIMEOUT_MS = 10000


def _time(fn, repeats):
    ts, verdicts = [], set()
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = fn()
        ts.append(time.perf_counter() - t0)
        verdicts.add(r)
    return statistics.median(ts), "/".join(sorted(verdicts))


def _nosplit(law, timeout_ms):
    from proofs_checks import _smt, lyapunov

    gmin, gmax = lyapunov.gain_range(law)
    T = _smt.law_terms(law, free_gamma=True, ebar_variable=True)
    o = T.out
    hyps = T.admissible() + T.side + [T.gamma_in >= _smt.rational(gmin), T.gamma_in <= _smt.rational(gmax)]
    claim = lyapunov._claim_term(
        "lyapunov-27a", T, o["estimate_next"], o["gamma"], o["f0"], o["norm2"], gmin, gmax
    )
    out = _smt.prove(hyps, claim, timeout_ms=timeout_ms)
    return {"unsat": "proved"}.get(out.status, out.status if out.status != "unknown" else "timeout")


def main(argv) -> int:
    from proofs_checks import lyapunov, structure

    p = argparse.ArgumentParser(prog="bench_proofs")
    p.add_argument("--max-d", type=int, default=5)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--out", default="build/bench")
    a = p.parse_args(argv)
    rows = []
    print(f"z3 proof time (median of {a.repeats}), corrected law, singularity-avoiding gain")
    head = f"{'d':>2} {'(27a) split':>12} {'(28) split':>11} {'Lemma a)':>9} {'(27a) 1 query':>14}  verdicts"
    print(head)
    print("-" * len(head))
    for d in range(1, a.max_d + 1):
        law = sa.AdaptiveLaw(d)
        t27, v27 = _time(lambda law=law: lyapunov.check("lyapunov-27a", law).verdict.value, a.repeats)
        t28, v28 = _time(lambda law=law: lyapunov.check("lyapunov-28", law).verdict.value, a.repeats)
        tla, vla = _time(lambda law=law: structure.check_monotone(law).verdict.value, a.repeats)
        tns, vns = _time(lambda law=law: _nosplit(law, NOSPLIT_TIMEOUT_MS), 1)
        rows.append(
            dict(
                d=d,
                t27a_split_s=t27,
                t28_split_s=t28,
                t_lemma_a_s=tla,
                t27a_nosplit_s=tns,
                v27a=v27,
                v28=v28,
                v_lemma_a=vla,
                v27a_nosplit=vns,
            )
        )
        print(
            f"{d:>2} {t27:>11.3f}s {t28:>10.3f}s {tla:>8.3f}s {tns:>13.3f}s  "
            f"{v27}, {v28}, {vla}, 1-query: {vns}",
            flush=True,
        )
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "proofs.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (out / "proofs.json").write_text(
        json.dumps(dict(repeats=a.repeats, nosplit_timeout_ms=NOSPLIT_TIMEOUT_MS, rows=rows), indent=2)
    )
    print(f"wrote {out / 'proofs.csv'} and {out / 'proofs.json'}")
    ok = all(r["v27a"] == "proved" and r["v28"] == "proved" for r in rows)
    return 0 if ok else 1
