"""Closed-loop simulation: :func:`simulate` for one run, :func:`simulate_batch` for many.

Both evaluate the same CasADi Function of one closed-loop step (controller.ClosedLoop):
``simulate`` through CasADi's own evaluator, step by step; ``simulate_batch`` through the
same Function generated to C and compiled (or, without a C compiler, through CasADi's
``mapaccum``/``map``).
"""

from __future__ import annotations

import csv
import enum
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, fields
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Sequence

import numpy as np

from . import _compiled
from . import _validate as val
from .baselines.base import EstimatorLaw
from .controller import ClosedLoop
from .errors import CompilerUnavailable, ParameterTypeError, ShapeError, ValidationError
from .law import AdaptiveLaw
from .plant import Plant
from .signals import Scenario, ScenarioBatch

_SIGNALS = ("ystar", "v", "Delta", "g")


@lru_cache(maxsize=64)
def closed_loop(plant: Plant, law: AdaptiveLaw | EstimatorLaw) -> ClosedLoop:
    """The (cached) ClosedLoop of a plant and a law (the paper's AdaptiveLaw or any
    symadapt.baselines EstimatorLaw)."""
    if not isinstance(plant, Plant):
        raise ParameterTypeError("plant", "a symadapt.Plant", plant)
    if not isinstance(law, (AdaptiveLaw, EstimatorLaw)):
        raise ParameterTypeError("law", "a symadapt.AdaptiveLaw or a symadapt.baselines EstimatorLaw", law)
    if isinstance(law, AdaptiveLaw):
        return ClosedLoop(plant, law)
    if plant.d != law.d:
        raise ShapeError("law", f"a law for d = {plant.d} basis functions (the plant's)",
                         f"a law with d = {law.d}")
    return law.closed_loop(plant)


def check_initial(law: AdaptiveLaw | EstimatorLaw, initial, name: str = "initial", *,
                  batch: bool = False) -> np.ndarray:
    """Validate an initial estimate [theta, b, D, eps] (b != 0, D >= 0, eps >= 0); with
    ``batch`` also a (B, d + 3) array of them. For a law with a longer state (RLS, ...)
    the law's extra entries follow; an estimate of length d + 3 is extended by the law."""
    d = law.d
    arr = val.finite_array(name, initial)
    extra = not isinstance(law, AdaptiveLaw) and law.n_estimate != d + 3
    if extra and arr.ndim in ((1, 2) if batch else (1,)) and arr.shape[-1] == d + 3:
        arr = law.extend_initial(arr)
    if arr.ndim not in ((1, 2) if batch else (1,)) or arr.shape[-1] != law.n_estimate:
        want = f"[theta_1..theta_{d}, b, D, eps] of length d + 3 = {d + 3}"
        if extra:
            want += f" (or the full state of length {law.n_estimate})"
        raise ShapeError(name, want + (" (or a (B, d + 3) array)" if batch else ""),
                         f"an array of shape {arr.shape}")
    for i, row in enumerate(np.atleast_2d(arr)):
        where = "" if arr.ndim == 1 else f" (row {i})"
        if row[d] == 0.0:
            raise ValidationError(name, f"a nonzero initial b_0{where} (12)", row[d])
        if row[d + 1] < 0:
            raise ValidationError(name, f"a non-negative initial D_0{where}", row[d + 1])
        if row[d + 2] < 0:
            raise ValidationError(name, f"a non-negative initial eps_0{where}", row[d + 2])
        if extra:
            law.check_extra(name, row[d + 3:], where)
    return arr


def _fill_t0(law, est0: np.ndarray, g0: np.ndarray, out: dict) -> None:
    """Diagnostics at t = 0, where there is no update: gamma_0 the policy's nominal gain
    (NaN for a law without one), f0_0 = 0, inactive, D0(0) = eps_0 + D_0 g_0 (21), ebar_0 NaN
    (no chi_{-1} exists). ``out`` holds (B, T+1) arrays (or (T+1,) for one run)."""
    d = law.d
    gain = getattr(law, "gain", None)
    est0 = np.atleast_2d(est0)
    out["gamma"][..., 0] = getattr(gain, "nominal", np.nan)
    out["f0"][..., 0] = 0.0
    out["active"][..., 0] = 0.0
    out["ebar"][..., 0] = np.nan
    D0 = est0[:, d + 2] + est0[:, d + 1] * np.asarray(g0)
    out["D0"][..., 0] = D0 if out["D0"].ndim == 2 else D0[0]


