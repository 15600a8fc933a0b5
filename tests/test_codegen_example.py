"""`symadapt codegen --what controller --basis B`: the example runs for every basis the command
line accepts; for a (C2) basis it explains, and a step that cannot be computed is reported with
its status bits decoded; `--basis` with `--what update` is an error."""

from __future__ import annotations

import subprocess

import pytest
from _codegen_support import GCC, needs_gcc

import symadapt as sa
from symadapt import codegen as cg
from symadapt.cli import main
from symadapt.growth import GrowthWarning

pytestmark = [pytest.mark.codegen, needs_gcc]

# every kind of symadapt.registry.BASES, with N > 1 and a constant term among them
SPELLINGS = ["paper", "linear", "linear:3", "poly:2", "poly:3:2", "polyc:1", "polyc:2:2",
             "expressions:x[0];tanh(x[1]):2"]
C2 = {"poly:2", "poly:3:2", "polyc:2:2"}


def _make_run(directory):
    if subprocess.run(["make", "--version"], capture_output=True).returncode != 0:
        pytest.skip("make not available")
    return subprocess.run(["make", "-s", "CC=" + GCC, "run"], cwd=directory, capture_output=True, text=True,
                          timeout=120)


def test_every_registered_basis_is_covered():
    from symadapt.registry import BASES

    assert {s.partition(":")[0] for s in SPELLINGS} == set(BASES.names())


@pytest.mark.parametrize("spelling", SPELLINGS)
def test_controller_example_runs_for_every_basis(tmp_path, capsys, spelling):
    assert main(["codegen", "--out", str(tmp_path), "--what", "controller", "--basis", spelling]) == 0
    err = capsys.readouterr().err
    assert ("is not (C1)" in err) == (spelling in C2)
    proc = _make_run(tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "t = 200" in proc.stdout and "status" not in proc.stdout
    explained = "The stability result of the paper needs the sector bound (5), (C1)" in proc.stdout
    assert explained == (spelling in C2)
    assert ("is (C2)" in (tmp_path / "README.md").read_text()) == (spelling in C2)


def test_a_step_that_cannot_be_computed_is_decoded(tmp_path):
    """A (C2) basis growing like y^6 drives the example's stand-in plant out of range: the example
    names the status bits (not a bare number), says why, and still exits 0 (the outcome it explains)."""
    basis = sa.Basis.from_callable(lambda x: [x[0], x[0] ** 6], N=1, name="sixth")
    with pytest.warns(GrowthWarning):
        cg.generate(tmp_path, what=cg.What.CONTROLLER, basis=basis)
    proc = _make_run(tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "not computed: OVERFLOW (finite inputs, but a result or ||w_t||^2 (20) is not finite)" in proc.stdout
    assert "status 4" not in proc.stdout and "outside the paper's stability result" in proc.stdout


@pytest.mark.parametrize("argv", [["--basis", "paper"], ["--basis", "linear:2", "--what", "update"]])
def test_basis_with_the_update_law_is_an_error(tmp_path, capsys, argv):
    assert main(["codegen", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("symadapt codegen: --basis: expected no basis with --what update")
    assert len(err.strip().splitlines()) == 1 and not any(tmp_path.iterdir())
