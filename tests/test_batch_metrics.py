"""simulate_batch(record=...): full, a subset of signals, or metrics streamed in C.

Every mode, backend, thread count and chunk size gives the bits of ``simulate``; every
metric the bits of its numpy definition (symadapt.metrics.metrics_from_trajectories).
"""

from __future__ import annotations

import numpy as np
import pytest

import symadapt as sa
from symadapt.metrics import RUN_ARRAYS, metrics_from_trajectories

FIELDS = ("y", "u", "estimate", "gamma", "ebar", "f0", "D0", "active")


def _equal(a, b):
    return a is None and b is None or np.array_equal(a, b, equal_nan=True)


@pytest.fixture(scope="module")
def seeds300():
    ex = sa.paper_example(seed=0, steps=200)
    scenarios = sa.paper_scenarios(range(300), steps=200)
    singles = [sa.simulate(ex.plant, ex.law, scenarios[i], ex.initial) for i in range(300)]
    return ex, scenarios, singles


@pytest.fixture(scope="module")
def listed(seeds300):
    ex, scenarios, _ = seeds300
    return ex, list(scenarios)


def _reference(plant, law, batch, **kw):
    """The numpy definition of the metrics, on the arrays of a full BatchResult."""
    B, T = batch.B, batch.T
    sc = batch.scenarios
    true = batch.true_vectors
    return metrics_from_trajectories(
        estimate=batch.estimate, y=batch.y, u=batch.u, active=batch.active, diverged=batch.diverged_at,
        ystar=np.broadcast_to(batch.ystar, (B, T + 1)), g=sc.g[batch.scenario_index], d=law.d,
        true_param=np.concatenate([plant.theta, [plant.b]]), true_vectors=true, **kw)


def _same_metrics(m, ref):
    for name in RUN_ARRAYS:
        key = "diverged" if name == "diverged_at" else name
        assert _equal(getattr(m, name), ref[key]), name
    if m.samples:
        for k in ("y", "u", "estimate"):
            assert _equal(m.samples[k], ref[f"sample_{k}"]), k


def test_300_seeds_bit_for_bit_in_every_mode(seeds300):
    """paper_example, T = 200, 300 seeds: the batch in every record mode, backend, thread count
    and chunk size holds exactly the bits of simulate."""
    ex, scenarios, singles = seeds300
    full = sa.simulate_batch(ex.plant, ex.law, scenarios, ex.initial, backend=sa.Backend.COMPILED)
    for i, one in enumerate(singles):
        run = full.run(i)
        assert run.diverged_at == one.diverged_at
        for k in FIELDS:
            assert np.array_equal(getattr(run, k), getattr(one, k), equal_nan=True), (i, k)
    variants = [dict(threads=2, chunk_size=7), dict(threads=1, chunk_size=300), dict(threads=3, chunk_size=33),
                dict(backend=sa.Backend.CASADI, chunk_size=128)]
    for kw in variants:
        other = sa.simulate_batch(ex.plant, ex.law, scenarios, ex.initial, **kw)
        for k in FIELDS + ("diverged_at",):
            assert np.array_equal(getattr(other, k), getattr(full, k), equal_nan=True), (kw, k)
        sub = sa.simulate_batch(ex.plant, ex.law, scenarios, ex.initial, record=("y", "u", "b"), **kw)
        assert np.array_equal(sub.y, full.y) and np.array_equal(sub.u, full.u) and np.array_equal(sub.b, full.b)
    ref = _reference(ex.plant, ex.law, full, k0=181, sample_times=(0, 7, 200))
    for kw in [{}] + variants:
        m = sa.simulate_batch(ex.plant, ex.law, scenarios, ex.initial, record="metrics", tail=0.1,
                              samples=[0, 7, 200], **kw)
        _same_metrics(m, ref)
    # the metrics are the quantities one would compute from simulate's result
    m = sa.simulate_batch(ex.plant, ex.law, scenarios, ex.initial, record="metrics")
    for i in (0, 14, 299):
        one = singles[i]
        assert m.max_abs_u[i] == np.abs(one.u).max() and m.min_abs_b[i] == np.abs(one.b).min()
        assert m.rms_e[i] == np.sqrt(np.mean(one.e[1:] ** 2))
        assert m.V_increases[i] == one.V_increases() and m.n_active[i] == one.active.sum()
        assert m.tail_max_abs_e[i] == np.abs(one.e[161:]).max()  # tail 0.2 of T = 200: t = 161..200
        np.testing.assert_array_equal(m.final_estimate[i], one.estimate[-1])


