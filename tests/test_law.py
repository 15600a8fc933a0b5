"""One-step tests of (16), (15), (21), (17), (22)-(24), (11) and the variants."""

from __future__ import annotations

import casadi as cs
import numpy as np
import pytest

import symadapt as sa
from symadapt.controller import control_expression
from tests.reference import reference_step

FIXED = sa.FixedGain(1.0)


def law1(variant=sa.Variant.CORRECTED, gain=FIXED):
    return sa.AdaptiveLaw(1, variant=variant, gain=gain)


def test_identification_error_16_and_dead_zone_size_21():
    # theta=0.5, b=2, D=0.3, eps=0.1; chi = [phi, u] = [1.0, 0.5]; g = 2; y = 3
    st = law1().step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)
    assert st.ebar == pytest.approx(3.0 - 0.5 * 1.0 - 2.0 * 0.5)  # (16): 1.5
    assert st.D0 == pytest.approx(0.1 + 0.3 * 2.0)  # (21): 0.7


def test_dead_zone_15_corrected_and_printed():
    args = ([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)  # |ebar| = 1.5, D0 = 0.7
    assert law1().step(*args).f0 == pytest.approx(0.8)  # |e| - D0
    assert law1(sa.Variant.PRINTED_DEAD_ZONE).step(*args).f0 == pytest.approx(-0.8)  # D0 - |e|
    # inside the dead zone: f0 = 0, no update
    inside = law1().step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 1.5 + 0.6)  # |ebar| = 0.6 < 0.7
    assert inside.f0 == 0.0 and not inside.active and inside.in_dead_zone
    np.testing.assert_array_equal(inside.estimate, [0.5, 2.0, 0.3, 0.1])


def test_update_22_to_24_by_hand():
    # ebar = 1.5 > 0, f0 = 0.8, ||w||^2 = 1 + 1 + 0.25 + 4 = 6.25, gamma = 1
    st = law1().step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)
    k = 0.8 / 6.25
    np.testing.assert_allclose(st.estimate, [0.5 + k * 1.0, 2.0 + k * 0.5, 0.3 + k * 2.0, 0.1 + k], rtol=1e-15)
    assert st.norm2 == pytest.approx(6.25)
    # printed normalization 1 + ||chi||^2 + g = 4.25
    pn = law1(sa.Variant.PRINTED_NORMALIZATION).step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)
    assert pn.norm2 == pytest.approx(4.25)
    np.testing.assert_allclose(pn.estimate[3], 0.1 + 0.8 / 4.25)


def test_regressor_17_sign_of_ebar():
    # ebar < 0: theta0 moves along -chi, D and eps still grow (w ends with g, 1)
    st = law1().step([0.5, 2.0, 0.0, 0.0], [1.0, 0.5], 1.0, -2.0)  # ebar = -3.5
    k = 3.5 / (1 + 1 + 0.25 + 1)
    np.testing.assert_allclose(st.estimate, [0.5 - k, 2.0 - 0.5 * k, k, k], rtol=1e-15)


def test_control_11():
    law = law1()
    est = cs.SX.sym("e", 4)
    phi = cs.SX.sym("phi")
    ystar = cs.SX.sym("ys")
    f = cs.Function("u", [est, phi, ystar], [control_expression(law, phi, est, ystar)])
    assert float(f([0.5, 2.0, 0.0, 0.0], 1.5, 3.0)) == pytest.approx((3.0 - 0.5 * 1.5) / 2.0)


@pytest.mark.parametrize("d", [1, 2, 4])
def test_against_independent_reference(d):
    rng = np.random.default_rng(10 + d)
    law = sa.AdaptiveLaw(d, gain=sa.FixedGain(0.7))
    for _ in range(300):
        est = np.concatenate([rng.normal(size=d + 1) * 3, rng.uniform(0, 2, 2)])
        chi = rng.normal(size=d + 1) * rng.choice([0.01, 1, 100])
        g = rng.uniform(0, 3)
        y = rng.normal() * 5
        ref = reference_step(list(est), list(chi), g, y, 0.7)
        st = law.step(est, chi, g, y)
        np.testing.assert_allclose(st.estimate, ref["estimate"], rtol=1e-13, atol=1e-13)
        assert st.f0 == pytest.approx(ref["f0"], rel=1e-13, abs=1e-14)


def test_every_variant_runs_and_differs():
    ex = sa.paper_example(seed=0, steps=30)
    finals = {}
    for variant in sa.Variant:
        law = sa.AdaptiveLaw(1, variant=variant)
        r = sa.simulate(ex.plant, law, ex.scenario, ex.initial)
        assert r.t.size > 1
        finals[variant] = r.estimate[-1]
    values = list(finals.values())
    assert all(not np.array_equal(values[0], v) for v in values[1:])


def test_casadi_function_named_io():
    f = law1().casadi_function()
    assert f.name_in() == ["estimate", "chi", "g", "y"]
    assert f.name_out()[:4] == ["estimate_next", "gamma", "ebar", "f0"]


def test_singularity_policy_keeps_nominal_when_safe_and_moves_otherwise():
    gain = sa.SingularityAvoidingGain(nominal=1.0, gamma_min=0.1, gamma_max=1.9, rho=0.5)
    law = sa.AdaptiveLaw(1, gain=gain)
    est = [0.0, 1.0, 0.0, 0.0]
    # chi = [0, u=1], ebar = y - b u; choose y so that gamma = 1 would put b_t exactly on 0:
    # c = f0/||w||^2 * sign(ebar) * u = -1 needs ebar = -2 (f0 = 2, ||w||^2 = 2)
    st = law.step(est, [0.0, 1.0], 0.0, -1.0)
    assert st.gamma != 1.0
    assert gain.gamma_min <= st.gamma <= gain.gamma_max
    assert abs(st.estimate[1]) >= 0.5 * 1.0
    with_fixed = sa.AdaptiveLaw(1, gain=FIXED).step(est, [0.0, 1.0], 0.0, -1.0)
    assert with_fixed.estimate[1] == 0.0  # the singularity the policy avoids
    # a harmless step keeps the nominal gain
    assert law.step(est, [0.0, 1.0], 0.0, 1.5).gamma == 1.0
