"""Real arms from a URDF: n revolute joints parallel to the vehicle's pitch axis Z.

MODEL.md, "Real arms from a URDF". A serial arm's URDF (a UR5, an SO-101, Pinocchio's double
pendulum, ...) is read by Pinocchio; the joints that move in the pitch plane are the ACTIVE
ones (n = 2 or 3), every other movable joint is LOCKED at a value the user gives (Pinocchio's
reduced model, ``pin.buildReducedModel``). The arm's root link is fixed to the vehicle at the
arm base (c, e) of {B}, rotated by ``mount_rpy`` (roll, pitch, yaw about {B}'s axes, the URDF
convention R = Rz(yaw) Ry(pitch) Rx(roll)) so that every active axis is +Z or -Z in {B}.

* :class:`Arm`: the validated, reduced arm (``Arm.from_urdf``) with its planar chain, its
  joint names, effort limits and mass.
* :class:`PlanarChain`: the chain that the reduced model defines in the joint plane, read from
  the model at zero joint angles: the link vectors r_i (length l_i, angle offset delta_i) from
  joint i to joint i + 1 and from the last joint to the end effector, in {B}'s axes; the axis
  signs s_i (+1 for +Z, -1 for -Z: joint i turns the chain by s_i theta_i about +Z); the tool
  angle offset phi_0 of the end-effector frame's x-axis.
* :func:`mount_arm`: the Pinocchio model of the vehicle from ``params`` (the composite
  PX-PY-RZ root, m_B, I_G, the axles) with the reduced arm appended at the mount
  (``pin.appendModel``); q = [x, y, psi, theta_1 .. theta_n], the URDF's own joint angles.
* :func:`mounted_urdf`: the same system as one URDF text (the vehicle's links, a fixed joint
  :data:`MOUNT_JOINT` to the arm's root link, the arm's links and joints), for the viewers.
* :func:`example_robot_urdf`: the path of a URDF of Pinocchio's robot collection
  (``example-robot-data``, the optional extra ``pinmm[robots]``).

With the arm's joint angles theta (n,) [rad], joint k turns the links beyond it by
phi_k = s_1 theta_1 + ... + s_k theta_k about +Z of {B}: joint 1 sits at r_0 from the arm base,
joint k + 1 at R(phi_k) r_k from joint k, the end effector at R(phi_n) r_n from joint n, and the
end-effector frame's x-axis has the angle phi_0 + phi_n in {B} (psi + phi_0 + phi_n in {S}).
"""

from __future__ import annotations

import copy
import math
import numbers
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InputError, ModelError, ModelFileNotFoundError
from ..params import Params
from .build import ROOT_JOINT, BuiltModel, root_joint
from .urdf import read_tree, read_urdf, vehicle_urdf

__all__ = ["Arm", "PlanarChain", "mount_arm", "mounted_urdf", "read_chain",
           "example_robot_urdf", "AXIS_TOL", "MIN_JOINTS", "MAX_JOINTS", "MOUNT_JOINT",
           "VEHICLE_LINKS"]

#: An active axis is parallel to Z when its X and Y components in {B} are at most this [-].
AXIS_TOL = 1e-9
#: The number of active joints: the line task needs 2 (the point), 3 holds the tool angle too.
MIN_JOINTS, MAX_JOINTS = 2, 3
#: Name of the fixed joint from the vehicle to the arm's root link in :func:`mounted_urdf`.
MOUNT_JOINT = "arm_mount"
#: The links of the vehicle (:func:`pinmm.system.urdf.vehicle_urdf`): an arm may not reuse them.
VEHICLE_LINKS = ("vehicle", "rear_axle", "rear_wheel", "front_axle", "front_wheel")

#: Pinocchio's 1-DoF revolute joints (a URDF "revolute" joint becomes one of them).
_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
#: What the other joint models are, for the messages (a URDF "continuous" joint becomes a
#: cos/sin joint, JointModelRUB*).
_KINDS = {"JointModelRUBX": "continuous", "JointModelRUBY": "continuous",
          "JointModelRUBZ": "continuous", "JointModelRevoluteUnboundedUnaligned": "continuous",
          "JointModelPX": "prismatic", "JointModelPY": "prismatic", "JointModelPZ": "prismatic",
          "JointModelPrismaticUnaligned": "prismatic", "JointModelFreeFlyer": "floating",
          "JointModelPlanar": "planar"}
