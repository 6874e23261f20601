"""The disturbance test of grasp files: a ``g4g grasp`` file, a ``g4g generate`` chunk, or a whole
``g4g generate`` output folder, read through :mod:`g4g_torch.data.schema` and scored by
:func:`g4g_torch.sim.evaluate.evaluate`."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np

from g4g_torch.sim.evaluate import SimConfig, SimResult, evaluate

__all__ = ["load_eval_inputs", "evaluate_file", "evaluate_files"]


def load_eval_inputs(path, cache: Optional[dict] = None):
    """(data, hand_cfg, obj, qpos (N, 7+M) in the object's frame) from one grasp file: a
    ``g4g grasp`` file or a ``g4g generate`` chunk, in any format :mod:`g4g_torch.data.schema`
    reads (it validates the file and names the bad key).

    ``cache``: a dict kept across calls, so that the files of one robot and object share one
    HandConfig and one ObjectModel (and so one compiled scene)."""
    from g4g_torch.data.schema import check_hand, hand_config_path, load_object_of, object_source, read_grasps
    from g4g_torch.hand.config import load_hand_config

    path = Path(path)
    data = read_grasps(path)
    cache = {} if cache is None else cache
    hkey = ("hand", str(hand_config_path(data, path)))
    if hkey not in cache:
        cache[hkey] = load_hand_config(hkey[1])
    hand_cfg = check_hand(data, cache[hkey], path)
    okey = ("object",) + object_source(data)
    if okey not in cache:
        cache[okey] = load_object_of(data)
    obj = cache[okey]
    qpos = np.asarray(data["qpos"], dtype=np.float64)
    pose = np.asarray(data["object_pose"], dtype=np.float64)
    if not np.isfinite(pose).all():
        raise ValueError(f"{path}: key 'object_pose' must be a finite 4x4 matrix")
    if not np.allclose(pose, np.eye(4)):  # express the hand in the object's frame
        from g4g_torch.util.se3 import matrix_to_quaternion_np, quaternion_to_matrix_np

        Ro, to = pose[:3, :3], pose[:3, 3]
        R = quaternion_to_matrix_np(qpos[:, 3:7])
        qpos = qpos.copy()
        qpos[:, :3] = (qpos[:, :3] - to) @ Ro
        qpos[:, 3:7] = matrix_to_quaternion_np(np.einsum("ji,njk->nik", Ro, R))
    return data, hand_cfg, obj, qpos


def evaluate_file(path, cfg: SimConfig = SimConfig(), workers: int = 1, cache: Optional[dict] = None
                  ) -> Tuple[dict, SimResult]:
    """(the grasp file's arrays, SimResult) for every sample of one grasp file (or chunk)."""
    data, hand_cfg, obj, qpos = load_eval_inputs(path, cache)
    if qpos.shape[0] == 0:
        raise ValueError(f"{path}: key 'qpos' holds no samples")
    return data, evaluate(hand_cfg, obj, qpos, cfg, workers=workers)


def evaluate_files(path, cfg: SimConfig = SimConfig(), workers: int = 1) -> List[Tuple[Path, dict, SimResult]]:
    """[(file, its arrays, SimResult)] for every grasp file of ``path``: a grasp file, a chunk,
    or a whole ``g4g generate`` output folder (:func:`g4g_torch.data.schema.grasp_files`)."""
    from g4g_torch.data.schema import grasp_files

    cache: dict = {}
    out = []
    for f in grasp_files(path):
        data, res = evaluate_file(f, cfg, workers=workers, cache=cache)
        out.append((f, data, res))
    return out
