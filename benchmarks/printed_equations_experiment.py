"""Does the paper's Example 1 result come from its printed (erroneous) equations?

The paper (Naderi, Meghdari & Durali, Robotica 19, 2001, Section VI) reports that dynamic
interaction raises the steady-state amplitudes of Example 1 (alpha = 0, beta = 1.2 m, Table I,
v = v_f = 0.3 m/s) by y +65 %, psi +23 %, theta1 +62 %, theta2 +142 %; the model of MODEL.md
(pinmm) gives about +8.7, +3.0, +1.9, +12.5 %. Hypothesis: the paper's program used its
printed equations, which contain errors (docs/errata.md). This script tests it.

It simulates Example 1 with an independent harness built only on the closed-form equations of
:mod:`pinmm.paper` (numpy), not on Pinocchio:

* the vehicle: Eqs. (16) and (18) (``eq16_printed`` / ``eq18_printed``; identical to the
  corrected ones), with the traction f of Eq. (14);
* the interaction wrench (fx, fy, tau1): either the expanded Eqs. (9), (11), (12), printed or
  corrected, or the Newton-Euler recursion of Appendix A ((A-4), (A-8), (A-13), (A-15), (A-20),
  (A-22), (A-23)/(A-24)) with any subset of its printed errata switched on;
* the arm: on the line by the inverse kinematics (``pinmm.kinematics.arm_inverse_kinematics``, which
  solves Eqs. (24)-(25)); its rates and accelerations either
  (a) exact, from the velocity and acceleration of the end effector (analytic Jacobian of
      Eqs. (20)-(21), checked against ``MobileManipulator.end_effector_jacobian`` and
      ``end_effector_acceleration``). The arm accelerations are then affine in (ydd, psidd),
      and so are the residuals of (16), (18): ydd, psidd are solved from that 2x2 linear
      system at every right-hand side, and (y, psi, dy, dpsi) is integrated by scipy's
      solve_ivp (DOP853, rtol 1e-10, atol 1e-12);
  (b) the paper's Section V scheme (0.01 s steps, arm rates and accelerations by finite
      differences of the inverse kinematics, iterated until the changes fall below
      epsilon = 0.01), written like ``pinmm.paper_scheme.run_paper`` but on the paper's
      equations.

Verification first: with the corrected equations, (a) must reproduce
``pinmm.simulate(..., method="exact")`` and (b) ``pinmm.simulate(..., method="paper")``
(y, psi, theta1, theta2 on the 0.01 s grid); the script stops if they do not.

Amplitude: ``pinmm.studies.amplitude`` (half peak-to-peak) over the last 4 s of a 10 s run;
change = (with - without) / without. Alternative readings of the paper's setup that are NOT
errata (other windows, other initial state, "without interaction" = the arm's static weight
still acting, the other elbow branch, amplitude as the peak deviation from the undisturbed
state) are run on the corrected equations and labelled as such. Nothing is fitted to the
paper's numbers.

Usage: python benchmarks/printed_equations_experiment.py
Writes benchmarks/results/printed_equations.json.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import pinmm  # noqa: E402
from pinmm import paper as PP  # noqa: E402
from pinmm.studies import amplitude  # noqa: E402
from pinmm.errors import ReachError, SingularityError  # noqa: E402
from pinmm.params import Params  # noqa: E402
from pinmm.simulate import section_v_steps  # noqa: E402
from pinmm.kinematics import arm_inverse_kinematics
from pinmm.tasks import example_task  # noqa: E402
from _common import write_json  # noqa: E402

P = Params()
TASK = example_task(1).resolved(P)
T_END, DT = 10.0, 0.01
GRID = np.arange(int(round(T_END / DT)) + 1) * DT
WINDOW = 4.0
PAPER = {"y": 65.0, "psi": 23.0, "theta1": 62.0, "theta2": 142.0}
OUT = ("y", "psi", "theta1", "theta2")
RTOL, ATOL = 1e-10, 1e-12
H_, GAM = PP.h_gamma(P)
# trial values of (ydd, psidd): the wrench and the residuals of (16), (18) are affine in them
ZY = np.array([0.0, 1.0, 0.0])
ZP = np.array([0.0, 0.0, 1.0])


# ---------------------------------------------------------------------------------------------
# Interaction wrenches (fx, fy, tau1): the force/torque of the base on link 1 at {0}, in {0}
# ---------------------------------------------------------------------------------------------
def wrench_expanded(eq9, eq11, eq12):
    """Wrench from the expanded Eqs. (9), (11), (12) (printed or corrected functions)."""
    def w(psi, th1, th2, dpsi, dth1, dth2, ddy, ddpsi, ddth1, ddth2):
        a = (P, psi, th1, th2, dpsi, dth1, dth2, ddy, ddpsi, ddth1, ddth2)
        return eq11(*a), eq12(*a), eq9(*a)
    return w


def eq11_ocr_literal(*a):
    return PP.eq11_printed(*a, ocr_literal=True)


def _rot(angle, v):
    c, s = np.cos(angle), np.sin(angle)
    return c * v[0] - s * v[1], s * v[0] + c * v[1]


def wrench_appendix(errata=(), tau1_eq9_printed=False):
    """Wrench from the Newton-Euler recursion of Appendix A with the printed errata in
    ``errata`` switched on: "A4" (y-row of 1vdot1, propagated into 1F1), "A13" (gravity term
    of the x-row of 2vdot2, propagated into 2vdot_c2 and 2F2), "A20" (sign of the dpsi^2 term of
    tau2, propagated into tau1 by (A-23)), "A22" (sign of m1 l1/2 a1 in the y-row of 1f1).
    With ``tau1_eq9_printed`` tau1 is taken from the printed expanded Eq. (9) instead."""
    errata = set(errata)

    def w(psi, th1, th2, dpsi, dth1, dth2, ddy, ddpsi, ddth1, ddth2):
        l1, l2, m1, m2 = P.l1, P.l2, P.m1, P.m2
        w1, a1 = dpsi + dth1, ddpsi + ddth1
        w2, a2 = w1 + dth2, a1 + ddth2
        # link 1: (A-4) -> (A-8)
        A4 = PP.eqA4_printed if "A4" in errata else PP.eqA4
        acc1 = A4(P, psi, th1, dpsi, ddy, ddpsi)
        F1x = m1 * (acc1[0] - l1 / 2 * w1**2)
        F1y = m1 * (acc1[1] + l1 / 2 * a1)
        # link 2: (A-13) -> (A-15) -> 2F2 = 2f2
        acc2 = PP.eqA13(P, psi, th1, th2, dpsi, dth1, ddy, ddpsi, ddth1)
        acc2x = (PP.eqA13_printed(P, psi, th1, th2, dpsi, dth1, ddy, ddpsi, ddth1)[0]
                 if "A13" in errata else acc2[0])
        f2x = m2 * (acc2x - l2 / 2 * w2**2)
        f2y = m2 * (acc2[1] + l2 / 2 * a2)
        # tau2
        if "A20" in errata:
            tau2 = PP.eqA20_printed(P, psi, th1, th2, dpsi, dth1, ddy, ddpsi, ddth1, ddth2)
        else:
            tau2 = l2 / 2 * f2y
        f21x, f21y = _rot(th2, (f2x, f2y))
        # 1f1
        if "A22" in errata:
            f1 = PP.eqA22_printed(P, psi, th1, th2, dpsi, dth1, dth2, ddy, ddpsi, ddth1, ddth2)
            f1x, f1y = f1[0], f1[1]
        else:
            f1x, f1y = f21x + F1x, f21y + F1y
        # (A-23)/(A-24): tau1 = z of 1n1
        if tau1_eq9_printed:
            tau1 = PP.eq9_printed(P, psi, th1, th2, dpsi, dth1, dth2, ddy, ddpsi, ddth1, ddth2)
        else:
            tau1 = tau2 + l1 / 2 * F1y + l1 * f21y
        fx, fy = _rot(th1, (f1x, f1y))
        return fx, fy, tau1
    return w


def wrench_static(psi, th1, th2, dpsi, dth1, dth2, ddy, ddpsi, ddth1, ddth2):
    """Alternative reading: the arm's weight only (corrected Eqs. 9, 11, 12 with every rate
    and acceleration set to zero, at the current pose)."""
    z = 0.0 * np.asarray(ddy)
    a = (P, psi, th1, th2, 0.0, 0.0, 0.0, z, z, z, z)
    return PP.eq11(*a), PP.eq12(*a), PP.eq9(*a)


def wrench_none(psi, th1, th2, dpsi, dth1, dth2, ddy, ddpsi, ddth1, ddth2):
    """No interaction: the vehicle alone."""
    z = 0.0 * np.asarray(ddy)
    return z, z, z


# ---------------------------------------------------------------------------------------------
# Kinematics (Eqs. 20-21 corrected, 24-25): analytic Jacobian and bias acceleration
# ---------------------------------------------------------------------------------------------
def arm_kinematics(t, y, psi, dy, dpsi, elbow):
    """(th1, th2, dth1, dth2, Ge, Hm): the arm on the line at t, its rates from J qd = v_des,
    and its accelerations [ddth1, ddth2] = Ge - Hm @ [ydd, psidd] from J qdd + dJ qd = a_des."""
    pos, vel, acc = TASK.desired(t)
    x, v = P.v * t, P.v
    th1, th2 = arm_inverse_kinematics(P, x, y, psi, pos, elbow, t)
    c, e, l1, l2 = P.c, P.e, P.l1, P.l2
    cp, sp = math.cos(psi), math.sin(psi)
    p1, p12 = psi + th1, psi + th1 + th2
    c1, s1, c12, s12 = math.cos(p1), math.sin(p1), math.cos(p12), math.sin(p12)
    # J = d(X, Y)/d(x, y, psi, th1, th2)
    JX = (1.0, 0.0, -c * sp - e * cp - l1 * s1 - l2 * s12, -l1 * s1 - l2 * s12, -l2 * s12)
    JY = (0.0, 1.0, c * cp - e * sp + l1 * c1 + l2 * c12, l1 * c1 + l2 * c12, l2 * c12)
    det = JX[3] * JY[4] - JX[4] * JY[3]
    g00, g01, g10, g11 = JY[4] / det, -JX[4] / det, -JY[3] / det, JX[3] / det
    r0 = vel[0] - (JX[0] * v + JX[2] * dpsi)
    r1 = vel[1] - (JY[1] * dy + JY[2] * dpsi)
    dth1 = g00 * r0 + g01 * r1
    dth2 = g10 * r0 + g11 * r1
    w1, w2 = dpsi + dth1, dpsi + dth1 + dth2
    bX = -(c * cp - e * sp) * dpsi**2 - l1 * c1 * w1**2 - l2 * c12 * w2**2
    bY = -(c * sp + e * cp) * dpsi**2 - l1 * s1 * w1**2 - l2 * s12 * w2**2
    e0, e1 = acc[0] - bX, acc[1] - bY
    Ge = np.array([g00 * e0 + g01 * e1, g10 * e0 + g11 * e1])
    # columns: d(arm accelerations)/d(ydd, psidd), with a minus sign
    Hm = np.array([[g00 * JX[1] + g01 * JY[1], g00 * JX[2] + g01 * JY[2]],
                   [g10 * JX[1] + g11 * JY[1], g10 * JX[2] + g11 * JY[2]]])
    return th1, th2, dth1, dth2, Ge, Hm


def check_kinematics():
    """The analytic Jacobian and bias against pinmm (Pinocchio) at a few states."""
    mm = pinmm.MobileManipulator(P)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(5):
        t = rng.uniform(0, 10)
        y, psi, dy, dpsi = rng.uniform(-0.05, 0.05), rng.uniform(-0.1, 0.1), \
            rng.uniform(-0.3, 0.3), rng.uniform(-1, 1)
        th1, th2, dth1, dth2, Ge, Hm = arm_kinematics(t, y, psi, dy, dpsi, 1)
        q = np.array([P.v * t, y, psi, th1, th2])
        qd = np.array([P.v, dy, dpsi, dth1, dth2])
        J = mm.end_effector_jacobian(q)
        worst = max(worst, np.max(np.abs(J @ qd - TASK.desired(t)[1])))
        z = rng.uniform(-3, 3, 2)
        qdd = np.array([0.0, z[0], z[1], *(Ge - Hm @ z)])
        worst = max(worst, np.max(np.abs(mm.end_effector_acceleration(q, qd, qdd))))
    return worst


def check_wrenches():
    """Corrected expanded (9, 11, 12), corrected recursion and Pinocchio agree."""
    mm = pinmm.MobileManipulator(P)
    rng = np.random.default_rng(2)
    rec, exp_ = wrench_appendix(), wrench_expanded(PP.eq9, PP.eq11, PP.eq12)
    worst = 0.0
    for _ in range(20):
        q = np.concatenate([[0.0], rng.uniform(-0.1, 0.1, 2), rng.uniform(-3, 3, 2)])
        qd = np.concatenate([[P.v], rng.uniform(-2, 2, 4)])
        qdd = np.concatenate([[0.0], rng.uniform(-5, 5, 4)])
        a = (q[2], q[3], q[4], qd[2], qd[3], qd[4], qdd[1], qdd[2], qdd[3], qdd[4])
        ref = mm.interaction_wrench(q, qd, qdd)
        for w in (rec, exp_):
            worst = max(worst, np.max(np.abs(np.array([float(u) for u in w(*a)]) - ref)))
    return worst


# ---------------------------------------------------------------------------------------------
# The vehicle: solve (16), (18) for (ydd, psidd), the wrench being affine in them
# ---------------------------------------------------------------------------------------------
def solve_vehicle(t, s, arm_fn, wrench):
    """(ydd, psidd) from the printed Eqs. (16), (18), (14) with the interaction wrench
    ``wrench``; ``arm_fn(ydd, psidd)`` -> (th1, th2, dth1, dth2, ddth1, ddth2) (arrays)."""
    y, psi, dy, dpsi = s[0], s[1], s[2], s[3]
    U1, U2, dU1, dU2 = PP.road_inputs(P, P.v * t, P.v)
    th1, th2, dth1, dth2, a1, a2 = arm_fn(ZY, ZP)
    fx, fy, tau1 = wrench(psi, th1, th2, dpsi, dth1, dth2, ZY, ZP, a1, a2)
    f = PP.eq14_printed(P, psi, fx, fy)
    r16 = PP.eq16_printed(P, y, psi, dy, dpsi, ZY, fx, fy, U1, U2, dU1, dU2)
    r18 = PP.eq18_printed(P, y, psi, dy, dpsi, ZP, fx, fy, tau1, f, U1, U2, dU1, dU2)
    A = np.array([[r16[1] - r16[0], r16[2] - r16[0]], [r18[1] - r18[0], r18[2] - r18[0]]])
    return np.linalg.solve(A, -np.array([r16[0], r18[0]]))


class Run:
    """One simulation of Example 1; ``exact`` (a) or ``paper`` (b)."""

    def __init__(self, wrench, method="exact", elbow=1, y0=(0.0, 0.0, 0.0, 0.0)):
        self.wrench, self.method, self.elbow = wrench, method, elbow
        self.y0 = np.array(y0, dtype=float)
        self.status, self.t_last = "finished", 0.0

    # (a) exact arm rates, implicit vehicle accelerations, error-controlled integration
    def rhs(self, t, s):
        self.t_last = t
        th1, th2, dth1, dth2, Ge, Hm = arm_kinematics(t, s[0], s[1], s[2], s[3], self.elbow)

        def arm(zy, zp):
            return (th1, th2, dth1, dth2, Ge[0] - Hm[0, 0] * zy - Hm[0, 1] * zp,
                    Ge[1] - Hm[1, 0] * zy - Hm[1, 1] * zp)
        ydd, psidd = solve_vehicle(t, s, arm, self.wrench)
        return np.array([s[2], s[3], ydd, psidd])

    def run(self):
        start = time.perf_counter()
        if self.method == "exact":
            try:
                sol = solve_ivp(self.rhs, (0.0, T_END), self.y0, method="DOP853", t_eval=GRID,
                                rtol=RTOL, atol=ATOL)
                if sol.status != 0:
                    self.status = f"integrator failed at t = {self.t_last:.3f} s: {sol.message}"
                self.t, S = sol.t, sol.y.T
            except (ReachError, SingularityError, np.linalg.LinAlgError) as exc:
                self.status = f"stopped at t = {self.t_last:.3f} s: {type(exc).__name__}"
                self.t, S = GRID[:1], self.y0[None, :]
            th = np.array([arm_inverse_kinematics(P, P.v * t, s[0], s[1], TASK.desired(t)[0],
                                                  self.elbow, t) for t, s in zip(self.t, S)])
        else:
            self.t, S, th = self._run_paper()
        self.y, self.psi, self.theta1, self.theta2 = S[:, 0], S[:, 1], th[:, 0], th[:, 1]
        self.wall = time.perf_counter() - start
        return self

    # (b) the paper's Section V scheme (pinmm.simulate.section_v_steps, the same stepping as
    # simulate(method="paper"), on the paper's equations)
    def _run_paper(self, eps=0.01, max_iter=100):

        def acc(t, s, arm):
            th, thd, thdd = arm
            return solve_vehicle(t, s, lambda zy, zp: (th[0], th[1], thd[0], thd[1],
                                                       thdd[0] + 0 * zy, thdd[1] + 0 * zy),
                                 self.wrench)
        def pose(t, y, psi):
            return arm_inverse_kinematics(P, P.v * t, y, psi, TASK.desired(t)[0], self.elbow, t)

        states, arms, self.nonconverged, status, message = section_v_steps(
            GRID, self.y0, acc, pose, eps, max_iter)
        if status != "finished":
            self.status = message
        n = len(states)
        return GRID[:n], np.array(states), np.array([arm[0] for arm in arms])

    def series(self, name):
        return getattr(self, name)


# ---------------------------------------------------------------------------------------------
# Amplitudes
# ---------------------------------------------------------------------------------------------
def amp_window(run, name, t0=None, t1=None):
    """Half peak-to-peak over [t0, t1] (default: the last WINDOW seconds)."""
    t, s = run.t, run.series(name)
    if t[-1] < T_END - 1e-9:
        return math.nan
    if t0 is None:
        return amplitude(s, t, WINDOW)
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    return amplitude(s[m], t[m], t[m][-1] - t[m][0])


REF_STATE = None


def amp_from_reference(run, name):
    """Alternative reading: the largest deviation over the last WINDOW seconds from the
    undisturbed state (y = psi = 0, the arm at its pose for y = psi = 0)."""
    t, s = run.t, run.series(name)
    if t[-1] < T_END - 1e-9:
        return math.nan
    m = t >= t[-1] - WINDOW - 1e-12
    return float(np.max(np.abs(s[m] - REF_STATE[name])))


def printed_kinematics_reach():
    """Could the program have solved the line with the printed Eq. (21) (instead of (24)), or
    with Eq. (25) read literally from the OCR (factors c, e lost)? Distance [m] that the arm
    must span at t = 0, psi = 0, for y = 0 and for y at the equilibrium with the arm, against
    the reach l1 + l2. (Arm-relative target: (X - x - c cos psi + e sin psi, Y - y - (base
    height term)).)"""
    X, Y = TASK.desired(0.0)[0]
    out = {"reach_l1_plus_l2": P.l1 + P.l2}
    for y in (0.0, -(P.m1 + P.m2) * P.g / (P.k1 + P.k2)):
        # printed (21): Y = ... + c sin psi - c cos psi + y, so the base height is y - c
        d21 = math.hypot(X - 0.0 - P.c, Y - (y - P.c))
        # OCR-literal (25): X = ... + cos psi - sin psi + x, with (24) correct
        d25 = math.hypot(X - 0.0 - 1.0, Y - (y + P.e))
        out[f"y = {1e3 * y:.2f} mm"] = {"printed (21)": d21, "OCR-literal (25)": d25}
    return out


def changes(with_, without):
    return {k: 100.0 * (with_[k] - without[k]) / without[k] for k in OUT}


def static_equilibrium(wrench):
    """(y, psi) at rest with the arm's weight, flat road, arm at its t = 0 pose."""
    from scipy.optimize import fsolve

    def res(z):
        y, psi = z
        th1, th2 = arm_inverse_kinematics(P, 0.0, y, psi, TASK.desired(0.0)[0], 1, 0.0)
        fx, fy, tau1 = (float(u) for u in wrench(psi, th1, th2, 0.0, 0.0, 0.0, 0.0, 0.0,
                                                  0.0, 0.0))
        f = PP.eq14(P, psi, fx, fy)
        return [PP.eq16(P, y, psi, 0, 0, 0, fx, fy, 0, 0, 0, 0),
                PP.eq18(P, y, psi, 0, 0, 0, fx, fy, tau1, f, 0, 0, 0, 0)]
    return fsolve(res, [-0.03, 0.0], xtol=1e-13)


