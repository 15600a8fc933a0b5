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
from .signals import Scenario, ScenarioBatch, next_targets

#: per-step arrays of a trajectory besides the estimate, in the order of the results
TRAJECTORY = ("y", "u", "gamma", "ebar", "f0", "D0", "active")
#: names ``simulate_batch(record=...)`` accepts in a subset: the trajectory arrays, the
#: whole estimate, or its parts theta (d columns), b, D, eps
RECORDABLE = (*TRAJECTORY, "estimate", "theta", "b", "D", "eps")


class Backend(enum.Enum):
    """How :func:`symadapt.simulate_batch` evaluates the closed loop (the results are the same)."""

    AUTO = "auto"
    """Compiled C when a compiler works, else CasADi (with a warning)."""
    COMPILED = "compiled"
    """Compiled C; raises CompilerUnavailable when there is no compiler."""
    CASADI = "casadi"
    """CasADi's own evaluation of mapaccum/map (no compiler needed)."""


class _EstimateViews:
    r"""Named views of the estimate's last axis, ordered :math:`[\theta, b, D, \varepsilon]` (19)."""

    estimate: np.ndarray
    d: int

    @property
    def theta(self) -> np.ndarray:
        r""":math:`\theta_t` (last axis of length d)."""
        return self.estimate[..., : self.d]

    @property
    def b(self) -> np.ndarray:
        """:math:`b_t`."""
        return self.estimate[..., self.d]

    @property
    def D(self) -> np.ndarray:
        r""":math:`D_t`, the estimate of the bound on :math:`\Delta / g` (7)."""
        return self.estimate[..., self.d + 1]

    @property
    def eps(self) -> np.ndarray:
        r""":math:`\varepsilon_t`, the estimate of the bound on :math:`v` (6)."""
        return self.estimate[..., self.d + 2]


def estimate_labels(d: int, n_estimate: int | None = None) -> list[str]:
    """The names of the estimate's entries, the one convention of CSV columns, python-control
    signals and figures: ``theta`` (d = 1) or ``theta_1``.. ``theta_d``, then ``b, D, eps``, then
    ``extra_1``.. for a law's extra state.

    Parameters
    ----------
    d : int
        Number of basis functions.
    n_estimate : int, optional
        Length of the law's state (default d + 3: no extra state).

    Returns
    -------
    list of str

    Examples
    --------
    >>> from symadapt.results import estimate_labels
    >>> estimate_labels(1), estimate_labels(2, 6)
    (['theta', 'b', 'D', 'eps'], ['theta_1', 'theta_2', 'b', 'D', 'eps', 'extra_1'])
    """
    extra = 0 if n_estimate is None else n_estimate - d - 3
    theta = ["theta"] if d == 1 else [f"theta_{i + 1}" for i in range(d)]
    return theta + ["b", "D", "eps"] + [f"extra_{i + 1}" for i in range(extra)]


def time_response(t, outputs: dict, inputs: dict, *, title: str, success: bool = True, message: str | None = None):
    """A ``control.TimeResponseData`` of named 1-D signals (python-control's ``.plot()``,
    ``to_pandas()`` and analysis functions read it)."""
    import control

    return control.TimeResponseData(
        np.asarray(t, dtype=float), np.vstack(list(outputs.values())), inputs=np.vstack(list(inputs.values())),
        output_labels=list(outputs), input_labels=list(inputs), title=title, sysname=title, issiso=False,
        success=success, message=message)


