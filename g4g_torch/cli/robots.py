"""``g4g robots``: list the shipped hands, check one, draw one."""
from __future__ import annotations

import logging

from g4g_torch.cli.common import emit

logger = logging.getLogger("g4g_torch")


def _robot_summary(name: str) -> dict:
    from g4g_torch.hand.config import load_hand_config
    from g4g_torch.hand.registry import resolve_robot_config, robots_dir

    cfg = load_hand_config(resolve_robot_config(name))
    try:
        source = str(cfg.model_path.relative_to(robots_dir().resolve()))
        source = f"g4g_torch/robots/{source}"
    except ValueError:
        source = str(cfg.model_path)
    return {"name": cfg.name, "dof": cfg.dof, "joint_names": cfg.joint_names, "source": source,
            "kinematics_from": cfg.reference.model if cfg.reference else None}


def cmd_robots(args) -> int:
    from g4g_torch.hand.registry import list_robots

    rows = [_robot_summary(n) for n in list_robots()]
    text = "\n".join(f"{r['name']:<10} {r['dof']:>3} DoF  {r['source']}" for r in rows)
    emit(rows, args.json, text)
    return 0


def _link_table(links, top: int = 8) -> str:
    """The per-link coverage table, worst first, with what to add where a link is short."""
    lines = [f"{'link':<24} {'coverage':>9} {'max gap mm':>11}  what to add"]
    for r in links[:top]:
        sug = ""
        if r.get("suggest"):
            (key, val), = r["suggest"].items()
            sug = f"{key}: - {_flow(val)}"
        elif r["coverage"] < 0.99:
            sug = "a larger sphere or ellipsoid on this link"
        lines.append(f"{r['link']:<24} {r['coverage']:>9.4f} {r['max_gap_m'] * 1000:>11.2f}  {sug}")
    if len(links) > top:
        lines.append(f"... {len(links) - top} more links, all covered at least {links[top]['coverage']:.4f}")
    return "\n".join(lines)


def _flow(v) -> str:
    import yaml

    return yaml.safe_dump(v, default_flow_style=True, width=10_000).strip()


def cmd_robots_check(args) -> int:
    import time

    from g4g_torch.hand.checks import robot_check
    from g4g_torch.hand.fit import model_warnings
    from g4g_torch.hand.model import HandModel

    t0 = time.time()
    hand = HandModel(args.name)
    logger.info("checking %s (%d DoF)", hand.name, hand.dof)
    warns = model_warnings(hand.config.mj_model, hand.tree, hand.config.model_path)
    for w in warns:
        logger.warning("%s", w)
    res = robot_check(hand, fk_samples=args.fk_samples, coverage_samples=args.coverage_samples,
                      progress=not args.no_progress)
    for w in res.get("warnings", []):
        logger.warning("%s", w)
    res["warnings"] = warns + res.get("warnings", [])
    res["seconds"] = time.time() - t0

    def f(v, fmt):
        return "n/a (reference model absent)" if v is None else format(v, fmt)

    ca = res.get("contact_max_reach_m")
    text = "\n".join([
        f"robot                      {res['name']} ({res['dof']} DoF)",
        f"fk_max_error_m             {res['fk_max_error_m']:.3g}",
        f"reference_max_error_mm     {f(res['reference_max_error_mm'], '.4f')}",
        f"reference_max_error_rad    {f(res['reference_max_error_rad'], '.5f')}",
        f"coverage                   {res['coverage']:.4f} (mean {res['mean_coverage']:.4f})",
        f"max_gap_m                  {res['max_gap_m']:.4f}",
        f"contact_max_reach_m        {f(ca, '.4f')} (how far a contact sphere reaches beyond its pad)",
        "contact_windows_mm         " + " ".join(f"{w * 1000:.2f}" for w in res.get("contact_windows_m", []))
        + " (how far each contact sphere reaches beyond the point set itself; <= 0 warns)",
        f"self_collision_at_init_m   {res['self_collision_at_init_m']:.4f}",
        f"point set                  {res['num_spheres']} spheres, {res['num_ellipsoids']} ellipsoids, "
        f"{res['num_contacts']} contact points",
        f"seconds                    {res['seconds']:.1f}",
        "",
        "coverage per link (worst first; suggestions are in the link's frame, for the config's lists):",
        _link_table(res.get("links", [])),
        "",
        "result                     " + ("ok" if res["ok"] else "FAILED: " + "; ".join(res["failures"])),
    ] + [f"warning: {w}" for w in warns])
    emit(res, args.json, text)
    return 0 if res["ok"] else 1


def cmd_robots_fit(args) -> int:
    from g4g_torch.hand.fit import fit_hand

    res = fit_hand(args.model, args.out, base=args.base, name=args.name, samples=args.samples,
                   progress=not args.no_progress)
    for w in res.warnings:
        logger.warning("%s", w)
    text = "\n".join([f"wrote {res.path} in {res.seconds:.1f} s", "", "check:"]
                     + [f"  - {c}" for c in res.checklist]
                     + ([""] + [f"warning: {w}" for w in res.warnings] if res.warnings else []))
    emit({"out": str(res.path), "seconds": res.seconds, "fingertips": res.fingertips, "palm": res.palm,
          "checklist": res.checklist, "warnings": res.warnings}, args.json, text)
    return 0


def cmd_robots_show(args) -> int:
    from g4g_torch.hand.model import HandModel
    from g4g_torch.viz.render import draw_hand

    hand = HandModel(args.name)
    q = None
    if args.pose == "zero":
        import numpy as np

        q = np.clip(np.zeros(hand.dof), hand.tree.lower, hand.tree.upper)
    draw_hand(hand, args.out, q=q)
    logger.info("wrote %s", args.out)
    emit({"out": str(args.out), "name": hand.name}, args.json, f"wrote {args.out}")
    return 0


def register(subparsers):
    r = subparsers.add_parser("robots", help="list the shipped hands, or check / draw one")
    r.add_argument("--json", action="store_true", help="print one JSON document")
    r.set_defaults(func=cmd_robots)
    rs = r.add_subparsers(dest="robots_command")
    c = rs.add_parser("check", help="FK against MuJoCo, the reference model, and point-set coverage")
    c.add_argument("name", help="a shipped robot's name or the path of a config.yaml")
    c.add_argument("--fk-samples", type=int, default=1000, help="random configurations for the FK check")
    c.add_argument("--coverage-samples", type=int, default=20000, help="surface samples per configuration")
    c.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_robots_check)
    ft = rs.add_parser("fit", help="derive a config.yaml (the point set) from a model's collision geometry")
    ft.add_argument("model", help="the hand's MJCF (.xml) or URDF (.urdf) file")
    ft.add_argument("--out", required=True, help="the config.yaml to write")
    ft.add_argument("--base", default=None, help="the body carrying the floating base (default: the first body)")
    ft.add_argument("--name", default=None, help="robot name (default: the model file's name)")
    ft.add_argument("--samples", type=int, default=3000, help="collision-surface samples per link")
    ft.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    ft.add_argument("--json", action="store_true")
    ft.set_defaults(func=cmd_robots_fit)
    s = rs.add_parser("show", help="draw the hand with its point set to a PNG (headless)")
    s.add_argument("name")
    s.add_argument("--out", required=True, help="output PNG")
    s.add_argument("--pose", choices=["init", "zero"], default="init")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_robots_show)
