"""Tests for g4g_torch.objects (CPU, fast)."""
from __future__ import annotations

import json
import math
import os
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh

from g4g_torch.objects import (
    BUILTIN_OBJECTS,
    ObjectError,
    ObjectModel,
    ObjectWarning,
    builtin_names,
    load_object,
)

S_SMALL = 4096  # surface samples for tests that do not need the full 65536


def _write_box(path: Path, extents=(0.05, 0.04, 0.03)) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=extents)
    box.export(str(path))
    return box


# --------------------------------------------------------------------- built-ins


@pytest.fixture(scope="module")
def builtins() -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ObjectWarning)  # no built-in may warn
        return {n: ObjectModel.builtin(n) for n in BUILTIN_OBJECTS}


def test_builtin_list():
    names = builtin_names()
    assert len(names) >= 12
    assert names == list(BUILTIN_OBJECTS)
    assert len(set(names)) == len(names)
    for required in [
        "cube_small", "cube_large", "box_cereal", "box_flat", "cylinder_can", "cylinder_thin",
        "sphere", "capsule", "torus", "cone", "bottle", "mug", "ellipsoid", "plate",
    ]:
        assert required in names


def test_every_builtin_loads(builtins):
    for name, obj in builtins.items():
        assert obj.name == name and obj.path is None
        ext = obj.extents
        assert ext.shape == (3,)
        assert ext.min() >= 0.005 and ext.max() <= 1.0, (name, ext)
        assert obj.volume > 0, name
        assert obj.mass == pytest.approx(500.0 * obj.volume, rel=1e-12)
        assert obj.surface_points.shape == (65536, 3)
        assert obj.surface_points.dtype == torch.float32
        assert obj.surface_normals.shape == (65536, 3)
        assert len(obj.convex_pieces) >= 1, name
        for p in obj.convex_pieces:
            assert p.is_convex, name
        # centred near the origin
        assert np.abs(obj.bounds.mean(axis=0)).max() < 1e-6, name
        d = obj.describe()
        for key in ["name", "extents_m", "volume_m3", "mass_kg", "watertight", "path"]:
            assert key in d
        assert isinstance(d["extents_m"], list) and len(d["extents_m"]) == 3
        json.dumps(d)


def test_builtin_analytic_volumes(builtins):
    b = builtins
    assert b["cube_small"].volume == pytest.approx(0.04**3, rel=1e-9)
    assert b["cube_large"].volume == pytest.approx(0.07**3, rel=1e-9)
    assert b["box_cereal"].volume == pytest.approx(0.12 * 0.05 * 0.18, rel=1e-9)
    assert b["pyramid"].volume == pytest.approx(0.06**2 * 0.06 / 3, rel=1e-9)
    assert b["cylinder_can"].volume == pytest.approx(math.pi * 0.033**2 * 0.12, rel=1e-2)
    assert b["cylinder_thin"].volume == pytest.approx(math.pi * 0.01**2 * 0.14, rel=1e-2)
    assert b["plate"].volume == pytest.approx(math.pi * 0.07**2 * 0.012, rel=1e-2)
    assert b["sphere"].volume == pytest.approx(4 / 3 * math.pi * 0.033**3, rel=1e-2)
    assert b["capsule"].volume == pytest.approx(math.pi * 0.02**2 * 0.08 + 4 / 3 * math.pi * 0.02**3, rel=1e-2)
    assert b["cone"].volume == pytest.approx(math.pi * 0.035**2 * 0.09 / 3, rel=1e-2)
    assert b["ellipsoid"].volume == pytest.approx(4 / 3 * math.pi * 0.045 * 0.035 * 0.03, rel=1e-2)
    torus = 2 * math.pi**2 * 0.04 * 0.015**2
    assert b["torus"].volume == pytest.approx(torus, rel=1e-2)
    pieces = sum(p.volume for p in b["torus"].convex_pieces)
    assert len(b["torus"].convex_pieces) == 12
    assert pieces == pytest.approx(torus, rel=0.04)
    assert b["cube_small"].extents == pytest.approx([0.04] * 3)
    assert b["cylinder_can"].extents == pytest.approx([0.066, 0.066, 0.12])


