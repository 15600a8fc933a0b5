"""Per-step structural claims, proved on the translated law and plant expressions:

compat-14     (14)       the true extended vector satisfies (14) whenever (6), (7) hold
                         (from Plant.output_expression translated to z3)
bound-10      (9),(10)   with known theta, b the control (9) gives |e_t| <= eps + D g_t
                         (controller.control_expression at the true parameters)
projection-20 (20)       theta~0(t) = theta~0(t-1) + gamma_t (P_t - theta~0(t-1)), P_t the
                         orthogonal projection of theta~0(t-1) onto the half-space of (14) at
                         time t selected by sign(ebar_t): {q : w_t^T q >= sign(ebar_t) y_t}
lemma-a-step  Lemma a)   D_t >= D_{t-1}, eps_t >= eps_{t-1} (every step, any inputs)
ultimate-step (31),(15)  |ebar_t| - eps' - D' g_t <= f0 for every eps' >= eps_{t-1},
                         D' >= D_{t-1}: the step that turns (35) into (31)
"""

from __future__ import annotations

import time

import casadi as cs
import numpy as np

import symadapt as sa
from symadapt.controller import control_expression
from symadapt.symbolic import to_z3

from . import _smt
from ._common import gain_range, result_fields, smt_unknown, variant_name
from .report import Expect, Method, Result, Verdict


def _abs(z3, x):
    return z3.If(x >= 0, x, -x)


def _plant_terms(plant: sa.Plant):
    """z3 terms of y = f(x) + b u + v + Delta (the plant's own expression) and phi(x)."""
    import z3

    N = plant.N
    x, u, v, Dl = cs.SX.sym("x", N), cs.SX.sym("u"), cs.SX.sym("v"), cs.SX.sym("Delta")
    y = plant.output_expression(x, u, v, Dl)
    phi = cs.substitute(plant.basis.expr, plant.basis.x, x)
    f = cs.Function("plant_output", [x, u, v, Dl], [y, phi], ["x", "u", "v", "Delta"], ["y", "phi"])
    X = [z3.Real(f"x{i + 1}") for i in range(N)]
    U, V, DL = z3.Reals("u v Delta")
    tr = to_z3(f, {"x": X, "u": [U], "v": [V], "Delta": [DL]})
    return X, U, V, DL, tr


def check_compat_bounds(
    plant: sa.Plant,
    *,
    eps_bound: float,
    D_bound: float,
    eps: float,
    D: float,
    expected=Expect.INFO,
    label="plant",
    timeout_ms: int = _smt.QUERY_TIMEOUT_MS,
) -> Result:
    """(14) for all x, u, g >= 0 and admissible v, Delta: the disturbance bounds (eps_bound, D_bound) of (6),
    (7) separate from the (eps, D) placed in the vector: a too-small vector is refuted."""
    import z3

    t0 = time.perf_counter()
    base = result_fields("compat-14", variant=label, d=plant.d, expected=expected)
    X, U, V, DL, tr = _plant_terms(plant)
    y, phi = tr.outputs["y"][0], tr.outputs["phi"]
    g, delta = z3.Reals("g delta")
    th = [_smt.rational(t) for t in plant.theta]
    resid = y - sum(a * p for a, p in zip(th, phi, strict=True)) - _smt.rational(plant.b) * U
    hyps = [
        g >= 0,
        delta >= 0,
        delta <= _smt.rational(D_bound),
        _abs(z3, V) <= _smt.rational(eps_bound),
        _abs(z3, DL) <= delta * g,
    ] + tr.side_conditions
    claim = _abs(z3, resid) <= _smt.rational(eps) + _smt.rational(D) * g
    out = _smt.prove(hyps, claim, timeout_ms=timeout_ms, variables=X + [U, V, DL, g, delta])
    det = f"vector eps = {eps:g}, D = {D:g}; bounds (6),(7): {eps_bound:g}, {D_bound:g}"
    if out.status == "unsat":
        return Result(**base, method=Method.SMT, verdict=Verdict.PROVED, detail=det, seconds=time.perf_counter() - t0)
    if out.status == "sat":
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.REFUTED,
            counterexample={k: float(v) for k, v in out.model.items()},
            detail=det + "; z3 model",
            seconds=time.perf_counter() - t0,
        )
    return smt_unknown(base, t0)


