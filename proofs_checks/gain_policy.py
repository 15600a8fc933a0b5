"""(25) and (12): the gamma_t policy keeps gamma_t in [gamma_min, gamma_max] within (0, 2)
and b_t away from zero.

Both are proved on the law's own Function (the policy's subgraph included, translated to
z3), for every estimate, regressor, g_t >= 0 and y_t:

    gain-25   0 < gamma_min <= gamma_t <= gamma_max < 2
    gain-12   b_{t-1} != 0  ->  |b_t| >= rho |b_{t-1}|  (so b_t != 0; rho = 0 for a policy
              without a ratio guarantee, which then must still give b_t != 0)

What is not guaranteed, a uniform lower bound inf_t |b_t| > 0, is reported from Monte Carlo
runs (:func:`observed_min_b`), never as proved.
"""

from __future__ import annotations

import time

import numpy as np

from symadapt import AdaptiveLaw, SingularityAvoidingGain

from . import _smt
from ._common import gain_range, result_fields, smt_unknown, variant_name
from .report import Expect, Method, Result, Verdict


def _model_point(T, model):
    keys = [str(v) for v in T.est + T.chi + [T.g, T.y]]
    return {k: float(model[k]) for k in keys if k in model}


def check_range(law: AdaptiveLaw, *, expected: Expect = Expect.INFO, timeout_ms: int = _smt.QUERY_TIMEOUT_MS) -> Result:
    import z3

    t0 = time.perf_counter()
    gmin, gmax = gain_range(law)
    base = result_fields("gain-25", variant=variant_name(law), d=law.d, expected=expected)
    T = _smt.law_terms(law, free_gamma=False)
    gam = T.out["gamma"]
    R = _smt.rational
    claim = z3.And(gam >= R(gmin), gam <= R(gmax), gam > 0, gam < 2, T.defined())
    hyps = [T.g >= 0] + T.side
    out = _smt.prove(hyps, claim, timeout_ms=timeout_ms, variables=T.est + T.chi + [T.g, T.y])
    if out.status == "unsat":
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.PROVED,
            detail=f"gamma_t in [{gmin:g}, {gmax:g}] for all inputs",
            seconds=time.perf_counter() - t0,
        )
    if out.status == "sat":
        pt = _model_point(T, out.model)
        res = _smt.casadi_eval(law, [pt[str(v)] for v in T.est], [pt[str(v)] for v in T.chi], pt["g"], pt["y"])
        gnum = float(res["gamma"][0])
        ok_num = (gmin <= gnum <= gmax) and 0 < gnum < 2
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.REFUTED if not ok_num else Verdict.INCONCLUSIVE,
            counterexample=dict(pt, gamma=gnum),
            margin=min(gnum, 2 - gnum, gnum - gmin, gmax - gnum),
            detail=f"gamma_t = {gnum:g} (CasADi re-check)",
            seconds=time.perf_counter() - t0,
        )
    return smt_unknown(base, t0)


def rho_of(law: AdaptiveLaw) -> float:
    """The rho the law's gain policy declares (its ``guarantee``), 0 when it promises none."""
    rho = law.gain.guarantee
    return 0.0 if rho is None else float(rho)


def check_b_ratio(
    law: AdaptiveLaw, *, expected: Expect = Expect.INFO, timeout_ms: int = _smt.QUERY_TIMEOUT_MS
) -> Result:
    import z3

    t0 = time.perf_counter()
    rho = rho_of(law)
    d = law.d
    base = result_fields("gain-12", variant=variant_name(law), d=d, expected=expected)
    T = _smt.law_terms(law, free_gamma=False)
    b0, b1 = T.est[d], T.out["estimate_next"][d]
    ab = lambda x: z3.If(x >= 0, x, -x)  # noqa: E731
    claim = z3.And(ab(b1) >= _smt.rational(rho) * ab(b0), b1 != 0, T.defined())
    hyps = [T.g >= 0, b0 != 0] + T.side
    act = T.out["active"] == 1
    cases = [(T.out["ebar"] > 0, act), (T.out["ebar"] < 0, act), (z3.Not(act),)]
    out = _smt.prove(hyps, claim, cases=cases, timeout_ms=timeout_ms, variables=T.est + T.chi + [T.g, T.y])
    if out.status == "unsat":
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.PROVED,
            detail=f"rho = {rho:g}, 3-case split",
            seconds=time.perf_counter() - t0,
        )
    cex = None
    if out.status == "sat":
        cex = _model_point(T, out.model)
    else:
        cex = _zero_b_witness(law)
    if cex is not None:
        res = _smt.casadi_eval(law, [cex[str(v)] for v in T.est], [cex[str(v)] for v in T.chi], cex["g"], cex["y"])
        bn = float(res["estimate_next"][d])
        bp = cex[str(T.est[d])]
        viol = abs(bn) < rho * abs(bp) or bn == 0.0
        if viol:
            return Result(
                **base,
                method=Method.SMT if out.status == "sat" else Method.WITNESS,
                verdict=Verdict.REFUTED,
                counterexample=dict(cex, b_next=bn),
                margin=abs(bn) - rho * abs(bp),
                detail=f"b_prev={bp:g} -> b_t={bn:g} (CasADi re-check)",
                seconds=time.perf_counter() - t0,
            )
    return Result(
        **base,
        method=Method.SMT,
        verdict=Verdict.INCONCLUSIVE,
        detail=f"z3 {out.status}",
        seconds=time.perf_counter() - t0,
    )


