"""What the falsifier searches: a closed loop (plant, law, initial estimate, past outputs,
set-point, g_t) and its admissible disturbances, from the Section 5 arguments of
:func:`proofs_checks.falsify` or from a model of your own (:class:`symadapt.Model`).

z = [v_1..v_T, delta_1..delta_T, box offsets] with |v_t| <= eps, |delta_t| <= D
(Delta_t = delta_t g_t) and, with ``box > 0``, [theta_0, b_0] offsets within the box (b_0
kept on its side of zero).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

import symadapt as sa
from symadapt import Variant
from symadapt import _validate as val
from symadapt.gain import declared_rho
from symadapt.paper import INITIAL, OMEGA, SETPOINTS, THETA
from symadapt.signals import piecewise, sine_bound

#: the largest G, eps, D and box accepted (as a campaign's bounds): wider ones overflow in double precision
MAX_MAGNITUDE = 1e100
#: b_0 searched in a box stays at least this fraction of the initial b_0 on its side of zero
BOX_B_FLOOR = 1e-3


@dataclass(frozen=True)
class _Setup:
    plant: sa.Plant
    law: sa.EstimatorLaw
    initial: np.ndarray
    ystar: np.ndarray
    g: np.ndarray
    eps: float
    D: float
    box: float
    rho: float
    x0: np.ndarray | None = None

    @property
    def T(self) -> int:
        return len(self.ystar) - 1

    @property
    def d(self) -> int:
        return self.law.d

    @property
    def true(self) -> np.ndarray:
        return self.plant.true_extended(self.eps, self.D)

    def box_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the offsets of [theta_0, b_0] (b_0 kept on its side of zero)."""
        h = np.full(self.d + 1, self.box)
        lo, hi = -h, h.copy()
        b0 = self.initial[self.d]
        if b0 > 0:
            lo[-1] = max(-self.box, b0 * BOX_B_FLOOR - b0)
        else:
            hi[-1] = min(self.box, b0 * BOX_B_FLOOR - b0)
        return lo, hi

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of z = [v_1..v_T, delta_1..delta_T, box offsets]."""
        T = self.T
        blo, bhi = self.box_bounds() if self.box > 0 else (np.zeros(0), np.zeros(0))
        return (np.concatenate([np.full(T, -self.eps), np.full(T, -self.D), blo]),
                np.concatenate([np.full(T, self.eps), np.full(T, self.D), bhi]))

    def scenario(self, z: np.ndarray) -> sa.Scenario:
        T = self.T
        v = np.concatenate([[0.0], z[:T]])
        Delta = np.concatenate([[0.0], z[T:2 * T] * self.g[1:]])
        return sa.Scenario(ystar=self.ystar, v=v, Delta=Delta, g=self.g, eps_bound=self.eps, D_bound=self.D,
                           name="falsify")

    def initial_of(self, z: np.ndarray) -> np.ndarray:
        p = self.initial.copy()
        if self.box > 0:
            p[: self.d + 1] += z[2 * self.T:]
        return p

    def simulate(self, z: np.ndarray) -> tuple[sa.SimulationResult, sa.Scenario, np.ndarray]:
        lo, hi = self.bounds()
        z = np.clip(z, lo, hi)
        sc, p0 = self.scenario(z), self.initial_of(z)
        return sa.simulate(self.plant, self.law, sc, p0, x0=self.x0), sc, p0


def _gain(gain):
    if gain is None or isinstance(gain, sa.GainPolicy):
        return sa.gain.check_gain(gain)
    if isinstance(gain, str):
        from symadapt.registry import GAINS

        return GAINS.parse(gain)
    raise sa.ParameterTypeError("gain", "a GainPolicy or a spelling such as 'avoid' or 'fixed:1'", gain)


def _nonzero(name, value):
    x = val.real_scalar(name, value)
    if x == 0:
        raise sa.ValidationError(name, "a nonzero real number", value)
    return x


def _nonnegative(name, value):
    x = val.real_scalar(name, value)
    if not 0 <= x <= MAX_MAGNITUDE:  # 1e308 would overflow the box's width and the bounds' products
        raise sa.ValidationError(name, f"a non-negative real number at most {MAX_MAGNITUDE:g}", value)
    return x


def _setup(variant, gain, b, b0, G, steps, eps, D, theta, theta0, box) -> _Setup:
    variant = Variant(variant) if isinstance(variant, str) and variant in {v.value for v in Variant} else variant
    variant = val.enum_member("variant", variant, Variant)
    gain = _gain(gain)
    steps = val.positive_int("steps", steps, minimum=2)
    plant = sa.Plant(theta=[val.real_scalar("theta", theta)], b=_nonzero("b", b), basis=sa.Basis.paper())
    law = sa.AdaptiveLaw(1, variant=variant, gain=gain)
    initial = np.array([val.real_scalar("theta0", theta0), _nonzero("b0", b0), 0.0, 0.0])
    rho = declared_rho(gain, default=sa.SingularityAvoidingGain().rho)
    return _Setup(plant=plant, law=law, initial=initial, ystar=piecewise(steps + 1, SETPOINTS),
                  g=sine_bound(steps + 1, G=_nonnegative("G", G), omega=OMEGA), eps=_nonnegative("eps", eps),
                  D=_nonnegative("D", D), box=_nonnegative("box", box), rho=rho)


#: the arguments of :func:`falsify` a model gives (refused beside ``model=``), with their defaults
_MODEL_GIVES = {"variant": Variant.CORRECTED, "gain": None, "b": 4.0, "b0": None, "theta": None, "theta0": None,
                "G": 1.0, "eps": 0.5, "D": 1.0, "law": None}


def _from_model(model, given: dict, steps, box) -> _Setup:
    """The search on a model's plant, law, initial estimate, past outputs, bounds and signals."""
    from symadapt.model import Model

    if not isinstance(model, Model):
        raise sa.ParameterTypeError("model", "a symadapt.Model (symadapt.load_model)", model)
    for name, value in given.items():
        default = _MODEL_GIVES[name]
        if not (value is default or (value == default if isinstance(value, (int, float)) else False)):
            raise sa.ValidationError(name, f"no {name} with model= (the model gives it)", value)
    steps = val.positive_int("steps", steps, minimum=2)
    sc = model.scenario(steps=steps)
    rho = declared_rho(model.law, default=sa.SingularityAvoidingGain().rho)
    return _Setup(plant=model.plant, law=model.law, initial=np.asarray(model.initial, dtype=float), ystar=sc.ystar,
                  g=sc.g, eps=float(model.eps), D=float(model.D), box=_nonnegative("box", box), rho=rho,
                  x0=None if model.x0 is None else np.asarray(model.x0, dtype=float))


