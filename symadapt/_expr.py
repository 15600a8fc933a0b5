"""A small, safe parser of basis expressions such as ``"x[1] / (1 + x[1]^2)"`` into CasADi SX.

The text is read by a hand-written tokenizer and a recursive-descent parser; nothing is
evaluated by Python. The grammar (``^`` and ``**`` are the same right-associative power,
binding tighter than a unary minus on its left, so ``-x[0]^2`` is ``-(x[0]^2)``)::

    expr   := term (("+" | "-") term)*
    term   := unary (("*" | "/") unary)*
    unary  := ("-" | "+") unary | power
    power  := atom (("^" | "**") unary)?
    atom   := NUMBER | "pi" | "x" "[" INTEGER "]" | FUNCTION "(" expr ")" | "(" expr ")"

Each operation is the Python operator on SX (``a ^ b`` is ``a ** b``), so a parsed
expression is the same CasADi graph as the equivalent Python callable.
"""

from __future__ import annotations

import math
import re

import casadi as cs

from .errors import ValidationError

#: The functions an expression may call, by name, and the CasADi function each one is.
FUNCTIONS = {
    "sin": cs.sin, "cos": cs.cos, "tan": cs.tan, "tanh": cs.tanh, "exp": cs.exp, "log": cs.log,
    "sqrt": cs.sqrt, "abs": cs.fabs, "atan": cs.atan, "sinh": cs.sinh, "cosh": cs.cosh,
}
# Longer texts or deeper nesting are refused (a basis function is a line, not a program).
MAX_LENGTH = 10_000
MAX_DEPTH = 100

_TOKEN = re.compile(r"\s*(?:(?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z0-9_]*)"
                    r"|(?P<op>\*\*|[-+*/^()\[\]]))")


class ExpressionError(ValidationError):
    """An expression that cannot be parsed: the message names the key, what was expected
    there and the text at the column where it failed.

    Parameters
    ----------
    parameter : str
        The key of the expression, e.g. ``plant.phi[1]``.
    expected : str
        What the parser expected at that point.
    received : object
        What it found (the text and the column).
    """


def _token(text: str, pos: int, where: str) -> tuple[tuple[str, str, int], int]:
    """The token at ``pos`` as (kind, text, column) and the position after it; ("end", "", len) at the end."""
    if text[pos:].strip() == "":
        return ("end", "", len(text)), len(text)
    m = _TOKEN.match(text, pos)
    if m is None or m.end() == pos:
        col = pos + len(text[pos:]) - len(text[pos:].lstrip())
        raise ExpressionError(where, "numbers, x[i], + - * / ^ **, parentheses and functions",
                              f"{text[col]!r} at column {col + 1} of {text!r}")
    kind = m.lastgroup
    return (kind, m.group(kind), m.start(kind)), m.end()


class _Tokens:
    """The tokens of a text, read as the parser asks for them (so the first problem in reading
    order is the one reported)."""

    def __init__(self, text: str, where: str):
        self.text, self.where, self.pos, self.read = text, where, 0, []

    def __getitem__(self, i: int):
        while len(self.read) <= i:
            if self.read and self.read[-1][0] == "end":
                return self.read[-1]
            tok, self.pos = _token(self.text, self.pos, self.where)
            self.read.append(tok)
        return self.read[i]


