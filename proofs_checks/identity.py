r"""(26)/(27) by exact algebra: a second, independent proof route (sympy, not z3).

The sympy translation of the law's Function (gain abstracted to a free :math:`\gamma > 0`, since
the identity holds for every :math:`\gamma`) is evaluated on each branch by a change of variables
that decides the branch exactly:

.. math::

    \begin{aligned}
    & y = s e + \chi^T \theta_0 \text{ with } e > 0 \text{ and } s = \pm 1
      && (\operatorname{sign}(\bar e_t) = s) \\
    \text{active:} \quad & \varepsilon = e - D g - f \text{ with } f > 0 && (|\bar e| - D_0 = f > 0) \\
    \text{inactive:} \quad & \varepsilon = e - D g + f \text{ with } f > 0 && (|\bar e| < D_0)
    \end{aligned}

With :math:`V` (26), :math:`B^* = \varepsilon^* + D^* g` and :math:`n = y - \chi^T \theta_0^*` (so :math:`|n| \le B^*`
for an admissible
truth), sympy verifies the exact identity on the active branches

.. math::

    V_t - V_{t-1} = -\gamma (2 - \gamma) \frac{f_0^2}{N} - 2 \gamma f_0 \frac{B^* - s n}{N}
    - 2 \gamma f_0 \frac{|\bar e| - D_0 - f_0}{N} + \gamma^2 f_0^2 \frac{\|w\|^2 - N}{N^2}

and that ``estimate_next = estimate`` and :math:`f_0 = 0` on the inactive ones. For the corrected law
the last two terms vanish identically (:math:`f_0 = |\bar e| - D_0`, :math:`N = \|w\|^2`), and the second is
:math:`\le 0` because :math:`f_0 \ge 0`, :math:`N > 0` and :math:`B^* - s n \ge 0`: this last step is checked by z3 on
the same
twin (every active step with :math:`\bar e \ne 0`, every admissible truth, :math:`\gamma` in the declared
range). Then (27a) follows. For a printed form a term does not vanish (:math:`N - \|w\|^2 = g -
g^2`, or :math:`|\bar e| - D_0 - f_0 = 2 f`): the claim (the extra terms vanish) is refuted, with the
term and a point where it is not zero.

The sympy translation is of the free-gamma twin; the agreement lemma
(:func:`proofs_checks._agree.gamma_cut`) makes it a statement about the law itself.
"""

from __future__ import annotations

import time

from symadapt import EstimatorLaw
from symadapt.symbolic import to_sympy

from . import _agree, _lawterms, _prover
from .evidence import Finding, Method, Verdict, found


def resolve(expr):
    r"""``expr`` with every branch condition that sympy's assumptions decide replaced by its value.

    A relational a < b (<=, >, >=) is decided when the sign of expand(b - a) is known from
    the symbols' assumptions (real, nonnegative, positive); And/Or/Not are re-evaluated and
    a Piecewise keeps the branches up to its first true condition. Only decided conditions
    change, so the result is the same function: sound, and much cheaper for the later
    ``simplify`` than the undecided Piecewise (e.g. the overflow test :math:`N < 2N` of
    :func:`symadapt.law.terms.normalized_step`, true because :math:`N = 1 + \|\chi\|^2 + g^2 > 0`).

    Parameters
    ----------
    expr : sympy expression

    Returns
    -------
    sympy expression
    """
    import sympy as sp
    from sympy.core.relational import Relational

    memo = {}

    def sign_of(e):
        e = sp.expand(e)
        if e.is_positive:
            return 1
        if e.is_negative:
            return -1
        if e.is_zero:
            return 0
        if e.is_nonnegative:
            return 0.5
        if e.is_nonpositive:
            return -0.5
        return None

    def rel(e):
        lhs, rhs = rec(e.lhs), rec(e.rhs)
        sg = sign_of(rhs - lhs)
        op = e.rel_op
        decided = {"<": {1: True, -1: False, 0: False, -0.5: False}, "<=": {1: True, 0.5: True, 0: True, -1: False},
                   ">": {-1: True, 1: False, 0: False, 0.5: False}, ">=": {-1: True, -0.5: True, 0: True, 1: False}}
        if op in decided and sg in decided[op]:
            return sp.true if decided[op][sg] else sp.false
        return e.func(lhs, rhs)

    def rec(e):
        if e in memo:
            return memo[e]
        if isinstance(e, Relational):
            out = rel(e)
        elif isinstance(e, sp.Piecewise):
            pieces = []
            for val, cond in e.args:
                c = rec(cond)
                if c is sp.false:
                    continue
                pieces.append((rec(val), c))
                if c is sp.true:
                    break
            out = pieces[0][0] if pieces and pieces[0][1] is sp.true else sp.Piecewise(*pieces) if pieces else e
        elif isinstance(e, (sp.And, sp.Or, sp.Not)):
            out = e.func(*[rec(a) for a in e.args])
        elif e.args:
            out = e.func(*[rec(a) for a in e.args])
        else:
            out = e
        memo[e] = out
        return out

    return rec(expr)


