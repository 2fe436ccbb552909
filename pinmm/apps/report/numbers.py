"""The numbers the report computes from the runs and sweeps: the dict written to
``numbers.json`` (SI units: m, rad, Hz, m/s, N, N m, %; windows in s).

Keys: natural frequencies and critical speeds of the vehicle alone, the static sag, Example 1
steady-state amplitudes and changes (exact method and the paper's scheme) and mean shifts,
Example 2 early/late amplitudes (raw and oscillatory part), the sweeps' crossovers, interior
peaks and largest samples, and per run its status, accuracy and extremes: whole run (flat keys
``max_abs_tau1``, ..., ``min_N1``, ``min_N2``) and, under ``extremes``, each extreme's time,
its value without the start-up samples and over the steady-state window; under
``example2_to_end`` how each run of Example 2 past 10 s stops (:func:`end_run_numbers`);
under ``real_roads`` the lift-off map and the ISO 8608 random response
(:func:`real_road_numbers`); under ``controller_comparison`` the comparison of the
built-in controllers (:func:`control_numbers`)."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad

from ...linear import frequency_response, linearize
from ... import MobileManipulator
from ...params import Params
from ...signals import SIGNALS
from ...studies import amplitude, lift_off_map
from ...tasks import example_task
from .controllers import control_key
from .definitions import (CONTROL_BANDWIDTH_HZ, CONTROL_DAMPING, CONTROL_WINDOW,
                          CONTROLLER_NAMES, DEMAND_WINDOW, DESIGN_DT, DESIGN_ROAD_CLASS,
                          DESIGN_SEED, LIMIT_SWEEP,
                          EX1_WINDOW, EX2_EARLY, EX2_END_T, EX2_LATE,
                          ISO_BAND, ISO_CLASSES, ISO_EXTRA_CLASSES, LIKELY_P, LIMIT_FRACTION,
                          LOST_ERROR, NAMES, START_STEPS, STEADY_WINDOW, T_END)
from .measures import (change_percent, crossover_brackets, crossovers, extreme, grid_decimals,
                       largest_sample, local_peaks, oscillation, reach_margin,
                       refined_crossovers, vehicle_natural_frequencies, window_amplitude,
                       critical_speeds)
from .text import short_reason

__all__ = ["compute_numbers", "run_numbers", "run_extremes", "end_run_numbers", "EXTREMES",
           "real_road_numbers", "ISO_QUANTITIES", "LINEAR_AGREEMENT", "speed_index",
           "long_wave_fraction", "linear_difference", "control_run_numbers",
           "limit_sweep_numbers",
           "control_numbers", "design_numbers"]

#: The random-response outputs of the ISO 8608 table and figure (names of
#: ``RandomResponse.rms``, units from the signal registry).
ISO_QUANTITIES = ("y", "psi", "tau1", "tau2")
#: Relative difference of the time-domain from the linear lift-off amplitude above which the
#: report says the linear estimate stops holding [-].
LINEAR_AGREEMENT = 0.01

#: The extremes reported per run: key "<kind>_<signal>" (e.g. "max_abs_traction", the
#: numbers.json key) -> (kind, signal name of :data:`pinmm.signals.SIGNALS`, which gives the
#: samples, their unit and their name).
EXTREMES = {f"{kind}_{name}": (kind, name) for kind, name in (
    ("max_abs", "tau1"), ("max_abs", "tau2"), ("max_abs", "traction"), ("min", "N1"),
    ("max", "N1"), ("min", "N2"), ("max", "N2"))}


def run_extremes(r) -> dict:
    """Extremes of one run ``r`` (a :class:`pinmm.SimulationResult`) [N m, N]: for each
    key of :data:`EXTREMES` the whole-run value
    ("whole") and its time ("t") [s], whether that time lies in the start-up samples
    ("at_startup": t < START_STEPS dt), the value without them ("after_startup") and over the
    steady-state window ("steady", NaN when the run stopped before its end)."""
    startup = START_STEPS * r.dt
    finished = r.t[-1] >= STEADY_WINDOW[1] - 1e-9
    out: dict = {"startup_s": startup, "steady_window_s": list(STEADY_WINDOW)}
    for key, (kind, name) in EXTREMES.items():
        s = SIGNALS[name].values(r)
        whole, t_whole = extreme(s, r.t, kind)
        after, t_after = extreme(s, r.t, kind, start=startup + 1e-9)
        steady = extreme(s, r.t, kind, *STEADY_WINDOW)[0] if finished else math.nan
        out[key] = {"whole": whole, "t": t_whole, "at_startup": bool(t_whole < startup - 1e-9),
                    "after_startup": after, "t_after_startup": t_after, "steady": steady}
    return out


def run_numbers(r) -> dict:
    """Status, tolerances, accuracy and whole-run extremes of one run ``r``, and its
    :func:`run_extremes` under "extremes"."""
    return {
        "status": r.status, "message": r.message, "t_last": float(r.t[-1]),
        "method": r.method, "rtol": r.rtol, "atol": r.atol, "wall_time": r.wall_time,
        "lift_off": r.lift_off, "max_ee_error": float(np.max(r.ee_error)),
        "max_abs_tau1": float(np.max(np.abs(r.tau1))),
        "max_abs_tau2": float(np.max(np.abs(r.tau2))),
        "max_abs_traction": float(np.max(np.abs(r.traction))),
        "min_N1": float(np.min(r.wheel_loads[:, 0])), "min_N2": float(np.min(r.wheel_loads[:, 1])),
        "integrator": r.integrator, "dt": r.dt, "extremes": run_extremes(r),
    }


def end_run_numbers(r, model=None) -> dict:
    """How one run of Example 2 to its end stops (SI: s, rad, m; the servo margin [1]):
    ``status``, ``message`` and ``reason`` (:func:`pinmm.apps.report.text.short_reason`);
    ``stop_time_s`` the located time of a stopping event (an impasse) or None;
    ``stop_s`` that time, or the last sample's when none was located (``stop_located``);
    ``t_last_s`` the last sample; ``theta2_last_rad``, and ``reach_distance_last_m``,
    ``reach_margin_last_m`` of the end-effector target at the last sample
    (:func:`pinmm.apps.report.measures.reach_margin`); ``min_servo_margin``,
    ``servo_margin_last`` over the samples (None without interaction); ``impasse_tol``.
    ``model``: a :class:`MobileManipulator` of ``r.params`` (built when None)."""
    model = model if model is not None else MobileManipulator(r.params)
    d, margin = reach_margin(model, r.q[-1], r.desired[-1])
    sm = SIGNALS["servo_margin"].values(r)
    located = r.stop_time is not None
    return {
        "elbow": int(r.elbow), "interaction": bool(r.interaction), "status": r.status,
        "message": r.message, "reason": short_reason(r.message),
        "stop_time_s": None if not located else float(r.stop_time),
        "stop_s": float(r.stop_time) if located else float(r.t[-1]), "stop_located": located,
        "t_last_s": float(r.t[-1]), "theta2_last_rad": float(r.theta2[-1]),
        "reach_distance_last_m": d, "reach_margin_last_m": margin,
        "min_servo_margin": None if sm is None else float(np.min(sm)),
        "servo_margin_last": None if sm is None else float(sm[-1]),
        "impasse_tol": r.impasse_tol, "t_end_s": float(r.t_end),
    }


def _steady(r, name):
    if r.t[-1] < T_END - 1e-9:
        return math.nan
    return amplitude(getattr(r, name), r.t, EX1_WINDOW)


def _mean_window(r, name):
    if r.t[-1] < T_END - 1e-9:
        return math.nan
    return float(np.mean(getattr(r, name)[r.t >= T_END - EX1_WINDOW - 1e-9]))


def speed_index(speeds, v: float) -> int | None:
    """Index of the speed ``v`` [m/s] in ``speeds`` (within 1e-12 relative), or None."""
    sp = np.asarray(speeds, dtype=float)
    hit = np.flatnonzero(np.abs(sp - v) <= 1e-12 * max(1.0, abs(v)))
    return int(hit[0]) if hit.size else None


def _value(x) -> float | None:
    """A finite float, or None (written as null: not a number of the model)."""
    return float(x) if x is not None and math.isfinite(float(x)) else None


def _at(m, v, what="U0"):
    """The value of lift-off map ``m`` at speed ``v`` (None when absent or not finite)."""
    if m is None:
        return None
    i = speed_index(m.speeds, v)
    return None if i is None else _value(getattr(m, what)[i])


def _ratio(a, b):
    return a / b if a is not None and b is not None and b != 0 else None


def _lift_off_numbers(maps: dict, table) -> dict:
    lw, lo = maps.get("linear_with"), maps.get("linear_without")
    tw, to = maps.get("time_with"), maps.get("time_without")
    out: dict = {}
    for key, m in maps.items():
        d = {"method": m.method, "interaction": m.interaction, "speeds_count": int(m.speeds.size),
             "wall_time": m.wall_time}
        if m.method == "time":
            d.update(speeds_m_s=m.speeds.tolist(), U0_m=[_value(u) for u in m.U0],
                     wheel=list(m.wheel), status=list(m.status), runs=int(m.runs),
                     rel_tol=m.rel_tol,
                     stopped_speeds_m_s=[float(v) for v, st in zip(m.speeds, m.status)
                                         if st != "finished"])
            lin = lw if m.interaction else lo
            if lin is not None:
                lu = [_at(lin, v) for v in m.speeds]
                d["linear_U0_m"] = lu
                d["time_over_linear"] = [_ratio(_value(u), l) for u, l in zip(m.U0, lu)]
                devs = [(abs(r - 1.0), float(v)) for r, v in zip(d["time_over_linear"],
                                                                 m.speeds) if r is not None]
                big = max(devs) if devs else None
                d["largest_deviation"] = (None if big is None else
                                          {"relative": big[0], "speed_m_s": big[1]})
                d["deviating_speeds_m_s"] = [v for dv, v in devs if dv > LINEAR_AGREEMENT]
        else:
            i = int(np.argmin(m.U0))
            d["smallest"] = {"U0_m": float(m.U0[i]), "speed_m_s": float(m.speeds[i]),
                             "wheel": m.wheel[i]}
        out[key] = d
    if lw is not None and lo is not None and np.array_equal(lw.speeds, lo.speeds):
        out["linear_crossovers"] = [list(c) for c in crossovers(lw.speeds, lw.U0, lo.U0)]

        def difference(v):  # the linear map is cheap at any speed: root-find the crossing
            return float(lift_off_map([v], lw.task, lw.params, interaction=True).U0[0]
                         - lift_off_map([v], lo.task, lo.params, interaction=False).U0[0])
        out["linear_crossovers_refined"] = [list(c) for c in refined_crossovers(
            crossover_brackets(lw.speeds, lw.U0, lo.U0), difference)]
        out["linear_crossover_decimals"] = grid_decimals(lw.speeds)
    rows = []
    for v in table:
        r = {"speed_m_s": float(v), "linear_with_m": _at(lw, v),
             "linear_without_m": _at(lo, v), "time_with_m": _at(tw, v),
             "time_without_m": _at(to, v)}
        r["with_over_without_linear"] = _ratio(r["linear_with_m"], r["linear_without_m"])
        r["with_over_without_time"] = _ratio(r["time_with_m"], r["time_without_m"])
        r["time_over_linear_with"] = _ratio(r["time_with_m"], r["linear_with_m"])
        r["time_over_linear_without"] = _ratio(r["time_without_m"], r["linear_without_m"])
        for tag, m in (("with", tw), ("without", to)):
            i = None if m is None else speed_index(m.speeds, v)
            r[f"wheel_time_{tag}"] = None if i is None else m.wheel[i]
            r[f"status_time_{tag}"] = None if i is None else m.status[i]
        rows.append(r)
    out["table"] = rows
    return out


def long_wave_fraction(road, wheelbase: float) -> float:
    """Fraction [-] of the variance of ``road`` (``.psd(n)`` [m^3], ``.band`` [cycles/m]) at
    wavelengths longer than ``wheelbase`` [m], n < 1 / wheelbase (1 if the whole band is)."""
    lo, hi = road.band
    cut = min(max(1.0 / wheelbase, lo), hi)
    total = quad(road.psd, lo, hi, limit=200)[0]
    return quad(road.psd, lo, cut, limit=200)[0] / total if cut > lo else 0.0


def _iso_numbers(responses: dict, table) -> dict:
    out: dict = {"band_cycles_per_m": list(ISO_BAND), "interaction": True,
                 "likely_probability": LIKELY_P, "classes": {}}
    for cls, rr in responses.items():
        idx = [speed_index(rr.speeds, v) for v in table]
        at = {k: [None if i is None else float(rr.rms[k][i]) for i in idx]
              for k in ISO_QUANTITIES}
        at["lift_off_probability"] = [None if i is None else float(rr.lift_off_probability[i])
                                      for i in idx]
        j = int(np.argmax(rr.lift_off_probability))
        likely = rr.speeds[rr.lift_off_probability >= LIKELY_P]
        out["classes"][cls] = {
            "Gd_n0_m3": float(rr.road.Gd_n0), "road_rms_m": float(rr.road.rms),
            "band_cycles_per_m": [float(b) for b in rr.band], "speeds_count": int(rr.speeds.size),
            "speed_range_m_s": [float(rr.speeds.min()), float(rr.speeds.max())],
            "speeds_m_s": [float(v) for v in table], "at_table_speeds": at,
            "max_lift_off_probability": float(rr.lift_off_probability[j]),
            "max_lift_off_probability_speed_m_s": (float(rr.speeds[j]) if
                                                   rr.lift_off_probability[j] > 0 else None),
            "likely_from_speed_m_s": float(likely.min()) if likely.size else None,
            "long_wave_fraction": long_wave_fraction(rr.road, rr.params.a),
            "y_over_road_rms": [None if i is None else float(rr.rms["y"][i] / rr.road.rms)
                                for i in idx],
            "wall_time": rr.wall_time}
    order = [c for c in ISO_CLASSES + ISO_EXTRA_CLASSES if c in out["classes"]]
    out["likely_from_class"] = []
    for k, v in enumerate(table):
        first = next((c for c in order if (p := out["classes"][c]["at_table_speeds"]
                                           ["lift_off_probability"][k]) is not None
                      and p >= LIKELY_P), None)
        out["likely_from_class"].append(first)
    return out


def real_road_numbers(real: dict) -> dict:
    """The numbers of the section "Real roads" (``numbers["real_roads"]``, SI) from
    :func:`pinmm.apps.report.runs.real_road_runs`'s ``real``: ``table_speeds_m_s``;
    ``lift_off``: per map its inputs, for the time-domain maps U0 [m] per speed (null where
    the run stops first, with ``status``), the linear estimate at the same speeds and
    time / linear, for the linear maps their smallest U0 and where; ``linear_crossovers``
    (speeds where the linear U0 with minus without changes sign, as
    :func:`pinmm.apps.report.measures.crossovers`); ``table``: at each table speed the four U0 and
    their ratios; ``iso8608``: per class G_d(n0) [m^3], the road's RMS [m], the RMS of
    :data:`ISO_QUANTITIES` and the lift-off probability at the table speeds, the largest
    probability and the smallest speed where it reaches :data:`LIKELY_P`, the fraction of
    the road's variance at wavelengths longer than the wheelbase
    (:func:`long_wave_fraction`), RMS y / road RMS at the table speeds, and per table
    speed the first class (of A-H) whose probability reaches it (null if none)."""
    table = [float(v) for v in real["table_speeds"]]
    return {"table_speeds_m_s": table,
            "lift_off": _lift_off_numbers(real.get("lift_off", {}), table),
            "iso8608": _iso_numbers(real.get("iso8608", {}), table)}


def compute_numbers(params: Params, results: dict, sweeps: dict,
                    end_runs: dict | None = None, real: dict | None = None) -> dict:
    """The numbers of ``numbers.json`` for ``params`` from the example runs ``results`` (keys
    of :data:`pinmm.apps.report.runs.RUNS`), the ``sweeps`` ("time_with", "time_without" and, if
    present, "linear_with", "linear_without") and, if given, the runs of Example 2 to its
    end ``end_runs`` (keys of :data:`pinmm.apps.report.runs.END_RUNS`: "example2_to_end", with the
    horizon ``t_end_s`` and :func:`end_run_numbers` of each) and, if given, the real-road analyses
    (:func:`pinmm.apps.report.runs.real_road_runs`: "real_roads", :func:`real_road_numbers`).
    The linear and coupled modes and the
    timings are added by :func:`pinmm.apps.report.reproduce`."""
    n: dict = {}
    fn = vehicle_natural_frequencies(params)
    n["natural_frequencies_hz"] = fn.tolist()
    n["critical_speeds_m_s"] = critical_speeds(params)
    n["static_sag_m"] = params.arm_mass * params.g / (params.k1 + params.k2)
    e1: dict = {"window_s": [T_END - EX1_WINDOW, T_END]}
    for tag, (rw, ro) in {"exact": (results["ex1_with"], results["ex1_without"]),
                          "paper": (results["ex1_with_paper"], results["ex1_without_paper"])
                          }.items():
        aw = {k: _steady(rw, k) for k in NAMES}
        ao = {k: _steady(ro, k) for k in NAMES}
        e1[tag] = {"amplitude_with": aw, "amplitude_without": ao,
                   "change_percent": {k: change_percent(aw[k], ao[k]) for k in NAMES}}
    e1["mean_shift"] = {k: _mean_window(results["ex1_with"], k) - _mean_window(
        results["ex1_without"], k) for k in ("y", "psi")}
    n["example1"] = e1
    period = params.wavelength / params.v if params.v > 0 else math.nan
    e2: dict = {"early_s": list(EX2_EARLY), "late_s": list(EX2_LATE), "road_period_s": period}
    for kind in ("oscillation", "raw"):
        e2[kind] = {}
        for mode in ("with", "without"):
            r = results[f"ex2_{mode}"]
            d = {}
            for k in NAMES:
                s = getattr(r, k)
                if kind == "oscillation":
                    s = oscillation(s, r.t, period)
                d[k] = [window_amplitude(s, r.t, *EX2_EARLY), window_amplitude(s, r.t, *EX2_LATE)]
            e2[kind][mode] = d
    n["example2"] = e2
    sw: dict = {"crossovers": {}, "crossover_brackets": {}, "crossovers_refined": {},
                "crossover_decimals": {}, "peaks": {}, "largest": {}}
    lin = sweeps.get("linear_with")
    difference = (linear_difference(lin.params, lin.task) if lin is not None and
                  sweeps.get("linear_without") is not None else None)
    for k in NAMES:
        sw["crossovers"][k], sw["peaks"][k], sw["largest"][k] = {}, {}, {}
        sw["crossover_brackets"][k], sw["crossovers_refined"][k] = {}, {}
        for kind in ("time", "linear"):
            a, b = sweeps.get(f"{kind}_with"), sweeps.get(f"{kind}_without")
            if a is None or b is None:
                continue
            sw["crossovers"][k][kind] = [list(c) for c in crossovers(
                a.speeds, a.amplitudes[k], b.amplitudes[k])]
            brackets = crossover_brackets(a.speeds, a.amplitudes[k], b.amplitudes[k])
            sw["crossover_brackets"][k][kind] = [[v0, v1] for v0, v1, _ in brackets]
            sw["crossover_decimals"][kind] = grid_decimals(a.speeds)
            if kind == "linear" and difference is not None:
                sw["crossovers_refined"][k][kind] = [list(c) for c in refined_crossovers(
                    brackets, lambda v, name=k: difference(v, name))]
            for tag, s in ((f"{kind}_with", a), (f"{kind}_without", b)):
                sw["peaks"][k][tag] = [list(p) for p in local_peaks(s.speeds, s.amplitudes[k])]
                big = largest_sample(s.speeds, s.amplitudes[k])
                sw["largest"][k][tag] = None if big is None else list(big)
    n["sweep"] = sw
    n["runs"] = {k: run_numbers(r) for k, r in results.items()}
    if end_runs:
        model = MobileManipulator(params)
        n["example2_to_end"] = {"t_end_s": EX2_END_T, "runs": {
            k: end_run_numbers(r, model if r.params == params else None)
            for k, r in end_runs.items()}}
    if real:
        n["real_roads"] = real_road_numbers(real)
    return n


def linear_difference(params: Params, task=None):
    """``difference(v, name)``: the linear model's steady-state amplitude of output ``name``
    (a :func:`pinmm.linear.frequency_response` output, e.g. "y" [m], "psi" [rad]) at the
    speed v [m/s] (v_f = v) with interaction minus without, for ``params`` and the level
    line ``task`` (default Example 1); the two linear models are built once. What
    :func:`pinmm.apps.report.measures.refined_crossovers` root-finds."""
    task = example_task(1) if task is None else task
    models = {inter: linearize(task, params, interaction=inter) for inter in (True, False)}

    def difference(v: float, name: str) -> float:
        amp = [frequency_response([v], task, params, interaction=inter, outputs=(name,),
                                  linear_model=models[inter]).amplitudes[name][0]
               for inter in (True, False)]
        return float(amp[0] - amp[1])
    return difference


def control_run_numbers(cr) -> dict:
    """The numbers of one comparison run ``cr`` (:class:`pinmm.apps.report.controllers.ControlRun`,
    SI: m, N m, s): over the window of the last :data:`CONTROL_WINDOW` s (the whole run if
    shorter; ``window_s``) the RMS and maximum of the end-effector error norm and the RMS of
    its components along and across the line (recomputed from q); over the whole run the
    largest error, the peak |tau1|, |tau2| (applied), the fraction of samples where a limit
    clips either torque (``saturated_fraction``) and each (``saturated_fraction_joints``),
    the first time the error exceeds :data:`LOST_ERROR` (``t_lost_s``, None if never), the
    status, and ``stored_error_deviation_m``, the largest difference between the result's
    own ``ee_error`` and the recomputed error."""
    r = cr.result
    t = np.asarray(r.t, dtype=float)
    window = min(CONTROL_WINDOW, float(t[-1] - t[0]))
    sel = t >= t[-1] - window - 1e-12
    e, el = cr.error[sel], cr.error_line[sel]
    sat = r.controller.saturated
    lost = np.flatnonzero(cr.error > LOST_ERROR)
    return {
        "example": int(cr.example), "interaction": bool(cr.interaction),
        "controller": cr.controller, "name": CONTROLLER_NAMES[cr.controller],
        "description": r.controller.description, "limited": bool(cr.limited),
        "torque_limits_Nm": None if cr.torque_limits is None else [float(x) for x in
                                                                  cr.torque_limits],
        "status": r.status, "message": r.message, "t_last_s": float(t[-1]),
        "window_s": [float(t[-1] - window), float(t[-1])],
        "rms_m": float(np.sqrt(np.mean(e * e))), "max_m": float(np.max(e)),
        "rms_along_m": float(np.sqrt(np.mean(el[:, 0] ** 2))),
        "rms_across_m": float(np.sqrt(np.mean(el[:, 1] ** 2))),
        "max_error_whole_m": float(np.max(cr.error)),
        "max_abs_tau1_Nm": float(np.max(np.abs(r.tau1))),
        "max_abs_tau2_Nm": float(np.max(np.abs(r.tau2))),
        "saturated_fraction": float(np.mean(sat.any(axis=1))),
        "saturated_fraction_joints": [float(x) for x in sat.mean(axis=0)],
        "t_lost_s": float(t[lost[0]]) if lost.size else None,
        "stored_error_deviation_m": float(np.max(np.abs(np.asarray(r.ee_error) - cr.error))),
    }


def _servo_check(cr, servo) -> dict:
    """How far coupled computed torque ``cr`` is from the servo run ``servo`` (SI)."""
    r = cr.result
    n = min(r.t.size, servo.t.size)
    same = bool(np.allclose(r.t[:n], servo.t[:n], rtol=0.0, atol=1e-9))
    dq = np.abs(r.q[:n, 1:] - servo.q[:n, 1:]) if same else None
    return {"max_error_m": float(np.max(cr.error)),
            "max_dq": None if dq is None else {k: float(np.max(dq[:, i])) for i, k in
                                               enumerate(NAMES)},
            "max_dtau_Nm": None if not same else float(np.max(np.abs(
                np.column_stack([r.tau1[:n] - servo.tau1[:n], r.tau2[:n] - servo.tau2[:n]])))),
            "samples": int(n)}


def limit_sweep_numbers(runs: dict, sweep: dict) -> dict:
    """``numbers["controller_comparison"]["limit_sweep"]`` (SI): the limited runs with
    interaction at each fraction [-] of :data:`LIMIT_SWEEP` of the demand, from the
    comparison ``runs`` (those at :data:`LIMIT_FRACTION`) and the ``sweep`` runs (key ->
    :class:`pinmm.apps.report.controllers.ControlRun`): :func:`control_run_numbers` of the sweep's
    own runs under ``runs``, and per example ("ex1", "ex2") and controller the curves
    against the fraction: ``keys``, ``rms_m`` and ``max_m`` (error over the window [m]),
    ``t_lost_s``, ``saturated_fraction``; ``tracks`` (the window's largest error at most
    :data:`LOST_ERROR`), ``lost_at`` the largest fraction where it does not track (None if it
    always does) and ``tracks_from`` the smallest fraction from which it tracks at every
    larger one (None if it does not at the largest). Curves lack the fractions whose run
    failed (their keys are missing)."""
    every = {**runs, **sweep}
    out: dict = {"fractions": list(LIMIT_SWEEP), "interaction": True,
                 "criterion_max_error_m": LOST_ERROR,
                 "runs": {k: control_run_numbers(cr) for k, cr in sweep.items()}, "curves": {}}
    for ex in sorted({cr.example for cr in every.values()}):
        curves = out["curves"].setdefault(f"ex{ex}", {})
        for ck in CONTROLLER_NAMES:
            keys = [control_key(ex, True, ck, True, None if f == LIMIT_FRACTION else f)
                    for f in LIMIT_SWEEP]
            pts = [(f, k, control_run_numbers(every[k])) for f, k in zip(LIMIT_SWEEP, keys)
                   if k in every]
            c = {"fractions": [f for f, _, _ in pts], "keys": [k for _, k, _ in pts]}
            for name in ("rms_m", "max_m", "t_lost_s", "saturated_fraction"):
                c[name] = [rn[name] for _, _, rn in pts]
            c["tracks"] = [rn["max_m"] <= LOST_ERROR for _, _, rn in pts]
            lost = [f for f, ok in zip(c["fractions"], c["tracks"]) if not ok]
            c["lost_at"] = max(lost) if lost else None
            above = [f for f, ok in zip(c["fractions"], c["tracks"])
                     if ok and (not lost or f > max(lost))]
            c["tracks_from"] = min(above) if above else None
            curves[ck] = c
    return out


def control_numbers(runs: dict, gains: dict, results: dict, modes: dict | None = None,
                    sweep: dict | None = None) -> dict:
    """``numbers["controller_comparison"]`` (SI) from the comparison ``runs`` (key ->
    :class:`pinmm.apps.report.controllers.ControlRun`), their ``gains`` (per example,
    :func:`pinmm.apps.report.controllers.bandwidth_gains`), the servo runs ``results`` (keys of
    :data:`pinmm.apps.report.runs.RUNS`), the closed-loop ``modes`` of Example 1
    (:func:`pinmm.apps.report.runs.control_modes`, or None) and the runs of the limit ``sweep``
    (key -> ControlRun, or None): the bandwidth [Hz], damping ratio, limit fraction [-],
    demand window and error window [s]; the gains; per servo run its peak |tau_i| over the
    whole run (and its time [s]), over the demand window (the demand the limits are set on)
    and over the steady-state window, and the limits [N m]; :func:`control_run_numbers` of
    every run under ``runs``; under ``servo_check`` per example and interaction how far
    coupled computed torque without limits is from the servo run (largest error [m],
    largest coordinate and torque differences); under ``limit_sweep``
    :func:`limit_sweep_numbers` (with ``sweep``)."""
    out: dict = {"bandwidth_hz": CONTROL_BANDWIDTH_HZ, "damping_ratio": CONTROL_DAMPING,
                 "limit_fraction": LIMIT_FRACTION, "demand_window_s": list(DEMAND_WINDOW),
                 "window_s": CONTROL_WINDOW,
                 "lost_error_m": LOST_ERROR, "gains": gains, "closed_loop_modes_ex1": modes,
                 "servo_peaks": {}, "runs": {}, "servo_check": {}}
    for cr in runs.values():
        tag = f"ex{cr.example}_{'with' if cr.interaction else 'without'}"
        if tag not in out["servo_peaks"]:
            s = results[tag]
            out["servo_peaks"][tag] = {
                "whole_Nm": [float(np.max(np.abs(s.tau1))), float(np.max(np.abs(s.tau2)))],
                "t_whole_s": [extreme(s.tau1, s.t, "max_abs")[1],
                              extreme(s.tau2, s.t, "max_abs")[1]],
                "steady_Nm": [extreme(s.tau1, s.t, "max_abs", *STEADY_WINDOW)[0],
                              extreme(s.tau2, s.t, "max_abs", *STEADY_WINDOW)[0]],
                "demand_Nm": [extreme(s.tau1, s.t, "max_abs", *DEMAND_WINDOW)[0],
                              extreme(s.tau2, s.t, "max_abs", *DEMAND_WINDOW)[0]],
                "limits_Nm": None}
        if cr.torque_limits is not None:
            out["servo_peaks"][tag]["limits_Nm"] = [float(x) for x in cr.torque_limits]
        out["runs"][cr.key] = control_run_numbers(cr)
        if cr.controller == "ct_coupled" and not cr.limited:
            out["servo_check"][tag] = _servo_check(cr, results[tag])
    if sweep is not None:
        out["limit_sweep"] = limit_sweep_numbers(runs, sweep)
    return out


def _nested(a: np.ndarray) -> list:
    """Nested lists of an array, NaN as None (JSON null)."""
    if a.ndim == 0:
        return _value(a)
    return [_nested(x) for x in a]


def _design_point(study, ii: int, i: int, j: int, k: int) -> dict:
    return {"scale": study.scales[i], "damping_ratio": study.zetas[j],
            "min_load_margin": _value(study.min_load_margin[ii, i, j, k]),
            "tau1_peak_n_m": _value(study.tau1_peak[ii, i, j, k]),
            "tau2_peak_n_m": _value(study.tau2_peak[ii, i, j, k])}


def design_numbers(study, heave_damping=None, static_margin=None) -> dict:
    """The ``design_study`` numbers of the :class:`pinmm.apps.report.design.DesignStudy`
    ``study``: the grid (stiffness scales [-], heave damping ratios [-], speeds [m/s]), the
    road, run length and window [s], per interaction ("with", "without") the arrays
    [scale][damping ratio][speed] of the peak |tau1|, |tau2| [N m] over the window, the
    minimum load margin [-] (null for a run that did not finish) and the status; per speed
    and interaction the designs of the largest and smallest minimum load margin and of the
    lowest and highest peak |tau1| (``extremes``); the count of runs, of batched runs and the
    runs that did not finish; and ``heave_damping`` ([scale][damping ratio] of the heave
    mode's damping ratio by :func:`pinmm.linear.modes`, when given); with
    ``static_margin`` ((2, n_scales) static margins [-], with and without interaction, of
    :func:`pinmm.apps.report.design.static_margins`) ``static_margin`` {"with", "without"} per
    scale and ``margin_shift``: the mean over the grid's finished pairs of the minimum load
    margin with minus without interaction ("total") split into "static" (the static margin
    with minus without: the arm's weight evening the wheel loads) and "dynamic" (the rest:
    how much less or more the margin dips below its static value, the arm's motion)."""
    d: dict = {"road": {"iso8608_class": DESIGN_ROAD_CLASS, "seed": DESIGN_SEED,
                        "band_cycles_per_m": list(ISO_BAND)},
               "t_end_s": T_END, "dt_s": DESIGN_DT, "window_s": [T_END - EX1_WINDOW, T_END],
               "scales": list(study.scales), "damping_ratios": list(study.zetas),
               "speeds_m_s": list(study.speeds), "runs": int(study.status.size),
               "batched": int(study.batched)}
    not_finished = []
    ex: dict = {}
    for ii, tag in enumerate(("with", "without")):
        d[tag] = {"tau1_peak_n_m": _nested(study.tau1_peak[ii]),
                  "tau2_peak_n_m": _nested(study.tau2_peak[ii]),
                  "min_load_margin": _nested(study.min_load_margin[ii]),
                  "status": study.status[ii].tolist()}
        for idx in zip(*np.nonzero(study.status[ii] != "finished")):
            i, j, k = (int(x) for x in idx)
            not_finished.append({"interaction": tag == "with", "scale": study.scales[i],
                                 "damping_ratio": study.zetas[j],
                                 "speed_m_s": study.speeds[k],
                                 "status": str(study.status[ii][i, j, k])})
        ex[tag] = []
        for k, v in enumerate(study.speeds):
            row: dict = {"speed_m_s": v}
            for name, arr, pick in (("best_margin", study.min_load_margin, np.nanargmax),
                                    ("worst_margin", study.min_load_margin, np.nanargmin),
                                    ("lowest_tau1", study.tau1_peak, np.nanargmin),
                                    ("highest_tau1", study.tau1_peak, np.nanargmax)):
                a = arr[ii, :, :, k]
                if np.all(np.isnan(a)):
                    row[name] = None
                    continue
                i, j = np.unravel_index(int(pick(a)), a.shape)
                row[name] = _design_point(study, ii, int(i), int(j), k)
            ex[tag].append(row)
    d["extremes"] = ex
    d["not_finished"] = not_finished
    if heave_damping is not None:
        d["heave_damping"] = _nested(np.asarray(heave_damping, dtype=float))
    if static_margin is not None:
        sm = np.asarray(static_margin, dtype=float)
        d["static_margin"] = {"with": _nested(sm[0]), "without": _nested(sm[1])}
        mw, mo = study.min_load_margin[0], study.min_load_margin[1]
        both = np.isfinite(mw) & np.isfinite(mo)
        if np.any(both):
            static = np.broadcast_to((sm[0] - sm[1])[:, None, None], mw.shape)
            total = float(np.mean(mw[both] - mo[both]))
            d["margin_shift"] = {"total": total, "static": float(np.mean(static[both])),
                                 "dynamic": total - float(np.mean(static[both]))}
    return d
