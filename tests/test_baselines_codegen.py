"""Every comparison law's update Function generates to C that compiles with strict flags
and agrees with CasADi's own evaluation (as the paper's law does in test_codegen_*): the raw
CasADi output, and the full build of ``symadapt.codegen.generate(..., law=law)`` (library,
example, update and controller)."""

from __future__ import annotations

import shutil
import subprocess

import casadi as cs
import numpy as np
import pytest
from _codegen_support import UpdateLib, compile_c, needs_gcc, reference

import symadapt as sa
from symadapt import codegen as cg
from symadapt.baselines.laws import RLS, BoxProjection, FixedDeadZone, NormalizedGradient, SigmaModification
from symadapt.baselines.linearized import Design, design_controller

CC = shutil.which("cc") or shutil.which("gcc")
# strict flags, except unused parameters: the raw CasADi-generated functions take work-array
# arguments they do not use (symadapt.codegen's kernels mark them used, so the generated
# build of every law compiles with the full strict flags: test_generate_with_law_*)
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter", "-O2", "-fPIC",
          "-shared", "-ffp-contract=off"]
# generated C vs CasADi's evaluation of the same graph, both in double (docs/codegen.md)
REL = 1e-14

pytestmark = [pytest.mark.codegen, pytest.mark.skipif(CC is None, reason="no C compiler")]


@pytest.mark.parametrize("law", [
    NormalizedGradient(2), FixedDeadZone(2, eps_bound=0.5, D_bound=1.0), SigmaModification(2, reference=[0, 0, 1]),
    BoxProjection(2, lower=[-3, -3, 0.1], upper=[3, 3, 10]), RLS(2, forgetting=0.97),
], ids=lambda law: law.label)
def test_generated_update_compiles_strict_and_agrees(law, tmp_path):
    fn = law.casadi_function()
    gen = cs.CodeGenerator("law.c", {"with_header": True, "casadi_real": "double"})
    gen.add(fn)
    gen.generate(str(tmp_path) + "/")
    so = tmp_path / "law.so"
    proc = subprocess.run([CC, *STRICT, str(tmp_path / "law.c"), "-o", str(so), "-lm"], capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    ext = cs.external(fn.name(), str(so))
    rng = np.random.default_rng(11)
    for _ in range(500):
        est = law.extend_initial(np.concatenate([rng.normal(size=3) * 3, rng.uniform(0, 1, 2)]))
        args = [est, rng.normal(size=3) * 4, rng.uniform(0, 2), rng.normal() * 5]
        for a, b in zip(fn.call(args), ext.call(args), strict=True):
            a, b = np.array(a), np.array(b)
            np.testing.assert_allclose(b, a, rtol=REL, atol=REL * (1 + np.abs(a).max()))


def _every_baseline():
    """The comparison laws (d = 2) and a fixed-gain design on the Section 5 plant (d = 1)."""
    plant = sa.paper_example(seed=0).plant
    return [NormalizedGradient(2), FixedDeadZone(2, eps_bound=0.5, D_bound=1.0),
            SigmaModification(2, reference=[0, 0, 1]), BoxProjection(2, lower=[-3, -3, 0.1], upper=[3, 3, 10]),
            RLS(2, forgetting=0.97), design_controller(Design.POLE_PLACEMENT, plant, y_op=1.0)]


BASELINES = _every_baseline()
_ids = [law.label for law in BASELINES]


@needs_gcc
@pytest.mark.parametrize("precision", list(cg.Precision))
@pytest.mark.parametrize("what", list(cg.What))
@pytest.mark.parametrize("law", BASELINES, ids=_ids)
def test_generate_with_law_compiles_strict(law, what, precision, tmp_path):
    """generate(law=law): the library and the example build with -std=c99 -pedantic -Wall
    -Wextra -Werror (no exception for unused parameters) and the example runs."""
    basis = sa.Basis.paper() if law.d == 1 else sa.Basis.linear(law.d)
    code = cg.generate(tmp_path / "gen", prefix="bl", law=law, what=what, precision=precision, basis=basis)
    assert code.law is law and law.describe() in code.header.read_text()
    assert ("BL_NEXTRA" in code.header.read_text()) == (law.n_extra > 0)
    compile_c([code.source], tmp_path / "bl.o", extra=("-c",), shared=False, libs=())
    exe = compile_c([code.example, code.source], tmp_path / "example", shared=False, include=code.out_dir)
    assert subprocess.run([str(exe)], capture_output=True).returncode == 0


@needs_gcc
@pytest.mark.parametrize("law", BASELINES, ids=_ids)
def test_generate_with_law_update_agrees(law, tmp_path):
    """The generated update (wrapper and kernel, double) against law.casadi_function()."""
    code = cg.generate(tmp_path / "gen", prefix="bl", law=law)
    lib = UpdateLib(code, tmp_path)
    rng = np.random.default_rng(12)
    n, d = 300, law.d
    est = law.extend_initial(np.concatenate([rng.normal(size=(n, d + 1)) * 3, rng.uniform(0, 1, (n, 2))], axis=1))
    chi, g, y = rng.normal(size=(n, d + 1)) * 4, rng.uniform(0, 2, n), rng.normal(size=n) * 5
    c, r = lib(est, chi, g, y), reference(law, est, chi, g, y)
    assert np.all(c["status"] == 0)
    for k in ("estimate_next", "gamma", "ebar", "f0", "D0", "norm2", "active"):
        np.testing.assert_allclose(c[k], r[k].reshape(np.shape(c[k])), rtol=REL, atol=0, err_msg=k)
