"""Cost and accuracy of the tracking simulation (Example 1, 10 s, with interaction).

In one run:
1. a reference solution (DOP853, rtol 1e-12, atol 1e-14);
2. the exact method at the tolerances that give 1e-8 accuracy (of a ladder of (rtol, atol,
   work_atol), the setting with the fewest RHS evaluations whose max error in y, psi, theta1,
   theta2 against the reference is <= 1e-8), for LSODA and DOP853: wall time (best of 5), RHS
   evaluations, error;
3. the paper's Section V method (0.01 s steps, epsilon = 0.01, and a tight epsilon): error
   against the reference and cost;
4. the whole ``pinmm reproduce`` in a subprocess (skipped with --no-reproduce);
5. side by side against a lean loop written here (issue 16): a minimal Python right-hand side
   on the same Pinocchio model (``pinmm.MobileManipulator(params).model``: computeFrameJacobian,
   forwardKinematics + getFrameClassicalAcceleration, crba, rnea; numpy floats; no pinmm layers)
   for Example 1 with interaction under the servo constraint, integrated by
   ``solve_ivp(method="LSODA")`` at pinmm's default tolerances (rtol 1e-9, atol 1e-12) on the
   output grid dt = 0.01 s (t_eval), its state (y, psi, dy, dpsi) only (pinmm also carries three
   work integrals); and the same lean RHS through ``scipy.integrate.ode``'s lsoda interpolating
   at each sample (scipy's lowest Python layer over ODEPACK, whose stepping costs less than
   solve_ivp's: this is the leaner of the two and the one the target is measured against; the
   issue's 2.37x is of this kind). Interleaved rounds (median of --rounds, 15):
   ``pinmm.simulate(example 1)`` (and once more with the model built beforehand,
   ``model=``: the run without the model's construction), both lean loops, and the controller
   runs ``ComputedTorque(400, 40, base="kinematic")`` and ``PDGravity(400, 40)`` (and the
   computed-torque run with ``integrator="LSODA"``, the controller default before Adams and
   AdamsNewton, for comparison; the controller runs use the default integrator under a
   controller, AdamsNewton), each timed by the process's CPU time (``--clock wall``: the
   wall time; on a machine shared with other work the wall time counts the waits for a
   core). Ratios of the medians: pinmm / the faster lean
   loop (target <= 1.5; the ratio to each is reported) and each
   controller run with the default integrator / the servo run (target <= 1.5); each lean
   trajectory must equal pinmm's to 1e-7 (y [m], psi, theta1, theta2 [rad]) so that the
   comparison is fair.
Prints a table and writes JSON. Targets: Example 1 with interaction < 0.1 s; reproduce < 60 s;
the ratios above. Exit status 1 when a ratio target or the lean loop's agreement is missed
(``--no-fail``: report only).

``--ratios-only --baseline CHECKOUT`` measures item 5 for this checkout and for the pinmm
package of another checkout's root (e.g. an exported older commit) side by side: two worker
processes (this file with ``--worker ROOT``, pinmm imported from ROOT) time each run in turn,
the order alternating by round, so that both see the same load; the JSON gets "ratios" (this
checkout) and "ratios_baseline".

    python benchmarks/bench_simulation.py [--json FILE] [--no-reproduce] [--ratios-only]
                                          [--rounds N] [--clock cpu|wall] [--no-fail]
                                          [--baseline CHECKOUT]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.integrate import ode, solve_ivp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
# a timing worker of --baseline imports the pinmm of the checkout it is given
sys.path.insert(0, sys.argv[sys.argv.index("--worker") + 1] if "--worker" in sys.argv[:-1]
                else str(ROOT))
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


#: ratio targets of issue 16: pinmm's run / the lean loop, a controller run / the servo run
LEAN_TARGET = 1.5
CONTROLLER_TARGET = 1.5
#: the lean loop's trajectory must equal pinmm's to this [m, rad]
LEAN_AGREEMENT = 1e-7
#: the computed-torque run again with integrator="LSODA" (reported, not a target: the targets
#: are of the default integrator under a controller: AdamsNewton, after Adams and, before
#: issue 16's last stops, LSODA)
CT = "computed torque, kinematic (400, 40)"
CT_LSODA = f"{CT}, integrator LSODA"
CT_LSODA_NAME = f"pinmm {CT_LSODA}"


def lean_servo_rhs(params: "pinmm.Params", alpha: float = 0.0, beta: float = 1.2,
                   elbow: int = 1):
    """A minimal right-hand side f(t, s) of the servo-constrained Example 1 with interaction,
    s = (y [m], psi [rad], dy [m/s], dpsi [rad/s]) -> ds/dt, on pinmm's Pinocchio model with
    nothing of pinmm but the model: the 2R inverse kinematics of the line target, the arm rates
    from the end-effector Jacobian, crba / rnea (the vehicle's weight removed from the y row),
    the small-angle suspension on the harmonic road, xdd = 0 (the traction eliminated from the
    x row), the end-effector acceleration zero; the arm rows are eliminated through the 2x2
    arm Jacobian and the (ydd, psidd) Schur system is solved by hand."""
    p = params
    model = pinmm.MobileManipulator(p).model
    data = model.createData()
    fid = model.getFrameId("end_effector")
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    zeros = np.zeros(5)
    v, m_g = p.v, p.m_B * p.g
    b, ab, l1, l2, c, e = p.b, p.a - p.b, p.l1, p.l2, p.c, p.e
    k1, k2, c1, c2, U0 = p.k1, p.k2, p.c1, p.c2, p.U0
    kw = 2.0 * math.pi / p.wavelength
    phi = math.atan(alpha)
    vX, vY = p.v_f * math.cos(phi), p.v_f * math.sin(phi)

    def rhs(t, s):
        y, psi, dy, dpsi = s
        x = v * t
        cp, sp = math.cos(psi), math.sin(psi)
        X = vX * t
        dX, dY = X - (x + cp * c - sp * e), alpha * X + beta - (y + sp * c + cp * e)
        rx, ry = cp * dX + sp * dY, -sp * dX + cp * dY
        cc = (rx * rx + ry * ry - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        th2 = math.copysign(math.acos(cc), elbow)
        th1 = math.atan2(ry, rx) - math.atan2(l2 * math.sin(th2), l1 + l2 * cc)
        q = np.array([x, y, psi, th1, th2])
        J = pin.computeFrameJacobian(model, data, q, fid, LWA)
        (jx0, jx1, jx2, jx3, jx4), (jy0, jy1, jy2, jy3, jy4) = J[0].tolist(), J[1].tolist()
        det = jx3 * jy4 - jx4 * jy3
        g00, g01, g10, g11 = jy4 / det, -jx4 / det, -jy3 / det, jx3 / det
        ux, uy = vX - jx0 * v - jx1 * dy - jx2 * dpsi, vY - jy0 * v - jy1 * dy - jy2 * dpsi
        w1, w2 = g00 * ux + g01 * uy, g10 * ux + g11 * uy
        qd = np.array([v, dy, dpsi, w1, w2])
        pin.forwardKinematics(model, data, q, qd, zeros)
        ax, ay = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear[:2].tolist()
        M = pin.crba(model, data, q).tolist()  # upper triangle
        h0, h1, h2, h3, h4 = pin.rnea(model, data, q, qd, zeros).tolist()
        h1 -= m_g
        X1, X2 = kw * (x - b), kw * (x + ab)
        F1 = k1 * (U0 * math.sin(X1) - y + b * psi) + c1 * (U0 * kw * v * math.cos(X1) - dy
                                                          + b * dpsi)
        F2 = k2 * (U0 * math.sin(X2) - y - ab * psi) + c2 * (U0 * kw * v * math.cos(X2) - dy
                                                           - ab * dpsi)
        # arm accelerations a = G (-(ax, ay) - Jb (ydd, psidd)) = a0 + A_y ydd + A_p psidd
        a10, a20 = -(g00 * ax + g01 * ay), -(g10 * ax + g11 * ay)
        a1y, a2y = -(g00 * jx1 + g01 * jy1), -(g10 * jx1 + g11 * jy1)
        a1p, a2p = -(g00 * jx2 + g01 * jy2), -(g10 * jx2 + g11 * jy2)
        bs = b * sp
        # y row, and the psi row minus b sin(psi) times the x row (the traction eliminated)
        r1 = (M[1][1], M[1][2], M[1][3], M[1][4])
        r2 = (M[1][2] - bs * M[0][1], M[2][2] - bs * M[0][2], M[2][3] - bs * M[0][3],
              M[2][4] - bs * M[0][4])
        R1 = F1 + F2 - h1
        R2 = (-b * F1 + ab * F2) * cp - h2 + bs * h0
        S00 = r1[0] + r1[2] * a1y + r1[3] * a2y
        S01 = r1[1] + r1[2] * a1p + r1[3] * a2p
        S10 = r2[0] + r2[2] * a1y + r2[3] * a2y
        S11 = r2[1] + r2[2] * a1p + r2[3] * a2p
        R1 -= r1[2] * a10 + r1[3] * a20
        R2 -= r2[2] * a10 + r2[3] * a20
        dS = S00 * S11 - S01 * S10
        return [dy, dpsi, (S11 * R1 - S01 * R2) / dS, (-S10 * R1 + S00 * R2) / dS]

    return rhs


def lean_run(rhs, t_end: float = 10.0, dt: float = 0.01, rtol: float = 1e-9,
             atol: float = 1e-12, interface: str = "solve_ivp"):
    """(t [s], states (4, n)) of the lean loop from rest on the grid 0, dt, .., t_end, by
    ``solve_ivp(method="LSODA", t_eval=grid)`` or (interface "ode") by
    ``scipy.integrate.ode``'s lsoda interpolating at each sample (pinmm's own interface)."""
    grid = np.arange(0.0, t_end + 0.5 * dt, dt)
    if interface == "solve_ivp":
        sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0, 0.0, 0.0], method="LSODA", t_eval=grid,
                        rtol=rtol, atol=atol)
        return sol.t, sol.y
    solver = ode(rhs).set_integrator("lsoda", rtol=rtol, atol=atol, nsteps=1_000_000)
    solver.set_initial_value([0.0, 0.0, 0.0, 0.0], 0.0)
    out = np.empty((4, grid.size))
    out[:, 0] = 0.0
    for k in range(1, grid.size):
        out[:, k] = solver.integrate(grid[k])
    return grid, out


#: The clocks of the ratio rounds: the process's CPU time (the default: on a machine shared
#: with other work it counts this run's own cost, not the time it waited for a core) or the
#: wall time.
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}


def make_runs() -> tuple:
    """(runs, controller names): the timed runs of the ratio rounds, name -> callable (module
    docstring, item 5)."""
    task = pinmm.example_task(1)
    params = pinmm.Params()
    rhs = lean_servo_rhs(params)
    controllers = {
        CT: pinmm.control.ComputedTorque(400.0, 40.0, base="kinematic"),
        "PD + gravity (400, 40)": pinmm.control.PDGravity(400.0, 40.0)}
    model = pinmm.MobileManipulator(params)
    runs = {"pinmm servo": lambda: pinmm.simulate(task, params, progress=False),
            "pinmm servo, model built once": lambda: pinmm.simulate(task, params,
                                                                    progress=False,
                                                                    model=model),
            "lean (solve_ivp LSODA)": lambda: lean_run(rhs),
            "lean (ode lsoda)": lambda: lean_run(rhs, interface="ode")}
    for name, ctrl in controllers.items():
        runs[f"pinmm {name}"] = (lambda ctrl=ctrl: pinmm.simulate(task, params, progress=False,
                                                                 controller=ctrl))
    runs[CT_LSODA_NAME] = lambda: pinmm.simulate(task, params, progress=False,
                                                 controller=controllers[CT],
                                                 integrator="LSODA")
    return runs, list(controllers)


def fairness(runs: dict) -> tuple:
    """(max |lean - pinmm| per lean loop [m, rad], RHS evaluations per pinmm run): the lean
    trajectories against pinmm's servo run (theta by the IK at the lean vehicle pose)."""
    r = runs["pinmm servo"]()
    agreement = {}
    p = pinmm.Params()
    for name in ("lean (solve_ivp LSODA)", "lean (ode lsoda)"):
        t, st = runs[name]()
        th = np.array([pinmm.kinematics.inverse_kinematics(
            p.c, p.e, p.l1, p.l2, p.v * tk, yk, pk, p.v_f * tk, 1.2, 1)
            for tk, yk, pk in zip(t, st[0], st[1])])
        agreement[name] = float(max(np.max(np.abs(st[0] - r.y)), np.max(np.abs(st[1] - r.psi)),
                                    np.max(np.abs(th[:, 0] - r.theta1)),
                                    np.max(np.abs(th[:, 1] - r.theta2))))
    nfev = {name: runs[name]().nfev for name in runs if name.startswith("pinmm ")
            and "built once" not in name}
    return agreement, nfev


