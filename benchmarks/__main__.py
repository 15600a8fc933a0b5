"""Run every benchmark module ``benchmarks/bench_*.py`` (each has ``main(argv) -> int``).

    python -m benchmarks                                  # all
    python -m benchmarks batch                            # only bench_batch.py
    python -m benchmarks batch codegen                    # those two
    python -m benchmarks batch --runs 200 --repeat 3      # options go to the benchmark named before them
    python -m benchmarks batch --help                     # that benchmark's own options
    python -m benchmarks --help                           # the list of benchmarks

Each name is followed by the options of that benchmark, up to the next name. An unknown
name, or an option before any name, is an error (exit 2, one line), not an empty run.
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
    lines = ["usage: python -m benchmarks [-h] [NAME [OPTION ...]] ...", "",
             "Run the benchmarks (all by default, else the named ones, each with the options that follow",
             "its name); results go to build/bench/. NAME --help lists a benchmark's options.", "",
             "benchmarks:"]
    lines += [f"  {name:12s}{_summary(name)}" for name in available()]
    return "\n".join(lines)


def parse(argv: list[str]) -> list[tuple[str, list[str]]]:
    """The benchmarks named in ``argv``, each with the options that follow it.

    Parameters
    ----------
    argv : list of str
        ``NAME [OPTION ...] NAME [OPTION ...] ...``; a name is ``batch`` or ``bench_batch``.

    Returns
    -------
    list of (str, list of str)
        (name, its options) in order; every benchmark with no options when ``argv`` is empty.

    Raises
    ------
    ValueError
        An option before the first name (the message says so).
    """
    names = available()
    runs: list[tuple[str, list[str]]] = []
    for arg in argv:
        name = arg[len("bench_"):] if arg.startswith("bench_") else arg
        if name in names:
            runs.append((name, []))
        elif runs and arg.startswith("-"):
            runs[-1][1].append(arg)
        elif runs and runs[-1][1] and runs[-1][1][-1].startswith("-") and "=" not in runs[-1][1][-1]:
            runs[-1][1].append(arg)  # the value of the option before it
        elif not runs and arg.startswith("-"):
            raise ValueError(f"option {arg!r} before any benchmark name; write NAME {arg} ...")
        else:
            raise ValueError(f"unknown benchmark {arg!r}; expected one of {', '.join(names)}")
    return runs or [(n, []) for n in names]


def main(argv: list[str]) -> int:
    """Run the named benchmarks (all when none is named), each with its options.

    Parameters
    ----------
    argv : list of str
        Benchmark names (``batch`` or ``bench_batch``), each followed by its options, or
        ``-h`` / ``--help`` alone.

    Returns
    -------
    int
        0 when every benchmark met its targets, 1 when one did not, 2 for an unknown name or
        misplaced option (one line on stderr), or a benchmark's own exit status for its bad
        options.
    """
    if argv and argv[0] in ("-h", "--help"):
        print(usage())
        return 0
    try:
        runs = parse(argv)
    except ValueError as exc:
        print(f"python -m benchmarks: {exc}", file=sys.stderr)
        return 2
    from benchmarks import machine

    print(f"machine: {machine.describe()}", flush=True)
    status = 0
    for name, options in runs:
        print(f"\n=== bench_{name}{''.join(' ' + o for o in options)} ===", flush=True)
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            status |= int(importlib.import_module(f"benchmarks.bench_{name}").main(options) or 0)
        except SystemExit as exc:  # argparse: --help (0) or a bad option (2, its message printed)
            code = exc.code if isinstance(exc.code, int) else 2
            if code:
                return code
            continue
        print(f"(bench_{name}: {time.perf_counter() - t0:.1f} s wall, {time.process_time() - c0:.1f} s CPU "
              "of this process)", flush=True)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
