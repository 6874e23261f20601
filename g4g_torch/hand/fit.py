"""Fit the paper's point set to a hand model: ``g4g robots fit MODEL --out DIR/config.yaml``.

From an MJCF or URDF file alone this derives a complete ``config.yaml`` (schema:
``robots/README.md``):

- MJCF capsules and spheres covered exactly (spheres along each capsule's segment and
  ellipsoids between them, 1.2 mm outside it), boxes between capsules left to the capsules or
  covered by capsule strips; for meshes, link ellipsoids that enclose each link's collision
  geometry, split into several where one would bulge far beyond the geometry (a flat palm, say);
- joint spheres at the hinges and a sphere in every fingertip, sized to the local thickness;
- fingertip contact points (fingertips are the leaves of the kinematic tree) just inside the
  pad, the inner side of the distal link towards which the finger curls, with r' reaching
  :data:`CONTACT_REACH` beyond the pad, and a palm touch point :data:`PALM_DEPTH` below the
  palm face, nearest the fingertips among the places where its sphere reaches
  :data:`PALM_WINDOW` beyond the fitted primitives (distances to a body's surface are to the
  union of its geoms);
- self-collision exclusions for nearby links whose primitives overlap at rest;
- the palm frame, its approach axis (the palm normal, towards where the fingers curl), the
  palm point that initialisation sets in front of the object (the centre of the contacts'
  bounding box at the init angles, on the palm face, as the official code centres its hand);
- spread joints (per finger, the most distal hinge whose axis lies across the finger's last
  joint's; with the joints above the palm, held by the simulated controller) and initial
  joint angles: flexion joints a fifth of the way closed, a thumb's other across joints
  (opposition) where its pad faces the other fingertips best.

The result is written atomically with comments, validated with the config loader, and comes
with a list of what the user should look at. Geometry helpers here also serve
:mod:`g4g_torch.hand.checks` for URDF models, whose collision elements MuJoCo's kinematic
compile drops.
"""
from __future__ import annotations

import difflib
import logging
import math
import os
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

logger = logging.getLogger("g4g_torch")

__all__ = ["FitResult", "fit_hand", "body_collision_meshes", "fit_spheroid", "model_warnings",
           "CONTACT_REACH", "closest_names"]

#: how far a fitted contact sphere reaches beyond the pad surface (m): within 2 mm, with room
#: for the rounding of the written radius
CONTACT_REACH = 0.0018
#: margin added to enclosing primitives so that fresh surface samples stay covered (m)
MARGIN = 0.0006
#: an ellipsoid is split in two while it bulges more than this beyond the geometry (m)
BULGE_TOL = 0.005
#: palm touch point depth below the palm face (m)
PALM_DEPTH = 0.005
#: how far the palm touch point's sphere should reach beyond the fitted primitives (m)
PALM_WINDOW = 0.001
#: an MJCF capsule or sphere is covered exactly: spheres of its radius plus this margin along its
#: segment, ellipsoids between them (m), ...
ROUND_MARGIN = 0.0012
#: ... as few as leave the union at most this far inside the capsule's surface (m; 0: never)
ROUND_DIP = 0.0
#: how much the capsules of a body may grow to cover its other geoms (a box between them; m), and
#: the margin of the grown capsules' pieces
ROUND_MARGIN_MAX = 0.0024
ROUND_GROWN_MARGIN = 0.0005


def closest_names(name: str, names: Sequence[str], n: int = 3) -> str:
    """``" (closest: a, b)"`` from difflib, or an empty string."""
    near = difflib.get_close_matches(str(name), list(names), n=n, cutoff=0.4)
    return f" (closest: {', '.join(near)})" if near else ""


# ---------------------------------------------------------------------------------- geometry
def _quat_to_mat(q) -> np.ndarray:
    w, x, y, z = [float(v) for v in q]
    n = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _rpy_to_mat(r, p, y) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx



def _resolve_mesh(urdf: Path, filename: str) -> Optional[Path]:
    """A URDF mesh filename (relative, ``package://pkg/...`` or ``file://``) to a file."""
    f = filename
    for pre in ("file://",):
        if f.startswith(pre):
            f = f[len(pre):]
    if f.startswith("package://"):
        parts = f[len("package://"):].split("/")
        for k in range(len(parts)):
            for root in (urdf.parent, urdf.parent.parent):
                c = root.joinpath(*parts[k:])
                if c.is_file():
                    return c
        return None
    c = Path(f)
    if not c.is_absolute():
        c = urdf.parent / c
    return c if c.is_file() else None


def _urdf_collision_meshes(path: Path, links: Sequence[str]) -> Tuple[Dict[str, list], List[str]]:
    import trimesh

    out: Dict[str, list] = {}
    notes: List[str] = []
    root = ET.parse(path).getroot()
    for link in root.findall("link"):
        name = link.get("name")
        if name not in links:
            continue
        for col in link.findall("collision"):
            geo = col.find("geometry")
            if geo is None or len(geo) == 0:
                continue
            T = np.eye(4)
            org = col.find("origin")
            if org is not None:
                xyz = [float(v) for v in (org.get("xyz") or "0 0 0").split()]
                rpy = [float(v) for v in (org.get("rpy") or "0 0 0").split()]
                T[:3, :3] = _rpy_to_mat(*rpy)
                T[:3, 3] = xyz
            el = geo[0]
            tm = None
            if el.tag == "box":
                tm = trimesh.creation.box(extents=[float(v) for v in el.get("size").split()])
            elif el.tag == "sphere":
                tm = trimesh.creation.icosphere(subdivisions=3, radius=float(el.get("radius")))
            elif el.tag == "cylinder":
                tm = trimesh.creation.cylinder(radius=float(el.get("radius")), height=float(el.get("length")),
                                               sections=32)
            elif el.tag == "capsule":
                tm = trimesh.creation.capsule(height=float(el.get("length")), radius=float(el.get("radius")),
                                              count=[24, 24])
            elif el.tag == "mesh":
                mp = _resolve_mesh(path, el.get("filename", ""))
                if mp is None:
                    notes.append(f"link {name!r}: collision mesh {el.get('filename')!r} not found; skipped")
                    continue
                try:
                    loaded = trimesh.load(str(mp), force="mesh", process=False)
                except Exception as exc:  # unreadable format (.dae without pycollada, ...)
                    notes.append(f"link {name!r}: collision mesh {mp.name} could not be read ({exc}); skipped")
                    continue
                if loaded is None or len(getattr(loaded, "faces", [])) == 0:
                    notes.append(f"link {name!r}: collision mesh {mp.name} is empty; skipped")
                    continue
                tm = loaded
                sc = el.get("scale")
                if sc:
                    tm.apply_scale([float(v) for v in sc.split()])
            if tm is not None:
                tm.apply_transform(T)
                out.setdefault(name, []).append(tm)
    return out, notes


def body_collision_meshes(model_path, m, bodies: Sequence[str]) -> Tuple[Dict[str, list], List[str]]:
    """The collision surfaces of ``bodies``, each as a list of trimeshes in the body frame.

    MJCF: the colliding geoms (contype or conaffinity set) of the compiled model ``m``. URDF:
    the ``<collision>`` elements of the file (the kinematic compile drops them).

    Returns:
        (meshes by body, notes on skipped geometry).
    """
    import mujoco

    model_path = Path(model_path)
    if model_path.suffix.lower() == ".urdf":
        return _urdf_collision_meshes(model_path, bodies)
    out: Dict[str, list] = {}
    ids = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b): b for b in bodies}
    for g in range(m.ngeom):
        b = int(m.geom_bodyid[g])
        if b not in ids or not _colliding(m, g):
            continue
        tm = _body_frame_mesh(m, g)
        if tm is not None:
            out.setdefault(ids[b], []).append(tm)
    return out, []


