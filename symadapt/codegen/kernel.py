"""The CasADi code generator's output, reduced to static kernels.

:func:`kernel_source` runs ``casadi.CodeGenerator`` on the package's own Functions (the law's
:meth:`~symadapt.law.EstimatorLaw.casadi_function`, or the controller's step and initial
Functions) and keeps only the arithmetic: the scalar helpers and one
``static int casadi_fK(arg, res, iw, w, mem)`` per Function. The CasADi ABI (names, sparsity
patterns, checkout/release) is dropped, so nothing of this part is exported. For a float
build the text is made single precision (:func:`_single_precision`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import casadi as cs

from .._validate import enum_member
from .options import CodegenError, Precision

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
    """Make generated C single precision: f-suffixed literals, f-variant libm calls.

    Parameters
    ----------
    code : str
        C text with ``double`` literals (``0.5``, ``1e-3``) and libm calls (``fabs(``).

    Returns
    -------
    str
        The same text with every floating literal suffixed ``f`` and every libm call
        of :data:`_LIBM` renamed to its ``f`` variant (``fabsf(``).
    """
    code = _LIBM_RE.sub(lambda m: m.group(1) + "f(", code)
    return _FLOAT_LITERAL.sub(lambda m: m.group(1) + "f", code)


@dataclass(frozen=True)
class Kernel:
    """One CasADi-generated function, as static C, with its work sizes.

    Attributes
    ----------
    function : casadi.Function
        The Function the kernel was generated from.
    c_name : str
        Name of the static C function (``casadi_f0``, ``casadi_f1``, ...).
    sz_arg, sz_res : int
        Lengths of the ``arg`` and ``res`` pointer arrays CasADi asks for.
    sz_iw, sz_w : int
        Lengths of the integer and real work arrays the kernel body really uses (0 when
        it keeps every value in local variables, the usual case for an SX Function).
    """

    function: cs.Function
    c_name: str
    sz_arg: int
    sz_res: int
    sz_iw: int
    sz_w: int

    @property
    def call(self) -> str:
        """The C call of the kernel on the wrapper's ``arg``/``res`` (and ``iw``/``w`` when
        it uses them): ``casadi_f0(arg, res, 0, 0, 0)``."""
        return f"{self.c_name}(arg, res, {'iw' if self.sz_iw else '0'}, {'w' if self.sz_w else '0'}, 0)"


def _one_variable_per_value(fn: cs.Function) -> cs.Function:
    """An SX Function as the same instructions without reuse of its work variables.

    CasADi's default (``live_variables``) lets one C variable hold several values in turn;
    with one variable per value a comparison never overwrites the operand it tests, so an
    interval analysis with an equality domain (``make analyze``) relates a selected value
    to the condition that selected it. The instructions (and so every result) are the same;
    the compiler allocates registers as before. Other Functions are returned unchanged.
    """
    if not fn.is_a("SXFunction"):
        return fn
    ins = fn.sx_in()
    return cs.Function(fn.name(), ins, fn.call(ins), fn.name_in(), fn.name_out(), {"live_variables": False})


def kernel_source(functions: list[cs.Function], precision: Precision) -> tuple[str, list[Kernel]]:
    """The CasADi code generator's output for ``functions``, reduced to static kernels.

    Keeps the scalar helpers (made static) and one ``static int casadi_fK(arg, res, iw, w,
    mem)`` per function; drops the CasADi ABI boilerplate (names, sparsity patterns,
    checkout/release), so the object exports nothing from this part.

    Parameters
    ----------
    functions : list of casadi.Function
        The Functions, in the order their kernels are wanted (``casadi_f0`` first).
    precision : Precision
        For Precision.FLOAT the code is made single precision (:func:`_single_precision`).

    Returns
    -------
    code : str
        The helpers and kernels, C text without includes (it expects ``casadi_real`` and
        ``casadi_int`` to be defined).
    kernels : list of Kernel
        One per Function, with the C name and the work sizes of its kernel.

    Raises
    ------
    ParameterTypeError
        ``precision`` is not a Precision.
    CodegenError
        The CasADi output does not have the expected layout (another CasADi version).
    """
    precision = enum_member("precision", precision, Precision)
    gen = cs.CodeGenerator("symadapt_kernel.c", {"casadi_real": precision.c_type, "casadi_int": "int",
                                                 "with_header": False})
    built = [_one_variable_per_value(fn) for fn in functions]
    for fn in built:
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
    for fn, bf, m in zip(functions, built, heads, strict=True):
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
        kernels.append(Kernel(fn, m.group(1), bf.sz_arg(), bf.sz_res(), bf.sz_iw() if uses_iw else 0,
                              bf.sz_w() if uses_w else 0))
    code = helpers + "\n\n" + "\n\n".join(kernels_c)
    if "casadi_inf" in code or "casadi_nan" in code:
        code = "#define casadi_inf INFINITY\n#define casadi_nan NAN\n" + code
    if precision is Precision.FLOAT:
        code = _single_precision(code)
    return code, kernels
