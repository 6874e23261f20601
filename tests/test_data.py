"""GraspDataset over g4g generate output: shapes, exact clouds, filters, moved meshes, formats."""
import shutil

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from g4g_torch.data.dataset import STATUS_CODES, GraspDataset
from g4g_torch.data.generate import GenerateConfig, chunk_files, generate, read_chunk
from g4g_torch.objects import load_object
from g4g_torch.solver import GraspSolver, GraspSolverCfg

FAST = {"num_points": 32, "p1.W": 2, "al.inner_iters": 3}


def cfg(**kw):
    base = dict(robot="barrett", objects="cube_small,cylinder_can", grasps_per_object=3, batch_size=2,
                method="player1", solver=dict(FAST))
    base.update(kw)
    return GenerateConfig(**base)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("data")
    generate(cfg(), root / "plain", progress=False)
    generate(cfg(store_points=True), root / "stored", progress=False)
    return root


def test_items_and_batches_have_the_right_shapes(runs):
    ds = GraspDataset(runs / "plain")
    M = 8
    assert len(ds) == 6 and ds.robot == "barrett" and len(ds.joint_names) == M
    assert ds.qpos_layout[7:] == ds.joint_names and ds.object_ids == ["cube_small", "cylinder_can"]
    it = ds[4]
    assert it["qpos"].shape == (7 + M,) and it["qpos"].dtype == torch.float32
    assert it["root_pos"].shape == (3,) and it["root_quat"].shape == (4,) and it["joint_angles"].shape == (M,)
    assert it["object_points"].shape == (32, 3) and it["pregrasp_qpos"].shape == (7 + M,)
    assert it["status"].item() == STATUS_CODES["player1"] and it["object_index"].item() == 1
    assert torch.isnan(it["success"]) and torch.isnan(it["success_strict"])  # not labelled
    b = next(iter(DataLoader(ds, batch_size=4, shuffle=True, generator=torch.Generator().manual_seed(0))))
    assert b["qpos"].shape == (4, 7 + M) and b["object_points"].shape == (4, 32, 3) and b["J"].shape == (4,)
    assert GraspDataset(runs / "plain", points=False)[0].get("object_points") is None
    with pytest.raises(IndexError):
        ds[6]


def test_clouds_are_exactly_the_solvers(runs):
    """Rebuilt from the stored seed == stored by the run == what the solver drew."""
    rebuilt, stored = GraspDataset(runs / "plain"), GraspDataset(runs / "stored")
    for i in range(len(rebuilt)):
        assert torch.equal(rebuilt[i]["object_points"], stored[i]["object_points"])
        assert torch.equal(rebuilt[i]["qpos"], stored[i]["qpos"])
    f = chunk_files(runs / "plain")[3]  # cylinder_can, chunk 1
    d = read_chunk(f)
    res = GraspSolver("barrett", GraspSolverCfg(method="player1").replace(**FAST)).solve(
        load_object("cylinder_can"), num_grasps=1, seed=int(d["points_seed"]),
        first_index=int(d["points_first_index"]))
    assert torch.equal(rebuilt.clouds(3), res.object_points.float())
    assert np.array_equal(res.qpos.numpy(), d["qpos"])


def test_filters(runs):
    assert len(GraspDataset(runs / "plain", status=["player1"])) == 6
    assert len(GraspDataset(runs / "plain", status=["converged"])) == 0
    assert len(GraspDataset(runs / "plain", only_success=True)) == 0  # nothing labelled
    with pytest.raises(ValueError, match="'nope'"):
        GraspDataset(runs / "plain", status=["nope"])


def test_meshes_found_again_after_they_moved(tmp_path):
    import trimesh

    objs = tmp_path / "objs" / "box"
    objs.mkdir(parents=True)
    trimesh.creation.box(extents=(0.06, 0.05, 0.04)).export(objs / "box.stl")
    generate(cfg(objects=str(tmp_path / "objs"), grasps_per_object=2), tmp_path / "out", progress=False)
    before = GraspDataset(tmp_path / "out")[1]["object_points"]
    shutil.move(str(tmp_path / "objs"), str(tmp_path / "moved"))
    with pytest.raises(ValueError, match="box.stl"):
        GraspDataset(tmp_path / "out")[1]
    after = GraspDataset(tmp_path / "out", object_root=tmp_path / "moved")[1]["object_points"]
    assert torch.equal(before, after)