_BODY = pin.FrameType.BODY


def _kind(joint) -> str:
    name = joint.shortname()
    return "revolute" if name in _REVOLUTE else _KINDS.get(name, name)


# ------------------------------------------------------------------------------ the chain
@dataclass(frozen=True)
class PlanarChain:
    """The arm's chain in the joint plane (the X-Y plane of {B}), read from the model at zero
    joint angles (see the module docstring for the kinematics).

    Attributes:
        joints: the active joints' names, root to tip.
        signs: s_i = +1 (axis +Z in {B}) or -1 (axis -Z) per joint.
        base: r_0 (2,) [m]: joint 1 from the arm base (c, e), in {B}'s axes.
        links: r_1 .. r_n, each (2,) [m]: joint i to joint i + 1, the last to the end
            effector, in {B}'s axes at zero joint angles.
        tool_angle0: phi_0 [rad], the angle in {B} of the end-effector frame's x-axis at zero
            joint angles; None when that axis is along Z (no tool angle).
    """

    joints: tuple
    signs: tuple
    base: tuple
    links: tuple
    tool_angle0: float | None

    @property
    def n(self) -> int:
        """The number of active joints."""
        return len(self.joints)

    @property
    def lengths(self) -> tuple:
        """l_i = |r_i| [m], i = 1 .. n (the last: joint n to the end effector)."""
        return tuple(math.hypot(x, y) for x, y in self.links)

    @property
    def offsets(self) -> tuple:
        """delta_i = atan2(r_i) [rad]: the angle of r_i in {B} at zero joint angles."""
        return tuple(math.atan2(y, x) for x, y in self.links)

    def angles(self, theta) -> np.ndarray:
        """phi_k = s_1 theta_1 + ... + s_k theta_k (n,) [rad]: how far joint k has turned the
        links beyond it, about +Z of {B}, for the joint angles theta (n,) [rad]."""
        return np.cumsum(np.asarray(self.signs, dtype=float) * _thetas(theta, self.n))

    def points(self, theta) -> np.ndarray:
        """(n + 1, 2) [m]: joints 1 .. n and the end effector from the arm base (c, e), in
        {B}'s axes, for the joint angles theta (n,) [rad]."""
        out = np.empty((self.n + 1, 2))
        p = np.array(self.base, dtype=float)
        out[0] = p
        for k, (phi, (x, y)) in enumerate(zip(self.angles(theta), self.links), start=1):
            c, s = math.cos(phi), math.sin(phi)
            p = p + (c * x - s * y, s * x + c * y)
            out[k] = p
        return out

    def tool_angle(self, theta) -> float:
        """phi_0 + phi_n [rad] (not wrapped): the end-effector frame's x-axis in {B} for the
        joint angles theta (n,) [rad]; add the pitch psi for its angle in {S}.

        Raises:
            ModelError: the end-effector frame's x-axis is along Z (no tool angle).
        """
        return self.require_tool_angle() + float(self.angles(theta)[-1])

    def require_tool_angle(self) -> float:
        """phi_0 [rad], or ModelError when the end-effector frame's x-axis is along Z."""
        if self.tool_angle0 is None:
            raise ModelError("the end-effector frame's x-axis is along the joint axes (Z): it "
                             "has no angle in the X-Y plane, so no tool angle; choose an "
                             "end-effector frame whose x-axis lies in the joint plane")
        return self.tool_angle0


def _thetas(theta, n: int) -> np.ndarray:
    arr = np.asarray(theta, dtype=float)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InputError(f"theta must be {n} finite joint angles [rad], got {theta!r}")
    return arr


def _vec(v) -> tuple:
    return (float(v[0]), float(v[1]))


