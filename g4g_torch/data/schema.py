"""The grasp file: one versioned, pickle-free format, read and written here only.

``g4g grasp --out`` writes one; ``g4g generate`` writes one per (object, chunk) as
``OUT/grasps/<object id>/chunk_<c>.npz`` (or ``.h5``). ``g4g eval``, ``g4g viz``,
:class:`~g4g_torch.data.dataset.GraspDataset` and the experiments read them through
:func:`read_grasps` / :func:`load_scene`; :func:`grasp_files` turns a file or a ``g4g generate``
output folder into the list of its files.

A file holds the scene (robot, its model file and config, joint names, the qpos layout; the
object's name, path, scale, pose and surface sampling; the point-cloud seed, from which the
clouds are redrawn exactly) and per grasp: qpos, status, rounds, Player 2's escape, J,
penetration, and where present the controller's pre-grasp and squeeze qpos, the simulation
labels, the firm-grasp certificate and the clouds. Every key, its dtype and shape, and the
version history are in ``docs/formats.md``. Every array is plain numeric, bool or unicode, so
``np.load(f, allow_pickle=False)`` reads an npz.

Versions: this module writes :data:`FORMAT` (``g4g_torch.grasps/2``) and reads it, and the two
formats it replaced, ``g4g_torch.grasps/1`` (``g4g grasp``) and ``g4g_torch.training/1``
(``g4g generate``), which are upgraded on reading (:data:`LEGACY_FORMATS`). Files are written
atomically (:mod:`g4g_torch.util.files`) and validated first: a bad array is refused, naming the
key, before anything is written.

Only numpy is imported at module level (no torch).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from g4g_torch.game.status import STATUS_CODES, STATUS_NAMES
from g4g_torch.util.files import atomic_savez, atomic_write

__all__ = ["GraspFileError", "FORMAT", "LEGACY_FORMATS", "READABLE_FORMATS", "ROOT_LAYOUT", "TIMING_KEYS",
           "DERIVED_KEYS",
           "EXTENSIONS", "STATUS_CODES", "grasp_arrays", "save_grasps", "write_grasp_file", "write_chunk",
           "read_grasps", "read_chunk", "load_grasps", "validate", "grasp_files", "chunk_files", "chunk_path",
           "locate", "num_grasps", "hand_config_path", "check_hand", "load_hand_config_of", "object_source",
           "load_object_of", "draw_clouds", "clouds_of", "load_scene", "atomic_savez", "POINTS_DRAWS"]

#: the format this module writes
FORMAT = "g4g_torch.grasps/2"
GRASPS_V1 = "g4g_torch.grasps/1"
TRAINING_V1 = "g4g_torch.training/1"
#: older formats still read (upgraded to :data:`FORMAT` in memory)
LEGACY_FORMATS = (GRASPS_V1, TRAINING_V1)
READABLE_FORMATS = (FORMAT,) + LEGACY_FORMATS
#: the first seven entries of every qpos (root position, then its quaternion wxyz)
ROOT_LAYOUT = ("root_x", "root_y", "root_z", "root_qw", "root_qx", "root_qy", "root_qz")
#: keys that hold timings (everything else is reproducible bit for bit)
TIMING_KEYS = ("solve_seconds", "sim_seconds")
#: keys the readers add (views of qpos, and the format the file was written in); never stored
DERIVED_KEYS = ("root_pos", "root_quat", "joint_angles", "file_format")
#: file format -> suffix
EXTENSIONS = {"npz": ".npz", "hdf5": ".h5"}
SOURCES = ("grasp", "generate")
#: how the clouds are redrawn from ``points_seed``: one generator for the whole batch (``batch``),
#: one per grasp (``per_grasp``: grasp k from ``grasp_generator(points_seed, points_first_index + k)``),
#: or not at all (``stored``: the file holds them)
POINTS_DRAWS = ("batch", "per_grasp", "stored")

# key -> (kind, shape); kinds: U unicode, f float64, i int64, b bool; shape entries: "B" grasps,
# "M" joints, "Q" = 7 + M, "N" points, or an int
_SCENE = {
    "format": ("U", ()), "version": ("U", ()), "source": ("U", ()), "method": ("U", ()),
    "config_json": ("U", ()), "config_hash": ("U", ()),
    "robot": ("U", ()), "robot_file": ("U", ()), "robot_config": ("U", ()),
    "joint_names": ("U", ("M",)), "qpos_layout": ("U", ("Q",)),
    "object_id": ("U", ()), "object_name": ("U", ()), "object_path": ("U", ()), "object_relpath": ("U", ()),
    "object_scale": ("f", ()), "object_pose": ("f", (4, 4)),
    "object_surface_samples": ("i", ()), "object_surface_seed": ("i", ()),
    "points_seed": ("i", ()), "num_points": ("i", ()), "num_interior_points": ("i", ()),
    "points_draw": ("U", ()), "points_first_index": ("i", ()),
    "chunk_index": ("i", ()), "num_chunks": ("i", ()), "solve_seconds": ("f", ()),
    "controls": ("b", ()), "sim_labelled": ("b", ()), "certified": ("b", ()), "store_points": ("b", ()),
}
_SAMPLES = {
    "grasp_index": ("i", ("B",)), "qpos": ("f", ("B", "Q")),
    "pregrasp_qpos": ("f", ("B", "Q")), "squeeze_qpos": ("f", ("B", "Q")),
    "status": ("U", ("B",)), "rounds": ("i", ("B",)), "delta": ("f", ("B", 6)), "escape": ("f", ("B",)),
    "J": ("f", ("B",)), "violation_nominal": ("f", ("B",)), "violation_self": ("f", ("B",)),
}
#: flag -> (required keys, optional keys), present when the flag is True
_GROUPS = {
    "sim_labelled": ({"sim_success": ("b", ("B",)), "sim_success_dro": ("b", ("B",)),
                      "sim_success_strict": ("b", ("B",)), "sim_seconds": ("f", ())},
                     {"sim_displacement_m": ("f", ("B",)), "sim_penetration_m": ("f", ("B",)),
                      "sim_rotation_deg": ("f", ("B",))}),
    "certified": ({"certificate_escape": ("f", ("B",)), "certificate_escape_normalised": ("f", ("B",)),
                   "certificate_contact_tol": ("f", ())}, {}),
    "store_points": ({"object_points": ("f", ("B", "N", 3))}, {}),
}
_KNOWN = set(_SCENE) | set(_SAMPLES) | {k for req, opt in _GROUPS.values() for k in (*req, *opt)}
_KINDS = {"U": "unicode", "f": "float", "i": "int", "b": "bool"}


class GraspFileError(ValueError):
    """A file that is not a readable grasp file, or arrays that break the schema (the message
    names the file and the key)."""


def _err(path, msg: str) -> GraspFileError:
    return GraspFileError(f"{path}: {msg}" if path is not None else msg)


# ----------------------------------------------------------------------------- writing


def grasp_arrays(result, hand, obj, cfg, *, version: str = "", source: str = "grasp",
                 object_id: Optional[str] = None, object_relpath: str = "", config_hash: str = "",
                 chunk_index: int = 0, num_chunks: int = 1, grasp_start: int = 0,
                 controls: Optional[Tuple[np.ndarray, np.ndarray]] = None, sim=None, sim_seconds: float = 0.0,
                 certificate: Optional[Tuple[np.ndarray, Optional[np.ndarray]]] = None,
                 certificate_contact_tol: float = 0.0, store_points: bool = False) -> Dict[str, np.ndarray]:
    """The arrays of a grasp file (:data:`FORMAT`) for a :class:`~g4g_torch.solver.GraspResult`.

    Args:
        result: the solve's result; hand: its HandModel; obj: the ObjectModel; cfg: the
            GraspSolverCfg it ran with (``GraspSolver.cfg``).
        source: ``"grasp"`` (one file of ``g4g grasp``) or ``"generate"`` (a chunk).
        object_id, object_relpath: the object's id in a generate run (default: its name) and its
            path relative to the run's objects folder ("").
        config_hash, chunk_index, num_chunks, grasp_start: a chunk's run hash, its index and the
            object's number of chunks, and the index (among the object's grasps) of its first grasp.
        controls: (pregrasp_qpos, squeeze_qpos), each (B, 7+M), or None (stored as NaN).
        sim: a :class:`~g4g_torch.sim.evaluate.SimResult` (labels) or None; sim_seconds its time.
        certificate: (escape (B,), escape |delta / eps| (B,) or None) of the firm-grasp
            certificate, or None; certificate_contact_tol its contact tolerance (m).
        store_points: also store the clouds (B, N, 3) (else they are redrawn from the seed).
    """
    from dataclasses import asdict

    if source not in SOURCES:
        raise ValueError(f"source must be one of {', '.join(SOURCES)}, got {source!r}")
    B, M = result.num, len(result.joint_names)
    f64 = lambda t: np.asarray(t.detach().cpu().numpy() if hasattr(t, "detach") else t, dtype=np.float64)  # noqa: E731
    qpos = f64(result.qpos)
    nan = np.full((B, 7 + M), np.nan)
    solver = asdict(cfg)
    solver.pop("threads", None)  # speed only: files of the same solve are the same whatever the threads
    # the solver draws grasp k's cloud from its own generator (game.init.grasp_clouds, surface
    # points only); older files may hold a batch draw or interior points (draw_clouds)
    draw, first, n_int = "per_grasp", int(result.first_index), 0
    a = {
        "format": np.array(FORMAT), "version": np.array(str(version)), "source": np.array(source),
        "method": np.array(str(cfg.method)), "config_json": np.array(json.dumps(solver, sort_keys=True, default=str)),
        "config_hash": np.array(str(config_hash)),
        "robot": np.array(str(result.robot)), "robot_file": np.array(str(hand.config.model_path.name)),
        "robot_config": np.array(str(hand.config.path)),
        "joint_names": np.array([str(n) for n in result.joint_names]),
        "qpos_layout": np.array(list(ROOT_LAYOUT) + [str(n) for n in result.joint_names]),
        "object_id": np.array(str(obj.name if object_id is None else object_id)),
        "object_name": np.array(str(obj.name)),
        "object_path": np.array("" if obj.path is None else str(obj.path)),
        "object_relpath": np.array(str(object_relpath)),
        "object_scale": np.array(float(obj.scale)), "object_pose": np.eye(4),
        "object_surface_samples": np.array(int(obj.num_surface_samples), dtype=np.int64),
        "object_surface_seed": np.array(int(obj.surface_seed), dtype=np.int64),
        "points_seed": np.array(int(result.points_seed), dtype=np.int64),
        "num_points": np.array(int(result.object_points.shape[1]), dtype=np.int64),
        "num_interior_points": np.array(n_int, dtype=np.int64),
        "points_draw": np.array(draw), "points_first_index": np.array(int(first), dtype=np.int64),
        "chunk_index": np.array(int(chunk_index), dtype=np.int64),
        "num_chunks": np.array(int(num_chunks), dtype=np.int64),
        "solve_seconds": np.array(float(result.seconds)),
        "grasp_index": np.arange(grasp_start, grasp_start + B, dtype=np.int64),
        "qpos": qpos,
        "pregrasp_qpos": nan if controls is None else np.asarray(controls[0], dtype=np.float64),
        "squeeze_qpos": nan.copy() if controls is None else np.asarray(controls[1], dtype=np.float64),
        "controls": np.array(controls is not None),
        "status": np.array([str(s) for s in result.status]),
        "rounds": np.asarray(result.rounds.numpy(), dtype=np.int64),
        "delta": f64(result.delta), "escape": f64(result.delta_norm), "J": f64(result.J),
        "violation_nominal": f64(result.violation["nominal"]), "violation_self": f64(result.violation["self"]),
        "sim_labelled": np.array(sim is not None),
        "certified": np.array(certificate is not None),
        "store_points": np.array(bool(store_points)),
    }
    if sim is not None:
        for k in ("success", "success_dro", "success_strict"):
            a[f"sim_{k}"] = np.asarray(getattr(sim, k), dtype=bool).reshape(B)
        for k in ("displacement_m", "penetration_m", "rotation_deg"):
            if getattr(sim, k, None) is not None:
                a[f"sim_{k}"] = np.asarray(getattr(sim, k), dtype=np.float64).reshape(B)
        a["sim_seconds"] = np.array(float(sim_seconds))
    if certificate is not None:
        esc, esc_n = certificate
        a["certificate_escape"] = f64(esc).reshape(B)
        a["certificate_escape_normalised"] = np.full(B, np.nan) if esc_n is None else f64(esc_n).reshape(B)
        a["certificate_contact_tol"] = np.array(float(certificate_contact_tol))
    if store_points:
        a["object_points"] = np.asarray(result.object_points.detach().cpu().numpy(), dtype=np.float32)
    return a


def save_grasps(path, result, hand, obj, cfg, escape: Optional[np.ndarray] = None, version: str = "",
                escape_contact_tol: float = 0.0, escape_normalised: Optional[np.ndarray] = None,
                fmt: Optional[str] = None):
    """Write a :class:`~g4g_torch.solver.GraspResult` with its scene as one grasp file
    (``g4g grasp --out``). ``escape`` / ``escape_normalised``: the firm-grasp certificate's
    escapes (stored as ``certificate_escape`` / ``_normalised``), made with contact tolerance
    ``escape_contact_tol`` m; None: not certified. ``fmt``: npz or hdf5 (default: by suffix)."""
    cert = None if escape is None else (np.asarray(escape, dtype=np.float64), escape_normalised)
    arrays = grasp_arrays(result, hand, obj, cfg, version=version, source="grasp", certificate=cert,
                          certificate_contact_tol=escape_contact_tol)
    return write_grasp_file(path, arrays, fmt)


def _fmt_of(path: Path, fmt: Optional[str]) -> str:
    if fmt is None:
        return "hdf5" if path.suffix.lower() in (".h5", ".hdf5") else "npz"
    if fmt not in EXTENSIONS:
        raise ValueError(f"format must be npz or hdf5, got {fmt!r}")
    return fmt


def _h5py():
    try:
        import h5py
    except ImportError:
        raise ValueError("format hdf5 needs h5py: pip install 'g4g_torch[hdf5]'") from None
    return h5py


def write_grasp_file(path, arrays: Dict[str, np.ndarray], fmt: Optional[str] = None) -> Path:
    """Validate ``arrays`` (:func:`validate`) and write them atomically as a compressed npz or
    an hdf5 file (one dataset per key); ``fmt`` npz or hdf5, by default from the suffix (``.h5``
    / ``.hdf5``: hdf5). The readers' derived keys (:data:`DERIVED_KEYS`) are dropped."""
    path = Path(path)
    fmt = _fmt_of(path, fmt)
    arrays = {k: np.asarray(v) for k, v in arrays.items() if k not in DERIVED_KEYS}
    validate(arrays, path, writing=True)
    if fmt == "npz":
        return atomic_savez(path, arrays)
    h5py = _h5py()

    def w(tmp):
        with h5py.File(tmp, "w") as f:
            for k, a in arrays.items():
                if a.dtype.kind == "U":
                    f.create_dataset(k, data=a.astype(object), dtype=h5py.string_dtype())
                elif a.ndim >= 1 and a.size > 16:
                    f.create_dataset(k, data=a, compression="gzip")
                else:
                    f.create_dataset(k, data=a)

    return atomic_write(path, w, suffix=".h5")


