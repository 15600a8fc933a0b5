"""Every "proved" earns its word (issue 15): each check is fed a mutant defined here, which
the checker of before reported proved (or did not check), and must refute or refuse it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as cs
import pytest
import z3

import proofs_checks as pc
import symadapt as sa
from proofs_checks import _prover, run_claim
from proofs_checks.evidence import Expect, Method, Verdict
from symadapt.law import terms

DOCS = Path(__file__).resolve().parent.parent / "docs"


def _parts(law, estimate, chi, g, y):
    d = law.d
    ebar = terms.identification_error(terms.parameters(estimate, d), chi, y)
    D0 = law.dead_zone_size(estimate, g)
    return ebar, D0, terms.dead_zone(ebar, D0), terms.update_direction(chi, ebar, g)


class SignZeroPlus(sa.AdaptiveLaw):
    """The update uses sign(0) = +1 while the policy sees sign(ebar) = 0 (gain-12's missing case)."""

    label = "sign-zero-plus"

    def expressions(self, estimate, chi, g, y):
        d = self.d
        ebar, D0, f0, w = _parts(self, estimate, chi, g, y)
        w_plus = cs.vertcat(chi * cs.if_else(ebar >= 0, 1, -1), g, 1)
        norm2 = terms.normalization(chi, g)
        step = f0 / norm2
        gamma = self.gain.gamma_expression(estimate[d], step * w[d])
        return dict(estimate_next=terms.relaxed_update(estimate, gamma, step, w_plus), gamma=gamma, ebar=ebar, f0=f0,
                    D0=D0, active=f0 != 0, norm2=norm2)


class NoG2(sa.AdaptiveLaw):
    """A subclass (the documented way to check one's own law) without g^2 in the normalization."""

    label = "no-g2"

    def expressions(self, estimate, chi, g, y):
        d = self.d
        ebar, D0, f0, w = _parts(self, estimate, chi, g, y)
        norm2 = 1 + cs.sumsqr(chi)
        step = f0 / norm2
        gamma = self.gain.gamma_expression(estimate[d], step * w[d])
        return dict(estimate_next=terms.relaxed_update(estimate, gamma, step, w), gamma=gamma, ebar=ebar, f0=f0,
                    D0=D0, active=f0 != 0, norm2=norm2)


class NoG2Reported(NoG2):
    """The same update, reporting the paper's ||w||^2 as its normalization."""

    label = "no-g2-reported"

    def expressions(self, estimate, chi, g, y):
        return dict(super().expressions(estimate, chi, g, y), norm2=terms.normalization(chi, g))


class OwnPolicy(sa.AdaptiveLaw):
    """Reads another policy object than law.gain: the free-gamma twin would not be this law."""

    label = "own-policy"
    policy = sa.FixedGain(0.5)

    def expressions(self, estimate, chi, g, y):
        out = super().expressions(estimate, chi, g, y)
        d = self.d
        ebar, D0, f0, w = _parts(self, estimate, chi, g, y)
        step = f0 / terms.normalization(chi, g)
        gamma = self.policy.gamma_expression(estimate[d], step * w[d])
        return dict(out, estimate_next=terms.relaxed_update(estimate, gamma, step, w), gamma=gamma)


@dataclass(frozen=True)
class ClampAt2(sa.SingularityAvoidingGain):
    """Uses gamma_max = 2 internally while declaring 1.9: correct at nominal 1, not at 1.5."""

    def select(self, b_prev, c, b_next):
        gn, gmin, rs = self.nominal, self.gamma_min, self.rho_select
        keep = self.accepts(b_prev, b_next(gn))
        gamma0 = -b_prev / cs.if_else(c == 0, 1, c)
        lo, hi = gamma0 * (1 - rs), gamma0 * (1 + rs)
        take_lo = cs.logic_and(lo >= gmin, cs.logic_or(hi > 2, (gn - lo) <= (hi - gn)))
        return cs.if_else(keep, gn, cs.if_else(take_lo, lo, hi))


@dataclass(frozen=True)
class FartherEdge(sa.SingularityAvoidingGain):
    """Takes the farther admissible edge: gamma in range, ratio kept, but not the nearest gain."""

    def select(self, b_prev, c, b_next):
        gn, gmin, gmax, rs = self.nominal, self.gamma_min, self.gamma_max, self.rho_select
        keep = self.accepts(b_prev, b_next(gn))
        gamma0 = -b_prev / cs.if_else(c == 0, 1, c)
        lo, hi = gamma0 * (1 - rs), gamma0 * (1 + rs)
        take_lo = cs.logic_and(lo >= gmin, cs.logic_or(hi > gmax, (gn - lo) > (hi - gn)))
        return cs.if_else(keep, gn, cs.if_else(take_lo, lo, hi))


class DeclaresTooWide(sa.GainPolicy):
    """gamma_t = 1 always, declaring gamma_max = 2.5: (25) needs the declared gamma_max < 2."""

    gamma_min, gamma_max, nominal = 0.5, 2.5, 1.0

    def expression(self, b_prev, c):
        return cs.SX(1.0)


class InexactTest(sa.SingularityAvoidingGain):
    """The test before the floating-point fix: fl(rho |b|) compared, no scaling, no b_t != 0."""

    def accepts(self, b_prev, b_next):
        return cs.fabs(b_next) >= self.rho * cs.fabs(b_prev)

    def accepted_floor(self, b_prev):
        return None  # the ratio alone is under test here


class FloorTooHigh(sa.SingularityAvoidingGain):
    """Promises the control |b_t| >= |b_{t-1}|, which a step that shrinks b breaks."""

    def accepted_floor(self, b_prev):
        return cs.fabs(b_prev)


def test_split_coverage_is_proved_by_the_helper():
    x = z3.Real("x")
    # x^2 > 0 holds on each listed case, but the split forgets x = 0
    assert _prover.prove([], x * x > 0, cases=[(x > 0,), (x < 0,)]).status == "uncovered"
    assert _prover.prove([x != 0], x * x > 0, cases=[(x > 0,), (x < 0,)]).status == "unsat"


def test_gain12_missing_case_is_refuted():
    r = run_claim("gain-12", SignZeroPlus(1))
    assert r.verdict is Verdict.REFUTED, r
    cex = r.counterexample
    assert cex["b"] == 1.0 and cex["b_next"] == -0.25


@pytest.mark.parametrize("law", [NoG2(1), NoG2Reported(1)], ids=["no-g2", "no-g2-reported"])
def test_subclass_is_checked_on_its_own_expressions(law):
    for claim in ("lyapunov-identity", "lyapunov-exact", "lyapunov-27a", "projection-20"):
        r = run_claim(claim, law)
        assert r.verdict is Verdict.REFUTED, (claim, r)


def test_law_reading_another_policy_is_refused():
    with pytest.raises(sa.ValidationError, match=r"^law: expected a law whose expressions take gamma_t once"):
        run_claim("lyapunov-identity", OwnPolicy(1))
    with pytest.raises(sa.ValidationError, match=r"^law: expected a law whose expressions take gamma_t once"):
        run_claim("lyapunov-exact", OwnPolicy(1))


def test_policy_is_checked_over_its_parameter_domain():
    import proofs_checks.policy  # noqa: F401 (pc.policy)

    law = sa.AdaptiveLaw(1, gain=ClampAt2())
    r = run_claim("gain-25", law, expected=Expect.HOLD)
    assert r.verdict is Verdict.REFUTED and not r.ok, r
    assert "over the declared parameter domain" in r.detail and r.counterexample["nominal"] > 1.0
    # at the defaults alone the mutant is correct: the instance check passes
    assert pc.policy.check(ClampAt2(), "range", symbolic=False)["status"] == "unsat"


def test_farther_edge_is_refuted_by_gain_nearest():
    r = run_claim("gain-nearest", sa.AdaptiveLaw(1, gain=FartherEdge()), expected=Expect.HOLD)
    assert r.verdict is Verdict.REFUTED, r
    assert run_claim("gain-nearest", sa.AdaptiveLaw(1)).verdict is Verdict.PROVED
    assert run_claim("gain-nearest", sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0))).verdict is Verdict.NOT_CHECKABLE