def read_chain(model: pin.Model, joint_ids, frame_id: int, rotation=None, origin=None,
               source: str = "the arm") -> PlanarChain:
    """The :class:`PlanarChain` of a Pinocchio model at zero joint angles, checking that every
    active axis is parallel to Z (|X|, |Y| <= :data:`AXIS_TOL`).

    Args:
        model: a model whose joints ``joint_ids`` (the active ones, root to tip) are revolute
            and in series, the first attached to the model's base (the universe, or a root
            joint at its zero); the frame ``frame_id`` (the end effector) moves with the last.
        joint_ids: the Pinocchio ids of the active joints.
        frame_id: the Pinocchio id of the end-effector frame.
        rotation: R (3, 3): {B}'s axes from the base's (the mount rotation for an arm alone;
            None: the identity, the base is {B}).
        origin: the arm base (c, e, 0) [m] in the base's coordinates (None: the origin).
        source: the model's name, for the messages.

    Raises:
        ModelError: an active axis is not parallel to Z in {B} (the message names the joint,
            its axis and the mount_rpy that would align it).
    """
    R0 = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    o = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    names, signs = [], []
    for j in joint_ids:
        axis = R0 @ data.J[3:, model.joints[j].idx_v]
        name = model.names[j]
        if max(abs(axis[0]), abs(axis[1])) > AXIS_TOL:
            raise ModelError(_axis_message(source, name, axis, R0))
        names.append(name)
        signs.append(1 if axis[2] > 0 else -1)
    jp = model.jointPlacements
    R = R0 @ jp[joint_ids[0]].rotation
    base = _vec(R0 @ (jp[joint_ids[0]].translation - o))
    links = []
    for j in joint_ids[1:]:
        links.append(_vec(R @ jp[j].translation))
        R = R @ jp[j].rotation
    frame = model.frames[frame_id]
    links.append(_vec(R @ frame.placement.translation))
    x_axis = R @ frame.placement.rotation[:, 0]
    phi0 = (math.atan2(x_axis[1], x_axis[0]) if math.hypot(x_axis[0], x_axis[1]) > AXIS_TOL
            else None)
    return PlanarChain(tuple(names), tuple(signs), base, tuple(links), phi0)


def _axis_message(source: str, name: str, axis: np.ndarray, R0: np.ndarray) -> str:
    """The axis of ``name`` is not parallel to Z: say so, and give the mount_rpy that makes it
    +Z or -Z (the smallest rotation from the axis to the nearer of the two)."""
    a = axis / np.linalg.norm(axis)
    target = np.array([0.0, 0.0, 1.0 if a[2] >= 0 else -1.0])
    k = np.cross(a, target)
    s, c = np.linalg.norm(k), float(a @ target)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]]) / s
    align = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    rpy = [float(v) for v in pin.rpy.matrixToRpy(align @ R0)]
    return (f"{source}: the axis of active joint {name!r} is ({axis[0]:.9g}, {axis[1]:.9g}, "
            f"{axis[2]:.9g}) in {{B}} once mounted: it must be parallel to the pitch axis Z "
            f"(|X|, |Y| <= {AXIS_TOL:g}); mount_rpy = ({rpy[0]!r}, {rpy[1]!r}, {rpy[2]!r}) "
            f"would make it {'+' if target[2] > 0 else '-'}Z")


# ------------------------------------------------------------------------------ the arm
def _names(value, what: str) -> tuple:
    if isinstance(value, str) or not isinstance(value, (tuple, list)) \
            or not all(isinstance(v, str) and v for v in value):
        raise InputError(f"{what} must be a tuple of joint names (str), got {value!r}")
    if len(set(value)) != len(value):
        raise InputError(f"{what} names a joint twice: {tuple(value)!r}")
    return tuple(value)


def _finite3(value, what: str, unit: str) -> tuple:
    try:
        vals = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be 3 numbers [{unit}], got {value!r}") from None
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise InputError(f"{what} must be 3 finite numbers [{unit}], got {value!r}")
    return vals


