""":func:`reproduce`: the paper's Section VI into a folder, stage by stage (runs, linear
analysis, numbers and claims, figures and data files, numbers.json and report.md), and the
:class:`ReproduceResult` it returns."""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...paths import output_path
from ...errors import InputError, OutputError
from ...params import Params
from . import example3
from .claims import build_claims
from .design import (check_design_grid, design_runs, heave_damping_ratios, run_design_study,
                     static_margins)
from .files import remove_stale_html, render, render_jobs, write_data, write_numbers
from .markdown import write_report
from .measures import critical_speeds
from .numbers import compute_numbers
from .definitions import LIFT_OFF_SPEEDS, ROAD_TABLE_SPEEDS, T_END, UNAVAILABLE
from .numbers import control_numbers, design_numbers
from .runs import (check_road_speeds, check_speeds, control_modes, coupled_modes,
                   finish_control_runs, linear_modes, linear_sweeps, log, real_road_runs,
                   run_simulations, start_control_runs)

__all__ = ["reproduce", "ReproduceResult"]


@dataclass
class ReproduceResult:
    """What :func:`reproduce` wrote and computed.

    Attributes:
        out_dir: the output folder.
        report: path of report.md.
        files: name -> path of every file written (figures, CSV, JSON, HTML).
        results: the :class:`SimulationResult` of each run ("ex1_with", "ex1_without",
            "ex2_with", "ex2_without", and "ex1_with_paper", "ex1_without_paper" with the
            paper's Section V scheme).
        sweeps: "time_with", "time_without" and, when available, "linear_with",
            "linear_without" (:class:`SweepResult`; amplitudes in m, rad, N m).
        numbers: the key numbers (SI: m, rad, Hz, m/s, N, N m, %), as in numbers.json.
        claims: the rows of the claims table.
        notes: remarks written into the report (unavailable parts, warnings, removed files).
        removed: names of stale files of an earlier run that were removed from out_dir.
        timings: wall time of each stage [s]; wall_time: total [s].
        cpu_times: CPU time [s] of this process in each stage (the same keys; the work of
            pool workers is not in it, so with ``executor="serial"`` it is each stage's cost).
        end_runs: Example 2 run to its end (up to ``EX2_END_T`` = 14 s or its stop), keys
            "elbow+1_with", "elbow-1_with", "elbow+1_without", "elbow-1_without"
            (:data:`pinmm.apps.report.runs.END_RUNS`).
        real: the real-road analyses (:func:`pinmm.apps.report.runs.real_road_runs`):
            "table_speeds" [m/s], "lift_off" (the four
            :class:`pinmm.studies.liftoff.LiftOffMap`) and "iso8608" (class ->
            :class:`pinmm.linear.RandomResponse`).
        control: the runs of the controller comparison (key ->
            :class:`pinmm.apps.report.controllers.ControlRun`, keys of
            :func:`pinmm.apps.report.controllers.control_key`), empty when not run.
        limit_sweep: the limit sweep's own runs (the same, keys with "_limit<fraction>";
            its runs at ``LIMIT_FRACTION`` are those of ``control``), empty when not run.
        design: the suspension design study (:class:`pinmm.apps.report.design.DesignStudy`), or
            None when not run.
    """

    out_dir: Path
    report: Path
    files: dict
    results: dict
    sweeps: dict
    numbers: dict
    claims: list
    notes: list = field(default_factory=list)
    removed: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    wall_time: float = 0.0
    cpu_times: dict = field(default_factory=dict)
    end_runs: dict = field(default_factory=dict)
    real: dict = field(default_factory=dict)
    control: dict = field(default_factory=dict)
    limit_sweep: dict = field(default_factory=dict)
    design: object = None

    def __repr__(self) -> str:
        return (f"ReproduceResult(out_dir={str(self.out_dir)!r}, files={len(self.files)}, "
                f"claims={len(self.claims)}, wall_time={self.wall_time:.1f} s)")


