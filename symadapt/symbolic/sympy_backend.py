"""CasADi SX graph -> sympy expressions (exact algebra).

Branches become ``Piecewise``; comparisons and logic become sympy relationals/booleans,
converted to 0/1 ``Piecewise`` where CasADi uses them as numbers. Doubles become exact
rationals (``sympy.Rational`` of the binary value). Elementary transcendental functions
that sympy knows are translated; anything else raises UnsupportedOperationError.
"""

from __future__ import annotations

from fractions import Fraction

import casadi as cs

from ._graph import TranslationError, UnsupportedOperationError, walk


def to_sympy(f: cs.Function, inputs=None) -> dict[str, list]:
    """Translate ``f``; ``inputs`` maps input names to lists of sympy expressions (default:
    fresh real symbols named ``<input>_<k>``). Returns output name -> list over nonzeros.

    Parameters
    ----------
    f : casadi.Function
        An SX Function.
    inputs : mapping or sequence, optional
        Input name -> list of sympy expressions (one per structural nonzero), or such
        lists by position; default real symbols ``<input>_<k>``.

    Returns
    -------
    dict of str to list
        Output name -> sympy expressions over its nonzeros (booleans as 0/1
        ``Piecewise``).

    Raises
    ------
    ParameterTypeError, ShapeError
        ``f`` is not an SX Function, or ``inputs`` does not match its inputs.
    UnsupportedOperationError
        An operation outside the translated set, or a non-finite constant.

    Examples
    --------
    >>> import casadi as cs
    >>> from symadapt.symbolic import to_sympy
    >>> x = cs.SX.sym("x")
    >>> to_sympy(cs.Function("f", [x], [x * x + cs.fabs(x)], ["x"], ["out"]))
    {'out': [x_0**2 + Abs(x_0)]}
    """
    import sympy as sp

    if inputs is None:
        inputs = {
            name: [sp.Symbol(f"{name}_{k}", real=True) for k in range(f.nnz_in(i))]
            for i, name in enumerate(f.name_in())
        }

    from sympy.core.basic import Basic
    from sympy.core.relational import Relational
    from sympy.functions.elementary.piecewise import ExprCondPair
    from sympy.logic.boolalg import BooleanAtom, BooleanFunction

    def pw(a, c):
        # Piecewise((a, c), (0, True)) built without piecewise_fold, whose cost grows
        # exponentially with nested branches; substitution later evaluates it normally.
        return Basic.__new__(
            sp.Piecewise,
            Basic.__new__(ExprCondPair, a, c),
            Basic.__new__(ExprCondPair, sp.Integer(0), sp.true),
        )

    def is_bool(a):
        # (sympy Symbols are Booleans too, so test for the boolean node types explicitly)
        return isinstance(a, (BooleanFunction, BooleanAtom, Relational))

    def R(a):
        return pw(sp.Integer(1), a) if is_bool(a) else a

    def Bo(a):
        return a if is_bool(a) else sp.Ne(a, 0, evaluate=False)

    def const(x: float):
        if x != x or x in (float("inf"), float("-inf")):
            raise UnsupportedOperationError("OP_CONST", "sympy", f"non-finite constant {x!r}")
        fr = Fraction(x)
        return sp.Rational(fr.numerator, fr.denominator)

    def ipow(a, n):
        n = R(n)
        if not (getattr(n, "is_Integer", False)):
            return R(a) ** n
        return R(a) ** int(n)

    table = {
        cs.OP_ADD: lambda a, b: R(a) + R(b),
        cs.OP_SUB: lambda a, b: R(a) - R(b),
        cs.OP_MUL: lambda a, b: R(a) * R(b),
        cs.OP_DIV: lambda a, b: R(a) / R(b),
        cs.OP_NEG: lambda a: -R(a),
        cs.OP_TWICE: lambda a: 2 * R(a),
        cs.OP_SQ: lambda a: R(a) ** 2,
        cs.OP_INV: lambda a: 1 / R(a),
        cs.OP_SQRT: lambda a: sp.sqrt(R(a)),
        cs.OP_POW: ipow,
        cs.OP_CONSTPOW: ipow,
        cs.OP_FABS: lambda a: sp.Abs(R(a)),
        cs.OP_SIGN: lambda a: sp.sign(R(a)),
        cs.OP_FMIN: lambda a, b: sp.Min(R(a), R(b)),
        cs.OP_FMAX: lambda a, b: sp.Max(R(a), R(b)),
        cs.OP_COPYSIGN: lambda a, b: sp.Piecewise(
            (sp.Abs(R(a)), R(b) >= 0), (-sp.Abs(R(a)), True), evaluate=False
        ),
        cs.OP_IF_ELSE_ZERO: lambda c, a: pw(R(a), Bo(c)),
        # relations unevaluated: deciding them asks sympy's assumptions about nested
        # Piecewise terms, which can fail or take exponential time (substitution decides them)
        cs.OP_LT: lambda a, b: sp.Lt(R(a), R(b), evaluate=False),
        cs.OP_LE: lambda a, b: sp.Le(R(a), R(b), evaluate=False),
        cs.OP_EQ: lambda a, b: sp.Eq(R(a), R(b), evaluate=False),
        cs.OP_NE: lambda a, b: sp.Ne(R(a), R(b), evaluate=False),
        # built raw, as pw: And/Or sort their arguments by node count even unevaluated,
        # exponential in the depth of shared subexpressions
        cs.OP_AND: lambda a, b: Basic.__new__(sp.And, Bo(a), Bo(b)),
        cs.OP_OR: lambda a, b: Basic.__new__(sp.Or, Bo(a), Bo(b)),
        cs.OP_NOT: lambda a: sp.Not(Bo(a), evaluate=False),
        cs.OP_ASSIGN: lambda a: a,
        cs.OP_EXP: lambda a: sp.exp(R(a)),
        cs.OP_LOG: lambda a: sp.log(R(a)),
        cs.OP_SIN: lambda a: sp.sin(R(a)),
        cs.OP_COS: lambda a: sp.cos(R(a)),
        cs.OP_TAN: lambda a: sp.tan(R(a)),
        cs.OP_TANH: lambda a: sp.tanh(R(a)),
        cs.OP_ATAN: lambda a: sp.atan(R(a)),
        cs.OP_ASIN: lambda a: sp.asin(R(a)),
        cs.OP_ACOS: lambda a: sp.acos(R(a)),
        cs.OP_SINH: lambda a: sp.sinh(R(a)),
        cs.OP_COSH: lambda a: sp.cosh(R(a)),
    }
    outs = walk(f, inputs, const=const, table=table, backend="sympy")
    return {k: [R(x) for x in v] for k, v in outs.items()}


