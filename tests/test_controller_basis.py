"""controller-11 on a basis of the user's: the free step, the basis defined everywhere.

- ``Controller.step_function`` is its free step composed with phi (bitwise, with and without
  actuator limits), the composition the proof on a model's basis rests on;
- the guard is proved on the free step and phi's divisors and domains on the basis itself,
  with transcendental functions abstracted; a divisor that vanishes is refuted at a point
  re-checked in double; one that vanishes only at an extreme of sin is inconclusive, named;
- a guard that acts at b_t != 0 is refuted on the free step as on the linear basis;
- ``to_z3`` refuses transcendental functions unless asked to abstract them.
"""

from __future__ import annotations

import casadi as cs
import numpy as np
import pytest
import z3

import symadapt as sa
from proofs_checks import Expect, Verdict
from proofs_checks.guard import check_guard
from symadapt.symbolic import UnsupportedOperationError, to_z3

SINRAT = ("sin(x[0])", "x[1] / (1 + x[1]^2)")


def _basis(exprs, name="user"):
    return sa.Basis.from_expressions(list(exprs), N=2, name=name)


class LooseGuard(sa.AdaptiveLaw):
    """A guard that also acts at 0 < |b_t| < 0.1 (u_t = 0 there): a bug controller-11 must find."""

    def control(self, estimate, phi_x, x, ystar_next, **kw):
        u, singular = super().control(estimate, phi_x, x, ystar_next, **kw)
        b = estimate[self.d]
        return cs.if_else(cs.fabs(b) < 0.1, 0, u), singular


@pytest.mark.parametrize("limits", [None, sa.ActuatorLimits(-2.0, 3.0, 0.5)])
def test_step_is_the_free_step_composed_with_phi(limits):
    """Bitwise at random states: step(estimate, x, u, y, g, y*) = free_step(estimate, phi(x), u, y, g, y*,
    phi(x_t), x_t) with x_t = [y, x_0]; the same for the init Function."""
    basis = _basis(SINRAT)
    ctrl = sa.Controller(basis, sa.AdaptiveLaw(2), limits=limits)
    rng = np.random.default_rng(7)
    phi = cs.Function("phi", [x := cs.SX.sym("x", 2)], [basis.at(x)])
    for _ in range(200):
        est = np.r_[rng.normal(size=2), rng.choice([-1, 1]) * rng.uniform(0.1, 3), rng.uniform(0, 1, 2)]
        xs, u, y, g, ys = rng.normal(size=2) * 3, rng.normal(), rng.normal() * 3, abs(rng.normal()), rng.normal()
        x_next = np.array([y, xs[0]])
        step = ctrl.step_function(estimate=est, x=xs, u=u, y=y, g=g, ystar_next=ys)
        free = ctrl.free_step_function(estimate=est, phi=phi(xs), u=u, y=y, g=g, ystar_next=ys,
                                       phi_next=phi(x_next), x_next=x_next)
        assert set(free) == set(step) - {"x_next"}
        for k, v in free.items():
            assert np.array_equal(np.array(v), np.array(step[k])), k
        init = ctrl.init_function(estimate=est, x=xs, ystar_next=ys)
        free_init = ctrl.free_init_function(estimate=est, phi=phi(xs), x=xs, ystar_next=ys)
        assert all(np.array_equal(np.array(free_init[k]), np.array(init[k])) for k in init)


def test_guard_is_proved_on_the_models_basis(sinrat_guard):
    r = sinrat_guard  # proofs_checks.controller_result on examples/model_sinrat.toml (tests/conftest.py)
    assert r.verdict is Verdict.PROVED and r.ok, r
    assert (r.claim, r.variant, r.d, r.expected) == ("controller-11", "basis sinrat", 2, Expect.HOLD)
    assert "free step" in r.detail and "phi(x) defined for every x" in r.detail
    assert "sin as uninterpreted functions" in r.detail


def test_a_vanishing_divisor_of_the_basis_is_refuted():
    basis = _basis(("1/(x[0] - 0.3)", "x[1]"))
    f = check_guard(sa.AdaptiveLaw(2), basis=basis, limits=None)
    assert f.verdict is Verdict.REFUTED, f
    x = f.counterexample["x"]
    phi = cs.Function("phi", [z := cs.SX.sym("x", 2)], [basis.at(z)])
    assert x[0] == 0.3 and not np.all(np.isfinite(np.array(phi(x)).ravel()))
    assert "divisor" in f.detail


