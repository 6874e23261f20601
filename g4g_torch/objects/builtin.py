"""The built-in objects, generated in code (trimesh primitives and hand-made shapes)."""
from __future__ import annotations

import functools

import numpy as np
import trimesh


__all__ = ["BUILTIN_OBJECTS", "builtin_names", "builtin_geometry"]




def _centred(mesh: trimesh.Trimesh, pieces: list[trimesh.Trimesh]):
    """Translate mesh and pieces so the bounding-box centre is the origin."""
    shift = -0.5 * (mesh.bounds[0] + mesh.bounds[1])
    mesh.apply_translation(shift)
    for p in pieces:
        p.apply_translation(shift)
    return mesh, pieces


def _convex(mesh: trimesh.Trimesh):
    return _centred(mesh, [mesh.copy()])


def _box(extents) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents)


def _box_between(lo, hi) -> trimesh.Trimesh:
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    return trimesh.creation.box(extents=hi - lo, transform=trimesh.transformations.translation_matrix((lo + hi) / 2))


def _build_cube_small():
    return _convex(_box([0.04, 0.04, 0.04]))


def _build_cube_large():
    return _convex(_box([0.07, 0.07, 0.07]))


def _build_box_cereal():
    return _convex(_box([0.12, 0.05, 0.18]))


def _build_box_flat():
    # phone / paperback-like slab
    return _convex(_box([0.15, 0.075, 0.015]))


def _build_cylinder_can():
    return _convex(trimesh.creation.cylinder(radius=0.033, height=0.12, sections=64))


def _build_cylinder_thin():
    return _convex(trimesh.creation.cylinder(radius=0.01, height=0.14, sections=48))


def _build_sphere():
    return _convex(trimesh.creation.icosphere(subdivisions=4, radius=0.033))


def _build_capsule():
    # 12 cm long, 4 cm diameter (4 + 8 cm between hemisphere centres)
    return _convex(trimesh.creation.capsule(height=0.08, radius=0.02, count=[48, 48]))


TORUS_MAJOR = 0.04
TORUS_MINOR = 0.015
TORUS_SECTORS = 12


def _build_torus():
    R, r = TORUS_MAJOR, TORUS_MINOR
    mesh = trimesh.creation.torus(R, r, major_sections=96, minor_sections=48)
    # convex pieces: hull of the tube's points over each angular sector
    v = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    pieces = []
    for k in range(TORUS_SECTORS):
        u = np.linspace(2 * np.pi * k / TORUS_SECTORS, 2 * np.pi * (k + 1) / TORUS_SECTORS, 9)
        uu, vv = np.meshgrid(u, v, indexing="ij")
        rho = R + r * np.cos(vv)
        pts = np.stack([rho * np.cos(uu), rho * np.sin(uu), r * np.sin(vv)], axis=-1).reshape(-1, 3)
        pieces.append(trimesh.convex.convex_hull(pts))
    return _centred(mesh, pieces)


def _build_cone():
    return _convex(trimesh.creation.cone(radius=0.035, height=0.09, sections=64))


# bottle profile (radius, z) in m: body, shoulder (concave r(z) -> convex solid), neck
_BOTTLE_BODY = [
    (0.0, 0.0),
    (0.032, 0.0),
    (0.035, 0.003),
    (0.035, 0.14),
    (0.030, 0.16),
    (0.020, 0.175),
    (0.0135, 0.1845),
]
_BOTTLE_TOP = 0.22


def _build_bottle():
    sections = 64
    neck_r, neck_z = _BOTTLE_BODY[-1]
    full = np.array(_BOTTLE_BODY + [(neck_r, _BOTTLE_TOP), (0.0, _BOTTLE_TOP)])
    mesh = trimesh.creation.revolve(full, sections=sections)
    body = trimesh.creation.revolve(np.array(_BOTTLE_BODY + [(0.0, neck_z)]), sections=sections)
    neck = trimesh.creation.revolve(
        np.array([(0.0, neck_z), (neck_r, neck_z), (neck_r, _BOTTLE_TOP), (0.0, _BOTTLE_TOP)]),
        sections=sections,
    )
    return _centred(mesh, [body, neck])