def _diverging():
    """Runs that stop at different steps (a printed law on a cubic plant, and a singular u_0)."""
    basis = sa.Basis.polynomial(3)
    plant = sa.Plant(theta=[0.0, 0.0, 3.0], b=1.0, basis=basis)
    law = sa.AdaptiveLaw(3, variant=sa.Variant.PRINTED_DEAD_ZONE)
    T = 60
    rng = np.random.default_rng(3)
    scs = [sa.Scenario(ystar=np.full(T + 1, y), v=rng.uniform(-0.5, 0.5, T + 1), Delta=np.zeros(T + 1),
                       g=np.ones(T + 1), eps_bound=0.5, D_bound=0.0) for y in np.linspace(0.05, 2.0, 11)]
    init = np.tile([0.0, 0.0, 0.0, 0.1, 0.0, 0.0], (11, 1))
    return plant, law, scs, init


def test_metrics_of_runs_that_stop():
    plant, law, scs, init = _diverging()
    full = sa.simulate_batch(plant, law, scs, init)
    stops = full.diverged_at
    assert (stops > 0).sum() >= 3 and len(set(stops.tolist())) >= 3, stops
    for kw in (dict(tail=0.5), dict(tail=1.0, V_rtol=1e-9, V_atol=1e-12), dict(samples=range(0, 61, 5))):
        m = sa.simulate_batch(plant, law, scs, init, record="metrics", **kw)
        request = dict(k0=61 - max(1, int(np.ceil(kw.get("tail", 0.2) * 60))), V_rtol=kw.get("V_rtol", 0.0),
                       V_atol=kw.get("V_atol", 0.0), sample_times=tuple(kw.get("samples", ())))
        _same_metrics(m, _reference(plant, law, full, **request))
        _same_metrics(sa.simulate_batch(plant, law, scs, init, record="metrics", backend=sa.Backend.CASADI, **kw),
                      _reference(plant, law, full, **request))
        assert np.all(np.isnan(m.rms_e[stops >= 0])) and np.all(np.isfinite(m.rms_e[stops < 0]))
    # a singular u_0 (b_0 = 0 refused by check_initial for the paper's law; here u_0 = inf): stops at 0
    sc = sa.Scenario(ystar=np.full(61, 1e308), v=np.zeros(61), Delta=np.zeros(61), g=np.ones(61))
    m = sa.simulate_batch(plant, law, sc, [0.0, 0.0, 0.0, 1e-10, 0.0, 0.0], record="metrics")
    assert m.diverged_at.tolist() == [0] and np.isnan(m.max_abs_e[0]) and m.n_active[0] == 0
    assert m.V_increases is None and m.tail_ratio_true is None  # no bounds
    assert np.all(np.isnan(m.final_estimate))


def test_subset_record(listed):
    ex, scenarios = listed
    full = sa.simulate_batch(ex.plant, ex.law, scenarios[:40], ex.initial)
    sub = sa.simulate_batch(ex.plant, ex.law, scenarios[:40], ex.initial, record=("u", "eps", "theta", "u"))
    assert sub.recorded == ("u", "eps", "theta") and sub.y is None and sub.estimate is None and sub.e is None
    assert np.array_equal(sub.u, full.u) and np.array_equal(sub.eps, full.eps)
    assert np.array_equal(sub.theta, full.theta) and sub.b is None and sub.V is None
    assert sub.B == 40 and sub.T == 200 and np.array_equal(sub.diverged_at, full.diverged_at)
    with pytest.raises(sa.ValidationError, match="record: expected a batch recorded with record='full'"):
        sub.run(0)
    two = sa.simulate_batch(ex.plant, ex.law, scenarios[:40], ex.initial, record=["estimate", "gamma"])
    assert np.array_equal(two.estimate, full.estimate) and np.array_equal(two.b, full.b) and two.f0 is None


def test_out_buffers_are_reused(listed, tmp_path):
    ex, scenarios = listed
    first = sa.simulate_batch(ex.plant, ex.law, scenarios[:50], ex.initial)
    keep = first.estimate.copy()
    again = sa.simulate_batch(ex.plant, ex.law, scenarios[50:100], ex.initial, out=first)
    assert again.estimate is first.estimate and again.y is first.y
    assert np.array_equal(again.estimate, sa.simulate_batch(ex.plant, ex.law, scenarios[50:100], ex.initial).estimate)
    assert not np.array_equal(keep, again.estimate)
    m = sa.simulate_batch(ex.plant, ex.law, scenarios[:50], ex.initial, record="metrics")
    m2 = sa.simulate_batch(ex.plant, ex.law, scenarios[:50], ex.initial, record="metrics", out=m,
                           backend=sa.Backend.CASADI)
    assert m2.rms_e is m.rms_e and m2.backend is sa.Backend.CASADI
    data = np.load(m2.to_npz(tmp_path / "m.npz"))
    np.testing.assert_array_equal(data["rms_e"], m.rms_e)
    sub = sa.simulate_batch(ex.plant, ex.law, scenarios[:50], ex.initial, record=("y",))
    sa.simulate_batch(ex.plant, ex.law, scenarios[:50], ex.initial, record=("y",), out=sub)
    with pytest.raises(sa.ValidationError, match="out: expected a batch recorded with record=\\('y', 'u'\\)"):
        sa.simulate_batch(ex.plant, ex.law, scenarios[:50], ex.initial, record=("y", "u"), out=sub)
    with pytest.raises(sa.ShapeError, match=r"out\.y: expected shape \(49, 201\)"):
        sa.simulate_batch(ex.plant, ex.law, scenarios[:49], ex.initial, out=first)
    with pytest.raises(sa.ParameterTypeError, match="out: expected a BatchMetrics"):
        sa.simulate_batch(ex.plant, ex.law, scenarios[:50], ex.initial, record="metrics", out=first)
    with pytest.raises(sa.ParameterTypeError, match="out: expected a BatchResult"):
        sa.simulate_batch(ex.plant, ex.law, scenarios[:50], ex.initial, out=m)


