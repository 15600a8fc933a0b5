"""Mutation testing of the checker: deliberate bugs in the law and the gain policy.

Each mutant is a user subclass (the documented way to check one's own law or policy,
docs/architecture.md "Extension points"); ``run_all`` with ``laws=`` checks it in the place of
the paper's law. Every non-equivalent mutant must be flagged: the claims listed for it are
refuted, each with a counterexample, while the unmutated law proves the same claims.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import casadi as cs
import pytest

import proofs_checks as pc
import symadapt as sa
from proofs_checks.evidence import Expect, Verdict
from symadapt.law import terms

C = sa.Variant.CORRECTED


def _pieces(law, estimate, chi, g, y, *, D0=None):
    """ebar (16), D0 (21), f0 (15), w (17) of the paper's law, D0 replaceable."""
    d = law.d
    ebar = terms.identification_error(terms.parameters(estimate, d), chi, y)
    D0 = law.dead_zone_size(estimate, g) if D0 is None else D0
    return ebar, D0, terms.dead_zone(ebar, D0), terms.update_direction(chi, ebar, g)


def _compose(law, estimate, chi, g, y, *, w=None, norm2=None, D0=None, f0=None, extra=()):
    """The paper's step with some of its pieces replaced (the mutation), gain policy included."""
    d = law.d
    ebar, D0, f0_, w_ = _pieces(law, estimate, chi, g, y, D0=D0)
    f0 = f0_ if f0 is None else f0
    w = w_ if w is None else w
    norm2 = terms.normalization(chi, g) if norm2 is None else norm2
    step = f0 / norm2
    gamma = law.gain.gamma_expression(estimate[d], step * w[d])
    nxt = terms.relaxed_update(estimate[: d + 3], gamma, step, w)
    return dict(estimate_next=cs.vertcat(nxt, *extra), gamma=gamma, ebar=ebar, f0=f0, D0=D0, active=f0 != 0,
                norm2=norm2)


class NoG2(sa.AdaptiveLaw):
    """The normalization without the g_t^2 term: 1 + ||chi||^2."""

    label = "no-g2"

    def expressions(self, estimate, chi, g, y):
        return _compose(self, estimate, chi, g, y, norm2=1 + cs.sumsqr(chi))


class NoU2(sa.AdaptiveLaw):
    """The normalization without the u_{t-1}^2 term: 1 + ||phi||^2 + g_t^2."""

    label = "no-u2"

    def expressions(self, estimate, chi, g, y):
        return _compose(self, estimate, chi, g, y, norm2=1 + cs.sumsqr(chi[: self.d]) + g ** 2)


class SignTheta(sa.AdaptiveLaw):
    """w_t = [-chi sign(ebar), g, 1]: the theta0 part with the wrong sign."""

    label = "sign-theta"

    def expressions(self, estimate, chi, g, y):
        ebar = terms.identification_error(terms.parameters(estimate, self.d), chi, y)
        return _compose(self, estimate, chi, g, y, w=cs.vertcat(-chi * cs.sign(ebar), g, 1))


class SignD(sa.AdaptiveLaw):
    """w_t = [chi sign(ebar), -g, 1]: D_t decreases."""

    label = "sign-d"

    def expressions(self, estimate, chi, g, y):
        ebar = terms.identification_error(terms.parameters(estimate, self.d), chi, y)
        return _compose(self, estimate, chi, g, y, w=cs.vertcat(chi * cs.sign(ebar), -g, 1))


class SignEps(sa.AdaptiveLaw):
    """w_t = [chi sign(ebar), g, -1]: eps_t decreases."""

    label = "sign-eps"

    def expressions(self, estimate, chi, g, y):
        ebar = terms.identification_error(terms.parameters(estimate, self.d), chi, y)
        return _compose(self, estimate, chi, g, y, w=cs.vertcat(chi * cs.sign(ebar), g, -1))


class NoSign(sa.AdaptiveLaw):
    """w_t = [chi, g, 1]: sign(ebar_t) forgotten."""

    label = "no-sign"

    def expressions(self, estimate, chi, g, y):
        return _compose(self, estimate, chi, g, y, w=cs.vertcat(chi, g, 1))


