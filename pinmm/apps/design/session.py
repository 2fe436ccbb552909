"""One page of the design page: its controls, panels and 3D view, drawn through viser's
``gui`` and ``scene`` APIs (a client's own, or the server's shared ones).

Every browser tab is its own session, so two pages open at once each see their own changes.
A control's event validates the value, recomputes :func:`pinmm.apps.design.panels` and sends
the new curves, tables and banners, then asks for a new time-domain run
(:func:`pinmm.apps.design.run.compute_run`, in the page's worker process once a dragged slider
has rested 0.15 s); the old animation keeps playing until the new one is ready.
"""

from __future__ import annotations

import contextlib
import dataclasses
import html
import math
import threading
import time

import numpy as np

from ... import Params, PinmmError, example_task
from ...errors import InputError
from ...road import HarmonicRoad, ISO8608_CLASSES, ISO8608Road
from ...signals import SIGNALS
from .banners import banner_html, fmt, modes_html
from .export import params_toml
from .panels import (CURVE_OUTPUTS, FIELD_GROUPS, FIELD_RANGES, DesignPanels, check_field,
                     panels, speed_grid)
from .run import compute_run
from .scene import ViserScene

__all__ = ["DesignSession", "FPS", "ROADS"]

#: Frames per second of the 3D animation (samples are picked by the wall clock).
FPS = 12.0
#: Seconds without a change before the background run starts (a dragged slider settles).
_RUN_DEBOUNCE = 0.15
#: Smallest lift-off probability drawn on the logarithmic axis [-].
_P_FLOOR = 1e-9
#: The road choices.
ROADS = ("harmonic (U0, wavelength)",) + tuple(f"ISO 8608 class {c}" for c in ISO8608_CLASSES)
#: Each curve's (factor, unit) on the page: the registry's display unit (angles in deg),
#: but lengths in mm.
_PLOT_SCALE = {n: (1e3, "mm") if SIGNALS[n].unit == "m"
               else (SIGNALS[n].display_scale, SIGNALS[n].display_unit) for n in CURVE_OUTPUTS}
#: Each curve's name in its title (the unit comes from _PLOT_SCALE).
_LABEL = {"y": "heave y", "psi": "pitch psi", "theta1": "theta1", "theta2": "theta2",
          "tau1": "tau1", "tau2": "tau2", "N1": "rear wheel load N1", "N2": "front wheel load N2"}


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

    The latest run's :class:`pinmm.viz.SceneTrack` is drawn by :attr:`view`
    (:class:`pinmm.apps.design.scene.ViserScene`).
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
        self.contact, self.road_name = "unilateral", ROADS[0]
        self.error: str | None = None
        self.last: DesignPanels | None = None
        self.run_text = "computing the time-domain run..."
        self.run_wall: float | None = None  # wall time [s] of the latest run
        self._lock = threading.RLock()
        self._closed = threading.Event()
        self._run_wanted = threading.Event()
        self._run_lock = threading.Lock()
        self._track = None  # the latest run's SceneTrack
        self._scene_epoch = 0
        self._background = background
        self._controls: dict = {}
        self._syncing = False
        self._build_controls()
        self._build_panels()
        self.view = ViserScene(scene, camera)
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
        self.status = gui.add_html(banner_html(None, None, self.run_text, "pinmm-status"))
        units = Params.units()
        docs = {f.name: f.metadata["doc"] for f in dataclasses.fields(Params)}
        defaults = Params().to_dict()
        with gui.add_folder("options"):
            self._controls["example"] = gui.add_dropdown(
                "line", ("Example 1: Y = 1.2 m", "Example 2: Y = 0.35 X + 0.4 m"),
                initial_value=("Example 1: Y = 1.2 m" if self.example == 1
                               else "Example 2: Y = 0.35 X + 0.4 m"))
            self._controls["road"] = gui.add_dropdown("road", ROADS, initial_value=ROADS[0])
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
                    if value not in ROADS:
                        raise InputError(f"road = {value!r} is invalid: one of {list(ROADS)}")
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
        self.status.content = banner_html(None, self.error, "", "pinmm-status")
        self.banner.content = banner_html(d, self.error, self.run_text, "pinmm-linear-status")

    def _show(self, d: DesignPanels | None) -> None:
        self._send_banners(d)
        if d is None:
            return
        self.modes_html.content = modes_html(d)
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
            vals = " / ".join(f"{fmt(d.at_speed[key][name] * k, 3)} {key}"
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
            lines.append(f"{key} interaction: margin {fmt(d.margin_at_speed[key], 3)} at "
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

    def request_run(self) -> None:
        """Ask for a new time-domain run at the current inputs (in the background)."""
        self._run_wanted.set()
        if not self._background:
            self.run_now()

    def run_now(self):
        """Compute the time-domain run and its scene track for the current inputs (in the
        session's worker process, :class:`pinmm.apps.design.worker.RunWorker`, when it has
        one) and hand it to the animation; returns the :class:`pinmm.viz.SceneTrack`, or None
        when the run cannot start (the reason is shown)."""
        with self._lock:
            args = (self.params, self.task, self.elbow, self.interaction, self.contact,
                    self.road())
        with self._run_lock:
            start = time.perf_counter()
            try:
                if self.worker is not None:
                    track = self.worker.call("compute_run", *args)
                else:
                    track = compute_run(*args)
            except PinmmError as exc:
                self.run_text = f"time-domain run: {exc}"
                self._show_status()
                return None
            wall = time.perf_counter() - start
            self.run_wall = wall
            self.run_text = (f"3D: time-domain run {track.status} ({track.message}); "
                             f"{track.t.size} samples computed in {wall:.2f} s")
            with self._lock:
                self._track = track
                self._scene_epoch += 1
            self._show_status()
            return track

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
                track, latest = self._track, self._scene_epoch
            if track is None:
                self._closed.wait(0.05)
                continue
            try:
                if latest != epoch:
                    epoch = latest
                    self.view.draw(track)  # the road and the line may have changed
                    t0 = time.perf_counter()
                t = track.t
                elapsed = (time.perf_counter() - t0) % max(t[-1] - t[0] + 1.0, 1e-3)
                i = int(min(np.searchsorted(t - t[0], elapsed), t.size - 1))
                with self._atomic():
                    self.view.pose(i)
            except Exception:  # the client went away
                if self._closed.is_set():
                    return
            self._closed.wait(1.0 / self.fps)

    def close(self) -> None:
        """Stop the session's background threads."""
        self._closed.set()
        for th in self._threads:
            th.join(2.0)

