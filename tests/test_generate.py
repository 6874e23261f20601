"""g4g generate: chunk files, determinism under resume and sharding, config hash, bad objects, Ray."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from g4g_torch.data.generate import (FORMAT, TIMING_KEYS, GenerateConfig, ResumeError, chunk_files, object_seed, generate,
                                read_chunk, resolve_objects, shard_units, work_units)

REPO = Path(__file__).resolve().parents[1]
OBJECTS = "cube_small,cylinder_can"
FAST = {"num_points": 32, "p1.W": 2, "al.inner_iters": 3}  # tiny solves: the data path is under test, not the solver


def cfg(**kw):
    base = dict(robot="barrett", objects=OBJECTS, grasps_per_object=3, batch_size=2, method="player1",
                solver=dict(FAST))
    base.update(kw)
    return GenerateConfig(**base)


def run(out, c=None, **kw):
    return generate(c or cfg(), out, progress=False, **kw)


def files_of(out):
    return [p.relative_to(out).as_posix() for p in chunk_files(out)]


def assert_same_run(a, b):
    """Same chunk files, every array bit-identical except the timings."""
    fa, fb = files_of(a), files_of(b)
    assert fa == fb and fa
    for rel in fa:
        da, db = read_chunk(Path(a) / rel), read_chunk(Path(b) / rel)
        assert sorted(da) == sorted(db), rel
        for k in da:
            if k in TIMING_KEYS:
                continue
            assert da[k].dtype == db[k].dtype, (rel, k)
            assert np.array_equal(da[k], db[k], equal_nan=da[k].dtype.kind == "f"), (rel, k)


def g4g(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "g4g_torch.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=str(REPO))


@pytest.fixture(scope="module")
def base_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("gen") / "base"
    res = run(out)
    return out, res


def test_run_writes_self_describing_chunks(base_run):
    out, res = base_run
    assert res.status == "complete" and res.units == 4 and res.units_done == 4 and res.grasps_written == 6
    assert files_of(out) == ["grasps/cube_small/chunk_00000.npz", "grasps/cube_small/chunk_00001.npz",
                             "grasps/cylinder_can/chunk_00000.npz", "grasps/cylinder_can/chunk_00001.npz"]
    d = read_chunk(out / "grasps/cylinder_can/chunk_00001.npz")
    M = 8
    assert str(d["format"]) == FORMAT and str(d["robot"]) == "barrett" and str(d["method"]) == "player1"
    assert list(d["qpos_layout"][:7]) == ["root_x", "root_y", "root_z", "root_qw", "root_qx", "root_qy", "root_qz"]
    assert list(d["qpos_layout"][7:]) == list(d["joint_names"]) and len(d["joint_names"]) == M
    assert d["qpos"].shape == (1, 7 + M)  # the last chunk holds the remainder: 3 = 2 + 1
    assert list(d["grasp_index"]) == [2] and int(d["chunk_index"]) == 1 and int(d["num_chunks"]) == 2
    assert np.allclose(np.linalg.norm(d["qpos"][:, 3:7], axis=1), 1.0)
    assert str(d["object_id"]) == "cylinder_can" and str(d["object_path"]) == ""
    assert float(d["object_scale"]) == 1.0 and np.array_equal(d["object_pose"], np.eye(4))
    assert int(d["points_seed"]) == object_seed(0, "cylinder_can") and int(d["num_points"]) == 32
    for k in ("status", "rounds", "escape", "J", "violation_nominal"):
        assert d[k].shape == (1,), k
    assert list(d["status"]) == ["player1"] and np.isnan(d["escape"]).all()  # player1 plays no Player 2
    assert np.isfinite(d["J"]).all() and float(d["solve_seconds"]) > 0
    assert str(d["config_hash"]) == res.config_hash and str(d["version"])
    assert not bool(d["sim_labelled"]) and "sim_success" not in d
    if not bool(d["controls"]):  # no g4g_torch.sim.evaluate: marked missing, never faked
        assert np.isnan(d["pregrasp_qpos"]).all() and np.isnan(d["squeeze_qpos"]).all()
    else:
        assert np.isfinite(d["pregrasp_qpos"]).all() and d["squeeze_qpos"].shape == (1, 7 + M)
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "complete" and man["config_hash"] == res.config_hash
    assert man["counts"]["grasps_done"] == 6 and man["counts"]["units_done"] == 4 and man["failed_objects"] == []
    assert man["config"]["seed"] == 0 and man["runs"][-1]["grasps_written"] == 6
    assert json.loads((out / "config.json").read_text())["config_hash"] == res.config_hash


def test_chunks_are_pickle_free(base_run):
    out, _ = base_run
    for f in chunk_files(out):
        with np.load(f, allow_pickle=False) as z:
            for k in z.files:
                assert z[k].dtype != object, (f, k)


def test_chunk_seeds_do_not_depend_on_run_order():
    objs, _ = resolve_objects(OBJECTS)
    u = work_units(objs, 5, 2, seed=7)
    assert [(x.obj, x.chunk, x.start, x.size) for x in u] == [(0, 0, 0, 2), (0, 1, 2, 2), (0, 2, 4, 1),
                                                              (1, 0, 0, 2), (1, 1, 2, 2), (1, 2, 4, 1)]
    objs_rev, _ = resolve_objects("cylinder_can,cube_small")
    by_key = {(objs[x.obj].id, x.chunk): x.seed for x in u}
    assert all(by_key[(objs_rev[x.obj].id, x.chunk)] == x.seed for x in work_units(objs_rev, 5, 2, seed=7))
    # one seed per object (a grasp is grasp k of its object's seed, whatever its chunk), distinct
    # across objects and run seeds
    assert len(set(by_key.values())) == 2 and object_seed(8, "cube_small") != object_seed(7, "cube_small")
    assert {x.seed for x in u if x.obj == 0} == {object_seed(7, objs[0].id)}
    for n in (1, 2, 4, 6, 9):
        parts = [shard_units(u, i, n) for i in range(n)]
        assert sum(parts, []) == u


def test_same_seed_same_data_and_shard_union_equals_unsharded(base_run, tmp_path):
    out, _ = base_run
    sharded = tmp_path / "sharded"  # a job array: three shards writing into one folder
    for i in range(3):
        r = run(sharded, shard=(i, 3))
        assert r.status == "complete"
    assert (sharded / "manifest.shard-2-of-3.json").is_file()
    assert_same_run(out, sharded)


def test_resume_skips_done_chunks_and_redoes_a_damaged_one(base_run, tmp_path):
    out, _ = base_run
    again = tmp_path / "again"
    run(again)
    victim = again / "grasps/cube_small/chunk_00001.npz"
    victim.write_bytes(b"not an npz")  # damaged by hand: resume must redo it, not trust it
    (again / "grasps/cube_small/.chunk_00000.npz.tmpdead").write_bytes(b"half")  # a kill -9 mid-write
    r = run(again, resume=True)
    assert r.units_written == 1 and r.units_done == 4
    assert not list(again.glob("grasps/*/.*"))
    assert_same_run(out, again)
    assert len(json.loads((again / "manifest.json").read_text())["runs"]) == 2


def test_existing_run_without_resume_and_other_config_refuse(base_run):
    out, _ = base_run
    with pytest.raises(ResumeError, match="--resume"):
        run(out)
    with pytest.raises(ResumeError, match=r"config hash .*seed: 0 -> 1"):
        run(out, cfg(seed=1), resume=True)
    with pytest.raises(ResumeError, match="batch_size"):
        run(out, cfg(batch_size=3), resume=True)


def test_cli_resume_with_other_config_is_a_clear_error(base_run):
    from g4g_torch.cli.main import main

    out, _ = base_run
    rc = main(["generate", "--robot", "barrett", "--objects", OBJECTS, "--grasps-per-object", "3", "--out",
               str(out), "--method", "player1", "--batch-size", "2", "--points", "32", "--solver", "p1.W=2",
               "--solver", "al.inner_iters=3", "--seed", "5", "--resume", "--no-progress"])
    assert rc == 2


def test_broken_object_is_recorded_and_skipped(tmp_path):
    import trimesh

    objs = tmp_path / "objs"
    (objs / "good").mkdir(parents=True)
    trimesh.creation.box(extents=(0.05, 0.05, 0.05)).export(objs / "good" / "good.stl")
    (objs / "broken").mkdir()
    (objs / "broken" / "broken.stl").write_text("solid nothing\nthis is no mesh\n")
    specs, root = resolve_objects(str(objs))
    assert [s.id for s in specs] == ["broken", "good"] and root == str(objs)
    r = run(tmp_path / "out", cfg(objects=str(objs), grasps_per_object=2))
    assert r.status == "complete" and r.objects_failed == 1 and r.units_done == 1
    man = json.loads((tmp_path / "out" / "manifest.json").read_text())
    (f,) = man["failed_objects"]
    assert f["id"] == "broken" and "broken.stl" in f["error"]
    assert files_of(tmp_path / "out") == ["grasps/good/chunk_00000.npz"]
    d = read_chunk(tmp_path / "out" / "grasps/good/chunk_00000.npz")
    assert str(d["object_relpath"]) == "good/good.stl" and str(d["object_path"]).endswith("good.stl")


def test_bad_input_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="no mesh files"):
        run(tmp_path / "o", cfg(objects=str(tmp_path)))
    with pytest.raises(ValueError, match="no such folder or file"):
        run(tmp_path / "o", cfg(objects=str(tmp_path / "missing" / "dir")))
    with pytest.raises(ValueError, match="'bogus' is not a GraspSolverCfg field"):
        run(tmp_path / "o", cfg(solver={"bogus": 1}))
    with pytest.raises(ValueError, match="same id"):
        resolve_objects("cube_small,cube_small")
    with pytest.raises(ValueError, match="grasps_per_object"):
        cfg(grasps_per_object=0)
    assert not (tmp_path / "o").exists()  # nothing half-written


@pytest.mark.sim
def test_label_sim(tmp_path):
    try:
        import g4g_torch.sim.evaluate  # noqa: F401
    except ImportError:
        with pytest.raises(ValueError, match="simulation labels need g4g_torch.sim.evaluate"):
            run(tmp_path / "o", cfg(label_sim=True))
        assert not (tmp_path / "o").exists()
        return
    r = run(tmp_path / "o", cfg(label_sim=True, objects="cube_small", grasps_per_object=2))
    d = read_chunk(tmp_path / "o" / "grasps/cube_small/chunk_00000.npz")
    assert bool(d["sim_labelled"]) and d["sim_success"].dtype == bool and d["sim_success"].shape == (2,)
    assert d["sim_displacement_m"].shape == (2,) and np.isfinite(d["pregrasp_qpos"]).all()
    assert r.sim_success is not None


def test_hdf5_holds_the_same_data(base_run, tmp_path):
    pytest.importorskip("h5py", reason="h5py absent: install the 'hdf5' extra")
    out, _ = base_run
    h5 = tmp_path / "h5"
    run(h5, cfg(format="hdf5"))
    fa, fb = chunk_files(out), chunk_files(h5)
    assert [p.with_suffix("").relative_to(out) for p in fa] == [p.with_suffix("").relative_to(h5) for p in fb]
    for a, b in zip(fa, fb):
        da, db = read_chunk(a), read_chunk(b)
        assert sorted(da) == sorted(db)
        for k in set(da) - set(TIMING_KEYS) - {"config_hash"}:
            assert np.array_equal(da[k], db[k], equal_nan=da[k].dtype.kind == "f"), k


@pytest.mark.slow
def test_kill_9_mid_run_then_resume_is_identical(tmp_path):
    """A real interrupt: the CLI is killed with SIGKILL after its first chunk file appears."""
    slow = ["--solver", "p1.W=3", "--points", "64"]  # ~0.5 s a chunk, so the kill lands mid-run
    args = ["generate", "--robot", "barrett", "--objects", OBJECTS, "--grasps-per-object", "3", "--batch-size",
            "1", "--method", "player1", "--seed", "3", "--no-progress", *slow]
    out = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, "-m", "g4g_torch.cli", *args, "--out", str(out)], cwd=str(REPO),
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.time()
    try:
        while not chunk_files(out):
            assert p.poll() is None, p.stderr.read().decode()
            assert time.time() - t0 < 90, "no chunk file appeared"
            time.sleep(0.01)
        os.kill(p.pid, signal.SIGKILL)
    finally:
        p.wait()
    n_killed = len(chunk_files(out))
    assert 1 <= n_killed < 6, "the run ended before the kill: nothing was interrupted"
    assert json.loads((out / "manifest.json").read_text())["status"] == "running"
    r = g4g(*args, "--out", str(out), "--resume", "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["status"] == "complete" and s["units_done"] == 6 and s["units_written"] == 6 - n_killed
    ref = tmp_path / "ref"
    c = GenerateConfig(robot="barrett", objects=OBJECTS, grasps_per_object=3, batch_size=1, method="player1",
                       seed=3, solver={"p1.W": 3, "num_points": 64})
    run(ref, c)
    assert_same_run(ref, out)


@pytest.mark.slow
def test_ray_local_instance_gives_the_same_data(base_run, tmp_path):
    pytest.importorskip("ray", reason="ray absent: install the 'ray' extra")
    out, _ = base_run
    r = run(tmp_path / "ray", ray_address="local", ray_tasks=2)
    assert r.status == "complete" and r.units_written == 4 and r.grasps_written == 6
    assert_same_run(out, tmp_path / "ray")


def test_cmap_folder_and_list(reference_dir, tmp_path):
    cmap = reference_dir / "objects" / "cmap"
    if not (cmap / "manifest.json").is_file():
        pytest.skip(f"CMapDataset objects absent ({cmap})")
    names = [o["name"] for o in json.loads((cmap / "manifest.json").read_text())["objects"]]
    specs, root = resolve_objects(str(cmap))
    assert sorted(s.id for s in specs) == sorted(names) and root == str(cmap)  # contactdb+apple, ycb+hammer, ...
    assert all(s.source.endswith(".stl") and not s.source.endswith("coacd_allinone.obj") for s in specs)
    train, _ = resolve_objects(str(cmap / "train.txt"))  # CMapDataset names: dataset+object
    listed = [ln.strip() for ln in (cmap / "train.txt").read_text().splitlines() if ln.strip()]
    assert [s.id for s in train] == listed and all(Path(s.source).is_file() for s in train)
    assert train[0].relpath == next(s.relpath for s in specs if s.id == listed[0])
    r = run(tmp_path / "o", cfg(objects=str(cmap / "train.txt"), grasps_per_object=1), shard=(0, len(listed)))
    assert r.units_done == 1 and r.objects_failed == 0
    d = read_chunk(chunk_files(tmp_path / "o")[0])
    assert str(d["object_id"]) == listed[0] and str(d["object_relpath"]).startswith(listed[0].split("+")[0] + "/")


def test_certificate_label(base_run, tmp_path):
    """certify_starts > 0 labels every grasp with the certificate's escape; runs without it keep
    their config (and hash), and the dataset reads the label (NaN where a run did not certify)."""
    from g4g_torch.data.dataset import GraspDataset

    out = tmp_path / "cert"
    run(out, cfg(objects="cube_small", grasps_per_object=2, certify_starts=4, certify_contact_tol=0.003))
    d = read_chunk(out / "grasps/cube_small/chunk_00000.npz")
    assert bool(d["certified"]) and float(d["certificate_contact_tol"]) == 0.003
    esc, esc_n = d["certificate_escape"], d["certificate_escape_normalised"]
    assert esc.shape == esc_n.shape == (2,)
    finite = np.isfinite(esc)
    assert np.all((esc[finite] >= 0) & (esc[finite] <= 0.0194 + 1e-9)) and np.all(esc_n[finite] <= 6 ** 0.5 + 1e-9)
    assert json.loads((out / "config.json").read_text())["config"]["certify"] == {"starts": 4, "contact_tol": 0.003}
    assert "certify" not in json.loads((base_run[0] / "config.json").read_text())["config"]
    assert not bool(read_chunk(chunk_files(base_run[0])[0])["certified"])
    ds = GraspDataset(out, points=False)
    assert np.array_equal(np.array([float(ds[i]["certificate_escape"]) for i in range(2)]), esc.astype(np.float32))
    assert np.isnan(float(GraspDataset(base_run[0], points=False)[0]["certificate_escape"]))
    with pytest.raises(ValueError, match="certify_starts"):
        cfg(certify_starts=-1)
    with pytest.raises(ValueError, match="certify_contact_tol"):
        cfg(certify_contact_tol=-0.001)


def test_resume_refuses_a_run_of_the_old_chunk_format(base_run, tmp_path):
    """A run folder written with training/1 chunks is read (eval, viz, GraspDataset) but not
    continued: the chunk format is part of the config hash, so one run holds one format."""
    from g4g_torch.data.generate import config_hash

    out, _ = base_run
    old = json.loads((out / "config.json").read_text())
    old["config"]["format"] = "g4g_torch.training/1"
    old["config_hash"] = config_hash(old["config"])
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "config.json").write_text(json.dumps(old))
    with pytest.raises(ResumeError, match=r'format: "g4g_torch.training/1" -> "g4g_torch.grasps/2"'):
        run(tmp_path / "old", resume=True)
    assert not (tmp_path / "old" / "grasps").exists()


def test_solve_batch_needs_the_batched_inner_solver():
    with pytest.raises(ValueError, match="al.inner_solver='batched'"):
        GenerateConfig(robot="barrett", solve_batch=64, solver={"al.inner_solver": "torch"})
    with pytest.raises(ValueError, match="solve_batch must be None or a positive int"):
        GenerateConfig(robot="barrett", solve_batch=0)
    assert GenerateConfig(robot="barrett", solve_batch=64).solve_batch == 64  # the default solver
    assert GenerateConfig(robot="barrett", solve_batch=64, solver={"al.inner_solver": "batched"}).solve_batch == 64
