"""The servo right-hand side (ServoProblem.rhs, the integrator's call) against an independent
computation: the dense 7x7 servo system of MODEL.md ("Task") built here from Pinocchio's CRBA,
RNEA, frame Jacobian and classical acceleration, the paper's closed-form inverse kinematics and
the suspension law written out from the parameters, solved by numpy. Also the fused servo
kernel (``servo_rhs``) against a dense solve for n = 2 and 3, and pinmm's own point-force sum
(``point_force_sum``) against the force law written out."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm.formulations.kernels import kernels_for
from pinmm.formulations.servo import SINGULAR_RCOND, ServoProblem
from pinmm.system.events import Mode
from pinmm.system.forces import SpringDamper

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _suspension(p, x, y, psi, v, dy, dpsi):
    """(F1, F2) [N]: the paper's small-angle spring-dampers on the harmonic road U0 sin(2 pi X
    / wavelength) under the axles x - b and x + a - b."""
    kw = 2.0 * math.pi / p.wavelength
    out = []
    for k, c, xb in ((p.k1, p.c1, -p.b), (p.k2, p.c2, p.a - p.b)):
        X = x + xb
        U, dU = p.U0 * math.sin(kw * X), p.U0 * kw * math.cos(kw * X) * v
        out.append(k * (U - y - xb * psi) + c * (dU - dy - xb * dpsi))
    return out


def _dense_servo(mm, p, t, s, extra=()):
    """ds/dt of the servo problem (Example 1, interaction) by the dense 7x7 solve; ``extra``:
    added spring-dampers (k, c, x_body) on the same road, counted in the external power."""
    y, psi, dy, dpsi = s[:4]
    m, d = mm.model, mm.model.createData()
    fid = m.getFrameId("end_effector")
    v, x = p.v, p.v * t
    X, Y, vX, vY = p.v_f * t, 1.2, p.v_f, 0.0  # Example 1: Y = 1.2 m at v_f
    cp, sp = math.cos(psi), math.sin(psi)
    # the paper's 2R inverse kinematics (elbow +1) in the arm base frame {0}
    dX, dY = X - (x + cp * p.c - sp * p.e), Y - (y + sp * p.c + cp * p.e)
    rx, ry = cp * dX + sp * dY, -sp * dX + cp * dY
    c2 = (rx * rx + ry * ry - p.l1 ** 2 - p.l2 ** 2) / (2.0 * p.l1 * p.l2)
    th2 = math.acos(c2)
    th1 = math.atan2(ry, rx) - math.atan2(p.l2 * math.sin(th2), p.l1 + p.l2 * c2)
    q = np.array([x, y, psi, th1, th2])
    J = pin.computeFrameJacobian(m, d, q, fid, _LWA)[:2].copy()
    assert np.allclose(pin.updateFramePlacement(m, d, fid).translation[:2], (X, Y), atol=1e-12)
    thd = np.linalg.solve(J[:, 3:], np.array([vX, vY]) - J[:, :3] @ np.array([v, dy, dpsi]))
    qd = np.array([v, dy, dpsi, *thd])
    pin.forwardKinematics(m, d, q, qd, np.zeros(5))
    drift = pin.getFrameClassicalAcceleration(m, d, fid, _LWA).linear[:2].copy()
    M = pin.crba(m, d, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.rnea(m, d, q, qd, np.zeros(5)).copy()
    F = _suspension(p, x, y, psi, v, dy, dpsi)
    pv = [dy + xb * cp * dpsi for xb in (-p.b, p.a - p.b)]
    P_ext = F[0] * pv[0] + F[1] * pv[1]
    Fv, Mv = F[0] + F[1] + p.m_B * p.g, -p.b * F[0] + (p.a - p.b) * F[1]
    kw = 2.0 * math.pi / p.wavelength
    for k, c, xb in extra:
        X_ = x + xb
        Fe = k * (p.U0 * math.sin(kw * X_) - y - xb * psi) + c * (
            p.U0 * kw * math.cos(kw * X_) * v - dy - xb * dpsi)
        Fv, Mv, P_ext = Fv + Fe, Mv + xb * Fe, P_ext + Fe * (dy + xb * cp * dpsi)
    Q = np.array([0.0, Fv, cp * Mv, 0.0, 0.0])
    # z = [ydd, psidd, th1dd, th2dd, tau1, tau2, f]
    A = np.zeros((7, 7))
    A[:5, :4] = M[:, 1:]
    A[3, 4] = A[4, 5] = -1.0
    A[:5, 6] = -np.array([1.0, 0.0, p.b * sp, 0.0, 0.0])
    A[5:, :4] = J[:, 1:]
    z = np.linalg.solve(A, np.concatenate([Q - h, -drift]))  # a_des = 0 on a line at v_f
    P_f = z[6] * (v + p.b * sp * dpsi)
    P_a = z[4] * thd[0] + z[5] * thd[1]
    return np.array([dy, dpsi, z[0], z[1], P_ext, P_f, P_a])


def _states(rng, n):
    for _ in range(n):
        t = float(rng.uniform(0.0, 8.0))
        s = np.concatenate([rng.normal(0.0, 0.02, 2), rng.normal(0.0, 0.2, 2),
                            rng.normal(0.0, 5.0, 3)])
        yield t, s


@pytest.mark.parametrize("contact", ["unilateral", "bilateral"])
def test_rhs_against_dense_servo_system(contact):
    """ServoProblem.rhs (pinmm's own force set: the fast point-force sum and the fused servo
    kernel) equals the dense 7x7 solve to 1e-12 (relative to each entry's scale)."""
    rng = np.random.default_rng(16)
    p = pinmm.Params(U0=0.05)
    mm = pinmm.MobileManipulator(p)
    prob = ServoProblem(mm, pinmm.example_task(1).resolved(p), contact=contact)
    prob.set_reference(0.0, np.zeros(7))
    nfev = prob.nfev
    for t, s in _states(rng, 30):
        ds = prob.rhs(t, s, Mode())
        ref = _dense_servo(mm, p, t, s)
        assert type(ds) is np.ndarray and ds.shape == (7,)
        np.testing.assert_allclose(ds, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    assert prob.nfev == nfev + 30  # the integrator's calls are counted


def test_rhs_with_a_users_point_force_takes_the_general_path():
    """A user's vertical spring-damper (a VehiclePointForce, summed by the generic loop):
    ServoProblem.rhs equals the dense solve with the spring's force added to Q and its power
    to the external power."""
    rng = np.random.default_rng(7)
    p = pinmm.Params(U0=0.05)
    k, c, xb = 2.0e3, 40.0, 0.3
    road = pinmm.MobileManipulator(p).forces.road
    mm = pinmm.MobileManipulator(p, forces=[SpringDamper(k, c, xb, road)])
    prob = ServoProblem(mm, pinmm.example_task(1).resolved(p))
    prob.set_reference(0.0, np.zeros(7))
    for t, s in _states(rng, 10):
        ref = _dense_servo(mm, p, t, s, extra=[(k, c, xb)])
        np.testing.assert_allclose(prob.rhs(t, s, Mode()), ref, rtol=1e-12,
                                   atol=1e-12 * np.abs(ref).max())


def test_evaluate_matches_rhs_and_counts_only_the_integrators_calls():
    """evaluate(full=False) is rhs; evaluate(full=True) gives the same ds (not counted in
    nfev) and its row's accelerations and torques are the dense solve's."""
    rng = np.random.default_rng(3)
    p = pinmm.Params(U0=0.05)
    mm = pinmm.MobileManipulator(p)
    prob = ServoProblem(mm, pinmm.example_task(1).resolved(p))
    prob.set_reference(0.0, np.zeros(7))
    for t, s in _states(rng, 5):
        n0 = prob.nfev
        ds_full, st = prob.evaluate(t, s, full=True)
        assert prob.nfev == n0
        assert np.array_equal(ds_full, prob.evaluate(t, s)) and prob.nfev == n0 + 1
        ref = _dense_servo(mm, p, t, s)
        np.testing.assert_allclose(st.qdd[1:3], ref[2:4], rtol=1e-12, atol=1e-12)
        assert st.power[2] == ds_full[6] and st.power[1] == ds_full[5]


@pytest.mark.parametrize("n", [2, 3])
def test_fused_servo_kernel_against_dense_solve(n):
    """kernels.servo_rhs (Schur complement, determinant, solve, power in one function) solves
    the servo system built densely from a random SPD mass matrix, task rows J, e and b (n arm
    joints), and refuses a singular Schur complement."""
    rng = np.random.default_rng(n)
    k = kernels_for(n)
    K = 3 + n
    for _ in range(20):
        A0 = rng.normal(size=(K, K))
        M = A0 @ A0.T + K * np.eye(K)
        J = rng.normal(size=(n, K))
        e, b, thd = rng.normal(size=n), rng.normal(size=K), rng.normal(size=n)
        bs = float(rng.normal(0.0, 0.3))
        G = np.linalg.inv(J[:, 3:])
        detS, rcond, sol = k.servo_rhs(M.tolist(), bs, G.tolist(), J.tolist(), e.tolist(),
                                       b.tolist(), thd.tolist(), SINGULAR_RCOND)
        A = np.zeros((K + n, K + n))
        A[:K, :K - 1] = M[:, 1:]
        for i in range(n):
            A[3 + i, K - 1 + i] = -1.0
        A[:K, -1] = -np.array([1.0, 0.0, bs] + [0.0] * n)
        A[K:, :K - 1] = J[:, 1:]
        z = np.linalg.solve(A, np.concatenate([-b, e]))
        ydd, psidd, thdd, f, tau, P_a = sol
        got = np.array([ydd, psidd, *thdd, *tau, f])
        np.testing.assert_allclose(got, z, rtol=1e-10, atol=1e-11 * np.abs(z).max())
        assert P_a == pytest.approx(float(np.dot(z[2 + n:2 + 2 * n], thd)), rel=1e-10, abs=1e-12)
        # det S: the effective inertia on (ydd, psidd) by matrix algebra: rows y and
        # psi - b sin(psi) x (no traction, no torque) with the arm's G (e - J_v a_b)
        P = np.zeros((2, K))
        P[0, 1], P[1, 2], P[1, 0] = 1.0, 1.0, -bs
        S = P @ M[:, 1:3] - P @ M[:, 3:] @ G @ J[:, 1:3]
        assert detS == pytest.approx(np.linalg.det(S), rel=1e-10)
        assert rcond == pytest.approx(2.0 * abs(np.linalg.det(S)) / np.sum(S * S), rel=1e-10)
    # a singular Schur complement: no solve
    M = np.eye(K)
    J = np.zeros((n, K))
    J[:, 3:] = np.eye(n)
    J[:, 1] = 1.0  # y moves the end effector as the arm's joints do
    detS, rcond, sol = k.servo_rhs(M.tolist(), 0.0, np.eye(n).tolist(), J.tolist(), [0.0] * n,
                                   [0.0] * K, [0.0] * n, 1e300)
    assert sol is None and rcond <= 1e300


def _sums_on_road(prob, seed: int, count: int):
    """(t, s, (x, y, psi, v, dy, dpsi, cp), the problem's point-force sum) at ``count`` random
    states with both wheels on the road."""
    p = prob.p
    rng = np.random.default_rng(seed)
    for _ in range(count):
        t = float(rng.uniform(0.0, 8.0))
        y, psi, dy, dpsi = rng.normal(0.0, 0.05, 4).tolist()
        pose = (p.v * t, y, psi, p.v, dy, dpsi, math.cos(psi))
        s = np.array([y, psi, dy, dpsi, 0.0, 0.0, 0.0])
        yield t, s, pose, prob._point_forces((False, False), t, s, 7, *pose)


def test_point_force_sum_against_the_force_law():
    """contact.point_force_sum for pinmm's own set (rear, front suspension, weight
    compensation): the total force, its moment and the external power from the springs'
    law written out; an airborne wheel goes through the general sum (the airborne force
    -N_s,i); a set with a user's element is summed by the general loop."""
    p = pinmm.Params(U0=0.05)
    mm = pinmm.MobileManipulator(p)
    prob = ServoProblem(mm, pinmm.example_task(1).resolved(p))
    contact = prob.contact
    W = p.m_B * p.g
    for t, s, (x, y, psi, v, dy, dpsi, cp), (Fv, Mv, P, Fp, dZ) in _sums_on_road(prob, 5, 20):
        F1, F2 = _suspension(p, x, y, psi, v, dy, dpsi)
        assert Fv == pytest.approx(F1 + F2 + W, rel=1e-13)
        assert Mv == pytest.approx(-p.b * F1 + (p.a - p.b) * F2, rel=1e-12, abs=1e-9)
        assert P == pytest.approx(F1 * (dy - p.b * cp * dpsi) + F2 * (dy + (p.a - p.b) * cp
                                                                      * dpsi), rel=1e-12,
                                  abs=1e-9)
        assert Fp[:2] == pytest.approx([F1, F2], rel=1e-13) and dZ == ()
        # the rear wheel airborne (with damping: its height is a state)
        s_air = np.append(s, 0.01)
        Fv, Mv, P, Fp, dZ = prob._point_forces((True, False), t, s_air, 7, x, y, psi, v, dy,
                                               dpsi, cp)
        N1 = p.static_preload[0]
        assert Fp[0] == -N1 and Fv == pytest.approx(-N1 + F2 + W, rel=1e-13) and len(dZ) == 1
    # a user's element: the general loop, with its force in the sums
    road = mm.forces.road
    extra = SpringDamper(1.0e3, 0.0, 0.2, road)
    summed = contact.point_force_sum(prob._pf + (extra,), prob._pf_work + (True,))
    t, y, psi, dy, dpsi = 1.3, 0.01, 0.02, 0.1, -0.2
    x = p.v * t
    Fv, Mv, P, Fp, _ = summed((False, False), t, None, 7, x, y, psi, p.v, dy, dpsi,
                              math.cos(psi))
    F1, F2 = _suspension(p, x, y, psi, p.v, dy, dpsi)
    Fe = 1.0e3 * (p.U0 * math.sin(2.0 * math.pi * (x + 0.2) / p.wavelength) - y - 0.2 * psi)
    assert len(Fp) == 4 and Fp[3] == pytest.approx(Fe, rel=1e-12)
    assert Fv == pytest.approx(F1 + F2 + W + Fe, rel=1e-13)


def test_problem_with_the_fast_sums_pickles():
    """A servo problem (its bound point-force sum included) goes to a process pool: pickled
    and back, it gives the same right-hand side to the bit."""
    import pickle
    p = pinmm.Params(U0=0.05)
    prob = ServoProblem(pinmm.MobileManipulator(p), pinmm.example_task(1).resolved(p))
    prob.set_reference(0.0, np.zeros(7))
    back = pickle.loads(pickle.dumps(prob))
    s = np.array([0.01, 0.02, 0.1, 0.05, 0.0, 0.0, 0.0])
    assert np.array_equal(back.rhs(1.3, s, Mode()), prob.rhs(1.3, s, Mode()))


@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
def test_fused_point_force_sums_on_other_roads_and_deflections(deflection):
    """The fused sum of pinmm's own set for the other variants (a road that is not one
    harmonic: its height and slope through the road; the exact deflection; no weight
    compensation without interaction) against the suspension law written out from the
    road's height and slope, and picklable where it was never compiled (a process pool's
    worker compiles it when the problem arrives)."""
    import pickle

    from pinmm.system import contact as contact_module
    p = pinmm.Params()
    road = pinmm.road.HarmonicSumRoad((0.03, 0.01), (4.0, 1.3), (0.2, -0.5))
    mm = pinmm.MobileManipulator(p, deflection=deflection, road=road)
    for interaction in (True, False):
        prob = ServoProblem(mm, pinmm.example_task(1).resolved(p), interaction=interaction)
        W = p.m_B * p.g if interaction else 0.0
        for _, _, (x, y, psi, v, dy, dpsi, cp), (Fv, Mv, P, Fp, dZ) in _sums_on_road(
                prob, 11, 10):
            F, w = [], []
            for k, c, xb in ((p.k1, p.c1, -p.b), (p.k2, p.c2, p.a - p.b)):
                X = np.array([x + xb])
                U, dU = float(road.height(X)[0]), float(road.slope(X)[0]) * v
                if deflection == "exact":
                    sd, dsd = xb * math.sin(psi), xb * math.cos(psi) * dpsi
                else:
                    sd, dsd = xb * psi, xb * dpsi
                F.append(k * (U - y - sd) + c * (dU - dy - dsd))
                w.append(dy + xb * cp * dpsi)
            assert Fp[:2] == pytest.approx(F, rel=1e-13, abs=1e-9) and dZ == ()
            assert len(Fp) == (3 if interaction else 2)
            assert Fv == pytest.approx(F[0] + F[1] + W, rel=1e-13, abs=1e-9)
            assert Mv == pytest.approx(-p.b * F[0] + (p.a - p.b) * F[1], rel=1e-12, abs=1e-9)
            assert P == pytest.approx(F[0] * w[0] + F[1] * w[1], rel=1e-12, abs=1e-9)
        # unpickled where the fused sum is not compiled yet (it is compiled on arrival)
        if interaction:
            prob.set_reference(0.0, np.zeros(7))
        data = pickle.dumps(prob)
        name = prob._point_forces.func.__name__
        assert name == f"_own_sum_RR{'EE' if deflection == 'exact' else 'SS'}" \
            f"{'W' if interaction else 'N'}"
        del vars(contact_module)[name]
        back = pickle.loads(data)
        s = np.array([0.01, 0.02, 0.1, 0.05, 0.0, 0.0, 0.0])
        assert np.array_equal(back.rhs(1.3, s, Mode()), prob.rhs(1.3, s, Mode()))