def test_hdf5_dataset_equals_npz(runs, tmp_path):
    pytest.importorskip("h5py", reason="h5py absent: install the 'hdf5' extra")
    generate(cfg(format="hdf5"), tmp_path / "h5", progress=False)
    a, b = GraspDataset(runs / "plain"), GraspDataset(tmp_path / "h5")
    assert len(a) == len(b) and a.joint_names == b.joint_names
    for i in range(len(a)):
        for k, v in a[i].items():
            assert torch.equal(v, b[i][k]) or (torch.isnan(v).all() and torch.isnan(b[i][k]).all()), k


def test_empty_folder_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="no chunk files"):
        GraspDataset(tmp_path)


@pytest.mark.sim
def test_simulation_labels(tmp_path):
    try:
        import g4g_torch.sim.evaluate  # noqa: F401
    except ImportError:
        pytest.skip("g4g_torch.sim.evaluate absent: no simulation labels")
    generate(cfg(objects="cube_small", grasps_per_object=2, label_sim=True), tmp_path / "sim", progress=False)
    ds = GraspDataset(tmp_path / "sim")
    d = read_chunk(chunk_files(tmp_path / "sim")[0])
    for i in range(2):
        assert ds[i]["success"].item() == float(d["sim_success"][i])
        assert ds[i]["success_strict"].item() == float(d["sim_success_strict"][i])
        assert torch.isfinite(ds[i]["pregrasp_qpos"]).all() and torch.isfinite(ds[i]["squeeze_qpos"]).all()
    assert len(GraspDataset(tmp_path / "sim", only_success=True)) == int(d["sim_success"].sum())


# ----------------------------------------------------------------------------- the grasp-file schema

import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from g4g_torch.data import schema  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"
V1_GRASPS = DATA / "grasps_v1.npz"  # written by `g4g grasp` before grasps/2 (player1, 2 grasps, 2 certificate starts)
V1_CHUNK = DATA / "training_v1_chunk.npz"  # written by `g4g generate` before grasps/2 (cube_small, 2 grasps)


def test_chunks_are_grasp_files_of_the_one_schema(runs):
    d = read_chunk(chunk_files(runs / "plain")[0])
    assert str(d["format"]) == schema.FORMAT == "g4g_torch.grasps/2" and str(d["source"]) == "generate"
    assert str(d["file_format"]) == schema.FORMAT and str(d["points_draw"]) in ("batch", "per_grasp")
    assert read_chunk is schema.read_chunk and d.keys() == schema.read_grasps(chunk_files(runs / "plain")[0]).keys()
    assert np.array_equal(d["root_pos"], d["qpos"][:, :3]) and np.array_equal(d["joint_angles"], d["qpos"][:, 7:])
    with np.load(chunk_files(runs / "plain")[0], allow_pickle=False) as z:  # derived keys are not stored
        assert not set(schema.DERIVED_KEYS) & set(z.files)


