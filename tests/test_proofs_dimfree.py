"""(20), (27a), (27b), (28) for every d: the scalar theorem, the structural step and the report rows."""

from __future__ import annotations

import casadi as cs
import pytest

import proofs_checks as pc
import symadapt as sa
from proofs_checks import dimfree, run_claim
from proofs_checks.evidence import Expect, Method, Verdict
from symadapt import baselines as bl
from symadapt.law import terms

ANY = [k + "-any" for k in dimfree.KINDS]


class Rewritten(sa.AdaptiveLaw):
    """The paper's law written differently (one factor kappa, the norm by hand): the same function."""

    label = "rewritten"

    def expressions(self, estimate, chi, g, y):
        d = self.d
        ebar = y - cs.dot(chi, estimate[: d + 1])
        D0 = estimate[d + 2] + g * estimate[d + 1]
        f0 = cs.if_else(cs.fabs(ebar) >= D0, cs.fabs(ebar) - D0, 0)
        norm2 = cs.dot(chi, chi) + g * g + 1
        w = cs.vertcat(cs.sign(ebar) * chi, g, 1)
        gamma = self.gain.gamma_expression(estimate[d], f0 / norm2 * w[d])
        kappa = gamma * f0 / norm2
        return dict(estimate_next=estimate + kappa * w, gamma=gamma, ebar=ebar, f0=f0, D0=D0, active=f0 != 0,
                    norm2=norm2)


class FirstBasisTwice(sa.AdaptiveLaw):
    """N_t = ||w_t||^2 + phi_1^2: (27a) still holds at each d (N_t >= ||w_t||^2), but kappa depends on
    chi through phi_1, not only ||chi||^2: not the scalar form, so no proof for every d."""

    label = "first-basis-twice"

    def expressions(self, estimate, chi, g, y):
        d = self.d
        ebar = terms.identification_error(terms.parameters(estimate, d), chi, y)
        D0 = self.dead_zone_size(estimate, g)
        f0 = terms.dead_zone(ebar, D0)
        w = terms.update_direction(chi, ebar, g)
        norm2 = terms.normalization(chi, g) + chi[0] ** 2
        step = f0 / norm2
        gamma = self.gain.gamma_expression(estimate[d], step * w[d])
        return dict(estimate_next=terms.relaxed_update(estimate, gamma, step, w), gamma=gamma, ebar=ebar, f0=f0,
                    D0=D0, active=f0 != 0, norm2=norm2)


@pytest.mark.parametrize("claim", ANY)
def test_corrected_law_is_proved_for_every_d(claim):
    r = run_claim(claim, sa.AdaptiveLaw(1))
    assert r.verdict is Verdict.PROVED and r.ok and r.d == "1-5,8" and r.method is Method.DIMFREE, r
    assert "at d = 1, 2, 3, 4, 5, 8" in r.detail and "agreement lemma" in r.detail
    assert r.detail.startswith("proved at d = 1-5,8:") and "other d: not checked" in r.detail
    # the law's own d is checked too
    assert "d = 1, 2, 3, 4, 5, 7, 8" in run_claim(claim, sa.AdaptiveLaw(7)).detail


@pytest.mark.parametrize("variant", [v for v in sa.Variant if v is not sa.Variant.CORRECTED])
def test_printed_forms_are_refuted_with_a_point_of_the_law(variant):
    for claim in ANY:
        r = run_claim(claim, sa.AdaptiveLaw(1, variant=variant))
        assert r.verdict is Verdict.REFUTED and r.ok and r.counterexample, (claim, r)
        assert "scalar theorem" in r.detail and "refuted at d = 1" in r.detail


def test_scalar_theorem_alone():
    form = dimfree.form_of(sa.AdaptiveLaw(1))
    for kind in dimfree.KINDS:
        assert dimfree.prove_scalar(kind, form, 0.1, 1.9).status == "unsat", kind
    # gamma up to 2.5: (28) fails over the scalars (a model), (20) still holds (it holds for every gamma)
    assert dimfree.prove_scalar("lyapunov-28", form, 0.1, 2.5).status == "sat"
    assert dimfree.prove_scalar("projection-20", form, 0.1, 2.5).status == "unsat"
    printed = dimfree.form_of(sa.AdaptiveLaw(1, variant=sa.Variant.PRINTED_NORMALIZATION))
    out = dimfree.prove_scalar("lyapunov-27a", printed, 0.1, 1.9)
    assert out.status == "sat" and out.model["g"] > 1  # the printed N_t is ||w||^2 only at g in {0, 1}


def test_structure_is_semantic_and_checked_at_large_d():
    law = Rewritten(2)
    form = dimfree.form_of(law)
    assert dimfree.check_structure(law, form).status == "unsat"
    assert run_claim("lyapunov-27a-any", law).verdict is Verdict.PROVED
    assert dimfree.check_structure(sa.AdaptiveLaw(12), form).status == "unsat"
    # the form the law states is checked: the corrected form does not describe the printed law
    printed = sa.AdaptiveLaw(2, variant=sa.Variant.PRINTED_NORMALIZATION)
    assert dimfree.check_structure(printed, form).status == "sat"


def test_a_law_of_another_form_is_not_proved_for_every_d():
    law = FirstBasisTwice(1)
    assert run_claim("lyapunov-27a", law).verdict is Verdict.PROVED  # at d = 1
    r = run_claim("lyapunov-27a-any", law)
    assert r.verdict is Verdict.NOT_CHECKABLE and "not the adaptive law (corrected)'s form" in r.detail, r
    assert "at d = 1 alone: proved" in r.detail


def test_baselines():
    fdz = bl.FixedDeadZone(3, eps_bound=0.5, D_bound=1.0)
    for claim in ("lyapunov-27a-any", "lyapunov-27b-any", "lyapunov-28-any"):
        r = run_claim(claim, fdz, expected=Expect.HOLD)
        assert r.verdict is Verdict.PROVED and r.variant == "dead-zone" and "within the known bounds" in r.detail, r
    assert run_claim("projection-20-any", fdz).verdict is Verdict.NOT_CHECKABLE
    r = run_claim("lyapunov-28-any", bl.NormalizedGradient(1))
    assert r.verdict is Verdict.NOT_CHECKABLE and "no scalar form" in r.detail
    with pytest.raises(sa.ValidationError, match="law: expected a law with a gain policy"):
        run_claim("lyapunov-28-any", bl.BoxProjection(1, lower=(-5.0, 0.1), upper=(5.0, 10.0)))


def test_report_rows_beside_the_per_d_rows():
    rep = pc.run_all(d=(1, 2), variants=(sa.Variant.CORRECTED,), claims=["lyapunov-28", "lyapunov-28-any"], jobs=1,
                     extra_bases=False)
    rows = [(r.claim, r.variant, r.d) for r in rep.results]
    assert rows == [("lyapunov-28", "corrected", 1), ("lyapunov-28", "corrected", 2),
                    ("lyapunov-28-any", "corrected", "1-5,8"), ("lyapunov-28-any", "dead-zone", "1-5,8")]
    assert rep.ok
    assert "| 1-5,8 |" in rep.to_markdown() and " 1-5,8 " in rep.table()
