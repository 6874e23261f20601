"""experiments/: compare.py, certify_run.py, force_sweep.py and failure_kinds.py on one hand, one built-in object
and two Player1 grasps per variant (short solves, short simulated phases), and the statistics
they share."""
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
EXP = REPO / "experiments"
SMALL = ["--solver", "num_points=96", "--solver", "al.inner_iters=10", "--solver", "p1.W=6", "--solver", "p2.W=6",
         "--solver", "ibr.T=2"]


def _module(name):
    if str(EXP) not in sys.path:
        sys.path.insert(0, str(EXP))
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, EXP / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def _compare_args(out, *extra):
    return ["--out", str(out), "--hands", "barrett", "--objects", "cube_small", "--grasps", "2", "--methods",
            "player1", "--variant", "stiff", "method=player1", "p1.rescue_scale=100.0", "--certify-starts", "2",
            "--draws", "200", "--sim", "grasp_s=0.5", "--sim", "push_s=0.5", *SMALL, *extra]


@pytest.fixture(scope="module")
def compare_run(tmp_path_factory):
    """Two Player1 variants of barrett on cube_small, 2 grasps each, simulated and certified."""
    C = _module("compare")
    out = tmp_path_factory.mktemp("cmp") / "out"
    assert C.main(_compare_args(out)) == 0
    return C, out


def _chunks(out, variant):
    from g4g_torch.data.schema import chunk_files, read_grasps

    return [read_grasps(f) for f in chunk_files(out / "runs" / "barrett" / variant / "seed_0")]


def test_compare_report_matches_the_runs_grasps(compare_run):
    C, out = compare_run
    rep = json.loads((out / "compare.json").read_text())
    prov = rep["provenance"]
    assert prov["command"].startswith("python experiments/compare.py --out ")
    assert prov["commit"] and prov["version"] and prov["date"].endswith("Z")
    assert prov["hardware"]["cpu_count"] >= 1 and prov["hardware"]["processor"]
    assert [p["command"] for p in rep["runs_made_by"]] == [prov["command"]]
    assert rep["baseline"] == "player1" and rep["variants"]["stiff"]["solver"]["p1.rescue_scale"] == 100.0
    res = rep["results"]["barrett"]
    assert list(res) == ["player1", "stiff"]
    for v in ("player1", "stiff"):
        chunks = _chunks(out, v)
        assert res[v]["grasps"] == sum(len(c["qpos"]) for c in chunks) == 2 and res[v]["complete"]
        assert res[v]["status_counts"] == {"player1": 2}
        for p in ("dro", "strict"):
            labels = np.concatenate([c[f"sim_success_{p}"] for c in chunks])
            assert res[v][f"success_{p}"] == pytest.approx(np.mean(labels))
        esc = np.concatenate([c["certificate_escape_normalised"] for c in chunks])
        assert res[v]["escape_normalised_median"] == pytest.approx(float(np.median(esc)))
        per_grasp = [float(c["sim_seconds"]) / len(c["qpos"]) for c in chunks for _ in c["qpos"]]
        assert res[v]["sim_seconds_per_grasp_median"] == pytest.approx(float(np.median(per_grasp)))
    # both variants started from the same clouds and poses: their solves pair
    seeds = {v: [int(c["points_seed"]) for c in _chunks(out, v)] for v in ("player1", "stiff")}
    assert seeds["player1"] == seeds["stiff"]
    d = res["stiff"]["vs_baseline"]["success_dro"]
    assert d["paired_solves"] == 1
    assert d["difference"] == pytest.approx(res["stiff"]["success_dro"] - res["player1"]["success_dro"])
    md = (out / "compare.md").read_text()
    assert prov["command"] in md and "## barrett" in md and "| stiff |" in md


def test_compare_resumes_and_refuses_another_config(compare_run, capsys):
    """A rerun solves only the missing chunk, bit for bit; another solver setting is refused."""
    C, out = compare_run
    from g4g_torch.data.schema import chunk_files

    kept, = chunk_files(out / "runs" / "barrett" / "player1" / "seed_0")
    gone, = chunk_files(out / "runs" / "barrett" / "stiff" / "seed_0")
    qpos = np.load(gone)["qpos"]
    before = kept.stat().st_mtime_ns
    gone.unlink()
    assert C.main(_compare_args(out)) == 0
    assert kept.stat().st_mtime_ns == before, "a finished chunk was solved again"
    assert np.array_equal(np.load(gone)["qpos"], qpos)
    assert len(json.loads((out / "commands.json").read_text())) == 2
    with pytest.raises(SystemExit, match="another config"):
        C.main(_compare_args(out, "--solver", "p2.starts=2"))