def write_chunk(path, arrays: Dict[str, np.ndarray], fmt: str = "npz") -> Path:
    """One chunk of ``g4g generate``: :func:`write_grasp_file` with an explicit format."""
    return write_grasp_file(path, arrays, fmt)


# ----------------------------------------------------------------------------- validation


def _shape_of(spec, dims) -> Tuple:
    return tuple(dims.get(s, s) if isinstance(s, str) else s for s in spec)


def _check_array(data, path, key, kind, spec, dims):
    a = np.asarray(data[key])
    k = a.dtype.kind
    ok = {"U": k == "U", "f": k in "fiu", "i": k in "iu", "b": k == "b"}[kind]
    if not ok:
        raise _err(path, f"key {key!r} has dtype {a.dtype}, expected {_KINDS[kind]}")
    want = _shape_of(spec, dims)
    if a.shape != want:
        shown = "(" + ", ".join(str(s) for s in spec) + ")" if spec else "() (a scalar)"
        raise _err(path, f"key {key!r} has shape {a.shape}, expected {shown} = {want}")


def validate(data: Dict[str, np.ndarray], path=None, writing: bool = False) -> Dict[str, np.ndarray]:
    """Check a grasp file's arrays against :data:`FORMAT`: every required key present with its
    dtype and shape, the qpos layout, the status names, each flagged group complete. Raises
    ValueError naming ``path`` and the first bad key; ``writing``: also refuse unknown keys."""
    fmt = str(data.get("format", ""))
    if fmt != FORMAT:
        raise _err(path, f"key 'format' is {fmt!r}, expected {FORMAT!r}")
    for key in list(_SCENE) + list(_SAMPLES):
        if key not in data:
            raise _err(path, f"key {key!r} is missing from the grasp file")
    jn = np.asarray(data["joint_names"])
    if jn.ndim != 1:
        raise _err(path, f"key 'joint_names' has shape {jn.shape}, expected (M,)")
    q = np.asarray(data["qpos"])
    B = q.shape[0] if q.ndim >= 1 else -1
    dims = {"M": jn.shape[0], "Q": 7 + jn.shape[0], "B": B}
    if "object_points" in data:
        pts = np.asarray(data["object_points"])
        dims["N"] = pts.shape[1] if pts.ndim == 3 else -1
    for key, (kind, spec) in list(_SCENE.items()) + list(_SAMPLES.items()):
        _check_array(data, path, key, kind, spec, dims)
    layout = [str(s) for s in data["qpos_layout"]]
    if layout != list(ROOT_LAYOUT) + [str(s) for s in jn]:
        raise _err(path, f"key 'qpos_layout' is {layout[:9]}..., expected {list(ROOT_LAYOUT)} then joint_names")
    if str(data["points_draw"]) not in POINTS_DRAWS:
        raise _err(path, f"key 'points_draw' is {str(data['points_draw'])!r}, "
                         f"expected one of {', '.join(POINTS_DRAWS)}")
    if str(data["points_draw"]) == "stored" and not bool(data["store_points"]):
        raise _err(path, "key 'points_draw' is 'stored' but 'store_points' is false")
    if str(data["source"]) not in SOURCES:
        raise _err(path, f"key 'source' is {str(data['source'])!r}, expected one of {', '.join(SOURCES)}")
    bad = sorted({str(s) for s in np.asarray(data["status"]).ravel()} - set(STATUS_NAMES))
    if bad:
        raise _err(path, f"key 'status' holds {bad[0]!r}, not one of {', '.join(STATUS_NAMES)}")
    for flag, (req, opt) in _GROUPS.items():
        if not bool(data[flag]):
            continue
        for key, (kind, spec) in req.items():
            if key not in data:
                raise _err(path, f"key {key!r} is missing although {flag!r} is true")
            _check_array(data, path, key, kind, spec, dims)
        for key, (kind, spec) in opt.items():
            if key in data:
                _check_array(data, path, key, kind, spec, dims)
    if "object_points" in data and int(dims.get("N", -1)) != int(data["num_points"]):
        raise _err(path, f"key 'object_points' holds {dims.get('N')} points per grasp, key 'num_points' "
                         f"says {int(data['num_points'])}")
    if writing:
        unknown = sorted(set(data) - _KNOWN)
        if unknown:
            raise _err(path, f"key {unknown[0]!r} is not a key of {FORMAT} (docs/formats.md)")
    return data


