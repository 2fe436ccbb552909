"""Command-line options shared by several ``pinmm`` commands, and their conversion to pinmm
objects: the task (``--example``, ``--alpha``, ``--beta``), the parameters (``--set``), the
model (``--urdf``, ``--joints``, ``--end-effector``), the sample budget (``--max-samples``),
and the value checks of argparse ``type=`` converters (one line, exit status 2, on error).
"""

from __future__ import annotations

import argparse
import math
import os

from .._checks import check_output_path
from ..errors import InputError
from ..params import Params
from ..simulate import MAX_SAMPLES as DEFAULT_MAX_SAMPLES
from ..system.model import MobileManipulator
from ..tasks import StraightLine, example_task

__all__ = ["add_param_options", "add_task_options", "add_model_options",
           "add_max_samples_option", "params_from_args", "task_from_args", "model_from_args",
           "check_output_option", "check_distinct_outputs", "positive_float", "finite_float",
           "positive_int", "joint_names", "NUMBER_LIST_OPTIONS", "join_negative_values"]

#: Options whose value is a comma-separated list of numbers that may start with '-' (argparse
#: would take ``-1,5`` for an option): :func:`join_negative_values` writes them ``--opt=-1,5``.
NUMBER_LIST_OPTIONS = ("--torque-limit", "--kp", "--kd")

# ------------------------------------------------------------------- argparse converters
def finite_float(text: str) -> float:
    """A finite number (argparse ``type=``).

    Args:
        text: the option's value as typed on the command line.

    Raises ``argparse.ArgumentTypeError`` (a one-line usage error, exit status 2) when ``text``
    is not a number or not finite.
    """
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be finite")
    return x


def positive_float(text: str) -> float:
    """A finite number > 0 (argparse ``type=``).

    Args:
        text: the option's value as typed on the command line.

    Raises ``argparse.ArgumentTypeError`` (exit status 2) unless ``text`` is a finite number
    > 0.
    """
    x = finite_float(text)
    if not x > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be > 0")
    return x


def positive_int(text: str) -> int:
    """An integer >= 1 (argparse ``type=``).

    Args:
        text: the option's value as typed on the command line.

    Raises ``argparse.ArgumentTypeError`` (exit status 2) unless ``text`` is an integer >= 1.
    """
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be an integer >= 1")
    return n


def joint_names(text: str) -> tuple[str, str]:
    """``NAME1,NAME2``: the URDF names of the shoulder (theta1) and elbow (theta2) joints
    (argparse ``type=``).

    Args:
        text: the option's value as typed, two non-empty names separated by a comma.

    Raises ``argparse.ArgumentTypeError`` (exit status 2) unless ``text`` holds exactly two
    non-empty names.
    """
    names = tuple(s.strip() for s in text.split(","))
    if len(names) != 2 or not all(names):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: give two joint names "
                                         "separated by a comma, e.g. shoulder,elbow")
    return names


