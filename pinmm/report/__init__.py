"""Reproduce the paper's Section VI (Figs. 3-16 and every numerical claim) into a folder.

:func:`reproduce` runs Examples 1 and 2 with and without dynamic interaction, the speed sweep of
Figs. 13-16 in the time domain (and, when :mod:`pinmm.linear` is importable, as a linear
frequency response), writes every figure as PNG, the runs as CSV, the sweeps as JSON and a
``report.md`` that sets each claim of the paper beside the number this model gives. Nothing is
tuned to the paper: the model's numbers are reported as they come out.

Definitions used throughout (also written into the report):

* amplitude: half the peak-to-peak value (:func:`pinmm.studies.amplitude`, extremes refined
  by a parabola through the neighbouring samples);
* Example 1 steady state: the last ``EX1_WINDOW`` = 4 s of the 10 s run (6-10 s);
* Example 2 early / late windows: ``EX2_EARLY`` = 2-5 s and ``EX2_LATE`` = 6.5-9.5 s, on the
  raw signal and on its oscillatory part (signal minus its centred moving mean over one road
  period lambda / v; the late window ends half a period before 10 s so that mean is defined);
* crossover speed: where (amplitude with) - (amplitude without) changes sign, by linear
  interpolation between the two neighbouring sweep speeds.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..studies import amplitude, sweep
from ..errors import InputError
from ..params import Params
from ..simulate import simulate
from ..tasks import example_task

__all__ = ["reproduce", "ReproduceResult", "Claim", "cli_reproduce", "add_reproduce_arguments",
           "crossovers", "local_peaks", "oscillation", "window_amplitude",
           "vehicle_natural_frequencies", "PAPER", "FIGURE_FILES", "EX1_WINDOW", "EX2_EARLY",
           "EX2_LATE", "T_END", "LINEAR_SPEEDS"]

#: Duration of each example run [s] (the paper's figures span 10 s).
T_END = 10.0
#: Example 1 steady-state window: the last 4 s of the run [s].
EX1_WINDOW = 4.0
#: Example 2 early and late windows [s] (start, end).
EX2_EARLY = (2.0, 5.0)
EX2_LATE = (6.5, 9.5)
#: Default speeds of the time-domain sweep [m/s].
DEFAULT_SPEEDS = np.linspace(0.05, 1.0, 20)
#: Number of speeds of the linear sweep (same range as the time sweep).
LINEAR_SPEEDS = 400
#: Tolerances of the verdicts: relative for frequencies and speeds, relative to the paper's
#: value for percentage changes, absolute [m/s] for crossover speeds (the default grid step).
TOL_FREQ, TOL_PERCENT, TOL_CROSS = 0.005, 0.25, 0.05

#: The paper's numbers (Section VI; MODEL.md "Analyses the paper reports").
PAPER = {
    "natural_frequencies": (1.592, 2.466),     # Hz
    "critical_speeds": (0.477, 0.740),         # m/s
    "ex1_change_percent": {"y": 65.0, "psi": 23.0, "theta1": 62.0, "theta2": 142.0},
    "crossover": {"y": 0.69, "psi": 0.33},     # m/s
}

_NAMES = ("y", "psi", "theta1", "theta2")
_SYMBOL = {"y": "y", "psi": "psi", "theta1": "theta1", "theta2": "theta2"}
_DISPLAY = {"y": (1e3, "mm"), "psi": (180.0 / math.pi, "deg"),
            "theta1": (180.0 / math.pi, "deg"), "theta2": (180.0 / math.pi, "deg")}

#: Figure files written by :func:`reproduce` (paper figure number in the name).
FIGURE_FILES = (
    ["fig03_trajectory_ex1.png"]
    + [f"fig{4 + i:02d}_{n}_ex1.png" for i, n in enumerate(_NAMES)]
    + ["fig08_trajectory_ex2.png"]
    + [f"fig{9 + i:02d}_{n}_ex2.png" for i, n in enumerate(_NAMES)]
    + [f"fig{13 + i:02d}_amp_{n}.png" for i, n in enumerate(_NAMES)]
    + ["forces_ex1.png", "forces_ex2.png"]
)

_RUNS = {  # key: (example, interaction, method)
    "ex1_with": (1, True, "exact"), "ex1_without": (1, False, "exact"),
    "ex2_with": (2, True, "exact"), "ex2_without": (2, False, "exact"),
    "ex1_with_paper": (1, True, "paper"), "ex1_without_paper": (1, False, "paper"),
}


# ---------------------------------------------------------------------------------------------
# small analysis helpers (public: the tests and users recompute the report's numbers with them)

def vehicle_natural_frequencies(params: Params) -> np.ndarray:
    """Undamped natural frequencies [Hz] of the vehicle alone (heave and pitch, small angles):
    the square roots of the eigenvalues of M^-1 K with M = diag(m_B, I_G) and
    K = [[k1 + k2, -k1 b + k2 (a - b)], [., k1 b^2 + k2 (a - b)^2]], over 2 pi; ascending."""
    p = params
    M = np.diag([p.m_B, p.I_G])
    kc = -p.k1 * p.b + p.k2 * (p.a - p.b)
    K = np.array([[p.k1 + p.k2, kc], [kc, p.k1 * p.b ** 2 + p.k2 * (p.a - p.b) ** 2]])
    lam = np.linalg.eigvals(np.linalg.solve(M, K)).real
    return np.sort(np.sqrt(np.abs(lam))) / (2.0 * math.pi)


def window_amplitude(signal, t, start: float, end: float) -> float:
    """Half peak-to-peak of ``signal`` over the samples with start <= t <= end [s] (any unit);
    NaN if the window holds fewer than 3 samples, lies outside the record or contains NaN."""
    s, t = np.asarray(signal, dtype=float), np.asarray(t, dtype=float)
    m = (t >= start - 1e-9) & (t <= end + 1e-9)
    if m.sum() < 3 or t[-1] < end - 1e-9 or t[0] > start + 1e-9 or not np.all(np.isfinite(s[m])):
        return math.nan
    tw = t[m]
    return amplitude(s[m], tw, tw[-1] - tw[0])


def oscillation(signal, t, period: float) -> np.ndarray:
    """``signal`` minus its centred moving mean over one ``period`` [s] (trapezoidal weights
    over an even number of samples, uniform sampling assumed): the oscillatory part, with a
    slow drift removed. NaN within half a period of either end of the record."""
    s, t = np.asarray(signal, dtype=float), np.asarray(t, dtype=float)
    out = np.full(s.shape, math.nan)
    if s.size < 3 or not (period > 0 and math.isfinite(period)):
        return out
    dt = (t[-1] - t[0]) / (t.size - 1)
    n = 2 * int(round(period / (2.0 * dt)))
    if n < 2 or n >= s.size:
        return out
    k = np.full(n + 1, 1.0 / n)
    k[0] = k[-1] = 0.5 / n
    h = n // 2
    out[h:s.size - h] = s[h:s.size - h] - np.convolve(s, k, mode="valid")
    return out


def crossovers(speeds, with_amp, without_amp) -> list[tuple[float, str]]:
    """Speeds [m/s] where the with- and without-interaction amplitude curves cross, by linear
    interpolation of their difference d = with - without between neighbouring speeds (NaN
    samples are skipped). Each entry is (speed, "higher below") when d goes from + to - with
    increasing speed, or (speed, "lower below") when it goes from - to +."""
    v = np.asarray(speeds, dtype=float)
    d = np.asarray(with_amp, dtype=float) - np.asarray(without_amp, dtype=float)
    ok = np.isfinite(d) & np.isfinite(v)
    v, d = v[ok], d[ok]
    out = []
    for i in range(v.size - 1):
        d0, d1 = d[i], d[i + 1]
        if d0 * d1 < 0.0:
            vc = v[i] - d0 * (v[i + 1] - v[i]) / (d1 - d0)
            out.append((float(vc), "higher below" if d0 > 0 else "lower below"))
    return out


def local_peaks(speeds, amp) -> list[tuple[float, float]]:
    """Interior local maxima of an amplitude curve as (speed [m/s], amplitude), highest first.
    Each is refined by the parabola through the maximum sample and its two neighbours (uniform
    or not). If the curve has no interior maximum, its largest sample (at an end) is returned."""
    v, a = np.asarray(speeds, dtype=float), np.asarray(amp, dtype=float)
    ok = np.isfinite(a)
    v, a = v[ok], a[ok]
    if a.size == 0:
        return []
    peaks = []
    for i in range(1, a.size - 1):
        if a[i] > a[i - 1] and a[i] >= a[i + 1]:
            x0, x2 = v[i - 1] - v[i], v[i + 1] - v[i]
            y0, y1, y2 = a[i - 1], a[i], a[i + 1]
            den = x0 * x2 * (x0 - x2)
            A = (x2 * (y0 - y1) - x0 * (y2 - y1)) / den
            B = (x0 * x0 * (y2 - y1) - x2 * x2 * (y0 - y1)) / den
            if A < 0.0:
                u = -B / (2.0 * A)
                peaks.append((float(v[i] + u), float(y1 + B * u + A * u * u)))
            else:
                peaks.append((float(v[i]), float(y1)))
    if not peaks:
        i = int(np.argmax(a))
        peaks.append((float(v[i]), float(a[i])))
    return sorted(peaks, key=lambda p: -p[1])


# ---------------------------------------------------------------------------------------------
# result objects

@dataclass
class Claim:
    """One row of the claims table: ``values`` are the numbers shown in ``ours`` (display
    units: mm, deg, Hz, m/s, %), in the order they appear, time-domain values first."""

    id: str
    claim: str
    paper: str
    ours: str
    values: list
    verdict: str
    figure: str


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
        notes: remarks written into the report (unavailable parts, warnings).
        timings: wall time of each stage [s]; wall_time: total [s].
    """

    out_dir: Path
    report: Path
    files: dict
    results: dict
    sweeps: dict
    numbers: dict
    claims: list
    notes: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    wall_time: float = 0.0

    def __repr__(self) -> str:
        return (f"ReproduceResult(out_dir={str(self.out_dir)!r}, files={len(self.files)}, "
                f"claims={len(self.claims)}, wall_time={self.wall_time:.1f} s)")


