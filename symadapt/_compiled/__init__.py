"""Compile the closed-loop step to a shared library and drive it over a batch (internal).

The CasADi code generator writes ``closed_loop_step``, ``closed_loop_init`` and
``closed_loop_block`` to C; the batch loop of ``driver.c`` is appended and the whole is
compiled once with the system C compiler. Libraries are cached in a per-user directory,
keyed by a hash of the generated source, the compiler, the flags, the CasADi version and
the platform, so later runs and other processes load them directly.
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
    else ~/.cache/symadapt.

    Returns
    -------
    pathlib.Path
        The directory (not created here; it is created when a library is built).
    """
    env = os.environ.get("SYMADAPT_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "symadapt"


def find_compiler() -> str | None:
    """The C compiler to use ($CC, else cc, gcc, clang), or None when there is none.

    When $CC is set (non-empty) only it is tried.

    Returns
    -------
    str or None
        The compiler's full path (``shutil.which``), or None.
    """
    candidates = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    return None


# Steps per call of the unrolled block function (controller.ClosedLoop.block_function).
BLOCK = 8


def generate_source(step: cs.Function, init: cs.Function, block: cs.Function) -> str:
    """The CasADi-generated C of the three Functions followed by the batch driver.

    Parameters
    ----------
    step, init, block : casadi.Function
        ``closed_loop_step``, ``closed_loop_init`` and ``closed_loop_block`` (with
        :data:`BLOCK` steps) of a :class:`~symadapt.controller.ClosedLoop`.

    Returns
    -------
    str
        The C source (``casadi_real`` = double, ``casadi_int`` = long long, ``SA_BLOCK``
        defined as :data:`BLOCK`).
    """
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
    """A loaded library exposing ``symadapt_batch`` for one closed loop.

    Parameters
    ----------
    path : pathlib.Path
        The shared library, loaded with ``ctypes.CDLL``.
    """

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
        """Run trajectories r0..r1-1 (releases the GIL for the duration of the call).

        Arrays must be C-contiguous float64 (``diverged`` int64); the outputs are written in
        place. A stride of 0 makes every run read the same row.

        Parameters
        ----------
        r0, r1 : int
            The first run and one past the last.
        T : int
            Steps per run.
        NE, NX : int
            Length of the law's state and of x.
        est0 : numpy.ndarray
            Initial states, row ``run * est0_stride``.
        est0_stride : int
            NE, or 0 for one shared initial state.
        x0 : numpy.ndarray
            Initial past outputs, row ``run * x0_stride``.
        x0_stride : int
            NX, or 0 for one shared x0.
        sig : dict of numpy.ndarray
            ``ystar``, ``v``, ``Delta``, ``g``, row ``run * sig_stride``.
        sig_stride : int
            T + 1, or 0 for one shared scenario.
        out : dict of numpy.ndarray
            The arrays of :func:`empty_outputs`.

        Raises
        ------
        MemoryError
            The driver could not allocate its work arrays.
        """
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

    Compiled with :data:`CFLAGS` into :func:`cache_dir` (written atomically); loaded
    libraries are also kept in memory per source and compiler.

    Parameters
    ----------
    step, init, block : casadi.Function
        As for :func:`generate_source`.

    Returns
    -------
    CompiledLoop
        The loaded library.

    Raises
    ------
    CompilerUnavailable
        No C compiler is found (:func:`find_compiler`), or compilation fails (the message
        ends with the compiler's error output).
    """
    compiler = find_compiler()
    if compiler is None:
        raise CompilerUnavailable("no C compiler found ($CC, cc, gcc, clang)")
    return _load(generate_source(step, init, block), compiler)


def empty_outputs(B: int, T: int, NE: int) -> dict[str, np.ndarray]:
    """Uninitialized output arrays of a batch of B runs of T steps.

    Parameters
    ----------
    B : int
        Number of runs.
    T : int
        Steps per run.
    NE : int
        Length of the law's state.

    Returns
    -------
    dict of str to numpy.ndarray
        ``y, u, gamma, ebar, f0, D0, active`` (B, T + 1), ``estimate`` (B, T + 1, NE),
        ``diverged`` (B,) int64.
    """
    shape = (B, T + 1)
    out = {k: np.empty(shape) for k in ("y", "u", "gamma", "ebar", "f0", "D0", "active")}
    out["estimate"] = np.empty((B, T + 1, NE))
    out["diverged"] = np.empty(B, dtype=np.int64)
    return out