def _colliding(m, g: int) -> bool:
    return bool(m.geom_contype[g] or m.geom_conaffinity[g])


def _body_frame_mesh(m, g: int):
    """Geom ``g``'s surface as a trimesh in its body's frame (None for planes and heightfields)."""
    from g4g_torch.hand.geometry import geom_mesh

    tm = geom_mesh(m, g)
    if tm is not None:
        T = np.eye(4)
        T[:3, :3] = _quat_to_mat(m.geom_quat[g])
        T[:3, 3] = m.geom_pos[g]
        tm.apply_transform(T)
    return tm


def _sample(meshes: list, n: int, seed: int) -> np.ndarray:
    import trimesh

    total = sum(float(t.area) for t in meshes) or 1.0
    pts = []
    for i, t in enumerate(meshes):
        k = max(16, int(round(n * float(t.area) / total)))
        p, _ = trimesh.sample.sample_surface(t, k, seed=seed + i)
        pts.append(np.asarray(p))
    return np.concatenate(pts, 0) if pts else np.zeros((0, 3))


# ---------------------------------------------------------------------------------- spheroids
@dataclass
class Spheroid:
    f0: np.ndarray  #: focus (body frame)
    f1: np.ndarray
    b: float  #: semi-minor radius
    bulge: float = 0.0  #: largest distance of its surface to the geometry (m)

    @property
    def c(self) -> float:
        return float(np.linalg.norm(self.f1 - self.f0) / 2)

    @property
    def A(self) -> float:
        return math.sqrt(self.b ** 2 + self.c ** 2)


#: a fitted ellipsoid may leave this fraction of its part's samples outside ...
OUTSIDE_FRACTION = 0.003
#: ... provided none of them is farther than this from it (m)
OUTSIDE_GAP = 0.0015


def _enclosing(P: np.ndarray, centre: np.ndarray, u: np.ndarray, margin: float,
               frac: float = OUTSIDE_FRACTION, gap: float = OUTSIDE_GAP, slim: bool = False) -> Spheroid:
    """Smallest-volume prolate spheroid with axis ``u`` through ``centre`` (shifted along u) that
    contains the points P, but for a fraction :data:`OUTSIDE_FRACTION` of them that lie within
    :data:`OUTSIDE_GAP` of it (the rims of a cylinder, which the joint spheres cover)."""
    x = (P - centre) @ u
    rho2 = np.maximum(((P - centre) ** 2).sum(1) - x ** 2, 0.0)
    h = float(np.abs(x).max()) if len(x) else 0.0
    best = None
    n = len(x)
    k_out = int(frac * n)
    for d in np.linspace(-0.15 * h, 0.15 * h, 7):
        xs = x - d
        for c in np.linspace(0.0, max(h, 1e-6), 24):
            s = np.sort(np.sqrt((xs + c) ** 2 + rho2) + np.sqrt((xs - c) ** 2 + rho2))
            smax = float(s[-1]) / 2
            lo_ = float(s[max(n - 1 - k_out, 0)]) / 2
            for A0 in np.linspace(lo_, smax, 8):
                A = A0 + margin
                b2 = A * A - c * c
                if b2 <= 0:
                    continue
                b = math.sqrt(b2)
                if (s[-1] / 2 - A) * A / b > gap:
                    continue
                vol = b if slim else A * b2
                if best is None or vol < best[0]:
                    best = (vol, d, c, b)
    if best is None:
        c = 0.0
        A = float(np.sqrt(x ** 2 + rho2).max()) + margin
        best = (0, 0.0, c, A)
    _, d, c, b = best
    mid = centre + d * u
    return Spheroid(mid - c * u, mid + c * u, b)


def _spheroid_surface(s: Spheroid, n: int = 240) -> np.ndarray:
    u = s.f1 - s.f0
    cn = np.linalg.norm(u)
    u = u / cn if cn > 1e-12 else np.array([1.0, 0, 0])
    a = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
    a /= np.linalg.norm(a)
    bvec = np.cross(u, a)
    k = int(math.sqrt(n))
    th, ph = np.meshgrid(np.linspace(0, math.pi, k), np.linspace(0, 2 * math.pi, k, endpoint=False))
    th, ph = th.ravel(), ph.ravel()
    mid = (s.f0 + s.f1) / 2
    return (mid + np.outer(s.A * np.cos(th), u) + np.outer(s.b * np.sin(th) * np.cos(ph), a)
            + np.outer(s.b * np.sin(th) * np.sin(ph), bvec))


def fit_spheroid(P: np.ndarray, margin: float = MARGIN, axis: Optional[np.ndarray] = None,
                 frac: float = OUTSIDE_FRACTION, gap: float = OUTSIDE_GAP, slim: bool = False) -> Spheroid:
    """The smallest prolate spheroid along P's principal axis (or ``axis``) enclosing P."""
    centre = P.mean(0)
    if axis is None:
        if len(P) >= 3:
            _, _, vt = np.linalg.svd(P - centre, full_matrices=False)
            axis = vt[0]
        else:
            axis = np.array([1.0, 0.0, 0.0])
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / (np.linalg.norm(axis) or 1.0)
    # centre the search on the middle of the extent along the axis, not the mean
    x = (P - centre) @ axis
    centre = centre + axis * (x.max() + x.min()) / 2
    return _enclosing(P, centre, axis, margin, frac, gap, slim)


def _inside(s: Spheroid, P: np.ndarray) -> np.ndarray:
    return np.linalg.norm(P - s.f0, axis=1) + np.linalg.norm(P - s.f1, axis=1) <= 2 * s.A


def _core_and_caps(P: np.ndarray, tree) -> Optional[List[Spheroid]]:
    """An elongated part as a slim spheroid plus a sphere over each end it leaves out."""
    core = fit_spheroid(P, frac=0.2, gap=1.0, slim=True)
    out = P[~_inside(core, P)]
    if len(out) == 0:
        return None
    u = (core.f1 - core.f0)
    if np.linalg.norm(u) < 1e-9:
        return None
    u = u / np.linalg.norm(u)
    mid = (core.f0 + core.f1) / 2
    x = (out - mid) @ u
    prims = [core]
    for grp in (out[x < 0], out[x >= 0]):
        if len(grp) == 0:
            continue
        lo_, hi_ = grp.min(0), grp.max(0)
        c = (lo_ + hi_) / 2
        # pull the centre onto the axis, then enclose the group
        c = mid + u * float((c - mid) @ u)
        r = float(np.linalg.norm(grp - c, axis=1).max()) + MARGIN
        prims.append(Spheroid(c.copy(), c.copy(), r))
    for p in prims:
        p.bulge = _bulge(p, tree)
    return prims


class _Geom:
    """Distances to a body's surface samples, zero for points inside its (watertight) meshes:
    the part of a primitive inside the solid does not bulge."""

    def __init__(self, points: np.ndarray, meshes: Sequence = ()):
        from scipy.spatial import cKDTree

        self.kd = cKDTree(points)
        self.meshes = [m for m in meshes if getattr(m, "is_watertight", False)]

    def query(self, pts: np.ndarray):
        d, i = self.kd.query(pts)
        if self.meshes:
            inside = np.zeros(len(pts), dtype=bool)
            for m in self.meshes:
                try:
                    inside |= np.asarray(m.contains(pts), dtype=bool)
                except Exception:  # pragma: no cover - ray queries unavailable
                    pass
            d = np.where(inside, 0.0, d)
        return d, i


def _bulge(s: Spheroid, tree) -> float:
    d, _ = tree.query(_spheroid_surface(s))
    return float(d.max())


def _split(P: np.ndarray, tree, axis_index: int) -> Optional[List[Spheroid]]:
    c = P.mean(0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=False)
    x = (P - c) @ vt[axis_index]
    cut = float(np.median(x))
    halves = [P[x <= cut], P[x > cut]]
    if min(len(h) for h in halves) < 40:
        return None
    out = []
    for h in halves:
        s = fit_spheroid(h)
        s.bulge = _bulge(s, tree)
        s.points = h  # type: ignore[attr-defined]
        out.append(s)
    return out


