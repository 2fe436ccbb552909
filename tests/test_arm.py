"""Real arms from a URDF (pinmm.Arm, MobileManipulator(params, arm=...)), MODEL.md "Real arms
from a URDF".

Every dynamics check compares with something pinmm does not compute: the built-in model of
the paper's arm (identity a), a vehicle + arm assembled joint by joint in this file from the
URDF read by Pinocchio directly (identity b), the mounted URDF text parsed again, closed
forms, finite differences. The UR5, SO-101 and double pendulum of example-robot-data run in
the slow tests (skipped with a reason when the package is missing)."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm import (Arm, InputError, MobileManipulator, ModelError, ModelFileNotFoundError,
                   NotSupportedError, Params, ReachError, SingularityError)
from pinmm.kinematics import arm_inverse_kinematics, planar_inverse_kinematics
from pinmm.system.arm import example_robot_urdf
from pinmm.system.urdf import generate_urdf

from conftest import random_params

DATA = Path(__file__).parent / "data"
ARM3R = DATA / "arm3r.urdf"
#: The test arm as a 3-joint arm: base_yaw and wrist_roll locked, mounted like a UR5.
ARM3R_ARGS = dict(joints=("shoulder", "elbow", "wrist"), end_effector="tool",
                  locked={"base_yaw": 0.0, "wrist_roll": 0.3}, mount_rpy=(-math.pi / 2, 0.0, 0.0))
#: ... and as a 2-joint arm (the wrist locked too).
ARM2R_ARGS = dict(joints=("shoulder", "elbow"), end_effector="tool",
                  locked={"base_yaw": 0.0, "wrist": 0.2, "wrist_roll": -0.4},
                  mount_rpy=(-math.pi / 2, 0.0, 0.0))
FIELD = Params(m_B=60, I_G=8, a=1.0, b=0.5, c=0.1, e=0.25, k1=6000, k2=6000, c1=300, c2=300)


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


def wrap(angle):
    return (angle + math.pi) % (2 * math.pi) - math.pi


def states(rng, nv, count=8):
    for _ in range(count):
        q = np.concatenate([rng.uniform(-2, 2, 1), rng.uniform(-0.2, 0.2, 1),
                            rng.uniform(-0.5, 0.5, 1), rng.uniform(-np.pi, np.pi, nv - 3)])
        yield q, rng.normal(0, 1.5, nv), rng.normal(0, 5, nv)


# ------------------------------------------------------------------ independent assemblies
def rpy_matrix(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll), written out here (URDF's fixed-axis convention)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def assembled(params: Params, path, locked: dict, mount_rpy) -> pin.Model:
    """The vehicle carrying the arm, assembled in the test: the URDF read by Pinocchio, the
    locked joints reduced, and the arm's joints and bodies added one by one onto a planar
    vehicle (PX-PY-RZ root, m_B and I_G at its origin) at the mount (c, e, 0) rotated by
    mount_rpy; gravity -g Y."""
    full = pin.buildModelFromUrdf(str(path))
    q_ref = pin.neutral(full)
    for name, value in locked.items():
        q_ref[full.joints[full.getJointId(name)].idx_q] = value
    arm = pin.buildReducedModel(full, [full.getJointId(n) for n in locked], q_ref)
    model = pin.Model()
    planar = pin.JointModelComposite(3)
    for joint in (pin.JointModelPX(), pin.JointModelPY(), pin.JointModelRZ()):
        planar.addJoint(joint)
    root = model.addJoint(0, planar, pin.SE3.Identity(), "planar")
    model.appendBodyToJoint(root, pin.Inertia(params.m_B, np.zeros(3), np.eye(3) * params.I_G),
                            pin.SE3.Identity())
    mount = pin.SE3(rpy_matrix(*mount_rpy), np.array([params.c, params.e, 0.0]))
    model.appendBodyToJoint(root, arm.inertias[0], mount)  # the arm's base rides the vehicle
    ids = {0: root}
    for k in range(1, arm.njoints):
        parent = arm.parents[k]
        placement = mount * arm.jointPlacements[k] if parent == 0 else arm.jointPlacements[k]
        ids[k] = model.addJoint(ids[parent], arm.joints[k], placement, arm.names[k])
        model.appendBodyToJoint(ids[k], arm.inertias[k], pin.SE3.Identity())
    model.gravity = pin.Motion(np.array([0.0, -params.g, 0.0, 0.0, 0.0, 0.0]))
    return model


def dynamics(model: pin.Model, params: Params, q, qd):
    """(M, h) of a Pinocchio model, h without the vehicle's weight (MODEL.md)."""
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.rnea(model, data, q, qd, np.zeros(model.nv))
    h[1] -= params.m_B * params.g
    return M, h


def check_against(mm: MobileManipulator, model: pin.Model, rng, tol=1e-12):
    for q, qd, _ in states(rng, mm.nv):
        M, h = dynamics(model, mm.params, q, qd)
        assert rel(mm.mass_matrix(q), M) < tol
        assert rel(mm.bias_forces(q, qd), h) < tol


