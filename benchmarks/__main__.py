"""Run every benchmark module ``benchmarks/bench_*.py`` (each has ``main(argv) -> int``).

    python -m benchmarks                 # all
    python -m benchmarks batch           # only bench_batch.py
    python -m benchmarks batch codegen   # those two
    python -m benchmarks --help          # the list of benchmarks

An unknown name is an error (exit 2, one line naming the known ones), not an empty run.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import time

import benchmarks


def available() -> list[str]:
    """The benchmark names (``bench_NAME.py`` -> ``NAME``), sorted."""
    return sorted(m.name[len("bench_"):] for m in pkgutil.iter_modules(benchmarks.__path__)
                  if m.name.startswith("bench_"))


def _summary(name: str) -> str:
    """The first line of a benchmark module's docstring (read without importing it)."""
    import ast
    from pathlib import Path

    path = Path(benchmarks.__path__[0]) / f"bench_{name}.py"
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def usage() -> str:
    """The text of ``python -m benchmarks --help``."""
    lines = ["usage: python -m benchmarks [-h] [NAME ...]", "",
             "Run the benchmarks (all by default, else the named ones); results go to build/bench/.", "",
             "benchmarks:"]
    lines += [f"  {name:12s}{_summary(name)}" for name in available()]
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    """Run the named benchmarks (all when none is named).

    Parameters
    ----------
    argv : list of str
        Benchmark names (``batch`` or ``bench_batch``), or ``-h`` / ``--help``.

    Returns
    -------
    int
        0 when every benchmark met its targets, 1 when one did not, 2 for an unknown name or
        option (one line on stderr).
    """
    if any(a in ("-h", "--help") for a in argv):
        print(usage())
        return 0
    names = available()
    wanted = [a[len("bench_"):] if a.startswith("bench_") else a for a in argv]
    unknown = [a for a, w in zip(argv, wanted) if w not in names]
    if unknown:
        print(f"python -m benchmarks: unknown benchmark {unknown[0]!r}; expected one of {', '.join(names)}",
              file=sys.stderr)
        return 2
    status = 0
    for name in [n for n in names if n in wanted] if wanted else names:
        print(f"\n=== bench_{name} ===", flush=True)
        t0 = time.perf_counter()
        status |= int(importlib.import_module(f"benchmarks.bench_{name}").main([]) or 0)
        print(f"(bench_{name}: {time.perf_counter() - t0:.1f} s)", flush=True)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
