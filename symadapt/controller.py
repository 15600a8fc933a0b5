"""Certainty-equivalence control (11) and the closed-loop step (plant + law + controller).

    u_t = b_t^{-1} [y*_t - theta_t^T phi(x_t)]                             (11)

:class:`ClosedLoop` assembles one CasADi Function for a whole step t-1 -> t, following the
time convention of DESIGN.md section 3: the plant produces y_t from x_{t-1}, u_{t-1}, v_t,
Delta_t; the law updates with chi_{t-1}, g_t, y_t; then u_t uses the new estimate.
"""

from __future__ import annotations

import hashlib
from functools import cached_property

import casadi as cs

from .errors import ShapeError
from .law import AdaptiveLaw
from .plant import Plant

STEP_INPUTS = ("estimate", "x", "u", "ystar", "v", "Delta", "g")
# The first three outputs are the carried state, in the order of the first three inputs,
# so the Function can be chained with mapaccum.
STEP_OUTPUTS = ("estimate_next", "x_next", "u_next", "y", "gamma", "ebar", "f0", "D0", "active")


def control_expression(law: AdaptiveLaw, phi_x: cs.SX, estimate: cs.SX, ystar: cs.SX) -> cs.SX:
    """u_t = (y*_t - theta_t^T phi(x_t)) / b_t   (11)."""
    d = law.d
    return (ystar - cs.dot(estimate[:d], phi_x)) / estimate[d]


class ClosedLoop:
    """The plant and the adaptive controller as CasADi Functions of one step."""

    def __init__(self, plant: Plant, law: AdaptiveLaw):
        if plant.d != law.d:
            raise ShapeError("law", f"a law for d = {plant.d} basis functions (the plant's)",
                             f"a law with d = {law.d}")
        self.plant = plant
        self.law = law

    @property
    def N(self) -> int:
        return self.plant.N

    @property
    def n_estimate(self) -> int:
        return self.law.n_estimate

    # -- the two pieces a closed loop is made of (overridden by other controllers) --------
    def update_expressions(self, estimate: cs.SX, chi: cs.SX, g: cs.SX, y: cs.SX, ystar: cs.SX) -> dict:
        """The estimator step: the law's expressions (15)-(24) (``ystar`` unused here)."""
        return self.law.expressions(estimate, chi, g, y)

    def control(self, estimate: cs.SX, x: cs.SX, ystar: cs.SX) -> cs.SX:
        """u_t from the estimate at t and x_t = [y_t..y_{t-N+1}]: (11)."""
        basis = self.plant.basis
        return control_expression(self.law, cs.substitute(basis.expr, basis.x, x), estimate, ystar)

    @cached_property
    def step_function(self) -> cs.Function:
        """closed_loop_step(estimate, x, u, ystar, v, Delta, g) ->
        (estimate_next, x_next, u_next, y, gamma, ebar, f0, D0, active).

        ``x`` = x_{t-1} = [y_{t-1}..y_{t-N}], ``u`` = u_{t-1}, signals at time t.
        """
        N, ne = self.N, self.n_estimate
        est = cs.SX.sym("estimate", ne)
        x = cs.SX.sym("x", N)
        u = cs.SX.sym("u")
        ystar, vt, delta, g = (cs.SX.sym(n) for n in ("ystar", "v", "Delta", "g"))
        basis = self.plant.basis
        y = self.plant.output_expression(x, u, vt, delta)  # (3)
        phi_prev = cs.substitute(basis.expr, basis.x, x)  # phi(x_{t-1})
        chi = cs.vertcat(phi_prev, u)  # chi_{t-1} = [phi(x_{t-1}), u_{t-1}]   (18)
        law = self.update_expressions(est, chi, g, y, ystar)
        x_next = cs.vertcat(y, x[: N - 1]) if N > 1 else y
        u_next = self.control(law["estimate_next"], x_next, ystar)  # (11)
        outs = dict(law, x_next=x_next, u_next=u_next, y=y)
        # common subexpressions (phi(x_{t-1}) appears in the plant and in chi) merged once
        exprs = cs.cse([outs[k] for k in STEP_OUTPUTS])
        return cs.Function("closed_loop_step", [est, x, u, ystar, vt, delta, g],
                           exprs, list(STEP_INPUTS), list(STEP_OUTPUTS))

    def block_function(self, K: int) -> cs.Function:
        """K consecutive steps unrolled into one Function (for the compiled batch path).

        Inputs as ``step_function`` but with ystar, v, Delta, g of length K; outputs
        estimate (d+3 x K, column j = step j), x_next (after the K steps), then u_next, y,
        gamma, ebar, f0, D0, active (K x 1 each). The same operations in the same order as K
        calls of ``step_function``, so the values are identical.
        """
        F = self.step_function
        est0 = cs.SX.sym("estimate", self.n_estimate)
        x0 = cs.SX.sym("x", self.N)
        u0 = cs.SX.sym("u")
        sig = [cs.SX.sym(n, K) for n in ("ystar", "v", "Delta", "g")]
        cols = {k: [] for k in STEP_OUTPUTS}
        est, x, u = est0, x0, u0
        for j in range(K):
            out = F(est, x, u, *(s[j] for s in sig))
            for k, val in zip(STEP_OUTPUTS, out):
                cols[k].append(val)
            est, x, u = out[0], out[1], out[2]
        outs = [cs.horzcat(*cols["estimate_next"]), x] + [cs.vertcat(*cols[k]) for k in STEP_OUTPUTS[2:]]
        return cs.Function("closed_loop_block", [est0, x0, u0, *sig], outs, list(STEP_INPUTS),
                           ["estimate_seq", "x_next", *STEP_OUTPUTS[2:]])

    @cached_property
    def init_function(self) -> cs.Function:
        """closed_loop_init(estimate, x, ystar) -> u: the control u_0 at t = 0 (no update)."""
        est = cs.SX.sym("estimate", self.n_estimate)
        x = cs.SX.sym("x", self.N)
        ystar = cs.SX.sym("ystar")
        return cs.Function("closed_loop_init", [est, x, ystar], [self.control(est, x, ystar)],
                           ["estimate", "x", "ystar"], ["u"])

    @cached_property
    def key(self) -> str:
        """A hash of the two Functions' expression graphs (identifies compiled code)."""
        text = self.step_function.serialize() + self.init_function.serialize()
        return hashlib.sha256(text.encode()).hexdigest()
