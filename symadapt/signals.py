r"""Exogenous signals: PRBS from a maximal-length LFSR, :math:`\delta_t`, :math:`g_t`, set-points, Scenario.

The LFSRs themselves are in :mod:`symadapt.lfsr` (their names are importable from here too).

All signal arrays have length T + 1 and are indexed by t = 0..T (docs/conventions.md);
the entries at t = 0 of v, Delta and g are unused by the closed loop. :math:`y^*_t` is the target of
:math:`y_t`: the control :math:`u_{t-1}` steers :math:`y_t` to it, so the step that computes :math:`u_t` reads
:math:`y^*_{t+1}`
(:func:`next_targets`), and :math:`e_t = y^*_t - y_t = -\bar e_t` for :math:`t \ge 1`, as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from . import _validate as val
from .errors import ShapeError, ValidationError
from .lfsr import LFSR_TAPS, lfsr_bits, lfsr_cycle, lfsr_period, prbs_rows  # noqa: F401 (importable from here)


def prbs(length: int, *, nbits: int = 10, amplitude: float = 1.0, seed: int = 0) -> np.ndarray:
    r"""A PRBS of values :math:`\pm` amplitude from the n-bit LFSR; ``seed`` picks the start state.

    The start state is drawn by ``numpy.random.default_rng(seed)`` from :math:`1, \dots, 2^n - 1`; bit 1
    gives ``+amplitude`` and bit 0 ``-amplitude``. Section 5 uses ``nbits=10,
    amplitude=0.5`` for :math:`v_t`.

    Parameters
    ----------
    length : int
        Number of samples (>= 0).
    nbits : int
        The LFSR length n, a key of :data:`LFSR_TAPS`.
    amplitude : float
        The amplitude.
    seed : int
        A non-negative integer seed.

    Returns
    -------
    numpy.ndarray
        The (length,) float64 array.

    Raises
    ------
    ParameterTypeError
        ``amplitude`` is not real, or ``nbits`` or ``length`` is not an integer.
    NonFiniteError
        ``amplitude`` is NaN or infinite.
    ValidationError
        ``nbits < 2`` or without taps, ``length < 0``, or ``seed`` is not a non-negative
        integer (a bool is refused).

    Examples
    --------
    >>> from symadapt.signals import prbs
    >>> prbs(6, amplitude=0.5, seed=0)
    array([ 0.5,  0.5,  0.5, -0.5, -0.5,  0.5])
    """
    amplitude = val.real_scalar("amplitude", amplitude)
    nbits = val.positive_int("nbits", nbits, minimum=2)
    if nbits not in LFSR_TAPS:
        raise ValidationError("nbits", f"one of {sorted(LFSR_TAPS)}", nbits)
    rng = np.random.default_rng(val.seed("seed", seed))
    state = int(rng.integers(1, 1 << nbits))
    bits = lfsr_bits(nbits, length, state=state)
    return amplitude * (2.0 * bits - 1.0)


def uniform(length: int, *, low: float = 0.0, high: float = 1.0, seed: int = 0) -> np.ndarray:
    r"""Samples drawn uniformly from [low, high] by ``numpy.random.default_rng(seed)`` (:math:`\delta_t` of (7)).

    Parameters
    ----------
    length : int
        Number of samples (>= 0).
    low, high : float
        The range, ``low <= high``.
    seed : int
        A non-negative integer seed.

    Returns
    -------
    numpy.ndarray
        The (length,) float64 array.

    Raises
    ------
    ParameterTypeError
        ``low`` or ``high`` is not real, or ``length`` is not an integer.
    NonFiniteError
        ``low`` or ``high`` is NaN or infinite.
    ValidationError
        ``low > high``, ``length < 0``, or ``seed`` is not a non-negative integer.
    """
    low = val.real_scalar("low", low)
    high = val.real_scalar("high", high)
    if low > high:
        raise ValidationError("low", f"low <= high = {high:g}", low)
    length = val.positive_int("length", length, minimum=0)
    return np.random.default_rng(val.seed("seed", seed)).uniform(low, high, length)


def sine_bound(length: int, *, G: float = 1.0, omega: float = 0.6) -> np.ndarray:
    r""":math:`g_t = |G \sin(\omega t)|` for t = 0..length-1 (Section 5; the known bound :math:`g_t` of (7)).

    Parameters
    ----------
    length : int
        Number of samples (>= 0).
    G : float
        The amplitude.
    omega : float
        The angular frequency (rad per step).

    Returns
    -------
    numpy.ndarray
        The (length,) float64 array, :math:`g_0 = 0`.

    Raises
    ------
    ParameterTypeError
        ``G`` or ``omega`` is not real, or ``length`` is not an integer.
    NonFiniteError
        ``G`` or ``omega`` is NaN or infinite.
    ValidationError
        ``length < 0``.

    Examples
    --------
    >>> from symadapt.signals import sine_bound
    >>> sine_bound(3).round(6)
    array([0.      , 0.564642, 0.932039])
    """
    G = val.real_scalar("G", G)
    omega = val.real_scalar("omega", omega)
    length = val.positive_int("length", length, minimum=0)
    return np.abs(G * np.sin(omega * np.arange(length)))


def piecewise(length: int, pieces: Sequence[tuple[int, float]]) -> np.ndarray:
    """A piecewise-constant schedule (a set-point :math:`y^*_t`): each value holds from its t_start on.

    Parameters
    ----------
    length : int
        Number of samples (>= 1), t = 0..length-1.
    pieces : sequence of (int, float)
        ``[(t_start, value), ...]`` with strictly ascending t_start, the first 0. A piece
        whose t_start is at or beyond ``length`` contributes nothing.

    Returns
    -------
    numpy.ndarray
        The (length,) float64 array.

    Raises
    ------
    ParameterTypeError
        ``length`` is not an integer, or a value is not real (named ``pieces[i] value``).
    NonFiniteError
        A value is NaN or infinite.
    ValidationError
        ``length < 1``, ``pieces`` is empty, or the start times do not ascend strictly
        from 0.

    Examples
    --------
    Section 5: y* = 1 for t <= 40 and 5 for t > 40 is ``piecewise(101, [(0, 1.0), (41, 5.0)])``.

    >>> from symadapt.signals import piecewise
    >>> piecewise(6, [(0, 1.0), (3, 5.0)])
    array([1., 1., 1., 5., 5., 5.])
    """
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


def next_targets(ystar) -> np.ndarray:
    r"""The target each step steers to: entry t is :math:`y^*_{t+1}`, the last one held (:math:`y^*_T` at t = T).

    The control :math:`u_t` of the step at time t steers :math:`y_{t+1}` to :math:`y^*_{t+1}` (11), so the step reads
    this array where the signals v, Delta, g are read at t. :math:`u_T` steers the output after the
    horizon, which no run records; it is computed with :math:`y^*_T` (the reference held).

    Parameters
    ----------
    ystar : array_like
        Set-points indexed by t = 0..T along the last axis (T >= 1).

    Returns
    -------
    numpy.ndarray
        A new float64 array of the same shape.

    Examples
    --------
    >>> from symadapt.signals import next_targets
    >>> next_targets([1.0, 1.0, 5.0, 5.0]).tolist()
    [1.0, 5.0, 5.0, 5.0]
    """
    arr = np.asarray(ystar, dtype=float)
    return np.concatenate([arr[..., 1:], arr[..., -1:]], axis=-1)


@dataclass(frozen=True, eq=False)
class Scenario:
    r"""The exogenous signals of one run, each of length T + 1 (indexed by t = 0..T).

    The entries at t = 0 of ``v``, ``Delta`` and ``g`` are unused by the update (:math:`g_0` enters
    only the t = 0 diagnostic :math:`D_0(0)`; docs/conventions.md). After validation the arrays are
    float64 and read-only. Frozen; compares by identity.

    Parameters
    ----------
    ystar : array_like
        The set-point :math:`y^*_t`, the target of :math:`y_t` (the control :math:`u_{t-1}` steers :math:`y_t` to it),
        length T + 1 >= 2; ``ystar[0]`` is only compared with :math:`y_0` (:math:`e_0`).
    v : array_like
        The disturbance :math:`v_t` (6), length T + 1.
    Delta : array_like
        The unmodeled term :math:`\Delta_t` (3), (7), length T + 1.
    g : array_like
        Its known bound :math:`g_t \ge 0` (7), length T + 1.
    eps_bound, D_bound : float, optional
        The true :math:`\varepsilon` of (6) and :math:`D` of (7b), when known (:math:`\ge 0`); with both, results carry
        :math:`V_t` (26). They are not checked against the signals (see :meth:`bounds_hold`).
    name : str
        A label.

    Raises
    ------
    ParameterTypeError, NonFiniteError
        A signal that is not a finite real array, or a bound that is not a finite real.
    ShapeError
        A signal that is not 1-D, ``ystar`` with fewer than 2 samples, or a signal whose
        length differs from that of ``ystar``.
    ValidationError
        Some :math:`g_t < 0`, or a negative bound.

    Examples
    --------
    >>> import numpy as np
    >>> import symadapt as sa
    >>> sc = sa.Scenario(ystar=np.ones(4), v=np.zeros(4), Delta=np.zeros(4), g=np.ones(4),
    ...                  eps_bound=0.0, D_bound=1.0)
    >>> sc.T, sc.bounds_known, sc.bounds_hold()
    (3, True, True)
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
        """The horizon T (the signals have length T + 1)."""
        return self.ystar.shape[0] - 1

    @property
    def ystar_next(self) -> np.ndarray:
        """:math:`y^*_{t+1}` at index t (the target :math:`u_t` steers to; :math:`y^*_T` held at t = T):
        :func:`next_targets`."""
        return next_targets(self.ystar)

    @property
    def bounds_known(self) -> bool:
        """True when both ``eps_bound`` and ``D_bound`` are given (then :math:`V_t` (26) is known)."""
        return self.eps_bound is not None and self.D_bound is not None

    def bounds_hold(self) -> bool:
        r"""Whether :math:`|v_t| \le \varepsilon` and :math:`|\Delta_t| \le D g_t` for t = 1..T ((6), (7)).

        Returns
        -------
        bool
            False also when the bounds are not known (:attr:`bounds_known`).
        """
        if not self.bounds_known:
            return False
        return bool(np.all(np.abs(self.v[1:]) <= self.eps_bound)
                    and np.all(np.abs(self.Delta[1:]) <= self.D_bound * self.g[1:]))


