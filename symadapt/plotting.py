"""Figures 1-3 of the paper (PNG, rendered with matplotlib's Agg canvas).

Figures are built on ``matplotlib.figure.Figure`` directly, not through pyplot, so they do
not touch the global backend (a notebook keeps its inline backend) and are thread-safe.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .results import SimulationResult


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


def _finish(fig, path):
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path


def figure1(result: SimulationResult, path) -> Path:
    """Fig. 1: plant output y_t with y* (upper) and control input u_t (lower).

    When the run diverged the upper axes carry a red note "diverged at t = k"; otherwise, when
    some |estimate| exceeds 1e6, the upper y axis is symlog.

    Parameters
    ----------
    result : SimulationResult
        The run.
    path : str or os.PathLike
        The image file to write (format from its suffix, 120 dpi).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    fig, (ax1, ax2) = new_figure(2, figsize=(7, 5), sharex=True)
    ax1.plot(result.t, result.y, label="$y_t$")
    ax1.step(result.t, result.ystar, "k--", where="post", lw=1, label="$y^*$")
    ax1.set_ylabel("output")
    ax1.legend(loc="best")
    ax2.plot(result.t, result.u, color="C1", label="$u_t$")
    ax2.set_ylabel("control")
    ax2.set_xlabel("t")
    ax2.legend(loc="best")
    _diverged_note(ax1, result)
    fig.suptitle("Fig. 1: plant output and control input")
    return _finish(fig, path)


def figure2(result: SimulationResult, path) -> Path:
    """Fig. 2: parameter estimates b_t and theta_t, with the true values (dotted) when known.

    When the run diverged the axes carry a red note "diverged at t = k"; otherwise, when
    some |estimate| exceeds 1e6, the y axis is symlog.

    Parameters
    ----------
    result : SimulationResult
        The run; its ``true_vector`` gives the true b and theta.
    path : str or os.PathLike
        The image file to write (format from its suffix, 120 dpi).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    fig, ax = new_figure()
    ax.plot(result.t, result.b, label="$b_t$")
    for i in range(result.d):
        ax.plot(result.t, result.theta[:, i], label=r"$\theta_t$" if result.d == 1 else rf"$\theta_{{{i + 1},t}}$")
    if result.true_vector is not None:
        tv = result.true_vector
        ax.axhline(tv[result.d], color="C0", ls=":", lw=1, label="true $b$")
        for i in range(result.d):
            ax.axhline(tv[i], color="C1", ls=":", lw=1, label=r"true $\theta$" if i == 0 else None)
    ax.set_xlabel("t")
    ax.legend(loc="best")
    _diverged_note(ax, result)
    fig.suptitle(r"Fig. 2: parameter estimates $b_t$ and $\theta_t$")
    return _finish(fig, path)


def figure3(result: SimulationResult, path) -> Path:
    """Fig. 3: bound estimates eps_t (solid) and D_t (dotted), (23)-(24).

    When the run diverged the axes carry a red note "diverged at t = k"; otherwise, when
    some |estimate| exceeds 1e6, the y axis is symlog.

    Parameters
    ----------
    result : SimulationResult
        The run.
    path : str or os.PathLike
        The image file to write (format from its suffix, 120 dpi).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    fig, ax = new_figure()
    ax.plot(result.t, result.eps, "-", label=r"$\varepsilon_t$")
    ax.plot(result.t, result.D, ":", label="$D_t$")
    ax.set_xlabel("t")
    ax.legend(loc="best")
    _diverged_note(ax, result)
    fig.suptitle(r"Fig. 3: estimates $\varepsilon_t$ and $D_t$")
    return _finish(fig, path)


def paper_figures(result: SimulationResult, out_dir) -> list[Path]:
    """Figures 1-3 of a run as ``fig1.png``, ``fig2.png``, ``fig3.png`` in ``out_dir``.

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
    return [figure1(result, out / "fig1.png"), figure2(result, out / "fig2.png"),
            figure3(result, out / "fig3.png")]


def _diverged_note(ax, result):
    if result.diverged_at is not None:
        ax.text(0.02, 0.95, f"diverged at t = {result.diverged_at}", transform=ax.transAxes,
                va="top", color="red")
    elif np.nanmax(np.abs(result.estimate)) > 1e6:
        ax.set_yscale("symlog")
