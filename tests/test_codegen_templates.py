"""The templates of symadapt/codegen/templates: every file rendered, nothing left unrendered,
the rendered C strict-clean, and a law with a longer state (RLS) generated with law=.

Tolerance: the C build of RLS against ``law.casadi_function()``, both in double, relative
1e-14 per output (the kernel performs CasADi's operations in CasADi's order).
"""

from __future__ import annotations

import ctypes
import subprocess

import casadi as cs
import numpy as np
import pytest
from _codegen_support import ControllerLib, UpdateLib, compile_c, needs_gcc, reference

import symadapt as sa
from symadapt import codegen as cg
from symadapt.baselines import RLS
from symadapt.codegen.render import PLACEHOLDER, CTemplate, Renderer, guard, template_names
from symadapt.errors import ParameterTypeError, ShapeError, ValidationError
from symadapt.law import EstimatorLaw

REL = 1e-14
N_RANDOM = 400

# (id, keyword arguments of generate besides what/precision): a d = 1 build (the Section 5
# basis), a d = 2 / N = 2 build and a law with extra state
CONFIGS = {
    "d1": lambda: dict(basis=sa.Basis.paper()),
    "d2N2": lambda: dict(basis=sa.Basis.linear(2)),
    "rls": lambda: dict(basis=sa.Basis.linear(2), law=RLS(2, forgetting=0.97)),
}


def _generate(tmp_path, config, what, precision, prefix="tp"):
    return cg.generate(tmp_path / f"{config}_{what.value}_{precision.value}", prefix=prefix, what=what,
                       precision=precision, **CONFIGS[config]())


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    """Every configuration generated once: (config, what, precision) -> GeneratedCode."""
    tmp = tmp_path_factory.mktemp("templates")
    return {(c, w, p): _generate(tmp, c, w, p) for c in CONFIGS for w in cg.What for p in cg.Precision}


# -- the renderer ----------------------------------------------------------------------------
def test_renderer_guards_fragments_and_escapes():
    assert CTemplate("$(CC) -o $@@ @{name}.o ${VAR}").substitute(name="lib") == "$(CC) -o $@ lib.o ${VAR}"
    r = Renderer(dict(prefix="ab", if_on=guard(True), if_off=guard(False), semantic_flags="-std=c99"))
    assert r.render("lib.cmake").startswith("# CMake snippet: include(ab.cmake)")
    assert r.fragment("lib.cmake").endswith("endif()") and r.used == ["lib.cmake", "lib.cmake"]
    with pytest.raises(cg.CodegenError, match="no value for placeholder @{kind}"):
        r.render("header.h")
    with pytest.raises(cg.CodegenError, match="no template 'nothing.c'"):
        r.render("nothing.c")


def test_line_guards_drop_exactly_the_guarded_lines(tmp_path):
    upd = cg.generate(tmp_path / "u", prefix="g1")
    ctl = cg.generate(tmp_path / "c", prefix="g1", what=cg.What.CONTROLLER)
    h_upd, h_ctl = upd.header.read_text(), ctl.header.read_text()
    assert "G1_STATUS_SINGULAR" not in h_upd and "#define G1_STATUS_SINGULAR 8" in h_ctl
    assert "#define G1_N " not in h_upd and "#define G1_N 1 " in h_ctl
    # the paper's law has no extra state: no NEXTRA, no extra field
    for text in (h_upd, h_ctl, upd.source.read_text(), ctl.example.read_text()):
        assert "NEXTRA" not in text and "extra[" not in text


# -- every template, rendered ----------------------------------------------------------------
def test_every_template_is_used_and_nothing_is_left(builds):
    used = set()
    for code in builds.values():
        used.update(code.templates)
        assert len(code.templates) == 13  # 8 files, 5 fragments
        for path in code.files:
            text = path.read_text()
            assert not PLACEHOLDER.search(text), (path.name, PLACEHOLDER.search(text).group(0))
            assert "\0" not in text, path.name
            at = [line for line in text.splitlines() if "@" in line]
            # make's $@, and the ACSL checks of the EVA harness
            assert all(line.rstrip().endswith("$@") or "$@ " in line or line.lstrip().startswith("/*@ check ")
                       for line in at), (path.name, at)
    assert used == set(template_names())


