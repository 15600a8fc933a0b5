"""Figures of a run or an estimate, for any plant: output and control, parameter estimates,
bound estimates (Figures 1-3 of the paper for its Section 5 example).

Every function returns a ``matplotlib.figure.Figure`` built directly, not through pyplot, so
it touches no global backend (a notebook keeps its inline backend; Jupyter displays the
returned Figure) and is thread-safe; saving is the caller's choice (:func:`save`,
``fig.savefig``). Titles come from the result's ``name`` (the plant's name for a
:class:`~symadapt.SimulationResult`); only :func:`paper_figures`, the reproduction of the
paper, titles them "Fig. 1" to "Fig. 3". Each estimate has one colour, and its true value,
when known, is a dotted line of the same colour.

The functions read ``t``, ``y``, ``u``, ``ystar`` (may be None), ``theta``, ``b``, ``D``,
``eps``, ``d``, ``estimate``, ``diverged_at``, ``true_vector`` and ``name``: a
:class:`~symadapt.SimulationResult`, an :class:`~symadapt.EstimationResult` (offline, or
the history of an :class:`~symadapt.AdaptiveController`) or ``BatchResult.run(i)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from . import _validate as val


def new_figure(nrows: int = 1, *, figsize=(7, 4), sharex: bool = False):
    """A Figure with an Agg canvas and ``nrows`` axes stacked vertically (no pyplot state involved).

    Parameters
    ----------
    nrows : int
        Number of axes.
    figsize : tuple of float
        Width and height in inches.
    sharex : bool
        Share the x axis between the axes.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure.
    axes : matplotlib.axes.Axes or numpy.ndarray
        One Axes for ``nrows=1``, else an array of them.
    """
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, 1, sharex=sharex)


def save(fig: Figure, path, *, dpi: int = 120) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure of this module (or any Figure).
    path : str or os.PathLike
        The image file (overwritten).
    dpi : int
        Resolution.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


def _true(result, true) -> np.ndarray | None:
    """The true [theta, b, D, eps]: ``true`` when given (checked), else the result's, else None."""
    if true is None:
        return getattr(result, "true_vector", None)
    return val.finite_array("true", true, shape=(result.d + 3,))


def _title(result, title: str | None, what: str) -> str:
    return title if title is not None else f"{getattr(result, 'name', 'run')}: {what}"


def _theta_label(d: int, i: int) -> str:
    return r"$\theta_t$" if d == 1 else rf"$\theta_{{{i + 1},t}}$"


def output_figure(result, *, title: str | None = None) -> Figure:
    r"""Output :math:`y_t` with the set-point :math:`y^*_t` (when known), and the control :math:`u_t`.

    Parameters
    ----------
    result : SimulationResult or EstimationResult
        The run or the recorded data.
    title : str, optional
        The figure's title (default ``"<name>: output and control"``).

    Returns
    -------
    matplotlib.figure.Figure
        Two axes sharing t; a run that stopped carries a red note "stopped at t = k".
    """
    fig, (ax1, ax2) = new_figure(2, figsize=(7, 5), sharex=True)
    ax1.plot(result.t, result.y, color="C0", label="$y_t$")
    if getattr(result, "ystar", None) is not None:
        ax1.step(result.t, result.ystar, "k--", where="post", lw=1, label="$y^*_t$")
    ax1.set_ylabel("output $y_t$")
    ax1.legend(loc="best")
    ax2.plot(result.t, result.u, color="C1", label="$u_t$")
    ax2.set_ylabel("control $u_t$")
    ax2.set_xlabel("t")
    ax2.legend(loc="best")
    _stopped_note(ax1, result)
    fig.suptitle(_title(result, title, "output and control"))
    fig.tight_layout()
    return fig


