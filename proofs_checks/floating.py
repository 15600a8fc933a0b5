"""(12) in IEEE-754 arithmetic: the guarantee as implemented, in binary64 and binary32.

Claims ``gain-12-fp64`` and ``gain-12-fp32``: for every finite b_{t-1} != 0 (subnormal
included) and every other input, the b_t the law stores satisfies b_t != 0 and
|b_t| >= rho |b_{t-1}| exactly (as real numbers), rho the policy's declared guarantee, and
|b_t| >= F(b_{t-1}), the floor the control's division is written with
(:meth:`symadapt.GainPolicy.accepted_floor`, when the policy has one), when
the step is evaluated in binary64 (CasADi, the double C build) or binary32 (the float C
build), with round-to-nearest-even and no fused multiply-add (``-ffp-contract=off``).

Two steps, both mechanical:

1. Structure (on the law's CasADi graph): the b component of ``estimate_next`` is exactly
   ``if_else(T, X, b_{t-1})`` with T = ``law.gain.accepts(b_{t-1}, X)`` rebuilt from the
   graph's own X (``casadi.is_equal`` to depth 64) and b_{t-1} the input. X, the b_t the
   update computed, is whatever the rest of the graph produces.
2. z3's floating-point theory on the guard's exact operation sequence
   (``law.gain.guard(b, X)`` as a CasADi Function, translated instruction by instruction:
   fpAdd/fpMul with RNE, fpNeg, fpLT/fpLEQ/fpEQ, If for ``if_else_zero``; constants rounded
   to the format, as the float build's f-suffixed literals are), for *every* value of X
   (NaN and infinities included) and every finite b != 0: the claim holds. So it holds for
   the X the graph computes, whatever rounding, underflow or overflow did to it.

|b_t| >= rho |b_{t-1}| is compared exactly: both sides converted (exactly) to a wider
format in which rho |b_{t-1}| is an exact product.
"""

from __future__ import annotations

import time
from fractions import Fraction

import casadi as cs
import numpy as np

import symadapt as sa
from symadapt.gain import declared_rho
from symadapt.symbolic._graph import UnsupportedOperationError, walk

from . import _prover, fpsearch
from ._common import gain_of
from .evidence import Finding, Method, Verdict, found

PRECISIONS = ("fp64", "fp32")
# z3 timeout of the floating-point query (ms): the binary64 proof takes about 30 s
FP_TIMEOUT_MS = 600_000
_CACHE: dict = {}


def _sort(precision: str):
    import z3

    return z3.Float64() if precision == "fp64" else z3.Float32()


def to_fp(f: cs.Function, inputs: dict, precision: str) -> dict:
    """Translate ``f`` to z3 floating-point terms (the operations a guard uses).

    Parameters
    ----------
    f : casadi.Function
        An SX Function.
    inputs : dict
        Input name -> list of z3 FP terms.
    precision : str
        "fp64" or "fp32"; constants are rounded to the format (round to nearest).

    Returns
    -------
    dict
        Output name -> list of z3 terms (FP, or Bool for a comparison).

    Raises
    ------
    UnsupportedOperationError
        An operation outside the translated set.
    """
    import z3

    S, rne = _sort(precision), z3.RNE()
    zero = z3.FPVal(0.0, S)

    def F(a):
        return z3.If(a, z3.FPVal(1.0, S), zero) if z3.is_bool(a) else a

    def Bo(a):
        return a if z3.is_bool(a) else z3.Not(z3.fpIsZero(a))

    def const(x: float):
        if precision == "fp32":
            with np.errstate(over="ignore"):
                x = float(np.float32(x))
        return z3.FPVal(x, S)

    table = {
        cs.OP_ADD: lambda a, b: z3.fpAdd(rne, F(a), F(b)),
        cs.OP_SUB: lambda a, b: z3.fpSub(rne, F(a), F(b)),
        cs.OP_MUL: lambda a, b: z3.fpMul(rne, F(a), F(b)),
        cs.OP_NEG: lambda a: z3.fpNeg(F(a)),
        cs.OP_FABS: lambda a: z3.fpAbs(F(a)),
        cs.OP_TWICE: lambda a: z3.fpAdd(rne, F(a), F(a)),
        cs.OP_LT: lambda a, b: z3.fpLT(F(a), F(b)),
        cs.OP_LE: lambda a, b: z3.fpLEQ(F(a), F(b)),
        cs.OP_EQ: lambda a, b: z3.fpEQ(F(a), F(b)),
        cs.OP_NE: lambda a, b: z3.Not(z3.fpEQ(F(a), F(b))),
        cs.OP_AND: lambda a, b: z3.And(Bo(a), Bo(b)),
        cs.OP_OR: lambda a, b: z3.Or(Bo(a), Bo(b)),
        cs.OP_NOT: lambda a: z3.Not(Bo(a)),
        cs.OP_IF_ELSE_ZERO: lambda c, a: z3.If(Bo(c), F(a), zero),
        cs.OP_ASSIGN: lambda a: a,
    }
    return {k: [F(x) for x in v] for k, v in walk(f, inputs, const=const, table=table, backend="z3 FP").items()}