# ---------------------------------------------------------------------------------------------
# formatting

def _g(x, sig: int = 4) -> str:
    """x with ``sig`` significant digits, ASCII minus; 'n/a' for None or NaN."""
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    return f"{float(x):.{sig}g}"


def _pct(x) -> str:
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    return f"{float(x):+.4g} %"


def _change(new, old) -> float:
    return 100.0 * (new - old) / old if old and math.isfinite(old) and math.isfinite(new) \
        else math.nan


#: Numbers in a table cell: what the test parses (no digits appear in the cells' words).
NUMBER_RE = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


# ---------------------------------------------------------------------------------------------
# the runs

def _run(job):
    task, params, interaction, method = job
    return simulate(task, params, t_end=T_END, interaction=interaction, elbow=1, method=method)


def _log(progress: bool, msg: str) -> None:
    if progress:
        sys.stderr.write(f"reproduce: {msg}\n")
        sys.stderr.flush()


def _linear_sweeps(speeds, task, params, progress):
    """(linear_with, linear_without, note): None, None and a note when pinmm.linear is not
    importable or its sweep fails."""
    try:
        import pinmm.linear  # noqa: F401
    except ImportError as exc:
        return None, None, (f"pinmm.linear is not importable ({exc}): the linear "
                            "frequency-response curves are unavailable")
    try:
        lw = sweep(speeds, task, params, interaction=True, method="linear", progress=False)
        lo = sweep(speeds, task, params, interaction=False, method="linear", progress=False)
    except Exception as exc:  # another engineer's module: report, do not crash
        return None, None, (f"the linear sweep failed ({type(exc).__name__}: {exc}): the "
                            "linear curves are unavailable")
    return lw, lo, None


