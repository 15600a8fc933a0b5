"""The values of the templates' placeholders, computed from what is generated.

:func:`context` turns a :class:`~symadapt.codegen.generator.GeneratedCode` and its kernels
into the dict :class:`~symadapt.codegen.render.Renderer` renders from: names, sizes, the
kernel text, the line guards, and the few snippets that are computed rather than written
(the work-array declarations, the kernel calls, the special values of the example, the
initial values of a law's extra state).
"""

from __future__ import annotations

import casadi as cs
import numpy as np

from ..law import AdaptiveLaw
from ..law.protocol import DIAGNOSTICS
from . import analysis
from .kernel import Kernel
from .options import SEMANTIC_FLAGS, CodegenError, Precision, What
from .render import guard

# extremes of the type for the example's --stress mode (converting an out-of-range double
# to float is undefined behaviour, so the float list stays inside float's range)
_SPECIALS = {
    Precision.FLOAT: "0.0, -0.0, 1e-38, -1e-38, 1e38, -1e38, 1e-30, 1e30, 1e-45, 3e38, 1.0, -1.0",
    Precision.DOUBLE: "0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1e-30, 1e30, 5e-324, 1.7e308, 1.0, -1.0",
}
# ||chi|| at which 1 + ||chi||^2 + g^2 first overflows (README)
_OVERFLOW = {Precision.FLOAT: "1.8e19", Precision.DOUBLE: "1.3e154"}
# the initial b of the examples' states (update: identification; controller: closed loop)
_EXAMPLE_B0 = {What.UPDATE: 1.0, What.CONTROLLER: 0.5}


def describe(law, basis) -> str:
    """The description line of the generated files: ``law.describe()`` and the basis.

    Parameters
    ----------
    law : EstimatorLaw
        The law generated.
    basis : Basis or None
        The controller's basis (None for the update law).

    Returns
    -------
    str
        For example ``AdaptiveLaw(d=1, ...), basis 'paper' (N=1, d=1)``.
    """
    text = law.describe()
    if basis is not None:
        text += f", basis '{basis.name}' (N={basis.N}, d={basis.d})"
    return text


def work_declarations(prefix: str, kernel: Kernel) -> str:
    """The wrapper's ``arg``/``res`` pointer arrays and the work arrays ``kernel`` uses.

    Parameters
    ----------
    prefix : str
        The C prefix (``NAME_real`` is the element type of ``w``).
    kernel : Kernel
        The kernel the arrays are passed to (at least one pointer per input and output of
        its Function, which the wrapper sets).

    Returns
    -------
    str
        Declaration lines, each indented by four spaces and ending with a newline.
    """
    fn = kernel.function
    lines = [f"const {prefix}_real *arg[{max(kernel.sz_arg, fn.n_in())}];",
             f"{prefix}_real *res[{max(kernel.sz_res, fn.n_out())}];"]
    if kernel.sz_iw:
        lines.append(f"int iw[{kernel.sz_iw}];")
    if kernel.sz_w:
        lines.append(f"{prefix}_real w[{kernel.sz_w}];")
    return "".join(f"    {line}\n" for line in lines)


# the wrapper's C variable of each input / output of the kernels, by the Function's names
# (:data:`symadapt.law.protocol.INPUTS`, :data:`symadapt.controller.CONTROLLER_INPUTS`, ...)
_ARGS = {"estimate": "est", "chi": "c", "x": "x", "u": "&uv", "y": "&yv", "g": "&gv", "ystar_next": "&ys"}
_RESULTS = {"estimate_next": "est_next", "x_next": "x_next", "u_next": "&u_next", "u": "&u", "singular": "&singular"}


