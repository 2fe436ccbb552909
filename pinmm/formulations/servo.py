"""The servo-constraint formulation: the end effector tracks its line exactly (MODEL.md, "Task").

The state is s = (y, psi, dy, dpsi) plus three work integrals (external forces, traction,
actuators) [m, rad, m/s, rad/s, J, J, J]. At each evaluation the arm pose comes from the
inverse kinematics (:mod:`pinmm.kinematics`, so the end effector is on the line by
construction), the arm rates from the velocity constraint J qd = v_des, and the accelerations
and forces z = [ydd, psidd, theta1dd, theta2dd, tau1, tau2, f] from the 7x7 linear system

    M(q)[:, 1:] qdd[1:] - S^T tau - f e_f = Q(q, qd) - h(q, qd)     (5 equations of motion)
    J(q)[:, 1:] qdd[1:]                   = a_des - dJ/dt qd         (2 tracking rows)

with xdd = 0, S selecting theta1, theta2, e_f = [1, 0, b sin psi, 0, 0] (the traction
element's direction) and Q the generalized force of the force elements
(:mod:`pinmm.system.forces`: suspension, weight compensation, the user's). M, h, J and
dJ/dt qd come from Pinocchio (CRBA, RNEA, frame Jacobian, classical acceleration).

The system is solved by eliminating tau, f and the arm accelerations: a 2x2 Schur complement
S on (ydd, psidd), the vehicle's effective inertia under the servo-constrained arm (equal to
the full 7x7 solve, tested). Its determinant, normalised by its value at the start of a run,
is the **servo margin**: where it vanishes (an *impasse*), no finite torques keep the end
effector on the line, and no solution continues past that point.

``interaction=False``: the vehicle alone (m_B ydd = Q_y, I_G psidd = Q_psi of the external
forces without the weight compensation) while the arm follows the line by kinematics; its
torques are then what the actuators would need, computed from the arm's motion, but they do not
act back on the vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ReachError, SimulationError
from ..kinematics import (MATH_ON_ARRAYS, elbow_angles, inside_reach_arrays,
                          target_in_arm_frame)
from ..system.events import Event, EventFunction, Mode
from ..system.forces import SpringDamper, WeightCompensation, call_force
from ..system.model import MobileManipulator
from ..tasks import target_arrays
from .base import IN_CONTACT, Formulation
from .kernels import (arm_accelerations, schur_complement, schur_determinant,
                      servo_solve)
from .vehicle import vehicle_alone_accelerations

__all__ = ["ServoProblem", "ServoState", "servo_matrix", "servo_row_layout", "SINGULAR_RCOND",
           "Singular", "IMPASSE_TOL", "schur_complement", "schur_determinant", "servo_solve",
           "arm_accelerations"]

#: Default threshold of the servo margin det S / det S(0) at which a run stops (impasse).
IMPASSE_TOL = 1e-2
_IMPASSE = Event("impasse", None, "stop")

#: Reciprocal condition (2 |det| / ||S||_F^2) of the Schur complement below which the coupled
#: system counts as numerically singular (a guard against dividing by zero; the impasse event
#: of :mod:`pinmm.integrate` stops a run long before).
SINGULAR_RCOND = 1e-9
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_WORLD = pin.Convention.WORLD
_LOCAL = pin.Convention.LOCAL


class Singular(Exception):
    """The coupled system is numerically singular at time t [s] and vehicle state (y [m],
    psi [rad]) (internal signal): ``rcond`` is the Schur complement's reciprocal condition,
    ``margin`` the servo margin det S / det S(0) there."""

    def __init__(self, t: float, rcond: float, y: float = 0.0, psi: float = 0.0,
                 margin: float = math.nan):
        """t: time [s]; rcond: the Schur complement's reciprocal condition; y [m], psi [rad]: the
        vehicle state; margin: the servo margin det S / det S(0) there."""
        super().__init__(t, rcond)
        self.t, self.rcond, self.y, self.psi, self.margin = t, rcond, y, psi, margin


def servo_row_layout(n: int) -> dict:
    """The layout of a servo sample row for n arm joints: q, qd, qdd (3 + n each), tau (n),
    f, F (2), power (3), rcond, wrench (3), ee (2), energy, det, wheel heights Z (2),
    airborne flags (2), and for n = 3 the tool angle phi [rad] in {S}: 35 floats for n = 2,
    40 for n = 3."""
    k = 3 + n
    o = 3 * k + n
    L = {"q": slice(0, k), "qd": slice(k, 2 * k), "qdd": slice(2 * k, 3 * k),
         "tau": slice(3 * k, o), "f": o, "F": slice(o + 1, o + 3),
         "power": slice(o + 3, o + 6), "rcond": o + 6, "wrench": slice(o + 7, o + 10),
         "ee": slice(o + 10, o + 12), "energy": o + 12, "det": o + 13,
         "Z": slice(o + 14, o + 16), "airborne": slice(o + 16, o + 18)}
    if n == 3:
        L["phi"] = o + 18
    L["size"] = o + 18 + (n == 3)
    return L


@dataclass
class ServoState:
    """Everything known at one instant of a servo run (n arm joints).

    Attributes: ``q``, ``qd``, ``qdd`` (3 + n,) [m, rad and rates]; ``tau`` (tau_1 .. tau_n)
    [N m]; ``f`` traction [N]; ``F`` (F1, F2) suspension forces [N]; ``power`` (external
    forces, traction, actuators) [W]; ``rcond`` of the Schur complement; ``det`` its
    determinant [kg^2 m^2] (nan without interaction); ``wrench`` (fx [N], fy [N], tau1 [N m])
    of the base on link 1 at {0}, in {0}; ``ee`` end effector in {S} [m]; ``energy`` kinetic
    + link gravity energy [J]; ``row`` all of it as one flat tuple (layout ``ROW`` for the
    paper's arm, :func:`servo_row_layout` for n joints)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    f: float
    F: tuple
    power: np.ndarray
    rcond: float
    det: float
    wrench: tuple
    ee: np.ndarray
    energy: float
    row: tuple

    #: Layout of ``row`` for the paper's arm (n = 2): q (5), qd (5), qdd (5), tau (2), f,
    #: F (2), power (3), rcond, wrench (3), ee (2), energy, det, wheel heights Z (2), airborne
    #: flags (2): 35 floats.
    ROW = {k: v for k, v in servo_row_layout(2).items() if k != "size"}

    @classmethod
    def from_row(cls, row: tuple, n: int = 2) -> "ServoState":
        """row: the flat tuple of :func:`servo_row_layout` (n arm joints)."""
        r = np.array(row)
        L = servo_row_layout(n)
        return cls(r[L["q"]], r[L["qd"]], r[L["qdd"]], r[L["tau"]], row[L["f"]],
                   tuple(row[L["F"]]), r[L["power"]], row[L["rcond"]], row[L["det"]],
                   tuple(row[L["wrench"]]), r[L["ee"]], row[L["energy"]], row)


def servo_matrix(M: np.ndarray, J: np.ndarray, e_f: np.ndarray) -> np.ndarray:
    """The matrix of MODEL.md's servo system (7x7 for n = 2 arm joints, 3 + 2 n square),
    unknowns z = [ydd, psidd, theta_1dd .. theta_ndd, tau_1 .. tau_n, f]: rows 0 .. 2 + n
    M[:, 1:] qdd[1:] - S^T tau - e_f f (equations of motion), the last n rows J[:, 1:] qdd[1:]
    (the task: X, Y and for n = 3 the tool angle). ``M`` (3 + n, 3 + n) mass matrix [kg, kg m,
    kg m^2], ``J`` (n, 3 + n) task Jacobian in {S}, ``e_f`` (3 + n,) traction direction."""
    k = M.shape[0]
    n = k - 3
    A = np.zeros((k + n, k + n))
    A[:k, :k - 1] = M[:, 1:]
    for i in range(n):
        A[3 + i, k - 1 + i] = -1.0
    A[:k, -1] = -np.asarray(e_f, dtype=float)
    A[k:, :k - 1] = J[:, 1:]
    return A


class ServoProblem(Formulation):
    """The right-hand side of the servo-constrained tracking problem for one model, task and
    option set.

    Args:
        model, task, interaction, elbow, forces, contact: as for
            :class:`pinmm.formulations.base.Formulation` (the model with its force elements,
            the end-effector task, the arm's reaction on the vehicle or not, the elbow branch
            +1 or -1, another force set, "unilateral" or "bilateral" contact).
        impasse_tol: the servo margin det S / det S(0) [-] at which the impasse event stops a
            run (0 < impasse_tol < 1).

    Attributes:
        nfev: right-hand-side evaluations by the integrator.
        det0: the Schur determinant at the run's start (set by :meth:`set_reference`), the
            normalisation of :meth:`margin`.
        row_layout: :func:`servo_row_layout` of the arm's n joints.
    """

    #: Size of the state without the airborne wheels' heights (y, psi, dy, dpsi, 3 works).
    n_base = 7
    #: The formulation's own exception that stops a run (besides the arm's reach).
    faults = (Singular,)

    def __init__(self, model: MobileManipulator, task, interaction: bool = True, elbow: int = 1,
                 forces=None, contact: str = "unilateral", impasse_tol: float = IMPASSE_TOL):
        super().__init__(model, task, interaction, elbow, forces, contact)
        self.impasse_tol = float(impasse_tol)
        self.det0 = math.nan
        self.last_det = math.nan
        self.row_layout = servo_row_layout(self.n)
        #: a URDF arm's joint angles at the start (set by :meth:`start`): each angle of the
        #: closed-form inverse kinematics is brought within pi of it, so that the angles of a
        #: run stay continuous (no 2 pi jumps); None for the paper's arm
        self.near = None
        # vertical point forces on the vehicle (rear, front, [weight], user's)
        self._pf = self.forces.vehicle_point_forces(include_weight=self.interaction)
        self._pf_work = tuple(not getattr(e, "cancels_vehicle_weight", False) for e in self._pf)
        self._point_forces = self.contact.point_force_sum(self._pf, self._pf_work)
        # the sampled outputs on arrays: the paper's arm (its inverse kinematics on arrays)
        # with pinmm's point forces only (a user's force element may not take arrays: those
        # runs, and a URDF arm's, are sampled one sample at a time)
        self._vector_samples = self.paper_arm and not self._gf and all(
            type(e) in (SpringDamper, WeightCompensation) for e in self._pf)

    # -- the right-hand side -------------------------------------------------------------
    def set_reference(self, t: float, s, mode: Mode = IN_CONTACT) -> float:
        """Evaluate at (t [s], s) in ``mode`` and keep its Schur determinant as the margin's
        reference."""
        self.evaluate(t, s, full=True, mode=mode)
        self.det0 = self.last_det
        return self.det0

    def margin(self, t: float, s, mode: Mode = IN_CONTACT) -> float:
        """The servo margin det S(t, s) / det S(t0, s0) [-] (1 at the start; 0 at an
        impasse; nan without interaction) at time t [s], state s, in ``mode``. Not counted in
        ``nfev``."""
        return self.evaluate(t, s, full="margin", mode=mode) / self.det0

    def _margin_det(self, t: float, y: float, psi: float) -> float:
        """det S at (t [s], y [m], psi [rad]) alone (the impasse event, not the integration):
        CRBA in the WORLD convention leaves the frame Jacobians in the data (one pass; M to an
        ulp of the right-hand side's)."""
        m, d = self._m, self._d
        X, Y = self.line_target(t)[:2]
        theta = self._ik(self.p.v * t, y, psi, X, Y, t, self.near)
        q = np.array([self.p.v * t, y, psi, *theta])
        Mu = pin.crba(m, d, q, _WORLD).tolist()  # upper triangle valid
        J = self.task_rows(pin.getFrameJacobian(m, d, self._fee, _LWA))
        k = self._k
        detS = schur_determinant(k.schur_complement(Mu, self._b * math.sin(psi),
                                                    k.arm_inverse(J), J)[2])[0]
        self.last_det = detS
        return detS

    def rhs(self, t: float, s, mode: Mode = IN_CONTACT, _full: bool = False):
        """ds/dt (an array) of s = (y, psi, dy, dpsi, W_ext, W_trac, W_act, airborne wheel
        heights) at t [s] in ``mode``: the integrator's call, counted in ``nfev``. With
        ``_full`` (:meth:`evaluate`'s, not counted) also what the sampled outputs need,
        (ds, (theta, q, qd, thd, thdd, tau, f, Fp, P_ext, P_a, rcond, detS, Qg)). Raises
        ReachError / SingularityError (the arm) or :class:`Singular`."""
        if not _full:
            self.nfev += 1
        y, psi, dy, dpsi = s.tolist()[:4] if type(s) is np.ndarray else \
            (float(s[0]), float(s[1]), float(s[2]), float(s[3]))
        m, d = self._m, self._d
        v = self._v
        x = v * t
        target = self.line_target(t)
        theta, q, qd, thd, G, J, e = self.arm_motion(t, y, psi, dy, dpsi, target, self.near)
        cp, sp = math.cos(psi), math.sin(psi)
        k = self._k
        # force elements: vertical point forces on the vehicle summed as scalars (force Fv,
        # moment Mv about the CoM, power P_ext), the others as generalized forces
        Fv, Mv, P_ext, Fp, dZ = self._point_forces(mode.airborne, t, s, self.n_base, x, y,
                                                   psi, v, dy, dpsi, cp)
        Qg = None
        if self._gf:
            Qg = np.zeros(3 + self.n)
            for el in self._gf:
                Qg += call_force(el, t, q, qd)
            P_ext += float(Qg @ qd)
        if self.interaction:
            Mu = pin.crba(m, d, q, _LOCAL).tolist()  # upper triangle valid
            # b = h - Q: RNEA minus the generalized forces of the elements
            b = pin.rnea(m, d, q, qd, self._zero5).tolist()
            b[1] -= Fv
            b[2] -= Mv * cp
            if Qg is not None:
                b = [bi - Qi for bi, Qi in zip(b, Qg.tolist())]
            # the Schur complement, its determinant (the margin), the solve, the power
            detS, rcond, sol = k.servo_rhs(Mu, self._b * sp, G, J, e, b, thd, SINGULAR_RCOND)
            self.last_det = detS
            if sol is None:
                raise Singular(t, rcond, y, psi, detS / self.det0)
            ydd, psidd, thdd, f, tau, P_a = sol
        else:
            detS = rcond = math.nan
            Qv = (0.0, Fv, Mv * cp) if Qg is None else (0.0, Fv + Qg[1], Mv * cp + Qg[2])
            ydd, psidd = vehicle_alone_accelerations(self.p, Qv)
            thdd = k.arm_accelerations(G, e, J, ydd, psidd)
            f, tau = 0.0, (0.0,) * self.n  # the arm does not act back on the vehicle
            P_a = k.power(tau, thd)
        # powers [W]: external forces, traction, actuators
        ds = np.array([dy, dpsi, ydd, psidd, P_ext, self._traction.power(psi, v, dpsi, f), P_a,
                       *dZ])
        if not _full:
            return ds
        return ds, (theta, q, qd, thd, thdd, tau, f, Fp, P_ext, P_a, rcond, detS, Qg)

    def evaluate(self, t: float, s, full: bool = False, _row: bool = False,
                 mode: Mode = IN_CONTACT):
        """Derivative of s = (y, psi, dy, dpsi, W_ext, W_trac, W_act, airborne wheel heights)
        at t [s] in ``mode`` (:meth:`rhs`); with ``full`` also the :class:`ServoState` (or its
        row with ``_row``; ``full="margin"`` stops once the Schur determinant is known, for
        :meth:`margin`). Raises ReachError /
        SingularityError (the arm) or :class:`Singular`. ``nfev`` counts the integrator's
        calls (not the ``full`` ones used to sample the output)."""
        if not full:
            return self.rhs(t, s, mode)
        if full == "margin" and self.interaction:
            y, psi = (float(s[0]), float(s[1]))
            return self._margin_det(t, y, psi)
        ds, (theta, q, qd, thd, thdd, tau, f, Fp, P_ext, P_a, rcond, detS, Qg) = self.rhs(
            t, s, mode, True)
        m, d = self._m, self._d
        k = self._k
        y, psi, dy, dpsi, P_f = (float(s[0]), float(s[1]), float(s[2]), float(s[3]),
                                 float(ds[5]))
        ydd, psidd = float(ds[2]), float(ds[3])
        v = self.p.v
        x = v * t
        airborne = mode.airborne
        contact = self.contact
        qdd = np.array([0.0, ydd, psidd, *thdd])
        # one more RNEA with the actual accelerations: the generalized forces M qdd + h
        gen = pin.rnea(m, d, q, qd, qdd).tolist()
        if not self.interaction:
            # what the actuators and the traction would need (rows x and the arm's of
            # M qdd + h - Q; the suspension and the weight compensation have no such
            # components, the user's elements may)
            if Qg is None:
                f, tau = gen[0], tuple(gen[3:])
            else:
                f, tau = gen[0] - Qg[0], tuple(gi - Qi for gi, Qi in zip(gen[3:],
                                                                         Qg[3:].tolist()))
            P_f = self._traction.power(psi, v, dpsi, f)
            P_a = k.power(tau, thd)
        fx, fy, n2 = self.base_wrench(gen, ydd, psidd, psi, dpsi)
        X_ee, Y_ee = pin.updateFramePlacement(m, d, self._fee).translation[:2].tolist()
        phi = (self.tool_angle_of_kinematics(),) if self.n == 3 else ()
        energy = self.energy(q, qd)
        heights = contact.heights(airborne, t, s, self.n_base, x, y, psi, v, dy, dpsi)
        row = (x, y, psi, *theta, v, dy, dpsi, *thd, 0.0, ydd, psidd, *thdd,
               *tau, f, Fp[0], Fp[1], P_ext, P_f, P_a, rcond,
               fx, fy, n2, X_ee, Y_ee, energy, detS,
               heights[0], heights[1], float(airborne[0]), float(airborne[1]), *phi)
        return (ds, row) if _row else (ds, ServoState.from_row(row, self.n))

    def _poses(self, x, y, psi, X, Y, cp, sp):
        """(n, q (n, 5)): the paper arm's poses q = [x, y, psi, theta1, theta2] on the target
        (X, Y) [m] for the vehicle poses (x, y [m], psi [rad], cp = cos psi, sp = sin psi),
        arrays (N,): :func:`pinmm.kinematics.inverse_kinematics` on arrays (the same bits:
        math's functions element by element, :class:`pinmm.kinematics.MATH_ON_ARRAYS`), for
        the first n, before the first pose out of reach."""
        c0, e0, l1, l2 = self._geom
        rx, ry = target_in_arm_frame(cp, sp, c0, e0, x, y, X, Y)
        dd = rx * rx + ry * ry
        inside = inside_reach_arrays(dd, l1, l2)
        n = x.size if inside.all() else int(np.argmin(inside))
        q = np.empty((n, 5))
        q[:, 0], q[:, 1], q[:, 2] = x[:n], y[:n], psi[:n]
        q[:, 3], q[:, 4] = elbow_angles(rx[:n], ry[:n], dd[:n], l1, l2, self.elbow,
                                        MATH_ON_ARRAYS)
        return n, q

    def _margin_dets(self, t, S):
        """det S (K,) at the times t (K,) [s] and states S (n, K) (:meth:`_margin_det` on
        arrays, the same bits at each: the impasse event at the ends of a batch of steps;
        the paper's arm). Raises what :meth:`_margin_det` raises at the first state out of
        reach."""
        m, d, fee = self._m, self._d, self._fee
        y, psi = S[0], S[1]
        X, Y = target_arrays(self.task, t)[:2]
        cp, sp = np.cos(psi), np.sin(psi)
        x = self.p.v * t
        n, q = self._poses(x, y, psi, X, Y, cp, sp)
        if n < t.size:  # the scalar path's error
            self._margin_det(float(t[n]), float(y[n]), float(psi[n]))
            raise ReachError(f"the target at t = {float(t[n]):.9g} s is out of the arm's reach "
                             f"(the arrays' inverse kinematics; the scalar one found it within)")
        Ms = np.empty((n, 5, 5))
        Js = np.empty((n, 6, 5))
        for i, qi in enumerate(q):
            Ms[i] = pin.crba(m, d, qi, _WORLD)
            Js[i] = pin.getFrameJacobian(m, d, fee, _LWA)
        k = self._k
        J = (tuple(Js[:, 0].T), tuple(Js[:, 1].T))
        Mu = tuple(tuple(Ms[:, i, j] for j in range(5)) for i in range(5))
        return schur_determinant(k.schur_complement(Mu, self._b * sp, k.arm_inverse(J),
                                                    J)[2])[0]

    # -- the sampled outputs -------------------------------------------------------------
    def sample(self, t: np.ndarray, S: np.ndarray, airborne: np.ndarray):
        """Every output at the samples of a run, evaluated for all of them at once.

        Args:
            t: sample times (N,) [s].
            S: states (N, n_base + 2): (y, psi, dy, dpsi, 3 works), then the heights Z1, Z2
                [m] of the airborne wheels with damping (nan otherwise).
            airborne: (N, 2) bool, the contact mode of each sample.

        Returns:
            (rows, fault): rows (K, size) in :attr:`row_layout` (the same values as
            ``evaluate(..., full=True)`` sample by sample) for the first K samples, and
            the exception (ReachError, SingularityError or :class:`Singular`) of sample K,
            where the model fails (an interpolated sample past the edge), or None (K = N).
        """
        N = t.size
        width = self.row_layout["size"]
        rows = np.zeros((0, width))
        if N and self._vector_samples:
            rows = self._sample_arrays(t, S, airborne)
        K = rows.shape[0]
        tail = []
        for i in range(K, N):  # sample by sample from the first that the arrays refused
            air = airborne[i].tolist()
            si = S[i]
            si = np.concatenate([si[:self.n_base],
                                 si[[self.n_base + w for w in self.contact.state_wheels(air)]]])
            try:
                tail.append(self.evaluate(float(t[i]), si, True, True, Mode(tuple(air)))[1])
            except (ReachError, Singular) as exc:
                return (np.vstack([rows, np.array(tail).reshape(-1, width)]), exc)
        if tail:
            rows = np.vstack([rows, np.array(tail)])
        return rows, None

    def _sample_arrays(self, t, S, airborne):
        """The rows of :meth:`sample` for the samples before the first one out of reach or
        singular (each quantity on arrays over the samples; Pinocchio's Jacobian, mass
        matrix and kinematics sample by sample, its RNEA batched). The paper's arm (n = 2)."""
        m, d, fee = self._m, self._d, self._fee
        v, n_base = self.p.v, self.n_base
        X, Y, vX, vY, aX, aY = target_arrays(self.task, t)
        y, psi = S[:, 0], S[:, 1]
        cp, sp = np.cos(psi), np.sin(psi)
        x = v * t
        # the arm pose: the inverse kinematics on arrays; the samples from the first one out
        # of reach go to the scalar path (its message)
        n, q = self._poses(x, y, psi, X, Y, cp, sp)
        if n == 0:
            return np.zeros((0, 35))
        Js = np.empty((n, 6, 5))
        Ms = np.empty((n, 5, 5)) if self.interaction else None
        jacobian, crba = pin.computeFrameJacobian, pin.crba
        for i, qi in enumerate(q):  # the calls of :meth:`evaluate` (the same values to the bit)
            Js[i] = jacobian(m, d, qi, fee, _LWA)
            if Ms is not None:
                Ms[i] = crba(m, d, qi)
        k = self._k
        J = (tuple(Js[:, 0].T), tuple(Js[:, 1].T))
        G = k.arm_inverse(J)
        if self.interaction:
            Mu = tuple(tuple(Ms[:, i, j] for j in range(5)) for i in range(5))
            bs = self._b * sp[:n]
            schur = k.schur_complement(Mu, bs, G, J)
            detS, rcond = schur_determinant(schur[2])
            ok = rcond > SINGULAR_RCOND
            if not ok.all():  # the samples from the first singular one: the scalar path
                k = int(np.argmin(ok))
                return self._sample_arrays(t[:k], S[:k], airborne[:k])
        else:
            detS = rcond = np.full(n, math.nan)
        t, S, airborne = t[:n], S[:n], airborne[:n]
        x, psi, cp, sp = x[:n], psi[:n], cp[:n], sp[:n]
        y, dy, dpsi = S[:, 0], S[:, 2], S[:, 3]
        thd1, thd2 = k.arm_rates(G, J, (v, dy, dpsi), (vX[:n], vY[:n]))
        qd = np.column_stack([np.full(n, v), dy, dpsi, thd1, thd2])
        # from Pinocchio's kinematics with velocities (one pass a sample): dJ/dt qd, the
        # kinetic and potential energies [J] and the end effector (X, Y) [m] (the placements
        # are those of the Jacobian's kinematics, to the bit)
        AK = []
        zero = self._zero5
        kinematics, energies = pin.forwardKinematics, pin.computeMechanicalEnergy
        acceleration, placement = pin.getFrameClassicalAcceleration, pin.updateFramePlacement
        for qi, qdi in zip(q, qd):
            kinematics(m, d, qi, qdi, zero)
            energies(m, d)
            ax, ay, _ = acceleration(m, d, fee, _LWA).linear.tolist()
            X_ee, Y_ee, _ = placement(m, d, fee).translation.tolist()
            AK.append((ax, ay, d.kinetic_energy, d.potential_energy, X_ee, Y_ee))
        AK = np.array(AK)
        e = (aX[:n] - AK[:, 0], aY[:n] - AK[:, 1])
        # the vertical point forces and the wheel heights, per contact mode
        Fv, Mv, P_ext = np.empty(n), np.empty(n), np.empty(n)
        F12, Z = np.empty((n, 2)), np.empty((n, 2))
        contact = self.contact
        for air, sel, sm in self.mode_groups(S, airborne):
            args = (t[sel], sm, n_base, x[sel], y[sel], psi[sel], v, dy[sel], dpsi[sel])
            Fv[sel], Mv[sel], P_ext[sel], Fp, _ = contact.sum_point_forces(
                air, self._pf, self._pf_work, *args, cp[sel])
            Z1, Z2 = contact.heights(air, *args)
            F12[sel, 0], F12[sel, 1], Z[sel, 0], Z[sel, 1] = Fp[0], Fp[1], Z1, Z2
        if self.interaction:
            b = self.rnea_samples(q, qd, np.zeros((n, 5)))
            b[1] -= Fv
            b[2] -= Mv * cp
            ydd, psidd, (th1dd, th2dd), f, (tau1, tau2) = k.servo_solve(
                Mu, bs, schur, detS, G, e, b)
        else:
            ydd, psidd = vehicle_alone_accelerations(self.p, (0.0, Fv, Mv * cp))
            th1dd, th2dd = k.arm_accelerations(G, e, J, ydd, psidd)
        qdd = np.column_stack([np.zeros(n), ydd, psidd, th1dd, th2dd])
        gen = self.rnea_samples(q, qd, qdd)
        if not self.interaction:  # what the actuators and the traction would need
            f, tau1, tau2 = gen[0], gen[3], gen[4]
        P_f = self._traction.power(psi, v, dpsi, f)
        P_a = k.power((tau1, tau2), (thd1, thd2))
        fx, fy, n2 = self.base_wrench(gen, ydd, psidd, psi, dpsi)
        energy = self.energy_of(AK[:, 2], AK[:, 3], y)
        return np.column_stack([
            q, qd, qdd, tau1, tau2, f, F12, P_ext, P_f, P_a, rcond, fx, fy, n2, AK[:, 4:6], energy,
            detS, Z, airborne.astype(float)])

    # -- the driver's protocol ----------------------------------------------------------
    def start(self, s0):
        """(mode, state, initial events) at t = 0 from the initial state s0
        (:meth:`Formulation.start`), with the margin's reference det S(0) set."""
        mode, s, events = super().start(s0)
        if not self.paper_arm:
            self.near = None
            self.near = self.arm_pose(0.0, float(s[0]), float(s[1]))
        try:
            if self.interaction:
                self.set_reference(0.0, s, mode)
        except Singular as exc:
            raise SimulationError(f"the coupled equations are singular at the initial state "
                                  f"(reciprocal condition {exc.rcond:.3g} <= {SINGULAR_RCOND:g})"
                                  ) from None
        return mode, s, events

    def events(self, mode: Mode) -> list:
        """The event functions watched in ``mode``: the contact's, and with interaction the
        impasse: the servo margin minus ``impasse_tol`` (checked at every step's end, not
        scanned: it costs a model evaluation)."""
        out = super().events(mode)
        if self.interaction:
            tol = self.impasse_tol

            def impasse(t, s):
                return [self.margin(t, s, mode) - tol]

            def impasse_ends(t, S):  # the same bits on arrays (the paper's arm)
                return (self._margin_dets(t, S) / self.det0 - tol)[None, :]
            out.append(EventFunction((_IMPASSE,), impasse,
                                     ends=impasse_ends if self.paper_arm else None))
        return out

    def stop_event(self, mode: Mode, event, t: float, s):
        """(status "impasse", message, stop time t [s], the margin there) of the impasse event
        at t in state s in ``mode``."""
        margin = self.margin(t, s, mode)
        return "impasse", self.impasse_message(t, s, margin), t, margin

    def impasse_message(self, t: float, s, margin: float) -> str:
        """The message of an impasse stop at time t [s] in state s with the servo margin
        ``margin`` [-] there."""
        th2 = self.arm_pose(t, float(s[0]), float(s[1]))[1]
        d, reach_margin, inner, outer = self.reach(t, float(s[0]), float(s[1]))
        return (f"impasse at t = {t:.6g} s: the servo margin det S / det S(0) fell to "
                f"{margin:.3g} (threshold impasse_tol = {self.impasse_tol:g}) with theta2 = "
                f"{th2:.4g} rad and the target {d:.6g} m from the arm base, "
                f"{reach_margin:.3g} m inside the reach [{inner:.6g}, {outer:.6g}] m. The "
                "vehicle's effective inertia under the servo-constrained arm vanishes there: no "
                "finite joint torques keep the end effector on the line, and no solution "
                "continues past this point")

    def stop_reason(self, exc: Exception, t: float) -> tuple:
        """(status, message, None) of an exception that stopped a run near t [s]:
        ``Singular`` ("singular", with the reach in the message), or the arm's (base class).
        Args: exc: the exception; t: the time [s]."""
        if isinstance(exc, Singular):
            d, margin, inner, outer = self.reach(exc.t, exc.y, exc.psi)
            return "singular", (
                f"the coupled equations became singular at t = {exc.t:.6g} s (reciprocal "
                f"condition {exc.rcond:.3g} <= {SINGULAR_RCOND:g} of the 7x7 system's reduced "
                f"form); the end-effector target is {d:.6g} m from the arm base, {margin:.3g} m "
                f"inside the edge of the reach [{inner:.6g}, {outer:.6g}] m"), None
        return super().stop_reason(exc, t)

    def servo_system(self, t: float, s):
        """The servo system (A, r) at (t, s): A z = r with z = [ydd, psidd, theta_1dd ..
        theta_ndd, tau_1 .. tau_n, f] (:func:`servo_matrix`), built from the model's public
        methods (for tests and inspection); for n = 3 the tool angle's row is
        [0, 0, 1, s_1, s_2, s_3] (the axis signs of the chain), with no dJ/dt qd term."""
        mm = self.mm
        y, psi, dy, dpsi = s[0], s[1], s[2], s[3]
        theta = self.arm_pose(t, y, psi)
        _, vel, acc = self.task.desired(t)
        q = np.array([self.p.v * t, y, psi, *theta])
        J = mm.end_effector_jacobian(q)
        if self.n == 3:
            J = np.vstack([J, [0.0, 0.0, 1.0, *self.chain.signs]])
            vel, acc = np.append(vel, 0.0), np.append(acc, 0.0)
        thd = np.linalg.solve(J[:, 3:], vel - J[:, :3] @ np.array([self.p.v, dy, dpsi]))
        qd = np.array([self.p.v, dy, dpsi, *thd])
        M = mm.mass_matrix(q)
        h = mm.bias_forces(q, qd)
        Q = self.forces.generalized_force(t, q, qd, include_weight=False)
        dJqd = mm.end_effector_acceleration(q, qd, np.zeros(3 + self.n))
        if self.n == 3:
            dJqd = np.append(dJqd, 0.0)
        A = servo_matrix(M, J, self.forces.traction.direction(psi))
        r = np.concatenate([Q - h, acc - dJqd])
        return A, r
