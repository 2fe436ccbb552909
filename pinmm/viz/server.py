"""The live viewer: meshcat's server in a subprocess pinmm owns, its ZMQ client window, and
:class:`Viewer`, which plays a run in any browser opened at :attr:`Viewer.url`.

The server (:mod:`pinmm.viz.meshcat_server`, run with ``python -m``) listens on a loopback
address only, and answers only requests that pass :func:`pinmm.viz.guard.refusal`, the same
check as the design page's: a ``Host`` header that names the server itself (``localhost``,
``127.x.y.z`` or ``[::1]`` with its port) and an ``Origin``, when sent, that is ``http://``
one of these. Anything else gets HTTP 403, for the page and for the websocket alike, so that
a web page of another site cannot reach the viewer (DNS rebinding, a foreign websocket).
"""

from __future__ import annotations

import atexit
import json
import math
import os
import re
import select
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .._checks import as_vector
from ..errors import InputError, ViewerError
from ..system.model import MobileManipulator
from ._meshcat import import_meshcat
from .export import Recorder, check_html_path, page_html, write_html
from .scene import build_scene
from .track import drawn_model

__all__ = ["Viewer", "ServerWindow", "SERVER_MODULE", "check_host", "check_port",
           "check_zmq_url", "positive_timeout", "LOOPBACK"]

#: The loopback host names the viewer may listen on (and 127.x.y.z addresses).
LOOPBACK = ("127.0.0.1", "localhost", "::1")


class _Tee:
    """Sends each command to a live server window and records it."""

    def __init__(self, window, recorder: Recorder):
        self.window, self.recorder = window, recorder

    def send(self, command) -> None:
        self.recorder.send(command)
        self.window.send(command)


class ServerWindow:
    """A ZMQ client of a meshcat server whose every request has a timeout (meshcat's own
    ViewerWindow blocks forever when the server does not answer).

    Args:
        zmq_url: the ZMQ URL of the meshcat server, ``tcp://127.0.0.1:PORT``.
        timeout: how long to wait for each answer of the server [s].

    Raises:
        ViewerError: the connection to ``zmq_url`` cannot be made.
    """

    def __init__(self, zmq_url: str, timeout: float):
        import zmq
        self._zmq = zmq
        self.zmq_url = zmq_url
        self.timeout = float(timeout)
        self.web_url = None
        self._connect()

    def _connect(self) -> None:
        zmq = self._zmq
        ctx = zmq.Context.instance()
        self.zmq_socket = ctx.socket(zmq.REQ)
        ms = max(1, int(self.timeout * 1000))
        self.zmq_socket.setsockopt(zmq.LINGER, 0)
        self.zmq_socket.setsockopt(zmq.RCVTIMEO, ms)
        self.zmq_socket.setsockopt(zmq.SNDTIMEO, ms)
        try:
            self.zmq_socket.connect(self.zmq_url)
        except zmq.error.ZMQError as exc:
            self.zmq_socket.close(linger=0)
            raise ViewerError(f"cannot connect to the meshcat server at zmq_url = "
                              f"{self.zmq_url!r}: {exc}; expected {_ZMQ_URL_FORM}") from None

    def reconnect(self) -> None:
        self.zmq_socket.close(linger=0)
        self._connect()

    def request(self, frames: list[bytes], what: str) -> bytes:
        """Send ``frames`` and return the reply; ViewerError after ``timeout`` seconds.

        Args:
            frames: the message's ZMQ frames (bytes each).
            what: what is asked, for the error message (e.g. "a set_object command").

        Raises:
            ViewerError: no answer within ``timeout`` [s] (the socket is then reconnected),
                or the ZMQ connection failed.
        """
        zmq = self._zmq
        try:
            self.zmq_socket.send_multipart(frames)
            return self.zmq_socket.recv()
        except zmq.error.Again:
            self.reconnect()  # a REQ socket that timed out cannot be used again
            raise ViewerError(f"the meshcat server at {self.zmq_url} did not answer {what} "
                              f"within {self.timeout:g} s (is it still running?)") from None
        except zmq.error.ZMQError as exc:
            raise ViewerError(f"cannot talk to the meshcat server at {self.zmq_url}: "
                              f"{exc}") from None

    def send(self, command) -> None:
        """Send one meshcat command and check the server's "ok" (meshcat ViewerWindow API).

        Args:
            command: a meshcat command object (from ``meshcat.commands``), with ``lower()``.

        Raises:
            ViewerError: the server did not answer in time or refused the command.
        """
        import umsgpack
        data = command.lower()
        reply = self.request([data["type"].encode(), data["path"].encode(),
                              umsgpack.packb(data)], f"a {data['type']} command")
        if reply != b"ok":
            raise ViewerError(f"the meshcat server refused a {data['type']} command: "
                              f"{reply[:200]!r}")

    def close(self) -> None:
        try:
            self.zmq_socket.close(linger=0)
        except Exception:  # pragma: no cover - closing twice
            pass


