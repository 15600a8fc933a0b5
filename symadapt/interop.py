r"""python-control interop: the closed loop, the plant and the controller as
``control.NonlinearIOSystem`` objects with dt = 1, wrapping the package's CasADi Functions.

Time alignment. python-control advances ``x[k+1] = f(k, x[k], u[k])``; in the closed loop
the state at index k is :math:`(\mathrm{estimate}_k, x_k, u_k)` and the input column k carries the signals
of the *next* step, :math:`(y^*_{k+2}, v_{k+1}, \Delta_{k+1}, g_{k+1})`: the step k -> k+1 computes
:math:`u_{k+1}`, which steers :math:`y_{k+2}` to its target (docs/conventions.md). :func:`closed_loop_inputs`
builds that array from a Scenario and :func:`response` runs the whole thing, reproducing
:func:`symadapt.simulate`.

For the separate systems: :func:`plant_nlsys` has state :math:`x_k` and inputs :math:`(u_k, v_{k+1}, \Delta_{k+1})`
and output :math:`y_k = x_k[0]` (strictly proper); :func:`controller_nlsys` has inputs
:math:`(y_k, \mathrm{ystar\_next}_k = y^*_{k+1}, g_k)`, output :math:`u_k` (with feedthrough) and
:math:`\mathrm{estimate}_k`, and a start
flag in its state so that, as docs/conventions.md states, there is no update at k = 0.

The two closed-loop forms take the same inputs in the same order, :data:`INPUTS` =
(ystar_next, v, Delta, g), and give the same outputs (y, u, the law's state). They differ in
the time of the set-point and g only: :func:`to_nlsys` reads the signals of step k+1 in column
k, :func:`interconnected` reads :math:`y^*_{k+1}` and :math:`g_k` (and :math:`v_{k+1}`, :math:`\Delta_{k+1}`); build
the input array with
the helper of the form (:func:`closed_loop_inputs`, :func:`interconnected_inputs`), or with
:func:`inputs`, which picks it from the system. Every system wraps the
Functions of :class:`symadapt.controller.ClosedLoop` / :class:`~symadapt.controller.Controller`;
none assembles a loop of its own.
"""

from __future__ import annotations

import casadi as cs
import control
import numpy as np

from . import _validate as val
from .basis import Basis
from .controller import STEP_OUTPUTS, closed_loop
from .law.protocol import EstimatorLaw
from .plant import Plant
from .results import estimate_labels
from .signals import Scenario

#: the inputs of both closed-loop forms, in order (:func:`to_nlsys`, :func:`interconnected`)
INPUTS = ("ystar_next", "v", "Delta", "g")


def _estimate_names(law) -> list[str]:
    r"""Names of the estimate entries: :math:`\theta, b, D, \varepsilon`, then a baseline law's extra state."""
    return estimate_labels(law.d, law.n_estimate)


def to_nlsys(plant: Plant, law: EstimatorLaw, *,
             name: str = "symadapt_closed_loop") -> control.NonlinearIOSystem:
    r"""The closed loop (3) + (15)-(24) + (11) as one discrete-time NonlinearIOSystem.

    The update calls :attr:`ClosedLoop.step_function <symadapt.controller.ClosedLoop.step_function>`.
    States: the law's state (``law.n_estimate``: :math:`\theta, b, D, \varepsilon`, then ``extra_1``..), x
    (N past outputs ``x[j]``), u. Inputs (the next step's signals): ystar_next, v, Delta, g.
    Outputs: y (= x[0]), u, then the law's state.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d == plant.d``).
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The system, dt = 1; drive it with :func:`closed_loop_inputs` from
        :func:`closed_loop_initial_state`.

    Raises
    ------
    ParameterTypeError, ShapeError
        As :func:`symadapt.controller.closed_loop` (not a Plant / EstimatorLaw, ``law.d !=
        plant.d``).
    """
    cl = closed_loop(plant, law)
    F = cl.step_function
    ne, N = cl.n_estimate, cl.N
    i = {k: j for j, k in enumerate(STEP_OUTPUTS)}

    def update(t, xs, us, params):
        est, x, u = xs[:ne], xs[ne:ne + N], xs[ne + N]
        out = F(est, x, u, us[0], us[1], us[2], us[3])
        return np.concatenate([np.array(out[i["estimate_next"]]).ravel(), np.array(out[i["x_next"]]).ravel(),
                               [float(out[i["u_next"]])]])

    def output(t, xs, us, params):
        return np.concatenate([[xs[ne], xs[ne + N]], xs[:ne]])

    states = _estimate_names(law) + [f"x[{j}]" for j in range(N)] + ["u"]
    return control.nlsys(update, output, inputs=list(INPUTS),
                         outputs=["y", "u"] + _estimate_names(law), states=states, dt=1, name=name)


