"""The runs the report needs and their orchestration: Examples 1 and 2 with and without
dynamic interaction (and Example 1 with the paper's Section V scheme), Example 2 run past the
paper's 10 s to where each run stops (both elbow branches, with and without interaction), the
time-domain speed sweeps, the linear sweeps and modes of :mod:`pinmm.linear`, and the real
roads (the lift-off map of :mod:`pinmm.studies.liftoff`, linear and time domain, and the
ISO 8608 random response of :mod:`pinmm.linear.random`), on one executor."""

from __future__ import annotations

import sys
from concurrent.futures import Executor, Future, ThreadPoolExecutor, as_completed

import numpy as np

from ...errors import InputError
from ...linear import modes, random_response
from ...params import Params
from ...road import ISO8608Road
from ...simulate import simulate
from ... import MobileManipulator
from ...studies import lift_off_map, sweep
from ...tasks import example_task
from .controllers import (ControlRun, PeakRecorder, bandwidth_gains, comparison_controllers,
                          control_key, end_effector_error, limited_twin)
from .definitions import (CONTROL_EXAMPLES, DEFAULT_SPEEDS, EX2_END_T, ISO_BAND, ISO_CLASSES,
                          ISO_EXTRA_CLASSES, ISO_SPEEDS, LIFT_OFF_DT, LIFT_OFF_LINEAR_SPEEDS,
                          LIFT_OFF_REL_TOL, LIFT_OFF_SPEEDS, LIFT_OFF_T_SETTLE, LIMIT_FRACTION,
                          LIMIT_SWEEP, DEMAND_WINDOW, LINEAR_SPEEDS, ROAD_TABLE_SPEEDS, T_END,
                          UNAVAILABLE, speed_grid)
from .measures import extreme

__all__ = ["RUNS", "END_RUNS", "check_speeds", "log", "run_example", "run_to_end",
           "run_simulations", "linear_sweeps", "linear_modes", "coupled_modes",
           "check_road_speeds", "real_road_runs", "torque_demand", "control_jobs", "twin_key",
           "job_limits", "run_control",
           "start_control_runs", "finish_control_runs", "control_modes"]

#: The example runs, key: (example, interaction, method).
RUNS = {
    "ex1_with": (1, True, "exact"), "ex1_without": (1, False, "exact"),
    "ex2_with": (2, True, "exact"), "ex2_without": (2, False, "exact"),
    "ex1_with_paper": (1, True, "paper"), "ex1_without_paper": (1, False, "paper"),
}
#: Example 2 run to its end (``EX2_END_T`` s, exact method), key: (elbow, interaction).
END_RUNS = {
    "elbow+1_with": (1, True), "elbow-1_with": (-1, True),
    "elbow+1_without": (1, False), "elbow-1_without": (-1, False),
}


def log(progress: bool, msg: str) -> None:
    """Write ``reproduce: msg`` to stderr when ``progress``."""
    if progress:
        sys.stderr.write(f"reproduce: {msg}\n")
        sys.stderr.flush()


def check_speeds(speeds) -> np.ndarray:
    """The sweep speeds [m/s]: :data:`DEFAULT_SPEEDS` for None, N speeds from 0.05 to 1 m/s
    for an int N >= 2, or an array of at least 2 finite speeds > 0 (InputError otherwise)."""
    if speeds is None:
        return DEFAULT_SPEEDS.copy()
    if isinstance(speeds, (int, np.integer)) and not isinstance(speeds, bool):
        if speeds < 2:
            raise InputError(f"speeds = {speeds} is invalid: need at least 2 speeds")
        return np.linspace(0.05, 1.0, int(speeds))
    sp = np.asarray(speeds, dtype=float).ravel()
    if sp.size < 2 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
        raise InputError(f"speeds must hold at least 2 finite speeds > 0 m/s, got "
                         f"{sp.tolist()}")
    return sp


def run_example(job):
    """One example run of :data:`RUNS`: ``job`` = (task, params, interaction, method); a
    :class:`SimulationResult` of ``T_END`` s, elbow branch +1."""
    task, params, interaction, method = job
    return simulate(task, params, t_end=T_END, interaction=interaction, elbow=1, method=method)


