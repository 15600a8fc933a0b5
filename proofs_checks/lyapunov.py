"""(27), (28): the per-step Lyapunov decrease of V_t = ||theta~0 - theta~0(t)||^2 (26).

For every admissible true vector (|y_t - chi_{t-1}^T theta0*| <= eps* + D* g_t, (3), (6),
(7)) the checks ask z3 to refute

    (27a) V_t - V_{t-1} <= -gamma_t (2 - gamma_t) f0^2 / N_t
    (27b) V_t - V_{t-1} <= -gamma_min (2 - gamma_max) f0^2 / N_t
    (28)  V_t <= V_{t-1}

where estimate_next, gamma_t, ebar_t, f0 and the normalization N_t (``norm2``) are the
translated outputs of the law's own CasADi Function. The query is split by hand on the
sign of ebar_t and on whether the dead zone is active. For the printed normalization and
the printed dead-zone sign a counterexample is searched with the worst-case witness
truth (theta0* = theta0(t-1), D* = D_{t-1}, eps* = eps_{t-1} + |ebar_t| - D0(t), for which
w_t^T (theta~0 - theta~0(t-1)) = |ebar_t| - D0(t)) and confirmed exactly and through the
CasADi Function. :func:`check_exact_condition` proves when (27a)/(28) hold for a given
normalization: iff ||w_t||^2 <= N_t, resp. gamma_t ||w_t||^2 <= 2 N_t.
"""

from __future__ import annotations

import time
from fractions import Fraction

import numpy as np

from symadapt import AdaptiveLaw

from . import _smt
from ._common import candidate_points, gain_range, result_fields, variant_name
from .report import Expect, Method, Result, Verdict

EQUATIONS = {"lyapunov-27a": "(27)", "lyapunov-27b": "(27),(25)", "lyapunov-28": "(28)"}
STATEMENTS = {
    "lyapunov-27a": "V_t - V_{t-1} <= -gamma_t(2-gamma_t) f0^2/N_t for every admissible true vector",
    "lyapunov-27b": "V_t - V_{t-1} <= -gamma_min(2-gamma_max) f0^2/N_t with gamma_min(2-gamma_max) > 0, "
    "for every "
    "admissible true vector",
    "lyapunov-28": "V_t <= V_{t-1} for every admissible true vector",
}
# Numerical tolerance of the CasADi re-check of a counterexample: the violation must exceed
# this (relative to max(1, |V|)) in double precision, well above rounding (~1e-15).
RECHECK_TOL = 1e-9


def _claim_term(kind: str, T: _smt.LawTerms, p_next, gamma, f0, n2, gmin, gmax):
    dV = T.V(p_next) - T.V(T.est)
    if kind == "lyapunov-27a":
        return dV <= -gamma * (2 - gamma) * f0 * f0 / n2
    if kind == "lyapunov-27b":
        return dV <= -_smt.rational(gmin) * (2 - _smt.rational(gmax)) * f0 * f0 / n2
    return dV <= 0


def _claim_numeric(kind, true, est, est_next, gamma, f0, n2, gmin, gmax) -> float:
    """Margin rhs - lhs of the claim in double precision (negative = violated)."""
    V0 = float(np.sum((true - est) ** 2))
    V1 = float(np.sum((true - est_next) ** 2))
    dV = V1 - V0
    if kind == "lyapunov-27a":
        rhs = -gamma * (2 - gamma) * f0**2 / n2
    elif kind == "lyapunov-27b":
        rhs = -gmin * (2 - gmax) * f0**2 / n2
    else:
        rhs = 0.0
    return (rhs - dV) / max(1.0, abs(V0))


