"""The online controller (symadapt.AdaptiveController): replay of simulated runs bit for bit on
both backends, the first call, bad input leaving the state unchanged, faults, reset, history."""

from __future__ import annotations

import numpy as np
import pytest
from _codegen_support import GCC

import symadapt as sa
from symadapt.baselines.laws import RLS, BoxProjection

BACKENDS = [sa.ControllerBackend.CASADI,
            pytest.param(sa.ControllerBackend.C, marks=pytest.mark.skipif(GCC is None, reason="no C compiler"))]
DIAG = ("gamma", "ebar", "f0", "D0", "active")


def _cases():
    ex = sa.paper_example(seed=1, steps=200)
    lin = sa.Plant(theta=[0.3, -0.2], b=1.5, basis=sa.Basis.linear(2), name="arx2")
    yield "paper", ex.plant, ex.law, ex.scenario, ex.initial, None
    yield "linear2-x0", lin, sa.AdaptiveLaw(2), sa.paper_scenario(seed=2, steps=150), [0.0, 0.0, 1.0, 0.0, 0.0], \
        [0.4, -0.3]
    yield "rls", ex.plant, RLS(1, forgetting=0.98), ex.scenario, ex.initial, None
    yield "projection", lin, BoxProjection(2, lower=[-2, -2, 0.1], upper=[2, 2, 5]), \
        sa.paper_scenario(seed=3, steps=150), [0.0, 0.0, 1.0, 0.0, 0.0], None


CASES = list(_cases())


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_replays_a_simulated_run_bit_for_bit(case, backend):
    _, plant, law, scenario, initial, x0 = case
    r = sa.simulate(plant, law, scenario, initial, x0=x0)
    assert r.diverged_at is None
    ctrl = sa.AdaptiveController(plant.basis, law, initial, x0=x0, backend=backend)
    u = np.array([ctrl.step(y, ys, g) for y, ys, g in zip(r.y, r.ystar_next, r.g)])
    np.testing.assert_array_equal(u, r.u)
    h = ctrl.history()
    np.testing.assert_array_equal(h.estimate, r.estimate)
    for k in DIAG:
        np.testing.assert_array_equal(getattr(h, k), getattr(r, k), err_msg=k)
    np.testing.assert_array_equal(h.ystar_next, r.ystar_next)
    np.testing.assert_array_equal(h.ystar[1:], r.ystar[1:])  # y*_0 was never given
    np.testing.assert_array_equal(h.e[1:], r.e[1:])
    assert np.isnan(h.ystar[0])
    np.testing.assert_array_equal(ctrl.estimate, r.estimate[-1])
    assert ctrl.t == r.T and ctrl.last.t == r.T and ctrl.last.gamma == r.gamma[-1]
    np.testing.assert_array_equal(ctrl.past_outputs, r.y[::-1][: plant.N])
    # the estimator on the controller's own record gives the same estimates
    offline = sa.estimate_offline(plant.basis, law, h.y, h.u, h.g, initial, x0=x0)
    np.testing.assert_array_equal(offline.estimate, h.estimate)


def test_in_a_loop_with_a_plant_stepped_by_hand():
    """The controller in a loop with a plant the user steps: the same numbers as simulate."""
    ex = sa.paper_example(seed=4, steps=120)
    sc = ex.scenario
    r = sa.simulate(ex.plant, ex.law, sc, ex.initial)
    ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial)
    y, ys = 0.0, []
    for t in range(sc.T + 1):
        u = ctrl.step(y, sc.ystar_next[t], sc.g[t])
        ys.append(y)
        if t < sc.T:  # the plant (3), written by the user, with the scenario's v and Delta
            y = -0.5 * y ** 3 / (1 + y ** 2) + 4.0 * u + sc.v[t + 1] + sc.Delta[t + 1]
    np.testing.assert_allclose(ys, r.y, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(ctrl.history().estimate, r.estimate, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_first_call_has_no_update(backend, example):
    ctrl = sa.AdaptiveController(example.plant.basis, example.law, example.initial, backend=backend)
    assert ctrl.t is None and ctrl.last is None and ctrl.history().estimate.shape == (0, 4)
    u0 = ctrl.step(0.3, 1.0, 0.5)
    np.testing.assert_array_equal(ctrl.estimate, example.initial)
    assert u0 == pytest.approx((1.0 - 1.5 * 0.3 ** 3 / (1 + 0.3 ** 2)) / 0.5, rel=1e-15)
    last = ctrl.last
    assert last.t == 0 and np.isnan(last.ebar) and last.gamma == 1.0 and last.f0 == 0.0 and not last.active
    assert last.D0 == 0.0  # eps_0 + D_0 g_0 with D_0 = eps_0 = 0


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("args,error,name", [
    ((float("nan"), 1.0, 0.5), sa.NonFiniteError, "y"),
    ((0.1, float("inf"), 0.5), sa.NonFiniteError, "ystar_next"),
    ((0.1, 1.0, float("nan")), sa.NonFiniteError, "g"),
    ((0.1, 1.0, -0.5), sa.ValidationError, "g"),
    (("0.1", 1.0, 0.5), sa.ParameterTypeError, "y"),
    ((True, 1.0, 0.5), sa.ParameterTypeError, "y"),
])
def test_bad_input_is_typed_and_leaves_the_state(backend, example, args, error, name):
    ctrl = sa.AdaptiveController(example.plant.basis, example.law, example.initial, backend=backend)
    for bad_first in (True, False):
        before = (ctrl.estimate.copy(), ctrl.t, ctrl.past_outputs.copy(), len(ctrl.history().t))
        with pytest.raises(error) as exc:
            ctrl.step(*args)
        assert exc.value.parameter == name
        after = (ctrl.estimate, ctrl.t, ctrl.past_outputs, len(ctrl.history().t))
        assert before[1] == after[1] and before[3] == after[3]
        np.testing.assert_array_equal(before[0], after[0])
        np.testing.assert_array_equal(before[2], after[2])
        if bad_first:
            ctrl.step(0.0, 1.0, 0.5)
            ctrl.step(2.0, 1.0, 0.5)


@pytest.mark.parametrize("backend", BACKENDS)
def test_singular_control_is_a_fault_and_not_applied(backend):
    """b_{t-1} = 1, u_{t-1} = 1, phi = 0, g = 0, y = -1 with a fixed gain 1 puts b_t on 0
    exactly (ebar = -2, f0 = 2, ||w||^2 = 2): (11) is undefined, the step is refused."""
    law = sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0))
    ctrl = sa.AdaptiveController(sa.Basis.paper(), law, [0.0, 1.0, 0.0, 0.0], backend=backend)
    assert ctrl.step(0.0, 1.0, 0.0) == 1.0
    before = ctrl.estimate
    with pytest.raises(sa.ControllerFault) as exc:
        ctrl.step(-1.0, 1.0, 0.0)
    assert exc.value.status == 8 and exc.value.t == 1 and "singular" in str(exc.value)
    assert isinstance(exc.value, sa.SymadaptError)
    np.testing.assert_array_equal(ctrl.estimate, before)
    assert ctrl.t == 0 and len(ctrl.history().t) == 1
    ctrl.step(0.5, 1.0, 0.0)  # a different measurement goes through
    assert ctrl.t == 1


