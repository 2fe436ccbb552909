"""The command line's real-arm options (--arm, --joints, --lock, --mount-rpy, --end-effector):
the model they build equals the one of the Python API, and every misuse is one clear line."""

from __future__ import annotations

import json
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


# ------------------------------------------------- the linear commands: modes and sweep
#: the 3R arm as a 2-joint arm (its wrist locked too), on the command line and in the API
ARGV2 = ["--arm", str(ARM3R), "--joints", "shoulder,elbow", "--lock",
         "base_yaw=0,wrist=0.2,wrist_roll=-0.4", "--end-effector", "tool", "--mount-rpy",
         "-1.5707963267948966,0,0", "--set", "m_B=60", "--set", "I_G=8"]
#: a level line in the arms' reach (the vehicle settles under the arm's weight)
BETA = 0.9


def _api_model2() -> MobileManipulator:
    arm = Arm.from_urdf(ARM3R, joints=("shoulder", "elbow"), end_effector="tool",
                        locked={"base_yaw": 0.0, "wrist": 0.2, "wrist_roll": -0.4},
                        mount_rpy=(-math.pi / 2, 0.0, 0.0))
    return MobileManipulator(PARAMS, arm=arm)


CASES = {"3": (ARGV + ["--tool-angle", "0"], _api_model, 0.0),
         "2": (ARGV2, _api_model2, None)}


@pytest.mark.parametrize("which", ["3", "2"])
def test_modes_of_a_real_arm_are_the_api_modes(capsys, tmp_path, which):
    """``pinmm modes --arm ... --beta`` (and ``--tool-angle`` for 3 joints) prints and writes
    the modes :func:`pinmm.modes` gives for the API's model of the same arm; the coupled
    modes differ from the vehicle alone's (the arm's weight and inertia enter)."""
    import pinmm
    argv, model, angle = CASES[which]
    out = tmp_path / "modes.json"
    assert main(["modes", "--beta", str(BETA), "--json", str(out), *argv]) == 0
    text = capsys.readouterr().out
    d = json.loads(out.read_text())
    task = pinmm.StraightLine(0.0, BETA, tool_angle=angle).with_speed(PARAMS.v)
    ref = pinmm.modes(task, model=model())
    assert d["coupled"] == json.loads(json.dumps(ref.to_dict()))
    assert d["vehicle_alone"] == json.loads(json.dumps(pinmm.modes(None, PARAMS).to_dict()))
    assert ref.table() in text and d["task"] == task.describe()
    assert not np.allclose(ref.natural_frequencies, pinmm.modes(None, PARAMS).natural_frequencies)


@pytest.mark.parametrize("which", ["3", "2"])
def test_the_linear_sweep_of_a_real_arm_is_the_api_frequency_response(capsys, tmp_path, which):
    import pinmm
    argv, model, angle = CASES[which]
    out = tmp_path / "sweep.json"
    assert main(["sweep", "--method", "linear", "--speeds", "4", "--v-min", "0.2", "--v-max",
                 "1.1", "--beta", str(BETA), "--quiet", "--json", str(out), *argv]) == 0
    text = capsys.readouterr().out
    d = json.loads(out.read_text())
    speeds = np.linspace(0.2, 1.1, 4)
    ref = pinmm.frequency_response(speeds, pinmm.StraightLine(0.0, BETA, tool_angle=angle),
                                   PARAMS, model=model())
    assert set(d["amplitudes"]) == set(ref.amplitudes)
    for name, values in ref.amplitudes.items():
        np.testing.assert_allclose(d["amplitudes"][name], values, rtol=1e-12, atol=0)
    assert ("theta3 [deg]" in text) == (which == "3") and ("tau3 [N m]" in text) == (which == "3")


@pytest.mark.slow
@pytest.mark.parametrize("which", ["3", "2"])
def test_the_time_sweep_of_a_real_arm_is_the_api_sweep(capsys, tmp_path, which):
    """``pinmm sweep --method time --arm ...``: the amplitudes of :func:`pinmm.sweep` with the
    API's arm (for 3 joints also theta3 and tau3, printed)."""
    import pinmm
    argv, model, angle = CASES[which]
    out = tmp_path / "sweep.json"
    assert main(["sweep", "--speeds", "2", "--v-min", "0.3", "--v-max", "0.9", "--beta",
                 str(BETA), "--quiet", "--json", str(out), *argv]) == 0
    text = capsys.readouterr().out
    d = json.loads(out.read_text())
    names = ("y", "psi", "theta1", "theta2", "tau1", "tau2")
    names += ("theta3", "tau3") if which == "3" else ()
    ref = pinmm.sweep(np.linspace(0.3, 0.9, 2), pinmm.StraightLine(0.0, BETA, tool_angle=angle),
                      PARAMS, method="time", arm=model().arm, progress=False, outputs=names)
    assert set(d["amplitudes"]) == set(ref.amplitudes) == set(names)
    assert d["status"] == ref.status == ["finished"] * 2
    for name, values in ref.amplitudes.items():
        np.testing.assert_allclose(d["amplitudes"][name], values, rtol=1e-12, atol=0)
    assert ("theta3 [deg]" in text) == (which == "3")


@pytest.mark.parametrize("argv, match", [
    (["sweep", "--urdf", str(ARM3R)], "pinmm sweep takes a real arm"),
    (["sweep", "--method", "linear", "--lock", "base_yaw=0"], "--arm"),
    (["sweep", "--method", "linear", "--tool-angle", "0.2"], "paper's arm"),
    (["modes", "--tool-angle", "nan"], "argument --tool-angle: 'nan' is invalid"),
    (["modes", "--tool-angle", "0.2"], "tool_angle = 0.2"),
    (["modes", "--arm", str(ARM3R)], "needs --joints"),
    (["modes", "--example", "2", *ARGV], "alpha = 0.35 is invalid"),
    (["modes", *ARGV], "outside the reach"),  # Example 1's Y = 1.2 m
])
def test_misused_linear_commands_are_one_line(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert re.search(re.escape(match) if "'" in match else match, err), err


def test_the_viewers_run_holds_the_tool_angle_of_the_option():
    """``pinmm view`` / ``pinmm animate --arm ... --tool-angle``: the run they show is
    ``pinmm.simulate`` of the API's model with that tool angle."""
    import argparse

    import pinmm
    import pinmm.cli.view as view
    from pinmm.cli.options import join_negative_values
    argv = ["--t-end", "0.2", "--beta", str(BETA), "--tool-angle", "0.1", *ARGV]
    args = view.add_animate_arguments(argparse.ArgumentParser()).parse_args(
        join_negative_values(argv))  # as main does: the negative roll
    result, mm = view._result_from_args(args)
    ref = pinmm.simulate(pinmm.StraightLine(0.0, BETA, tool_angle=0.1), PARAMS, t_end=0.2,
                         model=_api_model(), progress=False)
    np.testing.assert_allclose(result.q, ref.q, rtol=0, atol=1e-12)
    assert result.arm.tool_angle_d == 0.1 and mm.arm.joints == ("shoulder", "elbow", "wrist")
    # the tool angle is held: the arm's own forward kinematics at each sample
    assert max(abs(mm.tool_angle(q) - 0.1) for q in result.q) < 1e-9


def test_a_saved_result_refuses_a_tool_angle(capsys, tmp_path):
    saved = tmp_path / "r.json"
    saved.write_text("{}")
    assert main(["animate", "--result", str(saved), "--tool-angle", "0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--tool-angle cannot change a saved --result" in err
