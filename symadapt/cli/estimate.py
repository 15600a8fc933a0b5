"""``symadapt estimate DATA.csv``: the estimator over recorded data (:func:`symadapt.estimate_offline`).

Reads the named columns y, u, g of a CSV file (a header row, one row per t = 0..T; a
``trajectory.csv`` of ``symadapt paper`` works as it is), runs the law over them and writes
``estimates.csv``, ``summary.json`` and the figures ``data.png``, ``parameters.png``,
``bounds.png`` to the output directory.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from pathlib import Path

import numpy as np

from .. import _outputs
from ..errors import SymadaptError, ValidationError
from ..offline import estimate_offline
from ..registry import BASES, LAWS, LawContext
from ._io import force_arg, plan_outputs

#: the figures written into --out (unless --no-plots)
FIGURES = ("data.png", "parameters.png", "bounds.png")


def _estimators() -> list[str]:
    return [n for n in LAWS.names() if LAWS[n].adaptive]


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``symadapt estimate`` to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("data", metavar="DATA.csv",
                        help="CSV file with a header row and one row per t = 0..T (columns named by --y, --u, --g)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output directory for estimates.csv, summary.json and the PNG figures (required)")
    parser.add_argument("--basis", default="paper",
                        help=BASES.spellings().replace(", ", " | ").replace(" or ", " | ") + " (default paper)")
    parser.add_argument("--law", default="paper", metavar="LAW[:OPTIONS]",
                        help="the estimator: " + ", ".join(_estimators()) + "; options as in a campaign, "
                        "positional or name=value, e.g. rls:0.98 or paper:nominal=1.5 (default paper)")
    parser.add_argument("--initial", default=None, metavar="THETA...,B,D,EPS",
                        help="initial estimate [theta_1..theta_d, b, D, eps], comma separated; b_0 needs the sign "
                        "of the true b (default: theta = 0, b = 1, D = eps = 0)")
    parser.add_argument("--x0", default=None, metavar="Y0,Y-1,...",
                        help="past outputs [y_0, .., y_{1-N}] before the data (only y_{-1}.. are read; "
                        "default zeros)")
    parser.add_argument("--y", default="y", metavar="COLUMN", help="column of the outputs y_t (default y)")
    parser.add_argument("--u", default="u", metavar="COLUMN", help="column of the controls u_t (default u)")
    parser.add_argument("--g", default="g", metavar="COLUMN",
                        help="column of the bounds g_t >= 0 of (7), or a number for a constant bound (default g)")
    parser.add_argument("--eps-bound", type=float, default=None,
                        help="known bound eps on |v_t| (laws that need it: dead-zone; default none)")
    parser.add_argument("--D-bound", type=float, default=None,
                        help="known bound D on |Delta_t| / g_t (laws that need it: dead-zone; default none)")
    parser.add_argument("--name", default=None, help="title of the figures (default: the data file's name)")
    parser.add_argument("--json", default=None, metavar="PATH", help="also write summary.json here (default: none)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG figures (default: write them)")
    force_arg(parser)


def _numbers(text: str | None, name: str) -> list[float] | None:
    if text is None:
        return None
    try:
        return [float(v) for v in text.replace(";", ",").split(",") if v.strip()]
    except ValueError:
        raise ValidationError(name, "comma-separated numbers", text) from None


def read_columns(path, names: dict[str, str]) -> dict[str, np.ndarray]:
    """The named columns of a CSV file with a header row, as float arrays.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    names : dict of str to str
        What to read: key -> column name (a key whose value is a number is that constant).

    Returns
    -------
    dict of str to numpy.ndarray
        One array per key, one value per data row.

    Raises
    ------
    ValidationError
        The file is missing or has no header, a column is missing (the message lists the
        columns it has), or a value is not a number (naming column and row).
    """
    path = Path(path)
    if not path.is_file():
        raise ValidationError("DATA.csv", "an existing CSV file", str(path))
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise ValidationError("DATA.csv", "a header row naming the columns", "an empty file")
    header = [h.strip() for h in rows[0]]
    out = {}
    for key, col in names.items():
        if re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", col):
            out[key] = np.full(len(rows) - 1, float(col))
            continue
        if col not in header:
            raise ValidationError(f"--{key}", f"a column of {path.name} ({', '.join(header)})", col)
        j = header.index(col)
        values = []
        for i, row in enumerate(rows[1:], start=2):
            try:
                values.append(float(row[j]))
            except (ValueError, IndexError):
                raise ValidationError(f"--{key}", f"numbers in column {col!r}",
                                      f"{row[j] if j < len(row) else 'nothing'!r} in line {i}") from None
        out[key] = np.array(values)
    return out


def parse_law(text: str, context: LawContext):
    """An estimator law from ``NAME[:V1,V2,...]`` (or ``NAME:opt=value,...``), built for ``context``.

    Parameters
    ----------
    text : str
        The spelling; options in the order of the kind's schema (:data:`symadapt.registry.LAWS`).
    context : LawContext
        d, the initial estimate and the known bounds (no plant: a law that needs the true
        plant is refused by its builder).

    Returns
    -------
    EstimatorLaw
        The law.

    Raises
    ------
    ValidationError
        An unknown law, a fixed controller (not an estimator), a malformed option, or the
        builder's own errors (a missing bound).
    """
    name, _, rest = text.partition(":")
    kind = LAWS[name]
    if not kind.adaptive:
        raise ValidationError("--law", f"an estimator ({', '.join(_estimators())}); {name!r} is a fixed controller",
                              text)
    opts = {}
    for i, item in enumerate(re.split(r"[:,]", rest) if rest else []):
        key, eq, value = item.partition("=")
        if not eq:
            if i >= len(kind.options):
                raise ValidationError("--law", f"at most {len(kind.options)} options for {name} "
                                      f"({', '.join(kind.option_names()) or 'none'})", text)
            key, value = kind.options[i].name, item
        opt = next((o for o in kind.options if o.name == key), None)
        if opt is None:
            raise ValidationError("--law", f"options of {name}: {', '.join(kind.option_names()) or 'none'}", key)
        try:
            opts[key] = int(value) if int in opt.accepts and float not in opt.accepts else (
                float(value) if float in opt.accepts else value)
        except ValueError:
            raise ValidationError(f"--law {name}.{key}", f"a {opt.type_name}", value) from None
    try:
        return LAWS.build(name, opts, context=context, where=name)
    except AttributeError:  # a builder reading the true plant (projection's box_margin)
        raise ValidationError("--law", f"a law that needs no true plant ({name} needs the plant here)",
                              text) from None


def run(args: argparse.Namespace) -> int:
    """Run ``symadapt estimate`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments added by :func:`configure`.

    Returns
    -------
    int
        The exit code: 0 on success, 2 for a bad argument or input (one line on stderr).
    """
    try:
        names = ["estimates.csv", "summary.json"] + ([] if args.no_plots else list(FIGURES))
        plan, out = plan_outputs(args.out, names, force=getattr(args, "force", False),
                                 json=args.json)  # checked before the computation
        basis = BASES.parse(args.basis)
        data = read_columns(args.data, {"y": args.y, "u": args.u, "g": args.g})
        initial = _numbers(args.initial, "--initial")
        if initial is None:
            initial = [0.0] * basis.d + [1.0, 0.0, 0.0]
        ctx = LawContext(d=basis.d, plant=None, initial=np.array(initial), eps_bound=args.eps_bound,
                         D_bound=args.D_bound, setpoint=0.0)
        law = parse_law(args.law, ctx)
        name = args.name or Path(args.data).stem
        result = estimate_offline(basis, law, data["y"], data["u"], data["g"], initial,
                                  x0=_numbers(args.x0, "--x0"), name=name)
    except SymadaptError as exc:
        print(f"symadapt estimate: {exc}", file=sys.stderr)
        return 2
    with plan.staged(out) as stage:  # written there, then moved into place: a link at a name is replaced
        files = [plan.install(result.to_csv(stage / "estimates.csv"), out / "estimates.csv")]
        if not args.no_plots:
            from ..plotting import bound_figure, output_figure, parameter_figure, save

            for name, figure in zip(FIGURES, (output_figure, parameter_figure, bound_figure)):
                files.append(plan.install(save(figure(result), stage / name), out / name))
    summary = {"data": str(args.data), "basis": args.basis, "law": law.describe(), "status": result.status,
               "steps": result.T, "diverged_at": result.diverged_at,
               "final_estimate": {"theta": result.theta[-1].tolist(), "b": float(result.b[-1]),
                                  "D": float(result.D[-1]), "eps": float(result.eps[-1])},
               "updates": int(result.active.sum()), "files": [str(f) for f in files]}
    text = json.dumps(summary, indent=2)
    plan.done(*files, _outputs.write_text(out / "summary.json", text))
    if args.json:
        _outputs.write_text(args.json, text)
    fe = summary["final_estimate"]
    print(f"{name}: {result.status} with {law.describe()} on basis {basis.name!r}")
    print(f"  theta = {', '.join(f'{v:.4g}' for v in fe['theta'])}, b = {fe['b']:.4g}, D = {fe['D']:.4g}, "
          f"eps = {fe['eps']:.4g}; the estimate moved in {summary['updates']} of {result.T} steps")
    print(f"  wrote {', '.join(Path(f).name for f in files)}, summary.json to {out}")
    return 0
