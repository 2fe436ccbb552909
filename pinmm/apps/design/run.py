"""The design page's time-domain run: :func:`pinmm.simulate` at the page's inputs and its
backend-neutral scene (:class:`pinmm.viz.SceneTrack`, the same scene the meshcat viewer
draws), computed in the page's worker process (:mod:`pinmm.apps.design.worker`).

The page streams the run (:func:`run_stages`): its first ``FIRST_SECONDS`` come back first, so
that the 3D view moves after a fraction of the whole run's time, then the whole run replaces
it (the animation goes on where it was).

With a real arm from a URDF (``arm``, a :class:`pinmm.Arm` of 2 or 3 joints) the run is
simulated with the vehicle carrying that arm (``simulate(..., model=MobileManipulator(params,
arm=arm))``; an arm of 3 joints holds the task's tool angle)."""

from __future__ import annotations

from ... import MobileManipulator, Params, StraightLine, simulate
from ...viz import SceneTrack

__all__ = ["RUN_SECONDS", "RUN_DT", "FIRST_SECONDS", "compute_run", "run_stages", "run_scene"]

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
    worker process can run it). With ``arm`` (a :class:`pinmm.Arm`), the vehicle carries it."""
    mm = MobileManipulator(params, road=road, arm=arm)
    result = simulate(task, params, t_end=t_end, dt=RUN_DT, interaction=interaction,
                      elbow=elbow, contact=contact, progress=False, model=mm)
    return run_scene(result, mm, road)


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
