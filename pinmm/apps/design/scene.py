"""The design page's 3D view: a :class:`pinmm.viz.SceneTrack` (the same scene the meshcat
viewer draws) as viser nodes, posed sample by sample from the track's arrays.

Everything is in the XY plane of {S} (X forward, Y up, Z towards the camera) [m], under the
node ``/pinmm``, which moves so that the vehicle's CoM stays at X = 0: the URDF's visuals
(:mod:`pinmm.apps.design.visuals`), the road drawn ``GROUND_OFFSET`` below its height with
the ground under it, the dashed target line, the springs (the unit zig-zag of
:func:`pinmm.viz.spring_polyline`, posed and stretched) and the end-effector trace, in
chunks that appear once the end effector has passed them."""

from __future__ import annotations

import math

import numpy as np

from ...viz import COLORS, dashed_ribbon, ground_fill, polyline_ribbon, spring_polyline
from .visuals import MATERIAL, add_visuals, rgb255

__all__ = ["ViserScene", "FOV_DEG", "CAMERA", "TRACE_CHUNKS", "AMBIENT", "light_scene"]

#: Chunks of the end-effector trace (each appears once the end effector has passed it).
TRACE_CHUNKS = 40
#: Camera: vertical field of view [deg], (position, look-at) in {S} [m] (the scene moves so
#: that the vehicle's CoM stays at X = 0).
FOV_DEG = 40.0
CAMERA = ((0.25, 0.4, 6.0), (0.25, 0.4, 0.0))
#: Road drawn this far [m] before the first and after the last vehicle position.
_ROAD_MARGIN = 3.0
_Z_GROUND = -0.004
_Z_LINES = -0.06
#: Width [m] of the end-effector trace (a flat ribbon, drawn like the other meshes).
_TRACE_WIDTH = 0.02
#: Intensity of the ambient light that replaces viser's environment map (the colours then
#: come out as given; the default directional lights stay).
AMBIENT = 2.0


def light_scene(scene) -> None:
    """Set viser's scene API ``scene`` up for the view: +Y up, the default lights without
    shadows, no environment map (decoding its HDR image and filtering it for the materials
    is the slowest step of the first frame on a software-rendered page) and an ambient light
    of intensity :data:`AMBIENT` in its place.

    Args:
        scene: viser's scene API (a client's or the server's).
    """
    scene.set_up_direction("+y")
    scene.configure_default_lights(True, cast_shadow=False)
    scene.configure_environment_map(None)
    scene.add_light_ambient("/lights/ambient", intensity=AMBIENT)


def _ribbon(P: np.ndarray, width: float, z: float):
    """(vertices, faces) of the flat ribbon along the points P (k, 2) [m] at depth z [m]
    (:func:`pinmm.viz.polyline_ribbon`); one degenerate triangle at P[0] where the points do
    not move (nothing is drawn, the node exists)."""
    V, F = polyline_ribbon(P, width, z)
    if len(F) == 0:
        V = np.tile([P[0][0], P[0][1], z], (3, 1))
        F = np.array([[0, 1, 2]], dtype=np.uint32)
    return V, F


def _ground(road: np.ndarray, depth: float, z: float):
    """(vertices, faces) of the ground under the drawn road (k, 2) [m] down to ``depth`` [m]
    below its lowest point, at depth z [m]: the band from the road down to its lowest point
    (one sliver per road point) and one rectangle below it (thousands of slivers down to the
    bottom cost a software-rendered page most of its frame)."""
    top = float(road[:, 1].min())
    V1, F1 = ground_fill(road, top, z)
    V2, F2 = ground_fill(np.array([[road[0, 0], top], [road[-1, 0], top]]), top - depth, z)
    return np.vstack([V1, V2]), np.vstack([F1, F2 + len(V1)]).astype(np.uint32)


