"""``pinmm export mujoco --out model.xml``: the model in another tool's format (MuJoCo's MJCF,
:mod:`pinmm.system.mjcf`), written from the Pinocchio model of the parameters (``--set``) and
the model options (``--urdf`` ..., :func:`pinmm.cli.options.add_model_options`)."""

from __future__ import annotations

import argparse
import sys

from ..system.mjcf import actuator_names, to_mjcf, write_mjcf
from .options import (add_model_options, add_param_options, check_output_option,
                      model_from_args, params_from_args, positive_float)

__all__ = ["add_export_arguments", "cli_export", "EXPORT_FORMATS"]

#: The formats of ``pinmm export``.
EXPORT_FORMATS = ("mujoco",)


def add_export_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pinmm export``: the format (``mujoco``), ``--out FILE``, ``--kv`` [N s/m],
    ``--timestep`` [s], ``--set NAME=VALUE`` and the model options.

    Args:
        parser: the argparse (sub)parser the options are added to.
    """
    parser.add_argument("format", choices=EXPORT_FORMATS,
                        help="mujoco: an MJCF file (MuJoCo's qpos = pinmm's q)")
    parser.add_argument("--out", default=None, metavar="FILE",
                        help="output file, in an existing folder (stdout when omitted)")
    parser.add_argument("--kv", type=positive_float, default=None, metavar="N_S_PER_M",
                        help="gain of the x velocity actuator [N s/m] (default 100 per kg of "
                             "total mass: a 0.01 s lag)")
    parser.add_argument("--timestep", type=positive_float, default=1e-3, metavar="S",
                        help="MuJoCo's time step [s] [default 0.001]")
    add_param_options(parser)
    add_model_options(parser)


def cli_export(args) -> int:
    """Write (``--out``) or print the model in the chosen format.

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm export``.

    Returns the exit status (0).
    """
    out = check_output_option(args.out, "--out", "MJCF file")
    p = params_from_args(args)
    mm = model_from_args(args, p, always=True)
    options = {"kv": args.kv, "timestep": args.timestep}
    if out is None:
        sys.stdout.write(to_mjcf(mm, **options))
        return 0
    path = write_mjcf(mm, out, **options)
    print(f"wrote {path}: MuJoCo model, qpos = pinmm's q ({mm.model.nv} coordinates), "
          f"actuators {', '.join(actuator_names(mm))}")
    return 0
