"""linearize / modes / the closed loop / to_control for real arms from a URDF (n = 2 and 3
joints, MODEL.md "Real arms from a URDF"), against things the linearisation does not compute:

* A against central finite differences of the nonlinear servo right-hand side
  (:meth:`ServoProblem.evaluate` on a flat road, built here) at the operating point, which is
  checked to be a true equilibrium of that right-hand side (residual near machine precision)
  with the end effector on its line and the tool angle at phi_d
  (``MobileManipulator.end_effector`` / ``tool_angle``);
* the modes' eigenvalues against ``np.linalg.eig`` of A; the vehicle-alone model against
  :func:`pinmm.linear.vehicle_alone_matrices`;
* a short nonlinear run (:func:`pinmm.simulate`) from a small perturbation against the linear
  response expm(A t) dx0: the difference scales as the perturbation squared (two amplitudes);
* the closed loop under coupled computed torque: the servo modes and the roots of
  s^2 + kd_i s + kp_i of each joint (MODEL.md: the joint error obeys e'' + kd e' + kp e = 0);
* the paper's arm through ``Arm.from_urdf`` against the built-in model's linear model (1e-12);
* ``to_control``: python-control's poles and frequency response against numpy's.
The UR5 (example-robot-data) runs in the slow tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import pinmm
from pinmm import Arm, InputError, MobileManipulator, NotSupportedError, StraightLine
from pinmm.control import ComputedTorque
from pinmm.formulations.servo import ServoProblem
from pinmm.linear import linearize_closed_loop, output_names, vehicle_alone_matrices
from pinmm.linear.modes import servo_mass_matrix
from pinmm.road import FlatRoad

from test_arm import ARM2R_ARGS, ARM3R, ARM3R_ARGS, FIELD, UR5, _robot, paper_arm_urdf, wrap

#: the field vehicle at the speed of Example 3
SPEED = FIELD.replace(v=0.5, v_f=0.5)
#: the test arm's task: a level tray (tool angle 0) on the line Y = 1.0 m
TRAY = StraightLine(0.0, 1.0, tool_angle=0.0)
#: the central-difference step in the state's units [m, rad, m/s, rad/s]: truncation
#: ~ h^2 |A'''| and rounding ~ eps |f| / h are both below 1e-9 relative there
STEP = 1e-5


def rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(1e-300, np.max(np.abs(b))))


@pytest.fixture(scope="module")
def mm3():
    return MobileManipulator(SPEED, arm=Arm.from_urdf(ARM3R, **ARM3R_ARGS))


@pytest.fixture(scope="module")
def mm2():
    return MobileManipulator(SPEED, arm=Arm.from_urdf(ARM3R, **ARM2R_ARGS))


@pytest.fixture(scope="module")
def lm3(mm3):
    return pinmm.linearize(TRAY, model=mm3)


@pytest.fixture(scope="module")
def lm2(mm2):
    return pinmm.linearize(StraightLine(0.0, 1.0), model=mm2)


def _flat_problem(mm, task, interaction=True):
    """The nonlinear servo right-hand side on a flat road, assembled here."""
    return ServoProblem(mm.with_road(FlatRoad()), task.resolved(mm.params), interaction)


def _fd_state_matrix(prob, x0, h=STEP):
    """d(y, psi, dy, dpsi)/dt by central differences of prob.evaluate about x0 (4,)."""
    A = np.empty((4, 4))
    for j in range(4):
        e = np.zeros(7)
        e[j] = h
        s = np.concatenate([x0, np.zeros(3)])
        A[:, j] = (prob.evaluate(0.0, s + e)[:4] - prob.evaluate(0.0, s - e)[:4]) / (2 * h)
    return A


def _check_equilibrium(mm, lm, task):
    """The operating point: a zero of the nonlinear right-hand side, the arm on its task."""
    prob = _flat_problem(mm, task, lm.interaction)
    q = lm.operating_point["q"]
    x0 = np.array([q[1], q[2], 0.0, 0.0])
    ds, st = prob.evaluate(0.0, np.concatenate([x0, np.zeros(3)]), full=True)
    assert np.max(np.abs(ds[:4])) < 1e-12           # [m/s, rad/s, m/s^2, rad/s^2]
    assert np.max(np.abs(st.qd[1:])) < 1e-12        # the arm at rest
    assert np.max(np.abs(st.q - q)) == 0.0
    assert np.max(np.abs(mm.end_effector(q) - np.array([0.0, task.beta]))) < 1e-12
    if mm.nv == 6:  # phi_d: the task's, or phi_0 of the chain (the arm at zero angles)
        phi_d = task.tool_angle if task.tool_angle is not None else mm.chain.require_tool_angle()
        assert abs(wrap(mm.tool_angle(q) - phi_d)) < 1e-12
    return prob, x0


# ------------------------------------------------------------------ the 3R arm, n = 3 and 2
@pytest.mark.parametrize("which", ["3", "2"])
def test_a_against_finite_differences_of_the_nonlinear_servo(which, mm3, mm2, lm3, lm2):
    mm, lm, task = (mm3, lm3, TRAY) if which == "3" else (mm2, lm2, StraightLine(0.0, 1.0))
    prob, x0 = _check_equilibrium(mm, lm, task)
    A = _fd_state_matrix(prob, x0)
    assert rel(lm.A, A) < 1e-8  # measured 4e-10 (n = 3), the step's truncation error
    assert lm.operating_point["residual"] < 1e-13
    assert lm.ee_residual < 1e-14  # the end-effector / tool-angle rows of C, D: J_b + J_a K


def test_the_outputs_against_finite_differences_of_the_nonlinear_model(lm3):
    """B, C, D against central differences of LinearModel.nonlinear (ServoProblem.evaluate
    with imposed road inputs); the n = 3 outputs include theta3, tau3 and the tool-angle
    error."""
    assert lm3.output_names == output_names(3) and lm3.C.shape == (13, 4)
    assert lm3.K.shape == (3, 2) and lm3.operating_point["tau"].shape == (3,)
    h = 1e-6
    B, C, D = np.empty((4, 4)), np.empty((13, 4)), np.empty((13, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        (xp, yp), (xm, ym) = lm3.nonlinear(e), lm3.nonlinear(-e)
        C[:, j] = (yp - ym) / (2 * h)
        (xp, yp), (xm, ym) = lm3.nonlinear(du=e), lm3.nonlinear(du=-e)
        B[:, j], D[:, j] = (xp - xm) / (2 * h), (yp - ym) / (2 * h)
    assert rel(lm3.B, B) < 1e-8 and rel(lm3.C, C) < 1e-8 and rel(lm3.D, D) < 1e-8
    # per row: the joint angles and torques to 1e-7 of their size (or of 1 rad, 1 N m per unit:
    # the rounding of the differences, eps |tau*| / h, is 1e-10 N m)
    for i, name in enumerate(lm3.output_names[2:8], start=2):
        scale = max(np.max(np.abs(C[i])), np.max(np.abs(D[i])), 1.0)
        assert np.max(np.abs(lm3.C[i] - C[i])) < 1e-7 * scale, name
        assert np.max(np.abs(lm3.D[i] - D[i])) < 1e-7 * scale, name
    # the tool frame is held in uniform translation (point on the line, angle fixed), so the
    # wrist's subtree does not accelerate: tau3 is its weight's moment alone, constant
    i3 = lm3.output_index("tau3")
    assert np.max(np.abs(lm3.C[i3])) < 1e-12 and np.max(np.abs(lm3.D[i3])) < 1e-12


def test_the_vehicle_alone_model_of_an_arm_is_the_vehicle_alone(mm3):
    lm = pinmm.linearize(TRAY, model=mm3, interaction=False)
    A, B = vehicle_alone_matrices(SPEED, psi=lm.operating_point["q"][2])
    assert rel(lm.A, A) < 1e-13 and rel(lm.B, B) < 1e-13
    prob, x0 = _check_equilibrium(mm3, lm, TRAY)
    assert rel(lm.A, _fd_state_matrix(prob, x0)) < 1e-8


def test_the_modes_are_the_eigenvalues_of_a(mm3, lm3):
    m = pinmm.modes(TRAY, model=mm3)
    lam = np.linalg.eig(lm3.A)[0]
    assert rel(np.sort_complex(m.eigenvalues.ravel()), np.sort_complex(lam)) < 1e-13
    top = np.sort_complex(lam[lam.imag > 0])
    assert rel(np.sort(m.natural_frequencies), np.sort(np.abs(top) / (2 * math.pi))) < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("amplitude", [1e-3])
def test_a_short_nonlinear_run_agrees_to_second_order(mm3, lm3, amplitude):
    """simulate from x* + a dx0 on a flat road, against x* + expm(A t) a dx0: the difference
    is O(a^2) (its ratio for a and 2 a is 4)."""
    q = lm3.operating_point["q"]
    dx0 = np.array([1.0, 0.5, 0.0, 0.0])  # [m, rad] per unit amplitude (1 mm, 0.5 mrad)
    t = np.linspace(0.0, 0.5, 51)
    flat = mm3.with_road(FlatRoad())
    errors, sizes = [], []
    for a in (amplitude, 2 * amplitude):
        y0 = np.array([q[1], q[2], 0.0, 0.0]) + a * dx0
        res = pinmm.simulate(TRAY, t_end=float(t[-1]), dt=float(t[1]), model=flat, y0=y0,
                             rtol=1e-12, atol=1e-14, progress=False)
        assert res.status == "finished"
        lin = np.array([expm(lm3.A * ti) @ (a * dx0) for ti in t])
        nonlin = np.column_stack([res.q[:, 1] - q[1], res.q[:, 2] - q[2],
                                  res.qd[:, 1], res.qd[:, 2]])
        errors.append(np.max(np.abs(nonlin - lin), axis=0))
        sizes.append(np.max(np.abs(lin), axis=0))
    ratio = errors[1] / errors[0]
    assert np.all((3.6 < ratio) & (ratio < 4.4)), ratio          # second order
    assert np.all(errors[0] < 1e-2 * sizes[0])                   # and small


def test_the_closed_loop_under_coupled_computed_torque(mm3, lm3):
    """MODEL.md: under coupled computed torque the joint error obeys e'' + kd e' + kp e = 0,
    so the closed loop's modes are the servo modes and the roots of s^2 + kd_i s + kp_i."""
    kp, kd = (400.0, 300.0, 200.0), (50.0, 45.0, 35.0)
    cl = linearize_closed_loop(ComputedTorque(kp, kd), TRAY, model=mm3)
    assert cl.state_names == ("y", "psi", "theta1", "theta2", "theta3", "dy", "dpsi",
                              "dtheta1", "dtheta2", "dtheta3")
    assert cl.A.shape == (10, 10) and cl.operating_point["residual"] < 1e-12
    assert np.max(np.abs(cl.operating_point["joint_error"])) < 1e-12
    expected = np.concatenate([lm3.eigenvalues] + [np.roots([1.0, d, p]) for p, d in
                                                    zip(kp, kd)])
    got = np.sort_complex(cl.eigenvalues)
    # measured 2.5e-11: the closed loop's A is a Richardson-extrapolated central difference
    assert rel(got, np.sort_complex(expected)) < 1e-8
    m = pinmm.modes(TRAY, model=mm3, controller=ComputedTorque(kp, kd))
    assert rel(np.sort_complex(m.eigenvalues.ravel()), got) < 1e-13
    assert m.coordinates == ("heave", "pitch", "theta1", "theta2", "theta3")


