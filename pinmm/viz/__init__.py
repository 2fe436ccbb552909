"""Side-on 3D view of a simulated run in meshcat: live viewer, animation and static HTML.

What is drawn (all in the XY plane of {S}: X forward, Y up, Z out of the plane, lengths in m):

- the mobile manipulator from the URDF's visual geometry (vehicle body, two wheels, two links,
  end-effector sphere), each geometry placed by Pinocchio's kinematics
  (``pinocchio.updateGeometryPlacements`` on the result's q) at every sample;
- the road: the ground profile U(X) drawn ``GROUND_OFFSET`` below its true height, so that the
  wheel cylinders (which hang rigidly below the axle points) touch it when the vehicle is at its
  static equilibrium (y = 0, psi = 0); ``y`` is measured from that equilibrium (MODEL.md);
- the suspension spring-dampers as zig-zags from each axle point down to the road under the
  wheel's nominal position X1 = x - b, X2 = x + (a - b);
- the desired line (dashed, black) and the end effector's actual path (purple), which grows as the
  animation plays.

Display frame: meshcat's browser viewer is Z-up and its orbit camera always looks at the origin
of its world with Z up on screen, so pinmm puts everything under the node ``/meshcat/pinmm``
whose transform maps {S} to meshcat's world by a rotation of +90 deg about X (Y of {S} becomes
meshcat's up, Z of {S} points towards the camera) followed by a translation that brings the
centre of the view to meshcat's origin. Positions read relative to that node are positions in
{S}. With ``follow=True`` (default) that translation follows the vehicle, so the camera travels
with it; with ``follow=False`` the view is framed on the first sample.

Two ways to look at a run:

- :class:`Viewer` starts meshcat's server (a subprocess pinmm owns, listening on 127.0.0.1 only)
  and plays :meth:`Viewer.animate` in any browser opened at :attr:`Viewer.url`;
- :func:`export_html` writes a single self-contained HTML file (three.js and meshcat's viewer
  embedded, no network) with the animation, its time slider and play controls, and a caption.
  It needs no server.

Example (not run as a doctest)::

    from pinmm.simulate import simulate
    from pinmm.tasks import example_task
    from pinmm.viz import export_html
    export_html(simulate(example_task(1), t_end=2.0), "run.html")
"""

from __future__ import annotations

import argparse
import atexit
import base64
import html as _html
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

from ..errors import InputError, PinmmError, ViewerError

__all__ = [
    "Viewer", "export_html", "scene_html", "load_result", "ViewerError",
    "add_view_arguments", "add_animate_arguments", "cli_view", "cli_animate",
    "GROUND_OFFSET", "COLORS", "ROBOT_NODE", "ROOT_NODE",
]

# --------------------------------------------------------------------------- constants
#: Colours [r, g, b] in [0, 1] of what pinmm draws besides the URDF (whose materials give the
#: vehicle 0.25 0.45 0.75, link 1 0.90 0.55 0.10, link 2 0.20 0.70 0.30, the end effector
#: 0.85 0.10 0.10 and the wheels 0.15 0.15 0.15).
COLORS = {
    "vehicle": (0.25, 0.45, 0.75),
    "wheel": (0.15, 0.15, 0.15),
    "link1": (0.90, 0.55, 0.10),
    "link2": (0.20, 0.70, 0.30),
    "end_effector": (0.85, 0.10, 0.10),
    "ground": (0.78, 0.76, 0.72),
    "road": (0.30, 0.28, 0.25),
    "spring": (0.80, 0.80, 0.84),
    "desired": (0.05, 0.05, 0.05),
    "trace": (0.58, 0.22, 0.80),
}
#: meshcat path of the root node under which pinmm draws (its frame is {S}).
ROOT_NODE = "/meshcat/pinmm"
#: meshcat path, below ROOT_NODE, of the URDF visuals (one node per Pinocchio geometry).
ROBOT_NODE = "robot/visuals"

#: Depth layers (Z in {S}, towards the camera is positive) [m].
_Z_GROUND = -0.25
_Z_LINES = -0.06
_Z_SPRING = 0.17
_FOV_DEG = 30.0          # vertical field of view of the camera [deg]
_ASPECT = 16.0 / 9.0     # aspect ratio the framing is computed for
_LOOPBACK = ("127.0.0.1", "localhost", "::1")


def _ground_offset() -> float:
    from ..system.urdf import BODY_HEIGHT, WHEEL_RADIUS
    return BODY_HEIGHT / 2.0 + 2.0 * WHEEL_RADIUS


#: Distance [m] from an axle point down to the bottom of its wheel cylinder in the URDF: the road
#: is drawn at U(X) - GROUND_OFFSET so that the wheels sit on it at static equilibrium.
GROUND_OFFSET = _ground_offset()


def _import_meshcat():
    """Import meshcat without its pyzmq DeprecationWarning (zmq.eventloop.ioloop)."""
    import warnings
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, module="meshcat")
        warnings.filterwarnings("ignore", message=".*zmq.eventloop.ioloop.*")
        import meshcat
        import meshcat.animation  # noqa: F401
        import meshcat.geometry  # noqa: F401
    return meshcat


def _hex(rgb) -> int:
    r, g, b = (int(round(255 * c)) for c in rgb[:3])
    return (r << 16) + (g << 8) + b


# --------------------------------------------------------------------------- windows
class _Recorder:
    """A stand-in for meshcat's ViewerWindow that keeps every command (msgpack bytes) instead of
    sending it: replayed in order by the static page, they rebuild the scene."""

    def __init__(self):
        self.messages: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack
        self.messages.append(umsgpack.packb(command.lower()))

    def clear(self) -> None:
        self.messages = []


class _Tee:
    """Sends each command to a live server window and records it."""

    def __init__(self, window, recorder: _Recorder):
        self.window, self.recorder = window, recorder

    def send(self, command) -> None:
        self.recorder.send(command)
        self.window.send(command)


