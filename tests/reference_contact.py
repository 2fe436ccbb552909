"""An independent reference for the servo-constrained mobile manipulator with unilateral wheel
contact (MODEL.md "Forces", "Road", "Wheel contact", "Task", "The arm under a controller").

Nothing here uses pinmm's model, formulations or integrators: the dynamics is a closed-form
Lagrangian of the point masses written afresh below (vehicle m_B, I_G at the CoM; m1, m2 at the
link midpoints; gravity on the links only, the vehicle's weight being carried by the spring
preload), the inverse kinematics is the 2R closed form, and the integration and event location
are scipy's explicit Runge-Kutta steppers (RK45 by default, DOP853 optional) driven one step at
a time with a small maximum step (2e-4 s by default), every lift-off / touchdown function
checked at every step (at the step's end and at interior points of its dense output) and located
by Brent's method on the dense output. The functions are thus sampled every <= 5e-5 s (a quarter
of the maximum step): a load that dips below 0 and recovers within less than that would go
unseen, which a rerun with a smaller ``max_step`` would show (both steppers run at the maximum
step here, so they share their step points; RK45 and DOP853 give the same events to 1e-14 s). A
flight starts at gap = 0 exactly: touchdown is armed once the gap has been > 0. Only
:class:`pinmm.Params` (a parameter record) is read from pinmm.

Model (SI units):

* q = [x, y, psi, theta1, theta2] [m, m, rad, rad, rad], x = v t prescribed (xdd = 0).
* Points in {S}: arm base O = (x, y) + h (cos(psi + gamma), sin(psi + gamma)), h = |(c, e)|,
  gamma = atan2(e, c); link-1 mass at O + l1/2 u(psi + theta1); joint 2 at O + l1 u(psi + theta1);
  link-2 mass at joint 2 + l2/2 u(psi + theta1 + theta2); end effector at joint 2 + l2 u(...),
  u(phi) = (cos phi, sin phi).
* M(q) = diag(m_B, m_B, I_G, 0, 0) + sum_j m_j J_j^T J_j, h(q, qd) = sum_j m_j J_j^T (Jdot_j qd
  + (0, g)): the equations of motion M qdd + h = Q with
  Q = [f, F1 + F2, -b cos(psi) F1 + (a - b) cos(psi) F2 + f b sin(psi), tau1, tau2].
* Suspension (wheel on the road): F_i = k_i (U_i - Ya_i) + c_i (dU_i - dYa_i), Ya_1 = y - b psi,
  Ya_2 = y + (a - b) psi ("small_angle", the default; "exact" uses sin psi), U the harmonic road
  U0 sin(2 pi X / lambda) under the nominal axle positions X1 = x - b, X2 = x + a - b.
* Unilateral contact: load N_i = N_s,i + F_i, N_s,1 = m_B g (a - b) / a, N_s,2 = m_B g b / a.
  A wheel lifts off when N_i falls to 0; airborne, the body feels F_i = -N_s,i and the wheel
  height follows dZ_i = dYa_i - (N_s,i + k_i (Z_i - Ya_i)) / c_i (Z_i = U_i at lift-off); it
  touches down when Z_i - U_i falls to 0. A wheel with N_i <= 0 at t = 0 starts airborne
  (an event (0, i, "lift-off")).
* Servo constraint (controller None): the state is (y, psi, dy, dpsi [, Z_i of the airborne
  wheels]); theta = IK of the line target at the vehicle pose (elbow +1: theta2 > 0),
  dtheta = J_th^-1 (v_des - J_b qd_b); the accelerations [ydd, psidd, th1dd, th2dd, tau1, tau2, f]
  solve the 5 equations of motion and J_ee qdd + Jdot_ee qd = a_des (= 0 on the line at
  constant speed). The servo margin det S / det S(0) = (det A7 / det J_th) / (same at t = 0);
  the run stops with status "impasse" when it falls to ``impasse_tol``.
* Without interaction: m_B ydd = F1 + F2, I_G psidd = -b cos(psi) F1 + (a - b) cos(psi) F2.
* Under PD + gravity compensation (``controller`` with kind "pd_gravity", kp [N m/rad],
  kd [N m s/rad]): the state is (y, psi, th1, th2, dy, dpsi, dth1, dth2 [, Z_i]); tau =
  kp (theta_d - theta) + kd (dtheta_d - dtheta) + g_theta(q) with theta_d, dtheta_d the IK of
  the target at the measured vehicle pose and velocity, g_theta the theta rows of the gravity
  vector; [ydd, psidd, th1dd, th2dd, f] solve the 5 equations of motion.

API: :func:`reference_run`.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import DOP853, RK45
from scipy.optimize import brentq

__all__ = ["reference_run", "Reference", "OutOfReach"]

_STEPPERS = {"DOP853": DOP853, "RK45": RK45}
#: interior points of every step at which the event functions are checked too (fractions)
_INTERIOR = (0.25, 0.5, 0.75)


class OutOfReach(Exception):
    """The line target is outside the arm's reach (or within 1e-6 m of a reach limit)."""


