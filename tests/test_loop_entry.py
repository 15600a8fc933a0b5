"""Convert once, then trust: a user's plant, law and limits are checked in one place
(``controller._checked_loop``), the growth warning is issued once per call, and everything
after the entry takes the built loop as it is."""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest

import symadapt as sa
from symadapt import controller as ctl
from symadapt import growth as gr
from symadapt.growth import GrowthWarning
from symadapt.metrics import RUN_ARRAYS

SIM = importlib.import_module("symadapt.simulation")


def _counting(monkeypatch, module, name):
    """Replace ``module.name`` by a wrapper that counts its calls (and still calls it)."""
    real = getattr(module, name)
    calls = []

    def wrapper(*args, **kwargs):
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, wrapper)
    return calls


def _c2_loop(coefficient):
    """A plant on a (C2) basis of its own expression (the warning is once per expression)."""
    basis = sa.Basis.from_callable(lambda x: [x[0], coefficient * x[0] ** 2], N=1, name=f"entry{coefficient}")
    return sa.Plant(theta=[0.2, 0.01], b=2.0, basis=basis), sa.AdaptiveLaw(2)


@pytest.mark.parametrize("build", ["closed_loop", "ClosedLoop", "Controller"])
def test_a_first_build_checks_the_law_once(monkeypatch, build):
    calls = _counting(monkeypatch, ctl, "_check_law")
    plant = sa.Plant(theta=[0.3], b=1.5, basis=sa.Basis.paper())
    law = sa.AdaptiveLaw(1)  # a new law: not in the loop cache
    limits = sa.ActuatorLimits(-2.0, 2.0)
    if build == "closed_loop":
        loop = ctl.closed_loop(plant, law, limits)
    elif build == "ClosedLoop":
        loop = ctl.ClosedLoop(plant, law, limits=limits)
    else:
        loop = ctl.Controller(plant.basis, law, limits=limits)
    assert len(calls) == 1
    assert loop.law is law and loop.limits is limits
    if build != "Controller":
        assert loop.controller.law is law and loop.controller.limits is limits and loop.controller.basis is plant.basis


def test_the_one_check_refuses_what_each_entry_refused():
    plant = sa.Plant(theta=[0.3], b=1.5, basis=sa.Basis.paper())
    for make in (ctl.closed_loop, lambda p, law, lim=None: ctl.ClosedLoop(p, law, limits=lim)):
        with pytest.raises(sa.ParameterTypeError, match="plant: expected a symadapt.Plant"):
            make("plant", sa.AdaptiveLaw(1))
        with pytest.raises(sa.ParameterTypeError, match="law: expected a symadapt.AdaptiveLaw"):
            make(plant, "law")
        with pytest.raises(sa.ShapeError, match=r"law: expected a law for d = 1 .*received a law with d = 2"):
            make(plant, sa.AdaptiveLaw(2))
        with pytest.raises(sa.ParameterTypeError, match="limits: expected a symadapt.ActuatorLimits"):
            make(plant, sa.AdaptiveLaw(1), (-1.0, 1.0))
    # limits that limit nothing are no limits, through either entry
    law = sa.AdaptiveLaw(1)
    assert ctl.closed_loop(plant, law, sa.ActuatorLimits()).limits is None
    assert ctl.ClosedLoop(plant, law, limits=sa.ActuatorLimits()).limits is None


@pytest.mark.parametrize("record", ["metrics", "full"])
def test_simulate_batch_checks_and_warns_once(monkeypatch, record):
    monkeypatch.setattr(gr, "_WARNED", set())
    built = _counting(monkeypatch, SIM, "closed_loop")
    decided = _counting(monkeypatch, SIM, "warn_if_not_c1")
    plant, law = _c2_loop(0.53 if record == "metrics" else 0.54)
    sc = sa.paper_scenario(seed=0, steps=20, amplitude=0.1)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        sa.simulate_batch(plant, law, [sc, sc], [0.0, 0.0, 1.0, 0.0, 0.0], record=record, backend=sa.Backend.CASADI)
    growth = [w for w in rec if issubclass(w.category, GrowthWarning)]
    assert len(growth) == 1 and len(built) == 1 and len(decided) == 1


