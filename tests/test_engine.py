"""The game's engine: the batched per-sample inner solver against the torch.optim.LBFGS
reference, and grasps that do not depend on their batch."""
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import torch

from g4g_torch.objects import load_object
from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg

REPO = Path(__file__).resolve().parents[1]


def test_batched_is_the_default_and_torch_is_selectable():
    cfg = GraspSolverCfg()
    assert cfg.al.inner_solver == "batched"
    assert cfg.p1_settings().inner == "batched" and cfg.p2_settings().inner == "batched"
    b = GraspSolverCfg(al=ALCfg(inner_solver="torch"))
    assert b.p1_settings().inner == "torch" and b.p2_settings().inner == "torch"
    with pytest.raises(ValueError, match="al.inner_solver.*'newton'"):
        GraspSolver("barrett", GraspSolverCfg(al=ALCfg(inner_solver="newton")))


def _players(inner):
    s = GraspSolver("barrett", GraspSolverCfg(method="player1", dtype="float64", al=ALCfg(inner_solver=inner)))
    return s, s.prepare(load_object("cube_small"), 1, 3)


def test_player2_reaches_the_same_optimum_with_both_inner_solvers():
    """Player 2 against one fixed grasp, batch 1: the same escape (a corner of the eps box)."""
    ref, (points, centre, state, omega0) = _players("torch")
    grasp = ref.player1.solve(state, omega0, points, centre, None).omega
    out = {}
    for inner in ("batched", "torch"):
        s, _ = _players(inner)
        ps = s.hand(*state.pose(grasp))
        out[inner] = s.player2.solve(s.hand, ps, points, centre)
    a, b = out["batched"], out["torch"]
    assert bool(a.feasible[0]) and bool(b.feasible[0])
    assert torch.allclose(a.delta, b.delta, atol=1e-5), (a.delta, b.delta)
    assert abs(float(a.normalised[0]) - float(b.normalised[0])) < 1e-3


def test_player1_reaches_the_same_optimal_value_with_both_inner_solvers():
    """Player 1 at batch 1 from the same start: J's minimum is 0 on a whole region (every
    contact within its radius), so the optimum is a value, not a point: both solvers reach it
    with the constraints met (J measured 9e-7 with the batched solver, 1.7e-5 with torch's)."""
    out = {}
    for inner in ("batched", "torch"):
        s, (points, centre, state, omega0) = _players(inner)
        r = s.player1.solve(state, omega0, points, centre, None)
        out[inner] = r
    for r in out.values():
        assert float(r.f[0]) < 5e-5 and float(r.violation[0]) < 1e-4


_INDEPENDENCE = textwrap.dedent("""
    import json, sys
    from g4g_torch.objects import load_object
    from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg, IBRCfg
    method, mixed = sys.argv[1], int(sys.argv[2])
    s = GraspSolver("barrett", GraspSolverCfg(method=method, dtype="float64", ibr=IBRCfg(T=2),
                                              al=ALCfg(inner_solver="batched")))
    cube, can, mug = load_object("cube_small"), load_object("cylinder_can"), load_object("mug")
    alone = s.solve(cube, num_grasps=1, seed=7, first_index=5).qpos[0]
    eight = s.solve(cube, num_grasps=8, seed=7).qpos[5]
    rest = mixed - 8
    many = s.solve_units([(can, 1, 0, rest // 2), (cube, 7, 0, 8), (mug, 2, 0, rest - rest // 2)])[1].qpos[5]
    print(json.dumps({"eight": float((alone - eight).abs().max()), "mixed": float((alone - many).abs().max())}))
""")


def _independence(method, mixed):
    env = dict(os.environ, ATEN_CPU_CAPABILITY="default")  # scalar-exact elementwise kernels
    r = subprocess.run([sys.executable, "-c", _INDEPENDENCE, method, str(mixed)], capture_output=True, text=True,
                       env=env, cwd=str(REPO), timeout=1200)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_a_player1_grasp_does_not_depend_on_its_batch():
    """With the batched inner solver, grasp 5 of a seed alone, in a batch of 8, and in a batch
    of 24 with two other objects: bitwise the same (float64, CPU, ATEN_CPU_CAPABILITY=default)."""
    assert _independence("player1", 24) == {"eight": 0.0, "mixed": 0.0}


@pytest.mark.slow
def test_a_game_grasp_does_not_depend_on_its_batch():
    """As above for the game, in a batch of 64 that holds two other objects."""
    assert _independence("game", 64) == {"eight": 0.0, "mixed": 0.0}


_STREAM = textwrap.dedent("""
    import json, sys
    import torch
    from g4g_torch.objects import load_object
    from g4g_torch.solver import GraspSolver, GraspSolverCfg
    s = GraspSolver("barrett", GraspSolverCfg(dtype="float64", num_points=128).replace(**{
        "ibr.T": 3, "al.inner_solver": "batched", "al.inner_iters": 10, "p1.W": 6, "p2.W": 6, "p2.starts": 4}))
    cube, can, mug = load_object("cube_small"), load_object("cylinder_can"), load_object("mug")
    units = [(cube, 7, 2, 3), (can, 1, 0, 2), (mug, 2, 0, 4)]
    got, order, active = {}, [], []
    s.solve_stream(iter(units), 3, lambda i, r: (got.__setitem__(i, r), order.append(i)),
                   on_round=lambda t, st: active.append(st["active"]))
    diff = 0.0
    for i, (obj, seed, first, num) in enumerate(units):
        alone = s.solve(obj, num_grasps=num, seed=seed, first_index=first)
        diff = max(diff, float((alone.qpos - got[i].qpos).abs().max()))
        assert alone.status == got[i].status and torch.equal(alone.rounds, got[i].rounds)
    print(json.dumps({"diff": diff, "units": sorted(order), "max_active": max(active),
                      "steps": len(active), "game_rounds": sum(int(r.rounds.sum()) for r in got.values())}))
""")


