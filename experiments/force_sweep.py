#!/usr/bin/env python
"""Disturbance force and friction sweeps, the game against Player1 (paper Fig. comparison c).

For each (hand, method, object) unit (default: ShadowHand, both methods, the CMapDataset),
synthesises ``--grasps`` grasps exactly as ``experiments/compare.py`` does (same seeds, clouds and
solver settings) or reads them from a compare run (``--grasps-from DIR``), and simulates each grasp
under one protocol (``--protocol``, default 'dro', D(R,O)'s success test) at

- forces of F x mass for F in ``--forces`` (default 0.5, 1.5, ..., 7.5) at the protocol's friction;
- sliding frictions in ``--frictions`` (default 1.0, 0.9, ..., 0.1) at the protocol's force.

Everything else in the test is the protocol's. Writes ``sweep.csv`` (one row per grasp and sweep
point), ``sweep_summary.csv`` and ``summary.json`` (success rate per method and sweep point),
``force_sweep.png`` and ``friction_sweep.png``, and a TensorBoard run under ``tb/``. Resumable
per unit like compare.py (``parts/<hand>/<method>/<object>.csv``, atomic), ``--workers``
processes with one torch thread each.

    python experiments/force_sweep.py --objects ../shared/objects/cmap --grasps 20 --out runs/sweep
    python experiments/force_sweep.py --grasps-from experiments/results/compare --grasps 10 --out runs/sweep
    python experiments/force_sweep.py --quick --objects cube_small --out runs/sweep_quick   # CI
"""
from __future__ import annotations

import json
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import compare as C  # noqa: E402

SWEEP_FIELDS = ["hand", "method", "object", "split", "grasp", "status", "sweep", "protocol", "force_scale",
                "friction", "success", "displacement_m", "penetration_m", "grasp_source", "commit"]


def _fl(text):
    return [float(x) for x in str(text).split(",") if x.strip()]


def _grasps_from(u):
    """qpos (N, 7+M) and statuses from a compare run's grasp files, or None where absent."""
    from g4g_torch.data.schema import load_grasps

    src = u.get("grasps_from")
    if not src:
        return None
    d = Path(src) / "grasps" / u["hand"] / u["method"] / u["object"]
    files = sorted(d.glob("chunk_*.npz"), key=lambda p: int(p.stem.split("_")[1])) if d.is_dir() else []
    if not files:
        return None
    qs, st = [], []
    for f in files:
        g = load_grasps(f)
        qs.append(np.asarray(g["qpos"], dtype=np.float64))
        st.extend(str(s) for s in g["status"])
    q = np.concatenate(qs)
    if q.shape[0] < u["grasps"]:
        return None
    return q[:u["grasps"]], st[:u["grasps"]]