def summarize(times: dict, agreement: dict, nfev: dict, controllers: list, rounds: int,
              clock: str) -> dict:
    """The ratio record of the per-round ``times`` [s] of :func:`make_runs`'s runs."""
    med = {k: float(np.median(v)) for k, v in times.items()}
    servo, lean_ode = times["pinmm servo"], times["lean (ode lsoda)"]
    out = {"rounds": rounds, "clock": clock, "median_s": med, "runs_s": times,
           "lean_agreement": agreement, "lean_agreement_target": LEAN_AGREEMENT,
           "servo_over_lean": med["pinmm servo"] / min(med["lean (solve_ivp LSODA)"],
                                                       med["lean (ode lsoda)"]),
           "servo_over_lean_solve_ivp": med["pinmm servo"] / med["lean (solve_ivp LSODA)"],
           "servo_over_lean_ode": med["pinmm servo"] / med["lean (ode lsoda)"],
           "servo_over_lean_ode_round_median": float(np.median(np.array(servo)
                                                               / np.array(lean_ode))),
           "servo_model_built_once_over_lean": med["pinmm servo, model built once"] / min(
               med["lean (solve_ivp LSODA)"], med["lean (ode lsoda)"]),
           "lean_target": LEAN_TARGET, "controller_target": CONTROLLER_TARGET,
           "controller_over_servo": {}, "nfev": nfev}
    out["controller_over_servo_round_median"] = {}
    for name in controllers + ([CT_LSODA] if CT_LSODA_NAME in times else []):
        out["controller_over_servo"][name] = med[f"pinmm {name}"] / med["pinmm servo"]
        out["controller_over_servo_round_median"][name] = float(np.median(
            np.array(times[f"pinmm {name}"]) / np.array(servo)))
    out["lean_agreement_met"] = all(v <= LEAN_AGREEMENT for v in agreement.values())
    out["lean_target_met"] = out["servo_over_lean"] <= LEAN_TARGET
    out["controller_target_met"] = all(v <= CONTROLLER_TARGET for k, v in
                                       out["controller_over_servo"].items() if k != CT_LSODA)
    return out


