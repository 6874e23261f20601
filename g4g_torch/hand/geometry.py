"""What the checks, the point-set fitter and the envelope measure share: a MuJoCo geom's surface
as a triangle mesh, a point's distance to the surface of a union of such meshes, and evenly
spread directions on the sphere."""
from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

import mujoco
import numpy as np
import trimesh

__all__ = ["geom_mesh", "union_surface_distance", "fibonacci_sphere"]


def geom_mesh(m: mujoco.MjModel, g: int) -> Optional[trimesh.Trimesh]:
    """A geom's surface as a trimesh in the geom frame (None for planes and heightfields)."""
    t, s = int(m.geom_type[g]), m.geom_size[g]
    G = mujoco.mjtGeom
    if t == G.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=3, radius=s[0])
    if t == G.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * s[1], radius=s[0], count=[24, 24])
    if t == G.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=s[0], height=2 * s[1], sections=32)
    if t == G.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * s[:3])
    if t == G.mjGEOM_ELLIPSOID:
        e = trimesh.creation.icosphere(subdivisions=3)
        e.apply_scale(s[:3])
        return e
    if t == G.mjGEOM_MESH:
        mid = int(m.geom_dataid[g])
        va, vn = int(m.mesh_vertadr[mid]), int(m.mesh_vertnum[mid])
        fa, fn = int(m.mesh_faceadr[mid]), int(m.mesh_facenum[mid])
        return trimesh.Trimesh(m.mesh_vert[va:va + vn].copy(), m.mesh_face[fa:fa + fn].copy(), process=False)
    return None


def union_surface_distance(meshes: Sequence[trimesh.Trimesh], p) -> Tuple[float, bool]:
    """Distance of the point ``p`` (3,) to the surface of the union of ``meshes``, and whether it
    lies inside the union.

    Outside every mesh: the distance to the nearest surface. Inside: the depth in the mesh that
    holds the point deepest (a lower bound of the distance to the union's surface, exact where
    that surface is this mesh's), since a face of one geom that lies inside another is no surface
    of the union. Meshes that are not watertight count as surfaces only. ``inf`` without meshes.
    """
    q = np.asarray(p, dtype=np.float64).reshape(1, 3)
    nearest, deepest, inside = float("inf"), 0.0, False
    for tm in meshes:
        _, dist, _ = trimesh.proximity.closest_point(tm, q)
        d = float(dist[0])
        nearest = min(nearest, d)
        if getattr(tm, "is_watertight", False):
            try:
                if bool(tm.contains(q)[0]):
                    inside, deepest = True, max(deepest, d)
            except Exception:  # pragma: no cover - ray queries unavailable
                pass
    return (deepest if inside else nearest), inside


def fibonacci_sphere(n: int) -> np.ndarray:
    """(n, 3) unit vectors spread evenly over the sphere (a Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    phi = math.pi * (1 + 5 ** 0.5) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)
