"""The compiled path under faults: a bad cache directory, a damaged cache, odd or broken compilers.

Every fault gives a typed error (:class:`symadapt.CompilerError`), a fallback with a
warning, or a rebuild; never an untyped OSError, a crash, a hang or a poisoned cache.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import time

import numpy as np
import pytest

import symadapt as sa
from symadapt import _ccontroller, _compiled
from symadapt import simulation as SIM
from symadapt._compiled import cache
from symadapt.controller import closed_loop

HAVE_CC = _compiled.find_compiler() is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler")


@pytest.fixture(autouse=True)
def _fresh(monkeypatch):
    """No directory decision, toolchain or library remembered from other tests."""
    monkeypatch.setattr(cache, "_CHECKED", {})
    monkeypatch.setattr(cache, "_PRIVATE", [])
    monkeypatch.setattr(SIM, "_COMPILED_CACHE", {})
    monkeypatch.setattr(_ccontroller, "_LOADED", {})
    _compiled._load.cache_clear()
    _compiled.build.toolchain.cache_clear()
    yield
    _compiled._load.cache_clear()
    _compiled.build.toolchain.cache_clear()


def _script(tmp_path, name, body):
    path = tmp_path / name
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return path


def _batch(backend=sa.Backend.COMPILED):
    ex = sa.paper_example(seed=0, steps=30)
    return sa.simulate_batch(ex.plant, ex.law, [ex.scenario], ex.initial, backend=backend)


def _controller():
    ex = sa.paper_example(seed=0, steps=5)
    return sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial, backend=sa.ControllerBackend.C)


# ---- the cache directory -------------------------------------------------------------------

def test_cache_dir_created_private(tmp_path, monkeypatch):
    target = tmp_path / "a" / "cache"
    assert cache.usable(target) == target
    assert stat.S_IMODE(target.stat().st_mode) == 0o700


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o702])
def test_group_or_world_writable_cache_refused(tmp_path, mode):
    target = tmp_path / "shared"
    target.mkdir()
    target.chmod(mode)
    with pytest.warns(sa.CacheWarning, match="writable by the group or others"):
        chosen = cache.usable(target)
    assert chosen != target and stat.S_IMODE(chosen.stat().st_mode) == 0o700


def test_cache_owned_by_another_user_refused(tmp_path, monkeypatch):
    target = tmp_path / "theirs"
    target.mkdir(mode=0o700)
    monkeypatch.setattr(os, "getuid", lambda: target.stat().st_uid + 1)
    with pytest.warns(sa.CacheWarning, match="owned by another user"):
        assert cache.usable(target) != target


@pytest.mark.parametrize("env", [{"SYMADAPT_CACHE_DIR": "/dev/null/x"},
                                 {"SYMADAPT_CACHE_DIR": "", "XDG_CACHE_HOME": "", "HOME": "/dev/null"}])
def test_unusable_cache_dir_falls_back(monkeypatch, env):
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    with pytest.warns(sa.CacheWarning, match="cannot be created"):
        chosen = _compiled.usable_cache_dir()
    assert chosen.is_dir() and os.access(chosen, os.W_OK)


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_cache_dir_falls_back(tmp_path):
    target = tmp_path / "ro"
    target.mkdir(mode=0o700)
    target.chmod(0o500)
    with pytest.warns(sa.CacheWarning, match="not writable"):
        assert cache.usable(target) != target


@needs_cc
def test_unusable_cache_dir_still_runs_compiled(monkeypatch):
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", "/dev/null/x")
    with pytest.warns(sa.CacheWarning):
        ctrl = _controller()
    assert np.isfinite(ctrl.step(0.1, 0.2, 0.0))


# ---- signatures of cached files ------------------------------------------------------------

def test_signature_detects_every_damage(tmp_path):
    built = tmp_path / "new.bin"
    built.write_bytes(b"\x7fELF" + bytes(range(256)) * 8)
    lib = tmp_path / "lib.so"
    cache.install(built, lib, "k1")
    assert cache.verified(lib, "k1")
    assert not cache.verified(lib, "k2")  # another key's library under this name
    good = lib.read_bytes()
    for damaged in (b"", good[:100], good[:-1] + b"\0", os.urandom(len(good))):
        lib.write_bytes(damaged)
        assert not cache.verified(lib, "k1")
    lib.write_bytes(good)
    lib.with_name("lib.so.sig").write_text("{not json")
    assert not cache.verified(lib, "k1")
    cache.discard(lib)
    assert not lib.exists() and not cache.verified(lib, "k1")


def _damage(lib, data):
    """Replace ``lib`` on disk by ``data`` (a new file: the mapped one of this process is left alone,
    as when another process or the disk damages the cache)."""
    tmp = lib.with_name("damaged.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, lib)


@needs_cc
@pytest.mark.parametrize("damage", ["empty", "truncated", "random", "swapped", "unsigned"])
def test_damaged_controller_library_rebuilt(tmp_path, monkeypatch, damage):
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path))
    u_ref = _controller().step(0.1, 0.2, 0.0)
    (lib,) = tmp_path.glob("controller_*.so")
    data = lib.read_bytes()
    if damage == "empty":
        _damage(lib, b"")
    elif damage == "truncated":
        _damage(lib, data[: len(data) // 3])
    elif damage == "random":
        _damage(lib, os.urandom(len(data)))
    elif damage == "swapped":  # another key's library, with its own valid signature, under this name
        other = tmp_path / "other.so"
        other.write_bytes(data + b"\0")
        cache.install(other, lib, "another-key")
    else:
        lib.with_name(lib.name + ".sig").unlink()
    monkeypatch.setattr(_ccontroller, "_LOADED", {})
    assert _controller().step(0.1, 0.2, 0.0) == u_ref
    assert cache.verified(lib, lib.stem.split("_", 1)[1])


@needs_cc
@pytest.mark.slow
def test_damaged_lane_library_rebuilt(tmp_path):
    """A truncated lane library in the cache: a new process rebuilds it (no SIGBUS, same numbers)."""
    ref = _batch()  # built in (or taken from) the session's cache, shared with other tests
    for f in _compiled.cache_dir().iterdir():
        if f.is_file():
            shutil.copy2(f, tmp_path / f.name)
    ex = sa.paper_example(seed=0, steps=30)
    lib = tmp_path / SIM.compiled(closed_loop(ex.plant, ex.law)).path.name
    _damage(lib, lib.read_bytes()[:4096])
    code = ("import numpy as np, symadapt as sa\n"
            "ex = sa.paper_example(seed=0, steps=30)\n"
            "b = sa.simulate_batch(ex.plant, ex.law, [ex.scenario], ex.initial, backend=sa.Backend.COMPILED)\n"
            "np.save('y.npy', b.y)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "SYMADAPT_CACHE_DIR": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr
    np.testing.assert_array_equal(np.load(tmp_path / "y.npy"), ref.y)
    assert cache.verified(lib, lib.stem.split("_", 2)[2])


# ---- compilers -----------------------------------------------------------------------------

@needs_cc
def test_cc_with_arguments_is_split_like_make(tmp_path, monkeypatch):
    gcc = _compiled.find_compiler()
    wrap = _script(tmp_path, "wrap", 'exec "$@"\n')  # a ccache-like launcher
    monkeypatch.setenv("CC", f"{wrap} {gcc} -O2")
    found = _compiled.find_compiler()
    assert _compiled.build.Toolchain(found, "", (), "portable").argv == [str(wrap), gcc, "-O2"]
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path / "c"))
    assert np.isfinite(_controller().step(0.1, 0.2, 0.0))


def test_cc_naming_nothing_is_no_compiler(monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz -O2")
    assert _compiled.find_compiler() is None
    with pytest.warns(sa.CompilerWarning, match="no C compiler"):
        assert _batch(sa.Backend.AUTO).backend is sa.Backend.CASADI


def test_compiler_that_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setenv("CC", "/bin/true")
    with pytest.raises(sa.CompilerError, match="exited 0 but wrote no output file"):
        _batch()
    with pytest.warns(sa.CompilerWarning, match="exited 0 but wrote no output"):
        assert _batch(sa.Backend.AUTO).backend is sa.Backend.CASADI
    with pytest.raises(sa.CompilerError):
        _controller()
    assert not list((tmp_path / "c").glob("*.so"))


def test_compiler_that_writes_garbage(tmp_path, monkeypatch):
    fake = _script(tmp_path, "fakecc", """