def bind(kernel: Kernel) -> str:
    """The lines that point the kernel's ``arg``/``res`` at the wrapper's variables.

    The order is the Function's own (``name_in()``, ``name_out()``), so the wrapper cannot
    pass the inputs in another order than the kernel reads them. The diagnostics
    :data:`~symadapt.law.protocol.DIAGNOSTICS` go to ``out[0..5]`` through one loop.

    Parameters
    ----------
    kernel : Kernel
        The update kernel, or the controller's step or init kernel.

    Returns
    -------
    str
        C statements, indented by eight spaces, each line ending with a newline.

    Raises
    ------
    CodegenError
        The Function has an input or output the wrapper does not know, or its diagnostics
        are not the six of DIAGNOSTICS in that order.
    """
    fn = kernel.function
    lines = []
    for i, name in enumerate(fn.name_in()):
        if name not in _ARGS:
            raise CodegenError(f"{fn.name()}: input {name!r} has no variable in the wrapper")
        lines.append(f"arg[{i}] = {_ARGS[name]};")
    names = fn.name_out()
    i = 0
    while i < len(names):
        if names[i] == DIAGNOSTICS[0]:
            if tuple(names[i:i + len(DIAGNOSTICS)]) != DIAGNOSTICS:
                raise CodegenError(f"{fn.name()}: diagnostics {names[i:]} are not {DIAGNOSTICS}")
            lines += [f"for (i = 0; i < {len(DIAGNOSTICS)}; ++i) {{", f"    res[i + {i}] = &out[i];", "}"]
            i += len(DIAGNOSTICS)
            continue
        if names[i] not in _RESULTS:
            raise CodegenError(f"{fn.name()}: output {names[i]!r} has no variable in the wrapper")
        lines.append(f"res[{i}] = {_RESULTS[names[i]]};")
        i += 1
    return "".join(f"        {line}\n" for line in lines)


def _extra_values(law, what: What) -> np.ndarray:
    """The law's own initial values of its extra state (empty for the paper's law)."""
    if law.n_extra == 0:
        return np.zeros(0)
    start = np.zeros(law.d + 3)
    start[law.d] = _EXAMPLE_B0[what]
    return np.asarray(law.extend_initial(start), dtype=float)[law.d + 3:]


def _extra_init(law, what: What, suffix: str) -> str:
    """The initializer of ``extra`` in the example's state: the law's own initial values."""
    if law.n_extra == 0:
        return ""
    return ", {" + ", ".join(repr(float(x)) + suffix for x in _extra_values(law, what)) + "}"


def _example_plant(basis) -> tuple[str, str]:
    """The plant the controller example simulates without a model (C expression in x, u) and its description."""
    if _is_paper(basis):
        return "-0.5 * x * x * x / (1.0 + x * x) + 4.0 * u", "the Section 5 example, theta = -0.5, b = 4"
    return "0.5 * x + 2.0 * u", ("a stable linear stand-in, y_t = 0.5 y_{t-1} + 2 u_{t-1} (give a plant, "
                                 "symadapt codegen --model FILE, to simulate your own)")


#: the example's disturbances without a model: v_t = +-0.1 (a PRBS), Delta_t in [0, g_t]
_NOISE = "0.5 * ((lcg(&seed) >> 16) & 1u ? 1.0 : -1.0) * 0.2\n                   + g * 0.5 * (uniform(&seed) + 1.0)"


def _num(x: float) -> str:
    """A double as C text that reads back to the same value."""
    return repr(float(x)).replace("inf", "HUGE_VAL")


