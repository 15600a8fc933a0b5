r"""The agreement lemma: per-step claims proved on the free-:math:`\gamma` twin hold for the law itself.

A claim proved on the law's free-:math:`\gamma` twin (:func:`proofs_checks._lawterms.law_function` with
``free_gamma``: the law's own code with :math:`\gamma_t` a free variable) for every :math:`\gamma` in the
declared range :math:`[\gamma_{\min}, \gamma_{\max}]` holds for the law itself once z3 has proved, on the
law's whole Function (:func:`gamma_cut`), that every output of the law equals the twin's output at
:math:`\gamma_{in} = \gamma_t`, the law's own gain, and

.. math::

    \gamma_{\min} \le \gamma_t \le \gamma_{\max}

(for the paper's law the equality of the :math:`b` component says that the policy's
floating-point guard never acts in exact arithmetic). The twin has no policy subgraph,
which makes the nonlinear queries of (20), (27), (28) much easier; :func:`prove_step`
tries the twin first and decides anything else on the law's whole Function, so a model is
always a point of the law.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as cs

from symadapt import EstimatorLaw, GainPolicy, ValidationError
from symadapt.law.protocol import EXPRESSION_KEYS
from symadapt.symbolic import to_z3

from ._lawterms import law_function, law_terms
from ._memo import Memo
from ._prover import ONE_QUERY_TIMEOUT_MS, QUERY_TIMEOUT_MS, prove, rational


@dataclass(frozen=True)
class Cut:
    r"""The agreement lemma of :func:`gamma_cut`.

    Attributes
    ----------
    status : str
        "unsat" when proved; "sat", "unknown", "uncovered" or "refused" (the law cannot be
        abstracted: see ``detail``) otherwise.
    detail : str
        What was proved, or why not.
    gmin, gmax : float
        The declared range the free :math:`\gamma` is bounded by.
    seconds : float
        Solver time.
    """

    status: str
    detail: str
    gmin: float
    gmax: float
    seconds: float = 0.0

    @property
    def holds(self) -> bool:
        """True when the lemma is proved (proofs on the bounded twin then hold for the law)."""
        return self.status == "unsat"


_CUTS = Memo()


def gamma_cut(law: EstimatorLaw, *, timeout_ms: int = QUERY_TIMEOUT_MS) -> Cut | None:
    r"""Prove that the law is its free-:math:`\gamma` twin at its own :math:`\gamma_t`, and :math:`\gamma_t` is in
    range.

    For every estimate, regressor, :math:`g_t \ge 0` and :math:`y_t`, with :math:`\gamma_t` the law's ``gamma``
    output: every output of the law's Function equals the output of the free-:math:`\gamma` twin
    (:func:`law_function` with ``free_gamma``) at :math:`\gamma_{in} = \gamma_t`, and
    :math:`\gamma_{\min} \le \gamma_t \le \gamma_{\max}` (the declared range). Then a claim proved on the twin
    for every :math:`\gamma_{in}` in the range holds for the law itself. For the paper's law the equality of
    the :math:`b` component says that the policy's floating-point guard never acts in exact arithmetic.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law; None is returned for a law without a gain policy.
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Cut or None
        Cached by the serialized graphs and the range.
    """
    import z3

    gain = getattr(law, "gain", None)
    if not isinstance(gain, GainPolicy):
        return None
    t0 = time.perf_counter()
    gmin, gmax = float(gain.gamma_min), float(gain.gamma_max)
    try:
        twin = law_function(law, free_gamma=True)
    except ValidationError as exc:
        return Cut("refused", str(exc), gmin, gmax)
    A = law.casadi_function()
    # the lemma is about the two graphs and the declared range only: cached by them
    key = (A.serialize(), twin.serialize(), gmin, gmax, timeout_ms)
    if key in _CUTS:
        return _CUTS[key]
    d = law.d
    est, chi, g, y = (cs.SX.sym("estimate", law.n_estimate), cs.SX.sym("chi", d + 1), cs.SX.sym("g"),
                      cs.SX.sym("y"))
    a = A(estimate=est, chi=chi, g=g, y=y)
    w = twin(estimate=est, chi=chi, g=g, y=y, gamma_in=a["gamma"])
    names = [f"a_{k}" for k in EXPRESSION_KEYS] + [f"w_{k}" for k in EXPRESSION_KEYS]
    F = cs.Function("agreement", [est, chi, g, y], [a[k] for k in EXPRESSION_KEYS] + [w[k] for k in EXPRESSION_KEYS],
                    ["estimate", "chi", "g", "y"], names)
    E = [z3.Real(f"estimate_{i + 1}") for i in range(law.n_estimate)]
    X = [z3.Real(f"chi_{i + 1}") for i in range(d + 1)]
    G, Y = z3.Real("g"), z3.Real("y")
    tr = to_z3(F, {"estimate": E, "chi": X, "g": [G], "y": [Y]})
    o = tr.outputs
    gam = o["a_gamma"][0]
    same = [u == v for k in EXPRESSION_KEYS for u, v in zip(o[f"a_{k}"], o[f"w_{k}"], strict=True)]
    claim = z3.And(*same, gam >= rational(gmin), gam <= rational(gmax))
    hyps = [G >= 0] + tr.side_conditions
    out = prove(hyps, claim, timeout_ms=min(timeout_ms, 3000))
    if out.status != "unsat":
        eb, act = o["a_ebar"][0], o["a_active"][0] == 1
        out = prove(hyps, claim, cases=[(eb > 0, act), (eb < 0, act), (eb == 0, act), (z3.Not(act),)],
                    timeout_ms=timeout_ms)
    cut = Cut(out.status, "the law's Function = its free-gamma twin at gamma_t, gamma_t in "
              f"[{gmin:g}, {gmax:g}]" if out.status == "unsat" else f"agreement lemma: z3 {out.status}",
              gmin, gmax, time.perf_counter() - t0)
    if out.status in ("unsat", "sat"):  # a timeout is not remembered: a later claim tries again
        _CUTS[key] = cut
    return cut


def step_terms(law: EstimatorLaw, *, ebar_variable: bool = False, timeout_ms: int = QUERY_TIMEOUT_MS):
    r"""The terms a per-step claim is proved on: the bounded free-:math:`\gamma` twin when :func:`gamma_cut`
    holds, else the law's whole Function.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.
    ebar_variable : bool
        As for :func:`law_terms`.
    timeout_ms : int
        z3 per-query timeout of the agreement lemma.

    Returns
    -------
    T : LawTerms
    extra : list
        Hypotheses to add (:math:`\gamma_{\min} \le \gamma_{in} \le \gamma_{\max}` for the twin).
    how : str
        Which route, for the detail of a proof.
    """
    cut = gamma_cut(law, timeout_ms=timeout_ms)
    if cut is not None and cut.holds:
        T = law_terms(law, free_gamma=True, ebar_variable=ebar_variable)
        extra = [T.gamma_in >= rational(cut.gmin), T.gamma_in <= rational(cut.gmax)]
        return T, extra, "gamma_t free in the declared range + agreement lemma (the law = that twin)"
    T = law_terms(law, free_gamma=False, ebar_variable=ebar_variable)
    why = "" if cut is None else f" ({cut.detail})"
    return T, [], "the law's whole Function" + why


def prove_step(law: EstimatorLaw, build, *, ebar_variable: bool = False, timeout_ms: int = QUERY_TIMEOUT_MS,
               single_first: bool = False, truth: bool = False):
    """Prove a per-step claim through :func:`step_terms`, falling back to the law's whole Function.

    ``build(T)`` returns ``(hyps, claim, cases)`` for terms ``T``. On the bounded twin a
    proof is final (with the agreement lemma); anything else is decided on the law's own
    Function, so a model is always a point of the law itself.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.
    build : callable
        ``build(T) -> (hyps, claim, cases)``.
    ebar_variable : bool
        As for :func:`law_terms`.
    timeout_ms : int
        z3 per-query timeout.
    single_first : bool
        Try one query (at most ``ONE_QUERY_TIMEOUT_MS``) before the split.
    truth : bool
        A model also reports the true vector (``T.variables()``), for claims about it.

    Returns
    -------
    outcome : Outcome
    T : LawTerms
        The terms the outcome is about (a model's variables are ``T.inputs``).
    how : str
        The route.
    """
    T, extra, how = step_terms(law, ebar_variable=ebar_variable, timeout_ms=timeout_ms)
    routes = [(T, extra, how)]
    if extra:  # a model of the twin need not be a point of the law: decide those on the law itself
        routes.append((law_terms(law, free_gamma=False, ebar_variable=ebar_variable), [],
                       "the law's whole Function"))
    out = None
    for T, extra, how in routes:
        hyps, claim, cases = build(T)
        hyps = list(hyps) + extra
        attempts = ([dict(timeout_ms=min(timeout_ms, ONE_QUERY_TIMEOUT_MS))] if single_first else []) + [
            dict(cases=cases, timeout_ms=timeout_ms)]
        for kw in attempts:
            out = prove(hyps, claim, variables=T.variables() if truth else T.inputs, **kw)
            out.route = how
            if out.status == "unsat" or (out.status == "sat" and not extra):
                return out, T, how
    return out, T, how
