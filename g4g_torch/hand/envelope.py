"""How closely a hand's point set follows its collision geometry, and where its contacts touch.

The optimiser sees a hand only through its point set (spheres and ellipsoids, the *envelope*)
and its contact points with radii ``r'`` (a contact counts as touching when an object point is
within ``r'`` of it, :func:`g4g_torch.game.energies.J_k`). The simulator sees the MJCF collision
geoms. :func:`measure_envelope` measures, at a set of joint configurations and in the base frame,
against the collision geoms (their exact signed distance):

(a) per contact point, its *reach*: the largest distance outside the collision geometry of a
    point of its touching ball (centre the contact point, radius ``r'``): how far away from the
    real hand an object point may be and still count as touched. For a contact inside one convex
    geom this is ``r' - depth``, depth being the contact point's distance to the geom's surface.
(b) *coverage*: the fraction of the collision surface (area-weighted samples of the union's
    surface: parts of one geom buried in another are left out) within ``coverage_tol`` (2 mm) of
    the envelope, samples inside it included; and the fraction strictly inside it.
(c) *outside*: for area-weighted samples of the envelope's surface (the union's surface, buried
    parts left out), the distance outside the collision geometry, on the grasping faces: envelope
    samples whose outward normal lies within ``grasp_cone_deg`` (45 degrees) of the grasping
    direction of the link they belong to (the body of the nearest collision geom). The palm body,
    and bodies fixed to it, grasp along the palm's approach axis; a finger body grasps towards the
    grasp centre (palm centre plus 4 cm along the approach axis) as seen at the init angles, with
    the component along the body's long axis removed, and the direction moves with the body;
    bodies above the palm (a forearm, a wrist) and bodies without geoms have no grasping face.
    Reported as max and 95th percentile (area-weighted), also over all faces.
(d) palm touch points (contacts on the palm frame): their depth below the palm's collision surface
    along the approach axis (found by bisection of the signed distance along the ray), and the
    reach ``r' - depth`` along that axis.

Everything is computed per configuration; the report keeps the worst configuration's value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import mujoco
import numpy as np
import torch

from g4g_torch.hand.checks import collision_geoms, random_configurations
from g4g_torch.hand.geometry import fibonacci_sphere, geom_mesh
from g4g_torch.hand.model import HandModel

__all__ = ["EnvelopeThresholds", "ContactReach", "PalmPoint", "LinkEnvelope", "EnvelopeReport",
           "CollisionGeometry", "collision_geometry", "ball_reach", "measure_envelope", "default_configurations"]


@dataclass(frozen=True)
class EnvelopeThresholds:
    """What a shipped hand must meet (tests/test_envelope.py)."""
    contact_reach_m: float = 0.002  #: every contact's reach beyond the collision geometry
    coverage_tol_m: float = 0.002  #: a surface sample is covered within this of the envelope
    coverage: float = 0.95  #: fraction of the collision surface covered (within coverage_tol_m)
    outside_grasp_max_m: float = 0.003  #: envelope outside the geometry on grasping faces, max
    #: slack of the sampled measures (surface samples, sphere directions): 0.05 mm
    tolerance_m: float = 5e-5


# ---------------------------------------------------------------------------------------------
# collision geometry as exact signed distance functions


@dataclass
class CollisionGeometry:
    """The colliding geoms at one configuration, in the base frame."""
    ids: List[int]  #: MuJoCo geom ids
    types: List[int]  #: mjtGeom
    sizes: np.ndarray  #: (G, 3)
    rot: np.ndarray  #: (G, 3, 3) geom frame in the base frame
    pos: np.ndarray  #: (G, 3)
    bodies: List[str]  #: body name of each geom
    meshes: Dict[int, object] = field(default_factory=dict)  #: geom index -> trimesh (mesh geoms)

    def sdf_each(self, p: np.ndarray) -> np.ndarray:
        """(N, G) signed distance of points (N, 3) to each geom (negative inside)."""
        out = np.empty((p.shape[0], len(self.ids)))
        G = mujoco.mjtGeom
        for g, (t, s) in enumerate(zip(self.types, self.sizes)):
            q = (p - self.pos[g]) @ self.rot[g]  # geom coordinates
            if t == G.mjGEOM_SPHERE:
                d = np.linalg.norm(q, axis=1) - s[0]
            elif t == G.mjGEOM_CAPSULE:
                z = np.clip(q[:, 2], -s[1], s[1])
                d = np.sqrt(q[:, 0] ** 2 + q[:, 1] ** 2 + (q[:, 2] - z) ** 2) - s[0]
            elif t == G.mjGEOM_CYLINDER:
                dd = np.stack([np.hypot(q[:, 0], q[:, 1]) - s[0], np.abs(q[:, 2]) - s[1]], 1)
                d = np.minimum(dd.max(1), 0) + np.linalg.norm(np.maximum(dd, 0), axis=1)
            elif t == G.mjGEOM_BOX:
                dd = np.abs(q) - s[:3]
                d = np.minimum(dd.max(1), 0) + np.linalg.norm(np.maximum(dd, 0), axis=1)
            elif t == G.mjGEOM_ELLIPSOID:  # a bound that is exact on the surface
                k0 = np.linalg.norm(q / s[:3], axis=1)
                k1 = np.linalg.norm(q / s[:3] ** 2, axis=1)
                d = k0 * (k0 - 1.0) / np.maximum(k1, 1e-12)
            else:  # mesh
                import trimesh

                d = -trimesh.proximity.signed_distance(self.meshes[g], q)
            out[:, g] = d
        return out

    def sdf(self, p: np.ndarray) -> np.ndarray:
        """(N,) signed distance to the union of the geoms."""
        return self.sdf_each(p).min(1)

    def _sdf_one(self, p: np.ndarray, g: int) -> np.ndarray:
        sub = CollisionGeometry([self.ids[g]], [self.types[g]], self.sizes[g:g + 1], self.rot[g:g + 1],
                                self.pos[g:g + 1], [self.bodies[g]],
                                {0: self.meshes[g]} if g in self.meshes else {})
        return sub.sdf_each(p)[:, 0]

    def project(self, p: np.ndarray, g: int, steps: int = 2) -> np.ndarray:
        """Points near geom g's surface (samples of its polygonal mesh) moved onto it."""
        if self.types[g] in (mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_MESH):
            return p
        h = 1e-6
        for _ in range(steps):
            d = self._sdf_one(p, g)
            grad = np.stack([(self._sdf_one(p + h * e, g) - self._sdf_one(p - h * e, g)) / (2 * h)
                             for e in np.eye(3)], 1)
            grad /= np.maximum(np.linalg.norm(grad, axis=1, keepdims=True), 1e-12)
            p = p - d[:, None] * grad
        return p


