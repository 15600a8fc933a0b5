"""Per-call overhead of the online controller (AdaptiveController.step), CasADi and C backends.

Measured in one run, on the Section 5 controller fed the outputs of a simulated run (so the
dead zone is visited on both sides, as in a real loop):
  - ``AdaptiveController.step``, backend CASADI: input checks, CasADi's evaluation of the
    controller's step Function through ``Function.buffer``, the history row;
  - ``AdaptiveController.step``, backend C: the same around the generated C (symadapt.codegen,
    What.CONTROLLER) called through ctypes;
  - the pieces: the step Function called the plain way (``F(estimate, x, u, y, g, ystar)``,
    numpy in, DM out, what ``simulate`` does per step), its ``Function.buffer`` evaluation alone,
    and the ctypes call of ``NAME_step`` alone.
Both backends' u and estimates are checked equal to the run's (bit for bit) before timing.
Prints a table and writes build/bench/controller.{csv,json}.
"""

from __future__ import annotations

import argparse
import csv
import ctypes
import json
import time
from pathlib import Path

import numpy as np

import symadapt as sa
from symadapt import _ccontroller
from symadapt.controller import Controller

OUT = Path("build/bench")


def _per_call(fn, n: int, repeat: int) -> float:
    """Best of ``repeat`` of the mean seconds per call over n calls of ``fn(k)``."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for k in range(n):
            fn(k)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def main(argv=None) -> int:
    """Run the benchmark.

    Parameters
    ----------
    argv : list of str, optional
        ``--calls N`` (per measurement, default 20000), ``--repeat R`` (default 5).

    Returns
    -------
    int
        0, or 1 when a backend did not reproduce the simulated run.
    """
    ap = argparse.ArgumentParser(prog="python -m benchmarks controller")
    ap.add_argument("--calls", type=int, default=20_000, help="calls per measurement (default 20000)")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions, the best is kept (default 5)")
    args = ap.parse_args(argv or [])
    ex = sa.paper_example(seed=0, steps=1000)
    run = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    data = list(zip(run.y.tolist(), run.ystar_next.tolist(), run.g.tolist()))
    T = len(data)
    rows, ok = [], True

    def add(method, seconds, note=""):
        rows.append({"method": method, "us_per_call": seconds * 1e6, "calls_per_s": 1.0 / seconds, "note": note})

    for backend in sa.ControllerBackend:
        ctrl = sa.AdaptiveController(ex.plant.basis, ex.law, ex.initial, backend=backend)
        u = np.array([ctrl.step(*row) for row in data])
        same = np.array_equal(u, run.u) and np.array_equal(ctrl.history().estimate, run.estimate)
        ok &= same

        def call(k, ctrl=ctrl):
            if k % T == 0:
                ctrl.reset()
            ctrl.step(*data[k % T])

        add(f"AdaptiveController.step, backend {backend.name}", _per_call(call, args.calls, args.repeat),
            "equal to simulate" if same else "DIFFERS from simulate")

    ctrl = Controller(ex.plant.basis, ex.law)
    F = ctrl.step_function
    est, x = np.array(ex.initial, dtype=float), np.zeros(1)
    add("step Function, plain call (numpy in, DM out)",
        _per_call(lambda k: F(est, x, 0.1, data[k % T][0], data[k % T][2], data[k % T][1]), args.calls // 4,
                  args.repeat), "what simulate does per step")
    buf, f_eval = F.buffer()
    bufs = [np.zeros(F.nnz_in(i)) for i in range(F.n_in())] + [np.zeros(F.nnz_out(i)) for i in range(F.n_out())]
    for i in range(F.n_in()):
        buf.set_arg(i, memoryview(bufs[i]))
    for i in range(F.n_out()):
        buf.set_res(i, memoryview(bufs[F.n_in() + i]))
    bufs[0][:] = est
    add("step Function, Function.buffer evaluation alone", _per_call(lambda k: f_eval(), args.calls, args.repeat))
    lib = _ccontroller.load(ctrl)
    state = np.concatenate([est, x, [0.1]])
    nxt = np.zeros_like(state)
    diag = _ccontroller.Diag()
    ps, pn, pd = state.ctypes.data, nxt.ctypes.data, ctypes.addressof(diag)
    add("generated C NAME_step, ctypes call alone",
        _per_call(lambda k: lib.step(ps, data[k % T][0], data[k % T][2], data[k % T][1], pn, pd), args.calls,
                  args.repeat), "the C itself: see bench_codegen (ns)")

    print(f"Section 5 controller, {T} recorded steps replayed; best of {args.repeat} x {args.calls} calls")
    print(f"{'method':52s} {'us/call':>9s} {'calls/s':>11s}")
    for r in rows:
        print(f"{r['method']:52s} {r['us_per_call']:9.2f} {r['calls_per_s']:11.3e}   {r['note']}")
    OUT.mkdir(parents=True, exist_ok=True)
    with (OUT / "controller.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (OUT / "controller.json").write_text(json.dumps(rows, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
