r"""(12) in IEEE-754 arithmetic for a law whose :math:`b_t` is not guarded: a directed counterexample search.

``gain-12-fp64`` / ``gain-12-fp32`` prove (12) in floating point for a law whose stored :math:`b_t` is
``if_else(accepts(b_{t-1}, X), X, b_{t-1})`` (:mod:`proofs_checks.floating`). A law without that
structure (no exact test, or a graph that stores the computed :math:`b_t` as it is) is searched here for
a point where, evaluated in binary64 (the law's CasADi Function, as the double C build) or
binary32 (the law's graph evaluated operation by operation in numpy float32, constants rounded
to float, as the float C build), every input is finite, :math:`b_{t-1} \ne 0`, every entry of the new
estimate is finite (no overflow, which the package reports), and

.. math::

    b_t = 0 \quad \text{or} \quad |b_t| < \rho |b_{t-1}| \qquad \text{(compared exactly, as rationals)},

:math:`\rho` the policy's declared guarantee (0 when it declares none: then only :math:`b_t = 0` counts).

The points (``SEARCH_POINTS``, from a fixed seed) are directed at the cases rounding breaks:
the step :math:`f_0 / \|w\|^2` underflowing while :math:`u_{t-1}` is large and :math:`b_{t-1}` tiny (:math:`y_t` chosen
so
that the nominal :math:`b_t` is small: the policy must act, and its edge is computed from an
underflowed :math:`c_t`), the point of the issue that found it
(``AdaptiveLaw(1).step([0, -4.656722275298281e-222, 0, 0], [0, 9.427873023407259e101], 0,
-2.043703025785041e-120)`` without the guard), and inputs with independent random exponents
over the whole range of the format. A point found refutes the claim after it is re-evaluated:
in binary64 through ``law.step`` (CasADi's own evaluation), in binary32 through the same
operation-by-operation evaluation on that one point. No point found is "holds numerically"
on that many points: a search, not a proof.
"""

from __future__ import annotations

import time
from fractions import Fraction

import casadi as cs
import numpy as np

import symadapt as sa
from symadapt.gain import declared_rho
from symadapt.symbolic._graph import walk

from ._common import full_state, gain_of
from .evidence import Finding, Method, Verdict, found

#: points per precision (half directed at underflow of the step, half random exponents)
SEARCH_POINTS = 20_000
SEED = 20_221
#: the point of the issue: a tiny b_{t-1}, a large u_{t-1}, f0 / ||w||^2 below the normal range
ISSUE_POINT = dict(theta=0.0, b=-4.656722275298281e-222, D=0.0, eps=0.0, phi=0.0, u=9.427873023407259e101, g=0.0,
                   y=-2.043703025785041e-120)


def _float32_table():
    f = np.float32

    def b(a):
        return np.asarray(a) != 0

    def where(c, a):
        return np.where(b(c), a, f(0)).astype(f)

    return {
        cs.OP_ADD: lambda a, c: f(a) + f(c),
        cs.OP_SUB: lambda a, c: f(a) - f(c),
        cs.OP_MUL: lambda a, c: f(a) * f(c),
        cs.OP_DIV: lambda a, c: f(a) / f(c),
        cs.OP_NEG: lambda a: -f(a),
        cs.OP_SQ: lambda a: f(a) * f(a),
        cs.OP_TWICE: lambda a: f(a) + f(a),
        cs.OP_INV: lambda a: f(1) / f(a),
        cs.OP_SQRT: lambda a: np.sqrt(f(a)),
        cs.OP_FABS: lambda a: np.abs(f(a)),
        cs.OP_SIGN: lambda a: np.sign(f(a)),
        cs.OP_FMIN: lambda a, c: np.fmin(f(a), f(c)),
        cs.OP_FMAX: lambda a, c: np.fmax(f(a), f(c)),
        cs.OP_COPYSIGN: lambda a, c: np.copysign(f(a), f(c)),
        cs.OP_LT: lambda a, c: (f(a) < f(c)).astype(f),
        cs.OP_LE: lambda a, c: (f(a) <= f(c)).astype(f),
        cs.OP_EQ: lambda a, c: (f(a) == f(c)).astype(f),
        cs.OP_NE: lambda a, c: (f(a) != f(c)).astype(f),
        cs.OP_AND: lambda a, c: (b(a) & b(c)).astype(f),
        cs.OP_OR: lambda a, c: (b(a) | b(c)).astype(f),
        cs.OP_NOT: lambda a: (~b(a)).astype(f),
        cs.OP_IF_ELSE_ZERO: where,
        cs.OP_ASSIGN: lambda a: a,
    }