def _fit_parts(P: np.ndarray, tree, max_parts: int = 8) -> List[Spheroid]:
    """Spheroids covering the points P; the worst-bulging one is split in two (along the first
    or the second principal axis, whichever helps more) while one bulges more than
    :data:`BULGE_TOL` beyond the geometry and fewer than ``max_parts`` exist."""
    s = fit_spheroid(P)
    s.bulge = _bulge(s, tree)
    s.points = P  # type: ignore[attr-defined]
    if s.bulge > BULGE_TOL:
        alt = _core_and_caps(P, tree)
        if alt is not None and max(p.bulge for p in alt) < 0.7 * s.bulge:
            return alt
    parts, final = [s], []
    while parts and len(parts) + len(final) < max_parts:
        parts.sort(key=lambda p: p.bulge)
        worst = parts[-1]
        if worst.bulge <= BULGE_TOL:
            break
        parts.pop()
        options = [o for o in (_split(worst.points, tree, 0), _split(worst.points, tree, 1)) if o]
        if not options:
            final.append(worst)
            continue
        best = min(options, key=lambda o: max(p.bulge for p in o))
        if max(p.bulge for p in best) > 0.9 * worst.bulge:
            final.append(worst)
            continue
        parts.extend(best)
    return parts + final


def _outside_gap(P: np.ndarray, prims: List[Spheroid]) -> np.ndarray:
    """Estimated distance of each point outside all primitives (<= 0 inside one)."""
    g = np.full(len(P), np.inf)
    for sp in prims:
        s_ = np.linalg.norm(P - sp.f0, axis=1) + np.linalg.norm(P - sp.f1, axis=1)
        g = np.minimum(g, (s_ / 2 - sp.A) * sp.A / max(sp.b, 1e-9))
    return g


def _segment_prims(P: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> List[Spheroid]:
    """A link between two points: an ellipsoid with its foci there enclosing the middle of the
    link (20 % to 80 % along it), and at each end a sphere over what the ellipsoid leaves out."""
    L_ = float(np.linalg.norm(p1 - p0))
    u = (p1 - p0) / L_
    t = np.clip((P - p0) @ u / L_, 0.0, 1.0)
    midsel = (t > 0.2) & (t < 0.8)
    ssum = (np.linalg.norm(P - p0, axis=1) + np.linalg.norm(P - p1, axis=1)) / 2
    c_ = L_ / 2
    A_ = float(ssum[midsel].max()) if midsel.sum() > 10 else float(np.quantile(ssum, 0.5))
    A_ = max(A_ + MARGIN, c_ + 0.002)
    bb = math.sqrt(A_ ** 2 - c_ ** 2)
    ell = Spheroid(p0.copy(), p1.copy(), bb)
    prims = [ell]
    outside = ~_inside(ell, P)
    for end, sel in ((p0, t <= 0.5), (p1, t > 0.5)):
        sel = sel & outside
        if sel.sum() > 3:
            r_end = float(np.linalg.norm(P[sel] - end, axis=1).max()) + MARGIN
            r_end = min(max(r_end, 0.5 * bb), 1.8 * bb, 0.03)
            prims.append(Spheroid(end.copy(), end.copy(), r_end))
    return prims


def _capsule_prims(p0: np.ndarray, p1: np.ndarray, r: float, margin: float = ROUND_MARGIN,
                   dip: float = ROUND_DIP) -> List[Spheroid]:
    """A capsule (segment p0-p1, radius r) as spheres of radius r + ``margin`` at n + 1 evenly
    spaced points of its segment and an ellipsoid of semi-minor radius r + ``margin`` between
    each two neighbours (its foci at them), with the fewest pieces n for which the union's
    radius dips at most ``dip`` below r between them. So the envelope stands ``margin`` outside
    the capsule and follows it within ``dip`` inside."""
    p0, p1 = np.asarray(p0, dtype=np.float64), np.asarray(p1, dtype=np.float64)
    L_ = float(np.linalg.norm(p1 - p0))
    R = r + margin
    if L_ < 1e-6:
        return [Spheroid(p0.copy(), p0.copy(), R)]
    n = 1
    while n < 64:
        c = L_ / (2 * n)
        x = np.linspace(0.0, c, 257)  # from the piece's middle to its end
        a2 = R * R + c * c
        ell = R * np.sqrt(np.maximum(1.0 - x * x / a2, 0.0))
        sph = np.sqrt(np.maximum(R * R - (c - x) ** 2, 0.0))
        if float(np.maximum(ell, sph).min()) >= r - dip:
            break
        n += 1
    pts = [p0 + (p1 - p0) * k / n for k in range(n + 1)]
    prims = [Spheroid(q.copy(), q.copy(), R) for q in pts]
    prims += [Spheroid(pts[k].copy(), pts[k + 1].copy(), R) for k in range(n)]
    return prims


def _box_prims(centre: np.ndarray, R: np.ndarray, half: np.ndarray, margin: float = ROUND_MARGIN,
               dip: float = ROUND_DIP) -> List[Spheroid]:
    """A box (centre, rotation R whose columns are its axes, half extents) as parallel capsule
    strips in its mid-plane, along its longest axis, of radius half-thickness + ``margin``:
    spaced so that the union dips at most ``dip`` below the faces between two strips, with their
    ends set back so that the corners are reached within ``dip``."""
    half = np.asarray(half, dtype=np.float64)
    order = np.argsort(-half)
    ua, ub = R[:, order[0]], R[:, order[1]]
    ha, hb, ht = (float(half[k]) for k in order)
    rho = ht + margin
    s_max = math.sqrt(max((rho + dip) ** 2 - ht ** 2, 1e-12))
    k = max(1, int(math.ceil(hb / s_max - 1e-9)))
    s_ = hb / k
    e = math.sqrt(max((rho + dip) ** 2 - s_ ** 2 - ht ** 2, 0.0))
    run = max(ha - e, 0.0)
    prims: List[Spheroid] = []
    for j in range(k):
        y = -hb + s_ * (2 * j + 1)
        mid = centre + ub * y
        prims += _capsule_prims(mid - ua * run, mid + ua * run, ht, margin, dip)
    return prims


def round_geoms(m, bodies: Sequence[str]) -> Dict[str, List[tuple]]:
    """The colliding MJCF capsules and spheres of ``bodies``, in the body frame: per body a list
    of ``(geom id, p0, p1, radius)`` (p0 = p1 for a sphere). The fitter covers these exactly
    (:func:`_capsule_prims`); the body's other geoms it fits from their surface samples."""
    import mujoco

    G = mujoco.mjtGeom
    ids = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b): b for b in bodies}
    out: Dict[str, List[tuple]] = {}
    for g in range(m.ngeom):
        b = int(m.geom_bodyid[g])
        if b not in ids or not _colliding(m, g):
            continue
        t, sz = int(m.geom_type[g]), m.geom_size[g]
        c = np.asarray(m.geom_pos[g], dtype=np.float64)
        if t == G.mjGEOM_SPHERE:
            out.setdefault(ids[b], []).append((g, c.copy(), c.copy(), float(sz[0])))
        elif t == G.mjGEOM_CAPSULE:
            z = _quat_to_mat(m.geom_quat[g])[:, 2] * float(sz[1])
            out.setdefault(ids[b], []).append((g, c - z, c + z, float(sz[0])))
    return out


