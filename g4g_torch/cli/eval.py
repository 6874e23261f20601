"""``g4g eval FILE.npz``: the D(R,O) disturbance test of a grasp file in MuJoCo (see g4g_torch.sim.evaluate)."""
from __future__ import annotations

import logging
import math

logger = logging.getLogger("g4g_torch")


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None  # JSON has no infinity: null


def cmd_eval(args) -> int:
    from pathlib import Path

    from g4g_torch.cli.common import emit
    from g4g_torch.sim.evaluate import PROTOCOLS, SimConfig, evaluate_file

    if args.protocol not in PROTOCOLS:
        raise ValueError(f"--protocol {args.protocol!r}: expected one of {', '.join(PROTOCOLS)}")
    if args.force_scale is not None and not (math.isfinite(args.force_scale) and args.force_scale >= 0):
        raise ValueError(f"--force-scale {args.force_scale!r}: must be a non-negative number")
    if args.workers < 1:
        raise ValueError(f"--workers {args.workers}: must be >= 1")
    path = Path(args.file)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: grasp file not found")
    cfg = SimConfig(protocol=args.protocol, force_scale=args.force_scale, run_both=not args.only)
    data, res = evaluate_file(path, cfg, workers=args.workers)
    n = res.n
    friction, scale = cfg.for_protocol(cfg.protocol)
    doc = {
        "file": str(path), "robot": str(data["robot"]), "object": str(data["object_name"]),
        "protocol": cfg.protocol, "friction": friction, "force_scale": scale, "mass_kg": res.mass_kg,
        "n": n, "success_rate": res.success_rate,
        "success_rate_dro": res.success_rate_dro if "dro" in _runs(res) else None,
        "success_rate_strict": res.success_rate_strict if "strict" in _runs(res) else None,
        "seconds": res.seconds, "seconds_per_grasp": res.seconds / max(n, 1), "workers": args.workers,
        "samples": [{"index": i, "success": bool(res.success[i]), "success_dro": bool(res.success_dro[i]),
                     "success_strict": bool(res.success_strict[i]),
                     "displacement_m": _finite(res.displacement_m[i]), "rotation_deg": _finite(res.rotation_deg[i]),
                     "grasp_displacement_m": _finite(res.grasp_displacement_m[i]),
                     "penetration_m": float(res.penetration_m[i])} for i in range(n)],
    }
    lines = [f"{doc['robot']} / {doc['object']}: {n} grasps, protocol {cfg.protocol} (friction {friction:g}, "
             f"{scale:g} x mass = {scale * res.mass_kg:.3g} N)",
             f"success_rate         {res.success_rate:.3f}"]
    if doc["success_rate_dro"] is not None:
        lines.append(f"success_rate_dro     {res.success_rate_dro:.3f}")
    if doc["success_rate_strict"] is not None:
        lines.append(f"success_rate_strict  {res.success_rate_strict:.3f}")
    lines.append(f"penetration_m        median {_median(res.penetration_m):.4f}, max {float(res.penetration_m.max()):.4f}")
    lines.append(f"seconds              {res.seconds:.2f} ({res.seconds / max(n, 1):.3f} per grasp, "
                 f"{args.workers} worker{'s' if args.workers > 1 else ''})")
    emit(doc, args.json, "\n".join(lines))
    return 0


def _runs(res):
    return {k.split("_", 1)[0] for k in res.details}


def _median(a):
    import numpy as np

    return float(np.median(a)) if len(a) else float("nan")


def register(subparsers):
    """Add the ``eval`` subcommand."""
    p = subparsers.add_parser("eval", help="the D(R,O) disturbance test of a grasp file in MuJoCo")
    p.add_argument("file", help="a .npz written by g4g grasp --out")
    p.add_argument("--protocol", default="dro",
                   help="dro (D(R,O)'s: friction 3, 0.5 x mass, end displacement <= 2 cm) or strict "
                        "(friction 0.3, 2 x mass, max displacement <= 2 cm, rotation <= 15 deg, "
                        "penetration <= 5 mm); default dro")
    p.add_argument("--force-scale", type=float, default=None,
                   help="force = F x object mass (N) for the chosen protocol (default 0.5 dro, 2 strict)")
    p.add_argument("--workers", type=int, default=1, help="threads stepping the simulations (mujoco.rollout)")
    p.add_argument("--only", action="store_true",
                   help="simulate the chosen protocol only (the other's success is then not reported)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=cmd_eval)
    return p