def _linear_modes(params):
    """(natural_frequencies [Hz], critical_speeds [m/s], note) of pinmm.linear.modes for the
    vehicle alone, or (None, None, note)."""
    try:
        from pinmm.linear import modes
    except ImportError as exc:
        return None, None, f"pinmm.linear.modes is not importable ({exc})"
    try:
        md = modes(None, params)
        return ([float(f) for f in md.natural_frequencies],
                [float(v) for v in md.critical_speeds], None)
    except Exception as exc:
        return None, None, f"pinmm.linear.modes failed ({type(exc).__name__}: {exc})"


# ---------------------------------------------------------------------------------------------
# numbers

def _integrator() -> str:
    """Name of simulate()'s default integrator of the exact method."""
    import inspect
    par = inspect.signature(simulate).parameters.get("integrator")
    return str(par.default) if par is not None else "the default"


def _run_numbers(r) -> dict:
    return {
        "status": r.status, "message": r.message, "t_last": float(r.t[-1]),
        "method": r.method, "rtol": r.rtol, "atol": r.atol, "wall_time": r.wall_time,
        "lift_off": r.lift_off, "max_ee_error": float(np.max(r.ee_error)),
        "max_abs_tau1": float(np.max(np.abs(r.tau1))),
        "max_abs_tau2": float(np.max(np.abs(r.tau2))),
        "max_abs_traction": float(np.max(np.abs(r.traction))),
        "min_N1": float(np.min(r.wheel_loads[:, 0])), "min_N2": float(np.min(r.wheel_loads[:, 1])),
    }


def _steady(r, name):
    if r.t[-1] < T_END - 1e-9:
        return math.nan
    return amplitude(getattr(r, name), r.t, EX1_WINDOW)


def _mean_window(r, name):
    if r.t[-1] < T_END - 1e-9:
        return math.nan
    return float(np.mean(getattr(r, name)[r.t >= T_END - EX1_WINDOW - 1e-9]))


def _compute_numbers(params, results, sweeps) -> dict:
    n: dict = {}
    fn = vehicle_natural_frequencies(params)
    n["natural_frequencies_hz"] = fn.tolist()
    n["critical_speeds_m_s"] = (fn * params.wavelength).tolist()
    n["static_sag_m"] = params.arm_mass * params.g / (params.k1 + params.k2)
    e1: dict = {"window_s": [T_END - EX1_WINDOW, T_END]}
    for tag, (rw, ro) in {"exact": (results["ex1_with"], results["ex1_without"]),
                          "paper": (results["ex1_with_paper"], results["ex1_without_paper"])
                          }.items():
        aw = {k: _steady(rw, k) for k in _NAMES}
        ao = {k: _steady(ro, k) for k in _NAMES}
        e1[tag] = {"amplitude_with": aw, "amplitude_without": ao,
                   "change_percent": {k: _change(aw[k], ao[k]) for k in _NAMES}}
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
            for k in _NAMES:
                s = getattr(r, k)
                if kind == "oscillation":
                    s = oscillation(s, r.t, period)
                d[k] = [window_amplitude(s, r.t, *EX2_EARLY), window_amplitude(s, r.t, *EX2_LATE)]
            e2[kind][mode] = d
    n["example2"] = e2
    sw: dict = {"crossovers": {}, "peaks": {}}
    for k in _NAMES:
        sw["crossovers"][k] = {}
        sw["peaks"][k] = {}
        for kind in ("time", "linear"):
            a, b = sweeps.get(f"{kind}_with"), sweeps.get(f"{kind}_without")
            if a is None or b is None:
                continue
            sw["crossovers"][k][kind] = [list(c) for c in crossovers(
                a.speeds, a.amplitudes[k], b.amplitudes[k])]
            sw["peaks"][k][f"{kind}_with"] = [list(p) for p in local_peaks(a.speeds,
                                                                            a.amplitudes[k])]
            sw["peaks"][k][f"{kind}_without"] = [list(p) for p in local_peaks(
                b.speeds, b.amplitudes[k])]
    n["sweep"] = sw
    n["runs"] = {k: _run_numbers(r) for k, r in results.items()}
    return n


