"""The URDF: generated from Params, committed, parsed by Pinocchio, validated."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm import ModelError, ModelFileNotFoundError, Params
from pinmm.cli import main
from pinmm.system.urdf import DEFAULT_URDF_PATH, generate_urdf, validate_urdf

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
    assert 'xyz="0.9 0.0 0"' in text and '<mass value="5.0"/>' in text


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
    assert names == ["end_effector", "front_wheel", "link1", "link2", "rear_wheel", "vehicle"]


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
    (None, "missing joint"),
])
def test_malformed(text, match, tmp_path):
    if text is None:
        t = generate_urdf()
        a = t.index('  <joint name="theta2"')
        b = t.index("</joint>", a) + len("</joint>")
        text = t[:a] + t[b:]
    with pytest.raises(ModelError, match=match):
        validate_urdf(text)


@pytest.mark.parametrize("old, new, match", [
    ('<joint name="theta1" type="revolute">', '<joint name="theta1" type="continuous">',
     "must be 'revolute'.*continuous"),
    ('<axis xyz="0 0 1"/>', '<axis xyz="1 0 0"/>', "must turn about Z"),
    ('<mass value="4.0"/>', '<mass value="-4.0"/>', "mass of link 'link1' is -4.0"),
    ('<mass value="4.0"/>', '<mass value="nan"/>', "finite"),
    ('<link name="end_effector">', '<link name="tool">', "missing link.*end_effector"),
    ('<mass value="20.0"/>', '<mass value="0.0"/>', "'vehicle' must have a positive mass"),
    ('<limit lower="-100.0" upper="100.0" effort="1e6" velocity="1e3"/>', '',
     "needs a <limit>"),
    ('<origin xyz="0.2 0.2 0" rpy="0 0 0"/>', '<origin xyz="0.2 0.2 0" rpy="0.1 0 0"/>',
     "must lie in the XY plane"),
    # what urdfdom only prints (and then loads anyway)
    ('izz="2.0"', 'izz="abc"', "inertia izz of link 'vehicle'"),
    ('izz="2.0"', 'izz="nan"', "finite"),
    ('ixx="2.0"', 'ixx="-2.0"', "ixx of link 'vehicle' is -2.0"),
    ('<box size="1.24 0.16 0.3"/>', '<box size="abc 0.16 0.3"/>', "box size of link 'vehicle'"),
    ('<sphere radius="0.045"/>', '<sphere radius="0"/>', "non-positive size"),
    ('lower="-100.0" upper="100.0"', 'lower="-0.1" upper="0.1"', "wide limits"),
    ('lower="-100.0" upper="100.0"', 'lower="100.0" upper="-100.0"', "wide limits"),
])
def test_invalid_content(old, new, match):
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
    path.write_text(_broken('<child link="end_effector"/>\n    <origin xyz="0.7 0 0"',
                            '<child link="end_effector"/>\n    <origin xyz="0.9 0 0"'))
    with pytest.raises(ModelError, match="end-effector offset"):
        pinmm.MobileManipulator(urdf=path)


def test_urdf_without_visuals_is_rejected():
    import re
    text = re.sub(r"<visual.*?</visual>", "", generate_urdf(), flags=re.S)
    with pytest.raises(ModelError, match="have no <visual>"):
        validate_urdf(text)
