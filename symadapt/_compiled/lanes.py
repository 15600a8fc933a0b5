"""CasADi's generated C of the closed-loop step, run over SIMD lanes (a mechanical rewrite).

CasADi writes an SX Function as straight-line scalar statements (``a3=(a1*a2);``). The
lane kernel is that statement list, unchanged in its operations and their order, placed in
a loop over ``SA_W`` independent runs ("lanes"): inputs are read from, and outputs written
to, lane arrays (``s->estimate[k*SA_W+l]``), and the few constructs that would branch are
replaced by exact branch-free selects so the compiler can vectorize the loop:

=====================  ===========================================  ==========================
generated              rewritten to                                 same value because
=====================  ===========================================  ==========================
``(a<=b)`` (``<``,     ``((a<=b) ? 1. : 0.)``                       the comparison's 0 or 1,
``==``, ``!=``)                                                     as a double select
``(!a)``               ``((a==0) ? 1. : 0.)``                       C's definition of ``!``
``(a||b)``             ``(((a!=0)|(b!=0)) ? 1. : 0.)``              no side effects to skip
``(a&&b)``             ``(((a!=0)&(b!=0)) ? 1. : 0.)``              idem
``(!a)``, ``(a&&b)``,  ``(1.-a)``, ``(a*b)``, ``((a+b)-(a*b))``     exact on 0 and 1
``(a||b)`` of truth                                                 (no bool selects: a chain
values                                                              of them defeats gcc's
                                                                    if-conversion)
``casadi_sq(a)``       ``(a*a)``                                    CasADi's ``sq`` is ``x*x``
``casadi_fabs(a)``     ``fabs(a)``                                  the function it calls
``casadi_sign(a)``     its body, ``(a<0 ? -1 : (a>0 ? 1 : a))``     inlined
``casadi_fmax(a,b)``   ``(((a>=b)|(b!=b)) ? a : b)``                CasADi's evaluator: ties
                                                                    and NaN as ``std::fmax``
``casadi_fmin(a,b)``   ``(((a<=b)|(b!=b)) ? a : b)``                idem
``if_else(c,x,y)``:    ``(((c) ? x : y)+0.)``, c the comparison     x + 0 or 0 + y: the
``p=(c?x:0);``         that c holds when it is one; ``+0.`` left    chosen value, -0 made
``n=(!c);``            out when neither x nor y can be -0            +0, a NaN kept
``q=(n?y:0);``
``(p+q)``
``(c?x:0)`` otherwise  ``((c) ? x : 0)``                            C's definition of ``?:``
=====================  ===========================================  ==========================

The statements are first put in single-assignment form (CasADi reuses its work variables;
every assignment here gets a fresh variable, declared where it is assigned), so that the
select of an ``if_else`` can name its condition and both values although CasADi has
overwritten them by the time it adds the two halves. The halves are still computed (and
left to the compiler, which drops them when nothing else reads them).

A truth value is a variable last assigned a comparison or a logical operation (0 or 1).
Any other statement is kept as written (a call of ``sqrt``, ``exp``, ... is evaluated per
lane by the same libm function; such a loop may simply not vectorize). A statement of a
form this module does not know (work vectors, calls of other Functions) makes
:func:`lane_kernel` return None, and the driver then calls CasADi's scalar function once
per lane. Nothing here writes a formula of the law: tests/test_lanes.py checks the kernel
against CasADi's own evaluation bit for bit.

One iteration of the lane loop advances k lanes (:data:`INTERLEAVE`, :func:`interleaved`):
each statement is written k times in a row for lanes l, l + SA_W/k, ..., so the dependency
chains of k runs overlap in the processor instead of one run's chain bounding the step.

The module also holds the summation orders the streamed metrics reproduce: numpy's
pairwise summation (:func:`pairwise_expression`, :func:`pairwise_schedule`).
"""

from __future__ import annotations

import re

#: the lane-array expression of each input / output of ``closed_loop_step`` (by name; the
#: driver's structs ``sa_state`` s/n, ``sa_signals`` sig and ``sa_diag`` o)
INPUT_ARRAYS = {"estimate": "s->estimate", "x": "s->x", "u": "s->u", "ystar_next": "sig->ystar_next", "v": "sig->v",
                "Delta": "sig->Delta", "g": "sig->g"}