# ---------------------------------------------------------------------------------------------
# claims

def _disp(name, x):
    f, unit = _DISPLAY[name]
    return x * f, unit


def _claims(params, numbers, lin_modes) -> list[Claim]:
    rows: list[Claim] = []
    fn, vc = numbers["natural_frequencies_hz"], numbers["critical_speeds_m_s"]
    lin_f, lin_v = lin_modes

    def pair_claim(cid, claim, paper_text, paper, ours, lin, unit, note=""):
        """A claim about the two vehicle-alone values (ours, and the linear modes' if any)."""
        text = f"{_g(ours[0])}, {_g(ours[1])} {unit}{note}"
        vals = list(ours)
        if lin:
            text += "; linear modes: " + ", ".join(_g(x) for x in lin) + f" {unit}"
            vals += list(lin)
        agrees = all(abs(o - p) <= TOL_FREQ * p for o, p in zip(ours, paper))
        return Claim(cid, claim, paper_text, text, vals, "yes" if agrees else "no", "-")

    rows.append(pair_claim("N-freq", "vehicle-alone natural frequencies", "1.592, 2.466 Hz",
                           PAPER["natural_frequencies"], fn, lin_f, "Hz",
                           " (undamped, vehicle alone)"))
    rows.append(pair_claim("N-speed", "speeds matching them, v = f lambda", "0.477, 0.740 m/s",
                           PAPER["critical_speeds"], vc, lin_v, "m/s"))

    e1 = numbers["example1"]["exact"]
    for i, k in enumerate(_NAMES):
        pct = e1["change_percent"][k]
        ao, unit = _disp(k, e1["amplitude_without"][k])
        aw, _ = _disp(k, e1["amplitude_with"][k])
        paper_pct = PAPER["ex1_change_percent"][k]
        if not math.isfinite(pct):
            verdict = "n/a"
        elif abs(pct - paper_pct) <= TOL_PERCENT * abs(paper_pct):
            verdict = "yes"
        elif pct * paper_pct > 0:
            verdict = "sign only: the change is much " + (
                "smaller" if abs(pct) < abs(paper_pct) else "larger")
        else:
            verdict = "no: opposite sign"
        rows.append(Claim(
            f"E1-{k}", f"Example 1, steady-state amplitude of {_SYMBOL[k]}: change due to "
            "interaction", f"{paper_pct:+.0f} %",
            f"{_pct(pct)} (without {_g(ao)} {unit}, with {_g(aw)} {unit})", [pct, ao, aw],
            verdict, f"fig{4 + i:02d}_{k}_ex1.png"))
    sh = numbers["example1"]["mean_shift"]
    dy, _ = _disp("y", sh["y"])
    dpsi, _ = _disp("psi", sh["psi"])
    rows.append(Claim(
        "E1-shift", "Example 1: interaction shifts y and psi down (mean, with minus without)",
        "downward", f"y {_g(dy)} mm, psi {_g(dpsi)} deg", [dy, dpsi],
        "yes" if dy < 0 and dpsi < 0 else "no", "fig04_y_ex1.png, fig05_psi_ex1.png"))

    e2 = numbers["example2"]
    for i, k in enumerate(_NAMES):
        ow, oo, raw = e2["oscillation"]["with"][k], e2["oscillation"]["without"][k], \
            e2["raw"]["with"][k]
        f, unit = _DISPLAY[k]
        pct = _change(ow[1], ow[0])
        want = "decreases" if k == "y" else "grows"
        if not math.isfinite(pct):
            verdict = "n/a"
        else:
            verdict = "yes" if (pct < 0) == (k == "y") else "no"
        rows.append(Claim(
            f"E2-{k}", f"Example 2: with interaction the amplitude of {_SYMBOL[k]} {want} "
            "with time (early vs late window)", want,
            f"oscillatory part, with: {_g(ow[0] * f)} to {_g(ow[1] * f)} {unit} ({_pct(pct)}); "
            f"without: {_g(oo[0] * f)} to {_g(oo[1] * f)} {unit}; raw, with: "
            f"{_g(raw[0] * f)} to {_g(raw[1] * f)} {unit}",
            [ow[0] * f, ow[1] * f, pct, oo[0] * f, oo[1] * f, raw[0] * f, raw[1] * f],
            verdict, f"fig{9 + i:02d}_{k}_ex2.png"))

    sw = numbers["sweep"]
    for k, fig in (("y", "fig13_amp_y.png"), ("psi", "fig14_amp_psi.png")):
        f, unit = _DISPLAY[k]
        c_time = sw["crossovers"][k].get("time", [])
        paper_v = PAPER["crossover"][k]

        def fmt(cs):
            return ", ".join(f"{_g(v)} m/s ({d})" for v, d in cs) if cs else \
                "none in the swept range"
        ours = "time: " + fmt(c_time)
        if "linear" in sw["crossovers"][k]:
            ours += "; linear: " + fmt(sw["crossovers"][k]["linear"])
        if len(c_time) == 1 and c_time[0][1] == "higher below":
            verdict = "yes" if abs(c_time[0][0] - paper_v) <= TOL_CROSS else \
                "pattern yes, crossover speed differs"
        elif not c_time:
            verdict = "no: the curves do not cross"
        else:
            verdict = f"no: {len(c_time)} crossing(s), pattern differs"
        rows.append(Claim(
            f"S-{k}", f"sweep: with interaction the amplitude of {_SYMBOL[k]} is higher below "
            "the crossover speed and lower above", f"crossover {paper_v:g} m/s", ours,
            [c[0] for c in c_time], verdict, fig))
    for k, fig in (("theta1", "fig15_amp_theta1.png"), ("theta2", "fig16_amp_theta2.png")):
        f, unit = _DISPLAY[k]
        pw, po = sw["peaks"][k].get("time_with", []), sw["peaks"][k].get("time_without", [])

        def fmt(ps):
            return ", ".join(f"{_g(a * f)} {unit} at {_g(v)} m/s" for v, a in ps) or "none"
        ours = f"time, peaks with: {fmt(pw)}; without: {fmt(po)}"
        if "linear_with" in sw["peaks"][k]:
            ours += (f"; linear, peaks with: {fmt(sw['peaks'][k]['linear_with'])}; without: "
                     f"{fmt(sw['peaks'][k]['linear_without'])}")
        vals = [x for v, a in pw for x in (a * f, v)] + [x for v, a in po for x in (a * f, v)]
        if pw and po:
            rises, lower = pw[0][1] > po[0][1], pw[0][0] < po[0][0]
            verdict = {(True, True): "yes", (True, False): "rises, does not move lower",
                       (False, True): "moves lower, does not rise",
                       (False, False): "no"}[(rises, lower)]
            for ps in (pw, po):
                if len(ps) > 1 and ps[1][1] >= 0.99 * ps[0][1]:
                    verdict += " (two nearly equal peaks: 'the' peak is ambiguous)"
                    break
        else:
            verdict = "n/a"
        rows.append(Claim(
            f"S-{k}", f"sweep: the peak amplitude of {_SYMBOL[k]} rises and moves to lower "
            "speeds with interaction (highest peak compared)", "rises, moves lower", ours, vals,
            verdict, fig))
    return rows


