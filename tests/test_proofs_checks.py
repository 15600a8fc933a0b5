"""The checks have teeth: each claim is fed a deliberately broken law and must report it.

Broken gains are built bypassing validation (object.__new__ + object.__setattr__ on the
frozen dataclass), only here: FixedGain(2.5) violates (25); a singularity-avoiding policy
with rho = 0 and the old, inexact test (no b_t != 0 condition) lets b_t reach 0.
"""

from __future__ import annotations

import json

import casadi as cs
import numpy as np
import pytest

import proofs_checks as pc
import symadapt as sa
from proofs_checks import run_claim
from proofs_checks.evidence import Expect, Method, Verdict
from proofs_checks.sector import sector_constants

C, PDZ, PN, P = (
    sa.Variant.CORRECTED,
    sa.Variant.PRINTED_DEAD_ZONE,
    sa.Variant.PRINTED_NORMALIZATION,
    sa.Variant.PRINTED,
)
FAILS = (Verdict.REFUTED, Verdict.VIOLATED_NUMERICALLY)


def fixed_gain_unchecked(gamma: float) -> sa.FixedGain:
    g = object.__new__(sa.FixedGain)
    object.__setattr__(g, "gamma", gamma)
    return g


class _InexactTest(sa.SingularityAvoidingGain):
    """The policy with the test it had before the floating-point guard: |b_t| >= rho |b_{t-1}|
    only (no b_t != 0 condition, no margin)."""

    def accepts(self, b_prev, b_next):
        return cs.fabs(b_next) >= self.rho * cs.fabs(b_prev)


def zero_rho_policy() -> sa.SingularityAvoidingGain:
    # with rho = 0 the shipped exact test still requires b_t != 0 (so gain-12 is proved for
    # it); the old, inexact test lets b_t reach 0
    g = object.__new__(_InexactTest)
    for k, v in dict(nominal=1.0, gamma_min=0.1, gamma_max=1.9, rho=0.0, rho_test=0.0, quotient_floor=0.125).items():
        object.__setattr__(g, k, v)
    return g


def reference_step(est, chi, g, y, gamma, *, printed_norm=False, printed_dz=False):
    """Independent numpy reference of one step of (15)-(24) (test-only cross-check)."""
    d = len(chi) - 1
    ebar = y - float(np.dot(est[: d + 1], chi))
    D0 = est[d + 2] + est[d + 1] * g
    a = abs(ebar)
    f0 = (D0 - a if printed_dz else a - D0) if a >= D0 else 0.0
    w = np.concatenate([np.asarray(chi) * np.sign(ebar), [g, 1.0]])
    n2 = 1 + float(np.dot(chi, chi)) + (g if printed_norm else g * g)
    return np.asarray(est) + gamma * f0 / n2 * w, f0, n2


@pytest.mark.parametrize(
    "claim",
    [
        "lyapunov-27a",
        "lyapunov-27b",
        "lyapunov-28",
        "lyapunov-exact",
        "projection-20",
        "gain-25",
        "gain-12",
        "lemma-a-step",
        "ultimate-step",
    ],
)
def test_corrected_law_is_proved(claim):
    r = run_claim(claim, sa.AdaptiveLaw(2))
    assert r.verdict is Verdict.PROVED, r
    assert r.ok and r.expected is Expect.HOLD


def test_gamma_above_two_is_caught():
    law = sa.AdaptiveLaw(1, gain=fixed_gain_unchecked(2.5))
    for claim in ("lyapunov-28", "lyapunov-27b", "gain-25"):
        r = run_claim(claim, law)
        assert r.verdict is Verdict.REFUTED, r
    cex = run_claim("lyapunov-28", law).counterexample
    # re-check the counterexample independently: V really increases at gamma = 2.5
    est_next, _, _ = reference_step(np.array(cex["estimate"]), np.array(cex["chi"]), cex["g"], cex["y"], 2.5)
    true = np.array(cex["true"])
    assert np.sum((true - est_next) ** 2) > np.sum((true - np.array(cex["estimate"])) ** 2)
    for claim in ("lemma-b", "traj-28", "ratio-30"):
        assert run_claim(claim, law, quick=True).verdict in FAILS


def test_printed_dead_zone_sign_is_refuted():
    law = sa.AdaptiveLaw(1, variant=PDZ)
    for claim in ("lyapunov-27a", "lyapunov-28", "projection-20", "lemma-a-step", "ultimate-step"):
        r = run_claim(claim, law)
        assert r.verdict is Verdict.REFUTED, r
        assert r.ok  # the refutation is what the registry expects for this printed form
    r = run_claim("lyapunov-28", law)
    assert r.counterexample["f0"] < 0
    for claim in ("lemma-a", "lemma-b", "traj-28", "ratio-30", "ultimate-31"):
        assert run_claim(claim, law, quick=True).verdict in FAILS, claim
    # with the corrected law the same claims are not violated: proved by reduction (issue 15:
    # "holds numerically" on runs said less than the per-step proofs give)
    assert run_claim("lemma-a", sa.AdaptiveLaw(1), quick=True).verdict is Verdict.PROVED


