"""paper_example(): the Section 5 setup exactly as docs/conventions.md states it."""

from __future__ import annotations

import numpy as np

import symadapt as sa


def test_section5_setup():
    ex = sa.paper_example(seed=5)
    plant, law, initial, scenario = ex  # unpacks in this order
    assert plant.theta.tolist() == [-0.5] and plant.b == 4.0
    assert plant.N == 1 and plant.d == 1
    for y in (-3.0, 0.0, 0.7, 10.0):
        assert plant.basis([y])[0] == np.float64(y ** 3 / (1 + y ** 2))
    assert initial.tolist() == [1.5, 0.5, 0.0, 0.0]
    assert law.variant is sa.Variant.CORRECTED
    assert scenario.T == 100
    t = np.arange(101)
    np.testing.assert_array_equal(scenario.ystar, np.where(t <= 40, 1.0, 5.0))
    np.testing.assert_allclose(scenario.g, np.abs(1.0 * np.sin(0.6 * t)))
    assert set(np.unique(scenario.v)) <= {-0.5, 0.5}
    delta = np.divide(scenario.Delta, scenario.g, out=np.zeros(101), where=scenario.g > 0)
    assert delta.min() >= 0 and delta.max() <= 1.0
    assert scenario.eps_bound == 0.5 and scenario.D_bound == 1.0


def test_prbs_is_10_bit():
    v = sa.paper_scenario(seed=1, steps=2100).v
    np.testing.assert_array_equal(v[:1023], v[1023:2046])


def test_seed_changes_signals_not_setup():
    a, b = sa.paper_scenario(seed=0), sa.paper_scenario(seed=1)
    assert not np.array_equal(a.v, b.v) and not np.array_equal(a.Delta, b.Delta)
    np.testing.assert_array_equal(a.ystar, b.ystar)
    np.testing.assert_array_equal(a.v, sa.paper_scenario(seed=0).v)


def test_section5_outcome_corrected_law():
    """What the paper reports as 'satisfactory': bounded, (27) monotone V, error near (31)."""
    for seed in range(5):
        ex = sa.paper_example(seed=seed)
        r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
        assert r.diverged_at is None
        assert np.all(np.diff(r.V) <= 1e-12 * r.V[0])  # (27)-(28)
        assert np.all(np.diff(r.D) >= 0) and np.all(np.diff(r.eps) >= 0)  # Lemma a)
        assert np.min(np.abs(r.b)) > 0  # (12)
        tail = slice(81, 101)
        assert np.all(np.abs(r.e[tail]) <= r.eps[-1] + r.D[-1] * r.g[tail] + 1e-9)  # (31), finite tail
