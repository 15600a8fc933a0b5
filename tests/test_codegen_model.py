"""The generated controller example runs the model's own plant (``generate(model=)``,
``symadapt codegen --model``), and says which plant it runs without one."""

from __future__ import annotations

import ctypes
import re
import subprocess
from pathlib import Path

import casadi as cs
import numpy as np
import pytest
from _codegen_support import GCC, compile_c, needs_gcc

import symadapt as sa
from symadapt import codegen as cg
from symadapt.cli import main

MODEL = Path(__file__).resolve().parent.parent / "examples" / "model_sinrat.toml"
END = re.compile(r"end: \|y - y\*\| = ([0-9.]+); learned eps = ([0-9.]+), D = ([0-9.]+)")


def _run(directory: Path) -> list[str]:
    if subprocess.run(["make", "--version"], capture_output=True).returncode != 0:
        pytest.skip("make not available")
    out = subprocess.run(["make", "-s", "CC=" + GCC, "run"], cwd=directory, capture_output=True, text=True,
                         check=True)
    return out.stdout.strip().splitlines()


@needs_gcc
@pytest.mark.parametrize("precision", list(cg.Precision))
def test_the_example_runs_the_models_plant_and_says_so(tmp_path, precision):
    model = sa.load_model(MODEL)
    code = cg.generate(tmp_path, what=cg.What.CONTROLLER, precision=precision, model=model)
    assert (code.plant, code.bounds) == (model.plant, (0.05, 0.0)) and code.law is model.law
    lines = _run(tmp_path)
    assert lines[0] == ("plant: the model's own plant 'sinrat': theta = [0.6, 0.25], b = -1.3, basis 'sinrat', "
                        "|v_t| = eps = 0.05, Delta_t in [0, 0 g_t]")
    err, eps, D = (float(v) for v in END.match(lines[-1]).groups())
    assert err <= eps + D  # (31) with the learned bounds (g_t <= 1)
    assert float(re.search(r"b = *(-?[0-9.]+)", lines[-2]).group(1)) < 0  # b_t kept the sign of b_0 (and b)


@needs_gcc
def test_the_examples_plant_is_the_models_output_expression(tmp_path):
    """The C of the example's plant gives Plant.output_expression(x, u, 0, 0) to rounding, on random
    and large inputs (it is CasADi's code generator's, like the library's kernels)."""
    model = sa.load_model(MODEL)
    code = cg.generate(tmp_path / "gen", what=cg.What.CONTROLLER, model=model)
    main_c = code.example.read_text()
    block = main_c[main_c.index("/* The model's plant"):main_c.index("/* The status bits")]
    src = tmp_path / "plant.c"
    src.write_text("#include <math.h>\n" + block
                   + "double call(const double *x, double u) { return model_plant(x, u); }\n")
    lib = ctypes.CDLL(str(compile_c([src], tmp_path / "libplant.so")))
    lib.call.restype, lib.call.argtypes = ctypes.c_double, [ctypes.POINTER(ctypes.c_double), ctypes.c_double]
    x, u = cs.SX.sym("x", 2), cs.SX.sym("u")
    f = cs.Function("f", [x, u], [model.plant.output_expression(x, u, 0, 0)])
    rng = np.random.default_rng(0)
    for xv, uv in zip(rng.normal(size=(500, 2)) * np.array([[3.0], [1e3]])[rng.integers(0, 2, 500)],
                      rng.normal(size=500) * 10, strict=True):
        arr = (ctypes.c_double * 2)(*xv)
        want = float(f(xv, uv))
        assert abs(lib.call(arr, uv) - want) <= 1e-14 * max(1.0, abs(want))


@needs_gcc
@pytest.mark.parametrize("basis, text", [(sa.Basis.paper(), "plant: the Section 5 example, theta = -0.5, b = 4"),
                                         (sa.Basis.linear(2), "plant: a stable linear stand-in")])
def test_without_a_model_the_example_says_which_plant_it_runs(tmp_path, basis, text):
    cg.generate(tmp_path, what=cg.What.CONTROLLER, basis=basis)
    lines = _run(tmp_path)
    assert lines[0].startswith(text) and END.match(lines[-1])


def test_codegen_command_with_a_model(tmp_path, capsys):
    assert main(["codegen", "--out", str(tmp_path / "c"), "--what", "controller", "--model", str(MODEL)]) == 0
    assert "model_plant" in (tmp_path / "c" / "main.c").read_text()
    api = cg.generate(tmp_path / "p", what=cg.What.CONTROLLER, model=sa.load_model(MODEL))
    assert (tmp_path / "c" / "symadapt.c").read_text() == api.source.read_text()
    capsys.readouterr()
    for option, value in (("--basis", "paper"), ("--gain", "fixed:1"), ("--d", "2")):
        assert main(["codegen", "--out", str(tmp_path / "x"), "--model", str(MODEL), option, value]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"symadapt codegen: {option}: expected no {option} with --model"), err
        assert err.count("\n") == 1
    with pytest.raises(sa.ValidationError, match="basis: expected no basis with model"):
        cg.generate(tmp_path / "y", model=sa.load_model(MODEL), basis=sa.Basis.linear(2))
    with pytest.raises(sa.ParameterTypeError, match="model: expected a symadapt.Model"):
        cg.generate(tmp_path / "y", model=str(MODEL))
