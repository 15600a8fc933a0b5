"""Embedded C of the adaptive law (15)-(24) and of the controller step (11) + (15)-(24).

The arithmetic comes from the CasADi code generator applied to the package's own
expressions: :meth:`symadapt.AdaptiveLaw.casadi_function` for the update law, and the
composition of :meth:`AdaptiveLaw.expressions` with
:func:`symadapt.controller.control_expression` (11) for the controller step. The CasADi
kernel is made ``static`` and wrapped by a short, readable C API:

- a state struct ``NAME_state`` holding theta[d], b, D, eps (the estimate (19)), plus the
  past outputs x and the last control u for the controller;
- ``NAME_step`` taking chi_{t-1} (18), g_t, y_t (update) or y_t, g_t, y*_t (controller),
  writing the new state and the diagnostics gamma_t (25), ebar_t (16), f0 (15), D0 (21),
  ||w_t||^2 (20) and the dead-zone flag, and returning a status bit mask.

The library object is C99, allocates nothing, uses no stdio and no mutable static state
(re-entrant), and exports only ``NAME_``-prefixed symbols. A float build is single
precision throughout: ``casadi_real`` is ``float``, every literal of the generated kernel
carries the ``f`` suffix and every libm call is the ``f`` variant (tests check the object
with ``nm``/``objdump``). See docs/codegen.md.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass
from pathlib import Path

import casadi as cs

from . import _validate as v
from .basis import Basis
from .controller import Controller
from .errors import ParameterTypeError, ShapeError, SymadaptError, ValidationError
from .gain import GainPolicy
from .law import AdaptiveLaw, Variant

__all__ = ["Precision", "What", "GeneratedCode", "generate", "controller_functions",
           "kernel_source", "validate_prefix"]


class Precision(enum.Enum):
    """Floating-point type of the generated code."""

    DOUBLE = "double"
    FLOAT = "float"

    @property
    def c_type(self) -> str:
        return self.value


class What(enum.Enum):
    """Which Function is generated."""

    UPDATE = "update"
    """The update law (15)-(24): (estimate, chi, g, y) -> new estimate and diagnostics."""
    CONTROLLER = "controller"
    """The update law followed by the control (11): (estimate, x, u, y, g, y*) -> new
    estimate, x, u_t and diagnostics, plus the initial control u_0."""


class CodegenError(SymadaptError, RuntimeError):
    """The CasADi output did not have the layout the wrapper expects."""


# -- prefix -----------------------------------------------------------------------------
_C_KEYWORDS = frozenset("""auto break case char const continue default do double else enum
extern float for goto if inline int long register restrict return short signed sizeof static
struct switch typedef union unsigned void volatile while _Bool _Complex _Imaginary _Alignas
_Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local""".split())
# C99 5.2.4.1 guarantees 31 significant initial characters of an external identifier; the
# longest exported name is the prefix plus "_control_init" (13 characters).
MAX_PREFIX = 18
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def validate_prefix(prefix) -> str:
    """Return ``prefix`` if it is usable as the prefix of every exported C symbol.

    It must be a C identifier, not a keyword, not a reserved identifier (leading
    underscore), not start with ``casadi`` (the generator's namespace), and at most
    MAX_PREFIX characters so that every exported name stays within C99's 31 significant
    characters.
    """
    if not isinstance(prefix, str):
        raise ParameterTypeError("prefix", "a string (a C identifier)", prefix)
    if not _IDENT.match(prefix):
        raise ValidationError("prefix", "a C identifier: a letter or '_' then letters, digits, '_'", prefix)
    if prefix in _C_KEYWORDS:
        raise ValidationError("prefix", "a C identifier that is not a C keyword", prefix)
    if prefix.startswith("_"):
        raise ValidationError("prefix", "an identifier not starting with '_' (reserved, C99 7.1.3)", prefix)
    if prefix.lower().startswith("casadi"):
        raise ValidationError("prefix", "an identifier not starting with 'casadi' (the generator's names)",
                              prefix)
    if len(prefix) > MAX_PREFIX:
        raise ValidationError("prefix", f"at most {MAX_PREFIX} characters (C99 31-character external names)",
                              prefix)
    return prefix


# -- CasADi kernel extraction ------------------------------------------------------------
_LIBM = ("fabs", "sqrt", "pow", "exp", "log", "log10", "log1p", "expm1", "sin", "cos", "tan",
         "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "asinh", "acosh", "atanh",
         "floor", "ceil", "fmod", "fmin", "fmax", "copysign", "erf", "erfc", "round", "trunc",
         "hypot", "cbrt", "remainder")
_LIBM_RE = re.compile(r"(?<![\w.])(" + "|".join(_LIBM) + r")\s*\(")
_FLOAT_LITERAL = re.compile(
    r"(?<![\w.])((?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(?![\w.])")
_KERNEL_HEAD = re.compile(
    r"^static int (casadi_f\d+)\(const casadi_real\*\* arg, casadi_real\*\* res, "
    r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n", re.M)


def _matching_brace(text: str, start: int) -> int:
    """Index just past the '}' closing the '{' at ``start``."""
    depth = 0
    for i in range(start, len(text)):
        ch = text[i]
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
            if depth == 0:
                return i + 1
    raise CodegenError("unbalanced braces in the CasADi output")


def _single_precision(code: str) -> str:
    """Make generated C single precision: f-suffixed literals, f-variant libm calls."""
    code = _LIBM_RE.sub(lambda m: m.group(1) + "f(", code)
    return _FLOAT_LITERAL.sub(lambda m: m.group(1) + "f", code)


@dataclass(frozen=True)
class Kernel:
    """One CasADi-generated function, as static C, with its work sizes."""

    function: cs.Function
    c_name: str
    sz_arg: int
    sz_res: int
    sz_iw: int
    sz_w: int


def kernel_source(functions: list[cs.Function], precision: Precision) -> tuple[str, list[Kernel]]:
    """The CasADi code generator's output for ``functions``, reduced to static kernels.

    Keeps the scalar helpers (made static) and one ``static int casadi_fK(arg, res, iw, w,
    mem)`` per function; drops the CasADi ABI boilerplate (names, sparsity patterns,
    checkout/release), so the object exports nothing from this part. For
    Precision.FLOAT the code is made single precision (:func:`_single_precision`).
    """
    precision = v.enum_member("precision", precision, Precision)
    gen = cs.CodeGenerator("symadapt_kernel.c", {"casadi_real": precision.c_type, "casadi_int": "int",
                                                 "with_header": False})
    for fn in functions:
        gen.add(fn)
    src = gen.dump()
    vis = src.find("/* Symbol visibility in DLLs */")
    if vis < 0:
        raise CodegenError("CasADi output without the symbol-visibility block")
    vis_end = src.find("#endif\n#endif\n", vis)
    if vis_end < 0:
        raise CodegenError("CasADi output: end of the symbol-visibility block not found")
    body = src[vis_end + len("#endif\n#endif\n"):]
    ends = [i for i in (body.find("/* Configuration this file"), body.find("CASADI_SYMBOL_EXPORT"),
                        body.find("static const casadi_int"), body.find("static int casadi_f")) if i >= 0]
    helpers_text = body[: min(ends)] if ends else ""
    # helpers: make every top-level definition static
    lines, depth = [], 0
    for line in helpers_text.splitlines():
        if depth == 0 and re.match(r"[A-Za-z_]", line) and not line.startswith("static "):
            line = "static " + line
        depth += line.count("{") - line.count("}")
        lines.append(line)
    helpers = "\n".join(lines).strip()
    kernels_c, kernels = [], []
    heads = list(_KERNEL_HEAD.finditer(body))
    if len(heads) != len(functions):
        raise CodegenError(f"expected {len(functions)} kernels in the CasADi output, found {len(heads)}")
    for fn, m in zip(functions, heads, strict=True):
        comment = body.rfind("/* ", 0, m.start())
        if comment < 0 or not body[comment:m.start()].startswith(f"/* {fn.name()}:"):
            raise CodegenError(f"kernel {m.group(1)} is not the one generated for {fn.name()}")
        end = _matching_brace(body, m.end() - 2)
        text = body[comment:end]
        # the kernels of SX Functions ignore iw, w, mem; say so to -Wextra
        text = text.replace(m.group(0), m.group(0) + "  (void)iw; (void)w; (void)mem;\n", 1)
        kernels_c.append(text)
        # CasADi reports work sizes for the general case; an SX kernel keeps its values in
        # local variables and touches w / iw only when the body says so
        uses_w = re.search(r"\bw\s*[\[+]", text) is not None
        uses_iw = re.search(r"\biw\s*[\[+]", text) is not None
        kernels.append(Kernel(fn, m.group(1), fn.sz_arg(), fn.sz_res(), fn.sz_iw() if uses_iw else 0,
                              fn.sz_w() if uses_w else 0))
    code = helpers + "\n\n" + "\n\n".join(kernels_c)
    if "casadi_inf" in code or "casadi_nan" in code:
        code = "#define casadi_inf INFINITY\n#define casadi_nan NAN\n" + code
    if precision is Precision.FLOAT:
        code = _single_precision(code)
    return code, kernels


# -- the Functions ----------------------------------------------------------------------
def controller_functions(basis: Basis, law: AdaptiveLaw) -> tuple[cs.Function, cs.Function]:
    """The controller step and the initial control: the Functions of
    :class:`symadapt.controller.Controller` (the same graph the closed loop simulates)."""
    ctrl = Controller(basis, law)
    return ctrl.step_function, ctrl.init_function


# -- result -----------------------------------------------------------------------------
@dataclass(frozen=True)
class GeneratedCode:
    """What :func:`generate` wrote."""

    out_dir: Path
    prefix: str
    precision: Precision
    what: What
    d: int
    N: int | None
    law: AdaptiveLaw
    basis: Basis | None
    functions: tuple

    @property
    def source(self) -> Path:
        return self.out_dir / f"{self.prefix}.c"

    @property
    def header(self) -> Path:
        return self.out_dir / f"{self.prefix}.h"

    @property
    def example(self) -> Path:
        return self.out_dir / "main.c"

    @property
    def makefile(self) -> Path:
        return self.out_dir / "Makefile"

    @property
    def cmake(self) -> Path:
        return self.out_dir / f"{self.prefix}.cmake"

    @property
    def readme(self) -> Path:
        return self.out_dir / "README.md"

    @property
    def files(self) -> tuple[Path, ...]:
        return (self.source, self.header, self.example, self.makefile, self.cmake, self.readme)


# -- C text -----------------------------------------------------------------------------
def _describe(law: AdaptiveLaw, basis: Basis | None) -> str:
    text = law.describe()
    if basis is not None:
        text += f", basis '{basis.name}' (N={basis.N}, d={basis.d})"
    return text


def _header(p: str, P: str, what: What, precision: Precision, d: int, N: int | None, desc: str) -> str:
    ctrl = what is What.CONTROLLER
    state_extra = (f"    {p}_real x[{P}_N];       /* x_{{t-1}} = [y_{{t-1}} .. y_{{t-N}}], "
                   "past outputs (2) */\n"
                   f"    {p}_real u;              /* u_{{t-1}}, the last control (11) */\n") if ctrl else ""
    n_def = f"#define {P}_N {N}            /* number of past outputs in x */\n" if ctrl else ""
    if ctrl:
        api = f"""/* u_0 = (y*_0 - theta_0^T phi(x_0)) / b_0   (11), written to s->u; t = 0 has no update.
 * Returns {P}_OK or a status bit mask (then s->u is NaN). */
int {p}_control_init({p}_state *s, {p}_real ystar);

/* One step t-1 -> t: the law (15)-(24) with chi_{{t-1}} = [phi(prev->x), prev->u] (18), the
 * measured y_t and the bound g_t (>= 0, (7)); then x_t and u_t (11) with the new estimate,
 * written to next->u. next may equal prev (in-place); diag may be NULL.
 * Returns {P}_OK (0) or a bit mask of {P}_STATUS_*; on a nonzero status every field of
 * *next and *diag is NaN (active = -1). */
int {p}_step(const {p}_state *prev, {p}_real y, {p}_real g, {p}_real ystar,
             {p}_state *next, {p}_diag *diag);"""
    else:
        api = f"""/* One update t-1 -> t of the law (15)-(24).
 * chi = chi_{{t-1}} = [phi_1(x_{{t-1}}) .. phi_d(x_{{t-1}}), u_{{t-1}}]   ({P}_NCHI values, (18))
 * g   = g_t >= 0, the known bound of (7); y = y_t, the measured output.
 * next may equal prev (in-place); diag may be NULL.
 * Returns {P}_OK (0) or a bit mask of {P}_STATUS_*; on a nonzero status every field of
 * *next and *diag is NaN (active = -1), never a plausible number. */
int {p}_step(const {p}_state *prev, const {p}_real chi[{P}_NCHI], {p}_real g, {p}_real y,
             {p}_state *next, {p}_diag *diag);"""
    sing = (f"#define {P}_STATUS_SINGULAR 8         /* b_t = 0 after the update: (11) is undefined */\n"
            if ctrl else "")
    kind = "controller" if ctrl else "update law"
    return f"""/* {p}.h: the adaptive {kind} of symadapt, {precision.value} precision.
 *
 * Generated by symadapt.codegen from {desc}.
 * Estimate ordering (19): [theta_1 .. theta_d, b, D, eps]. All memory belongs to the caller;
 * the functions are re-entrant (no static state) and allocate nothing.
 */
#ifndef {P}_H
#define {P}_H

#ifdef __cplusplus
extern "C" {{
#endif

typedef {precision.c_type} {p}_real;

#define {P}_D {d}            /* number of basis functions d */
{n_def}#define {P}_NCHI ({P}_D + 1)   /* length of chi_{{t-1}} = [phi(x_{{t-1}}), u_{{t-1}}]  (18) */
#define {P}_NEST ({P}_D + 3)   /* length of the estimate [theta, b, D, eps]  (19) */

/* status bits returned by the step function (0 = {P}_OK) */
#define {P}_OK 0
#define {P}_STATUS_NONFINITE_INPUT 1  /* an input was NaN or +-inf: nothing was computed */
#define {P}_STATUS_INVALID_INPUT 2    /* g < 0{', or b = 0 (u would divide by zero)' if ctrl else ''} */
#define {P}_STATUS_OVERFLOW 4         /* finite inputs, but a result or ||w||^2 overflowed */
{sing}
typedef struct {{
    {p}_real theta[{P}_D];   /* theta_t, the model parameters (2) */
    {p}_real b;              /* b_t, the control gain estimate, kept away from 0 (12), (25) */
    {p}_real D;              /* D_t, the estimate of the bound on Delta / g (7) */
    {p}_real eps;            /* eps_t, the estimate of the bound on v (6) */
{state_extra}}} {p}_state;

typedef struct {{
    {p}_real gamma;   /* gamma_t, the relaxation gain (25) */
    {p}_real ebar;    /* ebar_t = y_t - theta_{{t-1}}^T phi - b_{{t-1}} u_{{t-1}}  (16) */
    {p}_real f0;      /* f0 = |ebar_t| - D0 outside the dead zone, else 0  (15) */
    {p}_real D0;      /* D0(t) = eps_{{t-1}} + D_{{t-1}} g_t  (21) */
    {p}_real norm2;   /* ||w_t||^2, the normalization of (20) */
    int active;       /* 1: outside the dead zone (the estimate moved); 0: inside; -1: error */
}} {p}_diag;

{api}

#ifdef __cplusplus
}}
#endif

#endif /* {P}_H */
"""


def _work_decls(p: str, k: Kernel, n_in: int, n_out: int) -> str:
    iw = f"int iw[{k.sz_iw}];" if k.sz_iw else ""
    w = f"{p}_real w[{k.sz_w}];" if k.sz_w else ""
    return (f"    const {p}_real *arg[{max(k.sz_arg, n_in)}];\n    {p}_real *res[{max(k.sz_res, n_out)}];\n"
            + (f"    {iw}\n" if iw else "") + (f"    {w}\n" if w else ""))


def _call(k: Kernel) -> str:
    return f"{k.c_name}(arg, res, {'iw' if k.sz_iw else '0'}, {'w' if k.sz_w else '0'}, 0)"


def _source(p: str, P: str, what: What, precision: Precision, kernel_c: str, kernels: list[Kernel],
            desc: str, version: str) -> str:
    ctrl = what is What.CONTROLLER
    zero = "0.0f" if precision is Precision.FLOAT else "0.0"
    common = f"""/* {p}.c: generated by symadapt.codegen; do not edit. {precision.value} precision.
 *
 * From {desc}.
 * Part 1 is the CasADi {version} code generator's output for the package's Function(s),
 * reduced to static kernels; part 2 is the wrapper declared in {p}.h.
 * C99; no allocation, no stdio, no mutable static state; exports only {p}_* symbols.
 */
#include "{p}.h"

#include <math.h>

#define casadi_real {p}_real
#define casadi_int int

/* ---- part 1: CasADi kernel(s) ------------------------------------------------------ */
{kernel_c}

/* ---- part 2: wrapper ---------------------------------------------------------------- */
/* sum of a[i] - a[i]: 0 when every a[i] is finite, NaN when one is NaN or +-inf (IEEE 754;
 * do not compile with -ffast-math / -ffinite-math-only). One test for many values. */
static {p}_real {p}_nonfinite(const {p}_real *a, int n)
{{
    {p}_real z = 0;
    int i;
    for (i = 0; i < n; ++i) {{
        z += a[i] - a[i];
    }}
    return z;
}}

static void {p}_fail_diag({p}_diag *diag)
{{
    if (diag) {{
        diag->gamma = NAN;
        diag->ebar = NAN;
        diag->f0 = NAN;
        diag->D0 = NAN;
        diag->norm2 = NAN;
        diag->active = -1;
    }}
}}

static void {p}_pack(const {p}_state *s, {p}_real est[{P}_NEST])
{{
    int i;
    for (i = 0; i < {P}_D; ++i) {{
        est[i] = s->theta[i];
    }}
    est[{P}_D] = s->b;
    est[{P}_D + 1] = s->D;
    est[{P}_D + 2] = s->eps;
}}

static void {p}_unpack(const {p}_real est[{P}_NEST], {p}_state *s)
{{
    int i;
    for (i = 0; i < {P}_D; ++i) {{
        s->theta[i] = est[i];
    }}
    s->b = est[{P}_D];
    s->D = est[{P}_D + 1];
    s->eps = est[{P}_D + 2];
}}
"""
    if not ctrl:
        k = kernels[0]
        wrapper = f"""
int {p}_step(const {p}_state *prev, const {p}_real chi[{P}_NCHI], {p}_real g, {p}_real y,
             {p}_state *next, {p}_diag *diag)
{{
    {p}_real est[{P}_NEST], c[{P}_NCHI], est_next[{P}_NEST], gv = g, yv = y;
    {p}_real out[6];    /* gamma, ebar, f0, D0, active, norm2 */
{_work_decls(p, k, 4, 7)}    int i, status = {P}_OK;

    {p}_pack(prev, est);
    for (i = 0; i < {P}_NCHI; ++i) {{
        c[i] = chi[i];
    }}
    /* g < 0 is rejected before the kernel runs (with the printed normalization 1 + ||chi||^2 + g
     * of (22)-(24) it could divide by zero). Non-finite inputs are detected from the outputs:
     * a NaN or +-inf in the estimate reaches estimate_next, in chi or y reaches ebar (16), in g
     * reaches D0 (21), so one test on the results covers them; the inputs are examined only
     * on that (rare) path, to tell the caller which status applies. The kernel is safe on any
     * input with g >= 0 or NaN: its divisors are ||w||^2 >= 1 (or NaN) and a guarded c_t != 0. */
    if (gv < {zero} && gv - gv == {zero}) {{   /* finite g < 0; g = -inf is a non-finite input */
        status = {P}_STATUS_INVALID_INPUT;
    }} else {{
        arg[0] = est;
        arg[1] = c;
        arg[2] = &gv;
        arg[3] = &yv;
        res[0] = est_next;
        for (i = 0; i < 6; ++i) {{
            res[i + 1] = &out[i];
        }}
        (void){_call(k)};
        if (!({p}_nonfinite(est_next, {P}_NEST) + {p}_nonfinite(out, 6) == {zero})) {{
            status = ({p}_nonfinite(est, {P}_NEST) + {p}_nonfinite(c, {P}_NCHI) + (gv - gv) + (yv - yv)
                      == {zero}) ? {P}_STATUS_OVERFLOW : {P}_STATUS_NONFINITE_INPUT;
        }}
    }}
    if (status != {P}_OK) {{
        for (i = 0; i < {P}_NEST; ++i) {{
            est_next[i] = NAN;
        }}
        {p}_unpack(est_next, next);
        {p}_fail_diag(diag);
        return status;
    }}
    {p}_unpack(est_next, next);
    if (diag) {{
        diag->gamma = out[0];
        diag->ebar = out[1];
        diag->f0 = out[2];
        diag->D0 = out[3];
        diag->active = out[4] != {zero};
        diag->norm2 = out[5];
    }}
    return {P}_OK;
}}
"""
    else:
        ks, ki = kernels
        wrapper = f"""
int {p}_control_init({p}_state *s, {p}_real ystar)
{{
    {p}_real est[{P}_NEST], x[{P}_N], ys = ystar, u = NAN, singular;
{_work_decls(p, ki, 3, 2)}    int i, status = {P}_OK;

    {p}_pack(s, est);
    for (i = 0; i < {P}_N; ++i) {{
        x[i] = s->x[i];
    }}
    if (!({p}_nonfinite(est, {P}_NEST) + {p}_nonfinite(x, {P}_N) + (ys - ys) == {zero})) {{
        status = {P}_STATUS_NONFINITE_INPUT;
    }} else if (est[{P}_D] == {zero}) {{
        status = {P}_STATUS_INVALID_INPUT;
    }} else {{
        arg[0] = est;
        arg[1] = x;
        arg[2] = &ys;
        res[0] = &u;
        res[1] = &singular;
        (void){_call(ki)};
        if (!(u - u == {zero})) {{
            status = {P}_STATUS_OVERFLOW;
            u = NAN;
        }}
    }}
    s->u = status == {P}_OK ? u : NAN;
    return status;
}}

int {p}_step(const {p}_state *prev, {p}_real y, {p}_real g, {p}_real ystar,
             {p}_state *next, {p}_diag *diag)
{{
    {p}_real est[{P}_NEST], x[{P}_N], uv, yv = y, gv = g, ys = ystar;
    {p}_real est_next[{P}_NEST], x_next[{P}_N], u_next, singular;
    {p}_real out[6];    /* gamma, ebar, f0, D0, active, norm2 */
{_work_decls(p, ks, 6, 10)}    int i, status = {P}_OK;

    {p}_pack(prev, est);
    for (i = 0; i < {P}_N; ++i) {{
        x[i] = prev->x[i];
    }}
    uv = prev->u;
    /* the inputs are checked before the kernel: a basis may map a non-finite x to a finite
     * phi(x) (for example through fmax), so the outputs alone would not show it */
    if (!({p}_nonfinite(est, {P}_NEST) + {p}_nonfinite(x, {P}_N) + (uv - uv) + (yv - yv) + (gv - gv)
          + (ys - ys) == {zero})) {{
        status = {P}_STATUS_NONFINITE_INPUT;
    }} else if (gv < {zero} || est[{P}_D] == {zero}) {{
        status = {P}_STATUS_INVALID_INPUT;
    }} else {{
        arg[0] = est;
        arg[1] = x;
        arg[2] = &uv;
        arg[3] = &yv;
        arg[4] = &gv;
        arg[5] = &ys;
        res[0] = est_next;
        res[1] = x_next;
        res[2] = &u_next;
        for (i = 0; i < 6; ++i) {{
            res[i + 3] = &out[i];
        }}
        res[9] = &singular;
        (void){_call(ks)};
        if (!({p}_nonfinite(est_next, {P}_NEST) + {p}_nonfinite(out, 6) + (u_next - u_next) == {zero})) {{
            status = {P}_STATUS_OVERFLOW;
        }} else if (singular != {zero}) {{   /* b_t = 0: the guarded (11) is flagged, not used */
            status = {P}_STATUS_SINGULAR;
        }}
    }}
    if (status != {P}_OK) {{
        for (i = 0; i < {P}_NEST; ++i) {{
            est_next[i] = NAN;
        }}
        {p}_unpack(est_next, next);
        for (i = 0; i < {P}_N; ++i) {{
            next->x[i] = NAN;
        }}
        next->u = NAN;
        {p}_fail_diag(diag);
        return status;
    }}
    {p}_unpack(est_next, next);
    for (i = 0; i < {P}_N; ++i) {{
        next->x[i] = x_next[i];
    }}
    next->u = u_next;
    if (diag) {{
        diag->gamma = out[0];
        diag->ebar = out[1];
        diag->f0 = out[2];
        diag->D0 = out[3];
        diag->active = out[4] != {zero};
        diag->norm2 = out[5];
    }}
    return {P}_OK;
}}
"""
    return common + wrapper


def _example(p: str, P: str, what: What, precision: Precision, d: int, basis: Basis | None) -> str:
    f = "f" if precision is Precision.FLOAT else ""
    R = f"{p}_real"
    # extremes of the type (converting an out-of-range double to float is undefined)
    specials = ("0.0, -0.0, 1e-38, -1e-38, 1e38, -1e38, 1e-30, 1e30, 1e-45, 3e38, 1.0, -1.0"
                if precision is Precision.FLOAT else
                "0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1e-30, 1e30, 5e-324, 1.7e308, 1.0, -1.0")
    stress = f"""
/* --stress N: N steps on inputs drawn over a wide range, including 0, -0, +-inf, NaN,
 * tiny and huge values; counts the status codes. Used for sanitizer runs. */
static {R} wild(unsigned long *s)
{{
    static const double special[] = {{{specials}}};
    unsigned long k = (lcg(s) >> 16) % 16u;   /* high bits: the low ones cycle */
    double mant = (double)((lcg(s) >> 4) % 2000001u) / 1e6 - 1.0;
    if (k < 12u) {{
        return ({R})special[k];
    }}
    if (k == 12u) {{
        return ({R})(mant * pow(10.0, (double)((lcg(s) >> 16) % 61u) - 30.0));
    }}
    if (k == 13u) {{
        return ({R})INFINITY * (mant < 0.0 ? -1 : 1);
    }}
    if (k == 14u) {{
        return ({R})NAN;
    }}
    return ({R})(mant * 10.0);
}}
"""
    lcg = """static unsigned long lcg(unsigned long *s)
{
    *s = (*s * 1103515245ul + 12345ul) & 0x7ffffffful;
    return *s;
}

static double uniform(unsigned long *s)   /* in [-1, 1] */
{
    return (double)lcg(s) / (double)0x3fffffff - 1.0;
}
"""
    if what is What.UPDATE:
        body = f"""
int main(int argc, char **argv)
{{
    /* Identify y_t = theta^T chi_{{t-1}} + v_t on random regressors; theta_true = 0.5, 1, 1.5, ...
     * and b_true = 2, with |v_t| <= 0.1 (eps = 0.1, g_t = 0). */
    {p}_state s = {{{{0}}, 1.0{f}, 0.0{f}, 0.0{f}}};
    {p}_diag diag;
    {R} chi[{P}_NCHI], truth[{P}_NCHI], y;
    unsigned long seed = 1u;
    long t, steps = 2000, moves = 0, bad[16] = {{0}};
    double worst = 0.0;
    int i, status;

    if (argc == 3 && strcmp(argv[1], "--stress") == 0) {{
        steps = atol(argv[2]);
        for (t = 0; t < steps; ++t) {{
            for (i = 0; i < {P}_D; ++i) {{
                s.theta[i] = wild(&seed);
            }}
            s.b = wild(&seed);
            s.D = wild(&seed);
            s.eps = wild(&seed);
            for (i = 0; i < {P}_NCHI; ++i) {{
                chi[i] = wild(&seed);
            }}
            y = wild(&seed);
            status = {p}_step(&s, chi, wild(&seed), y, &s, &diag);
            bad[status & 15]++;
        }}
        printf("stress: %ld steps; status 0: %ld, nonfinite input: %ld, invalid input: %ld, overflow: %ld, "
               "singular: %ld\\n", steps, bad[0], bad[1], bad[2], bad[4], bad[8]);
        return 0;
    }}
    for (i = 0; i < {P}_NCHI; ++i) {{
        truth[i] = ({R})(0.5 * (i + 1));
    }}
    truth[{P}_D] = 2.0{f};
    for (t = 0; t < steps; ++t) {{
        y = ({R})(0.1 * uniform(&seed));
        for (i = 0; i < {P}_NCHI; ++i) {{
            chi[i] = ({R})uniform(&seed);
            y += truth[i] * chi[i];
        }}
        status = {p}_step(&s, chi, 0.0{f}, y, &s, &diag);
        if (status != {P}_OK) {{
            printf("step %ld: status %d\\n", t, status);
            return 1;
        }}
        moves += diag.active;
        if (t >= steps - 500 && fabs((double)diag.ebar) > worst) {{
            worst = fabs((double)diag.ebar);
        }}
    }}
    /* The law guarantees bounded errors, not convergence to the true parameters: it stops
     * moving once |ebar_t| lies inside the dead zone D0 it has learned (15), (21). */
    printf("after %ld steps (%ld outside the dead zone):\\n", steps, moves);
    for (i = 0; i < {P}_D; ++i) {{
        printf("  theta[%d] = %.6g (data generated with %.6g)\\n", i, (double)s.theta[i], (double)truth[i]);
    }}
    printf("  b = %.6g (data: 2), D = %.6g, eps = %.6g (noise bound 0.1)\\n", (double)s.b, (double)s.D,
           (double)s.eps);
    printf("  max |ebar| over the last 500 steps: %.6g, dead zone D0 = eps + D g = %.6g\\n", worst,
           (double)s.eps);
    return 0;
}}
"""
    else:
        paper = basis is not None and basis.name == "paper"
        plant = "-0.5 * x * x * x / (1.0 + x * x) + 4.0 * u" if paper else "0.5 * x + 2.0 * u"
        plant_text = ("the Section 5 example, theta = -0.5, b = 4" if paper
                      else "a stable linear stand-in, y_t = 0.5 y_{t-1} + 2 u_{t-1}")
        body = f"""
int main(int argc, char **argv)
{{
    /* Closed loop: the controller against a plant simulated here in the example. */
    {p}_state s = {{{{0}}, 0.5{f}, 0.0{f}, 0.0{f}, {{0}}, 0.0{f}}};
    {p}_diag diag;
    {R} y = 0.0{f}, ystar;
    unsigned long seed = 1u;
    long t, steps = 200, bad[16] = {{0}};
    int i, status;

    if (argc == 3 && strcmp(argv[1], "--stress") == 0) {{
        steps = atol(argv[2]);
        for (t = 0; t < steps; ++t) {{
            for (i = 0; i < {P}_D; ++i) {{
                s.theta[i] = wild(&seed);
            }}
            s.b = wild(&seed);
            s.D = wild(&seed);
            s.eps = wild(&seed);
            for (i = 0; i < {P}_N; ++i) {{
                s.x[i] = wild(&seed);
            }}
            s.u = wild(&seed);
            y = wild(&seed);
            ystar = wild(&seed);
            status = {p}_step(&s, y, wild(&seed), ystar, &s, &diag);
            bad[status & 15]++;
        }}
        printf("stress: %ld steps; status 0: %ld, nonfinite input: %ld, invalid input: %ld, overflow: %ld, "
               "singular: %ld\\n", steps, bad[0], bad[1], bad[2], bad[4], bad[8]);
        return 0;
    }}
    for (i = 0; i < {P}_D; ++i) {{
        s.theta[i] = 1.5{f};
    }}
    if ({p}_control_init(&s, 1.0{f}) != {P}_OK) {{
        return 1;
    }}
    for (t = 1; t <= steps; ++t) {{
        double x = (double)s.x[0], u = (double)s.u;
        double g = fabs(sin(0.6 * (double)t));
        /* plant: {plant_text} */
        y = ({R})({plant} + 0.5 * ((lcg(&seed) >> 16) & 1u ? 1.0 : -1.0) * 0.2
                   + g * 0.5 * (uniform(&seed) + 1.0));
        ystar = t <= steps / 2 ? 1.0{f} : 2.0{f};
        status = {p}_step(&s, y, ({R})g, ystar, &s, &diag);
        if (status != {P}_OK) {{
            printf("step %ld: status %d\\n", t, status);
            return 1;
        }}
        if (t % 20 == 0) {{
            printf("t = %3ld  y = %9.5f  y* = %4.1f  u = %9.5f  b = %8.5f  active = %d\\n", t, (double)y,
                   (double)ystar, (double)s.u, (double)s.b, diag.active);
        }}
    }}
    return 0;
}}
"""
    return f"""/* Example for {p}.h: build with `make`, run ./example (demo) or ./example --stress N. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "{p}.h"

{lcg}{stress}{body}"""


def _makefile(p: str, precision: Precision) -> str:
    return f"""# Builds the example and the library object for {p}.c ({precision.value} precision).
#   make            ./example            (demo run: ./example; sanitizer: make sanitize)
#   make lib        {p}.o               (the object to link into firmware)
#   make OPT=-O3    (on x86-64 the d = 1 update is about 25 % faster at -O3; see docs/codegen.md)
CC      ?= cc
CSTD    ?= -std=c99
WARN    ?= -pedantic -Wall -Wextra -Werror
OPT     ?= -O2
# -ffp-contract=off: no fused multiply-add, so results round as in symadapt's evaluation
CFLAGS  ?= $(OPT) $(CSTD) $(WARN) -ffp-contract=off
LDLIBS  ?= -lm
SANITIZE = -fsanitize=address,undefined,float-divide-by-zero -fno-sanitize-recover=all -g

.PHONY: all lib run sanitize clean
all: example

lib: {p}.o

{p}.o: {p}.c {p}.h
\t$(CC) $(CFLAGS) -c {p}.c -o $@

example: main.c {p}.o {p}.h
\t$(CC) $(CFLAGS) main.c {p}.o -o $@ $(LDLIBS)

run: example
\t./example

example_sanitize: main.c {p}.c {p}.h
\t$(CC) -O1 $(CSTD) $(WARN) $(SANITIZE) main.c {p}.c -o $@ $(LDLIBS)

sanitize: example_sanitize
\t./example_sanitize --stress 100000

clean:
\trm -f example example_sanitize {p}.o
"""


def _cmake(p: str) -> str:
    return f"""# CMake snippet: include({p}.cmake) from your CMakeLists.txt, then
#   target_link_libraries(your_firmware PRIVATE {p})
add_library({p} STATIC ${{CMAKE_CURRENT_LIST_DIR}}/{p}.c)
target_include_directories({p} PUBLIC ${{CMAKE_CURRENT_LIST_DIR}})
set_target_properties({p} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options({p} PRIVATE -ffp-contract=off)
endif()
find_library({p}_LIBM m)
if({p}_LIBM)
  target_link_libraries({p} PUBLIC ${{{p}_LIBM}})
endif()
"""


def _readme(code: GeneratedCode, desc: str, kernels: list[Kernel]) -> str:
    p, P = code.prefix, code.prefix.upper()
    R = f"{p}_real"
    ctrl = code.what is What.CONTROLLER
    size_real = 4 if code.precision is Precision.FLOAT else 8
    n_state = code.d + 3 + ((code.N or 0) + 1 if ctrl else 0)
    stack = sum(k.sz_w for k in kernels)
    api = (f"""- `int {p}_control_init({p}_state *s, {R} ystar)`: u_0 of (11) from the initial estimate and
  past outputs, written to `s->u`.
- `int {p}_step(const {p}_state *prev, {R} y, {R} g, {R} ystar, {p}_state *next, {p}_diag *diag)`:
  one step t-1 -> t: the law with chi_{{t-1}} = [phi(prev->x), prev->u], then x_t and u_t (11)
  in `next->x`, `next->u`. Apply `next->u` to the plant.""" if ctrl else
           f"""- `int {p}_step(const {p}_state *prev, const {R} chi[{P}_NCHI], {R} g, {R} y, {p}_state *next,
  {p}_diag *diag)`: one update of (15)-(24) with chi_{{t-1}} = [phi(x_{{t-1}}), u_{{t-1}}] (18), the
  bound g_t >= 0 of (7) and the output y_t.""")
    sing_row = (f"| `{P}_STATUS_SINGULAR` (8) | b_t = 0 after the update (possible with FixedGain, or when "
                f"rho abs(b_(t-1)) underflows) | all NaN, active = -1 |\n" if ctrl else "")
    kind = "controller" if ctrl else "update law"
    sizes = f"`{P}_D` = d = {code.d}, `{P}_NCHI` = d + 1, `{P}_NEST` = d + 3"
    if ctrl:
        sizes += f", `{P}_N` = N = {code.N}"
    state = f"`theta[{P}_D]`, `b`, `D`, `eps` (the estimate (19))"
    if ctrl:
        state += f", `x[{P}_N]` (past outputs y_{{t-1}}..y_{{t-N}}), `u` (u_{{t-1}})"
    invalid = "g < 0" + (", or b = 0 (the control (11) would divide by zero)" if ctrl else "")
    limit = "1.8e19" if code.precision is Precision.FLOAT else "1.3e154"
    libm = " (fabsf only; a single-precision FPU is enough)" if code.precision is Precision.FLOAT else ""
    return f"""# {p}: the symadapt adaptive {kind} in C ({code.precision.value})

Generated by `symadapt.codegen` from {desc}. The arithmetic is the CasADi code generator's
output for the package's own Function(s) ({', '.join(f.name() for f in code.functions)}); the wrapper
only packs the struct, checks the inputs and reports a status.

## Files

| file | what |
|---|---|
| `{p}.h`, `{p}.c` | the library: C99, no allocation, no stdio, no static state, exports only `{p}_*` |
| `main.c` | an example (uses stdio); `./example --stress N` runs N wide-range random steps |
| `Makefile` | `make` builds and `make run` runs the example; `make sanitize` runs it under ASan+UBSan |
| `{p}.cmake` | `include({p}.cmake)` then link the `{p}` target |

## API

- `{R}` is `{code.precision.c_type}`. {sizes}.
- `{p}_state`: {state}.
  {n_state} reals = {n_state * size_real} bytes (plus any padding).
- `{p}_diag`: `gamma` (25), `ebar` (16), `f0` (15), `D0` (21), `norm2` = ||w_t||^2 (20), `active`
  (1 outside the dead zone, 0 inside, -1 after an error).
{api}

`next` may be the same object as `prev`; `diag` may be NULL. The caller owns all memory; the
functions use {f"a work array of {stack * size_real} bytes and " if stack else ""}local variables on the stack
and nothing else (measure with `-fstack-usage` for your target).

## Status

The return value is `{P}_OK` (0) or a bit mask:

| bit | meaning | outputs |
|---|---|---|
| `{P}_STATUS_NONFINITE_INPUT` (1) | an input (state or argument) is NaN or +-inf | all NaN, active = -1 |
| `{P}_STATUS_INVALID_INPUT` (2) | {invalid} | all NaN, active = -1 |
| `{P}_STATUS_OVERFLOW` (4) | finite inputs, but a result or the norm (20) is not finite | all NaN, active = -1 |
{sing_row}
Overflow first occurs when 1 + ||chi||^2 + g^2 exceeds the largest {code.precision.value}
(||chi|| about {limit}); below that every output of a step is finite.
On a nonzero status keep your previous state (do not update in place if you need it).

## Build

    make            # example with cc -std=c99 -pedantic -Wall -Wextra -Werror
    make run
    make sanitize   # ASan + UBSan (float-divide-by-zero included) over 100000 wide-range inputs

Compile with `-ffp-contract=off` (and without `-ffast-math`) for results that round like
symadapt's own evaluation. Link with `-lm`{libm}.
"""


# -- generate ---------------------------------------------------------------------------
def _resolve(d, basis, what):
    if basis is not None and not isinstance(basis, Basis):
        raise ParameterTypeError("basis", "a symadapt.Basis or None", basis)
    if d is not None:
        d = v.positive_int("d", d)
    if basis is not None:
        if d is not None and d != basis.d:
            raise ShapeError("d", f"d equal to the basis' d = {basis.d}", d)
        d = basis.d
    if d is None:
        d = 1
    if what is What.CONTROLLER and basis is None:
        if d != 1:
            raise ValidationError("basis", "a Basis for the controller when d != 1 (the default is "
                                  "the Section 5 basis, d = 1)", None)
        basis = Basis.paper()
    return d, basis


def generate(out_dir, *, prefix: str = "symadapt", precision: Precision = Precision.DOUBLE,
             what: What = What.UPDATE, d: int | None = None, basis: Basis | None = None,
             gain: GainPolicy | None = None, variant: Variant = Variant.CORRECTED) -> GeneratedCode:
    """Write ``NAME.c``, ``NAME.h``, ``main.c``, ``Makefile``, ``NAME.cmake`` and ``README.md``.

    Parameters
    ----------
    out_dir : directory to write (created if needed; files are overwritten).
    prefix : NAME, the prefix of every exported C symbol (a C identifier, validated).
    precision : Precision.DOUBLE or Precision.FLOAT (single precision throughout).
    what : What.UPDATE (the law (15)-(24)) or What.CONTROLLER (law + control (11)).
    d : number of basis functions (default: the basis' d, else 1).
    basis : the basis phi (2); needed by What.CONTROLLER (default Basis.paper() when d = 1).
    gain : the gamma_t policy (25), default SingularityAvoidingGain().
    variant : Variant of (15)/(22)-(24), default CORRECTED.
    """
    prefix = validate_prefix(prefix)
    precision = v.enum_member("precision", precision, Precision)
    what = v.enum_member("what", what, What)
    variant = v.enum_member("variant", variant, Variant)
    if isinstance(out_dir, (str, Path)):
        out = Path(out_dir)
    else:
        raise ParameterTypeError("out_dir", "a directory path (str or pathlib.Path)", out_dir)
    if out.exists() and not out.is_dir():
        raise ValidationError("out_dir", "a directory (or a path to create one)", str(out))
    d, basis = _resolve(d, basis, what)
    law = AdaptiveLaw(d, variant=variant, gain=gain)
    if what is What.UPDATE:
        functions = (law.casadi_function(),)
    else:
        functions = controller_functions(basis, law)
    kernel_c, kernels = kernel_source(list(functions), precision)
    out.mkdir(parents=True, exist_ok=True)
    code = GeneratedCode(out_dir=out, prefix=prefix, precision=precision, what=what, d=d,
                         N=basis.N if what is What.CONTROLLER else None, law=law,
                         basis=basis, functions=tuple(functions))
    desc = _describe(law, basis if what is What.CONTROLLER else None)
    P = prefix.upper()
    version = cs.CasadiMeta.version()
    code.header.write_text(_header(prefix, P, what, precision, d, code.N, desc))
    code.source.write_text(_source(prefix, P, what, precision, kernel_c, kernels, desc, version))
    code.example.write_text(_example(prefix, P, what, precision, d, basis))
    code.makefile.write_text(_makefile(prefix, precision))
    code.cmake.write_text(_cmake(prefix))
    code.readme.write_text(_readme(code, desc, kernels))
    return code
