"""The markdown writer: ``report.md`` from the numbers, the claims and the notes.

Sections: parameters and method, definitions (windows, amplitude, crossover, peak, start-up
samples, verdict tolerances), the claims table, why the numbers differ, other results of every
run (status, accuracy, extremes and what the start-up samples are), Example 2 run to its end
(how each run past 10 s stops), files, notes, timings. Names and units of quantities come from
the signal registry (:data:`pinmm.signals.SIGNALS`). The section "Real roads: lift-off and
ISO 8608" (:func:`real_roads_section`) gives the lift-off map and the random response to
ISO 8608 roads; "The arm under a controller: comparison" (:func:`control_section`) the
comparison of the built-in controllers; "Suspension design study" (:func:`design_section`) the
peak arm torques and the minimum wheel-load margin over a grid of suspensions on ISO 8608
class C."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ...kinematics import SINGULARITY_TOL
from ...params import Params
from .claims import TOL_CROSS, TOL_CROSS_PATTERN, TOL_FREQ, TOL_PERCENT
from .controllers import control_key
from .example3 import EXAMPLE3_SECTION, section as example3_section
from .definitions import (CONTROLLER_NAMES, DISPLAY, EX1_WINDOW, EX2_EARLY, EX2_LATE,
                          ISO_CLASSES,
                          ISO_EXTRA_CLASSES, LIFT_OFF_DT, LIFT_OFF_T_SETTLE, LINEAR_SPEEDS,
                          NAMES, P_PRINT_FLOOR, START_STEPS, STEADY_WINDOW, T_END, display,
                          unit)
from .files import (CONTROL_FIGURE, CONTROL_LIMITS_FIGURE, DESIGN_FIGURE, ISO8608_FIGURE,
                    LIFT_OFF_FIGURE, REAL_ROADS_JSON, SERVO_MARGIN_FIGURE)
from .numbers import EXTREMES, ISO_QUANTITIES, LINEAR_AGREEMENT
from .text import fmt, fmt_floor, fmt_percent, fmt_probability, markdown_table

__all__ = ["write_report", "parameters_section", "why_they_differ", "other_results",
           "startup_remarks", "end_of_example2", "END_SECTION", "extreme_symbol",
           "extreme_header", "display_units", "REAL_SECTION", "real_roads_section",
           "stop_kind", "CONTROL_SECTION", "control_section", "control_conclusions",
           "limit_sweep_lines", "STORED_ERROR_TOL", "EXACT_ERROR", "DESIGN_SECTION",
           "design_section", "design_conclusions"]

#: Title of the section on Example 2 run to its end.
END_SECTION = "Example 2 run to its end"
#: Title of the section on the lift-off map and ISO 8608 roads.
REAL_SECTION = "Real roads: lift-off and ISO 8608"

#: Title of the section on the controller comparison.
CONTROL_SECTION = "The arm under a controller: comparison"
#: Title of the section on the suspension design study.
DESIGN_SECTION = "Suspension design study"
#: A result's own end-effector error that differs from the recomputed one by more than this
#: [m] is remarked on.
STORED_ERROR_TOL = 1e-9

#: A coupled computed-torque RMS error below this [m] is "at the integrator's accuracy".
EXACT_ERROR = 1e-8

#: Extremes of quantities the paper's scheme computes from its finite-difference estimates.
_FD_QUANTITIES = ("max_abs_tau1", "max_abs_tau2", "max_abs_traction")


def extreme_symbol(key: str) -> tuple[str, str]:
    """(symbol, SI unit) of the extreme ``key`` of :data:`pinmm.apps.report.numbers.EXTREMES` in
    the text, e.g. ("|tau1|", "N m"); name and unit from the signal registry."""
    kind, name = EXTREMES[key]
    return (f"|{name}|" if kind == "max_abs" else name), unit(name)


def extreme_header(key: str) -> str:
    """Column header of the extreme ``key``, unit included, e.g. "max abs tau1 [N m]"."""
    kind, name = EXTREMES[key]
    return f"{kind.replace('_', ' ')} {name} [{unit(name)}]"


def display_units() -> str:
    """The display units of :data:`NAMES` in words, from the registry: "y in mm, angles in
    deg" (the quantities stored in rad are the angles)."""
    angles = {DISPLAY[k][1] for k in NAMES if unit(k) == "rad"}
    parts = [f"{k} in {DISPLAY[k][1]}" for k in NAMES if unit(k) != "rad"]
    parts += [f"angles in {u}" for u in sorted(angles)]
    return ", ".join(parts)


def other_results(numbers: dict) -> list[str]:
    """Lines of "Other results" from ``numbers`` (:func:`pinmm.apps.report.compute_numbers`):
    per run its status, lift-off and accuracy; a table of its
    extremes over the whole run (a value in the start-up samples marked "start-up"), without
    the start-up samples, and over the steady-state window; and :func:`startup_remarks`."""
    runs = numbers["runs"]
    rows = []
    for k, rn in runs.items():
        lo = "none" if rn["lift_off"] is None else f"{rn['lift_off']:.4g} s"
        rows.append((k, rn["method"], rn["status"], lo, fmt(rn["max_ee_error"], 3)))
    lines = [markdown_table(rows, ("run", "method", "status", "lift-off",
                                   f"max ee error [{unit('ee_error')}]")), ""]
    lines.append(f"Extremes of every run: over the whole run; without the first {START_STEPS} "
                 f"samples (the start-up samples); over the steady-state window t = "
                 f"{STEADY_WINDOW[0]:g} to {STEADY_WINDOW[1]:g} s. A whole-run extreme that "
                 "lies in the start-up samples is marked (t = its time, start-up).")
    lines.append("")
    rows = []
    for k, rn in runs.items():
        ex = rn["extremes"]
        whole = []
        for key in EXTREMES:
            e = ex[key]
            whole.append(fmt(e["whole"]) + (f" (t = {e['t']:g} s, start-up)" if e["at_startup"]
                                            else ""))
        rows.append((k, "whole run", *whole))
        rows.append((k, f"t >= {ex['startup_s']:g} s",
                     *(fmt(ex[key]["after_startup"]) for key in EXTREMES)))
        rows.append((k, f"steady, t = {STEADY_WINDOW[0]:g} to {STEADY_WINDOW[1]:g} s",
                     *(fmt(ex[key]["steady"]) for key in EXTREMES)))
    lines.append(markdown_table(rows, ("run", "samples", *(extreme_header(k)
                                                           for k in EXTREMES))))
    remarks = startup_remarks(numbers)
    if remarks:
        lines += [""] + [f"- {s}" for s in remarks]
    return lines


def startup_remarks(numbers: dict) -> list[str]:
    """What the whole-run extremes that lie in the start-up samples are (from ``numbers``,
    :func:`pinmm.apps.report.compute_numbers`). The paper's Section V
    scheme takes the arm rates and accelerations as zero in its step 1, so its torques and
    traction at the first step (t = dt) are a finite-difference artefact: each is given with
    its value without the start-up samples beside it. Every other start-up extreme (any at
    t = 0, and all of the exact method) is the start-up transient of the initial state, at
    rest at y = psi = 0."""
    paper, transient = [], {}
    for k, rn in numbers["runs"].items():
        for key in EXTREMES:
            e = rn["extremes"][key]
            if not e["at_startup"]:
                continue
            if rn["method"] == "paper" and key in _FD_QUANTITIES and e["t"] > 0.0:
                paper.append((k, key, e))
            else:
                transient.setdefault(key, []).append((k, e))
    out = []
    if paper:
        parts = []
        for k, key, e in paper:
            sym, u = extreme_symbol(key)
            parts.append(f"max {sym} {fmt(e['whole'])} {u} of {k} at t = {e['t']:g} s "
                         f"(without the first {START_STEPS} steps {fmt(e['after_startup'])} "
                         f"{u}, steady state {fmt(e['steady'])} {u})")
        out.append(
            "**First-step artefacts of the paper's scheme.** " + "; ".join(parts) + ". These "
            "lie in the scheme's first step and are finite-difference artefacts, not "
            "dynamics: step 1 of Section V takes the arm rates and accelerations as zero, so "
            "the first difference quotients of the joint angles jump from zero to the actual "
            "rates and the accelerations, torques and traction of that step are spurious. "
            "Read the values without the first steps.")
    if transient:
        parts = []
        for key, items in transient.items():
            sym, u = extreme_symbol(key)
            what = ("max " if key.startswith("max") else "min ") + sym
            parts.append(f"{what} in " + ", ".join(f"{k} ({fmt(e['whole'])} {u})"
                                                   for k, e in items))
        out.append(
            "**Start-up transient.** Every run starts at rest at y = psi = 0 (the static "
            "equilibrium of the vehicle alone on a level road) while the wheels already ride "
            "the road profile, so the suspension forces of the first samples are not those of "
            "the motion that follows. These whole-run extremes are start-up values and say "
            "nothing about the steady motion (read the steady-state rows): "
            + "; ".join(parts) + ".")
    return out


