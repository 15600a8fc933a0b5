"""Bad input: a typed error naming the parameter, what was expected and what was received."""

from __future__ import annotations

import numpy as np
import pytest

import symadapt as sa
from symadapt import signals


@pytest.fixture
def parts():
    ex = sa.paper_example(seed=0, steps=20)
    return ex.plant, ex.law, ex.scenario, ex.initial


def _scenario(**over):
    sc = sa.paper_scenario(seed=0, steps=20)
    kw = dict(ystar=sc.ystar, v=sc.v, Delta=sc.Delta, g=sc.g)
    kw.update(over)
    return sa.Scenario(**kw)


@pytest.mark.parametrize("name", ["ystar", "v", "Delta", "g"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_signal(name, bad):
    sc = sa.paper_scenario(seed=0, steps=20)
    arr = getattr(sc, name).copy()
    arr[7] = bad
    with pytest.raises(sa.NonFiniteError, match=rf"^{name}: expected finite values, received .* at index 7"):
        _scenario(**{name: arr})


def test_wrong_lengths():
    sc = sa.paper_scenario(seed=0, steps=20)
    with pytest.raises(sa.ShapeError, match=r"Delta: expected length T \+ 1 = 21 .*received length 20"):
        _scenario(Delta=sc.Delta[:-1])
    with pytest.raises(sa.ShapeError, match=r"ystar: expected an array of shape \(any\)"):
        _scenario(ystar=np.ones((21, 2)))


def test_negative_g():
    with pytest.raises(sa.ValidationError, match=r"g: expected a non-negative bound"):
        _scenario(g=-np.ones(21))


def test_plant_b_zero_and_bad_theta():
    with pytest.raises(sa.ValidationError, match=r"b: expected a nonzero control gain .* received 0"):
        sa.Plant(theta=[-0.5], b=0.0, basis=sa.Basis.paper())
    with pytest.raises(sa.ShapeError, match=r"theta: expected an array of shape \(1\)"):
        sa.Plant(theta=[1.0, 2.0], b=1.0, basis=sa.Basis.paper())
    with pytest.raises(sa.NonFiniteError, match=r"b: expected a finite real number"):
        sa.Plant(theta=[1.0], b=np.nan, basis=sa.Basis.paper())


def test_initial_estimate(parts):
    plant, law, sc, p0 = parts
    with pytest.raises(sa.ValidationError, match=r"initial: expected a nonzero initial b_0"):
        sa.simulate(plant, law, sc, [1.5, 0.0, 0.0, 0.0])
    with pytest.raises(sa.ValidationError, match=r"initial: expected a non-negative initial D_0"):
        sa.simulate(plant, law, sc, [1.5, 0.5, -1.0, 0.0])
    with pytest.raises(sa.ValidationError, match=r"initial: expected a non-negative initial eps_0"):
        sa.simulate(plant, law, sc, [1.5, 0.5, 0.0, -0.1])
    with pytest.raises(sa.NonFiniteError, match=r"initial: expected finite values, received nan at index 0"):
        sa.simulate(plant, law, sc, [np.nan, 0.5, 0.0, 0.0])
    with pytest.raises(sa.ShapeError, match=r"initial: expected \[theta_1..theta_1, b, D, eps\] of length"):
        sa.simulate(plant, law, sc, [1.5, 0.5, 0.0])
    with pytest.raises(sa.ValidationError, match=r"initials: expected a nonzero initial b_0 \(row 1\)"):
        sa.simulate_batch(plant, law, sc, [[1.5, 0.5, 0, 0], [1.5, 0.0, 0, 0]])
    with pytest.raises(sa.NonFiniteError, match=r"x0: expected finite values"):
        sa.simulate(plant, law, sc, p0, x0=[np.inf])


@pytest.mark.parametrize("kwargs, match", [
    (dict(gamma_min=0.0), r"gamma_min: expected a number in the open interval \(0, 2\), received 0.0"),
    (dict(gamma_max=2.0), r"gamma_max: expected a number in the open interval \(0, 2\), received 2.0"),
    (dict(gamma_min=1.5, gamma_max=1.0, nominal=1.2), r"gamma_min: expected gamma_min <= gamma_max = 1"),
    (dict(rho=0.95), r"rho: expected 0 < rho < \(gamma_max - gamma_min\)/\(gamma_max \+ gamma_min\) = 0.9, "
                     r"received 0.95"),
    (dict(rho=0.0), r"rho: expected 0 < rho <"),
    (dict(nominal=1.95), r"nominal: expected a gain in \[gamma_min, gamma_max\]"),
    (dict(gamma_min=float("nan")), r"gamma_min: expected a finite real number"),
])
def test_gain_bounds(kwargs, match):
    with pytest.raises(sa.ValidationError, match=match):
        sa.SingularityAvoidingGain(**kwargs)


def test_fixed_gain_and_variant_types():
    with pytest.raises(sa.ValidationError, match=r"gamma: expected a number in the open interval \(0, 2\), received 2.5"):  # noqa: E501
        sa.FixedGain(2.5)
    with pytest.raises(sa.ParameterTypeError, match=r"variant: expected one of Variant.CORRECTED"):
        sa.AdaptiveLaw(1, variant="corrected")
    with pytest.raises(sa.ParameterTypeError, match=r"gain: expected a FixedGain or SingularityAvoidingGain"):
        sa.AdaptiveLaw(1, gain=1.0)
    with pytest.raises(sa.ParameterTypeError, match=r"d: expected an integer >= 1, received 1.5"):
        sa.AdaptiveLaw(1.5)


def test_unknown_keyword_options(parts):
    plant, law, sc, p0 = parts
    with pytest.raises(TypeError, match="threds"):
        sa.simulate_batch(plant, law, sc, p0, threds=2)
    with pytest.raises(TypeError, match="gamma"):
        sa.AdaptiveLaw(1, gamma=1.0)
    with pytest.raises(TypeError, match="sed"):
        sa.paper_example(sed=1)
    with pytest.raises(sa.ParameterTypeError, match="backend: expected one of Backend.AUTO"):
        sa.simulate_batch(plant, law, sc, p0, backend="compiled")


def test_basis_callable_wrong_size_or_non_finite():
    with pytest.raises(sa.ShapeError, match=r"fn: expected 2 basis values \(d = 2\), received 1 values"):
        sa.Basis.from_callable(lambda x: x[0] ** 2, N=1, d=2)
    with pytest.raises(sa.NonFiniteError, match=r"fn: expected finite basis values at every state"):
        sa.Basis.from_callable(lambda x: 1 / x[0], N=1)
    with pytest.raises(sa.ParameterTypeError, match=r"fn: expected a callable that works on CasADi SX symbols"):
        sa.Basis.from_callable(lambda x: x[5], N=1)
    with pytest.raises(sa.ParameterTypeError, match=r"fn: expected a callable returning a CasADi SX"):
        sa.Basis.from_callable(lambda x: "y", N=1)


def test_law_step_inputs():
    law = sa.AdaptiveLaw(2)
    with pytest.raises(sa.ShapeError, match=r"chi: expected an array of shape \(3\), received an array of shape \(2,\)"):  # noqa: E501
        law.step(np.ones(5), [1.0, 2.0], 1.0, 0.0)
    with pytest.raises(sa.NonFiniteError, match=r"y: expected a finite real number"):
        law.step(np.ones(5), np.ones(3), 1.0, np.nan)
    with pytest.raises(sa.ValidationError, match=r"g: expected a non-negative bound"):
        law.step(np.ones(5), np.ones(3), -1.0, 0.0)


def test_dimension_mismatch_and_batch_shapes(parts):
    plant, _, sc, p0 = parts
    with pytest.raises(sa.ShapeError, match=r"law: expected a law for d = 1 basis functions"):
        sa.simulate(plant, sa.AdaptiveLaw(2), sc, [0, 0, 1, 0, 0])
    law = sa.AdaptiveLaw(1)
    with pytest.raises(sa.ShapeError, match=r"initials: expected as many rows as scenarios"):
        sa.simulate_batch(plant, law, [sc, sc, sc], np.tile(p0, (2, 1)))
    other = sa.paper_scenario(seed=1, steps=30)
    with pytest.raises(sa.ShapeError, match=r"scenarios: expected the same horizon T = 20"):
        sa.simulate_batch(plant, law, [sc, other], p0)
    with pytest.raises(sa.ParameterTypeError, match=r"scenarios: expected a Scenario, a ScenarioBatch"):
        sa.simulate_batch(plant, law, [p0], p0)
    with pytest.raises(sa.ShapeError, match=r"g: expected an array of shape \(2, 21\)"):
        sa.ScenarioBatch(ystar=np.ones((2, 21)), v=np.zeros((2, 21)), Delta=np.zeros((2, 21)), g=np.ones(21))
    with pytest.raises(sa.ParameterTypeError, match=r"scenario: expected a symadapt.Scenario"):
        sa.simulate(plant, law, p0, sc)


def test_signal_generators():
    with pytest.raises(sa.ValidationError, match=r"nbits: expected one of \[2, 3,"):
        signals.prbs(10, nbits=40)
    with pytest.raises(sa.ValidationError, match=r"seed: expected a non-negative integer, received -1"):
        signals.prbs(10, seed=-1)
    with pytest.raises(sa.ValidationError, match=r"pieces: expected strictly ascending start times"):
        signals.piecewise(10, [(0, 1.0), (0, 2.0)])
    with pytest.raises(sa.ValidationError, match=r"low: expected low <= high"):
        signals.uniform(10, low=2.0, high=1.0)
    with pytest.raises(sa.ParameterTypeError, match=r"steps: expected an integer >= 1"):
        sa.paper_example(steps=0.5)


def test_errors_by_kind_of_fault():
    """The input (ValidationError), the arithmetic of admissible input (NumericalError), the build
    (BuildError: CompilerUnavailable and CompilerError side by side), a graph's translation
    (TranslationError, not a ValueError): an ``except`` of one kind never catches another."""
    from symadapt.symbolic import TranslationError, UnsupportedOperationError

    assert issubclass(sa.NumericalOverflowError, sa.NumericalError) and issubclass(sa.NumericalError, ArithmeticError)
    assert not issubclass(sa.NumericalError, (sa.ValidationError, ValueError))
    assert issubclass(sa.CompilerError, sa.BuildError) and issubclass(sa.CompilerUnavailable, sa.BuildError)
    assert not issubclass(sa.CompilerError, sa.CompilerUnavailable)
    assert issubclass(UnsupportedOperationError, TranslationError) and issubclass(TranslationError, sa.SymadaptError)
    assert not issubclass(TranslationError, ValueError)


def test_a_term_that_is_not_rational_raises_a_translation_error():
    import z3

    from symadapt.symbolic import TranslationError
    from symadapt.symbolic.z3_backend import evaluate

    x, y = z3.Reals("x y")
    with pytest.raises(TranslationError, match="term did not evaluate to a rational"):
        evaluate(x + y, {x: 1.0})
