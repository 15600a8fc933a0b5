"""``symadapt simulate --model FILE``: one run of a model file, with the figures, CSV and JSON of ``paper``.

The figures are those of Figures 1-3 (output and control, parameter estimates, bound
estimates), titled with the run's name rather than the paper's figure numbers.

The model's plant, law, initial estimate and past outputs (:func:`symadapt.load_model`)
run over the signals of its ``[signals]`` table (:meth:`symadapt.Model.scenario`), the seed
and horizon of which ``--seed`` and ``--steps`` replace.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from .. import _outputs
from ..model import load_model
from ..plotting import bound_figure, output_figure, parameter_figure, save
from ..simulation import simulate
from ._io import force_arg, non_negative_int, plan_outputs, positive_int
from .paper import OUTPUTS, print_summary, summarize


def configure(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``symadapt simulate`` to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("--model", required=True, type=Path, metavar="FILE",
                   help="the model file (TOML: [plant], [law], [initial], [signals]; see docs/model_file.md)")
    p.add_argument("--out", required=True, type=Path,
                   help="directory for fig1-3.png, trajectory.csv, summary.json (required)")
    p.add_argument("--seed", type=non_negative_int, default=None,
                   help="seed of the PRBS start state and delta_t (default: the model's [signals] seed, else 0)")
    p.add_argument("--steps", type=positive_int, default=None,
                   help="horizon T (default: the model's [signals] steps, else 100)")
    p.add_argument("--json", type=Path, default=None,
                   help="also write the summary JSON here (default: only DIR/summary.json)")
    force_arg(p)


def run(args) -> int:
    """Run ``symadapt simulate`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments added by :func:`configure`.

    Returns
    -------
    int
        The exit code: 0 on success, 2 for a bad model file or argument (one line on stderr).
    """
    t0 = time.perf_counter()
    plan, out = plan_outputs(args.out, OUTPUTS, force=getattr(args, "force", False),
                             json=args.json)  # checked before the computation
    model = load_model(args.model)
    scenario = model.scenario(seed=args.seed, steps=args.steps)
    result = simulate(model.plant, model.law, scenario, model.initial, x0=model.x0)
    # the files of `paper`, titled with the run's name (the model's plant is not the paper's)
    with plan.staged(out) as stage:  # drawn there, then moved into place: a link at a name is replaced
        figs = [plan.install(save(fig(result), stage / f"fig{i}.png"), out / f"fig{i}.png")
                for i, fig in enumerate((output_figure, parameter_figure, bound_figure), 1)]
        trajectory = plan.install(result.to_csv(stage / "trajectory.csv"), out / "trajectory.csv")
    seed = model.signals.seed if args.seed is None else args.seed
    summary = dict(summarize(result), model=str(args.model), plant=model.plant.name, law=model.law.describe(),
                   seed=seed, figures=[str(f) for f in figs], trajectory=str(trajectory))
    text = json.dumps(summary, indent=2)
    written = [*figs, trajectory, _outputs.write_text(out / "summary.json", text)]
    if args.json is not None:
        _outputs.write_text(args.json, text)
    plan.done(*written)
    print_summary(summary, time.perf_counter() - t0,
                  f"Model {args.model} ({model.plant.name}, {summary['law']}), seed {seed}: {summary['status']}")
    return 0
