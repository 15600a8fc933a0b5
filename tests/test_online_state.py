"""The online objects as long-running state: one behaviour per step on both backends for every
law (random and extreme steps), bounded memory, a lock for two threads, independent copies."""

from __future__ import annotations

import copy
import pickle
import threading
import tracemalloc

import numpy as np
import pytest
from _codegen_support import GCC

import symadapt as sa
from symadapt.baselines.laws import RLS, BoxProjection, FixedDeadZone, NormalizedGradient, SigmaModification

LAWS = {
    "paper": lambda: sa.AdaptiveLaw(1),
    "rls": lambda: RLS(1, forgetting=0.98),
    "gradient": lambda: NormalizedGradient(1),
    "sigma": lambda: SigmaModification(1, sigma=0.01, reference=[0.0, 1.0]),
    "projection": lambda: BoxProjection(1, lower=[-3, 0.5], upper=[3, 8]),
    "fixed-dead-zone": lambda: FixedDeadZone(1, eps_bound=0.5, D_bound=1.0),
}


def _calls(rng, n):
    """n calls (y, ystar_next, g): ordinary values, with extremes mixed in (1e300, 1e-300,
    subnormals, signed zeros, large set-points)."""
    y = rng.normal(size=n)
    ys = rng.normal(size=n)
    g = rng.uniform(0, 2, size=n)
    pick = rng.random(n)
    extreme = np.array([1e300, -1e300, 1e-300, 5e-324, -0.0, 1e154, -1e154, 1e20])
    y[pick < 0.01] = rng.choice(extreme, size=int(np.sum(pick < 0.01)))
    ys[(pick > 0.5) & (pick < 0.505)] = rng.choice(extreme, size=int(np.sum((pick > 0.5) & (pick < 0.505))))
    g[pick > 0.995] = rng.choice([0.0, 1e300, 5e-324], size=int(np.sum(pick > 0.995)))
    return y, ys, g


def _outcome(ctrl, call):
    try:
        return ("u", ctrl.step(*call))
    except sa.ControllerFault as f:
        return ("fault", f.t)


@pytest.mark.slow
@pytest.mark.skipif(GCC is None, reason="no C compiler")
@pytest.mark.parametrize("name", LAWS, ids=list(LAWS))
def test_c_and_casadi_agree_on_every_step(name):
    """1e5 calls per law, random and extreme: the same u, the same faults, the same state."""
    law = LAWS[name]()
    basis = sa.Basis.paper()
    initial = [0.0, 1.0, 0.0, 0.0]
    a = sa.AdaptiveController(basis, law, initial, backend=sa.ControllerBackend.CASADI, history=None)
    b = sa.AdaptiveController(basis, law, initial, backend=sa.ControllerBackend.C, history=None)
    y, ys, g = _calls(np.random.default_rng(abs(hash(name)) % 2**32), 100_000)
    faults = 0
    for k, call in enumerate(zip(y.tolist(), ys.tolist(), g.tolist())):
        oa, ob = _outcome(a, call), _outcome(b, call)
        assert oa[0] == ob[0] and (oa[1] == ob[1] or (oa[1] != oa[1] and ob[1] != ob[1])), (k, call, oa, ob)
        faults += oa[0] == "fault"
        if k % 997 == 0:
            np.testing.assert_array_equal(a.estimate, b.estimate, err_msg=str(k))
    np.testing.assert_array_equal(a.estimate, b.estimate)
    assert a.t == b.t


def test_gradient_overflow_is_one_fault_on_both_backends():
    """The case where the backends used to differ: ||chi||^2 overflows (1e300 squared)."""
    backends = [sa.ControllerBackend.CASADI] + ([sa.ControllerBackend.C] if GCC else [])
    for backend in backends:
        ctrl = sa.AdaptiveController(sa.Basis.paper(), NormalizedGradient(1), [0.0, 1.0, 0.0, 0.0], backend=backend)
        ctrl.step(0.0, 1.0, 0.0)
        ctrl.step(0.0, 1e300, 0.0)  # u_1 = 1e300, finite
        before = ctrl.estimate.copy()
        with pytest.raises(sa.ControllerFault):
            ctrl.step(0.0, 1.0, 0.0)  # chi_1 holds u_1 = 1e300: norm2 = inf
        assert ctrl.t == 1
        np.testing.assert_array_equal(ctrl.estimate, before)


@pytest.mark.slow
def test_memory_is_flat_over_1e5_steps():
    """The default history is bounded: after it fills, stepping allocates nothing that stays."""
    ex = sa.paper_example(steps=10)
    ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial, history=2000)
    rng = np.random.default_rng(0)
    v = rng.uniform(-0.5, 0.5, 100_000).tolist()
    ystar = [1.0 if (t // 50) % 2 else -1.0 for t in range(100_000)]
    y = 0.0

    def steps(ts):  # the loop with the plant (3) of Section 5, stepped by hand
        nonlocal y
        for t in ts:
            u = ctrl.step(y, ystar[t], 0.5)
            y = -0.5 * y ** 3 / (1 + y ** 2) + 4.0 * u + v[t]

    steps(range(5000))
    tracemalloc.start()
    try:
        base = tracemalloc.take_snapshot()
        steps(range(5000, 100_000))
        grown = sum(s.size_diff for s in tracemalloc.take_snapshot().compare_to(base, "filename"))
    finally:
        tracemalloc.stop()
    assert ctrl.t == 99_999 and ctrl.history().t.size == 2000
    assert grown < 64 * 1024, f"{grown} bytes kept over 95 000 steps"


def test_two_threads_stepping_one_controller_keep_a_consistent_record(example):
    ctrl = sa.AdaptiveController(example.plant.basis, example.law, example.initial, history="all")
    n = 3000
    errors = []

    def work(seed):
        rng = np.random.default_rng(seed)
        try:
            for y in (1.0 + 0.2 * rng.standard_normal(n)).tolist():  # outputs near the set-point
                ctrl.step(y, 1.0, 0.5)
        except Exception as exc:  # noqa: BLE001 - reported by the assertion below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(s,)) for s in (1, 2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    h = ctrl.history()
    assert ctrl.t == 2 * n - 1
    np.testing.assert_array_equal(h.t, np.arange(2 * n))
    # the record is one sequential run: the estimator over it gives its estimates
    off = sa.estimate_offline(example.plant.basis, example.law, h.y, h.u, h.g, example.initial)
    np.testing.assert_array_equal(off.estimate, h.estimate)


@pytest.mark.parametrize("make", [copy.copy, copy.deepcopy, lambda c: pickle.loads(pickle.dumps(c))],
                         ids=["copy", "deepcopy", "pickle"])
def test_copies_are_independent_controllers_in_the_same_state(example, make):
    sc = example.scenario
    ctrl = sa.AdaptiveController(example.plant.basis, example.law, example.initial, u_limits=(-2.0, 2.0))
    r = sa.simulate(example.plant, example.law, sc, example.initial, u_limits=(-2.0, 2.0))
    calls = list(zip(r.y, r.ystar_next, r.g))
    for c in calls[:50]:
        ctrl.step(*c)
    twin = make(ctrl)
    assert twin.limits == ctrl.limits and twin.t == ctrl.t
    np.testing.assert_array_equal(twin.estimate, ctrl.estimate)
    rest_twin = [twin.step(*c) for c in calls[50:]]
    np.testing.assert_array_equal(rest_twin, r.u[50:])
    assert ctrl.t == 49  # the original did not move
    np.testing.assert_array_equal([ctrl.step(*c) for c in calls[50:]], r.u[50:])
    np.testing.assert_array_equal(twin.history().estimate, ctrl.history().estimate)
