"""Campaign configuration: frozen dataclasses, TOML loading, validation before anything runs.

A campaign is the product plants x scenarios x laws ("cells"), each cell simulated for
``runs`` seeded runs of ``steps`` steps. Scenario fields given as lists expand into a grid
(e.g. ``G = [1.0, 3.0]`` gives two scenarios). Every error names the key as written in the
file (``scenarios[1].G``) and the problem, and is raised while loading: nothing runs on a
bad file.

Example (examples/campaign.toml ships a complete one)::

    [campaign]
    name = "demo"
    runs = 100
    steps = 500

    [[plants]]
    name = "section5"
    basis = "paper"
    theta = [-0.5]
    b = 4.0

    [[scenarios]]
    name = "section5"
    amplitude = 0.5            # eps of (6): v_t = PRBS of +-amplitude
    delta_max = 1.0            # D of (7b): delta_t uniform on [0, delta_max]
    G = [1.0, 3.0]             # g_t = |G sin(omega t)|; a list sweeps
    omega = 0.6
    setpoints = [[0, 1.0], [41, 5.0]]
    initial = [1.5, 0.5, 0.0, 0.0]

    [[laws]]
    kind = "paper"
    [[laws]]
    kind = "rls"
    forgetting = 0.99
"""

from __future__ import annotations

import enum
import itertools
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import ParameterTypeError, ValidationError


class ConfigError(ValidationError):
    """A campaign configuration is not admissible (names the key and the problem)."""


class ConfigTypeError(ParameterTypeError):
    """A campaign configuration value has the wrong type."""


class BasisKind(enum.Enum):
    PAPER = "paper"
    LINEAR = "linear"
    POLYNOMIAL = "polynomial"


class LawKind(enum.Enum):
    """Every law and baseline a campaign can run."""

    PAPER = "paper"
    """The paper's law (15)-(24), corrected, singularity-avoiding gain (25)."""
    PAPER_FIXED_GAIN = "paper-fixed-gain"
    """The paper's law with a fixed gamma (no singularity protection)."""
    GRADIENT = "gradient"
    DEAD_ZONE = "dead-zone"
    SIGMA = "sigma-mod"
    PROJECTION = "projection"
    RLS = "rls"
    POLE_PLACEMENT = "pole-placement"
    LQR_INTEGRAL = "lqr-integral"
    DEADBEAT = "deadbeat"

    @property
    def is_fixed_gain(self) -> bool:
        return self in (LawKind.POLE_PLACEMENT, LawKind.LQR_INTEGRAL, LawKind.DEADBEAT)


class ExecutorKind(enum.Enum):
    PROCESS = "process"
    THREAD = "thread"
    DASK = "dask"
    SERIAL = "serial"


# option name -> (python type(s), check, description) per law kind
_NUM = (int, float)
_GAIN_OPTS = {"gamma_min": _NUM, "gamma_max": _NUM, "rho": _NUM, "nominal": _NUM}
LAW_OPTIONS: dict[LawKind, dict[str, Any]] = {
    LawKind.PAPER: dict(_GAIN_OPTS, label=str),
    LawKind.PAPER_FIXED_GAIN: {"gamma": _NUM, "label": str},
    LawKind.GRADIENT: {"gamma": _NUM, "label": str},
    LawKind.DEAD_ZONE: {"gamma": _NUM, "label": str},
    LawKind.SIGMA: {"gamma": _NUM, "sigma": _NUM, "label": str},
    LawKind.PROJECTION: {"gamma": _NUM, "lower": list, "upper": list, "box_margin": _NUM, "label": str},
    LawKind.RLS: {"forgetting": _NUM, "p0": _NUM, "trace_max": _NUM, "label": str},
    LawKind.POLE_PLACEMENT: {"model": str, "poles": list, "label": str},
    LawKind.LQR_INTEGRAL: {"model": str, "R": _NUM, "label": str},
    LawKind.DEADBEAT: {"model": str, "label": str},
}
DESIGN_MODELS = ("initial", "true")


