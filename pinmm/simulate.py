"""The tracking problem: the vehicle crosses the road while the end effector follows a line.

``method="exact"`` solves the servo-constraint formulation of MODEL.md: the state is
s = (y, psi, dy, dpsi); at each evaluation the arm pose comes from the inverse kinematics (so
the end effector is on the line by construction), the arm rates from the velocity constraint
J qd = v_des, and the accelerations and forces [ydd, psidd, theta1dd, theta2dd, tau1, tau2, f]
from the 7x7 linear system

    M(q)[:, 1:] qdd[1:] - S^T tau - f e_f = -(h(q, qd) - Q_s(q, qd))      (5 equations of motion)
    J(q)[:, 1:] qdd[1:]                   = a_des - dJ/dt qd               (2 tracking rows)

with xdd = 0, S selecting theta1, theta2 and e_f = [1, 0, b sin psi, 0, 0] (traction at the rear
axle). M, h - Q_s, J and dJ/dt qd come from Pinocchio (CRBA, RNEA with the suspension and the
vehicle-weight compensation as external wrenches, frame Jacobian, classical acceleration). The
system is solved by eliminating tau, f and the arm accelerations (a 2x2 Schur complement on
ydd, psidd); a vanishing determinant of that complement (the 7x7 system losing rank) stops the
run. The state is integrated by one of scipy's error-controlled integrators (``integrator``):
LSODA by default, whose variable-order Adams method needs about half the right-hand-side
evaluations of DOP853 here at equal accuracy, run through ``scipy.integrate.ode`` so that
LSODA itself interpolates the state at the sampling times; "DOP853", "RK45", "Radau", "BDF"
use the steppers of ``scipy.integrate.solve_ivp``.

``method="paper"`` is Section V of the paper: fixed steps, arm rates and accelerations from
finite differences of the inverse kinematics, iterated until the changes fall below epsilon.

``interaction=False``: the vehicle alone (m_B ydd = F1 + F2, I_G psidd = -b cos psi F1 +
(a - b) cos psi F2) while the arm follows the line by kinematics; its torques are then what the
actuators would need, computed from the arm's motion, but they do not act back on the vehicle.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import BDF, DOP853, LSODA, RK45, Radau

from ._checks import as_scalar
from .errors import InputError, ReachError, SimulationError, SingularityError
from .system.model import MobileManipulator
from .params import Params
from .results import SimulationResult
from .tasks import StraightLine, arm_inverse_kinematics

__all__ = ["simulate", "TrackingProblem", "METHODS", "SINGULAR_RCOND", "section_v_steps"]

METHODS = ("exact", "paper")
#: scipy steppers accepted by ``simulate(..., integrator=...)``.
INTEGRATORS = {"LSODA": LSODA, "DOP853": DOP853, "RK45": RK45, "Radau": Radau, "BDF": BDF}
#: Reciprocal condition (2 sigma_min / sigma_max estimate) of the Schur complement below which
#: the coupled system counts as singular.
SINGULAR_RCOND = 1e-9
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class _Singular(Exception):
    def __init__(self, t: float, rcond: float, y: float = 0.0, psi: float = 0.0):
        super().__init__(t, rcond)
        self.t, self.rcond, self.y, self.psi = t, rcond, y, psi


@dataclass
class _State:
    """Everything known at one instant (internal)."""
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray  # (tau1, tau2)
    f: float
    F: tuple
    power: np.ndarray  # (suspension, traction, actuators) [W]
    rcond: float  # reciprocal condition of the reduced servo system (nan without interaction)
    wrench: tuple = ()  # (fx, fy, tau1) of the base on link 1 at {0}, in {0}
    ee: np.ndarray | None = None  # end effector in {S} (Pinocchio)
    energy: float = math.nan  # kinetic + link gravity energy [J]
    row: tuple = ()  # all of the above as one flat row of floats (see ROW)

    #: Layout of ``row``: q (5), qd (5), qdd (5), tau (2), f, F (2), power (3), rcond,
    #: wrench (3), ee (2), energy: 30 floats.
    ROW = {"q": slice(0, 5), "qd": slice(5, 10), "qdd": slice(10, 15), "tau": slice(15, 17),
           "f": 17, "F": slice(18, 20), "power": slice(20, 23), "rcond": 23,
           "wrench": slice(24, 27), "ee": slice(27, 29), "energy": 29}

    @classmethod
    def from_row(cls, row: tuple) -> "_State":
        r = np.array(row)
        L = cls.ROW
        return cls(r[L["q"]], r[L["qd"]], r[L["qdd"]], r[L["tau"]], row[17], tuple(row[18:20]),
                   r[L["power"]], row[23], tuple(row[24:27]), r[L["ee"]], row[29], row)


class TrackingProblem:
    """The right-hand side of the tracking problem for one model, task and option set.

    Args:
        model: a :class:`MobileManipulator`.
        task: the end-effector task (``desired(t)`` -> position, velocity, acceleration).
        interaction: couple the arm's reactions into the vehicle (True) or not.
        elbow: +1 (theta2 > 0) or -1.
    """

    def __init__(self, model: MobileManipulator, task, interaction: bool = True, elbow: int = 1):
        self.mm = model
        self.p = model.params
        self.task = task
        self.interaction = bool(interaction)
        self.elbow = int(elbow)
        self.nfev = 0
        m = model.model
        self._m, self._d = m, model.data
        self._fee = model._fid["end_effector"]
        self._zero5 = np.zeros(5)
        self._j1 = model._jid["theta1"]
        self._weight = model._weight
        self._ab = self.p.a - self.p.b
        # scalar fast paths: the paper's road and a straight line (else the generic interfaces)
        from .road import HarmonicRoad
        road = model.road
        self._road = ((road.wavenumber, road.U0, road.phase) if type(road) is HarmonicRoad
                      else None)
        pp = self.p
        self._susp = (pp.v, pp.b, pp.a - pp.b, pp.k1, pp.k2, pp.c1, pp.c2)
        self._small_angle = model.deflection == "small_angle"
        # squared distances strictly inside the reach (the singular band excluded)
        from .tasks import SINGULARITY_TOL
        lo = abs(pp.l1 - pp.l2) + 2 * SINGULARITY_TOL
        hi = pp.l1 + pp.l2 - 2 * SINGULARITY_TOL
        self._ik = (pp.c, pp.e, pp.l1, pp.l2, lo * lo, hi * hi)
        if type(task) is StraightLine and task.v_f is not None:
            phi = math.atan(task.alpha)
            self._line = (math.cos(phi), math.sin(phi), task.v_f, task.alpha, task.beta)
        else:
            self._line = None

    # -- kinematics ---------------------------------------------------------------------
    def arm_pose(self, t: float, y: float, psi: float):
        """theta1, theta2 [rad] on the line at time t for vehicle heave y [m], pitch psi."""
        pos, vel, acc = self.task.desired(t)
        th1, th2 = arm_inverse_kinematics(self.p, self.p.v * t, y, psi, pos, self.elbow, t)
        return th1, th2, pos, vel, acc

    def _line_target(self, t: float):
        """(X, Y, dX, dY, ddX, ddY) of the task at t: a scalar fast path for StraightLine."""
        if self._line is not None:
            c, sn, v_f, alpha, beta = self._line
            X = v_f * t * c
            return X, alpha * X + beta, v_f * c, v_f * sn, 0.0, 0.0
        pos, vel, acc = self.task.desired(t)
        return (float(pos[0]), float(pos[1]), float(vel[0]), float(vel[1]), float(acc[0]),
                float(acc[1]))

    def _wheel_forces(self, x: float, y: float, psi: float, dy: float, dpsi: float):
        """(F1, F2) [N]: a scalar fast path of MobileManipulator.suspension_forces."""
        if self._road is None:
            q = np.array([x, y, psi, 0.0, 0.0])
            return self.mm._suspension(q, np.array([self.p.v, dy, dpsi, 0.0, 0.0]))
        k, U0, ph = self._road
        v, b, ab, k1, k2, c1, c2 = self._susp
        a1, a2 = k * (x - b) + ph, k * (x + ab) + ph
        U1, U2 = U0 * math.sin(a1), U0 * math.sin(a2)
        dU1, dU2 = U0 * k * math.cos(a1) * v, U0 * k * math.cos(a2) * v
        if self._small_angle:
            s1, s2, ds1, ds2 = b * psi, ab * psi, b * dpsi, ab * dpsi
        else:
            sp, cp = math.sin(psi), math.cos(psi)
            s1, s2, ds1, ds2 = b * sp, ab * sp, b * cp * dpsi, ab * cp * dpsi
        return (k1 * (U1 - y + s1) + c1 * (dU1 - dy + ds1),
                k2 * (U2 - y - s2) + c2 * (dU2 - dy - ds2))

    def evaluate(self, t: float, s, full: bool = False, _row: bool = False):
        """Derivative of s = (y, psi, dy, dpsi, W_susp, W_trac, W_act) at t; with ``full`` also
        the :class:`_State`. Raises ReachError / SingularityError / _Singular. ``nfev`` counts
        the integrator's calls (not the ``full`` ones used to sample the output)."""
        if not full:
            self.nfev += 1
        p, m, d = self.p, self._m, self._d
        y, psi, dy, dpsi = float(s[0]), float(s[1]), float(s[2]), float(s[3])
        v = p.v
        x = v * t
        X, Y, vX, vY, aX, aY = self._line_target(t)
        # inverse kinematics (inline fast path of tasks.arm_inverse_kinematics, which is called
        # for the error message whenever the target is out of reach or singular)
        c0, e0_, l1, l2, lo, hi = self._ik
        cp, sp = math.cos(psi), math.sin(psi)
        dx = X - (x + cp * c0 - sp * e0_)
        dyb = Y - (y + sp * c0 + cp * e0_)
        rx, ry = cp * dx + sp * dyb, -sp * dx + cp * dyb
        dd = rx * rx + ry * ry
        if not lo < dd < hi:
            th1, th2 = arm_inverse_kinematics(p, x, y, psi, (X, Y), self.elbow, t)
        else:
            c2 = (dd - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
            th2 = math.copysign(math.acos(c2), self.elbow)
            th1 = math.atan2(ry, rx) - math.atan2(l2 * math.sin(th2), l1 + l2 * c2)
        q = np.array([x, y, psi, th1, th2])
        (J00, J01, J02, J03, J04), (J10, J11, J12, J13, J14) = \
            pin.computeFrameJacobian(m, d, q, self._fee, _LWA)[:2].tolist()
        # arm rates from J qd = v_des
        det = J03 * J14 - J04 * J13
        r0 = vX - (J00 * v + J01 * dy + J02 * dpsi)
        r1 = vY - (J10 * v + J11 * dy + J12 * dpsi)
        g00, g01, g10, g11 = J14 / det, -J04 / det, -J13 / det, J03 / det  # G = J_arm^-1
        thd1 = g00 * r0 + g01 * r1
        thd2 = g10 * r0 + g11 * r1
        qd = np.array([v, dy, dpsi, thd1, thd2])
        # dJ/dt qd: classical acceleration of the end effector with qdd = 0
        pin.forwardKinematics(m, d, q, qd, self._zero5)
        aee = pin.getFrameClassicalAcceleration(m, d, self._fee, _LWA).linear
        e0, e1 = aX - aee[0], aY - aee[1]
        F1, F2 = self._wheel_forces(x, y, psi, dy, dpsi)
        if self.interaction:
            # b = h - Q_s: RNEA with the suspension and the weight compensation as fext
            # The external wrenches (vertical F1, F2 at the axle points and the upward m_B g at
            # the CoM) enter through their generalized force [0, F1 + F2 + m_B g,
            # (-b F1 + (a - b) F2) cos psi, 0, 0], which is exactly what Pinocchio's RNEA makes of
            # them as fext on the root (MobileManipulator.suspension_generalized_forces; checked
            # against J^T F in the tests): subtracting it here saves building a pin.Force per
            # call, the most expensive Python step of this function.
            b0, b1, b2, b3, b4 = pin.rnea(m, d, q, qd, self._zero5).tolist()
            b1 -= F1 + F2 + self._weight
            b2 -= (self._ab * F2 - p.b * F1) * cp
            Mu = pin.crba(m, d, q).tolist()  # upper triangle valid
            (M00, M01, M02, M03, M04), (_, M11, M12, M13, M14), (_, _, M22, M23, M24), \
                (_, _, _, M33, M34), (_, _, _, _, M44) = Mu
            bs = p.b * sp
            # rows y and (psi - b sin(psi) x): the traction f eliminated
            T01, T02, T03, T04 = M11, M12, M13, M14
            T11, T12 = M12 - bs * M01, M22 - bs * M02
            T13, T14 = M23 - bs * M03, M24 - bs * M04
            t0, t1 = b1, b2 - bs * b0
            # arm accelerations a_a = G e - (G J_b) a_b
            Ge0, Ge1 = g00 * e0 + g01 * e1, g10 * e0 + g11 * e1
            H00, H01 = g00 * J01 + g01 * J11, g00 * J02 + g01 * J12
            H10, H11 = g10 * J01 + g11 * J11, g10 * J02 + g11 * J12
            # Schur complement S a_b = rhs
            S00 = T01 - (T03 * H00 + T04 * H10)
            S01 = T02 - (T03 * H01 + T04 * H11)
            S10 = T11 - (T13 * H00 + T14 * H10)
            S11 = T12 - (T13 * H01 + T14 * H11)
            R0 = -(t0 + T03 * Ge0 + T04 * Ge1)
            R1 = -(t1 + T13 * Ge0 + T14 * Ge1)
            detS = S00 * S11 - S01 * S10
            rcond = 2.0 * abs(detS) / (S00 * S00 + S01 * S01 + S10 * S10 + S11 * S11)
            if not rcond > SINGULAR_RCOND:
                raise _Singular(t, rcond, y, psi)
            ydd = (S11 * R0 - S01 * R1) / detS
            psidd = (-S10 * R0 + S00 * R1) / detS
            th1dd = Ge0 - H00 * ydd - H01 * psidd
            th2dd = Ge1 - H10 * ydd - H11 * psidd
            # generalized forces S^T tau + f e_f = M qdd + b (rows x, theta1, theta2)
            f = M01 * ydd + M02 * psidd + M03 * th1dd + M04 * th2dd + b0
            tau1 = M13 * ydd + M23 * psidd + M33 * th1dd + M34 * th2dd + b3
            tau2 = M14 * ydd + M24 * psidd + M34 * th1dd + M44 * th2dd + b4
        else:
            ydd = (F1 + F2) / p.m_B
            psidd = (-p.b * F1 + (p.a - p.b) * F2) * cp / p.I_G
            c0, c1 = e0 - J01 * ydd - J02 * psidd, e1 - J11 * ydd - J12 * psidd
            th1dd = g00 * c0 + g01 * c1
            th2dd = g10 * c0 + g11 * c1
            f = tau1 = tau2 = 0.0  # the arm does not act back on the vehicle
        # powers [W]: suspension (vertical forces at the axle points), traction, actuators
        P_s = F1 * (dy - p.b * cp * dpsi) + F2 * (dy + (p.a - p.b) * cp * dpsi)
        P_f = f * (v + p.b * sp * dpsi)
        P_a = tau1 * thd1 + tau2 * thd2
        ds = np.array([dy, dpsi, ydd, psidd, P_s, P_f, P_a])
        if not full:
            return ds
        qdd = np.array([0.0, ydd, psidd, th1dd, th2dd])
        # one more RNEA with the actual accelerations: its joint-1 force is the interaction
        # wrench (in the link-1 frame, rotated theta1 from {0})
        gen = pin.rnea(m, d, q, qd, qdd).tolist()
        if not self.interaction:
            # what the actuators and the traction would need (rows theta1, theta2, x of
            # M qdd + h - Q_s; Q_s and the weight compensation have no such components)
            f, tau1, tau2 = gen[0], gen[3], gen[4]
            P_f = f * (v + p.b * sp * dpsi)
            P_a = tau1 * thd1 + tau2 * thd2
        f0, f1, _, _, _, n2 = d.f[self._j1].vector.tolist()
        c1, s1 = math.cos(th1), math.sin(th1)
        X_ee, Y_ee = pin.updateFramePlacement(m, d, self._fee).translation[:2].tolist()
        # kinetic and link-gravity potential energy (the vehicle's weight excluded)
        energy = (pin.computeKineticEnergy(m, d, q, qd) + pin.computePotentialEnergy(m, d, q)
                  - self._weight * y)
        row = (x, y, psi, th1, th2, v, dy, dpsi, thd1, thd2, 0.0, ydd, psidd, th1dd, th2dd,
               tau1, tau2, f, F1, F2, P_s, P_f, P_a, rcond if self.interaction else math.nan,
               c1 * f0 - s1 * f1, s1 * f0 + c1 * f1, n2, X_ee, Y_ee, energy)
        return (ds, row) if _row else (ds, _State.from_row(row))

    def rhs(self, t: float, s):
        """ds/dt for scipy (s = y, psi, dy, dpsi and three work integrals)."""
        return self.evaluate(t, s)

    def servo_system(self, t: float, s):
        """The 7x7 system (A, r) of the exact method at (t, s): A z = r with
        z = [ydd, psidd, theta1dd, theta2dd, tau1, tau2, f] (for tests and inspection)."""
        p = self.p
        y, psi, dy, dpsi = s[0], s[1], s[2], s[3]
        th1, th2, pos, vel, acc = self.arm_pose(t, y, psi)
        q = np.array([p.v * t, y, psi, th1, th2])
        J = self.mm.end_effector_jacobian(q)
        thd = np.linalg.solve(J[:, 3:], vel - J[:, :3] @ np.array([p.v, dy, dpsi]))
        qd = np.array([p.v, dy, dpsi, *thd])
        M = self.mm.mass_matrix(q)
        h = self.mm.bias_forces(q, qd)
        Qs = self.mm.suspension_generalized_forces(q, qd)
        dJqd = self.mm.end_effector_acceleration(q, qd, np.zeros(5))
        A = np.zeros((7, 7))
        A[:5, :4] = M[:, 1:]
        A[3, 4] = A[4, 5] = -1.0
        A[0, 6] = -1.0
        A[2, 6] = -p.b * math.sin(psi)
        A[5:, :4] = J[:, 1:]
        r = np.concatenate([Qs - h, acc - dJqd])
        return A, r


def _check_options(t_end, elbow, method, dt, rtol, atol, interaction):
    t_end = as_scalar(t_end, "t_end")
    if t_end <= 0:
        raise InputError(f"t_end = {t_end} [s] is invalid: must be > 0")
    if elbow not in (1, -1) or isinstance(elbow, bool):
        raise InputError(f"elbow = {elbow!r} is invalid: must be +1 (theta2 > 0) or -1")
    if method not in METHODS:
        raise InputError(f"method = {method!r} is invalid: must be one of {METHODS}")
    dt = as_scalar(dt, "dt")
    if dt <= 0:
        raise InputError(f"dt = {dt} [s] is invalid: must be > 0")
    if dt > t_end:
        raise InputError(f"dt = {dt} [s] is invalid: must be <= t_end = {t_end} s")
    rtol, atol = as_scalar(rtol, "rtol"), as_scalar(atol, "atol")
    if not 0 < rtol < 1:
        raise InputError(f"rtol = {rtol} is invalid: must lie in (0, 1)")
    if not atol > 0:
        raise InputError(f"atol = {atol} is invalid: must be > 0")
    if not isinstance(interaction, (bool, np.bool_)):
        raise InputError(f"interaction = {interaction!r} is invalid: must be True or False")
    return t_end, int(elbow), dt, rtol, atol


def simulate(task, params: Params | None = None, t_end: float = 10.0, interaction: bool = True,
             elbow: int = 1, method: str = "exact", dt: float = 0.01, y0=None,
             rtol: float = 1e-9, atol: float = 1e-12, *, model: MobileManipulator | None = None,
             road=None, deflection: str = "small_angle", epsilon: float = 0.01,
             max_iterations: int = 100, integrator: str = "LSODA",
             work_atol: float | None = None) -> SimulationResult:
    """Simulate the vehicle crossing the road while the end effector tracks ``task``.

    Args:
        task: a :class:`StraightLine` (its ``v_f`` None means ``params.v_f``).
        params: parameters (Table I by default); the vehicle travels at x = params.v t.
        t_end: duration [s] (> 0).
        interaction: with (True) or without (False) the arm's dynamic reaction on the vehicle.
        elbow: +1 (theta2 > 0) or -1 (theta2 < 0) inverse-kinematics branch.
        method: "exact" (servo constraint, error-controlled integration) or "paper" (Section V).
        dt: output sampling interval [s]; for "paper" also its fixed step.
        y0: initial (y [m], psi [rad], dy [m/s], dpsi [rad/s]); zeros by default.
        rtol, atol: integrator tolerances ("exact"); ``atol`` is absolute on the vehicle state
            (y [m], psi [rad], dy [m/s], dpsi [rad/s]).
        work_atol: absolute tolerance [J] on the three work integrals carried along for the
            energy balance (default: ``atol``).
        model: a prebuilt :class:`MobileManipulator` (must use ``params``); overrides ``road``
            and ``deflection``.
        road: road profile (default HarmonicRoad(U0, wavelength)).
        deflection: "small_angle" (default) or "exact" spring deflections.
        epsilon: convergence threshold of the "paper" iteration (the paper's 0.01).
        max_iterations: cap on the "paper" iterations per step.
        integrator: the scipy stepper of the exact method ("LSODA" default, "DOP853", "RK45",
            "Radau", "BDF").

    Returns:
        A :class:`SimulationResult`. If the target leaves the workspace, the arm becomes
        singular or the coupled equations lose rank, the run stops cleanly: the result keeps
        the samples computed so far and ``status`` / ``message`` say why.
    """
    if model is not None and not isinstance(model, MobileManipulator):
        raise InputError(f"model must be a pinmm.MobileManipulator, got {model!r}")
    if params is None:
        params = model.params if model is not None else Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    t_end, elbow, dt, rtol, atol = _check_options(t_end, elbow, method, dt, rtol, atol,
                                                  interaction)
    epsilon = as_scalar(epsilon, "epsilon")
    if not epsilon > 0:
        raise InputError(f"epsilon = {epsilon} is invalid: must be > 0 (the paper uses 0.01)")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) \
            or max_iterations < 1:
        raise InputError(f"max_iterations = {max_iterations!r} is invalid: must be an integer "
                         ">= 1")
    if work_atol is None:
        work_atol = atol
    work_atol = as_scalar(work_atol, "work_atol")
    if not work_atol > 0:
        raise InputError(f"work_atol = {work_atol} [J] is invalid: must be > 0")
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise InputError(f"integrator = {integrator!r} is invalid: must be one of "
                         f"{list(INTEGRATORS)}")
    if not hasattr(task, "desired"):
        raise InputError(f"task must have a desired(t) method (e.g. pinmm.StraightLine), got "
                         f"{task!r}")
    if isinstance(task, StraightLine):
        task = task.resolved(params)
    if y0 is None:
        y0 = np.zeros(4)
    else:
        from ._checks import as_vector
        y0 = as_vector(y0, "y0", 4)
    if model is None:
        model = MobileManipulator(params, deflection=deflection, road=road)
    elif not isinstance(model, MobileManipulator):
        raise InputError(f"model must be a pinmm.MobileManipulator, got {model!r}")
    elif model.params != params:
        raise InputError("model.params differ from params: pass one or the other")
    prob = TrackingProblem(model, task, interaction, elbow)
    # the initial arm pose must exist
    try:
        prob.arm_pose(0.0, y0[0], y0[1])
    except ReachError as exc:
        raise ReachError(f"the task is unreachable at the start: {exc}") from None
    n = int(math.floor(t_end / dt + 1e-9))
    t_grid = np.arange(n + 1) * dt
    start = time.perf_counter()
    if method == "exact":
        atols = np.array([atol] * 4 + [work_atol] * 3)
        if integrator == "LSODA":
            samples, status, message = _run_lsoda(prob, y0, t_grid, rtol, atols)
        else:
            samples, status, message = _run_exact(prob, y0, t_grid, t_end, rtol, atols,
                                                  INTEGRATORS[integrator])
    else:
        samples, status, message = _run_paper(prob, y0, t_grid, epsilon, max_iterations)
    wall = time.perf_counter() - start
    result = _assemble(prob, samples, status, message, method, dt, t_end, rtol, atol, y0, wall)
    result.road, result.deflection = model.road, model.deflection
    result.integrator = integrator if method == "exact" else ""
    result.epsilon = epsilon if method == "paper" else None
    result.extra["work_atol"] = work_atol
    return result


