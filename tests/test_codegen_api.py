"""symadapt.codegen without a compiler: argument validation, files written, CLI."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import symadapt as sa
from symadapt import cli
from symadapt import codegen as cg
from symadapt.errors import ParameterTypeError, ShapeError, ValidationError


@pytest.mark.parametrize("prefix,match", [
    ("9lives", "C identifier"),
    ("my-law", "C identifier"),
    ("", "C identifier"),
    ("static", "not a C keyword"),
    ("_law", "reserved"),
    ("casadi_law", "casadi"),
    ("a" * (cg.MAX_PREFIX + 1), "at most 18 characters"),
])
def test_prefix_rejected(tmp_path, prefix, match):
    with pytest.raises(ValidationError, match=f"prefix: expected .*{match}"):
        cg.generate(tmp_path, prefix=prefix)


def test_prefix_type(tmp_path):
    with pytest.raises(ParameterTypeError, match="prefix: expected a string"):
        cg.generate(tmp_path, prefix=3)


def test_options_are_enums_and_keyword_only(tmp_path):
    with pytest.raises(ParameterTypeError, match="precision: expected one of Precision.DOUBLE, Precision.FL"):
        cg.generate(tmp_path, precision="float")
    with pytest.raises(ParameterTypeError, match="what: expected one of What.UPDATE, What.CONTROLLER"):
        cg.generate(tmp_path, what="update")
    with pytest.raises(TypeError, match="positional"):
        cg.generate(tmp_path, "symadapt")  # noqa


def test_dimensions_checked(tmp_path):
    with pytest.raises(ValidationError, match="d: expected an integer >= 1"):
        cg.generate(tmp_path, d=0)
    with pytest.raises(ShapeError, match="d: expected d equal to the basis' d = 2"):
        cg.generate(tmp_path, d=3, basis=sa.Basis.linear(2))
    with pytest.raises(ValidationError, match="basis: expected a Basis for the controller when d != 1"):
        cg.generate(tmp_path, d=2, what=cg.What.CONTROLLER)
    with pytest.raises(ParameterTypeError, match="basis: expected a symadapt.Basis"):
        cg.generate(tmp_path, basis="paper")
    with pytest.raises(ParameterTypeError, match="gain: expected a FixedGain or SingularityAvoidingGain"):
        cg.generate(tmp_path, gain=1.0)


def test_out_dir_checked(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(ValidationError, match="out_dir: expected a directory"):
        cg.generate(f)
    with pytest.raises(ParameterTypeError, match="out_dir: expected a directory path"):
        cg.generate(None)


@pytest.mark.parametrize("what", list(cg.What))
@pytest.mark.parametrize("precision", list(cg.Precision))
def test_files_written_and_deterministic(tmp_path, what, precision):
    a = cg.generate(tmp_path / "a", prefix="fw", what=what, precision=precision, basis=sa.Basis.linear(2))
    b = cg.generate(tmp_path / "b", prefix="fw", what=what, precision=precision, basis=sa.Basis.linear(2))
    names = {p.name for p in a.files}
    assert names == {"fw.c", "fw.h", "main.c", "Makefile", "fw.cmake", "README.md", "analysis.c", "analyze.sh"}
    for pa, pb in zip(a.files, b.files, strict=True):
        assert pa.read_text() == pb.read_text()
    src = a.source.read_text()
    # every function with external linkage in the library source carries the prefix
    external = re.findall(r"^(?!static)[A-Za-z_][\w\s\*]*?\b(\w+)\(", src, re.M)
    assert external and all(name.startswith("fw_") for name in external), external
    code_only = re.sub(r"/\*.*?\*/", "", src, flags=re.S)
    assert not re.search(r"\b(malloc|calloc|free|printf|fprintf|puts)\b|<stdio.h>|<stdlib.h>", code_only)
    assert f"typedef {precision.value} fw_real;" in a.header.read_text()
    assert a.d == 2 and (a.N == 2 if what is cg.What.CONTROLLER else a.N is None)


def test_generated_from_the_package_function(tmp_path):
    """The kernel is the CasADi output for AdaptiveLaw.casadi_function() (same graph)."""
    law = sa.AdaptiveLaw(1)
    code = cg.generate(tmp_path)
    assert code.functions[0] is law.casadi_function() or \
        code.functions[0].serialize() == law.casadi_function().serialize()
    assert "adaptive_law_update:(estimate[4],chi[2],g,y)" in code.source.read_text()


def test_controller_function_is_closed_loop_without_plant(example):
    """controller_step with the plant's y_t equals ClosedLoop.step_function."""
    import numpy as np

    plant, law, initial, scenario = example
    step, init = cg.controller_functions(plant.basis, law)
    cl = sa.ClosedLoop(plant, law)
    x, u = np.array([0.3]), 0.2
    for t in range(1, 6):
        ref = cl.step_function(initial, x, u, scenario.ystar[t], scenario.v[t], scenario.Delta[t],
                               scenario.g[t])
        y = float(ref[3])
        got = step(initial, x, u, y, scenario.g[t], scenario.ystar[t])
        assert np.array_equal(np.array(got[0]), np.array(ref[0]))  # estimate
        assert float(got[2]) == float(ref[2])                      # u_t
    assert float(init(initial, x, 1.0)[0]) == float(cl.init_function(initial, x, 1.0, 0.0)[0])
    with pytest.raises(ShapeError, match="basis: expected a basis with d = 1"):
        cg.controller_functions(sa.Basis.linear(2), law)


def test_cli_writes_files(tmp_path, capsys):
    rc = cli.main(["codegen", "--out", str(tmp_path), "--prefix", "ctl", "--precision", "float",
                   "--what", "controller", "--basis", "linear:2", "--gain", "avoid:1.0,0.2,1.8,0.4"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "ctl.c" in out and (tmp_path / "ctl.h").exists()
    assert "gamma_min=0.2" in (tmp_path / "ctl.c").read_text()


def test_cli_json_summary(tmp_path, capsys):
    import json

    summary_path = tmp_path / "codegen.json"
    assert cli.main(["codegen", "--out", str(tmp_path / "c"), "--prefix", "law1", "--json", str(summary_path)]) == 0
    summary = json.loads(summary_path.read_text())
    assert summary["prefix"] == "law1" and summary["precision"] == "double" and summary["d"] == 1
    assert all(Path(f).exists() for f in summary["files"]) and summary["step_function"] == "law1_step"


@pytest.mark.parametrize("argv,match", [
    (["--prefix", "9x"], "prefix: expected a C identifier"),
    (["--basis", "cubic"], "basis: expected paper, linear:N"),
    (["--gain", "fixed:abc"], "gain: expected avoid"),
    (["--gain", "fixed:2.5"], r"gamma: expected a number in the open interval \(0, 2\)"),
    (["--d", "2", "--basis", "paper"], "d: expected d equal to the basis' d = 1"),
])
def test_cli_bad_arguments(tmp_path, capsys, argv, match):
    assert cli.main(["codegen", "--out", str(tmp_path), *argv]) == 2
    assert re.search(match, capsys.readouterr().err)


def test_cli_help(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["codegen", "--help"])
    assert exc.value.code == 0
    assert "--precision" in capsys.readouterr().out


def test_parse_helpers():
    from symadapt.registry import BASES, GAINS

    assert BASES.parse("poly:3:2").d == 6
    assert GAINS.parse("fixed:0.5") == sa.FixedGain(0.5)
    with pytest.raises(ValidationError, match="basis: expected"):
        BASES.parse("poly:")
