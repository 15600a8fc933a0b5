"""The falsifier's objectives about the gain policy (proofs_checks/objectives.py): ``gain-nearest``
finds the policy mutants that the SMT claims refute (no selection margin, quotient floor 2, the
nominal gain tested with rho), on admissible closed-loop runs, re-simulated; the paper's law is
not flagged. The fourth mutant (sign(0) = +1 in the update, no guard) differs from the paper's law
only where ebar_t = 0 and the dead zone is active, i.e. D0 < 0, which no admissible run reaches
(D_0, eps_0 >= 0 and both non-decreasing): its runs are the paper's law's, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from test_mutants import NoMargin, NominalWithRho, QuotientFloorTwo, SignZeroPlus

import proofs_checks as pc
import symadapt as sa
from proofs_checks import objectives
from proofs_checks.tolerances import GAIN_TOL

# the small-gain plant with a wrong-sign initial b: b_t must cross zero, so the policy acts
PLANT = dict(b=0.2, b0=-0.5)
RHO = sa.SingularityAvoidingGain().rho


#: the gain-nearest search of each policy mutant, run once (seeded: the same arguments give the same
#: result) for the tests that read it
_SEARCHES: dict = {}


def _gain_nearest(gain):
    """``pc.falsify("gain-nearest", gain=gain)`` on :data:`PLANT`, once per policy."""
    key = (type(gain), repr(gain))
    if key not in _SEARCHES:
        _SEARCHES[key] = pc.falsify("gain-nearest", gain=gain, **PLANT)
    return _SEARCHES[key]


def _again(r, gain):
    plant = sa.Plant(theta=[-0.5], b=0.2, basis=sa.Basis.paper())
    return sa.simulate(plant, sa.AdaptiveLaw(1, gain=gain), r.scenario, r.initial)


@pytest.mark.parametrize("gain", [NoMargin(), QuotientFloorTwo(), NominalWithRho()],
                         ids=["no-margin", "quotient-floor-2", "nominal-with-rho"])
def test_gain_nearest_finds_the_policy_mutant(gain):
    r = _gain_nearest(gain)
    assert r.violation and r.margin > 0 and r.scenario.bounds_hold(), r.summary()
    run = _again(r, gain)  # an independent re-simulation of the reported inputs breaks the claim
    q = objectives.nearest_gain_breach(run_law := sa.AdaptiveLaw(1, gain=gain), RHO, run.b, run.eps, run.gamma,
                                       run.ebar, run.u)
    assert run_law.gain is gain and np.nanmax(q) == r.worst > GAIN_TOL
    # at the step found the law stored b_{t-1} (its guard acted) or took a gain that is not the nearest
    t = r.t
    assert run.b[t] == run.b[t - 1] or run.gamma[t] != gain.nominal


def test_the_nominal_test_mutant_needs_the_boundary_search():
    """Its bug lives in a band of relative width 2^-21 above rho: the Monte Carlo sample misses it,
    the search aimed at the nominal gain's ratio = rho finds it."""
    r = _gain_nearest(NominalWithRho())
    assert r.violation and r.mc_best < 0


@pytest.mark.parametrize("objective", ["min-ratio", "gain-nearest"])
@pytest.mark.parametrize("plant", [PLANT, dict(G=3.0, b0=4.0)], ids=["small-gain", "section-5"])
def test_the_paper_law_is_not_flagged(objective, plant):
    r = pc.falsify(objective, **plant)
    assert not r.violation and r.margin <= 0, r.summary()
    if objective == "min-ratio":
        assert r.worst >= RHO  # the smallest |b_t|/|b_(t-1)| found, against the promised 0.5


def test_sign_zero_mutant_runs_as_the_paper_law():
    r = pc.falsify("gain-nearest", law=SignZeroPlus(1), **PLANT)
    assert not r.violation, r.summary()
    plant = sa.Plant(theta=[-0.5], b=0.2, basis=sa.Basis.paper())
    mutant = sa.simulate(plant, SignZeroPlus(1), r.scenario, r.initial)
    paper = sa.simulate(plant, sa.AdaptiveLaw(1), r.scenario, r.initial)
    np.testing.assert_array_equal(mutant.estimate, paper.estimate)
    assert np.all(paper.D0[1:] >= 0)  # where ebar = 0 the dead zone is inactive: the mutation never acts
    # the per-step claim over every state (D0 < 0 included) refutes it
    assert pc.run_claim("gain-12", SignZeroPlus(1)).verdict is pc.Verdict.REFUTED


def test_min_ratio_finds_a_guard_less_fixed_gain():
    r = pc.falsify("min-ratio", gain="fixed:1", **PLANT)
    assert r.violation and r.worst < RHO
    b = np.abs(_again(r, sa.FixedGain(1.0)).b)
    assert np.min(b[1:] / b[:-1]) == r.worst


def test_gain_objectives_need_a_policy():
    from symadapt.baselines import RLS

    with pytest.raises(sa.ValidationError, match="^objective: expected gain-nearest needs an AdaptiveLaw"):
        pc.falsify("gain-nearest", law=RLS(1))
    with pytest.raises(sa.ValidationError, match="selection_ratio.*FixedGain"):
        pc.falsify("gain-nearest", gain="fixed:1")
    assert pc.falsify("min-ratio", law=RLS(1), steps=5, samples=8, starts=1).worst > 0  # any law has b_t
