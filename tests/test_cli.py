"""Smoke tests of the g4g command line: JSON on stdout only, clear errors, exit codes."""
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent


def g4g(*args, check=True):
    r = subprocess.run([sys.executable, "-m", "g4g_torch.cli", *args], capture_output=True, text=True,
                       timeout=600)
    if check and r.returncode != 0:
        raise AssertionError(f"g4g {' '.join(args)} exited {r.returncode}\n{r.stderr}")
    return r


def test_robots_json():
    rows = json.loads(g4g("robots", "--json").stdout)
    names = {r["name"]: r for r in rows}
    assert {"barrett", "allegro", "shadow", "leap"} <= set(names)
    for r in rows:
        assert set(r) >= {"name", "dof", "joint_names", "source"}
        assert r["dof"] == len(r["joint_names"])
    assert names["shadow"]["dof"] == 24


def test_objects_json():
    rows = json.loads(g4g("objects", "--json").stdout)
    assert len(rows) >= 12
    for r in rows:
        assert set(r) >= {"name", "extents_m", "volume_m3"}
        assert len(r["extents_m"]) == 3 and r["volume_m3"] > 0


def test_robots_check_json_user_config():
    r = g4g("robots", "check", str(HERE / "data" / "mimic_arm.yaml"), "--json", "--fk-samples", "50",
            "--coverage-samples", "500", check=False)
    doc = json.loads(r.stdout)  # exactly one JSON document
    for k in ("fk_max_error_m", "reference_max_error_mm", "reference_max_error_rad", "coverage", "max_gap_m"):
        assert k in doc
    assert doc["fk_max_error_m"] < 1e-5
    assert doc["reference_max_error_mm"] is None
    # the toy URDF carries no collision geometry, so coverage is trivially full
    # the mimic arm's point set covers it fully: the check passes and says so in its exit code
    assert doc["ok"] is True and doc["failures"] == [] and doc["coverage"] >= 0.95
    assert r.returncode == 0


@pytest.mark.parametrize("name", ["barrett"])
def test_robots_check_shipped(name):
    r = g4g("robots", "check", name, "--json", "--fk-samples", "100", "--coverage-samples", "3000", check=False)
    doc = json.loads(r.stdout)
    assert doc["ok"], doc["failures"]
    assert r.returncode == 0


def test_robots_show_png(tmp_path):
    out = tmp_path / "hand.png"
    g4g("robots", "show", "allegro", "--out", str(out))
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
    assert not list(tmp_path.glob(".tmp_*"))


def test_unknown_robot_is_a_clear_error():
    r = g4g("robots", "check", "r2d2", check=False)
    assert r.returncode == 2
    assert "unknown robot 'r2d2'" in r.stderr and "allegro" in r.stderr
    assert "Traceback" not in r.stderr
    assert r.stdout == ""


def test_bad_config_is_a_clear_error(tmp_path):
    p = tmp_path / "config.yaml"
    p.write_text("name: x\nmodel: nothere.xml\ncontacts: []\n")
    r = g4g("robots", "check", str(p), "--json", check=False)
    assert r.returncode == 2 and "config.yaml" in r.stderr and "nothere.xml" in r.stderr
    assert "Traceback" not in r.stderr


FAST = ["--points", "64", "--p2-starts", "4", "--rounds", "2"]


@pytest.mark.slow
def test_grasp_certificate_contact_tol(tmp_path):
    import numpy as np

    out = tmp_path / "g.npz"
    r = g4g("grasp", "--robot", "barrett", "--object", "cube_small", "--num", "2", "--seed", "1", *FAST,
            "--certify-starts", "4", "--certify-contact-tol", "0.003", "--out", str(out), "--json")
    doc = json.loads(r.stdout)
    assert doc["certificate_contact_tol"] == 0.003
    with np.load(out, allow_pickle=False) as z:
        assert str(z["format"]) == "g4g_torch.grasps/2" and bool(z["certified"])
        assert float(z["certificate_contact_tol"]) == 0.003 and z["certificate_escape"].shape == (2,)
        assert z["certificate_escape_normalised"].shape == (2,) and z["escape"].shape == (2,)
    bad = g4g("grasp", "--robot", "barrett", "--object", "cube_small", "--num", "1", "--certify-contact-tol", "-1",
              check=False)
    assert bad.returncode != 0 and "--certify-contact-tol" in bad.stderr


