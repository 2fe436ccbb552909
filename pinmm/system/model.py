"""The mobile manipulator in Pinocchio: kinematics, dynamics, suspension and interaction.

Coordinates (MODEL.md): q = [x, y, psi, theta1, theta2] with x, y the vehicle CoM in {S} [m],
psi its pitch [rad] (CCW about Z), theta1 link 1 from the vehicle x-axis [rad], theta2 link 2
relative to link 1 [rad]; qd = dq/dt, qdd = d^2q/dt^2. Generalized forces are conjugate to q:
[N, N, N m, N m, N m]. With a URDF arm (``arm=``, :class:`pinmm.Arm`) of n = 2 or 3 joints,
q = [x, y, psi, theta_1 .. theta_n] (3 + n numbers), theta_i the URDF's own joint angles, and
every "(5,)" below is "(3 + n,)".

Implementation: the URDF's root link (the vehicle) is attached to the world by a composite
PX-PY-RZ joint, so Pinocchio's q and v are exactly the minimal q and qd (no cos/sin storage, no
body-frame velocities). Gravity is -g Y. The vehicle's own weight is balanced by its static spring
preload (y is measured from that equilibrium), so every RNEA/ABA call carries an external upward
force m_B g at the vehicle CoM: ``bias_forces``, ``inverse_dynamics`` and ``forward_dynamics``
never contain m_B g. Pinocchio's external forces (fext) are spatial forces in each joint's LOCAL
frame: for the root joint that is {B} at the CoM.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .._checks import as_vector, vectors
from ..errors import InputError
from ..params import Params
from ..road import HarmonicRoad
from .arm import Arm, mount_arm, read_chain
from .cache import cached_model
from .forces import DEFLECTIONS, ForceSet

__all__ = ["MobileManipulator", "COORDINATES", "FRAME_POINTS"]

#: Names of the generalized coordinates, in order.
COORDINATES = ("x", "y", "psi", "theta1", "theta2")
#: Names of the points returned by :meth:`MobileManipulator.frame_positions` (the paper's
#: arm; a URDF arm's are in ``MobileManipulator.frame_points``).
FRAME_POINTS = ("com", "rear_axle", "front_axle", "joint1", "link1_com", "joint2",
                "link2_com", "end_effector")


def _arm_frame_points(n: int) -> tuple:
    """The points of :meth:`MobileManipulator.frame_positions` for a URDF arm of n joints."""
    joints = sum(((f"joint{i}", f"link{i}_com") for i in range(1, n + 1)), ())
    return ("com", "rear_axle", "front_axle", "arm_base", *joints, "end_effector")

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _finite_sum(a: np.ndarray) -> bool:
    s = sum(a.tolist())
    return s - s == 0.0


def _overflow(name: str, *args) -> None:
    """Raise InputError for inputs so large that the result overflowed to inf/NaN."""
    biggest = max(float(np.max(np.abs(a))) for a in args)
    raise InputError(f"{name}: the inputs are too large for floating point (largest |value| "
                     f"= {biggest:.3g}); the result overflowed to inf/NaN")


class MobileManipulator:
    """The two-link arm on a heave-and-pitch vehicle, as a Pinocchio model.

    Args:
        params: physical parameters (Table I when None).
        urdf: path of a URDF file; when None the URDF is generated from ``params``. A given
            URDF's rigid-body data (masses, lengths, joint positions) must agree with
            ``params`` (else :class:`pinmm.ModelError` names the mismatch).
        deflection: ``"small_angle"`` (the paper's spring deflections y -/+ l psi, default) or
            ``"exact"`` (y -/+ l sin psi: a potential force, used for energy checks).
        road: ground profile under the wheels (``height(X)``, ``slope(X)``); default
            ``HarmonicRoad(params.U0, params.wavelength)``.
        forces: the user's force elements (objects with ``generalized_force(t, q, qd)`` ->
            (5,) [N, N, N m, N m, N m], see :mod:`pinmm.system.forces`), added to the
            suspension, the weight compensation and the traction.
        joints: the URDF's names of joint 1 (theta1) and joint 2 (theta2), for a user's URDF
            whose names differ; end_effector: its end-effector link; axles: its (rear, front)
            axle links (see :func:`pinmm.system.build.build_model`).
        arm: a real arm (:class:`pinmm.Arm`, from its URDF) instead of the paper's: it is
            mounted at the arm base (c, e) of {B} (:func:`pinmm.system.arm.mount_arm`) and
            the fields l1, l2, m1, m2 of ``params`` are ignored (the vehicle, road and task
            fields are used); ``urdf``, ``joints``, ``end_effector`` and ``axles`` must then be
            left at their defaults.

    Attributes:
        model, data: the Pinocchio model and its data (3 + n DoF: 5 for the paper's arm,
            gravity -g Y).
        params: the :class:`Params`.
        arm: the :class:`pinmm.Arm`, or None for the paper's arm.
        coordinates: the names of q, ("x", "y", "psi", "theta1", .., "theta<n>").
        nv: the number of coordinates, 3 + n.
        chain: the arm's :class:`pinmm.system.arm.PlanarChain` read from the model (link
            vectors, axis signs, tool angle offset; for the paper's arm r_1 = (l1, 0),
            r_2 = (l2, 0)).
        frame_points: the names of :meth:`frame_positions`' points.
        road: the road profile.
        deflection: the spring deflection option.
        forces: the :class:`pinmm.system.forces.ForceSet` (suspension, weight compensation,
            traction, the user's elements).

    Example:
        >>> import numpy as np, pinmm
        >>> mm = pinmm.MobileManipulator()
        >>> q = np.array([0.0, 0.0, 0.0, np.pi / 2, 0.0])
        >>> mm.end_effector(q).round(6)          # arm straight up from (c, e) = (0.2, 0.2)
        array([0.2, 1.6])
        >>> float(mm.mass_matrix(q)[0, 0])       # total mass [kg]
        27.0
    """

    def __init__(self, params: Params | None = None, urdf=None, deflection: str = "small_angle",
                 road=None, forces=None, *, joints=("theta1", "theta2"),
                 end_effector: str = "end_effector", axles=("rear_axle", "front_axle"),
                 arm: Arm | None = None):
        if params is None:
            params = Params()
        if not isinstance(params, Params):
            raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
        if deflection not in DEFLECTIONS:
            raise InputError(f"deflection must be one of {DEFLECTIONS}, got {deflection!r}")
        self.params = params
        self.deflection = deflection
        if arm is None:
            built = cached_model(params, urdf, joints=joints, end_effector=end_effector,
                                 axles=axles)
        else:
            _check_arm_arguments(arm, urdf, joints, end_effector, axles)
            built = mount_arm(params, arm)
        self.arm = arm
        self._urdf_args = (urdf, joints, end_effector, axles)
        #: The URDF's names of the parts pinmm needs ("vehicle", "joint1", "joint2", "link1",
        #: "link2", "end_effector", "rear_axle", "front_axle").
        self.urdf_names = dict(built.names)
        n = built.model.nv - 3
        self.urdf_text, self.urdf_source = built.text, built.source
        self.model = built.model
        self.data = self.model.createData()
        # A twin with zero gravity: -rnea(q, 0, 0, fext) on it is the generalized force J^T f.
        self._model0 = self.model.copy()
        self._model0.gravity = pin.Motion.Zero()
        self._data0 = self._model0.createData()
        self.nv = self.model.nv
        self.coordinates = COORDINATES if arm is None else \
            ("x", "y", "psi", *(f"theta{i}" for i in range(1, n + 1)))
        self.frame_points = FRAME_POINTS if arm is None else _arm_frame_points(n)
        self.forces = ForceSet(params, road if road is not None
                               else HarmonicRoad(params.U0, params.wavelength), deflection, forces,
                               self.nv)
        self._fid = dict(built.frame_ids)
        self._jid = {"root": built.joint_ids["root"],
                     **{f"theta{i}": built.joint_ids[f"joint{i}"] for i in range(1, n + 1)}}
        self._arm_joints = [self._jid[f"theta{i}"] for i in range(1, n + 1)]
        self.chain = read_chain(self.model, self._arm_joints, self._fid["end_effector"],
                                origin=(params.c, params.e, 0.0), source=built.source)
        # the links' CoM in their joint frames: the paper's point masses at l/2 (exactly), or
        # the CoM of each body of a URDF arm (its links fixed to it and the locked ones)
        self._coms = ([np.array([params.l1 / 2, 0, 0]), np.array([params.l2 / 2, 0, 0])]
                      if arm is None else
                      [self.model.inertias[j].lever.copy() for j in self._arm_joints])
        self._fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self._fext.append(pin.Force.Zero())
        self._zero5 = np.zeros(self.nv)
        self._weight = self.forces.weight.weight

    @property
    def road(self):
        """The road profile under the wheels (``height(X)`` [m], ``slope(X)`` [m/m])."""
        return self.forces.road

    @property
    def total_mass(self) -> float:
        """The mass of the whole system [kg]: m_B + m1 + m2, or m_B + the URDF arm's mass."""
        return self.params.total_mass if self.arm is None else self.params.m_B + self.arm.mass

    def frame_id(self, name: str) -> int:
        """Pinocchio frame id of ``name``: "vehicle", "rear_axle", "front_axle", "link1",
        "link2" (.. "link<n>" for a URDF arm) or "end_effector" (pinmm's names for the parts,
        whatever the URDF calls them)."""
        return self._fid[name]

    def joint_id(self, name: str) -> int:
        """Pinocchio joint id of ``name``: "root", "theta1" or "theta2" (.. "theta<n>")."""
        return self._jid[name]

    def with_road(self, road, params: Params | None = None) -> "MobileManipulator":
        """The same system (URDF or arm, deflection, the user's forces) on another road.

        Args:
            road: the road under the wheels (a :class:`pinmm.road.Road`).
            params: other parameters [SI] to build it with, or None (its own).
        """
        urdf, joints, end_effector, axles = self._urdf_args
        params = self.params if params is None else params
        return MobileManipulator(params, urdf, self.deflection, road, list(self.forces.user),
                                 joints=joints, end_effector=end_effector, axles=axles,
                                 arm=self.arm)

    # ------------------------------------------------------------------ helpers
    def _q(self, q, name: str = "q") -> np.ndarray:
        return as_vector(q, name, self.nv)

    def _fext_root(self, psi: float, F1: float, F2: float, lift: float) -> pin.Force:
        """Root-local spatial force of: the world-vertical forces F1 at the rear axle, F2 at
        the front axle, and ``lift`` [N] upward at the CoM."""
        p = self.params
        sp, cp = math.sin(psi), math.cos(psi)
        Ftot = F1 + F2 + lift
        lin = np.array([Ftot * sp, Ftot * cp, 0.0])  # R(psi)^T (0, F)
        # moment about the CoM of vertical forces at body points (-b, 0), (a - b, 0): r x f_local
        tz = (-p.b * F1 + (p.a - p.b) * F2) * cp
        return pin.Force(lin, np.array([0.0, 0.0, tz]))

    # ------------------------------------------------------------------ kinematics
    def end_effector(self, q) -> np.ndarray:
        """Position (X, Y) of the end effector in {S} [m] (Eqs. 19-21).

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].
        """
        q = self._q(q)
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data,
                                        self._fid["end_effector"]).translation[:2].copy()

    def frame_positions(self, q) -> dict[str, np.ndarray]:
        """Named points in {S} [m], each an array (X, Y): ``com`` (vehicle CoM), ``rear_axle``,
        ``front_axle``, ``joint1`` (origin of {0}), ``link1_com``, ``joint2``, ``link2_com``,
        ``end_effector`` (:data:`FRAME_POINTS`). For a URDF arm (:attr:`frame_points`):
        ``arm_base`` (the mount (c, e) of {B}), then ``joint<i>`` (the origin of active joint
        i) and ``link<i>_com`` (the CoM of the body it moves, with the links fixed or locked
        to it) for i = 1 .. n, and ``end_effector``.

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].
        """
        q = self._q(q)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        d, f = self.data, self._fid
        out = {
            "com": d.oMf[f["vehicle"]].translation[:2].copy(),
            "rear_axle": d.oMf[f["rear_axle"]].translation[:2].copy(),
            "front_axle": d.oMf[f["front_axle"]].translation[:2].copy(),
            "end_effector": d.oMf[f["end_effector"]].translation[:2].copy(),
        }
        for i, (j, com) in enumerate(zip(self._arm_joints, self._coms), start=1):
            out[f"joint{i}"] = d.oMi[j].translation[:2].copy()
            out[f"link{i}_com"] = d.oMi[j].act(com)[:2]
        if self.arm is not None:
            p = self.params
            out["arm_base"] = d.oMi[self._jid["root"]].act(np.array([p.c, p.e, 0.0]))[:2]
        return {k: out[k] for k in self.frame_points}

    def tool_angle(self, q) -> float:
        """phi [rad] in (-pi, pi]: the angle in the X-Y plane of {S} of the end-effector
        frame's x-axis (MODEL.md; for the paper's arm psi + theta1 + theta2, wrapped).

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].

        Raises:
            ModelError: the end-effector frame's x-axis is along Z (no angle in the plane).
        """
        q = self._q(q)
        self.chain.require_tool_angle()
        pin.forwardKinematics(self.model, self.data, q)
        R = pin.updateFramePlacement(self.model, self.data, self._fid["end_effector"]).rotation
        return math.atan2(R[1, 0], R[0, 0])

    def homogeneous_transforms(self, q) -> dict[str, np.ndarray]:
        """The paper's 4x4 homogeneous transforms, from Pinocchio's placements.

        Keys (the paper's ``{}^A_B T``, frame B relative to frame A):
        ``"S_B"`` (Eq. 4, vehicle in world), ``"B_0"`` (Eq. 3, arm base in vehicle),
        ``"0_1"`` (Eq. 2), ``"1_2"`` (Eq. 1), ``"2_3"`` (end effector in link 2, translation
        l2), and ``"S_3"`` (their product, Eq. 19: the end effector in {S}). Lengths in [m].
        For a URDF arm of n joints: ``"B_0"`` is the mount ((c, e) rotated by mount_rpy),
        ``"0_1"`` joint 1 in it, ``"<i-1>_<i>"`` joint i in joint i - 1, ``"<n>_<n+1>"`` the
        end effector in joint n, and ``"S_<n+1>"`` the end effector in {S}.

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].
        """
        q = self._q(q)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        d, j, js = self.data, self._jid, self._arm_joints
        n = len(js)
        B_0 = (self.model.jointPlacements[js[0]] if self.arm is None else
               pin.SE3(self.arm.mount_rotation, np.array([self.params.c, self.params.e, 0.0])))
        ee = d.oMf[self._fid["end_effector"]]
        T = {"S_B": d.oMi[j["root"]].homogeneous, "B_0": B_0.homogeneous,
             "0_1": (B_0.inverse() * d.liMi[js[0]]).homogeneous}
        for i in range(2, n + 1):
            T[f"{i - 1}_{i}"] = d.liMi[js[i - 1]].homogeneous
        T[f"{n}_{n + 1}"] = (d.oMi[js[-1]].inverse() * ee).homogeneous
        T[f"S_{n + 1}"] = ee.homogeneous
        return {k: np.array(v) for k, v in T.items()}

    def end_effector_jacobian(self, q) -> np.ndarray:
        """J (2, 5): d(end-effector position in {S})/dq [m/m, m/rad].

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].
        """
        q = self._q(q)
        J = pin.computeFrameJacobian(self.model, self.data, q, self._fid["end_effector"], _LWA)
        return J[:2].copy()

    def end_effector_velocity(self, q, qd) -> np.ndarray:
        """Velocity of the end effector in {S} [m/s] (= J qd).

        q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates (5,) [m/s, rad/s].
        """
        q, qd = self._q(q), self._q(qd, "qd")
        pin.forwardKinematics(self.model, self.data, q, qd)
        return pin.getFrameVelocity(self.model, self.data, self._fid["end_effector"],
                                    _LWA).linear[:2].copy()

    def end_effector_acceleration(self, q, qd, qdd) -> np.ndarray:
        """Acceleration of the end effector in {S} [m/s^2] (= J qdd + dJ/dt qd, the classical
        acceleration of the point).

        q, qd, qdd: the configuration (5,) [m, m, rad, rad, rad], its rates [m/s, rad/s] and
        accelerations [m/s^2, rad/s^2].
        """
        q, qd, qdd = self._q(q), self._q(qd, "qd"), self._q(qdd, "qdd")
        pin.forwardKinematics(self.model, self.data, q, qd, qdd)
        return pin.getFrameClassicalAcceleration(self.model, self.data,
                                                 self._fid["end_effector"], _LWA).linear[:2].copy()

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia matrix M(q) (5, 5) [kg, kg m, kg m^2] (Pinocchio CRBA)."""
        q = self._q(q)
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    # The vehicle's weight is cancelled by an upward force m_B g at its CoM. The CoM is the
    # origin of the PX-PY-RZ root, whose point Jacobian is [[1, 0, 0, 0, 0], [0, 1, 0, 0, 0]],
    # so that force's generalized force is exactly m_B g e_y: the fast path subtracts it from
    # RNEA (adds it to ABA's tau) instead of passing fext; ``weight_compensation_fext`` gives the
    # same as a Pinocchio external wrench, and the tests check that the two agree.
    def weight_compensation_fext(self, q) -> pin.StdVec_Force:
        """The upward force m_B g at the vehicle CoM as Pinocchio external forces (one per joint,
        in each joint's LOCAL frame; only the root's is non-zero).

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].
        """
        q = self._q(q)
        fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            fext.append(pin.Force.Zero())
        w = self._weight
        fext[1] = pin.Force(np.array([w * math.sin(q[2]), w * math.cos(q[2]), 0.0]), np.zeros(3))
        return fext

    def bias_forces(self, q, qd) -> np.ndarray:
        """h(q, qd) = C(q, qd) qd + g(q) (5,) [N, N, N m, N m, N m]: Coriolis, centrifugal and the
        links' gravity; the vehicle's weight m_B g is excluded (MODEL.md)."""
        q, qd, _ = vectors(q, qd, self._zero5, ("q", "qd", "qdd"), self.nv)
        h = pin.rnea(self.model, self.data, q, qd, self._zero5)
        h[1] -= self._weight
        return h

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """Generalized forces M(q) qdd + h(q, qd) (5,) [N, N, N m, N m, N m] (Pinocchio RNEA),
        without the suspension and traction; entries 3, 4 are the joint torques tau1, tau2."""
        q, qd, qdd = vectors(q, qd, qdd, ("q", "qd", "qdd"), self.nv)
        tau = pin.rnea(self.model, self.data, q, qd, qdd)  # a fresh array
        tau[1] -= self._weight
        if not _finite_sum(tau):
            _overflow("inverse_dynamics", q, qd, qdd)
        return tau

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """qdd (5,) with M(q) qdd + h(q, qd) = tau (Pinocchio ABA); ``tau`` are generalized forces
        [N, N, N m, N m, N m] (add :meth:`external_generalized_forces` to include the force
        elements: the suspension and the user's)."""
        q, qd, tau = vectors(q, qd, tau, ("q", "qd", "tau"), self.nv)
        tau = tau.copy()
        tau[1] += self._weight
        qdd = pin.aba(self.model, self.data, q, qd, tau)  # a fresh array
        if not _finite_sum(qdd):
            _overflow("forward_dynamics", q, qd, tau)
        return qdd

    def suspension_forces(self, q, qd) -> tuple[float, float]:
        """Spring-damper forces (F1 rear, F2 front) [N], vertical in {S}, positive upward on the
        vehicle, excluding the static preload; the road is read under the nominal wheel
        positions X1 = x - b, X2 = x + a - b with dU/dt = U'(X) xd.

        q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates (5,) [m/s, rad/s].
        """
        return self.forces.suspension_forces(0.0, self._q(q), self._q(qd, "qd"))

    def wheel_loads(self, q, qd) -> tuple[float, float]:
        """Normal wheel loads (N1 rear, N2 front) [N], including the static preload of the
        vehicle's weight (lever rule); a wheel lifts off when its load is <= 0.

        q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates (5,) [m/s, rad/s].
        """
        q, qd = self._q(q), self._q(qd, "qd")
        return tuple(float(s.load(0.0, q, qd)) for s in self.forces.suspension)

    def suspension_generalized_forces(self, q, qd) -> np.ndarray:
        """Generalized force (5,) [N, N, N m, 0, 0] of the suspension, computed by Pinocchio from
        the forces F1, F2 applied as external wrenches at the axle points (= J_axle^T F).

        q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates (5,) [m/s, rad/s].
        """
        q, qd = self._q(q), self._q(qd, "qd")
        F1, F2 = self.forces.suspension_forces(0.0, q, qd)
        self._fext[1] = self._fext_root(q[2], F1, F2, 0.0)
        return -pin.rnea(self._model0, self._data0, q, self._zero5, self._zero5, self._fext)

    def external_generalized_forces(self, q, qd, t: float = 0.0) -> np.ndarray:
        """Generalized force (5,) [N, N, N m, N m, N m] of the force elements at time t [s]:
        the suspension and the user's elements (the weight compensation is already part of
        :meth:`inverse_dynamics`, and the traction is an unknown).

        q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates (5,) [m/s, rad/s]. t:
        time [s] (the road and the user's elements may depend on it).
        """
        return self.forces.generalized_force(t, self._q(q), self._q(qd, "qd"),
                                             include_weight=False)

    def traction_generalized_force(self, q, f) -> np.ndarray:
        """Generalized force (5,) of a horizontal traction ``f`` [N] in {S} at the rear axle:
        f [1, 0, b sin psi, 0, 0].

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad]. f: the
        traction [N].
        """
        return self.forces.traction.generalized_force(self._q(q), f)

    def interaction_wrench(self, q, qd, qdd) -> np.ndarray:
        """(fx [N], fy [N], tau1 [N m]): the force and torque the vehicle exerts on link 1 at the
        arm base {0}, expressed in {0} (the paper's Eqs. 8-12), from Pinocchio's RNEA joint
        forces; the vehicle feels the opposite. For a URDF arm: the force (fx, fy) that the
        vehicle (with the arm's links fixed to it) exerts through joint 1 on the rest of the
        arm, in {B}'s axes, and the moment about +Z of {B} at joint 1's origin (s_1 tau_1,
        with s_1 the sign of joint 1's axis in :attr:`chain`).

        q, qd, qdd: the configuration (5,) [m, m, rad, rad, rad], its rates [m/s, rad/s] and
        accelerations [m/s^2, rad/s^2].
        """
        q, qd, qdd = self._q(q), self._q(qd, "qd"), self._q(qdd, "qdd")
        pin.rnea(self.model, self.data, q, qd, qdd)
        f = self.data.f[self._jid["theta1"]]  # in the joint-1 frame
        if self.arm is None:  # the joint-1 frame is {0} rotated by theta1
            c, s = math.cos(q[3]), math.sin(q[3])
            fl = f.linear
            return np.array([c * fl[0] - s * fl[1], s * fl[0] + c * fl[1], f.angular[2]])
        R = self.data.liMi[self._jid["theta1"]].rotation  # joint-1 frame in {B}
        return np.array([*(R @ f.linear)[:2], (R @ f.angular)[2]])

    def actuation(self, q, qd, qdd) -> np.ndarray:
        """(tau1 [N m], tau2 [N m], f [N]): actuator torques and rear-axle traction that realise
        the motion (q, qd, qdd) in the generalized-force balance
        M qdd + h = Q_suspension + f [1, 0, b sin psi, 0, 0] + [0, 0, 0, tau1, tau2]
        (rows x, theta1, theta2; f keeps xdd as given, normally 0); (tau_1 .. tau_n, f) for a
        URDF arm of n joints. The y, psi rows are the vehicle's equations of motion;
        :meth:`vehicle_residual` returns them.

        q, qd, qdd: the configuration (5,) [m, m, rad, rad, rad], its rates [m/s, rad/s] and
        accelerations [m/s^2, rad/s^2]."""
        tau = self.inverse_dynamics(q, qd, qdd)
        return np.array([*tau[3:], tau[0]])

    def vehicle_residual(self, q, qd, qdd) -> np.ndarray:
        """Residual (2,) [N, N m] of the y and psi equations of motion for the motion
        (q, qd, qdd) with the traction of :meth:`actuation`: zero on a physical trajectory."""
        tau = self.inverse_dynamics(q, qd, qdd)
        Q = self.external_generalized_forces(q, qd)
        Qf = self.traction_generalized_force(q, tau[0])
        return (tau - Q - Qf)[1:3]

    # ------------------------------------------------------------------ energy
    def kinetic_energy(self, q, qd) -> float:
        """Kinetic energy of vehicle and links [J].

        q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates (5,) [m/s, rad/s].
        """
        q, qd = self._q(q), self._q(qd, "qd")
        return float(pin.computeKineticEnergy(self.model, self.data, q, qd))

    def gravity_potential_energy(self, q) -> float:
        """Potential energy of the links' weight, m1 g Y_c1 + m2 g Y_c2 [J] (the vehicle's weight
        is carried by the preload and excluded, MODEL.md).

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].
        """
        q = self._q(q)
        pe = pin.computePotentialEnergy(self.model, self.data, q)
        return float(self.forces.weight.without_weight(pe, q[1]))

    def spring_potential_energy(self, q) -> float:
        """Potential of the springs for the ``"exact"`` deflection on the current road
        [J]: 1/2 k1 (U1 - Y1)^2 + 1/2 k2 (U2 - Y2)^2 with Y_i = y -/+ l_i sin psi. Only the exact
        deflection has a potential; for ``"small_angle"`` this raises InputError.

        q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad].
        """
        if self.deflection != "exact":
            raise InputError("spring_potential_energy is defined for deflection='exact' only: the "
                             "small-angle deflection with exact moment arms is not a potential force")
        q = self._q(q)
        p = self.params
        X = np.array([q[0] - p.b, q[0] + p.a - p.b])
        U = np.asarray(self.road.height(X), dtype=float)
        s = math.sin(q[2])
        d1 = U[0] - (q[1] - p.b * s)
        d2 = U[1] - (q[1] + (p.a - p.b) * s)
        return float(0.5 * p.k1 * d1 * d1 + 0.5 * p.k2 * d2 * d2)

    # ------------------------------------------------------------------ export
    def to_mjcf(self, path=None, **options) -> str:
        """The system as a MuJoCo model (MJCF text), from this Pinocchio model: MuJoCo's
        qpos / qvel are q / qd, its ``mj_fullM`` is :meth:`mass_matrix` and its ``qfrc_bias``
        is :meth:`bias_forces` plus the vehicle's weight m_B g e_y [N]. The suspension is
        exact for the ``"exact"`` deflection, the x slide a velocity servo (what is exact and
        what is not: :mod:`pinmm.system.mjcf`).

        Args:
            path: also write the text to this file (an existing folder), when given.
            options: ``kv`` [N s/m] (the x velocity actuator's gain), ``timestep`` [s].
        """
        from .mjcf import to_mjcf, write_mjcf  # noqa: PLC0415 (the exporter, on first use)
        text = to_mjcf(self, **options)
        if path is not None:
            write_mjcf(self, path, text=text)
        return text

    # ------------------------------------------------------------------ summary
    def __repr__(self) -> str:
        arm = "" if self.arm is None else f", arm={self.arm!r}"
        return (f"MobileManipulator(nq={self.model.nq}, mass={self.total_mass} kg, "
                f"deflection={self.deflection!r}, road={self.road!r}{arm})")


def _check_arm_arguments(arm, urdf, joints, end_effector, axles) -> None:
    """With ``arm=``, the arguments that describe the paper's arm's URDF must stay unset."""
    Arm.check(arm, none=False)
    given = [name for name, value, default in (
        ("urdf", urdf, None), ("joints", joints, ("theta1", "theta2")),
        ("end_effector", end_effector, "end_effector"),
        ("axles", axles, ("rear_axle", "front_axle"))) if value != default]
    if given:
        raise InputError(f"arm= builds the vehicle from params and mounts the arm: {given} "
                         "describe a whole-robot URDF and cannot be combined with it (the "
                         "arm's joints and end effector are arguments of Arm.from_urdf)")
