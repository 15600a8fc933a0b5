"""``symadapt check`` cold and from its proof cache: wall and CPU time of the command.

Runs ``symadapt check --quiet --json`` as a user does (a new process: imports, laws, pool,
report) in a fresh cache directory ($SYMADAPT_CACHE_DIR, removed afterwards unless
``--cache-dir`` names one):

  1. cold: nothing cached (the closed-loop library compiled, every claim checked, the proof
     cache filled);
  2. warm: the same command again, the law unchanged: every check answered from the cache;
     its results must equal the cold run's, field by field;
  3. with ``--afresh``, ``--no-cache`` in the same directory: every claim checked again, the
     library already compiled (the cold figure without the compile).

CPU time is that of the command and its worker processes (``RUSAGE_CHILDREN``). The targets
(issue figures, 2 cores): warm <= 5 s wall, cold <= 40 s wall, for the default check (every
claim, every variant, d = 1, 2, 3); with a subset (``--d``, ``--claim``, ``--variant``,
``--quick``) they are printed but not evaluated. Writes build/bench/check.json.

    python -m benchmarks check [--jobs N] [--afresh] [--d 1,2,3] [--claim ID ...] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks import machine

WARM_TARGET_S = 5.0
COLD_TARGET_S = 40.0


def _children_cpu() -> float:
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _run(args: list[str], cache_dir: Path, json_path: Path) -> dict:
    """One ``symadapt check`` in a new process: wall, CPU, exit code and its JSON report."""
    env = dict(os.environ, SYMADAPT_CACHE_DIR=str(cache_dir))
    t0, c0 = time.perf_counter(), _children_cpu()
    proc = subprocess.run([sys.executable, "-m", "symadapt.cli", "check", "--quiet", "--json", str(json_path),
                           *args], capture_output=True, text=True, env=env)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    report = json.loads(json_path.read_text()) if json_path.exists() else None
    if proc.returncode != 0:
        print(proc.stdout[-2000:], proc.stderr[-2000:], sep="\n", file=sys.stderr)
    return dict(wall_s=wall, cpu_s=cpu, exit=proc.returncode, report=report)


def main(argv) -> int:
    """Time the cold and the warm check; 0 when both pass, the warm one answers every check
    from the cache with the cold results, and (for the default check) the targets are met.

    Parameters
    ----------
    argv : list of str
        ``--jobs N``, ``--afresh``, ``--cache-dir DIR``, ``--out DIR`` and the subset options
        of ``symadapt check`` (``--d``, ``--claim``, ``--variant``, ``--quick``).

    Returns
    -------
    int
    """
    p = argparse.ArgumentParser(prog="python -m benchmarks check")
    p.add_argument("--jobs", type=int, default=None, help="worker processes of the check (default: every core)")
    p.add_argument("--afresh", action="store_true", help="also time --no-cache after the warm run")
    p.add_argument("--cache-dir", default=None,
                   help="the cache directory used (default: a fresh temporary one, removed afterwards)")
    p.add_argument("--out", default="build/bench")
    p.add_argument("--d", default=None, help="as symadapt check --d (a subset: targets not evaluated)")
    p.add_argument("--claim", action="append", default=[], help="as symadapt check --claim (repeatable)")
    p.add_argument("--variant", action="append", default=[], help="as symadapt check --variant (repeatable)")
    p.add_argument("--quick", action="store_true", help="as symadapt check --quick")
    a = p.parse_args(argv)
    subset = [*(["--d", a.d] if a.d else []), *(x for c in a.claim for x in ("--claim", c)),
              *(x for v in a.variant for x in ("--variant", v)), *(["--quick"] if a.quick else [])]
    args = [*subset, *(["--jobs", str(a.jobs)] if a.jobs else [])]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    own = a.cache_dir is None
    cache_dir = Path(tempfile.mkdtemp(prefix="symadapt-bench-check-")) if own else Path(a.cache_dir)
    runs = {}
    try:
        for label, extra in (("cold", []), ("warm", []), *((("afresh", ["--no-cache"]),) if a.afresh else ())):
            runs[label] = _run([*args, *extra], cache_dir, out / f"check_{label}.json")
            r = runs[label]
            cached = r["report"]["cached"] if r["report"] else None
            n = len(r["report"]["results"]) if r["report"] else None
            print(f"{label:7s} {r['wall_s']:8.1f} s wall {r['cpu_s']:8.1f} s CPU  exit {r['exit']}  "
                  f"{cached} of {n} from the cache", flush=True)
    finally:
        if own:
            shutil.rmtree(cache_dir, ignore_errors=True)
    cold, warm = runs["cold"], runs["warm"]
    ok = all(r["exit"] == 0 and r["report"] is not None for r in runs.values())
    same = ok and warm["report"]["results"] == cold["report"]["results"]
    all_cached = ok and warm["report"]["cached"] == len(warm["report"]["results"])
    print(f"warm results equal to the cold ones: {same}; every warm check from the cache: {all_cached}")
    targets = [(f"symadapt check, unchanged law (cache) <= {WARM_TARGET_S:g} s wall", warm["wall_s"] <= WARM_TARGET_S,
                f"{warm['wall_s']:.1f} s, {warm['cpu_s']:.1f} s CPU"),
               (f"symadapt check cold <= {COLD_TARGET_S:g} s wall", cold["wall_s"] <= COLD_TARGET_S,
                f"{cold['wall_s']:.1f} s, {cold['cpu_s']:.1f} s CPU")]
    for name, met, value in targets:
        state = "not evaluated (a subset)" if subset else ("met" if met else "NOT met")
        print(f"target {name}: {state} ({value})")
    info = dict(machine=machine.info(), args=args, cache_dir=None if own else str(cache_dir),
                runs={k: {x: y for x, y in v.items() if x != "report"} | dict(
                    cached=v["report"]["cached"] if v["report"] else None,
                    checks=len(v["report"]["results"]) if v["report"] else None) for k, v in runs.items()},
                warm_equals_cold=same, warm_all_cached=all_cached,
                targets=[dict(target=n, met=bool(m), evaluated=not subset, value=v) for n, m, v in targets])
    (out / "check.json").write_text(json.dumps(info, indent=2))
    print(f"wrote {out / 'check.json'}")
    if not (ok and same and all_cached):
        return 1
    return 0 if subset or all(m for _, m, _ in targets) else 1
