r"""Seeded scenario signals of a campaign: common random numbers for every law.

The random numbers of a run come from a counter-based stream: number j of run r of
scenario s is a pure function of (seed, s, r, j), the SplitMix64 output

.. math::

    z = \mathrm{mix64}(\mathrm{key}_s + (2^{32} r + j + 1) \cdot \mathtt{0x9E3779B97F4A7C15}), \qquad
    u = \lfloor z / 2^{11} \rfloor \, 2^{-53},

with :math:`\mathrm{key}_s` drawn once per scenario from ``SeedSequence([seed, s])`` (mix64 is SplitMix64's
finalizer). Number 0 picks the PRBS start state, numbers 1..T+1 are :math:`u_t = \delta_t / \delta_\mathrm{max}`
for t = 0..T, and :math:`\Delta_t = u_t (\delta_\mathrm{max} g_t)`. Every number of a task is computed at once,
in C (with numpy where no compiler works; no generator object per run), and whatever the
plant, law, executor, worker count or chunking, run r sees the same signals, so every law
sees the same signals and results do not depend on how runs are split. (Campaigns before
this stream used one ``SeedSequence([seed, s, r])`` generator per run: the same
distributions, other draws.)

:func:`campaign_inputs` gives a task's signals as the compiled loop reads them fastest
(the PRBS as windows into one repeated period, Delta time-major); :func:`build_scenario`
and :func:`build_scenarios` give the same numbers as :class:`~symadapt.Scenario` objects.
"""

from __future__ import annotations

import threading
from functools import lru_cache

import numpy as np

from .spec import ScenarioSpec

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1, _M2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_BLOCK = 32  # rows of numbers computed together


@lru_cache(maxsize=64)
def prbs_period(nbits: int) -> np.ndarray:
    """One period of the +-1 PRBS of an ``nbits`` LFSR (cached, read-only).

    Parameters
    ----------
    nbits : int
        The LFSR length (a key of :data:`symadapt.lfsr.LFSR_TAPS`).

    Returns
    -------
    numpy.ndarray
        The 2^nbits - 1 values +-1, from the LFSR state 1.

    Raises
    ------
    ValidationError
        ``nbits`` has no tap table.
    """
    from ..lfsr import lfsr_bits, lfsr_period

    n = lfsr_period(nbits)
    period = 2.0 * lfsr_bits(nbits, n).astype(float) - 1.0
    period.setflags(write=False)
    return period


@lru_cache(maxsize=256)
def _deterministic_signals(spec: ScenarioSpec, n: int):
    r""":math:`g_t = |G \sin(\omega t)|` and the set-point schedule: the same for every run."""
    from ..signals import piecewise

    g = np.abs(spec.G * np.sin(spec.omega * np.arange(n)))
    ystar = piecewise(n, [p for p in spec.setpoints if p[0] < n])
    g.setflags(write=False)
    ystar.setflags(write=False)
    return g, ystar


@lru_cache(maxsize=256)
def stream_key(seed: int, scenario_index: int) -> int:
    """The 64-bit key of a scenario's stream, from ``SeedSequence([seed, scenario_index])``.

    Parameters
    ----------
    seed : int
        The campaign's root seed.
    scenario_index : int
        The scenario's index.

    Returns
    -------
    int
        The key.
    """
    return int(np.random.SeedSequence([seed, scenario_index]).generate_state(1, np.uint64)[0])