def _locked_values(locked) -> dict:
    if locked is None:
        return {}
    if not isinstance(locked, dict):
        raise InputError(f"locked must be a dict {{joint name: value}} (rad for a revolute "
                         f"joint, m for a prismatic one), got {locked!r}")
    out = {}
    for name, value in locked.items():
        if not isinstance(name, str) or not name:
            raise InputError(f"locked: joint names must be non-empty str, got {name!r}")
        if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                or not math.isfinite(float(value)):
            raise InputError(f"locked[{name!r}] = {value!r} is invalid: must be a finite number "
                             "(rad for a revolute joint, m for a prismatic one)")
        out[name] = float(value)
    return out


class Arm:
    """A serial arm from a URDF, reduced to its n = 2 or 3 active joints, ready to be mounted
    on the vehicle (``pinmm.MobileManipulator(params, arm=arm)``).

    Build it with :meth:`from_urdf`. Units: lengths [m], angles [rad], masses [kg], torques
    [N m].

    Attributes:
        source: the URDF's path (str); text: its text.
        model: the reduced Pinocchio model of the arm alone (its root link fixed to the
            universe; q = theta (n,) [rad], the URDF's own joint angles; Pinocchio's default
            gravity: the vehicle's model sets -Y).
        joints: the active joints' names, root to tip (theta_1 .. theta_n).
        links: the URDF links moved by each active joint (its child link).
        locked: the locked joints, name -> value [rad or m].
        end_effector: the end-effector frame's name (a URDF link, or ``<link>_tool`` with a
            ``tool_offset``).
        tool_offset: the end-effector point in the named frame (3,) [m].
        mount_rpy: (roll, pitch, yaw) [rad] of the mount in {B}; mount_rotation: its matrix.
        chain: the :class:`PlanarChain` in {B}'s axes.
        effort_limits: the active joints' URDF effort limits (n,) [N m] (0 where the URDF
            gives none).
        mass: the total mass of the arm's links (the locked and the fixed ones included) [kg].
        n: the number of active joints.
    """

    #: The :class:`pinmm.Params` fields of the paper's arm that a URDF arm replaces (ignored
    #: by ``MobileManipulator(params, arm=arm)``).
    IGNORED_PARAMS = ("l1", "l2", "m1", "m2")

    @staticmethod
    def check(arm, none: bool = True):
        """``arm`` itself if it is an :class:`Arm` (or None where ``none``: the paper's arm);
        else InputError naming the value."""
        if isinstance(arm, Arm) or (none and arm is None):
            return arm
        alt = " or None (the paper's arm)" if none else ""
        raise InputError(f"arm must be a pinmm.Arm (pinmm.Arm.from_urdf(...)){alt}, got "
                         f"{arm!r}")

    def __init__(self, *, source, text, model, joints, links, locked, end_effector,
                 tool_offset, mount_rpy, chain, effort_limits, mass):
        """Use :meth:`from_urdf`. Keyword arguments (source, text, model, joints, links,
        locked, end_effector, tool_offset, mount_rpy, chain, effort_limits, mass): the
        attributes of the class docstring."""
        self.source, self.text, self.model = source, text, model
        self.joints, self.links, self.locked = joints, links, dict(locked)
        self.end_effector, self.tool_offset = end_effector, tool_offset
        self.mount_rpy = mount_rpy
        self.mount_rotation = pin.rpy.rpyToMatrix(*mount_rpy)
        self.chain, self.effort_limits, self.mass = chain, effort_limits, mass

    @property
    def n(self) -> int:
        """The number of active joints."""
        return len(self.joints)

    @classmethod
    def from_urdf(cls, path, joints, end_effector: str = "tool0", locked=None,
                  mount_rpy=(0.0, 0.0, 0.0), *, tool_offset=(0.0, 0.0, 0.0)) -> "Arm":
        """Read, reduce and check an arm's URDF.

        Args:
            path: the URDF file (str or os.PathLike); meshes are not loaded.
            joints: the active joints (2 or 3 names), root to tip: revolute, their axes
                parallel to Z of {B} once mounted.
            end_effector: the end-effector frame (a URDF link carried by the last active
                joint), e.g. ``"tool0"`` for a UR5.
            locked: {joint name: value} for every other movable joint (its angle [rad], or
                its position [m] for a prismatic joint); None: no joint is locked.
            mount_rpy: (roll, pitch, yaw) [rad] of the arm's root link in {B} (about {B}'s
                axes, URDF convention): e.g. (-pi/2, 0, 0) puts a UR5's Z (up) along {B}'s Y.
            tool_offset: the end-effector point in the ``end_effector`` frame (3,) [m] (for an
                arm without a tip link, e.g. the double pendulum).

        Raises:
            InputError: a malformed argument; a movable joint that is neither in ``joints``
                nor in ``locked`` (named); a name that is not a movable joint of the URDF;
                fewer than 2 or more than 3 active joints ("lock joints to reach n <= 3");
                the active joints listed out of root-to-tip order.
            ModelFileNotFoundError: no such file.
            ModelError: a malformed URDF (the message names the element); an active joint
                that is prismatic or continuous (Pinocchio's cos/sin joint) or not in series
                with the others; a locked joint with more than one coordinate; an active axis
                not parallel to Z within :data:`AXIS_TOL` after mounting (named, with its
                axis and the mount_rpy that aligns it); a missing end-effector frame, or one
                not carried by the last active joint; zero arm mass, or no mass beyond the
                first active joint.
        """
        active = _names(joints, "joints")
        locks = _locked_values(locked)
        if not isinstance(end_effector, str) or not end_effector:
            raise InputError(f"end_effector must be a frame name (a non-empty str), got "
                             f"{end_effector!r}")
        rpy = _finite3(mount_rpy, "mount_rpy (roll, pitch, yaw)", "rad")
        offset = _finite3(tool_offset, "tool_offset", "m")
        if not MIN_JOINTS <= len(active) <= MAX_JOINTS:
            more = (f"; lock joints to reach n <= {MAX_JOINTS} (locked={{name: angle}})"
                    if len(active) > MAX_JOINTS else
                    "; the line task needs 2 (the point) or 3 (the point and the tool angle)")
            raise InputError(f"joints names {len(active)} active joints {active!r}: an arm "
                             f"on the vehicle needs n = {MIN_JOINTS} or {MAX_JOINTS}{more}")
        text = read_urdf(path)
        source = str(path)
        _, _, _, roots, _ = read_tree(text, source)
        if len(roots) != 1:
            raise ModelError(f"{source}: a URDF must have a single root link, got {roots}")
        try:
            full = pin.buildModelFromXML(text)
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"{source}: Pinocchio could not build the model: {exc}") from exc
        ids = _check_joint_names(full, active, locks, source)
        q_ref = pin.neutral(full)
        for name, value in locks.items():
            j = full.joints[full.getJointId(name)]
            if j.nq == 1:
                q_ref[j.idx_q] = value
            else:  # a continuous joint: (cos, sin) of its angle
                q_ref[j.idx_q:j.idx_q + 2] = math.cos(value), math.sin(value)
        effort = tuple(float(full.effortLimit[full.joints[ids[n]].idx_v]) for n in active)
        model = pin.buildReducedModel(full, [ids[n] for n in locks], q_ref)
        order = tuple(model.names[1:])
        if any(model.parents[k] != k - 1 for k in range(1, model.njoints)):
            apart = [model.names[k] for k in range(1, model.njoints) if model.parents[k] != k - 1]
            raise ModelError(f"{source}: the active joints {order!r} are not in series: "
                             f"{apart[0]!r} does not move with the joint before it (each active "
                             "joint must carry the next)")
        if order != active:
            raise InputError(f"joints must be listed from the root to the tip: {order!r}, got "
                             f"{active!r}")
        fid, ee_name = _end_effector(model, end_effector, offset, source)
        mass = float(sum(model.inertias[k].mass for k in range(model.njoints)))
        moving = float(sum(model.inertias[k].mass for k in range(1, model.njoints)))
        if not mass > 0.0:
            raise ModelError(f"{source}: the arm's total mass is {mass:g} kg: the URDF's links "
                             "carry no mass (give them <inertial> with <mass value> > 0)")
        if not moving > 0.0:
            raise ModelError(f"{source}: the links moved by the active joints {active!r} carry "
                             f"no mass ({moving:g} kg of the arm's {mass:g} kg): the mass "
                             "matrix would be singular")
        R = pin.rpy.rpyToMatrix(*rpy)
        chain = read_chain(model, list(range(1, model.njoints)), fid, R, None, source)
        links = tuple(_child_link(model, k) for k in range(1, model.njoints))
        return cls(source=source, text=text, model=model, joints=active, links=links,
                   locked=locks, end_effector=ee_name, tool_offset=offset, mount_rpy=rpy,
                   chain=chain, effort_limits=effort, mass=mass)

    def __repr__(self) -> str:
        return (f"Arm({os.path.basename(self.source)!r}, joints={self.joints!r}, "
                f"end_effector={self.end_effector!r}, mass={self.mass:.6g} kg)")


