"""simulate() for real arms from a URDF (n = 2 and 3 active joints, MODEL.md "Real arms from a
URDF"): the servo constraint and the controllers, against things pinmm's formulations do not
compute.

* the arm part of pinmm's own URDF through ``Arm.from_urdf`` against the built-in model's runs
  (servo 10 s, controllers);
* the servo system of a 3-joint arm against a dense solve assembled here from the model's
  public methods (M, h, Q, the end-effector Jacobian and acceleration, the tool angle's
  Jacobian row by finite differences of ``MobileManipulator.tool_angle``);
* the end effector on its line and the tool angle at phi_d checked sample by sample with
  ``MobileManipulator.end_effector`` / ``tool_angle``; the work-energy balance;
* the controllers' torques against Pinocchio's RNEA at the reference, the desired joint motion
  against a dense solve of J qd = v_des;
* every new error message.
The UR5 (example-robot-data) runs in the slow tests."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm import Arm, InputError, MobileManipulator, Params, StraightLine
from pinmm.control import ComputedTorque, PDGravity
from pinmm.formulations.forward import ForwardProblem
from pinmm.formulations.servo import ServoProblem

from test_arm import ARM2R_ARGS, ARM3R, ARM3R_ARGS, FIELD, UR5, _robot, paper_arm_urdf, wrap

#: The test arm's task: a level tray (tool angle 0) on the line Y = 1.0 m.
TRAY = StraightLine(0.0, 1.0, tool_angle=0.0)
#: the field vehicle at the speed of Example 3
SPEED = FIELD.replace(v=0.5, v_f=0.5)


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


@pytest.fixture(scope="module")
def mm3():
    return MobileManipulator(SPEED, arm=Arm.from_urdf(ARM3R, **ARM3R_ARGS), deflection="exact")


@pytest.fixture(scope="module")
def mm2():
    return MobileManipulator(SPEED, arm=Arm.from_urdf(ARM3R, **ARM2R_ARGS), deflection="exact")


@pytest.fixture(scope="module")
def paper_pair(tmp_path_factory):
    """(the paper's arm from its URDF, the built-in model), Table I."""
    path = paper_arm_urdf(Params(), tmp_path_factory.mktemp("paper") / "arm.urdf")
    arm = Arm.from_urdf(path, joints=("theta1", "theta2"), end_effector="end_effector")
    return MobileManipulator(Params(), arm=arm), MobileManipulator(Params())


# ------------------------------------------------------------------ the paper's arm, twice
FIELDS = ("q", "qd", "qdd", "tau1", "tau2", "traction", "fx", "fy", "wheel_loads", "ee",
          "energy", "work")


def _same_run(a, b, tol):
    assert a.status == b.status == "finished" and a.t.size == b.t.size
    for name in FIELDS:
        assert rel(getattr(a, name), getattr(b, name)) < tol, name


def test_the_paper_arm_from_its_urdf_reproduces_the_built_in_servo_run(paper_pair):
    mm, ref = paper_pair
    task = pinmm.example_task(1)
    a = pinmm.simulate(task, t_end=10.0, model=mm, progress=False)
    b = pinmm.simulate(task, t_end=10.0, model=ref, progress=False)
    _same_run(a, b, 1e-12)
    assert rel(a.servo.margin, b.servo.margin) < 1e-12
    assert rel(a.contact.wheel_heights, b.contact.wheel_heights) < 1e-12
    assert a.arm is None and a.q.shape == (1001, 5)


@pytest.mark.parametrize("controller, limits", [
    (ComputedTorque(400, 40, base="kinematic"), None),
    (PDGravity(400, 40), (12.0, 8.5)),  # tau2 clipped in about 16 % of the samples
    (ComputedTorque(400, 40), None)])
def test_the_paper_arm_from_its_urdf_reproduces_the_built_in_controller_runs(
        paper_pair, controller, limits):
    mm, ref = paper_pair
    task = pinmm.example_task(1)
    kw = dict(t_end=3.0, controller=controller, torque_limits=limits, progress=False)
    a = pinmm.simulate(task, model=mm, **kw)
    b = pinmm.simulate(task, model=ref, **kw)
    _same_run(a, b, 1e-12)
    assert rel(a.controller.tau_commanded, b.controller.tau_commanded) < 1e-12
    assert np.array_equal(a.controller.saturated, b.controller.saturated)
    if limits is not None:
        assert a.controller.saturated.any()


# ------------------------------------------------------------------ independent checks, n = 3
def _tool_row(mm, q, h=1e-3):
    """d(tool angle)/dq by central differences of MobileManipulator.tool_angle (the angle is
    affine in q for parallel axes: the differences are exact up to rounding)."""
    row = np.empty(q.size)
    for j in range(q.size):
        dq = np.zeros(q.size)
        dq[j] = h
        row[j] = wrap(mm.tool_angle(q + dq) - mm.tool_angle(q - dq)) / (2 * h)
    return row


def _dense_servo(mm, prob, t, y, psi, dy, dpsi):
    """(qdd, tau, f) of the servo system assembled here and solved densely, at the arm pose
    of the formulation (checked here to be on the task)."""
    p = mm.params
    X, Y = prob.task.desired(t)[0]
    th = np.array(prob.arm_pose(t, y, psi))
    q = np.array([p.v * t, y, psi, *th])
    assert np.max(np.abs(mm.end_effector(q) - (X, Y))) < 1e-12
    assert abs(wrap(mm.tool_angle(q) - prob.task.tool_angle)) < 1e-12
    J = np.vstack([mm.end_effector_jacobian(q), _tool_row(mm, q)])
    _, vel, acc = prob.task.desired(t)
    vdes, ades = np.append(vel, 0.0), np.append(acc, 0.0)
    thd = np.linalg.solve(J[:, 3:], vdes - J[:, :3] @ np.array([p.v, dy, dpsi]))
    qd = np.array([p.v, dy, dpsi, *thd])
    dJqd = np.append(mm.end_effector_acceleration(q, qd, np.zeros(6)), 0.0)
    M, h = mm.mass_matrix(q), mm.bias_forces(q, qd)
    Q = mm.external_generalized_forces(q, qd, t)
    # unknowns [ydd, psidd, th1dd, th2dd, th3dd, tau1, tau2, tau3, f]
    A = np.zeros((9, 9))
    A[:6, :5] = M[:, 1:]
    A[3:6, 5:8] = -np.eye(3)
    A[0, 8], A[2, 8] = -1.0, -p.b * math.sin(psi)  # the traction at the rear axle
    A[6:, :5] = J[:, 1:]
    z = np.linalg.solve(A, np.concatenate([Q - h, ades - dJqd]))
    return q, qd, np.concatenate([[0.0], z[:5]]), z[5:8], z[8]


def test_the_servo_system_of_three_joints_is_a_dense_solve(mm3):
    prob = ServoProblem(mm3, TRAY.resolved(mm3.params), contact="bilateral")
    rng = np.random.default_rng(3)
    for _ in range(8):
        t = rng.uniform(0, 5)
        y, psi, dy, dpsi = rng.uniform(-0.03, 0.03), rng.uniform(-0.1, 0.1), \
            rng.normal(0, 0.2), rng.normal(0, 0.5)
        q, qd, qdd, tau, f = _dense_servo(mm3, prob, t, y, psi, dy, dpsi)
        _, st = prob.evaluate(t, np.array([y, psi, dy, dpsi, 0, 0, 0]), full=True)
        assert rel(st.q, q) < 1e-12 and rel(st.qd, qd) < 1e-10
        assert rel(st.qdd, qdd) < 1e-10
        assert rel(st.tau, tau) < 1e-10 and abs(st.f - f) < 1e-10 * max(1.0, abs(f))


def test_the_tool_angle_has_a_constant_jacobian_row(mm3):
    """phi's row of the task Jacobian is [0, 0, 1, s_1, s_2, s_3] (the frame Jacobian's
    angular z in LOCAL_WORLD_ALIGNED) and its dJ/dt qd term is 0: Pinocchio's classical
    angular acceleration with qdd = 0 vanishes."""
    rng = np.random.default_rng(1)
    m, d = mm3.model, mm3.model.createData()
    fid = mm3.frame_id("end_effector")
    for _ in range(5):
        q = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-np.pi, np.pi, 3)])
        qd = rng.normal(0, 2, 6)
        row = _tool_row(mm3, q)
        assert np.max(np.abs(row - [0, 0, 1, *mm3.chain.signs])) < 1e-12
        J = pin.computeFrameJacobian(m, d, q, fid, pin.LOCAL_WORLD_ALIGNED)
        assert np.max(np.abs(J[5] - row)) < 1e-12
        pin.forwardKinematics(m, d, q, qd, np.zeros(6))
        acc = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
        assert abs(acc.angular[2]) < 1e-12


