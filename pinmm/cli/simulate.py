"""``pinmm simulate``: one run, a summary on stdout, optional CSV / JSON output."""

from __future__ import annotations

import argparse
import math

import numpy as np

from .._checks import check_resolved
from ..control import ComputedTorque, PDGravity
from ..errors import InputError
from ..road import ROAD_SPEC_HELP, road_from_spec
from ..signals import SIGNALS
from ..simulate import simulate
from ..system.contact import CONTACT_MODELS
from .options import (add_max_samples_option, add_model_options, add_task_options,
                      add_tool_angle_option, check_distinct_outputs, check_output_option,
                      model_from_args, params_from_args, positive_float, task_from_args,
                      task_with_tool_angle)

__all__ = ["add_simulate_arguments", "cli_simulate", "controller_from_args", "CONTROLLERS"]

#: The --controller choices.
CONTROLLERS = ("computed-torque:coupled", "computed-torque:kinematic", "pd-gravity")


def _values(text, option: str, count: int | None = None) -> list[float]:
    try:
        vals = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise InputError(f"{option} {text!r} is invalid: give numbers separated by commas") \
            from None
    if count is None:
        ok = 1 <= len(vals) <= 3
        rule = "one value or one per arm joint (two, or three for an arm of 3 joints)"
    else:
        ok = len(vals) in count
        rule = " or ".join({2: "two values", 3: "three values"}[c] for c in count) + \
            " (one per arm joint)"
    if not ok:
        raise InputError(f"{option} {text!r} is invalid: give {rule} separated by commas")
    return vals


def _torque_limits(text) -> tuple | None:
    if text is None:
        return None
    limits = _values(text, "--torque-limit", (2, 3))
    for j, tmax in enumerate(limits, start=1):
        if not (math.isfinite(tmax) and tmax > 0):
            raise InputError(f"--torque-limit {text!r} is invalid: T{j} = {tmax:g} N m must be "
                             "finite and > 0 (tau is clipped to [-T, T])")
    return tuple(limits)


def _check_gains(kind: str, kp: list[float], params, dt: float) -> None:
    """The arm's closed loop must ring below the sampling's Nyquist frequency: sqrt(kp) / (2 pi)
    for computed torque (kp [1/s^2]); for PD with gravity compensation (kp [N m/rad]) about
    sqrt(kp / J) / (2 pi), J = m2 (l2 / 2)^2 the elbow link's inertia about its joint."""
    for j, k in enumerate(kp, start=1):
        if not (math.isfinite(k) and k >= 0):
            continue  # the controller names it
        if kind == "pd-gravity":
            J = params.m2 * (params.l2 / 2) ** 2
            what = (f"--kp {k:g} N m/rad (joint {j}) makes the arm ring at about sqrt(kp / "
                    f"(m2 (l2 / 2)^2)) / (2 pi) = sqrt({k:g} / {J:.4g}) / (2 pi)")
            f = math.sqrt(k) / math.sqrt(J) / (2 * math.pi)
        else:
            what = (f"--kp {k:g} 1/s^2 (joint {j}) makes the arm's closed loop ring at "
                    f"sqrt(kp) / (2 pi)")
            f = math.sqrt(k) / (2 * math.pi)
        check_resolved(f, dt, what, "a lower --kp")


def controller_from_args(args):
    """(controller or None, torque limits or None) from ``--controller``, ``--kp``, ``--kd``
    and ``--torque-limit``; gains whose closed loop rings above the sampling's Nyquist
    frequency (``--dt``) are refused.

    Args:
        args: the parsed arguments (argparse.Namespace).
    """
    limits = _torque_limits(args.torque_limit)
    if args.controller is None:
        if args.kp is not None or args.kd is not None:
            raise InputError("--kp and --kd need --controller")
        return None, limits
    if args.kp is None or args.kd is None:
        raise InputError(f"--controller {args.controller} needs --kp and --kd")
    kp, kd = _values(args.kp, "--kp"), _values(args.kd, "--kd")
    _check_gains(args.controller, kp, params_from_args(args), args.dt)
    kp = kp[0] if len(kp) == 1 else kp
    kd = kd[0] if len(kd) == 1 else kd
    if args.controller == "pd-gravity":
        return PDGravity(kp, kd), limits
    return ComputedTorque(kp, kd, base=args.controller.split(":")[1]), limits

#: The quantities summarised (min and max, in the signal registry's display unit: angles in
#: degrees, as ``pinmm sweep`` prints them) after a run.
SUMMARY = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "traction")
#: ... and those of a third arm joint (a URDF arm of 3 joints), when the run has them.
SUMMARY_JOINT3 = ("theta3", "tau3", "tool_angle_error")