def _kinematics(hand: HandModel, q: np.ndarray):
    m = hand.config.mj_model
    d = mujoco.MjData(m)
    tree = hand.tree
    q_all = tree.mimic_matrix @ np.asarray(q, dtype=float) + tree.mimic_offset
    d.qpos[:] = m.qpos0
    for k, j in enumerate(tree.mj_joint_ids):
        d.qpos[m.jnt_qposadr[j]] = q_all[k]
    mujoco.mj_kinematics(m, d)
    b = tree.base_body_id
    return m, d, d.xmat[b].reshape(3, 3).copy(), d.xpos[b].copy()


def collision_geometry(hand: HandModel, q: np.ndarray) -> CollisionGeometry:
    """The hand's colliding geoms at joint angles q, in the base frame."""
    m, d, Rb, pb = _kinematics(hand, q)
    ids = collision_geoms(hand)
    rot = np.stack([Rb.T @ d.geom_xmat[g].reshape(3, 3) for g in ids]) if ids else np.zeros((0, 3, 3))
    pos = np.stack([Rb.T @ (d.geom_xpos[g] - pb) for g in ids]) if ids else np.zeros((0, 3))
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) for g in ids]
    meshes = {i: geom_mesh(m, g) for i, g in enumerate(ids) if int(m.geom_type[g]) == mujoco.mjtGeom.mjGEOM_MESH}
    return CollisionGeometry(ids, [int(m.geom_type[g]) for g in ids], np.array([m.geom_size[g] for g in ids]),
                             rot, pos, names, meshes)


