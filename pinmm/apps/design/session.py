"""One page of the design page: its controls, panels and 3D view, drawn through viser's
``gui`` and ``scene`` APIs (a client's own, or the server's shared ones).

Every browser tab is its own session, so two pages open at once each see their own changes.
A new page is sent at once what it shows first: the controls, the panels with their curves
(each plot created with its data) and, when the process holds it, the run of its inputs in the
3D view (:mod:`pinmm.apps.design.inputs`: the server computes the example's before the first
page asks); else its run starts at once. A control's event validates the value, recomputes
:func:`pinmm.apps.design.panels` and sends the new curves, tables and banners, then asks for a
new time-domain run (:func:`pinmm.apps.design.run.run_stages`, in the page's worker process
once a dragged slider has rested 0.15 s). The run is streamed: its first second is animated as
soon as it is there, and the whole run takes over where the animation is; until then the old
animation keeps playing.
"""

from __future__ import annotations

import contextlib
import dataclasses
import html
import math
import threading
import time

import numpy as np

from ... import Arm, Params, PinmmError, example_task
from ...errors import InputError
from ...signals import SIGNALS
from .banners import banner_html, fmt, modes_html
from .export import params_toml
from .inputs import ROADS, PageInputs, computed_run, stored_run
from .panels import (FIELD_GROUPS, FIELD_RANGES, JOINT3_CURVES, DesignPanels, check_field,
                     curve_outputs)
from .run import RUN_SECONDS, run_stages
from .scene import ViserScene
from .worker import drain

__all__ = ["DesignSession", "FPS", "ROADS"]

#: Frames per second of the 3D animation (samples are picked by the wall clock).
FPS = 12.0
#: Seconds without a change before the background run starts (a dragged slider settles).
_RUN_DEBOUNCE = 0.15
#: Seconds from a page's first messages to its animation's first frame.
_ANIMATION_DELAY = 1.5
#: Smallest lift-off probability drawn on the logarithmic axis [-].
_P_FLOOR = 1e-9
#: Each curve's (factor, unit) on the page: the registry's display unit (angles in deg),
#: but lengths in mm.
_PLOT_SCALE = {n: (1e3, "mm") if SIGNALS[n].unit == "m"
               else (SIGNALS[n].display_scale, SIGNALS[n].display_unit) for n in curve_outputs(3)}
#: Each curve's name in its title (the unit comes from _PLOT_SCALE).
_LABEL = {"y": "heave y", "psi": "pitch psi", "theta1": "theta1", "theta2": "theta2",
          "tau1": "tau1", "tau2": "tau2", "N1": "rear wheel load N1", "N2": "front wheel load N2",
          **{n: n for n in JOINT3_CURVES}}


