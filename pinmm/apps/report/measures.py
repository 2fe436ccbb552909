"""Measures the report takes of signals and curves: natural frequencies of the vehicle alone,
windowed amplitudes, the oscillatory part of a drifting signal, crossover speeds, interior
peaks, relative changes, windowed extremes and the reach margin of the end-effector target.
Public: the tests and users recompute the report's numbers with them."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ...errors import InputError
from ...kinematics import reach_limits
from ...params import Params
from ...studies import amplitude

__all__ = ["vehicle_natural_frequencies", "critical_speeds", "window_amplitude", "oscillation", "crossovers",
           "crossover_brackets", "refined_crossovers", "grid_decimals",
           "local_peaks", "largest_sample", "change_percent", "extreme", "reach_margin"]


def vehicle_natural_frequencies(params: Params) -> np.ndarray:
    """Undamped natural frequencies [Hz] of the vehicle alone with ``params`` (heave and
    pitch, small angles):
    the square roots of the eigenvalues of M^-1 K with M = diag(m_B, I_G) and
    K = [[k1 + k2, -k1 b + k2 (a - b)], [., k1 b^2 + k2 (a - b)^2]], over 2 pi; ascending."""
    p = params
    M = np.diag([p.m_B, p.I_G])
    kc = -p.k1 * p.b + p.k2 * (p.a - p.b)
    K = np.array([[p.k1 + p.k2, kc], [kc, p.k1 * p.b ** 2 + p.k2 * (p.a - p.b) ** 2]])
    lam = np.linalg.eigvals(np.linalg.solve(M, K)).real
    return np.sort(np.sqrt(np.abs(lam))) / (2.0 * math.pi)


def critical_speeds(params: Params) -> list[float]:
    """The speeds v = f lambda [m/s] at which the road (wavelength lambda of ``params``)
    excites the vehicle alone with ``params`` at its natural frequencies f [Hz]
    (:func:`vehicle_natural_frequencies`)."""
    return (vehicle_natural_frequencies(params) * params.wavelength).tolist()


def window_amplitude(signal, t, start: float, end: float) -> float:
    """Half peak-to-peak of ``signal`` over the samples with start <= t <= end [s] (any unit);
    NaN if the window holds fewer than 3 samples, lies outside the record or contains NaN."""
    s, t = np.asarray(signal, dtype=float), np.asarray(t, dtype=float)
    m = (t >= start - 1e-9) & (t <= end + 1e-9)
    if m.sum() < 3 or t[-1] < end - 1e-9 or t[0] > start + 1e-9 or not np.all(np.isfinite(s[m])):
        return math.nan
    tw = t[m]
    return amplitude(s[m], tw, tw[-1] - tw[0])


def oscillation(signal, t, period: float) -> np.ndarray:
    """``signal`` (sampled at times ``t`` [s]) minus its centred moving mean over one
    ``period`` [s] (trapezoidal weights
    over an even number of samples, uniform sampling assumed): the oscillatory part, with a
    slow drift removed. NaN within half a period of either end of the record."""
    s, t = np.asarray(signal, dtype=float), np.asarray(t, dtype=float)
    out = np.full(s.shape, math.nan)
    if s.size < 3 or not (period > 0 and math.isfinite(period)):
        return out
    dt = (t[-1] - t[0]) / (t.size - 1)
    n = 2 * int(round(period / (2.0 * dt)))
    if n < 2 or n >= s.size:
        return out
    k = np.full(n + 1, 1.0 / n)
    k[0] = k[-1] = 0.5 / n
    h = n // 2
    out[h:s.size - h] = s[h:s.size - h] - np.convolve(s, k, mode="valid")
    return out


def crossover_brackets(speeds, with_amp, without_amp) -> list[tuple[float, float, str]]:
    """The grid intervals (v0, v1, direction) [m/s] of ``speeds`` over which the difference
    d = ``with_amp`` - ``without_amp`` of two amplitude curves (one value per speed, NaN
    samples skipped) changes sign between neighbouring speeds; direction "higher below" when
    d goes from + to - with increasing speed, "lower below" when it goes from - to +."""
    v = np.asarray(speeds, dtype=float)
    d = np.asarray(with_amp, dtype=float) - np.asarray(without_amp, dtype=float)
    ok = np.isfinite(d) & np.isfinite(v)
    v, d = v[ok], d[ok]
    return [(float(v[i]), float(v[i + 1]), "higher below" if d[i] > 0 else "lower below")
            for i in range(v.size - 1) if d[i] * d[i + 1] < 0.0]


def crossovers(speeds, with_amp, without_amp) -> list[tuple[float, str]]:
    """``speeds`` [m/s] where the with- and without-interaction amplitude curves ``with_amp``
    and ``without_amp`` (one value per speed) cross, by linear
    interpolation of their difference d = with - without between neighbouring speeds (NaN
    samples are skipped). Each entry is (speed, "higher below") when d goes from + to - with
    increasing speed, or (speed, "lower below") when it goes from - to +."""
    v = np.asarray(speeds, dtype=float)
    d = np.asarray(with_amp, dtype=float) - np.asarray(without_amp, dtype=float)
    ok = np.isfinite(d) & np.isfinite(v)
    v, d = v[ok], d[ok]
    out = []
    for i in range(v.size - 1):
        d0, d1 = d[i], d[i + 1]
        if d0 * d1 < 0.0:
            vc = v[i] - d0 * (v[i + 1] - v[i]) / (d1 - d0)
            out.append((float(vc), "higher below" if d0 > 0 else "lower below"))
    return out


def refined_crossovers(brackets, difference, xtol: float = 1e-9) -> list[tuple[float, str]]:
    """The crossovers of :func:`crossover_brackets`'s ``brackets`` root-found: (speed [m/s],
    direction) where ``difference(v)`` (with minus without at the speed v [m/s], any unit;
    e.g. of the linear model, which is cheap to evaluate anywhere) is zero within the
    bracket, by Brent's method to ``xtol`` [m/s]. InputError when ``difference`` does not
    change sign over a bracket (it is not the function the brackets came from)."""
    out = []
    for v0, v1, direction in brackets:
        d0, d1 = float(difference(v0)), float(difference(v1))
        if not d0 * d1 < 0.0:
            raise InputError(f"the difference does not change sign over [{v0:g}, {v1:g}] m/s "
                             f"({d0:g}, {d1:g}): not the curves of the bracket")
        out.append((float(brentq(difference, v0, v1, xtol=xtol)), direction))
    return out


def grid_decimals(speeds) -> int:
    """Decimals [-] that a speed interpolated on the grid ``speeds`` [m/s] deserves: those of
    its largest step (0.05 m/s -> 2), at least 0."""
    v = np.sort(np.asarray(speeds, dtype=float).ravel())
    step = float(np.max(np.diff(v))) if v.size > 1 else 0.0
    return max(0, -math.floor(math.log10(step))) if step > 0 else 0


def local_peaks(speeds, amp) -> list[tuple[float, float]]:
    """Interior local maxima of an amplitude curve ``amp`` over ``speeds`` as (speed [m/s],
    amplitude), highest first.

    A peak is a sample larger than its lower-speed neighbour and not smaller than its
    higher-speed one, so it needs a neighbour on both sides: an end of the speed range is never
    a peak (the curve may still rise beyond it), and a curve without an interior maximum (a
    monotone one, or any curve of two speeds) has no peak: the list is empty (see
    :func:`largest_sample`). Each peak is refined by the parabola through the maximum sample
    and its two neighbours (uniform spacing or not). NaN samples are skipped."""
    v, a = np.asarray(speeds, dtype=float), np.asarray(amp, dtype=float)
    ok = np.isfinite(a)
    v, a = v[ok], a[ok]
    peaks = []
    for i in range(1, a.size - 1):
        if a[i] > a[i - 1] and a[i] >= a[i + 1]:
            x0, x2 = v[i - 1] - v[i], v[i + 1] - v[i]
            y0, y1, y2 = a[i - 1], a[i], a[i + 1]
            den = x0 * x2 * (x0 - x2)
            A = (x2 * (y0 - y1) - x0 * (y2 - y1)) / den
            B = (x0 * x0 * (y2 - y1) - x2 * x2 * (y0 - y1)) / den
            if A < 0.0:
                u = -B / (2.0 * A)
                peaks.append((float(v[i] + u), float(y1 + B * u + A * u * u)))
            else:
                peaks.append((float(v[i]), float(y1)))
    return sorted(peaks, key=lambda p: -p[1])


def largest_sample(speeds, amp) -> tuple[float, float] | None:
    """(speed [m/s], amplitude) of the largest finite sample of a curve ``amp`` over
    ``speeds``, or None if there is none: what a curve without an interior peak reaches in
    the swept range."""
    v, a = np.asarray(speeds, dtype=float), np.asarray(amp, dtype=float)
    ok = np.isfinite(a)
    if not ok.any():
        return None
    i = int(np.argmax(np.where(ok, a, -np.inf)))
    return float(v[i]), float(a[i])


def change_percent(new: float, old: float) -> float:
    """100 (new - old) / old [%]; NaN when old is 0 or either value is not finite."""
    return 100.0 * (new - old) / old if old and math.isfinite(old) and math.isfinite(new) \
        else math.nan


def extreme(signal, t, kind: str, start: float = -math.inf,
            end: float = math.inf) -> tuple[float, float]:
    """(value, time [s]) of the extreme of ``signal`` over the samples with
    start <= t <= end [s]: ``kind`` "min", "max" or "max_abs" (the largest absolute value,
    returned as that absolute value). (NaN, NaN) when the window holds no finite sample."""
    if kind not in ("min", "max", "max_abs"):
        raise InputError(f"kind = {kind!r} is invalid: must be 'min', 'max' or 'max_abs'")
    s, t = np.asarray(signal, dtype=float), np.asarray(t, dtype=float)
    if kind == "max_abs":
        s = np.abs(s)
    m = (t >= start - 1e-9) & (t <= end + 1e-9) & np.isfinite(s)
    if not m.any():
        return math.nan, math.nan
    idx = np.flatnonzero(m)
    i = idx[int(np.argmin(s[idx]) if kind == "min" else np.argmax(s[idx]))]
    return float(s[i]), float(t[i])


def reach_margin(model, q, target) -> tuple[float, float]:
    """(d, margin) [m] of a target (X, Y) [m] in {S} for the configuration ``q`` (5,) of
    ``model`` (a :class:`pinmm.MobileManipulator`): d is the target's distance from the arm
    base {0} (joint 1, :meth:`MobileManipulator.frame_positions`), margin its distance to the
    nearest limit of the reach [|l1 - l2|, l1 + l2] (:func:`pinmm.kinematics.reach_limits`),
    min(l1 + l2 - d, d - |l1 - l2|): positive inside the reach, 0 on its edge (the arm
    stretched or folded), negative outside."""
    base = model.frame_positions(q)["joint1"]
    X, Y = (float(v) for v in target)
    d = math.hypot(X - float(base[0]), Y - float(base[1]))
    inner, outer = reach_limits(model.params.l1, model.params.l2)
    return d, min(outer - d, d - inner)
