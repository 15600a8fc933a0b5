"""Helpers shared by the codegen tests: compile generated C, load it, evaluate in batch.

Not a test module (no test_ prefix). The batch harness below is test code: it loops over
inputs and calls the generated NAME_step; it holds no copy of the law.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

STRICT = ("-pedantic", "-Wall", "-Wextra", "-Werror")
# -ffp-contract=off: no fused multiply-add, so C rounds exactly like CasADi's evaluation
BUILD = ("-O2", "-fPIC", "-shared", "-ffp-contract=off")
SANITIZE = ("-fsanitize=address,undefined,float-divide-by-zero", "-fno-sanitize-recover=all", "-g")

GCC = shutil.which("gcc")
needs_gcc = pytest.mark.skipif(GCC is None, reason="gcc not found on PATH: generated C is not compiled")


def sanitizers_work(tmp: Path) -> bool:
    src = tmp / "probe.c"
    src.write_text("int main(void) { return 0; }\n")
    exe = tmp / "probe"
    proc = subprocess.run([GCC, *SANITIZE, str(src), "-o", str(exe)], capture_output=True)
    return proc.returncode == 0 and subprocess.run([str(exe)]).returncode == 0


def compile_c(sources, out: Path, *, std="c99", extra=(), shared=True, include=None, libs=("-lm",)):
    flags = [f"-std={std}", *STRICT, *(BUILD if shared else ("-O2", "-ffp-contract=off")), *extra]
    if include is not None:
        flags.append(f"-I{include}")
    proc = subprocess.run([GCC, *flags, *map(str, sources), "-o", str(out), *libs],
                          capture_output=True, text=True)
    assert proc.returncode == 0, f"gcc {' '.join(flags)} failed:\n{proc.stderr[-3000:]}"
    return out


UPDATE_HARNESS = r"""
#include "{p}.h"
/* n steps on independent inputs (a state of NEST entries: the estimate, then any extra
 * entries of the law); diag_out holds gamma, ebar, f0, D0, norm2, active */
