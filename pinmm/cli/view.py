"""``pinmm view`` and ``pinmm animate``: the meshcat browser view of a run from the command line.

    pinmm view --example 1          serve the animation on http://127.0.0.1:PORT/static/ until
                                    Ctrl-C (no time limit unless --timeout is given)
    pinmm animate --html run.html   write a self-contained offline HTML animation (no server)

Both take the model options (``--arm PATH --joints ... --lock ... --mount-rpy ...
--end-effector ...``, or ``--urdf``): the run is simulated with, or a saved ``--result`` drawn
with, that model (a URDF arm's visuals: its meshes where they load, simple shapes with a
message where they do not).

Every option that is used only after the simulation (``--port``, ``--timeout``, ``--html``) is
checked before simulating, so that a mistake fails at once (InputError / OutputError naming the
option, the value and the rule).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
import warnings

import numpy as np

from .._checks import check_output_path
from ..errors import InputError, OutputError, ViewerError
from ..results import SimulationResult
from ..viz import Viewer, export_html
from ..viz.server import positive_timeout
from .options import (add_model_options, add_task_options, add_tool_angle_option,
                      model_from_args, params_from_args, positive_float, task_from_args,
                      task_with_tool_angle)

__all__ = ["add_view_arguments", "add_animate_arguments", "cli_view", "cli_animate"]

#: The HTML file ``pinmm animate`` writes without ``--html``.
DEFAULT_HTML = "pinmm_animation.html"


def _common_arguments(parser: argparse.ArgumentParser) -> None:
    add_task_options(parser)  # --example, --alpha, --beta, --set, --elbow, --no-interaction
    add_model_options(parser)  # --urdf, --arm, --joints, --lock, --mount-rpy, --end-effector
    src = parser.add_argument_group("what to show")
    src.add_argument("--t-end", type=positive_float, default=10.0, metavar="SECONDS",
                     help="simulated duration [s] (default 10)")
    add_tool_angle_option(src)
    src.add_argument("--method", choices=("exact", "paper"), default="exact",
                     help="the exact servo-constraint method (default) or the paper's Section V")
    src.add_argument("--result", metavar="FILE",
                     help="show a saved result (JSON from SimulationResult.to_json) instead of "
                          "simulating")
    src.add_argument("--static-camera", action="store_true",
                     help="keep the camera on the first frame instead of following the vehicle")


def add_view_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Options of ``pinmm view`` (live viewer in the browser, served until Ctrl-C).

    Args:
        parser: the argparse (sub)parser the options are added to; it is returned.
    """
    _common_arguments(parser)
    parser.epilog = ("Prints the viewer's URL (http://127.0.0.1:PORT/static/) and serves until "
                     "Ctrl-C; a browser opened at that URL at any time gets the animation. "
                     "With --timeout SECONDS it stops with an error if no browser has "
                     "connected within SECONDS.")
    parser.add_argument("--port", type=int, default=None,
                        help="port of the viewer page on 127.0.0.1, 1..65535 or 0 for any free "
                             "port (default: first free in 7000-7099)")
    parser.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                        help="stop with an error (exit status 2) if no browser has connected "
                             "within SECONDS; default: no limit, serve until Ctrl-C")
    parser.add_argument("--open", action="store_true", help="open the page in a web browser")
    parser.add_argument("--html", metavar="FILE",
                        help="also write the animation as a self-contained HTML file (its "
                             "folder must exist)")
    return parser


