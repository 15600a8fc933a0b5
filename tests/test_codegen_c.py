"""Generated C vs the CasADi Function of the law: compile (strict), load, compare, sanitize.

Tolerances (the quality bars of docs/architecture.md):
- double: relative difference <= 1e-14 per output (REL_DOUBLE); the C kernel performs the
  same operations as CasADi's evaluator in the same order, so it is usually exact.
- float: <= 4 float32 eps (FLOAT_UNITS) relative to a first-order magnitude scale of each
  output (see _codegen_support.float_error_units), after rounding the inputs to float32.
  A plain relative difference is meaningless where (16) cancels, so the scale is the size
  of the terms combined. Samples where the float build takes the other side of a switch
  (dead zone (15), gain policy (25)) are excluded and counted (< SWITCH_FRACTION).
"""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest
from _codegen_support import (
    GCC,
    SANITIZE,
    UpdateLib,
    compile_c,
    float_error_units,
    needs_gcc,
    random_inputs,
    reference,
    sanitizers_work,
)

import symadapt as sa
from symadapt import codegen as cg

pytestmark = [pytest.mark.codegen, needs_gcc]

REL_DOUBLE = 1e-14
FLOAT_UNITS = 4.0
SWITCH_FRACTION = 0.03  # of the random inputs, a third of which sit near the dead-zone edge
N_RANDOM = 100_000
SPECIALS = (0.0, -0.0, np.inf, -np.inf, np.nan, 1e-300, 1e300)
OUTPUTS = ("estimate_next", "gamma", "ebar", "f0", "D0", "norm2")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """Generated and compiled update laws: (precision, d) -> (code, lib)."""
    cache = {}

    def get(precision, d, *, gain=None, variant=sa.Variant.CORRECTED):
        key = (precision, d, repr(gain), variant)
        if key not in cache:
            tmp = tmp_path_factory.mktemp(f"upd_{precision.value}_{d}")
            code = cg.generate(tmp / "gen", prefix="sa", precision=precision, d=d, gain=gain, variant=variant)
            cache[key] = (code, UpdateLib(code, tmp))
        return cache[key]

    return get


def _compare_double(c, r, mask):
    for k in OUTPUTS:
        cc, rr = c[k][mask], r[k][mask]
        same = (cc == rr) | (np.isnan(cc) & np.isnan(rr))
        rel = np.abs(cc - rr) / np.maximum(np.abs(rr), np.finfo(float).tiny)
        assert np.all(same | (rel <= REL_DOUBLE)), f"{k}: max rel diff {np.max(np.where(same, 0, rel)):.3g}"
    assert np.array_equal(c["active"][mask], r["active"][mask])


@pytest.mark.parametrize("d", [1, 3])
@pytest.mark.parametrize("precision", list(cg.Precision))
def test_random_inputs_match_casadi(built, precision, d):
    code, lib = built(precision, d)
    rng = np.random.default_rng(100 + d)
    est, chi, g, y = random_inputs(rng, N_RANDOM, d)
    if precision is cg.Precision.FLOAT:
        est, chi, g, y = (a.astype(np.float32).astype(np.float64) for a in (est, chi, g, y))
    c = lib(est, chi, g, y)
    r = reference(code.law, est, chi, g, y)
    ok = c["status"] == 0
    # the inputs exercise both sides of the dead zone and both branches of the gain policy
    assert 0.2 < r["active"].mean() < 0.8
    assert (r["gamma"] != 1.0).mean() > 0.002
    if precision is cg.Precision.DOUBLE:
        assert ok.all()
        _compare_double(c, r, ok)
        return
    assert ok.mean() > 0.999  # a float overflow needs ||chi|| ~ 1e19; the inputs stay below 1e3
    sub = lambda dct: {k: v[ok] for k, v in dct.items()}  # noqa: E731
    units, switch = float_error_units(code.law, est[ok], chi[ok], g[ok], y[ok], sub(c), sub(r))
    assert switch.mean() < SWITCH_FRACTION
    for k, u in units.items():
        worst = float(np.max(u[~switch]))
        assert worst <= FLOAT_UNITS, f"{k}: {worst:.2f} float32 eps"


