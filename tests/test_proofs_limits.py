"""z3 limits are deterministic: a verdict does not depend on the machine's load, and an
inconclusive row says which limit stopped it and how to raise it."""

from __future__ import annotations

import multiprocessing as mp
import time

import pytest

import symadapt as sa
from proofs_checks import _limits, _prover, run_claim
from proofs_checks.evidence import Verdict
from symadapt.cli import main

CLAIMS = ("controller-11", "gain-nearest", "lyapunov-28", "gain-25")


def _hog(stop_at: float) -> None:
    while time.time() < stop_at:
        pass


def _verdicts():
    return [(c, d, run_claim(c, sa.AdaptiveLaw(d)).verdict) for c in CLAIMS for d in (1, 2)]


@pytest.mark.slow
def test_verdicts_are_the_same_with_every_core_busy():
    idle = _verdicts()
    hogs = [mp.get_context("spawn").Process(target=_hog, args=(time.time() + 600,), daemon=True)
            for _ in range(2 * (mp.cpu_count() or 2))]
    for h in hogs:
        h.start()
    try:
        loaded = _verdicts()
    finally:
        for h in hogs:
            h.terminate()
        for h in hogs:
            h.join()
    assert loaded == idle
    assert all(v is Verdict.PROVED for _, _, v in idle)


def test_a_small_rlimit_is_named_in_the_row():
    r = run_claim("controller-11", sa.AdaptiveLaw(2), timeout_ms=1)
    assert r.verdict is Verdict.INCONCLUSIVE
    assert f"rlimit {_limits.rlimit(1)} reached" in r.detail and "--rlimit" in r.detail
    assert _limits.take_stops() == []  # read and cleared by run_claim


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