def test_mug_and_bottle_pieces(builtins):
    mug = builtins["mug"]
    assert len(mug.convex_pieces) >= 3
    assert mug.volume == pytest.approx(sum(p.volume for p in mug.convex_pieces), rel=1e-9)
    bottle = builtins["bottle"]
    assert len(bottle.convex_pieces) == 2
    assert bottle.volume == pytest.approx(sum(p.volume for p in bottle.convex_pieces), rel=1e-6)
    assert bottle.extents == pytest.approx([0.07, 0.07, 0.22])


def test_builtin_deterministic():
    a = ObjectModel.builtin("bottle", num_surface_samples=S_SMALL)
    b = ObjectModel.builtin("bottle", num_surface_samples=S_SMALL)
    assert torch.equal(a.surface_points, b.surface_points)
    c = ObjectModel.builtin("bottle", num_surface_samples=S_SMALL, surface_seed=1)
    assert not torch.equal(a.surface_points, c.surface_points)


def test_builtin_scale_and_unknown():
    o = ObjectModel.builtin("cube_small", scale=2.0, num_surface_samples=S_SMALL)
    assert o.extents == pytest.approx([0.08] * 3)
    assert o.volume == pytest.approx(0.08**3)
    with pytest.raises(ObjectError, match="no_such_object"):
        ObjectModel.builtin("no_such_object")


def test_load_object(tmp_path):
    o = load_object("sphere", num_surface_samples=S_SMALL)
    assert o.name == "sphere"
    f = tmp_path / "thing.stl"
    _write_box(f)
    o = load_object(str(f), scale=2.0, num_surface_samples=S_SMALL)
    assert o.volume == pytest.approx(8 * 0.05 * 0.04 * 0.03, rel=1e-6)
    with pytest.raises(ObjectError) as ei:
        load_object("definitely_not_an_object")
    msg = str(ei.value)
    assert "definitely_not_an_object" in msg and "cube_small" in msg and "mug" in msg


# ------------------------------------------------------------------- sampling


def test_sample_points_on_surface(builtins):
    cube = builtins["cube_small"]
    pts = cube.sample_points(512, seed=0)
    assert pts.shape == (512, 3) and pts.dtype == torch.float32
    p = pts.double().numpy()
    # analytic surface of the 4 cm cube centred at the origin
    assert np.abs(p).max() <= 0.02 + 1e-7
    assert np.abs(np.abs(p).max(axis=1) - 0.02).max() < 1e-6
    _, dist, _ = trimesh.proximity.closest_point(cube.mesh, p)
    assert dist.max() < 1e-6
    # the picked points are distinct surface samples
    assert torch.unique(pts, dim=0).shape[0] == 512


def test_sample_points_determinism(builtins):
    obj = builtins["sphere"]
    a = obj.sample_points(256, seed=3)
    b = obj.sample_points(256, seed=3)
    c = obj.sample_points(256, seed=4)
    assert torch.equal(a, b)
    assert not torch.equal(a, c)
    # the protocol: randperm(S)[:n] of the once-drawn samples
    g = torch.Generator().manual_seed(3)
    idx = torch.randperm(obj.num_surface_samples, generator=g)[:256]
    assert torch.equal(a, obj.surface_points[idx])


def test_sample_points_generator_and_batch(builtins):
    obj = builtins["torus"]
    g1 = torch.Generator().manual_seed(7)
    g2 = torch.Generator().manual_seed(7)
    assert torch.equal(obj.sample_points(64, generator=g1), obj.sample_points(64, generator=g2))
    # the generator advances: a second draw differs
    assert not torch.equal(obj.sample_points(64, generator=g1), obj.sample_points(64, seed=7))
    batch = obj.sample_points(100, seed=1, batch=4)
    assert batch.shape == (4, 100, 3)
    for i in range(4):
        for j in range(i + 1, 4):
            assert not torch.equal(batch[i], batch[j])
    assert torch.equal(batch[0], obj.sample_points(100, seed=1))
    assert torch.equal(batch, obj.sample_points(100, seed=1, batch=4))
    p64 = obj.sample_points(10, seed=0, dtype=torch.float64)
    assert p64.dtype == torch.float64
    pts, nrm = obj.sample_points(10, seed=0, return_normals=True)
    assert nrm.shape == (10, 3)
    assert torch.allclose(nrm.norm(dim=-1), torch.ones(10), atol=1e-5)
    # unseeded draws work too
    assert obj.sample_points(8).shape == (8, 3)