def _special_cases(d, rng, base_count=8):
    """Every special value in every argument slot, at a few random base points."""
    est, chi, g, y = random_inputs(rng, base_count, d, wide=False)
    rows = []
    for b in range(base_count):
        for slot in range(d + 3 + d + 1 + 2):
            for val in SPECIALS:
                e, c_, gg, yy = est[b].copy(), chi[b].copy(), g[b], y[b]
                if slot < d + 3:
                    e[slot] = val
                elif slot < 2 * d + 4:
                    c_[slot - d - 3] = val
                elif slot == 2 * d + 4:
                    gg = val
                else:
                    yy = val
                rows.append((e, c_, gg, yy))
    return (np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
            np.array([r[2] for r in rows]), np.array([r[3] for r in rows]))


@pytest.mark.parametrize("precision", list(cg.Precision))
def test_special_value_table(built, precision):
    """0, -0.0, +-inf, NaN, 1e-300, 1e300 in each argument (as the type can hold them)."""
    d = 2
    code, lib = built(precision, d)
    est, chi, g, y = _special_cases(d, np.random.default_rng(7))
    if precision is cg.Precision.FLOAT:
        with np.errstate(over="ignore"):
            est, chi, g, y = (a.astype(np.float32).astype(np.float64) for a in (est, chi, g, y))
    c = lib(est, chi, g, y)
    with np.errstate(all="ignore"):
        r = reference(code.law, est, chi, g, y)
    finite_in = (np.isfinite(est).all(1) & np.isfinite(chi).all(1) & np.isfinite(g) & np.isfinite(y))
    # non-finite input: status bit 1 and NaN everywhere, never a plausible number
    assert np.all(c["status"][~finite_in] == 1)
    for k in OUTPUTS:
        assert np.all(np.isnan(c[k][~finite_in]).reshape(np.sum(~finite_in), -1))
    assert np.all(c["active"][~finite_in] == -1)
    # finite input: either a finite result equal to CasADi's, or status OVERFLOW exactly when
    # CasADi's result (or ||w||^2) is not finite in the build's type
    fin = finite_in & (c["status"] == 0)
    over = finite_in & (c["status"] == 4)
    assert np.array_equal(fin | over, finite_in)
    assert np.all(np.isnan(c["estimate_next"][over]))
    r_nonfinite = ~(np.isfinite(r["estimate_next"]).all(1) & np.isfinite(r["norm2"]) & np.isfinite(r["ebar"])
                    & np.isfinite(r["f0"]) & np.isfinite(r["gamma"]))
    # float: 1e300 is +inf and 1e-300 is 0 once rounded, so the finite inputs stay moderate
    # and the float build overflows exactly where the double reference does (nowhere)
    assert np.array_equal(over, finite_in & r_nonfinite)
    if precision is cg.Precision.DOUBLE:
        _compare_double(c, r, fin)
        assert over.sum() > 0  # 1e300 in chi overflows ||w||^2: reported, not hidden
    else:
        units, switch = float_error_units(code.law, est[fin], chi[fin], g[fin], y[fin],
                                          {k: v[fin] for k, v in c.items()},
                                          {k: v[fin] for k, v in r.items()})
        for k, u in units.items():
            assert float(np.max(u[~switch])) <= FLOAT_UNITS, k
    assert fin.sum() > 100


@pytest.mark.parametrize("precision,norm", [(cg.Precision.DOUBLE, 1e150), (cg.Precision.FLOAT, 1e18)])
def test_large_regressor_gives_finite_outputs(built, precision, norm):
    """||chi|| up to 1e150 (double) / 1e18 (float): finite, status 0, equal to CasADi."""
    d = 3
    code, lib = built(precision, d)
    rng = np.random.default_rng(3)
    n = 2000
    est, chi, g, y = random_inputs(rng, n, d, wide=False)
    chi = chi / np.linalg.norm(chi, axis=1)[:, None] * norm * rng.uniform(0.5, 1.0, (n, 1))
    y = y * norm * rng.uniform(-1, 1, n)
    if precision is cg.Precision.FLOAT:
        est, chi, g, y = (a.astype(np.float32).astype(np.float64) for a in (est, chi, g, y))
    c = lib(est, chi, g, y)
    r = reference(code.law, est, chi, g, y)
    assert np.all(c["status"] == 0)
    for k in OUTPUTS:
        assert np.all(np.isfinite(c[k]))
    assert c["active"].mean() > 0.5  # the updates really happen at this scale
    if precision is cg.Precision.DOUBLE:
        _compare_double(c, r, np.ones(n, bool))
    else:
        units, switch = float_error_units(code.law, est, chi, g, y, c, r)
        for k, u in units.items():
            assert float(np.max(u[~switch])) <= FLOAT_UNITS, k