def _check_x0(N: int, x0, name: str = "x0") -> np.ndarray:
    if x0 is None:
        return np.zeros(N)
    return val.finite_array(name, x0, shape=(N,))


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """One closed-loop trajectory, t = 0..T (or up to the step before divergence).

    Arrays: ``t``, ``y``, ``u``, ``ystar``, ``e`` = ystar - y (8), ``estimate`` (T+1 x d+3,
    ordering [theta, b, D, eps]), ``gamma``, ``ebar``, ``f0``, ``D0``, ``active`` (True
    where the estimate moved, False in the dead zone), and ``V`` = ||true - estimate||^2 (26)
    when the true bounds are known (else None). At t = 0 there is no update: gamma_0 is the
    policy's nominal gain, f0_0 = 0 (inactive), D0(0) = eps_0 + D_0 g_0, and ebar_0 is NaN.

    ``diverged_at`` is the first step whose state was not finite (the arrays stop before
    it), or None.
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    ystar: np.ndarray
    e: np.ndarray
    estimate: np.ndarray
    gamma: np.ndarray
    ebar: np.ndarray
    f0: np.ndarray
    D0: np.ndarray
    active: np.ndarray
    V: np.ndarray | None
    g: np.ndarray
    d: int
    T: int
    diverged_at: int | None = None
    true_vector: np.ndarray | None = None

    @property
    def theta(self) -> np.ndarray:
        return self.estimate[:, : self.d]

    @property
    def b(self) -> np.ndarray:
        return self.estimate[:, self.d]

    @property
    def D(self) -> np.ndarray:
        return self.estimate[:, self.d + 1]

    @property
    def eps(self) -> np.ndarray:
        return self.estimate[:, self.d + 2]

    @property
    def status(self) -> str:
        if self.diverged_at is None:
            return f"completed {self.T} steps"
        return (f"diverged at step {self.diverged_at} of {self.T}: the state became non-finite; "
                f"data kept for t = 0..{self.diverged_at - 1}")

    def columns(self) -> dict[str, np.ndarray]:
        """The trajectory as named 1-D columns (estimate split into theta_i, b, D, eps)."""
        cols = {"t": self.t, "y": self.y, "u": self.u, "ystar": self.ystar, "e": self.e, "g": self.g}
        for i in range(self.d):
            cols[f"theta_{i + 1}" if self.d > 1 else "theta"] = self.theta[:, i]
        cols.update(b=self.b, D=self.D, eps=self.eps, gamma=self.gamma, ebar=self.ebar,
                    f0=self.f0, D0=self.D0, active=self.active.astype(int))
        if self.V is not None:
            cols["V"] = self.V
        return cols

    def to_csv(self, path) -> Path:
        path = Path(path)
        cols = self.columns()
        with path.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(cols)
            for row in zip(*cols.values()):
                writer.writerow([repr(float(x)) if isinstance(x, (float, np.floating)) else int(x) for x in row])
        return path

    def to_npz(self, path) -> Path:
        path = Path(path)
        data = {f.name: getattr(self, f.name) for f in fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}
        data["d"] = np.array(self.d)
        data["T"] = np.array(self.T)
        data["diverged_at"] = np.array(-1 if self.diverged_at is None else self.diverged_at)
        np.savez(path, **data)
        return path

    def V_increases(self, tol: float = 0.0) -> int:
        """Number of steps with V_t > V_{t-1} + tol (None when V is unknown)."""
        if self.V is None:
            return None
        return int(np.sum(np.diff(self.V) > tol))


def _true_vector(plant: Plant, scenario: Scenario) -> np.ndarray | None:
    if not scenario.bounds_known:
        return None
    return plant.true_extended(scenario.eps_bound, scenario.D_bound)


def _result(plant, scenario, est, y, u, gamma, ebar, f0, D0, active, diverged_at) -> SimulationResult:
    n = y.shape[0]
    true = _true_vector(plant, scenario)
    # V (26) on [theta, b, D, eps]: a law's extra state entries (RLS covariance, ...) are not part of it
    V = None if true is None else np.sum((true - est[:, : true.shape[0]]) ** 2, axis=1)
    ystar = scenario.ystar[:n].copy()
    return SimulationResult(
        t=np.arange(n), y=y, u=u, ystar=ystar, e=ystar - y, estimate=est, gamma=gamma, ebar=ebar,
        f0=f0, D0=D0, active=active.astype(bool), V=V, g=scenario.g[:n].copy(), d=plant.d,
        T=scenario.T, diverged_at=diverged_at, true_vector=true)


def simulate(plant: Plant, law: AdaptiveLaw | EstimatorLaw, scenario: Scenario, initial, *,
             x0=None) -> SimulationResult:
    """Simulate one closed-loop run: plant (3), law (15)-(24), control (11).

    Parameters
    ----------
    plant, law : the plant and the adaptive law (``law.d`` must equal ``plant.d``); any
        symadapt.baselines EstimatorLaw runs the same way.
    scenario : Scenario with ystar, v, Delta, g of length T + 1.
    initial : the initial estimate [theta, b, D, eps] (b != 0, D >= 0, eps >= 0).
    x0 : initial past outputs [y_0, ..., y_{1-N}] (default zeros).

    A run whose state becomes non-finite stops there; ``diverged_at`` says at which step.
    """
    cl = closed_loop(plant, law)
    if not isinstance(scenario, Scenario):
        raise ParameterTypeError("scenario", "a symadapt.Scenario (argument order: plant, law, scenario, initial)",
                                 scenario)
    p = check_initial(law, initial)
    x = _check_x0(plant.N, x0)
    T = scenario.T
    ne = law.n_estimate
    est = np.full((T + 1, ne), np.nan)
    traj = {k: np.full(T + 1, np.nan) for k in ("y", "u", "gamma", "ebar", "f0", "D0", "active")}
    est[0] = p
    traj["y"][0] = x[0]
    _fill_t0(law, p, scenario.g[:1], traj)
    ys, vs, ds, gs = (getattr(scenario, k) for k in _SIGNALS)
    u = float(cl.init_function(p, x, ys[0]))
    traj["u"][0] = u
    stop = None if np.isfinite(u) else 0
    step = cl.step_function
    for t in range(1, T + 1) if stop is None else ():
        out = step(p, x, u, ys[t], vs[t], ds[t], gs[t])
        p_next = np.array(out[0]).ravel()
        x = np.array(out[1]).ravel()
        u = float(out[2])
        y = float(out[3])
        if not (np.all(np.isfinite(p_next)) and np.isfinite(u) and np.isfinite(y)):
            stop = t
            break
        p = p_next
        est[t] = p
        traj["u"][t] = u
        traj["y"][t] = y
        for k, j in (("gamma", 4), ("ebar", 5), ("f0", 6), ("D0", 7), ("active", 8)):
            traj[k][t] = float(out[j])
    n = T + 1 if stop is None else stop
    return _result(plant, scenario, est[:n], *(traj[k][:n] for k in
                   ("y", "u", "gamma", "ebar", "f0", "D0", "active")), stop)


class Backend(enum.Enum):
    """How :func:`simulate_batch` evaluates the closed loop."""

    AUTO = "auto"
    """Compiled C when a compiler works, else CasADi (with a one-line notice)."""
    COMPILED = "compiled"
    """Compiled C; raises CompilerUnavailable when there is no compiler."""
    CASADI = "casadi"
    """CasADi's own evaluation of mapaccum/map (no compiler needed)."""


