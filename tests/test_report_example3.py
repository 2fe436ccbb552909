"""Example 3 of the report (pinmm.apps.report.example3): a UR5 on a field vehicle carrying a
level tray, against things the module does not compute:

* the torques of every sample in the peak window against RNEA of a model assembled here (the
  URDF read by Pinocchio, the joints locked, appended at the mount to a planar vehicle:
  ``test_arm.assembled``), so the peaks and their ratios to the limits are checked whole;
* the effort limits against the URDF's ``<limit effort>`` read by an XML parser;
* the tray level: tool0's y-axis in {S} from the URDF's own kinematics (Pinocchio on the full
  model, rotated by the mount and the pitch) is +Y in the servo runs (1e-9); the tool-angle
  error of the servo runs is rounding, of the controller runs not;
* the wheel loads from the closed form of MODEL.md (preload share plus spring-damper force
  on the harmonic road), the bisection of the speed sweep on a closed-form ratio;
* the section in the report, the figures; without example-robot-data (its absence simulated)
  the section is one line naming ``pip install 'pinmm[robots]'`` and the rest of the report
  is unchanged (the report rewritten from the same numbers), no Example 3 figure is written.
The UR5 runs are slow tests (skipped with a reason when example-robot-data is missing)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from importlib import metadata

import numpy as np
import pinocchio as pin
import pytest

from pinmm.apps.report import example3 as ex3
from pinmm.apps.report import markdown as report_markdown
from pinmm.system import arm as arm_module

from test_arm import _robot, assembled

TIGHT = 1e-9


def _absent(monkeypatch):
    """example-robot-data not installed: its distribution is not found."""
    real = metadata.distribution

    def distribution(name):
        if name == "example-robot-data":
            raise metadata.PackageNotFoundError(name)
        return real(name)

    monkeypatch.setattr(arm_module.metadata, "distribution", distribution)
    ex3.ur5_arm.cache_clear()


@pytest.fixture
def no_robots(monkeypatch):
    _absent(monkeypatch)
    yield
    ex3.ur5_arm.cache_clear()


# ------------------------------------------------------------------ without the UR5 (fast)
def test_without_example_robot_data_the_section_is_one_line(no_robots, tmp_path):
    pending = ex3.start(None)
    assert set(pending) == {"reason"} and "pinmm[robots]" in pending["reason"]
    nums, files = ex3.finish(pending, tmp_path)
    assert nums["available"] is False and files == {} and list(tmp_path.iterdir()) == []
    lines = ex3.section({"example3": nums})
    assert len(lines) == 1 and "`pip install 'pinmm[robots]'`" in lines[0]
    assert ex3.section({}) == []  # no example 3 in the numbers: no section


def test_the_bisection_brackets_a_closed_form_crossing():
    """ratio_0(v) = v / 1.3 crosses 1 at 1.3 m/s; ratio_1 = 0.1 never; ratio_2 = 2 from the
    grid's start."""
    def at(v):
        return [v / 1.3, 0.1, 2.0]

    grid = (0.5, 1.0, 2.0, 4.0)
    s = ex3.first_reached(grid, [at(v) for v in grid], at, steps=5)
    lo, hi = s["bracket_m_s"][0]
    assert lo < 1.3 <= hi and math.isclose(hi - lo, 1.0 / 2 ** 5, rel_tol=1e-12)
    assert s["first_reached_m_s"][0] == hi and s["below_grid"] == [False, False, True]
    assert s["first_reached_m_s"][1] is None and s["bracket_m_s"][1] is None
    assert s["first_reached_m_s"][2] == 0.5
    assert len(s["bisection_speeds_m_s"]) == 5 and all(1.0 < v < 2.0
                                                         for v in s["bisection_speeds_m_s"])


# ------------------------------------------------------------------ the UR5 runs (slow)
@pytest.fixture(scope="module")
def example(tmp_path_factory):
    path = _robot(ex3.UR5_URDF)
    out = tmp_path_factory.mktemp("example3")
    pending = ex3.start(None)
    nums, files = ex3.finish(pending, out)
    runs = {k: f.result() for k, f in pending["futures"].items()}
    return path, nums, files, runs


