#!/usr/bin/env python
"""How many retakes the clamped PD needs: outcomes and seconds of the disturbance test with the
PD's retake budget (``PDStepper.RETAKES``) at its default and lower, on the same grasps.

    python experiments/sim_retakes/run.py --grasps-from runs/X --hands shadow --per-object 3 \
        --retakes 4,1 --out experiments/sim_retakes/results.json

Every chosen grasp (the first ``--per-object`` of every object of each run of a compare.py
folder) is simulated under both protocols once per retake budget; an outcome "flips" when its
success differs from the default budget's. It also records, per step, how far over its limit the
most loaded actuator still was after the step.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common as C  # noqa: E402


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grasps-from", required=True, help="a compare.py output folder")
    ap.add_argument("--hands", default=None)
    ap.add_argument("--variants", default=None)
    ap.add_argument("--per-object", type=int, default=3)
    ap.add_argument("--retakes", default="4,1", help="retake budgets, the first the reference")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    import g4g_torch.sim.evaluate as E
    from g4g_torch.data.evaluate import load_eval_inputs
    from g4g_torch.data.schema import chunk_files

    budgets = [int(x) for x in args.retakes.split(",")]
    prov = C.provenance("sim_retakes/run.py", argv)
    stats = {"over_after": []}  # per step: the largest |force| / limit of any actuator after it
    orig = E.PDStepper.step

    def step(self, *a):
        r = orig(self, *a)
        stats["over_after"].append(float((np.abs(r[1]) / self.scene.effort).max()))
        return r

    E.PDStepper.step = step
    default = E.PDStepper.RETAKES
    res = {b: {"dro": [], "strict": [], "seconds": 0.0, "over_median": None} for b in budgets}
    cache, items = {}, []
    for hand, variant, seed, d in C.select_runs(Path(args.grasps_from), args.hands, args.variants):
        for f in chunk_files(d):
            data, hand_cfg, obj, qpos = load_eval_inputs(f, cache)
            keep = np.flatnonzero(np.asarray(data["grasp_index"]) < args.per_object)
            if keep.size:
                items.append((f"{hand}/{variant}/{data['object_id']}", hand_cfg, obj, qpos[keep]))
    try:
        for b in budgets:
            E.PDStepper.RETAKES = b
            stats["over_after"] = []
            for name, hand_cfg, obj, q in items:
                t0 = time.perf_counter()
                sr = E.evaluate(hand_cfg, obj, q, E.SimConfig())
                res[b]["seconds"] += time.perf_counter() - t0
                res[b]["dro"] += [bool(x) for x in sr.success_dro]
                res[b]["strict"] += [bool(x) for x in sr.success_strict]
                print(f"retakes {b}: {name}", file=sys.stderr, flush=True)
            o = np.asarray(stats["over_after"])
            res[b]["over_median"] = float(np.median(o))
            res[b]["over_fraction"] = float(np.mean(o > 1 + 1e-9))
    finally:
        E.PDStepper.RETAKES = default
    ref = budgets[0]
    n = len(res[ref]["dro"])
    rows = []
    for b in budgets:
        r = res[b]
        row = {"retakes": b, "grasps": n, "seconds": r["seconds"], "dro": float(np.mean(r["dro"])),
               "strict": float(np.mean(r["strict"])), "over_limit_after_step_median": r["over_median"],
               "steps_over_limit_fraction": r["over_fraction"]}
        for p in ("dro", "strict"):
            row[f"flips_{p}"] = int(sum(a != c for a, c in zip(r[p], res[ref][p])))
        rows.append(row)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    C.write_text(Path(args.out), json.dumps({"provenance": prov, "objects": [i[0] for i in items], "rows": rows},
                                            indent=1) + "\n")
    for row in rows:
        print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
