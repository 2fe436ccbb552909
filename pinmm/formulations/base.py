"""What the servo and forward formulations share: the set-up, the arm's reach, the wheel
contact, and the protocol of the integration driver (:mod:`pinmm.integrate`).

The driver's protocol:

* ``n_base``: the state size without the airborne wheels' heights;
* ``rhs(t, s, mode)``: ds/dt in the mode (:class:`pinmm.system.events.Mode`);
* ``start(s0)``: (mode, state, initial events): a wheel whose load is <= 0 at t = 0 starts
  airborne, listed as a lift-off at t = 0;
* ``events(mode)``: the event functions watched in the mode;
* ``switch(mode, event, t, s)``: (the new mode, the new state) after a switching event;
* ``stop_event(mode, event, t, s)``: (status, message, stop time, margin) of a stopping event;
* ``faults``, ``stop_reason(exc, t)``, ``failure_reason(t, s, err, name)``: the exceptions of
  the right-hand side that stop a run, and the status and message of a stop.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin

from ..errors import InputError, ReachError, SingularityError
from ..kinematics import (_paper_inverse_kinematics, chain_inverse_kinematics, chain_reach,
                          target_reach)
from ..system.contact import VehicleIndex, make_contact
from ..system.events import Mode
from ..system.model import MobileManipulator
from ..tasks import target_function
from .kernels import kernels_for

__all__ = ["Formulation", "IN_CONTACT", "arm_stop_reason", "task_tool_angle"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: The task rows of the frame Jacobian (6 x nv, LOCAL_WORLD_ALIGNED) for n = 3: X, Y and the
#: angular z (the tool angle phi).
_ROWS3 = [0, 1, 5]

#: The mode of a run with both wheels on the road and no torque limit active.
IN_CONTACT = Mode()


class Formulation:
    """The set-up and driver protocol shared by :class:`ServoProblem` and
    :class:`ForwardProblem`.

    Args:
        model: a :class:`pinmm.MobileManipulator` (its force elements push on the system).
        task: the end-effector task (``desired(t)`` -> position [m], velocity [m/s],
            acceleration [m/s^2] in {S}); a :class:`StraightLine` must have v_f resolved.
        interaction: couple the arm's reactions into the vehicle (True) or not.
        elbow: +1 (theta2 > 0) or -1 (for a URDF arm: the sign of the angle from link
            vector r_1 to r_2, :func:`pinmm.kinematics.chain_inverse_kinematics`).
        forces: a :class:`pinmm.system.forces.ForceSet` instead of ``model.forces``.
        contact: "unilateral" (the default, as in ``simulate``: the wheels may leave the
            road) or "bilateral" (the paper's).
        data: the Pinocchio data to use (default: the model's).

    Attributes:
        nfev: right-hand-side evaluations by the integrator.
        n: the number of arm joints (2 for the paper's arm, 2 or 3 for a URDF arm).
        tool_angle: phi_d [rad] in {S}, the tool angle held by an n = 3 task
            (:func:`task_tool_angle`), None for n = 2.
    """

    #: Size of the state without the airborne wheels' heights.
    n_base = 0
    #: The formulation's own exceptions that stop a run (besides the arm's reach).
    faults = ()
    #: Index of (y, psi, dy, dpsi) in the state.
    _vehicle_slots = (0, 1, 2, 3)

    def __init__(self, model: MobileManipulator, task, interaction: bool = True,
                 elbow: int = 1, forces=None, contact: str = "unilateral", data=None):
        if not isinstance(model, MobileManipulator):
            raise InputError(f"model must be a pinmm.MobileManipulator, got {model!r}")
        if not hasattr(task, "desired"):
            raise InputError(f"task must have a desired(t) method (e.g. pinmm.StraightLine), "
                             f"got {task!r}")
        if not isinstance(interaction, (bool, np.bool_)):
            raise InputError(f"interaction = {interaction!r} is invalid: must be True or False")
        if elbow not in (1, -1) or isinstance(elbow, bool):
            raise InputError(f"elbow = {elbow!r} is invalid: must be +1 (theta2 > 0) or -1")
        self.mm = model
        self.n = n = model.nv - 3
        self.chain = model.chain
        #: the paper's arm (the built-in inverse kinematics, to the bit) or a URDF arm's chain
        self.paper_arm = model.arm is None
        self.tool_angle = task_tool_angle(task, model)
        self._s1 = float(model.chain.signs[0])
        #: the kernels compiled for the arm's n joints (:mod:`pinmm.formulations.kernels`)
        self._k = kernels_for(n)
        #: the task rows of the frame Jacobian; the tool angle's desired rate and its
        #: acceleration term (0: phi_d is constant and phi's Jacobian row too), n = 3 only
        self._task_rows = slice(0, 2) if n == 2 else _ROWS3
        self._phi_task = () if n == 2 else (0.0,)
        self.p = p = model.params
        self._v = p.v  # the forward speed [m/s]
        self.task = task
        self.interaction = bool(interaction)
        self.elbow = int(elbow)
        self.nfev = 0
        self._m = model.model
        self._d = model.data if data is None else data
        self._fee = model.frame_id("end_effector")
        root = self._m.inertias[model.joint_id("root")]
        gravity = self._m.gravity.linear
        #: the vehicle body: m_B [kg], its CoM lever in {B} [m], the gravity (X, Y) [m/s^2]
        self._body = (float(root.mass), float(root.lever[0]), float(root.lever[1]),
                      float(gravity[0]), float(gravity[1]))
        self._zero5 = np.zeros(3 + n)
        self._pool = None  # the ModelPool of :meth:`rnea_samples`, made on first use
        forces = model.forces if forces is None else forces
        self.forces = forces
        self._weight = forces.weight.weight
        self._b = forces.traction.b
        self._traction = forces.traction
        self._gf = forces.general_forces()
        self.contact = make_contact(forces.suspension, contact)
        self.index = VehicleIndex(*self._vehicle_slots, self.n_base, p.v)
        self._geom = (p.c, p.e, p.l1, p.l2)
        if self.paper_arm:  # the paper's closed form, its constants bound: one call (floats)
            self._ik = functools.partial(_paper_inverse_kinematics, *self._geom, self.elbow)
        #: (X, Y, dX, dY, ddX, ddY) [m, m/s, m/s^2] of the task in {S} at t [s].
        self.line_target = target_function(task)

    # -- kinematics ---------------------------------------------------------------------
    def reach(self, t: float, y: float, psi: float) -> tuple[float, float, float, float]:
        """(d, margin, inner, outer) [m]: the distance of the line target from the arm base at
        time t [s] for the vehicle state (y [m], psi [rad]), its margin to the nearest reach
        limit, and the limits |l1 - l2|, l1 + l2 (:func:`pinmm.kinematics.target_reach`)."""
        X, Y = self.line_target(t)[:2]
        c, e, l1, l2 = self._geom
        if self.paper_arm:
            return target_reach(c, e, l1, l2, self.p.v * t, y, psi, X, Y)
        return chain_reach(self.chain, c, e, self.p.v * t, y, psi, X, Y, self.tool_angle)

    def arm_pose(self, t: float, y: float, psi: float, near=None) -> tuple:
        """(theta_1 .. theta_n) [rad] on the task at time t [s] for vehicle heave y [m] and
        pitch psi [rad] (raises ReachError / SingularityError off the workspace); ``near``:
        None or n angles [rad] that each result is brought within pi of (a URDF arm)."""
        X, Y = self.line_target(t)[:2]
        return self._ik(self.p.v * t, y, psi, X, Y, t, near)

    def _ik(self, x, y, psi, X, Y, t, near=None) -> tuple:
        """The inverse kinematics (floats) at the vehicle pose (x, y [m], psi [rad]) for the
        target (X, Y) [m] in {S} at t [s]: :func:`pinmm.kinematics.chain_inverse_kinematics`
        for a URDF arm; for the paper's arm the instance's ``_ik`` is the paper's closed form
        (:func:`pinmm.kinematics.inverse_kinematics`, to the bit) with the arm bound."""
        c, e, l1, l2 = self._geom
        return chain_inverse_kinematics(self.chain, c, e, x, y, psi, X, Y, self.elbow,
                                        self.tool_angle, t, near)

    # -- kinematics shared by the formulations (floats) ---------------------------------
    def task_rows(self, J) -> list:
        """The task Jacobian's rows (lists of 3 + n floats) from Pinocchio's frame Jacobian
        J (6, 3 + n) of the end effector in LOCAL_WORLD_ALIGNED: X, Y and, for n = 3, the
        angular z (the tool angle phi)."""
        return J[self._task_rows].tolist()

    def arm_motion(self, t: float, y: float, psi: float, dy: float, dpsi: float, target,
                   near=None, accelerations: bool = True) -> tuple:
        """The desired arm motion at the vehicle state (y [m], psi [rad], dy [m/s], dpsi
        [rad/s]) at time t [s] for the target (X, Y, dX, dY, ddX, ddY) in {S}: the inverse
        kinematics, the arm rates from J qd = v_des and the task acceleration e = a_des -
        dJ/dt qd (Pinocchio's classical acceleration with qdd = 0; phi's term is 0, its
        Jacobian row being constant); ``near``: None or n angles [rad] that a URDF arm's
        angles are brought within pi of. Returns (theta (n), q (3 + n,), qd (3 + n,), dtheta (n),
        G = J_a^-1, J (the task rows, :meth:`task_rows`), e (n)), floats and numpy arrays; with
        ``accelerations=False`` only (theta, q, dtheta, G, J) (qd and e, when needed, from
        :meth:`task_acceleration`). Raises ReachError / SingularityError off the workspace."""
        v = self._v
        x = v * t
        X, Y, vX, vY = target[:4]
        theta = self._ik(x, y, psi, X, Y, t, near)
        q = np.array([x, y, psi, *theta])
        J = pin.computeFrameJacobian(self._m, self._d, q, self._fee, _LWA)[
            self._task_rows].tolist()  # the task rows (:meth:`task_rows`)
        G, thd = self._k.arm_inverse_rates(J, (v, dy, dpsi), (vX, vY) + self._phi_task)
        if not accelerations:
            return theta, q, thd, G, J
        qd, e = self.task_acceleration(q, dy, dpsi, thd, target)
        return theta, q, qd, thd, G, J, e

    def task_acceleration(self, q, dy: float, dpsi: float, dtheta, target) -> tuple:
        """(qd (3 + n,), e) of :meth:`arm_motion` at the arm pose q (3 + n,) [m, rad] on the
        task with the vehicle rates dy [m/s], dpsi [rad/s] and the arm rates dtheta (n)
        [rad/s]: qd = [v, dy, dpsi, dtheta] and e = a_des - dJ/dt qd (n floats) for the target
        (X, Y, dX, dY, ddX, ddY) in {S} (Pinocchio's classical acceleration with qdd = 0, in
        the Pinocchio data)."""
        m, d = self._m, self._d
        qd = np.array([self._v, dy, dpsi, *dtheta])
        pin.forwardKinematics(m, d, q, qd, self._zero5)
        ax, ay, _ = pin.getFrameClassicalAcceleration(m, d, self._fee, _LWA).linear.tolist()
        return qd, (target[4] - ax, target[5] - ay) + self._phi_task

    def tool_angle_of_kinematics(self) -> float:
        """The tool angle phi [rad] in {S} (wrapped to (-pi, pi]) of the end-effector frame
        placed in the Pinocchio data (after ``updateFramePlacement``)."""
        R = self._d.oMf[self._fee].rotation
        return math.atan2(R[1, 0], R[0, 0])

    def energy(self, q, qd) -> float:
        """Kinetic + link-gravity potential energy [J] at q (5,), qd (5,) (the vehicle's
        weight excluded: it is carried by the spring preload)."""
        pin.forwardKinematics(self._m, self._d, q, qd)
        return self.energy_of_kinematics(float(q[1]))

    def energy_of_kinematics(self, y: float) -> float:
        """:meth:`energy` [J] from the kinematics last computed in the Pinocchio data (a
        ``forwardKinematics`` with velocities) at the vehicle heave y [m]."""
        m, d = self._m, self._d
        return self.energy_of(pin.computeKineticEnergy(m, d), pin.computePotentialEnergy(m, d),
                              y)

    def energy_of(self, kinetic, potential, y):
        """The energy [J] of :meth:`energy` from Pinocchio's kinetic and potential energies
        [J] and the vehicle heave y [m] (floats or arrays): the vehicle's weight m_B g y,
        carried by the spring preload, taken out (WeightCompensation.without_weight)."""
        return self.forces.weight.without_weight(kinetic + potential, y)

    def mode_groups(self, S: np.ndarray, airborne: np.ndarray):
        """Per contact mode among the samples: (airborne flags, indices of its samples, their
        states (n, m) in the mode's layout), from the states S (N, n_base + 2) (the airborne
        wheels' heights in the last two columns, nan otherwise) and the flags (N, 2)."""
        n = self.n_base
        for air in sorted({tuple(a) for a in airborne.tolist()}):
            sel = np.nonzero((airborne == air).all(axis=1))[0]
            cols = list(range(n)) + [n + w for w in self.contact.state_wheels(air)]
            yield air, sel, S[np.ix_(sel, cols)].T

    def rnea_samples(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Pinocchio's RNEA M qdd + h (3 + n, N) [N, N, N m, N m, ...] for the rows of q, qd,
        qdd (N, 3 + n) at once (``pin.rneaInParallel`` on one thread)."""
        if self._pool is None:
            self._pool = pin.ModelPool(self._m, 1)
        return np.reshape(pin.rneaInParallel(1, self._pool, q.T, qd.T, qdd.T),
                          (q.shape[1], q.shape[0]))

    def base_wrench(self, gen, ydd, psidd, psi, dpsi) -> tuple:
        """(fx [N], fy [N], n [N m]): the force and moment of the base on link 1 at {0}, in
        {0}, by Newton's law for the arm: the x, y rows of gen = M qdd + h (every body's
        inertial force and weight, the root's coordinates being world translations) minus
        the vehicle body's own m_B (a_B - g), rotated by -psi into {0}; the moment about the
        joint-1 axis is gen's theta1 row.

        For a URDF arm the moment is about +Z of {B} (s_1 times gen's theta1 row, s_1 the sign
        of joint 1's axis).

        Args: gen: M qdd + h (3 + n) [N, N, N m, N m, ...] (RNEA at the actual accelerations,
        without the force elements); ydd [m/s^2], psidd [rad/s^2]: the vehicle's
        accelerations (xdd = 0); psi [rad], dpsi [rad/s]: its pitch and rate (floats, or
        numpy arrays of one shape with gen's rows). The vehicle CoM's acceleration is
        (0, ydd) + psidd k x r - dpsi^2 r, r its lever from the root in {S}."""
        m_B, cx, cy, gx, gy = self._body
        xp = np if type(psi) is np.ndarray else math
        cp, sp = xp.cos(psi), xp.sin(psi)
        rx, ry = cp * cx - sp * cy, sp * cx + cp * cy
        w2 = dpsi * dpsi
        Fx = gen[0] - m_B * (-psidd * ry - w2 * rx - gx)
        Fy = gen[1] - m_B * (ydd + psidd * rx - w2 * ry - gy)
        return cp * Fx + sp * Fy, -sp * Fx + cp * Fy, self._s1 * gen[3]

    # -- the driver's protocol ----------------------------------------------------------
    def rhs(self, t: float, s, mode: Mode = IN_CONTACT):
        """ds/dt at time t [s], state s, in ``mode`` (for scipy)."""
        return self.evaluate(t, s, mode=mode)

    def initial_mode(self, mode: Mode, s) -> Mode:
        """The mode at t = 0 given its contact part ``mode`` and the state s there (in that
        mode): no torque limit is tracked here."""
        return mode

    def start(self, s0):
        """(mode, state, initial events) at t = 0 from s0: a wheel whose load is <= 0 starts
        airborne at the road height, and its lift-off at t = 0 is the first event (a torque
        limit clipping at t = 0, when the switches are located, a "saturated" at 0)."""
        lifted = self.contact.initial_mode(0.0, s0, self.index)
        s, events, air = np.asarray(s0, dtype=float), [], (False, False)
        for i in (0, 1):
            if lifted[i]:
                air, s = self.contact.switch(air, i, "lift-off", 0.0, s, self.index)
                events.append((0.0, i, "lift-off"))
        mode = self.initial_mode(Mode(air), s)
        events += [(0.0, j + 1, "saturated") for j, on in enumerate(mode.saturated) if on]
        return mode, s, events

    def events(self, mode: Mode) -> list:
        """The event functions watched in ``mode``: the contact's."""
        return self.contact.events(mode.airborne, self.index)

    def switch(self, mode: Mode, event, t: float, s):
        """(mode, state) after the switching ``event`` at time t [s] in state s."""
        air, s = self.contact.switch(mode.airborne, event.index, event.kind, t, s, self.index)
        return Mode(air, mode.saturated), s

    def stop_event(self, mode: Mode, event, t: float, s):
        """(status, message, stop time [s], margin) of the stopping ``event`` at t [s] in state
        s and ``mode``."""
        raise AssertionError(f"{type(self).__name__} has no stopping event {event.kind!r}")

    def stop_reason(self, exc: Exception, t: float) -> tuple:
        """(status, message, stop time [s] or None) of an exception that stopped a run near
        t [s]. Args: exc: the exception (one of ``faults``, SingularityError or ReachError);
        t: the time [s]."""
        return (*arm_stop_reason(exc, t), self._fault_time(exc, t))

    def _fault_time(self, exc: Exception, t: float):
        """The ``stop_time`` recorded for a stop by the exception ``exc`` near t [s]: None (a
        servo run records only located events)."""
        return None

    def failure_reason(self, t: float, s, err: str, name: str) -> tuple:
        """(status, message, stop time [s] or None) of an integrator failure at t [s] in state s (no event before
        it): near the edge of the arm's workspace the accelerations grow without bound
        (like (reach - d)^-3/2), which is what stops the stepper. err: the integrator's
        message; name: the integrator."""
        iy, ipsi = self._vehicle_slots[:2]
        d, margin, inner, outer = self.reach(t, float(s[iy]), float(s[ipsi]))
        if margin < 1e-2 * outer:
            return ("left workspace",
                    f"stopped at t = {t:.6g} s: the end-effector target is {d:.6g} m from the "
                    f"arm base, {margin:.3g} m from the edge of the reach [{inner:.6g}, "
                    f"{outer:.6g}] m; the arm accelerations needed to stay on the line grow "
                    f"without bound there ({name}: {err})", self._fault_time(None, t))
        return ("integrator failed", f"{name} failed at t = {t:.6g} s: {err}",
                self._fault_time(None, t))


def task_tool_angle(task, model: MobileManipulator):
    """phi_d [rad] in {S}: the tool angle that an n = 3 arm holds on ``task``, or None (n = 2).

    ``task.tool_angle`` when given; None (the default) is the tool angle of the arm at its
    zero joint angles with the vehicle level (psi = 0): phi_0 of the model's chain
    (:class:`pinmm.system.arm.PlanarChain`), the angle of the end-effector frame's x-axis as
    the URDF draws it. A tool angle is refused for n = 2 (the paper's arm or a 2-joint URDF
    arm: two joints hold the point only).

    Raises:
        InputError: a tool angle for an arm of 2 joints.
        ModelError: n = 3 with an end-effector frame whose x-axis is along Z.
    """
    phi = getattr(task, "tool_angle", None)
    n = model.nv - 3
    if n == 2:
        if phi is not None:
            which = "the paper's arm" if model.arm is None else "this URDF arm"
            raise InputError(f"tool_angle = {phi!r} [rad] is invalid for {which}: it has 2 "
                             "joints, which hold the end-effector point only (a tool angle "
                             "needs 3 active joints); give tool_angle=None")
        return None
    phi0 = model.chain.require_tool_angle()
    return phi0 if phi is None else float(phi)


def arm_stop_reason(exc: Exception, t: float) -> tuple[str, str]:
    """(status, message) of the arm's exceptions near t [s]: SingularityError is "arm
    singular", ReachError "left workspace"; any other exception is raised again. Args: exc:
    the exception; t: the time [s]."""
    if isinstance(exc, SingularityError):
        return "arm singular", f"stopped near t = {t:.6g} s: {exc}"
    if isinstance(exc, ReachError):
        return "left workspace", f"stopped near t = {t:.6g} s: {exc}"
    raise exc
