"""A claim is one object: its premises by object, its every-d twin, its check on a context that
carries the model; premises decided once through one bounded cache; a user's own claim runs too."""

from __future__ import annotations

import pytest

import symadapt as sa
from proofs_checks import claims, dimfree, lyapunov, run_claim
from proofs_checks.context import Context, section5
from proofs_checks.evidence import Claim, Expect, Finding, Method, Verdict


def test_every_premise_is_a_claim_of_the_table_and_reductions_have_premises():
    ids = {id(c) for c in claims.CLAIMS}
    for c in claims.CLAIMS:
        assert all(id(p) in ids for p in c.premises), c.id
    for cid in ("lemma-a", "lemma-b", "traj-28", "ratio-30", "ultimate-31", "theorem-1"):
        assert claims.BY_ID[cid].premises, cid
    assert [p.id for p in claims.BY_ID["lemma-a"].premises] == ["compat-14", "lemma-a-step", "lyapunov-28"]


def test_every_d_twins_are_made_from_their_claim():
    twins = [c for c in claims.CLAIMS if c.id.endswith("-any")]
    assert {t.id for t in twins} == {"projection-20-any", "lyapunov-27a-any", "lyapunov-27b-any", "lyapunov-28-any"}
    for t in twins:
        base = t.of
        assert base is claims.BY_ID[t.id[: -len("-any")]] and base.every_d is not None
        assert t.statement == base.statement + base.every_d.addendum
        assert t.expect == base.expect and not t.per_d and base.per_d
    with pytest.raises(ValueError, match="no form for every d"):
        claims.BY_ID["gain-12"].twin(lambda claim, ctx: None)


def test_the_three_decreases_are_one_object_each_for_z3_the_scalars_and_the_numbers():
    law = sa.AdaptiveLaw(1)
    assert claims.BY_ID["lyapunov-28"].statement == "V_t <= V_{t-1}"
    assert claims.BY_ID["lyapunov-27a"].every_d.scalar is lyapunov.DECREASE_27A
    # the right-hand side in doubles: -gamma (2 - gamma) f0^2 / N, -k f0^2 / N, 0
    assert lyapunov.DECREASE_27A.rhs(0.5, 2.0, 4.0, None) == pytest.approx(-0.75)
    assert lyapunov.DECREASE_27B.rhs(0.5, 2.0, 4.0, 0.3) == pytest.approx(-0.3)
    assert lyapunov.DECREASE_28.rhs(0.5, 2.0, 4.0, None) == 0
    k = lyapunov.DECREASE_27B.constant(law)
    assert k is not None and k > 0 and lyapunov.DECREASE_27A.constant(law) is None
    form = dimfree.form_of(law)
    by_object = dimfree.prove_scalar(lyapunov.DECREASE_28, form, 0.1, 1.9)
    assert by_object is dimfree.prove_scalar("lyapunov-28", form, 0.1, 1.9)  # one cache entry, one statement
    assert by_object.status == "unsat"
    with pytest.raises(sa.ValidationError, match="^form: expected a Decrease"):
        lyapunov.decrease("lyapunov-29")
    with pytest.raises(sa.ValidationError, match="^statement: expected PROJECTION"):
        dimfree.statement_of("projection-21")


def _mismatched_model():
    """The Section 5 plant with an unmodeled constant 0.2 that the declared eps = 0.1 does not cover."""
    plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper(), true_f=lambda x: -0.5 * x[0] + 0.2,
                     name="offset")
    return sa.Model(plant=plant, law=sa.AdaptiveLaw(1), initial=[1.5, 0.5, 0.0, 0.0], eps=0.1, D=0.0)


def test_a_plant_claim_reads_the_plant_from_its_context():
    law = sa.AdaptiveLaw(1)
    paper = run_claim("compat-14", law)
    assert paper.verdict is Verdict.PROVED and paper.variant == "section 5 plant"
    off = run_claim("compat-14", law, model=_mismatched_model())
    assert off.variant == "plant offset" and off.verdict is Verdict.REFUTED, off.detail
    # the same claim object, the same check: only the context differs
    compat = claims.BY_ID["compat-14"]
    ctx = Context(law=law, model=_mismatched_model(), timeout_ms=10_000, subject="plant")
    assert compat.prove(ctx).verdict is Verdict.REFUTED
    assert compat.prove(Context(law=law, model=section5(), timeout_ms=10_000, subject="plant")).verdict \
        is Verdict.PROVED


