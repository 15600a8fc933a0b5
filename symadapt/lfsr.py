"""Maximal-length Fibonacci LFSRs: their taps, output bits, period, and the PRBS rows they give.

The n-bit register outputs its lowest bit, shifts right and feeds the XOR of its tap bits
into the highest bit; with the taps of :data:`LFSR_TAPS` it runs through all 2^n - 1
nonzero states. The bits are computed in blocks from the recurrence they satisfy
(:func:`lfsr_bits`), and many PRBS of one register are windows into its one cycle
(:func:`prbs_rows`); tests/test_streams.py compares both with the register stepped bit by
bit.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import _validate as val
from .errors import ValidationError

# Feedback taps (1-indexed bit positions, the highest being n) of maximal-length Fibonacci
# LFSRs: the register of n bits then runs through all 2^n - 1 nonzero states.
# tests/test_signals.py checks every period.
LFSR_TAPS: dict[int, tuple[int, ...]] = {
    2: (2, 1), 3: (3, 2), 4: (4, 3), 5: (5, 3), 6: (6, 5), 7: (7, 6), 8: (8, 6, 5, 4),
    9: (9, 5), 10: (10, 7), 11: (11, 9), 12: (12, 6, 4, 1), 13: (13, 4, 3, 1),
    14: (14, 5, 3, 1), 15: (15, 14), 16: (16, 15, 13, 4), 17: (17, 14), 18: (18, 11),
    19: (19, 6, 2, 1), 20: (20, 17),
}


def lfsr_bits(nbits: int, length: int, *, state: int = 1) -> np.ndarray:
    """``length`` output bits (0/1) of the n-bit maximal-length Fibonacci LFSR started at ``state``.

    Each step outputs the lowest bit of the register, then shifts it right and feeds the XOR
    of the tap bits of :data:`LFSR_TAPS` into the highest bit; the output repeats with
    period 2^n - 1.

    Parameters
    ----------
    nbits : int
        The register length n, a key of :data:`LFSR_TAPS` (2..20).
    length : int
        Number of bits to produce (>= 0).
    state : int
        The nonzero start state, 0 < state < 2^n.

    Returns
    -------
    numpy.ndarray
        The (length,) int8 array of 0/1 bits.

    Raises
    ------
    ParameterTypeError
        ``nbits`` or ``length`` is not an integer.
    ValidationError
        ``nbits < 2`` or without taps in :data:`LFSR_TAPS`, ``length < 0``, or ``state``
        is not an integer in (0, 2^n).

    Examples
    --------
    >>> from symadapt.lfsr import lfsr_bits
    >>> lfsr_bits(3, 8)
    array([1, 0, 0, 1, 0, 1, 1, 1], dtype=int8)
    """
    nbits = val.positive_int("nbits", nbits, minimum=2)
    if nbits not in LFSR_TAPS:
        raise ValidationError("nbits", f"one of {sorted(LFSR_TAPS)}", nbits)
    length = val.positive_int("length", length, minimum=0)
    mask = (1 << nbits) - 1
    if not isinstance(state, (int, np.integer)) or not (0 < state <= mask):
        raise ValidationError("state", f"a nonzero integer below 2^{nbits}", state)
    return _lfsr_sequence(nbits, int(state), length)


def _lfsr_sequence(nbits: int, state: int, length: int) -> np.ndarray:
    """The output bits b_0..b_{length-1} of :func:`lfsr_bits`, computed in blocks.

    Bit k of the state at step i is b_{i+k}, and the fed-back bit is b_{i+n}, so
    b_j = XOR over the taps of b_{j - tap} for j >= n. Squaring the recurrence's
    polynomial over GF(2) gives b_j = XOR of b_{j - 2^k tap} for j >= 2^k n, so a block
    of 2^k min(taps) bits depends only on bits already known: a few numpy operations
    per doubling of the block, the same bits as the register stepped one at a time.
    """
    taps = LFSR_TAPS[nbits]
    out = np.empty(max(length, nbits), dtype=np.int8)
    out[:nbits] = (state >> np.arange(nbits)) & 1
    j, k, lag = nbits, 0, min(taps)
    while j < length:
        while (2 << k) * nbits <= j:
            k += 1
        step = 1 << k
        m = min(step * lag, length - j)
        block = out[j - step * taps[0]: j - step * taps[0] + m].copy()
        for tap in taps[1:]:
            block ^= out[j - step * tap: j - step * tap + m]
        out[j: j + m] = block
        j += m
    return out[:length]


@lru_cache(maxsize=32)
def lfsr_cycle(nbits: int) -> tuple[np.ndarray, np.ndarray]:
    """One period of the n-bit LFSR of :func:`lfsr_bits` from state 1, and where each state is in it.

    The taps are maximal-length, so every nonzero state lies on this one cycle: the bits
    from state s are the period read cyclically from ``position[s]``.

    Parameters
    ----------
    nbits : int
        The register length n, a key of :data:`LFSR_TAPS`.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The (2^n - 1,) int8 bits from state 1 and the (2^n,) int64 positions (-1 for the
        state 0, which is not on the cycle); both read-only.

    Raises
    ------
    ValidationError
        ``nbits`` has no taps in :data:`LFSR_TAPS`.
    """
    if nbits not in LFSR_TAPS:
        raise ValidationError("nbits", f"one of {sorted(LFSR_TAPS)}", nbits)
    P = (1 << nbits) - 1
    bits = _lfsr_sequence(nbits, 1, P + nbits - 1)
    states = np.zeros(P, dtype=np.int64)
    for k in range(nbits):  # the state at step i holds b_i..b_{i+n-1}, lowest bit first
        states |= bits[k: k + P].astype(np.int64) << k
    position = np.full(P + 1, -1, dtype=np.int64)
    position[states] = np.arange(P)
    period = bits[:P].copy()
    period.setflags(write=False)
    position.setflags(write=False)
    return period, position


def prbs_rows(states, length: int, *, nbits: int = 10, amplitude: float = 1.0) -> np.ndarray:
    """Rows of +-amplitude, row i the PRBS of :func:`prbs` from the LFSR state ``states[i]``.

    Each row is a window into one period (:func:`lfsr_cycle`), so nothing is stepped per row.

    Parameters
    ----------
    states : array_like of int
        Nonzero start states below 2^n.
    length : int
        Samples per row (>= 0).
    nbits : int
        The LFSR length n, a key of :data:`LFSR_TAPS`.
    amplitude : float
        The amplitude.

    Returns
    -------
    numpy.ndarray
        The (len(states), length) float64 array; row i equals ``amplitude * (2 * lfsr_bits(nbits,
        length, state=states[i]) - 1)``.

    Raises
    ------
    ValidationError
        ``nbits`` without taps, or a state that is not a nonzero integer below 2^n.
    """
    period, position = lfsr_cycle(nbits)
    states = np.asarray(states, dtype=np.int64)
    if states.ndim != 1 or (states.size and (states.min() < 1 or states.max() >= 1 << nbits)):
        raise ValidationError("states", f"nonzero integers below 2^{nbits}", states)
    P = period.shape[0]
    reps = -(-(length + P) // P)
    ext = amplitude * (2.0 * np.tile(period, reps)[: P + length] - 1.0)
    return np.lib.stride_tricks.sliding_window_view(ext, length)[position[states]]


def lfsr_period(nbits: int, *, state: int = 1) -> int:
    """Number of steps until the n-bit LFSR of :func:`lfsr_bits` returns to ``state``.

    2^n - 1 for the maximal-length taps of :data:`LFSR_TAPS` (it gives up after
    2^n + 1 steps).

    Parameters
    ----------
    nbits : int
        The register length n, a key of :data:`LFSR_TAPS`.
    state : int
        The start state, a nonzero integer below 2^n.

    Returns
    -------
    int
        The period.

    Raises
    ------
    ParameterTypeError
        ``nbits`` is not an integer.
    ValidationError
        ``nbits < 2``, ``nbits`` has no taps in :data:`LFSR_TAPS`, or ``state`` is not a
        nonzero integer below 2^n.

    Examples
    --------
    >>> from symadapt.lfsr import lfsr_period
    >>> lfsr_period(10)
    1023
    """
    nbits = val.positive_int("nbits", nbits, minimum=2)
    if nbits not in LFSR_TAPS:
        raise ValidationError("nbits", f"one of {sorted(LFSR_TAPS)}", nbits)
    mask = (1 << nbits) - 1
    if isinstance(state, bool) or not isinstance(state, (int, np.integer)) or not (0 < state <= mask):
        raise ValidationError("state", f"a nonzero integer below 2^{nbits}", state)
    n = mask + 2  # the register's states over 2^n + 1 steps: b_i..b_{i+n-1} at step i
    bits = _lfsr_sequence(nbits, int(state), n + nbits - 1).astype(np.int64)
    states = np.zeros(n, dtype=np.int64)
    for k in range(nbits):
        states |= bits[k: k + n] << k
    back = np.flatnonzero(states[1:] == state)
    return int(back[0]) + 1 if back.size else n
