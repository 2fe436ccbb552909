"""The scene pinmm draws in meshcat for a run: what is drawn, where, and how it is animated.

What is drawn (all in the XY plane of {S}: X forward, Y up, Z out of the plane towards the
camera, lengths in m):

- the mobile manipulator from the URDF's visual geometry (vehicle body, the arm-base column,
  wheels, two links, end-effector sphere, and any visual a user's URDF adds), each geometry
  placed by Pinocchio's kinematics (``pinocchio.updateGeometryPlacements`` on the result's q)
  at every sample, EXCEPT the wheels (the visuals on the rear or front axle link, or on a
  link fixed below it, e.g. the generated URDF's ``rear_wheel`` and ``front_wheel``; the axle
  links are the model's ``urdf_names["rear_axle"]`` and ``["front_axle"]``): the model's wheels are weightless and follow the road (MODEL.md), so each
  wheel is drawn at its nominal position X1 = x - b, X2 = x + (a - b) with its bottom on the
  drawn road. The wheel heights Z_i [m] come from ``result.wheel_heights`` (an (N, 2) array:
  rear, front) when the result has it (e.g. airborne wheels under unilateral contact), else
  from the road, Z_i = U(X_i);
- the road: the ground profile U(X) drawn ``GROUND_OFFSET`` below its true height (the static
  length of the spring-damper plus the wheel diameter in the URDF), so that the body sits at a
  plausible height above it; ``y`` is measured from the static equilibrium (MODEL.md). A wheel
  whose height is Z_i is drawn with its bottom at Z_i - GROUND_OFFSET;
- the suspension spring-dampers as zig-zags from each wheel's centre up to its axle point on
  the body (the rear one at (-b, 0), the front one at (a - b, 0) in {B});
- the desired line (dashed, black) and the end effector's actual path (purple), which grows as
  the animation plays.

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
import warnings
import xml.etree.ElementTree as ET

import numpy as np

from ..errors import InputError
from ..system.urdf import BODY_HEIGHT, WHEEL_RADIUS
from ._meshcat import import_meshcat
from .shapes import dashed_ribbon, mesh, polyline_ribbon, spring_polyline

__all__ = ["wheel_of_frame", "COLORS", "ROOT_NODE", "ROBOT_NODE", "GROUND_OFFSET", "WHEEL_AXLES",
           "build_scene", "check_result", "wheel_heights", "root_transform"]

#: Colours [r, g, b] in [0, 1] of the legend and of what pinmm draws besides the URDF (whose
#: materials give the vehicle 0.25 0.45 0.75, the arm-base column 0.35 0.35 0.40, link 1
#: 0.90 0.55 0.10, link 2 0.20 0.70 0.30, the end effector 0.85 0.10 0.10 and the wheels
#: 0.15 0.15 0.15).
COLORS = {
    "vehicle": (0.25, 0.45, 0.75),
    "arm_base": (0.35, 0.35, 0.40),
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
#: The axle roles (names in ``MobileManipulator.urdf_names``) whose visuals are wheels, and
#: which wheel each one is: 0 rear, 1 front (the columns of ``wheel_heights``).
WHEEL_AXLES = {"rear_axle": 0, "front_axle": 1}

#: Distance [m] from an axle point down to the bottom of its wheel in the generated URDF at
#: static equilibrium: the road is drawn at U(X) - GROUND_OFFSET.
GROUND_OFFSET = BODY_HEIGHT / 2.0 + 2.0 * WHEEL_RADIUS

#: Depth layers (Z in {S}, towards the camera is positive) [m]. The road is drawn in the
#: wheels' mid-plane Z = 0 (the ground fill just behind it): with the perspective camera a road
#: drawn behind the wheels would look higher than their bottoms.
_Z_GROUND = -0.004
_Z_LINES = -0.06
_Z_SPRING = 0.17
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


def check_result(result):
    """(t [s], q) of a SimulationResult-like object, checked: InputError otherwise.

    Args:
        result: a :class:`pinmm.SimulationResult` (or an object with its ``t``, ``q``, ``ee``,
            ``desired`` and ``params``); ``t`` (N,) [s] strictly increasing and finite, ``q``
            (N, 5) [m, m, rad, rad, rad] finite.

    Raises:
        InputError: an attribute is missing, the shapes disagree, a value is not finite, or
            ``t`` is not strictly increasing.
    """
    for name in ("t", "q", "ee", "desired", "params"):
        if not hasattr(result, name):
            raise InputError(f"result must be a pinmm SimulationResult (from pinmm.simulate or "
                             f"SimulationResult.from_json); got {type(result).__name__} without {name!r}")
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


def _wheel_positions(params, x) -> np.ndarray:
    """Nominal wheel positions X (N, 2) [m] in {S}: rear x - b, front x + (a - b)."""
    x = np.asarray(x, dtype=float)
    return np.column_stack([x - params.b, x + params.a - params.b])


def wheel_heights(result, road, params, q) -> np.ndarray:
    """Heights Z (N, 2) [m] in {S} of the rear and front wheels' contact points, one row per
    sample of ``q`` (N, 5): ``result.wheel_heights`` when the result has it (not None), else
    the road under the nominal wheel positions, U(x - b) and U(x + a - b).

    Args:
        result: the :class:`pinmm.SimulationResult` (or None); its ``wheel_heights`` (N, 2)
            [m] are used when present.
        road: the road profile (its ``height(X)`` [m] at X [m] in {S}), used otherwise.
        params: the physical parameters; a [m] and b [m] place the wheels.
        q: the configurations (N, 5) [m, m, rad, rad, rad]; x = q[:, 0] [m] in {S}.

    Raises:
        InputError: ``result.wheel_heights`` is not a finite (N, 2) array, or the road gives
            non-finite heights.
    """
    n = len(q)
    given = getattr(result, "wheel_heights", None) if result is not None else None
    if given is not None:
        try:
            Z = np.asarray(given, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"result.wheel_heights must be an (N, 2) array of wheel heights "
                             f"[m], got {type(given).__name__}") from None
        if Z.shape != (n, 2):
            raise InputError(f"result.wheel_heights has shape {Z.shape}, expected ({n}, 2) "
                             "(rear, front wheel height [m] per sample)")
        if not np.all(np.isfinite(Z)):
            raise InputError("result.wheel_heights contains non-finite values")
        return Z
    X = _wheel_positions(params, q[:, 0])
    Z = np.asarray(road.height(X.ravel()), dtype=float).reshape(X.shape)
    if not np.all(np.isfinite(Z)):
        raise InputError(f"road.height gave non-finite heights under the wheels ({road!r})")
    return Z


def _frame_points(mm, q: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """Points (k, 2) in {S} that the view must contain for configuration q and wheel heights
    Z (2,) [m]."""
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
    for X, Zi in zip(_wheel_positions(p, [x])[0], Z):
        out.append(np.array([X, Zi - GROUND_OFFSET - 0.05]))
    return np.array(out)


def _framing(mm, t, q, Z, follow: bool):
    """(centre offset (dx, Y) [m], camera distance [m]): with ``follow`` the view centre is at
    X = x(t) + dx, else at X = x(0) + dx; the box is sized to hold the system over the whole
    run (follow) or at the first sample."""
    idx = np.unique(np.linspace(0, len(t) - 1, min(len(t), 200)).astype(int)) if follow else [0]
    rel = []
    for i in idx:
        P = _frame_points(mm, q[i], Z[i])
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


def _axle_links(mm) -> dict[str, int]:
    """URDF link name of each axle -> 0 (rear) / 1 (front)."""
    names = getattr(mm, "urdf_names", None) or {}
    return {names.get(role, role): w for role, w in WHEEL_AXLES.items()}


def wheel_of_frame(model, frame_id: int, axles: dict[str, int]):
    """0 (rear) / 1 (front) if the frame is an axle link's, or hangs below one through fixed
    joints; else None. Args: model: the pin.Model; frame_id: the frame; axles: {axle link
    name: 0 or 1}."""
    import pinocchio as pin
    for _ in range(64):
        frame = model.frames[frame_id]
        if frame.type == pin.FrameType.BODY and frame.name in axles:
            return axles[frame.name]
        if frame.type not in (pin.FrameType.BODY, pin.FrameType.FIXED_JOINT) or frame_id == 0 \
                or frame.parentFrame == frame_id:
            return None  # a moving joint (the root, theta1, theta2) comes first: not a wheel
        frame_id = frame.parentFrame
    return None  # pragma: no cover


def _bottom_offset(geometry) -> float:
    """Distance [m] from a wheel geometry's origin down to its bottom: the radius of a cylinder
    (axis along Z of {S}, as in the generated URDF) or sphere, half the height of a box, else
    the generated URDF's WHEEL_RADIUS."""
    r = getattr(geometry, "radius", None)
    if r is not None:
        return float(r)
    hs = getattr(geometry, "halfSide", None)
    if hs is not None:
        return float(hs[1])
    return WHEEL_RADIUS