def test_a_claim_about_the_paper_runs_refuses_another_model():
    with pytest.raises(sa.ValidationError, match="^model: expected the Section 5 example"):
        run_claim("lemma-a", sa.AdaptiveLaw(1), model=_mismatched_model(), quick=True)
    # every claim is about the law (per d, or for every d), has a row on a model, or is Section 5's
    from proofs_checks.on_model import ROWS

    about_law = {c.id for c in claims.CLAIMS if c.per_d or c.of is not None}
    assert set(claims.SECTION5_ONLY) | about_law | set(ROWS) == set(claims.BY_ID)
    assert not set(claims.SECTION5_ONLY) & (about_law | set(ROWS))


def test_a_subject_the_claim_is_not_about_is_refused():
    with pytest.raises(sa.ValidationError, match="^subject: expected one of"):
        run_claim("lyapunov-28", sa.AdaptiveLaw(1), subject="plant")
    with pytest.raises(sa.ParameterTypeError, match="^basis: expected a symadapt.Basis"):
        run_claim("sector-5", sa.AdaptiveLaw(1), basis="paper")
    r = run_claim("controller-11", sa.AdaptiveLaw(2), subject="basis", basis=sa.Basis.linear(2))
    assert r.variant == "basis linear2" and r.d == 2 and r.verdict is Verdict.PROVED, r.detail


def test_a_premise_shared_by_two_reductions_is_decided_once(monkeypatch):
    calls = []
    real = lyapunov.check

    def counting(form, law, **kw):
        calls.append(lyapunov.decrease(form).claim)
        return real(form, law, **kw)

    monkeypatch.setattr(lyapunov, "check", counting)
    claims.FINDINGS.clear()
    law = sa.AdaptiveLaw(1)
    a = run_claim("lemma-b", law, quick=True)
    b = run_claim("ratio-30", law, quick=True)
    assert a.verdict is Verdict.PROVED and b.verdict is Verdict.PROVED, (a.detail, b.detail)
    assert calls.count("lyapunov-27b") == 1, calls
    # and a row asked for after it is answered from the same findings
    assert run_claim("lyapunov-27b", law).verdict is Verdict.PROVED and calls.count("lyapunov-27b") == 1


def test_the_findings_cache_is_bounded_and_keeps_no_inconclusive():
    from proofs_checks import _agree, _memo, policy

    # every cache of a decision in the checker has this one bounded shape
    for cache in (claims.FINDINGS, _agree._CUTS, dimfree._SCALAR, dimfree._STRUCTURE, lyapunov._PROOFS,
                  policy._CACHE):
        assert isinstance(cache, _memo.Memo) and cache.max_entries == _memo.MAX_ENTRIES
    memo = _memo.Memo(max_entries=3)
    for k in range(5):
        memo.get(k, lambda k=k: k)
    assert len(memo) == 3 and memo.get(0, lambda: "again") == "again"
    undecided = Finding(Method.SMT, Verdict.INCONCLUSIVE)
    memo.get("u", lambda: undecided, keep=lambda f: f.verdict is not Verdict.INCONCLUSIVE)
    assert memo.get("u", lambda: "recomputed") == "recomputed"


def test_a_claim_of_your_own_runs_like_the_papers():
    def check(claim, ctx):
        eps, D = ctx.bounds
        verdict = Verdict.PROVED if eps <= 1.0 else Verdict.REFUTED
        return Finding(Method.NONE, verdict, detail=f"eps = {eps} of the plant {ctx.plant.name}")

    mine = Claim("eps-small", ("(6)",), "the model's eps is at most 1", "my_checks.py", per_d=False,
                 expect={sa.Variant.CORRECTED: Expect.HOLD}, check=check, subjects=("plant",))
    r = run_claim(mine, sa.AdaptiveLaw(1), model=_mismatched_model())
    assert r.claim == "eps-small" and r.variant == "plant offset" and r.ok and "eps = 0.1" in r.detail
    with pytest.raises(sa.ParameterTypeError, match="^claim: expected a proofs_checks Claim"):
        run_claim(object(), sa.AdaptiveLaw(1))
