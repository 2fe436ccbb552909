"""Build the Pinocchio model of the mobile manipulator from its URDF.

The URDF's root link (the vehicle) is attached to the world by a composite PX-PY-RZ joint, so
Pinocchio's q and v are exactly the minimal coordinates [x, y, psi, theta1, theta2] and their
rates (no cos/sin storage, no body-frame velocities). Gravity is set to -g along Y of {S}
(Pinocchio's default is -Z). A user's URDF may name its elements as it likes (``joints``,
``end_effector``, ``axles``) if its structure fits (:mod:`pinmm.system.urdf`), and must carry
the rigid-body data of ``params``. :class:`BuiltModel` gives the resolved names and the
Pinocchio ids, so that nothing downstream uses a literal name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError, ModelError
from ..params import Params
from .urdf import (DEFAULT_AXLES, DEFAULT_END_EFFECTOR, DEFAULT_JOINTS, DEFAULT_NAMES,
                   check_names, generate_urdf, read_urdf, validate_urdf)

__all__ = ["BuiltModel", "build_model", "build_from_text", "root_joint", "ROOT_JOINT",
           "GENERATED", "FRAME_ROLES", "JOINT_ROLES"]

#: Name of the PX-PY-RZ joint pinmm adds between the world and the vehicle.
ROOT_JOINT = "root"
#: :attr:`BuiltModel.source` of the URDF generated from Params.
GENERATED = "<generated from Params>"
#: Keys of :attr:`BuiltModel.frame_ids` (Pinocchio BODY frames of these links).
FRAME_ROLES = ("vehicle", "link1", "link2", "end_effector", "rear_axle", "front_axle")
#: Keys of :attr:`BuiltModel.joint_ids`.
JOINT_ROLES = ("root", "joint1", "joint2")


@dataclass(frozen=True)
class BuiltModel:
    """A Pinocchio model built from a URDF (5 DoF, gravity -g Y in {S}).

    Attributes:
        model: the ``pin.Model`` (joints: universe, ``ROOT_JOINT`` (x [m], y [m], psi [rad] of
            {B} in {S}), joint 1 (theta1 [rad]), joint 2 (theta2 [rad])).
        text: the URDF text it was built from.
        source: where the text came from (a path, or "<generated from Params>").
        names: role -> the URDF's name, for the roles "vehicle", "joint1", "joint2", "link1",
            "link2", "end_effector", "rear_axle", "front_axle".
        frame_ids: role -> Pinocchio frame id (the BODY frame of the link) for "vehicle" ({B}
            at the CoM), "link1", "link2" (at their joints), "end_effector", "rear_axle",
            "front_axle".
        joint_ids: role -> Pinocchio joint id for "root", "joint1", "joint2".
    """

    model: pin.Model
    text: str
    source: str
    names: dict
    frame_ids: dict
    joint_ids: dict


def root_joint() -> pin.JointModelComposite:
    """The composite PX-PY-RZ joint that attaches the vehicle to the world: q = (x [m],
    y [m], psi [rad]) of the vehicle frame {B} in {S}."""
    root = pin.JointModelComposite(3)
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    return root


def build_model(params: Params, urdf=None, *, joints=DEFAULT_JOINTS,
                end_effector: str = DEFAULT_END_EFFECTOR, axles=DEFAULT_AXLES) -> BuiltModel:
    """The Pinocchio model for ``params``.

    Args:
        params: the physical parameters [SI].
        urdf: path (str or os.PathLike) of a URDF file, checked against ``params``; None
            generates the URDF from ``params``.
        joints: the URDF's names of joint 1 (theta1: vehicle -> link 1) and joint 2 (theta2:
            link 1 -> link 2), both revolute about Z.
        end_effector: the URDF's name of the end-effector link (fixed to link 2 at (l2, 0)).
        axles: the URDF's names of the (rear, front) axle links, fixed to the vehicle at
            (-b, 0) and (a - b, 0) in {B}.

    Raises:
        InputError: ``params`` is not a Params, ``urdf`` not a path, a name argument malformed.
        ModelFileNotFoundError: no such URDF file.
        ModelError: the URDF is a folder, malformed, does not have the structure pinmm needs,
            or disagrees with ``params`` (the message names the element and the value).
    """
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    joints, end_effector, axles = check_names(joints, end_effector, axles)
    if urdf is None:
        text, source = generate_urdf(params), GENERATED
    else:
        text = read_urdf(urdf)
        source = str(urdf)
    return build_from_text(params, text, source, joints=joints, end_effector=end_effector,
                           axles=axles)


def build_from_text(params: Params, text: str, source: str, *, joints=DEFAULT_JOINTS,
                    end_effector: str = DEFAULT_END_EFFECTOR, axles=DEFAULT_AXLES,
                    validate: bool = True) -> BuiltModel:
    """:func:`build_model` from a URDF's text; raises ModelError as :func:`build_model`.

    Args:
        params: the physical parameters [SI].
        text: the URDF text.
        source: where it came from (a path, or :data:`GENERATED`), named in messages.
        joints, end_effector, axles: the URDF's names, already checked
            (:func:`pinmm.system.urdf.check_names`).
        validate: False skips :func:`pinmm.system.urdf.validate_urdf`, for pinmm's own
            generated URDF with its names (:data:`pinmm.system.urdf.DEFAULT_NAMES`); the
            Pinocchio model is still checked against ``params``.
    """
    names = (validate_urdf(text, source, joints=joints, end_effector=end_effector,
                           axles=axles)["names"] if validate else DEFAULT_NAMES)
    try:
        model = pin.buildModelFromXML(text, root_joint(), ROOT_JOINT)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{source}: Pinocchio could not build the model: {exc}") from exc
    joint_ids, frame_ids = _ids(model, names, source)
    _check_against_params(params, model, names, joint_ids, frame_ids, source)
    model.gravity = pin.Motion(np.array([0.0, -params.g, 0.0, 0.0, 0.0, 0.0]))
    return BuiltModel(model, text, source, dict(names), frame_ids, joint_ids)


def _ids(m: pin.Model, names: dict, source: str) -> tuple[dict, dict]:
    expected = ["universe", ROOT_JOINT, names["joint1"], names["joint2"]]
    if m.nq != 5 or m.nv != 5 or list(m.names) != expected:
        raise ModelError(f"{source}: expected the Pinocchio joints {expected[1:]} with nq = nv = "
                         f"5, got {list(m.names)[1:]} with nq = {m.nq}, nv = {m.nv}")
    joint_ids = {"root": 1, "joint1": 2, "joint2": 3}
    frame_ids = {}
    for role in FRAME_ROLES:
        name = names[role]
        if not m.existFrame(name, pin.FrameType.BODY):
            raise ModelError(f"{source}: link {name!r} ({role}) is not a frame of the Pinocchio "
                             "model")
        frame_ids[role] = int(m.getFrameId(name, pin.FrameType.BODY))
    return joint_ids, frame_ids


def _check_against_params(p: Params, m: pin.Model, names: dict, jid: dict, fid: dict,
                          source: str) -> None:
    """The URDF's rigid-body data, as Pinocchio sees it (a body's inertia includes the links
    fixed to it), must equal the data of ``params``."""
    veh, l1, l2 = names["vehicle"], names["link1"], names["link2"]
    j1, j2 = names["joint1"], names["joint2"]
    I_B, I_1, I_2 = (m.inertias[jid[k]] for k in ("root", "joint1", "joint2"))
    with_fixed = " (with the links fixed to it)"

    def frame_xy(role: str) -> np.ndarray:
        return m.frames[fid[role]].placement.translation[:2]

    checks = [
        (f"mass of link {veh!r}{with_fixed} [kg] (m_B)", I_B.mass, p.m_B),
        (f"mass of link {l1!r}{with_fixed} [kg] (m1)", I_1.mass, p.m1),
        (f"mass of link {l2!r}{with_fixed} [kg] (m2)", I_2.mass, p.m2),
        (f"central inertia izz of link {veh!r} [kg m^2] (I_G)", I_B.inertia[2, 2], p.I_G),
        (f"CoM offset of link {veh!r} from its frame {{B}} [m] (must be 0)",
         float(np.abs(I_B.lever).max()), 0.0),
        (f"CoM x of link {l1!r} (l1/2) [m]", I_1.lever[0], p.l1 / 2),
        (f"CoM y of link {l1!r} [m]", I_1.lever[1], 0.0),
        (f"CoM x of link {l2!r} (l2/2) [m]", I_2.lever[0], p.l2 / 2),
        (f"CoM y of link {l2!r} [m]", I_2.lever[1], 0.0),
        (f"central inertia izz of link {l1!r} [kg m^2] (a point mass)", I_1.inertia[2, 2], 0.0),
        (f"central inertia izz of link {l2!r} [kg m^2] (a point mass)", I_2.inertia[2, 2], 0.0),
        (f"origin x of joint {j1!r} (c) [m]", m.jointPlacements[jid["joint1"]].translation[0],
         p.c),
        (f"origin y of joint {j1!r} (e) [m]", m.jointPlacements[jid["joint1"]].translation[1],
         p.e),
        (f"origin x of joint {j2!r} (l1) [m]", m.jointPlacements[jid["joint2"]].translation[0],
         p.l1),
        (f"origin y of joint {j2!r} [m]", m.jointPlacements[jid["joint2"]].translation[1], 0.0),
        (f"end-effector offset along link 2 of link {names['end_effector']!r} (l2) [m]",
         frame_xy("end_effector")[0], p.l2),
        (f"end-effector offset across link 2 of link {names['end_effector']!r} [m]",
         frame_xy("end_effector")[1], 0.0),
        (f"rear axle x in {{B}} of link {names['rear_axle']!r} (-b) [m]",
         frame_xy("rear_axle")[0], -p.b),
        (f"rear axle y in {{B}} of link {names['rear_axle']!r} [m]", frame_xy("rear_axle")[1],
         0.0),
        (f"front axle x in {{B}} of link {names['front_axle']!r} (a - b) [m]",
         frame_xy("front_axle")[0], p.a - p.b),
        (f"front axle y in {{B}} of link {names['front_axle']!r} [m]",
         frame_xy("front_axle")[1], 0.0),
    ]
    for what, got, want in checks:
        if not math.isclose(float(got), want, rel_tol=1e-12, abs_tol=1e-12):
            raise ModelError(f"{source}: {what} is {float(got)} in the URDF but {want} in params")
