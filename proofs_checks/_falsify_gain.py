"""The falsifier's objectives about the gain policy (25), (12) (internal to :mod:`proofs_checks.falsifier`).

Both read a run's b_t, eps_t, gamma_t, ebar_t and u_t only. The b-increment per unit gain of
step t is recovered from the eps component of the update, whose direction entry is 1 in
(17), (20) and (24): eps_t - eps_{t-1} = gamma_t f0 / N_t, so

    c_t = (eps_t - eps_{t-1}) / gamma_t * sign(ebar_t) u_{t-1},   b_t(gamma) = b_{t-1} + gamma c_t.

``min-ratio``: q_t = -|b_t| / |b_{t-1}|; the claim (12) is |b_t| >= rho |b_{t-1}| (rho the
policy's declared guarantee).

``gain-nearest``: the policy's decision at step t against the statement of ``gain-nearest``
and ``gain-12`` (no copy of any policy: the definitions, evaluated on the run):

- the stored b_t is b_{t-1} + gamma_t c_t (the law's guard did not act: b_t = b_{t-1} while
  gamma_t c_t is visible, |gamma_t c_t| > 2^-40 |b_{t-1}|, breaks it);
- gamma_t is admissible: |b_t(gamma_t)| >= r |b_{t-1}|, r the declared selection ratio
  (``GainPolicy.selection_ratio``; rho for the nominal gain, which the policy keeps when it
  passes its test);
- no gain in [gamma_min, gamma_max] admissible for r is nearer to the nominal one (the
  candidates: the nominal gain, the edges gamma0 (1 -+ r) of the forbidden interval,
  gamma0 = -b_{t-1} / c_t, clipped to the range, and the range's ends).

Its q_t is the largest breach (relative to |b_{t-1}|, or in gain units), or, where none, minus
the distance of the nominal gain's ratio |b_t(nominal)| / |b_{t-1}| to rho: the runs and steps
nearest the policy's decision boundary rank first, and the search aims at that boundary from
both sides (:data:`BOUNDARY`), where a wrong test or a wrong edge shows.
"""

from __future__ import annotations

import numpy as np

import symadapt as sa

OBJECTIVES = ("min-ratio", "gain-nearest")
CLAIMS = {
    "min-ratio": "(12) with (25): |b_t| / |b_{t-1}| >= rho for every t",
    "gain-nearest": "(25), (12): gamma_t is the admissible gain nearest to nominal (ratio >= r), and b_t is "
                    "b_{t-1} + gamma_t c_t",
}
# GAIN_TOL: allowance of the admissibility and nearness comparisons (gain units and ratios of
# O(1)), above the rounding of b_{t-1} + gamma c_t (a few 1e-16); the rounding of c_t's
# recovery from eps_t - eps_{t-1} is added per step (its relative error, 2^-52 (|eps_t| +
# |eps_{t-1}|) / |eps_t - eps_{t-1}|, times 16).
GAIN_TOL = 1e-9
# VISIBLE: |gamma c_t| above this fraction of |b_{t-1}| moves b_t in double (b_t = b_{t-1} is then the guard acting)
VISIBLE = 2.0 ** -40
#: the nominal gain's ratio aimed at by the NLP, as factors of rho: just above and just below the threshold
BOUNDARY = (1 + 1e-9, 1 - 1e-9)


def check_law(objective: str, law) -> None:
    """``gain-nearest`` needs an :class:`~symadapt.AdaptiveLaw` (its eps entry of w_t is 1, which c_t's
    recovery uses) whose policy declares a selection ratio; a ValidationError naming ``objective`` otherwise."""
    if objective != "gain-nearest":
        return
    pol = getattr(law, "gain", None)
    if not isinstance(law, sa.AdaptiveLaw) or not isinstance(pol, sa.GainPolicy) or pol.selection_ratio is None:
        raise sa.ValidationError("objective", "gain-nearest needs an AdaptiveLaw whose gain policy declares "
                                 "selection_ratio", f"{type(law).__name__} with gain {pol!r}")


def increments(b, eps, gamma, ebar, u):
    """(c_t, its relative rounding) for t = 0..T (NaN at t = 0), time on the last axis."""
    with np.errstate(all="ignore"):
        deps = np.diff(eps, axis=-1, prepend=np.nan)
        u_prev = np.concatenate([np.full(np.shape(u)[:-1] + (1,), np.nan), np.asarray(u)[..., :-1]], axis=-1)
        c = deps / gamma * np.sign(ebar) * u_prev
        eps_prev = np.concatenate([np.full(np.shape(eps)[:-1] + (1,), np.nan), np.asarray(eps)[..., :-1]], axis=-1)
        rel = 16 * 2.0 ** -52 * (np.abs(eps) + np.abs(eps_prev)) / np.abs(deps)
    return c, rel


def per_step(objective: str, law, rho: float, b, eps, gamma, ebar, u) -> np.ndarray:
    """q_t to maximize (module doc), t = 0..T, NaN at t = 0 and where a value is missing."""
    b = np.asarray(b, dtype=float)
    with np.errstate(all="ignore"):
        b_prev = np.concatenate([np.full(b.shape[:-1] + (1,), np.nan), b[..., :-1]], axis=-1)
        if objective == "min-ratio":
            return -np.abs(b) / np.abs(b_prev)
        pol = law.gain
        gn, gmin, gmax = float(pol.nominal), float(pol.gamma_min), float(pol.gamma_max)
        r = float(pol.selection_ratio)
        c, rel = increments(b, eps, gamma, ebar, u)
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


def margin(objective: str, rho: float, q: np.ndarray, RATIO_RTOL: float) -> float:
    """How far the run is from breaking the claim (positive: broken), from its q_t."""
    finite = q[np.isfinite(q)]
    if objective == "min-ratio":
        return rho * (1 - RATIO_RTOL) + float(np.max(finite)) if finite.size else -np.inf
    return float(np.max(finite)) if finite.size else -np.inf


def surrogates(objective: str, law, rho: float, est, est_prev, gamma, ebar, u_prev, d: int) -> list:
    """The smooth objectives at step t (to maximize): min-ratio: -(b_t/b_{t-1})^2; gain-nearest: the
    nominal gain's squared ratio at rho^2 BOUNDARY^2, one per factor."""
    b, bp = est[d], est_prev[d]
    if objective == "min-ratio":
        return [-(b / bp) ** 2]
    import casadi as cs

    pol = law.gain
    c = (est[d + 2] - est_prev[d + 2]) / gamma * cs.sign(ebar) * u_prev
    r_nom = 1 + float(pol.nominal) * c / bp
    return [-(r_nom ** 2 - (rho * k) ** 2) ** 2 for k in BOUNDARY]
