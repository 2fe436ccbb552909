"""The paper's hand-derived closed-form equations, printed and corrected.

This module transcribes the equations of Naderi, Meghdari & Durali, "Dynamic modeling and
analysis of a two d.o.f. mobile manipulator", Robotica 19 (2001), independently of Pinocchio
(numpy only), so that the Pinocchio model of :mod:`pinmm` can be checked against them term by
term and the paper's misprints can be documented (``docs/errata.md``).

For each equation ``N`` there are two functions:

* ``eqN_printed(...)``: the equation as the paper prints it, *including the paper's own
  errors*. Pure transcription artifacts of the OCR text that we work from (a dropped dot, a
  dropped symbol, a mangled subscript) are repaired, since they are not in the paper; where such
  a glitch is numerically interpretable the function takes ``ocr_literal=True`` to reproduce the
  OCR text literally. Where the print cannot be interpreted the function says so (NaN entries or
  :class:`NotImplementedError`, see its docstring).
* ``eqN(...)``: the corrected equation, derived afresh from the model definition
  (``MODEL.md``). Corrected functions also accept the forward acceleration ``ddx`` of the
  vehicle (default 0, the paper's constant-speed case x = v t), which the paper drops.

Conventions (as in ``MODEL.md``):

* {S}: world frame, X forward, Y up, Z out of the plane; gravity ``g`` along -Y.
* Generalized coordinates q = [x, y, psi, theta1, theta2]: x [m] forward position of the
  vehicle CoM (the paper's ``v t``; wherever the paper writes ``vt`` these functions use ``x``),
  y [m] heave of the CoM from the static equilibrium of the vehicle alone, psi [rad] pitch
  (counter-clockwise about Z, nose up positive), theta1 [rad] link-1 angle from the vehicle
  x-axis, theta2 [rad] link-2 angle relative to link 1. Dotted quantities are ``d*`` (rates,
  [m/s] or [rad/s]) and ``dd*`` (accelerations, [m/s^2] or [rad/s^2]).
* {B}: vehicle frame at the CoM, rotated by psi. {0}: arm base at the body point (c, e) of
  {B}, with {B}'s orientation. {1}, {2}: link frames (Craig's convention), origin at joint 1 and
  joint 2, x-axis along the link.
* h = sqrt(c^2 + e^2) [m] and gamma = atan2(e, c) [rad] (paper Eq. 6; the paper's
  ``tan^-1(e/c)`` agrees with atan2 for c > 0), so (c, e) = h (cos gamma, sin gamma).
* Accelerations follow Craig's Newton-Euler trick: the base is given an upward acceleration g,
  so every "acceleration" below includes +g along the world +Y direction and every force
  includes the links' weights.
* fx, fy [N]: the force that the base (vehicle) exerts on link 1 at {0}, expressed in {0};
  tau1, tau2 [N m]: actuator torques of joints 1 and 2 (tau1 acts on link 1 and reacts on the
  vehicle). The vehicle feels -fx, -fy and -tau1.
* Links: point masses m1, m2 at the link midpoints, zero central inertia (paper Eq. 5).
* Suspension: F1 = k1 (U1 - y + b psi) + c1 (dU1 - dy + b dpsi) at the rear axle,
  F2 = k2 (U2 - y - (a - b) psi) + c2 (dU2 - dy - (a - b) dpsi) at the front axle, vertical in
  {S}, with moments -b cos(psi) F1 and (a - b) cos(psi) F2 about the CoM. The traction f [N] is
  horizontal at the rear axle, with moment f b sin(psi). The vehicle's weight is not in the
  equations (it is balanced by the spring preload).

Vector-valued equations return numpy arrays of shape (3,) (the paper's 3-vectors with a zero
z-component); scalar equations return floats. All functions broadcast over numpy arrays.

The parameter object ``p`` is a :class:`pinmm.params.Params` (any object with the same field
names works): m_B, I_G, a, b, c, e, k1, k2, c1, c2, l1, l2, m1, m2, U0, wavelength, v, v_f, g.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from pinmm.params import Params

__all__ = [
    "h_gamma",
    "eq7_printed", "eq7",
    "eq9_printed", "eq9",
    "eq11_printed", "eq11",
    "eq12_printed", "eq12",
    "eq14_printed", "eq14",
    "eq16_printed", "eq16",
    "eq18_printed", "eq18",
    "eq20_printed", "eq20",
    "eq21_printed", "eq21",
    "eq24_printed", "eq24",
    "eq25_printed", "eq25",
    "eqA4_printed", "eqA4",
    "eqA8_printed", "eqA8",
    "eqA13_printed", "eqA13",
    "eqA15_printed", "eqA15",
    "eqA20_printed", "eqA20",
    "eqA22_printed", "eqA22",
    "eqA24_printed", "eqA24",
    "suspension_forces",
    "road_inputs",
    "interaction_wrench",
    "joint_torques",
    "VehicleResiduals",
    "vehicle_equations",
    "end_effector",
]


def _vec(x, y):
    """A Craig-style planar 3-vector [x, y, 0] (broadcast over array inputs)."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return np.stack([x, y, np.zeros_like(x)])


def h_gamma(p: "Params") -> tuple[float, float]:
    """Polar coordinates of the arm base {0} in {B} (paper Eq. 6).

    Returns:
        (h, gamma): h = sqrt(c^2 + e^2) [m], gamma = atan2(e, c) [rad].
    """
    return float(np.hypot(p.c, p.e)), float(np.arctan2(p.e, p.c))


