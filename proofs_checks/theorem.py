r"""``theorem-1``: the paper's Theorem, :math:`y_t` and :math:`u_t` bounded on every trajectory, with a
quantitative Key Technical Lemma, and (35), (31).

The chain (docs/checks.md, "The Theorem"), for a plant (3) with (A1)-(A3), the sector bound (5)
(:math:`k_0`, :math:`k_1` of ``sector-5``) and the law given:

1. Lemma a), ``ratio-30``: :math:`D_t \le \hat D = D^* + \sqrt{V_0}`,
   :math:`\varepsilon_t \le \hat\varepsilon = \varepsilon^* + \sqrt{V_0}`, and for every :math:`\eta > 0` at most
   :math:`K = V_0 / (\gamma_{\min} (2 - \gamma_{\max}) \eta)` steps have :math:`r_t = f_0^2/N_t > \eta`
   (their premises: ``compat-14`` on the plant, ``lemma-a-step``, ``lyapunov-27b``, ``lyapunov-28``,
   ``gain-25``, and the scalar steps of :mod:`proofs_checks.reductions`).
2. Growth: :math:`\|\chi_{t-1}\| \le c_1 + c_2 M_t`, :math:`M_t = \max_{\tau \le t} |e_\tau|` (``sector-5``,
   ``bound-32``).
3. :math:`|e_t| \le f_0(t) + E` (``ultimate-step`` at the caps of 1, ``controller-11``:
   :math:`e_t = -\bar e_t`); :math:`N_t \le (1 + \bar g + \|\chi_{t-1}\|)^2` (the law's own :math:`N_t`, z3 on
   its graph).
4. With :math:`s = 1/(2 c_2)`, :math:`\eta = s^2` and :math:`A = 2 (E + s (1 + \bar g + c_1))`: a step with
   :math:`r_t \le \eta` and :math:`|e_t| > A` has :math:`|e_t| \le M_{t-1}`. So :math:`M_t` rises above
   :math:`A` only at steps with :math:`r_t > \eta`: at most :math:`K`.
5. Boundedness: :math:`M_t \le \max(A, |e_t| \text{ at the } \le K \text{ rises})`, so :math:`\sup |e_t|`,
   :math:`\sup |y_t|` (:math:`\le Y_s + \sup M`), :math:`\sup |u_t|` (:math:`\le c_1 + c_2 \sup M`) are finite;
   the bound is per trajectory (the heights of the rises are finite but not uniform: :math:`|b_t|` has
   no uniform lower bound, ``gain-no-uniform``).
6. (35): with :math:`N_t \le \bar N` on the trajectory,
   :math:`\#\{t : f_0(t)^2 > \eta'\} \le V_0 \bar N / (k \eta')` for every :math:`\eta' > 0`, i.e.
   :math:`f_0(t) \to 0`; with ``ultimate-31``'s reduction this gives (31).

Every inference is a z3 proof over scalars (:mod:`proofs_checks.theorem_steps`); every premise is
a proved row. Not machine-checked: the induction schema over :math:`t`, that a maximum of finitely many
finite numbers is finite, and (for (31) only) that bounded monotone sequences converge.

The printed :math:`A` and :math:`K` are checked on trajectories: a Monte Carlo batch and the falsifier's
worst ``tail-error`` and ``estimate-norm`` runs, each with its own constants (its :math:`V_0`,
:math:`\sup g`, :math:`\sup |y^*|`): no run may show more than :math:`K` rises of :math:`M_t` above :math:`A`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Mapping

import numpy as np

import symadapt as sa

from . import _lawterms, _prover, reductions, theorem_steps
from ._common import gain_range
from .evidence import Finding, Method, Verdict, found
from .sector import sector_constants

#: the scalar steps of reductions.py the chain reuses (Lemma a) caps, ratio-30's count, ultimate-31's limit)
REDUCTION_STEPS = ("V induction", "cap", "telescoping", "sum bound", "count", "limit bound")
# Monte Carlo runs x steps of the trajectory check of a model (full, quick)
MODEL_RUNS, MODEL_STEPS = 16, 400
MODEL_QUICK_RUNS, MODEL_QUICK_STEPS = 4, 150
# the falsifier's search (full, quick): horizon, Monte Carlo sample, IPOPT starts, iteration caps
FALSIFY = dict(steps=60, samples=128, starts=2, caps=(10,))
FALSIFY_QUICK = dict(steps=30, samples=16, starts=1, caps=(10,))
#: the falsifier objectives whose worst runs are checked against A and K
OBJECTIVES = ("tail-error", "estimate-norm")


@dataclass(frozen=True)
class Constants:
    r"""The constants of the quantitative Key Technical Lemma for one plant, law and run.

    Attributes
    ----------
    V0, k : float
        :math:`V_0` (26) and :math:`k = \gamma_{\min} (2 - \gamma_{\max})` (27b).
    c1, c2 : float
        :math:`\|\chi_{t-1}\| \le c_1 + c_2 M_t` (33).
    E : float
        :math:`|e_t| \le f_0(t) + E`.
    eta, A, K : float
        The level :math:`\eta = 1/(2 c_2)^2`, the threshold :math:`A` and the bound :math:`K` on the rises of
        :math:`M_t` above :math:`A`.
    """

    V0: float
    k: float
    c1: float
    c2: float
    E: float
    eta: float
    A: float
    K: float

    def text(self) -> str:
        """The constants in one line."""
        return (f"A = {self.A:.4g}, K = {self.K:.4g} (eta = {self.eta:.4g}, c1 = {self.c1:.4g}, c2 = {self.c2:.4g}, "
                f"E = {self.E:.4g}, V_0 = {self.V0:.4g}, k = {self.k:.4g})")


def constants(plant: sa.Plant, law: sa.EstimatorLaw, *, V0: float, eps: float, D: float, gbar: float,
              ystar: float, y0: float, k0: float, k1: float) -> Constants:
    r"""The constants of :mod:`proofs_checks.theorem_steps` (formulas in its docstring).

    Parameters
    ----------
    plant : symadapt.Plant
        Its :math:`\theta`, :math:`b` and :math:`N` (the length of :math:`x`).
    law : symadapt.EstimatorLaw
        Its gain range gives :math:`k`.
    V0 : float
        :math:`V_0 = \|p^* - p_0\|^2` (26).
    eps, D : float
        The true bounds (6), (7b).
    gbar, ystar, y0 : float
        :math:`\sup g_t`, :math:`\sup |y^*_t|`, :math:`\max |x_0|` of the run.
    k0, k1 : float
        The constants of (5) (``sector-5``).

    Returns
    -------
    Constants
    """
    gmin, gmax = gain_range(law)
    k = gmin * (2 - gmax)
    th, bb, sN = float(np.sum(np.abs(plant.theta))), abs(float(plant.b)), math.sqrt(plant.N)
    one = 1 + th / bb
    c2 = one * k1 * sN + 1 / bb
    c1 = one * (k1 * sN * (y0 + ystar) + k0) + (ystar + eps + D * gbar) / bb
    r = math.sqrt(V0)
    E = eps + r + (D + r) * gbar
    s = 1 / (2 * c2)
    A = 2 * (E + s * (1 + gbar + c1))
    return Constants(V0=V0, k=k, c1=c1, c2=c2, E=E, eta=s * s, A=A, K=V0 / (k * s * s) if k > 0 else math.inf)


def rises(e_abs: np.ndarray, A: float) -> int:
    r"""The steps :math:`t \ge 1` where the running maximum :math:`M_t` of :math:`|e_t|` rises above :math:`A`
    (:math:`M_0 = 0`).

    Parameters
    ----------
    e_abs : numpy.ndarray
        :math:`|e_t|` for :math:`t = 1, \dots, T`; a non-finite entry (a diverged run) counts as a rise.
    A : float
        The threshold.

    Returns
    -------
    int
    """
    e = np.where(np.isfinite(e_abs), e_abs, np.inf)
    prev = np.concatenate([[0.0], np.maximum.accumulate(e)[:-1]])
    return int(np.sum((e > A) & (e > prev)))


def check_normalization(law: sa.EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""The law's own :math:`N_t`: :math:`1 \le N_t \le (1 + g_t + \|\chi_{t-1}\|)^2` for every input with
    :math:`g_t \ge 0`.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law (its Function, translated to z3).
    timeout_ms : int
        z3 per-query budget.

    Returns
    -------
    Finding
    """
    import z3

    from ._common import settle

    t0 = time.perf_counter()
    T = _lawterms.law_terms(law, free_gamma=False)
    n = z3.Real("chi_norm")
    N = T.out["norm2"]
    hyps = [T.g >= 0, n >= 0, n * n == sum(c * c for c in T.chi)] + T.side
    out = _prover.prove(hyps, z3.And(N >= 1, N <= (1 + T.g + n) * (1 + T.g + n)), timeout_ms=timeout_ms,
                     variables=T.inputs)
    return settle(out, t0, proved="1 <= N_t <= (1 + g + ||chi||)^2 on the law's graph")


