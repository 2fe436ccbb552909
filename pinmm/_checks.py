"""Input validation shared by the public functions (private)."""

from __future__ import annotations

import math

import numpy as np

import contextlib
import os
from pathlib import Path

from .errors import InputError, OutputError


_F64 = np.dtype(np.float64)
_ND = np.ndarray


def vectors5(a, b, c, names: tuple[str, str, str]):
    """Validate three 5-vectors at once (the hot path of the dynamics calls).

    Fast path: float64 arrays of shape (5,) whose sum is finite (a NaN or inf anywhere makes
    the sum non-finite; a finite sum that overflows falls back to the full check)."""
    if (type(a) is _ND and type(b) is _ND and type(c) is _ND and a.dtype is _F64
            and b.dtype is _F64 and c.dtype is _F64 and a.shape == (5,) and b.shape == (5,)
            and c.shape == (5,)):
        s = sum(a.tolist()) + sum(b.tolist()) + sum(c.tolist())
        if s - s == 0.0:
            return a, b, c
    return as_vector(a, names[0], 5), as_vector(b, names[1], 5), as_vector(c, names[2], 5)


def as_vector(value, name: str, size: int) -> np.ndarray:
    """Return ``value`` as a finite float array of shape ``(size,)`` or raise InputError."""
    if type(value) is _ND and value.dtype is _F64 and value.shape == (size,):
        s = sum(value.tolist())  # fast path: NaN/inf make the sum non-finite
        if s - s == 0.0:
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


@contextlib.contextmanager
def output_path(path, what: str = "output file"):
    """Yield ``path`` as a Path (its folder created); an OSError while writing becomes an
    :class:`OutputError` naming the path."""
    try:
        p = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"{what} path = {path!r} is invalid: must be a str or os.PathLike") \
            from None
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        yield p
    except OSError as exc:
        raise OutputError(f"cannot write the {what} {str(p)!r}: {exc.strerror or exc}") from None