def _reach(prob: TrackingProblem, t: float, y: float, psi: float):
    """(distance of the target from the arm base, margin to the nearest reach limit, inner,
    outer) [m] at time t for the vehicle state (y, psi)."""
    p = prob.p
    pos = prob.task.desired(t)[0]
    cp, sp = math.cos(psi), math.sin(psi)
    bx = p.v * t + cp * p.c - sp * p.e
    by = y + sp * p.c + cp * p.e
    d = math.hypot(pos[0] - bx, pos[1] - by)
    outer, inner = p.l1 + p.l2, abs(p.l1 - p.l2)
    return d, min(outer - d, d - inner), inner, outer


def _stop_reason(exc: Exception, t: float, prob: TrackingProblem | None = None):
    if isinstance(exc, _Singular):
        msg = (f"the coupled equations became singular at t = {exc.t:.6g} s (reciprocal "
               f"condition {exc.rcond:.3g} of the 7x7 system's reduced form)")
        if prob is not None:
            d, margin, inner, outer = _reach(prob, exc.t, exc.y, exc.psi)
            msg += (f"; the end-effector target is {d:.6g} m from the arm base, {margin:.3g} m "
                    f"inside the edge of the reach [{inner:.6g}, {outer:.6g}] m")
        return ("singular", msg)
    if isinstance(exc, SingularityError):
        return ("arm singular", f"stopped near t = {t:.6g} s: {exc}")
    if isinstance(exc, ReachError):
        return ("left workspace", f"stopped near t = {t:.6g} s: {exc}")
    raise exc