def _with_law(s: _Setup, law) -> _Setup:
    if not isinstance(law, sa.EstimatorLaw):
        raise sa.ParameterTypeError("law", "a symadapt.EstimatorLaw with d = 1", law)
    if law.d != 1:
        raise sa.ValidationError("law", "a d = 1 law (the search runs on the Section 5 plant)", f"d = {law.d}")
    rho = declared_rho(law, default=sa.SingularityAvoidingGain().rho)
    initial = np.asarray(law.check_initial(s.initial), dtype=float)
    return replace(s, law=law, initial=initial, rho=rho)


def _sample(s: _Setup, n: int, rng: np.random.Generator) -> np.ndarray:
    """n admissible points z: a third with v and delta at their bounds with one sign (the worst
    case of (14)), a third at the bounds with independent signs, a third uniform."""
    T = s.T
    k = np.arange(n) % 3
    sv = rng.choice([-1.0, 1.0], (n, T))
    sd = np.where((k == 0)[:, None], sv, rng.choice([-1.0, 1.0], (n, T)))
    uni = (k == 2)[:, None]
    v = np.where(uni, rng.uniform(-1, 1, (n, T)), sv) * s.eps
    dl = np.where(uni, rng.uniform(-1, 1, (n, T)), sd) * s.D
    parts = [v, dl]
    if s.box > 0:
        lo, hi = s.box_bounds()
        parts.append(rng.uniform(lo, hi, (n, s.d + 1)))
    return np.hstack(parts)


def _space(model, given: dict, steps, box) -> _Setup:
    """The loop searched: a model's (``given`` refused beside it), else the Section 5 setting with
    the arguments ``given`` (variant, gain, b, b0, G, eps, D, theta, theta0, law; None: the
    Section 5 value), every one validated here."""
    if model is not None:
        return _from_model(model, given, steps, box)
    g = given
    b0 = INITIAL[1] if g["b0"] is None else g["b0"]
    s = _setup(g["variant"], g["gain"], g["b"], b0, g["G"], steps, g["eps"], g["D"],
               THETA if g["theta"] is None else g["theta"], INITIAL[0] if g["theta0"] is None else g["theta0"], box)
    return s if g["law"] is None else _with_law(s, g["law"])


def _search_options(seed, samples, starts, caps) -> tuple[int, int, int, tuple[int, ...]]:
    """(seed, samples, starts, caps) validated: a non-negative seed, positive counts, at least one positive cap."""
    seed = val.seed("seed", seed)
    samples, starts = val.positive_int("samples", samples), val.positive_int("starts", starts)
    caps = tuple(val.positive_int("caps", c) for c in (caps if isinstance(caps, (tuple, list)) else (caps,)))
    if not caps:
        raise sa.ValidationError("caps", "at least one iteration cap", caps)
    return int(seed), samples, starts, caps
