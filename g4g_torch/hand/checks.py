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
from g4g_torch.hand.geometry import fibonacci_sphere, geom_mesh, union_surface_distance
from g4g_torch.hand.model import HandModel
from g4g_torch.hand.kinematics import build_kinematic_tree, default_base, load_mj_model
from g4g_torch.hand.registry import reference_dir

__all__ = ["fk_error", "sample_collision_surface", "coverage", "contact_accuracy", "reference_errors", "robot_check",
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


def collision_geoms(hand: HandModel) -> List[int]:
    """Ids of the colliding geoms (contype or conaffinity set) on bodies below the base."""
    m = hand.config.mj_model
    bodies = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in hand.tree.body_parent}
    return [g for g in range(m.ngeom)
            if int(m.geom_bodyid[g]) in bodies and (m.geom_contype[g] or m.geom_conaffinity[g])
            and int(m.geom_type[g]) in _SURFACE_TYPES]


def _body_meshes(hand: HandModel):
    """(body id, trimesh in the body frame) of every collision surface below the base. MJCF: the
    colliding geoms; URDF: the file's <collision> elements (cached on the config)."""
    cfg = hand.config
    cache = getattr(cfg, "_collision_meshes", None)
    if cache is None:
        from g4g_torch.hand.fit import body_collision_meshes

        m = cfg.mj_model
        by_body, _ = body_collision_meshes(cfg.model_path, m, list(hand.tree.body_parent))
        cache = [(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b), tm) for b, tms in by_body.items() for tm in tms]
        try:
            cfg._collision_meshes = cache
        except AttributeError:  # pragma: no cover
            pass
    return cache


def _sample_surface_labelled(hand: HandModel, q: np.ndarray, n: int = 20000, seed: int = 0):
    """Like :func:`sample_collision_surface`, plus the body id of every sample."""
    m = hand.config.mj_model
    d = mujoco.MjData(m)
    _set_qpos(m, d, hand, q)
    Rb, pb = _base_pose(d, hand.tree.base_body_id)
    meshes, labels = [], []
    if str(hand.config.model_path).lower().endswith(".urdf"):
        for bid, tm0 in _body_meshes(hand):
            tm = tm0.copy()
            T = np.eye(4)
            T[:3, :3] = Rb.T @ d.xmat[bid].reshape(3, 3)
            T[:3, 3] = Rb.T @ (d.xpos[bid] - pb)
            tm.apply_transform(T)
            meshes.append(tm)
            labels.append(bid)
    else:
        for g in collision_geoms(hand):
            tm = geom_mesh(m, g)
            R = d.geom_xmat[g].reshape(3, 3)
            T = np.eye(4)
            T[:3, :3] = Rb.T @ R
            T[:3, 3] = Rb.T @ (d.geom_xpos[g] - pb)
            tm.apply_transform(T)
            meshes.append(tm)
            labels.append(int(m.geom_bodyid[g]))
    if not meshes:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    total = sum(tm.area for tm in meshes)
    pts, lab = [], []
    for i, tm in enumerate(meshes):
        k = max(1, int(round(n * tm.area / total)))
        p, _ = trimesh.sample.sample_surface(tm, k, seed=seed + i)
        pts.append(p)
        lab.append(np.full(len(p), labels[i], dtype=np.int64))
    return np.concatenate(pts, 0), np.concatenate(lab, 0)


def sample_collision_surface(hand: HandModel, q: np.ndarray, n: int = 20000, seed: int = 0) -> np.ndarray:
    """Area-weighted samples on the collision geoms' surfaces at joint angles q, base frame.

    MJCF: the colliding geoms; URDF: the file's ``<collision>`` elements.

    Returns:
        (n', 3) points, n' close to n.
    """
    return _sample_surface_labelled(hand, q, n, seed)[0]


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
        # coarse-to-fine over the ellipse parameter: 65 samples, then 65 more around the best
        # one, as fine as a 4096-sample grid (the official 2048 are a quarter as fine)
        th = torch.linspace(0, math.pi / 2, 65, dtype=p.dtype)
        step = float(th[1] - th[0])
        fine = torch.linspace(-step, step, 65, dtype=p.dtype)
        out = []
        for chunk in p.split(256):
            rel = chunk.unsqueeze(1) - mid.unsqueeze(0)  # (U,L,3)
            ax = (rel * u).sum(-1)
            x = ax.abs()
            rho = (rel - ax.unsqueeze(-1) * u).norm(dim=-1)
            d2 = (x.unsqueeze(-1) - A.unsqueeze(-1) * torch.cos(th)) ** 2 \
                + (rho.unsqueeze(-1) - b.unsqueeze(-1) * torch.sin(th)) ** 2  # (U,L,65)
            t0 = th[d2.argmin(-1)]  # (U,L)
            tt = (t0.unsqueeze(-1) + fine).clamp(0.0, math.pi / 2)  # (U,L,65)
            d2f = (x.unsqueeze(-1) - A.view(1, -1, 1) * torch.cos(tt)) ** 2 \
                + (rho.unsqueeze(-1) - b.view(1, -1, 1) * torch.sin(tt)) ** 2
            out.append(torch.sqrt(torch.minimum(d2f.min(-1).values, d2.min(-1).values)).min(-1).values)
        dists.append(torch.cat(out))
    return torch.stack(dists, 0).min(0).values


