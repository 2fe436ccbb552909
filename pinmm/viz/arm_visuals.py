"""The visual geometry both viewers draw for a model: the URDF's visuals as Pinocchio geometry
objects, and, for a real arm from a URDF (:class:`pinmm.Arm`), simple shapes where its visuals
do not load, each with a message.

For pinmm's own model (or a ``urdf=`` model) this is Pinocchio's geometry model of the URDF,
unchanged. For a URDF arm the mounted URDF (:func:`pinmm.system.arm.mounted_urdf`, mesh paths
made absolute) is read first: a ``<mesh>`` visual is kept when its file exists, its format is
one meshcat's viewer loads (:data:`MESH_FORMATS`) and trimesh reads triangles from it
(yourdfpy's mesh loader); otherwise it is left out with a message naming the link and the
reason (the file is missing, a ``package://`` folder is not found, the format, the reader's
error). Pinocchio then builds the geometry from the kept visuals (``buildGeomFromUrdfString``
on the mounted, locked model: a locked joint's links sit at its locked angle, as Pinocchio's
reduced model places them).

Each rigid body of the arm (the links fixed to the arm's root, then those moved by each
active joint, the locked ones included) that has no visual left, or lost one, gets a
cylinder :data:`FALLBACK_RADIUS` [m] thick between the chain's joints: from the arm base
(c, e) to joint 1, from joint k to joint k + 1, from the last joint to the end effector (a
sphere when the two points coincide). It is a Pinocchio geometry object on that body, named
``<first link>_fallback``, so that Pinocchio places it like any other visual.
"""

from __future__ import annotations

import functools
import os
import warnings
import weakref
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..errors import ViewerError

__all__ = ["ArmGeometry", "ArmVisualWarning", "visual_geometry", "mesh_problem",
           "MESH_FORMATS", "FALLBACK_RADIUS", "FALLBACK_SUFFIX"]

#: The mesh formats meshcat's viewer loads (Pinocchio's meshcat loader passes them on as files).
MESH_FORMATS = (".dae", ".obj", ".stl")
#: The radius of a simple cylinder drawn for an arm body whose visuals do not load [m].
FALLBACK_RADIUS = 0.025
#: The name of a body's simple shape: ``<first link of the body>`` + this.
FALLBACK_SUFFIX = "_fallback"
#: Colours of the simple shapes [r, g, b] in [0, 1]: the arm's root, then joint 1, 2, 3.
_FALLBACK_RGB = ((0.35, 0.35, 0.40), (0.90, 0.55, 0.10), (0.20, 0.70, 0.30),
                 (0.55, 0.35, 0.75))


class ArmVisualWarning(UserWarning):
    """A URDF arm's visual that the viewers cannot load: drawn as a simple shape instead (the
    message names the link and the reason)."""


@dataclass(frozen=True)
class ArmGeometry:
    """The visual geometry of a model.

    Attributes:
        gmodel: the Pinocchio ``GeometryModel`` (VISUAL) of the model, simple shapes included.
        urdf_text: the URDF text it was built from (the model's, less the visuals left out).
        notes: one message per visual left out or body drawn as a simple shape (empty for a
            model whose visuals all load).
        fallbacks: the names of the simple shapes' geometry objects.
    """

    gmodel: object
    urdf_text: str
    notes: tuple = ()
    fallbacks: tuple = ()


@functools.lru_cache(maxsize=256)
def _read_problem(path: str, mtime: float, size: int) -> str | None:
    try:
        import trimesh
        if path.lower().endswith(".dae"):
            import collada  # noqa: F401  (pycollada: trimesh's COLLADA reader)
    except ImportError:  # pragma: no cover - without a reader, the browser's is the check
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tm = trimesh.load(path, force="mesh")
    except Exception as exc:  # noqa: BLE001 - any reader error is the reason given
        return f"mesh file {path!r} could not be read ({type(exc).__name__}: {exc})"
    if not len(getattr(tm, "faces", ())):
        return f"mesh file {path!r} has no triangles"
    return None


def mesh_problem(filename: str, folder: str | None = None) -> str | None:
    """Why the mesh file ``filename`` does not load in the viewers, or None when it does.

    Args:
        filename: a ``<mesh filename>`` of the mounted URDF (an absolute path when pinmm found
            the file, else as the arm's URDF gives it).
        folder: the arm URDF's folder, where a relative ``filename`` was looked for (for the
            message).
    """
    if filename.startswith("package://"):
        pkg = filename[len("package://"):].partition("/")[0]
        return (f"mesh file {filename!r} not found (no folder {pkg!r} above the URDF holds "
                "it)")
    if "://" in filename:
        return f"mesh file {filename!r} is not a local file"
    if not os.path.isfile(filename):
        where = (f" (looked for in {folder})" if folder and not os.path.isabs(filename)
                 else "")
        return f"mesh file {filename!r} not found{where}"
    ext = os.path.splitext(filename)[1].lower()
    if ext not in MESH_FORMATS:
        return (f"mesh format {ext or '(none)'!r} of {filename!r} is not one the viewers load "
                f"({', '.join(MESH_FORMATS)})")
    st = os.stat(filename)
    return _read_problem(os.path.abspath(filename), st.st_mtime, st.st_size)


