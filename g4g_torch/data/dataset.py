"""``GraspDataset``: a torch Dataset over the output of ``g4g generate`` (npz or hdf5 chunks).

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

from g4g_torch.data.generate import chunk_files, read_chunk

__all__ = ["GraspDataset", "STATUS_CODES"]

#: status strings to the integer codes of the ``status`` tensor
STATUS_CODES = {"converged": 0, "cycle": 1, "stalled": 2, "max_rounds": 3, "infeasible": 4, "player1": 5}

_PER_SAMPLE = ("qpos", "pregrasp_qpos", "squeeze_qpos", "J", "escape", "violation_nominal")
_LABELS = {"success": "sim_success", "success_strict": "sim_success_strict"}


class GraspDataset(Dataset):
    """Every grasp of a ``g4g generate`` run.

    Args:
        root: the run's output folder (``--out``), or a list of chunk files.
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
        firm-grasp certificate's escape (NaN where the run did not certify), ``status`` () int (:data:`STATUS_CODES`), ``object_index`` ()
        into :attr:`object_ids`, ``grasp_index`` () among the object's grasps.

    Attributes: ``joint_names``, ``qpos_layout``, ``robot``, ``object_ids``, ``files``.
    """

    def __init__(self, root, points: bool = True, object_root=None, status: Optional[Sequence[str]] = None,
                 only_success: bool = False, dtype: torch.dtype = torch.float32, cache_chunks: int = 64):
        files = [Path(f) for f in root] if isinstance(root, (list, tuple)) else chunk_files(root)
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
            d = read_chunk(f, skip=("object_points",))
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
            cols["status"].append(np.array([STATUS_CODES.get(str(s), -1) for s in d["status"]], dtype=np.int64))
            cols["grasp_index"].append(d["grasp_index"].astype(np.int64))
            cols["object_index"].append(np.full(B, self.object_ids.index(oid), dtype=np.int64))
            cols["file"].append(np.full(B, fi, dtype=np.int64))
            cols["row"].append(np.arange(B, dtype=np.int64))
            self._meta.append({k: d[k] for k in ("object_id", "object_path", "object_relpath", "object_scale",
                                                 "object_surface_samples", "object_surface_seed", "points_seed",
                                                 "num_points", "num_interior_points") if k in d})
            self._meta[-1]["B"] = B
            self._meta[-1]["has_points"] = bool(d["store_points"]) if "store_points" in d else False
        data = {k: np.concatenate(v) for k, v in cols.items()}
        keep = np.ones(len(data["file"]), dtype=bool)
        if status is not None:
            codes = []
            for s in status:
                if s not in STATUS_CODES:
                    raise ValueError(f"status {s!r}: not one of {', '.join(STATUS_CODES)}")
                codes.append(STATUS_CODES[s])
            keep &= np.isin(data["status"], codes)
        if only_success:
            keep &= data["success"] == 1.0
        self._data = {k: v[keep] for k, v in data.items()}

    def __len__(self) -> int:
        return int(self._data["file"].shape[0])

    def _object(self, meta):
        from g4g_torch.objects import load_object

        path, rel = str(meta["object_path"]), str(meta.get("object_relpath", ""))
        src = path or str(meta["object_id"])
        if path and self.object_root is not None and rel:
            src = str(Path(self.object_root) / rel)
        key = (src, float(meta["object_scale"]), int(meta["object_surface_samples"]), int(meta["object_surface_seed"]))
        if key not in self._objects:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self._objects[key] = load_object(src, scale=key[1], num_surface_samples=key[2], surface_seed=key[3])
        return self._objects[key]

    def clouds(self, file_index: int) -> torch.Tensor:
        """(B, N, 3) the clouds of one chunk file, exactly as the solver drew them."""
        if file_index in self._cache:
            self._cache.move_to_end(file_index)
            return self._cache[file_index]
        meta = self._meta[file_index]
        if meta["has_points"]:
            pts = torch.from_numpy(read_chunk(self.files[file_index], keys=["object_points"])["object_points"])
        else:
            obj = self._object(meta)
            g = torch.Generator().manual_seed(int(meta["points_seed"]))
            n_int = int(meta.get("num_interior_points", 0))
            pts = obj.sample_cloud(int(meta["num_points"]) - n_int, n_int, generator=g, batch=int(meta["B"]))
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
