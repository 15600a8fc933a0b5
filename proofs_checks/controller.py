"""(11), (12): the guard of the certainty-equivalence control is sound.

(11), u_t = b_t^{-1} [y*_t - theta_t^T phi(x_t)], is undefined at b_t = 0; the controller
divides by a guarded b_t and raises the flag ``singular`` beside u_t
(:func:`symadapt.law.terms.certainty_equivalence`). The claim ``controller-11`` is proved by
z3 on the :class:`symadapt.Controller`'s own step and init Functions (the graphs the
simulator, the generated C and python-control run), translated with
:func:`symadapt.symbolic.to_z3`. With the linear basis phi(x) = x (so phi(x_t) is the
free x_t) and the law's own update, for every state, input, output, g_t >= 0 and set-point:

    (i)   singular = 1  <=>  b_t = 0          (b_t = estimate_next[d]; singular in {0, 1})
    (ii)  singular = 0  =>   u_t b_t = y*_t - theta_t^T phi(x_t)   (u_t is (11), exactly)
    (iii) no divisor of the graph vanishes

and the same for the init Function (t = 0, no update) with the initial estimate. A guard
that also acts at some b_t != 0 breaks (i) or (ii): z3 finds the point, which is re-checked
in double precision through the same CasADi Function.

With actuator limits (:class:`symadapt.ActuatorLimits`, checked at :data:`LIMITS`) the
controller applies the limited value of (11), and (ii) becomes

    (ii') singular = 0  =>  u_t = clip(q_t, L_t, H_t),   q_t b_t = y*_t - theta_t^T phi(x_t),
          L_t = max(lo, u_{t-1} - du_max),  H_t = min(hi, u_{t-1} + du_max)

(at t = 0: L_0 = lo, H_0 = hi), for every previous input u_{t-1} in [lo, hi] (the previous
applied input, which the controller itself keeps in that range). The clip is stated without
dividing: u_t in [L_t, H_t] and u_t b_t = y* - theta^T phi, or u_t = L_t with q_t <= L_t,
or u_t = H_t with q_t >= H_t (the sign of b_t decides the direction of each inequality).
The claims about the closed loop (the Theorem, (31)) assume the unlimited control; with
limits only this claim and the estimator's own claims ((27), (25), (12)) apply.
"""

from __future__ import annotations

import time

import numpy as np

import symadapt as sa
from symadapt.controller import CONTROLLER_INPUTS, INIT_INPUTS
from symadapt.symbolic import to_z3

from . import _smt
from .evidence import Finding, Method, Verdict, found

# relative tolerance of the double re-check of u_t b_t = y* - theta^T phi (rounding only)
RECHECK_RTOL = 1e-9

#: the actuator limits (ii') is proved at: a range not symmetric about 0 and a rate limit
LIMITS = sa.ActuatorLimits(-2.0, 3.0, 0.5)


def _variables(f, names) -> dict[str, list]:
    """Fresh z3 reals for the inputs ``names`` of ``f`` (input ``estimate`` of length n -> estimate_1..n)."""
    import z3

    out = {}
    for i, name in enumerate(names):
        n = f.nnz_in(i)
        out[name] = [z3.Real(name if n == 1 else f"{name}_{k + 1}") for k in range(n)]
    return out


def _window(limits: sa.ActuatorLimits, u_prev):
    """[L_t, H_t] of (ii'): the range, narrowed by the rate limit around u_{t-1} (None at t = 0)."""
    import z3

    lo, hi = z3.RealVal(limits.lo), z3.RealVal(limits.hi)
    if u_prev is None or not np.isfinite(limits.du_max):
        return lo, hi
    down, up = u_prev - limits.du_max, u_prev + limits.du_max
    return z3.If(down > lo, down, lo), z3.If(up < hi, up, hi)


def _obligations(d: int, estimate, x, u, singular, ystar, divisors, limits=None, u_prev=None):
    """The three parts (i)-(iii) as z3 claims, for the estimate at t and x_t ((ii') with ``limits``)."""
    import z3

    b, theta = estimate[d], estimate[:d]
    rhs = ystar - sum(t * p for t, p in zip(theta, x, strict=True))  # phi(x_t) = x_t (linear basis)
    if limits is None:
        control = ("u_t b_t = y* - theta_t^T phi(x_t)", z3.Implies(singular == 0, u * b == rhs))
    else:
        lo, hi = _window(limits, u_prev)
        below = z3.Or(z3.And(b > 0, rhs <= lo * b), z3.And(b < 0, rhs >= lo * b))  # q_t <= L_t
        above = z3.Or(z3.And(b > 0, rhs >= hi * b), z3.And(b < 0, rhs <= hi * b))  # q_t >= H_t
        clip = z3.Or(z3.And(lo <= u, u <= hi, u * b == rhs), z3.And(u == lo, below), z3.And(u == hi, above))
        control = ("u_t = clip((11), L_t, H_t)", z3.Implies(singular == 0, clip))
    return [
        ("singular iff b_t = 0", z3.And(z3.Or(singular == 0, singular == 1), (singular == 1) == (b == 0))),
        control,
        ("divisors nonzero", z3.And(*[dv != 0 for dv in divisors]) if divisors else z3.BoolVal(True)),
    ]