def parameter_figure(result, *, true=None, title: str | None = None) -> Figure:
    r"""The parameter estimates :math:`\theta_t` (each entry) and :math:`b_t`, each with its true value (dotted).

    Parameters
    ----------
    result : SimulationResult or EstimationResult
        The run or the estimate.
    true : array_like, optional
        True :math:`[\theta, b, D, \varepsilon]` (default: the result's ``true_vector``, known for a
        simulated run with known bounds; no reference lines when None).
    title : str, optional
        The figure's title (default ``"<name>: parameter estimates"``).

    Returns
    -------
    matplotlib.figure.Figure
        One axes; the y axis is symlog when some :math:`|\mathrm{estimate}|` exceeds :math:`10^6`.

    Raises
    ------
    ShapeError, NonFiniteError, ParameterTypeError
        ``true`` is not a finite vector of length d + 3.
    """
    tv, d = _true(result, true), result.d
    fig, ax = new_figure(figsize=(7, 4.2))
    series = [(_theta_label(d, i), result.theta[:, i], None if tv is None else tv[i]) for i in range(d)]
    series.append(("$b_t$", result.b, None if tv is None else tv[d]))
    for k, (label, values, truth) in enumerate(series):
        colour = f"C{k % 10}"
        ax.plot(result.t, values, color=colour, label=label)
        if truth is not None:
            ax.axhline(truth, color=colour, ls=":", lw=1.2, label="true " + label.replace("_t", "").replace(",t}", "}"))
    ax.set_ylabel("parameter estimate")
    ax.set_xlabel("t")
    ax.legend(loc="best", ncol=2 if len(series) > 3 else 1, fontsize="small")
    _stopped_note(ax, result)
    fig.suptitle(_title(result, title, r"parameter estimates $\theta_t$, $b_t$"))
    fig.tight_layout()
    return fig


def bound_figure(result, *, true=None, title: str | None = None) -> Figure:
    r"""The bound estimates :math:`\varepsilon_t` and :math:`D_t` (23)-(24), each with its true bound (dotted).

    Parameters
    ----------
    result : SimulationResult or EstimationResult
        The run or the estimate.
    true : array_like, optional
        True :math:`[\theta, b, D, \varepsilon]` (default: the result's ``true_vector``; no reference lines
        when None).
    title : str, optional
        The figure's title (default ``"<name>: bound estimates"``).

    Returns
    -------
    matplotlib.figure.Figure
        One axes.

    Raises
    ------
    ShapeError, NonFiniteError, ParameterTypeError
        ``true`` is not a finite vector of length d + 3.
    """
    tv, d = _true(result, true), result.d
    fig, ax = new_figure()
    for colour, label, values, truth in (("C0", r"$\varepsilon_t$", result.eps, None if tv is None else tv[d + 2]),
                                         ("C1", "$D_t$", result.D, None if tv is None else tv[d + 1])):
        ax.plot(result.t, values, color=colour, label=label)
        if truth is not None:
            ax.axhline(truth, color=colour, ls=":", lw=1.2, label="true " + label.replace("_t", ""))
    ax.set_ylabel("bound estimate")
    ax.set_xlabel("t")
    ax.legend(loc="best")
    _stopped_note(ax, result)
    fig.suptitle(_title(result, title, r"bound estimates $\varepsilon_t$, $D_t$"))
    fig.tight_layout()
    return fig


def overview_figure(result, *, true=None, title: str | None = None) -> Figure:
    r"""One run on one page, top to bottom on a shared t: the output :math:`y_t` with its target :math:`y^*_t`
    (and the prediction :math:`\hat y_t` when known), the control :math:`u_t` (with the actuator limits), the
    estimates :math:`\theta_t`, :math:`b_t` with their true values (dotted) and the dead zone: :math:`|\bar e_t|`
    against its size :math:`D_0(t)` (21), with the steps that moved the estimate marked.

    The default figure of :meth:`SimulationResult.plot` and :meth:`EstimationResult.plot`.

    Parameters
    ----------
    result : SimulationResult or EstimationResult
        A run, recorded data, or an online object's ``history()``.
    true : array_like, optional
        True :math:`[\theta, b, D, \varepsilon]` (default: the result's ``true_vector``; no reference lines
        when None).
    title : str, optional
        The figure's title (default ``"<name>"``).

    Returns
    -------
    matplotlib.figure.Figure
        Four axes sharing t.

    Raises
    ------
    ShapeError, NonFiniteError, ParameterTypeError
        ``true`` is not a finite vector of length d + 3.
    """
    tv, d, t = _true(result, true), result.d, result.t
    fig, (ay, au, ap, az) = new_figure(4, figsize=(8, 8.5), sharex=True)
    ay.plot(t, result.y, color="C0", label="$y_t$")
    if getattr(result, "ystar", None) is not None:
        ay.step(t, result.ystar, "k--", where="post", lw=1, label="$y^*_t$")
    if getattr(result, "yhat", None) is not None:
        ay.plot(t, result.yhat, color="C2", lw=0.8, alpha=0.8, label=r"$\hat y_t$")
    ay.set_ylabel("output")
    ay.legend(loc="upper right", fontsize="small", ncol=3)
    au.plot(t, result.u, color="C1", label="$u_t$")
    limits = getattr(result, "limits", None)
    if limits is not None:
        for bound in (limits.lo, limits.hi):
            if np.isfinite(bound):
                au.axhline(bound, color="C3", ls="--", lw=1)
    au.set_ylabel("control")
    series = [(_theta_label(d, i), result.theta[:, i], None if tv is None else tv[i]) for i in range(d)]
    series.append(("$b_t$", result.b, None if tv is None else tv[d]))
    for k, (label, values, truth) in enumerate(series):
        ap.plot(t, values, color=f"C{k % 10}", label=label)
        if truth is not None:
            ap.axhline(truth, color=f"C{k % 10}", ls=":", lw=1.2)
    ap.set_ylabel("estimates" + ("\n(true: dotted)" if tv is not None else ""))
    ap.legend(loc="upper right", fontsize="small", ncol=min(len(series), 4))
    az.plot(t, np.abs(result.ebar), color="C0", lw=0.8, label=r"$|\bar e_t|$")
    az.plot(t, result.D0, color="C3", lw=1, label="dead zone $D_0(t)$")
    moved = np.asarray(result.active, dtype=bool)
    if moved.any():
        az.plot(t[moved], np.abs(result.ebar)[moved], "|", color="k", ms=6, label="estimate moved")
    az.set_ylabel("prediction error")
    az.set_xlabel("t")
    az.legend(loc="upper right", fontsize="small", ncol=3)
    _stopped_note(ap, result)
    fig.suptitle(title or result.name)
    fig.tight_layout()
    return fig


