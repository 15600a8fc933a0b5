"""The compiler flags chosen for this CPU, the C source of a closed loop, the cache key.

The flags are probed once per compiler and CPU (and remembered in the cache directory):
``-march=native`` when the compiler accepts it (the vector instructions of the running CPU:
AVX-512, AVX2, ...; with AVX-512 also ``-mprefer-vector-width=512``, which compilers do not
choose by themselves on these CPUs), else explicit ``-mavx2`` when the CPU has AVX2, else
portable C. Every
build has ``-ffp-contract=off`` (no fused multiply-add: the compiled step rounds exactly as
CasADi's evaluation of the graph, on every machine) and ``-fno-fast-math``;
``-fno-math-errno``, ``-fno-trapping-math`` and ``-fno-semantic-interposition`` only drop
errno writes, floating-point traps (none is enabled: the compiler may then compute both sides
of a select, which is what lets it vectorize the lane loop) and symbol interposition; none
changes a value (tests/test_lanes.py compares the kernel with CasADi bit for bit, NaN,
infinities and signed zeros included).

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
import shutil
import sys
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import casadi as cs

from ..errors import CompilerError, CompilerUnavailable
from . import cache as _cache
from . import cc, lanes, layout

#: flags of every build (the vector flags of :class:`Toolchain` are added)
BASE_FLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-fast-math", "-fno-math-errno",
              "-fno-trapping-math", "-fno-semantic-interposition")
#: runs per lane group (independent runs the vectorized step advances together): two
#: AVX-512 vectors of doubles
LANES = 16
#: the lane widths of a library: full groups of LANES runs, and narrower groups for the
#: runs left over (a single run is not computed 32 times)
WIDTHS = (LANES, 8, 1)
_HERE = Path(__file__).parent
#: the driver unit's C files, in the order they are put together
_DRIVER_FILES = tuple(_HERE / f for f in ("driver.c", "records.c", "metrics.c", "groups.c"))
_DRIVER = _DRIVER_FILES[0]
_COMMON = _HERE / "unit_common.c"  # fragments put in front of both units
_WIDTH = _HERE / "unit_width.c"
_SOURCES = (*_DRIVER_FILES, _COMMON, _WIDTH, _HERE / "lanes.py", _HERE / "layout.py", Path(__file__))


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
        The compiler command: its full path, then the arguments of ``$CC`` if any, shell-quoted
        (:attr:`argv` splits it).
    identity : str
        The first line of ``compiler --version``.
    vector_flags : tuple of str
        ``("-march=native",)`` (with ``-mprefer-vector-width=512`` on AVX-512 CPUs),
        ``("-mavx2",)`` or ``()`` (portable C).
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
    def argv(self) -> list:
        """The compiler command as an argument vector (``shlex.split`` of :attr:`compiler`)."""
        return cc.argv(self.compiler)

    @property
    def flags(self) -> tuple:
        """:data:`BASE_FLAGS` followed by the vector flags."""
        return BASE_FLAGS + self.vector_flags


def _macros(compiler: str, flags) -> str | None:
    proc = cc.run([*cc.argv(compiler), *flags, "-dM", "-E", "-x", "c", os.devnull], "probing the compiler")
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


#: the vector flags :func:`_probe` may choose (a remembered probe with others is not used)
_VECTOR_FLAGS = ((), ("-march=native",), ("-mavx2",), ("-march=native", "-mprefer-vector-width=512"),
                 ("-mavx2", "-mprefer-vector-width=512"))
_ISAS = ("avx512", "avx2", "sse2", "portable")
_FAMILIES = ("gcc", "clang", "other")


def _probe(compiler: str) -> Toolchain:
    version = cc.run([*cc.argv(compiler), "--version"], "probing the compiler")
    if version.returncode != 0:
        raise CompilerError(f"{compiler} --version failed (exit status {version.returncode})", version.stderr)
    identity = (version.stdout.splitlines() or [""])[0].strip()
    features = cpu_features()
    candidates = [("-march=native",)]
    if " avx2 " in f" {features} ":
        candidates.append(("-mavx2",))
    for flags in candidates:
        macros = _macros(compiler, flags)
        if macros is None:
            continue
        isa = _isa_of(macros)
        if isa == "avx512" and _macros(compiler, (*flags, "-mprefer-vector-width=512")) is not None:
            flags = (*flags, "-mprefer-vector-width=512")  # compilers default to 256-bit vectors on these CPUs
        return Toolchain(compiler, identity, flags, isa, _family(macros))
    macros = _macros(compiler, ())
    return Toolchain(compiler, identity, (), _isa_of(macros or ""), _family(macros))


def _remembered(data: bytes | None, compiler: str) -> Toolchain | None:
    """The toolchain of a signed probe record, or None unless it is one :func:`_probe` could
    have written for ``compiler`` (the right compiler, known vector flags, ISA and family)."""
    try:
        rec = json.loads(data) if data is not None else None
    except (ValueError, UnicodeError):
        return None
    if not isinstance(rec, dict) or rec.get("compiler") != compiler or not isinstance(rec.get("identity"), str):
        return None
    flags = rec.get("vector_flags")
    if not isinstance(flags, list) or tuple(flags) not in _VECTOR_FLAGS:
        return None
    if rec.get("isa") not in _ISAS or rec.get("family") not in _FAMILIES:
        return None
    return Toolchain(compiler, rec["identity"], tuple(flags), rec["isa"], rec["family"])


@lru_cache(maxsize=8)
def toolchain(compiler: str, cache: str) -> Toolchain:
    """The toolchain of ``compiler`` on this CPU, probed once and remembered in ``cache``.

    The probe is stored as ``toolchain_<hash>.json``, signed like the libraries
    (:func:`symadapt._compiled.cache.write_signed`); a record that is not signed for this
    compiler and CPU, or holds anything the probe could not have chosen (other flags, a
    value of the wrong type), is ignored and the compiler probed again.

    Parameters
    ----------
    compiler : str
        The compiler command (:func:`symadapt._compiled.cc.find`).
    cache : str
        The cache directory.

    Returns
    -------
    Toolchain
        The compiler with its flags.

    Raises
    ------
    CompilerError
        ``compiler --version`` fails or times out.
    """
    program = shutil.which(cc.argv(compiler)[0]) or cc.argv(compiler)[0]
    try:
        st = os.stat(program)
    except OSError as exc:
        raise CompilerUnavailable(f"the compiler {program} cannot be found ({exc.strerror})") from None
    tag = hashlib.sha256("\0".join([compiler, str(st.st_mtime_ns), str(st.st_size), cpu_features(),
                                    hashlib.sha256(Path(__file__).read_bytes()).hexdigest()]).encode()).hexdigest()[:20]
    path = Path(cache) / f"toolchain_{tag}.json"
    tc = _remembered(_cache.read_signed(path, tag), compiler)
    if tc is not None:
        return tc
    tc = _probe(compiler)
    try:
        _cache.write_signed(path, json.dumps(dict(compiler=tc.compiler, identity=tc.identity,
                                                  vector_flags=list(tc.vector_flags), isa=tc.isa,
                                                  family=tc.family)).encode(), tag)
    except OSError:
        pass
    return tc


def library_key(step: cs.Function, init: cs.Function, d: int, tc: Toolchain, widths=WIDTHS) -> str:
    """The cache key of the library of ``step`` and ``init`` built by ``tc`` (no C generated).

    Parameters
    ----------
    step, init : casadi.Function
        ``closed_loop_step`` and ``closed_loop_init``.
    d : int
        The number of basis functions.
    tc : Toolchain
        The compiler and flags.
    widths : tuple of int
        The lane widths.

    Returns
    -------
    str
        24 hex digits.
    """
    h = hashlib.sha256()
    for part in (step.serialize(), init.serialize(), *(p.read_text() for p in _SOURCES), str(d), str(widths),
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


@dataclass(frozen=True)
class Sources:
    """The compilation units of a lane library.

    Attributes
    ----------
    loop : str
        CasADi's C of the step and init Functions, ``sa_step_lanes`` for every lane width
        and ``sa_init_lane``.
    drivers : dict of int to str
        The driver (driver.c) for this shape, per lane width: the same for every loop with
        the same state length, number of past outputs and d (compiled once, cached).
    rewritten : bool
        The step runs as the rewritten lane kernel (False: CasADi's scalar function per lane).
    """

    loop: str
    drivers: dict
    rewritten: bool


def _shape(NE: int, NX: int, d: int) -> str:
    defs = [f"#define SA_NE {NE}", f"#define SA_NX {NX}", f"#define SA_D {d}",
            f"#define SA_NV {d + 3}", f"#define SA_NP {d + 1}",
            "#define SA_PW_NV(a) " + lanes.pairwise_expression([f"(a)[{k}]" for k in range(d + 3)]),
            "#define SA_PW_NP(a) " + lanes.pairwise_expression([f"(a)[{k}]" for k in range(d + 1)])]
    return "\n".join(defs) + "\n" + layout.defines()


def driver_source(NE: int, NX: int, d: int, width: int = LANES) -> str:
    """The driver unit of one shape and lane width: definitions, unit_common.c, unit_width.c, the driver files.

    Parameters
    ----------
    NE, NX, d : int
        The state length, number of past outputs and number of basis functions.
    width : int
        The lane count.

    Returns
    -------
    str
        The C source.
    """
    return (f"/* lane driver unit (symadapt/_compiled), {width} lanes */\n#define SA_W {width}\n"
            + _shape(NE, NX, d) + _COMMON.read_text() + _WIDTH.read_text()
            + "".join(f.read_text() for f in _DRIVER_FILES))


def generate_source(step: cs.Function, init: cs.Function, d: int, widths=WIDTHS) -> Sources:
    """The C of a lane library for ``step`` and ``init``: CasADi's code and the lane kernels, the drivers.

    Parameters
    ----------
    step, init : casadi.Function
        ``closed_loop_step`` (inputs and outputs named as in :mod:`symadapt.controller`)
        and ``closed_loop_init``.
    d : int
        The number of basis functions (the estimate starts with [theta_1..theta_d, b, D, eps]).
    widths : tuple of int
        The lane widths (each a multiple of 8, or smaller than 8).

    Returns
    -------
    Sources
        The loop unit, the driver units, and whether the step runs as the rewritten lane
        kernel (False: CasADi's scalar function is called per lane, see
        :func:`lanes.lane_kernel`).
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
    rewritten = kernel is not None
    if kernel is None:
        kernel = lanes.scalar_lane_kernel(step.name(), ins, outs)
    sizes = dict(ins)
    NE, NX = sizes["estimate"], sizes["x"]
    work = [f"#define SA_STEP_IW {step.sz_iw()}", f"#define SA_STEP_W {step.sz_w()}",
            f"#define SA_INIT_ARG {init.sz_arg()}", f"#define SA_INIT_RES {init.sz_res()}",
            f"#define SA_INIT_IW {init.sz_iw()}", f"#define SA_INIT_W {init.sz_w()}"]
    parts = [generated, "\n/* ---- the step over the lanes (symadapt/_compiled) ---- */\n", _shape(NE, NX, d),
             "\n".join(work), "\n", _COMMON.read_text()]
    for w in widths:
        parts += [f"#undef SA_W\n#define SA_W {w}\n", _WIDTH.read_text(), kernel, "\n"]
    parts.append(lanes.init_wrapper(init.name(), init.name_in(), init.name_out()))
    return Sources(loop="".join(parts), drivers={w: driver_source(NE, NX, d, w) for w in widths},
                   rewritten=rewritten)


def _compile(tc: Toolchain, source: str, obj: Path, extra=(), key: str | None = None) -> None:
    """Compile ``source`` to the object file ``obj`` (written atomically; signed for ``key`` if given).

    The source and the object are written in a scratch directory beside ``obj``, removed
    whatever happens (:func:`symadapt._compiled.cache.scratch_dir`)."""
    with _cache.scratch_dir(obj.parent) as tmp:
        unit, out = tmp / "unit.c", tmp / "unit.o"
        unit.write_text(source)
        flags = [f for f in tc.flags if f != "-shared"]
        cc.checked([*tc.argv, *flags, *extra, "-c", str(unit), "-o", str(out)], "compiling the closed-loop step", out)
        if key is None:
            os.replace(out, obj)
        else:
            _cache.install(out, obj, key)


def driver_object(tc: Toolchain, driver: str, directory: Path) -> Path:
    """The compiled driver unit of one shape, from the cache or compiled now.

    Parameters
    ----------
    tc : Toolchain
        The compiler and flags.
    driver : str
        :attr:`Sources.driver`.
    directory : pathlib.Path
        The cache directory.

    Returns
    -------
    pathlib.Path
        ``lanes_driver_<key>.o`` in ``directory``.

    Raises
    ------
    CompilerError
        The compiler fails, times out or writes no object.
    """
    h = hashlib.sha256("\0".join([driver, tc.compiler, tc.identity, " ".join(tc.flags), cpu_features(),
                                   sys.platform, platform.machine()]).encode()).hexdigest()[:24]
    obj = directory / f"lanes_driver_{h}.o"
    if not _cache.verified(obj, h):  # missing, or not the object signed for this key: rebuilt
        _compile(tc, driver, obj, key=h)
    return obj


def compile_library(sources: Sources, tc: Toolchain, target: Path, *, extra_flags=(), key: str | None = None) -> None:
    """Compile the loop unit, link it with the (cached) driver units into ``target`` (atomically).

    Parameters
    ----------
    sources : Sources
        The units.
    tc : Toolchain
        The compiler and flags.
    target : pathlib.Path
        The shared library to create (its directory must exist; the driver objects are
        cached there).
    extra_flags : tuple of str
        Flags added after the toolchain's (every unit; the drivers are then not cached).
    key : str, optional
        The library's cache key: the signature of ``target`` is written beside it
        (:func:`symadapt._compiled.cache.install`).

    Raises
    ------
    CompilerError
        The compiler or the linker fails, times out or writes nothing (the message ends
        with its error output).
    """
    with _cache.scratch_dir(target.parent) as tmp:
        drivers = []
        for w, text in sources.drivers.items():
            if extra_flags:
                drivers.append(Path(tmp, f"driver_{w}.o"))
                _compile(tc, text, drivers[-1], extra_flags)
            else:
                drivers.append(driver_object(tc, text, target.parent))
        loop = Path(tmp, "loop.o")
        _compile(tc, sources.loop, loop, extra_flags)
        tmp_so = Path(tmp, "lib.so")
        cc.checked([*tc.argv, "-shared", "-fPIC", *tc.vector_flags, str(loop), *map(str, drivers), "-o",
                    str(tmp_so), "-lm"], "linking the lane library", tmp_so)
        if key is None:
            os.replace(tmp_so, target)  # atomic: concurrent builders never see a partial file
        else:
            _cache.install(tmp_so, target, key)
