"""Speed sweep: linear frequency response (1000 speeds) against time-domain simulation (20).

Example 1 (Y = 1.2 m, alpha = 0), with interaction, elbow +1, v_f = v, Table I otherwise.

* Linear: :func:`pinmm.linear.frequency_response` over 1000 speeds in [0.05, 1] m/s,
  linearisation included; best of 5 repetitions (wall time).
* Time domain: :func:`pinmm.simulate.simulate` (its default error-controlled integrator,
  rtol 1e-9, atol 1e-12, sampling dt = 0.005 s) at the 20 speeds 0.05, 0.10, ..., 1.00 m/s, from y = psi = 0. The amplitude
  (half peak-to-peak, parabola-refined extremes, :func:`pinmm.analysis.amplitude`) is taken
  over a window of whole road periods lasting at least 3 s (one period, 6 s, at 0.05 m/s),
  after a settling time of 6 s (the slowest mode decays as exp(-4.1 t)). The 20 runs go to a
  ProcessPoolExecutor of 2 workers; the serial cost is the sum of the per-run wall times
  (their CPU time is reported too: wall times grow when other jobs share the CPUs).
* Accuracy: for U0 = 0.03 m (the paper's road) and U0 = 1e-4 m (a small road), the largest
  relative difference (time - linear) / linear over the 20 speeds, per output; the linear
  amplitudes at the 20 speeds come from the same linear model.

All ratios are measured in one run. Prints a table and writes benchmarks/results/
bench_sweep.json.

Usage: python benchmarks/bench_sweep.py
"""

from __future__ import annotations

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
    import pinmm
except ImportError:  # run from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import pinocchio as pin

from pinmm.analysis import amplitude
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


def main() -> dict:
    frequency_response(LINEAR_SPEEDS[:5], TASK)  # import / first-call warm-up
    lin = {}
    for U0 in (0.03, 1e-4):
        p = Params(U0=U0)
        fr, best = _linear_timing(p)
        lm = linearize(TASK, Params(v=0.3, v_f=0.3))
        at20 = frequency_response(TIME_SPEEDS, TASK, p, linear_model=lm)
        lin[U0] = {"wall": best, "sweep": fr, "at20": at20}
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
                        "workers": WORKERS},
              "cases": {}}
    print(f"pinmm speed sweep, Example 1 with interaction (elbow +1), {os.cpu_count()} CPUs")
    rows = []
    for U0 in (0.03, 1e-4):
        res = [r for r in results if r[1] == U0]
        serial = sum(r[3] for r in res)
        cpu = sum(r[6] for r in res)
        status = [r[4] for r in res]
        at20 = lin[U0]["at20"].amplitudes
        rel = {k: np.array([(r[2][k] - at20[k][i]) / at20[k][i] for i, r in enumerate(res)])
               for k in OUTPUTS}
        worst = {k: (float(np.nanmax(np.abs(rel[k]))),
                     float(TIME_SPEEDS[int(np.nanargmax(np.abs(rel[k])))])) for k in OUTPUTS}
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
            "max_rel_diff": {k: worst[k][0] for k in OUTPUTS},
            "max_rel_diff_at_speed": {k: worst[k][1] for k in OUTPUTS},
            "rel_diff": {k: rel[k].tolist() for k in OUTPUTS},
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
    print("\nmax |time - linear| / linear over the 20 speeds (speed of the max in m/s)")
    for k in OUTPUTS:
        print(f"  {k:8}" + "".join(f"{c['max_rel_diff'][k]:>12.2e} @ {c['max_rel_diff_at_speed'][k]:4.2f}"
                                   for c in rows))
    bad = [(c["U0_m"], v, s) for c in rows for v, s in zip(TIME_SPEEDS, c["status"])
           if s != "finished"]
    if bad:
        print(f"\nruns that did not finish: {bad}")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(report, indent=2))
    print(f"\nwrote {OUT}")
    return report


if __name__ == "__main__":
    main()
