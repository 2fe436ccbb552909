"""The arm under a controller: forward dynamics (formulations/forward.py) and the controllers
(control.py), against MODEL.md's definitions and the servo formulation."""

from __future__ import annotations

import math
import pickle
import re

import numpy as np
import pytest

import pinmm
from pinmm.control import (ComputedTorque, ControlState, PDGravity, check_torque_limits,
                           controller_from_dict)
from pinmm.errors import InputError, PinmmError, ReachError
from pinmm.formulations.forward import ForwardProblem
from pinmm.simulate import run_forward
from pinmm.system.forces import ForceElement

from conftest import random_params, random_state

T10 = np.arange(1001) * 0.01


class Drag(ForceElement):
    """A user's element with components on every coordinate (to exercise the general path)."""

    name = "drag"

    def generalized_force(self, t, q, qd):
        return np.array([-2.0 * qd[0], -3.0 * qd[1] + 0.5 * math.sin(t), -0.4 * qd[2],
                         -0.3 * qd[3], -0.2 * qd[4] + 0.1])


def zero(t, state):
    return (0.0, 0.0)


def _states(rng, n=20):
    for _ in range(n):
        p = random_params(rng)
        q, qd, _ = random_state(rng)
        yield p, q, qd, rng.normal(0, 20, 2), rng.uniform(0, 10)


# -- the ABA path --------------------------------------------------------------------------
@pytest.mark.parametrize("user", [False, True])
def test_aba_path_equals_direct_solve(rng, user):
    """qdd = ABA(q, qd, tau_0) + f M^-1 e_f with f keeping xdd = 0, against a direct solve
    of the 5x5 system [M[:, 1:], -e_f] [ydd, psidd, theta_dd, f] = Q + S^T tau - h."""
    task = pinmm.example_task(1)
    for p, q, qd, tau, t in _states(rng):
        mm = pinmm.MobileManipulator(p, forces=[Drag()] if user else None)
        prob = ForwardProblem(mm, task, zero)
        Q = mm.forces.generalized_force(t, q, qd, include_weight=False)
        qdd, f = prob.coupled_accelerations(q, qd, Q, tuple(tau))
        qdd_ref, f_ref = prob.direct_accelerations(t, q, qd, tau)
        assert qdd[0] == 0.0
        scale = max(1.0, np.max(np.abs(qdd_ref)))
        assert np.max(np.abs(qdd - qdd_ref)) <= 1e-12 * scale
        assert abs(f - f_ref) <= 1e-12 * max(1.0, abs(f_ref))


def test_forward_then_inverse_dynamics(rng):
    """The accelerations and traction of the ABA path put back into RNEA give the forces:
    M qdd + h - Q - f e_f = [0, 0, 0, tau1, tau2] to 1e-10."""
    task = pinmm.example_task(1)
    for p, q, qd, tau, t in _states(rng):
        mm = pinmm.MobileManipulator(p, forces=[Drag()])
        prob = ForwardProblem(mm, task, zero)
        Q = mm.external_generalized_forces(q, qd, t)
        qdd, f = prob.coupled_accelerations(q, qd, Q, tuple(tau))
        gen = mm.inverse_dynamics(q, qd, qdd) - Q - mm.traction_generalized_force(q, f)
        scale = max(1.0, np.max(np.abs(tau)), abs(f))
        assert np.max(np.abs(gen - np.array([0.0, 0.0, 0.0, *tau]))) <= 1e-10 * scale


def test_rhs_accelerations_are_the_equations_of_motion(table_model):
    """evaluate(): the accelerations of the state derivative solve M qdd + h = Q + f e_f +
    S^T tau with the controller's (clipped) torques."""
    task = pinmm.example_task(2)

    def ctrl(t, s):
        return (3.0 + t, -2.0)

    prob = ForwardProblem(table_model, task, ctrl, torque_limits=(100.0, 1.0))
    s = prob.initial_state(np.array([0.01, -0.02, 0.1, 0.05]))
    s[2:4] += (0.01, -0.02)
    s[6:8] += (0.3, -0.1)
    ds, row = prob.evaluate(0.7, s, full=True)
    q, qd = row["q"], row["qd"]
    assert row["tau"].tolist() == [3.7, -1.0] and row["saturated"].tolist() == [0.0, 1.0]
    qdd_ref, f_ref = prob.direct_accelerations(0.7, q, qd, (3.7, -1.0))
    assert np.max(np.abs(ds[4:8] - qdd_ref[1:])) <= 1e-12 * max(1.0, np.abs(qdd_ref).max())
    assert abs(row["f"] - f_ref) <= 1e-12 * max(1.0, abs(f_ref))
    np.testing.assert_array_equal(ds[:4], s[4:8])


# -- the controllers' laws ----------------------------------------------------------------
def _state_at(prob, t, s):
    """The ControlState the controller sees at (t, s)."""
    seen = []
    ctrl = prob.controller

    def spy(tt, st):
        seen.append(st)
        return ctrl(tt, st)

    prob.controller = spy
    try:
        prob.evaluate(t, s)
    finally:
        prob.controller = ctrl
    return seen[0]


def _perturbed(prob, y0=(0.01, 0.02, -0.1, 0.2)):
    s = prob.initial_state(np.array(y0))
    s[2:4] += (0.02, -0.03)
    s[6:8] += (0.2, 0.1)
    return s


def test_desired_joint_motion_definition(table_model):
    """theta_d is the IK at the measured pose; dtheta_d keeps J qd_d = v_des for the measured
    vehicle velocity; ddtheta_d(ydd, psidd) makes the end-effector acceleration the line's."""
    mm = table_model
    prob = ForwardProblem(mm, pinmm.example_task(2), zero)
    st = _state_at(prob, 1.3, _perturbed(prob))
    pos, vel, acc = st.target
    qdes = np.concatenate([st.q[:3], st.theta_d])
    np.testing.assert_allclose(mm.end_effector(qdes), pos, rtol=0, atol=1e-12)
    qd_d = np.concatenate([st.qd[:3], st.dtheta_d])
    np.testing.assert_allclose(mm.end_effector_velocity(qdes, qd_d), vel, rtol=0, atol=1e-12)
    for ab in ((0.0, 0.0), (0.7, -1.1)):
        qdd_d = np.array([0.0, *ab, *st.ddtheta_d(*ab)])
        np.testing.assert_allclose(mm.end_effector_acceleration(qdes, qd_d, qdd_d), acc,
                                   rtol=0, atol=1e-11)


