"""simulate vs simulate_batch (compiled and CasADi fallback) vs python-control interop."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import symadapt as sa
from symadapt import _compiled

SIM = importlib.import_module("symadapt.simulation")

# The compiled path must agree with simulate to this tolerance run by run (issue spec);
# in practice it agrees bitwise because both evaluate the same expression graph.
AGREE = 1e-12

FIELDS = ("y", "u", "estimate", "gamma", "ebar", "f0", "D0")


def _assert_same(batch_run, single, tol=AGREE):
    assert batch_run.diverged_at == single.diverged_at
    for name in FIELDS:
        a, b = getattr(batch_run, name), getattr(single, name)
        assert a.shape == b.shape, name
        np.testing.assert_allclose(a, b, rtol=tol, atol=tol, equal_nan=True, err_msg=name)
    np.testing.assert_array_equal(batch_run.active, single.active)


@pytest.fixture(scope="module")
def runs():
    ex = sa.paper_example(seed=0, steps=150)
    scenarios = [sa.paper_scenario(seed=s, steps=150) for s in range(9)]
    rng = np.random.default_rng(0)
    initials = np.column_stack([rng.uniform(-2, 2, 9), rng.choice([-1, 1], 9) * rng.uniform(0.2, 6, 9),
                                rng.uniform(0, 1, 9), rng.uniform(0, 1, 9)])
    singles = [sa.simulate(ex.plant, ex.law, sc, p0) for sc, p0 in zip(scenarios, initials)]
    return ex, scenarios, initials, singles


def test_compiled_batch_equals_simulate(runs):
    ex, scenarios, initials, singles = runs
    b = sa.simulate_batch(ex.plant, ex.law, scenarios, initials, backend=sa.Backend.COMPILED)
    assert b.backend is sa.Backend.COMPILED and b.B == 9 and b.estimate.shape == (9, 151, 4)
    for i, single in enumerate(singles):
        _assert_same(b.run(i), single)
        np.testing.assert_allclose(b.V[i], single.V, rtol=AGREE)


def test_fallback_equals_simulate(runs):
    ex, scenarios, initials, singles = runs
    b = sa.simulate_batch(ex.plant, ex.law, scenarios, initials, backend=sa.Backend.CASADI, chunk_size=4)
    assert b.backend is sa.Backend.CASADI
    for i, single in enumerate(singles):
        _assert_same(b.run(i), single)


def test_bitwise_across_threads_and_chunks(runs):
    ex, scenarios, initials, _ = runs
    ref = sa.simulate_batch(ex.plant, ex.law, scenarios, initials, threads=1, chunk_size=9)
    for threads, chunk in [(2, 1), (2, 4), (1, 2), (3, 5)]:
        b = sa.simulate_batch(ex.plant, ex.law, scenarios, initials, threads=threads, chunk_size=chunk)
        for name in FIELDS + ("active", "diverged_at"):
            assert np.array_equal(getattr(ref, name), getattr(b, name), equal_nan=True), (threads, chunk, name)


def test_scenario_batch_input(runs):
    ex, scenarios, initials, singles = runs
    batch = sa.ScenarioBatch.from_scenarios(scenarios)
    assert len(batch) == 9 and batch.T == 150 and batch.bounds_known
    np.testing.assert_array_equal(batch[4].v, scenarios[4].v)
    a = sa.simulate_batch(ex.plant, ex.law, batch, initials)
    b = sa.simulate_batch(ex.plant, ex.law, scenarios, initials)
    assert np.array_equal(a.estimate, b.estimate) and np.array_equal(a.V, b.V)
    assert a.b.shape == (9, 151) and np.array_equal(a.theta[..., 0], a.estimate[..., 0])
    assert np.array_equal(a.eps, a.estimate[..., 3]) and np.array_equal(a.D, a.estimate[..., 2])
    _assert_same(a.run(6), singles[6])
    seeds = sa.paper_scenarios(range(3), steps=150)
    np.testing.assert_array_equal(seeds.Delta[2], sa.paper_scenario(seed=2, steps=150).Delta)


def test_progress_and_npz(runs, capsys, tmp_path):
    ex, scenarios, initials, _ = runs
    for backend in (sa.Backend.COMPILED, sa.Backend.CASADI):
        b = sa.simulate_batch(ex.plant, ex.law, scenarios, initials, backend=backend, chunk_size=3, progress=True)
        err = capsys.readouterr().err
        assert "9/9 runs" in err and "steps/s" in err
    data = np.load(b.to_npz(tmp_path / "b.npz"))
    np.testing.assert_array_equal(data["estimate"], b.estimate)
    np.testing.assert_array_equal(data["V"], b.V)


def test_broadcasting_one_scenario_many_initials(runs):
    ex, scenarios, initials, _ = runs
    b = sa.simulate_batch(ex.plant, ex.law, scenarios[0], initials)
    for i in (0, 4, 8):
        _assert_same(b.run(i), sa.simulate(ex.plant, ex.law, scenarios[0], initials[i]))
    b2 = sa.simulate_batch(ex.plant, ex.law, scenarios, ex.initial)
    _assert_same(b2.run(3), sa.simulate(ex.plant, ex.law, scenarios[3], ex.initial))


def test_no_compiler_falls_back_with_notice(runs, monkeypatch):
    ex, scenarios, initials, singles = runs
    monkeypatch.setattr(_compiled, "find_compiler", lambda: None)
    monkeypatch.setattr(SIM, "_COMPILED_CACHE", {})
    with pytest.warns(sa.CompilerWarning, match="no working C compiler") as record:
        b = sa.simulate_batch(ex.plant, ex.law, scenarios[:2], initials[:2])
    assert b.backend is sa.Backend.CASADI
    assert len(record) == 1 and len(str(record[0].message).splitlines()) == 1
    _assert_same(b.run(1), singles[1])
    with pytest.raises(sa.CompilerUnavailable):
        sa.simulate_batch(ex.plant, ex.law, scenarios[:2], initials[:2], backend=sa.Backend.COMPILED)


def test_compile_cache_reused(tmp_path, monkeypatch, runs):
    ex, scenarios, initials, _ = runs
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(SIM, "_COMPILED_CACHE", {})
    _compiled._load.cache_clear()
    sa.simulate_batch(ex.plant, ex.law, scenarios[:1], initials[:1], backend=sa.Backend.COMPILED)
    libs = list(tmp_path.glob("closed_loop_*.so"))
    assert len(libs) == 1
    mtime = libs[0].stat().st_mtime_ns
    _compiled._load.cache_clear()
    sa.simulate_batch(ex.plant, ex.law, scenarios[:1], initials[:1], backend=sa.Backend.COMPILED)
    assert libs[0].stat().st_mtime_ns == mtime and len(list(tmp_path.glob("*.so"))) == 1


def _diverging_setup():
    """A cubic-growth plant (violates (5)) driven hard: the state overflows to inf."""
    basis = sa.Basis.polynomial(3)  # phi = [y, y^2, y^3]
    plant = sa.Plant(theta=[0.0, 0.0, 3.0], b=1.0, basis=basis)
    law = sa.AdaptiveLaw(3, variant=sa.Variant.PRINTED_DEAD_ZONE)
    T = 60
    sc = sa.Scenario(ystar=np.full(T + 1, 2.0), v=np.full(T + 1, 0.5), Delta=np.zeros(T + 1),
                     g=np.ones(T + 1), eps_bound=0.5, D_bound=0.0)
    return plant, law, sc, np.array([0.0, 0.0, 0.0, 0.1, 0.0, 0.0])


def test_divergence_stops_cleanly_and_says_where():
    plant, law, sc, p0 = _diverging_setup()
    r = sa.simulate(plant, law, sc, p0)
    assert r.diverged_at is not None and 0 < r.diverged_at <= sc.T
    assert r.y.shape[0] == r.diverged_at and np.all(np.isfinite(r.estimate))
    assert f"diverged at step {r.diverged_at}" in r.status
    b = sa.simulate_batch(plant, law, [sc, sc], np.stack([p0, p0]))
    assert b.diverged_at.tolist() == [r.diverged_at] * 2
    assert np.all(np.isnan(b.y[0, r.diverged_at:]))
    _assert_same(b.run(0), r)
    bf = sa.simulate_batch(plant, law, sc, p0, backend=sa.Backend.CASADI)
    _assert_same(bf.run(0), r)


def test_results_save_csv_npz(tmp_path, example):
    r = sa.simulate(example.plant, example.law, example.scenario, example.initial)
    csv_path = r.to_csv(tmp_path / "t.csv")
    lines = csv_path.read_text().splitlines()
    assert lines[0].split(",")[:6] == ["t", "y", "u", "ystar", "e", "g"] and len(lines) == 102
    data = np.load(r.to_npz(tmp_path / "t.npz"))
    np.testing.assert_array_equal(data["estimate"], r.estimate)
    assert int(data["d"]) == 1


def test_interop_reproduces_simulate(example):
    import control

    from symadapt import interop

    r = sa.simulate(example.plant, example.law, example.scenario, example.initial)
    resp = interop.response(example.plant, example.law, example.scenario, example.initial)
    assert resp.outputs.shape == (6, 101)
    np.testing.assert_allclose(resp.outputs[0], r.y, rtol=AGREE, atol=AGREE)
    np.testing.assert_allclose(resp.outputs[1], r.u, rtol=AGREE, atol=AGREE)
    np.testing.assert_allclose(resp.outputs[2:].T, r.estimate, rtol=AGREE, atol=AGREE)
    sys = interop.to_nlsys(example.plant, example.law)
    assert isinstance(sys, control.NonlinearIOSystem) and sys.dt == 1
    # plant and controller as separate systems, connected by python-control
    ic = interop.interconnected(example.plant, example.law)
    ri = control.input_output_response(
        ic, T=np.arange(101), U=interop.interconnected_inputs(example.scenario),
        X0=interop.interconnected_initial_state(example.plant, example.law, example.initial))
    np.testing.assert_allclose(ri.outputs[0], r.y, rtol=AGREE, atol=AGREE)
    np.testing.assert_allclose(ri.outputs[2:].T, r.estimate, rtol=AGREE, atol=AGREE)


def test_two_past_outputs_and_mismatched_true_f():
    """N = 2 and a true f != theta^T phi (Delta_t from the mismatch (4))."""
    basis = sa.Basis.linear(2)
    plant = sa.Plant(theta=[0.3, -0.2], b=-1.5, basis=basis,
                     true_f=lambda x: 0.3 * x[0] - 0.2 * x[1] + 0.05 * np.sin(1.0) * x[0] / (1 + x[0] ** 2))
    law = sa.AdaptiveLaw(2)
    T = 80
    sc = sa.Scenario(ystar=np.ones(T + 1), v=sa.signals.prbs(T + 1, amplitude=0.1, seed=1),
                     Delta=np.zeros(T + 1), g=np.ones(T + 1))
    p0 = [0.0, 0.0, 1.0, 0.0, 0.0]
    r = sa.simulate(plant, law, sc, p0, x0=[0.5, -0.5])
    assert r.V is None and r.diverged_at is None and r.y[0] == 0.5
    b = sa.simulate_batch(plant, law, sc, p0, x0=[0.5, -0.5])
    _assert_same(b.run(0), r)
    from symadapt import interop

    resp = interop.response(plant, law, sc, p0, x0=[0.5, -0.5])
    np.testing.assert_allclose(resp.outputs[0], r.y, rtol=AGREE, atol=AGREE)


def test_t0_conventions(example):
    """No update at t = 0: nominal gain, f0 = 0, inactive, D0(0) = eps_0 + D_0 g_0, ebar NaN."""
    p0 = np.array([1.5, 0.5, 0.2, 0.1])
    r = sa.simulate(example.plant, example.law, example.scenario, p0)
    assert r.gamma[0] == example.law.gain.nominal and r.f0[0] == 0.0 and not r.active[0]
    assert r.D0[0] == 0.1 + 0.2 * example.scenario.g[0] and np.isnan(r.ebar[0])
    assert r.u[0] == (example.scenario.ystar[0] - 1.5 * example.plant.basis([0.0])[0]) / 0.5  # (11) at t = 0
    np.testing.assert_array_equal(r.estimate[0], p0)
    b = sa.simulate_batch(example.plant, example.law, example.scenario, p0)
    _assert_same(b.run(0), r, tol=0.0)


def test_interop_with_baseline_laws(example):
    """Comparison laws (longer state, other controllers) export to python-control too."""
    import control

    from symadapt import interop
    from symadapt.baselines import RLS, design_controller
    from symadapt.baselines.linearized import Design

    for law in (RLS(1), design_controller(Design.LQR_INTEGRAL, example.plant, y_op=1.0)):
        r = sa.simulate(example.plant, law, example.scenario, example.initial)
        resp = interop.response(example.plant, law, example.scenario, example.initial)
        np.testing.assert_allclose(resp.outputs[0], r.y, rtol=AGREE, atol=AGREE)
        np.testing.assert_allclose(resp.outputs[2:].T, r.estimate, rtol=AGREE, atol=AGREE)
        ic = interop.interconnected(example.plant, law)
        ri = control.input_output_response(
            ic, T=np.arange(101), U=interop.interconnected_inputs(example.scenario),
            X0=interop.interconnected_initial_state(example.plant, law, example.initial))
        np.testing.assert_allclose(ri.outputs[1], r.u, rtol=AGREE, atol=AGREE)