def paper_arm_urdf(params: Params, path: Path) -> Path:
    """The arm part of pinmm's own URDF: links 1, 2 and the end effector, joint 1 moved to a
    massless root link ``arm_base`` (the mount (c, e) is then pinmm's)."""
    whole = ET.fromstring(generate_urdf(params).encode("utf-8"))
    arm = ET.Element("robot", name="paper_arm")
    ET.SubElement(arm, "link", name="arm_base")
    keep = {"link1", "link2", "end_effector"}
    arm.extend(el for el in whole.findall("link") if el.get("name") in keep)
    for joint in whole.findall("joint"):
        if joint.find("child").get("link") in keep:
            if joint.get("name") == "theta1":
                joint.find("parent").set("link", "arm_base")
                joint.find("origin").set("xyz", "0.0 0.0 0.0")
            arm.append(joint)
    arm.extend(whole.findall("material"))
    path.write_text(ET.tostring(arm, encoding="unicode"))
    return path


def from_text(mm: MobileManipulator) -> pin.Model:
    """The model Pinocchio builds from ``mm.urdf_text`` (with the planar root and the locked
    joints reduced)."""
    planar = pin.JointModelComposite(3)
    for joint in (pin.JointModelPX(), pin.JointModelPY(), pin.JointModelRZ()):
        planar.addJoint(joint)
    full = pin.buildModelFromXML(mm.urdf_text, planar)
    q_ref = pin.neutral(full)
    for name, value in mm.arm.locked.items():
        q_ref[full.joints[full.getJointId(name)].idx_q] = value
    model = pin.buildReducedModel(full, [full.getJointId(n) for n in mm.arm.locked], q_ref)
    model.gravity = pin.Motion(np.array([0.0, -mm.params.g, 0.0, 0.0, 0.0, 0.0]))
    return model


def aligning_rpy(path, joint: str, locked: dict):
    """mount_rpy that puts ``joint``'s axis along +Z of {B} and the arm's own Z (up) along Y,
    computed here from the URDF read by Pinocchio (rows of R: u = v x w, v, w = the axis)."""
    full = pin.buildModelFromUrdf(str(path))
    q = pin.neutral(full)
    for name, value in locked.items():
        q[full.joints[full.getJointId(name)].idx_q] = value
    data = full.createData()
    pin.computeJointJacobians(full, data, q)
    w = data.J[3:, full.joints[full.getJointId(joint)].idx_v]
    w = w / np.linalg.norm(w)
    up = np.array([0.0, 0.0, 1.0])
    v = up - (up @ w) * w
    v /= np.linalg.norm(v)
    R = np.vstack([np.cross(v, w), v, w])
    return tuple(float(a) for a in pin.rpy.matrixToRpy(R))


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def arm3r():
    return Arm.from_urdf(ARM3R, **ARM3R_ARGS)


@pytest.fixture(scope="module")
def mm3(arm3r):
    return MobileManipulator(FIELD, arm=arm3r)


@pytest.fixture(scope="module")
def mm2():
    return MobileManipulator(FIELD, arm=Arm.from_urdf(ARM3R, **ARM2R_ARGS))


# ------------------------------------------------------------------ (a) the paper's arm
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_paper_arm_from_its_urdf_is_the_built_in_model(seed, tmp_path):
    rng = np.random.default_rng(seed)
    params = Params() if seed == 0 else random_params(rng)
    arm = Arm.from_urdf(paper_arm_urdf(params, tmp_path / "arm.urdf"),
                        joints=("theta1", "theta2"), end_effector="end_effector")
    assert arm.mass == params.m1 + params.m2
    mm, ref = MobileManipulator(params, arm=arm), MobileManipulator(params)
    assert mm.chain == ref.chain
    assert mm.chain.links == ((params.l1, 0.0), (params.l2, 0.0))
    for q, qd, qdd in states(rng, 5):
        assert rel(mm.mass_matrix(q), ref.mass_matrix(q)) < 1e-12
        assert rel(mm.bias_forces(q, qd), ref.bias_forces(q, qd)) < 1e-12
        assert rel(mm.inverse_dynamics(q, qd, qdd), ref.inverse_dynamics(q, qd, qdd)) < 1e-12
        assert rel(mm.interaction_wrench(q, qd, qdd), ref.interaction_wrench(q, qd, qdd)) < 1e-12
        assert rel(mm.end_effector(q), ref.end_effector(q)) < 1e-14
        assert abs(wrap(mm.tool_angle(q) - (q[2] + q[3] + q[4]))) < 1e-14
        pts, ref_pts = mm.frame_positions(q), ref.frame_positions(q)
        assert rel(pts["arm_base"], ref_pts["joint1"]) < 1e-14
        for name in ref.frame_points:
            assert rel(pts[name], ref_pts[name]) < 1e-14, name
        T, T_ref = mm.homogeneous_transforms(q), ref.homogeneous_transforms(q)
        assert T.keys() == T_ref.keys()
        for key in T:
            assert rel(T[key], T_ref[key]) < 1e-14, key