def _tile_prims(P: np.ndarray, tree, max_strips: int = 6) -> Optional[List[Spheroid]]:
    """A flat or elongated part (a palm plate, a bar) as strips along its longest axis, each a
    link between points inset from the part's ends; what they leave out gets enclosing
    spheroids. None for a compact part."""
    import trimesh

    # the oriented bounding box's axes (PCA's are arbitrary for a square plate), longest first
    T, ext = trimesh.bounds.oriented_bounds(P)
    order = np.argsort(-np.asarray(ext))
    R = np.asarray(T)[:3, :3][order]  # rows: axes in the part frame
    c = -np.asarray(T)[:3, :3].T @ np.asarray(T)[:3, 3]  # OBB centre
    vt = R
    X = (P - c) @ vt.T
    lo_, hi_ = X.min(0), X.max(0)
    w = hi_ - lo_
    if w[0] < 1.5 * w[2]:
        return None
    n = int(min(max_strips, max(1, round(w[1] / max(w[2], 1e-6)))))
    edges = np.linspace(lo_[1], hi_[1], n + 1)
    prims: List[Spheroid] = []
    zmid = (lo_[2] + hi_[2]) / 2
    for k in range(n):
        sel = (X[:, 1] >= edges[k] - 1e-9) & (X[:, 1] <= edges[k + 1] + 1e-9)
        if sel.sum() < 20:
            continue
        ymid = (edges[k] + edges[k + 1]) / 2
        half = 0.5 * math.hypot(edges[k + 1] - edges[k], w[2])
        x0, x1 = lo_[0] + half, hi_[0] - half
        if x1 - x0 < 0.004:
            return None
        p0 = c + vt.T @ np.array([x0, ymid, zmid])
        p1 = c + vt.T @ np.array([x1, ymid, zmid])
        prims += _segment_prims(P[sel], p0, p1)
    if not prims:
        return None
    rest = P[_outside_gap(P, prims) > 0.0]
    if len(rest) > max(10, 0.001 * len(P)):
        prims += _fit_parts(rest, tree, max_parts=4)
    for p in prims:
        p.bulge = _bulge(p, tree)
    return prims


# ---------------------------------------------------------------------------------- warnings
def model_warnings(m, tree, model_path) -> List[str]:
    """What a simulation of this model would silently get wrong: joints without actuators or
    force limits, and the kinematic tree's own warnings (tendon couplings left independent)."""
    import mujoco

    warns = list(getattr(tree, "warnings", []))
    path = Path(model_path)
    if path.suffix.lower() == ".urdf":
        root = ET.parse(path).getroot()
        noeff = []
        for j in root.findall("joint"):
            if j.get("type") in ("revolute", "prismatic", "continuous") and j.find("mimic") is None:
                lim = j.find("limit")
                eff = float(lim.get("effort", 0) or 0) if lim is not None else 0.0
                if eff <= 0:
                    noeff.append(j.get("name"))
        warns.append("a URDF has no actuators: the simulated test drives every joint with a position "
                     "controller at the default force limit (SimConfig.default_effort, 5 N m); for a "
                     "faithful simulation use an MJCF with <position> actuators and forcerange")
        if noeff:
            warns.append(f"joints without an effort limit: {', '.join(noeff)}")
        return warns
    act_joints = set()
    act_tendons = set()
    for a in range(m.nu):
        if int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT):
            act_joints.add(int(m.actuator_trnid[a][0]))
        elif int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_TENDON):
            act_tendons.add(int(m.actuator_trnid[a][0]))
    tendon_joints = set()
    for t in act_tendons:
        for w in range(int(m.tendon_adr[t]), int(m.tendon_adr[t]) + int(m.tendon_num[t])):
            if int(m.wrap_type[w]) == int(mujoco.mjtWrap.mjWRAP_JOINT):
                tendon_joints.add(int(m.wrap_objid[w]))
    noact = []
    for name in tree.actuated:
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j not in act_joints and j not in tendon_joints:
            noact.append(name)
    if m.nu == 0:
        warns.append("the model has no actuators: the simulated test adds position control at the default "
                     "force limit (SimConfig.default_effort, 5 N m); add <position> actuators with a "
                     "forcerange (or joint actuatorfrcrange) for a faithful simulation")
    elif noact:
        warns.append(f"joints without an actuator: {', '.join(noact)}; the simulated test uses the default "
                     "force limit for them")
    nolim = []
    for a in range(m.nu):
        if not bool(m.actuator_forcelimited[a]):
            j = int(m.actuator_trnid[a][0])
            if int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT) and hasattr(m, "jnt_actfrclimited") \
                    and bool(m.jnt_actfrclimited[j]):
                continue
            nolim.append(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}")
    if nolim:
        warns.append(f"actuators without a force limit (forcerange): {', '.join(nolim[:8])}"
                     f"{' ...' if len(nolim) > 8 else ''}; the simulated grasp may squeeze harder than the "
                     "real hand")
    return warns


# ---------------------------------------------------------------------------------- the fit
@dataclass
class FitResult:
    """What :func:`fit_hand` produced."""

    path: Path  #: the written config.yaml
    doc: dict  #: the config as a mapping
    text: str  #: the YAML text written
    checklist: List[str] = field(default_factory=list)  #: what the user should check
    warnings: List[str] = field(default_factory=list)
    seconds: float = 0.0
    fingertips: List[str] = field(default_factory=list)
    palm: str = ""


class _Kin:
    """Body poses in the base frame at given independent joint angles (MuJoCo kinematics)."""

    def __init__(self, m, tree):
        import mujoco

        self.mj = mujoco
        self.m, self.tree = m, tree
        self.d = mujoco.MjData(m)
        self.bid = {b: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in tree.body_parent}

    def poses(self, q_act: np.ndarray) -> Dict[str, Tuple[np.ndarray, np.ndarray]]:
        m, d, tree = self.m, self.d, self.tree
        q_all = tree.mimic_matrix @ q_act + tree.mimic_offset
        d.qpos[:] = m.qpos0
        for k, j in enumerate(tree.mj_joint_ids):
            d.qpos[m.jnt_qposadr[j]] = q_all[k]
        self.mj.mj_kinematics(m, d)
        Rb = d.xmat[tree.base_body_id].reshape(3, 3).copy()
        pb = d.xpos[tree.base_body_id].copy()
        out = {}
        for b, i in self.bid.items():
            out[b] = (Rb.T @ d.xmat[i].reshape(3, 3), Rb.T @ (d.xpos[i] - pb))
        return out


def _r(x, nd=5):
    return [round(float(v), nd) + 0.0 for v in x]


def _ceil(x: float, step: float = 1e-4) -> float:
    return round(math.ceil(x / step - 1e-9) * step, 6)


_AX = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


def _snap(v: np.ndarray, exclude: Sequence[str] = ()) -> Tuple[str, float]:
    """The signed axis name closest to v, and the angle to it (rad)."""
    best = None
    for k, a in _AX.items():
        if k in exclude:
            continue
        for sgn, name in ((1.0, k), (-1.0, "-" + k)):
            c = float(sgn * a @ v) / (np.linalg.norm(v) or 1.0)
            if best is None or c > best[0]:
                best = (c, name)
    return best[1], math.acos(max(-1.0, min(1.0, best[0])))


def _axis_vec(name: str) -> np.ndarray:
    return (-1.0 if name.startswith("-") else 1.0) * _AX[name.lstrip("+-")]


def _below_virtual_base(m) -> Optional[str]:
    """The first body without a joint down a chain of single-child bodies from the world."""
    import mujoco

    children: Dict[int, List[int]] = {}
    for b in range(1, m.nbody):
        children.setdefault(int(m.body_parentid[b]), []).append(b)
    kids = children.get(0, [])
    while len(kids) == 1:
        b = kids[0]
        if int(m.body_jntnum[b]) == 0:
            return mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
        kids = children.get(b, [])
    return None