@pytest.mark.parametrize("precision", list(cg.Precision))
def test_guard_boundaries_exact(built, precision):
    """ebar = +-D0, ||chi|| = 0, b_{t-1} at the policy threshold: finite and as CasADi (all the
    values below are exact in float too, so both builds must agree with CasADi exactly)."""
    code, lib = built(precision, 1)
    # [theta, b, D, eps], chi, g, y
    cases = [
        ([0.5, 1.0, 0.25, 0.5], [2.0, 1.0], 2.0, 3.0),                  # ebar = +D0 = 1
        ([0.5, 1.0, 0.25, 0.5], [2.0, 1.0], 2.0, 1.0),                  # ebar = -D0
        ([0.5, 1.0, 0.0, 0.0], [2.0, 1.0], 0.0, 2.0),                   # ebar = D0 = 0
        ([0.5, 1.0, 0.25, 0.5], [0.0, 0.0], 1.0, 3.0),                  # ||chi|| = 0, c_t = 0
        ([0.5, 1.0, 0.25, 0.5], [-0.0, -0.0], 0.0, 0.0),                # ||chi|| = 0, inside
        ([0.0, 1.0, 0.0, 0.0], [0.0, 1.0], 0.0, 2.0 ** -21),             # |b + c| = rho_test |b| exactly
        ([0.0, 0.0, 0.0, 0.0], [0.0, 1.0], 0.0, 1.0),                   # b_{t-1} = 0
    ]
    est = np.array([c[0] for c in cases])
    chi = np.array([c[1] for c in cases])
    g = np.array([c[2] for c in cases])
    y = np.array([c[3] for c in cases])
    c = lib(est, chi, g, y)
    r = reference(code.law, est, chi, g, y)
    assert np.all(c["status"] == 0)
    _compare_double(c, r, np.ones(len(cases), bool))
    assert c["f0"][0] == 0 and c["f0"][1] == 0 and c["active"][2] == 0
    # at the threshold of the exact test the nominal gain is kept and |b_t| = rho_test |b_{t-1}|
    # (the margin applies to the nominal branch too, issue 15: at |b_t| = rho |b_{t-1}| exactly
    # the nominal gain is no longer kept)
    rho_test = code.law.gain.rho_test
    assert c["gamma"][5] == 1.0 and c["estimate_next"][5, 1] == rho_test


def test_invalid_g_reports_status(built):
    code, lib = built(cg.Precision.DOUBLE, 1)
    c = lib(np.array([[0.5, 1.0, 0.0, 0.0]]), np.array([[1.0, 1.0]]), np.array([-1.0]), np.array([3.0]))
    assert c["status"][0] == 2 and np.isnan(c["estimate_next"]).all() and c["active"][0] == -1


@pytest.mark.parametrize("std", ["c99", "c11"])
@pytest.mark.parametrize("what", list(cg.What))
@pytest.mark.parametrize("precision", list(cg.Precision))
def test_strict_compile(tmp_path, std, what, precision):
    extra = ("-Wdouble-promotion", "-Wfloat-conversion") if precision is cg.Precision.FLOAT else ()
    code = cg.generate(tmp_path, prefix="ctl", precision=precision, what=what)
    compile_c([code.source], tmp_path / "o.o", std=std, extra=("-c", *extra), shared=False, libs=())


ALLOWED_UNDEFINED = {cg.Precision.DOUBLE: {"fabs"}, cg.Precision.FLOAT: {"fabsf"}}


