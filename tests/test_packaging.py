"""Packaging and citing: the version, the licence, the citation, help and defaults of every
command-line option, and the benchmark runner's own command line."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

import pytest

import symadapt as sa
from symadapt.cli import build_parser, main

ROOT = Path(__file__).resolve().parent.parent


def _pyproject() -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_version_everywhere(capsys):
    version = _pyproject()["project"]["version"]
    assert sa.__version__ == version
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"symadapt {version}"
    proc = subprocess.run([sys.executable, "-m", "symadapt.cli", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == f"symadapt {version}"


def test_license_matches_pyproject():
    assert _pyproject()["project"]["license"] == "BSD-3-Clause"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License")
    assert re.search(r"Copyright \(c\) \d{4}, the symadapt developers", text)
    assert "Neither the name of the copyright holder nor the names of its" in text


def test_citation_cites_the_paper_by_its_title():
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["version"] == _pyproject()["project"]["version"]
    assert cff["license"] == "BSD-3-Clause" and cff["authors"] == [{"name": "the symadapt developers"}]
    (paper,) = cff["references"]
    title = "Singularity-free stable adaptive control of a class of nonlinear discrete-time systems"
    assert paper["type"] == "article" and paper["title"] == title
    assert paper["authors"] == [{"name": "anonymous"}]  # the reference text names none: none invented
    assert "doi" not in paper and "doi" not in cff


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


@pytest.mark.parametrize("command", list(_subparsers()))
def test_every_option_has_help_and_says_its_default(command):
    for action in _subparsers()[command]._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, f"{command} {action.option_strings or action.dest}: no help"
        if action.option_strings:
            assert "default" in action.help or action.required, \
                f"{command} {action.option_strings}: help does not say the default: {action.help!r}"


def test_benchmarks_help_and_unknown_names():
    run = lambda *a: subprocess.run([sys.executable, "-m", "benchmarks", *a], capture_output=True, text=True,  # noqa: E731
                                    cwd=ROOT, timeout=120)
    ok = run("--help")
    assert ok.returncode == 0
    for name in ("batch", "campaign", "codegen", "controller", "proofs", "scenarios"):
        assert re.search(rf"^  {name}\s+\S", ok.stdout, re.M), ok.stdout
    bad = run("nonsense")
    assert bad.returncode == 2 and bad.stdout == ""
    assert len(bad.stderr.strip().splitlines()) == 1 and "unknown benchmark 'nonsense'" in bad.stderr
    assert "controller" in bad.stderr


def test_benchmark_options_reach_the_benchmark(monkeypatch, capsys):
    import benchmarks.__main__ as runner
    from benchmarks import bench_batch, bench_controller

    seen = []
    monkeypatch.setattr(bench_controller, "main", lambda argv: seen.append(("controller", argv)) or 0)
    monkeypatch.setattr(bench_batch, "main", lambda argv: seen.append(("batch", argv)) or 0)
    assert runner.main(["batch", "--runs", "64", "--repeat=2", "--no-check", "bench_controller", "--calls", "5"]) == 0
    assert seen == [("batch", ["--runs", "64", "--repeat=2", "--no-check"]), ("controller", ["--calls", "5"])]
    assert runner.main(["--runs", "64", "batch"]) == 2
    assert "option '--runs' before any benchmark name" in capsys.readouterr().err
    assert runner.main(["batch", "--runs", "64", "65"]) == 2
    assert "unknown benchmark '65'" in capsys.readouterr().err


def test_a_benchmark_refuses_its_unknown_option(capsys):
    import benchmarks.__main__ as runner

    assert runner.main(["controller", "--no-such-option"]) == 2
    assert "unrecognized arguments: --no-such-option" in capsys.readouterr().err


def test_controller_benchmark_runs_quickly(tmp_path, monkeypatch):
    from benchmarks import bench_controller

    monkeypatch.setattr(bench_controller, "OUT", tmp_path)
    assert bench_controller.main(["--calls", "200", "--repeat", "1"]) == 0
    assert (tmp_path / "controller.json").exists()
