"""MobileManipulator: Pinocchio dynamics checked by identities, finite differences, energy."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import pinmm
from pinmm import InputError, MobileManipulator, Params

from conftest import random_params, random_state

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))


@pytest.fixture(scope="module")
def models():
    rng = np.random.default_rng(7)
    return [MobileManipulator(random_params(rng)) for _ in range(6)] + [MobileManipulator()]


def test_coordinates_are_minimal(table_model):
    m = table_model.model
    assert (m.nq, m.nv) == (5, 5)
    q = np.array([0.3, 0.01, 0.1, 0.5, 0.7])
    # Pinocchio's q is the minimal q: x, y, psi, theta1, theta2 (no cos/sin storage)
    pin.forwardKinematics(m, table_model.data, q)
    oMb = table_model.data.oMi[1]
    assert np.allclose(oMb.translation[:2], q[:2], atol=1e-15)
    assert math.isclose(math.atan2(oMb.rotation[1, 0], oMb.rotation[0, 0]), q[2], rel_tol=1e-14)
    assert np.array_equal(m.gravity.linear, [0.0, -9.81, 0.0])


def test_end_effector_closed_form(models, rng):
    """Eqs. (20)-(21) (corrected) against Pinocchio's forward kinematics."""
    for mm in models:
        p = mm.params
        for _ in range(20):
            q = random_state(rng)[0]
            x, y, psi, t1, t2 = q
            X = p.l2 * math.cos(psi + t1 + t2) + p.l1 * math.cos(psi + t1) + p.c * math.cos(psi) \
                - p.e * math.sin(psi) + x
            Y = p.l2 * math.sin(psi + t1 + t2) + p.l1 * math.sin(psi + t1) + p.c * math.sin(psi) \
                + p.e * math.cos(psi) + y
            assert rel(mm.end_effector(q), [X, Y]) < 1e-14


def test_frame_positions_and_transforms(models, rng):
    for mm in models:
        p = mm.params
        q = random_state(rng)[0]
        pts = mm.frame_positions(q)
        assert list(pts) == list(pinmm.system.model.FRAME_POINTS)
        x, y, psi = q[:3]
        R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
        assert rel(pts["com"], [x, y]) < 1e-15
        assert rel(pts["rear_axle"], [x, y] + R @ [-p.b, 0]) < 1e-14
        assert rel(pts["front_axle"], [x, y] + R @ [p.a - p.b, 0]) < 1e-14
        assert rel(pts["joint1"], [x, y] + R @ [p.c, p.e]) < 1e-14
        assert rel(pts["link1_com"], (pts["joint1"] + pts["joint2"]) / 2) < 1e-14
        assert rel(pts["link2_com"], (pts["joint2"] + pts["end_effector"]) / 2) < 1e-14
        T = mm.homogeneous_transforms(q)
        prod = T["S_B"] @ T["B_0"] @ T["0_1"] @ T["1_2"] @ T["2_3"]
        assert rel(prod, T["S_3"]) < 1e-14                           # Eq. (19)
        assert rel(T["S_3"][:2, 3], mm.end_effector(q)) < 1e-14
        c1, s1 = math.cos(q[3]), math.sin(q[3])
        assert rel(T["0_1"], [[c1, -s1, 0, 0], [s1, c1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) < 1e-15
        assert rel(T["1_2"][:2, 3], [p.l1, 0]) < 1e-15               # Eq. (1)
        assert rel(T["B_0"], [[1, 0, 0, p.c], [0, 1, 0, p.e], [0, 0, 1, 0], [0, 0, 0, 1]]) < 1e-15


def test_jacobian_and_acceleration_by_finite_differences(models, rng):
    h = 1e-6
    for mm in models:
        q, qd, qdd = random_state(rng)
        J = mm.end_effector_jacobian(q)
        fd = np.column_stack([(mm.end_effector(q + h * e) - mm.end_effector(q - h * e)) / (2 * h)
                              for e in np.eye(5)])
        assert rel(J, fd) < 1e-9
        assert rel(mm.end_effector_velocity(q, qd), J @ qd) < 1e-13
        # d/dt (J qd) along q(t) = q + qd t + qdd t^2 / 2
        def vel(t):
            return mm.end_effector_velocity(q + qd * t + qdd * t * t / 2, qd + qdd * t)
        fd_acc = (vel(h) - vel(-h)) / (2 * h)
        assert rel(mm.end_effector_acceleration(q, qd, qdd), fd_acc) < 1e-8


def test_mass_matrix_symmetric_positive(models, rng):
    for mm in models:
        M = mm.mass_matrix(random_state(rng)[0])
        assert np.array_equal(M, M.T)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        assert math.isclose(M[0, 0], mm.params.total_mass, rel_tol=1e-15)


def test_identities_between_algorithms(models, rng):
    """bias = ID(qdd = 0); ID = M qdd + h; FD (ABA) inverts ID (RNEA); M from CRBA equals the
    columns of RNEA differences."""
    for mm in models:
        for _ in range(10):
            q, qd, qdd = random_state(rng)
            h = mm.bias_forces(q, qd)
            assert rel(h, mm.inverse_dynamics(q, qd, np.zeros(5))) < 1e-14
            M = mm.mass_matrix(q)
            tau = mm.inverse_dynamics(q, qd, qdd)
            assert rel(tau, M @ qdd + h) < 1e-13
            assert rel(mm.forward_dynamics(q, qd, tau), qdd) < 1e-11
            cols = np.column_stack([mm.inverse_dynamics(q, qd, e) - h for e in np.eye(5)])
            assert rel(cols, M) < 1e-12


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=15, max_size=15))
def test_forward_inverse_roundtrip_property(vals):
    mm = _TABLE
    v = np.array(vals)
    q, qd, tau = v[:5], v[5:10], 50 * v[10:15]
    qdd = mm.forward_dynamics(q, qd, tau)
    assert rel(mm.inverse_dynamics(q, qd, qdd), tau) < 1e-11