class PreviousG(sa.AdaptiveLaw):
    """D0 = eps + D g_{t-1}: the dead zone of the previous bound (kept as an extra state entry)."""

    label = "previous-g"

    @property
    def n_extra(self) -> int:
        return 1

    def expressions(self, estimate, chi, g, y):
        d = self.d
        D0 = terms.dead_zone_size(estimate[d + 2], estimate[d + 1], estimate[d + 3])
        return _compose(self, estimate, chi, g, y, D0=D0, extra=(g,))


class Unclamped(sa.AdaptiveLaw):
    """f0 = |ebar| - D0 also inside the dead zone (negative there)."""

    label = "unclamped"

    def expressions(self, estimate, chi, g, y):
        ebar, D0, _, _ = _pieces(self, estimate, chi, g, y)
        return _compose(self, estimate, chi, g, y, f0=cs.fabs(ebar) - D0)


class GuardLess(sa.AdaptiveLaw):
    """The paper's law storing the b_t its update computes, without the policy's exact test
    (GainPolicy.guard): in exact arithmetic the same law, in floating point (12) fails."""

    label = "guard-less"

    def expressions(self, estimate, chi, g, y):
        out = super().expressions(estimate, chi, g, y)
        ebar, D0, f0, w = _pieces(self, estimate, chi, g, y)
        step = terms.normalized_step(f0, terms.normalization(chi, g), D0)
        return dict(out, estimate_next=terms.relaxed_update(estimate, out["gamma"], step, w))


class ReachesTwo(sa.GainPolicy):
    """gamma_t = 2 when b_{t-1} > 0 (declaring gamma_max = 2: (25) needs gamma_max < 2)."""

    gamma_min, gamma_max, nominal = 0.5, 2.0, 1.0

    def expression(self, b_prev, c):
        return cs.if_else(b_prev > 0, 2.0, 1.0)


@dataclass(frozen=True)
class RhoAboveMax(sa.SingularityAvoidingGain):
    """rho = 0.95 above rho_max = 0.9 (validation skipped): no admissible gain may exist."""

    def __post_init__(self):
        object.__setattr__(self, "rho", 0.95)
        object.__setattr__(self, "rho_test", sa.gain.rho_test_of(0.95))
        object.__setattr__(self, "quotient_floor", sa.gain.quotient_floor_of(self.rho_select, self.gamma_max))


@dataclass(frozen=True)
class NoMargin(sa.SingularityAvoidingGain):
    """The edges placed with rho itself, not rho_select (no selection margin): |b_t| = rho |b_{t-1}|
    there, which fails the exact test with rho_test > rho (the guard acts)."""

    def select(self, b_prev, c, b_next):
        gn, gmin, gmax, rs = self.nominal, self.gamma_min, self.gamma_max, self.rho
        keep = self.accepts(b_prev, b_next(gn))
        gamma0 = -b_prev / cs.if_else(c == 0, 1, c)
        lo, hi = gamma0 * (1 - rs), gamma0 * (1 + rs)
        take_lo = cs.logic_and(lo >= gmin, cs.logic_or(hi > gmax, (gn - lo) <= (hi - gn)))
        edge = cs.fmin(cs.fmax(cs.if_else(take_lo, lo, hi), gmin), gmax)
        return cs.if_else(keep, gn, edge)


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
class QuotientFloorTwo(sa.SingularityAvoidingGain):
    """The bounded quotient's floor at 2 |b_{t-1}| instead of 1/16: gamma0 = -b/c_t is wrong
    wherever |c_t| < 2 |b_{t-1}|, which is everywhere the policy acts."""

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "quotient_floor", 2.0)


