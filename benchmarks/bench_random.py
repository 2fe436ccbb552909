"""Random-road response: pinmm.linear.random_response over 1000 speeds, accuracy, validation.

Example 1 (Y = 1.2 m, alpha = 0), with interaction, elbow +1, v_f = v, Table I otherwise.

* Timing: :func:`pinmm.linear.random_response` for 1000 speeds in [0.05, 1] m/s on the
  default ISO 8608 road (class C, band 0.05-10 cycles/m), linearisation included; the first
  (cold) call and the best of 5 repetitions (wall time). Target: best < ``TARGET_S`` = 0.5 s;
  the script prints PASS / FAIL, records it (``target``) and exits with status 1 when it is
  missed (the test suite asserts no wall-clock time).
* Quadrature: the automatic node count, and the largest relative change of any RMS (y, psi,
  theta1, theta2, tau1, tau2, N1, N2, f) when the nodes are doubled and quadrupled.
* Classes: RMS of y [m], psi [rad], tau1 [N m], N1 [N] and the probability that a wheel is
  unloaded at 0.3, 0.6 and 1.0 m/s for the classes A-H (lift-off probabilities from the
  linear, bilateral-contact model: meaningful while small).
* ``--time-domain``: one pinmm.simulate run per case (classes A-C, see
  tests/test_random_response.py: band 0.475-10.475 cycles/m, 200 harmonics, a window of one
  repeat length after 6 s of settling), its RMS against random_response (ensemble and the
  realisation's lines), relative differences.

Prints tables and writes benchmarks/results/bench_random.json (or ``--out FILE``).

Usage: python benchmarks/bench_random.py [--out FILE] [--time-domain]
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
    import pinmm  # noqa: F401
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_json  # noqa: E402

from pinmm.linear import random_response  # noqa: E402
from pinmm.params import Params  # noqa: E402
from pinmm.road import ISO8608_CLASSES, ISO8608Road  # noqa: E402
from pinmm.simulate import simulate  # noqa: E402
from pinmm.tasks import example_task  # noqa: E402

OUT = Path(__file__).resolve().parent / "results" / "bench_random.json"
SPEEDS = np.linspace(0.05, 1.0, 1000)
TARGET_S = 0.5
REPEATS = 5
OUTPUTS = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2", "f")
CLASS_SPEEDS = (0.3, 0.6, 1.0)
TD_CASES = (("A", 3, 0.5, True), ("B", 1, 1.0, True), ("C", 2, 0.5, True),
            ("C", 5, 1.0, False))
TD_OUTPUTS = ("y", "psi", "theta1", "tau1", "N1", "f")


def _timing() -> dict:
    t = time.perf_counter()
    first = random_response(SPEEDS)
    cold = time.perf_counter() - t
    walls = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        random_response(SPEEDS)
        walls.append(time.perf_counter() - t)
    best = min(walls)
    return {"speeds": SPEEDS.size, "n_points": first.n_points, "cold_s": cold,
            "walls_s": walls, "best_s": best, "per_speed_us": best / SPEEDS.size * 1e6,
            "target_s": TARGET_S, "met": best < TARGET_S}


def _convergence() -> dict:
    base = random_response(SPEEDS)
    out = {"n_points": base.n_points}
    for factor in (2, 4):
        r = random_response(SPEEDS, n_points=factor * base.n_points)
        out[f"max_rel_change_x{factor}"] = max(
            float(np.max(np.abs(r.rms[k] / base.rms[k] - 1))) for k in OUTPUTS)
    return out


def _classes() -> dict:
    rows = {}
    for cls in ISO8608_CLASSES:
        r = random_response(CLASS_SPEEDS, road=ISO8608Road(cls))
        rows[cls] = {"speeds": list(CLASS_SPEEDS),
                     **{k: r.rms[k].tolist() for k in ("y", "psi", "tau1", "N1")},
                     "lift_off_probability": r.lift_off_probability.tolist(),
                     "lift_off_rate_per_s": r.lift_off_rate.sum(axis=1).tolist()}
    return rows


def _time_domain() -> list:
    rows = []
    for cls, seed, v, inter in TD_CASES:
        road = ISO8608Road(cls, seed=seed, n_min=0.475, n_max=10.475, n_harmonics=200)
        p = Params(v=v, v_f=v)
        window = road.repeat_length / v
        t = time.perf_counter()
        run = simulate(example_task(1), params=p, road=road, t_end=6.0 + window, dt=0.005,
                       interaction=inter, progress=False)
        wall = time.perf_counter() - t
        keep = (run.t >= 6.0 - 1e-9) & (run.t < 6.0 + window - 1e-9)
        sig = {"y": run.q[keep, 1], "psi": run.q[keep, 2], "theta1": run.q[keep, 3],
               "tau1": run.tau1[keep], "N1": run.wheel_loads[keep, 0],
               "f": run.traction[keep]}
        ens = random_response([v], road=road, params=p, interaction=inter)
        lin = random_response([v], road=road, params=p, interaction=inter,
                              spectrum="harmonics")
        row = {"class": cls, "seed": seed, "v": v, "interaction": inter, "wall_s": wall,
               "window_s": window, "min_wheel_load_N": float(run.wheel_loads.min()),
               "status": run.status}
        for k in TD_OUTPUTS:
            s = float(np.std(sig[k]))
            row[k] = {"sim": s, "ensemble": float(ens.rms[k][0]),
                      "lines": float(lin.rms[k][0]),
                      "rel_ensemble": s / float(ens.rms[k][0]) - 1,
                      "rel_lines": s / float(lin.rms[k][0]) - 1}
        rows.append(row)
    return rows


def main(out_path=OUT, time_domain: bool = False) -> dict:
    report = {"machine": {"python": platform.python_version(), "numpy": np.__version__,
                          "pinocchio": pin.__version__, "cpus": os.cpu_count(),
                          "platform": platform.platform()},
              "setup": {"task": "Example 1 (Y = 1.2 m), interaction, elbow +1, v_f = v",
                        "road": ISO8608Road().describe(),
                        "speeds": [float(SPEEDS[0]), float(SPEEDS[-1]), SPEEDS.size]}}
    tm = _timing()
    report["target"] = tm
    print(f"random_response, {tm['speeds']} speeds, {tm['n_points']} nodes: cold "
          f"{tm['cold_s']:.3f} s, best of {REPEATS} {tm['best_s']:.3f} s "
          f"({tm['per_speed_us']:.0f} us/speed); target < {TARGET_S} s: "
          f"{'PASS' if tm['met'] else 'FAIL'}")
    cv = _convergence()
    report["convergence"] = cv
    print(f"quadrature: {cv['n_points']} nodes; max relative RMS change x2 nodes "
          f"{cv['max_rel_change_x2']:.1e}, x4 {cv['max_rel_change_x4']:.1e}")
    cl = _classes()
    report["classes"] = cl
    print("\nclass  v [m/s]  rms y [m]   rms psi [rad]  rms tau1 [N m]  rms N1 [N]  "
          "P(unloaded)  lift-offs [1/s]")
    for cls, row in cl.items():
        for i, v in enumerate(row["speeds"]):
            print(f"  {cls}    {v:4.2f}    {row['y'][i]:.3e}   {row['psi'][i]:.3e}      "
                  f"{row['tau1'][i]:.3e}      {row['N1'][i]:.3e}   "
                  f"{row['lift_off_probability'][i]:.2e}     "
                  f"{row['lift_off_rate_per_s'][i]:.2e}")
    if time_domain:
        td = _time_domain()
        report["time_domain"] = td
        print("\ntime domain (sim RMS / random_response - 1): ensemble | realisation's lines")
        for row in td:
            cells = "  ".join(f"{k} {row[k]['rel_ensemble']:+.1e}|{row[k]['rel_lines']:+.1e}"
                              for k in TD_OUTPUTS)
            print(f"  {row['class']} seed {row['seed']} v {row['v']} "
                  f"{'with' if row['interaction'] else 'w/o'}: {cells} "
                  f"({row['wall_s']:.1f} s, min N {row['min_wheel_load_N']:.1f} N)")
    write_json(report, out_path)
    return report


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--time-domain", action="store_true",
                    help="also compare with pinmm.simulate (about 20 s)")
    a = ap.parse_args()
    sys.exit(0 if main(a.out, a.time_domain)["target"]["met"] else 1)
