"""``symadapt falsify``: search the admissible disturbances for the worst run (:func:`proofs_checks.falsify`).

Prints the worst value found (re-simulated), where, and whether the claim the objective
tests was broken. Exit code 0 when no violation was found, 1 when one was, 2 for bad
arguments (one line on stderr).
"""

from __future__ import annotations

import argparse

from symadapt import Variant
from symadapt.cli._io import output_file
from symadapt.errors import ValidationError

from .falsifier import CAPS
from .objectives import BUILT_IN, OBJECTIVES


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``symadapt falsify`` to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser

    Returns
    -------
    None
    """
    parser.add_argument("--objective", choices=OBJECTIVES, default="v-increase",
                        help="what to make worst: " + "; ".join(f"{o.name}: {o.statement}" for o in BUILT_IN)
                        + " (default v-increase)")
    parser.add_argument("--model", default=None, metavar="FILE",
                        help="a model file (docs/model_file.md): search on its plant, law, initial estimate, past "
                        "outputs, bounds and signals (then none of --variant, --gain, --b, --b0, --theta0, --G, --eps, "
                        "--D; default: the Section 5 plant)")
    parser.add_argument("--variant", choices=[v.value for v in Variant], default=None,
                        help="law variant (default: corrected)")
    parser.add_argument("--gain", default=None,
                        help="gain policy (25): avoid, avoid:NOMINAL,GMIN,GMAX,RHO or fixed:GAMMA (default avoid)")
    parser.add_argument("--b", type=float, default=None, help="true plant gain b (default 4, Section 5)")
    parser.add_argument("--b0", type=float, default=None, help="initial estimate of b (default 0.5, Section 5)")
    parser.add_argument("--theta0", type=float, default=None, help="initial estimate of theta (default 1.5)")
    parser.add_argument("--box", type=float, default=0.0,
                        help="half-width of a box of initial theta_0, b_0 searched too (default 0: fixed)")
    parser.add_argument("--G", type=float, default=None, help="amplitude of g_t = |G sin(0.6 t)| (default 1)")
    parser.add_argument("--eps", type=float, default=None, help="bound of |v_t| (default 0.5)")
    parser.add_argument("--D", type=float, default=None, help="bound of |Delta_t| / g_t (default 1)")
    parser.add_argument("--steps", type=int, default=30, help="horizon T (default 30)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the Monte Carlo sample (default 0)")
    parser.add_argument("--samples", type=int, default=256, help="Monte Carlo runs (default 256)")
    parser.add_argument("--starts", type=int, default=4, help="starts optimized by IPOPT (default 4)")
    parser.add_argument("--caps", default=",".join(str(c) for c in CAPS),
                        help=f"IPOPT iteration caps, warm-started in turn (default {','.join(str(c) for c in CAPS)})")
    parser.add_argument("--json", metavar="PATH", default=None,
                        help="write worst, violation, trajectory, seconds (and the settings) as JSON (default: none)")
    parser.add_argument("--quiet", action="store_true", help="no progress line (default: shown on stderr)")


def run(args: argparse.Namespace) -> int:
    """Run the search and print its result.

    Parameters
    ----------
    args : argparse.Namespace
        As parsed with the options of :func:`configure`.

    Returns
    -------
    int
        0 when no violation was found, 1 when one was, 2 for a bad argument.
    """
    from .falsifier import falsify

    try:
        caps = tuple(int(c) for c in str(args.caps).split(",") if c.strip())
    except ValueError:
        raise ValidationError("--caps", "a comma list of integers >= 1", repr(args.caps)) from None
    plant_options = {"--variant": args.variant, "--gain": args.gain, "--b": args.b, "--b0": args.b0,
                     "--theta0": args.theta0, "--G": args.G, "--eps": args.eps, "--D": args.D}
    if args.json:
        output_file(args.json)  # before the search
    common = dict(box=args.box, steps=args.steps, seed=args.seed, samples=args.samples, starts=args.starts,
                  caps=caps, progress=not args.quiet)
    if args.model is not None:
        from symadapt.model import load_model

        given = [k for k, v in plant_options.items() if v is not None]
        if given:
            raise ValidationError(given[0], f"no {given[0]} with --model (the model file gives it)",
                                  plant_options[given[0]])
        result = falsify(args.objective, model=load_model(args.model), **common)
    else:  # the options given; falsify's own defaults (the Section 5 setting) for the others
        given = {option.lstrip("-"): value for option, value in plant_options.items() if value is not None}
        result = falsify(args.objective, **given, **common)
    s = result.settings
    where = f"model {s['model']} (basis {s['basis']}), " if s.get("model") else ""
    print(f"falsify {result.objective}: {where}variant {s['variant']}, gain {s['gain']}, b = {s['b']:g}, "
          f"b0 = {s['b0']:g}, G = {s['G']:g}, T = {s['steps']}, seed {s['seed']}")
    print(f"  claim tested: {result.claim}")
    print(f"  worst (re-simulated): {result.worst:.6g} at t = {result.t} (best Monte Carlo run: {result.mc_best:.6g})")
    print(f"  {'VIOLATED' if result.violation else 'no violation found'} (margin {result.margin:.3g}); "
          f"{result.trajectory.status}; {len(result.starts)} IPOPT runs; {result.seconds:.2f} s")
    if args.json:
        result.to_json(args.json)
    return 1 if result.violation else 0
