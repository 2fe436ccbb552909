"""The impasse of the servo-constrained system (issue: stop at it, never integrate through it).

Example 2 with interaction and elbow +1: the Schur complement S of the servo system (the
vehicle's effective inertia under the servo-constrained arm) loses rank at t ~ 10.91 s with the
arm still bent (theta2 ~ 0.2 rad). Its normalised determinant, the servo margin, is an
integrator event: the run stops where it falls to impasse_tol, at every tolerance and with
every integrator.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pinmm
from pinmm.formulations.servo import ServoProblem
from pinmm.integrate import IMPASSE_TOL

EX2 = dict(t_end=14.0, interaction=True, elbow=+1)


@pytest.fixture(scope="module")
def ex2():
    return pinmm.simulate(pinmm.example_task(2), **EX2)


def _margin_at(r, t, s4):
    prob = ServoProblem(pinmm.MobileManipulator(r.params), r.task, r.interaction, r.elbow)
    prob.set_reference(0.0, np.zeros(7))
    return prob.margin(t, np.concatenate([s4, np.zeros(3)]))


def test_example2_stops_at_the_impasse(ex2):
    r = ex2
    assert r.status == "impasse"
    assert 10.8 < r.stop_time < 11.0          # well before the arm's full stretch at 11.03 s
    assert r.t[-1] < r.stop_time              # no sample after the stop
    assert r.t[-1] > r.stop_time - r.dt       # every grid sample before it kept
    assert np.all(r.servo.margin > IMPASSE_TOL) and r.servo.margin[0] == 1.0
    assert np.all(np.diff(r.servo.margin[-50:]) < 0)   # falling towards the impasse
    # the arm is still bent and inside its reach: not the kinematic singularity
    assert r.theta2[-1] > 0.15
    for word in ("impasse at t = 10.9", "fell to 0.01", "theta2 = ", "inside the reach",
                 "no finite joint torques keep the end effector on the line"):
        assert word in r.message
    assert np.max(r.ee_error) < 1e-8 and np.all(np.isfinite(r.tau1))


def test_the_stop_is_on_the_threshold(ex2):
    """The located stop is a root of margin - impasse_tol: re-integrate to it and evaluate."""
    r = pinmm.simulate(pinmm.example_task(2), **EX2, integrator="DOP853", rtol=1e-11,
                       atol=1e-13)
    assert abs(r.stop_time - ex2.stop_time) < 1e-6
    from scipy.integrate import solve_ivp
    prob = ServoProblem(pinmm.MobileManipulator(), pinmm.example_task(2).resolved(r.params))
    prob.set_reference(0.0, np.zeros(7))
    sol = solve_ivp(prob.rhs, (0.0, r.stop_time), np.zeros(7), method="DOP853", rtol=1e-12,
                    atol=1e-14)
    assert sol.status == 0
    assert prob.margin(r.stop_time, sol.y[:, -1]) == pytest.approx(IMPASSE_TOL, abs=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["LSODA", "DOP853"])
def test_same_stop_at_every_tolerance(integrator):
    stops = []
    for rtol in (1e-4, 1e-6, 1e-9):
        r = pinmm.simulate(pinmm.example_task(2), **EX2, integrator=integrator, rtol=rtol,
                           atol=rtol * 1e-3)
        assert r.status == "impasse", (integrator, rtol, r.message)
        stops.append(r.stop_time)
    assert max(stops) - min(stops) < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["RK45", "Radau", "BDF"])
def test_same_stop_at_every_tolerance_other_integrators(integrator, ex2):
    for rtol in (1e-4, 1e-6, 1e-9):
        r = pinmm.simulate(pinmm.example_task(2), **EX2, integrator=integrator, rtol=rtol,
                           atol=rtol * 1e-3)
        assert r.status == "impasse", (integrator, rtol, r.message)
        assert abs(r.stop_time - ex2.stop_time) < 1e-3


def test_loose_dop853_failure_tests_the_determinant_first():
    """At rtol 1e-4 DOP853 steps past the impasse and fails; that used to be reported as
    'left workspace'. The impasse test comes first."""
    r = pinmm.simulate(pinmm.example_task(2), **EX2, integrator="DOP853", rtol=1e-4,
                       atol=1e-7)
    assert r.status == "impasse" and r.t[-1] < r.stop_time


def test_paper_method_stops_at_the_impasse_too(ex2):
    r = pinmm.simulate(pinmm.example_task(2), **EX2, method="paper")
    assert r.status == "impasse" and r.t[-1] < r.stop_time
    assert abs(r.stop_time - ex2.stop_time) < 0.01   # first-order scheme, 0.01 s steps
    assert r.servo is not None and np.all(r.servo.margin > IMPASSE_TOL)


def test_impasse_tol_moves_the_stop(ex2):
    early = pinmm.simulate(pinmm.example_task(2), **EX2, impasse_tol=0.2)
    assert early.status == "impasse" and early.stop_time < ex2.stop_time - 0.01
    assert "impasse_tol = 0.2" in early.message
    for bad in (0.0, 1.0, -1e-3, math.nan):
        with pytest.raises(pinmm.InputError, match="impasse_tol"):
            pinmm.simulate(pinmm.example_task(2), t_end=1.0, impasse_tol=bad)


@pytest.mark.parametrize("elbow", [1, -1])
def test_without_interaction_there_is_no_servo_system(elbow):
    r = pinmm.simulate(pinmm.example_task(2), t_end=14.0, interaction=False, elbow=elbow)
    assert r.servo is None and r.status == "left workspace" and r.stop_time is None


def test_elbow_down_reaches_the_arm_singularity_without_impasse():
    r = pinmm.simulate(pinmm.example_task(2), t_end=14.0, interaction=True, elbow=-1)
    assert r.status == "arm singular" and np.min(r.servo.margin) >= 1.0 - 1e-12


def test_linearize_near_an_impasse_is_a_singularity_error():
    """The level line Y = 1.53 m is near the reach limit; its operating point has
    det S / det M_vv = 0.10 (Table I's level lines leave the reach before they get closer).
    A threshold above that refuses it with a clear message; the default (1e-2) accepts it, and
    so do the modes."""
    task = pinmm.StraightLine(0.0, 1.53)
    pinmm.linearize(task)
    assert pinmm.modes(task).natural_frequencies.size == 2
    with pytest.raises(pinmm.SingularityError,
                       match=r"impasse of the servo-constrained system: det S / det M_vv = "
                             r"0\.10\d <= min_inertia_ratio = 0\.2 \(theta2 = 0\.30"):
        pinmm.linearize(task, min_inertia_ratio=0.2)