def run_sweep_unit(u: dict) -> dict:
    import torch

    from g4g_torch.hand.config import load_hand_config
    from g4g_torch.hand.registry import resolve_robot_config
    from g4g_torch.sim.evaluate import SimConfig, evaluate

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    try:
        got = _grasps_from(u)
        if got is not None:
            qpos, status = got
            obj = C._object(u["object"], u["source"], u["scale"])
            hand_cfg = load_hand_config(resolve_robot_config(u["hand"]))
            source = "compare"
        else:
            solver, obj, chunks = C.solve_unit(u)
            qpos = np.concatenate([r.qpos.numpy().astype(np.float64) for _, _, r, _ in chunks])
            status = [s for _, _, r, _ in chunks for s in r.status]
            hand_cfg = solver.hand.config
            source = "solved"
        rows = []
        points = [("force", F, None) for F in u["forces"]] + [("friction", None, f) for f in u["frictions"]]
        for sweep, F, fr in points:
            cfg = SimConfig(**{**u["sim"], "protocol": u["protocol"], "force_scale": F, "friction": fr,
                               "run_both": False})
            fric, scale = cfg.for_protocol(u["protocol"])
            sr = evaluate(hand_cfg, obj, qpos, cfg, workers=1)
            for i in range(qpos.shape[0]):
                rows.append({"hand": u["hand"], "method": u["method"], "object": u["object"], "split": u["split"],
                             "grasp": i, "status": status[i], "sweep": sweep, "protocol": u["protocol"],
                             "force_scale": scale, "friction": fric, "success": bool(sr.success[i]),
                             "displacement_m": float(sr.displacement_m[i]), "penetration_m": float(sr.penetration_m[i]),
                             "grasp_source": source, "commit": u["commit"]})
        C.atomic_write_text(C.part_path(Path(u["out"]), u["hand"], u["method"], u["object"]),
                            C.csv_text(rows, SWEEP_FIELDS))
        f0 = [r["success"] for r in rows if r["sweep"] == "force"]
        return {"key": (u["hand"], u["method"], u["object"]), "ok": True, "n": qpos.shape[0],
                "source": source, "success_force_mean": float(np.mean(f0)) if f0 else float("nan"),
                "seconds": time.perf_counter() - t0}
    except KeyboardInterrupt:
        raise
    except Exception as exc:
        import traceback

        return {"key": (u["hand"], u["method"], u["object"]), "ok": False, "error": f"{type(exc).__name__}: {exc}",
                "trace": traceback.format_exc(limit=4), "seconds": time.perf_counter() - t0}


def build_sweep_report(out: Path, hands, methods, objects, meta, log=print):
    rows, missing = C.collect(out, hands, methods, [o[0] for o in objects])
    if not rows:
        log(f"{out}: no finished units yet")
        return None
    atomic = C.atomic_write_text
    atomic(out / "sweep.csv", C.csv_text(rows, SWEEP_FIELDS))
    agg = defaultdict(list)
    for r in rows:
        x = float(r["force_scale"]) if r["sweep"] == "force" else float(r["friction"])
        agg[(r["hand"], r["method"], r["sweep"], x)].append(int(r["success"]))
    srows = [{"hand": h, "method": m, "sweep": s, "value": x, "n": len(v), "success_rate": float(np.mean(v))}
             for (h, m, s, x), v in sorted(agg.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2], kv[0][3]))]
    atomic(out / "sweep_summary.csv", C.csv_text(srows, list(srows[0])))
    res = {}
    for r in srows:
        res.setdefault(r["sweep"], {}).setdefault(r["hand"], {}).setdefault(r["method"], {})[repr(r["value"])] = \
            r["success_rate"]
    summary = {"objects": len({r["object"] for r in rows}),
               "grasps_per_object": max(len({r["grasp"] for r in rows if r["object"] == o and r["hand"] == h
                                             and r["method"] == m}) for h, m, o in {(r["hand"], r["method"], r["object"])
                                                                                    for r in rows}),
               "protocol": meta.get("protocol"), "sweeps": res, "complete": not missing,
               "units_missing": len(missing), **meta}
    atomic(out / "summary.json", json.dumps(summary, indent=2) + "\n")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from g4g_torch.viz.render import save_figure_atomic

    for sweep, xlabel in (("force", "disturbance force (x object mass, N)"), ("friction", "sliding friction")):
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for h in hands:
            for m in methods:
                pts = sorted((r["value"], r["success_rate"]) for r in srows
                             if r["sweep"] == sweep and r["hand"] == h and r["method"] == m)
                if pts:
                    ls = "-" if len(hands) == 1 else ["-", "--", ":", "-."][hands.index(h) % 4]
                    ax.plot([p[0] for p in pts], [100 * p[1] for p in pts], "o" + ls,
                            color=C.COLORS.get(m, "grey"), label=m if len(hands) == 1 else f"{h} {m}")
        if sweep == "friction":
            ax.invert_xaxis()
        ax.set_xlabel(xlabel)
        ax.set_ylabel("success rate (%)")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{', '.join(hands)}: {sweep} sweep, protocol '{meta.get('protocol')}' "
                     f"({summary['objects']} objects x {summary['grasps_per_object']})", fontsize=9)
        fig.tight_layout()
        save_figure_atomic(fig, out / f"{sweep}_sweep.png")
        plt.close(fig)

    from torch.utils.tensorboard import SummaryWriter
    import shutil

    shutil.rmtree(out / "tb", ignore_errors=True)
    w = SummaryWriter(log_dir=str(out / "tb"))
    try:
        for sweep in ("force", "friction"):
            for h in hands:
                for m in methods:
                    pts = sorted((r["value"], r["success_rate"]) for r in srows
                                 if r["sweep"] == sweep and r["hand"] == h and r["method"] == m)
                    for i, (x, y) in enumerate(pts):  # step = index along the sweep (x in the tag's table)
                        w.add_scalar(f"{sweep}_sweep/{h}/{m}", y, i)
    finally:
        w.close()
    for r in srows:
        log(f"{r['hand']:8s} {r['method']:8s} {r['sweep']:8s} {r['value']:4.2f}: {100 * r['success_rate']:5.1f} % "
            f"(n={r['n']})")
    return summary


