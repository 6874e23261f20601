#!/usr/bin/env python
"""Certify the grasps of a compare run, and split its simulation success by the firm-grasp label.

    python experiments/certify_run.py --run runs/compare --contact-tols 0,0.003 --starts 32

For every grasp file of ``experiments/compare.py``'s run (``grasps/<hand>/<method>/<object>/chunk_c.npz``),
rebuilds the scene (the same clouds, from their seeds), attacks each grasp with a ``--starts``-start
Player 2 at each contact tolerance c (:func:`g4g_torch.solver.certify_escapes`), and joins the escapes
with the run's ``grasps.csv``. Writes into the run folder (or ``--out``):

- ``certificate.csv``: one row per grasp (hand, method, object, grasp, status, success under both
  protocols, and per c the escape |delta|, |delta / eps| and whether it is firm: escape < 1e-3);
- ``certificate_summary.json``: per hand, method and c, the firm fraction and each protocol's
  success among the firm grasps and among the others.

The outputs are written atomically.
"""
import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path
from types import SimpleNamespace

sys.path.insert(0, str(Path(__file__).resolve().parent))
import compare as C  # noqa: E402


def main(argv=None) -> int:
    import numpy as np
    import torch

    from g4g_torch.data.schema import load_scene
    from g4g_torch.solver import certify_escapes

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True, help="a compare.py output folder (with grasps.csv and grasps/)")
    ap.add_argument("--contact-tols", default="0,0.003", help="the certificate's contact tolerances (m)")
    ap.add_argument("--starts", type=int, default=32, help="Player 2's starts per grasp")
    ap.add_argument("--out", default=None, help="output folder (default: --run)")
    ap.add_argument("--hands", default=None, help="only these hands (comma-separated; default: all)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    run = Path(args.run)
    table = run / "grasps.csv"
    if not table.is_file():
        raise SystemExit(f"{table}: not found; --run must be a compare.py output folder")
    try:
        tols = [float(t) for t in args.contact_tols.split(",")]
    except ValueError:
        raise SystemExit(f"--contact-tols: not a list of numbers: {args.contact_tols!r}") from None
    if any(t < 0 for t in tols) or args.starts < 1:
        raise SystemExit("--contact-tols must be >= 0 and --starts >= 1")
    rows = C.read_csv(table)
    need = {"hand", "method", "object", "status", "success_dro", "success_strict", "grasp_file", "grasp_index"}
    if not rows or need - set(rows[0]):
        raise SystemExit(f"{table}: no rows, or missing columns {sorted(need - set(rows[0] if rows else []))}")
    if args.hands:
        hands = set(args.hands.split(","))
        unknown = hands - {r["hand"] for r in rows}
        if unknown:
            raise SystemExit(f"--hands: {sorted(unknown)} not in {table}")
        rows = [r for r in rows if r["hand"] in hands]
    by_file = defaultdict(list)
    for r in rows:
        by_file[r["grasp_file"]].append(r)
    out_rows = []
    for i, (rel, group) in enumerate(sorted(by_file.items())):
        path = run / rel
        if not path.is_file():
            raise SystemExit(f"{path}: grasp file missing (was the run made with --no-save-grasps?)")
        data, hand, obj, clouds = load_scene(path)
        res = SimpleNamespace(root_pos=torch.as_tensor(data["root_pos"], dtype=hand.dtype),
                              root_quat=torch.as_tensor(data["root_quat"], dtype=hand.dtype),
                              joint_angles=torch.as_tensor(data["joint_angles"], dtype=hand.dtype),
                              object_points=clouds)
        certs = [certify_escapes(hand, res, starts=args.starts, contact_tol=t) for t in tols]
        for r in group:
            k = int(r["grasp_index"])
            row = {f: r[f] for f in ("hand", "method", "object", "grasp", "status", "success_dro", "success_strict")}
            for t, (e, en) in zip(tols, certs):
                sfx = f"_c{t * 1e3:g}mm"
                row["escape" + sfx], row["escape_normalised" + sfx] = float(e[k]), float(en[k])
                row["firm" + sfx] = int(float(e[k]) < 1e-3)
            out_rows.append(row)
        print(f"[{i + 1}/{len(by_file)}] {rel}", file=sys.stderr, flush=True)
    out = Path(args.out) if args.out else run
    C.atomic_write_text(out / "certificate.csv", C.csv_text(out_rows, list(out_rows[0])))
    summary = defaultdict(dict)
    for hm in sorted({(r["hand"], r["method"]) for r in out_rows}):
        sel = [r for r in out_rows if (r["hand"], r["method"]) == hm]
        for t in tols:
            sfx = f"_c{t * 1e3:g}mm"
            firm = [r for r in sel if r["firm" + sfx]]
            rest = [r for r in sel if not r["firm" + sfx]]

            def rate(group, key):
                return None if not group else float(np.mean([float(r[key]) for r in group]))

            summary[f"{hm[0]}/{hm[1]}"][f"c{t * 1e3:g}mm"] = {
                "contact_tol_m": t, "n": len(sel), "firm_fraction": len(firm) / len(sel),
                "escape_normalised_median": float(np.median([r["escape_normalised" + sfx] for r in sel])),
                "success_dro_firm": rate(firm, "success_dro"), "success_dro_others": rate(rest, "success_dro"),
                "success_strict_firm": rate(firm, "success_strict"),
                "success_strict_others": rate(rest, "success_strict")}
    C.atomic_write_text(out / "certificate_summary.json",
                        json.dumps({"run": run.name, "starts": args.starts, "contact_tols": tols,
                                    "results": summary}, indent=2))
    print("| hand / method | c (mm) | firm | median |δ/ε| | dro firm / others | strict firm / others |")
    print("| --- | --- | --- | --- | --- | --- |")
    pct = lambda x: "–" if x is None else f"{100 * x:.0f}"  # noqa: E731
    for hm, d in summary.items():
        for v in d.values():
            print(f"| {hm} | {v['contact_tol_m'] * 1e3:g} | {100 * v['firm_fraction']:.0f} % | "
                  f"{v['escape_normalised_median']:.3f} | {pct(v['success_dro_firm'])} / {pct(v['success_dro_others'])} | "
                  f"{pct(v['success_strict_firm'])} / {pct(v['success_strict_others'])} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