class _Parser:
    """Recursive descent over the tokens of one expression, building SX of the symbol ``x``."""

    def __init__(self, text: str, x: cs.SX, where: str):
        self.text, self.x, self.where = text, x, where
        self.toks = _Tokens(text, where)
        self.i = 0
        self.depth = 0

    def _fail(self, expected: str, tok=None):
        kind, val, col = tok or self.toks[self.i]
        found = "the end" if kind == "end" else repr(val)
        raise ExpressionError(self.where, expected, f"{found} at column {col + 1} of {self.text!r}")

    def _peek(self) -> str:
        kind, val, _ = self.toks[self.i]
        return val if kind in ("op", "name") else kind

    def _take(self):
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def _expect(self, op: str):
        if self.toks[self.i][:2] != ("op", op):
            self._fail(f"{op!r}")
        self.i += 1

    def parse(self):
        if self.toks[0][0] == "end":
            raise ExpressionError(self.where, "an expression in x[0]..x[N-1]", repr(self.text))
        out = self.expr()
        if self.toks[self.i][0] != "end":
            self._fail("an operator (+ - * / ^ **) or the end of the expression")
        return out

    def expr(self):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self._fail(f"an expression nested at most {MAX_DEPTH} deep")
        out = self.term()
        while self._peek() in ("+", "-"):
            op = self._take()[1]
            rhs = self.term()
            out = out + rhs if op == "+" else out - rhs
        self.depth -= 1
        return out

    def term(self):
        out = self.unary()
        while self._peek() in ("*", "/"):
            op = self._take()[1]
            rhs = self.unary()
            out = out * rhs if op == "*" else out / rhs
        return out

    def unary(self):
        if self._peek() in ("-", "+"):
            op = self._take()[1]
            self.depth += 1
            if self.depth > MAX_DEPTH:
                self._fail(f"an expression nested at most {MAX_DEPTH} deep")
            arg = self.unary()
            self.depth -= 1
            return -arg if op == "-" else arg
        return self.power()

    def power(self):
        base = self.atom()
        if self._peek() in ("^", "**"):
            self._take()
            self.depth += 1
            if self.depth > MAX_DEPTH:
                self._fail(f"an expression nested at most {MAX_DEPTH} deep")
            exponent = self.unary()  # right-associative: 2^3^2 = 2^(3^2); 2^-1 allowed
            self.depth -= 1
            return base ** exponent
        return base

    def atom(self):
        kind, val, col = tok = self.toks[self.i]
        if kind == "number":
            self.i += 1
            value = float(val)
            if not math.isfinite(value):
                raise ExpressionError(self.where, "a finite number", f"{val} at column {col + 1} of {self.text!r}")
            return cs.SX(value)  # an SX constant: 1/0 is inf (refused by the probe), not a Python error
        if kind == "name":
            self.i += 1
            if val == "x":
                return self._component(tok)
            if val == "pi":
                return cs.SX(math.pi)
            if val not in FUNCTIONS:
                raise ExpressionError(self.where, "x[i], pi or one of the functions " + ", ".join(FUNCTIONS),
                                      f"{val!r} at column {col + 1} of {self.text!r}")
            self._expect("(")
            arg = self.expr()
            self._expect(")")
            return FUNCTIONS[val](arg)
        if (kind, val) == ("op", "("):
            self.i += 1
            out = self.expr()
            self._expect(")")
            return out
        self._fail("a number, x[i], a function call or '('")

    def _component(self, tok):
        self._expect("[")
        kind, val, col = self.toks[self.i]
        N = self.x.shape[0]
        if kind != "number" or not val.isdigit():
            self._fail(f"an integer index 0..{N - 1} of x")
        self.i += 1
        if int(val) >= N:
            raise ExpressionError(self.where, f"an index 0..{N - 1} of x (N = {N} past outputs)",
                                  f"x[{val}] at column {tok[2] + 1} of {self.text!r}")
        self._expect("]")
        return self.x[int(val)]


def parse(text: str, x: cs.SX, *, where: str = "expression"):
    """The CasADi expression of ``text`` in the components of the symbol ``x``.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"sin(x[0]) + 0.5 * x[1]^2"``.
    x : casadi.SX
        The (N, 1) symbol ``x[0]..x[N-1]`` refers to.
    where : str
        The name of the expression in errors (the key of a model file).

    Returns
    -------
    casadi.SX
        The (1, 1) expression.

    Raises
    ------
    ExpressionError
        A character or token out of place, an unknown function, an index of x out of range,
        a non-finite number, unbalanced parentheses, too long or too deeply nested a text.

    Examples
    --------
    >>> import casadi as cs
    >>> from symadapt._expr import parse
    >>> x = cs.SX.sym("x", 2)
    >>> parse("-x[1]^2 + 2 ** 3", x)
    SX((8-sq(x_1)))
    """
    if not isinstance(text, str):
        raise ExpressionError(where, "an expression (a string)", text)
    if len(text) > MAX_LENGTH:
        raise ExpressionError(where, f"an expression of at most {MAX_LENGTH} characters", f"{len(text)} characters")
    return _Parser(text, x, where).parse()
