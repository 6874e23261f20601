#!/usr/bin/env python
"""Forward kinematics of the point set: FusedFK (the default) against pytorch-kinematics' evaluator.

Times ``HandModel.forward`` (joint angles and base pose -> spheres, foci and contact points)
without a graph, and forward plus backward, per hand and batch size, in one torch thread:

    python tools/bench_fk.py [--robots barrett,shadow] [--batches 4,32,128] [--repeats 100] [--json]
"""
import argparse
import json
import sys

from _timing import mean_seconds, parse_batches


def main(argv=None) -> int:
    import torch

    from g4g_torch.hand.model import HandModel
    from g4g_torch.hand.registry import list_robots

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", default="barrett,allegro,shadow,leap")
    ap.add_argument("--batches", default="4,32,128")
    ap.add_argument("--repeats", type=int, default=100)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    robots = [r for r in args.robots.split(",") if r]
    unknown = [r for r in robots if r not in list_robots()]
    if unknown:
        print(f"bench_fk: unknown robot(s) {unknown}; shipped: {list_robots()}", file=sys.stderr)
        return 2
    batches = parse_batches(args.batches)
    if batches is None or args.repeats < 1:
        print(f"bench_fk: --batches must be integers >= 1 and --repeats >= 1, got --batches "
              f"{args.batches!r} --repeats {args.repeats}", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    rows = []
    for name in robots:
        hands = {fk: HandModel.from_name(name, dtype=torch.float64, fk=fk) for fk in ("pk", "fused")}
        ref = hands["pk"]
        for B in batches:
            g = torch.Generator().manual_seed(0)
            q = (ref.lower + (ref.upper - ref.lower) * torch.rand(B, ref.dof, generator=g, dtype=torch.float64))
            trans = 0.1 * torch.randn(B, 3, generator=g, dtype=torch.float64)
            quat = torch.randn(B, 4, generator=g, dtype=torch.float64)
            row = {"robot": name, "batch": B}
            for fk, hand in hands.items():
                def fwd():
                    with torch.no_grad():
                        hand(trans, quat, q)

                def fwd_bwd():
                    x = [t.clone().requires_grad_(True) for t in (trans, quat, q)]
                    ps = hand(*x)
                    (ps.spheres.sum() + ps.foci.sum() + ps.contacts.sum()).backward()

                row[f"{fk}_forward_ms"] = 1e3 * mean_seconds(fwd, args.repeats)
                row[f"{fk}_forward_backward_ms"] = 1e3 * mean_seconds(fwd_bwd, args.repeats)
            rows.append(row)
            if not args.json:
                print(f"{name:8s} batch {B:4d}: forward pk {row['pk_forward_ms']:.2f} ms, fused "
                      f"{row['fused_forward_ms']:.2f} ms; forward+backward pk {row['pk_forward_backward_ms']:.2f} ms, "
                      f"fused {row['fused_forward_backward_ms']:.2f} ms", flush=True)
    if args.json:
        print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
