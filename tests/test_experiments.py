"""experiments/compare.py and experiments/force_sweep.py: --quick runs on a tiny CMapDataset-like
folder of built-in meshes, their outputs, resuming, and the consistency of the two scripts."""
import csv
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
EXP = REPO / "experiments"


def _module(name):
    if str(EXP) not in sys.path:
        sys.path.insert(0, str(EXP))
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, EXP / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def read_csv(p):
    with open(p, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def mesh_folder(tmp_path_factory):
    """A CMapDataset-shaped folder: <dataset>/<object>/<object>.stl, coacd_allinone.obj, split.csv."""
    from g4g_torch.objects import ObjectModel

    root = tmp_path_factory.mktemp("cmap")
    rows = []
    for name, builtin, split in (("box", "cube_small", "train"), ("can", "cylinder_can", "validate"),
                                 ("ball", "sphere", "train")):
        d = root / "toy" / name
        d.mkdir(parents=True)
        obj = ObjectModel.builtin(builtin)
        obj.mesh.export(d / f"{name}.stl")
        rows.append(f"toy+{name},toy,{name},{split},toy/{name}/{name}.stl,,original")
    (root / "split.csv").write_text("name,dataset,object,split,mesh,collision_mesh,mesh_status\n" + "\n".join(rows) + "\n")
    return root


@pytest.fixture(scope="module")
def compare_run(mesh_folder, tmp_path_factory):
    C = _module("compare")
    out = tmp_path_factory.mktemp("cmp") / "out"
    assert C.main(["--quick", "--objects", str(mesh_folder), "--hands", "barrett", "--workers", "1",
                   "--out", str(out)]) == 0
    return C, out


def test_compare_quick_outputs(compare_run):
    C, out = compare_run
    for f in ("grasps.csv", "per_object.csv", "summary.csv", "by_status.csv", "summary.json", "config.json",
              "distribution.png", "srwp.png", "runtime.png", "by_status.png", "penetration.png"):
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    assert list((out / "tb").glob("events.out.tfevents.*")), "no TensorBoard run"
    rows = read_csv(out / "grasps.csv")
    # --quick: the first 2 objects of split.csv, 2 grasps, both methods
    assert {r["object"] for r in rows} == {"toy+box", "toy+can"}
    assert len(rows) == 2 * 2 * 2
    assert {r["method"] for r in rows} == {"game", "player1"}
    assert all(r["status"] == "player1" for r in rows if r["method"] == "player1")
    assert all(r["status"] in ("converged", "cycle", "stalled", "max_rounds", "infeasible")
               for r in rows if r["method"] == "game")
    # the same clouds and starts for both methods
    for o in ("toy+box", "toy+can"):
        assert len({r["seed"] for r in rows if r["object"] == o}) == 1
    s = json.loads((out / "summary.json").read_text())
    assert s["objects"] == 2 and s["grasps_per_object"] == 2 and s["complete"] is True
    assert set(s["protocols"]) == {"dro", "strict"}
    per = read_csv(out / "per_object.csv")
    for p in ("dro", "strict"):
        for m in ("game", "player1"):
            sel = [r for r in rows if r["method"] == m]
            rate = np.mean([int(r[f"success_{p}"]) for r in sel])
            assert s["protocols"][p]["barrett"][m] == pytest.approx(rate)
            po = [float(r[f"success_{p}"]) for r in per if r["method"] == m]
            assert np.mean(po) == pytest.approx(rate)  # equal grasps per object: pooled = mean of objects
            sr = s["srwp"][p]["barrett"][m]
            assert 0.0 <= sr["srwp_sole"] <= sr["srwp"] <= 1.0
        w = s["srwp"][p]["barrett"]
        # every object has a winner; tied objects count for both methods
        assert w["game"]["srwp"] + w["player1"]["srwp"] == pytest.approx(1.0 + w["game"]["ties"] / 2)
    assert s["seconds_per_grasp"]["barrett"] == pytest.approx(
        np.mean([float(r["solve_seconds_per_grasp"]) for r in rows if r["method"] == "game"]))
    # strict success implies no deep penetration
    for r in rows:
        if int(r["success_strict"]):
            assert float(r["penetration_m"]) <= 0.005
    fk = read_csv(out / "failure_kinds.csv")
    kinds = C.FAILURE_KINDS
    for r in fk:
        assert sum(int(r[k]) for k in kinds) == int(r["failures"])
        fails = [x for x in rows if x["method"] == r["method"] and not int(x[f"success_{r['protocol']}"])]
        assert int(r["failures"]) == len(fails)
    st = read_csv(out / "by_status.csv")
    assert sum(int(r["n"]) for r in st if r["method"] == "game") == 4
    # the grasp files named in the rows exist and hold the rows' grasps
    from g4g_torch.data.schema import load_grasps

    r0 = rows[0]
    g = load_grasps(out / r0["grasp_file"])
    assert str(g["status"][int(r0["grasp_index"])]) == r0["status"]


def test_compare_resume_skips_done_units(compare_run, mesh_folder):
    """Two parts removed, the rerun (2 worker processes) redoes those two only, bit for bit."""
    C, out = compare_run
    parts = [C.part_path(out, "barrett", "game", "toy+can"), C.part_path(out, "barrett", "player1", "toy+box")]
    before = {p: p.stat().st_mtime_ns for p in (out / "parts").rglob("*.csv")}
    assert len(before) == 4
    old = {p: read_csv(p) for p in parts}
    for p in parts:
        p.unlink()
    assert C.main(["--quick", "--objects", str(mesh_folder), "--hands", "barrett", "--workers", "2",
                   "--out", str(out)]) == 0
    after = {p: p.stat().st_mtime_ns for p in (out / "parts").rglob("*.csv")}
    assert set(after) == set(before)
    assert all(after[p] == before[p] for p in before if p not in parts), "a finished unit was redone"
    assert not list((out / "parts").rglob(".*.tmp*")), "temporary files left behind"
    assert "2 units done before, 2 to run on 2 workers" in (out / "run.log").read_text()
    skip = {"solve_seconds_per_grasp", "sim_seconds_per_grasp", "commit"}  # others commit meanwhile
    for p in parts:  # same seeds -> the same grasps and outcomes
        for a, b in zip(old[p], read_csv(p)):
            assert {k: v for k, v in a.items() if k not in skip} == {k: v for k, v in b.items() if k not in skip}
    assert len(read_csv(out / "grasps.csv")) == 8


def test_compare_refuses_other_config(compare_run, mesh_folder):
    C, out = compare_run
    with pytest.raises(SystemExit, match="another configuration"):
        C.main(["--quick", "--objects", str(mesh_folder), "--hands", "barrett", "--seed", "7", "--out", str(out)])


def test_force_sweep_quick_reuses_compare_grasps(compare_run, mesh_folder, tmp_path):
    """force_sweep on compare's grasps; at the 'dro' protocol's own force (0.5 x mass) and
    friction (3.0) it reproduces compare's dro success grasp by grasp."""
    _, cmp_out = compare_run
    S = _module("force_sweep")
    out = tmp_path / "sweep"
    assert S.main(["--quick", "--objects", str(mesh_folder), "--hands", "barrett", "--grasps-from", str(cmp_out),
                   "--forces", "0.5,7.5", "--frictions", "3.0,0.1", "--workers", "1", "--out", str(out)]) == 0
    for f in ("sweep.csv", "sweep_summary.csv", "summary.json", "force_sweep.png", "friction_sweep.png"):
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    assert list((out / "tb").glob("events.out.tfevents.*"))
    rows = read_csv(out / "sweep.csv")
    assert len(rows) == 2 * 2 * 2 * 4  # objects x methods x grasps x sweep points
    assert {r["grasp_source"] for r in rows} == {"compare"}
    cmp_rows = {(r["method"], r["object"], int(r["grasp"])): int(r["success_dro"])
                for r in read_csv(cmp_out / "grasps.csv")}
    for sweep, key, base in (("force", "force_scale", 0.5), ("friction", "friction", 3.0)):
        sel = [r for r in rows if r["sweep"] == sweep and float(r[key]) == base]
        assert len(sel) == 8
        for x in sel:
            assert int(x["success"]) == cmp_rows[(x["method"], x["object"], int(x["grasp"]))], x
    s = json.loads((out / "summary.json").read_text())
    assert s["objects"] == 2 and s["grasps_per_object"] == 2 and s["protocol"] == "dro"
    assert set(s["sweeps"]["force"]["barrett"]) == {"game", "player1"}


def test_certify_run_joins_the_certificate_with_the_simulation(compare_run, tmp_path):
    """certify_run.py attacks every grasp of a compare run and joins the escapes with its
    simulation outcomes; a grasp's escape equals a direct certify_escapes on its scene."""
    from types import SimpleNamespace

    import torch

    from g4g_torch.data.schema import load_scene
    from g4g_torch.solver import certify_escapes

    _, cmp_out = compare_run
    R = _module("certify_run")
    out = tmp_path / "cert"
    assert R.main(["--run", str(cmp_out), "--contact-tols", "0,0.003", "--starts", "2", "--out", str(out)]) == 0
    rows, cmp_rows = read_csv(out / "certificate.csv"), read_csv(cmp_out / "grasps.csv")
    assert len(rows) == len(cmp_rows)
    r0 = cmp_rows[-1]
    data, hand, _, clouds = load_scene(cmp_out / r0["grasp_file"])
    res = SimpleNamespace(root_pos=torch.as_tensor(data["root_pos"]), root_quat=torch.as_tensor(data["root_quat"]),
                          joint_angles=torch.as_tensor(data["joint_angles"]), object_points=clouds)
    esc, _ = certify_escapes(hand, res, starts=2, contact_tol=0.003)
    row = [r for r in rows if (r["method"], r["object"], r["grasp"]) == (r0["method"], r0["object"], r0["grasp"])]
    assert len(row) == 1 and float(row[0]["escape_c3mm"]) == float(esc[int(r0["grasp_index"])])
    assert row[0]["success_dro"] == r0["success_dro"]
    s = json.loads((out / "certificate_summary.json").read_text())
    for v in s["results"].values():
        assert set(v) == {"c0mm", "c3mm"} and all(0.0 <= c["firm_fraction"] <= 1.0 for c in v.values())
    with pytest.raises(SystemExit, match="grasps.csv"):
        R.main(["--run", str(tmp_path / "nowhere")])
    with pytest.raises(SystemExit, match="--hands"):
        R.main(["--run", str(cmp_out), "--hands", "nohand", "--out", str(out)])


def test_force_sweep_solves_when_no_grasps_given(mesh_folder, tmp_path):
    S = _module("force_sweep")
    out = tmp_path / "sweep_solved"
    assert S.main(["--quick", "--objects", str(mesh_folder), "--max-objects", "1", "--hands", "barrett",
                   "--methods", "player1", "--forces", "0.5", "--frictions", "0.3", "--workers", "1",
                   "--out", str(out)]) == 0
    rows = read_csv(out / "sweep.csv")
    assert len(rows) == 2 * 2 and {r["grasp_source"] for r in rows} == {"solved"}


def test_compare_options_take_python_literals_and_json():
    """compare.py's --solver values: Python literals or JSON (as g4g --solver), else strings."""
    C = _module("compare")
    kv = C.parse_kv(["a=True", "b=true", "c=null", "d=1e-3", "e='float32'", "f=float32", "g=[1, 2]"])
    assert kv == {"a": True, "b": True, "c": None, "d": 1e-3, "e": "float32", "f": "float32", "g": [1, 2]}
    with pytest.raises(SystemExit):
        C.parse_kv(["novalue"])


def test_objects_from_builtin_names_and_plain_folder(tmp_path):
    C = _module("compare")
    objs = C.resolve_objects("cube_small,mug")
    assert [o[0] for o in objs] == ["cube_small", "mug"]
    from g4g_torch.objects import ObjectModel

    (tmp_path / "a").mkdir()
    ObjectModel.builtin("sphere").mesh.export(tmp_path / "a" / "a.stl")
    objs = C.resolve_objects(str(tmp_path))
    assert [(o[0], o[2]) for o in objs] == [("a", "a/a.stl")]  # relative to the folder, no machine path
    with pytest.raises(SystemExit):
        C.resolve_objects(str(tmp_path), split="train")


def test_cmap_dataset_split(reference_dir):
    """The shared CMapDataset: 58 objects (48 train, 10 validate), meshes in metres."""
    C = _module("compare")
    root = reference_dir / "objects" / "cmap"
    if not (root / "split.csv").is_file():
        pytest.skip(f"no CMapDataset split.csv under the reference folder ({root.name})")
    objs = C.resolve_objects(str(root))
    assert len(objs) == 58
    assert sum(o[3] == "train" for o in objs) == 48 and sum(o[3] == "validate" for o in objs) == 10
    assert all(Path(o[1]).is_file() for o in objs)
    assert all(not Path(o[2]).is_absolute() for o in objs)
    man = json.loads((root / "manifest.json").read_text())
    ext = np.array([o["extents_m"] for o in man["objects"]])
    assert 0.02 < ext.max(axis=1).min() and ext.max() < 0.5  # metres: 2 cm to 50 cm


def test_game_report_quick_in_batches(tmp_path):
    """game_report.py solves an object's grasps in solves of --batch grasps (seed + k for the
    k-th) and writes one certified row per grasp."""
    G = _module("game_report")
    out = tmp_path / "rep"
    assert G.main(["--quick", "--batch", "1", "--methods", "game", "--certify-starts", "4", "--out", str(out)]) == 0
    rows = read_csv(out / "grasps.csv")
    assert [int(r["grasp"]) for r in rows] == [0, 1]
    assert [int(r["seed"]) for r in rows] == [0, 1]  # the k-th solve's seed, pool_reports.py's solve key
    assert all(float(r["escape_normalised"]) >= 0 for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["batch"] == 1 and summary["results"]["barrett"]["game"]["n"] == 2
    with pytest.raises(SystemExit, match="--batch"):
        G.main(["--quick", "--batch", "0", "--out", str(tmp_path / "bad")])


def _report_csv(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["robot", "variant", "object", "grasp", "seed", "status", "escape",
                                           "escape_normalised", "seconds_per_grasp"])
        w.writeheader()
        for r in rows:
            w.writerow({"escape": 0.0, "grasp": 0, "seconds_per_grasp": 1.0, **r})


def test_pool_reports_pairs_the_solves_and_pools_the_runs(tmp_path):
    """pool_reports.py: the median difference from the baseline, its paired interval over the
    solves (exactly the shift when a variant is the baseline shifted), the corner share, and
    two runs pooled."""
    P = _module("pool_reports")
    rng = np.random.default_rng(1)
    for run, seed in (("a", 0), ("b", 100)):
        rows = []
        for obj in ("cube_small", "mug", "sphere"):
            base = rng.uniform(1.0, 2.0, 4)
            for v, vals in (("game", base), ("up", base + 0.25), ("corner", np.full(4, math.sqrt(6.0)))):
                rows += [{"robot": "barrett", "variant": v, "object": obj, "seed": seed,
                          "status": "infeasible" if (v == "up" and i == 0) else "max_rounds",
                          "escape_normalised": x} for i, x in enumerate(vals)]
        (tmp_path / run).mkdir()
        _report_csv(tmp_path / run / "grasps.csv", rows)
    out = tmp_path / "pooled.json"
    assert P.main([str(tmp_path / "a"), str(tmp_path / "b"), "--draws", "200", "--json", str(out)]) == 0
    res = json.loads(out.read_text())["results"]["barrett"]
    assert res["game"]["grasps"] == 24 and res["game"]["solves"] == 6
    up = res["up"]
    assert up["median_minus_baseline"] == pytest.approx(0.25)
    assert up["interval_90"] == pytest.approx([0.25, 0.25])  # every paired draw shifts by 0.25
    assert up["paired_solves"] == 6 and up["infeasible"] == 6
    assert res["corner"]["corner_fraction"] == 1.0 and res["game"]["corner_fraction"] == 0.0
    lo, hi = res["corner"]["interval_90"]
    assert lo <= res["corner"]["median_minus_baseline"] <= hi and lo < hi


def test_pool_reports_compares_two_runs_of_the_same_seeds_by_label(tmp_path):
    """pool_reports.py OLD=before NEW: the old run's default rows become the variant 'before',
    paired with the new run's on object and seed; the old run's other variants are left out."""
    P = _module("pool_reports")
    rng = np.random.default_rng(2)
    base = {(obj, seed): rng.uniform(1.0, 2.0, 4) for obj in ("mug", "sphere") for seed in (0, 100)}
    for run, shift in (("old", 0.0), ("new", -0.1)):
        rows = [{"robot": "shadow", "variant": v, "object": obj, "seed": seed, "status": "cycle",
                 "escape_normalised": x + shift + (1.0 if v == "other" else 0.0)}
                for (obj, seed), vals in base.items() for v in ("game", "other") for x in vals]
        _report_csv(tmp_path / f"{run}.csv", rows)
    out = tmp_path / "pooled.json"
    assert P.main([f"{tmp_path / 'old.csv'}=before", str(tmp_path / "new.csv"), "--baseline", "before",
                   "--draws", "100", "--json", str(out)]) == 0
    res = json.loads(out.read_text())["results"]["shadow"]
    assert set(res) == {"before", "game", "other"} and res["before"]["grasps"] == 16
    assert res["game"]["paired_solves"] == 4
    assert res["game"]["median_minus_baseline"] == pytest.approx(-0.1)
    assert res["game"]["interval_90"] == pytest.approx([-0.1, -0.1])
    # an old CSV without the seed column (one seed per run): the solves pair on the object
    with open(tmp_path / "old.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if r["seed"] == "0"]
    with open(tmp_path / "old0.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[k for k in rows[0] if k != "seed"])
        w.writeheader()
        w.writerows({k: v for k, v in r.items() if k != "seed"} for r in rows)
    new0 = tmp_path / "new0.csv"
    with open(tmp_path / "new.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if r["seed"] == "0"]
    with open(new0, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    assert P.main([f"{tmp_path / 'old0.csv'}=before", str(new0), "--baseline", "before", "--draws", "50",
                   "--json", str(out)]) == 0
    res = json.loads(out.read_text())["results"]["shadow"]
    assert res["game"]["paired_solves"] == 2 and res["game"]["interval_90"] == pytest.approx([-0.1, -0.1])
    # two unlabelled runs of the same seeds beside a labelled one would merge their solves: refused
    (tmp_path / "new_copy.csv").write_text((tmp_path / "new.csv").read_text())
    with pytest.raises(SystemExit, match="variant 'game', object 'mug', seed 0 is in both"):
        P.main([f"{tmp_path / 'old.csv'}=before", str(tmp_path / "new.csv"), str(tmp_path / "new_copy.csv"),
                "--baseline", "before"])
    with pytest.raises(SystemExit, match="no rows of the default variant 'game'"):
        _report_csv(tmp_path / "x.csv", [{"robot": "shadow", "variant": "x", "object": "mug", "seed": 0,
                                         "status": "cycle", "escape_normalised": 1.0}])
        P.main([f"{tmp_path / 'x.csv'}=before"])


def test_pool_reports_across_pairs_a_variants_only_run_with_an_earlier_run(tmp_path):
    """pool_reports.py --across: a run of one variant only pairs with another run's default rows on
    object and seed (without it, nothing pairs); a variant in two runs of the same seed is refused."""
    P = _module("pool_reports")
    rng = np.random.default_rng(3)
    base = {(obj, seed): rng.uniform(1.0, 2.0, 4) for obj in ("mug", "sphere") for seed in (600, 700)}
    for run, v, shift in (("defaults", "game", 0.0), ("variant", "warm", 0.2)):
        _report_csv(tmp_path / f"{run}.csv", [{"robot": "shadow", "variant": v, "object": obj, "seed": seed,
                                               "status": "stalled", "escape_normalised": x + shift}
                                              for (obj, seed), vals in base.items() for x in vals])
    out = tmp_path / "pooled.json"
    runs = [str(tmp_path / "defaults.csv"), str(tmp_path / "variant.csv")]
    assert P.main(runs + ["--draws", "100", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["results"]["shadow"]["warm"]["paired_solves"] == 0
    assert P.main(runs + ["--across", "--draws", "100", "--json", str(out)]) == 0
    warm = json.loads(out.read_text())["results"]["shadow"]["warm"]
    assert warm["paired_solves"] == 4 and warm["interval_90"] == pytest.approx([0.2, 0.2])
    (tmp_path / "copy.csv").write_text((tmp_path / "defaults.csv").read_text())
    with pytest.raises(SystemExit, match="variant 'game', object 'mug', seed 600 is in both"):
        P.main([runs[0], str(tmp_path / "copy.csv"), "--across"])


def test_pool_reports_names_bad_input(tmp_path):
    P = _module("pool_reports")
    with pytest.raises(SystemExit, match="no such game_report CSV"):
        P.main([str(tmp_path / "missing")])
    (tmp_path / "bad.csv").write_text("robot,variant\nbarrett,game\n")
    with pytest.raises(SystemExit, match=r"bad.csv: missing column\(s\)"):
        P.main([str(tmp_path / "bad.csv")])
    _report_csv(tmp_path / "nobase.csv", [{"robot": "barrett", "variant": "x", "object": "mug", "seed": 0,
                                           "status": "cycle", "escape_normalised": 1.0}])
    with pytest.raises(SystemExit, match="no baseline variant 'game'"):
        P.main([str(tmp_path / "nobase.csv")])
