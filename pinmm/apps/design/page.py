"""The design page: a viser server on 127.0.0.1 whose every control redraws the panels of
:func:`pinmm.apps.design.panels` and replaces the 3D animation by a new time-domain run.

Network. viser's own server (an HTTP + websocket server from the ``websockets`` package)
binds 127.0.0.1 on an ephemeral port and knows nothing of Host headers. The page's public
port is a small guard in front of it (:class:`HostGuard`, also on 127.0.0.1): it reads each
connection's request head and answers HTTP 403 unless the Host header is
``127.0.0.1:PORT`` or ``localhost:PORT`` and any Origin header is ``http://`` one of these
(a DNS-rebinding page sends its own host name; another site's page sends its own origin);
otherwise it forwards the connection, bytes both ways, to viser. (viser's own port stays
open on 127.0.0.1 without that check: it is an ephemeral port the page never shows, and
viser offers no hook to check requests.) viser serves its client from the installed package
(one self-contained ``index.html``): nothing is loaded from the internet.

Sessions. Every browser tab is its own session: its own controls, panels and 3D scene (viser's
per-client GUI and scene), so two pages open at once each see their own changes.

What is drawn in 3D (all in the XY plane of {S}, X forward, Y up, Z towards the camera, in m;
the same scene as :mod:`pinmm.viz.scene`, whose geometry helpers it uses): the URDF's visual
geometry placed by Pinocchio (``pinocchio.updateGeometryPlacements``) at every sample of the
run, the wheels on the road (``pinmm.viz.scene.wheel_heights``), the road drawn
``GROUND_OFFSET`` below its height, the springs (zig-zags from the wheel centres to the axle
points), the dashed desired line and the end-effector trace, which grows as the animation
plays. The run (:func:`pinmm.simulate`, 10 s sampled at 0.02 s, and the poses of every
visual) is computed on each change (once a dragged slider has rested 0.15 s) in the page's
worker process (:mod:`pinmm.apps.design.worker`), so that it does not hold this process's GIL
against the page's updates; the old animation keeps playing until the new one is ready.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import html
import io
import logging
import math
import sys
import threading
import time

import numpy as np
import pinocchio as pin

try:  # the optional extra: without it DesignServer says how to install it
    import viser
except ImportError:  # pragma: no cover - exercised by monkeypatching in the tests
    viser = None

from ...errors import InputError, PinmmError, ViewerError
from ...params import Params
from ...road import HarmonicRoad, ISO8608_CLASSES, ISO8608Road
from ...simulate import simulate
from ...system.model import MobileManipulator
from ...system.urdf import WHEEL_RADIUS
from ...tasks import StraightLine, example_task
from ...viz.scene import COLORS, GROUND_OFFSET, WHEEL_AXLES, wheel_heights, wheel_of_frame
from ...viz.shapes import dashed_ribbon, polyline_ribbon, spring_polyline
from .panels import (CURVE_OUTPUTS, FIELD_GROUPS, FIELD_RANGES, DesignPanels, check_field,
                     panels, speed_grid)
from .worker import RunWorker

__all__ = ["DesignServer", "DesignSession", "HostGuard", "INSTALL_HINT", "RUN_SECONDS",
           "RUN_DT", "params_toml", "run_scene", "compute_run"]

#: What to do when viser is missing (one line).
INSTALL_HINT = ('the design page needs viser, an optional extra: pip install "pinmm[design]" '
                '(or pip install viser)')

#: Duration [s] and sampling interval [s] of the background time-domain run.
RUN_SECONDS = 10.0
RUN_DT = 0.02
#: Frames per second of the 3D animation (samples are picked by the wall clock).
FPS = 12.0
#: Seconds without a change before the background run starts (a dragged slider settles).
_RUN_DEBOUNCE = 0.15
#: Chunks of the end-effector trace (each appears once the end effector has passed it).
_TRACE_CHUNKS = 40
_NO_SHADOW = {"cast_shadow": False, "receive_shadow": False}
#: Depth (Z of {S}, towards the camera) of the springs [m], as in pinmm.viz.scene.
_Z_SPRING = 0.17
#: Smallest lift-off probability drawn on the logarithmic axis [-].
_P_FLOOR = 1e-9
#: Camera: vertical field of view [deg], (position, look-at) in {S} [m] (the scene moves so
#: that the vehicle's CoM stays at X = 0).
_FOV_DEG = 40.0
_CAMERA = ((0.25, 0.4, 6.0), (0.25, 0.4, 0.0))

_ROADS = ("harmonic (U0, wavelength)",) + tuple(f"ISO 8608 class {c}" for c in ISO8608_CLASSES)
_PLOT_SCALE = {"y": (1e3, "mm"), "psi": (180 / math.pi, "deg"), "theta1": (180 / math.pi, "deg"),
               "theta2": (180 / math.pi, "deg"), "tau1": (1.0, "N m"), "tau2": (1.0, "N m"),
               "N1": (1.0, "N"), "N2": (1.0, "N")}
_LABEL = {"y": "heave y", "psi": "pitch psi", "theta1": "theta1", "theta2": "theta2",
          "tau1": "tau1", "tau2": "tau2", "N1": "rear wheel load N1", "N2": "front wheel load N2"}


def _rgb255(rgb) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in rgb[:3])


def _css(rgb) -> str:
    r, g, b = _rgb255(rgb)
    return f"rgb({r}, {g}, {b})"


# ------------------------------------------------------------------------------ the guard
class HostGuard:
    """A TCP front for a local HTTP/websocket server that refuses a foreign Host or Origin.

    Listens on ``host`` (a loopback address) at ``port`` (0: any free port) and forwards each
    accepted connection to 127.0.0.1:``backend_port``. A connection whose first request head
    has a Host header other than ``127.0.0.1:PORT`` / ``localhost:PORT`` (PORT the guard's
    port), or an Origin header other than ``http://`` one of these, gets ``HTTP/1.1 403`` and
    is closed; the backend never sees it. (viser's HTTP server answers one request per
    connection, so the first head is the only one.) ``log`` is called with a line for each
    refused request (default: print it on stderr)."""

    def __init__(self, backend_port: int, host: str = "127.0.0.1", port: int = 0,
                 log=None):
        self.backend_port = int(backend_port)
        self.host = host
        self.port = int(port)
        self.refused = 0
        self._log = log if log is not None else (lambda text: print(text, file=sys.stderr))
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._stop: asyncio.Event | None = None
        self._error: BaseException | None = None

    @property
    def allowed_hosts(self) -> frozenset:
        return frozenset({f"127.0.0.1:{self.port}", f"localhost:{self.port}"})

    def start(self) -> "HostGuard":
        ready = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(ready,), daemon=True,
                                        name="pinmm-design-guard")
        self._thread.start()
        ready.wait(10.0)
        if self._error is not None:
            raise ViewerError(f"cannot listen on {self.host} port {self.port}: {self._error}")
        return self

    def _run(self, ready: threading.Event) -> None:
        loop = asyncio.new_event_loop()
        self._loop = loop

        async def main():
            self._stop = asyncio.Event()
            try:
                server = await asyncio.start_server(self._handle, self.host, self.port)
            except OSError as exc:
                self._error = exc
                ready.set()
                return
            self.port = server.sockets[0].getsockname()[1]
            ready.set()
            async with server:
                await self._stop.wait()

        try:
            loop.run_until_complete(main())
        finally:
            loop.close()

    def stop(self) -> None:
        if self._loop is not None and self._stop is not None and not self._loop.is_closed():
            try:
                self._loop.call_soon_threadsafe(self._stop.set)
            except RuntimeError:  # loop already closed
                pass
        if self._thread is not None:
            self._thread.join(5.0)

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        try:
            head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), 30.0)
        except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, asyncio.TimeoutError,
                ConnectionError):
            writer.close()
            return
        headers = {}
        for line in head.decode("latin-1").split("\r\n")[1:]:
            name, sep, value = line.partition(":")
            if sep:
                headers[name.strip().lower()] = value.strip()
        host = headers.get("host", "").lower()
        origin = headers.get("origin")
        allowed = self.allowed_hosts
        bad = None
        if host not in allowed:
            bad = f"Host {host!r}"
        elif origin is not None and origin.lower() not in {f"http://{h}" for h in allowed}:
            bad = f"Origin {origin!r}"
        if bad is not None:
            self.refused += 1
            self._log(f"pinmm design: refused a request with {bad} (expected one of "
                      f"{sorted(allowed)})")
            body = f"403 Forbidden: {bad} is not this server\n".encode()
            writer.write(b"HTTP/1.1 403 Forbidden\r\nContent-Type: text/plain\r\n"
                         b"Connection: close\r\nContent-Length: " + str(len(body)).encode()
                         + b"\r\n\r\n" + body)
            try:
                await writer.drain()
            except ConnectionError:
                pass
            writer.close()
            return
        try:
            br, bw = await asyncio.open_connection("127.0.0.1", self.backend_port)
        except OSError:
            writer.close()
            return
        bw.write(head)

        async def pipe(src: asyncio.StreamReader, dst: asyncio.StreamWriter):
            try:
                while True:
                    data = await src.read(65536)
                    if not data:
                        break
                    dst.write(data)
                    await dst.drain()
            except (ConnectionError, asyncio.CancelledError):
                pass
            finally:
                try:
                    dst.close()
                except RuntimeError:  # pragma: no cover - loop closing
                    pass

        await asyncio.gather(pipe(reader, bw), pipe(br, writer))


# ------------------------------------------------------------------------------ the 3D run
def _geometry_info(mm: MobileManipulator):
    """(geometry model, [(name, kind, size, rgb, wheel)]) of the URDF's visuals: kind "box"
    (size = full dimensions [m]), "cylinder" ((radius, length) [m], axis Z), "sphere"
    (radius [m]) or "mesh" ((vertices, faces)); ``wheel`` 0 rear / 1 front / None."""
    gmodel = pin.buildGeomFromUrdfString(mm.model, mm.urdf_text, pin.VISUAL)
    names = getattr(mm, "urdf_names", None) or {}
    axles = {names.get(role, role): w for role, w in WHEEL_AXLES.items()}
    out = []
    for g in gmodel.geometryObjects:
        geom = g.geometry
        if hasattr(geom, "halfSide"):
            kind, size = "box", tuple(float(2 * h) for h in geom.halfSide)
        elif hasattr(geom, "halfLength"):
            kind, size = "cylinder", (float(geom.radius), float(2 * geom.halfLength))
        elif hasattr(geom, "radius"):
            kind, size = "sphere", float(geom.radius)
        else:
            try:
                import trimesh
                tm = trimesh.load(g.meshPath, force="mesh")
                tm.apply_scale(np.asarray(g.meshScale, dtype=float))
                kind, size = "mesh", (np.asarray(tm.vertices), np.asarray(tm.faces))
            except Exception:  # a mesh we cannot read is left out of the view
                continue
        rgb = tuple(float(c) for c in np.asarray(g.meshColor)[:3])
        out.append((g.name, kind, size, rgb, wheel_of_frame(mm.model, g.parentFrame, axles)))
    return gmodel, out


def _bottom(kind: str, size) -> float:
    if kind == "cylinder":
        return size[0]
    if kind == "sphere":
        return float(size)
    if kind == "box":
        return size[1] / 2
    return WHEEL_RADIUS


def compute_run(params: Params, task: StraightLine, elbow: int, interaction: bool,
                contact: str, road) -> dict:
    """The 3D view's run: :func:`pinmm.simulate` of ``task`` (a StraightLine in {S}) with
    ``params``, ``elbow`` (+1 / -1), ``interaction`` (bool), ``contact`` ("unilateral" /
    "bilateral") and ``road`` (a road profile) for ``RUN_SECONDS`` [s] sampled at ``RUN_DT``
    [s], and its :func:`run_scene` (a module-level function, so that the worker process can
    run it)."""
    result = simulate(task, params, t_end=RUN_SECONDS, dt=RUN_DT, interaction=interaction,
                      elbow=elbow, road=road, contact=contact, progress=False)
    return run_scene(result, MobileManipulator(params), road)


def run_scene(result, mm: MobileManipulator, road) -> dict:
    """Everything the 3D view animates for the SimulationResult ``result`` of the
    MobileManipulator ``mm`` on ``road``, per sample (arrays in {S} [m]):
    ``t`` (N,) [s]; ``x`` (N,) vehicle position; ``geoms`` {name: (positions (N, 3),
    wxyz (N, 4))} of each URDF visual (wheels on the road); ``springs`` {"rear"/"front":
    (start (N, 2), end (N, 2))}, each spring from its wheel's centre to its axle point;
    ``ee`` (N, 2) end-effector path; ``desired`` (2, 2) ends of
    the desired line; ``road`` (M, 2) the drawn road polyline (height - GROUND_OFFSET);
    ``status`` and ``message`` of the run."""
    gmodel, info = _geometry_info(mm)
    gdata = gmodel.createData()
    data = mm.model.createData()
    p = mm.params
    t = np.asarray(result.t, dtype=float)
    q = np.asarray(result.q, dtype=float)
    n = t.size
    Z = wheel_heights(result, road, p, q)
    Xw = np.column_stack([q[:, 0] - p.b, q[:, 0] + p.a - p.b])
    index = {g.name: k for k, g in enumerate(gmodel.geometryObjects)}
    geoms = {name: (np.zeros((n, 3)), np.zeros((n, 4))) for name, *_ in info}
    springs = {key: (np.zeros((n, 2)), np.zeros((n, 2))) for key in ("rear", "front")}
    hub = [WHEEL_RADIUS, WHEEL_RADIUS]
    for name, kind, size, _, wheel in info:
        if wheel is not None:
            hub[wheel] = _bottom(kind, size)
    axle = [mm.frame_id(f"{w}_axle") for w in ("rear", "front")]
    for i in range(n):
        pin.forwardKinematics(mm.model, data, q[i])
        pin.updateFramePlacements(mm.model, data)
        pin.updateGeometryPlacements(mm.model, data, gmodel, gdata)
        for name, kind, size, _, wheel in info:
            M = gdata.oMg[index[name]]
            pos = np.array(M.translation)
            if wheel is not None:
                pos[0] = Xw[i, wheel]
                pos[1] = Z[i, wheel] - GROUND_OFFSET + _bottom(kind, size)
            qu = pin.Quaternion(M.rotation)
            geoms[name][0][i] = pos
            geoms[name][1][i] = (qu.w, qu.x, qu.y, qu.z)
        for w, key in enumerate(("rear", "front")):
            springs[key][0][i] = (Xw[i, w], Z[i, w] - GROUND_OFFSET + hub[w])
            springs[key][1][i] = data.oMf[axle[w]].translation[:2]
    x0, x1 = float(q[0, 0]), float(q[-1, 0])
    X = np.arange(x0 - 3.0, x1 + 3.0, min(0.02, getattr(road, "wavelength", 1.0) / 48.0))
    top = np.asarray(road.height(X), dtype=float) - GROUND_OFFSET
    task = result.task
    Xd = np.array([X[0], X[-1]])
    return {"t": t, "x": q[:, 0].copy(), "geoms": geoms, "info": info, "springs": springs,
            "ee": np.asarray(result.ee, dtype=float), "road": np.column_stack([X, top]),
            "desired": np.column_stack([Xd, task.alpha * Xd + task.beta]),
            "status": result.status, "message": result.message}


def _spring_pose(start, end):
    """(position, wxyz, scale) that map the unit zig-zag from (0, 0) to (0, 1) along +Y onto
    the segment start-end (points of {S} [m]), at depth ``_Z_SPRING``."""
    d = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    length = max(float(np.hypot(d[0], d[1])), 1e-3)
    phi = math.atan2(-d[0], d[1])  # the rotation about Z that takes +Y to d
    return ((float(start[0]), float(start[1]), _Z_SPRING),
            (math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2)), (1.0, length, 1.0))


def params_toml(params: Params, task: StraightLine, *, elbow: int, interaction: bool,
                contact: str, road: str) -> str:
    """The page's current inputs as TOML: ``[params]`` (every field of ``params``, SI units,
    with its unit in a comment), ``[task]`` (alpha [-], beta [m] of ``task``) and
    ``[options]`` (``elbow`` +1 / -1, ``interaction``, ``contact``, ``road`` as shown on the
    page)."""
    lines = ["# pinmm design: current parameters (SI units)", "[params]"]
    units = Params.units()
    for name, value in params.to_dict().items():
        lines.append(f"{name} = {value!r}  # [{units[name]}]")
    lines += ["", "[task]", f"alpha = {float(task.alpha)!r}  # [-]",
              f"beta = {float(task.beta)!r}  # [m]", "", "[options]",
              f"elbow = {int(elbow)}", f"interaction = {'true' if interaction else 'false'}",
              f'contact = "{contact}"', f'road = "{road}"', ""]
    return "\n".join(lines)


def _fmt(x: float, digits: int = 4) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def _modes_html(d: DesignPanels) -> str:
    def rows(m, label):
        if m is None:
            return f"<tr><td colspan='5'>{html.escape(label)}: no operating point</td></tr>"
        out = []
        for k in range(m.natural_frequencies.size):
            out.append(f"<tr><td>{html.escape(label)} {k + 1} ({m.dominant[k]})</td>"
                       f"<td>{_fmt(m.natural_frequencies[k])}</td>"
                       f"<td>{_fmt(m.damping_ratios[k], 3)}</td>"
                       f"<td>{_fmt(m.critical_speeds[k], 3)}</td></tr>")
        return "".join(out)
    return ("<table id='pinmm-modes' style='width:100%;font-size:0.8em;border-collapse:collapse'>"
            "<tr style='text-align:left'><th>mode</th><th>f_n [Hz]</th><th>zeta [-]</th>"
            "<th>v_crit [m/s]</th></tr>"
            + rows(d.modes, "coupled") + rows(d.modes_alone, "vehicle alone") + "</table>")


def _banner_html(d: DesignPanels | None, error: str | None, run_text: str,
                 element_id: str) -> str:
    """The error line, the linear model's banners (when ``d`` is given) and the time-domain
    run's line, in a div of id ``element_id`` (each id once on the page)."""
    parts = []
    if error:
        parts.append(f"<div class='pinmm-error' style='background:#fde2e1;color:#8a1c14;"
                     f"padding:6px;border-radius:4px;margin-bottom:4px'><b>error:</b> "
                     f"{html.escape(error)}</div>")
    if d is not None:
        for kind, text in d.banners:
            parts.append(f"<div class='pinmm-banner' data-kind='{kind}' style='background:#fff3cd;"
                         f"color:#664d03;padding:6px;border-radius:4px;margin-bottom:4px'>"
                         f"<b>{html.escape(kind)}:</b> {html.escape(text)}</div>")
        if not d.banners:
            parts.append("<div class='pinmm-ok' style='color:#0f5132;font-size:0.85em'>linear "
                         "picture holds: both wheels stay loaded, no impasse, target in reach"
                         "</div>")
    if run_text:
        parts.append(f"<div id='pinmm-run' style='font-size:0.8em;color:#444'>"
                     f"{html.escape(run_text)}</div>")
    return f"<div id='{element_id}'>" + "".join(parts) + "</div>"


