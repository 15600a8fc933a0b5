"""Reading TOML tables into checked values: the helpers of the campaign and model files.

Every error names the key as written in the file (``plant.theta[1]``, ``laws[2].gamma``),
what it must hold and what it holds (:class:`ConfigError`, :class:`ConfigTypeError`).
"""

from __future__ import annotations

import math
import sys

from .errors import ParameterTypeError, ValidationError


class ConfigError(ValidationError):
    """A configuration file (a campaign or a model) is not admissible (names the key and the problem).

    Parameters
    ----------
    parameter : str
        The key as written in the file, e.g. ``scenarios[1].G``.
    expected : str
        What the key must hold.
    received : object
        What it holds.
    """


class ConfigTypeError(ParameterTypeError):
    """A configuration value has the wrong type.

    Parameters
    ----------
    parameter : str
        The key as written in the file.
    expected : str
        The type it must have.
    received : object
        What it holds.
    """


NUM = (int, float)

_TYPE_WORDS = {"int": "an integer", "float": "a number", "str": "a string", "list": "a list", "dict": "a table",
               "bool": "a boolean"}


def type_name(t) -> str:
    """'a number', 'an integer or a list', ...: the types of a key for messages."""
    names = [x.__name__ for x in (t if isinstance(t, tuple) else (t,))]
    if "int" in names and "float" in names:  # (int, float): a number
        names = [n for n in names if n != "int"]
    return " or ".join(dict.fromkeys(_TYPE_WORDS.get(n, n) for n in names))


def get(table: dict, key: str, where: str, types, default=None, required=False):
    """``table[key]`` checked to be of ``types`` (a bool only where ``bool`` is named), else ``default``."""
    if key not in table:
        if required:
            raise ConfigError(f"{where}.{key}", "a value (required key missing)", None)
        return default
    value = table[key]
    if (isinstance(value, bool) and bool not in (types if isinstance(types, tuple) else (types,))) \
            or not isinstance(value, types):
        raise ConfigTypeError(f"{where}.{key}", type_name(types), value)
    return value


def finite(name: str, value, limit: float | None = None) -> float:
    """``value`` as a finite float (of magnitude at most ``limit`` when given)."""
    try:
        x = float(value)
    except OverflowError:  # an integer too large for a double
        raise ConfigError(name, "a finite number", value) from None
    if not math.isfinite(x):
        raise ConfigError(name, "a finite number", value)
    if limit is not None and abs(x) > limit:
        raise ConfigError(name, f"a number of magnitude at most {limit:g}", value)
    return x


def unknown(table: dict, allowed, where: str) -> None:
    """Refuse the first key of ``table`` (sorted) that is not in ``allowed``."""
    extra = sorted(set(table) - set(allowed))
    if extra:
        prefix = f"{where}." if where else ""
        raise ConfigError(f"{prefix}{extra[0]}", f"one of the keys {', '.join(sorted(allowed))} (unknown key)",
                          table[extra[0]])


def vector(name: str, value, length: int | None = None, limit: float | None = None) -> tuple:
    """A list of finite numbers as a tuple of floats (of ``length`` entries when given)."""
    if not isinstance(value, list) or not all(isinstance(x, NUM) and not isinstance(x, bool) for x in value):
        raise ConfigTypeError(name, "a list of numbers", value)
    if length is not None and len(value) != length:
        raise ConfigError(name, f"a list of {length} numbers", value)
    return tuple(finite(f"{name}[{i}]", x, limit) for i, x in enumerate(value))


def checked(build, where: str | None = None):
    """``build()``, its typed errors turned into config errors; ``where`` prefixes the
    parameter they name (a builder names its own option, the registry's schema check names
    ``where.option`` already)."""
    try:
        return build()
    except ParameterTypeError as exc:
        raise ConfigTypeError(f"{where}.{exc.parameter}" if where else exc.parameter, exc.expected,
                              exc.received) from None
    except ValidationError as exc:
        raise ConfigError(f"{where}.{exc.parameter}" if where else exc.parameter, exc.expected,
                          exc.received) from None


def kind(registry, table: dict, key: str, where: str, default=None, extra=()):
    """The registry kind named by ``table[key]`` (``kind`` of a law, ``basis`` of a plant);
    a name of ``extra`` is returned as the string itself."""
    name = get(table, key, where, str, default, required=default is None)
    if name in extra:
        return name
    if name not in registry:
        raise ConfigError(f"{where}.{key}", "one of " + ", ".join(repr(n) for n in (*extra, *registry.names())),
                          name)
    return registry[name]


def toml_data(text: str, origin: str = "", parameter: str = "config") -> dict:
    """The parsed TOML document of ``text`` (a :class:`ConfigError` naming ``parameter`` if it is not TOML)."""
    if sys.version_info >= (3, 11):
        import tomllib as toml
    else:  # pragma: no cover (Python 3.10)
        import tomli as toml
    try:
        return toml.loads(text)
    except toml.TOMLDecodeError as exc:
        raise ConfigError(parameter, "valid TOML", f"{origin}{exc}") from None
