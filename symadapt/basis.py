r"""Basis functions :math:`\phi: \mathbb{R}^N \to \mathbb{R}^d` of the N past outputs, as CasADi expressions (2).

A :class:`Basis` holds one CasADi SX expression of the symbol :math:`x = [y_{t-1}, \dots, y_{t-N}]`
and the Function that evaluates it. Everything downstream (the law, the simulator, the
generated C and the proof layer) reads the basis from this one expression.
"""

from __future__ import annotations

import builtins
import dis
import math
import types
from dataclasses import dataclass, field
from typing import Callable

import casadi as cs
import numpy as np

from . import _validate as v
from .errors import NonFiniteError, ParameterTypeError, ShapeError, ValidationError

# Points at which a user basis is evaluated once at construction, to reject a callable
# that is singular or non-finite at ordinary states (the sector bound (5) needs phi
# finite everywhere). Scaled per component by these factors.
_PROBE_SCALES = (0.0, 1.0, -1.0, 0.5, -3.0, 10.0, -100.0)
#: the most past outputs N and basis functions d a basis may have (a larger one is refused before it is
#: built: at 10**8 the symbols alone take gigabytes)
MAX_SIZE = 1_000


def _bounded(name: str, value: int, what: str) -> int:
    """``value`` if it is at most ``symadapt.basis.MAX_SIZE`` (1000), else a ValidationError naming ``name``."""
    if value > MAX_SIZE:
        raise ValidationError(name, f"at most {MAX_SIZE} {what}", value)
    return value


def _from_serialized(name: str, N: int, d: int, text: str) -> "Basis":
    """The Basis of a pickle: phi rebuilt on a new symbol from the serialized Function."""
    x = cs.SX.sym("x", N)
    return Basis(name, N, d, x, cs.Function.deserialize(text)(x))