def fit_hand(model_path, out, *, base: Optional[str] = None, name: Optional[str] = None,
             samples: int = 3000, progress: bool = False, overwrite: bool = True) -> FitResult:
    """Derive a hand config from a model file and write it to ``out`` (atomically).

    Args:
        model_path: the MJCF (.xml) or URDF (.urdf) file.
        out: the config.yaml to write; its ``model`` key is the model's path relative to it.
        base: the body carrying the floating base (default: the first body below the world).
        name: the robot name (default: the model file's stem).
        samples: collision-surface samples per link for the fit.
        progress: a tqdm bar on stderr.
    Raises:
        ModelError: the model cannot be loaded; ConfigError: the written config does not load
            (a bug: please report it with the model).
    """
    import mujoco
    from g4g_torch.hand.config import load_hand_config
    from g4g_torch.hand.geometry import fibonacci_sphere, union_surface_distance
    from g4g_torch.hand.kinematics import ModelError, build_kinematic_tree, load_mj_model
    from g4g_torch.util.files import atomic_text

    t0 = time.time()
    model_path = Path(model_path)
    out = Path(out)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise ValueError(f"--out {out}: expected a .yaml file name")
    if out.exists() and not overwrite:
        raise FileExistsError(f"{out} exists")
    m = load_mj_model(model_path)
    auto_base = None
    try:
        tree = build_kinematic_tree(m, base, source=model_path.name)
    except ModelError as exc:
        if base is not None or "carries joint" not in str(exc):
            raise
        # a virtual floating base in the file (DRO's "extended" URDFs: x, y, z, roll, pitch, yaw
        # joints above the hand): the hand's base is the first body below that chain without a joint
        auto_base = _below_virtual_base(m)
        if auto_base is None:
            raise
        tree = build_kinematic_tree(m, auto_base, source=model_path.name)
    base = tree.base
    bodies = list(tree.body_parent)
    children: Dict[str, List[str]] = {b: [] for b in bodies}
    for b, p in tree.body_parent.items():
        if p is not None:
            children[p].append(b)
    meshes, notes = body_collision_meshes(model_path, m, bodies)
    if not meshes:
        raise ModelError(f"{model_path.name}: no collision geometry below the base {base!r} (MJCF: geoms with "
                         "contype or conaffinity set; URDF: <collision> elements); the point set is fitted to it")
    warns = list(notes) + model_warnings(m, tree, model_path)
    if auto_base is not None:
        warns.insert(0, f"the first body carries a joint (a floating base written into the model); the base is "
                        f"{auto_base!r}, the first body below that chain without a joint, and the joints above it "
                        "are left out (pass --base to choose another)")
    kin = _Kin(m, tree)
    lo, hi = tree.lower, tree.upper
    q0 = np.clip(np.zeros(len(lo)), lo, hi)
    P0 = kin.poses(q0)
    act = list(tree.actuated)
    aidx = {j: i for i, j in enumerate(act)}

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(meshes) + 5, desc=f"fit {model_path.name}", unit="step", dynamic_ncols=True,
                   leave=False)

    def step(msg=""):
        if bar is not None:
            bar.set_postfix_str(msg[:30])
            bar.update(1)

    # --- samples and kd-trees per body (body frame)
    S: Dict[str, np.ndarray] = {}
    KD: Dict[str, object] = {}
    for i, b in enumerate(bodies):
        if b in meshes:
            S[b] = _sample(meshes[b], samples, seed=17 + 31 * i)
            KD[b] = _Geom(S[b], meshes[b])

    def to_body(b: str, p_base: np.ndarray, P=P0) -> np.ndarray:
        R, t = P[b]
        return R.T @ (p_base - t)

    def to_base(b: str, p_body: np.ndarray, P=P0) -> np.ndarray:
        R, t = P[b]
        return R @ p_body + t

    def surf_dist(b: str, p: np.ndarray) -> float:
        """Distance of a body-frame point to the surface of the body's collision geometry (the
        union of its geoms; exact on the meshes)."""
        return union_surface_distance(meshes.get(b, []), p)[0]

    def body_joint(b: str) -> Optional[int]:
        if int(m.body_jntnum[kin.bid[b]]) == 1:
            return int(m.body_jntadr[kin.bid[b]])
        return None

    def joint_driver(j: int) -> Optional[int]:
        """Index in the actuated vector of the joint driving MuJoCo joint j (mimic: its parent)."""
        k = tree.mj_joint_ids.index(j)
        row = tree.mimic_matrix[k]
        nz = np.flatnonzero(np.abs(row) > 0)
        if len(nz) == 0:
            return None
        return int(nz[0]), float(np.sign(row[nz[0]]))

    def close_sign(i: int) -> float:
        return 1.0 if (hi[i] - q0[i]) >= (q0[i] - lo[i]) else -1.0

    # --- fingertips: leaves of the tree, walked up to the first body with geometry
    tips: List[str] = []
    for b in bodies:
        if children[b]:
            continue
        c = b
        while c is not None and c not in meshes:
            c = tree.body_parent[c]
        if c is None or c == base or c in tips:
            continue
        # a fingertip needs a joint between it and the base
        k, moving = c, False
        while k is not None:
            if body_joint(k) is not None:
                moving = True
                break
            k = tree.body_parent[k]
        if moving:
            tips.append(c)
    if not tips:
        raise ModelError(f"{model_path.name}: no fingertips found (leaves of the kinematic tree with collision "
                         "geometry and a joint above them)")

    def chain(b: str) -> List[str]:
        out_, k = [], b
        while k is not None:
            out_.append(k)
            k = tree.body_parent[k]
        return out_

    # palm = lowest common ancestor of the fingertips (with geometry, walking up)
    chains = [chain(t) for t in tips]
    common = [b for b in chains[0] if all(b in c for c in chains[1:])]
    palm = common[0] if len(tips) > 1 else tree.body_parent[tips[0]] or base
    while palm not in meshes and tree.body_parent.get(palm) is not None:
        palm = tree.body_parent[palm]
    if palm not in meshes:
        palm = base

    # --- per fingertip: its last joint, the finger direction and the pad normal (body frame)
    tipinfo = {}
    for t in tips:
        k = t
        while body_joint(k) is None:
            k = tree.body_parent[k]
        j = body_joint(k)
        R_kt = P0[t][0].T @ P0[k][0]
        a = P0[t][0].T @ (to_base(k, m.jnt_pos[j]) - P0[t][1])  # anchor in tip frame
        axis = R_kt @ m.jnt_axis[j]
        Pt = S[t]
        u = Pt.mean(0) - a
        if np.linalg.norm(u) < 1e-4:
            _, _, vt = np.linalg.svd(Pt - Pt.mean(0), full_matrices=False)
            u = vt[0]
        u = u / np.linalg.norm(u)
        proj = (Pt - a) @ u
        drv = joint_driver(j)
        sgn = 1.0
        if drv is not None:
            sgn = close_sign(drv[0]) * drv[1]
        end = a + u * proj.max()
        n = sgn * np.cross(axis, end - a)
        n = n - (n @ u) * u
        n = n / (np.linalg.norm(n) or 1.0)
        near = Pt[proj >= proj.max() - 0.008] - a
        radial = np.sqrt(np.maximum((near ** 2).sum(1) - (near @ u) ** 2, 0.0))
        r_tip = min(max(float(np.quantile(radial, 0.9)) if len(radial) else 0.008, 0.003), 0.03)
        tipinfo[t] = dict(joint=j, driver=drv, anchor=a, u=u, n=n, end=end, proj=proj, r_tip=r_tip,
                          length=float(proj.max() - max(proj.min(), 0.0)))

    # --- palm normal: where the fingertips move when each finger's last joint closes
    Rp = P0[palm][0]
    nsum = np.zeros(3)
    for t, ti in tipinfo.items():
        if ti["driver"] is None:
            continue
        i, _ = ti["driver"]
        dq = np.zeros(len(act))
        dq[i] = 0.05 * close_sign(i)
        P1 = kin.poses(np.clip(q0 + dq, lo, hi))
        p0 = to_base(t, ti["end"])
        p1 = to_base(t, ti["end"], P1)
        dv = Rp.T @ (p1 - p0)
        if np.linalg.norm(dv) > 1e-9:
            nsum += dv / np.linalg.norm(dv)
    nfing = max(1, sum(1 for ti in tipinfo.values() if ti["driver"] is not None))
    if np.linalg.norm(nsum) < 0.5 * nfing:
        # opposed fingers (a gripper) close towards each other and the tip motions cancel: the
        # fingers then stand on the palm face, so the palm normal is where they point
        fsum = np.zeros(3)
        cen_p = S[palm].mean(0) if palm in S else np.zeros(3)
        for t, ti in tipinfo.items():
            fsum += Rp.T @ (to_base(t, ti["end"]) - to_base(palm, cen_p))
        if np.linalg.norm(fsum) > 1e-9:
            nsum = fsum
    if np.linalg.norm(nsum) < 1e-9:
        nsum = np.array([0, 0, 1.0])
    n_palm = nsum / np.linalg.norm(nsum)
    approach, ang = _snap(n_palm)
    n_ax = _axis_vec(approach)
    step("palm normal")

    # --- joint classification, per finger (the hinges between the palm and a fingertip): its
    # flexion joints turn about axes parallel to its last joint's; the most distal joint whose axis
    # lies across that one spreads the finger (abduction); a thumb has more such joints, and those
    # nearer the palm turn it into opposition. Joints above the palm (a wrist) are held as well.
    palm_chain = set(chain(palm))

    def hinges(b: str) -> List[int]:
        i = kin.bid[b]
        return [int(j) for j in range(int(m.body_jntadr[i]), int(m.body_jntadr[i] + m.body_jntnum[i]))
                if int(m.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)]

    def axis0(j: int) -> np.ndarray:
        jb = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.jnt_bodyid[j]))
        a = P0[jb][0] @ m.jnt_axis[j]
        return a / (np.linalg.norm(a) or 1.0)

    spread_idx, oppose = set(), {}
    for t, ti in tipinfo.items():
        js, k = [], t  # the finger's hinges, distal first
        while k is not None and k not in palm_chain:
            js += [j for j in reversed(hinges(k)) if joint_driver(j) is not None]
            k = tree.body_parent[k]
        if not js:
            continue
        a_last = axis0(js[0])
        across = [joint_driver(j)[0] for j in js if abs(float(axis0(j) @ a_last)) < 0.3]
        across = list(dict.fromkeys(across))
        if across:
            spread_idx.add(across[0])
            if len(across) > 1:
                oppose[t] = across[1:]
    spread, flex = [], []
    for i, jn in enumerate(act):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jn)
        jb = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.jnt_bodyid[j]))
        (spread if jb in palm_chain or i in spread_idx else flex).append(jn)
    q_init = q0.copy()
    for jn in flex:
        i = aidx[jn]
        s = close_sign(i)
        span = (hi[i] - q0[i]) if s > 0 else (q0[i] - lo[i])
        q_init[i] = q0[i] + s * 0.2 * span

    # a thumb's opposition joints: the angles (on a grid over their ranges) at which its pad
    # faces the other fingers' pads best (normals opposed), the thumb kept in front of the palm
    front = float((S[palm] @ n_ax).max()) if palm in S else 0.0  # the palm face, along its normal

    def facing(t: str, q: np.ndarray) -> float:
        Pq = kin.poses(q)
        if float(to_body(palm, to_base(t, tipinfo[t]["end"], Pq), Pq) @ n_ax) < front:
            return -2.0  # behind the palm face
        n_o = [Pq[o][0] @ tipinfo[o]["n"] for o in tipinfo if o != t]
        if not n_o:
            return 0.0
        n_o = np.mean(n_o, 0)
        return -float((Pq[t][0] @ tipinfo[t]["n"]) @ n_o) / (np.linalg.norm(n_o) or 1.0)

    opposed = []
    for t, idx in oppose.items():
        idx = idx[:2]
        grids = [np.linspace(lo[i], hi[i], 9) for i in idx]
        best, best_q = facing(t, q_init), None
        for vals in np.array(np.meshgrid(*grids, indexing="ij")).reshape(len(idx), -1).T:
            q = q_init.copy()
            q[idx] = vals
            f = facing(t, q)
            if f > best + 1e-6:
                best, best_q = f, q
        if best_q is not None:
            q_init = best_q
            opposed += [act[i] for i in idx]
    step("joints")

    # --- per body: chain links get a segment ellipsoid (foci at the link's end points) with a
    # sphere at each end; the palm and other branching bodies get enclosing spheroids; whatever a
    # link's primitives leave uncovered gets enclosing spheroids too
    spheres: List[Tuple[str, np.ndarray, float, str]] = []
    ellipsoids: List[Tuple[str, np.ndarray, np.ndarray, float, str]] = []

    def add_parts(b: str, parts: List[Spheroid], why: str):
        for sp in parts:
            if sp.c < 0.2 * sp.b:
                spheres.append((b, (sp.f0 + sp.f1) / 2, _ceil(sp.A), why))
            else:
                ellipsoids.append((b, sp.f0, sp.f1, _ceil(sp.b), why))

    def child_anchor(b: str, c: str) -> np.ndarray:
        jc = body_joint(c)
        pc = np.asarray(m.jnt_pos[jc], dtype=np.float64) if jc is not None else np.zeros(3)
        return to_body(b, to_base(c, pc))

    rounds = {} if model_path.suffix.lower() == ".urdf" else round_geoms(m, bodies)

    def fit_meshes(b: str, tms: Sequence) -> None:
        """A compact or flat part from its surface samples: enclosing spheroids or strips."""
        for tm in tms:
            share = float(tm.area) / max(sum(float(x.area) for x in meshes[b]), 1e-12)
            Pg = _sample([tm], max(400, int(samples * share)), seed=5)
            enc = _fit_parts(Pg, KD[b])
            tiled = _tile_prims(Pg, KD[b])
            if tiled is not None and max(p.bulge for p in tiled) < max(p.bulge for p in enc) - 1e-3:
                add_parts(b, tiled, "tile")
            else:
                add_parts(b, enc, "body")

    for b in bodies:
        if b not in S:
            continue
        Pb = S[b]
        if b in rounds:
            # capsules and spheres exactly (the link's own geometry, wherever its joints are),
            # the body's other geoms from their samples
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b)
            done = {g for g, *_ in rounds[b]}
            others = []  # (geom, its mesh in the body frame, surface samples)
            for g in range(m.ngeom):
                if int(m.geom_bodyid[g]) != bid or g in done or not _colliding(m, g):
                    continue
                tm = _body_frame_mesh(m, g)
                if tm is not None:
                    others.append((g, tm, _sample([tm], 1500, seed=7)))

            def covered(prims, Pg):
                return float(np.mean(_outside_gap(Pg, prims) > ROUND_DIP)) <= 0.005

            # a box filling the grooves between capsules (a palm's rows) is left to the capsules when
            # a margin of at most ROUND_MARGIN_MAX lets them reach its faces within ROUND_DIP
            def chains(extra):
                """Every capsule covered as one of radius r + extra (grown: short pieces of
                ROUND_GROWN_MARGIN margin)."""
                margin = ROUND_MARGIN if extra == 0 else ROUND_GROWN_MARGIN
                return [sp for _, c0, c1, r_ in rounds[b] for sp in _capsule_prims(c0, c1, r_ + extra, margin)]

            for extra in [0.0] + list(np.arange(1, 9) * ROUND_MARGIN_MAX / 8):
                round_prims = chains(extra)
                if all(covered(round_prims, Pg) for *_, Pg in others):
                    break
            else:
                extra, round_prims = 0.0, chains(0.0)
            add_parts(b, round_prims, "capsules" if extra == 0 else
                      f"capsules, {1000 * (extra + ROUND_GROWN_MARGIN):.1f} mm margin to reach the box between them")
            rest_meshes = []
            for g, tm, Pg in others:
                if covered(round_prims, Pg):
                    continue  # already inside the capsules
                if int(m.geom_type[g]) == mujoco.mjtGeom.mjGEOM_BOX:
                    add_parts(b, _box_prims(np.asarray(m.geom_pos[g], dtype=np.float64), _quat_to_mat(m.geom_quat[g]),
                                            np.asarray(m.geom_size[g][:3], dtype=np.float64)), "box")
                else:
                    rest_meshes.append(tm)
            fit_meshes(b, rest_meshes)
            step(b)
            continue
        kids = [c for c in children[b] if any(x in S for x in [c] + children[c]) or body_joint(c) is not None]
        seg = None
        if b not in palm_chain and b != palm and len(kids) <= 1:
            j = body_joint(b)
            p0 = np.asarray(m.jnt_pos[j], dtype=np.float64) if j is not None else None
            if b in tipinfo:
                ti = tipinfo[b]
                p1 = ti["end"] - ti["u"] * ti["r_tip"]
                p0 = ti["anchor"] if p0 is None else p0
            elif kids:
                p1 = child_anchor(b, kids[0])
            else:
                p1 = None
            if p0 is not None and p1 is not None and np.linalg.norm(p1 - p0) > 0.004:
                seg = (p0, p1)
        if seg is not None:
            prims = _segment_prims(Pb, seg[0], seg[1])
            for sp in prims:
                sp.bulge = _bulge(sp, KD[b])
            add_parts(b, prims, "link")
            g = _outside_gap(Pb, prims)
            rest = Pb[g > 0.0]
            if len(rest) > max(10, 0.001 * len(Pb)):
                add_parts(b, _fit_parts(rest, KD[b], max_parts=4), "patch")
        else:
            fit_meshes(b, meshes[b])
        step(b)

    # deduplicate spheres that coincide (e.g. two joint bodies at one knuckle)
    kept: List[Tuple[str, np.ndarray, float, str]] = []
    for s in spheres:
        cb = to_base(s[0], s[1])
        dup = False
        for k2, o in enumerate(kept):
            related = o[0] == s[0] or tree.body_parent.get(s[0]) == o[0] or tree.body_parent.get(o[0]) == s[0]
            # a joint's point is fixed in both bodies: one sphere, the larger, serves both
            if related and np.linalg.norm(to_base(o[0], o[1]) - cb) < 0.3 * min(o[2], s[2]):
                if s[2] > o[2]:
                    kept[k2] = s
                dup = True
                break
        if not dup:
            kept.append(s)
    spheres = kept
    step("spheres")

    # --- contacts: fingertip pads, then the palm touch point
    contacts: List[Tuple[str, np.ndarray, float, str]] = []
    for t, ti in tipinfo.items():
        Pt, u, n = S[t], ti["u"], ti["n"]
        proj = (Pt - ti["anchor"]) @ u
        L = max(min(0.5 * ti["length"], 0.02), 0.004)
        region = proj >= proj.max() - L
        R_ = Pt[region]
        h = R_ @ n
        top = R_[h >= h.max() - 0.001]
        pad = top[np.argmin(np.linalg.norm(top - top.mean(0), axis=1))]  # the pad's middle
        near = Pt[np.abs(proj - float((pad - ti["anchor"]) @ u)) < 0.003]
        thick = float((near @ n).max() - (near @ n).min()) if len(near) else 0.01
        depth = min(0.45 * thick, 0.006)
        c = pad - n * depth
        d = surf_dist(t, c)
        contacts.append((t, c, _ceil(d + CONTACT_REACH, 5e-5), f"pad, {depth * 1000:.1f} mm inside"))
    # palm face: samples of the palm near its centre line along the normal
    Pp = S[palm]
    cen = Pp.mean(0)
    rel = Pp - cen
    lateral = np.linalg.norm(rel - np.outer(rel @ n_ax, n_ax), axis=1)
    rad = max(0.25 * float(lateral.max()), 0.005)
    sel = Pp[lateral <= rad]
    face = sel[np.argmax(sel @ n_ax)]
    face = cen + n_ax * float((face - cen) @ n_ax)
    # the touch point PALM_DEPTH below a sample of the palm's face, its sphere reaching
    # CONTACT_REACH beyond the real surface, where that sphere reaches beyond the point set's own
    # envelope (on a palm of capsule rows, a groove between two rows: above the rows the envelope
    # stands 1.2 mm or more outside the real surface): of the samples near the centre line whose
    # surface lies PALM_DEPTH above the point, the one nearest the fingertips' contacts at the
    # init angles (across the face) among those that reach at least PALM_WINDOW beyond the
    # envelope, else the one that reaches furthest
    prims = [Spheroid(np.asarray(x[1], dtype=np.float64), np.asarray(x[1], dtype=np.float64), float(x[2]))
             for x in spheres if x[0] == palm]
    prims += [Spheroid(np.asarray(x[1], dtype=np.float64), np.asarray(x[2], dtype=np.float64), float(x[3]))
              for x in ellipsoids if x[0] == palm]
    ball = fibonacci_sphere(400)
    P_init = kin.poses(q_init)
    tips_c = np.mean([to_body(palm, to_base(c[0], c[1], P_init), P_init) for c in contacts], axis=0)
    cands = []  # (window, distance to the fingertips across the face, point, radius)
    top = sel[(sel - face) @ n_ax >= -0.004]  # the face's samples, grooves included
    for s_ in top[np.linspace(0, len(top) - 1, min(len(top), 160)).astype(int)] if len(top) else []:
        t_ = s_ - n_ax * PALM_DEPTH
        d_ = surf_dist(palm, t_)
        if abs(d_ - PALM_DEPTH) > 3e-4:
            continue  # another surface is nearer than the face above it
        r_ = _ceil(d_ + CONTACT_REACH, 5e-5)
        win = float(_outside_gap(t_ + r_ * ball, prims).max()) if prims else r_
        rel_ = t_ - tips_c
        cands.append((win, float(np.linalg.norm(rel_ - (rel_ @ n_ax) * n_ax)), t_, r_))
    if cands:
        ok_ = [c_ for c_ in cands if c_[0] >= PALM_WINDOW]
        _, _, touch, r_touch = min(ok_, key=lambda c_: c_[1]) if ok_ else max(cands, key=lambda c_: c_[0])
    else:  # no face sample qualifies: below the face's centre, as far as its surface allows
        touch = face - n_ax * PALM_DEPTH
        r_touch = _ceil(surf_dist(palm, touch) + CONTACT_REACH, 5e-5)
    contacts.append((palm, touch, r_touch, "palm touch point"))

    # --- the palm point that initialisation sets in front of the object: the centre of the
    # contacts' bounding box at the init angles (as the official code centres its hand), moved
    # along the palm normal onto the palm face
    Pi = kin.poses(q_init)
    cw = np.array([to_body(palm, to_base(c[0], c[1], Pi), Pi) for c in contacts])
    centre = 0.5 * (cw.min(0) + cw.max(0))
    palm_point = centre - n_ax * float((centre - face) @ n_ax)

    # --- palm axes: approach = palm normal on PCA 3, finger direction on PCA 2
    g = np.zeros(3)
    for t, ti in tipinfo.items():
        g += Rp.T @ (to_base(t, ti["end"]) - to_base(palm, face))
    g = g - (g @ n_ax) * n_ax
    a2, ang2 = _snap(g if np.linalg.norm(g) > 1e-9 else np.array([0, 1.0, 0]) - n_ax,
                     exclude=[approach.lstrip("+-")])
    v1 = np.cross(_axis_vec(a2), n_ax)
    a1, _ = _snap(v1)
    step("palm frame")

    # --- self-collision exclusions: bodies close in the tree whose primitives overlap at rest

    def tree_dist(a: str, b: str) -> int:
        ca, cb = chain(a), chain(b)
        common_ = [x for x in ca if x in cb]
        if not common_:
            return 99
        x = common_[0]
        return ca.index(x) + cb.index(x)

    def adjacent(a: str, b: str) -> bool:
        return a == b or tree.body_parent.get(a) == b or tree.body_parent.get(b) == a

    excl = set()
    overl_init = []
    for Pq, label in ((P0, "zero"), (Pi, "init")):
        sw = [(s[0], to_base(s[0], s[1], Pq), s[2]) for s in spheres]
        ew = [(e[0], to_base(e[0], e[1], Pq), to_base(e[0], e[2], Pq), e[3]) for e in ellipsoids]
        pairs = []
        for i in range(len(sw)):
            for k in range(i + 1, len(sw)):
                if np.linalg.norm(sw[i][1] - sw[k][1]) < sw[i][2] + sw[k][2]:
                    pairs.append((sw[i][0], sw[k][0]))
        for e in ew:
            A = math.sqrt(e[3] ** 2 + (np.linalg.norm(e[2] - e[1]) / 2) ** 2)
            for s in sw:
                if np.linalg.norm(s[1] - e[1]) + np.linalg.norm(s[1] - e[2]) - 2 * A - 2 * s[2] < 0:
                    pairs.append((e[0], s[0]))
        for a, b in pairs:
            if adjacent(a, b) or frozenset((a, b)) in excl:
                continue
            if tree_dist(a, b) <= 3 or label == "zero":
                excl.add(frozenset((a, b)))
            elif label == "init":
                overl_init.append((a, b))

    # --- the document
    step("write")
    rel_model = os.path.relpath(model_path.resolve(), out.resolve().parent)
    if rel_model.count("..") > 3:
        rel_model = str(model_path.resolve())
    robot = name or model_path.stem
    doc = {
        "name": robot, "model": rel_model, "base": base,
        "spheres": [{"frame": s[0], "offset": _r(s[1]), "radius": s[2]} for s in spheres],
        "ellipsoids": [{"frames": [e[0], e[0]], "offsets": [_r(e[1]), _r(e[2])], "radius": e[3]} for e in ellipsoids],
        "contacts": [{"frame": c[0], "offset": _r(c[1]), "radius": c[2]} for c in contacts],
        "self_collision": {"exclude": sorted([sorted(p) for p in excl])},
        "palm": {"frame": palm, "offset": _r(palm_point), "axes": [a1, a2, approach], "approach": approach},
        "init": {"joints": {jn: round(float(q_init[aidx[jn]]), 4) for jn in act
                            if abs(q_init[aidx[jn]] - q0[aidx[jn]]) > 1e-9},
                 "rotation_window": 3.14159265, "translation_window": 0.05, "standoff": 0.01},
        "spread_joints": spread,
    }
    text = _render(doc, spheres, ellipsoids, contacts, model_path.name, ang, ang2, opposed)
    atomic_text(out, text)
    if bar is not None:
        bar.close()
    try:
        load_hand_config(out)
    except Exception as exc:  # pragma: no cover - a bug in the fitter
        raise ModelError(f"{out}: the fitted config does not load ({exc}); please report this with the model") from None

    check = [
        f"fingertips (leaves of the tree): {', '.join(tips)}; each has one contact point on its pad, "
        f"reaching {CONTACT_REACH * 1000:.1f} mm beyond it. A leaf that is not a fingertip (a camera, a "
        "marker) should be removed from contacts",
        f"palm: body {palm!r}, approach {approach} (the fingers curl {math.degrees(ang):.0f} deg from it)"
        + ("; the palm frame is not aligned with the palm normal, consider a site on the palm" if ang > 0.35 else ""),
        f"palm axes {[a1, a2, approach]}: across the palm, finger direction, palm normal (PCA 1, 2, 3)",
        f"init joints: flexion joints a fifth of the way closed; spread joints (left at rest, and held by "
        f"the simulated controller): {', '.join(spread) or 'none'}"
        + (f"; opposition joints, set where the thumb's pad faces the other fingertips: {', '.join(opposed)}"
           if opposed else ""),
        f"{len(spheres)} spheres, {len(ellipsoids)} ellipsoids, {len(contacts)} contact points, "
        f"{len(excl)} self-collision exclusions",
        f"run: g4g robots check {out}   and look at it: g4g robots show {out} --out hand.png",
    ]
    if overl_init:
        check.append("primitives that overlap at the init angles (change init.joints or exclude the pair): "
                     + ", ".join(f"{a}/{b}" for a, b in sorted(set(overl_init))[:6]))
    return FitResult(path=out, doc=doc, text=text, checklist=check, warnings=warns,
                     seconds=time.time() - t0, fingertips=tips, palm=palm)


