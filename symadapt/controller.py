"""The closed loop, assembled once: the adaptive controller (law + (11)) and the plant.

    u_t = b_t^{-1} [y*_t - theta_t^T phi(x_t)]                             (11)

:class:`Controller` is the controller half: from the measured output y_t it forms the
regressor chi_{t-1} = [phi(x_{t-1}), u_{t-1}] (18), runs the law (15)-(24), shifts the past
outputs and computes u_t from the new estimate. Its step Function is what the generated C
controller runs (``symadapt.codegen``) and what python-control's controller system wraps
(``symadapt.interop``). :class:`ClosedLoop` puts the plant (3) in front of it: the closed
loop's step Function *calls* the controller's, so the simulated, the proved and the
generated loop are one CasADi graph. Nothing else in the package builds a loop.

The time convention (docs/conventions.md): the plant produces y_t from x_{t-1}, u_{t-1},
v_t, Delta_t; the law updates with chi_{t-1}, g_t, y_t; then u_t uses the new estimate. At
t = 0 there is no update: u_0 comes from (11) with the initial estimate.
"""

from __future__ import annotations

import hashlib
import inspect
from functools import cached_property, lru_cache

import casadi as cs

from .basis import Basis
from .errors import ParameterTypeError, ShapeError
from .law.protocol import DIAGNOSTICS, INITIAL_DIAGNOSTICS, EstimatorLaw
from .plant import Plant

#: inputs and outputs of :attr:`Controller.step_function`
CONTROLLER_INPUTS = ("estimate", "x", "u", "y", "g", "ystar")
CONTROLLER_OUTPUTS = ("estimate_next", "x_next", "u_next", *DIAGNOSTICS, "singular")
#: inputs and outputs of :attr:`Controller.init_function`
INIT_INPUTS = ("estimate", "x", "ystar")
INIT_OUTPUTS = ("u", "singular")
#: inputs and outputs of :attr:`ClosedLoop.step_function`. The first three outputs are the
#: carried state, in the order of the first three inputs, so the Function chains with mapaccum.
STEP_INPUTS = ("estimate", "x", "u", "ystar", "v", "Delta", "g")
STEP_OUTPUTS = ("estimate_next", "x_next", "u_next", "y", "gamma", "ebar", "f0", "D0", "active", "singular")
#: inputs and outputs of :attr:`ClosedLoop.init_function` (t = 0)
START_INPUTS = ("estimate", "x", "ystar", "g")
START_OUTPUTS = ("u", "singular", *INITIAL_DIAGNOSTICS)


def _check_law(law) -> EstimatorLaw:
    if not isinstance(law, EstimatorLaw):
        raise ParameterTypeError(
            "law", "a symadapt.AdaptiveLaw or another symadapt.EstimatorLaw (a baseline, your own)", law)
    return law


def control_expression(law: EstimatorLaw, phi_x: cs.SX, estimate: cs.SX, ystar: cs.SX, *,
                       x: cs.SX | None = None) -> cs.SX:
    """u_t = b_t^{-1} [y*_t - theta_t^T phi(x_t)]   (11): ``law``'s control from the estimate at t.

    The law's :meth:`~symadapt.law.EstimatorLaw.control` hook with the ``singular`` flag
    dropped. The default hook, (11), reads phi(x_t) only; a law whose control reads x_t
    itself (a fixed-gain controller) needs ``x``.

    Parameters
    ----------
    law : EstimatorLaw
        The law whose control hook is used.
    phi_x : casadi.SX
        phi(x_t).
    estimate : casadi.SX
        The state at t.
    ystar : casadi.SX
        The set-point.
    x : casadi.SX, optional
        x_t, for laws whose control reads it.

    Returns
    -------
    casadi.SX
        u_t (guarded at b_t = 0, see :func:`symadapt.law.terms.certainty_equivalence`).

    Raises
    ------
    ParameterTypeError
        ``law`` is not an EstimatorLaw.
    """
    return _check_law(law).control(estimate, phi_x, x, ystar)[0]


class _Dimensions:
    """N and the state length of a loop part holding ``basis`` and ``law``."""

    basis: Basis
    law: EstimatorLaw

    @property
    def N(self) -> int:
        """Number of past outputs in x."""
        return self.basis.N

    @property
    def n_estimate(self) -> int:
        """Length of the law's state."""
        return self.law.n_estimate


def _takes_floor(law: EstimatorLaw) -> bool:
    """Whether ``law.control`` accepts the keyword ``b_floor`` (the base class's does)."""
    try:
        params = inspect.signature(law.control).parameters
    except (TypeError, ValueError):
        return False
    return "b_floor" in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