def test_extra_state_in_header_source_readme_and_example(builds):
    law = RLS(2, forgetting=0.97)
    for what in cg.What:
        code = builds[("rls", what, cg.Precision.DOUBLE)]
        header, source = code.header.read_text(), code.source.read_text()
        assert f"#define TP_NEXTRA {law.n_extra}" in header
        assert "#define TP_NEST (TP_D + 3 + TP_NEXTRA)" in header
        fields = header.split("typedef struct {")[1].split("} tp_state;")[0]
        names = [line.split()[1].split("[")[0].rstrip(";") for line in fields.strip().splitlines()]
        assert names == (["theta", "b", "D", "eps", "extra"] + (["x", "u"] if what is cg.What.CONTROLLER else []))
        assert "est[TP_D + 3 + i] = s->extra[i];" in source and "s->extra[i] = est[TP_D + 3 + i];" in source
        assert law.describe() in header and law.describe() in source
        readme = code.readme.read_text()
        n_state = law.n_estimate + (3 if what is cg.What.CONTROLLER else 0)
        assert f"{n_state} reals = {8 * n_state} bytes" in readme and "`TP_NEXTRA` = 6" in readme
        # the example starts from the law's initial state: P_0 = p0 I
        P0 = law.extend_initial([0, 0, 1, 0, 0])[law.d + 3:]
        assert "{" + ", ".join(repr(float(x)) for x in P0) + "}" in code.example.read_text()


def test_law_option_validation(tmp_path):
    law = RLS(2)
    with pytest.raises(ValidationError, match="gain: expected no gain when law is given"):
        cg.generate(tmp_path, law=law, gain=sa.FixedGain(0.5))
    with pytest.raises(ValidationError, match="variant: expected no variant when law is given"):
        cg.generate(tmp_path, law=law, variant=sa.Variant.CORRECTED)
    with pytest.raises(ParameterTypeError, match="law: expected a symadapt EstimatorLaw"):
        cg.generate(tmp_path, law="rls")
    with pytest.raises(ShapeError, match="d: expected d equal to the law's d = 2"):
        cg.generate(tmp_path, law=law, d=3)
    with pytest.raises(ShapeError, match="basis: expected a basis with d = 2"):
        cg.generate(tmp_path, law=law, basis=sa.Basis.paper())
    with pytest.raises(ValidationError, match="basis: expected a Basis for the controller when d != 1"):
        cg.generate(tmp_path, law=law, what=cg.What.CONTROLLER)


def test_law_is_used_as_is(tmp_path):
    law = sa.AdaptiveLaw(2, gain=sa.FixedGain(0.5), variant=sa.Variant.PRINTED)
    code = cg.generate(tmp_path, law=law)
    assert code.law is law and code.d == 2
    assert code.functions[0] is law.casadi_function()
    assert law.describe() in code.header.read_text()
    ctl = cg.generate(tmp_path / "c", law=law, what=cg.What.CONTROLLER, basis=sa.Basis.linear(2))
    assert ctl.law is law and [f.name() for f in ctl.functions] == ["controller_step", "controller_init"]


# -- compiled --------------------------------------------------------------------------------
@pytest.mark.codegen
@needs_gcc
@pytest.mark.parametrize("precision", list(cg.Precision))
@pytest.mark.parametrize("what", list(cg.What))
@pytest.mark.parametrize("config", list(CONFIGS))
def test_rendered_sources_compile_strict_and_run(builds, tmp_path, config, what, precision):
    """-std=c99 -pedantic -Wall -Wextra -Werror on the library and the example; the demo runs."""
    code = builds[(config, what, precision)]
    extra = ("-Wdouble-promotion", "-Wfloat-conversion") if precision is cg.Precision.FLOAT else ()
    compile_c([code.source], tmp_path / "lib.o", extra=("-c", *extra), shared=False, libs=())
    exe = compile_c([code.example, code.source], tmp_path / "example", shared=False, include=code.out_dir)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout[-2000:]
    assert ("after 2000 steps" if what is cg.What.UPDATE else "t = 200") in run.stdout


def _rls_inputs(law, rng, n):
    """n random states of RLS (a random symmetric positive definite P) and step inputs."""
    d, m = law.d, law.d + 1
    rows = []
    for _ in range(n):
        A = rng.normal(size=(m, m))
        P = A @ A.T + 0.1 * np.eye(m)
        head = np.concatenate([rng.normal(size=d + 1) * 3, rng.uniform(0, 1, 2)])
        rows.append(np.concatenate([head, P[np.triu_indices(m)]]))
    est = np.array(rows)
    chi = rng.normal(size=(n, d + 1)) * 4
    g = rng.uniform(0, 2, n)
    y = rng.normal(size=n) * 5
    return est, chi, g, y


def _assert_rel(got, want, name):
    got, want = np.asarray(got, float), np.asarray(want, float).reshape(np.shape(got))
    rel = np.abs(got - want) / np.maximum(np.abs(want), np.finfo(float).tiny)
    assert np.all((got == want) | (rel <= REL)), f"{name}: max rel diff {np.max(np.where(got == want, 0, rel)):.3g}"


