"""The design page's server: viser on 127.0.0.1 behind the one Host/Origin guard of pinmm's
local servers (:class:`pinmm.viz.HostGuard`, the check the meshcat viewer applies too).

Network. viser's own server (an HTTP + websocket server from the ``websockets`` package)
binds 127.0.0.1 on an ephemeral port and knows nothing of Host headers. The page's public
port is the guard in front of it (also on 127.0.0.1): it reads each connection's request head
and answers HTTP 403 unless :func:`pinmm.viz.refusal` lets it through (Host a loopback name
or address with the page's port, Origin, when sent, ``http://`` one of these); otherwise it
forwards the connection, bytes both ways, to viser. (viser's own port stays open on 127.0.0.1
without that check: it is an ephemeral port the page never shows, and viser offers no hook to
check requests.) viser serves its client from the installed package (one self-contained
``index.html``): nothing is loaded from the internet.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
import threading

try:  # the optional extra: without it DesignServer says how to install it
    import viser
except ImportError:  # pragma: no cover - exercised by monkeypatching in the tests
    viser = None

from ... import Arm
from ...errors import InputError, ViewerError
from ...viz import HostGuard
from .inputs import warm_up
from .scene import CAMERA, FOV_DEG, light_scene
from .session import FPS, DesignSession
from .worker import RunWorker

__all__ = ["DesignServer", "OneLineErrors", "INSTALL_HINT", "WEBSOCKET_LOGGER"]

#: What to do when viser is missing (one line).
INSTALL_HINT = ('the design page needs viser, an optional extra: pip install "pinmm[design]" '
                '(or pip install viser)')


#: The logger of the websocket server under viser (the ``websockets`` package).
WEBSOCKET_LOGGER = "websockets.server"


class OneLineErrors(logging.Filter):
    """A filter for the websocket server's logger: a record that carries a traceback (e.g.
    "connection handler failed" for a malformed frame) becomes one line naming the error; the
    connection is closed by the server, which keeps serving."""

    def filter(self, record: logging.LogRecord) -> bool:
        """Rewrite ``record`` in place when it carries an exception; always keep it.

        Args:
            record: the log record of the websocket server.
        """
        if record.exc_info and record.exc_info[1] is not None:
            exc = record.exc_info[1]
            why = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
            why = " ".join(why.split())
            if isinstance(exc, AssertionError) and not str(exc):
                why = "not a binary frame of viser's protocol"
            record.msg = (f"pinmm design: {record.getMessage()} ({why}); that connection was "
                          "closed, the server keeps serving")
            record.args = ()
            record.exc_info = None
            record.exc_text = None
        return True


class DesignServer:
    """The design page: viser on an ephemeral loopback port behind a :class:`HostGuard` on
    ``host`` (127.0.0.1), ``port`` (0: any free port). Each connected page is its own
    :class:`DesignSession`, starting from the paper's ``example`` line (1 or 2) and animating
    at ``fps`` frames/s; the time-domain runs go to one worker process. From its start the
    server computes what a new page shows first (:func:`pinmm.apps.design.inputs.warm_up`),
    so that the first page gets it at once. With ``arm`` (a :class:`pinmm.Arm`) the vehicle
    carries that real arm (the 3D view, the run and the linear panels).
    Use as a context manager or call :meth:`stop`.
    Raises ViewerError when viser is not installed."""

    def __init__(self, port: int = 8080, example: int = 1, host: str = "127.0.0.1",
                 fps: float = FPS, arm=None):
        if viser is None:
            raise ViewerError(INSTALL_HINT)
        if host not in ("127.0.0.1", "localhost"):
            raise InputError(f"host = {host!r} is invalid: the design page listens on the "
                             "loopback address 127.0.0.1 only")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise InputError(f"port = {port!r} is invalid: must be an integer in [0, 65535]")
        if example not in (1, 2):
            raise InputError(f"example = {example!r} is invalid: must be 1 or 2")
        self.example = example
        self.arm = Arm.check(arm)
        self.fps = float(fps)
        if not 0.0 < self.fps <= 60.0:
            raise InputError(f"fps = {fps!r} is invalid: must lie in (0, 60] frames/s")
        self.sessions: dict[int, DesignSession] = {}
        self._lock = threading.Lock()
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner names its own port
            self.viser = viser.ViserServer(host="127.0.0.1", port=0, label="pinmm design",
                                           verbose=False)
        try:
            self.viser.gui.configure_theme(show_share_button=False, show_logo=False,
                                           control_width="large")
            cam = self.viser.initial_camera
            cam.fov = math.radians(FOV_DEG)
            cam.position, cam.look_at = CAMERA
            light_scene(self.viser.scene)  # before any page connects: no environment map
            self.guard = HostGuard(self.viser.get_port(), host="127.0.0.1", port=port,
                                   name="pinmm design").start()
        except BaseException:
            with contextlib.redirect_stdout(io.StringIO()):
                self.viser.stop()
            raise
        # a malformed websocket frame: one line on stderr, not a traceback
        self._ws_filter = OneLineErrors()
        logging.getLogger(WEBSOCKET_LOGGER).addFilter(self._ws_filter)
        # the time-domain runs in a worker process: they would hold the GIL against the
        # page's updates
        self.worker = RunWorker()
        # what a new page shows first, computed before it asks (while its browser loads the
        # client): the examples' panels, the first example's run
        self._warm = threading.Thread(target=self._warm_up, daemon=True,
                                      name="pinmm-design-warm-up")
        self._warm.start()
        self.viser.on_client_connect(self._connect)
        self.viser.on_client_disconnect(self._disconnect)

    def _warm_up(self) -> None:
        try:
            warm_up(self.worker, (self.example, 3 - self.example), self.arm)
        except Exception:  # a stopped worker; a page computes what it needs itself
            pass

    def wait_ready(self, timeout: float | None = None) -> bool:
        """Wait until the server has computed what a new page shows first; returns whether
        it has (False after ``timeout`` seconds).

        Args:
            timeout: the longest wait [s], or None (no limit).
        """
        self._warm.join(timeout)
        return not self._warm.is_alive()

    @property
    def port(self) -> int:
        """The page's port on 127.0.0.1 (the guard's)."""
        return self.guard.port

    @property
    def worker_pid(self) -> int:
        """Process id of the worker process that computes the time-domain runs."""
        return self.worker.pid

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/"

    def _connect(self, client) -> None:
        session = DesignSession(client.gui, client.scene, example=self.example, arm=self.arm,
                                camera=client.camera, atomic=client.atomic, fps=self.fps,
                                worker=self.worker,
                                downloader=lambda name, data: client.send_file_download(
                                    name, data, save_immediately=True))
        with self._lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def stop(self) -> None:
        """Stop every session, the guard and viser (no thread or socket is left)."""
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
        for s in sessions:
            s.close()
        self.worker.close()
        self._warm.join(10.0)
        self.guard.stop()
        with contextlib.redirect_stdout(io.StringIO()):
            self.viser.stop()
        logging.getLogger(WEBSOCKET_LOGGER).removeFilter(self._ws_filter)

    def __enter__(self) -> "DesignServer":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