@dataclass(frozen=True, eq=False)
class BatchResult:
    """B closed-loop runs of T steps. Arrays have the run index first: ``y`` (B, T+1),
    ``estimate`` (B, T+1, d+3), ... Runs that diverged hold NaN from ``diverged_at[i]`` on
    (-1 = did not diverge). ``run(i)`` gives run i as a SimulationResult."""

    y: np.ndarray
    u: np.ndarray
    ystar: np.ndarray
    estimate: np.ndarray
    gamma: np.ndarray
    ebar: np.ndarray
    f0: np.ndarray
    D0: np.ndarray
    active: np.ndarray
    diverged_at: np.ndarray
    backend: Backend
    plant: Plant
    scenarios: ScenarioBatch
    scenario_index: np.ndarray

    @property
    def B(self) -> int:
        return self.y.shape[0]

    @property
    def d(self) -> int:
        return self.plant.d

    @property
    def theta(self) -> np.ndarray:
        """(B, T+1, d) estimates of theta."""
        return self.estimate[:, :, : self.d]

    @property
    def b(self) -> np.ndarray:
        """(B, T+1) estimates of b."""
        return self.estimate[:, :, self.d]

    @property
    def D(self) -> np.ndarray:
        return self.estimate[:, :, self.d + 1]

    @property
    def eps(self) -> np.ndarray:
        return self.estimate[:, :, self.d + 2]

    @cached_property
    def true_vectors(self) -> np.ndarray | None:
        """(B, d+3) true [theta, b, D, eps] per run, or None unless every scenario has bounds."""
        sc = self.scenarios
        if not sc.bounds_known:
            return None
        per_scenario = np.stack([self.plant.true_extended(e, D) for e, D in zip(sc.eps_bound, sc.D_bound)])
        return per_scenario[self.scenario_index]

    @cached_property
    def V(self) -> np.ndarray | None:
        """(B, T+1) V_t = ||true - estimate_t||^2 (26), computed on first use."""
        true = self.true_vectors
        if true is None:
            return None
        # on [theta, b, D, eps]: a law's extra state entries (RLS covariance, ...) are not part of V
        return np.sum((true[:, None, :] - self.estimate[:, :, : true.shape[1]]) ** 2, axis=2)

    @property
    def T(self) -> int:
        return self.y.shape[1] - 1

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.T + 1)

    @property
    def e(self) -> np.ndarray:
        return self.ystar - self.y

    def to_npz(self, path) -> Path:
        """Save every trajectory array (and V when known) to one .npz file."""
        path = Path(path)
        data = {k: getattr(self, k) for k in ("y", "u", "ystar", "estimate", "gamma", "ebar", "f0", "D0",
                                               "active", "diverged_at", "scenario_index")}
        if self.V is not None:
            data["V"] = self.V
        np.savez(path, **data)
        return path

    def run(self, i: int) -> SimulationResult:
        i = int(i)
        if not (0 <= i < self.B):
            raise ValidationError("i", f"a run index in [0, {self.B})", i)
        k = int(self.diverged_at[i])
        n = self.T + 1 if k < 0 else k
        sc = self.scenarios[int(self.scenario_index[i])]
        return _result(self.plant, sc, self.estimate[i, :n].copy(),
                       *(getattr(self, a)[i, :n].copy() for a in ("y", "u", "gamma", "ebar", "f0", "D0")),
                       self.active[i, :n], None if k < 0 else k)


