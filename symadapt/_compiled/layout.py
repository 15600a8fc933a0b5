"""The parameter block of the lane driver: one list of names, read by Python and by C.

``symadapt_lanes(ip, dp, pp, r0, r1)`` (driver.c) takes three arrays: integers ``ip``
(int64), reals ``dp`` (float64) and pointers ``pp``. Their slots are named here; the
generator writes them as ``#define SA_I_<NAME> k`` (``SA_D_``, ``SA_P_``) before the driver,
and :class:`Params` fills them by name, so the two sides cannot disagree.

Record channels (``SA_P_CH``, strides ``SA_P_CH_RS`` / ``SA_P_CH_TS``): :data:`CHANNELS`,
then one channel per entry of the law's state (``estimate_k``). A channel is written at
``base[run*rs + t*ts]``; a NULL base is not recorded.
"""

from __future__ import annotations

import ctypes

import numpy as np

#: integer slots
INTS = ("T", "NE", "NX", "mode", "est0_rs", "x0_rs",
        "ystar_rs", "v_rs", "Delta_rs", "g_rs", "ystar_ts", "v_ts", "Delta_ts", "g_ts",
        "k0", "n_samples", "true_rs", "has_true", "n_leaves")
#: real slots
DOUBLES = ("v_rtol", "v_atol")
#: the per-run metric outputs streamed in metrics mode (float64 unless in :data:`INT_METRICS`)
METRIC_OUTPUTS = ("max_abs_e", "tail_max_abs_e", "min_abs_b", "max_abs_u", "max_abs_y", "final_estimate",
                  "n_active", "rms_e", "max_param_error", "max_norm", "tail_ratio", "tail_ratio_true",
                  "V_increases", "max_V_increase")
INT_METRICS = ("n_active", "V_increases")
#: pointer slots
POINTERS = ("est0", "x0", "ystar", "v", "Delta", "g", "ystar_off", "v_off", "Delta_off", "g_off", "diverged", "ch",
            "ch_rs", "ch_ts",
            *(f"m_{k}" for k in METRIC_OUTPUTS),
            "true_vec", "true_param", "sample_t", "s_y", "s_u", "s_est", "leaf_len", "leaf_comb")
#: record channels before the state entries (the diagnostics of a step, y and u)
CHANNELS = ("y", "u", "gamma", "ebar", "f0", "D0", "active")
#: modes of the driver
MODE_RECORD, MODE_METRICS = 0, 1


def defines() -> str:
    """The ``#define``\\ s of every slot (for the generated source).

    Returns
    -------
    str
        C preprocessor lines.
    """
    lines = [f"#define SA_I_{n.upper()} {k}" for k, n in enumerate(INTS)]
    lines += [f"#define SA_D_{n.upper()} {k}" for k, n in enumerate(DOUBLES)]
    lines += [f"#define SA_P_{n.upper()} {k}" for k, n in enumerate(POINTERS)]
    lines += [f"#define SA_MODE_RECORD {MODE_RECORD}", f"#define SA_MODE_METRICS {MODE_METRICS}",
              f"#define SA_NCH0 {len(CHANNELS)}"]
    return "\n".join(lines) + "\n"


class Params:
    """The three parameter arrays of one call, filled by slot name.

    Arrays given to :meth:`ptr` are kept referenced by this object for as long as it lives
    (the C side reads them through raw addresses).
    """

    def __init__(self):
        self.ints = np.zeros(len(INTS), dtype=np.int64)
        self.doubles = np.zeros(len(DOUBLES))
        self.pointers = (ctypes.c_void_p * len(POINTERS))()
        self._keep: list = []

    def int(self, name: str, value: int) -> None:
        """Set integer slot ``name``."""
        self.ints[INTS.index(name)] = int(value)

    def double(self, name: str, value: float) -> None:
        """Set real slot ``name``."""
        self.doubles[DOUBLES.index(name)] = float(value)

    def ptr(self, name: str, array) -> None:
        """Point slot ``name`` at ``array`` (a checked numpy array, a ctypes array, or None = NULL)."""
        if array is None:
            self.pointers[POINTERS.index(name)] = None
            return
        self._keep.append(array)
        addr = array.ctypes.data if isinstance(array, np.ndarray) else ctypes.addressof(array)
        self.pointers[POINTERS.index(name)] = addr