class _ServerWindow:
    """A ZMQ client of a meshcat server whose every request has a timeout (meshcat's own
    ViewerWindow blocks forever when the server does not answer)."""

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
        """Send ``frames`` and return the reply; ViewerError after ``timeout`` seconds."""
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
#: The meshcat server run by pinmm (``python -c``): meshcat's ZMQWebSocketBridge, but its web
#: server bound to the given loopback host only (meshcat's own ``app.listen(port)`` listens on
#: all interfaces) and its ZMQ socket on a free port of the same host. It prints one line
#: "PINMM_SERVER <json>" (or "PINMM_SERVER_ERROR <json>" and exits 2), answers the extra ZMQ
#: request "pinmm_clients" with the number of connected browsers, and exits when its parent dies.
_SERVER_SCRIPT = r'''
import errno, json, os, sys
host, port, parent = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
def fail(kind, message):
    print("PINMM_SERVER_ERROR " + json.dumps({"kind": kind, "message": message}), flush=True)
    sys.exit(2)
try:
    import tornado.httpserver, tornado.ioloop, tornado.netutil, zmq
    from meshcat.servers.zmqserver import ZMQWebSocketBridge
    from meshcat.servers.tree import SceneTree
except Exception as exc:
    fail("import", "%s: %s" % (type(exc).__name__, exc))

class Bridge(ZMQWebSocketBridge):
    def __init__(self, host, port):
        self.host = host
        self.websocket_pool = set()
        self.app = self.make_app()
        self.ioloop = tornado.ioloop.IOLoop.current()
        ports = [port] if port > 0 else (list(range(7000, 7100)) if port < 0 else [0])
        sockets, last = None, None
        for p in ports:
            try:
                sockets = tornado.netutil.bind_sockets(p, address=host)
                break
            except OSError as exc:
                last = exc
        if sockets is None:
            if last is not None and last.errno == errno.EADDRINUSE:
                fail("port_in_use", "port %s on %s is already in use" % (
                    port if port > 0 else "7000-7099", host))
            fail("bind", "cannot listen on %s port %s: %s" % (host, port, last))
        server = tornado.httpserver.HTTPServer(self.app)
        server.add_sockets(sockets)
        self.fileserver_port = sockets[0].getsockname()[1]
        zhost = "[%s]" % host if ":" in host else host
        try:
            self.zmq_socket, self.zmq_stream, _ = self.setup_zmq("tcp://%s:*" % zhost)
        except zmq.error.ZMQError as exc:
            fail("bind", "cannot bind the ZMQ socket on %s: %s" % (host, exc))
        self.zmq_url = self.zmq_socket.getsockopt(zmq.LAST_ENDPOINT).decode()
        self.web_url = "http://%s:%d/static/" % (zhost, self.fileserver_port)
        self.tree = SceneTree()

    def handle_zmq(self, frames):
        if frames and frames[0] == b"pinmm_clients":
            self.zmq_socket.send(str(len(self.websocket_pool)).encode())
            return
        ZMQWebSocketBridge.handle_zmq(self, frames)

bridge = Bridge(host, port)
print("PINMM_SERVER " + json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url,
                                    "port": bridge.fileserver_port, "pid": os.getpid()}),
      flush=True)
sys.stdout = sys.stderr
def watch_parent():
    if os.getppid() != parent:
        bridge.ioloop.stop()
tornado.ioloop.PeriodicCallback(watch_parent, 500).start()
try:
    bridge.run()
except KeyboardInterrupt:
    pass
'''


def _check_host(host: str) -> str:
    h = host.strip() if isinstance(host, str) else host
    parts = h.split(".") if isinstance(h, str) else []
    ipv4_loopback = (len(parts) == 4 and parts[0] == "127" and
                     all(x.isdigit() and int(x) < 256 for x in parts))
    if not (h in _LOOPBACK or ipv4_loopback):
        raise InputError(f"host = {host!r} is invalid: the pinmm viewer listens on a loopback "
                         "address only (127.0.0.1, localhost or ::1); to reach it from another "
                         "machine, forward the port (e.g. ssh -L)")
    return h


def _check_port(port) -> int | None:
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


def _check_zmq_url(url) -> str:
    """``url`` if it has the form tcp://HOST:PORT (1 <= PORT <= 65535), else ViewerError."""
    m = _ZMQ_URL_RE.match(url.strip()) if isinstance(url, str) else None
    if m is None or not 1 <= int(m.group(2)) <= 65535:
        raise ViewerError(f"zmq_url = {url!r} is invalid: expected {_ZMQ_URL_FORM}")
    return url.strip()


