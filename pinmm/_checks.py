"""Input validation shared by the public functions (private)."""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError


_INF = float("inf")


def as_vector(value, name: str, size: int) -> np.ndarray:
    """Return ``value`` as a finite float array of shape ``(size,)`` or raise InputError."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,):
        s = value.dot(value)  # fast path: finite and not huge -> no NaN/inf inside
        if s < _INF:
            return value
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be an array of {size} numbers, got {value!r}") from exc
    if arr.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = [i for i in range(size) if not math.isfinite(arr[i])]
        raise InputError(f"{name} must be finite, got {arr.tolist()} (non-finite at index {bad})")
    return arr


def as_scalar(value, name: str) -> float:
    """Return ``value`` as a finite float or raise InputError."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a finite number, got {value!r}") from exc
    if not math.isfinite(x):
        raise InputError(f"{name} must be finite, got {x}")
    return x