def _joint_rnea(path, params):
    model = assembled(params, path, ex3.UR5_ARM["locked"], ex3.UR5_ARM["mount_rpy"])
    return model, model.createData()


@pytest.mark.slow
def test_the_limits_are_the_urdfs_effort_attributes(example):
    path, nums, _, _ = example
    root = ET.parse(path).getroot()
    effort = {j.get("name"): float(j.find("limit").get("effort"))
              for j in root.iter("joint") if j.find("limit") is not None}
    assert nums["arm"]["effort_limits_n_m"] == [effort[n] for n in ex3.UR5_ARM["joints"]]
    assert nums["arm"]["joints"] == list(ex3.UR5_ARM["joints"])
    # the section's "why the limits are far": tool0 from the shoulder_lift axis at t = 0 is
    # the line's point (X = x = 0, Y = LINE_Y) minus the mount (c, e) and the URDF's shoulder
    # height (shoulder_pan_joint's origin z, along {B}'s Y after the roll -pi/2), y = psi = 0
    pan = next(j for j in root.iter("joint") if j.get("name") == "shoulder_pan_joint")
    lift = next(j for j in root.iter("joint") if j.get("name") == "shoulder_lift_joint")
    height = float(pan.find("origin").get("xyz").split()[2])
    assert float(lift.find("origin").get("xyz").split()[2]) == 0.0
    p = ex3.field_params()
    assert np.allclose(nums["wrist_distal"]["shoulder_to_tool_m"],
                       (-p.c, ex3.LINE_Y - p.e - height), rtol=0, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["servo", "controller"])
def test_the_torques_and_their_peaks_are_rnea_of_an_assembled_model(example, kind):
    path, nums, _, runs = example
    limits = np.array(nums["arm"]["effort_limits_n_m"])
    for rn in ex3.ROADS:
        r = runs[(kind, rn, ex3.SPEED)]
        model, data = _joint_rnea(path, r.params)
        tau = np.array([pin.rnea(model, data, q, qd, qdd)[3:]
                        for q, qd, qdd in zip(r.q, r.qd, r.qdd)])
        run_tau = np.column_stack([r.tau1, r.tau2, r.arm.tau3])
        assert np.max(np.abs(tau - run_tau)) < TIGHT * np.max(limits)
        w = r.t >= ex3.TRANSIENT - 1e-12
        peak = np.max(np.abs(tau[w]), axis=0)
        got = nums[kind][rn]
        assert np.allclose(got["peak_torque_n_m"], peak, rtol=0, atol=TIGHT * limits.max())
        assert np.allclose(got["peak_ratio"], peak / limits, rtol=0, atol=TIGHT)
        assert np.allclose(got["torque_t0_n_m"], tau[0], rtol=0, atol=TIGHT * limits.max())
        assert all(0 < q < 1 for q in got["peak_ratio"][:2])  # within the limits


@pytest.mark.slow
def test_the_tray_is_level_in_the_servo_runs_and_not_exactly_under_control(example):
    path, nums, _, runs = example
    full = pin.buildModelFromUrdf(str(path))
    data = full.createData()
    fid = full.getFrameId("tool0")
    mount = pin.rpy.rpyToMatrix(*ex3.UR5_ARM["mount_rpy"])
    idx = {n: full.joints[full.getJointId(n)].idx_q for n in ex3.UR5_ARM["joints"]}

    def y_axis(q):
        qa = pin.neutral(full)  # the locked joints at 0
        for k, n in enumerate(ex3.UR5_ARM["joints"]):
            qa[idx[n]] = q[3 + k]
        pin.framesForwardKinematics(full, data, qa)
        return (pin.rpy.rpyToMatrix(0.0, 0.0, q[2]) @ mount @ data.oMf[fid].rotation)[:, 1]

    def tilt(q):  # tool0's y-axis from +Y, counter-clockwise about Z [rad]
        y = y_axis(q)
        assert abs(y[2]) < TIGHT  # in the plane
        return math.atan2(-y[0], y[1])

    for rn in ex3.ROADS:
        servo, ctl = runs[("servo", rn, ex3.SPEED)], runs[("controller", rn, ex3.SPEED)]
        for q in servo.q[::10]:
            assert np.max(np.abs(y_axis(q) - (0.0, 1.0, 0.0))) < TIGHT
        assert nums["servo"][rn]["tool_angle_error_max_rad"] < TIGHT
        tilts = np.array([tilt(q) for q in ctl.q])
        assert np.max(np.abs(tilts - ctl.arm.tool_angle_error)) < TIGHT
        err = nums["controller"][rn]["tool_angle_error_max_rad"]
        assert math.isclose(err, np.max(np.abs(tilts)), rel_tol=0, abs_tol=TIGHT)
        assert 1e-6 < err < 1e-2  # the kinematic base does not see the vehicle's motion
    assert math.isclose(nums["task"]["tool_angle_rad"] % (2 * math.pi), math.pi, abs_tol=1e-9)


