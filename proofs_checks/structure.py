r"""Per-step structural claims, proved on the translated law and plant expressions.

The claims:

``compat-14``, (14)
    the true extended vector satisfies (14) whenever (6), (7) hold (from
    ``Plant.output_expression`` translated to z3)
``bound-10``, (9), (10)
    with known :math:`\theta`, :math:`b` the control (9) gives :math:`|e_t| \le \varepsilon + D g_t`
    (``controller.control_expression`` at the true parameters)
``projection-20``, (20)
    :math:`\tilde\theta_0(t) = \tilde\theta_0(t-1) + \gamma_t (P_t - \tilde\theta_0(t-1))`, :math:`P_t` the
    orthogonal projection of :math:`\tilde\theta_0(t-1)` onto the half-space of (14) at time t selected
    by :math:`\operatorname{sign}(\bar e_t)`: :math:`\{q : w_t^T q \ge \operatorname{sign}(\bar e_t) y_t\}`
``lemma-a-step``, Lemma a)
    :math:`D_t \ge D_{t-1}`, :math:`\varepsilon_t \ge \varepsilon_{t-1}` (every step, any inputs)
``ultimate-step``, (31), (15)
    :math:`|\bar e_t| - \varepsilon' - D' g_t \le f_0` for every :math:`\varepsilon' \ge \varepsilon_{t-1}`,
    :math:`D' \ge D_{t-1}`: the step that turns (35) into (31)
"""

from __future__ import annotations

import time

import casadi as cs
import numpy as np

import symadapt as sa
from symadapt.controller import control_expression
from symadapt.symbolic import to_z3

from . import _agree, _lawterms, _prover
from ._common import candidate_points, full_state, settle, z3_abs
from .evidence import Finding, Method, Verdict, found


def _plant_terms(plant: sa.Plant):
    """z3 terms of y = f(x) + b u + v + Delta (the plant's own expression) and phi(x); the
    transcendental functions of a model's basis abstracted (``to_z3(transcendental="abstract")``:
    a proof holds for the true functions, a z3 model is only a candidate, :func:`_abstract_model`)."""
    import z3

    N = plant.N
    x, u, v, Dl = cs.SX.sym("x", N), cs.SX.sym("u"), cs.SX.sym("v"), cs.SX.sym("Delta")
    y = plant.output_expression(x, u, v, Dl)
    phi = cs.substitute(plant.basis.expr, plant.basis.x, x)
    f = cs.Function("plant_output", [x, u, v, Dl], [y, phi], ["x", "u", "v", "Delta"], ["y", "phi"])
    X = [z3.Real(f"x{i + 1}") for i in range(N)]
    U, V, DL = z3.Reals("u v Delta")
    tr = to_z3(f, {"x": X, "u": [U], "v": [V], "Delta": [DL]}, transcendental="abstract")
    tr.function = f  # the CasADi Function the terms translate (the double re-check of a model)
    return X, U, V, DL, tr


def _abstract_model(tr, detail: str, confirm=None):
    """The ``refute`` of :func:`settle` for a plant query: a z3 model refutes the claim unless it
    rests on abstracted functions (then it may give sin, exp, ... values they never take) and
    ``confirm(model)``, the claim re-checked in double on the CasADi Function at the model's
    point, does not find it violated there."""

    def refute(m):
        if not tr.abstracted:
            return True, dict(counterexample=m, detail=detail + "; z3 model")
        if confirm is not None and confirm(m):
            return True, dict(counterexample=m, detail=detail + "; z3 model, re-checked in double")
        return False, dict(counterexample=m, detail=f"{detail}; z3 model with {', '.join(tr.abstracted)} "
                           "abstracted, not a confirmed counterexample")

    return refute


def _admissible(m: dict, *, eps: float, D: float, g_nonneg: bool = True, delta_nonneg: bool = True) -> bool:
    """(6), (7) at a z3 model's point, in double: |v| <= eps, |Delta| <= delta g, delta <= D (and the signs)."""
    return (abs(m["v"]) <= eps and m["delta"] <= D and abs(m["Delta"]) <= m["delta"] * m["g"]
            and (m["g"] >= 0 or not g_nonneg) and (m["delta"] >= 0 or not delta_nonneg))


