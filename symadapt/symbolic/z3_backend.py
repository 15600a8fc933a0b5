"""CasADi SX graph -> z3 terms (nonlinear real arithmetic).

Values are z3 reals; comparisons and logic produce z3 booleans, converted to 0/1 reals
where CasADi uses them as numbers (as CasADi does). Branches become ``If`` terms.

Semantics that differ from IEEE evaluation, made explicit rather than hidden:

- ``a / b`` is z3's real division, which is unconstrained when ``b = 0``; every divisor is
  recorded in :attr:`Z3Translation.divisors` so a proof can discharge ``b != 0`` (the
  CasADi Function would return inf/NaN there).
- ``sqrt(a)`` is a fresh real ``r >= 0`` with ``a >= 0 -> r*r = a`` (side condition in
  :attr:`Z3Translation.side_conditions`); :attr:`Z3Translation.sqrt_args` lists ``a``.
- ``pow``/``constpow`` only with a constant integer exponent (expanded into products).
- Transcendental functions (exp, log, sin, ...) are refused, or, with
  ``transcendental="abstract"``, each becomes an uninterpreted function of its argument
  (one z3 declaration per function, so equal arguments give equal values) constrained
  only by true facts about its range (:data:`ABSTRACT_RANGES`, e.g. -1 <= sin(a) <= 1,
  exp(a) > 0), with ``log(a)`` recorded in :attr:`Z3Translation.log_args` (defined for
  a > 0). A claim proved for every such interpretation holds for the true functions; a
  model of a refuting query may rely on a value the true function does not take, so it is
  re-checked numerically before it counts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from itertools import count
from typing import Any

import casadi as cs

from ._graph import TranslationError, UnsupportedOperationError, walk

_fresh = count()


@dataclass
class Z3Translation:
    """Outputs (name -> list of z3 terms over the nonzeros) plus proof obligations.

    ``translation[name]`` is ``outputs[name]``. Output terms are reals (booleans are
    converted to 0/1 with ``If``).

    Parameters
    ----------
    outputs : dict of str to list
        Output name -> z3 terms over its structural nonzeros.
    divisors : list
        Every divisor of the graph (a proof discharges ``divisor != 0`` where needed).
    side_conditions : list
        The constraints defining the fresh reals that stand for square roots.
    sqrt_args : list
        The arguments of the square roots.
    log_args : list
        The arguments of the logarithms (``transcendental="abstract"`` only).
    abstracted : list of str
        The functions translated as uninterpreted functions, in order of first use.
    """

    outputs: dict[str, list]
    divisors: list = field(default_factory=list)
    side_conditions: list = field(default_factory=list)
    sqrt_args: list = field(default_factory=list)
    log_args: list = field(default_factory=list)
    abstracted: list = field(default_factory=list)

    def __getitem__(self, name):
        """The list of z3 terms of the output ``name`` (KeyError when there is none)."""
        return self.outputs[name]

    def evaluate(self, term, assignment: dict) -> float:
        """Value of ``term`` at ``assignment`` (z3 input const -> number). Exact rationals
        when the translation has no sqrt; otherwise the side conditions are solved and the
        algebraic value approximated to 30 digits.

        Parameters
        ----------
        term : z3 expression
            A term of this translation (an output, a divisor, ...).
        assignment : dict
            z3 constant -> number (each converted to the exact rational of its double).

        Returns
        -------
        float
            The value (1.0 / 0.0 for a boolean term).

        Raises
        ------
        TranslationError
            The sqrt side conditions are unsatisfiable at the point (a negative argument),
            or, without sqrt, the term does not reduce to a rational (an unassigned
            constant).

        Examples
        --------
        >>> import casadi as cs
        >>> import z3
        >>> from symadapt.symbolic import to_z3
        >>> x, y = cs.SX.sym("x"), cs.SX.sym("y")
        >>> tr = to_z3(cs.Function("f", [x, y], [x / y], ["x", "y"], ["q"]), {"x": [z3.Real("X")], "y": [z3.Real("Y")]})
        >>> tr.evaluate(tr.scalar("q"), {z3.Real("X"): 1.0, z3.Real("Y"): 4.0}), tr.divisors
        (0.25, [Y])
        """
        if not self.sqrt_args:
            return float(evaluate(term, assignment))
        z3 = _z3()
        s = z3.Solver()
        s.add(*self.side_conditions)
        s.add(*[k == real_value(float(v)) for k, v in assignment.items()])
        if s.check() != z3.sat:
            raise TranslationError("sqrt side conditions are unsatisfiable at this point (negative argument)")
        val = s.model().eval(term, model_completion=True)
        if z3.is_algebraic_value(val):
            val = val.approx(30)
        if z3.is_true(val) or z3.is_false(val):
            return float(z3.is_true(val))
        return float(Fraction(val.numerator_as_long(), val.denominator_as_long()))

    def scalar(self, name):
        """The single term of a scalar output.

        Parameters
        ----------
        name : str
            The output's name.

        Returns
        -------
        z3 expression
            Its only term.

        Raises
        ------
        TranslationError
            The output has more than one nonzero.
        """
        vals = self.outputs[name]
        if len(vals) != 1:
            raise TranslationError(f"output {name} has {len(vals)} entries, not 1")
        return vals[0]


def _z3():
    import z3

    return z3


def real_value(x: float):
    """The exact rational of a double, as a z3 RealVal.

    Parameters
    ----------
    x : float
        The double (finite).

    Returns
    -------
    z3.RatNumRef
        ``numerator/denominator`` of ``fractions.Fraction(x)``.

    Examples
    --------
    >>> from symadapt.symbolic.z3_backend import real_value
    >>> real_value(0.1)
    3602879701896397/36028797018963968
    """
    z3 = _z3()
    fr = Fraction(x)
    return z3.RealVal(f"{fr.numerator}/{fr.denominator}") if fr.denominator != 1 else z3.RealVal(fr.numerator)


#: What ``transcendental="abstract"`` asserts about each function f(a) (true for every real
#: a where the function is defined; pi/2 < 1.5708): (lower, upper, strict) or None (no fact).
ABSTRACT_RANGES = {
    "sin": (-1, 1, False), "cos": (-1, 1, False), "tanh": (-1, 1, True), "atan": (-1.5708, 1.5708, True),
    "exp": (0, None, True), "cosh": (1, None, False), "sinh": None, "tan": None, "log": None,
}
#: and its value at one point (a, f(a)), asserted as a = a0 -> f(a) = f(a0): sin(0) = 0, ...
ABSTRACT_POINTS = {"sin": (0, 0), "cos": (0, 1), "tan": (0, 0), "tanh": (0, 0), "atan": (0, 0), "exp": (0, 1),
                   "sinh": (0, 0), "cosh": (0, 1), "log": (1, 0)}
_TRANSCENDENTAL = {"sin": "OP_SIN", "cos": "OP_COS", "tan": "OP_TAN", "tanh": "OP_TANH", "exp": "OP_EXP",
                   "log": "OP_LOG", "atan": "OP_ATAN", "sinh": "OP_SINH", "cosh": "OP_COSH"}


def to_z3(f: cs.Function, inputs, *, transcendental: str = "refuse") -> Z3Translation:
    """Translate the SX Function ``f`` with z3 terms bound to its inputs.

    The semantics are the module's: real division with every divisor recorded, sqrt as a
    fresh real with side conditions, integer powers expanded, transcendental functions
    refused or abstracted.

    Parameters
    ----------
    f : casadi.Function
        An SX Function.
    inputs : mapping or sequence
        Input name -> list of z3 terms (one per structural nonzero), or a sequence of such
        lists by position.
    transcendental : {"refuse", "abstract"}
        "refuse" (default): sin, exp, log, ... raise :class:`UnsupportedOperationError`.
        "abstract": each is an uninterpreted function with the facts of
        :data:`ABSTRACT_RANGES` and :data:`ABSTRACT_POINTS` in
        :attr:`Z3Translation.side_conditions` (module doc).

    Returns
    -------
    Z3Translation
        The output terms and the proof obligations.

    Raises
    ------
    ParameterTypeError, ShapeError
        ``f`` is not an SX Function, or ``inputs`` does not match its inputs.
    UnsupportedOperationError
        An operation outside the supported set (:func:`supported_z3_ops`), a non-integer
        exponent, or a non-finite constant.
    """
    if transcendental not in ("refuse", "abstract"):
        from ..errors import ValidationError

        raise ValidationError("transcendental", "'refuse' or 'abstract'", transcendental)
    z3 = _z3()
    tr = Z3Translation(outputs={})

    def R(a):
        return z3.If(a, z3.RealVal(1), z3.RealVal(0)) if z3.is_bool(a) else a

    def B(a):
        return a if z3.is_bool(a) else a != 0

    def const(x: float):
        if x != x or x in (float("inf"), float("-inf")):
            raise UnsupportedOperationError("OP_CONST", "z3", f"non-finite constant {x!r}")
        return real_value(x)

    def div(a, b):
        b = R(b)
        tr.divisors.append(b)
        return R(a) / b

    def sqrt(a):
        a = R(a)
        r = z3.Real(f"sqrt_{next(_fresh)}")
        tr.side_conditions.append(r >= 0)
        tr.side_conditions.append(z3.Implies(a >= 0, r * r == a))
        tr.sqrt_args.append(a)
        return r

    def ipow(a, n):
        n = z3.simplify(R(n))
        if not (z3.is_rational_value(n) and n.denominator_as_long() == 1):
            raise UnsupportedOperationError("OP_POW", "z3", f"exponent {n} is not a constant integer")
        k = n.numerator_as_long()
        a = R(a)
        if k == 0:
            return z3.RealVal(1)
        out = a
        for _ in range(abs(k) - 1):
            out = out * a
        return out if k > 0 else div(z3.RealVal(1), out)

    def fabs(a):
        a = R(a)
        return z3.If(a >= 0, a, -a)

    def sign(a):
        a = R(a)
        return z3.If(a > 0, z3.RealVal(1), z3.If(a < 0, z3.RealVal(-1), z3.RealVal(0)))

    table = {
        cs.OP_ADD: lambda a, b: R(a) + R(b),
        cs.OP_SUB: lambda a, b: R(a) - R(b),
        cs.OP_MUL: lambda a, b: R(a) * R(b),
        cs.OP_DIV: div,
        cs.OP_NEG: lambda a: -R(a),
        cs.OP_TWICE: lambda a: 2 * R(a),
        cs.OP_SQ: lambda a: R(a) * R(a),
        cs.OP_INV: lambda a: div(z3.RealVal(1), a),
        cs.OP_SQRT: sqrt,
        cs.OP_POW: ipow,
        cs.OP_CONSTPOW: ipow,
        cs.OP_FABS: fabs,
        cs.OP_SIGN: sign,
        cs.OP_FMIN: lambda a, b: z3.If(R(a) <= R(b), R(a), R(b)),
        cs.OP_FMAX: lambda a, b: z3.If(R(a) >= R(b), R(a), R(b)),
        cs.OP_COPYSIGN: lambda a, b: z3.If(R(b) >= 0, fabs(a), -fabs(a)),
        cs.OP_IF_ELSE_ZERO: lambda c, a: z3.If(B(c), R(a), z3.RealVal(0)),
        cs.OP_LT: lambda a, b: R(a) < R(b),
        cs.OP_LE: lambda a, b: R(a) <= R(b),
        cs.OP_EQ: lambda a, b: R(a) == R(b),
        cs.OP_NE: lambda a, b: R(a) != R(b),
        cs.OP_AND: lambda a, b: z3.And(B(a), B(b)),
        cs.OP_OR: lambda a, b: z3.Or(B(a), B(b)),
        cs.OP_NOT: lambda a: z3.Not(B(a)),
        cs.OP_ASSIGN: lambda a: a,
    }
    if transcendental == "abstract":
        table.update({getattr(cs, op): _abstract(z3, name, tr, R) for name, op in _TRANSCENDENTAL.items()})
    outs = walk(f, inputs, const=const, table=table, backend="z3")
    tr.outputs = {k: [R(x) for x in v] for k, v in outs.items()}
    return tr


def _abstract(z3, name: str, tr: Z3Translation, R):
    """The translation of the transcendental ``name``: an uninterpreted function applied to its argument."""
    fn = z3.Function(name, z3.RealSort(), z3.RealSort())
    facts = ABSTRACT_RANGES[name]

    def apply(a):
        a = R(a)
        value = fn(a)
        if name not in tr.abstracted:
            tr.abstracted.append(name)
        if facts is not None:
            lo, hi, strict = facts
            for bound, above in ((lo, True), (hi, False)):
                if bound is None:
                    continue
                b = real_value(float(bound))
                tr.side_conditions.append((value > b if strict else value >= b) if above
                                          else (value < b if strict else value <= b))
        a0, f0 = ABSTRACT_POINTS[name]
        tr.side_conditions.append(z3.Implies(a == real_value(float(a0)), value == real_value(float(f0))))
        if name == "log":
            tr.log_args.append(a)
        return value

    return apply


SUPPORTED = None  # filled lazily by supported_z3_ops()


def supported_z3_ops() -> tuple[str, ...]:
    """The sorted CasADi names of the operations :func:`to_z3` translates (inputs, outputs and constants included).

    Returns
    -------
    tuple of str
        The names.
    """
    from ._graph import op_name

    return tuple(
        sorted(
            op_name(k)
            for k in (
                cs.OP_ADD,
                cs.OP_SUB,
                cs.OP_MUL,
                cs.OP_DIV,
                cs.OP_NEG,
                cs.OP_TWICE,
                cs.OP_SQ,
                cs.OP_INV,
                cs.OP_SQRT,
                cs.OP_POW,
                cs.OP_CONSTPOW,
                cs.OP_FABS,
                cs.OP_SIGN,
                cs.OP_FMIN,
                cs.OP_FMAX,
                cs.OP_COPYSIGN,
                cs.OP_IF_ELSE_ZERO,
                cs.OP_LT,
                cs.OP_LE,
                cs.OP_EQ,
                cs.OP_NE,
                cs.OP_AND,
                cs.OP_OR,
                cs.OP_NOT,
                cs.OP_ASSIGN,
                cs.OP_INPUT,
                cs.OP_OUTPUT,
                cs.OP_CONST,
            )
        )
    )


def evaluate(term: Any, assignment: dict) -> Fraction:
    """Exact value of a z3 term under ``{z3 const: python number}`` (rationals).

    Parameters
    ----------
    term : z3 expression
        A real or boolean term without sqrt.
    assignment : dict
        z3 constant -> number (a ``Fraction`` is used exactly, anything else as the exact
        rational of its double).

    Returns
    -------
    fractions.Fraction
        The value (1 / 0 for a boolean term).

    Raises
    ------
    TranslationError
        The term does not simplify to a rational (an unassigned constant, a sqrt).

    Examples
    --------
    >>> import z3
    >>> from symadapt.symbolic.z3_backend import evaluate
    >>> X = z3.Real("X")
    >>> evaluate(X / 3, {X: 1})
    Fraction(1, 3)
    """
    z3 = _z3()
    subs = [
        (
            k,
            real_value(float(v))
            if not isinstance(v, Fraction)
            else z3.RealVal(f"{v.numerator}/{v.denominator}"),
        )
        for k, v in assignment.items()
    ]
    val = z3.simplify(z3.substitute(term, *subs) if subs else term)
    if z3.is_true(val):
        return Fraction(1)
    if z3.is_false(val):
        return Fraction(0)
    if not z3.is_rational_value(val):
        raise TranslationError(f"term did not evaluate to a rational: {val}")
    return Fraction(val.numerator_as_long(), val.denominator_as_long())