def _segment_pose(start, end, z: float):
    """(position, quaternion [x, y, z, w], scale) mapping the unit segment (0, 0)-(0, 1) along
    +Y onto start-end (points of {S} [m]) at depth z."""
    d = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    length = max(float(math.hypot(d[0], d[1])), 1e-3)
    phi = math.atan2(-d[0], d[1])  # rotation about Z taking +Y to d
    quat = [0.0, 0.0, math.sin(phi / 2), math.cos(phi / 2)]
    return [float(start[0]), float(start[1]), z], quat, [1.0, length, 1.0]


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
        q_static: q = [x, y, psi, theta1, theta2] [m, m, rad, rad, rad] when ``result`` is None.

    Returns:
        A dict describing the scene: ``center`` (dx, Y) and ``distance`` of the camera [m],
        ``follow``, ``geometries`` (Pinocchio geometry names = node names under ROBOT_NODE),
        ``visual_names`` (geometry -> URDF visual name), ``wheels`` (geometry -> 0 rear /
        1 front), ``wheel_bottom_offsets`` (geometry -> [m]), ``ground_offset`` [m] and, with a
        result, ``duration`` [s], ``samples``, ``dt`` [s], ``trace_chunks``.
    """
    import_meshcat()
    import pinocchio as pin
    from meshcat.animation import Animation
    from pinocchio.visualize import MeshcatVisualizer

    if result is not None:
        t, q = check_result(result)
    else:
        t, q = np.zeros(1), np.asarray(q_static, dtype=float)[None, :]
    p = mm.params
    if road is None:
        road = getattr(result, "road", None) if result is not None else None
    if road is None:
        road = mm.road
    if not hasattr(road, "height"):
        raise InputError(f"road must have a height(X) method, got {road!r}")
    root = vis["pinmm"]
    Zw = wheel_heights(result, road, p, q)      # (N, 2) wheel heights [m]
    Xw = _wheel_positions(p, q[:, 0])           # (N, 2) nominal wheel positions [m]

    # -- camera, background, default helpers ------------------------------------------------
    center, dist = _framing(mm, t, q, Zw, follow)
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

    # -- robot from the URDF visuals, placed by Pinocchio; wheels on the road ---------------
    gmodel = pin.buildGeomFromUrdfString(mm.model, mm.urdf_text, pin.VISUAL)
    gdata = gmodel.createData()
    data = mm.model.createData()
    mv = MeshcatVisualizer(mm.model, None, gmodel, data=data, visual_data=gdata)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mv.initViewer(viewer=root)
    mv.loadViewerModel(rootNodeName="robot")
    objs = list(gmodel.geometryObjects)
    names = [g.name for g in objs]
    axles = _axle_links(mm)
    wheel = {k: wheel_of_frame(mm.model, g.parentFrame, axles) for k, g in enumerate(objs)}
    wheel = {k: w for k, w in wheel.items() if w is not None}
    bottom = {k: _bottom_offset(objs[k].geometry) for k in wheel}

    def placements(i):
        pin.forwardKinematics(mm.model, data, q[i])
        pin.updateGeometryPlacements(mm.model, data, gmodel, gdata)
        out = [gdata.oMg[k].homogeneous.copy() for k in range(len(names))]
        for k, w in wheel.items():  # the wheel sits on its (drawn) road height
            out[k][0, 3] = Xw[i, w]
            out[k][1, 3] = Zw[i, w] - GROUND_OFFSET + bottom[k]
        return out

    for k, T in enumerate(placements(0)):
        root[f"{ROBOT_NODE}/{names[k]}"].set_transform(T)

    # -- road -------------------------------------------------------------------------------
    tan = math.tan(math.radians(_FOV_DEG) / 2)
    half_view = dist * tan * _ASPECT * 1.8 + 0.5
    xc = [view_center(0)[0], view_center(len(t) - 1)[0]]
    X = np.arange(min(xc) - half_view, max(xc) + half_view,
                  min(0.02, getattr(road, "wavelength", 1.0) / 48.0))
    top = np.asarray(road.height(X), dtype=float) - GROUND_OFFSET
    bottom_y = np.full_like(top, top.min() - 3.0)
    V = np.empty((2 * len(X), 3))
    V[0::2, 0], V[0::2, 1], V[1::2, 0], V[1::2, 1] = X, top, X, bottom_y
    V[:, 2] = _Z_GROUND
    i = np.arange(len(X) - 1) * 2
    F = np.concatenate([np.column_stack([i, i + 1, i + 2]),
                        np.column_stack([i + 1, i + 3, i + 2])]).astype(np.uint32)
    root["road/ground"].set_object(*mesh(V, F, COLORS["ground"]))
    root["road/surface"].set_object(*mesh(*polyline_ribbon(np.column_stack([X, top]), 0.012,
                                                           _Z_GROUND + 0.004), COLORS["road"]))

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
        root["desired"].set_object(*mesh(*dashed_ribbon(line, 0.010, _Z_LINES + 0.005, 0.05,
                                                        0.035), COLORS["desired"]))

    # -- springs: wheel centre -> axle point ------------------------------------------------
    spring_v, spring_f = polyline_ribbon(spring_polyline(), 0.016, 0.0)
    for name in ("rear", "front"):
        root[f"springs/{name}"].set_object(*mesh(spring_v, spring_f, COLORS["spring"]))
    # each wheel's centre: its bottom offset above the contact point (first visual per wheel)
    hub = [WHEEL_RADIUS, WHEEL_RADIUS]
    for k in sorted(wheel, reverse=True):
        hub[wheel[k]] = bottom[k]

    def spring_poses(i):
        pts = mm.frame_positions(q[i])
        out = []
        for w, name in enumerate(("rear", "front")):
            centre = (Xw[i, w], Zw[i, w] - GROUND_OFFSET + hub[w])
            out.append((name, *_segment_pose(centre, pts[f"{name}_axle"], _Z_SPRING)))
        return out

    for name, pos, quat, scale in spring_poses(0):
        node = root[f"springs/{name}"]
        node.set_transform(np.eye(4))
        node.set_property("position", pos)
        node.set_property("quaternion", quat)
        node.set_property("scale", scale)

    visual_names = _visual_names(mm.urdf_text)
    info = {"center": [float(c) for c in center], "distance": float(dist), "follow": follow,
            "geometries": names, "visual_names": {n: visual_names.get(n, "") for n in names},
            "wheels": {names[k]: w for k, w in wheel.items()},
            "wheel_bottom_offsets": {names[k]: bottom[k] for k in wheel},
            "ground_offset": GROUND_OFFSET}
    if result is None:
        return info

    # -- the end effector's path, revealed as the animation plays ----------------------------
    ee = np.asarray(result.ee, dtype=float)
    n_chunks = int(min(120, max(1, len(t) - 1)))
    bounds = np.unique(np.linspace(0, len(t) - 1, n_chunks + 1).astype(int))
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
            for k, T in enumerate(placements(i)):
                fr[f"{ROBOT_NODE}/{names[k]}"].set_transform(T)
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
