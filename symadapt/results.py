"""Results of closed-loop simulations: one run (:class:`SimulationResult`) or many
(:class:`BatchResult`), frozen objects with named arrays (docs/conventions.md)."""

from __future__ import annotations

import csv
import enum
from dataclasses import dataclass, fields
from functools import cached_property
from pathlib import Path

import numpy as np

from .errors import ValidationError
from .plant import Plant
from .signals import Scenario, ScenarioBatch

#: per-step arrays of a trajectory besides the estimate, in the order of the results
TRAJECTORY = ("y", "u", "gamma", "ebar", "f0", "D0", "active")


class Backend(enum.Enum):
    """How :func:`symadapt.simulate_batch` evaluates the closed loop."""

    AUTO = "auto"
    """Compiled C when a compiler works, else CasADi (with a warning)."""
    COMPILED = "compiled"
    """Compiled C; raises CompilerUnavailable when there is no compiler."""
    CASADI = "casadi"
    """CasADi's own evaluation of mapaccum/map (no compiler needed)."""


class _EstimateViews:
    """Named views of the estimate's last axis, ordered [theta, b, D, eps] (19)."""

    estimate: np.ndarray
    d: int

    @property
    def theta(self) -> np.ndarray:
        """theta_t (last axis of length d)."""
        return self.estimate[..., : self.d]

    @property
    def b(self) -> np.ndarray:
        """b_t."""
        return self.estimate[..., self.d]

    @property
    def D(self) -> np.ndarray:
        """D_t, the estimate of the bound on Delta / g (7)."""
        return self.estimate[..., self.d + 1]

    @property
    def eps(self) -> np.ndarray:
        """eps_t, the estimate of the bound on v (6)."""
        return self.estimate[..., self.d + 2]


@dataclass(frozen=True, eq=False)
class SimulationResult(_EstimateViews):
    """One closed-loop trajectory, t = 0..T (or up to the step before divergence).

    Attributes
    ----------
    t, y, u, ystar, g : numpy.ndarray
        Time, output, control, set-point and the bound g_t, each of length T + 1.
    e : numpy.ndarray
        e_t = y* - y_t (8).
    estimate : numpy.ndarray
        (T + 1, n_estimate), ordered [theta, b, D, eps] (19) then any extra state.
    gamma, ebar, f0, D0 : numpy.ndarray
        The law's diagnostics (25), (16), (15), (21).
    active : numpy.ndarray
        True where the estimate moved, False in the dead zone.
    V : numpy.ndarray or None
        V_t = ||true - estimate_t||^2 (26) on [theta, b, D, eps] when the true bounds are
        known.
    diverged_at : int or None
        The first step whose state was not finite or whose control was singular (b_t = 0);
        the arrays stop before it.

    Notes
    -----
    At t = 0 there is no update: gamma_0 is the policy's nominal gain, f0_0 = 0
    (inactive), D0(0) is the law's dead-zone size at the initial estimate (eps_0 + D_0 g_0
    for the paper's law) and ebar_0 is NaN.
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
    def status(self) -> str:
        """One line: completed, or where the run stopped."""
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
        """Write :meth:`columns` as CSV (floats by repr, exact); returns the path."""
        path = Path(path)
        cols = self.columns()
        with path.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(cols)
            for row in zip(*cols.values()):
                writer.writerow([repr(float(x)) if isinstance(x, (float, np.floating)) else int(x) for x in row])
        return path

    def to_npz(self, path) -> Path:
        """Write every array (and d, T, diverged_at = -1 when none) to one .npz file."""
        path = Path(path)
        data = {f.name: getattr(self, f.name) for f in fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}
        data["d"] = np.array(self.d)
        data["T"] = np.array(self.T)
        data["diverged_at"] = np.array(-1 if self.diverged_at is None else self.diverged_at)
        np.savez(path, **data)
        return path

    def V_increases(self, tol: float = 0.0) -> int | None:
        """Number of steps with V_t > V_{t-1} + tol (None when V is unknown)."""
        if self.V is None:
            return None
        return int(np.sum(np.diff(self.V) > tol))


def make_result(plant: Plant, scenario: Scenario, estimate: np.ndarray, traj: dict,
                diverged_at: int | None) -> SimulationResult:
    """A :class:`SimulationResult` from the arrays of one run (``traj`` keyed by :data:`TRAJECTORY`)."""
    n = estimate.shape[0]
    true = plant.true_extended(scenario.eps_bound, scenario.D_bound) if scenario.bounds_known else None
    # V (26) on [theta, b, D, eps]: a law's extra state entries (RLS covariance, ...) are not part of it
    V = None if true is None else np.sum((true - estimate[:, : true.shape[0]]) ** 2, axis=1)
    ystar = scenario.ystar[:n].copy()
    y = traj["y"]
    return SimulationResult(
        t=np.arange(n), y=y, u=traj["u"], ystar=ystar, e=ystar - y, estimate=estimate, gamma=traj["gamma"],
        ebar=traj["ebar"], f0=traj["f0"], D0=traj["D0"], active=traj["active"].astype(bool), V=V,
        g=scenario.g[:n].copy(), d=plant.d, T=scenario.T, diverged_at=diverged_at, true_vector=true)


@dataclass(frozen=True, eq=False)
class BatchResult(_EstimateViews):
    """B closed-loop runs of T steps.

    Arrays have the run index first: ``y`` (B, T + 1), ``estimate`` (B, T + 1, n_estimate),
    ... Runs that diverged hold NaN from ``diverged_at[i]`` on (-1 = did not diverge).
    ``run(i)`` gives run i as a :class:`SimulationResult`.
    """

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
        """Number of runs."""
        return self.y.shape[0]

    @property
    def d(self) -> int:
        """Number of basis functions."""
        return self.plant.d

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
        """Horizon."""
        return self.y.shape[1] - 1

    @property
    def t(self) -> np.ndarray:
        """0..T."""
        return np.arange(self.T + 1)

    @property
    def e(self) -> np.ndarray:
        """(B, T+1) e_t = y* - y_t (8)."""
        return self.ystar - self.y

    def to_npz(self, path) -> Path:
        """Save every trajectory array (and V when known) to one .npz file."""
        path = Path(path)
        data = {k: getattr(self, k) for k in ("ystar", "estimate", *TRAJECTORY, "diverged_at", "scenario_index")}
        if self.V is not None:
            data["V"] = self.V
        np.savez(path, **data)
        return path

    def run(self, i: int) -> SimulationResult:
        """Run ``i`` as a :class:`SimulationResult` (cut before its divergence step)."""
        i = int(i)
        if not (0 <= i < self.B):
            raise ValidationError("i", f"a run index in [0, {self.B})", i)
        k = int(self.diverged_at[i])
        n = self.T + 1 if k < 0 else k
        sc = self.scenarios[int(self.scenario_index[i])]
        traj = {a: getattr(self, a)[i, :n].copy() for a in TRAJECTORY}
        return make_result(self.plant, sc, self.estimate[i, :n].copy(), traj, None if k < 0 else k)
