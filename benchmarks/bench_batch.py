"""Batched simulation against the single-run path: Example 1 speed sweep.

Example 1 (Y = 1.2 m, alpha = 0), with interaction, elbow +1, v_f = v, Table I otherwise,
unilateral contact (the default), 15 s sampled every dt = 0.01 s, at ``--runs`` speeds evenly
spaced over [0.05, 1] m/s (default 1000).

* Serial: :func:`pinmm.simulate` (LSODA, rtol 1e-9, atol 1e-12) run by run, in this process.
  ``--serial-runs N`` times only N of the runs, evenly spread over the speeds, and
  extrapolates the serial cost to all runs (stated in the table and the JSON).
* Batched: :func:`pinmm.studies.batch.run_batch` on all runs (one call, results in job order).
* Both wall time and process CPU time are recorded: the machine is shared, and wall times grow
  when other jobs take the CPUs (CPU time is the steadier measure of the work done).
* Target: batched at least ``TARGET_SPEEDUP`` = 10 times faster than serial (wall time); the
  table prints PASS / FAIL and the JSON records it (the test suite asserts no timing).
* Accuracy: for every serially simulated run, the largest |batched - single| over the samples
  relative to the single run's range, over the signals (states, accelerations, torques,
  traction, interaction forces, suspension forces, wheel loads, energy, work, servo margin).

Prints a table and writes benchmarks/results/bench_batch.json (or ``--out FILE``).

Usage: python benchmarks/bench_batch.py [--runs N] [--serial-runs N] [--t-end T] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

try:
    import pinmm  # noqa: F401 (is pinmm importable?)
except ImportError:  # run from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import pinocchio as pin

from _common import write_json
from pinmm import Params, StraightLine, simulate
from pinmm.studies.batch import run_batch

TARGET_SPEEDUP = 10.0
SIGNALS = ("q", "qd", "qdd", "tau1", "tau2", "traction", "fx", "fy", "suspension_forces",
           "wheel_loads", "energy", "work", "servo.margin")


def _get(result, name):
    """The array ``name`` of ``result`` ("record.field": None without the record)."""
    record, _, field = name.rpartition(".")
    owner = getattr(result, record) if record else result
    return None if owner is None else getattr(owner, field)


def _agreement(a, b) -> float:
    worst = 0.0
    for name in SIGNALS:
        x, y = _get(a, name), _get(b, name)
        if y is None:
            continue
        rng = np.ptp(y, axis=0)
        rng = np.where(rng > 1e-9, rng, 1.0)
        worst = max(worst, float(np.max(np.max(np.abs(x - y), axis=0) / rng)))
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--serial-runs", type=int, default=None,
                    help="time only this many serial runs and extrapolate (default: all)")
    ap.add_argument("--t-end", type=float, default=15.0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_batch.json"))
    args = ap.parse_args(argv)
    n = args.runs
    speeds = np.linspace(0.05, 1.0, n)
    task = StraightLine(0.0, 1.2, name="Example 1")
    jobs = [dict(task=task, params=Params(v=float(v), v_f=float(v)), t_end=args.t_end)
            for v in speeds]
    n_serial = n if args.serial_runs is None else max(1, min(n, args.serial_runs))
    serial_idx = np.unique(np.round(np.linspace(0, n - 1, n_serial)).astype(int))
    n_serial = serial_idx.size

    load_start = os.getloadavg()[0]
    print(f"Example 1, {n} runs of {args.t_end:g} s (v = v_f in [0.05, 1] m/s), dt = 0.01 s; "
          f"{os.cpu_count()} CPUs, load average {load_start:.2f} at the start")
    # serial: the single-run path
    serial = {}
    w0, c0 = time.perf_counter(), time.process_time()
    for i in serial_idx:
        serial[int(i)] = simulate(progress=False, **jobs[i])
    serial_wall = time.perf_counter() - w0
    serial_cpu = time.process_time() - c0
    scale = n / n_serial
    # batched
    w0, c0 = time.perf_counter(), time.process_time()
    results = run_batch(jobs)
    batch_wall = time.perf_counter() - w0
    batch_cpu = time.process_time() - c0
    load_end = os.getloadavg()[0]

    batched = [r for r in results if r.integrator.startswith("ABM")]
    statuses = sorted({r.status for r in results})
    agree = [_agreement(results[i], serial[i]) for i in serial]
    serial_total = serial_wall * scale
    serial_cpu_total = serial_cpu * scale
    speedup = serial_total / batch_wall
    speedup_cpu = serial_cpu_total / batch_cpu
    ok = speedup >= TARGET_SPEEDUP

    est = "" if n_serial == n else f" (timed {n_serial}, x{scale:.3g})"
    rows = [("serial (pinmm.simulate)" + est, serial_total, serial_cpu_total),
            ("batched (run_batch)", batch_wall, batch_cpu)]
    print(f"\n{'path':<44} {'wall [s]':>9} {'cpu [s]':>9} {'runs/s':>8} {'ms/run':>8} "
          f"{'cpu ms/run':>10}")
    for name, wall, cpu in rows:
        print(f"{name:<44} {wall:9.2f} {cpu:9.2f} {n / wall:8.2f} {1e3 * wall / n:8.2f} "
              f"{1e3 * cpu / n:10.2f}")
    print(f"\nspeed-up (wall) {speedup:.2f}x, (cpu) {speedup_cpu:.2f}x; target >= "
          f"{TARGET_SPEEDUP:g}x (wall): {'PASS' if ok else 'FAIL'}")
    print(f"batched runs: {len(batched)} of {n} (the others through pinmm.simulate); "
          f"statuses {statuses}; integrator {batched[0].integrator if batched else '-'}")
    print(f"agreement with the single path on {len(agree)} runs: max |diff| / range = "
          f"{max(agree):.2e} (median {np.median(agree):.2e})")
    print(f"mean nfev per run: batched {np.mean([r.nfev for r in batched]):.0f}, single "
          f"{np.mean([r.nfev for r in serial.values()]):.0f}; load average at the end "
          f"{load_end:.2f}")

    out = {
        "benchmark": "bench_batch",
        "case": f"Example 1, interaction, v = v_f in [0.05, 1] m/s, t_end = {args.t_end} s, "
                "dt = 0.01 s, unilateral contact",
        "runs": n, "serial_runs_timed": n_serial, "serial_extrapolation_factor": scale,
        "serial_wall_s": serial_total, "serial_cpu_s": serial_cpu_total,
        "batch_wall_s": batch_wall, "batch_cpu_s": batch_cpu,
        "serial_runs_per_s": n / serial_total, "batch_runs_per_s": n / batch_wall,
        "serial_ms_per_run": 1e3 * serial_total / n, "batch_ms_per_run": 1e3 * batch_wall / n,
        "speedup_wall": speedup, "speedup_cpu": speedup_cpu,
        "target_speedup": TARGET_SPEEDUP, "target_met": bool(ok),
        "batched_runs": len(batched), "statuses": statuses,
        "integrator": batched[0].integrator if batched else None,
        "max_rel_diff": max(agree), "median_rel_diff": float(np.median(agree)),
        "nfev_batched_mean": float(np.mean([r.nfev for r in batched])) if batched else None,
        "nfev_single_mean": float(np.mean([r.nfev for r in serial.values()])),
        "load_average_start_end": [load_start, load_end],
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "numpy": np.__version__, "pinocchio": pin.__version__},
    }
    write_json(out, args.out)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
