"""``symadapt codegen``: the update law (or the controller step) as embedded C."""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from .. import _outputs
from ..codegen import Precision, What, generate
from ..errors import ShapeError, SymadaptWarning, ValidationError
from ..growth import Condition, GrowthWarning, growth
from ..law import Variant
from ..registry import BASES, GAINS
from ._io import output_file


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``symadapt codegen`` to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory (required; created if missing)")
    parser.add_argument("--prefix", default="symadapt",
                        help="prefix of every C symbol, NAME_step, NAME_state, ... (default symadapt)")
    parser.add_argument("--precision", choices=[p.value for p in Precision], default="double",
                        help="floating-point type of the generated code (default double)")
    parser.add_argument("--what", choices=[w.value for w in What], default="update",
                        help="update: the law (15)-(24) on a given chi_{t-1}; controller: law + control (11), "
                        "with the basis phi inside (default update)")
    parser.add_argument("--d", type=int, default=None,
                        help="number of basis functions of the update law (default 1; with --what controller "
                        "the basis sets d)")
    parser.add_argument("--basis", default=None,
                        help=BASES.spellings().replace(", ", " | ").replace(" or ", " | ")
                        + " (--what controller only; default paper)")
    parser.add_argument("--gain", default=None,
                        help=GAINS.spellings().replace(", ", " | ").replace(" or ", " | ")
                        + " (gain policy (25); default avoid = avoid:1,0.1,1.9,0.5)")
    parser.add_argument("--variant", choices=[m.value for m in Variant], default=None,
                        help="law variant of (15) and (22)-(24) (default corrected)")
    parser.add_argument("--model", default=None, metavar="FILE",
                        help="a model file (docs/model_file.md): its basis and law, and with --what controller "
                        "the example simulates its plant from its initial estimate (then no --d, --basis, --gain, "
                        "--variant; default: none, the example runs the Section 5 plant or a linear stand-in)")
    parser.add_argument("--force", action="store_true",
                        help="overwrite existing files of the same names that were not generated there, and "
                        "generated files edited since (default: refuse the former, keep the latter; unchanged "
                        "files recorded in symadapt-manifest.json are overwritten)")
    parser.add_argument("--json", default=None, metavar="PATH",
                        help="also write a JSON summary (files, prefix, precision, d, law) here (default: none)")


def run(args: argparse.Namespace) -> int:
    """Run ``symadapt codegen`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments added by :func:`configure`.

    Returns
    -------
    int
        The exit code: 0 on success, 2 for a bad argument or input (one line on stderr),
        also for ``--basis`` with ``--what update``. Warnings (a (C2) basis) are one line on
        stderr each.
    """
    if args.json:
        output_file(args.json)
    model = None
    if args.model is not None:
        from ..model import load_model

        for option in ("--d", "--basis", "--gain", "--variant"):
            value = getattr(args, option.lstrip("-"))
            if value is not None:
                raise ValidationError(option, f"no {option} with --model (the model file gives it)", value)
        model = load_model(args.model)
    basis = BASES.parse(args.basis) if args.basis else None
    if basis is not None and What(args.what) is What.UPDATE:
        if args.d is not None and args.d != basis.d:
            raise ShapeError("d", f"d equal to the basis' d = {basis.d}", args.d)
        raise ValidationError("--basis", "no basis with --what update (the update law takes chi_{t-1} = "
                              "[phi(x_{t-1}), u_{t-1}] from the caller: give --d N, or --what controller for "
                              "the controller with phi inside)", args.basis)
    with warnings.catch_warnings(record=True) as notes:
        warnings.simplefilter("always", SymadaptWarning)
        if model is not None:
            code = generate(args.out, prefix=args.prefix, precision=Precision(args.precision),
                            what=What(args.what), model=model, force=args.force)
        else:
            code = generate(args.out, prefix=args.prefix, precision=Precision(args.precision),
                            what=What(args.what), d=args.d, basis=basis, gain=GAINS.parse(args.gain or "avoid"),
                            variant=Variant(args.variant or Variant.CORRECTED.value), force=args.force)
    for note in notes:  # other notices than the growth one, which is printed below every time
        if not issubclass(note.category, GrowthWarning):
            print(f"symadapt codegen: warning: {note.message}", file=sys.stderr)
    if code.basis is not None and What(args.what) is What.CONTROLLER:
        g = growth(code.basis)
        if g.condition is Condition.C2:  # one line; the generated example explains it too
            print(f"symadapt codegen: warning: basis {code.basis.name!r} is not (C1): {g.detail}; the paper's "
                  "stability result needs the sector bound (5) (the example says so)", file=sys.stderr)
    for path in code.files:
        if path not in code.kept:
            print(path)
    for path in code.kept:
        print(f"symadapt codegen: kept {path}: edited since it was generated (--force overwrites it)",
              file=sys.stderr)
    if args.json:
        summary = {"out_dir": str(code.out_dir), "files": [str(p) for p in code.files], "prefix": code.prefix,
                   "precision": code.precision.value, "what": code.what.value, "d": code.d, "N": code.N,
                   "law": repr(code.law), "step_function": f"{code.prefix}_step"}
        _outputs.write_text(args.json, json.dumps(summary, indent=2))  # a link there is replaced, not followed
    return 0
