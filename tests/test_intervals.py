"""symadapt.codegen.intervals: the interval bound of a graph contains every value it takes on
the box (random and corner points, in double), and an unbounded operation gives no bound."""

from __future__ import annotations

import casadi as cs
import numpy as np
import pytest

from symadapt.codegen.intervals import sup_abs

x = cs.SX.sym("x", 2)
CASES = {
    "sin-rational": cs.vertcat(cs.sin(x[0]), x[1] / (1 + x[1] ** 2)),
    "cubic-rational": x[0] ** 3 / (1 + x[0] ** 2),
    "mixed": cs.vertcat(cs.tanh(x[0]) * x[1] ** 2 - cs.cos(x[1]), cs.sqrt(1 + x[0] ** 2) - cs.fabs(x[1])),
    "atan-exp": cs.atan(x[0]) * cs.exp(x[1] / 100),
    "branches": cs.if_else(x[0] > x[1], x[0] * x[1], -x[1]) + cs.fmin(x[0], 2) + cs.fmax(x[1], -3),
    "power": x[0] ** 4 - 2 * x[1] ** 3 + cs.log(2 + x[0] ** 2),
}


@pytest.mark.parametrize("box", [1.0, 300.0, 1e6])
@pytest.mark.parametrize("name", list(CASES))
def test_the_bound_contains_every_value(name, box):
    f = cs.Function("f", [x], [CASES[name]])
    bound = sup_abs(f, box)
    if name == "atan-exp" and box == 1e6:  # e^(1e4) overflows: no bound
        assert bound is None
        return
    assert bound is not None and np.isfinite(bound)
    rng = np.random.default_rng(3)
    pts = np.vstack([rng.uniform(-box, box, (20000, 2)), rng.choice([-box, 0.0, box], (200, 2))])
    values = np.abs(np.array(f.map(len(pts))(pts.T)))
    assert values.max() <= bound


def test_what_cannot_be_bounded_gives_none():
    for expr in (1 / x[0], cs.log(x[0]), cs.sqrt(x[0]), cs.exp(x[0]), x[0] ** 0.5):
        assert sup_abs(cs.Function("f", [x], [expr]), 1e6) is None


def test_the_sections_basis_bound_is_not_tight_but_sound():
    f = cs.Function("f", [x], [x[0] / (1 + x[0] ** 2)])  # true sup 1/2
    assert 0.5 <= sup_abs(f, 1e6) <= 1e6 * (1 + 1e-12)