# ----------------------------------------------------------------------------- reading


def _sniff(path: Path) -> Optional[str]:
    with open(path, "rb") as fh:
        head = fh.read(8)
    if head[:4] in (b"PK\x03\x04", b"PK\x05\x06"):
        return "npz"
    if head == b"\x89HDF\r\n\x1a\n":
        return "hdf5"
    if not head:
        return "empty"
    if path.suffix.lower() in (".h5", ".hdf5"):  # an hdf5 file with a user block
        return "hdf5"
    return None


def _not_grasp_file(path, why: str) -> GraspFileError:
    return GraspFileError(f"{path}: not a g4g_torch grasp file ({why})")


def _read_raw(path: Path, keys: Optional[Sequence[str]], skip: Sequence[str]) -> Dict[str, np.ndarray]:
    kind = _sniff(path)
    if kind == "empty":
        raise _not_grasp_file(path, "the file is empty")
    if kind is None:
        raise _not_grasp_file(path, "neither an npz nor an hdf5 file")
    data: Dict[str, np.ndarray] = {}
    if kind == "hdf5":
        h5py = _h5py()
        try:
            with h5py.File(path, "r") as f:
                names = list(f.keys())
                for k in (names if keys is None else [k for k in keys if k in names]):
                    if k in skip:
                        continue
                    ds = f[k]
                    if h5py.check_string_dtype(ds.dtype) is not None:
                        data[k] = np.array(ds.asstr()[()], dtype=str)
                    else:
                        data[k] = np.asarray(ds[()])
        except GraspFileError:
            raise
        except Exception as exc:
            raise _not_grasp_file(path, f"unreadable hdf5: {type(exc).__name__}: {exc}") from None
        return data
    try:
        z = np.load(path, allow_pickle=False)
    except Exception as exc:
        raise _not_grasp_file(path, f"unreadable npz: {type(exc).__name__}: {exc}") from None
    try:
        with z:
            names = list(z.files)
            for k in (names if keys is None else [k for k in keys if k in names]):
                if k in skip:
                    continue
                try:
                    data[k] = z[k]
                except ValueError as exc:
                    if "pickle" in str(exc):
                        raise _err(path, f"key {k!r} holds pickled objects; grasp files are pickle-free") from None
                    raise _err(path, f"key {k!r} is unreadable: {exc}") from None
                except Exception as exc:
                    raise _err(path, f"key {k!r} is unreadable: {type(exc).__name__}: {exc}") from None
    except GraspFileError:
        raise
    except Exception as exc:
        raise _not_grasp_file(path, f"unreadable npz: {type(exc).__name__}: {exc}") from None
    return data