def test_declared_gamma_max_below_two_is_checked():
    r = run_claim("gain-25", sa.AdaptiveLaw(1, gain=DeclaresTooWide()), expected=Expect.HOLD)
    assert r.verdict is Verdict.REFUTED and "declared range" in r.detail, r


def test_identity_last_step_is_checked():
    # the identity holds for every gamma, but -2 gamma f0 (B* - s n)/N <= 0 needs gamma > 0:
    # a declared range reaching below 0 leaves the last step unproved
    class Half(sa.GainPolicy):
        gamma_min, gamma_max, nominal = -0.5, 1.0, 0.5

        def expression(self, b_prev, c):
            return cs.SX(0.5)

    r = run_claim("lyapunov-identity", sa.AdaptiveLaw(1, gain=Half()))
    assert r.verdict is Verdict.INCONCLUSIVE and "last step" in r.detail, r
    ok = run_claim("lyapunov-identity", sa.AdaptiveLaw(1))
    assert ok.verdict is Verdict.PROVED and "last step" in ok.detail


def test_trajectory_claims_say_what_they_check():
    by = pc.claims.BY_ID
    assert "ktl-30" not in by and "ktl-34" not in by
    assert "says nothing about (35)" in by["ratio-30"].statement
    assert "not a proof" in by["fit-34"].statement and set(by["fit-34"].expect.values()) == {Expect.INFO}
    assert by["ultimate-31"].statement.startswith("(35) => (31)")
    for cid in ("compat-14", "bound-10"):
        assert "close to a tautology" in by[cid].statement
    r = run_claim("ultimate-31", sa.AdaptiveLaw(1), quick=True)
    assert r.verdict is Verdict.PROVED and r.method is Method.REDUCTION and "conditional on (35)" in r.detail