def _run_label(rn: dict) -> str:
    return f"elbow {rn['elbow']:+d}, {'with' if rn['interaction'] else 'without'} interaction"


def end_of_example2(numbers: dict) -> list[str]:
    """Lines of the section "Example 2 run to its end" from ``numbers["example2_to_end"]``
    (:func:`pinmm.apps.report.numbers.end_run_numbers` of each run): what the runs are, a table of
    how each stops (stop time, status, reason, last sample, theta2 and the reach margin
    there, the smallest servo margin) and one remark per run. Empty without that key."""
    end = numbers.get("example2_to_end")
    if not end:
        return []
    runs = end["runs"]
    tols = sorted({rn["impasse_tol"] for rn in runs.values() if rn["interaction"]
                   and rn["impasse_tol"] is not None})
    th_unit = DISPLAY["theta2"][1] if "theta2" in DISPLAY else unit("theta2")
    margin_unit = unit("servo_margin")
    lines = [
        f"Example 2 past the paper's {T_END:g} s, up to t = {end['t_end_s']:g} s or to where "
        "each run stops (exact method), for both elbow branches, with and without dynamic "
        "interaction. With interaction a run stops at an *impasse* where the servo margin "
        "det S / det S(0) (the normalised determinant of the vehicle's effective inertia "
        "under the servo-constrained arm) falls to impasse_tol = "
        + (", ".join(f"{t:g}" for t in tols) if tols else "n/a") + "; the other stops are "
        f"\"arm singular\" (the target within {SINGULARITY_TOL:g} m of the arm's full stretch "
        "or fold) and "
        "\"left workspace\" (the target out of reach). Stop time: the located time of an "
        "impasse, otherwise the last sample before the stop (marked). The result keeps no "
        "sample at a located stop (its message gives "
        "the values there), so theta2 and the reach margin are those of the last sample; the "
        "reach margin is the end-effector target's distance from the arm base to the nearest "
        "limit of the reach [|l1 - l2|, l1 + l2] (negative outside). The servo margin against "
        f"time: `{SERVO_MARGIN_FIGURE}`.",
        "",
    ]
    rows = []
    for k, rn in runs.items():
        stop = fmt(rn["stop_s"], 6) + ("" if rn["stop_located"] else " (last sample)")
        th2, _ = display("theta2", rn["theta2_last_rad"])
        rows.append((_run_label(rn), rn["status"], stop, rn["reason"], fmt(rn["t_last_s"], 6),
                     fmt(th2), fmt(rn["reach_margin_last_m"]),
                     "-" if rn["min_servo_margin"] is None else fmt(rn["min_servo_margin"])))
    lines.append(markdown_table(rows, (
        "run", "status", "stop time [s]", "reason (from the result's message)",
        "last sample [s]", f"theta2 at the last sample [{th_unit}]",
        "reach margin at the last sample [m]", f"min servo margin [{margin_unit}]")))
    remarks = []
    for k, rn in runs.items():
        without = next((o for o in runs.values() if not o["interaction"]
                        and o["elbow"] == rn["elbow"]), None)
        if not rn["interaction"]:
            continue
        th2, _ = display("theta2", rn["theta2_last_rad"])
        where = ("inside" if rn["reach_margin_last_m"] > 0 else "outside")
        text = (f"{_run_label(rn)}: {rn['status']} at t = {fmt(rn['stop_s'], 6)} s"
                + ("" if rn["stop_located"] else " (last sample)"))
        if without is not None:
            dt = without["stop_s"] - rn["stop_s"]
            text += (f", {fmt(abs(dt))} s {'before' if dt > 0 else 'after'} the run without "
                     f"interaction stops ({without['status']} at t = "
                     f"{fmt(without['stop_s'], 6)} s)")
        text += (f"; at the last sample theta2 = {fmt(th2)} {th_unit} and the target is "
                 f"{fmt(abs(rn['reach_margin_last_m']))} m {where} the reach")
        if rn["min_servo_margin"] is not None:
            text += (f"; the servo margin's smallest sample is {fmt(rn['min_servo_margin'])}"
                     + (" (it never falls below its initial value 1)"
                        if rn["min_servo_margin"] >= 1.0 else ""))
        remarks.append(text + ".")
    if remarks:
        lines += [""] + [f"- {s}" for s in remarks]
    return lines


#: What a stop of a time-domain lift-off run means (by :func:`stop_kind`).
_STOP_MEANING = {
    "left workspace": "the end-effector target leaves the arm's reach",
    "arm singular": "the target reaches the edge of the arm's reach, the arm stretched or "
                    "folded",
    "singular": "the servo-constrained equations become singular",
    "impasse": "the servo-constrained system reaches an impasse",
}


def stop_kind(status: str) -> str:
    """Why a time-domain lift-off run stopped, from a :class:`LiftOffMap` status: the
    simulation status inside its parentheses ("left workspace", "arm singular",
    "singular", ...), or the whole status when it has none."""
    inner = status.split("(", 1)[1] if "(" in status else ""
    kind = inner.split(":", 1)[0].strip() if ":" in inner else ""
    return kind or status


def _speeds(vs) -> str:
    return ", ".join(fmt(v) for v in vs) + " m/s"


def _lift_off_lines(lo: dict, params: Params) -> list[str]:
    tw, to = lo.get("time_with"), lo.get("time_without")
    lw, lwo = lo.get("linear_with"), lo.get("linear_without")
    t_any = tw or to
    lines = [
        f"**Lift-off map** (`{LIFT_OFF_FIGURE}`). Example 1 with v_f = v on the harmonic road "
        f"of wavelength lambda = {fmt(params.wavelength)} m: the smallest road amplitude U0 "
        "[m] at which a wheel load reaches zero. Linear estimate: U0 = N_i* / |G_i(v)|, the "
        "static wheel load over the linear model's load amplitude per metre of road "
        "(`pinmm.studies.liftoff.lift_off_map`, method \"linear\""
        + (f", {lw['speeds_count']} speeds" if lw else "") + "). Time domain: runs with "
        "bilateral contact (the wheel glued to the road, so that the load may go negative "
        "and its minimum is continuous in U0), root-finding on U0 of the smallest wheel load "
        f"over the sweep's steady window after {LIFT_OFF_T_SETTLE:g} s of settling (samples "
        f"every {LIFT_OFF_DT:g} s), to a relative bracket of "
        + (f"{fmt(t_any['rel_tol'])}, at {t_any['speeds_count']} speeds ("
           + ", ".join(f"{m['runs']} runs {'with' if m['interaction'] else 'without'} "
                       "interaction" for m in (tw, to) if m) + ")" if t_any else "n/a") + ".",
        ""]
    if not (lw or lwo or tw or to):
        return lines + ["The lift-off maps are unavailable (see Notes).", ""]
    rows = []
    for r in lo["table"]:
        def cell(key, tag=None):
            if r[key] is None and tag and r[f"status_time_{tag}"] not in (None, "finished"):
                return "none: the run stops first"
            return fmt(r[key])
        wheels = "/".join(r[f"wheel_time_{t}"] or "n/a" for t in ("with", "without"))
        rows.append((fmt(r["speed_m_s"]), cell("linear_with_m"), cell("linear_without_m"),
                     cell("time_with_m", "with"), cell("time_without_m", "without"),
                     fmt(r["with_over_without_linear"]), fmt(r["with_over_without_time"]),
                     fmt(r["time_over_linear_with"]), fmt(r["time_over_linear_without"]),
                     wheels))
    lines.append(markdown_table(rows, (
        "v [m/s]", "U0 linear, with [m]", "U0 linear, without [m]", "U0 time, with [m]",
        "U0 time, without [m]", "with / without, linear [-]", "with / without, time [-]",
        "time / linear, with [-]", "time / linear, without [-]",
        "first wheel (time: with/without)")))
    lines.append("")
    for key, m in (("time_with", tw), ("time_without", to)):
        if not m or not m["stopped_speeds_m_s"]:
            continue
        kinds = sorted({stop_kind(st) for st in m["status"] if st != "finished"})
        lin = [u for v, u, st in zip(m["speeds_m_s"], m.get("linear_U0_m", []), m["status"])
               if st != "finished" and u is not None]
        lines.append(
            f"- {'With' if m['interaction'] else 'Without'} interaction, at "
            f"{_speeds(m['stopped_speeds_m_s'])} no wheel lifts before the run stops: at "
            "the amplitudes that would lift a wheel the vehicle moves so far that the run "
            "ends first ("
            + "; ".join(f"{k}: {_STOP_MEANING[k]}" if k in _STOP_MEANING else k
                        for k in kinds) + ")"
            + (f"; the linear estimates there, {fmt(min(lin))} to {fmt(max(lin))} m, are "
               "not reached" if lin else "") + " (hatched in the figure).")
    return lines + [""]