def _held(mm, r, tol_m=1e-9, tol_rad=1e-9):
    """The end effector on its line and the tool angle at phi_d, sample by sample, with the
    model's own kinematics; the result's records agree."""
    task = r.task
    for i in range(0, r.t.size, 7):
        X, Y = task.desired(r.t[i])[0]
        assert np.max(np.abs(mm.end_effector(r.q[i]) - (X, Y))) < tol_m
        if r.arm is not None:
            assert abs(wrap(mm.tool_angle(r.q[i]) - r.arm.tool_angle_d)) < tol_rad
            assert abs(r.arm.tool_angle[i] - mm.tool_angle(r.q[i])) < 1e-12
    assert np.max(r.ee_error) < tol_m
    # the joint angles are continuous (the closed form's 2 pi ambiguity resolved)
    assert np.max(np.abs(np.diff(r.q[:, 3:], axis=0))) < 0.5


def _balance(r) -> float:
    return float(np.max(np.abs(r.energy - r.energy[0] - r.work)) / np.ptp(r.work))


@pytest.mark.parametrize("contact", ["unilateral", "bilateral"])
def test_a_three_joint_arm_holds_the_line_and_the_tool_angle(mm3, contact):
    road = pinmm.HarmonicRoad(0.04, 0.5)
    model = mm3.with_road(road)
    r = pinmm.simulate(TRAY, t_end=3.0, model=model, contact=contact, progress=False)
    assert r.status == "finished" and r.q.shape == (301, 6) and r.arm is not None
    assert r.arm.joints == ("shoulder", "elbow", "wrist") and r.arm.tool_angle_d == 0.0
    _held(model, r)
    assert np.max(np.abs(r.arm.tool_angle_error)) < 1e-9
    assert _balance(r) < 1e-8
    # the torques are the arm rows of M qdd + h - Q (the model's inverse dynamics)
    for i in range(0, r.t.size, 50):
        gen = model.inverse_dynamics(r.q[i], r.qd[i], r.qdd[i]) - \
            model.external_generalized_forces(r.q[i], r.qd[i], r.t[i])
        tau = np.array([r.tau1[i], r.tau2[i], r.arm.tau3[i]])
        assert rel(tau, gen[3:]) < 1e-9
    for name in ("theta3", "dtheta3", "ddtheta3", "tau3", "tool_angle_error"):
        assert r.signal(name).shape == (301,) and name in r.table()


