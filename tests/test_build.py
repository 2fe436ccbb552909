"""URDF -> Pinocchio model: the data equals Params bit for bit; user URDFs with other names."""

import re

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm import InputError, ModelError, ModelFileNotFoundError, Params
from pinmm.system.build import FRAME_ROLES, JOINT_ROLES, ROOT_JOINT, BuiltModel, build_model
from pinmm.system.urdf import DEFAULT_NAMES, JOINT_LIMIT, ROLES, generate_urdf

PARAMS = [
    Params(),
    Params(b=0.0),
    Params(m_B=25.3, I_G=3.7, a=1.37, b=0.51, c=-0.123456789, e=0.3333333333333, l1=0.55,
           l2=0.91, m1=2.2, m2=1.3),
    Params(c=0.45, e=-0.4),
]

#: The renaming of the test: every element of the generated URDF gets another name.
RENAME = {"vehicle": "base", "theta1": "shoulder", "theta2": "elbow", "link1": "upper_arm",
          "link2": "forearm", "end_effector": "tool0", "rear_axle": "axle_r",
          "front_axle": "axle_f"}
NEW_NAMES = {"joints": ("shoulder", "elbow"), "end_effector": "tool0",
             "axles": ("axle_r", "axle_f")}


def _bits(a) -> bytes:
    return np.asarray(a, dtype=float).tobytes()


def renamed_urdf(params=None) -> str:
    """The generated URDF with the names of RENAME (every quoted occurrence, so also in the
    names derived from them: 'end_effector_joint' -> 'tool0_joint')."""
    text = generate_urdf(params)
    pattern = re.compile(r'"(' + "|".join(RENAME) + r')(_[a-z]+)?"')
    out = pattern.sub(lambda m: f'"{RENAME[m.group(1)]}{m.group(2) or ""}"', text)
    for old in RENAME:  # nothing left under the old names
        assert f'"{old}"' not in out
    return out


@pytest.mark.parametrize("p", PARAMS)
def test_model_data_equals_params_bit_for_bit(p):
    """Masses, inertias, joint placements and frames from Params, compared bit for bit (the
    simulations must not change by one ulp when the URDF's text changes)."""
    built = build_model(p)
    m = built.model
    assert (m.nq, m.nv, list(m.names)) == (5, 5, ["universe", ROOT_JOINT, "theta1", "theta2"])
    expect = {  # joint id -> (mass, lever, rotational inertia about the CoM, joint placement)
        1: (p.m_B, [0.0, 0.0, 0.0], np.diag([p.I_G] * 3), [0.0, 0.0, 0.0]),
        2: (p.m1, [p.l1 / 2, 0.0, 0.0], np.zeros((3, 3)), [p.c, p.e, 0.0]),
        3: (p.m2, [p.l2 / 2, 0.0, 0.0], np.zeros((3, 3)), [p.l1, 0.0, 0.0]),
    }
    for j, (mass, lever, inertia, origin) in expect.items():
        I = m.inertias[j]
        assert _bits(I.mass) == _bits(mass)
        assert _bits(I.lever) == _bits(lever)
        assert _bits(I.inertia) == _bits(inertia)
        assert _bits(m.jointPlacements[j].rotation) == _bits(np.eye(3))
        assert _bits(m.jointPlacements[j].translation) == _bits(origin)
        assert m.parents[j] == j - 1
    assert _bits(m.inertias[0].mass) == _bits(0.0)
    frames = {  # role -> (parent joint role, translation in the parent joint's frame)
        "vehicle": ("root", [0.0, 0.0, 0.0]), "rear_axle": ("root", [-p.b, 0.0, 0.0]),
        "front_axle": ("root", [p.a - p.b, 0.0, 0.0]), "link1": ("joint1", [0.0, 0.0, 0.0]),
        "link2": ("joint2", [0.0, 0.0, 0.0]), "end_effector": ("joint2", [p.l2, 0.0, 0.0]),
    }
    for role, (parent, xyz) in frames.items():
        f = m.frames[built.frame_ids[role]]
        assert f.name == DEFAULT_NAMES[role] and f.type == pin.FrameType.BODY
        assert f.parentJoint == built.joint_ids[parent]
        # Pinocchio composes the fixed joints onto the parent frame (origin 0.0): 0.0 + x
        assert _bits(f.placement.translation) == _bits(np.add(0.0, xyz))
        assert _bits(f.placement.rotation) == _bits(np.eye(3))
    # the frames (bodies, fixed joints, visual-only links) carry no mass of their own
    assert all(_bits(f.inertia.mass) == _bits(0.0) for f in m.frames)
    assert _bits(m.gravity.linear) == _bits([0.0, -p.g, 0.0])
    assert _bits(m.gravity.angular) == _bits([0.0, 0.0, 0.0])
    assert _bits(m.lowerPositionLimit[3:]) == _bits([-JOINT_LIMIT] * 2)
    assert _bits(m.upperPositionLimit[3:]) == _bits([JOINT_LIMIT] * 2)
    assert _bits(m.armature) == _bits(np.zeros(5)) and _bits(m.damping) == _bits(np.zeros(5))


