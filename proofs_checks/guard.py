r"""(11), (12): the guard of the certainty-equivalence control is sound.

(11), :math:`u_t = b_t^{-1} [y^*_t - \theta_t^T \phi(x_t)]`, is undefined at :math:`b_t = 0`; the controller
divides by a guarded :math:`b_t` and raises the flag ``singular`` beside :math:`u_t`
(:func:`symadapt.law.terms.certainty_equivalence`). The claim ``controller-11`` is proved by
z3 on the :class:`symadapt.Controller`'s own step and init Functions (the graphs the
simulator, the generated C and python-control run), translated with
:func:`symadapt.symbolic.to_z3`. With the linear basis :math:`\phi(x) = x` (so :math:`\phi(x_t)` is the
free :math:`x_t`) and the law's own update, for every state, input, output, :math:`g_t \ge 0` and set-point:

.. math::

    \begin{aligned}
    &(i) && \mathrm{singular} = 1 \iff b_t = 0 \\
    &(ii) && \mathrm{singular} = 0 \implies u_t b_t = y^*_t - \theta_t^T \phi(x_t) \\
    &(iii) && \text{no divisor of the graph vanishes}
    \end{aligned}

with :math:`b_t` = ``estimate_next[d]`` and ``singular`` in {0, 1}: (ii) says that :math:`u_t` is (11),
exactly. And the same for the init Function (t = 0, no update) with the initial estimate. A guard
that also acts at some :math:`b_t \ne 0` breaks (i) or (ii): z3 finds the point, which is re-checked
in double precision through the same CasADi Function.

With actuator limits (:class:`symadapt.ActuatorLimits`, checked at :data:`LIMITS`) the
controller applies the limited value of (11), and (ii) becomes

.. math::

    \begin{aligned}
    &(ii') && \mathrm{singular} = 0 \implies u_t = \operatorname{clip}(q_t, L_t, H_t), \\
    &&& q_t b_t = y^*_t - \theta_t^T \phi(x_t), \\
    &&& L_t = \max(\mathrm{lo}, u_{t-1} - \mathrm{du\_max}), \\
    &&& H_t = \min(\mathrm{hi}, u_{t-1} + \mathrm{du\_max})
    \end{aligned}

(at t = 0: :math:`L_0 = \mathrm{lo}`, :math:`H_0 = \mathrm{hi}`), for every previous input :math:`u_{t-1} \in
[\mathrm{lo}, \mathrm{hi}]` (the previous
applied input, which the controller itself keeps in that range). The clip is stated without
dividing: :math:`u_t \in [L_t, H_t]` and :math:`u_t b_t = y^* - \theta^T \phi`, or :math:`u_t = L_t` with :math:`q_t
\le L_t`,
or :math:`u_t = H_t` with :math:`q_t \ge H_t` (the sign of :math:`b_t` decides the direction of each inequality).
The claims about the closed loop (the Theorem, (31)) assume the unlimited control; with
limits only this claim and the estimator's own claims ((27), (25), (12)) apply.
"""

from __future__ import annotations

import time

import numpy as np

import symadapt as sa
from symadapt.controller import CONTROLLER_INPUTS, FREE_INIT_INPUTS, FREE_INPUTS, INIT_INPUTS
from symadapt.symbolic import to_z3

from . import _prover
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


def _obligations(d: int, estimate, phi_x, u, singular, ystar, divisors, limits=None, u_prev=None):
    """The three parts (i)-(iii) as z3 claims, for the estimate at t and phi(x_t) ((ii') with ``limits``)."""
    import z3

    b, theta = estimate[d], estimate[:d]
    rhs = ystar - sum(t * p for t, p in zip(theta, phi_x, strict=True))  # y* - theta_t^T phi(x_t)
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


def _violation(d: int, outputs: dict, estimate, phi_x, u, singular, ystar, limits=None, u_prev=None) -> str | None:
    """Which of (i)-(iii) fails at a double-precision evaluation (``outputs`` of the
    Function, ``phi_x`` = phi(x_t) in double; a vanishing divisor or an argument outside
    the domain of sqrt or log shows as a non-finite output), or None."""
    bad = sorted(k for k, v in outputs.items() if not np.all(np.isfinite(v)))
    if bad:
        return f"non-finite {', '.join(bad)}"
    b = float(estimate[d])
    s = float(singular)
    if s not in (0.0, 1.0) or (s == 1.0) != (b == 0.0):
        return f"singular = {s:g} at b_t = {b:.3g}"
    lhs, rhs = float(u) * b, float(ystar) - float(np.dot(estimate[:d], phi_x))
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
# phi(x_t), u_t and the flag are among the inputs i and outputs o, symbolic or numeric alike).
# On the linear basis phi(x_t) = x_t; the free Functions take phi(x_t) as an input.
_FUNCTIONS = (
    ("step", "step_function", CONTROLLER_INPUTS,
     lambda i, o: (o["estimate_next"], o["x_next"], o["u_next"][0], o["singular"][0])),
    ("init", "init_function", INIT_INPUTS, lambda i, o: (i["estimate"], i["x"], o["u"][0], o["singular"][0])),
)
_FREE_FUNCTIONS = (
    ("step", "free_step_function", FREE_INPUTS,
     lambda i, o: (o["estimate_next"], i["phi_next"], o["u_next"][0], o["singular"][0])),
    ("init", "free_init_function", FREE_INIT_INPUTS,
     lambda i, o: (i["estimate"], i["phi"], o["u"][0], o["singular"][0])),
)


