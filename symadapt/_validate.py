"""Input checks used where user data enters the package (one place, used everywhere)."""

from __future__ import annotations

import enum
import math
from typing import Any

import numpy as np

from .errors import NonFiniteError, ParameterTypeError, ShapeError, ValidationError


def real_scalar(name: str, value: Any) -> float:
    """Return ``value`` as a finite Python float, or raise naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        if isinstance(value, np.ndarray) and value.shape == ():
            return real_scalar(name, value.item())
        raise ParameterTypeError(name, "a real number", value)
    out = float(value)
    if not math.isfinite(out):
        raise NonFiniteError(name, "a finite real number", value)
    return out


def in_open_interval(name: str, value: Any, low: float, high: float) -> float:
    out = real_scalar(name, value)
    if not (low < out < high):
        raise ValidationError(name, f"a number in the open interval ({low:g}, {high:g})", value)
    return out


def positive_int(name: str, value: Any, *, minimum: int = 1) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterTypeError(name, f"an integer >= {minimum}", value)
    if value < minimum:
        raise ValidationError(name, f"an integer >= {minimum}", value)
    return int(value)


def finite_array(name: str, value: Any, *, shape: tuple[int | None, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array with the given shape (None = any length).

    Raises ShapeError for the wrong number of dimensions or lengths and NonFiniteError for
    NaN or infinity, naming the first offending index.
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterTypeError(name, "an array of real numbers", value) from None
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
    if isinstance(value, kind):
        return value
    names = ", ".join(f"{kind.__name__}.{m.name}" for m in kind)
    raise ParameterTypeError(name, f"one of {names}", value)


def past_outputs(name: str, value: Any, N: int) -> np.ndarray:
    """Initial past outputs x_0 = [y_0, ..., y_{1-N}] (zeros when ``value`` is None)."""
    if value is None:
        return np.zeros(N)
    return finite_array(name, value, shape=(N,))
