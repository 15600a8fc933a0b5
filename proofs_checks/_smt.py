"""z3 terms of the law (15)-(24), translated from its CasADi expression graph.

:func:`law_terms` translates ``AdaptiveLaw.casadi_function()`` (the Function the simulator,
the batch path and the generated C use) into z3 terms over fresh real variables, together
with the true extended vector [theta*, b*, D*, eps*] (19) and the admissibility hypotheses
of (3), (6), (7): g >= 0, D* >= 0, eps* >= 0 and |y - chi^T theta0*| <= eps* + D* g.

The claims about the law are proved on its own Function, gain policy subgraph included.
With ``free_gamma=True`` the policy's subgraph is replaced by a free variable gamma (the
rest of the graph is the law's own code, built by ``AdaptiveLaw.expressions``); this is
used where gamma is itself quantified over, as in the exact condition of
``lyapunov.check_exact_condition`` ("for every gamma in (0, 2)").
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import casadi as cs
import numpy as np

from symadapt import AdaptiveLaw, GainPolicy
from symadapt.law import with_gain
from symadapt.symbolic import to_z3
from symadapt.symbolic.z3_backend import evaluate, real_value

# z3 per-query timeout (ms); a query that times out makes the claim INCONCLUSIVE.
QUERY_TIMEOUT_MS = 8000


class _FreeGain(GainPolicy):
    """A gain whose expression is a free symbol (only for proofs), declaring the range of the
    policy it stands in for."""

    def __init__(self, symbol: cs.SX, like: GainPolicy):
        self._symbol = symbol
        self.gamma_min, self.gamma_max, self.nominal = like.gamma_min, like.gamma_max, like.nominal

    def expression(self, b_prev, c):
        return self._symbol


def free_gamma_law(law: AdaptiveLaw) -> tuple[AdaptiveLaw, cs.SX]:
    """The law itself (its own class and expressions) with gamma_t a free symbol."""
    sym = cs.SX.sym("gamma_free")
    return with_gain(law, _FreeGain(sym, law.gain)), sym


def law_function(law: AdaptiveLaw, *, free_gamma: bool) -> cs.Function:
    """The law's Function; with ``free_gamma`` an extra input ``gamma_in``."""
    if not free_gamma:
        return law.casadi_function()
    twin, sym = free_gamma_law(law)
    s = twin.symbols
    out = twin.expressions(**s)
    names = ("estimate_next", "gamma", "ebar", "f0", "D0", "active", "norm2")
    return cs.Function(
        "adaptive_law_update_free_gamma",
        [s["estimate"], s["chi"], s["g"], s["y"], sym],
        [out[k] for k in names],
        ["estimate", "chi", "g", "y", "gamma_in"],
        list(names),
    )


@dataclass
class LawTerms:
    d: int
    est: list
    chi: list
    g: Any
    y: Any
    gamma_in: Any | None
    true: list
    out: dict
    divisors: list
    side: list

    @property
    def theta0_true(self):
        return self.true[: self.d + 1]

    @property
    def Dstar(self):
        return self.true[self.d + 1]

    @property
    def epsstar(self):
        return self.true[self.d + 2]

    def noise(self):
        return self.y - sum(c * t for c, t in zip(self.chi, self.theta0_true, strict=True))

    def admissible(self):
        """(3), (6), (7): the true vector explains y within eps* + D* g."""
        n = self.noise()
        B = self.epsstar + self.Dstar * self.g
        return [self.g >= 0, self.Dstar >= 0, self.epsstar >= 0, n <= B, -n <= B]

    def V(self, p):
        """(26): ||true - p||^2."""
        return sum((a - b) * (a - b) for a, b in zip(self.true, p, strict=True))

    def defined(self):
        """Every division of the translated graph has a nonzero divisor (so the real-number
        semantics of the proof is the CasADi evaluation's, with no inf/NaN)."""
        import z3

        return z3.And(*[dv != 0 for dv in self.divisors]) if self.divisors else z3.BoolVal(True)

    def variables(self):
        v = self.est + self.chi + [self.g, self.y] + self.true
        return v + ([self.gamma_in] if self.gamma_in is not None else [])