_TABLE = MobileManipulator()


def test_vehicle_weight_is_excluded(table_model):
    """At rest with the arm folded on the CoM line, y and psi need no force for the vehicle's
    own weight: h = gravity of the links only, and the weight-compensating fext reproduces
    exactly the generalized-force form."""
    mm = table_model
    p = mm.params
    q = np.array([0.0, 0.0, 0.0, 0.3, 0.4])
    h = mm.bias_forces(q, np.zeros(5))
    assert math.isclose(h[1], (p.m1 + p.m2) * p.g, rel_tol=1e-14)  # links' weight only
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd, qdd = random_state(rng)
        fext = mm.weight_compensation_fext(q)
        r = pin.rnea(mm.model, mm.data, q, qd, qdd, fext)
        assert rel(r, mm.inverse_dynamics(q, qd, qdd)) < 1e-14
        a = pin.aba(mm.model, mm.data, q, qd, qdd, fext)
        assert rel(a, mm.forward_dynamics(q, qd, qdd)) < 1e-11


def test_suspension_forces_closed_form(models, rng):
    for mm in models:
        p = mm.params
        q, qd, _ = random_state(rng)
        x, y, psi = q[:3]
        U = lambda X: p.U0 * math.sin(2 * math.pi * X / p.wavelength)
        dU = lambda X: p.U0 * 2 * math.pi / p.wavelength * math.cos(2 * math.pi * X / p.wavelength) * qd[0]
        X1, X2 = x - p.b, x + p.a - p.b
        F1 = p.k1 * (U(X1) - y + p.b * psi) + p.c1 * (dU(X1) - qd[1] + p.b * qd[2])
        F2 = p.k2 * (U(X2) - y - (p.a - p.b) * psi) + p.c2 * (dU(X2) - qd[1] - (p.a - p.b) * qd[2])
        assert rel(mm.suspension_forces(q, qd), [F1, F2]) < 1e-13
        N = mm.wheel_loads(q, qd)
        assert rel(N, np.array([F1, F2]) + p.static_preload) < 1e-13


def test_exact_deflection(rng):
    p = random_params(rng)
    mm = MobileManipulator(p, deflection="exact")
    q, qd, _ = random_state(rng)
    y, psi = q[1], q[2]
    X1 = q[0] - p.b
    U1 = p.U0 * math.sin(2 * math.pi * X1 / p.wavelength)
    dU1 = p.U0 * 2 * math.pi / p.wavelength * math.cos(2 * math.pi * X1 / p.wavelength) * qd[0]
    F1 = p.k1 * (U1 - (y - p.b * math.sin(psi))) + p.c1 * (dU1 - (qd[1] - p.b * math.cos(psi) * qd[2]))
    assert math.isclose(mm.suspension_forces(q, qd)[0], F1, rel_tol=1e-13)


