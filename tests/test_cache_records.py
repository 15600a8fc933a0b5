"""Cache files that change a result are signed and checked; a tampered or malformed one is never trusted.

The probed toolchain (``toolchain_*.json``) and the growth decision of a basis
(``growth_*.json``) are signed like the libraries (:func:`symadapt._compiled.cache.write_signed`);
an edited, unsigned or malformed record is ignored and derived again, and a directory where
a cached file belongs is replaced. Leftovers of killed processes are swept.
"""

from __future__ import annotations

import json
import os
import time

import pytest

import symadapt as sa
from symadapt import _ccontroller, _compiled, growth
from symadapt import simulation as SIM
from symadapt._compiled import build, cache

HAVE_CC = _compiled.find_compiler() is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler")


@pytest.fixture(autouse=True)
def _fresh(monkeypatch, tmp_path):
    """A cache directory of this test only, and nothing remembered from other tests."""
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(cache, "_CHECKED", {})
    monkeypatch.setattr(cache, "_PRIVATE", [])
    monkeypatch.setattr(SIM, "_COMPILED_CACHE", {})
    monkeypatch.setattr(_ccontroller, "_LOADED", {})
    monkeypatch.setattr(growth, "_BY_KEY", {})
    monkeypatch.setattr(growth, "_BY_OBJECT", growth.weakref.WeakKeyDictionary())
    _compiled._load.cache_clear()
    build.toolchain.cache_clear()
    yield
    _compiled._load.cache_clear()
    build.toolchain.cache_clear()


def _sign(path, data: bytes) -> None:
    """Write ``data`` at ``path`` with a valid signature for the record's own key (a forged record)."""
    cache.write_signed(path, data, path.stem.split("_", 1)[1])


# ---- the toolchain record ------------------------------------------------------------------

FAST_MATH = {"vector_flags": ["-ffast-math"]}
BAD_RECORDS = [b"[]", b"null", b"{not json", b"", b'{"vector_flags": 5}', b'{"compiler": 7}', b"\xff\xfe"]


def _probed():
    compiler = _compiled.find_compiler()
    tc = _compiled.toolchain()
    (record,) = _compiled.usable_cache_dir().glob("toolchain_*.json")
    return compiler, tc, record


@needs_cc
@pytest.mark.parametrize("signed", [False, True], ids=["edited", "forged-and-signed"])
@pytest.mark.parametrize("content", [*BAD_RECORDS, "fast-math"])
def test_a_tampered_or_malformed_toolchain_record_is_probed_again(content, signed):
    compiler, tc, record = _probed()
    good = json.loads(record.read_bytes())
    data = json.dumps({**good, **FAST_MATH}).encode() if content == "fast-math" else content
    if signed:
        _sign(record, data)
    else:
        record.write_bytes(data)
    build.toolchain.cache_clear()
    again = _compiled.toolchain()  # no TypeError, no AttributeError: the compiler is probed again
    assert again == tc and "-ffast-math" not in again.flags
    assert json.loads(record.read_bytes()) == good  # and the record written again, signed
    assert cache.read_signed(record, record.stem.split("_", 1)[1]) is not None


@needs_cc
def test_a_record_for_another_compiler_is_not_used(tmp_path):
    compiler, tc, record = _probed()
    _sign(record, json.dumps({**json.loads(record.read_bytes()), "compiler": "/usr/bin/other-cc"}).encode())
    build.toolchain.cache_clear()
    assert _compiled.toolchain() == tc


@needs_cc
def test_remembered_accepts_only_what_the_probe_can_choose():
    compiler = _compiled.find_compiler()
    ok = {"compiler": compiler, "identity": "gcc 1", "vector_flags": ["-mavx2"], "isa": "avx2", "family": "gcc"}
    assert build._remembered(json.dumps(ok).encode(), compiler).vector_flags == ("-mavx2",)
    for bad in ({"vector_flags": ["-mavx2", "-ffast-math"]}, {"vector_flags": "-mavx2"}, {"isa": "avx1024"},
                {"family": ["gcc"]}, {"identity": None}, {"compiler": compiler + " "}):
        assert build._remembered(json.dumps({**ok, **bad}).encode(), compiler) is None, bad
    assert build._remembered(None, compiler) is None


# ---- the growth record ---------------------------------------------------------------------

