"""``symadapt campaign CONFIG`` and ``symadapt compare``: Monte Carlo campaigns from the command line."""

from __future__ import annotations

import argparse

from .. import _outputs
from ..campaign import CampaignConfig, ExecutorKind, compare_config, load_config, make_executor, run
from ..campaign.checkpoint import HEADER as CHECKPOINT_HEADER
from ..campaign.result import OUTPUTS, PLOTS
from ..errors import ValidationError
from ._io import force_arg, plan_outputs, positive_int, safe_name

#: the folder of --out where each finished task's result is written (``--resume`` reads it)
TASKS_DIR = "tasks"


def _executor_args(parser):
    parser.add_argument(
        "--executor",
        choices=[k.value for k in ExecutorKind],
        default=None,
        help="where runs execute: process, thread, dask, serial (default process; dask with --scheduler)",
    )
    parser.add_argument("--workers", type=positive_int, default=None, help="worker count (default: all cores)")
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="Dask scheduler address, implies --executor dask (default: none, a local cluster for dask)",
    )
    parser.add_argument("--out", default=None,
                        help="output directory for CSV/JSON/PNG (default build/campaign/NAME, build/compare)")
    parser.add_argument("--json", metavar="PATH", default=None,
                        help="write the per-cell summary as JSON (default: none)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots (default: written)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (default: shown on a terminal)")
    force_arg(parser)


def configure_campaign(parser: argparse.ArgumentParser):
    """Add the arguments of ``symadapt campaign CONFIG`` to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("config", metavar="CONFIG", help="campaign TOML file (required; see examples/campaign.toml)")
    parser.add_argument("--model", default=None, metavar="FILE",
                        help="a model file (docs/model_file.md) whose plant replaces the campaign's [[plants]] "
                        "(default: the file's plants; a [[plants]] table may name a model file too: model = FILE)")
    parser.add_argument("--resume", action="store_true",
                        help="keep the task results of this campaign already in OUT/tasks (an interrupted run) "
                        "and run only the others (default: start afresh)")
    _executor_args(parser)


def configure_compare(parser: argparse.ArgumentParser):
    """Add the arguments of ``symadapt compare`` to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--runs", type=positive_int, default=50, help="runs per cell (default 50)")
    parser.add_argument("--steps", type=positive_int, default=300, help="steps per run (default 300)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the campaign's signals (default 0)")
    parser.add_argument("--resume", action="store_true",
                        help="keep the task results already in OUT/tasks and run only the others (default: afresh)")
    _executor_args(parser)


def _check_outputs(args, default_out: str):
    """The plan of the files written into --out (and --json), checked before anything runs."""
    names = [*OUTPUTS.values(), *([] if args.no_plots else PLOTS.values())]
    return plan_outputs(args.out or default_out, names, force=args.force, json=args.json)


def _run_cli(config: CampaignConfig, args, default_out: str) -> int:
    kind = (
        ExecutorKind(args.executor)
        if args.executor
        else (ExecutorKind.DASK if args.scheduler else ExecutorKind.PROCESS)
    )
    if args.scheduler and kind is not ExecutorKind.DASK:
        raise ValidationError("--scheduler", "--executor dask (a scheduler is Dask's)", f"--executor {kind.value}")
    if args.workers is not None and args.workers < 1:
        raise ValidationError("--workers", "an integer >= 1", args.workers)
    plan, out = _check_outputs(args, default_out)  # before anything runs
    checkpoint = plan.subdirectory(out, TASKS_DIR, marker=CHECKPOINT_HEADER)  # not a link, not a user's folder
    try:
        with make_executor(kind, workers=args.workers, scheduler=args.scheduler) as ex:
            res = run(config, executor=ex, progress=not args.no_progress and None, checkpoint=checkpoint,
                      resume=args.resume)
    except KeyboardInterrupt:  # what the command line prints after "interrupted" (symadapt.cli.main)
        raise KeyboardInterrupt(f"the finished tasks are in {checkpoint}: rerun with --resume to complete the "
                                "campaign") from None
    print(res.table("rms_e"))
    print()
    print(res.table("tail_max_e"))
    print(
        f"({len(res.runs['run'])} runs x {config.settings.steps} steps in {res.elapsed:.1f} s, {kind.value})"
    )
    with plan.staged(out) as stage:  # written there, then moved into place: a link at a name is replaced
        files = {role: plan.install(f, out / f.name) for role, f in res.write(stage, plots=not args.no_plots).items()}
    plan.done(*files.values())
    print("wrote " + ", ".join(str(f) for f in files.values()))
    if args.json:
        with plan.staged(out) as stage:
            _outputs.write_bytes(args.json, res.to_json(stage / "summary.json").read_bytes())
    return 0


def run_campaign(args) -> int:
    """Run ``symadapt campaign CONFIG`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments added by :func:`configure_campaign`.

    Returns
    -------
    int
        The exit code: 0 on success, 2 for a bad argument or input (one line on stderr),
        130 when interrupted (Ctrl-C or SIGTERM; the finished tasks are kept for ``--resume``).
    """
    if args.out:
        _check_outputs(args, args.out)
    config = load_config(args.config, model=args.model)  # a typed error: one line, exit 2 (symadapt.cli.main)
    return _run_cli(config, args, f"build/campaign/{safe_name(config.settings.name)}")


def run_compare(args) -> int:
    """Run ``symadapt compare`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments added by :func:`configure_compare`.

    Returns
    -------
    int
        The exit code: 0 on success, 2 for a bad argument or input (one line on stderr).
    """
    _check_outputs(args, "build/compare")  # before the laws are designed
    config = compare_config(runs=args.runs, steps=args.steps, seed=args.seed)  # typed errors: exit 2
    return _run_cli(config, args, "build/compare")