def _disturbances(V, DL, *, eps: float, D: float, g_nonneg: bool = True, delta_nonneg: bool = True):
    """(6), (7): |v_t| <= eps and |Delta_t| <= delta_t g_t with 0 <= delta_t <= D, g_t >= 0;
    returns (g, delta, hypotheses). The two sign conditions, which the paper leaves implicit,
    can be dropped (claim ``assume-g``)."""
    import z3

    g, delta = z3.Reals("g delta")
    R = _prover.rational
    hyps = [delta <= R(D), z3_abs(V) <= R(eps), z3_abs(DL) <= delta * g]
    return g, delta, hyps + ([g >= 0] if g_nonneg else []) + ([delta >= 0] if delta_nonneg else [])


def check_compat_bounds(
    plant: sa.Plant, *, eps_bound: float, D_bound: float, eps: float, D: float,
    timeout_ms: int = _prover.QUERY_TIMEOUT_MS, g_nonneg: bool = True, delta_nonneg: bool = True,
) -> Finding:
    r"""(14) holds for the true vector: :math:`|y - \theta^T \phi - b u| \le \varepsilon + D g` for all :math:`x`,
    :math:`u`,
    :math:`g \ge 0` and admissible :math:`v`, :math:`\Delta`.

    Parameters
    ----------
    plant : symadapt.Plant
        The plant (its own output expression (3) is translated).
    eps_bound, D_bound : float
        The disturbance bounds of (6), (7).
    eps, D : float
        The :math:`(\varepsilon, D)` placed in the vector; a too-small vector is refuted.
    timeout_ms : int
        Timeout of the single query.
    g_nonneg, delta_nonneg : bool
        Assume :math:`g_t \ge 0`, :math:`\delta_t \ge 0` (the defaults; the paper leaves both implicit).

    Returns
    -------
    Finding
        PROVED, or REFUTED with the z3 model :math:`(x, u, v, \Delta, g, \delta)`.
    """
    t0 = time.perf_counter()
    X, U, V, DL, tr = _plant_terms(plant)
    y, phi = tr.outputs["y"][0], tr.outputs["phi"]
    g, delta, hyps = _disturbances(V, DL, eps=eps_bound, D=D_bound, g_nonneg=g_nonneg, delta_nonneg=delta_nonneg)
    th = [_prover.rational(t) for t in plant.theta]
    resid = y - sum(a * p for a, p in zip(th, phi, strict=True)) - _prover.rational(plant.b) * U
    claim = z3_abs(resid) <= _prover.rational(eps) + _prover.rational(D) * g
    out = _prover.prove(hyps + tr.side_conditions, claim, timeout_ms=timeout_ms, variables=X + [U, V, DL, g, delta])
    det = f"vector eps = {eps:g}, D = {D:g}; bounds (6),(7): {eps_bound:g}, {D_bound:g}"
    if tr.abstracted:
        det += f"; {', '.join(tr.abstracted)} as uninterpreted functions with their ranges"

    def violates(m):  # admissible ((6), (7)) and |y - theta^T phi - b u| > eps + D g, in double
        N = tr.function.nnz_in(0)
        r = tr.function(x=[m[f"x{i + 1}"] for i in range(N)], u=m["u"], v=m["v"], Delta=m["Delta"])
        y, phi = float(r["y"]), np.array(r["phi"], dtype=float).ravel()
        return (_admissible(m, eps=eps_bound, D=D_bound, g_nonneg=g_nonneg, delta_nonneg=delta_nonneg)
                and abs(y - float(np.dot(plant.theta, phi)) - plant.b * m["u"]) > eps + D * m["g"])

    return settle(out, t0, proved=det, refute=_abstract_model(tr, det, violates))