class Controller(_Dimensions):
    """The adaptive controller: a basis phi (2) and a law, as CasADi Functions of one step.

    From x_{t-1}, u_{t-1} and the measured y_t it forms chi_{t-1} (18), runs the law's
    update, shifts the past outputs to x_t and computes u_t from the new estimate (11).
    Its Functions are the ones the generated C and the python-control controller run.

    Parameters
    ----------
    basis : Basis
        The basis the law's regressor is built from.
    law : EstimatorLaw
        The estimator (``law.d`` must equal ``basis.d``).

    Raises
    ------
    ParameterTypeError
        ``basis`` is not a Basis or ``law`` is not an EstimatorLaw.
    ShapeError
        ``law.d != basis.d``.

    Examples
    --------
    >>> import symadapt as sa
    >>> ctrl = sa.Controller(sa.Basis.paper(), sa.AdaptiveLaw(1))
    >>> ctrl.init_function(estimate=[1.5, 0.5, 0.0, 0.0], x=[0.0], ystar=1.0)["u"]   # (1 - 0) / 0.5
    DM(2)
    """

    def __init__(self, basis: Basis, law: EstimatorLaw):
        if not isinstance(basis, Basis):
            raise ParameterTypeError("basis", "a symadapt.Basis", basis)
        law = _check_law(law)
        if basis.d != law.d:
            raise ShapeError("basis", f"a basis with d = {law.d} functions (the law's)", f"d = {basis.d}")
        self.basis = basis
        self.law = law

    def expressions(self, estimate: cs.SX, x: cs.SX, u: cs.SX, y: cs.SX, g: cs.SX, ystar: cs.SX) -> dict:
        """One controller step t-1 -> t as expressions (keys :data:`CONTROLLER_OUTPUTS`).

        chi_{t-1} = [phi(x_{t-1}), u_{t-1}] (18); the law's
        :meth:`~symadapt.law.EstimatorLaw.controller_expressions` (for the paper's law
        (15)-(24)); x_t = :meth:`Basis.shift` (x_{t-1}, y_t); u_t and ``singular`` from the
        law's :meth:`~symadapt.law.EstimatorLaw.control` with the new estimate (11).

        Parameters
        ----------
        estimate : casadi.SX
            The law's state at t - 1 (length :attr:`n_estimate`).
        x : casadi.SX
            x_{t-1} = [y_{t-1}..y_{t-N}].
        u : casadi.SX
            u_{t-1}.
        y : casadi.SX
            The measured output y_t.
        g : casadi.SX
            The known bound g_t (7).
        ystar : casadi.SX
            The set-point y*_t.

        Returns
        -------
        dict of str to casadi.SX
            ``estimate_next, x_next, u_next``, the law's diagnostics ``gamma, ebar, f0, D0,
            active, norm2`` and ``singular``.
        """
        basis, law = self.basis, self.law
        chi = cs.vertcat(basis.at(x), u)  # chi_{t-1} = [phi(x_{t-1}), u_{t-1}]   (18)
        out = dict(law.controller_expressions(estimate, chi, g, y, ystar))  # (15)-(24)
        x_next = basis.shift(x, y)  # x_t
        # a lower bound of |b_t| for the division's analysis, to a control that takes it (a
        # law that overrides control(estimate, phi_x, x, ystar) keeps its own division)
        floor = law.control_floor(estimate) if _takes_floor(law) else None
        extra = {} if floor is None else {"b_floor": floor}
        u_next, singular = law.control(out["estimate_next"], basis.at(x_next), x_next, ystar, **extra)  # (11)
        return dict(out, x_next=x_next, u_next=u_next, singular=singular)

    @cached_property
    def step_function(self) -> cs.Function:
        """controller_step(estimate, x, u, y, g, ystar) -> :data:`CONTROLLER_OUTPUTS` (:meth:`expressions`)."""
        sym = dict(estimate=cs.SX.sym("estimate", self.n_estimate), x=cs.SX.sym("x", self.N),
                   **{k: cs.SX.sym(k) for k in ("u", "y", "g", "ystar")})
        out = self.expressions(**sym)
        return cs.Function("controller_step", [sym[k] for k in CONTROLLER_INPUTS],
                           [out[k] for k in CONTROLLER_OUTPUTS], list(CONTROLLER_INPUTS), list(CONTROLLER_OUTPUTS))

    @cached_property
    def init_function(self) -> cs.Function:
        """controller_init(estimate, x, ystar) -> (u, singular): the control u_0 at t = 0 (no update)."""
        est, x, ystar = cs.SX.sym("estimate", self.n_estimate), cs.SX.sym("x", self.N), cs.SX.sym("ystar")
        u, singular = self.law.control(est, self.basis.at(x), x, ystar)  # (11) at t = 0
        return cs.Function("controller_init", [est, x, ystar], [u, singular], list(INIT_INPUTS),
                           list(INIT_OUTPUTS))