OUTPUT_ARRAYS = {"estimate_next": "n->estimate", "x_next": "n->x", "u_next": "n->u", "y": "o->y",
                 "gamma": "o->gamma", "ebar": "o->ebar", "f0": "o->f0", "D0": "o->D0", "active": "o->active",
                 "singular": "o->singular"}

_VAR = r"a\d+"
_DECL = re.compile(r"^casadi_real (?:a\d+)(?:, a\d+)*;$")
_INPUT = re.compile(rf"^({_VAR})=arg\[(\d+)\]\? arg\[\2\]\[(\d+)\] : 0;$")
_OUTPUT = re.compile(rf"^if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]=({_VAR});$")
_ASSIGN = re.compile(rf"^({_VAR})=(.*);$")
_CONST = r"-?(?:\d+\.\d*(?:e[-+]?\d+)?|\d+\.?)"
# the right-hand sides CasADi writes for an SX Function, each rewritten as in the table
_RHS = [
    (re.compile(rf"^{_CONST}$"), lambda m: m.group(0)),
    (re.compile(rf"^\(({_VAR})([-+*/])({_VAR})\)$"), lambda m: f"({m[1]}{m[2]}{m[3]})"),
    (re.compile(rf"^\(({_VAR})(<=|<|==|!=)({_VAR})\)$"), lambda m: f"(({m[1]}{m[2]}{m[3]}) ? 1. : 0.)"),
    (re.compile(rf"^\(-({_VAR})\)$"), lambda m: f"(-{m[1]})"),
    (re.compile(rf"^\(!({_VAR})\)$"), lambda m: f"(({m[1]}==0) ? 1. : 0.)"),
    (re.compile(rf"^\(({_VAR})\|\|({_VAR})\)$"), lambda m: f"((({m[1]}!=0)|({m[2]}!=0)) ? 1. : 0.)"),
    (re.compile(rf"^\(({_VAR})&&({_VAR})\)$"), lambda m: f"((({m[1]}!=0)&({m[2]}!=0)) ? 1. : 0.)"),
    (re.compile(rf"^\(({_VAR})\?({_VAR}):0\)$"), lambda m: f"({m[1]}!=0 ? {m[2]} : 0)"),
    (re.compile(rf"^casadi_sq\(({_VAR})\)$"), lambda m: f"({m[1]}*{m[1]})"),
    (re.compile(rf"^casadi_fabs\(({_VAR})\)$"), lambda m: f"fabs({m[1]})"),
    (re.compile(rf"^casadi_sign\(({_VAR})\)$"), lambda m: f"({m[1]}<0 ? -1. : ({m[1]}>0 ? 1. : {m[1]}))"),
    (re.compile(rf"^casadi_fmax\(({_VAR}),({_VAR})\)$"),
     lambda m: f"((({m[1]}>={m[2]})|({m[2]}!={m[2]})) ? {m[1]} : {m[2]})"),
    (re.compile(rf"^casadi_fmin\(({_VAR}),({_VAR})\)$"),
     lambda m: f"((({m[1]}<={m[2]})|({m[2]}!={m[2]})) ? {m[1]} : {m[2]})"),
    # calls of libm (sqrt, exp, sin, pow, ...) on variables and constants: evaluated per lane as written
    (re.compile(rf"^([a-z][a-z0-9]*)\(((?:{_VAR}|{_CONST})(?:,(?:{_VAR}|{_CONST}))*)\)$"),
     lambda m: m.group(0) if not m[1].startswith("casadi_") else None),
]


# right-hand sides whose value is 0 or 1 (C's comparisons and logical operators)
_TRUTH = re.compile(rf"^\(({_VAR})(<=|<|==|!=|\|\||&&)({_VAR})\)$|^\(!({_VAR})\)$")
_NOT = re.compile(rf"^\(!({_VAR})\)$")
_ANDOR = re.compile(rf"^\(({_VAR})(\|\||&&)({_VAR})\)$")