def test_sample_points_errors(builtins):
    obj = ObjectModel.builtin("cube_small", num_surface_samples=100)
    assert obj.sample_points(100, seed=0).shape == (100, 3)
    with pytest.raises(ObjectError, match="n=101"):
        obj.sample_points(101, seed=0)
    with pytest.raises(ObjectError):
        obj.sample_points(0)


def test_to_moves_tensors():
    obj = ObjectModel.builtin("cube_small", num_surface_samples=S_SMALL)
    assert obj.to(dtype=torch.float64) is obj
    assert obj.surface_points.dtype == torch.float64
    assert obj.surface_normals.dtype == torch.float64
    assert obj.sample_points(5, seed=0, dtype=torch.float64).dtype == torch.float64
    obj.to(device="cpu", dtype=torch.float32)
    assert obj.surface_points.dtype == torch.float32


# ----------------------------------------------------------------------- PCA


def _check_frame(axes: torch.Tensor):
    a = axes.double()
    assert torch.allclose(a.T @ a, torch.eye(3, dtype=torch.float64), atol=1e-5)
    assert torch.linalg.det(a).item() == pytest.approx(1.0, abs=1e-5)


def test_pca_frame_box(tmp_path):
    f = tmp_path / "slab.stl"
    _write_box(f, extents=(0.2, 0.1, 0.05))
    obj = ObjectModel.from_file(f, num_surface_samples=S_SMALL)
    centre, axes = obj.pca_frame()
    assert centre.shape == (3,) and axes.shape == (3, 3)
    _check_frame(axes)
    assert torch.allclose(axes.abs(), torch.eye(3), atol=1e-2)
    # sign convention: the first two axes' largest component is positive
    assert axes[0, 0] > 0 and axes[1, 1] > 0
    assert centre.abs().max() < 1e-3
    # eigenvalues are descending
    q = obj.surface_points.double() - obj.surface_points.double().mean(0)
    var = ((q @ axes.double()) ** 2).mean(0)
    assert var[0] >= var[1] >= var[2]


def test_pca_frame_translated_and_points(tmp_path):
    box = trimesh.creation.box(extents=(0.05, 0.12, 0.08))
    offset = np.array([0.3, -0.2, 0.1])
    box.apply_translation(offset)
    f = tmp_path / "moved.obj"
    box.export(str(f))
    obj = ObjectModel.from_file(f, num_surface_samples=S_SMALL)
    centre, axes = obj.pca_frame()
    _check_frame(axes)
    assert np.allclose(centre.numpy(), offset, atol=1e-3)
    # longest extent (y) first, then z, then x
    assert abs(axes[1, 0].item()) > 0.99 and abs(axes[2, 1].item()) > 0.99 and abs(axes[0, 2].item()) > 0.99
    # a given point cloud: rotated anisotropic Gaussian
    gen = torch.Generator().manual_seed(0)
    pts = torch.randn(5000, 3, generator=gen, dtype=torch.float64) * torch.tensor([3.0, 2.0, 1.0], dtype=torch.float64)
    c, a = obj.pca_frame(points=pts)
    assert a.dtype == torch.float64
    _check_frame(a)
    assert torch.allclose(a.abs(), torch.eye(3, dtype=torch.float64), atol=0.05)
    assert torch.allclose(c, 0.5 * (pts.min(0).values + pts.max(0).values))
    # deterministic
    c2, a2 = obj.pca_frame(points=pts)
    assert torch.equal(a, a2) and torch.equal(c, c2)


def test_pca_frame_builtins_right_handed(builtins):
    for name in ["mug", "bottle", "torus", "ellipsoid", "box_flat"]:
        _, axes = builtins[name].pca_frame()
        _check_frame(axes)


# -------------------------------------------------------------------- files


