"""``symadapt check``: run the claim checks and print the report.

Exit code 0 when every claim for the corrected law is proved or holds and every expected
refutation of a printed form is found; 1 otherwise; 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from symadapt import Variant
from symadapt.cli._io import output_dir, output_file

from .registry import BY_ID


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
    from . import run_all
    from .report import format_row, format_table

    def progress(r, k, n):
        if not args.quiet:
            print(f"[{k:3d}/{n}] {format_row(r)}", file=sys.stderr, flush=True)

    for option, path in (("--json", args.json), ("--markdown", args.markdown)):
        if path:  # checked (its folder created) before any check runs
            output_dir(Path(path).parent, option)
            output_file(path, option)
    variants = tuple(args.variants) if args.variants else tuple(Variant)
    report = run_all(d=args.d, variants=variants, quick=args.quick, claims=args.claims, progress=progress,
                     jobs=args.jobs)
    print(format_table(report.results))
    print()
    print(report.errata_text())
    fails = report.failures()
    print(
        f"\n{len(report.results)} checks in {report.seconds:.1f} s: "
        f"{'PASS' if report.ok else f'FAIL ({len(fails)} not as expected)'}"
    )
    for r in fails:
        print(f"  not as expected: {r.claim} [{r.variant}, d={r.d}] expected {r.expected.value}, got {r.verdict.value}")
    if args.json:
        report.to_json(args.json)
    if args.markdown:
        report.to_markdown(args.markdown)
    return 0 if report.ok else 1
