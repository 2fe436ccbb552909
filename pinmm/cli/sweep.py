"""``pinmm sweep``: steady-state amplitudes against travel speed (the paper's Figs. 13-16), of
the paper's arm or of a real arm from a URDF (``--arm PATH --joints ...``; ``--tool-angle``
for 3 joints)."""

from __future__ import annotations

import argparse
import json

import numpy as np

from .._checks import check_size, output_path
from ..errors import InputError
from ..signals import SIGNALS
from ..studies import sweep
from .options import (add_max_samples_option, add_model_options, add_task_options,
                      add_tool_angle_option, arm_from_args, check_output_option,
                      params_from_args, positive_float, positive_int, task_from_args,
                      task_with_tool_angle)

__all__ = ["add_sweep_arguments", "cli_sweep", "DEFAULT_MAX_SPEEDS", "failed_speeds"]

#: Default of ``--max-speeds``: more speeds must be asked for explicitly (the linear method
#: holds a few hundred bytes per speed, the time method runs one simulation per speed).
DEFAULT_MAX_SPEEDS = 100_000
#: Amplitudes printed, in this order, in the signal registry's display unit (angles in
#: degrees, as ``pinmm simulate`` prints them); theta3, tau3 for an --arm of 3 joints.
COLUMNS = ("y", "psi", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3")


def add_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pinmm sweep``: the task options, --tool-angle [rad], --method, --speeds,
    --max-speeds, --v-min [m/s], --v-max [m/s], --json, --max-samples, --quiet, and a real
    arm (``--arm PATH --joints ... --lock ... --mount-rpy ... --end-effector ...``;
    ``--urdf`` is refused).

    Args:
        parser: the argparse (sub)parser the options are added to.
    """
    add_task_options(parser)
    add_model_options(parser)
    g = parser.add_argument_group("sweep")
    g.add_argument("--method", choices=("time", "linear"), default="time",
                   help="time: one simulation per speed; linear: the frequency response of "
                        "the linearised model [default time]")
    g.add_argument("--speeds", type=positive_int, default=20, metavar="N",
                   help="number of speeds, evenly spaced from --v-min to --v-max [default 20]")
    g.add_argument("--max-speeds", dest="max_speeds", type=positive_int,
                   default=DEFAULT_MAX_SPEEDS, metavar="N",
                   help=f"refuse more than N speeds [default {DEFAULT_MAX_SPEEDS}]")
    g.add_argument("--v-min", type=positive_float, default=0.05, metavar="M_PER_S",
                   help="lowest speed [m/s] [default 0.05]")
    g.add_argument("--v-max", type=positive_float, default=1.0, metavar="M_PER_S",
                   help="highest speed [m/s] [default 1]")
    add_tool_angle_option(g)
    g.add_argument("--json", default=None, metavar="FILE",
                   help="write the sweep as JSON (the folder must exist)")
    add_max_samples_option(g)
    g.add_argument("--quiet", action="store_true", help="no progress bar")


def failed_speeds(result) -> list[tuple[float, str]]:
    """(speed [m/s], why) of each speed without a finite amplitude. A speed fails when one of
    its amplitudes is not finite; the reason is its status when that is not "finished".

    Args:
        result: the sweep (:class:`pinmm.SweepResult`): its ``speeds`` [m/s], ``amplitudes``
            and per-speed ``status``.
    """
    failed = []
    for i, v in enumerate(result.speeds):
        bad = [k for k, a in result.amplitudes.items() if not np.isfinite(a[i])]
        if bad:
            st = result.status[i] if i < len(result.status) else "finished"
            why = st if st != "finished" else f"non-finite amplitude of {', '.join(bad)}"
            failed.append((float(v), why))
    return failed


def cli_sweep(args) -> int:
    """Print the amplitudes (y [m], psi, theta1, theta2 [deg], tau1, tau2 [N m]; theta3, tau3
    for an --arm of 3 joints) per speed;
    exit status 0, or 3 when a speed has no amplitude (each such speed is listed, with why).

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm sweep``.
    """
    check_size(args.speeds, args.max_speeds, "speeds", limit_name="--max-speeds",
               subject="the sweep", detail=f"--speeds {args.speeds}")
    if args.v_min > args.v_max:
        raise InputError(f"--v-min {args.v_min:g} m/s is above --v-max {args.v_max:g} m/s")
    js = check_output_option(args.json, "--json", "JSON file")
    p = params_from_args(args)
    task = task_with_tool_angle(args, task_from_args(args))
    arm = arm_from_args(args, p, "sweep")
    speeds = np.linspace(args.v_min, args.v_max, args.speeds)
    r = sweep(speeds, task, p, interaction=args.interaction, elbow=args.elbow,
              method=args.method, progress=not args.quiet, max_samples=args.max_samples,
              arm=arm)
    keys = [k for k in COLUMNS if k in r.amplitudes]
    sigs = [SIGNALS[k] for k in keys]
    print(f"# sweep: method {r.method}, interaction {r.interaction}, {r.speeds.size} speeds "
          f"in [{r.speeds.min():g}, {r.speeds.max():g}] m/s; amplitudes (half peak-to-peak) "
          f"of {', '.join(keys)}; wall time {r.wall_time:.4f} s")
    print("# v [m/s]  " + "  ".join(f"{s.name} [{s.display_unit}]" for s in sigs))
    for i, v in enumerate(r.speeds):
        vals = [s.display_scale * r.amplitudes[s.name][i] for s in sigs]
        print(f"{v:9.5f}  " + "  ".join(f"{x:.6g}" for x in vals))
    if js is not None:
        with output_path(js, "JSON file") as path:
            path.write_text(json.dumps(r.to_dict()))
        print(f"# wrote {path}")
    failed = failed_speeds(r)
    for v, why in failed:
        print(f"# v = {v:.5g} m/s: no amplitude (nan): {why}")
    return 3 if failed else 0