def test_a_three_joint_arm_without_interaction_and_its_default_tool_angle(mm3):
    """tool_angle=None is phi_0, the tool angle at zero joint angles with the vehicle level."""
    task = StraightLine(0.0, 1.0)
    r = pinmm.simulate(task, t_end=2.0, model=mm3, interaction=False, progress=False)
    assert r.status == "finished"
    phi0 = mm3.tool_angle(np.zeros(6))
    assert abs(r.arm.tool_angle_d - phi0) < 1e-14
    _held(mm3, r)


def test_a_two_joint_arm_holds_the_line(mm2):
    r = pinmm.simulate(StraightLine(0.0, 1.0), t_end=3.0, model=mm2, progress=False)
    assert r.status == "finished" and r.q.shape == (301, 5) and r.arm is None
    _held(mm2, r)
    assert _balance(r) < 1e-8
    with pytest.raises(InputError, match="no 'theta3'.*2 joints"):
        r.signal("theta3")


# ------------------------------------------------------------------ controllers, n = 3
def test_the_desired_joint_motion_and_the_controllers_at_the_reference(mm3):
    """theta_d, dtheta_d and ddtheta_d0 (a dense solve here) and, on the reference, the
    kinematic computed torque = the arm rows of RNEA(q, qd, [0, 0, 0, ddtheta_d0]) and the
    PD torque = the arm rows of RNEA(q, 0, 0)."""
    p = mm3.params
    task = TRAY.resolved(p)
    ct, pd = ComputedTorque((400, 300, 200), 40, base="kinematic"), PDGravity(400, (40, 30, 20))
    data = mm3.model.createData()
    rng = np.random.default_rng(7)
    for _ in range(5):
        t = rng.uniform(0, 4)
        y, psi, dy, dpsi = rng.uniform(-0.03, 0.03), rng.uniform(-0.1, 0.1), \
            rng.normal(0, 0.2), rng.normal(0, 0.5)
        for controller in (ct, pd):
            prob = ForwardProblem(mm3, task, controller, contact="bilateral")
            th, thd, dd0, D = prob.desired_joints(t, y, psi, dy, dpsi)
            q = np.array([p.v * t, y, psi, *th])
            assert np.max(np.abs(mm3.end_effector(q) - task.desired(t)[0])) < 1e-12
            assert abs(wrap(mm3.tool_angle(q) - 0.0)) < 1e-12
            J = np.vstack([mm3.end_effector_jacobian(q), _tool_row(mm3, q)])
            vdes = np.append(task.desired(t)[1], 0.0)
            ref_thd = np.linalg.solve(J[:, 3:], vdes - J[:, :3] @ (p.v, dy, dpsi))
            assert rel(thd, ref_thd) < 1e-10
            qd = np.array([p.v, dy, dpsi, *thd])
            e = -np.append(mm3.end_effector_acceleration(q, qd, np.zeros(6)), 0.0)
            assert rel(dd0, np.linalg.solve(J[:, 3:], e)) < 1e-10
            assert rel(D, -np.linalg.solve(J[:, 3:], J[:, 1:3])) < 1e-10
            s = np.concatenate([[y, psi], th, [dy, dpsi], thd, np.zeros(3)])
            _, row = prob.evaluate(t, s, full=True)
            tau = row["tau_commanded"]
            if controller is ct:
                ref = pin.rnea(mm3.model, data, q, qd, np.array([0, 0, 0, *dd0]))[3:]
            else:
                ref = pin.rnea(mm3.model, data, q, np.zeros(6), np.zeros(6))[3:]
            assert rel(tau, ref) < 1e-10


