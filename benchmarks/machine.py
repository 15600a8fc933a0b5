"""The machine a benchmark ran on, and CPU-time stopwatches.

Every benchmark prints :func:`describe` in its header and stores :func:`info` in its JSON, so
a table says which CPU (model, cores, vector extensions) and how loaded the machine was.
Timings are CPU time where a number per core is quoted (:func:`cpu_seconds`), which a
shared machine's load inflates much less than the wall clock.
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path


def cpu_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``, else ``platform.processor()``, else "unknown CPU")."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def vector_extensions() -> list[str]:
    """The x86 vector extensions the CPU reports (AVX2, AVX-512F, FMA), in that order; [] elsewhere."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return []
    flags = next((line.split(":", 1)[1].split() for line in text.splitlines() if line.startswith("flags")), [])
    return [name for flag, name in (("avx2", "AVX2"), ("avx512f", "AVX-512F"), ("fma", "FMA")) if flag in flags]


def load_average() -> float | None:
    """The 1-minute load average, or None where the system has none."""
    try:
        return float(os.getloadavg()[0])
    except (OSError, AttributeError):
        return None


def info() -> dict:
    """``cpu``, ``cores``, ``vector`` (list of str), ``load`` (1-minute, or None), ``python``."""
    return dict(cpu=cpu_name(), cores=os.cpu_count(), vector=vector_extensions(), load=load_average(),
                python=platform.python_version())


def describe() -> str:
    """One line: CPU model, cores, vector extensions and the load average."""
    d = info()
    load = "" if d["load"] is None else f", load average {d['load']:.2f}"
    vec = f" ({', '.join(d['vector'])})" if d["vector"] else ""
    return f"{d['cpu']}{vec}, {d['cores']} cores{load}"


def cpu_seconds(fn) -> tuple[float, float]:
    """Run ``fn()`` once: (CPU seconds of this process, all its threads; wall seconds)."""
    c0, w0 = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c0, time.perf_counter() - w0