def _check_joint_names(full: pin.Model, active: tuple, locks: dict, source: str) -> dict:
    """Every movable joint of the URDF is active or locked, and each named joint exists:
    returns name -> Pinocchio id."""
    movable = list(full.names[1:])
    ids = {name: full.getJointId(name) for name in movable}
    for what, names in (("joints", active), ("locked", tuple(locks))):
        unknown = [n for n in names if n not in ids]
        if unknown:
            raise InputError(f"{source}: {what} names {unknown}, not movable joints of the URDF "
                             f"(its movable joints: {movable}; fixed joints need no entry)")
    both = [n for n in active if n in locks]
    if both:
        raise InputError(f"joint(s) {both} are both active (joints=) and locked (locked=)")
    left = [n for n in movable if n not in active and n not in locks]
    if left:
        raise InputError(f"{source}: joint(s) {left} are neither active (joints=...) nor locked "
                         "(locked={name: value}): name each of them in one of the two")
    for name in active:
        kind = _kind(full.joints[ids[name]])
        if kind != "revolute":
            why = (" (Pinocchio makes a URDF 'continuous' joint a cos/sin joint: give it "
                   "<limit>s and type 'revolute')" if kind == "continuous" else "")
            raise ModelError(f"{source}: active joint {name!r} is {kind}: the active joints "
                             f"must be revolute{why}; lock it instead (locked={{{name!r}: "
                             "value}})")
    for name in locks:
        j = full.joints[ids[name]]
        if j.nq > 2 or (j.nq == 2 and _kind(j) != "continuous"):
            raise ModelError(f"{source}: joint {name!r} is {_kind(j)} ({j.nq} coordinates): "
                             "pinmm locks joints with one value (revolute, continuous or "
                             "prismatic)")
    return ids


