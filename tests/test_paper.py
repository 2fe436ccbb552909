"""The paper's closed-form equations (pinmm.paper) against Pinocchio (pinmm.MobileManipulator).

* Every corrected equation matches Pinocchio at random states AND random parameters (c != e,
  l1 != l2, m1 != m2, random g, c of either sign), including a nonzero forward acceleration
  ddx, to a normwise relative tolerance of 1e-10 (max |mine - ref| <= 1e-10 max |ref| over the
  sample).
* Every printed equation listed as erroneous in docs/errata.md differs from Pinocchio by more
  than 1e-3 (normwise relative), and the difference is exactly the erratum term stated in the
  errata (so the erratum is real and fully identified).
* Every printed equation that is not erroneous matches Pinocchio (with ddx = 0, the paper's
  constant forward speed).

The Pinocchio references are the public API of MobileManipulator (end_effector,
inverse_dynamics, interaction_wrench, suspension_forces, actuation) and, for the Appendix-A
accelerations, Pinocchio's classical frame accelerations on a copy of ``mm.model`` with frames
added at the arm base and the link mass points. Accelerations follow Craig's trick: the
reference adds +g along world Y, as the paper's formulas do.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm import paper as P

from pinocchio_reference import CraigReference

N_STATES = 60
RTOL = 1e-10      # normwise relative tolerance for "matches"
MIN_REL = 1e-3    # normwise relative difference for "differs"
LOCAL = pin.ReferenceFrame.LOCAL


# ------------------------------------------------------------------------------- sampling
def _distinct(rng, lo, hi, other, gap):
    """A uniform sample in [lo, hi] at least ``gap`` away from ``other``."""
    while True:
        x = rng.uniform(lo, hi)
        if abs(x - other) >= gap:
            return x


def random_params(rng) -> pinmm.Params:
    """Random physical parameters with c != e, l1 != l2, m1 != m2 (no symmetric values)."""
    a = rng.uniform(0.6, 1.6)
    c = rng.uniform(-0.3, 0.4)
    while abs(c) < 0.03:
        c = rng.uniform(-0.3, 0.4)
    e = _distinct(rng, -0.3, 0.4, c, 0.05)
    while abs(e) < 0.03 or abs(abs(e) - abs(c)) < 0.03:
        e = _distinct(rng, -0.3, 0.4, c, 0.05)
    l1 = rng.uniform(0.3, 1.0)
    m1 = rng.uniform(1.0, 6.0)
    return pinmm.Params(
        m_B=rng.uniform(10, 50), I_G=rng.uniform(0.5, 5), a=a, b=rng.uniform(0.1, 0.9) * a,
        c=c, e=e, k1=rng.uniform(500, 3000), k2=rng.uniform(500, 3000),
        c1=rng.uniform(20, 200), c2=rng.uniform(20, 200),
        l1=l1, l2=_distinct(rng, 0.3, 1.0, l1, 0.05),
        m1=m1, m2=_distinct(rng, 1.0, 6.0, m1, 0.3),
        U0=rng.uniform(0.005, 0.05), wavelength=rng.uniform(0.2, 2.0),
        v=rng.uniform(0.05, 1.0), v_f=rng.uniform(0.05, 1.0), g=rng.uniform(9.0, 10.5))


def random_state(rng, forward_acc=True):
    """q, qd, qdd [SI]; qdd[0] (= ddx) is zero when forward_acc is False (paper: x = v t)."""
    q = np.array([rng.uniform(-2, 2), rng.uniform(-0.1, 0.1), rng.uniform(-0.5, 0.5),
                  rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi)])
    qd = rng.uniform(-2, 2, 5)
    qdd = rng.uniform(-5, 5, 5)
    if not forward_acc:
        qdd[0] = 0.0
    return q, qd, qdd


class Ref(CraigReference):
    """Pinocchio reference quantities for one parameter set."""

    def acc(self, q, qd, qdd):
        return self.accelerations(q, qd, qdd)


def _cases(seed, n=N_STATES, forward_acc=True):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        p = random_params(rng)
        q, qd, qdd = random_state(rng, forward_acc)
        out.append((p, Ref(p), q, qd, qdd, rng.uniform(-1, 1), rng.uniform(0, 2),
                    rng.uniform(0, 10)))
    return out


@pytest.fixture(scope="module")
def cases():
    """60 (params, reference, q, qd, qdd, alpha, beta, t) with ddx != 0 (seed 11)."""
    return _cases(11)


@pytest.fixture(scope="module")
def cases0():
    """60 cases with ddx = 0 (the paper's x = v t), for the printed equations (seed 12)."""
    return _cases(12, forward_acc=False)


def kw(q, qd, qdd, *names, ddx=True):
    """Keyword arguments of the paper's functions from minimal coordinates."""
    full = dict(x=q[0], y=q[1], psi=q[2], theta1=q[3], theta2=q[4], dx=qd[0], dy=qd[1],
                dpsi=qd[2], dtheta1=qd[3], dtheta2=qd[4], ddx=qdd[0], ddy=qdd[1],
                ddpsi=qdd[2], ddtheta1=qdd[3], ddtheta2=qdd[4])
    sel = {n: full[n] for n in names}
    if ddx:
        sel["ddx"] = qdd[0]
    return sel


ARGS = {
    "7": ("psi", "dpsi", "ddy", "ddpsi"),
    "A4": ("psi", "theta1", "dpsi", "ddy", "ddpsi"),
    "A8": ("psi", "theta1", "dpsi", "dtheta1", "ddy", "ddpsi", "ddtheta1"),
    "A13": ("psi", "theta1", "theta2", "dpsi", "dtheta1", "ddy", "ddpsi", "ddtheta1"),
    "A15": ("psi", "theta1", "theta2", "dpsi", "dtheta1", "dtheta2", "ddy", "ddpsi",
            "ddtheta1", "ddtheta2"),
    "A20": ("psi", "theta1", "theta2", "dpsi", "dtheta1", "ddy", "ddpsi", "ddtheta1",
            "ddtheta2"),
}
for _k in ("A22", "A24", "9", "11", "12"):
    ARGS[_k] = ARGS["A15"]


def reference(name, case):
    """Pinocchio's value of the quantity of equation ``name`` at ``case``."""
    p, ref, q, qd, qdd, alpha, beta, t = case
    mm = ref.mm
    if name in ("7", "A4", "A8", "A13", "A15"):
        a = ref.acc(q, qd, qdd)
        return {"7": a["0"], "A4": a["1"], "A8": p.m1 * a["c1"], "A13": a["2"],
                "A15": a["c2"]}[name]
    if name == "A22":  # 1f1 = R(theta1)^T [fx, fy]
        fx, fy, _ = mm.interaction_wrench(q, qd, qdd)
        c, s = np.cos(q[3]), np.sin(q[3])
        return np.array([c * fx + s * fy, -s * fx + c * fy, 0.0])
    if name == "A20":
        return mm.inverse_dynamics(q, qd, qdd)[4]
    if name in ("9", "A24"):
        return mm.inverse_dynamics(q, qd, qdd)[3]
    if name == "11":
        return mm.interaction_wrench(q, qd, qdd)[0]
    if name == "12":
        return mm.interaction_wrench(q, qd, qdd)[1]
    if name == "14":
        return mm.actuation(q, qd, qdd)[2]
    if name in ("16", "18"):  # residual Q - (M qdd + h) of the y / psi rows
        ID = mm.inverse_dynamics(q, qd, qdd)
        F1, F2 = mm.suspension_forces(q, qd)
        if name == "16":
            return F1 + F2 - ID[1]
        psi = q[2]
        return (-p.b * np.cos(psi) * F1 + (p.a - p.b) * np.cos(psi) * F2
                + ID[0] * p.b * np.sin(psi) - ID[2])
    ee = mm.end_effector(q)
    if name == "20":
        return ee[0]
    if name == "21":
        return ee[1]
    if name == "24":
        return ee[1] - alpha * ee[0] - beta
    if name == "25":
        return ee[0] - p.v_f * t * np.cos(np.arctan(alpha))
    raise KeyError(name)


def evaluate(name, case, printed=False, **extra):
    """The paper's value of equation ``name`` (corrected, or printed) at ``case``. The
    vehicle equations take the Pinocchio interaction wrench and traction as inputs, so that
    each test checks one equation only."""
    p, ref, q, qd, qdd, alpha, beta, t = case
    fn = getattr(P, f"eq{name}{'_printed' if printed else ''}")
    if name in ARGS:
        return fn(p, **kw(q, qd, qdd, *ARGS[name], ddx=not printed), **extra)
    mm = ref.mm
    fx, fy, tau1 = mm.interaction_wrench(q, qd, qdd)
    f = mm.actuation(q, qd, qdd)[2]
    U = P.road_inputs(p, q[0], qd[0])
    x, y, psi, t1, t2 = q
    if name == "14":
        return fn(p, psi, fx, fy) if printed else fn(p, psi, fx, fy, ddx=qdd[0])
    if name == "16":
        return fn(p, y, psi, qd[1], qd[2], qdd[1], fx, fy, *U)
    if name == "18":
        return fn(p, y, psi, qd[1], qd[2], qdd[2], fx, fy, tau1, f, *U)
    if name == "20":
        return fn(p, x, psi, t1, t2, **extra)
    if name == "21":
        return fn(p, y, psi, t1, t2)
    if name == "24":
        return fn(p, x, y, psi, t1, t2, alpha, beta)
    if name == "25":
        return fn(p, x, psi, t1, t2, t, alpha, **extra)
    raise KeyError(name)


def _stack(values):
    return np.array([np.atleast_1d(np.asarray(v, dtype=float)) for v in values])


def assert_matches(mine, ref):
    mine, ref = _stack(mine), _stack(ref)
    err = np.max(np.abs(mine - ref))
    scale = np.max(np.abs(ref))
    assert scale > 0.0
    assert err <= RTOL * scale, f"max abs error {err:.3e} > {RTOL} * {scale:.3e}"


def rel_diff(mine, ref):
    mine, ref = _stack(mine), _stack(ref)
    return np.max(np.abs(mine - ref)) / np.max(np.abs(ref))


ALL = ["7", "A4", "A8", "A13", "A15", "A20", "A22", "A24", "9", "11", "12", "14", "16", "18",
       "20", "21", "24", "25"]
CORRECT_AS_PRINTED = ["7", "A8", "A15", "11", "12", "14", "16", "18", "20", "24", "25"]


# ------------------------------------------------------------------------------- corrected
@pytest.mark.parametrize("name", ALL)
def test_corrected_matches_pinocchio(name, cases):
    """Corrected equation == Pinocchio at random states and parameters, ddx != 0."""
    assert_matches([evaluate(name, c) for c in cases], [reference(name, c) for c in cases])


@pytest.mark.parametrize("name", ALL)
def test_corrected_matches_pinocchio_constant_speed(name, cases0):
    """Same with ddx = 0, the paper's prescribed x = v t."""
    assert_matches([evaluate(name, c) for c in cases0], [reference(name, c) for c in cases0])


def test_convenience_functions(cases):
    """interaction_wrench, joint_torques, vehicle_equations, end_effector vs Pinocchio."""
    W, Wr, T, Tr, R, Rr, E, Er, S, Sr = ([] for _ in range(10))
    for p, ref, q, qd, qdd, *_ in cases:
        mm = ref.mm
        W.append(P.interaction_wrench(p, q, qd, qdd))
        Wr.append(mm.interaction_wrench(q, qd, qdd))
        T.append(P.joint_torques(p, q, qd, qdd))
        Tr.append(mm.actuation(q, qd, qdd)[:2])
        U = P.road_inputs(p, q[0], qd[0])
        S.append(P.suspension_forces(p, q[1], q[2], qd[1], qd[2], *U))
        Sr.append(mm.suspension_forces(q, qd))
        res = P.vehicle_equations(p, q, qd, qdd, *U)
        assert res.r14 == 0.0
        ID = mm.inverse_dynamics(q, qd, qdd)
        F1, F2 = mm.suspension_forces(q, qd)
        psi = q[2]
        R.append([res.f, res.r16, res.r18])
        Rr.append([ID[0], F1 + F2 - ID[1],
                   -p.b * np.cos(psi) * F1 + (p.a - p.b) * np.cos(psi) * F2
                   + ID[0] * p.b * np.sin(psi) - ID[2]])
        E.append(P.end_effector(p, q))
        Er.append(mm.end_effector(q))
    for mine, ref in ((W, Wr), (T, Tr), (S, Sr), (R, Rr), (E, Er)):
        assert_matches(mine, ref)


def test_vehicle_equations_given_traction(cases):
    """With a traction f given, r14 = f - f_balance and r18 shifts by (f - f_bal) b sin psi."""
    for p, ref, q, qd, qdd, *_ in cases[:N_STATES]:
        U = P.road_inputs(p, q[0], qd[0])
        solved = P.vehicle_equations(p, q, qd, qdd, *U)
        given = P.vehicle_equations(p, q, qd, qdd, *U, f=solved.f + 10.0)
        assert given.r14 == pytest.approx(10.0, rel=1e-12)
        assert given.r16 == solved.r16
        assert given.r18 == pytest.approx(solved.r18 + 10.0 * p.b * np.sin(q[2]),
                                          rel=1e-10, abs=1e-10 * abs(solved.r18) + 1e-12)


def test_vehicle_equations_vanish_on_a_motion(cases):
    """At the accelerations of Pinocchio's forward dynamics (suspension + traction that keeps
    ddx = 0 + the joint torques), the residuals of (14), (16), (18) are zero."""
    for p, ref, q, qd, qdd, *_ in cases:
        mm = ref.mm
        tau1, tau2 = 3.0 * np.cos(q[3]), -2.0 * np.sin(q[4])  # arbitrary torques [N m]
        F1, F2 = mm.suspension_forces(q, qd)
        psi = q[2]
        Qs = np.array([0.0, F1 + F2, (-p.b * F1 + (p.a - p.b) * F2) * np.cos(psi), 0, 0])
        # unknowns: qdd (with qdd[0] = 0) and f: solve M qdd + h = Qs + f B + tau
        M, h = mm.mass_matrix(q), mm.bias_forces(q, qd)
        B = np.array([1.0, 0.0, p.b * np.sin(psi), 0.0, 0.0])
        A = np.column_stack([M[:, 1:], -B])
        sol = np.linalg.solve(A, Qs + np.array([0, 0, 0, tau1, tau2]) - h)
        acc = np.concatenate([[0.0], sol[:4]])
        U = P.road_inputs(p, q[0], qd[0])
        res = P.vehicle_equations(p, q, qd, acc, *U, f=sol[4])
        scale = max(abs(F1), abs(F2), abs(sol[4]), 1.0)
        assert abs(res.r14) <= RTOL * scale
        assert abs(res.r16) <= RTOL * scale
        assert abs(res.r18) <= RTOL * scale * (p.a + abs(p.c) + abs(p.e))
        t1, t2 = P.joint_torques(p, q, qd, acc)
        assert t1 == pytest.approx(tau1, rel=1e-9, abs=1e-9)
        assert t2 == pytest.approx(tau2, rel=1e-9, abs=1e-9)


def test_tau1_expanded_equals_recursion(cases):
    """Eq. (9) (expanded) equals the recursion (A-23)/(A-24)."""
    a = [evaluate("9", c) for c in cases]
    b = [evaluate("A24", c) for c in cases]
    assert_matches(a, b)


# ------------------------------------------------------------------------------- printed
@pytest.mark.parametrize("name", CORRECT_AS_PRINTED)
def test_printed_correct_equations_match(name, cases0):
    """Printed equations without a genuine error match Pinocchio (ddx = 0)."""
    assert_matches([evaluate(name, c, printed=True) for c in cases0],
                   [reference(name, c) for c in cases0])


def _erratum(name, case):
    """printed - correct, the erratum term stated in docs/errata.md."""
    p, ref, q, qd, qdd, *_ = case
    x, y, psi, t1, t2 = q
    dpsi, ddpsi, ddt1 = qd[2], qdd[2], qdd[3]
    h, gam = P.h_gamma(p)
    G = p.g + qdd[1]
    return {
        "9": -p.l1 * h * (p.m1 + 2 * p.m2) * dpsi**2 * np.sin(t1 - gam),
        "A4": np.array([0.0, -2 * h * ddpsi * np.sin(t1) * np.sin(gam), 0.0]),
        "A13": G * (np.sin(t1 + t2 - gam) - np.sin(t1 + t2 + psi)),
        "A20": -p.m2 * h * p.l2 * dpsi**2 * np.sin(t1 + t2 - gam),
        "A22": np.array([0.0, -p.m1 * p.l1 * (ddpsi + ddt1), 0.0]),
        "21": -(p.c + p.e) * np.cos(psi),
    }[name]


ERRONEOUS = ["9", "A4", "A13", "A20", "A22", "21"]


@pytest.mark.parametrize("name", ERRONEOUS)
def test_printed_erroneous_equations_differ(name, cases0):
    """Printed equations flagged in the errata differ measurably from Pinocchio, and the
    difference is exactly the stated erratum term."""
    printed = [evaluate(name, c, printed=True) for c in cases0]
    ref = [reference(name, c) for c in cases0]
    if name == "A13":  # only the x-row of is legible
        assert all(np.isnan(v[1]) for v in printed)
        printed = [v[0] for v in printed]
        ref = [r[0] for r in ref]
    assert rel_diff(printed, ref) > MIN_REL
    diff = [np.asarray(a) - np.asarray(b) for a, b in zip(printed, ref)]
    assert_matches(diff, [_erratum(name, c) for c in cases0])


def test_printed_erroneous_at_table_I():
    """The errata are real for the paper's own Table I parameters too (c = e, l1 = l2)."""
    p = pinmm.Params()
    ref = Ref(p)
    rng = np.random.default_rng(2001)
    cs = []
    for _ in range(N_STATES):
        q, qd, qdd = random_state(rng, forward_acc=False)
        cs.append((p, ref, q, qd, qdd, 0.0, 1.2, 0.0))
    for name in ERRONEOUS:
        printed = [np.atleast_1d(evaluate(name, c, printed=True))[0 if name == "A13" else
                                                                   slice(None)] for c in cs]
        refs = [np.atleast_1d(reference(name, c))[0 if name == "A13" else slice(None)]
                for c in cs]
        assert rel_diff(printed, refs) > MIN_REL, name


@pytest.mark.parametrize("name, extra", [("11", {"ocr_literal": True}),
                                         ("20", {"ocr_literal": True}),
                                         ("25", {"ocr_literal": True})])
def test_ocr_literal_readings_differ(name, extra, cases0):
    """Read literally, the OCR glitches of (11), (20), (25) would be wrong; repaired, they
    match (see test_printed_correct_equations_match)."""
    assert rel_diff([evaluate(name, c, printed=True, **extra) for c in cases0],
                    [reference(name, c) for c in cases0]) > MIN_REL


def test_A24_print_is_missing():
    with pytest.raises(NotImplementedError):
        P.eqA24_printed(pinmm.Params(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_h_gamma():
    p = dataclasses.replace(pinmm.Params(), c=-0.3, e=0.1)
    h, gam = P.h_gamma(p)
    assert h * np.cos(gam) == pytest.approx(-0.3, abs=1e-15)
    assert h * np.sin(gam) == pytest.approx(0.1, abs=1e-15)


def test_road_inputs_match_model_road():
    """road_inputs = the model's default HarmonicRoad under the nominal wheel positions."""
    p = pinmm.Params()
    road = pinmm.HarmonicRoad(p.U0, p.wavelength)
    rng = np.random.default_rng(5)
    for x, dx in rng.uniform(-3, 3, (N_STATES, 2)):
        U1, U2, dU1, dU2 = P.road_inputs(p, x, dx)
        X1, X2 = x - p.b, x + p.a - p.b
        assert (U1, U2) == pytest.approx((road.height(X1), road.height(X2)), abs=1e-15)
        assert (dU1, dU2) == pytest.approx((road.slope(X1) * dx, road.slope(X2) * dx),
                                           abs=1e-14)


def test_generalized_forces_and_forward_dynamics_equal_pinocchio():
    """The hand-derived inverse and forward dynamics equal Pinocchio's RNEA and ABA."""
    import pinmm
    from pinmm import paper as P
    rng = np.random.default_rng(515)
    for _ in range(10):
        a = rng.uniform(0.6, 1.5)
        p = pinmm.Params(m_B=rng.uniform(10, 30), I_G=rng.uniform(0.5, 3), a=a,
                         b=rng.uniform(0.2, 0.8) * a, c=rng.uniform(-0.3, 0.3),
                         e=rng.uniform(0.05, 0.4), l1=rng.uniform(0.3, 1), l2=rng.uniform(0.3, 1),
                         m1=rng.uniform(1, 6), m2=rng.uniform(1, 6))
        mm = pinmm.MobileManipulator(p)
        for _ in range(10):
            q = rng.uniform(-np.pi, np.pi, 5)
            qd, qdd = rng.normal(0, 2, 5), rng.normal(0, 5, 5)
            ref = mm.inverse_dynamics(q, qd, qdd)
            got = P.generalized_forces(p, q, qd, qdd)
            assert np.max(np.abs(got - ref)) / max(1, np.max(np.abs(ref))) < 1e-10
            tau = rng.normal(0, 30, 5)
            ref = mm.forward_dynamics(q, qd, tau)
            got = P.forward_dynamics(p, q, qd, tau)
            assert np.max(np.abs(got - ref)) / max(1, np.max(np.abs(ref))) < 1e-10