# ---------------------------------------------------------------------------------------------
# Eq. (7): linear acceleration of the arm base {0}, in {0}
# ---------------------------------------------------------------------------------------------
def eq7_printed(p: "Params", psi, dpsi, ddy, ddpsi):
    """Eq. (7) as printed: 0vdot0, the acceleration of the origin of {0} expressed in {0},
    including the upward gravity trick (+g along world Y) [m/s^2]; shape (3,).

    Args: psi [rad], dpsi [rad/s], ddy [m/s^2], ddpsi [rad/s^2]. The paper has x = v t, so no
    forward acceleration. The print is correct (the OCR's ``0omega0 = [0, 0, psi]`` lacks the
    dot of dpsi, an OCR glitch).
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    return _vec(-h * ddpsi * np.sin(gam) - h * dpsi**2 * np.cos(gam) + G * np.sin(psi),
                h * ddpsi * np.cos(gam) - h * dpsi**2 * np.sin(gam) + G * np.cos(psi))


def eq7(p: "Params", psi, dpsi, ddy, ddpsi, ddx=0.0):
    """Eq. (7) corrected: 0vdot0 = acceleration of the origin of {0} (body point (c, e)),
    expressed in {0}, plus the gravity trick (+g along world Y) [m/s^2]; shape (3,).

    Args: psi [rad], dpsi [rad/s], ddy [m/s^2], ddpsi [rad/s^2], ddx [m/s^2] forward
    acceleration of the CoM (0 in the paper). Identical to the print for ddx = 0.
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    return _vec(-h * ddpsi * np.sin(gam) - h * dpsi**2 * np.cos(gam) + G * np.sin(psi)
                + ddx * np.cos(psi),
                h * ddpsi * np.cos(gam) - h * dpsi**2 * np.sin(gam) + G * np.cos(psi)
                - ddx * np.sin(psi))


# ---------------------------------------------------------------------------------------------
# Appendix A: outward kinematics of link 1
# ---------------------------------------------------------------------------------------------
def eqA4_printed(p: "Params", psi, theta1, dpsi, ddy, ddpsi):
    """(A-4) as printed: 1vdot1, acceleration of the origin of {1} (= origin of {0}) in {1},
    with the gravity trick [m/s^2]; shape (3,).

    Args: psi, theta1 [rad], dpsi [rad/s], ddy [m/s^2], ddpsi [rad/s^2].
    Printed error: the y-row has h ddpsi cos(theta1 + gamma) instead of cos(theta1 - gamma)
    (the paper itself uses cos(theta1 - gamma) in (A-8)).
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    return _vec(h * ddpsi * np.sin(theta1 - gam) - h * dpsi**2 * np.cos(theta1 - gam)
                + G * np.sin(theta1 + psi),
                h * ddpsi * np.cos(theta1 + gam) + h * dpsi**2 * np.sin(theta1 - gam)
                + G * np.cos(theta1 + psi))


def eqA4(p: "Params", psi, theta1, dpsi, ddy, ddpsi, ddx=0.0):
    """(A-4) corrected: 1vdot1 = R(theta1)^T 0vdot0, the acceleration of the origin of {1}
    expressed in {1}, with the gravity trick [m/s^2]; shape (3,).

    Args: psi, theta1 [rad], dpsi [rad/s], ddy [m/s^2], ddpsi [rad/s^2], ddx [m/s^2].
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    return _vec(h * ddpsi * np.sin(theta1 - gam) - h * dpsi**2 * np.cos(theta1 - gam)
                + G * np.sin(theta1 + psi) + ddx * np.cos(theta1 + psi),
                h * ddpsi * np.cos(theta1 - gam) + h * dpsi**2 * np.sin(theta1 - gam)
                + G * np.cos(theta1 + psi) - ddx * np.sin(theta1 + psi))


def eqA8_printed(p: "Params", psi, theta1, dpsi, dtheta1, ddy, ddpsi, ddtheta1):
    """(A-8) as printed: 1F1 = m1 1vdot_c1, the inertial force of link 1 (gravity trick
    included) expressed in {1} [N]; shape (3,).

    Args: psi, theta1 [rad], dpsi, dtheta1 [rad/s], ddy [m/s^2], ddpsi, ddtheta1 [rad/s^2].
    The print is correct.
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    m1, l1 = p.m1, p.l1
    w1, a1 = dpsi + dtheta1, ddpsi + ddtheta1
    return _vec(-m1 * l1 / 2 * w1**2 + m1 * h * ddpsi * np.sin(theta1 - gam)
                - m1 * h * dpsi**2 * np.cos(theta1 - gam) + m1 * G * np.sin(theta1 + psi),
                m1 * l1 / 2 * a1 + m1 * h * ddpsi * np.cos(theta1 - gam)
                + m1 * h * dpsi**2 * np.sin(theta1 - gam) + m1 * G * np.cos(theta1 + psi))


def eqA8(p: "Params", psi, theta1, dpsi, dtheta1, ddy, ddpsi, ddtheta1, ddx=0.0):
    """(A-8) corrected: 1F1 = m1 1vdot_c1, the inertial force of the point mass of link 1
    (at l1/2 along x1; gravity trick included) expressed in {1} [N]; shape (3,).

    Args: psi, theta1 [rad], dpsi, dtheta1 [rad/s], ddy [m/s^2], ddpsi, ddtheta1 [rad/s^2],
    ddx [m/s^2].
    """
    l1 = p.l1
    w1, a1 = dpsi + dtheta1, ddpsi + ddtheta1
    acc = eqA4(p, psi, theta1, dpsi, ddy, ddpsi, ddx) + _vec(-l1 / 2 * w1**2, l1 / 2 * a1)
    return p.m1 * acc


# ---------------------------------------------------------------------------------------------
# Appendix A: outward kinematics of link 2
# ---------------------------------------------------------------------------------------------
def eqA13_printed(p: "Params", psi, theta1, theta2, dpsi, dtheta1, ddy, ddpsi, ddtheta1):
    """(A-13) as far as the print is interpretable: 2vdot2, acceleration of the origin of {2}
    (joint 2) in {2}, with the gravity trick [m/s^2]; shape (3,).

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1 [rad/s^2].

    The OCR of (A-13) is scrambled (duplicated lines; the beginning of the y-row is lost), so
    the y-component is returned as NaN. The x-row reads
    -l1 w1^2 cos th2 + l1 a1 sin th2 - h dpsi^2 cos(th1+th2-gamma) + h ddpsi sin(th1+th2-gamma)
    + (g + ddy) sin(th1 + th2 - gamma), whose gravity term should have (th1 + th2 + psi), as in
    (A-15); whether that is the paper's or the OCR's error cannot be told from the OCR.
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    l1 = p.l1
    w1, a1 = dpsi + dtheta1, ddpsi + ddtheta1
    t12 = theta1 + theta2
    x = (-l1 * w1**2 * np.cos(theta2) + l1 * a1 * np.sin(theta2)
         - h * dpsi**2 * np.cos(t12 - gam) + h * ddpsi * np.sin(t12 - gam)
         + G * np.sin(t12 - gam))
    return _vec(x, np.full_like(np.asarray(x, dtype=float), np.nan))


