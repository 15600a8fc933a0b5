"""proofs_checks: prove or refute the paper's claims from the package's own CasADi expressions.

    report = proofs_checks.run_all(d=(1, 2, 3), variants=tuple(symadapt.Variant), quick=False)
    print(report.table()); report.ok

Each claim of the registry (proofs_checks.registry.CLAIMS) is checked with the strongest
method that applies: an SMT proof (z3, on the translated expression graph), a refutation
by a counterexample re-evaluated exactly and through the CasADi Function, a numerical
check on samples/trajectories, or "not checkable here" with the reason. Any law can be
checked (:func:`run_claim`): an AdaptiveLaw of any variant, a baseline, a user's own
:class:`symadapt.EstimatorLaw` subclass.

Modules: :mod:`~proofs_checks.evidence` (the evidence types and the claim record, a leaf),
the claim modules (lyapunov, structure, gain_policy, controller, identity, sector,
trajectories; they receive their claim and import no registry), :mod:`~proofs_checks.registry`
(the claims table, the errata, :func:`run_claim`) and :mod:`~proofs_checks.report`.
"""

from __future__ import annotations

import time
from typing import Callable, Iterable

import symadapt as sa
from symadapt import Variant

from .evidence import Claim, Expect, Method, Result, Verdict
from .registry import BY_ID, CLAIMS, run_claim, sector_result
from .report import Report

__all__ = ["CLAIMS", "Claim", "Expect", "Method", "Report", "Result", "Verdict", "run_all", "run_claim"]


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

    Parameters
    ----------
    d : int or iterable of int
        Dimensions of the per-step (``per_d``) claims.
    variants : Variant or iterable of Variant
        Law variants; a claim runs for the variants its record expects something of.
    quick : bool
        Shorter trajectories and Monte Carlo runs.
    claims : iterable of str, optional
        Only these claim ids.
    progress : callable, optional
        ``progress(result, k, n)``, called after each check.
    extra_bases : bool
        Add the sector check of a linear and a cubic basis (the cubic must be refuted: (C2)).
    timeout_ms : int, optional
        z3 per-query timeout.

    Returns
    -------
    Report

    Raises
    ------
    symadapt.ValidationError
        A bad d or an unknown claim id.
    symadapt.ParameterTypeError
        ``variants`` not Variant members.
    """
    ds = tuple(sa._validate.positive_int("d", k) for k in ((d,) if isinstance(d, int) else d))
    vs = _parse_variants(variants)
    wanted = None if claims is None else set(claims)
    if wanted is not None:
        unknown = sorted(wanted - set(BY_ID))
        if unknown:
            raise sa.ValidationError("claims", f"claim ids among {sorted(BY_ID)}", unknown)
    jobs = [(c, v, k) for c in CLAIMS if wanted is None or c.id in wanted
            for v in vs if v in c.expect
            for k in (ds if c.per_d else (1,))]
    extra = []
    if extra_bases and (wanted is None or "sector-5" in wanted):
        extra = [(sa.Basis.linear(2), Expect.HOLD), (sa.Basis.polynomial(3), Expect.REFUTE)]
    n = len(jobs) + len(extra)
    report = Report()
    t0 = time.perf_counter()
    checks = [lambda c=c, v=v, k=k: run_claim(c, sa.AdaptiveLaw(k, variant=v), quick=quick, timeout_ms=timeout_ms)
              for c, v, k in jobs]
    checks += [lambda b=b, e=e: sector_result(b, e) for b, e in extra]
    for k, check in enumerate(checks, start=1):
        r = check()
        report.results.append(r)
        if progress:
            progress(r, k, n)
    report.seconds = time.perf_counter() - t0
    return report
