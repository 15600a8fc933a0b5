"""z3's limits: a deterministic resource limit per query, a stall guard, a wall-clock guard.

A query's budget is given in nominal milliseconds (the ``timeout_ms`` of every check). z3 is
stopped by its resource limit, rlimit = :data:`RLIMIT_PER_MS` x budget, which counts the
solver's own steps: the same query gets the same verdict on any machine at any load. A
strategy stuck in a phase z3 does not count is stopped by the stall guard (CPU seconds of its
thread, :data:`STALL_UNITS_PER_CPU_S`, :func:`check`); the wall clock (:data:`WALL_GUARD_S`)
only stops a query that hangs. Why a query stopped undecided is recorded per thread, so a
row can say which limit stopped it (:func:`take_stops`).
"""

from __future__ import annotations

import os
import threading
import time

# A query's budget, in nominal milliseconds (the ``timeout_ms`` of every check). z3 is stopped
# by its deterministic resource limit, rlimit = RLIMIT_PER_MS x budget, which counts the
# solver's own steps: the same query gets the same verdict on any machine at any load. A
# query that reaches it makes the claim INCONCLUSIVE, and the row says so.
QUERY_TIMEOUT_MS = 8000
#: z3 resource units per nominal millisecond (measured: 0.9 to 6.7 million units per CPU
#: second over the checker's queries, median 3.6 million, z3 4.x on the development machine)
RLIMIT_PER_MS = 5000
#: the wall-clock guard of one query (seconds; environment ``SYMADAPT_Z3_WALL_S``,
#: ``symadapt check --timeout``): only a hang guard, far beyond any rlimit at any load
WALL_GUARD_S = 600.0


#: the stall guard: a strategy that has used more CPU seconds (of its own thread) than its
#: rlimit / STALL_UNITS_PER_CPU_S is stopped and the next one tries. nlsat has phases that do
#: not count resources (measured: a query of the nominal-with-rho mutant held at 2.6 million
#: units for minutes, while the same query with another seed is decided in 1 s). A strategy
#: that counts its work runs at 0.9 to 6.7 million units per CPU second, so the guard stops
#: only one that has stalled; it reads CPU time, not the wall clock, so another process's load
#: does not bring it closer.
STALL_UNITS_PER_CPU_S = 500_000
#: the stall guard is never below this many CPU seconds (a small rlimit is reached first)
STALL_MIN_CPU_S = 2.0


def rlimit(budget_ms: int) -> int:
    """z3's resource limit for a query with the budget ``budget_ms`` (:data:`RLIMIT_PER_MS` x budget)."""
    return int(budget_ms) * RLIMIT_PER_MS


def wall_guard_s() -> float:
    """The wall-clock guard in force (``SYMADAPT_Z3_WALL_S`` or :data:`WALL_GUARD_S`)."""
    try:
        return float(os.environ.get("SYMADAPT_Z3_WALL_S", WALL_GUARD_S))
    except ValueError:
        return WALL_GUARD_S


def limit(solver, budget_ms: int) -> None:
    """Set the deterministic resource limit of ``budget_ms`` and the wall-clock guard on a z3 solver."""
    solver.set("rlimit", rlimit(budget_ms))
    solver.set("timeout", int(wall_guard_s() * 1000))


def stall_guard_s(budget_ms: int) -> float:
    """The stall guard of a query with the budget ``budget_ms``, in CPU seconds of its thread."""
    return max(rlimit(budget_ms) / STALL_UNITS_PER_CPU_S, STALL_MIN_CPU_S)


def check(solver, budget_ms: int):
    """``solver.check()``, stopped by the stall guard (:data:`STALL_UNITS_PER_CPU_S`) if its
    thread's CPU time passes :func:`stall_guard_s` (``budget_ms``): a watcher thread reads
    that clock and interrupts z3 (which runs without the GIL).

    Returns
    -------
    z3 result
        sat, unsat or unknown (a stall stop is recorded as such by :func:`stopped`).
    """
    clock = time.pthread_getcpuclockid(threading.get_ident())
    start, cap = time.clock_gettime(clock), stall_guard_s(budget_ms)
    done, fired = threading.Event(), []

    def watch():
        while not done.wait(0.05):
            if time.clock_gettime(clock) - start > cap:
                fired.append(True)
                solver.ctx.interrupt()
                return

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        result = solver.check()
    finally:
        done.set()
        watcher.join()
    solver._symadapt_stalled = bool(fired)
    return result


def used(solver) -> int:
    """The resource units ``solver`` has spent (z3's "rlimit count"; 0 before a check)."""
    stats = solver.statistics()
    return int(stats.get_key_value("rlimit count")) if "rlimit count" in stats.keys() else 0


# why queries of this thread stopped undecided (read and cleared by run_claim)
_STOPS = threading.local()


def stopped(solver, budget_ms: int) -> None:
    """Record why ``solver`` answered unknown: its rlimit, the wall-clock guard or z3 itself."""
    why = solver.reason_unknown()
    # a tactic's solver says "canceled" for its rlimit too: the count tells the two apart
    if "resource" in why or "rlimit" in why or used(solver) >= rlimit(budget_ms):
        text = f"rlimit {rlimit(budget_ms)} reached"
    elif getattr(solver, "_symadapt_stalled", False):
        text = f"stall guard {stall_guard_s(budget_ms):g} s of CPU reached at {used(solver)} units"
    elif "timeout" in why or "canceled" in why:
        text = f"wall-clock guard {wall_guard_s():g} s reached"
    else:
        text = f"z3: {why}"
    if not hasattr(_STOPS, "reasons"):
        _STOPS.reasons = []
    _STOPS.reasons.append(text)


def take_stops() -> list[str]:
    """The reasons recorded since the last call (distinct, in order), cleared."""
    out = list(dict.fromkeys(getattr(_STOPS, "reasons", [])))
    _STOPS.reasons = []
    return out
