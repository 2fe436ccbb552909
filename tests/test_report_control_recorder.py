"""The controller comparison's cheaper paths: the peak recorder around a built-in controller
takes the forward formulation's float path (the runs are those under the controller itself),
and the end-effector error's positions are the model's end-effector frame (checked against
MobileManipulator.frame_positions and the planar chain's closed form)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import pinmm
from pinmm import MobileManipulator, Params, simulate
from pinmm.apps.report.controllers import PeakRecorder, end_effector_error
from pinmm.control import Controller
from pinmm.tasks import example_task


def _same_run(a, b) -> list:
    """Names of the fields (other than the wall time) in which two results differ."""
    out = []
    for f in dataclasses.fields(a):
        if f.name == "wall_time":
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        same = (np.array_equal(x, y, equal_nan=True) if isinstance(x, np.ndarray)
                else x == y)
        if not same:
            out.append(f.name)
    return out


def test_recorder_of_a_builtin_takes_the_float_path_and_changes_no_run():
    """Around PD + gravity (which reads no desired accelerations) the recorder is a
    Controller whose call is the base class's (the formulation's float path), reads the
    desired accelerations as the controller does, returns the controller's torques, and a
    limited run under it is the run under the controller itself, its peaks the largest
    commanded torques of that run."""
    c = pinmm.control.PDGravity([850.0, 130.0], [90.0, 14.0])
    rec = PeakRecorder(c)
    assert isinstance(rec, Controller) and type(rec).__call__ is Controller.__call__
    assert rec.reads_desired_accelerations is c.reads_desired_accelerations is False
    assert rec.describe() == c.describe() and rec.to_dict() == c.to_dict()
    task = example_task(1)
    a = simulate(task, t_end=0.5, controller=rec, torque_limits=(12.0, 9.0), progress=False)
    b = simulate(task, t_end=0.5, controller=c, torque_limits=(12.0, 9.0), progress=False)
    assert _same_run(a, b) == []
    assert max(rec.peak) < math.inf
    assert np.all(np.max(np.abs(b.controller.tau_commanded), axis=0) <= rec.peak)


def test_recorder_of_a_plain_callable_returns_its_value():
    """A plain callable stays behind the general recorder: its values come back unchanged."""
    rec = PeakRecorder(lambda t, state: (2.0, -7.0))
    assert not isinstance(rec, Controller)
    assert rec(0.0, None) == (2.0, -7.0) and rec.peak == [2.0, 7.0]


def test_end_effector_positions_are_the_models_end_effector():
    """ee of end_effector_error equals MobileManipulator.frame_positions' end effector bit
    for bit at every sample, and the planar closed form (arm base (c, e) in {B} turned by
    psi, links l1 and l2 at psi + theta1 and psi + theta1 + theta2) to 1e-12 m."""
    p = Params()
    mm = MobileManipulator(p)
    task = example_task(2)
    r = simulate(task, p, t_end=0.5, progress=False)
    ee, err, line = end_effector_error(mm, task, r)
    ref = np.array([mm.frame_positions(q)["end_effector"] for q in r.q])
    assert np.array_equal(ee, ref)
    x, y, psi, t1, t2 = r.q.T
    bx = x + p.c * np.cos(psi) - p.e * np.sin(psi)
    by = y + p.c * np.sin(psi) + p.e * np.cos(psi)
    X = bx + p.l1 * np.cos(psi + t1) + p.l2 * np.cos(psi + t1 + t2)
    Y = by + p.l1 * np.sin(psi + t1) + p.l2 * np.sin(psi + t1 + t2)
    assert np.max(np.abs(ee - np.column_stack([X, Y]))) < 1e-12
    np.testing.assert_allclose(err, np.linalg.norm(ee - r.desired, axis=1), rtol=0,
                               atol=1e-15)


def test_a_recorder_pickles_and_copies_with_its_peaks():
    """A recorder sent to a process pool or copied keeps its kind, controller and peaks (its
    __new__ takes no argument there)."""
    import copy
    import pickle
    for ctrl in (pinmm.control.PDGravity(400.0, 40.0), abs):
        rec = PeakRecorder(ctrl)
        rec._record((3.0, -4.0))
        for twin in (pickle.loads(pickle.dumps(rec)), copy.deepcopy(rec)):
            assert type(twin) is type(rec) and twin.peak == [3.0, 4.0]
            assert twin.describe() == rec.describe()