# ------------------------------------------------------------------ (b, d) the 3R test arm
def test_the_test_arm_is_read_as_urdf_says(arm3r):
    assert arm3r.n == 3 and arm3r.joints == ("shoulder", "elbow", "wrist")
    assert arm3r.links == ("upper_arm", "forearm", "wrist_link")
    assert arm3r.effort_limits == (60.0, 40.0, 12.0)
    assert math.isclose(arm3r.mass, 1.5 + 1.1 + 3.0 + 2.0 + 0.6 + 0.4, rel_tol=1e-15)
    ch = arm3r.chain
    assert ch.signs == (-1, -1, -1)  # the arm's Y is -Z of {B} with roll = -pi/2
    # joint 1 at the turret's (0, 0.07, 0.18) of the arm: (0, 0.18, -0.07) in {B}
    assert np.allclose(ch.base, (0.0, 0.18), atol=1e-15)
    assert np.allclose(ch.links[0], (0.0, 0.4), atol=1e-15)
    assert np.allclose(ch.links[1], (0.0, 0.35), atol=1e-15)
    # the tool at (0.02 cos 0.3, 0.02 sin 0.3, 0.16) of the wrist frame, turned 0.3 about Y
    x, z = 0.02 * math.cos(0.3), 0.16
    assert np.allclose(ch.links[2], (x * math.cos(0.3) + z * math.sin(0.3),
                                     -x * math.sin(0.3) + z * math.cos(0.3)), atol=1e-15)
    assert math.isclose(ch.tool_angle0, math.pi / 2 - 0.3, rel_tol=1e-15)


@pytest.mark.parametrize("args", [ARM3R_ARGS, ARM2R_ARGS], ids=["3R", "2R"])
def test_the_test_arm_equals_an_independent_assembly(args):
    rng = np.random.default_rng(3)
    for params in (FIELD, random_params(rng)):
        mm = MobileManipulator(params, arm=Arm.from_urdf(ARM3R, **args))
        assert (mm.nv, mm.model.nq) == (3 + len(args["joints"]),) * 2
        check_against(mm, assembled(params, ARM3R, args["locked"], args["mount_rpy"]), rng)
        check_against(mm, from_text(mm), rng)  # the viewers' URDF text is the same system


def test_the_chain_is_the_forward_kinematics(mm3, mm2, rng):
    for mm in (mm3, mm2):
        ch, p, ch_arm = mm.chain, mm.params, mm.arm.chain
        # read again from the mounted model: the arm's own chain
        assert (ch.joints, ch.signs) == (ch_arm.joints, ch_arm.signs)
        assert rel(np.array([ch.base, *ch.links]), np.array([ch_arm.base, *ch_arm.links])) < 1e-15
        assert abs(ch.tool_angle0 - ch_arm.tool_angle0) < 1e-15
        for q, _, _ in states(rng, mm.nv):
            c, s = math.cos(q[2]), math.sin(q[2])
            R = np.array([[c, -s], [s, c]])
            base = q[:2] + R @ (p.c, p.e)
            pts = base + ch.points(q[3:]) @ R.T
            fp = mm.frame_positions(q)
            for i in range(1, ch.n + 1):
                assert rel(pts[i - 1], fp[f"joint{i}"]) < 1e-14
            assert rel(pts[-1], mm.end_effector(q)) < 1e-14
            assert rel(fp["arm_base"], base) < 1e-15
            assert abs(wrap(q[2] + ch.tool_angle(q[3:]) - mm.tool_angle(q))) < 1e-14


def test_model_level_identities_of_an_arm_model(mm3, mm2, rng):
    """Finite differences and identities that hold for any rigid-body system."""
    for mm in (mm3, mm2):
        for q, qd, qdd in states(rng, mm.nv, 4):
            tau = mm.inverse_dynamics(q, qd, qdd)
            assert rel(tau, mm.mass_matrix(q) @ qdd + mm.bias_forces(q, qd)) < 1e-12
            assert rel(mm.forward_dynamics(q, qd, tau), qdd) < 1e-10
            h = 1e-6
            E = np.eye(mm.nv) * h
            J = np.column_stack([(mm.end_effector(q + d) - mm.end_effector(q - d)) / (2 * h)
                                 for d in E])
            assert rel(mm.end_effector_jacobian(q), J) < 1e-8
            dphi = [wrap(mm.tool_angle(q + d) - mm.tool_angle(q - d)) / (2 * h) for d in E]
            assert np.allclose(dphi, [0, 0, 1, *mm.chain.signs], atol=1e-8)
            dV = [(mm.gravity_potential_energy(q + d) - mm.gravity_potential_energy(q - d))
                  / (2 * h) for d in E]
            assert rel(mm.bias_forces(q, np.zeros(mm.nv)), dV) < 1e-7  # g(q) = dV/dq
            # Coriolis from M alone: qd' (h(q, qd) - g(q)) = 1/2 qd' dM/dt qd
            dM = (mm.mass_matrix(q + h * qd) - mm.mass_matrix(q - h * qd)) / (2 * h)
            c_power = qd @ (mm.bias_forces(q, qd) - mm.bias_forces(q, np.zeros(mm.nv)))
            assert abs(c_power - 0.5 * qd @ dM @ qd) < 1e-6 * max(1.0, abs(c_power))
            assert math.isclose(mm.kinetic_energy(q, qd), 0.5 * qd @ mm.mass_matrix(q) @ qd,
                                rel_tol=1e-12)
            w = mm.interaction_wrench(q, qd, qdd)
            assert math.isclose(w[2], mm.chain.signs[0] * tau[3], rel_tol=1e-12, abs_tol=1e-12)
            assert rel(mm.actuation(q, qd, qdd), [*tau[3:], tau[0]]) == 0.0