def _iso_lines(iso: dict, table) -> list[str]:
    cls = iso["classes"]
    band = iso["band_cycles_per_m"]
    lines = [
        f"**ISO 8608 roads** (`{ISO8608_FIGURE}`). Example 1 with interaction, v_f = v: the "
        "stationary random response of the linear model (`pinmm.linear.random_response`, the "
        "road's continuous spectrum) to ISO 8608 roads of classes "
        f"{ISO_CLASSES[0]}-{ISO_CLASSES[-1]} (G_d(n) = G_d(n0) (n / n0)^-2, n0 = 0.1 cycles/m), "
        f"band {band[0]:g}-{band[1]:g} cycles/m (wavelengths {fmt(1 / band[1])} to "
        f"{fmt(1 / band[0])} m). RMS = standard deviation about the operating point; P = "
        "probability that a wheel is unloaded at a random instant, P(N1 < 0 or N2 < 0), "
        "exact for the bivariate Gaussian wheel loads; a P below "
        f"{fmt_floor(P_PRINT_FLOOR)} is printed as \"< {fmt_floor(P_PRINT_FLOOR)}\" (so far "
        "out in the Gaussian tail the digits mean nothing: lift-off is negligible). The "
        "velocity-dependent outputs "
        "(tau1, tau2) grow with the band's upper end.",
        ""]
    main = [c for c in ISO_CLASSES if c in cls]
    if not main:
        return lines + ["The ISO 8608 responses are unavailable (see Notes).", ""]
    f_y, u_y = display("y", 1.0)
    header = ("class", f"G_d(n0) [{unit('y')}^3]", f"road RMS [{u_y}]", "v [m/s]")
    header += tuple(f"RMS {k} [{display(k, 1.0)[1]}]" for k in ISO_QUANTITIES)
    header += ("P(N1 < 0 or N2 < 0) [-]",)
    rows = []
    for c in main:
        d = cls[c]
        for k, v in enumerate(table):
            at = d["at_table_speeds"]
            rows.append((c, fmt(d["Gd_n0_m3"]), fmt(d["road_rms_m"] * f_y), fmt(v),
                         *(fmt(display(q, at[q][k])[0]) if at[q][k] is not None else "n/a"
                           for q in ISO_QUANTITIES),
                         fmt_probability(at["lift_off_probability"][k], P_PRINT_FLOOR)))
    lines += [markdown_table(rows, header), ""]
    extra = [c for c in ISO_EXTRA_CLASSES if c in cls]
    if extra:
        lines.append("Rougher classes, for the onset of lift-off only (same band, with "
                     "interaction): P(N1 < 0 or N2 < 0) [-]")
        lines.append("")
        rows = [(c, fmt(cls[c]["road_rms_m"] * f_y),
                 *(fmt_probability(p, P_PRINT_FLOOR)
                   for p in cls[c]["at_table_speeds"]["lift_off_probability"]))
                for c in extra]
        lines += [markdown_table(rows, ("class", f"road RMS [{u_y}]",
                                        *(f"v = {fmt(v)} m/s" for v in table))), ""]
    return lines


def _real_conclusions(rr: dict) -> list[str]:
    """The conclusions and the limits of the linear picture, each from the numbers."""
    lo, iso = rr["lift_off"], rr["iso8608"]
    out = []
    rows = [r for r in lo.get("table", []) if r["with_over_without_time"] is not None]
    cross = lo.get("linear_crossovers_refined", [])
    if rows:
        parts = ", ".join(f"{fmt(r['with_over_without_time'])} at {fmt(r['speed_m_s'])} m/s"
                          for r in rows)
        text = (f"**The arm's interaction and lift-off.** The time-domain lift-off amplitude "
                f"with interaction is {parts} times that without")
        if cross:
            c = cross[0]
            below, above = (("smaller", "larger") if c[1] == "lower below" else
                            ("larger", "smaller"))
            text += ("; the linear curves cross at " + ", ".join(fmt(x[0]) for x in cross)
                     + f" m/s (root-found on the linear map): below {fmt(c[0])} m/s the arm "
                     f"makes the amplitude that lifts a wheel {below} (lift-off comes "
                     f"earlier), above it {above}")
        firsts = {r[f"wheel_time_{t}"] for r in rows for t in ("with", "without")}
        if len(firsts) == 1:
            text += f". The {firsts.pop()} wheel lifts first at every speed of the table"
        out.append(text + ".")
    small = [(k, lo[k]["smallest"]) for k in ("linear_with", "linear_without") if k in lo]
    if small:
        out.append("**Smallest lift-off amplitude in the range** (linear): " + "; ".join(
            f"{'with' if k.endswith('with') else 'without'} interaction {fmt(s['U0_m'])} m at "
            f"{fmt(s['speed_m_s'])} m/s ({s['wheel']} wheel)" for k, s in small) + ".")
    cls = iso.get("classes", {})
    main = [c for c in ISO_CLASSES if c in cls]
    if main:
        worst = max(main, key=lambda c: cls[c]["max_lift_off_probability"])
        w = cls[worst]
        text = (f"**ISO 8608.** On classes {main[0]}-{main[-1]} the probability that a wheel "
                "is unloaded is at most "
                f"{fmt_probability(w['max_lift_off_probability'], P_PRINT_FLOOR, 4)} (class "
                f"{worst}" + (f" at {fmt(w['max_lift_off_probability_speed_m_s'])} m/s"
                               if w["max_lift_off_probability_speed_m_s"] is not None else "")
                + f"): lift-off is not likely on them between {fmt(w['speed_range_m_s'][0])}"
                f" and {fmt(w['speed_range_m_s'][1])} m/s")
        top = next((r for r in reversed(lo.get("table", [])) if r["linear_with_m"]), None)
        if top is not None:
            text += (f", although the RMS of class {worst}, {fmt(w['road_rms_m'])} m, is "
                     f"{fmt(w['road_rms_m'] / top['linear_with_m'], 2)} times the amplitude of "
                     f"the harmonic road that lifts a wheel at {fmt(top['speed_m_s'])} m/s "
                     f"({fmt(top['linear_with_m'])} m, linear, with interaction)")
        text += (f": {fmt(100 * w['long_wave_fraction'], 3)} % of the road's variance lies at "
                 "wavelengths longer than the wheelbase, which the vehicle follows almost "
                 f"rigidly (RMS y is {fmt(min(w['y_over_road_rms']), 3)} to "
                 f"{fmt(max(w['y_over_road_rms']), 3)} times the road's RMS at the table "
                 "speeds)")
        likely = iso.get("likely_from_class", [])
        p = iso["likely_probability"]
        if likely:
            parts = [f"{fmt(v)} m/s: " + (f"class {c}" if c else "none of A-H")
                     for v, c in zip(rr["table_speeds_m_s"], likely)]
            text += (f". Lift-off becomes likely (P >= {fmt(p)}) from the first class, at each "
                     "table speed, " + "; ".join(parts))
        out.append(text + ".")
    # where the linear picture stops holding
    lim = []
    for key in ("time_with", "time_without"):
        m = lo.get(key)
        if not m or "largest_deviation" not in m:
            continue
        dev = m["largest_deviation"]
        inter = "with" if m["interaction"] else "without"
        txt = (f"{inter.capitalize() if not lim else inter} interaction the time-domain "
               "and linear lift-off amplitudes agree "
               f"within {fmt(100 * dev['relative'], 2)} % where a wheel lifts"
               if dev else f"{inter} interaction no time-domain amplitude is available")
        if dev and m["deviating_speeds_m_s"]:
            txt += (f" (more than {fmt(100 * LINEAR_AGREEMENT)} % apart at "
                    f"{_speeds(m['deviating_speeds_m_s'])})")
        elif dev:
            txt += f" (the bracket's relative width is {fmt(m['rel_tol'])})"
        if m["stopped_speeds_m_s"]:
            txt += (f", but at {_speeds(m['stopped_speeds_m_s'])} the arm leaves its "
                    "workspace (or the servo system becomes singular) before a wheel lifts, "
                    "which no linear model sees")
        lim.append(txt)
    if lim:
        out.append("**Where the linear picture stops holding.** " + "; ".join(lim) + ". "
                   "Above the lift-off amplitude the wheel leaves the road and the contact is "
                   "unilateral, while the linear model (and the bilateral runs) keep the wheel "
                   "on the road: the map is where the linear, two-wheel-contact model ends. "
                   "For the random roads the probabilities are Gaussian tails of that bilateral "
                   "linear model: they say reliably that lift-off is negligible, and once P "
                   f"reaches {fmt(100 * iso['likely_probability'])} % ("
                   + (", ".join(f"class {c} from {fmt(cls[c]['likely_from_speed_m_s'])} m/s"
                                for c in cls if cls[c]["likely_from_speed_m_s"] is not None)
                      or "on no class in the range")
                   + ") the real response is neither Gaussian nor linear (the wheel leaves "
                   "the road) and P only indicates that lift-off occurs "
                   "(`pinmm.linear.random`).")
    return out


