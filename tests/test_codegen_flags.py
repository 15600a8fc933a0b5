"""The generated builds keep the flags the numbers depend on (SEMANTIC_FLAGS) whatever flags the
user passes: `make lib CFLAGS=...` with flags that ask for fused multiply-adds and fast math, and
the CMake snippet with such CMAKE_C_FLAGS, give objects with no fused multiply-add whose numbers
are bit for bit those of the default build. A control build of the same source with the same
flags but without SEMANTIC_FLAGS has fused multiply-adds and other numbers, so the checks can
fail. x86-64 only (the hostile flags include -mfma).
"""

from __future__ import annotations

import os
import platform
import re
import shutil
import subprocess

import numpy as np
import pytest
from _codegen_support import GCC, UpdateLib, needs_gcc, random_inputs

from symadapt import codegen as cg

pytestmark = [pytest.mark.codegen, needs_gcc,
              pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"),
                                 reason="the hostile flags (-mfma) and the FMA mnemonics are x86-64's")]

#: flags a user may pass that change the numbers unless SEMANTIC_FLAGS come after them
HOSTILE = "-O3 -march=native -mfma -ffast-math -ffp-contract=fast -std=gnu11 -fPIC"
FMA = re.compile(r"\bv?fn?m(add|sub)[0-9]{3}[sp][sd]\b")
N = 100_000


def _fma_count(obj) -> int:
    text = subprocess.run(["objdump", "-d", str(obj)], capture_output=True, text=True, check=True).stdout
    return len(FMA.findall(text))


def _make(directory, *args):
    if shutil.which("make") is None:
        pytest.skip("make not available")
    proc = subprocess.run(["make", "-s", f"CC={GCC}", *args], cwd=directory, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]


def _same_bits(a, b) -> np.ndarray:
    return (a == b) | (np.isnan(a) & np.isnan(b))


def _differing(c, r) -> int:
    """How many samples differ in some output bit (NaN equal to NaN)."""
    bad = ~np.all(_same_bits(c["estimate_next"], r["estimate_next"]), axis=1)
    for k in ("gamma", "ebar", "f0", "D0", "norm2", "active"):
        bad |= ~_same_bits(c[k], r[k])
    return int(bad.sum()) + int(np.sum(c["status"] != r["status"]))


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    """The update law (d = 3, double) built three ways, with the inputs it is run on."""
    tmp = tmp_path_factory.mktemp("flags")
    code = cg.generate(tmp / "gen", prefix="sf", d=3)
    _make(code.out_dir, "lib", "CFLAGS=-O2 -fPIC")               # the checked build (with SEMANTICS)
    checked = tmp / "checked.o"
    shutil.copy(code.out_dir / "sf.o", checked)
    _make(code.out_dir, "-B", "lib", f"CFLAGS={HOSTILE}")         # the user's flags, SEMANTICS after them
    hostile = tmp / "hostile.o"
    shutil.copy(code.out_dir / "sf.o", hostile)
    control = tmp / "control.o"                                   # the same flags, no SEMANTICS
    subprocess.run([GCC, *HOSTILE.split(), "-c", str(code.source), "-o", str(control)], check=True)
    libs = {name: UpdateLib(code, tmp, objects=[obj], tag=name)
            for name, obj in (("checked", checked), ("hostile", hostile), ("control", control))}
    rng = np.random.default_rng(22)
    inputs = random_inputs(rng, N, 3)
    return dict(code=code, objects=dict(checked=checked, hostile=hostile, control=control),
                out={name: lib(*inputs) for name, lib in libs.items()})


def test_make_lib_with_hostile_cflags_has_no_fused_multiply_add(builds):
    assert _fma_count(builds["objects"]["control"]) > 0       # the flags do ask for FMA
    assert _fma_count(builds["objects"]["hostile"]) == 0
    assert _fma_count(builds["objects"]["checked"]) == 0


def test_make_lib_with_hostile_cflags_gives_the_checked_numbers_bit_for_bit(builds):
    out = builds["out"]
    assert _differing(out["control"], out["checked"]) > 0    # without SEMANTICS the numbers change
    assert _differing(out["hostile"], out["checked"]) == 0


def test_cmake_snippet_with_hostile_c_flags_has_no_fused_multiply_add(tmp_path):
    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.skip("cmake not found: the CMake snippet is not exercised")
    code = cg.generate(tmp_path / "gen", prefix="cf", d=3)
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(demo C)\n"
        f"include({code.cmake.as_posix()})\n")
    build = tmp_path / "build"
    env = {**os.environ, "CC": GCC}
    for cmd in ([cmake, "-S", str(proj), "-B", str(build), f"-DCMAKE_C_FLAGS={HOSTILE}",
                 "-DCMAKE_BUILD_TYPE=Release"], [cmake, "--build", str(build)]):
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    (archive,) = build.glob("libcf.a")
    assert _fma_count(archive) == 0
