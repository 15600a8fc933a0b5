r"""(27), (28): the per-step Lyapunov decrease of :math:`V_t = \|\tilde\theta_0 - \tilde\theta_0(t)\|^2` (26).

For every admissible true vector (:math:`|y_t - \chi_{t-1}^T \theta_0^*| \le \varepsilon^* + D^* g_t`, (3), (6),
(7)) the checks ask z3 to refute

.. math::

    \begin{aligned}
    &(27a) && V_t - V_{t-1} \le -\gamma_t (2 - \gamma_t) f_0^2 / N_t \\
    &(27b) && V_t - V_{t-1} \le -\gamma_{\min} (2 - \gamma_{\max}) f_0^2 / N_t \\
    &(28) && V_t \le V_{t-1}
    \end{aligned}

where ``estimate_next``, :math:`\gamma_t`, :math:`\bar e_t`, :math:`f_0` and the normalization :math:`N_t` (``norm2``)
are the
translated outputs of the law's own CasADi Function (any law: a baseline or a user's own;
:math:`V` is on the first d + 3 entries of its state). One query is tried first, then a split by
hand on the sign of :math:`\bar e_t` and on whether the dead zone is active. For the printed normalization and
the printed dead-zone sign a counterexample is searched with the worst-case witness
truth (:math:`\theta_0^* = \theta_0(t-1)`, :math:`D^* = D_{t-1}`,
:math:`\varepsilon^* = \varepsilon_{t-1} + |\bar e_t| - D_0(t)`, for which
:math:`w_t^T (\tilde\theta_0 - \tilde\theta_0(t-1)) = |\bar e_t| - D_0(t)`) and confirmed exactly and through the
CasADi Function. :func:`check_exact_condition` proves when (27a)/(28) hold for a given
normalization: iff :math:`\|w_t\|^2 \le N_t`, resp. :math:`\gamma_t \|w_t\|^2 \le 2 N_t`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from symadapt import EstimatorLaw
from symadapt.symbolic import TranslationError

from . import _agree, _lawterms, _prover
from ._common import candidate_points, full_state, gain_of, gain_range
from ._memo import Memo
from .evidence import Finding, Method, Verdict, found

# Numerical tolerance of the CasADi re-check of a counterexample: the violation must exceed
# this (relative to max(1, |V|)) in double precision, well above rounding (~1e-15).
RECHECK_TOL = 1e-9


@dataclass(frozen=True)
class Decrease:
    """One form of the per-step decrease V_t - V_{t-1} <= rhs: (27a), (27b) or (28).

    The same object gives the right-hand side to the z3 query on the law's graph
    (:func:`prove_smt`), to the scalar theorem for every d (:func:`proofs_checks.dimfree.prove_scalar`)
    and to the numeric cross-check and the witnesses (:func:`cross_check`, :func:`find_counterexample`).

    Attributes
    ----------
    claim : str
        The id of the claim it is: "lyapunov-27a", "lyapunov-27b", "lyapunov-28".
    rhs_text : str
        The right-hand side as printed in the claim's statement.
    uses_range : bool
        The right-hand side is -k f0^2/N_t with k = gamma_min (2 - gamma_max) of the law's
        declared gain range (27b), rather than a function of the step alone.
    """

    claim: str
    rhs_text: str
    uses_range: bool = False

    def constant(self, law: EstimatorLaw, const=float):
        """k = gamma_min (2 - gamma_max) of (27b) in the number type ``const`` (``float``,
        ``_prover.rational``), None for a form that needs no gain range."""
        if not self.uses_range:
            return None
        gmin, gmax = gain_range(law)
        return const(gmin) * (2 - const(gmax))

    def rhs(self, gamma, f0, n2, k):
        """The right-hand side at gamma_t, f0, N_t (``n2``) and ``k`` (:meth:`constant`):
        -gamma(2-gamma) f0^2/N (27a), -k f0^2/N (27b), 0 (28); z3 terms, doubles and arrays alike."""
        if self.uses_range:
            return -k * f0 * f0 / n2
        if self.claim == "lyapunov-27a":
            return -gamma * (2 - gamma) * f0 * f0 / n2
        return 0

    def __str__(self) -> str:
        """The claim's statement: "V_t <= V_{t-1}" (28), else "V_t - V_{t-1} <= rhs"."""
        return "V_t <= V_{t-1}" if self.rhs_text == "0" else f"V_t - V_{{t-1}} <= {self.rhs_text}"


