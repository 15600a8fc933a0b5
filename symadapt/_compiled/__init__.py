"""Compile the closed-loop step to a shared library and drive it over a batch (internal).

The CasADi code generator writes ``closed_loop_step`` and ``closed_loop_init`` to C; the
batch loop of ``driver.c`` is appended and the whole is compiled once with the system C
compiler. Libraries are cached in a per-user directory, keyed by a hash of the generated
source, the compiler and the flags, so a second process or session loads them directly.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

import casadi as cs
import numpy as np

from ..errors import CompilerUnavailable

# -ffp-contract=off: no fused multiply-add, so the compiled step rounds exactly like
# CasADi's own evaluation of the same expression graph.
CFLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-fast-math")

_DRIVER = Path(__file__).with_name("driver.c")


def cache_dir() -> Path:
    """Where compiled libraries live: $SYMADAPT_CACHE_DIR, else $XDG_CACHE_HOME/symadapt,
    else ~/.cache/symadapt."""
    env = os.environ.get("SYMADAPT_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "symadapt"


def find_compiler() -> str | None:
    """The C compiler to use ($CC, else cc, gcc, clang), or None when there is none."""
    candidates = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    return None


# Steps per call of the unrolled block function (controller.ClosedLoop.block_function).
BLOCK = 8


def generate_source(step: cs.Function, init: cs.Function, block: cs.Function) -> str:
    """The CasADi-generated C of the three Functions followed by the batch driver."""
    with tempfile.TemporaryDirectory() as tmp:
        gen = cs.CodeGenerator("closed_loop.c", {"with_header": False, "casadi_real": "double",
                                                 "casadi_int": "long long"})
        gen.add(step)
        gen.add(init)
        gen.add(block)
        gen.generate(tmp + os.sep)
        generated = Path(tmp, "closed_loop.c").read_text()
    return (generated + f"\n/* ---- batch driver ---- */\n#define SA_BLOCK {BLOCK}\n"
            + _DRIVER.read_text())


class CompiledLoop:
    """A loaded library exposing ``symadapt_batch`` for one closed loop."""

    def __init__(self, path: Path):
        self.path = path
        self._lib = ctypes.CDLL(str(path))
        fn = self._lib.symadapt_batch
        i64, ptr = ctypes.c_longlong, ctypes.c_void_p
        fn.argtypes = [i64, i64, i64, i64, i64, ptr, i64, ptr, i64, ptr, ptr, ptr, ptr, i64,
                       ptr, ptr, ptr, ptr, ptr, ptr, ptr, ptr, ptr]
        fn.restype = ctypes.c_int
        self._fn = fn

    def run(self, r0, r1, T, NE, NX, est0, est0_stride, x0, x0_stride, sig, sig_stride, out):
        """Run trajectories r0..r1-1 (releases the GIL for the duration of the call)."""
        p = lambda a: a.ctypes.data  # noqa: E731
        status = self._fn(r0, r1, T, NE, NX, p(est0), est0_stride, p(x0), x0_stride,
                          p(sig["ystar"]), p(sig["v"]), p(sig["Delta"]), p(sig["g"]), sig_stride,
                          p(out["estimate"]), p(out["y"]), p(out["u"]), p(out["gamma"]),
                          p(out["ebar"]), p(out["f0"]), p(out["D0"]), p(out["active"]),
                          p(out["diverged"]))
        if status != 0:
            raise MemoryError("symadapt_batch could not allocate its work arrays")


@lru_cache(maxsize=32)
def _load(source: str, compiler: str) -> CompiledLoop:
    key = hashlib.sha256("\0".join([source, compiler, " ".join(CFLAGS), cs.__version__,
                                    sys.platform]).encode()).hexdigest()[:24]
    directory = cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    lib = directory / f"closed_loop_{key}.so"
    if not lib.exists():
        fd, tmp_c = tempfile.mkstemp(suffix=".c", dir=directory)
        with os.fdopen(fd, "w") as fh:
            fh.write(source)
        tmp_so = tmp_c[:-2] + ".so"
        try:
            proc = subprocess.run([compiler, *CFLAGS, tmp_c, "-o", tmp_so, "-lm"],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                raise CompilerUnavailable(
                    f"compiling the closed-loop step with {compiler} failed:\n{proc.stderr[-2000:]}")
            os.replace(tmp_so, lib)  # atomic: concurrent builders never see a partial file
        finally:
            for leftover in (tmp_c, tmp_so):
                if os.path.exists(leftover):
                    os.unlink(leftover)
    return CompiledLoop(lib)


def compiled_loop(step: cs.Function, init: cs.Function, block: cs.Function) -> CompiledLoop:
    """Build (or fetch from the cache) the library for these Functions.

    Raises CompilerUnavailable when no C compiler is found or compilation fails.
    """
    compiler = find_compiler()
    if compiler is None:
        raise CompilerUnavailable("no C compiler found ($CC, cc, gcc, clang)")
    return _load(generate_source(step, init, block), compiler)


def empty_outputs(B: int, T: int, NE: int) -> dict[str, np.ndarray]:
    shape = (B, T + 1)
    out = {k: np.empty(shape) for k in ("y", "u", "gamma", "ebar", "f0", "D0", "active")}
    out["estimate"] = np.empty((B, T + 1, NE))
    out["diverged"] = np.empty(B, dtype=np.int64)
    return out