out=""
while [ $# -gt 0 ]; do
  case "$1" in --version) echo "fakecc 1.0"; exit 0;; -o) out="$2"; shift;; esac
  shift
done
[ -n "$out" ] && head -c 5000 /dev/urandom > "$out"
echo "fakecc: I did my best" >&2
exit 0
""")
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setenv("CC", str(fake))
    with pytest.raises(sa.CompilerError, match="does not load"):
        _batch()
    assert not list((tmp_path / "c").glob("closed_loop_*.so"))  # the cache is not poisoned
    with pytest.raises(sa.CompilerError, match="does not load"):
        _controller()
    assert not list((tmp_path / "c").glob("controller_*.so"))


def test_failing_compiler_error_has_its_stderr(tmp_path, monkeypatch):
    fake = _script(tmp_path, "badcc", 'echo "badcc: fatal: out of cheese" >&2\nexit 3\n')
    monkeypatch.setenv("CC", str(fake))
    with pytest.raises(sa.CompilerError, match="out of cheese") as info:
        _batch()
    assert "out of cheese" in info.value.stderr


def test_hanging_compiler_times_out_and_is_killed(tmp_path, monkeypatch):
    pidfile = tmp_path / "pid"
    # the compiler's run never ends by itself: the call returns only because the compiler was killed
    fake = _script(tmp_path, "slowcc", f"sleep 3600 &\necho $! > {pidfile}\nwait\n")
    monkeypatch.setenv("CC", str(fake))
    monkeypatch.setenv("SYMADAPT_CC_TIMEOUT", "0.5")
    with pytest.raises(sa.CompilerError, match=r"timed out after 0.5 s"):
        _batch()
    pid = int(pidfile.read_text())
    for _ in range(50):  # the compiler's children are killed with it
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail("the compiler's child process is still alive")


@pytest.mark.parametrize("value", ["0", "-3", "soon", "inf"])
def test_bad_compile_timeout(monkeypatch, value):
    monkeypatch.setenv("SYMADAPT_CC_TIMEOUT", value)
    with pytest.raises(sa.CompilerUnavailable, match="SYMADAPT_CC_TIMEOUT: expected a positive number"):
        _compiled.cc.timeout()
