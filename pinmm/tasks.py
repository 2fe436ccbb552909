"""End-effector tasks and the two-link arm's inverse kinematics.

A task gives the desired end-effector position, velocity and acceleration in {S} at time t.
:class:`StraightLine` is the paper's line Y = alpha X + beta travelled at constant speed v_f
(Eqs. 22-23): X(t) = v_f t cos(atan alpha).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import as_scalar
from .errors import InputError, ReachError, SingularityError
from .params import Params

__all__ = ["StraightLine", "example_task", "arm_inverse_kinematics", "SINGULARITY_TOL"]

#: A target closer than this [m] to full stretch (l1 + l2) or full fold (|l1 - l2|) is singular.
SINGULARITY_TOL = 1e-6


@dataclass(frozen=True)
class StraightLine:
    """The end effector travels the line Y = alpha X + beta in {S} at constant speed v_f.

    Args:
        alpha: slope of the line [m/m].
        beta: intercept [m] (Y at X = 0).
        v_f: speed along the line [m/s]; None means the parameters' ``v_f`` (resolved by
            :func:`pinmm.simulate`, or Table I's 0.3 m/s in :meth:`desired`).
        name: a label for plots and reports.

    >>> line = StraightLine(0.0, 1.2, v_f=0.3)
    >>> pos, vel, acc = line.desired(2.0)
    >>> pos.tolist(), vel.tolist(), acc.tolist()
    ([0.6, 1.2], [0.3, 0.0], [0.0, 0.0])
    """

    alpha: float
    beta: float
    v_f: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", as_scalar(self.alpha, "alpha"))
        object.__setattr__(self, "beta", as_scalar(self.beta, "beta"))
        if self.v_f is not None:
            v_f = as_scalar(self.v_f, "v_f")
            if v_f < 0:
                raise InputError(f"v_f = {v_f} [m/s] is invalid: must be >= 0")
            object.__setattr__(self, "v_f", v_f)

    def with_speed(self, v_f: float) -> "StraightLine":
        """The same line travelled at ``v_f`` [m/s]."""
        return StraightLine(self.alpha, self.beta, v_f, self.name)

    def resolved(self, params: Params) -> "StraightLine":
        """This line with ``v_f`` filled from ``params`` if it was None."""
        return self if self.v_f is not None else self.with_speed(params.v_f)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector along the line in {S}: (cos phi, sin phi), phi = atan(alpha)."""
        phi = math.atan(self.alpha)
        return np.array([math.cos(phi), math.sin(phi)])

    def desired(self, t: float):
        """Desired (position [m], velocity [m/s], acceleration [m/s^2]) in {S} at time t [s],
        each an array (X, Y)."""
        t = as_scalar(t, "t")
        v_f = self.v_f if self.v_f is not None else Params().v_f
        phi = math.atan(self.alpha)
        c, s = math.cos(phi), math.sin(phi)
        X = v_f * t * c
        return (np.array([X, self.alpha * X + self.beta]), np.array([v_f * c, v_f * s]),
                np.zeros(2))

    def describe(self) -> str:
        """e.g. 'Y = 0.35 X + 0.4 m at v_f = 0.3 m/s'."""
        v = "params.v_f" if self.v_f is None else f"{self.v_f:g} m/s"
        return f"Y = {self.alpha:g} X + {self.beta:g} m at v_f = {v}"


def example_task(number: int) -> StraightLine:
    """The paper's Example 1 (alpha = 0, beta = 1.2 m) or Example 2 (alpha = 0.35,
    beta = 0.40 m); v_f from the parameters."""
    if number == 1:
        return StraightLine(0.0, 1.2, name="Example 1")
    if number == 2:
        return StraightLine(0.35, 0.40, name="Example 2")
    raise InputError(f"example number must be 1 or 2, got {number!r}")


def arm_inverse_kinematics(params: Params, x: float, y: float, psi: float, target,
                           elbow: int = 1, t: float | None = None) -> tuple[float, float]:
    """Joint angles (theta1, theta2) [rad] that put the end effector at ``target`` (X, Y) [m] in
    {S}, with the vehicle CoM at (x, y) [m] and pitch psi [rad].

    Args:
        elbow: +1 for theta2 > 0 (default), -1 for theta2 < 0.
        t: the time [s], only used in error messages.

    Raises:
        ReachError: the target is farther than l1 + l2 or closer than |l1 - l2| from {0}.
        SingularityError: the target is within ``SINGULARITY_TOL`` of those limits.
    """
    p = params
    if not isinstance(p, Params):
        raise InputError(f"params must be a pinmm.Params, got {p!r}")
    if isinstance(elbow, bool) or not isinstance(elbow, (int, np.integer)) or elbow not in (1, -1):
        raise InputError(f"elbow = {elbow!r} is invalid: must be +1 (theta2 > 0) or -1")
    try:
        tx, ty = (float(v) for v in target)
    except (TypeError, ValueError):
        raise InputError(f"target must be a point (X, Y) [m] in {{S}}, got {target!r}") from None
    x, y, psi = as_scalar(x, "x"), as_scalar(y, "y"), as_scalar(psi, "psi")
    if not (math.isfinite(tx) and math.isfinite(ty)):
        raise InputError(f"target must be finite, got ({tx}, {ty})")
    target = (tx, ty)
    cp, sp = math.cos(psi), math.sin(psi)
    # arm base {0} in {S}, and the target in {0}
    bx = x + cp * p.c - sp * p.e
    by = y + sp * p.c + cp * p.e
    dx, dy = float(target[0]) - bx, float(target[1]) - by
    rx, ry = cp * dx + sp * dy, -sp * dx + cp * dy
    d = math.hypot(rx, ry)
    outer, inner = p.l1 + p.l2, abs(p.l1 - p.l2)
    when = f" at t = {t:.6g} s" if t is not None else ""
    if not (inner <= d <= outer):
        raise ReachError(
            f"end-effector target ({float(target[0]):.6g}, {float(target[1]):.6g}) m{when} is at "
            f"distance {d:.6g} m from the arm base, outside the reach [{inner:.6g}, {outer:.6g}] m "
            "(|l1 - l2|, l1 + l2)")
    if d > outer - SINGULARITY_TOL or d < inner + SINGULARITY_TOL:
        raise SingularityError(
            f"end-effector target{when} is at distance {d:.9g} m from the arm base, within "
            f"{SINGULARITY_TOL:g} m of the {'full stretch' if d > outer - SINGULARITY_TOL else 'fold'}"
            f" limit {outer if d > outer - SINGULARITY_TOL else inner:.9g} m: the arm is singular")
    c2 = (d * d - p.l1 * p.l1 - p.l2 * p.l2) / (2.0 * p.l1 * p.l2)
    c2 = min(1.0, max(-1.0, c2))
    th2 = math.copysign(math.acos(c2), elbow)
    th1 = math.atan2(ry, rx) - math.atan2(p.l2 * math.sin(th2), p.l1 + p.l2 * c2)
    return th1, th2