def check(
    kind: str, law: AdaptiveLaw, *, expected: Expect = Expect.INFO, timeout_ms: int = _smt.QUERY_TIMEOUT_MS
) -> Result:
    """Prove or refute (27a), (27b) or (28) (``kind``) for ``law`` (its own expressions)."""
    t0 = time.perf_counter()
    gmin, gmax = gain_range(law)
    # the law's own Function, gain policy subgraph included (no abstraction of gamma_t)
    how = f"{type(law.gain).__name__} subgraph included"
    base = result_fields(kind, variant=variant_name(law), d=law.d, expected=expected)
    if kind == "lyapunov-27b" and not gmin * (2 - gmax) > 0:
        # (27b) is only a decrease when gamma_min (2 - gamma_max) > 0, as (25) demands
        cex = find_counterexample("lyapunov-28", law)
        return Result(
            **base,
            method=Method.WITNESS,
            verdict=Verdict.REFUTED,
            margin=gmin * (2 - gmax),
            counterexample=cex,
            detail=f"gamma_min(2-gamma_max) = {gmin * (2 - gmax):g} <= 0"
            + (f"; V increases: {_describe(cex)}" if cex else ""),
            seconds=time.perf_counter() - t0,
        )
    # cheap first: readable witness points (a refutation needs no proof attempt)
    cex = find_counterexample(kind, law)
    if cex is not None:
        return Result(
            **base,
            method=Method.WITNESS,
            verdict=Verdict.REFUTED,
            margin=cex["margin"],
            counterexample=cex,
            detail=_describe(cex),
            seconds=time.perf_counter() - t0,
        )
    # (27b) is proved as (27a) plus gamma_t in [gamma_min, gamma_max] plus a scalar lemma
    # (lemma chaining, each step by z3):
    # gamma in [gamma_min, gamma_max], q >= 0, dV <= -gamma(2-gamma) q  =>  dV <= -gamma_min(2-gamma_max) q
    out = prove_smt("lyapunov-27a" if kind == "lyapunov-27b" else kind, law, timeout_ms=timeout_ms, split=None)
    how = ("one query" if len(out.cases) == 1 else "4-case split (sign(ebar), dead zone)") + ", " + how
    if out.status == "unsat" and kind == "lyapunov-27b":
        from .gain_policy import check_range

        rng = check_range(law, timeout_ms=timeout_ms)
        lem = _scalar_lemma(gmin, gmax, timeout_ms)
        if lem.status != "unsat" or rng.verdict is not Verdict.PROVED:
            lem.status = "unknown" if lem.status == "unsat" else lem.status
        if lem.status == "unsat":
            return _proved(kind, law, base, f"(27a) + gamma_t range (gain-25) + scalar lemma; {how}", t0)
        out = lem
    elif out.status == "unsat":
        return _proved(kind, law, base, how, t0)
    return Result(
        **base,
        method=Method.SMT,
        verdict=Verdict.INCONCLUSIVE,
        detail=f"z3 {out.status} ({how}); no counterexample among witness points",
        seconds=time.perf_counter() - t0,
    )


# first attempt of the automatic mode: one query with this timeout, then the case split
ONE_QUERY_TIMEOUT_MS = 3000


def prove_smt(kind: str, law: AdaptiveLaw, *, timeout_ms: int = _smt.QUERY_TIMEOUT_MS, split: bool | None = True):
    """The z3 query of (27a) or (28) on the law's whole Function (gain policy included):
    hypotheses = admissible truth, cases = sign(ebar_t) x dead zone active (4 queries), or
    one query with ``split=False``; ``split=None`` tries the one query first (measured
    faster with the ebar change of variables, benchmarks/bench_proofs.py) and falls back to
    the split. Returns the :class:`_smt.Outcome` (``cases`` tells which was used)."""
    import z3

    gmin, gmax = gain_range(law)
    T = _smt.law_terms(law, free_gamma=False, ebar_variable=True)
    o = T.out
    hyps = T.admissible() + T.side
    claim = _claim_term(kind, T, o["estimate_next"], o["gamma"], o["f0"], o["norm2"], gmin, gmax)
    act = o["active"] == 1
    cases = [(o["ebar"] > 0, act), (o["ebar"] < 0, act), (o["ebar"] == 0, act), (z3.Not(act),)]
    # N_t > 0 is part of what is proved: the divisor of (20) never vanishes
    claim = z3.And(claim, o["norm2"] > 0, T.defined())
    if split is None:
        one = _smt.prove(hyps, claim, timeout_ms=min(timeout_ms, ONE_QUERY_TIMEOUT_MS))
        if one.status == "unsat":
            return one
        return _smt.prove(hyps, claim, cases=cases, timeout_ms=timeout_ms)
    return _smt.prove(hyps, claim, cases=cases if split else ((),), timeout_ms=timeout_ms)


