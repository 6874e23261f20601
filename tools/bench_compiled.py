#!/usr/bin/env python
"""Player 1's posed hand (g4g_torch.compiled.backbone) eager against torch.compile.

Times one forward and backward pass of the backbone (omega_R -> squash, base rotation, forward
kinematics, J, the links' semi-major axes, and with escapes each escape's arg-min pair) on the
mug at the solver's start poses, per batch size, in one torch thread and the solver's float32:

    python tools/bench_compiled.py [--robot shadow] [--batches 2,8,64] [--escapes 1] [--repeats 100] [--json]

The first compiled call of each kind compiles (reported as compile_s; torch caches the kernels
on disk, so a second run is faster).
"""
import argparse
import json
import sys
import time
import warnings

from _timing import mean_seconds, parse_batches


def main(argv=None) -> int:
    import torch

    from g4g_torch.compiled import Compiled, backbone
    from g4g_torch.objects import load_object
    from g4g_torch.robots_registry import list_robots
    from g4g_torch.solver import GraspSolver, GraspSolverCfg

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="shadow")
    ap.add_argument("--batches", default="2,8,64")
    ap.add_argument("--escapes", type=int, default=1, help="escapes per sample (0: round 1, nothing to block)")
    ap.add_argument("--repeats", type=int, default=100)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.robot not in list_robots():
        print(f"bench_compiled: unknown robot {args.robot!r}; shipped: {list_robots()}", file=sys.stderr)
        return 2
    batches = parse_batches(args.batches)
    if batches is None or args.repeats < 1 or args.escapes < 0:
        print(f"bench_compiled: --batches must be integers >= 1 and --repeats >= 1, --escapes >= 0, got --batches "
              f"{args.batches!r} --repeats {args.repeats}", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    solver = GraspSolver(args.robot, GraspSolverCfg())
    hand, k = solver.hand, solver.cfg.p1_escape_points or 32
    B = max(batches)
    points, _, state, omega0 = solver.prepare(load_object("mug"), B, seed=0)[:4]
    g = torch.Generator().manual_seed(0)
    moved = None
    if args.escapes:
        moved = points[:, None, :k].expand(B, args.escapes, k, 3) + 0.002 * torch.randn(
            B, args.escapes, k, 3, generator=g, dtype=points.dtype)
    comp = Compiled(backbone, f"{hand.name}'s posed hand")
    rows = []
    for b in batches:
        w = omega0[:b].clone().requires_grad_(True)
        a = (state.R0[:b], state.lower[:b], state.upper[:b], points[:b], None if moved is None else moved[:b])

        def step(fn):
            def run():
                w.grad = None
                out = fn(hand, w, *a)
                (out[0].sum() + out[1].sum() + out[2].sum() + out[4].sum()).backward()
            return run

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            step(comp)()
            compile_s = time.perf_counter() - t0
            row = {"robot": hand.name, "batch": b, "escapes": args.escapes, "compile_s": compile_s,
                   "eager_ms": 1e3 * mean_seconds(step(backbone), args.repeats),
                   "compiled_ms": 1e3 * mean_seconds(step(comp), args.repeats), "compile_failed": comp.failed}
        rows.append(row)
        if not args.json:
            print(f"{hand.name:8s} batch {b:4d}: eager {row['eager_ms']:.2f} ms, compiled {row['compiled_ms']:.2f} ms "
                  f"(first call {compile_s:.1f} s)", flush=True)
    if args.json:
        print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
