"""The URDF's visual geometry on the design page: one viser node per
:class:`pinmm.viz.Visual` of a scene track (box, cylinder, sphere or mesh, in its URDF
colour), named ``/pinmm/robot/<geometry name>`` like the meshcat viewer's nodes."""

from __future__ import annotations

import numpy as np

__all__ = ["MATERIAL", "rgb255", "mesh_arrays", "add_visuals"]

#: viser keyword arguments of every mesh of the view: one material kind (standard, smooth,
#: double-sided), so that the browser compiles one shader program for all of them (a
#: software-rendered page compiles each kind for a long time before its first frame), and no
#: shadows.
MATERIAL = {"material": "standard", "flat_shading": False, "side": "double",
            "cast_shadow": False, "receive_shadow": False}


def rgb255(rgb) -> tuple[int, int, int]:
    """A colour (r, g, b) in [0, 1] as integers in 0..255.

    Args:
        rgb: the colour's components (at least three) in [0, 1].
    """
    return tuple(int(round(255 * c)) for c in rgb[:3])


def mesh_arrays(size):
    """(vertices (n, 3) [m], faces (m, 3)) of a mesh visual's ``size`` (mesh file, scale
    (3,) [-]), read with trimesh; None when the file cannot be read (the visual is then left
    out of the view).

    Args:
        size: the ``size`` of a :class:`pinmm.viz.Visual` of kind "mesh".
    """
    path, scale = size
    try:
        import trimesh
        tm = trimesh.load(path, force="mesh")
    except (ImportError, OSError, ValueError):
        return None
    tm.apply_scale(np.asarray(scale, dtype=float))
    return np.asarray(tm.vertices), np.asarray(tm.faces)


def add_visuals(scene, track) -> dict:
    """Add a node for each visual of ``track`` to the viser scene API ``scene``; returns
    {geometry name: node handle} (a mesh that cannot be read is left out).

    Args:
        scene: viser's scene API (a client's or the server's).
        track: the :class:`pinmm.viz.SceneTrack` whose visuals are drawn.
    """
    nodes = {}
    for v in track.visuals:
        node = f"/pinmm/robot/{v.name}"
        col = rgb255(v.rgb)
        if v.kind == "box":
            h = scene.add_box(node, color=col, dimensions=v.size, **MATERIAL)
        elif v.kind == "cylinder":
            h = scene.add_cylinder(node, radius=v.size[0], height=v.size[1], color=col,
                                   **MATERIAL)
        elif v.kind == "sphere":
            h = scene.add_icosphere(node, radius=v.size, color=col, **MATERIAL)
        else:
            arrays = mesh_arrays(v.size)
            if arrays is None:
                continue
            h = scene.add_mesh_simple(node, vertices=arrays[0], faces=arrays[1], color=col,
                                      **MATERIAL)
        nodes[v.name] = h
    return nodes
