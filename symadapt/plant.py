r"""The linearly parameterized plant (1)-(4).

.. math::

    y_t = f(x_{t-1}) + b u_{t-1} + v_t + \Delta_t \qquad (1), (3)

with :math:`x_{t-1} = [y_{t-1}, \dots, y_{t-N}]`. By default the true nonlinearity is the model,
:math:`f = \theta^T \phi` (2), and the unmodeled term :math:`\Delta_t` comes from the scenario. A different
``true_f`` adds the mismatch :math:`f - \theta^T \phi` to :math:`\Delta_t`, as in (4).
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
    r""":math:`y_t = f(x_{t-1}) + b u_{t-1} + v_t + \Delta_t` (1), (3): the plant; :math:`f = \theta^T \phi` by default.

    Frozen; compares by identity. ``theta`` is stored as a float64 array and ``b`` as a
    float after validation.

    Parameters
    ----------
    theta : array_like
        The true parameter vector :math:`\theta` of (2), length ``basis.d`` (a scalar is accepted
        for d = 1).
    b : float
        The control gain :math:`b` of (1), nonzero, either sign.
    basis : Basis
        The basis :math:`\phi` (2).
    true_f : callable, optional
        ``true_f(x)`` on the basis symbol x (a ``casadi.SX`` of length N), returning the
        true :math:`f(x)` of (1) as a scalar SX expression (or a number). When omitted,
        :math:`f = \theta^T \phi(x)`; when given, the mismatch :math:`f - \theta^T \phi` (4) is added to the
        scenario's :math:`\Delta_t`.
    name : str, optional
        A short name for titles and tables (figures of its runs are titled with it); default
        ``"<basis name> plant"``.

    Raises
    ------
    ParameterTypeError
        ``basis`` is not a Basis; ``theta`` or ``b`` is not real; ``true_f`` is not callable;
        ``name`` is not a string.
    ShapeError
        ``theta`` has not d entries; ``true_f`` does not return a scalar SX expression.
    NonFiniteError
        ``theta`` or ``b`` is NaN or infinite; ``true_f`` is not finite at x = 0.
    ValidationError
        ``b == 0``; ``name`` is empty.

    Examples
    --------
    >>> import symadapt as sa
    >>> plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())
    >>> plant.parameters, plant.true_extended(eps=0.5, D=1.0)
    (array([-0.5,  4. ]), array([-0.5,  4. ,  1. ,  0.5]))
    >>> plant.name, sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper(), name="tank").name
    ('paper plant', 'tank')
    """

    theta: np.ndarray
    b: float
    basis: Basis
    true_f: Callable | None = field(default=None, repr=False)
    name: str | None = None

    def __post_init__(self):
        if not isinstance(self.basis, Basis):
            raise ParameterTypeError("basis", "a symadapt.Basis", self.basis)
        if self.name is None:
            object.__setattr__(self, "name", f"{self.basis.name} plant")
        elif not isinstance(self.name, str):
            raise ParameterTypeError("name", "a string (the plant's name in titles)", self.name)
        elif not self.name.strip():
            raise ValidationError("name", "a non-empty name", self.name)
        theta = v.real_array("theta", self.theta)
        theta = v.finite_array("theta", np.atleast_1d(theta), shape=(self.basis.d,))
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
            val = float(cs.Function("true_f", [x], [f], ["x"], ["f"])(x=np.zeros(self.basis.N))["f"])
            if not np.isfinite(val):
                raise NonFiniteError("true_f", "a finite value at x = 0", val)
        object.__setattr__(self, "_f_expr", f)

    @property
    def N(self) -> int:
        """Number of past outputs in x (the basis's N)."""
        return self.basis.N

    @property
    def d(self) -> int:
        r"""Number of basis functions, the length of :math:`\theta` (the basis's d)."""
        return self.basis.d

    def f_expression(self, x: cs.SX) -> cs.SX:
        r"""The true f(x) of (1) as an expression of ``x`` (substituted for the basis symbol).

        Parameters
        ----------
        x : casadi.SX
            An (N, 1) expression of past outputs.

        Returns
        -------
        casadi.SX
            The scalar :math:`f(x)`: ``true_f`` when given, else :math:`\theta^T \phi(x)`.
        """
        return cs.substitute(self._f_expr, self.basis.x, x)

    def output_expression(self, x: cs.SX, u: cs.SX, v_t: cs.SX, delta_t: cs.SX) -> cs.SX:
        r""":math:`y_t = f(x_{t-1}) + b u_{t-1} + v_t + \Delta_t`   (1), (3).

        Parameters
        ----------
        x : casadi.SX
            :math:`x_{t-1} = [y_{t-1}, \dots, y_{t-N}]` (length N).
        u : casadi.SX
            :math:`u_{t-1}`.
        v_t : casadi.SX
            The disturbance :math:`v_t` (6).
        delta_t : casadi.SX
            The unmodeled term :math:`\Delta_t` (7).

        Returns
        -------
        casadi.SX
            The scalar :math:`y_t`.
        """
        return self.f_expression(x) + self.b * u + v_t + delta_t

    @property
    def parameters(self) -> np.ndarray:
        r""":math:`[\theta, b]`, the vector :math:`\theta_0` of (13) for the true plant."""
        return np.concatenate([self.theta, [self.b]])

    def true_extended(self, eps: float, D: float) -> np.ndarray:
        r"""The extended true vector :math:`[\theta, b, D, \varepsilon]` of (19), (26) for given bounds.

        Parameters
        ----------
        eps : float
            The bound :math:`\varepsilon` on :math:`|v_t|` (6).
        D : float
            The bound :math:`D` on :math:`\delta_t` (7b).

        Returns
        -------
        numpy.ndarray
            The (d + 3,) vector, the reference point of :math:`V_t` (26). The bounds are not
            checked.
        """
        return np.concatenate([self.theta, [self.b, D, eps]])