#: visual_geometry's answer per model object (a UR5's meshes take Pinocchio ~0.4 s to load).
_KEPT: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def visual_geometry(mm, warn: bool = False) -> ArmGeometry:
    """The visual geometry of the :class:`pinmm.MobileManipulator` ``mm`` (see the module),
    computed once per model object (do not change the returned geometry model).

    Args:
        mm: the model; with ``mm.arm`` None, Pinocchio's geometry of ``mm.urdf_text`` as it is.
        warn: also issue each note as an :class:`ArmVisualWarning` (default False).

    Raises:
        ViewerError: Pinocchio cannot build the geometry of the kept visuals.
    """
    kept = _KEPT.get(mm)
    if kept is None:
        kept = _KEPT[mm] = _build(mm)
    if warn:
        for note in kept.notes:
            warnings.warn(note, ArmVisualWarning, stacklevel=2)
    return kept


def _build(mm) -> ArmGeometry:
    import pinocchio as pin
    arm = getattr(mm, "arm", None)
    if arm is None:
        return ArmGeometry(pin.buildGeomFromUrdfString(mm.model, mm.urdf_text, pin.VISUAL),
                           mm.urdf_text)
    root = ET.fromstring(mm.urdf_text.split("\n", 1)[1] if mm.urdf_text.startswith("<?xml")
                         else mm.urdf_text)
    arm_links = {el.get("name") for el in ET.fromstring(arm.text.encode("utf-8"))
                 .findall("link")}
    folder = os.path.dirname(os.path.abspath(arm.source))
    failed: dict[str, list[str]] = {}  # link -> reasons
    has_visual = set()
    for link in root.findall("link"):
        name = link.get("name")
        for vis in list(link.findall("visual")):
            mesh = vis.find("geometry/mesh")
            why = None if mesh is None else mesh_problem(mesh.get("filename", ""), folder)
            if why is None:
                has_visual.add(name)
            else:
                failed.setdefault(name, []).append(why)
                link.remove(vis)
    text = ET.tostring(root, encoding="unicode")
    try:
        gmodel = pin.buildGeomFromUrdfString(mm.model, text, pin.VISUAL)
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(f"{arm.source}: Pinocchio could not build the arm's visuals: "
                          f"{exc}") from exc
    notes, fallbacks = [], []
    for k, (links, start, end, points) in enumerate(_bodies(mm, arm, arm_links)):
        lost = [link for link in links if link in failed]
        if not lost and any(link in has_visual for link in links):
            continue
        shape = (f"drawn as a simple cylinder from {start} to {end}" if
                 np.linalg.norm(points[1] - points[0]) > 1e-9
                 else f"drawn as a simple sphere at {start}")
        for link in lost:
            for why in failed[link]:
                notes.append(f"arm link {link!r}: {why}; {shape}")
        if not lost:
            notes.append(f"arm link{'s' if len(links) > 1 else ''} "
                         f"{', '.join(repr(n) for n in links)}: no visual in the URDF; {shape}")
        name = links[0] + FALLBACK_SUFFIX
        gmodel.addGeometryObject(_fallback(mm.model, name, links[0], points,
                                           _FALLBACK_RGB[min(k, len(_FALLBACK_RGB) - 1)]))
        fallbacks.append(name)
    return ArmGeometry(gmodel, text, tuple(notes), tuple(fallbacks))


def _bodies(mm, arm, arm_links):
    """Per rigid body of the arm, root first: (its URDF links, the names of the segment's ends,
    the two ends (2, 3) [m] in the body's joint frame)."""
    import pinocchio as pin
    model = mm.model
    jids = [model.getJointId(j) for j in arm.joints]
    root_jid = model.parents[jids[0]]
    by_joint: dict[int, list[str]] = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.name in arm_links:
            by_joint.setdefault(int(f.parentJoint), []).append(f.name)
    p = mm.params
    mount = np.array([p.c, p.e, 0.0])
    ee = model.frames[mm.frame_id("end_effector")]
    out = [(by_joint.get(root_jid, []), "the arm base (c, e)", f"joint {arm.joints[0]!r}",
            np.array([mount, model.jointPlacements[jids[0]].translation]))]
    for i, jid in enumerate(jids):
        if i + 1 < len(jids):
            end = model.jointPlacements[jids[i + 1]].translation
            name = f"joint {arm.joints[i + 1]!r}"
        else:
            end, name = ee.placement.translation, f"the end effector {arm.end_effector!r}"
        out.append((by_joint.get(jid, []), f"joint {arm.joints[i]!r}", name,
                    np.array([np.zeros(3), end])))
    return [b for b in out if b[0]]


def _fallback(model, name: str, link: str, points, rgb):
    """A cylinder (axis Z) from points[0] to points[1] [m] in the link's joint frame (a sphere
    when they coincide), as a Pinocchio geometry object on the link's body frame."""
    import coal
    import pinocchio as pin
    fid = model.getFrameId(link, pin.FrameType.BODY)
    frame = model.frames[fid]
    a, b = np.asarray(points[0], float), np.asarray(points[1], float)
    d = b - a
    length = float(np.linalg.norm(d))
    if length > 1e-9:
        R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), d / length).matrix()
        geom = coal.Cylinder(FALLBACK_RADIUS, length)
    else:
        R, geom = np.eye(3), coal.Sphere(1.5 * FALLBACK_RADIUS)
    # a geometry object's placement is relative to its parent joint (oMg = oMi placement)
    obj = pin.GeometryObject(name, int(frame.parentJoint), int(fid), pin.SE3(R, 0.5 * (a + b)),
                             geom)
    obj.meshColor = np.array([*rgb, 1.0])
    return obj