def eqA13(p: "Params", psi, theta1, theta2, dpsi, dtheta1, ddy, ddpsi, ddtheta1, ddx=0.0):
    """(A-13) corrected: 2vdot2 = R(theta2)^T (1omegadot1 x 1P2 + 1omega1 x (1omega1 x 1P2)
    + 1vdot1), the acceleration of joint 2 expressed in {2}, with the gravity trick
    [m/s^2]; shape (3,).

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1 [rad/s^2], ddx [m/s^2].
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    l1 = p.l1
    w1, a1 = dpsi + dtheta1, ddpsi + ddtheta1
    t12 = theta1 + theta2
    return _vec(-l1 * w1**2 * np.cos(theta2) + l1 * a1 * np.sin(theta2)
                - h * dpsi**2 * np.cos(t12 - gam) + h * ddpsi * np.sin(t12 - gam)
                + G * np.sin(t12 + psi) + ddx * np.cos(t12 + psi),
                l1 * w1**2 * np.sin(theta2) + l1 * a1 * np.cos(theta2)
                + h * dpsi**2 * np.sin(t12 - gam) + h * ddpsi * np.cos(t12 - gam)
                + G * np.cos(t12 + psi) - ddx * np.sin(t12 + psi))


def eqA15_printed(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi,
                  ddtheta1, ddtheta2):
    """(A-15) as printed: 2vdot_c2, acceleration of the point mass of link 2 (l2/2 along x2)
    in {2}, with the gravity trick [m/s^2]; shape (3,).

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2]. The print is correct (the second line of the y-row has no
    leading sign in the OCR; it is read as +).
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    l1, l2 = p.l1, p.l2
    w1, a1 = dpsi + dtheta1, ddpsi + ddtheta1
    w2, a2 = w1 + dtheta2, a1 + ddtheta2
    t12 = theta1 + theta2
    return _vec(l1 * a1 * np.sin(theta2) - l1 * w1**2 * np.cos(theta2)
                - l2 / 2 * w2**2 - h * dpsi**2 * np.cos(t12 - gam)
                + h * ddpsi * np.sin(t12 - gam) + G * np.sin(t12 + psi),
                l1 * a1 * np.cos(theta2) + l1 * w1**2 * np.sin(theta2)
                + l2 / 2 * a2 + h * dpsi**2 * np.sin(t12 - gam)
                + h * ddpsi * np.cos(t12 - gam) + G * np.cos(t12 + psi))


def eqA15(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
          ddtheta2, ddx=0.0):
    """(A-15) corrected: 2vdot_c2 = 2omegadot2 x 2Pc2 + 2omega2 x (2omega2 x 2Pc2) + 2vdot2,
    the acceleration of the point mass of link 2 in {2}, with the gravity trick
    [m/s^2]; shape (3,).

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2], ddx [m/s^2].
    """
    l2 = p.l2
    w2 = dpsi + dtheta1 + dtheta2
    a2 = ddpsi + ddtheta1 + ddtheta2
    return (eqA13(p, psi, theta1, theta2, dpsi, dtheta1, ddy, ddpsi, ddtheta1, ddx)
            + _vec(-l2 / 2 * w2**2, l2 / 2 * a2))