def test_built_model_names_and_ids():
    built = build_model(Params())
    assert isinstance(built, BuiltModel)
    assert built.names == DEFAULT_NAMES and tuple(built.names) == ROLES
    assert tuple(built.frame_ids) == FRAME_ROLES and tuple(built.joint_ids) == JOINT_ROLES
    m = built.model
    for role, jid in built.joint_ids.items():
        assert m.names[jid] == (ROOT_JOINT if role == "root" else built.names[role])
    for role, fid in built.frame_ids.items():
        assert m.frames[fid].name == built.names[role]
    assert built.source == "<generated from Params>" and built.text == generate_urdf()


def test_renamed_urdf_gives_the_same_dynamics(tmp_path):
    p = Params()
    path = tmp_path / "renamed.urdf"
    path.write_text(renamed_urdf(p))
    ref = build_model(p)
    new = build_model(p, urdf=path, **NEW_NAMES)
    assert new.names == {role: RENAME[name] for role, name in DEFAULT_NAMES.items()}
    assert list(new.model.names) == ["universe", ROOT_JOINT, "shoulder", "elbow"]
    assert new.joint_ids == ref.joint_ids and new.frame_ids.keys() == ref.frame_ids.keys()
    for role, fid in new.frame_ids.items():
        assert new.model.frames[fid].name == new.names[role]
    m0, d0, m1, d1 = ref.model, ref.model.createData(), new.model, new.model.createData()
    rng = np.random.default_rng(7)
    for _ in range(50):
        q, v, a = rng.uniform(-3, 3, size=(3, 5))
        M0, M1 = pin.crba(m0, d0, q), pin.crba(m1, d1, q)
        np.testing.assert_allclose(M1, M0, rtol=0, atol=1e-14)
        np.testing.assert_allclose(pin.rnea(m1, d1, q, v, a), pin.rnea(m0, d0, q, v, a),
                                   rtol=0, atol=1e-14)
        pin.framesForwardKinematics(m0, d0, q)
        pin.framesForwardKinematics(m1, d1, q)
        for role in FRAME_ROLES:
            np.testing.assert_allclose(d1.oMf[new.frame_ids[role]].translation,
                                       d0.oMf[ref.frame_ids[role]].translation, rtol=0,
                                       atol=1e-14)


def test_renamed_urdf_errors_name_the_element(tmp_path):
    path = tmp_path / "renamed.urdf"
    path.write_text(renamed_urdf())
    with pytest.raises(ModelError, match=r"joint 'theta1' not found; joints in the URDF: \[.*"
                       r"'shoulder', 'elbow', 'tool0_joint'\]; revolute joints in the URDF: "
                       r"\['shoulder', 'elbow'\]: pass their names as joints=\(joint1, joint2\); "
                       "pinmm needs two revolute joints about Z in series from the root link"):
        build_model(Params(), urdf=path)
    with pytest.raises(ModelError, match="end-effector link 'end_effector' not found; links in "
                       r"the URDF: \['base', .*'tool0'\]"):
        build_model(Params(), urdf=path, joints=("shoulder", "elbow"), axles=("axle_r", "axle_f"))
    with pytest.raises(ModelError, match="rear axle link 'rear_axle' not found"):
        build_model(Params(), urdf=path, joints=("shoulder", "elbow"), end_effector="tool0")
    with pytest.raises(ModelError, match="joint 1 'elbow' connects 'upper_arm' -> 'forearm', but "
                       "it must start at the root link 'base'"):
        build_model(Params(), urdf=path, **{**NEW_NAMES, "joints": ("elbow", "shoulder")})
    with pytest.raises(ModelError, match="rear axle link 'forearm' is fixed to 'forearm', but it "
                       "must be fixed to 'base'"):
        build_model(Params(), urdf=path, **{**NEW_NAMES, "axles": ("forearm", "axle_f")})
    # a disagreement with params names the URDF's element
    path.write_text(renamed_urdf(Params(m1=5.0)))
    with pytest.raises(ModelError, match=r"mass of link 'upper_arm' \(with the links fixed to "
                       r"it\) \[kg\] \(m1\) is 5.0 in the URDF but 4.0 in params"):
        build_model(Params(), urdf=path, **NEW_NAMES)
    build_model(Params(m1=5.0), urdf=path, **NEW_NAMES)  # consistent: fine