def _need(d, path, key):
    if key not in d:
        raise _err(path, f"key {key!r} is missing from the grasp file")
    return d[key]


def _f64(d, path, key):
    return np.asarray(_need(d, path, key), dtype=np.float64)


def _upgrade_grasps_v1(d: Dict[str, np.ndarray], path) -> Dict[str, np.ndarray]:
    """A ``g4g_torch.grasps/1`` file (``g4g grasp`` before the unified format) as :data:`FORMAT`.

    grasps/1 stored IBR's |delta| as ``delta_norm`` and the certificate's escapes as ``escape``
    (all NaN where not certified); here ``escape`` is IBR's and the certificate has its keys."""
    q = _f64(d, path, "qpos")
    B = q.shape[0] if q.ndim == 2 else 0
    out = {k: v for k, v in d.items() if k not in ("root_pos", "root_quat", "joint_angles", "delta_norm",
                                                   "escape", "escape_contact_tol", "seconds")}
    cert = np.asarray(d["escape"], dtype=np.float64) if "escape" in d else np.full(B, np.nan)
    certified = bool(B) and not np.isnan(cert).all()
    nan = np.full(q.shape, np.nan)
    out.update({
        "format": np.array(FORMAT), "source": np.array("grasp"),
        "config_hash": np.array(""), "object_id": np.array(str(_need(d, path, "object_name"))),
        "object_relpath": np.array(""), "chunk_index": np.array(0, dtype=np.int64),
        "points_draw": np.array("batch"), "points_first_index": np.array(0, dtype=np.int64),
        "num_chunks": np.array(1, dtype=np.int64), "solve_seconds": np.array(float(d.get("seconds", np.nan))),
        "grasp_index": np.arange(B, dtype=np.int64), "qpos": q,
        "pregrasp_qpos": nan, "squeeze_qpos": nan.copy(), "controls": np.array(False),
        "escape": (_f64(d, path, "delta_norm") if "delta_norm" in d
                   else np.linalg.norm(_f64(d, path, "delta"), axis=-1)),
        "sim_labelled": np.array(False), "certified": np.array(certified), "store_points": np.array(False),
    })
    for k in ("delta", "J", "violation_nominal", "violation_self"):
        out[k] = _f64(d, path, k)
    if "rounds" in d:
        out["rounds"] = np.asarray(d["rounds"], dtype=np.int64)
    if certified:
        out["certificate_escape"] = cert
        out["certificate_escape_normalised"] = np.full(B, np.nan)  # grasps/1 did not store it
        out["certificate_contact_tol"] = np.array(float(d.get("escape_contact_tol", 0.0)))
    return out