def test_bad_record_options_name_the_parameter(example):
    p, law, sc, p0 = example.plant, example.law, example.scenario, example.initial
    with pytest.raises(sa.ValidationError, match="record: expected 'full', 'metrics' or names among y, u"):
        sa.simulate_batch(p, law, sc, p0, record="fulll")
    with pytest.raises(sa.ParameterTypeError, match="record: expected 'full', 'metrics' or a sequence"):
        sa.simulate_batch(p, law, sc, p0, record=3)
    with pytest.raises(sa.ParameterTypeError, match="record: expected"):
        sa.simulate_batch(p, law, sc, p0, record=())
    with pytest.raises(sa.ValidationError, match="tail: expected an option of record='metrics' only"):
        sa.simulate_batch(p, law, sc, p0, tail=0.5)
    with pytest.raises(sa.ValidationError, match=r"tail: expected a fraction of the horizon in \(0, 1\]"):
        sa.simulate_batch(p, law, sc, p0, record="metrics", tail=0.0)
    with pytest.raises(sa.ValidationError, match="V_atol: expected a non-negative tolerance"):
        sa.simulate_batch(p, law, sc, p0, record="metrics", V_atol=-1.0)
    with pytest.raises(sa.ValidationError, match="samples: expected times in 0..T = 0..100"):
        sa.simulate_batch(p, law, sc, p0, record="metrics", samples=[0, 101])
    with pytest.raises(sa.ParameterTypeError, match="samples: expected a sequence of integer times"):
        sa.simulate_batch(p, law, sc, p0, record="metrics", samples=[0.5])


def test_tail_window_definition():
    req = sa._compiled.MetricsRequest
    assert req(tail=0.2).tail_start(1000) == 801 and req(tail=0.2).tail_start(80) == 65
    assert req(tail=1.0).tail_start(50) == 1 and req(tail=1e-9).tail_start(50) == 50


def test_arrays_reaching_c_are_checked(example):
    from symadapt._compiled import BatchInputs, MetricsRequest
    from symadapt.simulation import simulate_metrics

    n = example.scenario.T + 1
    good = dict(ystar=example.scenario.ystar[None, :], v=example.scenario.v[None, :],
                Delta=example.scenario.Delta[None, :], g=example.scenario.g[None, :])
    init = np.array([example.initial])

    def run(**changes):
        sig = dict(good, **changes.pop("signals", {}))
        inputs = BatchInputs(B=1, T=n - 1, signals=sig, initials=changes.get("initials", init),
                             x0=changes.get("x0", np.zeros((1, 1))))
        return simulate_metrics(example.plant, example.law, inputs, MetricsRequest(), backend=sa.Backend.COMPILED)

    assert run().diverged_at.tolist() == [-1]
    with pytest.raises(sa.ShapeError, match="v: expected shape"):
        run(signals=dict(v=example.scenario.v[None, :-1]))
    with pytest.raises(sa.ParameterTypeError, match="g: expected a float64 numpy array"):
        run(signals=dict(g=example.scenario.g[None, :].astype(np.float32)))
    with pytest.raises(sa.ShapeError, match="ystar: expected an aligned array with non-negative strides"):
        run(signals=dict(ystar=example.scenario.ystar[None, ::-1]))
    with pytest.raises(sa.ShapeError, match="initials: expected a C-contiguous"):
        run(initials=np.asfortranarray(np.tile(example.initial, (2, 1)))[:1])
    with pytest.raises(sa.ShapeError, match=r"x0: expected shape \(1, 1\)"):
        run(x0=np.zeros((1, 2)))
    # a time-major signal (its transpose seen as runs x time) reads as the row-major one
    v2 = np.ascontiguousarray(np.stack([example.scenario.v, example.scenario.v]).T)
    inputs = BatchInputs(B=2, T=n - 1, signals=dict(good, v=v2.T), initials=init, x0=np.zeros((1, 1)))
    m = simulate_metrics(example.plant, example.law, inputs, MetricsRequest())
    assert m.rms_e[0] == m.rms_e[1] == run().rms_e[0]
