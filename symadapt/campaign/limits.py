"""The size limits of a campaign, checked while its configuration is read (before anything runs).

A configuration beyond one of these is rejected with a
:class:`~symadapt.campaign.config.ConfigError` naming the key and the limit (the numbers are
stated in docs/reliability.md):

- at most :data:`MAX_SCENARIOS` scenarios after the sweeps are expanded (counted before
  expanding: four 60-value sweep lists are refused at once, not built);
- at most :data:`MAX_CELLS` cells (plants x scenarios x laws);
- at most :data:`MAX_RUN_STEPS` simulated steps in all (cells x runs x steps);
- at most :data:`MAX_RESULT_BYTES` of per-run results held in memory (cells x runs x
  (metrics + 2 trace points));
- at most :data:`MAX_TASK_BYTES` of signals per task (chunk_size x (steps + 1) doubles of
  every signal);
- seeds below 2**63, bounds and set-points of magnitude at most :data:`MAX_MAGNITUDE` (so
  that D g_t, squared norms and errors stay finite in double precision).
"""

from __future__ import annotations

#: scenarios of a campaign after its sweeps are expanded
MAX_SCENARIOS = 10_000
#: plants x scenarios x laws
MAX_CELLS = 100_000
#: cells x runs x steps: about an hour of one core at 3e7 steps/s
MAX_RUN_STEPS = 10**11
#: bytes of per-run metrics and traces the result holds
MAX_RESULT_BYTES = 2 * 1024**3
#: bytes of the signals of one task
MAX_TASK_BYTES = 1024**3
#: largest seed (NumPy's SeedSequence takes any integer; 64-bit keeps files and logs sane)
MAX_SEED = 2**63 - 1
#: largest magnitude of a bound (amplitude, delta_max, G), a set-point or an initial estimate
MAX_MAGNITUDE = 1e100
#: signal arrays of a task (ystar, v, Delta, g and the work of the generator), doubles each step
_SIGNALS_PER_STEP = 8
#: doubles per run the result keeps besides the traces (the metrics and the run's indices)
_PER_RUN = 16


def size_problem(runs: int, steps: int, chunk_size: int, trace_points: int, cells: int) -> tuple | None:
    """Which size limit a campaign breaks, as (key, expected, received), or None.

    Parameters
    ----------
    runs, steps, chunk_size, trace_points : int
        The campaign's settings.
    cells : int
        Plants x scenarios x laws.

    Returns
    -------
    tuple of (str, str, str) or None
        The arguments of a :class:`~symadapt.campaign.config.ConfigError`.
    """
    if cells > MAX_CELLS:
        return "config", f"at most {MAX_CELLS} cells (plants x scenarios x laws)", str(cells)
    if cells * runs * steps > MAX_RUN_STEPS:
        return "campaign.runs", f"cells x runs x steps at most {MAX_RUN_STEPS:.0e}", f"{cells} x {runs} x {steps}"
    per_run = 8 * (_PER_RUN + 2 * min(trace_points, steps + 1))
    if cells * runs * per_run > MAX_RESULT_BYTES:
        return ("campaign.runs", f"results of at most {MAX_RESULT_BYTES // 1024**3} GiB in memory "
                "(cells x runs x (16 + 2 trace_points) doubles)", f"{cells} x {runs} runs")
    chunk = min(chunk_size, runs)
    if chunk * (steps + 1) * 8 * _SIGNALS_PER_STEP > MAX_TASK_BYTES:
        return ("campaign.chunk_size", f"tasks of at most {MAX_TASK_BYTES // 1024**2} MiB of signals "
                "(chunk_size x (steps + 1) x 8 doubles)", f"{chunk} runs x {steps} steps")
    return None