def test_a_streamed_game_is_the_game_of_its_unit_alone():
    """Continuous batching: nine grasps of three objects on three slots, each freed slot taking
    the next grasp; every grasp is bitwise the one of its unit solved alone (float64, CPU,
    ATEN_CPU_CAPABILITY=default), and the slots stayed full (fewer steps than game rounds)."""
    env = dict(os.environ, ATEN_CPU_CAPABILITY="default")
    r = subprocess.run([sys.executable, "-c", _STREAM], capture_output=True, text=True, env=env,
                       cwd=str(REPO), timeout=1200)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["diff"] == 0.0 and out["units"] == [0, 1, 2] and out["max_active"] == 3
    assert out["steps"] < out["game_rounds"] / 2


_GENERATE = textwrap.dedent("""
    import json, sys
    import numpy as np
    from g4g_torch.data.generate import GenerateConfig, generate
    from g4g_torch.data.schema import chunk_files, read_chunk
    out = {}
    for bs in (1, 3, 5):
        d = sys.argv[1] + f"/bs{bs}"
        generate(GenerateConfig(robot="barrett", objects="cube_small", grasps_per_object=5, batch_size=bs,
                                method="player1", seed=3, solver={"dtype": "float64", "al.inner_solver": "batched"}), d,
                 progress=False)
        out[bs] = np.concatenate([read_chunk(f)["qpos"] for f in sorted(chunk_files(d),
                                  key=lambda p: int(p.stem.split("_")[1]))])
    print(json.dumps({str(bs): float(np.abs(out[bs] - out[1]).max()) for bs in out}))
""")


def test_generate_output_is_the_same_for_every_batch_size(tmp_path):
    env = dict(os.environ, ATEN_CPU_CAPABILITY="default")
    r = subprocess.run([sys.executable, "-c", _GENERATE, str(tmp_path)], capture_output=True, text=True, env=env,
                       cwd=str(REPO), timeout=1200)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1]) == {"1": 0.0, "3": 0.0, "5": 0.0}


_PACK = textwrap.dedent("""
    import json, sys
    import numpy as np
    from g4g_torch.data.generate import GenerateConfig, generate
    from g4g_torch.data.schema import chunk_files, read_chunk
    out = {}
    for sb in (None, 12):
        d = sys.argv[1] + f"/sb{sb}"
        r = generate(GenerateConfig(robot="barrett", objects="cube_small,cylinder_can,mug", grasps_per_object=4,
                                    batch_size=2, solve_batch=sb, method="player1", seed=3,
                                    solver={"dtype": "float64", "al.inner_solver": "batched"}), d, progress=False)
        assert r.units_written == 6 and not r.failed
        out[str(sb)] = np.concatenate([read_chunk(f)["qpos"] for f in sorted(chunk_files(d))])
    print(json.dumps(float(np.abs(out["None"] - out["12"]).max())))
""")


_STREAM_GENERATE = textwrap.dedent("""
    import json, sys
    import numpy as np
    from g4g_torch.data.generate import GenerateConfig, generate
    from g4g_torch.data.schema import chunk_files, read_chunk
    out = {}
    small = {"dtype": "float64", "al.inner_solver": "batched", "ibr.T": 2, "num_points": 128, "al.inner_iters": 10,
             "p1.W": 6, "p2.W": 6, "p2.starts": 4}
    for sb in (None, 3):
        d = sys.argv[1] + f"/sb{sb}"
        r = generate(GenerateConfig(robot="barrett", objects="cube_small,mug", grasps_per_object=4, batch_size=2,
                                    solve_batch=sb, method="game", seed=3, solver=small), d, progress=False)
        assert r.units_written == 4 and not r.failed
        out[str(sb)] = {f.name: read_chunk(f) for f in chunk_files(d)}
    a, b = out["None"], out["3"]
    assert sorted(a) == sorted(b)
    print(json.dumps(max(float(np.abs(a[k]["qpos"] - b[k]["qpos"]).max()) for k in a)))
""")


def test_generate_streams_game_grasps_across_objects(tmp_path):
    """--solve-batch 3 with the game: four 2-grasp chunks of two objects on three refilled
    slots; every chunk is bitwise the one of one solve per chunk (float64, CPU,
    ATEN_CPU_CAPABILITY=default)."""
    env = dict(os.environ, ATEN_CPU_CAPABILITY="default")
    r = subprocess.run([sys.executable, "-c", _STREAM_GENERATE, str(tmp_path)], capture_output=True, text=True,
                       env=env, cwd=str(REPO), timeout=1200)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1]) == 0.0


def test_generate_packs_units_of_several_objects_into_one_solve(tmp_path):
    """--solve-batch 12: the six 2-grasp chunks of three objects are solved as one batch of 12,
    and the chunks are bitwise those of one solve per chunk (batched inner solver, float64,
    ATEN_CPU_CAPABILITY=default)."""
    env = dict(os.environ, ATEN_CPU_CAPABILITY="default")
    r = subprocess.run([sys.executable, "-c", _PACK, str(tmp_path)], capture_output=True, text=True, env=env,
                       cwd=str(REPO), timeout=1200)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1]) == 0.0
