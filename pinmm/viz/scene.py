"""The scene pinmm draws in meshcat for a run: the backend-neutral
:class:`pinmm.viz.track.SceneTrack` (the URDF visuals placed by Pinocchio, the wheels on the
road, the road drawn ``GROUND_OFFSET`` below its height, the springs, the target line and the
end effector's path; see :mod:`pinmm.viz.track`) as meshcat objects and one animation key per
sample, with the camera framing of the live viewer and the HTML export.

Display frame: meshcat's browser viewer is Z-up and its orbit camera always looks at the origin
of its world with Z up on screen, so pinmm puts everything under the node ``ROOT_NODE``
(/meshcat/pinmm) whose transform maps {S} to meshcat's world by a rotation of +90 deg about X
(Y of {S} becomes meshcat's up, Z of {S} points towards the camera) followed by a translation
that brings the centre of the view to meshcat's origin. Positions read relative to that node
are positions in {S}. With ``follow=True`` that translation follows the vehicle, so the camera
travels with it; with ``follow=False`` the view is framed on the first sample.
"""

from __future__ import annotations

import math
import os
import warnings
import xml.etree.ElementTree as ET

import numpy as np

from ..system.urdf import BODY_HEIGHT, WHEEL_RADIUS
from ._meshcat import import_meshcat
from .arm_visuals import visual_geometry
from .shapes import dashed_ribbon, ground_fill, mesh, polyline_ribbon, spring_polyline
from .track import COLORS, GROUND_OFFSET, SceneTrack

__all__ = ["ROOT_NODE", "ROBOT_NODE", "build_scene", "root_transform"]

#: meshcat path of the root node under which pinmm draws (its frame is {S}).
ROOT_NODE = "/meshcat/pinmm"
#: meshcat path, below ROOT_NODE, of the URDF visuals (one node per Pinocchio geometry).
ROBOT_NODE = "robot/visuals"

#: Depth layers (Z in {S}, towards the camera is positive) [m]. The road is drawn in the
#: wheels' mid-plane Z = 0 (the ground fill just behind it): with the perspective camera a road
#: drawn behind the wheels would look higher than their bottoms.
_Z_GROUND = -0.004
_Z_LINES = -0.06
_FOV_DEG = 30.0          # vertical field of view of the camera [deg]
#: Aspect ratio (width / height) the framing is computed for: the exported page's view beside
#: its legend column at 1280 x 720 is 990 x 720; wider windows show more road.
_ASPECT = 1.3


# --------------------------------------------------------------------------- helpers
def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def root_transform(center_xy) -> np.ndarray:
    """meshcat world <- {S} (4x4): rotate +90 deg about X, then bring the point
    ``center_xy`` (X, Y) [m] of {S} to meshcat's origin."""
    R = _rot_x(math.pi / 2)
    c = R[:3, :3] @ np.array([center_xy[0], center_xy[1], 0.0])
    T = R.copy()
    T[:3, 3] = -c
    return T


def _frame_points(track: SceneTrack, i: int) -> np.ndarray:
    """Points (k, 2) in {S} that the view must contain at sample ``i`` of ``track``."""
    p = track.params
    q = track.q[i]
    half = 0.5 * (p.a + 2 * WHEEL_RADIUS)
    out = [track.points[k][i] for k in ("joint1", "joint2", "joint3", "end_effector",
                                        "rear_axle", "front_axle") if k in track.points]
    x, y, psi = q[:3]
    R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    cx = 0.5 * p.a - p.b
    for dx in (-half, half):
        for dy in (-BODY_HEIGHT / 2, BODY_HEIGHT / 2):
            out.append(np.array([x, y]) + R @ np.array([cx + dx, dy]))
    for X, Zi in zip(track.wheel_x[i], track.wheel_z[i]):
        out.append(np.array([X, Zi - GROUND_OFFSET - 0.05]))
    return np.array(out)


def _framing(track: SceneTrack, follow: bool):
    """(centre offset (dx, Y) [m], camera distance [m]): with ``follow`` the view centre is at
    X = x(t) + dx, else at X = x(0) + dx; the box is sized to hold the system over the whole
    run (follow) or at the first sample."""
    t, q = track.t, track.q
    idx = np.unique(np.linspace(0, len(t) - 1, min(len(t), 200)).astype(int)) if follow else [0]
    rel = []
    for i in idx:
        P = _frame_points(track, i)
        P[:, 0] -= q[i, 0]
        rel.append(P)
    P = np.vstack(rel)
    lo, hi = P.min(axis=0), P.max(axis=0)
    center = 0.5 * (lo + hi)
    W = (hi[0] - lo[0]) * 1.15 + 0.2
    H = (hi[1] - lo[1]) * 1.15 + 0.2
    tan = math.tan(math.radians(_FOV_DEG) / 2)
    dist = max(H / 2 / tan, W / 2 / (tan * _ASPECT))
    # put the system a little right of the middle: the end-effector path trails behind it
    center[0] -= 0.06 * 2 * dist * tan * _ASPECT
    return center, dist