def _upgrade_training_v1(d: Dict[str, np.ndarray], path) -> Dict[str, np.ndarray]:
    """A ``g4g_torch.training/1`` chunk (``g4g generate`` before the unified format) as :data:`FORMAT`:
    the same keys, with ``source`` and an empty ``config_json`` (the run's config.json has it)."""
    out = dict(d)
    out.update({"format": np.array(FORMAT), "source": np.array("generate"), "config_json": np.array(""),
                "points_draw": np.array("batch"), "points_first_index": np.array(0, dtype=np.int64)})
    return out


def _legacy_defaults(d: Dict[str, np.ndarray]) -> Dict[str, np.ndarray]:
    """Keys that older files of the legacy formats may lack (written before the feature), at the
    values the readers of those formats assumed."""
    q = np.asarray(d.get("qpos", np.zeros((0, 7))))
    defaults = {
        "version": np.array(""), "robot_file": np.array(""), "config_json": np.array(""), "config_hash": np.array(""),
        "object_path": np.array(""), "object_relpath": np.array(""), "object_scale": np.array(1.0),
        "object_pose": np.eye(4), "object_surface_samples": np.array(65536, dtype=np.int64),
        "object_surface_seed": np.array(0, dtype=np.int64), "num_interior_points": np.array(0, dtype=np.int64),
        "chunk_index": np.array(0, dtype=np.int64), "num_chunks": np.array(1, dtype=np.int64),
        "solve_seconds": np.array(np.nan), "controls": np.array(False), "sim_labelled": np.array(False),
        "certified": np.array(False), "store_points": np.array("object_points" in d),
    }
    for k, v in defaults.items():
        d.setdefault(k, v)
    if q.ndim == 2:
        d.setdefault("grasp_index", np.arange(q.shape[0], dtype=np.int64))
        d.setdefault("pregrasp_qpos", np.full(q.shape, np.nan))
        d.setdefault("squeeze_qpos", np.full(q.shape, np.nan))
        d.setdefault("rounds", np.ones(q.shape[0], dtype=np.int64))
        if "robot" in d and "joint_names" in d:
            d.setdefault("qpos_layout", np.array(list(ROOT_LAYOUT) + [str(n) for n in d["joint_names"]]))
    return d