def test_printed_normalization_counterexample_has_g_above_one():
    law = sa.AdaptiveLaw(1, variant=PN)
    r = run_claim("lyapunov-27a", law)
    assert r.verdict is Verdict.REFUTED
    cex = r.counterexample
    assert cex["g"] > 1
    est_next, f0, n2 = reference_step(
        np.array(cex["estimate"]), np.array(cex["chi"]), cex["g"], cex["y"], cex["gamma"], printed_norm=True
    )
    true = np.array(cex["true"])
    dV = np.sum((true - est_next) ** 2) - np.sum((true - np.array(cex["estimate"])) ** 2)
    assert dV > -cex["gamma"] * (2 - cex["gamma"]) * f0**2 / n2
    for claim in ("lyapunov-27b", "projection-20"):
        assert run_claim(claim, law).verdict is Verdict.REFUTED, claim
    # the exact condition is proved: (27a) iff g <= 1, (28) iff gamma ||w||^2 <= 2 N
    assert run_claim("lyapunov-exact", law).verdict is Verdict.PROVED
    assert run_claim("lyapunov-28", law).counterexample["g"] > 1


def test_printed_normalization_with_g_two_breaks_27_but_g_at_most_one_does_not():
    law = sa.AdaptiveLaw(1, variant=PN, gain=sa.FixedGain(1.0))
    est = np.array([0.0, 1.0, 0.0, 0.0])
    for g, violated in ((2.0, True), (1.0, False), (0.5, False)):
        res = law.step(est, [0.0, 0.0], g, 1.0)
        true = np.array([0.0, 1.0, 0.0, 1.0])  # witness: eps* = |ebar| - D0 = 1
        dV = np.sum((true - res.estimate) ** 2) - np.sum((true - est) ** 2)
        bound = -res.gamma * (2 - res.gamma) * res.f0**2 / res.norm2
        assert bool(dV > bound + 1e-12) == violated


def test_policy_allowing_b_zero_is_caught():
    for gain in (sa.FixedGain(1.0), zero_rho_policy()):
        r = run_claim("gain-12", sa.AdaptiveLaw(1, gain=gain))
        assert r.verdict is Verdict.REFUTED, r
        assert r.counterexample["b_next"] == 0.0
    # on Monte Carlo runs a fixed gain breaks the ratio the singularity-avoiding policy keeps
    assert run_claim("gain-uniform", sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0)), quick=True).verdict in FAILS


def test_compat_refuted_for_too_small_vector_and_true_f_mismatch():
    from proofs_checks import structure

    ex = sa.paper_example()
    ok = structure.check_compat_bounds(ex.plant, eps_bound=0.5, D_bound=1.0, eps=0.5, D=1.0)
    assert ok.verdict is Verdict.PROVED
    small = structure.check_compat_bounds(ex.plant, eps_bound=0.5, D_bound=1.0, eps=0.4, D=1.0)
    assert small.verdict is Verdict.REFUTED
    mis = sa.Plant(
        theta=[-0.5],
        b=4.0,
        basis=sa.Basis.paper(),
        true_f=lambda x: -0.5 * x[0] ** 3 / (1 + x[0] ** 2) + 0.1 * x[0],
    )
    assert structure.check_compat_bounds(mis, eps_bound=0.5, D_bound=1.0, eps=0.5, D=1.0).verdict is Verdict.REFUTED


def test_sector_constants():
    s = sector_constants(sa.Basis.paper())
    assert (s.k1, s.k0, s.condition) == (1.0, 0.0, "C1")
    assert s.evidence.verdict is Verdict.PROVED
    cubic = sector_constants(sa.Basis.polynomial(3))
    assert cubic.condition == "C2" and cubic.k1 is None and cubic.evidence.verdict is Verdict.REFUTED
    with pytest.raises(sa.ParameterTypeError, match="basis: expected a symadapt.Basis"):
        sector_constants("paper")


def test_trajectory_claims_hold_for_corrected_law():
    law = sa.AdaptiveLaw(1)
    # reductions to the per-step proofs (the runs are their cross-check)
    for claim in ("lemma-a", "lemma-b", "traj-28", "ratio-30", "ultimate-31"):
        r = run_claim(claim, law, quick=True)
        assert r.verdict is Verdict.PROVED and r.method is Method.REDUCTION, r
    for claim in ("fit-34", "gain-uniform"):
        r = run_claim(claim, law, quick=True)
        assert r.verdict is Verdict.HOLDS_NUMERICALLY, r


