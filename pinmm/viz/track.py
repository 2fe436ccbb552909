"""The scene of a run, backend-neutral: what both viewers draw and where, per sample, computed
once from a :class:`pinmm.SimulationResult` (or from configurations) as arrays.

meshcat (:mod:`pinmm.viz.scene`, the live viewer and the HTML export) and viser (the design
page, :mod:`pinmm.apps.design`) draw the same :class:`SceneTrack`: neither poses the scene
its own way. Everything is in the XY plane of {S} (X forward, Y up, Z out of the plane
towards the camera), lengths in m:

- the URDF's visual geometry (:class:`Visual`; for a real arm from a URDF, simple shapes
  where its visuals do not load, with a message each: :mod:`pinmm.viz.arm_visuals`), each
  placed by Pinocchio's kinematics (``pinocchio.updateGeometryPlacements``) at every sample,
  EXCEPT the wheels (the visuals on
  the rear or front axle link, or on a link fixed below it): the model's wheels are
  weightless and follow the road (MODEL.md), so each is drawn at its nominal position
  X1 = x - b, X2 = x + (a - b) with its bottom on the drawn road. The wheel heights Z_i [m]
  are ``result.contact.wheel_heights`` when the result has a contact record (airborne wheels
  under unilateral contact), else the road's, Z_i = U(X_i);
- the road, drawn ``GROUND_OFFSET`` below its true height (the static length of the
  spring-damper plus the wheel diameter in the generated URDF), so that the body sits at a
  plausible height above it (``y`` is measured from the static equilibrium);
- the springs, from each wheel's centre to its axle point on the body;
- the target line and the end effector's path (the trace), which grows as the run plays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..system.urdf import BODY_HEIGHT, WHEEL_RADIUS
from .arm_visuals import visual_geometry

__all__ = ["SceneTrack", "Visual", "COLORS", "GROUND_OFFSET", "WHEEL_AXLES", "Z_SPRING",
           "check_result", "drawn_model", "wheel_heights", "wheel_of_frame"]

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
#: The axle roles (names in ``MobileManipulator.urdf_names``) whose visuals are wheels, and
#: which wheel each one is: 0 rear, 1 front (the columns of ``wheel_heights``).
WHEEL_AXLES = {"rear_axle": 0, "front_axle": 1}
#: Distance [m] from an axle point down to the bottom of its wheel in the generated URDF at
#: static equilibrium: the road is drawn at U(X) - GROUND_OFFSET.
GROUND_OFFSET = BODY_HEIGHT / 2.0 + 2.0 * WHEEL_RADIUS
#: Depth (Z of {S}, towards the camera) of the springs [m].
Z_SPRING = 0.17
#: The points of the arm and the body each sample records (``SceneTrack.points``; a URDF arm
#: of three joints adds "joint3").
POINTS = ("joint1", "joint2", "end_effector", "rear_axle", "front_axle")


def check_result(result):
    """(t [s], q) of a SimulationResult-like object, checked: InputError otherwise.

    Args:
        result: a :class:`pinmm.SimulationResult` (or an object with its ``t``, ``q``, ``ee``,
            ``desired`` and ``params``); ``t`` (N,) [s] strictly increasing and finite, ``q``
            (N, 3 + n) [m, m, rad, rad ...] finite: n = 2 arm joints (the paper's arm), or 2
            or 3 for a URDF arm.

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
    if t.ndim != 1 or t.size < 1 or q.ndim != 2 or q.shape[0] != t.size \
            or q.shape[1] not in (5, 6):
        raise InputError(f"result arrays have inconsistent shapes: t {t.shape}, q {q.shape} "
                         "(expected (N,) and (N, 5), or (N, 3 + n) for a URDF arm of n = 2 or "
                         "3 joints)")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise InputError("result.t or result.q contains non-finite values: nothing to animate")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise InputError("result.t must be strictly increasing")
    return t, q


def drawn_model(result, model=None):
    """The :class:`pinmm.MobileManipulator` that draws ``result``: ``model`` when its
    parameters are the result's, else ``model`` built again with ``result.params``
    (:meth:`pinmm.MobileManipulator.with_road`: its URDF or arm, deflection and forces kept;
    pinmm's own model when ``model`` is None and q has 5 columns).

    Args:
        result: a :class:`pinmm.SimulationResult` (``params``; ``q`` (N, 3 + n)).
        model: the model to draw, or None.

    Raises:
        InputError: ``model`` is not a MobileManipulator; q has 3 + n > 5 columns (a URDF
            arm's run) and no ``model`` is given; ``model``'s 3 + n coordinates are not q's.
    """
    from ..system.model import MobileManipulator
    if model is not None and not isinstance(model, MobileManipulator):
        raise InputError(f"model must be a pinmm.MobileManipulator, got {type(model).__name__}")
    nq = np.shape(result.q)[1]
    if model is None and nq != 5:
        raise InputError(f"result.q has {nq} columns: a run of a URDF arm of {nq - 3} joints; "
                         "pass its model (model=MobileManipulator(params, arm=Arm.from_urdf("
                         "...))) to draw it")
    if model is None:
        model = MobileManipulator(result.params)
    elif model.params != result.params:
        model = model.with_road(model.road, result.params)
    if model.model.nq != nq:
        raise InputError(f"result.q has {nq} columns (3 + n coordinates) but the model has "
                         f"{model.model.nq} ({model!r}): draw the run with the model it was "
                         "simulated with")
    return model


def wheel_positions(params, x) -> np.ndarray:
    """Nominal wheel positions X (N, 2) [m] in {S}: rear x - b, front x + (a - b).

    Args:
        params: the physical parameters (a [m], b [m]).
        x: the vehicle positions (N,) [m].
    """
    x = np.asarray(x, dtype=float)
    return np.column_stack([x - params.b, x + params.a - params.b])


def wheel_heights(result, road, params, q) -> np.ndarray:
    """Heights Z (N, 2) [m] in {S} of the rear and front wheels' contact points, one row per
    sample of ``q`` (N, 5): ``result.contact.wheel_heights`` when the result has a contact
    record (unilateral contact), else the road under the nominal wheel positions, U(x - b)
    and U(x + a - b) (bilateral contact: the wheels on the road).

    Args:
        result: the :class:`pinmm.SimulationResult` (or None); the ``wheel_heights`` (N, 2)
            [m] of its ``contact`` record are used when it has one.
        road: the road profile (its ``height(X)`` [m] at X [m] in {S}), used otherwise.
        params: the physical parameters; a [m] and b [m] place the wheels.
        q: the configurations (N, 5) [m, m, rad, rad, rad]; x = q[:, 0] [m] in {S}.

    Raises:
        InputError: ``result.contact.wheel_heights`` is not a finite (N, 2) array, or the road
            gives non-finite heights.
    """
    n = len(q)
    contact = getattr(result, "contact", None) if result is not None else None
    given = None if contact is None else contact.wheel_heights
    if given is not None:
        try:
            Z = np.asarray(given, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"result.contact.wheel_heights must be an (N, 2) array of heights "
                             f"[m], got {type(given).__name__}") from None
        if Z.shape != (n, 2):
            raise InputError(f"result.contact.wheel_heights has shape {Z.shape}, expected "
                             f"({n}, 2) (rear, front wheel height [m] per sample)")
        if not np.all(np.isfinite(Z)):
            raise InputError("result.contact.wheel_heights contains non-finite values")
        return Z
    X = wheel_positions(params, q[:, 0])
    Z = np.asarray(road.height(X.ravel()), dtype=float).reshape(X.shape)
    if not np.all(np.isfinite(Z)):
        raise InputError(f"road.height gave non-finite heights under the wheels ({road!r})")
    return Z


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


@dataclass(frozen=True)
class Visual:
    """One visual geometry of the URDF (a Pinocchio geometry object).

    ``name`` the Pinocchio geometry name (``<link>_<k>``, the node name in both viewers);
    ``kind`` "box" (``size`` the full dimensions (3,) [m]), "cylinder" ((radius, length) [m],
    axis Z), "sphere" (radius [m]) or "mesh" ((mesh file, scale (3,))); ``rgb`` its colour in
    [0, 1]; ``wheel`` 0 rear / 1 front / None; ``bottom`` [m] the distance from its origin
    down to its bottom (a cylinder's or sphere's radius, half a box's height, else the
    generated URDF's WHEEL_RADIUS)."""

    name: str
    kind: str
    size: object
    rgb: tuple
    wheel: int | None
    bottom: float


def _visual(g, model, axles) -> Visual:
    geom = g.geometry
    if hasattr(geom, "halfSide"):
        kind, size = "box", tuple(float(2 * h) for h in geom.halfSide)
        bottom = float(geom.halfSide[1])
    elif hasattr(geom, "halfLength"):
        kind, size = "cylinder", (float(geom.radius), float(2 * geom.halfLength))
        bottom = float(geom.radius)
    elif hasattr(geom, "radius"):
        kind, size = "sphere", float(geom.radius)
        bottom = float(geom.radius)
    else:
        kind = "mesh"
        size = (str(g.meshPath), tuple(float(s) for s in np.asarray(g.meshScale)))
        bottom = WHEEL_RADIUS
    rgb = tuple(float(c) for c in np.asarray(g.meshColor)[:3])
    return Visual(g.name, kind, size, rgb, wheel_of_frame(model, g.parentFrame, axles), bottom)


def _rotation_angle(d: np.ndarray) -> np.ndarray:
    """The rotation about Z [rad] that takes +Y to the direction d (..., 2)."""
    return np.arctan2(-d[..., 0], d[..., 1])


@dataclass(frozen=True, eq=False)
class SceneTrack:
    """What both viewers draw for a run, per sample (arrays in {S} [m]; see the module).

    Build it with :meth:`from_result` (or :meth:`from_configurations`). N samples, G visuals.

    Attributes:
        params: the model's :class:`pinmm.Params`.
        t: sample times (N,) [s].
        q: configurations (N, 3 + n) [m, m, rad, rad ...]: n = 2 for the paper's arm, 2 or 3
            for a URDF arm.
        visuals: the URDF's visual geometry (G :class:`Visual`).
        positions: each visual's origin (N, G, 3) [m], the wheels on the drawn road.
        rotations: each visual's orientation (N, G, 3, 3) [-].
        wxyz: the same as unit quaternions (N, G, 4), scalar first.
        wheel_x: the wheels' nominal positions (N, 2) [m] (rear, front).
        wheel_z: the heights of the wheels' contact points (N, 2) [m] (true heights, not the
            drawn ones).
        hubs: each wheel's distance from its bottom up to its centre (2,) [m].
        spring_start: each spring's lower end, its wheel's drawn centre (N, 2, 2) [m].
        spring_end: each spring's upper end, its axle point (N, 2, 2) [m].
        points: {name: (N, 2) [m]} of "joint1", "joint2" (and "joint3" for a URDF arm of
            three joints: the active joints' origins), "end_effector", "rear_axle",
            "front_axle" (Pinocchio's placements).
        road: the road (``height(X)`` [m] of X [m]).
        line: (alpha [-], beta [m]) of the target line Y = alpha X + beta, or None.
        desired: the desired end-effector positions (N, 2) [m], or None.
        status, message: the run's status and message ("" without a result).
        notes: one message per visual that does not load and is drawn as a simple shape
            instead (a URDF arm's; empty otherwise): the ``notes`` of
            :func:`pinmm.viz.arm_visuals.visual_geometry`, whose geometry model the visuals
            are (not kept here: a track is small enough to pickle to and from the design
            page's worker).
    """

    params: object
    t: np.ndarray
    q: np.ndarray
    visuals: tuple
    positions: np.ndarray
    rotations: np.ndarray
    wxyz: np.ndarray
    wheel_x: np.ndarray
    wheel_z: np.ndarray
    hubs: np.ndarray
    spring_start: np.ndarray
    spring_end: np.ndarray
    points: dict
    road: object
    line: tuple | None
    desired: np.ndarray | None
    status: str = ""
    message: str = ""
    notes: tuple = ()

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_result(cls, result, mm, road=None) -> "SceneTrack":
        """The track of the SimulationResult ``result``.

        Args:
            result: a :class:`pinmm.SimulationResult` (``t`` [s], ``q``, and the
                ``contact.wheel_heights`` [m], ``task``, ``desired`` [m] when it has them).
            mm: the :class:`pinmm.MobileManipulator` whose URDF visuals are drawn.
            road: ``height(X)`` [m] of X [m] in {S}; default the result's ``road`` if it has
                one, else the model's.

        Raises:
            InputError: ``result`` or ``road`` is invalid.
        """
        t, q = check_result(result)
        road = road if road is not None else getattr(result, "road", None)
        task = getattr(result, "task", None)
        line = ((float(task.alpha), float(task.beta)) if task is not None
                and hasattr(task, "alpha") and hasattr(task, "beta") else None)
        return cls.from_configurations(
            mm, t, q, road=road, wheel_z=wheel_heights(result, cls._road(road, mm), mm.params,
                                                       q),
            line=line, desired=np.asarray(result.desired, dtype=float),
            status=str(getattr(result, "status", "")),
            message=str(getattr(result, "message", "")))

    @staticmethod
    def _road(road, mm):
        road = road if road is not None else mm.road
        if not hasattr(road, "height"):
            raise InputError(f"road must have a height(X) method, got {road!r}")
        return road

    @classmethod
    def from_configurations(cls, mm, t, q, *, road=None, wheel_z=None, line=None,
                            desired=None, status: str = "", message: str = "") -> "SceneTrack":
        """The track of configurations ``q`` at times ``t``.

        Args:
            mm: the :class:`pinmm.MobileManipulator` whose URDF visuals are drawn.
            t: the times (N,) [s].
            q: the configurations (N, 3 + n) [m, m, rad, rad ...] (n = 2, or the URDF arm's
                2 or 3 joints).
            road: ``height(X)`` [m] of X [m] in {S} (default: the model's).
            wheel_z: the wheels' contact heights (N, 2) [m] (default: the road's).
            line: (alpha [-], beta [m]) of the target line, or None.
            desired: the desired end-effector positions (N, 2) [m], or None.
            status: the run's status, for the viewers' text.
            message: the run's message, for the viewers' text.
        """
        import pinocchio as pin
        road = cls._road(road, mm)
        t = np.asarray(t, dtype=float)
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.ndim != 2 or q.shape[1] != mm.model.nq:
            raise InputError(f"q must have {mm.model.nq} columns (the model's 3 + n "
                             f"coordinates, {mm!r}), got shape {q.shape}")
        p = mm.params
        n = len(q)
        Z = wheel_heights(None, road, p, q) if wheel_z is None else np.asarray(wheel_z, float)
        Xw = wheel_positions(p, q[:, 0])
        geometry = visual_geometry(mm)
        gmodel = geometry.gmodel
        gdata = gmodel.createData()
        data = mm.model.createData()
        names = getattr(mm, "urdf_names", None) or {}
        axles = {names.get(role, role): w for role, w in WHEEL_AXLES.items()}
        visuals = tuple(_visual(g, mm.model, axles) for g in gmodel.geometryObjects)
        G = len(visuals)
        pos = np.zeros((n, G, 3))
        rot = np.zeros((n, G, 3, 3))
        wxyz = np.zeros((n, G, 4))
        hubs = np.array([WHEEL_RADIUS, WHEEL_RADIUS])
        for v in reversed(visuals):  # each wheel's first visual gives its hub height
            if v.wheel is not None:
                hubs[v.wheel] = v.bottom
        frames = {"end_effector": mm.frame_id("end_effector"),
                  "rear_axle": mm.frame_id("rear_axle"), "front_axle": mm.frame_id("front_axle")}
        joints = {f"joint{i}": mm.joint_id(f"theta{i}") for i in range(1, mm.model.nq - 2)}
        points = {k: np.zeros((n, 2)) for k in (*POINTS, *joints)}
        for i in range(n):
            pin.forwardKinematics(mm.model, data, q[i])
            pin.updateFramePlacements(mm.model, data)
            pin.updateGeometryPlacements(mm.model, data, gmodel, gdata)
            for k, v in enumerate(visuals):
                M = gdata.oMg[k]
                pos[i, k] = M.translation
                rot[i, k] = M.rotation
                qu = pin.Quaternion(M.rotation)
                wxyz[i, k] = (qu.w, qu.x, qu.y, qu.z)
            for name, fid in frames.items():
                points[name][i] = data.oMf[fid].translation[:2]
            for name, jid in joints.items():
                points[name][i] = data.oMi[jid].translation[:2]
        for k, v in enumerate(visuals):  # the wheels sit on their (drawn) road heights
            if v.wheel is not None:
                pos[:, k, 0] = Xw[:, v.wheel]
                pos[:, k, 1] = Z[:, v.wheel] - GROUND_OFFSET + v.bottom
        start = np.stack([Xw, Z - GROUND_OFFSET + hubs], axis=2)  # (N, 2 wheels, XY)
        end = np.stack([points["rear_axle"], points["front_axle"]], axis=1)
        return cls(params=p, t=t, q=q, visuals=visuals, positions=pos, rotations=rot, wxyz=wxyz,
                   wheel_x=Xw, wheel_z=Z, hubs=hubs, spring_start=start, spring_end=end,
                   points=points, road=road, line=line,
                   desired=None if desired is None else np.asarray(desired, dtype=float),
                   status=status, message=message, notes=geometry.notes)

    # -- what the viewers read ---------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """The vehicle's position x (N,) [m]."""
        return self.q[:, 0]

    @property
    def ee(self) -> np.ndarray:
        """The end effector's path (N, 2) [m] (the trace)."""
        return self.points["end_effector"]

    def homogeneous(self, i: int) -> np.ndarray:
        """The visuals' placements at sample ``i`` as 4x4 transforms (G, 4, 4).

        Args:
            i: the sample index.
        """
        T = np.zeros((len(self.visuals), 4, 4))
        T[:, :3, :3] = self.rotations[i]
        T[:, :3, 3] = self.positions[i]
        T[:, 3, 3] = 1.0
        return T

    def spring_poses(self):
        """(position (N, 2, 3) [m], wxyz (N, 2, 4), scale (N, 2, 3) [-]) mapping the unit
        segment (0, 0)-(0, 1) along +Y onto each spring (rear, front), at depth Z_SPRING."""
        d = self.spring_end - self.spring_start
        length = np.maximum(np.hypot(d[..., 0], d[..., 1]), 1e-3)
        phi = _rotation_angle(d)
        n = len(self.t)
        position = np.concatenate([self.spring_start, np.full((n, 2, 1), Z_SPRING)], axis=2)
        wxyz = np.zeros((n, 2, 4))
        wxyz[..., 0], wxyz[..., 3] = np.cos(phi / 2), np.sin(phi / 2)
        scale = np.ones((n, 2, 3))
        scale[..., 1] = length
        return position, wxyz, scale

    def road_polyline(self, X0: float, X1: float) -> np.ndarray:
        """The drawn road (M, 2) [m] from X0 to X1: (X, U(X) - GROUND_OFFSET), in steps of
        0.02 m or a 48th of the road's wavelength, whichever is shorter.

        Args:
            X0: the first X [m].
            X1: the end of the range [m] (excluded).
        """
        X = np.arange(X0, X1, min(0.02, getattr(self.road, "wavelength", 1.0) / 48.0))
        return np.column_stack([X, np.asarray(self.road.height(X), dtype=float)
                                - GROUND_OFFSET])

    def target_line(self, X0: float, X1: float) -> np.ndarray | None:
        """The target line's ends (2, 2) [m] at X0 and X1 (the task's infinite line), else
        the desired samples (N, 2) [m], else None.

        Args:
            X0: the first end's X [m].
            X1: the second end's X [m].
        """
        if self.line is not None:
            Xd = np.array([X0, X1], dtype=float)
            return np.column_stack([Xd, self.line[0] * Xd + self.line[1]])
        return self.desired

    def trace_bounds(self, chunks: int) -> np.ndarray:
        """Sample indices that cut the trace into at most ``chunks`` pieces (first 0, last
        N - 1); piece c runs from bounds[c] to bounds[c + 1] and is shown once the end
        effector has passed its end.

        Args:
            chunks: the largest number of pieces.
        """
        return np.unique(np.linspace(0, len(self.t) - 1, chunks + 1).astype(int))
