"""Every comparison law's update Function generates to C that compiles with strict flags
and agrees with CasADi's own evaluation (as the paper's law does in test_codegen_*)."""

from __future__ import annotations

import shutil
import subprocess

import casadi as cs
import numpy as np
import pytest

from symadapt.baselines.laws import RLS, BoxProjection, FixedDeadZone, NormalizedGradient, SigmaModification

CC = shutil.which("cc") or shutil.which("gcc")
# strict flags of DESIGN.md section 6, except unused parameters: the raw CasADi-generated
# functions take work-array arguments they do not use (symadapt.codegen's wrapper, which
# compiles clean with -Wextra, is built for AdaptiveLaw only)
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter", "-O2", "-fPIC",
          "-shared", "-ffp-contract=off"]
# generated C vs CasADi's evaluation of the same graph, both in double (DESIGN.md section 6)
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
