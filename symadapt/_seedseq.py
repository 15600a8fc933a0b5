"""numpy's seeding of many integer seeds at once: ``SeedSequence`` hashing and PCG64 set-up, bit for bit.

``numpy.random.default_rng(s)`` hashes the integer ``s`` with ``SeedSequence`` (a pool of
four 32-bit words mixed by multiply-xorshift hashes), draws the 128-bit PCG64 state and
increment from the pool (``generate_state(4, uint64)``) and steps the generator twice
(``pcg_setseq_128_srandom_r``). The functions here run the same uint32 arithmetic on
arrays of seeds, one numpy operation for all of them, so the signals of thousands of
scenarios are seeded without one Python object per seed; tests/test_streams.py compares
every value with numpy's own objects.
"""

from __future__ import annotations

import numpy as np

_U32 = np.uint32
_INIT_A, _MULT_A = _U32(0x43B0D7E5), _U32(0x931E8875)
_INIT_B, _MULT_B = _U32(0x8B51F9DD), _U32(0x58F38DED)
_MIX_L, _MIX_R = _U32(0xCA01F9DD), _U32(0x4973F715)
_SHIFT = _U32(16)
POOL_SIZE = 4


def _hashmix(value, h):
    value = value ^ h
    h = h * _MULT_A
    value = value * h
    return value ^ (value >> _SHIFT), h


def _mix(x, y):
    r = _MIX_L * x - _MIX_R * y
    return r ^ (r >> _SHIFT)


def _words(seeds) -> tuple[np.ndarray, np.ndarray]:
    """The little-endian 32-bit words of each seed (SeedSequence's entropy of an int) and their counts."""
    try:
        s64 = np.asarray(seeds, dtype=np.uint64)
    except OverflowError:  # seeds of more than 64 bits: word by word
        counts = np.array([max(1, -(-int(s).bit_length() // 32)) for s in seeds], dtype=np.int64)
        words = np.zeros((int(counts.max()), len(seeds)), dtype=_U32)
        for i, s in enumerate(seeds):
            for j in range(counts[i]):
                words[j, i] = (int(s) >> (32 * j)) & 0xFFFFFFFF
        return words, counts
    high = (s64 >> np.uint64(32)).astype(_U32)
    return np.stack([s64.astype(_U32), high]), np.where(high != 0, 2, 1)


def _pool(entropy: list) -> list:
    """SeedSequence.mix_entropy of one entropy length: ``entropy`` is a list of (S,) uint32 word arrays."""
    S = entropy[0].shape[0]
    h = np.full(S, _INIT_A, dtype=_U32)
    mixer = []
    with np.errstate(over="ignore"):
        for i in range(POOL_SIZE):
            v, h = _hashmix(entropy[i] if i < len(entropy) else np.zeros(S, dtype=_U32), h)
            mixer.append(v)
        for src in range(POOL_SIZE):
            for dst in range(POOL_SIZE):
                if src != dst:
                    v, h = _hashmix(mixer[src], h)
                    mixer[dst] = _mix(mixer[dst], v)
        for src in range(POOL_SIZE, len(entropy)):
            for dst in range(POOL_SIZE):
                v, h = _hashmix(entropy[src], h)
                mixer[dst] = _mix(mixer[dst], v)
    return mixer


def _generate(pool: list, n_words: int) -> np.ndarray:
    """SeedSequence.generate_state(n_words) (uint32) of every pool: (n_words, S)."""
    h = np.full(pool[0].shape, _INIT_B, dtype=_U32)
    out = np.empty((n_words, pool[0].shape[0]), dtype=_U32)
    with np.errstate(over="ignore"):
        for i in range(n_words):
            v = pool[i % POOL_SIZE] ^ h
            h = h * _MULT_B
            v = v * h
            out[i] = v ^ (v >> _SHIFT)
    return out


def generate_state(seeds, n_words: int, spawn_key: tuple = ()) -> np.ndarray:
    """``SeedSequence(seed, spawn_key=spawn_key).generate_state(n_words)`` for every seed.

    Parameters
    ----------
    seeds : sequence of int
        Non-negative integer seeds (any size; checked by the caller).
    n_words : int
        The uint32 words wanted.
    spawn_key : tuple of int
        The spawn key (a child ``i`` of ``SeedSequence(seed).spawn`` has ``(i,)``), each < 2^32.

    Returns
    -------
    numpy.ndarray
        (len(seeds), n_words) uint32.
    """
    seeds = seeds if isinstance(seeds, np.ndarray) else list(seeds)
    words, counts = _words(seeds)
    out = np.empty((len(seeds), n_words), dtype=_U32)
    for k in np.unique(counts):  # seeds of one word count share one entropy layout
        sel = np.flatnonzero(counts == k)
        run = [words[j, sel] for j in range(int(k))]
        if spawn_key and len(run) < POOL_SIZE:  # SeedSequence pads the run entropy when spawned
            run += [np.zeros(sel.size, dtype=_U32)] * (POOL_SIZE - len(run))
        run += [np.full(sel.size, key, dtype=_U32) for key in spawn_key]
        out[sel] = _generate(_pool(run), n_words).T
    return out


def spawned_seeds(seeds, children: int) -> np.ndarray:
    """``[int(c.generate_state(1)[0]) for c in SeedSequence(seed).spawn(children)]`` for every seed.

    Parameters
    ----------
    seeds : sequence of int
        Non-negative integer seeds.
    children : int
        How many children.

    Returns
    -------
    numpy.ndarray
        (len(seeds), children) int64, each a 32-bit seed.
    """
    return np.stack([generate_state(seeds, 1, (i,))[:, 0] for i in range(children)], axis=1).astype(np.int64)


def pcg64_words(seeds) -> np.ndarray:
    """``SeedSequence(seed).generate_state(4, numpy.uint64)``: what ``PCG64(seed)`` is set up from.

    Word 0 and 1 are the high and low halves of the initial state, 2 and 3 those of the
    stream selector (``pcg64_set_seed``).

    Parameters
    ----------
    seeds : sequence of int
        Non-negative integer seeds.

    Returns
    -------
    numpy.ndarray
        (len(seeds), 4) uint64, C-contiguous.
    """
    w = generate_state(seeds, 8).astype(np.uint64)
    return np.ascontiguousarray(w[:, 0::2] | (w[:, 1::2] << np.uint64(32)))


def lemire_bounded(first: np.ndarray, low: int, high: int) -> tuple[np.ndarray, np.ndarray]:
    """``Generator.integers(low, high)`` from each generator's first 64-bit output, where no rejection occurs.

    numpy draws a bounded integer of a range below 2^32 by Lemire's method on the low 32
    bits of the first output: m = x (high - low), the value low + (m >> 32) unless the low
    half of m falls below (2^32 - (high - low)) mod (high - low), when it draws again.

    Parameters
    ----------
    first : numpy.ndarray
        (S,) uint64, each generator's first output.
    low, high : int
        The half-open range, 0 < high - low < 2^32.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        (S,) int64 values and the (S,) bool mask of the generators that would draw again
        (their value is not given: the caller asks numpy for those).
    """
    span = np.uint64(high - low)
    m = (first & np.uint64(0xFFFFFFFF)) * span
    threshold = np.uint64((2 ** 32 - (high - low)) % (high - low))
    again = (m & np.uint64(0xFFFFFFFF)) < threshold
    return (m >> np.uint64(32)).astype(np.int64) + low, again