def real_roads_section(numbers: dict, params: Params) -> list[str]:
    """Lines of the section :data:`REAL_SECTION` from ``numbers["real_roads"]``
    (:func:`pinmm.apps.report.numbers.real_road_numbers`): the lift-off map (method, a table at the
    table speeds of the four U0 [m] and their ratios, the speeds where the arm leaves its
    workspace first), the ISO 8608 classes (RMS of y, psi, tau1, tau2 and the lift-off
    probability at the table speeds; the rougher classes' probabilities) and the conclusions
    with the limits of the linear picture, each computed from the numbers. ``params`` gives
    the road's wavelength [m]. Empty without that key."""
    rr = numbers.get("real_roads")
    if not rr:
        return []
    lines = _lift_off_lines(rr["lift_off"], params)
    lines += _iso_lines(rr["iso8608"], rr["table_speeds_m_s"])
    lines += [f"- {s}" for s in _real_conclusions(rr)]
    lines += ["", f"The curves of both figures: `{REAL_ROADS_JSON}`; the numbers: "
              "`numbers.json`, key `real_roads`."]
    return lines


def parameters_section(params: Params) -> list[str]:
    """Lines of the section "Parameters": every field of ``params`` with its value, SI unit
    and meaning (from :class:`pinmm.Params`), the fields that differ from Table I marked
    with Table I's value; then the geometry and the road in words: the wheelbase a and the
    CoM's place b on it, and the examples' road U0 sin(2 pi X / lambda) with its period
    lambda / v [s] at the speed v."""
    base = Params()
    rows = []
    for f in dataclasses.fields(Params):
        v, v0 = getattr(params, f.name), getattr(base, f.name)
        rows.append((f.name, f"{v:g}", f.metadata["unit"], f.metadata["doc"],
                     "" if v == v0 else f"{v0:g}"))
    p = params
    period = (f", a road period lambda / v = {fmt(p.wavelength / p.v)} s at v = {p.v:g} m/s"
              if p.v > 0 else "")
    return [markdown_table(rows, ("parameter", "value", "unit", "meaning",
                                  "Table I value (where it differs)")), "",
            f"Wheelbase a = {p.a:g} m (rear to front axle), the vehicle's CoM b = {p.b:g} m "
            f"ahead of the rear axle; the arm base at (c, e) = ({p.c:g}, {p.e:g}) m in the "
            f"vehicle frame; links l1 = {p.l1:g} m, l2 = {p.l2:g} m. Road of Examples 1 and 2 "
            f"and of the sweep: U(X) = U0 sin(2 pi X / lambda) in {{S}} under each wheel, U0 = "
            f"{p.U0:g} m, wavelength lambda = {p.wavelength:g} m{period}; the end effector "
            f"moves along its line at v_f = {p.v_f:g} m/s."]


def why_they_differ(numbers: dict, claims: list, lin_note: str | None) -> list[str]:
    """The bullets of "Why they differ": one per group of ``claims`` that disagree (or agree
    for an explained reason), with the ``numbers`` that explain it; ``lin_note`` is None
    when the linear curves are present (else why they are not)."""
    by = {c.id: c for c in claims}
    out = []
    e1, e1p = numbers["example1"]["exact"], numbers["example1"]["paper"]
    if any(not by[f"E1-{k}"].verdict.startswith("yes") for k in NAMES):
        ours = ", ".join(f"{k} {fmt_percent(e1['change_percent'][k])}" for k in NAMES)
        pap = ", ".join(f"{k} {fmt_percent(e1p['change_percent'][k])}" for k in NAMES)
        out.append(
            f"**Example 1 percentages (E1-*).** This model gives {ours}, against the paper's "
            "+65, +23, +62 and +142 %. The integration scheme is not the cause: the paper's own "
            f"Section V scheme (fixed 0.01 s steps, finite differences) applied to the same "
            f"equations gives {pap}. Nor are the paper's printed errata: simulating Example 1 with "
            "the equations as printed (and with each Appendix A erratum switched on alone) "
            "gives changes of the same size as ours, at most +12.6 % for y "
            "(docs/printed-equations.md, benchmarks/printed_equations_experiment.py). Only "
            "readings that are not steady-state amplitudes come near the paper's ordering (a "
            "0-10 s window that includes the start-up sag gives y +34 %, theta2 +79 %), so the "
            "cause lies in the authors' program or in how they read amplitudes off their "
            "figures, which the text does not show. We report the model as defined in MODEL.md "
            "and did not tune any parameter.")
    sag, sag_unit = display("y", numbers["static_sag_m"])
    if by["E1-shift"].verdict == "yes":
        out.append(
            f"**Downward shift (E1-shift)** agrees, and its size is explained: y is measured "
            "from the static equilibrium of the vehicle alone, and the links' weight sags the "
            f"springs by (m1 + m2) g / (k1 + k2) = {fmt(sag)} {sag_unit}.")
    bad_e2 = [k for k in NAMES if not by[f"E2-{k}"].verdict.startswith("yes")]
    raw = numbers["example2"]["raw"]
    growth = "; ".join(
        f"{k}: {fmt(display(k, raw['with'][k][0])[0])} to {fmt(display(k, raw['with'][k][1])[0])}"
        f" {DISPLAY[k][1]} with interaction, {fmt(display(k, raw['without'][k][0])[0])} to "
        f"{fmt(display(k, raw['without'][k][1])[0])} {DISPLAY[k][1]} without"
        for k in ("theta1", "theta2"))
    out.append(
        "**Example 2 (E2-*).** The raw half peak-to-peak of theta1 and theta2 grows mainly "
        "because the arm's configuration drifts as the end effector climbs the sloped line, "
        f"with or without interaction ({growth}); the oscillatory part removes that drift and "
        "is the fairer reading of 'amplitude'. "
        + ("Its trend agrees with the paper for every quantity." if not bad_e2 else
           f"Its trend disagrees with the paper for {', '.join(bad_e2)}."))
    cm = numbers.get("coupled_modes")
    if cm:
        out.append(
            "**Coupled modes (S-*).** Linearised about Example 1, the coupled "
            "system has modes at " + ", ".join(fmt(f) for f in cm["natural_frequencies_hz"])
            + " Hz (critical speeds " + ", ".join(fmt(v) for v in cm["critical_speeds_m_s"])
            + " m/s), below the vehicle-alone " + ", ".join(
                fmt(f) for f in numbers["natural_frequencies_hz"]) + " Hz: the arm adds mass "
            "and inertia to the vehicle, so resonant features move to lower speeds.")
    if any(not by[f"S-{k}"].verdict.startswith("yes") for k in ("y", "psi", "theta1",
                                                                  "theta2")):
        out.append(
            "**Sweep (S-*).** The crossover speeds and peak shifts follow from the same coupled "
            "equations that give the smaller Example 1 changes, so they differ from the paper "
            "for the same (unresolved) reason; a crossover interpolated on the time-domain "
            "grid is only known to the grid step (so it is printed)"
            + ("; the linear crossovers, root-found, are the finer check." if lin_note is None
               else "."))
    return out


