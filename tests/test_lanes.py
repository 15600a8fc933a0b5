"""The lane kernel: CasADi's generated step, rewritten to run over SIMD lanes, against CasADi.

The kernel is checked bit for bit against CasADi's own evaluation of ``closed_loop_step``
on random and special inputs (both sides of every select, NaN and infinities) for every
built-in law; the rewrite itself, numpy's summation order, the compile cache and the
vectorization report are checked here too.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys

import casadi as cs
import numpy as np
import pytest

import symadapt as sa
from symadapt import _compiled
from symadapt._compiled import build, lanes
from symadapt.baselines import design_controller
from symadapt.baselines.laws import RLS, BoxProjection, FixedDeadZone, NormalizedGradient, SigmaModification
from symadapt.baselines.linearized import Design
from symadapt.controller import closed_loop
from symadapt.simulation import compiled


def _laws(plant):
    return {
        "paper": sa.AdaptiveLaw(plant.d),
        "printed": sa.AdaptiveLaw(plant.d, variant=sa.Variant.PRINTED),
        "fixed-gain": sa.AdaptiveLaw(plant.d, gain=sa.FixedGain(1.0)),
        "gradient": NormalizedGradient(plant.d),
        "dead-zone": FixedDeadZone(plant.d, eps_bound=0.5, D_bound=1.0),
        "sigma-mod": SigmaModification(plant.d, reference=[1.5] * plant.d + [0.5]),
        "projection": BoxProjection(plant.d, lower=[-3] * plant.d + [0.1], upper=[3] * plant.d + [10]),
        "rls": RLS(plant.d, forgetting=0.95, trace_max=500.0),
    }


def _inputs(rng, n, NE, NX, d):
    est = np.concatenate([rng.normal(size=(n, d + 1)) * 3, rng.uniform(0, 2, (n, 2)),
                          rng.uniform(0.1, 2, (n, NE - d - 3))], axis=1)
    est[: n // 10, d] = 0.0  # b_{t-1} = 0: the guard of (11)
    est[n // 10: n // 5, d] = -0.0
    x = rng.normal(size=(n, NX)) * 2
    u = rng.normal(size=n)
    g = rng.uniform(0, 3, n) * (rng.random(n) < 0.8)
    sig = [rng.normal(size=n), rng.normal(size=n) * 0.5, rng.normal(size=n) * 0.5, g]
    # special values: NaN and infinities in every input, huge values, exact ties of the dead zone
    for arr in (est[:, 0], x[:, 0], u, sig[0], sig[1]):
        arr[-40:-30] = np.nan
        arr[-30:-20] = np.inf
        arr[-20:-10] = -np.inf
        arr[-10:] = 1e300
    return [est, x, u, *sig]


@pytest.mark.parametrize("basis,theta", [(sa.Basis.paper(), [-0.5]), (sa.Basis.linear(2), [0.3, -0.2])])
def test_lane_kernel_is_casadi_bit_for_bit(basis, theta):
    plant = sa.Plant(theta=theta, b=1.5, basis=basis)
    laws = _laws(plant)
    laws["lqr-integral"] = design_controller(Design.LQR_INTEGRAL, plant, y_op=1.0)
    rng = np.random.default_rng(0)
    for name, law in laws.items():
        cl = closed_loop(plant, law)
        lib = compiled(cl)
        n = 3001  # not a multiple of the lane count: the last group is partial
        ins = _inputs(rng, n, cl.n_estimate, cl.N, law.d)
        ref = cl.step_function.map(n)(*[np.asarray(a).reshape(n, -1).T for a in ins])
        for width in lib.widths:
            outs = lib.eval_step(ins, width=width)
            for k, (r, o) in enumerate(zip(ref, outs)):
                r = np.array(r).T
                assert np.array_equal(r, o, equal_nan=True), (name, width, cl.step_function.name_out(k))
                num = ~np.isnan(r)  # a NaN is a NaN (its sign bit is not part of the value)
                assert np.array_equal(np.signbit(r[num]), np.signbit(o[num])), (name, width, "signs of zeros", k)


def test_the_paper_steps_if_else_are_single_selects(example):
    """Every ``(c?x:0)+(!c?y:0)`` of CasADi's step is one select in the lane kernel."""
    cl = closed_loop(example.plant, example.law)
    src = build.generate_source(cl.step_function, cl.init_function, 1)
    body = lanes.function_body(src.loop, cl.step_function.name())
    halves = sum(bool(re.match(r"^a\d+=\(a\d+\?a\d+:0\);$", t)) for t in body)
    stmts = lanes.lane_statements(body, build._io(cl.step_function, True), build._io(cl.step_function, False))
    selects = [t for t in stmts if re.search(r"\) \? a\d+ : a\d+\)", t)]
    assert halves >= 40 and 2 * len(selects) >= halves - 8, (halves, len(selects))


