"""The two-link arm's inverse kinematics (position level), once for all of pinmm.

The arm base {0} sits at the body point (c, e) of the vehicle frame {B}; with the vehicle CoM
at (x, y) [m] in {S} and pitch psi [rad], a target (X, Y) [m] in {S} is reached by
theta2 = +/- acos((d^2 - l1^2 - l2^2) / (2 l1 l2)) (the elbow branch) and
theta1 = atan2(r_y, r_x) - atan2(l2 sin theta2, l1 + l2 cos theta2), with (r_x, r_y) the target
in {0} and d its distance from the base. Targets farther than l1 + l2 or closer than |l1 - l2|
are out of reach; within ``SINGULARITY_TOL`` of those limits the arm is singular.

A URDF arm (:class:`pinmm.Arm`) has the planar chain of :class:`pinmm.system.arm.PlanarChain`:
link vectors r_i of length l_i at the angle offsets delta_i, axis signs s_i, joint 1 at r_0
from the arm base. :func:`chain_inverse_kinematics` solves it in closed form (MODEL.md): for
n = 3 the wrist point (joint 3) is the target minus the tool offset r_3 rotated by the tool
angle phi_d; joints 1 and 2 then follow from the 2R solution above with the offsets (the elbow
branch the sign of the angle from r_1 to r_2), and joint 3 closes the angle. For the paper's
arm (r_0 = 0, r_1 = (l1, 0), r_2 = (l2, 0), s = +1) it is :func:`inverse_kinematics`, to the
last bit.

Each formula is written once, as a body of source lines (the ``_body_*`` functions), from which
the public functions and the paper arm's whole inverse kinematics in one call (what a
formulation binds for the right-hand side) are compiled (:mod:`pinmm._codegen`).
"""

from __future__ import annotations

import math

import numpy as np

from ._checks import as_scalar
from ._codegen import compile_functions, function
from .errors import InputError, ModelError, ReachError, SingularityError
from .params import Params

__all__ = ["arm_inverse_kinematics", "inverse_kinematics", "chain_inverse_kinematics",
           "chain_reach",
           "planar_inverse_kinematics", "reach_limits", "reach_squares", "inside_reach_arrays",
           "target_reach", "arm_base",
           "target_in_arm_frame", "elbow_angles", "ARRAYS", "MATH_ON_ARRAYS", "SINGULARITY_TOL"]

#: A target closer than this [m] to full stretch (l1 + l2) or full fold (|l1 - l2|) is singular.
SINGULARITY_TOL = 1e-6


class ARRAYS:
    """The ``xp`` namespace that runs :func:`elbow_angles` on numpy arrays (elementwise, e.g.
    the batched formulation's runs); ``math`` (the default) runs it on floats. The names are
    math's: sin, acos, atan2, copysign."""

    sin, acos, atan2, copysign = np.sin, np.arccos, np.arctan2, np.copysign


class MATH_ON_ARRAYS:
    """The ``xp`` namespace that runs :func:`elbow_angles` on numpy arrays with math's
    functions element by element: the bits of the scalar inverse kinematics at each element
    (numpy's arccos and arctan2 differ from math's in the last bit at some arguments; the
    arithmetic between them is IEEE's either way), for outputs that must equal the scalar
    path's (a run's sampled outputs, its impasse margin on arrays)."""

    copysign = np.copysign

    @staticmethod
    def sin(x):
        """math.sin of each element of the array x [rad]."""
        return np.fromiter(map(math.sin, x.tolist()), float, x.size)

    @staticmethod
    def acos(x):
        """math.acos of each element of the array x [rad]."""
        return np.fromiter(map(math.acos, x.tolist()), float, x.size)

    @staticmethod
    def atan2(y, x):
        """math.atan2 of the elements of the arrays y and x."""
        return np.fromiter(map(math.atan2, y.tolist(), x.tolist()), float, x.size)


# ----------------------------------------------------------------- the formulas, once
# Each formula is a body of straight-line source in the module's names (cp = cos psi,
# sp = sin psi, the arm base (x0, y0), the target (rx, ry) in {0}, dd = rx^2 + ry^2); the public
# functions below and the paper arm's whole inverse kinematics (one call on the right-hand
# side's path, no intermediate calls) are compiled from the same bodies, so that they are the
# same floating-point operations in the same order. ``f`` is the prefix of the math functions
# ("" for the module's math names, "xp." for the namespace argument of elbow_angles).
def _body_arm_base() -> list:
    """x0, y0 from cp, sp, c, e, x, y."""
    return ["x0 = x + cp * c - sp * e", "y0 = y + sp * c + cp * e"]