def main(argv=None) -> int:
    ap = C.make_parser(__doc__)
    ap.set_defaults(grasps=20)
    ap.add_argument("--hands", default="shadow")
    ap.add_argument("--methods", default="game,player1")
    ap.add_argument("--protocol", default="dro", choices=C.PROTOCOLS)
    ap.add_argument("--forces", default="0.5,1.5,2.5,3.5,4.5,5.5,6.5,7.5", help="force scales (x mass)")
    ap.add_argument("--frictions", default="1.0,0.9,0.8,0.7,0.6,0.5,0.4,0.3,0.2,0.1")
    ap.add_argument("--grasps-from", default=None, help="a compare.py output folder whose grasp files to reuse")
    args = ap.parse_args(argv)
    hands = [h for h in args.hands.split(",") if h]
    methods = [m for m in args.methods.split(",") if m]
    forces, frictions = _fl(args.forces), _fl(args.frictions)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    objects, solver_kw, sim_kw, grasps, batch, cfg = C.setup(
        args, {"protocol": args.protocol, "forces": forces, "frictions": frictions,
               "grasps_from": str(args.grasps_from or "")})
    log, _ = C.run_logger(out)

    commit = C.git_commit()
    meta = {"commit": commit, "protocol": args.protocol, "forces": forces, "frictions": frictions,
            "hands": hands, "methods": methods, "quick": bool(args.quick), "seed": args.seed}
    if not args.report_only:
        C.check_config(out, cfg, args.overwrite)
        units, skipped = [], 0
        for oid, source, rel, split in objects:
            for h in hands:
                for m in methods:
                    if C.part_path(out, h, m, oid).is_file():
                        skipped += 1
                        continue
                    units.append({"hand": h, "method": m, "object": oid, "source": source, "split": split,
                                  "scale": args.scale, "grasps": grasps, "batch": batch, "seed": args.seed,
                                  "solver": solver_kw, "sim": sim_kw, "out": str(out), "commit": commit,
                                  "save_grasps": not args.no_save_grasps, "protocol": args.protocol,
                                  "forces": forces, "frictions": frictions, "grasps_from": args.grasps_from})
        log(f"force_sweep: {len(objects)} objects x {hands} x {methods}, {grasps} grasps; {skipped} units done "
            f"before, {len(units)} to run on {args.workers} workers; commit {commit}")
        errors = []
        for r in C.run_units(units, args.workers, log, fn=run_sweep_unit):
            if not r["ok"]:
                errors.append({"hand": r["key"][0], "method": r["key"][1], "object": r["key"][2], "error": r["error"]})
                log(r["trace"])
        if errors:
            C.atomic_write_text(out / "errors.json", json.dumps(errors, indent=2) + "\n")
        meta["failed_units"] = errors
    build_sweep_report(out, hands, methods, objects, meta, log=log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