@dataclass(frozen=True)
class NominalWithRho(sa.SingularityAvoidingGain):
    """Keeps the nominal gain when |b_t(nominal)| >= rho |b_{t-1}| (a plain test with rho, not the
    exact test with rho_test): for a ratio in [rho, rho_test) the law's guard then acts."""

    def select(self, b_prev, c, b_next):
        gn, gmin, gmax, rs = self.nominal, self.gamma_min, self.gamma_max, self.rho_select
        keep = cs.fabs(b_next(gn)) >= self.rho * cs.fabs(b_prev)
        mag, floor = cs.fabs(c), cs.fabs(b_prev) * self.quotient_floor
        mag = cs.if_else(mag >= floor, mag, floor)
        gamma0 = -b_prev / cs.if_else(c < 0, -mag, cs.if_else(c > 0, mag, 1))
        lo, hi = gamma0 * (1 - rs), gamma0 * (1 + rs)
        take_lo = cs.logic_and(lo >= gmin, cs.logic_or(hi > gmax, (gn - lo) <= (hi - gn)))
        edge = cs.fmin(cs.fmax(cs.if_else(take_lo, lo, hi), gmin), gmax)
        return cs.if_else(keep, gn, edge)


class SignZeroPlus(sa.AdaptiveLaw):
    """The update uses sign(0) = +1 while the policy sees sign(ebar) = 0, and no guard."""

    label = "sign-zero-plus"

    def expressions(self, estimate, chi, g, y):
        ebar, D0, f0, w = _pieces(self, estimate, chi, g, y)
        out = _compose(self, estimate, chi, g, y)
        w_plus = cs.vertcat(chi * cs.if_else(ebar >= 0, 1, -1), g, 1)
        step = f0 / terms.normalization(chi, g)
        return dict(out, estimate_next=terms.relaxed_update(estimate, out["gamma"], step, w_plus))


def _with_gain(gain):
    """A law factory for ``run_all(laws=...)``: the paper's law with another gain policy."""
    return partial(sa.AdaptiveLaw, gain=gain)


#: (id, laws(d, variant=...), the claims that must refute it, each with a counterexample)
MUTANTS = [
    ("no-g2", NoG2, ["lyapunov-27a", "lyapunov-27a-any", "lyapunov-exact"]),
    ("no-u2", NoU2, ["lyapunov-27a", "lyapunov-28", "lyapunov-28-any"]),
    ("sign-theta", SignTheta, ["projection-20", "lyapunov-28", "lyapunov-28-any"]),
    ("sign-d", SignD, ["lyapunov-28", "lemma-a-step", "lyapunov-28-any"]),
    ("sign-eps", SignEps, ["lyapunov-28", "lemma-a-step"]),
    ("no-sign", NoSign, ["lyapunov-28", "lyapunov-28-any"]),
    ("previous-g", PreviousG, ["lyapunov-28", "ultimate-step", "lyapunov-28-any"]),
    ("unclamped", Unclamped, ["lemma-a-step", "lyapunov-28"]),
    ("gamma-2", _with_gain(ReachesTwo()), ["gain-25", "gain-12"]),
    ("rho-above-max", _with_gain(RhoAboveMax()), ["gain-12", "lyapunov-28"]),
    ("no-margin", _with_gain(NoMargin()), ["gain-12", "lyapunov-28"]),
    ("farther-edge", _with_gain(FartherEdge()), ["gain-nearest"]),
    ("clamp-at-2", _with_gain(ClampAt2()), ["gain-25"]),
    ("guard-less", GuardLess, ["gain-12-fp64", "gain-12-fp32"]),
    ("quotient-floor-2", _with_gain(QuotientFloorTwo()), ["gain-12", "lyapunov-28"]),
    ("nominal-with-rho", _with_gain(NominalWithRho()), ["gain-12", "lyapunov-28"]),
    ("sign-zero-plus", SignZeroPlus, ["gain-12"]),
]
CLAIMS = sorted({c for _, _, claims in MUTANTS for c in claims})


def _run(laws, claims, d=(1,), timeout_ms=None):
    return pc.run_all(d=d, variants=(C,), claims=claims, laws=laws, jobs=1, extra_bases=False, baselines=False,
                      quick=True, timeout_ms=timeout_ms)


@pytest.mark.parametrize(("laws", "claims"), [(m[1], m[2]) for m in MUTANTS], ids=[m[0] for m in MUTANTS])
def test_mutant_is_flagged(laws, claims):
    report = _run(laws, claims)
    assert not report.ok
    for r in report.results:
        assert r.expected is Expect.HOLD and r.verdict is Verdict.REFUTED, (r.claim, r.verdict, r.detail)
        assert r.counterexample, (r.claim, r.detail)
    assert {r.claim for r in report.results} == set(claims)