def eqA20_printed(p: "Params", psi, theta1, theta2, dpsi, dtheta1, ddy, ddpsi, ddtheta1,
                  ddtheta2):
    """(A-20) as printed: tau2, the joint-2 actuator torque [N m].

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1 [rad/s], ddy [m/s^2], ddpsi, ddtheta1,
    ddtheta2 [rad/s^2]. Printed error: the term m2 h l2/2 dpsi^2 sin(theta1 + theta2 - gamma)
    has a minus sign; it must be plus (as in the y-row of (A-15), of which tau2 is
    m2 l2/2 times).
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    m2, l1, l2 = p.m2, p.l1, p.l2
    w1, a1 = dpsi + dtheta1, ddpsi + ddtheta1
    a2 = a1 + ddtheta2
    t12 = theta1 + theta2
    return (m2 * l1 * l2 / 2 * a1 * np.cos(theta2) + m2 * l1 * l2 / 2 * w1**2 * np.sin(theta2)
            + m2 * l2**2 / 4 * a2 + m2 * h * l2 / 2 * ddpsi * np.cos(t12 - gam)
            - m2 * h * l2 / 2 * dpsi**2 * np.sin(t12 - gam)
            + m2 * l2 / 2 * G * np.cos(t12 + psi))


def eqA20(p: "Params", psi, theta1, theta2, dpsi, dtheta1, ddy, ddpsi, ddtheta1, ddtheta2,
          ddx=0.0):
    """(A-20) corrected: tau2 = z-component of 2n2 = 2Pc2 x 2F2, the joint-2 actuator torque
    [N m].

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1 [rad/s], ddy [m/s^2], ddpsi, ddtheta1,
    ddtheta2 [rad/s^2], ddx [m/s^2]. (tau2 does not depend on dtheta2: link 2 is a point
    mass and its centripetal force passes through joint 2.)
    """
    acc = eqA15(p, psi, theta1, theta2, dpsi, dtheta1, 0.0, ddy, ddpsi, ddtheta1, ddtheta2, ddx)
    return p.m2 * p.l2 / 2 * acc[1]


def eqA22_printed(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi,
                  ddtheta1, ddtheta2):
    """(A-22) as printed: 1f1 = 1_2R 2f2 + 1F1, the force that the base exerts on link 1,
    expressed in {1} [N]; shape (3,).

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2].

    Printed error: the y-row starts with -m1 l1/2 (ddtheta1 + ddpsi); it must be +. (The OCR
    also repeats the line (m1 + m2) h ddpsi cos(theta1 - gamma) across a block break; it is
    counted once here.)
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    m1, m2, l1, l2 = p.m1, p.m2, p.l1, p.l2
    w1, a1 = dpsi + dtheta1, ddpsi + ddtheta1
    w2, a2 = w1 + dtheta2, a1 + ddtheta2
    M = m1 + m2
    return _vec(-m1 * l1 / 2 * w1**2 - M * h * dpsi**2 * np.cos(theta1 - gam)
                + M * h * ddpsi * np.sin(theta1 - gam) + M * G * np.sin(theta1 + psi)
                - m2 * l2 / 2 * w2**2 * np.cos(theta2) - m2 * l2 / 2 * a2 * np.sin(theta2)
                - m2 * l1 * w1**2,
                -m1 * l1 / 2 * a1 + M * h * dpsi**2 * np.sin(theta1 - gam)
                + M * h * ddpsi * np.cos(theta1 - gam) + M * G * np.cos(theta1 + psi)
                - m2 * l2 / 2 * w2**2 * np.sin(theta2) + m2 * l2 / 2 * a2 * np.cos(theta2)
                + m2 * l1 * a1)


def _rot_z(angle, v):
    """Rotate the planar 3-vector v by ``angle`` [rad] about z."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def eqA22(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
          ddtheta2, ddx=0.0):
    """(A-22) corrected: 1f1 = 1_2R 2f2 + 1F1 with 2f2 = 2F2 = m2 2vdot_c2, the force that the
    base exerts on link 1 (links' weights included), expressed in {1} [N]; shape (3,).

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2], ddx [m/s^2].
    """
    F1 = eqA8(p, psi, theta1, dpsi, dtheta1, ddy, ddpsi, ddtheta1, ddx)
    f2 = p.m2 * eqA15(p, psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
                      ddtheta2, ddx)
    return _rot_z(theta2, f2) + F1


def eqA24_printed(*args, **kwargs):
    """(A-24), tau1 = z-component of 1n1, as printed: not available.

    The OCR text contains only the label "(A-24)" and no formula, so there is nothing to
    transcribe; the expanded tau1 that the paper prints is Eq. (9) (:func:`eq9_printed`).

    Raises:
        NotImplementedError: always.
    """
    raise NotImplementedError("(A-24) has no body in the OCR text; see eq9_printed for the "
                              "printed tau1")


def eqA24(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
          ddtheta2, ddx=0.0):
    """(A-24) corrected: tau1 = z-component of 1n1 = 1_2R 2n2 + 1Pc1 x 1F1 + 1P2 x 1_2R 2f2
    (A-23), evaluated by the recursion (not the expanded Eq. 9) [N m].

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2], ddx [m/s^2].
    """
    tau2 = eqA20(p, psi, theta1, theta2, dpsi, dtheta1, ddy, ddpsi, ddtheta1, ddtheta2, ddx)
    F1 = eqA8(p, psi, theta1, dpsi, dtheta1, ddy, ddpsi, ddtheta1, ddx)
    f2_in_1 = _rot_z(theta2, p.m2 * eqA15(p, psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy,
                                          ddpsi, ddtheta1, ddtheta2, ddx))
    # z of (l1/2, 0, 0) x F1 and of (l1, 0, 0) x f2_in_1
    return tau2 + p.l1 / 2 * F1[1] + p.l1 * f2_in_1[1]


# ---------------------------------------------------------------------------------------------
# Eqs. (9), (11), (12): the interaction wrench, expanded
# ---------------------------------------------------------------------------------------------
def eq9_printed(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
                ddtheta2):
    """Eq. (9) as printed: tau1, the joint-1 actuator torque (the z-torque that the base
    exerts on link 1 about {0}) [N m].

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2].
    Printed error: the term 1/2 l1 h dpsi^2 (m1 + 2 m2) sin(theta1 - gamma) has a minus sign;
    it must be plus. (The trailing "\\int f ]" of the OCR is a glitch.)
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    m1, m2, l1, l2 = p.m1, p.m2, p.l1, p.l2
    t12 = theta1 + theta2
    return (0.5 * m2 * l2 * G * np.cos(t12 + psi)
            + 0.5 * m2 * l2 * h * ddpsi * np.cos(t12 - gam)
            + 0.5 * l1 * (m1 + 2 * m2) * G * np.cos(theta1 + psi)
            + 0.5 * l1 * h * ddpsi * (m1 + 2 * m2) * np.cos(theta1 - gam)
            - 0.5 * l1 * h * dpsi**2 * (m1 + 2 * m2) * np.sin(theta1 - gam)
            - m2 * l1 * l2 * (dtheta1 * dtheta2 + 0.5 * dtheta2**2 + dpsi * dtheta2)
            * np.sin(theta2)
            + m2 * l1 * l2 * (ddtheta1 + 0.5 * ddtheta2 + ddpsi) * np.cos(theta2)
            + 0.5 * m2 * l2 * h * dpsi**2 * np.sin(t12 - gam)
            + 0.25 * m1 * l1**2 * (ddtheta1 + ddpsi)
            + 0.25 * m2 * l2**2 * (ddtheta1 + ddtheta2 + ddpsi)
            + m2 * l1**2 * (ddtheta1 + ddpsi))


