"""Command-line options shared by several ``pinmm`` commands, and their conversion to pinmm
objects: the task (``--example``, ``--alpha``, ``--beta``), the parameters (``--set``), the
model (``--urdf``, ``--joints``, ``--end-effector``), the sample budget (``--max-samples``),
and the value checks of argparse ``type=`` converters (one line, exit status 2, on error).
"""

from __future__ import annotations

import argparse
import math

from .._checks import check_output_path
from ..params import Params
from ..simulate import MAX_SAMPLES as DEFAULT_MAX_SAMPLES
from ..system.model import MobileManipulator
from ..tasks import StraightLine, example_task

__all__ = ["add_param_options", "add_task_options", "add_model_options",
           "add_max_samples_option", "params_from_args", "task_from_args", "model_from_args",
           "check_output_option", "positive_float", "finite_float", "positive_int",
           "joint_names"]

# ------------------------------------------------------------------- argparse converters
def finite_float(text: str) -> float:
    """A finite number (argparse ``type=``)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be finite")
    return x


def positive_float(text: str) -> float:
    """A finite number > 0 (argparse ``type=``)."""
    x = finite_float(text)
    if not x > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be > 0")
    return x


def positive_int(text: str) -> int:
    """An integer >= 1 (argparse ``type=``)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be an integer >= 1")
    return n


def joint_names(text: str) -> tuple[str, str]:
    """``NAME1,NAME2``: the URDF names of the shoulder (theta1) and elbow (theta2) joints."""
    names = tuple(s.strip() for s in text.split(","))
    if len(names) != 2 or not all(names):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: give two joint names "
                                         "separated by a comma, e.g. shoulder,elbow")
    return names


# ------------------------------------------------------------------- option groups
def add_param_options(parser: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE`` (repeatable): override a field of :class:`pinmm.Params` [SI]."""
    parser.add_argument("--set", dest="assignments", action="append", default=[],
                        metavar="NAME=VALUE",
                        help="override a parameter of Table I [SI units] (repeatable), "
                             "e.g. --set k1=1500")


def add_task_options(parser: argparse.ArgumentParser) -> None:
    """Options shared by the commands that simulate: task (--example, --alpha, --beta),
    parameters (--set), --elbow, --no-interaction."""
    g = parser.add_argument_group("task and parameters")
    g.add_argument("--example", type=int, choices=(1, 2), default=1,
                   help="the paper's Example 1 (Y = 1.2 m) or 2 (Y = 0.35 X + 0.4 m)")
    g.add_argument("--alpha", type=finite_float, default=None,
                   help="line slope [-] (overrides --example)")
    g.add_argument("--beta", type=finite_float, default=None, help="line intercept [m] in {S}")
    add_param_options(g)
    g.add_argument("--elbow", type=int, choices=(1, -1), default=1,
                   help="inverse-kinematics branch: +1 theta2 > 0 (default), -1 theta2 < 0")
    g.add_argument("--no-interaction", dest="interaction", action="store_false",
                   help="the vehicle alone, the arm following by kinematics")


def add_model_options(parser: argparse.ArgumentParser) -> None:
    """``--urdf PATH``, ``--joints NAME1,NAME2``, ``--end-effector NAME``: the rigid bodies from
    a user's URDF whose names may differ from pinmm's (theta1, theta2, end_effector)."""
    g = parser.add_argument_group("model")
    g.add_argument("--urdf", default=None, metavar="PATH",
                   help="URDF file of the rigid bodies (default: generated from the "
                        "parameters); its masses and lengths must match the parameters")
    g.add_argument("--joints", type=joint_names, default=None, metavar="NAME1,NAME2",
                   help="names in the URDF of the joints theta1 (shoulder) and theta2 (elbow) "
                        "[default theta1,theta2]")
    g.add_argument("--end-effector", dest="end_effector", default=None, metavar="NAME",
                   help="name in the URDF of the end-effector link or frame "
                        "[default end_effector]")


def add_max_samples_option(parser: argparse.ArgumentParser) -> None:
    """``--max-samples N``: refuse a simulation that would hold more output samples
    (default :data:`pinmm.simulate.MAX_SAMPLES`, simulate's own)."""
    parser.add_argument("--max-samples", dest="max_samples", type=positive_int,
                        default=DEFAULT_MAX_SAMPLES, metavar="N",
                        help="refuse a run of more than N output samples (t_end / dt + 1), "
                             f"with the estimated memory [default {DEFAULT_MAX_SAMPLES}]")


# ------------------------------------------------------------------- conversions
def params_from_args(args) -> Params:
    """Params with the ``--set`` overrides applied (Table I otherwise)."""
    return Params.from_assignments(getattr(args, "assignments", []) or [])


def task_from_args(args) -> StraightLine:
    """The StraightLine chosen by --example / --alpha / --beta."""
    task = example_task(args.example)
    if args.alpha is not None or args.beta is not None:
        task = StraightLine(task.alpha if args.alpha is None else args.alpha,
                            task.beta if args.beta is None else args.beta, name="custom")
    return task


def model_from_args(args, params: Params, always: bool = False) -> MobileManipulator | None:
    """The MobileManipulator of ``--urdf`` / ``--joints`` / ``--end-effector`` for ``params``;
    None when none of them is given (the caller's default model), unless ``always``."""
    given = {name: getattr(args, name, None) for name in ("urdf", "joints", "end_effector")}
    given = {name: value for name, value in given.items() if value is not None}
    if not given and not always:
        return None
    return MobileManipulator(params, **given)


def check_output_option(path, option: str, what: str):
    """Check the output file given to ``option`` before any computation (None when not
    given); an empty path is an InputError, a missing folder an OutputError (nothing is
    created)."""
    if path is None:
        return None
    return check_output_path(path, f"{what} ({option})")