@pytest.mark.parametrize("ext", ["stl", "obj", "ply", "glb"])
def test_file_round_trip(tmp_path, ext):
    f = tmp_path / f"box.{ext}"
    box = _write_box(f)
    obj = ObjectModel.from_file(f, num_surface_samples=S_SMALL)
    assert obj.path == str(f) and obj.name == "box"
    assert obj.is_watertight
    assert obj.volume == pytest.approx(box.volume, rel=1e-5)
    assert obj.extents == pytest.approx([0.05, 0.04, 0.03], rel=1e-5)
    assert obj.convex_pieces == []
    scaled = ObjectModel.from_file(f, scale=0.5, num_surface_samples=S_SMALL)
    assert scaled.scale == 0.5
    assert scaled.volume == pytest.approx(box.volume / 8, rel=1e-5)
    assert scaled.surface_points.abs().max() <= 0.0125 + 1e-6


def test_glb_scene_concatenated(tmp_path):
    a = trimesh.creation.box(extents=(0.03, 0.03, 0.03))
    b = trimesh.creation.box(extents=(0.02, 0.02, 0.02))
    b.apply_translation([0.1, 0.0, 0.0])
    scene = trimesh.Scene([a, b])
    f = tmp_path / "two.glb"
    scene.export(str(f))
    obj = ObjectModel.from_file(f, num_surface_samples=S_SMALL)
    assert obj.volume == pytest.approx(0.03**3 + 0.02**3, rel=1e-5)
    assert obj.extents[0] == pytest.approx(0.125, rel=1e-5)


def test_pieces_beside_mesh_and_explicit(tmp_path):
    a = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    b = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    b.apply_translation([0.04, 0.0, 0.0])  # touching, not overlapping
    union = trimesh.creation.box(extents=(0.08, 0.04, 0.04))
    union.apply_translation([0.02, 0.0, 0.0])
    # a non-watertight surface (one face removed) with a decomposition beside it
    holed = union.copy()
    holed.update_faces(np.arange(len(holed.faces)) != 0)
    assert not holed.is_watertight
    d = tmp_path / "thing"
    d.mkdir()
    holed.export(str(d / "thing.stl"))
    trimesh.util.concatenate([a, b]).export(str(d / "coacd_allinone.obj"))
    with pytest.warns(ObjectWarning, match="thing.stl: mesh is not watertight.*2 convex pieces") as rec:
        obj = ObjectModel.from_file(d / "thing.stl", num_surface_samples=S_SMALL)
        assert len(obj.convex_pieces) == 2
        assert obj.pieces_path == str(d / "coacd_allinone.obj")
        assert obj.volume == pytest.approx(2 * 0.04**3, rel=1e-6)
    assert len(rec) == 1 and "convex hull" not in str(rec[0].message)  # the pieces give the volume
    # explicit pieces path, scaled with the mesh
    other = tmp_path / "other.stl"
    holed.export(str(other))
    with pytest.warns(ObjectWarning, match="other.stl: mesh is not watertight"):
        obj = ObjectModel.from_file(other, pieces=d / "coacd_allinone.obj", scale=0.5, num_surface_samples=S_SMALL)
    assert obj.volume == pytest.approx(2 * 0.02**3, rel=1e-6)
    # pieces disabled -> hull volume, said by the warning
    with pytest.warns(ObjectWarning, match="not watertight.*convex hull"):
        v = ObjectModel.from_file(d / "thing.stl", pieces=False, num_surface_samples=S_SMALL).volume
    assert v == pytest.approx(2 * 0.04**3, rel=1e-6)
    with pytest.raises(ObjectError, match="nope.obj"):
        ObjectModel.from_file(other, pieces=tmp_path / "nope.obj")


# ---------------------------------------------------------------- bad input


def test_missing_file(tmp_path):
    f = tmp_path / "missing_mug.stl"
    with pytest.raises(ObjectError, match="missing_mug.stl"):
        ObjectModel.from_file(f)


def test_unsupported_extension(tmp_path):
    f = tmp_path / "mesh.xyz"
    f.write_text("0 0 0\n")
    with pytest.raises(ObjectError) as ei:
        ObjectModel.from_file(f)
    assert "mesh.xyz" in str(ei.value) and ".xyz" in str(ei.value)