@pytest.mark.codegen
@needs_gcc
def test_rls_update_matches_casadi(builds, tmp_path):
    code = builds[("rls", cg.What.UPDATE, cg.Precision.DOUBLE)]
    lib = UpdateLib(code, tmp_path)
    est, chi, g, y = _rls_inputs(code.law, np.random.default_rng(5), N_RANDOM)
    c = lib(est, chi, g, y)
    r = reference(code.law, est, chi, g, y)
    assert np.all(c["status"] == 0)
    assert np.abs(c["estimate_next"][:, code.d + 3:] - est[:, code.d + 3:]).max() > 1e-3  # P moves
    for k in ("estimate_next", "gamma", "ebar", "f0", "D0", "norm2", "active"):
        _assert_rel(c[k], r[k], k)
    # RLS does not use g: a NaN g is still reported (inputs are checked before the kernel)
    bad = lib(est[:3], chi[:3], np.array([np.nan, -1.0, np.inf]), y[:3])
    assert list(bad["status"]) == [1, 2, 1] and np.isnan(bad["estimate_next"]).all()


@pytest.mark.codegen
@needs_gcc
def test_rls_controller_matches_casadi(builds, tmp_path):
    code = builds[("rls", cg.What.CONTROLLER, cg.Precision.DOUBLE)]
    lib = ControllerLib(code, tmp_path)
    rng = np.random.default_rng(8)
    est, chi, g, y = _rls_inputs(code.law, rng, N_RANDOM)
    x = rng.uniform(-3, 3, (N_RANDOM, code.N))
    u, ystar = chi[:, -1], rng.uniform(-5, 5, N_RANDOM)
    c = lib(est, x, u, y, g, ystar)
    step, _ = code.functions
    res = step.map(N_RANDOM)(est.T, x.T, u[None, :], y[None, :], g[None, :], ystar[None, :])
    ref = dict(zip(step.name_out(), (np.array(r) for r in res), strict=True))
    assert np.all(c["status"] == 0)
    for k in ("estimate_next", "x_next"):
        _assert_rel(c[k].T, ref[k], k)
    for k in ("u_next", "gamma", "ebar", "f0", "D0", "norm2", "active"):
        _assert_rel(c[k], ref[k], k)


class _GuardedControl(EstimatorLaw):
    """The paper's update with a control the law itself flags as undefined for |b| < 0.1."""

    label = "guarded"

    def __init__(self):
        self.d = 1
        self._paper = sa.AdaptiveLaw(1)

    def expressions(self, estimate, chi, g, y):
        return self._paper.expressions(estimate, chi, g, y)

    def control(self, estimate, phi_x, x, ystar):
        u, singular = super().control(estimate, phi_x, x, ystar)
        return u, cs.fmax(singular, cs.fabs(estimate[self.d]) < 0.1)


@pytest.mark.codegen
@needs_gcc
def test_singular_status_comes_from_the_kernel(tmp_path):
    """STATUS_SINGULAR is the kernel's own ``singular`` output (res[9] of the step, res[1] of
    the initial control), not a test of the wrapper's: a law's own flag reaches the caller."""
    code = cg.generate(tmp_path / "gen", prefix="gc", law=_GuardedControl(), what=cg.What.CONTROLLER)
    lib = ctypes.CDLL(str(compile_c([code.source], tmp_path / "libgc.so")))
    real = ctypes.c_double

    class State(ctypes.Structure):
        _fields_ = [("theta", real * 1), ("b", real), ("D", real), ("eps", real), ("x", real * 1), ("u", real)]

    class Diag(ctypes.Structure):
        _fields_ = [("gamma", real), ("ebar", real), ("f0", real), ("D0", real), ("norm2", real),
                    ("active", ctypes.c_int)]

    lib.gc_control_init.argtypes = [ctypes.POINTER(State), real]
    lib.gc_step.argtypes = [ctypes.POINTER(State), real, real, real, ctypes.POINTER(State), ctypes.POINTER(Diag)]
    s = State((real * 1)(0.0), 0.05, 0.0, 0.0, (real * 1)(0.0), 0.0)
    assert lib.gc_control_init(ctypes.byref(s), 1.0) == 8 and np.isnan(s.u)
    s.b = 0.5
    assert lib.gc_control_init(ctypes.byref(s), 1.0) == 0 and s.u == 2.0
    # inside the dead zone (eps = 1): the estimate stays, so b_t = b_{t-1}
    nxt, diag = State(), Diag()
    s.eps, s.b = 1.0, 0.05
    assert lib.gc_step(ctypes.byref(s), 0.0, 0.0, 1.0, ctypes.byref(nxt), ctypes.byref(diag)) == 8
    assert np.isnan(nxt.u) and diag.active == -1
    s.b = 0.5
    assert lib.gc_step(ctypes.byref(s), 0.0, 0.0, 1.0, ctypes.byref(nxt), ctypes.byref(diag)) == 0
    assert nxt.u == 2.0 and diag.active == 0
