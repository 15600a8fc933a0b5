"""theorem-1: the Theorem with a quantitative Key Technical Lemma (proofs_checks/theorem.py)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import symadapt as sa
from proofs_checks import _prover, theorem, theorem_steps
from proofs_checks.claims import BY_ID, run_claim
from proofs_checks.evidence import Verdict
from symadapt.cli import main

ROOT = Path(__file__).resolve().parent.parent
RATNEG = ROOT / "examples" / "model_ratneg.toml"


@pytest.mark.parametrize("N, d", [(1, 1), (2, 2), (1, 3)])
def test_every_scalar_step_is_proved(N, d):
    for name, (hyps, claim) in theorem_steps.steps(N, d).items():
        assert _prover.prove(hyps, claim).status == "unsat", name


def _without(name: str, text: str):
    """The step ``name`` with the hypothesis whose text contains ``text`` removed (exactly one)."""
    hyps, claim = theorem_steps.steps(1, 1)[name]
    keep = [h for h in hyps if text not in str(h)]
    assert len(keep) == len(hyps) - 1, [str(h) for h in hyps]
    return keep, claim


@pytest.mark.parametrize("name, text", [
    ("no new max above A", "f*f <= eta*Nt"),     # only quiet steps are bounded
    ("no new max above A", "ae <= f + "),        # the dead-zone cap |e_t| <= f0_t + E
    ("growth (33)", "k1*nx + k0"),               # the sector bound (5)
    ("count rises", "Implies"),                  # rises are loud steps
])
def test_a_step_fails_without_its_premise(name, text):
    hyps, claim = _without(name, text)
    assert _prover.prove(hyps, claim).status == "sat"


def test_the_key_step_needs_sqrt_eta_c2_at_most_one_half():
    hyps, claim = theorem_steps.steps(1, 1)["no new max above A"]
    keep = [h for h in hyps if not str(h).startswith("2*s*")]
    assert len(keep) == len(hyps) - 1
    assert _prover.prove(keep, claim).status == "sat"


def test_chain_names_every_step():
    assert [n for n, _ in theorem_steps.CHAIN] == list(theorem_steps.steps(1, 1))


def test_rises_count_new_maxima_above_A():
    e = np.array([1.0, 5.0, 3.0, 7.0, 7.0, 2.0, 8.0])
    assert theorem.rises(e, 4.0) == 3          # 5, 7, 8 (the second 7 is no new maximum)
    assert theorem.rises(e, 10.0) == 0
    assert theorem.rises(np.array([1.0, np.nan]), 4.0) == 1   # a diverged step counts


def test_constants_of_the_section5_plant():
    ex = sa.paper_example(seed=0)
    c = theorem.constants(ex.plant, ex.law, V0=17.5, eps=0.5, D=1.0, gbar=1.0, ystar=5.0, y0=0.0, k0=0.0, k1=1.0)
    # independent arithmetic: theta = -0.5, b = 4, N = 1, k1 = 1, k0 = 0, gamma in [0.1, 1.9]
    c2 = (1 + 0.5 / 4) + 1 / 4
    c1 = (1 + 0.5 / 4) * 5 + (5 + 0.5 + 1) / 4
    E = 0.5 + math.sqrt(17.5) + (1 + math.sqrt(17.5))
    s = 1 / (2 * c2)
    assert c.c2 == pytest.approx(c2) and c.c1 == pytest.approx(c1) and c.E == pytest.approx(E)
    assert c.A == pytest.approx(2 * (E + s * (2 + c1)))
    assert c.K == pytest.approx(17.5 / (0.1 * 0.1 * s * s))


def test_normalization_bound_on_both_normalizations():
    for v in (sa.Variant.CORRECTED, sa.Variant.PRINTED_NORMALIZATION):
        assert theorem.check_normalization(sa.AdaptiveLaw(1, variant=v)).verdict is Verdict.PROVED


def test_theorem_proved_for_the_corrected_law():
    r = run_claim("theorem-1", sa.AdaptiveLaw(1), quick=True)
    assert r.verdict is Verdict.PROVED and r.ok, r.detail
    assert "A = 26.46" in r.detail and "K = 1.323e+04" in r.detail
    assert "monte carlo (8): most rises above A 0" in r.detail and "diverged" not in r.detail and r.margin > 0


def test_theorem_not_proved_for_the_printed_normalization():
    r = run_claim("theorem-1", sa.AdaptiveLaw(1, variant=sa.Variant.PRINTED_NORMALIZATION), quick=True)
    assert r.verdict is not Verdict.PROVED
    assert "lyapunov-27b refuted" in r.detail


def test_theorem_violated_for_the_printed_dead_zone():
    r = run_claim("theorem-1", sa.AdaptiveLaw(1, variant=sa.Variant.PRINTED_DEAD_ZONE), quick=True)
    assert r.verdict is Verdict.VIOLATED_NUMERICALLY and r.ok, r.detail
    assert "lemma-a-step refuted" in r.detail


def test_theorem_not_proved_for_a_c2_basis():
    basis = sa.Basis.polynomial(3)
    model = sa.Model(plant=sa.Plant(theta=[0.1, 0.0, 0.05], b=2.0, basis=basis), law=sa.AdaptiveLaw(3),
                     initial=[0.0, 0.0, 0.0, 1.0, 0.0, 0.0], eps=0.1, D=0.0)
    f = run_claim("theorem-1", model.law, model=model, quick=True)
    assert f.variant == "corrected" and f.verdict is not Verdict.PROVED
    assert "no constants A, K: sector-5 refuted" in f.detail


def test_check_model_refuses_what_is_not_a_model():
    with pytest.raises(sa.ParameterTypeError, match="model"):
        theorem.check_model(sa.AdaptiveLaw(1), rows={})
    with pytest.raises(sa.ParameterTypeError, match="^model: expected a symadapt.Model"):
        run_claim("theorem-1", sa.AdaptiveLaw(1), model=sa.AdaptiveLaw(1))


def test_cli_proves_it_on_a_model_with_negative_b(tmp_path, capsys):
    out = tmp_path / "r.json"
    rc = main(["check", "--model", str(RATNEG), "--claim", "theorem-1", "--quick", "--no-cache", "--json", str(out)])
    assert rc == 0, capsys.readouterr().out
    data = json.loads(out.read_text())
    rows = {r["claim"]: r for r in (data["results"] if isinstance(data, dict) else data)}
    assert set(rows) == {"theorem-1"}
    assert rows["theorem-1"]["verdict"] == "proved" and rows["theorem-1"]["d"] == 2, rows["theorem-1"]["detail"]
    assert BY_ID["theorem-1"].expected(sa.Variant.CORRECTED).value == "hold"


def test_theorem_not_proved_for_a_mutant_normalization():
    # the law checked is the law given: a normalization without g_t^2 breaks (27) for g_t > 1
    from test_mutants import NoG2

    r = run_claim("theorem-1", NoG2(1), quick=True)
    assert r.verdict is not Verdict.PROVED
    assert "lyapunov-27b refuted" in r.detail
