"""The independent contact reference (tests/reference_contact.py, max step 2e-4 s, its own
Lagrangian and event search) against pinmm: both wheels on the road (Table I, Example 1), and
the cases of the integration-core issue (a rough road, the same under PD control, flights of a
few milliseconds, a wheel airborne at t = 0) at two dt and with two integrators.

The reference's own equations are checked first against the paper's corrected closed forms
(pinmm.paper), at random states: the mass matrix and bias of its point-mass Lagrangian.
"""

from __future__ import annotations

import numpy as np
import pytest

import pinmm
from conftest import random_params, random_state
from pinmm import paper
from reference_contact import Reference, reference_run

WHEELS = {"rear": 0, "front": 1}


def test_lagrangian_equals_the_papers_closed_forms(rng):
    """M qdd + h of the reference equals pinmm.paper.generalized_forces (the corrected
    Eqs. 9, 14, 16, 18, A-20, vehicle weight excluded) at random states and parameters, to
    1e-9 relative; the gravity rows too."""
    for _ in range(20):
        p = random_params(rng)
        q, qd, qdd = random_state(rng)
        ref = Reference(p)
        M, h, _, _, gth = ref.dynamics(q[2], q[3], q[4], qd[2], qd[3], qd[4])
        got = np.array(M) @ qdd + np.array(h)
        want = paper.generalized_forces(p, q, qd, qdd)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9 * np.max(np.abs(want)))
        g_want = paper.generalized_forces(p, q, np.zeros(5), np.zeros(5))[3:]
        assert np.allclose(gth, g_want, rtol=1e-9, atol=1e-9)


def test_servo_solution_keeps_the_end_effector_on_the_line():
    """At a state off equilibrium, the reference's servo accelerations give zero end-effector
    acceleration (the paper's forward position Eq. 20-21 differentiated twice by finite
    differences along the solution, to 1e-5 m/s^2) and its IK puts the end effector on the
    line (Eqs. 20-21, 1e-12 m)."""
    p = pinmm.Params(v=0.7, v_f=0.7, U0=0.07)
    ref = Reference(p)
    t, y, psi, dy, dpsi = 0.37, 0.01, -0.03, 0.2, 0.5
    F = [ref.contact_force(i, t, y, psi, dy, dpsi) for i in (0, 1)]
    ydd, psidd, a1, a2, tau1, tau2, f, th1, th2, w1, w2, _ = ref.servo_solve(t, y, psi, dy,
                                                                            dpsi, F)
    ee = paper.end_effector(p, [p.v * t, y, psi, th1, th2])
    assert np.allclose(ee, [p.v_f * t, 1.2], atol=1e-12)
    hh = 1e-4

    def ee_at(dt):
        q = np.array([p.v * (t + dt), y + dy * dt + ydd * dt**2 / 2,
                      psi + dpsi * dt + psidd * dt**2 / 2, th1 + w1 * dt + a1 * dt**2 / 2,
                      th2 + w2 * dt + a2 * dt**2 / 2])
        return paper.end_effector(p, q)
    acc = (ee_at(hh) - 2 * ee_at(0.0) + ee_at(-hh)) / hh**2
    assert np.allclose(acc, 0.0, atol=1e-5)
    vel = (ee_at(hh) - ee_at(-hh)) / (2 * hh)
    assert np.allclose(vel, [p.v_f, 0.0], atol=1e-6)
    # the torques and traction close the paper's equations of motion
    qdd = np.array([0.0, ydd, psidd, a1, a2])
    lhs = paper.generalized_forces(p, [p.v * t, y, psi, th1, th2], [p.v, dy, dpsi, w1, w2], qdd)
    Q = np.array([f, F[0] + F[1], (-p.b * F[0] + (p.a - p.b) * F[1]) * np.cos(psi)
                  + f * p.b * np.sin(psi), tau1, tau2])
    assert np.allclose(lhs, Q, atol=1e-9 * np.max(np.abs(Q)))


