"""Speed sweep: linear frequency response (1000 speeds) against time-domain simulation (20).

Example 1 (Y = 1.2 m, alpha = 0), with interaction, elbow +1, v_f = v, Table I otherwise.

* Linear: :func:`pinmm.linear.frequency_response` over 1000 speeds in [0.05, 1] m/s,
  linearisation included; best of 5 repetitions (wall time).
* Time domain: :func:`pinmm.simulate.simulate` (its default error-controlled integrator,
  rtol 1e-9, atol 1e-12, sampling dt = 0.005 s) at the 20 speeds 0.05, 0.10, ..., 1.00 m/s, from y = psi = 0. The amplitude
  (half peak-to-peak, parabola-refined extremes, :func:`pinmm.studies.amplitude`) is taken
  over a window of whole road periods lasting at least 3 s (one period, 6 s, at 0.05 m/s),
  after a settling time of 6 s (the slowest mode decays as exp(-4.1 t)). The 20 runs go to a
  ProcessPoolExecutor of 2 workers; the serial cost is the sum of the per-run wall times
  (their CPU time is reported too: wall times grow when other jobs share the CPUs).
* Target: the linear sweep of 1000 speeds, linearisation included, takes less than
  ``LINEAR_TARGET_S`` = 0.5 s (best of 5). The benchmark checks it, prints PASS / FAIL,
  records it in the JSON (``linear_target``) and exits with status 1 when it is missed. (The
  test suite asserts no wall-clock time; this is where the speed target lives.)
* Accuracy: for U0 = 0.03 m (the paper's road) and U0 = 1e-4 m (a small road), per output,
  over the 20 speeds: the absolute difference time - linear (in the output's unit: m, rad,
  N m, N) and the relative difference (time - linear) / linear. Where the linear amplitude is
  nearly zero (e.g. tau2 near v = 0.2 m/s) the relative difference is meaningless, so the
  headline relative figure excludes the speeds where the linear amplitude is below
  ``SMALL_FRACTION`` = 1 % of that output's largest amplitude over the 1000-speed linear
  sweep; the raw relative and absolute differences at every speed are kept in the JSON
  (``rel_diff``, ``abs_diff``), with the raw maximum (``max_rel_diff``) and the excluded
  speeds. The linear amplitudes at the 20 speeds come from the same linear model
  (linearised with the case's parameters, as frequency_response requires).

All ratios are measured in one run. Prints a table and writes benchmarks/results/
bench_sweep.json (or ``--out FILE``).

Usage: python benchmarks/bench_sweep.py [--out FILE] [--linear-only]

``--linear-only`` skips the time-domain runs (seconds instead of about a minute): only the
1000-speed timing and its target.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

try:
    import pinmm  # noqa: F401 (is pinmm importable?)
except ImportError:  # run from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import pinocchio as pin

from pinmm.studies import amplitude
from pinmm.linear import frequency_response, linearize
from pinmm.params import Params
from pinmm.simulate import simulate
from pinmm.tasks import example_task

OUT = Path(__file__).resolve().parent / "results" / "bench_sweep.json"
TASK = example_task(1)
LINEAR_SPEEDS = np.linspace(0.05, 1.0, 1000)
TIME_SPEEDS = np.round(np.linspace(0.05, 1.0, 20), 12)
OUTPUTS = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2")
SETTLE = 6.0      # [s]
MIN_WINDOW = 3.0  # [s]
DT = 0.005        # [s]
WORKERS = 2
#: Speed target: the 1000-speed linear sweep, linearisation included [s].
LINEAR_TARGET_S = 0.5
#: Relative differences are reported only where the linear amplitude is at least this
#: fraction of the output's largest linear amplitude over the 1000 speeds.
SMALL_FRACTION = 0.01
UNITS = {"y": "m", "psi": "rad", "theta1": "rad", "theta2": "rad", "tau1": "N m",
         "tau2": "N m", "N1": "N", "N2": "N"}


def _series(r, name):
    return {"y": r.y, "psi": r.psi, "theta1": r.theta1, "theta2": r.theta2, "tau1": r.tau1,
            "tau2": r.tau2, "N1": r.wheel_loads[:, 0], "N2": r.wheel_loads[:, 1]}[name]


def _one(job):
    v, U0 = job
    p = Params(U0=U0, v=v, v_f=v)
    period = p.wavelength / v
    window = period * math.ceil(MIN_WINDOW / period - 1e-9)
    # t_end on the sampling grid (simulate flags a run whose last sample falls short of
    # t_end by more than dt / 2 as "incomplete")
    t_end = DT * math.ceil((SETTLE + window) / DT - 1e-9)
    start, cpu = time.perf_counter(), time.process_time()
    r = simulate(TASK.with_speed(v), p, t_end=t_end, dt=DT)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    if not r.finished or r.t[-1] - r.t[0] < window:
        return (v, U0, {k: math.nan for k in OUTPUTS}, wall, f"{r.status}: {r.message}", window,
                cpu)
    return (v, U0, {k: amplitude(_series(r, k), r.t, window) for k in OUTPUTS}, wall, r.status,
            window, cpu)


def _integrator() -> str:
    """The integrator simulate() uses by default (recorded in the JSON)."""
    import inspect
    par = inspect.signature(simulate).parameters.get("integrator")
    return str(par.default) if par is not None else "DOP853"


def _linear_timing(params, repeats=5):
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fr = frequency_response(LINEAR_SPEEDS, TASK, params)
        best = min(best, time.perf_counter() - start)
    return fr, best


def _target(lin) -> dict:
    """The 1000-speed target, checked for each case."""
    walls = {f"U0={U0:g}": lin[U0]["wall"] for U0 in lin}
    worst = max(walls.values())
    return {"what": "frequency_response over 1000 speeds, linearisation included, best of 5",
            "target_s": LINEAR_TARGET_S, "measured_s": walls, "worst_s": worst,
            "met": bool(worst < LINEAR_TARGET_S)}


def _print_target(t) -> None:
    verdict = "PASS" if t["met"] else "FAIL"
    print(f"\ntarget: linear sweep of 1000 speeds < {t['target_s']:g} s -> {verdict} "
          f"(worst {t['worst_s'] * 1e3:.2f} ms; "
          + ", ".join(f"{k}: {v * 1e3:.2f} ms" for k, v in t["measured_s"].items()) + ")")


def _accuracy(res, at20, dense) -> dict:
    """Per output: absolute and relative differences time - linear at the 20 speeds, the
    relative maximum over all speeds (raw) and over the speeds whose linear amplitude is at
    least SMALL_FRACTION of the output's largest (dense sweep)."""
    out = {"abs_diff": {}, "rel_diff": {}, "max_abs_diff": {}, "max_abs_diff_at_speed": {},
           "max_rel_diff": {}, "max_rel_diff_at_speed": {}, "max_rel_diff_significant": {},
           "max_rel_diff_significant_at_speed": {}, "small_amplitude_threshold": {},
           "excluded_speeds": {}, "units": {}}
    for k in OUTPUTS:
        lin_a = np.asarray(at20[k], dtype=float)
        time_a = np.array([r[2][k] for r in res], dtype=float)
        diff = time_a - lin_a
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = diff / lin_a
        thr = SMALL_FRACTION * float(np.max(dense[k]))
        keep = lin_a >= thr
        out["units"][k] = UNITS[k]
        out["abs_diff"][k] = diff.tolist()
        out["rel_diff"][k] = rel.tolist()
        out["small_amplitude_threshold"][k] = thr
        out["excluded_speeds"][k] = TIME_SPEEDS[~keep].tolist()
        for key, vals, mask in (("max_abs_diff", np.abs(diff), np.ones_like(keep)),
                                ("max_rel_diff", np.abs(rel), np.ones_like(keep)),
                                ("max_rel_diff_significant", np.abs(rel), keep)):
            v = np.where(mask & np.isfinite(vals), vals, -np.inf)
            if np.all(v == -np.inf):
                out[key][k], out[key + "_at_speed"][k] = math.nan, math.nan
            else:
                i = int(np.argmax(v))
                out[key][k], out[key + "_at_speed"][k] = float(v[i]), float(TIME_SPEEDS[i])
    return out