@pytest.mark.slow
def test_grasp_json_npz_and_tensorboard(tmp_path):
    import numpy as np

    out, tb = tmp_path / "g.npz", tmp_path / "tb"
    r = g4g("grasp", "--robot", "barrett", "--object", "cube_small", "--num", "2", "--seed", "1", *FAST,
            "--certify-starts", "4", "--out", str(out), "--tensorboard", str(tb), "--json")
    doc = json.loads(r.stdout)
    for k in ("num", "status_counts", "seconds", "grasps_per_second", "escape_median", "samples"):
        assert k in doc
    assert doc["num"] == 2 and len(doc["samples"]) == 2
    s0 = doc["samples"][0]
    assert len(s0["root_pose"]) == 7 and len(s0["joint_angles"]) == 8
    with np.load(out, allow_pickle=False) as z:
        assert str(z["robot"]) == "barrett" and str(z["object_name"]) == "cube_small"
        assert z["qpos"].shape == (2, 15) and list(z["qpos_layout"][:3]) == ["root_x", "root_y", "root_z"]
        assert list(z["joint_names"]) == list(s0["joint_angles"])
        assert int(z["points_seed"]) == 1 and z["object_pose"].shape == (4, 4)
        assert z["certificate_escape"].shape == (2,) and float(z["certificate_contact_tol"]) == 0.0
    # TensorBoard scalars read back
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    ea = EventAccumulator(str(tb))
    ea.Reload()
    tags = ea.Tags()["scalars"]
    med = [t for t in tags if t.endswith("delta_norm_median")]
    assert med and len(ea.Scalars(med[0])) >= 1
    assert any(t.endswith("frac_converged") for t in tags) and any("/trace/sample_0" in t for t in tags)
    # the file rebuilds the scene: draw grasp 1
    png = tmp_path / "g1.png"
    g4g("viz", str(out), "--index", "1", "--out", str(png))
    assert png.read_bytes()[:4] == b"\x89PNG"
    r = g4g("viz", str(out), "--index", "5", "--out", str(png), check=False)
    assert r.returncode == 2 and "out of range" in r.stderr


def test_grasp_bad_object_is_a_clear_error():
    r = g4g("grasp", "--robot", "barrett", "--object", "no_such_thing.stl", "--num", "1", check=False)
    assert r.returncode == 2 and "no_such_thing.stl" in r.stderr and "Traceback" not in r.stderr


def test_bench_json():
    r = g4g("bench", "--robot", "barrett", "--batch", "2", "--objects", "cube_small", *FAST, "--json")
    doc = json.loads(r.stdout)
    for k in ("grasps_per_second", "seconds_per_grasp", "cpu_seconds_per_grasp", "batch", "threads"):
        assert k in doc
    assert doc["batch"] == 2 and doc["threads"] == 1
    assert 0 < doc["cpu_seconds_per_grasp"]


@pytest.mark.slow
def test_bench_workers_and_solver_options():
    r = g4g("bench", "--robot", "barrett", "--batch", "2", "--objects", "cube_small", *FAST, "--workers", "2",
            "--solver", "p1.escape_margin=0", "--json")
    doc = json.loads(r.stdout)
    assert doc["workers"] == 2 and doc["grasps"] == 4  # each worker solves every object once
    assert doc["objects"]["cube_small"]["grasps"] == 4
    assert sum(doc["objects"]["cube_small"]["status_counts"].values()) == 4
    assert doc["seconds_per_grasp"] == pytest.approx(doc["seconds"] / 4)


def test_solver_option_errors_name_the_key():
    r = g4g("bench", "--robot", "barrett", "--batch", "1", "--solver", "no_such_field=1", check=False)
    assert r.returncode == 2 and "no_such_field" in r.stderr and "Traceback" not in r.stderr
    r = g4g("grasp", "--robot", "barrett", "--object", "cube_small", "--solver", "ibr.T=abc", check=False)
    assert r.returncode == 2 and "ibr.T='abc'" in r.stderr and "Traceback" not in r.stderr
    r = g4g("grasp", "--robot", "barrett", "--object", "cube_small", "--solver", "p1_rescue_scale=null", check=False)
    assert r.returncode == 2 and "--solver p1_rescue_scale: now p1.rescue_scale" in r.stderr
    assert "Traceback" not in r.stderr
    r = g4g("bench", "--robot", "barrett", "--batch", "1", "--workers", "0", check=False)
    assert r.returncode == 2 and "--workers" in r.stderr


def test_grasp_cuda_without_cuda_is_a_clear_error():
    import torch

    if torch.cuda.is_available():
        pytest.skip("CUDA is available here")
    r = g4g("grasp", "--robot", "barrett", "--object", "cube_small", "--device", "cuda", check=False)
    assert r.returncode == 2 and "CUDA is not available" in r.stderr and "Traceback" not in r.stderr


def test_removed_solver_flags_are_refused():
    r = g4g("grasp", "--robot", "barrett", "--object", "cube_small", "--interior-points", "8", check=False)
    assert r.returncode == 2 and "--interior-points" in r.stderr