def premises(law: sa.EstimatorLaw, plant: sa.Plant, rows: Mapping[str, object], *,
             timeout_ms: int) -> tuple[dict, object]:
    """Every row the chain rests on, and the sector constants of the plant's basis.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        The law (the normalization bound is proved on its graph here).
    plant : symadapt.Plant
        The plant (sector-5 on its basis).
    rows : mapping
        Claim id -> result of each premise of ``theorem-1`` (its ``premises`` in
        :mod:`proofs_checks.claims`: the law's per-step rows, compat-14 and bound-32 on the
        plant), each with a ``verdict``.
    timeout_ms : int
        z3 per-query budget.

    Returns
    -------
    rows : dict
        name -> Finding (or Result) with a ``verdict``.
    sector : proofs_checks.sector.SectorConstants
    """
    out: dict = dict(rows)
    sec = sector_constants(plant.basis)
    out["sector-5"] = sec.evidence
    out["normalization"] = check_normalization(law, timeout_ms=timeout_ms)
    return out, sec


def prove_steps(N: int, d: int, *, timeout_ms: int) -> list[str]:
    """The scalar steps (theorem_steps and the reused reduction steps) that z3 did not prove."""
    failed = []
    red = reductions._scalar_steps()
    todo = [(name, red[name]) for name in REDUCTION_STEPS] + list(theorem_steps.steps(N, d).items())
    for name, (hyps, claim) in todo:
        out = _prover.prove(hyps, claim, timeout_ms=timeout_ms)
        if out.status != "unsat":
            failed.append(f"{name}: z3 {out.status}")
    return failed


