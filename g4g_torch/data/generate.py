"""Training-data generation: many grasps of many objects, written as resumable chunk files.

    from g4g_torch.data.generate import GenerateConfig, generate
    cfg = GenerateConfig(robot="allegro", objects="builtin", grasps_per_object=64, batch_size=8)
    result = generate(cfg, out="data/allegro", resume=True)

The work is a list of *units*, one per (object, chunk): chunk ``c`` of an object holds grasps
``c * batch_size`` to ``min((c + 1) * batch_size, grasps_per_object) - 1``. Grasp k of an object
is grasp k of the seed :func:`object_seed` ``(seed, object id)``: its cloud and start come from
its own generator and the batched solver solves it on its own, so its content never depends on
the order the units run in, on sharding (``shard=(I, N)``: a deterministic contiguous block of
the units), on how many times the run was resumed, or on ``batch_size`` (bitwise with
``ATEN_CPU_CAPABILITY=default``; to rounding amplified by the solver otherwise). Each unit is written atomically (a temporary file in the same
folder, fsync, rename) to ``OUT/grasps/<object id>/chunk_<c>.npz`` (or ``.h5``); a resumed run
skips the units whose file exists. ``OUT/config.json`` holds the run's config and its hash; a
resume with another config is refused. ``OUT/manifest.json`` (``manifest.shard-I-of-N.json``
for a shard) records the config, counts, failed objects and timings.

Each chunk is a grasp file (:mod:`g4g_torch.data.schema`, format ``g4g_torch.grasps/2``, source
``generate``): the scene, per grasp qpos, the controller's pre-grasp and squeeze qpos, status,
escape, J, penetration, and the simulation labels and the firm-grasp certificate where the run
made them. Every key is listed in ``docs/formats.md``; :func:`read_chunk` reads one,
:func:`chunk_files` lists a run's.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from g4g_torch.data.schema import (EXTENSIONS as _EXT, FORMAT, TIMING_KEYS, chunk_files, chunk_path, grasp_arrays,
                                   read_chunk, write_chunk)
from g4g_torch.util.files import atomic_json, stale_temporaries

__all__ = ["FORMAT", "GenerateConfig", "ObjectSpec", "WorkUnit", "GenerateResult", "resolve_objects",
           "work_units", "shard_units", "object_seed", "chunk_path", "generate", "write_chunk", "read_chunk",
           "chunk_files", "TIMING_KEYS", "ResumeError"]

#: the format of a run's config.json and manifest (its chunks are :data:`FORMAT` grasp files)
RUN_FORMAT = "g4g_torch.generate/1"
_MESH_EXT = (".stl", ".obj", ".ply", ".glb")
_PIECES = "coacd_allinone.obj"


class ResumeError(ValueError):
    """The output folder holds a run that this one may not continue."""


# ----------------------------------------------------------------------------- config


@dataclass
class GenerateConfig:
    """What to generate. Everything here except ``threads`` and ``allow_large`` enters the config hash.

    ``objects``: a folder of meshes (flat, one subfolder per object, or nested like
    CMapDataset), ``"builtin"`` (all built-in objects), a comma-separated list of built-in names
    and mesh paths, a text file of such entries (one a line, ``#`` comments; ``a+b`` also finds
    the folder ``a/b`` beside the file, the CMapDataset naming), or a list of them.
    """

    robot: str
    objects: object = "builtin"
    grasps_per_object: int = 8
    batch_size: int = 8
    seed: int = 0
    method: str = "game"
    label_sim: bool = False
    format: str = "npz"
    store_points: bool = False
    scale: float = 1.0  #: scale of mesh files (to metres)
    #: GraspSolverCfg fields besides method/device, by :mod:`g4g_torch.solver.options` key (dotted
    #: for a group's field: ``{"ibr.T": 5, "p1.rescue_scale": None, "dtype": "float64"}``)
    solver: Dict[str, object] = field(default_factory=dict)
    device: str = "cpu"
    sim: Dict[str, object] = field(default_factory=dict)  #: SimConfig fields
    certify_starts: int = 0  #: label every grasp with the firm-grasp certificate (this many starts; 0: no)
    certify_contact_tol: float = 0.0  #: the certificate's contact tolerance (m)
    #: accept objects larger than :data:`g4g_torch.objects.MAX_OBJECT_EXTENT` after ``scale`` (else each is
    #: skipped as failed, with the ObjectError). Not in the hash: it writes nothing different, it only
    #: lets a resumed run fill in the objects it refused.
    allow_large: bool = False
    #: grasps solved at once, across objects (:meth:`GraspSolver.solve_stream`): the game plays
    #: on this many slots, and when a grasp's game ends its slot takes the next pending grasp, so
    #: the batch never drains; the Player1 baseline packs consecutive units into solves of at most
    #: this many grasps. Each unit is written as its own chunk as soon as its grasps are done.
    #: None: each unit is one solve (``batch_size``).
    #: Needs ``solver={"al.inner_solver": "batched"}``, with which a grasp does not depend on its
    #: batch, so the data are the same whatever this is (it is not in the config hash).
    solve_batch: Optional[int] = None

    def __post_init__(self):
        for k in ("grasps_per_object", "batch_size"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{k} must be a positive int, got {v!r}")
        if self.format not in _EXT:
            raise ValueError(f"format must be one of {', '.join(_EXT)}, got {self.format!r}")
        if self.method not in ("game", "player1"):
            raise ValueError(f"method must be 'game' or 'player1', got {self.method!r}")
        if not (isinstance(self.scale, (int, float)) and math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"scale must be a positive finite number, got {self.scale!r}")
        if isinstance(self.certify_starts, bool) or not isinstance(self.certify_starts, (int, np.integer)) \
                or self.certify_starts < 0:
            raise ValueError(f"certify_starts must be an int >= 0, got {self.certify_starts!r}")
        if not (isinstance(self.certify_contact_tol, (int, float)) and self.certify_contact_tol >= 0):
            raise ValueError(f"certify_contact_tol must be a number >= 0 (m), got {self.certify_contact_tol!r}")
        if not isinstance(self.allow_large, (bool, np.bool_)):
            raise ValueError(f"allow_large must be a bool, got {self.allow_large!r}")
        if self.solve_batch is not None and (isinstance(self.solve_batch, bool) or not isinstance(
                self.solve_batch, (int, np.integer)) or self.solve_batch < 1):
            raise ValueError(f"solve_batch must be None or a positive int, got {self.solve_batch!r}")
        from g4g_torch.solver.config import ALCfg

        if self.solve_batch is not None and self.solver.get("al.inner_solver", ALCfg.inner_solver) != "batched":
            raise ValueError(f"solve_batch={self.solve_batch} needs solver option al.inner_solver='batched' "
                             "(the default; drop --solver al.inner_solver=torch): with the shared torch.optim.LBFGS a grasp depends "
                             "on the chunks that share its solve, so the data would change with the run's order, "
                             "shards and resumes")

    def solver_cfg(self):
        """The :class:`~g4g_torch.solver.GraspSolverCfg` (:func:`g4g_torch.solver.options.solver_cfg`:
        an unknown field or a value of the wrong type is a ValueError naming it)."""
        from g4g_torch.solver.options import solver_cfg

        return solver_cfg(self.solver, "solver option", method=self.method, device=self.device)


@dataclass(frozen=True)
class ObjectSpec:
    """One object of the run: ``id`` is unique and names its folder; ``source`` is a built-in name
    or a mesh path; ``relpath`` the path relative to the objects folder (or "")."""

    id: str
    source: str
    relpath: str = ""
    builtin: bool = False


@dataclass(frozen=True)
class WorkUnit:
    """Chunk ``chunk`` of object ``obj`` (index into the object list): grasps start..start+size-1."""

    obj: int
    chunk: int
    start: int
    size: int
    seed: int


@dataclass
class GenerateResult:
    """Counts and timings of one call of :func:`generate` (over its shard, if any)."""

    out: str
    config_hash: str
    manifest: str
    status: str  #: complete, or interrupted
    objects: int
    objects_failed: int
    units: int  #: this shard's (object, chunk) units
    units_done: int  #: of which have a file now (from this call or earlier ones)
    units_written: int  #: written by this call
    grasps_written: int
    grasps_done: int
    seconds: float
    status_counts: Dict[str, int]
    sim_success: Optional[float]  #: success rate over the grasps labelled by this call
    failed: List[Dict[str, str]]

    @property
    def grasps_per_second(self) -> float:
        return self.grasps_written / self.seconds if self.seconds > 0 else float("nan")

    def summary(self) -> str:
        sim = "" if self.sim_success is None else f", sim success {self.sim_success:.0%}"
        return (f"generate: {self.grasps_written} grasps written in {self.seconds:.1f} s "
                f"({self.grasps_per_second:.2f} grasps/s); {self.grasps_done} grasps in {self.units_done}/{self.units} "
                f"chunks done; {self.objects} objects, {self.objects_failed} failed; status {self.status_counts}{sim}; "
                f"{self.status}; manifest {self.manifest}")


# ----------------------------------------------------------------------------- objects

_SAFE = re.compile(r"[^A-Za-z0-9_.+\-]")


def _safe_id(s: str) -> str:
    s = _SAFE.sub("_", s).strip(".")
    return s or "object"


def _meshes_in(folder: Path) -> List[Path]:
    return sorted(p for p in folder.iterdir()
                  if p.is_file() and p.suffix.lower() in _MESH_EXT and p.name != _PIECES
                  and not p.name.startswith("."))


def _scan_dir(root: Path) -> List[ObjectSpec]:
    """Mesh files under ``root``. A folder holding one mesh is one object named after the folder's
    path (``contactdb/apple/apple.stl`` -> ``contactdb+apple``); a folder holding several gives one
    object per mesh (path without suffix)."""
    specs = []
    for dirpath, dirnames, _ in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        d = Path(dirpath)
        meshes = _meshes_in(d)
        rel_dir = d.relative_to(root)
        for m in meshes:
            if len(meshes) == 1 and rel_dir.parts:
                oid = "+".join(rel_dir.parts)
            else:
                oid = "+".join(rel_dir.parts + (m.stem,))
            specs.append(ObjectSpec(_safe_id(oid), str(m), str(m.relative_to(root).as_posix())))
    if not specs:
        raise ValueError(f"{root}: no mesh files ({', '.join(_MESH_EXT)}) found in the objects folder")
    return specs


def _entry_spec(entry: str, base: Optional[Path]) -> ObjectSpec:
    from g4g_torch.objects import BUILTIN_OBJECTS

    if entry in BUILTIN_OBJECTS:
        return ObjectSpec(entry, entry, "", builtin=True)
    cands = [Path(entry)]
    if base is not None:
        cands += [base / entry, base / entry.replace("+", "/")]
    def rel(m: Path) -> str:
        if base is None:
            return ""
        try:
            return m.resolve().relative_to(base.resolve()).as_posix()
        except ValueError:
            return ""

    for p in cands:
        if p.is_dir():
            meshes = _meshes_in(p)
            if len(meshes) == 1:
                return ObjectSpec(_safe_id(entry if "+" in entry else p.name), str(meshes[0]), rel(meshes[0]))
            # several or none: left to the loader, which records a clear error
            return ObjectSpec(_safe_id(p.name), str(p), "")
        if p.is_file():
            return ObjectSpec(_safe_id(p.stem), str(p), rel(p))
    # unknown: kept, so that its load error is recorded in the manifest and the run goes on
    return ObjectSpec(_safe_id(Path(entry).stem or entry), entry, "")


def resolve_objects(objects) -> Tuple[List[ObjectSpec], str]:
    """The run's objects and the folder they are relative to ("" if none).

    Raises ValueError for a missing folder, an empty list or duplicate ids."""
    from g4g_torch.objects import BUILTIN_OBJECTS

    root = ""
    if isinstance(objects, (list, tuple)):
        specs = [_entry_spec(str(e), None) for e in objects]
    else:
        s = str(objects).strip()
        p = Path(s)
        if s == "builtin":
            specs = [ObjectSpec(n, n, "", builtin=True) for n in BUILTIN_OBJECTS]
        elif p.is_dir():
            specs, root = _scan_dir(p), str(p)
        elif p.is_file() and p.suffix.lower() not in _MESH_EXT:
            entries = []
            for line in p.read_text().splitlines():
                line = line.split("#", 1)[0].strip()
                if line:
                    entries.append(line)
            if not entries:
                raise ValueError(f"{p}: the objects list file holds no entries")
            specs, root = [_entry_spec(e, p.parent) for e in entries], str(p.parent)
        else:
            entries = [e.strip() for e in s.split(",") if e.strip()]
            if not entries:
                raise ValueError(f"--objects {s!r}: no objects given")
            if len(entries) == 1 and not Path(entries[0]).exists() and entries[0] not in BUILTIN_OBJECTS \
                    and ("/" in entries[0] or os.sep in entries[0]):
                raise ValueError(f"--objects {s!r}: no such folder or file")
            specs = [_entry_spec(e, None) for e in entries]
    if not specs:
        raise ValueError(f"--objects {objects!r}: no objects given")
    seen: Dict[str, str] = {}
    for sp in specs:
        if sp.id in seen:
            raise ValueError(f"objects {seen[sp.id]!r} and {sp.source!r} have the same id {sp.id!r}; "
                             f"the id names the output folder, so it must be unique")
        seen[sp.id] = sp.source
    return specs, root


def _load(spec: ObjectSpec, scale: float, allow_large: bool = False):
    import warnings

    from g4g_torch.objects import load_object

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # tiny sizes and open meshes are the user's call in bulk runs
        return load_object(spec.source, scale=1.0 if spec.builtin else scale, allow_large=allow_large)


# ----------------------------------------------------------------------------- units


def object_seed(seed: int, object_id: str) -> int:
    """Seed of one object's grasps: a hash of (seed, object id), below 2**60. Grasp k of the
    object is grasp k of this seed (:func:`g4g_torch.game.init.grasp_generator`), whatever the
    chunk it lands in, so the data do not depend on --batch-size or the sharding."""
    h = hashlib.sha256(f"g4g_torch.data.generate/{int(seed)}/{object_id}".encode()).hexdigest()
    return int(h[:15], 16)


def work_units(objects: Sequence[ObjectSpec], grasps_per_object: int, batch_size: int, seed: int) -> List[WorkUnit]:
    """All (object, chunk) units, ordered by object then chunk."""
    n_chunks = -(-grasps_per_object // batch_size)
    return [WorkUnit(i, c, c * batch_size, min(batch_size, grasps_per_object - c * batch_size),
                     object_seed(seed, o.id))
            for i, o in enumerate(objects) for c in range(n_chunks)]


def shard_units(units: Sequence[WorkUnit], index: int, count: int) -> List[WorkUnit]:
    """Shard ``index`` of ``count``: a contiguous block; the blocks partition ``units``."""
    if count < 1 or not 0 <= index < count:
        raise ValueError(f"shard {index}/{count}: need 0 <= I < N")
    n = len(units)
    return list(units[index * n // count:(index + 1) * n // count])


# ----------------------------------------------------------------------------- files
# chunk_path, chunk_files, write_chunk and read_chunk live in g4g_torch.data.schema


def _chunk_ok(path: Path, config_hash: str) -> bool:
    try:
        d = read_chunk(path, keys=["config_hash", "file_format"])
        return str(d["file_format"]) == FORMAT and str(d["config_hash"]) == config_hash
    except Exception:
        return False


# ----------------------------------------------------------------------------- sim


def _sim_module(required: bool):
    """g4g_torch.sim.evaluate, or None where it is absent (ValueError if ``required``)."""
    try:
        from g4g_torch.sim import evaluate as sim
    except ImportError as exc:
        if required:
            raise ValueError(f"--label-sim: simulation labels need g4g_torch.sim.evaluate ({exc})") from None
        return None
    for name in ("SimConfig", "grasp_controls", "evaluate"):
        if not hasattr(sim, name):
            if required:
                raise ValueError(f"--label-sim: simulation labels need g4g_torch.sim.evaluate.{name}, which is missing")
            return None
    return sim


def _sim_config(sim, overrides: Dict[str, object]):
    if sim is None:
        return None
    try:
        return sim.SimConfig(**overrides)
    except TypeError as exc:
        raise ValueError(f"sim options {sorted(overrides)}: {exc}") from None


def _controls(sim, sim_cfg, hand_cfg, obj, qpos):
    """Pre-grasp and squeeze qpos as the simulation drives them (centre: the bounds' midpoint)."""
    qpos = np.asarray(qpos, dtype=np.float64)
    centre = 0.5 * (np.asarray(obj.bounds[0], dtype=np.float64) + np.asarray(obj.bounds[1], dtype=np.float64))
    fr = {k: getattr(sim_cfg, k) for k in ("pregrasp_frac", "squeeze_frac") if hasattr(sim_cfg, k)}
    try:
        return sim.grasp_controls(hand_cfg, qpos, centre, **fr)
    except TypeError:
        return sim.grasp_controls(hand_cfg, qpos, centre)


def _asdict(x):
    try:
        return asdict(x)
    except TypeError:
        return dict(vars(x))


# ----------------------------------------------------------------------------- run config


def _file_sha(p) -> str:
    try:
        return hashlib.sha256(Path(p).read_bytes()).hexdigest()[:16]
    except OSError:
        return ""


def run_config(cfg: GenerateConfig, objects: Sequence[ObjectSpec], hand_config) -> Dict[str, object]:
    """The dict the config hash is made from (JSON-able)."""
    sim = _sim_module(cfg.label_sim)
    if cfg.sim and sim is None:
        raise ValueError(f"sim options {sorted(cfg.sim)}: simulation settings need g4g_torch.sim.evaluate")
    solver = _asdict(cfg.solver_cfg())
    solver.pop("threads", None)  # speed only
    d = {
        "format": FORMAT,
        "robot": hand_config.name,
        "robot_sha256": _file_sha(hand_config.path) + "/" + _file_sha(hand_config.model_path),
        "objects": [{"id": o.id, "source": o.source if o.builtin or not o.relpath else o.relpath}
                    for o in objects],
        "scale": float(cfg.scale),
        "grasps_per_object": int(cfg.grasps_per_object),
        "batch_size": int(cfg.batch_size),
        "seed": int(cfg.seed),
        "solver": solver,
        "label_sim": bool(cfg.label_sim),
        "sim": _asdict(_sim_config(sim, cfg.sim)) if sim is not None else None,
        "controls": sim is not None,
        "store_points": bool(cfg.store_points),
        "file_format": cfg.format,
    }
    if cfg.certify_starts:  # absent otherwise: runs without the label keep their hash
        d["certify"] = {"starts": int(cfg.certify_starts), "contact_tol": float(cfg.certify_contact_tol)}
    return json.loads(json.dumps(d, default=str))


def config_hash(d: Dict[str, object]) -> str:
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def _diff(a, b, prefix="") -> List[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += _diff(a.get(k), b.get(k), f"{prefix}{k}.")
        return out
    return [] if a == b else [f"{prefix[:-1]}: {json.dumps(a)[:60]} -> {json.dumps(b)[:60]}"]


# ----------------------------------------------------------------------------- worker


@dataclass
class _Job:
    cfg: GenerateConfig
    objects: List[ObjectSpec]
    units: List[WorkUnit]
    out: str
    config_hash: str
    n_chunks: int
    version: str
    tensorboard: Optional[str] = None


def _chunk_arrays(job: _Job, hand, spec: ObjectSpec, obj, unit: WorkUnit, res, controls, sim_res,
                  sim_seconds: float, cert=None, solver_cfg=None) -> Dict[str, np.ndarray]:
    """The chunk's grasp-file arrays (:func:`g4g_torch.data.schema.grasp_arrays`)."""
    return grasp_arrays(
        res, hand, obj, solver_cfg if solver_cfg is not None else job.cfg.solver_cfg(), version=job.version,
        source="generate", object_id=spec.id, object_relpath=spec.relpath, config_hash=job.config_hash,
        chunk_index=unit.chunk, num_chunks=job.n_chunks, grasp_start=unit.start, controls=controls, sim=sim_res,
        sim_seconds=sim_seconds, certificate=cert, certificate_contact_tol=job.cfg.certify_contact_tol,
        store_points=job.cfg.store_points)


def _chain(first, rest):
    yield from first
    yield from rest


def _run_job(job: _Job, progress: Optional[Callable[[int, str], None]] = None,
             on_unit: Optional[Callable[[Dict], None]] = None) -> Dict[str, object]:
    """Solve and write this job's units that have no file yet. Returns counts and timings.

    ``progress(grasps, object_id)`` is called after each unit (done before or now)."""
    import torch

    from g4g_torch.solver import GraspSolver

    cfg = job.cfg
    sim = _sim_module(cfg.label_sim)
    sim_cfg = _sim_config(sim, cfg.sim)
    stats = {"units_written": 0, "units_skipped": 0, "grasps_written": 0, "solve_seconds": 0.0,
             "sim_seconds": 0.0, "status_counts": {}, "sim_success": 0, "sim_labelled": 0, "failed": []}
    solver = None
    failed_ids = set()
    cache = (None, None)
    writer = None
    if job.tensorboard:
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(log_dir=str(job.tensorboard))
    try:
        def pending_units():
            """(unit, spec, obj) of this job's units that have no file yet, objects loaded in turn."""
            nonlocal solver, cache
            for unit in job.units:
                spec = job.objects[unit.obj]
                path = chunk_path(job.out, spec.id, unit.chunk, cfg.format)
                for stale in stale_temporaries(path):
                    stale.unlink(missing_ok=True)  # left by a kill -9 of the process that owned this unit
                if path.exists() and _chunk_ok(path, job.config_hash):
                    stats["units_skipped"] += 1
                    if progress:
                        progress(unit.size, spec.id)
                    continue
                if spec.id in failed_ids:
                    if progress:
                        progress(unit.size, spec.id)
                    continue
                if solver is None:  # not per object: a bad robot is no object's failure
                    solver = GraspSolver(cfg.robot, cfg.solver_cfg())
                try:
                    if cache[0] != spec.id:
                        cache = (spec.id, None)
                        cache = (spec.id, _load(spec, cfg.scale, cfg.allow_large))
                    obj = cache[1]
                except KeyboardInterrupt:
                    raise
                except Exception as exc:
                    fail(spec, unit, exc)
                    continue
                yield unit, spec, obj

        def fail(spec, unit, exc, what=""):
            failed_ids.add(spec.id)
            msg = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            stats["failed"].append({"id": spec.id, "source": spec.source, "chunk": unit.chunk, "error": what + msg})
            if progress:
                progress(unit.size, spec.id)

        def solve_alone(items):
            for unit, spec, obj in items:
                if spec.id in failed_ids:
                    if progress:
                        progress(unit.size, spec.id)
                    continue
                try:
                    res = solver.solve(obj, num_grasps=unit.size, seed=unit.seed, first_index=unit.start)
                except KeyboardInterrupt:
                    raise
                except Exception as exc:
                    fail(spec, unit, exc)
                    continue
                handle(unit, spec, obj, res)

        def solve_streamed(gen):
            """Continuous batching across objects: the pending units' grasps on ``solve_batch``
            slots (GraspSolver.solve_stream); a unit is written as soon as its grasps are done.
            If the stream fails, the units it did not finish are solved alone, to put the failure
            on its object."""
            items, handled = [], set()

            class _Written(Exception):  # an error while writing, not solving: not retried
                pass

            def feed():
                for it in gen:
                    items.append(it)
                    yield (it[2], it[0].seed, it[0].start, it[0].size)

            def on_unit(i, res):
                handled.add(i)
                try:
                    handle(*items[i], res)
                except KeyboardInterrupt:
                    raise
                except Exception as exc:
                    raise _Written() from exc

            try:
                solver_ref().solve_stream(feed(), int(cfg.solve_batch), on_unit)
            except _Written as w:
                raise w.__cause__
            except KeyboardInterrupt:
                raise
            except Exception:
                solve_alone([it for i, it in enumerate(items) if i not in handled])
                solve_alone(gen)

        def solver_ref():
            nonlocal solver
            if solver is None:
                solver = GraspSolver(cfg.robot, cfg.solver_cfg())
            return solver

        def handle(unit, spec, obj, res):
            """Label (simulate, certify) and write one solved unit."""
            path = chunk_path(job.out, spec.id, unit.chunk, cfg.format)
            controls, sim_res, sim_s = None, None, 0.0
            if sim is not None:
                try:
                    controls = _controls(sim, sim_cfg, solver.hand.config, obj, res.qpos.numpy())
                    if cfg.label_sim:
                        t0 = time.perf_counter()
                        sim_res = sim.evaluate(solver.hand.config, obj, res.qpos.numpy().astype(np.float64),
                                               cfg=sim_cfg)
                        sim_s = time.perf_counter() - t0
                except KeyboardInterrupt:
                    raise
                except Exception as exc:
                    failed_ids.add(spec.id)
                    msg = f"simulation: {exc}" if isinstance(exc, ValueError) else \
                        f"simulation: {type(exc).__name__}: {exc}"
                    stats["failed"].append({"id": spec.id, "source": spec.source, "chunk": unit.chunk, "error": msg})
                    if progress:
                        progress(unit.size, spec.id)
                    return
            cert = None
            if cfg.certify_starts:
                from g4g_torch.solver import certify_escapes

                cert = certify_escapes(solver.hand, res, starts=cfg.certify_starts, contact_tol=cfg.certify_contact_tol)
            arrays = _chunk_arrays(job, solver.hand, spec, obj, unit, res, controls, sim_res, sim_s, cert, solver.cfg)
            write_chunk(path, arrays, cfg.format)
            stats["units_written"] += 1
            stats["grasps_written"] += res.num
            stats["solve_seconds"] += res.seconds
            stats["sim_seconds"] += sim_s
            for k, v in res.status_counts().items():
                stats["status_counts"][k] = stats["status_counts"].get(k, 0) + v
            if sim_res is not None:
                stats["sim_labelled"] += res.num
                stats["sim_success"] += int(np.asarray(sim_res.success).sum())
            if writer is not None:
                step = stats["units_written"]
                writer.add_scalar("generate/grasps_per_second", res.num / max(res.seconds, 1e-9), step)
                writer.add_scalar("generate/J_mean", float(res.J.double().mean()), step)
                writer.add_scalar("generate/escape_median", float(torch.nan_to_num(res.delta_norm).median()), step)
                for s in set(res.status):
                    writer.add_scalar(f"generate/frac_{s}", res.status.count(s) / res.num, step)
                if sim_res is not None:
                    writer.add_scalar("generate/sim_success", float(np.mean(sim_res.success)), step)
            if progress:
                progress(unit.size, spec.id)

        gen = pending_units()
        if cfg.solve_batch:
            first = next(gen, None)  # builds the solver (a bad robot fails here, for every object)
            if first is not None:
                solve_streamed(_chain([first], gen))
        else:
            solve_alone(gen)
    finally:
        if writer is not None:
            writer.close()
    return stats


def _ray_job(job: _Job) -> Dict[str, object]:  # pragma: no cover - runs inside a Ray worker
    return _run_job(job)


def _merge(total: Dict[str, object], s: Dict[str, object]):
    for k in ("units_written", "units_skipped", "grasps_written", "solve_seconds", "sim_seconds",
              "sim_success", "sim_labelled"):
        total[k] += s[k]
    for k, v in s["status_counts"].items():
        total["status_counts"][k] = total["status_counts"].get(k, 0) + v
    total["failed"] += s["failed"]


# ----------------------------------------------------------------------------- driver


def _refuse_flat_solver(cfg_file: Path, old: Dict[str, object]):
    """ResumeError where a run's stored ``solver`` dict is the flat GraspSolverCfg of an older
    version (``W1``, ``T``, ...; the nested one has ``p1.W``, ``ibr.T``, ...)."""
    from g4g_torch.solver.options import flat_keys

    flat = flat_keys(old.get("solver") if isinstance(old, dict) else None)
    if flat:
        raise ResumeError(f"{cfg_file}: written with the flat solver config of an older g4g_torch ({flat}); "
                          f"this version cannot continue that run: use a new --out")


def _prepare_out(out: Path, rc: Dict[str, object], h: str, resume: bool, mine: List[WorkUnit],
                 objects: List[ObjectSpec], fmt: str):
    cfg_file = out / "config.json"
    if cfg_file.is_file():
        try:
            old = json.loads(cfg_file.read_text())
        except Exception as exc:
            raise ResumeError(f"{cfg_file}: unreadable run config ({exc}); use a new --out") from None
        if old.get("config_hash") != h:
            _refuse_flat_solver(cfg_file, old.get("config", {}))
            diff = _diff(old.get("config", {}), rc)
            raise ResumeError(
                f"{out}: holds a run with another config (config hash {old.get('config_hash')} there, {h} here; "
                f"{'; '.join(diff[:4]) or 'see config.json'}); refusing to mix them: use a new --out")
        if not resume:
            have = sum(chunk_path(out, objects[u.obj].id, u.chunk, fmt).exists() for u in mine)
            if have:
                raise ResumeError(f"{out}: already holds {have} chunk files of this run; pass --resume to "
                                  f"continue it, or use a new --out")
    elif chunk_files(out):
        raise ResumeError(f"{out}: holds chunk files but no config.json; use a new --out")
    atomic_json(cfg_file, {"config_hash": h, "config": rc, "format": RUN_FORMAT})


def generate(cfg: GenerateConfig, out, shard: Optional[Tuple[int, int]] = None, resume: bool = False,
             ray_address: Optional[str] = None, ray_tasks: Optional[int] = None, tensorboard: Optional[str] = None,
             progress: bool = True) -> GenerateResult:
    """Generate ``cfg.grasps_per_object`` grasps of each object into ``out``.

    Args:
        shard: (I, N): only the I-th of N contiguous blocks of the (object, chunk) units.
        resume: continue a run in ``out`` (same config hash), skipping the units already written.
        ray_address: run the units as Ray tasks: ``"local"`` starts a local instance, anything
            else is passed to ``ray.init(address=...)`` (``"auto"``, ``"ray://host:10001"``).
        ray_tasks: number of Ray tasks (default: the cluster's CPUs, at most one per unit).
        tensorboard: log per-chunk scalars to this folder (local runs).
        progress: show a tqdm bar (objects x grasps) on stderr.

    Raises:
        ResumeError: ``out`` holds another run (or this one, without ``resume``).
        ValueError: bad input (objects folder, options); objects that fail to load do not raise:
            they are recorded in the manifest and skipped.
    """
    from g4g_torch import __version__
    from g4g_torch.hand.config import load_hand_config
    from g4g_torch.hand.registry import resolve_robot_config

    t_start = time.time()
    t0 = time.perf_counter()
    out = Path(out)
    objects, root = resolve_objects(cfg.objects)
    cfg.solver_cfg()  # bad solver options fail here, before any file
    hand_config = load_hand_config(resolve_robot_config(cfg.robot))
    rc = run_config(cfg, objects, hand_config)
    h = config_hash(rc)
    units = work_units(objects, cfg.grasps_per_object, cfg.batch_size, cfg.seed)
    mine = units if shard is None else shard_units(units, *shard)
    _prepare_out(out, rc, h, resume, mine, objects, cfg.format)
    n_chunks = -(-cfg.grasps_per_object // cfg.batch_size)
    job = _Job(cfg, objects, mine, str(out), h, n_chunks, __version__, tensorboard)
    name = "manifest.json" if shard is None else f"manifest.shard-{shard[0]}-of-{shard[1]}.json"
    manifest_path = out / name
    previous = []
    if manifest_path.is_file():
        try:
            previous = json.loads(manifest_path.read_text()).get("runs", [])
        except Exception:
            previous = []

    total = {"units_written": 0, "units_skipped": 0, "grasps_written": 0, "solve_seconds": 0.0,
             "sim_seconds": 0.0, "status_counts": {}, "sim_success": 0, "sim_labelled": 0, "failed": []}
    status = "interrupted"
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sum(u.size for u in mine), unit="grasp", dynamic_ncols=True,
                   desc=f"{hand_config.name} {len({u.obj for u in mine})} objects x {cfg.grasps_per_object}")

    def tick(n, oid):
        if bar is not None:
            bar.update(n)
            bar.set_postfix_str(oid, refresh=False)

    def write_manifest(status_now):
        done = [u for u in mine if chunk_path(out, objects[u.obj].id, u.chunk, cfg.format).exists()]
        failed = {f["id"]: f for f in total["failed"]}
        runs = previous + [{"started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t_start)),
                            "seconds": time.perf_counter() - t0, "status": status_now,
                            "units_written": total["units_written"], "grasps_written": total["grasps_written"],
                            "solve_seconds": total["solve_seconds"], "sim_seconds": total["sim_seconds"],
                            "grasps_per_second": total["grasps_written"] / max(time.perf_counter() - t0, 1e-9),
                            "ray": ray_address}]
        m = {"format": RUN_FORMAT + "/manifest", "version": __version__, "config_hash": h, "config": rc,
             "objects_root": root, "shard": None if shard is None else list(shard), "status": status_now,
             "counts": {"objects": len(objects), "objects_in_shard": len({u.obj for u in mine}),
                        "objects_failed": len(failed), "units": len(mine), "units_done": len(done),
                        "grasps": sum(u.size for u in mine), "grasps_done": sum(u.size for u in done),
                        "status_counts_this_run": total["status_counts"],
                        "sim_labelled_this_run": total["sim_labelled"],
                        "sim_success_this_run": total["sim_success"]},
             "failed_objects": list(failed.values()),
             "files": {"layout": "grasps/<object_id>/chunk_<c>" + _EXT[cfg.format]},
             "runs": runs}
        atomic_json(manifest_path, m)
        return done, failed

    write_manifest("running")
    try:
        if ray_address is None:
            _merge(total, _run_job(job, progress=tick))
        else:
            _run_ray(job, ray_address, ray_tasks, total, tick)
        status = "complete"
    finally:
        if bar is not None:
            bar.close()
        done, failed = write_manifest(status)
    seconds = time.perf_counter() - t0
    return GenerateResult(
        out=str(out), config_hash=h, manifest=str(manifest_path), status=status, objects=len(objects),
        objects_failed=len(failed), units=len(mine), units_done=len(done), units_written=total["units_written"],
        grasps_written=total["grasps_written"], grasps_done=sum(u.size for u in done), seconds=seconds,
        status_counts=total["status_counts"],
        sim_success=(total["sim_success"] / total["sim_labelled"]) if total["sim_labelled"] else None,
        failed=list(failed.values()))


def _ray_blocks(units: List[WorkUnit], n: int) -> List[List[WorkUnit]]:
    n = max(1, min(n, len(units)))
    return [b for b in (shard_units(units, i, n) for i in range(n)) if b]


def _run_ray(job: _Job, address: str, tasks: Optional[int], total, tick):
    try:
        import ray
    except ImportError:
        raise ValueError("--ray needs ray: pip install 'g4g_torch[ray]'") from None
    started = False
    if not ray.is_initialized():
        kw = {"include_dashboard": False, "log_to_driver": False}
        if address in (None, "", "local"):
            ray.init(**kw)
        else:
            try:
                ray.init(address=address, **kw)
            except Exception as exc:
                raise ValueError(f"--ray {address}: could not connect: {type(exc).__name__}: {exc}") from None
        started = True
    try:
        n = tasks or max(1, int(ray.cluster_resources().get("CPU", 1)))
        remote = ray.remote(num_cpus=1)(_ray_job)
        # workers need not share the driver's working directory: absolute paths (on a shared file system)
        objects = [o if o.builtin or not Path(o.source).exists() else
                   ObjectSpec(o.id, str(Path(o.source).resolve()), o.relpath) for o in job.objects]
        out = str(Path(job.out).resolve())
        refs = {}
        for block in _ray_blocks(job.units, n):
            sub = _Job(job.cfg, objects, block, out, job.config_hash, job.n_chunks, job.version)
            refs[remote.remote(sub)] = block
        pending = list(refs)
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for r in ready:
                    _merge(total, ray.get(r))
                    for u in refs[r]:
                        tick(u.size, job.objects[u.obj].id)
        except BaseException:
            for r in pending:
                ray.cancel(r, force=True)
            raise
    finally:
        if started:
            ray.shutdown()
