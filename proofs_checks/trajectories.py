r"""Claims about whole closed-loop trajectories, checked on simulated runs of the :math:`d = 1`
Section 5 plant (``symadapt.simulate_batch``, the same CasADi closed-loop step as everywhere):

``lemma-a``, Lemma a)
    :math:`D_t`, :math:`\varepsilon_t` non-decreasing and bounded by :math:`D^* + \sqrt{V_0}`,
    :math:`\varepsilon^* + \sqrt{V_0}`
``lemma-b``, (29)
    :math:`\sum_t f_0^2/N_t \le V_0 / (\gamma_{\min} (2 - \gamma_{\max}))`, and the sharper
    :math:`\sum_t \gamma_t (2 - \gamma_t) f_0^2/N_t \le V_0 - V_T`
``traj-28``, (28)
    :math:`V_t` non-increasing along the runs
``ratio-30``, (30)
    the count of steps with :math:`f_0^2/N_t > \eta` against :math:`V_0/(\gamma_{\min} (2 - \gamma_{\max}) \eta)`,
    for several :math:`\eta`; the tail/head maximum is reported
``fit-34``, (33), (34)
    smallest :math:`C` with :math:`\|\chi_{t-1}\| \le C_5 \max_{\tau \le t} |f_0(\tau)| + C_6` (and with
    :math:`\max |e_\tau|` for (33)) fitted on :math:`T/2` and :math:`T`: an observation, not a proof
``ultimate-31``, (31)
    :math:`|e_t| - \varepsilon_T - D_T g_t \le f_0(t)` on every step (the per-step reduction of (31) to
    (35)); the tail excess is reported

A run checks a statement on a finite horizon only ("holds numerically": on these runs, to
the stated tolerance). ``lemma-a``, ``lemma-b``, ``traj-28``, ``ratio-30`` and ``ultimate-31`` are decided by
:mod:`proofs_checks.reductions` (induction and telescoping from the per-step proofs); these
runs are their floating-point cross-check, and the verdict for a law whose premises fail.
:math:`N_t`, :math:`f_0` and :math:`\gamma_t` are re-evaluated by mapping the law's own Function over the recorded
steps.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np

import symadapt as sa
from symadapt.law.protocol import EXPRESSION_KEYS

from ._common import gain_range
from .evidence import Finding, Method, Verdict, found
from .tolerances import ULT_TOL, V_TOL

# Runs x steps of the d = 1 Section 5 plant (G alternating 1 and 3), full and quick
TRAJ_RUNS, TRAJ_STEPS = 32, 1000
QUICK_RUNS, QUICK_STEPS = 8, 300

# Tolerances (named, explained):
# MONO_TOL: D_t, eps_t are sums of non-negative terms in exact arithmetic; in double
#   precision an update can only add, so any decrease at all is a violation.
MONO_TOL = 0.0
# SUM_REL_TOL: relative slack of the (29) comparison, for summation rounding over T terms.
SUM_REL_TOL = 1e-9
# V_TOL (proofs_checks.tolerances): relative slack for V_t <= V_{t-1} (rounding of the squared norm).
# ETA_LEVELS: levels eta of the quantitative form of (30) (counts of f0^2/N_t > eta).
ETA_LEVELS = (1e-1, 1e-2, 1e-3, 1e-4)
# ABS_TINY: floor of the head maximum in the reported tail/head ratio.
ABS_TINY = 1e-12
# ULT_TOL (proofs_checks.tolerances): rounding allowance (output units) for the exact domination
#   |e_t| - eps_T - D_T g_t <= f0_t.
# FIT_REL_TOL: the fitted constants of (33)/(34) may not grow from horizon T/2 to T by more.
FIT_REL_TOL = 1e-6


@dataclass(frozen=True)
class Runs:
    r"""Simulated closed-loop runs of one law, with the per-step quantities the checks need.

    Attributes
    ----------
    law : symadapt.EstimatorLaw
        The law simulated.
    batch : symadapt.BatchResult
        The runs.
    chi : numpy.ndarray
        :math:`(B, T, 2)`: :math:`\chi_{t-1}` (18) for :math:`t = 1, \dots, T`.
    norm2 : numpy.ndarray
        :math:`(B, T)`: the law's normalization :math:`N_t`, re-evaluated through its Function.
    g : numpy.ndarray
        :math:`(B, T + 1)`: :math:`g_t`.
    true : numpy.ndarray
        :math:`(B, d + 3)`: the true extended vector (19) of each run.
    steps : int
        :math:`T`.
    """

    law: sa.EstimatorLaw
    batch: sa.BatchResult
    chi: np.ndarray
    norm2: np.ndarray
    g: np.ndarray
    true: np.ndarray
    steps: int

    @property
    def ok_rows(self) -> np.ndarray:
        """Runs that did not diverge."""
        return np.asarray(self.batch.diverged_at) < 0

    @property
    def decrease_constant(self) -> float:
        r""":math:`\gamma_{\min} (2 - \gamma_{\max})` of the law's gain policy (25), as in (27b), (29)."""
        gmin, gmax = gain_range(self.law)
        return gmin * (2 - gmax)