def test_a_divisor_vanishing_only_where_sin_is_extreme_is_inconclusive():
    """1 + sin(x_0) = 0 at x_0 = -pi/2: with sin abstracted z3 finds a model, but not a real point."""
    f = check_guard(sa.AdaptiveLaw(2), basis=_basis(("1/(1 + sin(x[0]))", "x[1]")), limits=None)
    assert f.verdict is Verdict.INCONCLUSIVE, f
    assert "divisor 1 + sin(x_0) nonzero fails: z3 model not confirmed" in f.detail


def test_a_guard_acting_at_nonzero_b_is_refuted_on_the_free_step():
    law = LooseGuard(2)
    f = check_guard(law, basis=_basis(SINRAT), limits=None)
    assert f.verdict is Verdict.REFUTED, f
    cex = {k: np.array(v) for k, v in f.counterexample.items()}
    ctrl = sa.Controller(_basis(SINRAT), law)
    fn = ctrl.free_step_function if "y" in cex else ctrl.free_init_function
    out = {k: np.array(v, float).ravel() for k, v in fn(**cex).items()}
    est = out["estimate_next"] if "y" in cex else cex["estimate"]
    phi_x = cex["phi_next"] if "y" in cex else cex["phi"]
    u = out["u_next" if "y" in cex else "u"][0]
    b = est[2]
    assert b != 0 and abs(u * b - (cex["ystar_next"][0] - est[:2] @ phi_x)) > 1e-6


def test_basis_of_another_d_is_refused():
    with pytest.raises(sa.ValidationError, match="basis: expected a symadapt.Basis with d = 1"):
        check_guard(sa.AdaptiveLaw(1), basis=_basis(SINRAT))


def test_to_z3_abstracts_transcendental_functions_only_when_asked():
    x = cs.SX.sym("x", 2)
    f = cs.Function("f", [x], [cs.vertcat(cs.sin(x[0]), cs.log(x[1]), cs.exp(x[0]))], ["x"], ["y"])
    xs = [z3.Real("a"), z3.Real("b")]
    with pytest.raises(UnsupportedOperationError):
        to_z3(f, {"x": xs})
    with pytest.raises(sa.ValidationError, match="transcendental: expected 'refuse' or 'abstract'"):
        to_z3(f, {"x": xs}, transcendental="approximate")
    tr = to_z3(f, {"x": xs}, transcendental="abstract")
    assert tr.abstracted == ["sin", "log", "exp"] and [str(a) for a in tr.log_args] == ["b"]
    s = z3.Solver()
    s.add(*tr.side_conditions, z3.Or(tr["y"][0] > 1, tr["y"][2] <= 0))  # the facts exclude sin > 1, exp <= 0
    assert s.check() == z3.unsat
    s = z3.Solver()
    s.add(*tr.side_conditions, tr["y"][0] == 1, xs[0] == 0)  # the value at one point: sin(0) = 0
    assert s.check() == z3.unsat
    s = z3.Solver()
    s.add(*tr.side_conditions, tr["y"][0] == 1, xs[0] == 1)  # nothing more is assumed: sin(1) = 1 is allowed
    assert s.check() == z3.sat


def test_plant_rows_and_sector_bound_are_proved_with_sin_abstracted():
    """compat-14, bound-32 and sector-5 on the sin/rational model: proved, sin an uninterpreted
    function in [-1, 1]; a vector too small for the disturbance is refuted by a z3 model re-checked in
    double on the plant's Function (a model resting on sin alone would be a candidate only)."""
    from proofs_checks import structure
    from proofs_checks.sector import sector_constants

    model = sa.load_model("examples/model_sinrat.toml")
    plant = model.plant
    compat = structure.check_compat_bounds(plant, eps_bound=0.05, D_bound=0.0, eps=0.05, D=0.0)
    assert compat.verdict is Verdict.PROVED and "sin as uninterpreted functions" in compat.detail
    assert structure.check_bound32(plant, eps=0.05, D=0.0).verdict is Verdict.PROVED
    assert sector_constants(plant.basis).evidence.verdict is Verdict.PROVED
    small = structure.check_compat_bounds(plant, eps_bound=0.05, D_bound=0.0, eps=0.01, D=0.0)
    assert small.verdict is Verdict.REFUTED and "re-checked in double" in small.detail
    assert abs(small.counterexample["v"]) > 0.01