@dataclass(frozen=True)
class RunCheck:
    r"""One trajectory against its constants: rises of :math:`M_t` above :math:`A`, and :math:`A / \max |e_t|`."""

    name: str
    constants: Constants
    rises: int
    max_e: float

    @property
    def ok(self) -> bool:
        """At most :math:`K` rises, every :math:`|e_t|` finite."""
        return bool(math.isfinite(self.max_e) and self.rises <= self.constants.K)


def check_run(name: str, plant, law, sec, *, e, g, ystar, V0, eps, D, x0) -> RunCheck:
    r""":class:`RunCheck` of one run (:math:`e`, :math:`g`, :math:`y^*` for :math:`t = 0, \dots, T`; :math:`V_0`; the
    true bounds; :math:`x_0`)."""
    c = constants(plant, law, V0=float(V0), eps=eps, D=D, gbar=float(np.max(g)), ystar=float(np.max(np.abs(ystar))),
                  y0=float(np.max(np.abs(x0))) if x0 is not None and np.size(x0) else 0.0, k0=sec.k0, k1=sec.k1)
    ea = np.abs(np.asarray(e, dtype=float)[1:])
    return RunCheck(name, c, rises(ea, c.A), float(np.max(ea)) if np.all(np.isfinite(ea)) else math.inf)


def _group_text(name: str, group: list[RunCheck]) -> str:
    r"""Rises above :math:`A` (most, against the :math:`K` of that run) and the least :math:`A / \max |e_t|` of a
    group of runs."""
    top = max(group, key=lambda r: (r.rises - r.constants.K, r.rises))
    finite = [r.constants.A / r.max_e for r in group if 0 < r.max_e < math.inf]
    div = sum(not math.isfinite(r.max_e) for r in group)
    return (f"{name} ({len(group)}): most rises above A {top.rises} (K {top.constants.K:.4g}), A / max|e_t| "
            f">= {min(finite, default=math.inf):.3g}" + (f", {div} diverged" if div else ""))


