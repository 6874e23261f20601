"""The ``g4g`` command line.

Wherever ``--json`` is given, stdout carries exactly one JSON document; progress and logs go
to stderr. Bad input exits with status 2 and a one-line message naming the file, key or value.
"""
from __future__ import annotations

import argparse
import json
import logging
import sys
from typing import List, Optional

logger = logging.getLogger("g4g_torch")


def _emit(obj, as_json: bool, text: str):
    if as_json:
        sys.stdout.write(json.dumps(obj, indent=2, default=float) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
    sys.stdout.flush()


def _robot_summary(name: str) -> dict:
    from .config import load_hand_config
    from .robots_registry import resolve_robot_config, robots_dir

    cfg = load_hand_config(resolve_robot_config(name))
    try:
        source = str(cfg.model_path.relative_to(robots_dir().resolve()))
        source = f"g4g_torch/robots/{source}"
    except ValueError:
        source = str(cfg.model_path)
    return {"name": cfg.name, "dof": cfg.dof, "joint_names": cfg.joint_names, "source": source,
            "kinematics_from": cfg.reference.model if cfg.reference else None}


def cmd_robots(args) -> int:
    from .robots_registry import list_robots

    rows = [_robot_summary(n) for n in list_robots()]
    text = "\n".join(f"{r['name']:<10} {r['dof']:>3} DoF  {r['source']}" for r in rows)
    _emit(rows, args.json, text)
    return 0


def cmd_robots_check(args) -> int:
    from .checks import robot_check
    from .hand import HandModel

    hand = HandModel.from_name(args.name) if "/" not in args.name and not args.name.endswith(
        (".yaml", ".yml")) else HandModel.from_config(args.name)
    logger.info("checking %s (%d DoF)", hand.name, hand.dof)
    res = robot_check(hand, fk_samples=args.fk_samples, coverage_samples=args.coverage_samples)

    def f(v, fmt):
        return "n/a (reference model absent)" if v is None else format(v, fmt)

    text = "\n".join([
        f"robot                      {res['name']} ({res['dof']} DoF)",
        f"fk_max_error_m             {res['fk_max_error_m']:.3g}",
        f"reference_max_error_mm     {f(res['reference_max_error_mm'], '.4f')}",
        f"reference_max_error_rad    {f(res['reference_max_error_rad'], '.5f')}",
        f"coverage                   {res['coverage']:.4f} (mean {res['mean_coverage']:.4f})",
        f"max_gap_m                  {res['max_gap_m']:.4f}",
        f"self_collision_at_init_m   {res['self_collision_at_init_m']:.4f}",
        f"point set                  {res['num_spheres']} spheres, {res['num_ellipsoids']} ellipsoids, "
        f"{res['num_contacts']} contact points",
        "result                     " + ("ok" if res["ok"] else "FAILED: " + "; ".join(res["failures"])),
    ])
    _emit(res, args.json, text)
    return 0 if res["ok"] else 1


def cmd_robots_show(args) -> int:
    from .hand import HandModel
    from .render import draw_hand

    hand = HandModel.from_name(args.name) if "/" not in args.name and not args.name.endswith(
        (".yaml", ".yml")) else HandModel.from_config(args.name)
    q = None
    if args.pose == "zero":
        import numpy as np

        q = np.clip(np.zeros(hand.dof), hand.tree.lower, hand.tree.upper)
    draw_hand(hand, args.out, q=q)
    logger.info("wrote %s", args.out)
    _emit({"out": str(args.out), "name": hand.name}, args.json, f"wrote {args.out}")
    return 0


def cmd_objects(args) -> int:
    from .objects import BUILTIN_OBJECTS, ObjectModel

    rows = []
    for n in BUILTIN_OBJECTS:
        o = ObjectModel.builtin(n)
        d = o.describe()
        rows.append({"name": n, "extents_m": [round(float(e), 5) for e in d["extents_m"]],
                     "volume_m3": float(d["volume_m3"]), "mass_kg": float(d["mass_kg"])})
    text = "\n".join(f"{r['name']:<14} extents {' x '.join(f'{e * 100:.1f}' for e in r['extents_m'])} cm  "
                     f"volume {r['volume_m3'] * 1e6:.1f} cm^3" for r in rows)
    _emit(rows, args.json, text)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="g4g", description="Dexterous grasp synthesis as a two-player game.")
    p.add_argument("-v", "--verbose", action="store_true", help="log more to stderr")
    sub = p.add_subparsers(dest="command")

    r = sub.add_parser("robots", help="list the shipped hands, or check / draw one")
    r.add_argument("--json", action="store_true", help="print one JSON document")
    r.set_defaults(func=cmd_robots)
    rs = r.add_subparsers(dest="robots_command")
    c = rs.add_parser("check", help="FK against MuJoCo, the reference model, and point-set coverage")
    c.add_argument("name", help="a shipped robot's name or the path of a config.yaml")
    c.add_argument("--fk-samples", type=int, default=1000, help="random configurations for the FK check")
    c.add_argument("--coverage-samples", type=int, default=20000, help="surface samples per configuration")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_robots_check)
    s = rs.add_parser("show", help="draw the hand with its point set to a PNG (headless)")
    s.add_argument("name")
    s.add_argument("--out", required=True, help="output PNG")
    s.add_argument("--pose", choices=["init", "zero"], default="init")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_robots_show)

    o = sub.add_parser("objects", help="list the built-in objects")
    o.add_argument("--json", action="store_true")
    o.set_defaults(func=cmd_objects)
    return p


def main(argv: Optional[List[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, stream=sys.stderr,
                        format="%(message)s")
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    from .config import ConfigError
    from .kinematics import ModelError

    errors = [ConfigError, ModelError, FileNotFoundError]
    try:
        from .objects import ObjectError

        errors.append(ObjectError)
    except Exception:  # pragma: no cover - objects module missing its dependencies
        pass
    try:
        return int(args.func(args) or 0)
    except tuple(errors) as exc:
        sys.stderr.write(f"g4g: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("g4g: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
