"""Comparison laws: same interfaces as the paper's law, independent references, bounds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import symadapt as sa
from symadapt.baselines import EstimatorLaw, MissingBoundError
from symadapt.baselines.laws import RLS, BoxProjection, FixedDeadZone, NormalizedGradient, SigmaModification

# agreement of the CasADi laws with the numpy references below: both evaluate the same
# formulas in double precision, in a slightly different order, on O(1..100) numbers
REF_TOL = 1e-12


def _laws():
    return [
        NormalizedGradient(1),
        NormalizedGradient(1, gain=sa.SingularityAvoidingGain()),
        FixedDeadZone(1, eps_bound=0.5, D_bound=1.0),
        SigmaModification(1, reference=[1.5, 0.5]),
        BoxProjection(1, lower=[-3, 0.1], upper=[3, 10]),
        RLS(1),
        RLS(1, forgetting=0.95, trace_max=500.0),
    ]


def test_paper_law_is_an_estimator_law():
    assert isinstance(sa.AdaptiveLaw(1), EstimatorLaw)


@pytest.mark.parametrize("law", _laws(), ids=lambda law: f"{law.label}")
def test_law_simulates_single_and_batch_identically(law):
    plant, _, init, sc = sa.paper_example(seed=1, steps=150)
    one = sa.simulate(plant, law, sc, init)
    batch = sa.simulate_batch(plant, law, [sc, sa.paper_scenario(seed=2, steps=150)], init)
    assert batch.estimate.shape == (2, 151, law.n_estimate)
    assert one.diverged_at is None
    # simulate (CasADi evaluation) and simulate_batch (compiled C over SIMD lanes) evaluate the
    # same expression graph in the same order: the same bits
    for name in ("y", "u", "estimate", "ebar", "f0"):
        np.testing.assert_array_equal(getattr(one, name), getattr(batch.run(0), name), err_msg=name)
    assert one.V is not None and one.V.shape == (151,)


def _ref_gradient(p, chi, y, gamma=1.0):
    ebar = y - p[:2] @ chi
    out = p.copy()
    out[:2] = p[:2] + gamma * ebar * chi / (1 + chi @ chi)
    return out


def _ref_dead_zone(p, chi, g, y, eps, D):
    ebar = y - p[:2] @ chi
    D0 = eps + D * g
    f0 = abs(ebar) - D0 if abs(ebar) >= D0 else 0.0
    out = p.copy()
    out[:2] = p[:2] + f0 * np.sign(ebar) * chi / (1 + chi @ chi)
    return out


def _ref_rls(p, chi, y, lam, tmax):
    P = np.array([[p[4], p[5]], [p[5], p[6]]])
    ebar = y - p[:2] @ chi
    k = P @ chi / (lam + chi @ P @ chi)
    Pn = (P - np.outer(k, chi @ P)) / lam
    Pn = (Pn + Pn.T) / 2
    Pn = Pn * min(1.0, tmax / np.trace(Pn))
    return np.concatenate([p[:2] + k * ebar, p[2:4], [Pn[0, 0], Pn[0, 1], Pn[1, 1]]])


def test_laws_match_independent_references():
    rng = np.random.default_rng(7)
    grad = NormalizedGradient(1)
    dz = FixedDeadZone(1, eps_bound=0.3, D_bound=0.7)
    rls = RLS(1, forgetting=0.97, trace_max=300.0)
    for _ in range(300):
        p = np.concatenate([rng.normal(size=2) * 3, rng.uniform(0, 1, 2)])
        chi = rng.normal(size=2) * 4
        g, y = rng.uniform(0, 2), rng.normal() * 5
        np.testing.assert_allclose(
            grad.step(p, chi, g, y).estimate, _ref_gradient(p, chi, y), rtol=REF_TOL, atol=REF_TOL
        )
        np.testing.assert_allclose(
            dz.step(p, chi, g, y).estimate,
            _ref_dead_zone(p, chi, g, y, 0.3, 0.7),
            rtol=REF_TOL,
            atol=REF_TOL,
        )
        A = rng.normal(size=(2, 2))
        P = A @ A.T + 0.1 * np.eye(2)
        s = np.concatenate([p, [P[0, 0], P[0, 1], P[1, 1]]])
        np.testing.assert_allclose(
            rls.step(s, chi, g, y).estimate, _ref_rls(s, chi, y, 0.97, 300.0), rtol=1e-10, atol=1e-10
        )


def test_dead_zone_freezes_inside_the_known_bound():
    law = FixedDeadZone(1, eps_bound=0.5, D_bound=1.0)
    p = np.array([1.0, 2.0, 0.0, 0.0])
    # |ebar| = 0.6 < eps + D g = 0.5 + 0.2: inside the dead zone, no update
    out = law.step(p, [1.0, 0.0], 0.2, 1.0 + 0.6)
    np.testing.assert_array_equal(out.estimate, p)
    assert not out.active


def test_rls_covariance_symmetric_positive_and_bounded_under_windup():
    # forgetting with a constant set point: P would grow like lambda^-t without the clamp
    plant, _, init, sc = sa.paper_example(seed=0, steps=2000)
    sc = sa.Scenario(ystar=np.ones(2001), v=sc.v * 0.0, Delta=sc.Delta * 0.0, g=sc.g)
    law = RLS(1, forgetting=0.9, p0=10.0, trace_max=1000.0)
    res = sa.simulate_batch(plant, law, sc, init)
    P = res.estimate[0, :, 4:]
    assert np.all(np.isfinite(P))
    trace = P[:, 0] + P[:, 2]
    assert trace.max() <= 1000.0 * (1 + 1e-12)
    assert trace.max() > 900.0  # the clamp was reached: the test exercises it
    det = P[:, 0] * P[:, 2] - P[:, 1] ** 2
    assert np.all(P[:, 0] > 0) and np.all(det > -1e-9 * trace**2)


def test_projection_keeps_estimate_in_box():
    plant, _, init, sc = sa.paper_example(seed=3, steps=300)
    law = BoxProjection(1, lower=[-1.0, 0.2], upper=[2.0, 3.0])  # true b = 4 lies outside: clipping is active
    res = sa.simulate(plant, law, sc, init)
    th, b = res.theta[:, 0], res.b
    assert np.all((th >= -1.0) & (th <= 2.0)) and np.all((b >= 0.2) & (b <= 3.0))
    assert np.any(b == 3.0)


def test_missing_bounds_raise_typed_errors():
    with pytest.raises(MissingBoundError, match="eps_bound: expected the known bound eps_bound"):
        FixedDeadZone(1, D_bound=1.0)
    with pytest.raises(MissingBoundError, match="D_bound: expected the known bound"):
        FixedDeadZone(1, eps_bound=0.5)
    with pytest.raises(MissingBoundError, match="reference: expected a nominal parameter vector"):
        SigmaModification(1)
    with pytest.raises(MissingBoundError, match="upper: expected the upper corner"):
        BoxProjection(1, lower=[0, 1])


def test_bad_law_parameters():
    with pytest.raises(sa.ValidationError, match="not containing 0"):
        BoxProjection(1, lower=[-1, -1], upper=[1, 1])
    with pytest.raises(sa.ValidationError, match="lower <= upper"):
        BoxProjection(1, lower=[2, 1], upper=[1, 2])
    with pytest.raises(sa.ShapeError, match=r"reference: expected an array of shape \(2\)"):
        SigmaModification(1, reference=[1.0, 2.0, 3.0])
    with pytest.raises(sa.ValidationError, match="reference: expected a nominal b != 0"):
        SigmaModification(1, reference=[1.0, 0.0])
    with pytest.raises(
        sa.ValidationError, match=r"forgetting: expected a forgetting factor lambda in \(0, 1\]"
    ):
        RLS(1, forgetting=1.5)
    with pytest.raises(sa.ValidationError, match="p0: expected a positive"):
        RLS(1, p0=0.0)
    with pytest.raises(sa.ValidationError, match="sigma: expected a number in the open interval"):
        SigmaModification(1, reference=[1, 1], sigma=1.0)
    with pytest.raises(sa.ParameterTypeError, match="gain: expected a FixedGain"):
        NormalizedGradient(1, gain=0.5)
    with pytest.raises(sa.ParameterTypeError, match="d: expected an integer"):
        NormalizedGradient("1")


def test_initial_state_checks_for_extended_laws():
    plant, _, init, sc = sa.paper_example(steps=20)
    law = RLS(1)
    full = law.extend_initial(init)
    assert full.shape == (7,) and full[4] == 100.0 and full[5] == 0.0
    bad = full.copy()
    bad[4] = -1.0
    with pytest.raises(sa.ValidationError, match="initial: expected a positive definite initial covariance"):
        sa.simulate(plant, law, sc, bad)
    with pytest.raises(sa.ShapeError, match="or the full state of length 7"):
        sa.simulate(plant, law, sc, full[:5])
    with pytest.raises(sa.ValidationError, match="nonzero initial b_0"):
        sa.simulate(plant, law, sc, [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(sa.ShapeError, match="law: expected a law for d = 1"):
        sa.simulate(plant, NormalizedGradient(2), sc, [0, 0, 1, 0, 0])
    with pytest.raises(sa.ParameterTypeError, match="law: expected a symadapt.AdaptiveLaw or"):
        sa.simulate(plant, "rls", sc, init)


def _P(state):
    a, b, c = state[4:7]
    return np.array([[a, b], [b, c]])


_RLS_STEP = {lam: RLS(1, forgetting=lam, p0=10.0, trace_max=200.0) for lam in (0.8, 0.95, 1.0)}


@given(lam=st.sampled_from(sorted(_RLS_STEP)),
       data=st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-100, 100)), min_size=1,
                     max_size=12))
def test_rls_covariance_stays_positive_definite_and_bounded(lam, data):
    # the covariance entries of the state: P_t positive semidefinite (to rounding relative to
    # its trace) and trace(P_t) <= trace_max along any regressor/output sequence
    law = _RLS_STEP[lam]
    s = law.extend_initial([0.0, 1.0, 0.0, 0.0])
    for phi, u, y in data:
        s = law.step(s, [phi, u], 0.0, y).estimate
        P = _P(s)
        tr = np.trace(P)
        assert tr <= 200.0 * (1 + 1e-12)
        assert np.linalg.eigvalsh(P).min() >= -1e-9 * tr
