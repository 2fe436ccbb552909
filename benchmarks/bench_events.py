"""Contact events (lift-off / touchdown) of pinmm against an independent reference (issue 16).

The cases of issue 16's table (Example 1, with interaction, unilateral contact, from rest):

* A: v = v_f = 0.7 m/s, U0 = 0.07 m, 8 s (the rear wheel starts airborne);
* A-PD: the same under ``PDGravity(400, 40)`` (forward dynamics);
* B: v = v_f = 1.0 m/s, U0 = 0.042213 m, 13 s (flights of about 7 ms, one per road period);
* C: v = v_f = 0.5 m/s, U0 = 0.12 m, 1 s (the rear wheel airborne at t = 0).

For each case, the reference (``tests/reference_contact.py``: own point-mass Lagrangian, RK45
with a 2e-4 s maximum step, rtol 1e-10, atol 1e-12, every event function checked on every step
and located by Brent on the dense output; a wheel airborne at t = 0 is an event (0, wheel,
"lift-off")) is run once, then ``pinmm.simulate`` at dt = 0.01, 0.002, 0.0005 s with LSODA and
at dt = 0.01 s with DOP853 and Radau (``--full``: every dt with every integrator). Printed per
run: status, stop time [s], the event count (all, and lift-offs), the airborne time per wheel
[s], and the agreement with the reference: the events at t = 0 (the initial lift-off of a wheel
airborne from the start), and after t = 0 the largest distance [s] of a pinmm event to the
nearest reference event of the same wheel and kind, the reference events pinmm missed and the
ones it has in excess (no counterpart within 1e-6 s). A run agrees when its status is the
reference's, its events are the reference's (initial lift-off included, same count) with times
within 1e-6 s, and its airborne times are within 1e-6 s.

Exit status 1 when any run disagrees (``--no-fail``: report only). Writes JSON.

    python benchmarks/bench_events.py [--json FILE] [--cases A,B,C,A-PD] [--full] [--no-fail]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
import pinmm  # noqa: E402
from _common import write_json  # noqa: E402
from reference_contact import reference_run  # noqa: E402

#: event times and airborne times must agree with the reference to this [s]
TOL = 1e-6
WHEELS = {"rear": 0, "front": 1}
NAMES = ("rear", "front")


def _pd():
    return pinmm.control.PDGravity(400.0, 40.0)


#: name -> (Params keyword arguments, t_end [s], controller factory or None)
CASES = {
    "A": (dict(v=0.7, v_f=0.7, U0=0.07), 8.0, None),
    "A-PD": (dict(v=0.7, v_f=0.7, U0=0.07), 8.0, _pd),
    "B": (dict(v=1.0, v_f=1.0, U0=0.042213), 13.0, None),
    "C": (dict(v=0.5, v_f=0.5, U0=0.12), 1.0, None),
}


def compare(ref_events, events) -> dict:
    """Agreement of an event list [(t [s], wheel 0/1, kind)] with the reference's: whether the
    events at t = 0 (a wheel airborne from the start) are the same, and for the events after
    t = 0 each pinmm event's distance [s] to the nearest reference event of the same wheel and
    kind (largest: ``max_dt_s``), the reference events with no pinmm event within TOL
    (``missed``, the first few listed) and the pinmm events with no reference event within
    TOL (``spurious``)."""
    ref0 = [e for e in ref_events if e[0] == 0.0]
    got0 = [e for e in events if e[0] == 0.0]
    ref1 = [e for e in ref_events if e[0] > 0.0]
    got1 = [e for e in events if e[0] > 0.0]

    def nearest(e, pool):
        ts = [t for t, w, k in pool if (w, k) == e[1:]]
        return min((abs(t - e[0]) for t in ts), default=float("inf"))
    d_got = [nearest(e, ref1) for e in got1]
    missed = [e for e in ref1 if nearest(e, got1) > TOL]
    spurious = [e for e, d in zip(got1, d_got) if d > TOL]
    return {"initial_same": ref0 == got0, "reference_initial": ref0, "pinmm_initial": got0,
            "max_dt_s": max(d_got, default=0.0), "n_missed": len(missed),
            "missed_first": missed[:3], "n_spurious": len(spurious),
            "spurious_first": spurious[:3]}


def run_pinmm(kw, t_end, ctrl, dt, integrator) -> dict:
    """One pinmm.simulate run's events, airborne times [s], status."""
    t0 = time.perf_counter()
    try:
        r = pinmm.simulate(pinmm.example_task(1), pinmm.Params(**kw), t_end=t_end, dt=dt,
                           integrator=integrator, progress=False,
                           controller=None if ctrl is None else ctrl())
    except Exception as exc:  # a crash is a result here
        return {"status": f"error: {type(exc).__name__}: {exc}", "stop_time": None,
                "events": [], "airborne_time": [float("nan")] * 2,
                "wall_s": time.perf_counter() - t0}
    return {"status": r.status, "stop_time": float(r.stop_time) if r.stop_time is not None
            else float(r.t[-1]),
            "events": [(float(t), WHEELS[w], k) for t, w, k in r.contact.events],
            "airborne_time": [float(v) for v in r.contact.airborne_time],
            "wall_s": time.perf_counter() - t0}