def guard_structure(law: sa.EstimatorLaw) -> tuple[bool, str]:
    """Step 1: the law's b_t is ``if_else(law.gain.accepts(b_{t-1}, X), X, b_{t-1})``.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy that has an exact test.

    Returns
    -------
    ok : bool
    detail : str
    """
    f = law.casadi_function()
    ins = f.sx_in()
    bt = f.call(ins)[0][law.d]
    b_prev = ins[0][law.d]
    if bt.is_symbolic() or bt.is_constant() or bt.op() != cs.OP_ADD:
        return False, "b_t is not if_else(T, X, b_{t-1})"
    first, second = bt.dep(0), bt.dep(1)
    if first.op() != cs.OP_IF_ELSE_ZERO or second.op() != cs.OP_IF_ELSE_ZERO:
        return False, "b_t is not if_else(T, X, b_{t-1})"
    T, X = first.dep(0), first.dep(1)
    if not cs.is_equal(second.dep(1), b_prev, 1) or second.dep(0).op() != cs.OP_NOT or not cs.is_equal(
            second.dep(0).dep(0), T, 64):
        return False, "b_t is not if_else(T, X, b_{t-1}) with b_{t-1} the input"
    rebuilt = gain_of(law).accepts(b_prev, X)
    if rebuilt is None or not cs.is_equal(cs.SX(rebuilt), T, 64):
        return False, "the test of b_t is not law.gain.accepts(b_{t-1}, X)"
    return True, "b_t = if_else(accepts(b_{t-1}, X), X, b_{t-1}) (structure of the law's graph)"


def _wide(precision: str, rho: float):
    """A format wide enough that rho |b| is exact (significand: the format's plus rho's bits)."""
    import z3

    p = 53 if precision == "fp64" else 24
    fr = Fraction(rho)
    bits = max(1, fr.numerator.bit_length()) if fr.numerator else 1
    return z3.FPSort(13 if precision == "fp64" else 11, p + bits + 2)


def prove_guard(policy: sa.GainPolicy, precision: str, *, timeout_ms: int = FP_TIMEOUT_MS) -> dict:
    """Step 2: z3 FP on ``policy.guard(b, X)``: b finite, nonzero; X any value (cached).

    Parameters
    ----------
    policy : symadapt.GainPolicy
        A policy with an exact test.
    precision : str
        "fp64" or "fp32".
    timeout_ms : int
        z3 timeout.

    Returns
    -------
    dict
        ``status`` (z3's), ``model`` ({"b": float, "X": float} for sat), ``seconds``.
    """
    import z3

    b, X = cs.SX.sym("b"), cs.SX.sym("X")
    floor = policy.accepted_floor(b)
    outs = [policy.guard(b, X)] + ([] if floor is None else [floor])
    G = cs.Function("guard", [b, X], outs, ["b", "X"], ["b_t", "floor"][:len(outs)])
    rho = declared_rho(policy)
    key = (G.serialize(), precision, rho)
    if key in _CACHE:
        return _CACHE[key]
    t0 = time.perf_counter()
    S = _sort(precision)
    B, XV = z3.FP("b", S), z3.FP("X", S)
    terms = to_fp(G, {"b": [B], "X": [XV]}, precision)
    bt = terms["b_t"][0]
    W = _wide(precision, rho)
    rne = z3.RNE()
    lhs = z3.fpToFP(rne, z3.fpAbs(bt), W)
    exact_ratio = z3.fpGEQ(lhs, z3.fpMul(rne, z3.FPVal(rho, W), z3.fpToFP(rne, z3.fpAbs(B), W)))
    claim = z3.And(z3.Not(z3.fpIsZero(bt)), z3.Not(z3.fpIsNaN(bt)), exact_ratio)
    if "floor" in terms:  # the control's floor (GainPolicy.accepted_floor) is below |b_t|
        claim = z3.And(claim, z3.fpGEQ(z3.fpAbs(bt), terms["floor"][0]))
    # bit-blasted to SAT (the same decision as z3's QF_FP solver, measured about twice as fast here)
    s = z3.Then("simplify", "propagate-values", "fpa2bv", "simplify", "propagate-values", "bit-blast",
                "sat").solver()
    _prover.limit(s, timeout_ms)
    s.add(z3.Not(z3.fpIsZero(B)), z3.Not(z3.fpIsNaN(B)), z3.Not(z3.fpIsInf(B)), z3.Not(claim))
    r = s.check()
    if r == z3.unknown:
        _prover.stopped(s, timeout_ms)
    out = dict(status=str(r), model=None, seconds=time.perf_counter() - t0)
    if r == z3.sat:
        m = s.model()
        out["model"] = {k: _fp_value(m, v) for k, v in (("b", B), ("X", XV), ("b_t", bt))}
    if r != z3.unknown:  # a timeout is not remembered: a later claim tries again
        _CACHE[key] = out
    return out


