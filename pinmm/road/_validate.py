"""Argument checks shared by the road profiles (private to :mod:`pinmm.road`)."""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import InputError, ParameterError


def number(name: str, value, unit: str) -> float:
    """``value`` as a float, or ParameterError naming ``name`` [unit]."""
    if isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} = {value!r} [{unit}] is invalid: must be a number, "
                             f"not a bool")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} [{unit}] is invalid: must be a number") from None


def finite(name: str, value, unit: str) -> float:
    """``value`` as a finite float, or ParameterError."""
    value = number(name, value, unit)
    if not math.isfinite(value):
        raise ParameterError(f"{name} = {value!r} [{unit}] is invalid: must be finite")
    return value


def positive(name: str, value, unit: str) -> float:
    """``value`` as a finite float > 0, or ParameterError."""
    value = number(name, value, unit)
    if not math.isfinite(value) or value <= 0.0:
        raise ParameterError(f"{name} = {value!r} [{unit}] is invalid: must be finite and > 0")
    return value


def integer(name: str, value, minimum: int) -> int:
    """``value`` as a Python int >= ``minimum`` (Python and numpy integers; not bool, not a
    float, not a string), or ParameterError."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ParameterError(f"{name} = {value!r} is invalid: must be an integer >= {minimum} "
                             f"(an int or numpy integer; not a bool, float or string)")
    value = int(value)
    if value < minimum:
        raise ParameterError(f"{name} = {value!r} is invalid: must be an integer >= {minimum}")
    return value


def positions(X) -> np.ndarray:
    """X [m] as a float array; non-numbers and non-finite positions raise InputError."""
    try:
        arr = np.asarray(X, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"X must be positions in metres (numbers), got {X!r}") from None
    if not np.isfinite(arr).all():
        raise InputError(f"X must be finite positions [m], got {arr.tolist()}")
    return arr


def fmt(x: float) -> str:
    """A short human form of a number (``%g`` with 6 significant digits)."""
    return f"{x:.6g}"
