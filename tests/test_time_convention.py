"""The paper's time convention in every path, on a square-wave set-point.

y*_t is the target of y_t: the control u_{t-1} steers y_t to it, so the tracking error
e_t = y*_t - y_t (8) equals -ebar_t (16) for t >= 1 whatever the reference ((11), (16)).
The step at t reads y*_{t+1} (``Scenario.ystar_next``). Each path below (simulate, the batch
in both backends and every record mode, the streamed metrics, the online controller on both
backends, python-control) is checked on the same moving reference.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from _codegen_support import GCC

import symadapt as sa
from symadapt import interop
from symadapt.metrics import metrics_from_trajectories
from symadapt.signals import next_targets

PERIOD = 40


def _square(seed: int = 3, steps: int = 400) -> tuple[sa.PaperExample, sa.Scenario]:
    ex = sa.paper_example(seed=seed, steps=steps)
    sc = ex.scenario
    ystar = np.where((np.arange(steps + 1) // (PERIOD // 2)) % 2 == 0, 1.0, -1.0)
    return ex, sa.Scenario(ystar=ystar, v=sc.v, Delta=sc.Delta, g=sc.g, eps_bound=sc.eps_bound,
                           D_bound=sc.D_bound, name="square")


def _identity_error(e, ebar):
    """max_t>=1 |e_t + ebar_t|, relative to the size of the terms."""
    return float(np.max(np.abs(e[1:] + ebar[1:]) / (1.0 + np.abs(e[1:]))))


def test_next_targets_is_the_reference_one_step_ahead():
    assert next_targets([1.0, 2.0, 3.0]).tolist() == [2.0, 3.0, 3.0]
    ys = np.arange(12.0).reshape(3, 4)
    np.testing.assert_array_equal(next_targets(ys)[:, :-1], ys[:, 1:])
    np.testing.assert_array_equal(next_targets(ys)[:, -1], ys[:, -1])
    _, sc = _square()
    np.testing.assert_array_equal(sc.ystar_next[:-1], sc.ystar[1:])


def test_simulate_tracking_error_is_minus_ebar():
    ex, sc = _square()
    r = sa.simulate(ex.plant, ex.law, sc, ex.initial)
    assert r.diverged_at is None
    np.testing.assert_array_equal(r.e, sc.ystar - r.y)
    assert _identity_error(r.e, r.ebar) < 1e-12
    # the reference moves at every half period: compared with the next target, the identity
    # fails by the size of the jump (the convention this test guards against)
    wrong = r.ystar_next - r.y
    assert np.max(np.abs(wrong[1:] + r.ebar[1:])) > 1.5
    # at a jump time y_t is compared with the new target, the one u_{t-1} steered it to:
    # its error is the prediction error of that step, no jump of 2 in it
    jumps = np.flatnonzero(np.diff(sc.ystar)) + 1
    np.testing.assert_allclose(r.e[jumps], -r.ebar[jumps], rtol=0, atol=1e-12)


@pytest.mark.parametrize("backend", [sa.Backend.COMPILED, sa.Backend.CASADI])
def test_batch_records_and_metrics_follow_the_convention(backend):
    ex, sc = _square()
    one = sa.simulate(ex.plant, ex.law, sc, ex.initial)
    scs = [sc, _square(seed=4)[1]]
    full = sa.simulate_batch(ex.plant, ex.law, scs, ex.initial, backend=backend)
    run = full.run(0)
    for k in ("y", "u", "estimate", "ebar", "e"):
        np.testing.assert_array_equal(getattr(run, k), getattr(one, k), err_msg=k)
    assert _identity_error(full.e[1], full.ebar[1]) < 1e-12
    np.testing.assert_array_equal(full.ystar_next, next_targets(full.ystar))
    m = sa.simulate_batch(ex.plant, ex.law, scs, ex.initial, backend=backend, record="metrics", tail=0.5)
    ref = metrics_from_trajectories(
        estimate=full.estimate, y=full.y, u=full.u, active=full.active, diverged=full.diverged_at,
        ystar=full.ystar, g=np.stack([s.g for s in scs]), d=ex.law.d, k0=m.tail_start,
        true_param=np.concatenate([ex.plant.theta, [ex.plant.b]]), true_vectors=full.true_vectors)
    for name in ("max_abs_e", "tail_max_abs_e", "rms_e"):
        np.testing.assert_array_equal(getattr(m, name), ref[name], err_msg=name)
    # the definition: the largest |y*_t - y_t| over the tail, the one-step tracking error
    k0 = m.tail_start
    np.testing.assert_array_equal(m.tail_max_abs_e[0], np.max(np.abs(one.e[k0:])))


@pytest.mark.parametrize("backend", [sa.ControllerBackend.CASADI,
                                     pytest.param(sa.ControllerBackend.C,
                                                  marks=pytest.mark.skipif(GCC is None, reason="no C compiler"))])
def test_online_controller_follows_the_convention(backend):
    ex, sc = _square()
    r = sa.simulate(ex.plant, ex.law, sc, ex.initial)
    ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial, backend=backend)
    u = [ctrl.step(y, ysn, g) for y, ysn, g in zip(r.y, r.ystar_next, r.g)]
    np.testing.assert_array_equal(u, r.u)
    h = ctrl.history()
    assert np.isnan(h.ystar[0]) and np.isnan(h.e[0])
    np.testing.assert_array_equal(h.e[1:], r.e[1:])
    assert _identity_error(h.e, h.ebar) < 1e-12


def test_python_control_follows_the_convention():
    ex, sc = _square(steps=120)
    r = sa.simulate(ex.plant, ex.law, sc, ex.initial)
    resp = interop.response(ex.plant, ex.law, sc, ex.initial)
    np.testing.assert_array_equal(resp.outputs[0], r.y)
    np.testing.assert_array_equal(resp.outputs[1], r.u)
    sys = interop.interconnected(ex.plant, ex.law)
    rb = control.input_output_response(sys, T=np.arange(sc.T + 1.0), U=interop.inputs(sys, sc),
                                       X0=interop.interconnected_initial_state(ex.plant, ex.law, ex.initial))
    np.testing.assert_allclose(rb.outputs[0], r.y, rtol=0, atol=1e-12)
