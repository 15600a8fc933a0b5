"""The random streams of the scenario generators in C (internal): ``streams.c``, built once per toolchain.

numpy's PCG64 for many seeds at once (what ``default_rng(seed).random(n)`` gives for each)
and the campaigns' counter-based SplitMix64 stream, written directly into the caller's
arrays. The library is compiled with the batch path's toolchain (:func:`.toolchain`) and
kept in the same cache directory, signed like the lane libraries; :func:`library` returns
None when there is no working compiler and the callers then compute the same numbers with
numpy (tests/test_streams.py checks both against numpy's own generators).
"""

from __future__ import annotations

import ctypes
import hashlib
import platform
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import BuildError

_SOURCE = Path(__file__).with_name("streams.c")


class StreamLibrary:
    """The loaded ``streams.c``: numpy's PCG64 and the SplitMix64 stream over many runs.

    Parameters
    ----------
    path : pathlib.Path
        The shared library.
    """

    def __init__(self, path: Path):
        self.path = path
        lib = ctypes.CDLL(str(path))
        vp, ll = ctypes.c_void_p, ctypes.c_longlong
        self._first = lib.sa_pcg64_first
        self._first.argtypes = [vp, ll, vp]
        self._doubles = lib.sa_pcg64_doubles
        self._doubles.argtypes = [vp, ll, ll, vp, vp, ll]
        self._splitmix = lib.sa_splitmix_uniforms
        self._splitmix.argtypes = [ctypes.c_uint64, vp, ll, ll, ll, vp, vp]
        for fn in (self._first, self._doubles, self._splitmix):
            fn.restype = ctypes.c_int

    @staticmethod
    def _words(words: np.ndarray) -> np.ndarray:
        if words.dtype != np.uint64 or words.ndim != 2 or words.shape[1] != 4 or not words.flags.c_contiguous:
            raise ValueError("words: expected a C-contiguous (S, 4) uint64 array")
        return words

    def pcg64_first(self, words: np.ndarray) -> np.ndarray:
        """The first 64-bit output of each ``PCG64`` set up from ``words`` ((S, 4) uint64).

        Parameters
        ----------
        words : numpy.ndarray
            :func:`symadapt._seedseq.pcg64_words` of the seeds.

        Returns
        -------
        numpy.ndarray
            (S,) uint64.
        """
        words = self._words(words)
        out = np.empty(words.shape[0], dtype=np.uint64)
        self._first(words.ctypes.data, words.shape[0], out.ctypes.data)
        return out

    def pcg64_doubles(self, words: np.ndarray, out: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
        """Fill row s of ``out`` with ``Generator(PCG64).random(n)`` of generator s, times ``scale``.

        Parameters
        ----------
        words : numpy.ndarray
            (S, 4) uint64 set-up words.
        out : numpy.ndarray
            (S, n) float64 with unit element stride along a row (any row stride).
        scale : numpy.ndarray, optional
            (n,) float64: entry t of every row is multiplied by scale[t] (one rounding, as
            numpy's ``u * scale``).

        Returns
        -------
        numpy.ndarray
            ``out``.
        """
        words = self._words(words)
        S, n = out.shape
        if out.dtype != np.float64 or S != words.shape[0] or (n > 1 and out.strides[1] != 8) \
                or out.strides[0] % 8 or not out.flags.writeable or not out.flags.aligned:
            raise ValueError("out: expected a writeable (S, n) float64 array with unit stride along rows")
        if scale is not None:
            scale = np.ascontiguousarray(scale, dtype=np.float64)
            if scale.shape != (n,):
                raise ValueError("scale: expected shape (n,)")
        self._doubles(words.ctypes.data, S, n, None if scale is None else scale.ctypes.data, out.ctypes.data,
                      out.strides[0] // 8 if S > 1 else n)
        return out

    def splitmix_uniforms(self, key: int, runs: np.ndarray, j0: int, j1: int, out: np.ndarray,
                          scale: np.ndarray | None = None) -> np.ndarray:
        """Numbers j0..j1-1 of the SplitMix64 streams of ``runs``, time-major, times ``scale``.

        Parameters
        ----------
        key : int
            The scenario's 64-bit stream key.
        runs : numpy.ndarray
            (R,) uint64 run numbers.
        j0, j1 : int
            The numbers wanted.
        out : numpy.ndarray
            (j1 - j0, R) C-contiguous float64, written.
        scale : numpy.ndarray, optional
            (j1 - j0,) float64: row j - j0 is multiplied by scale[j - j0].

        Returns
        -------
        numpy.ndarray
            ``out``.
        """
        runs = np.ascontiguousarray(runs, dtype=np.uint64)
        R = runs.shape[0]
        if out.dtype != np.float64 or out.shape != (j1 - j0, R) or not out.flags.c_contiguous \
                or not out.flags.writeable:
            raise ValueError("out: expected a writeable C-contiguous (j1 - j0, R) float64 array")
        if scale is not None:
            scale = np.ascontiguousarray(scale, dtype=np.float64)
            if scale.shape != (j1 - j0,):
                raise ValueError("scale: expected shape (j1 - j0,)")
        self._splitmix(ctypes.c_uint64(int(key)), runs.ctypes.data, R, j0, j1,
                       None if scale is None else scale.ctypes.data, out.ctypes.data)
        return out


def _key(tc) -> str:
    from .build import cpu_features

    h = hashlib.sha256()
    for part in (_SOURCE.read_text(), tc.compiler, tc.identity, " ".join(tc.flags), cpu_features(), sys.platform,
                 platform.machine()):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()[:24]


def library() -> StreamLibrary | None:
    """The stream library of this toolchain (compiled on first use and cached), or None without a compiler.

    Returns
    -------
    StreamLibrary or None
        None when no C compiler works (the callers then use numpy); a failure is
        remembered for the compiler command and cache directory it happened with.
    """
    from . import cache_dir, find_compiler

    compiler = find_compiler()
    return None if compiler is None else _library(compiler, str(cache_dir()))


@lru_cache(maxsize=8)
def _library(compiler: str, directory: str) -> StreamLibrary | None:
    from . import cache, cc, toolchain, usable_cache_dir

    lib = None
    try:
        tc = toolchain()
        key = _key(tc)
        lib = usable_cache_dir() / f"streams_{key}.so"
        if not cache.verified(lib, key):
            with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
                built = Path(tmp, "streams.so")
                cc.checked([*tc.argv, *tc.flags, str(_SOURCE), "-o", str(built)], "compiling the stream generators",
                           built)
                cache.install(built, lib, key)
        return StreamLibrary(lib)
    except BuildError:
        return None
    except (OSError, AttributeError):  # written but not a loadable library: not kept
        if lib is not None:
            cache.discard(lib)
        return None


__all__ = ["StreamLibrary", "library"]