@pytest.mark.slow
def test_the_wheel_loads_are_the_closed_form(example):
    """Harmonic road, servo at 0.5 m/s (no lift-off): N_i = preload share of m_B g + the
    small-angle spring-damper force on U = U0 sin(2 pi X / lambda)."""
    _, nums, _, runs = example
    r = runs[("servo", "harmonic", ex3.SPEED)]
    p = r.params
    U0, lam = ex3.HARMONIC["U0"], ex3.HARMONIC["wavelength"]
    x, y, psi = r.q[:, 0], r.q[:, 1], r.q[:, 2]
    dy, dpsi = r.qd[:, 1], r.qd[:, 2]
    loads = []
    for X, k, c, share, arm in ((x - p.b, p.k1, p.c1, (p.a - p.b) / p.a, p.b),
                                (x + p.a - p.b, p.k2, p.c2, p.b / p.a, -(p.a - p.b))):
        U = U0 * np.sin(2 * np.pi * X / lam)
        dU = U0 * 2 * np.pi / lam * p.v * np.cos(2 * np.pi * X / lam)
        loads.append(p.m_B * p.g * share + k * (U - y + arm * psi) + c * (dU - dy + arm * dpsi))
    got = nums["servo"]["harmonic"]["lift_off"]
    assert np.allclose(got["min_wheel_load_n"], [np.min(n) for n in loads], rtol=1e-9)
    assert min(got["min_wheel_load_n"]) > 0 and got["count"] == 0
    assert got["airborne_time_s"] == [0.0, 0.0]


@pytest.mark.slow
def test_the_speed_sweep_and_the_figures(example):
    _, nums, files, runs = example
    for rn in ex3.ROADS:
        s = nums["speed_sweep"][rn]
        assert s["speeds_m_s"] == list(ex3.SWEEP_SPEEDS[rn])
        for v, ratio, lo in zip(s["speeds_m_s"], s["peak_ratio"], s["lift_off"]):
            if v == ex3.SPEED:
                assert ratio == nums["servo"][rn]["peak_ratio"]
            events = [e for e in runs[("servo", rn, v)].contact.events if e[2] == "lift-off"]
            assert lo["count"] == len(events)
        for j in range(3):  # a limit the grid never reaches has no bracket
            reached = any(r[j] >= 1 for r in s["peak_ratio"])
            assert (s["first_reached_m_s"][j] is None) == (not reached)
    assert set(files) == {ex3.TORQUE_FIGURE, ex3.SPEED_FIGURE}
    assert all(p.stat().st_size > 10_000 for p in files.values())


@pytest.mark.slow
def test_the_section_says_what_the_numbers_say(example):
    _, nums, _, _ = example
    text = "\n".join(ex3.section({"example3": nums}))
    for needle in ("roll", "yaw", "joint flexibility", "rigid", "150 N m", "28 N m",
                   "ISO 8608 class C", "not reached up to", ex3.TORQUE_FIGURE,
                   ex3.SPEED_FIGURE):
        assert needle in text, needle
    rows = [ln for ln in text.splitlines() if ln.startswith("| ISO") or ln.startswith("| harm")]
    assert len(rows) == 4


