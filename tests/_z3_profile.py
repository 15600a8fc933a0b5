"""Run by tests/test_proofs_limits.py in a fresh interpreter: ``python _z3_profile.py [BLOAT]``
prints, as JSON, each PROFILE row's verdict and, for every z3 query it ran, its result and the
resource units z3 spent on it. BLOAT > 0 first makes z3 allocate and keep hundreds of MB (z3's
own nonlinear strategies probe that memory)."""

from __future__ import annotations

import json
import sys

import symadapt as sa
from proofs_checks import _limits, _prover, run_claim

# (claim, d, variant): under z3's own QF_NRA and default solvers (nlsat under wall-clock try_for
# limits) the 9th query of controller-11 on the printed law at d = 2 took 32 million units (8 s
# of one core) idle and came out inconclusive on a loaded machine
PROFILE = (("controller-11", 2, "printed"), ("gain-nearest", 1, "corrected"), ("lyapunov-28", 2, "corrected"))


def bloat_z3(multipliers: int) -> object:
    """About 4 MB per multiplier allocated by z3, kept while the result lives."""
    import z3

    ctx = z3.Context()
    goal, v = z3.Goal(ctx=ctx), z3.BitVec("x", 64, ctx=ctx)
    for i in range(multipliers):
        w = z3.BitVec(f"y{i}", 64, ctx=ctx)
        goal.add(w == v * v + i)
        v = w
    return ctx, z3.Tactic("bit-blast", ctx=ctx)(goal)


def profile() -> list:
    spent = []
    check = _prover._check

    def counting(terms, timeout_ms):
        r, s, tr = check(terms, timeout_ms)
        spent.append((str(r), _limits.used(s)))
        return r, s, tr

    _prover._check = counting
    rows = []
    for claim, d, variant in PROFILE:
        verdict = run_claim(claim, sa.AdaptiveLaw(d, variant=sa.Variant(variant))).verdict.value
        rows.append([claim, d, variant, verdict, spent.copy()])
        spent.clear()
    return rows


if __name__ == "__main__":
    kept = bloat_z3(int(sys.argv[1])) if len(sys.argv) > 1 and int(sys.argv[1]) > 0 else None
    json.dump(profile(), sys.stdout)
