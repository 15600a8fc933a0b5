"""The Section 5 example of the paper, exactly as docs/conventions.md states it.

    y_t = theta y_{t-1}^3 / (1 + y_{t-1}^2) + b u_{t-1} + v_t + Delta_t,  theta = -0.5, b = 4

The printed plant equation shows "+ u_t" where the disturbance v_t belongs (a typesetting
slip: u_t is not yet known at time t, and the text describes v_t as the PRBS); symadapt
uses v_t. v_t is a 10-bit PRBS of amplitude 0.5, delta_t uniform on [0, 1],
g_t = |G sin(omega t)| with G = 1, omega = 0.6, Delta_t = delta_t g_t; initial estimates
theta = 1.5, b = 0.5, D = 0, eps = 0; T = 100; y* = 1 for t <= 40 and 5 for t > 40.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate as val
from .basis import Basis
from .errors import ValidationError
from .gain import GainPolicy
from .law import AdaptiveLaw, Variant
from .plant import Plant
from .signals import Scenario, ScenarioBatch, piecewise, prbs, sine_bound, uniform

THETA, B = -0.5, 4.0
PRBS_BITS, PRBS_AMPLITUDE = 10, 0.5
DELTA_RANGE = (0.0, 1.0)
G, OMEGA = 1.0, 0.6
INITIAL = (1.5, 0.5, 0.0, 0.0)
STEPS = 100
SETPOINTS = ((0, 1.0), (41, 5.0))


@dataclass(frozen=True, eq=False)
class PaperExample:
    """The Section 5 setup; unpacks as ``plant, law, initial, scenario``.

    Note the order: :func:`symadapt.simulate` takes ``(plant, law, scenario, initial)``.

    Parameters
    ----------
    plant : Plant
        theta = -0.5, b = 4, phi(y) = y^3/(1 + y^2).
    law : AdaptiveLaw
        The paper's law (15)-(24) for d = 1.
    initial : numpy.ndarray
        The initial estimate [theta, b, D, eps] = [1.5, 0.5, 0, 0] (19).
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
    """The Section 5 signals for t = 0..steps, seeded (PRBS start state and delta_t).

    v_t is a 10-bit PRBS of values +-``amplitude`` (:func:`~symadapt.signals.prbs`),
    delta_t uniform on [0, 1], g_t = |G sin(omega t)|, Delta_t = delta_t g_t, y*_t = 1 for
    t <= 40 and 5 for t > 40 (docs/conventions.md). ``seed`` seeds a
    ``numpy.random.SeedSequence`` whose two children seed the PRBS and delta_t.

    Parameters
    ----------
    seed : int
        A non-negative integer seed.
    steps : int
        The horizon T (>= 1).
    G, omega : float
        The amplitude and frequency of g_t.
    amplitude : float
        The PRBS amplitude.

    Returns
    -------
    Scenario
        Named ``f"section5-seed{seed}"``, with the true bounds eps_bound = |amplitude| and
        D_bound = 1 (the upper end of the range of delta_t).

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
    steps = val.positive_int("steps", steps)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValidationError("seed", "a non-negative integer", seed)
    n = steps + 1
    ss = np.random.SeedSequence(int(seed))
    s_prbs, s_delta = (int(c.generate_state(1)[0]) for c in ss.spawn(2))
    v = prbs(n, nbits=PRBS_BITS, amplitude=amplitude, seed=s_prbs)
    delta = uniform(n, low=DELTA_RANGE[0], high=DELTA_RANGE[1], seed=s_delta)
    g = sine_bound(n, G=G, omega=omega)
    ystar = piecewise(n, [p for p in SETPOINTS if p[0] < n])
    return Scenario(ystar=ystar, v=v, Delta=delta * g, g=g, eps_bound=abs(amplitude),
                    D_bound=DELTA_RANGE[1], name=f"section5-seed{seed}")


def paper_scenarios(seeds, *, steps: int = STEPS, **kwargs) -> ScenarioBatch:
    """Section 5 scenarios for each seed in ``seeds``, stacked for :func:`simulate_batch`.

    Parameters
    ----------
    seeds : iterable of int
        The seeds, one scenario each.
    steps : int
        The horizon T.
    **kwargs
        ``G``, ``omega``, ``amplitude``, passed to :func:`paper_scenario`.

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
    return ScenarioBatch.from_scenarios([paper_scenario(seed=s, steps=steps, **kwargs) for s in seeds])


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