def _flow(v) -> str:
    import yaml

    text = yaml.safe_dump(v, default_flow_style=True, width=10_000).strip()
    if text.endswith("\n..."):
        text = text[:-4].strip()
    return text


def _render(doc: dict, spheres, ellipsoids, contacts, model_name: str, ang: float, ang2: float,
            opposed: Sequence[str] = ()) -> str:
    """The commented YAML text of a fitted config."""
    L = [f"# Point set fitted by `g4g robots fit {model_name}` to the model's collision geometry.",
         "# Schema: robots/README.md (installed as g4g_torch/robots/README.md). Check it with",
         "# `g4g robots check THIS.yaml`; edit freely, the fit is a starting point.",
         f"name: {_flow(doc['name'])}",
         f"model: {_flow(doc['model'])}",
         f"base: {_flow(doc['base'])}",
         "spheres:                      # joint spheres at the hinges, one in each fingertip, round parts"]
    for s, meta in zip(doc["spheres"], spheres):
        L.append(f"  - {_flow(s)}   # {meta[3]}")
    L.append("ellipsoids:                   # enclosing each link's collision geometry (foci in the link frame)")
    for e, meta in zip(doc["ellipsoids"], ellipsoids):
        L.append(f"  - {_flow(e)}   # {meta[4]}")
    L.append(f"contacts:                     # just inside the fingertip pads and the palm face; r' reaches "
             f"{CONTACT_REACH * 1000:.1f} mm beyond")
    for c, meta in zip(doc["contacts"], contacts):
        L.append(f"  - {_flow(c)}   # {meta[3]}")
    L.append("self_collision:                # nearby links whose primitives overlap at rest")
    L.append("  exclude:" + ("" if doc["self_collision"]["exclude"] else " []"))
    for p in doc["self_collision"]["exclude"]:
        L.append(f"    - {_flow(p)}")
    p = doc["palm"]
    L += ["palm:",
          f"  frame: {_flow(p['frame'])}",
          f"  offset: {_flow(p['offset'])}   # on the palm face, below the centre of the contacts at init",
          f"  axes: {_flow(p['axes'])}   # across the palm, finger direction, palm normal on PCA 1, 2, 3",
          f"  approach: {_flow(p['approach'])}   # palm normal, towards where the fingers curl "
          f"({math.degrees(ang):.0f} deg off)"]
    i = doc["init"]
    L += ["init:",
          f"  joints: {_flow(i['joints']) if i['joints'] else '{}'}   # flexion joints a fifth of the way closed"
          + (f"; {', '.join(opposed)} oppose the thumb" if opposed else ""),
          f"  rotation_window: {i['rotation_window']}",
          f"  translation_window: {i['translation_window']}",
          f"  standoff: {i['standoff']}",
          f"spread_joints: {_flow(doc['spread_joints'])}   # spread and wrist joints: held by the simulated controller"]
    return "\n".join(L) + "\n"
