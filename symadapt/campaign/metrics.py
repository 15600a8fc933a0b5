r"""Per-run metrics of a campaign and per-cell aggregates with confidence intervals.

The runs of a task are simulated with ``record="metrics"``: the compiled loop streams the
per-run quantities of :class:`symadapt.metrics.BatchMetrics` and keeps nothing of size T
(:func:`run_metrics` turns them into the campaign's metrics). Per run:

* ``rms_e``             :math:`\sqrt{\operatorname{mean}_{t \ge 1} e_t^2}`, :math:`e_t = y^* - y_t` (8)
* ``tail_max_e``        :math:`\max |e_t|` over the tail (last ``tail`` fraction of the horizon:
                        :math:`t = k_0, \dots, T`, :math:`k_0 = T + 1 - \max(1, \lceil \mathrm{tail} \cdot T \rceil)`)
* ``tail_ratio``        max over the tail of :math:`|e_t| / (\varepsilon_T + D_T g_t)`: the bound (31) with the
                        law's own final :math:`\varepsilon`, :math:`D` (NaN when the law learns no bounds:
                        :math:`\varepsilon_T = D_T = 0`)
* ``tail_ratio_true``   max over the tail of :math:`|e_t| / (\varepsilon + D g_t)`: the minimum (10) with the true
                        bounds
* ``final_param_error`` :math:`\|[\theta_T, b_T] - [\theta, b]\|`;  ``max_param_error`` its max over t
* ``max_norm``          :math:`\max_t \|[\theta_t, b_t, D_t, \varepsilon_t]\|`  (parameter drift)
* ``min_abs_b``         :math:`\min_t |b_t|`  (distance to the singularity (12))
* ``max_abs_u``         :math:`\max_t |u_t|`  (a near-singular :math:`b_t` shows here as a control spike)
* ``V_increases``       :math:`\#\{t : V_t > V_{t-1} (1 + 10^{-9}) + 10^{-12}\}` for :math:`V` (26)
* ``diverged``          1 when the state became non-finite or :math:`|y|` or :math:`|u|` exceeded the threshold

The continuous metrics of a diverged run are NaN; aggregates are over completed runs, and the
failure rate counts diverged runs, with a Clopper-Pearson interval. The traces (for the
plots) are :math:`\|\mathrm{estimate}\|` and :math:`|e_t|` at ``trace_points`` sample times, kept by the same loop.
"""

from __future__ import annotations

import numpy as np

METRICS = (
    "rms_e",
    "tail_max_e",
    "tail_ratio",
    "tail_ratio_true",
    "final_param_error",
    "max_param_error",
    "max_norm",
    "min_abs_b",
    "max_abs_u",
    "V_increases",
    "diverged",
)

# V_t counts as an increase when V_t > V_{t-1} (1 + V_REL) + V_ABS: rounding of a
# non-increasing V must not count (relative 1e-9 is ~1e7 ulps, far above rounding noise)
V_REL, V_ABS = 1e-9, 1e-12
CONFIDENCE = 0.95


def trace_times(T: int, points: int) -> np.ndarray:
    """The sample times of the traces: ``points`` times evenly spread over 0..T.

    Parameters
    ----------
    T : int
        The horizon.
    points : int
        Samples kept per run (at most T + 1 are used).

    Returns
    -------
    numpy.ndarray
        The rounded times, increasing.
    """
    return np.linspace(0, T, min(points, T + 1)).round().astype(int)