def test_computed_torque_tracks_with_three_joints(mm3, tmp_path):
    model = mm3.with_road(pinmm.HarmonicRoad(0.02, 0.5))
    r = pinmm.simulate(TRAY, t_end=4.0, model=model, controller=ComputedTorque(400, 40,
                       base="kinematic"), progress=False)
    assert r.status == "finished" and r.q.shape == (401, 6)
    assert r.controller.tau_commanded.shape == (401, 3) and r.controller.theta_d.shape[1] == 3
    # the vehicle's motion is a disturbance the controller does not know: small errors
    assert np.max(r.ee_error) < 2e-3 and np.max(np.abs(r.arm.tool_angle_error)) < 2e-2
    assert _balance(r) < 1e-7
    # applied = commanded without limits; the third torque is the record's
    assert np.array_equal(r.controller.tau_commanded[:, 2], r.arm.tau3)
    back = pinmm.SimulationResult.from_json(r.to_json(tmp_path / "r.json"))
    assert back.arm == r.arm and back.controller == r.controller
    assert np.array_equal(back.q, r.q) and back.task == r.task
    assert back.inputs["controller"] == r.inputs["controller"]


@pytest.mark.slow
def test_torque_limits_per_joint_and_their_switches(mm3):
    r = pinmm.simulate(TRAY, t_end=2.0, model=mm3, controller=PDGravity(400, 40),
                       torque_limits=(100.0, 100.0, 0.5), locate_switches=True, progress=False)
    assert r.status == "finished"
    tau3 = r.arm.tau3
    assert np.max(np.abs(tau3)) <= 0.5 + 1e-12
    sat = r.controller.saturated
    assert sat[:, 2].any() and not sat[:, :2].any()
    assert np.allclose(np.abs(tau3[sat[:, 2]]), 0.5, rtol=0, atol=1e-12)
    assert all(j == 3 for _, j, _ in r.controller.switches)


