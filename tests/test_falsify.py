"""The worst-case falsifier finds the known violations of the printed paper and none for the
corrected law; what it reports is what simulate gives."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

import proofs_checks
import symadapt as sa
from proofs_checks import falsifier
from proofs_checks.objectives import BUILT_IN, Objective, as_objective
from symadapt.cli import main

# small searches: the known violations are found within them
FAST = dict(steps=10, samples=96, starts=2, caps=(10, 40))


def _resimulated(r):
    """The objective recomputed from an independent simulate of the reported inputs."""
    s = r.settings
    plant = sa.Plant(theta=[s["theta"]], b=s["b"], basis=sa.Basis.paper())
    gain = sa.FixedGain(1.0) if s["gain"].startswith("FixedGain") else None
    law = sa.AdaptiveLaw(1, variant=sa.Variant(s["variant"]), gain=gain)
    return sa.simulate(plant, law, r.scenario, r.initial)


def test_printed_normalization_at_G3_increases_V(capfd):
    r = proofs_checks.falsify("v-increase", variant="printed-normalization", G=3.0, b0=4.0, **FAST)
    assert r.violation and r.worst > 0.1
    assert r.scenario.bounds_hold()  # admissible disturbances only
    again = _resimulated(r)
    assert np.max(np.diff(again.V)) == r.worst  # the reported value is the re-simulated one
    assert r.worst >= r.mc_best
    out = capfd.readouterr()
    assert "Ipopt" not in out.out + out.err and "EXIT" not in out.out + out.err  # IPOPT silent


def test_printed_dead_zone_sign_increases_V():
    r = proofs_checks.falsify("v-increase", variant="printed-dead-zone", **FAST)
    assert r.violation and r.worst > 0
    assert np.max(np.diff(_resimulated(r).V)) == r.worst


def test_fixed_gain_drives_b_to_zero_on_a_small_gain_plant():
    """FixedGain(1), b = 0.2, b_0 = -0.5: b_t crosses zero, and the search puts it on ~1e-13."""
    r = proofs_checks.falsify("min-b", gain="fixed:1", b=0.2, b0=-0.5, **FAST)
    assert r.violation
    assert r.worst < 1e-11 < r.mc_best  # the optimization, not the sample, gets there
    again = _resimulated(r)
    assert np.min(np.abs(again.b)) == r.worst


@pytest.mark.parametrize("objective", falsifier.OBJECTIVES)
def test_corrected_law_has_no_violation(objective):
    r = proofs_checks.falsify(objective, G=3.0, b0=4.0, **FAST)
    assert not r.violation, r.summary()
    assert r.margin <= 0


def test_corrected_law_keeps_b_away_on_the_small_gain_plant():
    r = proofs_checks.falsify("min-b", b=0.2, b0=-0.5, **FAST)
    assert not r.violation, r.summary()
    b = np.abs(_resimulated(r).b)
    assert np.all(b[1:] >= r.settings["rho"] * b[:-1])


def test_printed_dead_zone_breaks_the_per_step_tail_bound():
    r = proofs_checks.falsify("tail-error", variant="printed-dead-zone", **FAST)
    assert r.violation and r.margin > 0


def test_bad_input_raises_typed_errors():
    with pytest.raises(sa.ValidationError, match="objective"):
        proofs_checks.falsify("nonsense")
    with pytest.raises(sa.ValidationError, match="b0"):
        proofs_checks.falsify(b0=0.0)
    with pytest.raises(sa.ValidationError, match="steps"):
        proofs_checks.falsify(steps=1)
    with pytest.raises(sa.ValidationError):
        proofs_checks.falsify(gain="nonsense")
    with pytest.raises(sa.ParameterTypeError, match="variant"):
        proofs_checks.falsify(variant=3)
    with pytest.raises(sa.ValidationError, match="box"):
        proofs_checks.falsify(box=-1.0)


def test_command_line(tmp_path, capsys):
    path = tmp_path / "worst.json"
    code = main(["falsify", "--variant", "printed-dead-zone", "--steps", "8", "--samples", "32", "--starts", "1",
                 "--caps", "10", "--quiet", "--json", str(path)])
    assert code == 1  # a violation was found
    assert "VIOLATED" in capsys.readouterr().out
    data = json.loads(path.read_text())
    assert data["violation"] is True and data["worst"] > 0 and data["seconds"] > 0
    assert len(data["trajectory"]["V"]) == 9 and len(data["trajectory"]["v"]) == 9
    assert main(["falsify", "--b", "0", "--quiet"]) == 2
    assert "b: expected a nonzero" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["falsify", "--objective", "nonsense"])


@pytest.mark.slow
@pytest.mark.parametrize("objective", falsifier.OBJECTIVES)
def test_corrected_law_has_no_violation_at_the_default_search_size(objective):
    """The default search (T = 30, 256 runs, 4 starts) on the small-gain plant with G = 3 and a
    wrong-sign b_0, where the margins are smallest."""
    r = proofs_checks.falsify(objective, b=0.2, b0=-0.5, G=3.0)
    assert not r.violation, r.summary()


def test_worst_28_in_the_registry_checks_the_law_given():
    from proofs_checks.evidence import Verdict

    ok = proofs_checks.run_claim("worst-28", sa.AdaptiveLaw(1), quick=True)
    assert ok.verdict is Verdict.HOLDS_NUMERICALLY and ok.ok and "not a proof" in ok.detail
    bad = proofs_checks.run_claim("worst-28", sa.AdaptiveLaw(1, variant=sa.Variant.PRINTED_NORMALIZATION), quick=True)
    assert bad.verdict is Verdict.VIOLATED_NUMERICALLY and bad.ok  # a refutation is expected
    cex = bad.counterexample  # the run, re-simulated from its own inputs, shows the increase
    n = len(cex["v"])
    sc = sa.Scenario(ystar=np.where(np.arange(n) < 41, 1.0, 5.0), v=cex["v"], Delta=cex["Delta"],
                     g=np.abs(3.0 * np.sin(0.6 * np.arange(n))), eps_bound=0.5, D_bound=1.0)
    plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())
    run = sa.simulate(plant, sa.AdaptiveLaw(1, variant=sa.Variant.PRINTED_NORMALIZATION), sc, cex["initial"])
    assert sc.bounds_hold() and np.diff(run.V)[cex["t"] - 1] == cex["V_increase"] > 0
    assert proofs_checks.run_claim("worst-28", sa.AdaptiveLaw(2)).verdict is Verdict.NOT_CHECKABLE


def test_a_baseline_law_is_searched_as_given():
    """The normalized gradient (no dead zone) makes no (28) promise: V increases on a found run."""
    from symadapt.baselines import NormalizedGradient

    r = proofs_checks.falsify("v-increase", law=NormalizedGradient(1, gain=sa.FixedGain(1.0)), **FAST)
    assert r.violation and r.settings["law"].startswith("NormalizedGradient")
    with pytest.raises(sa.ValidationError, match="law"):
        proofs_checks.falsify(law=sa.AdaptiveLaw(2))


# -- a model of your own: any basis, N, d and sign of b ----------------------------------------
MODEL = __import__("pathlib").Path(__file__).resolve().parent.parent / "examples" / "model_sinrat.toml"


def _model(tmp_path, variant):
    path = tmp_path / f"{variant}.toml"
    path.write_text(MODEL.read_text().replace('variant = "corrected"', f'variant = "{variant}"'))
    return sa.load_model(path), path


def test_falsify_on_a_model_finds_the_printed_dead_zone_and_not_the_corrected_law(tmp_path):
    """The issue's plant (sin and a rational term, N = d = 2, b = -1.3): the printed dead zone's V
    increase is found and re-simulated; the corrected law's V never increases."""
    bad, _ = _model(tmp_path, "printed-dead-zone")
    r = proofs_checks.falsify("v-increase", model=bad, steps=20, samples=32, starts=1)
    assert r.violation and r.scenario.bounds_hold() and r.starts
    again = sa.simulate(bad.plant, bad.law, r.scenario, r.initial, x0=bad.x0)
    assert np.max(np.diff(again.V)) == r.worst > 0
    assert (r.settings["model"], r.settings["basis"], r.settings["theta"]) == ("sinrat", "sinrat", [0.6, 0.25])
    good, _ = _model(tmp_path, "corrected")
    for objective in ("v-increase", "min-b", "tail-error"):
        assert not proofs_checks.falsify(objective, model=good, steps=20, samples=32, starts=1).violation, objective