def write_report(path: Path, params: Params, numbers: dict, claims: list, notes: list,
                 timings: dict, speeds, files, lin_note: str | None) -> Path:
    """Write ``report.md`` to ``path``: parameters (``params``, differences from Table I
    named), definitions, the claims table, why the
    numbers differ, the other results of every run (status, accuracy, extremes over the whole
    run, without the start-up samples and over the steady-state window, and what the start-up
    samples are), the files written (names of ``files``), ``notes`` and ``timings`` [s].
    ``speeds`` [m/s] are those of the time-domain sweep; ``lin_note`` is None when the linear
    curves are present. Returns ``path``."""
    base = Params()
    changed = {k: v for k, v in params.to_dict().items() if v != getattr(base, k)}
    e2 = numbers["example2"]
    lines = [
        "# Reproduction of Naderi, Meghdari & Durali (2001), Section VI",
        "",
        "Generated by `pinmm.apps.report.reproduce`. Parameters: "
        + ("Table I (below)." if not changed else
           "Table I with " + ", ".join(f"{k} = {v:g}" for k, v in changed.items())
           + " (below)."),
        f"Runs: {T_END:g} s, exact method (servo-constrained equations; "
        f"{numbers['runs']['ex1_with']['integrator'] or 'the default'} "
        f"integrator, rtol {numbers['runs']['ex1_with']['rtol']:g}, atol "
        f"{numbers['runs']['ex1_with']['atol']:g}), elbow branch +1 (theta2 > 0), initial "
        "state y = psi = 0 at rest; v = v_f from the parameters. Nothing was tuned to the "
        "paper.",
        "",
        "## Parameters",
        "",
    ]
    lines += parameters_section(params)
    lines += [
        "",
        "## Definitions",
        "",
        "- **Amplitude**: half the peak-to-peak value in a window (`pinmm.studies.amplitude`, "
        "extremes refined by a parabola through the neighbouring samples).",
        f"- **Example 1 steady state**: the last {EX1_WINDOW:g} s of the {T_END:g} s run "
        f"(t = {T_END - EX1_WINDOW:g} to {T_END:g} s). Change due to interaction = "
        "(with - without) / without. Shift = mean over the same window, with minus without.",
        f"- **Example 2 growth**: early window t = {EX2_EARLY[0]:g} to {EX2_EARLY[1]:g} s, "
        f"late window t = {EX2_LATE[0]:g} to {EX2_LATE[1]:g} s, applied to the *oscillatory "
        "part* (signal minus its centred moving mean over one road period lambda / v = "
        f"{fmt(e2['road_period_s'])} s; the late window ends half a period before the end of "
        "the run so that the mean is defined) and, for comparison, to the raw signal.",
        f"- **Sweep**: Example 1 with v_f = v, {len(speeds)} speeds from {fmt(min(speeds))} to "
        f"{fmt(max(speeds))} m/s; each simulation settles 5 s, then its amplitude is taken over "
        "the last max(3 s, two road periods). Linear curves: "
        + ("`pinmm.linear` frequency response at "
           f"{LINEAR_SPEEDS} speeds over the same range." if lin_note is None else
           "unavailable (see Notes)."),
        "- **Crossover**: where amplitude with minus amplitude without changes sign, by linear "
        "interpolation between neighbouring sweep speeds, printed to the grid's resolution "
        "(the decimals of its step) with the two grid speeds around it; on the linear model, "
        "which is cheap at any speed, each crossover is root-found (Brent's method, to 1e-9 "
        "m/s) between the grid speeds around it. Peaks: interior local maxima of a "
        "curve (a sample above its lower-speed neighbour and not below its higher-speed one; "
        "an end of the speed range is never a peak), refined by a parabola through three "
        "samples, highest first.",
        f"- **Start-up samples**: the first {START_STEPS} samples of a run (t < {START_STEPS} "
        "dt). Extremes are given over the whole run, without the start-up samples and over "
        f"the steady-state window t = {STEADY_WINDOW[0]:g} to {STEADY_WINDOW[1]:g} s; a "
        "whole-run extreme that lies in the start-up samples is marked as such.",
        f"- **Verdicts**: frequencies and speeds agree within {TOL_FREQ * 100:g} %; a "
        f"percentage within {TOL_PERCENT * 100:g} % of the paper's value; a crossover "
        f"(time domain) within {TOL_CROSS:g} m/s of the paper's is \"yes\"; one crossing of "
        "the paper's direction (with interaction higher below, lower above) farther off but "
        f"within {TOL_CROSS_PATTERN * 100:g} % of the paper's speed is \"pattern yes\"; "
        "anything else is \"no\" (with the reason: the ratio to the paper's speed, the "
        "opposite direction, no or several crossings).",
        "",
        f"Units in the table: {display_units()}, speeds in m/s.",
        "",
        "## Claims of the paper and what this model gives",
        "",
        markdown_table([(c.id, c.claim, c.paper, c.ours, c.verdict, c.figure) for c in claims],
               ("id", "claim", "paper", "pinmm", "agrees?", "figure")),
        "",
        "## Why they differ",
        "",
    ]
    lines += [f"- {s}" for s in why_they_differ(numbers, claims, lin_note)]
    lines += ["", "## Other results", ""]
    lines += other_results(numbers)
    cm = numbers.get("coupled_modes")
    lines += ["", "Coupled modes (pinmm.linear, linearised about Example 1 with interaction): "
              + ("unavailable." if not cm else ", ".join(
                  f"{fmt(f)} Hz ({d}, damping ratio {fmt(z, 3)}, critical speed {fmt(v)} m/s)"
                  for f, d, z, v in zip(cm["natural_frequencies_hz"], cm["dominant"],
                                        cm["damping_ratios"], cm["critical_speeds_m_s"]))
              + ".")]
    lines += ["", "Runs ending in `_paper` use the paper's Section V scheme (fixed 0.01 s "
              "steps); their Example 1 changes due to interaction are "
              + ", ".join(f"{k} {fmt_percent(numbers['example1']['paper']['change_percent'][k])}"
                          for k in NAMES) + ".", ""]
    for title, section in ((END_SECTION, end_of_example2(numbers)),
                           (REAL_SECTION, real_roads_section(numbers, params)),
                           (CONTROL_SECTION, control_section(numbers)),
                           (DESIGN_SECTION, design_section(numbers, params)),
                           (EXAMPLE3_SECTION, example3_section(numbers))):
        if section:  # a section with nothing to say is left out
            lines += [f"## {title}", ""] + section + [""]
    lines += ["## Files", ""]
    lines += [f"- `{name}`" for name in sorted(files)]
    if notes:  # an empty section says nothing
        lines += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    lines += ["", "## Timings", "",
              ", ".join(f"{k} {v:.2f} s" for k, v in timings.items()), ""]
    path.write_text("\n".join(lines))
    return path


def _ratio_text(a: float, b: float) -> str:
    """'N times' b / a in words (a the smaller error), or 'n/a'."""
    return f"{fmt(b / a, 3)} times" if a > 0 and math.isfinite(b / a) else "n/a"


def _by(cc: dict, ex: int, inter: bool, ck: str, limited: bool) -> dict | None:
    return cc["runs"].get(control_key(ex, inter, ck, limited))


