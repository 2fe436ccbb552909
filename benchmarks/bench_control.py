"""Cost of the arm under a controller (forward dynamics) against the servo run.

In one run, side by side (best of --repeats, interleaved so that machine load hits both):
1. a 10 s Example 1 run with interaction: the servo formulation (``pinmm.simulate``) and the
   forward-dynamics formulation under each built-in controller (``run_forward``, its default
   integrator, rtol 1e-9, atol 1e-12, the servo run's defaults): wall time, RHS evaluations,
   ratio to the servo run (best against best, and the median of the back-to-back ratios of
   the rounds; target: within 2x), and the end-effector error;
2. the cost of one right-hand-side call (servo, forward under each controller) against raw
   ``pin.aba`` and ``pin.rnea`` calls on the same model.
Prints a table and writes JSON.

    python benchmarks/bench_control.py [--json FILE] [--repeats N]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
import timeit
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT))
import pinmm  # noqa: E402
from _common import write_json  # noqa: E402
from pinmm.control import ComputedTorque, PDGravity  # noqa: E402
from pinmm.formulations.forward import ForwardProblem  # noqa: E402
from pinmm.simulate import run_forward  # noqa: E402
from pinmm.formulations.servo import ServoProblem  # noqa: E402

CONTROLLERS = {
    "computed torque, coupled (kp 100, kd 20)": ComputedTorque(100.0, 20.0),
    "computed torque, coupled (kp 1600, kd 80)": ComputedTorque(1600.0, 80.0),
    "computed torque, kinematic (kp 400, kd 40)": ComputedTorque(400.0, 40.0, "kinematic"),
    "PD + gravity (kp 500, kd 50)": PDGravity(500.0, 50.0),
}


def per_call(fns: dict, number=2000, rounds=7) -> dict:
    """Best time of one call of each function [us], the functions timed in turn in each of
    ``rounds`` rounds (so that machine load hits them alike)."""
    best = {k: np.inf for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            n = number * 10 if k.startswith("pin.") else number
            best[k] = min(best[k], timeit.timeit(fn, number=n) / n * 1e6)
    return best


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "bench_control.json"))
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    mm = pinmm.MobileManipulator()
    task = pinmm.example_task(1).resolved(mm.params)
    grid = np.arange(1001) * 0.01

    runs = {"servo": lambda: pinmm.simulate(task, t_end=10.0, model=mm, progress=False)}
    for name, ctrl in CONTROLLERS.items():
        runs[name] = (lambda c: lambda: run_forward(mm, task, c, t_grid=grid))(ctrl)
    best = {k: np.inf for k in runs}
    rounds = {k: [] for k in runs}
    last = {}
    for _ in range(args.repeats):  # interleaved
        for k, fn in runs.items():
            t0 = time.perf_counter()
            last[k] = fn()
            rounds[k].append(time.perf_counter() - t0)
            best[k] = min(best[k], rounds[k][-1])
    servo = last["servo"]
    # the ratio in each round (servo and controller timed back to back), then the median:
    # robust to load that changes between rounds
    median_ratio = {k: float(np.median(np.array(rounds[k]) / np.array(rounds["servo"])))
                    for k in runs}

    # one RHS call
    s_servo = np.array([0.004, 0.01, 0.02, -0.03, 0.0, 0.0, 0.0])
    sp = ServoProblem(mm, task)
    sp.set_reference(0.0, np.zeros(7))
    fns = {"servo RHS": lambda: sp.rhs(1.0, s_servo)}
    for name, ctrl in CONTROLLERS.items():
        fp = ForwardProblem(mm, task, ctrl)
        s = fp.initial_state(s_servo[:4])
        fns[f"forward RHS, {name}"] = lambda fp=fp, s=s: fp.rhs(1.0, s)
    fp0 = ForwardProblem(mm, task, lambda t, st: (0.0, 0.0))
    s0 = fp0.initial_state(s_servo[:4])
    fns["forward RHS, zero torques (no controller cost)"] = lambda: fp0.rhs(1.0, s0)
    m, d = mm.model, mm.model.createData()
    q = np.array([0.3, 0.004, 0.01, 0.4, 1.2])
    v = np.array([0.3, 0.02, -0.03, 0.1, 0.2])
    tau = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    fns["pin.aba"] = lambda: pin.aba(m, d, q, v, tau)
    fns["pin.rnea"] = lambda: pin.rnea(m, d, q, v, tau)
    fns["pin.computeMinverse"] = lambda: pin.computeMinverse(m, d, q)
    calls = per_call(fns)

    print(f"10 s Example 1 run with interaction, best of {args.repeats} (default integrator, "
          "rtol 1e-9, atol 1e-12, 1001 samples); ratio = best / best of the servo run, median = median "
          "over the rounds of the back-to-back ratio")
    print(f"{'formulation':46s} {'wall [s]':>9s} {'ratio':>6s} {'median':>6s} "
          f"{'RHS calls':>9s} {'max |e| [m]':>12s}")
    rows = []
    for k in runs:
        r = last[k]
        err = float(np.max(r.ee_error))
        ratio = best[k] / best["servo"]
        rows.append({"formulation": k, "wall_s": best[k], "ratio_to_servo": ratio,
                     "median_round_ratio": median_ratio[k], "nfev": int(r.nfev),
                     "max_ee_error_m": err, "status": r.status})
        print(f"{k:46s} {best[k]:9.4f} {ratio:6.2f} {median_ratio[k]:6.2f} {r.nfev:9d} "
              f"{err:12.3g}")
    print("\none right-hand-side call [us]")
    for k, us in calls.items():
        print(f"{k:62s} {us:8.2f}  ({us / calls['pin.aba']:5.1f} x pin.aba)")
    out = {"benchmark": "bench_control", "python": platform.python_version(),
           "pinocchio": pin.__version__, "machine": platform.machine(),
           "repeats": args.repeats, "runs": rows, "per_call_us": calls,
           "servo_status": servo.status, "target_ratio": 2.0,
           "max_ratio": max(r["ratio_to_servo"] for r in rows),
           "max_median_ratio": max(r["median_round_ratio"] for r in rows)}
    write_json(out, args.json)
    return out


if __name__ == "__main__":
    main()
