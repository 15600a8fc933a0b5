"""(5) / (A1): the sector bound ||phi(x)||_2 <= k1 ||x||_2 + k0, and the growth condition
(C1) (linear growth) against (C2) (growth like ||x||^beta, beta > 1).

:func:`sector_constants` works on the basis's own CasADi expression:

1. symbolic growth (sympy, N = 1): beta = lim log|phi_i(x)| / log|x| for x -> +-inf, from
   the sympy translation of ``basis.function``;
2. numeric constants: ||phi|| sampled on rays (axes, diagonals and seeded random
   directions) at geometric radii up to R_MAX; k1 = sup of ||phi||/||x|| on the outer
   decade, k0 = sup of (||phi|| - k1 ||x||)+ over every sample, then both rounded up;
3. proof: for bases whose graph z3 can take (rational functions), z3 proves the bound
   with the rounded constants for all x (verdict "proved"); otherwise the samples plus an
   adversarial maximization (scipy) of ||phi|| - k1||x|| - k0 give "holds numerically".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

import symadapt as sa
from symadapt.symbolic import UnsupportedOperationError, to_sympy, to_z3

from .evidence import Finding, Method, Verdict, found

R_MAX = 1e6
# growth exponents up to 1 + BETA_TOL count as linear (C1) in the numeric estimate
BETA_TOL = 0.05
N_DIRECTIONS = 64
# radii per ray, geometric from 1e-3 to R_MAX: dense enough to resolve oscillating bases
# (e.g. y sin y, whose peaks set k1) on the outer decade
N_RADII_1D = 200_001
N_RADII = 2_001
# relative rounding allowance of the numeric comparison ||phi|| <= k1||x|| + k0
ADV_TOL = 1e-12
REFINE_ROUNDS = 4


@dataclass(frozen=True)
class SectorConstants:
    """The constants of (5) for a basis, its growth, and the evidence.

    Attributes
    ----------
    k0, k1 : float or None
        The constants of (5) (None when no finite k1 exists).
    beta : float
        The growth exponent estimated from samples.
    beta_symbolic : float or None
        The growth exponent from sympy limits (N = 1), when decided.
    condition : str
        "C1" (linear growth, (5) holds) or "C2" (faster than linear: (5) fails).
    evidence : Finding
        What establishes the constants (z3 proof, samples, symbolic growth).
    """

    k0: float | None
    k1: float | None
    beta: float
    beta_symbolic: float | None
    condition: str
    evidence: Finding


def _round_up(x: float, digits: int = 3) -> float:
    if x <= 0:
        return 0.0
    e = math.floor(math.log10(x)) - digits + 1
    return math.ceil(x / 10**e) * 10**e


def _directions(N: int, seed: int) -> np.ndarray:
    if N == 1:
        return np.array([[1.0], [-1.0]])
    rng = np.random.default_rng(seed)
    eye = np.eye(N)
    dirs = [eye, -eye, np.ones((1, N)) / math.sqrt(N), -np.ones((1, N)) / math.sqrt(N)]
    r = rng.normal(size=(N_DIRECTIONS, N))
    dirs.append(r / np.linalg.norm(r, axis=1, keepdims=True))
    return np.vstack(dirs)


def _symbolic_beta(basis: sa.Basis) -> float | None:
    if basis.N != 1:
        return None
    import sympy as sp

    try:
        phi = to_sympy(basis.function)["phi"]
    except UnsupportedOperationError:
        return None
    x = sp.Symbol("x_0", real=True)
    beta = 0.0
    for comp in phi:
        comp = sp.piecewise_fold(comp)
        for lim in (sp.oo, -sp.oo):
            try:
                val = sp.limit(sp.log(sp.Abs(comp)) / sp.log(sp.Abs(x)), x, lim)
            except Exception:  # sympy could not decide: leave it to the numeric estimate
                return None
            if val.is_finite is not True:
                return None
            beta = max(beta, float(val))
    return beta


def _z3_prove(basis: sa.Basis, k1: float, k0: float, timeout_ms: int = 5000) -> str:
    import z3

    from ._smt import rational

    X = [z3.Real(f"x{i + 1}") for i in range(basis.N)]
    try:
        tr = to_z3(basis.function, {"x": X})
    except UnsupportedOperationError:
        return "unsupported"
    phi = tr.outputs["phi"]
    r = z3.Real("r")  # r = ||x||
    s = z3.Solver()
    s.set("timeout", timeout_ms)
    lhs = sum(p * p for p in phi)
    rhs = rational(k1) * r + rational(k0)
    s.add(r >= 0, r * r == sum(x * x for x in X), *tr.side_conditions, *[dv != 0 for dv in tr.divisors])
    s.add(z3.Not(lhs <= rhs * rhs))
    res = s.check()
    # divisors: a zero divisor would make phi undefined; prove none can vanish
    s2 = z3.Solver()
    s2.set("timeout", timeout_ms)
    s2.add(z3.Or([dv == 0 for dv in tr.divisors]) if tr.divisors else z3.BoolVal(False))
    return "proved" if res == z3.unsat and s2.check() == z3.unsat else str(res)


def sector_constants(basis: sa.Basis, *, seed: int = 0, prove: bool = True) -> SectorConstants:
    """k0, k1 of (5) for ``basis``, the growth exponent and the evidence (see module doc).

    Parameters
    ----------
    basis : symadapt.Basis
        The basis (its own CasADi expression).
    seed : int
        Seed of the random sampling directions.
    prove : bool
        Ask z3 for a proof of the rounded bound (else samples and local search only).

    Returns
    -------
    SectorConstants

    Raises
    ------
    symadapt.ParameterTypeError
        ``basis`` is not a Basis.
    """
    if not isinstance(basis, sa.Basis):
        raise sa.ParameterTypeError("basis", "a symadapt.Basis", basis)
    t0 = time.perf_counter()
    N = basis.N
    dirs = _directions(N, seed)
    radii = np.geomspace(1e-3, R_MAX, N_RADII_1D if N == 1 else N_RADII)
    pts = (dirs[:, None, :] * radii[None, :, None]).reshape(-1, N)
    pts = np.vstack([np.zeros((1, N)), pts])
    F = basis.function.map(pts.shape[0])
    vals = np.array(F(pts.T)).T
    nphi = np.linalg.norm(vals, axis=1)
    nx = np.linalg.norm(pts, axis=1)
    finite = np.isfinite(nphi)
    # growth exponent from the outer two decades: slope of log max||phi|| against log r
    per_r = nphi[1:].reshape(dirs.shape[0], radii.size).max(axis=0)
    sel = radii >= R_MAX / 100
    with np.errstate(divide="ignore"):
        lg = np.log(np.maximum(per_r[sel], 1e-300))
    beta = float(np.polyfit(np.log(radii[sel]), lg, 1)[0]) if np.all(np.isfinite(lg)) else float("inf")
    beta_sym = _symbolic_beta(basis)
    linear = (beta_sym <= 1.0) if beta_sym is not None else (beta <= 1 + BETA_TOL)
    if not finite.all():
        ev = found(t0, Method.SAMPLING, Verdict.VIOLATED_NUMERICALLY, detail="phi not finite at some sample")
        return SectorConstants(None, None, beta, beta_sym, "C2", ev)
    if not linear:
        ev = found(
            t0,
            Method.SYMBOLIC if beta_sym is not None else Method.SAMPLING,
            Verdict.REFUTED if beta_sym is not None else Verdict.VIOLATED_NUMERICALLY,
            margin=-(beta - 1),
            samples=int(pts.shape[0]),
            detail=f"growth exponent {beta_sym if beta_sym is not None else beta:.3g} > 1: (C2), no finite k1",
        )
        return SectorConstants(None, None, beta, beta_sym, "C2", ev)
    outer = nx >= R_MAX / 10
    k1 = _round_up(float(np.max(nphi[outer] / nx[outer])))
    k0 = _round_up(float(np.max(np.maximum(nphi - k1 * nx, 0.0))))
    # refine: a point found by the adversarial search that violates the bound raises k1
    # (if it lies on the outer decade) or k0, and the search runs again (REFINE_ROUNDS)
    for _ in range(REFINE_ROUNDS):
        worst, xw = _adversarial(basis, k1, k0, pts[np.argsort(nphi - k1 * nx)[-5:]])
        if worst <= ADV_TOL:
            break
        pw = float(np.linalg.norm(np.array(basis.function(xw)).ravel()))
        nw = float(np.linalg.norm(xw))
        if nw >= R_MAX / 10:
            k1 = _round_up(max(k1, pw / nw) * (1 + 1e-9))
        else:
            k0 = _round_up(max(k0, pw - k1 * nw) * (1 + 1e-9))
    status = _z3_prove(basis, k1, k0) if prove else "skipped"
    if status == "proved":
        ev = found(t0, Method.SMT, Verdict.PROVED, margin=-worst, samples=int(pts.shape[0]),
                   detail=f"k1={k1:g}, k0={k0:g}, beta={beta_sym if beta_sym is not None else beta:.3g}; "
                   "z3 proof for all x")
    else:
        ok = worst <= ADV_TOL
        ev = found(t0, Method.SAMPLING, Verdict.HOLDS_NUMERICALLY if ok else Verdict.VIOLATED_NUMERICALLY,
                   margin=-worst, samples=int(pts.shape[0]),
                   detail=f"k1={k1:g}, k0={k0:g}, beta={beta:.3g}; z3 {status}; radii to {R_MAX:g}")
    return SectorConstants(k0, k1, beta, beta_sym, "C1", ev)


def _adversarial(basis, k1, k0, starts) -> float:
    """max of (||phi(x)|| - k1||x|| - k0) / (1 + ||x||) found by local search (Nelder-Mead)
    from the worst samples (relative, so double rounding at large ||x|| stays ~1e-16)."""
    from scipy.optimize import minimize

    f = basis.function

    def neg(x):
        nx = float(np.linalg.norm(x))
        return -(float(np.linalg.norm(np.array(f(x)).ravel())) - k1 * nx - k0) / (1.0 + nx)

    best, xbest = -np.inf, None
    for x0 in starts:
        r = minimize(neg, x0, method="Nelder-Mead", options=dict(maxiter=200, xatol=1e-9, fatol=1e-12))
        if -r.fun > best:
            best, xbest = -r.fun, r.x
    return float(best), xbest