def test_run_all_report_and_outputs(tmp_path):
    rep = pc.run_all(d=(1,), variants=(C, PDZ), quick=True, claims=["lyapunov-28", "gain-25", "sector-5"])
    assert rep.ok
    ids = {(r.claim, r.variant) for r in rep.results}
    assert ("lyapunov-28", "printed-dead-zone") in ids and ("gain-25", "corrected") in ids
    data = json.loads(rep.to_json(tmp_path / "r.json").read_text())
    assert data["ok"] is True and len(data["results"]) == len(rep.results)
    e1 = next(e for e in data["errata"] if e["id"] == "E1")
    assert any("lyapunov-28 [printed-dead-zone" in ev and "refuted" in ev for ev in e1["evidence"])
    md = rep.to_markdown(tmp_path / "r.md")
    assert "| lyapunov-28 |" in md and "Overall: PASS" in md
    with pytest.raises(sa.ValidationError, match="claims: expected claim ids among"):
        pc.run_all(claims=["no-such-claim"])
    with pytest.raises(sa.ParameterTypeError, match="variants: expected symadapt.Variant members"):
        pc.run_all(variants=["corrected"])
    with pytest.raises(sa.ValidationError, match="claim: expected one of"):
        run_claim("nope", sa.AdaptiveLaw(1))


def test_report_ok_fails_when_expectation_not_met():
    r = run_claim("lyapunov-28", sa.AdaptiveLaw(1, variant=PDZ), expected=Expect.HOLD)
    assert r.verdict is Verdict.REFUTED and not r.ok
    rep = pc.Report(results=[r])
    assert not rep.ok and rep.failures() == [r]


def test_cli_check(tmp_path, capsys):
    from symadapt.cli import main

    js = tmp_path / "c.json"
    code = main(
        [
            "check",
            "--quiet",
            "--d",
            "1",
            "--claim",
            "lyapunov-28",
            "--claim",
            "gain-12",
            "--json",
            str(js),
            "--markdown",
            str(tmp_path / "c.md"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and "PASS" in out and "lyapunov-28" in out and "E4 (25): 'such a choice is always possible'" in out
    assert json.loads(js.read_text())["ok"] is True
    with pytest.raises(SystemExit) as exc:
        main(["check", "--d", "0"])
    assert exc.value.code == 2
    assert "--d: expected a comma list of integers >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["check", "--variant", "bogus"])
    assert "--variant: expected one of" in capsys.readouterr().err


def test_numeric_cross_check_agrees_with_proofs_and_refutations():
    from proofs_checks import lyapunov

    worst, n = lyapunov.cross_check("lyapunov-28", sa.AdaptiveLaw(1), n=500)
    assert n >= 500 and worst >= -lyapunov.CROSS_TOL
    for variant in (PDZ, PN):
        worst, _ = lyapunov.cross_check("lyapunov-28", sa.AdaptiveLaw(1, variant=variant))
        assert worst < -1e-3, variant


def test_bound10_and_linear_bound_have_teeth():
    from proofs_checks import structure

    ex = sa.paper_example()
    assert structure.check_bound10(ex.plant, ex.law, eps=0.5, D=1.0).verdict is Verdict.PROVED
    mis = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper(), true_f=lambda x: -0.5 * x[0] + 0.2)
    assert structure.check_bound10(mis, ex.law, eps=0.5, D=1.0).verdict is Verdict.REFUTED
    assert run_claim("fit-34", sa.AdaptiveLaw(1, variant=PDZ), quick=True).verdict in FAILS


def test_no_uniform_bound_and_oscillating_sector_basis():
    import casadi as cs

    r = run_claim("gain-no-uniform", sa.AdaptiveLaw(1))
    b = np.array(r.counterexample["b"])
    assert r.verdict is Verdict.REFUTED and np.all(b > 0) and b[-1] < 1e-6
    rho = sa.SingularityAvoidingGain().rho
    assert np.all(b[1:] >= rho * b[:-1])  # the proved per-step guarantee still holds on it
    ysin = sector_constants(sa.Basis.from_callable(lambda x: x[0] * cs.sin(x[0]), N=1, name="ysin"))
    # |x sin x| <= k1 |x| + k0 with k1 >= 1 needs only -1 <= sin <= 1: proved with sin abstracted
    assert ysin.k1 >= 1.0 and ysin.evidence.verdict is Verdict.PROVED
    assert "sin as uninterpreted functions" in ysin.evidence.detail


def test_sympy_identity_route():
    from proofs_checks.identity import check_identity

    assert check_identity(sa.AdaptiveLaw(2)).verdict is Verdict.PROVED
    # a term that does not vanish refutes the claim (the old verdict, inconclusive, hid it)
    pn = check_identity(sa.AdaptiveLaw(1, variant=PN))
    assert pn.verdict is Verdict.REFUTED and "||w||^2 - N" in pn.detail
    pdz = check_identity(sa.AdaptiveLaw(1, variant=PDZ))
    assert pdz.verdict is Verdict.REFUTED and "f0 = -f" in pdz.detail


def test_both_smt_routes_prove_27a_and_find_the_printed_violation():
    from proofs_checks import lyapunov

    law = sa.AdaptiveLaw(1)
    for split in (True, False):
        out = lyapunov.prove_smt("lyapunov-27a", law, split=split)
        assert out.status == "unsat" and len(out.cases) == (4 if split else 1)
    # the same query on the printed forms is satisfiable: z3 finds a violation by itself
    for variant in (PDZ, PN):
        assert lyapunov.prove_smt("lyapunov-28", sa.AdaptiveLaw(1, variant=variant), split=True).status == "sat"