def test_suspension_wrench_equals_jacobian_transpose(models, rng):
    """fext (local frame of the root joint) equals J^T F for the axle points."""
    for mm in models:
        for _ in range(10):
            q, qd, _ = random_state(rng)
            F1, F2 = mm.suspension_forces(q, qd)
            J1 = pin.computeFrameJacobian(mm.model, mm.data, q, mm.model.getFrameId("rear_axle"), LWA)
            J2 = pin.computeFrameJacobian(mm.model, mm.data, q, mm.model.getFrameId("front_axle"), LWA)
            JtF = J1[:3].T @ [0, F1, 0] + J2[:3].T @ [0, F2, 0]
            Q = mm.suspension_generalized_forces(q, qd)
            assert rel(Q, JtF) < 1e-13
            # and the paper's moments about the CoM: -b cos psi F1 + (a - b) cos psi F2
            p = mm.params
            assert rel(Q, [0, F1 + F2, (-p.b * F1 + (p.a - p.b) * F2) * math.cos(q[2]), 0, 0]) < 1e-13
            # the external wrench really changes the motion
            tau = np.zeros(5)
            a0 = mm.forward_dynamics(q, qd, tau)
            a1 = mm.forward_dynamics(q, qd, tau + Q)
            assert rel(a1 - a0, np.linalg.solve(mm.mass_matrix(q), Q)) < 1e-11
            if abs(F1) + abs(F2) > 1e-3:
                assert np.max(np.abs(a1 - a0)) > 1e-6


def test_traction_generalized_force(models, rng):
    for mm in models:
        q = random_state(rng)[0]
        J = pin.computeFrameJacobian(mm.model, mm.data, q, mm.model.getFrameId("rear_axle"), LWA)
        f = 12.5
        assert rel(mm.traction_generalized_force(q, f), J[:3].T @ [f, 0, 0]) < 1e-13


def test_interaction_wrench_torque_is_tau1(models, rng):
    for mm in models:
        q, qd, qdd = random_state(rng)
        w = mm.interaction_wrench(q, qd, qdd)
        assert rel(w[2], mm.inverse_dynamics(q, qd, qdd)[3]) < 1e-13


def test_interaction_wrench_is_newton_on_the_arm(models, rng):
    """(fx, fy) rotated to {S} equal sum m_i (a_ci + g e_Y), the link CoM accelerations taken
    from Pinocchio's point accelerations (a different algorithm than RNEA's joint forces)."""
    for mm in models:
        p = mm.params
        q, qd, qdd = random_state(rng)
        pin.forwardKinematics(mm.model, mm.data, q, qd, qdd)
        acc = []
        for link, l in (("link1", p.l1), ("link2", p.l2)):
            fid = mm.model.getFrameId(link)
            frame = mm.model.frames[fid]
            # a frame at the link CoM: the classical acceleration of that point
            placement = frame.placement * pin.SE3(np.eye(3), np.array([l / 2, 0, 0]))
            new = pin.Frame(link + "_com", frame.parentJoint, placement, pin.FrameType.OP_FRAME)
            model = mm.model.copy()
            nid = model.addFrame(new)
            data = model.createData()
            pin.forwardKinematics(model, data, q, qd, qdd)
            acc.append(pin.getFrameClassicalAcceleration(model, data, nid, LWA).linear[:2])
        F = p.m1 * (acc[0] + [0, p.g]) + p.m2 * (acc[1] + [0, p.g])
        fx, fy, _ = mm.interaction_wrench(q, qd, qdd)
        a = q[2] + 0.0
        c, s = math.cos(a), math.sin(a)
        assert rel([c * fx - s * fy, s * fx + c * fy], F) < 1e-12


def test_actuation_recovers_the_forces(models, rng):
    for mm in models:
        q, qd, _ = random_state(rng)
        tau1, tau2, f = rng.normal(0, 20, 3)
        Q = mm.suspension_generalized_forces(q, qd) + mm.traction_generalized_force(q, f) \
            + np.array([0, 0, 0, tau1, tau2])
        qdd = mm.forward_dynamics(q, qd, Q)
        assert rel(mm.actuation(q, qd, qdd), [tau1, tau2, f]) < 1e-11
        assert np.max(np.abs(mm.vehicle_residual(q, qd, qdd))) < 1e-10


def test_energy_conservation_free_system():
    """All joints free, dampers and road off, exact deflection: kinetic + spring + link gravity
    energy is conserved to 1e-9 relative over 10 s."""
    p = Params(c1=0.0, c2=0.0, U0=0.0)
    mm = MobileManipulator(p, deflection="exact")

    def rhs(t, s):
        q, qd = s[:5], s[5:]
        return np.concatenate([qd, mm.forward_dynamics(q, qd, mm.suspension_generalized_forces(q, qd))])

    def energy(s):
        q, qd = s[:5], s[5:]
        return mm.kinetic_energy(q, qd) + mm.spring_potential_energy(q) + \
            mm.gravity_potential_energy(q)

    s0 = np.array([0.0, 0.03, -0.05, 1.0, 1.2, 0.1, 0.2, 0.4, -1.0, 2.0])
    sol = solve_ivp(rhs, (0, 10), s0, method="DOP853", rtol=1e-13, atol=1e-13,
                    t_eval=np.linspace(0, 10, 201))
    assert sol.success
    E = np.array([energy(s) for s in sol.y.T])
    scale = mm.kinetic_energy(s0[:5], s0[5:]) + mm.spring_potential_energy(s0[:5]) + \
        abs(mm.gravity_potential_energy(s0[:5]))
    assert np.max(np.abs(E - E[0])) / scale < 1e-9
    assert np.ptp(sol.y[1]) > 0.01  # it really moved