def _integrator_failure(prob: TrackingProblem, solver, err, name: str = "") -> tuple[str, str]:
    """Classify an integrator failure: near the edge of the arm's workspace the servo
    accelerations grow without bound (like (reach - d)^-3/2), which is what stops the stepper."""
    t = solver.t
    d, margin, inner, outer = _reach(prob, t, solver.y[0], solver.y[1])
    if margin < 1e-2 * outer:
        return ("left workspace",
                f"stopped at t = {t:.6g} s: the end-effector target is {d:.6g} m from the arm "
                f"base, {margin:.3g} m from the edge of the reach [{inner:.6g}, {outer:.6g}] m; "
                "the arm accelerations needed to stay on the line grow without bound there "
                f"(integrator: {err})")
    return ("integrator failed", f"{name or type(solver).__name__} failed at t = {t:.6g} s: "
                                 f"{err}")


def _run_lsoda(prob: TrackingProblem, y0, t_grid, rtol, atol):
    """The exact method with LSODA through ``scipy.integrate.ode``: the same error-controlled
    Fortran LSODA as solve_ivp's, asked for the state at each sampling time (itask 1: LSODA
    steps past the time and interpolates its own Nordsieck history), which avoids solve_ivp's
    per-step Python dense-output objects (a third of the integration's cost here)."""
    from scipy.integrate import ode
    s0 = np.concatenate([y0, np.zeros(3)])
    try:
        prob.evaluate(0.0, s0)
    except _Singular as exc:
        raise SimulationError(f"the coupled equations are singular at the initial state "
                              f"(reciprocal condition {exc.rcond:.3g} <= {SINGULAR_RCOND:g})") from None
    solver = ode(prob.rhs).set_integrator("lsoda", rtol=rtol, atol=atol, nsteps=1_000_000)
    solver.set_initial_value(s0, 0.0)
    out = [s0]
    status, message = "finished", ""
    for k in range(1, t_grid.size):
        try:
            state = solver.integrate(t_grid[k])
        except (ReachError, _Singular) as exc:
            status, message = _stop_reason(exc, t_grid[k - 1], prob)
            break
        if not solver.successful():
            status, message = _integrator_failure(prob, solver, f"LSODA return code "
                                                  f"{solver.get_return_code()}", "LSODA")
            break
        out.append(state.copy())
    n = len(out)
    return (t_grid[:n].copy(), np.array(out)), status, message


