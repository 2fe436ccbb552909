"""The numbers the report computes from the runs and sweeps: the dict written to
``numbers.json`` (SI units: m, rad, Hz, m/s, N, N m, %; windows in s).

Keys: natural frequencies and critical speeds of the vehicle alone, the static sag, Example 1
steady-state amplitudes and changes (exact method and the paper's scheme) and mean shifts,
Example 2 early/late amplitudes (raw and oscillatory part), the sweeps' crossovers, interior
peaks and largest samples, and per run its status, accuracy and extremes: whole run (flat keys
``max_abs_tau1``, ..., ``min_N1``, ``min_N2``) and, under ``extremes``, each extreme's time,
its value without the start-up samples and over the steady-state window; under
``example2_to_end`` how each run of Example 2 past 10 s stops (:func:`end_run_numbers`)."""

from __future__ import annotations

import math

import numpy as np

from ..system.model import MobileManipulator
from ..params import Params
from ..signals import SIGNALS
from ..studies import amplitude
from .definitions import (EX1_WINDOW, EX2_EARLY, EX2_END_T, EX2_LATE, NAMES, START_STEPS,
                          STEADY_WINDOW, T_END)
from .measures import (change_percent, crossovers, extreme, largest_sample, local_peaks,
                       oscillation, reach_margin, vehicle_natural_frequencies, window_amplitude)
from .text import short_reason

__all__ = ["compute_numbers", "run_numbers", "run_extremes", "end_run_numbers", "EXTREMES"]

#: The extremes reported per run: key -> (kind, signal name of :data:`pinmm.signals.SIGNALS`,
#: which gives the samples, their unit and their name).
EXTREMES = {
    "max_abs_tau1": ("max_abs", "tau1"),
    "max_abs_tau2": ("max_abs", "tau2"),
    "max_abs_traction": ("max_abs", "traction"),
    "min_N1": ("min", "N1"),
    "max_N1": ("max", "N1"),
    "min_N2": ("min", "N2"),
    "max_N2": ("max", "N2"),
}


def run_extremes(r) -> dict:
    """Extremes of one run [N m, N]: for each key of :data:`EXTREMES` the whole-run value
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
    """Status, tolerances, accuracy and whole-run extremes of one run, and its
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
    ``status``, ``message`` and ``reason`` (:func:`pinmm.report.text.short_reason`);
    ``stop_time_s`` the located time of a stopping event (an impasse) or None;
    ``stop_s`` that time, or the last sample's when none was located (``stop_located``);
    ``t_last_s`` the last sample; ``theta2_last_rad``, and ``reach_distance_last_m``,
    ``reach_margin_last_m`` of the end-effector target at the last sample
    (:func:`pinmm.report.measures.reach_margin`); ``min_servo_margin``,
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


def compute_numbers(params: Params, results: dict, sweeps: dict,
                    end_runs: dict | None = None) -> dict:
    """The numbers of ``numbers.json`` from the example runs (keys of
    :data:`pinmm.report.runs.RUNS`), the sweeps ("time_with", "time_without" and, if
    present, "linear_with", "linear_without") and, if given, the runs of Example 2 to its
    end (keys of :data:`pinmm.report.runs.END_RUNS`: "example2_to_end", with the horizon
    ``t_end_s`` and :func:`end_run_numbers` of each). The linear and coupled modes and the
    timings are added by :func:`pinmm.report.reproduce`."""
    n: dict = {}
    fn = vehicle_natural_frequencies(params)
    n["natural_frequencies_hz"] = fn.tolist()
    n["critical_speeds_m_s"] = (fn * params.wavelength).tolist()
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
    sw: dict = {"crossovers": {}, "peaks": {}, "largest": {}}
    for k in NAMES:
        sw["crossovers"][k], sw["peaks"][k], sw["largest"][k] = {}, {}, {}
        for kind in ("time", "linear"):
            a, b = sweeps.get(f"{kind}_with"), sweeps.get(f"{kind}_without")
            if a is None or b is None:
                continue
            sw["crossovers"][k][kind] = [list(c) for c in crossovers(
                a.speeds, a.amplitudes[k], b.amplitudes[k])]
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
    return n