def _fmt_events(events, n=4):
    return ", ".join(f"{t:.6f} {NAMES[w]} {k}" for t, w, k in events[:n])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "bench_events.json"))
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--full", action="store_true", help="every dt with every integrator")
    ap.add_argument("--no-fail", action="store_true", help="report only: exit 0 on a miss")
    args = ap.parse_args(argv)
    dts = (0.01, 0.002, 0.0005)
    integrators = ("LSODA", "DOP853", "Radau")
    combos = ([(dt, i) for i in integrators for dt in dts] if args.full else
              [(dt, "LSODA") for dt in dts] + [(0.01, "DOP853"), (0.01, "Radau")])
    out = {"tolerance_s": TOL, "cases": {}}
    all_ok = True
    for name in args.cases.split(","):
        kw, t_end, ctrl = CASES[name]
        ref = reference_run(kw, t_end, controller=None if ctrl is None else ctrl())
        rev = [(float(t), w, k) for t, w, k in ref["events"]]
        case = {"params": kw, "t_end": t_end,
                "controller": None if ctrl is None else ctrl().describe(),
                "reference": {"status": ref["status"], "stop_time": ref["stop_time"],
                              "events": rev, "n_events": len(rev),
                              "n_lift_offs": sum(k == "lift-off" for _, _, k in rev),
                              "airborne_time": ref["airborne_time"].tolist(),
                              "wall_s": ref["wall_s"], "nsteps": ref["nsteps"]},
                "runs": []}
        print(f"case {name}: {kw}, {t_end:g} s"
              + (f", {case['controller']}" if ctrl else ""))
        print(f"  reference: {ref['status']}, {len(rev)} events "
              f"({case['reference']['n_lift_offs']} lift-offs), airborne "
              f"{ref['airborne_time'][0]:.6f} / {ref['airborne_time'][1]:.6f} s, first: "
              f"{_fmt_events(rev)} ({ref['wall_s']:.1f} s)")
        print(f"  {'dt [s]':>7s} {'integrator':10s} {'status':16s} {'stop [s]':>8s} {'events':>6s} "
              f"{'lift':>4s} {'rear air':>9s} {'front air':>9s} {'max dt [s]':>10s} {'ok':>3s}")
        for dt, integ in combos:
            run = run_pinmm(kw, t_end, ctrl, dt, integ)
            cmp = compare(rev, run["events"])
            air_ok = bool(np.allclose(run["airborne_time"], ref["airborne_time"], atol=TOL,
                                      rtol=0.0))
            ok = (run["status"] == ref["status"] and cmp["initial_same"]
                  and len(run["events"]) == len(rev) and not cmp["n_missed"]
                  and not cmp["n_spurious"] and cmp["max_dt_s"] <= TOL and air_ok)
            all_ok &= ok
            run.update({"dt": dt, "integrator": integ, "n_events": len(run["events"]),
                        "n_lift_offs": sum(k == "lift-off" for _, _, k in run["events"]),
                        "comparison": cmp, "agrees": ok})
            case["runs"].append(run)
            stop = run["stop_time"]
            print(f"  {dt:7.4f} {integ:10s} {run['status'][:16]:16s} "
                  f"{stop if stop is not None else float('nan'):8.3f} {len(run['events']):6d} "
                  f"{run['n_lift_offs']:4d} {run['airborne_time'][0]:9.6f} "
                  f"{run['airborne_time'][1]:9.6f} {cmp['max_dt_s']:10.2e} "
                  f"{'yes' if ok else 'NO':>3s}")
            notes = []
            if not cmp["initial_same"]:
                notes.append(f"events at t = 0: reference {cmp['reference_initial']}, pinmm "
                             f"{cmp['pinmm_initial']}")
            if cmp["n_missed"]:
                notes.append(f"{cmp['n_missed']} reference events missed, first "
                             f"{_fmt_events(cmp['missed_first'], 2)}")
            if cmp["n_spurious"]:
                notes.append(f"{cmp['n_spurious']} not in the reference, first "
                             f"{_fmt_events(cmp['spurious_first'], 2)}")
            for note in notes:
                print(f"          {note}")
        out["cases"][name] = case
    out["all_agree"] = all_ok
    out["cpus"] = os.cpu_count()
    out["load_average_1min"] = os.getloadavg()[0]
    print(f"all runs agree with the reference (events and airborne times within {TOL:g} s, "
          f"same status): {'yes' if all_ok else 'NO'}")
    write_json(out, args.json)
    out["exit_status"] = 0 if all_ok or args.no_fail else 1
    return out


if __name__ == "__main__":
    sys.exit(main()["exit_status"])
