"""``symadapt check``: run the claim checks and print the report.

Exit code 0 when every claim for the corrected law is proved or holds and every expected
refutation of a printed form is found; 1 otherwise; 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from symadapt import Variant
from symadapt.cli._io import output_dir, output_file

from . import _limits, _prover
from .claims import BY_ID


def _ds(text: str) -> tuple[int, ...]:
    try:
        out = tuple(int(t) for t in text.split(",") if t.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"--d: expected a comma list of integers >= 1, received {text!r}") from None
    if not out or any(k < 1 for k in out):
        raise argparse.ArgumentTypeError(f"--d: expected a comma list of integers >= 1, received {text!r}")
    return out


def _variant(text: str) -> Variant:
    for v in Variant:
        if text in (v.value, v.name.lower(), v.name):
            return v
    raise argparse.ArgumentTypeError(
        f"--variant: expected one of {', '.join(v.value for v in Variant)}, received {text!r}"
    )


def _jobs(text: str) -> int:
    try:
        out = int(text)
    except ValueError:
        out = 0
    if out < 1:
        raise argparse.ArgumentTypeError(f"--jobs: expected an integer >= 1, received {text!r}")
    return out


def _positive(option: str, kind):
    def parse(text: str):
        try:
            out = kind(text)
        except ValueError:
            out = 0
        if not out > 0:
            raise argparse.ArgumentTypeError(f"{option}: expected a positive {kind.__name__}, received {text!r}")
        return out

    return parse


def _claim(text: str) -> str:
    if text not in BY_ID:
        raise argparse.ArgumentTypeError(f"--claim: expected one of {', '.join(BY_ID)}, received {text!r}")
    return text


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``symadapt check`` to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser

    Returns
    -------
    None
    """
    parser.add_argument(
        "--d",
        type=_ds,
        default=(1, 2, 3),
        metavar="1,2,3",
        help="dimensions d for the per-step (SMT) claims (default 1,2,3)",
    )
    parser.add_argument(
        "--variant",
        type=_variant,
        action="append",
        dest="variants",
        metavar="VARIANT",
        help="law variant(s): " + ", ".join(v.value for v in Variant) + " (default: all)",
    )
    parser.add_argument(
        "--claim",
        type=_claim,
        action="append",
        dest="claims",
        metavar="ID",
        help="only these claim ids (repeatable): " + ", ".join(BY_ID) + " (default: every claim)",
    )
    parser.add_argument("--json", metavar="PATH", help="write the report as JSON (default: none)")
    parser.add_argument("--markdown", metavar="PATH", help="write the report as a Markdown table (default: none)")
    parser.add_argument("--quick", action="store_true",
                        help="shorter trajectories and Monte Carlo runs (default: full length)")
    parser.add_argument("--jobs", type=_jobs, default=None, metavar="N",
                        help="worker processes the checks are spread over (default: every core; 1: in this process)")
    parser.add_argument("--quiet", action="store_true", help="no per-claim progress lines (default: shown)")
    parser.add_argument("--rlimit", type=_positive("--rlimit", int), default=None, metavar="N",
                        help="z3 resource limit per query (deterministic: the same verdict at any load; default "
                        f"{_limits.rlimit(_prover.QUERY_TIMEOUT_MS)}; a query's first, quick tries get at most "
                        f"{_limits.rlimit(_prover.FIRST_TRY_MS)})")
    parser.add_argument("--timeout", type=_positive("--timeout", float), default=None, metavar="S",
                        help="wall-clock guard per z3 query, seconds (only against a hang; default "
                        f"{_limits.WALL_GUARD_S:g})")
    parser.add_argument("--model", default=None, metavar="FILE",
                        help="a model file (docs/model_file.md): the claims about its law at its d and variant, "
                        "sector-5 and controller-11 on its basis; the claims about the Section 5 example are listed "
                        "as not applying (then no --d, --variant; default: the paper's law)")
    parser.add_argument("--no-cache", action="store_true",
                        help="check every claim afresh, neither reading nor writing the proof cache (default: a "
                             "check of the same claim, law graph, code and solvers is answered from the cache)")


#: the claims ``check --model`` decides on the model's own plant (after the rows of its law)
def _model_law(path: str, d: int, variant=None):
    """The law of the model file ``path``, at its own d (the rows for every d start from it; picklable
    for the worker processes: the file is read there)."""
    from symadapt.model import load_model

    return load_model(path).law