def test_old_grasp_file_is_read_as_the_new_format():
    d = schema.read_grasps(V1_GRASPS)
    assert str(d["file_format"]) == "g4g_torch.grasps/1" and str(d["format"]) == schema.FORMAT
    assert str(d["source"]) == "grasp" and str(d["object_id"]) == "cube_small" and list(d["status"]) == ["player1"] * 2
    with np.load(V1_GRASPS, allow_pickle=False) as z:
        # grasps/1's 'escape' was the certificate's, its 'delta_norm' IBR's |delta|
        assert np.array_equal(d["certificate_escape"], z["escape"]) and bool(d["certified"])
        assert np.array_equal(d["escape"], z["delta_norm"].astype(np.float64), equal_nan=True)
        assert np.array_equal(d["root_quat"], z["qpos"][:, 3:7]) and float(d["solve_seconds"]) == float(z["seconds"])
    assert np.isnan(d["pregrasp_qpos"]).all() and not bool(d["controls"]) and list(d["grasp_index"]) == [0, 1]
    assert str(d["points_draw"]) == "batch"  # how the solver drew clouds when grasps/1 was written
    data, hand, obj, clouds = schema.load_scene(V1_GRASPS)
    assert clouds.shape == (2, 32, 3) and hand.name == "barrett" and obj.name == "cube_small"
    assert set(schema.read_grasps(V1_GRASPS, keys=["escape", "qpos"])) == {"escape", "qpos"}
    assert np.isnan(schema.read_grasps(V1_GRASPS, keys=["escape"])["escape"]).all()  # upgraded, not the raw key


def test_old_training_chunk_is_read_and_joins_a_dataset(runs, tmp_path):
    d = schema.read_grasps(V1_CHUNK)
    assert str(d["file_format"]) == "g4g_torch.training/1" and str(d["source"]) == "generate"
    assert str(d["config_json"]) == "" and str(d["points_draw"]) == "batch" and d["qpos"].shape == (2, 15)
    folder = tmp_path / "old" / "grasps" / "cube_small"
    folder.mkdir(parents=True)
    shutil.copy(V1_CHUNK, folder / "chunk_00000.npz")
    ds = GraspDataset(tmp_path / "old")
    assert len(ds) == 2 and ds[1]["object_points"].shape == (32, 3)
    assert ds[0]["status"].item() == STATUS_CODES["player1"]
    mixed = GraspDataset([V1_CHUNK] + chunk_files(runs / "plain"), points=False)  # old and new chunks together
    assert len(mixed) == 2 + 6


def test_grasp_file_round_trip_and_validation(tmp_path):
    d = schema.read_grasps(V1_GRASPS)
    out = schema.write_grasp_file(tmp_path / "g.npz", d)  # derived keys dropped, upgraded arrays written
    e = schema.read_grasps(out)
    assert str(e["file_format"]) == schema.FORMAT and sorted(e) == sorted(d)
    for k in d:
        if k != "file_format":
            assert np.array_equal(np.asarray(d[k]), np.asarray(e[k]), equal_nan=np.asarray(d[k]).dtype.kind == "f"), k
    for bad, needle in ((dict(d, qpos=d["qpos"][:, :10]), "'qpos' has shape"),
                        (dict(d, status=np.array(["converged", "won"])), "'status' holds 'won'"),
                        (dict(d, surprise=np.arange(3)), "'surprise' is not a key"),
                        ({k: v for k, v in d.items() if k != "J"}, "'J' is missing"),
                        (dict(d, sim_labelled=np.array(True)), "'sim_success' is missing although 'sim_labelled'")):
        with pytest.raises(ValueError, match=needle):
            schema.write_grasp_file(tmp_path / "bad.npz", bad)
    assert not (tmp_path / "bad.npz").exists() and not list(tmp_path.glob(".bad*"))  # nothing half-written
    pytest.importorskip("h5py", reason="h5py absent: install the 'hdf5' extra")
    h5 = schema.write_grasp_file(tmp_path / "g.h5", d)
    f = schema.read_grasps(h5)
    assert np.array_equal(f["qpos"], e["qpos"]) and list(f["joint_names"]) == list(e["joint_names"])


