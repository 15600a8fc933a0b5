"""A worst-case falsifier: search the admissible disturbances for the closed-loop run that
comes closest to breaking a claim of the paper (``symadapt falsify``).

    result = proofs_checks.falsify("v-increase", variant=symadapt.Variant.PRINTED_NORMALIZATION, G=3.0, b0=4.0)
    result.worst, result.violation

On the Section 5 plant (theta = -0.5, basis y^3/(1 + y^2), true b given) with the
Section 5 set-point and bound g_t = |G sin(0.6 t)|, the search chooses v_t in [-eps, eps]
and Delta_t in [-D g_t, D g_t] for t = 1..T (and, with ``box > 0``, theta_0 and b_0 in a
box around the initial estimate) to make an objective as bad as it can::

    v-increase     max_t V_t - V_{t-1}                claim (27)/(28): V_t <= V_{t-1}
    min-b          min_t |b_t|                        claim (12) with (25): |b_t| >= rho |b_{t-1}|
    tail-error     |e_T| - eps_T - D_T g_T            claim: the per-step form of (31),
                                                      |e_T| - eps_T - D_T g_T <= f0_T
    estimate-norm  max_t ||p_t||                      claim (27): ||p_t - p*|| <= ||p_0 - p*||,
                                                      so ||p_t|| <= ||p*|| + sqrt(V_0)
    min-ratio      min_t |b_t| / |b_{t-1}|            claim (12): |b_t| >= rho |b_{t-1}|
    gain-nearest   the largest breach of the policy's claim (25), (12): b_t = b_{t-1} + gamma_t c_t (the
                   decision (:mod:`proofs_checks._falsify_gain`)  guard did not act), gamma_t admissible and
                                                      the admissible gain nearest to nominal

(V_t of (26) with the true vector p* = [theta, b, D, eps]; rho is the gain policy's declared
guarantee, or the default SingularityAvoidingGain's for a policy that declares none, as in
``gain-uniform``; the tail claim uses e_T = -ebar_T, which holds whatever the reference:
the step at T - 1 steers y_T to y*_T.)

The search: a seeded Monte Carlo sample through :func:`symadapt.simulate_batch` (extreme
disturbances, aligned and independent signs, and uniform ones), then, from the best runs,
IPOPT (CasADi ``nlpsol``, exact Hessian) on the closed loop unrolled from the package's own
step Function (:mod:`proofs_checks._falsify_nlp`), maximizing a smooth per-step surrogate at
the step where the start is worst (the objective's max or min over t is not smooth; where the
dead zone is inactive it is flat, so starts are taken where it is active). Every point IPOPT
returns, at every iteration cap, is re-simulated with :func:`symadapt.simulate`, and only the
re-simulated exact objective is reported. It is a search, not a proof: "no violation" means
none was found.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import symadapt as sa
from symadapt import Variant
from symadapt import _validate as val
from symadapt._progress import Progress
from symadapt.paper import INITIAL, THETA

from . import _falsify_gain as gain_obj
from . import _falsify_nlp as nlp
from ._falsify_space import _from_model, _sample, _Setup, _setup, _with_law

__all__ = ["CLAIMS", "OBJECTIVES", "FalsifyResult", "check_worst_V", "falsify"]

#: the objectives, in the order of the command line's choices
OBJECTIVES = ("v-increase", "min-b", "tail-error", "estimate-norm", *gain_obj.OBJECTIVES)
#: the claim each objective tests (the ``violation`` field says whether it broke)
CLAIMS = {
    "v-increase": "(27)/(28): V_t <= V_{t-1} for every t",
    "min-b": "(12) with (25): |b_t| >= rho |b_{t-1}| and b_t != 0 for every t",
    "tail-error": "(31) per step at t = T: |e_T| - eps_T - D_T g_T <= f0_T",
    "estimate-norm": "(27): ||p_t - p*|| <= ||p_0 - p*||, so ||p_t|| <= ||p*|| + sqrt(V_0)",
    **gain_obj.CLAIMS,
}

# Tolerances (rounding allowances of the exact re-simulated comparisons):
# V_TOL: relative to max(1, max_t V_t), as traj-28 (rounding of the squared norms).
V_TOL = 1e-12
# RATIO_RTOL: relative allowance of |b_t| >= rho |b_{t-1}| (as gain-uniform).
RATIO_RTOL = 1e-12
# ULT_TOL: output units, relative to max(1, |e_T|) (as ultimate-31).
ULT_TOL = 1e-9
# NORM_RTOL: relative allowance of ||p_t|| <= ||p*|| + sqrt(V_0).
NORM_RTOL = 1e-12
# default IPOPT iteration caps (each run warm-started from the previous one)
CAPS = (10, 40, 120)


@dataclass(frozen=True)
class FalsifyResult:
    """The worst run found for one objective, re-simulated.

    Attributes
    ----------
    objective, claim : str
        The objective (:data:`OBJECTIVES`) and the claim it tests (:data:`CLAIMS`).
    worst : float
        The objective on the re-simulated worst run (for ``min-b`` the smallest |b_t|).
    violation : bool
        Whether that run breaks the claim (beyond the rounding allowance).
    t : int
        The step where ``worst`` is attained.
    margin : float
        How far the run is from breaking the claim: positive = broken (V_t - V_{t-1} less
        the allowance; rho - the smallest |b_t|/|b_{t-1}|; the excess over f0_T; ||p_t||
        less the bound).
    trajectory : symadapt.SimulationResult
        The re-simulated run (:func:`symadapt.simulate`).
    scenario : symadapt.Scenario
        Its signals (admissible: ``scenario.bounds_hold()``).
    initial : numpy.ndarray
        Its initial estimate.
    mc_best : float
        The objective on the best Monte Carlo run (re-simulated), before the optimization.
    starts : tuple of dict
        One entry per optimized start and iteration cap: the step t*, IPOPT's status and the
        re-simulated objective.
    settings : dict
        The arguments of the search.
    seconds : float
        Wall time of the search.
    """

    objective: str
    claim: str
    worst: float
    violation: bool
    t: int
    margin: float
    trajectory: sa.SimulationResult
    scenario: sa.Scenario
    initial: np.ndarray
    mc_best: float
    starts: tuple = ()
    settings: dict = field(default_factory=dict)
    seconds: float = 0.0

    def to_dict(self) -> dict:
        """The result as JSON-ready values (non-finite numbers as None).

        Returns
        -------
        dict
            ``objective, claim, worst, violation, t, margin, mc_best, seconds, settings,
            starts`` and ``trajectory`` (the columns of the re-simulated run with ``v`` and
            ``Delta``, and its ``status``).
        """
        r = self.trajectory
        n = len(r.t)
        traj = {k: _clean(np.asarray(a).tolist()) for k, a in r.columns().items()}
        traj.update(v=_clean(self.scenario.v[:n].tolist()), Delta=_clean(self.scenario.Delta[:n].tolist()),
                    status=r.status, initial=_clean(self.initial.tolist()))
        return {"objective": self.objective, "claim": self.claim, "worst": _clean(self.worst),
                "violation": bool(self.violation), "t": int(self.t), "margin": _clean(self.margin),
                "mc_best": _clean(self.mc_best), "seconds": float(self.seconds), "settings": self.settings,
                "starts": [_clean(s) for s in self.starts], "trajectory": traj}

    def to_json(self, path) -> Path:
        """Write :meth:`to_dict` as JSON.

        Parameters
        ----------
        path : str or pathlib.Path

        Returns
        -------
        pathlib.Path
        """
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=2))
        return path

    def summary(self) -> str:
        """One paragraph: the objective, the worst value, where, and the verdict."""
        verdict = "VIOLATED" if self.violation else "not violated (none found)"
        return (f"{self.objective}: worst {self.worst:.6g} at t = {self.t} (Monte Carlo best {self.mc_best:.6g}); "
                f"claim {self.claim}: {verdict}, margin {self.margin:.3g}; {self.trajectory.status}; "
                f"{self.seconds:.2f} s")


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def _per_step(objective: str, s: _Setup, r) -> np.ndarray:
    """The objective's per-step badness q_t (to maximize), t = 0..T, for a run or a batch ``r``
    (time on the last axis; NaN where a run stopped)."""
    if objective in gain_obj.OBJECTIVES:
        return gain_obj.per_step(objective, s.law, s.rho, r.b, r.eps, r.gamma, r.ebar, r.u)
    V, b, estimate, e, eps, D, true = r.V, r.b, r.estimate, r.e, r.eps, r.D, s.true
    g = np.broadcast_to(s.g[: np.shape(b)[-1]], np.shape(b))
    with np.errstate(invalid="ignore"):
        if objective == "v-increase":
            q = np.diff(V, axis=-1, prepend=np.nan)
        elif objective == "min-b":
            q = -np.abs(b)
        elif objective == "estimate-norm":
            q = np.sqrt(np.sum(estimate[..., : true.shape[0]] ** 2, axis=-1))
        else:  # tail-error: only t = T counts
            q = np.full(np.shape(b), np.nan)
            q[..., -1] = (np.abs(e) - eps - D * g)[..., -1]
    return q


def _score(q: np.ndarray) -> np.ndarray:
    """max_t q_t per run (-inf for a run with no finite value)."""
    with np.errstate(invalid="ignore"):
        return np.where(np.all(np.isnan(q), axis=-1), -np.inf, np.nanmax(np.where(np.isnan(q), -np.inf, q), axis=-1))


def _evaluate(objective: str, s: _Setup, r: sa.SimulationResult) -> tuple[float, bool, int, float]:
    """(worst, violation, t, margin) on a re-simulated run: the exact objective and the claim."""
    n = len(r.t)
    if n == 0:  # u_0 already failed
        return math.nan, objective == "min-b", 0, math.inf
    q = _per_step(objective, s, r)
    if objective == "tail-error" and n < s.T + 1:
        q[-1] = np.nan  # the run stopped before T: no e_T
    finite = ~np.isnan(q)
    t = int(np.argmax(np.where(finite, q, -np.inf))) if finite.any() else 0
    worst = float(q[t]) if finite.any() else math.nan
    stopped = r.diverged_at is not None
    if objective in gain_obj.OBJECTIVES:
        margin = gain_obj.margin(objective, s.rho, q, RATIO_RTOL)
        worst = -worst if objective == "min-ratio" else worst
    elif objective == "v-increase":
        tol = V_TOL * max(1.0, float(np.max(r.V)))
        margin = worst - tol
    elif objective == "min-b":
        worst = -worst
        b = np.abs(r.b)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = b[1:] / b[:-1]
        margin = s.rho * (1 - RATIO_RTOL) - float(np.min(ratio)) if ratio.size else -math.inf
        if stopped and r.stop_reason and "singular" in r.stop_reason:
            margin = math.inf  # b_t = 0 exactly
    elif objective == "tail-error":
        # e_T = -ebar_T (the step at T - 1 steered y_T to y*_T), so |e_T| <= f0_T holds outside the dead zone
        complete = n == s.T + 1
        margin = (worst - float(r.f0[-1]) - ULT_TOL * max(1.0, abs(float(r.e[-1])))) if complete else -math.inf
    else:
        bound = float(np.linalg.norm(r.true_vector)) + math.sqrt(float(r.V[0]))
        margin = worst - bound * (1 + NORM_RTOL)
        if stopped and r.stop_reason and "overflow" in r.stop_reason:
            margin = math.inf  # the estimate (or u, y) overflowed: unbounded
    return worst, bool(margin > 0), t, float(margin)


def _surrogates(objective: str, s: _Setup, u: nlp.Unrolled, t: int, sign: float, scale: float) -> list:
    """The smooth per-step objectives at step t, to maximize (the max/min over t and |e_T| are not smooth)."""
    import casadi as cs

    true, g_t = s.true, float(s.g[t])
    k = true.shape[0]  # p = [theta, b, D, eps]: b, D, eps at k - 3, k - 2, k - 1
    p, p_prev = u.estimates[t][:k], u.estimates[t - 1][:k]
    if objective in gain_obj.OBJECTIVES:
        return gain_obj.surrogates(objective, s.law, s.rho, p, p_prev, u.gamma[t - 1], u.ebar[t - 1], u.u[t - 1],
                                   k - 3)
    if objective == "v-increase":
        return [cs.sumsqr(p - true) - cs.sumsqr(p_prev - true)]
    if objective == "min-b":
        return [-(p[k - 3] ** 2) / scale]
    if objective == "estimate-norm":
        return [cs.sumsqr(p)]
    return [sign * u.e[t - 1] - p[k - 1] - p[k - 2] * g_t]  # tail-error with the sign of e_T at the start


def _monte_carlo(objective: str, s: _Setup, Z: np.ndarray, backend: sa.Backend) -> tuple[np.ndarray, np.ndarray]:
    """(score per run, per-step badness q (n, T + 1), NaN on inactive steps) of the sample
    through simulate_batch: where the runs rank and where their starts are."""
    n, T = Z.shape[0], s.T
    pad = np.zeros((n, 1))
    batch = sa.ScenarioBatch(ystar=np.tile(s.ystar, (n, 1)), v=np.hstack([pad, Z[:, :T]]),
                             Delta=np.hstack([pad, Z[:, T:2 * T] * s.g[1:]]), g=np.tile(s.g, (n, 1)),
                             eps_bound=s.eps, D_bound=s.D)
    initials = np.array([s.initial_of(z) for z in Z]) if s.box > 0 else s.initial
    res = sa.simulate_batch(s.plant, s.law, batch, initials, x0=s.x0, backend=backend)
    q = _per_step(objective, s, res)
    if objective != "tail-error":
        # the estimate moves only where the dead zone is active: elsewhere the surrogate is flat
        # (zero gradient, IPOPT stops at once), so starts are chosen among the active steps
        with np.errstate(invalid="ignore"):
            q = np.where(np.asarray(res.f0) != 0, q, np.nan)
    return _score(q), q


def _candidates(objective: str, score: np.ndarray, q: np.ndarray, starts: int) -> list[tuple[int, int]]:
    """(run, t*) pairs: the best runs at their worst step, and the best run at its next worst steps."""
    order = [int(i) for i in np.argsort(-score, kind="stable") if np.isfinite(score[i])]
    if not order:
        return []
    T = q.shape[1] - 1
    if objective == "tail-error":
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


def falsify(objective: str = "v-increase", *, model=None, variant: Variant | str = Variant.CORRECTED, gain=None,
            b: float = 4.0, b0: float | None = None, G: float = 1.0, steps: int = 30, seed: int = 0,
            eps: float = 0.5, D: float = 1.0, theta: float | None = None, theta0: float | None = None,
            box: float = 0.0, samples: int = 256, starts: int = 4, caps: tuple[int, ...] = CAPS,
            backend: sa.Backend = sa.Backend.CASADI, law: sa.EstimatorLaw | None = None,
            progress: bool = False) -> FalsifyResult:
    """Search the admissible disturbances for the worst closed-loop run for ``objective``.

    See the module docstring for the objectives and claims. The Monte Carlo sample and the
    search are seeded: the same arguments give the same result.

    Parameters
    ----------
    objective : str
        One of :data:`OBJECTIVES`.
    model : symadapt.Model, optional
        Search on a model of your own (:func:`symadapt.load_model`): its plant (any basis, N,
        d and sign of b), law, initial estimate (the centre of ``box``), past outputs, bounds
        eps and D and the set-point and g_t of its signals over ``steps``. The arguments it
        gives (variant, gain, b, b0, theta, theta0, G, eps, D, law) are then refused.
        Default: the Section 5 plant with the arguments below.
    variant : symadapt.Variant or str
        The law's form of (15) and (22)-(24).
    gain : symadapt.GainPolicy or str, optional
        The gain policy (25), or its spelling (``"avoid"``, ``"fixed:1"``; see
        :data:`symadapt.registry.GAINS`); default ``SingularityAvoidingGain()``.
    b, theta : float
        The true plant gain (nonzero) and parameter (default -0.5, the Section 5 plant).
    b0, theta0 : float
        The initial estimates (b0 nonzero; default the Section 5 ones, 0.5 and 1.5); the
        initial D and eps are 0.
    G : float
        The amplitude of g_t = |G sin(0.6 t)| (>= 0).
    steps : int
        The horizon T (>= 2); y* is the Section 5 set-point (1, then 5 from t = 41).
    seed : int
        Seed of the Monte Carlo sample.
    eps, D : float
        The bounds of v_t and of Delta_t / g_t (>= 0); also the true eps and D of V_t (26).
    box : float
        Half-width of the box of theta_0 and b_0 around theta0, b0 (0: fixed; b_0 keeps its
        sign).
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
        A d = 1 law to search instead of ``AdaptiveLaw(1, variant=variant, gain=gain)`` (a
        subclass, a baseline, your own law; ``variant`` and ``gain`` are then not used, and
        the rho of ``min-b`` is its ``law.gain.guarantee`` when it declares one).
    progress : bool
        A progress line on stderr.

    Returns
    -------
    FalsifyResult

    Raises
    ------
    symadapt.ValidationError
        An unknown objective or gain spelling, b or b0 = 0, G, eps, D or box negative or above 1e100,
        steps < 2, samples or starts < 1, an empty or non-positive ``caps``, a negative seed.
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
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise sa.ValidationError("objective", f"one of {', '.join(OBJECTIVES)}", objective)
    if model is not None:
        s = _from_model(model, dict(variant=variant, gain=gain, b=b, b0=b0, theta=theta, theta0=theta0, G=G,
                                    eps=eps, D=D, law=law), steps, box)
    else:
        b0 = INITIAL[1] if b0 is None else b0
        s = _setup(variant, gain, b, b0, G, steps, eps, D, THETA if theta is None else theta,
                   INITIAL[0] if theta0 is None else theta0, box)
        if law is not None:
            s = _with_law(s, law)
    gain_obj.check_law(objective, s.law)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise sa.ValidationError("seed", "a non-negative integer", seed)
    samples, starts = val.positive_int("samples", samples), val.positive_int("starts", starts)
    caps = tuple(val.positive_int("caps", c) for c in (caps if isinstance(caps, (tuple, list)) else (caps,)))
    if not caps:
        raise sa.ValidationError("caps", "at least one iteration cap", caps)
    rng = np.random.default_rng(int(seed))
    Z = _sample(s, samples, rng)
    score, q = _monte_carlo(objective, s, Z, val.enum_member("backend", backend, sa.Backend))
    cands = _candidates(objective, score, q, starts)
    best_i = cands[0][0] if cands else 0
    lo, hi = s.bounds()
    r, sc, p0 = s.simulate(Z[best_i])
    best = (_evaluate(objective, s, r), r, sc, p0)
    mc_best = best[0][0]
    sign_of = (lambda x: 1.0 if x >= 0 else -1.0)
    better = (lambda a, c: _badness(objective, a) > _badness(objective, c))
    per_start = len(gain_obj.BOUNDARY) if objective == "gain-nearest" else 1
    bar = Progress(len(cands) * len(caps) * per_start, label=f"falsify {objective}", unit="solves", enabled=progress)
    unrolled = nlp.unroll(s.plant, s.law, s.initial, s.ystar, s.g, box=s.box > 0, x0=s.x0) if cands else None
    log = []
    T = s.T
    for i, t in cands:
        z0 = Z[i]
        idx = np.r_[np.arange(t), T + np.arange(t), 2 * T + np.arange(len(z0) - 2 * T)]
        sim0, _, _ = s.simulate(z0)
        sign = sign_of(sim0.e[min(t, len(sim0.e) - 1)]) if len(sim0.e) else 1.0
        for expr in _surrogates(objective, s, unrolled, t, sign, max(s.initial[s.d] ** 2, 1e-300)):
            for x, status in nlp.solve(expr, unrolled.variables(t), z0[idx], lo[idx], hi[idx], caps):
                z = z0.copy()
                z[idx] = x
                r, sc, p0 = s.simulate(z)
                ev = _evaluate(objective, s, r)
                log.append({"run": i, "t_star": t, "status": status, "value": ev[0], "violation": ev[1]})
                if better(ev, best[0]):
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
                "G": float(G) if model is None else model.signals.G, "steps": T, "seed": int(seed),
                "eps": s.eps, "D": s.D, "box": s.box, "samples": samples, "starts": starts, "caps": list(caps),
                "rho": s.rho}
    return FalsifyResult(objective=objective, claim=CLAIMS[objective], worst=worst, violation=violation, t=t_w,
                         margin=margin, trajectory=r, scenario=sc, initial=p0, mc_best=mc_best, starts=tuple(log),
                         settings=settings, seconds=time.perf_counter() - t_start)