def check_identity(law: EstimatorLaw) -> Finding:
    r"""Verify the exact identity for :math:`V_t - V_{t-1}` (26) on the four branches (module doc).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy (:math:`\gamma_t` is made a free symbol); :math:`V` is on the first d + 3
        entries of its state, the extra entries are free symbols.

    Returns
    -------
    Finding
        PROVED when the identity holds, the extra terms vanish and the last step is proved
        (so (27a) follows); REFUTED when the identity fails or an extra term does not
        vanish (the term in the detail); NOT_CHECKABLE when the law is not its free-gamma
        twin; INCONCLUSIVE when a branch or the last step is not decided.

    Raises
    ------
    symadapt.ValidationError
        ``law`` has no gain policy to abstract to the free :math:`\gamma`, or does not take :math:`\gamma_t`
        from ``law.gain``.
    """
    import sympy as sp

    t0 = time.perf_counter()
    d = law.d
    f = _lawterms.law_function(law, free_gamma=True)
    cut = _agree.gamma_cut(law)
    if not cut.holds:
        return found(t0, Method.SYMBOLIC, Verdict.NOT_CHECKABLE,
                     detail=f"checked on the free-gamma twin, but the law is not that twin: {cut.detail}")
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
        out = {k: [resolve(x) for x in v] for k, v in out.items()}
        return out, out["estimate_next"][: d + 3]

    for s in (1, -1):
        y = s * e + sum(c * t for c, t in zip(chi, th, strict=True))
        # inactive branch: no update
        p = th + [D, e - D * g + fp]
        out, pn = step(p, y)
        if any(sp.simplify(a - b) != 0 for a, b in zip(pn, p, strict=True)):
            return found(t0, Method.SYMBOLIC, Verdict.REFUTED, detail=f"inactive step (s={s}) moves the estimate")
        if sp.simplify(out["f0"][0]) != 0:
            return found(t0, Method.SYMBOLIC, Verdict.REFUTED, detail=f"inactive step (s={s}) with f0 != 0")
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
                leftover.append(f"{name} = {term}{_at_a_point(term)}")
        if sp.simplify(f0 - fp) != 0:
            leftover.append(f"f0 = {f0} (not |ebar| - D0 >= 0)")
    if leftover:
        return found(t0, Method.SYMBOLIC, Verdict.REFUTED, counterexample=dict(terms=sorted(set(leftover))),
                     detail="identity holds, but an extra term does not vanish, so (27a) does not follow: "
                     + "; ".join(sorted(set(leftover))))
    last = _last_step(law, cut)
    if last.status != "unsat":
        return found(t0, Method.SYMBOLIC, Verdict.INCONCLUSIVE,
                     detail=f"identity holds; the last step -2 gamma f0 (B* - s n)/N <= 0: z3 {last.status}")
    return found(t0, Method.SYMBOLIC, Verdict.PROVED,
                 detail="identity on 4 branches (sympy; boundaries ebar = 0, |ebar| = D0: z3 only); f0 = 0 when "
                 "inactive; last step -2 gamma f0 (B* - s n)/N <= 0 by z3 (2 cases, coverage); agreement lemma")


def _at_a_point(term) -> str:
    """`` (e.g. V at P)``: the term at a simple point (every symbol 1, g = 2), to show it is not 0."""
    import sympy as sp

    pt = {x: (2 if x.name == "g" else 1) for x in term.free_symbols}
    val = sp.nsimplify(term.subs(pt))
    return f" (= {val} at g = 2, other symbols 1)" if val != 0 else ""


def _last_step(law, cut):
    """z3: -2 gamma f0 (B* - s n)/N <= 0 and N > 0 on the twin, for every active step with
    ebar != 0, admissible truth and gamma in the declared range (the step the identity leaves)."""
    import z3

    T = _lawterms.law_terms(law, free_gamma=True, ebar_variable=True)
    o = T.out
    ebar, f0, N, gam = o["ebar"], o["f0"], o["norm2"], o["gamma"]
    s = z3.If(ebar > 0, 1, -1)
    B = T.epsstar + T.Dstar * T.g
    hyps = T.admissible() + T.side + [o["active"] == 1, ebar != 0, T.gamma_in >= _prover.rational(cut.gmin),
                                      T.gamma_in <= _prover.rational(cut.gmax)]
    claim = z3.And(-2 * gam * f0 * (B - s * T.noise()) / N <= 0, N > 0)
    return _prover.prove(hyps, claim, cases=[(ebar > 0,), (ebar < 0,)])