# --------------------------------------------------------------------------- server
#: The module run as the meshcat server (``python -m``), see :mod:`pinmm.viz.meshcat_server`.
SERVER_MODULE = "pinmm.viz.meshcat_server"


def check_host(host: str) -> str:
    """``host`` if it is a loopback address (127.0.0.1, localhost, ::1, 127.x.y.z), else
    InputError."""
    h = host.strip() if isinstance(host, str) else host
    parts = h.split(".") if isinstance(h, str) else []
    ipv4_loopback = (len(parts) == 4 and parts[0] == "127" and
                     all(x.isdigit() and int(x) < 256 for x in parts))
    if not (h in LOOPBACK or ipv4_loopback):
        raise InputError(f"host = {host!r} is invalid: the pinmm viewer listens on a loopback "
                         "address only (127.0.0.1, localhost or ::1); to reach it from another "
                         "machine, forward the port (e.g. ssh -L)")
    return h


def check_port(port) -> int | None:
    """``port`` as an int in [0, 65535] (0: any free port) or None, else InputError."""
    if port is None:
        return None
    if isinstance(port, bool) or not isinstance(port, (int, np.integer)) or not 0 <= port <= 65535:
        raise InputError(f"port = {port!r} is invalid: must be an integer in [0, 65535] "
                         "(0: any free port; None: the first free one in 7000-7099)")
    return int(port)


#: What a ``zmq_url`` must look like (for messages).
_ZMQ_URL_FORM = ("the ZMQ address of a running meshcat server, tcp://127.0.0.1:PORT with PORT "
                 "in 1..65535 (e.g. tcp://127.0.0.1:6000, as printed by meshcat-server)")
_ZMQ_URL_RE = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9.\-]*):(\d{1,5})$")


def check_zmq_url(url) -> str:
    """``url`` if it has the form tcp://HOST:PORT (1 <= PORT <= 65535), else ViewerError."""
    m = _ZMQ_URL_RE.match(url.strip()) if isinstance(url, str) else None
    if m is None or not 1 <= int(m.group(2)) <= 65535:
        raise ViewerError(f"zmq_url = {url!r} is invalid: expected {_ZMQ_URL_FORM}")
    return url.strip()


