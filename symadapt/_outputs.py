"""Output files: planned and checked before any work, written without following links, recorded with their hashes.

A command plans every file it will write (:class:`Outputs`) before it computes anything,
and :meth:`Outputs.check` refuses the plan when a planned path holds a file that the user
did not get from symadapt. Which files are symadapt's is recorded in
``symadapt-manifest.json`` of each directory written to (name -> SHA-256 of the content
symadapt wrote; :func:`read_manifest`). A planned file that exists is

- **ours** when the manifest lists it with the SHA-256 of its present content (or without
  a hash, as earlier versions wrote it): it is overwritten;
- **edited** when the manifest lists it but its content has changed since: refused, or,
  for a :class:`Outputs` made with ``keep_edited=True`` (``symadapt codegen``), kept and
  not written (:attr:`Outputs.kept`);
- **foreign** otherwise (not listed, a symbolic link, not a regular file): refused.

``force`` overwrites edited and foreign files alike. A file the user named itself (``--json
PATH``, :meth:`Outputs.file` with ``named=True``) is overwritten without that check and not
recorded. Every file is written through a temporary file in its directory and
``os.replace`` (:func:`atomic_open`), or drawn by a library function into a private staging
folder inside the output directory and moved into place from there
(:meth:`Outputs.staged`, :meth:`Outputs.install`): a symbolic link at the path is replaced,
never followed, and a reader never sees half a file. A subdirectory symadapt creates below
an output directory (a campaign's ``tasks``) must not be a symbolic link nor resolve
outside it, and is recorded in the manifest as soon as it is created
(:meth:`Outputs.subdirectory`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import stat
import tempfile
from pathlib import Path

from . import _lifetime
from .errors import ValidationError

#: the manifest's file name in every directory symadapt writes to
MANIFEST = "symadapt-manifest.json"
_GENERATOR = "symadapt"


def sha256(path) -> str:
    """The SHA-256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_manifest(directory) -> tuple[dict, set] | None:
    """The files (name -> SHA-256, or None when unknown) and subdirectories symadapt recorded in ``directory``.

    Parameters
    ----------
    directory : str or os.PathLike
        The directory.

    Returns
    -------
    (dict, set) or None
        Empty when there is no manifest; None when ``symadapt-manifest.json`` exists but is
        not one (a link, not JSON, another program's file): it is then foreign itself.
    """
    path = Path(directory) / MANIFEST
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return {}, set()
    except OSError:
        return None
    if not stat.S_ISREG(st.st_mode):
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeError):
        return None
    if not isinstance(doc, dict) or not str(doc.get("generator", "")).startswith(_GENERATOR):
        return None
    files = doc.get("files", {})
    if isinstance(files, list):  # earlier versions: names only
        files = {f: None for f in files if isinstance(f, str)}
    if not isinstance(files, dict):
        return None
    files = {k: v if isinstance(v, str) else None for k, v in files.items() if isinstance(k, str)}
    dirs = {d for d in doc.get("directories", []) if isinstance(d, str)} if isinstance(doc.get("directories"), list) \
        else set()
    return files, dirs


def record(directory, files: dict | None = None, dirs=()) -> Path:
    """Add ``files`` (name -> SHA-256) and ``dirs`` to the manifest of ``directory`` (written atomically).

    Parameters
    ----------
    directory : str or os.PathLike
        The directory.
    files : dict, optional
        File names in ``directory`` and the SHA-256 of what was written.
    dirs : iterable of str
        Names of subdirectories symadapt created there.

    Returns
    -------
    pathlib.Path
        The manifest.
    """
    old = read_manifest(directory) or ({}, set())
    merged, subdirs = {**old[0], **(files or {})}, sorted(old[1] | set(dirs))
    doc = {"generator": f"{_GENERATOR}.outputs", "files": dict(sorted(merged.items()))}
    if subdirs:
        doc["directories"] = subdirs
    target = Path(directory) / MANIFEST
    with atomic_open(target) as fh:
        json.dump(doc, fh, indent=1)
    return target


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", *, encoding: str | None = "utf-8", newline: str | None = None):
    """Open ``path`` for writing as a temporary file beside it, moved into place when the block succeeds.

    A symbolic link at ``path`` is replaced by the file, never followed; if the block
    fails (or the process ends) the temporary file is removed and ``path`` is unchanged.

    Parameters
    ----------
    path : str or os.PathLike
        The destination (its directory must exist).
    mode : str
        ``"w"`` (text) or ``"wb"``.
    encoding, newline : str, optional
        As for :func:`open` (text mode).

    Yields
    ------
    file object
        The temporary file.

    Raises
    ------
    IsADirectoryError
        ``path`` is a directory.
    """
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        raise IsADirectoryError(21, "Is a directory", str(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:60]}.", suffix=".tmp", dir=path.parent)
    with _lifetime.scratch(tmp):
        binary = "b" in mode
        with os.fdopen(fd, "wb" if binary else "w", encoding=None if binary else encoding,
                       newline=None if binary else newline) as fh:
            yield fh
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _umask()  # read once: os.umask can only be read by setting it


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, never through a link (:func:`atomic_open`)."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically, never through a link (:func:`atomic_open`)."""
    with atomic_open(path) as fh:
        fh.write(text)
    return Path(path)


