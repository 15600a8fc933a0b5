"""Exogenous signals: PRBS from a maximal-length LFSR, delta_t, g_t, set-points, Scenario.

All signal arrays have length T + 1 and are indexed by t = 0..T (docs/conventions.md);
the entries at t = 0 of v, Delta and g are unused by the closed loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from . import _validate as val
from .errors import ShapeError, ValidationError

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
    """``length`` output bits (0/1) of the n-bit maximal-length LFSR started at ``state``."""
    nbits = val.positive_int("nbits", nbits, minimum=2)
    if nbits not in LFSR_TAPS:
        raise ValidationError("nbits", f"one of {sorted(LFSR_TAPS)}", nbits)
    length = val.positive_int("length", length, minimum=0)
    mask = (1 << nbits) - 1
    if not isinstance(state, (int, np.integer)) or not (0 < state <= mask):
        raise ValidationError("state", f"a nonzero integer below 2^{nbits}", state)
    taps = LFSR_TAPS[nbits]
    out = np.empty(length, dtype=np.int8)
    s = int(state)
    for i in range(length):
        out[i] = s & 1
        fb = 0
        for tap in taps:
            fb ^= (s >> (nbits - tap)) & 1
        s = ((s >> 1) | (fb << (nbits - 1))) & mask
    return out


def lfsr_period(nbits: int, *, state: int = 1) -> int:
    """Number of steps until the LFSR returns to ``state`` (2^n - 1 for maximal taps)."""
    nbits = val.positive_int("nbits", nbits, minimum=2)
    if nbits not in LFSR_TAPS:
        raise ValidationError("nbits", f"one of {sorted(LFSR_TAPS)}", nbits)
    mask = (1 << nbits) - 1
    taps = LFSR_TAPS[nbits]
    s, n = state, 0
    while True:
        fb = 0
        for tap in taps:
            fb ^= (s >> (nbits - tap)) & 1
        s = ((s >> 1) | (fb << (nbits - 1))) & mask
        n += 1
        if s == state or n > mask + 1:
            return n


def prbs(length: int, *, nbits: int = 10, amplitude: float = 1.0, seed: int = 0) -> np.ndarray:
    """A PRBS of values +-amplitude from the n-bit LFSR; ``seed`` picks the start state."""
    amplitude = val.real_scalar("amplitude", amplitude)
    nbits = val.positive_int("nbits", nbits, minimum=2)
    if nbits not in LFSR_TAPS:
        raise ValidationError("nbits", f"one of {sorted(LFSR_TAPS)}", nbits)
    rng = np.random.default_rng(_seed("seed", seed))
    state = int(rng.integers(1, 1 << nbits))
    bits = lfsr_bits(nbits, length, state=state)
    return amplitude * (2.0 * bits - 1.0)


def uniform(length: int, *, low: float = 0.0, high: float = 1.0, seed: int = 0) -> np.ndarray:
    """delta_t drawn uniformly from [low, high], seeded."""
    low = val.real_scalar("low", low)
    high = val.real_scalar("high", high)
    if low > high:
        raise ValidationError("low", f"low <= high = {high:g}", low)
    length = val.positive_int("length", length, minimum=0)
    return np.random.default_rng(_seed("seed", seed)).uniform(low, high, length)


def sine_bound(length: int, *, G: float = 1.0, omega: float = 0.6) -> np.ndarray:
    """g_t = |G sin(omega t)| for t = 0..length-1 (Section 5)."""
    G = val.real_scalar("G", G)
    omega = val.real_scalar("omega", omega)
    length = val.positive_int("length", length, minimum=0)
    return np.abs(G * np.sin(omega * np.arange(length)))


def piecewise(length: int, pieces: Sequence[tuple[int, float]]) -> np.ndarray:
    """A piecewise-constant schedule: ``pieces = [(t_start, value), ...]``, t_start ascending,
    the first at 0. Example (Section 5): ``piecewise(101, [(0, 1.0), (41, 5.0)])``."""
    length = val.positive_int("length", length, minimum=1)
    if not pieces:
        raise ValidationError("pieces", "at least one (t_start, value) pair", pieces)
    starts = [p[0] for p in pieces]
    if starts[0] != 0 or any(b <= a for a, b in zip(starts, starts[1:])):
        raise ValidationError("pieces", "strictly ascending start times beginning at 0", starts)
    out = np.empty(length)
    for i, (t0, value) in enumerate(pieces):
        t1 = pieces[i + 1][0] if i + 1 < len(pieces) else length
        out[t0:t1] = val.real_scalar(f"pieces[{i}] value", value)
    return out


@dataclass(frozen=True, eq=False)
class Scenario:
    """The exogenous signals of one run, each of length T + 1 (indexed by t = 0..T).

    ``ystar`` set-point, ``v`` disturbance (6), ``Delta`` unmodeled term (7), ``g`` its known
    bound g_t >= 0. ``eps_bound`` and ``D_bound``, when known, are the true eps and D of
    (6)/(7b); they give V_t (26) in results.
    """

    ystar: np.ndarray
    v: np.ndarray
    Delta: np.ndarray
    g: np.ndarray
    eps_bound: float | None = None
    D_bound: float | None = None
    name: str = field(default="scenario")

    def __post_init__(self):
        ystar = val.finite_array("ystar", self.ystar, shape=(None,))
        n = ystar.shape[0]
        if n < 2:
            raise ShapeError("ystar", "at least 2 samples (T >= 1)", f"{n} samples")
        object.__setattr__(self, "ystar", ystar)
        for name in ("v", "Delta", "g"):
            arr = val.finite_array(name, getattr(self, name), shape=(None,))
            if arr.shape[0] != n:
                raise ShapeError(name, f"length T + 1 = {n} (the length of ystar)", f"length {arr.shape[0]}")
            object.__setattr__(self, name, arr)
        if np.any(self.g < 0):
            i = int(np.argmax(self.g < 0))
            raise ValidationError("g", "a non-negative bound g_t >= 0 (7)", f"{self.g[i]} at index {i}")
        for name in ("eps_bound", "D_bound"):
            value = getattr(self, name)
            if value is not None:
                value = val.real_scalar(name, value)
                if value < 0:
                    raise ValidationError(name, "a non-negative bound", value)
                object.__setattr__(self, name, value)
        for arr in (self.ystar, self.v, self.Delta, self.g):
            arr.setflags(write=False)

    @property
    def T(self) -> int:
        return self.ystar.shape[0] - 1

    @property
    def bounds_known(self) -> bool:
        return self.eps_bound is not None and self.D_bound is not None

    def bounds_hold(self) -> bool:
        """Whether |v_t| <= eps and |Delta_t| <= D g_t for t >= 1 ((6), (7))."""
        if not self.bounds_known:
            return False
        return bool(np.all(np.abs(self.v[1:]) <= self.eps_bound)
                    and np.all(np.abs(self.Delta[1:]) <= self.D_bound * self.g[1:]))


def _seed(name, seed):
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValidationError(name, "a non-negative integer seed", seed)
    return int(seed)


@dataclass(frozen=True, eq=False)
class ScenarioBatch:
    """S scenarios of one horizon T, stored as (S, T+1) arrays (what simulate_batch runs on).

    Build with :meth:`from_scenarios` or directly from arrays; ``batch[i]`` is the i-th
    :class:`Scenario`. ``eps_bound`` and ``D_bound`` are (S,) arrays or None.
    """

    ystar: np.ndarray
    v: np.ndarray
    Delta: np.ndarray
    g: np.ndarray
    eps_bound: np.ndarray | None = None
    D_bound: np.ndarray | None = None

    def __post_init__(self):
        ystar = val.finite_array("ystar", self.ystar, shape=(None, None))
        S, n = ystar.shape
        if n < 2 or S < 1:
            raise ShapeError("ystar", "an (S, T + 1) array with S >= 1 and T >= 1", f"shape {ystar.shape}")
        object.__setattr__(self, "ystar", np.ascontiguousarray(ystar))
        for name in ("v", "Delta", "g"):
            arr = val.finite_array(name, getattr(self, name), shape=(S, n))
            object.__setattr__(self, name, np.ascontiguousarray(arr))
        if np.any(self.g < 0):
            i = tuple(int(k) for k in np.argwhere(self.g < 0)[0])
            raise ValidationError("g", "a non-negative bound g_t >= 0 (7)", f"{self.g[i]} at index {i}")
        for name in ("eps_bound", "D_bound"):
            value = getattr(self, name)
            if value is not None:
                arr = val.finite_array(name, np.broadcast_to(np.asarray(value, dtype=float), (S,)), shape=(S,))
                if np.any(arr < 0):
                    raise ValidationError(name, "non-negative bounds", value)
                object.__setattr__(self, name, arr)
        for name in ("ystar", "v", "Delta", "g"):
            getattr(self, name).setflags(write=False)

    @classmethod
    def from_scenarios(cls, scenarios) -> "ScenarioBatch":
        """Stack Scenarios of one horizon (bounds kept when every scenario has them)."""
        from .errors import ParameterTypeError

        scenarios = tuple(scenarios)
        if not scenarios or not all(isinstance(s, Scenario) for s in scenarios):
            raise ParameterTypeError("scenarios", "a Scenario, a ScenarioBatch or a non-empty sequence of Scenarios",
                                     scenarios)
        T = scenarios[0].T
        for i, s in enumerate(scenarios):
            if s.T != T:
                raise ShapeError("scenarios", f"the same horizon T = {T} for every scenario",
                                 f"T = {s.T} for scenario {i}")
        known = all(s.bounds_known for s in scenarios)
        return cls(*(np.stack([getattr(s, k) for s in scenarios]) for k in ("ystar", "v", "Delta", "g")),
                   eps_bound=np.array([s.eps_bound for s in scenarios]) if known else None,
                   D_bound=np.array([s.D_bound for s in scenarios]) if known else None)

    @property
    def T(self) -> int:
        return self.ystar.shape[1] - 1

    @property
    def bounds_known(self) -> bool:
        return self.eps_bound is not None and self.D_bound is not None

    def __len__(self) -> int:
        return self.ystar.shape[0]

    def __getitem__(self, i: int) -> Scenario:
        i = int(i)
        if not -len(self) <= i < len(self):
            raise ValidationError("i", f"a scenario index in [0, {len(self)})", i)
        known = self.bounds_known
        return Scenario(ystar=self.ystar[i], v=self.v[i], Delta=self.Delta[i], g=self.g[i],
                        eps_bound=float(self.eps_bound[i]) if known else None,
                        D_bound=float(self.D_bound[i]) if known else None, name=f"scenario{i}")

    def __iter__(self):
        return (self[i] for i in range(len(self)))