def test_to_control_of_an_arm(lm3):
    control = pytest.importorskip("control")
    ss = lm3.to_control()
    assert list(ss.output_labels) == list(output_names(3))
    assert list(ss.state_labels) == ["y", "psi", "dy", "dpsi"]
    assert rel(np.sort_complex(control.poles(ss)), np.sort_complex(np.linalg.eig(lm3.A)[0])) \
        < 1e-13
    w = np.array([0.5, 3.0, 20.0])
    G = np.array([lm3.C @ np.linalg.solve(1j * wi * np.eye(4) - lm3.A, lm3.B) + lm3.D
                  for wi in w])
    cl = linearize_closed_loop(ComputedTorque(400, 40), TRAY,
                               model=MobileManipulator(SPEED, arm=lm3.arm))
    assert list(control.ss(cl.to_control()).state_labels) == list(cl.state_names)
    resp = ss.frequency_response(w)
    H = np.moveaxis(np.asarray(resp.complex), -1, 0)
    assert np.max(np.abs(H - G)) < 1e-10 * np.max(np.abs(G))


def test_frequency_response_of_an_arm(mm3, lm3):
    fr = pinmm.frequency_response([0.3, 0.7], TRAY, model=mm3)
    assert set(fr.amplitudes) >= {"theta3", "tau3", "tool_angle_error"}
    again = pinmm.frequency_response([0.3, 0.7], TRAY, params=SPEED, linear_model=lm3)
    for k, v in fr.amplitudes.items():
        assert np.array_equal(v, again.amplitudes[k]), k
    assert np.max(fr.amplitudes["tool_angle_error"]) < 1e-14 * np.max(fr.amplitudes["psi"])
    # another speed rebuilds the model there: the linear model does not depend on v
    other = pinmm.frequency_response([0.3, 0.7], TRAY.with_speed(0.3),
                                     SPEED.replace(v=0.3, v_f=0.3), model=mm3)
    assert rel(other.amplitudes["theta3"], fr.amplitudes["theta3"]) < 1e-9


