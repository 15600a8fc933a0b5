"""A persistent cache of check results: ``symadapt check`` of an unchanged law answers from it.

A result is stored under a key that names everything its verdict depends on:

* the check: the claim id, the law variant, d, ``quick``, the z3 timeout (or the basis
  builder and its argument for a sector check);
* the law's graph: the serialized CasADi Functions of its update and initial estimate, the
  law's type and ``repr`` (its parameters, the gain policy's), for a law with a gain policy
  the serialized Functions of the policy's guard, gain and floor (the checks translate them
  apart from the update), or the basis's serialized Function;
* the code of a law or policy defined outside these packages (a subclass of your own): the
  source of every such class of its type's MRO. A class whose source cannot be read
  (defined in an interactive session) makes its checks uncacheable: they always run;
* the code that checks it and the code it runs: a SHA-256 of every source file of the
  ``symadapt`` and ``proofs_checks`` packages (the trajectories, the plant and the
  simulator a numerical check runs are part of the evidence too);
* the solvers and the interpreter: the versions of z3, CasADi, sympy, numpy and Python.

So a cached "proved" is the proof of the same graph by the same code and solver; any edit
of the package or of your law's class, another solver version or another law is a miss and
is checked afresh.
Inconclusive results (a timeout, an "unknown") are not stored: they depend on the load of
the machine, not on the claim.

The entries live in ``proofs/`` of the compile cache directory (``$SYMADAPT_CACHE_DIR``, else
``$XDG_CACHE_HOME/symadapt``, else ``~/.cache/symadapt``), a directory private to the user
(:func:`symadapt._compiled.usable_cache_dir`); ``symadapt check --no-cache`` neither reads
nor writes them.
"""

from __future__ import annotations

import hashlib
import inspect
import os
import pickle
import sys
from functools import lru_cache
from pathlib import Path

from .evidence import Result, Verdict

#: bumped when the layout of an entry or of its key changes
FORMAT = "symadapt-proof-cache-1"
_SOURCES = (".py", ".c", ".h", ".toml", ".json")


@lru_cache(maxsize=None)
def code_fingerprint() -> str:
    """SHA-256 of the source files of ``symadapt`` and ``proofs_checks`` (path and bytes, sorted)."""
    import symadapt

    h = hashlib.sha256()
    for pkg in (Path(symadapt.__file__).parent, Path(__file__).parent):
        for path in sorted(p for p in pkg.rglob("*") if p.suffix in _SOURCES and "__pycache__" not in p.parts):
            h.update(str(path.relative_to(pkg.parent)).encode())
            h.update(b"\0")
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


@lru_cache(maxsize=None)
def solver_versions() -> tuple:
    """(z3, CasADi, sympy, numpy, Python) version strings; "absent" for a missing one."""
    out = []
    for name, attr in (("z3", "get_version_string"), ("casadi", "__version__"), ("sympy", "__version__"),
                       ("numpy", "__version__")):
        try:
            mod = __import__(name)
            value = getattr(mod, attr)
            out.append(str(value() if callable(value) else value))
        except ImportError:
            out.append("absent")
    out.append(sys.version)
    return tuple(out)


#: top-level modules whose classes are covered by :func:`code_fingerprint` (or are Python's own)
_COVERED = frozenset({"symadapt", "proofs_checks", "builtins", *getattr(sys, "stdlib_module_names", ())})


def _defined_as_named(klass: type) -> bool:
    """Whether ``klass`` is what its module and qualified name name (not a class made by
    ``type()`` that only carries a module's name)."""
    obj = sys.modules.get(klass.__module__)
    for part in klass.__qualname__.split("."):
        obj = getattr(obj, part, None)
    return obj is klass


def _outside_sources(klass: type) -> list[str] | None:
    """The source of every class of ``klass.__mro__`` defined outside :data:`_COVERED`, or None
    when one cannot be read."""
    out = []
    for k in klass.__mro__:
        if k.__module__.partition(".")[0] in _COVERED and _defined_as_named(k):
            continue
        try:
            out.append(f"{k.__module__}.{k.__qualname__}\n{inspect.getsource(k)}")
        except (OSError, TypeError):
            return None
    return out