@pytest.mark.slow
def test_reproduce_with_and_without_example_robot_data(monkeypatch, tmp_path):
    """A quick reproduce (the settings of test_report) with example-robot-data, and its
    report rewritten from its own numbers with Example 3 unavailable: the section is one line
    naming pip install 'pinmm[robots]', every other line of the report is the same; and a
    reproduce in a process without example-robot-data says so and writes no Example 3
    figure."""
    _robot(ex3.UR5_URDF)
    from test_report import CONTROL_T_END, DESIGN_GRID, ROAD_SPEEDS, SPEEDS, TABLE_SPEEDS

    from pinmm.apps import report
    from pinmm.params import Params

    kw = dict(speeds=SPEEDS, progress=False, html=False, lift_off_speeds=ROAD_SPEEDS,
              table_speeds=TABLE_SPEEDS, control_t_end=CONTROL_T_END, design=DESIGN_GRID,
              executor="serial")
    res = report.reproduce(tmp_path / "with", **kw)
    text = res.report.read_text()
    title = f"## {ex3.EXAMPLE3_SECTION}"
    assert title in text and {ex3.TORQUE_FIGURE, ex3.SPEED_FIGURE} <= set(res.files)
    assert res.numbers["example3"]["available"] is True
    import json
    assert json.loads((tmp_path / "with" / "numbers.json").read_text())["example3"][
        "speed_sweep"]["harmonic"]["speeds_m_s"] == list(ex3.SWEEP_SPEEDS["harmonic"])

    # the same numbers with Example 3 unavailable: only the section's body changes
    other = tmp_path / "other.md"
    numbers = dict(res.numbers, example3={"available": False, "reason": "absent"})
    files = {k: v for k, v in res.files.items() if k not in (ex3.TORQUE_FIGURE,
                                                            ex3.SPEED_FIGURE)}
    report_markdown.write_report(other, Params(), numbers, res.claims, res.notes, res.timings,
                                 SPEEDS, files, None if "linear_with" in res.sweeps else
                                 "linear unavailable")
    a, b = text.split(title), other.read_text().split(title)
    assert a[0] == b[0]
    rest_a, rest_b = a[1].split("\n## ", 1), b[1].split("\n## ", 1)
    assert "pinmm[robots]" in rest_b[0] and len(rest_b[0].strip().splitlines()) == 1
    assert rest_a[1].replace(f"- `{ex3.TORQUE_FIGURE}`\n", "").replace(
        f"- `{ex3.SPEED_FIGURE}`\n", "") == rest_b[1]

    # a process without example-robot-data
    _absent(monkeypatch)
    try:
        res2 = report.reproduce(tmp_path / "without", **kw)
    finally:
        ex3.ur5_arm.cache_clear()
    text2 = res2.report.read_text()
    body = text2.split(title)[1].split("\n## ", 1)[0]
    assert "`pip install 'pinmm[robots]'`" in body and len(body.strip().splitlines()) == 1
    assert res2.numbers["example3"]["available"] is False
    assert not {ex3.TORQUE_FIGURE, ex3.SPEED_FIGURE} & set(res2.files)
    assert not (tmp_path / "without" / ex3.TORQUE_FIGURE).exists()



@pytest.mark.slow
def test_on_a_pool_the_bisection_and_figures_are_those_made_here(tmp_path):
    """finish() with a pool (the report's path: the bisection's runs and the two figures made
    on it, the roads' bisections at once) gives the numbers and the figures (pixel for pixel)
    of finish() in this process. Limits at 8 % of the URDF's make the shoulder's peak cross its
    limit between the grid's first two speeds on both roads (its peaks are 7.6-9.6 % of the
    URDF's limit), so that both roads are bisected."""
    from concurrent.futures import ThreadPoolExecutor

    from PIL import Image

    _robot(ex3.UR5_URDF)
    pending = ex3.start(None)
    pending = dict(pending, limits=tuple(0.08 * x for x in pending["limits"]))
    for name in ("here", "pool"):
        (tmp_path / name).mkdir()
    here, files_here = ex3.finish(pending, tmp_path / "here")
    with ThreadPoolExecutor(max_workers=2) as pool:
        there, files_there = ex3.finish(pending, tmp_path / "pool", pool)
    assert all(here["speed_sweep"][rn]["bisection_speeds_m_s"] for rn in ex3.ROADS)
    assert there == here
    assert sorted(files_there) == sorted(files_here) == sorted((ex3.TORQUE_FIGURE,
                                                                ex3.SPEED_FIGURE))
    for name in files_here:
        assert np.array_equal(np.asarray(Image.open(files_here[name])),
                              np.asarray(Image.open(files_there[name])))