def _example(code) -> dict[str, str]:
    """The placeholders of the controller example: the plant it simulates, its disturbances, the start."""
    plant, initial = code.plant, code.initial
    if plant is None:
        expr, text = _example_plant(code.basis)
        theta0 = "1.5" if _is_paper(code.basis) else "0.0"
        start = dict(theta0_list=", ".join([theta0] * code.d), b0="0.5", D0="0.0", eps0="0.0")
        return dict(plant=expr, plant_text=text, plant_code="", noise=_NOISE, theta0_text=theta0, **start)
    from .kernel import kernel_source

    x, u = cs.SX.sym("x", plant.N), cs.SX.sym("u")
    f = cs.Function("example_plant", [x, u], [plant.output_expression(x, u, 0, 0)], ["x", "u"], ["y"])
    kernel_c, (k,) = kernel_source([f], Precision.DOUBLE)
    theta = ", ".join(f"{t:.6g}" for t in plant.theta)
    text = f"the model's own plant '{plant.name}': theta = [{theta}], b = {plant.b:.6g}, basis '{plant.basis.name}'"
    est = [float(v) for v in initial] if initial is not None else [0.0] * code.d + [1.0, 0.0, 0.0]
    d = code.d
    eps, D = (float(b) for b in code.bounds) if code.bounds is not None else (0.0, 0.0)
    lines = ["/* The model's plant y_t = theta^T phi(x_{t-1}) + b u_{t-1} (+ v_t + Delta_t below), in double:",
             " * CasADi's C of symadapt.Plant.output_expression, as the library's kernels are. */",
             "#define casadi_real double", "#define casadi_int int", kernel_c.strip(), "#undef casadi_real",
             "#undef casadi_int", "",
             "static double model_plant(const double *x, double u)", "{",
             f"    const double *arg[{max(k.sz_arg, 2)}];", f"    double *res[{max(k.sz_res, 1)}];",
             f"    int iw[{max(k.sz_iw, 1)}];", f"    double w[{max(k.sz_w, 1)}], y = 0.0;",
             "    arg[0] = x;", "    arg[1] = &u;", "    res[0] = &y;",
             f"    (void){k.c_name}(arg, res, iw, w, 0);", "    return y;", "}", ""]
    noise = (f"{_num(eps)} * ((lcg(&seed) >> 16) & 1u ? 1.0 : -1.0)\n"
             f"                   + g * {_num(D)} * 0.5 * (uniform(&seed) + 1.0)")
    return dict(plant="model_plant(xs, u)", plant_text=_c_text(text) + f", |v_t| = eps = {eps:g}, "
                f"Delta_t in [0, {D:g} g_t]", plant_code="\n".join(lines), noise=noise,
                theta0_text="the model's [initial] estimate",
                theta0_list=", ".join(_num(v) for v in est[:d]), b0=_num(est[d]), D0=_num(est[d + 1]),
                eps0=_num(est[d + 2]))


def _is_paper(basis) -> bool:
    return basis is not None and basis.name == "paper"


def _c_text(text: str) -> str:
    """``text`` safe inside a C string literal that is a printf format."""
    return text.replace("\\", "/").replace('"', "'").replace("%", "%%")


def _growth(code) -> dict[str, str]:
    """The example's placeholders that depend on the basis' growth (C1) / (C2) (:mod:`symadapt.growth`)."""
    from ..growth import Condition, growth

    ctrl = code.what is What.CONTROLLER
    c2 = ctrl and growth(code.basis).condition is Condition.C2
    detail = growth(code.basis).detail if ctrl else ""
    # the Section 5 start for its own basis; elsewhere theta_0 = 0, no nonlinearity assumed yet
    theta0 = "1.5" if _is_paper(code.basis) else "0.0"
    return dict(if_c2=guard(c2), basis_name=_c_text(code.basis.name) if code.basis is not None else "",
                growth_detail=_c_text(detail), fail_exit="0" if c2 else "1", theta0=theta0,
                invalid_text="g < 0, or b = 0: the control (11) would divide by zero" if ctrl else "g < 0")


