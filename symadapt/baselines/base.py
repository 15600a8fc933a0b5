"""The protocol every estimator law satisfies, so that it simulates through
:func:`symadapt.simulate` / :func:`symadapt.simulate_batch` (compiled C) unchanged.

A law is a pure map of CasADi expressions

    (state_{t-1}, chi_{t-1}, g_t, y_t) -> state_t                          (20)-style

whose state starts with the estimate layout of (19), ``[theta_1..theta_d, b, D, eps]``
(DESIGN.md section 3), optionally followed by law-specific entries (the covariance of
RLS, the integrator of a fixed-gain controller). The certainty-equivalence control (11)
reads theta and b from the first d + 1 entries, so every law below drives the same
controller; the result arrays ``estimate``, ``.theta``, ``.b``, ``.D``, ``.eps`` and V (26)
(computed on the first d + 3 entries) keep their meaning.

:class:`symadapt.AdaptiveLaw` (the paper's law) is registered as a virtual subclass of
:class:`EstimatorLaw`; the baselines subclass it.
"""

from __future__ import annotations

import abc

import casadi as cs
import numpy as np

from .. import _validate as v
from ..errors import ValidationError
from ..law import AdaptiveLaw

#: keys every ``expressions`` dict provides (the closed-loop step outputs them)
EXPRESSION_KEYS = ("estimate_next", "gamma", "ebar", "f0", "D0", "active")


class MissingBoundError(ValidationError):
    """A law needs a bound (eps, D, a parameter box, ...) that was not given."""


class EstimatorLaw(abc.ABC):
    """Abstract estimator law on the interfaces of :class:`symadapt.AdaptiveLaw`.

    Subclasses set ``d`` and implement :meth:`expressions`; ``n_extra`` (default 0) is the
    number of state entries after ``[theta, b, D, eps]``.
    """

    d: int
    #: a short name used in tables
    label: str = "law"
    #: which bounds/prior knowledge the law needs (documentation, shown in tables)
    requires: tuple[str, ...] = ()

    @property
    def n_extra(self) -> int:
        return 0

    @property
    def n_estimate(self) -> int:
        """Length of the law's state: d + 3 + n_extra."""
        return self.d + 3 + self.n_extra

    @abc.abstractmethod
    def expressions(self, estimate: cs.SX, chi: cs.SX, g: cs.SX, y: cs.SX) -> dict[str, cs.SX]:
        """The update as CasADi expressions; keys :data:`EXPRESSION_KEYS`."""

    def extend_initial(self, initial) -> np.ndarray:
        """The full initial state from an initial estimate [theta, b, D, eps] (d + 3), or
        from a (B, d + 3) array; a full state (n_estimate) is returned unchanged."""
        arr = v.finite_array("initial", initial)
        if arr.shape[-1] == self.n_estimate:
            return arr
        if arr.shape[-1] != self.d + 3:
            from ..errors import ShapeError

            raise ShapeError(
                "initial",
                f"an estimate of length d + 3 = {self.d + 3} or a full state of length {self.n_estimate}",
                f"shape {arr.shape}",
            )
        return np.concatenate(
            [arr, np.broadcast_to(self._initial_extra(arr), arr.shape[:-1] + (self.n_extra,))], axis=-1
        )

    def _initial_extra(self, initial: np.ndarray) -> np.ndarray:
        return np.zeros(self.n_extra)

    def check_extra(self, name: str, extra: np.ndarray, where: str = "") -> None:
        """Validate the law-specific part of an initial state (raise ValidationError);
        the default accepts any finite values (already checked by the caller)."""
        return None

    def closed_loop(self, plant):
        """The ClosedLoop of this law on ``plant`` (overridden by fixed-gain controllers)."""
        from ..controller import ClosedLoop

        return ClosedLoop(plant, self)

    def _function(self) -> cs.Function:
        est = cs.SX.sym("estimate", self.n_estimate)
        chi = cs.SX.sym("chi", self.d + 1)
        g, y = cs.SX.sym("g"), cs.SX.sym("y")
        out = self.expressions(est, chi, g, y)
        return cs.Function(
            f"{self.label.replace('-', '_')}_update",
            [est, chi, g, y],
            [out[k] for k in EXPRESSION_KEYS],
            ["estimate", "chi", "g", "y"],
            list(EXPRESSION_KEYS),
        )

    def casadi_function(self) -> cs.Function:
        """The CasADi Function of one step: (estimate, chi, g, y) -> EXPRESSION_KEYS."""
        fn = self.__dict__.get("_fn_cache")
        if fn is None:
            fn = self._function()
            self.__dict__["_fn_cache"] = fn
        return fn

    def step(self, estimate, chi, g, y) -> dict[str, np.ndarray]:
        """Evaluate one step numerically (pure)."""
        estimate = v.finite_array("estimate", estimate, shape=(self.n_estimate,))
        chi = v.finite_array("chi", chi, shape=(self.d + 1,))
        g = v.real_scalar("g", g)
        y = v.real_scalar("y", y)
        res = self.casadi_function()(estimate=estimate, chi=chi, g=g, y=y)
        return {
            k: np.array(res[k]).ravel() if k == "estimate_next" else float(res[k]) for k in EXPRESSION_KEYS
        }


EstimatorLaw.register(AdaptiveLaw)