def eq9(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
        ddtheta2, ddx=0.0):
    """Eq. (9) corrected: tau1, the joint-1 actuator torque = z-torque that the base exerts
    on link 1 about the origin of {0} (links' weights included) [N m], expanded form.

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2], ddx [m/s^2] (the ddx terms are absent from the paper).
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    m1, m2, l1, l2 = p.m1, p.m2, p.l1, p.l2
    t12 = theta1 + theta2
    return (0.5 * m2 * l2 * G * np.cos(t12 + psi)
            + 0.5 * m2 * l2 * h * ddpsi * np.cos(t12 - gam)
            + 0.5 * l1 * (m1 + 2 * m2) * G * np.cos(theta1 + psi)
            + 0.5 * l1 * h * ddpsi * (m1 + 2 * m2) * np.cos(theta1 - gam)
            + 0.5 * l1 * h * dpsi**2 * (m1 + 2 * m2) * np.sin(theta1 - gam)
            - m2 * l1 * l2 * (dtheta1 * dtheta2 + 0.5 * dtheta2**2 + dpsi * dtheta2)
            * np.sin(theta2)
            + m2 * l1 * l2 * (ddtheta1 + 0.5 * ddtheta2 + ddpsi) * np.cos(theta2)
            + 0.5 * m2 * l2 * h * dpsi**2 * np.sin(t12 - gam)
            + 0.25 * m1 * l1**2 * (ddtheta1 + ddpsi)
            + 0.25 * m2 * l2**2 * (ddtheta1 + ddtheta2 + ddpsi)
            + m2 * l1**2 * (ddtheta1 + ddpsi)
            - ddx * (0.5 * m2 * l2 * np.sin(t12 + psi)
                     + 0.5 * l1 * (m1 + 2 * m2) * np.sin(theta1 + psi)))


def eq11_printed(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi,
                 ddtheta1, ddtheta2, ocr_literal=False):
    """Eq. (11) as printed: fx, the x-component in {0} of the force that the base exerts on
    link 1 [N].

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2]; ocr_literal: if True, take the OCR's first term
    ``(theta1 + theta2 + psi)^2`` literally (angles instead of rates; dots lost by the OCR).
    With the dots restored the print is correct.
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    m1, m2, l1, l2 = p.m1, p.m2, p.l1, p.l2
    t12 = theta1 + theta2
    w2 = (theta1 + theta2 + psi) if ocr_literal else (dtheta1 + dtheta2 + dpsi)
    return (-0.5 * m2 * l2 * w2**2 * np.cos(t12)
            - 0.5 * m2 * l2 * (ddtheta1 + ddtheta2 + ddpsi) * np.sin(t12)
            - 0.5 * l1 * (m1 + 2 * m2) * (dtheta1 + dpsi)**2 * np.cos(theta1)
            - 0.5 * l1 * (m1 + 2 * m2) * (ddtheta1 + ddpsi) * np.sin(theta1)
            + (m1 + m2) * G * np.sin(psi)
            - h * dpsi**2 * (m1 + m2) * np.cos(gam)
            - h * ddpsi * (m1 + m2) * np.sin(gam))


def eq11(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
         ddtheta2, ddx=0.0):
    """Eq. (11) corrected: fx, the x-component in {0} of the force that the base exerts on
    link 1 at {0} (links' weights included) [N].

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2], ddx [m/s^2] (the ddx term is absent from the paper).
    """
    return (eq11_printed(p, psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
                         ddtheta2)
            + (p.m1 + p.m2) * ddx * np.cos(psi))


def eq12_printed(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi,
                 ddtheta1, ddtheta2):
    """Eq. (12) as printed: fy, the y-component in {0} of the force that the base exerts on
    link 1 [N]. (The print labels it "f_x"; the terms themselves are correct.)

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2].
    """
    h, gam = h_gamma(p)
    G = p.g + ddy
    m1, m2, l1, l2 = p.m1, p.m2, p.l1, p.l2
    t12 = theta1 + theta2
    return (-0.5 * m2 * l2 * (dtheta1 + dtheta2 + dpsi)**2 * np.sin(t12)
            + 0.5 * m2 * l2 * (ddtheta1 + ddtheta2 + ddpsi) * np.cos(t12)
            - 0.5 * l1 * (m1 + 2 * m2) * (dtheta1 + dpsi)**2 * np.sin(theta1)
            + 0.5 * l1 * (m1 + 2 * m2) * (ddtheta1 + ddpsi) * np.cos(theta1)
            + (m1 + m2) * G * np.cos(psi)
            - (m1 + m2) * h * dpsi**2 * np.sin(gam)
            + (m1 + m2) * h * ddpsi * np.cos(gam))


def eq12(p: "Params", psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
         ddtheta2, ddx=0.0):
    """Eq. (12) corrected: fy, the y-component in {0} of the force that the base exerts on
    link 1 at {0} (links' weights included) [N].

    Args: psi, theta1, theta2 [rad], dpsi, dtheta1, dtheta2 [rad/s], ddy [m/s^2], ddpsi,
    ddtheta1, ddtheta2 [rad/s^2], ddx [m/s^2] (the ddx term is absent from the paper).
    """
    return (eq12_printed(p, psi, theta1, theta2, dpsi, dtheta1, dtheta2, ddy, ddpsi, ddtheta1,
                         ddtheta2)
            - (p.m1 + p.m2) * ddx * np.sin(psi))