def _gain_functions(gain) -> list[str]:
    """The serialized guard b_t(b_{t-1}, X), gamma_t(b_{t-1}, c) and floor F(b_{t-1}) of a policy."""
    import casadi as cs

    b, x, c = cs.SX.sym("b_prev"), cs.SX.sym("b_next"), cs.SX.sym("c")
    floor = gain.accepted_floor(b)
    return [cs.Function("guard", [b, x], [gain.guard(b, x)], ["b_prev", "b_next"], ["b"]).serialize(),
            cs.Function("gamma", [b, c], [gain.gamma_expression(b, c)], ["b_prev", "c"], ["gamma"]).serialize(),
            "no floor" if floor is None else
            cs.Function("floor", [b], [floor], ["b_prev"], ["floor"]).serialize()]


def law_identity(law) -> tuple | None:
    """What a check of ``law`` depends on besides the check and the packages' code.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.

    Returns
    -------
    tuple of str, or None
        The law's type, ``repr``, serialized update and initial-estimate Functions, its gain
        policy's ``describe()`` and Functions (:func:`_gain_functions`) when it has one, and
        the source of the classes of the law and the policy defined outside the packages;
        None when such a source cannot be read or the law's graph cannot be built (its
        checks are not cached).
    """
    from symadapt.gain import GainPolicy

    gain = getattr(law, "gain", None)
    sources = _outside_sources(type(law))
    if gain is not None:
        more = _outside_sources(type(gain))
        sources = None if sources is None or more is None else sources + more
    if sources is None:
        return None
    try:
        graph = [law.casadi_function().serialize(), law.initial_function().serialize()]
        if isinstance(gain, GainPolicy):
            graph += [gain.describe(), *_gain_functions(gain)]
    except Exception:  # noqa: BLE001 - a law whose graph fails is checked (and fails) uncached
        return None
    return (f"{type(law).__module__}.{type(law).__qualname__}", repr(law), *graph, *sources)


def key(check: tuple, subject: tuple) -> str:
    """The entry name of a check: SHA-256 of the format, the check, its subject, the code and solvers.

    Parameters
    ----------
    check : tuple
        The check's own values (kind, claim id, variant, d, quick, timeout, ...), of str,
        int, float, bool or None.
    subject : tuple
        What is checked: :func:`law_identity`, or a basis's name and serialized Function.

    Returns
    -------
    str
        64 hex digits.
    """
    h = hashlib.sha256()
    for part in (FORMAT, repr(check), code_fingerprint(), repr(solver_versions())):
        h.update(part.encode())
        h.update(b"\0")
    for part in subject:
        h.update(part.encode() if isinstance(part, str) else bytes(part))
        h.update(b"\0")
    return h.hexdigest()


class ProofCache:
    """Check results stored one file per key in a directory.

    Parameters
    ----------
    directory : path-like, optional
        Where the entries live; default ``proofs/`` in the user's private cache directory.
        Entries are pickles, loaded as such: a directory given here must be one only you
        can write (the default is checked to be).
    """

    def __init__(self, directory: str | os.PathLike | None = None):
        if directory is None:
            from symadapt._compiled import usable_cache_dir

            directory = usable_cache_dir() / "proofs"
        self.directory = Path(directory)

    def get(self, name: str) -> Result | None:
        """The stored result of key ``name``, or None (absent or unreadable: checked afresh)."""
        try:
            with (self.directory / f"{name}.pickle").open("rb") as fh:
                entry = pickle.load(fh)
        except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError, TypeError, ValueError):
            return None
        if not isinstance(entry, tuple) or len(entry) != 2 or entry[0] != name or not isinstance(entry[1], Result):
            return None
        return entry[1]

    def put(self, name: str, result: Result) -> bool:
        """Store ``result`` under ``name`` unless it is inconclusive; True when stored.

        An entry that cannot be written (a directory refused, a value that does not pickle)
        is skipped, not an error: the check is run again next time.
        """
        from symadapt._compiled.cache import atomic_write

        if result.verdict is Verdict.INCONCLUSIVE:
            return False
        try:
            data = pickle.dumps((name, result), protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, TypeError, AttributeError):
            return False
        try:
            self.directory.mkdir(parents=True, exist_ok=True, mode=0o700)
            atomic_write(self.directory / f"{name}.pickle", data)
        except OSError:
            return False
        return True