def _positive_timeout(value, name: str) -> float:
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
            ``params`` when None). :meth:`animate` uses a model built from the result's own
            parameters when they differ from this model's.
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
        from ..system.model import MobileManipulator
        self.host = _check_host(host)
        self.port = _check_port(port)
        self.start_timeout = _positive_timeout(start_timeout, "start_timeout")
        self.timeout = _positive_timeout(timeout, "timeout")
        if model is not None and not isinstance(model, MobileManipulator):
            raise InputError(f"model must be a pinmm.MobileManipulator, got "
                             f"{type(model).__name__}")
        self.model = model if model is not None else MobileManipulator(params)
        self.server_proc: subprocess.Popen | None = None
        self._stderr = None
        self._window: _ServerWindow | None = None
        self._recorder = _Recorder()
        self.owns_server = zmq_url is None
        self.zmq_url = None
        self.web_url = None
        self._closed = False
        atexit.register(self.close)
        try:
            if zmq_url is None:
                self._start_server()
            else:
                self._connect_existing(_check_zmq_url(zmq_url))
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
        meshcat = _import_meshcat()
        site = str(Path(meshcat.__file__).resolve().parent.parent)
        env["PYTHONPATH"] = site + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH")
                                    else "")
        self.server_proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_SCRIPT, self.host, str(port), str(os.getpid())],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=self._stderr, env=env,
            start_new_session=True)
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
        self._window = _ServerWindow(self.zmq_url, self.timeout)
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
        self._window = _ServerWindow(zmq_url, self.timeout)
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

    def _require_open(self) -> _ServerWindow:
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
        timeout = _positive_timeout(timeout, "timeout")
        deadline = time.monotonic() + timeout
        while True:
            if self.browser_count() > 0:
                return
            if time.monotonic() >= deadline:
                raise ViewerError(f"no browser connected to {self.url} within {timeout:g} s; "
                                  "open that address in a web browser on this machine")
            time.sleep(min(0.1, max(0.0, deadline - time.monotonic())))

    def _visualizer(self, record: bool = True):
        meshcat = _import_meshcat()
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
        [m, m, rad, rad, rad] by Pinocchio, the road is drawn ``GROUND_OFFSET`` [m] below
        U(X), the end-effector path from ``result.ee`` [m, in {S}].

        Args:
            result: a :class:`pinmm.SimulationResult` (``t`` [s] strictly increasing, ``q``).
            road: the road the run was simulated on, an object with ``height(X)`` [m] of X [m]
                in {S} (default: the model's road for the result's parameters;
                SimulationResult does not store it).
            follow: the camera travels with the vehicle (True) or stays on the first frame.
            play: start playing at once.

        Raises:
            InputError: ``result`` or ``road`` is invalid. ViewerError: the server is gone.
        """
        vis = self._visualizer()
        vis["pinmm"].delete()
        _build_scene(vis, result, self._model_for(result), road=road, follow=follow, play=play)

    def show(self, q, *, road=None) -> None:
        """Show the model at one configuration q = [x, y, psi, theta1, theta2] [m, rad]."""
        from .._checks import as_vector
        q = as_vector(q, "q", 5)
        vis = self._visualizer()
        vis["pinmm"].delete()
        _build_scene(vis, None, self.model, road=road, follow=False, play=False, q_static=q)

    def export_html(self, result, path, *, road=None, follow: bool = True,
                    title: str | None = None) -> Path:
        """Show ``result`` in the browser(s) like :meth:`animate` and write the same animation
        as a self-contained static HTML file (see :func:`export_html`); returns the path.

        Frames and units as in :meth:`animate`: the XY plane of {S} (X forward, Y up) in m,
        q in [m, rad], animation time t - t[0] in s (real time). ``path`` is the HTML file
        (parent folders are created); ``road`` has ``height(X)`` [m]; ``title`` is the page
        title."""
        vis = self._visualizer()
        vis["pinmm"].delete()
        model = self._model_for(result)
        info = _build_scene(vis, result, model, road=road, follow=follow, play=True)
        page = _page(self._recorder.messages, result, info, title)
        return _write(path, page)

    def static_html(self) -> str:
        """meshcat's own static HTML of the server's current scene (assets embedded)."""
        win = self._require_open()
        return win.request([b"get_scene"], "the request for its scene").decode("utf-8")

    def _model_for(self, result):
        from ..system.model import MobileManipulator
        params = getattr(result, "params", None)
        if params is None or params == self.model.params:
            return self.model
        return MobileManipulator(params)


# --------------------------------------------------------------------------- geometry helpers
def _polyline_ribbon(points: np.ndarray, width: float, z: float):
    """Vertices (n, 3) and faces (m, 3) of a flat strip of ``width`` [m] along a polyline."""
    P = np.asarray(points, dtype=float)
    keep = np.ones(len(P), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(P, axis=0), axis=1) > 1e-12
    P = P[keep]
    if len(P) < 2:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32)
    T = np.gradient(P, axis=0)
    T /= np.maximum(np.linalg.norm(T, axis=1, keepdims=True), 1e-15)
    Nrm = np.column_stack([-T[:, 1], T[:, 0]]) * (0.5 * width)
    left, right = P + Nrm, P - Nrm
    V = np.empty((2 * len(P), 3))
    V[0::2, :2], V[1::2, :2], V[:, 2] = left, right, z
    i = np.arange(len(P) - 1) * 2
    F = np.concatenate([np.column_stack([i, i + 1, i + 2]), np.column_stack([i + 1, i + 3, i + 2])])
    return V, F.astype(np.uint32)


def _merge(parts):
    Vs, Fs, n = [], [], 0
    for V, F in parts:
        if len(V):
            Vs.append(V)
            Fs.append(F + n)
            n += len(V)
    if not Vs:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32)
    return np.vstack(Vs), np.vstack(Fs).astype(np.uint32)


def _dashed_ribbon(points: np.ndarray, width: float, z: float, dash: float, gap: float):
    P = np.asarray(points, dtype=float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    parts = []
    s0 = 0.0
    while s0 < s[-1]:
        s1 = min(s0 + dash, s[-1])
        inner = (s > s0) & (s < s1)
        ss = np.concatenate([[s0], s[inner], [s1]])
        seg = np.column_stack([np.interp(ss, s, P[:, 0]), np.interp(ss, s, P[:, 1])])
        parts.append(_polyline_ribbon(seg, width, z))
        s0 = s1 + gap
    return _merge(parts)


def _mesh(V, F, rgb, opacity: float = 1.0, lambert: bool = False):
    import meshcat.geometry as mg
    geom = mg.TriangularMeshGeometry(np.asarray(V, dtype=np.float32), F)
    kw = dict(color=_hex(rgb), side=2)  # THREE.DoubleSide: strips are visible from both sides
    if opacity < 1.0:
        kw.update(transparent=True, opacity=opacity)
    mat = mg.MeshLambertMaterial(**kw) if lambert else mg.MeshBasicMaterial(**kw)
    return geom, mat


def _spring_polyline(n_coils: int = 6, amp: float = 0.045, lead: float = 0.12) -> np.ndarray:
    """Unit zig-zag along +Y from (0, 0) to (0, 1) (scaled to the spring length per frame)."""
    ys = np.linspace(lead, 1.0 - lead, 2 * n_coils + 1)
    xs = np.zeros_like(ys)
    xs[1:-1] = amp * np.where(np.arange(1, len(ys) - 1) % 2 == 1, 1.0, -1.0)
    return np.vstack([[0.0, 0.0], np.column_stack([xs, ys]), [0.0, 1.0]])


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _root_transform(center_xy) -> np.ndarray:
    """meshcat world <- {S}: rotate +90 deg about X, then bring ``center_xy`` to the origin."""
    R = _rot_x(math.pi / 2)
    c = R[:3, :3] @ np.array([center_xy[0], center_xy[1], 0.0])
    T = R.copy()
    T[:3, 3] = -c
    return T


# --------------------------------------------------------------------------- the scene
def _check_result(result):
    for name in ("t", "q", "ee", "desired", "params"):
        if not hasattr(result, name):
            raise InputError(f"result must be a pinmm SimulationResult (from pinmm.simulate or "
                             f"load_result); got {type(result).__name__} without {name!r}")
    t = np.asarray(result.t, dtype=float)
    q = np.asarray(result.q, dtype=float)
    if t.ndim != 1 or t.size < 1 or q.shape != (t.size, 5):
        raise InputError(f"result arrays have inconsistent shapes: t {t.shape}, q {q.shape} "
                         "(expected (N,) and (N, 5))")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise InputError("result.t or result.q contains non-finite values: nothing to animate")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise InputError("result.t must be strictly increasing")
    return t, q


def _frame_points(mm, q: np.ndarray, road) -> np.ndarray:
    """Points (k, 2) in {S} that the view must contain for configuration q."""
    from ..system.urdf import BODY_HEIGHT, WHEEL_RADIUS
    p = mm.params
    pts = mm.frame_positions(q)
    half = 0.5 * (p.a + 2 * WHEEL_RADIUS)
    out = [pts["joint1"], pts["joint2"], pts["end_effector"], pts["rear_axle"], pts["front_axle"]]
    x, y, psi = q[:3]
    R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    cx = 0.5 * p.a - p.b
    for dx in (-half, half):
        for dy in (-BODY_HEIGHT / 2, BODY_HEIGHT / 2):
            out.append(np.array([x, y]) + R @ np.array([cx + dx, dy]))
    for X in (x - p.b, x + p.a - p.b):
        out.append(np.array([X, float(road.height(X)) - GROUND_OFFSET - 0.05]))
    return np.array(out)


def _framing(mm, t, q, road, follow: bool):
    """(centre offset (dx, Y) [m], camera distance [m]): with ``follow`` the view centre is at
    X = x(t) + dx, else at X = x(0) + dx; the box is sized to hold the system over the whole
    run (follow) or at the first sample."""
    idx = np.unique(np.linspace(0, len(t) - 1, min(len(t), 200)).astype(int)) if follow else [0]
    rel = []
    for i in idx:
        P = _frame_points(mm, q[i], road)
        P[:, 0] -= q[i, 0]
        rel.append(P)
    P = np.vstack(rel)
    lo, hi = P.min(axis=0), P.max(axis=0)
    center = 0.5 * (lo + hi)
    W = (hi[0] - lo[0]) * 1.15 + 0.2
    H = (hi[1] - lo[1]) * 1.15 + 0.2
    tan = math.tan(math.radians(_FOV_DEG) / 2)
    dist = max(H / 2 / tan, W / 2 / (tan * _ASPECT * 0.8))
    # put the system right of the middle: the caption sits top left, the path trails behind
    center[0] -= 0.12 * 2 * dist * tan * _ASPECT
    return center, dist


def _build_scene(vis, result, mm, *, road=None, follow=True, play=True, q_static=None):
    """Draw the model, road, springs, desired line and trace under ``/meshcat/pinmm`` of
    ``vis`` and (with a result) set the animation. Returns a dict describing the scene."""
    _import_meshcat()
    import pinocchio as pin
    from meshcat.animation import Animation
    from pinocchio.visualize import MeshcatVisualizer

    if result is not None:
        t, q = _check_result(result)
    else:
        t, q = np.zeros(1), np.asarray(q_static, dtype=float)[None, :]
    p = mm.params
    if road is None:
        road = mm.road
    if not (hasattr(road, "height")):
        raise InputError(f"road must have a height(X) method, got {road!r}")
    root = vis["pinmm"]

    # -- camera, background, default helpers ------------------------------------------------
    center, dist = _framing(mm, t, q, road, follow)
    # meshcat's gradient background renders black with some WebGL back ends (its texture
    # format is no longer supported): hide it, the page behind the transparent canvas shows
    vis["/Background"].set_property("visible", False)
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    cam = vis["/Cameras/default/rotated/<object>"]
    cam.set_property("fov", _FOV_DEG)
    cam.set_property("near", 0.05)
    cam.set_property("far", 200.0)
    cam.set_property("position", [0.0, 0.0, float(dist)])  # on +Z of {S}, looking along -Z
    vis["/Cameras/default"].set_transform(np.eye(4))

    def view_center(i):
        return (q[i, 0] if follow else q[0, 0]) + center[0], center[1]

    root.set_transform(_root_transform(view_center(0)))

    # -- robot from the URDF visuals, placed by Pinocchio -------------------------------------
    gmodel = pin.buildGeomFromUrdfString(mm.model, mm.urdf_text, pin.VISUAL)
    gdata = gmodel.createData()
    data = mm.model.createData()
    mv = MeshcatVisualizer(mm.model, None, gmodel, data=data, visual_data=gdata)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mv.initViewer(viewer=root)
    mv.loadViewerModel(rootNodeName="robot")
    names = [g.name for g in gmodel.geometryObjects]

    def placements(qi):
        pin.forwardKinematics(mm.model, data, qi)
        pin.updateGeometryPlacements(mm.model, data, gmodel, gdata)
        return [gdata.oMg[k].homogeneous.copy() for k in range(len(names))]

    for k, T in enumerate(placements(q[0])):
        root[f"{ROBOT_NODE}/{names[k]}"].set_transform(T)

    # -- road -------------------------------------------------------------------------------
    tan = math.tan(math.radians(_FOV_DEG) / 2)
    half_view = dist * tan * _ASPECT * 1.6 + 0.5
    xc = [view_center(0)[0], view_center(len(t) - 1)[0]]
    X = np.arange(min(xc) - half_view, max(xc) + half_view,
                  min(0.02, getattr(road, "wavelength", 1.0) / 48.0))
    top = np.asarray(road.height(X), dtype=float) - GROUND_OFFSET
    bottom = np.full_like(top, top.min() - 3.0)
    V = np.empty((2 * len(X), 3))
    V[0::2, 0], V[0::2, 1], V[1::2, 0], V[1::2, 1] = X, top, X, bottom
    V[:, 2] = _Z_GROUND
    i = np.arange(len(X) - 1) * 2
    F = np.concatenate([np.column_stack([i, i + 1, i + 2]),
                        np.column_stack([i + 1, i + 3, i + 2])]).astype(np.uint32)
    root["road/ground"].set_object(*_mesh(V, F, COLORS["ground"]))
    root["road/surface"].set_object(*_mesh(*_polyline_ribbon(np.column_stack([X, top]), 0.012,
                                                             _Z_GROUND + 0.01), COLORS["road"]))

    # -- desired line (the task's infinite line across the drawn road, or the samples) -------
    task = getattr(result, "task", None) if result is not None else None
    if task is not None and hasattr(task, "alpha") and hasattr(task, "beta"):
        Xd = np.array([X[0], X[-1]])
        line = np.column_stack([Xd, task.alpha * Xd + task.beta])
    elif result is not None:
        line = np.asarray(result.desired, dtype=float)
    else:
        line = None
    if line is not None and len(line) > 1:
        root["desired"].set_object(*_mesh(*_dashed_ribbon(line, 0.010, _Z_LINES + 0.005, 0.05,
                                                          0.035), COLORS["desired"]))

    # -- springs ----------------------------------------------------------------------------
    spring_v, spring_f = _polyline_ribbon(_spring_polyline(), 0.016, 0.0)
    for name in ("rear", "front"):
        root[f"springs/{name}"].set_object(*_mesh(spring_v, spring_f, COLORS["spring"]))

    def spring_poses(qi):
        pts = mm.frame_positions(qi)
        out = []
        for name, Xn in (("rear", qi[0] - p.b), ("front", qi[0] + p.a - p.b)):
            axle = pts[f"{name}_axle"]
            ground = float(road.height(Xn)) - GROUND_OFFSET
            length = max(axle[1] - ground, 1e-3)
            out.append((name, [float(axle[0]), ground, _Z_SPRING], [1.0, float(length), 1.0]))
        return out

    for name, pos, scale in spring_poses(q[0]):
        root[f"springs/{name}"].set_transform(np.eye(4))
        root[f"springs/{name}"].set_property("position", pos)
        root[f"springs/{name}"].set_property("scale", scale)

    info = {"center": [float(c) for c in center], "distance": float(dist), "follow": follow,
            "geometries": names, "ground_offset": GROUND_OFFSET}
    if result is None:
        return info

    # -- the end effector's path, revealed as the animation plays ----------------------------
    ee = np.asarray(result.ee, dtype=float)
    n_chunks = int(min(120, max(1, len(t) - 1)))
    bounds = np.unique(np.linspace(0, len(t) - 1, n_chunks + 1).astype(int))
    trace_nodes = []
    for c in range(len(bounds) - 1):
        a, b = bounds[c], bounds[c + 1]
        V, F = _polyline_ribbon(ee[a:b + 1], 0.026, _Z_LINES)
        if not len(V):
            continue
        node = f"trace/{c:03d}"
        root[node].set_object(*_mesh(V, F, COLORS["trace"]))
        trace_nodes.append((node, float(t[a] - t[0]), float(t[b] - t[0])))

    # -- animation: one key per sample, times = result.t - t[0] [s] ---------------------------
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    fps = 1.0 / dt
    anim = Animation(default_framerate=fps)
    for i in range(len(t)):
        frame_no = (t[i] - t[0]) * fps
        with anim.at_frame(root, frame_no) as fr:
            for k, T in enumerate(placements(q[i])):
                fr[f"{ROBOT_NODE}/{names[k]}"].set_transform(T)
            for name, pos, scale in spring_poses(q[i]):
                fr[f"springs/{name}"].set_property("position", "vector3", pos)
                fr[f"springs/{name}"].set_property("scale", "vector3", scale)
            if follow or i in (0, len(t) - 1):
                fr.set_transform(_root_transform(view_center(i)))
    for node, t_on, t_end in trace_nodes:
        # a trace chunk appears once the end effector has passed its end
        with anim.at_frame(root, 0) as fr:
            fr[node].set_property("visible", "boolean", t_on <= 0.0 and t_end <= 0.0)
        with anim.at_frame(root, t_end * fps) as fr:
            fr[node].set_property("visible", "boolean", True)
    vis.set_animation(anim, play=play, repetitions=1)
    info.update(duration=float(t[-1] - t[0]), samples=int(len(t)), dt=dt,
                trace_chunks=len(trace_nodes))
    return info


# --------------------------------------------------------------------------- static HTML
def _main_js() -> str:
    meshcat = _import_meshcat()
    path = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ViewerError(f"cannot read meshcat's viewer script {path}: {exc}") from exc


def _legend_html(result, info, title) -> str:
    def sw(key, label, shape="box"):
        r, g, b = (int(round(255 * c)) for c in COLORS[key])
        style = (f"background:rgb({r},{g},{b});" if shape == "box" else
                 f"border-top:3px {'dashed' if shape == 'dash' else 'solid'} rgb({r},{g},{b});"
                 "height:0;margin-top:6px;")
        return (f'<div class="pinmm-row"><span class="pinmm-sw" style="{style}"></span>'
                f"{_html.escape(label)}</div>")

    p = result.params
    task = getattr(result, "task", None)
    line = task.describe() if hasattr(task, "describe") else "the desired path"
    mode = "with" if getattr(result, "interaction", True) else "without"
    if title is None:
        name = getattr(task, "name", "") or "Mobile manipulator"
        title = f"{name}: {mode} dynamic interaction"
    sub = (f"v = {p.v:g} m/s, road U0 = {p.U0:g} m, wavelength = {p.wavelength:g} m; "
           f"t = 0 to {info['duration']:.3g} s, {info['samples']} samples "
           f"(dt = {info['dt']:.3g} s), elbow {getattr(result, 'elbow', 1):+d}")
    rows = "".join([
        sw("vehicle", "vehicle body (heave y, pitch psi)"),
        sw("wheel", "wheels (rigid on the body)"),
        sw("link1", "link 1 (theta1)"),
        sw("link2", "link 2 (theta2)"),
        sw("end_effector", "end effector"),
        sw("trace", "end-effector path so far", "line"),
        sw("desired", f"desired line {line}", "dash"),
        sw("spring", "suspension spring-dampers (axle to road)", "line"),
        sw("ground", f"road U(X), drawn {GROUND_OFFSET:.2f} m below so the wheels rest on it at "
                     "y = 0"),
    ])
    note = ("Side view of the XY plane ({S}: X forward, Y up); poses from Pinocchio. "
            "Play, pause and scrub the time under Open Controls &rarr; Animations; drag to orbit, "
            "scroll to zoom." + (" The camera follows the vehicle." if info["follow"] else ""))
    return f"""
