"""The inputs of a batch, what is recorded, and the parameter block of one driver call.

:class:`BatchInputs` holds the signals as the driver reads them (any non-negative strides:
one shared row, one row per run, a time-major array seen through its transpose), the
initial states and the true bounds. :class:`MetricsRequest` says which metrics window and
tolerances apply. :func:`record_params` and :func:`metrics_params` check every array that
reaches C (shape, dtype, contiguity or strides) and fill :class:`~.layout.Params`.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ShapeError
from . import layout
from .lanes import pairwise_schedule
from .native import c_array, strided_rows

SIGNALS = ("ystar", "v", "Delta", "g")


@dataclass(frozen=True, eq=False)
class Windows:
    """A signal whose row r is the window ``data[offsets[r] : offsets[r] + T + 1]`` of one array.

    A campaign's PRBS: every run reads the same period from its own start, so nothing of
    size B x T is stored.

    Attributes
    ----------
    data : numpy.ndarray
        1-D float64, C-contiguous.
    offsets : numpy.ndarray
        (B,) int64, where each row starts.
    """

    data: np.ndarray
    offsets: np.ndarray

    def rows(self, T: int) -> np.ndarray:
        """The (B, T + 1) rows as an array (a copy).

        Parameters
        ----------
        T : int
            The horizon.

        Returns
        -------
        numpy.ndarray
            Row r = the window at ``offsets[r]``.
        """
        return np.lib.stride_tricks.sliding_window_view(self.data, T + 1)[self.offsets]


def signal_rows(signal, B: int, T: int) -> np.ndarray:
    """A signal of :class:`BatchInputs` as a (B, T + 1) array (a view where it can be).

    Parameters
    ----------
    signal : numpy.ndarray or Windows
        The signal.
    B, T : int
        Runs and horizon.

    Returns
    -------
    numpy.ndarray
        (B, T + 1).
    """
    if isinstance(signal, Windows):
        return signal.rows(T)
    return np.broadcast_to(signal, (B, T + 1))


@dataclass(frozen=True, eq=False)
class BatchInputs:
    """The signals, initial states and bounds of B runs of T steps (what the driver reads).

    Attributes
    ----------
    B, T : int
        Runs and horizon.
    signals : dict of str to numpy.ndarray or Windows
        ``ystar, v, Delta, g``, each (1, T + 1) (shared) or (B, T + 1), float64, any
        non-negative strides, or :class:`Windows` of one array.
    initials : numpy.ndarray
        (1, NE) or (B, NE) initial states, C-contiguous.
    x0 : numpy.ndarray
        (1, N) or (B, N) initial past outputs, C-contiguous.
    true_vectors : numpy.ndarray or None
        (1, d + 3) or (B, d + 3) true [theta, b, D, eps] per run (V (26) and the true
        tail ratio), or None when the bounds are unknown.
    """

    B: int
    T: int
    signals: dict
    initials: np.ndarray
    x0: np.ndarray
    true_vectors: np.ndarray | None = None


@dataclass(frozen=True)
class MetricsRequest:
    """The options of the streamed metrics (see :mod:`symadapt._compiled.reference`).

    Attributes
    ----------
    tail : float
        The fraction of the horizon the tail metrics cover, in (0, 1].
    V_rtol, V_atol : float
        V_t counts as an increase when V_t > V_{t-1} (1 + V_rtol) + V_atol.
    sample_times : tuple of int
        Times at which y, u and the estimate are kept (sorted, within 0..T).
    """

    tail: float = 0.2
    V_rtol: float = 0.0
    V_atol: float = 0.0
    sample_times: tuple = ()

    def tail_start(self, T: int) -> int:
        """The first step of the tail: k0 = T + 1 - max(1, ceil(tail T)).

        The tail is the last max(1, ceil(tail T)) samples of t = 0..T, so t = k0..T, never
        t = 0 (the tail of T = 1000 with tail = 0.2 is t = 801..1000).

        Parameters
        ----------
        T : int
            The horizon.

        Returns
        -------
        int
            k0, 1 <= k0 <= T.
        """
        return T + 1 - max(1, math.ceil(self.tail * T))


def _common(lib, inputs: BatchInputs, params: layout.Params) -> None:
    B, T = inputs.B, inputs.T
    NE, NX = lib.n_estimate, lib.n_x
    params.int("T", T)
    params.int("NE", NE)
    params.int("NX", NX)
    init = c_array("initials", inputs.initials, (inputs.initials.shape[0], NE))
    x0 = c_array("x0", inputs.x0, (inputs.x0.shape[0], NX))
    for name, arr in (("initials", init), ("x0", x0)):
        if arr.shape[0] not in (1, B):
            raise ShapeError(name, f"1 or {B} rows", f"{arr.shape[0]} rows")
    params.ptr("est0", init)
    params.int("est0_rs", NE if init.shape[0] > 1 else 0)
    params.ptr("x0", x0)
    params.int("x0_rs", NX if x0.shape[0] > 1 else 0)
    for name in SIGNALS:
        sig = inputs.signals[name]
        if isinstance(sig, Windows):
            if not isinstance(sig.data, np.ndarray) or sig.data.ndim != 1:
                raise ShapeError(f"{name}.data", "a 1-D float64 array", type(sig.data).__name__)
            data = c_array(f"{name}.data", sig.data, sig.data.shape)
            off = c_array(f"{name}.offsets", sig.offsets, (B,), np.int64)
            if B and (off.min() < 0 or off.max() + T + 1 > data.shape[0]):
                raise ShapeError(f"{name}.offsets", f"windows of T + 1 = {T + 1} values inside data of length "
                                 f"{data.shape[0]}", f"offsets in [{off.min()}, {off.max()}]")
            params.ptr(name, data)
            params.ptr(f"{name}_off", off)
            params.int(f"{name}_rs", 0)
            params.int(f"{name}_ts", 1)
            continue
        arr, rs, ts = strided_rows(name, sig, (1, B), T + 1)
        params.ptr(name, arr)
        params.int(f"{name}_rs", rs)
        params.int(f"{name}_ts", ts)


def record_params(lib, inputs: BatchInputs, channels: dict, diverged: np.ndarray) -> layout.Params:
    """The parameters of a record call: the arrays to write, by channel.

    Parameters
    ----------
    lib : symadapt._compiled.native.LaneLibrary
        The library.
    inputs : BatchInputs
        The batch.
    channels : dict
        Channel name (:data:`~.layout.CHANNELS` or ``estimate_k``) -> (array, offset, row
        stride, time stride) in elements: entry (run, t) is ``array.flat[offset + run*rs +
        t*ts]`` for every run and t = 0..T. Channels not given are not written.
    diverged : numpy.ndarray
        (B,) int64, written.

    Returns
    -------
    Params
        The filled parameters.

    Raises
    ------
    ShapeError, ParameterTypeError
        An array of the wrong shape, dtype or layout (or too small for its strides).
    """
    params = layout.Params()
    _common(lib, inputs, params)
    params.int("mode", layout.MODE_RECORD)
    B, T, NE = inputs.B, inputs.T, lib.n_estimate
    names = list(layout.CHANNELS) + [f"estimate_{k}" for k in range(NE)]
    base = (ctypes.c_void_p * len(names))()
    rs = np.zeros(len(names), dtype=np.int64)
    ts = np.zeros(len(names), dtype=np.int64)
    for i, name in enumerate(names):
        if name not in channels:
            continue
        arr, offset, r, s = channels[name]
        if not isinstance(arr, np.ndarray) or arr.dtype != np.float64 or not arr.flags.writeable \
                or not arr.flags.c_contiguous or not arr.flags.aligned:
            raise ShapeError("out", f"a writeable C-contiguous float64 array for {name}", type(arr).__name__)
        if min(offset, r, s) < 0 or offset + (B - 1) * r + T * s >= arr.size:
            raise ShapeError("out", f"room for {B} runs of T + 1 = {T + 1} values of {name}", f"shape {arr.shape}")
        base[i] = arr.ctypes.data + arr.itemsize * offset
        params._keep.append(arr)
        rs[i], ts[i] = r, s
    params.ptr("ch", base)
    params.ptr("ch_rs", rs)
    params.ptr("ch_ts", ts)
    params.ptr("diverged", c_array("diverged", diverged, (B,), np.int64, writable=True))
    return params


def empty_metrics(B: int, NE: int, bounds: bool, samples: int) -> dict:
    """Uninitialized metric outputs of B runs.

    Parameters
    ----------
    B, NE : int
        Runs and state length.
    bounds : bool
        Whether the true bounds are known (``tail_ratio_true``, ``V_increases``,
        ``max_V_increase`` exist).
    samples : int
        Sample times.

    Returns
    -------
    dict
        One array per name of :data:`~.layout.METRIC_OUTPUTS` (None for the ones that need
        the bounds when they are unknown), ``diverged`` and, with samples, ``sample_y``,
        ``sample_u`` (B, P) and ``sample_estimate`` (B, P, NE).
    """
    out = {}
    for k in layout.METRIC_OUTPUTS:
        if k in ("tail_ratio_true", "V_increases", "max_V_increase") and not bounds:
            out[k] = None
        elif k == "final_estimate":
            out[k] = np.empty((B, NE))
        else:
            out[k] = np.empty(B, dtype=np.int64 if k in layout.INT_METRICS else np.float64)
    out["diverged"] = np.empty(B, dtype=np.int64)
    if samples:
        out.update(sample_y=np.empty((B, samples)), sample_u=np.empty((B, samples)),
                   sample_estimate=np.empty((B, samples, NE)))
    return out


def metrics_params(lib, inputs: BatchInputs, request: MetricsRequest, true_param: np.ndarray,
                   out: dict) -> layout.Params:
    """The parameters of a metrics call.

    Parameters
    ----------
    lib : symadapt._compiled.native.LaneLibrary
        The library.
    inputs : BatchInputs
        The batch.
    request : MetricsRequest
        The window, tolerances and sample times.
    true_param : numpy.ndarray
        (d + 1,) the plant's true [theta, b] (the parameter error).
    out : dict
        The outputs, as from :func:`empty_metrics` (checked here).

    Returns
    -------
    Params
        The filled parameters.

    Raises
    ------
    ShapeError, ParameterTypeError
        An output or input array of the wrong shape, dtype or layout.
    """
    params = layout.Params()
    _common(lib, inputs, params)
    params.int("mode", layout.MODE_METRICS)
    B, T, NE, d = inputs.B, inputs.T, lib.n_estimate, lib.d
    params.int("k0", request.tail_start(T))
    params.double("v_rtol", request.V_rtol)
    params.double("v_atol", request.V_atol)
    tv = inputs.true_vectors
    bounds = tv is not None
    params.int("has_true", int(bounds))
    if bounds:
        tv = c_array("true_vectors", tv, (tv.shape[0], d + 3))
        params.ptr("true_vec", tv)
        params.int("true_rs", d + 3 if tv.shape[0] > 1 else 0)
    params.ptr("true_param", c_array("true_param", true_param, (d + 1,)))
    for k in layout.METRIC_OUTPUTS:
        arr = out.get(k)
        needs_bounds = k in ("tail_ratio_true", "V_increases", "max_V_increase")
        if arr is None and needs_bounds and not bounds:
            continue
        shape = (B, NE) if k == "final_estimate" else (B,)
        dtype = np.int64 if k in layout.INT_METRICS else np.float64
        params.ptr(f"m_{k}", c_array(f"out.{k}", arr, shape, dtype, writable=True))
    params.ptr("diverged", c_array("out.diverged_at", out["diverged"], (B,), np.int64, writable=True))
    P = len(request.sample_times)
    params.int("n_samples", P)
    times = np.ascontiguousarray(request.sample_times, dtype=np.int64)
    params.ptr("sample_t", times)
    if P:
        params.ptr("s_y", c_array("out.samples['y']", out["sample_y"], (B, P), writable=True))
        params.ptr("s_u", c_array("out.samples['u']", out["sample_u"], (B, P), writable=True))
        params.ptr("s_est", c_array("out.samples['estimate']", out["sample_estimate"], (B, P, NE), writable=True))
    leaves, combine = pairwise_schedule(T)
    params.ptr("leaf_len", np.array(leaves + [0], dtype=np.int64))
    params.ptr("leaf_comb", np.array(combine + [0], dtype=np.int64))
    params.int("n_leaves", len(leaves))
    return params
