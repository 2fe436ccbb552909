"""The command line's real-arm options (--arm, --joints, --lock, --mount-rpy, --end-effector):
the model they build equals the one of the Python API, and every misuse is one clear line."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from pinmm import Arm, MobileManipulator, Params
from pinmm.cli import main

ARM3R = Path(__file__).resolve().parent / "data" / "arm3r.urdf"
ARGV = ["--arm", str(ARM3R), "--joints", "shoulder,elbow,wrist", "--lock",
        "base_yaw=0,wrist_roll=0.3", "--end-effector", "tool", "--mount-rpy", "-1.5707963267948966,0,0",
        "--set", "m_B=60", "--set", "I_G=8"]
PARAMS = Params(m_B=60, I_G=8)


def _api_model() -> MobileManipulator:
    arm = Arm.from_urdf(ARM3R, joints=("shoulder", "elbow", "wrist"), end_effector="tool",
                        locked={"base_yaw": 0.0, "wrist_roll": 0.3},
                        mount_rpy=(-math.pi / 2, 0.0, 0.0))
    return MobileManipulator(PARAMS, arm=arm)


def test_export_of_a_real_arm_is_the_api_model(tmp_path):
    """``pinmm export mujoco --arm ...`` writes the MJCF of the model the Python API builds
    from the same arguments (the negative roll typed as a plain option value)."""
    out = tmp_path / "arm.xml"
    assert main(["export", "mujoco", "--out", str(out), *ARGV]) == 0
    expected = _api_model().to_mjcf()
    assert ET.tostring(ET.parse(out).getroot()) == ET.tostring(ET.fromstring(expected))
    bodies = [b.get("name") for b in ET.parse(out).getroot().iter("body")]
    assert len(bodies) >= 4  # vehicle and the three moving links (at least)


def test_info_names_the_arm_and_its_coordinates(capsys):
    assert main(["info", *ARGV]) == 0
    out = capsys.readouterr().out
    mm = _api_model()
    assert "q = [x, y, psi, " + ", ".join(mm.coordinates[3:]) + "]" in out
    assert f"total mass (vehicle and arm): {mm.total_mass:g} kg" in out
    assert f"arm {mm.arm.mass:g} kg from {ARM3R}" in out
    assert mm.nv == 6 and math.isclose(mm.total_mass, 60 + mm.arm.mass)
    # the model really is the 3R arm: its mass matrix is 6 x 6 and positive definite
    M = mm.mass_matrix(np.zeros(6))
    assert M.shape == (6, 6) and np.all(np.linalg.eigvalsh(M) > 0)


def test_simulate_with_a_real_arm_holds_the_tool_angle(capsys, tmp_path):
    """``pinmm simulate --arm ... --tool-angle 0`` runs the 3-joint arm of the API (the same
    result as ``pinmm.simulate`` on the API's model) and prints its tool angle."""
    out = tmp_path / "r.json"
    assert main(["simulate", "--t-end", "0.2", "--beta", "1.0", "--tool-angle", "0", "--quiet",
                 "--json", str(out), *ARGV]) == 0
    text = capsys.readouterr().out
    assert "arm joints shoulder, elbow, wrist; tool angle held at 0 rad" in text
    assert "theta3 [deg]" in text and "tau3 [N m]" in text
    import pinmm
    back = pinmm.SimulationResult.from_json(out)
    ref = pinmm.simulate(pinmm.StraightLine(0.0, 1.0, tool_angle=0.0), PARAMS, t_end=0.2,
                         model=_api_model(), progress=False)
    assert back.q.shape == ref.q.shape == (21, 6)
    np.testing.assert_allclose(back.q, ref.q, rtol=0, atol=1e-12)
    assert back.arm.joints == ("shoulder", "elbow", "wrist")
    assert np.max(np.abs(back.arm.tool_angle_error)) < 1e-12


def test_simulate_with_a_real_arm_refuses_a_wrong_number_of_limits(capsys):
    assert main(["simulate", "--t-end", "0.1", "--beta", "1.0", "--controller", "pd-gravity",
                 "--kp", "400", "--kd", "40", "--torque-limit", "10,10", *ARGV]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "three numbers" in err and "torque_limits" in err


@pytest.mark.parametrize("extra, match", [
    (["--lock", "base_yaw=0"], "--arm"),
    (["--mount-rpy", "0,0,0"], "--arm"),
    (["--arm", str(ARM3R), "--urdf", str(ARM3R)], "exclude each other"),
    (["--arm", str(ARM3R)], "needs --joints"),
    (["--arm", str(ARM3R), "--joints", "shoulder,elbow,wrist"], "wrist_roll|base_yaw"),
])
def test_misused_arm_options_are_one_line(capsys, extra, match):
    assert main(["info", *extra]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert re.search(match, err), err


@pytest.mark.parametrize("option, value", [
    ("--lock", "base_yaw"), ("--lock", "base_yaw=nan"), ("--lock", "a=1,a=2"),
    ("--mount-rpy", "1,2"), ("--mount-rpy", "1,x,0"), ("--mount-rpy", "inf,0,0"),
    ("--joints", "a"), ("--joints", "a,b,c,d"), ("--joints", "a,,b"),
])
def test_malformed_values_are_usage_errors(capsys, option, value):
    assert main(["info", "--arm", str(ARM3R), option, value]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"argument {option}: {value!r} is invalid" in err \
        or f"locked twice in {value!r}" in err, err