def _proved(kind, law, base, how, t0) -> Result:
    """A PROVED result, with the numeric cross-check's worst margin (must not contradict)."""
    worst, n = cross_check(kind, law)
    if worst < -CROSS_TOL:
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.INCONCLUSIVE,
            margin=worst,
            samples=n,
            detail=f"z3 says proved but the numeric cross-check violates it: {worst:.3g}",
            seconds=time.perf_counter() - t0,
        )
    return Result(
        **base,
        method=Method.SMT,
        verdict=Verdict.PROVED,
        margin=worst,
        samples=n,
        detail=how + "; numeric cross-check (samples + Nelder-Mead) agrees",
        seconds=time.perf_counter() - t0,
    )


def _scalar_lemma(gmin: float, gmax: float, timeout_ms: int):
    import z3

    gam, q, dV = z3.Reals("gamma q dV")
    R = _smt.rational
    hyps = [gam >= R(gmin), gam <= R(gmax), q >= 0, dV <= -gam * (2 - gam) * q]
    return _smt.prove(hyps, dV <= -R(gmin) * (2 - R(gmax)) * q, timeout_ms=timeout_ms)


def _describe(cex) -> str:
    return f"g={cex['g']:g}, gamma={cex['gamma']:g}, ebar={cex['ebar']:g}, f0={cex['f0']:g}, dV={cex['dV']:.4g}"


def witness_truth(law: AdaptiveLaw, est, ebar: float, D0: float) -> np.ndarray:
    """The worst-case admissible true vector for a step with |ebar| > D0: theta0* = theta0,
    D* = D, eps* = eps + |ebar| - D0 (then y = chi^T theta0* + ebar, |ebar| = eps* + D* g)."""
    d = law.d
    true = np.array(est, float).copy()
    true[d + 2] = est[d + 2] + abs(ebar) - D0
    return true


def find_counterexample(kind: str, law: AdaptiveLaw) -> dict | None:
    """A concrete violation of ``kind`` for ``law`` at its own gamma_t, or None.

    Tries readable candidate points with the witness truth, each confirmed (i) exactly with
    the z3 translation of the law's Function evaluated in rationals and (ii) in double
    precision through the CasADi Function.
    """
    gmin, gmax = gain_range(law)
    f = law.casadi_function()
    T = None
    for est, chi, g, y in candidate_points(law):
        res = f(estimate=np.array(est), chi=np.array(chi), g=g, y=y)
        ebar, D0, f0 = float(res["ebar"]), float(res["D0"]), float(res["f0"])
        if abs(ebar) <= D0 or f0 == 0:
            continue
        true = witness_truth(law, np.array(est), ebar, D0)
        if true[law.d + 1] < 0 or true[law.d + 2] < 0:
            continue
        est_next = np.array(res["estimate_next"]).ravel()
        gamma, n2 = float(res["gamma"]), float(res["norm2"])
        margin = _claim_numeric(kind, true, np.array(est), est_next, gamma, f0, n2, gmin, gmax)
        if margin >= -RECHECK_TOL:
            continue
        # exact confirmation through the translated graph (rationals, no rounding)
        if T is None:
            T = _smt.law_terms(law, free_gamma=False)
        asg = {}
        for sym, val in zip(
            T.est + T.chi + [T.g, T.y] + T.true, list(est) + list(chi) + [g, y] + list(true), strict=True
        ):
            asg[sym] = val
        o = T.out
        claim = _claim_term(kind, T, o["estimate_next"], o["gamma"], o["f0"], o["norm2"], gmin, gmax)
        adm = all(_smt.exact(h, asg) == 1 for h in T.admissible())
        if not adm or _smt.exact(claim, asg) != 0:
            continue
        V0 = float(np.sum((true - est) ** 2))
        V1 = float(np.sum((true - est_next) ** 2))
        return dict(
            estimate=list(est),
            chi=list(chi),
            g=g,
            y=y,
            true=[float(x) for x in true],
            gamma=gamma,
            ebar=ebar,
            D0=D0,
            f0=f0,
            norm2=n2,
            V_prev=V0,
            V_next=V1,
            dV=V1 - V0,
            margin=margin,
            confirmed="exact (z3 rationals) and CasADi double",
        )
    return None


