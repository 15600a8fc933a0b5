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


class LaneLibrary:
    """A loaded lane library: ``symadapt_lanes`` for one closed loop.

    Parameters
    ----------
    path : pathlib.Path
        The shared library, loaded with ``ctypes.CDLL``.
    width : int
        Its lane count.
    n_estimate, n_x, d : int
        The loop's state length, number of past outputs and number of basis functions.
    toolchain : symadapt._compiled.build.Toolchain
        The compiler and flags it was built with.
    """

    def __init__(self, path: Path, *, width: int, n_estimate: int, n_x: int, d: int, toolchain):
        self.path = path
        self.width, self.n_estimate, self.n_x, self.d = width, n_estimate, n_x, d
        self.toolchain = toolchain
        self._lib = ctypes.CDLL(str(path))
        fn = self._lib.symadapt_lanes
        fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong, ctypes.c_longlong]
        fn.restype = ctypes.c_int
        self._fn = fn
        ev = self._lib.symadapt_eval_step
        ev.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong]
        ev.restype = ctypes.c_int

    def eval_step(self, inputs: list) -> list:
        """The lane kernel ``sa_step_lanes`` on n independent points (no loop, no checks of the state).

        Parameters
        ----------
        inputs : list of numpy.ndarray
            The inputs of ``closed_loop_step`` in order, each (n, size) float64 (size 1
            inputs may be (n,)).

        Returns
        -------
        list of numpy.ndarray
            Its outputs in order, (n, size) each.

        Raises
        ------
        ShapeError, ParameterTypeError
            Inputs of the wrong shape or dtype.
        """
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
        self._lib.symadapt_eval_step(pin, pout, ctypes.c_longlong(n))
        return outs

    def run(self, params: Params, r0: int, r1: int) -> None:
        """Run the runs r0..r1-1 of the call described by ``params`` (releases the GIL).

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
            The parameters do not match this library (state length, past outputs, lanes).
        """
        status = self._fn(params.ints.ctypes.data, params.doubles.ctypes.data, params.pointers, int(r0), int(r1))
        if status == 1:
            raise MemoryError("symadapt_lanes could not allocate its work arrays")
        if status != 0:
            raise RuntimeError(f"symadapt_lanes refused the parameters (status {status})")
