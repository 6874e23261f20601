#!/usr/bin/env python
"""The game against the Player1 baseline, per hand and object, scored by the certificate.

For each robot and built-in object, makes ``--grasps`` grasps with each method (and any extra
game variants), then attacks every final grasp with a strong Player 2 (``--certify-starts``
start twists) and records its escape |delta| (raw, rad and m mixed as the paper's stop test)
and |delta / eps| (normalised per component, as Player 2's objective). Writes one CSV row per
grasp and prints a table per (robot, variant): status counts, firm fraction (escape < 1e-3),
median escapes, and seconds per grasp.

    python experiments/game_report.py --robots barrett,allegro,shadow,leap --out experiments/results/game
    python experiments/game_report.py --robots barrett --variants "blk4=p1_block_candidates=4,p1_memory=3"
    python experiments/game_report.py --quick --out report_quick   # a small run, for CI
"""
import argparse
import csv
import json
import os
import sys
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import torch

DEFAULT_OBJECTS = "cube_small,cylinder_can,mug,sphere,box_flat,bottle"


def parse_variants(text):
    """'name=k=v,k=v;name2=...' -> {name: {k: v}} (values are Python literals)."""
    import ast

    out = {}
    for part in filter(None, (p.strip() for p in text.split(";"))):
        name, _, kv = part.partition("=")
        if not name or not kv:
            raise SystemExit(f"--variants: expected NAME=KEY=VALUE,..., got {part!r}")
        d = {}
        for item in kv.split(","):
            k, _, v = item.partition("=")
            try:
                d[k.strip()] = ast.literal_eval(v.strip())
            except (ValueError, SyntaxError):
                raise SystemExit(f"--variants: bad value {v!r} for key {k!r}") from None
        out[name] = d
    return out