def check_exact_condition(
    law: AdaptiveLaw, *, expected: Expect = Expect.INFO, timeout_ms: int = _smt.QUERY_TIMEOUT_MS
) -> Result:
    """For a law with the corrected dead-zone sign and any normalization N_t: with
    s = sign(ebar_t) and ||w_t||^2 = s^2 ||chi||^2 + g^2 + 1 (17), for an active step

        (27a) holds for every admissible truth  <=>  ||w_t||^2 <= N_t
        (28)  holds for every admissible truth  <=>  gamma_t ||w_t||^2 <= 2 N_t

    '=>' by the witness truth (both sides proved by z3 over all estimates, regressors,
    g_t, y_t and gamma). For the printed N_t = 1 + ||chi||^2 + g_t the first condition is
    g_t <= 1 and the second gamma (1 + ||chi||^2 + g^2) <= 2 (1 + ||chi||^2 + g)."""
    import z3

    t0 = time.perf_counter()
    base = result_fields("lyapunov-exact", variant=variant_name(law), d=law.d, expected=expected)
    if law.variant.printed_dead_zone:
        return Result(
            **base,
            method=Method.NONE,
            verdict=Verdict.NOT_CHECKABLE,
            detail="stated for the corrected dead-zone sign only",
            seconds=time.perf_counter() - t0,
        )
    T = _smt.law_terms(law, free_gamma=True, ebar_variable=True)
    o = T.out
    gam, f0, n2, ebar = o["gamma"], o["f0"], o["norm2"], o["ebar"]
    chi2 = sum(c * c for c in T.chi)
    dV = T.V(o["estimate_next"]) - T.V(T.est)
    c27 = dV <= -gam * (2 - gam) * f0 * f0 / n2
    c28 = dV <= 0
    hyps = T.admissible() + [
        T.gamma_in > 0,
        T.gamma_in < 2,
        o["active"] == 1,
        T.est[law.d + 1] >= 0,
        T.est[law.d + 2] >= 0,
    ]
    # witness truth: theta0* = theta0, D* = D, eps* = eps + f0 (f0 = |ebar| - D0 here)
    wit = [a == b for a, b in zip(T.true[: law.d + 2], T.est[: law.d + 2], strict=True)]
    wit.append(T.true[law.d + 2] == T.est[law.d + 2] + f0)
    log = []
    # ebar != 0 (s^2 = 1, ||w||^2 = ||chi||^2 + g^2 + 1); ebar = 0 cannot be active when
    # D, eps, g >= 0 (then D0 >= 0 = |ebar| gives f0 = 0): proved as the third query.
    w2 = chi2 + T.g * T.g + 1
    queries = [
        ("27a if", hyps + [w2 <= n2], c27),
        ("28 if", hyps + [gam * w2 <= 2 * n2], c28),
        ("27a only if", hyps + wit + [w2 > n2], z3.Not(c27)),
        ("28 only if", hyps + wit + [gam * w2 > 2 * n2], z3.Not(c28)),
    ]
    for name, h, c in queries:
        for case in ((ebar > 0,), (ebar < 0,)):
            r = _smt.prove(h, c, cases=(case,), timeout_ms=timeout_ms)
            log.append(f"{name} {r.status} {r.seconds:.2f}s")
            if r.status != "unsat":
                return Result(
                    **base,
                    method=Method.SMT,
                    verdict=Verdict.INCONCLUSIVE,
                    detail="; ".join(log),
                    seconds=time.perf_counter() - t0,
                )
    r = _smt.prove(hyps, z3.BoolVal(False), cases=((ebar == 0,),), timeout_ms=timeout_ms)
    if r.status != "unsat":
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.INCONCLUSIVE,
            detail="could not exclude an active step with ebar = 0",
            seconds=time.perf_counter() - t0,
        )
    note = (
        "N_t = ||w||^2 when ebar != 0: (27a) always"
        if not law.variant.printed_normalization
        else "printed N_t: (27a) iff g_t <= 1"
    )
    return Result(
        **base,
        method=Method.SMT,
        verdict=Verdict.PROVED,
        detail=note + "; 4 implications x 2 cases + ebar = 0 excluded",
        seconds=time.perf_counter() - t0,
    )