def test_mass_fixed_to_a_body_is_merged_and_checked(tmp_path):
    """A link with mass fixed to link 2 adds to link 2 in Pinocchio: the check sees it."""
    text = generate_urdf().replace(
        '<link name="end_effector">',
        '<link name="end_effector">\n    <inertial>\n      <mass value="0.5"/>\n'
        '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>\n    </inertial>', 1)
    path = tmp_path / "heavy_tool.urdf"
    path.write_text(text)
    with pytest.raises(ModelError, match=r"mass of link 'link2' \(with the links fixed to it\) "
                       r"\[kg\] \(m2\) is 3.5 in the URDF but 3.0 in params"):
        build_model(Params(), urdf=path)


def test_urdf_argument_errors(tmp_path):
    with pytest.raises(ModelError, match="is a folder, not a file") as exc:
        build_model(Params(), urdf=str(tmp_path) + "/")
    assert not isinstance(exc.value, FileNotFoundError)
    for bad in (3, 2.5, ["a.urdf"], b"a.urdf"):
        with pytest.raises(InputError, match=r"urdf must be the path of a URDF file \(a str or "
                           rf"os.PathLike\), got {type(bad).__name__}"):
            build_model(Params(), urdf=bad)
    with pytest.raises(ModelFileNotFoundError, match="not URDF text"):
        build_model(Params(), urdf=generate_urdf())
    with pytest.raises(ModelFileNotFoundError, match="the folder .* does not exist"):
        build_model(Params(), urdf=tmp_path / "no" / "such.urdf")
    with pytest.raises(InputError, match="params must be a pinmm.Params, got dict"):
        build_model({}, urdf=None)


@pytest.mark.parametrize("kwargs, match", [
    ({"joints": "theta1"}, r"joints must be two non-empty names \(a tuple of 2 str\)"),
    ({"joints": ("theta1",)}, "joints must be two non-empty names"),
    ({"joints": ("theta1", 2)}, "joints must be two non-empty names"),
    ({"joints": ("theta1", "theta1")}, "joints must be two different names"),
    ({"joints": ("root", "theta2")}, "the name 'root' is reserved"),
    ({"end_effector": ""}, "end_effector must be a non-empty link name"),
    ({"end_effector": "rear_axle"}, "end_effector 'rear_axle' is also one of axles"),
    ({"axles": ["rear_axle"]}, "axles must be two non-empty names"),
])
def test_name_arguments_are_checked(kwargs, match):
    with pytest.raises(InputError, match=match):
        build_model(Params(), **kwargs)


def test_mobile_manipulator_from_the_committed_file_equals_generated():
    from pinmm.system.urdf import DEFAULT_URDF_PATH
    a = pinmm.MobileManipulator(urdf=DEFAULT_URDF_PATH)
    b = pinmm.MobileManipulator()
    q = np.array([0.3, 0.01, -0.02, 1.1, -0.7])
    qd = np.array([0.3, 0.05, 0.1, -0.2, 0.4])
    assert _bits(a.mass_matrix(q)) == _bits(b.mass_matrix(q))
    assert _bits(a.bias_forces(q, qd)) == _bits(b.bias_forces(q, qd))


def test_a_user_urdf_with_meshes_and_extra_fixed_links_builds(tmp_path):
    """Meshes are not loaded (only Pinocchio's viewer would need the files); massless links
    fixed anywhere (a camera on link 1) change nothing."""
    text = generate_urdf().replace(
        '<sphere radius="0.045"/>', '<mesh filename="package://tools/meshes/gripper.stl"/>')
    text = text.replace("</robot>", '<link name="camera"><visual><geometry><box size="0.1 0.1 '
                        '0.1"/></geometry></visual></link><joint name="camera_mount" '
                        'type="fixed"><parent link="link1"/><child link="camera"/><origin '
                        'xyz="0.3 0.05 0.1" rpy="0.3 0 1.2"/></joint></robot>')
    path = tmp_path / "meshes.urdf"
    path.write_text(text)
    built = build_model(Params(), urdf=path)
    ref = build_model(Params())
    q = np.array([0.2, -0.01, 0.03, 0.8, -1.2])
    assert _bits(pin.crba(built.model, built.model.createData(), q)) == \
        _bits(pin.crba(ref.model, ref.model.createData(), q))