def test_pd_gravity_law(table_model):
    mm = table_model
    ctrl = PDGravity((300.0, 200.0), (30.0, 10.0))
    prob = ForwardProblem(mm, pinmm.example_task(1), ctrl)
    st = _state_at(prob, 0.4, _perturbed(prob))
    g = mm.inverse_dynamics(st.q, np.zeros(5), np.zeros(5))[3:]
    expect = (ctrl.kp * (st.theta_d - st.theta) + ctrl.kd * (st.dtheta_d - st.dtheta) + g)
    np.testing.assert_allclose(ctrl(0.4, st), expect, rtol=1e-13, atol=1e-12)


def test_kinematic_computed_torque_law(table_model):
    mm = table_model
    ctrl = ComputedTorque((100.0, 400.0), (20.0, 40.0), base="kinematic")
    prob = ForwardProblem(mm, pinmm.example_task(1), ctrl)
    st = _state_at(prob, 0.4, _perturbed(prob))
    a = (st.ddtheta_d(0.0, 0.0) + ctrl.kd * (st.dtheta_d - st.dtheta)
         + ctrl.kp * (st.theta_d - st.theta))
    expect = mm.inverse_dynamics(st.q, st.qd, np.array([0.0, 0.0, 0.0, *a]))[3:]
    np.testing.assert_allclose(ctrl(0.4, st), expect, rtol=1e-13, atol=1e-11)


@pytest.mark.parametrize("interaction", [True, False])
def test_coupled_computed_torque_realises_its_reference(table_model, interaction):
    """Off the line, the coupled computed torque gives theta_dd = ddtheta* with ddtheta_d
    from the actual vehicle accelerations of the run."""
    ctrl = ComputedTorque(150.0, (25.0, 12.0))
    prob = ForwardProblem(pinmm.MobileManipulator(forces=[Drag()]), pinmm.example_task(2),
                          ctrl, interaction=interaction)
    s = _perturbed(prob)
    st = _state_at(prob, 0.9, s)
    ds = prob.evaluate(0.9, s)
    ydd, psidd = ds[4], ds[5]
    ref = ctrl.reference_acceleration(st, ydd, psidd)
    np.testing.assert_allclose(ds[6:8], ref, rtol=0, atol=1e-10 * max(1, np.abs(ref).max()))


# -- coupled computed torque = the servo run -----------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("example", [1, 2])
@pytest.mark.parametrize("gains", [(100.0, 20.0), ((400.0, 900.0), (10.0, 60.0))])
def test_coupled_computed_torque_reproduces_the_servo_run(table_model, example, gains):
    task = pinmm.example_task(example)
    servo = pinmm.simulate(task, t_end=10.0, rtol=1e-10, progress=False)
    run = run_forward(table_model, task, ComputedTorque(*gains), t_grid=servo.t, rtol=1e-10)
    assert run.status == servo.status == "finished"
    np.testing.assert_array_equal(run.t, servo.t)
    assert np.max(np.abs(run.q - servo.q)) < 1e-7
    assert np.max(np.abs(run.qd - servo.qd)) < 1e-7
    assert np.max(np.abs(run.tau - np.column_stack([servo.tau1, servo.tau2]))) < 1e-7
    assert np.max(np.abs(run.traction - servo.traction)) < 1e-7
    assert np.max(run.ee_error) < 1e-8
    assert not run.saturated.any()
    np.testing.assert_array_equal(run.tau, run.tau_commanded)


def test_without_interaction_the_vehicle_moves_alone(table_model):
    """Without interaction the vehicle's motion is the vehicle-alone one (the servo run
    without interaction), whatever the controller does."""
    task = pinmm.example_task(1)
    servo = pinmm.simulate(task, t_end=5.0, interaction=False, rtol=1e-10, progress=False)
    for ctrl in (ComputedTorque(100.0, 20.0), PDGravity(200.0, 20.0)):
        run = run_forward(table_model, task, ctrl, t_grid=servo.t, interaction=False,
                          rtol=1e-10)
        assert run.status == "finished"
        assert np.max(np.abs(run.q[:, 1:3] - servo.q[:, 1:3])) < 1e-8
    run = run_forward(table_model, task, ComputedTorque(100.0, 20.0), t_grid=servo.t,
                      interaction=False, rtol=1e-10)
    # the coupled law on the vehicle-alone base motion is the servo run without interaction
    assert np.max(np.abs(run.q - servo.q)) < 1e-7
    assert np.max(np.abs(run.tau - np.column_stack([servo.tau1, servo.tau2]))) < 1e-7
    assert np.max(run.ee_error) < 1e-8


# -- kinematic computed torque --------------------------------------------------------------
@pytest.mark.slow
def test_kinematic_computed_torque_error_falls_with_the_gain(table_model):
    """The vehicle's motion is a disturbance: the steady-state error (last 4 s of 10 s)
    falls as kp grows, at least 8x from kp = 100 to 1600 with kd = 2 sqrt(kp)."""
    task = pinmm.example_task(1)
    errs = []
    for kp in (100.0, 400.0, 1600.0):
        run = run_forward(table_model, task, ComputedTorque(kp, 2 * math.sqrt(kp), "kinematic"),
                          t_grid=T10)
        assert run.status == "finished"
        errs.append(np.max(run.ee_error[run.t >= 6.0]))
    assert errs[0] > errs[1] > errs[2] > 0.0
    assert errs[0] / errs[2] >= 8.0


def test_kinematic_computed_torque_tracks_a_still_vehicle():
    """U0 = 0, no interaction: the vehicle stays still, the kinematic law is exact."""
    mm = pinmm.MobileManipulator(pinmm.Params(U0=0.0))
    run = run_forward(mm, pinmm.example_task(1), ComputedTorque(100.0, 20.0, "kinematic"),
                      t_grid=T10, interaction=False)
    assert run.status == "finished"
    assert np.max(np.abs(run.q[:, 1:3])) == 0.0
    assert np.max(run.ee_error) < 1e-8
    assert np.max(np.abs(run.error_line)) < 1e-8


