#!/usr/bin/env python
"""Per-object success of a compare.py run, with the objects that do not fit a hand's span named.

    python experiments/full_run/objects.py --run runs/full58 --objects $G4G_REFERENCE_DIR/objects/cmap \
        --out experiments/full_run/objects.md

A hand's *span* is the widest that its fingertip contact points open: the largest distance between
two of them over its init angles, both ends of every joint range and 2000 random configurations.
An object's *width* is the smallest extent of its oriented bounding box. An object wider than a
hand's span cannot be held between that hand's fingertips, whatever the solver does; it is
marked as such in the table (and counted apart in the summary).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common as C  # noqa: E402


def hand_span(name: str, n: int = 2000, seed: int = 0) -> float:
    """The widest distance between two fingertip contact points of a shipped hand (m)."""
    import torch

    from g4g_torch.hand.checks import random_configurations
    from g4g_torch.hand.model import HandModel

    hand = HandModel.from_name(name)
    h64 = HandModel(hand.config, dtype=torch.float64)
    lo, hi = np.asarray(hand.tree.lower), np.asarray(hand.tree.upper)
    q = np.concatenate([hand.q_init.detach().double().numpy()[None], lo[None], hi[None],
                        random_configurations(hand, n, seed)])
    palm = hand.config.palm.frame if hand.config.palm is not None else None
    tips = [i for i, c in enumerate(hand.config.contacts) if c.frame != palm]
    with torch.no_grad():
        B = q.shape[0]
        ps = h64(torch.zeros(B, 3, dtype=torch.float64), torch.eye(3, dtype=torch.float64).expand(B, 3, 3),
                 torch.as_tensor(q))
        c = ps.contacts[:, tips]
        d = torch.cdist(c, c)
    return float(d.max())


def object_width(source: str) -> float:
    import trimesh

    mesh = trimesh.load(source, force="mesh")
    return float(np.min(mesh.bounding_box_oriented.extents))


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True, help="a compare.py output folder (its compare.json)")
    ap.add_argument("--objects", required=True, help="the run's --objects")
    ap.add_argument("--out", required=True, help="the markdown file to write (a .json beside it)")
    args = ap.parse_args(argv)
    from g4g_torch.data.generate import resolve_objects

    rep = json.loads((Path(args.run) / "compare.json").read_text())
    specs, _ = resolve_objects(args.objects)
    width = {s.id: object_width(s.source) for s in specs}
    hands = sorted(rep["results"])
    span = {h: hand_span(h) for h in hands}
    variants = sorted({v for h in hands for v in rep["results"][h]})
    rows = {}
    for h in hands:
        for v in variants:
            st = rep["results"][h].get(v)
            for o, x in (st or {}).get("per_object", {}).items():
                rows.setdefault(o, {})[(h, v)] = x
    prov = C.provenance("full_run/objects.py", argv)
    lines = ["# Per-object success", "", C.provenance_md(prov), "",
             "Hand spans (the widest two fingertip contacts open): " +
             ", ".join(f"{h} {1000 * span[h]:.0f} mm" for h in hands) + ". An object's width is the smallest "
             "extent of its oriented bounding box; **wide** marks an object wider than the hand's span.", "",
             "Success 'dro' / 'strict' in %, per hand and method (" + ", ".join(variants) + ").", "",
             "| object | width, mm | " + " | ".join(f"{h} {v}" for h in hands for v in variants) + " |",
             "|" + " --- |" * (2 + len(hands) * len(variants))]
    summary = {h: {v: {"fits": [], "wide": []} for v in variants} for h in hands}
    for o in sorted(rows):
        cells = []
        for h in hands:
            wide = width.get(o, 0.0) > span[h]
            for v in variants:
                x = rows[o].get((h, v))
                if x is None:
                    cells.append("")
                    continue
                summary[h][v]["wide" if wide else "fits"].append((x["success_dro"], x["success_strict"]))
                cells.append(f"{100 * x['success_dro']:.0f} / {100 * x['success_strict']:.0f}" + (" **wide**" if wide else ""))
        lines.append(f"| {o} | {1000 * width.get(o, float('nan')):.0f} | " + " | ".join(cells) + " |")
    lines += ["", "Mean over the objects that fit the span, and over those that do not:", "",
              "| hand | method | objects that fit | dro | strict | wide objects | dro | strict |",
              "|" + " --- |" * 8]
    out_json = {"provenance": prov, "span_m": span, "width_m": width, "summary": {}}
    for h in hands:
        for v in variants:
            f, w = summary[h][v]["fits"], summary[h][v]["wide"]

            def m(a, k):
                return f"{100 * np.mean([r[k] for r in a]):.1f} %" if a else "-"
            lines.append(f"| {h} | {v} | {len(f)} | {m(f, 0)} | {m(f, 1)} | {len(w)} | {m(w, 0)} | {m(w, 1)} |")
            out_json["summary"].setdefault(h, {})[v] = {
                "objects_fit": len(f), "objects_wide": len(w),
                "dro_fit": float(np.mean([r[0] for r in f])) if f else None,
                "strict_fit": float(np.mean([r[1] for r in f])) if f else None,
                "dro_wide": float(np.mean([r[0] for r in w])) if w else None,
                "strict_wide": float(np.mean([r[1] for r in w])) if w else None}
    out = Path(args.out)
    C.write_text(out, "\n".join(lines) + "\n")
    C.write_text(out.with_suffix(".json"), json.dumps(out_json, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