def run_to_end(job):
    """One run of :data:`END_RUNS`: ``job`` = (task, params, interaction, elbow); a
    :class:`SimulationResult` of Example 2 up to ``EX2_END_T`` s or to where it stops
    (exact method, default ``impasse_tol``)."""
    task, params, interaction, elbow = job
    return simulate(task, params, t_end=EX2_END_T, interaction=interaction, elbow=elbow,
                    progress=False)


def run_simulations(params: Params, speeds, pool: Executor | None,
                    progress: bool) -> tuple[dict, dict, dict, list]:
    """(results, end_runs, sweeps, notes) for ``params`` (``progress``: messages and bars on
    stderr): every run of :data:`RUNS`, every run of
    :data:`END_RUNS` (Example 2 to its end) and the time-domain sweeps "time_with",
    "time_without" of Example 1 (v_f = v) over ``speeds`` [m/s]. The example runs are queued
    on ``pool`` first, then the sweeps on the same pool (in this process without one).
    ``notes`` names every run of :data:`RUNS` or sweep speed that did not finish (the runs of
    :data:`END_RUNS` stop by design)."""
    run_jobs = {k: (example_task(ex), params, inter, method)
                for k, (ex, inter, method) in RUNS.items()}
    end_jobs = {k: (example_task(2), params, inter, elbow)
                for k, (elbow, inter) in END_RUNS.items()}
    log(progress, "examples 1 and 2 with and without interaction (10 s each), example 2 to "
        f"its end (up to {EX2_END_T:g} s, both elbows), then the sweeps")
    futures = {k: pool.submit(run_example, j) for k, j in run_jobs.items()} if pool else {}
    end_futures = {k: pool.submit(run_to_end, j) for k, j in end_jobs.items()} if pool else {}
    task1 = example_task(1)
    sweeps: dict = {}
    for key, inter in (("time_with", True), ("time_without", False)):
        sweeps[key] = sweep(speeds, task1, params, interaction=inter, executor=pool,
                            max_workers=1 if pool is None else None, progress=progress)
    results = ({k: f.result() for k, f in futures.items()} if pool else
               {k: run_example(j) for k, j in run_jobs.items()})
    end_runs = ({k: f.result() for k, f in end_futures.items()} if pool else
                {k: run_to_end(j) for k, j in end_jobs.items()})
    notes = []
    for k, r in results.items():
        if not r.finished:
            notes.append(f"run {k} stopped at t = {r.t[-1]:.4g} s ({r.status}: {r.message}); "
                         "its windowed numbers are n/a")
    for key in ("time_with", "time_without"):
        bad = [f"{v:g} m/s ({s})" for v, s in zip(sweeps[key].speeds, sweeps[key].status)
               if s != "finished"]
        if bad:
            notes.append(f"sweep {key}: simulations that did not finish (amplitude NaN): "
                         + "; ".join(bad))
    return results, end_runs, sweeps, notes


def linear_sweeps(speeds, params: Params) -> tuple[dict, str | None]:
    """({"linear_with": ..., "linear_without": ...}, None): the :mod:`pinmm.linear` frequency
    response of Example 1 for ``params`` at :data:`LINEAR_SPEEDS` speeds over the range of
    ``speeds`` [m/s];
    or ({}, note) when that sweep fails (the report then says the linear curves are
    unavailable)."""
    lin = np.linspace(np.min(speeds), np.max(speeds), LINEAR_SPEEDS)
    task = example_task(1)
    try:
        lw = sweep(lin, task, params, interaction=True, method="linear", progress=False)
        lo = sweep(lin, task, params, interaction=False, method="linear", progress=False)
    except UNAVAILABLE as exc:  # not to be had at these parameters: a note
        return {}, (f"the linear sweep failed ({type(exc).__name__}: {exc}): the linear "
                    "curves are unavailable")
    return {"linear_with": lw, "linear_without": lo}, None


