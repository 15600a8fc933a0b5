"""Parameter drift: without a dead zone the estimate drifts under a bounded disturbance that
is not persistently exciting; the paper's law stays bounded (1e6 steps, compiled path)."""

from __future__ import annotations

import numpy as np
import pytest

import symadapt as sa
from symadapt.baselines.laws import RLS, FixedDeadZone, NormalizedGradient
from symadapt.campaign.signals import prbs_period
from symadapt.longrun import simulate_long

T_LONG = 1_000_000
INIT = [1.5, 0.5, 0.0, 0.0]


def _regulation(T, amplitude=0.5, start=17):
    """y* = 0 (a constant set point: the regressor is not persistently exciting), v_t the
    Section 5 10-bit PRBS of amplitude 0.5 (bounded by eps = 0.5), Delta = 0."""
    v = amplitude * np.take(prbs_period(10), np.arange(start, start + T + 1), mode="wrap")
    z = np.zeros(T + 1)
    return sa.Scenario(ystar=z, v=v, Delta=z, g=z, eps_bound=amplitude, D_bound=0.0)


def _plant():
    return sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())


def test_segmented_long_run_equals_one_batch_run():
    plant, sc = _plant(), _regulation(12_000)
    for law in (sa.AdaptiveLaw(1), NormalizedGradient(1), RLS(1)):
        full = sa.simulate_batch(plant, law, sc, INIT, threads=1)
        long = simulate_long(plant, law, sc, INIT, segment=3000, every=1000)
        blocks = np.linalg.norm(full.estimate[0, 1:, :2], axis=1).reshape(-1, 1000).max(axis=1)
        np.testing.assert_array_equal(long.max_param_norm, blocks)
        np.testing.assert_array_equal(long.final_estimate, full.estimate[0, -1])


@pytest.mark.slow
@pytest.mark.parametrize("start", [0, 17, 900])  # PRBS start states: the effect is not seed-specific
def test_gradient_drifts_while_paper_law_stays_bounded(start):
    plant, sc = _plant(), _regulation(T_LONG, start=start)
    assert sc.bounds_hold()  # the disturbance is bounded by eps = 0.5
    grad = simulate_long(plant, NormalizedGradient(1), sc, INIT, segment=100_000, every=1000)
    paper = simulate_long(plant, sa.AdaptiveLaw(1), sc, INIT, segment=100_000, every=1000)
    assert grad.diverged_at is None and paper.diverged_at is None
    g, p = grad.running_max_norm(), paper.running_max_norm()
    at = {t: i for i, t in enumerate(grad.t_end)}
    decades = [g[at[t]] for t in (10_000, 100_000, 1_000_000)]
    # drift: the gradient estimate keeps growing, by > 2x in each of the last two decades
    # (a random-walk drift grows like sqrt(t): ~3.2x per decade)
    assert decades[1] > 2 * decades[0] and decades[2] > 2 * decades[1], decades
    # and it still grows in the last tenth of the run
    assert grad.max_param_norm[-100:].max() > g[at[900_000]]
    # the paper's law: no growth at all after the first 1000 steps (dead zone frozen) ...
    assert p[-1] == p[0]
    # ... and inside the Lyapunov bound of (28): ||p_t|| <= ||p*|| + sqrt(V_0), p* the true
    # extended vector [theta, b, D, eps] = [-0.5, 4, 0, 0.5]; the gradient leaves it 3x over
    true = plant.true_extended(0.5, 0.0)
    bound = np.linalg.norm(true) + np.linalg.norm(true - np.array(INIT))
    assert p[-1] <= bound and decades[2] > 3 * bound


@pytest.mark.slow
def test_fixed_dead_zone_with_true_bounds_also_stays_bounded():
    plant, sc = _plant(), _regulation(200_000)
    dz = simulate_long(
        plant, FixedDeadZone(1, eps_bound=0.5, D_bound=0.0), sc, INIT, segment=100_000, every=1000
    )
    n = dz.running_max_norm()
    assert n[-1] == n[9]  # no growth after t = 1e4