# ---------------------------------------------------------------------------------------------
# Eqs. (14), (16), (18): the vehicle
# ---------------------------------------------------------------------------------------------
def suspension_forces(p: "Params", y, psi, dy, dpsi, U1, U2, dU1, dU2):
    """Suspension forces (F1, F2) [N] (small-angle deflections, as in Eqs. 16 and 18).

    Args: y [m], psi [rad], dy [m/s], dpsi [rad/s], U1, U2 [m] road heights under the rear
    and front wheels, dU1, dU2 [m/s] their rates. F1, F2 act vertically (world +Y) on the
    vehicle at the rear and front axle points and exclude the static preload.
    """
    F1 = p.k1 * (U1 - y + p.b * psi) + p.c1 * (dU1 - dy + p.b * dpsi)
    F2 = p.k2 * (U2 - y - (p.a - p.b) * psi) + p.c2 * (dU2 - dy - (p.a - p.b) * dpsi)
    return F1, F2


def road_inputs(p: "Params", x, dx):
    """Road inputs of the paper's harmonic road U(X) = U0 sin(2 pi X / wavelength).

    Args: x [m] forward position of the CoM, dx [m/s] its rate.
    Returns: (U1, U2, dU1, dU2): heights [m] under the rear wheel (X1 = x - b) and the front
    wheel (X2 = x + a - b), and their time derivatives [m/s] (chain rule, dX/dt = dx).
    """
    k = 2.0 * np.pi / p.wavelength
    X1, X2 = x - p.b, x + (p.a - p.b)
    return (p.U0 * np.sin(k * X1), p.U0 * np.sin(k * X2),
            p.U0 * k * np.cos(k * X1) * dx, p.U0 * k * np.cos(k * X2) * dx)


def eq14_printed(p: "Params", psi, fx, fy):
    """Eq. (14) as printed: the traction f [N] at the rear wheel that keeps the forward
    speed constant (Sum Fx = 0 on the vehicle).

    Args: psi [rad], fx, fy [N] (the interaction force in {0}, Eqs. 11-12). Correct.
    """
    return fx * np.cos(psi) - fy * np.sin(psi)


def eq14(p: "Params", psi, fx, fy, ddx=0.0):
    """Eq. (14) corrected: traction f [N] from m_B ddx = f - (fx cos psi - fy sin psi)
    (horizontal force balance of the vehicle; the arm pushes back with -R(psi) [fx, fy]).

    Args: psi [rad], fx, fy [N], ddx [m/s^2] (0 in the paper, where f = fx cos psi -
    fy sin psi, identical to the print).
    """
    return p.m_B * ddx + fx * np.cos(psi) - fy * np.sin(psi)


def eq16_printed(p: "Params", y, psi, dy, dpsi, ddy, fx, fy, U1, U2, dU1, dU2):
    """Eq. (16) as printed, as a residual LHS - RHS [N]:
    F1 + F2 - fx sin psi - fy cos psi - m_B ddy.

    Args: y [m], psi [rad], dy [m/s], dpsi [rad/s], ddy [m/s^2], fx, fy [N], U1, U2 [m],
    dU1, dU2 [m/s]. Correct (the OCR's "\\dot U^2" is dU2).
    """
    F1, F2 = suspension_forces(p, y, psi, dy, dpsi, U1, U2, dU1, dU2)
    return F1 + F2 - fx * np.sin(psi) - fy * np.cos(psi) - p.m_B * ddy


def eq16(p: "Params", y, psi, dy, dpsi, ddy, fx, fy, U1, U2, dU1, dU2):
    """Eq. (16) corrected, as a residual LHS - RHS [N]: vertical force balance of the vehicle,
    F1 + F2 - (fx sin psi + fy cos psi) - m_B ddy (zero on a motion; vehicle weight excluded).

    Args: y [m], psi [rad], dy [m/s], dpsi [rad/s], ddy [m/s^2], fx, fy [N] interaction force
    in {0}, U1, U2 [m], dU1, dU2 [m/s] road inputs. Identical to the print.
    """
    return eq16_printed(p, y, psi, dy, dpsi, ddy, fx, fy, U1, U2, dU1, dU2)


def eq18_printed(p: "Params", y, psi, dy, dpsi, ddpsi, fx, fy, tau1, f, U1, U2, dU1, dU2):
    """Eq. (18) as printed, as a residual LHS - RHS [N m]:
    f b sin psi - b cos psi F1 + (a - b) cos psi F2 + fx e - fy c - tau1 - I_G ddpsi.

    Args: y [m], psi [rad], dy [m/s], dpsi [rad/s], ddpsi [rad/s^2], fx, fy [N], tau1 [N m],
    f [N] traction, U1, U2 [m], dU1, dU2 [m/s]. Correct (the OCR's "\\dot U(t)" in the rear
    damper term is dU1).
    """
    F1, F2 = suspension_forces(p, y, psi, dy, dpsi, U1, U2, dU1, dU2)
    return (f * p.b * np.sin(psi) - F1 * p.b * np.cos(psi) + F2 * (p.a - p.b) * np.cos(psi)
            + fx * p.e - fy * p.c - tau1 - p.I_G * ddpsi)


def eq18(p: "Params", y, psi, dy, dpsi, ddpsi, fx, fy, tau1, f, U1, U2, dU1, dU2):
    """Eq. (18) corrected, as a residual LHS - RHS [N m]: moment balance of the vehicle about
    its CoM, f b sin psi - b cos psi F1 + (a - b) cos psi F2 + (e fx - c fy) - tau1 - I_G ddpsi
    (e fx - c fy is the moment of -R(psi)[fx, fy] applied at (c, e)). Identical to the print.

    Args: y [m], psi [rad], dy [m/s], dpsi [rad/s], ddpsi [rad/s^2], fx, fy [N], tau1 [N m],
    f [N], U1, U2 [m], dU1, dU2 [m/s].
    """
    return eq18_printed(p, y, psi, dy, dpsi, ddpsi, fx, fy, tau1, f, U1, U2, dU1, dU2)