def linear_modes(params: Params) -> tuple[dict | None, str | None]:
    """({"natural_frequencies_hz", "critical_speeds_m_s"}, None) of the vehicle alone with
    ``params`` by :func:`pinmm.linear.modes`, or (None, note) when it fails."""
    try:
        md = modes(None, params)
        return {"natural_frequencies_hz": [float(f) for f in md.natural_frequencies],
                "critical_speeds_m_s": [float(v) for v in md.critical_speeds]}, None
    except UNAVAILABLE as exc:  # not to be had at these parameters: a note
        return None, f"pinmm.linear.modes failed ({type(exc).__name__}: {exc})"


def coupled_modes(params: Params) -> tuple[dict | None, str | None]:
    """(modes, None) of the coupled system with ``params`` linearised on Example 1 with
    interaction (frequencies [Hz], critical speeds [m/s], damping ratios, dominant motion),
    or (None, note) when :func:`pinmm.linear.modes` fails."""
    try:
        md = modes(example_task(1), params, interaction=True)
        return {"natural_frequencies_hz": [float(f) for f in md.natural_frequencies],
                "critical_speeds_m_s": [float(v) for v in md.critical_speeds],
                "damping_ratios": [float(z) for z in md.damping_ratios],
                "dominant": list(md.dominant)}, None
    except UNAVAILABLE as exc:  # not to be had at these parameters: a note
        return None, f"the coupled modes failed ({type(exc).__name__}: {exc})"