_UPGRADE = {GRASPS_V1: lambda d, p: _legacy_defaults(_upgrade_grasps_v1(d, p)),
            TRAINING_V1: lambda d, p: _legacy_defaults(_upgrade_training_v1(d, p))}


def _add_derived(data: Dict[str, np.ndarray], file_format: str) -> Dict[str, np.ndarray]:
    q = data.get("qpos")
    if q is not None and np.ndim(q) == 2 and q.shape[1] >= 7:
        data["root_pos"], data["root_quat"], data["joint_angles"] = q[:, :3], q[:, 3:7], q[:, 7:]
    data["file_format"] = np.array(file_format)
    return data


def read_grasps(path, keys: Optional[Sequence[str]] = None, skip: Sequence[str] = ()) -> Dict[str, np.ndarray]:
    """Read one grasp file (any of :data:`READABLE_FORMATS`, npz or hdf5) as a dict of numpy
    arrays in :data:`FORMAT` (older formats are upgraded), validated, plus the derived keys
    ``root_pos`` (B, 3), ``root_quat`` (B, 4), ``joint_angles`` (B, M) (views of qpos) and
    ``file_format`` (the format the file was written in).

    ``keys``: only these (and ``format``), without the full validation; ``skip``: all but these.
    Raises FileNotFoundError for a missing file and ValueError naming the file (and the key)
    for anything that is not a readable grasp file."""
    path = Path(path)
    if not path.is_file():
        if path.is_dir():
            raise ValueError(f"{path}: is a folder, not a grasp file (grasp_files() lists a run folder's files)")
        raise FileNotFoundError(f"{path}: grasp file not found")
    want = None if keys is None else list(dict.fromkeys(["format", *keys]))
    data = _read_raw(path, want, skip)
    fmt = str(data.get("format", "")) if "format" in data else None
    if fmt not in READABLE_FORMATS:
        if fmt is None:
            raise _not_grasp_file(path, "it has no key 'format'")
        if fmt.startswith("g4g_torch."):
            raise _not_grasp_file(path, f"key 'format' is {fmt!r}, which this version of g4g_torch does not "
                                        f"read; it reads {', '.join(READABLE_FORMATS)}")
        raise _not_grasp_file(path, f"key 'format' is {fmt!r}")
    if keys is not None:
        if fmt != FORMAT:  # an older file: upgraded whole (grasps/1's 'escape' meant another thing)
            data = read_grasps(path, skip=skip)
        elif any(k in DERIVED_KEYS for k in keys):
            if {"root_pos", "root_quat", "joint_angles"} & set(keys) and "qpos" not in data:
                data = dict(_read_raw(path, ["qpos"], ()), **data)
            data = _add_derived(data, fmt)
        missing = [k for k in keys if k not in data]
        if missing:
            raise _err(path, f"key {missing[0]!r} is missing from the grasp file")
        return {k: data[k] for k in keys}
    if fmt != FORMAT:
        data = _UPGRADE[fmt](data, path)
    partial = bool(skip)
    if partial:  # skipped keys are not checked; a flag whose group was skipped is fine
        check = dict(data)
        for flag, (req, _) in _GROUPS.items():
            if any(k in skip for k in req):
                check[flag] = np.array(False)
        validate(check, path)
    else:
        validate(data, path)
    return _add_derived(data, fmt)


