"""The road protocol, the :class:`Road` base class and sums of roads.

A road is any object with ``height(X)`` [m] and ``slope(X)`` = dU/dX [m/m], vectorised over
horizontal positions X [m] in {S} (an array in gives an array of the same shape out; a scalar
gives a 0-d value). :class:`Road` adds what pinmm's own profiles share:

- ``curvature(X)`` = d^2U/dX^2 [1/m];
- ``height_slope(X)`` -> (height, slope) in one call (cheaper for some profiles);
- ``road1 + road2`` -> :class:`RoadSum` (``0 + road`` is ``road``, so ``sum([...])`` works);
- ``describe()`` -> a one-line description with units; ``to_dict()`` -> a JSON-safe dict that
  :func:`pinmm.road.road_from_dict` turns back into an equal road;
- ``extent`` -> (X_min, X_max) [m] where the profile is defined ((-inf, inf) for unbounded
  profiles) and ``require(X_lo, X_hi)``, which raises :class:`pinmm.InputError` when the
  profile does not cover [X_lo, X_hi] (a no-op for unbounded profiles);
- ``excitation(v)`` -> the highest frequency [Hz] the profile excites at speed v [m/s], with
  how it is computed and how to lower it (None for profiles without a shortest wavelength).

:func:`check_run` is the road's side of a run's checks, before anything is computed: its
highest frequency against the sampling (the one Nyquist rule, :func:`pinmm._checks.check_resolved`)
and the wheels' travel against a bounded profile's extent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._checks import check_resolved
from ..errors import InputError, ParameterError
from ._validate import fmt, positions

__all__ = ["Road", "RoadSum", "check_road", "check_run"]


#: Relative slack [-] at the ends of a bounded profile: positions within EXTENT_SLACK
#: max(1 m, |end|) of an end (rounding of x = v t) count as the end itself.
EXTENT_SLACK = 1e-12

class Road:
    """Base class of pinmm's road profiles U(X) [m] over X [m] in {S}.

    Subclasses are frozen dataclasses (hashable, comparable, picklable for process pools)
    and implement ``height``, ``slope``, ``curvature``, ``describe`` and ``to_dict``.
    """

    __slots__ = ()

    #: the ``"type"`` key of :meth:`to_dict` (set by each subclass)
    kind: str = ""

    def height(self, X):
        """Ground height U(X) [m] at horizontal positions X [m] in {S}."""
        raise NotImplementedError(f"{type(self).__name__} does not define height(X)")

    def slope(self, X):
        """dU/dX [m/m] at X [m] in {S}; the wheel input rate is dU/dt = slope * dX/dt."""
        raise NotImplementedError(f"{type(self).__name__} does not define slope(X)")

    def curvature(self, X):
        """d^2U/dX^2 [1/m] at X [m] in {S}."""
        raise NotImplementedError(f"{type(self).__name__} does not define curvature(X)")

    def height_slope(self, X):
        """(U(X) [m], dU/dX(X) [m/m]) at X [m] in {S} in one call."""
        return self.height(X), self.slope(X)

    # -- domain --------------------------------------------------------------------------
    @property
    def extent(self) -> tuple[float, float]:
        """(X_min, X_max) [m] in {S} where the profile is defined; (-inf, inf) here."""
        return (-math.inf, math.inf)

    def require(self, X_lo, X_hi) -> None:
        """Raise :class:`pinmm.InputError` unless the profile covers [X_lo, X_hi] [m] in {S}
        (the wheel positions of a whole run); the message gives the distance the run needs
        and the distance the profile has."""
        lo, hi = _interval(X_lo, X_hi)
        a, b = self.extent
        slack = EXTENT_SLACK * max(1.0, abs(a) if math.isfinite(a) else 0.0,
                                   abs(b) if math.isfinite(b) else 0.0)
        if lo < a - slack or hi > b + slack:
            raise InputError(
                f"the run needs the road over X = [{fmt(lo)}, {fmt(hi)}] m (a distance of "
                f"{fmt(hi - lo)} m) but {self.describe()} covers X = [{fmt(a)}, {fmt(b)}] m "
                f"(a distance of {fmt(b - a)} m)")

    def excitation(self, v: float):
        """The highest frequency [Hz] the profile excites at the speed ``v`` [m/s], as
        (f [Hz], how it is computed, how to lower it), e.g. (1000.0, "v / wavelength = 0.3 /
        0.0003", "a longer wavelength"); None for a profile without a shortest wavelength
        (flat, measured, bumps and ramps).

        Args:
            v: the forward speed [m/s] (>= 0).
        """
        return None

    # -- description ---------------------------------------------------------------------
    def describe(self) -> str:
        """One line describing the profile, with units."""
        return repr(self)

    def to_dict(self) -> dict:
        """A JSON-safe dict (``"type"`` plus the constructor's arguments) that
        :func:`pinmm.road.road_from_dict` turns back into an equal road."""
        raise NotImplementedError(f"{type(self).__name__} does not define to_dict()")

    # -- algebra -------------------------------------------------------------------------
    def __add__(self, other):
        if isinstance(other, Road):
            return RoadSum((self, other))
        if _is_zero(other):
            return self
        return NotImplemented

    def __radd__(self, other):
        if isinstance(other, Road):
            return RoadSum((other, self))
        if _is_zero(other):
            return self
        return NotImplemented


def _is_zero(x) -> bool:
    """True for the int/float 0 that ``sum()`` starts from."""
    return (isinstance(x, (int, float)) and not isinstance(x, bool) and x == 0)


def _interval(X_lo, X_hi) -> tuple[float, float]:
    out = []
    for name, v in (("X_lo", X_lo), ("X_hi", X_hi)):
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{name} = {v!r} [m] is invalid: must be a finite number") from None
        if not math.isfinite(f):
            raise InputError(f"{name} = {f!r} [m] is invalid: must be finite")
        out.append(f)
    if out[0] > out[1]:
        raise InputError(f"X_lo = {out[0]!r} m must be <= X_hi = {out[1]!r} m")
    return out[0], out[1]


@dataclass(frozen=True)
class RoadSum(Road):
    """U(X) = sum of the parts' heights [m] (slope and curvature likewise), X [m] in {S}.

    Args:
        parts: the roads (:class:`Road` instances, at least one); nested sums are flattened.
    The sum is defined where every part is: ``extent`` is the intersection of the parts'
    extents, and ``require`` asks every part.
    """

    parts: tuple

    kind = "sum"

    def __post_init__(self) -> None:
        try:
            parts = tuple(self.parts)
        except TypeError:
            raise ParameterError(f"parts = {self.parts!r} is invalid: must be a sequence of "
                                 f"pinmm roads") from None
        flat = []
        for i, p in enumerate(parts):
            if isinstance(p, RoadSum):
                flat.extend(p.parts)
            elif isinstance(p, Road):
                flat.append(p)
            else:
                raise ParameterError(f"parts[{i}] = {p!r} is invalid: must be a pinmm road "
                                     f"(a pinmm.road.Road)")
        if not flat:
            raise ParameterError("parts = () is invalid: a road sum needs at least one road")
        object.__setattr__(self, "parts", tuple(flat))
        lo, hi = self.extent
        if lo > hi:
            raise ParameterError(
                f"the parts of a road sum must overlap: their extents have an empty "
                f"intersection [{fmt(lo)}, {fmt(hi)}] m ("
                + "; ".join(f"{p.describe()}: [{fmt(p.extent[0])}, {fmt(p.extent[1])}] m"
                            for p in flat if p.extent != (-math.inf, math.inf)) + ")")

    def height(self, X):
        """Sum of the parts' heights [m] at X [m] in {S}."""
        X = positions(X)
        out = self.parts[0].height(X)
        for p in self.parts[1:]:
            out = out + p.height(X)
        return out

    def slope(self, X):
        """Sum of the parts' slopes [m/m] at X [m] in {S}."""
        X = positions(X)
        out = self.parts[0].slope(X)
        for p in self.parts[1:]:
            out = out + p.slope(X)
        return out

    def curvature(self, X):
        """Sum of the parts' curvatures [1/m] at X [m] in {S}."""
        X = positions(X)
        out = self.parts[0].curvature(X)
        for p in self.parts[1:]:
            out = out + p.curvature(X)
        return out

    def height_slope(self, X):
        """(height [m], slope [m/m]) of the sum at X [m] in {S}."""
        X = positions(X)
        U, S = self.parts[0].height_slope(X)
        for p in self.parts[1:]:
            u, s = p.height_slope(X)
            U, S = U + u, S + s
        return U, S

    @property
    def extent(self) -> tuple[float, float]:
        """The intersection of the parts' extents (X_min, X_max) [m]."""
        lo = max(p.extent[0] for p in self.parts)
        hi = min(p.extent[1] for p in self.parts)
        return (lo, hi)

    def require(self, X_lo, X_hi) -> None:
        """Ask every part to cover [X_lo, X_hi] [m] (InputError from the first that does not)."""
        _interval(X_lo, X_hi)
        for p in self.parts:
            p.require(X_lo, X_hi)

    def excitation(self, v: float):
        """The highest of the parts' :meth:`Road.excitation` at the speed ``v`` [m/s] (None
        when no part has one).

        Args:
            v: the forward speed [m/s] (>= 0).
        """
        found = [e for e in (p.excitation(v) for p in self.parts) if e is not None]
        return max(found, key=lambda e: e[0]) if found else None

    def describe(self) -> str:
        """The parts' descriptions joined by ' + '."""
        return " + ".join(f"({p.describe()})" for p in self.parts)

    def to_dict(self) -> dict:
        """{"type": "sum", "parts": [each part's to_dict()]}."""
        return {"type": self.kind, "parts": [p.to_dict() for p in self.parts]}


def check_road(road):
    """Return ``road`` if it has callable ``height(X)`` and ``slope(X)`` returning finite
    numbers, one per position; else raise :class:`pinmm.ParameterError` saying what is
    missing. The probe positions are X = [0, 1] m, or the ends of ``road.extent`` [m] when the
    road has a finite extent (e.g. a measured profile)."""
    for name in ("height", "slope"):
        if not callable(getattr(road, name, None)):
            raise ParameterError(f"road must have a callable {name}(X) [m -> m, m/m] (like "
                                 f"pinmm.HarmonicRoad), got {road!r}")
    X = np.array([0.0, 1.0])
    if isinstance(road, Road):
        lo, hi = road.extent
        if lo > hi:
            raise ParameterError(f"road {road.describe()} is defined nowhere: its extent is "
                                 f"[{fmt(lo)}, {fmt(hi)}] m")
        if math.isfinite(lo) or math.isfinite(hi):
            lo = lo if math.isfinite(lo) else hi - 1.0
            hi = hi if math.isfinite(hi) else lo + 1.0
            X = np.array([lo, hi])
    try:
        vals = np.asarray([road.height(X), road.slope(X)], dtype=float)
    except Exception as exc:  # noqa: BLE001 - any failure of a user's road is reported
        raise ParameterError(f"road {road!r} failed on X = {X.tolist()} m: {exc}") from None
    if vals.shape != (2, 2) or not np.all(np.isfinite(vals)):
        raise ParameterError(f"road {road!r} must return one finite height and slope per X, got "
                             f"{vals.tolist()} for X = {X.tolist()} m")
    return road


def check_run(road, params, dt: float, t_end: float) -> None:
    """Refuse, before anything is computed, a run that ``road`` cannot carry: a profile that
    excites the vehicle above the sampling's Nyquist frequency (its response would be aliased,
    and the integrator would grind through it), or a bounded profile that does not cover the
    wheels' travel (the rear wheel starts at X = -b, the front wheel ends at X = v t_end +
    a - b).

    Args:
        road: the run's road (a :class:`Road`, or any object with ``height``/``slope``; one
            with a ``wavelength`` [m] and ``U0`` [m] is taken as harmonic).
        params: the run's :class:`pinmm.Params` (v [m/s], a, b [m]).
        dt: the output sampling interval [s].
        t_end: the duration [s].

    Raises:
        InputError: the frequency, the Nyquist frequency and the largest dt; or which wheel
            leaves the profile, where and when.
    """
    v = params.v
    if isinstance(road, Road):
        exc = road.excitation(v) if v > 0 else None
    else:  # a user's road: harmonic when it says so
        wavelength = getattr(road, "wavelength", None)
        exc = None if wavelength is None or getattr(road, "U0", 1.0) == 0.0 or not v > 0 \
            else (v / wavelength, f"v / wavelength = {v:g} / {wavelength:g}",
                  "a longer wavelength")
    if exc is not None:
        f, how, fix = exc
        check_resolved(f, dt, f"the road excites the vehicle at f = {how}", fix)
    lo, hi = -params.b, v * t_end + params.a - params.b
    if not isinstance(road, Road):
        require = getattr(road, "require", None)
        if callable(require):
            require(lo, hi)
        return
    a, b = road.extent
    slack = EXTENT_SLACK * max(1.0, abs(a) if math.isfinite(a) else 0.0,
                               abs(b) if math.isfinite(b) else 0.0)
    if lo < a - slack:
        raise InputError(
            f"the rear wheel starts at X = -b = {fmt(lo)} m (the vehicle's CoM starts at X = 0 "
            f"and the rear axle is b = {fmt(params.b)} m behind it), before the start of "
            f"{road.describe()} at X = {fmt(a)} m: begin the profile at X <= {fmt(lo)} m (e.g. "
            f"shift its positions by {fmt(lo - a)} m)")
    if hi > b + slack:
        t_max = (b - params.a + params.b) / v if v > 0 else math.nan
        raise InputError(
            f"the front wheel reaches X = v t_end + a - b = {fmt(hi)} m at t_end = "
            f"{fmt(t_end)} s, beyond the end of {road.describe()} at X = {fmt(b)} m: "
            + (f"shorten t_end to <= {fmt(t_max)} s or " if t_max > 0 else "")
            + "lengthen the profile")
