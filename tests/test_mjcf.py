"""The MJCF export (pinmm.system.mjcf) against MuJoCo itself: MuJoCo loads the file, and its
mass matrix (mj_fullM), bias forces (qfrc_bias), suspension forces (the site actuators) and
forward dynamics (qacc) equal Pinocchio's / pinmm's at random states. MuJoCo is an independent
rigid-body code (its own composite-rigid-body and recursive Newton-Euler algorithms, its own
transmissions), so these are comparisons with another library."""

from __future__ import annotations

import math
import sys
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm.cli import main
from pinmm.system import mjcf
from pinmm.system.build import root_joint
from pinmm.system.forces import ForceSet, SpringDamper

mujoco = pytest.importorskip("mujoco", reason="the mujoco package (pinmm[mujoco], part of the "
                                              "test extra) is not installed")

N_STATES = 20
TOL = 1e-9


def _full_m(model, data) -> np.ndarray:
    """mj_fullM in either signature (MuJoCo 3.2: (m, dst, qM); later 3.x: (m, d, dst))."""
    M = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, M)
    except TypeError:
        mujoco.mj_fullM(model, M, data.qM)
    return M


def _states(n: int, rng, count: int = N_STATES):
    """Random (q, qd): x in [-2, 2] m, y in [-0.1, 0.1] m, psi in [-0.3, 0.3] rad, the arm's
    angles anywhere, rates up to 2 m/s or 3 rad/s."""
    for _ in range(count):
        q = np.concatenate([[rng.uniform(-2, 2), rng.uniform(-0.1, 0.1), rng.uniform(-0.3, 0.3)],
                            rng.uniform(-math.pi, math.pi, n - 3)])
        qd = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-3, 3, n - 2)])
        yield q, qd


def _forward(model, data, q, qd, ctrl=None):
    data.qpos[:], data.qvel[:] = q, qd
    data.ctrl[:] = 0.0 if ctrl is None else ctrl
    mujoco.mj_forward(model, data)
    return data


@pytest.fixture(scope="module")
def exact():
    """pinmm's model with the exact-geometry deflection on a flat road, and its MuJoCo twin."""
    mm = pinmm.MobileManipulator(deflection="exact", road=pinmm.FlatRoad())
    m = mujoco.MjModel.from_xml_string(mm.to_mjcf())
    return mm, m, mujoco.MjData(m)


# ------------------------------------------------------------------ the file
def test_mujoco_loads_it_with_pinmms_coordinates_actuators_and_gravity(exact):
    mm, m, _ = exact
    assert (m.nq, m.nv, m.nu) == (5, 5, 5)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    assert names == list(pinmm.system.model.COORDINATES)
    assert [int(a) for a in m.jnt_qposadr] == list(range(5))
    acts = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(m.nu)]
    assert acts == list(mjcf.actuator_names(mm)) == ["x_velocity", "suspension_rear",
                                                      "suspension_front", "tau1", "tau2"]
    assert m.opt.gravity.tolist() == [0.0, -mm.params.g, 0.0]
    assert float(np.sum(m.body_mass)) == pytest.approx(mm.params.total_mass, abs=1e-11)
    for name in ("end_effector", "rear_axle", "front_axle", "road_datum"):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name) >= 0


def test_the_sites_are_pinmms_points(exact):
    """MuJoCo's forward kinematics puts the end effector, the joints and the axles where
    Pinocchio does (1e-12 m)."""
    mm, m, d = exact
    for q, qd in _states(5, np.random.default_rng(1), 5):
        _forward(m, d, q, qd)
        pts = mm.frame_positions(q)
        for site in ("end_effector", "rear_axle", "front_axle"):
            xyz = d.site(site).xpos
            assert np.max(np.abs(xyz[:2] - pts[site])) < 1e-12 and abs(xyz[2]) < 1e-12


# ------------------------------------------------------------------ M and h
def test_mass_matrix_and_bias_forces_equal_pinocchios(exact):
    """At 20 random states: mj_fullM = M(q) and qfrc_bias - m_B g e_y = h(q, qd) (pinmm's bias
    forces exclude the vehicle's weight, carried by the preload), to 1e-9."""
    mm, m, d = exact
    w = mm.params.m_B * mm.params.g
    for q, qd in _states(5, np.random.default_rng(0)):
        _forward(m, d, q, qd)
        assert np.max(np.abs(_full_m(m, d) - mm.mass_matrix(q))) < TOL
        h = d.qfrc_bias.copy()
        h[1] -= w
        assert np.max(np.abs(h - mm.bias_forces(q, qd))) < TOL