class ClosedLoop(_Dimensions):
    """The plant (3) and the adaptive controller as CasADi Functions of one step.

    The step Function computes y_t (3) and calls :attr:`Controller.step_function` on it,
    so the simulated, proved and generated loops are one graph. Build it with
    :func:`closed_loop` to share the cached instance.

    Parameters
    ----------
    plant : Plant
        The plant; its basis is the controller's.
    law : EstimatorLaw
        The estimator (``law.d`` must equal ``plant.d``).

    Raises
    ------
    ParameterTypeError
        ``plant`` is not a Plant or ``law`` is not an EstimatorLaw.
    ShapeError
        ``law.d != plant.d`` (the error names ``law``).

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.controller import closed_loop
    >>> ex = sa.paper_example()
    >>> cl = closed_loop(ex.plant, ex.law)
    >>> cl.step_function.name_in()
    ['estimate', 'x', 'u', 'ystar', 'v', 'Delta', 'g']
    >>> closed_loop(ex.plant, ex.law) is cl
    True
    """

    def __init__(self, plant: Plant, law: EstimatorLaw):
        if not isinstance(plant, Plant):
            raise ParameterTypeError("plant", "a symadapt.Plant", plant)
        law = _check_law(law)
        if plant.d != law.d:
            raise ShapeError("law", f"a law for d = {plant.d} basis functions (the plant's)",
                             f"a law with d = {law.d}")
        self.plant = plant
        self.basis = plant.basis
        self.law = law
        self.controller = Controller(plant.basis, law)

    @cached_property
    def step_function(self) -> cs.Function:
        """closed_loop_step(estimate, x, u, ystar, v, Delta, g) -> :data:`STEP_OUTPUTS`.

        ``x`` = x_{t-1} = [y_{t-1}..y_{t-N}], ``u`` = u_{t-1}, signals at time t. The plant's
        y_t (3) fed to :attr:`Controller.step_function` (called, so the graph is the
        controller's own).
        """
        est = cs.SX.sym("estimate", self.n_estimate)
        x = cs.SX.sym("x", self.N)
        u, ystar, vt, delta, g = (cs.SX.sym(n) for n in ("u", "ystar", "v", "Delta", "g"))
        y = self.plant.output_expression(x, u, vt, delta)  # (3)
        ctrl = self.controller.step_function(estimate=est, x=x, u=u, y=y, g=g, ystar=ystar)
        outs = dict(ctrl, y=y)
        # common subexpressions (phi(x_{t-1}) appears in the plant and in chi) merged once
        exprs = cs.cse([outs[k] for k in STEP_OUTPUTS])
        return cs.Function("closed_loop_step", [est, x, u, ystar, vt, delta, g], exprs, list(STEP_INPUTS),
                           list(STEP_OUTPUTS))

    @cached_property
    def init_function(self) -> cs.Function:
        """closed_loop_init(estimate, x, ystar, g) -> :data:`START_OUTPUTS`: t = 0.

        u_0 from :attr:`Controller.init_function` (11) and the law's t = 0 diagnostics
        (:meth:`EstimatorLaw.initial_expressions`: no update at t = 0).
        """
        est, x = cs.SX.sym("estimate", self.n_estimate), cs.SX.sym("x", self.N)
        ystar, g = cs.SX.sym("ystar"), cs.SX.sym("g")
        u = self.controller.init_function(estimate=est, x=x, ystar=ystar)
        diag = self.law.initial_function()(estimate=est, g=g)
        outs = dict(u, **diag)
        return cs.Function("closed_loop_init", [est, x, ystar, g], [outs[k] for k in START_OUTPUTS],
                           list(START_INPUTS), list(START_OUTPUTS))

    @cached_property
    def key(self) -> str:
        """The SHA-256 hex digest of the serialized step and init Functions (identifies compiled code)."""
        text = self.step_function.serialize() + self.init_function.serialize()
        return hashlib.sha256(text.encode()).hexdigest()


def closed_loop(plant: Plant, law: EstimatorLaw) -> ClosedLoop:
    """The (cached) :class:`ClosedLoop` of a plant and a law.

    Up to 64 loops are kept, keyed by the plant and the law (both hash by identity unless
    a law defines its own hash); a law that is not hashable gets a new, uncached loop.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law, ``law.d == plant.d``.

    Returns
    -------
    ClosedLoop
        The loop; the same object for the same (hashable) plant and law.

    Raises
    ------
    ParameterTypeError
        ``plant`` is not a Plant or ``law`` is not an EstimatorLaw.
    ShapeError
        ``law.d != plant.d``.
    """
    if not isinstance(plant, Plant):
        raise ParameterTypeError("plant", "a symadapt.Plant", plant)
    try:
        hash(_check_law(law))
    except TypeError:  # a law that is not hashable (a user's mutable dataclass): built, not cached
        return ClosedLoop(plant, law)
    return _closed_loop(plant, law)


@lru_cache(maxsize=64)
def _closed_loop(plant: Plant, law: EstimatorLaw) -> ClosedLoop:
    return ClosedLoop(plant, law)
