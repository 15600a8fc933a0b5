"""``symadapt fmu``: the controller (or the plant) as an FMI 2.0 / 3.0 co-simulation FMU."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

from ..codegen import FmiVersion, FmuPart, Units, fmu
from ..errors import SymadaptWarning, ValidationError
from ..law import Variant
from ..plant import Plant
from ..registry import BASES, GAINS
from ._io import output_file


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``symadapt fmu`` to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--out", required=True, metavar="FILE", help="the .fmu file to write (required)")
    parser.add_argument("--what", choices=[p.value for p in FmuPart], default="controller",
                        help="controller: the law (15)-(24) and the control (11); plant: the plant (3) "
                        "(default controller)")
    parser.add_argument("--fmi", choices=["3", "2"], default="3", help="FMI version (default 3: FMI 3.0)")
    parser.add_argument("--prefix", default=None,
                        help="the modelIdentifier, a C prefix (default symadapt_ctrl / symadapt_plant)")
    parser.add_argument("--basis", default=None,
                        help=BASES.spellings().replace(", ", " | ").replace(" or ", " | ") + " (default paper)")
    parser.add_argument("--gain", default=None,
                        help=GAINS.spellings().replace(", ", " | ").replace(" or ", " | ")
                        + " (controller: gain policy (25); default avoid = avoid:1,0.1,1.9,0.5)")
    parser.add_argument("--variant", choices=[m.value for m in Variant], default=None,
                        help="controller: law variant of (15) and (22)-(24) (default corrected)")
    parser.add_argument("--initial", default=None, metavar="LIST",
                        help="controller: start values of the initial estimate theta_1,..,theta_d,b,D,eps "
                        "(default 1.5,0.5,0,0 for the paper basis, else theta = 0, b = 1, D = eps = 0)")
    parser.add_argument("--x0", default=None, metavar="LIST",
                        help="past outputs y_0,y_{-1},..,y_{1-N} (start values of the parameters; default zeros)")
    parser.add_argument("--theta", default=None, metavar="LIST",
                        help="plant: the true theta_1,..,theta_d (with --b; default the Section 5 plant)")
    parser.add_argument("--model", default=None, metavar="FILE",
                        help="a model file (docs/model_file.md): the controller of its basis, law, initial estimate "
                        "and past outputs, or its plant (then none of --basis, --gain, --variant, --initial, --x0, "
                        "--theta, --b; default: none)")
    parser.add_argument("--b", type=float, default=None,
                        help="plant: the true control gain b != 0 (with --theta; default the Section 5 plant)")
    parser.add_argument("--y-unit", default="1", help="unit of y in modelDescription.xml (default 1)")
    parser.add_argument("--u-unit", default="1", help="unit of u in modelDescription.xml (default 1)")
    parser.add_argument("--force", action="store_true",
                        help="overwrite an existing file symadapt did not write (default: refuse)")
    parser.add_argument("--json", default=None, metavar="PATH",
                        help="also write a JSON summary (file, variables, binary, size) here (default: none)")


def _floats(text: str | None, option: str):
    """A comma-separated list of numbers, or None."""
    if text is None:
        return None
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise ValidationError(option, "a comma-separated list of numbers", text) from None


def _from_file(args: argparse.Namespace, part: FmuPart) -> dict:
    """The keyword arguments of :func:`symadapt.codegen.fmu` from ``--model``, refusing the options it gives."""
    from ..model import load_model

    given = [opt for opt in ("--basis", "--gain", "--variant", "--initial", "--x0", "--theta", "--b")
             if getattr(args, opt.lstrip("-").replace("-", "_")) is not None]
    if given:
        raise ValidationError(given[0], f"no {given[0]} with --model (the model file gives it)",
                              getattr(args, given[0].lstrip("-").replace("-", "_")))
    model = load_model(args.model)
    x0 = None if model.x0 is None else list(model.x0)
    if part is FmuPart.CONTROLLER:
        return dict(basis=model.plant.basis, law=model.law, initial=list(model.initial), x0=x0)
    return dict(plant=model.plant, x0=x0)


def _model(args: argparse.Namespace, part: FmuPart) -> dict:
    """The keyword arguments of :func:`symadapt.codegen.fmu` from the command line (basis, law, plant, x0)."""
    if args.model is not None:
        return _from_file(args, part)
    basis = BASES.parse(args.basis) if args.basis else None
    pieces = dict(basis=basis, x0=_floats(args.x0, "--x0"))
    theta = _floats(args.theta, "--theta")
    if part is FmuPart.CONTROLLER:
        for option, value in (("--theta", args.theta), ("--b", args.b)):
            if value is not None:
                raise ValidationError(option, f"no {option} for the controller FMU (it is the plant's)", value)
        pieces.update(gain=GAINS.parse(args.gain or "avoid"), variant=Variant(args.variant or "corrected"),
                      initial=_floats(args.initial, "--initial"))
        return pieces
    for option, value in (("--initial", args.initial), ("--gain", args.gain), ("--variant", args.variant)):
        if value is not None:
            raise ValidationError(option, f"no {option} for the plant FMU (it is the controller's)", value)
    if (theta is None) != (args.b is None):
        option, other = ("--theta", "--b") if theta is not None else ("--b", "--theta")
        raise ValidationError(option, f"no {option} without {other} (the plant is theta and b)",
                              args.theta if theta is not None else args.b)
    if theta is None:
        if basis is not None and basis.name != "paper":
            raise ValidationError("--theta", f"--theta and --b for a plant of basis {args.basis!r} (the default "
                                  "plant is the Section 5 one, of the paper basis)", None)
        return pieces
    plant_basis = basis if basis is not None else BASES.parse("paper")
    pieces.update(plant=Plant(theta=theta, b=args.b, basis=plant_basis), basis=None)
    return pieces


def run(args: argparse.Namespace) -> int:
    """Run ``symadapt fmu`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments added by :func:`configure`.

    Returns
    -------
    int
        0 on success; 2 for a bad argument (one line on stderr, raised to
        :func:`symadapt.cli.main`). Warnings (a (C2) basis, no C compiler) are one line each.
    """
    if args.json:
        output_file(args.json)
    part = FmuPart(args.what)
    with warnings.catch_warnings(record=True) as notes:
        warnings.simplefilter("always", SymadaptWarning)
        made = fmu(args.out, part=part, fmi=FmiVersion.FMI3 if args.fmi == "3" else FmiVersion.FMI2,
                   identifier=args.prefix, units=Units(y=args.y_unit, u=args.u_unit), force=args.force,
                   **_model(args, part))
    for note in notes:  # one line each
        line = str(note.message).strip().splitlines() or [note.category.__name__]
        print(f"symadapt fmu: warning: {line[0]}", file=sys.stderr)
    print(made.path)
    if args.json:
        summary = {"path": str(made.path), "part": made.part.value, "fmi": made.fmi.value,
                   "identifier": made.identifier, "binary": made.binary, "size": made.size, "files": list(made.files),
                   "variables": [{"name": v.name, "valueReference": v.vr, "causality": v.causality.value,
                                  "unit": v.unit, "description": v.description} for v in made.variables]}
        Path(args.json).write_text(json.dumps(summary, indent=2))
    return 0
