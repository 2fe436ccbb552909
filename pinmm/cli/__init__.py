"""The ``pinmm`` command line.

    pinmm info                      model summary and vehicle-alone natural frequencies
    pinmm urdf --out FILE           write the URDF generated from the parameters
    pinmm simulate --example 1      one run; --csv / --json output
    pinmm sweep --method time       amplitudes against speed (Figs. 13-16)
    pinmm modes                     natural frequencies of the vehicle alone and coupled system
    pinmm reproduce --out DIR       every result of the paper's Section VI, with report.md
    pinmm view / pinmm animate      the meshcat browser view

Parameters are overridden with ``--set NAME=VALUE`` (SI units), e.g. ``--set k1=1500``.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ..errors import PinmmError

__all__ = ["main", "build_parser", "add_task_options", "task_from_args", "params_from_args"]


def add_task_options(parser: argparse.ArgumentParser, speed: bool = True) -> None:
    """Options shared by the commands that simulate: task, parameters, interaction, elbow."""
    g = parser.add_argument_group("task and parameters")
    g.add_argument("--example", type=int, choices=(1, 2), default=1,
                   help="the paper's Example 1 (Y = 1.2 m) or 2 (Y = 0.35 X + 0.4 m)")
    g.add_argument("--alpha", type=float, default=None, help="line slope (overrides --example)")
    g.add_argument("--beta", type=float, default=None, help="line intercept [m]")
    g.add_argument("--set", dest="assignments", action="append", default=[],
                   metavar="NAME=VALUE", help="override a parameter [SI], e.g. k1=1500")
    g.add_argument("--elbow", type=int, choices=(1, -1), default=1,
                   help="inverse-kinematics branch: +1 theta2 > 0 (default), -1 theta2 < 0")
    g.add_argument("--no-interaction", dest="interaction", action="store_false",
                   help="the vehicle alone, the arm following by kinematics")


def params_from_args(args):
    """Params with the ``--set`` overrides applied."""
    from ..params import Params
    return Params.from_assignments(getattr(args, "assignments", []) or [])


def task_from_args(args):
    """The StraightLine chosen by --example / --alpha / --beta."""
    from ..tasks import StraightLine, example_task
    task = example_task(args.example)
    if args.alpha is not None or args.beta is not None:
        task = StraightLine(task.alpha if args.alpha is None else args.alpha,
                            task.beta if args.beta is None else args.beta, name="custom")
    return task


def _cmd_info(args) -> int:
    from ..system.model import MobileManipulator
    p = params_from_args(args)
    mm = MobileManipulator(p)
    m = mm.model
    print("pinmm mobile manipulator")
    print(f"  URDF: {mm.urdf_source}")
    print(f"  joints: {list(m.names)[1:]}  (nq = {m.nq}, nv = {m.nv}); "
          "q = [x, y, psi, theta1, theta2]")
    print(f"  total mass: {sum(i.mass for i in m.inertias):g} kg "
          f"(m_B = {p.m_B:g}, m1 = {p.m1:g}, m2 = {p.m2:g})")
    print(f"  gravity: {m.gravity.linear.tolist()} m/s^2 (vehicle weight carried by the preload)")
    print(f"  static wheel loads: N1 = {p.static_preload[0]:.4g} N, N2 = {p.static_preload[1]:.4g} N")
    from ..linear import modes
    md = modes(None, p)
    fr = ", ".join(f"{f:.4g}" for f in md.natural_frequencies)
    cs = ", ".join(f"{v:.4g}" for v in md.critical_speeds)
    print(f"  vehicle alone: natural frequencies {fr} Hz; critical speeds v = f lambda {cs} m/s")
    return 0


def _cmd_urdf(args) -> int:
    from ..system.urdf import generate_urdf, write_urdf
    p = params_from_args(args)
    if args.out:
        path = write_urdf(args.out, p)
        print(f"wrote {path}")
    else:
        sys.stdout.write(generate_urdf(p))
    return 0


def _cmd_simulate(args) -> int:
    from ..simulate import simulate
    p = params_from_args(args)
    task = task_from_args(args)
    r = simulate(task, p, t_end=args.t_end, interaction=args.interaction, elbow=args.elbow,
                 method=args.method, dt=args.dt)
    print(r)
    print(f"  status: {r.status} ({r.message})")
    print(f"  wall time {r.wall_time:.3f} s, {r.nfev} RHS evaluations")
    if r.lift_off is not None:
        print(f"  a wheel lifts off at t = {r.lift_off:.4g} s")
    for name in ("y", "psi", "theta1", "theta2", "tau1", "tau2", "traction"):
        a = np.asarray(getattr(r, name))
        print(f"  {name:8s} min {a.min(): .6g}  max {a.max(): .6g}")
    if args.csv:
        print(f"wrote {r.to_csv(args.csv)}")
    if args.json:
        print(f"wrote {r.to_json(args.json)}")
    return 0 if r.finished else 3


def _cmd_sweep(args) -> int:
    from ..studies import sweep
    p = params_from_args(args)
    task = task_from_args(args)
    speeds = np.linspace(args.v_min, args.v_max, args.speeds)
    r = sweep(speeds, task, p, interaction=args.interaction, elbow=args.elbow,
              method=args.method, progress=not args.quiet)
    keys = [k for k in ("y", "psi", "theta1", "theta2", "tau1", "tau2") if k in r.amplitudes]
    print(f"# {r!r}; wall time {r.wall_time:.4f} s")
    print("# v [m/s]  " + "  ".join(f"{k} [{'deg' if k in ('psi', 'theta1', 'theta2') else ('m' if k == 'y' else 'N m')}]"
                                  for k in keys))
    for i, v in enumerate(r.speeds):
        vals = [np.degrees(r.amplitudes[k][i]) if k in ("psi", "theta1", "theta2")
                else r.amplitudes[k][i] for k in keys]
        print(f"{v:9.5f}  " + "  ".join(f"{x:.6g}" for x in vals))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(r.to_dict(), fh)
        print(f"# wrote {args.json}")
    failed = [(v, st) for v, st in zip(r.speeds, r.status) if st != "finished"]
    for v, st in failed:
        print(f"# v = {v:.5g} m/s: no amplitude (nan): {st}")
    return 3 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``pinmm`` command."""
    ap = argparse.ArgumentParser(prog="pinmm", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("info", help="model summary and natural frequencies")
    p.add_argument("--set", dest="assignments", action="append", default=[],
                   metavar="NAME=VALUE")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser("urdf", help="write the URDF generated from the parameters")
    p.add_argument("--out", default=None, help="output file (stdout when omitted)")
    p.add_argument("--set", dest="assignments", action="append", default=[],
                   metavar="NAME=VALUE")
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("simulate", help="simulate one run")
    add_task_options(p)
    p.add_argument("--t-end", type=float, default=10.0, help="duration [s]")
    p.add_argument("--dt", type=float, default=0.01, help="output sampling [s]")
    p.add_argument("--method", choices=("exact", "paper"), default="exact")
    p.add_argument("--csv", default=None, help="write the samples as CSV")
    p.add_argument("--json", default=None, help="write the result as JSON")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("sweep", help="steady-state amplitudes against speed (v_f = v)")
    add_task_options(p)
    p.add_argument("--method", choices=("time", "linear"), default="time")
    p.add_argument("--speeds", type=int, default=20, help="number of speeds")
    p.add_argument("--v-min", type=float, default=0.05, help="lowest speed [m/s]")
    p.add_argument("--v-max", type=float, default=1.0, help="highest speed [m/s]")
    p.add_argument("--json", default=None, help="write the sweep as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)

    from ..linear import add_modes_arguments, cli_modes
    from ..report import add_reproduce_arguments, cli_reproduce
    from ..viz import add_animate_arguments, add_view_arguments, cli_animate, cli_view
    for name, help_, add, func in (
            ("modes", "natural frequencies, damping, critical speeds", add_modes_arguments,
             cli_modes),
            ("reproduce", "reproduce the paper's Section VI into a folder",
             add_reproduce_arguments, cli_reproduce),
            ("view", "serve the meshcat view on localhost until Ctrl-C", add_view_arguments,
             cli_view),
            ("animate", "export the animation as a static HTML file", add_animate_arguments,
             cli_animate)):
        p = sub.add_parser(name, help=help_)
        add(p)
        p.set_defaults(func=func)
    return ap


def main(argv=None) -> int:
    """Entry point of the ``pinmm`` command; returns the exit status."""
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except PinmmError as exc:
        print(f"pinmm {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an output path that cannot be written
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(f"pinmm {args.command}: error: cannot write{where}: {exc.strerror or exc}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
