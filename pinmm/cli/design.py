"""``pinmm design``: the live design page (viser) on http://127.0.0.1:PORT/ until Ctrl-C.

viser is an optional extra (``pip install "pinmm[design]"``); without it the command says so
in one line (exit status 2: :class:`pinmm.errors.ViewerError` from
:class:`pinmm.apps.design.server.DesignServer`) and nothing else of pinmm needs it."""

from __future__ import annotations

import argparse
import sys
import time

from ..errors import InputError
from ..params import Params
from .options import add_model_options, arm_from_args

__all__ = ["add_design_arguments", "cli_design"]


def add_design_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``pinmm design`` to ``parser`` (an argparse parser): ``--example``
    (1 or 2), ``--port`` (0..65535, 0 any free port; default 8080), and a real arm on the
    vehicle (``--arm PATH --joints ... --lock ... --mount-rpy ... --end-effector ...``,
    :func:`pinmm.cli.options.add_model_options`; ``--urdf`` is refused)."""
    parser.add_argument("--example", type=int, choices=(1, 2), default=1,
                        help="the paper's example line to start from (1: Y = 1.2 m, level, "
                             "with the linear panels; 2: Y = 0.35 X + 0.4 m, not level: 3D run only) "
                             "[default 1]")
    parser.add_argument("--port", type=int, default=8080,
                        help="port on 127.0.0.1 (0: any free port) [default 8080]")
    parser.add_argument("--timeout", type=float, default=None, help=argparse.SUPPRESS)
    add_model_options(parser)


def cli_design(args, out=None, poll: float = 0.25) -> int:
    """Serve the design page, print its URL, serve until Ctrl-C (or the hidden ``--timeout``
    seconds, for tests), then stop every thread, socket and the worker process.

    Args:
        args: the parsed options (``example``, ``port``, ``timeout``).
        out: where the URL line goes (default stdout).
        poll: how often [s] the loop wakes up to check the timeout.

    Returns the exit status (0 after Ctrl-C)."""
    out = out if out is not None else sys.stdout
    port = getattr(args, "port", 8080)
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise InputError(f"--port = {port!r} is invalid: must be an integer in [0, 65535]")
    arm = arm_from_args(args, Params(), "design")
    from ..apps.design.server import DesignServer  # here: pinocchio and viser cost start-up time
    timeout = getattr(args, "timeout", None)
    server = DesignServer(port=port, example=getattr(args, "example", 1),
                          arm=arm)
    try:
        print(f"pinmm design: {server.url}  (listening on 127.0.0.1 only; each browser tab is "
              "its own session; Ctrl-C to stop)", file=out, flush=True)
        deadline = None if timeout is None else time.monotonic() + float(timeout)
        try:
            while deadline is None or time.monotonic() < deadline:
                time.sleep(poll)
        except KeyboardInterrupt:
            print("stopping the design page", file=out, flush=True)
    finally:
        server.stop()
    return 0

