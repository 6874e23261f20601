"""Pickle-free, atomic result files (npz).

A grasp file holds what is needed to rebuild the scene (robot name and model file, joint names,
the qpos layout, object name, path, scale and pose, the point-cloud seed) and the per-sample
results. Every array is a plain numeric or unicode array, so ``np.load(f, allow_pickle=False)``
reads it.
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Dict, Optional

import numpy as np

__all__ = ["save_grasps", "load_grasps", "load_scene", "atomic_savez"]


def atomic_savez(path, arrays: Dict[str, np.ndarray]):
    """Write an npz through a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", suffix=".npz", dir=str(path.parent))
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(fh, **arrays)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def save_grasps(path, result, hand, obj, cfg, escape: Optional[np.ndarray] = None, version: str = "",
                escape_contact_tol: float = 0.0):
    """Save a :class:`~g4g_torch.solver.GraspResult` with its scene description (``escape``: the
    certificate's escapes, made with contact tolerance ``escape_contact_tol`` m)."""
    from dataclasses import asdict

    B = result.num
    layout = ["root_x", "root_y", "root_z", "root_qw", "root_qx", "root_qy", "root_qz"] + list(result.joint_names)
    arrays = {
        "format": np.array("g4g_torch.grasps/1"),
        "version": np.array(version),
        "robot": np.array(result.robot),
        "robot_file": np.array(str(hand.config.model_path.name)),
        "robot_config": np.array(str(hand.config.path)),
        "joint_names": np.array(result.joint_names),
        "qpos_layout": np.array(layout),
        "object_name": np.array(obj.name),
        "object_path": np.array("" if obj.path is None else str(obj.path)),
        "object_scale": np.array(float(obj.scale)),
        "object_pose": np.eye(4),
        "object_surface_samples": np.array(int(obj.num_surface_samples)),
        "object_surface_seed": np.array(int(obj.surface_seed)),
        "points_seed": np.array(int(result.points_seed)),
        "num_points": np.array(int(result.object_points.shape[1])),
        "num_interior_points": np.array(int(cfg.interior_points)),
        "method": np.array(cfg.method),
        "config_json": np.array(json.dumps(asdict(cfg), sort_keys=True)),
        "qpos": result.qpos.numpy().astype(np.float64),
        "root_pos": result.root_pos.numpy(),
        "root_quat": result.root_quat.numpy(),
        "joint_angles": result.joint_angles.numpy(),
        "status": np.array(result.status),
        "rounds": result.rounds.numpy(),
        "delta": result.delta.numpy(),
        "delta_norm": result.delta_norm.numpy(),
        "J": result.J.numpy(),
        "violation_nominal": result.violation["nominal"].numpy(),
        "violation_self": result.violation["self"].numpy(),
        "escape": (np.full(B, np.nan) if escape is None else np.asarray(escape, dtype=np.float64)),
        "escape_contact_tol": np.array(float(escape_contact_tol)),
        "seconds": np.array(float(result.seconds)),
    }
    atomic_savez(path, arrays)


def load_grasps(path) -> Dict[str, np.ndarray]:
    """Read a grasp file (pickle-free); raises ValueError naming the file when it is not one."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: grasp file not found")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:
        raise ValueError(f"{path}: not a readable npz file: {exc}") from None
    if str(data.get("format", "")) != "g4g_torch.grasps/1":
        raise ValueError(f"{path}: not a g4g_torch grasp file (key 'format' is {data.get('format')!r})")
    return data


def load_scene(path, dtype=None):
    """Rebuild the scene of a grasp file: (data, hand, object, clouds (B, N, 3)).

    The robot is a shipped name, else the config path it was made with; the object is a
    built-in name, or its mesh path and scale; the clouds (surface points, then any interior
    points) are redrawn from the point-cloud seed exactly as the solver drew them.
    """
    import torch

    from g4g_torch.hand.model import HandModel
    from g4g_torch.objects import load_object
    from g4g_torch.hand.registry import list_robots

    dtype = dtype or torch.float64
    data = load_grasps(path)
    robot = str(data["robot"])
    hand = HandModel(robot if robot in list_robots() else str(data["robot_config"]), dtype=dtype)
    if list(data["joint_names"]) != hand.joint_names:
        raise ValueError(f"{path}: joint_names in the file do not match robot {robot!r}")
    obj = load_object(str(data["object_path"]) or str(data["object_name"]), scale=float(data["object_scale"]),
                      num_surface_samples=int(data["object_surface_samples"]),
                      surface_seed=int(data["object_surface_seed"]))
    B = data["qpos"].shape[0]
    gen = torch.Generator().manual_seed(int(data["points_seed"]))
    n_int = int(data.get("num_interior_points", 0))
    clouds = obj.sample_cloud(int(data["num_points"]) - n_int, n_int, generator=gen, batch=B, dtype=dtype)
    return data, hand, obj, clouds