# -- energy ---------------------------------------------------------------------------------
@pytest.mark.parametrize("ctrl,limits", [
    (ComputedTorque(100.0, 20.0), None),
    (ComputedTorque(400.0, 40.0, "kinematic"), None),
    (PDGravity(500.0, 50.0), None),
    (ComputedTorque(100.0, 20.0), (9.5, 8.3)),
    (PDGravity(500.0, 50.0), (9.5, 8.3)),
])
def test_work_energy_balance(ctrl, limits):
    """Energy (kinetic + link gravity) - energy(0) = work of the external forces, traction
    and actuators, to 1e-6 relative, with the exact deflection and a user's element; with
    the torque limits the run saturates part of the time."""
    mm = pinmm.MobileManipulator(deflection="exact", forces=[Drag()])
    run = run_forward(mm, pinmm.example_task(1), ctrl, t_grid=T10[:601], torque_limits=limits)
    assert run.status == "finished"
    dE = run.energy - run.energy[0]
    scale = max(np.max(np.abs(run.work)), np.max(np.abs(dE)))
    assert np.max(np.abs(dE - run.work)) / scale < 1e-6
    if limits is not None:
        for j in (0, 1):
            assert run.saturated[:, j].any() and not run.saturated[:, j].all()
        lim = np.array(limits)
        np.testing.assert_array_equal(run.tau, np.clip(run.tau_commanded, -lim, lim))
        np.testing.assert_array_equal(run.saturated, np.abs(run.tau_commanded) > lim)
    else:
        assert not run.saturated.any()


@pytest.mark.slow
def test_integrators_agree(table_model):
    task = pinmm.example_task(1)
    ctrl = PDGravity(500.0, 50.0)
    ref = run_forward(table_model, task, ctrl, t_grid=T10[:301], rtol=1e-10)
    for name, n in (("DOP853", 301), ("Radau", 51)):
        run = run_forward(table_model, task, ctrl, t_grid=T10[:n], integrator=name,
                          rtol=1e-10)
        assert run.status == "finished" and run.integrator == name
        assert np.max(np.abs(run.q - ref.q[:n])) < 1e-7


def test_outputs_are_consistent(table_model):
    """The sampled outputs against the model's public methods at the sampled states."""
    mm = table_model
    task = pinmm.example_task(2)
    run = run_forward(mm, task, PDGravity(300.0, 30.0), t_grid=T10[:201])
    assert run.status == "finished"
    d = task.direction
    n = np.array([-d[1], d[0]])
    for i in (0, 57, 200):
        q, qd, qdd = run.q[i], run.qd[i], run.qdd[i]
        np.testing.assert_allclose(run.ee[i], mm.end_effector(q), atol=1e-14)
        np.testing.assert_allclose(run.desired[i], task.with_speed(0.3).desired(run.t[i])[0],
                                   atol=1e-14)
        w = mm.interaction_wrench(q, qd, qdd)
        np.testing.assert_allclose([run.fx[i], run.fy[i]], w[:2], atol=1e-10)
        assert abs(w[2] - run.tau[i, 0]) < 1e-9
        np.testing.assert_allclose(run.suspension_forces[i], mm.suspension_forces(q, qd),
                                   atol=1e-12)
        np.testing.assert_allclose(run.wheel_loads[i], mm.wheel_loads(q, qd), atol=1e-12)
        E = mm.kinetic_energy(q, qd) + mm.gravity_potential_energy(q)
        assert abs(run.energy[i] - E) < 1e-12 * max(1.0, abs(E))
        e = run.ee[i] - run.desired[i]
        np.testing.assert_allclose(run.error_line[i], [e @ d, e @ n], atol=1e-15)
        assert abs(run.ee_error[i] - np.hypot(*e)) < 1e-15
    assert np.all(run.qdd[:, 0] == 0.0) and np.allclose(run.q[:, 0], 0.3 * run.t, atol=1e-15)
    assert run.controller.startswith("PD + gravity") and run.controller_dict["kind"] == \
        "pd_gravity"


def test_leaving_the_workspace_stops_cleanly(table_model):
    task = pinmm.StraightLine(0.0, 1.2, v_f=0.6)  # runs ahead of the vehicle
    run = run_forward(table_model, task, PDGravity(300.0, 30.0), t_grid=T10)
    assert run.status in ("left workspace", "arm singular")
    assert 0 < run.t.size < T10.size and run.stop_time is not None
    assert "reach" in run.message or "singular" in run.message


# -- controller descriptions ------------------------------------------------------------------
def test_describe_and_to_dict():
    for c in (ComputedTorque(100, 20), ComputedTorque((1, 2), 3, "kinematic"),
              PDGravity(500, (50, 5))):
        assert controller_from_dict(c.to_dict()) == c
        assert pickle.loads(pickle.dumps(c)) == c
    assert ComputedTorque(100, 20).describe() == \
        "computed torque (coupled base), kp = 100 1/s^2, kd = 20 1/s"
    assert "kp = (1, 2) 1/s^2" in ComputedTorque((1, 2), 3, "kinematic").describe()
    assert PDGravity(500, (50, 5)).describe() == \
        "PD + gravity, kp = 500 N m/rad, kd = (50, 5) N m s/rad"
    assert isinstance(ComputedTorque(1, 1).kp, np.ndarray)


def test_plain_callable_controller(table_model):
    """Any callable works; its repr is the description."""
    run = run_forward(table_model, pinmm.example_task(1),
                      lambda t, s: np.array([0.0, 0.0]), t_grid=T10[:11])
    assert run.status == "finished" and run.controller_dict is None
    assert np.all(run.tau == 0.0)