def _surface_samples(hand: HandModel, geo: CollisionGeometry, n: int, seed: int):
    """Area-weighted samples (P,3) of every geom's surface with the index of their geom (P,)."""
    import trimesh

    m = hand.config.mj_model
    meshes = []
    for i, g in enumerate(geo.ids):
        tm = geom_mesh(m, g)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = geo.rot[i], geo.pos[i]
        tm.apply_transform(T)
        meshes.append(tm)
    total = sum(tm.area for tm in meshes)
    pts, idx = [], []
    for i, tm in enumerate(meshes):
        k = max(1, int(round(n * tm.area / total)))
        p, _ = trimesh.sample.sample_surface(tm, k, seed=seed + i)
        pts.append(geo.project(np.asarray(p), i))
        idx.append(np.full(len(p), i))
    return np.concatenate(pts), np.concatenate(idx)


# ---------------------------------------------------------------------------------------------
# the point set's envelope


def _cdist(p: torch.Tensor, c: np.ndarray) -> np.ndarray:
    return torch.cdist(p, torch.as_tensor(c, dtype=torch.float64), compute_mode="donot_use_mm_for_euclid_dist").numpy()


def _frame_from_axis(u: np.ndarray) -> np.ndarray:
    """(3,3) rotation whose first column is the unit vector u."""
    a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e2 = np.cross(u, a)
    e2 /= np.linalg.norm(e2)
    return np.stack([u, e2, np.cross(u, e2)], 1)


