"""The controller's analysed domain is closed under one step (symadapt/codegen/analysis.py):
every u_t the controller computes from a state of the domain lies in the range assumed for
u_{t-1}, on random and extreme states (no frama-c needed)."""

from __future__ import annotations

import numpy as np
import pytest

import symadapt as sa
from symadapt import codegen as cg
from symadapt.codegen import analysis
from symadapt.controller import Controller

SINRAT = sa.Basis.from_expressions(["sin(x[0])", "x[1] / (1 + x[1]^2)"], N=2, name="sinrat")


def _states(rng, dom, d, N, n, U):
    """n states of the domain: half uniform, half at the corners (|b| smallest, theta, x, y, y* extreme)."""
    def pick(r, size, corner):
        lo, hi = r.lo, r.hi
        return np.where(corner, rng.choice([lo, hi], size), rng.uniform(lo, hi, size))

    corner = rng.random((n, 1)) < 0.5
    theta = pick(dom["theta"], (n, d), corner)
    b = np.where(corner[:, 0], dom["b"].lo, rng.uniform(dom["b"].lo, dom["b"].hi, n)) * rng.choice([-1, 1], n)
    D = pick(dom["D"], n, corner[:, 0] & (rng.random(n) < 0.5))
    eps = pick(dom["eps"], n, corner[:, 0] & (rng.random(n) < 0.5))
    est = np.column_stack([theta, b, D, eps])
    x = pick(dom["x"], (n, N), corner)
    u = pick(sa.codegen.analysis.Range(-U, U), n, corner[:, 0])
    y = pick(dom["y"], n, corner[:, 0])
    g = pick(dom["g"], n, rng.random(n) < 0.3)
    ys = pick(dom["ystar_next"], n, corner[:, 0])
    return est, x, u, y, g, ys


@pytest.mark.parametrize("precision", [cg.Precision.DOUBLE, cg.Precision.FLOAT])
@pytest.mark.parametrize(("basis", "d"), [(sa.Basis.paper(), 1), (sa.Basis.linear(2), 2), (SINRAT, 2)],
                         ids=["paper", "linear2", "sinrat"])
def test_u_of_one_step_stays_in_the_domain(precision, basis, d):
    law = sa.AdaptiveLaw(d)
    dom = analysis.domain_of(cg.What.CONTROLLER, precision, law=law, basis=basis)
    U = dom["u"].hi
    assert U == analysis.control_bound(law, basis, dom)
    f = Controller(basis, law).step_function.map(20000)
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(5):
        est, x, u, y, g, ys = _states(rng, dom, d, basis.N, 20000, U)
        out = f(est.T, x.T, u[None, :], y[None, :], g[None, :], ys[None, :])
        u_next = np.array(out[2]).ravel()
        assert np.isfinite(u_next).all()
        worst = max(worst, float(np.max(np.abs(u_next))))
    assert worst <= U  # closed: u_t in the range assumed for u_(t-1)
    if precision is cg.Precision.DOUBLE:
        assert worst > 1e9  # the +-1e6 assumed before was not (the controller's own output left it)


def test_no_bound_for_an_unbounded_basis_or_a_law_without_floor_is_said():
    exp = sa.Basis.from_expressions(["exp(x[0])"], N=1, name="exp")  # e^(1e6): no finite bound
    for law, basis in ((sa.AdaptiveLaw(1), exp), (sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0)), sa.Basis.paper())):
        assert analysis.control_bound(law, basis, analysis.DOMAIN) is None
        line = [t for t in analysis.domain_lines(cg.What.CONTROLLER, cg.Precision.DOUBLE, law=law, basis=basis)
                if t.startswith("u in")][0]
        assert line == "u in [-1e+06, 1e+06]: assumed: no bound on u_t is known for this law or basis (not closed " \
                       "under a step)"


def test_a_bound_that_leaves_the_floats_range_is_no_bound():
    # e^300 is finite in double; the control bound it gives is beyond binary32 (FLT_MAX 3.4e38)
    exp = sa.Basis.from_expressions(["exp(x[0])"], N=1, name="exp")
    line = [t for t in analysis.domain_lines(cg.What.CONTROLLER, cg.Precision.FLOAT, law=sa.AdaptiveLaw(1), basis=exp)
            if t.startswith("u in")][0]
    assert line.startswith("u in [-1e+06, 1e+06]: assumed")