def _frac(x):
    return Fraction(x)


# Numeric cross-check of a proof: random admissible steps plus an adversarial local search.
# A margin below -CROSS_TOL (relative) would contradict the proof (e.g. a translator bug)
# and turns the verdict to INCONCLUSIVE.
CROSS_SAMPLES = 2000
CROSS_TOL = 1e-9


def _margins(kind, law, est, chi, g, true, nfrac, gmin, gmax):
    """Vectorized margins (rhs - lhs)/max(1, V) of ``kind`` at B random steps."""
    d = law.d
    B = est.shape[0]
    bound = true[:, d + 2] + true[:, d + 1] * g
    y = np.sum(chi * true[:, : d + 1], axis=1) + nfrac * bound
    F = law.casadi_function().map(B)
    res = F(est.T, chi.T, g[None, :], y[None, :])
    est_next = np.array(res[0]).T
    gam, f0, n2 = (np.array(res[k]).ravel() for k in (1, 3, 6))
    V0 = np.sum((true - est) ** 2, axis=1)
    dV = np.sum((true - est_next) ** 2, axis=1) - V0
    if kind == "lyapunov-27a":
        rhs = -gam * (2 - gam) * f0**2 / n2
    elif kind == "lyapunov-27b":
        rhs = -gmin * (2 - gmax) * f0**2 / n2
    else:
        rhs = np.zeros(B)
    return (rhs - dV) / np.maximum(1.0, V0)


def cross_check(kind: str, law: AdaptiveLaw, *, n: int = CROSS_SAMPLES, seed: int = 0) -> tuple[float, int]:
    """Worst margin of ``kind`` over n random admissible steps (g in [0, 3], a third of
    them with the disturbance at its bound) and a Nelder-Mead search from the worst one."""
    from scipy.optimize import minimize

    gmin, gmax = gain_range(law)
    d = law.d
    rng = np.random.default_rng(seed)
    est = rng.normal(size=(n, d + 3))
    est[:, d + 1 :] = np.abs(est[:, d + 1 :])
    chi = rng.normal(scale=2.0, size=(n, d + 1))
    g = rng.uniform(0, 3, n)
    true = rng.normal(size=(n, d + 3))
    true[:, d + 1 :] = np.abs(true[:, d + 1 :])
    nfrac = np.where(rng.random(n) < 1 / 3, rng.choice([-1.0, 1.0], n), rng.uniform(-1, 1, n))
    m = _margins(kind, law, est, chi, g, true, nfrac, gmin, gmax)
    k = int(np.argmin(m))
    worst = float(m[k])
    z0 = np.concatenate([est[k], chi[k], [g[k]], true[k], [np.arctanh(np.clip(nfrac[k], -0.999, 0.999))]])

    def unpack(z):
        e = z[: d + 3].copy()
        e[d + 1 :] = np.abs(e[d + 1 :])
        c = z[d + 3 : 2 * d + 4]
        gg = abs(z[2 * d + 4])
        t = z[2 * d + 5 : 3 * d + 8].copy()
        t[d + 1 :] = np.abs(t[d + 1 :])
        return e[None], c[None], np.array([gg]), t[None], np.array([np.tanh(z[-1])])

    def obj(z):
        return float(_margins(kind, law, *unpack(z), gmin, gmax)[0])

    r = minimize(obj, z0, method="Nelder-Mead", options=dict(maxiter=400, xatol=1e-10, fatol=1e-14))
    return min(worst, float(r.fun)), n + int(r.nfev)