def context(code, kernel_c: str, kernels: list[Kernel], casadi_version: str) -> dict[str, str]:
    """The placeholder values of every template for one generated build.

    Parameters
    ----------
    code : GeneratedCode
        What is generated (prefix, precision, what, law, basis, N).
    kernel_c : str
        The static kernels (:func:`~symadapt.codegen.kernel.kernel_source`).
    kernels : list of Kernel
        The update kernel, or the controller's step and init kernels, in that order.
    casadi_version : str
        The CasADi version named in the source's header comment.

    Returns
    -------
    dict
        Placeholder name -> text. The fragments (``api``, ``wrapper``, ``tail``, ``stress``,
        ``main``) are added by the caller once rendered.
    """
    p, law, precision = code.prefix, code.law, code.precision
    P = p.upper()
    ctrl = code.what is What.CONTROLLER
    extra = law.n_extra > 0
    paper = isinstance(law, AdaptiveLaw)
    size_real = 4 if precision is Precision.FLOAT else 8
    suffix = "f" if precision is Precision.FLOAT else ""
    n_state = code.d + 3 + law.n_extra + ((code.N or 0) + 1 if ctrl else 0)
    stack = sum(k.sz_w for k in kernels)
    sizes = f"`{P}_D` = d = {code.d}, `{P}_NCHI` = d + 1, `{P}_NEST` = d + 3"
    state = f"`theta[{P}_D]`, `b`, `D`, `eps` (the estimate (19))"
    if extra:
        sizes += f" + {P}_NEXTRA, `{P}_NEXTRA` = {law.n_extra}"
        state += f", `extra[{P}_NEXTRA]` (the law's own state)"
    if ctrl:
        sizes += f", `{P}_N` = N = {code.N}"
        state += f", `x[{P}_N]` (past outputs y_{{t-1}}..y_{{t-N}}), `u` (u_{{t-1}})"
    if precision is Precision.FLOAT:
        libm = " (fabsf only; a single-precision FPU is enough)" if paper else " (single-precision functions only)"
    else:
        libm = ""
    ctx = dict(
        prefix=p, PREFIX=P, precision=precision.value, real_type=precision.c_type,
        kind="controller" if ctrl else "update law",
        description=describe(law, code.basis if ctrl else None) + (
            f"; actuator limits {code.limits.describe()}" if code.limits is not None else ""),
        d=str(code.d), N=str(code.N) if ctrl else "", n_extra=str(law.n_extra),
        if_update=guard(not ctrl), if_controller=guard(ctrl), if_extra=guard(extra), if_no_extra=guard(not extra),
        if_paper_law=guard(paper), if_other_law=guard(not paper),
        casadi_version=casadi_version, kernels=kernel_c,
        zero="0.0f" if precision is Precision.FLOAT else "0.0", f=suffix,
        real_max="FLT_MAX" if precision is Precision.FLOAT else "DBL_MAX",
        specials=_SPECIALS[precision], extra_init=_extra_init(law, code.what, suffix),
        **(_example(code) if ctrl else dict(plant="", plant_text="", plant_code="", noise="", theta0_text="",
                                            theta0_list="", b0="", D0="", eps0="")),
        function_names=", ".join(f.name() for f in code.functions), sizes=sizes, state_fields=state,
        n_state=str(n_state), state_bytes=str(n_state * size_real),
        work_note=f"a work array of {stack * size_real} bytes and " if stack else "",
        overflow_limit=_OVERFLOW[precision], libm_note=libm, semantic_flags=" ".join(SEMANTIC_FLAGS),
        **_growth(code),
    )
    extra_values = [float(x) for x in _extra_values(law, code.what)]
    loop = dict(law=law, basis=code.basis, limits=code.limits) if ctrl else {}
    example = (dict(plant=code.plant, initial=code.initial, bounds=code.bounds)
               if ctrl and code.plant is not None else None)
    ctx.update(analysis_domain="\n".join(f" *   {line}" for line in analysis.domain_lines(code.what, precision,
                                                                                          example=example, **loop)),
               harness=analysis.harness_body(p, code.what, precision, law.n_extra, extra_values, **loop),
               eva_options=" ".join(analysis.EVA_OPTIONS),
               entry_points=f"{p}_step {p}_control_init" if ctrl else f"{p}_step",
               analysis_inputs="y, the past outputs x, u and y*" if ctrl else "chi and y",
               analysis_result=analysis.RESULT[code.what] if paper else analysis.RESULT_OTHER)
    if ctrl:
        step, init = kernels
        ctx.update(init_work=work_declarations(p, init), init_bind=bind(init), init_call=init.call)
    else:
        step = kernels[0]
    ctx.update(work=work_declarations(p, step), bind=bind(step), call=step.call)
    return ctx