def ratios(rounds: int = 15, clock: str = "cpu") -> dict:
    """The issue-16 ratios measured in interleaved rounds (module docstring, item 5) on the
    ``clock`` of :data:`CLOCKS`."""
    now = CLOCKS[clock]
    runs, controllers = make_runs()
    agreement, nfev = fairness(runs)
    times = {k: [] for k in runs}
    for _ in range(rounds):
        for name, fn in runs.items():
            t0 = now()
            fn()
            times[name].append(now() - t0)
    return summarize(times, agreement, nfev, controllers, rounds, clock)


def worker(clock: str) -> None:
    """The timing worker of :func:`side_by_side` (``--worker ROOT``: pinmm imported from
    ROOT): one JSON request a line on stdin ({"cmd": "setup"} or {"cmd": "time", "name"}),
    one JSON reply a line on stdout (the run's time on ``clock`` [s])."""
    now = CLOCKS[clock]
    runs, controllers = make_runs()
    for line in sys.stdin:
        req = json.loads(line)
        if req["cmd"] == "setup":
            agreement, nfev = fairness(runs)
            reply = {"names": list(runs), "controllers": controllers, "agreement": agreement,
                      "nfev": nfev, "pinmm": str(Path(pinmm.__file__))}
        else:
            t0 = now()
            runs[req["name"]]()
            reply = {"s": now() - t0}
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


