"""A user's model: the plant, the law, the initial estimate, the bounds and the signals, in one object.

A :class:`Model` is built in Python or read from a TOML file by :func:`load_model` /
:func:`loads_model` (docs/model_file.md gives the schema)::

    [plant]
    N = 2                                        # past outputs in x = [y_{t-1}, ..., y_{t-N}]
    phi = ["sin(x[0])", "x[1] / (1 + x[1]^2)"]   # the basis (2)
    theta = [0.6, 0.25]
    b = -1.3
    eps = 0.05                                   # bound (6) on |v_t|
    D = 0.0                                      # bound (7b) on delta_t
    [law]
    kind = "adaptive"
    variant = "corrected"
    [law.gain]
    kind = "singularity-avoiding"
    nominal = 1.0
    [initial]
    estimate = [0.0, 0.0, -1.0, 0.0, 0.0]        # [theta_1..theta_d, b, D, eps] (19)

Every problem of a file is found while loading and reported in one line naming the file,
the key as written (``plant.phi[1]``, ``law.gain.rho``), what it must hold and what it holds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _tables as tb
from . import _validate as v
from ._tables import ConfigError, ConfigTypeError
from .basis import Basis
from .errors import ParameterTypeError, ShapeError, ValidationError
from .law import AdaptiveLaw, EstimatorLaw, Variant
from .plant import Plant
from .signals import LFSR_TAPS, Scenario, piecewise, prbs, sine_bound, uniform

__all__ = ["Model", "Signals", "load_model", "loads_model", "parse_model"]

#: The law kind of a model file that is the paper's :class:`~symadapt.law.AdaptiveLaw` with
#: a ``variant`` and a ``[law.gain]`` table (any name of :data:`symadapt.registry.LAWS` is
#: accepted too, with its options in ``[law]``).
ADAPTIVE = "adaptive"
# Largest N a model file may declare (x has N entries; a basis is a line, not a data set).
MAX_N = 1000


@dataclass(frozen=True)
class Signals:
    r"""The signals of a model's runs: the shapes of Section 5 with the model's bounds.

    :math:`v_t` is a PRBS of values :math:`\pm\varepsilon` (6), :math:`\delta_t` uniform on :math:`[0, D]`, :math:`g_t
    = |G \sin(\omega t)|`,
    :math:`\Delta_t = \delta_t g_t` (7), :math:`y^*_t` piecewise constant; seeded as :func:`symadapt.paper_scenario`
    (a ``SeedSequence(seed)`` whose two children seed the PRBS and :math:`\delta_t`), so a model of the
    Section 5 plant with :math:`\varepsilon = 0.5`, :math:`D = 1` gives the paper's signals.

    Parameters
    ----------
    steps : int
        The horizon T (>= 1).
    seed : int
        The default seed (>= 0).
    G, omega : float
        The amplitude and frequency of :math:`g_t`.
    prbs_bits : int
        The LFSR length of the PRBS (a key of :data:`symadapt.signals.LFSR_TAPS`).
    setpoints : tuple of (int, float) pairs
        (start time, :math:`y^*`) pairs, start times strictly ascending from 0.

    Raises
    ------
    ParameterTypeError, NonFiniteError, ValidationError
        A field of the wrong type, not finite, or out of range (named by the field).
    """

    steps: int = 100
    seed: int = 0
    G: float = 1.0
    omega: float = 0.6
    prbs_bits: int = 10
    setpoints: tuple = ((0, 1.0), (41, 5.0))

    def __post_init__(self):
        object.__setattr__(self, "steps", v.positive_int("steps", self.steps))
        object.__setattr__(self, "seed", v.positive_int("seed", self.seed, minimum=0))
        object.__setattr__(self, "G", v.real_scalar("G", self.G))
        object.__setattr__(self, "omega", v.real_scalar("omega", self.omega))
        bits = v.positive_int("prbs_bits", self.prbs_bits, minimum=2)
        if bits not in LFSR_TAPS:
            raise ValidationError("prbs_bits", f"one of {sorted(LFSR_TAPS)}", bits)
        object.__setattr__(self, "prbs_bits", bits)
        try:
            pairs = tuple((int(t), float(y)) for t, y in self.setpoints)
        except (TypeError, ValueError):
            raise ParameterTypeError("setpoints", "(start time, value) pairs", self.setpoints) from None
        starts = [t for t, _ in pairs]
        if not starts or starts[0] != 0 or any(b <= a for a, b in zip(starts, starts[1:])):
            raise ValidationError("setpoints", "strictly ascending start times beginning at 0", self.setpoints)
        if not np.all(np.isfinite([y for _, y in pairs])):
            raise ValidationError("setpoints", "finite set-points", self.setpoints)
        object.__setattr__(self, "setpoints", pairs)

    def scenario(self, eps: float, D: float, *, seed: int | None = None, steps: int | None = None,
                 name: str = "model") -> Scenario:
        r"""The signals for t = 0..steps with the bounds :math:`\varepsilon` (6) and :math:`D` (7b).

        Parameters
        ----------
        eps, D : float
            The PRBS amplitude and the upper end of the range of :math:`\delta_t` (>= 0).
        seed, steps : int, optional
            Replace :attr:`seed` and :attr:`steps`.
        name : str
            The scenario's name is ``f"{name}-seed{seed}"``.

        Returns
        -------
        Scenario
            With the true bounds ``eps_bound = eps``, ``D_bound = D``.
        """
        seed = self.seed if seed is None else v.positive_int("seed", seed, minimum=0)
        n = (self.steps if steps is None else v.positive_int("steps", steps)) + 1
        s_prbs, s_delta = (int(c.generate_state(1)[0]) for c in np.random.SeedSequence(seed).spawn(2))
        vt = prbs(n, nbits=self.prbs_bits, amplitude=eps, seed=s_prbs)
        delta = uniform(n, low=0.0, high=D, seed=s_delta)
        g = sine_bound(n, G=self.G, omega=self.omega)
        ystar = piecewise(n, [p for p in self.setpoints if p[0] < n])
        return Scenario(ystar=ystar, v=vt, Delta=delta * g, g=g, eps_bound=eps, D_bound=D, name=f"{name}-seed{seed}")


@dataclass(frozen=True, eq=False)
class Model:
    r"""A plant (3), a law, the initial estimate (19) and the true bounds (6), (7b): one problem.

    Checked once at construction; everything that takes a model trusts it afterwards.

    Parameters
    ----------
    plant : Plant
        The plant, with its basis :math:`\phi` (2), :math:`\theta` and :math:`b`.
    law : EstimatorLaw
        The law (``law.d == plant.d``), e.g. :class:`~symadapt.law.AdaptiveLaw`.
    initial : array_like
        The initial estimate :math:`[\theta_1, \dots, \theta_d, b_0, D_0, \varepsilon_0]` (length d + 3; :math:`b_0 \ne
        0`,
        :math:`D_0 \ge 0`, :math:`\varepsilon_0 \ge 0`), or the law's full state (length ``law.n_estimate``).
    eps, D : float
        The true bounds :math:`\varepsilon` of (6) and :math:`D` of (7b) (>= 0): the amplitude of :math:`v_t` and the
        range
        of :math:`\delta_t` in :meth:`scenario`.
    x0 : array_like, optional
        The initial past outputs :math:`[y_0, \dots, y_{1-N}]` (default zeros).
    signals : Signals
        The shapes of the signals of :meth:`scenario`.

    Raises
    ------
    ParameterTypeError
        ``plant`` is not a Plant, ``law`` not an EstimatorLaw, ``signals`` not Signals.
    ShapeError
        ``law.d != plant.d``; ``initial`` or ``x0`` of the wrong length.
    NonFiniteError, ValidationError
        ``initial``, ``x0``, ``eps`` or ``D`` not finite; :math:`b_0 = 0`, :math:`D_0 < 0`, :math:`\varepsilon_0 < 0`, a
        negative bound.

    Examples
    --------
    >>> import symadapt as sa
    >>> phi = sa.Basis.from_expressions(["sin(x[0])", "x[1] / (1 + x[1]^2)"], N=2, name="sinrat")
    >>> model = sa.Model(plant=sa.Plant(theta=[0.6, 0.25], b=-1.3, basis=phi), law=sa.AdaptiveLaw(2),
    ...                  initial=[0.0, 0.0, -1.0, 0.0, 0.0], eps=0.05, D=0.0)
    >>> model.simulate(steps=50).status
    'completed 50 steps'
    """

    plant: Plant
    law: EstimatorLaw
    initial: np.ndarray
    eps: float = 0.0
    D: float = 0.0
    x0: np.ndarray | None = None
    signals: Signals = field(default_factory=Signals)

    def __post_init__(self):
        if not isinstance(self.plant, Plant):
            raise ParameterTypeError("plant", "a symadapt.Plant", self.plant)
        if not isinstance(self.law, EstimatorLaw):
            raise ParameterTypeError("law", "a symadapt.EstimatorLaw (e.g. AdaptiveLaw(d))", self.law)
        if not isinstance(self.signals, Signals):
            raise ParameterTypeError("signals", "a symadapt.model.Signals", self.signals)
        d = self.plant.d
        if self.law.d != d:
            raise ShapeError("law", f"a law for d = {d} basis functions (the plant's)", f"a law with d = {self.law.d}")
        initial = v.finite_array("initial", self.initial, shape=(None,))
        if initial.shape[0] not in (d + 3, self.law.n_estimate):
            raise ShapeError("initial", f"[theta_1..theta_d, b, D, eps] of length d + 3 = {d + 3}",
                             f"length {initial.shape[0]}")
        if initial[d] == 0:
            raise ValidationError("initial", "a nonzero initial b_0 (12)", initial[d])
        if initial[d + 1] < 0 or initial[d + 2] < 0:
            raise ValidationError("initial", "non-negative initial D_0 and eps_0", initial[d + 1:d + 3].tolist())
        initial.setflags(write=False)
        object.__setattr__(self, "initial", initial)
        for name in ("eps", "D"):
            value = v.real_scalar(name, getattr(self, name))
            if value < 0:
                raise ValidationError(name, "a non-negative bound", value)
            object.__setattr__(self, name, value)
        if self.x0 is not None:
            x0 = v.past_outputs("x0", self.x0, self.plant.N)
            x0.setflags(write=False)
            object.__setattr__(self, "x0", x0)

    @property
    def d(self) -> int:
        """Number of basis functions."""
        return self.plant.d

    @property
    def N(self) -> int:
        """Number of past outputs."""
        return self.plant.N

    def scenario(self, *, seed: int | None = None, steps: int | None = None) -> Scenario:
        """The model's signals (:meth:`Signals.scenario` with its eps and D), named after the plant.

        Parameters
        ----------
        seed, steps : int, optional
            Replace the seed and the horizon of :attr:`signals`.

        Returns
        -------
        Scenario
            The signals, with the true bounds.
        """
        return self.signals.scenario(self.eps, self.D, seed=seed, steps=steps, name=self.plant.name)

    def simulate(self, *, seed: int | None = None, steps: int | None = None):
        """One closed-loop run: :func:`symadapt.simulate` on the model's objects and :meth:`scenario`.

        Parameters
        ----------
        seed, steps : int, optional
            As for :meth:`scenario`.

        Returns
        -------
        SimulationResult
            The run.
        """
        from .simulation import simulate

        return simulate(self.plant, self.law, self.scenario(seed=seed, steps=steps), self.initial, x0=self.x0)


# -- the file ----------------------------------------------------------------------------------

_PLANT_KEYS = ("N", "phi", "theta", "b", "eps", "D", "name")
_LAW_KEYS = ("kind", "variant", "gain")
_INITIAL_KEYS = ("estimate", "x0")
_SIGNAL_KEYS = {"steps": int, "seed": int, "G": tb.NUM, "omega": tb.NUM, "prbs_bits": int, "setpoints": list}


def _table(data: dict, key: str, where: str = "", required: bool = True) -> dict:
    name = f"{where}.{key}" if where else key
    if key not in data:
        if required:
            raise ConfigError(name, f"a [{name}] table (required)", None)
        return {}
    if not isinstance(data[key], dict):
        raise ConfigTypeError(name, "a table", data[key])
    return data[key]


def _non_negative(table: dict, key: str, where: str) -> float:
    value = tb.finite(f"{where}.{key}", tb.get(table, key, where, tb.NUM, required=True))
    if value < 0:
        raise ConfigError(f"{where}.{key}", "a non-negative bound", value)
    return value


def _plant(table: dict) -> tuple[Plant, float, float]:
    where = "plant"
    tb.unknown(table, _PLANT_KEYS, where)
    N = tb.get(table, "N", where, int, required=True)
    if not 1 <= N <= MAX_N:
        raise ConfigError("plant.N", f"an integer in 1..{MAX_N} (the number of past outputs)", N)
    phi = tb.get(table, "phi", where, list, required=True)
    if not phi:
        raise ConfigError("plant.phi", "a non-empty list of expressions in x[0]..x[N-1]", phi)
    for i, text in enumerate(phi):
        if not isinstance(text, str):
            raise ConfigTypeError(f"plant.phi[{i}]", "an expression (a string) in x[0]..x[N-1]", text)
    name = tb.get(table, "name", where, str, "model")
    if not name.strip():
        raise ConfigError("plant.name", "a non-empty name", name)
    basis = tb.checked(lambda: Basis.from_expressions(phi, N=N, name=name, where="plant.phi"))
    theta = tb.vector("plant.theta", tb.get(table, "theta", where, list, required=True), basis.d)
    b = tb.finite("plant.b", tb.get(table, "b", where, tb.NUM, required=True))
    if b == 0:
        raise ConfigError("plant.b", "a nonzero control gain b != 0 (either sign)", b)
    eps, D = _non_negative(table, "eps", where), _non_negative(table, "D", where)
    plant = tb.checked(lambda: Plant(theta=theta, b=b, basis=basis, name=name), where)
    return plant, eps, D


def _initial(table: dict, plant: Plant) -> tuple[tuple, tuple | None]:
    where, d = "initial", plant.d
    tb.unknown(table, _INITIAL_KEYS, where)
    est = tb.get(table, "estimate", where, list, required=True)
    if len(est) != d + 3:
        raise ConfigError("initial.estimate", f"[theta_1..theta_d, b, D, eps] of length d + 3 = {d + 3} "
                          f"(d = {d} basis functions)", est)
    est = tb.vector("initial.estimate", est, d + 3)
    if est[d] == 0:
        raise ConfigError(f"initial.estimate[{d}]", "a nonzero initial b_0 (12)", est[d])
    for j, what in ((d + 1, "D_0"), (d + 2, "eps_0")):
        if est[j] < 0:
            raise ConfigError(f"initial.estimate[{j}]", f"a non-negative initial {what}", est[j])
    x0 = table.get("x0")
    if x0 is not None:
        x0 = tb.vector("initial.x0", tb.get(table, "x0", where, list), plant.N)
    return est, x0


def _signals(table: dict) -> Signals:
    where = "signals"
    tb.unknown(table, _SIGNAL_KEYS, where)
    kw = {k: tb.get(table, k, where, t) for k, t in _SIGNAL_KEYS.items() if k in table}
    for k in ("G", "omega"):
        if k in kw:
            kw[k] = tb.finite(f"signals.{k}", kw[k])
    if "steps" in kw and kw["steps"] < 1:
        raise ConfigError("signals.steps", "an integer >= 1", kw["steps"])
    if "seed" in kw and not 0 <= kw["seed"] < 2**63:
        raise ConfigError("signals.seed", "an integer in [0, 2**63 - 1]", kw["seed"])
    if "prbs_bits" in kw and kw["prbs_bits"] not in LFSR_TAPS:
        raise ConfigError("signals.prbs_bits", f"one of {sorted(LFSR_TAPS)}", kw["prbs_bits"])
    if "setpoints" in kw:
        pairs = []
        for j, p in enumerate(kw["setpoints"]):
            if (not isinstance(p, list) or len(p) != 2 or isinstance(p[0], bool) or not isinstance(p[0], int)
                    or isinstance(p[1], bool) or not isinstance(p[1], tb.NUM)):
                raise ConfigTypeError(f"signals.setpoints[{j}]", "a pair [t_start (integer), value]", p)
            pairs.append((p[0], tb.finite(f"signals.setpoints[{j}]", p[1])))
        starts = [t for t, _ in pairs]
        if not starts or starts[0] != 0 or any(b <= a for a, b in zip(starts, starts[1:])):
            raise ConfigError("signals.setpoints", "strictly ascending start times beginning at 0",
                              kw["setpoints"])
        kw["setpoints"] = tuple(pairs)
    return tb.checked(lambda: Signals(**kw), where)


def _law(table: dict, plant: Plant, initial, eps: float, D: float, signals: Signals) -> EstimatorLaw:
    from .registry import GAINS, LAWS, LawContext

    where = "law"
    kind = tb.kind(LAWS, table, "kind", where, ADAPTIVE, extra=(ADAPTIVE,))
    if kind == ADAPTIVE:
        tb.unknown(table, _LAW_KEYS, where)
        variant = tb.get(table, "variant", where, str, Variant.CORRECTED.value)
        if variant not in {m.value for m in Variant}:
            raise ConfigError("law.variant", "one of " + ", ".join(repr(m.value) for m in Variant), variant)
        gain_table = _table(table, "gain", where, required=False)
        gkind = tb.kind(GAINS, gain_table, "kind", "law.gain", "avoid")
        tb.unknown(gain_table, ("kind", *gkind.option_names()), "law.gain")
        given = {k: val for k, val in gain_table.items() if k != "kind"}
        options = tb.checked(lambda: gkind.resolve(given, where="law.gain"))
        gain = tb.checked(lambda: gkind.build(**options), "law.gain")
        return AdaptiveLaw(plant.d, variant=Variant(variant), gain=gain)
    tb.unknown(table, ("kind", *kind.option_names()), where)
    given = {k: val for k, val in table.items() if k != "kind"}
    options = tb.checked(lambda: kind.resolve(given, where=where))
    ctx = LawContext(d=plant.d, plant=plant, initial=np.array(initial), eps_bound=eps, D_bound=D,
                     setpoint=signals.setpoints[0][1])
    try:
        return tb.checked(lambda: kind.build(ctx, **options), where)
    except (ConfigError, ConfigTypeError):
        raise
    except Exception as exc:  # a design that fails on this plant (a python-control error)
        raise ConfigError(where, f"a {kind.name!r} law that can be built for this plant",
                          f"{type(exc).__name__}: {exc}") from None


def parse_model(data: dict) -> Model:
    """A :class:`Model` from a parsed TOML document (tables plant, law, initial, signals).

    Parameters
    ----------
    data : dict
        The document.

    Returns
    -------
    Model
        The model.

    Raises
    ------
    ConfigError
        A missing, unknown or inadmissible key (``.parameter`` is the key as written).
    ConfigTypeError
        A value of the wrong type.
    """
    if not isinstance(data, dict):
        raise ConfigTypeError("model", "a table", data)
    tb.unknown(data, ("plant", "law", "initial", "signals"), "")
    plant, eps, D = _plant(_table(data, "plant"))
    initial, x0 = _initial(_table(data, "initial"), plant)
    signals = _signals(_table(data, "signals", required=False))
    law = _law(_table(data, "law", required=False), plant, initial, eps, D, signals)
    return tb.checked(lambda: Model(plant=plant, law=law, initial=initial, eps=eps, D=D, x0=x0, signals=signals))


def _in_file(exc, source: str):
    """``exc`` again, its message prefixed with the file: ``FILE: KEY: expected WHAT, received VALUE``."""
    err = type(exc)(exc.parameter, exc.expected, exc.received)
    err.file = source
    err.args = (f"{source}: {err}",)
    return err


def loads_model(text: str, *, source: str | None = None) -> Model:
    """A :class:`Model` from the text of a TOML model file (docs/model_file.md).

    Parameters
    ----------
    text : str
        The TOML document.
    source : str, optional
        The file's name, put before each error message (:func:`load_model` passes the path).

    Returns
    -------
    Model
        The model.

    Raises
    ------
    ConfigError
        Not valid TOML (``model``), or as :func:`parse_model`; the message is one line.
    ConfigTypeError
        As :func:`parse_model`.

    Examples
    --------
    >>> import symadapt as sa
    >>> sa.loads_model('[plant]\\nN = 1\\nphi = ["x[0]^3 / (1 + x[0]^2)"]\\ntheta = [-0.5]\\nb = 4.0\\n'
    ...                'eps = 0.5\\nD = 1.0\\n[initial]\\nestimate = [1.5, 0.5, 0.0, 0.0]\\n').plant
    Plant(theta=array([-0.5]), b=4.0, basis=Basis(name='model', N=1, d=1), name='model')
    """
    if not isinstance(text, str):
        raise ParameterTypeError("text", "the TOML text of a model file (a str)", text)
    try:
        return parse_model(tb.toml_data(text, parameter="model"))
    except (ValidationError, ParameterTypeError) as exc:
        if source is None:
            raise
        raise _in_file(exc, source) from None


def load_model(path) -> Model:
    """A :class:`Model` from a TOML model file: :func:`loads_model` of its text.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    Model
        The model.

    Raises
    ------
    ConfigError, ConfigTypeError
        No such file, not UTF-8, or as :func:`loads_model`; the one-line message starts
        with the path, then the key (``.parameter``).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError("model", "an existing TOML model file", str(path))
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _in_file(ConfigError("model", "a UTF-8 text file (TOML)", f"undecodable byte at {exc.start}"),
                       str(path)) from None
    except OSError as exc:
        raise ConfigError("model", "a readable TOML file", f"{path} ({exc.strerror or exc})") from None
    return loads_model(text, source=str(path))
