r"""The falsifier's objectives: each one object that :func:`proofs_checks.falsify` consumes.

An :class:`Objective` says which claim it attacks and how: the per-step quantity :math:`q_t` to make
large on a run, the margin that decides whether the run breaks the claim, the smooth CasADi
surrogate IPOPT maximizes at a chosen step, and how two runs rank. The search
(:mod:`proofs_checks.falsifier`) knows nothing else about it:

``v-increase``: :math:`\max_t V_t - V_{t-1}`
    claim (27)/(28): :math:`V_t \le V_{t-1}`
``min-b``: :math:`\min_t |b_t|`
    claim (12) with (25): :math:`|b_t| \ge \rho |b_{t-1}|`
``tail-error``: :math:`|e_T| - \varepsilon_T - D_T g_T`
    claim: the per-step form of (31), :math:`|e_T| - \varepsilon_T - D_T g_T \le f_0(T)`
``estimate-norm``: :math:`\max_t \|p_t\|`
    claim (27): :math:`\|p_t - p^*\| \le \|p_0 - p^*\|`, so :math:`\|p_t\| \le \|p^*\| + \sqrt{V_0}`
``min-ratio``: :math:`\min_t |b_t| / |b_{t-1}|`
    claim (12): :math:`|b_t| \ge \rho |b_{t-1}|`
``gain-nearest``: the largest breach of the policy's decision
    claim (25), (12): :math:`b_t = b_{t-1} + \gamma_t c_t` (the guard did not act), :math:`\gamma_t`
    admissible and the admissible gain nearest to nominal

(:math:`V_t` of (26) with the true vector :math:`p^* = [\theta, b, D, \varepsilon]`; :math:`\rho` is the gain
policy's declared guarantee, or the default SingularityAvoidingGain's for a policy that declares none,
as in ``gain-uniform``; the tail claim uses :math:`e_T = -\bar e_T`, which holds whatever the reference:
the step at :math:`T - 1` steers :math:`y_T` to :math:`y^*_T`.)

The gain objectives read a run's :math:`b_t`, :math:`\varepsilon_t`, :math:`\gamma_t`, :math:`\bar e_t` and
:math:`u_t` only. The :math:`b`-increment per unit gain of step :math:`t` is recovered from the
:math:`\varepsilon` component of the update, whose direction entry is 1 in (17), (20) and (24):
:math:`\varepsilon_t - \varepsilon_{t-1} = \gamma_t f_0 / N_t`, so

.. math::

    c_t = \frac{\varepsilon_t - \varepsilon_{t-1}}{\gamma_t} \operatorname{sign}(\bar e_t) u_{t-1}, \qquad
    b_t(\gamma) = b_{t-1} + \gamma c_t.

``gain-nearest`` checks the policy's decision at step :math:`t` against the statement of the claims
``gain-nearest`` and ``gain-12`` (no copy of any policy: the definitions, evaluated on the run):

- the stored :math:`b_t` is :math:`b_{t-1} + \gamma_t c_t` (the law's guard did not act:
  :math:`b_t = b_{t-1}` while :math:`\gamma_t c_t` is visible, :math:`|\gamma_t c_t| > 2^{-40} |b_{t-1}|`,
  breaks it);
- :math:`\gamma_t` is admissible: :math:`|b_t(\gamma_t)| \ge r |b_{t-1}|`, :math:`r` the declared selection
  ratio (``GainPolicy.selection_ratio``; :math:`\rho` for the nominal gain, which the policy keeps when it
  passes its test);
- no gain in :math:`[\gamma_{\min}, \gamma_{\max}]` admissible for :math:`r` is nearer to the nominal one
  (the candidates: the nominal gain, the edges :math:`\gamma_0 (1 \mp r)` of the forbidden interval,
  :math:`\gamma_0 = -b_{t-1} / c_t`, clipped to the range, and the range's ends).

Its :math:`q_t` is the largest breach (relative to :math:`|b_{t-1}|`, or in gain units), or, where none,
minus the distance of the nominal gain's ratio :math:`|b_t(\text{nominal})| / |b_{t-1}|` to :math:`\rho`: the runs and
steps nearest the policy's decision boundary rank first, and the search aims at that boundary from
both sides (:data:`BOUNDARY`), where a wrong test or a wrong edge shows.

An objective of your own is a subclass with its ``per_step``, ``margin`` and ``surrogates``
(docs/checks.md, "An objective of your own"); pass the object to ``falsify``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

import symadapt as sa

from .tolerances import GAIN_TOL, NORM_RTOL, RATIO_RTOL, ULT_TOL, V_TOL

__all__ = ["BUILT_IN", "OBJECTIVES", "Evaluation", "Objective", "as_objective", "gain_increments",
           "nearest_gain_breach"]

# VISIBLE: |gamma c_t| above this fraction of |b_{t-1}| moves b_t in double (b_t = b_{t-1} is then the guard acting)
VISIBLE = 2.0 ** -40
#: the nominal gain's ratio aimed at by the NLP, as factors of rho: just above and just below the threshold
BOUNDARY = (1 + 1e-9, 1 - 1e-9)


class Evaluation(NamedTuple):
    """An objective on one re-simulated run (:meth:`Objective.evaluate`).

    Attributes
    ----------
    worst : float
        The objective's value (for a minimized one, the smallest value over :math:`t`).
    violation : bool
        Whether the run breaks the claim beyond its allowance.
    t : int
        The step where ``worst`` is attained.
    margin : float
        How far the run is from breaking the claim: positive = broken.
    """

    worst: float
    violation: bool
    t: int
    margin: float


def _stopped_by(run, word: str) -> bool:
    """Whether ``run`` stopped early for a reason that names ``word``."""
    return run.diverged_at is not None and bool(run.stop_reason) and word in run.stop_reason


@dataclass(frozen=True)
class Objective:
    r"""What the falsifier makes as bad as it can, and the claim that decides a violation.

    A subclass implements :meth:`per_step`, :meth:`margin` and :meth:`surrogates`; the search
    (:func:`proofs_checks.falsify`) ranks its Monte Carlo runs by :math:`\max_t q_t`, optimizes the
    surrogates with IPOPT at the steps where the best runs are worst, re-simulates every point
    and keeps the run :meth:`badness` ranks worst.

    The ``setup`` the methods receive is the search's loop: ``setup.plant``, ``setup.law``,
    ``setup.initial`` (:math:`p_0`), ``setup.ystar``, ``setup.g`` (:math:`g_0, \dots, g_T`), ``setup.eps``,
    ``setup.D``, ``setup.rho`` (the policy's declared guarantee, or the default policy's),
    ``setup.T``, ``setup.d`` and ``setup.true`` (:math:`p^* = [\theta, b, D, \varepsilon]`).

    Attributes
    ----------
    name : str
        Its name (``symadapt falsify --objective NAME`` for the built-in ones).
    statement : str
        The claim it attacks, in the paper's symbols (the result's ``claim``).
    claims : tuple of str
        The ids of the ``symadapt check`` claims it cross-checks (proofs_checks.CLAIMS).
    minimize : bool
        The reported value is the smallest of a quantity over :math:`t` (:math:`q_t` is its negative).
    final_step : bool
        Only :math:`t = T` counts: the IPOPT starts are at :math:`T` and the Monte Carlo ranking keeps every
        run's :math:`q_T`. Otherwise the ranking keeps only the steps where the dead zone is active
        (elsewhere the estimate does not move and a surrogate of it is flat: IPOPT would stop
        at once).
    broken_without_steps : bool
        A run whose :math:`u_0` already failed (:math:`b_0 = 0`) breaks the claim.
    """

    name: str
    statement: str
    claims: tuple = ()
    minimize: bool = False
    final_step: bool = False
    broken_without_steps: bool = False

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise sa.ParameterTypeError("name", "a non-empty string", self.name)
        if not isinstance(self.statement, str):
            raise sa.ParameterTypeError("statement", "a string", self.statement)
        if not isinstance(self.claims, tuple) or not all(isinstance(c, str) for c in self.claims):
            raise sa.ParameterTypeError("claims", "a tuple of claim ids (strings)", self.claims)

    def per_step(self, setup, run) -> np.ndarray:
        r""":math:`q_t` to maximize, :math:`t = 0, \dots, T`, for a run or a batch (time on the last axis; NaN
        where a run stopped or where :math:`q_t` is not defined).

        Parameters
        ----------
        setup : object
            The search's loop (class docstring).
        run : symadapt.SimulationResult or symadapt.BatchResult

        Returns
        -------
        numpy.ndarray
        """
        raise NotImplementedError(f"{type(self).__name__}.per_step")

    def margin(self, setup, run, q: np.ndarray, worst: float) -> float:
        r"""How far a re-simulated run is from breaking the claim (positive: broken).

        Parameters
        ----------
        setup : object
            The search's loop.
        run : symadapt.SimulationResult
            The run (at least one step).
        q : numpy.ndarray
            Its :meth:`per_step`.
        worst : float
            :math:`\max_t q_t` (NaN when no :math:`q_t` is finite).

        Returns
        -------
        float
        """
        raise NotImplementedError(f"{type(self).__name__}.margin")

    def surrogates(self, setup, loop, t: int, start) -> list:
        r"""The smooth objectives at step :math:`t` (to maximize), one IPOPT run each.

        Parameters
        ----------
        setup : object
            The search's loop.
        loop : proofs_checks._falsify_nlp.Unrolled
            The closed loop as CasADi SX expressions of the disturbances: ``loop.estimates[t]``
            (:math:`p_t`), ``loop.e[t - 1]``, ``loop.f0[t - 1]``, ``loop.gamma[t - 1]``, ``loop.ebar[t - 1]``
            (at step :math:`t`) and ``loop.u[t]``.
        t : int
            The step, :math:`1, \dots, T`.
        start : symadapt.SimulationResult
            The run IPOPT starts from.

        Returns
        -------
        list of casadi.SX
        """
        raise NotImplementedError(f"{type(self).__name__}.surrogates")

    def check_law(self, law) -> None:
        """Refuse a law the objective cannot read (a ValidationError naming ``objective``); any law by default.

        Parameters
        ----------
        law : symadapt.EstimatorLaw

        Returns
        -------
        None
        """

    def evaluate(self, setup, run) -> Evaluation:
        """The exact objective and the claim's verdict on a re-simulated run.

        Parameters
        ----------
        setup : object
            The search's loop.
        run : symadapt.SimulationResult

        Returns
        -------
        Evaluation
        """
        if len(run.t) == 0:  # u_0 already failed
            return Evaluation(math.nan, self.broken_without_steps, 0, math.inf)
        q = self.per_step(setup, run)
        finite = ~np.isnan(q)
        t = int(np.argmax(np.where(finite, q, -np.inf))) if finite.any() else 0
        worst = float(q[t]) if finite.any() else math.nan
        margin = self.margin(setup, run, q, worst)
        return Evaluation(-worst if self.minimize else worst, bool(margin > 0), t, float(margin))

    def badness(self, ev: Evaluation) -> tuple:
        """The rank of an evaluation (larger: worse): a violation first, then the worse value.

        Parameters
        ----------
        ev : Evaluation

        Returns
        -------
        tuple
        """
        worst, violation = ev[0], ev[1]
        w = -math.inf if math.isnan(worst) else (-worst if self.minimize else worst)
        return (violation, w)


def _g(setup, b):
    """:math:`g_t` broadcast to the shape of a run's :math:`b` (time on the last axis)."""
    return np.broadcast_to(setup.g[: np.shape(b)[-1]], np.shape(b))