def read_chunk(path, keys: Optional[Sequence[str]] = None, skip: Sequence[str] = ()) -> Dict[str, np.ndarray]:
    """:func:`read_grasps` under the name ``g4g generate`` used for its chunks."""
    return read_grasps(path, keys=keys, skip=skip)


def load_grasps(path) -> Dict[str, np.ndarray]:
    """Read a grasp file: :func:`read_grasps` (every key)."""
    return read_grasps(path)


# ----------------------------------------------------------------------------- files and folders


def chunk_path(out, object_id: str, chunk: int, fmt: str = "npz") -> Path:
    """Where ``g4g generate`` writes chunk ``chunk`` of object ``object_id`` under ``out``."""
    return Path(out) / "grasps" / object_id / f"chunk_{chunk:05d}{EXTENSIONS[fmt]}"


def _chunks_in(d: Path, pattern: str) -> List[Path]:
    return sorted(p for p in d.glob(pattern) if p.is_file() and p.suffix in (".npz", ".h5")
                  and not p.name.startswith("."))


def chunk_files(out) -> List[Path]:
    """The finished chunk files of a ``g4g generate`` output folder (``OUT/grasps/*/chunk_*``),
    sorted (temporary files excluded)."""
    g = Path(out) / "grasps"
    if not g.is_dir():
        return []
    return _chunks_in(g, "*/chunk_*")


def grasp_files(path) -> List[Path]:
    """The grasp files of ``path``: a grasp file itself, or every chunk of a ``g4g generate``
    output folder (also given as its ``grasps/`` folder or one object's folder), sorted.

    FileNotFoundError if ``path`` does not exist; ValueError for a folder without chunks."""
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise FileNotFoundError(f"{p}: grasp file or folder not found")
    files = chunk_files(p) or _chunks_in(p, "*/chunk_*") or _chunks_in(p, "chunk_*")
    if not files:
        raise ValueError(f"{p}: no chunk files (grasps/*/chunk_*.npz or .h5) found; expected a grasp file "
                         f"or a g4g generate output folder")
    return files


def num_grasps(path) -> int:
    """The number of grasps in one grasp file (reads qpos only)."""
    q = read_grasps(path, keys=["qpos"])["qpos"]
    if np.ndim(q) != 2:
        raise _err(path, f"key 'qpos' has shape {np.shape(q)}, expected (B, 7 + M)")
    return int(q.shape[0])


def locate(path, index: int) -> Tuple[Path, int, int]:
    """Grasp ``index`` of a grasp file or run folder, counted over all its files in
    :func:`grasp_files`' order: (file, index in that file, total grasps). ValueError naming
    ``path`` when it is out of range."""
    files = grasp_files(path)
    counts = [num_grasps(f) for f in files]
    total = int(sum(counts))
    if not isinstance(index, (int, np.integer)) or not 0 <= index < total:
        what = "file" if Path(path).is_file() else f"folder ({len(files)} file{'s' if len(files) != 1 else ''})"
        raise ValueError(f"{path}: --index {index} is out of range; the {what} holds {total} grasps"
                         + (f" (0..{total - 1})" if total else ""))
    start = 0
    for f, n in zip(files, counts):
        if index < start + n:
            return f, int(index - start), total
        start += n
    raise AssertionError("unreachable")  # pragma: no cover


# ----------------------------------------------------------------------------- the scene


def hand_config_path(data: Dict[str, np.ndarray], path=None) -> Path:
    """The hand config a grasp file was made with: the shipped robot of its name, else its
    ``robot_config`` path (as stored, or relative to the file's folder)."""
    from g4g_torch.hand.registry import list_robots, resolve_robot_config

    robot = str(_need(data, path, "robot"))
    if robot in list_robots():
        return Path(resolve_robot_config(robot))
    cfg = Path(str(_need(data, path, "robot_config")))
    cands = [cfg] + ([Path(path).parent / cfg] if path is not None and not cfg.is_absolute() else [])
    for c in cands:
        if c.is_file():
            return c
    raise _err(path, f"robot {robot!r} is not a shipped robot and its config {str(cfg)!r} "
                     f"(key 'robot_config') was not found")