# ---------------------------------------------------------------------------------------------
# report.md

def _table(rows, header):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "/") for c in r) + " |")
    return "\n".join(out)


def _why(numbers, claims, lin_note) -> list[str]:
    by = {c.id: c for c in claims}
    out = []
    e1, e1p = numbers["example1"]["exact"], numbers["example1"]["paper"]
    if any(not by[f"E1-{k}"].verdict.startswith("yes") for k in _NAMES):
        ours = ", ".join(f"{k} {_pct(e1['change_percent'][k])}" for k in _NAMES)
        pap = ", ".join(f"{k} {_pct(e1p['change_percent'][k])}" for k in _NAMES)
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
    if by["E1-shift"].verdict == "yes":
        out.append(
            f"**Downward shift (E1-shift)** agrees, and its size is explained: y is measured "
            "from the static equilibrium of the vehicle alone, and the links' weight sags the "
            f"springs by (m1 + m2) g / (k1 + k2) = {_g(numbers['static_sag_m'] * 1e3)} mm.")
    bad_e2 = [k for k in _NAMES if not by[f"E2-{k}"].verdict.startswith("yes")]
    raw = numbers["example2"]["raw"]
    growth = "; ".join(
        f"{k}: {_g(raw['with'][k][0] * 180 / math.pi)} to {_g(raw['with'][k][1] * 180 / math.pi)}"
        f" deg with interaction, {_g(raw['without'][k][0] * 180 / math.pi)} to "
        f"{_g(raw['without'][k][1] * 180 / math.pi)} deg without" for k in ("theta1", "theta2"))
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
            "system has modes at " + ", ".join(_g(f) for f in cm["natural_frequencies_hz"])
            + " Hz (critical speeds " + ", ".join(_g(v) for v in cm["critical_speeds_m_s"])
            + " m/s), below the vehicle-alone " + ", ".join(
                _g(f) for f in numbers["natural_frequencies_hz"]) + " Hz: the arm adds mass "
            "and inertia to the vehicle, so resonant features move to lower speeds.")
    if any(not by[f"S-{k}"].verdict.startswith("yes") for k in ("y", "psi", "theta1",
                                                                  "theta2")):
        out.append(
            "**Sweep (S-*).** The crossover speeds and peak shifts follow from the same coupled "
            "equations that give the smaller Example 1 changes, so they differ from the paper "
            "for the same (unresolved) reason; with a coarse speed grid the interpolated "
            "crossover is only as accurate as the grid step"
            + (", and the linear frequency response is the finer check." if lin_note is None
               else "."))
    return out