#: (27a), (27b), (28)
DECREASE_27A = Decrease("lyapunov-27a", "-gamma_t(2-gamma_t) f0^2/N_t")
DECREASE_27B = Decrease("lyapunov-27b", "-gamma_min(2-gamma_max) f0^2/N_t", uses_range=True)
DECREASE_28 = Decrease("lyapunov-28", "0")
#: claim id -> its decrease
DECREASES = {f.claim: f for f in (DECREASE_27A, DECREASE_27B, DECREASE_28)}


def decrease(form) -> Decrease:
    """``form`` as a :class:`Decrease`: the object itself or its claim id.

    Raises
    ------
    symadapt.ValidationError
        Neither (naming ``form``).
    """
    if isinstance(form, Decrease):
        return form
    if form in DECREASES:
        return DECREASES[form]
    from symadapt import ValidationError

    raise ValidationError("form", f"a Decrease or one of {sorted(DECREASES)}", form)


def _claim_term(form: Decrease, T: _lawterms.LawTerms, k):
    """The z3 claim ``form`` on the translated step: V_t - V_{t-1} <= rhs."""
    o = T.out
    return T.V(o["estimate_next"]) - T.V(T.est) <= form.rhs(o["gamma"], o["f0"], o["norm2"], k)


def _margin(form: Decrease, true, est, est_next, gamma, f0, n2, k):
    """Margins (rhs - lhs)/max(1, V_{t-1}) of ``form`` (negative = violated) in double
    precision; rows of (B, .) arrays or single points alike (the first d + 3 entries of
    the states)."""
    n = true.shape[-1]
    V0 = np.sum((true - est[..., :n]) ** 2, axis=-1)
    dV = np.sum((true - est_next[..., :n]) ** 2, axis=-1) - V0
    return (form.rhs(gamma, f0, n2, k) - dV) / np.maximum(1.0, V0)


def _included(law: EstimatorLaw) -> str:
    gain = getattr(law, "gain", None)
    return f"{type(gain).__name__} subgraph included" if gain is not None else "the law's own Function"


