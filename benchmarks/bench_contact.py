"""Cost of unilateral contact, of the random response and of the lift-off map.

Measures, in one run:
- Example 1 at v = 0.7 m/s, U0 = 0.07 m (the rear wheel is airborne about 30 % of the time),
  8 s: the unilateral run (located lift-offs and touchdowns, restarts) against the bilateral
  run, interleaved, best and median of N. Target: within 3x.
- ``pinmm.linear.random_response`` for 1000 speeds on ISO 8608 class C. Target: < 0.5 s.
- ``pinmm.studies.liftoff.lift_off_map`` with the time-domain bisection for 20 speeds
  0.05-1.5 m/s, with and without interaction, on the default 2-worker process pool. Target:
  < 30 s on this 2-core machine.

    python benchmarks/bench_contact.py [--repeats 5] [--json benchmarks/results/bench_contact.json]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import pinmm  # noqa: E402
from _common import write_json  # noqa: E402
from pinmm.linear import random_response  # noqa: E402
from pinmm.road import ISO8608Road  # noqa: E402
from pinmm.studies.liftoff import lift_off_map  # noqa: E402

P = pinmm.Params(v=0.7, v_f=0.7, U0=0.07)


def contact_cost(repeats: int) -> dict:
    task = pinmm.example_task(1)
    times = {"unilateral": [], "bilateral": []}
    runs = {}
    for _ in range(repeats):
        for contact in times:
            t0 = time.perf_counter()
            runs[contact] = pinmm.simulate(task, P, t_end=8.0, contact=contact, progress=False)
            times[contact].append(time.perf_counter() - t0)
    u, b = runs["unilateral"], runs["bilateral"]
    best = {k: min(v) for k, v in times.items()}
    return {
        "case": "Example 1, v = 0.7 m/s, U0 = 0.07 m, 8 s",
        "best_s": best, "median_s": {k: float(np.median(v)) for k, v in times.items()},
        "ratio_best": best["unilateral"] / best["bilateral"],
        "nfev": {"unilateral": u.nfev, "bilateral": b.nfev},
        "contact_events": len(u.contact.events),
        "airborne_fraction_rear": float(u.contact.airborne_time[0] / u.t[-1]),
        "bilateral_min_load_N": float(np.min(b.wheel_loads)),
        "target_ratio": 3.0,
    }


def random_cost(repeats: int) -> dict:
    speeds = np.linspace(0.05, 1.5, 1000)
    road = ISO8608Road("C")
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        rr = random_response(speeds, road=road)
        best = min(best, time.perf_counter() - t0)
    return {"speeds": 1000, "best_s": best, "target_s": 0.5,
            "rms_y_max_m": float(np.max(rr.rms["y"])),
            "lift_off_probability_max": float(np.max(rr.lift_off_probability))}


def map_cost() -> dict:
    speeds = np.linspace(0.05, 1.5, 20)
    out = {}
    t0 = time.perf_counter()
    for inter in (True, False):
        m = lift_off_map(speeds, interaction=inter, method="time")
        out["with" if inter else "without"] = {
            "runs": m.runs, "found": int(np.sum(np.isfinite(m.U0))),
            "U0_min_m": float(np.nanmin(m.U0))}
    out["wall_s"] = time.perf_counter() - t0
    out["target_s"] = 30.0
    out["workers"] = os.cpu_count()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=str(Path(__file__).parent / "results" / "bench_contact.json"))
    args = ap.parse_args(argv)
    c = contact_cost(args.repeats)
    print(f"unilateral vs bilateral ({c['case']}): {c['best_s']['unilateral']:.3f} s vs "
          f"{c['best_s']['bilateral']:.3f} s best of {args.repeats}: ratio {c['ratio_best']:.2f} "
          f"(target <= 3); {c['contact_events']} events, rear airborne "
          f"{100 * c['airborne_fraction_rear']:.0f} % of the time")
    r = random_cost(args.repeats)
    print(f"random_response, 1000 speeds: {r['best_s'] * 1e3:.1f} ms (target < 500 ms)")
    m = map_cost()
    print(f"lift-off map, time domain, 20 speeds x 2: {m['wall_s']:.1f} s on {m['workers']} "
          f"cores (target < 30 s); runs {m['with']['runs']} + {m['without']['runs']}")
    write_json({"contact": c, "random_response": r, "lift_off_map": m}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