def uniforms(key: int, runs: np.ndarray, j0: int, j1: int, out: np.ndarray | None = None,
             scale: np.ndarray | None = None) -> np.ndarray:
    """Numbers j0..j1-1 in [0, 1) of the streams of ``runs``, time-major (times ``scale``).

    Computed in C where a compiler works (:mod:`symadapt._compiled.streams`), else with
    numpy; the same numbers bit for bit.

    Parameters
    ----------
    key : int
        :func:`stream_key` of the scenario.
    runs : numpy.ndarray
        The run numbers (non-negative, < 2^32).
    j0, j1 : int
        The numbers wanted (0 <= j0 <= j1 < 2^32).
    out : numpy.ndarray, optional
        A C-contiguous (j1 - j0, len(runs)) float64 array to fill.
    scale : numpy.ndarray, optional
        (j1 - j0,) float64: row j - j0 is multiplied by ``scale[j - j0]`` (one rounding).

    Returns
    -------
    numpy.ndarray
        (j1 - j0, len(runs)) float64: entry [j - j0, i] is number j of run ``runs[i]``
        (times ``scale[j - j0]``).
    """
    from .._compiled import streams

    runs = np.asarray(runs, dtype=np.uint64)
    if out is None:
        out = np.empty((j1 - j0, runs.shape[0]))
    lib = streams.library()
    if lib is not None:
        return lib.splitmix_uniforms(key, runs, j0, j1, out, scale)
    _numpy_uniforms(key, runs, j0, j1, out)
    if scale is not None:
        out *= np.asarray(scale, dtype=np.float64)[:, None]
    return out


def _numpy_uniforms(key, runs, j0, j1, out):
    """:func:`uniforms` with numpy (no compiler): the SplitMix64 outputs in blocks of rows."""
    with np.errstate(over="ignore"):
        base = (np.uint64(key) + _GOLDEN) + (runs << np.uint64(32)) * _GOLDEN  # the Weyl sequence at j = 0
        step = np.arange(j0, j1, dtype=np.uint64)[:, None] * _GOLDEN
        for a in range(0, j1 - j0, _BLOCK):  # blocks of rows that stay in cache through the passes
            z = step[a: a + _BLOCK] + base[None, :]
            z ^= z >> _S30
            z *= _M1
            z ^= z >> _S27
            z *= _M2
            z ^= z >> _S31
            z >>= _S11
            np.multiply(z, 2.0 ** -53, out=out[a: a + _BLOCK], casting="unsafe")
    return out


def _random_signals(spec: ScenarioSpec, n: int, seed: int, scenario_index: int, runs: np.ndarray, g: np.ndarray,
                    out: np.ndarray | None = None):
    r"""The PRBS start of each run and :math:`\Delta_t = u_t (\delta_\mathrm{max} g_t)` (n, R) time-major (into
    ``out``)."""
    key = stream_key(seed, scenario_index)
    period = prbs_period(spec.prbs_bits)
    P = period.shape[0]
    start = (uniforms(key, runs, 0, 1)[0] * P).astype(np.int64)
    Delta = uniforms(key, runs, 1, n + 1, out=out, scale=spec.delta_max * g)
    return start, Delta


_WORK = threading.local()


def _work_buffer(n: int, R: int) -> np.ndarray:
    """This thread's (n, R) buffer for a task's Delta, kept for its next task of the same shape."""
    buf = getattr(_WORK, "delta", None)
    if buf is None or buf.shape != (n, R):
        buf = _WORK.delta = np.empty((n, R))
    return buf


