"""The linearly parameterized plant (1)-(4).

    y_t = f(x_{t-1}) + b u_{t-1} + v_t + Delta_t                         (1)/(3)

with x_{t-1} = [y_{t-1}, ..., y_{t-N}]. By default the true nonlinearity is the model,
f = theta^T phi (2), and the unmodeled term Delta_t comes from the scenario. A different
``true_f`` adds the mismatch f - theta^T phi to Delta_t, as in (4).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as cs
import numpy as np

from . import _validate as v
from .basis import Basis
from .errors import NonFiniteError, ParameterTypeError, ShapeError, ValidationError


@dataclass(frozen=True, eq=False)
class Plant:
    """The plant (3): parameters ``theta`` (d), ``b`` (nonzero, either sign), a ``basis``.

    ``true_f`` is an optional callable on a CasADi SX vector x (length N) returning the true
    f(x) of (1); when omitted, f = theta^T phi(x).
    """

    theta: np.ndarray
    b: float
    basis: Basis
    true_f: Callable | None = field(default=None, repr=False)

    def __post_init__(self):
        if not isinstance(self.basis, Basis):
            raise ParameterTypeError("basis", "a symadapt.Basis", self.basis)
        theta = v.finite_array("theta", np.atleast_1d(np.asarray(self.theta, dtype=float))
                               if not isinstance(self.theta, str) else self.theta,
                               shape=(self.basis.d,))
        object.__setattr__(self, "theta", theta)
        b = v.real_scalar("b", self.b)
        if b == 0.0:
            raise ValidationError("b", "a nonzero control gain (b != 0, either sign)", self.b)
        object.__setattr__(self, "b", b)
        x = self.basis.x
        model = cs.dot(cs.DM(theta), self.basis.expr)
        if self.true_f is None:
            f = model
        else:
            if not callable(self.true_f):
                raise ParameterTypeError("true_f", "a callable on a CasADi SX vector", self.true_f)
            f = self.true_f(x)
            if isinstance(f, (int, float)):
                f = cs.SX(f)
            if not isinstance(f, cs.SX) or f.numel() != 1:
                raise ShapeError("true_f", "a scalar CasADi expression",
                                 getattr(f, "shape", type(f).__name__))
            val = float(cs.Function("f", [x], [f])(np.zeros(self.basis.N)))
            if not np.isfinite(val):
                raise NonFiniteError("true_f", "a finite value at x = 0", val)
        object.__setattr__(self, "_f_expr", f)

    @property
    def N(self) -> int:
        return self.basis.N

    @property
    def d(self) -> int:
        return self.basis.d

    def f_expression(self, x: cs.SX) -> cs.SX:
        """The true f(x) of (1) as an expression of ``x`` (substituted into the basis symbol)."""
        return cs.substitute(self._f_expr, self.basis.x, x)

    def output_expression(self, x: cs.SX, u: cs.SX, v_t: cs.SX, delta_t: cs.SX) -> cs.SX:
        """y_t = f(x_{t-1}) + b u_{t-1} + v_t + Delta_t   (1), (3)."""
        return self.f_expression(x) + self.b * u + v_t + delta_t

    @property
    def parameters(self) -> np.ndarray:
        """[theta, b], the vector theta_0 of (13) for the true plant."""
        return np.concatenate([self.theta, [self.b]])

    def true_extended(self, eps: float, D: float) -> np.ndarray:
        """The extended true vector [theta, b, D, eps] of (19)/(26) for given bounds."""
        return np.concatenate([self.theta, [self.b, D, eps]])
