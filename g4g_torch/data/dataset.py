"""``GraspDataset``: a torch Dataset over the output of ``g4g generate`` (npz or hdf5 chunks), or
any grasp files (:mod:`g4g_torch.data.schema`; older formats too).

    from torch.utils.data import DataLoader
    from g4g_torch.data.dataset import GraspDataset
    ds = GraspDataset("data/allegro")                  # every chunk under data/allegro/grasps/
    batch = next(iter(DataLoader(ds, batch_size=32, shuffle=True)))
    batch["object_points"]   # (32, N, 3) the object's cloud the grasp was solved against
    batch["qpos"]            # (32, 7 + M) root xyz, quaternion wxyz, joints (ds.joint_names)

The clouds are rebuilt exactly from each chunk's stored seed (the object is reloaded once, from
its built-in name or mesh path, or from ``object_root`` / the stored relative path when the data
moved), or read from the file when the run stored them (``--store-points``).
"""
from __future__ import annotations

from collections import OrderedDict
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np
import torch
from torch.utils.data import Dataset

from g4g_torch.data.schema import clouds_of, grasp_files, load_object_of, object_source, read_grasps
from g4g_torch.game.status import STATUS_CODES, status_code

__all__ = ["GraspDataset", "STATUS_CODES"]

_PER_SAMPLE = ("qpos", "pregrasp_qpos", "squeeze_qpos", "J", "escape", "violation_nominal")
_LABELS = {"success": "sim_success", "success_strict": "sim_success_strict"}


