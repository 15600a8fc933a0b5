r"""The gain policy (25) on its own: its declared promises, at its parameters and over its domain.

A policy maps :math:`(b_{t-1}, c_t)` to :math:`\gamma_t`, where :math:`b_t(\gamma) = b_{t-1} + \gamma c_t` (22). The
checks here translate the policy's own expression (``GainPolicy.gamma_expression`` with
:math:`b_\mathrm{next}(\gamma) = b + \gamma c`, and its ``guard``) to z3 for free :math:`b`, :math:`c` and prove what it
declares:

range (``gain-25``)
    :math:`\gamma_{\min} \le \gamma_t \le \gamma_{\max}` and :math:`0 < \gamma_t < 2`
ratio (``gain-12``)
    :math:`b \ne 0 \implies |b + \gamma_t c| \ge \rho |b|`, :math:`b + \gamma_t c \ne 0`, and the guard keeps
    that :math:`b_t` (it never acts in exact arithmetic)
nearest (``gain-nearest``)
    for every :math:`\gamma \in [\gamma_{\min}, \gamma_{\max}]` with :math:`|b + \gamma c| \ge r |b|`:
    :math:`|\gamma_t - \mathrm{nominal}| \le |\gamma - \mathrm{nominal}|`, :math:`r` the declared selection ratio

once at the instance's parameters, and, when the policy declares its parameters
(``GainPolicy.PARAMETERS`` with ``parameter_conditions``, its validation rules), once with
every parameter a z3 variable constrained by those rules (``GainPolicy.symbolic_twin``): a
policy correct at its defaults but wrong elsewhere (a clamp at 2 while declaring 1.9, the
farther edge) is refuted with the parameter values. A model is re-checked in double
precision through the policy's Function at those parameters (the instance rebuilt by
``dataclasses.replace``, so its own validation runs).
"""

from __future__ import annotations

import dataclasses
import time

import casadi as cs

import symadapt as sa
from symadapt.symbolic import to_z3

from . import _prover
from ._memo import Memo

WHAT = ("range", "ratio", "nearest")
# relative slack of the double re-check of a model (rounding only)
RECHECK_RTOL = 1e-9


def policy_function(policy: sa.GainPolicy, *, symbolic: bool):
    r"""The policy as a Function :math:`(b, c[, \mathrm{parameters}]) \mapsto \gamma`, :math:`b_\mathrm{next}`,
    :math:`b_t` and its declarations.

    Parameters
    ----------
    policy : symadapt.GainPolicy
        The policy.
    symbolic : bool
        Use :meth:`~symadapt.GainPolicy.symbolic_twin` (parameters as inputs, their
        validation rules as the outputs ``cond_k``).

    Returns
    -------
    tuple or None
        (Function, parameter names, the Function of the policy's
        :meth:`~symadapt.GainPolicy.proof_cases` or None); None when ``symbolic`` and the
        policy declares no parameters or its expression does not build with symbolic
        parameters.
    """
    b, c = cs.SX.sym("b"), cs.SX.sym("c")
    params, conds, pol = [], [], policy
    if symbolic:
        twin = policy.symbolic_twin()
        if twin is None:
            return None
        pol, syms, conds = twin
        params = list(syms)
    try:
        gamma = pol.gamma_expression(b, c, lambda gam: b + gam * c)
        bn = b + gamma * c
        bt = pol.guard(b, bn)
        rho = pol.guarantee
        sel = pol.selection_ratio
        decl = [pol.gamma_min, pol.gamma_max, pol.nominal, 0.0 if rho is None else rho, -1.0 if sel is None else sel]
        outs = [gamma, bn, bt] + [cs.SX(x) for x in decl] + [cs.SX(k) for k in conds]
        splits = [cs.SX(k) for k in pol.proof_cases(b, c)]
    except Exception:  # noqa: BLE001 - an expression that needs numeric parameters: not checkable
        if symbolic:
            return None
        raise
    names = ["gamma", "b_next", "b_t", "decl_gamma_min", "decl_gamma_max", "decl_nominal", "decl_rho", "decl_sel"]
    names += [f"cond_{k}" for k in range(len(conds))]
    ins = [b, c] + [syms[n] for n in params] if symbolic else [b, c]
    in_names = ["b", "c"] + [f"p_{n}" for n in params]
    f = cs.Function("policy", ins, outs, in_names, names)
    # the policy's proof cases, a Function of their own (their terms stay out of the hypotheses)
    split = cs.Function("policy_cases", ins, [cs.vertcat(*splits)], in_names, ["split"]) if splits else None
    return f, params, split


