"""One run of a study: simulate a grid point and reduce the result to a row of the table.

:func:`run_one` is what the executors call (a module-level function, importable by process
pools and Dask workers); it depends on nothing but its :class:`pinmm.studies.spec.Run`, so a
run gives the same row serially, on a process pool or on a Dask cluster.
"""

from __future__ import annotations

from ..errors import PinmmError
from ..simulate import simulate
from ..system.model import MobileManipulator
from .outputs import evaluate
from .spec import Run

__all__ = ["run_one", "row_of", "simulate_keywords"]


def simulate_keywords(run: Run, t_end: float | None = None) -> dict:
    """The keywords of :func:`pinmm.simulate` for ``run`` (``t_end`` [s] instead of the run's
    when given): task, params, t_end, road and the study's simulate keywords; for a URDF arm
    (``run.arm``) the model ``MobileManipulator(params, arm=run.arm)`` on the run's road (the
    harmonic road of its params by default) with the study's ``deflection`` and ``forces``,
    which simulate takes from the model."""
    kw = {"task": run.task, "params": run.params,
          "t_end": run.t_end if t_end is None else t_end, **run.simulate}
    if run.arm is None:
        return {**kw, "road": run.road}
    p = run.params
    kw["model"] = MobileManipulator(p, deflection=kw.pop("deflection", "small_angle"),
                                    road=run.road, forces=kw.pop("forces", None), arm=run.arm)
    return kw


def row_of(run: Run, result) -> dict:
    """The row {column: value} of ``run`` from its :class:`pinmm.SimulationResult`: the run
    index, the grid point, the outputs (None where they cannot be computed), ``status`` (the
    result's) and ``message`` (the result's, then why any output is empty)."""
    values, notes = evaluate(result, run.outputs, run.window, run.t_end)
    message = "; ".join([m for m in [result.message] if m] + notes)
    return {"run": run.index, **run.point, **values, "status": result.status,
            "message": message}


def run_one(run: Run) -> dict:
    """Simulate ``run`` and return its row (:func:`row_of`). A pinmm error raised by the
    simulation (e.g. a task unreachable at the start for this grid point) gives a row with
    status "error", empty outputs and the error in ``message``; any other exception is a bug
    and propagates."""
    try:
        result = simulate(progress=False, **simulate_keywords(run))
    except PinmmError as exc:
        return {"run": run.index, **run.point, **{o.name: None for o in run.outputs},
                "status": "error", "message": f"{type(exc).__name__}: {exc}"}
    return row_of(run, result)
