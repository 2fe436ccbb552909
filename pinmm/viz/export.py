"""The self-contained HTML animation of a run: meshcat's viewer (three.js included) and the
scene as recorded meshcat commands in one page that loads nothing from the network, with a
legend column beside the 3D view. No meshcat server is involved."""

from __future__ import annotations

import base64
import html as _html
import json
import os
from pathlib import Path

from .._checks import check_output_path, output_path
from ..errors import InputError, ViewerError
from ..signals import SIGNALS
from ._meshcat import import_meshcat
from .scene import ROOT_NODE, build_scene
from .track import COLORS, GROUND_OFFSET, check_result, drawn_model

__all__ = ["Recorder", "scene_html", "export_html", "page_html", "record_scene", "write_html",
           "check_html_path", "LEGEND_WIDTH_PX"]

#: Width [CSS px] of the legend column left of the 3D view in the exported page.
LEGEND_WIDTH_PX = 290


class Recorder:
    """A stand-in for meshcat's ViewerWindow that keeps every command (msgpack bytes) instead
    of sending it: replayed in order by the static page, they rebuild the scene."""

    def __init__(self):
        self.messages: list[bytes] = []

    def send(self, command) -> None:
        """Keep ``command`` (msgpack bytes appended to ``messages``) instead of sending it.

        Args:
            command: a meshcat command object (from ``meshcat.commands``), with ``lower()``.
        """
        import umsgpack
        self.messages.append(umsgpack.packb(command.lower()))

    def clear(self) -> None:
        self.messages = []


def _main_js() -> str:
    meshcat = import_meshcat()
    path = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ViewerError(f"cannot read meshcat's viewer script {path}: {exc}") from exc


