"""The two-link arm's inverse kinematics (position level), once for all of pinmm.

The arm base {0} sits at the body point (c, e) of the vehicle frame {B}; with the vehicle CoM
at (x, y) [m] in {S} and pitch psi [rad], a target (X, Y) [m] in {S} is reached by
theta2 = +/- acos((d^2 - l1^2 - l2^2) / (2 l1 l2)) (the elbow branch) and
theta1 = atan2(r_y, r_x) - atan2(l2 sin theta2, l1 + l2 cos theta2), with (r_x, r_y) the target
in {0} and d its distance from the base. Targets farther than l1 + l2 or closer than |l1 - l2|
are out of reach; within ``SINGULARITY_TOL`` of those limits the arm is singular.
"""

from __future__ import annotations

import math

import numpy as np

from ._checks import as_scalar
from .errors import InputError, ReachError, SingularityError
from .params import Params

__all__ = ["arm_inverse_kinematics", "inverse_kinematics", "reach_limits", "target_reach",
           "arm_base", "target_in_arm_frame", "elbow_angles", "ARRAYS", "MATH_ARRAYS",
           "SINGULARITY_TOL"]

#: A target closer than this [m] to full stretch (l1 + l2) or full fold (|l1 - l2|) is singular.
SINGULARITY_TOL = 1e-6


class ARRAYS:
    """The ``xp`` namespace that runs :func:`elbow_angles` on numpy arrays (elementwise, e.g.
    the batched formulation's runs); ``math`` (the default) runs it on floats. The names are
    math's: sin, acos, atan2, copysign."""

    sin, acos, atan2, copysign = np.sin, np.arccos, np.arctan2, np.copysign


class MATH_ARRAYS:
    """The ``xp`` namespace that runs :func:`elbow_angles` on numpy arrays element by element
    with ``math``'s functions: the same bits as on floats (numpy's arccos and arctan2 may
    differ from math's in the last bit), for outputs that must equal the scalar path's (the
    sampled outputs of a run)."""

    @staticmethod
    def _map(f, *args):
        """f applied element by element to the arrays ``args`` (broadcast to the first's
        shape), as a float array."""
        return np.array([f(*v) for v in zip(*(np.broadcast_to(a, np.shape(args[0])).tolist()
                                               for a in args))], dtype=float)

    @staticmethod
    def sin(x):
        """math.sin of each element of the array x [rad]."""
        return MATH_ARRAYS._map(math.sin, x)

    @staticmethod
    def acos(x):
        """math.acos of each element of the array x."""
        return MATH_ARRAYS._map(math.acos, x)

    @staticmethod
    def atan2(y, x):
        """math.atan2 of each pair of elements of the arrays y, x."""
        return MATH_ARRAYS._map(math.atan2, y, x)

    @staticmethod
    def copysign(x, y):
        """math.copysign of each pair of elements of x and y (arrays or a number)."""
        return MATH_ARRAYS._map(math.copysign, x, y)


def arm_base(cp, sp, c, e, x, y):
    """(x0, y0) [m]: the arm base {0}, at the body point (c, e) [m] of {B}, in {S}, for the
    vehicle CoM at (x, y) [m] with pitch psi given as cp = cos psi, sp = sin psi (floats or
    numpy arrays)."""
    return x + cp * c - sp * e, y + sp * c + cp * e


def target_in_arm_frame(cp, sp, c, e, x, y, X, Y):
    """(rx, ry) [m]: the target (X, Y) [m] in {S} expressed in the arm base frame {0} (axes of
    {B}), for the arm base (c, e) [m] in {B} and the vehicle CoM at (x, y) [m] with pitch psi
    given as cp = cos psi, sp = sin psi (floats or numpy arrays)."""
    x0, y0 = arm_base(cp, sp, c, e, x, y)
    dx, dy = X - x0, Y - y0
    return cp * dx + sp * dy, -sp * dx + cp * dy


