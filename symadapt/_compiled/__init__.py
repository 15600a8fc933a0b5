"""Compile the closed-loop step to a lane-parallel shared library and cache it (internal).

CasADi generates the C of ``closed_loop_step`` and ``closed_loop_init``; :mod:`.lanes`
rewrites the step's statements to run over SIMD lanes (several runs per instruction),
:mod:`.build` chooses the compiler flags for this CPU and assembles the source with the
driver (``driver.c``, parameters named in :mod:`.layout`), and :mod:`.native` calls it.
Libraries are cached in a per-user directory under a key computed without generating C
(:func:`.build.library_key`), so a warm first call in a new process only loads the file.
:mod:`.signals` describes the signal arrays the driver reads, :mod:`.jobs` fills the
parameters of a call, and :mod:`.reference` defines the streamed metrics in numpy.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

import casadi as cs

from ..errors import CompilerError, CompilerUnavailable
from . import build, cache, cc
from .execute import casadi_batch, empty_outputs, record_channels, run_chunks
from .jobs import BatchInputs, MetricsRequest, Windows, empty_metrics, metrics_params, record_params, signal_rows
from .native import LaneLibrary, c_array

__all__ = ["BatchInputs", "CFLAGS", "LaneLibrary", "MetricsRequest", "c_array", "cache_dir", "casadi_batch",
           "compiled_loop", "empty_metrics", "empty_outputs", "find_compiler", "metrics_params", "record_channels",
           "record_params", "run_chunks", "signal_rows", "toolchain", "usable_cache_dir",
           "vectorization_report", "Windows"]

#: flags of every build (:func:`toolchain` adds the vector flags chosen for this CPU)
CFLAGS = build.BASE_FLAGS


def cache_dir() -> Path:
    """Where compiled libraries live: $SYMADAPT_CACHE_DIR, else $XDG_CACHE_HOME/symadapt,
    else ~/.cache/symadapt.

    Returns
    -------
    pathlib.Path
        The directory (not created here; :func:`usable_cache_dir` creates and checks it).
    """
    env = os.environ.get("SYMADAPT_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "symadapt"


def usable_cache_dir() -> Path:
    """:func:`cache_dir`, created with mode 0700, or a private temporary directory when it is refused.

    Returns
    -------
    pathlib.Path
        The directory to read and write (:func:`symadapt._compiled.cache.usable`).

    Warns
    -----
    CacheWarning
        The configured directory is owned by another user, writable by the group or
        others, or cannot be created or written.
    """
    return cache.usable(cache_dir())


def find_compiler() -> str | None:
    """The C compiler to use ($CC, else cc, gcc, clang), or None when there is none.

    When $CC is set (non-empty) only it is tried; it is split like make does
    (``"ccache gcc"``, ``"gcc -O2"``) and its first word looked up on PATH.

    Returns
    -------
    str or None
        The compiler command: its full path, then the arguments from $CC, shell-quoted
        (``shlex.split`` gives the argument vector); or None.
    """
    return cc.find()


def toolchain() -> build.Toolchain:
    """The compiler (:func:`find_compiler`) with the flags chosen for this CPU.

    Returns
    -------
    symadapt._compiled.build.Toolchain
        Probed once per compiler and CPU (remembered in :func:`cache_dir`).

    Raises
    ------
    CompilerUnavailable
        No C compiler is found (or $CC names none), or it does not run.
    CompilerError
        The compiler fails or times out when probed.
    """
    compiler = find_compiler()
    if compiler is None:
        raise CompilerUnavailable("no C compiler found ($CC, cc, gcc, clang)")
    return build.toolchain(compiler, str(usable_cache_dir()))


@lru_cache(maxsize=32)
def _load(key: str, directory: str, step: cs.Function, init: cs.Function, d: int,
          tc: build.Toolchain) -> LaneLibrary:
    lib = Path(directory) / f"closed_loop_{key}.so"
    if not cache.verified(lib, key):  # missing, corrupted, truncated, swapped or unsigned: rebuilt
        build.compile_library(build.generate_source(step, init, d), tc, lib, key=key)
    try:
        return LaneLibrary(lib, widths=build.WIDTHS, n_estimate=step.numel_in(0), n_x=step.numel_in(1), d=d,
                           toolchain=tc)
    except (OSError, AttributeError) as exc:  # the compiler exited 0 but wrote something else
        cache.discard(lib)
        raise CompilerError(f"the library built by {tc.compiler} does not load as a lane library ({exc})") from None


def compiled_loop(step: cs.Function, init: cs.Function, d: int) -> LaneLibrary:
    """Build (or fetch from the cache) the lane library of these Functions.

    Parameters
    ----------
    step, init : casadi.Function
        ``closed_loop_step`` and ``closed_loop_init`` of a
        :class:`~symadapt.controller.ClosedLoop`.
    d : int
        The number of basis functions.

    Returns
    -------
    LaneLibrary
        The loaded library.

    Raises
    ------
    CompilerUnavailable
        No C compiler is found (:func:`find_compiler`).
    CompilerError
        Compilation fails, times out, or gives a file that does not load (the message
        ends with the compiler's error output); nothing is left in the cache.

    Warns
    -----
    CacheWarning
        The cache directory is refused (:func:`usable_cache_dir`).
    """
    tc = toolchain()
    directory = usable_cache_dir()
    return _load(build.library_key(step, init, d, tc), str(directory), step, init, d, tc)


def vectorization_report(step: cs.Function, init: cs.Function, d: int) -> dict:
    """What the compiler vectorized in the lane library (``-fopt-info-vec``; gcc only).

    Parameters
    ----------
    step, init : casadi.Function
        As for :func:`compiled_loop`.
    d : int
        The number of basis functions.

    Returns
    -------
    dict
        ``rewritten`` (the step runs as the lane kernel, not per lane through CasADi's
        scalar function), ``isa`` and ``flags`` of the build, ``step_loop`` (the compiler's
        message for the lane loop of ``sa_step_lanes``, or None when it was not
        vectorized) and ``messages`` (every ``optimized:`` line).

    Raises
    ------
    CompilerUnavailable
        No C compiler, or compilation fails.
    """
    import tempfile

    tc = toolchain()
    sources = build.generate_source(step, init, d)
    lines = sources.loop.splitlines()
    start = next(i for i, s in enumerate(lines) if "void sa_step_lanes(" in s) + 1
    end = next(i for i in range(start, len(lines)) if lines[i] == "}") + 1
    with tempfile.TemporaryDirectory() as tmp:
        c = Path(tmp, "loop.c")
        c.write_text(sources.loop)
        flags = [f for f in tc.flags if f != "-shared"]
        proc = cc.run([*tc.argv, *flags, "-fopt-info-vec-optimized", "-c", str(c), "-o", str(Path(tmp, "loop.o"))],
                      "compiling the lane kernel")
    if proc.returncode != 0:
        raise CompilerError(f"compiling the lane kernel with {tc.compiler} failed", proc.stderr)
    messages = [m for m in proc.stderr.splitlines() if "optimized:" in m]
    step_loop = None
    for m in messages:
        parts = m.split(":")
        if len(parts) > 2 and parts[1].isdigit() and start <= int(parts[1]) <= end and "loop vectorized" in m:
            step_loop = m.split("optimized:", 1)[1].strip()
    return dict(rewritten=sources.rewritten, isa=tc.isa, flags=tc.flags, step_loop=step_loop, messages=messages)
