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

FAST = {"num_points": 32, "W1": 2, "inner_iters": 3}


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
    res = GraspSolver("barrett", GraspSolverCfg(method="player1", **FAST)).solve(
        load_object("cylinder_can"), num_grasps=1, seed=int(d["points_seed"]))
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
