"""Rigid objects to grasp: meshes, convex decompositions, surface point clouds.

An :class:`ObjectModel` is one rigid object in its own frame, in metres. It holds

- ``mesh``: the surface as a :class:`trimesh.Trimesh`,
- ``convex_pieces``: a convex decomposition (list of convex ``Trimesh``), used for
  the volume of non-watertight meshes and by collision code,
- ``surface_points`` / ``surface_normals``: ``S`` points drawn once, uniformly by
  area, from the surface (``S = 65536`` by default), from which
  :meth:`ObjectModel.sample_points` picks ``N`` per trial, as the D(R,O) protocol
  does (65,536 surface samples once, then N random ones per trial).

Objects come from mesh files (:meth:`ObjectModel.from_file`: stl, obj, ply, glb)
or from the built-in set generated in code (:meth:`ObjectModel.builtin`,
:data:`BUILTIN_OBJECTS`); :func:`load_object` accepts either a built-in name or a
file path.

For a mesh file, a CoACD decomposition named ``coacd_allinone.obj`` lying in the
same folder (the CMapDataset / DRO-Grasp layout) is picked up automatically as
``convex_pieces``; each ``o`` body of that OBJ becomes one piece.

Bad input raises :class:`ObjectError` (a :class:`ValueError`) whose message names
the file (or the built-in name) and the offending value.

Sizes and units: an object whose largest extent (after ``scale``) exceeds
:data:`MAX_OBJECT_EXTENT` (0.5 m, a few hand spans) is refused with an
:class:`ObjectError` naming the scale and the extents (nearly always a file in
millimetres or centimetres read as metres: ``scale=0.001`` / ``--scale 0.001``
fixes millimetres) unless ``allow_large=True`` (``--allow-large``); one below
:data:`MIN_OBJECT_EXTENT` (5 mm) still loads, with an :class:`ObjectWarning`
(there is no flag for it, and a really wrong scale, say a metre file at 0.001,
usually ends far below that and is refused as flat, with the same units hint).

An open (not watertight) mesh loads with one :class:`ObjectWarning`, given when
the object is made: the collision terms only see a point cloud sampled from the
surface (a shell) and the simulation uses the convex pieces or hull, so a grasp
reaching into an opening may not hold; without convex pieces its volume (and
mass) is that of its convex hull.
"""
from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
import trimesh

from .builtin import BUILTIN_OBJECTS, builtin_geometry, builtin_names

__all__ = [
    "ObjectError",
    "ObjectWarning",
    "ObjectModel",
    "BUILTIN_OBJECTS",
    "SUPPORTED_EXTENSIONS",
    "DEFAULT_NUM_SURFACE_SAMPLES",
    "DEFAULT_DENSITY",
    "PIECES_FILENAME",
    "MAX_OBJECT_EXTENT",
    "MIN_OBJECT_EXTENT",
    "builtin_names",
    "load_object",
]

#: number of surface samples drawn once per object (the D(R,O) protocol's 65,536)
DEFAULT_NUM_SURFACE_SAMPLES = 65536
#: default density in kg/m^3
DEFAULT_DENSITY = 500.0
#: mesh file extensions :meth:`ObjectModel.from_file` accepts
SUPPORTED_EXTENSIONS = (".stl", ".obj", ".ply", ".glb")
#: name of the CoACD decomposition file looked for beside a mesh
PIECES_FILENAME = "coacd_allinone.obj"

#: smallest extent (m) below which a mesh counts as flat
_FLAT_EXTENT = 1e-4
#: largest extent (m) above which an object is refused (ObjectError) unless ``allow_large=True``:
#: a few hand spans (the shipped hands span 0.15-0.3 m; the built-ins and CMapDataset's objects are
#: at most 0.33 m). Larger is nearly always a mesh in mm / cm read as metres.
MAX_OBJECT_EXTENT = 0.5
#: largest extent (m) below which an object loads with an ObjectWarning (smaller than a fingertip:
#: probably a wrong ``scale``); not refused, as there is no flag to insist
MIN_OBJECT_EXTENT = 0.005


class ObjectError(ValueError):
    """Bad object input; the message names the file (or built-in) and the value."""


