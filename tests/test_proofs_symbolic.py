"""CasADi SX graph -> z3 / sympy translators: numeric agreement and refusal of unknown ops."""

from __future__ import annotations

import casadi as cs
import numpy as np
import pytest
import sympy as sp
import z3

import symadapt as sa
from symadapt.errors import ParameterTypeError, ShapeError
from symadapt.symbolic import UnsupportedOperationError, sympy_backend, to_sympy, to_z3, z3_backend

# Exact rational evaluation of the translation vs CasADi double evaluation: the only
# difference is double rounding in CasADi, a few ulps of the values involved.
AGREE_RTOL = 1e-12
N_POINTS = 25


def _z3_inputs(f):
    return {n: [z3.Real(f"{n}_{k}") for k in range(f.nnz_in(i))] for i, n in enumerate(f.name_in())}


def _random_inputs(f, rng):
    vals = {}
    for i, n in enumerate(f.name_in()):
        v = rng.normal(scale=2.0, size=f.nnz_in(i))
        if n == "g":
            v = np.abs(v)
        # exercise exact ties of the branches (ebar = 0, c = 0) now and then
        if rng.random() < 0.15:
            v = np.round(v)
        vals[n] = v
    return vals


def _check_agreement(f, rng, n_points=N_POINTS):
    ins = _z3_inputs(f)
    tr = to_z3(f, ins)
    sy = to_sympy(f)
    for _ in range(n_points):
        vals = _random_inputs(f, rng)
        ref = f(**{k: v for k, v in vals.items()})
        asg = {ins[n][k]: float(vals[n][k]) for n in ins for k in range(len(ins[n]))}
        sasg = {sp.Symbol(f"{n}_{k}", real=True): float(vals[n][k]) for n in ins for k in range(len(ins[n]))}
        for name in f.name_out():
            want = np.array(ref[name]).ravel()
            got_z3 = np.array([tr.evaluate(t, asg) for t in tr[name]])
            got_sp = np.array([float(sympy_backend.evaluate(e, sasg)) for e in sy[name]])
            scale = np.maximum(1.0, np.abs(want))
            assert np.all(np.abs(got_z3 - want) <= AGREE_RTOL * scale), (name, got_z3, want)
            assert np.all(np.abs(got_sp - want) <= AGREE_RTOL * scale), (name, got_sp, want)


@pytest.mark.parametrize("variant", list(sa.Variant))
@pytest.mark.parametrize("d", [1, 2])
def test_law_translation_agrees_with_casadi(variant, d):
    rng = np.random.default_rng(100 + d)
    _check_agreement(sa.AdaptiveLaw(d, variant=variant).casadi_function(), rng)


def test_fixed_gain_law_and_closed_loop_step_agree():
    rng = np.random.default_rng(7)
    _check_agreement(sa.AdaptiveLaw(1, gain=sa.FixedGain(0.7)).casadi_function(), rng)
    ex = sa.paper_example(seed=0)
    step = sa.ClosedLoop(ex.plant, ex.law).step_function
    # the step divides by b_t (11): keep b away from 0 to compare finite values
    ins = _z3_inputs(step)
    tr = to_z3(step, ins)
    for _ in range(N_POINTS):
        vals = _random_inputs(step, rng)
        vals["estimate"][1] = 1.0 + abs(vals["estimate"][1])
        ref = step(**vals)
        asg = {ins[n][k]: float(vals[n][k]) for n in ins for k in range(len(ins[n]))}
        for name in ("x_next", "y", "ebar", "f0"):
            want = np.array(ref[name]).ravel()
            got = np.array([float(z3_backend.evaluate(t, asg)) for t in tr[name]])
            assert np.allclose(got, want, rtol=AGREE_RTOL, atol=AGREE_RTOL)


def test_every_translated_operation_agrees():
    """sqrt, integer pow, fmin/fmax, logic, comparisons, if_else, sign, fabs, twice, inv."""
    x, y = cs.SX.sym("x"), cs.SX.sym("y")
    exprs = [
        cs.sqrt(x * x + 1),
        x**3,
        cs.constpow(y, 2),
        cs.fmin(x, y),
        cs.fmax(x, y),
        2 * x,
        1 / (x * x + 1),
        cs.if_else(cs.logic_or(x > 0, y < 0), x - y, x + y),
        cs.logic_not(x <= y),
        x == y,
        x != y,
        cs.sign(x) * cs.fabs(y),
        cs.logic_and(x < 1, y >= -1),
        cs.copysign(x, y),
    ]
    f = cs.Function("ops", [x, y], exprs, ["x", "y"], [f"o{i}" for i in range(len(exprs))])
    _check_agreement(f, np.random.default_rng(3), n_points=40)


