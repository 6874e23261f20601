"""The game's inner solvers side by side: seconds per grasp and the answers' quality per hand.

Each (hand, batch) runs both inner solvers in the same process, alternately, on the same
objects and seeds, after a warm-up:

    python tools/bench_engine.py --robots barrett,allegro,shadow,leap --batches 1,64 --json

Reported per row: robot, inner solver, method, batch, seconds per grasp (wall, one thread),
status counts, mean J, largest nominal penetration (m), and the rounds of the game.
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except Exception:  # noqa: BLE001 - not a checkout
        return "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="barrett,allegro,shadow,leap")
    ap.add_argument("--batches", default="1,64")
    ap.add_argument("--objects", default="cube_small", help="comma-separated built-in objects or mesh files")
    ap.add_argument("--method", default="game", choices=["game", "player1"])
    ap.add_argument("--inner", default="batched,torch", help="inner solvers to compare")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    import torch

    from g4g_torch.objects import load_object
    from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg

    try:
        batches = [int(b) for b in a.batches.split(",")]
        if min(batches) < 1:
            raise ValueError
    except ValueError:
        sys.stderr.write(f"bench_engine: --batches {a.batches!r}: expected positive integers, e.g. 1,64\n")
        return 2
    torch.set_num_threads(1)
    objs = [load_object(o) for o in a.objects.split(",")]
    rows = []
    for robot in a.robots.split(","):
        solvers = {i: GraspSolver(robot, GraspSolverCfg(method=a.method, al=ALCfg(inner_solver=i)))
                   for i in a.inner.split(",")}
        for s in solvers.values():
            s.solve(objs[0], num_grasps=2, seed=999)  # warm-up
        for B in batches:
            for inner, s in solvers.items():
                t = 0.0
                status, J, pen, rounds = {}, [], [], []
                for obj in objs:
                    t0 = time.perf_counter()
                    r = s.solve(obj, num_grasps=B, seed=a.seed)
                    t += time.perf_counter() - t0
                    for k, v in r.status_counts().items():
                        status[k] = status.get(k, 0) + v
                    J += r.J.tolist()
                    pen += r.violation["nominal"].tolist()
                    rounds += r.rounds.tolist()
                n = B * len(objs)
                row = {"robot": robot, "inner": inner, "method": a.method, "batch": B, "grasps": n,
                       "seconds_per_grasp": t / n, "status_counts": status, "mean_J": sum(J) / n,
                       "max_penetration_m": max(pen), "mean_rounds": sum(rounds) / n}
                rows.append(row)
                sys.stderr.write(f"{robot:8s} {inner:8s} batch {B:4d}: {row['seconds_per_grasp']:.3f} s/grasp "
                                 f"{status} J {row['mean_J']:.2e} pen {row['max_penetration_m']:.1e}\n")
    out = {"command": " ".join(sys.argv), "commit": _commit(), "processor": platform.processor() or platform.machine(),
           "date": time.strftime("%Y-%m-%d", time.gmtime()), "torch": torch.__version__, "rows": rows}
    if a.json:
        print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
