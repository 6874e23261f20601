"""Two probes of the game's engine, for the figures in experiments/engine/README.md.

    python tools/engine_probe.py profile --robot barrett --method game --batch 16 --inner batched
    python tools/engine_probe.py dependence --robot barrett --method game
    python tools/engine_probe.py latency --robot barrett --seeds 0,1,2,3

``profile``: one solve (after a warm-up) under cProfile; prints the sequential evaluations of
L_rho (the inner solver's calls of the objective), the seconds inside them, and the rest of the
inner solver's time per evaluation (its bookkeeping). ``dependence``: grasp 5 of seed 7 alone,
in a batch of 8, and in a batch of 64 with two other objects (float64, both inner solvers),
and prints the largest difference of its qpos; run it under ``ATEN_CPU_CAPABILITY=default`` to
see the bitwise case. ``latency``: one grasp at a time (batch 1, after a warm-up), per seed
the wall time and, per player, the augmented-Lagrangian solves, their outer steps, the
evaluations of L_rho and the seconds inside them.
"""
from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import sys


def _profile(a) -> dict:
    from g4g_torch.objects import load_object
    from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg

    obj = load_object(a.object)
    s = GraspSolver(a.robot, GraspSolverCfg(method=a.method, al=ALCfg(inner_solver=a.inner)))
    s.solve(obj, num_grasps=2, seed=999)
    pr = cProfile.Profile()
    pr.enable()
    r = s.solve(obj, num_grasps=a.batch, seed=a.seed)
    pr.disable()
    stats = pstats.Stats(pr).stats  # (file, line, name) -> (cc, nc, tt, ct, callers)

    def cum(pred):
        rows = [v for k, v in stats.items() if pred(k)]
        return sum(v[1] for v in rows), sum(v[3] for v in rows)

    n_eval, t_eval = cum(lambda k: k[0].endswith("game/al.py") and k[2] == "lagrangian")
    if a.inner == "torch":
        _, t_inner = cum(lambda k: k[0].endswith("torch/optim/lbfgs.py") and k[2] == "step")
        _, t_back = cum(lambda k: k[0].endswith("torch/_tensor.py") and k[2] == "backward")
        t_eval += t_back
    else:
        _, t_inner = cum(lambda k: k[0].endswith("optim/lbfgs.py") and k[2] == "batched_lbfgs")
        _, t_grad = cum(lambda k: k[0].endswith("optim/lbfgs.py") and k[2] == "_eval")
        t_eval = t_grad
    return {"robot": a.robot, "method": a.method, "inner": a.inner, "batch": a.batch, "seconds": r.seconds,
            "evaluations": n_eval, "ms_per_evaluation": 1e3 * t_eval / max(n_eval, 1),
            "bookkeeping_ms_per_evaluation": 1e3 * (t_inner - t_eval) / max(n_eval, 1)}


def _dependence(a) -> dict:
    from g4g_torch.objects import load_object
    from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg

    cube, can, mug = load_object("cube_small"), load_object("cylinder_can"), load_object("mug")
    out = {"robot": a.robot, "method": a.method}
    for inner in ("torch", "batched"):
        s = GraspSolver(a.robot, GraspSolverCfg(method=a.method, dtype="float64", al=ALCfg(inner_solver=inner)))
        alone = s.solve(cube, num_grasps=1, seed=7, first_index=5).qpos[0]
        eight = s.solve(cube, num_grasps=8, seed=7).qpos[5]
        mixed = s.solve_units([(can, 1, 0, 28), (cube, 7, 0, 8), (mug, 2, 0, 28)])[1].qpos[5]
        out[inner] = {"alone_vs_8": float((alone - eight).abs().max()),
                      "alone_vs_64_mixed": float((alone - mixed).abs().max())}
    return out


def _latency(a) -> dict:
    import time

    from g4g_torch.game import players
    from g4g_torch.objects import load_object
    from g4g_torch.solver import GraspSolver, GraspSolverCfg

    obj = load_object(a.object)
    s = GraspSolver(a.robot, GraspSolverCfg(method=a.method))
    s.solve(obj, num_grasps=1, seed=999)  # warm-up
    calls = []
    orig = players.augmented_lagrangian

    def counted(fn, omega0, settings, *args, **kw):
        t0 = time.perf_counter()
        r = orig(fn, omega0, settings, *args, **kw)
        calls.append((who[0], int(r.outer_steps.max()), int(r.fevals), time.perf_counter() - t0))
        return r

    who = [None]

    def tagged(cls, name):
        orig_solve = cls.solve

        def wrapper(self, *args, **kw):
            outer, who[0] = who[0], who[0] or name
            try:
                return orig_solve(self, *args, **kw)
            finally:
                who[0] = outer
        return wrapper

    p1_solve, p2_solve = players.Player1.solve, players.Player2.solve
    players.augmented_lagrangian = counted
    players.Player1.solve, players.Player2.solve = tagged(players.Player1, "Player1"), tagged(players.Player2, "Player2")
    rows = []
    try:
        for seed in a.seeds:
            calls.clear()
            t0 = time.perf_counter()
            r = s.solve(obj, num_grasps=1, seed=seed)
            row = {"seed": seed, "seconds": time.perf_counter() - t0, "status": r.status[0]}
            for pl in ("Player1", "Player2"):
                mine = [c for c in calls if c[0] == pl]
                row[pl] = {"solves": len(mine), "outer_steps": sum(c[1] for c in mine),
                           "evaluations": sum(c[2] for c in mine), "seconds": sum(c[3] for c in mine)}
            rows.append(row)
    finally:
        players.augmented_lagrangian = orig
        players.Player1.solve, players.Player2.solve = p1_solve, p2_solve
    secs = sorted(x["seconds"] for x in rows)
    return {"robot": a.robot, "method": a.method, "object": a.object, "batch": 1, "rows": rows,
            "median_seconds": secs[len(secs) // 2]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="probe", required=True)
    p = sub.add_parser("profile")
    p.add_argument("--robot", default="barrett")
    p.add_argument("--method", default="game", choices=["game", "player1"])
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--inner", default="batched", choices=["batched", "torch"])
    p.add_argument("--object", default="cube_small")
    p.add_argument("--seed", type=int, default=5)
    d = sub.add_parser("dependence")
    d.add_argument("--robot", default="barrett")
    d.add_argument("--method", default="game", choices=["game", "player1"])
    la = sub.add_parser("latency")
    la.add_argument("--robot", default="barrett")
    la.add_argument("--method", default="game", choices=["game", "player1"])
    la.add_argument("--object", default="cube_small")
    la.add_argument("--seeds", default="0,1,2,3", help="comma-separated seeds, one grasp each")
    a = ap.parse_args(argv)
    if a.probe == "latency":
        raw = a.seeds
        try:
            a.seeds = [int(x) for x in raw.split(",") if x.strip()]
        except ValueError:
            a.seeds = []
        if not a.seeds:
            sys.stderr.write(f"engine_probe: --seeds must be comma-separated integers, got {raw!r}\n")
            return 2
    if a.probe == "profile" and a.batch < 1:
        sys.stderr.write(f"engine_probe: --batch must be >= 1, got {a.batch}\n")
        return 2
    import torch

    torch.set_num_threads(1)
    probe = {"profile": _profile, "dependence": _dependence, "latency": _latency}[a.probe]
    print(json.dumps(probe(a), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
