"""D(R,O)'s grasp controller: a pre-grasp and a squeeze target from a grasp.

For every independent joint except the configured spread joints, the closing direction is the
sign of ``(axis x link_dir) . dir_to_object``, all in the world (object) frame at the grasp
pose, where ``axis`` is the joint axis, ``link_dir`` points from the joint to the link it moves
(the mean of the child bodies' origins; for a last link, of its geoms' and sites' centres) and
``dir_to_object`` from the joint to the object's centre. With ``dot >= 0`` the joint closes
towards its upper limit:

- pre-grasp (the start):  ``q + 0.25 (lower - q)`` (dot >= 0), else ``q + 0.25 (upper - q)``;
- squeeze (the PD target): ``q + 0.15 (upper - q)`` (dot >= 0), else ``q + 0.15 (lower - q)``.

Spread joints keep the grasp's angle in both.
"""
from __future__ import annotations

from typing import Tuple

import mujoco
import numpy as np

__all__ = ["grasp_controls", "closing_signs", "quat_to_mat"]


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """(..., 4) wxyz quaternions -> (..., 3, 3) rotation matrices (normalised first); kept for
    callers of this name: :func:`g4g_torch.util.se3.quaternion_to_matrix_np`."""
    from g4g_torch.util.se3 import quaternion_to_matrix_np

    return quaternion_to_matrix_np(q)


def _link_points(m: mujoco.MjModel):
    """For each body, how to find its link's far end: child bodies, else own geoms and sites."""
    children = {b: [] for b in range(m.nbody)}
    for b in range(1, m.nbody):
        children[int(m.body_parentid[b])].append(b)
    geoms = {b: list(np.flatnonzero(m.geom_bodyid == b)) for b in range(m.nbody)}
    sites = {b: list(np.flatnonzero(m.site_bodyid == b)) for b in range(m.nbody)}
    return children, geoms, sites


def closing_signs(hand_cfg, qpos: np.ndarray, object_center: np.ndarray) -> np.ndarray:
    """(N, M) +1 where a joint closes towards its upper limit, -1 towards its lower, 0 for spread
    joints. ``qpos``: (N, 7 + M) grasps (root xyz, quat wxyz, joints in hand_cfg.joint_names order)."""
    qpos = np.atleast_2d(np.asarray(qpos, dtype=np.float64))
    m = hand_cfg.mj_model
    if m is None:
        from g4g_torch.hand.kinematics import load_mj_model

        m = load_mj_model(hand_cfg.model_path)
    tree = hand_cfg.tree
    d = mujoco.MjData(m)
    joints = list(hand_cfg.joint_names)
    all_ids = np.asarray(tree.mj_joint_ids)
    ind_ids = [all_ids[list(tree.joint_names).index(n)] for n in joints]
    M_mimic = np.asarray(tree.mimic_matrix, dtype=np.float64)
    b_mimic = np.asarray(tree.mimic_offset, dtype=np.float64)
    spread = set(hand_cfg.spread_joints)
    children, geoms, sites = _link_points(m)
    base = int(tree.base_body_id)
    c = np.asarray(object_center, dtype=np.float64).reshape(3)
    N = qpos.shape[0]
    out = np.zeros((N, len(joints)))
    from g4g_torch.util.se3 import quaternion_to_matrix_np

    R_root = quaternion_to_matrix_np(qpos[:, 3:7])
    for i in range(N):
        q_all = M_mimic @ qpos[i, 7:] + b_mimic
        d.qpos[:] = m.qpos0
        d.qpos[m.jnt_qposadr[all_ids]] = q_all
        mujoco.mj_kinematics(m, d)
        Rb = d.xmat[base].reshape(3, 3)
        pb = d.xpos[base]

        def world(p):  # model frame -> grasp (object) frame through the base
            return R_root[i] @ (Rb.T @ (np.asarray(p) - pb)) + qpos[i, :3]

        for k, (name, j) in enumerate(zip(joints, ind_ids)):
            if name in spread:
                continue
            body = int(m.jnt_bodyid[j])
            anchor = world(d.xanchor[j])
            axis = R_root[i] @ (Rb.T @ d.xaxis[j])
            if children[body]:
                pts = d.xpos[children[body]]
            else:
                pts = np.concatenate([d.geom_xpos[geoms[body]], d.site_xpos[sites[body]]])
            if len(pts) == 0:
                pts = d.xpos[[body]]
            link = np.mean([world(p) for p in pts], axis=0) - anchor
            if int(m.jnt_type[j]) == mujoco.mjtJoint.mjJNT_SLIDE:
                n = axis
            else:
                n = np.cross(axis, link)
            to_obj = c - anchor
            dot = float(n @ to_obj) / max(float(np.linalg.norm(to_obj)), 1e-12)
            out[i, k] = 1.0 if dot >= 0 else -1.0
    return out


def grasp_controls(hand_cfg, qpos: np.ndarray, object_center: np.ndarray,
                   pregrasp_frac: float = 0.25, squeeze_frac: float = 0.15) -> Tuple[np.ndarray, np.ndarray]:
    """(pregrasp_qpos (N, 7+M), squeeze_qpos (N, 7+M)) from grasp qpos (N, 7+M) in the same layout.

    The root pose is copied unchanged; see the module docstring for the joints.
    """
    qpos = np.atleast_2d(np.asarray(qpos, dtype=np.float64))
    M = len(hand_cfg.joint_names)
    if qpos.ndim != 2 or qpos.shape[1] != 7 + M:
        raise ValueError(f"{hand_cfg.name}: qpos must have shape (N, {7 + M}) (root xyz, quat wxyz, "
                         f"{M} joints), got {qpos.shape}")
    sign = closing_signs(hand_cfg, qpos, object_center)
    lo = np.asarray(hand_cfg.tree.lower, dtype=np.float64)
    hi = np.asarray(hand_cfg.tree.upper, dtype=np.float64)
    q = qpos[:, 7:]
    close = np.where(sign > 0, hi, lo)
    open_ = np.where(sign > 0, lo, hi)
    pre = np.where(sign != 0, q + pregrasp_frac * (open_ - q), q)
    sq = np.where(sign != 0, q + squeeze_frac * (close - q), q)
    return (np.concatenate([qpos[:, :7], pre], axis=1), np.concatenate([qpos[:, :7], sq], axis=1))