def _end_effector(model: pin.Model, name: str, offset: tuple, source: str) -> tuple[int, str]:
    """The end-effector frame's id and name (a frame ``<name>_tool`` at ``offset`` when it is
    not zero), carried by the last active joint."""
    if not model.existFrame(name):
        links = [f.name for f in model.frames if f.type == _BODY]
        raise ModelError(f"{source}: end-effector frame {name!r} not found; the URDF's links: "
                         f"{links} (pass one as end_effector=...)")
    fid = (model.getFrameId(name, _BODY) if model.existFrame(name, _BODY)
           else model.getFrameId(name))
    frame = model.frames[fid]
    last = model.njoints - 1
    if frame.parentJoint != last:
        where = (f"moves with joint {model.names[frame.parentJoint]!r}" if frame.parentJoint
                 else "is fixed to the arm's base")
        raise ModelError(f"{source}: end-effector frame {name!r} {where}, not with the last "
                         f"active joint {model.names[last]!r}: the end effector must be carried "
                         "by the last active joint")
    if offset == (0.0, 0.0, 0.0):
        return fid, name
    tool = f"{name}_tool"
    if model.existFrame(tool):
        raise ModelError(f"{source}: the frame {tool!r} for tool_offset exists already")
    placement = frame.placement * pin.SE3(np.eye(3), np.array(offset))
    return model.addFrame(pin.Frame(tool, last, fid, placement, pin.FrameType.OP_FRAME)), tool


def _child_link(model: pin.Model, joint: int) -> str:
    """The URDF link that joint ``joint`` moves: the first BODY frame carried by it."""
    return next(f.name for f in model.frames if f.parentJoint == joint and f.type == _BODY)