@dataclass(frozen=True)
class PlantSpec:
    name: str
    basis: BasisKind
    theta: tuple
    b: float
    N: int = 1
    degree: int = 1

    def build(self):
        from .basis import Basis
        from .plant import Plant

        if self.basis is BasisKind.PAPER:
            basis = Basis.paper()
        elif self.basis is BasisKind.LINEAR:
            basis = Basis.linear(self.N)
        else:
            basis = Basis.polynomial(self.degree, N=self.N)
        return Plant(theta=list(self.theta), b=self.b, basis=basis)

    @property
    def d(self) -> int:
        if self.basis is BasisKind.PAPER:
            return 1
        if self.basis is BasisKind.LINEAR:
            return self.N
        return self.N * self.degree


@dataclass(frozen=True)
class ScenarioSpec:
    """Signals of one scenario; each run draws its own PRBS start and delta_t sequence."""

    name: str
    amplitude: float = 0.5
    """eps (6): v_t is a PRBS of values +-amplitude."""
    delta_max: float = 1.0
    """D (7b): delta_t uniform on [0, delta_max], Delta_t = delta_t g_t."""
    G: float = 1.0
    omega: float = 0.6
    prbs_bits: int = 10
    setpoints: tuple = ((0, 1.0), (41, 5.0))
    initial: tuple = (1.5, 0.5, 0.0, 0.0)


@dataclass(frozen=True)
class LawSpec:
    kind: LawKind
    options: tuple = ()
    """(name, value) pairs, validated against LAW_OPTIONS."""

    @property
    def opts(self) -> dict:
        return dict(self.options)

    @property
    def label(self) -> str:
        return self.opts.get("label", self.kind.value)


@dataclass(frozen=True)
class CampaignSettings:
    name: str = "campaign"
    runs: int = 20
    steps: int = 200
    seed: int = 0
    tail: float = 0.2
    """Fraction of the horizon used for tail metrics."""
    divergence_threshold: float = 1e6
    """A run whose |y| or |u| exceeds this counts as diverged (as does a non-finite state)."""
    chunk_size: int = 64
    """Runs per task handed to the executor (results do not depend on it)."""
    trace_points: int = 200
    """Samples kept per run of ||estimate|| and |e| for the plots."""


@dataclass(frozen=True)
class CampaignConfig:
    settings: CampaignSettings
    plants: tuple
    scenarios: tuple
    laws: tuple

    @property
    def cells(self) -> list[tuple[int, int, int]]:
        """(plant index, scenario index, law index) for every cell, in a fixed order."""
        return list(
            itertools.product(range(len(self.plants)), range(len(self.scenarios)), range(len(self.laws)))
        )


# -- validation helpers ----------------------------------------------------------------------


def _type_name(t):
    if isinstance(t, tuple):
        return " or ".join(x.__name__ for x in t)
    return t.__name__


def _get(table: dict, key: str, where: str, types, default=None, required=False):
    if key not in table:
        if required:
            raise ConfigError(f"{where}.{key}", "a value (required key missing)", None)
        return default
    value = table[key]
    if isinstance(value, bool) and bool not in (types if isinstance(types, tuple) else (types,)):
        raise ConfigTypeError(f"{where}.{key}", f"a {_type_name(types)}", value)
    if not isinstance(value, types):
        raise ConfigTypeError(f"{where}.{key}", f"a {_type_name(types)}", value)
    return value


def _finite(name, value):
    if not math.isfinite(float(value)):
        raise ConfigError(name, "a finite number", value)
    return float(value)


def _unknown(table: dict, allowed, where: str):
    extra = sorted(set(table) - set(allowed))
    if extra:
        raise ConfigError(
            f"{where}.{extra[0]}",
            f"one of the keys {', '.join(sorted(allowed))} (unknown key)",
            table[extra[0]],
        )


def _enum(kind, value, name):
    if not isinstance(value, str):
        raise ConfigTypeError(name, "a string", value)
    for m in kind:
        if m.value == value:
            return m
    raise ConfigError(name, "one of " + ", ".join(repr(m.value) for m in kind), value)


