"""``symadapt simulate --model`` and ``symadapt estimate --model`` give what the Python API
gives on the model's objects; a bad model file is one line on stderr and exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import symadapt as sa
from symadapt.cli import main
from symadapt.cli.paper import summarize

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "model_sinrat.toml"


def test_the_example_file_is_the_issue_plant():
    model = sa.load_model(EXAMPLE)
    assert model.plant.name == "sinrat" and (model.N, model.d) == (2, 2)
    assert model.plant.theta.tolist() == [0.6, 0.25] and model.plant.b == -1.3
    x = np.array([0.8, -1.7])
    assert model.plant.basis(x).tolist() == [np.sin(0.8), -1.7 / (1 + 1.7 ** 2)]
    assert (model.signals.steps, model.signals.seed) == (200, 0)


def test_simulate_equals_the_python_api(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--model", str(EXAMPLE), "--out", str(out), "--steps", "80", "--seed", "3"]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"Model {EXAMPLE} (sinrat, AdaptiveLaw(d=2") and "completed 80 steps" in text
    model = sa.load_model(EXAMPLE)
    result = sa.simulate(model.plant, model.law, model.scenario(seed=3, steps=80), model.initial, x0=model.x0)
    ref = result.to_csv(tmp_path / "ref.csv")
    assert (out / "trajectory.csv").read_bytes() == ref.read_bytes()
    summary = json.loads((out / "summary.json").read_text())
    assert {k: summary[k] for k in summarize(result)} == json.loads(json.dumps(summarize(result)))
    assert (summary["seed"], summary["plant"], summary["model"]) == (3, "sinrat", str(EXAMPLE))
    assert [Path(f).name for f in summary["figures"]] == ["fig1.png", "fig2.png", "fig3.png"]
    assert all(Path(f).stat().st_size > 0 for f in summary["figures"])


def test_simulate_defaults_come_from_the_signals_table(tmp_path, capsys):
    text = EXAMPLE.read_text().replace("steps = 200", "steps = 30").replace("seed = 0", "seed = 5")
    path = tmp_path / "m.toml"
    path.write_text(text)
    assert main(["simulate", "--model", str(path), "--out", str(tmp_path / "o")]) == 0
    assert "seed 5: completed 30 steps" in capsys.readouterr().out
    ref = sa.load_model(path).simulate().to_csv(tmp_path / "ref.csv")
    assert (tmp_path / "o" / "trajectory.csv").read_bytes() == ref.read_bytes()


def test_estimate_with_a_model_equals_estimate_offline(tmp_path, capsys):
    model = sa.load_model(EXAMPLE)
    run = model.simulate(seed=1, steps=120)
    data = run.to_csv(tmp_path / "data.csv")
    out = tmp_path / "est"
    assert main(["estimate", str(data), "--model", str(EXAMPLE), "--out", str(out), "--no-plots"]) == 0
    assert "on basis 'sinrat'" in capsys.readouterr().out
    ref = sa.estimate_offline(model.plant.basis, model.law, run.y, run.u, run.g, model.initial, x0=model.x0,
                              name="data").to_csv(tmp_path / "ref.csv")
    assert (out / "estimates.csv").read_bytes() == ref.read_bytes()
    # the estimator over the run's own data recovers the run's estimates (one law, one graph)
    est = json.loads((out / "summary.json").read_text())["final_estimate"]
    assert est["theta"] == run.theta[-1].tolist() and est["b"] == float(run.b[-1])


def test_estimate_refuses_options_the_model_gives(tmp_path, capsys):
    data = sa.load_model(EXAMPLE).simulate(steps=20).to_csv(tmp_path / "data.csv")
    for option, value in (("--law", "rls"), ("--basis", "linear:2"), ("--initial", "0,0,1,0,0")):
        code = main(["estimate", str(data), "--model", str(EXAMPLE), "--out", str(tmp_path / "o"), option, value])
        err = capsys.readouterr().err
        assert code == 2
        assert err == f"symadapt estimate: {option}: expected no {option} with --model (the model file gives it), " \
                      f"received {value}\n"


@pytest.mark.parametrize("command", ["simulate", "estimate"])
def test_a_bad_model_file_is_one_line_and_exit_2(tmp_path, capsys, command):
    path = tmp_path / "bad.toml"
    path.write_text(EXAMPLE.read_text().replace('"sin(x[0])"', '"sin(x[3])"'))
    data = tmp_path / "data.csv"
    data.write_text("y,u,g\n0,0,1\n1,0,1\n")
    args = ["simulate"] if command == "simulate" else ["estimate", str(data)]
    assert main([*args, "--model", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err == (f"symadapt {command}: {path}: plant.phi[0]: expected an index 0..1 of x (N = 2 past outputs), "
                   "received x[3] at column 5 of 'sin(x[3])'\n")
    assert main([*args, "--model", str(tmp_path / "absent.toml"), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.startswith(f"symadapt {command}: model: expected an existing TOML model file")


def test_the_readme_model_loads():
    import re

    blocks = re.findall(r"```toml\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    assert len(blocks) == 1
    model = sa.loads_model(blocks[0])
    example = sa.load_model(EXAMPLE)
    assert np.array_equal(model.plant.theta, example.plant.theta) and model.plant.b == example.plant.b
    assert str(model.plant.basis.expr) == str(example.plant.basis.expr)
    assert np.array_equal(model.initial, example.initial)


def test_estimate_warns_of_a_model_b0_of_the_other_sign(tmp_path, capsys):
    data = sa.load_model(EXAMPLE).simulate(seed=0).to_csv(tmp_path / "data.csv")
    wrong = tmp_path / "wrong.toml"
    wrong.write_text(EXAMPLE.read_text().replace("estimate = [0.0, 0.0, -1.0, 0.0, 0.0]",
                                                 "estimate = [0.0, 0.0, 1.0, 0.0, 0.0]"))
    out = tmp_path / "est"
    assert main(["estimate", str(data), "--model", str(wrong), "--out", str(out), "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("symadapt estimate: warning: initial estimate: b_0 = 1 has the opposite sign of the "
                          "least-squares fit b = -1.")
    initial = json.loads((out / "summary.json").read_text())["initial"]
    assert initial == {"estimate": [0.0, 0.0, 1.0, 0.0, 0.0], "source": f"the model file {wrong}"}


def test_check_runs_the_claims_about_the_models_law_and_its_basis(tmp_path, capsys):
    """``symadapt check --model``: the per-step claims at the model's d and variant, sector-5 on its
    basis, compat-14 on its plant, the claims about the Section 5 runs listed as not applying; the rows
    are the Python API's."""
    import proofs_checks as pc

    out = tmp_path / "check.json"
    rc = main(["check", "--model", str(EXAMPLE), "--claim", "lyapunov-28", "--claim", "sector-5", "--claim",
               "compat-14", "--claim", "lemma-a", "--jobs", "1", "--quiet", "--no-cache", "--json", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and "does not apply to the model: lemma-a (about the Section 5 example's runs" in text
    rows = {r["claim"]: r for r in json.loads(out.read_text())["results"]}
    assert set(rows) == {"lyapunov-28", "sector-5", "compat-14"}
    model = sa.load_model(EXAMPLE)
    compat = next(pc.on_model.plant_results(model, claims=["compat-14"]))
    assert rows["compat-14"]["variant"] == "plant sinrat" and rows["compat-14"]["verdict"] == compat.verdict.value
    assert compat.verdict is pc.Verdict.PROVED
    api = pc.run_claim("lyapunov-28", model.law)
    assert (rows["lyapunov-28"]["d"], rows["lyapunov-28"]["verdict"]) == (2, api.verdict.value) == (2, "proved")
    assert rows["sector-5"]["variant"] == "basis sinrat" and rows["sector-5"]["d"] == 2
    assert rows["sector-5"]["verdict"] == pc.sector_result(model.plant.basis, pc.Expect.INFO).verdict.value


def test_check_proves_the_guard_on_the_models_basis(tmp_path, sinrat_guard):
    """``check --model --claim controller-11``: the row on the law (linear basis) and the row on the
    model's basis (free step + phi defined everywhere), the latter the Python API's (``sinrat_guard``:
    ``proofs_checks.controller_result`` on the same model)."""
    out = tmp_path / "check.json"
    assert main(["check", "--model", str(EXAMPLE), "--claim", "controller-11", "--jobs", "1", "--quiet",
                 "--no-cache", "--json", str(out)]) == 0
    rows = {r["variant"]: r for r in json.loads(out.read_text())["results"]}
    assert set(rows) == {"corrected", "basis sinrat"}
    api = sinrat_guard
    assert rows["basis sinrat"]["verdict"] == api.verdict.value == "proved"
    assert rows["basis sinrat"]["detail"] == api.detail and rows["corrected"]["verdict"] == "proved"


@pytest.mark.parametrize("extra, option", [(["--d", "1"], "--d"), (["--variant", "printed"], "--variant")])
def test_check_model_refuses_what_the_model_gives(extra, option, capsys):
    assert main(["check", "--model", str(EXAMPLE), *extra, "--claim", "lyapunov-28"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"symadapt check: {option}: expected no {option} with --model") and err.count("\n") == 1


CAMPAIGN = """
[campaign]
name = "m"
runs = 3
steps = 60
chunk_size = 1
[[plants]]
{plants}
[[scenarios]]
setpoints = [[0, 1.0]]
initial = [0.0, 0.0, -1.0, 0.0, 0.0]
[[laws]]
kind = "paper"
"""


def test_a_campaign_plant_from_a_model_file_runs_as_simulate(tmp_path):
    """``[[plants]] model = "FILE"`` (relative to the campaign file): the plant of the model file,
    built by name in any worker (basis kind "expressions"); a run equals simulate on the model's plant."""
    from symadapt import campaign as C

    (tmp_path / "m.toml").write_text(EXAMPLE.read_text())
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(CAMPAIGN.format(plants='model = "m.toml"'))
    cfg = C.load_config(cfg_path)
    spec, model = cfg.plants[0], sa.load_model(EXAMPLE)
    assert (spec.name, spec.basis.name, spec.theta, spec.b) == ("sinrat", "expressions", (0.6, 0.25), -1.3)
    x = np.random.default_rng(0).normal(size=(2, 50)) * 3
    assert np.array_equal(np.array(spec.build().basis.function(x)), np.array(model.plant.basis.function(x)))
    out = C.run(cfg)
    sc = C.build_scenario(cfg.scenarios[0], cfg.settings.steps, cfg.settings.seed, 0, 1)
    res = sa.simulate(model.plant, sa.AdaptiveLaw(2), sc, np.array(cfg.scenarios[0].initial))
    i = np.flatnonzero(out.runs["run"] == 1)[0]
    assert out.runs["rms_e"][i] == np.sqrt(np.mean(res.e[1:] ** 2))


def test_campaign_command_model_replaces_the_plants(tmp_path, capsys):
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(CAMPAIGN.format(plants="theta = [-0.5]\nb = 4.0"))
    assert main(["campaign", str(cfg_path), "--model", str(EXAMPLE), "--out", str(tmp_path / "o"),
                 "--executor", "serial", "--no-plots", "--no-progress"]) == 0
    runs = (tmp_path / "o" / "runs.csv").read_text().splitlines()
    assert len(runs) == 7 and all(line.startswith("sinrat,") for line in runs[1:])  # 3 runs x (paper, the model's)
    header = runs[0].split(",")
    laws = {line.split(",")[header.index("law")] for line in runs[1:]}
    assert laws == {"paper", "model_sinrat"}


_LAW_FIXED = """[law]
kind = "adaptive"
variant = "printed-normalization"

[law.gain]
kind = "fixed"
gamma = 0.7
"""
_LAW_RLS = """[law]
kind = "rls"
forgetting = 0.98
"""


@pytest.mark.parametrize("law_text, kind", [(None, "paper"), (_LAW_FIXED, "paper-fixed-gain"), (_LAW_RLS, "rls")])
def test_a_campaign_law_from_a_model_file_is_the_models_law(tmp_path, law_text, kind):
    """``[[laws]] model = "FILE"``: the model's [law] as a campaign law (kind and options), built for the
    cell into the same graph as load_model's law."""
    from symadapt import campaign as C
    from symadapt.campaign.spec import build_law

    text = EXAMPLE.read_text()
    if law_text is not None:
        start, end = text.index("[law]"), text.index("[initial]")
        text = text[:start] + law_text + "\n" + text[end:]
    (tmp_path / "m.toml").write_text(text)
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(CAMPAIGN.format(plants='model = "m.toml"') + '[[laws]]\nmodel = "m.toml"\n')
    cfg = C.load_config(cfg_path)
    spec = cfg.laws[1]
    assert (spec.label, spec.kind.name) == ("m", kind)
    built = build_law(spec, cfg.plants[0], cfg.scenarios[0])
    model = sa.load_model(tmp_path / "m.toml")
    basis = model.plant.basis
    assert (sa.Controller(basis, built).step_function.serialize()
            == sa.Controller(basis, model.law).step_function.serialize())


def test_the_models_law_joins_once(tmp_path):
    """``--model`` adds the model's law unless a [[laws]] table names that file already."""
    from symadapt import campaign as C

    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(CAMPAIGN.format(plants="theta = [-0.5]\nb = 4.0"))
    assert [law.label for law in C.load_config(cfg_path, model=EXAMPLE).laws] == ["paper", "model_sinrat"]
    cfg_path.write_text(CAMPAIGN.format(plants="theta = [-0.5]\nb = 4.0")
                        + f'[[laws]]\nmodel = "{EXAMPLE}"\nlabel = "mine"\n')
    assert [law.label for law in C.load_config(cfg_path, model=EXAMPLE).laws] == ["paper", "mine"]


@pytest.mark.parametrize("extra, key", [('model = "missing.toml"', "laws[1].model"),
                                        ('model = "m.toml"\nlabel = 3', "laws[1].label"),
                                        ("model = 3", "laws[1].model")])
def test_a_bad_model_law_names_the_key(tmp_path, extra, key):
    from symadapt import campaign as C

    (tmp_path / "m.toml").write_text(EXAMPLE.read_text())
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(CAMPAIGN.format(plants='model = "m.toml"') + f"[[laws]]\n{extra}\n")
    with pytest.raises((C.ConfigError, C.ConfigTypeError)) as exc:
        C.load_config(cfg_path)
    assert exc.value.parameter == key


@pytest.mark.parametrize("plants, key", [('model = "missing.toml"', "plants[0].model"),
                                         ('model = "m.toml"\ntheta = [1.0]', "plants[0].theta"),
                                         ("model = 3", "plants[0].model")])
def test_a_bad_model_plant_names_the_key(tmp_path, plants, key):
    from symadapt import campaign as C

    (tmp_path / "m.toml").write_text(EXAMPLE.read_text())
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(CAMPAIGN.format(plants=plants))
    with pytest.raises((C.ConfigError, C.ConfigTypeError)) as exc:
        C.load_config(cfg_path)
    assert exc.value.parameter == key


def test_the_example_campaign_on_the_model_loads_with_the_models_plant():
    from symadapt import campaign as C

    cfg = C.load_config(ROOT / "examples" / "campaign_model.toml")
    assert [p.name for p in cfg.plants] == ["sinrat"] and len(cfg.scenarios) == 2
    other = C.load_config(ROOT / "examples" / "campaign_model.toml", model=ROOT / "examples" / "model_sinrat.toml")
    assert other.plants == cfg.plants and other.scenarios[0].initial == tuple(sa.load_model(EXAMPLE).initial)