def law_terms(law: AdaptiveLaw, *, free_gamma: bool, ebar_variable: bool = False) -> LawTerms:
    """Translate the law. With ``ebar_variable`` the output y_t is re-expressed as
    y = e + chi^T theta0 with a fresh variable e (a change of variables, exact: every term is
    the same function, written so that sign(ebar_t) is the sign of a variable), which the
    nonlinear solver handles much faster. ``LawTerms.y`` is then that expression."""
    import z3

    d = law.d
    f = law_function(law, free_gamma=free_gamma)
    est = [z3.Real(f"theta{i + 1}") for i in range(d)] + [z3.Real("b"), z3.Real("D"), z3.Real("eps")]
    chi = [z3.Real(f"phi{i + 1}") for i in range(d)] + [z3.Real("u")]
    g, y = z3.Real("g"), z3.Real("y")
    true = [z3.Real(f"theta{i + 1}_true") for i in range(d)] + [
        z3.Real("b_true"),
        z3.Real("D_true"),
        z3.Real("eps_true"),
    ]
    inputs = {"estimate": est, "chi": chi, "g": [g], "y": [y]}
    gin = None
    if free_gamma:
        gin = z3.Real("gamma")
        inputs["gamma_in"] = [gin]
    tr = to_z3(f, inputs)
    outs, divs, side = tr.outputs, tr.divisors, tr.side_conditions
    if ebar_variable:
        e = z3.Real("ebar_var")
        yv = e + sum(c * q for c, q in zip(chi, est[: d + 1], strict=True))
        sub = (y, yv)
        outs = {k: [z3.substitute(x, sub) for x in v] for k, v in outs.items()}
        divs = [z3.substitute(x, sub) for x in divs]
        side = [z3.substitute(x, sub) for x in side]
        y = yv
    out = {k: (v if len(v) > 1 else v[0]) for k, v in outs.items()}
    return LawTerms(d=d, est=est, chi=chi, g=g, y=y, gamma_in=gin, true=true, out=out, divisors=divs, side=side)


@dataclass
class Outcome:
    status: str  # "unsat" (claim proved), "sat" (model), "unknown"
    model: dict | None
    seconds: float
    cases: list


def prove(hyps, claim, *, cases=((),), timeout_ms: int = QUERY_TIMEOUT_MS, variables=()) -> Outcome:
    """Prove ``hyps -> claim`` by showing ``hyps & case & not claim`` unsat for every case
    of an explicit case split (the cases must cover the hypotheses; callers include the
    complement). Returns the first model found (as {name: Fraction}) if any case is sat."""
    import z3

    t0 = time.perf_counter()
    log = []
    status = "unsat"
    for case in cases:
        s = z3.Solver()
        s.set("timeout", int(timeout_ms))
        s.add(*hyps, *case, z3.Not(claim))
        t1 = time.perf_counter()
        r = s.check()
        log.append((str(case)[:60], str(r), time.perf_counter() - t1))
        if r == z3.sat:
            m = s.model()
            model = {}
            for v in variables:
                val = m.eval(v, model_completion=True)
                model[str(v)] = _to_fraction(val)
            return Outcome("sat", model, time.perf_counter() - t0, log)
        if r != z3.unsat:
            status = "unknown"
    return Outcome(status, None, time.perf_counter() - t0, log)


def _to_fraction(val) -> Fraction | float:
    import z3

    if z3.is_rational_value(val):
        return Fraction(val.numerator_as_long(), val.denominator_as_long())
    if z3.is_algebraic_value(val):
        return Fraction(val.approx(20).as_fraction())
    return float("nan")


def exact(term, assignment: dict[Any, Any]) -> Fraction:
    """Evaluate a z3 term at a point (rational arithmetic)."""
    return evaluate(term, assignment)


def rational(x) -> Any:
    return real_value(float(x))


def casadi_eval(law: AdaptiveLaw, est, chi, g, y) -> dict[str, np.ndarray]:
    """Re-evaluate the law's own CasADi Function (double precision)."""
    res = law.casadi_function()(estimate=np.asarray(est, float), chi=np.asarray(chi, float), g=float(g), y=float(y))
    return {k: np.array(v).ravel() for k, v in res.items()}
