"""The compiler flags chosen for this CPU, the C source of a closed loop, the cache key.

The flags are probed once per compiler and CPU (and remembered in the cache directory):
``-march=native`` when the compiler accepts it (the vector instructions of the running CPU:
AVX-512, AVX2, ...), else explicit ``-mavx2`` when the CPU has AVX2, else portable C. Every
build has ``-ffp-contract=off`` (no fused multiply-add: the compiled step rounds exactly as
CasADi's evaluation of the graph, on every machine) and ``-fno-fast-math``;
``-fno-math-errno`` and ``-fno-semantic-interposition`` only drop errno writes and symbol
interposition, never change a value.

The key of a library is computed without generating any C: the serialized step and init
Functions, the driver's own files, the lane count, the compiler's identity, the flags, the
CPU's features, CasADi's version and the platform. A warm first call in a new process
therefore reads /proc/cpuinfo, one small JSON file and loads the library.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import casadi as cs

from ..errors import CompilerUnavailable
from . import lanes, layout

#: flags of every build (the vector flags of :class:`Toolchain` are added)
BASE_FLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-fast-math", "-fno-math-errno",
              "-fno-semantic-interposition")
#: runs per lane group (independent runs the vectorized step advances together)
LANES = 32
_HERE = Path(__file__).parent
_DRIVER = _HERE / "driver.c"
_SOURCES = (_DRIVER, _HERE / "lanes.py", _HERE / "layout.py", Path(__file__))
_MARKER = "/* SA_LANE_KERNEL */"


def cpu_features() -> str:
    """The running CPU's model and instruction-set flags (part of every library's key).

    Returns
    -------
    str
        On Linux the ``model name`` and ``flags`` lines of /proc/cpuinfo; elsewhere
        ``platform.processor()`` and the machine name.
    """
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return f"{platform.machine()} {platform.processor()}"
    model = re.search(r"^model name\s*:\s*(.*)$", text, re.M)
    flags = re.search(r"^(?:flags|Features)\s*:\s*(.*)$", text, re.M)
    return f"{model[1] if model else platform.machine()} | {' '.join(sorted(flags[1].split())) if flags else ''}"


@dataclass(frozen=True)
class Toolchain:
    """A compiler and the flags chosen for this CPU.

    Attributes
    ----------
    compiler : str
        The compiler's path.
    identity : str
        The first line of ``compiler --version``.
    vector_flags : tuple of str
        ``("-march=native",)``, ``("-mavx2",)`` or ``()`` (portable C).
    isa : str
        What the flags enable: ``"avx512"``, ``"avx2"``, ``"sse2"`` or ``"portable"``.
    family : str
        ``"gcc"``, ``"clang"`` or ``"other"`` (from the compiler's predefined macros).
    """

    compiler: str
    identity: str
    vector_flags: tuple
    isa: str
    family: str = "other"

    @property
    def flags(self) -> tuple:
        """:data:`BASE_FLAGS` followed by the vector flags."""
        return BASE_FLAGS + self.vector_flags


def _run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def _macros(compiler: str, flags) -> str | None:
    proc = _run([compiler, *flags, "-dM", "-E", "-x", "c", os.devnull])
    return proc.stdout if proc.returncode == 0 else None


def _isa_of(macros: str) -> str:
    for name, macro in (("avx512", "__AVX512F__"), ("avx2", "__AVX2__"), ("sse2", "__SSE2__")):
        if f"#define {macro} " in macros:
            return name
    return "portable"


def _family(macros: str | None) -> str:
    if macros is None:
        return "other"
    return "clang" if "#define __clang__ " in macros else "gcc" if "#define __GNUC__ " in macros else "other"


def _probe(compiler: str) -> Toolchain:
    version = _run([compiler, "--version"])
    if version.returncode != 0:
        raise CompilerUnavailable(f"{compiler} --version failed: {version.stderr.strip()[:200]}")
    identity = (version.stdout.splitlines() or [""])[0].strip()
    features = cpu_features()
    candidates = [("-march=native",)]
    if " avx2 " in f" {features} ":
        candidates.append(("-mavx2",))
    for flags in candidates:
        macros = _macros(compiler, flags)
        if macros is not None:
            return Toolchain(compiler, identity, flags, _isa_of(macros), _family(macros))
    macros = _macros(compiler, ())
    return Toolchain(compiler, identity, (), _isa_of(macros or ""), _family(macros))


@lru_cache(maxsize=8)
def toolchain(compiler: str, cache: str) -> Toolchain:
    """The toolchain of ``compiler`` on this CPU, probed once and remembered in ``cache``.

    Parameters
    ----------
    compiler : str
        The compiler's path.
    cache : str
        The cache directory (the probe is stored as ``toolchain_<hash>.json``).

    Returns
    -------
    Toolchain
        The compiler with its flags.

    Raises
    ------
    CompilerUnavailable
        ``compiler --version`` fails.
    """
    st = os.stat(compiler)
    tag = hashlib.sha256("\0".join([compiler, str(st.st_mtime_ns), str(st.st_size), cpu_features(),
                                    hashlib.sha256(Path(__file__).read_bytes()).hexdigest()]).encode()).hexdigest()[:20]
    path = Path(cache) / f"toolchain_{tag}.json"
    try:
        data = json.loads(path.read_text())
        return Toolchain(data["compiler"], data["identity"], tuple(data["vector_flags"]), data["isa"], data["family"])
    except (OSError, ValueError, KeyError):
        pass
    tc = _probe(compiler)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(suffix=".json", dir=path.parent)
        with os.fdopen(fd, "w") as fh:
            json.dump(dict(compiler=tc.compiler, identity=tc.identity, vector_flags=list(tc.vector_flags),
                           isa=tc.isa, family=tc.family), fh)
        os.replace(tmp, path)
    except OSError:
        pass
    return tc


def library_key(step: cs.Function, init: cs.Function, d: int, tc: Toolchain, width: int = LANES) -> str:
    """The cache key of the library of ``step`` and ``init`` built by ``tc`` (no C generated).

    Parameters
    ----------
    step, init : casadi.Function
        ``closed_loop_step`` and ``closed_loop_init``.
    d : int
        The number of basis functions.
    tc : Toolchain
        The compiler and flags.
    width : int
        The lane count.

    Returns
    -------
    str
        24 hex digits.
    """
    h = hashlib.sha256()
    for part in (step.serialize(), init.serialize(), *(p.read_text() for p in _SOURCES), str(d), str(width),
                 tc.compiler, tc.identity, " ".join(tc.flags), cpu_features(), cs.__version__, sys.platform,
                 platform.machine()):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()[:24]


def _io(fn: cs.Function, inputs: bool) -> list[tuple[str, int]]:
    n = fn.n_in() if inputs else fn.n_out()
    names = fn.name_in() if inputs else fn.name_out()
    sizes = [fn.numel_in(i) if inputs else fn.numel_out(i) for i in range(n)]
    return list(zip(names, sizes))


def generate_source(step: cs.Function, init: cs.Function, d: int, width: int = LANES) -> tuple[str, bool]:
    """The C of the lane driver for ``step`` and ``init``: CasADi's code, the lane kernel, the driver.

    Parameters
    ----------
    step, init : casadi.Function
        ``closed_loop_step`` (inputs and outputs named as in :mod:`symadapt.controller`)
        and ``closed_loop_init``.
    d : int
        The number of basis functions (the estimate starts with [theta_1..theta_d, b, D, eps]).
    width : int
        The lane count ``SA_W``.

    Returns
    -------
    (str, bool)
        The source, and whether the step runs as the rewritten lane kernel (False: CasADi's
        scalar function is called per lane, see :func:`lanes.lane_kernel`).
    """
    with tempfile.TemporaryDirectory() as tmp:
        gen = cs.CodeGenerator("closed_loop.c", {"with_header": False, "casadi_real": "double",
                                                 "casadi_int": "long long"})
        gen.add(step)
        gen.add(init)
        gen.generate(tmp + os.sep)
        generated = Path(tmp, "closed_loop.c").read_text()
    ins, outs = _io(step, True), _io(step, False)
    kernel = lanes.lane_kernel(generated, step.name(), ins, outs)
    vectorized = kernel is not None
    if kernel is None:
        kernel = lanes.scalar_lane_kernel(step.name(), ins, outs)
    sizes = dict(ins)
    defs = [f"#define SA_W {width}", f"#define SA_NE {sizes['estimate']}", f"#define SA_NX {sizes['x']}",
            f"#define SA_D {d}", f"#define SA_NV {d + 3}", f"#define SA_NP {d + 1}",
            f"#define SA_STEP_IW {step.sz_iw()}", f"#define SA_STEP_W {step.sz_w()}",
            f"#define SA_INIT_ARG {init.sz_arg()}", f"#define SA_INIT_RES {init.sz_res()}",
            f"#define SA_INIT_IW {init.sz_iw()}", f"#define SA_INIT_W {init.sz_w()}",
            "#define SA_PW_NV(a) " + lanes.pairwise_expression([f"(a)[{k}]" for k in range(d + 3)]),
            "#define SA_PW_NP(a) " + lanes.pairwise_expression([f"(a)[{k}]" for k in range(d + 1)])]
    driver = _DRIVER.read_text().replace(_MARKER, kernel)
    return (generated + "\n/* ---- lane driver (symadapt/_compiled) ---- */\n" + "\n".join(defs) + "\n"
            + layout.defines() + driver), vectorized


def compile_source(source: str, tc: Toolchain, target: Path, *, extra_flags=()) -> None:
    """Compile ``source`` to the shared library ``target`` (written atomically).

    Parameters
    ----------
    source : str
        The C source.
    tc : Toolchain
        The compiler and flags.
    target : pathlib.Path
        The library to create (its directory must exist).
    extra_flags : tuple of str
        Flags added after the toolchain's.

    Raises
    ------
    CompilerUnavailable
        The compiler fails (the message ends with its error output).
    """
    fd, tmp_c = tempfile.mkstemp(suffix=".c", dir=target.parent)
    with os.fdopen(fd, "w") as fh:
        fh.write(source)
    tmp_so = tmp_c[:-2] + ".tmp"
    try:
        proc = _run([tc.compiler, *tc.flags, *extra_flags, tmp_c, "-o", tmp_so, "-lm"])
        if proc.returncode != 0:
            raise CompilerUnavailable(
                f"compiling the closed-loop step with {tc.compiler} failed:\n{proc.stderr[-2000:]}")
        os.replace(tmp_so, target)  # atomic: concurrent builders never see a partial file
    finally:
        for leftover in (tmp_c, tmp_so):
            if os.path.exists(leftover):
                os.unlink(leftover)
