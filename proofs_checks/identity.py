"""(26)/(27) by exact algebra: a second, independent proof route (sympy, not z3).

The sympy translation of the law's Function (gain abstracted to a free gamma > 0, since
the identity holds for every gamma) is evaluated on each branch by a change of variables
that decides the branch exactly:

    y = s e + chi^T theta0 with e > 0 and s = +1 or -1           (sign(ebar_t) = s)
    active:   eps = e - D g - f with f > 0  (|ebar| - D0 = f > 0)
    inactive: eps = e - D g + f with f > 0  (|ebar| < D0)

With V (26), B* = eps* + D* g and n = y - chi^T theta0* (so |n| <= B* for an admissible
truth), sympy verifies the exact identity on the active branches

    V_t - V_{t-1} = -gamma (2 - gamma) f0^2 / N - 2 gamma f0 (B* - s n) / N
                    - 2 gamma f0 (|ebar| - D0 - f0) / N + gamma^2 f0^2 (||w||^2 - N) / N^2

and that estimate_next = estimate on the inactive ones. For the corrected law the last two
terms vanish identically (f0 = |ebar| - D0, N = ||w||^2), and the second is <= 0 because
f0 >= 0 and B* - s n >= 0: this is (27a). For a printed form a term does not vanish
(N - ||w||^2 = g - g^2, or |ebar| - D0 - f0 = 2 f), and (27a) does not follow.
"""

from __future__ import annotations

import time

from symadapt import EstimatorLaw
from symadapt.symbolic import to_sympy

from . import _smt
from .evidence import Finding, Method, Verdict, found


def check_identity(law: EstimatorLaw) -> Finding:
    """Verify the exact identity for V_t - V_{t-1} (26) on the four branches (module doc).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy (gamma_t is made a free symbol); V is on the first d + 3
        entries of its state, the extra entries are free symbols.

    Returns
    -------
    Finding
        PROVED when the identity holds and the extra terms vanish (so (27a) follows),
        INCONCLUSIVE with the terms that do not vanish, REFUTED when the identity fails.

    Raises
    ------
    symadapt.ValidationError
        ``law`` has no gain policy to abstract to the free gamma.
    """
    import sympy as sp

    t0 = time.perf_counter()
    d = law.d
    f = _smt.law_function(law, free_gamma=True)
    th = [sp.Symbol(f"theta0_{i}", real=True) for i in range(d + 1)]
    D = sp.Symbol("D", real=True)
    extra = [sp.Symbol(f"extra_{i}", real=True) for i in range(law.n_estimate - d - 3)]
    chi = [sp.Symbol(f"chi_{i}", real=True) for i in range(d + 1)]
    g = sp.Symbol("g", nonnegative=True)
    e, fp, gam = sp.Symbol("e", positive=True), sp.Symbol("f", positive=True), sp.Symbol("gamma", positive=True)
    ts = [sp.Symbol(f"theta0_true_{i}", real=True) for i in range(d + 1)]
    Ds, es = sp.Symbol("D_true", real=True), sp.Symbol("eps_true", real=True)
    true = ts + [Ds, es]
    leftover = []

    def step(p, y):
        out = to_sympy(f, {"estimate": p + extra, "chi": chi, "g": [g], "y": [y], "gamma_in": [gam]})
        return out, out["estimate_next"][: d + 3]

    for s in (1, -1):
        y = s * e + sum(c * t for c, t in zip(chi, th, strict=True))
        # inactive branch: no update
        p = th + [D, e - D * g + fp]
        _, pn = step(p, y)
        if any(sp.simplify(a - b) != 0 for a, b in zip(pn, p, strict=True)):
            return found(t0, Method.SYMBOLIC, Verdict.REFUTED, detail=f"inactive step (s={s}) moves the estimate")
        # active branch
        eps = e - D * g - fp
        p = th + [D, eps]
        out, pn = step(p, y)
        f0, N = sp.simplify(out["f0"][0]), sp.simplify(out["norm2"][0])
        if f0.has(sp.Piecewise) or N.has(sp.Piecewise):
            return found(t0, Method.SYMBOLIC, Verdict.INCONCLUSIVE, detail="a branch could not be decided symbolically")
        V = sum((a - b) ** 2 for a, b in zip(true, p, strict=True))
        Vn = sum((a - b) ** 2 for a, b in zip(true, pn, strict=True))
        B = es + Ds * g
        n = y - sum(c * t for c, t in zip(chi, ts, strict=True))
        w2 = sum(c**2 for c in chi) + g**2 + 1
        dz = e - (eps + D * g) - f0  # |ebar| - D0 - f0
        rhs = (
            -gam * (2 - gam) * f0**2 / N
            - 2 * gam * f0 * (B - s * n) / N
            - 2 * gam * f0 * dz / N
            + gam**2 * f0**2 * (w2 - N) / N**2
        )
        if sp.simplify(sp.expand(Vn - V - rhs)) != 0:
            return found(t0, Method.SYMBOLIC, Verdict.REFUTED, detail=f"identity fails on the active branch s={s}")
        for name, term in (("|ebar| - D0 - f0", sp.simplify(dz)), ("||w||^2 - N", sp.simplify(w2 - N))):
            if term != 0:
                leftover.append(f"{name} = {term}")
        if sp.simplify(f0 - fp) != 0:
            leftover.append(f"f0 = {f0} (not |ebar| - D0 >= 0)")
    if leftover:
        return found(t0, Method.SYMBOLIC, Verdict.INCONCLUSIVE,
                     detail="identity holds, but (27a) does not follow: " + "; ".join(sorted(set(leftover))))
    return found(t0, Method.SYMBOLIC, Verdict.PROVED,
                 detail="identity on 4 branches (boundaries ebar = 0, |ebar| = D0: z3 only); remaining term "
                 "-2 gamma f0 (B* - s n)/N <= 0")
