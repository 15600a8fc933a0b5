"""Finding the C compiler and running it with a timeout (internal).

``$CC`` is split like a shell word list, as make does (``"gcc -O2"``, ``"ccache gcc"``):
its first word is looked up on ``PATH``, the rest are kept as arguments. Every compiler
run is bounded by ``$SYMADAPT_CC_TIMEOUT`` seconds (default :data:`DEFAULT_TIMEOUT`); a
compiler that runs longer is killed with its whole process group and gives a
:class:`~symadapt.errors.CompilerError`, as a compiler that fails or writes no output does.
"""

from __future__ import annotations

import os
import shlex
import shutil
import signal
import subprocess

from .. import _lifetime
from ..errors import CompilerError, CompilerUnavailable

#: seconds a single compiler run may take when $SYMADAPT_CC_TIMEOUT is not set
DEFAULT_TIMEOUT = 300.0


def timeout() -> float:
    """The compile timeout in seconds: ``$SYMADAPT_CC_TIMEOUT``, else :data:`DEFAULT_TIMEOUT`.

    Returns
    -------
    float
        A positive number of seconds.

    Raises
    ------
    CompilerUnavailable
        ``$SYMADAPT_CC_TIMEOUT`` is not a positive number.
    """
    text = os.environ.get("SYMADAPT_CC_TIMEOUT", "").strip()
    if not text:
        return DEFAULT_TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise CompilerUnavailable(f"SYMADAPT_CC_TIMEOUT: expected a positive number of seconds, received {text!r}")
    return value


def find() -> str | None:
    """The compiler command ($CC split like make, else cc, gcc, clang), or None when there is none.

    Returns
    -------
    str or None
        The command as one shell-quoted string whose first word is a full path
        (``shlex.split`` gives the argument vector), or None.
    """
    env = os.environ.get("CC", "").strip()
    if env:
        try:
            words = shlex.split(env)
        except ValueError:
            return None
        if not words:
            return None
        path = shutil.which(words[0])
        return shlex.join([path, *words[1:]]) if path else None
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return shlex.join([path])
    return None


def argv(compiler: str) -> list[str]:
    """The argument vector of a compiler command from :func:`find`."""
    return shlex.split(compiler)


def run(cmd: list, what: str) -> subprocess.CompletedProcess:
    """Run a compiler command with the timeout of :func:`timeout` (text output captured).

    Parameters
    ----------
    cmd : list of str
        The command.
    what : str
        What it does, for the error message ("compiling the closed-loop step").

    Returns
    -------
    subprocess.CompletedProcess
        The finished run (any return code).

    Raises
    ------
    CompilerError
        The command cannot be started, or runs longer than the timeout (it is killed with
        its process group).
    KeyboardInterrupt
        Interrupted: the compiler's process group is killed and waited for first (no
        ``cc1`` outlives the call).
    """
    limit = timeout()
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                text=True, errors="replace", start_new_session=True)
    except OSError as exc:
        raise CompilerError(f"{what} with {cmd[0]} failed: it cannot be run ({exc.strerror or exc})", "") from None
    with _lifetime.child_group(proc.pid):  # killed with this process, however it ends
        try:
            out, err = proc.communicate(timeout=limit)
        except subprocess.TimeoutExpired:
            _kill(proc)
            out, err = proc.communicate()
            raise CompilerError(f"{what} with {cmd[0]} timed out after {limit:g} s (SYMADAPT_CC_TIMEOUT)",
                                err or "") from None
        except BaseException:  # interrupted (Ctrl-C, SIGTERM, an exit): the compiler and its cc1 go too
            _kill(proc)
            proc.wait()
            raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def _kill(proc: subprocess.Popen) -> None:
    """Kill the compiler's whole process group (the driver and the cc1, as, ld it runs)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except OSError:
        proc.kill()


def checked(cmd: list, what: str, output) -> None:
    """Run a compiler command that must exit 0 and write a non-empty ``output``.

    Parameters
    ----------
    cmd : list of str
        The command.
    what : str
        What it does, for the message.
    output : path-like
        The file it must write.

    Raises
    ------
    CompilerError
        The compiler fails, times out or writes no (or an empty) output; the message ends
        with its error output.
    """
    proc = run(cmd, what)
    if proc.returncode != 0:
        raise CompilerError(f"{what} with {cmd[0]} failed (exit status {proc.returncode})", proc.stderr)
    try:
        size = os.path.getsize(output)
    except OSError:
        size = None
    if not size:
        raise CompilerError(f"{what} with {cmd[0]} exited 0 but wrote {'no' if size is None else 'an empty'} "
                            f"output file", proc.stderr)
