"""Road profiles: the ground height under each wheel.

A road is any object with ``height(X)`` and ``slope(X)`` (vectorised over X [m] in {S},
returning [m] and [m/m]). :class:`HarmonicRoad` is the paper's U(X) = U0 sin(2 pi X / lambda);
:class:`HarmonicSumRoad` is a sum of harmonics (e.g. an ISO 8608 realisation); :class:`FlatRoad`
is level ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

__all__ = ["HarmonicRoad", "HarmonicSumRoad", "FlatRoad", "check_road"]


def check_road(road):
    """Return ``road`` if it has callable ``height(X)`` and ``slope(X)`` returning finite
    numbers at X = 0 [m]; else raise :class:`pinmm.ParameterError` saying what is missing."""
    for name in ("height", "slope"):
        if not callable(getattr(road, name, None)):
            raise ParameterError(f"road must have a callable {name}(X) [m -> m, m/m] (like "
                                 f"pinmm.HarmonicRoad), got {road!r}")
    try:
        vals = np.asarray([road.height(np.array([0.0, 1.0])), road.slope(np.array([0.0, 1.0]))],
                          dtype=float)
    except Exception as exc:  # noqa: BLE001 - any failure of a user's road is reported
        raise ParameterError(f"road {road!r} failed on X = [0, 1] m: {exc}") from None
    if vals.shape != (2, 2) or not np.all(np.isfinite(vals)):
        raise ParameterError(f"road {road!r} must return one finite height and slope per X, got "
                             f"{vals.tolist()} for X = [0, 1] m")
    return road


def _number(name: str, value, unit: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} [{unit}] is invalid: must be a number") from None


def _positive(name: str, value: float, unit: str) -> float:
    value = _number(name, value, unit)
    if not math.isfinite(value) or value <= 0.0:
        raise ParameterError(f"{name} = {value!r} [{unit}] is invalid: must be finite and > 0")
    return value


def _positions(X) -> np.ndarray:
    """X [m] as a float array; non-numbers and non-finite positions raise InputError."""
    from ..errors import InputError
    try:
        arr = np.asarray(X, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"X must be positions in metres (numbers), got {X!r}") from None
    if not np.all(np.isfinite(arr)):
        raise InputError(f"X must be finite positions [m], got {arr.tolist()}")
    return arr


def _finite(name: str, value: float, unit: str) -> float:
    value = _number(name, value, unit)
    if not math.isfinite(value):
        raise ParameterError(f"{name} = {value!r} [{unit}] is invalid: must be finite")
    return value


@dataclass(frozen=True)
class HarmonicRoad:
    """U(X) = U0 sin(2 pi X / wavelength + phase), X in {S} [m].

    Args:
        U0: amplitude [m] (>= 0).
        wavelength: wavelength [m] (> 0).
        phase: phase [rad].

    >>> r = HarmonicRoad(0.03, 0.3)
    >>> round(float(r.height(0.075)), 12)
    0.03
    """

    U0: float
    wavelength: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        u0 = _finite("U0", self.U0, "m")
        if u0 < 0:
            raise ParameterError(f"U0 = {u0!r} [m] is invalid: must be >= 0")
        object.__setattr__(self, "U0", u0)
        object.__setattr__(self, "wavelength", _positive("wavelength", self.wavelength, "m"))
        object.__setattr__(self, "phase", _finite("phase", self.phase, "rad"))

    @property
    def wavenumber(self) -> float:
        """2 pi / wavelength [rad/m]."""
        return 2.0 * math.pi / self.wavelength

    def height(self, X):
        """Ground height U(X) [m] at horizontal position X [m] in {S}."""
        return self.U0 * np.sin(self.wavenumber * _positions(X) + self.phase)

    def slope(self, X):
        """dU/dX [m/m] at X [m]; the wheel input rate is dU/dt = slope * dX/dt."""
        k = self.wavenumber
        return self.U0 * k * np.cos(k * _positions(X) + self.phase)

    def curvature(self, X):
        """d^2U/dX^2 [1/m] at X [m]."""
        k = self.wavenumber
        return -self.U0 * k * k * np.sin(k * _positions(X) + self.phase)


@dataclass(frozen=True)
class HarmonicSumRoad:
    """U(X) = sum_i A_i sin(2 pi X / L_i + phi_i): a sum of harmonics [m].

    Args:
        amplitudes: A_i [m] (any sign: a negative amplitude is a phase shift of pi);
        wavelengths: L_i [m] (> 0); phases: phi_i [rad].
    """

    amplitudes: tuple
    wavelengths: tuple
    phases: tuple

    def __post_init__(self) -> None:
        try:
            A = np.asarray(self.amplitudes, dtype=float).ravel()
            L = np.asarray(self.wavelengths, dtype=float).ravel()
            P = np.asarray(self.phases, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ParameterError("amplitudes [m], wavelengths [m] and phases [rad] must be "
                                 "numbers") from None
        if not (A.shape == L.shape == P.shape):
            raise ParameterError(
                f"amplitudes, wavelengths, phases must have equal lengths, got "
                f"{A.size}, {L.size}, {P.size}"
            )
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(P))):
            raise ParameterError("amplitudes and phases must be finite")
        if not np.all(np.isfinite(L)) or np.any(L <= 0):
            raise ParameterError(f"wavelengths must be finite and > 0, got {L.tolist()}")
        object.__setattr__(self, "amplitudes", tuple(A))
        object.__setattr__(self, "wavelengths", tuple(L))
        object.__setattr__(self, "phases", tuple(P))

    def _terms(self, X):
        X = _positions(X)
        A = np.asarray(self.amplitudes)
        k = 2.0 * np.pi / np.asarray(self.wavelengths)
        arg = np.multiply.outer(X, k) + np.asarray(self.phases)
        return A, k, arg

    def height(self, X):
        """Ground height [m] at X [m] in {S}."""
        A, k, arg = self._terms(X)
        return np.sum(A * np.sin(arg), axis=-1)

    def slope(self, X):
        """dU/dX [m/m] at X [m]."""
        A, k, arg = self._terms(X)
        return np.sum(A * k * np.cos(arg), axis=-1)


@dataclass(frozen=True)
class FlatRoad:
    """Level ground: U(X) = 0 [m] and dU/dX = 0 for every X [m] in {S}."""

    def height(self, X):
        """0 [m]."""
        return np.zeros_like(_positions(X))

    def slope(self, X):
        """0 [m/m]."""
        return np.zeros_like(_positions(X))
