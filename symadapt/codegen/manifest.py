"""The manifest of a generated directory: which files :func:`~symadapt.codegen.generate` wrote there.

``symadapt-manifest.json`` lists the names of the files generated into the directory (over
every call). A later call overwrites those files, and refuses to overwrite any other
existing file (a Makefile or README.md of your own, a ``main.c``) unless ``force=True``
(``symadapt codegen --force``).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from ..errors import ValidationError

#: the manifest's file name in the output directory
MANIFEST = "symadapt-manifest.json"


def listed(out: Path) -> set[str]:
    """The file names the manifest of ``out`` lists (empty without a readable manifest).

    Parameters
    ----------
    out : pathlib.Path
        The output directory.

    Returns
    -------
    set of str
        File names relative to ``out``.
    """
    try:
        data = json.loads((out / MANIFEST).read_text())
        files = data.get("files", []) if isinstance(data, dict) else []
        return {f for f in files if isinstance(f, str)}
    except (OSError, ValueError, UnicodeError):
        return set()


def check(out: Path, paths, force: bool) -> None:
    """Refuse to overwrite an existing file of ``paths`` the manifest does not list (unless ``force``).

    Parameters
    ----------
    out : pathlib.Path
        The output directory.
    paths : iterable of pathlib.Path
        The files about to be written (in ``out``).
    force : bool
        Overwrite anyway.

    Raises
    ------
    ValidationError
        ``out_dir``: a file to write exists and was not generated there (named).
    """
    if force:
        return
    ours = listed(out)
    foreign = sorted(p.name for p in paths if p.name not in ours and (p.exists() or p.is_symlink()))
    if foreign:
        raise ValidationError("out_dir", f"a directory without files of other origin (not in {MANIFEST}; pass "
                              "force=True, or --force, to overwrite them)", ", ".join(foreign))


def write(out: Path, paths) -> Path:
    """Add ``paths`` to the manifest of ``out`` (written atomically).

    Parameters
    ----------
    out : pathlib.Path
        The output directory.
    paths : iterable of pathlib.Path
        The files just written.

    Returns
    -------
    pathlib.Path
        The manifest.
    """
    names = sorted(listed(out) | {p.name for p in paths})
    target = out / MANIFEST
    fd, tmp = tempfile.mkstemp(prefix=".manifest.", dir=out)
    with os.fdopen(fd, "w") as fh:
        json.dump({"generator": "symadapt.codegen", "files": names}, fh, indent=1)
    os.replace(tmp, target)
    return target
