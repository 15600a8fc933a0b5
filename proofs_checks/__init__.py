"""proofs_checks: prove or refute the paper's claims from the package's own CasADi expressions.

    report = proofs_checks.run_all(d=(1, 2, 3), variants=tuple(symadapt.Variant), quick=False)
    print(report.table()); report.ok

Each claim of the registry (proofs_checks.registry.CLAIMS) is checked with the strongest
method that applies: an SMT proof (z3, on the translated expression graph), a refutation
by a counterexample re-evaluated exactly and through the CasADi Function, a numerical
check on samples/trajectories, or "not checkable here" with the reason.
"""

from __future__ import annotations

import time
from typing import Callable, Iterable

import symadapt as sa
from symadapt import Variant

from .registry import BY_ID, CLAIMS, Claim
from .report import Expect, Method, Report, Result, Verdict

__all__ = ["CLAIMS", "Claim", "Expect", "Method", "Report", "Result", "Verdict", "run_all", "run_claim"]

# Trajectory settings (runs x steps of the d = 1 Section 5 plant, G alternating 1 and 3)
TRAJ_RUNS, TRAJ_STEPS = 32, 1000
QUICK_RUNS, QUICK_STEPS = 8, 300
MC_RUNS, MC_STEPS = 256, 400


def _law(variant: Variant, d: int) -> sa.AdaptiveLaw:
    return sa.AdaptiveLaw(d, variant=variant)


def run_claim(
    claim: Claim | str,
    law: sa.AdaptiveLaw,
    *,
    quick: bool = False,
    expected: Expect | None = None,
    timeout_ms: int | None = None,
) -> Result:
    """Check one claim for one law (any law, including deliberately broken ones)."""
    from . import _smt, gain_policy, lyapunov, structure, trajectories

    if isinstance(claim, str):
        if claim not in BY_ID:
            raise sa.ValidationError("claim", f"one of {sorted(BY_ID)}", claim)
        claim = BY_ID[claim]
    exp = claim.expected(law.variant) if expected is None else expected
    tmo = timeout_ms or _smt.QUERY_TIMEOUT_MS
    cid = claim.id
    if cid.startswith("lyapunov-27") or cid == "lyapunov-28":
        return lyapunov.check(cid, law, expected=exp, timeout_ms=tmo)
    if cid == "lyapunov-identity":
        from .identity import check_identity

        return check_identity(law, expected=exp)
    if cid == "lyapunov-exact":
        return lyapunov.check_exact_condition(law, expected=exp, timeout_ms=tmo)
    if cid == "projection-20":
        return structure.check_projection(law, expected=exp, timeout_ms=tmo)
    if cid == "lemma-a-step":
        return structure.check_monotone(law, expected=exp, timeout_ms=tmo)
    if cid == "ultimate-step":
        return structure.check_ultimate_step(law, expected=exp, timeout_ms=tmo)
    if cid == "gain-25":
        return gain_policy.check_range(law, expected=exp, timeout_ms=tmo)
    if cid == "gain-12":
        return gain_policy.check_b_ratio(law, expected=exp, timeout_ms=tmo)
    if cid == "gain-no-uniform":
        return gain_policy.no_uniform_bound(law, expected=exp)
    if cid == "gain-uniform":
        runs, steps = (32, 200) if quick else (MC_RUNS, MC_STEPS)
        return gain_policy.observed_min_b(law, runs=runs, steps=steps, expected=exp)
    ex = sa.paper_example(seed=0)
    if cid == "compat-14":
        s = ex.scenario
        return structure.check_compat_bounds(
            ex.plant,
            eps_bound=s.eps_bound,
            D_bound=s.D_bound,
            eps=s.eps_bound,
            D=s.D_bound,
            expected=exp,
            label="section 5 plant",
            timeout_ms=tmo,
        )
    if cid == "bound-10":
        s = ex.scenario
        return structure.check_bound10(
            ex.plant,
            law if law.d == ex.plant.d else ex.law,
            eps=s.eps_bound,
            D=s.D_bound,
            expected=exp,
            timeout_ms=tmo,
        )
    if cid == "sector-5":
        from .sector import sector_constants

        return sector_constants(ex.plant.basis, expected=exp).evidence
    fns: dict[str, Callable] = {
        "lemma-a": trajectories.check_lemma_a,
        "lemma-b": trajectories.check_lemma_b,
        "traj-28": trajectories.check_V_traj,
        "ktl-30": trajectories.check_ratio,
        "ktl-34": trajectories.check_linear_bound,
        "ultimate-31": trajectories.check_ultimate,
    }
    if cid in fns:
        t0 = time.perf_counter()
        runs, steps = (QUICK_RUNS, QUICK_STEPS) if quick else (TRAJ_RUNS, TRAJ_STEPS)
        R = trajectories.simulate_runs(law, runs=runs, steps=steps)
        r = fns[cid](R, expected=exp)
        from dataclasses import replace

        return replace(r, seconds=time.perf_counter() - t0)
    raise sa.ValidationError("claim", "a registered claim", cid)  # pragma: no cover


def _parse_variants(variants) -> tuple[Variant, ...]:
    if isinstance(variants, Variant):
        return (variants,)
    out = tuple(variants)
    for v in out:
        if not isinstance(v, Variant):
            raise sa.ParameterTypeError("variants", "symadapt.Variant members", v)
    return out


def run_all(
    *,
    d: Iterable[int] = (1, 2, 3),
    variants: Iterable[Variant] = tuple(Variant),
    quick: bool = False,
    claims: Iterable[str] | None = None,
    progress: Callable[[Result, int, int], None] | None = None,
    extra_bases: bool = True,
    timeout_ms: int | None = None,
) -> Report:
    """Check every registered claim for each variant (and each d for per-step claims).

    ``quick`` shortens trajectories and Monte Carlo runs. ``progress(result, k, n)`` is
    called after each check. ``extra_bases`` adds the sector check of a linear and a cubic
    basis (the cubic must be refuted: (C2)). Returns a :class:`Report`.
    """
    ds = tuple(sa._validate.positive_int("d", k) for k in ((d,) if isinstance(d, int) else d))
    vs = _parse_variants(variants)
    wanted = None if claims is None else set(claims)
    if wanted is not None:
        unknown = sorted(wanted - set(BY_ID))
        if unknown:
            raise sa.ValidationError("claims", f"claim ids among {sorted(BY_ID)}", unknown)
    jobs = []
    for c in CLAIMS:
        if wanted is not None and c.id not in wanted:
            continue
        for v in vs:
            if v not in c.expect:
                continue
            for k in ds if c.per_d else (1,):
                jobs.append((c, v, k))
    extra = []
    if extra_bases and (wanted is None or "sector-5" in wanted):
        extra = [(sa.Basis.linear(2), Expect.HOLD), (sa.Basis.polynomial(3), Expect.REFUTE)]
    n = len(jobs) + len(extra)
    report = Report()
    t0 = time.perf_counter()
    k = 0
    for c, v, dd in jobs:
        r = run_claim(c, _law(v, dd), quick=quick, timeout_ms=timeout_ms)
        report.results.append(r)
        k += 1
        if progress:
            progress(r, k, n)
    from .sector import sector_constants

    for basis, exp in extra:
        r = sector_constants(basis, expected=exp).evidence
        report.results.append(r)
        k += 1
        if progress:
            progress(r, k, n)
    report.seconds = time.perf_counter() - t0
    return report