def check_bound10(
    plant: sa.Plant,
    law: sa.AdaptiveLaw,
    *,
    eps: float,
    D: float,
    expected=Expect.INFO,
    timeout_ms: int = _smt.QUERY_TIMEOUT_MS,
) -> Result:
    """(9)/(10): u from control_expression (11) evaluated at the true [theta, b] is (9);
    then y_t = y* + v_t + Delta_t and |e_t| <= eps + D g_t, for all x, y*, admissible v, Delta."""
    import z3

    t0 = time.perf_counter()
    base = result_fields("bound-10", variant="section 5 plant", d=plant.d, expected=expected)
    N = plant.N
    xs, ystar, v, Dl = cs.SX.sym("x", N), cs.SX.sym("ystar"), cs.SX.sym("v"), cs.SX.sym("Delta")
    est = cs.SX(np.concatenate([plant.parameters, [D, eps]]))
    phi = cs.substitute(plant.basis.expr, plant.basis.x, xs)
    u = control_expression(law, phi, est, ystar)
    y = plant.output_expression(xs, u, v, Dl)
    f = cs.Function("nonadaptive", [xs, ystar, v, Dl], [ystar - y], ["x", "ystar", "v", "Delta"], ["e"])
    X = [z3.Real(f"x{i + 1}") for i in range(N)]
    YS, V, DL, g, delta = z3.Reals("ystar v Delta g delta")
    tr = to_z3(f, {"x": X, "ystar": [YS], "v": [V], "Delta": [DL]})
    e = tr.outputs["e"][0]
    hyps = [
        g >= 0,
        delta >= 0,
        delta <= _smt.rational(D),
        _abs(z3, V) <= _smt.rational(eps),
        _abs(z3, DL) <= delta * g,
    ] + tr.side_conditions
    out = _smt.prove(hyps, _abs(z3, e) <= _smt.rational(eps) + _smt.rational(D) * g, timeout_ms=timeout_ms)
    verdict = {"unsat": Verdict.PROVED, "sat": Verdict.REFUTED}.get(out.status, Verdict.INCONCLUSIVE)
    return Result(
        **base,
        method=Method.SMT,
        verdict=verdict,
        detail=f"eps = {eps:g}, D = {D:g}",
        seconds=time.perf_counter() - t0,
    )


def check_projection(law: sa.AdaptiveLaw, *, expected=Expect.INFO, timeout_ms: int = _smt.QUERY_TIMEOUT_MS) -> Result:
    import z3

    t0 = time.perf_counter()
    d = law.d
    base = result_fields("projection-20", variant=variant_name(law), d=d, expected=expected)
    free = False  # the law's own Function, gain policy subgraph included
    T = _smt.law_terms(law, free_gamma=free)
    o = T.out
    ebar = o["ebar"]
    s = z3.If(ebar > 0, 1, z3.If(ebar < 0, -1, 0))
    w = [c * s for c in T.chi] + [T.g, z3.RealVal(1)]
    p = T.est
    w2 = sum(a * a for a in w)
    viol = s * T.y - sum(a * b for a, b in zip(w, p, strict=True))  # > 0 iff p violates the half-space
    # P = p + max(viol, 0)/||w||^2 w  (projection onto {q: w^T q >= s y})
    P = [pi + z3.If(viol > 0, viol, 0) / w2 * wi for pi, wi in zip(p, w, strict=True)]
    gam = o["gamma"]
    comps = [ni == pi + gam * (Pi - pi) for ni, pi, Pi in zip(o["estimate_next"], p, P, strict=True)]
    # change of variables y = e + chi^T theta0 (so ebar_t is the variable e): the same
    # formulas, easier for the nonlinear solver
    e_var = z3.Real("ebar_var")
    sub = (T.y, e_var + sum(c * q for c, q in zip(T.chi, p[: d + 1], strict=True)))
    comps = [z3.substitute(c, sub) for c in comps]
    ebar = z3.substitute(ebar, sub)
    o = dict(o, active=z3.substitute(o["active"], sub))
    hyps = [T.g >= 0, p[d + 1] >= 0, p[d + 2] >= 0] + T.side
    if free:
        gmin, gmax = gain_range(law)
        hyps += [T.gamma_in >= _smt.rational(gmin), T.gamma_in <= _smt.rational(gmax)]
    act = o["active"] == 1
    cases = [(ebar > 0, act), (ebar < 0, act), (ebar == 0,), (z3.Not(act),)]
    # one query per component and case (the negated conjunction is a disjunction; split it)
    out = None
    for claim in comps:
        out = _smt.prove(
            hyps,
            claim,
            cases=cases,
            timeout_ms=timeout_ms,
            variables=T.est + T.chi + [T.g, e_var] + ([T.gamma_in] if free else []),
        )
        if out.status != "unsat":
            break
    if out.status == "unsat":
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.PROVED,
            detail="per component, 4-case split (sign(ebar), dead zone)",
            seconds=time.perf_counter() - t0,
        )
    if out.status == "sat":
        m = {k: float(v) for k, v in out.model.items()}
        est = np.array([m[str(v)] for v in T.est])
        chi = np.array([m[str(v)] for v in T.chi])
        y = m["ebar_var"] + float(chi @ est[: d + 1])
        gam_num = m.get("gamma")
        dev = _projection_deviation(law, est, chi, m["g"], y, gam_num)
        m["y"] = y
        verdict = Verdict.REFUTED if dev > 1e-9 else Verdict.INCONCLUSIVE
        return Result(
            **base,
            method=Method.SMT,
            verdict=verdict,
            counterexample=m,
            margin=-dev,
            detail=f"g={m['g']:g}: update differs from the gamma-relaxed projection by {dev:.3g} (CasADi re-check)",
            seconds=time.perf_counter() - t0,
        )
    return smt_unknown(base, t0)