def _run_exact(prob: TrackingProblem, y0, t_grid, t_end, rtol, atol, stepper):
    s0 = np.concatenate([y0, np.zeros(3)])
    out_t, out_s = [t_grid[0]], [s0]
    k = 1
    status, message = "finished", ""
    try:
        prob.evaluate(0.0, s0)
        solver = stepper(prob.rhs, 0.0, s0, t_end, rtol=rtol, atol=atol)
    except _Singular as exc:
        raise SimulationError(f"the coupled equations are singular at the initial state "
                              f"(reciprocal condition {exc.rcond:.3g} <= {SINGULAR_RCOND:g})") from None
    while k < t_grid.size:
        try:
            err = solver.step()
        except (ReachError, _Singular) as exc:
            status, message = _stop_reason(exc, solver.t, prob)
            break
        if solver.status == "failed":
            status, message = _integrator_failure(prob, solver, err)
            break
        t_hi = solver.t
        if t_grid[k] <= t_hi + 1e-12:  # samples in this step: one vectorised dense evaluation
            j = k
            while j < t_grid.size and t_grid[j] <= t_hi + 1e-12:
                j += 1
            ts = np.minimum(t_grid[k:j], t_hi)
            out_t.extend(t_grid[k:j])
            out_s.extend(solver.dense_output()(ts).T)
            k = j
        if solver.status == "finished":
            break
    return (np.array(out_t), np.array(out_s)), status, message