def _write_report(path: Path, params, numbers, claims, notes, timings, speeds, files,
                  lin_note) -> None:
    base = Params()
    changed = {k: v for k, v in params.to_dict().items() if v != getattr(base, k)}
    e2 = numbers["example2"]
    lines = [
        "# Reproduction of Naderi, Meghdari & Durali (2001), Section VI",
        "",
        "Generated by `pinmm.report.reproduce`. Parameters: "
        + ("Table I." if not changed else
           "Table I with " + ", ".join(f"{k} = {v:g}" for k, v in changed.items()) + "."),
        f"Runs: {T_END:g} s, exact method (servo-constrained equations; {_integrator()} "
        f"integrator, rtol {numbers['runs']['ex1_with']['rtol']:g}, atol "
        f"{numbers['runs']['ex1_with']['atol']:g}), elbow branch +1 (theta2 > 0), initial "
        "state y = psi = 0 at rest; v = v_f from the parameters. Nothing was tuned to the "
        "paper.",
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
        f"{_g(e2['road_period_s'])} s; the late window ends half a period before the end of "
        "the run so that the mean is defined) and, for comparison, to the raw signal.",
        f"- **Sweep**: Example 1 with v_f = v, {len(speeds)} speeds from {_g(min(speeds))} to "
        f"{_g(max(speeds))} m/s; each simulation settles 5 s, then its amplitude is taken over "
        "the last max(3 s, two road periods). Linear curves: "
        + ("`pinmm.linear` frequency response at "
           f"{LINEAR_SPEEDS} speeds over the same range." if lin_note is None else
           "unavailable (see Notes)."),
        "- **Crossover**: where amplitude with minus amplitude without changes sign, by linear "
        "interpolation between neighbouring sweep speeds. Peaks: interior local maxima of a "
        "curve, refined by a parabola through three samples, highest first.",
        f"- **Verdicts**: frequencies and speeds agree within {TOL_FREQ * 100:g} %; a "
        f"percentage within {TOL_PERCENT * 100:g} % of the paper's value; a crossover within "
        f"{TOL_CROSS:g} m/s.",
        "",
        "Units in the table: y in mm, angles in deg, speeds in m/s.",
        "",
        "## Claims of the paper and what this model gives",
        "",
        _table([(c.id, c.claim, c.paper, c.ours, c.verdict, c.figure) for c in claims],
               ("id", "claim", "paper", "pinmm", "agrees?", "figure")),
        "",
        "## Why they differ",
        "",
    ]
    lines += [f"- {s}" for s in _why(numbers, claims, lin_note)]
    lines += ["", "## Other results", ""]
    rows = []
    for k, rn in numbers["runs"].items():
        lo = "none" if rn["lift_off"] is None else f"{rn['lift_off']:.4g} s"
        rows.append((k, rn["status"], lo, _g(rn["max_ee_error"], 3), _g(rn["max_abs_tau1"]),
                     _g(rn["max_abs_tau2"]), _g(rn["max_abs_traction"]), _g(rn["min_N1"]),
                     _g(rn["min_N2"])))
    lines.append(_table(rows, ("run", "status", "lift-off", "max ee error [m]",
                               "max abs tau1 [N m]", "max abs tau2 [N m]",
                               "max abs traction [N]", "min N1 [N]", "min N2 [N]")))
    cm = numbers.get("coupled_modes")
    lines += ["", "Coupled modes (pinmm.linear, linearised about Example 1 with interaction): "
              + ("unavailable." if not cm else ", ".join(
                  f"{_g(f)} Hz ({d}, damping ratio {_g(z, 3)}, critical speed {_g(v)} m/s)"
                  for f, d, z, v in zip(cm["natural_frequencies_hz"], cm["dominant"],
                                        cm["damping_ratios"], cm["critical_speeds_m_s"]))
              + ".")]
    lines += ["", "Runs ending in `_paper` use the paper's Section V scheme (fixed 0.01 s "
              "steps); their Example 1 changes due to interaction are "
              + ", ".join(f"{k} {_pct(numbers['example1']['paper']['change_percent'][k])}"
                          for k in _NAMES) + ".", ""]
    lines += ["## Files", ""]
    lines += [f"- `{name}`" for name in sorted(files)]
    lines += ["", "## Notes", ""]
    lines += [f"- {n}" for n in notes] if notes else ["- none"]
    lines += ["", "## Timings", "",
              ", ".join(f"{k} {v:.2f} s" for k, v in timings.items()), ""]
    path.write_text("\n".join(lines))