def test_a_saved_arm_model_round_trips_and_says_what_it_cannot_do(lm3):
    back = pinmm.linear.LinearModel.from_dict(lm3.to_dict())
    for name in "ABCDK":
        assert np.array_equal(getattr(back, name), getattr(lm3, name)), name
    assert back.output_names == lm3.output_names and back.joint_count == 3
    with pytest.raises(NotSupportedError, match="issue 19"):
        back.nonlinear()
    with pytest.raises(NotSupportedError, match=r"servo_mass_matrix .* \(issue 19\)"):
        servo_mass_matrix(back)
    # saved again, the file still names the arm (a 2-joint URDF arm is known by it alone)
    again = pinmm.linear.LinearModel.from_dict(back.to_dict())
    assert again.to_dict()["arm"] == back.to_dict()["arm"] == repr(lm3.arm) is not None
    assert again.urdf_arm


def test_a_model_with_other_params_is_refused(mm3):
    with pytest.raises(InputError, match="model.params differ from params"):
        pinmm.linearize(TRAY, SPEED.replace(m_B=61.0), model=mm3)
    with pytest.raises(InputError, match="must be a pinmm.MobileManipulator"):
        pinmm.linearize(TRAY, model="arm.urdf")


# ------------------------------------------------------------------ the paper's arm, twice
def test_the_paper_arm_from_its_urdf_gives_the_built_in_linear_model(tmp_path):
    p = pinmm.Params()
    path = paper_arm_urdf(p, tmp_path / "arm.urdf")
    arm = Arm.from_urdf(path, joints=("theta1", "theta2"), end_effector="end_effector")
    mm = MobileManipulator(p, arm=arm)
    for kw in ({}, {"interaction": False}, {"elbow": -1}):
        a = pinmm.linearize(pinmm.example_task(1), model=mm, **kw)
        b = pinmm.linearize(pinmm.example_task(1), **kw)
        for name in "ABCDK":
            assert rel(getattr(a, name), getattr(b, name)) < 1e-12, (kw, name)
        assert rel(a.operating_point["q"], b.operating_point["q"]) < 1e-12
        assert rel(a.operating_point["tau"], b.operating_point["tau"]) < 1e-12
        assert a.output_names == b.output_names
    ma, mb = pinmm.modes(pinmm.example_task(1), model=mm), pinmm.modes(pinmm.example_task(1))
    assert rel(ma.eigenvalues, mb.eigenvalues) < 1e-12
    ca = linearize_closed_loop(ComputedTorque(400, 40), model=mm)
    cb = linearize_closed_loop(ComputedTorque(400, 40))
    assert rel(ca.A, cb.A) < 1e-12  # the finite-difference Jacobians of two equal models