class DesignSession:
    """One page's controls, panels and 3D scene, drawn through viser's ``gui`` and ``scene``
    APIs (a client's own, or the server's shared ones).

    :meth:`set_value` is what a control's event calls: it validates the value, recomputes
    :func:`panels` and sends the new curves, tables and banners, then asks for a new
    time-domain run in the background.

    Args:
        gui, scene: viser's GUI and scene APIs to draw through.
        example: the paper's example line to start from (1 or 2).
        camera: the client's camera handle (set to look at the vehicle), or None.
        downloader: ``downloader(filename, bytes)`` sends an export to the browser, or None.
        atomic: a context-manager factory grouping each animation frame's messages (the
            client's ``atomic``), or None.
        animate: run the animation thread (12 frames/s by default).
        background: run the time-domain runs in a background thread (else on request, in
            :meth:`run_now`).
        fps: animation frames per second.
        worker: a :class:`pinmm.apps.design.worker.RunWorker` for the runs (None: in-process).
    """

    def __init__(self, gui, scene, *, example: int = 1, camera=None, downloader=None,
                 atomic=None, animate: bool = True, background: bool = True,
                 fps: float = FPS, worker=None):
        self.gui, self.scene, self.camera = gui, scene, camera
        self._atomic = atomic if atomic is not None else contextlib.nullcontext
        self.fps = float(fps)
        self.worker = worker
        self.downloader = downloader
        self.example = int(example)
        self.params = Params()
        self.task = example_task(self.example)
        self.elbow, self.interaction = 1, True
        self.contact, self.road_name = "unilateral", _ROADS[0]
        self.error: str | None = None
        self.last: DesignPanels | None = None
        self.run_text = "computing the time-domain run..."
        self._lock = threading.RLock()
        self._closed = threading.Event()
        self._run_wanted = threading.Event()
        self._run_lock = threading.Lock()
        self._scene_data: dict | None = None
        self._scene_epoch = 0
        self._background = background
        self._controls: dict = {}
        self._syncing = False
        self._build_controls()
        self._build_panels()
        self._build_scene_static()
        self.refresh()
        self._threads = []
        if background:
            self._threads.append(threading.Thread(target=self._run_worker, daemon=True,
                                                  name="pinmm-design-run"))
        if animate:
            self._threads.append(threading.Thread(target=self._animate, daemon=True,
                                                  name="pinmm-design-animate"))
        for th in self._threads:
            th.start()
        self.request_run()

    # -- controls --------------------------------------------------------------------------
    def _build_controls(self) -> None:
        gui = self.gui
        self.status = gui.add_html(_banner_html(None, None, self.run_text, "pinmm-status"))
        units = Params.units()
        docs = {f.name: f.metadata["doc"] for f in dataclasses.fields(Params)}
        defaults = Params().to_dict()
        with gui.add_folder("options"):
            self._controls["example"] = gui.add_dropdown(
                "line", ("Example 1: Y = 1.2 m", "Example 2: Y = 0.35 X + 0.4 m"),
                initial_value=("Example 1: Y = 1.2 m" if self.example == 1
                               else "Example 2: Y = 0.35 X + 0.4 m"))
            self._controls["road"] = gui.add_dropdown("road", _ROADS, initial_value=_ROADS[0])
            self._controls["contact"] = gui.add_dropdown("contact", ("unilateral", "bilateral"),
                                                         initial_value="unilateral")
            self._controls["elbow"] = gui.add_dropdown("elbow", ("+1", "-1"), initial_value="+1")
            self._controls["interaction"] = gui.add_checkbox("interaction", True,
                                                             hint="the arm acts on the vehicle")
            reset = gui.add_button("reset to Table I")
            export_p = gui.add_button("export parameters (TOML)")
            export_c = gui.add_button("export curves (CSV)")
        for group, names in FIELD_GROUPS:
            with gui.add_folder(group):
                for name in names:
                    lo, hi, step = FIELD_RANGES[name]
                    h = gui.add_slider(f"{name} [{units[name]}]", lo, hi, step, defaults[name],
                                       hint=f"{docs[name]}, {lo:g} to {hi:g} {units[name]} "
                                            f"(Table I: {defaults[name]:g})")
                    self._controls[name] = h
        for name, h in self._controls.items():
            h.on_update(self._handler(name))
        reset.on_click(lambda _: self.reset())
        export_p.on_click(lambda _: self._download("pinmm-design.toml",
                                                   self.toml().encode()))
        export_c.on_click(lambda _: self._download("pinmm-design-curves.csv",
                                                   self.csv().encode()))

    def _handler(self, name: str):
        def cb(event) -> None:
            if not self._syncing:
                self.set_value(name, event.target.value)
        return cb

    def _download(self, filename: str, content: bytes) -> None:
        if self.downloader is not None:
            self.downloader(filename, content)

    def toml(self) -> str:
        """The current inputs as TOML (:func:`params_toml`)."""
        return params_toml(self.params, self.task, elbow=self.elbow,
                           interaction=self.interaction, contact=self.contact,
                           road=self.road_name)

    def csv(self) -> str:
        """The current curves as CSV (:meth:`DesignPanels.csv`)."""
        return self.last.csv() if self.last is not None else ""

    def reset(self) -> None:
        """Every parameter back to Table I (the sliders moved to match; the options stay)."""
        with self._lock:
            self.params = Params()
            self._syncing = True
            try:
                for name, value in self.params.to_dict().items():
                    self._controls[name].value = value
            finally:
                self._syncing = False
            self.error = None
        self.refresh()
        self.request_run()

    def set_value(self, name: str, value) -> None:
        """A control's event: ``name`` is a Params field (value in its unit) or one of
        "example", "road", "contact", "elbow", "interaction". An invalid value shows an error
        in the panel and keeps the last valid inputs."""
        with self._lock:
            try:
                if name in FIELD_RANGES:
                    self.params = dataclasses.replace(self.params,
                                                      **{name: check_field(name, value)})
                elif name == "example":
                    if not str(value).startswith(("Example 1", "Example 2")):
                        raise InputError(f"line = {value!r} is invalid: Example 1 or 2")
                    self.task = example_task(1 if str(value).startswith("Example 1") else 2)
                elif name == "road":
                    if value not in _ROADS:
                        raise InputError(f"road = {value!r} is invalid: one of {list(_ROADS)}")
                    self.road_name = value
                elif name == "contact":
                    if value not in ("unilateral", "bilateral"):
                        raise InputError(f"contact = {value!r} is invalid: must be "
                                         "'unilateral' or 'bilateral'")
                    self.contact = value
                elif name == "elbow":
                    if str(value).strip() not in ("+1", "1", "-1"):
                        raise InputError(f"elbow = {value!r} is invalid: must be +1 or -1")
                    self.elbow = -1 if str(value).strip() == "-1" else 1
                elif name == "interaction":
                    self.interaction = bool(value)
                else:
                    raise InputError(f"unknown control {name!r}")
            except PinmmError as exc:
                self.error = str(exc)
                self._show_status()
                return
            self.error = None
        self.refresh()
        self.request_run()

    def road(self):
        """The road of the current inputs: the harmonic road of ``params`` or an ISO 8608
        road of the chosen class (seed 0)."""
        if self.road_name.startswith("ISO"):
            return ISO8608Road(self.road_name.rsplit(" ", 1)[1], seed=0)
        return HarmonicRoad(self.params.U0, self.params.wavelength)

    # -- panels ----------------------------------------------------------------------------
    def _build_panels(self) -> None:
        gui = self.gui
        self.panel = gui.add_panel()
        with self.panel.add_tab("Linear model"):
            self.banner = gui.add_html("")
            self.modes_html = gui.add_html("")
            self.margin_text = gui.add_html("")
            self.margin_plot = self._plot("margin", "wheel-load margin [-] (linear estimate)")
            self.plots = {n: self._plot(n, f"{_LABEL[n]} [{_PLOT_SCALE[n][1]}]")
                          for n in CURVE_OUTPUTS}
            self._shown_series = (True, True)
            self.random_html = gui.add_html("")
            x = np.linspace(0.0, 1.0, 3)
            self.random_plot = gui.add_uplot(
                (x, np.zeros(3), np.zeros(3)),
                ({"label": "v [m/s]"}, {"label": "RMS heave y [mm]", "stroke": "#1f5fbf",
                                        "width": 2},
                 {"label": "log10 P(a wheel unloaded)", "stroke": "#d62728", "width": 2,
                  "scale": "P"}),
                title="ISO 8608 road: RMS heave y [mm] (blue, left), log10 P(a wheel "
                      "unloaded) (red, right, floor -9)",
                height=150, scales={"x": {"time": False},
                                    "P": {"auto": False, "range": [-9.5, 0.5]}},
                axes=({"label": "travel speed v [m/s]"}, {},
                      {"scale": "P", "side": 1, "grid": {"show": False}}),
                legend={"show": True, "live": False}, visible=False)
        self.panel.dock_right()
        self.panel.set_width(430)
        self.gui.main_panel.dock_left()

    def _plot(self, name: str, title: str):
        x = np.linspace(0.0, 1.0, 3)
        y = np.zeros(3)
        return self.gui.add_uplot(
            (x, y, y, y), self._series(True, True), title=title, height=150,
            scales={"x": {"time": False}, "mark": {"auto": False, "range": [0.0, 1.0]}},
            axes=({"label": "travel speed v [m/s]"}, {}),
            legend={"show": True, "live": False})  # which line is with interaction

    @staticmethod
    def _series(with_ok: bool, without_ok: bool) -> tuple:
        """uPlot series: speed, with interaction (solid blue), without (dashed grey), and the
        current speed as a thin red vertical line on a fixed [0, 1] scale of its own."""
        return ({"label": "v [m/s]"},
                {"label": "with interaction", "stroke": "#1f5fbf", "width": 2,
                 "show": with_ok},
                {"label": "without interaction", "stroke": "#888888", "width": 1.5,
                 "dash": [6, 4], "show": without_ok},
                {"label": "current v", "stroke": "#d62728", "width": 1, "scale": "mark",
                 "points": {"show": False}})

    def refresh(self) -> DesignPanels | None:
        """Recompute :func:`panels` for the current inputs and send everything it shows."""
        with self._lock:
            road = self.road()
            try:
                grid = np.union1d(speed_grid(self.params), [self.params.v])
                d = panels(self.params, self.task, elbow=self.elbow,
                           interaction=self.interaction, speeds=grid,
                           road=road if isinstance(road, ISO8608Road) else None)
            except PinmmError as exc:
                self.error = str(exc)
                self._show_status()
                return None
            self.last = d
            self._show(d)
            return d

    def _show_status(self) -> None:
        """Send the error line and the banners (not the curves)."""
        with self._lock:
            self._send_banners(self.last)

    def _send_banners(self, d: DesignPanels | None) -> None:
        self.status.content = _banner_html(None, self.error, "", "pinmm-status")
        self.banner.content = _banner_html(d, self.error, self.run_text, "pinmm-linear-status")

    def _show(self, d: DesignPanels | None) -> None:
        self._send_banners(d)
        if d is None:
            return
        self.modes_html.content = _modes_html(d)
        v = d.speeds
        here = int(np.argmin(np.abs(v - d.speed)))
        mark = np.zeros(v.size)
        mark[here] = 1.0
        zero = np.zeros(v.size)
        present = ("with" in d.amplitudes, "without" in d.amplitudes)
        if present != self._shown_series:
            for h in list(self.plots.values()) + [self.margin_plot]:
                h.series = self._series(*present)
            self._shown_series = present
        for name in CURVE_OUTPUTS:
            k, unit = _PLOT_SCALE[name]
            w = d.amplitudes["with"][name] * k if present[0] else zero
            wo = d.amplitudes["without"][name] * k if present[1] else zero
            vals = " / ".join(f"{_fmt(d.at_speed[key][name] * k, 3)} {key}"
                              for key in ("with", "without") if key in d.at_speed)
            self.plots[name].title = (f"{_LABEL[name]} [{unit}]: {vals or 'no operating point'}"
                                      f" at v = {d.speed:g} m/s")
            self.plots[name].data = (v, w, wo, mark)
        mw = d.margins["with"] if present[0] else zero
        mwo = d.margins["without"] if present[1] else zero
        self.margin_plot.data = (v, mw, mwo, mark)
        lines = []
        for key in ("with", "without"):
            if key not in d.margins:
                continue
            ranges = d.lift_off[key]
            where = ", ".join(f"{lo:.3g}-{hi:.3g} m/s" for lo, hi in ranges) or "none"
            lines.append(f"{key} interaction: margin {_fmt(d.margin_at_speed[key], 3)} at "
                         f"v = {d.speed:g} m/s; lift-off speeds (U0 = {d.params.U0:g} m): "
                         f"{where}")
        self.margin_text.content = (
            "<div id='pinmm-margin' style='font-size:0.8em'>Curves: steady-state amplitudes on "
            f"the harmonic road U0 sin(2 pi X / lambda), U0 = {d.params.U0:g} m, lambda = "
            f"{d.params.wavelength:g} m, v_f = v. Minimum wheel-load margin "
            "2 min(N_i* - |N_i|)/(N1* + N2*), linear estimate.<br>" + "<br>".join(lines)
            + "</div>")
        if d.random is not None:
            r = d.random
            a = r["at_speed"]
            self.random_html.content = (
                f"<div id='pinmm-random' style='font-size:0.8em'>{html.escape(r['road'])}"
                f"<br>at v = {d.speed:g} m/s: RMS y {1e3 * a['rms']['y']:.3g} mm, psi "
                f"{math.degrees(a['rms']['psi']):.3g} deg, N1 {a['rms']['N1']:.3g} N, N2 "
                f"{a['rms']['N2']:.3g} N; P(a wheel unloaded) "
                f"{a['lift_off_probability']:.3g} (Gaussian linear estimate, band "
                f"{r['band'][0]:g}-{r['band'][1]:g} cycles/m)</div>")
            self.random_plot.data = (r["speeds"], 1e3 * r["rms"]["y"],
                                     np.log10(np.maximum(r["lift_off_probability"], _P_FLOOR)))
            self.random_plot.visible = True
        else:
            self.random_html.content = ""
            self.random_plot.visible = False

    # -- 3D --------------------------------------------------------------------------------
    def _build_scene_static(self) -> None:
        self.scene.set_up_direction("+y")
        self.scene.configure_default_lights(True, cast_shadow=False)
        self.root = self.scene.add_frame("/pinmm", show_axes=False)
        self._nodes: dict = {}
        if self.camera is not None:
            try:
                self.camera.up_direction = (0.0, 1.0, 0.0)
                self.camera.fov = math.radians(_FOV_DEG)
                self.camera.position, self.camera.look_at = _CAMERA
            except Exception:  # pragma: no cover - camera not yet reported by the client
                pass

    def _draw_scene(self, sd: dict) -> None:
        """Replace the scene's geometry by that of a new run (same node names)."""
        sc = self.scene
        for name, kind, size, rgb, _ in sd["info"]:
            node = f"/pinmm/robot/{name}"
            col = _rgb255(rgb)
            if kind == "box":
                h = sc.add_box(node, color=col, dimensions=size, **_NO_SHADOW)
            elif kind == "cylinder":
                h = sc.add_cylinder(node, radius=size[0], height=size[1], color=col,
                                    **_NO_SHADOW)
            elif kind == "sphere":
                h = sc.add_icosphere(node, radius=size, color=col, **_NO_SHADOW)
            else:
                h = sc.add_mesh_simple(node, vertices=size[0], faces=size[1], color=col,
                                       **_NO_SHADOW)
            self._nodes[name] = h
        road = sd["road"]
        V, F = polyline_ribbon(road, 0.012, 0.0)
        sc.add_mesh_simple("/pinmm/road/surface", vertices=V, faces=F,
                           color=_rgb255(COLORS["road"]), side="double", **_NO_SHADOW)
        bottom = road[:, 1].min() - 1.5
        Vg = np.empty((2 * len(road), 3))
        Vg[0::2, :2], Vg[1::2, 0], Vg[1::2, 1], Vg[:, 2] = road, road[:, 0], bottom, -0.004
        i = np.arange(len(road) - 1) * 2
        Fg = np.concatenate([np.column_stack([i, i + 1, i + 2]),
                             np.column_stack([i + 1, i + 3, i + 2])]).astype(np.uint32)
        sc.add_mesh_simple("/pinmm/road/ground", vertices=Vg, faces=Fg,
                           color=_rgb255(COLORS["ground"]), side="double", **_NO_SHADOW)
        Vd, Fd = dashed_ribbon(sd["desired"], 0.010, -0.055, 0.05, 0.035)
        sc.add_mesh_simple("/pinmm/desired", vertices=Vd, faces=Fd,
                           color=_rgb255(COLORS["desired"]), side="double",
                           **_NO_SHADOW)
        # the springs: the unit zig-zag along +Y (pinmm.viz.shapes), posed and stretched
        self._springs = {}
        Vs, Fs = polyline_ribbon(spring_polyline(), 0.016, 0.0)
        for key in ("rear", "front"):
            self._springs[key] = sc.add_mesh_simple(
                f"/pinmm/springs/{key}", vertices=Vs, faces=Fs,
                color=_rgb255(COLORS["spring"]), side="double", **_NO_SHADOW)
        # the end-effector trace in chunks, each shown once the end effector has passed it
        ee = sd["ee"]
        bounds = np.unique(np.linspace(0, len(ee) - 1, _TRACE_CHUNKS + 1).astype(int))
        for h in getattr(self, "_trace", []):
            h.remove()
        self._trace = []
        self._trace_ends = bounds[1:]
        for c in range(len(bounds) - 1):
            a, b = bounds[c], bounds[c + 1]
            self._trace.append(sc.add_line_segments(
                f"/pinmm/trace/{c:03d}", points=self._segments(ee[a:b + 1], -0.06),
                colors=_rgb255(COLORS["trace"]), thickness=0.02, visible=False))
        self._trace_shown = 0

    @staticmethod
    def _segments(P: np.ndarray, z: float) -> np.ndarray:
        P = np.asarray(P, dtype=float)
        if len(P) < 2:
            P = np.vstack([P, P])
        S = np.zeros((len(P) - 1, 2, 3), dtype=np.float32)
        S[:, 0, :2], S[:, 1, :2] = P[:-1], P[1:]
        S[:, :, 2] = z
        return S

    def _pose(self, sd: dict, i: int) -> None:
        self.root.position = (-float(sd["x"][i]), 0.0, 0.0)
        for name, h in self._nodes.items():
            pos, wxyz = sd["geoms"][name]
            h.position = pos[i]
            h.wxyz = wxyz[i]
        for key, h in self._springs.items():
            pos, wxyz, scale = _spring_pose(sd["springs"][key][0][i], sd["springs"][key][1][i])
            h.position, h.wxyz, h.scale = pos, wxyz, scale
        shown = int(np.searchsorted(self._trace_ends, i, side="right"))
        if shown != self._trace_shown:
            lo, hi = sorted((shown, self._trace_shown))
            for h in self._trace[lo:hi]:
                h.visible = shown > self._trace_shown
            self._trace_shown = shown

    def request_run(self) -> None:
        """Ask for a new time-domain run at the current inputs (in the background)."""
        self._run_wanted.set()
        if not self._background:
            self.run_now()

    def run_now(self) -> dict | None:
        """Compute the time-domain run and its scene for the current inputs (in the
        session's worker process, :class:`pinmm.apps.design.worker.RunWorker`, when it has one)
        and hand it to the animation; returns the scene data, or None when the run cannot
        start (the reason is shown)."""
        with self._lock:
            args = (self.params, self.task, self.elbow, self.interaction, self.contact,
                    self.road())
        with self._run_lock:
            start = time.perf_counter()
            try:
                if self.worker is not None:
                    sd = self.worker.call("compute_run", *args)
                else:
                    sd = compute_run(*args)
            except PinmmError as exc:
                self.run_text = f"time-domain run: {exc}"
                self._show_status()
                return None
            wall = time.perf_counter() - start
            sd["wall"] = wall
            self.run_text = (f"3D: time-domain run {sd['status']} ({sd['message']}); "
                             f"{sd['t'].size} samples computed in {wall:.2f} s")
            with self._lock:
                self._scene_data = sd
                self._scene_epoch += 1
            self._show_status()
            return sd

    def _run_worker(self) -> None:
        while not self._closed.is_set():
            if not self._run_wanted.wait(0.2):
                continue
            # let a dragged slider settle: one run for the value it stops at
            while self._run_wanted.is_set() and not self._closed.is_set():
                self._run_wanted.clear()
                self._closed.wait(_RUN_DEBOUNCE)
            if self._closed.is_set():
                return
            try:
                self.run_now()
            except Exception as exc:  # a dropped client or a stopped worker
                if self._closed.is_set():
                    return
                self.run_text = f"time-domain run failed: {type(exc).__name__}: {exc}"

    def _animate(self) -> None:
        epoch, t0 = -1, time.perf_counter()
        while not self._closed.is_set():
            with self._lock:
                sd, latest = self._scene_data, self._scene_epoch
            if sd is None:
                self._closed.wait(0.05)
                continue
            try:
                if latest != epoch:
                    epoch = latest
                    self._draw_scene(sd)  # the road and the line may have changed
                    t0 = time.perf_counter()
                t = sd["t"]
                elapsed = (time.perf_counter() - t0) % max(t[-1] - t[0] + 1.0, 1e-3)
                i = int(min(np.searchsorted(t - t[0], elapsed), t.size - 1))
                with self._atomic():
                    self._pose(sd, i)
            except Exception:  # the client went away
                if self._closed.is_set():
                    return
            self._closed.wait(1.0 / self.fps)

    def close(self) -> None:
        """Stop the session's background threads."""
        self._closed.set()
        for th in self._threads:
            th.join(2.0)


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
    at ``fps`` frames/s; the time-domain runs go to one worker process. Use as a context
    manager or call :meth:`stop`. Raises ViewerError when viser is not installed."""

    def __init__(self, port: int = 8080, example: int = 1, host: str = "127.0.0.1",
                 fps: float = FPS):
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
            cam.fov = math.radians(_FOV_DEG)
            cam.position, cam.look_at = _CAMERA
            self.viser.scene.set_up_direction("+y")
            self.guard = HostGuard(self.viser.get_port(), host="127.0.0.1", port=port).start()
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
        self.viser.on_client_connect(self._connect)
        self.viser.on_client_disconnect(self._disconnect)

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
        session = DesignSession(client.gui, client.scene, example=self.example,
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
        self.guard.stop()
        with contextlib.redirect_stdout(io.StringIO()):
            self.viser.stop()
        logging.getLogger(WEBSOCKET_LOGGER).removeFilter(self._ws_filter)

    def __enter__(self) -> "DesignServer":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