def _build_mug():
    # solid cylindrical body (no cavity) plus a C-shaped handle on +x made of
    # three boxes that share faces with each other but do not overlap; the
    # handle touches the body only along the line x = r (tessellated cylinder lies
    # inside x <= r), so the pieces' volumes add up to the volume.
    r, h = 0.04, 0.10
    body = trimesh.creation.cylinder(radius=r, height=h, sections=64)
    x0, x1, x2 = r, 0.065, 0.075  # handle: attach, inner, outer x
    za, zb = 0.03, 0.04  # inner / outer half-height of the handle
    w = 0.012  # handle thickness along y
    bars = [
        _box_between([x0, -w / 2, -zb], [x2, w / 2, -za]),  # bottom bar
        _box_between([x1, -w / 2, -za], [x2, w / 2, za]),  # upright
        _box_between([x0, -w / 2, za], [x2, w / 2, zb]),  # top bar
    ]
    # the handle's surface as one closed C-shaped prism (no internal faces)
    c2d = np.array(
        [
            (x0, -zb), (x2, -zb), (x2, -za), (x1, -za), (x0, -za),
            (x1, za), (x2, za), (x2, zb), (x0, zb), (x0, za),
        ]
    )
    tri = np.array([(0, 1, 2), (0, 2, 3), (0, 3, 4), (3, 2, 6), (3, 6, 5), (5, 6, 7), (5, 7, 8), (5, 8, 9)])
    # extrude along local z, then map local (X, Y, Z) -> world (X, -Z, Y) (a rotation)
    rot = np.eye(4)
    rot[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    handle = trimesh.creation.extrude_triangulation(c2d, tri, height=w)
    handle.apply_transform(rot)
    handle.apply_translation([0.0, w / 2, 0.0])
    if handle.volume < 0:  # pragma: no cover - winding depends on trimesh version
        handle.invert()
    mesh = trimesh.util.concatenate([body, handle])
    return _centred(mesh, [body.copy()] + bars)


def _build_ellipsoid():
    # egg / small-melon-like: semi-axes 4.5 x 3.5 x 3 cm
    m = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    m.apply_scale(ELLIPSOID_SEMI_AXES)
    return _convex(m)


ELLIPSOID_SEMI_AXES = (0.045, 0.035, 0.03)


def _build_plate():
    # saucer-like disc, 14 cm diameter, 1.2 cm thick
    return _convex(trimesh.creation.cylinder(radius=0.07, height=0.012, sections=64))


def _build_pyramid():
    # square pyramid, 6 cm base, 6 cm tall
    a, hgt = 0.03, 0.06
    pts = np.array([(-a, -a, 0), (a, -a, 0), (a, a, 0), (-a, a, 0), (0, 0, hgt)], dtype=float)
    return _convex(trimesh.convex.convex_hull(pts))


_BUILDERS = {
    "cube_small": _build_cube_small,
    "cube_large": _build_cube_large,
    "box_cereal": _build_box_cereal,
    "box_flat": _build_box_flat,
    "cylinder_can": _build_cylinder_can,
    "cylinder_thin": _build_cylinder_thin,
    "sphere": _build_sphere,
    "capsule": _build_capsule,
    "torus": _build_torus,
    "cone": _build_cone,
    "bottle": _build_bottle,
    "mug": _build_mug,
    "ellipsoid": _build_ellipsoid,
    "plate": _build_plate,
    "pyramid": _build_pyramid,
}

#: names of the built-in objects, in order
BUILTIN_OBJECTS: tuple[str, ...] = tuple(_BUILDERS)


@functools.lru_cache(maxsize=None)
def _builtin_geometry_cached(name: str):
    return _BUILDERS[name]()


def builtin_geometry(name: str):
    """(mesh, pieces) of a built-in; cached, returned as copies."""
    mesh, pieces = _builtin_geometry_cached(name)
    return mesh.copy(), [p.copy() for p in pieces]


def builtin_names() -> list[str]:
    """Names of the built-in objects, in order."""
    return list(BUILTIN_OBJECTS)


