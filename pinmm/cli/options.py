"""Command-line options shared by several ``pinmm`` commands, and their conversion to pinmm
objects: the task (``--example``, ``--alpha``, ``--beta``, ``--tool-angle``), the parameters
(``--set``), the model (``--urdf``, ``--joints``, ``--end-effector``; a real arm: ``--arm``,
``--lock``, ``--mount-rpy``), the sample budget (``--max-samples``),
and the value checks of argparse ``type=`` converters (one line, exit status 2, on error).
"""

from __future__ import annotations

import argparse
import math
import os

from .._checks import check_output_path
from ..errors import InputError
from ..params import Params

# pinmm.simulate, the model and the tasks are imported where they are used: building the
# parser of ``pinmm --help`` or of a command that does not simulate needs none of them

__all__ = ["add_param_options", "add_task_options", "add_model_options",
           "add_max_samples_option", "add_tool_angle_option", "params_from_args",
           "task_from_args", "model_from_args", "arm_from_args", "task_with_tool_angle",
           "check_output_option", "check_distinct_outputs", "positive_float", "finite_float",
           "positive_int", "joint_names", "locked_joints", "three_floats", "NUMBER_LIST_OPTIONS",
           "join_negative_values"]

#: Options whose value is a comma-separated list of numbers that may start with '-' (argparse
#: would take ``-1,5`` for an option): :func:`join_negative_values` writes them ``--opt=-1,5``.
NUMBER_LIST_OPTIONS = ("--torque-limit", "--kp", "--kd", "--mount-rpy")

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


def joint_names(text: str) -> tuple[str, ...]:
    """``NAME1,NAME2[,NAME3]``: the URDF names of the arm's joints, shoulder first (argparse
    ``type=``): two for pinmm's own layout (theta1, theta2), two or three for ``--arm``.

    Args:
        text: the option's value as typed, two or three non-empty names separated by commas.

    Raises ``argparse.ArgumentTypeError`` (exit status 2) unless ``text`` holds two or three
    non-empty names.
    """
    names = tuple(s.strip() for s in text.split(","))
    if len(names) not in (2, 3) or not all(names):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: give two or three joint names "
                                         "separated by commas, e.g. shoulder,elbow")
    return names


def locked_joints(text: str) -> dict[str, float]:
    """``NAME=ANGLE,...``: joints of an ``--arm`` URDF locked at an angle [rad] (argparse
    ``type=``).

    Args:
        text: the option's value as typed, e.g. ``shoulder_pan_joint=0,wrist_2_joint=0``.

    Raises ``argparse.ArgumentTypeError`` (exit status 2) for an item that is not NAME=NUMBER
    with a finite number, or a name given twice.
    """
    out: dict[str, float] = {}
    for item in text.split(","):
        name, eq, value = item.partition("=")
        name = name.strip()
        try:
            angle = float(value)
        except ValueError:
            angle = math.nan
        if not eq or not name or not math.isfinite(angle):
            raise argparse.ArgumentTypeError(
                f"{item!r} is invalid: give NAME=ANGLE items [rad] separated by commas, e.g. "
                "shoulder_pan_joint=0,wrist_2_joint=0")
        if name in out:
            raise argparse.ArgumentTypeError(f"joint {name!r} is locked twice in {text!r}")
        out[name] = angle
    return out


def three_floats(text: str) -> tuple[float, float, float]:
    """``R,P,Y``: three finite numbers (argparse ``type=``), e.g. ``--mount-rpy -1.5708,0,0``.

    Args:
        text: the option's value as typed.

    Raises ``argparse.ArgumentTypeError`` (exit status 2) unless ``text`` holds three finite
    numbers separated by commas.
    """
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: give three finite numbers "
                                         "separated by commas, e.g. -1.5707963,0,0")
    return values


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
    """The model group: ``--urdf PATH``, ``--joints NAMES``, ``--end-effector NAME`` (the rigid
    bodies from a user's URDF laid out like pinmm's, names that may differ from theta1, theta2,
    end_effector), or a real arm's URDF mounted on the vehicle (``--arm PATH --joints NAMES
    --lock NAME=ANGLE,... --end-effector NAME --mount-rpy R,P,Y``, :meth:`pinmm.Arm.from_urdf`).

    Args:
        parser: the argparse (sub)parser the options are added to (as the group "model").
    """
    g = parser.add_argument_group("model")
    g.add_argument("--urdf", default=None, metavar="PATH",
                   help="URDF file of the rigid bodies (default: generated from the "
                        "parameters); its masses and lengths must match the parameters")
    g.add_argument("--arm", default=None, metavar="PATH",
                   help="URDF file of a real arm (e.g. a UR5), mounted at the arm base (c, e) "
                        "of the vehicle: its active joints are --joints, every other movable "
                        "joint is --lock'ed; the parameters' l1, l2, m1, m2 are ignored")
    g.add_argument("--joints", type=joint_names, default=None, metavar="NAME1,NAME2[,NAME3]",
                   help="names in the URDF of the arm's joints, shoulder first [default "
                        "theta1,theta2; with --arm: required, 2 or 3 joints]")
    g.add_argument("--lock", type=locked_joints, default=None, metavar="NAME=ANGLE,...",
                   help="with --arm: the other movable joints and their angles [rad]")
    g.add_argument("--mount-rpy", dest="mount_rpy", type=three_floats, default=None,
                   metavar="R,P,Y",
                   help="with --arm: roll, pitch, yaw [rad] of the arm's root link in the "
                        "vehicle frame {B}, so that the active axes are along Z [default 0,0,0]")
    g.add_argument("--end-effector", dest="end_effector", default=None, metavar="NAME",
                   help="name in the URDF of the end-effector link or frame "
                        "[default end_effector; with --arm: tool0]")