def _signal_rows(name, value, shape):
    """A checked (S, T + 1) signal: C-contiguous, or one checked row broadcast when ``value`` is a broadcast row."""
    if isinstance(value, np.ndarray) and value.ndim == 2 and value.shape[0] > 1 and value.strides[0] == 0:
        if shape is not None and value.shape != shape:
            want = "(" + ", ".join(str(k) for k in shape) + ")"
            raise ShapeError(name, f"an array of shape {want}", f"an array of shape {value.shape}")
        return np.broadcast_to(val.finite_array(name, value[0]), value.shape)
    return np.ascontiguousarray(val.finite_array(name, value, shape=(None, None) if shape is None else shape))


@dataclass(frozen=True, eq=False)
class ScenarioBatch:
    r"""S scenarios of one horizon T, stored as (S, T+1) arrays (what simulate_batch runs on).

    Build with :meth:`from_scenarios` or directly from arrays; ``batch[i]`` is the i-th
    :class:`Scenario`, ``len(batch)`` is S and iterating yields the S scenarios. After
    validation the signal arrays are float64 and read-only, C-contiguous except a signal
    given as one row broadcast to (S, T + 1) (row stride 0, ``numpy.broadcast_to``), which
    stays one row (checked once, stored once). Frozen; compares by identity.

    Parameters
    ----------
    ystar : array_like
        (S, T + 1) set-points (:math:`y^*_t` the target of :math:`y_t`), S >= 1, T >= 1.
    v, Delta, g : array_like
        (S, T + 1) disturbance, unmodeled term and its known bound (:math:`g \ge 0`), as in
        :class:`Scenario`.
    eps_bound, D_bound : array_like, optional
        The true bounds per scenario, (S,) or a scalar broadcast to (S,), >= 0.

    Raises
    ------
    ParameterTypeError, NonFiniteError
        An array that is not finite and real.
    ShapeError
        ``ystar`` not 2-D with S >= 1 and T >= 1, or another signal not of its shape.
    ValidationError
        Some g < 0, or a negative bound.
    """

    ystar: np.ndarray
    v: np.ndarray
    Delta: np.ndarray
    g: np.ndarray
    eps_bound: np.ndarray | None = None
    D_bound: np.ndarray | None = None

    def __post_init__(self):
        ystar = _signal_rows("ystar", self.ystar, None)
        S, n = ystar.shape
        if n < 2 or S < 1:
            raise ShapeError("ystar", "an (S, T + 1) array with S >= 1 and T >= 1", f"shape {ystar.shape}")
        object.__setattr__(self, "ystar", ystar)
        for name in ("v", "Delta", "g"):
            object.__setattr__(self, name, _signal_rows(name, getattr(self, name), (S, n)))
        g = self.g[:1] if self.g.strides[0] == 0 else self.g  # a broadcast row: its one row
        if np.any(g < 0):
            i = tuple(int(k) for k in np.argwhere(g < 0)[0])
            raise ValidationError("g", "a non-negative bound g_t >= 0 (7)", f"{self.g[i]} at index {i}")
        for name in ("eps_bound", "D_bound"):
            value = getattr(self, name)
            if value is not None:
                arr = val.finite_array(name, value)
                if arr.ndim > 1 or arr.size not in (1, S):
                    raise ShapeError(name, f"one bound or one per scenario ({S})", f"shape {arr.shape}")
                arr = np.broadcast_to(arr.reshape(-1), (S,)).copy()
                if np.any(arr < 0):
                    raise ValidationError(name, "non-negative bounds", value)
                object.__setattr__(self, name, arr)
        for name in ("ystar", "v", "Delta", "g"):
            getattr(self, name).setflags(write=False)

    @classmethod
    def _generated(cls, *, ystar, v, Delta, g, eps_bound=None, D_bound=None) -> "ScenarioBatch":
        """A batch of finite float64 arrays made by the package's own generators: kept as they are."""
        batch = object.__new__(cls)
        for name, arr in (("ystar", ystar), ("v", v), ("Delta", Delta), ("g", g), ("eps_bound", eps_bound),
                          ("D_bound", D_bound)):
            if arr is not None and name not in ("eps_bound", "D_bound"):
                arr.setflags(write=False)
            object.__setattr__(batch, name, arr)
        return batch

    @classmethod
    def from_scenarios(cls, scenarios) -> "ScenarioBatch":
        """Stack Scenarios of one horizon (bounds kept when every scenario has them).

        Parameters
        ----------
        scenarios : iterable of Scenario
            At least one Scenario, all with the same T.

        Returns
        -------
        ScenarioBatch
            The stacked signals; ``eps_bound`` and ``D_bound`` are (S,) arrays when every
            scenario has both bounds, else None. The scenarios' names are not kept.

        Raises
        ------
        ParameterTypeError
            ``scenarios`` is empty or holds something that is not a Scenario.
        ShapeError
            The horizons differ.

        Examples
        --------
        >>> import symadapt as sa
        >>> batch = sa.ScenarioBatch.from_scenarios([sa.paper_scenario(seed=s) for s in (0, 1)])
        >>> len(batch), batch.T, batch.ystar.shape, batch.bounds_known
        (2, 100, (2, 101), True)
        """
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
        """The horizon T (the arrays have T + 1 columns)."""
        return self.ystar.shape[1] - 1

    @property
    def ystar_next(self) -> np.ndarray:
        """(S, T + 1): :math:`y^*_{t+1}` in column t, :math:`y^*_T` held in column T (:func:`next_targets`)."""
        return next_targets(self.ystar)

    @property
    def bounds_known(self) -> bool:
        """True when both ``eps_bound`` and ``D_bound`` are given."""
        return self.eps_bound is not None and self.D_bound is not None

    def __len__(self) -> int:
        """The number of scenarios S."""
        return self.ystar.shape[0]

    def __getitem__(self, i: int) -> Scenario:
        """Scenario ``i`` (negative indices count from the end), named ``f"scenario{i}"``.

        Parameters
        ----------
        i : int
            The index, -S <= i < S.

        Returns
        -------
        Scenario
            Its signals (and bounds when :attr:`bounds_known`).

        Raises
        ------
        ValidationError
            ``i`` is out of range.
        """
        i = int(i)
        if not -len(self) <= i < len(self):
            raise ValidationError("i", f"a scenario index in [0, {len(self)})", i)
        known = self.bounds_known
        return Scenario(ystar=self.ystar[i], v=self.v[i], Delta=self.Delta[i], g=self.g[i],
                        eps_bound=float(self.eps_bound[i]) if known else None,
                        D_bound=float(self.D_bound[i]) if known else None, name=f"scenario{i}")

    def __iter__(self):
        """Yield the S scenarios in order (as :meth:`__getitem__`)."""
        return (self[i] for i in range(len(self)))
