"""(12) in floating point for a law without the guard structure (proofs_checks/fpsearch.py): the
search refutes a guard-less law in binary64 and binary32, the counterexample holds in CasADi
and in the generated C, and the paper's (guarded) law is not flagged."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from _codegen_support import UpdateLib, needs_gcc
from test_mutants import GuardLess

import symadapt as sa
from proofs_checks import fpsearch, run_claim
from proofs_checks.evidence import Expect, Method, Verdict
from symadapt import codegen as cg

RHO = Fraction(sa.SingularityAvoidingGain().rho)


def _broken(b, b_t):
    return b_t == 0 or Fraction(abs(b_t)) < RHO * Fraction(abs(b))


@pytest.mark.parametrize("precision", ["fp64", "fp32"])
@pytest.mark.parametrize("d", [1, 3])
def test_guard_less_law_is_refuted_with_a_counterexample(precision, d):
    r = run_claim(f"gain-12-{precision}", GuardLess(d), expected=Expect.HOLD)
    assert r.verdict is Verdict.REFUTED and r.method is Method.FLOAT_SEARCH and not r.ok, r.detail
    m = r.counterexample
    assert _broken(m["b"], m["b_t"]) and np.isfinite(m["estimate"]).all()
    if precision == "fp64":  # the law's Function evaluated by CasADi (double) gives the same b_t
        new = np.array(GuardLess(d).casadi_function()(m["estimate"], m["chi"], m["g"], m["y"])[0]).ravel()
        assert new[d] == m["b_t"] and np.isfinite(new).all()


def test_the_issue_point_is_found_and_not_only_it():
    law = GuardLess(1)
    r = fpsearch.search(law, "fp64", why="no guard")
    assert r.verdict is Verdict.REFUTED
    assert r.counterexample["b"] == fpsearch.ISSUE_POINT["b"] and r.counterexample["ratio"] < 3e-4
    # the directed points alone (the issue's point removed) find counterexamples too
    est, chi, g, y = (a[1:] for a in fpsearch.points(law, "fp64"))
    nxt = fpsearch.evaluate(law, "fp64", est, chi, g, y)
    fine = np.isfinite(nxt).all(axis=1)
    assert sum(_broken(est[k, 1], nxt[k, 1]) for k in np.flatnonzero(fine)) >= 3


@pytest.mark.parametrize("precision", ["fp64", "fp32"])
def test_guarded_law_has_no_counterexample_in_the_search(precision):
    # the guard's proof (gain-12-fp64/-fp32) says none exists: the search must agree
    r = fpsearch.search(sa.AdaptiveLaw(2), precision, why="searched on purpose")
    assert r.verdict is Verdict.HOLDS_NUMERICALLY and r.samples > 5000, r.detail


def test_policy_without_exact_test_is_searched():
    r = run_claim("gain-12-fp64", sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0)), expected=Expect.HOLD)
    assert r.verdict is Verdict.REFUTED and r.counterexample["b_t"] == 0, r.detail  # b_t = 0 exactly
    assert "GainPolicy.accepts" in r.detail


@pytest.mark.codegen
@needs_gcc
@pytest.mark.parametrize("precision", [cg.Precision.DOUBLE, cg.Precision.FLOAT])
def test_counterexample_holds_in_the_generated_c(precision, tmp_path):
    law = GuardLess(1)
    fp = "fp64" if precision is cg.Precision.DOUBLE else "fp32"
    m = fpsearch.search(law, fp, why="no guard").counterexample
    code = cg.generate(tmp_path / "gen", prefix="gl", precision=precision, law=law)
    lib = UpdateLib(code, tmp_path)
    c = lib(np.array([m["estimate"]]), np.array([m["chi"]]), np.array([m["g"]]), np.array([m["y"]]))
    assert c["status"][0] == 0
    assert c["estimate_next"][0, 1] == m["b_t"] and _broken(m["b"], c["estimate_next"][0, 1])


@pytest.mark.codegen
@needs_gcc
def test_binary32_evaluation_is_the_float_build(tmp_path):
    # the search's binary32 evaluator rounds as the float C build does, bit for bit
    law = GuardLess(2)
    est, chi, g, y = (a[:4000] for a in fpsearch.points(law, "fp32"))
    code = cg.generate(tmp_path / "gen", prefix="gf", precision=cg.Precision.FLOAT, law=law)
    c = UpdateLib(code, tmp_path)(est, chi, g, y)
    py = fpsearch.evaluate(law, "fp32", est, chi, g, y)
    fine = np.isfinite(py).all(axis=1) & (c["status"] == 0)
    assert fine.sum() > 1000
    np.testing.assert_array_equal(c["estimate_next"][fine], py[fine])