class ObjectWarning(UserWarning):
    """Suspicious but loadable object input (implausible size, hull volume used)."""


# ----------------------------------------------------------------------------
# mesh file loading
# ----------------------------------------------------------------------------


def _as_trimesh(loaded, label: str) -> trimesh.Trimesh:
    """A loaded trimesh object (Trimesh or Scene) as one Trimesh, or ObjectError."""
    if isinstance(loaded, trimesh.Scene):
        try:
            geoms = loaded.dump(concatenate=False)  # transforms applied
        except Exception as exc:  # pragma: no cover - trimesh internal failure
            raise ObjectError(f"{label}: could not flatten scene: {type(exc).__name__}: {exc}") from exc
        meshes = [g for g in geoms if isinstance(g, trimesh.Trimesh) and len(g.faces) > 0]
        if not meshes:
            raise ObjectError(
                f"{label}: mesh has no faces (no triangle geometry could be read from the "
                f"file; {len(geoms)} geometries in scene)"
            )
        return meshes[0] if len(meshes) == 1 else trimesh.util.concatenate(meshes)
    if isinstance(loaded, trimesh.Trimesh):
        return loaded
    raise ObjectError(
        f"{label}: mesh has no faces (file holds a {type(loaded).__name__}, not a triangle mesh)"
    )


def _read_mesh_file(path: Path, label: str | None = None) -> trimesh.Trimesh:
    """Read a mesh file unprocessed (so NaN vertices are still visible)."""
    label = label or str(path)
    if not path.exists():
        raise ObjectError(f"{label}: no such file")
    if not path.is_file():
        raise ObjectError(f"{label}: not a file")
    ext = path.suffix.lower()
    if ext not in SUPPORTED_EXTENSIONS:
        raise ObjectError(
            f"{label}: unsupported mesh extension {ext or '(none)'!r}; "
            f"supported: {', '.join(SUPPORTED_EXTENSIONS)}"
        )
    try:
        loaded = trimesh.load(str(path), file_type=ext[1:], process=False)
    except Exception as exc:
        raise ObjectError(
            f"{label}: could not parse {ext[1:]} file: {type(exc).__name__}: {exc}"
        ) from exc
    return _as_trimesh(loaded, label)


def _nonfinite_message(vertices: np.ndarray) -> str | None:
    v = np.asarray(vertices, dtype=np.float64)
    if v.size == 0 or np.isfinite(v).all():
        return None
    nan_rows = int(np.isnan(v).any(axis=1).sum())
    inf_rows = int((np.isinf(v).any(axis=1) & ~np.isnan(v).any(axis=1)).sum())
    parts = []
    if nan_rows:
        parts.append(f"{nan_rows} NaN")
    if inf_rows:
        parts.append(f"{inf_rows} inf")
    return " and ".join(parts) + (" vertex" if nan_rows + inf_rows == 1 else " vertices")


def _clean_copy(mesh, label: str, what: str = "mesh") -> trimesh.Trimesh:
    """Validated, processed copy of ``mesh`` (no faces / NaN -> ObjectError)."""
    if not isinstance(mesh, trimesh.Trimesh):
        raise ObjectError(f"{label}: {what} must be a trimesh.Trimesh, got {type(mesh).__name__}")
    if len(mesh.faces) == 0:
        raise ObjectError(f"{label}: {what} has no faces ({len(mesh.vertices)} vertices)")
    bad = _nonfinite_message(mesh.vertices)
    if bad:
        raise ObjectError(f"{label}: {what} has {bad}")
    out = trimesh.Trimesh(
        vertices=np.array(mesh.vertices, dtype=np.float64),
        faces=np.array(mesh.faces, dtype=np.int64),
        process=False,
    )
    out.process(validate=False)  # merge duplicate vertices (STL / glb soups)
    if len(out.faces) == 0:  # pragma: no cover - defensive
        raise ObjectError(f"{label}: {what} has no faces after cleaning")
    return out


