"""One progress line for long work (batch simulation, campaigns), thread-safe."""

from __future__ import annotations

import sys
import threading
import time

BAR_WIDTH = 30


class Progress:
    """A one-line progress bar written to a stream (stderr by default).

    Parameters
    ----------
    total : int
        Number of items of work (at least 1 is used).
    label : str
        Shown first on the line.
    unit : str
        What an item is ("runs", "tasks").
    per_item : float, optional
        Work per item (e.g. steps per run); with it the line shows a rate ``rate_unit``/s.
    rate_unit : str
        The unit of the rate.
    enabled : bool
        When False nothing is written (counts are still kept).
    stream : file-like, optional
        Where to write (default ``sys.stderr``).

    Notes
    -----
    The line (label, bar, done/total, elapsed time, estimated time left, and the rate with
    ``per_item``) is redrawn in place with a carriage return, once at construction and on
    every :meth:`add`; it ends with a newline once every item is done. :meth:`add` may be
    called from several threads.

    Examples
    --------
    >>> from symadapt._progress import Progress
    >>> bar = Progress(3, label="demo", unit="runs", enabled=False)
    >>> bar.add(2)
    >>> bar.done, bar.total
    (2, 3)
    """

    def __init__(self, total: int, *, label: str, unit: str, per_item: float | None = None,
                 rate_unit: str = "steps", enabled: bool = True, stream=None):
        self.total, self.label, self.unit = max(int(total), 1), label, unit
        self.per_item, self.rate_unit, self.enabled = per_item, rate_unit, enabled
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self._lock = threading.Lock()
        self._t0 = time.perf_counter()
        self._ended = False
        if enabled:
            self._write()

    def add(self, n: int = 1) -> None:
        """Count ``n`` more items done and redraw the line (when enabled).

        Parameters
        ----------
        n : int
            Number of items finished since the last call.
        """
        with self._lock:
            self.done += n
            if self.enabled:
                self._write()

    def _write(self) -> None:
        frac = min(1.0, self.done / self.total)
        elapsed = time.perf_counter() - self._t0
        eta = elapsed / frac - elapsed if frac > 0 else 0.0
        line = (f"\r{self.label} [{'#' * int(BAR_WIDTH * frac):<{BAR_WIDTH}}] {self.done}/{self.total} {self.unit}"
                f"  {elapsed:5.1f} s  eta {eta:5.1f} s")
        if self.per_item is not None:
            rate = self.done * self.per_item / max(1e-9, elapsed)
            line += f"  {rate:.3g} {self.rate_unit}/s"
        self.stream.write(line)
        if self.done >= self.total and not self._ended:
            self.stream.write("\n")
            self._ended = True
        self.stream.flush()