@dataclass(frozen=True)
class _VIncrease(Objective):
    r"""v-increase: :math:`q_t = V_t - V_{t-1}`; the claim (27)/(28) :math:`V_t \le V_{t-1}`, allowance
    ``V_TOL`` :math:`\max(1, \max_t V_t)`."""

    def per_step(self, setup, run):
        with np.errstate(invalid="ignore"):
            return np.diff(run.V, axis=-1, prepend=np.nan)

    def margin(self, setup, run, q, worst):
        return worst - V_TOL * max(1.0, float(np.max(run.V)))

    def surrogates(self, setup, loop, t, start):
        import casadi as cs

        k = setup.true.shape[0]
        p, p_prev = loop.estimates[t][:k], loop.estimates[t - 1][:k]
        return [cs.sumsqr(p - setup.true) - cs.sumsqr(p_prev - setup.true)]


@dataclass(frozen=True)
class _MinB(Objective):
    r"""min-b: :math:`q_t = -|b_t|`; the claim (12) with (25) :math:`|b_t| \ge \rho |b_{t-1}|`, :math:`b_t \ne 0`
    (:math:`b_t = 0`: broken)."""

    def per_step(self, setup, run):
        with np.errstate(invalid="ignore"):
            return -np.abs(run.b)

    def margin(self, setup, run, q, worst):
        if _stopped_by(run, "singular"):
            return math.inf  # b_t = 0 exactly
        b = np.abs(run.b)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = b[1:] / b[:-1]
        return setup.rho * (1 - RATIO_RTOL) - float(np.min(ratio)) if ratio.size else -math.inf

    def surrogates(self, setup, loop, t, start):
        k = setup.true.shape[0]  # p = [theta, b, D, eps]: b at k - 3
        scale = max(setup.initial[setup.d] ** 2, 1e-300)
        return [-(loop.estimates[t][:k][k - 3] ** 2) / scale]