def side_by_side(baseline: str, rounds: int = 15, clock: str = "cpu") -> dict:
    """The ratios of this checkout and of ``baseline`` (another checkout's root: its pinmm
    package) measured together: two worker processes, each run timed in one then the other
    (the order alternating by round), so that both see the same load. Returns
    {"this": ratios, "baseline": ratios, "baseline_root": ...}."""
    procs = {}
    for key, root in (("this", ROOT), ("baseline", Path(baseline).resolve())):
        procs[key] = subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve()), "--clock", clock, "--worker",
             str(root)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
            env={**os.environ, "PYTHONPATH": str(root)})

    def ask(key, req):
        procs[key].stdin.write(json.dumps(req) + "\n")
        procs[key].stdin.flush()
        return json.loads(procs[key].stdout.readline())
    try:
        setup = {key: ask(key, {"cmd": "setup"}) for key in procs}
        names = [n for n in setup["this"]["names"] if n in setup["baseline"]["names"]]
        times = {key: {n: [] for n in names} for key in procs}
        for r in range(rounds):
            order = ("this", "baseline") if r % 2 == 0 else ("baseline", "this")
            for name in names:
                for key in order:
                    times[key][name].append(ask(key, {"cmd": "time", "name": name})["s"])
    finally:
        for p in procs.values():
            p.stdin.close()
            p.wait()
    out = {key: summarize(times[key], setup[key]["agreement"], setup[key]["nfev"],
                          setup[key]["controllers"], rounds, clock) for key in procs}
    for key in procs:
        out[key]["pinmm"] = setup[key]["pinmm"]
    # each run's time here over the baseline's, the median of the rounds' ratios (the two
    # timings of a round are next to each other, under about the same load)
    out["this"]["over_baseline_round_median"] = {
        n: float(np.median(np.array(times["this"][n]) / np.array(times["baseline"][n])))
        for n in names}
    out["baseline_root"] = str(Path(baseline).resolve())
    return out