def check_bound10(
    plant: sa.Plant, law: sa.EstimatorLaw, *, eps: float, D: float, timeout_ms: int = _prover.QUERY_TIMEOUT_MS
) -> Finding:
    r"""(9)/(10): the law's control (11) at the true :math:`[\theta, b]` is (9); then :math:`y_t = y^* + v_t +
    \Delta_t` and :math:`|e_t| \le \varepsilon + D g_t`, for all :math:`x`, :math:`y^*`, admissible :math:`v`,
    :math:`\Delta`.

    Parameters
    ----------
    plant : symadapt.Plant
        The plant (true parameters, output expression (3)).
    law : symadapt.EstimatorLaw
        The law whose control hook (:func:`symadapt.controller.control_expression`) is used;
        its state beyond (19) takes its initial value.
    eps, D : float
        The bounds of (6), (7) (also the :math:`D`, :math:`\varepsilon` of the state).
    timeout_ms : int
        Timeout of the single query.

    Returns
    -------
    Finding
        PROVED, or REFUTED with the z3 model :math:`(x, y^*, v, \Delta, g, \delta)` of a larger :math:`|e_t|`.
    """
    import z3

    t0 = time.perf_counter()
    N = plant.N
    xs, ystar, v, Dl = cs.SX.sym("x", N), cs.SX.sym("ystar"), cs.SX.sym("v"), cs.SX.sym("Delta")
    est = cs.SX(full_state(law, np.concatenate([plant.parameters, [D, eps]])))
    phi = cs.substitute(plant.basis.expr, plant.basis.x, xs)
    u = control_expression(law, phi, est, ystar)
    y = plant.output_expression(xs, u, v, Dl)
    f = cs.Function("nonadaptive", [xs, ystar, v, Dl], [ystar - y], ["x", "ystar", "v", "Delta"], ["e"])
    X = [z3.Real(f"x{i + 1}") for i in range(N)]
    YS, V, DL = z3.Reals("ystar v Delta")
    tr = to_z3(f, {"x": X, "ystar": [YS], "v": [V], "Delta": [DL]}, transcendental="abstract")
    e = tr.outputs["e"][0]
    g, delta, hyps = _disturbances(V, DL, eps=eps, D=D)
    out = _prover.prove(hyps + tr.side_conditions, z3_abs(e) <= _prover.rational(eps) + _prover.rational(D) * g,
                     timeout_ms=timeout_ms, variables=X + [YS, V, DL, g, delta])
    det = f"eps = {eps:g}, D = {D:g}"
    if tr.abstracted:
        det += f"; {', '.join(tr.abstracted)} as uninterpreted functions with their ranges"

    def violates(m):  # admissible and |e_t| > eps + D g, in double
        r = f(x=[m[f"x{i + 1}"] for i in range(N)], ystar=m["ystar"], v=m["v"], Delta=m["Delta"])
        return _admissible(m, eps=eps, D=D) and abs(float(r["e"])) > eps + D * m["g"]

    return settle(out, t0, proved=det, refute=_abstract_model(tr, det, violates))


