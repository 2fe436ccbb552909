"""Studies (``pinmm.studies.Study``) of a URDF arm (``arm=pinmm.Arm.from_urdf(...)``, n = 2
or 3 joints): each row against a run of :func:`pinmm.simulate` made here with the model
``MobileManipulator(params, arm=arm)`` on the run's road, reduced here (the amplitude by
:func:`pinmm.studies.amplitude.amplitude`, the maximum over the window by hand); the batched
path (which hands these runs to simulate) and a process pool against the serial rows; the
messages."""

from __future__ import annotations

import pytest

import pinmm
from pinmm import Arm, InputError, MobileManipulator, StraightLine
from pinmm.road import HarmonicRoad
from pinmm.studies import Study
from pinmm.studies.amplitude import amplitude

from test_arm import ARM3R, ARM3R_ARGS, FIELD

TRAY = StraightLine(0.0, 1.0, tool_angle=0.0)
BASE = FIELD.replace(v=0.5, v_f=0.5)
OUTPUTS = ["amplitude:y", "amplitude:theta3", "max:tau3", "amplitude:tool_angle_error"]


@pytest.fixture(scope="module")
def arm():
    return Arm.from_urdf(ARM3R, **ARM3R_ARGS)


@pytest.fixture(scope="module")
def study(arm):
    return Study(TRAY, {"v": [0.3, 0.5]}, params=BASE, t_end=2.0, window=1.0,
                 outputs=OUTPUTS, arm=arm, deflection="exact")


@pytest.fixture(scope="module")
def table(study):
    return study.run(executor="serial", progress=False)


def test_each_row_is_its_own_simulate_run(arm, table):
    for run, v in enumerate([0.3, 0.5]):
        p = BASE.replace(v=v, v_f=v)
        mm = MobileManipulator(p, deflection="exact", road=HarmonicRoad(p.U0, p.wavelength),
                               arm=arm)
        res = pinmm.simulate(TRAY.with_speed(v), t_end=2.0, model=mm, progress=False)
        last = res.t >= res.t[-1] - 1.0 - 1e-9
        row = table.loc[run]
        assert row["status"] == res.status == "finished"
        assert row["amplitude:y"] == pytest.approx(amplitude(res.q[:, 1], res.t, 1.0),
                                                   rel=1e-12)
        assert row["amplitude:theta3"] == pytest.approx(amplitude(res.q[:, 5], res.t, 1.0),
                                                        rel=1e-12)
        assert row["max:tau3"] == pytest.approx(res.arm.tau3[last].max(), rel=1e-12)
        assert row["amplitude:tool_angle_error"] < 1e-9  # the tool angle held


def test_batched_and_pooled_rows_equal_the_serial_ones(study, table):
    assert study.run(batch=True, progress=False).equals(table)
    assert study.run(executor="process", max_workers=2, progress=False).equals(table)


def test_the_spec_names_the_arm_and_only_then(study):
    arm = study.canonical["arm"]
    assert arm["urdf"] == "arm3r.urdf" and arm["joints"] == ["shoulder", "elbow", "wrist"]
    assert arm["locked"] == {"base_yaw": 0.0, "wrist_roll": 0.3}
    assert study.canonical["task"]["tool_angle"] == 0.0
    paper = Study(pinmm.example_task(1), {"v": [0.3]}, t_end=2.0, window=1.0)
    assert "arm" not in paper.canonical and "tool_angle" not in paper.canonical["task"]


def test_what_an_arm_study_refuses(arm):
    with pytest.raises(InputError, match=r"grid.l1: a study of a URDF arm .* cannot sweep l1"):
        Study(TRAY, {"l1": [0.5, 0.6]}, params=BASE, t_end=2.0, window=1.0, arm=arm)
    with pytest.raises(InputError, match="arm must be a pinmm.Arm"):
        Study(TRAY, {"v": [0.3]}, params=BASE, t_end=2.0, window=1.0, arm="arm3r.urdf")


