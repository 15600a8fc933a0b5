"""Reading a campaign: TOML into a validated :class:`~symadapt.campaign.spec.CampaignConfig`.

Scenario fields given as lists expand into a grid (e.g. ``G = [1.0, 3.0]`` gives two
scenarios). The keys a ``[[laws]]`` table may hold are ``kind``, ``label`` and the options
of that kind in :data:`symadapt.registry.LAWS`; a ``[[plants]]`` table holds ``name``,
``basis``, ``theta``, ``b`` and the options of its basis kind in
:data:`symadapt.registry.BASES` (``N`` for ``linear``, ``degree`` and ``N`` for
``polynomial``). Every error names the key as written in the file (``scenarios[1].G``,
``laws[2].forgetting``) and the problem, and is raised while loading: every law is built
once for every plant and scenario, so nothing runs on a bad file.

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

import itertools
import math
from dataclasses import asdict, replace
from importlib import resources
from pathlib import Path

from .. import _tables
from .._tables import NUM as _NUM
from .._tables import ConfigError, ConfigTypeError
from .._tables import checked as _checked
from .._tables import get as _get
from .._tables import kind as _kind
from .._tables import toml_data as _toml_data
from .._tables import unknown as _unknown
from ..controller import ActuatorLimits
from ..errors import ParameterTypeError
from ..registry import BASES, GAINS, LAWS
from . import limits
from .spec import CampaignConfig, CampaignSettings, LawSpec, PlantSpec, ScenarioSpec, build_law


def _finite(name, value):
    return _tables.finite(name, value, limits.MAX_MAGNITUDE)


def _vector(name, value, length=None):
    return _tables.vector(name, value, length, limits.MAX_MAGNITUDE)


# -- tables ----------------------------------------------------------------------------------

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
    kw = {key: _get(table, key, where, types) for key, types in _SETTINGS_KEYS.items() if key in table}
    for key in ("runs", "steps", "chunk_size", "trace_points"):
        if key in kw and kw[key] < 1:
            raise ConfigError(f"{where}.{key}", "an integer >= 1", kw[key])
    if "seed" in kw and not 0 <= kw["seed"] <= limits.MAX_SEED:
        raise ConfigError(f"{where}.seed", "an integer in [0, 2**63 - 1]", kw["seed"])
    if "name" in kw and not kw["name"].strip():
        raise ConfigError(f"{where}.name", "a non-empty name", kw["name"])
    if "tail" in kw and not (0 < kw["tail"] <= 1):
        raise ConfigError(f"{where}.tail", "a fraction in (0, 1]", kw["tail"])
    if "divergence_threshold" in kw and not (
        _finite(f"{where}.divergence_threshold", kw["divergence_threshold"]) > 0
    ):
        raise ConfigError(f"{where}.divergence_threshold", "a positive number", kw["divergence_threshold"])
    return CampaignSettings(**kw)


_PLANT_KEYS = {"name": str, "basis": str, "theta": list, "b": _NUM}


#: the folder a campaign file's relative model paths are read from (load_config sets it to the file's)
_BASE = [Path(".")]


def _model_plant(table: dict, where: str) -> PlantSpec:
    """``[[plants]] model = "FILE"``: the plant (basis, theta, b) of a model file (docs/model_file.md)."""
    import tomllib

    from ..model import load_model

    _unknown(table, ("model", "name"), where)
    given = _get(table, "model", where, str, required=True)
    path = Path(given) if Path(given).is_absolute() else _BASE[-1] / given
    try:
        model = load_model(path)
    except (ConfigError, ConfigTypeError) as exc:
        raise ConfigError(f"{where}.model", "a valid model file", str(exc)) from None
    raw = tomllib.loads(path.read_text(encoding="utf-8"))["plant"]  # the texts load_model just accepted
    spec = PlantSpec(name=_get(table, "name", where, str, model.plant.name), basis=BASES["expressions"],
                     theta=tuple(float(t) for t in model.plant.theta), b=float(model.plant.b),
                     options=(("phi", "; ".join(raw["phi"])), ("N", int(raw["N"]))))
    return spec


def _plant(table, i) -> PlantSpec:
    where = f"plants[{i}]"
    if not isinstance(table, dict):
        raise ConfigTypeError(where, "a table", table)
    if "model" in table:
        return _model_plant(table, where)
    basis = _kind(BASES, table, "basis", where, "paper")
    _unknown(table, (*_PLANT_KEYS, *basis.option_names()), where)
    given = {k: table[k] for k in basis.option_names() if k in table}
    options = _checked(lambda: basis.resolve(given, where=where))
    spec = PlantSpec(name=_get(table, "name", where, str, f"plant{i}"), basis=basis, theta=(), b=1.0,
                     options=tuple(options.items()))
    d = _checked(lambda: spec.d, where)  # the basis builder names its own option (N, degree)
    theta = _vector(f"{where}.theta", _get(table, "theta", where, list, required=True), d)
    b = _finite(f"{where}.b", _get(table, "b", where, _NUM, required=True))
    if b == 0:
        raise ConfigError(f"{where}.b", "a nonzero control gain b != 0 (either sign)", b)
    return replace(spec, theta=theta, b=b)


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


def _sweep(table, key, where) -> list[float]:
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
    return out


def _setpoints(table, where) -> tuple:
    sp = _get(table, "setpoints", where, list, [list(p) for p in ScenarioSpec.setpoints])
    setpoints = []
    for j, p in enumerate(sp):
        k = f"{where}.setpoints[{j}]"
        if (not isinstance(p, list) or len(p) != 2 or isinstance(p[0], bool) or not isinstance(p[0], int)
                or isinstance(p[1], bool) or not isinstance(p[1], _NUM)):
            raise ConfigTypeError(k, "a pair [t_start (integer), value]", p)
        setpoints.append((int(p[0]), _finite(k, p[1])))
    starts = [p[0] for p in setpoints]
    if not starts or starts[0] != 0 or any(b <= a for a, b in zip(starts, starts[1:], strict=False)):
        raise ConfigError(f"{where}.setpoints", "strictly ascending start times beginning at 0", sp)
    return tuple(setpoints)


def _initials(table, where, d_values) -> list[tuple]:
    init = _get(table, "initial", where, list, list(ScenarioSpec.initial))
    nested = bool(init) and all(isinstance(r, list) for r in init)
    initials = []
    for j, row in enumerate(init if nested else [init]):
        k = f"{where}.initial" + (f"[{j}]" if nested else "")
        vec = _vector(k, row)
        if len(vec) - 3 not in d_values:
            lengths = " or ".join(str(dv + 3) for dv in sorted(d_values))
            raise ConfigError(k, f"[theta_1..theta_d, b, D, eps] of length d + 3 = {lengths}", row)
        dd = len(vec) - 3
        if vec[dd] == 0:
            raise ConfigError(k, "a nonzero initial b_0 (12)", vec[dd])
        if vec[dd + 1] < 0 or vec[dd + 2] < 0:
            raise ConfigError(k, "non-negative initial D_0 and eps_0", vec)
        initials.append(vec)
    return initials


def _scenarios(table, i, d_values) -> list[ScenarioSpec]:
    where = f"scenarios[{i}]"
    if not isinstance(table, dict):
        raise ConfigTypeError(where, "a table", table)
    _unknown(table, _SCEN_KEYS, where)
    name = _get(table, "name", where, str, f"scenario{i}")
    grid = {key: _sweep(table, key, where) for key in _SWEEPABLE}
    bits = _get(table, "prbs_bits", where, int, 10)
    from ..signals import LFSR_TAPS

    if bits not in LFSR_TAPS:
        raise ConfigError(f"{where}.prbs_bits", f"one of {sorted(LFSR_TAPS)}", bits)
    setpoints = _setpoints(table, where)
    initials = _initials(table, where, d_values)
    count = math.prod(len(v) for v in grid.values()) * len(initials)
    if count > limits.MAX_SCENARIOS:  # counted before expanding
        raise ConfigError(where, f"sweeps expanding to at most {limits.MAX_SCENARIOS} scenarios",
                          f"{count} scenarios")
    out = []
    for combo in itertools.product(*grid.values(), range(len(initials))):
        vals = dict(zip(grid, combo[:-1], strict=True))
        suffix = ",".join(f"{k}={vals[k]:g}" for k in grid if len(grid[k]) > 1)
        if len(initials) > 1:
            suffix += ("," if suffix else "") + f"init{combo[-1]}"
        out.append(ScenarioSpec(name=name + (f"[{suffix}]" if suffix else ""), prbs_bits=bits,
                                setpoints=setpoints, initial=initials[combo[-1]], **vals))
    return out


_LAW_KEYS = ("kind", "label", "u_limits", "du_max")


def _model_law(table: dict, where: str) -> dict:
    """``[[laws]] model = "FILE"`` (no ``kind``): the law of a model file as a ``[[laws]]`` table.

    The model's ``[law]`` (docs/model_file.md): ``kind = "adaptive"`` (the default) with a
    singularity-avoiding gain is the registry's ``paper`` law, with a fixed gain
    ``paper-fixed-gain``, each with the model's variant and gain options; any other kind is
    that registry law with its options. The law is built for every cell from the cell's plant
    and scenario, as a law written in the campaign file is.
    """
    import tomllib

    from ..model import load_model

    given = _get(table, "model", where, str, required=True)
    path = Path(given) if Path(given).is_absolute() else _BASE[-1] / given
    try:
        load_model(path)
    except (ConfigError, ConfigTypeError) as exc:
        raise ConfigError(f"{where}.model", "a valid model file", str(exc)) from None
    law = dict(tomllib.loads(path.read_text(encoding="utf-8")).get("law", {}))  # what load_model accepted
    kind = law.pop("kind", "adaptive")
    if kind == "adaptive":
        gain = dict(law.pop("gain", {}))
        gkind = GAINS[gain.pop("kind", "avoid")].name
        kind = "paper" if gkind == "avoid" else "paper-fixed-gain"
        law = {**gain, **law}
    extra = {k: table[k] for k in ("label", "u_limits", "du_max") if k in table}
    return {"kind": kind, **law, "label": table.get("label", path.stem), **extra}


def _law(entry, i) -> LawSpec:
    where = f"laws[{i}]"
    if isinstance(entry, str):
        entry = {"kind": entry}
    if not isinstance(entry, dict):
        raise ConfigTypeError(where, "a law name or a table with 'kind'", entry)
    if "model" in entry and "kind" not in entry:  # a model file (with a kind, `model` is that law's option)
        _unknown(entry, ("model", "label", "u_limits", "du_max"), where)
        entry = _model_law(entry, where)
    kind = _kind(LAWS, entry, "kind", where)
    _unknown(entry, (*_LAW_KEYS, *kind.option_names()), where)
    label = _get(entry, "label", where, str, kind.name)
    given = {k: val for k, val in entry.items() if k not in _LAW_KEYS}
    checked = _checked(lambda: kind.resolve(given, where=where))  # names, types, required options
    u_limits = _get(entry, "u_limits", where, list, None)
    du_max = _get(entry, "du_max", where, _NUM, None)
    if u_limits is not None:
        u_limits = tuple(u_limits)
    _checked(lambda: ActuatorLimits.of(u_limits, du_max), where)  # (lo < hi, du_max > 0), named
    return LawSpec(kind=kind, options=tuple(sorted((k, checked[k]) for k in given)), label=label,
                   u_limits=u_limits, du_max=du_max)


def check_law_options(spec: LawSpec, where: str, plants, scenarios) -> None:
    """Build the law for every plant and scenario (no compilation) to reject impossible
    option values before anything runs, naming the option.

    Parameters
    ----------
    spec : LawSpec
        The law.
    where : str
        How the file names the law (``laws[2]``).
    plants : sequence of PlantSpec
        The campaign's plants.
    scenarios : sequence of ScenarioSpec
        The campaign's scenarios.

    Raises
    ------
    ConfigError
        An option value the law kind rejects (``where.option``), or a law that cannot be
        built for one of the plants and scenarios (a design that fails there).
    ConfigTypeError
        An option value of a type the law kind rejects.
    """
    for plant in plants:
        built = plant.build()
        for scen in scenarios:
            try:
                _checked(lambda p=plant, s=scen, b=built: build_law(spec, p, s, built_plant=b), where)
            except (ConfigError, ConfigTypeError):
                raise
            except Exception as exc:  # a design that fails on this plant (python-control error)
                raise ConfigError(where, f"a law that can be built for plant {plant.name!r} and scenario "
                                  f"{scen.name!r}", f"{type(exc).__name__}: {exc}") from None


def check_size(settings: CampaignSettings, cells: int) -> None:
    """Reject a campaign beyond the limits of :mod:`symadapt.campaign.limits` (before anything runs).

    Parameters
    ----------
    settings : CampaignSettings
        Runs, steps, chunk size and trace points.
    cells : int
        Plants x scenarios x laws.

    Raises
    ------
    ConfigError
        Too many cells, simulated steps, result bytes or task bytes (the message states
        the limit).
    """
    problem = limits.size_problem(settings.runs, settings.steps, settings.chunk_size, settings.trace_points, cells)
    if problem is not None:
        raise ConfigError(*problem)


def _check_horizon(settings: CampaignSettings, scenarios) -> None:
    if settings.steps < max(s.setpoints[-1][0] for s in scenarios):
        raise ConfigError("campaign.steps", "a horizon covering every set-point start time", settings.steps)


# -- entry points ----------------------------------------------------------------------------


def parse_config(data: dict) -> CampaignConfig:
    """Validate a parsed TOML document into a campaign.

    Parameters
    ----------
    data : dict
        The document: tables ``campaign`` (optional), ``plants``, ``scenarios``, ``laws``.

    Returns
    -------
    CampaignConfig
        The campaign; a scenario with list-valued fields becomes one scenario per
        combination.

    Raises
    ------
    ConfigError
        A missing, unknown or inadmissible key (the message names it as written).
    ConfigTypeError
        A value of the wrong type.
    """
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
        raise ConfigError("plants", "plants with the same number of basis functions d (the initial estimates "
                          "are shared)", sorted(d_values))
    scenarios = []
    for i, t in enumerate(data["scenarios"]):
        scenarios += _scenarios(t, i, d_values)
        if len(scenarios) > limits.MAX_SCENARIOS:
            raise ConfigError("scenarios", f"at most {limits.MAX_SCENARIOS} scenarios after the sweeps",
                              f"{len(scenarios)} or more")
    scenarios = tuple(scenarios)
    laws = tuple(_law(t, i) for i, t in enumerate(data["laws"]))
    for i, spec in enumerate(laws):
        check_law_options(spec, f"laws[{i}]", plants, scenarios)
    labels = [law.label for law in laws]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise ConfigError("laws", "distinct labels (set 'label' to tell apart two laws of one kind)", dup)
    _check_horizon(settings, scenarios)
    check_size(settings, len(plants) * len(scenarios) * len(laws))
    return CampaignConfig(settings=settings, plants=plants, scenarios=scenarios, laws=laws)


def load_config(path, *, model=None) -> CampaignConfig:
    """Read and validate a TOML campaign file: :func:`loads_config` of its text.

    Parameters
    ----------
    path : str or os.PathLike
        Where the TOML document is.
    model : str or os.PathLike, optional
        A model file (docs/model_file.md) whose plant replaces the file's ``[[plants]]``,
        whose initial estimate replaces every scenario's ``initial``, and whose law joins the
        file's ``[[laws]]`` (labelled by the file's stem; unless a ``[[laws]]`` table names
        that file already) (``symadapt campaign --model FILE``). A ``[[plants]]`` table may
        also name one: ``model = "FILE"`` (relative to the campaign file), with an optional
        ``name``; so may a ``[[laws]]`` table without ``kind``: ``model = "FILE"``, with
        optional ``label`` (default the file's stem), ``u_limits`` and ``du_max``.

    Returns
    -------
    CampaignConfig
        The campaign the file describes.

    Raises
    ------
    ConfigError, ConfigTypeError
        There is no such file (``config``), or as :func:`loads_config`.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError("config", "an existing TOML file", str(path))
    if model is not None and not isinstance(model, (str, Path)):
        raise ConfigTypeError("model", "a model file path (str or pathlib.Path)", model)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError("config", "a UTF-8 text file (TOML)", f"{path}: undecodable byte at {exc.start}") from None
    except OSError as exc:
        raise ConfigError("config", "a readable TOML file", f"{path} ({exc.strerror or exc})") from None
    data = _toml_data(text, f"{path}: ")
    if model is not None:  # the model's plant replaces the file's [[plants]], its initial estimate theirs
        from ..model import load_model

        try:
            first = [float(v) for v in load_model(model).initial]
        except (ConfigError, ConfigTypeError) as exc:
            raise ConfigError("model", "a valid model file", str(exc)) from None
        resolved = str(Path(model).resolve())
        data["plants"] = [{"model": resolved}]
        for table in data.get("scenarios") or []:
            if isinstance(table, dict):
                table["initial"] = first
        laws = data.get("laws")
        if isinstance(laws, list) and not any(isinstance(t, dict) and "model" in t and "kind" not in t and
                                              (path.parent / str(t["model"])).resolve() == Path(resolved)
                                              for t in laws):
            data["laws"] = [*laws, {"model": resolved}]  # the model's law joins the campaign's
    _BASE.append(path.parent)
    try:
        return parse_config(data)
    finally:
        _BASE.pop()


def loads_config(text: str) -> CampaignConfig:
    """Parse and validate TOML text: :func:`parse_config` of the parsed document.

    Parameters
    ----------
    text : str
        A TOML document.

    Returns
    -------
    CampaignConfig
        The campaign, scenario sweeps expanded.

    Raises
    ------
    ConfigError
        The text is not valid TOML (``config``), or as :func:`parse_config`.
    ConfigTypeError
        As :func:`parse_config`.
    """
    return parse_config(_toml_data(text))


def compare_config(*, runs: int | None = None, steps: int | None = None, seed: int | None = None) -> CampaignConfig:
    r"""The built-in comparison campaign (``compare.toml`` of this package).

    The Section 5 plant, a b < 0 variant and a small-gain variant b = 0.2 (the initial
    :math:`b = 0.5` overestimates it: :math:`b_t` must shrink toward the singularity, where the :math:`\gamma` policy
    (25) matters); the Section 5 scenario, larger disturbances, G = 3, and a wrong-sign
    initial b; every law and baseline (fixed-gain designs on the initial estimates,
    linearized at y* = 1).

    Parameters
    ----------
    runs, steps, seed : int, optional
        Replace the file's settings (50 runs of 300 steps, seed 0) when given.

    Returns
    -------
    CampaignConfig
        The campaign.

    Raises
    ------
    ConfigError, ConfigTypeError
        An inadmissible ``runs``, ``steps`` or ``seed`` (named ``campaign.<key>``).
    """
    data = _toml_data(resources.files(__package__).joinpath("compare.toml").read_text())
    overrides = {"runs": runs, "steps": steps, "seed": seed}
    data["campaign"].update({k: v for k, v in overrides.items() if v is not None})
    return parse_config(data)


def with_settings(config: CampaignConfig, **changes) -> CampaignConfig:
    """A copy of ``config`` with some campaign settings replaced, validated as when loading.

    Parameters
    ----------
    config : CampaignConfig
        The campaign.
    **changes
        Settings of :class:`~symadapt.campaign.spec.CampaignSettings` (``runs=200``,
        ``chunk_size=8``, ...).

    Returns
    -------
    CampaignConfig
        The copy.

    Raises
    ------
    ConfigError, ConfigTypeError
        An unknown setting or an inadmissible value (named ``campaign.<key>``).
    """
    if not isinstance(config, CampaignConfig):
        raise ParameterTypeError("config", "a CampaignConfig (see load_config / parse_config)", config)
    settings = _settings({**asdict(config.settings), **changes})
    _check_horizon(settings, config.scenarios)
    check_size(settings, len(config.cells))
    return replace(config, settings=settings)
