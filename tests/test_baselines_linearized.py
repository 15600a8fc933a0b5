"""python-control baselines: exact linearization, fixed-gain designs, frozen-parameter poles."""

from __future__ import annotations

import control
import numpy as np
import pytest

import symadapt as sa
from symadapt.baselines import linearized as lz

# control.linearize uses forward differences with step ~ sqrt(machine eps): agreement with
# the exact CasADi Jacobian to ~1e-6 relative is what finite differences can give here
FD_TOL = 1e-5


def _nlsys(plant: sa.Plant):
    """A python-control model of the plant (v = Delta = 0), written here independently."""
    import casadi as cs

    x = cs.SX.sym("x", plant.N)
    u = cs.SX.sym("u")
    y = plant.output_expression(x, u, 0, 0)
    f = cs.Function("f", [x, u], [y])

    def upd(t, xs, us, params):
        ynew = float(f(xs, us[0]))
        return np.concatenate([[ynew], xs[:-1]])

    return control.nlsys(upd, lambda t, xs, us, params: xs[:1], states=plant.N, inputs=1, outputs=1, dt=1)


@pytest.mark.parametrize(
    "plant",
    [
        sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper()),
        sa.Plant(theta=[0.3, -0.2, 0.1, 0.05], b=-1.5, basis=sa.Basis.polynomial(2, N=2)),
    ],
    ids=["paper", "poly2-N2"],
)
@pytest.mark.parametrize("y_op", [0.7, 2.0])
def test_exact_linearization_matches_control_linearize(plant, y_op):
    lin = lz.linearize(plant, y_op=y_op)
    assert lin.sys.dt == 1
    # the operating point is an equilibrium of the plant
    x_next = _nlsys(plant).dynamics(0, lin.x_op, [lin.u_op])
    np.testing.assert_allclose(x_next, lin.x_op, rtol=1e-12, atol=1e-12)
    fd = control.linearize(_nlsys(plant), lin.x_op, [lin.u_op])
    np.testing.assert_allclose(lin.A, fd.A, rtol=FD_TOL, atol=FD_TOL)
    np.testing.assert_allclose(lin.B, fd.B, rtol=FD_TOL, atol=FD_TOL)
    np.testing.assert_allclose(np.asarray(lin.sys.C), np.asarray(fd.C), rtol=FD_TOL, atol=FD_TOL)


def test_paper_plant_linearization_is_analytic():
    # A = theta phi'(y), phi'(y) = (y^4 + 3 y^2) / (1 + y^2)^2; B = b
    plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())
    for y in (0.3, 1.0, 5.0):
        lin = lz.linearize(plant, y_op=y)
        np.testing.assert_allclose(lin.A[0, 0], -0.5 * (y**4 + 3 * y**2) / (1 + y**2) ** 2, rtol=1e-14)
        assert lin.B[0, 0] == 4.0


def test_designs_place_the_requested_poles():
    plant = sa.Plant(theta=[0.3, -0.2, 0.1, 0.05], b=1.5, basis=sa.Basis.polynomial(2, N=2))
    lin = lz.linearize(plant, y_op=1.0)
    A, B = lin.A, lin.B
    pp = lz.design_controller(lz.Design.POLE_PLACEMENT, plant, y_op=1.0, poles=[0.3, -0.2])
    np.testing.assert_allclose(
        np.sort(np.linalg.eigvals(A - B @ np.atleast_2d(pp.K))), [-0.2, 0.3], atol=1e-10
    )
    db = lz.design_controller(lz.Design.DEADBEAT, plant, y_op=1.0)
    M = A - B @ np.atleast_2d(db.K)
    np.testing.assert_allclose(np.linalg.matrix_power(M, 2), 0, atol=1e-10)  # nilpotent: deadbeat
    lq = lz.design_controller(lz.Design.LQR_INTEGRAL, plant, y_op=1.0)
    C = np.asarray(lin.sys.C)
    A_aug = np.block([[A, np.zeros((2, 1))], [C @ A, np.ones((1, 1))]])
    B_aug = np.vstack([B, C @ B])
    K_aug = np.concatenate([lq.K, [lq.K_z]])[None, :]
    assert np.max(np.abs(np.linalg.eigvals(A_aug - B_aug @ K_aug))) < 1
    assert lq.K_z != 0


