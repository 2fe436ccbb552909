"""The files :func:`pinmm.apps.report.reproduce` writes besides ``report.md``: the figures (PNG, by
:mod:`pinmm.plots` and :mod:`pinmm.apps.report.figures`), the HTML animations (by
:mod:`pinmm.viz`), the four exact runs as CSV, the sweeps as ``sweep.json``, the real-road
curves as ``real_roads.json`` and the numbers as ``numbers.json``; and the removal of HTML
files of an earlier run that this run does not write again."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .definitions import (DESIGN_FIGURE_SPEED, ISO_CLASSES, ISO_EXTRA_CLASSES, LIMIT_FRACTION,
                          NAMES)

__all__ = ["FIGURE_FILES", "CONTROL_FIGURE", "CONTROL_LIMITS_FIGURE", "DESIGN_FIGURE",
           "design_figure_args", "control_panels", "SERVO_MARGIN_FIGURE",
           "LIFT_OFF_FIGURE", "ISO8608_FIGURE",
           "HTML_FILES", "CSV_RUNS", "REAL_ROADS_JSON", "real_roads_doc", "render",
           "render_jobs", "write_data", "write_numbers",
           "json_default", "remove_stale_html"]

#: Figure files written by :func:`pinmm.apps.report.reproduce` (paper figure number in the name).
FIGURE_FILES = (
    ["fig03_trajectory_ex1.png"]
    + [f"fig{4 + i:02d}_{n}_ex1.png" for i, n in enumerate(NAMES)]
    + ["fig08_trajectory_ex2.png"]
    + [f"fig{9 + i:02d}_{n}_ex2.png" for i, n in enumerate(NAMES)]
    + [f"fig{13 + i:02d}_amp_{n}.png" for i, n in enumerate(NAMES)]
    + ["forces_ex1.png", "forces_ex2.png"]
    + ["fig_servo_margin_ex2.png", "fig_lift_off_map.png", "fig_iso8608_rms.png"]
    + ["fig_control_error.png", "fig_control_limits.png", "fig_design_study.png"]
)
#: The heat maps of the suspension design study (in :data:`FIGURE_FILES`).
DESIGN_FIGURE = "fig_design_study.png"
#: The end-effector error under the compared controllers (in :data:`FIGURE_FILES`).
CONTROL_FIGURE = "fig_control_error.png"
#: The RMS error against the torque limit, the limit sweep (in :data:`FIGURE_FILES`).
CONTROL_LIMITS_FIGURE = "fig_control_limits.png"
#: The figure of the servo margin of Example 2 run to its end (in :data:`FIGURE_FILES`).
SERVO_MARGIN_FIGURE = "fig_servo_margin_ex2.png"
#: The lift-off map (in :data:`FIGURE_FILES`).
LIFT_OFF_FIGURE = "fig_lift_off_map.png"
#: The RMS response and lift-off probability on ISO 8608 roads (in :data:`FIGURE_FILES`).
ISO8608_FIGURE = "fig_iso8608_rms.png"
#: HTML animations (Example 1 and 2 with interaction), written only with html=True.
HTML_FILES = ("example1.html", "example2.html")
#: The runs written as CSV, ``<key>.csv``.
CSV_RUNS = ("ex1_with", "ex1_without", "ex2_with", "ex2_without")


#: The modules the HTML animations need beyond pinmm's own (meshcat's viewer and its
#: message packing): one of them missing leaves the HTML out, with a note.
HTML_DEPENDENCIES = ("meshcat", "umsgpack")


def render(job):
    """Render one file: a figure of :mod:`pinmm.apps.report.figures` or :mod:`pinmm.plots` (PNG),
    or an HTML animation of :mod:`pinmm.viz`; ``job`` = (function name, args, kwargs, path).
    Returns None, or the error text of an HTML export whose dependency
    (:data:`HTML_DEPENDENCIES`) is missing; any other failure raises."""
    kind, args, kwargs, path = job
    if kind == "export_html":
        from ...viz import export_html  # meshcat costs start-up time: imported on use
        try:
            export_html(*args, path, **kwargs)
        except ImportError as exc:  # meshcat (its viewer) missing: the HTML is left out
            if (exc.name or "").split(".")[0] not in HTML_DEPENDENCIES:
                raise
            return f"{type(exc).__name__}: {exc}"
        return None
    from ... import plots  # matplotlib costs start-up time (the CLI imports this module)
    from . import figures  # the same
    make = getattr(figures, kind) if kind in figures.__all__ else getattr(plots, kind)
    plots.save_figure(make(*args, **kwargs), path)
    return None


def control_panels(control: dict) -> dict:
    """The panels of :data:`CONTROL_FIGURE` from the comparison runs ``control`` (key ->
    :class:`pinmm.apps.report.controllers.ControlRun`): per example ("Example 1", "Example 2") its
    runs with interaction as (controller key, limited, t [s], error [m]), without limits
    first."""
    panels: dict = {}
    for cr in sorted(control.values(), key=lambda c: (c.example, c.limited)):
        if cr.interaction:
            panels.setdefault(f"Example {cr.example}", []).append(
                (cr.controller, cr.limited, cr.result.t, cr.error))
    return panels


def render_jobs(out: Path, results: dict, sweeps: dict, marks, html: bool,
                end_runs: dict | None = None, real: dict | None = None,
                control: dict | None = None, design=None, limit_sweep: dict | None = None
                ) -> list:
    """The :func:`render` jobs of every figure of :data:`FIGURE_FILES` into ``out`` (from the
    example runs ``results``, keys of :data:`pinmm.apps.report.runs.RUNS`, and the ``sweeps``
    "time_with", "time_without", "linear_with", "linear_without") and, with
    ``html``, of the :data:`HTML_FILES` (HTML first: they take longest). ``marks`` are the
    speeds [m/s] marked on the amplitude figures; ``end_runs`` the runs of Example 2 to its
    end (keys of :data:`pinmm.apps.report.runs.END_RUNS`), whose runs with interaction give
    :data:`SERVO_MARGIN_FIGURE` (no such job without them); ``real`` the real-road analyses
    of :func:`pinmm.apps.report.runs.real_road_runs`, which give :data:`LIFT_OFF_FIGURE` and
    :data:`ISO8608_FIGURE` (each only when its analyses are there); ``control`` the runs of
    the controller comparison (:func:`pinmm.apps.report.runs.finish_control_runs`), whose runs
    with interaction give :data:`CONTROL_FIGURE` (:func:`control_panels`; none without
    them); ``design`` the :class:`pinmm.apps.report.design.DesignStudy`, which gives
    :data:`DESIGN_FIGURE` (:func:`design_figure_args`; none without it); ``limit_sweep``
    the numbers of the limit sweep (``numbers["controller_comparison"]["limit_sweep"]``),
    which give :data:`CONTROL_LIMITS_FIGURE` (none without them)."""
    jobs = []
    if html:
        jobs += [("export_html", (results[f"ex{k}_with"],), {}, out / f"example{k}.html")
                 for k in (1, 2)]
    for k in (1, 2):
        rw, ro = results[f"ex{k}_with"], results[f"ex{k}_without"]
        first = 3 if k == 1 else 8
        jobs.append(("trajectory_figure", (rw, ro), {},
                     out / f"fig{first:02d}_trajectory_ex{k}.png"))
        jobs += [("time_history_figure", (rw, ro, n), {},
                  out / f"fig{first + 1 + i:02d}_{n}_ex{k}.png") for i, n in enumerate(NAMES)]
        jobs.append(("forces_figure", (rw,), {}, out / f"forces_ex{k}.png"))
    jobs += [("amplitude_figure", (sweeps["time_with"], sweeps["time_without"], n,
                                   sweeps.get("linear_with"), sweeps.get("linear_without")),
              {"marks": tuple(marks)}, out / f"fig{13 + i:02d}_amp_{n}.png")
             for i, n in enumerate(NAMES)]
    with_margin = {_end_label(r): r for r in (end_runs or {}).values()
                   if r.servo is not None}
    if with_margin:
        jobs.append(("servo_margin_figure", (with_margin,), {}, out / SERVO_MARGIN_FIGURE))
    real = real or {}
    if real.get("lift_off"):
        jobs.append(("lift_off_figure", (real["lift_off"],), {}, out / LIFT_OFF_FIGURE))
    if any(c in real.get("iso8608", {}) for c in ISO_CLASSES):
        jobs.append(("iso8608_figure", (dict(real["iso8608"]),),
                     {"extra": ISO_EXTRA_CLASSES}, out / ISO8608_FIGURE))
    panels = control_panels(control or {})
    if panels:
        jobs.append(("control_error_figure", (panels,), {}, out / CONTROL_FIGURE))
    if limit_sweep and limit_sweep.get("curves"):
        jobs.append(("control_limits_figure", (limit_sweep["curves"],),
                     {"limit_fraction": LIMIT_FRACTION,
                      "criterion": limit_sweep["criterion_max_error_m"]},
                     out / CONTROL_LIMITS_FIGURE))
    if design is not None:
        jobs.append(("design_study_figure", design_figure_args(design), {},
                     out / DESIGN_FIGURE))
    return jobs


def design_figure_args(design) -> tuple:
    """The arguments of :func:`pinmm.apps.report.figures.design_study_figure` from the
    :class:`pinmm.apps.report.design.DesignStudy` ``design``, at the grid speed nearest
    :data:`DESIGN_FIGURE_SPEED` [m/s]: (scales, zetas, k1 + k2 [N/m] per scale, peak |tau1|
    [N m] and minimum load margin [-] as (2, n_scales, n_zetas), speed [m/s])."""
    k = int(np.argmin(np.abs(np.asarray(design.speeds) - DESIGN_FIGURE_SPEED)))
    stiffness = [float(design.stiffness[i]) for i in range(len(design.scales))]
    return (tuple(design.scales), tuple(design.zetas), stiffness,
            design.tau1_peak[:, :, :, k], design.min_load_margin[:, :, :, k],
            float(design.speeds[k]))


def _end_label(r) -> str:
    return f"elbow {r.elbow:+d}"


def remove_stale_html(out: Path) -> tuple[list[str], list[str]]:
    """Remove the :data:`HTML_FILES` that an earlier run left in ``out`` (regular files or
    links of exactly those names; nothing else is touched), before this run writes its own.
    Returns (names removed, names kept because they are not files, e.g. folders)."""
    removed, kept = [], []
    for name in HTML_FILES:
        p = out / name
        if p.is_symlink() or p.is_file():
            p.unlink()
            removed.append(name)
        elif p.exists():
            kept.append(name)
    return removed, kept


def json_default(o):
    """JSON encoding of the numpy scalar or array ``o`` (TypeError for anything else)."""
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


#: The curves of the real-road sections (lift-off maps, ISO 8608 RMS) as JSON.
REAL_ROADS_JSON = "real_roads.json"


def real_roads_doc(real: dict) -> dict:
    """The curves of :func:`pinmm.apps.report.runs.real_road_runs`'s ``real`` as a JSON-ready dict
    (SI): per lift-off map its speeds [m/s], U0 [m] (null where the run stops first), wheel
    and status; per ISO 8608 class the speeds [m/s], band [cycles/m], the RMS of every output
    (units given) and the lift-off probability [-]."""
    doc: dict = {"lift_off": {}, "iso8608": {}}
    for k, m in real.get("lift_off", {}).items():
        doc["lift_off"][k] = {"method": m.method, "interaction": m.interaction,
                              "speeds_m_s": m.speeds.tolist(),
                              "U0_m": [float(u) if np.isfinite(u) else None for u in m.U0],
                              "wheel": list(m.wheel), "status": list(m.status)}
    for c, rr in real.get("iso8608", {}).items():
        doc["iso8608"][c] = {"speeds_m_s": rr.speeds.tolist(),
                             "band_cycles_per_m": list(rr.band),
                             "interaction": rr.interaction,
                             "units": dict(rr.units),
                             "rms": {k: v.tolist() for k, v in rr.rms.items()},
                             "lift_off_probability": rr.lift_off_probability.tolist()}
    return doc


def write_data(out: Path, results: dict, sweeps: dict, numbers: dict,
               real: dict | None = None) -> dict:
    """The runs of :data:`CSV_RUNS` (of ``results``) as CSV, the ``sweeps`` (with their
    crossovers and peaks from ``numbers``) as ``sweep.json`` and, with ``real``, the
    real-road curves as :data:`REAL_ROADS_JSON`
    (:func:`real_roads_doc`) in ``out``; returns name -> path."""
    files = {}
    for k in CSV_RUNS:
        files[f"{k}.csv"] = results[k].to_csv(out / f"{k}.csv")
    doc = {k: s.to_dict() for k, s in sweeps.items()}
    doc["crossovers"] = numbers["sweep"]["crossovers"]
    doc["peaks"] = numbers["sweep"]["peaks"]
    (out / "sweep.json").write_text(json.dumps(doc, indent=1, default=json_default))
    files["sweep.json"] = out / "sweep.json"
    if real:
        path = out / REAL_ROADS_JSON
        path.write_text(json.dumps(real_roads_doc(real), indent=1, default=json_default))
        files[REAL_ROADS_JSON] = path
    return files


def write_numbers(path: Path, numbers: dict) -> Path:
    """``numbers`` as JSON (indent 1) to ``path``; returns ``path``."""
    path.write_text(json.dumps(numbers, indent=1, default=json_default))
    return path