@dataclass
class _PointSet:
    centres: np.ndarray  # (K,3)
    radii: np.ndarray  # (K,)
    foci: np.ndarray  # (L,2,3)
    b: np.ndarray  # (L,)
    contacts: np.ndarray  # (K',3)
    contact_radii: np.ndarray

    def inside_each(self, p: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(N, K+L) bool: p inside primitive (by more than margin, along the implicit function)."""
        cols = []
        pt = torch.as_tensor(p, dtype=torch.float64)
        if len(self.radii):
            cols.append((_cdist(pt, self.centres) < self.radii - margin))
        if len(self.b):
            f0, f1 = self.foci[:, 0], self.foci[:, 1]
            A = np.sqrt(self.b ** 2 + (np.linalg.norm(f1 - f0, axis=-1) / 2) ** 2)
            cols.append((_cdist(pt, f0) + _cdist(pt, f1)) < 2 * A - 2 * margin)
        return np.concatenate(cols, 1)

    def distance_outside(self, p: np.ndarray, n_theta: int = 256) -> np.ndarray:
        """(N,) distance of points to the envelope, 0 inside (ellipsoids: to the meridian
        ellipse sampled at n_theta points, error below 0.01 mm at hand scales)."""
        d = np.full(p.shape[0], np.inf)
        if len(self.radii):
            d = np.minimum(d, (_cdist(torch.as_tensor(p, dtype=torch.float64), self.centres) - self.radii).min(1))
        if len(self.b):
            f0, f1 = self.foci[:, 0], self.foci[:, 1]
            mid, half = (f0 + f1) / 2, (f1 - f0) / 2
            c = np.maximum(np.linalg.norm(half, axis=-1), 1e-12)
            u = half / c[:, None]
            A = np.sqrt(self.b ** 2 + c ** 2)
            th = np.linspace(0, math.pi / 2, n_theta)
            ex, ey = A[:, None] * np.cos(th), self.b[:, None] * np.sin(th)  # (L,T)
            inside = self.inside_each(p)[:, len(self.radii):].any(1)
            todo = np.nonzero(~inside)[0]
            d[inside] = 0.0
            ext, eyt = torch.as_tensor(ex), torch.as_tensor(ey)
            mid_t, u_t = torch.as_tensor(mid), torch.as_tensor(u)
            for s in range(0, todo.size, 512):
                ii = todo[s:s + 512]
                rel = torch.as_tensor(p[ii])[:, None] - mid_t[None]  # (U,L,3)
                ax = (rel * u_t).sum(-1)
                rho = (rel - ax[..., None] * u_t).norm(dim=-1)
                dd = torch.sqrt((ax.abs()[..., None] - ext) ** 2 + (rho[..., None] - eyt) ** 2).amin(-1).amin(-1)
                d[ii] = np.minimum(d[ii], dd.numpy())
        return np.maximum(d, 0.0)

    def surface_samples(self, per_m2: float = 2.0e6, max_per: int = 3000):
        """Area-weighted samples of the union's surface: points (P,3), outward normals (P,3),
        area weights (P,) and the primitive index (P,); buried samples are left out. At most
        max_per samples per primitive (the weights keep the statistics area-weighted)."""
        pts, nrm, w, idx = [], [], [], []
        for k, (c, r) in enumerate(zip(self.centres, self.radii)):
            n = min(max_per, max(32, int(per_m2 * 4 * math.pi * r * r)))
            u = fibonacci_sphere(n)
            pts.append(c + r * u)
            nrm.append(u)
            w.append(np.full(n, 4 * math.pi * r * r / n))
            idx.append(np.full(n, k))
        K = len(self.radii)
        for l in range(len(self.b)):
            f0, f1 = self.foci[l]
            c = np.linalg.norm(f1 - f0) / 2
            bl = self.b[l]
            A = math.sqrt(bl * bl + c * c)
            R = _frame_from_axis((f1 - f0) / max(2 * c, 1e-12))
            area = 4 * math.pi * ((A * A * bl * bl * 2 + bl ** 4) / 3) ** 0.5  # Knud Thomsen-like estimate
            n = min(max_per, max(64, int(per_m2 * area)))
            u = fibonacci_sphere(n)
            M = np.array([A, bl, bl])
            local = u * M
            jac = A * bl * bl * np.linalg.norm(u / M, axis=1)  # area element of the map
            g = local / M ** 2
            pts.append((f0 + f1) / 2 + local @ R.T)
            nrm.append((g / np.linalg.norm(g, axis=1, keepdims=True)) @ R.T)
            w.append(jac * (4 * math.pi / n))
            idx.append(np.full(n, K + l))
        P, N, W, I = (np.concatenate(x) for x in (pts, nrm, w, idx))
        ins = self.inside_each(P, margin=1e-7)
        ins[np.arange(len(I)), I] = False
        keep = ~ins.any(1)
        return P[keep], N[keep], W[keep], I[keep]


def ball_reach(geo: CollisionGeometry, p: np.ndarray, r: float, directions: int = 1000, rounds: int = 6,
               geoms: Optional[Sequence[int]] = None) -> float:
    """Largest signed distance to the geometry (to ``geoms`` of it, when given) of the points of the
    sphere of radius r around p: Fibonacci directions, then rounds of local refinement around the
    best ones (the maximum may lie on a crease where two geoms meet)."""
    def val(u):
        d = geo.sdf_each(p + r * u)
        return (d if geoms is None else d[:, list(geoms)]).min(1)

    u = fibonacci_sphere(directions)
    v = val(u)
    rng = np.random.default_rng(0)
    step = 2.0 / math.sqrt(directions)
    for _ in range(rounds):
        best = u[np.argsort(-v)[:8]]
        cand = (best[:, None] + step * rng.standard_normal((8, 32, 3))).reshape(-1, 3)
        cand /= np.linalg.norm(cand, axis=1, keepdims=True)
        u = np.concatenate([best, cand])
        v = val(u)
        step /= 2
    return float(v.max())


def _point_set(h64: HandModel, q: np.ndarray) -> _PointSet:
    with torch.no_grad():
        ps = h64(torch.zeros(1, 3, dtype=torch.float64), torch.eye(3, dtype=torch.float64)[None],
                 torch.as_tensor(np.asarray(q, dtype=float))[None])
    return _PointSet(ps.spheres[0].numpy(), ps.sphere_radii.numpy(), ps.foci[0].numpy(),
                     ps.ellipsoid_radii.numpy(), ps.contacts[0].numpy(), ps.contact_radii.numpy())


# ---------------------------------------------------------------------------------------------
# grasping directions


def _palm_bodies(hand: HandModel) -> Sequence[str]:
    """The palm frame's body and the bodies rigidly fixed to it (no joint in between)."""
    tree = hand.tree
    if hand.config.palm is None:
        return [tree.base]
    m = hand.config.mj_model
    palm = tree.frame_body[hand.config.palm.frame]
    out = [palm]
    for b in tree.body_parent:
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b)
        if b != palm and int(m.body_jntnum[bid]) == 0:
            p = tree.body_parent.get(b)
            while p is not None and p != palm:
                pid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, p)
                if int(m.body_jntnum[pid]):
                    break
                p = tree.body_parent.get(p)
            if p == palm:
                out.append(b)
    return out