def check_assumptions(law: sa.EstimatorLaw, plant: sa.Plant, *, eps: float, D: float,
                      timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""Refute "the results hold without :math:`g_t \ge 0`": the paper never states it ((7) bounds
    :math:`\|g\|_\infty` only), and :math:`\delta_t \ge 0` is implied by (7a) wherever :math:`g_t > 0`.

    Without :math:`g_t \ge 0`: ``lemma-a-step`` (:math:`D_t` non-decreasing) and ``compat-14`` ((14) for the
    true vector) are refuted by z3 models, re-checked through CasADi / exactly. Without
    :math:`\delta_t \ge 0` (:math:`g_t \ge 0` kept) ``compat-14`` is still proved: that sign is not needed.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        The law of ``lemma-a-step``.
    plant : symadapt.Plant
        The plant of ``compat-14``.
    eps, D : float
        The bounds (6), (7) (also the vector's).
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Finding
        REFUTED when both refutations are found, INCONCLUSIVE otherwise.
    """
    t0 = time.perf_counter()
    mono = check_monotone(law, timeout_ms=timeout_ms, g_nonneg=False)
    compat = check_compat_bounds(plant, eps_bound=eps, D_bound=D, eps=eps, D=D, timeout_ms=timeout_ms, g_nonneg=False)
    delta = check_compat_bounds(plant, eps_bound=eps, D_bound=D, eps=eps, D=D, timeout_ms=timeout_ms,
                                delta_nonneg=False)
    refuted = mono.verdict is Verdict.REFUTED and compat.verdict is Verdict.REFUTED

    def at(f):
        m = f.counterexample or {}
        return ", ".join(f"{k} = {m[k]:g}" for k in ("D", "eps", "g", "v", "delta") if k in m)

    return found(t0, Method.SMT, Verdict.REFUTED if refuted else Verdict.INCONCLUSIVE,
                 counterexample=dict(lemma_a_step=mono.counterexample, compat_14=compat.counterexample),
                 detail=f"without g_t >= 0: lemma-a-step {mono.verdict.value} ({at(mono)}), compat-14 "
                 f"{compat.verdict.value} ({at(compat)}); without delta_t >= 0: compat-14 {delta.verdict.value}")


def check_bound32(plant: sa.Plant, *, eps: float, D: float, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""(32) per step, with the coefficient the plant gives: (a) :math:`|b| |u_{t-1}| \le |y_t| +
    \sum_i |\theta_i| |\phi_i(x_{t-1})| + \varepsilon + D g_t` (the plant (3) inverted with the true :math:`b`);
    and (b) the printed coefficient 1 on :math:`|y_t|` fails for :math:`|b| < 1`, whatever :math:`C_1`, :math:`C_2`.

    (a) is proved by z3 on the plant's own output expression for every :math:`x`, :math:`u`, :math:`g \ge 0` and
    admissible :math:`v`, :math:`\Delta`. (b) takes the plant with :math:`b = 1/2` (the same :math:`\theta` and basis):
    for
    every :math:`C_1, C_2 \ge 0` the step :math:`x = 0`, :math:`u = 2 (C_2 + 1)`, :math:`v = \Delta = 0` violates
    :math:`|u| \le |y| + C_1 \|\phi(x)\| + C_2` (z3: the violation is proved for all :math:`C_1`, :math:`C_2`), needing
    :math:`\phi(0) = 0`.

    Parameters
    ----------
    plant : symadapt.Plant
        The plant.
    eps, D : float
        The bounds (6), (7).
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Finding
        PROVED when (a) holds and (b)'s violation is proved; REFUTED with a z3 model when
        (a) fails; INCONCLUSIVE otherwise.
    """
    import z3

    t0 = time.perf_counter()
    X, U, V, DL, tr = _plant_terms(plant)
    y, phi = tr.outputs["y"][0], tr.outputs["phi"]
    g, delta, hyps = _disturbances(V, DL, eps=eps, D=D)
    R = _prover.rational
    rhs = z3_abs(y) + sum(abs(R(t)) * z3_abs(p) for t, p in zip(plant.theta, phi, strict=True)) + R(eps) + R(D) * g
    out = _prover.prove(hyps + tr.side_conditions, abs(R(plant.b)) * z3_abs(U) <= rhs, timeout_ms=timeout_ms,
                     variables=X + [U, V, DL, g, delta])
    if out.status != "unsat":
        return settle(out, t0, proved="", refute=_abstract_model(tr, "(a) fails"))
    half = sa.Plant(theta=plant.theta, b=0.5, basis=plant.basis)
    X2, U2, V2, DL2, tr2 = _plant_terms(half)
    C1, C2 = z3.Reals("C1 C2")
    point = [x == 0 for x in X2] + [U2 == 2 * (C2 + 1), V2 == 0, DL2 == 0]
    y2, phi2 = tr2.outputs["y"][0], tr2.outputs["phi"]
    norm = sum(z3_abs(p) for p in phi2)
    printed = z3_abs(U2) <= z3_abs(y2) + C1 * norm + C2
    viol = _prover.prove([C1 >= 0, C2 >= 0] + point + tr2.side_conditions, z3.Not(printed), timeout_ms=timeout_ms)
    if viol.status != "unsat":
        return found(t0, Method.SMT, Verdict.INCONCLUSIVE, detail=f"(a) proved; (b) the printed coefficient: z3 "
                     f"{viol.status} (needs phi(0) = 0)")
    return found(t0, Method.SMT, Verdict.PROVED,
                 detail=f"(a) |b||u| <= |y| + sum|theta_i||phi_i| + eps + D g proved (b = {plant.b:g}): coefficient "
                 "1/|b| on max|y|; (b) with b = 1/2 the printed coefficient 1 fails for every C1, C2 (z3)"
                 + (f"; {', '.join(tr.abstracted)} as uninterpreted functions with their ranges" if tr.abstracted
                    else ""))


def check_projection(law: sa.EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""(20): the update is the :math:`\gamma_t`-relaxed orthogonal projection onto the half-space of (14).

    :math:`\tilde\theta_0(t) = p + \gamma_t (P_t - p)`, :math:`P_t` the projection of :math:`p = \tilde\theta_0(t-1)`
    onto
    :math:`\{q : w_t^T q \ge \operatorname{sign}(\bar e_t) y_t\}`, proved per component of the extended estimate (19)
    on the law's own Function (gain policy included).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law; the projection is of its first d + 3 state entries.
    timeout_ms : int
        Timeout of each query (one per component and case).

    Returns
    -------
    Finding
        A z3 model refutes when the CasADi Function's update deviates from the relaxed
        projection by more than :math:`10^{-9}`.
    """
    import z3

    t0 = time.perf_counter()
    d = law.d

    def build(T, k):
        o = T.out
        ebar = o["ebar"]
        s = z3.If(ebar > 0, 1, z3.If(ebar < 0, -1, 0))
        w = [c * s for c in T.chi] + [T.g, z3.RealVal(1)]
        p = T.p
        w2 = sum(a * a for a in w)
        viol = s * T.y - sum(a * b for a, b in zip(w, p, strict=True))  # > 0 iff p violates the half-space
        # P = p + max(viol, 0)/||w||^2 w  (projection onto {q: w^T q >= s y})
        P = [pi + z3.If(viol > 0, viol, 0) / w2 * wi for pi, wi in zip(p, w, strict=True)]
        claim = T.p_next[k] == p[k] + o["gamma"] * (P[k] - p[k])
        hyps = [T.g >= 0, p[d + 1] >= 0, p[d + 2] >= 0] + T.side
        act = o["active"] == 1
        return hyps, claim, [(ebar > 0, act), (ebar < 0, act), (ebar == 0,), (z3.Not(act),)]

    # cheap first: readable witness points, confirmed exactly (rationals, the law's graph) and
    # in double precision (CasADi)
    wit = _projection_witness(law, build)
    if wit is not None:
        return found(t0, Method.WITNESS, Verdict.REFUTED, counterexample=wit, margin=-wit["deviation"],
                     detail=f"g={wit['g']:g}: update differs from the gamma-relaxed projection by "
                     f"{wit['deviation']:.3g} (exact and CasADi re-check)")
    # the law itself (through the agreement lemma, or its whole Function); y = ebar +
    # chi^T theta0 (so ebar_t is a variable): the same formulas, easier for the nonlinear
    # solver; one query per component and case (the negated conjunction is a disjunction)
    out, T, how = None, None, ""
    for k in range(d + 3):
        out, T, how = _agree.prove_step(law, lambda T, k=k: build(T, k), ebar_variable=True, timeout_ms=timeout_ms)
        if out.status != "unsat":
            break

    def refute(m):
        est, chi, g, y = T.inputs_at(m)
        dev = _projection_deviation(law, np.array(est), np.array(chi), g, y)
        m["y"] = y
        return dev > 1e-9, dict(counterexample=m, margin=-dev,
                                detail=f"g={g:g}: update differs from the gamma-relaxed projection by {dev:.3g} "
                                "(CasADi re-check)")

    return settle(out, t0, proved=f"per component, 4-case split (sign(ebar), dead zone), coverage proved; {how}",
                  refute=refute)


def _projection_witness(law, build) -> dict | None:
    """A readable point where the update is not the relaxed projection, or None.

    Candidates of ``_common.candidate_points``; a deviation above 1e-6 in double precision
    must be confirmed exactly: some component's claim term, evaluated in rationals on the
    z3 translation of the law's whole Function, is false."""
    T = None
    for est, chi, g, y in candidate_points(law):
        dev = _projection_deviation(law, np.array(est), np.array(chi), g, y)
        if not dev > 1e-6:
            continue
        if T is None:
            T = _lawterms.law_terms(law, free_gamma=False)
        asg = dict(zip(T.inputs, list(est) + list(chi) + [g, y], strict=True))
        if all(_prover.exact(build(T, k)[1], asg) == 1 for k in range(law.d + 3)):
            continue
        return dict(estimate=list(est), chi=list(chi), g=g, y=y, deviation=dev,
                    confirmed="exact (z3 rationals) and CasADi double")
    return None


def _projection_deviation(law, est, chi, g, y) -> float:
    """max |p_t - (p + gamma (P - p))| over the extended estimate, in double precision,
    through the CasADi Function."""
    res = _lawterms.casadi_eval(law, est, chi, g, y)
    p = est[: law.d + 3]
    ebar = y - float(chi @ p[: law.d + 1])
    s = np.sign(ebar)
    w = np.concatenate([chi * s, [g, 1.0]])
    viol = s * y - float(w @ p)
    P = p + max(viol, 0.0) / float(w @ w) * w
    gam = float(res["gamma"][0])
    return float(np.max(np.abs(res["estimate_next"][: law.d + 3] - (p + gam * (P - p)))))


def check_monotone(law: sa.EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS,
                   g_nonneg: bool = True) -> Finding:
    r"""Lemma a), per step: :math:`D_t \ge D_{t-1}` and :math:`\varepsilon_t \ge \varepsilon_{t-1}` (23), (24) for
    every input,
    and no divisor of the graph vanishes.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law (its own Function, gain policy included).
    timeout_ms : int
        Timeout of each of the 4 cases (:math:`\operatorname{sign}(\bar e_t)`, dead zone).
    g_nonneg : bool
        Assume :math:`g_t \ge 0` (the default; without it the claim is decided on the law's whole
        Function, since the agreement lemma is proved for :math:`g_t \ge 0`).

    Returns
    -------
    Finding
        A z3 model refutes when :math:`D` or :math:`\varepsilon` decreases in the CasADi evaluation too.
    """
    import z3

    t0 = time.perf_counter()
    d = law.d

    def build(T):
        n = T.out["estimate_next"]
        claim = z3.And(n[d + 1] >= T.est[d + 1], n[d + 2] >= T.est[d + 2], T.defined())
        act = T.out["active"] == 1
        eb = T.out["ebar"]
        return ([T.g >= 0] if g_nonneg else []) + T.side, claim, [(eb > 0, act), (eb < 0, act), (eb == 0, act),
                                                                  (z3.Not(act),)]

    if g_nonneg:
        out, T, how = _agree.prove_step(law, build, timeout_ms=timeout_ms)
    else:
        T, how = _lawterms.law_terms(law, free_gamma=False), "the law's whole Function, g_t of any sign"
        hyps, claim, cases = build(T)
        out = _prover.prove(hyps, claim, cases=cases, timeout_ms=timeout_ms, variables=T.inputs)

    def refute(m):
        est, chi, g, y = T.inputs_at(m)
        nd = _lawterms.casadi_eval(law, est, chi, g, y)["estimate_next"]
        dec = float(min(nd[d + 1] - est[d + 1], nd[d + 2] - est[d + 2]))
        return dec < 0, dict(counterexample=m, margin=dec, detail=f"CasADi re-check: change {dec:.3g}")

    return settle(out, t0, proved=f"4-case split, coverage proved; {how}", refute=refute)


def check_ultimate_step(law: sa.EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""(31) from (15), (21): :math:`|\bar e_t| - \varepsilon' - D' g_t \le f_0` for every :math:`\varepsilon' \ge
    \varepsilon_{t-1}`,
    :math:`D' \ge D_{t-1}` (the step that turns (35) into (31)).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Finding
    """
    import z3

    t0 = time.perf_counter()
    d = law.d
    T = _lawterms.law_terms(law, free_gamma=False)
    o = T.out
    ep, Dp = z3.Reals("eps_inf D_inf")
    hyps = [T.g >= 0, ep >= T.est[d + 2], Dp >= T.est[d + 1], T.est[d + 1] >= 0, T.est[d + 2] >= 0] + T.side
    ebar = o["ebar"]
    claim = z3_abs(ebar) - ep - Dp * T.g <= o["f0"]
    out = _prover.prove(hyps, claim, cases=[(ebar >= 0,), (ebar < 0,)], timeout_ms=timeout_ms,
                     variables=T.inputs + [ep, Dp])
    return settle(out, t0, proved="2-case split (sign(ebar))")
