r"""The Section 5 example of the paper, exactly as docs/conventions.md states it.

.. math::

    y_t = \theta \frac{y_{t-1}^3}{1 + y_{t-1}^2} + b u_{t-1} + v_t + \Delta_t, \qquad \theta = -0.5, \quad b = 4

The printed plant equation shows "+ :math:`u_t`" where the disturbance :math:`v_t` belongs (a typesetting
slip: :math:`u_t` is not yet known at time t, and the text describes :math:`v_t` as the PRBS); symadapt
uses :math:`v_t`. :math:`v_t` is a 10-bit PRBS of amplitude 0.5, :math:`\delta_t` uniform on [0, 1],
:math:`g_t = |G \sin(\omega t)|` with :math:`G = 1`, :math:`\omega = 0.6`, :math:`\Delta_t = \delta_t g_t`; initial
estimates
:math:`\theta = 1.5`, :math:`b = 0.5`, :math:`D = 0`, :math:`\varepsilon = 0`; T = 100; :math:`y^* = 1` for :math:`t
\le 40` and 5 for :math:`t > 40`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _seedseq
from . import _validate as val
from .basis import Basis
from .gain import GainPolicy
from .law import AdaptiveLaw, Variant
from .lfsr import prbs_rows
from .plant import Plant
from .signals import Scenario, ScenarioBatch, piecewise, sine_bound

THETA, B = -0.5, 4.0
PRBS_BITS, PRBS_AMPLITUDE = 10, 0.5
DELTA_RANGE = (0.0, 1.0)
G, OMEGA = 1.0, 0.6
INITIAL = (1.5, 0.5, 0.0, 0.0)
STEPS = 100
SETPOINTS = ((0, 1.0), (41, 5.0))


@dataclass(frozen=True, eq=False)
class PaperExample:
    r"""The Section 5 setup; unpacks as ``plant, law, initial, scenario``.

    Note the order: :func:`symadapt.simulate` takes ``(plant, law, scenario, initial)``.

    Parameters
    ----------
    plant : Plant
        :math:`\theta = -0.5`, :math:`b = 4`, :math:`\phi(y) = y^3/(1 + y^2)`.
    law : AdaptiveLaw
        The paper's law (15)-(24) for d = 1.
    initial : numpy.ndarray
        The initial estimate :math:`[\theta, b, D, \varepsilon] = [1.5, 0.5, 0, 0]` (19).
    scenario : Scenario
        The signals of :func:`paper_scenario`.
    seed : int
        The seed the scenario was drawn with.

    Examples
    --------
    >>> import symadapt as sa
    >>> plant, law, initial, scenario = sa.paper_example(seed=0)
    >>> initial, scenario.T, scenario.name
    (array([1.5, 0.5, 0. , 0. ]), 100, 'section5-seed0')
    """

    plant: Plant
    law: AdaptiveLaw
    initial: np.ndarray
    scenario: Scenario
    seed: int

    def __iter__(self):
        """Iterate over ``(plant, law, initial, scenario)`` (the seed is left out)."""
        return iter((self.plant, self.law, self.initial, self.scenario))


def paper_scenario(*, seed: int = 0, steps: int = STEPS, G: float = G, omega: float = OMEGA,
                   amplitude: float = PRBS_AMPLITUDE) -> Scenario:
    r"""The Section 5 signals for t = 0..steps, seeded (PRBS start state and :math:`\delta_t`).

    :math:`v_t` is a 10-bit PRBS of values :math:`\pm` ``amplitude`` (:func:`~symadapt.signals.prbs`),
    :math:`\delta_t` uniform on [0, 1], :math:`g_t = |G \sin(\omega t)|`, :math:`\Delta_t = \delta_t g_t`, :math:`y^*_t
    = 1` for
    :math:`t \le 40` and 5 for :math:`t > 40` (docs/conventions.md). ``seed`` seeds a
    ``numpy.random.SeedSequence`` whose two children seed the PRBS and :math:`\delta_t`: the PRBS
    starts from ``default_rng(child0).integers(1, 2^10)`` and :math:`\delta_t` is
    ``default_rng(child1).uniform(0, 1, steps + 1)``. The same as row 0 of
    ``paper_scenarios([seed])``.

    Parameters
    ----------
    seed : int
        A non-negative integer seed.
    steps : int
        The horizon T (>= 1).
    G, omega : float
        The amplitude and frequency of :math:`g_t`.
    amplitude : float
        The PRBS amplitude.

    Returns
    -------
    Scenario
        Named ``f"section5-seed{seed}"``, with the true bounds ``eps_bound`` = :math:`|\mathrm{amplitude}|` and
        ``D_bound`` = 1 (the upper end of the range of :math:`\delta_t`).

    Raises
    ------
    ParameterTypeError
        ``steps`` is not an integer, or ``G``, ``omega``, ``amplitude`` is not real.
    NonFiniteError
        ``G``, ``omega`` or ``amplitude`` is NaN or infinite.
    ValidationError
        ``steps < 1``, or ``seed`` is not a non-negative integer.

    Examples
    --------
    >>> import symadapt as sa
    >>> sc = sa.paper_scenario(seed=0)
    >>> sc.T, sc.ystar[[40, 41]].tolist(), sorted(set(sc.v.tolist())), sc.eps_bound, sc.D_bound
    (100, [1.0, 5.0], [-0.5, 0.5], 0.5, 1.0)
    """
    b = paper_scenarios([seed], steps=steps, G=G, omega=omega, amplitude=amplitude)
    return Scenario(ystar=b.ystar[0], v=b.v[0], Delta=b.Delta[0], g=b.g[0], eps_bound=float(b.eps_bound[0]),
                    D_bound=float(b.D_bound[0]), name=f"section5-seed{seed}")


def paper_scenarios(seeds, *, steps: int = STEPS, G: float = G, omega: float = OMEGA,
                    amplitude: float = PRBS_AMPLITUDE) -> ScenarioBatch:
    r"""Section 5 scenarios for each seed in ``seeds``, stacked for :func:`simulate_batch`.

    Row i is :func:`paper_scenario` of ``seeds[i]`` bit for bit, computed for every seed at
    once: numpy's ``SeedSequence`` hashing and PCG64 set-up run as array operations
    (``symadapt._seedseq``; numpy's own objects for fewer than 16 seeds), :math:`\delta_t g_t`
    comes from PCG64 in C for batches of 2^16 samples or more where a compiler works
    (``symadapt._compiled.streams``; numpy's generators otherwise), and each PRBS is a
    window into one period of the LFSR (:func:`~symadapt.lfsr.prbs_rows`). The set-point and :math:`g_t` are one row
    shared by
    every scenario (broadcast, row stride 0).

    Parameters
    ----------
    seeds : iterable of int
        The non-negative integer seeds, one scenario each.
    steps : int
        The horizon T.
    G, omega, amplitude : float
        As for :func:`paper_scenario`.

    Returns
    -------
    ScenarioBatch
        The S = len(seeds) scenarios, with their true bounds.

    Raises
    ------
    ParameterTypeError, NonFiniteError, ValidationError
        As :func:`paper_scenario`; ParameterTypeError also when ``seeds`` is empty.

    Examples
    --------
    >>> import symadapt as sa
    >>> batch = sa.paper_scenarios(range(3), steps=50)
    >>> len(batch), batch.T
    (3, 50)
    """
    from ._compiled import streams

    steps = val.positive_int("steps", steps)
    amplitude = val.real_scalar("amplitude", amplitude)
    seeds = _seeds(seeds)
    n = steps + 1
    g = sine_bound(n, G=G, omega=omega)
    ystar = piecewise(n, [p for p in SETPOINTS if p[0] < n])
    if len(seeds) < _VECTOR_FROM:  # a few seeds: numpy's own objects cost less than the array set-up
        child = np.array([[c.generate_state(1)[0] for c in np.random.SeedSequence(s).spawn(2)] for s in seeds],
                         dtype=np.int64)
    else:
        child = _seedseq.spawned_seeds(seeds, 2)  # SeedSequence(seed).spawn(2): the PRBS's and delta_t's seeds
    lib = streams.library() if len(seeds) * n >= _C_FROM else None
    first = lib.pcg64_first(_seedseq.pcg64_words(child[:, 0])) if lib is not None else \
        np.array([np.random.PCG64(int(s)).random_raw() for s in child[:, 0]], dtype=np.uint64)
    start, again = _seedseq.lemire_bounded(first, 1, 1 << PRBS_BITS)  # default_rng(s).integers(1, 2^n)
    for i in np.flatnonzero(again):  # the rare draw numpy rejects and repeats: numpy itself
        start[i] = np.random.default_rng(int(child[i, 0])).integers(1, 1 << PRBS_BITS)
    v = prbs_rows(start, n, nbits=PRBS_BITS, amplitude=amplitude)
    Delta = np.empty((len(seeds), n))
    # delta_t = low + (high - low) u_t = u_t exactly (DELTA_RANGE = [0, 1]), Delta_t = delta_t g_t
    if lib is not None:
        lib.pcg64_doubles(_seedseq.pcg64_words(child[:, 1]), Delta, scale=g)
    else:
        for i, s in enumerate(child[:, 1]):
            np.multiply(np.random.default_rng(int(s)).uniform(*DELTA_RANGE, n), g, out=Delta[i])
    S = len(seeds)
    return ScenarioBatch._generated(ystar=np.broadcast_to(ystar, (S, n)), v=v, Delta=Delta,
                                 g=np.broadcast_to(g, (S, n)), eps_bound=np.full(S, abs(amplitude)),
                                 D_bound=np.full(S, DELTA_RANGE[1]))


#: from how many samples of delta_t the scenarios' generators run in C (fewer: numpy's own generators)
_C_FROM = 1 << 16
#: from how many seeds SeedSequence's hashing runs on arrays of seeds (fewer: one numpy object per seed)
_VECTOR_FROM = 16


def _seeds(seeds) -> list:
    """The seeds as a list of non-negative ints (the first bad one named)."""
    from .errors import ParameterTypeError

    if isinstance(seeds, (str, bytes)) or not hasattr(seeds, "__iter__"):
        raise ParameterTypeError("seeds", "an iterable of non-negative integer seeds", seeds)
    if isinstance(seeds, range) and seeds.start >= 0 and seeds.stop >= seeds.start and seeds.step > 0:
        out = list(seeds)
    else:
        out = []
        for seed in seeds:
            out.append(val.seed("seed", seed))
    if not out:
        raise ParameterTypeError("seeds", "at least one seed", "an empty sequence")
    return out


def paper_example(*, seed: int = 0, steps: int = STEPS, variant: Variant = Variant.CORRECTED,
                  gain: GainPolicy | None = None) -> PaperExample:
    """The Section 5 example: plant, law (corrected by default), initial estimate, scenario.

    Parameters
    ----------
    seed : int
        The scenario's seed (:func:`paper_scenario`).
    steps : int
        The horizon T (the paper's is 100).
    variant : Variant
        The form of (15) and (22)-(24) the law uses.
    gain : GainPolicy, optional
        The gain policy (25); default ``SingularityAvoidingGain()``.

    Returns
    -------
    PaperExample
        The plant, the :class:`~symadapt.law.AdaptiveLaw`, the initial estimate
        [1.5, 0.5, 0, 0] and the scenario (G, omega and the PRBS amplitude of Section 5).

    Raises
    ------
    ParameterTypeError
        ``variant`` is not a Variant, ``gain`` not a GainPolicy, ``steps`` not an integer.
    ValidationError
        ``steps < 1``, or ``seed`` is not a non-negative integer.

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(seed=0)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> r.status
    'completed 100 steps'
    """
    plant = Plant(theta=[THETA], b=B, basis=Basis.paper())
    law = AdaptiveLaw(1, variant=variant, gain=gain)
    return PaperExample(plant=plant, law=law, initial=np.array(INITIAL),
                        scenario=paper_scenario(seed=seed, steps=steps), seed=int(seed))
