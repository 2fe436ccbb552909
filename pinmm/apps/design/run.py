"""The design page's time-domain run: :func:`pinmm.simulate` at the page's inputs and its
backend-neutral scene (:class:`pinmm.viz.SceneTrack`, the same scene the meshcat viewer
draws), computed in the page's worker process (:mod:`pinmm.apps.design.worker`).

The page streams the run (:func:`run_stages`): its first ``FIRST_SECONDS`` come back first, so
that the 3D view moves after a fraction of the whole run's time, then the whole run replaces
it (the animation goes on where it was).

With a real arm from a URDF (``arm``, a :class:`pinmm.Arm`) the run is simulated with the
vehicle carrying that arm; while :func:`pinmm.simulate` refuses such a model
(:class:`pinmm.errors.NotSupportedError`), the view shows the arm at the start of the line
instead (:func:`arm_at_start`, one sample, status "not simulated" and the reason)."""

from __future__ import annotations

import numpy as np

from ... import MobileManipulator, Params, StraightLine, simulate
from ...errors import NotSupportedError, PinmmError
from ...kinematics import planar_inverse_kinematics
from ...viz import SceneTrack

__all__ = ["RUN_SECONDS", "RUN_DT", "FIRST_SECONDS", "compute_run", "run_stages", "run_scene",
           "arm_at_start"]

#: Duration [s] and sampling interval [s] of the background time-domain run.
RUN_SECONDS = 10.0
RUN_DT = 0.02
#: Duration [s] of the run's first part (:func:`run_stages`).
FIRST_SECONDS = 1.0


def compute_run(params: Params, task: StraightLine, elbow: int, interaction: bool,
                contact: str, road, arm=None, t_end: float = RUN_SECONDS) -> SceneTrack:
    """The 3D view's run: :func:`pinmm.simulate` of ``task`` (a StraightLine in {S}) with
    ``params``, ``elbow`` (+1 / -1), ``interaction`` (bool), ``contact`` ("unilateral" /
    "bilateral") and ``road`` (a road profile) for ``t_end`` [s] (default ``RUN_SECONDS``)
    sampled at ``RUN_DT`` [s], and its :func:`run_scene` (a module-level function, so that the
    worker process can run it). With ``arm`` (a :class:`pinmm.Arm`), the vehicle carries it;
    a run that simulate does not support yet is :func:`arm_at_start`."""
    if arm is None:
        mm, extra = MobileManipulator(params), {}
    else:
        mm = MobileManipulator(params, arm=arm)
        extra = {"model": mm}
    try:
        result = simulate(task, params, t_end=t_end, dt=RUN_DT, interaction=interaction,
                          elbow=elbow, road=road, contact=contact, progress=False, **extra)
    except NotSupportedError as exc:
        if arm is None:
            raise
        return arm_at_start(mm, task, elbow, road, str(exc))
    return run_scene(result, mm, road)


def arm_at_start(mm: MobileManipulator, task: StraightLine, elbow: int, road,
                 why: str) -> SceneTrack:
    """One sample: the vehicle at rest (x = y = psi = 0) and the arm with its end effector
    at the start of the line, (0, beta) [m] in {S} (a three-joint arm with its tool level,
    angle 0 in {S}); at zero joint angles when that point is out of reach.

    Args:
        mm: the :class:`pinmm.MobileManipulator` carrying the URDF arm.
        task: the :class:`pinmm.StraightLine` Y = alpha X + beta in {S}.
        elbow: the inverse-kinematics branch, +1 or -1.
        road: the road drawn (``height(X)`` [m] of X [m] in {S}).
        why: the reason there is no run, in the track's message.
    """
    n = mm.model.nq - 3
    where = "the arm at the start of the line"
    try:
        theta = planar_inverse_kinematics(mm, 0.0, 0.0, 0.0, (0.0, task.beta), elbow,
                                          0.0 if n == 3 else None)
    except PinmmError as exc:
        theta, where = np.zeros(n), f"the arm at zero joint angles (the line's start: {exc})"
    q = np.concatenate([np.zeros(3), theta])[None, :]
    return SceneTrack.from_configurations(
        mm, np.zeros(1), q, road=road, line=(float(task.alpha), float(task.beta)),
        status="not simulated", message=f"{where}; {why}")


def run_stages(params: Params, task: StraightLine, elbow: int, interaction: bool,
               contact: str, road, arm=None):
    """The run of :func:`compute_run` streamed, a generator (the worker sends what it
    yields at once): it yields the first ``FIRST_SECONDS`` [s] and returns the whole
    ``RUN_SECONDS`` [s] (a run whose first part already stopped, at an impasse or out of
    reach, is returned as it is). ``params``, ``task``, ``elbow``, ``interaction``,
    ``contact``, ``road`` and ``arm`` as for :func:`compute_run`."""
    first = compute_run(params, task, elbow, interaction, contact, road, arm, FIRST_SECONDS)
    if first.status != "finished":
        return first
    yield first
    return compute_run(params, task, elbow, interaction, contact, road, arm)


def run_scene(result, mm: MobileManipulator, road) -> SceneTrack:
    """The scene the 3D view animates for the SimulationResult ``result`` of the
    MobileManipulator ``mm`` on ``road``: :meth:`pinmm.viz.SceneTrack.from_result` (per
    sample, in {S} [m]: each URDF visual's pose, the wheels on the road, the springs, the
    end-effector path; the target line; the run's status and message)."""
    return SceneTrack.from_result(result, mm, road=road)