def _fp_value(m, t) -> float:
    """The value of the FP term ``t`` in the z3 model ``m`` as a Python float (NaN, inf, -0 kept)."""
    import z3

    def true(e):
        return z3.is_true(m.eval(e, model_completion=True))

    if true(z3.fpIsNaN(t)):
        return float("nan")
    neg = true(z3.fpIsNegative(t))
    if true(z3.fpIsInf(t)):
        return float("-inf") if neg else float("inf")
    if true(z3.fpIsZero(t)):
        return -0.0 if neg else 0.0
    r = m.eval(z3.fpToReal(t), model_completion=True)
    return float(Fraction(r.numerator_as_long(), r.denominator_as_long()))


def _searched(law: sa.EstimatorLaw, precision: str, why: str) -> Finding:
    """The law's graph searched in the format (:mod:`proofs_checks.fpsearch`), not checkable when untranslatable."""
    try:
        return fpsearch.search(law, precision, why=why)
    except UnsupportedOperationError as exc:
        return found(time.perf_counter(), Method.NONE, Verdict.NOT_CHECKABLE, detail=f"{why}; {exc}")


def check(law: sa.EstimatorLaw, precision: str) -> Finding:
    """``gain-12-fp64`` / ``gain-12-fp32`` for ``law`` (module doc).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy.
    precision : str
        "fp64" or "fp32".

    Returns
    -------
    Finding
        PROVED (Method.FLOAT), REFUTED with the z3 FP model (re-checked through CasADi in
        binary64), INCONCLUSIVE on a timeout. When the policy has no exact test or the law's
        graph does not apply it to its b_t: the search of :mod:`proofs_checks.fpsearch`
        (REFUTED with a re-evaluated point, or HOLDS_NUMERICALLY).

    Raises
    ------
    symadapt.ValidationError
        A law without a gain policy (naming ``law``).
    """
    t0 = time.perf_counter()
    policy = gain_of(law)
    b, X = cs.SX.sym("b"), cs.SX.sym("X")
    if policy.accepts(b, X) is None:  # no proof applies: search the law's graph in the format
        return _searched(law, precision, "the policy has no exact floating-point test (GainPolicy.accepts)")
    ok, structure = guard_structure(law)
    if not ok:
        return _searched(law, precision, structure)
    try:
        out = prove_guard(policy, precision)
    except UnsupportedOperationError as exc:
        return found(t0, Method.NONE, Verdict.NOT_CHECKABLE, detail=str(exc))
    fmt = "binary64" if precision == "fp64" else "binary32"
    if out["status"] == "unsat":
        return found(t0, Method.FLOAT, Verdict.PROVED,
                     detail=f"{structure}; z3 {fmt}: for every finite b_(t-1) != 0 and every X (NaN, inf included) "
                     f"b_t != 0 and |b_t| >= {policy.guarantee:g} |b_(t-1)| exactly ({out['seconds']:.1f} s, cached)")
    if out["status"] == "sat":
        m = out["model"]
        how = "z3 model"
        if precision == "fp64":  # re-check through CasADi's own (binary64) evaluation, compared exactly
            b, X = cs.SX.sym("b"), cs.SX.sym("X")
            bt = float(cs.Function("guard", [b, X], [policy.guard(b, X)])(m["b"], m["X"]))
            rho = Fraction(declared_rho(policy))
            bad = bt != bt or bt == 0 or (abs(bt) != float("inf") and Fraction(abs(bt)) < rho * Fraction(abs(m["b"])))
            floor = policy.accepted_floor(b)
            if floor is not None:  # or the control's floor above |b_t|
                bad = bad or not abs(bt) >= float(cs.Function("floor", [b], [floor])(m["b"]))
            how = "z3 model, CasADi re-check " + ("confirms" if bad else "does NOT confirm")
            if not bad:
                return found(t0, Method.FLOAT, Verdict.INCONCLUSIVE, counterexample=m, detail=how)
        return found(t0, Method.FLOAT, Verdict.REFUTED, counterexample=m,
                     detail=f"{how} ({fmt}): b_(t-1) = {m['b']!r}, computed b_t = {m['X']!r} -> stored b_t = "
                     f"{m['b_t']!r}")
    return found(t0, Method.FLOAT, Verdict.INCONCLUSIVE, detail=f"z3 {fmt}: {out['status']}")
