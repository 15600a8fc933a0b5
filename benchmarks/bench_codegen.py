"""Generated C update law: ns per update for d in {1, 2, 5, 10, 20}, double and float.

For each configuration the benchmark generates the update law with symadapt.codegen, compiles a
timing harness that #includes the generated NAME.c (flags of the generated Makefile: -O2
-ffp-contract=off), and measures in the same run:

- ``step``: ns per NAME_step call (wrapper: input checks, packing, kernel, output checks), the
  state carried from one call to the next as in a control loop, chi/g/y cycling through 4096
  pre-drawn samples (about half of them outside the dead zone);
- ``kernel``: ns per call of the CasADi kernel alone, on the same data;
- the machine's scalar floating-point add/multiply throughput and division latency, measured by
  the same harness, giving a lower-bound estimate of the time the minimal arithmetic of one update
  needs: (F(d) - 1) * t_op + t_div, with F(d) the operation count below and one division on the
  critical path.

Minimal operation count F(d) of one update (15)-(24) (what any implementation must do):
ebar (16): d+1 multiplies and d+1 subtractions; D0 (21): 2; |ebar|, compare, f0 (15): 3;
||w||^2 (20): d+2 squares and d+2 additions; f0 / ||w||^2: 1 division; the policy test of (25)
(sign(ebar), c_t = step sign u: 2, b + gamma c: 2, two |.|, rho |b|, compare): 9; gamma * step:
1; the update (22)-(24) with the sign folded into the step (1): d+1 multiply-adds for theta and
b (2(d+1)), 2 for D, 1 for eps. Total F(d) = 6d + 28.
``ops`` is the number of arithmetic operations in the generated kernel (counted in its source),
which also evaluates the unused branch of the gain policy (if_else evaluates both sides in C).

Target (the quality bars of docs/architecture.md): <= 20 ns per update for d = 1.
Writes build/bench/codegen.csv and codegen.json; with arm-none-eabi-gcc present, also the
Cortex-M4 .text size of the float builds.
"""

from __future__ import annotations

import csv
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

DIMS = (1, 2, 5, 10, 20)
TARGET_NS_D1 = 20.0
SAMPLES = 4096
ROUNDS = 15
OPT_LEVELS = ("-O2", "-O3")
OUT = Path("build/bench")

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{p}.c"

static double now(void)
{{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}}

#define NS {ns}
#define ROUNDS {rounds}
static {p}_real chi[NS][{P}_NCHI], gs[NS], ys[NS];
static volatile {p}_real sink;

static {p}_state initial(void)
{{
    {p}_state s;
    int i;
    for (i = 0; i < {P}_D; ++i) {{
        s.theta[i] = ({p}_real)(0.5 / (i + 1));
    }}
    s.b = 2;
    s.D = 0;
    s.eps = 0;
    return s;
}}

/* the state carried from call to call, as in a control loop (latency) */
static double step_chained(long reps, long *active)
{{
    {p}_state s = initial();
    {p}_diag dg;
    long k;
    double t0 = now();
    for (k = 0; k < reps; ++k) {{
        long j = k & (NS - 1);
        (void){p}_step(&s, chi[j], gs[j], ys[j], &s, &dg);
        *active += dg.active;
    }}
    t0 = now() - t0;
    sink += s.b;
    return t0;
}}

/* every call from the same state (independent updates: throughput) */
static double step_independent(long reps, long *active)
{{
    {p}_state s = initial(), t;
    {p}_diag dg;
    {p}_real acc = 0;
    long k;
    double t0 = now();
    for (k = 0; k < reps; ++k) {{
        long j = k & (NS - 1);
        (void){p}_step(&s, chi[j], gs[j], ys[j], &t, &dg);
        acc += t.b;
        *active += dg.active;
    }}
    t0 = now() - t0;
    sink += acc;
    return t0;
}}

/* the CasADi kernel alone, chained */
static double kernel_chained(long reps)
{{
    {p}_state s0 = initial();
    {p}_real est[{P}_NEST], est_next[{P}_NEST], out[6], gv, yv;
    const {p}_real *arg[8];
    {p}_real *res[8];
    long k;
    int i;
    double t0;
    {p}_pack(&s0, est);
    res[0] = est_next;
    for (i = 0; i < 6; ++i) {{
        res[i + 1] = &out[i];
    }}
    t0 = now();
    for (k = 0; k < reps; ++k) {{
        long j = k & (NS - 1);
        gv = gs[j];
        yv = ys[j];
        arg[0] = est;
        arg[1] = chi[j];
        arg[2] = &gv;
        arg[3] = &yv;
        (void){kernel}(arg, res, 0, 0, 0);
        for (i = 0; i < {P}_NEST; ++i) {{
            est[i] = est_next[i];
        }}
    }}
    t0 = now() - t0;
    sink += est[{P}_D];
    return t0;
}}