# ------------------------------------------------------------------ the UR5 (slow)
@pytest.mark.slow
def test_ur5_linear_model_against_finite_differences():
    path = _robot("ur_description/urdf/ur5_robot.urdf")
    mm = MobileManipulator(FIELD.replace(v=0.5, v_f=0.5), arm=Arm.from_urdf(path, **UR5))
    task = StraightLine(0.0, 0.75)  # the tool angle held at its value at zero angles
    lm = pinmm.linearize(task, model=mm)
    prob, x0 = _check_equilibrium(mm, lm, task)
    assert rel(lm.A, _fd_state_matrix(prob, x0)) < 1e-8
    m = pinmm.modes(task, model=mm)
    assert rel(np.sort_complex(m.eigenvalues.ravel()),
               np.sort_complex(np.linalg.eig(lm.A)[0])) < 1e-13
    assert lm.ee_residual < 1e-13 and lm.output_names == output_names(3)



def test_random_response_of_an_arm(mm3, lm3):
    """The RMS of each output against the quadrature of |G(j omega) u|^2 G_d, assembled here
    from the model's A, B, C, D with numpy on the road's own PSD (coherent wheel inputs a / v
    apart)."""
    road = pinmm.road.ISO8608Road("C", seed=0)
    v = 0.5
    rr = pinmm.linear.random_response([v], TRAY, road, model=mm3)
    assert {"theta3", "tau3", "tool_angle_error", "traction"} <= set(rr.names)
    n = np.geomspace(*road.band, 20001)           # [cycles/m]
    f = v * n
    w = 2 * np.pi * f
    p = SPEED
    # the road U(X) under the wheels at X = v t - b and v t + a - b: phases omega x / v
    e = np.exp(1j * w * np.array([[-p.b], [p.a - p.b]]) / v).T       # (P, 2)
    u = np.concatenate([e, 1j * w[:, None] * e], axis=1)            # (P, 4)
    Y = np.array([lm3.C @ np.linalg.solve(1j * wi * np.eye(4) - lm3.A, lm3.B @ ui) +
                  lm3.D @ ui for wi, ui in zip(w, u)])
    G = road.psd(n)                               # [m^3]: per cycle/m
    for name in ("y", "psi", "theta3", "tau1", "N1"):
        i = lm3.output_index(name)
        var = np.trapezoid(np.abs(Y[:, i]) ** 2 * G, n)
        # measured 6e-8 at most: the trapezoid rule on 20001 nodes
        assert rr.rms[name][0] == pytest.approx(math.sqrt(var), rel=1e-6), name
    with pytest.raises(NotSupportedError, match="issue 19"):
        pinmm.linear.RandomResponse.from_dict(rr.to_dict())


def test_an_arm_models_files_round_trip(mm3, lm3, tmp_path):
    """CSV (the matrices) and JSON (with the operating point) of the 3-joint linear model and
    closed loop read back to the same numbers."""
    back = pinmm.linear.LinearModel.from_csv(lm3.to_csv(tmp_path / "lm.csv"))
    for name in "ABCD":
        assert np.array_equal(getattr(back, name), getattr(lm3, name)), name
    assert back.output_names == output_names(3) and back.K.shape == (3, 2)
    cl = linearize_closed_loop(ComputedTorque(400, 40), TRAY, model=mm3)
    for again in (pinmm.linear.ClosedLoopModel.from_csv(cl.to_csv(tmp_path / "cl.csv")),
                  pinmm.linear.ClosedLoopModel.from_dict(cl.to_dict())):
        assert np.array_equal(again.A, cl.A) and again.state_names == cl.state_names
