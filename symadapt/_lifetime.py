"""What a process leaves behind, however it ends: compiler process groups, temporary files, workers (internal).

Three rules, each for a way a process can end:

- **It exits, or is interrupted** (``atexit``, an exception unwinding): every compiler
  process group it started is killed (:func:`child_group`) and every temporary file or
  directory it registered is removed (:func:`scratch`).
- **It is a worker and its parent dies** (``kill -9`` of the main process): a watchdog
  thread waiting on the parent's sentinel cleans up as above and exits
  (:func:`worker_init`). SIGTERM does the same; Ctrl-C at the terminal is left to the
  main process, which stops its workers.
- **It is the command line and Ctrl-C (SIGINT) or SIGTERM arrives**
  (:func:`interrupts`): the first raises ``KeyboardInterrupt`` (the command cleans up and
  exits with status 130); later ones are ignored, and the process exits with status 130 at
  the latest :data:`EXIT_BOUND` seconds after the first, whatever is still running.

What a ``kill -9`` of the process itself leaves (its temporaries in the compile cache) is
removed by the next process that uses the cache (:func:`symadapt._compiled.cache.sweep`).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import signal
import sys
import threading

#: seconds the command line may take to stop after the first interrupt before it exits anyway
EXIT_BOUND = 20.0
#: exit status of an interrupted command (128 + SIGINT, as a shell reports it)
INTERRUPTED = 130

_GROUPS: set[int] = set()  # process groups of the compilers this process runs
_PATHS: set[str] = set()  # temporary files and directories this process removes at any exit


@contextlib.contextmanager
def child_group(pgid: int):
    """Register the process group ``pgid`` (a compiler) to be killed if this process ends first.

    Parameters
    ----------
    pgid : int
        The group (a child started with ``start_new_session=True`` leads its own).

    Yields
    ------
    int
        ``pgid``; on leaving, the group is unregistered (it has been waited for).
    """
    _GROUPS.add(pgid)
    try:
        yield pgid
    finally:
        _GROUPS.discard(pgid)


@contextlib.contextmanager
def scratch(path):
    """Register a temporary file or directory, removed on leaving and at any exit of the process.

    Parameters
    ----------
    path : str or os.PathLike
        The path (it may not exist yet).

    Yields
    ------
    str
        ``path`` as a string.
    """
    text = os.fspath(path)
    _PATHS.add(text)
    try:
        yield text
    finally:
        remove(text)
        _PATHS.discard(text)


def remove(path: str) -> None:
    """Remove a file or a directory tree (a link itself, not its target); errors are ignored."""
    try:
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path, ignore_errors=True)
        else:
            os.unlink(path)
    except OSError:
        pass


def cleanup() -> None:
    """Kill the registered compiler process groups and remove the registered temporaries.

    Safe to call at any point and more than once (from ``atexit``, a signal handler, the
    parent watchdog); it takes no lock.
    """
    for pgid in list(_GROUPS):
        try:
            os.killpg(pgid, signal.SIGKILL)
        except OSError:
            pass
    for path in list(_PATHS):
        remove(path)


atexit.register(cleanup)


def _exit_now(status: int) -> None:
    """Clean up and end the process at once (no further Python cleanup, no thread joins)."""
    cleanup()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)


def _on_terminate(signum, frame) -> None:
    _exit_now(128 + signum)


def _watch(sentinel) -> None:
    from multiprocessing.connection import wait

    wait([sentinel])
    _exit_now(1)


def worker_init() -> None:
    """Set up a worker process of a pool: tied to its parent's life, Ctrl-C left to the parent.

    SIGINT is ignored (Ctrl-C at a terminal reaches the whole process group; the main
    process stops its workers; a pool of :func:`symadapt.campaign.runner.process_pool`
    starts its workers with SIGINT blocked, :func:`sigint_blocked`, so that even one still
    starting cannot be interrupted); SIGTERM cleans up (:func:`cleanup`) and exits; a daemon
    thread waits for the parent to end and then does the same, so a worker never outlives
    the main process (``kill -9`` included).
    """
    import multiprocessing

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_terminate)
    parent = multiprocessing.parent_process()
    if parent is not None and getattr(parent, "sentinel", None) is not None:
        threading.Thread(target=_watch, args=(parent.sentinel,), name="symadapt-parent-watch", daemon=True).start()


@contextlib.contextmanager
def sigint_blocked():
    """SIGINT blocked in the calling thread while a worker process is started (it inherits the mask).

    A Ctrl-C that reaches the process group while a worker is still starting (importing,
    before :func:`worker_init`) would otherwise end it with a ``KeyboardInterrupt``
    traceback; with SIGINT blocked from its first instruction the worker never sees it.
    In this process a SIGINT that arrives meanwhile is held and delivered on leaving.

    Yields
    ------
    None
    """
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@contextlib.contextmanager
def interrupts():
    """SIGINT and SIGTERM raise ``KeyboardInterrupt`` once; later ones are ignored; the exit is bounded.

    After the first signal the process exits with status :data:`INTERRUPTED` at the latest
    :data:`EXIT_BOUND` seconds later, even if a thread or a pool is still being joined. Only
    in the main thread (elsewhere nothing changes). Without a signal the previous handlers
    are restored on leaving; after one, the signals stay ignored until the process ends (a
    second Ctrl-C during the interpreter's shutdown cannot end it with another status).

    Yields
    ------
    None
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired = []

    def handler(signum, frame):
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
        fired.append(signum)
        timer = threading.Timer(EXIT_BOUND, _exit_now, (INTERRUPTED,))
        timer.daemon = True
        timer.start()
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        if not fired:
            for s, h in previous.items():
                signal.signal(s, h)