def _violation(d: int, outputs: dict, estimate, x, u, singular, ystar, limits=None, u_prev=None) -> str | None:
    """Which of (i)-(iii) fails at a double-precision evaluation (``outputs`` of the
    Function; a vanishing divisor shows as a non-finite output), or None."""
    bad = sorted(k for k, v in outputs.items() if not np.all(np.isfinite(v)))
    if bad:
        return f"non-finite {', '.join(bad)}"
    b = float(estimate[d])
    s = float(singular)
    if s not in (0.0, 1.0) or (s == 1.0) != (b == 0.0):
        return f"singular = {s:g} at b_t = {b:.3g}"
    lhs, rhs = float(u) * b, float(ystar) - float(np.dot(estimate[:d], x))
    if s == 0.0 and limits is not None:
        lo, hi = limits.lo, limits.hi
        if u_prev is not None:
            lo, hi = max(lo, float(u_prev) - limits.du_max), min(hi, float(u_prev) + limits.du_max)
        want = min(max(rhs / b, lo), hi)
        if abs(float(u) - want) > RECHECK_RTOL * max(abs(want), 1.0):
            return f"u_t = {float(u):.6g} but clip((11), {lo:.6g}, {hi:.6g}) = {want:.6g} at b_t = {b:.3g}"
        return None
    if s == 0.0 and abs(lhs - rhs) > RECHECK_RTOL * max(abs(lhs), abs(rhs)):
        return f"u_t b_t = {lhs:.6g} but y* - theta_t^T phi(x_t) = {rhs:.6g} at b_t = {b:.3g}"
    return None


# The two Functions: (name, Controller attribute, input names, and where the estimate at t,
# x_t, u_t and the flag are among the inputs i and outputs o, symbolic or numeric alike)
_FUNCTIONS = (
    ("step", "step_function", CONTROLLER_INPUTS,
     lambda i, o: (o["estimate_next"], o["x_next"], o["u_next"][0], o["singular"][0])),
    ("init", "init_function", INIT_INPUTS, lambda i, o: (i["estimate"], i["x"], o["u"][0], o["singular"][0])),
)


def check_guard(law: sa.EstimatorLaw, *, limits: sa.ActuatorLimits | None = LIMITS,
                timeout_ms: int = _smt.QUERY_TIMEOUT_MS) -> Finding:
    """Prove (i)-(iii) of the module doc on ``Controller(Basis.linear(d), law)``, and (i), (ii'), (iii)
    on the same controller with actuator limits.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law: its update and its control hook (default (11)) are in the Functions.
    limits : ActuatorLimits or None
        The limits of the second controller (default :data:`LIMITS`; None: the unlimited one only).
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Finding
        PROVED when the 6 queries (3 parts x step, init) of each controller are unsat;
        REFUTED by a z3 model confirmed through the CasADi Function; INCONCLUSIVE otherwise.
    """
    t0 = time.perf_counter()
    d = law.d
    log = []
    for lim in (None, limits) if limits is not None else (None,):
        ctrl = sa.Controller(sa.Basis.linear(d), law, limits=lim)
        found_ = _check_controller(t0, d, ctrl, lim, log, timeout_ms)
        if found_ is not None:
            return found_
    with_limits = ("" if limits is None else
                   f"; with limits u in [{limits.lo:g}, {limits.hi:g}], |du| <= {limits.du_max:g}: (i), (ii') u_t = "
                   "clip((11), L_t, H_t) for u_{t-1} in [lo, hi], (iii)")
    return found(t0, Method.SMT, Verdict.PROVED,
                 detail="(i) singular iff b_t = 0, (ii) u_t b_t = y* - theta_t^T phi(x_t), (iii) divisors nonzero; "
                 f"step and init Functions{with_limits}; {len(log)} queries")


def _check_controller(t0, d, ctrl, limits, log, timeout_ms) -> Finding | None:
    """The queries of one controller (None when all are unsat, else the REFUTED/INCONCLUSIVE finding)."""
    tag = "" if limits is None else "limited "
    for where, attr, names, at in _FUNCTIONS:
        f = getattr(ctrl, attr)
        ins = _variables(f, names)
        tr = to_z3(f, ins)
        hyps = ([ins["g"][0] >= 0] if "g" in ins else []) + tr.side_conditions
        u_prev = ins["u"][0] if where == "step" else None
        if limits is not None and u_prev is not None:
            hyps += [u_prev >= limits.lo, u_prev <= limits.hi]  # the previous applied input
        variables = [v for vs in ins.values() for v in vs]
        for name, claim in _obligations(d, *at(ins, tr.outputs), ins["ystar_next"][0], tr.divisors,
                                        limits, u_prev):
            out = _smt.prove(hyps, claim, timeout_ms=timeout_ms, variables=variables)
            log.append(f"{tag}{where}: {name} {out.status}")
            if out.status == "unsat":
                continue
            if out.status != "sat":
                return found(t0, Method.SMT, Verdict.INCONCLUSIVE, detail="; ".join(log))
            model = {k: float(v) for k, v in out.model.items()}
            point = {n: np.array([model[str(v)] for v in vs]) for n, vs in ins.items()}
            r = {k: np.array(v).ravel() for k, v in f(**point).items()}
            why = _violation(d, r, *at(point, r), point["ystar_next"][0], limits,
                             point["u"][0] if u_prev is not None else None)
            return found(t0, Method.SMT, Verdict.REFUTED if why else Verdict.INCONCLUSIVE,
                         counterexample={n: v.tolist() for n, v in point.items()},
                         detail=f"{tag}{where}: {name} fails: " + (why or "z3 model not confirmed by CasADi"))
    return None
