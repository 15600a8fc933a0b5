"""The generated C agrees with Python on overflow, and keeps (12) exactly in double and float
(issue 11): STATUS_OVERFLOW where ``AdaptiveLaw.step`` raises NumericalOverflowError, and
|b_t| >= rho |b_{t-1}|, b_t != 0 compared with fractions on the C results, underflow and
subnormal inputs included."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from _codegen_support import UpdateLib, needs_gcc

import symadapt as sa
from symadapt import codegen as cg

pytestmark = [pytest.mark.codegen, needs_gcc]
OVERFLOW = 4
RHO = sa.SingularityAvoidingGain().rho


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    out = {}
    for precision in cg.Precision:
        tmp = tmp_path_factory.mktemp(f"num_{precision.value}")
        code = cg.generate(tmp / "gen", prefix="nu", precision=precision, d=1)
        out[precision] = UpdateLib(code, tmp)
    return out


def _rows(cases):
    est, chi, g, y = zip(*cases)
    return np.array(est, float), np.array(chi, float), np.array(g, float), np.array(y, float)


def test_overflow_status_agrees_with_python(libs):
    cases = [([0.0, 1.0, 0.0, 0.0], [0.0, 1.0], 1e155, 1.0),     # ||w||^2 = inf
             ([0.0, 1.0, 1e308, 0.0], [0.0, 1.0], 2.0, 1.0),     # D0 = inf
             ([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)]       # an ordinary step
    c = libs[cg.Precision.DOUBLE](*_rows(cases))
    law = sa.AdaptiveLaw(1)
    for k, case in enumerate(cases):
        try:
            law.step(*case)
            raised = False
        except sa.NumericalOverflowError:
            raised = True
        assert (c["status"][k] == OVERFLOW) == raised, (case, c["status"][k])
    assert c["status"][2] == 0


def _exact_promise(b_prev, b_next):
    return b_next != 0 and np.isfinite(b_next) and Fraction(abs(b_next)) >= Fraction(RHO) * Fraction(abs(b_prev))


def _underflow_family(b, u, ebar_over_bu, n=200):
    """Steps like the reproducer of issue 11: f0 / ||w||^2 underflows, the true update ~ b."""
    rng = np.random.default_rng(1)
    cases = []
    for _ in range(n):
        bb = b * rng.uniform(0.5, 2.0)
        uu = u * rng.uniform(0.5, 2.0)
        ebar = ebar_over_bu * abs(bb * uu) * rng.uniform(0.5, 2.0)
        cases.append(([0.0, bb, 0.0, 0.0], [0.0, uu], 0.0, ebar + bb * uu))
    return cases


def test_double_build_keeps_the_guarantee_exactly(libs):
    cases = _underflow_family(-4.656722275298281e-222, 9.427873023407259e101, 0.535)
    cases += [([0.0, 2.0 ** -1074, 0.0, 0.0], [0.0, 1.0], 0.0, -4.94e-324),
              ([0.0, -4.656722275298281e-222, 0.0, 0.0], [0.0, 9.427873023407259e101], 0.0, -2.043703025785041e-120)]
    est, chi, g, y = _rows(cases)
    c = libs[cg.Precision.DOUBLE](est, chi, g, y)
    assert np.all(c["status"] == 0)
    assert all(_exact_promise(b0, b1) for b0, b1 in zip(est[:, 1], c["estimate_next"][:, 1], strict=True))
    assert np.all((c["gamma"] >= 0.1) & (c["gamma"] <= 1.9))


def test_float_build_keeps_the_guarantee_exactly(libs):
    # the float analogue of the reproducer: b = 1.17e-37 (normal), f0 / ||w||^2 subnormal
    cases = _underflow_family(-1.17e-37, 1e8, 0.535)
    cases += [([0.0, float(np.float32(2.0 ** -149)), 0.0, 0.0], [0.0, 1.0], 0.0, -float(np.float32(2.0 ** -149)))]
    est, chi, g, y = (a.astype(np.float32).astype(np.float64) for a in _rows(cases))
    c = libs[cg.Precision.FLOAT](est, chi, g, y)
    assert np.all(c["status"] == 0)
    assert all(_exact_promise(b0, b1) for b0, b1 in zip(est[:, 1], c["estimate_next"][:, 1], strict=True))
    assert np.all((c["gamma"] >= np.float32(0.1)) & (c["gamma"] <= np.float32(1.9)))