# -- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("make,match", [
    (lambda: ComputedTorque(-1.0, 2.0), r"kp = \[-1.0, -1.0\] \[1/s\^2\]"),
    (lambda: ComputedTorque(1.0, math.nan), r"kd = \[nan, nan\] \[1/s\]"),
    (lambda: ComputedTorque((1.0, math.inf), 1.0), r"kp = \[1.0, inf\]"),
    (lambda: ComputedTorque((1.0, 2.0, 3.0, 4.0), 1.0),
     r"kp = \(1.0, 2.0, 3.0, 4.0\).*shape \(4,\)"),
    (lambda: ComputedTorque("a", 1.0), r"kp = 'a'"),
    (lambda: ComputedTorque(1.0, 1.0, base="dynamic"), r"base = 'dynamic'.*coupled"),
    (lambda: ComputedTorque(1.0, 1.0, base=None), r"base = None"),
    (lambda: PDGravity(1.0, -2.0), r"kd = \[-2.0, -2.0\] \[N m s/rad\]"),
    (lambda: PDGravity(math.inf, 1.0), r"kp = \[inf, inf\] \[N m/rad\]"),
    (lambda: check_torque_limits((1.0, -1.0)), r"torque_limits = \[1.0, -1.0\] \[N m\]"),
    (lambda: check_torque_limits((0.0, 1.0)), r"torque_limits = \[0.0, 1.0\]"),
    (lambda: check_torque_limits((math.inf, 1.0)), r"torque_limits = \[inf, 1.0\]"),
    (lambda: check_torque_limits(5.0), r"torque_limits = 5.0 .*shape \(\)"),
    (lambda: check_torque_limits("big"), r"torque_limits = 'big'"),
    (lambda: controller_from_dict({"kind": "lqr"}), r"kind 'lqr'"),
])
def test_bad_controller_arguments(make, match):
    with pytest.raises(InputError, match=match) as info:
        make()
    assert isinstance(info.value, (PinmmError, ValueError))


def test_bad_run_arguments(table_model):
    task = pinmm.example_task(1)
    ctrl = PDGravity(1.0, 1.0)
    with pytest.raises(InputError, match=r"controller must be a callable.*got 3"):
        run_forward(table_model, task, 3, t_grid=T10)
    with pytest.raises(InputError, match=r"torque_limits = \[-1.0, 1.0\]"):
        run_forward(table_model, task, ctrl, t_grid=T10, torque_limits=(-1.0, 1.0))
    with pytest.raises(InputError, match="integrator = 'Euler'"):
        run_forward(table_model, task, ctrl, t_grid=T10, integrator="Euler")
    with pytest.raises(InputError, match="t_grid"):
        run_forward(table_model, task, ctrl, t_grid=[0.0, 2.0, 1.0])
    with pytest.raises(InputError, match="t_grid"):
        run_forward(table_model, task, ctrl, t_grid=[1.0, 2.0])
    with pytest.raises(InputError, match="rtol = 2.0"):
        run_forward(table_model, task, ctrl, t_grid=T10, rtol=2.0)
    with pytest.raises(InputError, match="atol = 0.0"):
        run_forward(table_model, task, ctrl, t_grid=T10, atol=0.0)
    with pytest.raises(InputError, match="elbow = 0"):
        run_forward(table_model, task, ctrl, t_grid=T10, elbow=0)
    with pytest.raises(InputError, match="interaction = 'yes'"):
        run_forward(table_model, task, ctrl, t_grid=T10, interaction="yes")
    with pytest.raises(InputError, match="model must be a pinmm.MobileManipulator"):
        run_forward(None, task, ctrl, t_grid=T10)
    with pytest.raises(InputError, match=r"y0 must have shape \(4,\)"):
        run_forward(table_model, task, ctrl, t_grid=T10, y0=[0.0, 0.0])
    with pytest.raises(ReachError, match="unreachable at the start"):
        run_forward(table_model, pinmm.StraightLine(0.0, 5.0), ctrl, t_grid=T10)


@pytest.mark.parametrize("value,match", [
    ((1.0, 2.0, 3.0), r"returned \(1.0, 2.0, 3.0\) \(shape \(3,\)\)"),
    (None, r"returned None"),
    ("ab", r"returned 'ab'"),
    ((1.0, math.nan), r"non-finite torques \(1.0, nan\)"),
    (np.array([math.inf, 0.0]), r"non-finite torques \(inf, 0.0\)"),
])
def test_bad_controller_output_at_start(table_model, value, match):
    with pytest.raises(InputError, match=r"at t = 0 s: .*" + match):
        run_forward(table_model, pinmm.example_task(1), lambda t, s: value, t_grid=T10)


@pytest.mark.parametrize("late,match", [
    ((math.nan, 0.0), r"it returned non-finite torques \(nan, 0.0\) \[N m\]"),
    ((0.0, -math.inf), r"it returned non-finite torques \(0.0, -inf\) \[N m\]"),
    ([1.0], r"it returned \[1.0\] \(shape \(1,\)\), not two torques"),
    (ZeroDivisionError("boom"), r"it raised ZeroDivisionError: boom"),
])
def test_controller_error_mid_run_keeps_the_samples(table_model, late, match):
    pd = PDGravity(300.0, 30.0)

    def ctrl(t, s):
        if t > 0.5:
            if isinstance(late, Exception):
                raise late
            return late
        return pd(t, s)

    run = run_forward(table_model, pinmm.example_task(1), ctrl, t_grid=T10)
    assert run.status == "controller_error"
    assert re.search(r"the controller failed at t = 0\.5\d* s: " + match, run.message)
    assert 0.5 <= run.stop_time < 0.52
    assert run.t[-1] <= 0.5 and run.t.size >= 50
    ref = run_forward(table_model, pinmm.example_task(1), pd, t_grid=T10[:run.t.size])
    np.testing.assert_allclose(run.q, ref.q, rtol=0, atol=1e-9)


def test_control_state_views(table_model):
    prob = ForwardProblem(table_model, pinmm.example_task(1), zero)
    st = _state_at(prob, 0.2, _perturbed(prob))
    assert isinstance(st, ControlState)
    np.testing.assert_array_equal(st.theta, st.q[3:])
    np.testing.assert_array_equal(st.dtheta, st.qd[3:])
    assert st.model is table_model and st.interaction and st.base_acceleration is None
    np.testing.assert_allclose(st.Q, table_model.external_generalized_forces(st.q, st.qd, 0.2),
                               atol=1e-12)
    np.testing.assert_array_equal(st.traction_direction,
                                  table_model.forces.traction.direction(st.q[2]))
    assert "theta_d" in repr(st)





# -- the closed loop linearised ---------------------------------------------------------------
class JointLoad(ForceElement):
    """A constant torque on joint 2 [N m] (time-invariant: the equilibrium exists)."""

    name = "joint load"

    def generalized_force(self, t, q, qd):
        return np.array([0.0, 0.0, 0.0, 0.0, 0.5])