def _body_target_in_arm_frame() -> list:
    """rx, ry from x0, y0, cp, sp, X, Y."""
    return ["dx, dy = X - x0, Y - y0", "rx, ry = cp * dx + sp * dy, -sp * dx + cp * dy"]


def _body_reach_limits() -> list:
    """inner, outer from l1, l2."""
    return ["inner, outer = abs(l1 - l2), l1 + l2"]


def _body_reach_squares() -> list:
    """lo2, hi2: the squared reach limits from l1, l2, SINGULARITY_TOL inside them."""
    return _body_reach_limits() + [
        "lo, hi = inner + SINGULARITY_TOL, outer - SINGULARITY_TOL",
        "lo2, hi2 = lo * lo, hi * hi"]


def _body_inside_reach(arrays: bool = False) -> list:
    """inside: dd = d^2 [m^2] strictly within the reach, SINGULARITY_TOL inside its limits
    (a bool, or with ``arrays`` a bool array of the array dd)."""
    return _body_reach_squares() + ["inside = (lo2 < dd) & (dd < hi2)" if arrays
                                    else "inside = lo2 < dd < hi2"]


def _body_elbow_angles(f: str) -> list:
    """th1, th2 from rx, ry, dd, l1, l2, elbow."""
    return ["c2 = (dd - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)",
            f"th2 = {f}copysign({f}acos(c2), elbow)",
            f"th1 = {f}atan2(ry, rx) - {f}atan2(l2 * {f}sin(th2), l1 + l2 * c2)"]


def _body_inverse_kinematics() -> list:
    """th1, th2 of the paper's arm from c, e, l1, l2, x, y, psi, X, Y, elbow (t for the
    messages), or the ReachError / SingularityError."""
    return (["cp, sp = cos(psi), sin(psi)"] + _body_arm_base() + _body_target_in_arm_frame()
            + ["dd = rx * rx + ry * ry"] + _body_inside_reach()
            + ["if not inside:", "    _unreachable(c, e, l1, l2, x, y, psi, X, Y, t)"]
            + _body_elbow_angles(""))


_SOURCES = {
    "arm_base": function("arm_base(cp, sp, c, e, x, y)", _body_arm_base(), "x0, y0"),
    "target_in_arm_frame": function("target_in_arm_frame(cp, sp, c, e, x, y, X, Y)",
                                    _body_arm_base() + _body_target_in_arm_frame(), "rx, ry"),
    "elbow_angles": function("elbow_angles(rx, ry, dd, l1, l2, elbow, xp=math)",
                             _body_elbow_angles("xp."), "th1, th2"),
    "reach_limits": function("reach_limits(l1, l2)", _body_reach_limits(), "inner, outer"),
    "_inside_reach": function("_inside_reach(dd, l1, l2)", _body_inside_reach(), "inside"),
    "inside_reach_arrays": function("inside_reach_arrays(dd, l1, l2)", _body_inside_reach(True),
                                    "inside"),
    "reach_squares": function("reach_squares(l1, l2)", _body_reach_squares(), "lo2, hi2"),
    "inverse_kinematics": function(
        "inverse_kinematics(c, e, l1, l2, x, y, psi, X, Y, elbow, t=None)",
        _body_inverse_kinematics(), "th1, th2"),
    # the same, with the arm's constants first (bound once by a formulation) and ``near``
    # accepted (the paper's arm has no 2 pi ambiguity to resolve)
    "_paper_inverse_kinematics": function(
        "_paper_inverse_kinematics(c, e, l1, l2, elbow, x, y, psi, X, Y, t=None, near=None)",
        _body_inverse_kinematics(), "th1, th2"),
}