def print_ratios(rt: dict) -> None:
    """The ratio table of :func:`ratios`."""
    unit = "CPU [s]" if rt.get("clock", "wall") == "cpu" else "wall [s]"
    print(f"{'run (median of ' + str(rt['rounds']) + ' interleaved rounds)':48s} {unit:>9s}")
    for k, v in rt["median_s"].items():
        print(f"{k:48s} {v:9.4f}")
    for k, v in rt["lean_agreement"].items():
        print(f"max |{k} - pinmm| in y, psi, theta1, theta2: {v:.2e} "
              f"(must be <= {LEAN_AGREEMENT:g})")
    print(f"pinmm servo / the faster lean loop: {rt['servo_over_lean']:.2f} (target <= "
          f"{LEAN_TARGET}) {'met' if rt['lean_target_met'] else 'NOT met'}; against ode's lsoda "
          f"{rt['servo_over_lean_ode']:.2f} (median of round ratios "
          f"{rt['servo_over_lean_ode_round_median']:.2f}), against solve_ivp's LSODA "
          f"{rt['servo_over_lean_solve_ivp']:.2f}")
    print(f"pinmm servo with the model built once / the faster lean loop: "
          f"{rt['servo_model_built_once_over_lean']:.2f}")
    for k, v in rt["controller_over_servo"].items():
        if k == CT_LSODA:
            print(f"controller {k} / servo run: {v:.2f} (for comparison)")
            continue
        print(f"controller {k} / servo run: {v:.2f} (target <= {CONTROLLER_TARGET}) "
              f"{'met' if v <= CONTROLLER_TARGET else 'NOT met'}")