@pytest.mark.parametrize("ext", ["stl", "obj", "ply", "glb"])
def test_garbage_file(tmp_path, ext):
    f = tmp_path / f"garbage.{ext}"
    rng = np.random.default_rng(0)
    f.write_bytes(b"this is not a mesh\n" + rng.integers(0, 256, 300, dtype=np.uint8).tobytes())
    with pytest.raises(ObjectError, match=f"garbage.{ext}"):
        ObjectModel.from_file(f)


def test_empty_mesh(tmp_path):
    f = tmp_path / "empty.obj"
    f.write_text("v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\n")
    with pytest.raises(ObjectError, match="empty.obj.*no faces"):
        ObjectModel.from_file(f)
    with pytest.raises(ObjectError, match="no faces"):
        ObjectModel(trimesh.Trimesh(), name="nothing")


def test_nan_vertices(tmp_path):
    f = tmp_path / "nanny.obj"
    f.write_text(
        "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv nan 0 0.05\n"
        "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"
    )
    with pytest.raises(ObjectError, match="nanny.obj.*1 NaN"):
        ObjectModel.from_file(f)
    box = trimesh.creation.box(extents=(0.05, 0.05, 0.05))
    v = box.vertices.copy()
    v[:2, 0] = np.nan
    v[2, 1] = np.inf
    bad = trimesh.Trimesh(vertices=v, faces=box.faces, process=False)
    with pytest.raises(ObjectError, match="in_memory.*2 NaN and 1 inf"):
        ObjectModel(bad, name="in_memory")


def test_flat_mesh(tmp_path):
    box = trimesh.creation.box(extents=(0.05, 0.05, 0.05))
    v = box.vertices.copy()
    v[:, 2] = 0.0
    flat = trimesh.Trimesh(vertices=v, faces=box.faces, process=False)
    f = tmp_path / "flat.ply"
    flat.export(str(f))
    with pytest.raises(ObjectError, match="flat.ply.*flat"):
        ObjectModel.from_file(f)
    # a degenerate sheet with large extents: hull volume ~ 0
    sheet = trimesh.Trimesh(
        vertices=[[0, 0, 0], [0.1, 0.1, 0.1], [0.1, 0.0, 0.0], [0.2, 0.1, 0.1]],
        faces=[[0, 1, 2], [1, 3, 2]],
        process=False,
    )
    with pytest.raises(ObjectError, match="sheet.*volume"):
        ObjectModel(sheet, name="sheet")


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), float("inf"), "big"])
def test_bad_scale(tmp_path, scale):
    f = tmp_path / "scaled_box.stl"
    _write_box(f)
    with pytest.raises(ObjectError) as ei:
        ObjectModel.from_file(f, scale=scale)
    assert "scaled_box.stl" in str(ei.value) and repr(scale) in str(ei.value)
    with pytest.raises(ObjectError, match="cube_small"):
        ObjectModel.builtin("cube_small", scale=scale)