def _broadcast(plant, law, scenarios, initials, x0):
    if isinstance(scenarios, Scenario):
        scenarios = ScenarioBatch.from_scenarios((scenarios,))
    elif not isinstance(scenarios, ScenarioBatch):
        if isinstance(scenarios, (str, bytes)) or not hasattr(scenarios, "__iter__"):
            raise ParameterTypeError("scenarios", "a Scenario, a ScenarioBatch or a sequence of Scenarios", scenarios)
        scenarios = ScenarioBatch.from_scenarios(scenarios)
    T = scenarios.T
    init = check_initial(law, initials, "initials", batch=True)
    init = np.atleast_2d(init)
    nx = plant.N
    x0 = np.zeros((1, nx)) if x0 is None else np.atleast_2d(val.finite_array("x0", x0))
    if x0.shape[1] != nx:
        raise ShapeError("x0", f"initial past outputs of length N = {nx}", f"shape {x0.shape}")
    counts = {len(scenarios), init.shape[0], x0.shape[0]} - {1}
    if len(counts) > 1:
        raise ShapeError("initials", "as many rows as scenarios (or one, to broadcast)",
                         f"{init.shape[0]} rows for {len(scenarios)} scenarios and {x0.shape[0]} x0 rows")
    B = counts.pop() if counts else 1
    return scenarios, T, init, x0, B