def evaluate(law: sa.EstimatorLaw, precision: str, est, chi, g, y) -> np.ndarray:
    """The new estimates of ``law`` at n points, in binary64 (CasADi) or binary32 (operation by operation).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law whose graph uses the operations of :func:`_float32_table` (binary32).
    precision : str
        "fp64" or "fp32" (inputs rounded to float first).
    est, chi : numpy.ndarray
        (n, law.n_estimate) and (n, d + 1).
    g, y : numpy.ndarray
        (n,).

    Returns
    -------
    numpy.ndarray
        (n, law.n_estimate), float64 holding the values of the format.

    Raises
    ------
    symadapt.symbolic.UnsupportedOperationError
        (binary32) An operation outside the table.
    """
    f = law.casadi_function()
    n = len(g)
    with np.errstate(all="ignore"):
        if precision == "fp64":
            res = f.map(n)(est.T, chi.T, g[None, :], y[None, :])[0]
            return np.array(res).T
        f32 = np.float32
        ins = {"estimate": [est[:, i].astype(f32) for i in range(est.shape[1])],
               "chi": [chi[:, i].astype(f32) for i in range(chi.shape[1])], "g": [g.astype(f32)], "y": [y.astype(f32)]}
        table = _float32_table()

        def const(x):
            return np.full(n, np.float32(x), dtype=f32)

        out = walk(f, ins, const=const, table=table, backend="numpy float32")["estimate_next"]
    return np.stack([np.broadcast_to(np.asarray(v, dtype=f32), (n,)).astype(np.float64) for v in out], axis=1)