def decide(t0: float, rows: dict, failed_steps: list[str], runs: list[RunCheck], reference: Constants | None,
           sec) -> Finding:
    """The verdict of theorem-1 from its premises, its scalar steps and its runs (module docstring)."""
    bad = [f"{k} {r.verdict.value}" for k, r in rows.items() if r.verdict is not Verdict.PROVED]
    n_bad = sum(not r.ok for r in runs)
    n_div = sum(not math.isfinite(r.max_e) for r in runs)
    obs = "runs: " + ("; ".join(_group_text(name, [r for r in runs if r.name.split("#")[0] == name])
                                for name in dict.fromkeys(r.name.split("#")[0] for r in runs)) or "none")
    # the margin: the least K - rises over the runs; -inf when a run did not stay finite
    margin = -math.inf if n_div else min((r.constants.K - r.rises for r in runs), default=None)
    if sec.k1 is None:
        verdict = Verdict.VIOLATED_NUMERICALLY if n_bad else Verdict.INCONCLUSIVE
        return found(t0, Method.NONE, verdict, samples=len(runs),
                     detail=f"no constants A, K: sector-5 {sec.evidence.verdict.value} ({sec.condition}: "
                     f"{sec.evidence.detail}); not proved; {', '.join(bad)}")
    ref = reference.text() if reference is not None else ""
    if bad or failed_steps:
        verdict = Verdict.VIOLATED_NUMERICALLY if n_bad else Verdict.HOLDS_NUMERICALLY
        return found(t0, Method.TRAJECTORY, verdict, margin=margin, samples=len(runs),
                     detail=f"not proved: {', '.join(bad + failed_steps)}; {ref}; {obs}")
    if n_bad:
        return found(t0, Method.REDUCTION, Verdict.INCONCLUSIVE, margin=margin, samples=len(runs),
                     detail=f"the chain is proved but runs disagree: {obs}; {ref}")
    n_steps = len(REDUCTION_STEPS) + len(theorem_steps.CHAIN)
    return found(t0, Method.REDUCTION, Verdict.PROVED, margin=margin, samples=len(runs),
                 detail=f"sup|e_t|, sup|y_t|, sup|u_t| finite on every trajectory, M_t above A at most K times, "
                 f"(35) f0_t -> 0, and (31) with ultimate-31: from {', '.join(rows)} (proved) and {n_steps} z3 "
                 f"scalar steps; {ref}; sector k1 = {sec.k1:g}, k0 = {sec.k0:g}; not machine-checked: the induction "
                 f"schema, a finite maximum of finite numbers is finite, bounded monotone eps_t, D_t converge "
                 f"(for (31)); the bound on sup|e_t| is per trajectory (gain-no-uniform); {obs}")


def _falsified(plant, law, sec, *, model, quick: bool, eps: float, D: float) -> list[RunCheck]:
    """The falsifier's worst ``tail-error`` and ``estimate-norm`` runs, each against its constants."""
    from .falsifier import falsify

    opts = FALSIFY_QUICK if quick else FALSIFY
    out = []
    for obj in OBJECTIVES:
        fr = (falsify(obj, model=model, **opts) if model is not None else falsify(obj, law=law, G=3.0, **opts))
        r = fr.trajectory
        n = len(r.t)
        out.append(check_run(f"falsify {obj}", plant, law, sec, e=r.e, g=fr.scenario.g[:n], ystar=r.ystar, V0=r.V[0],
                             eps=eps, D=D, x0=None if model is None else model.x0))
    return out


