"""Very long runs (1e5-1e6 steps) through the compiled batch path, keeping only envelopes.

:func:`simulate_long` cuts the horizon into segments, simulates each with
:func:`symadapt.simulate_batch` and continues the next segment from the last estimate and
past outputs. The control u_t at a segment start is recomputed by the closed loop's init
Function from the same estimate, outputs and y*_t, i.e. the same expression (11) the step
uses, so the segmented run equals the unsegmented one bit for bit
(tests/test_campaign_drift.py). Per block of ``every`` steps it keeps the max of
||[theta_t, b_t]|| and of |e_t|, the min of |b_t|, and the final state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate as val
from .errors import ParameterTypeError
from .signals import Scenario


@dataclass(frozen=True, eq=False)
class LongRunResult:
    """Block envelopes of one long run: block b covers t in (b * every, (b + 1) * every]."""

    every: int
    t_end: np.ndarray
    """Last step of each block."""
    max_param_norm: np.ndarray
    """max ||[theta_t, b_t]|| in the block."""
    max_abs_e: np.ndarray
    min_abs_b: np.ndarray
    final_estimate: np.ndarray
    diverged_at: int | None

    def running_max_norm(self) -> np.ndarray:
        """max_{s <= t} ||[theta_s, b_s]|| at the end of each block."""
        return np.maximum.accumulate(self.max_param_norm)


def simulate_long(
    plant, law, scenario: Scenario, initial, *, segment: int = 100_000, every: int = 1000, x0=None
) -> LongRunResult:
    """Simulate one run of ``scenario.T`` steps in segments of ``segment`` steps (memory
    O(segment)), keeping per-block envelopes (see :class:`LongRunResult`)."""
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
            maxn[blocks] = np.max(np.pad(n, (0, pad), constant_values=np.nan).reshape(k, every), axis=1)
            maxe[blocks] = np.max(np.pad(e, (0, pad), constant_values=np.nan).reshape(k, every), axis=1)
            minb[blocks] = np.min(np.pad(b, (0, pad), constant_values=np.nan).reshape(k, every), axis=1)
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
