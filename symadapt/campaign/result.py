"""The result of a campaign: per-run metrics, per-cell aggregates, tables and files."""

from __future__ import annotations

import csv
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ValidationError
from .metrics import METRICS, aggregate, column_median
from .plots import PLOTS, write_plots
from .spec import CampaignConfig

_STATS = ("mean", "ci_low", "ci_high", "median", "median_ci_low", "median_ci_high", "p95", "max")
_MARKDOWN_METRICS = ("tail_max_e", "rms_e", "max_abs_u")
#: the files :meth:`CampaignResult.write` writes, by role (and :data:`~symadapt.campaign.plots.PLOTS` with ``plots``)
OUTPUTS = {"runs": "runs.csv", "cells": "cells.csv", "summary": "summary.json", "markdown": "tables.md"}


@dataclass(frozen=True, eq=False)
class CampaignResult:
    r"""What :func:`symadapt.campaign.run` returns.

    Parameters
    ----------
    config : CampaignConfig
        The campaign.
    runs : dict
        Per-run metrics: one array per name of :data:`symadapt.campaign.metrics.METRICS`,
        plus ``cell`` and ``run`` (the cell index and the run number), cells in order.
    cells : list of dict
        Per-cell aggregates (:func:`symadapt.campaign.metrics.aggregate`) with the cell's
        indices (``plant_index``, ``scenario_index``, ``law_index``) and names.
    traces : dict
        ``t`` (the sampled times) and, per cell index, the medians over its runs of
        :math:`\|\mathrm{estimate}\|` (``norm_median``) and :math:`|e_t|` (``abs_e_median``), for the plots.
    elapsed : float
        Seconds spent running.
    """

    config: CampaignConfig
    runs: dict
    cells: list
    traces: dict
    elapsed: float

    def _by_cell(self) -> dict:
        return {(c["plant_index"], c["scenario_index"], c["law_index"]): c for c in self.cells}

    def table(self, metric: str = "rms_e") -> str:
        """The law x scenario summary: median of ``metric`` and the failure rate.

        Parameters
        ----------
        metric : str
            A name of :data:`symadapt.campaign.metrics.METRICS`.

        Returns
        -------
        str
            A fixed-width text table (columns plant/scenario when there are several plants).
        """
        cfg = self.config
        multi_plant = len(cfg.plants) > 1
        cols = [(pi, si) for pi in range(len(cfg.plants)) for si in range(len(cfg.scenarios))]
        names = [(cfg.plants[pi].name + "/" if multi_plant else "") + cfg.scenarios[si].name for pi, si in cols]
        by = self._by_cell()
        w0 = max(len("law"), *(len(law.label) for law in cfg.laws))
        widths = [max(len(n), 16) for n in names]
        lines = [f"{metric} median (failure rate, {cfg.settings.runs} runs per cell)",
                 "  ".join(["law".ljust(w0)] + [n.rjust(w) for n, w in zip(names, widths, strict=True)])]
        for li, law in enumerate(cfg.laws):
            row = [law.label.ljust(w0)]
            for (pi, si), w in zip(cols, widths, strict=True):
                c = by[(pi, si, li)]
                med = c[metric]["median"]
                val = "-" if not np.isfinite(med) else f"{med:.3g}"
                row.append(f"{val} ({100 * c['failure_rate']:.0f}%)".rjust(w))
            lines.append("  ".join(row))
        return "\n".join(lines)

    def markdown(self, metric: str = "tail_max_e") -> str:
        """Markdown tables (one per plant), laws x scenarios.

        Parameters
        ----------
        metric : str
            The metric reported (a name of :data:`~symadapt.campaign.metrics.METRICS`
            other than ``diverged``).

        Returns
        -------
        str
            Per cell the median of ``metric`` with its 95 % distribution-free interval, and
            the failure rate with its Clopper-Pearson interval when nonzero.
        """
        cfg = self.config
        by = self._by_cell()
        out = []
        for pi, plant in enumerate(cfg.plants):
            out.append(f"\n**plant {plant.name}**: {metric}, median [95% CI of the median]; failure rate "
                       f"[Clopper-Pearson 95%] when nonzero ({cfg.settings.runs} runs per cell)\n")
            out.append("| law | " + " | ".join(s.name for s in cfg.scenarios) + " |")
            out.append("|---|" + "---|" * len(cfg.scenarios))
            for li, law in enumerate(cfg.laws):
                row = []
                for si in range(len(cfg.scenarios)):
                    c = by[(pi, si, li)]
                    m = c[metric]
                    fr, (lo, hi) = c["failure_rate"], c["failure_ci"]
                    fail = f"fail {100 * fr:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]"
                    if not np.isfinite(m["median"]):
                        row.append(fail)
                    else:
                        row.append(f"{m['median']:.3g} [{m['median_ci_low']:.3g}, {m['median_ci_high']:.3g}]"
                                   + (", " + fail if fr else ""))
                out.append(f"| {law.label} | " + " | ".join(row) + " |")
        return "\n".join(out) + "\n"

    def to_json(self, path) -> Path:
        """Write the settings and the per-cell aggregates as JSON (NaN as null).

        Parameters
        ----------
        path : str or os.PathLike
            The file.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        path = Path(path)
        doc = {"name": self.config.settings.name, "settings": _jsonable(self.config.settings.__dict__),
               "elapsed_s": self.elapsed, "cells": _jsonable(self.cells)}
        path.write_text(json.dumps(doc, indent=1))
        return path

    def write(self, out_dir, *, plots: bool = True) -> dict:
        """Write runs.csv, cells.csv, summary.json, tables.md and (with ``plots``) PNGs.

        Parameters
        ----------
        out_dir : str or os.PathLike
            The directory (created when missing).
        plots : bool
            Also draw error_distribution.png and estimate_norm.png.

        Returns
        -------
        dict
            The files written, by role (``runs``, ``cells``, ``summary``, ``markdown``,
            ``errors_png``, ``drift_png``).

        Raises
        ------
        ValidationError
            ``out_dir``: a file to write would land outside it (a symbolic link).
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        files = {role: out / name for role, name in OUTPUTS.items()}
        for path in (*files.values(), *(out / name for name in PLOTS.values())):
            _inside(out, path)
        _write_runs_csv(self, files["runs"])
        _write_cells_csv(self, files["cells"])
        self.to_json(files["summary"])
        files["markdown"].write_text("".join(self.markdown(m) for m in _MARKDOWN_METRICS))
        if plots:
            files.update(write_plots(self, out))
        return files


