r"""The trajectory statements of Lemma a), b), (28)-(31) as reductions to the per-step proofs.

On every closed-loop trajectory of a plant whose true vector satisfies (14) at every step
(``compat-14``, proved for the plant's own output expression), each step is an instance of
the per-step claims, which hold for every admissible truth. The trajectory statements then
follow by induction over :math:`t` or by telescoping sums; each such step is a small scalar
implication, checked here by z3 (:data:`STEPS`). What is not machine-checked is said in the
detail: the induction schema itself, and, for Lemma a)'s convergence, that a bounded
monotone sequence converges (to a limit that bounds every term). The reductions (their premises
are the claims' ``premises`` in :mod:`proofs_checks.claims`, passed in as results):

``lemma-a``
    ``compat-14``, ``lemma-a-step``, ``lyapunov-28``; :math:`V_t \le V_0` by induction, then
    :math:`(D_t - D^*)^2 \le V_t` gives :math:`D_t \le D^* + \sqrt{V_0}` (:math:`\varepsilon_t` alike)
``lemma-b``, (29)
    ``compat-14``, ``lyapunov-27b``, ``gain-25`` (:math:`k = \gamma_{\min} (2 - \gamma_{\max}) > 0`); the sum
    telescopes: :math:`\sum_{t \le N} f_0^2/N_t \le (V_0 - V_N)/k \le V_0/k`
``traj-28``, (28)
    ``compat-14``, ``lyapunov-28`` at every step
``ratio-30``, (30)
    the premises of ``lemma-b``; :math:`\#\{t \le N : f_0^2/N_t > \eta\} \le V_0/(k \eta)` for
    every :math:`\eta > 0` and :math:`N`, by induction on :math:`N`: this is :math:`f_0^2/N_t \to 0`
``ultimate-31``, (31)
    ``ultimate-step``, ``lemma-a-step``, ``controller-11``:
    :math:`|\bar e_t| - \varepsilon_\infty - D_\infty g_t \le f_0(t)` on every step
    (:math:`\varepsilon_\infty \ge \varepsilon_{t-1}`, :math:`D_\infty \ge D_{t-1}`); :math:`e_t = -\bar e_t`
    at every :math:`t \ge 1`; so (35), :math:`f_0(t) \to 0`, implies the well-posed (31). (35)
    itself needs the Key Technical Lemma and is not proved here.

The statements are about the exact-arithmetic closed loop. The simulated runs of
:mod:`proofs_checks.trajectories` are kept as a cross-check in floating point: a reduction
whose runs disagree is reported inconclusive; a law whose premises are not proved (a
printed form) gets the verdict of its runs.
"""

from __future__ import annotations

import time
from typing import Mapping

import symadapt as sa

from . import _prover
from .evidence import Finding, Method, Result, Verdict, found


def _scalar_steps():
    """The z3-checked steps of the reductions: name -> (hypotheses, claim)."""
    import z3

    V0, Vp, Vt, s, x, xs, r, k, S, a, eta, c, e_p, e_t, L = z3.Reals("V0 Vp Vt s x xs r k S a eta c e_p e_t L")
    return {
        # V_{t-1} <= V_0 and V_t <= V_{t-1}  =>  V_t <= V_0
        "V induction": ([Vp <= V0, Vt <= Vp], Vt <= V0),
        # V_t = s + (x - x*)^2 with s >= 0, V_t <= V_0 = r^2, r >= 0  =>  x <= x* + r
        "cap": ([s >= 0, Vt == s + (x - xs) * (x - xs), Vt <= V0, r >= 0, r * r == V0], x <= xs + r),
        # S_{t-1} <= (V_0 - V_{t-1})/k and k a_t <= V_{t-1} - V_t  =>  S_{t-1} + a_t <= (V_0 - V_t)/k
        "telescoping": ([k > 0, S * k <= V0 - Vp, k * a <= Vp - Vt], (S + a) * k <= V0 - Vt),
        # S <= (V_0 - V_N)/k, V_N >= 0  =>  S <= V_0/k
        "sum bound": ([k > 0, S * k <= V0 - Vt, Vt >= 0], S * k <= V0),
        # eta c_{t-1} <= S_{t-1}, a_t >= 0  =>  eta c_t <= S_t  (c counts the a > eta)
        "count": ([eta > 0, eta * c <= S, a >= 0], eta * (c + z3.If(a > eta, 1, 0)) <= S + a),
        # e_{t-1} <= e_t <= L (non-decreasing, L the limit/supremum)  =>  e_{t-1} <= L
        "limit bound": ([e_p <= e_t, e_t <= L], e_p <= L),
    }