def _run_paper(prob: TrackingProblem, y0, t_grid, eps, max_iter):
    """Section V: fixed steps h, arm rates/accelerations by finite differences of the inverse
    kinematics, iterated until the changes of theta, dtheta, ddtheta are below eps."""
    p, mm = prob.p, prob.mm

    def vehicle_acc(t, s, arm):
        th, thd, thdd = arm
        q = np.array([p.v * t, s[0], s[1], th[0], th[1]])
        qd = np.array([p.v, s[2], s[3], thd[0], thd[1]])
        F1, F2 = mm._suspension(q, qd)
        if not prob.interaction:
            cp = math.cos(s[1])
            return np.array([(F1 + F2) / p.m_B, (-p.b * F1 + (p.a - p.b) * F2) * cp / p.I_G]), \
                q, qd, (F1, F2)
        # rows x, y, psi with the arm motion known: unknowns ydd, psidd, f
        mm._fext[1] = mm._fext_root(s[1], F1, F2, mm._weight)
        qdd0 = np.array([0.0, 0.0, 0.0, thdd[0], thdd[1]])
        bvec = pin.rnea(mm.model, mm.data, q, qd, qdd0, mm._fext)
        M = mm.mass_matrix(q)
        A = np.array([[M[0, 1], M[0, 2], -1.0],
                      [M[1, 1], M[1, 2], 0.0],
                      [M[2, 1], M[2, 2], -p.b * math.sin(s[1])]])
        z = np.linalg.solve(A, -bvec[:3])
        return z[:2], q, qd, (F1, F2)

    states, arms, nonconv, status, message = section_v_steps(
        t_grid, y0, lambda t, s, arm: vehicle_acc(t, s, arm)[0],
        lambda t, y, psi: prob.arm_pose(t, y, psi)[:2], eps, max_iter)
    prob.extra = {"nonconverged_steps": nonconv, "arms": arms}
    return (t_grid[:len(states)], np.array(states)), status, message