def _ancestors(tree, b: str) -> List[str]:
    out = []
    p = tree.body_parent.get(b)
    while p is not None:
        out.append(p)
        p = tree.body_parent.get(p)
    return out


class _GraspDirections:
    """Per body, its grasping direction (unit, body frame), or None (no grasping face)."""

    def __init__(self, hand: HandModel):
        tree = hand.tree
        m, d, Rb, pb = _kinematics(hand, hand.q_init.detach().cpu().double().numpy())
        palm_bodies = set(_palm_bodies(hand))
        if hand.config.palm is not None:
            palm_body = tree.frame_body[hand.config.palm.frame]
            pid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, palm_body)
            Rp = Rb.T @ d.xmat[pid].reshape(3, 3)
            _, centre = hand.palm_pose(hand.q_init.unsqueeze(0))
            approach = Rp @ np.array(hand.config.palm.approach_vector())
            target = centre[0].detach().cpu().double().numpy() + 0.04 * approach
        else:
            palm_body, approach = tree.base, np.array([0.0, 0, 1])
            target = np.zeros(3)
        above = set(_ancestors(tree, palm_body))
        self.local: Dict[str, Optional[np.ndarray]] = {}
        gids = collision_geoms(hand)
        for b in tree.body_parent:
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b)
            Rbody = Rb.T @ d.xmat[bid].reshape(3, 3)
            if b in above:
                self.local[b] = None
                continue
            if b in palm_bodies:
                self.local[b] = Rbody.T @ approach
                continue
            mine = [g for g in gids if int(m.geom_bodyid[g]) == bid]
            if not mine:
                self.local[b] = None
                continue
            # long axis and centroid of the body's geoms: geom centres and capsule/box extents
            pts = []
            for g in mine:
                c = Rb.T @ (d.geom_xpos[g] - pb)
                Rg = Rb.T @ d.geom_xmat[g].reshape(3, 3)
                s = m.geom_size[g]
                t = int(m.geom_type[g])
                pts.append(c)
                if t in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
                    pts += [c + s[1] * Rg[:, 2], c - s[1] * Rg[:, 2]]
                elif t == mujoco.mjtGeom.mjGEOM_BOX:
                    k = int(np.argmax(s[:3]))
                    pts += [c + s[k] * Rg[:, k], c - s[k] * Rg[:, k]]
            pts = np.array(pts)
            cen = pts.mean(0)
            v = target - cen
            if len(pts) > 1 and np.ptp(pts, axis=0).max() > 1e-6:
                ax = np.linalg.svd(pts - cen)[2][0]
                v = v - (v @ ax) * ax
            nv = np.linalg.norm(v)
            self.local[b] = None if nv < 1e-9 else Rbody.T @ (v / nv)

    def world(self, hand: HandModel, q: np.ndarray) -> Dict[str, Optional[np.ndarray]]:
        m, d, Rb, _ = _kinematics(hand, q)
        out = {}
        for b, v in self.local.items():
            if v is None:
                out[b] = None
            else:
                bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b)
                out[b] = (Rb.T @ d.xmat[bid].reshape(3, 3)) @ v
        return out


