#!/usr/bin/env python
"""How strong is Player 2 for a given number of start twists?

Player 1 (the baseline, no game) makes grasps of a few built-in objects; Player 2 then attacks
each grasp with 1, 2, 4, ... starts. Writes a CSV (one row per grasp and number of starts) and a
PNG of the median escape found and the time per grasp against the number of starts.

    python experiments/p2_starts.py --robot barrett --out experiments/results/p2_starts
    python experiments/p2_starts.py --quick --out p2_quick   # a small run, for CI
"""
import argparse
import csv
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch


def main(argv=None) -> int:
    from g4g_torch.objects import ObjectModel
    from g4g_torch.game.players import Player2
    from g4g_torch.viz.render import save_figure_atomic
    from g4g_torch.util.se3 import quaternion_to_matrix
    from g4g_torch.solver import GraspSolver, GraspSolverCfg

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="barrett")
    ap.add_argument("--objects", default="cube_small,cylinder_can,mug")
    ap.add_argument("--grasps", type=int, default=8, help="grasps per object")
    ap.add_argument("--starts", default="1,2,4,8,16,32,64")
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--quick", action="store_true", help="2 grasps of one object, starts 1,2,4, 96 points")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    cfg = GraspSolverCfg(method="player1")
    objects, starts, grasps = args.objects.split(","), [int(s) for s in args.starts.split(",")], args.grasps
    if args.quick:
        objects, starts, grasps = objects[:1], [1, 2, 4], 2
        cfg = GraspSolverCfg(method="player1", num_points=96, inner_iters=10, W1=6)
    solver = GraspSolver(args.robot, cfg)
    hand = solver.hand
    results = [solver.solve(ObjectModel.builtin(o), grasps, seed=0) for o in objects]
    rows = []
    for S in starts:
        p2 = Player2(cfg.eps, cfg.p2_settings(), starts=S, seed=12345)
        for o, r in zip(objects, results):
            pts = r.object_points.to(hand.dtype)
            centre = (pts.min(1).values + pts.max(1).values) / 2
            with torch.no_grad():
                ps = hand(r.root_pos.to(hand.dtype), quaternion_to_matrix(r.root_quat.to(hand.dtype)),
                          r.joint_angles.to(hand.dtype))
            t0 = time.perf_counter()
            res = p2.solve(hand, ps, pts, centre)
            dt = (time.perf_counter() - t0) / r.num
            for i in range(r.num):
                rows.append({"robot": hand.name, "object": o, "grasp": i, "starts": S,
                             "escape": float(res.norm[i]), "feasible": bool(res.feasible[i]),
                             "seconds_per_grasp": dt})
        sel = [x["escape"] for x in rows if x["starts"] == S]
        print(f"starts {S:3d}: median escape {np.median(sel):.5f}", file=sys.stderr)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / ".p2_starts.csv.tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, out / "p2_starts.csv")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    med = [np.median([x["escape"] for x in rows if x["starts"] == S]) for S in starts]
    sec = [np.mean([x["seconds_per_grasp"] for x in rows if x["starts"] == S]) for S in starts]
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.5))
    ax[0].semilogx(starts, med, "o-", base=2)
    ax[0].set_xlabel("Player 2 starts")
    ax[0].set_ylabel("median escape |delta|")
    ax[1].semilogx(starts, sec, "o-", base=2)
    ax[1].set_xlabel("Player 2 starts")
    ax[1].set_ylabel("s per grasp")
    fig.suptitle(f"{hand.name}: Player 2 against Player1 grasps ({', '.join(objects)})")
    fig.tight_layout()
    save_figure_atomic(fig, out / "p2_starts.png")
    print(f"wrote {out / 'p2_starts.csv'} and {out / 'p2_starts.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
