"""Numeric evaluation of a CasADi Function on fixed float64 arrays, by name (the online objects' engine)."""

from __future__ import annotations

import casadi as cs
import numpy as np


class Evaluator:
    """Numeric evaluation of a CasADi Function on fixed float64 arrays, by name.

    ``args[name]`` and ``res[name]`` are arrays of the inputs' and outputs' sizes (those
    named in ``bind`` are the given arrays, e.g. views of a state buffer, the others are
    new); :meth:`evaluate` runs the Function on ``args`` into ``res`` through CasADi's
    ``Function.buffer`` (no conversion per call) or, on a CasADi without it, a plain call.
    """

    def __init__(self, fn: cs.Function, bind: dict | None = None):
        bind = bind or {}
        self.fn = fn
        self.args = {n: bind.get(n, np.zeros(fn.nnz_in(i))) for i, n in enumerate(fn.name_in())}
        self.res = {n: bind.get(n, np.zeros(fn.nnz_out(i))) for i, n in enumerate(fn.name_out())}
        self._eval = None
        if hasattr(fn, "buffer"):
            buf, self._eval = fn.buffer()
            for i, a in enumerate(self.args.values()):
                buf.set_arg(i, memoryview(a))
            for i, r in enumerate(self.res.values()):
                buf.set_res(i, memoryview(r))
            self._buffer = buf  # keeps the buffer alive with the arrays bound to it

    def evaluate(self) -> None:
        """Evaluate the Function on :attr:`args`, writing :attr:`res`."""
        if self._eval is not None:
            self._eval()
            return
        out = self.fn.call(dict(self.args))
        for k, r in self.res.items():
            r[:] = np.array(out[k]).ravel()
