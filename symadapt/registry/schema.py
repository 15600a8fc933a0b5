"""The schema of a named kind: :class:`Option`, :class:`Kind`, :class:`LawContext` and the
:class:`Registry` that holds the kinds of one family (see :mod:`symadapt.registry`)."""


from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import ParameterTypeError, ValidationError

REQUIRED = object()
_NUMBER = (int, float)


@dataclass(frozen=True)
class Option:
    """One option of a kind: its name, the Python types it accepts, its default, its help.

    ``types`` (a type or a tuple) are the types a TOML value may have; numbers given as
    ``int`` are accepted where ``float`` is (and converted). ``default`` is
    :data:`REQUIRED` for a mandatory option.

    Parameters
    ----------
    name : str
        The option's name (a keyword argument of the kind's builder).
    types : type or tuple of type
        The accepted types (``float``, ``int``, ``str``, ``list``, ...).
    default : object
        The value used when the option is not given, or :data:`REQUIRED`.
    help : str
        One line for ``--help`` and messages.

    Examples
    --------
    >>> from symadapt.registry import Option
    >>> Option("gamma", float, 1.0).check(2, "fixed.gamma")
    2.0
    >>> Option("poles", list, None).check([0.5, 0.4], "pole-placement.poles")
    (0.5, 0.4)
    """

    name: str
    types: type | tuple = float
    default: Any = REQUIRED
    help: str = ""

    @property
    def accepts(self) -> tuple:
        """The accepted types as a tuple: ``types``, plus ``int`` where ``float`` is accepted and
        ``tuple`` where ``list`` is (a spec stores lists as tuples, to be hashable)."""
        t = self.types if isinstance(self.types, tuple) else (self.types,)
        return (t + ((int,) if float in t and int not in t else ())
                + ((tuple,) if list in t and tuple not in t else ()))

    def check(self, value, where: str):
        """``value`` converted to this option's type, or a typed error naming ``where``.

        An int is converted to float where ``float`` but not ``int`` is declared; a list
        or tuple must hold finite numbers and becomes a tuple of floats; other values are
        returned as they are.

        Parameters
        ----------
        value : object
            The given value.
        where : str
            The name used in errors, e.g. ``"avoid.rho"``.

        Returns
        -------
        object
            The checked value.

        Raises
        ------
        ParameterTypeError
            ``value`` (or an entry of a list) has a type the option does not accept (a bool
            is accepted only where ``bool`` is declared).
        ValidationError
            A float (or an entry of a list) is NaN or infinite.
        """
        if isinstance(value, bool) and bool not in self.accepts:
            raise ParameterTypeError(where, f"a {self.type_name}", value)
        if not isinstance(value, self.accepts):
            raise ParameterTypeError(where, f"a {self.type_name}", value)
        if isinstance(value, float) and not math.isfinite(value):
            raise ValidationError(where, "a finite number", value)
        if isinstance(value, int) and float in self.accepts and int not in (
                self.types if isinstance(self.types, tuple) else (self.types,)):
            return float(value)
        if isinstance(value, (list, tuple)):
            for i, x in enumerate(value):
                if isinstance(x, bool) or not isinstance(x, _NUMBER):
                    raise ParameterTypeError(f"{where}[{i}]", "a number", x)
                if not math.isfinite(x):
                    raise ValidationError(f"{where}[{i}]", "a finite number", x)
            return tuple(float(x) for x in value)
        return value

    @property
    def type_name(self) -> str:
        """The accepted types for messages, e.g. ``"number"``, ``"integer"``, ``"list of numbers"``."""
        t = self.types if isinstance(self.types, tuple) else (self.types,)
        names = {float: "number", int: "integer", str: "string", list: "list of numbers", tuple: "list of numbers",
                 bool: "boolean"}
        return " or ".join(names.get(x, x.__name__) for x in t)