void harness_batch(long n, const {p}_real *est, const {p}_real *chi, const {p}_real *g,
                   const {p}_real *y, {p}_real *est_out, {p}_real *diag_out, int *status)
{{
    long k;
    int i;
    for (k = 0; k < n; ++k) {{
        {p}_state s, t;
        {p}_diag dg;
        for (i = 0; i < {P}_D; ++i) {{
            s.theta[i] = est[k * {P}_NEST + i];
        }}
        s.b = est[k * {P}_NEST + {P}_D];
        s.D = est[k * {P}_NEST + {P}_D + 1];
        s.eps = est[k * {P}_NEST + {P}_D + 2];
#ifdef {P}_NEXTRA
        for (i = 0; i < {P}_NEXTRA; ++i) {{
            s.extra[i] = est[k * {P}_NEST + {P}_D + 3 + i];
        }}
#endif
        status[k] = {p}_step(&s, chi + k * {P}_NCHI, g[k], y[k], &t, &dg);
        for (i = 0; i < {P}_D; ++i) {{
            est_out[k * {P}_NEST + i] = t.theta[i];
        }}
        est_out[k * {P}_NEST + {P}_D] = t.b;
        est_out[k * {P}_NEST + {P}_D + 1] = t.D;
        est_out[k * {P}_NEST + {P}_D + 2] = t.eps;
#ifdef {P}_NEXTRA
        for (i = 0; i < {P}_NEXTRA; ++i) {{
            est_out[k * {P}_NEST + {P}_D + 3 + i] = t.extra[i];
        }}
#endif
        diag_out[6 * k] = dg.gamma;
        diag_out[6 * k + 1] = dg.ebar;
        diag_out[6 * k + 2] = dg.f0;
        diag_out[6 * k + 3] = dg.D0;
        diag_out[6 * k + 4] = dg.norm2;
        diag_out[6 * k + 5] = ({p}_real)dg.active;
    }}
}}
"""


class UpdateLib:
    """A generated update law compiled with the batch harness and loaded by ctypes."""

    def __init__(self, code, tmp: Path, *, std="c99", extra=(), objects=None, tag=""):
        """``objects``: link these object files (built elsewhere) instead of compiling the source."""
        p, P = code.prefix, code.prefix.upper()
        harness = tmp / "harness.c"
        harness.write_text(UPDATE_HARNESS.format(p=p, P=P))
        units = [code.source] if objects is None else list(objects)
        self.path = compile_c([*units, harness], tmp / f"lib{p}_{std}{tag}.so", std=std, extra=extra,
                              include=code.out_dir)
        self.dtype = np.float32 if code.precision.value == "float" else np.float64
        self.d = code.d
        self.n_estimate = code.law.n_estimate
        self._lib = ctypes.CDLL(str(self.path))
        self._fn = self._lib.harness_batch
        self._fn.restype = None
        self._fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * 7

    def __call__(self, est, chi, g, y):
        dt, n = self.dtype, len(g)
        est = np.ascontiguousarray(est, dtype=dt)
        chi = np.ascontiguousarray(chi, dtype=dt)
        g = np.ascontiguousarray(g, dtype=dt)
        y = np.ascontiguousarray(y, dtype=dt)
        est_out = np.empty((n, self.n_estimate), dtype=dt)
        diag = np.empty((n, 6), dtype=dt)
        status = np.empty(n, dtype=np.intc)
        self._fn(n, *(a.ctypes.data for a in (est, chi, g, y, est_out, diag, status)))
        names = ("gamma", "ebar", "f0", "D0", "norm2", "active")
        out = {k: diag[:, i].astype(np.float64) for i, k in enumerate(names)}
        out["estimate_next"] = est_out.astype(np.float64)
        out["status"] = status
        return out


def reference(law, est, chi, g, y):
    """The CasADi Function of the law evaluated (in double) on n inputs at once."""
    fn = law.casadi_function().map(len(g))
    res = fn(np.asarray(est, dtype=np.float64).T, np.asarray(chi, dtype=np.float64).T,
             np.asarray(g, dtype=np.float64)[None, :], np.asarray(y, dtype=np.float64)[None, :])
    names = ("estimate_next", "gamma", "ebar", "f0", "D0", "active", "norm2")
    out = {k: np.array(r) for k, r in zip(names, res, strict=True)}
    out["estimate_next"] = out["estimate_next"].T
    for k in names[1:]:
        out[k] = out[k].ravel()
    return out


def random_inputs(rng, n, d, *, wide=True):
    """n inputs of the law with magnitudes over many decades, both dead-zone sides and
    both branches of the gain policy represented."""
    if wide:
        mag = lambda size: 10.0 ** rng.uniform(-3, 3, size)  # noqa: E731
    else:
        mag = lambda size: rng.uniform(0.1, 2, size)  # noqa: E731
    sgn = lambda size: rng.choice([-1.0, 1.0], size)  # noqa: E731
    theta = sgn((n, d)) * mag((n, d))
    b = sgn(n) * mag(n)
    D = rng.uniform(0, 1, n) * mag(n) * (rng.random(n) < 0.8)
    eps = rng.uniform(0, 1, n) * mag(n) * (rng.random(n) < 0.8)
    chi = sgn((n, d + 1)) * mag((n, d + 1))
    g = rng.uniform(0, 2, n) * (rng.random(n) < 0.9)
    # y near the model output for a third of the cases (inside or at the dead zone edge)
    model = np.sum(np.concatenate([theta, b[:, None]], axis=1) * chi, axis=1)
    noise = sgn(n) * mag(n)
    near = rng.random(n) < 0.33
    y = np.where(near, model + (eps + D * g) * rng.uniform(-1.5, 1.5, n), model + noise)
    est = np.concatenate([theta, b[:, None], D[:, None], eps[:, None]], axis=1)
    return est, chi, g, y


EPS32 = float(np.finfo(np.float32).eps)


def float_error_units(law, est, chi, g, y, c, r):
    """Per-output error of a float build in units of float32 eps, relative to a first-order
    magnitude scale of each output, and the mask of samples at a switching boundary.

    Scales (from the reference values): ebar: |y| + sum |[theta, b]_i chi_i| (the terms of
    (16)); f0: that + D0 (15); D0, norm2: their own magnitude (sums of non-negative terms);
    gamma: |gamma| (1 + S_f0/|f0|) where gamma left the nominal value (gamma0 = -b/c_t
    inherits the relative error of f0); estimate_next_i: |p_i| + |Delta_i| + 2 gamma S_f0
    |w_i| / ||w||^2. Samples where the float build took the other branch of the dead zone
    (15) or of the gain policy (25) are returned in ``switch`` and excluded.
    """
    d = law.d
    est, chi = np.asarray(est), np.asarray(chi)
    s_ebar = np.abs(y) + np.sum(np.abs(est[:, : d + 1] * chi), axis=1)
    D0 = r["D0"]
    s_f0 = s_ebar + D0
    f0 = np.abs(r["f0"])
    gam = r["gamma"]
    with np.errstate(divide="ignore", invalid="ignore"):
        grow = np.where(f0 > 0, s_f0 / f0, 0.0)
    nominal = getattr(law.gain, "nominal", getattr(law.gain, "gamma", 1.0))
    s_gamma = np.abs(gam) * (1 + np.where(gam != nominal, grow, 0.0))
    w = np.concatenate([np.abs(chi), g[:, None], np.ones((len(g), 1))], axis=1)
    delta = r["estimate_next"] - est
    s_est = np.abs(est) + np.abs(delta) + 2 * np.abs(gam)[:, None] * s_f0[:, None] * w / r["norm2"][:, None]
    units = {}
    tiny = np.finfo(np.float64).tiny
    for k, s in (("ebar", s_ebar), ("f0", s_f0), ("D0", np.abs(D0)), ("norm2", np.abs(r["norm2"])),
                 ("gamma", s_gamma), ("estimate_next", s_est)):
        err = np.abs(c[k] - r[k])
        units[k] = np.where(err == 0, 0.0, err / (EPS32 * np.maximum(s, tiny)))
    cg = c["gamma"]
    switch = ((c["active"] != r["active"]) | ((cg == nominal) != (gam == nominal))
              | (np.abs(cg - gam) > 0.1 * np.abs(gam)))
    return units, switch


CONTROLLER_HARNESS = r"""
#include "{p}.h"
/* n independent controller steps; out: estimate_next (NEST), x_next (N), u_next, then
 * gamma, ebar, f0, D0, norm2, active */
