"""Basis functions phi(x) (2) and the plant (3)."""

from __future__ import annotations

import casadi as cs
import numpy as np

import symadapt as sa


def test_builtin_bases():
    p = sa.Basis.paper()
    assert (p.N, p.d) == (1, 1)
    assert p([2.0])[0] == 8.0 / 5.0
    lin = sa.Basis.linear(3)
    np.testing.assert_array_equal(lin([1.0, -2.0, 3.0]), [1.0, -2.0, 3.0])
    poly = sa.Basis.polynomial(2, N=2, constant=True)
    assert poly.d == 5
    np.testing.assert_array_equal(poly([2.0, 3.0]), [1.0, 2.0, 4.0, 3.0, 9.0])


def test_user_basis_from_callable():
    b = sa.Basis.from_callable(lambda x: [cs.tanh(x[0]), x[0] * x[1] / (1 + x[0] ** 2)], N=2, name="mine")
    assert b.d == 2 and b.function.name_in() == ["x"] and b.function.name_out() == ["phi"]
    np.testing.assert_allclose(b([0.5, 2.0]), [np.tanh(0.5), 1.0 / 1.25])


def test_plant_output_expression():
    plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())
    x, u, v, d = (cs.SX.sym(n) for n in "xuvd")
    f = cs.Function("y", [x, u, v, d], [plant.output_expression(x, u, v, d)])
    assert float(f(2.0, 0.5, 0.1, 0.2)) == -0.5 * 1.6 + 2.0 + 0.1 + 0.2
    mismatched = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper(), true_f=lambda x: -0.5 * x[0])
    g = cs.Function("y", [x, u, v, d], [mismatched.output_expression(x, u, v, d)])
    assert float(g(2.0, 0.0, 0.0, 0.0)) == -1.0
    np.testing.assert_array_equal(plant.true_extended(eps=0.5, D=1.0), [-0.5, 4.0, 1.0, 0.5])


def test_a_basis_beyond_the_size_limit_is_refused_before_it_is_built(monkeypatch):
    from symadapt import basis as B
    from symadapt.errors import ValidationError

    built = []
    monkeypatch.setattr(B.cs.SX, "sym", lambda *a: built.append(a) or cs.SX.zeros(1))
    for make, name in [(lambda: sa.Basis.linear(10**8), "N"), (lambda: sa.Basis.polynomial(10**5, N=10**3), "degree"),
                       (lambda: sa.Basis.polynomial(500, N=2, constant=True), "degree"),
                       (lambda: sa.Basis.from_callable(lambda x: x, N=1_001), "N"),
                       (lambda: sa.Basis.from_callable(lambda x: x, N=1, d=10**9), "d")]:
        try:
            make()
        except ValidationError as exc:
            assert str(exc).startswith(f"{name}: expected at most {B.MAX_SIZE} "), exc
        else:
            raise AssertionError(f"{name}: accepted")
    assert built == []  # nothing was built


def test_a_callable_returning_too_many_functions_is_refused():
    import pytest

    from symadapt.errors import ValidationError

    with pytest.raises(ValidationError, match=r"^fn: expected at most 1000 basis functions, received 1001$"):
        sa.Basis.from_callable(lambda x: cs.repmat(x, 1_001, 1), N=1)
    assert sa.Basis.linear(sa.basis.MAX_SIZE).d == 1_000  # the limit itself is accepted (in linear time)