def closed_loop_inputs(scenario: Scenario) -> np.ndarray:
    r"""The (4, T+1) input array for :func:`to_nlsys`: column k holds the signals of step k+1.

    Those are :math:`y^*_{k+2}` (:attr:`Scenario.ystar_next` at k+1, the target of :math:`u_{k+1}`), :math:`v_{k+1}`,
    :math:`\Delta_{k+1}` and :math:`g_{k+1}`. The last column (k = T) repeats the signals at T; it is not used.

    Parameters
    ----------
    scenario : Scenario
        The signals.

    Returns
    -------
    numpy.ndarray
        Rows ystar_next, v, Delta, g.
    """
    U = np.stack([scenario.ystar_next, scenario.v, scenario.Delta, scenario.g])
    return np.concatenate([U[:, 1:], U[:, -1:]], axis=1)


def closed_loop_initial_state(plant: Plant, law: EstimatorLaw, initial, *, scenario: Scenario, x0=None) -> np.ndarray:
    r""":math:`[\mathrm{estimate}_0, x_0, u_0]` for :func:`to_nlsys`, with :math:`u_0` from (11) at t = 0 (no update).

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d == plant.d``).
    initial : array_like
        The initial estimate (as for :func:`symadapt.simulate`).
    scenario : Scenario
        The signals (:math:`y^*_1` enters :math:`u_0`).
    x0 : array_like, optional
        Initial past outputs :math:`[y_0, \dots, y_{1-N}]` (default zeros).

    Returns
    -------
    numpy.ndarray
        The initial state, length n_estimate + N + 1.

    Raises
    ------
    ParameterTypeError, ShapeError, NonFiniteError, ValidationError
        ``initial`` or ``x0`` not admissible, or a plant and law that do not make a loop,
        as in :func:`symadapt.simulate`.
    """
    cl = closed_loop(plant, law)
    p0 = law.check_initial(initial)
    x = val.past_outputs("x0", x0, plant.N)
    u0 = float(cl.controller.init_function(estimate=p0, x=x, ystar_next=scenario.ystar_next[0])["u"])
    return np.concatenate([p0, x, [u0]])


def response(plant: Plant, law: EstimatorLaw, scenario: Scenario, initial, *, x0=None,
             system: control.NonlinearIOSystem | None = None) -> control.TimeResponseData:
    """``control.input_output_response`` of the closed loop over t = 0..T.

    Reproduces :func:`symadapt.simulate` for a run that does not stop (the python-control
    run does not stop at a non-finite state or a singular control).

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d == plant.d``).
    scenario : Scenario
        The signals.
    initial : array_like
        The initial estimate.
    x0 : array_like, optional
        Initial past outputs (default zeros).
    system : control.NonlinearIOSystem, optional
        A system from :func:`to_nlsys` to reuse (default: built anew).

    Returns
    -------
    control.TimeResponseData
        Outputs y, u and the law's state at t = 0..T.

    Raises
    ------
    ParameterTypeError, ShapeError, NonFiniteError, ValidationError
        ``initial`` or ``x0`` not admissible, or a plant and law that do not make a loop,
        as in :func:`symadapt.simulate`.

    Examples
    --------
    >>> import numpy as np
    >>> import symadapt as sa
    >>> from symadapt.interop import response
    >>> ex = sa.paper_example(steps=10)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> resp = response(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> bool(np.array_equal(resp.outputs[0], r.y)), bool(np.array_equal(resp.outputs[2:].T, r.estimate))
    (True, True)
    """
    sys = system if system is not None else to_nlsys(plant, law)
    return control.input_output_response(
        sys, T=np.arange(scenario.T + 1), U=closed_loop_inputs(scenario),
        X0=closed_loop_initial_state(plant, law, initial, scenario=scenario, x0=x0))


def plant_nlsys(plant: Plant, *, name: str = "plant") -> control.NonlinearIOSystem:
    r"""The plant (3) alone. State :math:`x_k = [y_k, \dots, y_{k-N+1}]`; inputs u (:math:`u_k`), v, Delta
    (:math:`v_{k+1}`,
    :math:`\Delta_{k+1}`); output y = :math:`y_k` (strictly proper).

    Parameters
    ----------
    plant : Plant
        The plant.
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The system, dt = 1, states ``x[j]``.
    """
    N = plant.N
    x = cs.SX.sym("x", N)
    u, vt, dt_ = cs.SX.sym("u"), cs.SX.sym("v"), cs.SX.sym("Delta")
    x_next = Basis.shift(x, plant.output_expression(x, u, vt, dt_))  # (3)
    F = cs.Function("plant_step", [x, u, vt, dt_], [x_next], ["x", "u", "v", "Delta"], ["x_next"])

    def update(t, xs, us, params):
        return np.array(F(xs, us[0], us[1], us[2])).ravel()

    return control.nlsys(update, lambda t, xs, us, params: xs[:1], inputs=["u", "v", "Delta"], outputs=["y"],
                         states=[f"x[{j}]" for j in range(N)], dt=1, name=name)


