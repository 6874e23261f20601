#!/usr/bin/env python
"""Attack the grasps of a compare run with the firm-grasp certificate, at several numbers of
Player 2 starts and contact tolerances.

For every grasp of ``experiments/compare.py``'s runs (``--run DIR``), the scene is rebuilt from
the chunk file (:func:`g4g_torch.data.schema.load_scene`: the clouds redrawn from its seed) and
each grasp is attacked by
:func:`g4g_torch.solver.certify_escapes` with S starts at contact tolerance c, for every S in
``--starts`` and c in ``--contact-tols``. The report (``OUT/certify.json``, ``OUT/certify.md``)
gives per hand, variant, S and c: the median escape |delta| and |delta / eps|, the firm share
(|delta| < 1e-3), the share at the eps box's corner, the seconds per grasp, and, where the run
was simulated, each protocol's success among the firm grasps and among the others.

    # how strong is Player 2 for a number of starts
    python experiments/certify_run.py --run runs/p1 --starts 1,2,4,8,16,32,64
    # the firm label within 3 mm against the simulation
    python experiments/certify_run.py --run runs/validate --starts 32 --contact-tols 0,0.003
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402


def _numbers(text, kind, ap, flag):
    try:
        v = [kind(x) for x in text.split(",") if x.strip()]
    except ValueError:
        ap.error(f"{flag}: not a list of numbers: {text!r}")
    if not v or min(v) < (1 if kind is int else 0):
        ap.error(f"{flag}: {text!r}: " + ("counts >= 1" if kind is int else "tolerances >= 0 (m)"))
    return v


def certify_runs(runs, starts, tols, grasps=None):
    """One row per (grasp, starts, contact tolerance)."""
    import torch

    from g4g_torch.data.schema import chunk_files, load_scene
    from g4g_torch.solver import certify_escapes

    out = []
    for hand, variant, seed, d in runs:
        for f in chunk_files(d):
            data, hand_model, _, clouds = load_scene(f, dtype=torch.float64)
            keep = np.arange(data["qpos"].shape[0]) if grasps is None else np.flatnonzero(data["grasp_index"] < grasps)
            if keep.size == 0:
                continue
            q = torch.as_tensor(data["qpos"][keep], dtype=torch.float64)
            res = SimpleNamespace(root_pos=q[:, :3], root_quat=q[:, 3:7], joint_angles=q[:, 7:],
                                  object_points=clouds[torch.as_tensor(keep)])
            sim = bool(data["sim_labelled"])
            for S in starts:
                for c in tols:
                    t0 = time.perf_counter()
                    esc, esc_n = certify_escapes(hand_model, res, starts=S, contact_tol=c)
                    dt = (time.perf_counter() - t0) / keep.size
                    for j, i in enumerate(keep):
                        r = {"hand": hand, "variant": variant, "seed": seed, "object": str(data["object_id"]),
                             "chunk": int(data["chunk_index"]), "grasp": int(data["grasp_index"][i]),
                             "starts": S, "contact_tol": c, "escape": float(esc[j]),
                             "escape_normalised": float(esc_n[j]), "seconds": dt}
                        if sim:
                            r.update(success_dro=bool(data["sim_success_dro"][i]),
                                     success_strict=bool(data["sim_success_strict"][i]))
                        out.append(r)
            print(f"{hand} {variant} seed {seed}: {f.parent.name}/{f.name}", file=sys.stderr, flush=True)
    return out


def summarise(rows):
    groups = defaultdict(list)
    for r in rows:
        groups[r["hand"], r["variant"], r["starts"], r["contact_tol"]].append(r)
    res = []
    for (hand, variant, S, c), g in groups.items():
        esc = np.array([r["escape"] for r in g])
        esc_n = np.array([r["escape_normalised"] for r in g])
        firm = esc < C.FIRM
        st = {"hand": hand, "variant": variant, "starts": S, "contact_tol_m": c, "grasps": len(g),
              "escape_median": float(np.median(esc)), "escape_normalised_median": float(np.median(esc_n)),
              "firm_fraction": float(firm.mean()), "corner_fraction": float(np.mean(esc_n >= C.CORNER * (1 - 1e-3))),
              "seconds_per_grasp": float(np.mean([r["seconds"] for r in g]))}
        if "success_dro" in g[0]:
            for p in ("dro", "strict"):
                s = np.array([r[f"success_{p}"] for r in g], dtype=float)
                st[f"success_{p}_firm"] = float(s[firm].mean()) if firm.any() else None
                st[f"success_{p}_others"] = float(s[~firm].mean()) if (~firm).any() else None
        res.append(st)
    return res


def markdown(prov, results):
    pct = lambda x: "–" if x is None else f"{100 * x:.0f} %"  # noqa: E731
    sim = any("success_dro_firm" in r for r in results)
    head = ["hand", "variant", "starts", "c (mm)", "grasps", "median \\|δ\\|", "median \\|δ/ε\\|", "firm",
            "at the corner", "s/grasp"] + (["dro firm / others", "strict firm / others"] if sim else [])
    lines = ["# certify_run.py", "", C.provenance_md(prov), "",
             "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in results:
        cells = [r["hand"], r["variant"], str(r["starts"]), f"{1e3 * r['contact_tol_m']:g}", str(r["grasps"]),
                 f"{r['escape_median']:.4f}", f"{r['escape_normalised_median']:.3f}", pct(r["firm_fraction"]),
                 pct(r["corner_fraction"]), f"{r['seconds_per_grasp']:.3f}"]
        if sim:
            cells += [" / ".join(pct(r.get(f"success_{p}_{k}")) for k in ("firm", "others")) for p in ("dro", "strict")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    import torch

    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    C.add_run_arguments(ap, protocol=False)
    ap.add_argument("--starts", default="32", help="Player 2's starts per grasp, comma-separated")
    ap.add_argument("--contact-tols", default="0", help="the certificate's contact tolerances (m), comma-separated")
    ap.add_argument("--out", default=None, help="output folder (default: --run)")
    args = ap.parse_args(argv)
    starts = _numbers(args.starts, int, ap, "--starts")
    tols = _numbers(args.contact_tols, float, ap, "--contact-tols")
    torch.set_num_threads(1)
    prov = C.provenance("certify_run.py", argv)
    rows = certify_runs(C.select_runs(Path(args.run), args.hands, args.variants), starts, tols, args.grasps)
    if not rows:
        raise SystemExit(f"{args.run}: no grasps to certify")
    results = summarise(rows)
    C.write_report(Path(args.out or args.run), "certify", {"provenance": prov, "run": Path(args.run).name,
                                                          "results": results}, markdown(prov, results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
