"""One run of a study: simulate a grid point and reduce the result to a row of the table.

:func:`run_one` is what the executors call (a module-level function, importable by process
pools and Dask workers); it depends on nothing but its :class:`pinmm.studies.spec.Run`, so a
run gives the same row serially, on a process pool or on a Dask cluster.
"""

from __future__ import annotations

from ..errors import PinmmError
from ..simulate import simulate
from .outputs import evaluate
from .spec import Run

__all__ = ["run_one", "row_of"]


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
        result = simulate(run.task, run.params, t_end=run.t_end, road=run.road,
                          progress=False, **run.simulate)
    except PinmmError as exc:
        return {"run": run.index, **run.point, **{o.name: None for o in run.outputs},
                "status": "error", "message": f"{type(exc).__name__}: {exc}"}
    return row_of(run, result)