#: which scalar steps each reduction uses
STEPS = {
    "lemma-a": ("V induction", "cap"),
    "lemma-b": ("telescoping", "sum bound"),
    "traj-28": (),
    "ratio-30": ("telescoping", "sum bound", "count"),
    "ultimate-31": ("limit bound",),
}

def reduce(claim_id: str, law: sa.EstimatorLaw, runs: Finding, premises: Mapping[str, Result], *,
           timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    """Decide the trajectory claim ``claim_id`` by reduction, with the runs' finding as cross-check.

    Parameters
    ----------
    claim_id : str
        The claim id, a key of :data:`STEPS`.
    law : symadapt.EstimatorLaw
        The law (its own Function; a gain policy for ``lemma-b`` and ``ratio-30``).
    runs : Finding
        The finding of the trajectory check of the same statement (simulated runs).
    premises : mapping
        Claim id -> the result of each premise of the claim (its ``premises``, decided by
        :func:`proofs_checks.claims.premise` for the same law and model).
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    Finding
        PROVED (Method.REDUCTION) when every premise is proved, every scalar step is
        unsat and the runs do not contradict; INCONCLUSIVE when the runs contradict a
        proved reduction; otherwise the runs' own finding, with the failed premise named.
    """
    t0 = time.perf_counter()
    if not premises:
        return found(t0, runs.method, runs.verdict, margin=runs.margin, samples=runs.samples,
                     counterexample=runs.counterexample,
                     detail=f"no reduction (no premises given); runs: {runs.detail}")
    failed = []
    for name, result in premises.items():
        if result.verdict is not Verdict.PROVED:
            failed.append(f"{name} {result.verdict.value}")
    if failed:
        return found(t0, runs.method, runs.verdict, margin=runs.margin, samples=runs.samples,
                     counterexample=runs.counterexample,
                     detail=f"no reduction ({', '.join(failed)}); runs: {runs.detail}")
    steps = _scalar_steps()
    for name in STEPS[claim_id]:
        hyps, claim = steps[name]
        out = _prover.prove(hyps, claim, timeout_ms=timeout_ms)
        if out.status != "unsat":
            return found(t0, Method.REDUCTION, Verdict.INCONCLUSIVE, detail=f"scalar step '{name}': z3 {out.status}")
    if runs.verdict not in (Verdict.HOLDS_NUMERICALLY, Verdict.PROVED):
        return found(t0, Method.REDUCTION, Verdict.INCONCLUSIVE, margin=runs.margin, samples=runs.samples,
                     detail=f"the reduction is proved but the runs disagree: {runs.detail}")
    z3_steps = ", ".join(STEPS[claim_id]) if STEPS[claim_id] else "none needed"
    rest = {"lemma-a": "; convergence: bounded monotone sequences converge (not machine-checked)",
            "ultimate-31": "; conditional on (35), which is not proved here (Key Technical Lemma); the limit step "
                           "is the definition of limsup"}.get(claim_id, "; induction schema over t")
    return found(t0, Method.REDUCTION, Verdict.PROVED, margin=runs.margin, samples=runs.samples,
                 detail=f"from {', '.join(premises)} (proved, d = {law.d}); z3 steps: {z3_steps}{rest}; "
                 f"runs agree: {runs.detail}")
