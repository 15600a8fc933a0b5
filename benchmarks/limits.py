"""Hardware limits of the closed-loop step, from a tiny C micro-benchmark built and run here.

Measured with the toolchain of the compiled batch path (same compiler, same flags), each the
best of five runs in the calling thread's CPU time (``CLOCK_THREAD_CPUTIME_ID``), so another
process sharing the core does not inflate it:

* ``div_ns``: nanoseconds per double division at full vector throughput (many independent
  divisions in flight, the loop vectorized like the lane kernel);
* ``store_gbs`` / ``nt_store_gbs``: single-core bandwidth of ordinary stores (each line is
  read for ownership first) and of non-temporal stores into a buffer much larger than the
  caches;
* ``read_gbs``: single-core streaming read bandwidth.

With the counts of one step (divisions in the generated statements, bytes recorded) these
give the reference lines of the benchmark: ``divider limit = divisions x div_ns`` per step
and core, ``bandwidth limit = bytes / bandwidth``.
"""

from __future__ import annotations

import ctypes
import subprocess
import tempfile
from pathlib import Path

_SOURCE = r"""
#include <stdlib.h>
#include <string.h>
#include <time.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
/* CPU time of the calling thread: time the thread spends descheduled on a loaded machine is not counted */
static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* ns per division: 64 independent lanes divided over and over (vectorized by the compiler) */
double sa_div_ns(long reps) {
  double a[64], d = 1.0000001, best = 1e30, sum = 0.0;
  long r, i, k;
  for (k = 0; k < 5; ++k) {
    double t0;
    for (i = 0; i < 64; ++i) a[i] = 1.0 + 1e-3 * i;
    t0 = now();
    for (r = 0; r < reps; ++r)
      for (i = 0; i < 64; ++i) a[i] = a[i] / d;
    t0 = now() - t0;
    if (t0 < best) best = t0;
    for (i = 0; i < 64; ++i) sum += a[i];
  }
  return sum > 0 ? best / (reps * 64.0) * 1e9 : -1.0;
}

/* GB/s of one core: 0 ordinary stores, 1 non-temporal stores, 2 reads, over n doubles */
volatile double sa_sink;
double sa_bandwidth(long n, int kind) {
  double* a = (double*)malloc(sizeof(double) * (size_t)n + 64);
  double* p = (double*)(((size_t)a + 63) & ~(size_t)63);
  double best = 1e30, acc[8] = {0};
  long i, k;
  if (!a) return -1.0;
  memset(p, 0, sizeof(double) * (size_t)(n - 8));
  for (k = 0; k < 5; ++k) {
    double t0 = now();
    if (kind == 0) {
      for (i = 0; i < n - 8; ++i) p[i] = (double)i;
    } else if (kind == 1) {
#if defined(__SSE2__)
      for (i = 0; i + 8 <= n - 8; i += 8) {
        __m128d v = _mm_set1_pd((double)i);
        _mm_stream_pd(p + i, v); _mm_stream_pd(p + i + 2, v); _mm_stream_pd(p + i + 4, v); _mm_stream_pd(p + i + 6, v);
      }
      _mm_sfence();
#else
      for (i = 0; i < n - 8; ++i) p[i] = (double)i;
#endif
    } else {
      for (i = 0; i + 8 <= n - 8; i += 8) {
        acc[0] += p[i]; acc[1] += p[i + 1]; acc[2] += p[i + 2]; acc[3] += p[i + 3];
        acc[4] += p[i + 4]; acc[5] += p[i + 5]; acc[6] += p[i + 6]; acc[7] += p[i + 7];
      }
    }
    t0 = now() - t0;
    if (t0 < best) best = t0;
    sa_sink = acc[0] + acc[1] + acc[2] + acc[3] + acc[4] + acc[5] + acc[6] + acc[7] + p[n / 2];
  }
  free(a);
  return 8.0 * (double)(n - 8) / best / 1e9;
}
"""


def measure(n_doubles: int = 1 << 25, reps: int = 200_000) -> dict:
    """Build and run the micro-benchmark with the batch path's toolchain.

    Parameters
    ----------
    n_doubles : int
        Buffer size of the bandwidth runs (default 256 MB, far beyond the caches).
    reps : int
        Repetitions of the 64 divisions.

    Returns
    -------
    dict
        ``div_ns``, ``store_gbs``, ``nt_store_gbs``, ``read_gbs``, ``isa``, ``flags``.
    """
    from symadapt import _compiled

    tc = _compiled.toolchain()
    with tempfile.TemporaryDirectory() as tmp:
        c, so = Path(tmp, "limits.c"), Path(tmp, "limits.so")
        c.write_text(_SOURCE)
        flags = [f for f in tc.flags if f != "-std=c99"] + ["-std=gnu99"]
        proc = subprocess.run([tc.compiler, *flags, str(c), "-o", str(so)], capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(proc.stderr)
        lib = ctypes.CDLL(str(so))
        lib.sa_div_ns.restype = ctypes.c_double
        lib.sa_div_ns.argtypes = [ctypes.c_long]
        lib.sa_bandwidth.restype = ctypes.c_double
        lib.sa_bandwidth.argtypes = [ctypes.c_long, ctypes.c_int]
        out = dict(div_ns=lib.sa_div_ns(reps), store_gbs=lib.sa_bandwidth(n_doubles, 0),
                   nt_store_gbs=lib.sa_bandwidth(n_doubles, 1), read_gbs=lib.sa_bandwidth(n_doubles, 2))
    out.update(isa=tc.isa, flags=" ".join(tc.vector_flags))
    return out


def step_counts(cl) -> dict:
    """Operation counts of one closed-loop step, read from CasADi's generated statements.

    Parameters
    ----------
    cl : symadapt.controller.ClosedLoop
        The loop.

    Returns
    -------
    dict
        ``divisions``, ``sqrt`` and ``flops`` (+ - * / and sqrt) of the step.
    """
    import os
    import re

    import casadi as cs

    from symadapt._compiled import lanes

    with tempfile.TemporaryDirectory() as tmp:
        gen = cs.CodeGenerator("s.c", {"with_header": False})
        gen.add(cl.step_function)
        gen.generate(tmp + os.sep)
        body = lanes.function_body(Path(tmp, "s.c").read_text(), cl.step_function.name()) or []
    ops = [re.match(r"a\d+=\(a\d+([-+*/])a\d+\);", s) for s in body]
    sq = sum(1 for s in body if "casadi_sq(" in s)
    div = sum(1 for m in ops if m and m[1] == "/")
    sqrt = sum(1 for s in body if "sqrt(" in s)
    return dict(divisions=div, sqrt=sqrt, flops=sum(1 for m in ops if m) + sq + sqrt)