def controller_function(plant: Plant, law: EstimatorLaw) -> cs.Function:
    r"""adaptive_controller(state, y, ystar_next, g) -> (state_next, u): the controller step
    (:attr:`symadapt.controller.Controller.step_function`) with state :math:`[\mathrm{estimate}_{k-1},
    x_{k-1}, u_{k-1}, \mathrm{started}]`; while ``started`` is 0 (k = 0) the estimate is kept and :math:`u_k`
    comes from :attr:`~symadapt.controller.Controller.init_function` (no update at k = 0).

    ``state_next`` is :math:`[\mathrm{estimate}_k, x_k, u_k, 1]`; ``started`` counts as set when > 0.5.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d == plant.d``).

    Returns
    -------
    casadi.Function
        The Function, inputs ``state`` (n_estimate + N + 2), ``y``, ``ystar_next`` (:math:`y^*_{k+1}`), ``g``.

    Raises
    ------
    ParameterTypeError, ShapeError
        As :func:`symadapt.controller.closed_loop` (not a Plant / EstimatorLaw, ``law.d !=
        plant.d``).
    """
    ctrl = closed_loop(plant, law).controller
    ne, N = ctrl.n_estimate, ctrl.N
    s = cs.SX.sym("state", ne + N + 2)
    y, ystar_next, g = cs.SX.sym("y"), cs.SX.sym("ystar_next"), cs.SX.sym("g")
    est, x_prev, u_prev, started = s[:ne], s[ne:ne + N], s[ne + N], s[ne + N + 1]
    step = ctrl.step_function(estimate=est, x=x_prev, u=u_prev, y=y, g=g, ystar_next=ystar_next)
    x_k = step["x_next"]
    u_start = ctrl.init_function(estimate=est, x=x_k, ystar_next=ystar_next)["u"]
    on = started > 0.5
    est_k = cs.if_else(on, step["estimate_next"], est)  # no update at k = 0
    u_k = cs.if_else(on, step["u_next"], u_start)  # (11)
    return cs.Function("adaptive_controller", [s, y, ystar_next, g], [cs.vertcat(est_k, x_k, u_k, 1), u_k],
                       ["state", "y", "ystar_next", "g"], ["state_next", "u"])


def controller_nlsys(plant: Plant, law: EstimatorLaw, *, name: str = "controller") -> control.NonlinearIOSystem:
    r"""The adaptive controller alone: inputs y, ystar_next (:math:`y^*_{k+1}`), g; outputs u and the estimate.

    Wraps :func:`controller_function`: the state is :math:`[\mathrm{estimate}_{k-1}, x_{k-1}, u_{k-1},
    \mathrm{started}]` (``prev_...`` and ``started``); the outputs at k, :math:`u_k` and :math:`\mathrm{estimate}_k`,
    depend
    on the input :math:`y_k` (feedthrough).

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d == plant.d``).
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The system, dt = 1; start it from :func:`controller_initial_state`.

    Raises
    ------
    ParameterTypeError, ShapeError
        As :func:`symadapt.controller.closed_loop` (not a Plant / EstimatorLaw, ``law.d !=
        plant.d``).
    """
    F = controller_function(plant, law)
    ne, N = law.n_estimate, plant.N

    def step(xs, us):
        return np.array(F(state=xs, y=us[0], ystar_next=us[1], g=us[2])["state_next"]).ravel()

    def output(t, xs, us, params):
        nxt = step(xs, us)
        return np.concatenate([[nxt[ne + N]], nxt[:ne]])

    states = ([f"prev_{n}" for n in _estimate_names(law)] + [f"prev_x[{j}]" for j in range(N)]
              + ["prev_u", "started"])
    return control.nlsys(lambda t, xs, us, params: step(xs, us), output, inputs=["y", "ystar_next", "g"],
                         outputs=["u"] + _estimate_names(law), states=states, dt=1, name=name)


