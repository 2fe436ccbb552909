"""Measured road profiles: samples (X, U) interpolated by a C2 cubic spline.

The spline is ``scipy.interpolate.CubicSpline(X, U, bc_type="not-a-knot")``: C2 everywhere,
exact for cubics, and with no end condition imposed on the slope or curvature (a "natural"
spline would force U'' = 0 at both ends, biasing the ends of a real profile). Positions outside
[X_0, X_last] are an error, never an extrapolation.

CSV format (:meth:`MeasuredRoad.from_csv`): one sample per line, two numbers ``X,U`` in metres
(X horizontal in {S}, U the ground height), separated by a comma (spaces or tabs also work);
an optional first header line that is not two numbers (e.g. ``X [m],U [m]``), blank lines and
lines starting with ``#`` are skipped. X must be strictly increasing. A file larger than
``max_bytes`` (default :data:`MAX_PROFILE_BYTES`) or of more than ``max_samples`` samples
(default :data:`MAX_PROFILE_SAMPLES`) is refused before it is read or parsed further (on the
command line: ``csv:<path>:max_bytes=N:max_samples=N``).
"""

from __future__ import annotations

import io
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from .._checks import check_size
from ..errors import InputError, OutputError, ParameterError
from ._validate import fmt, positions
from .base import EXTENT_SLACK, Road

__all__ = ["MeasuredRoad", "MIN_SAMPLES", "MAX_PROFILE_BYTES", "MAX_PROFILE_SAMPLES"]

#: Fewest samples a measured profile may have (a not-a-knot cubic spline needs 4).
MIN_SAMPLES = 4
#: Default limit on the size of a profile file (``max_bytes`` of :meth:`MeasuredRoad.from_csv`)
#: [bytes].
MAX_PROFILE_BYTES = 100_000_000
#: Default limit on the samples of a profile file (``max_samples``).
MAX_PROFILE_SAMPLES = 1_000_000
#: Peak memory per sample while a profile is parsed and its spline built [bytes].
BYTES_PER_PROFILE_SAMPLE = 300

_SEP = re.compile(r"[,;\s]+")


