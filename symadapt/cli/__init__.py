"""The ``symadapt`` command.

Each subcommand lives in its own module exposing ``configure(parser)`` (adds arguments)
and ``run(args) -> int`` (the exit code): :mod:`symadapt.cli.paper`,
:mod:`symadapt.cli.codegen`, :mod:`symadapt.cli.fmu`, :mod:`symadapt.cli.campaign` (``campaign`` and ``compare``),
:mod:`symadapt.cli.estimate`, :mod:`symadapt.cli.simulate`, ``proofs_checks.cli`` (``check``) and
``proofs_checks.cli_falsify`` (``falsify``). This module only dispatches (and answers ``--version``).
"""

from __future__ import annotations

import argparse
import importlib
import sys

# name -> (module, one-line help)
SUBCOMMANDS = {
    "paper": ("symadapt.cli.paper", "run the Section 5 example; write Figures 1-3, CSV and JSON"),
    "simulate": ("symadapt.cli.simulate", "run one scenario of a model file; write Figures 1-3, CSV and JSON"),
    "check": ("proofs_checks.cli", "prove or refute the paper's claims; print the report"),
    "falsify": ("proofs_checks.cli_falsify", "search the admissible disturbances for the worst run of a claim"),
    "codegen": ("symadapt.cli.codegen", "generate the update law (or controller step) as embedded C"),
    "fmu": ("symadapt.cli.fmu", "write the controller (or the plant) as an FMI 2.0 / 3.0 co-simulation FMU"),
    "campaign": ("symadapt.cli.campaign", "run a Monte Carlo campaign from a TOML config"),
    "compare": ("symadapt.cli.campaign", "compare every law and baseline on built-in scenarios"),
    "estimate": ("symadapt.cli.estimate", "run the estimator over recorded data (CSV); write estimates and figures"),
}


def _version() -> str:
    """The installed distribution's version (the package's ``__version__`` when not installed)."""
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("symadapt")
    except PackageNotFoundError:
        from .._version import __version__

        return __version__


def build_parser() -> argparse.ArgumentParser:
    """The ``symadapt`` argument parser with one subparser per entry of :data:`SUBCOMMANDS`.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = argparse.ArgumentParser(
        prog="symadapt",
        description="Singularity-free adaptive control of nonlinear discrete-time systems.")
    parser.add_argument("--version", action="version", version=f"symadapt {_version()}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:  # a subcommand whose optional dependency is absent
            p.set_defaults(_missing=str(exc))
            continue
        configure = getattr(mod, f"configure_{name}", None) or mod.configure
        configure(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """The ``symadapt`` command.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code of the subcommand (2 without one, and for an ordinary mistake: a
        typed symadapt error, a file that cannot be read or written, undecodable text;
        printed as one line on stderr, never a traceback; 130 when interrupted by Ctrl-C
        or SIGTERM, however often and whenever it arrives, :func:`symadapt._lifetime.interrupts`).
    """
    from .._lifetime import INTERRUPTED, interrupts

    command = "symadapt"
    with interrupts():  # SIGINT, SIGTERM: KeyboardInterrupt once, then ignored; the exit is bounded
        try:
            parser = build_parser()
            args = parser.parse_args(argv)
            if args.command is None:
                parser.print_help()
                return 2
            command = f"symadapt {args.command}"
            if getattr(args, "_missing", None):
                print(f"{command}: unavailable ({args._missing})", file=sys.stderr)
                return 2
            mod = importlib.import_module(args._module)
            run = getattr(mod, f"run_{args.command}", None) or mod.run
            return _run(run, args, command)
        except KeyboardInterrupt as exc:  # a subcommand may say what is kept (its message)
            print(f"{command}: interrupted" + (f"; {exc}" if str(exc) else ""), file=sys.stderr)
            return INTERRUPTED


def _run(run, args, command: str) -> int:
    """``run(args)``, an ordinary mistake turned into one line on stderr and exit status 2."""
    try:
        return int(run(args) or 0)
    except Exception as exc:  # an ordinary mistake: one line, exit 2 (a bug still shows its traceback)
        line = _one_line(exc)
        if line is None:
            raise
        print(f"{command}: {line}", file=sys.stderr)
        return 2


def _one_line(exc: BaseException) -> str | None:
    """The one-line message of an error caused by the input or the environment, else None."""
    from ..errors import SymadaptError

    if isinstance(exc, SymadaptError):
        text = str(exc)
    elif isinstance(exc, OSError):
        name = exc.filename if exc.filename is not None else ""
        text = f"{name}: {exc.strerror or exc}" if name else str(exc.strerror or exc)
    elif isinstance(exc, UnicodeError):
        text = f"expected UTF-8 text, received undecodable bytes ({exc})"
    elif isinstance(exc, MemoryError):
        text = "out of memory (reduce runs, steps or the sweeps)"
    else:
        return None
    lines = text.strip().splitlines() or [type(exc).__name__]
    return lines[0]


