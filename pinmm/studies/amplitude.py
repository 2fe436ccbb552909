"""The steady-state amplitude of a sampled signal: half its peak-to-peak value in a window."""

from __future__ import annotations

import numpy as np

from .._checks import as_scalar
from ..errors import InputError

__all__ = ["amplitude"]


def _refine(t: np.ndarray, s: np.ndarray, i: int) -> float:
    """Extreme value of the parabola through samples i-1, i, i+1 (the sample itself at an end)."""
    if i <= 0 or i >= s.size - 1:
        return float(s[i])
    y0, y1, y2 = s[i - 1], s[i], s[i + 1]
    h0, h1 = t[i] - t[i - 1], t[i + 1] - t[i]
    # parabola through (-h0, y0), (0, y1), (h1, y2): y = y1 + B u + A u^2
    A = (h0 * (y2 - y1) + h1 * (y0 - y1)) / (h0 * h1 * (h0 + h1))
    B = ((y2 - y1) / h1 - A * h1)
    if A == 0.0:
        return float(y1)
    u = -B / (2 * A)
    if not -h0 <= u <= h1:  # not a true interior extreme: keep the sample
        return float(y1)
    return float(y1 + B * u + A * u * u)


def amplitude(signal, t, window: float) -> float:
    """Half the peak-to-peak value of ``signal`` over the last ``window`` seconds of ``t``.

    Each extreme (maximum and minimum sample in the window) is refined by the parabola through
    it and its two neighbours, so that the sampling grid does not bias the amplitude (the error
    is of order (omega dt)^4 instead of (omega dt)^2).

    Args:
        signal: samples (N,) [any unit; the amplitude has the same unit].
        t: sample times (N,) [s], increasing.
        window: length of the steady-state window [s], 0 < window <= t[-1] - t[0].

    >>> import numpy as np
    >>> t = np.arange(0, 10.001, 0.01)
    >>> round(amplitude(0.5 + 2.0 * np.sin(2 * np.pi * 1.3 * t + 0.3), t, 5.0), 6)
    2.0
    """
    try:
        s = np.asarray(signal, dtype=float)
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError("signal and t must be arrays of numbers") from None
    if s.ndim != 1 or t.shape != s.shape:
        raise InputError(f"signal and t must be 1-D arrays of equal length, got shapes "
                         f"{s.shape} and {t.shape}")
    if s.size < 3:
        raise InputError(f"signal needs at least 3 samples, got {s.size}")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(t))):
        raise InputError("signal and t must be finite")
    if not np.all(np.diff(t) > 0):
        i = int(np.argmax(~(np.diff(t) > 0)))
        raise InputError(f"t must be strictly increasing, but t[{i + 1}] = {t[i + 1]} <= "
                         f"t[{i}] = {t[i]}")
    window = as_scalar(window, "window")
    span = t[-1] - t[0]
    if not 0 < window <= span + 1e-12:
        raise InputError(f"window = {window} s is invalid: must lie in (0, {span:g}] s "
                         "(the length of the record)")
    start = int(np.searchsorted(t, t[-1] - window - 1e-12))
    w = s[start:]
    imax, imin = start + int(np.argmax(w)), start + int(np.argmin(w))
    return 0.5 * (_refine(t, s, imax) - _refine(t, s, imin))