def _vector(name, value, length=None):
    if not isinstance(value, list) or not all(isinstance(x, _NUM) and not isinstance(x, bool) for x in value):
        raise ConfigTypeError(name, "a list of numbers", value)
    if length is not None and len(value) != length:
        raise ConfigError(name, f"a list of {length} numbers", value)
    return tuple(_finite(f"{name}[{i}]", x) for i, x in enumerate(value))


_SETTINGS_KEYS = {
    "name": str,
    "runs": int,
    "steps": int,
    "seed": int,
    "tail": _NUM,
    "divergence_threshold": _NUM,
    "chunk_size": int,
    "trace_points": int,
}


def _settings(table: dict) -> CampaignSettings:
    where = "campaign"
    if not isinstance(table, dict):
        raise ConfigTypeError(where, "a table", table)
    _unknown(table, _SETTINGS_KEYS, where)
    kw = {}
    for key, types in _SETTINGS_KEYS.items():
        if key in table:
            kw[key] = _get(table, key, where, types)
    for key in ("runs", "steps", "chunk_size", "trace_points"):
        if key in kw and kw[key] < 1:
            raise ConfigError(f"{where}.{key}", "an integer >= 1", kw[key])
    if "seed" in kw and kw["seed"] < 0:
        raise ConfigError(f"{where}.seed", "a non-negative integer", kw["seed"])
    if "tail" in kw and not (0 < kw["tail"] <= 1):
        raise ConfigError(f"{where}.tail", "a fraction in (0, 1]", kw["tail"])
    if "divergence_threshold" in kw and not (
        _finite(f"{where}.divergence_threshold", kw["divergence_threshold"]) > 0
    ):
        raise ConfigError(f"{where}.divergence_threshold", "a positive number", kw["divergence_threshold"])
    return CampaignSettings(**kw)


_PLANT_KEYS = {"name": str, "basis": str, "theta": list, "b": _NUM, "N": int, "degree": int}


def _plant(table, i) -> PlantSpec:
    where = f"plants[{i}]"
    if not isinstance(table, dict):
        raise ConfigTypeError(where, "a table", table)
    _unknown(table, _PLANT_KEYS, where)
    basis = _enum(BasisKind, _get(table, "basis", where, str, "paper"), f"{where}.basis")
    N = _get(table, "N", where, int, 1)
    degree = _get(table, "degree", where, int, 1)
    if N < 1:
        raise ConfigError(f"{where}.N", "an integer >= 1", N)
    if degree < 1:
        raise ConfigError(f"{where}.degree", "an integer >= 1", degree)
    if basis is BasisKind.PAPER and N != 1:
        raise ConfigError(f"{where}.N", "N = 1 for the paper basis", N)
    spec = PlantSpec(
        name=_get(table, "name", where, str, f"plant{i}"), basis=basis, theta=(), b=1.0, N=N, degree=degree
    )
    theta = _vector(f"{where}.theta", _get(table, "theta", where, list, required=True), spec.d)
    b = _finite(f"{where}.b", _get(table, "b", where, _NUM, required=True))
    if b == 0:
        raise ConfigError(f"{where}.b", "a nonzero control gain b != 0 (either sign)", b)
    return PlantSpec(name=spec.name, basis=basis, theta=theta, b=b, N=N, degree=degree)


_SCEN_KEYS = {
    "name": str,
    "amplitude": (*_NUM, list),
    "delta_max": (*_NUM, list),
    "G": (*_NUM, list),
    "omega": (*_NUM, list),
    "prbs_bits": int,
    "setpoints": list,
    "initial": list,
}
_SWEEPABLE = ("amplitude", "delta_max", "G", "omega")