_DOCS = {
    "arm_base": """(x0, y0) [m]: the arm base {0}, at the body point (c, e) [m] of {B}, in {S},
    for the vehicle CoM at (x, y) [m] with pitch psi given as cp = cos psi, sp = sin psi
    (floats or numpy arrays).""",
    "target_in_arm_frame": """(rx, ry) [m]: the target (X, Y) [m] in {S} expressed in the arm
    base frame {0} (axes of {B}), for the arm base (c, e) [m] in {B} and the vehicle CoM at
    (x, y) [m] with pitch psi given as cp = cos psi, sp = sin psi (floats or numpy arrays).""",
    "elbow_angles": """(theta1, theta2) [rad] reaching the point (rx, ry) [m] of {0},
    dd = rx^2 + ry^2 [m^2] (which must lie strictly inside the reach, unchecked here), with
    the link lengths l1, l2 [m] on the elbow branch +1 (theta2 > 0) or -1 (floats, or arrays
    with ``xp=ARRAYS``).""",
    "reach_limits": """(inner, outer) reach [m] of the arm: |l1 - l2| and l1 + l2.""",
    "_inside_reach": """True when the squared distance dd [m^2] from joint 1 lies strictly
    between the reach limits of the links l1, l2 [m] moved SINGULARITY_TOL inwards.""",
    "inside_reach_arrays": """Per element of the array dd [m^2] (squared distances from joint
    1), whether it lies strictly between the reach limits of the links l1, l2 [m] moved
    SINGULARITY_TOL inwards: a bool array (:func:`_inside_reach` on arrays).""",
    "reach_squares": """(lo2, hi2) [m^2]: the squares of the reach limits of the links l1, l2
    [m] moved SINGULARITY_TOL inwards (what :func:`_inside_reach` compares d^2 with).""",
    "inverse_kinematics": """(theta1, theta2) [rad] putting the end effector at (X, Y) [m] in
    {S}: the unchecked kernel (floats in, no validation) that every formulation calls.

    Args:
        c, e: the arm base {0} in {B} [m]; l1, l2: link lengths [m].
        x, y: the vehicle CoM in {S} [m]; psi: its pitch [rad].
        X, Y: the target in {S} [m]; elbow: +1 (theta2 > 0) or -1; t: time [s] for messages.

    Raises:
        ReachError: out of reach; SingularityError: within SINGULARITY_TOL of a limit.
    """,
    "_paper_inverse_kinematics": """:func:`inverse_kinematics` with the arm's constants (c, e,
    l1, l2 [m], elbow) first, then (x, y [m], psi [rad], X, Y [m], t [s]); ``near`` is ignored
    (the closed form's angles).""",
}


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
    _reach_error(d, l1, l2, f"end-effector target ({X:.6g}, {Y:.6g}) m", "end-effector target",
                 "the arm base", t)


def _reach_error(d, l1, l2, point, short, origin, t):
    """Raise the ReachError (outside the reach) or SingularityError (within SINGULARITY_TOL
    of a limit) for the ``point`` at distance d [m] from ``origin``."""
    inner, outer = reach_limits(l1, l2)
    when = f" at t = {t:.6g} s" if t is not None else ""
    if not (inner <= d <= outer):
        raise ReachError(
            f"{point}{when} is at distance {d:.6g} m from {origin}, outside the reach "
            f"[{inner:.6g}, {outer:.6g}] m (|l1 - l2|, l1 + l2)")
    stretch = d > outer - SINGULARITY_TOL
    raise SingularityError(
        f"{short}{when} is at distance {d:.9g} m from {origin}, within "
        f"{SINGULARITY_TOL:g} m of the {'full stretch' if stretch else 'fold'} limit "
        f"{outer if stretch else inner:.9g} m: the arm is singular")


_COMPILED = compile_functions(_SOURCES, _DOCS, __name__, {
    "SINGULARITY_TOL": SINGULARITY_TOL, "_unreachable": _unreachable})
arm_base = _COMPILED["arm_base"]
target_in_arm_frame = _COMPILED["target_in_arm_frame"]
elbow_angles = _COMPILED["elbow_angles"]
reach_limits = _COMPILED["reach_limits"]
_inside_reach = _COMPILED["_inside_reach"]
inside_reach_arrays = _COMPILED["inside_reach_arrays"]
reach_squares = _COMPILED["reach_squares"]
inverse_kinematics = _COMPILED["inverse_kinematics"]
_paper_inverse_kinematics = _COMPILED["_paper_inverse_kinematics"]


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
    elbow, x, y, psi, tx, ty = _checked(elbow, "+1 (theta2 > 0) or -1", x, y, psi, target)
    return inverse_kinematics(p.c, p.e, p.l1, p.l2, x, y, psi, tx, ty, elbow, t)