def scenarios(*, runs: int, steps: int, seed: int = 0):
    r"""The scenarios of the trajectory claims.

    Section 5 signals with seeds from ``seed`` and :math:`G` alternating 1 (as in the paper,
    :math:`g_t \le 1`) and 3 (:math:`g_t` up to 3: where the printed normalization matters). :math:`v_t` is the
    PRBS, always at its bound :math:`\pm\varepsilon`; in every other pair of runs :math:`\Delta_t` is also put on
    its bound, :math:`\pm D g_t` with a random sign (extreme points of the admissible disturbances, (6), (7)).

    Parameters
    ----------
    runs, steps : int
        Number and length of the scenarios.
    seed : int
        Seed of the scenario seeds and of the signs of :math:`\Delta_t`.

    Returns
    -------
    list of symadapt.Scenario
    """
    rng = np.random.default_rng(seed)
    seeds = rng.integers(0, 2**31, runs)
    Gs = [1.0 if i % 2 == 0 else 3.0 for i in range(runs)]
    out = []
    for i, (s, G) in enumerate(zip(seeds, Gs, strict=True)):
        sc = sa.paper_scenario(seed=int(s), steps=steps, G=G)
        if (i // 2) % 2 == 1:
            sign = rng.choice([-1.0, 1.0], sc.g.shape[0])
            sc = sa.Scenario(
                ystar=sc.ystar,
                v=sc.v,
                Delta=sign * sc.D_bound * sc.g,
                g=sc.g,
                eps_bound=sc.eps_bound,
                D_bound=sc.D_bound,
                name=sc.name + "-extreme",
            )
        out.append(sc)
    return out


def simulate_runs(law: sa.EstimatorLaw, *, runs: int = 16, steps: int = 400, seed: int = 0) -> Runs:
    """Simulate ``runs`` runs of ``steps`` steps of the Section 5 plant under ``law`` (cached).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A :math:`d = 1` law (the plant's); a law that is not hashable is simulated, not cached.
    runs, steps : int
        Number and length of the runs (:func:`scenarios`).
    seed : int
        Seed of the scenarios.

    Returns
    -------
    Runs

    Raises
    ------
    symadapt.ValidationError
        ``law.d != 1`` (naming ``law``).
    """
    if law.d != 1:
        raise sa.ValidationError("law", "a d = 1 law (the Section 5 plant)", f"d = {law.d}")
    try:
        hash(law)
    except TypeError:
        return _simulate(law, runs, steps, seed)
    return _cached(law, runs, steps, seed)


def _simulate(law, runs, steps, seed) -> Runs:
    from .context import section5

    ex = section5()  # the paper's plant and initial estimate: these runs are Section 5's
    scen = scenarios(runs=runs, steps=steps, seed=seed)
    batch = sa.simulate_batch(ex.plant, law, scen, ex.initial)
    B, T = batch.B, batch.T
    phi = ex.plant.basis.function
    y = batch.y
    # chi_{t-1} = [phi(y_{t-1}), u_{t-1}]  (18), t = 1..T
    phi_prev = np.array(phi.map(B * T)(y[:, :-1].reshape(1, -1))).reshape(B, T)
    chi = np.stack([phi_prev, batch.u[:, :-1]], axis=2)
    g = np.stack([s.g for s in scen])
    F = law.casadi_function().map(B * T)
    est_prev = batch.estimate[:, :-1, :].reshape(B * T, -1).T
    res = F(est_prev, chi.reshape(B * T, 2).T, g[:, 1:].reshape(1, -1), y[:, 1:].reshape(1, -1))
    norm2 = np.array(res[EXPRESSION_KEYS.index("norm2")]).reshape(B, T)
    true = np.stack([ex.plant.true_extended(s.eps_bound, s.D_bound) for s in scen])
    return Runs(law=law, batch=batch, chi=chi, norm2=norm2, g=g, true=true, steps=steps)


_cached = functools.lru_cache(maxsize=16)(_simulate)


def _judged(fn):
    """A trajectory check from ``fn(R) -> (holds, Finding fields)``: holds numerically or
    violated numerically; when every run diverged, violated without calling ``fn``."""

    @functools.wraps(fn)
    def check(R: Runs) -> Finding:
        t0 = time.perf_counter()
        if not R.ok_rows.any():
            return found(t0, Method.TRAJECTORY, Verdict.VIOLATED_NUMERICALLY, detail="every run diverged")
        holds, fields = fn(R)
        return found(t0, Method.TRAJECTORY, Verdict.HOLDS_NUMERICALLY if holds else Verdict.VIOLATED_NUMERICALLY,
                     **fields)

    return check


@_judged
def check_lemma_a(R: Runs):
    r"""Lemma a): :math:`D_t`, :math:`\varepsilon_t` non-decreasing and bounded by :math:`D^* + \sqrt{V_0}`,
    :math:`\varepsilon^* + \sqrt{V_0}`.

    Parameters
    ----------
    R : Runs
        The runs; :math:`V_0` on the first :math:`d + 3` entries of the initial state.

    Returns
    -------
    Finding
        Holds numerically when no run decreases, exceeds a cap or diverges; the margin is
        the smaller of the least increment and the least cap slack.
    """
    law, b = R.law, R.batch
    d = law.d
    est = b.estimate[R.ok_rows]
    true = R.true[R.ok_rows]
    dD = np.diff(est[:, :, d + 1], axis=1)
    de = np.diff(est[:, :, d + 2], axis=1)
    worst_mono = float(min(dD.min(), de.min()))
    V0 = np.sum((true - est[:, 0, : d + 3]) ** 2, axis=1)
    capD = true[:, d + 1] + np.sqrt(V0)
    cape = true[:, d + 2] + np.sqrt(V0)
    worst_cap = float(min((capD - est[:, :, d + 1].max(axis=1)).min(), (cape - est[:, :, d + 2].max(axis=1)).min()))
    n_div = int((~R.ok_rows).sum())
    return worst_mono >= -MONO_TOL and worst_cap >= 0 and n_div == 0, dict(
        margin=min(worst_mono, worst_cap), samples=int(est.shape[0]),
        detail=f"min increment {worst_mono:.3g}, min cap slack {worst_cap:.3g}, diverged {n_div}; "
        f"T={R.steps} (finite horizon)")


@_judged
def check_lemma_b(R: Runs):
    r"""(29): :math:`\sum_t f_0^2/N_t \le V_0/(\gamma_{\min}(2 - \gamma_{\max}))`, and the sharper
    :math:`\sum_t \gamma_t(2 - \gamma_t) f_0^2/N_t \le V_0 - V_T`.

    Parameters
    ----------
    R : Runs
        Runs of a law with a gain policy: its :math:`\gamma_{\min}`, :math:`\gamma_{\max}` give the constant.

    Returns
    -------
    Finding
        The margin is the worst relative slack of the two sums; violated when
        :math:`\gamma_{\min} (2 - \gamma_{\max}) \le 0` (then (29) bounds nothing).

    Raises
    ------
    symadapt.ValidationError
        ``R.law`` has no gain policy, so (29) has no constant.
    """
    b = R.batch
    k = R.decrease_constant
    if not k > 0:
        return False, dict(margin=k, detail=f"gamma_min(2 - gamma_max) = {k:g} <= 0: (29) bounds nothing")
    ok = R.ok_rows
    f0 = b.f0[ok, 1:]
    s = np.sum(f0**2 / R.norm2[ok], axis=1)
    V = b.V[ok]
    bound = V[:, 0] / k
    rel = (bound - s) / np.maximum(1.0, bound)
    gam = b.gamma[ok, 1:]
    sharp = np.sum(gam * (2 - gam) * f0**2 / R.norm2[ok], axis=1)
    rel2 = (V[:, 0] - V[:, -1] - sharp) / np.maximum(1.0, V[:, 0])
    worst = float(min(rel.min(), rel2.min()))
    return worst >= -SUM_REL_TOL and (~ok).sum() == 0, dict(
        margin=worst, samples=int(ok.sum()),
        detail=f"max sum/bound = {float(np.max(s / bound)):.3g}; sharper form slack {float(rel2.min()):.3g}")


@_judged
def check_V_traj(R: Runs):
    r"""(28) along the runs: :math:`V_t \le V_{t-1}` (relative tolerance ``V_TOL``).

    Parameters
    ----------
    R : Runs
        The runs (:math:`V_t` from the batch result, on :math:`[\theta, b, D, \varepsilon]`).

    Returns
    -------
    Finding
        Holds numerically with no increase and no divergence; the margin is the least
        relative decrease.
    """
    V = R.batch.V
    dV = np.diff(V, axis=1) / np.maximum(1.0, V[:, :-1])
    fin = np.isfinite(dV)
    worst = float(-np.max(np.where(fin, dV, -np.inf)))
    n_inc = int(np.sum(np.where(fin, dV, 0) > V_TOL))
    n_div = int((~R.ok_rows).sum())
    return n_inc == 0 and n_div == 0, dict(margin=worst, samples=int(fin.sum()),
                                           detail=f"{n_inc} increases, {n_div} diverged runs")


@_judged
def check_ratio(R: Runs):
    r"""(30), (35): :math:`r_t = f_0^2/N_t \to 0`, in its quantitative form on a finite run.

    By (29), for every level :math:`\eta` the number of steps with :math:`r_t > \eta` is at most
    :math:`V_0 / (\gamma_{\min} (2 - \gamma_{\max}) \eta)`, a bound that does not grow with :math:`T` (so
    :math:`r_t \to 0`).
    The ratio of the tail maximum (last quarter) to the head maximum (first quarter) is
    reported, not judged: with disturbances at their bounds late bursts are sparse but occur.

    Parameters
    ----------
    R : Runs
        Runs of a law with a gain policy (the count bound uses :math:`\gamma_{\min} (2 - \gamma_{\max})`).

    Returns
    -------
    Finding
        The margin is the least slack (allowed - observed count) over the levels :math:`\eta`.

    Raises
    ------
    symadapt.ValidationError
        ``R.law`` has no gain policy to bound the counts with.
    """
    b = R.batch
    k = R.decrease_constant
    ok = R.ok_rows
    r = b.f0[ok, 1:] ** 2 / R.norm2[ok]
    V0 = b.V[ok, 0]
    T = r.shape[1]
    worst = np.inf
    for eta in ETA_LEVELS:
        count = np.sum(r > eta, axis=1)
        allowed = V0 / (k * eta) if k > 0 else np.zeros_like(V0)
        worst = min(worst, float(np.min(allowed - count)))
    head = r[:, : T // 4].max(axis=1)
    tail = r[:, 3 * T // 4 :].max(axis=1)
    return worst >= 0 and (~ok).sum() == 0, dict(
        margin=worst, samples=int(ok.sum()),
        detail=f"min slack of the counts {worst:.3g} (eta = {', '.join(f'{e:g}' for e in ETA_LEVELS)}); "
        f"tail/head max {float(np.max(tail / np.maximum(head, ABS_TINY))):.2g}; T={R.steps}, finite horizon")


def _fit(norm_chi, driver):
    r"""Smallest :math:`C_5 + C_6` (both :math:`\ge 0`) with ``norm_chi`` :math:`\le C_5` ``driver``
    :math:`+ C_6` (linear program)."""
    from scipy.optimize import linprog

    A = -np.column_stack([driver, np.ones_like(driver)])
    res = linprog(c=[1.0, 1.0], A_ub=A, b_ub=-norm_chi, bounds=[(0, None), (0, None)], method="highs")
    return res.x if res.success else np.array([np.inf, np.inf])


@_judged
def check_linear_bound(R: Runs):
    r"""(32)-(34): :math:`\|\chi_{t-1}\| \le C_5 \max_{\tau \le t} |f_0(\tau)| + C_6` (and
    :math:`C_3 \max |e_\tau| + C_4`).

    The smallest constants are fitted per run on the horizons :math:`T/2` and :math:`T`; they must not grow
    (relative ``FIT_REL_TOL``).

    Parameters
    ----------
    R : Runs
        The runs (:math:`\chi_{t-1}`, :math:`f_0` and :math:`e_t` of each).

    Returns
    -------
    Finding
        With the largest fitted constants over the runs; the margin is minus the largest
        relative growth of :math:`C_5 + C_6` (or :math:`C_3 + C_4`).
    """
    b = R.batch
    ok = np.flatnonzero(R.ok_rows)
    worst = 0.0
    worst_c = None
    cmax = {"34": np.zeros(2), "33": np.zeros(2)}
    for i in ok:
        nc = np.linalg.norm(R.chi[i], axis=1)
        mf = np.maximum.accumulate(np.abs(b.f0[i, 1:]))
        me = np.maximum.accumulate(np.abs(b.e[i, 1:]))
        T = nc.shape[0]
        for driver, name in ((mf, "34"), (me, "33")):
            ch = _fit(nc[: T // 2], driver[: T // 2])
            cf = _fit(nc, driver)
            cmax[name] = np.maximum(cmax[name], cf)
            grow = (cf.sum() - ch.sum()) / max(1.0, ch.sum()) if np.all(np.isfinite(cf)) else np.inf
            if not grow <= worst:
                worst, worst_c = grow, (name, ch, cf)
    c5, c6 = cmax["34"]
    c3, c4 = cmax["33"]
    det = (
        f"per-run (C5, C6) and (C3, C4) identical on T/2 and T; max over runs C5={c5:.3g}, C6={c6:.3g}, "
        f"C3={c3:.3g}, C4={c4:.3g}"
        if worst_c is None
        else (f"({worst_c[0]}) C grew {worst:.3g}: {worst_c[1].round(4).tolist()} -> {worst_c[2].round(4).tolist()}")
    )
    return worst <= FIT_REL_TOL and len(ok) == b.B, dict(margin=-worst, samples=len(ok), detail=det + f"; T={R.steps}")


@_judged
def check_ultimate(R: Runs):
    r"""(31), well posed: :math:`\limsup_t (|e_t| - \varepsilon_\infty - D_\infty g_t) \le 0` (printed (31) has
    :math:`t` on both sides of a limsup).

    On a finite run: the positive excess is dominated by :math:`f_0(t)` on every step (so (31) follows
    from (35)); the tail excess is reported.

    Parameters
    ----------
    R : Runs
        The runs; :math:`\varepsilon_T`, :math:`D_T` of the last estimate stand for :math:`\varepsilon_\infty`,
        :math:`D_\infty`.

    Returns
    -------
    Finding
        The margin is minus the largest excess over :math:`f_0(t)` (rounding allowance ``ULT_TOL``).
    """
    b = R.batch
    ok = R.ok_rows
    d = R.law.d
    e = np.abs(b.e[ok])
    epsT = b.estimate[ok, -1, d + 2][:, None]
    DT = b.estimate[ok, -1, d + 1][:, None]
    g = R.g[ok]
    T = e.shape[1]
    excess = e - epsT - DT * g
    f0 = np.abs(b.f0[ok])
    ebar = np.abs(b.ebar[ok])
    # e_t = -ebar_t for t >= 1 ((8), (11), (16): u_{t-1} steered y_t to y*_t), so the exact
    # structure gives |e_t| - eps_T - D_T g_t <= f0_t (proved per step: ultimate-step), and
    # (31) follows from (35), f0_t -> 0 (not proved here). Checked here on every step.
    dom = float(np.max(excess[:, 1:] - f0[:, 1:]))
    gap_ebar = float(np.max((ebar - epsT - DT * g - f0)[:, 1:]))
    tail = excess[:, 3 * T // 4 :]
    worst = float(np.max(tail))
    return bool(max(dom, gap_ebar) <= ULT_TOL and (~ok).sum() == 0 and np.isfinite(worst)), dict(
        margin=-max(dom, gap_ebar), samples=int(ok.sum()),
        detail=f"tail max excess {worst:.3g}; excess - f0 <= {max(dom, gap_ebar):.2g} on all steps "
        f"(reduces (31) to (35)); T={R.steps}, finite horizon")