#: Short names of the coordinates in the legend (units from the signal registry).
_SHORT = {"y": "heave", "psi": "pitch", "theta1": "angle", "theta2": "angle"}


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
    road = getattr(result, "road", None)
    road_text = (road.describe() if callable(getattr(road, "describe", None))
                 else f"road U0 = {p.U0:g} m, wavelength = {p.wavelength:g} m")
    sub = (f"v = {p.v:g} m/s, {road_text}; "
           f"t = 0 to {info['duration']:.3g} s, {info['samples']} samples "
           f"(dt = {info['dt']:.3g} s), elbow {getattr(result, 'elbow', 1):+d}")

    def named(*names):  # "heave y [m], pitch psi [rad]": units from the signal registry
        return ", ".join(f"{_SHORT[n]} {n} [{SIGNALS[n].unit}]" for n in names)
    wheels = ("wheels (weightless, on the road; airborne heights from the result)"
              if getattr(result, "contact", None) is not None
              else "wheels (weightless, on the road)")
    arm = info.get("arm")
    if arm is None:
        arm_rows = [
            sw("arm_base", "arm base column, from the body up to joint 1 at (c, e) in {B}"),
            sw("wheel", wheels),
            sw("link1", f"link 1 ({named('theta1')})"),
            sw("link2", f"link 2 ({named('theta2')})"),
            sw("end_effector", "end effector")]
    else:
        locked = ", ".join(f"{k} = {v:g} rad" for k, v in arm["locked"].items()) or "none"
        arm_rows = [
            sw("wheel", wheels),
            f'<div class="pinmm-row">arm {_html.escape(arm["file"])} at (c, e) in {{B}}, in '
            f'its URDF colours: joints {_html.escape(", ".join(arm["joints"]))} (theta1 .. '
            f'theta{len(arm["joints"])} [rad]); locked: {_html.escape(locked)}; end effector '
            f'{_html.escape(arm["end_effector"])}</div>']
    notes = "".join(f'<div class="pinmm-warn">{_html.escape(n)}</div>'
                    for n in info.get("notes", ()))
    rows = "".join([
        sw("vehicle", f"vehicle body ({named('y', 'psi')})"),
        *arm_rows,
        sw("trace", "end-effector path so far", "line"),
        sw("desired", f"desired line {line}", "dash"),
        sw("spring", "suspension spring-dampers (wheel to axle point)", "line"),
        sw("ground", f"road U(X), drawn {GROUND_OFFSET:.2f} m below its height (static spring "
                     "length and wheel)"),
    ])
    note = ("Side view of the XY plane ({S}: X forward, Y up); poses from Pinocchio. "
            "Play, pause and scrub the time under Open Controls &rarr; Animations; drag to orbit, "
            "scroll to zoom." + (" The camera follows the vehicle." if info["follow"] else ""))
    return f"""
<div id="pinmm-panel">
  <div id="pinmm-title">{_html.escape(title)}</div>
  <div id="pinmm-sub">{_html.escape(sub)}</div>
  <div id="pinmm-legend">{rows}</div>{notes}
  <div id="pinmm-note">{note}</div>
  <div id="pinmm-time">t = 0.00 s</div>
</div>"""


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
  html, body {{ margin: 0; height: 100%; overflow: hidden;
    font-family: Helvetica, Arial, sans-serif; }}
  body {{ display: flex; flex-direction: row; }}
  #pinmm-panel {{ flex: 0 0 {legend_width}px; width: {legend_width}px; height: 100vh;
    box-sizing: border-box; overflow-y: auto; background: #f6f7f9;
    border-right: 1px solid #c8ccd2; padding: 10px 10px; font-size: 11px; color: #222; }}
  #meshcat-pane {{ flex: 1 1 auto; min-width: 0; height: 100vh; position: relative;
    overflow: hidden; background: linear-gradient(#ffffff, #e4e8ee); }}
  #pinmm-title {{ font-size: 14px; font-weight: bold; margin-bottom: 3px; }}
  #pinmm-sub {{ color: #555; margin-bottom: 6px; }}
  .pinmm-row {{ display: flex; align-items: flex-start; line-height: 14px; margin: 1px 0; }}
  .pinmm-sw {{ display: inline-block; flex: 0 0 20px; width: 20px; height: 10px;
    margin: 2px 6px 0 0; border-radius: 2px; border: 1px solid rgba(0,0,0,0.15); }}
  #pinmm-note {{ color: #555; margin-top: 6px; }}
  .pinmm-warn {{ color: #8a4b00; margin-top: 4px; }}
  #pinmm-time {{ font-size: 13px; font-weight: bold; margin-top: 8px;
    font-variant-numeric: tabular-nums; }}
</style>
</head>
<body>
{panel}
<div id="meshcat-pane"></div>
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


def page_html(messages, result, info, title=None) -> str:
    """The page replaying the meshcat command ``messages`` (msgpack bytes), with the legend
    of ``result`` and the scene description ``info`` (from :func:`build_scene`).

    Args:
        messages: the recorded meshcat commands (msgpack bytes each), replayed in order.
        result: the :class:`pinmm.SimulationResult` the legend describes.
        info: the scene description dict returned by :func:`build_scene`.
        title: the page's title (default None: "pinmm: " and the task's name).
    """
    panel = _legend_html(result, info, title)
    commands = ",\n".join('"' + base64.b64encode(m).decode("ascii") + '"' for m in messages)
    root_path = json.dumps([s for s in ROOT_NODE.split("/") if s])
    page_title = title or "pinmm: " + (getattr(getattr(result, "task", None), "name", "") or
                                       "mobile manipulator")
    return _PAGE.format(title=_html.escape(page_title), panel=panel,
                        legend_width=LEGEND_WIDTH_PX,
                        mainjs=_main_js().replace("</script>", "<\\/script>"),
                        commands=commands, scene=json.dumps(info), root_path=root_path)


def check_html_path(path) -> Path:
    """Check the HTML output ``path`` before any work, creating nothing: InputError naming the
    argument ``path`` unless it is a non-empty str or os.PathLike; OutputError if it is a
    folder, its folder is missing (named) or not writable (pinmm's one output-path rule,
    :func:`pinmm._checks.check_output_path`)."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputError(f"path = {path!r} is invalid: must be a str or os.PathLike naming the "
                         f"HTML file to write, got {type(path).__name__}")
    return check_output_path(path, "HTML file")


def write_html(path, text: str) -> Path:
    """Write the page ``text`` to the file ``path`` (pinmm's one rule for output files: no
    folder is created; :class:`pinmm.OutputError` names a missing folder or a failed write,
    :class:`pinmm.InputError` an empty or non-path value). Returns the path."""
    check_html_path(path)
    with output_path(path, "HTML file") as p:
        p.write_text(text, encoding="utf-8")
    return p


def record_scene(result, *, model=None, road=None, follow: bool = True):
    """(meshcat commands as msgpack bytes, scene description) of :func:`build_scene` for
    ``result``, recorded without any server.

    Args:
        result: a :class:`pinmm.SimulationResult` (checked by :func:`check_result`).
        model: the :class:`pinmm.MobileManipulator` to draw (default: built from
            ``result.params``; a model with other parameters is replaced by one with the
            result's).
        road: the road, with ``height(X)`` [m] of X [m] in {S} (default: the result's road if
            it has one, else the model's).
        follow: the camera follows the vehicle (True, the default) or stays framed on the
            first sample.

    Raises:
        InputError: ``result``, ``model`` or ``road`` is invalid.
    """
    meshcat = import_meshcat()
    check_result(result)
    model = drawn_model(result, model)
    rec = Recorder()
    vis = meshcat.Visualizer(window=rec)
    info = build_scene(vis, result, model, road=road, follow=follow, play=True)
    return rec.messages, info


def scene_html(result, *, model=None, road=None, follow: bool = True,
               title: str | None = None) -> str:
    """The self-contained HTML page of :func:`export_html`, as a string (no server needed).

    Args:
        result: a :class:`pinmm.SimulationResult`.
        model: the :class:`pinmm.MobileManipulator` to draw (default: built from
            ``result.params``).
        road: the road, with ``height(X)`` [m] of X [m] in {S} (default: the result's road if
            it has one, else the model's).
        follow: the camera follows the vehicle (True, the default) or stays framed on the
            first sample.
        title: the page's title (default None: from the task).
    """
    messages, info = record_scene(result, model=model, road=road, follow=follow)
    return page_html(messages, result, info, title)


def export_html(result, path, *, model=None, road=None, follow: bool = True,
                title: str | None = None) -> Path:
    """Write ``result`` as a self-contained, offline HTML animation; returns the path.

    The page embeds meshcat's viewer (three.js included) and the scene as meshcat commands; it
    loads nothing from the network. It autoplays once in real time (animation time
    t - t[0] [s], one key frame per sample); the time slider and the play / pause / reset
    buttons are under "Open Controls" -> "Animations". A legend column left of the 3D view
    explains the colours (it covers nothing of the scene). No meshcat server is started.

    Frames and units: everything is drawn in the XY plane of the world frame {S} (X forward,
    Y up, Z towards the camera), lengths in m, under the node ``/meshcat/pinmm`` whose
    transform maps {S} to meshcat's Z-up world (positions relative to that node are positions
    in {S}). The robot is placed from ``result.q`` = [x, y, psi, theta1, theta2] [m, m, rad,
    rad, rad] by Pinocchio's kinematics, the wheels on the road (or at
    ``result.contact.wheel_heights`` [m] when it has them), the road at U(X) -
    ``GROUND_OFFSET`` [m], the end-effector path from ``result.ee`` [m] and the desired line
    Y = alpha X + beta [m].

    Args:
        result: a :class:`pinmm.SimulationResult` (from :func:`pinmm.simulate` or
            :meth:`pinmm.SimulationResult.from_json`).
        path: the HTML file to write (str or os.PathLike), in an existing folder: pinmm
            creates no folders.
        model: the :class:`pinmm.MobileManipulator` to draw (default: built from
            ``result.params``; a model with other parameters is replaced by one with the
            result's).
        road: the road the run used, with ``height(X)`` [m] of X [m] in {S} (default: the
            result's road if it has one, else HarmonicRoad(U0 [m], wavelength [m]) of the
            params).
        follow: the camera follows the vehicle (True) or stays framed on the first sample.
        title: the page's title (default from the task and the interaction option).

    Raises:
        InputError: ``path`` is not a str or os.PathLike, or is empty; ``result``, ``model``
            or ``road`` is invalid. OutputError: ``path`` is a folder, its folder is missing
            (the message names it) or the file cannot be written.

    In the page, ``viewer`` is meshcat's viewer (``viewer.scene``, ``viewer.animator``,
    ``viewer.scene_tree``) and ``window.pinmm.scene`` describes the scene.
    """
    check_html_path(path)  # before the scene is built: fail fast
    return write_html(path, scene_html(result, model=model, road=road, follow=follow,
                                       title=title))