def _gains_text(cc: dict) -> str:
    parts = []
    for ex, g in cc["gains"].items():
        pd, m = g["pd_gravity"], g["M_ii_kg_m2"]
        parts.append(f"{ex.replace('ex', 'Example ')}: M_11 = {fmt(m[0])}, M_22 = {fmt(m[1])} "
                     f"kg m^2, so kp = ({fmt(pd['kp'][0])}, {fmt(pd['kp'][1])}) N m/rad, "
                     f"kd = ({fmt(pd['kd'][0])}, {fmt(pd['kd'][1])}) N m s/rad")
    return "; ".join(parts)


def _modes_lines(cc: dict) -> list[str]:
    md = cc.get("closed_loop_modes_ex1")
    if not md:
        return ["The closed-loop modes are unavailable (see Notes).", ""]
    rows = []
    for ck, m in md.items():
        f, z = m["natural_frequencies_hz"], m["damping_ratios"]
        arm = sorted(range(len(f)), key=lambda i: f[i])[-2:]
        rows.append((CONTROLLER_NAMES[ck], ", ".join(fmt(x) for x in f),
                     ", ".join(fmt(x) for x in z), ", ".join(m["dominant"]),
                     ", ".join(fmt(f[i]) for i in arm)))
    return [markdown_table(rows, (
        "controller", "closed-loop modes, Example 1 with interaction [Hz]",
        "damping ratios [-]", "dominant coordinate (kinetic energy)",
        "arm modes: the two highest [Hz]")), ""]


def control_conclusions(cc: dict) -> list[str]:
    """The conclusions of the controller comparison, each computed from its numbers ``cc``
    (``numbers["controller_comparison"]``, :func:`pinmm.apps.report.numbers.control_numbers`):
    what coupled computed torque (which knows the vehicle's acceleration) buys over the
    kinematic base and over PD + gravity, whether it reproduces the servo run, and what the
    torque limits cost."""
    out = []
    exs = sorted({rn["example"] for rn in cc["runs"].values()})
    for inter in (True, False):
        parts = []
        for ex in exs:
            c, k, p = (_by(cc, ex, inter, ck, False) for ck in CONTROLLER_NAMES)
            if not (c and k and p):
                continue
            coupled = (f"coupled computed torque tracks to the integrator's accuracy (RMS "
                       f"error {fmt(c['rms_m'], 3)} m)" if c["rms_m"] < EXACT_ERROR else
                       f"coupled computed torque leaves an RMS error of {fmt(c['rms_m'], 3)} m"
                       f" ({_ratio_text(c['rms_m'], k['rms_m'])} smaller than the kinematic "
                       "base's)")
            parts.append(
                f"Example {ex}: {coupled}; the kinematic base leaves {fmt(1e3 * k['rms_m'], 3)}"
                f" mm and PD + gravity {fmt(1e3 * p['rms_m'], 3)} mm "
                f"({_ratio_text(k['rms_m'], p['rms_m'])} the kinematic base's)")
        if parts:
            out.append(f"**{'With' if inter else 'Without'} interaction, at the same "
                       "bandwidth.** " + "; ".join(parts) + ". "
                       + ("Coupled computed torque knows the vehicle's acceleration, which "
                          "the arm's own reaction changes; the kinematic base treats it as a "
                          "disturbance and PD + gravity also lacks the arm's inertia and "
                          "velocity terms." if inter else
                          "Without interaction the vehicle moves as it would alone: the "
                          "coupled base uses its acceleration, the other two feel it as a "
                          "disturbance."))
    checks = cc.get("servo_check", {})
    if checks:
        worst = max(ch["max_error_m"] for ch in checks.values())
        dq = [v for ch in checks.values() if ch["max_dq"] for v in ch["max_dq"].values()]
        out.append("**Coupled computed torque reproduces the servo run** (MODEL.md: on the "
                   "line it is the servo solution): its largest end-effector error over "
                   f"every run without limits is {fmt(worst, 3)} m"
                   + (f" and its coordinates differ from the servo run's by at most "
                      f"{fmt(max(dq), 3)} (m or rad)" if dq else "")
                   + " (" + "; ".join(f"{k}: {fmt(ch['max_error_m'], 3)} m"
                                      for k, ch in checks.items()) + ").")
    lim = [rn for rn in cc["runs"].values() if rn["limited"]]
    if lim:
        lost = [rn for rn in lim if rn["t_lost_s"] is not None]
        peaks = cc["servo_peaks"]
        below = [f"{tag} joint {i + 1}: limit {fmt(p['limits_Nm'][i])} N m, demand "
                 f"{fmt(p['demand_Nm'][i])} N m"
                 for tag, p in peaks.items() if p["limits_Nm"]
                 for i in range(2) if p["limits_Nm"][i] < p["demand_Nm"][i]]
        text = (f"**Torque limits of {fmt(100 * cc['limit_fraction'])} % of the demand.** ")
        if len(lost) == len(lim):
            text += (f"Every controller loses the line (error above "
                     f"{fmt(1e3 * cc['lost_error_m'])} mm from t = "
                     f"{fmt(min(rn['t_lost_s'] for rn in lim))} to "
                     f"{fmt(max(rn['t_lost_s'] for rn in lim))} s) and ends "
                     f"{fmt(min(rn['rms_m'] for rn in lim), 3)} to "
                     f"{fmt(max(rn['rms_m'] for rn in lim), 3)} m (RMS) from it")
        elif not lost:
            text += ("Every limited run keeps the line (error below "
                     f"{fmt(1e3 * cc['lost_error_m'])} mm throughout)")
        else:
            kept = [rn for rn in lim if rn["t_lost_s"] is None]
            text += ("The line is kept (error below "
                     f"{fmt(1e3 * cc['lost_error_m'])} mm) by "
                     + ", ".join(f"{rn['name']} in Example {rn['example']} "
                                 f"{'with' if rn['interaction'] else 'without'} interaction"
                                 for rn in kept)
                     + "; lost by the other " + str(len(lost)) + " limited runs")
        text += (f", the limits clipping {fmt(100 * min(r['saturated_fraction'] for r in lim), 3)}"
                 f" to {fmt(100 * max(r['saturated_fraction'] for r in lim), 3)} % of the "
                 "samples")
        if below:
            text += ("; the limits lie below what the servo motion needs ("
                     + "; ".join(below) + ")")
        start = cc["demand_window_s"][0]
        early = [f"{tag} tau{i + 1} {fmt(p['whole_Nm'][i])} N m at t = {fmt(p['t_whole_s'][i])}"
                 f" s ({fmt_percent(100 * (p['whole_Nm'][i] / p['demand_Nm'][i] - 1))} over "
                 "the demand)" for tag, p in peaks.items() for i in range(2)
                 if p["t_whole_s"][i] < start - 1e-9]
        if early:
            text += (f"; the servo runs' whole-run peaks before t = {fmt(start)} s lie in the "
                     "start-up transient, which is why the limits are not set on them: "
                     + "; ".join(early))
        out.append(text + ".")
    return out


