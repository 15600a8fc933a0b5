"""Interrupts as a terminal sends them: the command ends with status 130, nothing is left running or behind.

Ctrl-C at a terminal sends SIGINT to the whole foreground process group (the main process
and its pool workers); these tests do the same (``os.killpg``) to a command started in a
group of its own. The timeouts below only guard against a hang (the bug these tests pin
down); they are not performance limits.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from symadapt import _compiled

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc, signals process groups")]

ROOT = Path(__file__).resolve().parent.parent
HANG_GUARD = 300.0  # seconds: far beyond any normal stop, only so that a hang fails instead of blocking the suite

CAMPAIGN = """
[campaign]
name = "interrupted"
runs = 400
steps = 400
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


def _env(**extra) -> dict:
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + path if path else ""), **extra}


def _group(pgid: int) -> list[int]:
    """The live (not zombie) processes of the process group ``pgid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(entry.name))
    return out


def _until(predicate, what: str):
    end = time.monotonic() + HANG_GUARD
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.05)
    pytest.fail(f"{what} (still not after {HANG_GUARD:g} s)")


def _campaign(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    (tmp_path / "c.toml").write_text(CAMPAIGN)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "symadapt.cli", "campaign", str(tmp_path / "c.toml"), "--out",
                             str(out), "--executor", "process", "--workers", "2", "--no-plots", "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=_env())
    _until(lambda: proc.poll() is not None or len(list((out / "tasks").glob("task_*.npz"))) >= 3,
           "the campaign wrote no task file")
    assert proc.poll() is None, "the campaign ended before it could be interrupted"
    return proc, out


def _finish(proc: subprocess.Popen) -> str:
    try:
        _, err = proc.communicate(timeout=HANG_GUARD)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail("the interrupted command hangs")
    return err


@pytest.mark.parametrize("signals", [1, 2, 3])
def test_ctrl_c_to_the_process_group_of_a_campaign_ends_it_with_130(tmp_path, signals):
    proc, out = _campaign(tmp_path)
    for i in range(signals):  # as many Ctrl-C as an impatient user, 0.2 s apart
        if i:
            time.sleep(0.2)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
    err = _finish(proc)
    assert proc.returncode == 130, (proc.returncode, err)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines() == [f"symadapt campaign: interrupted; the finished tasks are in {out / 'tasks'}: "
                                        "rerun with --resume to complete the campaign"], err
    _until(lambda: not _group(proc.pid), "processes of the campaign's group are left running")
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging folder left


def test_kill_9_of_the_main_process_takes_the_workers_with_it(tmp_path):
    proc, out = _campaign(tmp_path)
    assert len(_group(proc.pid)) >= 3  # the main process, its two workers (and the resource tracker)
    proc.kill()
    proc.communicate()
    _until(lambda: not _group(proc.pid), "workers outlive the main process killed with SIGKILL")


@pytest.mark.skipif(_compiled.find_compiler() is None, reason="no C compiler")
@pytest.mark.parametrize("how", ["sigint", "sigterm-to-a-worker", "kill-9-then-the-next-process"])
def test_an_interrupted_compilation_leaves_no_temporary_and_no_compiler(tmp_path, how):
    real = shutil.which(_compiled.find_compiler().split()[0])
    pidfile = tmp_path / "cc.pid"
    fake = tmp_path / "slowcc"
    fake.write_text(f"""#!/bin/sh
for a in "$@"; do
  case "$a" in *.c) sleep 600 & echo $! > {pidfile}; wait; exit 1;; esac
done
exec {real} "$@"
""")  # probes like the real compiler, compiles forever (as cc1 on a large unit)
    fake.chmod(0o755)
    cache_dir = tmp_path / "cache"
    env = _env(CC=str(fake), SYMADAPT_CACHE_DIR=str(cache_dir))
    # SIGINT as a terminal gives a command (a parent started in the background may pass it on ignored)
    code = ("import signal\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
            "import symadapt as sa, symadapt._lifetime as lt\n"
            + ("lt.worker_init()\n" if how == "sigterm-to-a-worker" else "")  # as a pool's worker
            + "ex = sa.paper_example(seed=0, steps=30)\n"
            "sa.simulate_batch(ex.plant, ex.law, [ex.scenario], ex.initial, backend=sa.Backend.COMPILED)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env=env)
    _until(lambda: pidfile.exists() and pidfile.read_text().strip() or proc.poll() is not None,
           "the compiler was not started")
    assert proc.poll() is None, proc.communicate()
    compiler_child = int(pidfile.read_text())
    assert [p for p in cache_dir.iterdir() if p.name.startswith(".tmp-")]  # a compilation's scratch exists
    # the compiler runs in a session of its own: only Python gets the signal
    os.killpg(proc.pid, {"sigint": signal.SIGINT, "sigterm-to-a-worker": signal.SIGTERM}.get(how, signal.SIGKILL))
    _finish(proc)
    assert proc.returncode != 0
    if how.startswith("kill-9"):  # nothing runs in the killed process: the next one that uses the cache sweeps
        os.kill(compiler_child, signal.SIGKILL)
        subprocess.run([sys.executable, "-c", "from symadapt._compiled import usable_cache_dir; usable_cache_dir()"],
                       env=env, check=True, timeout=HANG_GUARD)
    leftovers = [p.name for p in cache_dir.iterdir() if p.name.startswith((".tmp", "tmp"))]
    assert leftovers == []
    _until(lambda: not Path(f"/proc/{compiler_child}").exists()
           or Path(f"/proc/{compiler_child}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z",
           "the compiler's child outlives the interrupted process")