def _checked(elbow, rule: str, x, y, psi, target) -> tuple:
    """(elbow, x, y, psi, X, Y) as int and floats, or InputError naming the argument."""
    if isinstance(elbow, bool) or not isinstance(elbow, (int, np.integer)) or elbow not in (1, -1):
        raise InputError(f"elbow = {elbow!r} is invalid: must be {rule}")
    try:
        tx, ty = (float(v) for v in target)
    except (TypeError, ValueError):
        raise InputError(f"target must be a point (X, Y) [m] in {{S}}, got {target!r}") from None
    x, y, psi = as_scalar(x, "x"), as_scalar(y, "y"), as_scalar(psi, "psi")
    if not (math.isfinite(tx) and math.isfinite(ty)):
        raise InputError(f"target must be finite, got ({tx}, {ty})")
    return int(elbow), x, y, psi, tx, ty


def chain_inverse_kinematics(chain, c: float, e: float, x: float, y: float, psi: float,
                             X: float, Y: float, elbow: int, tool_angle: float | None = None,
                             t: float | None = None, near=None) -> tuple:
    """The joint angles (theta_1 .. theta_n) [rad] of a planar chain putting the end effector
    at (X, Y) [m] in {S} (and, for n = 3, its tool angle at ``tool_angle``): the unchecked
    kernel (floats in).

    Args:
        chain: the :class:`pinmm.system.arm.PlanarChain` (``MobileManipulator.chain``).
        c, e: the arm base in {B} [m]; x, y: the vehicle CoM in {S} [m]; psi: its pitch [rad].
        X, Y: the target in {S} [m].
        elbow: +1 or -1, the sign of the angle from link vector r_1 to r_2 (theta2's sign for
            the paper's arm).
        tool_angle: phi_d [rad], the end-effector frame's x-axis in {S}: needed for n = 3, not
            allowed for n = 2.
        t: time [s] for the messages.
        near: None, or n angles [rad]: each result is then moved by a multiple of 2 pi to
            within pi of it (continuity along a path); None keeps the closed form's values.

    Raises:
        InputError: ``tool_angle`` missing for n = 3 or given for n = 2.
        ModelError: a zero-length link r_1 or r_2, or (n = 3) an end-effector frame without a
            tool angle.
        ReachError: the target (the wrist point for n = 3) is outside the reach
            [|l1 - l2|, l1 + l2] of joint 1; SingularityError: within SINGULARITY_TOL of it.
    """
    n = chain.n
    px, py, Phi, point = _chain_point(chain, c, e, x, y, psi, X, Y, tool_angle)
    (l1, l2), (d1, d2) = chain.lengths[:2], chain.offsets[:2]
    if not (l1 > 0.0 and l2 > 0.0):
        raise ModelError(f"the chain's links r_1, r_2 have lengths ({l1:.6g}, {l2:.6g}) m: the "
                         "closed-form inverse kinematics needs both > 0")
    dd = px * px + py * py
    if not _inside_reach(dd, l1, l2):
        _reach_error(math.sqrt(dd), l1, l2, point,
                     "the wrist point" if n == 3 else "end-effector target",
                     f"joint 1 {chain.joints[0]!r}", t)
    a1, beta = elbow_angles(px, py, dd, l1, l2, elbow)
    phi1 = a1 - d1
    rel2 = beta - d2 + d1
    s = chain.signs
    theta = [s[0] * phi1, s[1] * rel2]
    if n == 3:
        theta.append(s[2] * (Phi - phi1 - rel2))
    if near is not None:
        theta = [th - 2.0 * math.pi * round((th - ref) / (2.0 * math.pi))
                 for th, ref in zip(theta, near)]
    return tuple(theta)