def _claims(what: str, o: dict, B, C, G2):
    """(extra hypotheses, claim) of ``what`` on the translated outputs ``o``."""
    import z3

    gam, bn, bt = o["gamma"][0], o["b_next"][0], o["b_t"][0]
    gmin, gmax, nom, rho, sel = (o[f"decl_{k}"][0] for k in ("gamma_min", "gamma_max", "nominal", "rho", "sel"))

    def ab(x):
        return z3.If(x >= 0, x, -x)

    if what == "range":
        return [], [z3.And(gam >= gmin, gam <= gmax, gam > 0, gam < 2)]
    if what == "ratio":
        # |b_next| >= rho |b|, b_next != 0 and b_t = b_next, as two queries that imply it
        # (b_t = b_next, and the promise for b_t): much easier for the solver than one
        return [B != 0], [bt == bn, z3.And(ab(bt) >= rho * ab(B), bt != 0)]
    # nearest: every gamma G2 in range whose b_t keeps the selection ratio is not nearer
    return ([G2 >= gmin, G2 <= gmax, ab(B + G2 * C) >= sel * ab(B)], [ab(gam - nom) <= ab(G2 - nom)])


def check(policy: sa.GainPolicy, what: str, *, symbolic: bool, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> dict:
    """Prove ``what`` ("range", "ratio", "nearest") for the policy alone (see the module doc).

    Parameters
    ----------
    policy : symadapt.GainPolicy
        The policy.
    what : str
        One of :data:`WHAT`.
    symbolic : bool
        Over the declared parameter domain (else at the instance's parameters).
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    dict
        ``status`` ("unsat" proved, "sat" refuted and confirmed, "unconfirmed", "unknown",
        "uncovered", "none" not applicable), ``detail``, ``counterexample`` (or None),
        ``seconds``.
    """
    import z3

    t0 = time.perf_counter()
    if what == "nearest" and policy.selection_ratio is None:
        return dict(status="none", detail="the policy declares no selection ratio", counterexample=None,
                    seconds=0.0)
    built = policy_function(policy, symbolic=symbolic)
    if built is None:
        why = "declares no parameters" if not policy.PARAMETERS else "needs numeric parameters"
        return dict(status="none", detail=f"parameter domain not checkable (the policy {why})", counterexample=None,
                    seconds=time.perf_counter() - t0)
    f, params, split = built
    key = (f.serialize(), what, timeout_ms)
    if key in _CACHE:
        return dict(_CACHE[key])
    B, C, G2 = z3.Reals("b c gamma_other")
    P = [z3.Real(p) for p in params]
    tr = to_z3(f, {"b": [B], "c": [C], **{f"p_{p}": [v] for p, v in zip(params, P, strict=True)}})
    o = tr.outputs
    conds = [o[k][0] == 1 for k in o if k.startswith("cond_")]
    extra, claims = _claims(what, o, B, C, G2)
    hyps = conds + extra + tr.side_conditions
    variables = [B, C] + P + ([G2] if what == "nearest" else [])
    # b c < 0: the line b_t(gamma) = b + gamma c crosses zero at a positive gamma (measured
    # the steadiest split for the solver)
    cases = [(B * C >= 0,), (B * C < 0,)]
    if split is not None and what == "ratio":
        # the ratio is also split on the policy's proof cases (for the bounded quotient of
        # SingularityAvoidingGain: about 1 s instead of a timeout over the parameter domain;
        # the range and the nearest gain are proved faster without them)
        inputs = {"b": [B], "c": [C], **{f"p_{p}": [v] for p, v in zip(params, P, strict=True)}}
        for term in to_z3(split, inputs).outputs["split"]:
            cases = [case + (branch,) for case in cases for branch in (term == 1, term != 1)]
    # a conjunction is proved conjunct by conjunct (the same statement; the solver is much
    # steadier on the parts)
    claims = [part for claim in claims for part in (claim.children() if z3.is_and(claim) else [claim])]
    for claim in claims:
        out = _prover.prove(hyps, claim, cases=cases, timeout_ms=timeout_ms, variables=variables, abstract=True)
        if out.status != "unsat":
            break
    where = "over the declared parameter domain" if symbolic else "at the instance's parameters"
    res = dict(status=out.status, detail=f"policy alone {where}: z3 {out.status}", counterexample=None,
               seconds=time.perf_counter() - t0)
    if out.status == "unsat":
        res["detail"] = f"policy alone {where}" + (f" ({', '.join(params)} free)" if symbolic else "")
    elif out.status == "sat":
        model = {k: float(v) for k, v in out.model.items()}
        ok, why = _recheck(policy, what, model, params)
        res.update(status="sat" if ok else "unconfirmed", counterexample=model,
                   detail=f"policy alone {where}: {why}")
    if res["status"] != "unknown":  # a timeout is not remembered: a later claim tries again
        _CACHE[key] = dict(res)
    return res


# results by (the policy Function's serialization, what, timeout): a policy is checked once
# per process, whatever the law, variant or d it sits in
_CACHE = Memo()


def _recheck(policy, what, model, params) -> tuple[bool, str]:
    """Re-evaluate a z3 model in double precision through the policy's Function (the instance
    at the model's parameters)."""
    inst = policy
    if params:
        fields = dataclasses.fields(policy) if dataclasses.is_dataclass(policy) else ()
        init = {f.name for f in fields if f.init}
        derived = {f.name for f in fields if not f.init}  # rho_test, quotient_floor: set from the others
        if not set(params) - derived <= init:
            return False, "z3 model at parameters " + _params(model, params) + " (policy not rebuildable)"
        try:
            inst = dataclasses.replace(policy, **{p: model[p] for p in params if p in init})
        except (sa.ValidationError, TypeError) as exc:
            return False, f"z3 model at {_params(model, params)}; rebuilding the policy failed: {exc}"
    f = policy_function(inst, symbolic=False)[0]
    r = {k.removeprefix("decl_"): float(v) for k, v in f(b=model["b"], c=model["c"]).items()}
    b, c, gam = model["b"], model["c"], r["gamma"]
    tol = RECHECK_RTOL * max(1.0, abs(b), abs(c))
    at = (_params(model, params) + "; ") if params else ""
    if what == "range":
        bad = not (r["gamma_min"] <= gam <= r["gamma_max"] and 0 < gam < 2)
        return bad, f"{at}b={b:.6g}, c={c:.6g}: gamma_t = {gam:.17g} outside [{r['gamma_min']:g}, {r['gamma_max']:g}]"
    if what == "ratio":
        short = r["rho"] * abs(b) - abs(r["b_next"])
        bad = short > tol or r["b_next"] == 0 or r["b_t"] != r["b_next"]
        return bad, (f"{at}b={b:.6g}, c={c:.6g}: gamma_t = {gam:.6g}, b + gamma_t c = {r['b_next']:.6g} "
                     f"(rho |b| = {r['rho'] * abs(b):.6g}), guarded b_t = {r['b_t']:.6g}")
    g2 = model["gamma_other"]
    nearer = abs(gam - r["nominal"]) - abs(g2 - r["nominal"])
    ok2 = r["gamma_min"] <= g2 <= r["gamma_max"] and abs(b + g2 * c) >= r["sel"] * abs(b) - tol
    return nearer > tol and ok2, (f"{at}b={b:.6g}, c={c:.6g}: gamma_t = {gam:.6g}, but gamma = {g2:.6g} keeps "
                                  f"|b_t| >= {r['sel']:.6g} |b| and is nearer to nominal {r['nominal']:g}")


def _params(model, params) -> str:
    return ", ".join(f"{p}={model[p]:.6g}" for p in params)


def verdict_of(results: list[dict]) -> tuple[str, str, dict | None]:
    """Combine the instance and domain results: ("proved" | "refuted" | "inconclusive" | "none", detail, cex)."""
    applicable = [r for r in results if r["status"] != "none"]
    for r in applicable:
        if r["status"] == "sat":
            return "refuted", r["detail"], r["counterexample"]
    if not applicable:
        return "none", "; ".join(r["detail"] for r in results), None
    if all(r["status"] == "unsat" for r in applicable):
        return "proved", "; ".join(r["detail"] for r in results), None
    return "inconclusive", "; ".join(r["detail"] for r in results), next(
        (r["counterexample"] for r in applicable if r["counterexample"]), None)
