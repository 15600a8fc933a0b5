"""The compile cache directory, checked, and the signatures of the files in it (internal).

A cached file (a shared library, a driver object) is only used when the signature beside
it (``<file>.sig``: the key of its build inputs and the SHA-256 of its bytes) matches: a
zero-length, truncated, corrupted or swapped file, or one without a signature, is rebuilt,
never loaded. Every file is written atomically (a temporary file in the same directory,
then ``os.replace``), so a concurrent reader sees the old file or the new one.

The directory (:func:`symadapt._compiled.cache_dir`) is created with mode 0700. It is
refused, with a :class:`~symadapt.errors.CacheWarning`, when it is owned by another user,
writable by the group or others, or cannot be created or written (read-only, below a file
such as ``/dev/null/x``, ``HOME=/dev/null``); a private temporary directory (mode 0700,
removed at exit) is used instead for the rest of the process.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import shutil
import stat
import tempfile
import threading
import warnings
from pathlib import Path

from ..errors import CacheWarning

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
        else:
            chosen = _private()
            warnings.warn(f"symadapt cache directory {key} refused: {problem}; using the private temporary "
                          f"directory {chosen} for this process", CacheWarning, stacklevel=3)
        _CHECKED[key] = chosen
        return chosen


def digest(path: Path) -> str:
    """The SHA-256 of the file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _sig(path: Path) -> Path:
    return path.with_name(path.name + ".sig")


def verified(path: Path, key: str) -> bool:
    """Whether ``path`` exists and matches its signature for ``key``.

    Parameters
    ----------
    path : pathlib.Path
        The cached file.
    key : str
        The key of its build inputs.

    Returns
    -------
    bool
        False when the file or its signature is missing, unreadable, or does not match.
    """
    try:
        sig = json.loads(_sig(path).read_text())
        return (isinstance(sig, dict) and sig.get("key") == key and sig.get("size") == path.stat().st_size
                and sig.get("sha256") == digest(path))
    except (OSError, ValueError):
        return False


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same directory and ``os.replace``.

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
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def install(built: Path, path: Path, key: str) -> None:
    """Move the freshly built ``built`` to ``path`` (atomically) and sign it for ``key``.

    The signature is written after the file, so a reader that sees the new signature also
    sees the new file (and a reader between the two sees a mismatch and rebuilds).

    Parameters
    ----------
    built : pathlib.Path
        The new file, in the same file system as ``path``.
    path : pathlib.Path
        Its place in the cache.
    key : str
        The key of its build inputs.
    """
    size, sha = built.stat().st_size, digest(built)
    os.replace(built, path)
    atomic_write(_sig(path), json.dumps({"key": key, "size": size, "sha256": sha}).encode())


def discard(path: Path) -> None:
    """Remove a cached file and its signature (missing files are ignored)."""
    for p in (path, _sig(path)):
        try:
            p.unlink()
        except OSError:
            pass