@lru_cache(maxsize=64)
def _prbs_windows(nbits: int, amplitude: float, n: int) -> np.ndarray:
    """amplitude x the PRBS period repeated to P + n values: the run starting at s reads [s, s + n)."""
    period = prbs_period(nbits)
    P = period.shape[0]
    ext = amplitude * np.concatenate([period, np.tile(period, -(-n // P))])[: P + n]
    ext.setflags(write=False)
    return ext


def campaign_inputs(spec: ScenarioSpec, steps: int, seed: int, scenario_index: int, r0: int, r1: int, initial,
                    true_vector, N: int = 1, *, reuse: bool = False):
    r"""The inputs of runs r0..r1-1 for the compiled loop: windows of one PRBS, time-major Delta.

    Parameters
    ----------
    spec : ScenarioSpec
        The scenario.
    steps : int
        The horizon.
    seed, scenario_index : int
        As for :func:`build_scenario`.
    r0, r1 : int
        The runs :math:`r_0 \le r < r_1`.
    initial : numpy.ndarray
        The initial state (n_estimate,).
    true_vector : numpy.ndarray
        The true :math:`[\theta, b, D, \varepsilon]` (d + 3,).
    N : int
        The plant's number of past outputs (:math:`x_0 = 0`).
    reuse : bool
        Write Delta into this thread's work buffer, which the thread's next call of the same
        shape overwrites (for a caller done with the inputs before its next call: a task).

    Returns
    -------
    symadapt._compiled.BatchInputs
        v as windows into one repeated PRBS period, Delta the transpose of a (T + 1, R)
        array (one contiguous row of runs per t), ystar and g one shared row.
    """
    from .._compiled import BatchInputs, Windows

    n = steps + 1
    g, ystar = _deterministic_signals(spec, n)
    start, Delta = _random_signals(spec, n, seed, scenario_index, np.arange(r0, r1), g,
                                   out=_work_buffer(n, r1 - r0) if reuse else None)
    v = Windows(_prbs_windows(spec.prbs_bits, spec.amplitude, n), start)
    return BatchInputs(B=r1 - r0, T=steps, signals={"ystar": ystar[None, :], "v": v, "Delta": Delta.T,
                                                     "g": g[None, :]},
                       initials=np.ascontiguousarray(np.atleast_2d(initial), dtype=float), x0=np.zeros((1, N)),
                       true_vectors=np.ascontiguousarray(np.atleast_2d(true_vector), dtype=float))


def build_scenario(spec: ScenarioSpec, steps: int, seed: int, scenario_index: int, run: int):
    r"""The signals of one run of a scenario (Section 5 construction).

    :math:`v_t` is a PRBS of :math:`\pm` amplitude (the LFSR sequence from a seeded start), :math:`\delta_t` uniform on
    :math:`[0, \delta_\mathrm{max}]`, :math:`g_t = |G \sin(\omega t)|`, :math:`\Delta_t = \delta_t g_t` (computed as
    :math:`u_t (\delta_\mathrm{max}
    g_t)` from the stream's :math:`u_t \in [0, 1)`).

    Parameters
    ----------
    spec : ScenarioSpec
        The scenario.
    steps : int
        The horizon (the signals have steps + 1 samples).
    seed : int
        The campaign's root seed.
    scenario_index : int
        The scenario's index in the campaign.
    run : int
        The run: its numbers are those of the counter-based stream (module docstring).

    Returns
    -------
    symadapt.Scenario
        The signals, with the true bounds :math:`\varepsilon` = amplitude, :math:`D` = delta_max.
    """
    from ..signals import Scenario

    b = build_scenarios(spec, steps, seed, scenario_index, run, run + 1)
    return Scenario(ystar=b.ystar[0], v=b.v[0], Delta=b.Delta[0], g=b.g[0], eps_bound=spec.amplitude,
                    D_bound=spec.delta_max, name=f"{spec.name}-run{run}")


def build_scenarios(spec: ScenarioSpec, steps: int, seed: int, scenario_index: int, r0: int, r1: int):
    r"""Runs r0..r1-1 of a scenario as one batch.

    Parameters
    ----------
    spec, steps, seed, scenario_index
        As :func:`build_scenario`.
    r0, r1 : int
        The runs :math:`r_0 \le r < r_1`.

    Returns
    -------
    symadapt.ScenarioBatch
        Row j equals ``build_scenario(spec, steps, seed, scenario_index, r0 + j)``, and the
        signals of :func:`campaign_inputs` for the same runs.
    """
    from ..signals import ScenarioBatch

    n = steps + 1
    B = r1 - r0
    g, ystar = _deterministic_signals(spec, n)
    start, Delta = _random_signals(spec, n, seed, scenario_index, np.arange(r0, r1), g)
    from .._compiled import Windows

    v = Windows(_prbs_windows(spec.prbs_bits, spec.amplitude, n), start).rows(steps)
    return ScenarioBatch(ystar=np.broadcast_to(ystar, (B, n)), v=v, Delta=Delta.T, g=np.broadcast_to(g, (B, n)),
                         eps_bound=spec.amplitude, D_bound=spec.delta_max)