def test_fixed_gain_runs_single_and_batch_identically():
    plant, _, init, sc = sa.paper_example(seed=0, steps=120)
    law = lz.design_controller(lz.Design.LQR_INTEGRAL, plant, y_op=1.0)  # oracle design: stable
    one = sa.simulate(plant, law, sc, init)
    batch = sa.simulate_batch(plant, law, sc, init)
    np.testing.assert_allclose(one.y, batch.y[0], rtol=1e-12, atol=1e-12)  # project tolerance (test_simulate)
    np.testing.assert_allclose(one.estimate, batch.estimate[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(one.estimate[:, :2], np.tile([-0.5, 4.0], (121, 1)))  # the design model
    # integrator state = running sum of y_t - y*_{t+1}
    np.testing.assert_allclose(
        one.estimate[:, -1], np.cumsum(np.r_[0.0, (one.y - one.ystar_next)[1:]]), rtol=1e-12, atol=1e-9
    )


def test_integral_action_removes_offset_that_pole_placement_keeps():
    # oracle models, no disturbance: LQR with integral action tracks exactly after a model
    # error in b (design on b = 3 for the true b = 4), pole placement keeps an offset
    plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())
    T = 300
    sc = sa.Scenario(ystar=np.full(T + 1, 2.0), v=np.zeros(T + 1), Delta=np.zeros(T + 1), g=np.zeros(T + 1))
    init = [-0.5, 3.0, 0, 0]
    lqi = lz.design_controller(lz.Design.LQR_INTEGRAL, plant, y_op=2.0, theta=[-0.5], b=3.0)
    pp = lz.design_controller(lz.Design.POLE_PLACEMENT, plant, y_op=2.0, theta=[-0.5], b=3.0)
    e_lqi = sa.simulate(plant, lqi, sc, init).e[-1]
    e_pp = sa.simulate(plant, pp, sc, init).e[-1]
    assert abs(e_lqi) < 1e-9 and abs(e_pp) > 1e-2


@pytest.mark.filterwarnings("ignore:All-NaN slice")  # diverged runs are NaN on the tail
def test_fixed_gain_loses_tracking_under_mismatch_where_adaptive_recovers():
    # Section 5: the nominal model is the initial estimate (theta = 1.5, b = 0.5), the true
    # plant (-0.5, 4). Tail window: the last 40 steps of 200 (y* = 5 from t = 41).
    plant, law, init, _ = sa.paper_example()
    scenarios = [sa.paper_scenario(seed=s, steps=200) for s in range(8)]
    tail = slice(-40, None)
    adaptive = sa.simulate_batch(plant, law, scenarios, init)
    assert np.all(adaptive.diverged_at < 0)
    bound = np.stack([s.eps_bound + s.D_bound * s.g for s in scenarios])  # (10): eps + D g_t
    # the adaptive loop ends inside its own bound (31): |e_t| <= eps_T + D_T g_t on the tail
    eps_T, D_T = adaptive.estimate[:, -1, 3], adaptive.estimate[:, -1, 2]
    g = np.stack([s.g for s in scenarios])
    assert np.all(np.abs(adaptive.e[:, tail]) <= eps_T[:, None] + D_T[:, None] * g[:, tail])
    for design in lz.Design:
        nominal = lz.design_controller(design, plant, y_op=1.0, theta=[1.5], b=0.5)
        res = sa.simulate_batch(plant, nominal, scenarios, init)
        lost = (res.diverged_at >= 0) | (
            np.nanmax(np.abs(res.e[:, tail]), axis=1) > 10 * bound[:, tail].max()
        )
        assert lost.all(), design
        oracle = lz.design_controller(design, plant, y_op=1.0)  # same design on the true model
        ok = sa.simulate_batch(plant, oracle, scenarios, init)
        assert np.all(ok.diverged_at < 0), design


def test_frozen_pole_matches_formula_and_grid():
    # lambda = phi'(y*) (theta - b theta_hat / b_hat)
    plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())
    ystar = 1.3
    dphi = (ystar**4 + 3 * ystar**2) / (1 + ystar**2) ** 2
    th = np.linspace(-2, 2, 7)
    bh = np.array([-3.0, -0.5, 0.0, 0.7, 4.0])
    grid = lz.frozen_pole_grid(plant, th, bh, ystar=ystar)
    for i, b_hat in enumerate(bh):
        for j, t_hat in enumerate(th):
            if b_hat == 0:
                assert np.isnan(grid[i, j])
                continue
            lam = dphi * (-0.5 - 4.0 * t_hat / b_hat)
            np.testing.assert_allclose(grid[i, j], abs(lam), rtol=1e-12)
            np.testing.assert_allclose(lz.frozen_pole(plant, [t_hat, b_hat], ystar=ystar), [lam], rtol=1e-12)
    # at the true parameters the CE loop is deadbeat (pole 0)
    assert lz.frozen_pole(plant, [-0.5, 4.0, 0.0, 0.0], ystar=ystar)[0] == 0.0
    with pytest.raises(sa.ValidationError, match="estimate: expected b_hat != 0"):
        lz.frozen_pole(plant, [1.0, 0.0], ystar=1.0)