@pytest.mark.parametrize("what", list(cg.What))
@pytest.mark.parametrize("precision", list(cg.Precision))
def test_object_symbols(tmp_path, what, precision):
    """nm: only prefixed exported symbols, no mutable data, no malloc/free/stdio; the float
    object calls only single-precision libm and contains no double-precision instruction."""
    code = cg.generate(tmp_path, prefix="fw_law", precision=precision, what=what)
    obj = compile_c([code.source], tmp_path / "lib.o", extra=("-c",), shared=False, libs=())
    # -O0 -fno-builtin: every libm call stays a call, so nm sees it
    obj0 = compile_c([code.source], tmp_path / "lib0.o", extra=("-c", "-O0", "-fno-builtin"),
                     shared=False, libs=())
    for o in (obj, obj0):
        rows = [ln.split() for ln in subprocess.run(["nm", str(o)], capture_output=True, text=True,
                                                    check=True).stdout.splitlines()]
        defined = [(r[1], r[2]) for r in rows if len(r) == 3]
        undefined = {r[1] for r in rows if len(r) == 2 and r[0] == "U"}
        exported = [name for kind, name in defined if kind.isupper()]
        assert exported and all(name.startswith("fw_law_") for name in exported), exported
        assert not [name for kind, name in defined if kind in "DdBbCGgSs"], "mutable static data"
        assert undefined <= ALLOWED_UNDEFINED[precision], undefined
    if precision is cg.Precision.FLOAT:
        text = subprocess.run(["objdump", "-d", str(obj)], capture_output=True, text=True, check=True).stdout
        double_ops = re.findall(r"\b(?:v?(?:add|sub|mul|div|sqrt|min|max|and|andn|xor)sd|cvt\w*2sd|cvtsd2\w*"
                                r"|v?u?comisd)\b", text)
        assert not double_ops, sorted(set(double_ops))


def test_float_source_has_no_double_literals(tmp_path):
    code = cg.generate(tmp_path, precision=cg.Precision.FLOAT, what=cg.What.CONTROLLER)
    kernel = code.source.read_text().split("part 1: CasADi kernel")[1].split("part 2: wrapper")[0]
    number = r"(?<![\w.])(?:\d+\.\d*|\.\d+|\d+[eE][+-]?\d+)(?:[eE][+-]?\d+)?[fF]?(?![\w.])"
    literals = re.findall(number, kernel)
    assert literals and all(lit.lower().endswith("f") for lit in literals), literals
    assert not re.search(r"(?<![\w.])(fabs|sqrt|pow|exp|log|sin|cos)\s*\(", kernel)