def test_every_built_in_law_is_rewritten_not_called_per_lane(example):
    for name, law in _laws(example.plant).items():
        cl = closed_loop(example.plant, law)
        src = build.generate_source(cl.step_function, cl.init_function, law.d)
        assert src.rewritten, name
        assert "sa_step_lanes" in src.loop and "if (res[" in src.loop  # CasADi's own function is in the library too


def _selects(x, y):
    return [cs.fmax(x, y), cs.fmin(x, y), cs.sign(x), cs.if_else(x < y, x, y)]


def _logic(x, y):
    # truth values combined (rewritten as arithmetic on 0 and 1) and logic of plain numbers
    chain = cs.logic_or(cs.logic_and(x < y, x <= y), cs.logic_not(x == y))
    return [chain, cs.logic_and(x, y), cs.logic_not(x), cs.if_else(cs.logic_or(x < y, cs.logic_not(y == y)), x, y)]


def _blends(x, y):
    # if_else as one select: with +0. (either value may be -0), without it (neither can be:
    # a constant, fabs, a square, a truth value), nested, and on a condition that is not a comparison
    return [cs.if_else(x < y, -x, y), cs.if_else(x <= y, cs.fabs(x), 1.5),
            cs.if_else(x == y, cs.if_else(y < 0, x * x, x < y), -y), cs.if_else(x * y, x - y, cs.sqrt(x))]