@dataclass(frozen=True, eq=False)
class Basis:
    r""":math:`\phi(x)` of (2): d basis functions of the vector :math:`x` of N past outputs.

    Use :meth:`paper`, :meth:`linear`, :meth:`polynomial` or :meth:`from_callable`
    rather than the constructor: the constructor checks nothing, while
    :meth:`from_callable` checks the shape and that :math:`\phi` is finite at a few probe states.
    Instances are frozen and compare by identity.

    Parameters
    ----------
    name : str
        A short name (used in the name of :attr:`function`, e.g. ``phi_paper``).
    N : int
        Number of past outputs, the length of ``x``.
    d : int
        Number of basis functions, the length of ``expr``.
    x : casadi.SX
        The (N, 1) symbol of the past outputs, newest first (docs/conventions.md).
    expr : casadi.SX
        The dense (d, 1) expression :math:`\phi(x)` of ``x``.

    Examples
    --------
    >>> import symadapt as sa
    >>> phi = sa.Basis.paper()
    >>> phi
    Basis(name='paper', N=1, d=1)
    >>> phi([2.0])                      # 2^3 / (1 + 2^2)
    array([1.6])
    """

    name: str
    N: int
    d: int
    x: cs.SX = field(repr=False)
    expr: cs.SX = field(repr=False)

    def __post_init__(self):
        object.__setattr__(self, "_function", cs.Function(
            f"phi_{_c_name(self.name)}", [self.x], [self.expr], ["x"], ["phi"]))

    @property
    def function(self) -> cs.Function:
        """CasADi Function ``phi(x)`` with input ``x`` (N) and output ``phi`` (d)."""
        return self._function

    def __reduce__(self):
        """Pickle (and deep-copy) through the serialized :attr:`function`: SX expressions do not pickle alone."""
        return (_from_serialized, (self.name, self.N, self.d, self._function.serialize()))

    @staticmethod
    def shift(x: cs.SX, y: cs.SX) -> cs.SX:
        r""":math:`x_t = [y_t, y_{t-1}, \dots, y_{t-N+1}]` from :math:`x_{t-1} = [y_{t-1}, \dots, y_{t-N}]` and
        :math:`y_t`.

        The state of the past outputs that :math:`\phi` reads (2); the one definition of the shift
        (plant, controller, linearization and python-control systems all use it).

        Parameters
        ----------
        x : casadi.SX
            :math:`x_{t-1}` (length N).
        y : casadi.SX
            The new output :math:`y_t`.

        Returns
        -------
        casadi.SX
            :math:`x_t` (length N).
        """
        N = x.shape[0]
        return cs.vertcat(y, x[: N - 1]) if N > 1 else y

    def at(self, x: cs.SX) -> cs.SX:
        r""":math:`\phi(x)` as an expression of ``x`` (the basis expression with its symbol replaced).

        Parameters
        ----------
        x : casadi.SX
            An (N, 1) expression, e.g. :math:`x_{t-1}` or :math:`x_t`.

        Returns
        -------
        casadi.SX
            The (d, 1) expression :math:`\phi(x)` (2).
        """
        return cs.substitute(self.expr, self.x, x)

    def __call__(self, x):
        r""":math:`\phi(x)` (2), evaluated on a CasADi symbol/expression or a numeric vector of length N.

        Parameters
        ----------
        x : casadi.SX, casadi.MX or array_like
            The N past outputs.

        Returns
        -------
        casadi.SX, casadi.MX or numpy.ndarray
            For a CasADi argument the result of calling :attr:`function` on it (same type);
            for a numeric one the (d,) float64 array.

        Raises
        ------
        ParameterTypeError, ShapeError, NonFiniteError
            A numeric ``x`` that is not a finite real vector of length N.
        """
        if isinstance(x, (cs.SX, cs.MX)):
            return self._function(x)
        arr = v.finite_array("x", x, shape=(self.N,))
        return np.array(self._function(arr)).reshape(self.d)

    # -- built-ins -------------------------------------------------------------------
    @classmethod
    def paper(cls) -> "Basis":
        r"""The Section 5 basis :math:`\phi(y) = y^3 / (1 + y^2)`  (N = 1, d = 1), named ``"paper"``.

        Returns
        -------
        Basis
            The basis; it satisfies the sector bound (5) with :math:`k_1 = 1`, :math:`k_0 = 0`.
        """
        return cls.from_callable(lambda x: x[0] ** 3 / (1 + x[0] ** 2), N=1, name="paper")

    @classmethod
    def linear(cls, N: int = 1) -> "Basis":
        r""":math:`\phi(x) = x`: the linear ARX-type model (d = N), named ``"linear{N}"``.

        Parameters
        ----------
        N : int
            Number of past outputs (>= 1).

        Returns
        -------
        Basis
            The basis.

        Raises
        ------
        ParameterTypeError
            ``N`` is not an integer.
        ValidationError
            ``N < 1`` or ``N >`` ``symadapt.basis.MAX_SIZE`` (1000).

        Examples
        --------
        >>> import symadapt as sa
        >>> sa.Basis.linear(2)([1.0, -3.0])
        array([ 1., -3.])
        """
        N = v.positive_int("N", N)
        return cls.from_callable(lambda x: x, N=N, name=f"linear{N}")

    @classmethod
    def polynomial(cls, degree: int, *, N: int = 1, constant: bool = False) -> "Basis":
        r""":math:`\phi(x) = [x_i^k : i < N, 1 \le k \le \mathrm{degree}]`, optionally preceded by a constant 1.

        The entries are ordered by past output, then by power: :math:`[x_0, x_0^2, \dots,
        x_1, \dots]`; d = N degree (+ 1 with ``constant``). For degree >= 2 this grows
        faster than linear, (C2) rather than (C1), so (5) does not hold.

        Parameters
        ----------
        degree : int
            The highest power (>= 1).
        N : int
            Number of past outputs (>= 1).
        constant : bool
            Put a constant term 1 first.

        Returns
        -------
        Basis
            The basis, named ``"poly{degree}n{N}"`` (with a trailing ``c`` for ``constant``).

        Raises
        ------
        ParameterTypeError
            ``degree`` or ``N`` is not an integer.
        ValidationError
            ``degree < 1`` or ``N < 1``; more than ``symadapt.basis.MAX_SIZE`` (1000) past outputs or basis
            functions (checked before the basis is built).

        Examples
        --------
        >>> import symadapt as sa
        >>> phi = sa.Basis.polynomial(2, N=2, constant=True)
        >>> phi.d, phi([1.0, 2.0])
        (5, array([1., 1., 1., 2., 4.]))
        """
        degree = v.positive_int("degree", degree)
        N = _bounded("N", v.positive_int("N", N), "past outputs")
        _bounded("degree", N * degree + bool(constant), f"basis functions (N x degree{' + 1' if constant else ''})")

        def phi(x):
            terms = [x[i] ** k for i in range(N) for k in range(1, degree + 1)]
            if constant:
                terms.insert(0, cs.SX(1))
            return cs.vertcat(*terms)

        return cls.from_callable(phi, N=N, name=f"poly{degree}n{N}{'c' if constant else ''}")

    @classmethod
    def from_callable(cls, fn: Callable, *, N: int, d: int | None = None, name: str = "user") -> "Basis":
        r"""Build a basis from ``fn(x)`` working on a CasADi SX column of length N.

        ``fn`` is called once on the symbol ``x``, so it must be built from CasADi
        operations (``casadi.sin``, ``casadi.fmax``, ``casadi.if_else``, arithmetic operators);
        a callable whose code calls ``math`` or ``numpy`` functions (``math.sin`` turns a
        symbol into nan, numpy's functions are not CasADi's) is refused before it is called,
        naming them (:func:`foreign_functions`). It must return a CasADi SX expression
        with d entries (a column, or a row that is transposed), a list/tuple of them, or a
        plain number (d = 1). The result is densified and evaluated at a few probe states
        (multiples of ``linspace(1, 2, N)`` by 0, 1, -1, 0.5, -3, 10 and -100), where
        it must be finite.

        Parameters
        ----------
        fn : callable
            ``fn(x) -> expression``, x a ``casadi.SX`` of shape (N, 1).
        N : int
            Number of past outputs (>= 1).
        d : int, optional
            The expected number of basis functions; checked when given.
        name : str
            A short name for the basis.

        Returns
        -------
        Basis
            The basis.

        Raises
        ------
        ParameterTypeError
            ``N`` or ``d`` is not an integer; ``fn`` is not callable, calls ``math`` or
            ``numpy`` functions instead of CasADi's (the message names them and their CasADi
            counterparts), raises on CasADi symbols, or returns something that is not an SX
            expression.
        ValidationError
            ``N < 1`` or ``d < 1``; more than ``symadapt.basis.MAX_SIZE`` (1000) past outputs or basis functions.
        ShapeError
            The result is not a column of at least one value, or has not ``d`` entries.
        NonFiniteError
            :math:`\phi` is NaN or infinite at a probe state (e.g. ``1 / x[0]`` at x = 0).

        Examples
        --------
        >>> import casadi as cs
        >>> import symadapt as sa
        >>> phi = sa.Basis.from_callable(lambda x: [x[0], cs.tanh(x[0])], N=1, name="tanh")
        >>> phi.d, phi([0.0])
        (2, array([0., 0.]))
        """
        N = _bounded("N", v.positive_int("N", N), "past outputs")
        if d is not None:
            d = _bounded("d", v.positive_int("d", d), "basis functions")
        if not callable(fn):
            raise ParameterTypeError("fn", "a callable taking a CasADi SX vector", fn)
        foreign = foreign_functions(fn)
        if foreign:  # math.sin(SX) is nan and numpy's functions are not CasADi's: say so before calling
            raise ParameterTypeError("fn", _casadi_instead(foreign), "a callable calling " + ", ".join(foreign))
        x = cs.SX.sym("x", N)
        try:
            out = fn(x)
        except Exception as exc:  # the user's callable failed on symbols: say so plainly
            raise ParameterTypeError(
                "fn", "a callable that works on CasADi SX symbols (CasADi functions such as casadi.sin, "
                "casadi.fmax, casadi.if_else; no Python if/max on symbols)", f"{fn!r} raising {exc!r}") from exc
        if isinstance(out, np.ndarray) and out.dtype == object:
            raise ParameterTypeError("fn", "a CasADi expression or a list of them (casadi.vertcat, not numpy.array)",
                                     "a numpy array of CasADi values")
        if isinstance(out, (list, tuple)):
            out = cs.vertcat(*_list_items(out))
        if isinstance(out, (int, float)):
            out = cs.SX(out)
        if not isinstance(out, cs.SX):
            raise ParameterTypeError("fn", "a callable returning a CasADi SX expression", type(out).__name__)
        _only_x(x, out)
        if _holds_nan(x, out):  # math.sin(x[0]) on a CasADi symbol gives nan (a float), silently
            raise ParameterTypeError("fn", "CasADi functions of the symbol x (casadi.sin, not math.sin: a math "
                                     "function turns a CasADi symbol into nan)", "an expression holding nan")
        if out.shape[1] != 1 and out.shape[0] == 1:
            out = out.T
        if out.shape[1] != 1 or out.shape[0] < 1:
            raise ShapeError("fn", "a column of basis values (d x 1)", f"an expression of shape {out.shape}")
        _bounded("fn", out.shape[0], "basis functions")
        if d is not None and out.shape[0] != d:
            raise ShapeError("fn", f"{d} basis values (d = {d})", f"{out.shape[0]} values")
        out = cs.densify(out)
        basis = cls(name=name, N=N, d=out.shape[0], x=x, expr=out)
        probe = np.ones(N) * np.linspace(1.0, 2.0, N)
        for scale in _PROBE_SCALES:
            val = np.array(basis.function(probe * scale)).ravel()
            if not np.all(np.isfinite(val)):
                raise NonFiniteError(
                    "fn", "finite basis values at every state (sector bound (5))",
                    f"{val.tolist()} at x = {(probe * scale).tolist()}")
        return basis

    @classmethod
    def from_expressions(cls, texts, *, N: int, name: str = "user", where: str = "phi") -> "Basis":
        r"""Build a basis from expressions such as ``["sin(x[0])", "x[1] / (1 + x[1]^2)"]`` (2).

        Each text is read by a small parser (:func:`symadapt._expr.parse`: numbers, ``pi``,
        ``x[i]``, ``+ - * / ^ **``, unary minus, parentheses and the functions sin cos tan
        tanh exp log sqrt abs atan sinh cosh; nothing is evaluated by Python) and the list
        goes through :meth:`from_callable`, so the basis is the one the equivalent Python
        callable gives, probed for finiteness the same way.

        Parameters
        ----------
        texts : list of str
            The d expressions in ``x[0]..x[N-1]`` (``x[0]`` = :math:`y_{t-1}`, the newest past output).
        N : int
            Number of past outputs (>= 1).
        name : str
            A short name for the basis.
        where : str
            How errors name the list (entry i is ``where[i]``).

        Returns
        -------
        Basis
            The basis, d = ``len(texts)``.

        Raises
        ------
        ParameterTypeError
            ``texts`` is not a non-empty list of strings, or ``N`` is not an integer.
        ValidationError
            An expression that does not parse (unknown function, ``x[i]`` with i >= N,
            a misplaced token; the message gives the column), or ``N < 1``.
        NonFiniteError
            :math:`\phi` is not finite at a probe state (named ``where``).

        Examples
        --------
        >>> import symadapt as sa
        >>> phi = sa.Basis.from_expressions(["sin(x[0])", "x[1] / (1 + x[1]^2)"], N=2, name="sinrat")
        >>> phi.d, phi([0.0, 1.0]).tolist()
        (2, [0.0, 0.5])
        """
        from ._expr import parse

        N = v.positive_int("N", N)
        if not isinstance(texts, (list, tuple)) or not texts or not all(isinstance(t, str) for t in texts):
            raise ParameterTypeError(where, "a non-empty list of expressions (strings) in x[0]..x[N-1]", texts)
        scratch = cs.SX.sym("x", N)
        for i, text in enumerate(texts):  # the parse errors, named, before from_callable wraps fn's errors
            parse(text, scratch, where=f"{where}[{i}]")
        try:
            return cls.from_callable(lambda x: [parse(t, x) for t in texts], N=N, d=len(texts), name=name)
        except (ParameterTypeError, ValidationError) as exc:
            if exc.parameter != "fn":
                raise
            raise type(exc)(where, exc.expected, exc.received) from None