class DesignSession:
    """One page's controls, panels and 3D scene, drawn through viser's ``gui`` and ``scene``
    APIs (a client's own, or the server's shared ones).

    :meth:`set_value` is what a control's event calls: it validates the value, recomputes
    :func:`panels` (:meth:`PageInputs.panels`) and sends the new curves, tables and banners,
    then asks for a new time-domain run in the background.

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
        arm: a real arm from a URDF (:class:`pinmm.Arm`) on the vehicle, or None (the paper's
            arm): its l1, l2, m1, m2 sliders are left out (the URDF gives the arm), and its
            visuals drawn as simple shapes are named in the status line.

    The latest run's :class:`pinmm.viz.SceneTrack` is drawn by :attr:`view`
    (:class:`pinmm.apps.design.scene.ViserScene`).
    """

    def __init__(self, gui, scene, *, example: int = 1, camera=None, downloader=None,
                 atomic=None, animate: bool = True, background: bool = True,
                 fps: float = FPS, worker=None, arm=None):
        self.gui, self.scene, self.camera = gui, scene, camera
        self._atomic = atomic if atomic is not None else contextlib.nullcontext
        self.fps = float(fps)
        self.worker = worker
        self.downloader = downloader
        self.example = int(example)
        self.arm = arm
        self.params = Params()
        self.task = example_task(self.example)
        self.elbow, self.interaction = 1, True
        self.contact, self.road_name = "unilateral", ROADS[0]
        self.error: str | None = None
        self.last: DesignPanels | None = None
        self.run_text = "3D: computing the time-domain run..."
        self.run_wall: float | None = None  # wall time [s] of the latest run
        self.run_first_wall: float | None = None  # ... until its first part was shown [s]
        self._lock = threading.RLock()
        self._closed = threading.Event()
        self._run_wanted = threading.Event()
        self._run_lock = threading.Lock()
        self._track = None  # the latest run's SceneTrack
        self._scene_epoch = 0
        self._extends = False  # the latest track continues the one drawn (a streamed run)
        self._drawn = -1  # the epoch drawn before the animation started
        self._run_settle = True
        self._background = background
        self._controls: dict = {}
        self._syncing = False
        # everything the page shows first, sent as one group: the browser lays it out and
        # draws it once (each frame costs a software-rendered page a lot)
        with self._atomic():
            self.view = ViserScene(scene, camera)
            track = stored_run(self.inputs())
            if track is not None:  # the first frame goes with the page's first messages
                self.view.draw(track)
                self.view.pose(0)
                self._track, self._scene_epoch = track, 1
                self._drawn = self._scene_epoch
                self.run_text = f"{self._run_line(track)} (computed before)"
            self._build_controls()
            first = self._compute()
            self.last = first
            self._build_panels(first)
        self._threads = []
        if background:
            self._threads.append(threading.Thread(target=self._run_worker, daemon=True,
                                                  name="pinmm-design-run"))
        if animate:
            self._threads.append(threading.Thread(target=self._animate, daemon=True,
                                                  name="pinmm-design-animate"))
        for th in self._threads:
            th.start()
        if track is None:
            self.request_run(settle=False)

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
                    if self.arm is not None and name in Arm.IGNORED_PARAMS:
                        continue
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
                    if name in self._controls:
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

    def inputs(self) -> PageInputs:
        """The current inputs (what the panels and the run depend on)."""
        with self._lock:
            return PageInputs(self.params, self.task, self.elbow, self.interaction,
                              self.contact, self.road_name, self.arm)

    def road(self):
        """The road of the current inputs: the harmonic road of ``params`` or an ISO 8608
        road of the chosen class (seed 0)."""
        return self.inputs().road()

    # -- panels ----------------------------------------------------------------------------
    def _build_panels(self, d: DesignPanels | None) -> None:
        """The linear model's tab, each element created with what it shows for ``d`` (the
        first panels, or None when they could not be computed: empty plots)."""
        gui = self.gui
        c = _content(d) if d is not None else None
        present = c["present"] if c is not None else (True, True)
        self._shown_series = present
        self.panel = gui.add_panel()
        with self.panel.add_tab("Linear model"):
            self.banner = gui.add_html(banner_html(d, self.error, self.run_text,
                                                   "pinmm-linear-status"))
            self.modes_html = gui.add_html(c["modes"] if c is not None else "")
            self.margin_text = gui.add_html(c["margin_text"] if c is not None else "")
            self.margin_plot = self._plot(_MARGIN_TITLE, c and c["margin"], present)
            self.plots = {n: self._plot(*(c["plots"][n] if c is not None
                                          else (f"{_LABEL[n]} [{_PLOT_SCALE[n][1]}]", None)),
                                        present)
                          for n in self._outputs()}
            self.random_html = gui.add_html(c["random_html"] if c is not None else "")
            random = c and c["random"]
            x = np.linspace(0.0, 1.0, 3)
            self.random_plot = gui.add_uplot(
                random if random is not None else (x, np.zeros(3), np.zeros(3)),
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
                legend={"show": True, "live": False}, visible=random is not None)
        self.panel.dock_right()
        self.panel.set_width(430)
        self.gui.main_panel.dock_left()

    def _outputs(self) -> tuple:
        """The curves drawn (:func:`pinmm.apps.design.panels.curve_outputs` of the arm)."""
        return curve_outputs(2 if self.arm is None else self.arm.n)

    def _plot(self, title: str, data, present: tuple):
        """A curve plot titled ``title`` with ``data`` (speeds, with, without, mark) or,
        when None, three placeholder points; ``present`` says which settings have curves."""
        if data is None:
            x, y = np.linspace(0.0, 1.0, 3), np.zeros(3)
            data = (x, y, y, y)
        return self.gui.add_uplot(
            data, self._series(*present), title=title, height=150,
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

    def _compute(self) -> DesignPanels | None:
        """The panels of the current inputs (:meth:`PageInputs.panels`), or None with the
        error kept in :attr:`error`."""
        try:
            return self.inputs().panels()
        except PinmmError as exc:
            self.error = str(exc)
            return None

    def refresh(self) -> DesignPanels | None:
        """Recompute :func:`panels` for the current inputs and send everything it shows."""
        with self._lock:
            d = self._compute()
            if d is None:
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
        c = _content(d)
        self.modes_html.content = c["modes"]
        if c["present"] != self._shown_series:
            for h in list(self.plots.values()) + [self.margin_plot]:
                h.series = self._series(*c["present"])
            self._shown_series = c["present"]
        for name in self._outputs():
            self.plots[name].title, self.plots[name].data = c["plots"][name]
        self.margin_plot.data = c["margin"]
        self.margin_text.content = c["margin_text"]
        self.random_html.content = c["random_html"]
        if c["random"] is not None:
            self.random_plot.data = c["random"]
            self.random_plot.visible = True
        else:
            self.random_plot.visible = False

    # -- the time-domain run ---------------------------------------------------------------
    def request_run(self, settle: bool = True) -> None:
        """Ask for a new time-domain run at the current inputs (in the background).

        Args:
            settle: wait until the controls have rested 0.15 s (a dragged slider), else
                start at once (a new page).
        """
        self._run_settle = settle
        self._run_wanted.set()
        if not self._background:
            self.run_now()

    @staticmethod
    def _run_line(track) -> str:
        notes = "".join(f"; {n}" for n in track.notes)
        return f"3D: time-domain run {track.status} ({track.message}){notes}"

    def _take_track(self, track, text: str, extends: bool = False) -> None:
        """Hand ``track`` to the animation (``extends``: it continues the one shown, whose
        clock goes on) and show ``text`` as the run's line."""
        with self._lock:
            self._track = track
            self._extends = extends
            self._scene_epoch += 1
            self.run_text = text
        self._show_status()

    def run_now(self):
        """Compute the time-domain run and its scene track for the current inputs (in the
        session's worker process, :class:`pinmm.apps.design.worker.RunWorker`, when it has
        one) and hand it to the animation, its first part as soon as it is there
        (:func:`pinmm.apps.design.run.run_stages`); returns the whole run's
        :class:`pinmm.viz.SceneTrack`, or None when the run cannot start (the reason is
        shown). A run the process computed before for these inputs, or computes now in
        another thread (the server's warm-up), is not computed again (:func:`computed_run`)."""
        inputs = self.inputs()
        with self._run_lock:
            start = time.perf_counter()
            parts = []

            def part(track) -> None:
                parts.append(track)
                self.run_first_wall = time.perf_counter() - start
                self._take_track(track, f"3D: the first {track.t[-1]:g} s of the time-domain "
                                        f"run (computing {RUN_SECONDS:g} s)...")

            def compute():
                if self.worker is not None:
                    return self.worker.call("run_stages", *inputs.run_args(), on_part=part)
                return drain(run_stages(*inputs.run_args()), part)

            try:  # computed once: the run another thread computes now is waited for
                track, computed = computed_run(inputs, compute)
            except PinmmError as exc:
                self.run_text = f"time-domain run: {exc}"
                self._show_status()
                return None
            if not computed:
                self._take_track(track, f"{self._run_line(track)} (computed before)")
                return track
            wall = time.perf_counter() - start
            self.run_wall = wall
            self._take_track(track, f"{self._run_line(track)}; {track.t.size} samples "
                                    f"computed in {wall:.2f} s", extends=bool(parts))
            return track

    def _run_worker(self) -> None:
        while not self._closed.is_set():
            if not self._run_wanted.wait(0.2):
                continue
            # let a dragged slider settle: one run for the value it stops at
            while self._run_wanted.is_set() and not self._closed.is_set():
                self._run_wanted.clear()
                if self._run_settle:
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
        # the page's first frame is posed; its browser lays out and draws the page before
        # the animation asks it for frames
        if self._closed.wait(_ANIMATION_DELAY):
            return
        epoch, t0 = self._drawn, time.perf_counter()
        while not self._closed.is_set():
            with self._lock:
                track, latest, extends = self._track, self._scene_epoch, self._extends
            if track is None:
                self._closed.wait(0.05)
                continue
            try:
                if latest != epoch:
                    epoch = latest
                    self.view.draw(track)  # the road and the line may have changed
                    if not extends:  # a new run starts from its beginning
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


_MARGIN_TITLE = "wheel-load margin [-] (linear estimate)"


def _content(d: DesignPanels) -> dict:
    """What the linear model's tab shows for ``d``: the HTML of "modes", "margin_text" and
    "random_html"; "plots": {curve: (title, (speeds, with, without, mark))} in the page's
    units; "margin": (speeds, with, without, mark); "random": (speeds, RMS heave [mm],
    log10 P) or None; "present": which of (with, without) interaction has curves."""
    v = d.speeds
    here = int(np.argmin(np.abs(v - d.speed)))
    mark = np.zeros(v.size)
    mark[here] = 1.0
    zero = np.zeros(v.size)
    present = ("with" in d.amplitudes, "without" in d.amplitudes)
    plots = {}
    for name in d.outputs:
        k, unit = _PLOT_SCALE[name]
        w = d.amplitudes["with"][name] * k if present[0] else zero
        wo = d.amplitudes["without"][name] * k if present[1] else zero
        vals = " / ".join(f"{fmt(d.at_speed[key][name] * k, 3)} {key}"
                          for key in ("with", "without") if key in d.at_speed)
        plots[name] = (f"{_LABEL[name]} [{unit}]: {vals or 'no operating point'}"
                       f" at v = {d.speed:g} m/s", (v, w, wo, mark))
    mw = d.margins["with"] if present[0] else zero
    mwo = d.margins["without"] if present[1] else zero
    lines = []
    for key in ("with", "without"):
        if key not in d.margins:
            continue
        ranges = d.lift_off[key]
        where = ", ".join(f"{lo:.3g}-{hi:.3g} m/s" for lo, hi in ranges) or "none"
        lines.append(f"{key} interaction: margin {fmt(d.margin_at_speed[key], 3)} at "
                     f"v = {d.speed:g} m/s; lift-off speeds (U0 = {d.params.U0:g} m): "
                     f"{where}")
    margin_text = (
        "<div id='pinmm-margin' style='font-size:0.8em'>Curves: steady-state amplitudes on "
        f"the harmonic road U0 sin(2 pi X / lambda), U0 = {d.params.U0:g} m, lambda = "
        f"{d.params.wavelength:g} m, v_f = v. Minimum wheel-load margin "
        "2 min(N_i* - |N_i|)/(N1* + N2*), linear estimate.<br>" + "<br>".join(lines)
        + "</div>")
    random_html, random = "", None
    if d.random is not None:
        r = d.random
        a = r["at_speed"]
        random_html = (
            f"<div id='pinmm-random' style='font-size:0.8em'>{html.escape(r['road'])}"
            f"<br>at v = {d.speed:g} m/s: RMS y {1e3 * a['rms']['y']:.3g} mm, psi "
            f"{math.degrees(a['rms']['psi']):.3g} deg, N1 {a['rms']['N1']:.3g} N, N2 "
            f"{a['rms']['N2']:.3g} N; P(a wheel unloaded) "
            f"{a['lift_off_probability']:.3g} (Gaussian linear estimate, band "
            f"{r['band'][0]:g}-{r['band'][1]:g} cycles/m)</div>")
        random = (r["speeds"], 1e3 * r["rms"]["y"],
                  np.log10(np.maximum(r["lift_off_probability"], _P_FLOOR)))
    return {"modes": modes_html(d), "plots": plots, "margin": (v, mw, mwo, mark),
            "margin_text": margin_text, "random_html": random_html, "random": random,
            "present": present}