def function_body(source: str, name: str) -> list[str] | None:
    """The statements of the generated C function of the CasADi Function ``name``.

    Parameters
    ----------
    source : str
        The output of ``casadi.CodeGenerator`` holding ``name``.
    name : str
        The Function's name (CasADi writes ``/* name:(...)->(...) */`` before its body).

    Returns
    -------
    list of str or None
        The stripped statements between the opening brace and ``return 0;`` (None when the
        body is not found).
    """
    m = re.search(rf"/\* {re.escape(name)}:\(.*?\*/\nstatic int casadi_f\d+\([^)]*\) \{{\n(.*?)\n  return 0;\n\}}",
                  source, re.S)
    if m is None:
        return None
    return [line.strip() for line in m.group(1).splitlines() if line.strip()]


def _rewrite(rhs: str, forms: dict | None = None) -> str | None:
    m = _SEL.match(rhs)
    if m and forms is not None:
        return f"({_condition(m[1], forms)} ? {m[2]} : 0)"
    for pattern, make in _RHS:
        m = pattern.match(rhs)
        if m:
            return make(m)
    return None


def lane_statements(body: list[str], inputs: list[tuple[str, int]], outputs: list[tuple[str, int]],
                    width: str = "SA_W") -> list[str] | None:
    """Rewrite a generated body to act on lane ``l`` (see the module docstring).

    The statements come out in single-assignment form (every assignment of CasADi's reused
    work variables gets a fresh variable, declared where it is assigned), so that a select
    can name the condition and both values it chooses between.

    Parameters
    ----------
    body : list of str
        :func:`function_body` of the step.
    inputs, outputs : list of (str, int)
        The Function's inputs / outputs in order, as (name, number of entries); names must
        be keys of :data:`INPUT_ARRAYS` / :data:`OUTPUT_ARRAYS`.
    width : str
        The C expression of the lane count.

    Returns
    -------
    list of str or None
        The rewritten statements, or None when some statement has an unknown form.
    """
    out = []
    current: dict[str, str] = {}  # CasADi's variable -> the fresh variable holding its value now
    forms: dict[str, tuple] = {}  # fresh variable -> ("cmp", a, op, b) | ("not", c) | ("sel", c, x)
    truth: set[str] = set()  # variables holding the 0 or 1 of a comparison or a logical operation
    unsigned: set[str] = set()  # variables that are never -0 (see _never_negative_zero)

    def fresh(var):
        current[var] = f"a{len(forms)}"
        forms[current[var]] = ()
        return current[var]

    for line in body:
        if _DECL.match(line):
            continue
        m = _INPUT.match(line)
        if m:
            name, size = inputs[int(m[2])]
            j = int(m[3])
            if j >= size:
                return None
            out.append(f"casadi_real {fresh(m[1])}={INPUT_ARRAYS[name]}[{j}*{width}+l];")
            continue
        m = _OUTPUT.match(line)
        if m:
            name, size = outputs[int(m[1])]
            j = int(m[2])
            if j >= size or m[3] not in current:
                return None
            out.append(f"{OUTPUT_ARRAYS[name]}[{j}*{width}+l]={current[m[3]]};")
            continue
        m = _ASSIGN.match(line)
        if m is None or any(v not in current for v in re.findall(rf"\b{_VAR}\b", m[2])):
            return None
        src = re.sub(rf"\b{_VAR}\b", lambda v: current[v[0]], m[2])
        rhs = _blend(src, forms, unsigned) or _rewrite_logic(src, truth) or _rewrite(src, forms)
        if rhs is None:
            return None
        var = fresh(m[1])
        forms[var] = _form(src)
        if _TRUTH.match(src):
            truth.add(var)
        if _never_negative_zero(src, rhs, unsigned, truth):
            unsigned.add(var)
        out.append(f"casadi_real {var}={rhs};")
    return out


_SEL = re.compile(rf"^\(({_VAR})\?({_VAR}):0\)$")
_CMP = re.compile(rf"^\(({_VAR})(<=|<|==|!=)({_VAR})\)$")
_SUM = re.compile(rf"^\(({_VAR})\+({_VAR})\)$")


def _form(src: str) -> tuple:
    """What a right-hand side is, for the select rewrites: a comparison, a not, a select with 0."""
    for kind, pattern in (("cmp", _CMP), ("not", _NOT), ("sel", _SEL)):
        m = pattern.match(src)
        if m:
            return (kind, *m.groups())
    return ()