def test_the_tiny_inertia_is_the_only_difference_in_m(exact):
    """With the point-mass links given MIN_INERTIA about each axis in Pinocchio too, the two
    mass matrices agree to rounding (1e-13): the raised inertia is the whole difference, and
    it is below 1e-11."""
    mm, m, d = exact
    ref = mm.model.copy()
    for j in (mm.joint_id("theta1"), mm.joint_id("theta2")):
        I = ref.inertias[j]
        ref.inertias[j] = pin.Inertia(I.mass, I.lever, I.inertia + mjcf.MIN_INERTIA * np.eye(3))
    rd = ref.createData()
    for q, qd in _states(5, np.random.default_rng(2), 5):
        _forward(m, d, q, qd)
        M_ref = pin.crba(ref, rd, q)
        M_ref = np.triu(M_ref) + np.triu(M_ref, 1).T
        assert np.max(np.abs(_full_m(m, d) - M_ref)) < 1e-13
        assert 0 < np.max(np.abs(_full_m(m, d) - mm.mass_matrix(q))) < 1e-11


# ------------------------------------------------------------------ the suspension
def test_suspension_is_exact_for_the_exact_deflection(exact):
    """On the flat road with ctrl = 0: each site actuator's length is its axle point's height
    (Pinocchio's frame placement), its force the wheel load N_i, and the actuators' generalized
    force pinmm's suspension plus the weight compensation, to 1e-9."""
    mm, m, d = exact
    for q, qd in _states(5, np.random.default_rng(3)):
        ctrl = np.zeros(m.nu)
        ctrl[0] = qd[0]                     # the x servo at its set speed: no force
        _forward(m, d, q, qd, ctrl)
        pts = mm.frame_positions(q)
        assert np.max(np.abs(d.actuator_length[1:3] - [pts["rear_axle"][1],
                                                       pts["front_axle"][1]])) < 1e-12
        assert np.max(np.abs(d.actuator_force[1:3] - mm.wheel_loads(q, qd))) < TOL
        Q = mm.suspension_generalized_forces(q, qd)   # Pinocchio's J^T F at the axles
        Q[1] += mm.params.m_B * mm.params.g
        assert np.max(np.abs(d.qfrc_actuator - Q)) < TOL


def test_small_angle_deflection_differs_as_documented():
    """pinmm's default deflection is not a potential force; with ctrl = 0 MuJoCo's spring force
    minus pinmm's is k x_b (psi - sin psi) + c x_b (1 - cos psi) dpsi (the module docstring),
    to 1e-9."""
    mm = pinmm.MobileManipulator(road=pinmm.FlatRoad())
    m = mujoco.MjModel.from_xml_string(mm.to_mjcf())
    d = mujoco.MjData(m)
    p = mm.params
    for q, qd in _states(5, np.random.default_rng(4)):
        _forward(m, d, q, qd)
        psi, dpsi = q[2], qd[2]
        for i, (k, c, xb) in enumerate(((p.k1, p.c1, -p.b), (p.k2, p.c2, p.a - p.b))):
            want = k * xb * (psi - math.sin(psi)) + c * xb * (1 - math.cos(psi)) * dpsi
            assert abs(d.actuator_force[1 + i] - mm.wheel_loads(q, qd)[i] - want) < TOL


@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
def test_controls_reproduce_pinmms_forces_on_a_road(deflection):
    """With ctrl = mjcf.controls(...) on the harmonic road at time t, MuJoCo's actuator forces
    are pinmm's suspension and weight compensation, the x servo kv (v - dx) on the slide and
    the joint torques; and MuJoCo's qacc is pinmm's forward dynamics (ABA) under the same
    forces, to 1e-9 (relative to the largest term)."""
    road = pinmm.HarmonicRoad(0.03, 0.3)
    mm = pinmm.MobileManipulator(deflection=deflection, road=road)
    kv = 1234.5
    m = mujoco.MjModel.from_xml_string(mm.to_mjcf(kv=kv))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(5)
    for q, qd in _states(5, rng):
        t = rng.uniform(0, 10)
        tau = rng.uniform(-20, 20, 2)
        _forward(m, d, q, qd, mjcf.controls(mm, q, qd, t, tau))
        Q = mm.external_generalized_forces(q, qd, t)          # pinmm's suspension on the road
        Q[1] += mm.params.m_B * mm.params.g                   # the weight compensation
        Q[0] += kv * (mm.params.v - qd[0])                    # the x velocity servo
        Q[3:] += tau
        scale = max(1.0, np.max(np.abs(Q)))
        assert np.max(np.abs(d.qfrc_actuator - Q)) < TOL * scale
        Q[1] -= mm.params.m_B * mm.params.g                   # pinmm's dynamics exclude it
        qdd = mm.forward_dynamics(q, qd, Q)
        assert np.max(np.abs(d.qacc - qdd)) < TOL * max(1.0, np.max(np.abs(qdd)))