@dataclass(frozen=True, repr=False)
class MeasuredRoad(Road):
    """A measured profile: samples (X_i, U_i) [m] in {S}, interpolated by a C2 cubic spline.

    Args:
        X: sample positions [m], strictly increasing, finite, at least 4.
        U: ground heights [m] at X, finite, as many as X.
    Both are stored as tuples of floats (so the road compares, hashes and pickles by value).

    Raises:
        ParameterError: fewer than 4 samples, unequal lengths, a non-finite value, or X not
            strictly increasing (the message gives the offending index).
        InputError (from ``height``/``slope``/``curvature``): a position outside
            ``extent`` (the message gives the position and the range).
    """

    X: tuple
    U: tuple

    kind = "measured"

    def __post_init__(self) -> None:
        X = _samples("X", self.X)
        U = _samples("U", self.U)
        if X.size != U.size:
            raise ParameterError(f"X and U must have as many samples, got {X.size} X and "
                                 f"{U.size} U")
        if X.size < MIN_SAMPLES:
            raise ParameterError(f"a measured road needs at least {MIN_SAMPLES} samples (X, U), "
                                 f"got {X.size}")
        d = np.diff(X)
        bad = np.flatnonzero(d <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            what = "duplicates" if d[i - 1] == 0 else "is smaller than"
            raise ParameterError(
                f"X must be strictly increasing: X[{i}] = {float(X[i])!r} m {what} X[{i - 1}] = "
                f"{float(X[i - 1])!r} m (sort the samples and drop duplicates)")
        object.__setattr__(self, "X", tuple(X.tolist()))
        object.__setattr__(self, "U", tuple(U.tolist()))
        spline = CubicSpline(X, U, bc_type="not-a-knot", extrapolate=False)
        object.__setattr__(self, "_spline", spline)
        object.__setattr__(self, "_d1", spline.derivative(1))
        object.__setattr__(self, "_d2", spline.derivative(2))
        object.__setattr__(self, "_lo", float(X[0]))
        object.__setattr__(self, "_hi", float(X[-1]))

    def __reduce__(self):
        # pickle the samples only; the spline is rebuilt
        return (type(self), (self.X, self.U))

    @classmethod
    def from_csv(cls, path, max_bytes: int = MAX_PROFILE_BYTES,
                 max_samples: int = MAX_PROFILE_SAMPLES) -> "MeasuredRoad":
        """Read a profile from a CSV file of ``X,U`` lines [m] (format in the module
        docstring).

        Args:
            path: the CSV file (str or os.PathLike).
            max_bytes: refuse a file larger than this [bytes] before reading it (a device or
                pipe is read up to this size, then refused).
            max_samples: refuse a profile of more samples than this, as soon as the parsing
                reaches it.

        Raises:
            InputError: a missing/unreadable file, a file over the limits (with its size and
                the option that raises the limit), a malformed line (naming the path and
                line number).
            ParameterError: bad samples.
        """
        try:
            p = Path(os.fspath(path))
        except TypeError:
            raise InputError(f"path = {path!r} is invalid: must be a str or os.PathLike") \
                from None
        text = _read_text(p, max_bytes)
        X, U = [], []
        first = True
        for lineno, line in enumerate(io.StringIO(text), start=1):
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            fields = [f for f in _SEP.split(s) if f]
            try:
                if len(fields) != 2:
                    raise ValueError
                x, u = float(fields[0]), float(fields[1])
            except ValueError:
                if first:  # a header line
                    first = False
                    continue
                raise InputError(f"{str(p)!r} line {lineno}: expected two numbers 'X,U' [m], "
                                 f"got {line!r}") from None
            first = False
            X.append(x)
            U.append(u)
            if len(X) > max_samples:
                check_size(len(X), max_samples, "samples", limit_name="max_samples",
                           cli="csv:<path>:max_samples=N",
                           subject=f"the road profile file {str(p)!r}",
                           detail=f"at least, by line {lineno}",
                           bytes_each=BYTES_PER_PROFILE_SAMPLE)
        if not X:
            raise InputError(f"{str(p)!r} holds no samples: expected lines of two numbers "
                             f"'X,U' [m]")
        try:
            return cls(tuple(X), tuple(U))
        except ParameterError as exc:
            raise ParameterError(f"{str(p)!r}: {exc}") from None

    def to_csv(self, path) -> None:
        """Write the samples as ``X [m],U [m]`` header plus one ``X,U`` line per sample
        (repr precision: :meth:`from_csv` reads back an equal road).

        Args:
            path: the CSV file to write (str or os.PathLike).

        Raises:
            OutputError: the file cannot be written.
        """
        lines = ["X [m],U [m]"] + [f"{x!r},{u!r}" for x, u in zip(self.X, self.U)]
        try:
            Path(os.fspath(path)).write_text("\n".join(lines) + "\n", encoding="utf-8")
        except OSError as exc:
            raise OutputError(f"cannot write the road profile {str(path)!r}: {exc}") from None

    # -- domain --------------------------------------------------------------------------
    @property
    def extent(self) -> tuple[float, float]:
        """(X_min, X_max) [m]: the first and last sample positions."""
        return (self._lo, self._hi)

    def _inside(self, X) -> np.ndarray:
        X = positions(X)
        lo, hi = self._lo, self._hi
        if X.size and (X.min() < lo or X.max() > hi):
            slack = EXTENT_SLACK * max(1.0, abs(lo), abs(hi))
            out = X[(X < lo - slack) | (X > hi + slack)].ravel()
            if out.size:
                raise InputError(
                    f"X = {float(out[0])!r} m is outside the measured road profile, which covers "
                    f"X = [{fmt(lo)}, {fmt(hi)}] m (no extrapolation)")
            X = np.clip(X, lo, hi)  # rounding-level overshoot of an end: the end itself
        return X

    # -- profile -------------------------------------------------------------------------
    def height(self, X):
        """U(X) [m] at X [m] in {S} (InputError outside ``extent``)."""
        return self._spline(self._inside(X))

    def slope(self, X):
        """dU/dX [m/m] at X [m] in {S} (InputError outside ``extent``)."""
        return self._d1(self._inside(X))

    def curvature(self, X):
        """d^2U/dX^2 [1/m] at X [m] in {S}; continuous (C2 spline), piecewise linear."""
        return self._d2(self._inside(X))

    def height_slope(self, X):
        """(U [m], dU/dX [m/m]) at X [m] in {S}."""
        X = self._inside(X)
        return self._spline(X), self._d1(X)

    def describe(self) -> str:
        """E.g. 'measured road profile, 1001 samples over X = [0, 100] m (cubic spline)'."""
        return (f"measured road profile, {len(self.X)} samples over X = [{fmt(self._lo)}, "
                f"{fmt(self._hi)}] m (C2 cubic spline), U in [{fmt(min(self.U))}, "
                f"{fmt(max(self.U))}] m")

    def __repr__(self) -> str:
        return (f"MeasuredRoad(<{len(self.X)} samples, X = [{fmt(self._lo)}, {fmt(self._hi)}] "
                f"m>)")

    def to_dict(self) -> dict:
        """{"type": "measured", "X": [m], "U": [m]} (all the samples)."""
        return {"type": self.kind, "X": list(self.X), "U": list(self.U)}


def _read_text(p: Path, max_bytes: int) -> str:
    """The UTF-8 text of the file ``p``, refused before it is read when it is larger than
    ``max_bytes`` (a device or pipe, whose size is unknown, is read up to the limit)."""
    what = f"the road profile file {str(p)!r}"

    def refuse(size: float, detail: str = "") -> None:
        check_size(size, max_bytes, "bytes", limit_name="max_bytes",
                   cli="csv:<path>:max_bytes=N", subject=what, detail=detail)

    refuse(0)  # checks max_bytes itself
    try:
        with p.open("rb") as fh:
            st = os.fstat(fh.fileno())
            if stat.S_ISDIR(st.st_mode):
                raise InputError(f"cannot read {what}: it is a folder, not a file")
            if stat.S_ISREG(st.st_mode):
                refuse(st.st_size)
            data = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise InputError(f"road profile file {str(p)!r} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"cannot read {what}: it is a folder, not a file") from None
    except OSError as exc:
        raise InputError(f"cannot read {what}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        refuse(len(data), "at least: it is not a regular file, read up to the limit")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"cannot read {what}: it is not UTF-8 text (byte {exc.start})") \
            from None


def _samples(name: str, values) -> np.ndarray:
    if isinstance(values, (str, bytes)):
        raise ParameterError(f"{name} must be a sequence of numbers [m], got {values!r}")
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a sequence of numbers [m], got {values!r}") \
            from None
    if arr.ndim != 1:
        raise ParameterError(f"{name} must be one-dimensional, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise ParameterError(f"{name}[{i}] = {float(arr[i])!r} m is invalid: samples must be "
                             f"finite")
    return arr
