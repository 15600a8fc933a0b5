"""The basis-to-chip path for a user's basis: (C1)/(C2) decided once (symadapt.growth, the rule
proofs_checks.sector uses), a warning once per basis at every loop entry point, and plain
errors for callables written with math/numpy instead of CasADi."""

from __future__ import annotations

import functools
import math
import warnings

import casadi as cs
import numpy as np
import pytest

import symadapt as sa
from symadapt import growth as gr
from symadapt.growth import Condition, GrowthWarning


@pytest.fixture
def fresh(monkeypatch):
    """Forget which bases have warned (the warning is once per basis and process)."""
    monkeypatch.setattr(gr, "_WARNED", set())


BASES = {
    "paper": (sa.Basis.paper(), "C1"),
    "linear2": (sa.Basis.linear(2), "C1"),
    "tanh": (sa.Basis.from_callable(lambda x: [x[0], cs.tanh(x[0])], N=1, name="tanh"), "C1"),
    "poly2": (sa.Basis.polynomial(2), "C2"),
    "poly2n2c": (sa.Basis.polynomial(2, N=2, constant=True), "C2"),
    "exp": (sa.Basis.from_callable(lambda x: cs.exp(x[0]), N=1, name="exp"), "C2"),
}


@pytest.mark.parametrize("name", list(BASES))
def test_growth_decides_as_sector_constants(name):
    from proofs_checks.sector import sector_constants

    basis, expected = BASES[name]
    g = gr.growth(basis)
    assert g.condition == expected and g.condition is Condition(expected)
    sc = sector_constants(basis, prove=False)
    assert sc.condition == g.condition and sc.beta == g.beta and sc.beta_symbolic == g.beta_symbolic
    assert ("(C1)" if expected == "C1" else "(C2)") in g.detail