<div id="pinmm-overlay">
  <div id="pinmm-title">{_html.escape(title)}</div>
  <div id="pinmm-sub">{_html.escape(sub)}</div>
  <div id="pinmm-legend">{rows}</div>
  <div id="pinmm-note">{note}</div>
  <div id="pinmm-time">t = 0.00 s</div>
</div>"""


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
  body {{ margin: 0; font-family: Helvetica, Arial, sans-serif; }}
  #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden;
    background: linear-gradient(#ffffff, #e4e8ee); }}
  #pinmm-overlay {{ position: absolute; left: 8px; top: 8px; max-width: 340px;
    background: rgba(255,255,255,0.80); border: 1px solid #ccc; border-radius: 6px;
    padding: 6px 9px; font-size: 11px; color: #222; pointer-events: none; }}
  #pinmm-title {{ font-size: 14px; font-weight: bold; margin-bottom: 2px; }}
  #pinmm-sub {{ color: #555; margin-bottom: 4px; }}
  .pinmm-row {{ display: flex; align-items: flex-start; line-height: 14px; }}
  .pinmm-sw {{ display: inline-block; flex: 0 0 20px; width: 20px; height: 10px;
    margin: 2px 6px 0 0; border-radius: 2px; border: 1px solid rgba(0,0,0,0.15); }}
  #pinmm-note {{ color: #555; margin-top: 4px; }}
  #pinmm-time {{ font-weight: bold; margin-top: 4px; font-variant-numeric: tabular-nums; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{overlay}
<script>
{mainjs}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  function bytes(s) {{
    var b = atob(s), a = new Uint8Array(b.length);
    for (var i = 0; i < b.length; i++) a[i] = b.charCodeAt(i);
    return a;
  }}
  var commands = [
{commands}
  ];
  for (var i = 0; i < commands.length; i++) viewer.handle_command_bytearray(bytes(commands[i]));
  window.pinmm = {{ ready: true, scene: {scene}, root: {root_path} }};
  var label = document.getElementById("pinmm-time");
  function tick() {{
    if (label) label.textContent = "t = " + viewer.animator.time.toFixed(2) + " s";
    requestAnimationFrame(tick);
  }}
  tick();
}})();
</script>
</body>
</html>
"""