# ------------------------------------------------------------------------------ mounting
def _mount(params: Params, arm: Arm) -> pin.SE3:
    """The arm's root link in {B}: the arm base (c, e, 0) [m], rotated by the mount."""
    return pin.SE3(arm.mount_rotation, np.array([params.c, params.e, 0.0]))


def mount_arm(params: Params, arm: Arm) -> BuiltModel:
    """The Pinocchio model of the vehicle of ``params`` carrying ``arm`` (3 + n DoF).

    The vehicle is the one of :func:`pinmm.system.urdf.vehicle_urdf` (m_B at the origin of {B},
    central inertia I_G, the axle frames at (-b, 0) and (a - b, 0)) on the composite PX-PY-RZ
    root joint; the reduced arm is appended at the arm base (c, e) of {B} with the mount
    rotation (``pin.appendModel``); the links fixed to the arm's root join the vehicle's body.
    Gravity -g Y. The arm fields of ``params`` (l1, l2, m1, m2) do not enter.

    Args:
        params: the vehicle's parameters (m_B, I_G, a, b, c, e, g) [SI].
        arm: the :class:`Arm`.

    Returns:
        A :class:`pinmm.system.build.BuiltModel` whose roles are "vehicle", "joint1" ..
        "joint<n>", "link1" .. "link<n>", "end_effector", "rear_axle", "front_axle", its text
        :func:`mounted_urdf`.

    Raises:
        InputError: ``params`` or ``arm`` of the wrong type. ModelError: an arm frame or joint
        named like one of the vehicle's.
    """
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    Arm.check(arm, none=False)
    vehicle = pin.buildModelFromXML(vehicle_urdf(params), root_joint(), ROOT_JOINT)
    clash = sorted({f.name for f in arm.model.frames[1:]}
                   & ({f.name for f in vehicle.frames} | {MOUNT_JOINT}))
    if clash:
        raise ModelError(f"{arm.source}: the arm's link or joint name(s) {clash} are the "
                         f"vehicle's (pinmm names {list(VEHICLE_LINKS)}, {ROOT_JOINT!r} and "
                         f"{MOUNT_JOINT!r}): rename them in the arm's URDF")
    model = pin.appendModel(vehicle, arm.model, vehicle.getFrameId("vehicle", _BODY),
                            _mount(params, arm))
    model.gravity = pin.Motion(np.array([0.0, -params.g, 0.0, 0.0, 0.0, 0.0]))
    joint_ids = {"root": model.getJointId(ROOT_JOINT)}
    names = {"vehicle": "vehicle", "end_effector": arm.end_effector, "rear_axle": "rear_axle",
             "front_axle": "front_axle"}
    for i, (joint, link) in enumerate(zip(arm.joints, arm.links), start=1):
        joint_ids[f"joint{i}"] = model.getJointId(joint)
        names[f"joint{i}"], names[f"link{i}"] = joint, link
    frame_ids = {role: int(model.getFrameId(names[role], _BODY))
                 for role in names if not role.startswith(("joint", "end_effector"))}
    frame_ids["end_effector"] = int(model.getFrameId(arm.end_effector))
    return BuiltModel(model, mounted_urdf(params, arm), f"{arm.source} mounted on the vehicle",
                      names, frame_ids, joint_ids)


