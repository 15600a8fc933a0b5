r"""Per-run metrics of a batch, computed while it runs: :class:`BatchMetrics`.

``simulate_batch(..., record="metrics")`` streams these in the compiled loop and keeps
nothing of size :math:`T`. :func:`metrics_from_trajectories` defines each one in numpy on full
trajectories: the C loop meets it bit for bit (tests/test_batch_metrics.py) and the CasADi
fallback computes it. A run records the steps :math:`t = 0, \dots, n-1`, :math:`n = T + 1` for a
completed run and :math:`n` = ``diverged_at`` for a stopped one; every metric is over the
recorded steps (NaN where its window is empty):

* ``max_abs_e``, ``max_abs_u``, ``max_abs_y``: :math:`\max |e_t|`, :math:`|u_t|`, :math:`|y_t|`,
  :math:`e_t = y^*_t - y_t` (8)
* ``tail_max_abs_e``: :math:`\max |e_t|` over the tail :math:`t = k_0, \dots, n-1`,
  :math:`k_0 = T + 1 - \max(1, \lceil \text{tail} \cdot T \rceil)`
* ``min_abs_b``: :math:`\min |b_t|`;  ``final_estimate``: the estimate at :math:`t = n - 1`
* ``n_active``: how many steps moved the estimate (``active`` :math:`\ne 0`)
* ``rms_e``: :math:`\sqrt{\operatorname{mean}_{t=1..T} e_t^2}` (numpy's ``np.mean``, pairwise summation);
  NaN unless the run completed
* ``max_param_error``: :math:`\max_t \|[\theta_t, b_t] - [\theta, b]\|` (the plant's true values)
* ``max_norm``: :math:`\max_t \|[\theta_t, b_t, D_t, \varepsilon_t]\|` (parameter drift)
* ``tail_ratio``: max over the tail of :math:`|e_t| / (\varepsilon_f + D_f g_t)` with the final
  :math:`\varepsilon`, :math:`D` (the bound (31) with the law's learned bounds); NaN when some denominator
  is :math:`\le 0`
* with the true bounds: ``tail_ratio_true`` (the same with the true :math:`\varepsilon + D g_t`, the
  minimum (10)), ``V_increases`` :math:`= \#\{t \ge 1 : V_t > V_{t-1} (1 + V_{rtol}) + V_{atol}\}` and
  ``max_V_increase`` :math:`= \max_{t \ge 1} V_t - V_{t-1}`, :math:`V` (26) as
  :attr:`symadapt.BatchResult.V` computes it
* ``samples``: :math:`y`, :math:`u` and the estimate at the requested times (NaN after a stop)

Norms are the square roots of ``np.sum(x**2, axis=-1)``; the maxima are taken of the
squares (the square root is monotone and correctly rounded, so it commutes with max).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from .plant import Plant
from .results import Backend


def _vmax(x, mask):
    r = np.max(np.where(mask, x, -np.inf), axis=1)
    return np.where(mask.any(axis=1), r, np.nan)


def _vmin(x, mask):
    r = np.min(np.where(mask, x, np.inf), axis=1)
    return np.where(mask.any(axis=1), r, np.nan)


def metrics_from_trajectories(*, estimate, y, u, active, diverged, ystar, g, d, k0, true_param,
                              true_vectors=None, V_rtol=0.0, V_atol=0.0, sample_times=()) -> dict:
    r"""The metrics of full trajectories (the arrays of a :class:`~symadapt.BatchResult`).

    Parameters
    ----------
    estimate : numpy.ndarray
        :math:`(B, T + 1, NE)`, NaN from each run's stop on.
    y, u, active : numpy.ndarray
        :math:`(B, T + 1)`.
    diverged : numpy.ndarray
        :math:`(B,)` the stop step of each run, -1 for none.
    ystar, g : numpy.ndarray
        :math:`(B, T + 1)` set-point and :math:`g_t` of each run (broadcast views are fine).
    d : int
        Number of basis functions.
    k0 : int
        The first step of the tail.
    true_param : numpy.ndarray
        :math:`(d + 1,)` the true :math:`[\theta, b]`.
    true_vectors : numpy.ndarray, optional
        :math:`(B, d + 3)` true :math:`[\theta, b, D, \varepsilon]` per run, when the bounds are known.
    V_rtol, V_atol : float
        The tolerance of ``V_increases``.
    sample_times : sequence of int
        The sample times.

    Returns
    -------
    dict
        The arrays named in the module docstring, ``diverged`` and, with sample times,
        ``sample_y``, ``sample_u``, ``sample_estimate``.
    """
    B, n1 = y.shape
    t = np.arange(n1)
    n = np.where(diverged < 0, n1, diverged)
    valid = t[None, :] < n[:, None]
    tail = valid & (t[None, :] >= k0)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        e = ystar - y
        ae = np.abs(e)
        out = dict(max_abs_e=_vmax(ae, valid), tail_max_abs_e=_vmax(ae, tail),
                   min_abs_b=_vmin(np.abs(estimate[:, :, d]), valid), max_abs_u=_vmax(np.abs(u), valid),
                   max_abs_y=_vmax(np.abs(y), valid))
        last = np.maximum(n - 1, 0)
        final = estimate[np.arange(B), last].copy()
        final[n == 0] = np.nan
        out["final_estimate"] = final
        out["n_active"] = np.sum(valid & (active != 0), axis=1).astype(np.int64)
        out["rms_e"] = np.where(n == n1, np.sqrt(np.mean(e[:, 1:] ** 2, axis=1)), np.nan)
        pe2 = np.sum((estimate[:, :, : d + 1] - true_param) ** 2, axis=2)
        out["max_param_error"] = np.sqrt(_vmax(pe2, valid))
        nn2 = np.sum(estimate[:, :, : d + 3] ** 2, axis=2)
        out["max_norm"] = np.sqrt(_vmax(nn2, valid))
        den = final[:, d + 2, None] + final[:, d + 1, None] * g
        q = ae / np.where(den > 0, den, 1.0)
        ok = np.all(~tail | (den > 0), axis=1)
        out["tail_ratio"] = np.where(ok, _vmax(q, tail), np.nan)
        if true_vectors is not None:
            tv = true_vectors
            den_t = tv[:, d + 2, None] + tv[:, d + 1, None] * g
            q_t = ae / np.where(den_t > 0, den_t, 1.0)
            ok_t = np.all(~tail | (den_t > 0), axis=1)
            out["tail_ratio_true"] = np.where(ok_t, _vmax(q_t, tail), np.nan)
            V = np.sum((tv[:, None, :] - estimate[:, :, : d + 3]) ** 2, axis=2)
            step = valid[:, 1:]
            out["V_increases"] = np.sum(step & (V[:, 1:] > V[:, :-1] * (1 + V_rtol) + V_atol), axis=1).astype(np.int64)
            out["max_V_increase"] = _vmax(V[:, 1:] - V[:, :-1], step)
        else:
            out["tail_ratio_true"] = out["V_increases"] = out["max_V_increase"] = None
    out["diverged"] = np.asarray(diverged, dtype=np.int64).copy()
    times = np.asarray(sample_times, dtype=np.int64)
    if times.size:
        out["sample_y"] = y[:, times].copy()
        out["sample_u"] = u[:, times].copy()
        out["sample_estimate"] = estimate[:, times].copy()
    return out


@dataclass(frozen=True, eq=False)
class BatchMetrics:
    r"""Per-run metrics of :math:`B` runs, returned by ``simulate_batch(..., record="metrics")``.

    Every array has the run index first; the definitions are in the module docstring
    (:mod:`symadapt.metrics`). Frozen.

    Attributes
    ----------
    diverged_at : numpy.ndarray
        :math:`(B,)` int64, the stop step of each run, -1 for a completed run.
    max_abs_e, tail_max_abs_e, min_abs_b, max_abs_u, max_abs_y : numpy.ndarray
        :math:`(B,)` extremes over the recorded steps (the tail: :math:`t \ge` ``tail_start``).
    final_estimate : numpy.ndarray
        :math:`(B, n_{estimate})` the estimate at the last recorded step.
    n_active : numpy.ndarray
        :math:`(B,)` int64, the steps that moved the estimate.
    rms_e : numpy.ndarray
        :math:`(B,)` :math:`\sqrt{\operatorname{mean}_{t=1..T} e_t^2}`; NaN for a run that stopped.
    max_param_error, max_norm : numpy.ndarray
        :math:`(B,)` :math:`\max_t \|[\theta_t, b_t] - [\theta, b]\|` and
        :math:`\max_t \|[\theta_t, b_t, D_t, \varepsilon_t]\|`.
    tail_ratio : numpy.ndarray
        :math:`(B,)` max over the tail of :math:`|e_t| / (\varepsilon_f + D_f g_t)`, the bound (31) with the
        final estimates (NaN when a denominator is :math:`\le 0`).
    tail_ratio_true, max_V_increase : numpy.ndarray or None
        :math:`(B,)` the tail ratio with the true bounds and :math:`\max_t (V_t - V_{t-1})`; None unless every
        scenario has its bounds.
    V_increases : numpy.ndarray or None
        :math:`(B,)` int64, :math:`\#\{t : V_t > V_{t-1} (1 + V_{rtol}) + V_{atol}\}` (26); None without bounds.
    tail : float
        The tail fraction.
    tail_start : int
        :math:`k_0 = T + 1 - \max(1, \lceil \text{tail} \cdot T \rceil)`: the tail is :math:`t = k_0, \dots, T`.
    T : int
        The horizon.
    sample_times : numpy.ndarray
        :math:`(P,)` the times of ``samples`` (empty when none were asked).
    samples : dict
        ``y``, ``u`` :math:`(B, P)` and ``estimate`` :math:`(B, P, n_{estimate})` at ``sample_times`` (NaN
        after a stop); empty without sample times.
    backend : Backend
        COMPILED or CASADI.
    plant : Plant
        The plant.
    scenario_index : numpy.ndarray
        :math:`(B,)` the scenario of each run.

    Examples
    --------
    >>> import symadapt as sa
    >>> ex = sa.paper_example(steps=50)
    >>> m = sa.simulate_batch(ex.plant, ex.law, sa.paper_scenarios(range(3), steps=50), ex.initial,
    ...                       record="metrics", backend=sa.Backend.CASADI)
    >>> m.B, m.tail_start, m.V_increases.tolist(), m.final_estimate.shape
    (3, 41, [0, 0, 0], (3, 4))
    """

    diverged_at: np.ndarray
    max_abs_e: np.ndarray
    tail_max_abs_e: np.ndarray
    min_abs_b: np.ndarray
    max_abs_u: np.ndarray
    max_abs_y: np.ndarray
    final_estimate: np.ndarray
    n_active: np.ndarray
    rms_e: np.ndarray
    max_param_error: np.ndarray
    max_norm: np.ndarray
    tail_ratio: np.ndarray
    tail_ratio_true: np.ndarray | None
    V_increases: np.ndarray | None
    max_V_increase: np.ndarray | None
    tail: float
    tail_start: int
    T: int
    sample_times: np.ndarray
    samples: dict
    backend: Backend
    plant: Plant
    scenario_index: np.ndarray

    @property
    def B(self) -> int:
        """Number of runs."""
        return self.diverged_at.shape[0]

    @property
    def completed(self) -> np.ndarray:
        """:math:`(B,)` bool: the runs that did not stop."""
        return self.diverged_at < 0

    def as_dict(self) -> dict:
        """The per-run arrays by name (the metrics, ``diverged_at``; not the samples).

        Returns
        -------
        dict of str to numpy.ndarray
            The arrays that are not None.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.name in RUN_ARRAYS and getattr(self, f.name) is not None}

    def to_npz(self, path) -> Path:
        """Save :meth:`as_dict`, the samples (``sample_y``, ...) and ``sample_times`` to one .npz file.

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
        data = self.as_dict()
        data.update({f"sample_{k}": v for k, v in self.samples.items()}, sample_times=self.sample_times)
        np.savez(path, **data)
        return path


#: the per-run arrays of a :class:`BatchMetrics`
RUN_ARRAYS = ("diverged_at", "max_abs_e", "tail_max_abs_e", "min_abs_b", "max_abs_u", "max_abs_y", "final_estimate",
              "n_active", "rms_e", "max_param_error", "max_norm", "tail_ratio", "tail_ratio_true", "V_increases",
              "max_V_increase")


def batch_metrics(arrays: dict, *, tail: float, tail_start: int, T: int, sample_times, backend: Backend,
                  plant: Plant, scenario_index: np.ndarray) -> BatchMetrics:
    """A :class:`BatchMetrics` from the arrays of :func:`metrics_from_trajectories` (or the C loop).

    Parameters
    ----------
    arrays : dict
        The metric arrays, ``diverged`` and the ``sample_*`` arrays when there are samples.
    tail, tail_start, T, sample_times, backend, plant, scenario_index
        As the attributes of :class:`BatchMetrics`.

    Returns
    -------
    BatchMetrics
        The result (the arrays are not copied).
    """
    times = np.asarray(sample_times, dtype=np.int64)
    samples = ({"y": arrays["sample_y"], "u": arrays["sample_u"], "estimate": arrays["sample_estimate"]}
               if times.size else {})
    names = [n for n in RUN_ARRAYS if n != "diverged_at"]
    return BatchMetrics(diverged_at=arrays["diverged"], **{n: arrays[n] for n in names}, tail=tail,
                        tail_start=tail_start, T=T, sample_times=times, samples=samples, backend=backend,
                        plant=plant, scenario_index=scenario_index)
