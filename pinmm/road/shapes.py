"""Single road features: a half-cosine bump and a smooth ramp (step).

With s = (X - at) / length:

- :class:`Bump`: U = height (1 - cos(2 pi s)) / 2 for 0 <= s <= 1, 0 elsewhere. C1 (height
  and slope continuous; the curvature jumps by 2 pi^2 height / length^2 at both ends). Peak
  ``height`` at X = at + length / 2; max |slope| pi |height| / length. A negative height is a
  pothole.
- :class:`Ramp`: a quintic smoothstep U = height (10 s^3 - 15 s^4 + 6 s^5) for 0 <= s <= 1,
  0 before and ``height`` after. C2 (height, slope and curvature continuous); max |slope|
  15/8 |height| / length at the middle. A negative height is a step down.

The constructor's ``height`` argument is stored as the attribute ``rise`` [m], because
``height(X)`` is the road protocol's method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._validate import finite, fmt, positions, positive
from .base import Road

__all__ = ["Bump", "Ramp"]


class _Feature(Road):
    """Shared constructor, validation, repr and dict of :class:`Bump` and :class:`Ramp`."""

    __slots__ = ()

    def __init__(self, height: float, length: float, at: float = 0.0) -> None:
        object.__setattr__(self, "rise", finite("height", height, "m"))
        object.__setattr__(self, "length", positive("length", length, "m"))
        object.__setattr__(self, "at", finite("at", at, "m"))

    def _s(self, X):
        """(s, X on the feature) for positions X [m]."""
        X = positions(X)
        s = (X - self.at) / self.length
        return s, (s >= 0.0) & (s <= 1.0)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(height={self.rise!r}, length={self.length!r}, "
                f"at={self.at!r})")

    def to_dict(self) -> dict:
        """{"type": ..., "height": [m], "length": [m], "at": [m]}."""
        return {"type": self.kind, "height": self.rise, "length": self.length, "at": self.at}


@dataclass(frozen=True, init=False, repr=False)
class Bump(_Feature):
    """A half-cosine bump U = height (1 - cos(2 pi (X - at) / length)) / 2 [m] on
    [at, at + length] [m] in {S}, 0 elsewhere (C1).

    Args:
        height: peak height [m] (finite; negative for a pothole); stored as ``rise``.
        length: base length [m] (> 0).
        at: X [m] where the bump starts (default 0).

    >>> b = Bump(0.05, 0.5, at=2.0)
    >>> float(b.height(2.25)), float(b.height(1.0))
    (0.05, 0.0)
    """

    rise: float
    length: float
    at: float

    kind = "bump"

    def height(self, X):
        """U(X) [m] at X [m] in {S}."""
        s, on = self._s(X)
        return np.where(on, 0.5 * self.rise * (1.0 - np.cos(2.0 * np.pi * s)), 0.0)

    def slope(self, X):
        """dU/dX [m/m] at X [m]: pi height / length sin(2 pi s) on the bump, 0 elsewhere."""
        s, on = self._s(X)
        return np.where(on, math.pi * self.rise / self.length * np.sin(2.0 * np.pi * s), 0.0)

    def curvature(self, X):
        """d^2U/dX^2 [1/m] at X [m]: 2 pi^2 height / length^2 cos(2 pi s) on the bump (its
        ends included; the curvature jumps there), 0 elsewhere."""
        s, on = self._s(X)
        return np.where(on, 2.0 * math.pi ** 2 * self.rise / self.length ** 2
                        * np.cos(2.0 * np.pi * s), 0.0)

    def describe(self) -> str:
        """E.g. 'half-cosine bump 0.05 m high, 0.5 m long, from X = 2 m'."""
        return (f"half-cosine bump {fmt(self.rise)} m high, {fmt(self.length)} m long, from "
                f"X = {fmt(self.at)} m")


@dataclass(frozen=True, init=False, repr=False)
class Ramp(_Feature):
    """A smooth step from 0 to ``height`` [m] over [at, at + length] [m] in {S}: the quintic
    smoothstep height (10 s^3 - 15 s^4 + 6 s^5), s = (X - at) / length (C2).

    Args:
        height: total rise [m] (finite; negative for a step down); stored as ``rise``.
        length: length of the transition [m] (> 0).
        at: X [m] where the transition starts (default 0).
    """

    rise: float
    length: float
    at: float

    kind = "ramp"

    def _clip(self, X):
        s, _ = self._s(X)
        return np.clip(s, 0.0, 1.0)

    def height(self, X):
        """U(X) [m] at X [m] in {S}: 0 before, ``rise`` after the transition."""
        s = self._clip(X)
        return self.rise * s * s * s * (10.0 + s * (-15.0 + 6.0 * s))

    def slope(self, X):
        """dU/dX [m/m] at X [m]: 30 height s^2 (1 - s)^2 / length on the transition."""
        s = self._clip(X)
        return 30.0 * self.rise / self.length * (s * (1.0 - s)) ** 2

    def curvature(self, X):
        """d^2U/dX^2 [1/m] at X [m]: 60 height s (1 - s)(1 - 2 s) / length^2 (continuous)."""
        s = self._clip(X)
        return 60.0 * self.rise / self.length ** 2 * s * (1.0 - s) * (1.0 - 2.0 * s)

    def describe(self) -> str:
        """E.g. 'smooth ramp (quintic smoothstep) rising 0.05 m over 0.5 m from X = 2 m'."""
        return (f"smooth ramp (quintic smoothstep) rising {fmt(self.rise)} m over "
                f"{fmt(self.length)} m from X = {fmt(self.at)} m")