def mounted_urdf(params: Params, arm: Arm) -> str:
    """The vehicle of ``params`` carrying ``arm`` as one URDF text, for the viewers: the
    vehicle's links (:func:`pinmm.system.urdf.vehicle_urdf`), the fixed joint
    :data:`MOUNT_JOINT` from ``vehicle`` to the arm's root link at (c, e, 0) [m] with the rpy
    ``arm.mount_rpy``, then the arm's links, joints and materials as its URDF has them (its
    other elements, e.g. <transmission> and <gazebo>, are left out; mesh files found beside
    the URDF or in a ``package://`` folder above it are given as absolute paths; an arm
    material named like a vehicle's is renamed ``arm_<name>``).

    Args:
        params: the vehicle's parameters (m_B, I_G, a, b, c, e) [SI].
        arm: the :class:`Arm`.
    """
    vehicle = ET.fromstring(vehicle_urdf(params).split("\n", 1)[1].encode("utf-8"))
    arm_root = ET.fromstring(arm.text.encode("utf-8"))
    taken = {m.get("name") for m in vehicle.findall("material")}
    renamed = {m.get("name"): f"arm_{m.get('name')}" for m in arm_root.findall("material")
               if m.get("name") in taken}
    children = {j.find("child").get("link") for j in arm_root.findall("joint")}
    root_link = next(l.get("name") for l in arm_root.findall("link")
                     if l.get("name") not in children)
    mount = ET.SubElement(vehicle, "joint", name=MOUNT_JOINT, type="fixed")
    ET.SubElement(mount, "parent", link="vehicle")
    ET.SubElement(mount, "child", link=root_link)
    ET.SubElement(mount, "origin", xyz=f"{params.c!r} {params.e!r} 0.0",
                  rpy=" ".join(repr(v) for v in arm.mount_rpy))
    here = Path(arm.source).resolve().parent
    for el in arm_root:
        if el.tag not in ("link", "joint", "material"):
            continue
        el = copy.deepcopy(el)
        for mat in el.iter("material"):
            if mat.get("name") in renamed:
                mat.set("name", renamed[mat.get("name")])
        for mesh in el.iter("mesh"):
            mesh.set("filename", _mesh_path(mesh.get("filename", ""), here))
        vehicle.append(el)
    ET.indent(vehicle)
    comment = (f"<!-- Generated by pinmm: the vehicle from Params carrying the arm of "
               f"{arm.source} (joints {', '.join(arm.joints)}; locked "
               f"{', '.join(f'{k} = {v!r}' for k, v in arm.locked.items()) or 'none'}), "
               f"mounted by the fixed joint '{MOUNT_JOINT}'. -->")
    return ("<?xml version='1.0' encoding='UTF-8'?>\n" + comment + "\n"
            + ET.tostring(vehicle, encoding="unicode") + "\n")


def _mesh_path(name: str, here: Path) -> str:
    """``name`` as an absolute path when the file is found (relative to the URDF's folder, or
    ``package://<pkg>/<rest>`` in a folder <pkg> above it); else unchanged."""
    if name.startswith("package://"):
        pkg, _, rest = name[len("package://"):].partition("/")
        for folder in (here, *here.parents):
            if folder.name == pkg and (folder / rest).is_file():
                return str(folder / rest)
        return name
    if name.startswith("file://"):
        return name[len("file://"):]
    if "://" not in name and not os.path.isabs(name) and (here / name).is_file():
        return str(here / name)
    return name


# ------------------------------------------------------------------------------ the collection
def example_robot_urdf(name: str) -> Path:
    """The path of a URDF of Pinocchio's robot collection (``example-robot-data``, installed
    by ``pip install 'pinmm[robots]'``).

    Args:
        name: its path inside the collection's ``robots`` folder, e.g.
            ``"ur_description/urdf/ur5_robot.urdf"``, or a file name found once in it, e.g.
            ``"so101.urdf"``.

    Raises:
        ModelFileNotFoundError: example-robot-data is not installed (the message says how to
            install it), or it has no such URDF (the message lists those with that name).
    """
    if not isinstance(name, str) or not name:
        raise InputError(f"name must be a URDF path in example-robot-data (str), got {name!r}")
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise ModelFileNotFoundError(
            f"{name!r}: example-robot-data is not installed (pip install 'pinmm[robots]', or "
            "pip install example-robot-data)") from None
    files = [f for f in (dist.files or ()) if "/robots/" in f"/{f}" and str(f).endswith(".urdf")]
    rel = [f for f in files if str(f).endswith(f"/robots/{name}")]
    if not rel and "/" not in name:
        rel = [f for f in files if f.name == name]
    if len(rel) != 1:
        near = sorted(str(f).split("/robots/", 1)[1] for f in files
                      if Path(name).stem.split("_")[0] in f.name)[:10]
        what = "several URDFs" if rel else "no URDF"
        raise ModelFileNotFoundError(f"example-robot-data has {what} named {name!r}"
                                     f"{f'; similar: {near}' if near else ''}")
    return Path(dist.locate_file(rel[0])).resolve()
