"""Actuator limits: u_t = clip(u of (11), lo, hi) with |u_t - u_{t-1}| <= du_max.

The limited value is the one applied and the one the estimator learns from (chi_t holds
it); simulate, simulate_batch (both backends), the online controller (both backends) and
the generated C give the same bits.
"""

from __future__ import annotations

import numpy as np
import pytest
from _codegen_support import GCC

import symadapt as sa

LIMITS = [dict(u_limits=(-0.3, 0.45)), dict(du_max=0.05), dict(u_limits=(-0.3, 0.45), du_max=0.05)]
IDS = ["saturation", "rate", "both"]


@pytest.fixture(scope="module")
def ex():
    return sa.paper_example(seed=2, steps=300)


def _check_limits(u, u_limits=None, du_max=None):
    if u_limits is not None:
        assert u.min() >= u_limits[0] and u.max() <= u_limits[1]
    if du_max is not None:
        assert np.max(np.abs(np.diff(u))) <= du_max * (1 + 1e-15)


@pytest.mark.parametrize("kw", LIMITS, ids=IDS)
def test_simulate_applies_the_limits_and_learns_from_them(ex, kw):
    free = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial, **kw)
    assert r.diverged_at is None
    _check_limits(r.u, **kw)
    assert not np.array_equal(r.u, free.u)  # the limits were reached
    if "u_limits" in kw:
        assert np.any(r.u == kw["u_limits"][1]) or np.any(r.u == kw["u_limits"][0])
    # the estimates are those of the estimator fed the applied input
    off = sa.estimate_offline(ex.plant.basis, ex.law, r.y, r.u, r.g, ex.initial)
    np.testing.assert_array_equal(off.estimate, r.estimate)


@pytest.mark.parametrize("kw", LIMITS, ids=IDS)
def test_batch_equals_simulate(ex, kw):
    scs = sa.paper_scenarios(range(3), steps=300)
    singles = [sa.simulate(ex.plant, ex.law, s, ex.initial, **kw) for s in scs]
    for backend in (sa.Backend.COMPILED, sa.Backend.CASADI):
        batch = sa.simulate_batch(ex.plant, ex.law, scs, ex.initial, backend=backend, **kw)
        for i, one in enumerate(singles):
            run = batch.run(i)
            for k in ("y", "u", "estimate", "gamma", "ebar"):
                np.testing.assert_array_equal(getattr(run, k), getattr(one, k), err_msg=(backend, i, k))
        m = sa.simulate_batch(ex.plant, ex.law, scs, ex.initial, backend=backend, record="metrics", **kw)
        np.testing.assert_array_equal(m.max_abs_u, [np.max(np.abs(s.u)) for s in singles])


@pytest.mark.parametrize("backend", [sa.ControllerBackend.CASADI,
                                     pytest.param(sa.ControllerBackend.C,
                                                  marks=pytest.mark.skipif(GCC is None, reason="no C compiler"))])
@pytest.mark.parametrize("kw", LIMITS, ids=IDS)
def test_online_controller_equals_simulate(ex, kw, backend):
    r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial, **kw)
    ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial, backend=backend, **kw)
    u = [ctrl.step(y, ysn, g) for y, ysn, g in zip(r.y, r.ystar_next, r.g)]
    np.testing.assert_array_equal(u, r.u)
    np.testing.assert_array_equal(ctrl.history().estimate, r.estimate)
    assert ctrl.limits is not None and ctrl.limits.limited


def test_a_clip_keeps_an_undefined_control_undefined():
    """A NaN control (the singular control of b_t = 0) stays NaN through the limits, so the
    loop still stops on it; finite and infinite values are clipped."""
    import casadi as cs

    u, up = cs.SX.sym("u"), cs.SX.sym("up")
    for lim in (sa.ActuatorLimits(-1.0, 1.0), sa.ActuatorLimits(du_max=0.1), sa.ActuatorLimits(-1.0, 1.0, 0.1)):
        f = cs.Function("f", [u, up], [lim.apply(u, up)])
        assert np.isnan(float(f(np.nan, 0.0)))
        assert float(f(np.inf, 0.0)) == (0.1 if np.isfinite(lim.du_max) else 1.0)
        assert float(f(-0.05, 0.0)) == -0.05


@pytest.mark.parametrize("kw,name", [
    (dict(u_limits=(1.0, -1.0)), "u_limits"),
    (dict(u_limits=(0.0, 0.0)), "u_limits"),
    (dict(u_limits=(float("nan"), 1.0)), "u_limits"),
    (dict(u_limits=(0.0,)), "u_limits"),
    (dict(u_limits="wide"), "u_limits"),
    (dict(du_max=0.0), "du_max"),
    (dict(du_max=-1.0), "du_max"),
    (dict(du_max="fast"), "du_max"),
])
def test_bad_limits_are_typed(ex, kw, name):
    for call in (lambda: sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial, **kw),
                 lambda: sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial, **kw)):
        with pytest.raises(sa.SymadaptError) as exc:
            call()
        assert exc.value.parameter == name, exc.value


@pytest.mark.skipif(GCC is None, reason="no C compiler")
def test_generated_controller_applies_the_limits(ex, tmp_path):
    """The generated controller C (What.CONTROLLER with limits) runs the loop of simulate."""
    lim = sa.ActuatorLimits(-0.3, 0.45, 0.05)
    code = sa.codegen.generate(tmp_path / "c", what=sa.codegen.What.CONTROLLER, basis=ex.plant.basis, law=ex.law,
                               limits=lim)
    assert code.limits == lim
    assert "limits" in (tmp_path / "c" / "README.md").read_text().lower()
    r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial, u_limits=(-0.3, 0.45), du_max=0.05)
    # the C backend of the online controller compiles the same generated controller
    ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial, backend=sa.ControllerBackend.C,
                                 u_limits=(-0.3, 0.45), du_max=0.05)
    np.testing.assert_array_equal([ctrl.step(*a) for a in zip(r.y, r.ystar_next, r.g)], r.u)
    with pytest.raises(sa.ValidationError) as exc:
        sa.codegen.generate(tmp_path / "u", what=sa.codegen.What.UPDATE, law=ex.law, limits=lim)
    assert exc.value.parameter == "limits"


def test_controller_11_proves_the_limited_control_and_refutes_a_wrong_clip(monkeypatch):
    """controller-11 with limits: (ii') u_t = clip((11), L_t, H_t) is proved on the Controller's graph;
    a controller that forgets the lower bound and the rate limit is refuted, re-checked in double."""
    import casadi as cs

    from proofs_checks.evidence import Verdict
    from proofs_checks.guard import LIMITS, check_guard

    ok = check_guard(sa.AdaptiveLaw(1))
    assert ok.verdict is Verdict.PROVED and "clip((11), L_t, H_t)" in ok.detail and "12 queries" in ok.detail
    monkeypatch.setattr(sa.ActuatorLimits, "apply", lambda self, u, u_prev=None: cs.if_else(u > self.hi, self.hi, u))
    bad = check_guard(sa.AdaptiveLaw(1))
    assert bad.verdict is Verdict.REFUTED, bad
    assert bad.detail.startswith("limited ") and "clip" in bad.detail
    assert check_guard(sa.AdaptiveLaw(1), limits=None).verdict is Verdict.PROVED  # the unlimited part is untouched
    assert LIMITS.lo < 0 < LIMITS.hi and LIMITS.du_max < LIMITS.hi - LIMITS.lo