def _condition(c: str, forms: dict) -> str:
    """The C condition "c is not 0": the comparison c holds, when c is one."""
    f = forms.get(c, ())
    return f"({f[1]}{f[2]}{f[3]})" if f and f[0] == "cmp" else f"({c}!=0)"


def _blend(src: str, forms: dict, unsigned: set) -> str | None:
    """CasADi's ``if_else(c, x, y)``, written ``(c?x:0)+(!c?y:0)``, as one select.

    The sum is x + 0 where c holds and 0 + y where it does not, which is the chosen value
    except that -0 becomes +0 (and a NaN stays a NaN): the select adds ``+0.`` unless
    both x and y are never -0."""
    m = _SUM.match(src)
    if m is None:
        return None
    p, q = forms.get(m[1], ()), forms.get(m[2], ())
    if not (p and q and p[0] == "sel" and q[0] == "sel"):
        return None
    for (c, x), (n, y) in (((p[1], p[2]), (q[1], q[2])), ((q[1], q[2]), (p[1], p[2]))):
        if forms.get(n, ()) == ("not", c):
            sel = f"({_condition(c, forms)} ? {x} : {y})"
            return sel if x in unsigned and y in unsigned else f"({sel}+0.)"
    return None


def _never_negative_zero(src: str, rhs: str, unsigned: set, truth: set) -> bool:
    """Whether a right-hand side is never -0 (round to nearest): a constant other than -0,
    a truth value, fabs, a square, a select of such a value or 0, a select written with
    ``+0.``, a sum with one such operand, a difference whose first operand is one."""
    if re.match(rf"^{_CONST}$", src):
        return not src.startswith("-") or float(src) != 0
    if src in truth or _TRUTH.match(src) or rhs.endswith("+0.)"):
        return True
    if re.match(rf"^casadi_(fabs|sq)\(({_VAR})\)$", src):
        return True
    m = re.match(rf"^\(({_VAR})([-+])({_VAR})\)$", src)
    if m:
        return m[1] in unsigned or (m[2] == "+" and m[3] in unsigned)
    m = _SEL.match(src)
    return m is not None and m[2] in unsigned


def _rewrite_logic(rhs: str, truth: set[str]) -> str | None:
    """``!``, ``||`` and ``&&`` of variables known to hold 0 or 1, as exact arithmetic."""
    m = _NOT.match(rhs)
    if m and m[1] in truth:
        return f"(1.-{m[1]})"
    m = _ANDOR.match(rhs)
    if m and m[1] in truth and m[3] in truth:
        a, b = m[1], m[3]
        return f"({a}*{b})" if m[2] == "&&" else f"(({a}+{b})-({a}*{b}))"
    return None


def lane_kernel(source: str, name: str, inputs: list[tuple[str, int]], outputs: list[tuple[str, int]]) -> str | None:
    """The C function ``sa_step_lanes`` running the step ``name`` over the ``SA_W`` lanes.

    Parameters
    ----------
    source : str
        The CasADi-generated C holding ``name``.
    name : str
        The step Function's name (``closed_loop_step``).
    inputs, outputs : list of (str, int)
        As for :func:`lane_statements`.

    Returns
    -------
    str or None
        The C function, or None when the body has a statement of an unknown form (the
        driver then calls the scalar function per lane).
    """
    body = function_body(source, name)
    stmts = None if body is None else lane_statements(body, inputs, outputs)
    if stmts is None:
        return None
    parts = []
    for k in INTERLEAVE:
        if k > 1:
            parts.append(f"{'#elif' if parts else '#if'} SA_W % {k} == 0 && SA_W / {k} >= SA_VEC")
        elif parts:
            parts.append("#else")
        parts.append(f"  for (l = 0; l < SA_W / {k}; ++l) {{")
        parts.extend("    " + t for t in interleaved(stmts, k))
        parts.append("  }")
        if k == 1:
            break
    if parts[0].startswith("#if"):
        parts.append("#endif")
    body = "\n".join(parts)
    return (_VEC + "/* closed_loop_step over SA_W lanes: CasADi's statements, for k lanes per iteration\n"
            " * (l, l + SA_W/k, ...: independent runs whose statements interleave, so their dependency\n"
            " * chains overlap) */\n"
            "SA_HIDDEN void sa_step_lanes(const sa_state* SA_RESTRICT s, const sa_signals* SA_RESTRICT sig,\n"
            "                             sa_state* SA_RESTRICT n, sa_diag* SA_RESTRICT o) {\n"
            "  sa_int l;\n"
            f"{body}\n"
            "}\n")


