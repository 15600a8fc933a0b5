"""The loaded lane library and the checks of every array handed to it."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from ..errors import ParameterTypeError, ShapeError
from .layout import Params


def c_array(name: str, array, shape: tuple, dtype=np.float64, *, writable: bool = False) -> np.ndarray:
    """``array`` if it is a C-contiguous, aligned array of ``dtype`` and ``shape``, else a typed error.

    Parameters
    ----------
    name : str
        The parameter named in the error.
    array : object
        The array to check (nothing is copied or converted).
    shape : tuple of int
        The required shape.
    dtype : numpy.dtype
        The required dtype.
    writable : bool
        Also require a writeable array (an output).

    Returns
    -------
    numpy.ndarray
        ``array``.

    Raises
    ------
    ParameterTypeError
        Not a numpy array, or of another dtype.
    ShapeError
        Another shape, not C-contiguous or aligned, or read-only when ``writable``.
    """
    if not isinstance(array, np.ndarray):
        raise ParameterTypeError(name, f"a numpy array of {np.dtype(dtype).name}", array)
    if array.dtype != np.dtype(dtype):
        raise ParameterTypeError(name, f"a numpy array of {np.dtype(dtype).name}", f"dtype {array.dtype}")
    if array.shape != tuple(shape):
        raise ShapeError(name, f"shape {tuple(shape)}", f"shape {array.shape}")
    if not (array.flags.c_contiguous and array.flags.aligned):
        raise ShapeError(name, "a C-contiguous, aligned array", "a non-contiguous or unaligned array")
    if writable and not array.flags.writeable:
        raise ShapeError(name, "a writeable array", "a read-only array")
    return array


def strided_rows(name: str, array, rows: tuple, n: int) -> tuple[np.ndarray, int, int]:
    """A (rows, n) float64 view read by the driver at ``base[row*rs + t*ts]``, checked.

    Parameters
    ----------
    name : str
        The parameter named in an error.
    array : numpy.ndarray
        The signal: any non-negative, element-multiple strides (a time-major array's
        transpose, a broadcast row).
    rows : tuple of int
        The admissible row counts.
    n : int
        The number of columns (T + 1).

    Returns
    -------
    (numpy.ndarray, int, int)
        The array and its row and time strides in elements (the row stride is 0 for one row).

    Raises
    ------
    ParameterTypeError, ShapeError
        As :func:`c_array`, for the dtype, the shape and the strides.
    """
    if not isinstance(array, np.ndarray) or array.dtype != np.float64:
        raise ParameterTypeError(name, "a float64 numpy array", getattr(array, "dtype", array))
    if array.ndim != 2 or array.shape[0] not in rows or array.shape[1] != n:
        raise ShapeError(name, f"shape (R, {n}) with R in {sorted(set(rows))}", f"shape {array.shape}")
    rs, ts = array.strides
    item = array.itemsize
    if not array.flags.aligned or rs < 0 or ts < 0 or rs % item or ts % item:
        raise ShapeError(name, "an aligned array with non-negative strides", f"strides {array.strides}")
    return array, (rs // item if array.shape[0] > 1 else 0), ts // item


def split_widths(r0: int, r1: int, widths: tuple) -> list[tuple[int, int, int]]:
    """How runs r0..r1-1 are grouped: full groups of the widest lanes, the rest narrower.

    The runs left after the full groups of ``widths[0]`` go to one more wide group when it
    would be at least three quarters full, else to groups of the middle width, and a last
    single run to width 1 (one lane of a wide group costs as much as the whole group).

    Parameters
    ----------
    r0, r1 : int
        The runs.
    widths : tuple of int
        The library's widths, widest first (the last is 1).

    Returns
    -------
    list of (int, int, int)
        (width, first run, one past the last run) segments covering r0..r1-1 in order.
    """
    wide = widths[0]
    full = r0 + (r1 - r0) // wide * wide
    out = [(wide, r0, full)] if full > r0 else []
    rest = r1 - full
    if rest == 0:
        return out
    if rest * 4 >= 3 * wide or len(widths) == 1:
        return out + [(wide, full, r1)]
    mid = widths[1] if len(widths) > 2 else widths[-1]
    if rest == 1 and widths[-1] == 1:
        return out + [(1, full, r1)]
    return out + [(mid, full, r1)]


class LaneLibrary:
    """A loaded lane library: ``symadapt_lanes_w<W>`` for one closed loop, per lane width W.

    Parameters
    ----------
    path : pathlib.Path
        The shared library, loaded with ``ctypes.CDLL``.
    widths : tuple of int
        Its lane widths, widest first.
    n_estimate, n_x, d : int
        The loop's state length, number of past outputs and number of basis functions.
    toolchain : symadapt._compiled.build.Toolchain
        The compiler and flags it was built with.
    """

    def __init__(self, path: Path, *, widths: tuple, n_estimate: int, n_x: int, d: int, toolchain):
        self.path = path
        self.widths = tuple(widths)
        self.n_estimate, self.n_x, self.d = n_estimate, n_x, d
        self.toolchain = toolchain
        self._lib = ctypes.CDLL(str(path))
        self._fn, self._eval = {}, {}
        for w in self.widths:
            fn = getattr(self._lib, f"symadapt_lanes_w{w}")
            fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong, ctypes.c_longlong]
            fn.restype = ctypes.c_int
            ev = getattr(self._lib, f"symadapt_eval_step_w{w}")
            ev.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong]
            ev.restype = ctypes.c_int
            self._fn[w], self._eval[w] = fn, ev

    @property
    def width(self) -> int:
        """The widest lane count (default chunks are multiples of it)."""
        return self.widths[0]

    def eval_step(self, inputs: list, width: int | None = None) -> list:
        """The lane kernel ``sa_step_lanes`` on n independent points (no loop, no checks of the state).

        Parameters
        ----------
        inputs : list of numpy.ndarray
            The inputs of ``closed_loop_step`` in order, each (n, size) float64 (size 1
            inputs may be (n,)).
        width : int, optional
            The lane width whose kernel runs (default the widest).

        Returns
        -------
        list of numpy.ndarray
            Its outputs in order, (n, size) each.

        Raises
        ------
        ShapeError, ParameterTypeError
            Inputs of the wrong shape or dtype, or a width the library does not have.
        """
        width = self.width if width is None else width
        if width not in self._eval:
            raise ShapeError("width", f"one of {self.widths}", width)
        sizes_in = (self.n_estimate, self.n_x, 1, 1, 1, 1, 1)
        sizes_out = (self.n_estimate, self.n_x, 1, 1, 1, 1, 1, 1, 1, 1)
        if len(inputs) != len(sizes_in):
            raise ShapeError("inputs", f"{len(sizes_in)} arrays (the inputs of closed_loop_step)", len(inputs))
        n = np.asarray(inputs[0]).shape[0]
        ins = [c_array(f"inputs[{i}]", np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(n, k)), (n, k))
               for i, (a, k) in enumerate(zip(inputs, sizes_in))]
        outs = [np.empty((n, k)) for k in sizes_out]
        pin = (ctypes.c_void_p * len(ins))(*[a.ctypes.data for a in ins])
        pout = (ctypes.c_void_p * len(outs))(*[a.ctypes.data for a in outs])
        self._eval[width](pin, pout, ctypes.c_longlong(n))
        return outs

    def run(self, params: Params, r0: int, r1: int) -> None:
        """Run the runs r0..r1-1 of the call described by ``params`` (releases the GIL).

        Full groups run on the widest lanes, the runs left over on narrower ones
        (:func:`split_widths`); a run's values do not depend on its group.

        Parameters
        ----------
        params : Params
            Filled by :mod:`symadapt._compiled.jobs` (every array checked there).
        r0, r1 : int
            The first run and one past the last.

        Raises
        ------
        MemoryError
            The driver could not allocate its work arrays.
        RuntimeError
            The parameters do not match this library (state length, past outputs).
        """
        for w, a, b in split_widths(int(r0), int(r1), self.widths):
            status = self._fn[w](params.ints.ctypes.data, params.doubles.ctypes.data, params.pointers, a, b)
            if status == 1:
                raise MemoryError("symadapt_lanes could not allocate its work arrays")
            if status != 0:
                raise RuntimeError(f"symadapt_lanes refused the parameters (status {status})")