def _zero_b_witness(law: AdaptiveLaw):
    """A step that puts b_t exactly on zero for a fixed gain: b = 1, phi = 0, u = 1, g = 0,
    y chosen so that gamma f0 / (1 + u^2) * u = -1 (f0 = y - b u - D0 with D0 = 0)."""
    d = law.d
    gam = float(law.gain.gamma_min)
    # b_t = 1 + gamma (y - 1) / 2 = 0  <=>  y = 1 - 2 / gamma
    y = 1 - 2 / gam
    names = [f"theta{i + 1}" for i in range(d)] + ["b", "D", "eps"] + [f"phi{i + 1}" for i in range(d)] + ["u"]
    vals = [0.0] * d + [1.0, 0.0, 0.0] + [0.0] * d + [1.0]
    pt = dict(zip(names, vals, strict=True))
    pt.update(g=0.0, y=y)
    return pt


# relative rounding allowance for the observed ratio |b_t|/|b_{t-1}| against rho
RATIO_RTOL = 1e-12


def observed_min_b(
    law: AdaptiveLaw, *, runs: int = 64, steps: int = 300, seed: int = 0, expected: Expect = Expect.INFO
) -> Result:
    """Monte Carlo over Section 5 scenarios with random initial estimates (b_0 of either sign,
    small): min_t |b_t| and min_t |b_t|/|b_{t-1}| observed. A uniform bound is not claimed."""
    import symadapt as sa

    t0 = time.perf_counter()
    base = result_fields("gain-uniform", variant=variant_name(law), d=law.d, expected=expected)
    if law.d != 1:
        return Result(
            **base,
            method=Method.NONE,
            verdict=Verdict.NOT_CHECKABLE,
            detail="runs use the d = 1 plant",
            seconds=time.perf_counter() - t0,
        )
    rng = np.random.default_rng(seed)
    plant = sa.paper_example(seed=0).plant
    scen = [
        sa.paper_scenario(seed=int(s), steps=steps, G=float(G))
        for s, G in zip(rng.integers(0, 2**31, runs), rng.choice([1.0, 2.0], runs), strict=True)
    ]
    init = np.column_stack(
        [
            rng.uniform(-3, 3, runs),
            rng.choice([-1, 1], runs) * rng.uniform(0.05, 2, runs),
            np.zeros(runs),
            np.zeros(runs),
        ]
    )
    res = sa.simulate_batch(plant, law, scen, init)
    b = np.abs(res.estimate[:, :, 1])
    finite = np.isfinite(b)
    bmin = float(np.nanmin(np.where(finite, b, np.nan)))
    ratio = b[:, 1:] / b[:, :-1]
    rmin = float(np.nanmin(np.where(np.isfinite(ratio), ratio, np.nan)))
    div = int(np.sum(res.diverged_at >= 0)) if np.issubdtype(np.asarray(res.diverged_at).dtype, np.number) else 0
    # the ratio expected of a singularity-avoiding law: its own rho, or the default policy's
    # rho for a law without one (a fixed gain must then be caught violating it)
    rho = rho_of(law) if law.gain.guarantee is not None else SingularityAvoidingGain().rho
    ok = bmin > 0 and rmin >= rho * (1 - RATIO_RTOL)
    return Result(
        **base,
        method=Method.TRAJECTORY,
        verdict=Verdict.HOLDS_NUMERICALLY if ok else Verdict.VIOLATED_NUMERICALLY,
        margin=bmin,
        samples=runs * steps,
        detail=f"{runs} runs x {steps} steps: min|b_t| = {bmin:.3g}, min ratio {rmin:.3g} (rho {rho:g}), "
        f"diverged runs {div}",
        seconds=time.perf_counter() - t0,
    )


def no_uniform_bound(law: AdaptiveLaw, *, steps: int = 40, expected: Expect = Expect.INFO) -> Result:
    """Refute "the policy keeps |b_t| uniformly away from 0" with an explicit input sequence.

    Each step feeds the law's own Function with phi = 0, u = 1, g = 0 and an output y chosen
    so that the nominal gain would put b_t exactly on 0 (c_t = -b_{t-1}/gamma_nom): with
    D0 = eps_{t-1} (g = 0) that is ebar = -sign(b) (D0 + 2|b| / gamma_nom). The policy must then
    move to an edge, |b_t| = rho_sel |b_{t-1}| (or at least rho |b_{t-1}|), and |b_t| decays
    geometrically. The sequence is re-evaluated step by step through CasADi.
    """
    t0 = time.perf_counter()
    d = law.d
    base = result_fields("gain-no-uniform", variant=variant_name(law), d=d, expected=expected)
    f = law.casadi_function()
    gn = float(law.gain.nominal)
    est = np.zeros(d + 3)
    est[d] = 1.0
    chi = np.zeros(d + 1)
    chi[d] = 1.0
    bs = [1.0]
    for _ in range(steps):
        b = est[d]
        D0 = est[d + 2]
        ebar = -np.sign(b) * (D0 + 2 * abs(b) / gn)
        y = b * 1.0 + ebar  # theta^T phi = 0
        res = f(estimate=est, chi=chi, g=0.0, y=y)
        est = np.array(res["estimate_next"]).ravel()
        bs.append(float(est[d]))
    bs = np.abs(np.array(bs))
    ratio = float(np.min(bs[1:] / bs[:-1]))
    decayed = bs[-1] < 1e-6 * bs[0] and bs[-1] > 0
    return Result(
        **base,
        method=Method.WITNESS,
        verdict=Verdict.REFUTED if decayed else Verdict.INCONCLUSIVE,
        margin=float(bs[-1]),
        samples=steps,
        counterexample=dict(b=bs.tolist(), phi=0.0, u=1.0, g=0.0, rule="ebar = -sign(b)(D0 + 2|b|/gamma_nom)"),
        detail=f"|b_{steps}| = {bs[-1]:.3g} after {steps} steps (min ratio {ratio:.4g}); every b_t != 0",
        seconds=time.perf_counter() - t0,
    )