@dataclass(frozen=True)
class _TailError(Objective):
    r"""tail-error: :math:`q_T = |e_T| - \varepsilon_T - D_T g_T` (NaN before :math:`T` and on a run stopped
    before :math:`T`); the claim :math:`|e_T| - \varepsilon_T - D_T g_T \le f_0(T)`, allowance ``ULT_TOL``
    :math:`\max(1, |e_T|)`."""

    def per_step(self, setup, run):
        b = run.b
        q = np.full(np.shape(b), np.nan)
        if np.shape(b)[-1] == setup.T + 1:  # a run stopped before T has no e_T
            with np.errstate(invalid="ignore"):
                q[..., -1] = (np.abs(run.e) - run.eps - run.D * _g(setup, b))[..., -1]
        return q

    def margin(self, setup, run, q, worst):
        # e_T = -ebar_T (the step at T - 1 steered y_T to y*_T), so |e_T| <= f0_T holds outside the dead zone
        if len(run.t) != setup.T + 1:
            return -math.inf
        return worst - float(run.f0[-1]) - ULT_TOL * max(1.0, abs(float(run.e[-1])))

    def surrogates(self, setup, loop, t, start):
        k = setup.true.shape[0]  # D, eps at k - 2, k - 1
        e = start.e
        sign = (1.0 if e[min(t, len(e) - 1)] >= 0 else -1.0) if len(e) else 1.0  # the sign of e_T at the start
        p = loop.estimates[t][:k]
        return [sign * loop.e[t - 1] - p[k - 1] - p[k - 2] * float(setup.g[t])]


