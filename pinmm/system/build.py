"""Build the Pinocchio model of the mobile manipulator from its URDF.

The URDF's root link (the vehicle) is attached to the world by a composite PX-PY-RZ joint, so
Pinocchio's q and v are exactly the minimal coordinates [x, y, psi, theta1, theta2] and their
rates (no cos/sin storage, no body-frame velocities). Gravity is set to -g along Y of {S}
(Pinocchio's default is -Z). A user's URDF must carry the rigid-body data of ``params``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ModelError
from ..params import Params
from .urdf import generate_urdf, read_urdf, validate_urdf

__all__ = ["BuiltModel", "build_model", "root_joint"]


@dataclass(frozen=True)
class BuiltModel:
    """A Pinocchio model built from a URDF (5 DoF, gravity -g Y in {S}).

    Attributes:
        model: the ``pin.Model``.
        text: the URDF text it was built from.
        source: where the text came from (a path, or "<generated from Params>").
    """

    model: pin.Model
    text: str
    source: str


def root_joint() -> pin.JointModelComposite:
    """The composite PX-PY-RZ joint that attaches the vehicle to the world: q = (x [m],
    y [m], psi [rad]) of the vehicle frame {B} in {S}."""
    root = pin.JointModelComposite(3)
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    return root


def build_model(params: Params, urdf=None) -> BuiltModel:
    """The Pinocchio model for ``params``: from the URDF file ``urdf`` (checked against
    ``params``), or generated from ``params`` when None. Raises :class:`pinmm.ModelError`
    naming the offending element."""
    if urdf is None:
        text, source = generate_urdf(params), "<generated from Params>"
    else:
        text, source = read_urdf(urdf), str(urdf)
    summary = validate_urdf(text, source)
    if urdf is not None:
        _check_consistency(params, summary, source)
    try:
        model = pin.buildModelFromXML(text, root_joint(), "root")
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{source}: Pinocchio could not build the model: {exc}") from exc
    _check_model(params, model, source)
    if urdf is not None:
        _check_rigid_body_data(params, model, source)
    model.gravity = pin.Motion(np.array([0.0, -params.g, 0.0, 0.0, 0.0, 0.0]))
    return BuiltModel(model, text, source)


def _check_consistency(p: Params, summary: dict, source: str) -> None:
    expect = {
        "mass of link 'vehicle' [kg]": (summary["masses"]["vehicle"], p.m_B),
        "mass of link 'link1' [kg]": (summary["masses"]["link1"], p.m1),
        "mass of link 'link2' [kg]": (summary["masses"]["link2"], p.m2),
        "origin x of joint theta1 (c) [m]": (summary["joint_origins"]["theta1"][0], p.c),
        "origin y of joint theta1 (e) [m]": (summary["joint_origins"]["theta1"][1], p.e),
        "origin x of joint theta2 (l1) [m]": (summary["joint_origins"]["theta2"][0], p.l1),
    }
    for what, (got, want) in expect.items():
        if not math.isclose(got, want, rel_tol=1e-12, abs_tol=1e-15):
            raise ModelError(f"{source}: {what} is {got} in the URDF but {want} in params")

def _check_rigid_body_data(p: Params, m: pin.Model, source: str) -> None:
    """A given URDF must carry the same rigid-body data as ``params`` (from Pinocchio)."""
    frame = {f.name: f for f in m.frames}
    checks = [
        ("vehicle central inertia izz (I_G) [kg m^2]", m.inertias[1].inertia[2, 2], p.I_G),
        ("vehicle CoM offset from the root [m]", float(np.abs(m.inertias[1].lever).max()),
         0.0),
        ("link1 mass position (l1/2) [m]", m.inertias[2].lever[0], p.l1 / 2),
        ("link2 mass position (l2/2) [m]", m.inertias[3].lever[0], p.l2 / 2),
        ("link1 central inertia izz [kg m^2]",
         m.inertias[2].inertia[2, 2], 0.0),
        ("link2 central inertia izz [kg m^2]",
         m.inertias[3].inertia[2, 2], 0.0),
        ("end-effector offset along link 2 (l2) [m]",
         frame["end_effector"].placement.translation[0], p.l2),
        ("rear axle x in {B} (-b) [m]", frame["rear_axle"].placement.translation[0], -p.b),
        ("front axle x in {B} (a - b) [m]", frame["front_axle"].placement.translation[0],
         p.a - p.b),
    ]
    for what, got, want in checks:
        if not math.isclose(float(got), want, rel_tol=1e-12, abs_tol=1e-12):
            raise ModelError(f"{source}: {what} is {float(got)} in the URDF but {want} from "
                             "params")

def _check_model(p: Params, m: pin.Model, source: str) -> None:
    names = list(m.names)
    if m.nq != 5 or m.nv != 5 or names != ["universe", "root", "theta1", "theta2"]:
        raise ModelError(f"{source}: expected joints [root, theta1, theta2] with nq = nv = 5, "
                         f"got {names[1:]} with nq = {m.nq}, nv = {m.nv}")
    for name in ("rear_axle", "front_axle", "end_effector"):
        if not m.existFrame(name):
            raise ModelError(f"{source}: frame {name!r} missing from the Pinocchio model")
    total = sum(inertia.mass for inertia in m.inertias)
    if not math.isclose(total, p.total_mass, rel_tol=1e-12) and \
            source.startswith("<generated"):
        raise ModelError(f"{source}: total mass {total} kg != {p.total_mass} kg")