def test_a_speed_sweep_of_an_arm(arm):
    """sweep(..., arm=): each speed's amplitude against its own simulate run, by default for
    each of the arm's three joints (y, psi, theta1 .. theta3, tau1 .. tau3); the linear sweep
    against frequency_response of the arm's model."""
    from pinmm.studies.sweep import steady_window, sweep
    speeds = [0.4]
    res = sweep(speeds, TRAY, BASE, arm=arm, t_settle=1.0, progress=False, max_workers=1)
    assert list(res.amplitudes) == ["y", "psi", "theta1", "theta2", "theta3", "tau1", "tau2",
                                    "tau3"]
    p = BASE.replace(v=0.4, v_f=0.4)
    window = steady_window(0.4, p.wavelength)
    run = pinmm.simulate(TRAY.with_speed(0.4), t_end=window + 1.0 + 0.01, progress=False,
                         rtol=1e-8, atol=1e-10,  # the sweep's defaults
                         model=MobileManipulator(p, road=HarmonicRoad(p.U0, p.wavelength),
                                                 arm=arm))
    assert res.amplitudes["theta3"][0] == pytest.approx(amplitude(run.q[:, 5], run.t, window),
                                                        rel=1e-12)
    assert res.amplitudes["tau3"][0] == pytest.approx(amplitude(run.arm.tau3, run.t, window),
                                                      rel=1e-12)
    assert res.amplitudes["theta1"][0] == pytest.approx(amplitude(run.q[:, 3], run.t, window),
                                                        rel=1e-12)
    lin = sweep(speeds, TRAY, BASE, arm=arm, method="linear", outputs=("theta3", "tau1"))
    ref = pinmm.frequency_response(speeds, TRAY, BASE, model=MobileManipulator(BASE, arm=arm))
    assert lin.amplitudes["theta3"][0] == pytest.approx(ref.amplitudes["theta3"][0], rel=1e-12)
    with pytest.raises(InputError, match=r"unknown outputs \['theta4'\]"):
        sweep(speeds, TRAY, BASE, arm=arm, outputs=("theta4",), progress=False)


def test_a_toml_spec_with_an_arm_table(arm, study, tmp_path):
    """The [arm] table (a urdf relative to the spec's folder) and the task's tool_angle give
    the same study (spec hash) as the Python one."""
    import shutil
    shutil.copy(ARM3R, tmp_path / "arm3r.urdf")
    params = "\n".join(f"{k} = {getattr(BASE, k)!r}" for k in
                       ("m_B", "I_G", "a", "b", "c", "e", "k1", "k2", "c1", "c2", "v", "v_f"))
    (tmp_path / "study.toml").write_text(f"""
t_end = 2.0
window = 1.0
outputs = {OUTPUTS!r}
task = {{alpha = 0.0, beta = 1.0, tool_angle = 0.0, name = ""}}
[params]
{params}
[grid]
v = [0.3, 0.5]
[simulate]
deflection = "exact"
[arm]
urdf = "arm3r.urdf"
joints = ["shoulder", "elbow", "wrist"]
end_effector = "tool"
locked = {{base_yaw = 0.0, wrist_roll = 0.3}}
mount_rpy = [-1.5707963267948966, 0.0, 0.0]
""")
    toml = Study.from_toml(tmp_path / "study.toml")
    assert toml.canonical == study.canonical and toml.spec_hash == study.spec_hash
    with pytest.raises(InputError, match=r"arm: unknown key\(s\) \['joint'\]"):
        Study.from_dict({"task": 1, "grid": {"v": [0.3]}, "t_end": 2.0, "outputs": ["max:y"],
                         "arm": {"urdf": "x.urdf", "joint": ["a"]}})
    with pytest.raises(InputError, match="arm: give urdf .* or robot"):
        Study.from_dict({"task": 1, "grid": {"v": [0.3]}, "t_end": 2.0, "outputs": ["max:y"],
                         "arm": {"joints": ["a", "b"]}})