@dataclass(frozen=True)
class _EstimateNorm(Objective):
    r"""estimate-norm: :math:`q_t = \|p_t\|`; the claim :math:`\|p_t\| \le \|p^*\| + \sqrt{V_0}`, allowance
    ``NORM_RTOL`` (an overflow of the estimate, :math:`u` or :math:`y`: broken)."""

    def per_step(self, setup, run):
        k = setup.true.shape[0]
        with np.errstate(invalid="ignore"):
            return np.sqrt(np.sum(run.estimate[..., :k] ** 2, axis=-1))

    def margin(self, setup, run, q, worst):
        if _stopped_by(run, "overflow"):
            return math.inf  # the estimate (or u, y) overflowed: unbounded
        bound = float(np.linalg.norm(run.true_vector)) + math.sqrt(float(run.V[0]))
        return worst - bound * (1 + NORM_RTOL)

    def surrogates(self, setup, loop, t, start):
        import casadi as cs

        return [cs.sumsqr(loop.estimates[t][: setup.true.shape[0]])]


def _previous(a: np.ndarray) -> np.ndarray:
    """:math:`a_{t-1}` on the last axis (NaN at :math:`t = 0`)."""
    a = np.asarray(a, dtype=float)
    return np.concatenate([np.full(a.shape[:-1] + (1,), np.nan), a[..., :-1]], axis=-1)