def check_guard(law: sa.EstimatorLaw, *, basis: sa.Basis | None = None,
                limits: sa.ActuatorLimits | None = LIMITS, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""Prove (i)-(iii) of the module doc on ``Controller(Basis.linear(d), law)``, or on every
    basis with ``basis``, and (i), (ii'), (iii) on the same controller with actuator limits.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law: its update and its control hook (default (11)) are in the Functions.
    basis : symadapt.Basis, optional
        A basis of the user's (a model file's). (i)-(iii) are then proved on the controller's
        free step (:attr:`symadapt.Controller.free_step_function`: :math:`\phi(x_{t-1})` and :math:`\phi(x_t)`
        free reals, the step the controller composes with :math:`\phi`), so they hold for every basis,
        and one more part on the basis itself: (iv) :math:`\phi(x)` is defined for every :math:`x` (its
        divisors nonzero, square-root arguments :math:`\ge 0`, logarithm arguments :math:`> 0`), with its
        transcendental functions abstracted (:func:`symadapt.symbolic.to_z3`,
        ``transcendental="abstract"``). Default: ``Basis.linear(d)``, :math:`\phi(x_t) = x_t`.
    limits : ActuatorLimits or None
        The limits of the second controller (default :data:`LIMITS`; None: the unlimited one only).
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Finding
        PROVED when every query is unsat; REFUTED by a z3 model confirmed through the CasADi
        Function (for (iv): :math:`\phi` non-finite there); INCONCLUSIVE otherwise (also when a model
        of (iv) relies on a value an abstracted function does not take).
    """
    t0 = time.perf_counter()
    d = law.d
    if basis is not None and (not isinstance(basis, sa.Basis) or basis.d != d):
        raise sa.ValidationError("basis", f"a symadapt.Basis with d = {d} functions (the law's)", basis)
    log = []
    on = ""
    if basis is not None:
        defined = _check_defined(t0, basis, log, timeout_ms)
        if isinstance(defined, Finding):
            return defined
        on = (f"; every basis (phi(x_{{t-1}}), phi(x_t) free in the controller's free step), and basis "
              f"{basis.name} (N = {basis.N}): (iv) phi(x) defined for every x{defined}")
    for lim in (None, limits) if limits is not None else (None,):
        ctrl = sa.Controller(basis if basis is not None else sa.Basis.linear(d), law, limits=lim)
        found_ = _check_controller(t0, d, ctrl, lim, log, timeout_ms, free=basis is not None)
        if found_ is not None:
            return found_
    with_limits = ("" if limits is None else
                   f"; with limits u in [{limits.lo:g}, {limits.hi:g}], |du| <= {limits.du_max:g}: (i), (ii') u_t = "
                   "clip((11), L_t, H_t) for u_{t-1} in [lo, hi], (iii)")
    return found(t0, Method.SMT, Verdict.PROVED,
                 detail="(i) singular iff b_t = 0, (ii) u_t b_t = y* - theta_t^T phi(x_t), (iii) divisors nonzero; "
                 f"step and init Functions{with_limits}{on}; {len(log)} queries")


def _check_defined(t0, basis: sa.Basis, log, timeout_ms) -> Finding | str:
    """(iv) on ``basis``: a Finding when it is not proved, else the detail's words on the abstraction."""
    import casadi as cs
    import z3

    x = cs.SX.sym("x", basis.N)
    phi = cs.Function("phi", [x], [basis.at(x)], ["x"], ["phi"])
    xs = [z3.Real(f"x_{k}") for k in range(basis.N)]
    tr = to_z3(phi, {"x": xs}, transcendental="abstract")
    parts = [(f"divisor {dv} nonzero", dv != 0) for dv in tr.divisors]
    parts += [(f"sqrt argument {a} >= 0", a >= 0) for a in tr.sqrt_args]
    parts += [(f"log argument {a} > 0", a > 0) for a in tr.log_args]
    for name, claim in parts:
        out = _prover.prove(tr.side_conditions, claim, timeout_ms=timeout_ms, variables=xs)
        log.append(f"basis: {name} {out.status}")
        if out.status == "unsat":
            continue
        if out.status != "sat":
            return found(t0, Method.SMT, Verdict.INCONCLUSIVE, detail="; ".join(log))
        point = [float(out.model[str(v)]) for v in xs]
        value = np.array(phi(point)).ravel()
        ok = bool(np.all(np.isfinite(value)))
        return found(t0, Method.SMT, Verdict.INCONCLUSIVE if ok else Verdict.REFUTED, counterexample={"x": point},
                     detail=f"basis {basis.name}: {name} fails: " + (
                         "z3 model not confirmed (it relies on a value of "
                         f"{', '.join(tr.abstracted)} the function may not take; phi = {value.tolist()} there)" if ok
                         else f"phi(x) = {value.tolist()} at x = {point}"))
    return (f" ({len(parts)} divisors and arguments; {', '.join(tr.abstracted)} as uninterpreted functions with "
            "their ranges)" if tr.abstracted else f" ({len(parts)} divisors and arguments)")


def _check_controller(t0, d, ctrl, limits, log, timeout_ms, *, free: bool = False) -> Finding | None:
    """The queries of one controller (None when all are unsat, else the REFUTED/INCONCLUSIVE finding);
    ``free``: on its free Functions (phi(x_t) an input) rather than on the linear basis."""
    tag = "" if limits is None else "limited "
    for where, attr, names, at in (_FREE_FUNCTIONS if free else _FUNCTIONS):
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
            out = _prover.prove(hyps, claim, timeout_ms=timeout_ms, variables=variables)
            log.append(f"{tag}{'free ' if free else ''}{where}: {name} {out.status}")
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
