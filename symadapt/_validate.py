"""Input checks used where user data enters the package (one place, used everywhere)."""

from __future__ import annotations

import enum
import math
from typing import Any

import numpy as np

from .errors import NonFiniteError, ParameterTypeError, ShapeError, ValidationError


def _value(value: Any) -> Any:
    """A value of the wrong type as an error shows it: a string quoted (``'2'``, not ``2``).

    :class:`~symadapt.errors.ParameterTypeError` shows a string as it is (a description);
    a string the caller passed as the value is a value, so it is shown by its ``repr``.
    """
    return repr(value) if isinstance(value, str) else value


def real_scalar(name: str, value: Any) -> float:
    """Return ``value`` as a finite Python float, or raise naming ``name``.

    Parameters
    ----------
    name : str
        The parameter name used in the error message.
    value : object
        A Python int or float, a NumPy integer or floating scalar, or a 0-d array of one;
        ``bool`` (Python or NumPy) is refused.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ParameterTypeError
        ``value`` is not a real number (a bool, a string, an array of more than one
        entry, ...).
    NonFiniteError
        ``value`` is NaN or infinite.

    Examples
    --------
    >>> from symadapt._validate import real_scalar
    >>> real_scalar("b", 4)
    4.0
    >>> real_scalar("b", True)
    Traceback (most recent call last):
    ...
    symadapt.errors.ParameterTypeError: b: expected a real number, received True
    """
    if (isinstance(value, (bool, np.bool_, np.timedelta64))  # a timedelta64 is a NumPy integer, not a number
            or not isinstance(value, (int, float, np.integer, np.floating))):
        if isinstance(value, np.ndarray) and value.shape == ():
            return real_scalar(name, value.item())
        raise ParameterTypeError(name, "a real number", _value(value))
    try:
        out = float(value)
    except OverflowError:  # an int beyond the double range (10**400)
        raise NonFiniteError(name, "a finite real number (within the double range, about 1.8e308)",
                             f"an integer of {value.bit_length()} bits") from None
    if not math.isfinite(out):
        raise NonFiniteError(name, "a finite real number", value)
    return out


def in_open_interval(name: str, value: Any, low: float, high: float) -> float:
    """Return ``value`` as a finite float in the open interval (``low``, ``high``).

    Parameters
    ----------
    name : str
        The parameter name used in the error message.
    value : object
        The value, checked as by :func:`real_scalar`.
    low, high : float
        The excluded ends of the interval.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ParameterTypeError, NonFiniteError
        As :func:`real_scalar`.
    ValidationError
        ``value <= low`` or ``value >= high``.

    Examples
    --------
    >>> from symadapt._validate import in_open_interval
    >>> in_open_interval("gamma", 1.5, 0.0, 2.0)
    1.5
    >>> in_open_interval("gamma", 2.0, 0.0, 2.0)
    Traceback (most recent call last):
    ...
    symadapt.errors.ValidationError: gamma: expected a number in the open interval (0, 2), received 2.0
    """
    out = real_scalar(name, value)
    if not (low < out < high):
        raise ValidationError(name, f"a number in the open interval ({low:g}, {high:g})", value)
    return out


def positive_int(name: str, value: Any, *, minimum: int = 1) -> int:
    """Return ``value`` as a Python int >= ``minimum``.

    Parameters
    ----------
    name : str
        The parameter name used in the error message.
    value : object
        A Python or NumPy integer (``bool`` and floats such as ``2.0`` are refused).
    minimum : int
        The smallest admissible value (default 1; 0 admits non-negative integers).

    Returns
    -------
    int
        ``int(value)``.

    Raises
    ------
    ParameterTypeError
        ``value`` is not an integer.
    ValidationError
        ``value < minimum``.

    Examples
    --------
    >>> from symadapt._validate import positive_int
    >>> positive_int("N", 2)
    2
    >>> positive_int("N", 0)
    Traceback (most recent call last):
    ...
    symadapt.errors.ValidationError: N: expected an integer >= 1, received 0
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterTypeError(name, f"an integer >= {minimum}", _value(value))
    if value < minimum:
        raise ValidationError(name, f"an integer >= {minimum}", value)
    return int(value)


def seed(name: str, value: Any) -> int:
    """Return ``value`` as a Python int seed >= 0 (a Python or NumPy integer, not a bool).

    Parameters
    ----------
    name : str
        The parameter name used in the error message.
    value : object
        The seed.

    Returns
    -------
    int
        ``int(value)``.

    Raises
    ------
    ValidationError
        ``value`` is not an integer, is a bool, or is negative.

    Examples
    --------
    >>> from symadapt._validate import seed
    >>> seed("seed", 3)
    3
    >>> seed("seed", -1)
    Traceback (most recent call last):
    ...
    symadapt.errors.ValidationError: seed: expected a non-negative integer, received -1
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValidationError(name, "a non-negative integer", value)
    return int(value)


