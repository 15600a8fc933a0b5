r"""Linearized baselines with python-control, and the frozen-parameter analysis.

* :func:`linearize` -- the exact linearization of a plant (3) (or of a nominal model with
  estimated :math:`\theta`, :math:`b`) at an operating point, by CasADi Jacobians, as ``control.ss(dt=1)``.
  With the state :math:`x_t = [y_t, \dots, y_{t-N+1}]` and :math:`v = \Delta = 0`,

  .. math::

      \begin{aligned}
      x_{t+1} &= F(x_t, u_t), \quad F = [f(x_t) + b u_t, y_t, \dots, y_{t-N+2}] && (1), (3) \\
      A &= \partial F / \partial x, \quad B = \partial F / \partial u, \quad C = [1, 0, \dots, 0], \quad D = 0
      && \text{at } (x_\mathrm{op}, u_\mathrm{op}).
      \end{aligned}

* :func:`design_controller` -- fixed-gain controllers designed on the linearization of a
  nominal model: pole placement (``control.place``), LQR with integral action
  (``control.dlqr`` on the system augmented with :math:`z_{t+1} = z_t + y_{t+1} - y^*`), deadbeat
  (``control.acker`` with all poles at 0). The result is a :class:`FixedGainController`,
  an EstimatorLaw whose closed loop replaces (11) by

  .. math::

      u_t = u_\mathrm{ff}(y^*_t) - K (x_t - y^*_t \mathbf{1}) - K_z z_t, \qquad
      u_\mathrm{ff}(y^*) = (y^* - f_\mathrm{nom}(y^* \mathbf{1})) / b_\mathrm{nom}

  so it simulates through ``simulate`` / ``simulate_batch`` (compiled C) like every law
  (its integrator and control law enter the loop through the law protocol's
  ``controller_expressions`` and ``control`` hooks).

* :func:`frozen_pole` / :func:`frozen_pole_grid` -- with the estimates frozen at
  :math:`(\hat\theta, \hat b)`, the eigenvalues of the Jacobian at :math:`x = y^* \mathbf{1}` of the closed-loop map
  :math:`x_{t-1} \mapsto x_t` under the certainty-equivalence control (11); for N = 1 the single pole

  .. math::

      \lambda = \phi'(y^*) (\theta - b \hat\theta / \hat b).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import casadi as cs
import numpy as np

from .. import _validate as v
from ..basis import Basis
from ..errors import ParameterTypeError, ShapeError, ValidationError
from ..law import terms
from ..law.protocol import EstimatorLaw
from ..plant import Plant


@dataclass(frozen=True, eq=False)
class Linearization:
    """A linearization: ``sys`` (control.StateSpace, dt = 1) and the operating point.

    Parameters
    ----------
    sys : control.StateSpace
        ``control.ss(A, B, C, 0, dt=1)``: the Jacobians A = dF/dx, B = dF/du at the
        operating point and C = [1, 0, ..., 0] (a model of the deviations from it).
    x_op : numpy.ndarray
        The operating state y_op 1 (length N).
    u_op : float
        The operating input.
    y_op : float
        The operating output.
    """

    sys: object
    x_op: np.ndarray
    u_op: float
    y_op: float

    @property
    def A(self) -> np.ndarray:
        """The (N, N) state matrix dF/dx at the operating point."""
        return np.asarray(self.sys.A)

    @property
    def B(self) -> np.ndarray:
        """The (N, 1) input matrix dF/du at the operating point."""
        return np.asarray(self.sys.B)


def _model(plant: Plant, theta=None, b=None) -> Plant:
    if not isinstance(plant, Plant):
        raise ParameterTypeError("plant", "a symadapt.Plant", plant)
    if theta is None and b is None:
        return plant
    theta = plant.theta if theta is None else theta
    b = plant.b if b is None else b
    return Plant(theta=theta, b=b, basis=plant.basis)


def _state_map(plant: Plant):
    x = cs.SX.sym("x", plant.N)
    u = cs.SX.sym("u")
    y = plant.output_expression(x, u, 0, 0)  # y_{t+1} = f(x_t) + b u_t   (3), v = Delta = 0
    return x, u, Basis.shift(x, y)


def equilibrium_input(plant: Plant, y_op: float) -> float:
    """u_op with y_op = f(y_op 1) + b u_op: the input holding the output at y_op.

    Parameters
    ----------
    plant : Plant
        The plant (or model); its true f is used.
    y_op : float
        The output to hold (not checked).

    Returns
    -------
    float
        (y_op - f(y_op 1)) / b.

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.baselines.linearized import equilibrium_input
    >>> equilibrium_input(sa.paper_example().plant, 1.0)     # (1 + 0.5 * 1/2) / 4
    0.3125
    """
    x, u, xn = _state_map(plant)
    f0 = float(cs.Function("f", [x, u], [xn[0]], ["x", "u"], ["y"])(x=np.full(plant.N, y_op), u=0.0)["y"])
    return (y_op - f0) / plant.b


def linearize(plant: Plant, *, y_op: float, u_op: float | None = None, theta=None, b=None) -> Linearization:
    r"""Exact linearization (CasADi Jacobians) of the plant, or of the model with the given
    ``theta``/``b``, at x_op = y_op 1 and u_op (default: the equilibrium input).

    Parameters
    ----------
    plant : Plant
        The plant.
    y_op : float
        The operating output.
    u_op : float, optional
        The operating input (default :func:`equilibrium_input` of the model).
    theta, b : array_like and float, optional
        Replace the plant's :math:`\theta` and :math:`b`: the model is then :math:`\theta^T \phi + b u` on the
        plant's basis (a ``true_f`` of the plant is dropped). Default: the plant itself.

    Returns
    -------
    Linearization
        ``sys`` = ``control.ss(A, B, C, 0, dt=1)`` and the operating point.

    Raises
    ------
    ParameterTypeError
        ``plant`` is not a Plant, or ``y_op`` / ``u_op`` not real.
    NonFiniteError
        ``y_op`` or ``u_op`` is not finite.
    ShapeError, ValidationError
        A ``theta`` / ``b`` that the Plant refuses (wrong length, b = 0).

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.baselines import linearize
    >>> lin = linearize(sa.paper_example().plant, y_op=1.0)    # A = theta phi'(1) = -0.5
    >>> lin.A.tolist(), lin.B.tolist(), lin.u_op
    ([[-0.5]], [[4.0]], 0.3125)
    """
    import control

    model = _model(plant, theta, b)
    y_op = v.real_scalar("y_op", y_op)
    if u_op is None:
        u_op = equilibrium_input(model, y_op)
    u_op = v.real_scalar("u_op", u_op)
    x, u, xn = _state_map(model)
    jac = cs.Function("lin", [x, u], [cs.jacobian(xn, x), cs.jacobian(xn, u)], ["x", "u"], ["A", "B"])
    x_op = np.full(model.N, y_op)
    lin = jac(x=x_op, u=u_op)
    A, B = (np.array(lin[k], dtype=float) for k in ("A", "B"))
    C = np.zeros((1, model.N))
    C[0, 0] = 1.0
    return Linearization(sys=control.ss(A, B, C, np.zeros((1, 1)), dt=1), x_op=x_op, u_op=u_op, y_op=y_op)


class Design(enum.Enum):
    """Fixed-gain designs on the linearized nominal model."""

    POLE_PLACEMENT = "pole-placement"
    """u = u_ff - K (x - x*), K = control.place(A, B, poles); no integral action."""
    LQR_INTEGRAL = "lqr-integral"
    """[K, K_z] = control.dlqr(A_aug, B_aug, Q, R) with an integrator of y - y*."""
    DEADBEAT = "deadbeat"
    """K = control.acker(A, B, 0): all closed-loop poles at the origin."""


@dataclass(frozen=True, eq=False)
class FixedGainController(EstimatorLaw):
    r"""A fixed linear controller around a nominal model (no adaptation), as an EstimatorLaw.

    ``model`` is the nominal plant the design used (its f and b give the feedforward
    :math:`u_\mathrm{ff}(y^*)`); ``K`` (length N) the state gain, ``K_z`` the integral gain (0 = none). The
    state is :math:`[\theta_\mathrm{nom}, b_\mathrm{nom}, D, \varepsilon, z]`: :math:`\theta` and :math:`b` hold the
    design model (an initial
    estimate of length d + 3 is extended with them and :math:`z_0 = 0`; they stay constant), :math:`D` and
    :math:`\varepsilon`
    are carried, :math:`z_t = z_{t-1} + y_t - y^*_t` is the integrator. Usually built by
    :func:`design_controller`; ``label`` is the design's value.

    Parameters
    ----------
    model : Plant
        The nominal design model.
    K : sequence of float
        The state gain (length N).
    K_z : float
        The integral gain.
    design : Design
        The design that produced the gains (sets ``label``).

    Raises
    ------
    ParameterTypeError
        ``model`` is not a Plant, ``K`` / ``K_z`` not real, ``design`` not a Design.
    ShapeError, NonFiniteError
        ``K`` not of length N, or not finite (likewise ``K_z``).
    """

    model: Plant
    K: tuple
    K_z: float = 0.0
    design: Design = Design.POLE_PLACEMENT
    label: str = field(default="fixed-gain", init=False)
    requires: tuple = field(default=("nominal model",), init=False)

    def __post_init__(self):
        if not isinstance(self.model, Plant):
            raise ParameterTypeError("model", "a symadapt.Plant (the nominal design model)", self.model)
        K = v.finite_array("K", np.atleast_1d(np.asarray(self.K, dtype=float)), shape=(self.model.N,))
        object.__setattr__(self, "K", tuple(float(k) for k in K))
        object.__setattr__(self, "K_z", v.real_scalar("K_z", self.K_z))
        object.__setattr__(self, "design", v.enum_member("design", self.design, Design))
        object.__setattr__(self, "label", self.design.value)

    @property
    def d(self) -> int:
        """Number of basis functions (the model's d)."""
        return self.model.d

    @property
    def n_extra(self) -> int:
        """One extra state entry: the integrator z."""
        return 1

    def extend_initial(self, initial):
        r"""The initial state with :math:`\theta`, :math:`b` set to the design model and :math:`z_0 = 0`.

        A full state (length d + 4) keeps its z but also has :math:`\theta`, :math:`b` replaced by the
        model's. (:meth:`check_initial` calls this only for estimates of length d + 3.)

        Parameters
        ----------
        initial : array_like
            A (d + 3,) estimate, a (B, d + 3) array, or full state(s).

        Returns
        -------
        numpy.ndarray
            The full state(s), length d + 4.

        Raises
        ------
        ParameterTypeError, ShapeError, NonFiniteError
            As :meth:`EstimatorLaw.extend_initial`.
        """
        arr = super().extend_initial(initial)
        arr = np.array(arr, dtype=float)
        arr[..., : self.d + 1] = self.model.parameters
        return arr

    def expressions(self, estimate, chi, g, y):
        r"""No adaptation: the estimate is carried; ebar is the design model's prediction error.
        (The integrator needs :math:`y^*_t`: :meth:`controller_expressions`.)

        Diagnostics: :math:`\gamma_t = f_0 = D_0` = active = 0, norm2 = 1, :math:`\bar e_t` (16) with the state's
        :math:`\theta`, :math:`b`.
        """
        d = self.d
        ebar = terms.identification_error(terms.parameters(estimate, d), chi, y)
        z = cs.SX(0)
        return dict(estimate_next=estimate, gamma=z, ebar=ebar, f0=z, D0=z, active=z, norm2=cs.SX(1))

    def controller_expressions(self, estimate, chi, g, y, ystar_next):
        r"""The integrator :math:`z_t = z_{t-1} + y_t - y^*_{t+1}`; :math:`\theta`, :math:`b` report the design model
        (constant); :math:`D`, :math:`\varepsilon` carried. Diagnostics as :meth:`expressions`.

        The integrator sums the distance of the output from the command at hand, the target
        :math:`y^*_{t+1}` the control :math:`u_t` steers to (as a sampled PI controller forms :math:`r_t - y_t`); for
        a constant set-point this is the tracking error (8) of the design's augmented
        system :math:`z_{t+1} = z_t + y_{t+1} - y^*`."""
        ne = self.n_estimate
        out = self.expressions(estimate, chi, g, y)
        z = estimate[ne - 1] + (y - ystar_next)  # z_t = z_{t-1} + y_t - y*_{t+1}
        est_next = cs.vertcat(cs.DM(self.model.parameters), estimate[self.d + 1: ne - 1], z)
        return dict(out, estimate_next=est_next)

    def control(self, estimate, phi_x, x, ystar_next):
        r""":math:`u = u_\mathrm{ff}(y^*) - K (x - y^* \mathbf{1}) - K_z z` with :math:`y^* = y^*_{t+1}`,
        :math:`u_\mathrm{ff}(y^*) = (y^* - f_\mathrm{nom}(y^* \mathbf{1})) / b_\mathrm{nom}` (never singular).

        Replaces (11): reads :math:`x_t` and the integrator :math:`z_t` of the state (not its :math:`\theta`,
        :math:`b`);
        ``singular`` is always 0.
        """
        N = self.model.N
        ystar = ystar_next
        xs = cs.DM.ones(N) * ystar if N > 1 else ystar
        u_ff = (ystar - self.model.f_expression(xs)) / self.model.b
        z = estimate[self.n_estimate - 1]
        return u_ff - cs.dot(cs.DM(self.K), x - xs) - self.K_z * z, cs.SX(0)


def design_controller(
    design: Design, plant: Plant, *, y_op: float, theta=None, b=None, poles=None, Q=None, R: float = 1.0
) -> FixedGainController:
    r"""Design a fixed-gain controller on the linearization at y_op of the nominal model
    (``plant`` with ``theta``/``b`` replaced when given: e.g. the initial estimates).

    ``poles`` (pole placement; default 0.5, 0.45, ...), ``Q`` (LQR state weight on [x, z],
    default identity) and ``R`` (LQR input weight).

    Parameters
    ----------
    design : Design
        POLE_PLACEMENT (``control.place``), DEADBEAT (``control.acker``, all poles at 0)
        or LQR_INTEGRAL (``control.dlqr`` on the system augmented with
        :math:`z_{t+1} = z_t + y_{t+1} - y^*`).
    plant : Plant
        The plant.
    y_op : float
        The operating output of the linearization.
    theta, b : array_like and float, optional
        Replace the plant's :math:`\theta` and :math:`b`: the model is then :math:`\theta^T \phi + b u` on the
        plant's basis (a ``true_f`` of the plant is dropped). Default: the plant itself.
    poles : array_like, optional
        POLE_PLACEMENT only: N poles inside the unit circle.
    Q : array_like, optional
        LQR_INTEGRAL only: the (N + 1, N + 1) state weight.
    R : float
        LQR_INTEGRAL only: the input weight, > 0.

    Returns
    -------
    FixedGainController
        The controller on the nominal model (K_z = 0 except for LQR_INTEGRAL).

    Raises
    ------
    ParameterTypeError
        ``design`` is not a Design, ``plant`` not a Plant, ``y_op`` / ``R`` not real.
    ShapeError, NonFiniteError
        ``poles`` or ``Q`` of the wrong shape or not finite.
    ValidationError
        A pole on or outside the unit circle, ``R <= 0``, or a ``theta`` / ``b`` the Plant
        refuses.

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.baselines import Design, design_controller
    >>> ex = sa.paper_example()
    >>> ctrl = design_controller(Design.POLE_PLACEMENT, ex.plant, y_op=1.0)   # -0.5 - 4 K = 0.5
    >>> ctrl.K, ctrl.label
    ((-0.25,), 'pole-placement')
    >>> sa.simulate(ex.plant, ctrl, ex.scenario, ex.initial).status
    'completed 100 steps'
    """
    import control

    design = v.enum_member("design", design, Design)
    model = _model(plant, theta, b)
    lin = linearize(model, y_op=y_op)
    A, B = lin.A, lin.B
    N = model.N
    if design is Design.POLE_PLACEMENT:
        if poles is None:
            poles = [0.5 - 0.05 * i for i in range(N)]
        poles = v.finite_array("poles", np.atleast_1d(poles), shape=(N,))
        if np.any(np.abs(poles) >= 1):
            raise ValidationError("poles", "closed-loop poles inside the unit circle", poles.tolist())
        K = np.asarray(control.place(A, B, poles)).ravel()
        return FixedGainController(model=model, K=tuple(K), design=design)
    if design is Design.DEADBEAT:
        K = np.asarray(control.acker(A, B, np.zeros(N))).ravel()
        return FixedGainController(model=model, K=tuple(K), design=design)
    C = np.asarray(lin.sys.C)
    A_aug = np.block([[A, np.zeros((N, 1))], [C @ A, np.ones((1, 1))]])  # z_{t+1} = z_t + C x_{t+1}
    B_aug = np.vstack([B, C @ B])
    Q = np.eye(N + 1) if Q is None else v.finite_array("Q", Q, shape=(N + 1, N + 1))
    R = v.real_scalar("R", R)
    if R <= 0:
        raise ValidationError("R", "a positive input weight R > 0", R)
    K_aug, _, _ = control.dlqr(A_aug, B_aug, Q, np.array([[R]]))
    K_aug = np.asarray(K_aug).ravel()
    return FixedGainController(model=model, K=tuple(K_aug[:N]), K_z=float(K_aug[N]), design=design)


def frozen_pole(plant: Plant, estimate, *, ystar: float) -> np.ndarray:
    r"""Closed-loop poles (eigenvalues) at :math:`x = y^* \mathbf{1}` of plant + (11) with the estimate frozen.

    ``estimate`` is :math:`[\hat\theta, \hat b]` (d + 1) or :math:`[\hat\theta, \hat b, D, \varepsilon]` (d + 3).

    Parameters
    ----------
    plant : Plant
        The plant (its true f).
    estimate : array_like
        The frozen estimate (:math:`D` and :math:`\varepsilon`, when given, are not used).
    ystar : float
        The set-point.

    Returns
    -------
    numpy.ndarray
        The N eigenvalues of the Jacobian of :math:`x_{t-1} \mapsto x_t` (complex when they are).

    Raises
    ------
    ParameterTypeError, NonFiniteError
        ``estimate`` or ``ystar`` not finite real.
    ShapeError
        ``estimate`` not 1-D of length d + 1 or d + 3.
    ValidationError
        b_hat = 0 ((11) is singular there).

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.baselines import frozen_pole
    >>> plant = sa.paper_example().plant
    >>> frozen_pole(plant, [-0.5, 4.0], ystar=1.0).tolist(), frozen_pole(plant, [1.5, 0.5], ystar=1.0).tolist()
    ([0.0], [-12.5])
    """
    fn = _frozen_jacobian(plant)
    est = v.finite_array("estimate", estimate)
    if est.ndim != 1 or est.shape[0] not in (plant.d + 1, plant.d + 3):
        raise ShapeError(
            "estimate", f"[theta_hat, b_hat] of length {plant.d + 1} (or d + 3)", f"shape {est.shape}"
        )
    if est[plant.d] == 0:
        raise ValidationError("estimate", "b_hat != 0 ((11) is singular at b_hat = 0)", est[plant.d])
    J = np.array(fn(est[: plant.d + 1], np.full(plant.N, v.real_scalar("ystar", ystar)), ystar))
    return np.linalg.eigvals(J.reshape(plant.N, plant.N))


def _frozen_jacobian(plant: Plant) -> cs.Function:
    cache = _FROZEN.get(id(plant))
    if cache is not None and cache[0] is plant:
        return cache[1]
    N, d = plant.N, plant.d
    p = cs.SX.sym("p", d + 1)
    x = cs.SX.sym("x", N)
    ystar = cs.SX.sym("ystar")
    u, _ = terms.certainty_equivalence(p[:d], p[d], plant.basis.at(x), ystar)  # (11), frozen estimate
    xn = Basis.shift(x, plant.output_expression(x, u, 0, 0))
    fn = cs.Function("frozen_jacobian", [p, x, ystar], [cs.jacobian(xn, x)], ["p", "x", "ystar"], ["J"])
    _FROZEN[id(plant)] = (plant, fn)
    return fn


_FROZEN: dict = {}


def frozen_pole_grid(plant: Plant, theta_hat, b_hat, *, ystar: float) -> np.ndarray:
    r"""Spectral radius of the frozen-estimate loop on the grid theta_hat x b_hat (d = 1):
    array of shape (len(b_hat), len(theta_hat)); NaN where b_hat = 0.

    Parameters
    ----------
    plant : Plant
        A plant with d = 1.
    theta_hat, b_hat : array_like
        1-D grids of the frozen estimates.
    ystar : float
        The set-point (not checked).

    Returns
    -------
    numpy.ndarray
        :math:`\max |\lambda|` over the eigenvalues of :func:`frozen_pole`'s Jacobian at each grid point, rows by
        b_hat.

    Raises
    ------
    ShapeError
        ``plant.d != 1``, or a grid that is not 1-D.
    ParameterTypeError, NonFiniteError
        A grid that is not finite real.
    """
    if plant.d != 1:
        raise ShapeError("plant", "a plant with d = 1 (a 2-D grid of theta_hat, b_hat)", f"d = {plant.d}")
    th = v.finite_array("theta_hat", theta_hat, shape=(None,))
    bh = v.finite_array("b_hat", b_hat, shape=(None,))
    fn = _frozen_jacobian(plant)
    TH, BH = np.meshgrid(th, bh)
    ok = BH != 0
    P = np.vstack([TH.ravel(), np.where(ok, BH, 1.0).ravel()])
    n = P.shape[1]
    J = np.array(fn.map(n)(P, np.full((plant.N, n), ystar), np.full((1, n), ystar)))
    N = plant.N
    J = J.reshape(N, n, N) if N > 1 else J.reshape(1, n, 1)
    rho = np.array([np.max(np.abs(np.linalg.eigvals(J[:, i, :].T))) for i in range(n)]).reshape(TH.shape)
    return np.where(ok, rho, np.nan)


def plot_frozen_poles(plant: Plant, theta_hat, b_hat, *, ystar: float, path, trajectory=None):
    r"""Contour plot of the frozen-loop spectral radius over :math:`(\hat\theta, \hat b)`, with the
    stability boundary :math:`|\lambda| = 1` and optionally an estimate trajectory; writes ``path``.

    The colour is :math:`\log_{10}` of the radius clipped to :math:`[10^{-3}, 10^3]`; the true :math:`(\theta, b)` is
    marked with a red star.

    Parameters
    ----------
    plant, theta_hat, b_hat, ystar
        As :func:`frozen_pole_grid`.
    path : str or os.PathLike
        The image file to write (110 dpi).
    trajectory : array_like, optional
        (n, >= 2) rows :math:`[\theta_t, b_t, \dots]` (e.g. ``result.estimate``) drawn as a line.

    Returns
    -------
    str or os.PathLike
        ``path`` as given.

    Raises
    ------
    ShapeError, ParameterTypeError, NonFiniteError
        As :func:`frozen_pole_grid`.
    """
    from ..plotting import new_figure

    rho = frozen_pole_grid(plant, theta_hat, b_hat, ystar=ystar)
    fig, ax = new_figure(figsize=(6, 4.5))
    cf = ax.contourf(theta_hat, b_hat, np.log10(np.clip(rho, 1e-3, 1e3)), levels=30, cmap="viridis")
    ax.contour(theta_hat, b_hat, rho, levels=[1.0], colors="w", linewidths=1.5)
    fig.colorbar(cf, ax=ax, label="log10 |closed-loop pole| (frozen estimates)")
    ax.plot([plant.theta[0]], [plant.b], "r*", ms=12, label="true (theta, b)")
    if trajectory is not None:
        tr = np.asarray(trajectory)
        ax.plot(tr[:, 0], tr[:, 1], "w.-", ms=2, lw=0.7, label="estimate trajectory")
    ax.set_xlabel("theta_hat")
    ax.set_ylabel("b_hat")
    ax.set_title(f"frozen-parameter loop at y* = {ystar:g} (white: |pole| = 1)")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
