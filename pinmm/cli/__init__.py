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
from .options import add_task_options, join_negative_values, params_from_args, task_from_args

__all__ = ["main", "build_parser", "add_task_options", "task_from_args", "params_from_args",
           "EXIT_BROKEN_PIPE", "COMMANDS"]

#: Exit status when stdout's reader closes the pipe (128 + SIGPIPE, the shell's status of a
#: program ended by SIGPIPE).
EXIT_BROKEN_PIPE = 141


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr (exit status 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


#: The commands: (name, help, module of pinmm.cli, the function adding its options, the
#: function running it). A command's module is imported only when that command is parsed or
#: run (its options and its handler need the heavy parts of pinmm; ``pinmm --help`` needs
#: none of them).
COMMANDS = (
    ("info", "model summary and natural frequencies", "info", "add_info_arguments",
     "cli_info"),
    ("urdf", "write the URDF generated from the parameters", "info", "add_urdf_arguments",
     "cli_urdf"),
    ("export", "write the model in another tool's format (mujoco: MJCF)", "export",
     "add_export_arguments", "cli_export"),
    ("simulate", "simulate one run", "simulate", "add_simulate_arguments", "cli_simulate"),
    ("sweep", "steady-state amplitudes against speed (v_f = v)", "sweep",
     "add_sweep_arguments", "cli_sweep"),
    ("modes", "natural frequencies, damping, critical speeds", "modes", "add_modes_arguments",
     "cli_modes"),
    ("study", "a parameter study from a TOML spec (grid of runs, table, plots)", "study",
     "add_study_arguments", "cli_study"),
    ("reproduce", "reproduce the paper's Section VI into a folder", "reproduce",
     "add_reproduce_arguments", "cli_reproduce"),
    ("view", "serve the meshcat view on localhost until Ctrl-C", "view", "add_view_arguments",
     "cli_view"),
    ("animate", "export the animation as a static HTML file", "view", "add_animate_arguments",
     "cli_animate"),
    ("design", "the live design page (viser) on localhost until Ctrl-C", "design",
     "add_design_arguments", "cli_design"))

#: The command functions of :data:`COMMANDS` -> their module (imported on first use).
_LAZY = {name: module for _, _, module, add, run in COMMANDS for name in (add, run)}


def __getattr__(name: str):
    """The command functions of :data:`COMMANDS` (e.g. ``pinmm.cli.cli_info``), imported
    from their module on first use."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argparse parser of the ``pinmm`` command.

    Args:
        command: None (default) for every command's options; a command's name for its
            options only (the other commands are listed, by name and help, but have no
            options: only the named command's module is imported).
    """
    ap = _Parser(prog="pinmm", description=__doc__.replace("``", ""),
                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    package = sys.modules[__name__]
    for name, help_, _, add, _ in COMMANDS:
        p = sub.add_parser(name, help=help_, description=help_)
        if command is None or name == command:
            getattr(package, add)(p)
    return ap


def _command(argv: list) -> str | None:
    """The command named on a command line: its first word that is not an option (``pinmm``
    itself has no option taking a value)."""
    return next((a for a in argv if not a.startswith("-")), None)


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
        argv = list(sys.argv[1:] if argv is None else argv)
        ap = build_parser(_command(argv) or "")
        try:
            args = ap.parse_args(join_negative_values(argv))
        except SystemExit as exc:  # --help (0) or a usage error, already printed (2)
            return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        where = f"pinmm {args.command}"
        run = next(r for name, _, _, _, r in COMMANDS if name == args.command)
        status = int(getattr(sys.modules[__name__], run)(args) or 0)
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
