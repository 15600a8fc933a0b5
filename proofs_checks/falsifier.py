r"""A worst-case falsifier: search the admissible disturbances for the closed-loop run that
comes closest to breaking a claim of the paper (``symadapt falsify``).

    result = proofs_checks.falsify("v-increase", variant=symadapt.Variant.PRINTED_NORMALIZATION, G=3.0, b0=4.0)
    result.worst, result.violation

On the Section 5 plant (:math:`\theta = -0.5`, basis :math:`y^3/(1 + y^2)`, true :math:`b` given) with the
Section 5 set-point and bound :math:`g_t = |G \sin(0.6 t)|`, the search chooses
:math:`v_t \in [-\varepsilon, \varepsilon]` and :math:`\Delta_t \in [-D g_t, D g_t]` for :math:`t = 1, \dots, T`
(and, with ``box > 0``, :math:`\theta_0` and :math:`b_0` in a box around the initial estimate) to make an objective as
bad as it can. Each objective is one :class:`~proofs_checks.objectives.Objective` (:mod:`proofs_checks.objectives`: the
built-in ``v-increase``, ``min-b``, ``tail-error``, ``estimate-norm``, ``min-ratio`` and
``gain-nearest``, or one of your own): its per-step quantity, the claim it attacks and the
margin that decides a violation, its smooth surrogate and its ranking; the search below is
the same for all.

The search: a seeded Monte Carlo sample through :func:`symadapt.simulate_batch` (extreme
disturbances, aligned and independent signs, and uniform ones), then, from the best runs,
IPOPT (CasADi ``nlpsol``, exact Hessian) on the closed loop unrolled from the package's own
step Function (:mod:`proofs_checks._falsify_nlp`), maximizing the objective's smooth per-step
surrogate at the step where the start is worst (the max or min over :math:`t` is not smooth; where the
dead zone is inactive it is flat, so starts are taken where it is active). Every point IPOPT
returns, at every iteration cap, is re-simulated with :func:`symadapt.simulate`, and only the
re-simulated exact objective is reported. It is a search, not a proof: "no violation" means
none was found.
"""

from __future__ import annotations

import time

import numpy as np

import symadapt as sa
from symadapt import Variant
from symadapt import _validate as val
from symadapt._progress import Progress

from . import _falsify_nlp as nlp
from ._falsify_result import FalsifyResult
from ._falsify_space import _sample, _search_options, _Setup, _space
from .objectives import OBJECTIVES, Objective, as_objective

__all__ = ["OBJECTIVES", "FalsifyResult", "check_worst_V", "falsify"]

# default IPOPT iteration caps (each run warm-started from the previous one)
CAPS = (10, 40, 120)


def _score(q: np.ndarray) -> np.ndarray:
    r""":math:`\max_t q_t` per run (-inf for a run with no finite value)."""
    with np.errstate(invalid="ignore"):
        return np.where(np.all(np.isnan(q), axis=-1), -np.inf, np.nanmax(np.where(np.isnan(q), -np.inf, q), axis=-1))


def _monte_carlo(objective: Objective, s: _Setup, Z: np.ndarray, backend: sa.Backend) -> tuple[np.ndarray, np.ndarray]:
    """(score per run, per-step badness :math:`q` :math:`(n, T + 1)`, NaN on inactive steps) of the sample
    through simulate_batch: where the runs rank and where their starts are."""
    n, T = Z.shape[0], s.T
    pad = np.zeros((n, 1))
    batch = sa.ScenarioBatch(ystar=np.tile(s.ystar, (n, 1)), v=np.hstack([pad, Z[:, :T]]),
                             Delta=np.hstack([pad, Z[:, T:2 * T] * s.g[1:]]), g=np.tile(s.g, (n, 1)),
                             eps_bound=s.eps, D_bound=s.D)
    initials = np.array([s.initial_of(z) for z in Z]) if s.box > 0 else s.initial
    res = sa.simulate_batch(s.plant, s.law, batch, initials, x0=s.x0, backend=backend)
    q = objective.per_step(s, res)
    if not objective.final_step:
        # the estimate moves only where the dead zone is active: elsewhere the surrogate is flat
        # (zero gradient, IPOPT stops at once), so starts are chosen among the active steps
        with np.errstate(invalid="ignore"):
            q = np.where(np.asarray(res.f0) != 0, q, np.nan)
    return _score(q), q