@dataclass(frozen=True)
class Kind:
    """A named kind: ``build(**options)`` (for laws ``build(context, **options)``).

    Made by :meth:`Registry.register`.

    Parameters
    ----------
    family, name : str
        The family (``"gain"``, ``"basis"`` or ``"law"``) and the registered name.
    build : callable
        The builder.
    options : tuple of Option
        The option schema, in the order the command-line spelling gives values.
    help, spelling : str
        One line for ``--help``; how the command line writes the kind.
    adaptive : bool
        False for fixed controllers.
    aliases : tuple of str
        Other names the kind is found under.
    """

    family: str
    name: str
    build: Callable
    options: tuple[Option, ...] = ()
    help: str = ""
    spelling: str = ""
    """How the command line writes it, e.g. ``avoid:NOMINAL,GMIN,GMAX,RHO``."""
    adaptive: bool = True
    """False for fixed controllers (plots of estimate drift skip them)."""
    aliases: tuple[str, ...] = ()

    def option_names(self) -> tuple[str, ...]:
        """The names of :attr:`options`, in order."""
        return tuple(o.name for o in self.options)

    def resolve(self, options: Mapping[str, Any] | None = None, *, where: str | None = None) -> dict:
        """The options with defaults filled in, each checked against the schema.

        Parameters
        ----------
        options : mapping, optional
            The given options by name.
        where : str, optional
            The prefix of the names in errors (default: the kind's name).

        Returns
        -------
        dict
            Every option of the schema: the checked given value (:meth:`Option.check`) or
            the default.

        Raises
        ------
        ValidationError
            An unknown or a missing option (named ``where.option``).
        ParameterTypeError
            An option of the wrong type.
        """
        where = where or self.name
        given = dict(options or {})
        known = {o.name: o for o in self.options}
        unknown = sorted(set(given) - set(known))
        if unknown:
            raise ValidationError(f"{where}.{unknown[0]}",
                                  f"one of the options {', '.join(known) or '(none)'} of {self.family} "
                                  f"{self.name!r} (unknown option)", given[unknown[0]])
        out = {}
        for name, opt in known.items():
            if name in given:
                out[name] = opt.check(given[name], f"{where}.{name}")
            elif opt.default is REQUIRED:
                raise ValidationError(f"{where}.{name}", f"a value for {name} (required by {self.family} "
                                      f"{self.name!r})", None)
            else:
                out[name] = opt.default
        return out


@dataclass(frozen=True)
class LawContext:
    r"""What a law kind may need to know of the problem it is built for.

    Parameters
    ----------
    d : int
        Number of basis functions.
    plant : symadapt.Plant
        The true plant (used only by kinds that declare an oracle or a known box).
    initial : numpy.ndarray
        The initial estimate :math:`[\theta, b, D, \varepsilon]`.
    eps_bound, D_bound : float
        The true disturbance bounds (6), (7b) (a fixed dead zone takes them as known).
    setpoint : float
        The first set-point (fixed-gain designs linearize there).
    """

    d: int
    plant: Any
    initial: np.ndarray
    eps_bound: float
    D_bound: float
    setpoint: float


