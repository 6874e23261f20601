"""The tools/ scripts run (the experiments/ scripts: tests/test_experiments.py)."""
import subprocess

import pytest
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_compare_reference_tool(reference_dir):
    r = subprocess.run([sys.executable, str(REPO / "tools" / "compare_reference.py"), "allegro",
                        "--reference-dir", str(reference_dir), "--samples", "5"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "ffj0" in r.stdout and "within 1 mm and 0.01 rad" in r.stdout


def test_compare_reference_tool_without_reference(tmp_path):
    r = subprocess.run([sys.executable, str(REPO / "tools" / "compare_reference.py"), "allegro",
                        "--reference-dir", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "not found" in r.stderr


@pytest.mark.slow
def test_profile_game_tool():
    r = subprocess.run([sys.executable, str(REPO / "tools" / "profile_game.py"), "--num", "1", "--rounds", "1",
                        "--top", "3"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "Player 1" in r.stdout and "autograd backward" in r.stdout
    assert "inner solves with > 50 % of the batch running" in r.stdout and "rescues" in r.stdout
    assert "Player 1's first solves: 1 sample-solves" in r.stdout and "by outer steps" in r.stdout
    bad = subprocess.run([sys.executable, str(REPO / "tools" / "profile_game.py"), "--solver", "no_such_field=1"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "no_such_field" in bad.stderr


@pytest.mark.slow
def test_p1_block_failures_tool():
    import json

    small = ["ibr.T=2", "num_points=96", "al.inner_iters=8", "p1.W=6", "p2.W=6"]
    r = subprocess.run([sys.executable, str(REPO / "tools" / "p1_block_failures.py"), "--robot", "barrett",
                        "--object", "cube_small", "--num", "2"] + [a for kv in small for a in ("--solver", kv)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert sum(out["status_counts"].values()) == 2
    assert out["answers"] >= out["block_failed"] >= out["failed_and_penetrating"]
    assert out["block_failed"] >= out["failed_at_a_trailing_contact"] and out["penetrating"] <= out["answers"]


@pytest.mark.slow
def test_bench_fk_tool():
    r = subprocess.run([sys.executable, str(REPO / "tools" / "bench_fk.py"), "--robots", "barrett", "--batches", "2",
                        "--repeats", "2", "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    import json

    rows = json.loads(r.stdout)
    assert rows[0]["robot"] == "barrett" and rows[0]["batch"] == 2
    assert all(rows[0][k] > 0 for k in ("pk_forward_ms", "fused_forward_ms", "fused_forward_backward_ms"))
    bad = subprocess.run([sys.executable, str(REPO / "tools" / "bench_fk.py"), "--robots", "nohand"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "nohand" in bad.stderr


def _tool(name, *args):
    return subprocess.run([sys.executable, str(REPO / "tools" / name), *args], capture_output=True, text=True,
                          timeout=600, cwd=str(REPO))


@pytest.mark.slow
def test_engine_tools():
    """bench_engine, bench_generate and engine_probe run at tiny sizes and report what they measured."""
    import json

    r = _tool("bench_engine.py", "--robots", "barrett", "--batches", "1", "--method", "player1", "--json")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["rows"]
    assert {row["inner"] for row in rows} == {"batched", "torch"} and all(row["seconds_per_grasp"] > 0 for row in rows)
    r = _tool("bench_generate.py", "--objects", "cube_small", "--grasps-per-object", "2", "--batch-size", "1",
              "--solve-batches", "2", "--json")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["rows"]
    assert [row["packed"] for row in rows] == [False, True] and all(row["grasps"] == 2 for row in rows)
    r = _tool("engine_probe.py", "profile", "--method", "player1", "--batch", "1")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["evaluations"] > 0 and d["ms_per_evaluation"] > 0
    assert _tool("engine_probe.py", "profile", "--batch", "0").returncode == 2
    r = _tool("engine_probe.py", "latency", "--method", "player1", "--seeds", "3")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    (row,) = d["rows"]
    assert row["seed"] == 3 and row["Player1"]["evaluations"] > 0 and row["Player2"]["solves"] == 0
    assert _tool("engine_probe.py", "latency", "--seeds", "x").returncode == 2
    assert _tool("bench_engine.py", "--batches", "x").returncode == 2
    assert _tool("bench_generate.py", "--solve-batches", "0").returncode == 2
