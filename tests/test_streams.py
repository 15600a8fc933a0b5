"""The vectorized scenario generators against numpy's own objects and the step-by-step LFSR, bit for bit.

``reference_scenario`` is the Section 5 construction written the plain way (one
SeedSequence, two ``default_rng`` and an LFSR stepped bit by bit per seed): the
generators of symadapt must give exactly its arrays, sign bits included.
"""

from __future__ import annotations

import numpy as np
import pytest

import symadapt as sa
from symadapt import _seedseq, paper, signals
from symadapt._compiled import streams
from symadapt.campaign import signals as campaign_signals

HAVE_CC = sa._compiled.find_compiler() is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler")
#: seeds of one, two and more 32-bit words (SeedSequence's entropy grows with the seed)
BIG_SEEDS = [2**32 - 1, 2**32, 2**40 + 3, 2**63 + 11, 2**64 - 1, 2**64, 2**100 + 7, 12345678901234567890123]


def reference_lfsr(nbits, length, state):
    """The register stepped one bit at a time (the definition of lfsr_bits)."""
    taps, mask = signals.LFSR_TAPS[nbits], (1 << nbits) - 1
    out, s = np.empty(length, dtype=np.int8), int(state)
    for i in range(length):
        out[i] = s & 1
        fb = 0
        for tap in taps:
            fb ^= (s >> (nbits - tap)) & 1
        s = ((s >> 1) | (fb << (nbits - 1))) & mask
    return out


def reference_scenario(seed, steps, G=1.0, omega=0.6, amplitude=0.5):
    """ystar, v, Delta, g of the Section 5 scenario of ``seed``, one generator object at a time."""
    n = steps + 1
    s_prbs, s_delta = (int(c.generate_state(1)[0]) for c in np.random.SeedSequence(int(seed)).spawn(2))
    state = int(np.random.default_rng(s_prbs).integers(1, 1 << 10))
    v = amplitude * (2.0 * reference_lfsr(10, n, state) - 1.0)
    delta = np.random.default_rng(s_delta).uniform(0.0, 1.0, n)
    g = np.abs(G * np.sin(omega * np.arange(n)))
    ystar = np.where(np.arange(n) <= 40, 1.0, 5.0)
    return dict(ystar=ystar, v=v, Delta=delta * g, g=g)


def assert_bits_equal(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), "not bit for bit"


@pytest.mark.parametrize("nbits", sorted(signals.LFSR_TAPS))
def test_lfsr_blocks_are_the_register_stepped(nbits):
    rng = np.random.default_rng(nbits)
    for state in (1, (1 << nbits) - 1, int(rng.integers(1, 1 << nbits))):
        for length in (0, 1, nbits - 1, nbits, nbits + 1, 3 * nbits + 5, 1001, 4099):
            np.testing.assert_array_equal(signals.lfsr_bits(nbits, length, state=state),
                                          reference_lfsr(nbits, length, state))


@pytest.mark.parametrize("nbits", [3, 10, 12])
def test_prbs_rows_are_windows_of_one_period(nbits):
    rng = np.random.default_rng(1)
    states = rng.integers(1, 1 << nbits, 40)
    rows = signals.prbs_rows(states, 3 * (1 << nbits) + 7, nbits=nbits, amplitude=-0.25)
    for row, state in zip(rows, states):
        assert_bits_equal(row, -0.25 * (2.0 * reference_lfsr(nbits, rows.shape[1], state) - 1.0))
    with pytest.raises(sa.ValidationError, match="states: expected nonzero integers below"):
        signals.prbs_rows([0], 5, nbits=nbits)


def test_seed_sequence_hashing_is_numpys():
    seeds = list(range(300)) + BIG_SEEDS
    children = _seedseq.spawned_seeds(seeds, 2)
    for seed, row in zip(seeds, children):
        assert [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(seed).spawn(2)] == row.tolist()
    np.testing.assert_array_equal(_seedseq.generate_state(seeds, 7),
                                  [np.random.SeedSequence(s).generate_state(7) for s in seeds])
    np.testing.assert_array_equal(_seedseq.generate_state(seeds, 3, (4, 2**32 - 1)),
                                  [np.random.SeedSequence(s, spawn_key=(4, 2**32 - 1)).generate_state(3)
                                   for s in seeds])
    words = _seedseq.pcg64_words(children[:, 1])
    for s, w in zip(children[:, 1], words):
        np.testing.assert_array_equal(np.random.SeedSequence(int(s)).generate_state(4, np.uint64), w)