def _badness(objective: str, ev: tuple) -> tuple:
    """Order of two evaluations: a violation first, then the worse objective value."""
    worst, violation, _, margin = ev
    w = -math.inf if math.isnan(worst) else (-worst if objective in ("min-b", "min-ratio") else worst)
    return (violation, w)


#: the searches of the ``worst-28`` claim (full, quick): G = 3, where the printed normalization
#: matters, from b_0 = 4 (the true b: u_0 is small, so ||chi|| is small while the dead zone is)
WORST_28 = dict(G=3.0, b0=4.0, steps=20)
WORST_28_QUICK = dict(G=3.0, b0=4.0, steps=10, samples=96, starts=2, caps=(10, 40))


def check_worst_V(law: sa.EstimatorLaw, *, quick: bool = False):
    """The ``worst-28`` check: :func:`falsify` with ``v-increase`` on ``law`` (Section 5 plant, G = 3).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A d = 1 law (other d: not checkable).
    quick : bool
        The smaller search (T = 10, 96 runs, 2 starts).

    Returns
    -------
    proofs_checks.evidence.Finding
        VIOLATED_NUMERICALLY with the re-simulated run as the counterexample when the search
        found V_t > V_{t-1}, else HOLDS_NUMERICALLY (none found: a search, not a proof); the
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
