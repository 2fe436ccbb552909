"""``pinmm info`` (model summary and vehicle-alone natural frequencies) and ``pinmm urdf``
(the URDF generated from the parameters)."""

from __future__ import annotations

import argparse
import sys

from ..linear import modes
from ..system.urdf import generate_urdf, write_urdf
from .options import add_model_options, add_param_options, model_from_args, params_from_args

__all__ = ["add_info_arguments", "cli_info", "add_urdf_arguments", "cli_urdf"]


def add_info_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pinmm info``: ``--set NAME=VALUE`` and the model options.

    Args:
        parser: the argparse (sub)parser the options are added to.
    """
    add_param_options(parser)
    add_model_options(parser)


def cli_info(args) -> int:
    """Print the model (URDF source, joints, masses [kg], gravity [m/s^2] in {S}, static wheel
    loads [N]) and the vehicle-alone natural frequencies [Hz] and critical speeds [m/s].

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm info``.

    Returns the exit status (0).
    """
    p = params_from_args(args)
    mm = model_from_args(args, p, always=True)
    m = mm.model
    print("pinmm mobile manipulator")
    print(f"  URDF: {mm.urdf_source}")
    print(f"  joints: {list(m.names)[1:]}  (nq = {m.nq}, nv = {m.nv}); "
          f"q = [{', '.join(mm.coordinates)}]")
    arm = (f"m1 = {p.m1:g}, m2 = {p.m2:g}" if mm.arm is None else
           f"arm {mm.arm.mass:g} kg from {mm.arm.source}; l1, l2, m1, m2 ignored")
    print(f"  total mass (vehicle and arm): {mm.total_mass:g} kg (m_B = {p.m_B:g}, {arm})")
    print(f"  gravity: {m.gravity.linear.tolist()} m/s^2 (vehicle weight carried by the preload)")
    n1, n2 = p.static_preload
    print(f"  static wheel loads of the vehicle alone (the preload, m_B g = {n1 + n2:.4g} N; "
          f"the arm's weight {mm.total_mass - p.m_B:g} kg comes on top, by its pose): "
          f"N1 = {n1:.4g} N, N2 = {n2:.4g} N")
    md = modes(None, p)
    fr = ", ".join(f"{f:.4g}" for f in md.natural_frequencies)
    cs = ", ".join(f"{v:.4g}" for v in md.critical_speeds)
    print(f"  vehicle alone: natural frequencies {fr} Hz; critical speeds v = f lambda {cs} m/s")
    return 0


def add_urdf_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pinmm urdf``: ``--out FILE`` and ``--set NAME=VALUE``.

    Args:
        parser: the argparse (sub)parser the options are added to.
    """
    parser.add_argument("--out", default=None, metavar="FILE",
                        help="output file, in an existing folder (stdout when omitted)")
    add_param_options(parser)


def cli_urdf(args) -> int:
    """Write (``--out``) or print the URDF generated from the parameters.

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm urdf``; ``args.out`` is the
            file to write (None: the URDF goes to stdout).

    Returns the exit status (0).
    """
    p = params_from_args(args)
    if args.out is not None:
        print(f"wrote {write_urdf(args.out, p)}")
    else:
        sys.stdout.write(generate_urdf(p))
    return 0