def run_metrics(metrics, plant, *, threshold: float, ystar: np.ndarray) -> dict:
    """The campaign's per-run metrics and traces from the streamed metrics of a batch.

    Parameters
    ----------
    metrics : symadapt.metrics.BatchMetrics
        The runs, simulated with the campaign's tail, the tolerances :data:`V_REL`,
        :data:`V_ABS` and the sample times :func:`trace_times` (true bounds known).
    plant : symadapt.Plant
        The true plant (the parameter errors are measured against it).
    threshold : float
        A run whose :math:`|y|` or :math:`|u|` exceeds it counts as diverged.
    ystar : numpy.ndarray
        (T + 1,) the set-point (shared by the runs), for :math:`|e_t|` at the sample times.

    Returns
    -------
    dict
        One array (over the runs) per name of :data:`METRICS` (continuous metrics NaN for
        diverged runs), and ``trace_t`` (the sampled times), ``trace_norm``,
        ``trace_abs_e`` (runs x samples).
    """
    d = plant.d
    m = metrics
    diverged = (m.diverged_at >= 0) | (m.max_abs_y > threshold) | (m.max_abs_u > threshold)
    true = np.concatenate([plant.theta, [plant.b]])
    with np.errstate(invalid="ignore"):
        final_err = np.sqrt(np.sum((m.final_estimate[:, : d + 1] - true) ** 2, axis=1))
    out = dict(
        rms_e=m.rms_e,
        tail_max_e=m.tail_max_abs_e,
        tail_ratio=m.tail_ratio,
        tail_ratio_true=m.tail_ratio_true,
        final_param_error=final_err,
        max_param_error=m.max_param_error,
        max_norm=m.max_norm,
        min_abs_b=m.min_abs_b,
        max_abs_u=m.max_abs_u,
        V_increases=m.V_increases,
    )
    for k in out:
        out[k] = np.where(diverged, np.nan, out[k]).astype(float)
    out["diverged"] = diverged.astype(float)
    idx = m.sample_times
    out["trace_t"] = idx
    est = m.samples["estimate"]
    # ||estimate_t|| summed entry after entry: np.sum over the d + 3 entries adds them in this
    # order below 8 (numpy's pairwise summation), which a reduction over so short an axis
    # computes several times slower than these whole-array additions
    if d + 3 < 8:
        sq = est[:, :, 0] ** 2
        for k in range(1, d + 3):
            sq += est[:, :, k] ** 2
    else:
        sq = np.sum(est[:, :, : d + 3] ** 2, axis=2)
    out["trace_norm"] = np.sqrt(sq)
    out["trace_abs_e"] = np.abs(ystar[idx][None, :] - m.samples["y"])
    return out


#: columns whose medians :func:`column_median` computes together (one buffer of this many rows)
MEDIAN_COLUMNS = 8


def column_median(blocks) -> np.ndarray:
    """``np.nanmedian(np.concatenate(blocks), axis=0)``, the same numbers, faster on many rows.

    :data:`MEDIAN_COLUMNS` columns at a time are copied, transposed, into the contiguous rows of
    one reused buffer (a cache line of each block row per copy, and no array of the whole
    size: a fresh one of 1e5 x 200 doubles cost its page faults, up to 0.5 s); a column without
    NaN is partitioned in place (numpy's median: the mean of the middle value, or of the two
    middle values); a column with a NaN goes to ``np.nanmedian`` (NaN for an all-NaN column,
    with its RuntimeWarning).

    Parameters
    ----------
    blocks : numpy.ndarray or sequence of numpy.ndarray
        (n, m), or blocks (n_i, m) stacked by rows; n >= 1 rows in all.

    Returns
    -------
    numpy.ndarray
        (m,) the median of each column, NaN ignored.
    """
    blocks = [blocks] if isinstance(blocks, np.ndarray) else list(blocks)
    n, m = sum(len(b) for b in blocks), blocks[0].shape[1]
    buffer = np.empty((min(m, MEDIAN_COLUMNS), n))
    out = np.empty(m)
    k = n // 2
    for c0 in range(0, m, MEDIAN_COLUMNS):
        c1 = min(m, c0 + MEDIAN_COLUMNS)
        rows, i = buffer[: c1 - c0], 0
        for b in blocks:
            rows[:, i: i + len(b)] = b[:, c0:c1].T
            i += len(b)
        has_nan = np.isnan(rows).any(axis=1)
        part = out[c0:c1]
        if has_nan.any():
            part[has_nan] = np.nanmedian(rows[has_nan].T, axis=0)
            rows = rows[~has_nan]
        rows.partition(k, axis=1)
        if n % 2:
            mid = rows[:, k: k + 1]
        else:  # the largest value left of k is the other middle one
            mid = np.stack([rows[:, :k].max(axis=1), rows[:, k]], axis=1)
        part[~has_nan] = np.mean(mid, axis=1)  # as numpy's median (a mean of one value turns -0 into +0)
    return out


