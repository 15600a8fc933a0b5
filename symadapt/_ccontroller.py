"""The generated C (``symadapt.codegen``) as shared libraries for the online objects (internal).

:func:`load` builds the controller (What.CONTROLLER) of :class:`symadapt.AdaptiveController`,
:func:`load_update` the update law (What.UPDATE) of :class:`symadapt.AdaptiveEstimator`. The
C is what :func:`symadapt.codegen.generate` writes for the package's own Functions, compiled
once with the flags of the batch path (no fused multiply-add, so it rounds as CasADi does)
and cached like the batch libraries: on disk in :func:`symadapt._compiled.cache_dir`, keyed by
the source, compiler, flags, CasADi version and platform, and in memory per Functions.
ctypes calls ``NAME_control_init`` and ``NAME_step`` on state buffers laid out as
``NAME_state`` (double: the estimate, then for the controller x and u).
"""

from __future__ import annotations

import ctypes
import hashlib
import sys
import tempfile
import threading
import warnings
from pathlib import Path

import casadi as cs

from ._compiled import cache, cc, find_compiler, usable_cache_dir
from .controller import Controller
from .errors import CompilerError, CompilerUnavailable

PREFIX = "sa_online"
PREFIX_UPDATE = "sa_update"
# as the batch path (symadapt._compiled.CFLAGS): no fused multiply-add, no fast math
CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-fast-math")



class Diag(ctypes.Structure):
    """``NAME_diag`` of a double build: gamma, ebar, f0, D0, norm2, active (1 outside the dead zone)."""

    _fields_ = [("gamma", ctypes.c_double), ("ebar", ctypes.c_double), ("f0", ctypes.c_double),
                ("D0", ctypes.c_double), ("norm2", ctypes.c_double), ("active", ctypes.c_int)]


_LOCK = threading.Lock()
_LOADED: dict[str, "ControllerLibrary"] = {}


class ControllerLibrary:
    """A loaded controller library: ``init`` and ``step`` on float64 state buffers.

    Parameters
    ----------
    path : pathlib.Path
        The shared library.
    n_state : int
        Reals in ``NAME_state``: n_estimate + N + 1.
    """

    def __init__(self, path: Path, n_state: int):
        self.path = path
        self.n_state = n_state
        lib = ctypes.CDLL(str(path))
        ptr, real = ctypes.c_void_p, ctypes.c_double
        self.init = lib[f"{PREFIX}_control_init"]
        self.init.argtypes = [ptr, real]
        self.init.restype = ctypes.c_int
        self.step = lib[f"{PREFIX}_step"]
        self.step.argtypes = [ptr, real, real, real, ptr, ptr]
        self.step.restype = ctypes.c_int
        self._lib = lib


class UpdateLibrary:
    """A loaded update-law library: ``step(prev, chi, g, y, next, diag)`` on float64 buffers.

    Parameters
    ----------
    path : pathlib.Path
        The shared library.
    n_state : int
        Reals in ``NAME_state``: n_estimate.
    """

    def __init__(self, path: Path, n_state: int):
        self.path = path
        self.n_state = n_state
        lib = ctypes.CDLL(str(path))
        ptr, real = ctypes.c_void_p, ctypes.c_double
        self.step = lib[f"{PREFIX_UPDATE}_step"]
        self.step.argtypes = [ptr, ptr, real, real, ptr, ptr]
        self.step.restype = ctypes.c_int
        self._lib = lib


def _source(prefix: str, **options) -> tuple[str, str]:
    from .codegen import generate

    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the online object has issued its own warnings (growth)
        code = generate(tmp, prefix=prefix, **options)
        return code.source.read_text(), code.header.read_text()


def _build(functions, prefix: str, kind: str, make, options: dict):
    """Generate (``codegen.generate(**options)``), compile, cache and load one library."""
    fkey = cache.function_key(*functions)
    with _LOCK:
        hit = _LOADED.get(fkey)
    if hit is not None:
        return hit
    compiler = find_compiler()
    if compiler is None:
        raise CompilerUnavailable("no C compiler found ($CC, cc, gcc, clang)")
    source, header = _source(prefix, **options)
    key = hashlib.sha256("\0".join([source, header, compiler, " ".join(CFLAGS), cs.__version__,
                                    sys.platform]).encode()).hexdigest()[:24]
    directory = usable_cache_dir()
    lib = directory / f"{kind}_{key}.so"
    if not cache.verified(lib, key):  # missing, corrupted, swapped or unsigned: rebuilt
        with cache.scratch_dir(directory) as tmp:
            (Path(tmp) / f"{prefix}.c").write_text(source)
            (Path(tmp) / f"{prefix}.h").write_text(header)
            out = Path(tmp) / "lib.so"
            cc.checked([*cc.argv(compiler), *CFLAGS, str(Path(tmp) / f"{prefix}.c"), "-o", str(out), "-lm"],
                       f"compiling the generated {kind}", out)
            cache.install(out, lib, key)  # atomic: concurrent builders never see a partial file
    try:
        loaded = make(lib)
    except (OSError, AttributeError) as exc:  # the compiler exited 0 but wrote something else
        cache.discard(lib)
        raise CompilerError(f"the library built by {compiler} does not load as the {kind} ({exc})") from None
    with _LOCK:
        _LOADED[fkey] = loaded
    return loaded


def load(ctrl: Controller) -> ControllerLibrary:
    """The compiled controller C of ``ctrl`` (generated, compiled and cached on first use).

    Parameters
    ----------
    ctrl : Controller
        The controller (basis, law and actuator limits).

    Returns
    -------
    ControllerLibrary
        The loaded library.

    Raises
    ------
    CompilerUnavailable
        No C compiler was found.
    CompilerError
        Compiling failed or timed out, or the library does not load (the message ends with
        the compiler's output).
    """
    from .codegen import What

    return _build((ctrl.step_function, ctrl.init_function), PREFIX, "controller",
                  lambda lib: ControllerLibrary(lib, ctrl.n_estimate + ctrl.N + 1),
                  dict(what=What.CONTROLLER, basis=ctrl.basis, law=ctrl.law, limits=ctrl.limits))


def load_update(law) -> UpdateLibrary:
    """The compiled update-law C of ``law`` (What.UPDATE; generated, compiled and cached on first use).

    Parameters
    ----------
    law : EstimatorLaw
        The law.

    Returns
    -------
    UpdateLibrary
        The loaded library.

    Raises
    ------
    CompilerUnavailable, CompilerError
        As :func:`load`.
    """
    from .codegen import What

    return _build((law.casadi_function(),), PREFIX_UPDATE, "update",
                  lambda lib: UpdateLibrary(lib, law.n_estimate), dict(what=What.UPDATE, law=law))