def section_v_steps(t_grid, s0, vehicle_acc, arm_pose, eps: float = 0.01, max_iter: int = 100):
    """The paper's Section V procedure (steps 1-8) on any vehicle equations.

    Args:
        t_grid: step times [s], equally spaced (the step h is t_grid[1] - t_grid[0]).
        s0: initial vehicle state (y [m], psi [rad], dy [m/s], dpsi [rad/s]).
        vehicle_acc: ``(t, s, (theta, dtheta, ddtheta)) -> (ydd, psidd)``: Eqs. (16), (18) solved
            for the vehicle accelerations with the arm motion given.
        arm_pose: ``(t, y, psi) -> (theta1, theta2)``: Eqs. (24), (25) (inverse kinematics).
        eps: step 7's threshold on the changes of theta, dtheta, ddtheta.
        max_iter: iteration cap per step.

    Returns:
        (states (list of s), arms (list of (theta, dtheta, ddtheta)), number of steps that hit
        the cap, status, message); the run stops at the first ReachError / LinAlgError.
    """
    h = t_grid[1] - t_grid[0]
    s = np.array(s0, dtype=float)
    th0 = np.array(arm_pose(t_grid[0], s[0], s[1]))
    arm = (th0, np.zeros(2), np.zeros(2))  # step 1: rates and accelerations zero
    states, arms = [s.copy()], [arm]
    status, message, nonconv = "finished", "", 0
    for k in range(1, t_grid.size):
        t0, t1 = t_grid[k - 1], t_grid[k]
        try:
            a0 = np.asarray(vehicle_acc(t0, s, arm))
            new = arm
            s1 = s + h * np.concatenate([s[2:], a0])  # explicit Euler predictor
            for _ in range(max_iter):
                # steps 4-5: integrate Eqs. (16), (18) over the step (trapezoidal rule) with
                # the current estimate of the arm motion at t1, then solve (24), (25)
                a1 = np.asarray(vehicle_acc(t1, s1, new))
                v1 = s[2:] + 0.5 * h * (a0 + a1)
                s1 = np.concatenate([s[:2] + 0.5 * h * (s[2:] + v1), v1])
                th = np.array(arm_pose(t1, s1[0], s1[1]))
                # step 6: arm rates and accelerations by backward differences
                thd = (th - arm[0]) / h
                thdd = (thd - arm[1]) / h
                # step 7: repeat until theta, dtheta, ddtheta change by less than epsilon
                change = max(np.max(np.abs(th - new[0])), np.max(np.abs(thd - new[1])),
                             np.max(np.abs(thdd - new[2])))
                new = (th, thd, thdd)
                if change < eps:
                    break
            else:
                nonconv += 1
        except ReachError as exc:
            status, message = _stop_reason(exc, t1)
            break
        except np.linalg.LinAlgError:
            status, message = "singular", f"the vehicle equations became singular at t = {t1:.6g} s"
            break
        s, arm = s1, new
        states.append(s.copy())
        arms.append(arm)
    return states, arms, nonconv, status, message


