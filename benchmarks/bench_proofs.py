"""SMT proof time of the Lyapunov decrease (27) against the dimension d.

For d = 1..5 (default) and the corrected law with its default singularity-avoiding gain
(policy subgraph included in the formulas), times the z3 proof of (27a) (first inequality
of (27)), (28) and the per-step monotonicity of Lemma a), each the median of R repeats,
with the hand case split (sign(ebar) x dead zone active: 4 queries) and, in the same run,
(27a) as one query without the split, to show what the split buys. Times are z3 queries
plus the translation of the law's Function (no witness search, no numeric cross-check).
For the claims for every d (proofs_checks.dimfree) it times the structural step at each d
(the agreement lemma and the check that the graph is p + kappa w, uncached) and, once, the
scalar theorem of each claim (independent of d). Writes build/bench/proofs.csv and
proofs.json.

    python -m benchmarks proofs [--max-d 5] [--repeats 3]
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
SPLIT_TIMEOUT_MS = 20000


def _time(fn, repeats):
    ts, verdicts = [], set()
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = fn()
        ts.append(time.perf_counter() - t0)
        verdicts.add(r)
    return statistics.median(ts), "/".join(sorted(verdicts))


def _status(out) -> str:
    return {"unsat": "proved", "unknown": "timeout"}.get(out.status, out.status)


def _plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ds = [r["d"] for r in rows]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    for key, label in (
        ("t27a_split_s", "(27a), 4-case split"),
        ("t27a_nosplit_s", "(27a), one query"),
        ("t28_split_s", "(28), 4-case split"),
        ("t_lemma_a_s", "Lemma a), per step"),
        ("t_structure_s", "structure p + kappa w (every d)"),
    ):
        ax.semilogy(ds, [r[key] for r in rows], marker="o", label=label)
    ax.set_xlabel("d (number of basis functions)")
    ax.set_ylabel("z3 time [s]")
    ax.set_xticks(ds)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv) -> int:
    from proofs_checks import _agree, dimfree, lyapunov, structure

    p = argparse.ArgumentParser(prog="bench_proofs")
    p.add_argument("--max-d", type=int, default=5)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--out", default="build/bench")
    a = p.parse_args(argv)
    rows = []
    print(f"z3 proof time (median of {a.repeats}), corrected law, SingularityAvoidingGain() included")
    head = (f"{'d':>2} {'(27a) split':>12} {'(28) split':>11} {'Lemma a)':>9} {'(27a) 1 query':>14} "
            f"{'structure':>10}  verdicts")
    print(head)
    print("-" * len(head))
    for d in range(1, a.max_d + 1):
        law = sa.AdaptiveLaw(d)

        def p27(law=law):
            return _status(lyapunov.prove_smt("lyapunov-27a", law, timeout_ms=SPLIT_TIMEOUT_MS))

        def p28(law=law):
            return _status(lyapunov.prove_smt("lyapunov-28", law, timeout_ms=SPLIT_TIMEOUT_MS))

        def pla(law=law):
            return structure.check_monotone(law).verdict.value

        def pns(law=law):
            return _status(lyapunov.prove_smt("lyapunov-27a", law, timeout_ms=NOSPLIT_TIMEOUT_MS, split=False))

        t27, v27 = _time(p27, a.repeats)
        t28, v28 = _time(p28, a.repeats)
        tla, vla = _time(pla, a.repeats)
        def pst(law=law):
            dimfree._STRUCTURE.clear()
            _agree._CUTS.clear()
            cut = _agree.gamma_cut(law)
            st = dimfree.check_structure(law, dimfree.form_of(law))
            return "proved" if cut.holds and st.status == "unsat" else f"cut {cut.status}, structure {st.status}"

        tns, vns = _time(pns, 1)
        tst, vst = _time(pst, a.repeats)
        rows.append(
            dict(
                d=d,
                t27a_split_s=t27,
                t28_split_s=t28,
                t_lemma_a_s=tla,
                t27a_nosplit_s=tns,
                t_structure_s=tst,
                v27a=v27,
                v28=v28,
                v_lemma_a=vla,
                v27a_nosplit=vns,
                v_structure=vst,
            )
        )
        print(
            f"{d:>2} {t27:>11.3f}s {t28:>10.3f}s {tla:>8.3f}s {tns:>13.3f}s {tst:>9.3f}s  {v27}, {v28}, {vla}, "
            f"1-query: {vns}, structure: {vst}",
            flush=True,
        )
    form, gmin, gmax = dimfree.form_of(sa.AdaptiveLaw(1)), 0.1, 1.9
    scalar = {}
    for kind in dimfree.KINDS:
        def psc(kind=kind):
            dimfree._SCALAR.clear()
            return _status(dimfree.prove_scalar(kind, form, gmin, gmax, timeout_ms=SPLIT_TIMEOUT_MS))

        t, verdict = _time(psc, a.repeats)
        scalar[kind] = dict(seconds=t, verdict=verdict)
        print(f"scalar theorem (every d) {kind}: {t:.3f}s {verdict}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "proofs.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    meta = dict(repeats=a.repeats, nosplit_timeout_ms=NOSPLIT_TIMEOUT_MS, split_timeout_ms=SPLIT_TIMEOUT_MS)
    (out / "proofs.json").write_text(json.dumps(dict(meta, rows=rows, scalar_theorems=scalar), indent=2))
    _plot(rows, out / "proofs.png")
    print(f"wrote {out / 'proofs.csv'}, {out / 'proofs.json'} and {out / 'proofs.png'}")
    ok = all(r["v27a"] == "proved" and r["v28"] == "proved" and r["v_structure"] == "proved" for r in rows)
    ok = ok and all(v["verdict"] == "proved" for v in scalar.values())
    return 0 if ok else 1
