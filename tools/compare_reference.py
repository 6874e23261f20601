#!/usr/bin/env python
"""Compare a hand's kinematics with the reference model it follows.

Prints, per joint, the largest distance between the joint anchors (mm) and the largest angle
between the joint axes (rad) over random configurations, both expressed in each model's base
frame, and the difference of the joint limits.

    python tools/compare_reference.py allegro [--reference-dir DIR] [--samples 50] [--json]

The reference folder is DIR, else $G4G_REFERENCE_DIR, else shared/ beside the checkout. The
reference model is the config's `reference.model`, relative to that folder.
"""
import argparse
import json
import sys
from pathlib import Path

import mujoco


def main(argv=None) -> int:
    from g4g_torch.hand.checks import reference_errors
    from g4g_torch.hand.config import ConfigError
    from g4g_torch.hand.model import HandModel
    from g4g_torch.hand.registry import reference_dir, resolve_robot_config

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("robot", help="a shipped robot's name or a config.yaml path")
    ap.add_argument("--reference-dir", type=Path, default=None)
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        hand = HandModel.from_config(resolve_robot_config(args.robot))
    except ConfigError as exc:
        print(f"compare_reference: error: {exc}", file=sys.stderr)
        return 2
    root = args.reference_dir or reference_dir()
    if hand.config.reference is None:
        print(f"compare_reference: {hand.config.path} has no 'reference' section", file=sys.stderr)
        return 2
    res = reference_errors(hand, ref_root=root, n=args.samples)
    if res is None:
        print(f"compare_reference: reference model {hand.config.reference.model!r} not found under {root}",
              file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    m = hand.config.mj_model
    print(f"{hand.name} vs {res['model']} ({args.samples} random configurations + zero)")
    print(f"{'joint':<22}{'anchor (mm)':>12}{'axis (rad)':>12}{'lower':>9}{'upper':>9}")
    for j, d in res["per_joint"].items():
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        lo, hi = m.jnt_range[jid]
        print(f"{j:<22}{d['anchor_mm']:>12.4f}{d['axis_rad']:>12.5f}{lo:>9.3f}{hi:>9.3f}")
    print(f"max anchor error {res['max_error_mm']:.4f} mm, max axis error {res['axis_max_error_rad']:.5f} rad, "
          f"max limit difference {res['limit_max_error_rad']:.5f} rad")
    ok = res["max_error_mm"] <= 1.0 and res["max_error_rad"] <= 0.01
    print("within 1 mm and 0.01 rad" if ok else "OUTSIDE 1 mm / 0.01 rad")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