# ---------------------------------------------------------------------------------------------
def main():
    global REF_STATE
    t_start = time.perf_counter()
    out = {"description": __doc__.split("\n\n")[0], "window": f"last {WINDOW} s of a "
           f"{T_END} s run", "amplitude": "half peak-to-peak (pinmm.studies.amplitude)",
           "change": "(with - without) / without [%]", "paper_percent": PAPER,
           "integrator": f"DOP853 rtol {RTOL} atol {ATOL}", "elbow": "+1 unless stated"}

    # -- 0. verification -------------------------------------------------------------------
    kin_err, wr_err = check_kinematics(), check_wrenches()
    print(f"analytic kinematics vs Pinocchio: {kin_err:.2e}; corrected (9,11,12) and "
          f"Appendix-A recursion vs Pinocchio wrench: {wr_err:.2e}")
    corrected = wrench_expanded(PP.eq9, PP.eq11, PP.eq12)
    runs = {}
    runs["none/exact"] = Run(wrench_none).run()
    runs["corrected/exact"] = Run(corrected).run()
    runs["none/paper"] = Run(wrench_none, "paper").run()
    runs["corrected/paper"] = Run(corrected, "paper").run()
    verify = {}
    for inter in (True, False):
        for method in ("exact", "paper"):
            ref = pinmm.simulate(TASK, P, T_END, interaction=inter, method=method, dt=DT,
                                 rtol=1e-11, atol=1e-13)
            mine = runs[("corrected" if inter else "none") + "/" + method]
            err = {k: float(np.max(np.abs(mine.series(k) - getattr(ref, k)))) for k in OUT}
            key = f"{'with' if inter else 'without'} interaction, {method}"
            verify[key] = err
            print(f"verify vs pinmm.simulate ({key}): max abs diff " +
                  ", ".join(f"{k} {v:.1e}" for k, v in err.items()))
    worst = max(max(v.values()) for v in verify.values())
    out["verification"] = {"kinematics_vs_pinocchio": kin_err,
                           "wrench_vs_pinocchio": wr_err, "vs_pinmm_simulate": verify,
                           "pinmm_simulate_tolerances": "rtol 1e-11, atol 1e-13"}
    if not (worst < 1e-6 and kin_err < 1e-10 and wr_err < 1e-9):
        raise SystemExit(f"harness does not reproduce pinmm (worst {worst:.2e}): stop")

    # -- 1. printed-equation variants ------------------------------------------------------
    variants = {
        "corrected": ("corrected Eqs. (9), (11), (12), (16), (18) (= pinmm)", corrected),
        "printed (9),(11),(12),(16),(18)": (
            "all as printed; after OCR repair only the dpsi^2 sign in (9) differs",
            wrench_expanded(PP.eq9_printed, PP.eq11_printed, PP.eq12_printed)),
        "printed + OCR-literal (11)": (
            "as above and (11) read literally from the OCR (angles instead of rates in its first"
            " term; an OCR reading, probably not the paper)",
            wrench_expanded(PP.eq9_printed, eq11_ocr_literal, PP.eq12_printed)),
        "App. A, only (A-13) x-row": ("Appendix-A recursion, only the (A-13) gravity term",
                                     wrench_appendix(["A13"])),
        "App. A, only (A-20)": ("Appendix-A recursion, only the (A-20) dpsi^2 sign (enters "
                                "tau1 through (A-23))", wrench_appendix(["A20"])),
        "App. A, only (A-22) y-row": ("Appendix-A recursion, only the (A-22) y-row sign",
                                      wrench_appendix(["A22"])),
        "App. A, only (A-4) y-row": ("Appendix-A recursion, only the (A-4) y-row (propagated "
                                     "into 1F1)", wrench_appendix(["A4"])),
        "App. A, all errata": ("Appendix-A recursion, (A-4), (A-13), (A-20), (A-22) together",
                               wrench_appendix(["A4", "A13", "A20", "A22"])),
        "App. A, all + printed (9)": ("fx, fy from the recursion with all errata, tau1 from "
                                      "printed (9)", wrench_appendix(["A4", "A13", "A20", "A22"],
                                                                     tau1_eq9_printed=True)),
    }
    results = {}
    for method in ("exact", "paper"):
        base = runs[f"none/{method}"]
        amp0 = {k: amp_window(base, k) for k in OUT}
        for name, (desc, w) in variants.items():
            key = f"{name}/{method}"
            r = runs[key] if key in runs else Run(w, method).run()
            runs[key] = r
            amp1 = {k: amp_window(r, k) for k in OUT}
            results[key] = {"variant": name, "kind": "printed-equation variant"
                            if name != "corrected" else "reference (pinmm model)",
                            "description": desc, "method": method, "status": r.status,
                            "with": amp1, "without": amp0, "change_percent": changes(amp1, amp0)}
            if method == "paper":
                results[key]["nonconverged_steps"] = r.nonconverged

    # -- 2. alternative readings (not errata), on the corrected equations -------------------
    th_ref = arm_inverse_kinematics(P, 0.0, 0.0, 0.0, TASK.desired(0.0)[0], 1, 0.0)
    REF_STATE = {"y": 0.0, "psi": 0.0, "theta1": th_ref[0], "theta2": th_ref[1]}
    alt = {}

    def add_alt(name, desc, rw, r0, fn=amp_window, **kw):
        a1 = {k: fn(rw, k, **kw) for k in OUT}
        a0 = {k: fn(r0, k, **kw) for k in OUT}
        alt[name] = {"variant": name, "kind": "alternative reading (not an erratum)",
                     "description": desc, "method": "exact", "status": rw.status + "; " +
                     r0.status, "with": a1, "without": a0, "change_percent": changes(a1, a0)}

    rw, r0 = runs["corrected/exact"], runs["none/exact"]
    rp = runs["printed (9),(11),(12),(16),(18)/exact"]
    for lo, hi in ((0.0, 10.0), (0.0, 5.0), (2.0, 10.0), (8.0, 10.0)):
        add_alt(f"window {lo:g}-{hi:g} s", f"corrected equations, amplitude over t = {lo:g} to "
                f"{hi:g} s", rw, r0, t0=lo, t1=hi)
        add_alt(f"window {lo:g}-{hi:g} s, printed", f"printed (9),(11),(12), amplitude over "
                f"t = {lo:g} to {hi:g} s", rp, r0, t0=lo, t1=hi)
    rall = runs["App. A, all errata/exact"]
    add_alt("window 0-10 s, App. A all errata", "Appendix-A recursion with all errata, "
            "amplitude over t = 0 to 10 s", rall, r0, t0=0.0, t1=10.0)
    add_alt("peak deviation from rest", "corrected equations, max |q - q_rest| over the last "
            "4 s (q_rest: y = psi = 0, arm at its pose for y = psi = 0)", rw, r0,
            fn=amp_from_reference)
    yeq = static_equilibrium(corrected)
    rw_eq = Run(corrected, y0=(yeq[0], yeq[1], 0.0, 0.0)).run()
    runs["corrected/exact/y0=eq"] = rw_eq
    desc0 = (f"corrected equations, the run with interaction starting at the static "
             f"equilibrium with the arm (y0 = {1e3 * yeq[0]:.2f} mm, psi0 = "
             f"{math.degrees(yeq[1]):.3f} deg)")
    add_alt("initial state at equilibrium", desc0 + ", last 4 s", rw_eq, r0)
    add_alt("initial state at equilibrium, window 0-10 s", desc0 + ", t = 0 to 10 s", rw_eq, r0,
            t0=0.0, t1=10.0)
    r_static = Run(wrench_static).run()
    runs["static weight/exact"] = r_static
    add_alt("without = static arm weight", "corrected equations; 'without interaction' = the "
            "vehicle loaded by the arm's weight at its current pose (rates and accelerations "
            "dropped from Eqs. 9, 11, 12)", rw, r_static)
    rw_m, r0_m = Run(corrected, elbow=-1).run(), Run(wrench_none, elbow=-1).run()
    add_alt("elbow -1", "corrected equations, the other inverse-kinematics branch "
            "(theta2 < 0)", rw_m, r0_m)
    add_alt("elbow -1, printed", "printed (9),(11),(12), elbow -1",
            Run(variants["printed (9),(11),(12),(16),(18)"][1], elbow=-1).run(), r0_m)

    # -- report -----------------------------------------------------------------------------
    out["variants"] = results
    out["alternative_readings"] = alt
    out["printed_kinematics_reach_m"] = reach = printed_kinematics_reach()
    print("arm span needed with the printed (21) / OCR-literal (25) kinematics [m]:", reach)
    out["paper_equilibrium_note"] = {"y_eq_mm": 1e3 * yeq[0], "psi_eq_deg": math.degrees(yeq[1])}

    def table(rows):
        hdr = ("| variant | method | status | y with/without [mm] | psi [deg] | theta1 [deg] | "
               "theta2 [deg] | dy % | dpsi % | dth1 % | dth2 % |")
        lines = [hdr, "|" + "---|" * 11]
        for r in rows:
            w, o, c = r["with"], r["without"], r["change_percent"]
            st = "ok" if r["status"].startswith("finished") and "stopped" not in r["status"] \
                else r["status"]
            lines.append(
                f"| {r['variant']} | {r['method']} | {st} | {1e3 * w['y']:.2f} / "
                f"{1e3 * o['y']:.2f} | "
                + " | ".join(f"{math.degrees(w[k]):.3f} / {math.degrees(o[k]):.3f}"
                             for k in OUT[1:])
                + " | " + " | ".join(f"{c[k]:+.1f}" for k in OUT) + " |")
        lines.append(f"| **paper** | | | | | | | {PAPER['y']:+.0f} | {PAPER['psi']:+.0f} | "
                     f"{PAPER['theta1']:+.0f} | {PAPER['theta2']:+.0f} |")
        return "\n".join(lines)

    print("\n## Printed-equation variants (window: last 4 s of 10 s)\n")
    print(table(results.values()))
    print("\n## Alternative readings of the setup (NOT errata)\n")
    print(table(alt.values()))
    out["wall_time_s"] = time.perf_counter() - t_start
    out["run_wall_times_s"] = {k: r.wall for k, r in runs.items()}
    out["tables_markdown"] = {"variants": table(results.values()),
                              "alternative_readings": table(alt.values())}
    write_json(out, Path(__file__).resolve().parent / "results" / "printed_equations.json")
    print(f"total {out['wall_time_s']:.1f} s")


if __name__ == "__main__":
    main()
