"""Campaigns under interruption: results written per task, --resume identical, SIGTERM, dead workers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from symadapt import campaign as C
from symadapt.campaign import loads_config, runner
from symadapt.campaign.checkpoint import Checkpoint, fingerprint
from symadapt.cli import main

SMALL = """
[campaign]
name = "resume"
runs = 8
steps = 60
seed = 3
chunk_size = 2
[[plants]]
name = "p"
theta = [-0.5]
b = 4.0
[[scenarios]]
name = "s"
G = [1.0, 3.0]
[[laws]]
kind = "paper"
"""


def _same(a, b):
    assert a.runs.keys() == b.runs.keys()
    for k in a.runs:
        np.testing.assert_array_equal(a.runs[k], b.runs[k], err_msg=k)
    for cell in range(len(a.cells)):
        for k in ("norm_median", "abs_e_median"):
            np.testing.assert_array_equal(a.traces[cell][k], b.traces[cell][k])


@pytest.fixture(scope="module")
def small():
    return loads_config(SMALL)


def test_resume_runs_only_the_missing_tasks_and_is_identical(small, tmp_path, monkeypatch):
    ref = C.run(small, checkpoint=tmp_path)
    files = sorted(tmp_path.glob("task_*.npz"))
    assert len(files) == len(runner.tasks(small)) == 8
    files[1].unlink()  # as if killed before these finished
    files[5].unlink()
    files[6].write_bytes(files[6].read_bytes()[:100])  # a damaged file is run again
    calls = []
    real = runner.run_task
    monkeypatch.setattr(runner, "run_task", lambda task: calls.append(task) or real(task))
    again = C.run(small, checkpoint=tmp_path, resume=True)
    assert len(calls) == 3
    _same(again, ref)
    calls.clear()
    C.run(small, checkpoint=tmp_path, resume=True)  # everything there: nothing runs
    assert calls == []


def test_resume_checks_each_task_files_identity(small, tmp_path, monkeypatch):
    """A task file copied over another task's name (same campaign, valid file) is not taken for it."""
    ref = C.run(small, checkpoint=tmp_path)
    todo = runner.tasks(small)
    files = sorted(tmp_path.glob("task_*.npz"))
    same_cell = next(j for j in range(1, len(todo)) if todo[j].cell == todo[0].cell)
    other_cell = next(j for j in range(len(todo)) if todo[j].cell != todo[0].cell)
    files[0].write_bytes(files[same_cell].read_bytes())  # the same cell, other runs
    files[same_cell].write_bytes(files[other_cell].read_bytes())  # another cell
    calls = []
    real = runner.run_task
    monkeypatch.setattr(runner, "run_task", lambda task: calls.append(task) or real(task))
    again = C.run(small, checkpoint=tmp_path, resume=True)
    assert sorted(t.r0 + 1000 * t.cell for t in calls) == sorted(
        todo[i].r0 + 1000 * todo[i].cell for i in (0, same_cell))  # exactly the two impostors ran again
    _same(again, ref)


def test_a_task_file_with_the_wrong_number_of_runs_is_run_again(small, tmp_path):
    C.run(small, checkpoint=tmp_path)
    store = Checkpoint(tmp_path, small, resume=True)
    t = runner.tasks(small)[3]
    saved = store.load(3, cell=t.cell, r0=t.r0, runs=t.r1 - t.r0)
    assert saved is not None
    store.save(3, {k: (v[:-1] if getattr(v, "ndim", 0) else v) for k, v in saved.items()})
    assert store.load(3, cell=t.cell, r0=t.r0, runs=t.r1 - t.r0) is None


def test_resume_ignores_another_campaigns_tasks(small, tmp_path, monkeypatch):
    C.run(small, checkpoint=tmp_path)
    other = C.with_settings(small, seed=4)
    assert fingerprint(other) != fingerprint(small)
    calls = []
    real = runner.run_task
    monkeypatch.setattr(runner, "run_task", lambda task: calls.append(task) or real(task))
    res = C.run(other, checkpoint=tmp_path, resume=True)
    assert len(calls) == 8
    _same(res, C.run(other))


def test_without_resume_old_tasks_are_removed(small, tmp_path):
    C.run(small, checkpoint=tmp_path)
    Checkpoint(tmp_path, small, resume=False)
    assert not list(tmp_path.glob("task_*.npz"))