def _projection_deviation(law, est, chi, g, y, gamma=None) -> float:
    """max |estimate_next - (p + gamma (P - p))| in double precision, through the CasADi
    Function (with the free-gamma twin when the model fixed gamma)."""
    if gamma is None:
        res = _smt.casadi_eval(law, est, chi, g, y)
    else:
        f = _smt.law_function(law, free_gamma=True)
        r = f(estimate=est, chi=chi, g=g, y=y, gamma_in=gamma)
        res = {k: np.array(v).ravel() for k, v in r.items()}
    ebar = y - float(chi @ est[: law.d + 1])
    s = np.sign(ebar)
    w = np.concatenate([chi * s, [g, 1.0]])
    viol = s * y - float(w @ est)
    P = est + max(viol, 0.0) / float(w @ w) * w
    gam = float(res["gamma"][0])
    return float(np.max(np.abs(res["estimate_next"] - (est + gam * (P - est)))))


def check_monotone(law: sa.AdaptiveLaw, *, expected=Expect.INFO, timeout_ms: int = _smt.QUERY_TIMEOUT_MS) -> Result:
    import z3

    t0 = time.perf_counter()
    d = law.d
    base = result_fields("lemma-a-step", variant=variant_name(law), d=d, expected=expected)
    T = _smt.law_terms(law, free_gamma=False)
    n = T.out["estimate_next"]
    claim = z3.And(n[d + 1] >= T.est[d + 1], n[d + 2] >= T.est[d + 2], T.defined())
    hyps = [T.g >= 0] + T.side
    act = T.out["active"] == 1
    cases = [(T.out["ebar"] > 0, act), (T.out["ebar"] < 0, act), (T.out["ebar"] == 0, act), (z3.Not(act),)]
    out = _smt.prove(hyps, claim, cases=cases, timeout_ms=timeout_ms, variables=T.est + T.chi + [T.g, T.y])
    if out.status == "unsat":
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.PROVED,
            detail="law's own gamma policy included",
            seconds=time.perf_counter() - t0,
        )
    if out.status == "sat":
        m = {k: float(v) for k, v in out.model.items()}
        est = [m[str(v)] for v in T.est]
        res = _smt.casadi_eval(law, est, [m[str(v)] for v in T.chi], m["g"], m["y"])
        nd = res["estimate_next"]
        dec = min(nd[d + 1] - est[d + 1], nd[d + 2] - est[d + 2])
        return Result(
            **base,
            method=Method.SMT,
            verdict=Verdict.REFUTED if dec < 0 else Verdict.INCONCLUSIVE,
            counterexample=m,
            margin=float(dec),
            detail=f"CasADi re-check: change {dec:.3g}",
            seconds=time.perf_counter() - t0,
        )
    return smt_unknown(base, t0)


def check_ultimate_step(
    law: sa.AdaptiveLaw, *, expected=Expect.INFO, timeout_ms: int = _smt.QUERY_TIMEOUT_MS
) -> Result:
    import z3

    t0 = time.perf_counter()
    d = law.d
    base = result_fields("ultimate-step", variant=variant_name(law), d=d, expected=expected)
    T = _smt.law_terms(law, free_gamma=False)
    o = T.out
    ep, Dp = z3.Reals("eps_inf D_inf")
    hyps = [T.g >= 0, ep >= T.est[d + 2], Dp >= T.est[d + 1], T.est[d + 1] >= 0, T.est[d + 2] >= 0] + T.side
    ebar = o["ebar"]
    claim = _abs(z3, ebar) - ep - Dp * T.g <= o["f0"]
    out = _smt.prove(
        hyps,
        claim,
        cases=[(ebar >= 0,), (ebar < 0,)],
        timeout_ms=timeout_ms,
        variables=T.est + T.chi + [T.g, T.y, ep, Dp],
    )
    verdict = {"unsat": Verdict.PROVED, "sat": Verdict.REFUTED}.get(out.status, Verdict.INCONCLUSIVE)
    cex = {k: float(v) for k, v in out.model.items()} if out.model else None
    return Result(
        **base,
        method=Method.SMT,
        verdict=verdict,
        counterexample=cex,
        detail="z3 model" if cex else "",
        seconds=time.perf_counter() - t0,
    )