def simulate_batch(plant: Plant, law: AdaptiveLaw | EstimatorLaw,
                   scenarios: Scenario | ScenarioBatch | Sequence[Scenario], initials,
                   *, x0=None, backend: Backend = Backend.AUTO, threads: int | None = None,
                   chunk_size: int | None = None, progress: bool = False) -> BatchResult:
    """Simulate many closed-loop runs: one per scenario and/or initial estimate.

    ``scenarios`` is one Scenario, a ScenarioBatch or a sequence of Scenarios (same T; a
    ScenarioBatch avoids stacking them on every call); ``initials`` one estimate (d+3) or
    a (B, d+3) array; ``x0`` one (N,) or (B, N) array. Singletons broadcast to B runs.
    ``threads`` (default: all cores) and ``chunk_size`` split the runs; results are bitwise
    identical whatever they are. Every run equals :func:`simulate` of the same inputs.
    ``progress`` prints a one-line progress bar to stderr as chunks of runs complete.
    """
    cl = closed_loop(plant, law)
    backend = val.enum_member("backend", backend, Backend)
    scenarios, T, init, x0, B = _broadcast(plant, law, scenarios, initials, x0)
    if threads is not None:
        threads = val.positive_int("threads", threads)
    if chunk_size is not None:
        chunk_size = val.positive_int("chunk_size", chunk_size)
    NE, NX = law.n_estimate, plant.N
    S = len(scenarios)
    sig = {k: getattr(scenarios, k) for k in _SIGNALS}
    scenario_index = np.arange(B) % S if S > 1 else np.zeros(B, dtype=int)

    lib = None
    if backend is not Backend.CASADI:
        try:
            lib = _compiled_for(cl)
        except CompilerUnavailable as exc:
            if backend is Backend.COMPILED:
                raise
            print(f"symadapt: no working C compiler ({str(exc).splitlines()[0]}); "
                  "using CasADi map/mapaccum (slower)", file=sys.stderr)
    if lib is not None:
        out = _compiled.empty_outputs(B, T, NE)
        init_c = np.ascontiguousarray(init)
        x0_c = np.ascontiguousarray(x0)
        chunk = chunk_size or max(1, -(-B // (4 * (threads or os.cpu_count() or 1))))
        bounds = [(r, min(B, r + chunk)) for r in range(0, B, chunk)]

        bar = _Progress(B, T) if progress else None

        def work(rng):
            lib.run(rng[0], rng[1], T, NE, NX, init_c, NE if init.shape[0] > 1 else 0,
                    x0_c, NX if x0.shape[0] > 1 else 0, sig, (T + 1) if S > 1 else 0, out)
            if bar is not None:
                bar.add(rng[1] - rng[0])

        nthreads = threads or os.cpu_count() or 1
        if nthreads == 1 or len(bounds) == 1:
            for rng in bounds:
                work(rng)
        else:
            with ThreadPoolExecutor(max_workers=nthreads) as pool:
                list(pool.map(work, bounds))
        if bar is not None:
            bar.close()
        used = Backend.COMPILED
    else:
        out = _casadi_batch(cl, T, B, init, x0, sig, S, chunk_size, _Progress(B, T) if progress else None)
        used = Backend.CASADI
    _fill_t0(law, out["estimate"][:, 0], sig["g"][scenario_index, 0], out)
    for name in ("gamma", "ebar", "f0", "D0", "active"):  # a run stopped at t = 0 keeps NaN
        out[name][out["diverged"] == 0, 0] = np.nan
    ystar = sig["ystar"] if S == B else np.broadcast_to(sig["ystar"], (B, T + 1))
    return BatchResult(y=out["y"], u=out["u"], ystar=ystar, estimate=out["estimate"], gamma=out["gamma"],
                       ebar=out["ebar"], f0=out["f0"], D0=out["D0"], active=out["active"],
                       diverged_at=out["diverged"], backend=used, plant=plant, scenarios=scenarios,
                       scenario_index=scenario_index)


_COMPILED_CACHE: dict[str, _compiled.CompiledLoop] = {}


def _compiled_for(cl: ClosedLoop) -> _compiled.CompiledLoop:
    lib = _COMPILED_CACHE.get(cl.key)
    if lib is None:
        lib = _compiled.compiled_loop(cl.step_function, cl.init_function, cl.block_function(_compiled.BLOCK))
        _COMPILED_CACHE[cl.key] = lib
    return lib


class _Progress:
    """A one-line progress bar on stderr (thread-safe counts of finished runs)."""

    def __init__(self, B: int, T: int):
        import threading
        import time

        self.B, self.T, self.done = B, T, 0
        self._lock = threading.Lock()
        self._t0 = time.perf_counter()
        self._clock = time.perf_counter
        self.add(0)

    def add(self, n: int) -> None:
        with self._lock:
            self.done += n
            frac = self.done / self.B
            rate = self.done * self.T / max(1e-9, self._clock() - self._t0)
            bar = "#" * int(30 * frac)
            print(f"\rsimulate_batch [{bar:<30s}] {self.done}/{self.B} runs, {rate:.3g} steps/s",
                  end="", file=sys.stderr, flush=True)

    def close(self) -> None:
        print(file=sys.stderr, flush=True)


def _casadi_batch(cl: ClosedLoop, T, B, init, x0, sig, S, chunk_size, bar=None):
    """The fallback: mapaccum over time, map over runs, evaluated by CasADi."""
    NE = cl.n_estimate
    traj = cl.step_function.mapaccum("closed_loop_traj", T, 3)
    out = _compiled.empty_outputs(B, T, NE)
    chunk = chunk_size or B
    for r0 in range(0, B, chunk):
        r1 = min(B, r0 + chunk)
        n = r1 - r0
        rows = np.arange(r0, r1)
        P0 = init[rows % init.shape[0]] if init.shape[0] > 1 else np.repeat(init, n, axis=0)
        X0 = x0[rows % x0.shape[0]] if x0.shape[0] > 1 else np.repeat(x0, n, axis=0)
        srows = rows % S
        ys, vs, ds, gs = (sig[k][srows] for k in _SIGNALS)
        U0 = np.array(cl.init_function.map(n)(P0.T, X0.T, ys[:, 0][None, :])).reshape(n)
        batch = traj.map(n)
        # inputs of the mapped trajectory: per run, signals laid out as 1 x T rows side by side
        res = batch(P0.T, X0.T, U0[None, :], *(a[:, 1:].reshape(1, n * T) for a in (ys, vs, ds, gs)))
        est = np.array(res[0]).reshape(NE, n, T).transpose(1, 2, 0)
        out["estimate"][r0:r1, 0] = P0
        out["estimate"][r0:r1, 1:] = est
        out["u"][r0:r1, 0] = U0
        out["u"][r0:r1, 1:] = np.array(res[2]).reshape(n, T)
        out["y"][r0:r1, 0] = X0[:, 0]
        out["y"][r0:r1, 1:] = np.array(res[3]).reshape(n, T)
        for k, j in (("gamma", 4), ("ebar", 5), ("f0", 6), ("D0", 7), ("active", 8)):
            out[k][r0:r1, 1:] = np.array(res[j]).reshape(n, T)
        if bar is not None:
            bar.add(n)
    if bar is not None:
        bar.close()
    # stop each run at its first non-finite state, as the compiled driver does
    bad = ~np.isfinite(out["estimate"]).all(axis=2) | ~np.isfinite(out["u"]) | ~np.isfinite(out["y"])
    first = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
    out["diverged"][:] = first
    for i in np.flatnonzero(first >= 0):
        k = first[i]
        for name in ("y", "u", "gamma", "ebar", "f0", "D0", "active"):
            out[name][i, k:] = np.nan
        out["estimate"][i, k:] = np.nan
    return out
