"""The prover of the checks: z3 on hypotheses and a claim, with case splits proved to cover.

:func:`prove` shows ``hyps & case & not claim`` unsat for every case; an explicit case split
gets one extra query showing that the cases cover the hypotheses, so no claim can forget a
case. Each query runs in a fresh z3 context with the deterministic resource limit of its
budget (:mod:`proofs_checks._limits`), over a portfolio of timer-free strategies
(:data:`SOLVERS`); a model (a counterexample) is returned in rationals and :func:`confirm`
re-checks it exactly.
:func:`exact` and :func:`rational` evaluate and build terms in exact arithmetic. The terms of
a law's step come from :mod:`proofs_checks._lawterms`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from symadapt.symbolic import TranslationError
from symadapt.symbolic.z3_backend import evaluate, real_value

from ._limits import QUERY_TIMEOUT_MS, check, limit, rlimit, stopped, used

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
    """``terms`` with every real quotient :math:`x / y` replaced by a fresh variable (one per quotient).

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


@dataclass(frozen=True)
class Strategy:
    """One z3 strategy of the portfolio: nlsat (z3's complete procedure for nonlinear real
    arithmetic) after simplification, with fixed parameters, or z3's SMT core.

    The pipeline is ``simplify; propagate-values; qfnra-nlsat`` (``simplify; smt`` for the SMT
    core) and nothing else: no step of it
    runs under a wall-clock limit and none depends on the process's memory use. z3's own
    solvers for these queries do both (``SolverFor("QF_NRA")`` and the default solver run
    nlsat variants under ``try_for`` wall-clock limits, chosen by a probe of the memory z3 has
    allocated so far), so their verdict changed with the machine's load and with what ran
    before in the process. Here only the deterministic rlimit stops a strategy.

    Attributes
    ----------
    name : str
        Shown in the docs and the tests.
    core : str
        "qfnra-nlsat" or "smt": the tactic that decides.
    seed : int or None
        nlsat's random seed (None: z3's default).
    factor : bool
        Whether the goal's polynomials are factored first.
    first_try : bool
        Run with at most :data:`FIRST_TRY_MS` of the query's budget.
    """

    name: str
    core: str = "qfnra-nlsat"
    seed: int | None = None
    factor: bool = True
    first_try: bool = False

    def solver(self, ctx):
        """A z3 solver of this strategy in the context ``ctx`` (no limit set)."""
        import z3

        def tactic(name):
            return z3.Tactic(name, ctx=ctx)

        if self.core == "smt":
            return z3.Then(tactic("simplify"), tactic("smt"), ctx=ctx).solver()
        nlsat = tactic(self.core)
        if self.seed is not None or not self.factor:
            params = {"factor": self.factor} | ({"seed": self.seed} if self.seed is not None else {})
            nlsat = z3.With(nlsat, ctx=ctx, **params)
        return z3.Then(tactic("simplify"), tactic("propagate-values"), nlsat, ctx=ctx).solver()


#: the strategies of every query, in turn until one decides it: nlsat for at most
#: FIRST_TRY_MS (most queries are decided there), then nlsat with another seed and without
#: factoring (measured to decide queries that the first spends its whole budget on), then
#: nlsat again with the full budget. Each has its own deterministic rlimit, so a query's
#: verdict and its resource count are the same at any load and after any earlier query.
SOLVERS = (Strategy("nlsat", first_try=True), Strategy("nlsat-seed11", seed=11, factor=False),
           Strategy("nlsat"))
#: for a query outside nlsat's fragment (uninterpreted functions: a model's transcendental
#: functions abstracted), which every nlsat strategy gives up on before its rlimit: z3's SMT
#: core (``simplify; smt``: no timer and no probe either)
OUTSIDE_NLSAT = Strategy("smt", core="smt")
FIRST_TRY_MS = 2000


def _check(terms, timeout_ms: int):
    """Check the conjunction of ``terms`` with :data:`SOLVERS` in turn.

    Returns
    -------
    result, solver, tr
        z3's result (sat / unsat / unknown), the solver that gave it and its term translator.
    """
    import z3

    gave_up = True  # every strategy so far stopped before its rlimit (outside its fragment)
    for strategy in (*SOLVERS, OUTSIDE_NLSAT):
        if strategy is OUTSIDE_NLSAT and not gave_up:
            break
        budget = min(timeout_ms, FIRST_TRY_MS) if strategy.first_try else timeout_ms
        s, tr = _solver(budget, strategy)
        s.add(*tr(terms))
        r = check(s, budget)
        if r != z3.unknown:
            return r, s, tr
        gave_up = (gave_up and used(s) < rlimit(budget) and not s._symadapt_stalled
                   and "timeout" not in s.reason_unknown())
    stopped(s, budget)
    return r, s, tr


def _solver(timeout_ms: int, strategy: Strategy = SOLVERS[-1]):
    """A fresh z3 solver of ``strategy`` (:class:`Strategy`) in a fresh z3 context, with the
    deterministic resource limit of the budget ``timeout_ms`` (:func:`limit`).

    Returns the solver and ``tr(terms)``, which translates terms into its context. A fresh
    context makes a query's run independent of every term built before it (z3's heuristics
    depend on the order its terms were created: the same query was measured to take 0.2 s
    alone and to time out after a long session in the shared context).
    """
    import z3

    ctx = z3.Context()
    s = strategy.solver(ctx)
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