# ------------------------------------------------------------------- option groups
def add_param_options(parser: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE`` (repeatable): override a field of :class:`pinmm.Params` [SI].

    Args:
        parser: the argparse (sub)parser or argument group the option is added to (its
            values go to ``args.assignments``, default ``[]``).
    """
    parser.add_argument("--set", dest="assignments", action="append", default=[],
                        metavar="NAME=VALUE",
                        help="override a parameter of Table I [SI units] (repeatable), "
                             "e.g. --set k1=1500")


def add_task_options(parser: argparse.ArgumentParser) -> None:
    """Options shared by the commands that simulate: task (--example, --alpha [-], --beta [m]
    in {S}), parameters (--set), --elbow, --no-interaction.

    Args:
        parser: the argparse (sub)parser the options are added to (as the group "task and
            parameters").
    """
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
    a user's URDF whose names may differ from pinmm's (theta1, theta2, end_effector).

    Args:
        parser: the argparse (sub)parser the options are added to (as the group "model").
    """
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
    (default :data:`pinmm.simulate.MAX_SAMPLES`, simulate's own).

    Args:
        parser: the argparse (sub)parser or argument group the option is added to.
    """
    parser.add_argument("--max-samples", dest="max_samples", type=positive_int,
                        default=DEFAULT_MAX_SAMPLES, metavar="N",
                        help="refuse a run of more than N output samples (t_end / dt + 1), "
                             f"with the estimated memory [default {DEFAULT_MAX_SAMPLES}]")


# ------------------------------------------------------------------- conversions
def params_from_args(args) -> Params:
    """Params with the ``--set`` overrides applied (Table I otherwise).

    Args:
        args: the parsed arguments (argparse.Namespace); ``args.assignments`` (the ``--set``
            values) may be missing or empty.
    """
    return Params.from_assignments(getattr(args, "assignments", []) or [])


def task_from_args(args) -> StraightLine:
    """The StraightLine chosen by --example / --alpha / --beta.

    Args:
        args: the parsed arguments (argparse.Namespace) with ``example`` (1 or 2), ``alpha``
            [-] and ``beta`` [m] in {S} (None: the example's own).
    """
    task = example_task(args.example)
    if args.alpha is not None or args.beta is not None:
        task = StraightLine(task.alpha if args.alpha is None else args.alpha,
                            task.beta if args.beta is None else args.beta, name="custom")
    return task


def model_from_args(args, params: Params, always: bool = False) -> MobileManipulator | None:
    """The MobileManipulator of ``--urdf`` / ``--joints`` / ``--end-effector`` for ``params``;
    None when none of them is given (the caller's default model), unless ``always``.

    Args:
        args: the parsed arguments (argparse.Namespace); ``urdf``, ``joints`` and
            ``end_effector`` may be missing or None.
        params: the parameters (Table I, SI units) the model is built from.
        always: build the model (pinmm's generated URDF) even when none of the three options
            is given (default False: return None then).
    """
    given = {name: getattr(args, name, None) for name in ("urdf", "joints", "end_effector")}
    given = {name: value for name, value in given.items() if value is not None}
    if not given and not always:
        return None
    return MobileManipulator(params, **given)


def join_negative_values(argv: list[str]) -> list[str]:
    """``argv`` with each ``OPTION VALUE`` of :data:`NUMBER_LIST_OPTIONS` whose VALUE starts
    with '-' and a digit or '.' written ``OPTION=VALUE`` (argparse then accepts it and the
    command checks the numbers, e.g. ``--torque-limit -1,5``).

    Args:
        argv: the command line without the program name.
    """
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else None
        if tok in NUMBER_LIST_OPTIONS and nxt is not None and len(nxt) > 1 and \
                nxt[0] == "-" and (nxt[1].isdigit() or nxt[1] == "."):
            out.append(f"{tok}={nxt}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def check_distinct_outputs(paths: dict) -> None:
    """Refuse two output options naming the same file (one would overwrite the other).

    Args:
        paths: {option as typed, e.g. "--csv": its checked path (pathlib.Path) or None}.

    Raises:
        InputError: naming both options and the file.
    """
    seen: dict = {}
    for option, path in paths.items():
        if path is None:
            continue
        key = os.path.realpath(path)
        if key in seen:
            raise InputError(f"{seen[key]} and {option} name the same file {str(path)!r}: one "
                             "would overwrite the other; give two paths")
        seen[key] = option


def check_output_option(path, option: str, what: str):
    """Check the output file given to ``option`` before any computation (None when not
    given); an empty path is an InputError, a missing folder an OutputError (nothing is
    created).

    Args:
        path: the file given to the option (str or path-like), or None when not given.
        option: the option's name as the user typed it, e.g. ``"--json"`` (for the message).
        what: what the file is, e.g. ``"JSON file"`` (for the message).

    Returns the checked path (pathlib.Path), or None when ``path`` is None.
    """
    if path is None:
        return None
    return check_output_path(path, f"{what} ({option})")