def _page(messages, result, info, title=None) -> str:
    overlay = _legend_html(result, info, title)
    commands = ",\n".join('"' + base64.b64encode(m).decode("ascii") + '"' for m in messages)
    root_path = json.dumps([s for s in ROOT_NODE.split("/") if s])
    page_title = title or "pinmm: " + (getattr(getattr(result, "task", None), "name", "") or
                                       "mobile manipulator")
    return _PAGE.format(title=_html.escape(page_title), overlay=overlay,
                        mainjs=_main_js().replace("</script>", "<\\/script>"),
                        commands=commands, scene=json.dumps(info), root_path=root_path)


def _write(path, text: str) -> Path:
    path = Path(os.fspath(path))
    if path.is_dir():
        raise InputError(f"cannot write the HTML to {str(path)!r}: it is a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise ViewerError(f"cannot write the HTML file {str(path)!r}: {exc}") from exc
    return path


def scene_html(result, *, model=None, road=None, follow: bool = True,
               title: str | None = None) -> str:
    """The self-contained HTML page of :func:`export_html`, as a string (no server needed)."""
    meshcat = _import_meshcat()
    from ..system.model import MobileManipulator
    _check_result(result)
    if model is not None and not isinstance(model, MobileManipulator):
        raise InputError(f"model must be a pinmm.MobileManipulator, got {type(model).__name__}")
    if model is None or model.params != result.params:
        model = MobileManipulator(result.params)
    rec = _Recorder()
    vis = meshcat.Visualizer(window=rec)
    info = _build_scene(vis, result, model, road=road, follow=follow, play=True)
    return _page(rec.messages, result, info, title)


def export_html(result, path, *, model=None, road=None, follow: bool = True,
                title: str | None = None) -> Path:
    """Write ``result`` as a self-contained, offline HTML animation; returns the path.

    The page embeds meshcat's viewer (three.js included) and the scene as meshcat commands; it
    loads nothing from the network. It autoplays once in real time (animation time
    t - t[0] [s], one key frame per sample); the time slider and the play / pause / reset
    buttons are under "Open Controls" -> "Animations". A caption explains the colours. No
    meshcat server is started.

    Frames and units: everything is drawn in the XY plane of the world frame {S} (X forward,
    Y up, Z towards the camera), lengths in m, under the node ``/meshcat/pinmm`` whose
    transform maps {S} to meshcat's Z-up world (positions relative to that node are positions
    in {S}). The robot is placed from ``result.q`` = [x, y, psi, theta1, theta2] [m, m, rad,
    rad, rad] by Pinocchio's kinematics, the road at U(X) - ``GROUND_OFFSET`` [m], the
    end-effector path from ``result.ee`` [m] and the desired line Y = alpha X + beta [m].

    Args:
        result: a :class:`pinmm.SimulationResult` (from :func:`pinmm.simulate.simulate` or
            :func:`load_result`).
        path: the HTML file to write (parent folders are created).
        model: the :class:`pinmm.MobileManipulator` to draw (default: built from
            ``result.params``; a model with other parameters is replaced by one with the
            result's).
        road: the road the run used, with ``height(X)`` [m] of X [m] in {S} (default:
            HarmonicRoad(U0 [m], wavelength [m]) of the params).
        follow: the camera follows the vehicle (True) or stays framed on the first sample.
        title: the page's title (default from the task and the interaction option).

    In the page, ``viewer`` is meshcat's viewer (``viewer.scene``, ``viewer.animator``,
    ``viewer.scene_tree``) and ``window.pinmm.scene`` describes the framing.
    """
    return _write(path, scene_html(result, model=model, road=road, follow=follow, title=title))


# --------------------------------------------------------------------------- saved results
#: Arrays written by SimulationResult.to_json that load_result needs.
_REQUIRED_ARRAYS = ("t", "x", "y", "psi", "theta1", "theta2", "ee_X", "ee_Y")
#: Arrays it reads when present (all (N,), finite).
_OPTIONAL_ARRAYS = tuple(f"{d}{n}" for d in ("d", "dd")
                         for n in ("x", "y", "psi", "theta1", "theta2")) + (
    "tau1", "tau2", "traction", "fx", "fy", "F1", "F2", "N1", "N2", "ee_error")
_METHODS = ("exact", "paper")


def _is_number(v) -> bool:
    """A JSON number representable as a float (an integer too large for one is not; NaN and
    inf are numbers here and are reported by the finiteness checks)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        float(v)
    except OverflowError:
        return False
    return True


def load_result(path):
    """Read a result saved by :meth:`pinmm.SimulationResult.to_json` back into a
    :class:`pinmm.SimulationResult`.

    The JSON holds the sampled arrays (SI units: t [s], x, y [m], psi, theta1, theta2 [rad],
    ee_X, ee_Y [m] in {S}, ...) and the inputs (parameters, task, options); ``work`` and
    ``energy`` are not saved and come back as NaN arrays, ``y0`` and the tolerances as saved.

    The file is validated before use: the keys ``inputs`` (with ``params`` and ``task``) and
    ``arrays`` (with t, x, y, psi, theta1, theta2, ee_X, ee_Y) are required; every array must
    be numeric, finite and of the shape (N,) of ``t`` (N >= 1), ``t`` strictly increasing;
    ``inputs.params`` must be valid :class:`pinmm.Params` fields; ``inputs.task`` a straight
    line {alpha, beta (finite), v_f (None or >= 0 m/s), name}; ``elbow`` +1 or -1;
    ``interaction`` true or false; ``method`` "exact" or "paper"; ``dt`` > 0 s, ``t_end``,
    ``rtol``, ``atol``, ``y0`` (4 values) finite.

    Raises:
        InputError: the file is missing or not a file, is not JSON, or a field is missing or
            invalid (the message names the path and the field, e.g. ``arrays.psi`` or
            ``inputs.elbow``, with the offending value and the rule).
    """
    from ..errors import ParameterError
    from ..params import Params
    from ..results import SimulationResult
    from ..tasks import StraightLine

    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"path = {path!r} is invalid: must be a file path (str or "
                         "os.PathLike)") from None
    where = repr(str(path))
    if not path.exists():
        raise InputError(f"result file not found: {where}")
    if not path.is_file():
        raise InputError(f"result path {where} is not a file (a directory?)")
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read the result file {where} as JSON: {exc}") from None

    def bad(field_name: str, why: str) -> InputError:
        return InputError(f"{where}: {field_name} {why}")

    if not isinstance(d, dict) or not isinstance(d.get("inputs"), dict) or \
            not isinstance(d.get("arrays"), dict):
        raise InputError(f"{where} is not a pinmm result: expected the keys 'inputs' and "
                         "'arrays' (objects) written by SimulationResult.to_json")
    inputs, arrays = d["inputs"], d["arrays"]
    # ------------------------------------------------------------------ arrays
    missing = [k for k in _REQUIRED_ARRAYS if k not in arrays]
    if missing:
        raise bad("arrays", f"lack {missing} (required: {list(_REQUIRED_ARRAYS)})")
    loaded: dict[str, np.ndarray] = {}
    for name in _REQUIRED_ARRAYS + _OPTIONAL_ARRAYS:
        if name not in arrays:
            continue
        raw = arrays[name]
        if not isinstance(raw, list) or not all(_is_number(x) for x in raw):
            raise bad(f"arrays.{name}", f"= {_short(raw)} is invalid: must be a flat list of "
                                        "numbers")
        a = np.asarray(raw, dtype=float)
        bad_idx = np.flatnonzero(~np.isfinite(a))
        if bad_idx.size:
            i = int(bad_idx[0])
            raise bad(f"arrays.{name}", f"has {bad_idx.size} non-finite value(s) ({name}[{i}] "
                                        f"= {float(a[i])!r}): every sample must be finite")
        loaded[name] = a
    t = loaded["t"]
    N = t.size
    if N < 1:
        raise bad("arrays.t", "is empty: a result needs at least one sample")
    for name, a in loaded.items():
        if a.shape != (N,):
            raise bad(f"arrays.{name}", f"has shape {a.shape}, expected ({N},) like arrays.t")
    if N > 1 and not np.all(np.diff(t) > 0):
        i = int(np.flatnonzero(~(np.diff(t) > 0))[0])
        raise bad("arrays.t", f"must be strictly increasing [s]: t[{i}] = {t[i]!r}, "
                              f"t[{i + 1}] = {t[i + 1]!r}")
    # ------------------------------------------------------------------ inputs
    for key in ("params", "task"):
        if key not in inputs:
            raise bad("inputs", f"lack {key!r} (required: ['params', 'task'])")
    if not isinstance(inputs["params"], dict):
        raise bad("inputs.params", f"= {_short(inputs['params'])} is invalid: must be an "
                                   "object of Params fields")
    try:
        params = Params(**inputs["params"])
    except (TypeError, ParameterError) as exc:
        raise bad("inputs.params", f"is invalid: {exc}") from None
    task_d = inputs["task"]
    if not isinstance(task_d, dict) or "alpha" not in task_d or "beta" not in task_d:
        raise bad("inputs.task", f"= {_short(task_d)} is invalid: expected a straight line "
                                 "{'alpha', 'beta', 'v_f', 'name'} (results of other task "
                                 "objects cannot be loaded)")
    for key in ("alpha", "beta"):
        v = task_d[key]
        if not _is_number(v) or not math.isfinite(v):
            raise bad(f"inputs.task.{key}", f"= {v!r} is invalid: must be a finite number "
                                            f"({'[m/m]' if key == 'alpha' else '[m]'})")
    v_f = task_d.get("v_f")
    if v_f is not None and (not _is_number(v_f) or not math.isfinite(v_f) or v_f < 0):
        raise bad("inputs.task.v_f", f"= {v_f!r} is invalid: must be null or a finite speed "
                                     ">= 0 m/s")
    name = task_d.get("name", "")
    if not isinstance(name, str):
        raise bad("inputs.task.name", f"= {name!r} is invalid: must be a string")
    task = StraightLine(task_d["alpha"], task_d["beta"], v_f, name)
    elbow = inputs.get("elbow", 1)
    if not _is_number(elbow) or elbow not in (1, -1):
        raise bad("inputs.elbow", f"= {elbow!r} is invalid: must be +1 or -1")
    interaction = inputs.get("interaction", True)
    if not isinstance(interaction, bool):
        raise bad("inputs.interaction", f"= {interaction!r} is invalid: must be true or false")
    method = inputs.get("method", "exact")
    if method not in _METHODS:
        raise bad("inputs.method", f"= {method!r} is invalid: must be one of {list(_METHODS)}")

    def scalar(key, default, rule, unit):
        v = inputs.get(key, default)
        ok = _is_number(v) and math.isfinite(v) and (
            rule == "finite" or (rule == "> 0" and v > 0) or (rule == ">= 0" and v >= 0))
        if not ok:
            raise bad(f"inputs.{key}", f"= {v!r} is invalid: must be a finite number "
                                       f"{'' if rule == 'finite' else rule + ' '}[{unit}]")
        return float(v)

    dt = scalar("dt", float(np.median(np.diff(t))) if N > 1 else 0.01, "> 0", "s")
    t_end = scalar("t_end", float(t[-1]), ">= 0", "s")
    rtol = scalar("rtol", 1e-9, "> 0", "-")
    atol = scalar("atol", 1e-12, "> 0", "-")
    y0 = inputs.get("y0", [0.0] * 4)
    if not isinstance(y0, list) or len(y0) != 4 or not all(
            _is_number(x) and math.isfinite(x) for x in y0):
        raise bad("inputs.y0", f"= {_short(y0)} is invalid: must be 4 finite numbers "
                               "(y [m], psi [rad], dy [m/s], dpsi [rad/s])")
    for key in ("status", "message"):
        if key in d and not isinstance(d[key], str):
            raise bad(key, f"= {_short(d[key])} is invalid: must be a string")
    lift_off = d.get("lift_off")
    if lift_off is not None and (not _is_number(lift_off) or not math.isfinite(lift_off)):
        raise bad("lift_off", f"= {lift_off!r} is invalid: must be null or a time [s]")
    nfev = d.get("nfev", 0) or 0
    if not isinstance(nfev, int) or isinstance(nfev, bool) or nfev < 0:
        raise bad("nfev", f"= {nfev!r} is invalid: must be an integer >= 0")
    wall = d.get("wall_time", 0.0) or 0.0
    if not _is_number(wall) or not math.isfinite(wall) or wall < 0:
        raise bad("wall_time", f"= {wall!r} is invalid: must be a finite time >= 0 s")

    zeros, nans = np.zeros(N), np.full(N, np.nan)

    def arr(key, default=None):
        return loaded.get(key, default)

    names = ("x", "y", "psi", "theta1", "theta2")
    q = np.column_stack([arr(n) for n in names])
    qd = np.column_stack([arr("d" + n, zeros) for n in names])
    qdd = np.column_stack([arr("dd" + n, zeros) for n in names])
    desired = np.array([task.desired(ti)[0] for ti in t]).reshape(N, 2)
    ee = np.column_stack([arr("ee_X"), arr("ee_Y")])
    F = np.column_stack([arr("F1", nans), arr("F2", nans)])
    loads = np.column_stack([arr("N1", nans), arr("N2", nans)])
    return SimulationResult(
        t=t, q=q, qd=qd, qdd=qdd, tau1=arr("tau1", nans), tau2=arr("tau2", nans),
        traction=arr("traction", nans), fx=arr("fx", nans), fy=arr("fy", nans),
        suspension_forces=F, wheel_loads=loads, ee=ee, desired=desired,
        ee_error=arr("ee_error", np.linalg.norm(ee - desired, axis=1)), work=nans.copy(),
        energy=nans.copy(), params=params, task=task, interaction=interaction,
        elbow=int(elbow), method=method, dt=dt, t_end=t_end, rtol=rtol, atol=atol,
        y0=np.asarray(y0, dtype=float), status=str(d.get("status", "finished")),
        message=str(d.get("message", "")), lift_off=lift_off, nfev=nfev,
        wall_time=float(wall), extra={"loaded_from": str(path), "not_saved": ["work", "energy"]})


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


# --------------------------------------------------------------------------- command line
def _common_arguments(parser: argparse.ArgumentParser) -> None:
    src = parser.add_argument_group("what to show")
    src.add_argument("--example", type=int, choices=(1, 2), default=1,
                     help="the paper's Example 1 (Y = 1.2 m) or 2 (Y = 0.35 X + 0.4 m); "
                          "default 1")
    src.add_argument("--t-end", type=float, default=10.0, metavar="SECONDS",
                     help="simulated duration [s] (default 10)")
    src.add_argument("--no-interaction", action="store_true",
                     help="simulate without the arm's dynamic reaction on the vehicle")
    src.add_argument("--elbow", type=int, choices=(1, -1), default=1,
                     help="inverse-kinematics branch: +1 (theta2 > 0, default) or -1")
    src.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                     help="change a parameter (SI units), e.g. --set k1=1500; repeatable")
    src.add_argument("--alpha", type=float, default=None,
                     help="slope of the line (overrides --example)")
    src.add_argument("--beta", type=float, default=None,
                     help="intercept of the line [m] (overrides --example)")
    src.add_argument("--method", choices=("exact", "paper"), default="exact",
                     help="the exact servo-constraint method (default) or the paper's Section V")
    src.add_argument("--result", metavar="FILE",
                     help="show a saved result (JSON from SimulationResult.to_json) instead of "
                          "simulating")
    src.add_argument("--static-camera", action="store_true",
                     help="keep the camera on the first frame instead of following the vehicle")


def add_view_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Options of ``pinmm view`` (live viewer in the browser)."""
    _common_arguments(parser)
    parser.add_argument("--port", type=int, default=None,
                        help="port of the viewer page on 127.0.0.1, 1..65535 or 0 for any free "
                             "port (default: first free in 7000-7099)")
    parser.add_argument("--timeout", type=float, default=300.0, metavar="SECONDS",
                        help="give up if no browser connects within this time (default 300)")
    parser.add_argument("--open", action="store_true", help="open the page in a web browser")
    parser.add_argument("--html", metavar="FILE",
                        help="also write the animation as a self-contained HTML file (its "
                             "folder must exist)")
    return parser


def add_animate_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Options of ``pinmm animate`` (writes a self-contained HTML animation, no server)."""
    _common_arguments(parser)
    parser.add_argument("--html", metavar="FILE", default="pinmm_animation.html",
                        help="the HTML file to write, in an existing folder (default "
                             "pinmm_animation.html)")
    parser.add_argument("--port", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--timeout", type=float, default=None, help=argparse.SUPPRESS)
    return parser


def _check_html_path(path, option: str = "--html") -> Path:
    """The HTML output path, checked before any simulation: not a directory, its folder
    exists and is writable, an existing file is writable (InputError otherwise)."""
    try:
        p = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"{option} = {path!r} is invalid: must be a file path") from None
    if not str(p).strip() or p.name in ("", ".", ".."):
        raise InputError(f"{option} = {str(path)!r} is invalid: must name an HTML file")
    if p.is_dir():
        raise InputError(f"{option} = {str(p)!r} is invalid: it is a directory; give a file "
                         "name such as run.html")
    parent = p.parent
    if not parent.exists():
        raise InputError(f"{option} = {str(p)!r} is invalid: its folder {str(parent)!r} does "
                         "not exist (create it first)")
    if not parent.is_dir():
        raise InputError(f"{option} = {str(p)!r} is invalid: {str(parent)!r} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{option} = {str(p)!r} is invalid: the folder {str(parent)!r} is not "
                         "writable")
    if p.exists() and (not p.is_file() or not os.access(p, os.W_OK)):
        raise InputError(f"{option} = {str(p)!r} is invalid: the existing file is not "
                         "writable")
    existed = p.exists()
    try:  # the real test (os.access says yes to root everywhere, /proc included)
        with open(p, "a"):
            pass
    except OSError as exc:
        raise InputError(f"{option} = {str(p)!r} is invalid: cannot write there "
                         f"({exc.strerror or exc})") from None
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
    the simulation (InputError naming the option, the value and the rule)."""
    if command == "view":
        _check_cli_port(getattr(args, "port", None))
        timeout = getattr(args, "timeout", None)
        if timeout is not None:
            _positive_timeout(timeout, "--timeout")
        html = getattr(args, "html", None)
        if html:
            _check_html_path(html)
    else:
        html = getattr(args, "html", None)
        _check_html_path("pinmm_animation.html" if html is None else html)


def _result_from_args(args):
    """Load ``args.result`` or simulate the chosen example with the options."""
    if getattr(args, "result", None):
        if getattr(args, "set", None):
            raise InputError("--set cannot change a saved --result (its parameters are stored "
                             "in the file); drop one of the two")
        return load_result(args.result)
    from ..params import Params
    from ..simulate import simulate
    from ..tasks import StraightLine, example_task
    params = Params.from_assignments(getattr(args, "set", []) or [])
    task = example_task(getattr(args, "example", 1))
    alpha, beta = getattr(args, "alpha", None), getattr(args, "beta", None)
    if alpha is not None or beta is not None:
        task = StraightLine(task.alpha if alpha is None else alpha,
                            task.beta if beta is None else beta, name="custom")
    return simulate(task, params, t_end=getattr(args, "t_end", 10.0),
                    interaction=not getattr(args, "no_interaction", False),
                    elbow=getattr(args, "elbow", 1), method=getattr(args, "method", "exact"))


def _report(result, out) -> None:
    print(f"run: {result!r}", file=out)
    if not getattr(result, "finished", True):
        print(f"note: the run stopped early: {result.message}", file=out)


def cli_animate(args, out=None) -> int:
    """``pinmm animate``: simulate (or load) a run and write it as an offline HTML animation.
    Starts no server. Returns the exit status (0).

    The HTML path (``--html``: not a directory, in an existing writable folder) is checked
    before simulating; a bad one raises InputError at once."""
    out = out if out is not None else sys.stdout
    _check_cli_args(args, "animate")
    result = _result_from_args(args)
    _report(result, out)
    start = time.perf_counter()
    follow = not getattr(args, "static_camera", False)
    html = getattr(args, "html", None)
    path = export_html(result, "pinmm_animation.html" if html is None else html, follow=follow)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - start:.2f}"
          " s); open it in a web browser (works offline)", file=out)
    return 0


