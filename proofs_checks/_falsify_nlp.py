"""The nonlinear programs of :mod:`proofs_checks.falsifier` (internal).

The closed loop is unrolled from the package's own Functions
(:attr:`symadapt.controller.ClosedLoop.init_function` at t = 0, then
:attr:`~symadapt.controller.ClosedLoop.step_function` for t = 1..T, called on CasADi SX
symbols, so the expression graph is the simulated one), with the disturbances as decision
variables: v_t = z_v[t] in [-eps, eps], Delta_t = z_delta[t] g_t with z_delta[t] in [-D, D],
and optionally offsets of the initial [theta_0, b_0] in a box. IPOPT (exact Hessian) then
maximizes one smooth per-step surrogate of the objective at a chosen step t*.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as cs
import numpy as np

from symadapt.controller import closed_loop
from symadapt.signals import next_targets

# IPOPT options: no banner or output; a small barrier parameter and small bound pushes
# because the start (the best Monte Carlo run) is good and often on the bounds already;
# bounds not relaxed, so every iterate is an admissible disturbance.
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.mu_init": 1e-4,
    "ipopt.bound_push": 1e-8,
    "ipopt.bound_frac": 1e-8,
    "ipopt.bound_relax_factor": 0.0,
    "ipopt.warm_start_init_point": "yes",
    "ipopt.tol": 1e-12,
    "ipopt.acceptable_iter": 0,
    "ipopt.hessian_approximation": "exact",
}


@dataclass
class Unrolled:
    """The closed loop over T steps as SX expressions of the decision variables.

    Attributes
    ----------
    v, delta, box : casadi.SX
        The decision variables: v_1..v_T, delta_1..delta_T (Delta_t = delta_t g_t) and the
        offsets of [theta_0, b_0] (empty without a box).
    estimates : list of casadi.SX
        p_0..p_T.
    e, f0, gamma, ebar : list of casadi.SX
        e_t = y*_t - y_t, f0, gamma_t and ebar_t at t = 1..T (index t - 1).
    u : list of casadi.SX
        u_0..u_T.
    """

    v: cs.SX
    delta: cs.SX
    box: cs.SX
    estimates: list
    e: list
    f0: list
    gamma: list
    ebar: list
    u: list

    def variables(self, t: int) -> cs.SX:
        """The decision variables step t depends on: v_1..v_t, delta_1..delta_t, the box."""
        return cs.vertcat(self.v[:t], self.delta[:t], self.box)


def unroll(plant, law, initial: np.ndarray, ystar: np.ndarray, g: np.ndarray, *, box: bool,
           x0: np.ndarray | None = None) -> Unrolled:
    """Unroll the closed loop of ``plant`` and ``law`` over the horizon of ``ystar``.

    Parameters
    ----------
    plant : symadapt.Plant
    law : symadapt.EstimatorLaw
    initial : numpy.ndarray
        The initial estimate (the centre of the box).
    ystar, g : numpy.ndarray
        y*_t (the target of y_t) and g_t, t = 0..T; the step at t steers to y*_{t+1}.
    box : bool
        Whether theta_0 and b_0 are decision variables (offsets from ``initial``).
    x0 : numpy.ndarray, optional
        The past outputs [y_0, ..., y_{1-N}] (default zeros), as in :func:`symadapt.simulate`.

    Returns
    -------
    Unrolled
    """
    cl = closed_loop(plant, law)
    T, d = len(ystar) - 1, law.d
    v, delta = cs.SX.sym("v", T), cs.SX.sym("delta", T)
    off = cs.SX.sym("box", d + 1 if box else 0)
    est = cs.DM(initial)
    if box:
        est = cs.vertcat(est[: d + 1] + off, est[d + 1:])
    x = cs.DM.zeros(cl.N) if x0 is None else cs.DM(np.asarray(x0, dtype=float))
    ahead = next_targets(ystar)  # y*_{t+1}: the target of u_t
    u = cl.init_function(estimate=est, x=x, ystar_next=ahead[0], g=g[0])["u"]
    estimates, e, f0, gamma, ebar, us = [est], [], [], [], [], [u]
    step = cl.step_function
    for t in range(1, T + 1):
        out = step(estimate=est, x=x, u=u, ystar_next=ahead[t], v=v[t - 1], Delta=delta[t - 1] * g[t], g=g[t])
        est, x, u = out["estimate_next"], out["x_next"], out["u_next"]
        estimates.append(est)
        e.append(ystar[t] - out["y"])  # e_t = y*_t - y_t   (8)
        f0.append(out["f0"])
        gamma.append(out["gamma"])
        ebar.append(out["ebar"])
        us.append(u)
    return Unrolled(v, delta, off, estimates, e, f0, gamma, ebar, us)


def solve(objective: cs.SX, variables: cs.SX, start: np.ndarray, lower: np.ndarray, upper: np.ndarray,
          caps: tuple[int, ...]) -> list[tuple[np.ndarray, str]]:
    """Maximize ``objective`` over ``variables`` in the box [lower, upper] with IPOPT.

    One IPOPT run per iteration cap, each warm-started from the previous one's result (an
    IPOPT run stopped at its cap returns its last iterate, not its best: every result is
    returned, for the caller to re-simulate and keep the best).

    Parameters
    ----------
    objective : casadi.SX
        The scalar to maximize.
    variables : casadi.SX
        The decision variables.
    start, lower, upper : numpy.ndarray
        The start and the bounds.
    caps : tuple of int
        The iteration caps.

    Returns
    -------
    list of (numpy.ndarray, str)
        Each run's point (clipped to the bounds) and IPOPT's return status.
    """
    out = []
    x = np.clip(start, lower, upper)
    lam = None
    for cap in caps:
        solver = cs.nlpsol("falsify", "ipopt", {"x": variables, "f": -objective},
                           dict(IPOPT_OPTIONS, **{"ipopt.max_iter": int(cap)}))
        args = dict(x0=x, lbx=lower, ubx=upper)
        if lam is not None:
            args["lam_x0"] = lam
        try:
            sol = solver(**args)
        except RuntimeError as exc:  # an evaluation error at an iterate: keep the points found so far
            out.append((x, f"error: {exc}".splitlines()[0][:80]))
            break
        x = np.clip(np.array(sol["x"]).ravel(), lower, upper)
        lam = np.array(sol["lam_x"]).ravel()
        out.append((x, str(solver.stats().get("return_status", "unknown"))))
    return out