class ViserScene:
    """The 3D view drawn through viser's scene API ``scene`` (a client's or the server's).

    Args:
        scene: viser's scene API.
        camera: the client's camera handle (set to look at the vehicle), or None.
    """

    def __init__(self, scene, camera=None):
        self.scene = scene
        light_scene(scene)
        self.root = scene.add_frame("/pinmm", show_axes=False)
        self.track = None
        self._nodes: dict = {}
        self._springs: dict = {}
        self._trace: list = []
        self._trace_ends = np.zeros(0, dtype=int)
        self._trace_shown = 0
        self._spring_poses = None
        if camera is not None:
            try:
                camera.up_direction = (0.0, 1.0, 0.0)
                camera.fov = math.radians(FOV_DEG)
                camera.position, camera.look_at = CAMERA
            except Exception:  # pragma: no cover - camera not yet reported by the client
                pass

    def draw(self, track) -> None:
        """Replace the view's geometry by that of the :class:`pinmm.viz.SceneTrack` ``track``
        (same node names).

        Args:
            track: the run's scene track.
        """
        sc = self.scene
        self.track = track
        self._nodes = add_visuals(sc, track)
        x = track.x
        road = track.road_polyline(float(x[0]) - _ROAD_MARGIN, float(x[-1]) + _ROAD_MARGIN)
        V, F = polyline_ribbon(road, 0.012, 0.0)
        sc.add_mesh_simple("/pinmm/road/surface", vertices=V, faces=F,
                           color=rgb255(COLORS["road"]), **MATERIAL)
        Vg, Fg = _ground(road, 1.5, _Z_GROUND)
        sc.add_mesh_simple("/pinmm/road/ground", vertices=Vg, faces=Fg,
                           color=rgb255(COLORS["ground"]), **MATERIAL)
        line = track.target_line(road[0, 0], road[-1, 0])
        if line is not None and len(line) > 1:
            Vd, Fd = dashed_ribbon(line, 0.010, _Z_LINES + 0.005, 0.05, 0.035)
            sc.add_mesh_simple("/pinmm/desired", vertices=Vd, faces=Fd,
                               color=rgb255(COLORS["desired"]), **MATERIAL)
        Vs, Fs = polyline_ribbon(spring_polyline(), 0.016, 0.0)
        for key in ("rear", "front"):
            self._springs[key] = sc.add_mesh_simple(
                f"/pinmm/springs/{key}", vertices=Vs, faces=Fs,
                color=rgb255(COLORS["spring"]), **MATERIAL)
        self._spring_poses = track.spring_poses()
        ee = track.ee
        bounds = track.trace_bounds(TRACE_CHUNKS)
        for h in self._trace:
            h.remove()
        self._trace = []
        self._trace_ends = bounds[1:]
        for c in range(len(bounds) - 1):
            a, b = bounds[c], bounds[c + 1]
            Vt, Ft = _ribbon(ee[a:b + 1], _TRACE_WIDTH, _Z_LINES)
            self._trace.append(sc.add_mesh_simple(
                f"/pinmm/trace/{c:03d}", vertices=Vt, faces=Ft, color=rgb255(COLORS["trace"]),
                visible=False, **MATERIAL))
        self._trace_shown = 0

    def pose(self, i: int) -> None:
        """Pose everything at sample ``i`` of the drawn track.

        Args:
            i: the sample index.
        """
        track = self.track
        self.root.position = (-float(track.x[i]), 0.0, 0.0)
        index = {v.name: k for k, v in enumerate(track.visuals)}
        for name, h in self._nodes.items():
            k = index[name]
            h.position = track.positions[i, k]
            h.wxyz = track.wxyz[i, k]
        pos, wxyz, scale = self._spring_poses
        for w, key in enumerate(("rear", "front")):
            h = self._springs[key]
            # tuples of floats: viser sends a numpy scale as a typed array the client cannot
            # assign to its nodes' scale
            h.position, h.wxyz = tuple(map(float, pos[i, w])), tuple(map(float, wxyz[i, w]))
            h.scale = tuple(map(float, scale[i, w]))
        shown = int(np.searchsorted(self._trace_ends, i, side="right"))
        if shown != self._trace_shown:
            lo, hi = sorted((shown, self._trace_shown))
            for h in self._trace[lo:hi]:
                h.visible = shown > self._trace_shown
            self._trace_shown = shown
