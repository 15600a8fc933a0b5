"""Seeded fuzzing of campaign TOML and of command lines: a typed error or success, never a traceback,
a hang, or a file written outside the output folder."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symadapt.campaign import loads_config
from symadapt.cli import main
from symadapt.errors import SymadaptError

# CPU seconds (this process) one parse / one command line may take: a pathological input
# (exponential backtracking, a busy loop) exceeds them; a loaded machine does not
PARSE_CPU_S = 20
COMMAND_CPU_S = 60
FUZZ = settings(max_examples=30, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

VALUES = ["1", "2", "0", "-1", "4.0", '"4"', "1e308", "inf", "nan", "9" * 400, "[1, 2]", "{a = 1}", "true",
          '"../../escaped"', '""', "[]", "[[0, 1.0]]", "50", "0.2", '"paper"', "-0.5", "[-0.5]"]
SECTIONS = {
    "campaign": (False, ["name", "runs", "steps", "seed", "tail", "divergence_threshold", "chunk_size",
                         "trace_points", "bogus"]),
    "plants": (True, ["name", "basis", "theta", "b", "N"]),
    "scenarios": (True, ["name", "amplitude", "delta_max", "G", "omega", "prbs_bits", "setpoints", "initial"]),
    "laws": (True, ["kind", "label", "gamma", "forgetting"]),
}
# a valid campaign, the fuzzer's starting point (lines are then replaced, dropped or added)
VALID = {
    "campaign": {"name": '"f"', "runs": "2", "steps": "50"},
    "plants": {"theta": "[-0.5]", "b": "4.0"},
    "scenarios": {"name": '"s"'},
    "laws": {"kind": '"paper"'},
}


@st.composite
def toml_documents(draw):
    parts = []
    for section, (array, keys) in SECTIONS.items():
        if draw(st.integers(0, 9)) == 0:  # now and then a section is missing
            continue
        table = dict(VALID[section])
        if draw(st.integers(0, 3)) == 0:  # a quarter of the tables are changed
            for _ in range(draw(st.integers(0, 2))):
                table[draw(st.sampled_from(keys))] = draw(st.sampled_from(VALUES))
            if draw(st.booleans()) and table:
                table.pop(draw(st.sampled_from(sorted(table))))
        parts.append(f"[[{section}]]" if array else f"[{section}]")
        parts += [f"{k} = {val}" for k, val in table.items()]
    text = "\n".join(parts) + "\n"
    if draw(st.integers(0, 14)) == 0:
        text += draw(st.sampled_from(["[broken", "x = ", "\x00", "[[laws]]\nkind = 1\n"]))
    return text


@FUZZ
@given(text=toml_documents())
def test_fuzz_campaign_toml(text):
    t0 = time.process_time()
    try:
        loads_config(text)
    except SymadaptError:
        pass
    assert time.process_time() - t0 < PARSE_CPU_S


def _snapshot(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.fixture(scope="module")
def arena(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    work = root / "work"
    work.mkdir()
    (work / "afile").write_text("x")
    (work / "good.toml").write_text(
        "[campaign]\nname = \"../../escaped\"\nruns = 2\nsteps = 50\n[[plants]]\ntheta = [-0.5]\nb = 4.0\n"
        "[[scenarios]]\nname = \"s\"\n[[laws]]\nkind = \"paper\"\n")
    (work / "bad.toml").write_text("[campaign]\nruns = 4.0\n")
    (work / "data.csv").write_text("y,u,g\n0,0,1\n1,0.5,1\n")
    return root, work


OUTS = ["out", "out/sub", "afile", "/dev/null/x", ""]
TOKENS = {
    "paper": [["--steps", "0"], ["--steps", "-5"], ["--steps", "x"], ["--seed", "-1"], ["--seed", "1.5"],
              ["--variant", "bogus"], ["--json", "afile/x.json"], ["--json", "nodir/x.json"], ["--bogus"]],
    "codegen": [["--prefix", "main"], ["--prefix", "math"], ["--prefix", "x"], ["--prefix", "ok_pre"],
                ["--d", "0"], ["--d", "2"], ["--basis", "cubic"], ["--gain", "fixed:5"], ["--precision", "half"],
                ["--what", "controller"], ["--json", "nodir/x.json"], ["--force"]],
    "campaign": [["good.toml"], ["bad.toml"], ["missing.toml"], ["afile"], ["--workers", "0"],
                 ["--executor", "serial"], ["--executor", "nope"], ["--scheduler", "x", "--executor", "thread"],
                 ["--json", "nodir/x.json"], ["--resume"], ["--no-plots"]],
    "estimate": [["data.csv"], ["missing.csv"], ["good.toml"], ["--law", "nope"], ["--basis", "cubic"],
                 ["--initial", "1,a"], ["--g", "col"]],
}


@st.composite
def command_lines(draw):
    cmd = draw(st.sampled_from(sorted(TOKENS)))
    argv = [cmd]
    for tokens in draw(st.lists(st.sampled_from(TOKENS[cmd]), max_size=3)):
        argv += tokens
    out = draw(st.sampled_from(OUTS))
    if out:
        argv += ["--out", out]
    if cmd == "campaign":
        argv += ["--executor", "serial", "--no-plots", "--no-progress"]
        # the campaign's own valid run stays cheap (2 runs of 50 steps, compiled once per session)
    if cmd == "paper" and "--steps" not in argv:
        argv += ["--steps", "0"]  # a valid paper run draws figures (seconds): rare on purpose
    return argv, out


@FUZZ
@given(case=command_lines())
def test_fuzz_command_lines(arena, case, capsys):
    root, work = arena
    argv, out = case
    before_root, before = _snapshot(root.parent), _snapshot(work)
    cwd = os.getcwd()
    os.chdir(work)
    t0 = time.process_time()
    try:
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code
    finally:
        os.chdir(cwd)
    err = capsys.readouterr().err
    assert time.process_time() - t0 < COMMAND_CPU_S, argv
    assert code in (0, 2), (argv, code, err)
    assert "Traceback" not in err, (argv, err)
    # nothing written outside the work folder; inside it only below --out or the default build/
    outside = {p for p in _snapshot(root.parent) - before_root if p.split("/")[0] not in (root.name, "cache")}
    assert not outside, (argv, sorted(outside))
    allowed = tuple(x for x in (out, "build", "nodir") if x)
    new = _snapshot(work) - before
    assert all(p.split("/")[0] in {a.split("/")[0] for a in allowed} for p in new), (argv, sorted(new))
    assert not any("escaped" in p and not p.startswith(("build/campaign/escaped", "out")) for p in new), new