def limit_sweep_lines(cc: dict) -> list[str]:
    """Lines of the limit sweep from ``cc`` (``numbers["controller_comparison"]``, its
    ``limit_sweep``: :func:`pinmm.apps.report.numbers.limit_sweep_numbers`): what it is, a table
    of the RMS error over the window [m] per example, controller and limit fraction (runs
    that do not track marked), and where tracking is lost as the limit falls. Empty without
    the sweep."""
    ls = cc.get("limit_sweep")
    if not ls or not ls["curves"]:
        return []
    fr = ls["fractions"]
    crit = fmt(1e3 * ls["criterion_max_error_m"])
    lines = [
        f"**Limit sweep** (`{CONTROL_LIMITS_FIGURE}`): the limited runs with interaction again "
        "with limits of " + ", ".join(fmt(100 * f) for f in fr) + " % of the demand (per "
        f"joint). A run *tracks* when its error stays below {crit} mm over the window. RMS "
        "error over the window [m]:", ""]
    rows = []
    for ex, curves in ls["curves"].items():
        for ck, c in curves.items():
            cells = {f: fmt(r, 3) + (" (lost)" if not ok else "" if tl is None else
                                     f" (off the line at t = {fmt(tl)} s, then back)")
                     for f, r, ok, tl in zip(c["fractions"], c["rms_m"], c["tracks"],
                                             c["t_lost_s"])}
            rows.append((ex.replace("ex", "Example "), CONTROLLER_NAMES[ck],
                         *(cells.get(f, "n/a") for f in fr)))
    lines += [markdown_table(rows, ("example", "controller",
                                    *(f"{fmt(100 * f)} % [m]" for f in fr))), ""]
    parts = []
    for ex, curves in ls["curves"].items():
        groups: dict = {}
        for ck, c in curves.items():
            groups.setdefault((c["lost_at"], c["tracks_from"]), []).append(
                CONTROLLER_NAMES[ck])
        for (lost_at, tracks_from), who in groups.items():
            names = ("every controller" if len(who) == len(curves) > 1 else ", ".join(who))
            where = ex.replace("ex", "Example ")
            if lost_at is None:
                parts.append(f"{where}, {names}: tracks at every limit down to "
                             f"{fmt(100 * min(fr))} %")
            elif tracks_from is None:
                parts.append(f"{where}, {names}: loses the line even at {fmt(100 * max(fr))} %")
            else:
                parts.append(f"{where}, {names}: the line is lost at {fmt(100 * lost_at)} % "
                             f"and below, kept from {fmt(100 * tracks_from)} % up")
    lost = [r for cs in ls["curves"].values() for c in cs.values()
            for r, ok in zip(c["rms_m"], c["tracks"]) if not ok]
    lines.append("- **Where tracking is lost as the limit falls.** " + "; ".join(parts) + "."
                 + (f" The runs that lose it end {fmt(min(lost), 3)} to {fmt(max(lost), 3)} m "
                    "(RMS over the window) from it: they do not come back." if lost else ""))
    return lines


def control_section(numbers: dict) -> list[str]:
    """Lines of the section :data:`CONTROL_SECTION` from ``numbers["controller_comparison"]``
    (:func:`pinmm.apps.report.numbers.control_numbers`): the gains and the bandwidth, the
    closed-loop modes of Example 1, the table of every run (per example, interaction,
    controller and limits: RMS and max error over the window, RMS along / across the line
    [m], peak |tau1|, |tau2| [N m], the saturated fraction, when the line is lost, status),
    the conclusions (:func:`control_conclusions`) and a remark when a result's own
    end-effector error differs from the one recomputed from q. Empty without that key."""
    cc = numbers.get("controller_comparison")
    if not cc or not cc["runs"]:
        return []
    any_run = next(iter(cc["runs"].values()))
    g = next(iter(cc["gains"].values()))
    ct = g["computed_torque"]
    win = any_run["window_s"]
    exs = sorted({r["example"] for r in cc["runs"].values()})
    lines = [
        f"Examples {' and '.join(str(e) for e in exs)} ({fmt(any_run['t_last_s'])} s, elbow +1) "
        "with the arm driven by the built-in "
        "controllers of `pinmm.control` instead of the servo constraint (MODEL.md \"The arm "
        "under a controller\"), with and without dynamic interaction, without torque limits "
        f"and with limits of {fmt(100 * cc['limit_fraction'])} % of the *demand*: the servo "
        f"run's peak |tau_i| over t = {fmt(cc['demand_window_s'][0])} to "
        f"{fmt(cc['demand_window_s'][1])} s (per joint, servo run of the same example and "
        "interaction), after the start-up transient" + _settle_text(numbers) + ". The "
        "demand: " + "; ".join(f"{tag} {fmt(p['demand_Nm'][0])} / {fmt(p['demand_Nm'][1])} "
                               "N m" for tag, p in cc["servo_peaks"].items())
        + " (tau1 / tau2).",
        "",
        f"**Same closed-loop bandwidth**: natural frequency f_n = {fmt(cc['bandwidth_hz'])} Hz "
        f"(w_n = {fmt(g['omega_n_rad_s'])} rad/s), damping ratio {fmt(cc['damping_ratio'])}. "
        f"Computed torque (both bases): kp = w_n^2 = {fmt(ct['kp'])} 1/s^2, kd = 2 zeta w_n = "
        f"{fmt(ct['kd'])} 1/s, so each joint error obeys e'' + kd e' + kp e = 0. PD + gravity: "
        "kp_i = w_n^2 M_ii, kd_i = 2 zeta w_n M_ii, with M_ii the joint-space inertia of joint "
        "i at the servo run's initial q (the mass matrix's diagonal), so that each joint loop "
        f"alone has the same w_n and zeta: {_gains_text(cc)}. The joints' inertia coupling and "
        "the vehicle move the closed-loop modes from there (`pinmm.linear.modes(task, "
        "controller=...)`):",
        "",
    ]
    lines += _modes_lines(cc)
    lines += [
        f"Errors (`{CONTROL_FIGURE}`): the end effector of each sample's q "
        "(`MobileManipulator.frame_positions`) minus the line target; RMS and max of its norm "
        f"over the last {fmt(win[1] - win[0])} s (t = {fmt(win[0])} to {fmt(win[1])} s), "
        "RMS of its components along and across the line (across = +90 deg from its "
        "direction); peak torques (applied, after the limits), the fraction of samples where "
        "a limit clips either torque, and the first time the error exceeds "
        f"{fmt(1e3 * cc['lost_error_m'])} mm, over the whole run.",
        ""]
    rows = []
    for rn in cc["runs"].values():
        lim = ("none" if rn["torque_limits_Nm"] is None else
               "/".join(fmt(x) for x in rn["torque_limits_Nm"]))
        rows.append((f"Example {rn['example']}", "with" if rn["interaction"] else "without",
                     rn["name"], lim, fmt(rn["rms_m"]), fmt(rn["max_m"]),
                     fmt(rn["rms_along_m"]), fmt(rn["rms_across_m"]),
                     fmt(rn["max_abs_tau1_Nm"]), fmt(rn["max_abs_tau2_Nm"]),
                     fmt(rn["saturated_fraction"]),
                     "never" if rn["t_lost_s"] is None else fmt(rn["t_lost_s"]), rn["status"]))
    lines += [markdown_table(rows, (
        "example", "interaction", "controller", "torque limits tau1/tau2 [N m]",
        "RMS error [m]", "max error [m]", "RMS along [m]", "RMS across [m]",
        "peak abs tau1 [N m]", "peak abs tau2 [N m]", "saturated [-]", "line lost at [s]",
        "status")), ""]
    lines += [f"- {s}" for s in control_conclusions(cc)]
    sweep = limit_sweep_lines(cc)
    if sweep:
        lines += [""] + sweep
    dev = {k: rn["stored_error_deviation_m"] for k, rn in cc["runs"].items()
           if rn["stored_error_deviation_m"] > STORED_ERROR_TOL}
    if dev:
        worst = max(dev, key=dev.get)
        lines.append(
            f"- The results' own `ee_error` differs from the error recomputed from q in "
            f"{len(dev)} runs (" + ", ".join(sorted({'with' if cc['runs'][k]['interaction'] else
                                                   'without' for k in dev}))
            + f" interaction; up to {fmt(dev[worst], 3)} m, {worst}): the table uses the "
            "recomputed error.")
    lines += ["", "The numbers: `numbers.json`, key `controller_comparison`."]
    return lines


def _settle_text(numbers: dict) -> str:
    """How far the start-up transient has decayed at the start of the demand window: the
    slowest coupled mode's envelope e^(-zeta omega t) there, from ``numbers`` (its
    "coupled_modes" and the comparison's window); "" without the coupled modes."""
    cm, cc = numbers.get("coupled_modes"), numbers["controller_comparison"]
    if not cm:
        return ""
    rates = [2 * math.pi * f * z for f, z in zip(cm["natural_frequencies_hz"],
                                                 cm["damping_ratios"]) if f > 0 and z > 0]
    if not rates:
        return ""
    t0 = cc["demand_window_s"][0]
    return (f" (the slowest coupled mode's envelope e^(-zeta omega t) is "
            f"{fmt(100 * math.exp(-min(rates) * t0), 2)} % of its start at t = {fmt(t0)} s)")