def _candidates(objective: Objective, score: np.ndarray, q: np.ndarray, starts: int) -> list[tuple[int, int]]:
    """(run, :math:`t^*`) pairs: the best runs at their worst step, and the best run at its next worst steps."""
    order = [int(i) for i in np.argsort(-score, kind="stable") if np.isfinite(score[i])]
    if not order:
        return []
    T = q.shape[1] - 1
    if objective.final_step:
        return [(i, T) for i in order[:starts]]
    out = []
    qs = np.where(np.isnan(q), -np.inf, q)
    for i in order[: max(1, (starts + 1) // 2)]:
        out.append((i, int(np.argmax(qs[i, 1:])) + 1))
    best_ts = [int(t) + 1 for t in np.argsort(-qs[order[0], 1:], kind="stable")]
    for t in best_ts:
        if len(out) >= starts:
            break
        if (order[0], t) not in out and np.isfinite(qs[order[0], t]):
            out.append((order[0], t))
    return out[:starts]


def falsify(objective: str | Objective = "v-increase", *, model=None, variant: Variant | str = Variant.CORRECTED,
            gain=None, b: float = 4.0, b0: float | None = None, G: float = 1.0, steps: int = 30, seed: int = 0,
            eps: float = 0.5, D: float = 1.0, theta: float | None = None, theta0: float | None = None,
            box: float = 0.0, samples: int = 256, starts: int = 4, caps: tuple[int, ...] = CAPS,
            backend: sa.Backend = sa.Backend.CASADI, law: sa.EstimatorLaw | None = None,
            progress: bool = False) -> FalsifyResult:
    r"""Search the admissible disturbances for the worst closed-loop run for ``objective``.

    See :mod:`proofs_checks.objectives` for the objectives and the claims they attack. The Monte
    Carlo sample and the search are seeded: the same arguments give the same result.

    Parameters
    ----------
    objective : str or proofs_checks.objectives.Objective
        One of :data:`OBJECTIVES`, or an objective object (a built-in one of
        :data:`~proofs_checks.objectives.BUILT_IN` or one of your own: a subclass of
        :class:`~proofs_checks.objectives.Objective`).
    model : symadapt.Model, optional
        Search on a model of your own (:func:`symadapt.load_model`): its plant (any basis, :math:`N`,
        :math:`d` and sign of :math:`b`), law, initial estimate (the centre of ``box``), past outputs, bounds
        :math:`\varepsilon` and :math:`D` and the set-point and :math:`g_t` of its signals over ``steps``. The arguments
        it gives (``variant``, ``gain``, ``b``, ``b0``, ``theta``, ``theta0``, ``G``, ``eps``, ``D``, ``law``) are then
        refused.
        Default: the Section 5 plant with the arguments below.
    variant : symadapt.Variant or str
        The law's form of (15) and (22)-(24).
    gain : symadapt.GainPolicy or str, optional
        The gain policy (25), or its spelling (``"avoid"``, ``"fixed:1"``; see
        :data:`symadapt.registry.GAINS`); default ``SingularityAvoidingGain()``.
    b, theta : float
        The true plant gain (nonzero) and parameter (default -0.5, the Section 5 plant).
    b0, theta0 : float
        The initial estimates (``b0`` nonzero; default the Section 5 ones, 0.5 and 1.5); the
        initial :math:`D` and :math:`\varepsilon` are 0.
    G : float
        The amplitude of :math:`g_t = |G \sin(0.6 t)|` (:math:`\ge 0`).
    steps : int
        The horizon :math:`T` (:math:`\ge 2`); :math:`y^*` is the Section 5 set-point (1, then 5 from :math:`t = 41`).
    seed : int
        Seed of the Monte Carlo sample.
    eps, D : float
        The bounds of :math:`v_t` and of :math:`\Delta_t / g_t` (:math:`\ge 0`); also the true :math:`\varepsilon` and
        :math:`D` of :math:`V_t` (26).
    box : float
        Half-width of the box of :math:`\theta_0` and :math:`b_0` around ``theta0``, ``b0`` (0: fixed; :math:`b_0`
        keeps its sign).
    samples : int
        Monte Carlo runs.
    starts : int
        Runs (start, step) optimized by IPOPT.
    caps : tuple of int
        IPOPT iteration caps, each run warm-started from the previous one.
    backend : symadapt.Backend
        The backend of the Monte Carlo batch. CasADi by default: a sample of a few hundred
        short runs takes well under a second through CasADi's ``map``, less than compiling the
        loop (once per plant and law) would; all backends give the same runs bit for bit.
    law : symadapt.EstimatorLaw, optional
        A :math:`d = 1` law to search instead of ``AdaptiveLaw(1, variant=variant, gain=gain)`` (a
        subclass, a baseline, your own law; ``variant`` and ``gain`` are then not used, and
        the :math:`\rho` of ``min-b`` is its ``law.gain.guarantee`` when it declares one).
    progress : bool
        A progress line on stderr.

    Returns
    -------
    FalsifyResult

    Raises
    ------
    symadapt.ValidationError
        An unknown objective or gain spelling, ``b`` or ``b0`` = 0, ``G``, ``eps``, ``D`` or ``box`` negative or
        above 1e100, ``steps`` < 2, ``samples`` or ``starts`` < 1, an empty or non-positive ``caps``, a negative seed.
    symadapt.ParameterTypeError
        A value of the wrong type (a variant that is not a Variant, a gain that is not a
        policy or a string, a non-real number).

    Examples
    --------
    >>> import proofs_checks
    >>> r = proofs_checks.falsify("v-increase", variant="printed-dead-zone", steps=10, samples=16, starts=1)
    >>> r.violation, r.scenario.bounds_hold()
    (True, True)
    """
    t_start = time.perf_counter()
    obj = as_objective(objective)
    s = _space(model, dict(variant=variant, gain=gain, b=b, b0=b0, theta=theta, theta0=theta0, G=G, eps=eps, D=D,
                           law=law), steps, box)
    obj.check_law(s.law)
    seed, samples, starts, caps = _search_options(seed, samples, starts, caps)
    rng = np.random.default_rng(seed)
    Z = _sample(s, samples, rng)
    score, q = _monte_carlo(obj, s, Z, val.enum_member("backend", backend, sa.Backend))
    cands = _candidates(obj, score, q, starts)
    best_i = cands[0][0] if cands else 0
    lo, hi = s.bounds()
    r, sc, p0 = s.simulate(Z[best_i])
    best = (obj.evaluate(s, r), r, sc, p0)
    mc_best = best[0][0]
    unrolled = nlp.unroll(s.plant, s.law, s.initial, s.ystar, s.g, box=s.box > 0, x0=s.x0) if cands else None
    T = s.T
    work = []  # (run, t*, its inputs' indices, the start z, the surrogates at t*)
    for i, t in cands:
        z0 = Z[i]
        idx = np.r_[np.arange(t), T + np.arange(t), 2 * T + np.arange(len(z0) - 2 * T)]
        work.append((i, t, idx, z0, obj.surrogates(s, unrolled, t, s.simulate(z0)[0])))
    bar = Progress(sum(len(w[-1]) for w in work) * len(caps), label=f"falsify {obj.name}", unit="solves",
                   enabled=progress)
    log = []
    for i, t, idx, z0, exprs in work:
        for expr in exprs:
            for x, status in nlp.solve(expr, unrolled.variables(t), z0[idx], lo[idx], hi[idx], caps):
                z = z0.copy()
                z[idx] = x
                r, sc, p0 = s.simulate(z)
                ev = obj.evaluate(s, r)
                log.append({"run": i, "t_star": t, "status": status, "value": ev[0], "violation": ev[1]})
                if obj.badness(ev) > obj.badness(best[0]):
                    best = (ev, r, sc, p0)
                bar.add()
    (worst, violation, t_w, margin), r, sc, p0 = best
    pol = getattr(s.law, "gain", None)
    settings = {"variant": getattr(getattr(s.law, "variant", None), "value", None),
                "gain": pol.describe() if isinstance(pol, sa.GainPolicy) else None, "law": repr(s.law),
                "model": None if model is None else model.plant.name, "basis": s.plant.basis.name,
                "b": s.plant.b, "b0": float(s.initial[s.d]),
                "theta": s.plant.theta.tolist() if s.d > 1 else float(s.plant.theta[0]),
                "theta0": s.initial[:s.d].tolist() if s.d > 1 else float(s.initial[0]),
                "G": float(G) if model is None else model.signals.G, "steps": T, "seed": seed,
                "eps": s.eps, "D": s.D, "box": s.box, "samples": samples, "starts": starts, "caps": list(caps),
                "rho": s.rho}
    return FalsifyResult(objective=obj.name, claim=obj.statement, worst=worst, violation=violation, t=t_w,
                         margin=margin, trajectory=r, scenario=sc, initial=p0, mc_best=mc_best, starts=tuple(log),
                         settings=settings, seconds=time.perf_counter() - t_start)


#: the searches of the ``worst-28`` claim (full, quick): G = 3, where the printed normalization
#: matters, from b_0 = 4 (the true b: u_0 is small, so ||chi|| is small while the dead zone is)
WORST_28 = dict(G=3.0, b0=4.0, steps=20)
WORST_28_QUICK = dict(G=3.0, b0=4.0, steps=10, samples=96, starts=2, caps=(10, 40))


def check_worst_V(law: sa.EstimatorLaw, *, quick: bool = False):
    """The ``worst-28`` check: :func:`falsify` with ``v-increase`` on ``law`` (Section 5 plant, :math:`G = 3`).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A :math:`d = 1` law (other :math:`d`: not checkable).
    quick : bool
        The smaller search (:math:`T = 10`, 96 runs, 2 starts).

    Returns
    -------
    proofs_checks.evidence.Finding
        VIOLATED_NUMERICALLY with the re-simulated run as the counterexample when the search
        found :math:`V_t > V_{t-1}`, else HOLDS_NUMERICALLY (none found: a search, not a proof); the
        margin is the allowance less the largest increase found.
    """
    from .evidence import Method, Verdict, found

    t0 = time.perf_counter()
    if law.d != 1:
        return found(t0, Method.NONE, Verdict.NOT_CHECKABLE, detail="the search runs on the d = 1 Section 5 plant")
    kw = WORST_28_QUICK if quick else WORST_28
    r = falsify("v-increase", law=law, **kw)
    st = r.settings
    where = (f"worst-case search (G = 3, b_0 = 4, T = {st['steps']}, {st['samples']} Monte Carlo runs, "
             f"{len(r.starts)} IPOPT runs, re-simulated)")
    if r.violation:
        n = len(r.trajectory.t)
        cex = {"t": r.t, "V_increase": r.worst, "v": r.scenario.v[:n].tolist(),
               "Delta": r.scenario.Delta[:n].tolist(), "initial": r.initial.tolist()}
        return found(t0, Method.TRAJECTORY, Verdict.VIOLATED_NUMERICALLY, margin=-r.margin, counterexample=cex,
                     samples=st["samples"], detail=f"{where}: V_t - V_{{t-1}} = {r.worst:.4g} at t = {r.t}")
    return found(t0, Method.TRAJECTORY, Verdict.HOLDS_NUMERICALLY, margin=-r.margin, samples=st["samples"],
                 detail=f"{where}: no increase found (max V_t - V_{{t-1}} = {r.worst:.3g}; a search, not a proof)")