def _list_items(out) -> list:
    """The entries of a list returned by a basis callable, as SX columns (typed errors otherwise)."""
    items = []
    for j, o in enumerate(out):
        if isinstance(o, (int, float, np.integer, np.floating)) and not isinstance(o, bool):
            o = cs.SX(float(o))
        if not isinstance(o, cs.SX):
            raise ParameterTypeError("fn", "a list of scalar CasADi expressions or numbers (one per basis "
                                     "function)", f"entry {j} of type {type(o).__name__}")
        if o.shape[1] != 1:
            raise ShapeError("fn", "a list of scalar CasADi expressions or columns (one width)",
                             f"entry {j} of shape {o.shape}")
        items.append(o)
    if not items:
        raise ShapeError("fn", "a column of basis values (d x 1)", "an empty list")
    return items


def _only_x(x: cs.SX, out: cs.SX) -> None:
    """Refuse an expression holding CasADi symbols other than the state x."""
    own = {x[i].element_hash() for i in range(x.numel())}  # the nodes of x (a set: linear in N, not N x d)
    free = [str(s) for s in cs.symvar(out) if s.element_hash() not in own]
    if free:
        raise ParameterTypeError("fn", "an expression of the state x only (no other CasADi symbols)",
                                 "free symbols " + ", ".join(free[:5]))