def figures(result, *, true=None) -> list[Figure]:
    r""":func:`output_figure`, :func:`parameter_figure` and :func:`bound_figure` of one result.

    Parameters
    ----------
    result : SimulationResult or EstimationResult
        The run or the estimate.
    true : array_like, optional
        True :math:`[\theta, b, D, \varepsilon]` for the reference lines (default: the result's).

    Returns
    -------
    list of matplotlib.figure.Figure
        The three figures, in that order.
    """
    return [output_figure(result), parameter_figure(result, true=true), bound_figure(result, true=true)]


def figure1(result) -> Figure:
    """Fig. 1 of the paper: :func:`output_figure` titled "Fig. 1: plant output and control input".

    Parameters
    ----------
    result : SimulationResult
        The run (the paper's: :func:`symadapt.paper_example`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    return output_figure(result, title="Fig. 1: plant output and control input")


def figure2(result) -> Figure:
    """Fig. 2 of the paper: :func:`parameter_figure` titled "Fig. 2: parameter estimates b_t and theta_t".

    Parameters
    ----------
    result : SimulationResult
        The run (the paper's: :func:`symadapt.paper_example`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    return parameter_figure(result, title=r"Fig. 2: parameter estimates $b_t$ and $\theta_t$")


def figure3(result) -> Figure:
    r"""Fig. 3 of the paper: :func:`bound_figure` (:math:`\varepsilon_t`, :math:`D_t`, true bounds) titled "Fig. 3:
    estimates eps_t and D_t".

    Parameters
    ----------
    result : SimulationResult
        The run (the paper's: :func:`symadapt.paper_example`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    return bound_figure(result, title=r"Fig. 3: estimates $\varepsilon_t$ and $D_t$")


def paper_figures(result, out_dir) -> list[Path]:
    """Figures 1-3 of a run as ``fig1.png``, ``fig2.png``, ``fig3.png`` in ``out_dir`` (the paper's titles).

    Parameters
    ----------
    result : SimulationResult
        The run (for the paper's figures, Section 5: :func:`symadapt.paper_example`).
    out_dir : str or os.PathLike
        The directory, created with its parents when missing.

    Returns
    -------
    list of pathlib.Path
        The three files, in order.

    Examples
    --------
    >>> import tempfile
    >>> import symadapt as sa
    >>> from symadapt.plotting import paper_figures
    >>> ex = sa.paper_example(steps=10)
    >>> r = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     [p.name for p in paper_figures(r, tmp)]
    ['fig1.png', 'fig2.png', 'fig3.png']
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [save(fig(result), out / f"fig{i}.png") for i, fig in enumerate((figure1, figure2, figure3), 1)]


def _stopped_note(ax, result):
    if result.diverged_at is not None:
        ax.text(0.02, 0.95, f"stopped at t = {result.diverged_at}", transform=ax.transAxes, va="top", color="red")
    elif result.estimate.size and np.nanmax(np.abs(result.estimate)) > 1e6:
        ax.set_yscale("symlog")