#: how many lanes one iteration of the lane loop advances: the first k that leaves at least a
#: vector of lanes (SA_VEC doubles) to each copy; 1 otherwise
INTERLEAVE = (4, 2, 1)
# doubles per vector register of the target (from the compiler's own macros)
_VEC = """#ifndef SA_VEC
#if defined(__AVX512F__)
#define SA_VEC 8
#elif defined(__AVX__)
#define SA_VEC 4
#elif defined(__SSE2__) || defined(__ARM_NEON)
#define SA_VEC 2
#else
#define SA_VEC 1
#endif
#endif
"""


def interleaved(stmts: list[str], k: int) -> list[str]:
    """The statements of :func:`lane_statements` for lanes ``l + j*SA_W/k``, j < k, in one
    iteration: each statement written k times in a row, its variables renamed per copy.

    Parameters
    ----------
    stmts : list of str
        Statements acting on lane ``l``.
    k : int
        Copies (lanes per iteration).

    Returns
    -------
    list of str
        The statements (the same operations, lane by lane, as k iterations of the plain loop).
    """
    if k == 1:
        return list(stmts)
    out = []
    for t in stmts:
        for j in range(k):
            c = re.sub(r"\b(a\d+)\b", rf"\1_{j}", t)
            out.append(c.replace("+l]", f"+l+{j}*(SA_W/{k})]") if j else c)
    return out


def scalar_lane_kernel(name: str, inputs: list[tuple[str, int]], outputs: list[tuple[str, int]]) -> str:
    """``sa_step_lanes`` calling CasADi's scalar function ``name`` once per lane (the fallback).

    Parameters
    ----------
    name : str
        The step Function's name.
    inputs, outputs : list of (str, int)
        As for :func:`lane_statements`.

    Returns
    -------
    str
        The C function (it copies each lane's entries to and from small contiguous buffers).
    """
    decl, load, store, args, ress = [], [], [], [], []
    for i, (nm, size) in enumerate(inputs):
        decl.append(f"    casadi_real in{i}[{size}];")
        load.append(f"    for (j = 0; j < {size}; ++j) in{i}[j] = {INPUT_ARRAYS[nm]}[j*SA_W+l];")
        args.append(f"arg[{i}] = in{i};")
    for i, (nm, size) in enumerate(outputs):
        decl.append(f"    casadi_real out{i}[{size}];")
        store.append(f"    for (j = 0; j < {size}; ++j) {OUTPUT_ARRAYS[nm]}[j*SA_W+l] = out{i}[j];")
        ress.append(f"res[{i}] = out{i};")
    return ("/* closed_loop_step per lane through CasADi's scalar function (a body this driver does not rewrite) */\n"
            "SA_HIDDEN void sa_step_lanes(const sa_state* SA_RESTRICT s, const sa_signals* SA_RESTRICT sig,\n"
            "                             sa_state* SA_RESTRICT n, sa_diag* SA_RESTRICT o) {\n"
            "  sa_int l, j;\n"
            f"  const casadi_real* arg[{max(len(inputs), 1) + 8}];\n"
            f"  casadi_real* res[{max(len(outputs), 1) + 8}];\n"
            "  casadi_int iw[SA_STEP_IW + 1];\n"
            "  casadi_real w[SA_STEP_W + 1];\n"
            "  for (l = 0; l < SA_W; ++l) {\n"
            + "\n".join(decl) + "\n"
            + "\n".join(load) + "\n"
            + "    " + " ".join(args) + "\n"
            + "    " + " ".join(ress) + "\n"
            f"    {name}(arg, res, iw, w, 0);\n"
            + "\n".join(store) + "\n"
            "  }\n"
            "}\n")


