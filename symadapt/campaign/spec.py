"""What a campaign is: frozen specifications of its plants, scenarios, laws and settings.

A campaign is the product plants x scenarios x laws ("cells"), each cell simulated for
``runs`` seeded runs of ``steps`` steps. The basis of a plant and the kind of a law are
kinds of the registry (:data:`symadapt.registry.BASES`, :data:`symadapt.registry.LAWS`):
a spec holds the :class:`~symadapt.registry.Kind` itself, resolved once when the
configuration is read (:mod:`symadapt.campaign.config`), and :func:`build_law` builds the
law of a cell through the registry.

Specs are hashable (they key the per-process cache of compiled loops) and pickle their
kinds by name, so a process or Dask worker finds the kind in its own registry: a kind
registered at run time must be registered by a module the workers import as well.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..registry import BASES, LAWS, Kind, LawContext


@lru_cache(maxsize=64)
def _basis(kind: Kind, options: tuple):
    return kind.build(**kind.resolve(dict(options), where="basis"))


def _plant_spec(name, basis, theta, b, options):  # unpickling: the kind by name
    return PlantSpec(name=name, basis=BASES[basis], theta=theta, b=b, options=options)


def _law_spec(kind, options, label, u_limits=None, du_max=None):  # unpickling: the kind by name
    return LawSpec(kind=LAWS[kind], options=options, label=label, u_limits=u_limits, du_max=du_max)


@dataclass(frozen=True)
class PlantSpec:
    r"""One plant (3) of a campaign: :math:`y_{t+1} = \theta^T \phi(x_t) + b u_t` + disturbances.

    Parameters
    ----------
    name : str
        The name shown in tables and files.
    basis : symadapt.registry.Kind
        A basis kind of :data:`symadapt.registry.BASES` (e.g. ``BASES["paper"]``).
    theta : tuple of float
        The true parameters (length d, the basis size).
    b : float
        The true control gain (nonzero, either sign).
    options : tuple of (str, value) pairs, optional
        The options of the basis kind (e.g. ``(("N", 2),)`` for ``linear``); options not
        given take the kind's defaults.
    """

    name: str
    basis: Kind
    theta: tuple
    b: float
    options: tuple = ()

    def basis_object(self):
        r"""The basis :math:`\phi` of this plant (built once per kind and options).

        Returns
        -------
        symadapt.Basis
            The basis.

        Raises
        ------
        ValidationError, ParameterTypeError
            An option the basis kind rejects (named by the option).
        """
        return _basis(self.basis, tuple(self.options))

    @property
    def d(self) -> int:
        """The number of basis functions d."""
        return self.basis_object().d

    def build(self):
        r"""The plant object.

        Returns
        -------
        symadapt.Plant
            The plant with this spec's :math:`\theta`, :math:`b` and basis.

        Raises
        ------
        ValidationError
            Parameters the plant rejects (as :class:`symadapt.Plant`).
        """
        from ..plant import Plant

        return Plant(theta=list(self.theta), b=self.b, basis=self.basis_object())

    def __reduce__(self):
        return _plant_spec, (self.name, self.basis.name, self.theta, self.b, self.options)


@dataclass(frozen=True)
class ScenarioSpec:
    r"""The signals of one scenario; each run draws its own PRBS start and :math:`\delta_t` sequence.

    Parameters
    ----------
    name : str
        The scenario's name (sweeps append the swept values, e.g. ``s[G=3]``).
    amplitude : float
        :math:`\varepsilon` of (6): :math:`v_t` is a PRBS of values :math:`\pm` amplitude.
    delta_max : float
        :math:`D` of (7b): :math:`\delta_t` is uniform on :math:`[0, \delta_\mathrm{max}]`, :math:`\Delta_t = \delta_t
        g_t`.
    G, omega : float
        :math:`g_t = |G \sin(\omega t)|`.
    prbs_bits : int
        The length of the LFSR behind the PRBS.
    setpoints : tuple of (int, float) pairs
        The set-point schedule: (start time, value), start times ascending from 0.
    initial : tuple of float
        The initial estimate :math:`[\theta_1, \dots, \theta_d, b, D, \varepsilon]` (length d + 3).
    """

    name: str
    amplitude: float = 0.5
    delta_max: float = 1.0
    G: float = 1.0
    omega: float = 0.6
    prbs_bits: int = 10
    setpoints: tuple = ((0, 1.0), (41, 5.0))
    initial: tuple = (1.5, 0.5, 0.0, 0.0)


@dataclass(frozen=True)
class LawSpec:
    r"""One law of a campaign: a registry law kind, its options and a label.

    Parameters
    ----------
    kind : symadapt.registry.Kind
        A law kind of :data:`symadapt.registry.LAWS` (e.g. ``LAWS["rls"]``).
    options : tuple of (str, value) pairs, optional
        The kind's options as given (options not given take the kind's defaults when the
        law is built).
    label : str, optional
        The name of the law in tables and files (default: the kind's name); it tells two
        laws of one kind apart.
    u_limits : tuple of float, optional
        Actuator saturation (lo, hi) of the controller: :math:`u_t` is the limited value of (11).
    du_max : float, optional
        Actuator rate limit :math:`|u_t - u_{t-1}| \le \mathrm{du\_max}`.
    """

    kind: Kind
    options: tuple = ()
    label: str | None = None
    u_limits: tuple | None = None
    du_max: float | None = None

    def __post_init__(self):
        if self.label is None:
            object.__setattr__(self, "label", self.kind.name)

    @property
    def opts(self) -> dict:
        """The options as a dict, with ``label`` when it is not the kind's name."""
        extra = {"label": self.label} if self.label != self.kind.name else {}
        if self.u_limits is not None:
            extra["u_limits"] = list(self.u_limits)
        if self.du_max is not None:
            extra["du_max"] = self.du_max
        return {**dict(self.options), **extra}

    @property
    def limits(self):
        """The controller's :class:`~symadapt.ActuatorLimits`, or None."""
        from ..controller import ActuatorLimits

        return ActuatorLimits.of(self.u_limits, self.du_max)

    def __reduce__(self):
        return _law_spec, (self.kind.name, self.options, self.label, self.u_limits, self.du_max)


@dataclass(frozen=True)
class CampaignSettings:
    r"""The ``[campaign]`` table: sizes, seed and the metric settings.

    Parameters
    ----------
    name : str
        The campaign's name (the default output directory is named after it).
    runs : int
        Seeded runs per cell.
    steps : int
        Steps per run.
    seed : int
        The root seed: run r of scenario s uses SeedSequence([seed, s, r]).
    tail : float
        Fraction of the horizon used for the tail metrics, in (0, 1].
    divergence_threshold : float
        A run whose :math:`|y|` or :math:`|u|` exceeds this counts as diverged (as does a non-finite state).
    chunk_size : int
        Runs per task handed to the executor (results do not depend on it).
    trace_points : int
        Samples kept per run of :math:`\|\mathrm{estimate}\|` and :math:`|e|` for the plots.
    """

    name: str = "campaign"
    runs: int = 20
    steps: int = 200
    seed: int = 0
    tail: float = 0.2
    divergence_threshold: float = 1e6
    chunk_size: int = 64
    trace_points: int = 200


@dataclass(frozen=True)
class CampaignConfig:
    """A validated campaign: settings and the plants, scenarios and laws of its cells.

    Parameters
    ----------
    settings : CampaignSettings
        The ``[campaign]`` table.
    plants : tuple of PlantSpec
        The plants (all of one basis size d).
    scenarios : tuple of ScenarioSpec
        The scenarios, sweeps expanded.
    laws : tuple of LawSpec
        The laws (distinct labels).
    """

    settings: CampaignSettings
    plants: tuple
    scenarios: tuple
    laws: tuple

    @property
    def cells(self) -> list[tuple[int, int, int]]:
        """(plant index, scenario index, law index) for every cell, in a fixed order."""
        return list(itertools.product(range(len(self.plants)), range(len(self.scenarios)), range(len(self.laws))))


def law_context(plant: PlantSpec, scenario: ScenarioSpec, *, built_plant=None) -> LawContext:
    r"""What a law kind may know of a cell.

    The bounds 'known in advance' (a fixed dead zone) are the scenario's true :math:`\varepsilon` =
    ``amplitude`` and :math:`D` = ``delta_max``; the initial estimate is the scenario's; fixed-gain
    designs linearize at the first set-point.

    Parameters
    ----------
    plant : PlantSpec
        The cell's plant.
    scenario : ScenarioSpec
        The cell's scenario.
    built_plant : symadapt.Plant, optional
        ``plant.build()`` when the caller has it already.

    Returns
    -------
    symadapt.registry.LawContext
        The context handed to the law kind's builder.
    """
    return LawContext(d=plant.d, plant=built_plant if built_plant is not None else plant.build(),
                      initial=np.array(scenario.initial), eps_bound=scenario.amplitude,
                      D_bound=scenario.delta_max, setpoint=scenario.setpoints[0][1])


def build_law(spec: LawSpec, plant: PlantSpec, scenario: ScenarioSpec, *, built_plant=None):
    """The law object of a cell, built by the registry (``LAWS.build``).

    Parameters
    ----------
    spec : LawSpec
        The law: its kind and options.
    plant : PlantSpec
        The cell's plant (kinds using prior knowledge, e.g. a box around the true
        parameters or an oracle design, read it).
    scenario : ScenarioSpec
        The cell's scenario (bounds, initial estimate, first set-point: see
        :func:`law_context`).
    built_plant : symadapt.Plant, optional
        ``plant.build()`` when the caller has it already.

    Returns
    -------
    symadapt.EstimatorLaw or symadapt.baselines.linearized.FixedGainController
        What the kind's builder returns.

    Raises
    ------
    ValidationError, ParameterTypeError
        An option value the kind rejects (named by the option, without the ``laws[i].``
        prefix the configuration adds).
    """
    context = law_context(plant, scenario, built_plant=built_plant)
    return LAWS.build(spec.kind.name, dict(spec.options), context=context)