def gain_increments(b, eps, gamma, ebar, u) -> tuple[np.ndarray, np.ndarray]:
    r"""(:math:`c_t`, its relative rounding) for :math:`t = 0, \dots, T` (NaN at :math:`t = 0`), time on the
    last axis (module docstring).

    Parameters
    ----------
    b, eps, gamma, ebar, u : array_like
        The run's :math:`b_t`, :math:`\varepsilon_t`, :math:`\gamma_t`, :math:`\bar e_t` and :math:`u_t`.

    Returns
    -------
    tuple of numpy.ndarray
    """
    with np.errstate(all="ignore"):
        deps = np.diff(eps, axis=-1, prepend=np.nan)
        c = deps / gamma * np.sign(ebar) * _previous(u)
        rel = 16 * 2.0 ** -52 * (np.abs(eps) + np.abs(_previous(eps))) / np.abs(deps)
    return c, rel


def nearest_gain_breach(law, rho: float, b, eps, gamma, ebar, u) -> np.ndarray:
    r"""The ``gain-nearest`` :math:`q_t`, :math:`t = 0, \dots, T`: the largest breach of the policy's decision,
    or minus the nominal ratio's distance to :math:`\rho` where none (module docstring); NaN at :math:`t = 0`
    and where a value is missing.

    Parameters
    ----------
    law : symadapt.AdaptiveLaw
        Its gain policy declares ``selection_ratio``.
    rho : float
        The policy's declared guarantee.
    b, eps, gamma, ebar, u : array_like
        The run's :math:`b_t`, :math:`\varepsilon_t`, :math:`\gamma_t`, :math:`\bar e_t` and :math:`u_t` (time on the
        last axis).

    Returns
    -------
    numpy.ndarray
    """
    b = np.asarray(b, dtype=float)
    with np.errstate(all="ignore"):
        b_prev = _previous(b)
        pol = law.gain
        gn, gmin, gmax = float(pol.nominal), float(pol.gamma_min), float(pol.gamma_max)
        r = float(pol.selection_ratio)
        c, rel = gain_increments(b, eps, gamma, ebar, u)
        a = np.abs(b_prev)

        def ratio(g):
            return np.abs(b_prev + g * c) / a

        acted = np.where((b == b_prev) & (np.abs(gamma * c) > VISIBLE * a), np.abs(gamma * c) / a, -np.inf)
        is_nominal = gamma == gn
        need = np.where(is_nominal, rho, r)
        inadmissible = need - ratio(gamma)
        gamma0 = -b_prev / np.where(c == 0, np.nan, c)
        best = np.where(ratio(gn) >= r, 0.0, np.inf)  # distance of the nearest admissible gain to nominal
        for cand in (gamma0 * (1 - r), gamma0 * (1 + r), np.full_like(c, gmin), np.full_like(c, gmax)):
            cand = np.clip(cand, gmin, gmax)
            ok = (ratio(cand) >= r) & np.isfinite(cand)
            best = np.where(ok, np.fmin(best, np.abs(cand - gn)), best)
        nearer = np.abs(gamma - gn) - best
        tol = GAIN_TOL + rel * np.fmax(1.0, np.abs(gamma0))
        breach = np.fmax(np.fmax(inadmissible, nearer) - tol, acted)
        closeness = -np.abs(ratio(gn) - rho)
        q = np.where(breach > 0, breach, np.fmin(closeness, 0.0))
        q = np.where(np.isfinite(c) & (a > 0), q, np.nan)
    return q


def _finite_max(q: np.ndarray) -> float:
    finite = q[np.isfinite(q)]
    return float(np.max(finite)) if finite.size else -np.inf


@dataclass(frozen=True)
class _MinRatio(Objective):
    r"""min-ratio: :math:`q_t = -|b_t| / |b_{t-1}|`; the claim (12) :math:`|b_t| \ge \rho |b_{t-1}|`, allowance
    ``RATIO_RTOL`` :math:`\rho`."""

    def per_step(self, setup, run):
        b = np.asarray(run.b, dtype=float)
        with np.errstate(all="ignore"):
            return -np.abs(b) / np.abs(_previous(b))

    def margin(self, setup, run, q, worst):
        finite = q[np.isfinite(q)]
        return setup.rho * (1 - RATIO_RTOL) + float(np.max(finite)) if finite.size else -np.inf

    def surrogates(self, setup, loop, t, start):
        k = setup.true.shape[0]  # p = [theta, b, D, eps]: b at k - 3
        b, bp = loop.estimates[t][:k][k - 3], loop.estimates[t - 1][:k][k - 3]
        return [-(b / bp) ** 2]  # -(b_t / b_{t-1})^2