# ---- the command line in a separate process ------------------------------------------------

LONG = """
[campaign]
name = "long"
runs = 200
steps = 200
seed = 1
chunk_size = 1
[[plants]]
name = "p"
theta = [-0.5]
b = 4.0
[[scenarios]]
name = "s"
[[laws]]
kind = "paper"
"""


def _workers(pid: int) -> list[int]:
    """The spawned pool workers among the children of ``pid`` (Linux /proc)."""
    out = []
    for child in Path(f"/proc/{pid}/task/{pid}/children").read_text().split():
        try:
            cmd = Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmd and b"resource_tracker" not in cmd:
            out.append(int(child))
    return out


def _gone(pids, seconds=10.0) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        alive = []
        for p in pids:
            try:
                os.kill(p, 0)
                if Path(f"/proc/{p}/stat").read_text().split()[2] != "Z":
                    alive.append(p)
            except (ProcessLookupError, FileNotFoundError):
                pass
        if not alive:
            return True
        time.sleep(0.1)
    return False


@pytest.fixture(scope="module")
def long_reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("long")
    (d / "c.toml").write_text(LONG)
    assert main(["campaign", str(d / "c.toml"), "--out", str(d / "ref"), "--executor", "serial", "--no-plots",
                 "--no-progress"]) == 0
    return d, (d / "ref" / "runs.csv").read_text()


def _start(d: Path, out: Path):
    return subprocess.Popen([sys.executable, "-m", "symadapt.cli", "campaign", str(d / "c.toml"), "--out", str(out),
                             "--executor", "process", "--workers", "2", "--no-plots", "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_tasks(proc, out: Path, n: int):
    end = time.monotonic() + 120
    while time.monotonic() < end and proc.poll() is None:
        if len(list((out / "tasks").glob("task_*.npz"))) >= n:
            return
        time.sleep(0.02)
    pytest.fail("the campaign finished (or hung) before it could be interrupted")


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_stops_promptly_then_resume_completes_identically(long_reference, tmp_path, capsys):
    d, ref = long_reference
    out = tmp_path / "o"
    proc = _start(d, out)
    _wait_for_tasks(proc, out, 5)
    workers = _workers(proc.pid)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)  # only a hang guard: the exit is bounded by the command itself
    assert proc.returncode == 130 and "Traceback" not in err and "--resume" in err, err
    assert workers and _gone(workers), "worker processes left behind"
    done = len(list((out / "tasks").glob("task_*.npz")))
    assert 0 < done < 200
    assert main(["campaign", str(d / "c.toml"), "--out", str(out), "--executor", "serial", "--no-plots",
                 "--no-progress", "--resume"]) == 0
    assert (out / "runs.csv").read_text() == ref


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_killed_worker_loses_nothing(long_reference, tmp_path):
    d, ref = long_reference
    out = tmp_path / "o"
    proc = _start(d, out)
    _wait_for_tasks(proc, out, 5)
    victims = _workers(proc.pid)
    assert victims
    os.kill(victims[0], signal.SIGKILL)  # as the kernel's OOM killer would
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0 and "Traceback" not in err, err
    assert (out / "runs.csv").read_text() == ref


def _dies_on_run_2(task):
    """Run by the pool's workers in place of run_task: the worker of run 2 dies (as if out of memory)."""
    if task.r0 == 2:
        os._exit(1)
    return runner.run_task(task)


@pytest.mark.slow
def test_a_task_that_kills_its_worker_fails_alone(small, tmp_path, monkeypatch):
    cfg = C.with_settings(small, runs=4, chunk_size=1)
    monkeypatch.setattr(runner, "run_task", _dies_on_run_2)
    with C.make_executor(C.ExecutorKind.PROCESS, workers=2) as ex, pytest.raises(
            runner.CampaignTaskError, match=r"2 of 8 campaign tasks failed .*tasks 2, 6") as info:
        C.run(cfg, executor=ex, checkpoint=tmp_path)
    assert info.value.failed == [2, 6]  # run 2 of each of the two cells
    assert len(list(tmp_path.glob("task_*.npz"))) == 6  # every other task completed and is saved
    monkeypatch.undo()
    _same(C.run(cfg, checkpoint=tmp_path, resume=True), C.run(cfg))
