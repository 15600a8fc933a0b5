r"""(25) and (12): the :math:`\gamma_t` policy keeps :math:`\gamma_t` in :math:`[\gamma_{\min}, \gamma_{\max}]`
within :math:`(0, 2)` and :math:`b_t` away from zero, and takes the gain nearest to its nominal one.

Each is proved on the law's own Function (the policy's subgraph included, translated to
z3), for every estimate, regressor, :math:`g_t \ge 0` and :math:`y_t`, and on the policy alone
(:mod:`proofs_checks.policy`) at its parameters and over its declared parameter domain:

``gain-25``
    the declared :math:`0 < \gamma_{\min} \le \gamma_{\max} < 2`, and
    :math:`\gamma_{\min} \le \gamma_t \le \gamma_{\max}`
``gain-12``
    :math:`b_{t-1} \ne 0 \Rightarrow |b_t| \ge \rho |b_{t-1}|` (so :math:`b_t \ne 0`; :math:`\rho = 0` for a
    policy without a ratio guarantee, which then must still give :math:`b_t \ne 0`)
``gain-nearest``
    :math:`\gamma_t` is at least as near to nominal as every :math:`\gamma` in the range with
    :math:`|b_{t-1} + \gamma c_t| \ge r |b_{t-1}|` (:math:`r` the declared selection ratio); on the law: it
    passes its policy :math:`b_{t-1}` and :math:`c_t` with :math:`b_t(\gamma) = b_{t-1} + \gamma c_t`

What is not guaranteed, a uniform lower bound :math:`\inf_t |b_t| > 0`, is reported from Monte Carlo
runs (:func:`observed_min_b`), never as proved.
"""

from __future__ import annotations

import time

import numpy as np

import symadapt as sa
from symadapt.gain import declared_rho

from . import _agree, _lawterms, _prover, policy
from ._common import full_state, gain_of, gain_range, settle, z3_abs
from .evidence import Finding, Method, Verdict, found
from .tolerances import RATIO_RTOL  # the observed ratio |b_t|/|b_{t-1}| against rho