def elbow_angles(rx, ry, dd, l1, l2, elbow, xp=math):
    """(theta1, theta2) [rad] reaching the point (rx, ry) [m] of {0}, dd = rx^2 + ry^2 [m^2]
    (which must lie strictly inside the reach, unchecked here), with the link lengths
    l1, l2 [m] on the elbow branch +1 (theta2 > 0) or -1 (floats, or arrays with
    ``xp=ARRAYS``)."""
    c2 = (dd - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    th2 = xp.copysign(xp.acos(c2), elbow)
    th1 = xp.atan2(ry, rx) - xp.atan2(l2 * xp.sin(th2), l1 + l2 * c2)
    return th1, th2


def reach_limits(l1: float, l2: float) -> tuple[float, float]:
    """(inner, outer) reach [m] of the arm: |l1 - l2| and l1 + l2."""
    return abs(l1 - l2), l1 + l2


def target_reach(c: float, e: float, l1: float, l2: float, x: float, y: float, psi: float,
                 X: float, Y: float) -> tuple[float, float, float, float]:
    """(d, margin, inner, outer) [m]: the distance of the target (X, Y) in {S} from the arm
    base {0} (at (c, e) in {B}, the vehicle CoM at (x, y) with pitch psi [rad]), its margin to
    the nearest reach limit (negative outside), and the limits |l1 - l2|, l1 + l2.

    Args: c, e, l1, l2 [m]: the arm base and the link lengths; x, y [m], psi [rad]: the
    vehicle pose; X, Y [m]: the target in {S}."""
    x0, y0 = arm_base(math.cos(psi), math.sin(psi), c, e, x, y)
    d = math.hypot(X - x0, Y - y0)
    inner, outer = reach_limits(l1, l2)
    return d, min(outer - d, d - inner), inner, outer


def _unreachable(c, e, l1, l2, x, y, psi, X, Y, t):
    """Raise the ReachError / SingularityError that describes the target (X, Y)."""
    d = target_reach(c, e, l1, l2, x, y, psi, X, Y)[0]
    inner, outer = reach_limits(l1, l2)
    when = f" at t = {t:.6g} s" if t is not None else ""
    if not (inner <= d <= outer):
        raise ReachError(
            f"end-effector target ({X:.6g}, {Y:.6g}) m{when} is at distance {d:.6g} m from the "
            f"arm base, outside the reach [{inner:.6g}, {outer:.6g}] m (|l1 - l2|, l1 + l2)")
    stretch = d > outer - SINGULARITY_TOL
    raise SingularityError(
        f"end-effector target{when} is at distance {d:.9g} m from the arm base, within "
        f"{SINGULARITY_TOL:g} m of the {'full stretch' if stretch else 'fold'} limit "
        f"{outer if stretch else inner:.9g} m: the arm is singular")


def inverse_kinematics(c: float, e: float, l1: float, l2: float, x: float, y: float,
                       psi: float, X: float, Y: float, elbow: int,
                       t: float | None = None) -> tuple[float, float]:
    """(theta1, theta2) [rad] putting the end effector at (X, Y) [m] in {S}: the unchecked
    kernel (floats in, no validation) that every formulation calls.

    Args:
        c, e: the arm base {0} in {B} [m]; l1, l2: link lengths [m].
        x, y: the vehicle CoM in {S} [m]; psi: its pitch [rad].
        X, Y: the target in {S} [m]; elbow: +1 (theta2 > 0) or -1; t: time [s] for messages.

    Raises:
        ReachError: out of reach; SingularityError: within SINGULARITY_TOL of a limit.
    """
    rx, ry = target_in_arm_frame(math.cos(psi), math.sin(psi), c, e, x, y, X, Y)
    dd = rx * rx + ry * ry
    inner, outer = reach_limits(l1, l2)
    lo, hi = inner + SINGULARITY_TOL, outer - SINGULARITY_TOL
    if not lo * lo < dd < hi * hi:
        _unreachable(c, e, l1, l2, x, y, psi, X, Y, t)
    return elbow_angles(rx, ry, dd, l1, l2, elbow)


def arm_inverse_kinematics(params: Params, x: float, y: float, psi: float, target,
                           elbow: int = 1, t: float | None = None) -> tuple[float, float]:
    """Joint angles (theta1, theta2) [rad] that put the end effector at ``target`` (X, Y) [m] in
    {S}, with the vehicle CoM at (x, y) [m] and pitch psi [rad].

    Args:
        params: the parameters (c, e, l1, l2 [m] are used).
        elbow: +1 for theta2 > 0 (default), -1 for theta2 < 0.
        t: the time [s], only used in error messages.

    Raises:
        InputError: a non-finite or malformed argument.
        ReachError: the target is farther than l1 + l2 or closer than |l1 - l2| from {0}.
        SingularityError: the target is within ``SINGULARITY_TOL`` of those limits.

    >>> th1, th2 = arm_inverse_kinematics(Params(), 0.0, 0.0, 0.0, (0.9, 0.9))
    >>> round(th1, 6), round(th2, 6)    # the arm base is at (0.2, 0.2): target 0.7 m right, 0.7 m up
    (0.0, 1.570796)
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
    return inverse_kinematics(p.c, p.e, p.l1, p.l2, x, y, psi, tx, ty, int(elbow), t)
