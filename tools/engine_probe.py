"""Two probes of the game's engine, for the figures in experiments/engine/README.md.

    python tools/engine_probe.py profile --robot barrett --method game --batch 16 --inner batched
    python tools/engine_probe.py dependence --robot barrett --method game

``profile``: one solve (after a warm-up) under cProfile; prints the sequential evaluations of
L_rho (the inner solver's calls of the objective), the seconds inside them, and the rest of the
inner solver's time per evaluation (its bookkeeping). ``dependence``: grasp 5 of seed 7 alone,
in a batch of 8, and in a batch of 64 with two other objects (float64, both inner solvers),
and prints the largest difference of its qpos; run it under ``ATEN_CPU_CAPABILITY=default`` to
see the bitwise case.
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
    a = ap.parse_args(argv)
    if a.probe == "profile" and a.batch < 1:
        sys.stderr.write(f"engine_probe: --batch must be >= 1, got {a.batch}\n")
        return 2
    import torch

    torch.set_num_threads(1)
    print(json.dumps(_profile(a) if a.probe == "profile" else _dependence(a), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