def check_range(law: sa.EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""(25): :math:`0 < \gamma_{\min} \le \gamma_t \le \gamma_{\max} < 2` for every input, with the range the
    law's gain policy declares, and no divisor of the graph vanishes.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy (its own Function, the policy's subgraph included).
    timeout_ms : int
        z3 timeout.

    Returns
    -------
    Finding
        A z3 model is re-checked through the CasADi Function.

    Raises
    ------
    symadapt.ValidationError
        A law without a gain policy (naming ``law``).
    """
    import z3

    t0 = time.perf_counter()
    gmin, gmax = gain_range(law)
    if not (0 < gmin <= gmax < 2):
        return found(t0, Method.WITNESS, Verdict.REFUTED, margin=min(gmin, 2 - gmax, gmax - gmin),
                     counterexample=dict(gamma_min=gmin, gamma_max=gmax),
                     detail=f"the declared range [{gmin:g}, {gmax:g}] is not within 0 < gamma_min <= gamma_max < 2")
    T = _lawterms.law_terms(law, free_gamma=False)
    gam = T.out["gamma"]
    R = _prover.rational
    claim = z3.And(gam >= R(gmin), gam <= R(gmax), gam > 0, gam < 2, T.defined())
    out = _prover.prove([T.g >= 0] + T.side, claim, timeout_ms=timeout_ms, variables=T.inputs)

    def refute(m):
        gnum = float(_lawterms.casadi_eval(law, *T.inputs_at(m))["gamma"][0])
        ok_num = (gmin <= gnum <= gmax) and 0 < gnum < 2
        margin = min(gnum, 2 - gnum, gnum - gmin, gmax - gnum)
        return not ok_num, dict(counterexample=dict(m, gamma=gnum), margin=margin,
                                detail=f"gamma_t = {gnum:g} (CasADi re-check)")

    law_level = settle(out, t0, proved=f"gamma_t in [{gmin:g}, {gmax:g}] for all inputs", refute=refute)
    return _with_policy(law_level, law, "range", timeout_ms, t0)


def _with_policy(law_level: Finding, law, what: str, timeout_ms: int, t0: float) -> Finding:
    """The law-level finding combined with the policy alone (instance and declared domain)."""
    if law_level.verdict is not Verdict.PROVED:
        return law_level
    pol = gain_of(law)
    verdict, detail, cex = policy.verdict_of([policy.check(pol, what, symbolic=s, timeout_ms=timeout_ms)
                                              for s in (False, True)])
    if verdict == "refuted":
        return found(t0, Method.SMT, Verdict.REFUTED, counterexample=cex, detail=detail)
    if verdict == "inconclusive":
        return found(t0, Method.SMT, Verdict.INCONCLUSIVE, counterexample=cex,
                     detail=f"{law_level.detail} on the law; {detail}")
    return found(t0, Method.SMT, Verdict.PROVED, detail=f"{law_level.detail} on the law; {detail}")


def rho_of(law: sa.EstimatorLaw) -> float:
    r"""The :math:`\rho` of (12) the law's gain policy declares (its ``guarantee``).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law whose ``gain`` declares (or does not declare) :math:`|b_t| \ge \rho |b_{t-1}|`.

    Returns
    -------
    float
        The declared :math:`\rho`, 0 when the policy promises none.

    Raises
    ------
    symadapt.ValidationError
        A law without a gain policy (naming ``law``).
    """
    return declared_rho(gain_of(law))


def check_b_ratio(law: sa.EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""(12): :math:`b_{t-1} \ne 0 \Rightarrow |b_t| \ge \rho |b_{t-1}|` and :math:`b_t \ne 0`, :math:`\rho` the
    policy's declared
    ``guarantee`` (0 when it declares none), and no divisor of the graph vanishes.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy.
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Finding
        A refutation (a z3 model, or when z3 gives up the witness that puts :math:`b_t` on 0 for a
        fixed gain) is re-checked through the CasADi Function.

    Raises
    ------
    symadapt.ValidationError
        A law without a gain policy (naming ``law``).
    """
    import z3

    t0 = time.perf_counter()
    rho = rho_of(law)
    d = law.d
    T = _lawterms.law_terms(law, free_gamma=False)
    b0, b1 = T.est[d], T.out["estimate_next"][d]
    claim = z3.And(z3_abs(b1) >= _prover.rational(rho) * z3_abs(b0), b1 != 0, T.defined())
    hyps = [T.g >= 0, b0 != 0] + T.side
    act = T.out["active"] == 1
    eb = T.out["ebar"]
    # ebar = 0 and active is a case of its own: possible once D0 < 0 (the hypotheses put no
    # sign on D, eps); the coverage query of _prover.prove would flag its omission
    cases = [(eb > 0, act), (eb < 0, act), (eb == 0, act), (z3.Not(act),)]
    out = _prover.prove(hyps, claim, cases=cases, timeout_ms=timeout_ms, variables=T.inputs)
    if out.status == "unsat":
        law_level = found(t0, Method.SMT, Verdict.PROVED, detail=f"rho = {rho:g}, 4-case split, coverage proved")
        return _with_policy(law_level, law, "ratio", timeout_ms, t0)
    if out.status == "sat":
        cex = {k: float(v) for k, v in out.model.items()}
    else:
        cex = _zero_b_witness(law, T)
    bn = float(_lawterms.casadi_eval(law, *T.inputs_at(cex))["estimate_next"][d])
    bp = cex[str(T.est[d])]
    if abs(bn) < rho * abs(bp) or bn == 0.0:
        return found(t0, Method.SMT if out.status == "sat" else Method.WITNESS, Verdict.REFUTED,
                     counterexample=dict(cex, b_next=bn), margin=abs(bn) - rho * abs(bp),
                     detail=f"b_prev={bp:g} -> b_t={bn:g} (CasADi re-check)")
    return found(t0, Method.SMT, Verdict.INCONCLUSIVE, detail=f"z3 {out.status}")


