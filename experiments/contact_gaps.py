#!/usr/bin/env python
"""Do the grasps' contacts touch the object? Per contact point of the hand config, the gap
between its contact sphere and the object's real surface at the planned grasp.

For every selected grasp of ``experiments/compare.py``'s runs (``--run DIR``; ``--hands``,
``--variants``, ``--grasps N`` select as in failure_kinds.py), the point set is posed at the
grasp (the file's qpos, in the object's frame) and each contact point c_k, of radius r'_k, gets

    gap_k = max(0, dist(c_k, object mesh) - r'_k)

against the mesh itself (not the sampled cloud J was computed on; the mesh is at least as close
as any cloud point, so a contact that J counts as touching has gap 0 here too). The report
(``OUT/contact_gaps.json``, ``OUT/contact_gaps.md``) gives per hand and variant, per contact, the
median gap and the share of grasps where it touches (gap <= ``--touch``), and, where the run
was simulated, the same medians over the grasps held ('dro') and those that failed.

    python experiments/contact_gaps.py --run runs/compare --hands leap --out runs/gaps
"""
from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402


def contact_names(hand_cfg):
    """A label per contact point: its frame (with a counter where a frame has several)."""
    seen = defaultdict(int)
    out = []
    for c in hand_cfg.contacts:
        seen[c.frame] += 1
        out.append(c.frame if seen[c.frame] == 1 else f"{c.frame}#{seen[c.frame]}")
    return out


def gaps_of_file(path, cache):
    """(data, contact labels, gaps (N, K') in metres) of one grasp file."""
    import torch
    import trimesh

    from g4g_torch.data.evaluate import load_eval_inputs
    from g4g_torch.hand.model import HandModel
    from g4g_torch.util.se3 import quaternion_to_matrix_np

    data, hand_cfg, obj, qpos = load_eval_inputs(path, cache)
    key = ("model", id(hand_cfg))
    if key not in cache:
        cache[key] = HandModel(hand_cfg, dtype=torch.float64)
    hand = cache[key]
    q = torch.as_tensor(qpos, dtype=torch.float64)
    R = torch.as_tensor(quaternion_to_matrix_np(qpos[:, 3:7]), dtype=torch.float64)
    with torch.no_grad():
        ps = hand(q[:, :3], R, q[:, 7:])
    c = ps.contacts.numpy()
    r = ps.contact_radii.numpy().reshape(-1)
    _, dist, _ = trimesh.proximity.closest_point(obj.mesh, c.reshape(-1, 3))
    gaps = np.maximum(dist.reshape(c.shape[:2]) - r[None, :], 0.0)
    return data, contact_names(hand_cfg), gaps


def analyse(runs, grasps):
    from g4g_torch.data.schema import chunk_files

    out, cache = [], {}
    for hand, variant, seed, d in runs:
        for f in chunk_files(d):
            data, names, gaps = gaps_of_file(f, cache)
            for i in range(gaps.shape[0]):
                g = int(data["grasp_index"][i])
                if grasps is not None and g >= grasps:
                    continue
                row = {"hand": hand, "variant": variant, "seed": seed, "object": str(data["object_id"]),
                       "grasp": g, "status": str(data["status"][i]), "contacts": names,
                       "gaps_m": [float(x) for x in gaps[i]]}
                if bool(data["sim_labelled"]):
                    row["success_dro"] = bool(data["sim_success_dro"][i])
                    row["success_strict"] = bool(data["sim_success_strict"][i])
                out.append(row)
    return out


def summarise(rows, touch):
    groups = defaultdict(list)
    for r in rows:
        groups[r["hand"], r["variant"]].append(r)
    out = []
    for (hand, variant), g in sorted(groups.items()):
        names = g[0]["contacts"]
        G = np.array([r["gaps_m"] for r in g])
        st = {"hand": hand, "variant": variant, "grasps": len(g), "contacts": names,
              "gap_mm_median": (1e3 * np.median(G, 0)).tolist(),
              "touching": (G <= touch).mean(0).tolist(),
              "all_touching": float((G <= touch).all(1).mean())}
        if "success_dro" in g[0]:
            for label, want in (("held", True), ("failed", False)):
                sel = np.array([r["success_dro"] == want for r in g])
                st[f"gap_mm_median_{label}"] = (1e3 * np.median(G[sel], 0)).tolist() if sel.any() else None
                st[f"grasps_{label}"] = int(sel.sum())
        out.append(st)
    return out


def markdown(prov, touch, results):
    lines = ["# contact_gaps.py", "", C.provenance_md(prov), "",
             f"Per contact point: the median gap (mm) between its contact sphere and the object's mesh at "
             f"the planned grasp, and the share of grasps where it touches (gap <= "
             f"{1e3 * touch:g} mm); 'all' is the share where every contact touches. Where the run was "
             "simulated, the medians over the grasps held ('dro') and failed follow.", ""]
    for s in results:
        lines += [f"## {s['hand']}, {s['variant']} ({s['grasps']} grasps, all touching: "
                  f"{100 * s['all_touching']:.0f} %)", "",
                  "| contact | gap, mm | touching | gap held, mm | gap failed, mm |", "| --- | --- | --- | --- | --- |"]
        for k, n in enumerate(s["contacts"]):
            def f(key):
                v = s.get(key)
                return "-" if v is None else f"{v[k]:.2f}"
            lines.append(f"| {n} | {s['gap_mm_median'][k]:.2f} | {100 * s['touching'][k]:.0f} % | "
                         f"{f('gap_mm_median_held')} | {f('gap_mm_median_failed')} |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    C.add_run_arguments(ap, protocol=False)
    ap.add_argument("--touch", type=float, default=5e-4, metavar="M",
                    help="a contact touches when its gap is at most this (m)")
    ap.add_argument("--out", default=None, help="output folder (default: --run)")
    args = ap.parse_args(argv)
    if (args.grasps is not None and args.grasps < 1) or not args.touch >= 0:
        ap.error("--grasps must be >= 1 and --touch >= 0")
    run = Path(args.run)
    runs = C.select_runs(run, args.hands, args.variants)
    prov = C.provenance("contact_gaps.py", argv)
    rows = analyse(runs, args.grasps)
    results = summarise(rows, args.touch)
    C.write_report(Path(args.out or run), "contact_gaps",
                   {"provenance": prov, "touch_m": args.touch, "results": results, "grasps": rows},
                   markdown(prov, args.touch, results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
