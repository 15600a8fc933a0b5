"""z3 terms of a law's step (for the paper's law (15)-(24)), translated from its CasADi graph.

:func:`law_terms` translates ``law.casadi_function()`` (the Function the simulator,
the batch path and the generated C use) into z3 terms over fresh real variables, together
with the true extended vector [theta*, b*, D*, eps*] (19) and the admissibility hypotheses
of (3), (6), (7): g >= 0, D* >= 0, eps* >= 0 and |y - chi^T theta0*| <= eps* + D* g.

The claims about the law are proved on its own Function, gain policy subgraph included.
With ``free_gamma=True`` the policy's subgraph is replaced by a free variable gamma (the
rest of the graph is the law's own code, built by ``law.expressions``); this is used where
gamma is itself quantified over, as in the exact condition of
``lyapunov.check_exact_condition`` ("for every gamma in (0, 2)"), and, through the
agreement lemma of :mod:`proofs_checks._agree`, to prove the per-step claims faster.

:func:`prove` checks an explicit case split itself: one extra query shows that the cases
cover the hypotheses, so no claim can forget a case.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import casadi as cs
import numpy as np

from symadapt import EstimatorLaw, GainPolicy, ValidationError
from symadapt.law import with_gain
from symadapt.law.protocol import EXPRESSION_KEYS
from symadapt.symbolic import TranslationError, to_z3
from symadapt.symbolic.z3_backend import evaluate, real_value

from ._common import gain_of
from ._limits import QUERY_TIMEOUT_MS, limit, stopped


class _FreeGain(GainPolicy):
    """A gain whose expression is a free symbol (only for proofs), declaring the range of the
    policy it stands in for; it records the arguments the law passes to it and has no guard."""

    def __init__(self, symbol: cs.SX, like: GainPolicy):
        self._symbol = symbol
        self.gamma_min, self.gamma_max, self.nominal = like.gamma_min, like.gamma_max, like.nominal
        self.seen: list[tuple[cs.SX, cs.SX]] = []

    def select(self, b_prev, c, b_next):
        self.seen.append((cs.SX(b_prev), cs.SX(c)))
        return self._symbol

    def expression(self, b_prev, c):
        return self.select(b_prev, c, None)


def free_gamma_law(law: EstimatorLaw) -> tuple[EstimatorLaw, cs.SX]:
    """The law itself (its own class and expressions) with gamma_t a free symbol.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy (25).

    Returns
    -------
    twin : symadapt.EstimatorLaw
        :func:`symadapt.law.with_gain` of ``law`` with the free gain.
    symbol : casadi.SX
        The free gamma_t.

    Raises
    ------
    symadapt.ValidationError
        Naming ``law`` when it has no gain policy.
    """
    sym = cs.SX.sym("gamma_free")
    try:
        twin = with_gain(law, _FreeGain(sym, gain_of(law)))
    except AttributeError as exc:  # a read-only gain attribute
        raise ValidationError("law", "a law whose gain policy can be replaced (attribute 'gain')",
                              f"{type(law).__name__}: {exc}") from None
    return twin, sym


def law_function(law: EstimatorLaw, *, free_gamma: bool) -> cs.Function:
    """The law's Function (estimate, chi, g, y) -> :data:`EXPRESSION_KEYS`.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.
    free_gamma : bool
        Replace the gain policy's subgraph by an extra input ``gamma_in``.

    Returns
    -------
    casadi.Function
        With ``free_gamma`` also the outputs ``policy_b`` and ``policy_c``: the b_{t-1}
        and c_t the law passed to its policy.

    Raises
    ------
    symadapt.ValidationError
        ``free_gamma`` for a law without a gain policy, or whose expressions do not take
        gamma_t from ``law.gain`` exactly once and report it as ``gamma``.
    """
    if not free_gamma:
        return law.casadi_function()
    twin, sym = free_gamma_law(law)
    s = twin.symbols
    out = twin.expressions(**s)
    seen = twin.gain.seen
    # the law must take gamma_t from its policy, once, and report it: otherwise the free
    # symbol would not stand for the law's gamma_t (a law reading another policy object)
    if len(seen) != 1 or not cs.is_equal(cs.SX(out["gamma"]), sym, 2) or not cs.depends_on(
            cs.SX(out["estimate_next"]), sym):
        raise ValidationError("law", "a law whose expressions take gamma_t once from law.gain (gamma_expression) "
                              "and report it as the gamma output", f"{type(law).__name__} (gain called "
                              f"{len(seen)} times)")
    b_seen, c_seen = seen[0]
    return cs.Function(
        "law_update_free_gamma",
        [s["estimate"], s["chi"], s["g"], s["y"], sym],
        [out[k] for k in EXPRESSION_KEYS] + [b_seen, c_seen],
        ["estimate", "chi", "g", "y", "gamma_in"],
        list(EXPRESSION_KEYS) + ["policy_b", "policy_c"],
    )


@dataclass
class LawTerms:
    """The z3 terms of one step of a law (see :func:`law_terms`).

    Attributes
    ----------
    d : int
        Number of basis functions.
    est : list
        The state at t - 1: [theta, b, D, eps] (19), then the law's extra entries.
    chi : list
        chi_{t-1} (18).
    g, y
        g_t and y_t (y_t an expression of ``ebar_var`` with ``ebar_variable``).
    gamma_in
        The free gamma_t, or None.
    true : list
        The true extended vector [theta*, b*, D*, eps*] (19).
    out : dict
        The translated outputs (:data:`EXPRESSION_KEYS`; vectors as lists).
    divisors, side : list
        Every divisor of the graph, and the side conditions of the translation.
    inputs : list
        The free variables of the step (state, regressor, g, y or ebar_var, gamma).
    """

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
    inputs: list

    @property
    def p(self) -> list:
        """The extended estimate [theta, b, D, eps] (19) at t - 1 (the first d + 3 entries)."""
        return self.est[: self.d + 3]

    @property
    def p_next(self) -> list:
        """The extended estimate (19) at t."""
        return self.out["estimate_next"][: self.d + 3]

    @property
    def theta0_true(self):
        """[theta*, b*] (13)."""
        return self.true[: self.d + 1]

    @property
    def Dstar(self):
        """D* of (7)."""
        return self.true[self.d + 1]

    @property
    def epsstar(self):
        """eps* of (6)."""
        return self.true[self.d + 2]

    def noise(self):
        """The disturbance the true vector implies.

        Returns
        -------
        z3 term
            y_t - chi^T theta0* = v_t + Delta_t (3).
        """
        return self.y - sum(c * t for c, t in zip(self.chi, self.theta0_true, strict=True))

    def admissible(self):
        """The hypotheses of an admissible truth: (3), (6), (7), the true vector explains
        y_t within eps* + D* g_t.

        Returns
        -------
        list of z3 terms
            g >= 0, D* >= 0, eps* >= 0, |noise| <= eps* + D* g.
        """
        n = self.noise()
        B = self.epsstar + self.Dstar * self.g
        return [self.g >= 0, self.Dstar >= 0, self.epsstar >= 0, n <= B, -n <= B]

    def V(self, p):
        """The Lyapunov function (26).

        Parameters
        ----------
        p : list of z3 terms
            A state; its first d + 3 entries (the extended estimate (19)) are used.

        Returns
        -------
        z3 term
            ||true - p[:d + 3]||^2.
        """
        return sum((a - b) * (a - b) for a, b in zip(self.true, p[: self.d + 3], strict=True))

    def defined(self):
        """Definedness: every division of the translated graph has a nonzero divisor (so the
        real-number semantics of the proof is the CasADi evaluation's, with no inf/NaN).

        Returns
        -------
        z3 term
            The conjunction of ``divisor != 0`` (True without divisions).
        """
        import z3

        return z3.And(*[dv != 0 for dv in self.divisors]) if self.divisors else z3.BoolVal(True)

    def variables(self):
        """The step's free variables followed by the true vector (the order of a model).

        Returns
        -------
        list of z3 terms
        """
        return self.inputs + self.true

    def inputs_at(self, model: dict) -> tuple[list, list, float, float]:
        """The Function's inputs at a z3 model.

        Parameters
        ----------
        model : dict
            Variable name -> float (from :func:`prove` with ``variables=self.inputs``).

        Returns
        -------
        estimate, chi : list of float
        g, y : float
            y from ``ebar_var`` under the change of variables.
        """
        est = [model[str(v)] for v in self.est]
        chi = [model[str(v)] for v in self.chi]
        y = model["y"] if "y" in model else model["ebar_var"] + float(np.dot(chi, est[: self.d + 1]))
        return est, chi, model["g"], y


def law_terms(law: EstimatorLaw, *, free_gamma: bool, ebar_variable: bool = False) -> LawTerms:
    """Translate the law's Function into z3 terms over fresh real variables.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law; the state has ``law.n_estimate`` entries (extra state after [theta, b, D,
        eps] gets variables ``extra1..``).
    free_gamma : bool
        gamma_t a free variable ``gamma`` instead of the policy's subgraph (see
        :func:`law_function`).
    ebar_variable : bool
        Re-express y_t as y = e + chi^T theta0 with a fresh variable e (``ebar_var``): a
        change of variables, exact (every term is the same function, written so that
        sign(ebar_t) is the sign of a variable), which the nonlinear solver handles much
        faster. ``LawTerms.y`` is then that expression.

    Returns
    -------
    LawTerms

    Raises
    ------
    symadapt.ValidationError
        ``free_gamma`` for a law without a gain policy.
    """
    import z3

    d = law.d
    f = law_function(law, free_gamma=free_gamma)
    est = [z3.Real(f"theta{i + 1}") for i in range(d)] + [z3.Real("b"), z3.Real("D"), z3.Real("eps")]
    est += [z3.Real(f"extra{i + 1}") for i in range(law.n_estimate - d - 3)]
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
    free = est + chi + [g, y]
    if ebar_variable:
        e = z3.Real("ebar_var")
        yv = e + sum(c * q for c, q in zip(chi, est[: d + 1], strict=True))
        sub = (y, yv)
        outs = {k: [z3.substitute(x, sub) for x in v] for k, v in outs.items()}
        divs = [z3.substitute(x, sub) for x in divs]
        side = [z3.substitute(x, sub) for x in side]
        y = yv
        free = est + chi + [g, e]
    out = {k: (v if len(v) > 1 else v[0]) for k, v in outs.items()}
    return LawTerms(d=d, est=est, chi=chi, g=g, y=y, gamma_in=gin, true=true, out=out, divisors=divs, side=side,
                    inputs=free + ([gin] if gin is not None else []))


# first attempt of a single query before a case split (ms)
ONE_QUERY_TIMEOUT_MS = 3000


@dataclass
class Outcome:
    """What :func:`prove` found.

    Attributes
    ----------
    status : str
        "unsat" (the claim is proved), "sat" (a model refutes it), "uncovered" (every case
        is unsat but the cases miss part of the hypotheses) or "unknown".
    model : dict or None
        For "sat": variable name -> Fraction.
    seconds : float
        Solver time.
    cases : list
        (case, status, seconds) per query.
    coverage : str or None
        Status of the coverage query of a split ("unsat": the cases cover the hypotheses),
        None without a split.
    route : str
        Which terms the query was on (set by :func:`prove_step`).
    """

    status: str
    model: dict | None
    seconds: float
    cases: list
    coverage: str | None = None
    route: str = ""


#: budget (ms) of the first, quotient-free query of a case (:func:`prove`, ``abstract=True``)
ABSTRACT_TRY_MS = 2000


def abstract_quotients(terms: list) -> list:
    """``terms`` with every real quotient x / y replaced by a fresh variable (one per quotient).

    Sound for proofs: every model of the terms is a model of the result (each variable
    taking its quotient's value), so an unsat result proves the original unsat. A sat result
    says nothing (the variables forget what the quotients are).

    Parameters
    ----------
    terms : list of z3 terms

    Returns
    -------
    list of z3 terms
    """
    import z3

    seen: dict = {}
    todo = list(terms)
    while todo:
        t = todo.pop()
        if t.get_id() in seen:
            continue
        seen[t.get_id()] = t
        todo.extend(t.children())
    pairs = [(t, z3.FreshReal("quot", t.ctx)) for t in seen.values()
             if z3.is_app_of(t, z3.Z3_OP_DIV)]
    return [z3.substitute(t, *pairs) for t in terms] if pairs else list(terms)


def prove(hyps, claim, *, cases=((),), timeout_ms: int = QUERY_TIMEOUT_MS, variables=(),
          abstract: bool = False) -> Outcome:
    """Prove ``hyps -> claim`` by showing ``hyps & case & not claim`` unsat for every case.

    Parameters
    ----------
    hyps : list of z3 terms
        The hypotheses.
    claim : z3 term
        The claim.
    cases : sequence of tuples of z3 terms
        An explicit case split. When every case is unsat, one more query proves that the
        cases cover the hypotheses (hyps and no case is unsat); if they do not, the status is
        "uncovered" (not a proof). Default: one query (no split).
    timeout_ms : int
        Per-query timeout.
    variables : sequence of z3 terms
        The variables a model reports.
    abstract : bool
        Try each case first with its quotients abstracted (:func:`abstract_quotients`, for
        at most :data:`ABSTRACT_TRY_MS`): unsat there is unsat; otherwise the case is
        decided on the full query. A claim that needs no property of its quotients is then
        proved without the solver reasoning about division.

    Returns
    -------
    Outcome
        With the first model found (as {name: Fraction}) if any case is sat.
    """
    import z3

    t0 = time.perf_counter()
    log = []
    status = "unsat"
    cases = [tuple(c) for c in cases]
    for case in cases:
        t1 = time.perf_counter()
        query = [*hyps, *case, z3.Not(claim)]
        r = None
        if abstract:
            r, s, tr = _check(abstract_quotients(query), min(timeout_ms, ABSTRACT_TRY_MS))
            r = z3.unsat if r == z3.unsat else None
        if r is None:
            r, s, tr = _check(query, timeout_ms)
        log.append((str(case)[:60], str(r), time.perf_counter() - t1))
        if r == z3.sat:
            m = s.model()
            model = {}
            for v in variables:
                val = m.eval(tr([v])[0], model_completion=True)
                model[str(v)] = _to_fraction(val)
            return Outcome("sat", model, time.perf_counter() - t0, log)
        if r != z3.unsat:
            status = "unknown"
    coverage = None
    if status == "unsat" and all(cases):
        # the split must cover the hypotheses: hyps & no case at all is unsat
        r, _, _ = _check([*hyps, z3.Not(z3.Or(*[z3.And(*c) for c in cases]))], timeout_ms)
        coverage = str(r)
        if r != z3.unsat:
            status = "uncovered" if r == z3.sat else "unknown"
    return Outcome(status, None, time.perf_counter() - t0, log, coverage)


#: the z3 solvers of every query, in turn until one decides it: "QF_NRA" (nlsat, complete
#: for nonlinear real arithmetic; measured far steadier on most of these queries) for at
#: most FIRST_TRY_MS, then z3's default solver (its SAT core handles branch structure that
#: nlsat can get lost in), then nlsat again with the full timeout
SOLVERS = ("QF_NRA", "default", "QF_NRA")
FIRST_TRY_MS = 2000


def _check(terms, timeout_ms: int):
    """Check the conjunction of ``terms`` with :data:`SOLVERS` in turn.

    Returns
    -------
    result, solver, tr
        z3's result (sat / unsat / unknown), the solver that gave it and its term translator.
    """
    import z3

    budgets = (min(timeout_ms, FIRST_TRY_MS), timeout_ms, timeout_ms)
    for logic, budget in zip(SOLVERS, budgets, strict=True):
        s, tr = _solver(budget, logic)
        s.add(*tr(terms))
        r = s.check()
        if r != z3.unknown:
            return r, s, tr
    stopped(s, budget)
    return r, s, tr


def _solver(timeout_ms: int, logic: str = "QF_NRA"):
    """A fresh z3 solver (``logic``: "QF_NRA" or "default") in a fresh z3 context, with the
    deterministic resource limit of the budget ``timeout_ms`` (:func:`limit`).

    Returns the solver and ``tr(terms)``, which translates terms into its context. A fresh
    context makes a query's run independent of every term built before it (z3's heuristics
    depend on the order its terms were created: the same query was measured to take 0.2 s
    alone and to time out after a long session in the shared context).
    """
    import z3

    ctx = z3.Context()
    s = z3.SolverFor("QF_NRA", ctx=ctx) if logic == "QF_NRA" else z3.Solver(ctx=ctx)
    limit(s, timeout_ms)
    return s, (lambda terms: [t.translate(ctx) for t in terms])


def _to_fraction(val) -> Fraction | float:
    import z3

    if z3.is_rational_value(val):
        return Fraction(val.numerator_as_long(), val.denominator_as_long())
    if z3.is_algebraic_value(val):
        return Fraction(val.approx(20).as_fraction())
    return float("nan")


def exact(term, assignment: dict[Any, Any]) -> Fraction:
    """Evaluate a z3 term at a point in rational arithmetic.

    Parameters
    ----------
    term : z3 term
    assignment : dict
        z3 variable -> value.

    Returns
    -------
    Fraction
    """
    return evaluate(term, assignment)


def confirm(model: dict, hyps, claim, variables) -> bool:
    """Re-check a z3 model exactly: every hypothesis true and the claim false, in rationals.

    Parameters
    ----------
    model : dict
        Variable name -> Fraction (an :class:`Outcome` model).
    hyps : list of z3 terms
    claim : z3 term
    variables : list of z3 terms
        The variables of the model (every free variable of the terms).

    Returns
    -------
    bool
        False also when a term does not reduce to a rational (a sqrt, an unassigned variable).
    """
    asg = {v: model[str(v)] for v in variables if str(v) in model}
    try:
        return all(exact(h, asg) == 1 for h in hyps) and exact(claim, asg) == 0
    except (TranslationError, ZeroDivisionError):
        return False


def rational(x) -> Any:
    """The double ``x`` as an exact z3 rational.

    Parameters
    ----------
    x : float

    Returns
    -------
    z3 rational value
        Exactly the binary value of ``x``.
    """
    return real_value(float(x))


def casadi_eval(law: EstimatorLaw, est, chi, g, y) -> dict[str, np.ndarray]:
    """Re-evaluate the law's own CasADi Function (double precision).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
    est, chi : array_like
        State (``law.n_estimate``) and regressor (d + 1).
    g, y : float

    Returns
    -------
    dict
        Output name -> flat array.
    """
    res = law.casadi_function()(estimate=np.asarray(est, float), chi=np.asarray(chi, float), g=float(g), y=float(y))
    return {k: np.array(v).ravel() for k, v in res.items()}
