"""z3 limits are deterministic: a verdict does not depend on the machine's load, and an
inconclusive row says which limit stopped it and how to raise it."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import symadapt as sa
from proofs_checks import _limits, _prover, run_claim
from proofs_checks.evidence import Verdict
from symadapt.cli import main

PROFILE = Path(__file__).resolve().parent / "_z3_profile.py"


def _hog(stop_at: float) -> None:
    while time.time() < stop_at:
        pass


def _fresh(bloat: int = 0) -> list:
    """tests/_z3_profile.py in a fresh interpreter (no cache, no z3 term built before): each
    row's verdict and the (result, resource units) of each of its z3 queries."""
    out = subprocess.run([sys.executable, str(PROFILE), str(bloat)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


@pytest.mark.slow
def test_every_query_spends_the_same_units_at_any_load():
    idle = _fresh()
    # four busy processes per core: enough for z3's own QF_NRA portfolio to turn the printed
    # law's controller-11 at d = 2 inconclusive (measured: 42 889 203 units against 36 318 322 idle)
    hogs = [mp.get_context("spawn").Process(target=_hog, args=(time.time() + 900,), daemon=True)
            for _ in range(4 * len(os.sched_getaffinity(0)))]
    for h in hogs:
        h.start()
    try:
        loaded = _fresh()
    finally:
        for h in hogs:
            h.terminate()
        for h in hogs:
            h.join()
    after_a_long_session = _fresh(bloat=180)  # about 700 MB held by z3
    assert [r[3] for r in idle] == ["proved"] * 3
    assert all(r[4] for r in idle) and sum(len(r[4]) for r in idle) > 20
    assert loaded == idle
    assert after_a_long_session == idle


def test_a_small_rlimit_is_named_in_the_row():
    r = run_claim("controller-11", sa.AdaptiveLaw(2), timeout_ms=1)
    assert r.verdict is Verdict.INCONCLUSIVE
    assert f"rlimit {_limits.rlimit(1)} reached" in r.detail and "--rlimit" in r.detail
    assert _limits.take_stops() == []  # read and cleared by run_claim


def test_a_stalled_strategy_is_stopped_by_its_cpu_time_and_named(monkeypatch):
    # a guard of about 0 s: every strategy that runs past the watcher's first look is "stalled"
    monkeypatch.setattr(_limits, "STALL_UNITS_PER_CPU_S", 10**15)
    monkeypatch.setattr(_limits, "STALL_MIN_CPU_S", 0.0)
    r = run_claim("controller-11", sa.AdaptiveLaw(2), timeout_ms=9000)
    assert r.verdict is Verdict.INCONCLUSIVE
    assert "stall guard" in r.detail and "s of CPU reached at" in r.detail, r.detail
    monkeypatch.undo()
    assert _limits.stall_guard_s(8000) == 8000 * _limits.RLIMIT_PER_MS / _limits.STALL_UNITS_PER_CPU_S == 80.0
    assert _limits.stall_guard_s(1) == _limits.STALL_MIN_CPU_S


def test_the_solver_gets_the_rlimit_and_the_wall_guard(monkeypatch):
    import z3

    monkeypatch.setenv("SYMADAPT_Z3_WALL_S", "12.5")
    s, tr = _prover._solver(100)
    s.add(*tr([z3.Real("x") > 0]))
    assert s.check() == z3.sat
    assert _limits.rlimit(100) == 100 * _limits.RLIMIT_PER_MS and _limits.wall_guard_s() == 12.5
    monkeypatch.setenv("SYMADAPT_Z3_WALL_S", "soon")
    assert _limits.wall_guard_s() == _limits.WALL_GUARD_S


@pytest.mark.parametrize("argv, match", [(["--rlimit", "0"], "--rlimit: expected a positive int"),
                                         (["--rlimit", "many"], "--rlimit: expected a positive int"),
                                         (["--timeout", "-1"], "--timeout: expected a positive float")])
def test_bad_limits_are_refused(argv, match, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["check", *argv, "--claim", "controller-11"])
    assert exc.value.code == 2 and match in capsys.readouterr().err


def test_the_command_line_rlimit_reaches_the_queries(capsys, tmp_path):
    rc = main(["check", "--claim", "controller-11", "--d", "2", "--variant", "corrected", "--rlimit", "5000",
                     "--jobs", "1", "--quiet", "--json", str(tmp_path / "r.json")])
    out = capsys.readouterr().out
    assert rc == 1 and "inconclusive" in out
    assert "rlimit 5000 reached" in (tmp_path / "r.json").read_text()