# ---------------------------------------------------------------------------------------------
# the report


@dataclass
class ContactReach:
    """(a) one contact point, worst over the configurations."""
    index: int
    frame: str
    body: str
    radius_m: float  #: r'
    depth_m: float  #: distance of the contact point inside the collision geometry (negative: outside)
    reach_m: float  #: largest distance outside the collision geometry of a point of its touching ball
    palm: bool  #: on the palm frame (a palm touch point)


@dataclass
class PalmPoint:
    """(d) a palm touch point, worst over the configurations."""
    index: int
    depth_along_approach_m: float  #: distance below the palm's collision surface along the approach axis
    reach_along_approach_m: float  #: r' - depth along the approach axis
    depth_m: float  #: distance to the nearest collision surface


@dataclass
class LinkEnvelope:
    """(b), (c) for one body (worst configuration for fractions, max over configurations otherwise)."""
    body: str
    grasping: bool  #: has a grasping direction
    coverage: float = 1.0  #: surface fraction within coverage_tol of the envelope
    max_gap_m: float = 0.0  #: largest distance of a surface sample to the envelope
    outside_grasp_max_m: float = 0.0
    outside_grasp_p95_m: float = 0.0
    outside_all_max_m: float = 0.0


@dataclass
class EnvelopeReport:
    name: str
    configurations: int
    coverage_tol_m: float
    contacts: List[ContactReach]
    palm_points: List[PalmPoint]
    coverage: float  #: (b) worst configuration's fraction within coverage_tol
    coverage_inside: float  #: worst configuration's fraction strictly inside the envelope
    max_gap_m: float  #: largest distance of a surface sample to the envelope
    outside_grasp_max_m: float  #: (c) on grasping faces, max over configurations
    outside_grasp_p95_m: float  #: (c) area-weighted 95th percentile, max over configurations
    outside_all_max_m: float  #: all envelope faces
    outside_all_p95_m: float
    outside_5mm_fraction: float  #: area fraction of the envelope more than 5 mm outside (worst config)
    links: Dict[str, LinkEnvelope]

    @property
    def max_contact_reach_m(self) -> float:
        return max(c.reach_m for c in self.contacts)

    def failures(self, t: EnvelopeThresholds = EnvelopeThresholds()) -> List[str]:
        f = []
        for c in self.contacts:
            if c.reach_m > t.contact_reach_m + t.tolerance_m:
                f.append(f"contact {c.index} ({c.frame}) reaches {1e3 * c.reach_m:.2f} mm beyond the collision "
                         f"geometry > {1e3 * t.contact_reach_m:.1f} mm")
        if self.coverage < t.coverage:
            worst = sorted(self.links.values(), key=lambda v: v.coverage)[:3]
            f.append(f"coverage {self.coverage:.3f} < {t.coverage} (worst links: "
                     + ", ".join(f"{v.body} {v.coverage:.2f}" for v in worst) + ")")
        if self.outside_grasp_max_m > t.outside_grasp_max_m + t.tolerance_m:
            worst = sorted(self.links.values(), key=lambda v: -v.outside_grasp_max_m)[:3]
            f.append(f"envelope {1e3 * self.outside_grasp_max_m:.2f} mm outside on a grasping face > "
                     f"{1e3 * t.outside_grasp_max_m:.1f} mm (worst links: "
                     + ", ".join(f"{v.body} {1e3 * v.outside_grasp_max_m:.1f}" for v in worst) + ")")
        return f

    def summary(self) -> str:
        lines = [f"{self.name}: {self.configurations} configurations",
                 "  (a) contact reach (mm): " + ", ".join(f"{c.frame} {1e3 * c.reach_m:.2f}" for c in self.contacts),
                 f"  (b) coverage within {1e3 * self.coverage_tol_m:.0f} mm {self.coverage:.3f}, strictly inside "
                 f"{self.coverage_inside:.3f}, max gap {1e3 * self.max_gap_m:.1f} mm",
                 f"  (c) outside on grasping faces: max {1e3 * self.outside_grasp_max_m:.2f} mm, p95 "
                 f"{1e3 * self.outside_grasp_p95_m:.2f} mm; all faces: max {1e3 * self.outside_all_max_m:.2f}, "
                 f"p95 {1e3 * self.outside_all_p95_m:.2f} mm; >5 mm outside {100 * self.outside_5mm_fraction:.0f} %",
                 "  (d) palm points: " + ", ".join(
                     f"#{p.index} depth {1e3 * p.depth_along_approach_m:.2f} mm, reach {1e3 * p.reach_along_approach_m:.2f} mm"
                     for p in self.palm_points)]
        for v in self.links.values():
            lines.append(f"    {v.body:24s} cov {v.coverage:.3f} gap {1e3 * v.max_gap_m:5.1f}  out(grasp) max "
                         f"{1e3 * v.outside_grasp_max_m:5.2f} p95 {1e3 * v.outside_grasp_p95_m:5.2f}  out(all) max "
                         f"{1e3 * v.outside_all_max_m:5.2f}" + ("" if v.grasping else "  (no grasping face)"))
        return "\n".join(lines)


