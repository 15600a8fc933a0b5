"""Bad input at the Python API: a typed symadapt error naming the parameter, never a CasADi or NumPy one."""

from __future__ import annotations

import casadi as cs
import numpy as np
import pytest

import symadapt as sa
from symadapt._validate import real_array


@pytest.mark.parametrize("fn,error,match", [
    (lambda x: ["a", "b"], sa.ParameterTypeError, r"fn: expected a list of scalar CasADi expressions .* entry 0 of "
     r"type str"),
    (lambda x: [[x[0], x[0]], [x[0]]], sa.ParameterTypeError, r"fn: expected a list of scalar .* entry 0 of type list"),
    (lambda x: [x[0] * cs.SX.sym("z")], sa.ParameterTypeError, r"fn: expected an expression of the state x only.*"
     r"free symbols z"),
    (lambda x: [x[0], cs.horzcat(x[0], x[0])], sa.ShapeError, r"fn: expected .*\(one width\).*entry 1 "
     r"of shape \(1, 2\)"),
    (lambda x: [], sa.ShapeError, r"fn: expected a column of basis values"),
])
def test_basis_from_callable_bad_returns(fn, error, match):
    with pytest.raises(error, match=match):
        sa.Basis.from_callable(fn, N=1)


def test_basis_from_callable_numbers_and_columns_still_work():
    basis = sa.Basis.from_callable(lambda x: [x[0], 1, cs.vertcat(x[0] ** 2, x[0] ** 3)], N=1)
    assert basis.d == 4


@pytest.mark.parametrize("theta,match", [
    ([1, "a"], r"theta: expected an array of real numbers, received \[1, 'a'\]"),
    ([1 + 2j, 0], r"theta: expected an array of real numbers \(not complex\)"),
    (np.array([1.0, 2.0]) + 0j, r"theta: expected an array of real numbers \(not complex\)"),
    ("12", r"theta: expected an array of real numbers, received '12'"),  # a string quoted: not the number 12
    ([[1.0], [2.0, 3.0]], r"theta: expected an array of real numbers"),
])
def test_plant_theta_not_real(theta, match):
    with pytest.raises(sa.ParameterTypeError, match=match):
        sa.Plant(theta=theta, b=1.0, basis=sa.Basis.linear(2))


def test_complex_arrays_are_refused_not_truncated():
    ex = sa.paper_example(seed=0, steps=10)
    with pytest.raises(sa.ParameterTypeError, match=r"initial: expected an array of real numbers \(not complex\)"):
        sa.simulate(ex.plant, ex.law, ex.scenario, np.array(ex.initial) + 0j)
    sc = ex.scenario
    with pytest.raises(sa.ParameterTypeError, match=r"ystar: expected an array of real numbers \(not complex\)"):
        sa.Scenario(ystar=sc.ystar + 1j, v=sc.v, Delta=sc.Delta, g=sc.g)
    with pytest.raises(sa.ParameterTypeError, match=r"estimate: expected an array of real numbers \(not complex\)"):
        sa.AdaptiveLaw(1).step(np.array([0, 1, 0, 0], dtype=complex), [0.0, 1.0], 0.0, 1.0)
    with pytest.raises(sa.ParameterTypeError, match=r"x: expected an array of real numbers"):
        real_array("x", ["1.5"])  # numpy would turn the string into 1.5


class _Vector(sa.GainPolicy):
    gamma_min = gamma_max = nominal = 0.5

    def expression(self, b_prev, c):
        return cs.vertcat(b_prev, c)


@pytest.mark.parametrize("policy,error,match", [
    (_Vector, sa.ShapeError, r"gain: expected _Vector.expression returning one scalar gamma_t"),
])
def test_gain_subclasses_checked(policy, error, match):
    """A policy's gamma_t must be one scalar expression. (A policy declaring or returning a gamma outside
    (0, 2) is accepted on purpose: ``symadapt check`` refutes (25) for it, tests/test_proofs_checks.py.)"""
    with pytest.raises(error, match=match):
        sa.AdaptiveLaw(1, gain=policy()).step([0.0, 1.0, 0.0, 0.0], [0.0, 1.0], 0.0, 1.0)


@pytest.mark.parametrize("y,error,match", [
    (10**400, sa.NonFiniteError, r"^y: expected a finite real number \(within the double range, about 1.8e308\), "
     r"received an integer of 1329 bits$"),
    (-10**309, sa.NonFiniteError, r"^y: expected a finite real number .*received an integer of 1027 bits$"),
    (np.timedelta64(1, "s"), sa.ParameterTypeError, r"^y: expected a real number, received "),
    (np.array(np.timedelta64(3, "ms")), sa.ParameterTypeError, r"^y: expected a real number, received "),
    ("2", sa.ParameterTypeError, r"^y: expected a real number, received '2'$"),
])
def test_controller_step_refuses_what_is_not_a_double_with_a_typed_error(y, error, match):
    ex = sa.paper_example(seed=0, steps=5)
    ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial)
    with pytest.raises(error, match=match):
        ctrl.step(y, 0.0, 0.1)
    assert ctrl.step(0.5, 1.0, 0.1) == sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial).step(0.5, 1.0, 0.1)


@pytest.mark.parametrize("make,match", [
    (lambda: sa.AdaptiveLaw("2"), r"^d: expected an integer >= 1, received '2'$"),
    (lambda: sa.AdaptiveLaw(1, variant="nope"), r"^variant: expected one of .*, received 'nope'$"),
    (lambda: sa.Plant(theta=[-0.5], b="4", basis=sa.Basis.paper()), r"^b: expected a real number, received '4'$"),
])
def test_a_string_given_as_a_value_is_shown_quoted(make, match):
    with pytest.raises(sa.ParameterTypeError, match=match):
        make()