# ---------------------------------------------------------------------------------------------
# Eqs. (20), (21), (24), (25): end-effector position and the straight-line task
# ---------------------------------------------------------------------------------------------
def eq20_printed(p: "Params", x, psi, theta1, theta2, ocr_literal=False):
    """Eq. (20) as printed: X, the end-effector abscissa in {S} [m].

    Args: x [m] (the paper's v t), psi, theta1, theta2 [rad]; ocr_literal: if True, use the
    OCR's "+ cos psi" (the factor c lost by the OCR). With c restored the print is correct.
    """
    cc = 1.0 if ocr_literal else p.c
    return (p.l2 * np.cos(psi + theta1 + theta2) + p.l1 * np.cos(psi + theta1)
            + cc * np.cos(psi) - p.e * np.sin(psi) + x)


def eq20(p: "Params", x, psi, theta1, theta2):
    """Eq. (20) corrected: X = x + c cos psi - e sin psi + l1 cos(psi + theta1)
    + l2 cos(psi + theta1 + theta2), the end-effector abscissa in {S} [m].

    Args: x [m], psi, theta1, theta2 [rad].
    """
    return eq20_printed(p, x, psi, theta1, theta2)


def eq21_printed(p: "Params", y, psi, theta1, theta2):
    """Eq. (21) as printed: Y, the end-effector ordinate in {S} [m].

    Args: y [m], psi, theta1, theta2 [rad]. Printed error: "- c cos psi" must be
    "+ e cos psi" (Eq. 24 has it right).
    """
    return (p.l2 * np.sin(psi + theta1 + theta2) + p.l1 * np.sin(psi + theta1)
            + p.c * np.sin(psi) - p.c * np.cos(psi) + y)


def eq21(p: "Params", y, psi, theta1, theta2):
    """Eq. (21) corrected: Y = y + c sin psi + e cos psi + l1 sin(psi + theta1)
    + l2 sin(psi + theta1 + theta2), the end-effector ordinate in {S} [m].

    Args: y [m], psi, theta1, theta2 [rad].
    """
    return (p.l2 * np.sin(psi + theta1 + theta2) + p.l1 * np.sin(psi + theta1)
            + p.c * np.sin(psi) + p.e * np.cos(psi) + y)


def eq24_printed(p: "Params", x, y, psi, theta1, theta2, alpha, beta):
    """Eq. (24) as printed, as a residual LHS - RHS [m]: Y(q) - (alpha X(q) + beta), the
    distance along world Y of the end effector from the line Y = alpha X + beta.

    Args: x, y [m], psi, theta1, theta2 [rad], alpha [-] slope, beta [m] intercept.
    Correct (with v t read as x).
    """
    X = (p.l2 * np.cos(psi + theta1 + theta2) + p.l1 * np.cos(psi + theta1)
         + p.c * np.cos(psi) - p.e * np.sin(psi) + x)
    Y = (p.l2 * np.sin(psi + theta1 + theta2) + p.l1 * np.sin(psi + theta1)
         + p.c * np.sin(psi) + p.e * np.cos(psi) + y)
    return Y - (alpha * X + beta)


def eq24(p: "Params", x, y, psi, theta1, theta2, alpha, beta):
    """Eq. (24) corrected, as a residual [m]: Y(q) - alpha X(q) - beta with X, Y from the
    corrected Eqs. (20)-(21). Identical to the print.

    Args: x, y [m], psi, theta1, theta2 [rad], alpha [-], beta [m].
    """
    return eq21(p, y, psi, theta1, theta2) - (alpha * eq20(p, x, psi, theta1, theta2) + beta)


def eq25_printed(p: "Params", x, psi, theta1, theta2, t, alpha, ocr_literal=False):
    """Eq. (25) as printed, as a residual LHS - RHS [m]: X(q) - v_f t cos(atan alpha).

    Args: x [m], psi, theta1, theta2 [rad], t [s], alpha [-]; ocr_literal: if True, use the
    OCR's "+ cos psi - sin psi" (factors c and e lost by the OCR). With c, e restored the
    print is correct.
    """
    cc, ee = (1.0, 1.0) if ocr_literal else (p.c, p.e)
    X = (p.l2 * np.cos(psi + theta1 + theta2) + p.l1 * np.cos(psi + theta1)
         + cc * np.cos(psi) - ee * np.sin(psi) + x)
    return X - p.v_f * t * np.cos(np.arctan(alpha))


def eq25(p: "Params", x, psi, theta1, theta2, t, alpha):
    """Eq. (25) corrected, as a residual [m]: X(q) - v_f t cos(atan alpha), X from the
    corrected Eq. (20).

    Args: x [m], psi, theta1, theta2 [rad], t [s], alpha [-].
    """
    return eq20(p, x, psi, theta1, theta2) - p.v_f * t * np.cos(np.arctan(alpha))


# ---------------------------------------------------------------------------------------------
# Convenience functions in minimal coordinates q = [x, y, psi, theta1, theta2]
# ---------------------------------------------------------------------------------------------
def _unpack(q, name):
    q = np.asarray(q, dtype=float)
    if q.shape != (5,):
        raise ValueError(f"{name} must have shape (5,), got {q.shape}")
    return q


def _args(q, qd, qdd):
    q, qd, qdd = _unpack(q, "q"), _unpack(qd, "qd"), _unpack(qdd, "qdd")
    return dict(psi=q[2], theta1=q[3], theta2=q[4], dpsi=qd[2], dtheta1=qd[3],
                dtheta2=qd[4], ddy=qdd[1], ddpsi=qdd[2], ddtheta1=qdd[3], ddtheta2=qdd[4],
                ddx=qdd[0])