def _chain_point(chain, c, e, x, y, psi, X, Y, tool_angle):
    """(px, py, Phi, point): the point that joints 1 and 2 must reach, from joint 1 in {B}'s
    axes [m] (the target, or for n = 3 the wrist point: the target minus the tool offset r_3
    rotated by Phi), Phi = phi_d - psi - phi_0 [rad] (None for n = 2) and the point's name for
    the messages (see :func:`chain_inverse_kinematics`)."""
    n = chain.n
    rx, ry = target_in_arm_frame(math.cos(psi), math.sin(psi), c, e, x, y, X, Y)
    bx, by = chain.base
    px, py = rx - bx, ry - by
    point = f"end-effector target ({X:.6g}, {Y:.6g}) m"
    Phi = None
    if n == 3:
        if tool_angle is None:
            raise InputError("an arm with 3 joints needs the tool angle tool_angle [rad] (the "
                             "end-effector frame's x-axis in {S})")
        Phi = tool_angle - psi - chain.require_tool_angle()
        ux, uy = chain.links[2]
        cP, sP = math.cos(Phi), math.sin(Phi)
        px, py = px - (cP * ux - sP * uy), py - (sP * ux + cP * uy)
        point = (f"the wrist point (joint 3 {chain.joints[2]!r}) for the {point} with tool "
                 f"angle {tool_angle:.6g} rad")
    elif tool_angle is not None:
        raise InputError(f"an arm with {n} joints cannot hold a tool angle: give "
                         f"tool_angle=None, got {tool_angle!r}")
    return px, py, Phi, point


def chain_reach(chain, c: float, e: float, x: float, y: float, psi: float, X: float, Y: float,
                tool_angle: float | None = None) -> tuple[float, float, float, float]:
    """(d, margin, inner, outer) [m] of a planar chain: the distance from joint 1 of the point
    that joints 1, 2 must reach (the target (X, Y) in {S}, or for n = 3 the wrist point for
    the tool angle ``tool_angle`` [rad]), its margin to the nearest reach limit (negative
    outside) and the limits |l1 - l2|, l1 + l2 of the links r_1, r_2 (as :func:`target_reach`
    for the paper's arm).

    Args: chain: the :class:`pinmm.system.arm.PlanarChain`; c, e: the arm base in {B} [m];
    x, y: the vehicle CoM in {S} [m]; psi: its pitch [rad]; X, Y: the target in {S} [m];
    tool_angle: phi_d [rad] (n = 3) or None (n = 2)."""
    px, py = _chain_point(chain, c, e, x, y, psi, X, Y, tool_angle)[:2]
    d = math.hypot(px, py)
    inner, outer = reach_limits(*chain.lengths[:2])
    return d, min(outer - d, d - inner), inner, outer


def planar_inverse_kinematics(model, x: float, y: float, psi: float, target, elbow: int = 1,
                              tool_angle: float | None = None, t: float | None = None,
                              near=None) -> tuple:
    """Joint angles (theta_1 .. theta_n) [rad] of the arm of ``model`` (the paper's or a URDF
    arm of n = 2 or 3 joints) that put the end effector at ``target`` (X, Y) [m] in {S}, and
    for n = 3 the end-effector frame's x-axis at ``tool_angle`` [rad] in {S}, with the
    vehicle CoM at (x, y) [m] and pitch psi [rad] (:func:`chain_inverse_kinematics`).

    Args:
        model: a :class:`pinmm.MobileManipulator` (its ``chain`` and params c, e are used).
        x, y, psi: the vehicle pose [m, m, rad]; target: (X, Y) [m] in {S}.
        elbow: +1 (default) or -1, the sign of the angle from link vector r_1 to r_2.
        tool_angle: phi_d [rad] in {S} (n = 3 only); t: time [s] for the messages.
        near: None or n reference angles [rad] (see :func:`chain_inverse_kinematics`).

    Raises:
        InputError: a malformed argument; ModelError, ReachError, SingularityError: as
        :func:`chain_inverse_kinematics`.
    """
    chain = getattr(model, "chain", None)
    if chain is None or not isinstance(getattr(model, "params", None), Params):
        raise InputError(f"model must be a pinmm.MobileManipulator, got {model!r}")
    elbow, x, y, psi, tx, ty = _checked(elbow, "+1 or -1 (the sign of the angle from r_1 to r_2)",
                                        x, y, psi, target)
    if tool_angle is not None:
        tool_angle = as_scalar(tool_angle, "tool_angle")
    if near is not None:
        near = [as_scalar(v, "near") for v in near]
        if len(near) != chain.n:
            raise InputError(f"near must be {chain.n} angles [rad], got {len(near)}")
    p = model.params
    return chain_inverse_kinematics(chain, p.c, p.e, x, y, psi, tx, ty, elbow, tool_angle, t,
                                    near)