def test_frozen_pole_plot(tmp_path):
    plant, law, init, sc = sa.paper_example()
    res = sa.simulate(plant, law, sc, init)
    path = lz.plot_frozen_poles(
        plant,
        np.linspace(-2, 3, 60),
        np.linspace(0.2, 6, 60),
        ystar=1.0,
        path=tmp_path / "frozen.png",
        trajectory=res.estimate[:, :2],
    )
    assert path.stat().st_size > 10_000


def test_design_errors():
    plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())
    with pytest.raises(sa.ParameterTypeError, match="design: expected one of Design"):
        lz.design_controller("lqr", plant, y_op=1.0)
    with pytest.raises(sa.ValidationError, match="poles: expected closed-loop poles inside the unit circle"):
        lz.design_controller(lz.Design.POLE_PLACEMENT, plant, y_op=1.0, poles=[1.2])
    with pytest.raises(sa.ValidationError, match="R: expected a positive input weight"):
        lz.design_controller(lz.Design.LQR_INTEGRAL, plant, y_op=1.0, R=0.0)
    with pytest.raises(sa.ParameterTypeError, match="plant: expected a symadapt.Plant"):
        lz.linearize("plant", y_op=1.0)


@pytest.mark.parametrize("y_op", [0.5, 3.0])
def test_exact_linearization_matches_linearize_of_interop_plant(y_op):
    from symadapt.interop import plant_nlsys

    plant = sa.Plant(theta=[0.3, -0.2, 0.1, 0.05], b=-1.5, basis=sa.Basis.polynomial(2, N=2))
    lin = lz.linearize(plant, y_op=y_op)
    sys = plant_nlsys(plant)  # inputs (u_k, v_{k+1}, Delta_{k+1})
    fd = control.linearize(sys, lin.x_op, [lin.u_op, 0.0, 0.0])
    np.testing.assert_allclose(lin.A, fd.A, rtol=FD_TOL, atol=FD_TOL)
    np.testing.assert_allclose(lin.B[:, 0], np.asarray(fd.B)[:, 0], rtol=FD_TOL, atol=FD_TOL)
    # v and Delta enter like b u with unit gain: the second and third input columns are e_1
    np.testing.assert_allclose(np.asarray(fd.B)[:, 1:], [[1, 1], [0, 0]], atol=FD_TOL)