def test_a_users_spring_damper_is_exported_and_other_elements_are_refused():
    extra = SpringDamper(300.0, 40.0, 0.1, pinmm.FlatRoad(), "exact")
    mm = pinmm.MobileManipulator(deflection="exact", road=pinmm.FlatRoad(), forces=[extra])
    assert mjcf.actuator_names(mm)[3] == "spring_1"
    m = mujoco.MjModel.from_xml_string(mm.to_mjcf())
    d = mujoco.MjData(m)
    for q, qd in _states(5, np.random.default_rng(6), 5):
        ctrl = np.zeros(m.nu)
        ctrl[0] = qd[0]
        _forward(m, d, q, qd, ctrl)
        Q = mm.external_generalized_forces(q, qd)
        Q[1] += mm.params.m_B * mm.params.g
        assert np.max(np.abs(d.qfrc_actuator - Q)) < TOL
        assert abs(d.actuator_force[3] - extra.vertical_force(0.0, *q[:3], *qd[:3])) < TOL

    class Push(pinmm.system.forces.ForceElement):
        def generalized_force(self, t, q, qd):
            return np.zeros(5)

    with pytest.raises(pinmm.InputError, match="no MJCF counterpart"):
        pinmm.MobileManipulator(forces=[Push()]).to_mjcf()


# ------------------------------------------------------------------ any arm: the generic walk
_LINK = """  <link name="{name}"><inertial><origin xyz="{com}" rpy="0 0 0"/><mass value="{mass}"/>
    <inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>
  </inertial></link>
"""
_JOINT = """  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>
    <limit effort="100" velocity="10" lower="-6" upper="6"/></joint>
"""


def _three_r_arm_urdf() -> str:
    """A vehicle carrying a 3R arm (with realistic, full 3D inertias and CoM offsets out of the
    plane) on a column, mounted with roll = -pi/2 (the joints turn about their own Y, as a
    UR5's), a pan joint and a wrist roll to be locked, and a tool frame."""
    links = [("vehicle", "0 0 0", 20.0, (2.0, 0, 0, 2.0, 0, 2.0)),
             ("column", "0 0 0.05", 1.5, (0.004, 0, 0, 0.004, 0, 0.002)),
             ("turret", "0 0.01 0.02", 1.2, (0.003, 0.0002, 0, 0.0025, 0, 0.002)),
             ("upper_arm", "0.2 0.01 -0.03", 3.4, (0.004, 0.0003, -0.0004, 0.05, 0.0001, 0.05)),
             ("forearm", "0.18 -0.005 0.02", 2.1, (0.002, 0.0001, 0.0002, 0.03, -0.0001, 0.03)),
             ("wrist", "0.02 0 0.01", 0.8, (0.0009, 0, 0.00005, 0.0008, 0, 0.0007)),
             ("hand", "0.03 0.002 0", 0.6, (0.0005, 0, 0, 0.0006, 0.00002, 0.0005))]
    joints = [("mount", "fixed", "vehicle", "column", "0.2 0.2 0", "-1.5707963267948966 0 0",
               "0 0 1"),
              ("pan", "revolute", "column", "turret", "0 0 0.1", "0 0 0", "0 0 1"),
              ("shoulder", "revolute", "turret", "upper_arm", "0 0 0.05", "0 0 0", "0 1 0"),
              ("elbow", "revolute", "upper_arm", "forearm", "0.4 0 0", "0 0 0", "0 -1 0"),
              ("wrist_flex", "revolute", "forearm", "wrist", "0.35 0 0", "0 0 0.3", "0 1 0"),
              ("wrist_roll", "revolute", "wrist", "hand", "0.05 0 0", "0 0 0", "1 0 0")]
    text = '<robot name="arm3">\n'
    for name, com, mass, (ixx, ixy, ixz, iyy, iyz, izz) in links:
        text += _LINK.format(name=name, com=com, mass=mass, ixx=ixx, ixy=ixy, ixz=ixz, iyy=iyy,
                             iyz=iyz, izz=izz)
    text += '  <link name="tool0"/>\n'
    for name, kind, parent, child, xyz, rpy, axis in joints:
        text += _JOINT.format(name=name, kind=kind, parent=parent, child=child, xyz=xyz,
                              rpy=rpy, axis=axis)
    text += ('  <joint name="tool_joint" type="fixed"><parent link="hand"/><child link="tool0"/>'
             '<origin xyz="0.08 0 0" rpy="0 0 0"/></joint>\n</robot>\n')
    return text