def assemble(config: CampaignConfig, results: list, elapsed: float) -> CampaignResult:
    """The result of a campaign from the outputs of its tasks.

    Parameters
    ----------
    config : CampaignConfig
        The campaign.
    results : list of dict
        The outputs of :func:`symadapt.campaign.runner.run_task`, in task order.
    elapsed : float
        Seconds spent running.

    Returns
    -------
    CampaignResult
        Runs concatenated in task order, aggregates and median traces per cell.
    """
    runs = {k: np.concatenate([r[k] for r in results]) for k in METRICS}
    cell_of_run = np.concatenate([np.full(len(r["rms_e"]), r["cell"]) for r in results])
    runs["cell"] = cell_of_run
    runs["run"] = np.concatenate([np.arange(r["r0"], r["r0"] + len(r["rms_e"])) for r in results])
    traces = {"t": results[0]["trace_t"]}
    cells = []
    for cell, (pi, si, li) in enumerate(config.cells):
        sel = cell_of_run == cell
        mine = [r for r in results if r["cell"] == cell]  # the traces are not concatenated: one copy per cell
        agg = aggregate({k: runs[k][sel] for k in METRICS})
        agg.update(cell=cell, plant_index=pi, scenario_index=si, law_index=li, plant=config.plants[pi].name,
                   scenario=config.scenarios[si].name, law=config.laws[li].label)
        cells.append(agg)
        with warnings.catch_warnings():  # cells whose runs all diverged have all-NaN traces
            warnings.simplefilter("ignore", RuntimeWarning)
            traces[cell] = {
                "norm_median": column_median([r["trace_norm"] for r in mine]) if mine else None,
                "abs_e_median": column_median([r["trace_abs_e"] for r in mine]) if mine else None,
            }
    return CampaignResult(config=config, runs=runs, cells=cells, traces=traces, elapsed=elapsed)


def _inside(out: Path, path: Path) -> None:
    """Refuse a write that would land outside ``out`` (a symbolic link among the outputs)."""
    base, target = out.resolve(), path.resolve()
    if path.is_symlink() or target.parent != base:
        raise ValidationError("out_dir", f"a directory whose output files stay inside it ({base})", str(target))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(val) for k, val in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(x) for x in obj]
    if isinstance(obj, (np.floating, float)):
        return None if not np.isfinite(obj) else float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    return obj


def _write_runs_csv(res: CampaignResult, path: Path):
    cfg = res.config
    cells = cfg.cells
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["plant", "scenario", "law", "run", *METRICS])
        for i in range(len(res.runs["run"])):
            pi, si, li = cells[int(res.runs["cell"][i])]
            w.writerow([cfg.plants[pi].name, cfg.scenarios[si].name, cfg.laws[li].label, int(res.runs["run"][i]),
                        *(repr(float(res.runs[k][i])) for k in METRICS)])


def _write_cells_csv(res: CampaignResult, path: Path):
    continuous = [m for m in METRICS if m != "diverged"]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["plant", "scenario", "law", "n", "failures", "failure_rate", "failure_ci_low",
                    "failure_ci_high", *(f"{m}_{s}" for m in continuous for s in _STATS)])
        for c in res.cells:
            w.writerow([c["plant"], c["scenario"], c["law"], c["n"], c["failures"], c["failure_rate"],
                        c["failure_ci"][0], c["failure_ci"][1], *(c[m][s] for m in continuous for s in _STATS)])