# ------------------------------------------------------------------ the messages
def test_a_tool_angle_is_refused_for_two_joints(mm2):
    with pytest.raises(InputError, match=r"tool_angle = 0.1 \[rad\] is invalid for the "
                                         "paper's arm: it has 2 joints"):
        pinmm.simulate(StraightLine(0.0, 1.2, tool_angle=0.1), t_end=0.1, progress=False)
    with pytest.raises(InputError, match=r"tool_angle = 0.1 \[rad\] is invalid for this URDF "
                                         "arm: it has 2 joints"):
        pinmm.simulate(StraightLine(0.0, 1.0, tool_angle=0.1), t_end=0.1, model=mm2,
                       progress=False)
    with pytest.raises(InputError, match="tool_angle must be a finite number, got 'a'"):
        StraightLine(0.0, 1.0, tool_angle="a")


@pytest.mark.parametrize("kw, match", [
    (dict(controller=ComputedTorque((400, 300), 40)),
     r"kp = \[400.0, 300.0\] \[1/s\^2\] has 2 values but the arm has 3 joints"),
    (dict(controller=PDGravity(400, (40, 30))),
     r"kd = \[40.0, 30.0\] \[N m s/rad\] has 2 values but the arm has 3 joints"),
    (dict(controller=PDGravity(400, 40), torque_limits=(10, 10)),
     r"torque_limits = \(10, 10\) \[N m\] is invalid: must be three numbers \(tau1_max, "
     r"tau2_max, tau3_max\)"),
    (dict(controller=lambda t, s: np.zeros(2)),
     r"not three torques \(tau1, tau2, tau3\) \[N m\]"),
])
def test_wrong_counts_for_three_joints(mm3, kw, match):
    with pytest.raises(InputError, match=match):
        pinmm.simulate(TRAY, t_end=0.1, model=mm3, progress=False, **kw)


def test_three_gains_are_refused_for_two_joints():
    with pytest.raises(InputError, match=r"kp = \[1.0, 2.0, 3.0\] \[1/s\^2\] has 3 values but "
                                         "the arm has 2 joints"):
        pinmm.simulate(pinmm.example_task(1), t_end=0.1, progress=False,
                       controller=ComputedTorque((1, 2, 3), 1))


def test_a_controller_that_returns_two_torques_later_stops_the_run(mm3):
    def late(t, state):
        return np.zeros(3) if t < 0.05 else np.zeros(2)
    r = pinmm.simulate(TRAY, t_end=0.2, model=mm3, controller=late, progress=False)
    assert r.status == "controller_error"
    assert "not three torques (tau1, tau2, tau3) [N m]" in r.message


# ------------------------------------------------------------------ the UR5 (slow)
@pytest.fixture(scope="module")
def ur5():
    return Arm.from_urdf(_robot("ur_description/urdf/ur5_robot.urdf"), **UR5)