def evaluate(expr, assignment: dict):
    """Exact value of a translated expression under ``{Symbol: number}``.

    Evaluates bottom-up with exact rationals and takes only the selected branch of each
    ``Piecewise`` (``subs`` would evaluate every branch, including guarded divisions).

    Parameters
    ----------
    expr : sympy.Basic
        An expression of :func:`to_sympy`.
    assignment : dict
        Symbol -> number (a sympy number is used as it is, anything else as the exact
        rational of its double); every symbol of ``expr`` must be assigned.

    Returns
    -------
    sympy.Basic
        The value (a sympy number, or a boolean for a condition).

    Raises
    ------
    KeyError
        A symbol of ``expr`` is not assigned.
    TranslationError
        No branch of a ``Piecewise`` is selected.

    Examples
    --------
    >>> import casadi as cs
    >>> import sympy as sp
    >>> from symadapt.symbolic import to_sympy
    >>> from symadapt.symbolic.sympy_backend import evaluate
    >>> x = cs.SX.sym("x")
    >>> out = to_sympy(cs.Function("f", [x], [cs.if_else(x > 0, 1 / x, 0)], ["x"], ["out"]))["out"][0]
    >>> evaluate(out, {sp.Symbol("x_0", real=True): 4}), evaluate(out, {sp.Symbol("x_0", real=True): 0})
    (1/4, 0)
    """
    import sympy as sp

    vals = {
        k: (
            v
            if isinstance(v, sp.Basic)
            else sp.Rational(Fraction(float(v)).numerator, Fraction(float(v)).denominator)
        )
        for k, v in assignment.items()
    }
    memo: dict = {}

    def ev(e):
        if e in memo:
            return memo[e]
        if e.is_Symbol:
            out = vals[e]
        elif e.is_Number or e in (sp.true, sp.false):
            out = e
        elif isinstance(e, sp.Piecewise):
            out = None
            for pair in e.args:
                if bool(ev(pair.cond)):
                    out = ev(pair.expr)
                    break
            if out is None:
                raise TranslationError("no Piecewise branch selected")
        else:
            out = e.func(*[ev(a) for a in e.args])
        memo[e] = out
        return out

    return ev(expr)