@dataclass(frozen=True)
class _GainNearest(Objective):
    r"""gain-nearest: :math:`q_t` = :func:`nearest_gain_breach`; broken where a breach exceeds its allowance.
    IPOPT aims the nominal gain's squared ratio at :math:`(\rho \cdot` ``BOUNDARY`` :math:`)^2`, one run per
    factor."""

    def per_step(self, setup, run):
        return nearest_gain_breach(setup.law, setup.rho, run.b, run.eps, run.gamma, run.ebar, run.u)

    def margin(self, setup, run, q, worst):
        return _finite_max(q)

    def surrogates(self, setup, loop, t, start):
        import casadi as cs

        k = setup.true.shape[0]
        d = k - 3  # p = [theta, b, D, eps]: b at d, eps at d + 2
        est, est_prev = loop.estimates[t][:k], loop.estimates[t - 1][:k]
        bp = est_prev[d]
        c = (est[d + 2] - est_prev[d + 2]) / loop.gamma[t - 1] * cs.sign(loop.ebar[t - 1]) * loop.u[t - 1]
        r_nom = 1 + float(setup.law.gain.nominal) * c / bp
        return [-(r_nom ** 2 - (setup.rho * k) ** 2) ** 2 for k in BOUNDARY]

    def check_law(self, law):
        r"""Needs an :class:`~symadapt.AdaptiveLaw` (its :math:`\varepsilon` entry of :math:`w_t` is 1, which
        :math:`c_t`'s recovery uses) whose policy declares a selection ratio."""
        pol = getattr(law, "gain", None)
        if not isinstance(law, sa.AdaptiveLaw) or not isinstance(pol, sa.GainPolicy) or pol.selection_ratio is None:
            raise sa.ValidationError("objective", "gain-nearest needs an AdaptiveLaw whose gain policy declares "
                                     "selection_ratio", f"{type(law).__name__} with gain {pol!r}")


#: the built-in objectives, in the order of the command line's choices
BUILT_IN = (
    _VIncrease("v-increase", "(27)/(28): V_t <= V_{t-1} for every t", ("lyapunov-28", "traj-28", "worst-28")),
    _MinB("min-b", "(12) with (25): |b_t| >= rho |b_{t-1}| and b_t != 0 for every t", ("gain-12", "gain-uniform"),
          minimize=True, broken_without_steps=True),
    _TailError("tail-error", "(31) per step at t = T: |e_T| - eps_T - D_T g_T <= f0_T",
               ("ultimate-step", "ultimate-31"), final_step=True),
    _EstimateNorm("estimate-norm", "(27): ||p_t - p*|| <= ||p_0 - p*||, so ||p_t|| <= ||p*|| + sqrt(V_0)",
                  ("lyapunov-28", "lemma-a")),
    _MinRatio("min-ratio", "(12) with (25): |b_t| / |b_{t-1}| >= rho for every t", ("gain-12", "gain-uniform"),
              minimize=True),
    _GainNearest("gain-nearest", "(25), (12): gamma_t is the admissible gain nearest to nominal (ratio >= r), "
                 "and b_t is b_{t-1} + gamma_t c_t", ("gain-nearest", "gain-12")),
)
#: the names of the built-in objectives (``symadapt falsify --objective``)
OBJECTIVES = tuple(o.name for o in BUILT_IN)


def as_objective(objective) -> Objective:
    """The objective named ``objective`` (one of :data:`OBJECTIVES`), or ``objective`` itself when
    it is an :class:`Objective`.

    Parameters
    ----------
    objective : str or Objective

    Returns
    -------
    Objective

    Raises
    ------
    symadapt.ValidationError
        An unknown name, or a value that is neither a name nor an Objective.
    """
    if isinstance(objective, Objective):
        return objective
    for o in BUILT_IN:
        if isinstance(objective, str) and objective == o.name:
            return o
    raise sa.ValidationError("objective", f"one of {', '.join(OBJECTIVES)} or a proofs_checks.objectives.Objective",
                             objective)