@pytest.mark.slow
def test_ur5_tray_with_lift_offs_holds_the_tool_angle_and_balances_its_energy(ur5):
    """Example 3's vehicle and task (line Y = 0.75 m, v = v_f = 0.5 m/s, harmonic road of
    wavelength 0.5 m) with U0 = 0.15 m, where the rear wheel lifts off."""
    p = FIELD.replace(v=0.5, v_f=0.5, U0=0.15, wavelength=0.5)
    mm = MobileManipulator(p, arm=ur5, deflection="exact")
    r = pinmm.simulate(StraightLine(0.0, 0.75, tool_angle=0.0), p, t_end=6.0, model=mm,
                       progress=False)
    assert r.status == "finished" and r.lift_off is not None
    assert sum(e[2] == "lift-off" for e in r.contact.events) >= 1
    _held(mm, r)
    assert np.max(np.abs(r.arm.tool_angle_error)) < 1e-9
    assert _balance(r) < 1e-8
    assert r.arm.joints == UR5["joints"]


@pytest.mark.slow
def test_ur5_under_computed_torque(ur5):
    p = FIELD.replace(v=0.5, v_f=0.5, U0=0.02, wavelength=0.5)
    mm = MobileManipulator(p, arm=ur5, deflection="exact")
    r = pinmm.simulate(StraightLine(0.0, 0.75, tool_angle=0.0), p, t_end=4.0, model=mm,
                       controller=ComputedTorque(400, 40, base="kinematic"), progress=False)
    assert r.status == "finished"
    assert np.max(r.ee_error) < 2e-3 and np.max(np.abs(r.arm.tool_angle_error)) < 2e-2
    assert _balance(r) < 1e-7


# ----------------------------------------------------- the SO-101 and the double pendulum (slow)
def _reachable_line(mm) -> float:
    """beta [m] of a level line whose point (0, beta) in {S} is at the middle of the set of
    heights the arm reaches at X = 0 with the vehicle at rest (by the closed-form IK)."""
    from pinmm.kinematics import planar_inverse_kinematics
    phi = mm.chain.tool_angle0 if mm.chain.n == 3 else None
    ok = []
    for beta in np.linspace(-1.0, 1.5, 501):
        try:
            planar_inverse_kinematics(mm, 0.0, 0.0, 0.0, (0.0, beta), 1, phi)
        except pinmm.PinmmError:
            continue
        ok.append(beta)
    assert ok, "no reachable height at X = 0"
    return float(ok[len(ok) // 2])


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["so101", "double_pendulum"])
def test_so101_and_double_pendulum_run_from_their_published_urdfs(robot):
    """The other two arms of the issue run through simulate (servo and a controller) from the
    URDFs of example-robot-data: the end effector on the line (and the SO-101's tool angle)
    held to 1e-9, the work-energy balance to 1e-8 of the work range."""
    from test_arm import aligning_rpy
    if robot == "so101":
        path = _robot("so_arm_description/urdf/so101.urdf")
        locked = {"shoulder_pan": 0.0, "wrist_roll": 0.0, "gripper": 0.0}
        arm = Arm.from_urdf(path, joints=("shoulder_lift", "elbow_flex", "wrist_flex"),
                            end_effector="gripper_frame_link", locked=locked,
                            mount_rpy=aligning_rpy(path, "shoulder_lift", locked))
    else:
        path = _robot("double_pendulum_description/urdf/double_pendulum.urdf")
        arm = Arm.from_urdf(path, joints=("joint1", "joint2"), end_effector="link2",
                            locked={}, mount_rpy=aligning_rpy(path, "joint1", {}),
                            tool_offset=(0.0, 0.0, 0.2))
    p = FIELD.replace(v=0.5, v_f=0.5, U0=0.02, wavelength=0.5)
    mm = MobileManipulator(p, arm=arm)
    task = StraightLine(0.0, _reachable_line(mm))
    r = pinmm.simulate(task, p, t_end=2.0, model=mm, progress=False)
    assert r.status == "finished" and r.q.shape == (201, 3 + arm.n)
    _held(mm, r)
    assert _balance(r) < 1e-8
    assert (r.arm is not None) == (arm.n == 3)
    c = pinmm.simulate(task, p, t_end=1.0, model=mm, progress=False,
                       controller=ComputedTorque(400, 40, base="kinematic"))
    assert c.status == "finished" and np.max(c.ee_error) < 1e-2
    assert _balance(c) < 1e-7