@pytest.mark.slow
def test_short_run_equals_pinmm():
    """Table I, Example 1, 1 s: both wheels stay on the road and y, psi, theta1, theta2 equal
    pinmm.simulate's to 1e-8 [m, rad]."""
    ref = reference_run({}, 1.0)
    r = pinmm.simulate(pinmm.example_task(1), t_end=1.0, progress=False)
    assert ref["status"] == r.status == "finished"
    assert ref["events"] == [] and r.contact.events == ()
    assert np.array_equal(ref["t"], r.t) or np.allclose(ref["t"], r.t, atol=1e-12)
    for k in ("y", "psi", "theta1", "theta2"):
        assert np.max(np.abs(ref[k] - getattr(r, k))) < 1e-8, k


@pytest.mark.slow
def test_example1_both_wheels_down_equals_pinmm():
    """Table I, Example 1, 10 s: y, psi, theta1, theta2 equal pinmm.simulate's to 1e-8."""
    ref = reference_run({}, 10.0)
    r = pinmm.simulate(pinmm.example_task(1), progress=False)
    assert ref["status"] == r.status == "finished"
    assert ref["events"] == [] and r.contact.events == ()
    assert np.allclose(ref["airborne_time"], 0.0)
    for k in ("y", "psi", "theta1", "theta2"):
        assert np.max(np.abs(ref[k] - getattr(r, k))) < 1e-8, k


#: The cases of the integration-core issue: (params, t_end [s], controller).
CASES = {"rough": (dict(v=0.7, v_f=0.7, U0=0.07), 8.0, None),
         "rough_pd": (dict(v=0.7, v_f=0.7, U0=0.07), 8.0, (400.0, 40.0)),
         "flights": (dict(v=1.0, v_f=1.0, U0=0.042213), 13.0, None),
         "airborne_start": (dict(v=0.5, v_f=0.5, U0=0.12), 1.0, None),
         "both_fly_pd": (dict(v=1.3, v_f=1.3, U0=0.09), 1.2, (400.0, 40.0))}
_REFERENCE: dict = {}


def _reference(name):
    """The reference run of a case (computed once per test session)."""
    if name not in _REFERENCE:
        kw, t_end, gains = CASES[name]
        ctrl = None if gains is None else {"kind": "pd_gravity", "kp": gains[0], "kd": gains[1]}
        _REFERENCE[name] = reference_run(kw, t_end, controller=ctrl)
    return _REFERENCE[name]


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("dt, integrator", [(0.01, "LSODA"), (0.002, "DOP853"),
                                            (0.005, "Adams")])
def test_events_equal_the_independent_reference(name, dt, integrator):
    """Every event of the reference (a wheel airborne at t = 0 included, flights of a few
    milliseconds included) is pinmm's: the same wheel, kind and order, times within 1e-6 s,
    the same airborne time per wheel, at two dt and with two integrators."""
    kw, t_end, gains = CASES[name]
    ref = _reference(name)
    ctrl = None if gains is None else pinmm.control.PDGravity(*gains)
    r = pinmm.simulate(pinmm.example_task(1), pinmm.Params(**kw), t_end=t_end, dt=dt,
                       integrator=integrator, controller=ctrl, progress=False)
    assert ref["status"] == r.status == "finished"
    assert np.min(r.wheel_loads[r.contact.in_contact]) > 0.0  # the road never pulls
    theirs = [(t, WHEELS[w], k) for t, w, k in r.contact.events]
    assert len(ref["events"]) == len(theirs)
    assert [e[1:] for e in ref["events"]] == [e[1:] for e in theirs]
    assert max(abs(a[0] - b[0]) for a, b in zip(ref["events"], theirs)) < 1e-6
    np.testing.assert_allclose(ref["airborne_time"], r.contact.airborne_time, atol=1e-6)