def _stand_in(model: pin.Model, params: pinmm.Params):
    """What to_mjcf reads of a MobileManipulator: the Pinocchio model, the force elements, the
    root's joint id (the model layer's URDF arms provide the same)."""
    return SimpleNamespace(model=model, params=params, deflection="exact",
                           forces=ForceSet(params, pinmm.FlatRoad(), "exact"),
                           joint_id={"root": 1}.__getitem__, urdf_source="the 3R test arm")


def test_any_arm_model_a_reduced_3r_arm_with_3d_inertias():
    """The walk is generic: a 3R arm read by Pinocchio from a URDF, mounted with a rotation,
    two of its joints locked by Pinocchio's reduced model (their bodies merged), gives an MJCF
    whose M and bias forces equal Pinocchio's CRBA and RNEA (gravity -Y) at 20 random states
    to 1e-9, its tool site Pinocchio's tool frame to 1e-12 m."""
    params = pinmm.Params()
    full = pin.buildModelFromXML(_three_r_arm_urdf(), root_joint(), "root")
    lock = [full.getJointId(n) for n in ("pan", "wrist_roll")]
    q_ref = pin.neutral(full)
    q_ref[full.idx_qs[lock[1]]] = 0.4
    model = pin.buildReducedModel(full, lock, q_ref)
    model.gravity = pin.Motion(np.array([0.0, -params.g, 0, 0, 0, 0]))
    assert [model.joints[j].shortname() for j in range(1, 5)] == [
        "JointModelComposite", "JointModelRY", "JointModelRevoluteUnaligned", "JointModelRY"]
    m = mujoco.MjModel.from_xml_string(mjcf.to_mjcf(_stand_in(model, params)))
    d = mujoco.MjData(m)
    assert (m.nq, m.nu) == (6, 6)
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(3, 6)] == [
        "tau1", "tau2", "tau3"]
    data = model.createData()
    tool = model.getFrameId("tool0")
    for q, qd in _states(6, np.random.default_rng(7)):
        _forward(m, d, q, qd)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        assert np.max(np.abs(_full_m(m, d) - M)) < TOL
        h = pin.rnea(model, data, q, qd, np.zeros(6))
        assert np.max(np.abs(d.qfrc_bias - h)) < TOL
        pin.framesForwardKinematics(model, data, q)
        assert np.max(np.abs(d.site("tool0").xpos - data.oMf[tool].translation)) < 1e-12


def _published_urdf(tail: str) -> str:
    """The path of a URDF of Pinocchio's robot collection (example-robot-data, pinmm[robots]),
    or a skip naming the extra."""
    import importlib.metadata as md
    try:
        files = md.files("example-robot-data") or []
    except md.PackageNotFoundError:
        pytest.skip("example-robot-data (pinmm[robots]) is not installed")
    found = [f for f in files if str(f).endswith(tail)]
    if not found:
        pytest.skip(f"example-robot-data has no {tail}")
    return str(found[0].locate())


@pytest.mark.slow
def test_the_published_ur5_mounted_on_the_vehicle():
    """The UR5 of example-robot-data as Pinocchio reads it, shoulder_pan, wrist_2 and wrist_3
    locked (reduced model), appended at (c, e) of the vehicle with roll = -pi/2: MuJoCo's M
    and bias forces of the exported MJCF equal Pinocchio's at 20 random states to 1e-9."""
    params = pinmm.Params(m_B=60.0, I_G=8.0, a=1.0, b=0.5, c=0.1, e=0.25)
    ur5 = pin.buildModelFromUrdf(_published_urdf("ur_description/urdf/ur5_robot.urdf"))
    lock = [ur5.getJointId(n) for n in ("shoulder_pan_joint", "wrist_2_joint",
                                        "wrist_3_joint")]
    arm = pin.buildReducedModel(ur5, lock, pin.neutral(ur5))
    vehicle = pin.Model()
    r = vehicle.addJoint(0, root_joint(), pin.SE3.Identity(), "root")
    vehicle.appendBodyToJoint(r, pin.Inertia(params.m_B, np.zeros(3), params.I_G * np.eye(3)),
                              pin.SE3.Identity())
    mount = pin.SE3(pin.rpy.rpyToMatrix(-math.pi / 2, 0.0, 0.0),
                    np.array([params.c, params.e, 0.0]))
    fid = vehicle.addFrame(pin.Frame("mount", r, 0, mount, pin.FrameType.OP_FRAME))
    model = pin.appendModel(vehicle, arm, fid, pin.SE3.Identity())
    model.gravity = pin.Motion(np.array([0.0, -params.g, 0, 0, 0, 0]))
    assert list(model.names)[2:] == ["shoulder_lift_joint", "elbow_joint", "wrist_1_joint"]
    m = mujoco.MjModel.from_xml_string(mjcf.to_mjcf(_stand_in(model, params)))
    d = mujoco.MjData(m)
    data = model.createData()
    for q, qd in _states(6, np.random.default_rng(8)):
        _forward(m, d, q, qd)
        M = pin.crba(model, data, q)
        assert np.max(np.abs(_full_m(m, d) - (np.triu(M) + np.triu(M, 1).T))) < TOL
        assert np.max(np.abs(d.qfrc_bias - pin.rnea(model, data, q, qd, np.zeros(6)))) < TOL