def cli_view(args, out=None) -> int:
    """``pinmm view``: serve the animation on http://127.0.0.1:PORT/static/, print the URL,
    wait for a browser (``--timeout`` [s]), keep serving until Ctrl-C, then stop the server.
    Returns the exit status (0; a browser that never comes raises ViewerError).

    ``--port`` (1..65535, or 0 for any free port), ``--timeout`` (> 0 s) and ``--html`` are
    checked before simulating; a bad one raises InputError at once."""
    out = out if out is not None else sys.stdout
    _check_cli_args(args, "view")
    result = _result_from_args(args)
    _report(result, out)
    timeout = getattr(args, "timeout", None) or 300.0
    follow = not getattr(args, "static_camera", False)
    with Viewer(params=result.params, port=getattr(args, "port", None),
                open=getattr(args, "open", False)) as v:
        print(f"meshcat viewer: {v.url}  (listening on 127.0.0.1 only; Ctrl-C to stop)",
              file=out, flush=True)
        v.wait_for_browser(timeout)
        if getattr(args, "html", None):
            path = v.export_html(result, args.html, follow=follow)
            print(f"wrote {path}", file=out)
        else:
            v.animate(result, follow=follow)
        print("browser connected; playing the animation (replay it from Open Controls -> "
              "Animations). Ctrl-C to stop.", file=out, flush=True)
        try:
            while True:
                v._require_open()  # raises ViewerError if the server died
                time.sleep(0.5)
        except KeyboardInterrupt:
            print("stopping the viewer", file=out)
    return 0


def _main(argv=None) -> int:  # pragma: no cover - the lead wires cli_view/cli_animate in cli.py
    parser = argparse.ArgumentParser(prog="python -m pinmm.viz")
    sub = parser.add_subparsers(dest="command", required=True)
    add_view_arguments(sub.add_parser("view", help="live meshcat viewer"))
    add_animate_arguments(sub.add_parser("animate", help="write an offline HTML animation"))
    args = parser.parse_args(argv)
    try:
        return cli_view(args) if args.command == "view" else cli_animate(args)
    except PinmmError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main())
