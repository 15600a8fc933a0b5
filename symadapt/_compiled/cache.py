"""The compile cache directory, checked, and the signatures of the files in it (internal).

A cached file (a shared library, a driver object) is only used when the signature beside
it (``<file>.sig``: the key of its build inputs and the SHA-256 of its bytes) matches: a
zero-length, truncated, corrupted or swapped file, or one without a signature, is rebuilt,
never loaded. Every file is written atomically (a temporary file in the same directory,
then ``os.replace``), so a concurrent reader sees the old file or the new one.

JSON records that change a result (the probed toolchain, the growth decision of a basis) are
signed the same way (:func:`write_signed`, :func:`read_signed`): an edited, truncated or
unsigned record is not used, its value is derived again. Anything that is not a regular
file where a cached file belongs (a directory, a FIFO) is treated as missing and replaced.

Temporary files and directories (a compilation's sources and objects, a file about to be
moved into place) are named ``.tmp-<pid>-...`` in the cache directory and registered with
:mod:`symadapt._lifetime`, which removes them at any exit of the process; the leftovers of
a process that was killed (``kill -9``) are removed by the next process that uses the
directory (:func:`sweep`).

The directory (:func:`symadapt._compiled.cache_dir`) is created with mode 0700. It is
refused, with a :class:`~symadapt.errors.CacheWarning`, when it is owned by another user,
writable by the group or others, or cannot be created or written (read-only, below a file
such as ``/dev/null/x``, ``HOME=/dev/null``); a private temporary directory (mode 0700,
removed at exit) is used instead for the rest of the process.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import json
import os
import re
import shutil
import stat
import tempfile
import threading
import time
import warnings
from pathlib import Path

from .. import _lifetime
from ..errors import CacheWarning

#: prefix of every temporary entry of the cache directory: ``.tmp-<pid>-``
_SCRATCH = re.compile(r"^\.tmp-(\d+)-")
#: temporaries of earlier versions (``tmp*.c``, ``tmp*.o.tmp``, ``tmp*`` directories) are
#: removed when older than this many seconds
_LEGACY_AGE = 24 * 3600.0

_LOCK = threading.Lock()
_CHECKED: dict[str, Path] = {}
_PRIVATE: list[Path] = []


def _private() -> Path:
    if not _PRIVATE:
        path = Path(tempfile.mkdtemp(prefix="symadapt-cache-"))  # mode 0700
        atexit.register(shutil.rmtree, path, True)
        _PRIVATE.append(path)
    return _PRIVATE[0]


def _problem(path: Path) -> str | None:
    """Why ``path`` cannot be the cache directory (created 0700 when missing), or None."""
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = path.stat()
    except OSError as exc:
        return f"it cannot be created ({exc.strerror or exc})"
    if not stat.S_ISDIR(st.st_mode):
        return "it is not a directory"
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return f"it is owned by another user (uid {st.st_uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"it is writable by the group or others (mode {stat.S_IMODE(st.st_mode):o})"
    if not os.access(path, os.W_OK | os.X_OK):
        return "it is not writable"
    return None


def usable(path: Path) -> Path:
    """``path`` when it is a safe, writable cache directory, else a private temporary directory.

    Parameters
    ----------
    path : pathlib.Path
        The configured cache directory (created with mode 0700 when missing).

    Returns
    -------
    pathlib.Path
        ``path``, or the process's private temporary directory.

    Warns
    -----
    CacheWarning
        Once per directory, when ``path`` is refused (the reason is in the message).
    """
    key = str(path)
    with _LOCK:
        hit = _CHECKED.get(key)
        if hit is not None:
            return hit
        problem = _problem(path)
        if problem is None:
            chosen = path
            sweep(path)
        else:
            chosen = _private()
            warnings.warn(f"symadapt cache directory {key} refused: {problem}; using the private temporary "
                          f"directory {chosen} for this process", CacheWarning, stacklevel=3)
        _CHECKED[key] = chosen
        return chosen


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, another user's
        return True
    return True


def sweep(directory: Path) -> list[str]:
    """Remove the temporaries that ended processes left in the cache directory.

    An entry ``.tmp-<pid>-...`` is removed when process ``pid`` no longer runs; a ``tmp*``
    entry of an earlier version when it is older than a day.

    Parameters
    ----------
    directory : pathlib.Path
        The cache directory.

    Returns
    -------
    list of str
        The names removed.
    """
    removed = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        m = _SCRATCH.match(entry.name)
        if m:
            stale = not _alive(int(m[1]))
        elif entry.name.startswith("tmp"):
            try:
                stale = now - entry.stat(follow_symlinks=False).st_mtime > _LEGACY_AGE
            except OSError:
                stale = False
        else:
            continue
        if stale:
            _lifetime.remove(entry.path)
            removed.append(entry.name)
    return removed


@contextlib.contextmanager
def scratch_dir(directory: Path):
    """A private temporary directory ``.tmp-<pid>-...`` in ``directory``, removed on leaving and at any exit.

    Parameters
    ----------
    directory : pathlib.Path
        Where it is created (the cache directory, so that files built in it are moved into
        place by a rename on the same file system).

    Yields
    ------
    pathlib.Path
        The directory (mode 0700).
    """
    path = tempfile.mkdtemp(prefix=f".tmp-{os.getpid()}-", dir=directory)
    with _lifetime.scratch(path):
        yield Path(path)


def function_key(*functions) -> str:
    """The SHA-256 hex digest of the serialized CasADi ``functions``, in order: the key of the
    code compiled from them (a closed loop's step and init, a controller's) within a process."""
    return hashlib.sha256("".join(f.serialize() for f in functions).encode()).hexdigest()


def digest(path: Path) -> str:
    """The SHA-256 of the file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _sig(path: Path) -> Path:
    return path.with_name(path.name + ".sig")