def _scenarios(table, i, d_values) -> list[ScenarioSpec]:
    where = f"scenarios[{i}]"
    if not isinstance(table, dict):
        raise ConfigTypeError(where, "a table", table)
    _unknown(table, _SCEN_KEYS, where)
    name = _get(table, "name", where, str, f"scenario{i}")
    grid = {}
    for key in _SWEEPABLE:
        value = _get(table, key, where, _SCEN_KEYS[key], getattr(ScenarioSpec, key))
        values = value if isinstance(value, list) else [value]
        if not values:
            raise ConfigError(f"{where}.{key}", "a number or a non-empty list of numbers", value)
        out = []
        for j, x in enumerate(values):
            k = f"{where}.{key}" + (f"[{j}]" if isinstance(value, list) else "")
            if isinstance(x, bool) or not isinstance(x, _NUM):
                raise ConfigTypeError(k, "a number", x)
            x = _finite(k, x)
            if key in ("amplitude", "delta_max", "G") and x < 0:
                raise ConfigError(k, "a non-negative number (a bound)", x)
            out.append(x)
        grid[key] = out
    bits = _get(table, "prbs_bits", where, int, 10)
    from .signals import LFSR_TAPS

    if bits not in LFSR_TAPS:
        raise ConfigError(f"{where}.prbs_bits", f"one of {sorted(LFSR_TAPS)}", bits)
    sp = _get(table, "setpoints", where, list, [list(p) for p in ScenarioSpec.setpoints])
    setpoints = []
    for j, p in enumerate(sp):
        k = f"{where}.setpoints[{j}]"
        if (
            not isinstance(p, list)
            or len(p) != 2
            or isinstance(p[0], bool)
            or not isinstance(p[0], int)
            or isinstance(p[1], bool)
            or not isinstance(p[1], _NUM)
        ):
            raise ConfigTypeError(k, "a pair [t_start (integer), value]", p)
        setpoints.append((int(p[0]), _finite(k, p[1])))
    starts = [p[0] for p in setpoints]
    if not starts or starts[0] != 0 or any(b <= a for a, b in zip(starts, starts[1:], strict=False)):
        raise ConfigError(f"{where}.setpoints", "strictly ascending start times beginning at 0", sp)
    init = _get(table, "initial", where, list, list(ScenarioSpec.initial))
    nested = bool(init) and all(isinstance(r, list) for r in init)
    inits = init if nested else [init]
    initials = []
    for j, row in enumerate(inits):
        k = f"{where}.initial" + (f"[{j}]" if nested else "")
        vec = _vector(k, row)
        if len(vec) - 3 not in d_values:
            raise ConfigError(
                k,
                f"[theta_1..theta_d, b, D, eps] of length d + 3 = "
                f"{' or '.join(str(dv + 3) for dv in sorted(d_values))}",
                row,
            )
        dd = len(vec) - 3
        if vec[dd] == 0:
            raise ConfigError(k, "a nonzero initial b_0 (12)", vec[dd])
        if vec[dd + 1] < 0 or vec[dd + 2] < 0:
            raise ConfigError(k, "non-negative initial D_0 and eps_0", vec)
        initials.append(vec)
    out = []
    keys = list(grid)
    combos = list(itertools.product(*(grid[k] for k in keys), range(len(initials))))
    for combo in combos:
        vals = dict(zip(keys, combo[:-1], strict=False))
        suffix = ",".join(f"{k}={vals[k]:g}" for k in keys if len(grid[k]) > 1)
        if len(initials) > 1:
            suffix += ("," if suffix else "") + f"init{combo[-1]}"
        out.append(
            ScenarioSpec(
                name=name + (f"[{suffix}]" if suffix else ""),
                prbs_bits=bits,
                setpoints=tuple(setpoints),
                initial=initials[combo[-1]],
                **vals,
            )
        )
    return out