def test_bounded_integer_is_numpys_and_rejections_are_flagged():
    seeds = np.arange(2000)
    first = np.array([np.random.PCG64(int(s)).random_raw() for s in seeds], dtype=np.uint64)
    value, again = _seedseq.lemire_bounded(first, 1, 1024)
    expect = [int(np.random.default_rng(int(s)).integers(1, 1024)) for s in seeds]
    assert not again.any()
    np.testing.assert_array_equal(value, expect)
    # Lemire's method rejects a draw whose low product half x 1023 mod 2^32 is below
    # (2^32 - 1023) mod 1023 = 4: the draws k / 1023 mod 2^32 for k = 0..3 (in the low half)
    inverse = pow(1023, -1, 2**32)
    crafted = np.array([(k * inverse) % 2**32 + (5 << 32) for k in range(6)], dtype=np.uint64)
    np.testing.assert_array_equal(_seedseq.lemire_bounded(crafted, 1, 1024)[1], [True] * 4 + [False] * 2)


@needs_cc
def test_c_streams_are_numpys():
    lib = streams.library()
    assert lib is not None
    seeds = list(range(50)) + BIG_SEEDS
    words = _seedseq.pcg64_words(seeds)
    np.testing.assert_array_equal(lib.pcg64_first(words), [np.random.PCG64(s).random_raw() for s in seeds])
    n = 777
    scale = np.random.default_rng(3).normal(size=n)
    scale[:3] = (-0.0, np.inf, 0.0)  # signed zeros and infinities go through one IEEE multiply
    wide = np.full((len(seeds), n + 5), np.nan)
    out = lib.pcg64_doubles(words, wide[:, 2: n + 2], scale)
    with np.errstate(invalid="ignore"):
        for s, row in zip(seeds, out):
            assert_bits_equal(row, np.random.default_rng(s).random(n) * scale)
    assert np.isnan(wide[:, :2]).all() and np.isnan(wide[:, n + 2:]).all()  # nothing outside the rows
    plain = lib.pcg64_doubles(words[:5], np.empty((5, n)))
    for s, row in zip(seeds[:5], plain):
        assert_bits_equal(row, np.random.default_rng(s).uniform(0.0, 1.0, n))
    key, runs = campaign_signals.stream_key(7, 2), np.array([0, 5, 2**32 - 1], dtype=np.uint64)
    expect = np.empty((9, 3))
    campaign_signals._numpy_uniforms(key, runs, 3, 12, expect)
    assert_bits_equal(lib.splitmix_uniforms(key, runs, 3, 12, np.empty((9, 3))), expect)
    assert_bits_equal(lib.splitmix_uniforms(key, runs, 3, 12, np.empty((9, 3)), scale[:9]), expect * scale[:9, None])


@pytest.mark.parametrize("vectorized", [True, False])
@pytest.mark.parametrize("compiled", [pytest.param(True, marks=needs_cc), False])
def test_paper_scenarios_are_the_plain_construction(compiled, vectorized, monkeypatch):
    monkeypatch.setattr(paper, "_C_FROM", 1 if compiled else 1 << 62)
    monkeypatch.setattr(paper, "_VECTOR_FROM", 1 if vectorized else 1 << 62)
    seeds = list(range(300)) + BIG_SEEDS
    batch = sa.paper_scenarios(seeds, steps=130)
    assert batch.ystar.strides[0] == 0 and batch.g.strides[0] == 0  # one shared row
    for i, seed in enumerate(seeds):
        ref = reference_scenario(seed, 130)
        for k in ("ystar", "v", "Delta", "g"):
            assert_bits_equal(getattr(batch, k)[i], ref[k])
    np.testing.assert_array_equal(batch.eps_bound, 0.5)
    np.testing.assert_array_equal(batch.D_bound, 1.0)
    one = sa.paper_scenario(seed=11, steps=60, G=2.5, omega=0.3, amplitude=-0.125)
    ref = reference_scenario(11, 60, 2.5, 0.3, -0.125)
    for k in ("ystar", "v", "Delta", "g"):
        assert_bits_equal(getattr(one, k), ref[k])
    assert (one.name, one.eps_bound, one.D_bound) == ("section5-seed11", 0.125, 1.0)