def _wquantile(x: np.ndarray, w: np.ndarray, q: float) -> float:
    if x.size == 0:
        return 0.0
    o = np.argsort(x)
    cw = np.cumsum(w[o])
    return float(x[o][min(np.searchsorted(cw, q * cw[-1]), x.size - 1)])


def default_configurations(hand: HandModel, n_random: int = 4, seed: int = 0) -> np.ndarray:
    """Zero joints (clipped to the limits), the init angles and n_random uniform ones."""
    zero = np.clip(np.zeros(hand.dof), hand.tree.lower, hand.tree.upper)
    q0 = hand.q_init.detach().cpu().double().numpy()
    return np.concatenate([zero[None], q0[None], random_configurations(hand, n_random, seed)])


def measure_envelope(hand: HandModel, configurations: Optional[np.ndarray] = None, n_surface: int = 8000,
                     envelope_density: float = 2.0e6, coverage_tol: float = 0.002, grasp_cone_deg: float = 45.0,
                     ball_directions: int = 1000, seed: int = 0) -> EnvelopeReport:
    """Measure (a)-(d) (module docstring) at the configurations (default:
    :func:`default_configurations`), against the MJCF collision geoms.

    Args:
        n_surface: collision-surface samples per configuration.
        envelope_density: envelope-surface samples per square metre.
        coverage_tol: a surface sample within this of the envelope counts as covered (m).
        grasp_cone_deg: an envelope sample is on a grasping face when its outward normal is within
            this angle of its link's grasping direction.
        ball_directions: directions sampled on each contact's touching ball (then refined locally).
    """
    if configurations is None:
        configurations = default_configurations(hand, seed=seed)
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    h64 = HandModel(hand.config, dtype=torch.float64)
    dirs = _GraspDirections(hand)
    cfg = hand.config
    palm_frame = cfg.palm.frame if cfg.palm is not None else None
    palm_bodies = set(_palm_bodies(hand))
    cos_cone = math.cos(math.radians(grasp_cone_deg))
    tb = hand.tree.frame_body

    contacts = [ContactReach(i, c.frame, tb[c.frame], c.radius, math.inf, -math.inf, c.frame == palm_frame)
                for i, c in enumerate(cfg.contacts)]
    palm_pts = {i: PalmPoint(i, math.inf, -math.inf, math.inf) for i, c in enumerate(cfg.contacts)
                if c.frame == palm_frame}
    links: Dict[str, LinkEnvelope] = {}
    cov_worst = inside_worst = 1.0
    gap = og_max = og_p95 = oa_max = oa_p95 = o5 = 0.0
    for ci, q in enumerate(configurations):
        geo = collision_geometry(hand, q)
        ps = _point_set(h64, q)
        gdir = dirs.world(hand, q)
        # (a) contacts
        for c in contacts:
            p = ps.contacts[c.index]
            depth = -float(geo.sdf(p[None])[0])
            reach = ball_reach(geo, p, c.radius_m, ball_directions)
            c.depth_m = min(c.depth_m, depth)
            c.reach_m = max(c.reach_m, reach)
        # (d) palm touch points: depth along the approach axis
        if palm_pts:
            R, _ = h64.palm_pose(torch.as_tensor(q)[None])
            a = R[0].numpy() @ np.array(cfg.palm.approach_vector())
            pidx = [k for k, b in enumerate(geo.bodies) if b in palm_bodies]
            for i, pp in palm_pts.items():
                p = ps.contacts[i]

                def f(s):
                    return float(geo.sdf_each((p + s * a)[None])[0, pidx].min()) if pidx else 1.0

                lo, hi = 0.0, 0.1
                if f(lo) >= 0:
                    depth = -float(geo.sdf(p[None])[0])
                else:
                    for _ in range(50):
                        mid = (lo + hi) / 2
                        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
                    depth = hi
                pp.depth_along_approach_m = min(pp.depth_along_approach_m, depth)
                pp.reach_along_approach_m = max(pp.reach_along_approach_m, cfg.contacts[i].radius - depth)
                pp.depth_m = min(pp.depth_m, -float(geo.sdf(p[None])[0]))
        # (b) coverage of the union's surface
        S, gi = _surface_samples(hand, geo, n_surface, seed + 1000 * ci)
        keep = geo.sdf(S) > -1e-5
        S, gi = S[keep], gi[keep]
        dist = ps.distance_outside(S)
        covered = dist <= coverage_tol
        cov_worst = min(cov_worst, float(covered.mean()))
        inside_worst = min(inside_worst, float((dist <= 0).mean()))
        gap = max(gap, float(dist.max()) if dist.size else 0.0)
        sb = np.array([geo.bodies[g] for g in gi])
        for b in np.unique(sb):
            lk = links.setdefault(b, LinkEnvelope(b, dirs.local.get(b) is not None))
            sel = sb == b
            lk.coverage = min(lk.coverage, float(covered[sel].mean()))
            lk.max_gap_m = max(lk.max_gap_m, float(dist[sel].max()))
        # (c) envelope outside the collision geometry
        P, N, W, _ = ps.surface_samples(envelope_density)
        sd_each = geo.sdf_each(P)
        out = np.maximum(sd_each.min(1), 0.0)
        owner = np.array(geo.bodies)[sd_each.argmin(1)]
        grasp = np.zeros(len(P), dtype=bool)
        for b in np.unique(owner):
            g = gdir.get(b)
            if g is not None:
                sel = owner == b
                grasp[sel] = N[sel] @ g >= cos_cone
        oa_max = max(oa_max, float(out.max()))
        oa_p95 = max(oa_p95, _wquantile(out, W, 0.95))
        o5 = max(o5, float(W[out > 0.005].sum() / W.sum()))
        if grasp.any():
            og_max = max(og_max, float(out[grasp].max()))
            og_p95 = max(og_p95, _wquantile(out[grasp], W[grasp], 0.95))
        for b in np.unique(owner):
            lk = links.setdefault(b, LinkEnvelope(b, dirs.local.get(b) is not None))
            sel = owner == b
            lk.outside_all_max_m = max(lk.outside_all_max_m, float(out[sel].max()))
            sg = sel & grasp
            if sg.any():
                lk.outside_grasp_max_m = max(lk.outside_grasp_max_m, float(out[sg].max()))
                lk.outside_grasp_p95_m = max(lk.outside_grasp_p95_m, _wquantile(out[sg], W[sg], 0.95))
    return EnvelopeReport(hand.name, len(configurations), coverage_tol, contacts, list(palm_pts.values()),
                          cov_worst, inside_worst, gap, og_max, og_p95, oa_max, oa_p95, o5, links)
