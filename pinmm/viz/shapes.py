"""Flat triangle meshes pinmm draws besides the URDF visuals: ribbons along polylines (road
surface, end-effector path, dashed desired line) and the zig-zag of a spring-damper.

All coordinates are in the XY plane of {S} [m], at a constant depth z [m] (Z of {S}, towards
the camera)."""

from __future__ import annotations

import numpy as np

from ._meshcat import hex_color

__all__ = ["polyline_ribbon", "merge", "dashed_ribbon", "ground_fill", "mesh",
           "spring_polyline"]


def polyline_ribbon(points: np.ndarray, width: float, z: float):
    """Vertices (n, 3) and faces (m, 3) of a flat strip of ``width`` [m] along a polyline
    ``points`` (k, 2) [m] at depth ``z`` [m]."""
    P = np.asarray(points, dtype=float)
    keep = np.ones(len(P), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(P, axis=0), axis=1) > 1e-12
    P = P[keep]
    if len(P) < 2:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32)
    T = np.gradient(P, axis=0)
    T /= np.maximum(np.linalg.norm(T, axis=1, keepdims=True), 1e-15)
    Nrm = np.column_stack([-T[:, 1], T[:, 0]]) * (0.5 * width)
    left, right = P + Nrm, P - Nrm
    V = np.empty((2 * len(P), 3))
    V[0::2, :2], V[1::2, :2], V[:, 2] = left, right, z
    i = np.arange(len(P) - 1) * 2
    F = np.concatenate([np.column_stack([i, i + 1, i + 2]), np.column_stack([i + 1, i + 3, i + 2])])
    return V, F.astype(np.uint32)


def ground_fill(line: np.ndarray, bottom: float, z: float):
    """Vertices (2k, 3) and faces of the band between a polyline ``line`` (k, 2) [m] (the
    drawn road) and the level Y = ``bottom`` [m] below it, at depth ``z`` [m]."""
    line = np.asarray(line, dtype=float)
    V = np.empty((2 * len(line), 3))
    V[0::2, :2], V[1::2, 0], V[1::2, 1], V[:, 2] = line, line[:, 0], bottom, z
    i = np.arange(len(line) - 1) * 2
    F = np.concatenate([np.column_stack([i, i + 1, i + 2]),
                        np.column_stack([i + 1, i + 3, i + 2])]).astype(np.uint32)
    return V, F


def merge(parts):
    """One mesh (V, F) of several.

    Args:
        parts: iterable of meshes (V (n, 3) [m], F (m, 3) vertex indices); empty ones are
            skipped.
    """
    Vs, Fs, n = [], [], 0
    for V, F in parts:
        if len(V):
            Vs.append(V)
            Fs.append(F + n)
            n += len(V)
    if not Vs:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32)
    return np.vstack(Vs), np.vstack(Fs).astype(np.uint32)


def dashed_ribbon(points: np.ndarray, width: float, z: float, dash: float, gap: float):
    """A dashed strip along a polyline: dashes of ``dash`` [m] separated by ``gap`` [m].

    Args:
        points: the polyline (k, 2) [m] in the XY plane of {S}.
        width: the strip's width [m].
        z: the strip's constant depth [m] (Z of {S}).
        dash: the length of each dash along the polyline [m].
        gap: the length of each gap between dashes [m].

    Returns:
        The mesh (V (n, 3) [m], F (m, 3)) of all the dashes, as :func:`merge` gives it.
    """
    P = np.asarray(points, dtype=float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    parts = []
    s0 = 0.0
    while s0 < s[-1]:
        s1 = min(s0 + dash, s[-1])
        inner = (s > s0) & (s < s1)
        ss = np.concatenate([[s0], s[inner], [s1]])
        seg = np.column_stack([np.interp(ss, s, P[:, 0]), np.interp(ss, s, P[:, 1])])
        parts.append(polyline_ribbon(seg, width, z))
        s0 = s1 + gap
    return merge(parts)


def mesh(V, F, rgb, opacity: float = 1.0, lambert: bool = False):
    """meshcat (geometry, material) of the mesh (V, F) in colour ``rgb`` (components in [0, 1]),
    visible from both sides.

    Args:
        V: the vertices (n, 3) [m].
        F: the faces (m, 3), indices into ``V``.
        rgb: the colour, three components in [0, 1].
        opacity: in [0, 1] (default 1.0: opaque; below 1 the material is transparent).
        lambert: a shaded Lambert material instead of an unlit basic one (default False).
    """
    import meshcat.geometry as mg
    geom = mg.TriangularMeshGeometry(np.asarray(V, dtype=np.float32), F)
    kw = dict(color=hex_color(rgb), side=2)  # THREE.DoubleSide
    if opacity < 1.0:
        kw.update(transparent=True, opacity=opacity)
    mat = mg.MeshLambertMaterial(**kw) if lambert else mg.MeshBasicMaterial(**kw)
    return geom, mat


def spring_polyline(n_coils: int = 6, amp: float = 0.045, lead: float = 0.12) -> np.ndarray:
    """Unit zig-zag along +Y from (0, 0) to (0, 1), ``amp`` [m] to each side (scaled along Y to
    the spring's length in each frame).

    Args:
        n_coils: the number of coils (each a zig and a zag; default 6).
        amp: the zig-zag's half width, X to each side of the axis [m] (not scaled; default
            0.045).
        lead: the straight end at each side, as a fraction of the unit length [-] (default
            0.12); the zig-zag spans Y in [lead, 1 - lead].

    Returns:
        The polyline (2 n_coils + 3, 2).
    """
    ys = np.linspace(lead, 1.0 - lead, 2 * n_coils + 1)
    xs = np.zeros_like(ys)
    xs[1:-1] = amp * np.where(np.arange(1, len(ys) - 1) % 2 == 1, 1.0, -1.0)
    return np.vstack([[0.0, 0.0], np.column_stack([xs, ys]), [0.0, 1.0]])
