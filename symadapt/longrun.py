r"""Very long runs (:math:`10^5` to :math:`10^6` steps) through the compiled batch path, keeping only envelopes.

:func:`simulate_long` cuts the horizon into segments, simulates each with
:func:`symadapt.simulate_batch` and continues the next segment from the last estimate and
past outputs. The control :math:`u_t` at a segment start is recomputed by the closed loop's init
Function from the same estimate, outputs and :math:`y^*_t`, i.e. the same expression (11) the step
uses, so the segmented run equals the unsegmented one bit for bit
(tests/test_campaign_drift.py). Per block of ``every`` steps it keeps the max of
:math:`\|[\theta_t, b_t]\|` and of :math:`|e_t|`, the min of :math:`|b_t|`, and the final state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate as val
from .errors import ParameterTypeError
from .signals import Scenario


@dataclass(frozen=True, eq=False)
class LongRunResult:
    r"""Block envelopes of one long run: block b covers t in (b * every, (b + 1) * every].

    The last block ends at T. A block that is not full (T not a multiple of ``every``),
    the block of a divergence and every block after it hold NaN envelopes (the padding
    and the NaN entries propagate through the max/min).

    Attributes
    ----------
    every : int
        Steps per block.
    t_end : numpy.ndarray
        Last step of each block, min((b + 1) every, T).
    max_param_norm : numpy.ndarray
        :math:`\max \|[\theta_t, b_t]\|_2` (13) in each block.
    max_abs_e : numpy.ndarray
        :math:`\max |e_t| = |y^*_t - y_t|` (8) in each block.
    min_abs_b : numpy.ndarray
        :math:`\min |b_t|` in each block (how near the singularity (12) the run came).
    final_estimate : numpy.ndarray
        The law's state at T; after a divergence, the state the diverging segment started
        from.
    diverged_at : int or None
        The step at which the run stopped (:func:`symadapt.simulate`'s rule), or None.
    """

    every: int
    t_end: np.ndarray
    """Last step of each block."""
    max_param_norm: np.ndarray
    r""":math:`\max \|[\theta_t, b_t]\|` in the block."""
    max_abs_e: np.ndarray
    min_abs_b: np.ndarray
    final_estimate: np.ndarray
    diverged_at: int | None

    def running_max_norm(self) -> np.ndarray:
        r""":math:`\max_{s \le t} \|[\theta_s, b_s]\|` at the end of each block (from t = 1; NaN from the first NaN
        block on).

        Returns
        -------
        numpy.ndarray
            The running maximum of :attr:`max_param_norm`.
        """
        return np.maximum.accumulate(self.max_param_norm)


def simulate_long(
    plant, law, scenario: Scenario, initial, *, segment: int = 100_000, every: int = 1000, x0=None
) -> LongRunResult:
    r"""Simulate one run of ``scenario.T`` steps in segments of ``segment`` steps (memory
    O(segment)), keeping per-block envelopes (see :class:`LongRunResult`).

    Each segment runs through :func:`symadapt.simulate_batch` (one thread, default
    backend, so a :class:`~symadapt.errors.CompilerWarning` may be issued) and the next
    starts from its last state and past outputs. The scenario's bounds are not used (no V).

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law.
    scenario : Scenario
        The signals of the whole run.
    initial : array_like
        The initial estimate (as for :func:`symadapt.simulate`).
    segment : int
        Steps per segment, a multiple of ``every``.
    every : int
        Steps per envelope block.
    x0 : array_like, optional
        Initial past outputs :math:`[y_0, \dots, y_{1-N}]` (default zeros).

    Returns
    -------
    LongRunResult
        The envelopes, the final state and the divergence step.

    Raises
    ------
    ParameterTypeError
        ``scenario`` is not a Scenario, ``segment`` or ``every`` not an integer, or bad
        ``initial`` / ``x0`` / plant / law as in :func:`symadapt.simulate`.
    ValidationError
        ``segment`` or ``every`` < 1, ``segment`` not a multiple of ``every``, or an
        inadmissible ``initial``.
    ShapeError, NonFiniteError
        ``initial`` or ``x0`` of the wrong length or not finite.

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.longrun import simulate_long
    >>> ex = sa.paper_example(steps=200)
    >>> res = simulate_long(ex.plant, ex.law, ex.scenario, ex.initial, segment=100, every=50)
    >>> res.t_end.tolist(), res.diverged_at, res.final_estimate.shape
    ([50, 100, 150, 200], None, (4,))
    """
    from .simulation import simulate_batch

    if not isinstance(scenario, Scenario):
        raise ParameterTypeError("scenario", "a symadapt.Scenario", scenario)
    segment = val.positive_int("segment", segment)
    every = val.positive_int("every", every)
    if segment % every:
        from .errors import ValidationError

        raise ValidationError("segment", f"a multiple of every = {every}", segment)
    est = law.check_initial(initial)
    d, N, T = plant.d, plant.N, scenario.T
    x = np.zeros(N) if x0 is None else val.finite_array("x0", x0, shape=(N,))
    nb = -(-T // every)
    maxn = np.full(nb, np.nan)
    maxe = np.full(nb, np.nan)
    minb = np.full(nb, np.nan)
    diverged = None
    s0 = 0
    while s0 < T:
        s1 = min(T, s0 + segment)
        sub = Scenario(
            ystar=scenario.ystar[s0 : s1 + 1],
            v=scenario.v[s0 : s1 + 1],
            Delta=scenario.Delta[s0 : s1 + 1],
            g=scenario.g[s0 : s1 + 1],
            name=scenario.name,
        )
        res = simulate_batch(plant, law, sub, est, x0=x, threads=1)
        E = res.estimate[0, 1:]
        n = np.linalg.norm(E[:, : d + 1], axis=1)
        e = np.abs(res.e[0, 1:])
        b = np.abs(E[:, d])
        k = (s1 - s0) // every if (s1 - s0) % every == 0 else -(-(s1 - s0) // every)
        pad = k * every - (s1 - s0)
        blocks = slice(s0 // every, s0 // every + k)
        with np.errstate(invalid="ignore"):
            # a partial last block is padded with NaN and reduced over its own steps only
            maxn[blocks] = np.nanmax(np.pad(n, (0, pad), constant_values=np.nan).reshape(k, every), axis=1)
            maxe[blocks] = np.nanmax(np.pad(e, (0, pad), constant_values=np.nan).reshape(k, every), axis=1)
            minb[blocks] = np.nanmin(np.pad(b, (0, pad), constant_values=np.nan).reshape(k, every), axis=1)
        if res.diverged_at[0] >= 0:
            diverged = s0 + int(res.diverged_at[0])
            break
        est = res.estimate[0, -1].copy()
        ys = res.y[0]
        hist = np.concatenate([x[::-1], ys[1:]])  # oldest ... newest
        x = hist[::-1][:N].copy()
        s0 = s1
    t_end = np.minimum(np.arange(1, nb + 1) * every, T)
    return LongRunResult(
        every=every,
        t_end=t_end,
        max_param_norm=maxn,
        max_abs_e=maxe,
        min_abs_b=minb,
        final_estimate=est,
        diverged_at=diverged,
    )