def positive_timeout(value, name: str) -> float:
    """``value`` as a finite number of seconds > 0 [s], else InputError naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} is invalid: must be a number of seconds") from None
    if not v > 0 or not math.isfinite(v):
        raise InputError(f"{name} = {value!r} is invalid: must be a positive number of seconds")
    return v


class Viewer:
    """A meshcat viewer of the mobile manipulator, served on the local machine only.

    Args:
        model: a :class:`pinmm.MobileManipulator` whose URDF visuals are drawn (built from
            ``params`` when None); a URDF arm's (``MobileManipulator(params, arm=...)``) for
            its runs, q (N, 3 + n). :meth:`animate` uses a model built from the result's own
            parameters (with this model's arm) when they differ from this model's
            (:func:`pinmm.viz.track.drawn_model`).
        params: parameters for the default model (Table I when None).
        zmq_url: connect to an already running meshcat server at this ZMQ URL,
            ``tcp://127.0.0.1:PORT``, instead of starting one (pinmm then does not own it and
            :meth:`close` leaves it running); another form raises ViewerError.
        open: open the viewer's URL in the default web browser.
        port: TCP port of the web page; None: the first free port in 7000-7099; 0: any free port.
        host: loopback address to listen on (127.0.0.1 by default; others are refused).
        start_timeout: seconds to wait for the server to come up [s].
        timeout: seconds to wait for each answer of the server [s].

    Raises:
        ViewerError: the port is taken, the server did not come up within ``start_timeout``,
            it exited (the message says why), or ``zmq_url`` is not tcp://HOST:PORT or does
            not answer.
        InputError: an invalid argument.

    The server is meshcat's ZMQ/websocket bridge in a subprocess owned by this object; it is
    stopped by :meth:`close`, on leaving a ``with`` block, at interpreter exit, and it stops by
    itself when this process dies.

    Example (not run as a doctest)::

        with Viewer() as v:
            print(v.url)            # open it in a browser
            v.wait_for_browser(60)
            v.animate(result)
            input("press Enter to stop")
    """

    def __init__(self, model=None, params=None, zmq_url=None, open=False, port=None,
                 host="127.0.0.1", start_timeout: float = 15.0, timeout: float = 10.0):
        self.host = check_host(host)
        self.port = check_port(port)
        self.start_timeout = positive_timeout(start_timeout, "start_timeout")
        self.timeout = positive_timeout(timeout, "timeout")
        if model is not None and not isinstance(model, MobileManipulator):
            raise InputError(f"model must be a pinmm.MobileManipulator, got "
                             f"{type(model).__name__}")
        self.model = model if model is not None else MobileManipulator(params)
        self.server_proc: subprocess.Popen | None = None
        self._stderr = None
        self._window: ServerWindow | None = None
        self._recorder = Recorder()
        self.owns_server = zmq_url is None
        self.zmq_url = None
        self.web_url = None
        self._closed = False
        atexit.register(self.close)
        try:
            if zmq_url is None:
                self._start_server()
            else:
                self._connect_existing(check_zmq_url(zmq_url))
        except BaseException:
            self.close()
            raise
        if open:
            import webbrowser
            webbrowser.open(self.url, new=2)

    # ----------------------------------------------------------------- server life cycle
    def _start_server(self) -> None:
        port = -1 if self.port is None else self.port
        self._stderr = tempfile.TemporaryFile()
        env = dict(os.environ)
        meshcat = import_meshcat()
        # this pinmm (not another one installed, nor one in the current folder: the server
        # runs in this pinmm's folder) and meshcat's site folder come first
        root = str(Path(__file__).resolve().parents[2])
        paths = [root,
                 str(Path(meshcat.__file__).resolve().parent.parent)]
        if env.get("PYTHONPATH"):
            paths.append(env["PYTHONPATH"])
        env["PYTHONPATH"] = os.pathsep.join(paths)
        self.server_proc = subprocess.Popen(
            [sys.executable, "-u", "-m", SERVER_MODULE, self.host, str(port), str(os.getpid())],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=self._stderr, env=env,
            cwd=root, start_new_session=True)
        line = self._read_handshake()
        tag, _, payload = line.partition(" ")
        try:
            info = json.loads(payload)
        except json.JSONDecodeError:
            self._stop_process()
            raise ViewerError(f"the meshcat server sent an unreadable start-up line: "
                              f"{line[:200]!r}") from None
        if tag == "PINMM_SERVER_ERROR":
            self._stop_process()
            if info.get("kind") == "port_in_use":
                raise ViewerError(f"cannot start the meshcat server: {info['message']}; choose "
                                  "another port (--port) or stop the program using it")
            raise ViewerError(f"cannot start the meshcat server: {info['message']}")
        self.zmq_url, self.web_url = info["zmq_url"], info["web_url"]
        self._window = ServerWindow(self.zmq_url, self.timeout)
        self._window.web_url = self.web_url

    def _read_handshake(self) -> str:
        proc = self.server_proc
        deadline = time.monotonic() + self.start_timeout
        buf = b""
        fd = proc.stdout.fileno()
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                self._stop_process()
                raise ViewerError(f"the meshcat server did not come up within "
                                  f"{self.start_timeout:g} s{self._stderr_tail()}")
            ready, _, _ = select.select([fd], [], [], min(left, 0.2))
            if ready:
                chunk = os.read(fd, 65536)
                if not chunk:  # EOF: the process exited
                    proc.wait(timeout=5)
                    code = proc.returncode
                    self._stop_process()
                    raise ViewerError(f"the meshcat server exited during start-up (exit code "
                                      f"{code}){self._stderr_tail()}")
                buf += chunk
                while b"\n" in buf:
                    raw, buf = buf.split(b"\n", 1)
                    text = raw.decode("utf-8", "replace").strip()
                    if text.startswith("PINMM_SERVER"):
                        return text

    def _stderr_tail(self) -> str:
        if self._stderr is None:
            return ""
        try:
            self._stderr.seek(0)
            text = self._stderr.read().decode("utf-8", "replace").strip()
        except (OSError, ValueError):
            return ""
        return f"; its error output ends with: {text[-600:]}" if text else ""

    def _connect_existing(self, zmq_url: str) -> None:
        self.zmq_url = zmq_url
        self._window = ServerWindow(zmq_url, self.timeout)
        self.web_url = self._window.request([b"url"], "the request for its web URL").decode()
        # meshcat: asking for the URL before a browser connects upsets the server's receiver
        # until the client reconnects
        self._window.reconnect()
        self._window.web_url = self.web_url

    def _stop_process(self) -> None:
        proc = self.server_proc
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)
        if proc is not None:
            if proc.stdout is not None:
                proc.stdout.close()
            if proc.poll() is None:  # pragma: no cover
                proc.kill()
                proc.wait(timeout=5)

    def close(self) -> None:
        """Stop the server (if pinmm started it) and close the connection; idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._window is not None:
            self._window.close()
        self._stop_process()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
        try:
            atexit.unregister(self.close)
        except Exception:  # pragma: no cover
            pass

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass

    def check_running(self) -> None:
        """Raise ViewerError if this Viewer is closed or its meshcat server has exited."""
        self._require_open()

    def _require_open(self) -> ServerWindow:
        if self._closed or self._window is None:
            raise ViewerError("this Viewer is closed")
        proc = self.server_proc
        if proc is not None and proc.poll() is not None:
            raise ViewerError(f"the meshcat server exited (exit code {proc.returncode})"
                              f"{self._stderr_tail()}")
        return self._window

    # ----------------------------------------------------------------- public API
    @property
    def url(self) -> str:
        """The web address of the viewer page (http://127.0.0.1:PORT/static/)."""
        return self.web_url

    @property
    def pid(self) -> int | None:
        """Process id of the server pinmm started (None when connected to another one)."""
        return self.server_proc.pid if self.server_proc is not None else None

    def browser_count(self) -> int:
        """Number of browser pages connected to the server (only for servers pinmm started)."""
        win = self._require_open()
        if not self.owns_server:
            raise ViewerError("counting browsers needs a server started by pinmm (this Viewer "
                              f"is connected to {self.zmq_url})")
        return int(win.request([b"pinmm_clients"], "the request for its browser count"))

    def wait_for_browser(self, timeout: float = 60.0) -> None:
        """Return once a browser has opened :attr:`url`.

        Raises:
            ViewerError: no browser connected within ``timeout`` seconds.
        """
        timeout = positive_timeout(timeout, "timeout")
        deadline = time.monotonic() + timeout
        while True:
            if self.browser_count() > 0:
                return
            if time.monotonic() >= deadline:
                raise ViewerError(f"no browser connected to {self.url} within {timeout:g} s; "
                                  "open that address in a web browser on this machine")
            time.sleep(min(0.1, max(0.0, deadline - time.monotonic())))

    def _visualizer(self, record: bool = True):
        meshcat = import_meshcat()
        win = self._require_open()
        if record:
            self._recorder.clear()
            return meshcat.Visualizer(window=_Tee(win, self._recorder))
        return meshcat.Visualizer(window=win)

    def animate(self, result, *, road=None, follow: bool = True, play: bool = True) -> None:
        """Play ``result`` (a :class:`pinmm.SimulationResult`) in the browser(s) as a meshcat
        animation: one key frame per sample (the result's sample rate), real-time playback
        (animation time t - t[0] [s], 1 s of animation per simulated second), with the time
        slider and play / pause / reset controls under "Animations".

        Frames and units: the scene is drawn in the XY plane of the world frame {S} (X
        forward, Y up, Z towards the camera) in metres, under the node ``ROOT_NODE``
        (/meshcat/pinmm) whose transform maps {S} to meshcat's Z-up world (see the module
        docstring); the robot is placed from the result's q = [x, y, psi, theta1, theta2]
        [m, m, rad, rad, rad] by Pinocchio, the wheels on the road (or at the result's
        ``contact.wheel_heights`` [m]), the road drawn ``GROUND_OFFSET`` [m] below U(X), the
        end-effector path from ``result.ee`` [m, in {S}] (see :mod:`pinmm.viz.scene`).

        Args:
            result: a :class:`pinmm.SimulationResult` (``t`` [s] strictly increasing, ``q``).
            road: the road the run was simulated on, an object with ``height(X)`` [m] of X [m]
                in {S} (default: the result's ``road`` if it has one, else the model's road
                for the result's parameters).
            follow: the camera travels with the vehicle (True) or stays on the first frame.
            play: start playing at once.

        Raises:
            InputError: ``result`` or ``road`` is invalid. ViewerError: the server is gone.
        """
        vis = self._visualizer()
        vis["pinmm"].delete()
        build_scene(vis, result, self._model_for(result), road=road, follow=follow, play=play)

    def show(self, q, *, road=None) -> None:
        """Show the model at one configuration (no animation).

        Args:
            q: the configuration (5,) [x, y, psi, theta1, theta2] [m, m, rad, rad, rad];
                (3 + n,) for a URDF arm of n joints.
            road: the road drawn, with ``height(X)`` [m] of X [m] in {S} (default: the
                model's).

        Raises:
            InputError: ``q`` is not 3 + n finite numbers, or ``road`` is invalid. ViewerError:
                the server is gone.
        """
        q = as_vector(q, "q", self.model.model.nq)
        vis = self._visualizer()
        vis["pinmm"].delete()
        build_scene(vis, None, self.model, road=road, follow=False, play=False, q_static=q)

    def export_html(self, result, path, *, road=None, follow: bool = True,
                    title: str | None = None) -> Path:
        """Show ``result`` in the browser(s) like :meth:`animate` and write the same animation
        as a self-contained static HTML file (see :func:`export_html`); returns the path.

        Frames and units as in :meth:`animate`: the XY plane of {S} (X forward, Y up) in m,
        q in [m, rad], animation time t - t[0] in s (real time). ``path`` is the HTML file
        in an existing folder (pinmm creates no folders: a missing one is an OutputError).

        Args:
            result: a :class:`pinmm.SimulationResult` (``t`` [s] strictly increasing, ``q``).
            path: the HTML file to write (str or os.PathLike), in an existing folder.
            road: the road, with ``height(X)`` [m] of X [m] in {S} (default: the result's
                ``road`` if it has one, else the model's).
            follow: the camera travels with the vehicle (True, the default) or stays on the
                first frame.
            title: the page title (default None: from the task).
        """
        check_html_path(path)
        vis = self._visualizer()
        vis["pinmm"].delete()
        model = self._model_for(result)
        info = build_scene(vis, result, model, road=road, follow=follow, play=True)
        return write_html(path, page_html(self._recorder.messages, result, info, title))

    def static_html(self) -> str:
        """meshcat's own static HTML of the server's current scene (assets embedded)."""
        win = self._require_open()
        return win.request([b"get_scene"], "the request for its scene").decode("utf-8")

    def _model_for(self, result):
        if getattr(result, "params", None) is None:
            return self.model
        return drawn_model(result, self.model)


