"""The driver's sparse evaluation of a group checked at the step ends only (the servo margin,
pinmm.integrate.driver._sparse_ends) and the array paths it calls.

In a batch of steps the margin is evaluated at every ENDS_STRIDE-th end and the last (the
knots), and between two knots too unless a Hermite bound keeps it above half its lower knot
value; the ends between filled in are positive and decide nothing. Checked here against the
group's function evaluated directly at every end (closed-form groups of known crossing), the
margin's reach check at every end against the reach computed from the geometry, the poses of
the arrays' inverse kinematics against the scalar inverse kinematics and forward kinematics, and
the line's target arrays against ``task.desired``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pinmm
from pinmm.errors import ReachError
from pinmm.formulations.servo import MATH_ON_ARRAYS, ServoProblem
from pinmm.integrate import driver
from pinmm.kinematics import elbow_angles, inverse_kinematics, target_reach
from pinmm.system.events import Event, EventFunction
from pinmm.tasks import target_arrays


def _group(g):
    """A one-component group checked at the step ends only, g(t) on floats and arrays; its
    ``ends`` counts the ends it is evaluated at."""
    calls = []

    def value(t, s):
        return [g(t)]

    def ends(t, S, at=None):
        at = np.arange(t.size) if at is None else np.asarray(at)
        calls.append(at.size)
        return np.array([g(t[at])])
    return EventFunction((Event("impasse", None, "stop"),), value, ends=ends), calls


def _ends(K=100, t0=0.0, h=0.01):
    """The ends T1 (K,) [s] of K steps of length h from t0 and the arguments of _sparse_ends
    after the group's: the ends, their states, the backward differences' steps [s] and the
    states there (a state that stays 0: the groups here depend on t only)."""
    T1 = t0 + h * np.arange(1, K + 1)
    delta = driver._SLOPE_STEP * np.diff(np.concatenate([[t0], T1]))
    return T1, (T1, np.zeros((7, K)), delta, np.zeros((7, K)))


def test_a_slow_group_far_from_zero_is_evaluated_at_the_knots_only():
    def g(t):
        return 0.6 + 0.05 * np.sin(3.0 * t)
    gr, calls = _group(g)
    T1, taken = _ends()
    G, evaluated = driver._sparse_ends(gr, 0.0, [g(0.0)], *taken)
    knots = np.r_[np.arange(driver.ENDS_STRIDE - 1, T1.size, driver.ENDS_STRIDE), T1.size - 1]
    knots = np.unique(knots)
    assert evaluated is not None and np.array_equal(np.nonzero(evaluated)[0], knots)
    assert sum(calls) == 2 * knots.size  # the knots and the points of their slopes
    np.testing.assert_array_equal(G[0, knots], g(T1[knots]))  # evaluated: the function's bits
    fill = ~evaluated
    assert np.all(G[0, fill] > 0.0)
    # filled in between the neighbouring knots' values, within the function's own variation
    np.testing.assert_allclose(G[0, fill], g(T1[fill]), atol=0.05 * 3.0 * driver.ENDS_STRIDE
                               * 0.01)


@pytest.mark.parametrize("t_cross", [0.173, 0.5, 0.8049, 0.995])
def test_a_falling_group_is_evaluated_at_every_end_about_its_crossing(t_cross):
    """g = 1 - t / t_cross reaches 0 within the batch: the first end where the sparse values
    are <= 0 is the first where g is, and the ends before it in that knot interval are
    evaluated (the crossing's step starts from an evaluated value)."""
    def g(t):
        return 1.0 - t / t_cross
    gr, _ = _group(g)
    T1, taken = _ends()
    G, evaluated = driver._sparse_ends(gr, 0.0, [g(0.0)], *taken)
    truth = g(T1)
    first = int(np.argmax(truth <= 0.0))
    assert int(np.argmax(G[0] <= 0.0)) == first
    assert evaluated is None or (evaluated[first] and (first == 0 or evaluated[first - 1]))
    if evaluated is not None:
        np.testing.assert_array_equal(G[0, evaluated], truth[evaluated])
    assert np.all(G[0, :first] > 0.0)


def test_a_group_that_nears_zero_between_knots_is_evaluated_there():
    """A steep dip towards 0 (to 0.05, from 1) over a few steps between knots: the knots'
    secants fail the bound, and the dip's ends are evaluated."""
    def g(t):
        return 1.0 - 0.95 * np.exp(-((t - 0.5) / 0.02) ** 2)
    gr, _ = _group(g)
    T1, taken = _ends()
    G, evaluated = driver._sparse_ends(gr, 0.0, [g(0.0)], *taken)
    near = np.abs(T1 - 0.5) <= 0.02
    assert evaluated is None or evaluated[near].all()
    np.testing.assert_array_equal(G[0, near], g(T1[near]))


def _servo(example=1):
    p = pinmm.Params()
    task = pinmm.example_task(example).resolved(p)
    prob = ServoProblem(pinmm.MobileManipulator(p), task)
    prob.start(np.zeros(7))
    return p, task, prob


def test_the_margin_at_some_ends_checks_the_reach_at_every_end():
    """A state out of the arm's reach at an end not asked for still raises (the reach from
    the geometry says it is out)."""
    p, task, prob = _servo()
    t = np.linspace(0.1, 1.0, 40)
    S = np.zeros((7, t.size))
    S[0, 17] = 5.0  # the vehicle 5 m up: the line at 1.2 m out of the arm's reach
    X, Y = task.desired(float(t[17]))[0]
    d, margin, inner, outer = target_reach(p.c, p.e, p.l1, p.l2, p.v * t[17], 5.0, 0.0, X, Y)
    assert margin < 0.0
    with pytest.raises(ReachError):
        prob._margin_dets(t, S, at=np.array([7, 15, 39]))
    S[0, 17] = 0.0
    at = np.array([7, 15, 39])
    np.testing.assert_array_equal(prob._margin_dets(t, S, at=at),
                                  [prob._margin_det(float(t[i]), 0.0, 0.0) for i in at])


def test_the_arrays_poses_are_the_scalar_inverse_kinematics():
    """MATH_ON_ARRAYS' elbow angles equal the scalar inverse kinematics to the bit and put
    the end effector on the target (forward kinematics of the two links, to 1e-12 m)."""
    rng = np.random.default_rng(5)
    p, task, prob = _servo(2)
    N = 400
    t = rng.uniform(0.0, 10.0, N)
    y, psi = rng.uniform(-0.05, 0.05, N), rng.uniform(-0.1, 0.1, N)
    X, Y = target_arrays(task, t)[:2]
    n, q = prob._poses(p.v * t, y, psi, X, Y, np.cos(psi), np.sin(psi))
    assert n == N
    ref = [inverse_kinematics(p.c, p.e, p.l1, p.l2, float(p.v * ti), float(yi), float(pi),
                              float(Xi), float(Yi), 1)
           for ti, yi, pi, Xi, Yi in zip(t, y, psi, X, Y)]
    np.testing.assert_array_equal(q[:, 3:], np.array(ref))
    for (ti, yi, pi, Xi, Yi), (th1, th2) in zip(zip(t, y, psi, X, Y), q[:, 3:]):
        x0 = p.v * ti + math.cos(pi) * p.c - math.sin(pi) * p.e
        y0 = yi + math.sin(pi) * p.c + math.cos(pi) * p.e
        a1, a2 = pi + th1, pi + th1 + th2
        assert abs(x0 + p.l1 * math.cos(a1) + p.l2 * math.cos(a2) - Xi) < 1e-12
        assert abs(y0 + p.l1 * math.sin(a1) + p.l2 * math.sin(a2) - Yi) < 1e-12
    rx, ry = rng.uniform(0.3, 0.6, 50), rng.uniform(-0.3, 0.3, 50)
    th1, th2 = elbow_angles(rx, ry, rx * rx + ry * ry, p.l1, p.l2, -1, MATH_ON_ARRAYS)
    ref = np.array([elbow_angles(a, b, a * a + b * b, p.l1, p.l2, -1) for a, b in zip(rx, ry)])
    np.testing.assert_array_equal(np.column_stack([th1, th2]), ref)


def test_the_lines_target_arrays_are_its_desired_motion():
    task = pinmm.example_task(2).resolved(pinmm.Params())
    t = np.linspace(0.0, 10.0, 101)
    rows = target_arrays(task, t)
    assert all(r.shape == t.shape for r in rows)
    for i, ti in enumerate(t):
        pos, vel, acc = task.desired(float(ti))
        np.testing.assert_allclose([r[i] for r in rows], np.concatenate([pos, vel, acc]),
                                   rtol=1e-15, atol=1e-15)


def test_an_impasse_is_located_as_with_every_end_evaluated(monkeypatch):
    """Example 2 up to its impasse: the stop time and the samples with the margin's sparse
    ends equal those with every end evaluated (ENDS_STRIDE 1), and the margin at the stop is
    on the threshold (the formulation's margin, evaluated there)."""
    p = pinmm.Params()
    sparse = pinmm.simulate(pinmm.example_task(2), p, t_end=14.0, progress=False)
    monkeypatch.setattr(driver, "ENDS_STRIDE", 1)
    every = pinmm.simulate(pinmm.example_task(2), p, t_end=14.0, progress=False)
    assert sparse.status == every.status == "impasse"
    assert sparse.stop_time == every.stop_time
    np.testing.assert_array_equal(sparse.y, every.y)
    np.testing.assert_array_equal(sparse.tau1, every.tau1)
    assert sparse.servo.margin[-1] > sparse.impasse_tol
