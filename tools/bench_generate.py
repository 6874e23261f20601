"""Grasps per second of ``generate``: one solve per chunk (per-object batches) against chunks
packed across objects into larger solves (``solve_batch``), in the same process.

    python tools/bench_generate.py --robot barrett --method player1 --grasps-per-object 70 \\
        --batch-size 8 --solve-batches 64,256,1024 --json

Every run writes the same chunks (the batched inner solver makes a grasp independent of its
batch); the report gives, per setting, the wall time, grasps per second and status counts.
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="barrett")
    ap.add_argument("--method", default="player1", choices=["game", "player1"])
    ap.add_argument("--objects", default="builtin")
    ap.add_argument("--grasps-per-object", type=int, default=16)
    ap.add_argument("--batch-size", type=int, default=8, help="grasps per chunk (and per solve, per object)")
    ap.add_argument("--solve-batches", default="64,256", help="comma-separated grasps per packed solve")
    ap.add_argument("--inner", default="batched", choices=["batched", "torch"])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--skip-per-object", action="store_true",
                    help="leave out the per-object baseline (one solve per chunk)")
    a = ap.parse_args(argv)
    try:
        packs = [int(s) for s in a.solve_batches.split(",") if s]
        if any(p < 1 for p in packs):
            raise ValueError
    except ValueError:
        sys.stderr.write(f"bench_generate: --solve-batches {a.solve_batches!r}: expected positive integers\n")
        return 2
    import torch

    from g4g_torch.data.generate import GenerateConfig, generate

    torch.set_num_threads(1)
    rows = []
    for sb in ([] if a.skip_per_object else [None]) + packs:
        with tempfile.TemporaryDirectory() as d:
            cfg = GenerateConfig(robot=a.robot, objects=a.objects, grasps_per_object=a.grasps_per_object,
                                 batch_size=a.batch_size, solve_batch=sb, method=a.method, seed=0,
                                 solver={"al.inner_solver": a.inner})
            t0 = time.perf_counter()
            r = generate(cfg, d, progress=False)
            wall = time.perf_counter() - t0
        row = {"solve_batch": sb or a.batch_size, "packed": sb is not None, "grasps": r.grasps_written,
               "seconds": wall, "grasps_per_second": r.grasps_written / wall, "status_counts": r.status_counts,
               "failed": len(r.failed)}
        rows.append(row)
        sys.stderr.write(f"solve batch {row['solve_batch']:5d} ({'packed' if sb else 'per object'}): "
                         f"{row['grasps_per_second']:.2f} grasps/s over {row['grasps']} grasps\n")
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                check=True).stdout.strip()
    except Exception:  # noqa: BLE001
        commit = "unknown"
    out = {"command": " ".join(sys.argv), "commit": commit, "processor": platform.processor() or platform.machine(),
           "date": time.strftime("%Y-%m-%d", time.gmtime()), "robot": a.robot, "method": a.method,
           "inner_solver": a.inner, "rows": rows}
    if a.json:
        print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