def test_grasp_file_records_the_hands_solver_default(tmp_path):
    """The npz's config_json holds the values the solve used, nested as GraspSolverCfg: Allegro's
    config caps Player 1's inner iterations at 20 where --solver leaves them unset; a --solver
    value wins."""
    import numpy as np

    for extra, want in (((), 20), (("--solver", "p1.inner_iters=7"), 7)):
        out = tmp_path / f"a{want}.npz"
        g4g("grasp", "--robot", "allegro", "--object", "cube_small", "--num", "1", "--method", "player1", *FAST,
            *extra, "--certify-starts", "0", "--out", str(out))
        with np.load(out, allow_pickle=False) as z:
            stored = json.loads(str(z["config_json"]))
            assert stored["p1"]["inner_iters"] == want and stored["al"]["inner_iters"] == 30


def test_grasp_refuses_a_mis_scaled_mesh_before_solving(tmp_path):
    """A 5 cm box at --scale 1000 is refused (exit 2, nothing written, no solve) with the scale, the
    extents and the fix; --allow-large grasps it anyway. A watertight box gives no warning."""
    import trimesh

    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.04, 0.03)).export(str(mesh))
    out = tmp_path / "g.npz"
    r = g4g("grasp", "--robot", "barrett", "--object", str(mesh), "--scale", "1000", "--num", "1",
            "--out", str(out), "--json", check=False)
    assert r.returncode == 2 and r.stdout == "" and not out.exists()
    assert "box.stl" in r.stderr and "scale 1000" in r.stderr and "[50, 40, 30] m" in r.stderr
    assert "--scale 0.001" in r.stderr and "--allow-large" in r.stderr
    assert "grasps of" not in r.stderr and "Traceback" not in r.stderr  # refused before the solve
    r = g4g("grasp", "--robot", "barrett", "--object", str(mesh), "--scale", "1000", "--allow-large", "--num", "1",
            "--method", "player1", *FAST, "--certify-starts", "0", "--out", str(out), "--json")
    assert json.loads(r.stdout)["num"] == 1 and out.is_file()
    assert "warning" not in r.stderr


def test_grasp_warns_once_of_an_open_mesh(tmp_path):
    import numpy as np
    import trimesh

    box = trimesh.creation.box(extents=(0.05, 0.04, 0.03))
    box.update_faces(np.arange(len(box.faces)) != 0)  # one triangle removed
    mesh = tmp_path / "open_box.obj"
    box.export(str(mesh))
    r = g4g("grasp", "--robot", "barrett", "--object", str(mesh), "--num", "1", "--method", "player1", *FAST,
            "--certify-starts", "0", "--json")
    assert json.loads(r.stdout)["num"] == 1
    lines = [ln for ln in r.stderr.splitlines() if "warning" in ln.lower()]
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("g4g: warning: ") and "open_box.obj: mesh is not watertight" in lines[0]
    assert "1 hole" in lines[0] and "shell" in lines[0] and "opening" in lines[0]


@pytest.mark.slow
def test_generate_and_bench_refuse_large_objects(tmp_path):
    """g4g generate skips a too-large object (named in the error); --resume --allow-large fills it in
    (allow_large is not in the config hash). bench refuses it before building the solver."""
    import trimesh

    from g4g_torch.data.generate import GenerateConfig

    mesh = tmp_path / "big.stl"
    trimesh.creation.box(extents=(2.0, 2.0, 2.0)).export(str(mesh))
    r = g4g("bench", "--robot", "barrett", "--batch", "1", "--objects", str(mesh), check=False)
    assert r.returncode == 2 and "big.stl" in r.stderr and "--allow-large" in r.stderr
    assert "Traceback" not in r.stderr
    assert GenerateConfig(robot="barrett", allow_large=True).allow_large
    with pytest.raises(ValueError, match="allow_large"):
        GenerateConfig(robot="barrett", allow_large="yes")
    run = ["generate", "--robot", "barrett", "--objects", str(mesh), "--grasps-per-object", "1", "--batch-size", "1",
           "--method", "player1", *FAST, "--out", str(tmp_path / "run"), "--no-progress", "--json"]
    doc = json.loads(g4g(*run).stdout)
    assert doc["failed"] and "too large" in doc["failed"][0]["error"] and "--allow-large" in doc["failed"][0]["error"]
    assert not list((tmp_path / "run").rglob("chunk_*"))
    doc = json.loads(g4g(*run, "--resume", "--allow-large").stdout)
    assert not doc["failed"] and len(list((tmp_path / "run").rglob("chunk_*"))) == 1


# ----------------------------------------------------------------------------- viz of chunks and folders