def test_falsify_model_refuses_what_the_model_gives(tmp_path):
    good, _ = _model(tmp_path, "corrected")
    with pytest.raises(sa.ValidationError, match="b: expected no b with model="):
        proofs_checks.falsify(model=good, b=2.0)
    with pytest.raises(sa.ParameterTypeError, match="model: expected a symadapt.Model"):
        proofs_checks.falsify(model="sinrat.toml")


def test_falsify_command_on_a_model_file(tmp_path, capsys):
    _, bad = _model(tmp_path, "printed-dead-zone")
    out = tmp_path / "r.json"
    argv = ["falsify", "--model", str(bad), "--steps", "20", "--samples", "32", "--starts", "1", "--quiet"]
    assert main([*argv, "--json", str(out)]) == 1
    text = capsys.readouterr().out
    assert "model sinrat (basis sinrat)" in text and "VIOLATED" in text
    assert json.loads(out.read_text())["violation"] is True
    assert main([*argv, "--b", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("symadapt falsify: --b: expected no --b with --model") and err.count("\n") == 1


# -- an objective is one object: the built-in ones by name or as objects, and one of your own -----
@dataclass(frozen=True)
class MaxD(Objective):
    """q_t = D_t, against Lemma a)'s D_t <= D* + sqrt(V_0) (``lemma_a``), or against D_t <= D*,
    which the law does not promise (its estimate of D overshoots D*)."""

    lemma_a: bool = True

    def per_step(self, setup, run):
        return np.asarray(run.estimate)[..., setup.d + 1]  # p = [theta, b, D, eps]

    def margin(self, setup, run, q, worst):
        return worst - setup.D - (math.sqrt(float(run.V[0])) if self.lemma_a else 0.0)

    def surrogates(self, setup, loop, t, start):
        return [loop.estimates[t][setup.d + 1]]


def test_an_objective_of_your_own_is_searched_and_reported():
    kept = MaxD("max-D", "Lemma a): D_t <= D* + sqrt(V_0)", ("lemma-a",))
    r = proofs_checks.falsify(kept, G=3.0, b0=4.0, **FAST)
    assert not r.violation and r.margin < 0, r.summary()
    again = _resimulated(r)
    assert np.max(again.estimate[:, 2]) == r.worst == again.estimate[r.t, 2]  # the re-simulated D_t
    assert (r.objective, r.claim, r.to_dict()["objective"]) == ("max-D", kept.statement, "max-D")
    unpromised = MaxD("max-D-star", "D_t <= D* (not claimed)", lemma_a=False)
    r = proofs_checks.falsify(unpromised, G=3.0, b0=4.0, **FAST)
    assert r.violation and r.margin == r.worst - 1.0 > 0 and r.scenario.bounds_hold(), r.summary()
    assert np.max(_resimulated(r).estimate[:, 2]) == r.worst


def test_a_built_in_objective_as_an_object_is_its_name():
    small = dict(steps=6, samples=12, starts=1, caps=(10,))
    for obj in (BUILT_IN[0], BUILT_IN[2]):
        by_object = proofs_checks.falsify(obj, variant="printed-dead-zone", **small).to_dict()
        by_name = proofs_checks.falsify(obj.name, variant="printed-dead-zone", **small).to_dict()
        by_object.pop("seconds"), by_name.pop("seconds")
        assert by_object == by_name and by_name["violation"]


def test_objectives_name_the_claims_they_attack():
    ids = {c.id for c in proofs_checks.CLAIMS}
    assert falsifier.OBJECTIVES == tuple(o.name for o in BUILT_IN)
    for obj in BUILT_IN:
        assert obj.claims and set(obj.claims) <= ids, obj.name
    assert as_objective("min-b") is BUILT_IN[1]
    with pytest.raises(sa.ValidationError, match="^objective: expected one of v-increase, .*received 3"):
        proofs_checks.falsify(3)
    with pytest.raises(sa.ParameterTypeError, match="^name: expected a non-empty string"):
        MaxD("", "no name")
    with pytest.raises(sa.ParameterTypeError, match="^claims: expected a tuple"):
        MaxD("max-D", "Lemma a)", "lemma-a")