def test_the_vehicle_part_is_unchanged(mm3, rng):
    p = mm3.params
    road = mm3.road
    assert mm3.total_mass == p.m_B + mm3.arm.mass
    for q, qd, _ in states(rng, mm3.nv, 4):
        x, y, psi = q[:3]
        X = np.array([x - p.b, x + p.a - p.b])
        U, dU = road.height(X), road.slope(X) * qd[0]
        F1 = p.k1 * (U[0] - y + p.b * psi) + p.c1 * (dU[0] - qd[1] + p.b * qd[2])
        F2 = p.k2 * (U[1] - y - (p.a - p.b) * psi) + p.c2 * (dU[1] - qd[1] - (p.a - p.b) * qd[2])
        assert rel(mm3.suspension_forces(q, qd), (F1, F2)) < 1e-12
        assert rel(mm3.wheel_loads(q, qd), np.array(p.static_preload) + (F1, F2)) < 1e-12
        # J^T F by Pinocchio (external wrenches at the axles) = the force elements' sum
        assert rel(mm3.suspension_generalized_forces(q, qd),
                   mm3.external_generalized_forces(q, qd)) < 1e-12
        assert mm3.traction_generalized_force(q, 2.0).shape == (6,)


def test_an_arm_model_keeps_its_arm_on_another_road(mm3):
    other = mm3.with_road(pinmm.FlatRoad())
    assert other.arm is mm3.arm and other.nv == 6
    assert "arm=Arm('arm3r.urdf'" in repr(other)


def test_an_arm_model_with_other_params_is_that_arm_built_with_them(mm3):
    """with_road(road, params) (what pinmm.linear.model_with_params uses) keeps the arm, the
    deflection and the user's forces and takes the new parameters: its mass matrix and road
    are those of the model built from scratch with them."""
    from pinmm.linear.model import model_with_params
    p2 = mm3.params.replace(m_B=mm3.params.m_B + 7.0, k1=mm3.params.k1 * 1.3)
    other = model_with_params(mm3, p2)
    fresh = MobileManipulator(p2, arm=mm3.arm, road=pinmm.FlatRoad())
    assert other.params == p2 and other.arm is mm3.arm and other.deflection == mm3.deflection
    assert isinstance(other.road, pinmm.FlatRoad) and model_with_params(mm3, mm3.params) is mm3
    q = np.array([0.3, 0.01, 0.05, 0.4, 0.6, -0.2])
    np.testing.assert_array_equal(other.mass_matrix(q), fresh.mass_matrix(q))
    assert not np.array_equal(other.mass_matrix(q), mm3.mass_matrix(q))


def test_the_viewers_urdf_text_builds_the_geometry(mm3):
    geom = pin.buildGeomFromUrdfString(mm3.model, mm3.urdf_text, pin.VISUAL)
    parents = {mm3.model.frames[g.parentFrame].name for g in geom.geometryObjects}
    assert {"vehicle", "upper_arm", "forearm", "wrist_link", "hand"} <= parents
    assert "<joint name=\"arm_mount\" type=\"fixed\">" in mm3.urdf_text


# ------------------------------------------------------------------ (3) inverse kinematics
def _reachable_samples(mm, rng, count=40):
    """(q, elbow) with the arm away from its stretch and fold (|sin beta| > 0.2)."""
    ch = mm.chain
    d1, d2 = ch.offsets[:2]
    out = []
    while len(out) < count:
        q = next(states(rng, mm.nv, 1))[0]
        beta = wrap(ch.signs[1] * q[4] + d2 - d1)  # the angle from r_1 to r_2
        if abs(math.sin(beta)) > 0.2:
            out.append((q, 1 if beta > 0 else -1))
    return out


@pytest.mark.parametrize("which", ["mm3", "mm2"])
def test_inverse_kinematics_round_trip(which, request, rng):
    mm = request.getfixturevalue(which)
    for q, elbow in _reachable_samples(mm, rng):
        X, Y = mm.end_effector(q)
        phi = mm.tool_angle(q) if mm.chain.n == 3 else None
        theta = planar_inverse_kinematics(mm, q[0], q[1], q[2], (X, Y), elbow, phi,
                                          near=q[3:])
        assert np.allclose(theta, q[3:], rtol=0, atol=1e-10)
        q_ik = np.concatenate([q[:3], theta])
        assert rel(mm.end_effector(q_ik), (X, Y)) < 1e-12
        if phi is not None:
            assert abs(wrap(mm.tool_angle(q_ik) - phi)) < 1e-12
        other = planar_inverse_kinematics(mm, q[0], q[1], q[2], (X, Y), -elbow, phi)
        q_other = np.concatenate([q[:3], other])
        assert rel(mm.end_effector(q_other), (X, Y)) < 1e-12  # the other elbow branch
        assert not np.allclose(wrap(np.array(other) - q[3:]), 0.0, atol=1e-6)