def reproduce(out_dir, params: Params | None = None, speeds=None,
              executor: Executor | str | None = None,
              progress: bool = True, html: bool = True, *, lift_off_speeds=None,
              table_speeds=None, control_t_end: float | None = T_END,
              design=True) -> ReproduceResult:
    """Reproduce the paper's Section VI into ``out_dir``.

    Runs Examples 1 and 2 with and without interaction (10 s, exact method; Example 1 also with
    the paper's Section V scheme, as a diagnostic), Example 2 to its end (both elbow branches,
    with and without interaction, up to 14 s or where each run stops), the time-domain speed
    sweep of Figs. 13-16
    (v_f = v) with and without interaction, the linear sweep of :mod:`pinmm.linear`, and the
    real roads: the lift-off map of Example 1 (v_f = v, 0.05-1.5 m/s; linear and time domain,
    with and without interaction) and the random response to ISO 8608 classes A-E (and F-H
    for the onset of lift-off) with interaction, and the controller comparison: Examples 1
    and 2 under the three built-in controllers (:mod:`pinmm.control`) at gains of the same
    closed-loop bandwidth, with and without interaction and torque limits
    (:mod:`pinmm.apps.report.controllers`, ``fig_control_error.png``), and the suspension design
    study (:mod:`pinmm.apps.report.design`: Example 1, v_f = v, on ISO 8608 class C, stiffness
    scale x heave damping ratio x speed, with and without interaction, one batched call of
    :func:`pinmm.studies.batch.run_batch` each; ``fig_design_study.png``, ``design_study`` in
    ``numbers.json``).
    Writes the figures (:data:`pinmm.apps.report.FIGURE_FILES`), ``ex{1,2}_{with,without}.csv``,
    ``sweep.json``, ``real_roads.json``, ``numbers.json``, ``report.md`` and, with
    ``html``, ``example1.html`` /
    ``example2.html``. HTML files of those two names that an earlier run left in ``out_dir``
    are removed first, so that the folder never holds an animation of other runs; the report's
    notes say so when this run does not write them again. Nothing else in ``out_dir`` is
    removed.

    Args:
        out_dir: output folder (created).
        params: parameters (Table I by default).
        speeds: sweep speeds [m/s] (array), or an int N for N speeds from 0.05 to 1 m/s;
            default 20 speeds.
        executor: a ``concurrent.futures.Executor`` for the simulations (default: a process
            pool over this machine's cores, shut down at the end), or "serial" (everything
            in this process, one run after the other).
        progress: progress messages and bars on stderr.
        html: export the HTML animations (:mod:`pinmm.viz`).
        lift_off_speeds: speeds [m/s] of the time-domain lift-off map (default
            :data:`pinmm.apps.report.definitions.LIFT_OFF_SPEEDS`, 12 speeds from 0.05 to
            1.5 m/s); the table speeds are always added.
        table_speeds: speeds [m/s] of the real-road tables (default
            :data:`pinmm.apps.report.definitions.ROAD_TABLE_SPEEDS`: 0.3, 0.7, 1, 1.5 m/s).
        control_t_end: duration [s] of the controller comparison's runs (default ``T_END``
            = 10 s; a shorter one for a quick check), or None to leave the comparison out.
        design: the design study's grid: True for the default
            (:data:`pinmm.apps.report.definitions.DESIGN_SCALES` [-], ``DESIGN_ZETAS`` [-],
            ``DESIGN_SPEEDS`` [m/s]), a dict with any of "scales", "zetas", "speeds" (a
            smaller grid for a quick check), or None to leave the study out.

    Returns:
        A :class:`ReproduceResult`.
    """
    start = time.perf_counter()
    if params is None:
        params = Params()
    elif not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    speeds = check_speeds(speeds)
    lift_off_speeds = check_road_speeds(lift_off_speeds, "lift_off_speeds", LIFT_OFF_SPEEDS)
    table_speeds = check_road_speeds(table_speeds, "table_speeds", ROAD_TABLE_SPEEDS)
    if control_t_end is not None:
        try:
            control_t_end = float(control_t_end)
        except (TypeError, ValueError):
            raise InputError(f"control_t_end = {control_t_end!r} [s] is invalid: must be a "
                             "duration > 0 s or None") from None
        if not (control_t_end > 0 and math.isfinite(control_t_end)):
            raise InputError(f"control_t_end = {control_t_end!r} s is invalid: must be finite "
                             "and > 0 s (or None)")
    design = check_design_grid(design)
    out = Path(out_dir)
    if not out.is_dir():  # reproduce makes its own folder, one level: the parent must exist
        with output_path(out, "output folder"):
            pass
        try:
            out.mkdir()
        except OSError as exc:
            raise OutputError(f"cannot create the output folder {str(out)!r}: "
                              f"{exc.strerror or exc}") from None
    serial = isinstance(executor, str) and executor == "serial"
    if not (serial or executor is None or isinstance(executor, Executor)):
        raise InputError(f"executor = {executor!r} is invalid: must be a "
                         "concurrent.futures.Executor, 'serial' or None")
    own = executor is None
    pool = None if serial else executor
    if own:
        workers = os.cpu_count() or 1
        pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
        if pool is not None and multiprocessing.get_start_method() == "fork":
            # forked workers inherit what this process imported: the figure and animation
            # modules are imported once here rather than once in every worker
            from ... import plots, viz  # noqa: F401
            from . import figures  # noqa: F401
    try:
        return _reproduce(out, params, speeds, pool, progress, html, start,
                          (lift_off_speeds, table_speeds), control_t_end, design)
    finally:
        if own and pool is not None:
            pool.shutdown()