def test_a_rejected_prbs_draw_is_redrawn_by_numpy(monkeypatch):
    real = _seedseq.lemire_bounded

    def every_third_rejected(first, low, high):
        value, again = real(first, low, high)
        again[::3] = True
        value[::3] = -1  # not a state: it must be replaced
        return value, again

    monkeypatch.setattr(_seedseq, "lemire_bounded", every_third_rejected)
    batch = sa.paper_scenarios(range(10), steps=20)
    for i in range(10):
        assert_bits_equal(batch.v[i], reference_scenario(i, 20)["v"])


def test_paper_scenarios_refuse_bad_seeds():
    with pytest.raises(sa.ValidationError, match="seed: expected a non-negative integer, received -1"):
        sa.paper_scenarios([0, -1])
    with pytest.raises(sa.ValidationError, match="seed: expected a non-negative integer, received True"):
        sa.paper_scenarios([True])
    with pytest.raises(sa.ValidationError, match="seed: expected a non-negative integer"):
        sa.paper_scenarios(range(-2, 3))
    with pytest.raises(sa.ParameterTypeError, match="seeds: expected at least one seed"):
        sa.paper_scenarios([])
    with pytest.raises(sa.ParameterTypeError, match="seeds: expected an iterable"):
        sa.paper_scenarios(5)


def test_scenario_batch_keeps_a_broadcast_row():
    S, n = 6, 9
    row = np.linspace(0.0, 1.0, n)
    batch = sa.ScenarioBatch(ystar=np.broadcast_to(row, (S, n)), v=np.zeros((S, n)), Delta=np.zeros((S, n)),
                             g=np.broadcast_to(row, (S, n)))
    assert batch.ystar.strides[0] == 0 and batch.g.strides[0] == 0 and not batch.g.flags.writeable
    np.testing.assert_array_equal(batch[4].ystar, row)
    bad = row.copy()
    bad[3] = np.nan
    with pytest.raises(sa.NonFiniteError, match="g: expected finite values, received nan at index 3"):
        sa.ScenarioBatch(ystar=np.ones((S, n)), v=np.zeros((S, n)), Delta=np.zeros((S, n)),
                         g=np.broadcast_to(bad, (S, n)))
    with pytest.raises(sa.ShapeError, match=r"g: expected an array of shape \(6, 9\)"):
        sa.ScenarioBatch(ystar=np.ones((S, n)), v=np.zeros((S, n)), Delta=np.zeros((S, n)),
                         g=np.broadcast_to(row, (S + 1, n)))
    with pytest.raises(sa.ValidationError, match="g: expected a non-negative bound"):
        sa.ScenarioBatch(ystar=np.ones((S, n)), v=np.zeros((S, n)), Delta=np.zeros((S, n)),
                         g=np.broadcast_to(-row, (S, n)))


def test_campaign_work_buffer_is_reused_and_results_unchanged():
    from symadapt.campaign import ScenarioSpec

    spec = ScenarioSpec(name="s")
    a = campaign_signals.campaign_inputs(spec, 50, 3, 0, 10, 40, np.array([1.5, 0.5, 0, 0]), np.zeros(4), reuse=True)
    first = a.signals["Delta"].copy()
    b = campaign_signals.campaign_inputs(spec, 50, 3, 0, 40, 70, np.array([1.5, 0.5, 0, 0]), np.zeros(4), reuse=True)
    assert np.shares_memory(a.signals["Delta"], b.signals["Delta"])  # one buffer per thread and shape
    c = campaign_signals.campaign_inputs(spec, 50, 3, 0, 10, 40, np.array([1.5, 0.5, 0, 0]), np.zeros(4))
    assert not np.shares_memory(c.signals["Delta"], b.signals["Delta"])
    assert_bits_equal(c.signals["Delta"], first)
    rows = campaign_signals.build_scenarios(spec, 50, 3, 0, 10, 40)
    assert_bits_equal(np.ascontiguousarray(rows.Delta), np.ascontiguousarray(first))
