"""Tasks and the arm's inverse kinematics."""

import math

import numpy as np
import pytest

import pinmm
from pinmm import (InputError, Params, ReachError, SingularityError, StraightLine,
                   example_task)
from pinmm.kinematics import arm_inverse_kinematics
from pinmm.kinematics import SINGULARITY_TOL

from conftest import random_params


def test_examples():
    assert (example_task(1).alpha, example_task(1).beta) == (0.0, 1.2)
    assert (example_task(2).alpha, example_task(2).beta) == (0.35, 0.40)
    assert example_task(1).v_f is None  # taken from the parameters
    with pytest.raises(InputError, match="1 or 2, got 3"):
        example_task(3)


def test_desired_motion_is_on_the_line_at_constant_speed():
    line = StraightLine(0.35, 0.4, v_f=0.5)
    for t in (0.0, 1.3, 7.0):
        pos, vel, acc = line.desired(t)
        assert math.isclose(pos[1], 0.35 * pos[0] + 0.4, rel_tol=1e-15)
        assert math.isclose(np.hypot(*vel), 0.5, rel_tol=1e-15)
        assert math.isclose(pos[0], 0.5 * t * math.cos(math.atan(0.35)), rel_tol=1e-15)
        assert np.all(acc == 0)
    assert line.resolved(Params(v_f=0.9)).v_f == 0.5
    assert StraightLine(0, 1).resolved(Params(v_f=0.9)).v_f == 0.9


@pytest.mark.parametrize("elbow", [1, -1])
def test_inverse_kinematics_round_trip(elbow):
    rng = np.random.default_rng(11)
    for _ in range(30):
        p = random_params(rng)
        mm = pinmm.MobileManipulator(p)
        x, y, psi = rng.uniform(-1, 1), rng.uniform(-0.1, 0.1), rng.uniform(-0.4, 0.4)
        # a reachable target: a random arm pose's end effector
        th = rng.uniform(-np.pi, np.pi, 2)
        th[1] = elbow * rng.uniform(0.05, np.pi - 0.05)
        target = mm.end_effector([x, y, psi, *th])
        t1, t2 = arm_inverse_kinematics(p, x, y, psi, target, elbow)
        assert np.sign(t2) == elbow
        assert np.max(np.abs(mm.end_effector([x, y, psi, t1, t2]) - target)) < 1e-12
        assert math.isclose(t2, th[1], rel_tol=1e-9)


def test_array_kernels_equal_the_float_ones_to_rounding():
    """The inverse-kinematics kernels on numpy arrays (kinematics.ARRAYS, the batched
    formulation's path) give the floats of the scalar path to a few ulps (numpy's vectorised
    cos/sin/atan2 may round differently from libm's by one ulp), on both branches."""
    from pinmm.kinematics import (ARRAYS, arm_base, elbow_angles, inverse_kinematics,
                                  target_in_arm_frame)
    rng = np.random.default_rng(5)
    p = Params()
    n = 200
    x, y, psi = rng.uniform(-1, 1, n), rng.uniform(-0.1, 0.1, n), rng.uniform(-0.4, 0.4, n)
    r = rng.uniform(abs(p.l1 - p.l2) + 0.01, p.l1 + p.l2 - 0.01, n)
    a = rng.uniform(-np.pi, np.pi, n)
    cp, sp = np.cos(psi), np.sin(psi)
    x0, y0 = arm_base(cp, sp, p.c, p.e, x, y)
    X, Y = x0 + r * np.cos(a), y0 + r * np.sin(a)
    elbow = np.where(rng.uniform(size=n) < 0.5, -1, 1)
    rx, ry = target_in_arm_frame(cp, sp, p.c, p.e, x, y, X, Y)
    th1, th2 = elbow_angles(rx, ry, rx * rx + ry * ry, p.l1, p.l2, elbow, ARRAYS)
    one = np.array([inverse_kinematics(p.c, p.e, p.l1, p.l2, float(x[i]), float(y[i]),
                                       float(psi[i]), float(X[i]), float(Y[i]), int(elbow[i]))
                    for i in range(n)])
    assert np.all(np.sign(one[:, 1]) == elbow)
    np.testing.assert_allclose(np.column_stack([th1, th2]), one, rtol=0,
                               atol=8 * np.finfo(float).eps)


def test_unreachable_targets_name_time_distance_and_reach():
    p = Params()
    base = np.array([p.c, p.e])
    with pytest.raises(ReachError, match=r"at t = 2.5 s is at distance 2 m .* \[0, 1.4\] m"):
        arm_inverse_kinematics(p, 0.0, 0.0, 0.0, base + [2.0, 0.0], t=2.5)
    p2 = Params(l1=0.7, l2=0.3)
    with pytest.raises(ReachError, match=r"outside the reach \[0.4, 1\] m"):
        arm_inverse_kinematics(p2, 0.0, 0.0, 0.0, base + [0.1, 0.0])
    assert issubclass(ReachError, ValueError)


@pytest.mark.parametrize("offset, limit", [(-0.5 * SINGULARITY_TOL, "full stretch"),
                                           (0.5 * SINGULARITY_TOL, "fold")])
def test_singular_targets(offset, limit):
    p = Params(l1=0.7, l2=0.3)
    base = np.array([p.c, p.e])
    d = (1.0 if limit == "full stretch" else 0.4) + offset
    with pytest.raises(SingularityError, match=limit):
        arm_inverse_kinematics(p, 0.0, 0.0, 0.0, base + [d, 0.0])
    # just outside the tolerance it solves
    d2 = (1.0 - 2 * SINGULARITY_TOL) if limit == "full stretch" else 0.4 + 2 * SINGULARITY_TOL
    arm_inverse_kinematics(p, 0.0, 0.0, 0.0, base + [d2, 0.0])


def test_singularity_error_is_a_reach_error_and_value_error():
    assert issubclass(SingularityError, ReachError) and issubclass(SingularityError, ValueError)


def test_inverse_kinematics_argument_errors():
    p = Params()
    with pytest.raises(InputError, match="elbow = 0"):
        arm_inverse_kinematics(p, 0, 0, 0, (0.5, 1.0), elbow=0)
    with pytest.raises(InputError, match=r"target must be a point \(X, Y\)"):
        arm_inverse_kinematics(p, 0, 0, 0, (0.5,))
    with pytest.raises(InputError, match="target must be finite"):
        arm_inverse_kinematics(p, 0, 0, 0, (0.5, np.nan))
    with pytest.raises(InputError, match="psi must be finite"):
        arm_inverse_kinematics(p, 0, 0, np.inf, (0.5, 1.0))
    with pytest.raises(InputError, match="t must be finite"):
        example_task(1).desired(np.nan)