def test_size_limits(tmp_path):
    """Larger than MAX_OBJECT_EXTENT after the scale: refused (naming file, scale, extents and the fix)
    unless allow_large; smaller than MIN_OBJECT_EXTENT: a warning; no built-in trips either."""
    from g4g_torch.objects import MAX_OBJECT_EXTENT, MIN_OBJECT_EXTENT

    assert MIN_OBJECT_EXTENT == 0.005 and MAX_OBJECT_EXTENT == 0.5
    box = tmp_path / "box.stl"
    _write_box(box)  # 5 x 4 x 3 cm, in metres
    with pytest.raises(ObjectError) as ei:
        ObjectModel.from_file(box, scale=1000, num_surface_samples=S_SMALL)
    msg = str(ei.value)
    assert "box.stl" in msg and "scale 1000" in msg and "[50, 40, 30] m" in msg
    assert "--scale 0.001" in msg and "--scale 1 would make it 0.05 m" in msg and "--allow-large" in msg
    with pytest.raises(ObjectError, match="box.stl.*too large"):
        load_object(str(box), scale=1000, num_surface_samples=S_SMALL)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ObjectWarning)  # insisting: no warning either
        obj = load_object(str(box), scale=1000, allow_large=True, num_surface_samples=S_SMALL)
    assert obj.extents.max() == pytest.approx(50.0)
    mm = tmp_path / "box_mm.stl"
    _write_box(mm, extents=(50.0, 40.0, 30.0))  # millimetres: refused at scale 1, fine at 0.001
    with pytest.raises(ObjectError, match=r"box_mm.stl.*scale 1:.*--scale 0\.001 would make it 0\.05 m"):
        ObjectModel.from_file(mm, num_surface_samples=S_SMALL)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ObjectWarning)
        assert ObjectModel.from_file(mm, scale=0.001, num_surface_samples=S_SMALL).extents.max() == \
            pytest.approx(0.05)
    with pytest.raises(ObjectError, match="cube_small.*scale 20"):
        ObjectModel.builtin("cube_small", scale=20, num_surface_samples=S_SMALL)
    assert ObjectModel.builtin("cube_small", scale=20, allow_large=True, num_surface_samples=S_SMALL).extents.max() \
        == pytest.approx(0.8)
    # tiny: still loads, with a warning naming the scale and a fix
    with pytest.warns(ObjectWarning, match=r"box.stl.*small.*scale 0\.05.*--scale"):
        ObjectModel.from_file(box, scale=0.05, num_surface_samples=S_SMALL)
    # a metres file read as millimetres ends flat: refused, with the same hint
    with pytest.raises(ObjectError, match=r"box.stl.*flat.*tiny at scale 0\.001.*--scale 1 would make it"):
        ObjectModel.from_file(box, scale=0.001, num_surface_samples=S_SMALL)


def test_builtins_are_plausible_sizes(builtins):
    from g4g_torch.objects import MAX_OBJECT_EXTENT, MIN_OBJECT_EXTENT

    for name, o in builtins.items():  # the fixture made them with ObjectWarning as an error
        assert MIN_OBJECT_EXTENT <= o.extents.max() <= MAX_OBJECT_EXTENT, name
        assert o.is_watertight, name


@pytest.mark.parametrize("ext", [".stl", ".obj"])
def test_non_watertight_warns_once(tmp_path, ext):
    """An open mesh warns once, when loaded, naming the file, the hole and what the terms and the
    simulation assume; volume / mass (hull) say nothing more. A watertight one does not warn."""
    box = trimesh.creation.box(extents=(0.05, 0.04, 0.03))
    box.update_faces(np.arange(len(box.faces)) != 0)  # one triangle removed
    f = tmp_path / f"open_box{ext}"
    box.export(str(f))
    with pytest.warns(ObjectWarning) as rec:
        obj = ObjectModel.from_file(f, num_surface_samples=S_SMALL)
        v = obj.volume
        assert obj.mass == pytest.approx(500.0 * v)
        obj.describe()
    assert len(rec) == 1
    msg = str(rec[0].message)
    assert f"open_box{ext}: mesh is not watertight (3 boundary edges around 1 hole)" in msg
    assert "point cloud" in msg and "shell" in msg and "convex hull" in msg and "opening" in msg
    assert not obj.is_watertight and obj.convex_pieces == []
    assert v == pytest.approx(0.05 * 0.04 * 0.03, rel=1e-6)
    closed = tmp_path / f"closed_box{ext}"
    _write_box(closed)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ObjectWarning)
        obj = load_object(str(closed), num_surface_samples=S_SMALL)
        assert obj.is_watertight and obj.volume > 0


# --------------------------------------------------------- CMapDataset meshes


def _cmap_dir() -> Path:
    env = os.environ.get("G4G_REFERENCE_DIR")
    shared = Path(env) if env else Path(__file__).resolve().parents[1].parent / "shared"
    return shared / "objects" / "cmap"