def _model_run(args: argparse.Namespace):
    """d, variants, laws, claims and the claims left out (with why) of ``check --model``."""
    from functools import partial

    from symadapt.errors import ValidationError
    from symadapt.model import load_model

    from .claims import CLAIMS, SECTION5_ONLY

    for option, given in (("--d", args.d != (1, 2, 3)), ("--variant", bool(args.variants))):
        if given:
            raise ValidationError(option, f"no {option} with --model (the model's law gives it)",
                                  " ".join(map(str, args.d)) if option == "--d" else [v.value for v in args.variants])
    model = load_model(args.model)
    variant = getattr(model.law, "variant", None)
    if not isinstance(variant, Variant):
        raise ValidationError("--model", "a model whose law is the paper's (kind adaptive or paper: the claims are "
                              "about (15)-(25))", type(model.law).__name__)
    about_law = [c.id for c in CLAIMS if c.per_d or c.id.endswith("-any")]
    wanted = about_law if args.claims is None else [c for c in args.claims if c in about_law]
    why = "about the Section 5 example's runs or law (d = 1); on the model, theorem-1 checks the trajectories"
    skipped = [(c.id, why) for c in CLAIMS if c.id in SECTION5_ONLY and (args.claims is None or c.id in args.claims)]
    return (model.d,), (variant,), partial(_model_law, str(args.model)), wanted, skipped


def run(args: argparse.Namespace) -> int:
    """Run the checks, print the table and the errata, write the requested files.

    Parameters
    ----------
    args : argparse.Namespace
        As parsed with the options of :func:`configure`.

    Returns
    -------
    int
        The exit code: 0 when every result is as expected, else 1 (2, from :func:`symadapt.cli.main`, for
        a --json or --markdown path that cannot be written: checked before any check runs).
    """
    from . import ProofCache, run_all
    from .report import format_row, format_table

    def progress(r, k, n):
        if not args.quiet:
            print(f"[{k:3d}/{n}] {format_row(r)}", file=sys.stderr, flush=True)

    for option, path in (("--json", args.json), ("--markdown", args.markdown)):
        if path:  # checked (its folder created) before any check runs
            output_dir(Path(path).parent, option)
            output_file(path, option)
    variants = tuple(args.variants) if args.variants else tuple(Variant)
    model_run = _model_run(args) if args.model is not None else None
    if model_run is not None:
        ds, variants, laws, claims, skipped = model_run
    else:
        ds, laws, claims, skipped = args.d, None, args.claims, []
    if args.timeout is not None:
        os.environ["SYMADAPT_Z3_WALL_S"] = repr(args.timeout)  # read by every worker's queries
    budget = None if args.rlimit is None else max(1, -(-args.rlimit // _limits.RLIMIT_PER_MS))
    cache = None if args.no_cache else ProofCache()
    report = run_all(d=ds, variants=variants, quick=args.quick, claims=claims, progress=progress,
                     jobs=args.jobs, timeout_ms=budget, cache=cache, laws=laws,
                     extra_bases=model_run is None, baselines=model_run is None)
    if model_run is not None:
        from symadapt.model import load_model

        from .on_model import model_rows

        for row in model_rows(load_model(args.model), claims=args.claims, quick=args.quick, timeout_ms=budget):
            report.results.append(row)
            report.seconds += row.seconds
    print(format_table(report.results))
    print()
    print(report.errata_text())
    fails = report.failures()
    print(
        f"\n{len(report.results)} checks in {report.seconds:.1f} s: "
        f"{'PASS' if report.ok else f'FAIL ({len(fails)} not as expected)'}"
    )
    if cache is not None and report.cached:
        print(f"{report.cached} of {len(report.results)} answered from the proof cache ({cache.directory}; "
              "--no-cache checks afresh)")
    for cid, why in skipped:
        print(f"  does not apply to the model: {cid} ({why})")
    for r in fails:
        print(f"  not as expected: {r.claim} [{r.variant}, d={r.d}] expected {r.expected.value}, got {r.verdict.value}")
    if args.json:
        report.to_json(args.json)
    if args.markdown:
        report.to_markdown(args.markdown)
    return 0 if report.ok else 1