class Reference:
    """The model above for one parameter set; see :func:`reference_run` for the arguments."""

    def __init__(self, p, alpha: float = 0.0, beta: float = 1.2, v_f=None, elbow: int = 1,
                 interaction: bool = True, controller=None, deflection: str = "small_angle"):
        self.p = p
        self.alpha, self.beta = float(alpha), float(beta)
        self.v_f = float(p.v_f if v_f is None else v_f)
        self.elbow = int(elbow)
        self.interaction = bool(interaction)
        self.deflection = deflection
        self.h = math.hypot(p.c, p.e)
        self.gamma = math.atan2(p.e, p.c)
        self.kw = 2.0 * math.pi / p.wavelength
        phi = math.atan(self.alpha)
        self.dir = (math.cos(phi), math.sin(phi))
        # wheels: (x_body, k, c, preload N_s)
        self.wheel = ((-p.b, p.k1, p.c1, p.m_B * p.g * (p.a - p.b) / p.a),
                      (p.a - p.b, p.k2, p.c2, p.m_B * p.g * p.b / p.a))
        self.ctrl = None
        if controller is not None:
            kind = controller.get("kind") if isinstance(controller, dict) else \
                getattr(controller, "kind", None)
            if kind != "pd_gravity":
                raise NotImplementedError("the reference knows PD + gravity compensation only")
            kp = controller["kp"] if isinstance(controller, dict) else controller.kp
            kd = controller["kd"] if isinstance(controller, dict) else controller.kd
            kp, kd = np.broadcast_to(np.asarray(kp, float), 2), np.broadcast_to(
                np.asarray(kd, float), 2)
            self.ctrl = (float(kp[0]), float(kp[1]), float(kd[0]), float(kd[1]))
            if not self.interaction:
                raise NotImplementedError("controller runs without interaction")
        self.nfev = 0

    # ----------------------------------------------------------------------------- kinematics
    def target(self, t):
        """(X, Y, dX, dY) [m, m/s]: the line target in {S} at t [s]."""
        X = self.v_f * t * self.dir[0]
        return X, self.alpha * X + self.beta, self.v_f * self.dir[0], self.v_f * self.dir[1]

    def ik(self, t, y, psi):
        """(theta1, theta2) [rad] reaching the target at t [s] for the vehicle at (v t, y, psi)."""
        p = self.p
        X, Y, _, _ = self.target(t)
        x = p.v * t
        ox = x + self.h * math.cos(psi + self.gamma)
        oy = y + self.h * math.sin(psi + self.gamma)
        cp, sp = math.cos(psi), math.sin(psi)
        rx, ry = cp * (X - ox) + sp * (Y - oy), -sp * (X - ox) + cp * (Y - oy)
        d = math.hypot(rx, ry)
        if not (abs(p.l1 - p.l2) + 1e-6 < d < p.l1 + p.l2 - 1e-6):
            raise OutOfReach(f"target at {d:.9g} m from the arm base at t = {t:.9g} s")
        c2 = (d * d - p.l1 ** 2 - p.l2 ** 2) / (2 * p.l1 * p.l2)
        th2 = math.copysign(math.acos(c2), self.elbow)
        th1 = math.atan2(ry, rx) - math.atan2(p.l2 * math.sin(th2), p.l1 + p.l2 * c2)
        return th1, th2

    def kinematics(self, psi, th1, th2, dpsi, dth1, dth2):
        """Scalar closed forms for the link-1 mass (index 0), the link-2 mass (1) and the end
        effector (2): per point, its Jacobian columns of psi, theta1, theta2 as ((Jx, Jy),) * 3
        (the x, y columns are the identity) and Jdot qd = (ax, ay) [m/s^2]."""
        p = self.p
        a0, a1, a2 = psi + self.gamma, psi + th1, psi + th1 + th2
        w0, w1, w2 = dpsi, dpsi + dth1, dpsi + dth1 + dth2
        c0, s0, c1, s1, c2, s2 = (math.cos(a0), math.sin(a0), math.cos(a1), math.sin(a1),
                                  math.cos(a2), math.sin(a2))
        h = self.h
        out = []
        for r1, r2 in ((p.l1 / 2, 0.0), (p.l1, p.l2 / 2), (p.l1, p.l2)):
            # d/d(angle) of r u(A) is r (-sin A, cos A)
            n0 = (-h * s0, h * c0)
            n1 = (-r1 * s1, r1 * c1)
            n2 = (-r2 * s2, r2 * c2)
            col_th2 = n2
            col_th1 = (n1[0] + n2[0], n1[1] + n2[1])
            col_psi = (n0[0] + col_th1[0], n0[1] + col_th1[1])
            acc = (-(h * w0 * w0 * c0 + r1 * w1 * w1 * c1 + r2 * w2 * w2 * c2),
                   -(h * w0 * w0 * s0 + r1 * w1 * w1 * s1 + r2 * w2 * w2 * s2))
            out.append(((col_psi, col_th1, col_th2), acc))
        return out

    def dynamics(self, psi, th1, th2, dpsi, dth1, dth2):
        """(M (5, 5) as nested lists, h (5,) including the links' weight, J_ee columns of psi,
        theta1, theta2, Jdot_ee qd (2,), the gravity vector's theta rows (2,)).

        M = diag(m_B, m_B, I_G, 0, 0) + sum_j m_j J_j^T J_j and h = sum_j m_j J_j^T (Jdot_j qd
        + (0, g)) over the two link masses, whose Jacobians have the identity as x, y columns.
        """
        p = self.p
        pts = self.kinematics(psi, th1, th2, dpsi, dth1, dth2)
        g = p.g
        M00 = M11 = p.m_B
        M22 = p.I_G
        M01 = M02 = M03 = M04 = M12 = M13 = M14 = M23 = M24 = M33 = M34 = M44 = 0.0
        h0 = h1 = h2 = h3 = h4 = 0.0
        g3 = g4 = 0.0
        for m, ((cp, c1, c2), (ax, ay)) in ((p.m1, pts[0]), (p.m2, pts[1])):
            fy = ay + g
            M00 += m
            M11 += m
            M02 += m * cp[0]
            M03 += m * c1[0]
            M04 += m * c2[0]
            M12 += m * cp[1]
            M13 += m * c1[1]
            M14 += m * c2[1]
            M22 += m * (cp[0] * cp[0] + cp[1] * cp[1])
            M23 += m * (cp[0] * c1[0] + cp[1] * c1[1])
            M24 += m * (cp[0] * c2[0] + cp[1] * c2[1])
            M33 += m * (c1[0] * c1[0] + c1[1] * c1[1])
            M34 += m * (c1[0] * c2[0] + c1[1] * c2[1])
            M44 += m * (c2[0] * c2[0] + c2[1] * c2[1])
            h0 += m * ax
            h1 += m * fy
            h2 += m * (cp[0] * ax + cp[1] * fy)
            h3 += m * (c1[0] * ax + c1[1] * fy)
            h4 += m * (c2[0] * ax + c2[1] * fy)
            g3 += m * c1[1] * g
            g4 += m * c2[1] * g
        M = [[M00, M01, M02, M03, M04], [M01, M11, M12, M13, M14], [M02, M12, M22, M23, M24],
             [M03, M13, M23, M33, M34], [M04, M14, M24, M34, M44]]
        cols_e, acc_e = pts[2]
        return M, [h0, h1, h2, h3, h4], cols_e, acc_e, [g3, g4]

    def arm_rates(self, t, psi, th1, th2, dy, dpsi):
        """(dtheta1, dtheta2) [rad/s] keeping the end-effector velocity on the line's."""
        _, _, dX, dY = self.target(t)
        (cp, c1, c2), _ = self.kinematics(psi, th1, th2, 0.0, 0.0, 0.0)[2]
        rx = dX - self.p.v - cp[0] * dpsi
        ry = dY - dy - cp[1] * dpsi
        det = c1[0] * c2[1] - c2[0] * c1[1]
        return (c2[1] * rx - c2[0] * ry) / det, (-c1[1] * rx + c1[0] * ry) / det

    # ---------------------------------------------------------------------------- road, wheels
    def road(self, i, t):
        """(U_i [m], dU_i [m/s]) under wheel i (0 rear, 1 front) at t [s]."""
        X = self.p.v * t + self.wheel[i][0]
        ang = self.kw * X
        return self.p.U0 * math.sin(ang), self.p.U0 * self.kw * self.p.v * math.cos(ang)

    def axle(self, i, y, psi, dy, dpsi):
        """(Ya_i [m], dYa_i [m/s]): heave of axle point i."""
        xb = self.wheel[i][0]
        if self.deflection == "small_angle":
            return y + xb * psi, dy + xb * dpsi
        return y + xb * math.sin(psi), dy + xb * math.cos(psi) * dpsi

    def contact_force(self, i, t, y, psi, dy, dpsi):
        """F_i [N] of wheel i on the road (preload excluded)."""
        xb, k, c, _ = self.wheel[i]
        U, dU = self.road(i, t)
        Ya, dYa = self.axle(i, y, psi, dy, dpsi)
        return k * (U - Ya) + c * (dU - dYa)

    # ------------------------------------------------------------------------------ the state
    def layout(self):
        """(number of mechanical states, index of y, psi, dy, dpsi in the state)."""
        if self.ctrl is None:
            return 4, (0, 1, 2, 3)
        return 8, (0, 1, 4, 5)

    def wheel_forces(self, t, s, mode):
        """(F (2,) on the body [N], dZ of the state wheels [m/s], Z (2,) [m]) in ``mode``
        (airborne flags (rear, front)); airborne heights follow the mechanical state in
        (rear, front) order."""
        n, (iy, ip, idy, idp) = self.layout()
        y, psi, dy, dpsi = s[iy], s[ip], s[idy], s[idp]
        F, dZ, Z = [0.0, 0.0], [], [0.0, 0.0]
        j = n
        for i in (0, 1):
            xb, k, c, Ns = self.wheel[i]
            if not mode[i]:
                F[i] = self.contact_force(i, t, y, psi, dy, dpsi)
                Z[i] = self.road(i, t)[0]
                continue
            F[i] = -Ns
            Ya, dYa = self.axle(i, y, psi, dy, dpsi)
            if c > 0.0:
                Z[i] = s[j]
                j += 1
                dZ.append(dYa - (Ns + k * (Z[i] - Ya)) / c)
            else:
                Z[i] = Ya - Ns / k
        return F, dZ, Z

    def events(self, t, s, mode):
        """Event values (2,): the load N_i [N] of a wheel on the road, the gap Z_i - U_i [m]
        of an airborne one."""
        F, _, Z = self.wheel_forces(t, s, mode)
        return [Z[i] - self.road(i, t)[0] if mode[i] else self.wheel[i][3] + F[i]
                for i in (0, 1)]

    def servo_solve(self, t, y, psi, dy, dpsi, F, with_det=False):
        """(ydd, psidd, th1dd, th2dd, tau1, tau2, f, theta1, theta2, dtheta1, dtheta2, det A7 /
        det J_th (None unless ``with_det``)) of the servo-constrained system: the 7x7 linear
        system of the five equations of motion and the two end-effector acceleration rows."""
        p = self.p
        th1, th2 = self.ik(t, y, psi)
        dth1, dth2 = self.arm_rates(t, psi, th1, th2, dy, dpsi)
        M, h, (cp_, c1, c2), be, _ = self.dynamics(psi, th1, th2, dpsi, dth1, dth2)
        cps, sps = math.cos(psi), math.sin(psi)
        A = np.array([
            [M[0][1], M[0][2], M[0][3], M[0][4], 0.0, 0.0, -1.0],
            [M[1][1], M[1][2], M[1][3], M[1][4], 0.0, 0.0, 0.0],
            [M[2][1], M[2][2], M[2][3], M[2][4], 0.0, 0.0, -p.b * sps],
            [M[3][1], M[3][2], M[3][3], M[3][4], -1.0, 0.0, 0.0],
            [M[4][1], M[4][2], M[4][3], M[4][4], 0.0, -1.0, 0.0],
            [0.0, cp_[0], c1[0], c2[0], 0.0, 0.0, 0.0],
            [1.0, cp_[1], c1[1], c2[1], 0.0, 0.0, 0.0]])
        r = np.array([-h[0], F[0] + F[1] - h[1],
                      (-p.b * F[0] + (p.a - p.b) * F[1]) * cps - h[2], -h[3], -h[4],
                      -be[0], -be[1]])  # a_des = 0 on the line at constant speed
        z = np.linalg.solve(A, r)
        det = None
        if with_det:
            det = np.linalg.det(A) / (c1[0] * c2[1] - c2[0] * c1[1])
        return (*z.tolist(), th1, th2, dth1, dth2, det)

    def forward_solve(self, t, s, F):
        """(ydd, psidd, th1dd, th2dd, tau1, tau2, f) under the controller."""
        p = self.p
        y, psi, th1, th2, dy, dpsi, dth1, dth2 = s[:8]
        kp1, kp2, kd1, kd2 = self.ctrl
        d1, d2 = self.ik(t, y, psi)
        v1, v2 = self.arm_rates(t, psi, d1, d2, dy, dpsi)
        M, h, _, _, gth = self.dynamics(psi, th1, th2, dpsi, dth1, dth2)
        tau1 = kp1 * (d1 - th1) + kd1 * (v1 - dth1) + gth[0]
        tau2 = kp2 * (d2 - th2) + kd2 * (v2 - dth2) + gth[1]
        sps = math.sin(psi)
        A = np.array([
            [M[0][1], M[0][2], M[0][3], M[0][4], -1.0],
            [M[1][1], M[1][2], M[1][3], M[1][4], 0.0],
            [M[2][1], M[2][2], M[2][3], M[2][4], -p.b * sps],
            [M[3][1], M[3][2], M[3][3], M[3][4], 0.0],
            [M[4][1], M[4][2], M[4][3], M[4][4], 0.0]])
        r = np.array([-h[0], F[0] + F[1] - h[1],
                      (-p.b * F[0] + (p.a - p.b) * F[1]) * math.cos(psi) - h[2],
                      tau1 - h[3], tau2 - h[4]])
        z = np.linalg.solve(A, r).tolist()
        return z[0], z[1], z[2], z[3], tau1, tau2, z[4]

    def rhs(self, t, s, mode):
        """ds/dt in ``mode``."""
        self.nfev += 1
        p = self.p
        F, dZ, _ = self.wheel_forces(t, s, mode)
        if self.ctrl is not None:
            ydd, psidd, a1, a2 = self.forward_solve(t, s, F)[:4]
            return np.array([s[4], s[5], s[6], s[7], ydd, psidd, a1, a2, *dZ])
        y, psi, dy, dpsi = s[:4]
        if self.interaction:
            ydd, psidd = self.servo_solve(t, y, psi, dy, dpsi, F)[:2]
        else:
            self.ik(t, y, psi)  # the target must stay in reach
            ydd = (F[0] + F[1]) / p.m_B
            psidd = (-p.b * F[0] + (p.a - p.b) * F[1]) * math.cos(psi) / p.I_G
        return np.array([dy, dpsi, ydd, psidd, *dZ])

    def margin(self, t, s, mode):
        """det S(t, s) (up to a constant factor; the servo runs with interaction only)."""
        F, _, _ = self.wheel_forces(t, s, mode)
        return self.servo_solve(t, s[0], s[1], s[2], s[3], F, with_det=True)[-1]

    def sample(self, t, s, mode):
        """(y, psi, theta1, theta2, dy, dpsi, N1, N2, Z1, Z2) at (t, s)."""
        n, (iy, ip, idy, idp) = self.layout()
        y, psi, dy, dpsi = s[iy], s[ip], s[idy], s[idp]
        F, _, Z = self.wheel_forces(t, s, mode)
        if self.ctrl is None:
            th1, th2 = self.ik(t, y, psi)
        else:
            th1, th2 = s[2], s[3]
        N = [0.0 if mode[i] else self.wheel[i][3] + F[i] for i in (0, 1)]
        return (y, psi, th1, th2, dy, dpsi, N[0], N[1], Z[0], Z[1])