@dataclass(frozen=True, eq=False)
class SimulationResult(_EstimateViews):
    r"""One closed-loop trajectory, t = 0..T (or up to the step before divergence).

    Returned by :func:`symadapt.simulate` and :meth:`BatchResult.run`; frozen. The views
    ``theta`` (n, d), ``b``, ``D`` and ``eps`` read the columns of ``estimate`` in the order
    :math:`[\theta, b, D, \varepsilon]` (19).

    Attributes
    ----------
    t, y, u, ystar, g : numpy.ndarray
        Time 0..n-1, output, control, set-point and the bound :math:`g_t`, each of length n = T + 1
        (shorter after a divergence). ``y[0]`` is :math:`y_0`, the first entry of ``x0``.
    e : numpy.ndarray
        :math:`e_t = y^*_t - y_t` (8).
    estimate : numpy.ndarray
        (n, n_estimate), ordered :math:`[\theta, b, D, \varepsilon]` (19) then any extra state of the law.
    gamma, ebar, f0, D0 : numpy.ndarray
        The law's diagnostics :math:`\gamma_t` (25), :math:`\bar e_t` (16), :math:`f_0` (15) and :math:`D_0(t)` (21).
    active : numpy.ndarray
        Bool: True where the estimate moved, False in the dead zone (and at t = 0).
    V : numpy.ndarray or None
        :math:`V_t = \|\mathrm{true} - \mathrm{estimate}_t\|^2` (26) on :math:`[\theta, b, D, \varepsilon]` when the
        true bounds are
        known (the law's extra state is not part of it).
    g : numpy.ndarray
        The known bound :math:`g_t` (7).
    d : int
        Number of basis functions.
    T : int
        The scenario's horizon (also when the run stopped early).
    diverged_at : int or None
        The first step whose state was not finite or whose control was singular (:math:`b_t = 0`);
        the arrays stop before it. None for a completed run.
    true_vector : numpy.ndarray or None
        The true :math:`[\theta, b, D, \varepsilon]` behind ``V``, or None.
    name : str
        The plant's name (:attr:`symadapt.Plant.name`), used in figure titles.
    stop_reason : str or None
        Why the run stopped, when known (see :attr:`status`).
    ystar_next : numpy.ndarray or None
        :math:`y^*_{t+1}`, the target the control :math:`u_t` steers to (:attr:`Scenario.ystar_next`), of
        length n: ``ctrl.step(r.y[t], r.ystar_next[t], r.g[t])`` replays the run.

    Notes
    -----
    At t = 0 there is no update (docs/conventions.md): :math:`\gamma_0` is the law's nominal gain
    (the gain policy's ``nominal``, 0 for a law that does not adapt), :math:`f_0 = 0` (inactive),
    :math:`D_0(0)` is the law's dead-zone size at the initial estimate (:math:`\varepsilon_0 + D_0 g_0` for the
    paper's law) and :math:`\bar e_0` is NaN (there is no :math:`\chi_{-1}`).

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(seed=0, steps=5)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> r.status, r.t.tolist(), float(r.gamma[0]), bool(r.active[0])
    ('completed 5 steps', [0, 1, 2, 3, 4, 5], 1.0, False)
    >>> list(r.columns())[:10]
    ['t', 'y', 'u', 'ystar', 'e', 'g', 'theta', 'b', 'D', 'eps']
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
    name: str = "plant"
    stop_reason: str | None = None
    ystar_next: np.ndarray | None = None

    @property
    def status(self) -> str:
        """One line: ``"completed T steps"``, or at which step the run stopped and why.

        :func:`symadapt.simulate` records the reason ("overflow: ..." when a value of the
        step was not finite, "singular control (b_t = 0)"); a run taken from a batch names
        both possibilities.
        """
        if self.diverged_at is None:
            return f"completed {self.T} steps"
        why = self.stop_reason or "the state became non-finite or the control singular (b_t = 0)"
        return f"diverged at step {self.diverged_at} of {self.T}: {why}; data kept for t = 0..{self.diverged_at - 1}"

    def columns(self) -> dict[str, np.ndarray]:
        r"""The trajectory as named 1-D columns (estimate split into :math:`\theta_i, b, D, \varepsilon`).

        Returns
        -------
        dict of str to numpy.ndarray
            In order ``t, y, u, ystar, e, g``, then ``theta`` (``theta_1``.. ``theta_d`` for
            d > 1), ``b, D, eps, gamma, ebar, f0, D0``, ``active`` (as 0/1 ints) and ``V``
            when known. A law's extra state entries are not included.
        """
        cols = {"t": self.t, "y": self.y, "u": self.u, "ystar": self.ystar, "e": self.e, "g": self.g}
        cols.update(zip(estimate_labels(self.d), self.estimate[:, : self.d + 3].T))
        cols.update(gamma=self.gamma, ebar=self.ebar,
                    f0=self.f0, D0=self.D0, active=self.active.astype(int))
        if self.V is not None:
            cols["V"] = self.V
        return cols

    def to_csv(self, path) -> Path:
        """Write :meth:`columns` as CSV: a header row, then one row per t.

        Floats are written by ``repr`` (exact round trip, ``nan`` for NaN), integers (t,
        active) as integers.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (overwritten).

        Returns
        -------
        pathlib.Path
            ``path``.
        """
        return write_columns(path, self.columns())

    def to_npz(self, path) -> Path:
        """Write every array attribute, and d, T and diverged_at, to one .npz file.

        ``V`` and ``true_vector`` are written only when they are not None;
        ``diverged_at`` is -1 for a completed run.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (``numpy.savez`` adds ``.npz`` when missing).

        Returns
        -------
        pathlib.Path
            ``path`` as given.
        """
        path = Path(path)
        data = {f.name: getattr(self, f.name) for f in fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}
        data["d"] = np.array(self.d)
        data["T"] = np.array(self.T)
        data["diverged_at"] = np.array(-1 if self.diverged_at is None else self.diverged_at)
        np.savez(path, **data)
        return path

    def V_increases(self, tol: float = 0.0) -> int | None:
        r"""Number of steps with :math:`V_t > V_{t-1} + \mathrm{tol}`: increases of the Lyapunov function (26).

        The lemma's (28) states :math:`V_t \le V_{t-1}` for the paper's law (corrected variant) when
        the bounds (6), (7) hold.

        Parameters
        ----------
        tol : float
            The tolerance an increase must exceed.

        Returns
        -------
        int or None
            The count, or None when V is unknown.
        """
        if self.V is None:
            return None
        return int(np.sum(np.diff(self.V) > tol))

    def plot(self, *, true=None, title: str | None = None):
        """The default figure: :func:`symadapt.plotting.overview_figure` (output and target,
        control, estimates with their true values, the dead zone).

        Returns
        -------
        matplotlib.figure.Figure
            Save it with ``fig.savefig(path)`` or :func:`symadapt.plotting.save`.
        """
        from .plotting import overview_figure

        return overview_figure(self, true=true, title=title)

    def to_response(self):
        r"""The run as a ``control.TimeResponseData`` with named signals (python-control's ``.plot()``,
        ``to_pandas()`` and analysis functions read it).

        The signals are those of :func:`symadapt.interop.to_nlsys` run on the same loop:
        outputs ``y``, ``u`` and the law's state (:func:`estimate_labels`: ``theta`` or
        ``theta_1``.., ``b``, ``D``, ``eps``, then ``extra_1``..), inputs ``ystar`` and ``g`` (the disturbances
        :math:`v_t` and
        :math:`\Delta_t` are not part of a result). A run that stopped has ``success`` False and its
        :attr:`status` as ``message``.

        Returns
        -------
        control.TimeResponseData
            Time t = 0..n-1, ``sysname`` and ``title`` the plant's name.

        Examples
        --------
        >>> import symadapt as sa
        >>> ex = sa.paper_example(steps=5)
        >>> resp = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial).to_response()
        >>> resp.output_labels, resp.input_labels
        (['y', 'u', 'theta', 'b', 'D', 'eps'], ['ystar', 'g'])
        """
        names = estimate_labels(self.d, self.estimate.shape[1])
        outputs = {"y": self.y, "u": self.u, **dict(zip(names, self.estimate.T))}
        return time_response(self.t, outputs, {"ystar": self.ystar, "g": self.g}, title=self.name,
                             success=self.diverged_at is None,
                             message=None if self.diverged_at is None else self.status)


def make_result(plant: Plant, scenario: Scenario, estimate: np.ndarray, traj: dict,
                diverged_at: int | None, stop_reason: str | None = None) -> SimulationResult:
    r"""A :class:`SimulationResult` from the arrays of one run (``traj`` keyed by :data:`TRAJECTORY`).

    Computes V (26) when the scenario's bounds are known and :math:`e_t = y^*_t - y_t` (8), and cuts
    ``ystar`` and ``g`` to the run's length.

    Parameters
    ----------
    plant : Plant
        The plant (its d and true :math:`[\theta, b]`).
    scenario : Scenario
        The run's signals and bounds.
    estimate : numpy.ndarray
        (n, n_estimate) estimates, n <= T + 1.
    traj : dict
        The n-long arrays ``y, u, gamma, ebar, f0, D0, active``.
    diverged_at : int or None
        The divergence step, or None.
    stop_reason : str, optional
        Why the run stopped.

    Returns
    -------
    SimulationResult
        The result (no input is checked).
    """
    n = estimate.shape[0]
    true = plant.true_extended(scenario.eps_bound, scenario.D_bound) if scenario.bounds_known else None
    # V (26) on [theta, b, D, eps]: a law's extra state entries (RLS covariance, ...) are not part of it
    V = None if true is None else np.sum((true - estimate[:, : true.shape[0]]) ** 2, axis=1)
    ystar = scenario.ystar[:n].copy()
    y = traj["y"]
    return SimulationResult(
        t=np.arange(n), y=y, u=traj["u"], ystar=ystar, e=ystar - y, estimate=estimate, gamma=traj["gamma"],
        ebar=traj["ebar"], f0=traj["f0"], D0=traj["D0"], active=traj["active"].astype(bool), V=V,
        g=scenario.g[:n].copy(), d=plant.d, T=scenario.T, diverged_at=diverged_at, true_vector=true,
        name=plant.name, stop_reason=stop_reason, ystar_next=scenario.ystar_next[:n].copy())


@dataclass(frozen=True, eq=False)
class BatchResult(_EstimateViews):
    r"""B closed-loop runs of T steps, returned by :func:`symadapt.simulate_batch`.

    Arrays have the run index first: ``y`` (B, T + 1), ``estimate`` (B, T + 1, n_estimate),
    ... Runs that diverged hold NaN from ``diverged_at[i]`` on (-1 = did not diverge).
    ``run(i)`` gives run i as a :class:`SimulationResult`. The views ``theta``, ``b``,
    ``D``, ``eps`` read the last axis of ``estimate`` (19). Frozen.

    A batch recorded with ``record=("y", "u", "b")`` (a subset of
    :data:`RECORDABLE`) holds only those signals: the others are None, ``recorded`` names
    what is there, and an estimate part recorded without the whole estimate is in
    ``parts`` (read through ``theta``, ``b``, ``D``, ``eps`` as usual).

    Attributes
    ----------
    y, u, ystar : numpy.ndarray
        (B, T + 1) output, control and set-point (``ystar`` may be a read-only broadcast
        view).
    estimate : numpy.ndarray
        (B, T + 1, n_estimate) estimates :math:`[\theta, b, D, \varepsilon, \dots]` (19) and any extra state.
    gamma, ebar, f0, D0, active : numpy.ndarray
        (B, T + 1) diagnostics as in :class:`SimulationResult` (``active`` as 0/1 floats,
        NaN after a divergence).
    diverged_at : numpy.ndarray
        (B,) int64, the divergence step of each run, -1 for none.
    backend : Backend
        The backend that ran (COMPILED or CASADI, never AUTO).
    plant : Plant
        The plant.
    scenarios : ScenarioBatch
        The S scenarios.
    scenario_index : numpy.ndarray
        (B,) the scenario of each run (``i % S``, or 0 when S = 1).
    recorded : tuple of str or None
        The signals recorded (a subset of :data:`RECORDABLE`), None for everything.
    parts : dict or None
        Estimate parts recorded without the whole estimate: ``theta`` (B, T + 1, d),
        ``b``, ``D``, ``eps`` (B, T + 1).

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(steps=5)
    >>> res = sa.simulate_batch(ex.plant, ex.law, sa.paper_scenarios(range(3), steps=5), ex.initial,
    ...                         backend=sa.Backend.CASADI)
    >>> res.B, res.T, res.estimate.shape, res.diverged_at.tolist(), res.V.shape
    (3, 5, (3, 6, 4), [-1, -1, -1], (3, 6))
    >>> sub = sa.simulate_batch(ex.plant, ex.law, sa.paper_scenarios(range(3), steps=5), ex.initial,
    ...                         record=("y", "b"), backend=sa.Backend.CASADI)
    >>> sub.recorded, sub.u is None, bool((sub.b == res.b).all())
    (('y', 'b'), True, True)
    """

    y: np.ndarray | None
    u: np.ndarray | None
    ystar: np.ndarray
    estimate: np.ndarray | None
    gamma: np.ndarray | None
    ebar: np.ndarray | None
    f0: np.ndarray | None
    D0: np.ndarray | None
    active: np.ndarray | None
    diverged_at: np.ndarray
    backend: Backend
    plant: Plant
    scenarios: ScenarioBatch
    scenario_index: np.ndarray
    recorded: tuple | None = None
    parts: dict | None = None

    def _part(self, name: str, view):
        if self.estimate is not None:
            return view()
        return None if self.parts is None else self.parts.get(name)

    @property
    def theta(self) -> np.ndarray | None:
        r""":math:`\theta_t` (last axis of length d); None when not recorded."""
        return self._part("theta", lambda: _EstimateViews.theta.fget(self))

    @property
    def b(self) -> np.ndarray | None:
        """:math:`b_t`; None when not recorded."""
        return self._part("b", lambda: _EstimateViews.b.fget(self))

    @property
    def D(self) -> np.ndarray | None:
        r""":math:`D_t`, the estimate of the bound on :math:`\Delta / g` (7); None when not recorded."""
        return self._part("D", lambda: _EstimateViews.D.fget(self))

    @property
    def eps(self) -> np.ndarray | None:
        r""":math:`\varepsilon_t`, the estimate of the bound on :math:`v` (6); None when not recorded."""
        return self._part("eps", lambda: _EstimateViews.eps.fget(self))

    @property
    def B(self) -> int:
        """Number of runs."""
        return self.diverged_at.shape[0]

    @property
    def d(self) -> int:
        """Number of basis functions."""
        return self.plant.d

    @cached_property
    def true_vectors(self) -> np.ndarray | None:
        r"""(B, d + 3) true :math:`[\theta, b, D, \varepsilon]` per run, or None unless every scenario has bounds."""
        sc = self.scenarios
        if not sc.bounds_known:
            return None
        per_scenario = np.stack([self.plant.true_extended(e, D) for e, D in zip(sc.eps_bound, sc.D_bound)])
        return per_scenario[self.scenario_index]

    @cached_property
    def V(self) -> np.ndarray | None:
        r"""(B, T + 1) :math:`V_t = \|\mathrm{true} - \mathrm{estimate}_t\|^2` (26) on :math:`[\theta, b, D,
        \varepsilon]`, computed on first use (or None)."""
        true = self.true_vectors
        if true is None or self.estimate is None:
            return None
        # on [theta, b, D, eps]: a law's extra state entries (RLS covariance, ...) are not part of V
        return np.sum((true[:, None, :] - self.estimate[:, :, : true.shape[1]]) ** 2, axis=2)

    @property
    def T(self) -> int:
        """The horizon T."""
        return self.scenarios.T

    @property
    def t(self) -> np.ndarray:
        """The times 0..T."""
        return np.arange(self.T + 1)

    @property
    def ystar_next(self) -> np.ndarray:
        """(B, T+1) :math:`y^*_{t+1}`, the target :math:`u_t` steers to (the last one held; docs/conventions.md)."""
        return next_targets(self.ystar)

    @property
    def e(self) -> np.ndarray | None:
        """(B, T+1) :math:`e_t = y^*_t - y_t` (8); None when y was not recorded."""
        return None if self.y is None else self.ystar - self.y

    def to_npz(self, path) -> Path:
        """Save every trajectory array (and V when known) to one .npz file.

        The keys are ``ystar, estimate, y, u, gamma, ebar, f0, D0, active, diverged_at,
        scenario_index``, and ``V`` when it is known (of a partial record: the recorded
        arrays, estimate parts by their names).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (``numpy.savez`` adds ``.npz`` when missing).

        Returns
        -------
        pathlib.Path
            ``path`` as given.
        """
        path = Path(path)
        data = {k: getattr(self, k) for k in ("ystar", "estimate", *TRAJECTORY, "diverged_at", "scenario_index")
                if getattr(self, k) is not None}
        data.update(self.parts or {})
        if self.V is not None:
            data["V"] = self.V
        np.savez(path, **data)
        return path

    def run(self, i: int) -> SimulationResult:
        r"""Run ``i`` as a :class:`SimulationResult` (cut before its divergence step).

        Parameters
        ----------
        i : int
            The run, :math:`0 \le i < B` (negative indices are refused).

        Returns
        -------
        SimulationResult
            Copies of the run's arrays, with its scenario's ``g``, V and ``diverged_at``.

        Raises
        ------
        ValidationError
            ``i`` is out of range, or the batch holds only some signals (``recorded``).
        """
        if self.recorded is not None:
            raise ValidationError("record", "a batch recorded with record='full' (run(i) needs every signal)",
                                  self.recorded)
        i = int(i)
        if not (0 <= i < self.B):
            raise ValidationError("i", f"a run index in [0, {self.B})", i)
        k = int(self.diverged_at[i])
        n = self.T + 1 if k < 0 else k
        sc = self.scenarios[int(self.scenario_index[i])]
        traj = {a: getattr(self, a)[i, :n].copy() for a in TRAJECTORY}
        return make_result(self.plant, sc, self.estimate[i, :n].copy(), traj, None if k < 0 else k)


def write_columns(path, cols: dict) -> Path:
    """Write named columns as CSV: a header row, then one row per entry.

    Floats are written by ``repr`` (exact round trip, ``nan`` for NaN), everything else as
    an integer.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (overwritten).
    cols : dict of str to array_like
        The columns, all of one length, in order.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(cols)
        for row in zip(*cols.values()):
            writer.writerow([repr(float(x)) if isinstance(x, (float, np.floating)) else int(x) for x in row])
    return path