def test_viz_takes_a_generate_chunk_and_a_folder(tmp_path, capsys):
    from g4g_torch.cli.main import main
    from g4g_torch.data.generate import GenerateConfig, generate
    from g4g_torch.data.schema import chunk_files, locate

    run = tmp_path / "run"
    generate(GenerateConfig(robot="barrett", objects="cube_small,cylinder_can", grasps_per_object=2, batch_size=2,
                            method="player1", solver={"num_points": 32, "p1.W": 2, "al.inner_iters": 3}), run, progress=False)
    chunks = chunk_files(run)
    png = tmp_path / "c.png"
    assert main(["viz", str(chunks[0]), "--index", "1", "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert main(["viz", str(run), "--index", "3", "--out", str(tmp_path / "f.png")]) == 0  # over the whole folder
    assert locate(run, 3) == (chunks[1], 1, 4)
    capsys.readouterr()
    assert main(["viz", str(run), "--index", "4", "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "out of range" in err and "4 grasps" in err and not (tmp_path / "x.png").exists()
    (tmp_path / "notes.txt").write_text("hello\n")
    assert main(["viz", str(tmp_path / "notes.txt"), "--out", str(tmp_path / "x.png")]) == 2
    assert "notes.txt: not a g4g_torch grasp file" in capsys.readouterr().err


# ----------------------------------------------------------------------------- --solver KEY=VALUE


def test_parse_options_errors_name_the_item():
    from g4g_torch.solver.options import parse_options

    assert parse_options(["ibr.T=5", "dtype=float64", "xs=[0.5, 1]", "p1.inner_iters=null",
                          "tune_malloc=true"], "--solver") == {
        "ibr.T": 5, "dtype": "float64", "xs": [0.5, 1], "p1.inner_iters": None, "tune_malloc": True}
    assert parse_options(None, "--solver") == {}
    for items, needle in ((["ibr.T"], "--solver 'ibr.T': expected KEY=VALUE"), (["=3"], "key before '=' is empty"),
                          (["ibr.T=1", "ibr.T=2"], "--solver ibr.T: given twice")):
        with pytest.raises(ValueError, match=needle):
            parse_options(items, "--solver")


def test_solver_cfg_refuses_unknown_keys_and_wrong_types():
    from g4g_torch.solver.options import solver_cfg

    cfg = solver_cfg({"ibr.T": 3, "al.rho0": 2, "p1.inner_iters": None}, method="player1")
    assert cfg.ibr.T == 3 and cfg.al.rho0 == 2.0 and isinstance(cfg.al.rho0, float)
    assert cfg.method == "player1" and cfg.p1.inner_iters is None
    for opts, needle in (({"no_such_field": 1}, "--solver no_such_field=1: 'no_such_field' is not a GraspSolverCfg field"),
                         ({"ibr.T": "abc"}, "--solver ibr.T='abc': ibr.T must be an integer, got str 'abc'"),
                         ({"ibr.T": 2.5}, "ibr.T=2.5: ibr.T must be an integer"),
                         ({"ibr.T": True}, "ibr.T=True: ibr.T must be an integer"),
                         ({"al.rho0": "big"}, "al.rho0='big': al.rho0 must be a number"),
                         ({"tune_malloc": "yes"}, "tune_malloc='yes': tune_malloc must be true or false"),
                         ({"p1.inner_iters": "x"}, "p1.inner_iters='x': p1.inner_iters must be an integer or null"),
                         ({"ibr.T": [1, 2]}, "ibr.T=[1, 2]: ibr.T must be an integer"),
                         # an option measured not to pay is removed, not kept off (docs/departures.md)
                         ({"p1_warm_start": True}, "'p1_warm_start' is not a GraspSolverCfg field"),
                         ({"p1.warm_start": True}, "'p1.warm_start' is not a GraspSolverCfg field"),
                         ({"method": "game"}, "'method' is set by its own option"),
                         ({"ibr.T": 0}, "--solver ibr.T=0: ibr.T must be >= 1")):
        with pytest.raises(ValueError, match=re.escape(needle)):
            solver_cfg(opts, "--solver", method="player1")
    with pytest.raises(ValueError, match=re.escape("solver option ibr.T='abc'")):
        from g4g_torch.data.generate import GenerateConfig

        GenerateConfig(robot="barrett", solver={"ibr.T": "abc"}).solver_cfg()


def test_solver_cfg_accepts_every_field_at_its_default():
    """Generic over the dataclasses: every field, nested ones by their dotted key, takes its own
    default, given as JSON would give it."""
    from g4g_torch.solver import GraspSolverCfg
    from g4g_torch.solver.options import as_options, option_keys, parse_options, solver_cfg

    ref = as_options(GraspSolverCfg())
    assert len(ref) == len(option_keys()) == 31
    for key, value in ref.items():
        item = f"{key}={json.dumps(value)}"
        assert as_options(solver_cfg(parse_options([item], "--solver")))[key] == value, item