def test_closed_loop_modes_of_coupled_computed_torque():
    """Under coupled computed torque e'' + kd e' + kp e = 0 exactly: the closed-loop modes
    are the servo-constrained vehicle's (pinmm.linearize, analytical derivatives) and the
    roots of s^2 + kd_i s + kp_i."""
    from pinmm.linear.closed_loop import linearize_closed_loop

    kp, kd = (100.0, 400.0), (25.0, 10.0)
    for interaction in (True, False):
        L = linearize_closed_loop(ComputedTorque(kp, kd), interaction=interaction)
        servo = pinmm.linearize(interaction=interaction)
        ref = np.concatenate([servo.eigenvalues, *(np.roots([1.0, d, k]) for k, d in
                                                   zip(kp, kd))])
        lam = L.eigenvalues
        for r in ref:
            assert np.min(np.abs(lam - r)) < 1e-6 * abs(r)
        assert L.stable and L.operating_point["residual"] < 1e-12
        np.testing.assert_allclose(L.operating_point["q"], servo.operating_point["q"],
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(L.operating_point["tau"], servo.operating_point["tau"],
                                   rtol=0, atol=1e-9)
        assert np.max(np.abs(L.operating_point["joint_error"])) < 1e-12


def test_closed_loop_matrix_against_finite_differences_and_the_nonlinear_run():
    """A against plain central differences of the RHS (another step), and the linear
    response exp(A t) dx0 against the nonlinear run from a small perturbation."""
    from scipy.linalg import expm

    from pinmm.linear.closed_loop import _jacobian, linearize_closed_loop
    ctrl = PDGravity(500.0, 50.0)
    L = linearize_closed_loop(ctrl)
    x0 = L.operating_point["state"]
    mm = pinmm.MobileManipulator(road=pinmm.FlatRoad())
    prob = ForwardProblem(mm, pinmm.example_task(1), ctrl)
    J = _jacobian(prob, x0, h=1e-6, richardson=False)
    assert np.max(np.abs(L.A - J)) < 1e-6 * np.max(np.abs(L.A))
    d = 1e-4
    run = run_forward(mm, pinmm.example_task(1), ctrl, t_grid=T10[:151], rtol=1e-11,
                      atol=1e-14, y0=np.array([x0[0] + d, x0[1], 0.0, 0.0]))
    X = np.column_stack([run.q[:, 1:5], run.qd[:, 1:5]]) - x0
    lin = np.array([expm(L.A * t) @ X[0] for t in run.t])
    assert np.max(np.abs(X[0])) >= d
    assert np.max(np.abs(X - lin)) < 1e-3 * np.max(np.abs(X))


def test_closed_loop_steady_state_error_of_pd():
    """A constant load on joint 2: PD + gravity settles off the line (a joint error found by
    Newton), computed torque (which cancels the known load) on it."""
    from pinmm.linear.closed_loop import linearize_closed_loop

    pd = linearize_closed_loop(PDGravity(500.0, 50.0), forces=[JointLoad()])
    ct = linearize_closed_loop(ComputedTorque(100.0, 25.0), forces=[JointLoad()])
    for L in (pd, ct):
        assert L.operating_point["residual"] < 1e-12 and L.stable
    assert pd.operating_point["newton_iterations"] >= 1
    assert np.max(np.abs(pd.operating_point["joint_error"])) > 1e-4
    assert np.max(np.abs(ct.operating_point["joint_error"])) < 1e-12
    modes = pd.modes()
    assert all(m["frequency_hz"] > 0 and 0 < m["damping_ratio"] <= 1 for m in modes)


def test_closed_loop_bad_input():
    from pinmm.linear.closed_loop import linearize_closed_loop

    with pytest.raises(InputError, match="alpha"):
        linearize_closed_loop(PDGravity(1.0, 1.0), task=pinmm.example_task(2))
    with pytest.raises(InputError, match="controller must be a callable"):
        linearize_closed_loop("pd")
    with pytest.raises(InputError, match=r"saturated"):
        linearize_closed_loop(PDGravity(500.0, 50.0), torque_limits=(1.0, 1.0))


def test_result_fields_build_a_simulation_result(table_model):
    """The run's arrays under SimulationResult's names: a result built from them has the
    same signals (what simulate(controller=...) will return)."""
    from pinmm.formulations.forward import result_fields

    task = pinmm.example_task(1).resolved(table_model.params)
    run = run_forward(table_model, task, PDGravity(300.0, 30.0), t_grid=T10[:101])
    res = pinmm.SimulationResult(**result_fields(run), params=table_model.params, task=task,
                                 method="exact", dt=0.01, t_end=1.0)
    np.testing.assert_array_equal(res.signal("tau2"), run.tau[:, 1])
    np.testing.assert_array_equal(res.theta1, run.q[:, 3])
    np.testing.assert_array_equal(res.ee_error, run.ee_error)
    assert res.status == "finished"


@pytest.mark.parametrize("integrator", ["LSODA", "DOP853"])
def test_located_torque_limit_switches(integrator):
    """locate_switches: every switch of the saturated flags between two samples is located
    between them, |tau_commanded| = tau_max there, and the energy balance holds."""
    mm = pinmm.MobileManipulator(deflection="exact")
    lim = np.array([9.5, 8.3])
    ctrl = PDGravity(500.0, 50.0)
    run = run_forward(mm, pinmm.example_task(1), ctrl, t_grid=T10[:301], torque_limits=lim,
                      integrator=integrator, locate_switches=True)
    assert run.status == "finished" and len(run.switches) >= 3
    # a limit that clips at t = 0 is a switch at t = 0 (as a wheel airborne at the start is)
    initial = [sw for sw in run.switches if sw[0] == 0.0]
    assert sorted(sw[1] for sw in initial) == [j + 1 for j in (0, 1) if run.saturated[0, j]]
    assert all(sw[2] == "saturated" for sw in initial)
    flips = [(i, j) for j in (0, 1) for i in np.nonzero(np.diff(run.saturated[:, j]))[0]]
    later = [sw for sw in run.switches if sw[0] > 0.0]
    assert len(flips) == len(later)
    for (t_sw, joint, kind) in later:
        i = int(np.searchsorted(run.t, t_sw)) - 1
        assert (i, joint - 1) in flips
        assert run.saturated[i + 1, joint - 1] == (kind == "saturated")
    dE = run.energy - run.energy[0]
    assert np.max(np.abs(dE - run.work)) / np.max(np.abs(run.work)) < 1e-6
    # the switch times against the commanded torque of a dense re-run without location
    t_sw, joint, _ = later[1]
    fine = np.linspace(t_sw - 1e-3, t_sw + 1e-3, 2001)
    fine = np.concatenate([T10[T10 < fine[0]], fine])
    ref = run_forward(mm, pinmm.example_task(1), ctrl, t_grid=fine, torque_limits=lim,
                      rtol=1e-11, atol=1e-14)
    g = np.abs(ref.tau_commanded[:, joint - 1]) - lim[joint - 1]
    k = np.nonzero(np.diff(np.sign(g[fine.size - 2001:])))[0]
    assert k.size == 1
    t_ref = fine[fine.size - 2001 + k[0]]
    assert abs(t_ref - t_sw) <= 1.5e-6
    with pytest.raises(InputError, match="locate_switches = 'yes'"):
        run_forward(mm, pinmm.example_task(1), ctrl, t_grid=T10, locate_switches="yes")


# ----------------------------------------------------------------- through pinmm.simulate
def test_simulate_with_a_controller_is_the_forward_run():
    from pinmm.simulate import run_forward
    c = pinmm.control.PDGravity(500.0, 50.0)
    r = pinmm.simulate(pinmm.example_task(1), controller=c, torque_limits=(12.0, 9.0),
                       t_end=3.0)
    run = run_forward(pinmm.MobileManipulator(), pinmm.example_task(1), c,
                      t_grid=np.arange(301) * 0.01, torque_limits=(12.0, 9.0))
    for name in ("q", "qd", "ee_error", "work", "traction"):
        np.testing.assert_array_equal(getattr(r, name), getattr(run, name))
    np.testing.assert_array_equal(r.tau1, run.tau[:, 0])
    np.testing.assert_array_equal(r.controller.saturated, run.saturated)
    assert r.controller.description == c.describe() and r.controller.torque_limits == (12.0, 9.0)
    assert r.controller.spec == c.to_dict() and r.controller.limited
    assert r.servo is None and r.paper is None and r.contact_model == "unilateral"
    assert r.contact.events == ()
    assert set(r.tracking_error()) == {"window", "rms", "max", "rms_along", "rms_across"}
    np.testing.assert_array_equal(r.signal("ee_error_across"), run.error_line[:, 1])


def test_coupled_computed_torque_through_simulate_equals_the_servo_run():
    servo = pinmm.simulate(pinmm.example_task(2), t_end=5.0)
    ct = pinmm.simulate(pinmm.example_task(2), t_end=5.0,
                        controller=pinmm.control.ComputedTorque(900.0, 60.0))
    np.testing.assert_allclose(ct.q, servo.q, rtol=0, atol=1e-7)
    np.testing.assert_allclose(ct.tau1, servo.tau1, rtol=0, atol=1e-7)
    assert ct.tracking_error(5.0)["max"] < 1e-8


def test_controller_results_survive_json(tmp_path):
    r = pinmm.simulate(pinmm.example_task(1), t_end=1.0, torque_limits=(12.0, 9.0),
                       controller=pinmm.control.ComputedTorque(400.0, 40.0, base="kinematic"))
    back = pinmm.SimulationResult.from_json(r.to_json(tmp_path / "r.json"))
    assert back.controller == r.controller and back.controller.torque_limits == (12.0, 9.0)
    assert pinmm.control.controller_from_dict(back.controller.spec).describe() == \
        r.controller.description
    for name in ("tau_commanded", "saturated", "ee_error_line", "theta_d"):
        np.testing.assert_array_equal(getattr(back.controller, name),
                                      getattr(r.controller, name))


def test_simulate_controller_option_errors():
    task = pinmm.example_task(1)
    with pytest.raises(pinmm.InputError, match="torque_limits need a controller"):
        pinmm.simulate(task, t_end=1.0, torque_limits=(10.0, 10.0))
    with pytest.raises(pinmm.InputError, match="method = 'paper' is invalid with a controller"):
        pinmm.simulate(task, t_end=1.0, method="paper",
                       controller=pinmm.control.PDGravity(100.0, 10.0))
    with pytest.raises(pinmm.InputError, match="callable"):
        pinmm.simulate(task, t_end=1.0, controller=3)


def test_modes_and_linearize_with_a_controller():
    """Under coupled computed torque the closed-loop modes are the servo-constrained ones
    plus the roots of s^2 + kd s + kp of each joint (here a double root at -10 1/s)."""
    ct = pinmm.control.ComputedTorque(100.0, 20.0)
    cl = pinmm.linear.linearize_closed_loop(ct, pinmm.example_task(1))
    assert isinstance(cl, pinmm.linear.ClosedLoopModel) and cl.A.shape == (8, 8)
    # linearize is the servo linearisation only; the old call says where the closed loop went
    with pytest.raises(pinmm.InputError, match=r"now pinmm\.linear\.linearize_closed_loop"):
        pinmm.linearize(pinmm.example_task(1), controller=ct)
    servo = pinmm.modes(pinmm.example_task(1))
    closed = pinmm.modes(pinmm.example_task(1), controller=ct)
    assert closed.natural_frequencies.size == 4
    for f in servo.natural_frequencies:
        assert np.min(np.abs(closed.natural_frequencies - f)) < 1e-6 * f
    joints = [f for f, d in zip(closed.natural_frequencies, closed.dominant)
              if d.startswith("theta")]
    np.testing.assert_allclose(joints, 10.0 / (2 * np.pi), rtol=1e-4)
    with pytest.raises(pinmm.InputError, match="linearize_closed_loop"):
        pinmm.linearize(pinmm.example_task(1), torque_limits=(10.0, 10.0))


@pytest.mark.parametrize("interaction", [True, False])
def test_the_sampled_end_effector_is_at_the_measured_joint_angles(interaction):
    """Without interaction the desired pose used to be left in Pinocchio's data, so ee (and
    the error) was that of theta_d; the sample must be the measured pose's."""
    r = pinmm.simulate(pinmm.example_task(1), t_end=2.0, interaction=interaction,
                       controller=pinmm.control.PDGravity(10.0, 2.0))
    mm = pinmm.MobileManipulator()
    ee = np.array([mm.end_effector(q) for q in r.q[::20]])
    np.testing.assert_allclose(r.ee[::20], ee, rtol=0, atol=1e-12)
    assert r.tracking_error()["rms"] > 1e-3     # a soft PD is far from the line


_RUNS: dict = {}


def _four_seconds(ctrl, integrator):
    """Example 1 for 4 s under ``ctrl`` with ``integrator`` at its default tolerances, or
    (DOP853) the tight reference of the integrator tests below (rtol 1e-12, atol 1e-14): each
    run once per test process (the computed-torque runs serve two tests; the reference costs
    ten times a tested run)."""
    key = (repr(ctrl), integrator)
    if key not in _RUNS:
        tight = dict(rtol=1e-12, atol=1e-14) if integrator == "DOP853" else {}
        _RUNS[key] = pinmm.simulate(pinmm.example_task(1), t_end=4.0, controller=ctrl,
                                    integrator=integrator, progress=False, **tight)
    return _RUNS[key]


def test_adams_integrates_a_computed_torque_run_with_fewer_evaluations():
    """A computed-torque closed loop is not stiff (its poles are those of the gains, -20 1/s
    here), but LSODA's stiffness test sends it to BDF: VODE's Adams method (integrator
    "Adams") needs about half the right-hand-side evaluations at the same accuracy against a
    tight DOP853 reference."""
    ctrl = ComputedTorque(400.0, 40.0, base="kinematic")
    ref = _four_seconds(ctrl, "DOP853")
    err, nfev = {}, {}
    for name in ("LSODA", "Adams"):
        r = _four_seconds(ctrl, name)
        assert r.status == "finished" and r.integrator == name
        err[name] = max(np.max(np.abs(getattr(r, k) - getattr(ref, k)))
                        for k in ("y", "psi", "theta1", "theta2"))
        nfev[name] = r.nfev
    assert nfev["Adams"] < 0.7 * nfev["LSODA"] and err["Adams"] < max(2 * err["LSODA"], 1e-9)


@pytest.mark.parametrize("ctrl", [
    # slow: PD + gravity's DOP853 reference needs 22 000 evaluations (1.3 CPU-s)
    pytest.param(PDGravity(400.0, 40.0), id="pd", marks=pytest.mark.slow),
    pytest.param(ComputedTorque(400.0, 40.0, base="kinematic"), id="ct")])
def test_the_default_controller_integrator_needs_fewer_evaluations_at_the_same_accuracy(ctrl):
    """simulate's default under a controller (DEFAULT_INTEGRATORS: AdamsNewton, VODE's Adams
    with Newton's iteration) against a tight DOP853 reference: at most the error of the
    functional iteration's Adams (x 2, or 1e-9) with at most 0.7 of its right-hand-side
    evaluations (PD + gravity's fast mode near -150 1/s held Adams's steps to its stability
    limit)."""
    from pinmm.simulate import DEFAULT_INTEGRATORS

    ref = _four_seconds(ctrl, "DOP853")
    err, nfev = {}, {}
    for name in ("Adams", None):
        r = _four_seconds(ctrl, name)
        assert r.status == "finished"
        assert r.integrator == (name or DEFAULT_INTEGRATORS["controller"])
        err[name] = max(np.max(np.abs(getattr(r, k) - getattr(ref, k)))
                        for k in ("y", "psi", "theta1", "theta2"))
        nfev[name] = r.nfev
    assert DEFAULT_INTEGRATORS["controller"] == "AdamsNewton"
    assert nfev[None] < 0.7 * nfev["Adams"] and err[None] < max(2 * err["Adams"], 1e-9)


def test_the_built_ins_float_path_is_their_call_and_a_subclass_call_is_honoured(table_model):
    """The forward formulation calls a built-in's ``torque_list`` (floats) instead of its
    ``__call__``: the same torques as ``__call__`` at the ControlState of a perturbed state,
    the run equal to the one of a plain function wrapping the controller; a subclass that
    overrides ``__call__`` is called (its torques applied); a non-finite torque from the float
    path stops the run with the careful path's message."""
    task = pinmm.example_task(1)
    for ctrl in (PDGravity(400.0, 40.0), ComputedTorque(400.0, 40.0),
                 ComputedTorque(400.0, 40.0, base="kinematic")):
        prob = ForwardProblem(table_model, task, ctrl)
        st = _state_at(prob, 0.2, _perturbed(prob))
        np.testing.assert_array_equal(np.array(ctrl.torque_list(0.2, st)), ctrl(0.2, st))
        for name in ("q", "qd", "theta_d", "dtheta_d", "ddtheta_d0", "ddtheta_d_jacobian", "Q",
                     "traction_direction"):  # the floats the float path reads: the arrays'
            assert list(st.values(name)) == getattr(st, name).ravel().tolist()
        fast = run_forward(table_model, task, ctrl, t_grid=T10[:101])
        plain = run_forward(table_model, task, lambda t, s, c=ctrl: c(t, s), t_grid=T10[:101])
        np.testing.assert_array_equal(fast.q, plain.q)
        np.testing.assert_array_equal(fast.tau, plain.tau)

    class Half(PDGravity):
        def __call__(self, t, state):
            return 0.5 * super().__call__(t, state)

    prob = ForwardProblem(table_model, task, Half(400.0, 40.0))
    s = _perturbed(prob)
    st = _state_at(prob, 0.5, s)
    row = prob.evaluate(0.5, s, full=True)[1]
    np.testing.assert_allclose(row["tau"], 0.5 * PDGravity(400.0, 40.0)(0.5, st), rtol=1e-15)

    class Broken(PDGravity):
        def torque_list(self, t, state):
            out = super().torque_list(t, state)
            return [math.nan, out[1]] if t > 0.3 else out

    bad = run_forward(table_model, task, Broken(400.0, 40.0), t_grid=T10[:101])
    assert bad.status == "controller_error"
    assert re.search(r"it returned non-finite torques \(nan, ", bad.message)


def test_the_float_path_sees_the_general_force_elements():
    """With a user's general element (Drag) the controller's Q (the floats of the float path
    and the array) is the model's external generalized force, and the coupled computed
    torque's accelerations solve the equations of motion (a direct 5x5 solve)."""
    mm = pinmm.MobileManipulator(forces=[Drag()])
    ctrl = ComputedTorque(400.0, 40.0)
    prob = ForwardProblem(mm, pinmm.example_task(1), ctrl)
    s = _perturbed(prob)
    st = _state_at(prob, 0.4, s)
    Q = mm.external_generalized_forces(st.q, st.qd, 0.4)
    np.testing.assert_allclose(st.values("Q"), Q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(st.Q, Q, rtol=0, atol=1e-12)
    ds, row = prob.evaluate(0.4, s, full=True)
    qdd_ref, f_ref = prob.direct_accelerations(0.4, row["q"], row["qd"], row["tau"])
    assert np.max(np.abs(ds[4:8] - qdd_ref[1:])) <= 1e-12 * max(1.0, np.abs(qdd_ref).max())
    assert abs(row["f"] - f_ref) <= 1e-12 * max(1.0, abs(f_ref))


def test_desired_accelerations_on_first_read_for_a_controller_that_declares_it_skips_them(
        table_model):
    """PDGravity declares it does not read the desired accelerations (ComputedTorque and a
    plain function count as readers): its right-hand side does not compute them, yet a
    subclass that reads them anyway (as attributes, as floats, through ddtheta_d, in either
    order) gets the values of ``ForwardProblem.desired_joints`` at the measured state, they
    make the end-effector acceleration the line's (Pinocchio's, at q_d), and its run equals
    PDGravity's to the bit (the read does not disturb the dynamics)."""
    assert PDGravity.reads_desired_accelerations is False
    assert ComputedTorque.reads_desired_accelerations is True
    assert pinmm.control.Controller.reads_desired_accelerations is True
    mm = table_model
    task = pinmm.example_task(2)

    class Reader(PDGravity):
        def __init__(self, kp, kd, floats_first):
            super().__init__(kp, kd)
            self.floats_first, self.seen = floats_first, []

        def torque_list(self, t, state):
            th_d = state.theta_d.copy()
            if self.floats_first:
                fl = (state.values("ddtheta_d0"), state.values("ddtheta_d_jacobian"))
                arr = (state.ddtheta_d0.copy(), state.ddtheta_d_jacobian.copy())
            else:
                arr = (state.ddtheta_d0.copy(), state.ddtheta_d_jacobian.copy())
                fl = (state.values("ddtheta_d0"), state.values("ddtheta_d_jacobian"))
            self.seen.append((t, state.q.copy(), state.qd.copy(), th_d, arr, fl,
                              state.ddtheta_d(0.7, -1.1), state.theta_d.copy()))
            return super().torque_list(t, state)

    for floats_first in (True, False):
        ctrl = Reader(400.0, 40.0, floats_first)
        prob = ForwardProblem(mm, task, ctrl)
        s = _perturbed(prob)
        prob.evaluate(1.3, s)
        t, q, qd, th_d, (a0, D), (f0, fD), acc_ab, th_d_after = ctrl.seen[-1]
        ref = prob.desired_joints(t, q[1], q[2], qd[1], qd[2])
        np.testing.assert_array_equal(th_d, ref[0])
        np.testing.assert_array_equal(th_d_after, ref[0])
        np.testing.assert_array_equal(a0, ref[2])
        np.testing.assert_array_equal(D, ref[3])
        assert list(f0) == ref[2].tolist() and list(fD) == ref[3].ravel().tolist()
        qdes = np.concatenate([q[:3], ref[0]])
        qd_d = np.concatenate([qd[:3], ref[1]])
        for ab, dd in (((0.0, 0.0), a0), ((0.7, -1.1), acc_ab)):
            qdd_d = np.array([0.0, *ab, *dd])
            np.testing.assert_allclose(mm.end_effector_acceleration(qdes, qd_d, qdd_d),
                                       task.desired(t)[2], rtol=0, atol=1e-11)
    ctrl = Reader(400.0, 40.0, False)
    read = run_forward(mm, task, ctrl, t_grid=T10[:101])
    plain = run_forward(mm, task, PDGravity(400.0, 40.0), t_grid=T10[:101])
    assert len(ctrl.seen) > 100
    np.testing.assert_array_equal(read.q, plain.q)
    np.testing.assert_array_equal(read.tau, plain.tau)

    calls = []
    for c, expect in ((PDGravity(400.0, 40.0), 0), (ComputedTorque(400.0, 40.0), 1),
                      (lambda t, st: (0.0, 0.0), 1)):
        prob = ForwardProblem(mm, task, c)
        inner = prob.task_acceleration
        prob.task_acceleration = lambda *a, inner=inner: calls.append(1) or inner(*a)
        s = _perturbed(prob)
        calls.clear()
        prob.evaluate(1.3, s)
        assert len(calls) == expect


@pytest.mark.parametrize("extra", [-1, 1])
def test_a_built_in_subclass_returning_the_wrong_torque_count_stops_with_the_usual_message(extra):
    """A PDGravity subclass whose ``torque_list`` (the float path) returns one torque too few or
    too many is refused with the message naming what it returned and the two torques wanted, as
    a wrong count through ``__call__`` is, with or without torque limits (never a raw unpacking
    error or a silently dropped torque)."""
    class Wrong(PDGravity):
        def torque_list(self, t, state):
            out = super().torque_list(t, state)
            return out[:1] if extra < 0 else out + [1.0]

    for limits in (None, (1e4, 1e4)):
        with pytest.raises(InputError, match=r"failed at t = 0 s: it returned \[.*\] \(shape "
                                             rf"\({2 + extra},\)\), not two torques"):
            pinmm.simulate(pinmm.example_task(1), t_end=0.2, controller=Wrong(400.0, 40.0),
                           torque_limits=limits, progress=False)


def test_values_names_what_it_gives_and_refuses_the_rest():
    """ControlState.values gives each named array's entries as floats, equal to the attribute
    (a state of a run and one built by hand); the target (a tuple of pairs) and unknown names
    are refused with the names it takes."""
    seen = []

    def ctrl(t, state):
        seen.append({k: (state.values(k), np.ravel(getattr(state, k)).tolist())
                     for k in ("q", "qd", "theta_d", "dtheta_d", "ddtheta_d0",
                               "ddtheta_d_jacobian", "Q", "traction_direction")})
        for bad in ("target", "theta"):
            with pytest.raises(InputError, match=r"must be one of \('q', 'qd'"):
                state.values(bad)
        return PDGravity(400.0, 40.0)(t, state)

    r = pinmm.simulate(pinmm.example_task(1), t_end=0.05, controller=ctrl, progress=False)
    assert r.status == "finished" and seen
    for entry in seen:
        for k, (vals, arr) in entry.items():
            assert list(vals) == arr, k
