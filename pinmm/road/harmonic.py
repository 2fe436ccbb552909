"""Harmonic road profiles: the paper's sine road, sums of sines, and level ground.

:class:`HarmonicRoad` is the paper's U(X) = U0 sin(2 pi X / lambda); :class:`HarmonicSumRoad`
is a sum of harmonics; :class:`FlatRoad` is level ground. All are unbounded (defined for every
X [m] in {S}).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ._validate import finite, fmt, positions, positive
from .base import Road, check_road

__all__ = ["HarmonicRoad", "HarmonicSumRoad", "FlatRoad", "check_road"]


@dataclass(frozen=True)
class HarmonicRoad(Road):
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

    kind = "harmonic"

    def __post_init__(self) -> None:
        u0 = finite("U0", self.U0, "m")
        if u0 < 0:
            raise ParameterError(f"U0 = {u0!r} [m] is invalid: must be >= 0")
        object.__setattr__(self, "U0", u0)
        object.__setattr__(self, "wavelength", positive("wavelength", self.wavelength, "m"))
        object.__setattr__(self, "phase", finite("phase", self.phase, "rad"))

    @property
    def wavenumber(self) -> float:
        """2 pi / wavelength [rad/m]."""
        return 2.0 * math.pi / self.wavelength

    def height(self, X):
        """Ground height U(X) [m] at horizontal position X [m] in {S}."""
        return self.U0 * np.sin(self.wavenumber * positions(X) + self.phase)

    def slope(self, X):
        """dU/dX [m/m] at X [m]; the wheel input rate is dU/dt = slope * dX/dt."""
        k = self.wavenumber
        return self.U0 * k * np.cos(k * positions(X) + self.phase)

    def curvature(self, X):
        """d^2U/dX^2 [1/m] at X [m]."""
        k = self.wavenumber
        return -self.U0 * k * k * np.sin(k * positions(X) + self.phase)

    def excitation(self, v: float):
        """(v / wavelength [Hz], how, advice) at the speed ``v`` [m/s]; None when U0 = 0 m.

        Args:
            v: the forward speed [m/s] (>= 0).
        """
        if self.U0 == 0.0:
            return None
        return (v / self.wavelength, f"v / wavelength = {v:g} / {self.wavelength:g}",
                "a longer wavelength")

    def describe(self) -> str:
        """E.g. 'harmonic road U0 = 0.03 m, wavelength = 0.3 m, phase = 0 rad'."""
        return (f"harmonic road U0 = {fmt(self.U0)} m, wavelength = {fmt(self.wavelength)} m, "
                f"phase = {fmt(self.phase)} rad")

    def to_dict(self) -> dict:
        """{"type": "harmonic", "U0": [m], "wavelength": [m], "phase": [rad]}."""
        return {"type": self.kind, "U0": self.U0, "wavelength": self.wavelength,
                "phase": self.phase}


@dataclass(frozen=True)
class HarmonicSumRoad(Road):
    """U(X) = sum_i A_i sin(2 pi X / L_i + phi_i): a sum of harmonics [m], X in {S} [m].

    Args:
        amplitudes: A_i [m] (any sign: a negative amplitude is a phase shift of pi);
        wavelengths: L_i [m] (> 0); phases: phi_i [rad]. Stored as tuples of floats.
    """

    amplitudes: tuple
    wavelengths: tuple
    phases: tuple

    kind = "harmonic_sum"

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
        object.__setattr__(self, "amplitudes", tuple(A.tolist()))
        object.__setattr__(self, "wavelengths", tuple(L.tolist()))
        object.__setattr__(self, "phases", tuple(P.tolist()))

    def _terms(self, X):
        X = positions(X)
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

    def curvature(self, X):
        """d^2U/dX^2 [1/m] at X [m]."""
        A, k, arg = self._terms(X)
        return -np.sum(A * k * k * np.sin(arg), axis=-1)

    def excitation(self, v: float):
        """(v / L_min [Hz], how, advice) at the speed ``v`` [m/s], L_min the shortest
        wavelength [m] of a harmonic with a non-zero amplitude; None when there is none.

        Args:
            v: the forward speed [m/s] (>= 0).
        """
        waves = [L for A, L in zip(self.amplitudes, self.wavelengths) if A != 0.0]
        if not waves:
            return None
        L = min(waves)
        return (v / L, f"v / (shortest wavelength) = {v:g} / {L:g}",
                "longer wavelengths")

    def describe(self) -> str:
        """E.g. 'sum of 3 harmonics, wavelengths 0.3-2 m, |amplitudes| <= 0.02 m'."""
        n = len(self.amplitudes)
        if n == 0:
            return "sum of 0 harmonics (level ground)"
        return (f"sum of {n} harmonic{'s' if n != 1 else ''}, wavelengths "
                f"{fmt(min(self.wavelengths))}-{fmt(max(self.wavelengths))} m, |amplitudes| <= "
                f"{fmt(max(abs(a) for a in self.amplitudes))} m")

    def to_dict(self) -> dict:
        """{"type": "harmonic_sum", "amplitudes": [m], "wavelengths": [m], "phases": [rad]}."""
        return {"type": self.kind, "amplitudes": list(self.amplitudes),
                "wavelengths": list(self.wavelengths), "phases": list(self.phases)}


@dataclass(frozen=True)
class FlatRoad(Road):
    """Level ground: U(X) = 0 [m] and dU/dX = 0 for every X [m] in {S}."""

    kind = "flat"

    def height(self, X):
        """0 [m] at every horizontal position X [m] in {S} (scalar or array)."""
        return np.zeros_like(positions(X))

    def slope(self, X):
        """dU/dX = 0 [m/m] at every X [m] in {S} (scalar or array)."""
        return np.zeros_like(positions(X))

    def curvature(self, X):
        """d^2U/dX^2 = 0 [1/m] at every X [m] in {S} (scalar or array)."""
        return np.zeros_like(positions(X))

    def describe(self) -> str:
        """'flat road (U = 0 m)'."""
        return "flat road (U = 0 m)"

    def to_dict(self) -> dict:
        """{"type": "flat"}."""
        return {"type": self.kind}