def add_tool_angle_option(parser: argparse.ArgumentParser) -> None:
    """``--tool-angle RAD``: the tool angle phi_d [rad] in {S} that an ``--arm`` of 3 joints
    holds (:meth:`pinmm.StraightLine.with_tool_angle`; a finite number).

    Args:
        parser: the argparse (sub)parser or argument group the option is added to (its value
            goes to ``args.tool_angle``, default None).
    """
    parser.add_argument("--tool-angle", dest="tool_angle", type=finite_float, default=None,
                        metavar="RAD",
                        help="the tool angle phi_d [rad] in {S} that an --arm of 3 joints "
                             "holds (default: its value at the arm's zero joint angles, "
                             "vehicle level)")


def add_max_samples_option(parser: argparse.ArgumentParser) -> None:
    """``--max-samples N``: refuse a simulation that would hold more output samples
    (default :data:`pinmm.simulate.MAX_SAMPLES`, simulate's own).

    Args:
        parser: the argparse (sub)parser or argument group the option is added to.
    """
    from ..simulate import MAX_SAMPLES
    parser.add_argument("--max-samples", dest="max_samples", type=positive_int,
                        default=MAX_SAMPLES, metavar="N",
                        help="refuse a run of more than N output samples (t_end / dt + 1), "
                             f"with the estimated memory [default {MAX_SAMPLES}]")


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
            [-] and ``beta`` [m] in {S} (None: the example's own; ``alpha`` missing for a
            command without --alpha, e.g. ``pinmm modes``).
    """
    from ..tasks import StraightLine, example_task
    task = example_task(args.example)
    alpha, beta = getattr(args, "alpha", None), args.beta
    if alpha is not None or beta is not None:
        task = StraightLine(task.alpha if alpha is None else alpha,
                            task.beta if beta is None else beta, name="custom")
    return task


def task_with_tool_angle(args, task):
    """``task`` (a :class:`pinmm.StraightLine`) with the ``--tool-angle`` [rad] of ``args``
    when given (else unchanged).

    Args:
        args: the parsed arguments (argparse.Namespace); ``args.tool_angle`` may be missing.
        task: the line in {S}.
    """
    angle = getattr(args, "tool_angle", None)
    return task if angle is None else task.with_tool_angle(angle)


def arm_from_args(args, params: Params, command: str):
    """The real arm of ``--arm ...`` (:class:`pinmm.Arm`, :func:`model_from_args`), or None
    when no model option is given: for the commands that take an arm, not a whole model.

    Args:
        args: the parsed arguments (argparse.Namespace) with the options of
            :func:`add_model_options`.
        params: the parameters (SI units) the model is checked with.
        command: the command's name, e.g. ``"sweep"`` (for the message).

    Raises:
        InputError: ``--urdf``, or ``--joints`` / ``--end-effector`` without ``--arm``; as
            :func:`model_from_args`.
    """
    if getattr(args, "arm", None) is None and any(
            getattr(args, name, None) is not None for name in ("urdf", "joints", "end_effector")):
        raise InputError(f"pinmm {command} takes a real arm (--arm PATH --joints ...), not a "
                         "whole model (--urdf, or --joints / --end-effector without --arm)")
    mm = model_from_args(args, params)
    return None if mm is None else mm.arm


def model_from_args(args, params: Params, always: bool = False) -> MobileManipulator | None:
    """The MobileManipulator of the model options for ``params``: a real arm with ``--arm``
    (:meth:`pinmm.Arm.from_urdf`), else ``--urdf`` / ``--joints`` / ``--end-effector``; None
    when none of them is given (the caller's default model), unless ``always``.

    Args:
        args: the parsed arguments (argparse.Namespace); the options of
            :func:`add_model_options` may be missing or None.
        params: the parameters (Table I, SI units) the model is built from.
        always: build the model (pinmm's generated URDF) even when no model option is given
            (default False: return None then).

    Raises:
        InputError: ``--arm`` together with ``--urdf``, or without ``--joints``; ``--lock`` or
            ``--mount-rpy`` without ``--arm``.
    """
    from ..system.arm import Arm
    from ..system.model import MobileManipulator
    names = ("urdf", "arm", "joints", "lock", "mount_rpy", "end_effector")
    given = {name: getattr(args, name, None) for name in names}
    given = {name: value for name, value in given.items() if value is not None}
    if "arm" not in given:
        stray = [f"--{name.replace('_', '-')}" for name in ("lock", "mount_rpy") if name in given]
        if stray:
            raise InputError(f"{' and '.join(stray)} apply to a real arm's URDF: give it with "
                             "--arm PATH")
        if not given and not always:
            return None
        return MobileManipulator(params, **given)
    if "urdf" in given:
        raise InputError("--arm and --urdf exclude each other: --urdf is a whole model laid out "
                         "like pinmm's, --arm a real arm mounted on the vehicle")
    if "joints" not in given:
        raise InputError("--arm needs --joints NAME1,NAME2[,NAME3]: the arm's active joints, "
                         "shoulder first (lock the others with --lock NAME=ANGLE,...)")
    arm = Arm.from_urdf(given["arm"], joints=given["joints"],
                        end_effector=given.get("end_effector", "tool0"),
                        locked=given.get("lock"), mount_rpy=given.get("mount_rpy", (0, 0, 0)))
    return MobileManipulator(params, arm=arm)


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
