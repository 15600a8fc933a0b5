"""What a run of :func:`~symadapt.codegen.generate` may overwrite in its directory.

``symadapt-manifest.json`` records each file generated into the directory with the SHA-256
of what was written (:mod:`symadapt._outputs`). A later run

- overwrites the files it generated there that are unchanged since;
- keeps a generated file you have edited since (it is not written; the run says so and
  ``kept`` of :class:`~symadapt.codegen.GeneratedCode` lists it), so your own ``main.c`` or
  ``Makefile`` survives a new law; ``force=True`` (``symadapt codegen --force``) overwrites it;
- refuses to overwrite any other existing file of the same name (a Makefile or README.md
  of your own, a symbolic link), unless ``force``.
"""

from __future__ import annotations

from pathlib import Path

from .._outputs import MANIFEST, Outputs, read_manifest

__all__ = ["MANIFEST", "listed", "plan"]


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
    found = read_manifest(out)
    return set(found[0]) if found else set()


def plan(out: Path, paths, force: bool) -> Outputs:
    """The files about to be generated into ``out``, checked: edited ones kept, foreign ones refused.

    Parameters
    ----------
    out : pathlib.Path
        The output directory (it exists).
    paths : iterable of pathlib.Path
        The files about to be written (in ``out``).
    force : bool
        Overwrite edited and foreign files.

    Returns
    -------
    symadapt._outputs.Outputs
        The plan: :attr:`~symadapt._outputs.Outputs.kept` lists the edited files kept,
        :meth:`~symadapt._outputs.Outputs.done` records what was written.

    Raises
    ------
    ValidationError
        ``out_dir``: a file to write exists and was not generated there (named).
    """
    outputs = Outputs(force=force, keep_edited=True)
    for p in paths:
        outputs.file(p, "out_dir")
    outputs.check()
    return outputs