def test_unknown_operation_is_refused_by_z3():
    x = cs.SX.sym("x")
    f = cs.Function("f", [x], [cs.exp(x)], ["x"], ["y"])
    with pytest.raises(UnsupportedOperationError, match="OP_EXP is not supported by the z3 translator"):
        to_z3(f, {"x": [z3.Real("x")]})
    g = cs.Function("g", [x], [x**x], ["x"], ["y"])
    with pytest.raises(UnsupportedOperationError, match="OP_POW.*not a constant integer"):
        to_z3(g, {"x": [z3.Real("x")]})
    h = cs.Function("h", [x], [cs.erf(x)], ["x"], ["y"])
    with pytest.raises(UnsupportedOperationError, match="OP_ERF is not supported by the sympy translator"):
        to_sympy(h)


def test_sympy_translation_is_exact_for_transcendentals():
    x = cs.SX.sym("x")
    f = cs.Function("f", [x], [cs.exp(x) + cs.sin(x)], ["x"], ["y"])
    e = to_sympy(f)["y"][0]
    s = sp.Symbol("x_0", real=True)
    assert sp.simplify(e - (sp.exp(s) + sp.sin(s))) == 0


def test_translator_input_errors():
    x = cs.SX.sym("x", 2)
    f = cs.Function("f", [x], [x[0] * x[1]], ["x"], ["y"])
    with pytest.raises(ParameterTypeError, match="f: expected a casadi.Function"):
        to_z3("not a function", {})
    with pytest.raises(ShapeError, match="x: expected 2 values"):
        to_z3(f, {"x": [z3.Real("a")]})
    with pytest.raises(ShapeError, match="inputs: expected a value list for every input"):
        to_z3(f, {})
    with pytest.raises(ParameterTypeError, match="inputs: expected input names among"):
        to_z3(f, {"x": [z3.Real("a"), z3.Real("b")], "zz": []})
    m = cs.MX.sym("m")
    fm = cs.Function("fm", [m], [m * 2])
    with pytest.raises(ParameterTypeError, match="an SX Function"):
        to_sympy(fm)


def test_division_is_recorded_as_proof_obligation():
    law = sa.AdaptiveLaw(1)
    tr = to_z3(law.casadi_function(), _z3_inputs(law.casadi_function()))
    assert tr.divisors, "the law divides by ||w||^2 and the guarded c_t"
    s = z3.Solver()
    s.add(tr.divisors[0] == 0)
    # the first divisor is the normalization 1 + ||chi||^2 + g^2 >= 1: never zero
    assert s.check() == z3.unsat


def _package_functions():
    from symadapt import baselines as bl

    fns = []
    for variant in sa.Variant:
        for gain in (None, sa.FixedGain(1.0)):
            fns.append(sa.AdaptiveLaw(2, variant=variant, gain=gain).casadi_function())
    ex = sa.paper_example()
    cl = sa.ClosedLoop(ex.plant, ex.law)
    fns += [cl.step_function, cl.init_function]
    fns += [b.function for b in (sa.Basis.paper(), sa.Basis.linear(2), sa.Basis.polynomial(3, constant=True))]
    fns += [
        bl.RLS(1).casadi_function(),
        bl.NormalizedGradient(1).casadi_function(),
        bl.FixedDeadZone(1, eps_bound=0.5, D_bound=1.0).casadi_function(),
        bl.SigmaModification(1, reference=(0.0, 1.0)).casadi_function(),
        bl.BoxProjection(1, lower=(-5.0, 0.1), upper=(5.0, 10.0)).casadi_function(),
    ]
    return fns


def test_every_operation_the_package_emits_is_translated():
    from symadapt.symbolic._graph import op_name
    from symadapt.symbolic.z3_backend import supported_z3_ops

    ok = set(supported_z3_ops())
    for f in _package_functions():
        used = {op_name(f.instruction_id(k)) for k in range(f.n_instructions())}
        assert used <= ok, (f.name(), sorted(used - ok))
        # and the translation goes through for both targets
        to_z3(f, _z3_inputs(f))
        to_sympy(f)