def _regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False


def _signature(path: Path) -> dict | None:
    try:
        sig = json.loads(_sig(path).read_text()) if _regular(_sig(path)) else None
    except (OSError, ValueError, UnicodeError):
        return None
    return sig if isinstance(sig, dict) else None


def verified(path: Path, key: str) -> bool:
    """Whether ``path`` is a regular file that matches its signature for ``key``.

    Parameters
    ----------
    path : pathlib.Path
        The cached file.
    key : str
        The key of its build inputs.

    Returns
    -------
    bool
        False when the file or its signature is missing, unreadable, not a regular file
        (a directory, a FIFO), or does not match.
    """
    sig = _signature(path)
    if sig is None or sig.get("key") != key or not _regular(path):
        return False
    try:
        return sig.get("size") == path.stat().st_size and sig.get("sha256") == digest(path)
    except OSError:
        return False


def read_signed(path: Path, key: str) -> bytes | None:
    """The bytes of a signed record (:func:`write_signed`), or None when they are not the ones signed.

    Parameters
    ----------
    path : pathlib.Path
        The record.
    key : str
        The key it was signed for.

    Returns
    -------
    bytes or None
        The content when its size and SHA-256 are those of its signature for ``key``; None
        when the record or its signature is missing, damaged, edited or for another key.
    """
    sig = _signature(path)
    if sig is None or sig.get("key") != key or not _regular(path):
        return None
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if sig.get("size") != len(data) or sig.get("sha256") != hashlib.sha256(data).hexdigest():
        return None
    return data


def _clear(path: Path) -> None:
    """Make room for a file at ``path``: a directory there (not a link) is removed."""
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path, ignore_errors=True)


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same directory and ``os.replace``.

    A symbolic link at ``path`` is replaced, never followed; a directory there is removed.

    Parameters
    ----------
    path : pathlib.Path
        The destination.
    data : bytes
        The content.

    Raises
    ------
    OSError
        The directory is not writable.
    """
    fd, tmp = tempfile.mkstemp(prefix=f".tmp-{os.getpid()}-{path.name[:40]}.", dir=path.parent)
    with _lifetime.scratch(tmp):
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        _clear(path)
        os.replace(tmp, path)


def install(built: Path, path: Path, key: str) -> None:
    """Move the freshly built ``built`` to ``path`` (atomically) and sign it for ``key``.

    The signature is written after the file, so a reader that sees the new signature also
    sees the new file (and a reader between the two sees a mismatch and rebuilds).

    Parameters
    ----------
    built : pathlib.Path
        The new file, in the same file system as ``path``.
    path : pathlib.Path
        Its place in the cache (a directory there is removed first).
    key : str
        The key of its build inputs.
    """
    size, sha = built.stat().st_size, digest(built)
    _clear(path)
    os.replace(built, path)
    atomic_write(_sig(path), json.dumps({"key": key, "size": size, "sha256": sha}).encode())


def write_signed(path: Path, data: bytes, key: str) -> None:
    """Write a record to the cache and sign it for ``key`` (:func:`read_signed` reads it back).

    Parameters
    ----------
    path : pathlib.Path
        The record's place in the cache.
    data : bytes
        Its content.
    key : str
        The key of what it was derived from.

    Raises
    ------
    OSError
        The directory is not writable.
    """
    fd, tmp = tempfile.mkstemp(prefix=f".tmp-{os.getpid()}-{path.name[:40]}.", dir=path.parent)
    with _lifetime.scratch(tmp):
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        install(Path(tmp), path, key)


def discard(path: Path) -> None:
    """Remove a cached file and its signature (missing files are ignored)."""
    for p in (path, _sig(path)):
        try:
            _clear(p)
            p.unlink()
        except OSError:
            pass