def test_the_chain_inverse_kinematics_is_the_papers_for_the_papers_arm(rng):
    for params in (Params(), random_params(rng)):
        mm = MobileManipulator(params)
        for _ in range(20):
            x, y, psi = rng.uniform(-1, 1), rng.uniform(-0.1, 0.1), rng.uniform(-0.3, 0.3)
            r = rng.uniform(abs(params.l1 - params.l2) + 0.05, params.l1 + params.l2 - 0.05)
            a = rng.uniform(-math.pi, math.pi)
            base = mm.frame_positions([x, y, psi, 0, 0])["joint1"]
            target = base + r * np.array([math.cos(a), math.sin(a)])
            for elbow in (1, -1):
                assert planar_inverse_kinematics(mm, x, y, psi, target, elbow) == \
                    arm_inverse_kinematics(params, x, y, psi, target, elbow)


def test_unreachable_targets_name_the_distance_and_the_reach(mm3, mm2):
    l1, l2 = mm3.chain.lengths[:2]
    with pytest.raises(ReachError, match=r"wrist point .* distance \d.* from joint 1 'shoulder', "
                       rf"outside the reach \[{abs(l1 - l2):.6g}, {l1 + l2:.6g}\] m"):
        planar_inverse_kinematics(mm3, 0, 0, 0, (5.0, 1.0), 1, 0.0)
    with pytest.raises(ReachError, match=r"end-effector target \(5, 1\) m is at distance"):
        planar_inverse_kinematics(mm2, 0, 0, 0, (5.0, 1.0), 1)
    # 1e-8 m inside the full stretch: singular
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    ch = mm2.chain
    d1, d2 = ch.offsets
    q[4] = ch.signs[1] * (d1 - d2)  # r_2 along r_1
    j1, ee = mm2.frame_positions(q)["joint1"], mm2.end_effector(q)
    target = ee - 1e-8 * (ee - j1) / np.linalg.norm(ee - j1)
    with pytest.raises(SingularityError, match="within 1e-06 m of the full stretch limit"):
        planar_inverse_kinematics(mm2, 0, 0, 0, target, 1)
    with pytest.raises(InputError, match="needs the tool angle"):
        planar_inverse_kinematics(mm3, 0, 0, 0, (0.5, 0.8), 1)
    with pytest.raises(InputError, match="cannot hold a tool angle"):
        planar_inverse_kinematics(mm2, 0, 0, 0, (0.5, 0.8), 1, 0.3)
    with pytest.raises(InputError, match="elbow"):
        planar_inverse_kinematics(mm2, 0, 0, 0, (0.5, 0.8), 0)


# ------------------------------------------------------------------ (e) validation
def _edited(tmp_path, edit, name="edited.urdf") -> Path:
    root = ET.parse(ARM3R).getroot()
    edit(root)
    path = tmp_path / name
    path.write_text(ET.tostring(root, encoding="unicode"))
    return path


def _joint(root, name):
    return next(j for j in root.findall("joint") if j.get("name") == name)


def test_every_movable_joint_is_named(tmp_path):
    args = dict(ARM3R_ARGS, locked={"base_yaw": 0.0})
    with pytest.raises(InputError, match=r"\['wrist_roll'\] are neither active .* nor locked"):
        Arm.from_urdf(ARM3R, **args)
    with pytest.raises(InputError, match=r"locked names \['tool_joint'\], not movable joints"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, locked={**ARM3R_ARGS["locked"],
                                                         "tool_joint": 0.0}))
    with pytest.raises(InputError, match=r"joints names \['knee'\]"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, joints=("shoulder", "knee")))
    with pytest.raises(InputError, match=r"\['wrist'\] are both active"):
        Arm.from_urdf(ARM3R, **dict(ARM2R_ARGS, joints=("shoulder", "elbow", "wrist")))
    with pytest.raises(InputError, match="from the root to the tip: \\('shoulder', 'elbow'"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, joints=("elbow", "shoulder", "wrist")))
    with pytest.raises(InputError, match=r"locked\['wrist_roll'\] = nan"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, locked={"base_yaw": 0, "wrist_roll": math.nan}))


def test_the_number_of_active_joints():
    with pytest.raises(InputError, match=r"5 active joints .* lock joints to reach n <= 3"):
        Arm.from_urdf(ARM3R, joints=("base_yaw", "shoulder", "elbow", "wrist", "wrist_roll"),
                      end_effector="tool")
    with pytest.raises(InputError, match="1 active joints .* needs n = 2 or 3"):
        Arm.from_urdf(ARM3R, joints=("shoulder",), end_effector="tool")