def _assemble(prob, samples, status, message, method, dt, t_end, rtol, atol, y0, wall):
    t, S = samples
    p, mm = prob.p, prob.mm
    N = t.size
    q = np.zeros((N, 5)); qd = np.zeros((N, 5)); qdd = np.zeros((N, 5))
    tau = np.zeros((N, 2)); f = np.zeros(N); Fs = np.zeros((N, 2)); wrench = np.zeros((N, 3))
    ee = np.zeros((N, 2)); des = np.zeros((N, 2)); work = np.zeros(N); energy = np.zeros(N)
    arms = getattr(prob, "extra", {}).get("arms") if method == "paper" else None
    rcond = np.full(N, math.nan)
    if method == "exact":
        rows = []
        evaluate = prob.evaluate
        for ti, si in zip(t.tolist(), S.tolist()):
            try:
                rows.append(evaluate(ti, si, True, True)[1])
            except (ReachError, _Singular) as exc:  # an interpolated sample past the edge
                status, message = _stop_reason(exc, ti, prob)
                break
        if rows:
            R, L = np.array(rows), _State.ROW
            q, qd, qdd, tau = R[:, L["q"]], R[:, L["qd"]], R[:, L["qdd"]], R[:, L["tau"]]
            f, Fs, rcond = R[:, L["f"]], R[:, L["F"]], R[:, L["rcond"]]
            wrench, ee, energy = R[:, L["wrench"]], R[:, L["ee"]], R[:, L["energy"]]
            work = S[:len(rows), 4] + S[:len(rows), 5] + S[:len(rows), 6]
            if prob._line is not None:  # the straight line, vectorised
                c, sn, v_f, alpha, beta = prob._line
                Xd = v_f * t[:len(rows)] * c
                des = np.column_stack([Xd, alpha * Xd + beta])
            else:
                des = np.array([prob.task.desired(ti)[0] for ti in t[:len(rows)]])
        N = len(rows)
    if method == "paper":  # the paper's arm estimates; forces from the model's public API
        for i in range(N):
            th, thd, thdd = arms[i]
            q[i] = [p.v * t[i], S[i, 0], S[i, 1], th[0], th[1]]
            qd[i] = [p.v, S[i, 2], S[i, 3], thd[0], thd[1]]
            # vehicle accelerations consistent with the paper's arm estimate
            if i > 0:
                qdd[i, 1:3] = (S[i, 2:4] - S[i - 1, 2:4]) / dt
            qdd[i, 3:] = thdd
            Fs[i] = mm.suspension_forces(q[i], qd[i])
            gen = mm.inverse_dynamics(q[i], qd[i], qdd[i])
            tau[i], f[i] = gen[3:], gen[0]
            wrench[i] = mm.interaction_wrench(q[i], qd[i], qdd[i])
            ee[i] = mm.end_effector(q[i])
            des[i] = prob.task.desired(t[i])[0]
            energy[i] = mm.kinetic_energy(q[i], qd[i]) + mm.gravity_potential_energy(q[i])
    if N < t.size:
        t, S = t[:N], S[:N]
        q, qd, qdd, tau, f, Fs, wrench = q[:N], qd[:N], qdd[:N], tau[:N], f[:N], Fs[:N], wrench[:N]
        ee, des, work, energy, rcond = ee[:N], des[:N], work[:N], energy[:N], rcond[:N]
    if method == "paper":
        # power integrated by the trapezoidal rule (the paper's scheme has no work integral)
        Pw = np.array([Fs[i, 0] * (qd[i, 1] - p.b * math.cos(q[i, 2]) * qd[i, 2])
                       + Fs[i, 1] * (qd[i, 1] + (p.a - p.b) * math.cos(q[i, 2]) * qd[i, 2])
                       + f[i] * (p.v + p.b * math.sin(q[i, 2]) * qd[i, 2])
                       + tau[i] @ qd[i, 3:] for i in range(N)])
        work = np.concatenate([[0.0], np.cumsum(0.5 * dt * (Pw[1:] + Pw[:-1]))])
    loads = Fs + np.array(p.static_preload)
    lift = None
    low = np.nonzero(np.min(loads, axis=1) <= 0.0)[0]
    if low.size:
        i = int(low[0])
        if i == 0:
            lift = 0.0
        else:  # linear interpolation of the first crossing
            w = np.min(loads[i - 1]), np.min(loads[i])
            lift = float(t[i - 1] + (t[i] - t[i - 1]) * w[0] / (w[0] - w[1]))
    err = np.linalg.norm(ee - des, axis=1)
    last = math.floor(t_end / dt + 1e-9) * dt  # the last sample time of the grid
    if status == "finished" and N and t[-1] < last - 1e-9 * max(1.0, last):
        status, message = "incomplete", f"stopped at t = {t[-1]:.6g} s"
    if status == "finished":
        message = f"reached t_end = {t_end:g} s"
    extra = {"rcond": rcond} if method == "exact" else {}
    if method == "paper":
        extra["nonconverged_steps"] = nc = prob.extra["nonconverged_steps"]
        if nc:
            message += (f"; the Section V iteration did not reach epsilon within the iteration "
                        f"cap in {nc} of {N - 1} steps")
    return SimulationResult(
        t=t, q=q, qd=qd, qdd=qdd, tau1=tau[:, 0], tau2=tau[:, 1], traction=f,
        fx=wrench[:, 0], fy=wrench[:, 1], suspension_forces=Fs, wheel_loads=loads, ee=ee,
        desired=des, ee_error=err, work=work, energy=energy, params=p, task=prob.task,
        interaction=prob.interaction, elbow=prob.elbow, method=method, dt=dt, t_end=t_end,
        rtol=rtol, atol=atol, y0=np.asarray(y0, dtype=float), status=status, message=message,
        lift_off=lift, nfev=prob.nfev, wall_time=wall, extra=extra)