def _split_pieces(mesh: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """The separate bodies of a multi-body mesh (e.g. a CoACD all-in-one OBJ).

    ``mesh`` must be unmerged (loaded with ``process=False``), so that pieces
    which touch one another stay separate.
    """
    parts = mesh.split(only_watertight=False)
    return [p for p in parts if len(p.faces) > 0]


def _load_pieces_file(path: Path) -> list[trimesh.Trimesh]:
    label = str(path)
    raw = _read_mesh_file(path, label)
    if len(raw.faces) == 0:
        raise ObjectError(f"{label}: convex pieces file has no faces")
    bad = _nonfinite_message(raw.vertices)
    if bad:
        raise ObjectError(f"{label}: convex pieces file has {bad}")
    return _split_pieces(raw)


# ----------------------------------------------------------------------------
# the object model
# ----------------------------------------------------------------------------


def _check_positive_finite(value, what: str, label: str) -> float:
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise ObjectError(f"{label}: {what} must be a positive finite number, got {value!r}") from None
    if not math.isfinite(f) or f <= 0:
        raise ObjectError(f"{label}: {what} must be a positive finite number, got {value!r}")
    return f


def _fmt_extents(ext) -> str:
    return "[" + ", ".join(f"{float(e):.4g}" for e in ext) + "]"


def _scale_hint(largest: float, scale: float, is_file: bool) -> str:
    """How to fix the size of an object of largest extent ``largest`` (m, at ``scale``): for a file,
    the first of mm / cm / inch (too large) or x1000 / x100 / x10 (too small) that lands in range."""
    large = largest > MAX_OBJECT_EXTENT
    if not is_file:  # built-ins and in-memory meshes are in metres already
        return f"its mesh is in metres: use a {'smaller' if large else 'larger'} scale (1 keeps its size)"
    if large:
        factors = (0.001, 0.01, 0.0254)
        head = ("wrong units? the scale converts the file's units to metres: --scale 0.001 "
                "(scale=0.001) for millimetres, 0.01 for centimetres")
    else:
        factors = (1000.0, 100.0, 10.0)
        head = "wrong units or scale? the scale converts the file's units to metres"
    for f in factors:
        if MIN_OBJECT_EXTENT <= largest * f <= MAX_OBJECT_EXTENT:
            return f"{head}; --scale {scale * f:g} would make it {largest * f:.3g} m"
    return head


def _open_mesh_details(m: trimesh.Trimesh) -> str:
    """Why ``m`` is not watertight: its boundary edges and holes, edges of more than two faces."""
    try:
        groups = trimesh.grouping.group_rows(m.edges_sorted, require_count=1)
        boundary = m.edges_sorted[groups] if len(groups) else np.zeros((0, 2), dtype=np.int64)
        counts = np.unique(trimesh.grouping.hashable_rows(m.edges_sorted), return_counts=True)[1]
        over = int((counts > 2).sum())
        parts = []
        if len(boundary):
            holes = len(trimesh.graph.connected_components(boundary, min_len=1))
            parts.append(f"{len(boundary)} boundary edge{'s' if len(boundary) != 1 else ''} around "
                         f"{holes} hole{'s' if holes != 1 else ''}")
        if over:
            parts.append(f"{over} edge{'s' if over != 1 else ''} shared by more than two faces")
        return ", ".join(parts) or "inconsistent face winding"
    except Exception:  # pragma: no cover - the counts are a courtesy
        return "open surface"


class ObjectModel:
    """One rigid object in its own frame, in metres.

    Parameters
    ----------
    mesh:
        Surface mesh in the file's units; ``scale`` is applied to a copy.
    name:
        Object name (default: ``path``'s stem, else ``"object"``).
    path:
        Source file, or None for built-ins / in-memory meshes.
    scale:
        Uniform factor applied to ``mesh`` and ``convex_pieces`` (file units -> m).
    convex_pieces:
        Convex decomposition in the same units as ``mesh`` (scaled likewise).
    num_surface_samples, surface_seed:
        ``S`` surface samples are drawn once with
        ``trimesh.sample.sample_surface(mesh, S, seed=surface_seed)``.
    density:
        kg/m^3, for :attr:`mass`.
    pieces_path:
        Where ``convex_pieces`` came from (informational).
    allow_large:
        Accept a largest extent (after ``scale``) above :data:`MAX_OBJECT_EXTENT`;
        else :class:`ObjectError` naming the scale, the extents and a fitting scale.

    Attributes
    ----------
    name, path, scale, mesh, convex_pieces, pieces_path, density,
    surface_points (S, 3) float tensor, surface_normals (S, 3) float tensor
    (outward face normals at the samples), surface_seed.
    """

    def __init__(
        self,
        mesh: trimesh.Trimesh,
        name: str | None = None,
        path: str | os.PathLike | None = None,
        scale: float = 1.0,
        convex_pieces: Sequence[trimesh.Trimesh] | None = None,
        num_surface_samples: int = DEFAULT_NUM_SURFACE_SAMPLES,
        surface_seed: int = 0,
        density: float = DEFAULT_DENSITY,
        pieces_path: str | os.PathLike | None = None,
        allow_large: bool = False,
    ):
        self.path = None if path is None else str(path)
        self.name = str(name) if name is not None else (Path(self.path).stem if self.path else "object")
        label = self.path or self.name
        self._label = label

        self.scale = _check_positive_finite(scale, "scale", label)
        self.density = _check_positive_finite(density, "density", label)
        if isinstance(num_surface_samples, bool) or not isinstance(num_surface_samples, (int, np.integer)):
            raise ObjectError(
                f"{label}: num_surface_samples must be a positive int, got {num_surface_samples!r}"
            )
        if int(num_surface_samples) < 1:
            raise ObjectError(
                f"{label}: num_surface_samples must be a positive int, got {num_surface_samples!r}"
            )
        self.surface_seed = int(surface_seed)

        m = _clean_copy(mesh, label)
        if self.scale != 1.0:
            m.apply_scale(self.scale)

        ext = m.extents
        largest = float(ext.max())
        if float(ext.min()) < _FLAT_EXTENT:
            tiny = ""
            if largest < MIN_OBJECT_EXTENT:
                tiny = (f"; the whole object is tiny at scale {self.scale:g} (largest {largest:.3g} m): "
                        + _scale_hint(largest, self.scale, self.path is not None))
            raise ObjectError(
                f"{label}: mesh is flat (zero volume): extents {_fmt_extents(ext)} m, "
                f"smallest {float(ext.min()):.3g} m < {_FLAT_EXTENT:g} m{tiny}"
            )
        if largest > MAX_OBJECT_EXTENT and not allow_large:
            flag = "--allow-large (allow_large=True)"
            raise ObjectError(
                f"{label}: object is too large to grasp at scale {self.scale:g}: extents "
                f"{_fmt_extents(ext)} m, largest {largest:.4g} m > {MAX_OBJECT_EXTENT:g} m (a few hand "
                f"spans); {_scale_hint(largest, self.scale, self.path is not None)}; to grasp it at "
                f"this size anyway pass {flag}"
            )
        try:
            with np.errstate(all="ignore"):  # degenerate hulls divide by ~0 inside trimesh
                hull_volume = float(m.convex_hull.volume)
        except Exception as exc:
            raise ObjectError(
                f"{label}: mesh has zero volume (convex hull failed: {type(exc).__name__}: {exc}); "
                f"extents {_fmt_extents(ext)} m"
            ) from exc
        if not hull_volume > 1e-6 * float(np.prod(ext)):
            raise ObjectError(
                f"{label}: mesh has (near) zero volume: convex hull volume {hull_volume:.3g} m^3 "
                f"with extents {_fmt_extents(ext)} m"
            )
        self._hull_volume = hull_volume
        if largest < MIN_OBJECT_EXTENT:
            warnings.warn(
                f"{label}: object is implausibly small for grasping at scale {self.scale:g}: extents "
                f"{_fmt_extents(ext)} m (largest {largest:.4g} m < {MIN_OBJECT_EXTENT:g} m); "
                f"{_scale_hint(largest, self.scale, self.path is not None)}",
                ObjectWarning,
                stacklevel=3,
            )
        self.mesh = m

        pieces_label = str(pieces_path) if pieces_path is not None else label
        self.pieces_path = None if pieces_path is None else str(pieces_path)
        pieces: list[trimesh.Trimesh] = []
        for i, p in enumerate(convex_pieces or ()):
            q = _clean_copy(p, pieces_label, what=f"convex piece {i}")
            if self.scale != 1.0:
                q.apply_scale(self.scale)
            pieces.append(q)
        self.convex_pieces = pieces
        if not m.is_watertight:  # once per object, here; volume / mass say nothing more
            if pieces:
                sim = (f"its {len(pieces)} convex pieces"
                       + (f" ({Path(self.pieces_path).name})" if self.pieces_path else ""))
                vol = ""
            else:
                sim = "a CoACD decomposition (if the coacd package is installed) or else its convex hull"
                vol = (f"; without convex pieces its volume and mass are its convex hull's "
                       f"({hull_volume:.4g} m^3, an over-estimate for non-convex objects)"
                       + (f": put a {PIECES_FILENAME} beside the mesh" if self.path else ""))
            warnings.warn(
                f"{label}: mesh is not watertight ({_open_mesh_details(m)}); the collision terms see "
                f"only a point cloud sampled from its surface (a shell) and the simulation uses {sim}, "
                f"so a grasp reaching into an opening may not hold{vol}",
                ObjectWarning,
                stacklevel=3,
            )

        pts, face_idx = trimesh.sample.sample_surface(m, int(num_surface_samples), seed=self.surface_seed)
        self.surface_points = torch.as_tensor(np.asarray(pts), dtype=torch.float32)
        self.surface_normals = torch.as_tensor(
            np.asarray(m.face_normals[face_idx]), dtype=torch.float32
        )
        self._volume: float | None = None
        self._interior: torch.Tensor | None = None  # interior_points(), made on first use

    # ------------------------------------------------------------------ loaders

    @classmethod
    def from_file(
        cls,
        path: str | os.PathLike,
        scale: float = 1.0,
        name: str | None = None,
        num_surface_samples: int = DEFAULT_NUM_SURFACE_SAMPLES,
        surface_seed: int = 0,
        pieces=None,
        density: float = DEFAULT_DENSITY,
        allow_large: bool = False,
    ) -> "ObjectModel":
        """Load a mesh file (stl, obj, ply, glb; a glb/scene is concatenated).

        ``pieces``: None looks for ``coacd_allinone.obj`` beside the mesh (each of
        its bodies is one convex piece); a path loads that file's bodies; a
        sequence of ``Trimesh`` is used as given; False means no pieces.
        Pieces are in the mesh file's units and get the same ``scale``.

        An object larger than :data:`MAX_OBJECT_EXTENT` after ``scale`` raises
        :class:`ObjectError` (wrong units?) unless ``allow_large=True``; an open
        mesh gives one :class:`ObjectWarning` (see the module's docstring).
        """
        p = Path(path)
        label = str(path)
        _check_positive_finite(scale, "scale", label)
        raw = _read_mesh_file(p, label)

        pieces_path = None
        piece_meshes: list[trimesh.Trimesh] = []
        if pieces is None:
            cand = p.parent / PIECES_FILENAME
            if cand.is_file():
                pieces_path = cand
                piece_meshes = _load_pieces_file(cand)
        elif pieces is False:
            pass
        elif isinstance(pieces, (str, os.PathLike)):
            pieces_path = Path(pieces)
            piece_meshes = _load_pieces_file(pieces_path)
        else:
            piece_meshes = list(pieces)
            if not all(isinstance(q, trimesh.Trimesh) for q in piece_meshes):
                raise ObjectError(
                    f"{label}: pieces must be None, False, a path or a list of trimesh.Trimesh, "
                    f"got {type(pieces).__name__}"
                )
        return cls(
            raw,
            name=name if name is not None else p.stem,
            path=label,
            scale=scale,
            convex_pieces=piece_meshes,
            num_surface_samples=num_surface_samples,
            surface_seed=surface_seed,
            density=density,
            pieces_path=pieces_path,
            allow_large=allow_large,
        )

    @classmethod
    def builtin(
        cls,
        name: str,
        scale: float = 1.0,
        num_surface_samples: int = DEFAULT_NUM_SURFACE_SAMPLES,
        surface_seed: int = 0,
        density: float = DEFAULT_DENSITY,
        allow_large: bool = False,
    ) -> "ObjectModel":
        """A built-in object (see :data:`BUILTIN_OBJECTS`), generated in code (``allow_large``:
        as for :meth:`from_file`, for a ``scale`` that makes it larger than :data:`MAX_OBJECT_EXTENT`)."""
        if name not in BUILTIN_OBJECTS:
            raise ObjectError(
                f"{name!r}: unknown built-in object; built-ins: {', '.join(BUILTIN_OBJECTS)}"
            )
        mesh, pieces = builtin_geometry(name)
        return cls(
            mesh,
            name=name,
            path=None,
            scale=scale,
            convex_pieces=pieces,
            num_surface_samples=num_surface_samples,
            surface_seed=surface_seed,
            density=density,
            allow_large=allow_large,
        )

    # --------------------------------------------------------------- properties

    @property
    def num_surface_samples(self) -> int:
        return int(self.surface_points.shape[0])

    @property
    def is_watertight(self) -> bool:
        return bool(self.mesh.is_watertight)

    @property
    def extents(self) -> np.ndarray:
        """(3,) extents of the axis-aligned bounding box, in m."""
        return np.asarray(self.mesh.extents, dtype=np.float64).copy()

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) min / max corners of the axis-aligned bounding box, in m."""
        return np.asarray(self.mesh.bounds, dtype=np.float64).copy()

    @property
    def volume(self) -> float:
        """Volume in m^3.

        ``mesh.volume`` when the mesh is watertight; else the sum of the convex
        pieces' volumes; else the convex-hull volume (the ObjectWarning given when
        the object was made says so).
        """
        if self._volume is None:
            if self.is_watertight:
                v = abs(float(self.mesh.volume))
            elif self.convex_pieces:
                v = float(sum(abs(float(p.volume)) for p in self.convex_pieces))
            else:
                v = self._hull_volume
            self._volume = v
        return self._volume

    @property
    def mass(self) -> float:
        """density * volume, in kg."""
        return self.density * self.volume

    # ----------------------------------------------------------------- sampling

    def sample_points(
        self,
        n: int = 512,
        seed: int | None = None,
        generator: torch.Generator | None = None,
        batch: int | None = None,
        device=None,
        dtype: torch.dtype = torch.float32,
        return_normals: bool = False,
    ):
        """Pick ``n`` of the ``S`` surface samples at random, without replacement.

        Indices are ``torch.randperm(S, generator=g)[:n]``; ``g`` is
        ``generator`` if given, else a fresh CPU generator seeded with ``seed``,
        else torch's global generator. Returns ``(n, 3)``, or ``(batch, n, 3)``
        when ``batch`` is given (each row an independent draw from the same
        generator, so row 0 equals the unbatched draw with the same seed).
        With ``return_normals`` also returns the matching outward normals.
        """
        S = self.num_surface_samples
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ObjectError(f"{self._label}: n must be a positive int, got n={n!r}")
        if n > S:
            raise ObjectError(
                f"{self._label}: cannot pick n={n} points without replacement from "
                f"S={S} surface samples"
            )
        if batch is not None and (isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or batch < 1):
            raise ObjectError(f"{self._label}: batch must be a positive int or None, got batch={batch!r}")
        if seed is not None and generator is not None:
            raise ValueError("sample_points: pass seed or generator, not both")
        g = generator
        if seed is not None:
            g = torch.Generator(device="cpu")
            g.manual_seed(int(seed))
        perm_device = g.device if g is not None else torch.device("cpu")

        def draw() -> torch.Tensor:
            return torch.randperm(S, generator=g, device=perm_device)[: int(n)]

        src_dev = self.surface_points.device
        if batch is None:
            idx = draw().to(src_dev)
        else:
            idx = torch.stack([draw() for _ in range(int(batch))]).to(src_dev)
        device = src_dev if device is None else device
        pts = self.surface_points[idx].to(device=device, dtype=dtype)
        if return_normals:
            nrm = self.surface_normals[idx].to(device=device, dtype=dtype)
            return pts, nrm
        return pts

    INTERIOR_DEPTHS = (0.004, 0.008, 0.012, 0.016)  #: depths (m) of the interior shells
    INTERIOR_SOURCES = 8192  #: surface samples the shells are made from

    def interior_points(self) -> torch.Tensor:
        """(P, 3) points inside the object: the first :attr:`INTERIOR_SOURCES` surface samples
        moved inwards along their normals by each of :attr:`INTERIOR_DEPTHS`, kept where they are
        at least 0.9 x that depth from every surface sample (so the shell did not cross a thin part) and behind the surface by a
        majority of their 8 nearest samples' outward normals (robust to meshes that are not
        watertight or have a few flipped faces).

        A surface point cloud has no inside: a finger that slips through a gap between its
        points can rest inside the object with every point clear of it. These points make the
        object solid for the non-penetration terms. Cached; empty (0, 3) for objects too thin
        for the shallowest shell.
        """
        if self._interior is None:
            from scipy.spatial import cKDTree

            pts = self.surface_points.double().cpu().numpy()
            nrm = self.surface_normals.double().cpu().numpy()
            tree = cKDTree(pts)
            keep = []
            m = min(len(pts), self.INTERIOR_SOURCES)  # the samples are in random order already
            for d in self.INTERIOR_DEPTHS:
                c = pts[:m] - d * nrm[:m]
                dist, _ = tree.query(c)
                c = c[dist >= 0.9 * d]
                if len(c) == 0:
                    continue
                _, nb = tree.query(c, k=8)
                inside = (np.einsum("pkj,pkj->pk", c[:, None, :] - pts[nb], nrm[nb]) < 0).mean(1) > 0.5
                keep.append(c[inside])
            arr = np.concatenate(keep) if keep else np.zeros((0, 3))
            self._interior = torch.as_tensor(arr, dtype=torch.float32)
        return self._interior.to(device=self.surface_points.device)

    def sample_cloud(self, n: int, n_interior: int = 0, generator: torch.Generator | None = None,
                     batch: int | None = None, device=None, dtype: torch.dtype = torch.float32,
                     return_normals: bool = False):
        """:meth:`sample_points` (``n`` surface points, drawn first from ``generator``), followed
        by ``n_interior`` of :meth:`interior_points` drawn from the same generator (with
        replacement when the pool is smaller). Returns ``(n + n_interior, 3)`` or
        ``(batch, n + n_interior, 3)``; with ``n_interior = 0`` exactly :meth:`sample_points`.
        With ``return_normals`` also the points' outward normals, zeros for the interior points
        (the same draws either way).
        """
        if isinstance(n_interior, bool) or not isinstance(n_interior, (int, np.integer)) or n_interior < 0:
            raise ObjectError(f"{self._label}: n_interior must be an int >= 0, got {n_interior!r}")
        pts = self.sample_points(n, generator=generator, batch=batch, device=device, dtype=dtype,
                                 return_normals=return_normals)
        if return_normals:
            pts, nrm = pts
        if not n_interior:
            return (pts, nrm) if return_normals else pts
        pool = self.interior_points()
        if pool.shape[0] == 0:
            raise ObjectError(f"{self._label}: no interior points (the object is thinner than "
                              f"{2 * self.INTERIOR_DEPTHS[0] * 1000:g} mm everywhere); use n_interior=0")
        rows = 1 if batch is None else int(batch)
        P = pool.shape[0]
        idx = []
        for _ in range(rows):
            if P >= n_interior:
                idx.append(torch.randperm(P, generator=generator)[: int(n_interior)])
            else:
                idx.append(torch.randint(0, P, (int(n_interior),), generator=generator))
        inner = pool[torch.stack(idx).to(pool.device)].to(device=pts.device, dtype=dtype)
        out = torch.cat([pts, inner[0] if batch is None else inner], dim=-2)
        if return_normals:
            return out, torch.cat([nrm, torch.zeros_like(out[..., nrm.shape[-2]:, :])], dim=-2)
        return out

    # ---------------------------------------------------------------------- PCA

    def pca_frame(self, points=None) -> tuple[torch.Tensor, torch.Tensor]:
        """Object frame from principal component analysis.

        Returns ``(centre (3,), axes (3, 3))``. ``centre`` is the centre of the
        axis-aligned bounding box of the points (our reading of the paper's
        "geometric centre"; unlike the mean it does not depend on how densely
        parts of the surface are sampled). ``axes`` has the principal axes of the
        point covariance as columns, sorted by descending eigenvalue, each of the
        first two with its largest-magnitude component positive, the third their
        cross product (right-handed, det = +1).

        ``points``: an (N, 3) tensor / array; default the object's surface samples.
        """
        if points is None:
            pts = self.surface_points
        else:
            pts = torch.as_tensor(points)
        if pts.ndim != 2 or pts.shape[-1] != 3 or pts.shape[0] < 3:
            raise ObjectError(f"{self._label}: pca_frame needs (N>=3, 3) points, got shape {tuple(pts.shape)}")
        out_dtype = pts.dtype if pts.is_floating_point() else torch.float32
        p = pts.detach().to(torch.float64)
        if not torch.isfinite(p).all():
            raise ObjectError(f"{self._label}: pca_frame points contain NaN/inf")
        centre = 0.5 * (p.min(dim=0).values + p.max(dim=0).values)
        q = p - p.mean(dim=0)
        cov = q.T @ q / max(p.shape[0] - 1, 1)
        evals, evecs = torch.linalg.eigh(cov)  # ascending
        order = torch.argsort(evals, descending=True)
        axes = evecs[:, order]
        cols = []
        for k in range(2):
            a = axes[:, k]
            i = int(torch.argmax(a.abs()))
            if a[i] < 0:
                a = -a
            cols.append(a)
        cols.append(torch.linalg.cross(cols[0], cols[1]))
        axes = torch.stack(cols, dim=1)
        return centre.to(device=pts.device, dtype=out_dtype), axes.to(device=pts.device, dtype=out_dtype)

    # ------------------------------------------------------------------- misc

    def to(self, device=None, dtype: torch.dtype | None = None) -> "ObjectModel":
        """Move the cached tensors (surface points / normals); returns self."""
        if dtype is not None and not (isinstance(dtype, torch.dtype) and dtype.is_floating_point):
            raise ObjectError(f"{self._label}: dtype must be a floating torch dtype, got {dtype!r}")
        self.surface_points = self.surface_points.to(device=device, dtype=dtype)
        self.surface_normals = self.surface_normals.to(device=device, dtype=dtype)
        return self

    @property
    def device(self) -> torch.device:
        return self.surface_points.device

    def describe(self) -> dict:
        """Summary: name, extents_m, volume_m3, mass_kg, watertight, path, ..."""
        return {
            "name": self.name,
            "path": self.path,
            "extents_m": [float(e) for e in self.extents],
            "volume_m3": float(self.volume),
            "mass_kg": float(self.mass),
            "watertight": self.is_watertight,
            "scale": self.scale,
            "num_faces": int(len(self.mesh.faces)),
            "num_convex_pieces": len(self.convex_pieces),
            "pieces_path": self.pieces_path,
            "num_surface_samples": self.num_surface_samples,
        }

    def __repr__(self) -> str:
        return (
            f"ObjectModel(name={self.name!r}, path={self.path!r}, extents_m={_fmt_extents(self.extents)}, "
            f"faces={len(self.mesh.faces)}, pieces={len(self.convex_pieces)}, S={self.num_surface_samples})"
        )


def load_object(name_or_path: str | os.PathLike, scale: float = 1.0, allow_large: bool = False,
                **kw) -> ObjectModel:
    """A built-in by name, or a mesh file by path (extra keywords go to the loader).

    ``allow_large``: accept an object larger than :data:`MAX_OBJECT_EXTENT` after ``scale``
    (else :class:`ObjectError`, which suggests a ``scale``).
    """
    if isinstance(name_or_path, str) and name_or_path in BUILTIN_OBJECTS:
        return ObjectModel.builtin(name_or_path, scale=scale, allow_large=allow_large, **kw)
    p = Path(name_or_path)
    if p.exists():
        return ObjectModel.from_file(p, scale=scale, allow_large=allow_large, **kw)
    raise ObjectError(
        f"{str(name_or_path)!r}: neither a built-in object nor an existing file; "
        f"built-ins: {', '.join(BUILTIN_OBJECTS)}"
    )