def _span(x) -> str:
    """'0.97 to 0.976' of the finite values of ``x`` [-] (three decimals), one value if they
    agree to those, 'n/a' if there is none."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return "n/a"
    lo, hi = f"{x.min():.3f}", f"{x.max():.3f}"
    return lo if lo == hi else f"{lo} to {hi}"


def _design_cell(pt: dict | None) -> str:
    """'s = 0.5, zeta = 0.1: margin 0.955, |tau1| 7.49 N m' of one design, or 'n/a'."""
    if pt is None:
        return "n/a"
    return (f"s = {fmt(pt['scale'])}, zeta = {fmt(pt['damping_ratio'])}: margin "
            f"{fmt(pt['min_load_margin'], 3)}, peak abs tau1 {fmt(pt['tau1_peak_n_m'])} "
            f"{unit('tau1')}")


def _grid_array(ds: dict, tag: str, key: str):
    return np.array([[[math.nan if x is None else x for x in row] for row in plane]
                     for plane in ds[tag][key]], dtype=float)


def design_conclusions(ds: dict, params: Params | None = None) -> list[str]:
    """Sentences of conclusion from the ``design_study`` numbers ``ds``: per interaction the
    damping ratio of the largest minimum load margin (averaged over the stiffness scales) at
    each speed; the arm's shift of the margin (mean over the grid, with minus without) split
    into its static part (the arm's weight evening the static wheel loads) and its dynamic
    part (``ds["margin_shift"]``, with the static margins; with ``params``, the vehicle
    alone's 2 min(b, a - b) / a beside them), the change of the peak |tau1|, the dynamic part
    set against the spread of the margin over the designs; and the stiffness scale of the
    lowest peak |tau1|."""
    speeds, zetas, scales = ds["speeds_m_s"], ds["damping_ratios"], ds["scales"]
    mw, mo = _grid_array(ds, "with", "min_load_margin"), _grid_array(ds, "without",
                                                                      "min_load_margin")
    tw, to = _grid_array(ds, "with", "tau1_peak_n_m"), _grid_array(ds, "without",
                                                                    "tau1_peak_n_m")
    out = []
    best = {}
    for tag, m in (("with", mw), ("without", mo)):
        mean = np.nanmean(m, axis=0) if np.any(np.isfinite(m)) else None  # (zeta, speed)
        best[tag] = ("n/a" if mean is None else ", ".join(
            f"{fmt(zetas[int(np.nanargmax(mean[:, k]))])} at {fmt(v)} m/s"
            for k, v in enumerate(speeds) if np.any(np.isfinite(mean[:, k]))))
    out.append("Averaged over the stiffness scales, the minimum load margin is largest at the "
               f"heave damping ratio zeta = {best['with']} with interaction ("
               f"{best['without']} without).")
    both = np.isfinite(mw) & np.isfinite(mo)
    ms = ds.get("margin_shift")
    if np.any(both) and ms is not None:
        change = float(np.mean((tw[both] - to[both]) / to[both])) * 100.0
        spread = max(float(np.nanmax(m) - np.nanmin(m)) for m in (mw, mo))
        sw, so = (np.array([math.nan if x is None else x for x in ds["static_margin"][t]])
                  for t in ("with", "without"))
        alone = ("" if params is None else ", 2 min(b, a - b) / a = "
                 f"{2 * min(params.b, params.a - params.b) / params.a:.3f}")
        out.append(
            f"Interaction changes the minimum load margin by {ms['total']:+.3f} on average "
            f"over the grid (with minus without). Of that, {ms['static']:+.3f} is static: "
            "with interaction the arm's weight rests on the suspension and evens the wheel "
            f"loads (static margin {_span(sw)} over the stiffness scales), while without it "
            f"the vehicle carries only its own weight (static margin {_span(so)}{alone}). "
            + ("Only " if abs(ms["dynamic"]) < abs(ms["static"]) else "The other ")
            + f"{ms['dynamic']:+.3f} is dynamic, the arm's motion changing how far the "
            "margin dips below its static value; the peak |tau1| changes by "
            f"{fmt_percent(change)}. The margin's spread over all designs and speeds is at "
            f"most {spread:.3f} per interaction, so the arm's motion "
            + ("moves the margin more than the suspension does." if abs(ms["dynamic"]) > spread
               else "moves the margin less than the suspension does."))
    if np.any(np.isfinite(tw)):
        per_scale = np.nanmean(tw.reshape(len(scales), -1), axis=1)
        i_lo, i_hi = int(np.nanargmin(per_scale)), int(np.nanargmax(per_scale))
        out.append(f"With interaction the peak |tau1| is lowest with the stiffness scale s = "
                   f"{fmt(scales[i_lo])} ({fmt(per_scale[i_lo])} {unit('tau1')} on average over "
                   f"damping ratios and speeds) and highest with s = {fmt(scales[i_hi])} "
                   f"({fmt(per_scale[i_hi])} {unit('tau1')}).")
    return out


def design_section(numbers: dict, params: Params | None = None) -> list[str]:
    """The lines of the "Suspension design study" section from ``numbers["design_study"]``
    (:func:`pinmm.apps.report.numbers.design_numbers`), [] when the study was not run: how the
    grid is built, the table of the best and worst designs per speed and interaction, the
    conclusions (:func:`design_conclusions`, with ``params``) and the figure."""
    ds = numbers.get("design_study")
    if not ds:
        return []
    hd = ds.get("heave_damping")
    check = ""
    if hd is not None:
        dev = [abs(h - z) for row in hd for h, z in zip(row, ds["damping_ratios"])
               if h is not None]
        if dev:
            check = (f" `pinmm.linear.modes` gives the heave mode these damping ratios to "
                     f"{max(dev):.1g}.")
    lines = [
        f"Example 1 (v_f = v) on the ISO 8608 class {ds['road']['iso8608_class']} road "
        f"(seed {ds['road']['seed']}, band {fmt(ds['road']['band_cycles_per_m'][0])}-"
        f"{fmt(ds['road']['band_cycles_per_m'][1])} cycles/m), {fmt(ds['t_end_s'])} s runs "
        f"sampled every {fmt(ds['dt_s'])} s, outputs over the window t = "
        f"{fmt(ds['window_s'][0])}-{fmt(ds['window_s'][1])} s: the peak |tau1|, |tau2| "
        f"[{unit('tau1')}] and the minimum wheel-load margin 2 min(N1, N2) / (N1 + N2) [-]. "
        f"Grid: stiffness scale s = {', '.join(fmt(x) for x in ds['scales'])} on k1 and k2 "
        "together; heave damping ratio zeta = "
        f"{', '.join(fmt(x) for x in ds['damping_ratios'])} of the vehicle alone; speeds "
        f"{', '.join(fmt(x) for x in ds['speeds_m_s'])} m/s; with and without interaction. "
        "With Table I's k1 b = k2 (a - b) heave and pitch of the vehicle alone are uncoupled, "
        "m_B y'' = -(k1 + k2) y - (c1 + c2) y', so c1 + c2 = 2 zeta sqrt((k1 + k2) m_B), split "
        "as c1 / c2 = (a - b) / b (Table I's c1 b = c2 (a - b))." + check,
        "",
        f"{ds['runs']} runs in one `pinmm.studies.batch.run_batch` call, {ds['batched']} "
        f"batched, {ds['runs'] - ds['batched']} through `pinmm.simulate`; "
        f"{len(ds['not_finished'])} did not finish"
        + ("" if not ds["not_finished"] else " (" + "; ".join(
            f"s = {fmt(r['scale'])}, zeta = {fmt(r['damping_ratio'])}, {fmt(r['speed_m_s'])} "
            f"m/s, {'with' if r['interaction'] else 'without'}: {r['status']}"
            for r in ds["not_finished"]) + ")") + ".",
        "",
    ]
    rows = []
    for tag in ("with", "without"):
        for row in ds["extremes"][tag]:
            rows.append((fmt(row["speed_m_s"]), tag, _design_cell(row["best_margin"]),
                         _design_cell(row["worst_margin"]), _design_cell(row["lowest_tau1"]),
                         _design_cell(row["highest_tau1"])))
    lines.append(markdown_table(rows, ("v [m/s]", "interaction", "largest margin",
                                       "smallest margin", "lowest peak abs tau1",
                                       "highest peak abs tau1")))
    lines += [""] + design_conclusions(ds, params)
    lines += ["", f"Figure `{DESIGN_FIGURE}`: heat maps of the peak |tau1| and the minimum "
              "load margin over stiffness scale and damping ratio at one speed, with and "
              "without interaction."]
    return lines
