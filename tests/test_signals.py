"""PRBS (LFSR periods), delta_t, g_t, set-points and Scenario."""

from __future__ import annotations

import numpy as np
import pytest

import symadapt as sa
from symadapt import signals


@pytest.mark.parametrize("nbits", range(2, 17))
def test_lfsr_is_maximal_length(nbits):
    assert signals.lfsr_period(nbits) == 2 ** nbits - 1
    # every nonzero state is visited exactly once per period
    bits = signals.lfsr_bits(nbits, 2 ** nbits - 1)
    assert bits.sum() == 2 ** (nbits - 1)  # a maximal sequence has 2^(n-1) ones


@pytest.mark.slow
@pytest.mark.parametrize("nbits", range(17, 21))
def test_lfsr_is_maximal_length_long(nbits):
    assert signals.lfsr_period(nbits) == 2 ** nbits - 1


def test_prbs_values_period_and_seed():
    a = signals.prbs(3000, nbits=10, amplitude=0.5, seed=3)
    assert set(np.unique(a)) == {-0.5, 0.5}
    np.testing.assert_array_equal(a[:1023], a[1023:2046])  # period 2^10 - 1
    assert not np.array_equal(a[:1022], a[1:1023])
    np.testing.assert_array_equal(a, signals.prbs(3000, nbits=10, amplitude=0.5, seed=3))
    assert not np.array_equal(a, signals.prbs(3000, nbits=10, amplitude=0.5, seed=4))


def test_uniform_sine_piecewise():
    d = signals.uniform(1000, low=0.0, high=1.0, seed=1)
    assert d.min() >= 0 and d.max() <= 1 and 0.4 < d.mean() < 0.6
    g = signals.sine_bound(50, G=2.0, omega=0.6)
    np.testing.assert_allclose(g, np.abs(2.0 * np.sin(0.6 * np.arange(50))))
    ys = signals.piecewise(101, [(0, 1.0), (41, 5.0)])
    assert ys[40] == 1.0 and ys[41] == 5.0 and ys.size == 101


def test_scenario_checks_bounds():
    sc = sa.paper_scenario(seed=2)
    assert sc.T == 100 and sc.bounds_known and sc.bounds_hold()
    bad = sa.Scenario(ystar=sc.ystar, v=sc.v * 3, Delta=sc.Delta, g=sc.g, eps_bound=0.5, D_bound=1.0)
    assert not bad.bounds_hold()
    with pytest.raises(ValueError):
        sc.v[0] = 1.0  # scenario arrays are read-only