def test_reduction_needs_its_premises():
    # the printed normalization fails (28) per step: no reduction, the runs decide
    r = run_claim("traj-28", sa.AdaptiveLaw(1, variant=sa.Variant.PRINTED_NORMALIZATION), quick=True)
    assert r.method is Method.TRAJECTORY and "no reduction (lyapunov-28 refuted)" in r.detail


def test_plant_claims_refuse_another_dimension():
    with pytest.raises(sa.ValidationError, match=r"^law: expected a d = 1 law"):
        run_claim("bound-10", sa.AdaptiveLaw(2))


def test_g_nonneg_is_a_needed_assumption():
    r = run_claim("assume-g", sa.AdaptiveLaw(1))
    assert r.verdict is Verdict.REFUTED and r.ok and r.counterexample["lemma_a_step"]["g"] < 0, r
    assert "without delta_t >= 0: compat-14 proved" in r.detail


def test_bound32_coefficient():
    from proofs_checks import structure

    ex = sa.paper_example()
    assert structure.check_bound32(ex.plant, eps=0.5, D=1.0).verdict is Verdict.PROVED
    # a model mismatch the bound does not account for refutes (a)
    mis = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper(), true_f=lambda x: -0.5 * x[0] + 0.2)
    assert structure.check_bound32(mis, eps=0.5, D=1.0).verdict is Verdict.REFUTED


@pytest.mark.slow  # z3 bit-blasts the binary64 guard: the longest proof of the suite
@pytest.mark.parametrize("precision", ["fp64", "fp32"])
def test_floating_point_guard(precision):
    ok = run_claim(f"gain-12-{precision}", sa.AdaptiveLaw(1))
    assert ok.verdict is Verdict.PROVED and ok.method is Method.FLOAT, ok
    bad = run_claim(f"gain-12-{precision}", sa.AdaptiveLaw(1, gain=InexactTest()), expected=Expect.HOLD)
    assert bad.verdict is Verdict.REFUTED and not bad.ok, bad
    b, bt = bad.counterexample["b"], bad.counterexample["b_t"]
    assert bt == 0 or abs(bt) < 0.5 * abs(b) or abs(b) < 2.0 ** -1000  # a tiny b, where fl(rho |b|) rounds
    # no exact test: the law's graph is searched in the format, and b_t = 0 is found (fpsearch)
    assert run_claim(f"gain-12-{precision}", sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0))).verdict is \
        Verdict.REFUTED
    high = run_claim(f"gain-12-{precision}", sa.AdaptiveLaw(1, gain=FloorTooHigh()), expected=Expect.HOLD)
    assert high.verdict is Verdict.REFUTED, high
    m = high.counterexample
    assert abs(m["b_t"]) < abs(m["b"])  # the stored b_t is below the promised floor


def test_floating_point_structure_is_read_from_the_graph():
    from proofs_checks import floating

    class Unguarded(sa.AdaptiveLaw):
        """Computes the guard but stores the unguarded b_t."""

        def expressions(self, estimate, chi, g, y):
            out = super().expressions(estimate, chi, g, y)
            return dict(out, estimate_next=_unguarded(self, estimate, chi, g, y, out))

    ok, why = floating.guard_structure(Unguarded(1))
    assert not ok and "if_else" in why
    assert floating.guard_structure(sa.AdaptiveLaw(2))[0]


def _unguarded(law, estimate, chi, g, y, out):
    ebar, D0, f0, w = _parts(law, estimate, chi, g, y)
    step = terms.normalized_step(f0, terms.normalization(chi, g), D0)
    return terms.relaxed_update(estimate, out["gamma"], step, w)


def test_errata_numbers_and_entries():
    text = (DOCS / "errata.md").read_text()
    assert "1.1005" in text and "1.053" not in text
    assert "0.5004" in text and "0.4996 = rho_select" not in text
    for item in ("g_t >= 0", "1/|b|", "(A2)", "(10)", "D_0(t)"):
        assert item in text, item
    ids = {e.id for e in pc.errata.ERRATA}
    assert {"E5", "E6", "E7", "E8", "E9"} <= ids


def test_checks_doc_states_the_d_arithmetic_and_limit_of_every_claim():
    text = (DOCS / "checks.md").read_text()
    start = text.index("### Each row: the set of d, the arithmetic, the limit")
    table = text[start:text.index("## Claims, evidence and what is checked")]
    rows = [line.split("|") for line in table.splitlines() if line.startswith("| `")]
    listed = [cid.strip("` ") for row in rows for cid in row[1].split(",")]
    assert sorted(listed) == sorted(pc.claims.BY_ID), sorted(set(listed) ^ set(pc.claims.BY_ID))
    assert all(len(row) == 6 and all(cell.strip() for cell in row[1:5]) for row in rows)  # d, arithmetic, limit


def test_checks_doc_lists_every_claim_with_its_evidence():
    text = (DOCS / "checks.md").read_text()
    table = text[text.index("## Claims, evidence and what is checked"):text.index("## Floating point")]
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    listed = {cid.strip("` ") for row in rows for cid in row.split("|")[1].split(",")}
    assert listed == set(pc.claims.BY_ID), sorted(listed ^ set(pc.claims.BY_ID))
