"""Monte Carlo campaigns: every law and baseline over sweeps of plants and scenarios.

``run(config)`` simulates each cell (plant x scenario x law) for ``runs`` seeded runs with
:func:`symadapt.simulation.simulate_batch` (compiled C), computes per-run metrics,
aggregates them with confidence intervals and returns a :class:`CampaignResult`
(CSV/JSON/Markdown/PNG writers and a printed law x scenario table). Work is split into
tasks of ``chunk_size`` runs handed to a ``concurrent.futures.Executor`` (processes,
threads, or a Dask distributed client; :func:`make_executor`). Run r of a scenario uses the
seed SeedSequence([seed, scenario, r]) whatever the executor, worker count or chunking, and
every law sees the same signals (common random numbers), so results are bitwise identical
across all of them.

Law kinds and basis kinds are those of :mod:`symadapt.registry` (``[[laws]] kind = "rls"``
is ``LAWS["rls"]``): a kind registered with ``LAWS.register`` can be used in a campaign
file at once.

Modules: :mod:`~symadapt.campaign.spec` (the frozen specifications, :func:`build_law`),
:mod:`~symadapt.campaign.config` (TOML reading and validation, the built-in comparison),
:mod:`~symadapt.campaign.signals` (seeded scenario signals),
:mod:`~symadapt.campaign.runner` (tasks, executors, :func:`run`),
:mod:`~symadapt.campaign.metrics` (per-run metrics, aggregates, confidence intervals),
:mod:`~symadapt.campaign.result` (:class:`CampaignResult` and its writers),
:mod:`~symadapt.campaign.plots`. Command line: ``symadapt campaign CONFIG`` and
``symadapt compare``, in :mod:`symadapt.cli.campaign`.
"""

from .config import (
    ConfigError,
    ConfigTypeError,
    compare_config,
    load_config,
    loads_config,
    parse_config,
    with_settings,
)
from .result import CampaignResult
from .runner import ExecutorKind, make_executor, run
from .signals import build_scenario, build_scenarios
from .spec import CampaignConfig, CampaignSettings, LawSpec, PlantSpec, ScenarioSpec, build_law

__all__ = [
    "CampaignConfig",
    "CampaignResult",
    "CampaignSettings",
    "ConfigError",
    "ConfigTypeError",
    "ExecutorKind",
    "LawSpec",
    "PlantSpec",
    "ScenarioSpec",
    "build_law",
    "build_scenario",
    "build_scenarios",
    "compare_config",
    "load_config",
    "loads_config",
    "make_executor",
    "parse_config",
    "run",
    "with_settings",
]