def print_side_by_side(this: dict, base: dict) -> None:
    """The medians and ratios of this checkout and the baseline (:func:`side_by_side`)."""
    unit = "CPU [s]" if this.get("clock", "wall") == "cpu" else "wall [s]"
    print(f"{'run (median of ' + str(this['rounds']) + ' interleaved rounds)':52s} "
          f"{'baseline ' + unit:>16s} {'this ' + unit:>13s}")
    for k, v in this["median_s"].items():
        print(f"{k:52s} {base['median_s'][k]:16.4f} {v:13.4f}")
    rows = [("pinmm servo / the faster lean loop", "servo_over_lean"),
            ("pinmm servo / ode's lsoda loop", "servo_over_lean_ode"),
            ("pinmm servo / solve_ivp's LSODA loop", "servo_over_lean_solve_ivp"),
            ("servo, model built once / the faster lean loop",
             "servo_model_built_once_over_lean")]
    for label, key in rows:
        print(f"{label:52s} {base[key]:16.2f} {this[key]:13.2f}")
    print(f"{'pinmm servo / lean ode loop, median of round ratios':52s} "
          f"{base['servo_over_lean_ode_round_median']:16.2f} "
          f"{this['servo_over_lean_ode_round_median']:13.2f}")
    for k, v in this["controller_over_servo"].items():
        print(f"{'controller ' + k + ' / servo':52s} "
              f"{base['controller_over_servo'].get(k, math.nan):16.2f} {v:13.2f}")
    for k, v in this.get("over_baseline_round_median", {}).items():
        print(f"{'this / baseline (median of round ratios): ' + k:70s} {v:9.3f}")
    print(f"targets: lean <= {LEAN_TARGET}, controller <= {CONTROLLER_TARGET} (this checkout: "
          f"lean {'met' if this['lean_target_met'] else 'NOT met'}, controller "
          f"{'met' if this['controller_target_met'] else 'NOT met'})")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "bench_simulation.json"))
    ap.add_argument("--no-reproduce", action="store_true")
    ap.add_argument("--ratios-only", action="store_true",
                    help="only item 5 (the lean loop and controller ratios), written into the "
                         "'ratios' entry of the JSON file (its other entries kept)")
    ap.add_argument("--rounds", type=int, default=15, help="interleaved rounds of item 5")
    ap.add_argument("--clock", choices=list(CLOCKS), default="cpu",
                    help="the clock of item 5's rounds: the process's CPU time (default) or "
                         "the wall time")
    ap.add_argument("--no-fail", action="store_true", help="report only: exit 0 on a miss")
    ap.add_argument("--baseline", metavar="CHECKOUT",
                    help="with --ratios-only: item 5 measured side by side with the pinmm "
                         "package of CHECKOUT (a checkout's root), each run timed in both in "
                         "turn (its ratios in the JSON's 'ratios_baseline')")
    ap.add_argument("--worker", metavar="ROOT", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        worker(args.clock)
        return {"exit_status": 0}
    if args.ratios_only:  # update the "ratios" entry of the JSON file, keep the rest
        path = Path(args.json)
        out = json.loads(path.read_text()) if path.exists() else {}
        if args.baseline:
            both = side_by_side(args.baseline, args.rounds, args.clock)
            out["ratios"], out["ratios_baseline"] = both["this"], both["baseline"]
            out["ratios_baseline"]["root"] = both["baseline_root"]
            out["ratios_baseline"]["load_average_1min"] = os.getloadavg()[0]
            print_side_by_side(out["ratios"], out["ratios_baseline"])
        else:
            out["ratios"] = ratios(args.rounds, args.clock)
        out["ratios"]["cpus"] = os.cpu_count()
        out["ratios"]["load_average_1min"] = os.getloadavg()[0]
        if not args.baseline:
            print_ratios(out["ratios"])
        write_json(out, args.json)
        return _verdict(out, args.no_fail)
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
                                            "nonconverged_steps": r.paper.nonconverged_steps}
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
    out["ratios"] = ratios(args.rounds, args.clock)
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
    print_ratios(out["ratios"])
    write_json(out, args.json)
    return _verdict(out, args.no_fail)


def _verdict(out: dict, no_fail: bool) -> dict:
    """Set out["exit_status"]: 1 when a ratio target or the lean loop's agreement is missed
    (0 with ``no_fail``)."""
    rt = out["ratios"]
    ok = rt["lean_agreement_met"] and rt["lean_target_met"] and rt["controller_target_met"]
    out["exit_status"] = 0 if ok or no_fail else 1
    if not ok:
        print("ratio targets " + ("missed (--no-fail: reported only)" if no_fail else "missed"))
    return out


if __name__ == "__main__":
    sys.exit(main()["exit_status"])