@pytest.mark.parametrize("what", list(cg.What))
def test_example_builds_and_runs_with_make(tmp_path, what):
    if subprocess.run(["make", "--version"], capture_output=True).returncode != 0:
        pytest.skip("make not available")
    code = cg.generate(tmp_path, prefix="demo", what=what, precision=cg.Precision.FLOAT)
    proc = subprocess.run(["make", "CC=" + GCC, "run"], cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert ("after 2000 steps" in proc.stdout) if what is cg.What.UPDATE else ("t = 200" in proc.stdout)
    assert code.example.exists()


@pytest.mark.parametrize("what", list(cg.What))
@pytest.mark.parametrize("precision", list(cg.Precision))
def test_sanitizers_on_example(tmp_path, what, precision):
    """ASan + UBSan (float-divide-by-zero included, no recovery) over 1e5 wide-range inputs."""
    if not sanitizers_work(tmp_path):
        pytest.skip("gcc cannot build or run -fsanitize=address,undefined here")
    code = cg.generate(tmp_path, prefix="san", precision=precision, what=what)
    exe = compile_c([code.example, code.source], tmp_path / "ex", extra=SANITIZE, shared=False,
                    include=tmp_path)
    proc = subprocess.run([str(exe), "--stress", "100000"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "runtime error" not in proc.stderr and "AddressSanitizer" not in proc.stderr
    counts = dict(re.findall(r"(status 0|nonfinite input|invalid input|overflow): (\d+)", proc.stdout))
    assert int(counts["status 0"]) > 1000 and int(counts["nonfinite input"]) > 1000
    # and the demo mode
    assert subprocess.run([str(exe)], capture_output=True).returncode == 0


def test_controller_reports_singular_b(tmp_path):
    """FixedGain can put b_t exactly on 0; the controller then reports STATUS_SINGULAR (8) and NaN
    instead of dividing by zero in (11). Here b_{t-1} = 1, u_{t-1} = 1, x = 0 (phi = 0), g = 0,
    y = -1: ebar = -2, f0 = 2, ||w||^2 = 2, so b_t = 1 + 1 * (2/2) * (-1) * 1 = 0."""
    import ctypes

    code = cg.generate(tmp_path / "gen", prefix="sg", what=cg.What.CONTROLLER, gain=sa.FixedGain(1.0))
    lib = ctypes.CDLL(str(compile_c([code.source], tmp_path / "libsg.so")))
    real = ctypes.c_double

    class State(ctypes.Structure):
        _fields_ = [("theta", real * 1), ("b", real), ("D", real), ("eps", real), ("x", real * 1),
                    ("u", real)]

    class Diag(ctypes.Structure):
        _fields_ = [("gamma", real), ("ebar", real), ("f0", real), ("D0", real), ("norm2", real),
                    ("active", ctypes.c_int)]

    lib.sg_step.argtypes = [ctypes.POINTER(State), real, real, real, ctypes.POINTER(State),
                            ctypes.POINTER(Diag)]
    prev, nxt, diag = State((real * 1)(0.0), 1.0, 0.0, 0.0, (real * 1)(0.0), 1.0), State(), Diag()
    assert lib.sg_step(ctypes.byref(prev), -1.0, 0.0, 1.0, ctypes.byref(nxt), ctypes.byref(diag)) == 8
    assert np.isnan(nxt.u) and np.isnan(nxt.b) and diag.active == -1
    # the same state with y = 0.5 (ebar = -0.5, f0 = 0.5): b_t = 0.75, a normal step
    assert lib.sg_step(ctypes.byref(prev), 0.5, 0.0, 1.0, ctypes.byref(nxt), ctypes.byref(diag)) == 0
    assert nxt.b == 0.75 and diag.active == 1 and np.isfinite(nxt.u)


@pytest.mark.parametrize("basis", [sa.Basis.paper(), sa.Basis.linear(3)], ids=["paper", "linear3"])
def test_controller_random_inputs_match_casadi(tmp_path, basis):
    """The controller build (double) against controller_step evaluated by CasADi, 1e4 inputs."""
    from _codegen_support import ControllerLib

    code = cg.generate(tmp_path / "gen", prefix="ct", what=cg.What.CONTROLLER, basis=basis)
    lib = ControllerLib(code, tmp_path)
    d, N, n = basis.d, basis.N, 10_000
    rng = np.random.default_rng(21)
    est, chi, g, y = random_inputs(rng, n, d, wide=False)
    x = rng.uniform(-3, 3, (n, N))
    u = chi[:, -1]
    ystar = rng.uniform(-5, 5, n)
    c = lib(est, x, u, y, g, ystar)
    step, _ = code.functions
    res = step.map(n)(est.T, x.T, u[None, :], y[None, :], g[None, :], ystar[None, :])
    ref = dict(zip(step.name_out(), (np.array(r) for r in res), strict=True))
    assert np.all(c["status"] == 0)
    assert 0.1 < ref["active"].mean() < 0.95  # both sides of the dead zone
    for k, got in (("estimate_next", c["estimate_next"].T), ("x_next", c["x_next"].T), ("u_next", c["u_next"]),
                   ("gamma", c["gamma"]), ("ebar", c["ebar"]), ("f0", c["f0"]), ("D0", c["D0"]),
                   ("norm2", c["norm2"]), ("active", c["active"])):
        want = ref[k].reshape(np.shape(got))
        rel = np.abs(got - want) / np.maximum(np.abs(want), np.finfo(float).tiny)
        assert np.all((got == want) | (rel <= REL_DOUBLE)), k


def test_cmake_snippet_builds_the_example(tmp_path):
    import os
    import shutil

    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.skip("cmake not found: the CMake snippet is not exercised")
    code = cg.generate(tmp_path / "gen", prefix="cm", precision=cg.Precision.FLOAT)
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(demo C)\n"
        f"include({code.cmake.as_posix()})\n"
        f"add_executable(demo {code.example.as_posix()})\n"
        "target_link_libraries(demo PRIVATE cm)\n")
    build = tmp_path / "build"
    env = {**os.environ, "CC": GCC}
    for cmd in ([cmake, "-S", str(proj), "-B", str(build)], [cmake, "--build", str(build)]):
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    run = subprocess.run([str(build / "demo")], capture_output=True, text=True)
    assert run.returncode == 0 and "after 2000 steps" in run.stdout