@pytest.mark.parametrize("backend", BACKENDS)
def test_reset_starts_over(backend, example):
    r = sa.simulate(example.plant, example.law, sa.paper_scenario(seed=5, steps=30), example.initial)
    ctrl = sa.AdaptiveController(example.plant.basis, example.law, example.initial, backend=backend)
    first = [ctrl.step(*row) for row in zip(r.y, r.ystar_next, r.g)]
    ctrl.reset()
    assert ctrl.t is None and len(ctrl.history().t) == 0
    np.testing.assert_array_equal(ctrl.estimate, example.initial)
    again = [ctrl.step(*row) for row in zip(r.y, r.ystar_next, r.g)]
    assert first == again == r.u.tolist()


def test_backends_agree_off_the_paper_example():
    """A user's basis with N = 2 and d = 2, and a printed variant: C and CasADi give the same u."""
    import casadi as cs

    basis = sa.Basis.from_callable(lambda x: [cs.tanh(x[0]), x[0] * x[1] / (1 + x[0] ** 2)], N=2, name="mine")
    law = sa.AdaptiveLaw(2, variant=sa.Variant.PRINTED_NORMALIZATION)
    rng = np.random.default_rng(0)
    data = np.column_stack([rng.normal(size=300), 1 + rng.normal(size=300) * 0.1, rng.uniform(0, 2, 300)])
    if GCC is None:
        pytest.skip("no C compiler")
    out = []
    for backend in sa.ControllerBackend:
        ctrl = sa.AdaptiveController(basis, law, [0.1, -0.1, 0.7, 0.0, 0.0], x0=[0.2, 0.1], backend=backend)
        out.append(([ctrl.step(*row) for row in data], ctrl.history().estimate))
    assert out[0][0] == out[1][0]
    np.testing.assert_array_equal(out[0][1], out[1][1])


def test_arguments_are_checked(example):
    basis, law, initial = example.plant.basis, example.law, example.initial
    with pytest.raises(sa.ParameterTypeError, match="backend: expected one of ControllerBackend.CASADI"):
        sa.AdaptiveController(basis, law, initial, backend="c")
    with pytest.raises(sa.ParameterTypeError, match="basis"):
        sa.AdaptiveController("paper", law, initial)
    with pytest.raises(sa.ShapeError, match="basis"):
        sa.AdaptiveController(sa.Basis.linear(2), law, initial)
    with pytest.raises(sa.ValidationError, match="initial: expected a nonzero initial b_0"):
        sa.AdaptiveController(basis, law, [1.5, 0.0, 0.0, 0.0])
    with pytest.raises(sa.ShapeError, match="x0"):
        sa.AdaptiveController(basis, law, initial, x0=[0.0, 1.0])
    assert "ControllerBackend.CASADI" in repr(sa.AdaptiveController(basis, law, initial))


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_fixed_gain_controller_runs_online_too(backend, example):
    """A law whose update reads the set-point (an integrator of y - y*) is a controller the object runs."""
    from symadapt.baselines.linearized import Design, design_controller

    law = design_controller(Design.LQR_INTEGRAL, example.plant, y_op=1.0)
    r = sa.simulate(example.plant, law, sa.paper_scenario(seed=0, steps=60), example.initial)
    ctrl = sa.AdaptiveController(example.plant.basis, law, example.initial, backend=backend)
    assert [ctrl.step(*row) for row in zip(r.y, r.ystar_next, r.g)] == r.u.tolist()
    np.testing.assert_array_equal(ctrl.history().estimate, r.estimate)
