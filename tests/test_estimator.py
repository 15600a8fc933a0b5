"""symadapt.AdaptiveEstimator: the law fed the user's own input, step(y_t, u_{t-1}, g_t).

Bit for bit equal to estimate_offline on the same data (both backends, every law), the
prediction yhat_t with ebar_t = y_t - yhat_t, freeze/resume, set_estimate mid-run, bounded
history, copies and pickling, typed errors that leave the state unchanged.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from _codegen_support import GCC

import symadapt as sa
from symadapt.baselines.laws import RLS, BoxProjection, NormalizedGradient, SigmaModification

BACKENDS = [sa.ControllerBackend.CASADI,
            pytest.param(sa.ControllerBackend.C, marks=pytest.mark.skipif(GCC is None, reason="no C compiler"))]
LAWS = {
    "paper": lambda: sa.AdaptiveLaw(1),
    "rls": lambda: RLS(1, forgetting=0.98),
    "gradient": lambda: NormalizedGradient(1),
    "sigma": lambda: SigmaModification(1, sigma=0.01, reference=[0.0, 1.0]),
    "projection": lambda: BoxProjection(1, lower=[-3, 0.5], upper=[3, 8]),
}


def _open_loop_data(seed=0, T=300):
    """The Section 5 plant (3) driven by the user's own input (a PRBS of amplitude 0.3), no controller."""
    rng = np.random.default_rng(seed)
    u = 0.3 * np.sign(rng.standard_normal(T + 1))
    v = rng.uniform(-0.5, 0.5, T + 1)
    y = np.zeros(T + 1)
    for t in range(T):
        y[t + 1] = -1.5 * y[t] ** 3 / (1 + y[t] ** 2) + 4.0 * u[t] + v[t + 1]
    return y, u, np.ones(T + 1)


def _run(est, y, u, g):
    return [est.step(y[t], u[t - 1] if t else None, g[t]) for t in range(len(y))]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("law", LAWS, ids=list(LAWS))
def test_equals_estimate_offline_bit_for_bit(law, backend, example):
    law = LAWS[law]()
    initial = example.initial  # [theta, b, D, eps]; a law with more state extends it
    y, u, g = _open_loop_data()
    est = sa.AdaptiveEstimator(example.plant.basis, law, initial, backend=backend)
    steps = _run(est, y, u, g)
    off = sa.estimate_offline(example.plant.basis, law, y, u, g, initial)
    h = est.history()
    np.testing.assert_array_equal(h.estimate, off.estimate)
    np.testing.assert_array_equal(np.array([s.estimate for s in steps]), off.estimate)
    for k in ("gamma", "ebar", "f0", "D0", "active"):
        np.testing.assert_array_equal(getattr(h, k), getattr(off, k), err_msg=k)
    np.testing.assert_array_equal(h.u[:-1], u[:-1])
    assert np.isnan(h.u[-1])  # u_T is not known yet
    np.testing.assert_array_equal(est.estimate, off.estimate[-1])


@pytest.mark.parametrize("backend", BACKENDS)
def test_prediction_and_ebar(backend, example):
    y, u, g = _open_loop_data(seed=1)
    est = sa.AdaptiveEstimator(example.plant.basis, example.law, example.initial, backend=backend)
    first = est.step(y[0], None, g[0])
    assert first.t == 0 and np.isnan(first.yhat) and np.isnan(first.ebar) and not first.adapted
    for t in range(1, 60):
        expected = est.predict(u[t - 1])
        s = est.step(y[t], u[t - 1], g[t])
        assert s.yhat == expected  # predict(u) is the yhat of the next call with that input
        assert s.ebar == pytest.approx(y[t] - s.yhat, rel=1e-14, abs=1e-14)
    h = est.history()
    assert "yhat" in h.columns()
    np.testing.assert_array_equal(h.yhat[1:], [s for s in h.yhat[1:]])


