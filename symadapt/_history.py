"""The record of an online object's calls: a ring of the last rows, or every row, or none.

:class:`AdaptiveController` and :class:`AdaptiveEstimator` keep one row per call (the
measurement, the inputs, the diagnostics and the estimate). The record is bounded by default,
so a controller stepped for days holds a fixed amount of memory: ``history=K`` keeps the last
K calls in preallocated arrays, ``"all"`` keeps every call (arrays that double when full) and
``None`` keeps none.
"""

from __future__ import annotations

import numpy as np

from .errors import ParameterTypeError, ValidationError

#: rows kept by default (about (10 + n_estimate) x 8 bytes each)
DEFAULT_HISTORY = 10_000


def history_capacity(history) -> int | None:
    """Check ``history``: None (no record), a positive int (the last K calls) or ``"all"``.

    Returns
    -------
    int or None
        K, -1 for every call, 0 for none.

    Raises
    ------
    ParameterTypeError, ValidationError
        Anything else.
    """
    if history is None:
        return 0
    if isinstance(history, str):
        if history == "all":
            return -1
        raise ValidationError("history", "None, a positive number of calls or 'all'", history)
    if isinstance(history, (bool, np.bool_)) or not isinstance(history, (int, np.integer)):
        raise ParameterTypeError("history", "None, a positive number of calls or 'all'", history)
    if history < 1:
        raise ValidationError("history", "None, a positive number of calls or 'all'", history)
    return int(history)


class History:
    """Rows of ``n_cols`` floats and an estimate of ``n_est`` floats per call, time-stamped.

    Parameters
    ----------
    n_cols, n_est : int
        Columns of a row; length of the estimate.
    capacity : int
        From :func:`history_capacity`: K > 0 keeps the last K rows, -1 every row, 0 none.
    """

    def __init__(self, n_cols: int, n_est: int, capacity: int):
        self.n_cols, self.n_est, self.capacity = n_cols, n_est, capacity
        self.clear()

    def clear(self) -> None:
        """Forget every row."""
        size = self.capacity if self.capacity > 0 else (16 if self.capacity < 0 else 0)
        self._rows = np.empty((size, self.n_cols))
        self._est = np.empty((size, self.n_est))
        self._count = 0  # rows appended so far

    def append(self, row, estimate) -> None:
        """Add a row (a sequence of ``n_cols`` floats) and its estimate (copied)."""
        if self.capacity == 0:
            self._count += 1
            return
        if self.capacity < 0 and self._count == self._rows.shape[0]:
            self._rows = np.concatenate([self._rows, np.empty_like(self._rows)])
            self._est = np.concatenate([self._est, np.empty_like(self._est)])
        k = self._count % self._rows.shape[0]
        self._rows[k] = row
        self._est[k] = estimate
        self._count += 1

    def set_last(self, col: int, value: float) -> None:
        """Overwrite column ``col`` of the newest row (a value known only after its call)."""
        if self.capacity != 0 and self._count:
            self._rows[(self._count - 1) % self._rows.shape[0], col] = value

    @property
    def kept(self) -> int:
        """Rows held now."""
        if self.capacity < 0:
            return self._count
        return min(self._count, self.capacity)

    def arrays(self) -> tuple[int, np.ndarray, np.ndarray]:
        """(index of the first row kept, rows (n, n_cols), estimates (n, n_est)), oldest first; copies."""
        n = self.kept
        first = self._count - n
        if self.capacity <= 0 or self._count <= self._rows.shape[0]:
            return first, self._rows[:n].copy(), self._est[:n].copy()
        k = self._count % self._rows.shape[0]
        order = np.r_[k:self._rows.shape[0], 0:k]
        return first, self._rows[order], self._est[order]