def controller_initial_state(plant: Plant, law: EstimatorLaw, initial, *, x0=None) -> np.ndarray:
    r"""The controller state at k = 0: :math:`[\hat p_0, x_{-1}, 0, \mathrm{started} = 0]`.

    :math:`x_{-1} = [y_{-1}, \dots, y_{1-N}, 0]` is built from ``x0`` (the oldest past output is
    taken as 0; it drops out of :math:`x_0`); the :math:`u_{-1}` slot is 0 and unused.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d == plant.d``).
    initial : array_like
        The initial estimate.
    x0 : array_like, optional
        Initial past outputs :math:`[y_0, \dots, y_{1-N}]` (default zeros).

    Returns
    -------
    numpy.ndarray
        The state, length n_estimate + N + 2.

    Raises
    ------
    ParameterTypeError, ShapeError, NonFiniteError, ValidationError
        ``initial`` or ``x0`` not admissible, as in :func:`symadapt.simulate`.
    """
    p0 = law.check_initial(initial)
    x = val.past_outputs("x0", x0, plant.N)
    x_prev = np.concatenate([x[1:], [0.0]])
    return np.concatenate([p0, x_prev, [0.0, 0.0]])


def interconnected(plant: Plant, law: EstimatorLaw) -> control.InterconnectedSystem:
    """plant_nlsys and controller_nlsys connected (y -> controller, u -> plant). Inputs
    :data:`INPUTS` (the order of :func:`to_nlsys`): ystar_next (:math:`y^*_{k+1}`), v, Delta (at k+1), g (at k).
    Outputs y, u, estimate.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d == plant.d``).

    Returns
    -------
    control.InterconnectedSystem
        ``symadapt_interconnected``, dt = 1; drive it with :func:`interconnected_inputs`
        from :func:`interconnected_initial_state`.

    Raises
    ------
    ParameterTypeError, ShapeError
        As :func:`symadapt.controller.closed_loop` (not a Plant / EstimatorLaw, ``law.d !=
        plant.d``).
    """
    P = plant_nlsys(plant)
    C = controller_nlsys(plant, law)
    est = _estimate_names(law)
    return control.interconnect(
        [P, C], connections=[["controller.y", "plant.y"], ["plant.u", "controller.u"]],
        inplist=["controller.ystar_next", "plant.v", "plant.Delta", "controller.g"],
        inputs=list(INPUTS),
        outlist=["plant.y", "controller.u"] + [f"controller.{n}" for n in est],
        outputs=["y", "u"] + est, dt=1, name="symadapt_interconnected")


def interconnected_inputs(scenario: Scenario) -> np.ndarray:
    r"""The (4, T+1) input array for :func:`interconnected`: :math:`y^*_{k+1}, v_{k+1}, \Delta_{k+1}, g_k`.

    In the last column ystar_next, v and Delta repeat their values at T (unused).

    Parameters
    ----------
    scenario : Scenario
        The signals.

    Returns
    -------
    numpy.ndarray
        Rows ystar, v, Delta, g (:data:`INPUTS`).
    """
    nxt = lambda a: np.concatenate([a[1:], a[-1:]])  # noqa: E731
    return np.stack([scenario.ystar_next, nxt(scenario.v), nxt(scenario.Delta), scenario.g])


def inputs(system, scenario: Scenario) -> np.ndarray:
    """The input array of ``scenario`` for either closed-loop form: :func:`closed_loop_inputs`
    for a system of :func:`to_nlsys`, :func:`interconnected_inputs` for one of :func:`interconnected`.

    Parameters
    ----------
    system : control.NonlinearIOSystem or control.InterconnectedSystem
        A system built by :func:`to_nlsys` or :func:`interconnected`.
    scenario : Scenario
        The signals.

    Returns
    -------
    numpy.ndarray
        (4, T+1), rows :data:`INPUTS`, each at the time the system reads it.

    Raises
    ------
    ParameterTypeError
        ``system`` is neither form.
    """
    from .errors import ParameterTypeError

    if isinstance(system, control.InterconnectedSystem) and system.name == "symadapt_interconnected":
        return interconnected_inputs(scenario)
    if isinstance(system, control.NonlinearIOSystem) and list(system.input_labels) == list(INPUTS):
        return closed_loop_inputs(scenario)
    raise ParameterTypeError("system", "a system of symadapt.interop.to_nlsys or interconnected", system)


def interconnected_initial_state(plant: Plant, law: EstimatorLaw, initial, *, x0=None) -> np.ndarray:
    r"""[plant :math:`x_0`, controller state at k = 0] for :func:`interconnected`.

    Parameters
    ----------
    plant : Plant
        The plant.
    law : EstimatorLaw
        The law (``law.d == plant.d``).
    initial : array_like
        The initial estimate.
    x0 : array_like, optional
        Initial past outputs :math:`[y_0, \dots, y_{1-N}]` (default zeros).

    Returns
    -------
    numpy.ndarray
        :math:`x_0` followed by :func:`controller_initial_state`.

    Raises
    ------
    ParameterTypeError, ShapeError, NonFiniteError, ValidationError
        ``initial`` or ``x0`` not admissible, as in :func:`symadapt.simulate`.
    """
    return np.concatenate([val.past_outputs("x0", x0, plant.N), controller_initial_state(plant, law, initial, x0=x0)])
