#!/usr/bin/env python
"""Disturbance force and friction sweeps on the grasps of a compare run (paper Fig. comparison c).

Every grasp of ``experiments/compare.py``'s runs (``--run DIR``; ``--hands``, ``--variants``,
``--grasps`` select) is simulated by :func:`g4g_torch.sim.evaluate.evaluate` under one protocol
(``--protocol``, default 'dro') at

- forces of F x mass for F in ``--forces`` (default 0.5, 1.5, ..., 7.5) at the protocol's friction;
- sliding frictions in ``--frictions`` (default 1.0, 0.9, ..., 0.1) at the protocol's force;

everything else as the run's simulation settings. At the protocol's own force and friction it
reproduces the run's labels grasp by grasp. The report (``OUT/force_sweep.json``, ``OUT/force_sweep.md``) gives
the success rate per hand, variant and sweep point, and each variant's difference from
``--baseline`` with a 90 % interval from a paired bootstrap over the solves.

    python experiments/force_sweep.py --run runs/full --hands shadow --grasps 4 --workers 2
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

FORCES = "0.5,1.5,2.5,3.5,4.5,5.5,6.5,7.5"
FRICTIONS = "1.0,0.9,0.8,0.7,0.6,0.5,0.4,0.3,0.2,0.1"


def sweep_runs(runs, protocol, forces, frictions, grasps=None, workers=1):
    """One row per (grasp, sweep point): hand, variant, seed, object, chunk, grasp, sweep, value, success."""
    from g4g_torch.data.schema import chunk_files
    from g4g_torch.data.evaluate import load_eval_inputs
    from g4g_torch.sim.evaluate import SimConfig, evaluate

    rows, cache = [], {}
    for hand, variant, seed, d in runs:
        # the run's own simulation settings, but for the protocol, the force and the friction
        base = json.loads((d / "config.json").read_text())["config"].get("sim") or {}
        base = {**base, "protocol": protocol, "force_scale": None, "friction": None, "run_both": False}
        points = [("force", F, SimConfig(**{**base, "force_scale": F})) for F in forces]
        points += [("friction", f, SimConfig(**{**base, "friction": f})) for f in frictions]
        for f in chunk_files(d):
            data, hand_cfg, obj, qpos = load_eval_inputs(f, cache)
            keep = np.arange(qpos.shape[0]) if grasps is None else np.flatnonzero(data["grasp_index"] < grasps)
            if keep.size == 0:
                continue
            for sweep, value, cfg in points:
                sr = evaluate(hand_cfg, obj, qpos[keep], cfg, workers=workers)
                rows += [{"hand": hand, "variant": variant, "seed": seed, "object": str(data["object_id"]),
                          "chunk": int(data["chunk_index"]), "grasp": int(data["grasp_index"][i]), "sweep": sweep,
                          "value": value, "success": bool(sr.success[j])} for j, i in enumerate(keep)]
            print(f"{hand} {variant} seed {seed}: {f.parent.name}/{f.name}", file=sys.stderr, flush=True)
    return rows


def summarise(rows, baseline, draws):
    groups = defaultdict(list)
    for r in rows:
        groups[r["hand"], r["variant"], r["sweep"], r["value"]].append(r)
    res = []
    for (hand, variant, sweep, value), g in sorted(groups.items()):
        st = {"hand": hand, "variant": variant, "sweep": sweep, "value": value, "grasps": len(g),
              "success_rate": float(np.mean([r["success"] for r in g]))}
        base = groups.get((hand, baseline, sweep, value))
        if base and variant != baseline:
            diff, lo, hi, n = C.paired_interval(C.by_solve(base, "success"), C.by_solve(g, "success"), np.mean, draws)
            st["vs_baseline"] = {"difference": diff, "interval_90": [lo, hi], "paired_solves": n}
        res.append(st)
    return res


def markdown(prov, protocol, baseline, results):
    lines = ["# force_sweep.py", "", C.provenance_md(prov), "",
             f"Protocol '{protocol}'; forces in x mass at its friction, frictions at its force. Baseline "
             f"`{baseline}`, differences in points with a 90 % paired bootstrap interval over the solves.", "",
             "| hand | variant | sweep | value | grasps | success | minus baseline |", "|" + " --- |" * 7]
    for r in results:
        c = r.get("vs_baseline")
        d = "" if not c else "{:+.1f} ({:+.1f}, {:+.1f})".format(
            *(100 * x + 0.0 for x in (c["difference"], *c["interval_90"])))
        lines.append(f"| {r['hand']} | {r['variant']} | {r['sweep']} | {r['value']:g} | {r['grasps']} | "
                     f"{100 * r['success_rate']:.1f} % | {d} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    C.add_run_arguments(ap)
    ap.add_argument("--forces", default=FORCES, help="force scales (x mass), comma-separated")
    ap.add_argument("--frictions", default=FRICTIONS, help="sliding frictions, comma-separated")
    ap.add_argument("--baseline", default="player1", help="the variant the others are compared with")
    ap.add_argument("--draws", type=int, default=2000, help="bootstrap draws")
    ap.add_argument("--workers", type=int, default=1, help="simulation threads")
    ap.add_argument("--out", default=None, help="output folder (default: --run)")
    args = ap.parse_args(argv)
    try:
        forces = [float(x) for x in args.forces.split(",") if x.strip()]
        frictions = [float(x) for x in args.frictions.split(",") if x.strip()]
    except ValueError:
        ap.error(f"--forces / --frictions: not lists of numbers: {args.forces!r}, {args.frictions!r}")
    if any(x < 0 for x in forces + frictions) or not forces + frictions or args.workers < 1:
        ap.error("--forces and --frictions: numbers >= 0, at least one; --workers >= 1")
    prov = C.provenance("force_sweep.py", argv)
    runs = C.select_runs(Path(args.run), args.hands, args.variants)
    rows = sweep_runs(runs, args.protocol, forces, frictions, args.grasps, args.workers)
    if not rows:
        raise SystemExit(f"{args.run}: no grasps to simulate")
    results = summarise(rows, args.baseline, args.draws)
    C.write_report(Path(args.out or args.run), "force_sweep",
                   {"provenance": prov, "run": Path(args.run).name, "protocol": args.protocol,
                    "baseline": args.baseline, "results": results},
                   markdown(prov, args.protocol, args.baseline, results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