def clopper_pearson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Exact (Clopper-Pearson) confidence interval of a binomial proportion k/n.

    Parameters
    ----------
    k, n : int
        Successes (here: diverged runs) out of n trials.
    confidence : float
        The coverage.

    Returns
    -------
    tuple of float
        (low, high); (0, 1) when n = 0.
    """
    from scipy.stats import beta

    if n == 0:
        return (0.0, 1.0)
    a = 1 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def median_ci(x: np.ndarray, confidence: float = CONFIDENCE) -> tuple[float, float]:
    r"""Distribution-free confidence interval of the median.

    The order statistics :math:`x_{(j)}`, :math:`x_{(n-j+1)}` with j the largest index such that
    :math:`P(\mathrm{Binomial}(n, 1/2) < j) \le (1 - \mathrm{confidence})/2` (at least the nominal coverage).

    Parameters
    ----------
    x : numpy.ndarray
        The sample (finite values).
    confidence : float
        The coverage.

    Returns
    -------
    tuple of float
        (low, high); NaN when n is too small for the coverage.
    """
    from scipy.stats import binom

    n = x.size
    xs = np.sort(x)
    a = (1 - confidence) / 2
    j = int(binom.ppf(a, n, 0.5))  # P(B <= j - 1) <= a  <=>  j = ppf(a) (0-based lower index)
    while j > 0 and binom.cdf(j - 1, n, 0.5) > a:
        j -= 1
    if j < 1:
        return float("nan"), float("nan")
    return float(xs[j - 1]), float(xs[n - j])


def summarize(values: np.ndarray, confidence: float = CONFIDENCE) -> dict:
    """Statistics of the finite values of a sample.

    Parameters
    ----------
    values : numpy.ndarray
        The sample (NaN entries, e.g. diverged runs, are left out).
    confidence : float
        The coverage of the intervals.

    Returns
    -------
    dict
        ``n``, ``mean`` with a Student-t interval (``ci_low``, ``ci_high``), ``median`` with
        a distribution-free interval (``median_ci_low``, ``median_ci_high``), ``p95`` and
        ``max``; NaN when there are no finite values.
    """
    from scipy.stats import t as student

    x = values[np.isfinite(values)]
    n = x.size
    if n == 0:
        nan = float("nan")
        return dict(n=0, mean=nan, ci_low=nan, ci_high=nan, median=nan, median_ci_low=nan, median_ci_high=nan,
                    p95=nan, max=nan)
    mean = float(np.mean(x))
    if n > 1:
        half = float(student.ppf(0.5 + confidence / 2, n - 1) * np.std(x, ddof=1) / np.sqrt(n))
    else:
        half = float("nan")
    return dict(
        n=int(n),
        mean=mean,
        ci_low=mean - half,
        ci_high=mean + half,
        median=float(np.median(x)),
        median_ci_low=median_ci(x, confidence)[0],
        median_ci_high=median_ci(x, confidence)[1],
        p95=float(np.quantile(x, 0.95)),
        max=float(np.max(x)),
    )


def aggregate(runs: dict) -> dict:
    """The aggregates of one cell.

    Parameters
    ----------
    runs : dict
        One array per name of :data:`METRICS`, over the cell's runs.

    Returns
    -------
    dict
        ``n`` (runs), ``failures`` (diverged runs), ``failure_rate`` with its
        Clopper-Pearson interval ``failure_ci``, and :func:`summarize` of every other metric.
    """
    n = int(runs["diverged"].size)
    k = int(np.sum(runs["diverged"]))
    out = dict(n=n, failures=k, failure_rate=k / n if n else float("nan"), failure_ci=clopper_pearson(k, n))
    for m in METRICS:
        if m != "diverged":
            out[m] = summarize(runs[m])
    return out