void harness_ctrl(long n, const {p}_real *est, const {p}_real *x, const {p}_real *u, const {p}_real *y,
                  const {p}_real *g, const {p}_real *ystar, {p}_real *out, int *status)
{{
    const long w = {P}_NEST + {P}_N + 7;
    long k;
    int i;
    for (k = 0; k < n; ++k) {{
        {p}_state s, t;
        {p}_diag dg;
        {p}_real *o = out + k * w;
        for (i = 0; i < {P}_D; ++i) {{
            s.theta[i] = est[k * {P}_NEST + i];
        }}
        s.b = est[k * {P}_NEST + {P}_D];
        s.D = est[k * {P}_NEST + {P}_D + 1];
        s.eps = est[k * {P}_NEST + {P}_D + 2];
#ifdef {P}_NEXTRA
        for (i = 0; i < {P}_NEXTRA; ++i) {{
            s.extra[i] = est[k * {P}_NEST + {P}_D + 3 + i];
        }}
#endif
        for (i = 0; i < {P}_N; ++i) {{
            s.x[i] = x[k * {P}_N + i];
        }}
        s.u = u[k];
        status[k] = {p}_step(&s, y[k], g[k], ystar[k], &t, &dg);
        for (i = 0; i < {P}_D; ++i) {{
            o[i] = t.theta[i];
        }}
        o[{P}_D] = t.b;
        o[{P}_D + 1] = t.D;
        o[{P}_D + 2] = t.eps;
#ifdef {P}_NEXTRA
        for (i = 0; i < {P}_NEXTRA; ++i) {{
            o[{P}_D + 3 + i] = t.extra[i];
        }}
#endif
        for (i = 0; i < {P}_N; ++i) {{
            o[{P}_NEST + i] = t.x[i];
        }}
        o[{P}_NEST + {P}_N] = t.u;
        o[{P}_NEST + {P}_N + 1] = dg.gamma;
        o[{P}_NEST + {P}_N + 2] = dg.ebar;
        o[{P}_NEST + {P}_N + 3] = dg.f0;
        o[{P}_NEST + {P}_N + 4] = dg.D0;
        o[{P}_NEST + {P}_N + 5] = dg.norm2;
        o[{P}_NEST + {P}_N + 6] = ({p}_real)dg.active;
    }}
}}
"""


class ControllerLib:
    """A generated controller step compiled with a batch harness (double builds)."""

    def __init__(self, code, tmp: Path):
        p, P = code.prefix, code.prefix.upper()
        harness = tmp / "ctrl_harness.c"
        harness.write_text(CONTROLLER_HARNESS.format(p=p, P=P))
        self.path = compile_c([code.source, harness], tmp / f"libctrl{p}.so", include=code.out_dir)
        self.d, self.N, self.n_estimate = code.d, code.N, code.law.n_estimate
        self._fn = ctypes.CDLL(str(self.path)).harness_ctrl
        self._fn.restype = None
        self._fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * 8

    def __call__(self, est, x, u, y, g, ystar):
        n = len(u)
        args = [np.ascontiguousarray(a, dtype=np.float64) for a in (est, x, u, y, g, ystar)]
        ne, N = self.n_estimate, self.N
        out = np.empty((n, ne + N + 7))
        status = np.empty(n, dtype=np.intc)
        self._fn(n, *(a.ctypes.data for a in args), out.ctypes.data, status.ctypes.data)
        names = ("u_next", "gamma", "ebar", "f0", "D0", "norm2", "active")
        res = {k: out[:, ne + N + i] for i, k in enumerate(names)}
        res["estimate_next"] = out[:, :ne]
        res["x_next"] = out[:, ne:ne + N]
        res["status"] = status
        return res