def check_nearest(law: sa.EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r""":math:`\gamma_t` is the admissible gain nearest to nominal (the declared selection ratio :math:`r`).

    On the policy alone, at its parameters and over its declared domain: for every :math:`b`, :math:`c` and
    every :math:`\gamma \in [\gamma_{\min}, \gamma_{\max}]` with :math:`|b + \gamma c| \ge r |b|`,
    :math:`|\gamma_t - \text{nominal}| \le |\gamma - \text{nominal}|`. On the law (z3, its whole Function and its
    free-:math:`\gamma` twin, with the agreement lemma): the law passes its policy :math:`b_{t-1}` and the
    :math:`c_t` with :math:`b_t(\gamma) = b_{t-1} + \gamma c_t`, and its :math:`\gamma_t` is the policy's value at
    :math:`(b_{t-1}, c_t)`.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy.
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Finding
        NOT_CHECKABLE when the policy declares no selection ratio.

    Raises
    ------
    symadapt.ValidationError
        A law without a gain policy (naming ``law``).
    """
    t0 = time.perf_counter()
    pol = gain_of(law)
    if pol.selection_ratio is None:
        return found(t0, Method.NONE, Verdict.NOT_CHECKABLE, detail="the policy declares no selection ratio")
    feed = _feed_lemma(law, timeout_ms)
    if feed != "unsat":
        return found(t0, Method.SMT, Verdict.INCONCLUSIVE,
                     detail=f"the law does not feed its policy (b_{{t-1}}, c_t) with b_t = b + gamma c: z3 {feed}")
    law_level = found(t0, Method.SMT, Verdict.PROVED, detail="the law feeds its policy b_{t-1}, c_t (feed lemma, "
                      "agreement lemma)")
    return _with_policy(law_level, law, "nearest", timeout_ms, t0)


def _feed_lemma(law: sa.EstimatorLaw, timeout_ms: int) -> str:
    r"""z3: the policy sees :math:`b_{t-1}` and :math:`c_t` with :math:`b_t(\gamma) = b_{t-1} + \gamma c_t` (the
    twin), the law's :math:`\gamma_t` is the policy's value there, and the law is its twin (agreement lemma)."""
    import casadi as cs
    import z3

    from symadapt.symbolic import to_z3

    cut = _agree.gamma_cut(law, timeout_ms=timeout_ms)
    if not cut.holds:
        return f"{cut.status} (agreement lemma)"
    d = law.d
    twin = _lawterms.law_function(law, free_gamma=True)
    P = policy.policy_function(gain_of(law), symbolic=False)[0]
    est, chi, g, y, gam = (cs.SX.sym("estimate", law.n_estimate), cs.SX.sym("chi", d + 1), cs.SX.sym("g"),
                           cs.SX.sym("y"), cs.SX.sym("gamma_in"))
    a = law.casadi_function()(estimate=est, chi=chi, g=g, y=y)
    w = twin(estimate=est, chi=chi, g=g, y=y, gamma_in=gam)
    p = P(b=w["policy_b"], c=w["policy_c"])
    F = cs.Function("feed", [est, chi, g, y, gam], [a["gamma"], p["gamma"], w["policy_b"], w["policy_c"],
                                                    w["estimate_next"][d], est[d]],
                    ["estimate", "chi", "g", "y", "gamma_in"], ["a_gamma", "p_gamma", "pb", "pc", "b_next", "b"])
    E = [z3.Real(f"estimate_{i + 1}") for i in range(law.n_estimate)]
    X = [z3.Real(f"chi_{i + 1}") for i in range(d + 1)]
    G, Y, Gm = z3.Real("g"), z3.Real("y"), z3.Real("gamma_in")
    o = to_z3(F, {"estimate": E, "chi": X, "g": [G], "y": [Y], "gamma_in": [Gm]})
    v = {k: o.outputs[k][0] for k in o.outputs}
    claim = z3.And(v["pb"] == v["b"], v["b_next"] == v["pb"] + Gm * v["pc"], v["a_gamma"] == v["p_gamma"])
    return _prover.prove([G >= 0] + o.side_conditions, claim, timeout_ms=timeout_ms).status


def _zero_b_witness(law: sa.EstimatorLaw, T: _lawterms.LawTerms) -> dict:
    r"""A step that puts :math:`b_t` exactly on zero for a fixed gain: :math:`b = 1`, :math:`\phi = 0`,
    :math:`u = 1`, :math:`g = 0`, :math:`y` chosen so that :math:`\gamma f_0 / (1 + u^2) \, u = -1`
    (:math:`f_0 = y - b u - D_0` with :math:`D_0 = 0`)."""
    d = law.d
    gam = float(gain_of(law).gamma_min)
    # b_t = 1 + gamma (y - 1) / 2 = 0  <=>  y = 1 - 2 / gamma
    est = full_state(law, [0.0] * d + [1.0, 0.0, 0.0])
    vals = list(est) + [0.0] * d + [1.0, 0.0, 1 - 2 / gam]
    return {str(k): float(x) for k, x in zip(T.inputs, vals, strict=True)}


# Monte Carlo runs x steps of gain-uniform (full and quick)
MC_RUNS, MC_STEPS = 256, 400
MC_QUICK_RUNS, MC_QUICK_STEPS = 32, 200


def observed_min_b(law: sa.EstimatorLaw, *, runs: int = 64, steps: int = 300, seed: int = 0) -> Finding:
    r""":math:`\min_t |b_t|` and :math:`\min_t |b_t|/|b_{t-1}|` on Monte Carlo runs (a uniform bound is not
    claimed).

    Section 5 scenarios with random initial estimates (:math:`b_0` of either sign, small). The
    observed ratio is compared with the :math:`\rho` the law's gain policy declares, or with the
    default policy's :math:`\rho` for a law whose policy declares none (or that has no policy): a
    fixed gain must be caught violating it.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A :math:`d = 1` law (the Section 5 plant); other :math:`d` are not checkable.
    runs, steps : int
        Number and length of the runs.
    seed : int
        Seed of the scenarios and initial estimates.

    Returns
    -------
    Finding
    """
    t0 = time.perf_counter()
    if law.d != 1:
        return found(t0, Method.NONE, Verdict.NOT_CHECKABLE, detail="runs use the d = 1 plant")
    rng = np.random.default_rng(seed)
    from .context import section5

    plant = section5().plant  # the runs are the paper's scenarios, on its plant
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
    rho = declared_rho(law, default=sa.SingularityAvoidingGain.rho)
    ok = bmin > 0 and rmin >= rho * (1 - RATIO_RTOL)
    return found(t0, Method.TRAJECTORY, Verdict.HOLDS_NUMERICALLY if ok else Verdict.VIOLATED_NUMERICALLY,
                 margin=bmin, samples=runs * steps,
                 detail=f"{runs} runs x {steps} steps: min|b_t| = {bmin:.3g}, min ratio {rmin:.3g} (rho {rho:g}), "
                 f"diverged runs {div}")


def no_uniform_bound(law: sa.EstimatorLaw, *, steps: int = 40) -> Finding:
    r"""Refute "the policy keeps :math:`|b_t|` uniformly away from 0" with an explicit input sequence.

    Each step feeds the law's own Function with :math:`\phi = 0`, :math:`u = 1`, :math:`g = 0` and an output
    :math:`y` chosen so that the nominal gain would put :math:`b_t` exactly on 0
    (:math:`c_t = -b_{t-1}/\gamma_{nom}`): with :math:`D_0 = \varepsilon_{t-1}` (:math:`g = 0`) that is
    :math:`\bar e = -\operatorname{sign}(b) (D_0 + 2|b| / \gamma_{nom})`. The policy must then move to an edge,
    :math:`|b_t| = \rho_{sel} |b_{t-1}|` (or at least :math:`\rho |b_{t-1}|`), and :math:`|b_t|` decays
    geometrically. The sequence is re-evaluated step by step through CasADi.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy (its ``nominal`` gain sets the inputs).
    steps : int
        Length of the sequence.

    Returns
    -------
    Finding
        REFUTED when :math:`|b_t|` decayed below :math:`10^{-6} |b_0|` while staying nonzero.

    Raises
    ------
    symadapt.ValidationError
        ``law`` has no gain policy whose nominal gain would set the inputs.
    """
    t0 = time.perf_counter()
    d = law.d
    f = law.casadi_function()
    gn = float(gain_of(law).nominal)
    est = full_state(law, [0.0] * d + [1.0, 0.0, 0.0])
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
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = float(np.min(bs[1:] / bs[:-1]))
    decayed = bs[-1] < 1e-6 * bs[0] and bs[-1] > 0
    nonzero = "every b_t != 0" if np.all(bs > 0) else "b_t = 0 reached"
    return found(t0, Method.WITNESS, Verdict.REFUTED if decayed else Verdict.INCONCLUSIVE, margin=float(bs[-1]),
                 samples=steps,
                 counterexample=dict(b=bs.tolist(), phi=0.0, u=1.0, g=0.0, rule="ebar = -sign(b)(D0 + 2|b|/gamma_nom)"),
                 detail=f"|b_{steps}| = {bs[-1]:.3g} after {steps} steps (min ratio {ratio:.4g}); {nonzero}")
