"""Walk the instruction list of a CasADi SX Function (shared by the z3 and sympy backends)."""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import casadi as cs

from ..errors import ParameterTypeError, ShapeError, SymadaptError

_OP_NAMES = {getattr(cs, n): n for n in dir(cs) if n.startswith("OP_")}


def op_name(code: int) -> str:
    """The CasADi name of an operation code, e.g. ``OP_MUL``.

    Parameters
    ----------
    code : int
        A CasADi operation code (``casadi.OP_*``).

    Returns
    -------
    str
        The name, or ``"<unknown op CODE>"``.

    Examples
    --------
    >>> import casadi as cs
    >>> from symadapt.symbolic import op_name
    >>> op_name(cs.OP_MUL)
    'OP_MUL'
    """
    return _OP_NAMES.get(code, f"<unknown op {code}>")


class TranslationError(SymadaptError):
    """A graph or a term the translators cannot take as asked: an operation they do not
    know (:class:`UnsupportedOperationError`), a term that does not evaluate to a rational,
    side conditions that cannot hold at the point, a scalar asked of a vector output.

    A fault of the translation, not of a user's input: not a ``ValueError``, so an
    ``except`` of validation errors never catches it by accident.
    """


class UnsupportedOperationError(TranslationError, NotImplementedError):
    """An expression graph contains an operation the target algebra does not translate.

    A :class:`TranslationError` (so a :class:`~symadapt.errors.SymadaptError`) and a
    ``NotImplementedError``.

    Parameters
    ----------
    operation : str
        The CasADi name of the operation, e.g. ``OP_EXP``.
    backend : str
        ``"z3"`` or ``"sympy"``.
    detail : str
        Appended to the message after a colon when given.

    Attributes
    ----------
    operation, backend : str
        As given.
    """

    def __init__(self, operation: str, backend: str, detail: str = ""):
        self.operation = operation
        self.backend = backend
        msg = f"operation {operation} is not supported by the {backend} translator"
        super().__init__(msg + (f": {detail}" if detail else ""))


def supported_ops(table: Mapping[int, Any]) -> tuple[str, ...]:
    """The sorted CasADi names of the operation codes that key ``table``.

    Parameters
    ----------
    table : mapping
        Operation code -> translator.

    Returns
    -------
    tuple of str
        The names (:func:`op_name`).
    """
    return tuple(sorted(op_name(k) for k in table))


def check_function(f) -> cs.Function:
    """Return ``f`` if it is an SX ``casadi.Function`` (the only kind whose instructions are walked).

    Parameters
    ----------
    f : object
        The candidate.

    Returns
    -------
    casadi.Function
        ``f``.

    Raises
    ------
    ParameterTypeError
        ``f`` is not a casadi.Function, or is not an SXFunction (e.g. an MX Function;
        expand it first).
    """
    if not isinstance(f, cs.Function):
        raise ParameterTypeError("f", "a casadi.Function", f)
    if not f.is_a("SXFunction"):
        raise ParameterTypeError("f", "an SX Function (expand MX Functions first)", f.class_name())
    return f


def bind_inputs(f: cs.Function, inputs: Mapping[str, Sequence[Any]] | Sequence[Sequence[Any]]):
    """Per-input lists of target values, by name or by position, with length checks.

    Parameters
    ----------
    f : casadi.Function
        The Function whose inputs are bound.
    inputs : mapping or sequence
        Input name -> values, or one entry per input in order. Each entry is a list or
        tuple with one value per structural nonzero of that input (a single value is
        taken as a list of one).

    Returns
    -------
    list of list
        The values of each input, in input order.

    Raises
    ------
    ParameterTypeError
        A mapping with names that are not inputs of ``f``.
    ShapeError
        A mapping missing an input, a sequence of the wrong length, or an entry whose
        length is not the input's number of structural nonzeros.
    """
    names = f.name_in()
    if isinstance(inputs, Mapping):
        unknown = sorted(set(inputs) - set(names))
        if unknown:
            raise ParameterTypeError("inputs", f"input names among {names}", unknown)
        missing = [n for n in names if n not in inputs]
        if missing:
            raise ShapeError("inputs", f"a value list for every input {names}", f"missing {missing}")
        seq = [inputs[n] for n in names]
    else:
        seq = list(inputs)
        if len(seq) != len(names):
            raise ShapeError("inputs", f"{len(names)} input lists", f"{len(seq)}")
    out = []
    for i, (name, vals) in enumerate(zip(names, seq, strict=True)):
        vals = list(vals) if isinstance(vals, (list, tuple)) else [vals]
        if len(vals) != f.nnz_in(i):
            raise ShapeError(name, f"{f.nnz_in(i)} values (structural nonzeros)", f"{len(vals)}")
        out.append(vals)
    return out


def walk(
    f: cs.Function, inputs, *, const: Callable[[float], Any], table: Mapping[int, Callable], backend: str
) -> dict[str, list]:
    """Evaluate ``f``'s instructions with ``table[op](*args)``; return outputs by name.

    Outputs are lists over the structural nonzeros of each output (dense outputs: all
    entries, column-major); unset nonzeros are ``const(0.0)``. Inputs and outputs are
    copied, constants go through ``const``, every other operation through ``table``.

    Parameters
    ----------
    f : casadi.Function
        An SX Function.
    inputs : mapping or sequence
        The target values of the inputs (see :func:`bind_inputs`).
    const : callable
        ``const(x)`` -> the target value of the double ``x``.
    table : mapping
        Operation code -> callable on the target values of the instruction's arguments.
    backend : str
        The backend's name, for errors.

    Returns
    -------
    dict of str to list
        Output name -> target values over its nonzeros.

    Raises
    ------
    ParameterTypeError, ShapeError
        As :func:`check_function` and :func:`bind_inputs`.
    UnsupportedOperationError
        An operation code missing from ``table``.
    """
    f = check_function(f)
    ins = bind_inputs(f, inputs)
    work: dict[int, Any] = {}
    outs = [[const(0.0)] * f.nnz_out(i) for i in range(f.n_out())]
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        o = f.instruction_output(k)
        i = f.instruction_input(k)
        if op == cs.OP_INPUT:
            work[o[0]] = ins[i[0]][i[1]]
        elif op == cs.OP_OUTPUT:
            outs[o[0]][o[1]] = work[i[0]]
        elif op == cs.OP_CONST:
            work[o[0]] = const(float(f.instruction_constant(k)))
        else:
            fn = table.get(op)
            if fn is None:
                raise UnsupportedOperationError(op_name(op), backend)
            work[o[0]] = fn(*(work[j] for j in i))
    return dict(zip(f.name_out(), outs, strict=True))
