"""``pinmm modes``: natural frequencies [Hz], damping ratios and critical speeds [m/s] of the
vehicle alone and of the coupled system (from the public :mod:`pinmm.linear` functions), the
paper's arm or a real arm from a URDF (``--arm PATH --joints ...``; ``--tool-angle`` for
3 joints)."""

from __future__ import annotations

import argparse
import json

from .._checks import output_path
from ..linear import modes
from .options import (add_model_options, add_param_options, add_tool_angle_option,
                      check_output_option, finite_float, model_from_args, params_from_args,
                      task_from_args, task_with_tool_angle)

__all__ = ["add_modes_arguments", "cli_modes"]


def add_modes_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pinmm modes``: ``--example``, ``--beta`` [m] (a level line Y = beta in
    {S}), ``--tool-angle`` [rad], ``--elbow``, ``--set NAME=VALUE`` (SI units, e.g. k1
    [N/m]), ``--json FILE`` and the model options (:func:`pinmm.cli.options.add_model_options`:
    ``--arm PATH --joints ...`` for a real arm).

    Args:
        parser: the argparse (sub)parser the options are added to.
    """
    parser.add_argument("--example", type=int, choices=(1, 2), default=1,
                        help="the paper's example task (1: Y = 1.2 m; 2 is not level and "
                             "cannot be linearised) [default 1]")
    parser.add_argument("--beta", type=finite_float, default=None, metavar="M",
                        help="the level line Y = beta [m] in {S} instead of the example's")
    add_tool_angle_option(parser)
    parser.add_argument("--elbow", type=int, choices=(1, -1), default=1,
                        help="inverse-kinematics branch: +1 (theta2 > 0) or -1 [default +1]")
    add_param_options(parser)
    parser.add_argument("--json", dest="json_path", default=None, metavar="FILE",
                        help="also write the modes as JSON to FILE (the folder must exist)")
    add_model_options(parser)


def cli_modes(args) -> int:
    """Print the modes of the vehicle alone and of the coupled system. The tracking speed is
    set to the travel speed (v_f = v; the modes do not depend on v). Returns 0; pinmm errors
    (e.g. Example 2, which is not level) propagate as :class:`pinmm.InputError`.

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm modes``.
    """
    js = check_output_option(getattr(args, "json_path", None), "--json", "JSON file")
    params = params_from_args(args)
    task = task_with_tool_angle(args, task_from_args(args)).with_speed(params.v)
    model = model_from_args(args, params)
    alone = modes(None, params)
    coupled = modes(task, params, interaction=True, elbow=args.elbow, model=model)
    print(alone.table())
    print()
    print(coupled.table())
    if js is not None:
        with output_path(js, "JSON file") as path:
            extra = {} if model is None or model.arm is None else \
                {"arm": repr(model.arm), "task": task.describe()}
            path.write_text(json.dumps({"params": params.to_dict(), "example": args.example,
                                        "elbow": args.elbow, **extra,
                                        "vehicle_alone": alone.to_dict(),
                                        "coupled": coupled.to_dict()}, indent=2))
        print(f"\nwrote {path}")
    return 0