def add_animate_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Options of ``pinmm animate`` (writes a self-contained HTML animation, no server).

    Args:
        parser: the argparse (sub)parser the options are added to; it is returned.
    """
    _common_arguments(parser)
    parser.add_argument("--html", metavar="FILE", default=DEFAULT_HTML,
                        help=f"the HTML file to write, in an existing folder (default "
                             f"{DEFAULT_HTML})")
    parser.add_argument("--port", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--timeout", type=float, default=None, help=argparse.SUPPRESS)
    return parser


def _check_html_option(path, option: str = "--html"):
    """The HTML output path, checked before any simulation by pinmm's one output-path rule
    (no folder is created: a missing folder is an OutputError naming it; an empty path an
    InputError), then by a trial open (``os.access`` says yes to root everywhere)."""
    if path is None or (isinstance(path, str) and not path.strip()):
        raise InputError(f"{option} = {path!r} is invalid: must name an HTML file")
    try:
        p = check_output_path(path, "HTML file")
    except (InputError, OutputError) as exc:
        raise type(exc)(f"{option}: {exc}") from None
    existed = p.exists()
    try:
        with open(p, "a"):
            pass
    except OSError as exc:
        raise OutputError(f"{option}: cannot write the HTML file {str(p)!r}: "
                          f"{exc.strerror or exc}") from None
    if not existed:
        p.unlink()
    return p


def _check_cli_port(port) -> int | None:
    if port is None:
        return None
    if isinstance(port, bool) or not isinstance(port, (int, np.integer)) or \
            not 0 <= port <= 65535:
        raise InputError(f"--port {port!r} is invalid: must be a TCP port in 1..65535 (or 0: "
                         "any free port)")
    return int(port)


def _check_cli_args(args, command: str) -> None:
    """Validate the options of ``pinmm view`` / ``pinmm animate`` that are only used after
    the run (port, HTML path, timeout), so that a mistake fails at once instead of after
    the simulation."""
    if command == "view":
        _check_cli_port(getattr(args, "port", None))
        timeout = getattr(args, "timeout", None)
        if timeout is not None:
            positive_timeout(timeout, "--timeout")
        html = getattr(args, "html", None)
        if html is not None:
            _check_html_option(html)
    else:
        html = getattr(args, "html", None)
        _check_html_option(DEFAULT_HTML if html is None else html)


def _result_from_args(args):
    """(the run, the model of the model options or None): ``args.result`` loaded (the model
    built for its parameters), or the chosen example simulated with the options."""
    if args.result:
        if args.assignments:
            raise InputError("--set cannot change a saved --result (its parameters are stored "
                             "in the file); drop one of the two")
        if getattr(args, "tool_angle", None) is not None:
            raise InputError("--tool-angle cannot change a saved --result (its task is stored "
                             "in the file); drop one of the two")
        result = SimulationResult.from_json(args.result)
        return result, model_from_args(args, result.params)
    from ..simulate import simulate
    params = params_from_args(args)
    model = model_from_args(args, params)
    return simulate(task_with_tool_angle(args, task_from_args(args)), params, t_end=args.t_end,
                    interaction=args.interaction, elbow=args.elbow, method=args.method,
                    model=model), model


@contextlib.contextmanager
def _notes(out):
    """Print each :class:`pinmm.viz.arm_visuals.ArmVisualWarning` of the block (a URDF arm's
    visual drawn as a simple shape, and why) as a ``note:`` line on ``out``."""
    from ..viz.arm_visuals import ArmVisualWarning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ArmVisualWarning)
        yield
    for w in caught:
        if issubclass(w.category, ArmVisualWarning):
            print(f"note: {w.message}", file=out)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _report(result, out) -> None:
    print(f"run: {result!r}", file=out)
    if not getattr(result, "finished", True):
        print(f"note: the run stopped early: {result.message}", file=out)


def cli_animate(args, out=None) -> int:
    """``pinmm animate``: simulate (or load) a run and write it as an offline HTML animation.
    Starts no server. Returns the exit status (0).

    The HTML path (``--html``: a file in an existing, writable folder) is checked before
    simulating; a bad one raises InputError / OutputError at once.

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm animate``.
        out: the stream the summary goes to (default sys.stdout).
    """
    out = out if out is not None else sys.stdout
    _check_cli_args(args, "animate")
    result, model = _result_from_args(args)
    _report(result, out)
    start = time.perf_counter()
    follow = not getattr(args, "static_camera", False)
    html = getattr(args, "html", None)
    with _notes(out):
        path = export_html(result, DEFAULT_HTML if html is None else html, model=model,
                           follow=follow)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - start:.2f}"
          " s); open it in a web browser (works offline)", file=out)
    return 0


def cli_view(args, out=None, poll: float = 0.25) -> int:
    """``pinmm view``: serve the animation on http://127.0.0.1:PORT/static/, print the URL and
    serve until Ctrl-C (SIGINT), then stop the server. The animation is sent at once: every
    browser that opens the URL, whenever it connects, receives it and plays it. Returns the
    exit status (0 after Ctrl-C).

    ``--timeout SECONDS`` (optional, > 0): stop with a ViewerError (after stopping the server)
    if no browser has connected within SECONDS; without it there is no time limit.
    ``--port`` (1..65535, or 0 for any free port), ``--timeout`` and ``--html`` are checked
    before simulating.

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm view``.
        out: the stream the summary and the URL go to (default sys.stdout).
        poll: how often the server and the browser connections are checked [s] (default
            0.25).
    """
    out = out if out is not None else sys.stdout
    _check_cli_args(args, "view")
    result, model = _result_from_args(args)
    _report(result, out)
    timeout = getattr(args, "timeout", None)
    follow = not getattr(args, "static_camera", False)
    with Viewer(model=model, params=result.params, port=getattr(args, "port", None),
                open=getattr(args, "open", False)) as v:
        with _notes(out):
            if getattr(args, "html", None):
                path = v.export_html(result, args.html, follow=follow)
                print(f"wrote {path}", file=out)
            else:
                v.animate(result, follow=follow)
        limit = ("" if timeout is None else
                 f"; stops if no browser connects within {timeout:g} s")
        print(f"meshcat viewer: {v.url}  (listening on 127.0.0.1 only; serving until Ctrl-C"
              f"{limit})", file=out, flush=True)
        deadline = None if timeout is None else time.monotonic() + float(timeout)
        connected = False
        try:
            while True:
                v.check_running()  # ViewerError if the server died
                if not connected and v.browser_count() > 0:
                    connected = True
                    print("browser connected; playing the animation (replay it from Open "
                          "Controls -> Animations). Ctrl-C to stop.", file=out, flush=True)
                if not connected and deadline is not None and time.monotonic() >= deadline:
                    raise ViewerError(f"no browser connected to {v.url} within {timeout:g} s "
                                      "(--timeout); open that address in a web browser on "
                                      "this machine, or leave out --timeout to serve until "
                                      "Ctrl-C")
                time.sleep(poll)
        except KeyboardInterrupt:
            print("stopping the viewer", file=out, flush=True)
    return 0