@dataclass
class Registry:
    """The kinds of one family (``"gain"``, ``"basis"``, ``"law"``), by name.

    ``name in registry`` tests a name or alias; ``registry[name]`` returns its :class:`Kind`.
    The package's registries are :data:`GAINS`, :data:`BASES` and :data:`LAWS`.

    Parameters
    ----------
    family : str
        The family's name, used in messages.
    kinds : dict
        Name or alias -> Kind (filled by :meth:`register`; empty by default).

    Examples
    --------
    >>> from symadapt.registry import BASES, GAINS
    >>> GAINS.names(), GAINS.spellings()
    (['avoid', 'fixed'], 'avoid, avoid:NOMINAL,GMIN,GMAX,RHO or fixed:GAMMA')
    >>> GAINS.parse("fixed:0.5"), BASES.parse("poly:3:2")
    (FixedGain(gamma=0.5), Basis(name='poly3n2', N=2, d=6))
    """

    family: str
    kinds: dict = field(default_factory=dict)

    def register(self, name: str, build: Callable, *, options=(), help: str = "", spelling: str = "",
                 adaptive: bool = True, aliases=()) -> Kind:
        """Add a kind (its name and aliases must be new) and return it.

        Parameters
        ----------
        name : str
            Lower-case letters, digits and '-', starting with a letter.
        build : callable
            ``build(**options)``; for the law family ``build(context, **options)`` with a
            :class:`LawContext`.
        options : sequence of Option
            The option schema, in the order of the command-line values.
        help : str
            One line for ``--help``.
        spelling : str
            How the command line writes it; default ``NAME:OPT1,OPT2,...`` from the
            upper-cased option names (``NAME`` alone without options).
        adaptive : bool
            False for fixed controllers.
        aliases : sequence of str
            Other names for the same kind (not checked against the name pattern).

        Returns
        -------
        Kind
            The registered kind.

        Raises
        ------
        ValidationError
            ``name`` does not match the pattern, or it or an alias is registered already.
        """
        if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9-]*", name):
            raise ValidationError("name", "a lower-case name of letters, digits and '-'", name)
        for n in (name, *aliases):
            if n in self.kinds:
                raise ValidationError("name", f"a {self.family} name not registered yet", n)
        kind = Kind(self.family, name, build, tuple(options), help, spelling or self._spell(name, options),
                    adaptive, tuple(aliases))
        for n in (name, *aliases):
            self.kinds[n] = kind
        return kind

    @staticmethod
    def _spell(name, options) -> str:
        metas = [o.name.upper() for o in options]
        return name + (":" + ",".join(metas) if metas else "")

    def names(self) -> list[str]:
        """The registered names as a list (aliases excluded), in registration order."""
        return list(dict.fromkeys(k.name for k in self.kinds.values()))

    def spellings(self) -> str:
        """'a, b or c': how every kind is written on the command line (one string)."""
        seen = list(dict.fromkeys(k.spelling for k in self.kinds.values()))
        return ", ".join(seen[:-1]) + (" or " if len(seen) > 1 else "") + seen[-1]

    def __contains__(self, name) -> bool:
        """Whether ``name`` is a registered name or alias."""
        return name in self.kinds

    def __getitem__(self, name: str) -> Kind:
        """The :class:`Kind` registered under the name or alias ``name`` (a str).

        Raises
        ------
        ParameterTypeError
            ``name`` is not a string.
        ValidationError
            ``name`` is not registered (the message lists the names).
        """
        if not isinstance(name, str):
            raise ParameterTypeError(self.family, f"a {self.family} name (one of {', '.join(self.names())})", name)
        try:
            return self.kinds[name]
        except KeyError:
            raise ValidationError(self.family, f"one of {', '.join(repr(n) for n in self.names())}", name) from None

    def build(self, name: str, options: Mapping[str, Any] | None = None, *, context: LawContext | None = None,
              where: str | None = None):
        """Build the kind ``name`` with ``options`` (and ``context`` for laws).

        Parameters
        ----------
        name : str
            A registered name or alias.
        options : mapping, optional
            The options by name (checked by :meth:`Kind.resolve`).
        context : LawContext, optional
            Passed as the builder's first argument in the law family (required there by
            the package's law builders); unused otherwise.
        where : str, optional
            The prefix of option names in errors.

        Returns
        -------
        object
            What the builder returns: a GainPolicy, a Basis or an EstimatorLaw.

        Raises
        ------
        ParameterTypeError, ValidationError
            As :meth:`__getitem__` and :meth:`Kind.resolve`; the builder's own typed errors
            (e.g. a gain outside (0, 2), a missing bound) propagate.
        """
        kind = self[name]
        opts = kind.resolve(options, where=where)
        return kind.build(context, **opts) if self.family == "law" else kind.build(**opts)

    def parse(self, text: str):
        """Build a kind from its command-line spelling ``NAME[:V1,V2,...]`` (values in the
        order of the options, separated by ',' or ':'), or ``NAME:opt=value,...``.

        Positional values may be followed by ``opt=value`` items, not the other way round.
        Values are converted to the option's int or float (a string option keeps the text);
        omitted options take their defaults.

        Parameters
        ----------
        text : str
            The spelling.

        Returns
        -------
        object
            The built kind (as :meth:`build`, without a context).

        Raises
        ------
        ParameterTypeError
            ``text`` is not a string.
        ValidationError
            The text is not one of :meth:`spellings` (the message lists them): unknown name
            or option, too many values, a value that is not a number, a required option
            missing. An option value out of range raises the builder's own error, naming
            that option.
        """
        if not isinstance(text, str):
            raise ParameterTypeError(self.family, f"a string: {self.spellings()}", text)
        name, _, rest = text.partition(":")
        bad = ValidationError(self.family, self.spellings(), text)
        if name not in self.kinds:
            raise bad
        kind = self.kinds[name]
        values = [v for v in re.split(r"[:,]", rest)] if rest else []
        opts = {}
        for i, item in enumerate(values):
            key, eq, val = item.partition("=")
            if eq:
                if key not in kind.option_names():
                    raise bad
            else:
                if i >= len(kind.options) or any("=" in v for v in values[:i]):
                    raise bad
                key, val = kind.options[i].name, item
            opt = next(o for o in kind.options if o.name == key)
            opts[key] = _from_text(val, opt, bad)
        try:
            return self.build(name, opts)
        except ValidationError as exc:
            if exc.parameter.startswith(f"{kind.name}."):  # a missing/unknown option: the spelling was wrong
                raise bad from None
            raise


def _from_text(text: str, opt: Option, bad: Exception):
    accepts = opt.accepts
    try:
        if int in accepts and float not in accepts:
            return int(text)
        if float in accepts:
            return float(text)
    except ValueError:
        raise bad from None
    if str in accepts:
        return text
    raise bad