def test_a_joint_without_an_mjcf_counterpart_is_refused():
    params = pinmm.Params()
    model = pinmm.MobileManipulator().model.copy()
    model.addJoint(3, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(pinmm.ModelError, match="'ball' is a JointModelSpherical"):
        mjcf.to_mjcf(_stand_in(model, params))


def test_joints_not_numbered_depth_first_are_refused():
    """MuJoCo numbers its dofs in the document's (depth-first) order: a model whose ids are
    not depth-first would not keep pinmm's coordinates in order."""
    params = pinmm.Params()
    model = pin.Model()
    r = model.addJoint(0, root_joint(), pin.SE3.Identity(), "root")
    one = pin.Inertia(1.0, np.array([0.1, 0, 0]), 0.01 * np.eye(3))
    a = model.addJoint(r, pin.JointModelRZ(), pin.SE3.Identity(), "a")
    model.addJoint(r, pin.JointModelRZ(), pin.SE3.Identity(), "b")
    model.addJoint(a, pin.JointModelRZ(), pin.SE3.Identity(), "c")
    for j in range(1, 5):
        model.appendBodyToJoint(j, one, pin.SE3.Identity())
    with pytest.raises(pinmm.ModelError, match="depth-first"):
        mjcf.to_mjcf(_stand_in(model, params))


# ------------------------------------------------------------------ options, CLI, extra
@pytest.mark.parametrize("options, what", [({"kv": 0.0}, "kv"), ({"kv": math.inf}, "kv"),
                                           ({"timestep": -1e-3}, "timestep"),
                                           ({"kv": "fast"}, "kv"), ({"kv": True}, "kv")])
def test_bad_options_are_input_errors(options, what):
    with pytest.raises(pinmm.InputError, match=f"{what} = .* must be a finite number > 0"):
        pinmm.MobileManipulator().to_mjcf(**options)


def test_the_cli_writes_what_the_method_gives(tmp_path, capsys):
    out = tmp_path / "model.xml"
    assert main(["export", "mujoco", "--out", str(out), "--set", "k1=1500"]) == 0
    assert "x_velocity, suspension_rear" in capsys.readouterr().out
    mm = pinmm.MobileManipulator(pinmm.Params(k1=1500.0))
    assert out.read_text() == mm.to_mjcf()
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.actuator_biasprm[1, 1] == -1500.0          # -k1 of the rear suspension
    assert main(["export", "mujoco", "--timestep", "0.002"]) == 0
    assert mujoco.MjModel.from_xml_string(capsys.readouterr().out).opt.timestep == 0.002
    missing = tmp_path / "missing" / "m.xml"
    assert main(["export", "mujoco", "--out", str(missing)]) == 2
    assert "does not exist" in capsys.readouterr().err and not missing.parent.exists()
    assert main(["export", "gazebo"]) == 2


def test_the_method_writes_a_file(tmp_path):
    mm = pinmm.MobileManipulator()
    text = mm.to_mjcf(tmp_path / "m.xml")
    assert (tmp_path / "m.xml").read_text() == text
    assert mjcf.load_mujoco(mm).nu == 5


def test_without_mujoco_loading_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)   # import mujoco raises ImportError
    with pytest.raises(pinmm.MissingDependencyError, match=r'pip install "pinmm\[mujoco\]"') \
            as err:
        mjcf.load_mujoco(pinmm.MobileManipulator())
    assert isinstance(err.value, ImportError)
    assert "<mujoco" in pinmm.MobileManipulator().to_mjcf()   # writing needs no MuJoCo