def test_compare_solve_batch_streams_the_units_across_objects(tmp_path):
    """--solve-batch: the grasps of two objects solved on one batch, each written as its own
    chunk, the report complete."""
    C = _module("compare")
    out = tmp_path / "sb"
    assert C.main(["--out", str(out), "--hands", "barrett", "--objects", "cube_small,mug", "--grasps", "2",
                   "--methods", "player1", "--no-sim", "--solve-batch", "4", "--draws", "50", *SMALL]) == 0
    st = json.loads((out / "compare.json").read_text())["results"]["barrett"]["player1"]
    assert st["complete"] and st["grasps"] == 4 and st["objects"] == 2


def test_compare_overrides_read_the_nested_solver_config():
    """The report's solver settings: the stored (nested) config's values that differ from the
    defaults, by dotted key; the flat config of an older version is a clear error."""
    import dataclasses

    from g4g_torch.solver import GraspSolverCfg

    C = _module("compare")
    cfg = GraspSolverCfg(method="player1").replace(**{"p1.rescue_scale": None, "ibr.T": 3, "threads": 4})
    stored = json.loads(json.dumps(dataclasses.asdict(cfg), default=str))
    assert C._overrides(stored) == {"p1.rescue_scale": None, "ibr.T": 3}
    with pytest.raises(ValueError, match=r"older g4g_torch, flat \(W1, ...; now p1.W"):
        C._overrides({"method": "game", "W1": 100})


@pytest.mark.parametrize("extra, message", [
    (["--variant", "bad", "no_such_field=1"], "no_such_field"),
    (["--variant", "old", "p1_rescue_scale=null"], "p1_rescue_scale: now p1.rescue_scale"),
    (["--solver", "method=game"], "method"),
    (["--methods", "player2"], "player2"),
    (["--solver", "ibr.T=zero"], "ibr.T"),
    (["--hands", "nohand"], "nohand"),
    (["--objects", "no/such/folder"], "no/such/folder"),
    (["--solve-batch", "0"], "--solve-batch"),
    (["--solve-batch", "4", "--solver", "al.inner_solver=torch"], "al.inner_solver"),
])
def test_compare_names_bad_options(tmp_path, capsys, extra, message):
    C = _module("compare")
    out = tmp_path / "bad"
    with pytest.raises(SystemExit) as e:
        C.main(["--out", str(out), "--grasps", "2", *extra])
    assert e.value.code == 2 and message in capsys.readouterr().err
    assert not out.exists()