def points(law: sa.EstimatorLaw, precision: str, n: int = SEARCH_POINTS, seed: int = SEED):
    """The search points (module doc): (est, chi, g, y) arrays of n rows, values of the format."""
    rng = np.random.default_rng(seed)
    d = law.d
    lo, hi = (-1074, 1023) if precision == "fp64" else (-149, 127)
    half = n // 2

    def sgn(size):
        return rng.choice([-1.0, 1.0], size)

    def mant(size):
        return rng.uniform(1.0, 2.0, size)

    # directed: b tiny, u large, y = r b u (the nominal b_t = y / u is r b: the policy acts for |r| < rho)
    kb = rng.integers(lo, lo // 4, half)
    ku = rng.integers(hi // 4, hi - 2, half)
    b = sgn(half) * mant(half) * np.exp2(kb.astype(float))
    u = sgn(half) * mant(half) * np.exp2(ku.astype(float))
    r = rng.choice([0.0, 1e-3, -1e-3, 0.1, -0.1, 0.5, -0.5, 1.5, -1.5, 2.0, 3.0, -3.0], half)
    r = r * rng.uniform(0.5, 1.5, half)
    with np.errstate(all="ignore"):
        y = r * b * u
    theta = np.zeros((half, d))
    phi = np.zeros((half, d))
    some = rng.random(half) < 0.3  # a third with small theta, phi (the model output dominated by b u)
    theta[some] = rng.uniform(-1, 1, (int(some.sum()), d)) * 1e-3
    phi[some] = rng.uniform(-1, 1, (int(some.sum()), d)) * np.abs(y[some])[:, None]
    g = np.where(rng.random(half) < 0.5, 0.0, rng.uniform(0, 1, half))
    D = np.where(rng.random(half) < 0.7, 0.0, np.abs(y) * rng.uniform(0, 0.5, half))
    eps = np.where(rng.random(half) < 0.7, 0.0, np.abs(y) * rng.uniform(0, 0.5, half))
    dir_est = np.column_stack([theta, b, D, eps])
    dir_chi = np.column_stack([phi, u])
    # random exponents over the whole range, each input independent
    m = n - half - 1

    def wide(size):
        return sgn(size) * mant(size) * np.exp2(rng.integers(lo, hi - 1, size).astype(float))

    rnd_est = np.column_stack([wide((m, d)), wide(m), np.abs(wide(m)) * (rng.random(m) < 0.5),
                               np.abs(wide(m)) * (rng.random(m) < 0.5)])
    rnd_chi = np.column_stack([wide((m, d)) * (rng.random((m, d)) < 0.7), wide(m)])
    p = ISSUE_POINT
    est = np.vstack([[[p["theta"]] * d + [p["b"], p["D"], p["eps"]]], dir_est, rnd_est])
    chi = np.vstack([[[p["phi"]] * d + [p["u"]]], dir_chi, rnd_chi])
    gg = np.concatenate([[p["g"]], g, np.abs(wide(m)) * (rng.random(m) < 0.7)])
    yy = np.concatenate([[p["y"]], y, wide(m)])
    if precision == "fp32":
        with np.errstate(all="ignore"):
            est, chi, gg, yy = (a.astype(np.float32).astype(np.float64) for a in (est, chi, gg, yy))
    return full_state(law, est), chi, gg, yy


def _bad(b_prev: float, b_t: float, rho: Fraction) -> bool:
    """b_t = 0 or |b_t| < rho |b_{t-1}|, exactly."""
    return b_t == 0 or Fraction(abs(b_t)) < rho * Fraction(abs(b_prev))


def search(law: sa.EstimatorLaw, precision: str, *, why: str, n: int = SEARCH_POINTS, seed: int = SEED) -> Finding:
    """The search of the module doc for ``law`` in ``precision``; ``why`` the reason no proof applies.

    Returns
    -------
    Finding
        REFUTED (Method.FLOAT_SEARCH) with the first point found, re-evaluated; else
        HOLDS_NUMERICALLY on the points searched.
    """
    t0 = time.perf_counter()
    policy = gain_of(law)
    rho = Fraction(declared_rho(policy))
    d = law.d
    est, chi, g, y = points(law, precision, n, seed)
    finite_in = np.isfinite(est).all(axis=1) & np.isfinite(chi).all(axis=1) & np.isfinite(g) & np.isfinite(y)
    nxt = evaluate(law, precision, est, chi, g, y)
    with np.errstate(all="ignore"):
        ok = finite_in & (g >= 0) & (est[:, d] != 0) & np.isfinite(nxt).all(axis=1)
        # a float pre-filter, generous by a factor 2, then the exact comparison
        cand = np.flatnonzero(ok & ((nxt[:, d] == 0) | (np.abs(nxt[:, d]) < 2 * float(rho) * np.abs(est[:, d]))))
    fmt = "binary64" if precision == "fp64" else "binary32"
    for k in cand:
        if not _bad(est[k, d], nxt[k, d], rho):
            continue
        point = dict(estimate=[float(v) for v in est[k]], chi=[float(v) for v in chi[k]], g=float(g[k]),
                     y=float(y[k]))
        if precision == "fp64":  # CasADi's own evaluation through the public step
            b_t = float(law.step(point["estimate"], point["chi"], point["g"], point["y"]).estimate[d])
            how = "law.step (CasADi, binary64)"
        else:
            one = [np.asarray([v]) for v in (est[k], chi[k])]
            b_t = float(evaluate(law, precision, one[0], one[1], np.asarray([g[k]]), np.asarray([y[k]]))[0, d])
            how = "the graph in binary32, operation by operation"
        if not _bad(point["estimate"][d], b_t, rho):
            continue
        ratio = abs(b_t) / abs(point["estimate"][d])
        point.update(b=point["estimate"][d], b_t=b_t, ratio=ratio)
        broken = "b_t = 0" if b_t == 0 else f"|b_t|/|b_(t-1)| = {ratio:.6g} < {float(rho):g}"
        return found(t0, Method.FLOAT_SEARCH, Verdict.REFUTED, counterexample=point, samples=int(k) + 1,
                     detail=f"{why}; searched in {fmt}: b_(t-1) = {point['b']!r} -> b_t = {b_t!r}, {broken} "
                     f"(re-checked by {how}; point {k + 1} of the search)")
    claim = "b_t = 0" + (f" or |b_t| < {float(rho):g} |b_(t-1)|" if rho else "")
    return found(t0, Method.FLOAT_SEARCH, Verdict.HOLDS_NUMERICALLY, samples=int(ok.sum()),
                 detail=f"{why}; no {claim} among {int(ok.sum())} finite points of {n} searched in {fmt} "
                 f"(underflow-directed and random exponents, seed {seed}; a search, not a proof)")
