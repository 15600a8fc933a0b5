"""Checks shared by the subcommands: argument types, output paths checked before any work, safe names.

Every check raises a :class:`~symadapt.errors.ValidationError` naming the option, so the
command prints one line and exits 2 (:func:`symadapt.cli.main`).
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

from .._outputs import Outputs
from ..errors import ValidationError

#: characters kept in a name used as a file or directory name (the rest become "_")
_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


def _integer(text: str, minimum: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, received {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected {what}, received {value}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1.

    Parameters
    ----------
    text : str
        The argument.

    Returns
    -------
    int
        The integer.

    Raises
    ------
    argparse.ArgumentTypeError
        Not an integer, or < 1.
    """
    return _integer(text, 1, "an integer >= 1")


def bounded_int(maximum: int):
    """An argparse type: an integer from 1 to ``maximum``.

    Parameters
    ----------
    maximum : int
        The largest value accepted.

    Returns
    -------
    callable
        ``str -> int``, raising ``argparse.ArgumentTypeError`` for anything else (a 20-digit
        number included: one line, no traceback).
    """
    def parse(text: str) -> int:
        value = _integer(text, 1, f"an integer from 1 to {maximum}")
        if value > maximum:
            raise argparse.ArgumentTypeError(f"expected an integer from 1 to {maximum}, received {value}")
        return value

    parse.__name__ = "integer"  # argparse names the type in its error
    return parse


def non_negative_int(text: str) -> int:
    """An argparse type: an integer >= 0.

    Parameters
    ----------
    text : str
        The argument.

    Returns
    -------
    int
        The integer.

    Raises
    ------
    argparse.ArgumentTypeError
        Not an integer, or negative.
    """
    return _integer(text, 0, "a non-negative integer")


def output_dir(path, option: str = "--out") -> Path:
    """``path`` as an output directory: created if missing, checked to be a writable directory.

    Parameters
    ----------
    path : str or os.PathLike
        The directory.
    option : str
        The option named in an error.

    Returns
    -------
    pathlib.Path
        The directory (it exists).

    Raises
    ------
    ValidationError
        It is a file, cannot be created, or is not writable.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValidationError(option, "a directory (it is an existing file)", str(out))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValidationError(option, "a directory that can be created", f"{out} ({exc.strerror or exc})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValidationError(option, "a writable directory", str(out))
    return out


def output_file(path, option: str = "--json") -> Path:
    """``path`` as an output file: not a directory, in an existing writable directory.

    Parameters
    ----------
    path : str or os.PathLike
        The file (it is not created here).
    option : str
        The option named in an error.

    Returns
    -------
    pathlib.Path
        The path.

    Raises
    ------
    ValidationError
        It is a directory, its directory does not exist or is not writable, or the file
        exists and is not writable.
    """
    out = Path(path)
    parent = out.parent if str(out.parent) else Path(".")
    if out.is_dir():
        raise ValidationError(option, "a file path (it is a directory)", str(out))
    if not parent.is_dir():
        raise ValidationError(option, "a file in an existing directory", str(out))
    if not os.access(parent, os.W_OK | os.X_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise ValidationError(option, "a writable file", str(out))
    return out


def force_arg(parser: argparse.ArgumentParser) -> None:
    """Add ``--force`` (overwrite files in the output directory that symadapt did not write, or that were edited).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        A subcommand's parser.
    """
    parser.add_argument("--force", action="store_true",
                        help="overwrite existing files of the output names that symadapt did not write there, or "
                        "that were changed since (default: refuse, before any work)")


def plan_outputs(out, names, *, force: bool, json=None, option: str = "--out") -> tuple[Outputs, Path]:
    """The output directory and the files a subcommand writes there, checked before any work.

    Parameters
    ----------
    out : str or os.PathLike
        The output directory (created if missing).
    names : iterable of str
        The file names written there.
    force : bool
        ``--force``: overwrite files of other origin.
    json : str or os.PathLike, optional
        ``--json PATH``: a file the user named (overwritten; a link there is replaced).
    option : str
        The option of the directory, named in an error.

    Returns
    -------
    (Outputs, pathlib.Path)
        The plan (:class:`symadapt._outputs.Outputs`) and the directory.

    Raises
    ------
    ValidationError
        The directory cannot be used, or a planned file exists that symadapt did not write
        there or that was changed since (all of them named), without ``force``.
    """
    plan = Outputs(force=force)
    directory = plan.directory(out, option)
    for name in names:
        plan.file(directory / name, option)
    if json is not None:
        plan.file(json, "--json", named=True)
    plan.check()
    return plan, directory


def safe_name(name: str, default: str = "campaign") -> str:
    """``name`` as a single, safe path component: letters, digits and ``._+-`` kept, the rest ``_``.

    Parameters
    ----------
    name : str
        A user-given name (a campaign's ``name``).
    default : str
        Used when nothing is left (an empty name, ``".."``).

    Returns
    -------
    str
        A name without separators, not starting with a dot, at most 100 characters.

    Examples
    --------
    >>> safe_name("../../escaped")
    'escaped'
    >>> safe_name("my run (v2)")
    'my_run_v2'
    """
    text = _UNSAFE.sub("_", str(name)).strip("._-")[:100]
    return text or default


def inside(root, path) -> Path:
    """``path``, checked to resolve inside the directory ``root``.

    Parameters
    ----------
    root : str or os.PathLike
        The output directory.
    path : str or os.PathLike
        A path about to be written.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValidationError
        ``path`` resolves outside ``root`` (through ``..`` or a symbolic link).
    """
    base, target = Path(root).resolve(), Path(path).resolve()
    if target != base and base not in target.parents:
        raise ValidationError("--out", f"files written inside {base}", str(target))
    return Path(path)