def _visual_names(urdf_text: str) -> dict[str, str]:
    """Pinocchio geometry name (``<link>_<k>``) -> the URDF ``<visual name=...>`` (or '')."""
    out = {}
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError:  # pragma: no cover - the model was built from it
        return out
    for link in root.findall("link"):
        for k, vis in enumerate(link.findall("visual")):
            out[f"{link.get('name')}_{k}"] = vis.get("name", "") or ""
    return out


# --------------------------------------------------------------------------- the scene
def build_scene(vis, result, mm, *, road=None, follow=True, play=True, q_static=None) -> dict:
    """Draw the model, road, springs, desired line and trace under ``ROOT_NODE`` of the
    meshcat Visualizer ``vis`` and (with a result) set the animation: one key per sample at
    animation time t - t[0] [s].

    Args:
        vis: a ``meshcat.Visualizer`` (on a server window or a recorder).
        result: a SimulationResult (or None with ``q_static``, one configuration).
        mm: the :class:`pinmm.MobileManipulator` whose URDF visuals are drawn.
        road: ``height(X)`` [m] of X [m] in {S}; default the result's ``road`` if it has one,
            else the model's.
        follow: the camera follows the vehicle (True) or stays framed on the first sample.
        play: start the animation at once.
        q_static: q = [x, y, psi, theta1, theta2] [m, m, rad, rad, rad] when ``result`` is None
            (3 + n entries for a URDF arm of n joints).

    Returns:
        A dict describing the scene: ``center`` (dx, Y) and ``distance`` of the camera [m],
        ``follow``, ``geometries`` (Pinocchio geometry names = node names under ROBOT_NODE),
        ``visual_names`` (geometry -> URDF visual name), ``wheels`` (geometry -> 0 rear /
        1 front), ``wheel_bottom_offsets`` (geometry -> [m]), ``ground_offset`` [m],
        ``notes`` (a URDF arm's visuals drawn as simple shapes, one message each, also issued
        as :class:`pinmm.viz.arm_visuals.ArmVisualWarning`), ``fallbacks`` (their geometry
        names) and, with a result, ``duration`` [s], ``samples``, ``dt`` [s],
        ``trace_chunks``; for a URDF arm, ``arm`` (its URDF's file name, ``joints``,
        ``locked`` {name: [rad]}, ``end_effector``).
    """
    import_meshcat()
    from meshcat.animation import Animation
    from pinocchio.visualize import MeshcatVisualizer

    if result is not None:
        track = SceneTrack.from_result(result, mm, road=road)
    else:
        track = SceneTrack.from_configurations(mm, np.zeros(1), q_static, road=road)
    t, q = track.t, track.q
    root = vis["pinmm"]

    # -- camera, background, default helpers ------------------------------------------------
    center, dist = _framing(track, follow)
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

    root.set_transform(root_transform(view_center(0)))

    # -- robot from the URDF visuals (meshcat loads them), posed by the track ----------------
    geometry = visual_geometry(mm, warn=True)  # the track's (kept per model), its notes warned
    gmodel = geometry.gmodel
    mv = MeshcatVisualizer(mm.model, None, gmodel, data=mm.model.createData(),
                           visual_data=gmodel.createData())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mv.initViewer(viewer=root)
    mv.loadViewerModel(rootNodeName="robot")
    names = [v.name for v in track.visuals]
    # a mesh's scale goes into its node's transform, as Pinocchio's own display does (and,
    # since meshcat's animation keys hold a position and a quaternion only, into a scale key)
    scaled = {k: [float(c) for c in v.size[1]] for k, v in enumerate(track.visuals)
              if v.kind == "mesh" and not all(c == 1.0 for c in v.size[1])}
    T0 = track.homogeneous(0)
    for k, s in scaled.items():
        T0[k, :3, :3] = T0[k, :3, :3] * np.asarray(s)
    for k, T in enumerate(T0):
        root[f"{ROBOT_NODE}/{names[k]}"].set_transform(T)

    # -- road -------------------------------------------------------------------------------
    tan = math.tan(math.radians(_FOV_DEG) / 2)
    half_view = dist * tan * _ASPECT * 1.8 + 0.5
    xc = [view_center(0)[0], view_center(len(t) - 1)[0]]
    road_line = track.road_polyline(min(xc) - half_view, max(xc) + half_view)
    root["road/ground"].set_object(*mesh(*ground_fill(road_line, road_line[:, 1].min() - 3.0,
                                                      _Z_GROUND), COLORS["ground"]))
    root["road/surface"].set_object(*mesh(*polyline_ribbon(road_line, 0.012,
                                                           _Z_GROUND + 0.004), COLORS["road"]))

    # -- desired line (the task's infinite line across the drawn road, or the samples) -------
    line = track.target_line(road_line[0, 0], road_line[-1, 0])
    if line is not None and len(line) > 1:
        root["desired"].set_object(*mesh(*dashed_ribbon(line, 0.010, _Z_LINES + 0.005, 0.05,
                                                        0.035), COLORS["desired"]))

    # -- springs: wheel centre -> axle point ------------------------------------------------
    spring_v, spring_f = polyline_ribbon(spring_polyline(), 0.016, 0.0)
    for name in ("rear", "front"):
        root[f"springs/{name}"].set_object(*mesh(spring_v, spring_f, COLORS["spring"]))
    s_pos, s_wxyz, s_scale = track.spring_poses()
    s_xyzw = s_wxyz[..., [1, 2, 3, 0]]  # meshcat (three.js) quaternions are scalar last

    def spring_poses(i):
        return [(name, s_pos[i, w].tolist(), s_xyzw[i, w].tolist(), s_scale[i, w].tolist())
                for w, name in enumerate(("rear", "front"))]

    for name, pos, quat, scale in spring_poses(0):
        node = root[f"springs/{name}"]
        node.set_transform(np.eye(4))
        node.set_property("position", pos)
        node.set_property("quaternion", quat)
        node.set_property("scale", scale)

    visual_names = _visual_names(geometry.urdf_text)
    wheels = {v.name: v.wheel for v in track.visuals if v.wheel is not None}
    info = {"center": [float(c) for c in center], "distance": float(dist), "follow": follow,
            "geometries": names, "visual_names": {n: visual_names.get(n, "") for n in names},
            "wheels": wheels,
            "wheel_bottom_offsets": {v.name: v.bottom for v in track.visuals
                                     if v.wheel is not None},
            "ground_offset": GROUND_OFFSET, "notes": list(track.notes),
            "fallbacks": list(geometry.fallbacks)}
    if getattr(mm, "arm", None) is not None:
        info["arm"] = {"file": os.path.basename(mm.arm.source), "joints": list(mm.arm.joints),
                       "locked": dict(mm.arm.locked), "end_effector": mm.arm.end_effector}
    if result is None:
        return info

    # -- the end effector's path, revealed as the animation plays ----------------------------
    ee = track.ee
    bounds = track.trace_bounds(int(min(120, max(1, len(t) - 1))))
    trace_nodes = []
    for c in range(len(bounds) - 1):
        a, b = bounds[c], bounds[c + 1]
        V, F = polyline_ribbon(ee[a:b + 1], 0.026, _Z_LINES)
        if not len(V):
            continue
        node = f"trace/{c:03d}"
        root[node].set_object(*mesh(V, F, COLORS["trace"]))
        trace_nodes.append((node, float(t[a] - t[0]), float(t[b] - t[0])))

    # -- animation: one key per sample, times = result.t - t[0] [s] ---------------------------
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    fps = 1.0 / dt
    anim = Animation(default_framerate=fps)
    for i in range(len(t)):
        frame_no = (t[i] - t[0]) * fps
        with anim.at_frame(root, frame_no) as fr:
            for k, T in enumerate(track.homogeneous(i)):
                fr[f"{ROBOT_NODE}/{names[k]}"].set_transform(T)
            for k, s in scaled.items():
                fr[f"{ROBOT_NODE}/{names[k]}"].set_property("scale", "vector3", s)
            for name, pos, quat, scale in spring_poses(i):
                fr[f"springs/{name}"].set_property("position", "vector3", pos)
                fr[f"springs/{name}"].set_property("quaternion", "quaternion", quat)
                fr[f"springs/{name}"].set_property("scale", "vector3", scale)
            if follow or i in (0, len(t) - 1):
                fr.set_transform(root_transform(view_center(i)))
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
