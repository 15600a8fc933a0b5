r"""Sound bounds of a CasADi SX Function over a box, by interval arithmetic on its instructions.

:func:`sup_abs` walks the Function's instructions (the same graph the C is generated from) with
an interval per work register. Every result is rounded outward by one unit in the last place
(two for the library functions), so the interval contains every value the exact operation, and
the double one, can take on the box. An operation it cannot bound (a division by an interval
that contains 0, a logarithm of one that reaches 0, an overflow, an instruction it does not
know) makes the answer None: no bound, never a wrong one. The bounds are not tight (each use
of a variable is treated as independent: :math:`x / (1 + x^2)` over :math:`|x| \le 10^6` is
bounded by :math:`10^6`, not 1/2).
"""

from __future__ import annotations

import math

__all__ = ["sup_abs"]


class _NoBound(Exception):
    """Raised inside the walk when an instruction has no finite bound on the box."""


def _out(lo: float, hi: float, ulps: int = 1) -> tuple[float, float]:
    for _ in range(ulps):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise _NoBound
    return lo, hi


def _mul(a, b):
    p = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return _out(min(p), max(p))


def _inv(b):
    if b[0] <= 0.0 <= b[1]:
        raise _NoBound
    return _out(1.0 / b[1], 1.0 / b[0])


def _square(a):
    lo2, hi2 = a[0] * a[0], a[1] * a[1]
    if a[0] <= 0.0 <= a[1]:
        return _out(0.0, max(lo2, hi2))
    return _out(min(lo2, hi2), max(lo2, hi2))


def _monotone(fn, a, ulps=2):
    try:
        return _out(fn(a[0]), fn(a[1]), ulps)
    except (OverflowError, ValueError):
        raise _NoBound from None


def _positive(fn, a, least: float):
    """An increasing ``fn`` defined from ``least`` on."""
    if a[0] < least:
        raise _NoBound
    return _monotone(fn, a)


def _power(a, n: float):
    if n != int(n) or n < 0:
        if a[0] > 0.0 and n == n:  # positive base: monotone in the base
            return _monotone(lambda x: x ** n, a) if n > 0 else _monotone(lambda x: x ** n, (a[1], a[0]))
        raise _NoBound
    n = int(n)
    if n == 0:
        return (1.0, 1.0)
    if n % 2:  # odd: increasing
        return _monotone(lambda x: x ** n, a)
    m = max(abs(a[0]), abs(a[1])) ** n
    low = 0.0 if a[0] <= 0.0 <= a[1] else min(abs(a[0]), abs(a[1])) ** n
    return _out(low, m, 2)


def _ops():
    import casadi as cs

    unit = (-1.0, 1.0)
    return {
        cs.OP_ADD: lambda a, b: _out(a[0] + b[0], a[1] + b[1]),
        cs.OP_SUB: lambda a, b: _out(a[0] - b[1], a[1] - b[0]),
        cs.OP_MUL: _mul,
        cs.OP_DIV: lambda a, b: _mul(a, _inv(b)),
        cs.OP_NEG: lambda a: (-a[1], -a[0]),
        cs.OP_TWICE: lambda a: _out(2.0 * a[0], 2.0 * a[1]),
        cs.OP_SQ: _square,
        cs.OP_INV: _inv,
        cs.OP_FABS: lambda a: (0.0, max(-a[0], a[1])) if a[0] <= 0.0 <= a[1] else
        (min(abs(a[0]), abs(a[1])), max(abs(a[0]), abs(a[1]))),
        cs.OP_SQRT: lambda a: _positive(math.sqrt, a, 0.0),
        cs.OP_SIN: lambda a: unit,
        cs.OP_COS: lambda a: unit,
        cs.OP_TANH: lambda a: unit,
        cs.OP_ATAN: lambda a: _out(-math.pi / 2, math.pi / 2),
        cs.OP_EXP: lambda a: _monotone(math.exp, a),
        cs.OP_LOG: lambda a: _positive(math.log, a, math.ulp(0.0)),
        cs.OP_FMIN: lambda a, b: (min(a[0], b[0]), min(a[1], b[1])),
        cs.OP_FMAX: lambda a, b: (max(a[0], b[0]), max(a[1], b[1])),
        cs.OP_IF_ELSE_ZERO: lambda c, x: (min(0.0, x[0]), max(0.0, x[1])),
        **{op: (lambda a, b: (0.0, 1.0)) for op in (cs.OP_LT, cs.OP_LE, cs.OP_EQ, cs.OP_NE, cs.OP_AND, cs.OP_OR)},
        cs.OP_NOT: lambda a: (0.0, 1.0),
    }


def sup_abs(function, box: float) -> float | None:
    r"""A bound on :math:`|f_i(x)|` over every output entry of ``function`` and every input
    :math:`x` with :math:`|x_j| \le` ``box``; None when interval arithmetic gives no finite bound.

    Parameters
    ----------
    function : casadi.Function
        An SX Function (a basis' ``function``); an MX Function is expanded first.
    box : float
        The half-width of the input box (every input entry in [-box, box]).

    Returns
    -------
    float or None

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.codegen.intervals import sup_abs
    >>> sup_abs(sa.Basis.from_expressions(["sin(x[0])", "x[1] / (1 + x[1]^2)"], N=2).function, 1e6) >= 1e6
    True
    >>> sup_abs(sa.Basis.from_expressions(["exp(x[0])"], N=1).function, 1e6) is None
    True
    """
    import casadi as cs

    f = function if function.is_a("SXFunction") else function.expand()
    ops = _ops()
    work: dict[int, tuple[float, float]] = {}
    top = 0.0
    b = (-float(box), float(box))
    try:
        for k in range(f.n_instructions()):
            op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
            if op == cs.OP_INPUT:
                work[outs[0]] = b
            elif op == cs.OP_CONST:
                c = float(f.instruction_constant(k))
                if not math.isfinite(c):
                    return None
                work[outs[0]] = (c, c)
            elif op == cs.OP_OUTPUT:
                lo, hi = work[ins[0]]
                top = max(top, -lo, hi)
            elif op in (cs.OP_CONSTPOW, cs.OP_POW):
                e = work[ins[1]]
                if e[0] != e[1]:
                    return None
                work[outs[0]] = _power(work[ins[0]], e[0])
            elif op in ops:
                work[outs[0]] = ops[op](*(work[i] for i in ins))
            else:
                return None
    except _NoBound:
        return None
    return top