def _c_name(text: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in text)


# numpy / math names whose CasADi counterpart has another name
_COUNTERPART = {"abs": "fabs", "absolute": "fabs", "maximum": "fmax", "minimum": "fmin", "where": "if_else",
                "array": "vertcat", "asarray": "vertcat", "hstack": "vertcat", "stack": "vertcat",
                "arcsin": "asin", "arccos": "acos", "arctan": "atan", "arctan2": "atan2", "arcsinh": "asinh",
                "arccosh": "acosh", "arctanh": "atanh", "power": "power (or **)", "clip": "fmin/fmax",
                "square": "sq", "norm": "norm_2", "isclose": "a comparison", "dot": "dot (or mtimes)", "sum": "sum1"}
_FOREIGN_MODULES = ("math", "cmath", "numpy")


def _holds_nan(x: cs.SX, expr: cs.SX) -> bool:
    """Whether the expression graph of ``expr`` holds a NaN constant."""
    fn = cs.Function("probe", [x], [cs.densify(expr)])
    return any(fn.instruction_id(k) == cs.OP_CONST and math.isnan(fn.instruction_constant(k))
               for k in range(fn.n_instructions()))


def _foreign_module(obj) -> str | None:
    """The math/numpy module ``obj`` is (or belongs to), else None."""
    name = obj.__name__ if isinstance(obj, types.ModuleType) else getattr(obj, "__module__", None)
    if isinstance(obj, np.ufunc):
        name = "numpy"
    if not isinstance(name, str):
        return None
    root = name.partition(".")[0]
    return root if root in _FOREIGN_MODULES else None