def test_growth_is_cached_per_basis_expression_and_on_disk(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(gr, "_BY_KEY", {})
    calls = []
    real = gr.measure_growth
    monkeypatch.setattr(gr, "measure_growth", lambda b, **kw: calls.append(b) or real(b, **kw))
    one = sa.Basis.from_callable(lambda x: x[0] ** 3 / (1 + x[0] ** 2) + 0.25 * x[0], N=1, name="cached")
    two = sa.Basis.from_callable(lambda x: x[0] ** 3 / (1 + x[0] ** 2) + 0.25 * x[0], N=1, name="cached")
    assert gr.growth(one) is gr.growth(one) and gr.growth(two) == gr.growth(one)
    assert len(calls) == 1 and list(tmp_path.glob("growth_*.json"))
    monkeypatch.setattr(gr, "_BY_KEY", {})  # a new process: read from disk, not sampled again
    three = sa.Basis.from_callable(lambda x: x[0] ** 3 / (1 + x[0] ** 2) + 0.25 * x[0], N=1, name="cached")
    assert gr.growth(three) == gr.growth(one) and len(calls) == 1


def _c2(coefficient):
    """A (C2) basis with an expression of its own (the warning is once per expression)."""
    return sa.Basis.from_callable(lambda x: [x[0], coefficient * x[0] ** 2], N=1, name=f"sq{coefficient}")


def test_simulate_and_batch_warn_once_per_basis(fresh):
    basis = _c2(0.37)
    plant = sa.Plant(theta=[0.2, 0.01], b=2.0, basis=basis)
    law = sa.AdaptiveLaw(2)
    sc = sa.paper_scenario(seed=0, steps=20, amplitude=0.1)
    with pytest.warns(GrowthWarning, match=r"basis 'sq0.37' \(N=1, d=2\) is not \(C1\)") as rec:
        sa.simulate(plant, law, sc, [0.0, 0.0, 1.0, 0.0, 0.0])
    assert len([w for w in rec if issubclass(w.category, GrowthWarning)]) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error", GrowthWarning)  # once: not again for the same basis
        sa.simulate(plant, law, sc, [0.0, 0.0, 1.0, 0.0, 0.0])
        sa.simulate_batch(plant, law, [sc, sc], [0.0, 0.0, 1.0, 0.0, 0.0], backend=sa.Backend.CASADI)
    plant2 = sa.Plant(theta=[0.2, 0.01], b=2.0, basis=_c2(0.38))
    with pytest.warns(GrowthWarning):
        sa.simulate_batch(plant2, law, [sc, sc], [0.0, 0.0, 1.0, 0.0, 0.0], backend=sa.Backend.CASADI)
    assert issubclass(GrowthWarning, sa.SymadaptWarning)


def test_no_warning_for_c1(fresh, example):
    with warnings.catch_warnings():
        warnings.simplefilter("error", GrowthWarning)
        sa.simulate(example.plant, example.law, sa.paper_scenario(steps=5), example.initial)
        sa.AdaptiveController(example.plant.basis, example.law, example.initial)


def test_codegen_and_the_controller_warn(fresh, tmp_path):
    from symadapt import codegen as cg

    with pytest.warns(GrowthWarning):
        cg.generate(tmp_path / "c", what=cg.What.CONTROLLER, basis=_c2(0.41))
    with pytest.warns(GrowthWarning):
        sa.AdaptiveController(_c2(0.42), sa.AdaptiveLaw(2), [0.0, 0.0, 1.0, 0.0, 0.0])


def test_campaign_warns_through_its_runs(fresh):
    """A campaign runs simulate_batch per task: a (C2) plant warns (here in this process, serial)."""
    from symadapt.campaign import loads_config, run

    cfg = loads_config("""
[campaign]
name = "c2"
runs = 2
steps = 20
chunk_size = 2
[[plants]]
name = "quadratic"
basis = "poly"
degree = 2
theta = [0.2, 0.0123]
b = 2.0
[[scenarios]]
name = "s"
initial = [0.0, 0.0, 1.0, 0.0, 0.0]
setpoints = [[0, 1.0]]
[[laws]]
kind = "paper"
""")
    with pytest.warns(GrowthWarning, match="poly2n1"):
        run(cfg)


def test_symadapt_does_not_import_proofs_checks():
    """The growth rule lives in symadapt; proofs_checks.sector imports it, not the other way round."""
    from test_architecture import import_graph

    graph = import_graph()
    assert "symadapt.growth" in graph["proofs_checks.sector"]
    assert not [m for m, deps in graph.items() if m.startswith("symadapt") and any(
        d.startswith("proofs_checks") for d in deps)]


# -- callables written with math / numpy ------------------------------------------------------------
def _helper(v):
    return np.tanh(v)


class _Callable:
    def __call__(self, x):
        return math.cos(x[0])


@pytest.mark.parametrize("fn,names,counterpart", [
    (lambda x: math.sin(x[0]), ["math.sin"], "casadi.sin instead of math.sin"),
    (lambda x: [x[0], np.exp(x[0])], ["numpy.exp"], "casadi.exp instead of numpy.exp"),
    (lambda x: np.maximum(x[0], 0.0), ["numpy.maximum"], "casadi.fmax instead of numpy.maximum"),
    (lambda x: np.array([x[0], x[0] ** 2]), ["numpy.array"], "casadi.vertcat instead of numpy.array"),
    (lambda x: np.linalg.norm(x), ["numpy.linalg.norm"], "casadi.norm_2 instead of numpy.linalg.norm"),
    (lambda x: _helper(x[0]), ["numpy.tanh"], "casadi.tanh"),
    (_Callable(), ["math.cos"], "casadi.cos"),
    (functools.partial(lambda x, k: math.exp(k * x[0]), k=2.0), ["math.exp"], "casadi.exp"),
])
def test_from_callable_names_math_and_numpy_functions(fn, names, counterpart):
    assert sa.basis.foreign_functions(fn) == names
    with pytest.raises(sa.ParameterTypeError) as exc:
        sa.Basis.from_callable(fn, N=1)
    assert exc.value.parameter == "fn" and counterpart in str(exc.value)
    assert "calling " + names[0] in str(exc.value)


def test_from_callable_accepts_casadi_and_numpy_constants():
    b = sa.Basis.from_callable(lambda x: [np.pi * x[0], cs.tanh(x[0]), np.float64(2.0) * cs.fmax(x[0], 0)], N=1)
    assert b.d == 3 and sa.basis.foreign_functions(lambda x: np.pi * x[0]) == []


def test_from_callable_nan_from_a_hidden_math_call():
    """A math function the code reader cannot see (an attribute of a plain object) still gives a
    plain error: CasADi turns the symbol into nan (or, in other versions, raises)."""
    import types

    ns = types.SimpleNamespace(sin=math.sin)
    assert sa.basis.foreign_functions(lambda x: ns.sin(x[0])) == []
    with pytest.raises(sa.ParameterTypeError, match=r"not math\.sin|works on CasADi SX symbols") as exc:
        sa.Basis.from_callable(lambda x: ns.sin(x[0]) + x[0], N=1)
    assert exc.value.parameter == "fn"


def test_sampling_in_blocks_is_the_whole_evaluation_bit_for_bit(monkeypatch):
    """phi is evaluated a bounded block of points at a time (memory bounded for any N and d)."""
    import numpy as np

    from symadapt import growth as G

    basis = sa.Basis.polynomial(2, N=3, constant=True)
    whole = G.sample(basis)
    pts = whole.points_at(np.arange(whole.size))
    ref = np.linalg.norm(np.array(basis.function.map(whole.size)(pts.T)).T, axis=1)
    assert np.array_equal(whole.norms, ref) and np.array_equal(whole.x_norms, np.linalg.norm(pts, axis=1))
    assert pts[0].tolist() == [0.0, 0.0, 0.0] and np.allclose(np.linalg.norm(pts[1:], axis=1), whole.x_norms[1:])
    monkeypatch.setattr(G, "_BLOCK_DOUBLES", 1000)  # 142 blocks of 142 points (the last one padded)
    blocks = G.sample(basis)
    assert np.array_equal(blocks.norms, whole.norms) and np.array_equal(blocks.x_norms, whole.x_norms)
    assert blocks.finite and whole.finite
    inf = sa.Basis.from_callable(lambda x: cs.exp(x[0]), N=1)  # finite at the probes, overflows at large radii
    assert not G.sample(inf).finite