def check_road_speeds(speeds, name: str, default) -> np.ndarray:
    """Speeds [m/s] of the real-road sections: ``default`` for ``speeds`` None, else at least
    one finite speed > 0 (sorted, without duplicates; InputError otherwise, naming ``name``)."""
    if speeds is None:
        return np.array(default, dtype=float)
    try:
        sp = np.asarray(speeds, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be speeds [m/s], got {speeds!r}") from None
    if sp.size < 1 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
        raise InputError(f"{name} must hold at least 1 finite speed > 0 m/s, got "
                         f"{sp.tolist()}")
    return np.unique(sp)


def real_road_runs(params: Params, pool: Executor | None, lift_off_speeds=None,
                   table_speeds=None, progress: bool = False) -> tuple[dict, list]:
    """(real, notes): the report's real-road analyses of Example 1 with v_f = v, for
    ``params``; ``progress`` writes a message on stderr.

    ``real["table_speeds"]``: the table's speeds [m/s] (``table_speeds``, default
    :data:`ROAD_TABLE_SPEEDS`). ``real["lift_off"]``: :class:`pinmm.studies.liftoff.LiftOffMap`
    "time_with", "time_without" (root-finding of bilateral time-domain runs on ``pool`` at
    ``lift_off_speeds``, default :data:`LIFT_OFF_SPEEDS`, and at the table speeds; relative
    width :data:`LIFT_OFF_REL_TOL`, settling :data:`LIFT_OFF_T_SETTLE`, sampling
    :data:`LIFT_OFF_DT`; the two maps run at once, their runs share the pool) and
    "linear_with", "linear_without" (:data:`LIFT_OFF_LINEAR_SPEEDS` speeds over the range,
    the time-domain speeds among them). ``real["iso8608"]``: class -> the
    :class:`pinmm.linear.RandomResponse` with interaction on the ISO 8608 road of that class
    (band :data:`ISO_BAND` [cycles/m]) at :data:`ISO_SPEEDS` speeds (the table speeds among
    them), for :data:`ISO_CLASSES` and :data:`ISO_EXTRA_CLASSES`. A part that fails is left
    out and named in ``notes`` (the report then says it is unavailable)."""
    table = check_road_speeds(table_speeds, "table_speeds", ROAD_TABLE_SPEEDS)
    time_sp = np.union1d(check_road_speeds(lift_off_speeds, "lift_off_speeds",
                                           LIFT_OFF_SPEEDS), table)
    lo, hi = float(min(time_sp.min(), 0.05)), float(max(time_sp.max(), 1.5))
    task = example_task(1)
    real: dict = {"table_speeds": table, "lift_off": {}, "iso8608": {}}
    notes: list = []
    log(progress, f"lift-off map: {time_sp.size} speeds in the time domain (bilateral runs, "
        f"with and without interaction), {LIFT_OFF_LINEAR_SPEEDS} linear; ISO 8608 classes "
        f"{ISO_CLASSES[0]}-{ISO_EXTRA_CLASSES[-1]} at {ISO_SPEEDS} speeds")

    def time_map(inter):
        return lift_off_map(time_sp, task, params, interaction=inter, method="time",
                            rel_tol=LIFT_OFF_REL_TOL, t_settle=LIFT_OFF_T_SETTLE,
                            dt=LIFT_OFF_DT, executor=pool,
                            max_workers=1 if pool is None else None)

    futures = {}
    threads = ThreadPoolExecutor(max_workers=2) if pool is not None else None
    try:
        if threads is not None:  # both maps at once: their runs share the process pool
            futures = {k: threads.submit(time_map, inter)
                       for k, inter in (("time_with", True), ("time_without", False))}
        lin_sp = speed_grid(LIFT_OFF_LINEAR_SPEEDS, time_sp, lo, hi)
        for key, inter in (("linear_with", True), ("linear_without", False)):
            try:
                real["lift_off"][key] = lift_off_map(lin_sp, task, params, interaction=inter,
                                                     method="linear")
            except UNAVAILABLE as exc:  # not to be had at these parameters: a note
                notes.append(f"the linear lift-off map {key} failed ({type(exc).__name__}: "
                             f"{exc}): unavailable")
        iso_sp = speed_grid(ISO_SPEEDS, table, lo, hi)
        for cls in ISO_CLASSES + ISO_EXTRA_CLASSES:
            road = ISO8608Road(cls, n_min=ISO_BAND[0], n_max=ISO_BAND[1])
            try:
                real["iso8608"][cls] = random_response(iso_sp, task, road, params,
                                                       interaction=True)
            except UNAVAILABLE as exc:  # not to be had at these parameters: a note
                notes.append(f"the random response to ISO 8608 class {cls} failed "
                             f"({type(exc).__name__}: {exc}): unavailable")
        for key, inter in (("time_with", True), ("time_without", False)):
            try:
                real["lift_off"][key] = (futures[key].result() if key in futures
                                         else time_map(inter))
            except UNAVAILABLE as exc:  # not to be had at these parameters: a note
                notes.append(f"the time-domain lift-off map {key} failed "
                             f"({type(exc).__name__}: {exc}): unavailable")
    finally:
        if threads is not None:
            threads.shutdown()
    return real, notes


def torque_demand(result) -> list[float]:
    """[max |tau1|, max |tau2|] [N m] of the servo run ``result`` over
    :data:`DEMAND_WINDOW` (after the start-up transient): the torques the arm needs to
    follow its line, on which the comparison's limits are set."""
    return [extreme(s, result.t, "max_abs", *DEMAND_WINDOW)[0]
            for s in (result.tau1, result.tau2)]


def control_jobs(params: Params, results: dict,
                 t_end: float = T_END) -> tuple[dict, dict, dict]:
    """(gains, jobs, sweep_jobs) of the controller comparison for ``params``: per example of
    :data:`CONTROL_EXAMPLES` ("ex1", "ex2") the gains of
    :func:`pinmm.apps.report.controllers.bandwidth_gains` at the initial q of its servo run
    ``results["ex{k}_with"]``; one :func:`run_control` job per (example, interaction,
    controller, limits): ``t_end`` [s], with the torque limits
    :data:`LIMIT_FRACTION` times :func:`torque_demand` of the servo run of the same example
    and interaction (``results["ex{k}_with"]`` / ``["ex{k}_without"]``), or none; and the
    limit sweep, one job per example with interaction, controller and fraction of
    :data:`LIMIT_SWEEP` other than :data:`LIMIT_FRACTION` (whose runs are in ``jobs``).
    Job keys: :func:`pinmm.apps.report.controllers.control_key`."""
    model = MobileManipulator(params)
    gains, jobs, sweep_jobs = {}, {}, {}
    for ex in CONTROL_EXAMPLES:
        g = bandwidth_gains(model, results[f"ex{ex}_with"].q[0])
        gains[f"ex{ex}"] = g
        controllers = comparison_controllers(g)
        for inter in (True, False):
            demand = torque_demand(results[f"ex{ex}_{'with' if inter else 'without'}"])
            for ck, c in controllers.items():
                for limited in (False, True):
                    key = control_key(ex, inter, ck, limited)
                    jobs[key] = (key, ex, inter, ck, c, params, float(t_end),
                                 LIMIT_FRACTION if limited else None, demand)
                for f in (LIMIT_SWEEP if inter else ()):
                    if f != LIMIT_FRACTION:
                        key = control_key(ex, inter, ck, True, f)
                        sweep_jobs[key] = (key, ex, inter, ck, c, params, float(t_end), f,
                                           demand)
    return gains, jobs, sweep_jobs


def twin_key(job) -> str | None:
    """The key of the unlimited run of the same example, interaction and controller as the
    :func:`control_jobs` job ``job``, or None for an unlimited job."""
    _, ex, inter, ck, _, _, _, fraction, _ = job
    return None if fraction is None else control_key(ex, inter, ck, False)


def job_limits(job) -> tuple | None:
    """The torque limits (tau1_max, tau2_max) [N m] of the :func:`control_jobs` job ``job``:
    its fraction [-] times its demand [N m] per joint, or None without a fraction."""
    fraction, demand = job[7], job[8]
    return None if fraction is None else tuple(fraction * d for d in demand)


#: The integrator of the controller comparison: LSODA, as in every report since the comparison
#: was added, so that its numbers stay comparable across versions (``simulate``'s default under
#: a controller has been Adams, then AdamsNewton since; the saturated closed loops amplify the integrators' local
#: errors, so the two differ by up to 5e-7 relative in the limit sweep's RMS errors, and by
#: about 1e-10 in the unsaturated runs).
CONTROL_INTEGRATOR = "LSODA"


def run_control(job, twin: ControlRun | None = None) -> ControlRun:
    """One run of :func:`control_jobs`: ``job`` = (key, example, interaction, controller key,
    controller, params, t_end [s], fraction [-] or None, demand [N m] per joint); the torque
    limits are fraction times demand (none without a fraction); elbow branch +1, the
    end-effector error recomputed from the run's q
    (:func:`pinmm.apps.report.controllers.end_effector_error`), the largest commanded torques
    recorded (:class:`pinmm.apps.report.controllers.PeakRecorder`). A limited job whose
    unlimited ``twin`` (:func:`twin_key`) never commanded more than the limits is that run
    (:func:`pinmm.apps.report.controllers.limited_twin`): it is not integrated again. The
    integrator is :data:`CONTROL_INTEGRATOR`."""
    key, ex, inter, ck, controller, params, t_end, fraction, _ = job
    limits = job_limits(job)
    if limits is not None and twin is not None:
        same = limited_twin(twin, key, limits, fraction)
        if same is not None:
            return same
    task = example_task(ex)
    recorder = PeakRecorder(controller)
    r = simulate(task, params, t_end=t_end, interaction=inter, elbow=1, controller=recorder,
                 torque_limits=limits, progress=False, integrator=CONTROL_INTEGRATOR)
    ee, err, line = end_effector_error(MobileManipulator(params), task, r)
    return ControlRun(key=key, example=ex, interaction=inter, controller=ck,
                      limited=limits is not None, torque_limits=limits, result=r, ee=ee,
                      error=err, error_line=line, fraction=fraction,
                      peak_commanded=tuple(recorder.peak))


def start_control_runs(params: Params, results: dict, pool: Executor | None,
                       t_end: float = T_END, progress: bool = False) -> dict:
    """Queue the comparison runs and the limit sweep of :func:`control_jobs` (for
    ``params``, the servo runs ``results`` and the duration ``t_end`` [s]) on ``pool``
    (``progress``: a message on stderr); returns the pending work for
    :func:`finish_control_runs` ("gains", "jobs", "sweep_jobs", "futures": key -> future,
    empty without a pool). The unlimited runs go first; each limited run is queued when its
    unlimited twin has finished, unless the twin shows that the limits clip nothing
    (:func:`run_control`), by a thread of this process ("dispatch")."""
    gains, jobs, sweep_jobs = control_jobs(params, results, t_end)
    log(progress, f"controller comparison: {len(jobs)} runs of {t_end:g} s, and "
        f"{len(sweep_jobs)} more for the limit sweep")
    pending = {"gains": gains, "jobs": jobs, "sweep_jobs": sweep_jobs, "futures": {}}
    if pool is None:
        return pending
    every = {**jobs, **sweep_jobs}
    twins = {k: pool.submit(run_control, j) for k, j in every.items() if twin_key(j) is None}
    limited = {k: j for k, j in every.items() if twin_key(j) is not None}
    futures = {k: Future() for k in limited}
    dispatch = ThreadPoolExecutor(max_workers=1)
    dispatch.submit(_dispatch, pool, twins, limited, futures)
    dispatch.shutdown(wait=False)
    pending["futures"] = {**twins, **futures}
    return pending


def _dispatch(pool: Executor, twins: dict, limited: dict, futures: dict) -> None:
    """Resolve the future ``futures[k]`` of each limited job ``limited[k]`` once its twin
    (the future ``twins[twin_key(job)]``) is done: the twin itself when the limits clip
    nothing, else the run queued on ``pool``. An error on the way (a pool shut down or
    broken) is the outcome of every future not yet resolved, so that no collector waits for
    ever."""
    handled = set()
    try:
        keys = {f: k for k, f in twins.items()}
        for fut in as_completed(keys):
            twin = fut.result() if fut.exception() is None else None
            for k, job in limited.items():
                if twin_key(job) != keys[fut]:
                    continue
                same = (limited_twin(twin, k, job_limits(job), job[7]) if twin is not None
                        else None)
                if same is not None:
                    futures[k].set_result(same)
                else:
                    _chain(pool.submit(run_control, job), futures[k])
                handled.add(k)
    finally:
        error = sys.exc_info()[1]  # the error leaving this function, if any
        for k, f in futures.items():
            if k not in handled:
                f.set_exception(error or RuntimeError(
                    f"the controller run {k} was never queued: its unlimited twin "
                    f"{twin_key(limited[k])} is not among the runs"))


def _chain(source, target) -> None:
    """Hand the outcome of the future ``source`` to the future ``target`` when it is done."""
    def done(f):
        exc = f.exception()
        if exc is None:
            target.set_result(f.result())
        else:
            target.set_exception(exc)
    source.add_done_callback(done)


def finish_control_runs(pending: dict, part: str = "jobs") -> tuple[dict, list]:
    """(runs, notes): key -> :class:`pinmm.apps.report.controllers.ControlRun` of the pending work
    of :func:`start_control_runs`, its comparison (``part`` "jobs") or its limit sweep
    ("sweep_jobs"), run here where no pool took them (a limited run after its unlimited
    twin, which it may be: :func:`run_control`; ``pending["done"]`` keeps the runs of every
    part collected so far); and a note per run that did not finish or failed (a failed run
    is left out)."""
    runs, notes = {}, []
    done = pending.setdefault("done", {})
    for k, job in pending[part].items():
        try:
            fut = pending["futures"].get(k)
            runs[k] = done[k] = (fut.result() if fut is not None
                                 else run_control(job, done.get(twin_key(job))))
        except UNAVAILABLE as exc:  # not to be had at these parameters: a note
            notes.append(f"the controller run {k} failed ({type(exc).__name__}: {exc})")
            continue
        r = runs[k].result
        if not r.finished:
            notes.append(f"controller run {k} stopped at t = {r.t[-1]:.4g} s ({r.status}: "
                         f"{r.message})")
    return runs, notes


def control_modes(params: Params, gains: dict) -> tuple[dict | None, str | None]:
    """(modes, None): per controller key the closed-loop modes of Example 1 with interaction
    for ``params`` under it at ``gains`` (:func:`pinmm.linear.modes` with ``controller``): natural
    frequencies [Hz], damping ratios [-], dominant coordinate; or (None, note) on failure."""
    out = {}
    try:
        for ck, c in comparison_controllers(gains).items():
            md = modes(example_task(1), params, interaction=True, controller=c)
            out[ck] = {"natural_frequencies_hz": [float(f) for f in md.natural_frequencies],
                       "damping_ratios": [float(z) for z in md.damping_ratios],
                       "dominant": list(md.dominant), "label": md.label}
    except UNAVAILABLE as exc:  # not to be had at these parameters: a note
        return None, f"the closed-loop modes failed ({type(exc).__name__}: {exc})"
    return out, None