def _resolve(code: types.CodeType, fn, name: str):
    closure = dict(zip(code.co_freevars, (c.cell_contents for c in (getattr(fn, "__closure__", None) or ()))))
    if name in closure:
        return closure[name]
    glob = getattr(fn, "__globals__", {})
    if name in glob:
        return glob[name]
    return getattr(builtins, name, None)


def _codes(code: types.CodeType):
    yield code
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _codes(const)


def foreign_functions(fn, *, _depth: int = 0, _seen: set | None = None) -> list[str]:
    """The ``math`` / ``numpy`` functions a callable calls, read from its code.

    Looks at the names the code of ``fn`` (and of its nested functions, and of the plain
    Python functions it calls, three levels deep) loads: a function of ``math``, ``cmath``
    or ``numpy`` (``math.sin``, ``np.tanh``, ``np.linalg.norm``, ``from numpy import exp``)
    is listed; numpy types and constants (``np.float64``, ``np.pi``) are not.

    Parameters
    ----------
    fn : callable
        The callable (a function, a lambda, a ``functools.partial``, an object with
        ``__call__``).

    Returns
    -------
    list of str
        Dotted names such as ``"numpy.sin"``, in the order first seen (empty when none).

    Examples
    --------
    >>> import math
    >>> from symadapt.basis import foreign_functions
    >>> foreign_functions(lambda x: math.sin(x[0]) + x[0] ** 2)
    ['math.sin']
    """
    seen = set() if _seen is None else _seen
    inner = getattr(fn, "func", None)  # functools.partial
    if inner is not None and not hasattr(fn, "__code__"):
        fn = inner
    method = vars(type(fn)).get("__call__") if not hasattr(fn, "__code__") else None
    if isinstance(method, types.FunctionType):  # an object with a Python __call__
        fn = method
    code = getattr(fn, "__code__", None)
    if code is None or id(code) in seen or _depth > 3:
        return []
    seen.add(id(code))
    out: list[str] = []
    for c in _codes(code):
        obj, path = None, ""
        for ins in dis.get_instructions(c):
            if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME", "LOAD_DEREF", "LOAD_CLASSDEREF"):
                name = ins.argval if isinstance(ins.argval, str) else str(ins.argval)
                obj = _resolve(code, fn, name)
                path = getattr(obj, "__name__", name) if isinstance(obj, types.ModuleType) else name
            elif ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and isinstance(obj, types.ModuleType):
                obj = getattr(obj, ins.argval, None)
                path = f"{path}.{ins.argval}"
            else:
                obj = None
                continue
            if obj is None or isinstance(obj, (types.ModuleType, type)) or not callable(obj):
                continue
            module = _foreign_module(obj)
            if module is not None:
                label = path if "." in path else f"{module}.{getattr(obj, '__name__', path)}"
                if label not in out:
                    out.append(label)
            elif isinstance(obj, types.FunctionType) and _foreign_module(obj) is None \
                    and not getattr(obj, "__module__", "").startswith(("casadi", "symadapt")):
                out += [n for n in foreign_functions(obj, _depth=_depth + 1, _seen=seen) if n not in out]
    return out


def _casadi_instead(foreign: list[str]) -> str:
    """'casadi.sin instead of numpy.sin, ...': the expected part of the error for foreign calls."""
    pairs = []
    for name in foreign:
        short = name.rpartition(".")[2]
        alt = _COUNTERPART.get(short, short)
        pairs.append(f"casadi.{alt} instead of {name}" if hasattr(cs, alt.partition(" ")[0].partition("/")[0])
                     else f"a CasADi operation instead of {name}")
    return "a callable built from CasADi operations on the symbol x: " + ", ".join(pairs)
