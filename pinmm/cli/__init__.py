"""The ``pinmm`` command line.

    pinmm info                      model summary and vehicle-alone natural frequencies
    pinmm urdf --out FILE           write the URDF generated from the parameters
    pinmm export mujoco --out FILE  the model as MuJoCo's MJCF (qpos = pinmm's q)
    pinmm simulate --example 1      one run; --csv / --json output
    pinmm sweep --method time       amplitudes against speed (Figs. 13-16)
    pinmm modes                     natural frequencies of the vehicle alone and coupled system
    pinmm reproduce --out DIR       every result of the paper's Section VI, with report.md
    pinmm view / pinmm animate      the meshcat browser view
    pinmm study SPEC.toml --out DIR a parameter study (grid of runs, table, plots; Dask too)
    pinmm design                    the live design page (viser, an optional extra)

Parameters are overridden with ``--set NAME=VALUE`` (SI units), e.g. ``--set k1=1500``.
Output files (--csv, --json, --out, --html) must go into an existing folder: pinmm creates
no folders, except the one given to ``--out`` of ``pinmm reproduce`` and ``pinmm study``.

Exit status: 0 done; 2 a usage error or an invalid input, parameter or output path (one line
on stderr); 3 a run or sweep that stopped early (stdout says why); 1 an internal error (one
line; set PINMM_DEBUG=1 for the traceback); 130 interrupted; 141 (128 + SIGPIPE, as a program
ended by SIGPIPE) the reader of stdout went away, e.g. `pinmm sweep | head -1`: nothing more
is printed, on stdout or stderr.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback

from ..errors import PinmmError
from .export import add_export_arguments, cli_export
from .info import add_info_arguments, add_urdf_arguments, cli_info, cli_urdf
from .modes import add_modes_arguments, cli_modes
from .options import add_task_options, join_negative_values, params_from_args, task_from_args
from .simulate import add_simulate_arguments, cli_simulate
from .study import STUDY_HELP, add_study_arguments, cli_study
from .sweep import add_sweep_arguments, cli_sweep

__all__ = ["main", "build_parser", "add_task_options", "task_from_args", "params_from_args",
           "EXIT_BROKEN_PIPE"]

#: Exit status when stdout's reader closes the pipe (128 + SIGPIPE, the shell's status of a
#: program ended by SIGPIPE).
EXIT_BROKEN_PIPE = 141


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr (exit status 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``pinmm`` command."""
    ap = _Parser(prog="pinmm", description=__doc__.replace("``", ""),
                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    commands = [
        ("info", "model summary and natural frequencies", add_info_arguments, cli_info),
        ("urdf", "write the URDF generated from the parameters", add_urdf_arguments, cli_urdf),
        ("export", "write the model in another tool's format (mujoco: MJCF)",
         add_export_arguments, cli_export),
        ("simulate", "simulate one run", add_simulate_arguments, cli_simulate),
        ("sweep", "steady-state amplitudes against speed (v_f = v)", add_sweep_arguments,
         cli_sweep),
        ("modes", "natural frequencies, damping, critical speeds", add_modes_arguments,
         cli_modes),
        ("study", STUDY_HELP, add_study_arguments, cli_study)]
    from .reproduce import add_reproduce_arguments, cli_reproduce
    from .view import add_animate_arguments, add_view_arguments, cli_animate, cli_view
    commands += [
        ("reproduce", "reproduce the paper's Section VI into a folder", add_reproduce_arguments,
         cli_reproduce),
        ("view", "serve the meshcat view on localhost until Ctrl-C", add_view_arguments,
         cli_view),
        ("animate", "export the animation as a static HTML file", add_animate_arguments,
         cli_animate)]
    from .design import DESIGN_COMMAND  # viser (optional) is imported only when it runs
    commands.append(DESIGN_COMMAND)
    for name, help_, add, func in commands:
        p = sub.add_parser(name, help=help_, description=help_)
        add(p)
        p.set_defaults(func=func)
    return ap


def _one_line(text) -> str:
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


def main(argv=None) -> int:
    """Entry point of the ``pinmm`` command; returns the exit status.

    0 success; 2 a usage error or any :class:`pinmm.PinmmError` (bad parameter, input, file,
    unreachable task...) or an output file that cannot be written, printed as one line on
    stderr; 3 a run or sweep that stopped early (said on stdout); 1 an unexpected error (one
    line, "internal error; please report"); 130 interrupted; :data:`EXIT_BROKEN_PIPE` (141)
    quietly when stdout is a pipe whose reader has gone (``| head -1``): the rest of the
    output goes to os.devnull, as the Python documentation advises (signal module, "Note on
    SIGPIPE"). ``PINMM_DEBUG=1`` in the environment adds the traceback to the error line.

    Args:
        argv: the command line without the program name (default None: sys.argv[1:]).
    """
    where = "pinmm"
    try:
        ap = build_parser()
        try:
            args = ap.parse_args(join_negative_values(sys.argv[1:] if argv is None
                                                      else list(argv)))
        except SystemExit as exc:  # --help (0) or a usage error, already printed (2)
            return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        where = f"pinmm {args.command}"
        status = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return status
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:
        print(f"{where}: interrupted", file=sys.stderr)
        return 130
    except PinmmError as exc:
        _debug()
        print(f"{where}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # the system refused a file operation that pinmm did not wrap
        _debug()
        print(f"{where}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:
        _debug()
        print(f"{where}: error: {type(exc).__name__}: {_one_line(exc)} "
              "(internal error; please report)", file=sys.stderr)
        return 1


def _silence_stdout() -> None:
    """Send what is left of stdout to os.devnull, so that flushing it at exit raises nothing
    (stdout's reader has closed the pipe)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a real file (e.g. captured)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


def _debug() -> None:
    """Print the traceback of the exception being handled when PINMM_DEBUG=1."""
    if os.environ.get("PINMM_DEBUG") == "1":
        traceback.print_exc()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