def test_axes_must_be_parallel_to_z_after_mounting(tmp_path):
    with pytest.raises(ModelError, match=r"axis of active joint 'shoulder' is \(0, 1, 0\) in "
                       r"\{B\} .* parallel to the pitch axis Z \(\|X\|, \|Y\| <= 1e-09\)"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, mount_rpy=(0.0, 0.0, 0.0)))
    # 1e-6 rad off is refused; the rotation the message proposes is accepted
    with pytest.raises(ModelError, match="'shoulder'") as err:
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, mount_rpy=(-math.pi / 2, 1e-6, 0.0)))
    rpy = tuple(float(v) for v in
                re.search(r"mount_rpy = \(([^)]*)\)", str(err.value)).group(1).split(","))
    arm = Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, mount_rpy=rpy))
    assert arm.chain.signs == (-1, -1, -1)
    # a locked joint that turns the plane: the shoulder's axis leaves Z
    with pytest.raises(ModelError, match="axis of active joint 'shoulder'"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, locked={"base_yaw": 0.2, "wrist_roll": 0.0}))
    # the tolerance: 5e-10 rad off Z is accepted, 2e-9 refused
    Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, mount_rpy=(-math.pi / 2 + 5e-10, 0.0, 0.0)))
    with pytest.raises(ModelError, match="'shoulder'"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, mount_rpy=(-math.pi / 2 + 2e-9, 0.0, 0.0)))
    # an axis tilted in the URDF itself: the elbow's
    with pytest.raises(ModelError, match="axis of active joint 'elbow' is"):
        Arm.from_urdf(_edited(tmp_path, lambda r: _joint(r, "elbow").find("axis").set(
            "xyz", "0 1 0.001")), **ARM3R_ARGS)


@pytest.mark.parametrize("kind, why", [("prismatic", "prismatic"),
                                       ("continuous", "continuous.*cos/sin joint")])
def test_active_joints_must_be_revolute(tmp_path, kind, why):
    path = _edited(tmp_path, lambda r: _joint(r, "elbow").set("type", kind))
    with pytest.raises(ModelError, match=f"active joint 'elbow' is {why}"):
        Arm.from_urdf(path, **ARM3R_ARGS)
    # locked, it is fine
    arm = Arm.from_urdf(path, joints=("shoulder", "wrist"), end_effector="tool",
                        locked={"base_yaw": 0.0, "elbow": 0.1, "wrist_roll": 0.0},
                        mount_rpy=(-math.pi / 2, 0.0, 0.0))
    assert arm.joints == ("shoulder", "wrist")
    if kind == "continuous":  # locked through (cos, sin): the revolute joint locked alike
        ref = Arm.from_urdf(ARM3R, joints=("shoulder", "wrist"), end_effector="tool",
                            locked={"base_yaw": 0.0, "elbow": 0.1, "wrist_roll": 0.0},
                            mount_rpy=(-math.pi / 2, 0.0, 0.0))
        assert rel(np.array(arm.chain.links), np.array(ref.chain.links)) < 1e-15


def test_the_end_effector_frame(tmp_path):
    with pytest.raises(ModelError, match=r"end-effector frame 'tool0' not found; the URDF's "
                       r"links: \[.*'tool'"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, end_effector="tool0"))
    with pytest.raises(ModelError, match="'forearm' moves with joint 'elbow', not with the last"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, end_effector="forearm"))
    with pytest.raises(ModelError, match="'base_link' is fixed to the arm's base"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, end_effector="base_link"))
    # a tool offset adds a frame
    arm = Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, end_effector="hand",
                                      tool_offset=(0.02, 0.0, 0.1)))
    assert arm.end_effector == "hand_tool"
    ref = Arm.from_urdf(ARM3R, **ARM3R_ARGS)  # 'tool' is that point
    assert rel(np.array(arm.chain.links), np.array(ref.chain.links)) < 1e-15


def test_the_arm_must_have_mass(tmp_path):
    def massless(root, keep=()):
        for link in root.findall("link"):
            if link.get("name") not in keep and link.find("inertial") is not None:
                link.find("inertial").find("mass").set("value", "0")
    with pytest.raises(ModelError, match="the arm's total mass is 0 kg"):
        Arm.from_urdf(_edited(tmp_path, massless), **ARM3R_ARGS)
    with pytest.raises(ModelError, match="links moved by the active joints .* carry no mass "
                       r"\(0 kg of the arm's 2.6 kg\)"):
        Arm.from_urdf(_edited(tmp_path, lambda r: massless(r, ("base_link", "turret"))),
                      **ARM3R_ARGS)