def check_hand(data: Dict[str, np.ndarray], hand_cfg, path=None):
    """``hand_cfg``, after checking it against the file's ``robot_file`` and ``joint_names``."""
    robot = str(data["robot"])
    rf = str(data.get("robot_file", ""))
    if rf and rf != hand_cfg.model_path.name:
        raise _err(path, f"key 'robot_file' is {rf!r} but robot {robot!r} now uses {hand_cfg.model_path.name!r}; "
                         f"the grasps were made on another model")
    jn = [str(s) for s in _need(data, path, "joint_names")]
    if jn != list(hand_cfg.joint_names):
        raise _err(path, f"key 'joint_names' does not match robot {robot!r}'s joints")
    return hand_cfg


def load_hand_config_of(data: Dict[str, np.ndarray], path=None):
    """The :class:`~g4g_torch.hand.config.HandConfig` of a grasp file (:func:`hand_config_path`),
    checked against the file's ``robot_file`` and ``joint_names``."""
    from g4g_torch.hand.config import load_hand_config

    return check_hand(data, load_hand_config(hand_config_path(data, path)), path)


def object_source(data: Dict[str, np.ndarray], object_root=None) -> Tuple[str, float, int, int]:
    """(source, scale, surface samples, surface seed) to load a grasp file's object with: its
    mesh path, or ``object_root / object_relpath`` when given (the meshes moved), or its
    built-in name."""
    path, rel = str(data.get("object_path", "")), str(data.get("object_relpath", ""))
    src = path or str(data.get("object_name", "")) or str(data.get("object_id", ""))
    if path and object_root is not None and rel:
        src = str(Path(object_root) / rel)
    return (src, float(data.get("object_scale", 1.0)), int(data.get("object_surface_samples", 65536)),
            int(data.get("object_surface_seed", 0)))


def load_object_of(data: Dict[str, np.ndarray], object_root=None, quiet: bool = False):
    """The :class:`~g4g_torch.objects.ObjectModel` of a grasp file (:func:`object_source`)."""
    import warnings

    from g4g_torch.objects import load_object

    src, scale, n, seed = object_source(data, object_root)
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore")
        return load_object(src, scale=scale, num_surface_samples=n, surface_seed=seed,
                           allow_large=True)  # its size was accepted when the file was written


def draw_clouds(obj, num_points: int, num_interior: int, seed: int, batch: int, draw: str = "batch",
                first_index: int = 0, dtype=None):
    """(batch, num_points, 3) clouds of ``obj`` as the solver draws them from ``seed``
    (``num_points - num_interior`` surface points, then the interior ones): with one generator
    for the batch (``draw="batch"``), or grasp k with its own generator
    (``"per_grasp"``: :func:`g4g_torch.game.init.grasp_generator` (seed, first_index + k))."""
    import torch

    dtype = dtype or torch.float64
    n_surf = int(num_points) - int(num_interior)
    if draw == "batch":
        g = torch.Generator().manual_seed(int(seed))
        return obj.sample_cloud(n_surf, int(num_interior), generator=g, batch=int(batch), dtype=dtype)
    if draw == "per_grasp":
        from g4g_torch.game.init import grasp_clouds

        return grasp_clouds(obj, n_surf, seed, first_index, batch, int(num_interior), dtype=dtype)[0]
    raise ValueError(f"points_draw {draw!r}: clouds are redrawn with 'batch' or 'per_grasp'")


def clouds_of(data: Dict[str, np.ndarray], obj, dtype=None, file=None):
    """(B, N, 3) the clouds of a grasp file: stored ones (``store_points``; read from ``file``
    when ``data`` was read without them), else redrawn from ``points_seed`` exactly as the
    solver drew them (:func:`draw_clouds` with the file's ``points_draw``)."""
    import torch

    dtype = dtype or torch.float64
    if bool(data.get("store_points", False)):
        pts = data.get("object_points")
        if pts is None:
            pts = read_grasps(file, keys=["object_points"])["object_points"]
        return torch.as_tensor(np.asarray(pts)).to(dtype)
    B = int(data["B"]) if "B" in data else int(np.shape(data["qpos"])[0])
    return draw_clouds(obj, int(data["num_points"]), int(data.get("num_interior_points", 0)), int(data["points_seed"]),
                       B, str(data.get("points_draw", "batch")), int(data.get("points_first_index", 0)), dtype)


def load_scene(path, dtype=None, object_root=None):
    """Rebuild the scene of one grasp file: (data, hand, object, clouds (B, N, 3)).

    The robot is a shipped name, else the config path it was made with; the object is a
    built-in name, or its mesh path and scale; the clouds (surface points, then any interior
    points) are the stored ones or are redrawn from the point-cloud seed exactly as the solver
    drew them.
    """
    import torch

    from g4g_torch.hand.model import HandModel

    dtype = dtype or torch.float64
    data = read_grasps(path)
    hand = HandModel(load_hand_config_of(data, path), dtype=dtype)
    obj = load_object_of(data, object_root)
    return data, hand, obj, clouds_of(data, obj, dtype)