@pytest.mark.parametrize("outputs", [_selects, _logic, _blends])
def test_selects_keep_casadi_semantics_of_fmin_fmax_and_zeros(tmp_path, outputs):
    """fmax, fmin, sign, if_else and the logical operators rewritten as selects or as
    arithmetic on truth values keep CasADi's choices on ties (-0 against +0), NaN and
    infinities."""
    import ctypes

    x, y = cs.SX.sym("x"), cs.SX.sym("y")
    f = cs.Function("f", [x, y], outputs(x, y))
    vals = [0.0, -0.0, 1.0, -1.0, np.nan, np.inf, -np.inf]
    pairs = np.array([(a, b) for a in vals for b in vals])
    n = len(pairs)
    ref = np.array(f.map(n)(pairs[:, 0][None, :], pairs[:, 1][None, :])).reshape(4, n)
    gen = cs.CodeGenerator("f.c", {"with_header": False})
    gen.add(f)
    gen.generate(str(tmp_path) + os.sep)
    body = lanes.function_body((tmp_path / "f.c").read_text(), "f")
    outs = [("estimate_next", 1), ("x_next", 1), ("u_next", 1), ("y", 1)]
    stmts = lanes.lane_statements(body, [("estimate", 1), ("x", 1)], outs, width="n")
    assert stmts is not None and not any(re.search(r"\b(fmax|fmin|casadi_\w+)\(", t) for t in stmts)
    if outputs is _blends:  # every if_else became one select; two of them need no +0.
        sums = [t for t in stmts if re.search(r"\? a\d+ : a\d+\)", t)]
        assert len(sums) == 5 and sum(t.endswith("+0.);") for t in sums) == 3, stmts
    code = "\n".join([
        "#include <math.h>", "typedef double casadi_real;",
        "struct in { const double *estimate, *x; }; struct out { double *estimate, *x, *u; }; struct d { double *y; };",
        "void run(const double* a, const double* b, double* r, long n) {",
        "  struct in si = {a, b}; struct out so = {r, r + n, r + 2 * n}; struct d sd = {r + 3 * n};",
        "  const struct in* s = &si; struct out* n_ = &so; struct d* o = &sd; long l;",
        "  for (l = 0; l < n; ++l) {", *("    " + t.replace("n->", "n_->") for t in stmts), "  }", "}"])
    (tmp_path / "sel.c").write_text(code)
    tc = _compiled.toolchain()
    proc = subprocess.run([tc.compiler, *tc.flags, str(tmp_path / "sel.c"), "-o", str(tmp_path / "sel.so"), "-lm"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lib = ctypes.CDLL(str(tmp_path / "sel.so"))
    a, b = np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
    got = np.empty(4 * n)
    lib.run(ctypes.c_void_p(a.ctypes.data), ctypes.c_void_p(b.ctypes.data), ctypes.c_void_p(got.ctypes.data),
            ctypes.c_long(n))
    got = got.reshape(4, n)
    num = ~np.isnan(ref)
    assert np.array_equal(ref, got, equal_nan=True) and np.array_equal(np.signbit(ref[num]), np.signbit(got[num]))


def test_unknown_statement_falls_back_to_casadi_per_lane(example, monkeypatch, tmp_path):
    """A step whose body cannot be rewritten runs through CasADi's scalar function per lane:
    the same bits."""
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(lanes, "lane_kernel", lambda *a: None)
    cl = closed_loop(example.plant, example.law)
    src = build.generate_source(cl.step_function, cl.init_function, 1)
    assert not src.rewritten and "per lane through CasADi's scalar function" in src.loop
    lib_path = tmp_path / "fallback.so"
    build.compile_library(src, _compiled.toolchain(), lib_path)
    lib = _compiled.LaneLibrary(lib_path, widths=build.WIDTHS, n_estimate=4, n_x=1, d=1, toolchain=None)
    ins = _inputs(np.random.default_rng(1), 500, 4, 1, 1)
    fast = compiled(cl).eval_step(ins)
    slow = lib.eval_step(ins)
    assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(fast, slow))


def test_unknown_forms_are_refused_by_the_rewrite():
    body = ["casadi_real a0, a1;", "a0=arg[0]? arg[0][0] : 0;", "a1=casadi_dot(2, w, w);",
            "if (res[0]!=0) res[0][0]=a1;"]
    assert lanes.lane_statements(body, [("estimate", 1)], [("estimate_next", 1)]) is None
    assert lanes.lane_statements(body[:2] + ["a1=(a0?a0:0);", "if (res[0]!=0) res[0][0]=a1;"],
                                 [("estimate", 1)], [("estimate_next", 1)]) is not None
    # an input entry beyond the declared size is refused
    assert lanes.lane_statements(["casadi_real a0;", "a0=arg[0]? arg[0][3] : 0;"], [("estimate", 1)], []) is None


def _pairwise_stream(a):
    """The C driver's streamed summation (leaves with 8 partial sums, a stack), in Python."""
    leaves, combine = lanes.pairwise_schedule(len(a))
    stack, i = [], 0
    for m, c in zip(leaves, combine):
        leaf = a[i: i + m]
        i += m
        if m < 8:
            res = 0.0
            for x in leaf:
                res += x
        else:
            r = list(leaf[:8])
            body = m - m % 8
            for j in range(8, body):
                r[j % 8] += leaf[j]
            res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
            for x in leaf[body:]:
                res += x
        stack.append(res)
        for _ in range(c):
            hi = stack.pop()
            stack[-1] = stack[-1] + hi
    assert len(stack) == 1
    return stack[0]


@pytest.mark.parametrize("n", [1, 5, 7, 8, 9, 100, 128, 129, 200, 1000, 1001, 4097, 100_003])
def test_streamed_pairwise_sum_is_numpys(n):
    rng = np.random.default_rng(n)
    a = rng.standard_normal(n) ** 2 * 10.0 ** rng.uniform(-8, 8, n)
    assert _pairwise_stream(list(a)) == np.sum(a) and _pairwise_stream(list(a)) / n == np.mean(a)
    if n <= 300:
        expr = lanes.pairwise_expression([f"a[{k}]" for k in range(n)])
        assert eval(expr, {"a": list(a)}) == np.sum(a)  # the unrolled form of the same order


def test_warm_first_call_skips_code_generation(example, tmp_path):
    """A new process finds the library by its key without asking CasADi for any C."""
    env = dict(os.environ, SYMADAPT_CACHE_DIR=str(tmp_path))
    prog = ("import symadapt as sa, symadapt._compiled.build as b\n"
            "ex = sa.paper_example(steps=30)\n"
            "{patch}"
            "r = sa.simulate_batch(ex.plant, ex.law, ex.scenario, ex.initial, backend=sa.Backend.COMPILED)\n"
            "print(r.backend.value, len(list(__import__('pathlib').Path(r'{d}').glob('*.so'))))\n")
    cold = subprocess.run([sys.executable, "-c", prog.format(patch="", d=tmp_path)], env=env, capture_output=True,
                          text=True)
    assert cold.returncode == 0 and cold.stdout.split() == ["compiled", "1"], cold.stderr
    patch = "def _no(*a, **k):\n    raise AssertionError('generated C on a warm call')\nb.generate_source = _no\n"
    warm = subprocess.run([sys.executable, "-c", prog.format(patch=patch, d=tmp_path)], env=env,
                          capture_output=True, text=True)
    assert warm.returncode == 0 and warm.stdout.split() == ["compiled", "1"], warm.stderr


def test_cache_key_follows_flags_and_cpu(example, monkeypatch):
    cl = closed_loop(example.plant, example.law)
    tc = _compiled.toolchain()
    key = build.library_key(cl.step_function, cl.init_function, 1, tc)
    portable = build.Toolchain(tc.compiler, tc.identity, (), "portable")
    assert build.library_key(cl.step_function, cl.init_function, 1, portable) != key
    monkeypatch.setattr(build, "cpu_features", lambda: "another cpu | avx2")
    assert build.library_key(cl.step_function, cl.init_function, 1, tc) != key
    assert "-ffp-contract=off" in tc.flags and "-fno-semantic-interposition" in tc.flags


@pytest.mark.skipif(_compiled.find_compiler() is None or _compiled.toolchain().family != "gcc",
                    reason="-fopt-info-vec is gcc's")
def test_gcc_vectorizes_the_lane_loop(example):
    cl = closed_loop(example.plant, example.law)
    report = _compiled.vectorization_report(cl.step_function, cl.init_function, 1)
    assert report["rewritten"]
    if report["isa"] in ("avx2", "avx512", "sse2"):
        assert report["step_loop"] is not None and "vectorized" in report["step_loop"], report["messages"][:20]


def _run_library(lib, ex, scenarios, B, T):
    from symadapt._compiled import execute, jobs

    inputs = jobs.BatchInputs(B=B, T=T, signals={k: getattr(scenarios, k) for k in jobs.SIGNALS},
                              initials=np.ascontiguousarray(np.atleast_2d(ex.initial)), x0=np.zeros((1, 1)),
                              true_vectors=np.ascontiguousarray(np.stack(
                                  [ex.plant.true_extended(e, D) for e, D in zip(scenarios.eps_bound,
                                                                               scenarios.D_bound)])))
    full = execute.empty_outputs(B, T, 4)
    lib.run(jobs.record_params(lib, inputs, execute.record_channels(full, {}, B, T, 4, 1), full["diverged"]), 0, B)
    m = jobs.empty_metrics(B, 4, True, 3)
    lib.run(jobs.metrics_params(lib, inputs, jobs.MetricsRequest(sample_times=(0, 5, T)), np.array([-0.5, 4.0]), m),
            0, B)
    return full, m


@pytest.mark.parametrize("flags", [("-mavx2",), ()], ids=["avx2", "portable"])
def test_every_instruction_set_gives_the_same_bits(flags, tmp_path):
    """The AVX2 and the portable builds (other transposes, other vectors) record the same bits."""
    tc = _compiled.toolchain()
    if flags and " avx2 " not in f" {build.cpu_features()} ":
        pytest.skip("the CPU has no AVX2")
    other = build.Toolchain(tc.compiler, tc.identity, flags, "avx2" if flags else "portable", tc.family)
    ex = sa.paper_example(steps=150)
    cl = closed_loop(ex.plant, ex.law)
    B, T = 37, 150  # 2 groups of 16 lanes, then 5 runs on 8 lanes
    scenarios = sa.paper_scenarios(range(B), steps=T)
    path = tmp_path / "other.so"
    build.compile_library(build.generate_source(cl.step_function, cl.init_function, 1), other, path)
    lib = _compiled.LaneLibrary(path, widths=build.WIDTHS, n_estimate=4, n_x=1, d=1, toolchain=other)
    full, m = _run_library(lib, ex, scenarios, B, T)
    ref_full, ref_m = _run_library(compiled(cl), ex, scenarios, B, T)
    for k in full:
        assert np.array_equal(full[k], ref_full[k], equal_nan=True), k
    for k in m:
        assert (m[k] is None and ref_m[k] is None) or np.array_equal(m[k], ref_m[k], equal_nan=True), k