def check_section5(law: sa.EstimatorLaw, *, rows: Mapping[str, object], model: sa.Model, quick: bool = False,
                   timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""theorem-1 for ``law`` on the Section 5 plant (:math:`d = 1`).

    The runs are those of the trajectory rows (:func:`proofs_checks.trajectories.simulate_runs`:
    :math:`G = 1` and 3, half with :math:`\Delta_t` at its bound) and the falsifier's worst runs (:math:`G = 3`);
    the constants printed are those of the Section 5 scenario (:math:`G = 1`, :math:`y^*` up to 5, the paper's
    :math:`p_0`).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A :math:`d = 1` law with a gain policy.
    rows : mapping
        Claim id -> result of each premise (:func:`premises`).
    model : symadapt.Model
        The Section 5 example as a model (:func:`proofs_checks.context.section5`): its plant,
        bounds, initial estimate and the paper's scenario.
    quick : bool
        Fewer, shorter runs and a shorter search.
    timeout_ms : int
        z3 per-query budget.

    Returns
    -------
    Finding
    """
    from . import trajectories

    t0 = time.perf_counter()
    plant = model.plant

    def simulate():
        n, T = (trajectories.QUICK_RUNS, trajectories.QUICK_STEPS) if quick else (trajectories.TRAJ_RUNS,
                                                                                  trajectories.TRAJ_STEPS)
        R = trajectories.simulate_runs(law, runs=n, steps=T)
        return R.batch, R.g

    return _chain(t0, plant, law, eps=model.eps, D=model.D, initial=model.initial, reference=model.scenario(),
                  x0=None, model=None, simulate=simulate, rows=rows, quick=quick, timeout_ms=timeout_ms)


def _chain(t0, plant, law, *, eps, D, initial, reference, x0, model, simulate, rows, quick, timeout_ms) -> Finding:
    r"""The theorem on one plant: the premises and scalar steps, then the constants checked on the
    Monte Carlo runs of ``simulate() -> (batch, g)`` and the falsifier's worst runs; :math:`A` and :math:`K`
    printed for the ``reference`` scenario (its :math:`\sup g`, :math:`\sup |y^*|`) from ``initial`` and ``x0``."""
    rows, sec = premises(law, plant, rows, timeout_ms=timeout_ms)
    failed = prove_steps(plant.N, plant.d, timeout_ms=timeout_ms)
    if sec.k1 is None:
        return decide(t0, rows, failed, [], None, sec)
    b, g = simulate()
    runs = [check_run(f"monte carlo#{i}", plant, law, sec, e=b.e[i], g=g[i], ystar=b.ystar[i], V0=b.V[i, 0],
                      eps=eps, D=D, x0=x0) for i in range(b.B)]
    runs += _falsified(plant, law, sec, model=model, quick=quick, eps=eps, D=D)
    V0 = float(np.sum((plant.true_extended(eps, D) - np.asarray(initial)[: plant.d + 3]) ** 2))
    y0 = float(np.max(np.abs(x0))) if x0 is not None else 0.0
    ref = constants(plant, law, V0=V0, eps=eps, D=D, gbar=float(np.max(reference.g)),
                    ystar=float(np.max(np.abs(reference.ystar))), y0=y0, k0=sec.k0, k1=sec.k1)
    return decide(t0, rows, failed, runs, ref, sec)


def _model_scenarios(model, n: int, steps: int) -> list:
    r"""The model's signals with ``n`` seeds from its own; in every other run :math:`\Delta_t` is put on its
    bound, :math:`\pm D g_t` with a seeded random sign (extreme admissible disturbances, as the trajectory rows)."""
    rng = np.random.default_rng(model.signals.seed)
    out = []
    for i in range(n):
        sc = model.scenario(seed=model.signals.seed + i, steps=steps)
        if i % 2 == 1:
            sign = rng.choice([-1.0, 1.0], sc.g.shape[0])
            sc = sa.Scenario(ystar=sc.ystar, v=sc.v, Delta=sign * sc.D_bound * sc.g, g=sc.g, eps_bound=sc.eps_bound,
                             D_bound=sc.D_bound, name=sc.name + "-extreme")
        out.append(sc)
    return out


def check_model(model, *, rows: Mapping[str, object], quick: bool = False,
                timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> Finding:
    r"""theorem-1 for a model's law on its plant (:class:`symadapt.Model`).

    The runs: the model's signals with ``MODEL_RUNS`` seeds from its own (half of them with
    :math:`\Delta_t` at its bound), and the falsifier's worst runs on the model; the constants printed
    are those of the model's own scenario.

    Parameters
    ----------
    model : symadapt.Model
        The plant, law (with a gain policy), initial estimate, bounds and signals.
    rows : mapping
        Claim id -> result of each premise (:func:`premises`).
    quick : bool
        Fewer, shorter runs and a shorter search.
    timeout_ms : int
        z3 per-query budget.

    Returns
    -------
    Finding

    Raises
    ------
    symadapt.ParameterTypeError
        ``model`` is not a symadapt.Model.
    """
    if not isinstance(model, sa.Model):
        raise sa.ParameterTypeError("model", "a symadapt.Model (symadapt.load_model)", model)
    t0 = time.perf_counter()
    plant, law = model.plant, model.law

    def simulate():
        n, T = (MODEL_QUICK_RUNS, MODEL_QUICK_STEPS) if quick else (MODEL_RUNS, MODEL_STEPS)
        scen = _model_scenarios(model, n, T)
        return sa.simulate_batch(plant, law, scen, model.initial, x0=model.x0), [sc.g for sc in scen]

    return _chain(t0, plant, law, eps=model.eps, D=model.D, initial=model.initial, reference=model.scenario(),
                  x0=model.x0, model=model, simulate=simulate, rows=rows, quick=quick, timeout_ms=timeout_ms)