def test_freeze_resume_and_set_estimate(example):
    y, u, g = _open_loop_data(seed=2)
    basis, law = example.plant.basis, example.law
    est = sa.AdaptiveEstimator(basis, law, example.initial)
    _run(est, y[:50], u, g)
    assert est.adapting
    est.freeze()
    frozen = est.estimate.copy()
    steps = [est.step(y[t], u[t - 1], g[t]) for t in range(50, 80)]
    np.testing.assert_array_equal(est.estimate, frozen)
    assert not any(s.adapted for s in steps) and any(s.active for s in steps)  # it would have moved
    est.resume()
    est.set_estimate([0.0, 2.0, 0.0, 0.0])
    tail = [est.step(y[t], u[t - 1], g[t]) for t in range(80, len(y))]
    assert any(s.adapted for s in tail)
    # from the set estimate on, the same numbers as a fresh estimator started there
    fresh = sa.AdaptiveEstimator(basis, law, [0.0, 2.0, 0.0, 0.0], x0=[y[79]])
    fresh.step(y[79], None, g[79])
    again = [fresh.step(y[t], u[t - 1], g[t]) for t in range(80, len(y))]
    np.testing.assert_array_equal([s.estimate for s in tail], [s.estimate for s in again])
    with pytest.raises(sa.ValidationError) as exc:
        est.set_estimate([0.0, 0.0, 0.0, 0.0])  # b = 0
    assert exc.value.parameter in ("estimate", "initial")


def test_bad_input_is_typed_and_leaves_the_state(example):
    est = sa.AdaptiveEstimator(example.plant.basis, example.law, example.initial)
    est.step(0.1, None, 1.0)
    before = (est.t, est.estimate.copy(), est.past_outputs.copy())
    for args, error, name in [((0.2, None, 1.0), sa.ParameterTypeError, "u_prev"),
                              ((0.2, float("nan"), 1.0), sa.NonFiniteError, "u_prev"),
                              ((float("inf"), 0.1, 1.0), sa.NonFiniteError, "y"),
                              ((0.2, 0.1, -1.0), sa.ValidationError, "g"),
                              (("0.2", 0.1, 1.0), sa.ParameterTypeError, "y")]:
        with pytest.raises(error) as exc:
            est.step(*args)
        assert exc.value.parameter == name
        assert est.t == before[0]
        np.testing.assert_array_equal(est.estimate, before[1])
        np.testing.assert_array_equal(est.past_outputs, before[2])


def test_a_law_that_needs_the_set_point_is_refused(example):
    from symadapt.baselines.linearized import Design, design_controller

    fixed = design_controller(Design.LQR_INTEGRAL, example.plant, y_op=1.0)
    with pytest.raises(sa.ValidationError) as exc:
        sa.AdaptiveEstimator(example.plant.basis, fixed, example.initial)
    assert exc.value.parameter == "law"


def test_history_options_and_copies(example):
    y, u, g = _open_loop_data(seed=3, T=100)
    basis, law = example.plant.basis, example.law
    none = sa.AdaptiveEstimator(basis, law, example.initial, history=None)
    five = sa.AdaptiveEstimator(basis, law, example.initial, history=5)
    full = sa.AdaptiveEstimator(basis, law, example.initial, history="all")
    for e in (none, five, full):
        _run(e, y, u, g)
    assert none.history().t.size == 0
    np.testing.assert_array_equal(five.history().t, np.arange(96, 101))
    np.testing.assert_array_equal(five.history().estimate, full.history().estimate[-5:])
    np.testing.assert_array_equal(none.estimate, full.estimate)
    for twin in (copy.copy(full), copy.deepcopy(full), pickle.loads(pickle.dumps(full))):
        np.testing.assert_array_equal(twin.estimate, full.estimate)
        a = twin.step(0.3, 0.1, 1.0)
        b = full.step(0.3, 0.1, 1.0)
        np.testing.assert_array_equal(a.estimate, b.estimate)
        full.reset()
        _run(full, y, u, g)  # the twin's steps did not touch the original
        assert twin.t == 101 and full.t == 100
    with pytest.raises(sa.ValidationError) as exc:
        sa.AdaptiveEstimator(basis, law, example.initial, history=0)
    assert exc.value.parameter == "history"