def test_cmap_objects():
    root = _cmap_dir()
    manifest = root / "manifest.json"
    if not manifest.is_file():
        pytest.skip(f"CMapDataset reference objects not found at {root} (set G4G_REFERENCE_DIR to the 'shared' folder)")
    entries = {e["name"]: e for e in json.loads(manifest.read_text())["objects"]}
    wanted = ["contactdb+alarm_clock", "contactdb+torus_medium", "contactdb+banana"]
    missing = [w for w in wanted if w not in entries or not (root / entries[w]["mesh"]).is_file()]
    if missing:
        pytest.skip(f"CMapDataset objects {missing} not in {root}")
    seen_open = False
    for key in wanted:
        e = entries[key]
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always", ObjectWarning)
            obj = ObjectModel.from_file(root / e["mesh"], num_surface_samples=S_SMALL)
        got = [str(w.message) for w in rec if issubclass(w.category, ObjectWarning)]
        assert len(got) == (0 if e["watertight"] else 1), (key, got)
        assert all("not watertight" in m and "convex pieces" in m for m in got)
        assert obj.pieces_path is not None and Path(obj.pieces_path).name == "coacd_allinone.obj"
        assert len(obj.convex_pieces) >= 1
        assert obj.volume > 0
        assert obj.is_watertight == e["watertight"]
        assert np.allclose(obj.extents, e["extents_m"], atol=2e-4)
        pieces_volume = sum(p.volume for p in obj.convex_pieces)
        if e["watertight"]:
            assert abs(obj.volume - pieces_volume) / obj.volume < 0.15, key
        else:
            seen_open = True
            assert obj.volume == pytest.approx(pieces_volume)
    assert seen_open


def test_interior_points_lie_inside_and_make_the_object_solid():
    """A sphere that sits inside the object, clear of every surface point, penetrates the
    interior points: a surface cloud has no inside, the interior shells give it one."""
    from scipy.spatial import cKDTree

    from g4g_torch.game import energies as E

    obj = ObjectModel.builtin("cylinder_can")
    inner = obj.interior_points().double()
    assert inner.shape[0] > 1000
    sub = inner[torch.randperm(inner.shape[0], generator=torch.Generator().manual_seed(0))[:400]]
    assert obj.mesh.contains(sub.numpy()).all()
    surf = obj.surface_points.double()
    d, _ = cKDTree(surf.numpy()).query(inner.numpy())
    assert d.min() >= 0.9 * min(obj.INTERIOR_DEPTHS) - 1e-9
    centre = torch.as_tensor(obj.mesh.bounds.mean(0), dtype=torch.float64)
    r_in = float((surf - centre).norm(dim=1).min())
    sphere = centre.reshape(1, 1, 3)
    radius = torch.tensor([r_in - 0.003], dtype=torch.float64)
    no_foci = torch.zeros(1, 0, 2, 3, dtype=torch.float64)
    no_r = torch.zeros(0, dtype=torch.float64)
    g = torch.Generator().manual_seed(0)
    cloud = obj.sample_cloud(512, 256, generator=g, batch=1, dtype=torch.float64)
    assert cloud.shape == (1, 768, 3)
    psi_surface = E.psi(sphere, radius, no_foci, no_r, cloud[:, :512])
    psi_all = E.psi(sphere, radius, no_foci, no_r, cloud)
    assert bool((psi_surface >= 0).all()) and float(psi_all.min()) < 0
    # without interior points sample_cloud is sample_points, draw for draw
    a = obj.sample_cloud(64, 0, generator=torch.Generator().manual_seed(3), batch=2)
    b = obj.sample_points(64, generator=torch.Generator().manual_seed(3), batch=2)
    assert torch.equal(a, b)
    # with normals: the same draws; unit outward normals on the surface, zeros inside
    for n_int in (0, 32):
        plain = obj.sample_cloud(64, n_int, generator=torch.Generator().manual_seed(4), batch=2)
        pts, nrm = obj.sample_cloud(64, n_int, generator=torch.Generator().manual_seed(4), batch=2,
                                    return_normals=True)
        assert torch.equal(pts, plain) and nrm.shape == pts.shape
        assert torch.allclose(nrm[:, :64].norm(dim=-1), torch.ones(2, 64), atol=1e-5)
        assert torch.equal(nrm[:, 64:], torch.zeros(2, n_int, 3))
        _, _, face = obj.mesh.nearest.on_surface(pts[0, :64].double().numpy())
        assert torch.allclose(nrm[0, :64].double(), torch.as_tensor(obj.mesh.face_normals[face]), atol=1e-5)
    with pytest.raises(ObjectError, match="n_interior"):
        obj.sample_cloud(8, -1)