def test_certify_run_reattacks_the_runs_grasps(compare_run, tmp_path):
    """certify_run.py rebuilds each grasp's scene from its chunk: at the run's own starts and
    tolerance it finds the run's certificate escapes, grasp by grasp."""
    _, out = compare_run
    R = _module("certify_run")
    C = _module("common")
    rows = R.certify_runs(C.select_runs(out, "barrett", "player1"), [2], [0.0])
    chunk, = _chunks(out, "player1")
    assert [r["escape"] for r in rows] == pytest.approx(list(chunk["certificate_escape"]), rel=1e-9)
    assert R.main(["--run", str(out), "--variants", "stiff", "--starts", "1", "--contact-tols", "0,0.003",
                   "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "certify.json").read_text())
    assert rep["provenance"]["command"].startswith("python experiments/certify_run.py")
    assert [(r["starts"], r["contact_tol_m"], r["grasps"]) for r in rep["results"]] == [(1, 0.0, 2), (1, 0.003, 2)]
    assert (tmp_path / "certify.md").read_text().count("| barrett | stiff |") == 2
    with pytest.raises(SystemExit, match="nohand"):
        R.main(["--run", str(out), "--hands", "nohand"])


def test_force_sweep_reproduces_the_runs_dro_labels(compare_run, tmp_path):
    """At 'dro''s own force (0.5 x mass) and friction (3), and the run's shortened phases, the
    sweep gives the run's labels."""
    _, out = compare_run
    S = _module("force_sweep")
    C = _module("common")
    rows = S.sweep_runs(C.select_runs(out, None, "player1"), "dro", [0.5], [3.0])
    chunk, = _chunks(out, "player1")
    for sweep in ("force", "friction"):
        assert [r["success"] for r in rows if r["sweep"] == sweep] == list(chunk["sim_success_dro"])
    assert S.main(["--run", str(out), "--forces", "0.5", "--frictions", "0.1", "--draws", "100",
                   "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "force_sweep.json").read_text())
    assert {(r["variant"], r["sweep"]) for r in rep["results"]} == {(v, s) for v in ("player1", "stiff")
                                                                    for s in ("force", "friction")}
    assert all("vs_baseline" in r for r in rep["results"] if r["variant"] == "stiff")
    assert "force_sweep.py" in (tmp_path / "force_sweep.md").read_text()


def test_failure_kinds_reproduces_the_runs_labels_and_names_a_kind_per_failure(compare_run, tmp_path):
    """The replay gives the run's 'dro' verdict grasp by grasp; every failure has one kind; a
    held grasp has a finger touching the object after closing."""
    _, out = compare_run
    K = _module("failure_kinds")
    assert K.main(["--run", str(out), "--variants", "player1", "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "failure_kinds.json").read_text())
    chunk, = _chunks(out, "player1")
    rows = sorted(rep["grasps"], key=lambda r: r["grasp"])
    assert [r["kind"] == "held" for r in rows] == list(chunk["sim_success_dro"])
    assert all(r["kind"] in K.KINDS + ("held",) for r in rows)
    assert all(r["fingers"] for r in rows if r["kind"] == "held")
    s, = rep["results"]
    assert s["held"] + sum(s["kinds"].values()) == s["grasps"] == 2
    assert "failure_kinds.py" in (tmp_path / "failure_kinds.md").read_text()


def test_contact_gaps_are_bounded_by_the_files_J(compare_run, tmp_path):
    """The mesh is at least as close to a contact as the cloud J was computed on, so per grasp
    1/2 sum_k gap_k^2 <= J (a wrong pose or frame breaks it); one gap per contact of the config."""
    from g4g_torch.data.schema import chunk_files, read_grasps

    _, out = compare_run
    G = _module("contact_gaps")
    assert G.main(["--run", str(out), "--variants", "player1", "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "contact_gaps.json").read_text())
    J = {int(g): float(j) for f in chunk_files(out / "runs" / "barrett" / "player1" / "seed_0")
         for d in [read_grasps(f)] for g, j in zip(d["grasp_index"], d["J"])}
    rows = rep["grasps"]
    assert len(rows) == 2 and all(len(r["gaps_m"]) == len(r["contacts"]) > 0 for r in rows)
    for r in rows:
        assert min(r["gaps_m"]) >= 0
        assert 0.5 * sum(g * g for g in r["gaps_m"]) <= J[r["grasp"]] * (1 + 1e-3) + 1e-9
    s, = rep["results"]
    assert s["grasps"] == 2 and len(s["touching"]) == len(rows[0]["contacts"])
    assert "contact_gaps.py" in (tmp_path / "contact_gaps.md").read_text()


def test_failure_kinds_classify_takes_the_first_kind_that_applies():
    from types import SimpleNamespace as NS

    from g4g_torch.sim.evaluate import SimConfig

    K = _module("failure_kinds")
    cfg = SimConfig()
    rep = NS(success=False, finite=True, penetration=0.01, disp_dro=0.05, disp_max=0.05)
    assert K.classify(NS(**{**vars(rep), "success": True}), [], "dro", cfg) == "held"
    assert K.classify(NS(**{**vars(rep), "finite": False}), ["a", "b"], "dro", cfg) == "unstable"
    assert K.classify(rep, ["a", "b"], "strict", cfg) == "penetration"
    assert K.classify(rep, [], "dro", cfg) == "no_contact"
    assert K.classify(rep, ["palm"], "dro", cfg) == "one_side"
    assert K.classify(rep, ["a", "b"], "dro", cfg) == "slips"
    assert K.classify(NS(**{**vars(rep), "penetration": 0.0, "disp_max": 0.01}), ["a", "b"], "strict",
                      cfg) == "rotates"


def test_paired_interval_pairs_the_solves():
    """A variant that is the baseline shifted by 0.25 in every solve differs by exactly 0.25 in
    every paired draw; solves the baseline lacks are left out; a noisy difference brackets."""
    C = _module("common")
    rng = np.random.default_rng(0)
    base = {(0, f"o{i}", 0): rng.uniform(0, 1, 4) for i in range(6)}
    other = {k: v + 0.25 for k, v in base.items()}
    other[(1, "extra", 0)] = np.array([100.0])
    for stat in (np.mean, np.median):
        d, lo, hi, n = C.paired_interval(base, other, stat, draws=300)
        assert n == 6 and d == pytest.approx(0.25) and (lo, hi) == pytest.approx((0.25, 0.25))
    noisy = {k: v + rng.normal(0, 0.3, v.shape) for k, v in base.items()}
    d, lo, hi, _ = C.paired_interval(base, noisy, np.mean, draws=300)
    assert lo < d < hi
    assert C.paired_interval(base, {(9, "x", 0): np.ones(2)})[3] == 0


def test_srwp_counts_ties_for_every_tied_variant():
    C = _module("compare")
    stats = {"a": {"per_object": {"o1": {"success_dro": 0.5}, "o2": {"success_dro": 1.0}, "o3": {"success_dro": 0.0}}},
             "b": {"per_object": {"o1": {"success_dro": 0.5}, "o2": {"success_dro": 0.0}, "o3": {"success_dro": 0.5}}}}
    w = C.srwp(stats, "dro")
    assert w["a"] == pytest.approx({"srwp": 2 / 3, "srwp_sole": 1 / 3})
    assert w["b"] == pytest.approx({"srwp": 2 / 3, "srwp_sole": 1 / 3})


def test_cmap_lists_resolve_to_the_split(reference_dir):
    """The CMapDataset's folder, train.txt and validate.txt as --objects: 58, 48 and 10 objects,
    named as in split.csv."""
    import csv

    from g4g_torch.data.generate import resolve_objects

    root = reference_dir / "objects" / "cmap"
    if not (root / "split.csv").is_file():
        pytest.skip(f"no CMapDataset split.csv under the reference folder ({root.name})")
    split = {r["name"]: r["split"] for r in csv.DictReader(open(root / "split.csv"))}
    assert len(resolve_objects(str(root))[0]) == 58
    for name, n in (("train", 48), ("validate", 10)):
        specs, _ = resolve_objects(str(root / f"{name}.txt"))
        assert len(specs) == n and all(split[s.id] == name for s in specs)


@pytest.mark.slow
def test_compare_game_against_player1(tmp_path):
    """The game (2 rounds) against Player1 from the same starts, scored by the certificate."""
    C = _module("compare")
    out = tmp_path / "game"
    assert C.main(["--out", str(out), "--hands", "barrett", "--objects", "cube_small", "--grasps", "2",
                   "--no-sim", "--certify-starts", "2", "--draws", "100", *SMALL]) == 0
    rep = json.loads((out / "compare.json").read_text())
    res = rep["results"]["barrett"]
    assert rep["baseline"] == "player1" and list(res) == ["player1", "game"]
    assert sum(res["game"]["status_counts"].values()) == 2
    assert set(res["game"]["status_counts"]) <= {"converged", "cycle", "stalled", "max_rounds", "infeasible"}
    assert res["game"]["success_dro"] is None and "srwp_dro" not in res["game"]
    d = res["game"]["vs_baseline"]["certificate_escape_normalised"]
    assert d["paired_solves"] == 1 and d["interval_90"][0] <= d["difference"] <= d["interval_90"][1]
    medians = [res[v]["escape_normalised_median"] for v in ("game", "player1")]
    assert d["difference"] == pytest.approx(medians[0] - medians[1])


@pytest.mark.slow
def test_full_run_intervals_regenerate(tmp_path):
    """experiments/full_run/intervals.py recomputes the committed intervals.json."""
    if subprocess.run(["git", "cat-file", "-e", "15c9398:experiments/results/compare/grasps.csv"], cwd=REPO,
                      capture_output=True).returncode:
        pytest.skip("the repository's history (commit 15c9398) is not available")
    committed = (EXP / "full_run" / "intervals.json").read_text()
    try:
        r = subprocess.run([sys.executable, str(EXP / "full_run" / "intervals.py")], capture_output=True,
                           text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        assert json.loads((EXP / "full_run" / "intervals.json").read_text()) == json.loads(committed)
    finally:
        (EXP / "full_run" / "intervals.json").write_text(committed)


def test_pair_runs_pairs_one_variant_of_two_outputs(compare_run, tmp_path, capsys):
    """pair_runs.py on the same output twice: the same rates, a difference of 0 over every solve;
    a hand that the output lacks is named."""
    _, out = compare_run
    P = _module("pair_runs")
    P.main(["--base", str(out), "--other", str(out), "--hands", "barrett=barrett", "--variant", "player1",
            "--out", str(tmp_path)])
    data = json.loads((tmp_path / "pair_runs.json").read_text())
    (h,) = data["hands"]
    assert h["base"]["grasps"] == h["other"]["grasps"] == len(np.concatenate([c["status"] for c in _chunks(out, "player1")]))
    assert h["base"]["dro"] == h["other"]["dro"]
    assert h["dro_difference"]["points"] == 0.0 and h["dro_difference"]["solves"] >= 1
    with pytest.raises(SystemExit, match="no runs of allegro/player1"):
        P.main(["--base", str(out), "--other", str(out), "--hands", "allegro=barrett", "--out", str(tmp_path),
                "--variant", "player1"])
    with pytest.raises(SystemExit, match="BASE=OTHER"):
        P.main(["--base", str(out), "--other", str(out), "--hands", "barrett", "--out", str(tmp_path)])