def _render(job):
    """Render one file: a figure of :mod:`pinmm.plots` (PNG) or an HTML animation of
    :mod:`pinmm.viz`; ``job`` = (function name, args, kwargs, path). Returns None, or the
    error text of a failed HTML export (a failed figure raises)."""
    kind, args, kwargs, path = job
    if kind == "export_html":
        try:
            from pinmm.viz import export_html
            export_html(*args, path, **kwargs)
        except Exception as exc:  # another engineer's module: report, do not crash
            return f"{type(exc).__name__}: {exc}"
        return None
    from .. import plots
    plots.save_figure(getattr(plots, kind)(*args, **kwargs), path)
    return None


def _write_data(out: Path, results, sweeps, numbers) -> dict:
    """The four exact runs as CSV and the sweeps (with crossovers and peaks) as JSON."""
    files = {}
    for k in ("ex1_with", "ex1_without", "ex2_with", "ex2_without"):
        files[f"{k}.csv"] = results[k].to_csv(out / f"{k}.csv")
    doc = {k: s.to_dict() for k, s in sweeps.items()}
    doc["crossovers"] = numbers["sweep"]["crossovers"]
    doc["peaks"] = numbers["sweep"]["peaks"]
    (out / "sweep.json").write_text(json.dumps(doc, indent=1, default=_json_default))
    files["sweep.json"] = out / "sweep.json"
    return files


def _coupled_modes(params):
    """Modes of the coupled system linearised on Example 1 (pinmm.linear), as a dict, or None."""
    try:
        from pinmm.linear import modes
        md = modes(example_task(1), params, interaction=True)
        return {"natural_frequencies_hz": [float(f) for f in md.natural_frequencies],
                "critical_speeds_m_s": [float(v) for v in md.critical_speeds],
                "damping_ratios": [float(z) for z in md.damping_ratios],
                "dominant": list(md.dominant)}
    except Exception:  # ImportError or a failure of another engineer's module
        return None

# ---------------------------------------------------------------------------------------------

def reproduce(out_dir, params: Params | None = None, speeds=None, executor: Executor | None = None,
              progress: bool = True, html: bool = True) -> ReproduceResult:
    """Reproduce the paper's Section VI into ``out_dir``.

    Runs Examples 1 and 2 with and without interaction (10 s, exact method; Example 1 also with
    the paper's Section V scheme, as a diagnostic), the time-domain speed sweep of Figs. 13-16
    (v_f = v) with and without interaction, and the linear sweep when :mod:`pinmm.linear` is
    importable. Writes the figures (:data:`FIGURE_FILES`), ``ex{1,2}_{with,without}.csv``,
    ``sweep.json``, ``numbers.json``, ``report.md`` and, with ``html``, ``example1.html`` /
    ``example2.html`` (when :mod:`pinmm.viz` is importable).

    Args:
        out_dir: output folder (created).
        params: parameters (Table I by default).
        speeds: sweep speeds [m/s] (array), or an int N for N speeds from 0.05 to 1 m/s;
            default 20 speeds.
        executor: a ``concurrent.futures.Executor`` for the simulations (default: a process
            pool over this machine's cores, shut down at the end).
        progress: progress messages and bars on stderr.
        html: try to export the HTML animations.

    Returns:
        A :class:`ReproduceResult`.
    """
    start = time.perf_counter()
    params = params if params is not None else Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    speeds = _check_speeds(speeds)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    own = executor is None
    pool = executor
    if own:
        workers = os.cpu_count() or 1
        pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    try:
        return _reproduce(out, params, speeds, pool, progress, html, start)
    finally:
        if own and pool is not None:
            pool.shutdown()


def _check_speeds(speeds) -> np.ndarray:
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


def _map(pool, fn, jobs):
    """fn over jobs, on the pool when there is one (results in order)."""
    if pool is None:
        return [fn(j) for j in jobs]
    return [f.result() for f in [pool.submit(fn, j) for j in jobs]]