def test_files_that_are_no_grasp_files_say_so(tmp_path):
    txt = tmp_path / "notes.txt"
    txt.write_text("hello\n")
    with pytest.raises(ValueError, match=r"notes.txt: not a g4g_torch grasp file \(neither an npz nor an hdf5 file\)"):
        schema.read_grasps(txt)
    (tmp_path / "empty.npz").write_bytes(b"")
    with pytest.raises(ValueError, match=r"empty.npz: not a g4g_torch grasp file \(the file is empty\)"):
        schema.read_grasps(tmp_path / "empty.npz")
    np.savez(tmp_path / "other.npz", x=np.arange(3))
    with pytest.raises(ValueError, match=r"other.npz: not a g4g_torch grasp file \(it has no key 'format'\)"):
        schema.read_grasps(tmp_path / "other.npz")
    np.savez(tmp_path / "future.npz", format=np.array("g4g_torch.grasps/9"))
    with pytest.raises(ValueError, match="'g4g_torch.grasps/9', which this version of g4g_torch does not read"):
        schema.read_grasps(tmp_path / "future.npz")
    (tmp_path / "zip.npz").write_bytes(b"PK\x03\x04broken")
    with pytest.raises(ValueError, match=r"zip.npz: not a g4g_torch grasp file \(unreadable npz"):
        schema.read_grasps(tmp_path / "zip.npz")
    with pytest.raises(FileNotFoundError, match="missing.npz"):
        schema.read_grasps(tmp_path / "missing.npz")


def test_grasp_files_of_a_file_and_of_a_folder(runs, tmp_path):
    files = chunk_files(runs / "plain")
    assert schema.grasp_files(runs / "plain") == files and len(files) == 4
    assert schema.grasp_files(runs / "plain" / "grasps") == files  # the grasps/ folder itself
    assert schema.grasp_files(files[0].parent) == [f for f in files if f.parent == files[0].parent]
    assert schema.grasp_files(files[2]) == [files[2]]
    f, i, total = schema.locate(runs / "plain", 4)  # 2 + 1 cube_small grasps, then cylinder_can's
    assert (f, i, total) == (files[2], 1, 6)
    with pytest.raises(ValueError, match="out of range; the folder"):
        schema.locate(runs / "plain", 6)
    with pytest.raises(ValueError, match="no chunk files"):
        schema.grasp_files(tmp_path)
    with pytest.raises(FileNotFoundError, match="nowhere"):
        schema.grasp_files(tmp_path / "nowhere")
    assert len(GraspDataset(V1_GRASPS, points=False)) == 2  # one grasp file is a dataset too


def test_written_files_follow_the_umask(tmp_path):
    from g4g_torch.util.files import atomic_json, atomic_text

    d = schema.read_grasps(V1_GRASPS)
    old = os.umask(0o022)
    try:
        schema.write_grasp_file(tmp_path / "g.npz", d)
        atomic_json(tmp_path / "a.json", {"a": 1})
        os.umask(0o027)
        atomic_text(tmp_path / "b.txt", "b\n")
    finally:
        os.umask(old)
    assert (tmp_path / "g.npz").stat().st_mode & 0o777 == 0o644  # not mkstemp's 0600
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "b.txt").stat().st_mode & 0o777 == 0o640
    assert not list(tmp_path.glob(".*"))


def test_atomic_write_leaves_the_old_file_on_error(tmp_path):
    from g4g_torch.util.files import atomic_text, atomic_write

    atomic_text(tmp_path / "f.txt", "old\n")

    def fail(tmp):
        Path(tmp).write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(tmp_path / "f.txt", fail)
    assert (tmp_path / "f.txt").read_text() == "old\n" and not list(tmp_path.glob(".f.txt.tmp*"))


def test_one_status_enum_everywhere():
    from g4g_torch.data.dataset import STATUS_CODES as DATASET
    from g4g_torch.game.ibr import STATUS_NAMES as IBR
    from g4g_torch.game.status import STATUS_CODES, STATUS_NAMES, Status, status_code

    assert IBR == STATUS_NAMES == tuple(s.label for s in Status)
    assert DATASET == schema.STATUS_CODES == STATUS_CODES == {n: i for i, n in enumerate(IBR)}
    assert Status.INFEASIBLE == STATUS_CODES["infeasible"] == IBR.index("infeasible") == 5
    assert status_code("player1") == Status.PLAYER1 == 4
    with pytest.raises(ValueError, match="'nope'"):
        status_code("nope")
    code = "import sys, g4g_torch.game.status, g4g_torch.data.schema; print('torch' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"