def _reproduce(out: Path, params, speeds, pool, progress, html, start,
               road_speeds, control_t_end, design) -> ReproduceResult:
    clock = _Clock()
    timings = clock.wall
    files: dict = {}

    # 0. the design study: two batched calls (with and without interaction), queued first
    # so that they overlap the rest
    design_futures = None
    if design is not None:
        log(progress, f"design study: {2 * math.prod(len(g) for g in design)} runs of "
            f"{T_END:g} s in two batches")
        if pool is not None:
            design_futures = [pool.submit(design_runs, params, *design, inter)
                              for inter in (True, False)]

    clock.start()
    ex3 = example3.start(pool, progress)  # Example 3 (UR5): its runs queued behind the study
    clock.stop("example3")
    # 1. simulations: the example runs are queued first, then the two sweeps on the same pool
    clock.start()
    results, end_runs, sweeps, notes = run_simulations(params, speeds, pool, progress)
    clock.stop("simulations")

    # the controller comparison needs the servo runs' peaks: queued now, collected after the
    # real roads (its runs go first on the pool)
    clock.start()
    pending = (start_control_runs(params, results, pool, control_t_end, progress)
               if control_t_end is not None else None)
    clock.stop("control_queue")

    # 2. linear analysis
    clock.start()
    lin, lin_note = linear_sweeps(speeds, params)
    sweeps.update(lin)
    lin_modes, modes_note = linear_modes(params)
    cm, cm_note = coupled_modes(params)
    notes += [n for n in (lin_note, modes_note, cm_note) if n]
    clock.stop("linear")

    # 3. real roads: the lift-off map (its time-domain runs on the pool) and ISO 8608 roads
    clock.start()
    real, real_notes = real_road_runs(params, pool, *road_speeds, progress=progress)
    notes += real_notes
    clock.stop("real_roads")

    # the figures and animations whose runs are done go on the pool now, behind the
    # controller runs, so that they are drawn while the comparison and the design study
    # finish (the stale animations are removed first, once)
    removed, kept = remove_stale_html(out)
    early = ({j[3]: pool.submit(render, j)
              for j in render_jobs(out, results, sweeps, critical_speeds(params), html,
                                   end_runs, real)} if pool is not None else {})

    # 3b. the controller comparison: its runs and the closed-loop modes of Example 1
    clock.start()
    control: dict = {}
    limit_sweep: dict = {}
    if pending is not None:
        control, control_notes = finish_control_runs(pending)
        limit_sweep, sweep_notes = finish_control_runs(pending, "sweep_jobs")
        notes += control_notes + sweep_notes
        cmodes, cmodes_note = control_modes(params, pending["gains"]["ex1"])
        if cmodes_note:
            notes.append(cmodes_note)
    clock.stop("control")

    # 3c. the design study's runs and the check of its damping ratios
    clock.start()
    study = None
    if design is not None:
        try:
            study = run_design_study(params, *design, runs=None if design_futures is None
                                     else {k: r for f in design_futures
                                           for k, r in f.result().items()})
            hd = heave_damping_ratios(params, design[0], design[1])
        except UNAVAILABLE as exc:  # not to be had at these parameters: a note
            notes.append(f"the design study failed ({type(exc).__name__}: {exc}): "
                         "unavailable")
            study = None
        if study is not None:
            sm = static_margins(params, design[0])
            bad = study.status.size - int(np.sum(study.status == "finished"))
            if bad:
                notes.append(f"design study: {bad} of {study.status.size} runs did not finish "
                             "(their cells are n/a)")
            if study.batched < study.status.size:
                notes.append(f"design study: {study.status.size - study.batched} of "
                             f"{study.status.size} runs left the batch and went through "
                             "pinmm.simulate")
    clock.stop("design")

    # 4. numbers and claims
    numbers = compute_numbers(params, results, sweeps, end_runs, real)
    if study is not None:
        numbers["design_study"] = design_numbers(study, hd, sm)
    numbers["linear_modes"] = lin_modes
    numbers["coupled_modes"] = cm
    if pending is not None:
        numbers["controller_comparison"] = control_numbers(control, pending["gains"], results,
                                                           cmodes, limit_sweep)
    lf = lv = None
    if lin_modes is not None:
        lf, lv = lin_modes["natural_frequencies_hz"], lin_modes["critical_speeds_m_s"]
    claims = build_claims(params, numbers, (lf, lv))

    # 5. figures and HTML animations, one pool job per file (those not queued early); data
    # files meanwhile
    clock.start()
    if not html:
        notes.append("HTML animations not requested (html=False)")
    jobs = render_jobs(out, results, sweeps, numbers["critical_speeds_m_s"], html, end_runs,
                       real, control, study,
                       numbers.get("controller_comparison", {}).get("limit_sweep"))
    log(progress, f"{len(jobs)} figures{' and animations' if html else ''} into {out}")
    futs = [early.get(j[3]) or pool.submit(render, j) for j in jobs] if pool else None
    files.update(write_data(out, results, sweeps, numbers, real))
    # Example 3's numbers and figures (its figures queued behind the others: the pool stays
    # busy to the end, rather than this process drawing them after the pool has finished)
    numbers["example3"], ex3_files = example3.finish(ex3, out, pool)
    outcomes = [f.result() for f in futs] if pool else [render(j) for j in jobs]
    for (kind, _, _, path), err in zip(jobs, outcomes):
        if err is None:
            files[path.name] = path
        elif kind == "export_html":
            notes.append(f"the HTML export of {path.name} failed ({err})")
            if path.exists() and not path.is_dir():  # a partial file of this run
                path.unlink()
        else:
            raise RuntimeError(f"rendering {path.name} failed: {err}")
    gone = [n for n in removed if n not in files]
    if gone:
        notes.append("removed " + ", ".join(gone) + " left in the folder by an earlier run: "
                     "this run wrote no animation of " + ("that name" if len(gone) == 1 else
                                                          "those names")
                     + ", so the file would have shown another run")
    if kept:
        notes.append(", ".join(kept) + " in the folder " + ("is" if len(kept) == 1 else "are")
                     + " not a file and was left alone: not an animation of this run")
    clock.stop("files")

    files.update(ex3_files)
    # 6. numbers.json and report.md
    files["numbers.json"] = out / "numbers.json"
    files["report.md"] = out / "report.md"
    timings["total"] = time.perf_counter() - start
    clock.cpu["total"] = time.process_time() - clock.cpu0
    numbers["timings_s"] = dict(timings)
    write_numbers(out / "numbers.json", numbers)
    write_report(out / "report.md", params, numbers, claims, notes, timings, speeds, files,
                 lin_note)
    wall = time.perf_counter() - start
    log(progress, f"done in {wall:.1f} s: {out / 'report.md'}")
    return ReproduceResult(out_dir=out, report=out / "report.md", files=files, results=results,
                           sweeps=sweeps, numbers=numbers, claims=claims, notes=notes,
                           removed=removed, timings=timings, wall_time=wall,
                           end_runs=end_runs, real=real, control=control,
                           limit_sweep=limit_sweep, design=study, cpu_times=clock.cpu)


class _Clock:
    """Wall [s] and process CPU [s] of each stage of :func:`_reproduce`, between
    :meth:`start` and :meth:`stop`."""

    def __init__(self):
        self.wall: dict = {}
        self.cpu: dict = {}
        self.start()
        self.cpu0 = self._c0

    def start(self) -> None:
        self._t0, self._c0 = time.perf_counter(), time.process_time()

    def stop(self, name: str) -> None:
        self.wall[name] = time.perf_counter() - self._t0
        self.cpu[name] = time.process_time() - self._c0