def check(form: Decrease | str, law: EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    """Prove or refute (27a), (27b) or (28) for ``law`` (its own expressions).

    Parameters
    ----------
    form : Decrease or str
        The decrease decided (:data:`DECREASES`), or its claim id.
    law : symadapt.EstimatorLaw
        Any law; (27b) needs a gain policy (its declared range).
    timeout_ms : int
        Timeout of each z3 query (the one query, each case of the split, the lemmas).

    Returns
    -------
    Finding
        PROVED (z3, with the numeric cross-check's worst margin), REFUTED (a witness, or a
        z3 model on the law's whole Function, confirmed exactly and through CasADi:
        :func:`model_counterexample`) or INCONCLUSIVE.

    Raises
    ------
    symadapt.ValidationError
        (27b) for a law without a gain policy (naming ``law``).
    """
    form = decrease(form)
    t0 = time.perf_counter()
    # the law's own Function, gain policy subgraph included (no abstraction of gamma_t)
    how = _included(law)
    if form.uses_range:
        gmin, gmax = gain_range(law)
        if not gmin * (2 - gmax) > 0:
            # (27b) is only a decrease when gamma_min (2 - gamma_max) > 0, as (25) demands
            cex = find_counterexample(DECREASE_28, law)
            return found(t0, Method.WITNESS, Verdict.REFUTED, margin=gmin * (2 - gmax), counterexample=cex,
                         detail=f"gamma_min(2-gamma_max) = {gmin * (2 - gmax):g} <= 0"
                         + (f"; V increases: {_describe(cex)}" if cex else ""))
    # cheap first: readable witness points (a refutation needs no proof attempt)
    cex = find_counterexample(form, law)
    if cex is not None:
        return found(t0, Method.WITNESS, Verdict.REFUTED, margin=cex["margin"], counterexample=cex,
                     detail=_describe(cex))
    # (27b) is proved as (27a) plus gamma_t in [gamma_min, gamma_max] plus a scalar lemma
    # (lemma chaining, each step by z3):
    # gamma in [gamma_min, gamma_max], q >= 0, dV <= -gamma(2-gamma) q  =>  dV <= -gamma_min(2-gamma_max) q
    out = _proof(DECREASE_27A if form.uses_range else form, law, timeout_ms)
    how = ("one query" if len(out.cases) == 1 else "4-case split (sign(ebar), dead zone), coverage proved") + ", " + how
    how += f"; {out.route}" if out.route else ""
    if out.status == "unsat" and form.uses_range:
        from .gain_law import check_range

        rng = check_range(law, timeout_ms=timeout_ms)
        lem = _scalar_lemma(gmin, gmax, timeout_ms)
        if lem.status != "unsat" or rng.verdict is not Verdict.PROVED:
            lem.status = "unknown" if lem.status == "unsat" else lem.status
        if lem.status == "unsat":
            return _proved(form, law, f"(27a) + gamma_t range (gain-25) + scalar lemma; {how}", t0)
        out = lem
    elif out.status == "unsat":
        return _proved(form, law, how, t0)
    if out.status == "sat" and form.uses_range:  # a model of (27a) need not violate (27b): ask for one
        out = prove_smt(form, law, timeout_ms=timeout_ms, split=True)
    cex = model_counterexample(form, law, out.model) if out.status == "sat" and out.model else None
    if cex is not None:
        return found(t0, Method.SMT, Verdict.REFUTED, margin=cex["margin"], counterexample=cex,
                     detail=f"z3 model on the law's whole Function ({cex['confirmed']}): {_describe(cex)}")
    return found(t0, Method.SMT, Verdict.INCONCLUSIVE,
                 detail=f"z3 {out.status} ({how}); no counterexample among witness points")


# first attempt of the automatic mode: one query with this timeout, then the case split
ONE_QUERY_TIMEOUT_MS = _prover.ONE_QUERY_TIMEOUT_MS


_PROOFS = Memo()


def _proof(form: Decrease, law: EstimatorLaw, timeout_ms: int):
    """:func:`prove_smt` with the split (steadier than one query on these graphs), cached by
    the law's graph and declared range ((27b) reuses the proof of (27a))."""
    key = (form.claim, law.casadi_function().serialize(), repr(getattr(law, "gain", None)), timeout_ms)
    if key not in _PROOFS:
        _PROOFS[key] = prove_smt(form, law, timeout_ms=timeout_ms, split=True)
    return _PROOFS[key]


def prove_smt(form: Decrease | str, law: EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS,
              split: bool | None = True):
    r"""The z3 query of (27a), (27b) or (28) for the law (gain policy included).

    Hypotheses: an admissible truth. The claim includes :math:`N_t > 0` and that no divisor of the
    graph vanishes. The terms are those of :func:`_agree.step_terms`: the free-gamma twin
    with :math:`\gamma` in the declared range when the agreement lemma holds (so the proof is about
    the law itself), else the law's whole Function; a query that is not unsat on the twin
    is repeated on the law's whole Function.

    Parameters
    ----------
    form : Decrease or str
        The decrease (:data:`DECREASES`), or its claim id.
    law : symadapt.EstimatorLaw
        The law whose Function is translated; (27b) reads its policy's range.
    timeout_ms : int
        Timeout of each query (the one query gets at most ONE_QUERY_TIMEOUT_MS).
    split : bool or None
        True: the cases :math:`\operatorname{sign}(\bar e_t)` x dead zone active (4 queries, and the coverage
        query); False: one query; None: the one query first (measured faster with the ebar
        change of variables, benchmarks/bench_proofs.py), the split as fallback.

    Returns
    -------
    _prover.Outcome
        ``cases`` tells which route was used, ``route`` on which terms.
    """
    form = decrease(form)
    import z3

    def build(T):
        o = T.out
        hyps = T.admissible() + T.side
        claim = _claim_term(form, T, form.constant(law, _prover.rational))
        act = o["active"] == 1
        cases = [(o["ebar"] > 0, act), (o["ebar"] < 0, act), (o["ebar"] == 0, act), (z3.Not(act),)]
        # N_t > 0 is part of what is proved: the divisor of (20) never vanishes
        return hyps, z3.And(claim, o["norm2"] > 0, T.defined()), (cases if split is not False else [()])

    return _agree.prove_step(law, build, ebar_variable=True, timeout_ms=timeout_ms, single_first=split is None,
                             truth=True)[0]


def _proved(form, law, how, t0) -> Finding:
    """A PROVED finding, with the numeric cross-check's worst margin (must not contradict)."""
    worst, n = cross_check(form, law)
    if worst < -CROSS_TOL:
        return found(t0, Method.SMT, Verdict.INCONCLUSIVE, margin=worst, samples=n,
                     detail=f"z3 says proved but the numeric cross-check violates it: {worst:.3g}")
    return found(t0, Method.SMT, Verdict.PROVED, margin=worst, samples=n,
                 detail=how + "; numeric cross-check (samples + Nelder-Mead) agrees")


def _scalar_lemma(gmin: float, gmax: float, timeout_ms: int):
    import z3

    gam, q, dV = z3.Reals("gamma q dV")
    R = _prover.rational
    hyps = [gam >= R(gmin), gam <= R(gmax), q >= 0, dV <= -gam * (2 - gam) * q]
    return _prover.prove(hyps, dV <= -R(gmin) * (2 - R(gmax)) * q, timeout_ms=timeout_ms)


def _describe(cex) -> str:
    return f"g={cex['g']:g}, gamma={cex['gamma']:g}, ebar={cex['ebar']:g}, f0={cex['f0']:g}, dV={cex['dV']:.4g}"


def witness_truth(law: EstimatorLaw, est, ebar: float, D0: float) -> np.ndarray:
    r"""The worst-case admissible true vector for a step with :math:`|\bar e| > D_0`.

    :math:`\theta_0^* = \theta_0`, :math:`D^* = D`, :math:`\varepsilon^* = \varepsilon + |\bar e| - D_0` (then
    :math:`y = \chi^T \theta_0^* + \bar e` and :math:`|\bar e| = \varepsilon^* + D^* g`).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
    est : array_like
        The state at t - 1 (its first d + 3 entries are used).
    ebar, D0 : float
        (16) and (21) of the step.

    Returns
    -------
    numpy.ndarray
        :math:`[\theta^*, b^*, D^*, \varepsilon^*]` (19).
    """
    d = law.d
    true = np.array(est[: d + 3], float).copy()
    true[d + 2] = est[d + 2] + abs(ebar) - D0
    return true


def find_counterexample(form: Decrease | str, law: EstimatorLaw) -> dict | None:
    r"""A concrete violation of ``form`` for ``law`` at its own :math:`\gamma_t`, or None.

    Tries readable candidate points with the witness truth, each confirmed (i) exactly with
    the z3 translation of the law's Function evaluated in rationals and (ii) in double
    precision through the CasADi Function.

    Parameters
    ----------
    form : Decrease or str
        The decrease (:data:`DECREASES`), or its claim id.
    law : symadapt.EstimatorLaw
        The law evaluated at the candidate points of ``_common.candidate_points``.

    Returns
    -------
    dict or None
        The point, the truth, the step's values, V before and after, the margin.
    """
    form = decrease(form)
    k = form.constant(law)
    f = law.casadi_function()
    T = None
    for est, chi, g, y in candidate_points(law):
        res = f(estimate=np.array(est), chi=np.array(chi), g=g, y=y)
        ebar, D0, f0 = float(res["ebar"]), float(res["D0"]), float(res["f0"])
        if abs(ebar) <= D0 or f0 == 0:
            continue
        true = witness_truth(law, est, ebar, D0)
        if true[law.d + 1] < 0 or true[law.d + 2] < 0:
            continue
        est_next = np.array(res["estimate_next"]).ravel()
        gamma, n2 = float(res["gamma"]), float(res["norm2"])
        margin = float(_margin(form, true, np.array(est), est_next, gamma, f0, n2, k))
        if margin >= -RECHECK_TOL:
            continue
        # exact confirmation through the translated graph (rationals, no rounding)
        if T is None:
            T = _lawterms.law_terms(law, free_gamma=False)
            term = _claim_term(form, T, form.constant(law, _prover.rational))
        asg = dict(zip(T.variables(), list(est) + list(chi) + [g, y] + list(true), strict=True))
        adm = all(_prover.exact(h, asg) == 1 for h in T.admissible())
        if not adm or _prover.exact(term, asg) != 0:
            continue
        V0 = float(np.sum((true - est[: law.d + 3]) ** 2))
        V1 = float(np.sum((true - est_next[: law.d + 3]) ** 2))
        return dict(
            estimate=list(est),
            chi=list(chi),
            g=g,
            y=y,
            true=[float(x) for x in true],
            gamma=gamma,
            ebar=ebar,
            D0=D0,
            f0=f0,
            norm2=n2,
            V_prev=V0,
            V_next=V1,
            dV=V1 - V0,
            margin=margin,
            confirmed="exact (z3 rationals) and CasADi double",
        )
    return None


def model_counterexample(form: Decrease | str, law: EstimatorLaw, model: dict) -> dict | None:
    r"""A z3 model of the negated ``form`` on the law's whole Function, re-checked, or None.

    The model (inputs, with :math:`y = \bar e + \chi^T \theta_0`, and the truth) is confirmed (i)
    exactly: the admissibility hypotheses hold and the claim fails, in rationals through the
    translated graph, and (ii) in double precision through the CasADi Function (the margin
    below ``-RECHECK_TOL``).

    Parameters
    ----------
    form : Decrease or str
        The decrease (:data:`DECREASES`), or its claim id.
    law : symadapt.EstimatorLaw
        The law whose Function the model is a point of.
    model : dict
        Variable name -> Fraction (an ``_prover.Outcome`` model with the truth).

    Returns
    -------
    dict or None
        As :func:`find_counterexample`.
    """
    form = decrease(form)
    T = _lawterms.law_terms(law, free_gamma=False, ebar_variable=True)
    if any(str(v) not in model for v in T.variables()):
        return None
    asg = {v: model[str(v)] for v in T.variables()}
    term = _claim_term(form, T, form.constant(law, _prover.rational))
    try:
        if not all(_prover.exact(h, asg) == 1 for h in T.admissible()) or _prover.exact(term, asg) != 0:
            return None
    except (TranslationError, ZeroDivisionError):
        return None
    est, chi, g, y = T.inputs_at({k: float(v) for k, v in model.items()})
    true = np.array([float(model[str(v)]) for v in T.true])
    res = _lawterms.casadi_eval(law, est, chi, g, y)
    gamma, f0, n2 = float(res["gamma"][0]), float(res["f0"][0]), float(res["norm2"][0])
    k = form.constant(law)
    margin = float(_margin(form, true, np.array(est), res["estimate_next"], gamma, f0, n2, k))
    if not margin < -RECHECK_TOL:
        return None
    V0 = float(np.sum((true - np.array(est[: law.d + 3])) ** 2))
    V1 = float(np.sum((true - res["estimate_next"][: law.d + 3]) ** 2))
    return dict(estimate=est, chi=chi, g=g, y=y, true=true.tolist(), gamma=gamma, ebar=float(res["ebar"][0]),
                D0=float(res["D0"][0]), f0=f0, norm2=n2, V_prev=V0, V_next=V1, dV=V1 - V0, margin=margin,
                confirmed="exact (z3 rationals) and CasADi double")


def check_exact_condition(law: EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""When (27a)/(28) hold, for a law with the corrected dead-zone sign and any normalization.

    With :math:`s = \operatorname{sign}(\bar e_t)` and :math:`\|w_t\|^2 = s^2 \|\chi\|^2 + g^2 + 1` (17), for an active
    step

    .. math::

        \begin{aligned}
        &(27a) \text{ for every admissible truth} &&\iff \|w_t\|^2 \le N_t \\
        &(28) \text{ for every admissible truth} &&\iff \gamma_t \|w_t\|^2 \le 2 N_t
        \end{aligned}

    :math:`\Rightarrow` by the witness truth (both sides proved by z3 over all estimates, regressors,
    :math:`g_t`, :math:`y_t` and :math:`\gamma \in (0, 2)`, on the free-gamma twin; the agreement lemma
    (:func:`_agree.gamma_cut`) makes it a statement about the law itself). Then the law's own
    :math:`N_t` is decided on its graph and compared with what its variant states: for the
    corrected law :math:`\|w_t\|^2 \le N_t` on every active step ((27a) always), for the printed
    normalization :math:`\|w_t\|^2 \le N_t` iff :math:`g_t \le 1`; a law whose :math:`N_t` does not meet its variant's
    statement (a subclass without the :math:`g^2` term) is refuted with a z3 model.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy (:math:`\gamma_t` is made a free variable in (0, 2)).
    timeout_ms : int
        Timeout of each query.

    Returns
    -------
    Finding
        PROVED with the law's condition in the detail; REFUTED when the law's :math:`N_t`
        contradicts its variant; NOT_CHECKABLE when :math:`f_0` is not :math:`|\bar e| - D_0` on active steps
        (the printed dead-zone sign) or the law is not its free-gamma twin; INCONCLUSIVE
        with the log of the queries.

    Raises
    ------
    symadapt.ValidationError
        ``law`` has no gain policy to replace by the free :math:`\gamma_t`, or takes :math:`\gamma_t` from
        somewhere else than ``law.gain``.
    """
    import z3

    t0 = time.perf_counter()
    gain_of(law)
    T = _lawterms.law_terms(law, free_gamma=True, ebar_variable=True)
    cut = _agree.gamma_cut(law, timeout_ms=timeout_ms)
    if not cut.holds:
        return found(t0, Method.SMT, Verdict.NOT_CHECKABLE, detail=f"the law is not its free-gamma twin: {cut.detail}")
    o = T.out
    gam, f0, n2, ebar = o["gamma"], o["f0"], o["norm2"], o["ebar"]
    d = law.d
    base = T.admissible() + [T.gamma_in > 0, T.gamma_in < 2, T.est[d + 1] >= 0, T.est[d + 2] >= 0] + T.side
    hyps = base + [o["active"] == 1]
    sides = [(ebar > 0,), (ebar < 0,), (ebar == 0,)]
    # the statement is about the corrected dead zone: f0 = |ebar| - D0 on every active step
    pre = _prover.prove(hyps, f0 == z3.If(ebar >= 0, ebar, -ebar) - o["D0"], cases=sides, timeout_ms=timeout_ms)
    if pre.status != "unsat":
        return found(t0, Method.SMT, Verdict.NOT_CHECKABLE,
                     detail=f"stated for f0 = |ebar| - D0 on active steps (the corrected dead zone): z3 {pre.status}")
    chi2 = sum(c * c for c in T.chi)
    dV = T.V(o["estimate_next"]) - T.V(T.est)
    c27 = dV <= -gam * (2 - gam) * f0 * f0 / n2
    c28 = dV <= 0
    # witness truth: theta0* = theta0, D* = D, eps* = eps + f0 (f0 = |ebar| - D0 here)
    wit = [a == b for a, b in zip(T.true[: d + 2], T.est[: d + 2], strict=True)]
    wit.append(T.true[d + 2] == T.est[d + 2] + f0)
    log = []
    # ||w||^2 = ||chi||^2 + g^2 + 1 when ebar != 0; ebar = 0 cannot be active when D, eps,
    # g >= 0 (then D0 >= 0 = |ebar| gives f0 = 0): that case of each split is empty
    w2 = chi2 + T.g * T.g + 1
    queries = [
        ("27a if", hyps + [w2 <= n2], c27),
        ("28 if", hyps + [gam * w2 <= 2 * n2], c28),
        ("27a only if", hyps + wit + [w2 > n2], z3.Not(c27)),
        ("28 only if", hyps + wit + [gam * w2 > 2 * n2], z3.Not(c28)),
    ]
    variables = T.inputs + T.true
    for name, h, c in queries:
        r = _prover.prove(h, c, cases=sides, timeout_ms=timeout_ms, variables=variables)
        log.append(f"{name} {r.status} {r.seconds:.2f}s")
        if r.status == "sat" and _prover.confirm(r.model, h, c, variables):
            model = {k: float(v) for k, v in r.model.items()}
            return found(t0, Method.SMT, Verdict.REFUTED, counterexample=model,
                         detail=f"'{name}' fails at a z3 model re-checked exactly (g = {model['g']:g}): the law's "
                         "reported N_t is not the normalization its update uses")
        if r.status != "unsat":
            return found(t0, Method.SMT, Verdict.INCONCLUSIVE, detail="; ".join(log))
    # the law's own N_t: which side of the condition is it on?
    nz = hyps + [ebar != 0]
    always = _prover.prove(nz, w2 <= n2, cases=sides[:2], timeout_ms=timeout_ms, variables=T.inputs)
    variant = getattr(law, "variant", None)
    stated = "corrected" if variant is not None and not variant.printed_normalization else (
        "printed" if variant is not None else None)
    if stated == "printed":
        iff = _prover.prove(nz, (w2 <= n2) == (T.g <= 1), cases=sides[:2], timeout_ms=timeout_ms, variables=T.inputs)
        if iff.status == "unsat":
            return found(t0, Method.SMT, Verdict.PROVED, detail="printed N_t: ||w||^2 <= N_t iff g_t <= 1 (proved), so "
                         "(27a) iff g_t <= 1; 4 implications x 3 cases, coverage proved; agreement lemma")
        return _law_condition_refuted(t0, iff, "printed normalization: ||w||^2 <= N_t iff g_t <= 1")
    if always.status == "unsat":
        return found(t0, Method.SMT, Verdict.PROVED, detail="||w||^2 <= N_t on every active step (proved): (27a) "
                     "always; 4 implications x 3 cases, coverage proved; agreement lemma")
    if stated == "corrected":
        return _law_condition_refuted(t0, always, "corrected law: ||w||^2 <= N_t on every active step")
    return found(t0, Method.SMT, Verdict.PROVED, detail=f"the equivalences hold; ||w||^2 <= N_t always: z3 "
                 f"{always.status} (so (27a) only where it holds); agreement lemma")


def _law_condition_refuted(t0, out, what: str) -> Finding:
    """The law's N_t contradicts what its variant states (a z3 model), or INCONCLUSIVE."""
    if out.status != "sat":
        return found(t0, Method.SMT, Verdict.INCONCLUSIVE, detail=f"{what}: z3 {out.status}")
    model = {k: float(v) for k, v in out.model.items()}
    return found(t0, Method.SMT, Verdict.REFUTED, counterexample=model,
                 detail=f"{what} fails (z3 model, g = {model.get('g', float('nan')):g}): by the proved equivalence "
                 "(27a) fails there for the witness truth")


# Numeric cross-check of a proof: random admissible steps plus an adversarial local search.
# A margin below -CROSS_TOL (relative) would contradict the proof (e.g. a translator bug)
# and turns the verdict to INCONCLUSIVE.
CROSS_SAMPLES = 2000
CROSS_TOL = 1e-9


def _margins(form, law, est, chi, g, true, nfrac, k):
    """Vectorized margins (rhs - lhs)/max(1, V) of ``form`` at B random steps."""
    d = law.d
    B = est.shape[0]
    bound = true[:, d + 2] + true[:, d + 1] * g
    y = np.sum(chi * true[:, : d + 1], axis=1) + nfrac * bound
    F = law.casadi_function().map(B)
    state = full_state(law, est)
    res = F(estimate=state.T, chi=chi.T, g=g[None, :], y=y[None, :])
    est_next = np.array(res["estimate_next"]).T
    gam, f0, n2 = (np.array(res[key]).ravel() for key in ("gamma", "f0", "norm2"))
    return _margin(form, true, state, est_next, gam, f0, n2, k)


def cross_check(form: Decrease | str, law: EstimatorLaw, *, n: int = CROSS_SAMPLES,
                seed: int = 0) -> tuple[float, int]:
    r"""Worst margin of ``form`` over random admissible steps and a local search.

    n random steps (:math:`g \in [0, 3]`, a third of them with the disturbance at its bound; the
    law's extra state, if any, at its initial value) and a Nelder-Mead search from the
    worst one.

    Parameters
    ----------
    form : Decrease or str
        The decrease sampled, or its claim id.
    law : symadapt.EstimatorLaw
        The law whose Function is mapped over the samples.
    n : int
        Number of random steps.
    seed : int
        Seed of the samples.

    Returns
    -------
    worst : float
        Worst relative margin (< 0 violated).
    evaluations : int
        Samples plus local-search evaluations.
    """
    form = decrease(form)
    from scipy.optimize import minimize

    k = form.constant(law)
    d = law.d
    rng = np.random.default_rng(seed)
    est = rng.normal(size=(n, d + 3))
    est[:, d + 1 :] = np.abs(est[:, d + 1 :])
    chi = rng.normal(scale=2.0, size=(n, d + 1))
    g = rng.uniform(0, 3, n)
    true = rng.normal(size=(n, d + 3))
    true[:, d + 1 :] = np.abs(true[:, d + 1 :])
    nfrac = np.where(rng.random(n) < 1 / 3, rng.choice([-1.0, 1.0], n), rng.uniform(-1, 1, n))
    m = _margins(form, law, est, chi, g, true, nfrac, k)
    i = int(np.argmin(m))
    worst = float(m[i])
    z0 = np.concatenate([est[i], chi[i], [g[i]], true[i], [np.arctanh(np.clip(nfrac[i], -0.999, 0.999))]])

    def unpack(z):
        e = z[: d + 3].copy()
        e[d + 1 :] = np.abs(e[d + 1 :])
        c = z[d + 3 : 2 * d + 4]
        gg = abs(z[2 * d + 4])
        t = z[2 * d + 5 : 3 * d + 8].copy()
        t[d + 1 :] = np.abs(t[d + 1 :])
        return e[None], c[None], np.array([gg]), t[None], np.array([np.tanh(z[-1])])

    def obj(z):
        return float(_margins(form, law, *unpack(z), k)[0])

    r = minimize(obj, z0, method="Nelder-Mead", options=dict(maxiter=400, xatol=1e-10, fatol=1e-14))
    return min(worst, float(r.fun)), n + int(r.nfev)