/* scalar add/multiply throughput (4 independent chains, 2 ops each) and division latency */
static double ops(long reps)
{{
    volatile {p}_real seedv = ({p}_real)1.0000001;
    {p}_real a = seedv, x0 = a, x1 = a, x2 = a, x3 = a, c = ({p}_real)1e-7;
    long k;
    double t0 = now();
    for (k = 0; k < reps; ++k) {{
        x0 = x0 * a + c;
        x1 = x1 * a - c;
        x2 = x2 * a + c;
        x3 = x3 * a - c;
    }}
    t0 = now() - t0;
    sink += x0 + x1 + x2 + x3;
    return t0 / 8.0;
}}

static double divs(long reps)
{{
    volatile {p}_real seedv = ({p}_real)1.0000001;
    {p}_real a = seedv, x0 = a, c = ({p}_real)1e-7;
    long k;
    double t0 = now();
    for (k = 0; k < reps; ++k) {{
        x0 = c / x0 + a;
    }}
    t0 = now() - t0;
    sink += x0;
    return t0 / 2.0;
}}

#define BEST(var, expr) do {{ double t_ = (expr); if (t_ < (var)) (var) = t_; }} while (0)

int main(int argc, char **argv)
{{
    long reps = argc > 1 ? atol(argv[1]) : 200000L, k, act_c = 0, act_i = 0;
    int i, r;
    unsigned long seed = 12345u;
    double bc = 1e30, bi = 1e30, bk = 1e30, bo = 1e30, bd = 1e30;
    for (k = 0; k < NS; ++k) {{
        double y = 0;
        for (i = 0; i < {P}_NCHI; ++i) {{
            seed = (seed * 1103515245ul + 12345ul) & 0x7ffffffful;
            chi[k][i] = ({p}_real)((double)seed / 1073741824.0 - 1.0);
            y += (i < {P}_D ? 0.6 / (i + 1) : 2.1) * (double)chi[k][i];
        }}
        seed = (seed * 1103515245ul + 12345ul) & 0x7ffffffful;
        gs[k] = ({p}_real)(0.2 * (double)((seed >> 8) % 1000u) / 1000.0);
        ys[k] = ({p}_real)(y + 0.1 * ((double)((seed >> 4) % 997u) / 498.5 - 1.0));
    }}
    for (r = 0; r < ROUNDS; ++r) {{
        BEST(bc, step_chained(reps, &act_c));
        BEST(bi, step_independent(reps, &act_i));
        BEST(bk, kernel_chained(reps));
        BEST(bo, ops(reps));
        BEST(bd, divs(reps));
    }}
    printf("%.4f %.4f %.4f %.4f %.4f %.4f %.4f\n", 1e9 * bc / reps, 1e9 * bi / reps, 1e9 * bk / reps,
           1e9 * bo / reps, 1e9 * bd / reps, (double)act_c / ((double)reps * ROUNDS),
           (double)act_i / ((double)reps * ROUNDS));
    return 0;
}}
"""


def _count_ops(kernel_c: str) -> int:
    """Arithmetic operations in the generated kernel: binary + - * / and the helpers."""
    ops = 0
    for line in kernel_c.splitlines():
        m = re.match(r"\s*a\d+=(.*);", line)
        if not m:
            continue
        rhs = m.group(1)
        if re.fullmatch(r"\(a\d+[-+*/]a\d+\)", rhs) or re.fullmatch(r"\(-a\d+\)", rhs):
            ops += 1
        elif re.match(r"casadi_(sq|fabs|sign)\(", rhs):
            ops += 1
    return ops


def _m4_text(cg, tmp: Path, d: int) -> int | None:
    arm = shutil.which("arm-none-eabi-gcc")
    if arm is None:
        return None
    code = cg.generate(tmp / f"m4_{d}", prefix="m4", precision=cg.Precision.FLOAT, d=d)
    obj = tmp / f"m4_{d}.o"
    proc = subprocess.run([arm, "-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-O2",
                           "-ffp-contract=off", "-std=c99", "-c", str(code.source), "-o", str(obj)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        return None
    size = subprocess.run([arm.replace("gcc", "size"), "-A", str(obj)], capture_output=True, text=True).stdout
    return sum(int(ln.split()[1]) for ln in size.splitlines() if ln.startswith(".text"))


def main(argv) -> int:
    from symadapt import codegen as cg

    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        print("bench_codegen: no C compiler found; nothing measured")
        return 0
    reps = int(argv[0]) if argv else 200_000
    rows = []
    with tempfile.TemporaryDirectory() as tmpname:
        tmp = Path(tmpname)
        for precision in cg.Precision:
            for d in DIMS:
                code = cg.generate(tmp / f"{precision.value}_{d}", prefix="bn", precision=precision, d=d)
                src = code.source.read_text()
                kernel_c = src.split("part 1: CasADi kernel")[1].split("part 2: wrapper")[0]
                kname = re.search(r"static int (casadi_f\d+)\(", kernel_c).group(1)
                harness = code.out_dir / "bench.c"
                harness.write_text(HARNESS.format(p="bn", P="BN", ns=SAMPLES, rounds=ROUNDS, kernel=kname))
                timings = {}
                for opt in OPT_LEVELS:
                    exe = code.out_dir / f"bench{opt}"
                    proc = subprocess.run([gcc, opt, "-std=c99", "-ffp-contract=off", f"-I{code.out_dir}",
                                           str(harness), "-o", str(exe), "-lm"],
                                          capture_output=True, text=True)
                    if proc.returncode != 0:
                        print(proc.stderr, file=sys.stderr)
                        return 1
                    out = subprocess.run([str(exe), str(reps)], capture_output=True, text=True,
                                         check=True).stdout
                    timings[opt] = list(map(float, out.split()))
                step_ns, indep_ns, kernel_ns, op_ns, div_ns, active, active_i = timings["-O2"]
                flops = 6 * d + 28
                est_ns = (flops - 1) * op_ns + div_ns
                rows.append(dict(precision=precision.value, d=d, step_ns=step_ns, independent_ns=indep_ns,
                                 kernel_ns=kernel_ns, step_ns_O3=timings["-O3"][0],
                                 independent_ns_O3=timings["-O3"][1], kernel_ns_O3=timings["-O3"][2],
                                 min_flops=flops, kernel_ops=_count_ops(kernel_c), t_op_ns=op_ns,
                                 t_div_ns=div_ns,
                                 min_estimate_ns=est_ns, ratio=step_ns / est_ns,
                                 active_chained=active, active_independent=active_i,
                                 m4_text_bytes=(_m4_text(cg, tmp, d) if precision is cg.Precision.FLOAT
                                                else None)))
    hdr = (f"{'prec':>6} {'d':>3} | {'chained':>7} {'indep.':>7} {'kernel':>7} | {'chained':>7} "
           f"{'indep.':>7} "
           f"{'kernel':>7} | {'F(d)':>5} {'ops':>4} {'est':>6} {'ch/est':>6} | {'active':>9} {'M4 .text':>8}")
    print(f"generated C update law: ns per update, best of {ROUNDS} timings of {reps} updates each "
          f"(gcc, -ffp-contract=off)")
    print("  chained: NAME_step with the state carried over (a control loop); indep.: NAME_step always from "
          "the same state (throughput);")
    print("  kernel: the CasADi kernel alone, chained; F(d): minimal operation count; ops: operations in "
          "the kernel; est: lower-bound")
    print("  time of F(d) operations on this machine; active: fraction of updates outside the dead zone "
          "(chained/indep.)")
    print(f"{'':>10} | {'-O2 (generated Makefile)':^23} | {'-O3':^23} |")
    print(hdr)
    for r in rows:
        m4 = "-" if r["m4_text_bytes"] is None else f"{r['m4_text_bytes']} B"
        print(f"{r['precision']:>6} {r['d']:>3} | {r['step_ns']:7.2f} {r['independent_ns']:7.2f} "
              f"{r['kernel_ns']:7.2f} | {r['step_ns_O3']:7.2f} {r['independent_ns_O3']:7.2f} "
              f"{r['kernel_ns_O3']:7.2f} | {r['min_flops']:5d} {r['kernel_ops']:4d} "
              f"{r['min_estimate_ns']:6.2f} "
              f"{r['ratio']:6.2f} | {r['active_chained']:4.2f}/{r['active_independent']:4.2f} {m4:>8}")
    for prec in ("double", "float"):
        r = next(r for r in rows if r["precision"] == prec)
        print(f"machine, {prec} (measured in the same run): t_op = {r['t_op_ns']:.3f} ns (add/multiply "
              f"throughput), t_div = {r['t_div_ns']:.3f} ns (division latency)")
    print("est ns = (F(d) - 1) t_op + t_div: a lower-bound estimate of the arithmetic alone")
    for prec in ("double", "float"):
        r = next(r for r in rows if r["precision"] == prec and r["d"] == 1)
        for mode, key in (("chained", "step_ns"), ("independent", "independent_ns"),
                          ("chained -O3", "step_ns_O3"), ("independent -O3", "independent_ns_O3")):
            ok = r[key] <= TARGET_NS_D1
            print(f"target d = 1, {prec}, {mode}: {r[key]:.2f} ns per update vs <= {TARGET_NS_D1:.0f} ns: "
                  f"{'met' if ok else 'NOT met'}")
    OUT.mkdir(parents=True, exist_ok=True)
    with (OUT / "codegen.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    summary = dict(target_ns_d1=TARGET_NS_D1, reps=reps, rounds=ROUNDS, rows=rows)
    (OUT / "codegen.json").write_text(json.dumps(summary, indent=2))
    print(f"wrote {OUT / 'codegen.csv'} and {OUT / 'codegen.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