def add_simulate_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pinmm simulate``: the task, model and run options (--t-end [s], --dt [s],
    --method, --road, --contact, --max-samples, --csv, --json, --quiet).

    Args:
        parser: the argparse (sub)parser the options are added to.
    """
    add_task_options(parser)
    add_model_options(parser)
    g = parser.add_argument_group("run")
    g.add_argument("--t-end", type=positive_float, default=10.0, metavar="SECONDS",
                   help="duration [s] [default 10]")
    g.add_argument("--dt", type=positive_float, default=0.01, metavar="SECONDS",
                   help="output sampling interval [s] (the results are sampled every dt); for "
                        "--method paper also that method's fixed integration step "
                        "[default 0.01, the paper's]")
    g.add_argument("--method", choices=("exact", "paper"), default="exact",
                   help="exact: error-controlled integration of the servo-constrained "
                        "equations; paper: the paper's Section V fixed-step iteration "
                        "[default exact]")
    g.add_argument("--road", default=None, metavar="SPEC",
                   help="the road profile (default: the harmonic road of U0 and wavelength). "
                        + ROAD_SPEC_HELP)
    g.add_argument("--contact", choices=CONTACT_MODELS, default=None,
                   help="unilateral: a wheel leaves the road when its load falls to 0 (default "
                        "of --method exact); bilateral: the paper's wheels glued to the road "
                        "(the only model of --method paper)")
    c = parser.add_argument_group("controller (the arm driven by torques instead of the servo "
                                  "constraint)")
    c.add_argument("--controller", default=None, choices=CONTROLLERS,
                   help="computed-torque:coupled (the full model), computed-torque:kinematic "
                        "(the vehicle's acceleration unknown to it), pd-gravity (PD with "
                        "gravity compensation) [default: none, perfect tracking]")
    c.add_argument("--kp", default=None, metavar="KP[,KP2[,KP3]]",
                   help="proportional gain, one value or one per joint: [1/s^2] for computed "
                        "torque, [N m/rad] for pd-gravity")
    c.add_argument("--kd", default=None, metavar="KD[,KD2[,KD3]]",
                   help="derivative gain, one value or one per joint: [1/s] for computed "
                        "torque, [N m s/rad] for pd-gravity")
    c.add_argument("--torque-limit", dest="torque_limit", default=None, metavar="T1,T2[,T3]",
                   help="clip tau_i to [-T_i, T_i] [N m] after the controller (one per arm "
                        "joint)")
    add_tool_angle_option(g)
    add_max_samples_option(g)
    g.add_argument("--csv", default=None, metavar="FILE",
                   help="write the samples as CSV (the folder must exist)")
    g.add_argument("--json", default=None, metavar="FILE",
                   help="write the result as JSON (the folder must exist)")
    g.add_argument("--quiet", action="store_true",
                   help="no progress bar (shown on stderr for runs longer than a few seconds)")


def cli_simulate(args) -> int:
    """Run one simulation and print its status and the range of the main quantities; exit
    status 0 when it finished, 3 when it stopped early (the message says why).

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm simulate``.
    """
    csv = check_output_option(args.csv, "--csv", "CSV file")
    js = check_output_option(args.json, "--json", "JSON file")
    check_distinct_outputs({"--csv": csv, "--json": js})
    p = params_from_args(args)
    task = task_with_tool_angle(args, task_from_args(args))
    model = model_from_args(args, p)
    road = road_from_spec(args.road) if args.road is not None else None
    if model is not None and road is not None:
        model = model.with_road(road)
    controller, limits = controller_from_args(args)
    r = simulate(task, p, t_end=args.t_end, interaction=args.interaction, elbow=args.elbow,
                 method=args.method, dt=args.dt, model=model, road=road, contact=args.contact,
                 max_samples=args.max_samples, progress=not args.quiet, controller=controller,
                 torque_limits=limits)
    if r.status == "contact_violated":
        print("WARNING: the wheel loads went negative: with bilateral contact the spring pulled "
              "the vehicle down; rerun with --contact unilateral to let the wheel leave the road")
    print(r)
    print(f"  status: {r.status} ({r.message})")
    print(f"  wall time {r.wall_time:.3f} s, {r.nfev} RHS evaluations")
    road_text = r.road.describe() if hasattr(r.road, "describe") else repr(r.road)
    print(f"  road: {road_text}; contact: {r.contact_model}")
    if r.lift_off is not None:
        print(f"  a wheel lifts off at t = {r.lift_off:.4g} s")
    if r.contact is not None and r.contact.events:
        air = r.contact.airborne_time
        print(f"  {len(r.contact.events)} contact events; airborne {air[0]:.4g} s (rear), "
              f"{air[1]:.4g} s (front)")
    ctrl = r.controller
    if ctrl is not None and r.t[-1] <= r.t[0]:
        print(f"  controller: {ctrl.description}; no tracking error: the run stopped at t = "
              f"{r.t[-1]:.4g} s, before a second sample")
    elif ctrl is not None:
        err = r.tracking_error()
        print(f"  controller: {ctrl.description}"
              + (f"; torque limits {ctrl.torque_limits} N m" if ctrl.limited else ""))
        print(f"  end-effector error over the last {err['window']:g} s: RMS {err['rms']:.4g} m,"
              f" max {err['max']:.4g} m (along {err['rms_along']:.3g} m, across "
              f"{err['rms_across']:.3g} m RMS)")
        if ctrl.saturated.any():
            frac = 100 * ctrl.saturated.mean(axis=0)
            print("  saturated " + ", ".join(f"{v:.1f} % (tau{j})" for j, v in
                                             enumerate(frac, start=1)) + " of the samples")
    if r.arm is not None:
        err = np.abs(r.arm.tool_angle_error)
        print(f"  arm joints {', '.join(r.arm.joints)}; tool angle held at "
              f"{r.arm.tool_angle_d:.6g} rad, max |error| {err.max() if err.size else 0.0:.3g} "
              "rad")
    margin, when = r.min_load_margin()
    print(f"  smallest wheel-load margin {margin:.4g} [{SIGNALS['load_margin'].unit}] at "
          f"t = {when:.4g} s")
    for name in SUMMARY + SUMMARY_JOINT3:
        sig = SIGNALS[name]
        if sig.values(r) is None:  # a third joint's quantity of a 2-joint run
            continue
        a = sig.display(r)
        if a.size:
            head = f"{name} [{sig.display_unit}]"
            print(f"  {head:16s} min {a.min(): .6g}  max {a.max(): .6g}")
    if csv is not None:
        print(f"wrote {r.to_csv(csv)}")
    if js is not None:
        print(f"wrote {r.to_json(js)}")
    return 0 if r.finished or r.status == "contact_violated" else 3