def _linear_cases() -> dict:
    frequency_response(LINEAR_SPEEDS[:5], TASK)  # import / first-call warm-up
    lin = {}
    for U0 in (0.03, 1e-4):
        p = Params(U0=U0)
        fr, best = _linear_timing(p)
        # frequency_response requires a reused model to match params (v, v_f excepted)
        lm = linearize(TASK, p.replace(v=0.3, v_f=0.3))
        at20 = frequency_response(TIME_SPEEDS, TASK, p, linear_model=lm)
        lin[U0] = {"wall": best, "sweep": fr, "at20": at20}
    return lin


def main(out_path=OUT, linear_only: bool = False) -> dict:
    lin = _linear_cases()
    target = _target(lin)
    if linear_only:
        _print_target(target)
        report = {"linear_target": target, "linear_only": True}
        out_path = Path(out_path)
        out_path.parent.mkdir(parents=True, exist_ok=True)
        out_path.write_text(json.dumps(report, indent=2))
        print(f"\nwrote {out_path}")
        return report
    jobs = [(float(v), U0) for U0 in (0.03, 1e-4) for v in TIME_SPEEDS]
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=WORKERS) as ex:
        results = list(ex.map(_one, jobs))
    pool_wall = time.perf_counter() - start
    report = {"machine": {"python": platform.python_version(), "numpy": np.__version__,
                          "pinocchio": pin.__version__, "cpus": os.cpu_count(),
                          "platform": platform.platform()},
              "setup": {"task": TASK.describe(), "interaction": True, "elbow": 1,
                        "linear_speeds": [float(LINEAR_SPEEDS[0]), float(LINEAR_SPEEDS[-1]),
                                          int(LINEAR_SPEEDS.size)],
                        "time_speeds": TIME_SPEEDS.tolist(), "settle_s": SETTLE,
                        "min_window_s": MIN_WINDOW, "dt_s": DT, "rtol": 1e-9, "atol": 1e-12,
                        "integrator": _integrator(),
                        "workers": WORKERS, "small_fraction": SMALL_FRACTION},
              "linear_target": target,
              "cases": {}}
    print(f"pinmm speed sweep, Example 1 with interaction (elbow +1), {os.cpu_count()} CPUs")
    rows = []
    for U0 in (0.03, 1e-4):
        res = [r for r in results if r[1] == U0]
        serial = sum(r[3] for r in res)
        cpu = sum(r[6] for r in res)
        status = [r[4] for r in res]
        at20 = lin[U0]["at20"].amplitudes
        acc = _accuracy(res, at20, lin[U0]["sweep"].amplitudes)
        case = {
            "U0_m": U0,
            "linear_wall_s_1000_speeds": lin[U0]["wall"],
            "time_wall_s_20_speeds_serial_sum": serial,
            "time_cpu_s_20_speeds": cpu,
            "time_per_speed_s": serial / len(res),
            "linear_per_speed_s": lin[U0]["wall"] / LINEAR_SPEEDS.size,
            "speedup_per_speed": (serial / len(res)) / (lin[U0]["wall"] / LINEAR_SPEEDS.size),
            "speedup_whole_sweep_serial": serial / lin[U0]["wall"],
            "speedup_per_speed_cpu": (cpu / len(res)) / (lin[U0]["wall"] / LINEAR_SPEEDS.size),
            "status": status,
            **acc,
            "time_amplitudes": {k: [r[2][k] for r in res] for k in OUTPUTS},
            "linear_amplitudes_at_time_speeds": {k: at20[k].tolist() for k in OUTPUTS},
            "windows_s": [r[5] for r in res],
        }
        report["cases"][f"U0={U0:g}"] = case
        rows.append(case)
    report["time_pool_wall_s_both_cases"] = pool_wall
    # ------------------------------------------------------------------ table
    print(f"\n{'':34}{'U0 = 0.03 m':>16}{'U0 = 1e-4 m':>16}")
    line = lambda label, key, fmt: print(f"{label:34}" + "".join(  # noqa: E731
        f"{format(c[key], fmt):>16}" for c in rows))
    line("linear, 1000 speeds [s]", "linear_wall_s_1000_speeds", ".4f")
    line("time, 20 speeds, serial sum [s]", "time_wall_s_20_speeds_serial_sum", ".2f")
    line("time, 20 speeds, CPU time [s]", "time_cpu_s_20_speeds", ".2f")
    line("time per speed [s]", "time_per_speed_s", ".3f")
    line("linear per speed [s]", "linear_per_speed_s", ".2e")
    line("speed-up per speed [-]", "speedup_per_speed", ".3g")
    line("speed-up, whole sweeps [-]", "speedup_whole_sweep_serial", ".3g")
    line("speed-up per speed, CPU time [-]", "speedup_per_speed_cpu", ".3g")
    print(f"{'time, both cases, 2-worker pool [s]':34}{pool_wall:>16.2f}")
    print("\ntime - linear over the 20 speeds, per output (@ speed of the max [m/s]):")
    print(f"  max |abs diff| [unit]; max |rel diff| where the linear amplitude >= "
          f"{SMALL_FRACTION:.0%} of its max (raw max over all speeds)")
    for c in rows:
        print(f"  U0 = {c['U0_m']:g} m")
        for k in OUTPUTS:
            excl = c["excluded_speeds"][k]
            note = f"; excluded v = {excl}" if excl else ""
            print(f"    {k:7} {c['max_abs_diff'][k]:10.3e} {UNITS[k]:4} @ "
                  f"{c['max_abs_diff_at_speed'][k]:4.2f}   "
                  f"rel {c['max_rel_diff_significant'][k]:9.2e} @ "
                  f"{c['max_rel_diff_significant_at_speed'][k]:4.2f}   "
                  f"(raw {c['max_rel_diff'][k]:9.2e} @ {c['max_rel_diff_at_speed'][k]:4.2f}"
                  f"{note})")
    bad = [(c["U0_m"], v, s) for c in rows for v, s in zip(TIME_SPEEDS, c["status"])
           if s != "finished"]
    if bad:
        print(f"\nruns that did not finish: {bad}")
    _print_target(target)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(json.dumps(report, indent=2))
    print(f"\nwrote {out_path}")
    return report


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(OUT), help=f"JSON output (default {OUT})")
    ap.add_argument("--linear-only", action="store_true",
                    help="only the 1000-speed linear timing and its target")
    a = ap.parse_args()
    sys.exit(0 if main(a.out, a.linear_only)["linear_target"]["met"] else 1)