def real_array(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as a float64 array, refusing what NumPy would convert silently or lossily.

    Parameters
    ----------
    name : str
        The parameter name used in the error message.
    value : array_like
        Real numbers (any shape): not strings (NumPy converts ``"1.5"``), not complex
        values (NumPy drops the imaginary part), not ragged lists, not objects.

    Returns
    -------
    numpy.ndarray
        A new float64 array (NaN and infinity are kept: see :func:`finite_array`).

    Raises
    ------
    ParameterTypeError
        ``value`` is not an array of real numbers (the message says what it holds).

    Examples
    --------
    >>> from symadapt._validate import real_array
    >>> real_array("theta", [1, 2.5])
    array([1. , 2.5])
    >>> real_array("theta", [1, "a"])
    Traceback (most recent call last):
    ...
    symadapt.errors.ParameterTypeError: theta: expected an array of real numbers, received [1, 'a']
    """
    if isinstance(value, (str, bytes)):
        raise ParameterTypeError(name, "an array of real numbers", _value(value))
    try:
        probe = np.asarray(value)
    except (TypeError, ValueError):  # ragged
        raise ParameterTypeError(name, "an array of real numbers", _value(value)) from None
    if probe.dtype.kind == "c":
        raise ParameterTypeError(name, "an array of real numbers (not complex)", value)
    if probe.dtype.kind not in "biuf":
        raise ParameterTypeError(name, "an array of real numbers", _value(value))
    return np.array(probe, dtype=np.float64)


def finite_array(name: str, value: Any, *, shape: tuple[int | None, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array of finite values with the given shape.

    Parameters
    ----------
    name : str
        The parameter name used in the error message.
    value : array_like
        Anything ``numpy.array(value, dtype=float64)`` converts (always a new array).
    shape : tuple of (int or None), optional
        The required shape; ``None`` in a position admits any length there. Without it
        any shape is accepted.

    Returns
    -------
    numpy.ndarray
        The float64 array.

    Raises
    ------
    ParameterTypeError
        ``value`` cannot be converted to an array of real numbers (a string, a ragged
        list, complex values, ...).
    ShapeError
        The number of dimensions or a length differs from ``shape``.
    NonFiniteError
        An entry is NaN or infinite; the message names the first offending index.

    Examples
    --------
    >>> from symadapt._validate import finite_array
    >>> finite_array("x0", [1, 2], shape=(2,))
    array([1., 2.])
    >>> finite_array("x0", [1.0, float("inf")])
    Traceback (most recent call last):
    ...
    symadapt.errors.NonFiniteError: x0: expected finite values, received inf at index 1
    """
    arr = real_array(name, value)
    if shape is not None:
        if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
            want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
            raise ShapeError(name, f"an array of shape {want}", f"an array of shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = idx[0] if len(idx) == 1 else idx
        raise NonFiniteError(name, "finite values", f"{float(arr[idx])!r} at index {where}")
    return arr


def enum_member(name: str, value: Any, kind: type[enum.Enum]) -> enum.Enum:
    """Return ``value`` if it is a member of the Enum ``kind``.

    The member's value (a string such as ``"auto"``) is not accepted in its place.

    Parameters
    ----------
    name : str
        The parameter name used in the error message.
    value : object
        The candidate member.
    kind : type
        The Enum class.

    Returns
    -------
    enum.Enum
        ``value`` itself.

    Raises
    ------
    ParameterTypeError
        ``value`` is not a member of ``kind`` (the message lists the members).

    Examples
    --------
    >>> from symadapt._validate import enum_member
    >>> from symadapt.law import Variant
    >>> enum_member("variant", Variant.PRINTED, Variant)
    <Variant.PRINTED: 'printed'>
    """
    if isinstance(value, kind):
        return value
    names = ", ".join(f"{kind.__name__}.{m.name}" for m in kind)
    raise ParameterTypeError(name, f"one of {names}", _value(value))


def past_outputs(name: str, value: Any, N: int) -> np.ndarray:
    """Initial past outputs x_0 = [y_0, y_{-1}, ..., y_{1-N}], newest first (docs/conventions.md).

    Parameters
    ----------
    name : str
        The parameter name used in the error message (``"x0"`` at the call sites).
    value : array_like or None
        The N past outputs; None gives zeros.
    N : int
        Number of past outputs.

    Returns
    -------
    numpy.ndarray
        The (N,) float64 array.

    Raises
    ------
    ParameterTypeError, ShapeError, NonFiniteError
        As :func:`finite_array` with ``shape=(N,)``.

    Examples
    --------
    >>> from symadapt._validate import past_outputs
    >>> past_outputs("x0", None, 2)
    array([0., 0.])
    """
    if value is None:
        return np.zeros(N)
    return finite_array(name, value, shape=(N,))

