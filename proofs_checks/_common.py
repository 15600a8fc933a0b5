"""Shared helpers for the claim modules: gain facts, variant names, witness candidates."""

from __future__ import annotations

from symadapt import AdaptiveLaw


def result_fields(claim_id: str, *, variant: str, d: int | None, expected) -> dict:
    """The identifying fields of a Result: the claim's equations and statement come from the
    registry (one source for the report, the CLI and docs/equations.md)."""
    from .registry import BY_ID

    claim = BY_ID[claim_id]
    return dict(claim=claim_id, equations=",".join(claim.equations), statement=claim.statement,
                variant=variant, d=d, expected=expected)


def smt_unknown(base: dict, t0: float):
    """The Result when z3 neither proves nor refutes within its timeout (verdict inconclusive)."""
    import time

    from .report import Method, Result, Verdict

    return Result(**base, method=Method.SMT, verdict=Verdict.INCONCLUSIVE, detail="z3 unknown",
                  seconds=time.perf_counter() - t0)


def gain_range(law: AdaptiveLaw) -> tuple[float, float]:
    """(gamma_min, gamma_max) declared by the law's gain policy (25)."""
    g = law.gain
    return float(g.gamma_min), float(g.gamma_max)


def variant_name(law: AdaptiveLaw) -> str:
    return law.variant.value


def candidate_points(law: AdaptiveLaw):
    """Deterministic readable candidate points (estimate, chi, g, y) for counterexamples:
    simple estimates, regressors and bounds, the kind a reader can recompute by hand."""
    d = law.d
    for g in (2.0, 3.0, 0.0, 0.5, 1.0, 5.0):
        for u in (0.0, 0.5, 1.0):
            for y in (1.0, 2.0, 10.0):
                for b in (1.0, -1.0):
                    est = [0.0] * d + [b, 0.0, 0.0]
                    chi = [0.0] * d + [u]
                    yield est, chi, g, y


__all__ = ["candidate_points", "gain_range", "result_fields", "smt_unknown", "variant_name"]
