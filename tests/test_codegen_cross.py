"""The float build cross-compiled for Cortex-M4 and run under qemu-arm user mode.

Needs arm-none-eabi-gcc (with newlib) and qemu-arm; skipped cleanly otherwise. The object is
compiled for -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard. qemu 7.2's user
mode aborts when asked for -cpu cortex-m4 (an M-profile CPU has no Linux user mode), so the
Thumb-2 + single-precision VFP code runs on an A-profile CPU model (QEMU_CPU, cortex-a15)
that implements the same instructions; I/O goes through two Linux system calls (write,
exit), no semihosting. The results must equal the host's float build bit for bit.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from _codegen_support import GCC, UpdateLib, random_inputs

from symadapt import codegen as cg

ARM_GCC = shutil.which("arm-none-eabi-gcc")
QEMU = shutil.which("qemu-arm")
pytestmark = [
    pytest.mark.cross,
    pytest.mark.codegen,
    pytest.mark.skipif(ARM_GCC is None, reason="arm-none-eabi-gcc not found (apt-get install "
                       "gcc-arm-none-eabi libnewlib-arm-none-eabi)"),
]
ARM_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-O2",
             "-ffp-contract=off", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror")
QEMU_CPU = "cortex-a15"

SYSCALLS = r"""
/* Linux EABI system calls for qemu-arm user mode: write(2) and exit(2); no libc I/O */
static long sys3(long n, long a, long b, long c)
{
    register long r0 __asm__("r0") = a;
    register long r1 __asm__("r1") = b;
    register long r2 __asm__("r2") = c;
    register long r7 __asm__("r7") = n;
    __asm__ volatile("svc 0" : "+r"(r0) : "r"(r1), "r"(r2), "r"(r7) : "memory");
    return r0;
}
static void put_hex(unsigned long u)
{
    static const char h[] = "0123456789abcdef";
    char b[9];
    int i;
    for (i = 0; i < 8; ++i) {
        b[i] = h[(u >> (28 - 4 * i)) & 15u];
    }
    b[8] = ' ';
    (void)sys3(4, 1, (long)b, 9);
}
"""

MAIN = r"""
#include <string.h>
#include "{p}.h"
{syscalls}
static const unsigned long inputs[{n}][{k}] = {{
{rows}
}};
static {p}_real as_real(unsigned long u)
{{
    {p}_real x;
    unsigned int w = (unsigned int)u;
    memcpy(&x, &w, sizeof x);
    return x;
}}
static unsigned long as_word({p}_real x)
{{
    unsigned int w;
    memcpy(&w, &x, sizeof w);
    return w;
}}
void _start(void)
{{
    long r;
    int i;
    for (r = 0; r < {n}; ++r) {{
        {p}_state s, t;
        {p}_diag dg;
        {p}_real chi[{P}_NCHI];
        int status;
        for (i = 0; i < {P}_D; ++i) {{
            s.theta[i] = as_real(inputs[r][i]);
        }}
        s.b = as_real(inputs[r][{P}_D]);
        s.D = as_real(inputs[r][{P}_D + 1]);
        s.eps = as_real(inputs[r][{P}_D + 2]);
        for (i = 0; i < {P}_NCHI; ++i) {{
            chi[i] = as_real(inputs[r][{P}_NEST + i]);
        }}
        status = {p}_step(&s, chi, as_real(inputs[r][{k} - 2]), as_real(inputs[r][{k} - 1]), &t, &dg);
        put_hex((unsigned long)status);
        for (i = 0; i < {P}_D; ++i) {{
            put_hex(as_word(t.theta[i]));
        }}
        put_hex(as_word(t.b));
        put_hex(as_word(t.D));
        put_hex(as_word(t.eps));
        put_hex(as_word(dg.gamma));
        put_hex(as_word(dg.ebar));
        put_hex(as_word(dg.f0));
        put_hex(as_word(dg.D0));
        put_hex(as_word(dg.norm2));
        put_hex((unsigned long)(dg.active + 1));
        (void)sys3(4, 1, (long)"\n", 1);
    }}
    for (;;) {{
        (void)sys3(1, 0, 0, 0);
    }}
}}
"""


def _arm(args, **kw):
    proc = subprocess.run([ARM_GCC, *args], capture_output=True, text=True, **kw)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def test_cortex_m4_object_is_single_precision(tmp_path):
    """The float object compiles for Cortex-M4 with the strict flags and calls no double
    helper (__aeabi_d*, i.e. software double arithmetic) and no libm/libc function."""
    code = cg.generate(tmp_path, prefix="m4", precision=cg.Precision.FLOAT)
    obj = tmp_path / "m4.o"
    _arm([*ARM_FLAGS, "-fstack-usage", "-c", str(code.source), "-o", str(obj)], cwd=tmp_path)
    nm = subprocess.run([ARM_GCC.replace("gcc", "nm"), str(obj)], capture_output=True, text=True,
                        check=True).stdout
    undefined = {ln.split()[-1] for ln in nm.splitlines() if ln.split()[0] == "U"}
    assert not [u for u in undefined if u.startswith("__aeabi_d") or u.endswith("df2") or u.endswith("df")]
    assert undefined <= {"fabsf"}, undefined
    size = subprocess.run([ARM_GCC.replace("gcc", "size"), "-A", str(obj)], capture_output=True, text=True,
                          check=True).stdout
    text = [int(ln.split()[1]) for ln in size.splitlines() if ln.startswith(".text")]
    assert text and 0 < sum(text) < 4096  # the whole d = 1 update law fits in well under 4 KiB
    sections = {ln.split()[0]: int(ln.split()[1]) for ln in size.splitlines() if ln.startswith(".")}
    assert sections.get(".data", 0) == 0 and sections.get(".bss", 0) == 0  # no static state
    su = (tmp_path / "m4.su").read_text()
    stack = {ln.split("\t")[0].rsplit(":", 1)[-1]: int(ln.split("\t")[1]) for ln in su.splitlines()}
    assert 0 < stack["m4_step"] <= 256 and all(ln.endswith("static") for ln in su.splitlines())


@pytest.mark.skipif(QEMU is None, reason="qemu-arm not found (apt-get install qemu-user)")
@pytest.mark.skipif(GCC is None, reason="gcc not found: no host results to compare with")
def test_qemu_matches_host_bit_for_bit(tmp_path):
    d = 1
    code = cg.generate(tmp_path / "gen", prefix="m4", precision=cg.Precision.FLOAT, d=d)
    rng = np.random.default_rng(11)
    est, chi, g, y = (a.astype(np.float32) for a in random_inputs(rng, 1500, d))
    specials = np.array([0.0, -0.0, np.inf, np.nan, 1e-45, 1e38], dtype=np.float32)
    est[:60, 0] = np.tile(specials, 10)
    chi[60:120, 1] = np.tile(specials, 10)
    y[120:180] = np.tile(specials, 10)
    rows = np.concatenate([est, chi, g[:, None], y[:, None]], axis=1).astype(np.float32)
    words = rows.view(np.uint32)
    text = ",\n".join("{" + ", ".join(f"0x{w:08x}ul" for w in row) + "}" for row in words)
    main = tmp_path / "qmain.c"
    main.write_text(MAIN.format(p="m4", P="M4", syscalls=SYSCALLS, n=len(rows), k=rows.shape[1], rows=text))
    elf = tmp_path / "qemu.elf"
    _arm([*ARM_FLAGS, "-nostartfiles", "-nostdlib", f"-I{code.out_dir}", str(main),
          str(code.source), "-o", str(elf), "-lgcc"])
    run = subprocess.run([QEMU, "-cpu", QEMU_CPU, str(elf)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    got = np.array([[int(w, 16) for w in ln.split()] for ln in run.stdout.splitlines()], dtype=np.uint64)
    assert got.shape == (len(rows), 1 + d + 3 + 5 + 1)
    host = UpdateLib(code, tmp_path)(est, chi, g, y)
    assert np.array_equal(got[:, 0], host["status"])
    vals = got[:, 1:-1].astype(np.uint32).view(np.float32).astype(np.float64)
    ref = np.concatenate([host["estimate_next"], np.stack([host[k] for k in
                                                             ("gamma", "ebar", "f0", "D0", "norm2")], 1)], 1)
    same = (vals == ref) | (np.isnan(vals) & np.isnan(ref))
    assert same.all(), f"{(~same).sum()} values differ"
    assert np.array_equal(got[:, -1].astype(np.int64) - 1, host["active"].astype(np.int64))
    assert (host["status"] == 0).sum() > 1000
