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


def test_simulate_with_a_real_arm_says_it_is_not_supported_yet(capsys):
    assert main(["simulate", "--t-end", "0.1", *ARGV]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "issue 19" in err and "arm" in err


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