def test_small_angle_deflection_is_not_a_potential_force():
    """The paper's small-angle deflection with exact moment arms does work around a closed loop
    in (y, psi) — why the energy check needs the exact option. (Its curl is
    (k1 b - k2 (a - b)) (1 - cos psi): Table I's decoupled springs hide it, so k1 is changed.)"""
    p = Params(c1=0.0, c2=0.0, U0=0.0, k1=1500.0)
    works = {}
    for option in ("small_angle", "exact"):
        mm = MobileManipulator(p, deflection=option)
        s = np.linspace(0, 2 * np.pi, 4001)
        y, psi = 0.05 * np.cos(s), 0.3 * np.sin(s)
        dy, dpsi = -0.05 * np.sin(s), 0.3 * np.cos(s)
        P = np.array([mm.suspension_generalized_forces([0, yi, pi, 0, 0], np.zeros(5))[1:3] @ [a, b]
                      for yi, pi, a, b in zip(y, psi, dy, dpsi)])
        works[option] = np.trapezoid(P, s)
    assert abs(works["exact"]) < 1e-9
    assert abs(works["small_angle"]) > 1e-3


def test_vehicle_alone_natural_frequencies():
    """Vehicle alone (arm massless): 1.592 Hz and 2.466 Hz, speeds v = f lambda 0.477, 0.740."""
    p = Params(m1=1e-12, m2=1e-12)
    mm = MobileManipulator(p)
    q0 = np.zeros(5)
    q0[3], q0[4] = 1.0, 1.0
    M = mm.mass_matrix(q0)[1:3, 1:3]
    h = 1e-6
    K = np.zeros((2, 2))
    for j in range(2):
        dq = np.zeros(5)
        dq[1 + j] = h
        K[:, j] = -(mm.suspension_generalized_forces(q0 + dq, np.zeros(5))
                    - mm.suspension_generalized_forces(q0 - dq, np.zeros(5)))[1:3] / (2 * h)
    f = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi)
    assert np.round(f, 3).tolist() == [1.592, 2.466]
    assert np.round(f * p.wavelength, 3).tolist() == [0.477, 0.740]
    assert abs(K[0, 1]) < 1e-6  # Table I decouples heave and pitch: k1 b = k2 (a - b)


@pytest.mark.parametrize("method, nargs", [("end_effector", 1), ("mass_matrix", 1),
                                           ("bias_forces", 2), ("inverse_dynamics", 3),
                                           ("forward_dynamics", 3), ("suspension_forces", 2),
                                           ("interaction_wrench", 3), ("actuation", 3),
                                           ("wheel_loads", 2)])
def test_input_errors(table_model, method, nargs):
    f = getattr(table_model, method)
    good = [np.zeros(5)] * nargs
    names = ["q", "qd", "qdd" if method != "forward_dynamics" else "tau"]
    for i in range(nargs):
        args = list(good)
        args[i] = np.zeros(4)
        with pytest.raises(InputError, match=rf"{names[i]} must have shape \(5,\), got shape \(4,\)"):
            f(*args)
        args[i] = np.array([0, 0, np.nan, 0, 0])
        with pytest.raises(InputError, match=rf"{names[i]} must be finite.*index \[2\]"):
            f(*args)
        args[i] = np.array([0, 0, np.inf, 0, 0])
        with pytest.raises(ValueError, match=names[i]):
            f(*args)
        args[i] = "abc"
        with pytest.raises(InputError, match=names[i]):
            f(*args)


def test_constructor_errors():
    with pytest.raises(InputError, match="deflection must be one of"):
        MobileManipulator(deflection="big")
    with pytest.raises(InputError, match="params must be a pinmm.Params"):
        MobileManipulator(params={"k1": 3})
    with pytest.raises(InputError, match="small-angle"):
        MobileManipulator().spring_potential_energy(np.zeros(5))


def test_lists_are_accepted(table_model):
    assert table_model.end_effector([0, 0, 0, 0, 0]).shape == (2,)


def test_overflowing_inputs_raise_instead_of_returning_nan(table_model):
    q, big = np.zeros(5), np.full(5, 1e200)
    with pytest.raises(InputError, match="too large for floating point.*1e\\+200"):
        table_model.inverse_dynamics(q, big, q)
    with pytest.raises(InputError, match="too large"):
        table_model.forward_dynamics(q, big, q)