def _reproduce(out: Path, params, speeds, pool, progress, html, start) -> ReproduceResult:
    timings: dict = {}
    notes: list = []
    files: dict = {}

    # 1. simulations: the example runs are queued first, then the two sweeps on the same pool
    t0 = time.perf_counter()
    run_jobs = {k: (example_task(ex), params, inter, method)
                for k, (ex, inter, method) in _RUNS.items()}
    _log(progress, "examples 1 and 2 with and without interaction (10 s each), then the sweeps")
    futures = {k: pool.submit(_run, j) for k, j in run_jobs.items()} if pool else {}
    task1 = example_task(1)
    sweeps: dict = {}
    for key, inter in (("time_with", True), ("time_without", False)):
        sweeps[key] = sweep(speeds, task1, params, interaction=inter, executor=pool,
                            max_workers=1 if pool is None else None, progress=progress)
    results = ({k: f.result() for k, f in futures.items()} if pool else
               {k: _run(j) for k, j in run_jobs.items()})
    timings["simulations"] = time.perf_counter() - t0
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

    # 2. linear analysis (optional module)
    t0 = time.perf_counter()
    lin_speeds = np.linspace(speeds.min(), speeds.max(), LINEAR_SPEEDS)
    lw, lo, lin_note = _linear_sweeps(lin_speeds, task1, params, progress)
    if lin_note:
        notes.append(lin_note)
    else:
        sweeps["linear_with"], sweeps["linear_without"] = lw, lo
    lf, lv, modes_note = _linear_modes(params)
    if modes_note:
        notes.append(modes_note)
    timings["linear"] = time.perf_counter() - t0

    # 3. numbers and claims
    numbers = _compute_numbers(params, results, sweeps)
    numbers["linear_modes"] = None if lf is None else {"natural_frequencies_hz": lf,
                                                      "critical_speeds_m_s": lv}
    numbers["coupled_modes"] = _coupled_modes(params)
    claims = _claims(params, numbers, (lf, lv))

    # 4. figures and HTML animations, one pool job per file; data files meanwhile
    t0 = time.perf_counter()
    jobs = []
    if html:
        try:
            import pinmm.viz  # noqa: F401
            jobs += [("export_html", (results[f"ex{k}_with"],), {}, out / f"example{k}.html")
                     for k in (1, 2)]
        except ImportError as exc:
            notes.append(f"pinmm.viz is not importable ({exc}): no HTML animations were "
                         "written")
    else:
        notes.append("HTML animations not requested (html=False)")
    for k in (1, 2):
        rw, ro = results[f"ex{k}_with"], results[f"ex{k}_without"]
        first = 3 if k == 1 else 8
        jobs.append(("trajectory_figure", (rw, ro), {},
                     out / f"fig{first:02d}_trajectory_ex{k}.png"))
        jobs += [("time_history_figure", (rw, ro, n), {},
                  out / f"fig{first + 1 + i:02d}_{n}_ex{k}.png") for i, n in enumerate(_NAMES)]
        jobs.append(("forces_figure", (rw,), {}, out / f"forces_ex{k}.png"))
    marks = tuple(numbers["critical_speeds_m_s"])
    jobs += [("amplitude_figure", (sweeps["time_with"], sweeps["time_without"], n,
                                   sweeps.get("linear_with"), sweeps.get("linear_without")),
              {"marks": marks}, out / f"fig{13 + i:02d}_amp_{n}.png")
             for i, n in enumerate(_NAMES)]
    _log(progress, f"{len(jobs)} figures{' and animations' if html else ''} into {out}")
    futs = [pool.submit(_render, j) for j in jobs] if pool else None
    files.update(_write_data(out, results, sweeps, numbers))
    outcomes = [f.result() for f in futs] if pool else [_render(j) for j in jobs]
    for (kind, _, _, path), err in zip(jobs, outcomes):
        if err is None:
            files[path.name] = path
        elif kind == "export_html":
            notes.append(f"the HTML export of {path.name} failed ({err})")
        else:
            raise RuntimeError(f"rendering {path.name} failed: {err}")
    timings["files"] = time.perf_counter() - t0

    # 5. numbers.json and report.md
    files["numbers.json"] = out / "numbers.json"
    files["report.md"] = out / "report.md"
    timings["total"] = time.perf_counter() - start
    numbers["timings_s"] = dict(timings)
    (out / "numbers.json").write_text(json.dumps(numbers, indent=1, default=_json_default))
    _write_report(out / "report.md", params, numbers, claims, notes, timings, speeds, files,
                  lin_note)
    wall = time.perf_counter() - start
    _log(progress, f"done in {wall:.1f} s: {out / 'report.md'}")
    return ReproduceResult(out_dir=out, report=out / "report.md", files=files, results=results,
                           sweeps=sweeps, numbers=numbers, claims=claims, notes=notes,
                           timings=timings, wall_time=wall)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


# ---------------------------------------------------------------------------------------------
# command line

def add_reproduce_arguments(parser) -> None:
    """Options of ``pinmm reproduce``: --out DIR, --speeds N, --no-html, --set NAME=VALUE,
    --quiet."""
    parser.add_argument("--out", default="reproduce", help="output folder (default: reproduce)")
    parser.add_argument("--speeds", type=int, default=20,
                        help="number of sweep speeds from 0.05 to 1 m/s (default 20)")
    parser.add_argument("--no-html", dest="html", action="store_false",
                        help="do not export the HTML animations")
    parser.add_argument("--set", dest="assignments", action="append", default=[],
                        metavar="NAME=VALUE", help="override a parameter [SI], e.g. k1=1500")
    parser.add_argument("--quiet", action="store_true", help="no progress output")


def cli_reproduce(args) -> int:
    """Run :func:`reproduce` from parsed arguments; print the claims table; return 0, or 3 if
    an example run stopped early."""
    params = Params.from_assignments(getattr(args, "assignments", []) or [])
    res = reproduce(args.out, params=params, speeds=int(args.speeds),
                    html=getattr(args, "html", True), progress=not args.quiet)
    print(_table([(c.id, c.paper, c.ours, c.verdict) for c in res.claims],
                 ("id", "paper", "pinmm", "agrees?")))
    print(f"wrote {len(res.files)} files into {res.out_dir} in {res.wall_time:.1f} s; "
          f"report: {res.report}")
    unfinished = [k for k, r in res.results.items() if not r.finished]
    return 3 if unfinished else 0
