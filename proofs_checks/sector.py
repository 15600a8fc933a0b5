r"""(5) / (A1): the sector bound :math:`\|\phi(x)\|_2 \le k_1 \|x\|_2 + k_0`, and the growth condition
(C1) (linear growth) against (C2) (growth like :math:`\|x\|^\beta`, :math:`\beta > 1`).

:func:`sector_constants` works on the basis's own CasADi expression:

1. growth, (C1) or (C2), by the rule of :mod:`symadapt.growth` (the one the loop entry
   points warn by): symbolic growth (sympy, N = 1), :math:`\beta = \lim_{x \to \pm\infty} \log|\phi_i(x)| / \log|x|`,
   else the numeric slope over the outer two decades of the samples below;
2. numeric constants: :math:`\|\phi\|` sampled on rays (axes, diagonals and seeded random
   directions) at geometric radii up to :data:`R_MAX`; :math:`k_1 = \sup \|\phi\| / \|x\|` on the outer
   decade, :math:`k_0 = \sup\, (\|\phi\| - k_1 \|x\|)_+` over every sample, then both rounded up;
3. proof: z3 proves the bound with the rounded constants for all x (verdict "proved"),
   on the basis's graph with its transcendental functions abstracted (sin, tanh, ... as
   uninterpreted functions bounded by their ranges: ``to_z3(transcendental="abstract")``,
   sound for a proof: :math:`\sin x` or :math:`x \sin x` is proved that way, a bound that needs more of the
   function than its range and its value at 0 may not be); otherwise the samples plus an
   adversarial maximization (scipy) of :math:`\|\phi\| - k_1 \|x\| - k_0` give "holds numerically".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

import symadapt as sa
from symadapt import growth as _growth
from symadapt.symbolic import UnsupportedOperationError, to_z3

from .evidence import Finding, Method, Verdict, found

# the sampling and the growth rule (C1)/(C2) are symadapt's (symadapt.growth), so that the
# warning of the loop entry points and these checks decide alike
R_MAX = _growth.R_MAX
BETA_TOL = _growth.BETA_TOL
N_DIRECTIONS = _growth.N_DIRECTIONS
N_RADII_1D = _growth.N_RADII_1D
N_RADII = _growth.N_RADII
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
    condition : symadapt.growth.Condition
        C1 (linear growth, (5) holds) or C2 (faster than linear: (5) fails); compares
        equal to the strings "C1" and "C2". Decided by :func:`symadapt.growth.measure_growth`.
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


def _z3_prove(basis: sa.Basis, k1: float, k0: float, timeout_ms: int = 5000) -> tuple[str, list]:
    """z3's answer to (5) with the constants for all x, and the functions it abstracted."""
    import z3

    from ._prover import _check, rational

    X = [z3.Real(f"x{i + 1}") for i in range(basis.N)]
    try:
        tr = to_z3(basis.function, {"x": X}, transcendental="abstract")
    except UnsupportedOperationError:
        return "unsupported", []
    phi = tr.outputs["phi"]
    r = z3.Real("r")  # r = ||x||
    # each query in fresh z3 contexts over the prover's deterministic strategies
    # (_prover._check): its answer does not depend on the load or on what this process ran before
    lhs = sum(p * p for p in phi)
    rhs = rational(k1) * r + rational(k0)
    res, _, _ = _check([r >= 0, r * r == sum(x * x for x in X), *tr.side_conditions,
                        *[dv != 0 for dv in tr.divisors], z3.Not(lhs <= rhs * rhs)], timeout_ms)
    # divisors: a zero divisor would make phi undefined; prove none can vanish
    none_vanish, _, _ = _check([z3.Or([dv == 0 for dv in tr.divisors]) if tr.divisors else z3.BoolVal(False)],
                               timeout_ms)
    return ("proved" if res == z3.unsat and none_vanish == z3.unsat else str(res)), tr.abstracted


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
    g, smp = _growth.measure_growth(basis, seed=seed)
    nphi, nx = smp.norms, smp.x_norms
    beta, beta_sym = g.beta, g.beta_symbolic
    if not g.finite:
        ev = found(t0, Method.SAMPLING, Verdict.VIOLATED_NUMERICALLY, detail="phi not finite at some sample")
        return SectorConstants(None, None, beta, beta_sym, g.condition, ev)
    if g.condition is _growth.Condition.C2:
        ev = found(
            t0,
            Method.SYMBOLIC if beta_sym is not None else Method.SAMPLING,
            Verdict.REFUTED if beta_sym is not None else Verdict.VIOLATED_NUMERICALLY,
            margin=-(beta - 1),
            samples=smp.size,
            detail=f"growth exponent {beta_sym if beta_sym is not None else beta:.3g} > 1: (C2), no finite k1",
        )
        return SectorConstants(None, None, beta, beta_sym, g.condition, ev)
    outer = nx >= R_MAX / 10
    k1 = _round_up(float(np.max(nphi[outer] / nx[outer])))
    k0 = _round_up(float(np.max(np.maximum(nphi - k1 * nx, 0.0))))
    # refine: a point found by the adversarial search that violates the bound raises k1
    # (if it lies on the outer decade) or k0, and the search runs again (REFINE_ROUNDS)
    for _ in range(REFINE_ROUNDS):
        worst, xw = _adversarial(basis, k1, k0, smp.points_at(np.argsort(nphi - k1 * nx)[-5:]))
        if worst <= ADV_TOL:
            break
        pw = float(np.linalg.norm(np.array(basis.function(xw)).ravel()))
        nw = float(np.linalg.norm(xw))
        if nw >= R_MAX / 10:
            k1 = _round_up(max(k1, pw / nw) * (1 + 1e-9))
        else:
            k0 = _round_up(max(k0, pw - k1 * nw) * (1 + 1e-9))
    status, abstracted = _z3_prove(basis, k1, k0) if prove else ("skipped", [])
    if status == "proved":
        how = f" ({', '.join(abstracted)} as uninterpreted functions with their ranges)" if abstracted else ""
        ev = found(t0, Method.SMT, Verdict.PROVED, margin=-worst, samples=smp.size,
                   detail=f"k1={k1:g}, k0={k0:g}, beta={beta_sym if beta_sym is not None else beta:.3g}; "
                   f"z3 proof for all x{how}")
    else:
        ok = worst <= ADV_TOL
        ev = found(t0, Method.SAMPLING, Verdict.HOLDS_NUMERICALLY if ok else Verdict.VIOLATED_NUMERICALLY,
                   margin=-worst, samples=smp.size,
                   detail=f"k1={k1:g}, k0={k0:g}, beta={beta:.3g}; z3 {status}; radii to {R_MAX:g}")
    return SectorConstants(k0, k1, beta, beta_sym, g.condition, ev)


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
