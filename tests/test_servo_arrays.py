"""The servo formulation's array paths (the impasse margin at a batch's step ends, the paper
arm's poses on arrays, the line's target arrays) against independent computations: the reach
from the geometry, the scalar inverse kinematics and the two links' forward kinematics, and
``task.desired``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pinmm
from pinmm.errors import ReachError
from pinmm.formulations.servo import ServoProblem
from pinmm.kinematics import MATH_ON_ARRAYS, elbow_angles, inverse_kinematics, target_reach
from pinmm.tasks import target_arrays


def _servo(example=1):
    p = pinmm.Params()
    task = pinmm.example_task(example).resolved(p)
    prob = ServoProblem(pinmm.MobileManipulator(p), task)
    prob.start(np.zeros(7))
    return p, task, prob


def test_the_margin_on_arrays_checks_the_reach_at_every_end():
    """A state out of the arm's reach at any end raises (the reach from the geometry says it
    is out); within reach, each end's det S is the scalar margin's to the bit."""
    p, task, prob = _servo()
    t = np.linspace(0.1, 1.0, 40)
    S = np.zeros((7, t.size))
    S[0, 17] = 5.0  # the vehicle 5 m up: the line at 1.2 m out of the arm's reach
    X, Y = task.desired(float(t[17]))[0]
    d, margin, inner, outer = target_reach(p.c, p.e, p.l1, p.l2, p.v * t[17], 5.0, 0.0, X, Y)
    assert margin < 0.0
    with pytest.raises(ReachError):
        prob._margin_dets(t, S)
    S[0, 17] = 0.0
    np.testing.assert_array_equal(prob._margin_dets(t, S),
                                  [prob._margin_det(float(ti), 0.0, 0.0) for ti in t])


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


def test_the_reach_test_on_arrays_is_the_scalar_one_and_the_geometrys():
    """inside_reach_arrays at each element is the scalar test, and away from the limits the
    geometry's: |l1 - l2| + tol < d < l1 + l2 - tol; reach_squares are those limits squared."""
    from pinmm.kinematics import (SINGULARITY_TOL, _inside_reach, inside_reach_arrays,
                                  reach_squares)
    l1, l2, tol = 0.7, 0.5, SINGULARITY_TOL
    lo2, hi2 = reach_squares(l1, l2)
    assert lo2 == pytest.approx((0.2 + tol) ** 2, rel=1e-15)
    assert hi2 == pytest.approx((1.2 - tol) ** 2, rel=1e-15)
    d = np.concatenate([np.linspace(0.0, 1.5, 301), [0.2 + tol, 1.2 - tol]])
    dd = d * d
    inside = inside_reach_arrays(dd, l1, l2)
    assert inside.tolist() == [_inside_reach(x, l1, l2) for x in dd.tolist()]
    far = (np.abs(d - (0.2 + tol)) > 1e-9) & (np.abs(d - (1.2 - tol)) > 1e-9)
    np.testing.assert_array_equal(inside[far], ((0.2 + tol < d) & (d < 1.2 - tol))[far])
