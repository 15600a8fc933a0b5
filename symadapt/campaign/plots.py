"""The PNG plots of a campaign (matplotlib Figure objects, no pyplot state).

The functions take a :class:`~symadapt.campaign.result.CampaignResult` (not imported here:
the result imports this module to write its files).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: the figures :func:`write_plots` draws, by role
PLOTS = {"errors_png": "error_distribution.png", "drift_png": "estimate_norm.png"}


def _panels(res, ylabel: str):
    """A figure with one axes per (plant, scenario), and per axes (axes, title, the panel's
    cells as (cell index, LawSpec))."""
    from ..plotting import new_figure

    cfg = res.config
    pairs = [(p, s) for p in range(len(cfg.plants)) for s in range(len(cfg.scenarios))]
    fig, axes = new_figure(len(pairs), figsize=(8, 2.2 * len(pairs) + 0.6))
    axes = np.ravel(axes)
    panels = []
    for ax, (pi, si) in zip(axes, pairs, strict=True):
        cells = [(cell, cfg.laws[li]) for cell, (a, b, li) in enumerate(cfg.cells) if (a, b) == (pi, si)]
        ax.set_ylabel(ylabel)
        panels.append((ax, f"{cfg.plants[pi].name} / {cfg.scenarios[si].name}", cells))
    return fig, panels


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def _error_distribution(res, path: Path) -> Path:
    """Box plots of the RMS error per law (diverged runs left out), a panel per plant and scenario."""
    fig, panels = _panels(res, "RMS e")
    for ax, title, cells in panels:
        data = []
        for cell, _law in cells:
            vals = res.runs["rms_e"][(res.runs["cell"] == cell) & (res.runs["diverged"] == 0)]
            data.append(vals if vals.size else [np.nan])
        ax.boxplot(data, showfliers=False)
        ax.set_xticks(range(1, len(cells) + 1), [law.label for _, law in cells], fontsize=7, rotation=20)
        if any(np.any(np.asarray(v) > 0) for v in data):  # log scale needs a positive value
            ax.set_yscale("log")
        else:  # every run of the panel diverged (or has zero error): nothing to draw on a log scale
            ax.text(0.5, 0.5, "no run to show (every run diverged)", ha="center", va="center",
                    transform=ax.transAxes, fontsize=8)
        ax.set_title(f"{title} (diverged runs excluded)", fontsize=8)
    return _save(fig, path)


def _estimate_norm(res, path: Path) -> Path:
    """The median over the runs of ||estimate|| against t (drift) per law whose kind is
    adaptive (``Kind.adaptive``; fixed-gain designs are left out)."""
    fig, panels = _panels(res, "median ||estimate||")
    t = res.traces["t"]
    for ax, title, cells in panels:
        for cell, law in cells:
            tr = res.traces[cell]["norm_median"]
            if law.kind.adaptive and tr is not None:
                ax.plot(t, tr, lw=1, label=law.label)
        ax.set_title(title, fontsize=8)
        ax.legend(fontsize=6, ncol=4)
    panels[-1][0].set_xlabel("t")
    return _save(fig, path)


def write_plots(res, out: Path) -> dict:
    """Draw the plots of a campaign: the RMS error per law (box plots, diverged runs left
    out) and the median ||estimate|| over time of the adaptive laws (drift), one panel per
    plant and scenario.

    Parameters
    ----------
    res : CampaignResult
        The campaign result.
    out : str or os.PathLike
        An existing directory.

    Returns
    -------
    dict
        ``errors_png`` (error_distribution.png) and ``drift_png`` (estimate_norm.png).
    """
    out = Path(out)
    return {"errors_png": _error_distribution(res, out / PLOTS["errors_png"]),
            "drift_png": _estimate_norm(res, out / PLOTS["drift_png"])}