def test_the_growth_warning_points_at_the_callers_line(monkeypatch):
    monkeypatch.setattr(gr, "_WARNED", set())
    plant, law = _c2_loop(0.56)
    sc = sa.paper_scenario(seed=0, steps=5, amplitude=0.1)
    for i, call in enumerate((
            lambda: sa.simulate(plant, law, sc, [0.0, 0.0, 1.0, 0.0, 0.0]),
            lambda: sa.simulate_batch(plant, law, sc, [0.0, 0.0, 1.0, 0.0, 0.0], record="metrics",
                                      backend=sa.Backend.CASADI))):
        gr._WARNED.clear()
        with pytest.warns(GrowthWarning) as rec:
            call()
        assert [w.filename for w in rec if issubclass(w.category, GrowthWarning)] == [__file__], i


def test_simulate_metrics_checks_and_warns_once(monkeypatch):
    from symadapt import _compiled

    monkeypatch.setattr(gr, "_WARNED", set())
    built = _counting(monkeypatch, SIM, "closed_loop")
    decided = _counting(monkeypatch, SIM, "warn_if_not_c1")
    plant, law = _c2_loop(0.55)
    sc = sa.paper_scenario(seed=0, steps=20, amplitude=0.1)
    inputs = _compiled.BatchInputs(B=1, T=sc.T, signals={k: getattr(sc, k)[None, :] for k in SIM._SIGNALS},
                                   initials=law.check_initial([0.0, 0.0, 1.0, 0.0, 0.0])[None, :],
                                   x0=np.zeros((1, 1)), true_vectors=None)
    request = _compiled.MetricsRequest(tail=0.2, V_rtol=0.0, V_atol=0.0, sample_times=())
    with pytest.warns(GrowthWarning) as rec:
        m = SIM.simulate_metrics(plant, law, inputs, request, backend=sa.Backend.CASADI)
    assert len([w for w in rec if issubclass(w.category, GrowthWarning)]) == 1
    assert len(built) == 1 and len(decided) == 1
    one = sa.simulate(plant, law, sc, [0.0, 0.0, 1.0, 0.0, 0.0])
    assert m.max_abs_u[0] == np.abs(one.u).max()


def test_metrics_are_the_runs_of_simulate_bit_for_bit():
    """``record="metrics"`` on the loop built once: each run's metrics are those of simulate's
    trajectory, exactly (not to a tolerance)."""
    ex = sa.paper_example(steps=60)
    batch = sa.paper_scenarios(range(5), steps=60)
    initials = np.array([[1.5, 0.5, 0.0, 0.0], [-1.0, -2.0, 0.1, 0.2], [0.3, 4.0, 0.0, 0.05],
                         [2.0, 0.7, 0.5, 0.0], [0.0, -0.9, 0.0, 0.0]])
    m = sa.simulate_batch(ex.plant, ex.law, batch, initials, record="metrics", backend=sa.Backend.CASADI)
    full = sa.simulate_batch(ex.plant, ex.law, batch, initials, backend=sa.Backend.CASADI)
    from symadapt.metrics import metrics_from_trajectories

    ref = metrics_from_trajectories(
        estimate=full.estimate, y=full.y, u=full.u, active=full.active, diverged=full.diverged_at, ystar=full.ystar,
        g=batch.g, d=1, k0=m.tail_start, true_param=np.array([*ex.plant.theta, ex.plant.b]),
        true_vectors=np.column_stack([np.tile([*ex.plant.theta, ex.plant.b], (5, 1)), batch.D_bound, batch.eps_bound]))
    for name in RUN_ARRAYS:
        got = getattr(m, name)
        want = ref["diverged" if name == "diverged_at" else name]
        np.testing.assert_array_equal(got, want, err_msg=name)
    for i in range(5):
        one = sa.simulate(ex.plant, ex.law, batch[i], initials[i])
        assert m.max_abs_u[i] == np.abs(one.u).max() and m.max_abs_y[i] == np.abs(one.y).max()
        np.testing.assert_array_equal(m.final_estimate[i], one.estimate[-1])
        assert m.n_active[i] == int(np.sum(one.active != 0))
