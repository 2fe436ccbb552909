"""The URDF: generated from Params, committed, parsed by Pinocchio, validated."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm import ModelError, ModelFileNotFoundError, Params
from pinmm.cli import main
from pinmm.system.build import root_joint
from pinmm.system.urdf import (BODY_HEIGHT, DEFAULT_URDF_PATH, VISUAL_LINKS, arm_base_column,
                               generate_urdf, validate_urdf)

ROOT = Path(__file__).resolve().parent.parent


def test_committed_urdf_equals_generated():
    assert DEFAULT_URDF_PATH == ROOT / "urdf" / "mobile_manipulator.urdf"
    assert DEFAULT_URDF_PATH.read_text() == generate_urdf(Params())


def test_cli_writes_the_same_file(tmp_path):
    out = tmp_path / "mm.urdf"
    assert main(["urdf", "--out", str(out)]) == 0
    assert out.read_text() == generate_urdf()


def test_generation_is_deterministic_and_follows_params():
    assert generate_urdf() == generate_urdf(Params())
    text = generate_urdf(Params(l1=0.9, m2=5.0))
    assert 'xyz="0.9 0.0 0.0"' in text and '<mass value="5.0"/>' in text
    assert "-0.0" not in generate_urdf()  # yourdfpy's rpy signs are written plainly


def test_pinocchio_facts():
    mm = pinmm.MobileManipulator(urdf=DEFAULT_URDF_PATH)
    m = mm.model
    assert (m.nq, m.nv, m.njoints) == (5, 5, 4)
    assert list(m.names) == ["universe", "root", "theta1", "theta2"]
    assert sum(i.mass for i in m.inertias) == pytest.approx(27.0, rel=1e-15)
    assert [i.mass for i in m.inertias] == [0.0, 20.0, 4.0, 3.0]
    # point masses at the link midpoints with zero central inertia
    assert np.allclose(m.inertias[2].lever, [0.35, 0, 0], atol=1e-15)
    assert np.all(m.inertias[2].inertia == 0) and np.all(m.inertias[3].inertia == 0)
    assert m.inertias[1].inertia[2, 2] == 2.0
    # revolute about Z, wide limits, not a cos/sin (continuous) joint
    for j in (2, 3):
        assert m.joints[j].shortname() == "JointModelRZ"
        assert m.upperPositionLimit[j + 1] >= 50 and m.lowerPositionLimit[j + 1] <= -50
    geom = pin.buildGeomFromUrdfString(m, DEFAULT_URDF_PATH.read_text(), pin.VISUAL)
    names = sorted(o.name.rsplit("_", 1)[0] for o in geom.geometryObjects)
    # the vehicle carries two visuals: the body box and the arm-base column
    assert names == sorted(VISUAL_LINKS + ("vehicle",))


def test_summary():
    s = validate_urdf(generate_urdf())
    assert s["joints"]["theta1"] == "revolute" and s["masses"]["link1"] == 4.0
    assert s["joint_origins"]["theta1"] == (0.2, 0.2)


def _broken(old: str, new: str) -> str:
    text = generate_urdf()
    assert old in text, old
    return text.replace(old, new, 1)


@pytest.mark.parametrize("text, match", [
    ("<robot", "malformed URDF XML"),
    ("<notrobot/>", "root element must be <robot>"),
    ("removed", r"single root link \(the vehicle\), got \['vehicle', 'link2'\]; pinmm needs two "
                "revolute joints about Z in series"),
    ("renamed", "joint 'theta2' not found; joints in the URDF: .*revolute joints in the URDF: "
                r"\['theta1', 'elbow'\]: pass their names as joints=\(joint1, joint2\); pinmm "
                "needs two revolute joints about Z in series from the root link"),
])
def test_malformed(text, match, tmp_path):
    t = generate_urdf()
    if text == "removed":
        a = t.index('  <joint name="theta2"')
        b = t.index("</joint>", a) + len("</joint>")
        text = t[:a] + t[b:]
    elif text == "renamed":
        text = t.replace('<joint name="theta2"', '<joint name="elbow"')
    with pytest.raises(ModelError, match=match):
        validate_urdf(text)


@pytest.mark.parametrize("old, new, match", [
    ('<joint name="theta1" type="revolute">', '<joint name="theta1" type="continuous">',
     "must be 'revolute'.*continuous"),
    ('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="1 0 0"/>', "joint 'theta1' must turn about Z"),
    ('<mass value="4.0"/>', '<mass value="-4.0"/>', "mass of link 'link1' is -4.0"),
    ('<mass value="4.0"/>', '<mass value="nan"/>', "finite"),
    ('<mass value="20.0"/>', '<mass value="0.0"/>', "'vehicle' must have a positive mass"),
    ('<limit effort="1000000.0" velocity="1000.0" lower="-100.0" upper="100.0"/>', '',
     r"joint 'theta1': URDFIncompleteError: The <limit> .* is missing"),
    ('<origin xyz="0.2 0.2 0.0" rpy="0.0 0.0 0.0"/>', '<origin xyz="0.2 0.2 0" rpy="0.1 0 0"/>',
     "joint 'theta1' must lie in the XY plane"),
    ('type="revolute"', 'type="hinge"', "joint 'theta1': URDFAttributeValueError"),
    ('<origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>\n      <mass value="20.0"/>',
     '<mass value="20.0"/>', None),  # an <inertial> <origin> may be omitted (identity)
    ('ixy="0.0" ixz="0.0" iyy="2.0"', 'ixz="0.0" iyy="2.0"',
     r"the <inertia> of link 'vehicle' lacks \['ixy'\]"),
    ('<sphere radius="0.045"/>', '<sphere radius="0.045"/><box size="1 1 1"/>',
     "visual> of link 'end_effector' needs a <geometry> with exactly one"),
    ('<sphere radius="0.045"/>', '', "needs a <geometry> with exactly one.*got 0"),
    ('<mass value="4.0"/>', '', r"link 'link1' has an <inertial> without <mass"),
    ('<joint name="theta2" type="revolute">', '<joint type="revolute">',
     "a <joint> has no name attribute"),
    ('<parent link="link1"/>', '<parent link="link9"/>',
     r"joint 'theta2' refers to unknown link 'link9'; links in the URDF: \['vehicle'"),
    ('<parent link="link1"/>', '<parent link="vehicle"/>',
     "joint 2 'theta2' connects 'vehicle' -> 'link2', but it must start at link 1 'link1'"),
    ('<joint name="end_effector_joint" type="fixed">',
     '<joint name="end_effector_joint" type="floating">',
     "joint 'end_effector_joint' has type 'floating'; only 'theta1' and 'theta2' may move"),
    ('<parent link="link2"/>', '<parent link="link1"/>',
     "end-effector link 'end_effector' is fixed to 'link1', but it must be fixed to 'link2'"),
    ('<child link="rear_wheel"/>', '<child link="rear_axle"/>',
     "link 'rear_axle' is the child of two joints"),
    ('<parent link="rear_axle"/>\n    <child link="rear_wheel"/>',
     '<parent link="rear_wheel"/>\n    <child link="rear_wheel"/>',
     r"links \['rear_wheel'\] form a cycle, not connected to the root link 'vehicle'"),
    ('<cylinder radius="0.025" length="0.7"/>', '<cylinder radius="0.025" length="-0.7"/>',
     r"cylinder \(radius, length\) of visual of link 'link1' has non-positive size"),
    # what urdfdom only prints (and then loads anyway)
    ('izz="2.0"', 'izz="abc"', "yourdfpy cannot parse link 'vehicle' .*izz='abc'.*ValueError"),
    ('izz="2.0"', 'izz="nan"', "finite"),
    ('ixx="2.0"', 'ixx="-2.0"', "ixx of link 'vehicle' is -2.0"),
    ('<box size="1.24 0.16 0.3"/>', '<box size="abc 0.16 0.3"/>',
     "yourdfpy cannot parse link 'vehicle' .*size='abc 0.16 0.3'"),
    ('<box size="1.24 0.16 0.3"/>', '<box size="1.24 0.16"/>',
     "box size of visual of link 'vehicle': expected 3 numbers"),
    ('<sphere radius="0.045"/>', '<sphere radius="0"/>', "non-positive size"),
    ('lower="-100.0" upper="100.0"', 'lower="-0.1" upper="0.1"', "wide limits"),
    ('lower="-100.0" upper="100.0"', 'lower="100.0" upper="-100.0"', "wide limits"),
])
def test_invalid_content(old, new, match):
    if match is None:
        validate_urdf(_broken(old, new))
        return
    with pytest.raises(ModelError, match=match):
        validate_urdf(_broken(old, new))


def test_missing_file_is_model_error_and_file_not_found(tmp_path):
    path = tmp_path / "nope.urdf"
    with pytest.raises(ModelFileNotFoundError, match="nope.urdf") as exc:
        pinmm.MobileManipulator(urdf=path)
    assert isinstance(exc.value, FileNotFoundError) and isinstance(exc.value, ModelError)
    assert isinstance(exc.value, ValueError) and isinstance(exc.value, pinmm.PinmmError)


def test_urdf_must_agree_with_params(tmp_path):
    path = tmp_path / "mm.urdf"
    path.write_text(generate_urdf(Params(m1=5.0)))
    with pytest.raises(ModelError, match=r"mass of link 'link1'.*5.0 in the URDF but 4.0"):
        pinmm.MobileManipulator(urdf=path)
    pinmm.MobileManipulator(Params(m1=5.0), urdf=path)  # consistent: fine
    # the end-effector offset and link-2 mass position are checked too
    path.write_text(_broken('<child link="end_effector"/>\n    <origin xyz="0.7 0.0 0.0"',
                            '<child link="end_effector"/>\n    <origin xyz="0.9 0.0 0.0"'))
    with pytest.raises(ModelError, match="end-effector offset"):
        pinmm.MobileManipulator(urdf=path)


def test_urdf_without_visuals_is_rejected():
    import re
    text = re.sub(r"<visual.*?</visual>", "", generate_urdf(), flags=re.S)
    with pytest.raises(ModelError, match="have no <visual>"):
        validate_urdf(text)


def test_a_body_without_visual_is_rejected():
    text = _broken('<visual name="link1">', '<collision name="link1">')
    text = text.replace('<material name="link1"/>\n    </visual>', '</collision>', 1)
    with pytest.raises(ModelError, match=r"link\(s\) \['link1'\] have no <visual>"):
        validate_urdf(text)


def _visuals(text: str) -> dict:
    """link -> {visual name: (box size, origin translation)} of a URDF, read by yourdfpy."""
    import io

    import yourdfpy
    robot = yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=False,
                               load_meshes=False).robot
    return {link.name: {v.name: (v.geometry.box.size if v.geometry.box is not None else None,
                                 v.origin[:3, 3]) for v in link.visuals} for link in robot.links}


@pytest.mark.parametrize("p", [Params(), Params(c=-0.3, e=0.5), Params(e=-0.45)])
def test_arm_base_column_spans_from_the_body_to_the_arm_base(p):
    vis = _visuals(generate_urdf(p))["vehicle"]
    assert list(vis) == ["vehicle_body", "arm_base"]
    size, origin = vis["arm_base"]
    y0, y1 = arm_base_column(p)
    assert y0 == (BODY_HEIGHT / 2 if p.e > 0 else -BODY_HEIGHT / 2) and y1 == p.e
    assert origin[0] == p.c and origin[2] == 0.0
    # the box's ends: the body's top (or bottom) and the arm base {0} at (c, e) in {B}
    ends = sorted([origin[1] - size[1] / 2, origin[1] + size[1] / 2])
    assert ends == pytest.approx(sorted([y0, y1]), abs=1e-15)
    assert size[0] == size[2] < size[1]


@pytest.mark.parametrize("e", [0.0, BODY_HEIGHT / 2, -BODY_HEIGHT / 2, 0.05])
def test_no_arm_base_column_when_the_base_is_within_the_body(e):
    p = Params(e=e)
    assert arm_base_column(p) is None
    assert list(_visuals(generate_urdf(p))["vehicle"]) == ["vehicle_body"]
    validate_urdf(generate_urdf(p))


def test_arm_base_column_is_visual_only():
    """The column has no mass: without it, the Pinocchio model is the same bit for bit."""
    import re
    text = generate_urdf()
    bare = re.sub(r'\s*<visual name="arm_base">.*?</visual>', "", text, flags=re.S)
    assert '<visual name="arm_base">' in text and '<visual name="arm_base">' not in bare
    m1 = pin.buildModelFromXML(text, root_joint(), "root")
    m0 = pin.buildModelFromXML(bare, root_joint(), "root")
    for a, b in zip(m0.inertias, m1.inertias):
        assert a.toDynamicParameters().tobytes() == b.toDynamicParameters().tobytes()
    assert [f.name for f in m0.frames] == [f.name for f in m1.frames]
    # Pinocchio draws it on the vehicle's joint, at (c, (top + e)/2) in {B}
    geom = pin.buildGeomFromUrdfString(m1, text, pin.VISUAL)
    (col,) = [g for g in geom.geometryObjects
              if g.parentJoint == 1 and abs(g.placement.translation[0] - Params().c) < 1e-15]
    assert col.placement.translation[1] == pytest.approx((BODY_HEIGHT / 2 + Params().e) / 2)


def test_yourdfpy_parse_errors_name_the_element():
    text = _broken('<sphere radius="0.045"/>', '<capsule radius="0.045" length="0.1"/>')
    with pytest.raises(ModelError, match="yourdfpy cannot parse link 'end_effector'.*Unknown tag"):
        validate_urdf(text)
    text = _broken('<limit effort="1000000.0"', '<limit effort="lots"')
    with pytest.raises(ModelError, match="yourdfpy cannot parse joint 'theta1' "
                       r"\(<limit effort='lots'>\)"):
        validate_urdf(text)
