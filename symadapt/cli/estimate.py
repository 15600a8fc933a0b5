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
import warnings
from pathlib import Path

import numpy as np

from .. import _outputs
from ..errors import ValidationError
from ..offline import InitialEstimateWarning, estimate_offline, first_estimate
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
    parser.add_argument("--model", default=None, metavar="FILE",
                        help="a model file (docs/model_file.md): its basis, law, initial estimate and past outputs "
                        "(then no --basis, --law, --initial, --eps-bound, --D-bound; --x0 replaces the model's; "
                        "default: none)")
    parser.add_argument("--basis", default=None,
                        help=BASES.spellings().replace(", ", " | ").replace(" or ", " | ") + " (default paper)")
    parser.add_argument("--law", default=None, metavar="LAW[:OPTIONS]",
                        help="the estimator: " + ", ".join(_estimators()) + "; options as in a campaign, "
                        "positional or name=value, e.g. rls:0.98 or paper:nominal=1.5 (default paper)")
    parser.add_argument("--initial", default=None, metavar="THETA...,B,D,EPS",
                        help="initial estimate [theta_1..theta_d, b, D, eps], comma separated; b_0 needs the sign "
                        "of the true b (default: least squares on the first 10 (d + 1), at least 20, samples with "
                        "D = eps = 0; theta = 0, b = 1 with a warning when they do not determine it; a given b_0 "
                        "of the sign opposite to that fit is warned about)")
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

    The file is read as UTF-8 (a byte order mark before the header is accepted), one line at
    a time: at most :data:`MAX_LINE` characters a line, :data:`MAX_FIELD` a field and
    :data:`MAX_ROWS` data rows, so that a damaged or huge file gives one line, not gigabytes
    read into memory. Only the named columns are kept.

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
        columns it has), a value is not a number (naming column and row), or the file is
        not CSV within the limits above (naming the line).
    """
    path = Path(path)
    if not path.is_file():
        raise ValidationError("DATA.csv", "an existing CSV file", str(path))
    constants = {k: float(c) for k, c in names.items() if re.fullmatch(_NUMBER, c)}
    with path.open(newline="", encoding="utf-8-sig") as fh:
        rows = _rows(fh, path)
        header = next(rows, None)
        if header is None:
            raise ValidationError("DATA.csv", "a header row naming the columns", "an empty file")
        header = [h.strip() for h in header]
        wanted = {}
        for key, col in names.items():
            if key in constants:
                continue
            if col not in header:
                raise ValidationError(f"--{key}", f"a column of {path.name} ({', '.join(header)})", col)
            wanted[key] = (col, header.index(col))
        values: dict[str, list[float]] = {key: [] for key in wanted}
        count = 0
        for i, row in enumerate(rows, start=2):
            count += 1
            for key, (col, j) in wanted.items():
                try:
                    values[key].append(float(row[j]))
                except (ValueError, IndexError):
                    raise ValidationError(f"--{key}", f"numbers in column {col!r}",
                                          f"{row[j] if j < len(row) else 'nothing'!r} in line {i}") from None
    out = {key: np.array(v) for key, v in values.items()}
    out.update({key: np.full(count, value) for key, value in constants.items()})
    return {key: out[key] for key in names}


#: a number given in place of a column name (a constant column)
_NUMBER = r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
#: the longest line of a data file, in characters
MAX_LINE = 1 << 20
#: the longest field of a data file, in characters
MAX_FIELD = 1 << 16
#: the most data rows of a data file (10**7 steps: 80 MB a column)
MAX_ROWS = 10_000_000


def _rows(fh, path: Path):
    """The rows of the CSV file ``fh``, read one bounded line at a time (ValidationError naming the line)."""
    def lines():
        number = 0
        while True:
            line = fh.readline(MAX_LINE + 1)
            if not line:
                return
            number += 1
            if len(line) > MAX_LINE:
                raise ValidationError("DATA.csv", f"lines of at most {MAX_LINE} characters",
                                      f"a longer line {number} in {path.name}")
            if number > MAX_ROWS + 1:
                raise ValidationError("DATA.csv", f"at most {MAX_ROWS} data rows", f"more in {path.name}")
            yield line

    source = lines()
    reader = csv.reader(source)
    old = csv.field_size_limit(MAX_FIELD)
    try:
        while True:
            try:
                row = next(reader)
            except StopIteration:
                return
            except csv.Error as exc:
                raise ValidationError("DATA.csv", f"a CSV file (fields of at most {MAX_FIELD} characters)",
                                      f"{path.name} at line {reader.line_num} ({exc})") from None
            csv.field_size_limit(old)
            yield row
            csv.field_size_limit(MAX_FIELD)
    finally:
        csv.field_size_limit(old)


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


def _model(args: argparse.Namespace):
    """The model of ``--model``, refusing the options it gives."""
    from ..model import load_model

    given = [opt for opt, value in (("--basis", args.basis), ("--law", args.law), ("--initial", args.initial),
                                    ("--eps-bound", args.eps_bound), ("--D-bound", args.D_bound))
             if value is not None]
    if given:
        raise ValidationError(given[0], "no " + given[0] + " with --model (the model file gives it)",
                              getattr(args, given[0].lstrip("-").replace("-", "_")))
    return load_model(args.model)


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
    names = ["estimates.csv", "summary.json"] + ([] if args.no_plots else list(FIGURES))
    plan, out = plan_outputs(args.out, names, force=getattr(args, "force", False),
                             json=args.json)  # checked before the computation
    model = _model(args) if args.model is not None else None
    basis = model.plant.basis if model is not None else BASES.parse(args.basis or "paper")
    data = read_columns(args.data, {"y": args.y, "u": args.u, "g": args.g})
    x0 = _numbers(args.x0, "--x0")
    if model is not None and x0 is None:
        x0 = model.x0
    given = list(model.initial) if model is not None else _numbers(args.initial, "--initial")
    with warnings.catch_warnings(record=True) as caught:  # a given b_0 of the fit's other sign: warned
        warnings.simplefilter("always", InitialEstimateWarning)
        fit = first_estimate(basis, data["y"], data["u"], given, x0=x0)
    initial = fit.estimate.tolist()
    source = (f"the model file {args.model}" if model is not None else
              "given (--initial)" if given is not None else
              f"least squares on the first {fit.samples} samples" if fit.informative else
              f"theta = 0, b = 1 ({fit.reason})")
    if model is not None:
        law = model.law
    else:
        ctx = LawContext(d=basis.d, plant=None, initial=np.array(initial), eps_bound=args.eps_bound,
                         D_bound=args.D_bound, setpoint=0.0)
        law = parse_law(args.law or "paper", ctx)
    name = args.name or Path(args.data).stem
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InitialEstimateWarning)  # said above, once
        result = estimate_offline(basis, law, data["y"], data["u"], data["g"], initial, x0=x0, name=name)
    for w in caught:  # after every argument and the data were accepted
        print(f"symadapt estimate: warning: {w.message}", file=sys.stderr)
    with plan.staged(out) as stage:  # written there, then moved into place: a link at a name is replaced
        files = [plan.install(result.to_csv(stage / "estimates.csv"), out / "estimates.csv")]
        if not args.no_plots:
            from ..plotting import bound_figure, output_figure, parameter_figure, save

            for file, figure in zip(FIGURES, (output_figure, parameter_figure, bound_figure)):
                files.append(plan.install(save(figure(result), stage / file), out / file))
    summary = {"data": str(args.data), "basis": basis.name if args.model else (args.basis or "paper"),
               "law": law.describe(), "status": result.status,
               "steps": result.T, "diverged_at": result.diverged_at,
               "initial": {"estimate": [float(v) for v in initial], "source": source},
               "final_estimate": {"theta": result.theta[-1].tolist(), "b": float(result.b[-1]),
                                  "D": float(result.D[-1]), "eps": float(result.eps[-1])},
               "updates": int(result.active.sum()), "files": [str(f) for f in files]}
    text = json.dumps(summary, indent=2)
    plan.done(*files, _outputs.write_text(out / "summary.json", text))
    if args.json:
        _outputs.write_text(args.json, text)
    fe = summary["final_estimate"]
    print(f"{name}: {result.status} with {law.describe()} on basis {basis.name!r}")
    print(f"  initial estimate: {', '.join(f'{v:.4g}' for v in initial)} ({source})")
    print(f"  theta = {', '.join(f'{v:.4g}' for v in fe['theta'])}, b = {fe['b']:.4g}, D = {fe['D']:.4g}, "
          f"eps = {fe['eps']:.4g}; the estimate moved in {summary['updates']} of {result.T} steps")
    print(f"  wrote {', '.join(Path(f).name for f in files)}, summary.json to {out}")
    return 0
