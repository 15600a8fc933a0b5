"""Seeded scenario signals of a campaign: common random numbers for every law.

Run r of scenario s uses the seed SeedSequence([seed, s, r]) (the PRBS start state and
delta_t), whatever the plant, law, executor, worker count or chunking, so every law sees
the same signals and results do not depend on how the runs are split.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .spec import ScenarioSpec


@lru_cache(maxsize=64)
def prbs_period(nbits: int) -> np.ndarray:
    """One period of the +-1 PRBS of an ``nbits`` LFSR (cached, read-only).

    Parameters
    ----------
    nbits : int
        The LFSR length (a key of :data:`symadapt.signals.LFSR_TAPS`).

    Returns
    -------
    numpy.ndarray
        The 2^nbits - 1 values +-1, from the LFSR state 1.

    Raises
    ------
    ValidationError
        ``nbits`` has no tap table.
    """
    from ..signals import lfsr_bits, lfsr_period

    n = lfsr_period(nbits)
    period = 2.0 * lfsr_bits(nbits, n).astype(float) - 1.0
    period.setflags(write=False)
    return period


@lru_cache(maxsize=256)
def _deterministic_signals(spec: ScenarioSpec, n: int):
    """g_t = |G sin(omega t)| and the set-point schedule: the same for every run."""
    from ..signals import piecewise

    g = np.abs(spec.G * np.sin(spec.omega * np.arange(n)))
    ystar = piecewise(n, [p for p in spec.setpoints if p[0] < n])
    g.setflags(write=False)
    ystar.setflags(write=False)
    return g, ystar


def _random_signals(spec: ScenarioSpec, n: int, seed: int, scenario_index: int, run: int):
    """v_t and delta_t of one run, seeded by SeedSequence([seed, scenario_index, run])."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, scenario_index, run]))
    period = prbs_period(spec.prbs_bits)
    start = int(rng.integers(period.shape[0]))
    v = spec.amplitude * np.take(period, np.arange(start, start + n), mode="wrap")
    delta = rng.uniform(0.0, spec.delta_max, n)
    return v, delta


def build_scenario(spec: ScenarioSpec, steps: int, seed: int, scenario_index: int, run: int):
    """The signals of one run of a scenario (Section 5 construction).

    v_t is a PRBS of +-amplitude (the LFSR sequence from a seeded start), delta_t uniform on
    [0, delta_max], g_t = |G sin(omega t)|, Delta_t = delta_t g_t.

    Parameters
    ----------
    spec : ScenarioSpec
        The scenario.
    steps : int
        The horizon (the signals have steps + 1 samples).
    seed : int
        The campaign's root seed.
    scenario_index : int
        The scenario's index in the campaign.
    run : int
        The run: the signals are seeded by SeedSequence([seed, scenario_index, run]).

    Returns
    -------
    symadapt.Scenario
        The signals, with the true bounds eps = amplitude, D = delta_max.
    """
    from ..signals import Scenario

    n = steps + 1
    v, delta = _random_signals(spec, n, seed, scenario_index, run)
    g, ystar = _deterministic_signals(spec, n)
    return Scenario(ystar=ystar, v=v, Delta=delta * g, g=g, eps_bound=spec.amplitude, D_bound=spec.delta_max,
                    name=f"{spec.name}-run{run}")


def build_scenarios(spec: ScenarioSpec, steps: int, seed: int, scenario_index: int, r0: int, r1: int):
    """Runs r0..r1-1 of a scenario as one batch.

    Parameters
    ----------
    spec, steps, seed, scenario_index
        As :func:`build_scenario`.
    r0, r1 : int
        The runs r0 <= r < r1.

    Returns
    -------
    symadapt.ScenarioBatch
        Row j equals ``build_scenario(spec, steps, seed, scenario_index, r0 + j)``.
    """
    from ..signals import ScenarioBatch

    n = steps + 1
    B = r1 - r0
    v = np.empty((B, n))
    delta = np.empty((B, n))
    for j in range(B):
        v[j], delta[j] = _random_signals(spec, n, seed, scenario_index, r0 + j)
    g, ystar = _deterministic_signals(spec, n)
    return ScenarioBatch(ystar=np.broadcast_to(ystar, (B, n)), v=v, Delta=delta * g, g=np.broadcast_to(g, (B, n)),
                         eps_bound=spec.amplitude, D_bound=spec.delta_max)