def test_bad_files(tmp_path):
    with pytest.raises(ModelFileNotFoundError, match="URDF file not found"):
        Arm.from_urdf(tmp_path / "none.urdf", **ARM3R_ARGS)
    with pytest.raises(ModelError, match="is a folder"):
        Arm.from_urdf(tmp_path, **ARM3R_ARGS)
    bad = tmp_path / "bad.urdf"
    bad.write_text(ARM3R.read_text()[:-30])
    with pytest.raises(ModelError, match="malformed URDF XML"):
        Arm.from_urdf(bad, **ARM3R_ARGS)
    bad.write_text(ARM3R.read_text().replace('<mass value="3.0"/>', '<mass value="-3.0"/>'))
    with pytest.raises(ModelError, match="mass of link 'upper_arm'.*>= 0"):
        Arm.from_urdf(bad, **ARM3R_ARGS)


def test_branches_are_not_a_chain(tmp_path):
    path = tmp_path / "fork.urdf"
    link = '<link name="{0}"><inertial><mass value="1"/><origin xyz="0 0 0.1"/><inertia ' \
           'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
    joint = '<joint name="{0}" type="revolute"><parent link="{1}"/><child link="{2}"/>' \
            '<origin xyz="{3}"/><axis xyz="0 0 1"/><limit effort="5" lower="-3" upper="3" ' \
            'velocity="1"/></joint>'
    path.write_text('<robot name="fork">' + "".join(link.format(n) for n in ("b", "l1", "l2", "l3"))
                    + joint.format("j1", "b", "l1", "0 0 0") + joint.format("j2", "l1", "l2",
                                                                             "0.3 0 0")
                    + joint.format("j3", "l1", "l3", "0 0.3 0") + "</robot>")
    arm = Arm.from_urdf(path, joints=("j1", "j2"), end_effector="l2", locked={"j3": 0.0})
    assert arm.chain.links[0] == (0.3, 0.0)
    with pytest.raises(ModelError, match="not in series: 'j3' does not move with the joint"):
        Arm.from_urdf(path, joints=("j2", "j3"), end_effector="l3", locked={"j1": 0.0})


def test_argument_errors(arm3r):
    with pytest.raises(InputError, match="joints must be a tuple of joint names"):
        Arm.from_urdf(ARM3R, joints="shoulder")
    with pytest.raises(InputError, match="mount_rpy .* 3 finite numbers"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, mount_rpy=(0.0, math.inf, 0.0)))
    with pytest.raises(InputError, match="locked must be a dict"):
        Arm.from_urdf(ARM3R, **dict(ARM3R_ARGS, locked=[("base_yaw", 0.0)]))
    with pytest.raises(InputError, match=r"\['urdf'\] describe a whole-robot URDF"):
        MobileManipulator(FIELD, urdf=ARM3R, arm=arm3r)
    with pytest.raises(InputError, match="arm must be a pinmm.Arm"):
        MobileManipulator(FIELD, arm=str(ARM3R))
    with pytest.raises(InputError, match=r"q must have shape \(6,\).* \(expected an array of 6 "
                       r"numbers \[m, m, rad, rad, rad, rad\]\)"):
        MobileManipulator(FIELD, arm=arm3r).mass_matrix(np.zeros(5))


def test_an_arm_may_not_reuse_the_vehicles_names(tmp_path):
    def hand_named_vehicle(root):
        next(el for el in root.findall("link") if el.get("name") == "hand").set("name", "vehicle")
        _joint(root, "wrist_roll").find("child").set("link", "vehicle")
        _joint(root, "tool_joint").find("parent").set("link", "vehicle")
    arm = Arm.from_urdf(_edited(tmp_path, hand_named_vehicle), **ARM3R_ARGS)
    with pytest.raises(ModelError, match=r"name\(s\) \['vehicle'\] are the vehicle's"):
        MobileManipulator(FIELD, arm=arm)


def test_a_tool_frame_along_z_has_no_tool_angle(tmp_path):
    path = _edited(tmp_path, lambda r: _joint(r, "tool_joint").find("origin").set(
        "rpy", "1.5707963267948966 0 0"))  # the tool's x-axis: the hand's x, turned by the roll
    arm = Arm.from_urdf(path, **dict(ARM3R_ARGS, locked={"base_yaw": 0.0, "wrist_roll": 0.0}))
    assert arm.chain.tool_angle0 is not None
    path = _edited(tmp_path, lambda r: _joint(r, "tool_joint").find("origin").set(
        "rpy", "0 0 1.5707963267948966"))  # x-axis along the arm's Y: Z of {B}
    mm = MobileManipulator(FIELD, arm=Arm.from_urdf(
        path, **dict(ARM3R_ARGS, locked={"base_yaw": 0.0, "wrist_roll": 0.0})))
    assert mm.chain.tool_angle0 is None
    with pytest.raises(ModelError, match="no tool angle"):
        mm.tool_angle(np.zeros(6))
    with pytest.raises(ModelError, match="no tool angle"):
        planar_inverse_kinematics(mm, 0, 0, 0, (0.5, 0.8), 1, 0.0)