def main(argv=None) -> int:
    from g4g_torch.objects import BUILTIN_OBJECTS, ObjectModel
    from g4g_torch.solver import GraspSolver, GraspSolverCfg, certify_escapes

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", default="barrett")
    ap.add_argument("--objects", default=DEFAULT_OBJECTS)
    ap.add_argument("--grasps", type=int, default=4, help="grasps per object and method")
    ap.add_argument("--batch", type=int, default=None,
                    help="grasps per solve (default: all of an object's grasps in one); the k-th solve of an "
                         "object uses seed + k")
    ap.add_argument("--methods", default="player1,game", help="player1 and/or game (the defaults)")
    ap.add_argument("--variants", default="", help="extra game variants: 'NAME=KEY=VALUE,...;NAME2=...'")
    ap.add_argument("--certify-starts", type=int, default=32)
    ap.add_argument("--certify-contact-tols", default="0",
                    help="the certificate's contact tolerances c (m), comma-separated: the first gives the "
                         "'escape' columns, each further one its own 'escape_c<mm>' columns and firm fraction")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--quick", action="store_true", help="1 object, 2 grasps, 96 points, short solves")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    try:
        tols = [float(t) for t in args.certify_contact_tols.split(",")]
    except ValueError:
        raise SystemExit(f"--certify-contact-tols: not a list of numbers: {args.certify_contact_tols!r}") from None
    if any(t < 0 for t in tols):
        raise SystemExit(f"--certify-contact-tols: tolerances must be >= 0, got {args.certify_contact_tols!r}")
    suffix = [""] + [f"_c{t * 1e3:g}mm" for t in tols[1:]]
    objects = args.objects.split(",")
    unknown = [o for o in objects if o not in BUILTIN_OBJECTS]
    if unknown:
        raise SystemExit(f"--objects: unknown built-in object(s) {unknown}; see `g4g objects`")
    methods = {m: {"method": m} for m in args.methods.split(",") if m}
    for name, kv in parse_variants(args.variants).items():
        methods[name] = {"method": "game", **kv}
    grasps, extra = args.grasps, {}
    if args.grasps < 1:
        raise SystemExit(f"--grasps must be >= 1, got {args.grasps}")
    if args.batch is not None and args.batch < 1:
        raise SystemExit(f"--batch must be >= 1, got {args.batch}")
    if args.quick:
        objects, grasps = objects[:1], 2
        extra = dict(num_points=96, inner_iters=10, W1=6, W2=6, T=2)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for robot in args.robots.split(","):
        for name, kv in methods.items():
            solver = GraspSolver(robot, GraspSolverCfg(**{**extra, **kv}))
            for o in objects:
                obj = ObjectModel.builtin(o)
                batch = grasps if args.batch is None else min(args.batch, grasps)
                esc_o, esc_n_o, status_o, secs = [], [], [], 0.0
                for k, start in enumerate(range(0, grasps, batch)):
                    r = solver.solve(obj, min(batch, grasps - start), seed=args.seed + k)
                    certs = [certify_escapes(solver.hand, r, starts=args.certify_starts, contact_tol=t)
                             for t in tols]
                    esc_o.append(certs[0][0])
                    esc_n_o.append(certs[0][1])
                    status_o += list(r.status)
                    secs += r.seconds
                    for i in range(r.num):
                        row = {"robot": robot, "variant": name, "object": o, "grasp": start + i,
                               "seed": args.seed + k, "status": r.status[i]}
                        for sfx, (e, en) in zip(suffix, certs):
                            row["escape" + sfx], row["escape_normalised" + sfx] = float(e[i]), float(en[i])
                        rows.append({**row, "J": float(r.J[i]), "penetration_m": float(r.violation["nominal"][i]),
                                     "seconds_per_grasp": r.seconds / r.num})
                print(f"{robot:8s} {name:10s} {o:14s} {secs / grasps:6.2f} s/grasp  escape "
                      f"{np.median(torch.cat(esc_o).numpy()):.4f}  normalised "
                      f"{np.median(torch.cat(esc_n_o).numpy()):.3f}  {dict(Counter(status_o))}",
                      file=sys.stderr, flush=True)
    tmp = out / ".grasps.csv.tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, out / "grasps.csv")
    summary = defaultdict(dict)
    for robot in args.robots.split(","):
        for name in methods:
            sel = [r for r in rows if r["robot"] == robot and r["variant"] == name]
            esc = np.array([r["escape"] for r in sel])
            esc_n = np.array([r["escape_normalised"] for r in sel])
            summary[robot][name] = {
                "n": len(sel), "status_counts": dict(Counter(r["status"] for r in sel)),
                "firm_fraction": float(np.mean(esc < 1e-3)),
                "escape_median": float(np.median(esc)), "escape_normalised_median": float(np.median(esc_n)),
                "seconds_per_grasp": float(np.mean([r["seconds_per_grasp"] for r in sel])),
            }
            for sfx, t in zip(suffix[1:], tols[1:]):
                e = np.array([r["escape" + sfx] for r in sel])
                summary[robot][name]["contact_tol" + sfx] = {
                    "contact_tol_m": t, "firm_fraction": float(np.mean(e < 1e-3)),
                    "escape_median": float(np.median(e)),
                    "escape_normalised_median": float(np.median([r["escape_normalised" + sfx] for r in sel]))}
    tmp = out / ".summary.json.tmp"
    tmp.write_text(json.dumps({"objects": objects, "grasps_per_object": grasps, "batch": args.batch,
                               "certify_starts": args.certify_starts,
                               "certify_contact_tols": tols, "results": summary}, indent=2))
    os.replace(tmp, out / "summary.json")
    print("| robot | variant | n | status counts | firm | escape median | normalised median | s/grasp |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for robot, d in summary.items():
        for name, v in d.items():
            print(f"| {robot} | {name} | {v['n']} | {v['status_counts']} | {v['firm_fraction']:.2f} | "
                  f"{v['escape_median']:.4f} | {v['escape_normalised_median']:.3f} | {v['seconds_per_grasp']:.2f} |")
    for robot, d in summary.items():
        for name, v in d.items():
            for k, c in v.items():
                if k.startswith("contact_tol_"):
                    print(f"{robot} {name} certificate with c = {c['contact_tol_m'] * 1e3:g} mm: firm "
                          f"{c['firm_fraction']:.2f}, escape median {c['escape_median']:.4f}, "
                          f"normalised {c['escape_normalised_median']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
