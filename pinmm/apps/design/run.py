"""The design page's time-domain run: :func:`pinmm.simulate` at the page's inputs and its
backend-neutral scene (:class:`pinmm.viz.SceneTrack`, the same scene the meshcat viewer
draws), computed in the page's worker process (:mod:`pinmm.apps.design.worker`)."""

from __future__ import annotations

from ... import MobileManipulator, Params, StraightLine, simulate
from ...viz import SceneTrack

__all__ = ["RUN_SECONDS", "RUN_DT", "compute_run", "run_scene"]

#: Duration [s] and sampling interval [s] of the background time-domain run.
RUN_SECONDS = 10.0
RUN_DT = 0.02


def compute_run(params: Params, task: StraightLine, elbow: int, interaction: bool,
                contact: str, road) -> SceneTrack:
    """The 3D view's run: :func:`pinmm.simulate` of ``task`` (a StraightLine in {S}) with
    ``params``, ``elbow`` (+1 / -1), ``interaction`` (bool), ``contact`` ("unilateral" /
    "bilateral") and ``road`` (a road profile) for ``RUN_SECONDS`` [s] sampled at ``RUN_DT``
    [s], and its :func:`run_scene` (a module-level function, so that the worker process can
    run it)."""
    result = simulate(task, params, t_end=RUN_SECONDS, dt=RUN_DT, interaction=interaction,
                      elbow=elbow, road=road, contact=contact, progress=False)
    return run_scene(result, MobileManipulator(params), road)


def run_scene(result, mm: MobileManipulator, road) -> SceneTrack:
    """The scene the 3D view animates for the SimulationResult ``result`` of the
    MobileManipulator ``mm`` on ``road``: :meth:`pinmm.viz.SceneTrack.from_result` (per
    sample, in {S} [m]: each URDF visual's pose, the wheels on the road, the springs, the
    end-effector path; the target line; the run's status and message)."""
    return SceneTrack.from_result(result, mm, road=road)