def interaction_wrench(p: "Params", q, qd, qdd):
    """Interaction wrench from the corrected Eqs. (11), (12), (9).

    Args:
        q: [x, y, psi, theta1, theta2] [m, m, rad, rad, rad]; qd, qdd: their first and second
        time derivatives (the forward acceleration qdd[0] is included, 0 in the paper).
    Returns:
        (fx, fy, tau1): the force [N] that the base exerts on link 1 at {0}, expressed in {0},
        and the joint-1 torque [N m]; the vehicle feels the opposite.
    """
    kw = _args(q, qd, qdd)
    return float(eq11(p, **kw)), float(eq12(p, **kw)), float(eq9(p, **kw))


def joint_torques(p: "Params", q, qd, qdd):
    """Actuator torques (tau1, tau2) [N m] from the corrected Eqs. (9) and (A-20).

    Args: q [m, m, rad, rad, rad], qd, qdd as in :func:`interaction_wrench`.
    """
    kw = _args(q, qd, qdd)
    kw20 = {k: v for k, v in kw.items() if k != "dtheta2"}
    return float(eq9(p, **kw)), float(eqA20(p, **kw20))


class VehicleResiduals(NamedTuple):
    """Residuals (LHS - RHS) of the vehicle's equations and the traction used.

    Attributes:
        r14: horizontal force balance f - (fx cos psi - fy sin psi) - m_B ddx [N].
        r16: vertical force balance, Eq. (16) [N].
        r18: moment balance about the CoM, Eq. (18) [N m].
        f: traction at the rear wheel [N] (given, or solved from Eq. 14, then r14 = 0).
    """

    r14: float
    r16: float
    r18: float
    f: float


def vehicle_equations(p: "Params", q, qd, qdd, U1, U2, dU1, dU2, f=None):
    """Residuals of the corrected vehicle equations (14), (16), (18) with the interaction
    wrench of the corrected Eqs. (9), (11), (12).

    Args:
        q, qd, qdd: minimal coordinates [x, y, psi, theta1, theta2] and derivatives
            (SI units: m, rad and their rates).
        U1, U2: road heights under the rear and front wheels [m]; dU1, dU2: rates [m/s]
            (see :func:`road_inputs`).
        f: traction at the rear wheel [N]; if None, solved from Eq. (14) (then r14 = 0).
    Returns:
        :class:`VehicleResiduals` (r14 [N], r16 [N], r18 [N m], f [N]). All residuals vanish
        when (q, qd, qdd) is a motion of the system; r16 and r18 equal Q_suspension - (M qdd
        + h) in the y and psi rows of the Lagrangian equations (vehicle weight excluded),
        with the traction moment added to the psi row.
    """
    q, qd, qdd = _unpack(q, "q"), _unpack(qd, "qd"), _unpack(qdd, "qdd")
    fx, fy, tau1 = interaction_wrench(p, q, qd, qdd)
    f_bal = float(eq14(p, q[2], fx, fy, ddx=qdd[0]))
    if f is None:
        f = f_bal
    r14 = float(f) - f_bal
    r16 = float(eq16(p, q[1], q[2], qd[1], qd[2], qdd[1], fx, fy, U1, U2, dU1, dU2))
    r18 = float(eq18(p, q[1], q[2], qd[1], qd[2], qdd[2], fx, fy, tau1, f, U1, U2, dU1, dU2))
    return VehicleResiduals(r14, r16, r18, float(f))


def end_effector(p: "Params", q):
    """End-effector position (X, Y) [m] in {S} from the corrected Eqs. (20)-(21).

    Args: q = [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].
    Returns: numpy array of shape (2,).
    """
    q = _unpack(q, "q")
    x, y, psi, t1, t2 = q
    return np.array([eq20(p, x, psi, t1, t2), eq21(p, y, psi, t1, t2)], dtype=float)


def generalized_forces(p: "Params", q, qd, qdd):
    """M(q) qdd + h(q, qd) assembled from the corrected closed forms (the hand-derived
    inverse dynamics; vehicle weight excluded, no suspension or traction).

    Rows: x: fx cos psi - fy sin psi + m_B ddx (Eq. 14 with the vehicle's inertia) [N];
    y: m_B ddy + fx sin psi + fy cos psi (Eq. 16) [N]; psi: I_G ddpsi - fx e + fy c + tau1
    (Eq. 18) [N m]; theta1, theta2: tau1 (Eq. 9), tau2 (Eq. A-20) [N m].

    Args: q, qd, qdd in minimal coordinates [x, y, psi, theta1, theta2] (m, rad, rates).
    """
    q, qd, qdd = _unpack(q, "q"), _unpack(qd, "qd"), _unpack(qdd, "qdd")
    fx, fy, tau1 = interaction_wrench(p, q, qd, qdd)
    _, tau2 = joint_torques(p, q, qd, qdd)
    s, c = np.sin(q[2]), np.cos(q[2])
    return np.array([fx * c - fy * s + p.m_B * qdd[0], p.m_B * qdd[1] + fx * s + fy * c,
                     p.I_G * qdd[2] - fx * p.e + fy * p.c + tau1, tau1, tau2])


def forward_dynamics(p: "Params", q, qd, tau):
    """qdd with M qdd + h = tau from the corrected closed forms: h = generalized_forces at
    qdd = 0, the columns of M by unit accelerations, then a dense solve (5 x 5).

    Args: q, qd [m, rad, rates]; tau generalized forces [N, N, N m, N m, N m].
    """
    q, qd, tau = _unpack(q, "q"), _unpack(qd, "qd"), _unpack(tau, "tau")
    h = generalized_forces(p, q, qd, np.zeros(5))
    M = np.column_stack([generalized_forces(p, q, qd, e) - h for e in np.eye(5)])
    return np.linalg.solve(M, tau - h)