def init_wrapper(name: str, inputs: list[str], outputs: list[str]) -> str:
    """``sa_init_lane``: CasADi's scalar ``closed_loop_init`` for one run, inputs and outputs by name.

    Parameters
    ----------
    name : str
        The init Function's name.
    inputs, outputs : list of str
        Its input and output names (a permutation of estimate, x, ystar_next, g and of u,
        singular, gamma, f0, D0, active).

    Returns
    -------
    str
        The C function (the work sizes ``SA_INIT_*`` are defined by the generator).
    """
    args = {"estimate": "estimate", "x": "x", "ystar_next": "ystar_next", "g": "g"}
    slot = {k: i for i, k in enumerate(("u", "singular", "gamma", "f0", "D0", "active"))}
    arg = " ".join(f"arg[{i}] = {args[k]};" for i, k in enumerate(inputs))
    res = " ".join(f"res[{i}] = out + {slot[k]};" for i, k in enumerate(outputs))
    return ("/* t = 0 of one run through CasADi's closed_loop_init: out = u, singular, gamma, f0, D0, active */\n"
            "SA_HIDDEN void sa_init_lane(const casadi_real* estimate, const casadi_real* x,\n"
            "                            const casadi_real* ystar_next,\n"
            "                            const casadi_real* g, casadi_real* out) {\n"
            "  const casadi_real* arg[SA_INIT_ARG + 1];\n"
            "  casadi_real* res[SA_INIT_RES + 1];\n"
            "  casadi_int iw[SA_INIT_IW + 1];\n"
            "  casadi_real w[SA_INIT_W + 1];\n"
            f"  {arg}\n"
            f"  {res}\n"
            f"  {name}(arg, res, iw, w, 0);\n"
            "}\n")


# -- numpy's summation order -------------------------------------------------------------------
#: numpy sums blocks of up to this many numbers with 8 accumulators, longer runs by halving
PAIRWISE_BLOCK = 128


def pairwise_expression(terms: list[str]) -> str:
    """A C expression summing ``terms`` in the order of numpy's pairwise summation.

    ``np.sum(a, axis=-1)`` (and ``np.add.reduce``) over a contiguous axis of n numbers
    adds them one after the other for n < 8, with 8 interleaved partial sums combined as
    ``((r0+r1)+(r2+r3))+((r4+r5)+(r6+r7))`` (then the remainder) for 8 <= n <= 128, and
    as the sum of the two halves (split at a multiple of 8) beyond. The first addition of
    numpy's ``0 + a_0`` is left out: the terms summed here are squares (never -0).

    Parameters
    ----------
    terms : list of str
        C expressions, at least one.

    Returns
    -------
    str
        The parenthesized sum.
    """
    n = len(terms)
    if n < 8:
        out = terms[0]
        for t in terms[1:]:
            out = f"({out}+{t})"
        return out
    if n <= PAIRWISE_BLOCK:
        r = list(terms[:8])
        i = 8
        while i < n - n % 8:
            for j in range(8):
                r[j] = f"({r[j]}+{terms[i + j]})"
            i += 8
        out = f"((({r[0]}+{r[1]})+({r[2]}+{r[3]}))+(({r[4]}+{r[5]})+({r[6]}+{r[7]})))"
        for t in terms[i:]:
            out = f"({out}+{t})"
        return out
    n2 = n // 2
    n2 -= n2 % 8
    return f"({pairwise_expression(terms[:n2])}+{pairwise_expression(terms[n2:])})"


def pairwise_schedule(n: int) -> tuple[list[int], list[int]]:
    """The leaves of numpy's pairwise summation of n numbers, for summing a stream.

    Parameters
    ----------
    n : int
        How many numbers (>= 1).

    Returns
    -------
    (list of int, list of int)
        The leaf lengths (each <= 128, in order) and, per leaf, how many times the two
        top partial sums are added (left + right) after the leaf's sum is pushed: the
        reverse Polish form of numpy's recursion, which the C driver runs while the
        numbers arrive.
    """
    leaves: list[int] = []
    combine: list[int] = []

    def split(m):
        if m <= PAIRWISE_BLOCK:
            leaves.append(m)
            combine.append(0)
            return
        m2 = m // 2
        m2 -= m2 % 8
        split(m2)
        split(m - m2)
        combine[-1] += 1

    split(int(n))
    return leaves, combine