@pytest.mark.parametrize(("laws", "claims"), [(m[1], m[2]) for m in MUTANTS], ids=[m[0] for m in MUTANTS])
def test_no_dimension_free_proof_of_a_mutant(laws, claims):
    # whatever the per-d claims say, the rows for every d never prove a claim a mutant breaks
    any_claims = [c + "-any" for c in ("lyapunov-27a", "lyapunov-28", "projection-20") if c in claims]
    for r in _run(laws, any_claims).results:
        assert r.verdict is not Verdict.PROVED and r.d == "any", (r.claim, r.detail)


@pytest.mark.slow
def test_unmutated_law_proves_every_claim_the_mutants_break():
    report = _run(None, CLAIMS, timeout_ms=30000)  # a generous z3 timeout: the machine may be loaded
    assert report.ok and {r.verdict for r in report.results} == {Verdict.PROVED}, report.failures()


@pytest.mark.slow
def test_run_all_flags_a_representative_mutant():
    # every claim, quick runs: the claims the mutant breaks fail, the report does not pass
    report = pc.run_all(d=(1,), variants=(C,), laws=SignD, quick=True, jobs=2)
    failed = {r.claim for r in report.failures()}
    assert {"lyapunov-28", "lyapunov-27a", "projection-20", "lemma-a-step", "lyapunov-28-any"} <= failed, failed
    assert all(r.verdict is not Verdict.PROVED for r in report.failures())
    # the baseline rows are not about the mutant: they still hold
    assert all(r.ok for r in report.results if r.variant == "dead-zone")


def test_laws_argument_is_checked():
    with pytest.raises(sa.ParameterTypeError, match="^laws: expected a callable"):
        pc.run_all(claims=["gain-25"], laws="paper", jobs=1)
    with pytest.raises(sa.ParameterTypeError, match="^laws: expected a callable"):
        pc.run_all(claims=["gain-25"], laws=lambda d, variant: "paper", jobs=1)


class TripledFromSeven(sa.AdaptiveLaw):
    """The paper's law up to d = 6; from d = 7 on its step is tripled (the normalization divided by 3)."""

    label = "tripled-from-7"

    def expressions(self, estimate, chi, g, y):
        if self.d < 7:
            return super().expressions(estimate, chi, g, y)
        return _compose(self, estimate, chi, g, y, norm2=terms.normalization(chi, g) / 3)


class OnlyAtTwo(sa.AdaptiveLaw):
    """The paper's law, whose expressions cannot be built at any d but 2."""

    label = "only-at-2"

    def expressions(self, estimate, chi, g, y):
        if self.d != 2:
            raise ValueError("this law is written for d = 2 only")
        return super().expressions(estimate, chi, g, y)


def test_a_law_that_differs_at_a_large_d_is_not_proved_for_every_d():
    """Equal to the paper's law for d <= 6: the graph check at d = 8 sees the difference, and the
    per-d claim there refutes it; at d = 7 the claim itself is refuted."""
    for claim in ("lyapunov-28-any", "projection-20-any"):
        r = pc.run_claim(claim, TripledFromSeven(1))
        assert r.verdict is Verdict.REFUTED and r.d == "any" and r.counterexample, (claim, r.detail)
        assert "d = 8" in r.detail, r.detail
    assert pc.run_claim("lyapunov-28", TripledFromSeven(7)).verdict is Verdict.REFUTED
    assert pc.run_claim("lyapunov-28-any", sa.AdaptiveLaw(1)).d == "1-5,8"  # the paper's law: the d checked


def test_a_law_built_at_its_own_d_only_is_proved_there_only():
    r = pc.run_claim("lyapunov-28-any", OnlyAtTwo(2))
    assert r.verdict is Verdict.PROVED and r.d == "2", (r.d, r.detail)
    assert "not buildable at d = 1, 3, 4, 5, 8" in r.detail and "other d: not checked" in r.detail
