"""Checks of a hand description: FK against MuJoCo, point-set coverage, and the reference model.

All checks run on the CPU in float64. They back ``g4g robots check NAME`` and the tests.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional

import mujoco
import numpy as np
import torch
import trimesh

from g4g_torch.hand.fk import FusedFK
from g4g_torch.hand.model import HandModel
from g4g_torch.hand.kinematics import build_kinematic_tree, default_base, load_mj_model
from g4g_torch.hand.registry import reference_dir

__all__ = ["fk_error", "sample_collision_surface", "coverage", "reference_errors", "robot_check",
           "random_configurations", "CheckThresholds"]


@dataclass(frozen=True)
class CheckThresholds:
    fk_max_error_m: float = 1e-5  #: FK vs mj_kinematics, any body (m)
    reference_max_error_mm: float = 1.0  #: joint anchors vs the reference model (mm)
    reference_max_error_rad: float = 0.01  #: joint axes and limits vs the reference model (rad)
    coverage: float = 0.95  #: fraction of collision-surface samples inside the point set
    max_gap_m: float = 0.005  #: largest distance of an uncovered sample to the point set (m)


def random_configurations(hand: HandModel, n: int, seed: int = 0) -> np.ndarray:
    """(n, M) joint angles drawn uniformly within the limits."""
    rng = np.random.default_rng(seed)
    lo, hi = hand.tree.lower, hand.tree.upper
    return rng.uniform(lo, hi, size=(n, len(lo)))


def _set_qpos(m: mujoco.MjModel, d: mujoco.MjData, hand: HandModel, q_act: np.ndarray):
    tree = hand.tree
    q_all = tree.mimic_matrix @ q_act + tree.mimic_offset
    d.qpos[:] = m.qpos0
    for k, j in enumerate(tree.mj_joint_ids):
        d.qpos[m.jnt_qposadr[j]] = q_all[k]
    mujoco.mj_kinematics(m, d)


def _base_pose(d: mujoco.MjData, base_id: int):
    return d.xmat[base_id].reshape(3, 3).copy(), d.xpos[base_id].copy()


def fk_error(hand: HandModel, n: int = 1000, seed: int = 0, fk: Optional[str] = None) -> Dict[str, float]:
    """Largest FK error against ``mujoco.mj_kinematics`` on the same file.

    Every body and site below the base is compared, in the base frame, over ``n`` random
    configurations within the limits. ``fk``: ``"fused"`` (:class:`g4g_torch.hand.fk.FusedFK`) or
    ``"pk"`` (pytorch-kinematics' evaluator); default: the one the hand uses.

    Returns:
        dict with ``position_m`` and ``rotation_rad``.
    """
    m = hand.config.mj_model
    d = mujoco.MjData(m)
    tree = hand.tree
    chain = copy.deepcopy(tree.chain).to(dtype=torch.float64)
    Q = random_configurations(hand, n, seed)
    q_all = Q @ tree.mimic_matrix.T + tree.mimic_offset
    names = [f for f in tree.frame_body]
    fk = hand.fk_backend if fk is None else fk
    with torch.no_grad():
        th = torch.as_tensor(q_all[:, tree.pk_order])
        if fk == "fused":
            T = FusedFK(chain, tree.base, names)(th).transpose(0, 1).numpy()  # (F,B,4,4)
        elif fk == "pk":
            T = chain.forward_kinematics_tensor(th)[chain.get_frame_indices(*names)].numpy()
        else:
            raise ValueError(f"fk must be 'fused' or 'pk', got {fk!r}")
    bodies, sites = [], []
    for fi, f in enumerate(names):
        if f in tree.site_frames:
            sites.append((fi, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, tree.site_frames[f])))
        else:
            bodies.append((fi, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f)))
    perr = rerr = 0.0
    for i in range(n):
        _set_qpos(m, d, hand, Q[i])
        Rb, pb = _base_pose(d, tree.base_body_id)
        for fi, bid in bodies:
            p = Rb.T @ (d.xpos[bid] - pb)
            R = Rb.T @ d.xmat[bid].reshape(3, 3)
            perr = max(perr, float(np.abs(T[fi, i, :3, 3] - p).max()))
            rerr = max(rerr, _rot_angle(T[fi, i, :3, :3].T @ R))
        for fi, sid in sites:
            p = Rb.T @ (d.site_xpos[sid] - pb)
            perr = max(perr, float(np.abs(T[fi, i, :3, 3] - p).max()))
    return {"position_m": perr, "rotation_rad": rerr}


def _rot_angle(R: np.ndarray) -> float:
    return float(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))))


_SURFACE_TYPES = {int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE,
                                    mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_BOX,
                                    mujoco.mjtGeom.mjGEOM_ELLIPSOID, mujoco.mjtGeom.mjGEOM_MESH)}


def _geom_mesh(m: mujoco.MjModel, g: int) -> Optional[trimesh.Trimesh]:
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


def collision_geoms(hand: HandModel) -> List[int]:
    """Ids of the colliding geoms (contype or conaffinity set) on bodies below the base."""
    m = hand.config.mj_model
    bodies = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in hand.tree.body_parent}
    return [g for g in range(m.ngeom)
            if int(m.geom_bodyid[g]) in bodies and (m.geom_contype[g] or m.geom_conaffinity[g])
            and int(m.geom_type[g]) in _SURFACE_TYPES]


def sample_collision_surface(hand: HandModel, q: np.ndarray, n: int = 20000, seed: int = 0) -> np.ndarray:
    """Area-weighted samples on the collision geoms' surfaces at joint angles q, base frame.

    Returns:
        (n', 3) points, n' close to n.
    """
    m = hand.config.mj_model
    d = mujoco.MjData(m)
    _set_qpos(m, d, hand, q)
    Rb, pb = _base_pose(d, hand.tree.base_body_id)
    meshes = []
    for g in collision_geoms(hand):
        tm = _geom_mesh(m, g)
        R = d.geom_xmat[g].reshape(3, 3)
        T = np.eye(4)
        T[:3, :3] = Rb.T @ R
        T[:3, 3] = Rb.T @ (d.geom_xpos[g] - pb)
        tm.apply_transform(T)
        meshes.append(tm)
    if not meshes:
        return np.zeros((0, 3))
    total = sum(tm.area for tm in meshes)
    pts = []
    for i, tm in enumerate(meshes):
        k = max(1, int(round(n * tm.area / total)))
        p, _ = trimesh.sample.sample_surface(tm, k, seed=seed + i)
        pts.append(p)
    return np.concatenate(pts, 0)


def _inside_point_set(p: torch.Tensor, ps) -> torch.Tensor:
    """(U,) bool: points (U,3) inside a sphere or an ellipsoid of a single-sample point set."""
    inside = torch.zeros(p.shape[0], dtype=torch.bool)
    if ps.spheres.shape[1]:
        inside |= (torch.cdist(p, ps.spheres[0]) <= ps.sphere_radii).any(1)
    if ps.foci.shape[1]:
        f0, f1 = ps.foci[0, :, 0], ps.foci[0, :, 1]
        A = torch.sqrt(ps.ellipsoid_radii ** 2 + ((f1 - f0).norm(dim=-1) / 2) ** 2)
        inside |= (torch.cdist(p, f0) + torch.cdist(p, f1) <= 2 * A).any(1)
    return inside


def _distance_to_point_set(p: torch.Tensor, ps) -> torch.Tensor:
    """Unsigned distance of points (U,3) outside the point set to its nearest primitive.

    Exact for spheres; for ellipsoids the distance to the ellipse in the meridian plane,
    from a dense sampling of the ellipse (error below 0.05 mm at hand scales).
    """
    dists = []
    if ps.spheres.shape[1]:
        c, r = ps.spheres[0], ps.sphere_radii
        dists.append((torch.cdist(p, c) - r).min(dim=1).values)
    if ps.foci.shape[1]:
        f0, f1 = ps.foci[0, :, 0], ps.foci[0, :, 1]
        mid, half = (f0 + f1) / 2, (f1 - f0) / 2
        c = half.norm(dim=-1).clamp_min(1e-12)
        u = half / c.unsqueeze(-1)
        b = ps.ellipsoid_radii
        A = torch.sqrt(b ** 2 + c ** 2)
        th = torch.linspace(0, math.pi / 2, 2048, dtype=p.dtype)
        ex = A.unsqueeze(-1) * torch.cos(th)  # (L,T)
        ey = b.unsqueeze(-1) * torch.sin(th)
        out = []
        for chunk in p.split(256):
            rel = chunk.unsqueeze(1) - mid.unsqueeze(0)  # (U,L,3)
            ax = (rel * u).sum(-1)
            x = ax.abs()
            rho = (rel - ax.unsqueeze(-1) * u).norm(dim=-1)
            out.append(torch.sqrt((x.unsqueeze(-1) - ex) ** 2 + (rho.unsqueeze(-1) - ey) ** 2)
                       .min(-1).values.min(-1).values)
        dists.append(torch.cat(out))
    return torch.stack(dists, 0).min(0).values


def coverage(hand: HandModel, configurations: Optional[np.ndarray] = None, n: int = 20000,
             seed: int = 0) -> Dict[str, float]:
    """How well the spheres and ellipsoids cover the collision geometry.

    Samples the collision surfaces at each configuration (default: zero joints clipped to the
    limits, the init angles, and 20 random configurations); a sample is covered when it is
    inside a sphere or an ellipsoid.

    Returns:
        dict with ``coverage`` (worst configuration's covered fraction), ``mean_coverage``,
        ``max_gap_m`` (largest distance of an uncovered sample to the point set) and
        ``configurations``.
    """
    if configurations is None:
        zero = np.clip(np.zeros(hand.dof), hand.tree.lower, hand.tree.upper)
        configurations = np.concatenate([zero[None], hand.q_init.detach().cpu().double().numpy()[None],
                                         random_configurations(hand, 20, seed)])
    h64 = HandModel(hand.config, dtype=torch.float64)
    worst, gap, fracs = 1.0, 0.0, []
    for i, q in enumerate(configurations):
        pts = torch.as_tensor(sample_collision_surface(hand, q, n=n, seed=seed + 1000 * i))
        with torch.no_grad():
            ps = h64(torch.zeros(1, 3, dtype=torch.float64), torch.eye(3, dtype=torch.float64)[None],
                     torch.as_tensor(q)[None])
            inside = _inside_point_set(pts, ps)
            if not bool(inside.all()):
                gap = max(gap, float(_distance_to_point_set(pts[~inside], ps).max()))
        frac = float(inside.double().mean())
        fracs.append(frac)
        worst = min(worst, frac)
    return {"coverage": worst, "mean_coverage": float(np.mean(fracs)), "max_gap_m": gap,
            "configurations": int(len(configurations))}


def reference_errors(hand: HandModel, ref_root: Optional[Path] = None, n: int = 50,
                     seed: int = 0) -> Optional[Dict[str, object]]:
    """Differences of joint origins, axes and limits to the reference model, or None.

    None when the config names no reference or the reference folder is absent. Joint anchors
    and axes are compared in the base frame of each model at ``n`` random configurations.
    """
    spec = hand.config.reference
    if spec is None:
        return None
    root = ref_root if ref_root is not None else reference_dir()
    if root is None or not (Path(root) / spec.model).is_file():
        return None
    rm = load_mj_model(Path(root) / spec.model)
    rbase = spec.base or default_base(rm)
    rtree = build_kinematic_tree(rm, rbase, source=spec.model)
    m = hand.config.mj_model
    ours = hand.joint_names
    theirs = [spec.joints.get(j, j) for j in ours]
    rid = []
    for j, t in zip(ours, theirs):
        k = mujoco.mj_name2id(rm, mujoco.mjtObj.mjOBJ_JOINT, t)
        if k < 0:
            raise ValueError(f"{hand.config.path}: joint {j!r} has no counterpart {t!r} in {spec.model}; "
                             "map it under reference.joints")
        rid.append(k)
    oid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in ours]
    lim = max(max(abs(m.jnt_range[a][0] - rm.jnt_range[b][0]), abs(m.jnt_range[a][1] - rm.jnt_range[b][1]))
              for a, b in zip(oid, rid))
    d, rd = mujoco.MjData(m), mujoco.MjData(rm)
    Q = random_configurations(hand, n, seed)
    pos_err = np.zeros(len(ours))
    ax_err = np.zeros(len(ours))
    for q in np.concatenate([np.clip(np.zeros((1, hand.dof)), hand.tree.lower, hand.tree.upper), Q]):
        _set_qpos(m, d, hand, q)
        rd.qpos[:] = rm.qpos0
        for k, v in zip(rid, q):
            rd.qpos[rm.jnt_qposadr[k]] = v
        mujoco.mj_kinematics(rm, rd)
        Rb, pb = _base_pose(d, hand.tree.base_body_id)
        Rr, pr = _base_pose(rd, rtree.base_body_id)
        for i, (a, b) in enumerate(zip(oid, rid)):
            pa = Rb.T @ (d.xanchor[a] - pb)
            pr_ = Rr.T @ (rd.xanchor[b] - pr)
            aa = Rb.T @ d.xaxis[a]
            ab = Rr.T @ rd.xaxis[b]
            pos_err[i] = max(pos_err[i], float(np.linalg.norm(pa - pr_)))
            ax_err[i] = max(ax_err[i], float(math.acos(max(-1.0, min(1.0, float(aa @ ab))))))
    return {
        "model": spec.model,
        "max_error_mm": float(pos_err.max() * 1000.0),
        "max_error_rad": float(max(ax_err.max(), lim)),
        "axis_max_error_rad": float(ax_err.max()),
        "limit_max_error_rad": float(lim),
        "per_joint": {j: {"anchor_mm": float(p * 1000), "axis_rad": float(a)} for j, p, a in zip(ours, pos_err, ax_err)},
    }


def robot_check(hand: HandModel, fk_samples: int = 1000, coverage_samples: int = 20000,
                thresholds: CheckThresholds = CheckThresholds()) -> Dict[str, object]:
    """All checks of one hand, as ``g4g robots check`` prints them.

    Returns:
        dict with fk_max_error_m, reference_max_error_mm, reference_max_error_rad (None when
        the reference is absent), coverage, max_gap_m, self_collision_at_init, failures
        (list of strings) and ok.
    """
    fk = fk_error(hand, n=fk_samples)
    cov = coverage(hand, n=coverage_samples)
    ref = reference_errors(hand)
    sc = self_collision_at_init(hand)
    out = {
        "name": hand.name,
        "dof": hand.dof,
        "fk_max_error_m": fk["position_m"],
        "fk_max_rotation_error_rad": fk["rotation_rad"],
        "reference_max_error_mm": None if ref is None else ref["max_error_mm"],
        "reference_max_error_rad": None if ref is None else ref["max_error_rad"],
        "coverage": cov["coverage"],
        "mean_coverage": cov["mean_coverage"],
        "max_gap_m": cov["max_gap_m"],
        "self_collision_at_init_m": sc,
        "num_spheres": hand.K,
        "num_ellipsoids": hand.L,
        "num_contacts": hand.Kc,
    }
    t = thresholds
    fails = []
    if fk["position_m"] > t.fk_max_error_m:
        fails.append(f"fk_max_error_m {fk['position_m']:.3g} > {t.fk_max_error_m}")
    if ref is not None and ref["max_error_mm"] > t.reference_max_error_mm:
        fails.append(f"reference_max_error_mm {ref['max_error_mm']:.3g} > {t.reference_max_error_mm}")
    if ref is not None and ref["max_error_rad"] > t.reference_max_error_rad:
        fails.append(f"reference_max_error_rad {ref['max_error_rad']:.3g} > {t.reference_max_error_rad}")
    if cov["coverage"] < t.coverage:
        fails.append(f"coverage {cov['coverage']:.3f} < {t.coverage}")
    if cov["max_gap_m"] > t.max_gap_m:
        fails.append(f"max_gap_m {cov['max_gap_m']:.4f} > {t.max_gap_m}")
    out["failures"] = fails
    out["ok"] = not fails
    return out


def self_collision_at_init(hand: HandModel) -> float:
    """Deepest overlap (m, >= 0) of a non-excluded self-collision pair at the init angles."""
    h = HandModel(hand.config, dtype=torch.float64)
    with torch.no_grad():
        ps = h(torch.zeros(1, 3, dtype=torch.float64), torch.eye(3, dtype=torch.float64)[None], h.q_init[None])
    worst = 0.0
    c, r = ps.spheres[0], ps.sphere_radii
    for i, j in h.sphere_pairs.tolist():
        worst = max(worst, float(r[i] + r[j] - (c[i] - c[j]).norm()))
    for l, k in h.ellipsoid_sphere_pairs.tolist():
        f0, f1 = ps.foci[0, l]
        A = torch.sqrt(ps.ellipsoid_radii[l] ** 2 + ((f1 - f0).norm() / 2) ** 2)
        s = (c[k] - f0).norm() + (c[k] - f1).norm() - 2 * A - 2 * r[k]
        worst = max(worst, float(-s) / 2)
    return max(0.0, worst)