def status(path) -> str:
    """``"new"``, ``"ours"``, ``"edited"`` or ``"foreign"``: what overwriting ``path`` would replace.

    Parameters
    ----------
    path : str or os.PathLike
        A file about to be written.

    Returns
    -------
    str
        See the module's description.
    """
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return "new"
    if not stat.S_ISREG(st.st_mode):
        return "foreign"
    manifest = read_manifest(path.parent)
    if manifest is None or path.name not in manifest[0]:
        return "foreign"
    want = manifest[0][path.name]
    if want is None:
        return "ours"
    try:
        return "ours" if sha256(path) == want else "edited"
    except OSError:
        return "foreign"


class Outputs:
    """The files one command writes, planned and checked before any work.

    Parameters
    ----------
    force : bool
        Overwrite edited and foreign files (``--force``).
    keep_edited : bool
        Keep a file symadapt wrote and the user changed since, instead of refusing the
        plan (it is then not written, and listed in :attr:`kept`).

    Attributes
    ----------
    kept : list of pathlib.Path
        After :meth:`check`: the edited files kept.
    """

    def __init__(self, *, force: bool = False, keep_edited: bool = False):
        self.force, self.keep_edited = bool(force), bool(keep_edited)
        self._files: dict[Path, tuple[Path, str]] = {}  # resolved -> (path, option)
        self._named: set[Path] = set()  # resolved paths the user named (--json): not checked, not recorded
        self._subdirs: dict[Path, tuple[Path, str]] = {}  # the directory -> (root, option)
        self.kept: list[Path] = []

    def directory(self, path, option: str = "--out") -> Path:
        """An output directory given by the user: created if missing, checked to be a writable directory.

        Parameters
        ----------
        path : str or os.PathLike
            The directory (a link to a directory is the user's choice and is followed).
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

    def subdirectory(self, root, name: str, option: str = "--out", *, marker: str | None = None) -> Path:
        """A folder symadapt creates below the output directory ``root``, checked and created.

        Parameters
        ----------
        root : str or os.PathLike
            The output directory (:meth:`directory`).
        name : str
            The folder's name.
        option : str
            The option named in an error.
        marker : str, optional
            A file that symadapt writes first into the folder (a campaign's
            ``campaign.json``): an existing folder holding it as a regular file counts as
            symadapt's even when the manifest does not list it (a folder of an earlier version).

        Returns
        -------
        pathlib.Path
            ``root / name`` (it exists, and the manifest of ``root`` lists it).

        Raises
        ------
        ValidationError
            It is a symbolic link, a file, or resolves outside ``root``; or it exists, was
            not created by symadapt and ``force`` is not given.
        """
        root, sub = Path(root), Path(root) / name
        if sub.is_symlink() or (sub.exists() and not sub.is_dir()):
            raise ValidationError(option, f"a directory whose {name!r} is a folder symadapt creates (not a "
                                  "symbolic link or a file)", str(sub))
        if sub.exists() and not self.force and not _ours_dir(root, name, marker):
            raise ValidationError(option, f"a directory whose existing {name!r} folder symadapt created (pass "
                                  "--force to use it anyway)", str(sub))
        if read_manifest(root) is None and not self.force:
            raise ValidationError(option, f"a directory whose {MANIFEST} is symadapt's (pass --force to replace "
                                  "it)", str(root / MANIFEST))
        sub.mkdir(exist_ok=True)
        base, target = root.resolve(), sub.resolve()
        if target.parent != base:
            raise ValidationError(option, f"files written inside {base}", str(target))
        self._subdirs[sub] = (root, option)
        record(root, {}, [name])  # at once: an interrupted command's folder is still known as symadapt's
        return sub

    def file(self, path, option: str, *, named: bool = False) -> Path:
        """Plan the file ``path``: its directory must exist and be writable, and it must not be a directory.

        Parameters
        ----------
        path : str or os.PathLike
            The file.
        option : str
            The option named in an error (``--out``, ``--json``, ...).
        named : bool
            The user named this very file (``--json PATH``): it is overwritten whatever it
            holds (a link there is replaced, not followed) and not recorded in a manifest.

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        ValidationError
            It is a directory, its directory does not exist or is not writable.
        """
        out = Path(path)
        parent = out.parent if str(out.parent) else Path(".")
        if out.is_dir() and not out.is_symlink():
            raise ValidationError(option, "a file path (it is a directory)", str(out))
        if not parent.is_dir():
            raise ValidationError(option, "a file in an existing directory", str(out))
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ValidationError(option, "a file in a writable directory", str(out))
        key = parent.resolve() / out.name
        self._files.setdefault(key, (out, option))
        if named:
            self._named.add(key)
        return out

    def check(self) -> list[Path]:
        """Refuse the plan if a planned file would replace one the user did not get from symadapt.

        Returns
        -------
        list of pathlib.Path
            The edited files kept (``keep_edited``; also in :attr:`kept`).

        Raises
        ------
        ValidationError
            Naming the option and every such file: foreign files, edited ones (unless
            ``keep_edited``), a manifest that is not symadapt's; none with ``force``.
        """
        refused: list[tuple[str, Path, str]] = []
        self.kept = []
        checked = [(p, o) for k, (p, o) in self._files.items() if k not in self._named]
        for path, option in checked:
            what = status(path)
            if what == "edited" and self.keep_edited and not self.force:
                self.kept.append(path)
            elif what in ("edited", "foreign") and not self.force:
                refused.append((option, path, _why(path, what)))
        if not self.force:
            for parent in sorted({p.parent for p, _ in checked}):
                if read_manifest(parent) is None:
                    refused.append((refused[0][0] if refused else checked[0][1], parent / MANIFEST,
                                    "not symadapt's manifest"))
        if refused:
            groups: dict[str, list[str]] = {}
            for _, p, why in refused:
                groups.setdefault(why, []).append(p.name)
            where = ", ".join(sorted({str(p.parent) for _, p, _ in refused}))
            shown = "; ".join(f"{', '.join(sorted(names))} ({why})" for why, names in groups.items())
            raise ValidationError(refused[0][0], f"output names in {where} that hold no file symadapt did not write "
                                  "there nor one changed since (pass --force to overwrite them)", shown)
        return list(self.kept)

    def writes(self, path) -> bool:
        """Whether ``path`` is to be written (planned and not kept)."""
        return Path(path) not in self.kept

    def done(self, *paths) -> None:
        """Record the files just written (their SHA-256) in the manifests of their directories.

        Parameters
        ----------
        *paths : str or os.PathLike
            Files written (each planned with :meth:`file`).
        """
        by_dir: dict[Path, dict] = {}
        for p in map(Path, paths):
            parent = p.parent if str(p.parent) else Path(".")
            if parent.resolve() / p.name in self._named:
                continue
            by_dir.setdefault(parent, {})[p.name] = sha256(p)
        for directory, files in by_dir.items():
            record(directory, files)

    @contextlib.contextmanager
    def staged(self, directory):
        """A private folder inside ``directory`` where a library function draws the files it writes.

        The files are moved into place with :meth:`install`; the folder is removed on
        leaving and at any exit of the process (:func:`symadapt._lifetime.scratch`).

        Parameters
        ----------
        directory : str or os.PathLike
            The output directory (so that :meth:`install` is a rename on one file system).

        Yields
        ------
        pathlib.Path
            The folder (mode 0700).
        """
        tmp = tempfile.mkdtemp(prefix=".symadapt-stage-", dir=directory)
        with _lifetime.scratch(tmp):
            yield Path(tmp)

    def install(self, staged, path) -> Path:
        """Move the file ``staged`` (in :meth:`staged`) to the planned ``path``: a link there is replaced, not followed.

        Parameters
        ----------
        staged : str or os.PathLike
            The file as a library function wrote it.
        path : str or os.PathLike
            Its planned place (:meth:`file`).

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        ValueError
            ``path`` was not planned (a programming error).
        """
        path = Path(path)
        parent = path.parent if str(path.parent) else Path(".")
        if parent.resolve() / path.name not in self._files:
            raise ValueError(f"{path} was not planned")
        os.replace(staged, path)
        return path


def _why(path: Path, what: str) -> str:
    """Why overwriting ``path`` is refused, in a few words."""
    if what == "edited":
        return "changed since symadapt wrote it"
    if os.path.islink(path):
        return "a symbolic link"
    return "not written by symadapt" if os.path.isfile(path) else "not a regular file"


def _ours_dir(root: Path, name: str, marker: str | None) -> bool:
    """Whether the existing folder ``root / name`` is symadapt's: listed in the manifest, or holding ``marker``."""
    manifest = read_manifest(root)
    if manifest is not None and name in manifest[1]:
        return True
    if marker is None:
        return False
    try:
        return stat.S_ISREG(os.lstat(Path(root) / name / marker).st_mode)
    except OSError:
        return False
