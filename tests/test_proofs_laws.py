"""The checks take the law they are given, and the controller's guard (11) is proved.

- controller-11 is proved on the Controller's own step and init Functions, and a mutant
  controller whose guard acts also at b_t != 0 is refuted;
- a law with extra state, a baseline without a variant and a law without a gain policy go
  through ``run_claim`` (reported under their label, Expect.INFO, typed errors);
- the module structure: the evidence module is a leaf and no claim module imports the
  registry.
"""

from __future__ import annotations

import ast
from pathlib import Path

import casadi as cs
import numpy as np
import pytest

import symadapt as sa
from proofs_checks import run_claim
from proofs_checks.evidence import Expect, Verdict
from symadapt import baselines as bl

PKG = Path(__file__).resolve().parent.parent / "proofs_checks"


class LooseGuard(sa.AdaptiveLaw):
    """Mutant: (11) divides by 1 whenever |b_t| < 1e-3, yet flags only b_t = 0."""

    label = "loose-guard"

    def control(self, estimate, phi_x, x, ystar):
        b = estimate[self.d]
        u = (ystar - cs.dot(estimate[: self.d], phi_x)) / cs.if_else(cs.fabs(b) < 1e-3, 1, b)
        return u, b == 0


class EarlyFlag(sa.AdaptiveLaw):
    """Mutant: the flag is raised at |b_t| < 1e-3 (so also at b_t != 0)."""

    label = "early-flag"

    def control(self, estimate, phi_x, x, ystar):
        u, _ = super().control(estimate, phi_x, x, ystar)
        return u, cs.fabs(estimate[self.d]) < 1e-3


class CountingLaw(sa.AdaptiveLaw):
    """The paper's law with one extra state entry after [theta, b, D, eps] (a step counter)."""

    label = "counting"

    @property
    def n_extra(self) -> int:
        return 1

    def expressions(self, estimate, chi, g, y):
        out = super().expressions(estimate[: self.d + 3], chi, g, y)
        return dict(out, estimate_next=cs.vertcat(out["estimate_next"], estimate[self.d + 3] + 1))


@pytest.mark.parametrize("d", [1, 2])
def test_controller_guard_is_proved(d):
    r = run_claim("controller-11", sa.AdaptiveLaw(d))
    assert r.verdict is Verdict.PROVED, r
    assert r.ok and r.expected is Expect.HOLD and r.d == d and r.equations == "(11),(12)"


@pytest.mark.parametrize("mutant", [LooseGuard, EarlyFlag])
def test_guard_acting_at_nonzero_b_is_refuted(mutant):
    law = mutant(1)
    r = run_claim("controller-11", law)
    assert r.verdict is Verdict.REFUTED, r
    assert r.variant == "corrected" and not r.ok  # a subclass keeps its variant: HOLD expected, refuted
    # re-check the counterexample independently through the mutant's own controller
    cex = {k: np.array(v) for k, v in r.counterexample.items()}
    ctrl = sa.Controller(sa.Basis.linear(1), law)
    if "y" in cex:
        out = ctrl.step_function(**cex)
        est, x, u, singular = out["estimate_next"], out["x_next"], out["u_next"], out["singular"]
    else:
        out = ctrl.init_function(**cex)
        est, x, u, singular = cex["estimate"], cex["x"], out["u"], out["singular"]
    est, x, u, singular = (np.array(v, float).ravel() for v in (est, x, u, singular))
    b = est[1]
    assert b != 0.0  # the guard acted at a nonzero b_t
    if singular[0] == 0.0:
        assert abs(u[0] * b - (cex["ystar_next"][0] - est[0] * x[0])) > 1e-6
    else:
        assert isinstance(law, EarlyFlag)


def test_law_with_extra_state_is_checked_on_its_own_function():
    law = CountingLaw(1)
    assert law.n_estimate == 5
    for claim in ("lyapunov-28", "projection-20", "lemma-a-step", "controller-11", "lyapunov-identity"):
        r = run_claim(claim, law)
        assert r.verdict is Verdict.PROVED, r
    assert run_claim("traj-28", law, quick=True).verdict is Verdict.PROVED  # by reduction (issue 15)


def test_baseline_without_variant_reports_its_label_and_info():
    law = bl.BoxProjection(1, lower=(-5.0, 0.1), upper=(5.0, 10.0))
    r = run_claim("lemma-a-step", law)
    assert r.variant == "projection" and r.expected is Expect.INFO and r.ok
    assert run_claim("lemma-a-step", law, expected=Expect.REFUTE).expected is Expect.REFUTE
    # claims about a gain policy need one: a typed error naming the law
    for claim in ("gain-25", "gain-12", "lyapunov-27b", "lemma-b"):
        with pytest.raises(sa.ValidationError, match="law: expected a law with a gain policy"):
            run_claim(claim, law, quick=True)
    # a baseline with extra state (the RLS covariance) runs through the per-step checks
    r = run_claim("ultimate-step", bl.RLS(1))
    assert r.variant == "rls" and r.verdict is Verdict.PROVED
    with pytest.raises(sa.ParameterTypeError, match="law: expected a symadapt.EstimatorLaw"):
        run_claim("gain-25", "paper")


def _imports(path: Path) -> set[str]:
    """The proofs_checks modules a module imports (relative or absolute, lazy ones included)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:
                out |= {node.module} if node.module else {a.name for a in node.names}
            elif node.module and node.module.startswith("proofs_checks"):
                out.add(node.module.split(".", 1)[-1])
        elif isinstance(node, ast.Import):
            out |= {a.name.split(".", 1)[-1] for a in node.names if a.name.startswith("proofs_checks.")}
    return out


def test_module_structure_has_no_cycles():
    assert _imports(PKG / "evidence.py") == set()
    claim_modules = ("lyapunov", "structure", "gain_law", "trajectories", "identity", "sector", "guard",
                     "dimfree", "_lawterms", "_prover", "_common")
    for name in claim_modules:
        used = _imports(PKG / f"{name}.py")
        assert "claims" not in used and "report" not in used, (name, used)
    assert "report" not in _imports(PKG / "claims.py") and "claims" not in _imports(PKG / "checks.py")
    assert _imports(PKG / "context.py") <= {"evidence"}
    assert _imports(PKG / "findings.py") <= {"_memo", "context", "evidence", "cache"}
    assert _imports(PKG / "_memo.py") == set()
