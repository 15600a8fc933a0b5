"""Open extension points: a gain policy and a law defined here, in the test file only,
registered nowhere, run through simulate, simulate_batch (bit for bit), the C code
generator (strict compile) and the proofs of (25), (12), (27), (28) unchanged."""

from __future__ import annotations

import shutil
import subprocess

import casadi as cs
import numpy as np
import pytest

import proofs_checks as pc
import symadapt as sa
from proofs_checks.evidence import Expect, Verdict
from symadapt import codegen as cg
from symadapt.law import terms

STRICT = ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", "-c")
GCC = shutil.which("gcc")


class TwoPointGain(sa.GainPolicy):
    """gamma_t in {low, high}: whichever keeps |b_t| larger.

    b_t(gamma) = b_{t-1} + gamma c_t is linear in gamma; the set where |b_t| < rho |b_{t-1}|
    is an interval around gamma0 = -b_{t-1}/c_t of relative half-width rho, which cannot hold
    both points when (1 + rho)/(1 - rho) <= high/low. So the better point keeps
    |b_t| >= rho |b_{t-1}| for rho = (high - low)/(high + low); half of it is declared.
    """

    def __init__(self, low: float = 0.5, high: float = 1.5):
        self.gamma_min, self.gamma_max, self.nominal = low, high, high
        self.rho = 0.5 * (high - low) / (high + low)

    @property
    def guarantee(self) -> float:
        return self.rho

    def expression(self, b_prev, c):
        lo, hi = self.gamma_min, self.gamma_max
        return cs.if_else(cs.fabs(b_prev + hi * c) >= cs.fabs(b_prev + lo * c), hi, lo)


class OverclaimingGain(TwoPointGain):
    """The same rule declaring a ratio it does not keep: the checks must refute it."""

    @property
    def guarantee(self) -> float:
        return 0.9


class WideNormalizationLaw(sa.EstimatorLaw):
    """The paper's update with the larger normalization ||w_t||^2 + 1 (composed from the
    package's terms): the step is shorter, (27) still holds."""

    label = "wide-norm"

    def __init__(self, d: int, gain: sa.GainPolicy):
        self.d, self.gain = d, gain

    def dead_zone_size(self, estimate, g):
        return terms.dead_zone_size(estimate[self.d + 2], estimate[self.d + 1], g)

    def expressions(self, estimate, chi, g, y):
        d = self.d
        ebar = terms.identification_error(terms.parameters(estimate, d), chi, y)
        D0 = self.dead_zone_size(estimate, g)
        f0 = terms.dead_zone(ebar, D0)
        w = terms.update_direction(chi, ebar, g)
        norm2 = terms.normalization(chi, g) + 1
        step = f0 / norm2
        gamma = self.gain.gamma_expression(estimate[d], step * w[d])
        return dict(estimate_next=terms.relaxed_update(estimate, gamma, step, w), gamma=gamma, ebar=ebar, f0=f0,
                    D0=D0, active=f0 != 0, norm2=norm2)


LAWS = {
    "two-point gain": lambda d: sa.AdaptiveLaw(d, gain=TwoPointGain()),
    "wide-norm law": lambda d: WideNormalizationLaw(d, sa.SingularityAvoidingGain()),
}


@pytest.mark.parametrize("make", LAWS.values(), ids=LAWS.keys())
def test_simulate_and_batch_bit_for_bit(make):
    ex = sa.paper_example(seed=2, steps=200)
    law = make(1)
    scenarios = [sa.paper_scenario(seed=s, steps=200, G=G) for s in range(4) for G in (1.0, 3.0)]
    batch = sa.simulate_batch(ex.plant, law, scenarios, ex.initial, backend=sa.Backend.COMPILED)
    for i, sc in enumerate(scenarios):
        one = sa.simulate(ex.plant, law, sc, ex.initial)
        run = batch.run(i)
        assert one.diverged_at is None and run.diverged_at is None
        for k in ("y", "u", "estimate", "gamma", "ebar", "f0", "D0"):
            assert np.array_equal(getattr(run, k), getattr(one, k), equal_nan=True), k
    if isinstance(law.gain, TwoPointGain):
        assert np.all(np.isin(batch.gamma[:, 1:], (0.5, 1.5)))
    assert np.all(batch.V[:, 1:] <= batch.V[:, :-1] * (1 + 1e-12))  # (28) along the runs


@pytest.mark.codegen
@pytest.mark.skipif(GCC is None, reason="gcc not found")
@pytest.mark.parametrize("make", LAWS.values(), ids=LAWS.keys())
@pytest.mark.parametrize("what", list(cg.What))
def test_generated_c_compiles_strict(make, what, tmp_path):
    law = make(2)
    code = cg.generate(tmp_path, law=law, what=what, basis=sa.Basis.linear(2), prefix="ext")
    assert law.describe() in code.source.read_text()
    proc = subprocess.run([GCC, *STRICT, str(code.source), "-o", str(tmp_path / "ext.o")], capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]


@pytest.mark.parametrize("claim", ["gain-25", "gain-12", "lyapunov-27a", "lyapunov-27b", "lyapunov-28"])
@pytest.mark.parametrize("make", LAWS.values(), ids=LAWS.keys())
def test_proofs_take_the_law_they_are_given(make, claim):
    r = pc.run_claim(claim, make(1), expected=Expect.HOLD)
    assert r.verdict is Verdict.PROVED, r


def test_a_policy_that_overclaims_is_refuted():
    r = pc.run_claim("gain-12", sa.AdaptiveLaw(1, gain=OverclaimingGain()), expected=Expect.HOLD)
    assert r.verdict is Verdict.REFUTED and not r.ok