def _law(entry, i) -> LawSpec:
    where = f"laws[{i}]"
    if isinstance(entry, str):
        entry = {"kind": entry}
    if not isinstance(entry, dict):
        raise ConfigTypeError(where, "a law name or a table with 'kind'", entry)
    kind = _enum(LawKind, _get(entry, "kind", where, str, required=True), f"{where}.kind")
    allowed = LAW_OPTIONS[kind]
    opts = {k: val for k, val in entry.items() if k != "kind"}
    _unknown(opts, allowed, where)
    for key, val in opts.items():
        types = allowed[key]
        if isinstance(val, bool) or not isinstance(val, types):
            raise ConfigTypeError(f"{where}.{key}", f"a {_type_name(types)}", val)
        if isinstance(val, float):
            _finite(f"{where}.{key}", val)
    if kind is LawKind.PROJECTION and not ({"lower", "upper"} <= set(opts) or "box_margin" in opts):
        missing = "lower" if "lower" not in opts else "upper"
        raise ConfigError(
            f"{where}.{missing}",
            "the known parameter box (lower and upper, or box_margin "
            "around the true parameters): projection needs it (missing bound)",
            None,
        )
    if "model" in opts and opts["model"] not in DESIGN_MODELS:
        raise ConfigError(
            f"{where}.model", "'initial' (design on the initial estimates) or 'true' (oracle)", opts["model"]
        )
    for key in ("lower", "upper", "poles"):
        if key in opts:
            opts[key] = list(_vector(f"{where}.{key}", opts[key]))
    opts = {k: tuple(val) if isinstance(val, list) else val for k, val in opts.items()}
    # validate the option values by building the law once on a dummy d = 1 problem
    spec = LawSpec(kind=kind, options=tuple(sorted(opts.items())))
    return spec


def check_law_options(spec: LawSpec, where: str, plants, scenarios):
    """Build the law for every plant and scenario (no compilation) to reject impossible
    option values before anything runs, naming the option."""
    from . import campaign

    for plant in plants:
        for scen in scenarios:
            try:
                campaign.build_law(spec, plant, scen)
            except (ValidationError, ParameterTypeError) as exc:
                key = getattr(exc, "parameter", "?")
                raise ConfigError(f"{where}.{key}", exc.expected, exc.received) from None
            except Exception as exc:  # a design that fails on this plant (python-control error)
                raise ConfigError(where, f"a law that can be built for plant {plant.name!r} and scenario "
                                  f"{scen.name!r}", f"{type(exc).__name__}: {exc}") from None


def parse_config(data: dict) -> CampaignConfig:
    """Validate a parsed TOML document (a dict) into a CampaignConfig."""
    if not isinstance(data, dict):
        raise ConfigTypeError("config", "a table", data)
    _unknown(data, ("campaign", "plants", "scenarios", "laws"), "config")
    settings = _settings(data.get("campaign", {}))
    for key in ("plants", "scenarios", "laws"):
        if key not in data:
            raise ConfigError(key, f"at least one entry in [[{key}]] (required key missing)", None)
        if not isinstance(data[key], list) or not data[key]:
            raise ConfigTypeError(key, "a non-empty array of tables", data[key])
    plants = tuple(_plant(t, i) for i, t in enumerate(data["plants"]))
    d_values = {p.d for p in plants}
    if len(d_values) > 1:
        raise ConfigError(
            "plants",
            "plants with the same number of basis functions d (the initial estimates are shared)",
            sorted(d_values),
        )
    scenarios = tuple(s for i, t in enumerate(data["scenarios"]) for s in _scenarios(t, i, d_values))
    laws = tuple(_law(t, i) for i, t in enumerate(data["laws"]))
    for i, spec in enumerate(laws):
        check_law_options(spec, f"laws[{i}]", plants, scenarios)
    labels = [law.label for law in laws]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise ConfigError("laws", "distinct labels (set 'label' to tell apart two laws of one kind)", dup)
    if settings.steps < max(s.setpoints[-1][0] for s in scenarios):
        raise ConfigError("campaign.steps", "a horizon covering every set-point start time", settings.steps)
    return CampaignConfig(settings=settings, plants=plants, scenarios=scenarios, laws=laws)


def _toml():
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    import tomli  # pragma: no cover (Python 3.10)

    return tomli


def load_config(path) -> CampaignConfig:
    """Read and validate a TOML campaign file."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("config", "an existing TOML file", str(path))
    toml = _toml()
    try:
        data = toml.loads(path.read_text())
    except toml.TOMLDecodeError as exc:
        raise ConfigError("config", "valid TOML", f"{path}: {exc}") from None
    return parse_config(data)


def loads_config(text: str) -> CampaignConfig:
    """Parse and validate TOML text."""
    toml = _toml()
    try:
        data = toml.loads(text)
    except toml.TOMLDecodeError as exc:
        raise ConfigError("config", "valid TOML", str(exc)) from None
    return parse_config(data)
