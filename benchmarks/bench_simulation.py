"""Cost and accuracy of the tracking simulation (Example 1, 10 s, with interaction).

In one run:
1. a reference solution (DOP853, rtol 1e-12, atol 1e-14);
2. the exact method at the tolerances that give 1e-8 accuracy (of a ladder of (rtol, atol,
   work_atol), the setting with the fewest RHS evaluations whose max error in y, psi, theta1,
   theta2 against the reference is <= 1e-8), for LSODA and DOP853: wall time (best of 5), RHS
   evaluations, error;
3. the paper's Section V method (0.01 s steps, epsilon = 0.01, and a tight epsilon): error
   against the reference and cost;
4. the whole ``pinmm reproduce`` in a subprocess (skipped with --no-reproduce).
Prints a table and writes JSON. Targets: Example 1 with interaction < 0.1 s; reproduce < 60 s.

    python benchmarks/bench_simulation.py [--json FILE] [--no-reproduce]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT))
import pinmm  # noqa: E402
from _common import write_json  # noqa: E402


def max_error(r, ref) -> float:
    n = min(r.t.size, ref.t.size)
    return float(max(np.max(np.abs(getattr(r, k)[:n] - getattr(ref, k)[:n]))
                     for k in ("y", "psi", "theta1", "theta2")))


def timed(fn, repeats=3, runs=None):
    """Best wall time [s] of ``repeats`` calls and the last result; the individual times are
    appended to ``runs`` when given."""
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        best = min(best, dt)
        if runs is not None:
            runs.append(dt)
    return best, out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "bench_simulation.json"))
    ap.add_argument("--no-reproduce", action="store_true")
    args = ap.parse_args(argv)
    task = pinmm.example_task(1)
    ref = pinmm.simulate(task, rtol=1e-12, atol=1e-14, integrator="DOP853")
    out = {"reference": {"integrator": "DOP853", "rtol": 1e-12, "atol": 1e-14,
                         "nfev": ref.nfev}, "exact": {}, "paper": {}}
    # (rtol, atol on the vehicle state, atol on the work integrals [J]); for each integrator the
    # cheapest setting (fewest RHS evaluations) whose error against the reference is <= 1e-8
    ladder = [(r, a, w) for r in (1e-6, 3e-7, 1e-7, 5e-8, 3e-8, 2e-8, 1e-8, 1e-9)
              for a in (1e-9, 1e-10, 1e-11) for w in (None, 1e-8)]
    out["ladder"] = []
    for integ in ("LSODA", "DOP853"):
        best = None
        for rtol, atol, watol in ladder:
            r = pinmm.simulate(task, rtol=rtol, atol=atol, work_atol=watol, integrator=integ)
            err = max_error(r, ref)
            out["ladder"].append({"integrator": integ, "rtol": rtol, "atol": atol,
                                  "work_atol": watol, "nfev": r.nfev, "max_error": err})
            if err <= 1e-8 and (best is None or r.nfev < best[3]):
                best = (rtol, atol, watol, r.nfev, err)
        rtol, atol, watol, _, err = best
        runs = []
        wall, r = timed(lambda: pinmm.simulate(task, rtol=rtol, atol=atol, work_atol=watol,
                                               integrator=integ), repeats=9, runs=runs)
        out["exact"][integ] = {"rtol": rtol, "atol": atol, "work_atol": watol, "wall_s": wall,
                               "wall_median_s": float(np.median(runs)), "wall_runs_s": runs,
                               "integration_s": r.wall_time, "nfev": r.nfev, "max_error": err,
                               "max_ee_error_m": float(np.max(r.ee_error))}
    default_wall, rd = timed(lambda: pinmm.simulate(task))
    out["exact"]["default (LSODA, rtol 1e-9, atol 1e-12)"] = {
        "wall_s": default_wall, "integration_s": rd.wall_time, "nfev": rd.nfev,
        "max_error": max_error(rd, ref)}
    for eps in (0.01, 1e-9):
        wall, r = timed(lambda: pinmm.simulate(task, method="paper", epsilon=eps), repeats=1)
        out["paper"][f"epsilon={eps:g}"] = {"dt": 0.01, "wall_s": wall,
                                            "max_error": max_error(r, ref),
                                            "max_ee_error_m": float(np.max(r.ee_error)),
                                            "nonconverged_steps": r.extra["nonconverged_steps"]}
    best = min(v["wall_s"] for k, v in out["exact"].items() if not k.startswith("default"))
    out["target_example1_s"] = 0.1
    out["example1_best_wall_s"] = best
    out["example1_target_met"] = best < 0.1
    out["example1_median_wall_s"] = min(v["wall_median_s"] for k, v in out["exact"].items()
                                        if "wall_median_s" in v)
    for k, v in out["paper"].items():
        v["wall_over_best_exact"] = v["wall_s"] / best
    if not args.no_reproduce:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "pinmm", "reproduce", "--out", tmp,
                                   "--quiet"], capture_output=True, text=True,
                                  env={**os.environ, "PYTHONPATH": str(ROOT)})
            wall = time.perf_counter() - t0
        out["reproduce"] = {"wall_s": wall, "returncode": proc.returncode, "target_s": 60,
                            "target_met": proc.returncode == 0 and wall < 60,
                            "over_example1": wall / best}
        if proc.returncode:
            out["reproduce"]["stderr_tail"] = proc.stderr[-2000:]
    out["cpus"] = os.cpu_count()
    out["load_average_1min"] = os.getloadavg()[0]
    print(f"{'run':44s} {'wall [s]':>9s} {'nfev':>6s} {'max err':>9s}")
    for k, v in out["exact"].items():
        print(f"{'exact ' + k:44s} {v['wall_s']:9.4f} {v['nfev']:6d} {v['max_error']:9.1e}")
    for k, v in out["paper"].items():
        print(f"{'paper ' + k:44s} {v['wall_s']:9.4f} {'':6s} {v['max_error']:9.1e}")
    if "reproduce" in out:
        print(f"{'pinmm reproduce':44s} {out['reproduce']['wall_s']:9.2f}  "
              f"(returncode {out['reproduce']['returncode']})")
    print(f"Example 1 target (< 0.1 s): {'met' if out['example1_target_met'] else 'NOT met'} "
          f"(best of 9 {best:.4f} s, median {out['example1_median_wall_s']:.4f} s); load "
          f"average {out['load_average_1min']:.2f}")
    write_json(out, args.json)
    return out


if __name__ == "__main__":
    main()