def test_the_papers_method_does_not_support_an_arm(mm3):
    """simulate runs a URDF arm (tests/test_arm_simulate.py); the paper's Section V scheme,
    written for its two-link arm, refuses one."""
    with pytest.raises(NotSupportedError, match="method = 'paper' does not support a URDF "
                       "arm.*issue 19"):
        pinmm.simulate(pinmm.example_task(1), params=FIELD, model=mm3, t_end=0.1,
                       method="paper")
    assert issubclass(NotSupportedError, NotImplementedError)


def test_arm_is_public():
    assert "Arm" in pinmm.__all__ and pinmm.Arm is Arm


def test_example_robot_data_missing(monkeypatch):
    from importlib import metadata

    def missing(name):
        raise metadata.PackageNotFoundError(name)
    monkeypatch.setattr(metadata, "distribution", missing)
    with pytest.raises(ModelFileNotFoundError, match=r"pip install 'pinmm\[robots\]'"):
        example_robot_urdf("ur_description/urdf/ur5_robot.urdf")


# ------------------------------------------------------------------ the robot collection
def _robot(name: str) -> Path:
    try:
        return example_robot_urdf(name)
    except ModelFileNotFoundError as exc:
        pytest.skip(f"example-robot-data is not installed (pip install 'pinmm[robots]'): {exc}")


UR5 = dict(joints=("shoulder_lift_joint", "elbow_joint", "wrist_1_joint"), end_effector="tool0",
           locked={"shoulder_pan_joint": 0.0, "wrist_2_joint": 0.0, "wrist_3_joint": 0.0},
           mount_rpy=(-math.pi / 2, 0.0, 0.0))


@pytest.mark.slow
def test_ur5_equals_an_independent_assembly():
    path = _robot("ur_description/urdf/ur5_robot.urdf")
    arm = Arm.from_urdf(path, **UR5)
    assert arm.effort_limits == (150.0, 150.0, 28.0)
    assert math.isclose(arm.mass, 4.0 + 3.7 + 8.393 + 2.275 + 1.219 + 1.219 + 0.1879,
                        rel_tol=1e-14)
    assert np.allclose(arm.chain.lengths, (0.425, 0.39225, 0.09465), rtol=0, atol=1e-11)
    rng = np.random.default_rng(5)
    for params in (FIELD, random_params(rng)):
        mm = MobileManipulator(params, arm=arm)
        check_against(mm, assembled(params, path, UR5["locked"], UR5["mount_rpy"]), rng)
        check_against(mm, from_text(mm), rng)
    _round_trip(MobileManipulator(FIELD, arm=arm), rng)


def _round_trip(mm, rng):
    for q, elbow in _reachable_samples(mm, rng, 20):
        X, Y = mm.end_effector(q)
        phi = mm.tool_angle(q) if mm.chain.n == 3 else None
        theta = planar_inverse_kinematics(mm, q[0], q[1], q[2], (X, Y), elbow, phi, near=q[3:])
        q_ik = np.concatenate([q[:3], theta])
        assert rel(mm.end_effector(q_ik), (X, Y)) < 1e-12
        assert np.allclose(theta, q[3:], rtol=0, atol=1e-9)


@pytest.mark.slow
def test_so101_and_the_double_pendulum():
    rng = np.random.default_rng(11)
    so = _robot("so_arm_description/urdf/so101.urdf")
    locked = {"shoulder_pan": 0.0, "wrist_roll": 0.0, "gripper": 0.0}
    args = dict(joints=("shoulder_lift", "elbow_flex", "wrist_flex"),
                end_effector="gripper_frame_link", locked=locked,
                mount_rpy=aligning_rpy(so, "shoulder_lift", locked))
    pend = _robot("double_pendulum_description/urdf/double_pendulum.urdf")
    pend_args = dict(joints=("joint1", "joint2"), end_effector="link2", locked={},
                     mount_rpy=aligning_rpy(pend, "joint1", {}), tool_offset=(0.0, 0.0, 0.2))
    for path, kw in ((so, args), (pend, pend_args)):
        arm = Arm.from_urdf(path, **kw)
        for params in (FIELD, random_params(rng)):
            mm = MobileManipulator(params, arm=arm)
            check_against(mm, assembled(params, path, kw["locked"], kw["mount_rpy"]), rng)
        _round_trip(MobileManipulator(FIELD, arm=arm), rng)
    assert Arm.from_urdf(pend, **pend_args).chain.links[0] == pytest.approx((0.0, 0.1), abs=1e-15)


def _design_server(arm):
    from pinmm.apps.design.server import DesignServer
    return DesignServer(port=0, arm=arm)


@pytest.mark.parametrize("build", [
    lambda arm: pinmm.MobileManipulator(pinmm.Params(), arm=arm),
    lambda arm: pinmm.studies.sweep([0.3], pinmm.example_task(1), arm=arm),
    lambda arm: pinmm.Study(pinmm.example_task(1), {"v": [0.3]}, arm=arm),
    lambda arm: _design_server(arm),
])
def test_every_entry_point_refuses_a_non_arm_by_name(build):
    """What is not a pinmm.Arm is refused with its value named, wherever it is given."""
    with pytest.raises(InputError, match=r"arm must be a pinmm.Arm .*, got 'ur5'"):
        build("ur5")