def _switch(ref, t, s, mode, wheel):
    """(new mode, new state) after wheel ``wheel`` switches at t [s]."""
    n, _ = ref.layout()
    mech, heights = list(s[:n]), list(s[n:])
    Z = {}
    j = 0
    for i in (0, 1):
        if mode[i] and ref.wheel[i][2] > 0.0:
            Z[i] = heights[j]
            j += 1
    new = list(mode)
    new[wheel] = not mode[wheel]
    if new[wheel]:
        Z[wheel] = ref.road(wheel, t)[0]  # lift-off: Z = U
    else:
        Z.pop(wheel, None)  # touchdown: contact resumes with Z = U
    hs = [Z[i] for i in (0, 1) if new[i] and ref.wheel[i][2] > 0.0]
    return tuple(new), np.array(mech + hs, dtype=float)


def reference_run(params_kwargs=None, t_end: float = 8.0, interaction: bool = True,
                  controller=None, *, alpha: float = 0.0, beta: float = 1.2, elbow: int = 1,
                  deflection: str = "small_angle", dt: float = 0.01, max_step: float = 2e-4,
                  rtol: float = 1e-10, atol: float = 1e-12, method: str = "RK45",
                  impasse_tol: float = 1e-2, xtol: float = 1e-13) -> dict:
    """Run the reference model (module docstring) from rest (y = psi = dy = dpsi = 0, the arm
    on the line) over [0, t_end] with located lift-offs and touchdowns.

    Args:
        params_kwargs: keyword arguments of :class:`pinmm.Params` (Table I by default) or a
            Params.
        t_end: duration [s].
        interaction: the coupled system (True) or the vehicle alone under the arm (False).
        controller: None (servo constraint), or a PD + gravity controller: a
            ``pinmm.control.PDGravity`` or ``{"kind": "pd_gravity", "kp": .., "kd": ..}``
            (kp [N m/rad], kd [N m s/rad], one value or one per joint).
        alpha [m/m], beta [m]: the line Y = alpha X + beta (Example 1 by default).
        elbow: +1 (theta2 > 0) or -1; deflection: "small_angle" or "exact".
        dt: output sampling interval [s] (the samples never influence the integration).
        max_step [s], rtol, atol, method ("DOP853" or "RK45"): the integrator.
        impasse_tol: stop ("impasse") where det S / det S(0) falls to this (servo, interaction).
        xtol: Brent's tolerance on event times [s].

    Returns:
        dict with ``events`` [(t [s], wheel 0 rear / 1 front, "lift-off" | "touchdown")] in
        time order, a wheel airborne at t = 0 giving (0.0, i, "lift-off"); ``airborne_time``
        (2,) [s] per wheel; ``status`` ("finished", "impasse", "left workspace"); ``stop_time``
        [s]; samples on the grid 0, dt, ..: ``t`` [s], ``y`` [m], ``psi``, ``theta1``,
        ``theta2`` [rad], ``dy`` [m/s], ``dpsi`` [rad/s], ``wheel_loads`` (n, 2) [N],
        ``wheel_heights`` (n, 2) [m]; ``nsteps``, ``nfev``, ``wall_s`` [s].
    """
    from pinmm import Params  # a parameter record only

    t_start = time.perf_counter()
    if params_kwargs is None:
        p = Params()
    elif isinstance(params_kwargs, Params):
        p = params_kwargs
    else:
        p = Params(**params_kwargs)
    ref = Reference(p, alpha, beta, None, elbow, interaction, controller, deflection)
    Stepper = _STEPPERS[method]
    n_mech, _ = ref.layout()
    # initial state: vehicle at rest, arm on the line with consistent rates
    s = np.zeros(n_mech)
    if ref.ctrl is not None:
        th1, th2 = ref.ik(0.0, 0.0, 0.0)
        s[2], s[3] = th1, th2
        s[6], s[7] = ref.arm_rates(0.0, 0.0, th1, th2, 0.0, 0.0)
    mode = (False, False)
    events = []
    for i, val in enumerate(ref.events(0.0, s, mode)):
        if val <= 0.0:
            mode, s = _switch(ref, 0.0, s, mode, i)
            events.append((0.0, i, "lift-off"))
    det0 = ref.margin(0.0, s, mode) if (interaction and ref.ctrl is None) else None

    grid = np.arange(0.0, t_end + 0.5 * dt, dt)
    grid = grid[grid <= t_end + 1e-12]
    samples = []
    k_next = 0
    t = 0.0
    status, nsteps = "finished", 0
    # armed[i]: the event function of wheel i has been > 0 since its last switch
    armed = [v > 0.0 for v in ref.events(0.0, s, mode)]

    def emit(upto, sol, inclusive):
        nonlocal k_next
        while k_next < grid.size and (grid[k_next] < upto or (inclusive and
                                                               grid[k_next] <= upto)):
            tk = grid[k_next]
            samples.append((tk, *ref.sample(tk, sol(tk), cur_mode)))
            k_next += 1

    try:
        while t < t_end:
            cur_mode = mode
            fun = (lambda tt, ss, m=mode: ref.rhs(tt, ss, m))
            if k_next < grid.size and grid[k_next] <= t:  # the sample at the segment start
                samples.append((grid[k_next], *ref.sample(grid[k_next], s, mode)))
                k_next += 1
            solver = Stepper(fun, t, s, t_end, max_step=max_step, rtol=rtol, atol=atol)
            hit = None
            while solver.status == "running":
                t0 = solver.t
                msg = solver.step()
                if solver.status == "failed":
                    raise RuntimeError(f"integrator failed at t = {solver.t}: {msg}")
                nsteps += 1
                t1 = solver.t
                sol = solver.dense_output()
                pts = [t0 + f * (t1 - t0) for f in _INTERIOR] + [t1]
                # the first crossing of any wheel's function over the step's points
                prev_t = t0
                for tp in pts:
                    sp = sol(tp) if tp != t1 else solver.y
                    vals = ref.events(tp, sp, mode)
                    cands = []
                    for i in (0, 1):
                        if armed[i] and vals[i] <= 0.0:
                            cands.append(i)
                    if cands:
                        best = None
                        for i in cands:
                            g = (lambda tt, i=i: ref.events(tt, sol(tt), mode)[i])
                            te = prev_t if g(prev_t) <= 0.0 else brentq(g, prev_t, tp,
                                                                         xtol=xtol, rtol=1e-15)
                            if best is None or te < best[0]:
                                best = (te, i)
                        hit = best
                        break
                    for i in (0, 1):
                        if vals[i] > 0.0:
                            armed[i] = True
                        elif not armed[i] and vals[i] < 0.0:
                            raise RuntimeError(
                                f"wheel {i}'s event function went negative without being "
                                f"positive after its switch (t = {tp!r}): a step too long")
                    prev_t = tp
                if hit is not None:
                    te, i = hit
                    emit(te, sol, inclusive=False)
                    se = sol(te)
                    events.append((float(te), i, "touchdown" if mode[i] else "lift-off"))
                    mode, s = _switch(ref, te, se, mode, i)
                    armed = [armed[j] if j != i else False for j in (0, 1)]
                    t = te
                    break
                if det0 is not None and ref.margin(t1, solver.y, mode) / det0 <= impasse_tol:
                    g = (lambda tt: ref.margin(tt, sol(tt), mode) / det0 - impasse_tol)
                    te = brentq(g, t0, t1, xtol=xtol)
                    emit(te, sol, inclusive=True)
                    status, t = "impasse", te
                    raise StopIteration
                emit(t1, sol, inclusive=True)
                t, s = t1, solver.y.copy()
    except StopIteration:
        pass
    except OutOfReach:
        status = "left workspace"

    # airborne time per wheel
    air = [0.0, 0.0]
    start = [None, None]
    for te, i, kind in events:
        if kind == "lift-off":
            start[i] = te
        else:
            air[i] += te - start[i]
            start[i] = None
    for i in (0, 1):
        if start[i] is not None:
            air[i] += t - start[i]
    arr = np.array([row[1:] for row in samples]) if samples else np.zeros((0, 10))
    return {
        "events": events, "airborne_time": np.array(air), "status": status,
        "stop_time": float(t), "t": np.array([row[0] for row in samples]),
        "y": arr[:, 0], "psi": arr[:, 1], "theta1": arr[:, 2], "theta2": arr[:, 3],
        "dy": arr[:, 4], "dpsi": arr[:, 5], "wheel_loads": arr[:, 6:8],
        "wheel_heights": arr[:, 8:10], "nsteps": nsteps, "nfev": ref.nfev,
        "wall_s": time.perf_counter() - t_start,
    }