#: exact gap distances are computed for at most this many uncovered samples per configuration
#: (those with the largest lower bound, plus a random share), which keeps a poorly covered hand
#: quick to check
GAP_SAMPLES = 256


def _gap_lower_bound(p: torch.Tensor, ps) -> torch.Tensor:
    """A cheap lower bound of the distance to the point set (exact for spheres)."""
    lb = []
    if ps.spheres.shape[1]:
        lb.append((torch.cdist(p, ps.spheres[0]) - ps.sphere_radii).min(1).values)
    if ps.foci.shape[1]:
        f0, f1 = ps.foci[0, :, 0], ps.foci[0, :, 1]
        A = torch.sqrt(ps.ellipsoid_radii ** 2 + ((f1 - f0).norm(dim=-1) / 2) ** 2)
        lb.append(((torch.cdist(p, f0) + torch.cdist(p, f1)) / 2 - A).min(1).values)
    return torch.stack(lb, 0).min(0).values


def coverage(hand: HandModel, configurations: Optional[np.ndarray] = None, n: int = 20000,
             seed: int = 0, progress: bool = False, per_link: bool = False) -> Dict[str, object]:
    """How well the spheres and ellipsoids cover the collision geometry.

    Samples the collision surfaces at each configuration (default: zero joints clipped to the
    limits, the init angles, and 20 random configurations); a sample is covered when it is
    inside a sphere or an ellipsoid.

    Args:
        progress: a tqdm bar on stderr.
        per_link: also return ``links``: per body, its covered fraction (over all
            configurations), its largest gap and a suggested primitive for its uncovered part.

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
    m = hand.config.mj_model
    worst, gap, fracs = 1.0, 0.0, []
    stats: Dict[int, list] = {}  # body id -> [samples, covered, max gap]
    uncovered_local: Dict[int, list] = {}
    it = range(len(configurations))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(configurations), desc="coverage", unit="pose", leave=False, dynamic_ncols=True)
    d = mujoco.MjData(m) if per_link else None
    for i in it:
        q = configurations[i]
        pts_np, lab = _sample_surface_labelled(hand, q, n=n, seed=seed + 1000 * i)
        pts = torch.as_tensor(pts_np)
        gaps = torch.zeros(len(pts), dtype=torch.float64)
        with torch.no_grad():
            ps = h64(torch.zeros(1, 3, dtype=torch.float64), torch.eye(3, dtype=torch.float64)[None],
                     torch.as_tensor(q)[None])
            inside = _inside_point_set(pts, ps)
            if not bool(inside.all()):
                out_idx = torch.nonzero(~inside).squeeze(1)
                lb = _gap_lower_bound(pts[out_idx], ps)
                gaps[out_idx] = lb
                if len(out_idx) > GAP_SAMPLES:
                    top = torch.topk(lb, GAP_SAMPLES // 2).indices
                    g = torch.Generator().manual_seed(seed + i)
                    rnd = torch.randperm(len(out_idx), generator=g)[:GAP_SAMPLES // 2]
                    pick = torch.unique(torch.cat([top, rnd]))
                else:
                    pick = torch.arange(len(out_idx))
                exact = _distance_to_point_set(pts[out_idx[pick]], ps)
                gaps[out_idx[pick]] = exact
                gap = max(gap, float(exact.max()))
        frac = float(inside.double().mean())
        fracs.append(frac)
        worst = min(worst, frac)
        if per_link:
            _set_qpos(m, d, hand, q)
            Rb, pb = _base_pose(d, hand.tree.base_body_id)
            ins = inside.numpy()
            gp = gaps.numpy()
            for bid in np.unique(lab):
                sel = lab == bid
                st = stats.setdefault(int(bid), [0, 0, 0.0])
                st[0] += int(sel.sum())
                st[1] += int(ins[sel].sum())
                st[2] = max(st[2], float(gp[sel].max()) if sel.any() else 0.0)
                if i == 0:  # the uncovered part at rest, in the body frame, for a suggestion
                    R = Rb.T @ d.xmat[bid].reshape(3, 3)
                    t = Rb.T @ (d.xpos[bid] - pb)
                    loc = (pts_np[sel & ~ins] - t) @ R
                    uncovered_local[int(bid)] = (loc, gp[sel & ~ins])
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    out: Dict[str, object] = {"coverage": worst, "mean_coverage": float(np.mean(fracs)), "max_gap_m": gap,
                              "configurations": int(len(configurations))}
    if per_link:
        rows = []
        for bid, (k, c, g) in stats.items():
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, bid)
            row = {"link": name, "samples": k, "coverage": c / max(k, 1), "max_gap_m": g, "suggest": None}
            loc, lg = uncovered_local.get(bid, (None, None))
            if loc is not None and len(loc) >= 3 and (row["coverage"] < 0.99 or g > 0.002):
                from g4g_torch.hand.fit import fit_spheroid

                # a mostly uncovered link: one primitive for all of it; otherwise the uncovered
                # patch around the worst sample at rest, at most 3 cm across
                worst_p = loc[int(np.argmax(lg))]
                patch = loc if row["coverage"] < 0.5 else loc[np.linalg.norm(loc - worst_p, axis=1) <= 0.015]
                sp = fit_spheroid(np.asarray(patch if len(patch) >= 3 else loc))
                if sp.c < 0.2 * sp.b:
                    mid = (sp.f0 + sp.f1) / 2
                    row["suggest"] = {"spheres": {"frame": name, "offset": [round(float(v), 4) for v in mid],
                                                  "radius": round(sp.A + 0.0005, 4)}}
                else:
                    row["suggest"] = {"ellipsoids": {"frames": [name, name],
                                                     "offsets": [[round(float(v), 4) for v in sp.f0],
                                                                 [round(float(v), 4) for v in sp.f1]],
                                                     "radius": round(sp.b + 0.0005, 4)}}
            rows.append(row)
        rows.sort(key=lambda r: (r["coverage"], -r["max_gap_m"]))
        out["links"] = rows
    return out


def contact_accuracy(hand: HandModel) -> Dict[str, object]:
    """How far each contact sphere reaches beyond its link's collision surface.

    A contact point should sit just inside the pad with r' reaching a few millimetres beyond
    it: ``reach`` = r' minus the distance from the point to the nearest collision surface of
    its link (plus that distance when the point lies outside the link). Inside the link that
    surface is the union's: the depth in the geom that holds the point deepest, as a face of one
    geom that lies inside another is no surface of the link. Contacts on links
    without collision geometry get None.

    Returns:
        dict with ``per_contact`` (frame, reach_m, inside) and ``max_reach_m`` (largest |reach|).
    """
    cfg = hand.config
    m = cfg.mj_model
    meshes: Dict[int, list] = {}
    for bid, tm in _body_meshes(hand) if cfg.model_path.suffix.lower() == ".urdf" else \
            [(int(m.geom_bodyid[g]), _geom_in_body(m, g)) for g in collision_geoms(hand)]:
        meshes.setdefault(bid, []).append(tm)
    d = mujoco.MjData(m)
    _set_qpos(m, d, hand, np.clip(np.zeros(hand.dof), hand.tree.lower, hand.tree.upper))
    rows, worst = [], 0.0
    for c in cfg.contacts:
        body = hand.tree.frame_body[c.frame]
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
        # the contact point in its body's frame
        if c.frame in hand.tree.site_frames:
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, hand.tree.site_frames[c.frame])
            Rf, pf = d.site_xmat[sid].reshape(3, 3), d.site_xpos[sid]
        else:
            Rf, pf = d.xmat[bid].reshape(3, 3), d.xpos[bid]
        pw = Rf @ np.asarray(c.offset) + pf
        p = d.xmat[bid].reshape(3, 3).T @ (pw - d.xpos[bid])
        if bid not in meshes:
            rows.append({"frame": c.frame, "reach_m": None, "inside": None})
            continue
        best, inside = union_surface_distance(meshes[bid], p)
        reach = c.radius - best if inside else c.radius + best
        rows.append({"frame": c.frame, "reach_m": reach, "inside": inside})
        worst = max(worst, abs(reach))
    return {"per_contact": rows, "max_reach_m": worst}


def _geom_in_body(m: mujoco.MjModel, g: int):
    tm = geom_mesh(m, g)
    T = np.eye(4)
    T[:3, :3] = _quat_mat(m.geom_quat[g])
    T[:3, 3] = m.geom_pos[g]
    tm.apply_transform(T)
    return tm


def _quat_mat(q) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, dtype=np.float64))
    return R.reshape(3, 3)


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


def contact_windows(hand: HandModel, directions: int = 2000) -> List[float]:
    """Per contact, how far its sphere reaches beyond the point set's own envelope (m).

    The largest distance outside the hand's spheres and ellipsoids over the surface of the
    contact sphere (centre p'_k, radius r'_k), at the init angles; negative: the whole sphere
    is inside by that much (ellipsoids: ``(|p - f0| + |p - f1|) / 2 - A`` scaled by ``A / b``,
    the distance at the equator). Positive: an object point can lie within r'_k of the contact
    (J_k = 0) while the envelope stays clear of it. Zero or negative: the contact sphere lies
    inside the envelope, so J_k > 0 unless the hand penetrates the object, and Player 1 trades
    the two against each other in every solve.
    """
    from g4g_torch.hand.fit import Spheroid, _outside_gap

    h = HandModel(hand.config, dtype=torch.float64)
    with torch.no_grad():
        ps = h(torch.zeros(1, 3, dtype=torch.float64), torch.eye(3, dtype=torch.float64)[None], h.q_init[None])
    prims = [Spheroid(c, c, float(r)) for c, r in zip(ps.spheres[0].numpy(), h.sphere_radii.numpy())]
    prims += [Spheroid(f[0], f[1], float(b)) for f, b in zip(ps.foci[0].numpy(), h.ellipsoid_radii.numpy())]
    u = fibonacci_sphere(int(directions))
    contacts, radii = ps.contacts[0].numpy(), h.contact_radii.numpy()
    return [float(_outside_gap(contacts[k] + float(radii[k]) * u, prims).max()) for k in range(h.Kc)]


def robot_check(hand: HandModel, fk_samples: int = 1000, coverage_samples: int = 20000,
                thresholds: CheckThresholds = CheckThresholds(), progress: bool = False) -> Dict[str, object]:
    """All checks of one hand, as ``g4g robots check`` prints them.

    Returns:
        dict with fk_max_error_m, reference_max_error_mm, reference_max_error_rad (None when
        the reference is absent), coverage, max_gap_m, self_collision_at_init,
        contact_windows_m (:func:`contact_windows`; a contact at <= 0 gets a warning, not a
        failure: J cannot vanish, but LEAP's fitted config held as often in simulation with its
        fingertips buried as with contacts that can be met), warnings, failures (list of
        strings) and ok.
    """
    fk = fk_error(hand, n=fk_samples)
    cov = coverage(hand, n=coverage_samples, progress=progress, per_link=True)
    ref = reference_errors(hand)
    sc = self_collision_at_init(hand)
    try:
        ca = contact_accuracy(hand)
    except Exception:  # pragma: no cover - an unreadable mesh: the other checks still count
        ca = None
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
        "links": cov.get("links", []),
        "contact_max_reach_m": None if ca is None else ca["max_reach_m"],
        "contacts": None if ca is None else ca["per_contact"],
        "contact_windows_m": contact_windows(hand),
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
    if cov["coverage"] < t.coverage or cov["max_gap_m"] > t.max_gap_m:
        worst = [r for r in cov.get("links", []) if r["coverage"] < 0.99 or r["max_gap_m"] > t.max_gap_m][:3]
        if worst:
            fails.append("worst links: " + ", ".join(f"{r['link']} ({r['coverage']:.3f}, gap "
                                                    f"{r['max_gap_m'] * 1000:.1f} mm)" for r in worst)
                         + "; add the suggested primitives from the table, or refit with `g4g robots fit`")
    out["warnings"] = [
        f"contact on {c.frame!r} (offset {list(c.offset)}, radius {c.radius}): its sphere lies {-w * 1000:.2f} mm "
        "inside the point set's own spheres and ellipsoids, so J cannot reach 0 without the hand penetrating the "
        "object; move it towards the surface or raise its radius (within 2 mm beyond the real surface), or refit "
        "with `g4g robots fit`"
        for c, w in zip(hand.config.contacts, out["contact_windows_m"]) if w <= 0]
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