class GraspDataset(Dataset):
    """Every grasp of a ``g4g generate`` run.

    Args:
        root: the run's output folder (``--out``), one grasp file, or a list of grasp files.
        points: ``True`` (default): yield ``object_points``; ``False``: skip the clouds (faster).
        object_root: folder to find mesh objects in by their path relative to the run's objects
            folder, when the meshes are no longer where the run read them.
        status: keep only grasps with these IBR statuses (e.g. ``["converged"]``).
        only_success: keep only grasps the simulation labelled successful.
        dtype: float dtype of the yielded tensors.
        cache_chunks: clouds of this many chunks are kept in memory.

    Each item is a dict of tensors (M joints, N points):
        ``qpos`` (7+M,), ``root_pos`` (3,), ``root_quat`` (4,) wxyz, ``joint_angles`` (M,),
        ``pregrasp_qpos`` / ``squeeze_qpos`` (7+M,) (NaN where missing), ``object_points`` (N, 3),
        ``J`` (), ``escape`` () |delta| (NaN for player1), ``penetration`` (), ``success`` ()
        1 / 0 by the simulation's chosen protocol (D(R,O)'s by default), NaN where not labelled,
        ``success_strict`` () likewise by the strict protocol, ``certificate_escape`` () the
        firm-grasp certificate's escape (NaN where the run did not certify), ``status`` () int
        (:data:`STATUS_CODES`: the :class:`~g4g_torch.game.status.Status` codes, the IBR's own),
        ``object_index`` () into :attr:`object_ids`, ``grasp_index`` () among the object's grasps.

    Attributes: ``joint_names``, ``qpos_layout``, ``robot``, ``object_ids``, ``files``.
    """

    def __init__(self, root, points: bool = True, object_root=None, status: Optional[Sequence[str]] = None,
                 only_success: bool = False, dtype: torch.dtype = torch.float32, cache_chunks: int = 64):
        files = [Path(f) for f in root] if isinstance(root, (list, tuple)) else grasp_files(root)
        if not files:
            raise ValueError(f"{root}: no chunk files (grasps/*/chunk_*.npz or .h5) found")
        self.files: List[Path] = files
        self.points, self.dtype, self.object_root = points, dtype, object_root
        self._cache: "OrderedDict[int, torch.Tensor]" = OrderedDict()
        self._cache_size = max(1, int(cache_chunks))
        self._objects: Dict[tuple, object] = {}
        self._meta: List[Dict[str, np.ndarray]] = []
        cols: Dict[str, List[np.ndarray]] = {k: [] for k in _PER_SAMPLE + tuple(_LABELS) + (
            "certificate_escape", "status", "grasp_index", "object_index", "file", "row")}
        self.object_ids: List[str] = []
        self.joint_names = self.qpos_layout = self.robot = None
        for fi, f in enumerate(files):
            d = read_grasps(f, skip=("object_points",))
            jn = [str(x) for x in d["joint_names"]]
            if self.joint_names is None:
                self.joint_names, self.robot = jn, str(d["robot"])
                self.qpos_layout = [str(x) for x in d["qpos_layout"]]
            elif jn != self.joint_names or str(d["robot"]) != self.robot:
                raise ValueError(f"{f}: robot {str(d['robot'])!r} / joint_names differ from the first file's "
                                 f"({self.robot!r}); one dataset holds one hand")
            B = d["qpos"].shape[0]
            oid = str(d["object_id"])
            if oid not in self.object_ids:
                self.object_ids.append(oid)
            for k in _PER_SAMPLE:
                cols[k].append(np.asarray(d[k], dtype=np.float64))
            for k, key in _LABELS.items():
                labelled = bool(d["sim_labelled"]) and key in d
                cols[k].append(d[key].astype(np.float64) if labelled else np.full(B, np.nan))
            certified = bool(d["certified"]) if "certified" in d else False
            cols["certificate_escape"].append(d["certificate_escape"].astype(np.float64) if certified
                                              else np.full(B, np.nan))
            cols["status"].append(np.array([status_code(s) for s in d["status"]], dtype=np.int64))
            cols["grasp_index"].append(d["grasp_index"].astype(np.int64))
            cols["object_index"].append(np.full(B, self.object_ids.index(oid), dtype=np.int64))
            cols["file"].append(np.full(B, fi, dtype=np.int64))
            cols["row"].append(np.arange(B, dtype=np.int64))
            self._meta.append({k: d[k] for k in ("object_id", "object_name", "object_path", "object_relpath",
                                                 "object_scale",
                                                 "object_surface_samples", "object_surface_seed", "points_seed",
                                                 "num_points", "num_interior_points", "points_draw",
                                                 "points_first_index", "store_points") if k in d})
            self._meta[-1]["B"] = B
            self._meta[-1]["has_points"] = bool(d["store_points"]) if "store_points" in d else False
        data = {k: np.concatenate(v) for k, v in cols.items()}
        keep = np.ones(len(data["file"]), dtype=bool)
        if status is not None:
            codes = [status_code(s) for s in status]
            keep &= np.isin(data["status"], codes)
        if only_success:
            keep &= data["success"] == 1.0
        self._data = {k: v[keep] for k, v in data.items()}

    def __len__(self) -> int:
        return int(self._data["file"].shape[0])

    def _object(self, meta):
        key = object_source(meta, self.object_root)
        if key not in self._objects:
            self._objects[key] = load_object_of(meta, self.object_root, quiet=True)
        return self._objects[key]

    def clouds(self, file_index: int) -> torch.Tensor:
        """(B, N, 3) the clouds of one chunk file, exactly as the solver drew them."""
        if file_index in self._cache:
            self._cache.move_to_end(file_index)
            return self._cache[file_index]
        meta = self._meta[file_index]
        obj = None if meta["has_points"] else self._object(meta)
        pts = clouds_of(meta, obj, dtype=torch.float64, file=self.files[file_index])
        pts = pts.to(self.dtype)
        self._cache[file_index] = pts
        while len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return pts

    def __getitem__(self, i: int) -> Dict[str, torch.Tensor]:
        if not -len(self) <= i < len(self):
            raise IndexError(f"index {i} out of range for a dataset of {len(self)} grasps")
        d, dt = self._data, self.dtype
        qpos = torch.as_tensor(d["qpos"][i], dtype=dt)
        item = {
            "qpos": qpos, "root_pos": qpos[:3], "root_quat": qpos[3:7], "joint_angles": qpos[7:],
            "pregrasp_qpos": torch.as_tensor(d["pregrasp_qpos"][i], dtype=dt),
            "squeeze_qpos": torch.as_tensor(d["squeeze_qpos"][i], dtype=dt),
            "J": torch.tensor(d["J"][i], dtype=dt), "escape": torch.tensor(d["escape"][i], dtype=dt),
            "penetration": torch.tensor(d["violation_nominal"][i], dtype=dt),
            "success": torch.tensor(d["success"][i], dtype=dt),
            "success_strict": torch.tensor(d["success_strict"][i], dtype=dt),
            "certificate_escape": torch.tensor(d["certificate_escape"][i], dtype=dt),
            "status": torch.tensor(d["status"][i]), "object_index": torch.tensor(d["object_index"][i]),
            "grasp_index": torch.tensor(d["grasp_index"][i]),
        }
        if self.points:
            item["object_points"] = self.clouds(int(d["file"][i]))[int(d["row"][i])]
        return item