@pytest.mark.parametrize("signed", [False, True], ids=["edited", "forged-and-signed"])
@pytest.mark.parametrize("change", [{"samples": float("inf")}, {"samples": -1}, {"samples": True},
                                    {"beta": float("nan")}, {"beta": "1"}, {"condition": "C2"},
                                    {"finite": 1}, None])
def test_a_tampered_growth_record_is_sampled_again(change, signed):
    basis = sa.Basis.paper()
    ref = growth.growth(basis)
    (record,) = _compiled.usable_cache_dir().glob("growth_*.json")
    good = json.loads(record.read_bytes())
    data = b"[1, 2]" if change is None else json.dumps({**good, **change}).encode()  # "Infinity" in JSON
    if signed:
        _sign(record, data)
    else:
        record.write_bytes(data)
    growth._BY_KEY.clear()
    again = growth.growth(sa.Basis.paper())  # no OverflowError, no TypeError
    assert again == ref
    assert json.loads(record.read_bytes()) == good


def test_a_signed_growth_record_is_used(monkeypatch):
    ref = growth.growth(sa.Basis.paper())
    growth._BY_KEY.clear()
    calls = []
    real = growth.measure_growth
    monkeypatch.setattr(growth, "measure_growth", lambda b: calls.append(b) or real(b))
    assert growth.growth(sa.Basis.paper()) == ref
    assert calls == []  # read back from its record, not sampled again
    (record,) = _compiled.usable_cache_dir().glob("growth_*.json")
    record.write_bytes(record.read_bytes().replace(b'"samples": ', b'"samples":  '))  # same JSON, not signed
    growth._BY_KEY.clear()
    assert growth.growth(sa.Basis.paper()) == ref
    assert len(calls) == 1


# ---- a directory where a file belongs, leftovers ----------------------------------------------

@needs_cc
@pytest.mark.parametrize("where", ["library", "signature"])
def test_a_directory_where_the_controller_library_belongs_is_replaced(where):
    ex = sa.paper_example(seed=0, steps=5)

    def controller():
        return sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial, backend=sa.ControllerBackend.C)

    u_ref = controller().step(0.1, 0.2, 0.0)
    (lib,) = _compiled.usable_cache_dir().glob("controller_*.so")
    target = lib if where == "library" else lib.with_name(lib.name + ".sig")
    target.unlink()
    target.mkdir()
    (target / "inside").write_text("x")
    _ccontroller._LOADED.clear()
    assert controller().step(0.1, 0.2, 0.0) == u_ref  # no IsADirectoryError: rebuilt
    assert lib.is_file() and cache.verified(lib, lib.stem.split("_", 1)[1])


def test_a_directory_is_not_a_verified_file(tmp_path):
    (tmp_path / "x.so").mkdir()
    (tmp_path / "x.so.sig").write_text(json.dumps({"key": "k", "size": 4096, "sha256": "0" * 64}))
    assert not cache.verified(tmp_path / "x.so", "k")
    assert cache.read_signed(tmp_path / "x.so", "k") is None


def test_sweep_removes_what_dead_processes_left(tmp_path):
    d = tmp_path / "c"
    d.mkdir()
    dead = _dead_pid()
    (d / f".tmp-{dead}-abc").mkdir()
    (d / f".tmp-{dead}-abc" / "unit.c").write_text("int x;")
    (d / f".tmp-{dead}-lib.so.xyz").write_bytes(b"half")
    (d / f".tmp-{os.getpid()}-mine").mkdir()  # this process's: still in use
    (d / "tmpold.c").write_text("old")
    old = time.time() - 2 * cache._LEGACY_AGE
    os.utime(d / "tmpold.c", (old, old))
    (d / "tmpnew.o.tmp").write_text("recent")  # an earlier version's, maybe still being written
    (d / "controller_x.so").write_bytes(b"kept")
    removed = cache.sweep(d)
    assert sorted(removed) == sorted([f".tmp-{dead}-abc", f".tmp-{dead}-lib.so.xyz", "tmpold.c"])
    assert sorted(p.name for p in d.iterdir()) == sorted([f".tmp-{os.getpid()}-mine", "tmpnew.o.tmp",
                                                           "controller_x.so"])


def _dead_pid() -> int:
    """The id of a process that has ended (a child, reaped)."""
    pid = os.fork()
    if pid == 0:
        os._exit(0)
    os.waitpid(pid, 0)
    return pid
