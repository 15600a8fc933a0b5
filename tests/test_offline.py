"""The estimator over recorded data: estimate_offline, its result, `symadapt estimate` and the
ready example on a log of a plant outside symadapt."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import symadapt as sa
from symadapt.baselines.laws import RLS, BoxProjection, FixedDeadZone, NormalizedGradient, SigmaModification
from symadapt.cli import main

ROOT = Path(__file__).resolve().parent.parent
PNG = b"\x89PNG\r\n\x1a\n"
DIAG = ("gamma", "ebar", "f0", "D0", "active")


def _laws(d):
    fixed = sa.FixedGain(0.8)
    return [sa.AdaptiveLaw(d), sa.AdaptiveLaw(d, gain=fixed), NormalizedGradient(d, gain=fixed),
            FixedDeadZone(d, eps_bound=0.5, D_bound=1.0, gain=fixed),
            SigmaModification(d, reference=[0.0] * d + [1.0], sigma=0.01, gain=fixed),
            BoxProjection(d, lower=[-3] * d + [0.1], upper=[3] * d + [6]), RLS(d, forgetting=0.97)]


@pytest.mark.parametrize("law", _laws(1), ids=lambda law: f"{type(law).__name__}-{law.label}")
def test_reproduces_a_simulated_run_bit_for_bit(law, example):
    r = sa.simulate(example.plant, law, sa.paper_scenario(seed=7, steps=300), [0.5, 1.0, 0.0, 0.0])
    assert r.diverged_at is None
    est = sa.estimate_offline(example.plant.basis, law, r.y, r.u, r.g, [0.5, 1.0, 0.0, 0.0])
    np.testing.assert_array_equal(est.estimate, r.estimate)
    for k in DIAG:
        np.testing.assert_array_equal(getattr(est, k), getattr(r, k), err_msg=k)
    assert est.diverged_at is None and est.T == 300 and est.ystar is None


@pytest.mark.parametrize("law", _laws(2)[::3], ids=lambda law: type(law).__name__)
def test_past_outputs_before_the_data(law):
    """N = 2 with x0: x_0 = [y_0, x0[1]] and x_{t-1} from the data afterwards, as in simulate."""
    plant = sa.Plant(theta=[0.4, -0.2], b=1.2, basis=sa.Basis.linear(2))
    x0 = [0.7, -0.4]
    p0 = [0.3, 0.3, 1.0, 0.0, 0.0]
    r = sa.simulate(plant, law, sa.paper_scenario(seed=8, steps=200), p0, x0=x0)
    est = sa.estimate_offline(plant.basis, law, r.y, r.u, r.g, p0, x0=x0)
    np.testing.assert_array_equal(est.estimate, r.estimate)
    wrong = sa.estimate_offline(plant.basis, law, r.y, r.u, r.g, p0)
    assert wrong.ebar[1] != r.ebar[1]  # ebar_1 reads phi(x_0), x_0 = [y_0, x0[1]]


def test_single_sample_and_divergence():
    law, basis = sa.AdaptiveLaw(1), sa.Basis.paper()
    one = sa.estimate_offline(basis, law, [1.0], [0.0], [0.0], [1.5, 0.5, 0.0, 0.0])
    assert one.T == 0 and one.estimate.shape == (1, 4) and np.isnan(one.ebar[0]) and one.gamma[0] == 1.0
    # outputs so large that ||w||^2 overflows: the estimate becomes NaN and the record stops there
    y = np.array([0.0, 1.0, 2.0, 1e300, 1.0, 2.0])
    est = sa.estimate_offline(basis, law, y, [1e200] * 6, [0.0] * 6, [1.5, 0.5, 0.0, 0.0])
    assert est.diverged_at is not None and est.t.size == est.diverged_at and "stopped at step" in est.status
    assert np.isfinite(est.estimate).all()


@pytest.mark.parametrize("kwargs,error,name", [
    (dict(y=[0.0, 1.0], u=[0.0], g=[0.0, 0.0]), sa.ShapeError, "u"),
    (dict(y=[0.0, np.nan], u=[0.0, 0.0], g=[0.0, 0.0]), sa.NonFiniteError, "y"),
    (dict(y=[0.0, 1.0], u=[0.0, 0.0], g=[0.0, -1.0]), sa.ValidationError, "g"),
    (dict(y=[[0.0, 1.0]], u=[0.0, 0.0], g=[0.0, 0.0]), sa.ShapeError, "y"),
    (dict(y=[], u=[], g=[]), sa.ShapeError, "y"),
    (dict(y=["a", "b"], u=[0.0, 0.0], g=[0.0, 0.0]), sa.ParameterTypeError, "y"),
])
def test_bad_data_is_typed(kwargs, error, name):
    with pytest.raises(error) as exc:
        sa.estimate_offline(sa.Basis.paper(), sa.AdaptiveLaw(1), initial=[1.5, 0.5, 0.0, 0.0], **kwargs)
    assert exc.value.parameter == name
    with pytest.raises(sa.ShapeError, match="basis"):
        sa.estimate_offline(sa.Basis.linear(2), sa.AdaptiveLaw(1), [0.0], [0.0], [0.0], [1.5, 0.5, 0.0, 0.0])
    with pytest.raises(sa.ValidationError, match="initial"):
        sa.estimate_offline(sa.Basis.paper(), sa.AdaptiveLaw(1), [0.0], [0.0], [0.0], [1.5, 0.0, 0.0, 0.0])
    with pytest.raises(sa.ParameterTypeError, match="name"):
        sa.estimate_offline(sa.Basis.paper(), sa.AdaptiveLaw(1), [0.0], [0.0], [0.0], [1.5, 0.5, 0.0, 0.0], name=3)


def test_a_fixed_gain_controller_is_not_an_estimator(example):
    from symadapt.baselines.linearized import Design, design_controller

    law = design_controller(Design.POLE_PLACEMENT, example.plant, y_op=1.0)
    with pytest.raises(sa.ValidationError, match="law: expected an estimator whose update needs no set-point"):
        sa.estimate_offline(example.plant.basis, law, [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], example.initial)


def test_columns_and_csv_round_trip(tmp_path, example):
    r = sa.simulate(example.plant, example.law, example.scenario, example.initial)
    est = sa.estimate_offline(example.plant.basis, example.law, r.y, r.u, r.g, example.initial, name="lab")
    assert list(est.columns())[:8] == ["t", "y", "u", "g", "theta", "b", "D", "eps"] and est.name == "lab"
    path = est.to_csv(tmp_path / "e.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert [float(row["b"]) for row in rows] == est.b.tolist()


def test_estimate_command_reproduces_the_paper_run(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path / "paper")]) == 0
    capsys.readouterr()
    out = tmp_path / "est"
    assert main(["estimate", str(tmp_path / "paper" / "trajectory.csv"), "--basis", "paper", "--initial",
                 "1.5,0.5,0,0", "--out", str(out), "--json", str(tmp_path / "s.json")]) == 0
    text = capsys.readouterr().out
    assert "estimated over 100 steps" in text
    got = np.genfromtxt(out / "estimates.csv", delimiter=",", names=True)
    ref = np.genfromtxt(tmp_path / "paper" / "trajectory.csv", delimiter=",", names=True)
    for k in ("theta", "b", "D", "eps", "gamma", "f0", "D0", "active"):
        np.testing.assert_array_equal(got[k], ref[k], err_msg=k)
    for name in ("data.png", "parameters.png", "bounds.png"):
        assert (out / name).read_bytes().startswith(PNG)
    summary = json.loads((out / "summary.json").read_text())
    assert summary == json.loads((tmp_path / "s.json").read_text()) and summary["steps"] == 100


@pytest.mark.parametrize("argv,match", [
    (["--y", "nope"], r"--y: expected a column of trajectory.csv \(t, y, u"),
    (["--law", "deadbeat"], "deadbeat' is a fixed controller"),
    (["--law", "dead-zone"], "eps_bound: expected the known bound"),
    (["--law", "rls:0.9,1,2,3"], "at most 3 options for rls"),
    (["--law", "rls:lambda=0.9"], "options of rls"),
    (["--basis", "cubic"], "basis: expected paper, linear:N"),
    (["--initial", "1,2"], "initial: expected"),
    (["--g", "-1"], "g: expected non-negative bounds"),
])
def test_estimate_command_bad_arguments(tmp_path, capsys, argv, match):
    data = tmp_path / "trajectory.csv"
    data.write_text("t,y,u,g\n0,0.0,0.5,0.1\n1,1.0,0.2,0.3\n2,0.5,0.1,0.2\n")
    assert main(["estimate", str(data), "--out", str(tmp_path / "o"), "--no-plots", *argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("symadapt estimate: ")
    import re

    assert re.search(match, err), err
    assert main(["estimate", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "o")]) == 2


def test_estimate_command_constant_g_and_other_laws(tmp_path, capsys):
    data = tmp_path / "log.csv"
    data.write_text("t,level,valve\n" + "".join(f"{t},{np.sin(t / 5):.6f},{np.cos(t / 7):.6f}\n" for t in range(60)))
    for law in ("rls:0.99", "gradient:0.5", "dead-zone", "sigma-mod", "paper:1.0,0.1,1.9,0.4"):
        argv = ["estimate", str(data), "--y", "level", "--u", "valve", "--g", "1", "--basis", "linear:2",
                "--law", law, "--eps-bound", "0.1", "--D-bound", "0.1", "--no-plots", "--out", str(tmp_path / law)]
        assert main(argv) == 0, capsys.readouterr().err
    assert "estimated over 59 steps" in capsys.readouterr().out


def test_recorded_example_data_is_reproducible_and_estimates(tmp_path):
    """examples/recorded/make_data.py writes exactly the committed log; the example runs on it."""
    script = ROOT / "examples" / "recorded" / "make_data.py"
    proc = subprocess.run([sys.executable, str(script), str(tmp_path / "log.csv")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "log.csv").read_bytes() == (ROOT / "examples" / "recorded" / "plant_log.csv").read_bytes()
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "estimate_recorded.py"), str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "paper  estimated over 800 steps" in proc.stdout and "rls" in proc.stdout
    assert (tmp_path / "o" / "parameters_paper.png").read_bytes().startswith(PNG)
    # the command line of the example's docstring
    assert main(["estimate", str(ROOT / "examples" / "recorded" / "plant_log.csv"), "--basis", "polyc:1:2", "--g",
                 "1", "--initial", "0,0,0,1,0,0", "--no-plots", "--out", str(tmp_path / "cli")]) == 0
    ref = np.genfromtxt(tmp_path / "o" / "estimates_paper.csv", delimiter=",", names=True)
    got = np.genfromtxt(tmp_path / "cli" / "estimates.csv", delimiter=",", names=True)
    np.testing.assert_array_equal(got["b"], ref["b"])


DATA = "t,y,u,g\n0,0.0,0.5,0.1\n1,1.0,0.2,0.3\n2,0.5,0.1,0.2\n"


def test_a_byte_order_mark_before_the_header_is_accepted(tmp_path):
    from symadapt.cli.estimate import read_columns

    plain, bom = tmp_path / "plain.csv", tmp_path / "bom.csv"
    text = DATA.replace("t,y,u,g", "y,t,u,g")  # y first, where the mark sticks to its name
    plain.write_text(text)
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())  # as spreadsheet programs save "CSV UTF-8"
    names = {"y": "y", "u": "u", "g": "0.5"}
    got, ref = read_columns(bom, names), read_columns(plain, names)
    assert all(np.array_equal(got[k], ref[k]) for k in ref) and list(got["g"]) == [0.5] * 3
    assert main(["estimate", str(bom), "--out", str(tmp_path / "o"), "--no-plots"]) == 0


@pytest.mark.parametrize("make,match", [
    (lambda p: p.write_text("t,y,u,g\n0,0.0,0.5," + "1" * 200_000 + "\n"), r"fields of at most 65536 characters.* "
     r"at line 2 \(field larger than field limit"),
    (lambda p: p.write_text("t,y,u,g\n" + "0," * 600_000 + "\n"), r"lines of at most 1048576 characters, received "
     r"a longer line 2 in"),
])
def test_a_damaged_csv_gives_one_line(make, match, tmp_path, capsys):
    data = tmp_path / "d.csv"
    make(data)
    assert main(["estimate", str(data), "--out", str(tmp_path / "o"), "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and err.startswith("symadapt estimate: DATA.csv: "), err
    import re

    assert re.search(match, err), err


def test_a_huge_sparse_csv_is_refused_without_reading_it(tmp_path, capsys):
    """A 2 GB file of NUL bytes (``truncate -s 2G``): refused at its first line, never read into memory."""
    import resource

    data = tmp_path / "sparse.csv"
    with open(data, "wb") as fh:
        fh.truncate(2 * 1024**3)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert main(["estimate", str(data), "--out", str(tmp_path / "o"), "--no-plots"]) == 2
    assert "lines of at most 1048576 characters, received a longer line 1 in sparse.csv" in capsys.readouterr().err
    grown_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert grown_kb < 200 * 1024  # at most one bounded line was held (the old reader took 4.3 GB)


def test_the_row_limit(tmp_path, monkeypatch):
    from symadapt.cli import estimate

    monkeypatch.setattr(estimate, "MAX_ROWS", 2)
    data = tmp_path / "d.csv"
    data.write_text(DATA)
    with pytest.raises(sa.errors.ValidationError, match=r"DATA.csv: expected at most 2 data rows, received more in "
                       r"d.csv$"):
        estimate.read_columns(data, {"y": "y"})
    monkeypatch.setattr(estimate, "MAX_ROWS", 3)
    assert len(estimate.read_columns(data, {"y": "y"})["y"]) == 3
