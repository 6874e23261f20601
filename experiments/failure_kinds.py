#!/usr/bin/env python
"""Why grasps fail the disturbance test: failure kinds, contacts after closing, pictures.

Every selected grasp of ``experiments/compare.py``'s runs (``--run DIR``; ``--hands``,
``--variants`` select, ``--grasps N`` takes the first N grasps of every object) is replayed
under ``--protocol`` by :func:`g4g_torch.sim.replay.replay` (the test's own stepping, so the
run's verdict), and the state at the end of the closing phase is inspected: which fingers touch
the object (a hand body within ``--touch`` metres of an object piece, grouped by the finger, the
child of the palm body, that it belongs to; the palm and a wrist above it count as the palm).

Each failure gets the first kind that applies:

- ``unstable``: the simulation went non-finite;
- ``penetration``: deeper than the protocol's limit at the grasp pose ('strict' only);
- ``no_contact``: no finger and no palm touches the object once the fingers have closed;
- ``one_side``: only one finger (or only the palm) touches it;
- ``slips``: two or more touch it, and a push moves it more than the limit;
- ``rotates``: it stays within the distance but turns more than the limit ('strict' only).

The report (``OUT/failure_kinds.json``, ``OUT/failure_kinds.md``) gives per hand and variant
the share of each kind, the fingers in contact after closing for held and for failed grasps,
how far closing moved the object, and the push direction that first dislodged it; with
``--pictures K``, ``OUT/pictures/<hand>_<variant>_<kind>_<i>.png`` shows K grasps of each kind
(the planned grasp, three views).

    python experiments/failure_kinds.py --run runs/full --hands shadow --grasps 4 --pictures 2 --out runs/kinds
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

KINDS = ("unstable", "penetration", "no_contact", "one_side", "slips", "rotates")


def finger_of_body(m, palm: int) -> np.ndarray:
    """(nbody,) for each body the id of its finger: the child of the palm body ``palm`` that it
    hangs from; the palm and the bodies of the hand above it (a wrist, a forearm) map to the
    palm; bodies that are not the hand's to -1."""
    base = int(np.flatnonzero(m.body_mocapid >= 0)[0])
    out = np.full(m.nbody, -1, dtype=int)
    for b in range(m.nbody):
        c, path = b, []
        while c not in (0, palm, base):
            path.append(c)
            c = int(m.body_parentid[c])
        if c == palm:
            out[b] = path[-1] if path else palm
        elif c == base:  # between the base and the palm, or not below the palm at all
            out[b] = palm
    return out


def palm_body(m, hand_cfg) -> int:
    """The scene's body id of the hand config's palm frame (a body or a site); the hand's base
    body when the config names none."""
    import mujoco

    base = int(np.flatnonzero(m.body_mocapid >= 0)[0])
    name = hand_cfg.palm.frame if getattr(hand_cfg, "palm", None) is not None else None
    if name is None:
        return base
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    if b < 0:
        s_ = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)
        b = int(m.site_bodyid[s_]) if s_ >= 0 else base
    return int(b)


def touching_fingers(scene, rep, n_grasp: int, touch: float, palm: int):
    """The finger bodies (names) that touch the object at the end of the closing phase of
    the replay ``rep``; the palm (and what is above it) counts as the palm body's name."""
    import mujoco

    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = m.qpos0
    d.qpos[scene.hand_qposadr] = rep.hand_q[n_grasp]
    d.qpos[scene.obj_qposadr:scene.obj_qposadr + 3] = rep.obj_pos[n_grasp]
    d.qpos[scene.obj_qposadr + 3:scene.obj_qposadr + 7] = rep.obj_quat[n_grasp]
    d.mocap_pos[scene.mocap_id] = rep.root[:3]
    d.mocap_quat[scene.mocap_id] = rep.root[3:7]
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    fing = finger_of_body(m, palm)
    hand = set(int(g) for g in scene.hand_geoms)
    objg = [int(g) for g in scene.obj_geoms]
    fromto = np.zeros(6)
    found = set()
    for hg in hand:
        f = int(fing[m.geom_bodyid[hg]])
        if f < 0 or f in found:
            continue
        for og in objg:
            if mujoco.mj_geomDistance(m, d, hg, og, touch, fromto) < touch:
                found.add(f)
                break
    return sorted(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, f) or str(f) for f in found)


def classify(rep, fingers, protocol, cfg) -> str:
    if rep.success:
        return "held"
    if not rep.finite:
        return "unstable"
    if protocol == "strict" and rep.penetration > cfg.max_penetration_m:
        return "penetration"
    if not fingers:
        return "no_contact"
    if len(fingers) == 1:
        return "one_side"
    disp = rep.disp_dro if protocol == "dro" else rep.disp_max
    if disp > cfg.max_displacement_m:
        return "slips"
    return "rotates"


def analyse(runs, protocol, grasps, touch):
    """One row per grasp: hand, variant, seed, object, chunk, grasp, file, row, kind, fingers,
    grasp_disp_m, first_push (index of the first push that moved it beyond the limit, or -1)."""
    import json

    from g4g_torch.data.evaluate import load_eval_inputs
    from g4g_torch.data.schema import chunk_files
    from g4g_torch.sim.evaluate import SimConfig, get_scene
    from g4g_torch.sim.replay import replay

    rows, cache = [], {}
    for hand, variant, seed, d in runs:
        base = json.loads((d / "config.json").read_text())["config"].get("sim") or {}
        cfg = SimConfig(**{**base, "protocol": protocol, "run_both": False})
        n_grasp = max(1, int(round(cfg.grasp_s / cfg.timestep)))
        for f in chunk_files(d):
            data, hand_cfg, obj, qpos = load_eval_inputs(f, cache)
            scene = get_scene(hand_cfg, obj, cfg)
            palm = palm_body(scene.model, hand_cfg)
            for i in range(qpos.shape[0]):
                g = int(data["grasp_index"][i])
                if grasps is not None and g >= grasps:
                    continue
                rep = replay(hand_cfg, obj, qpos[i], cfg, protocol=protocol, every=1)
                fingers = touching_fingers(scene, rep, n_grasp, touch, palm) if rep.finite else []
                over = np.flatnonzero(rep.push_disp > cfg.max_displacement_m)
                rows.append({"hand": hand, "variant": variant, "seed": seed, "object": str(data["object_id"]),
                             "chunk": int(data["chunk_index"]), "grasp": g, "file": str(f), "row": i,
                             "kind": classify(rep, fingers, protocol, cfg), "fingers": fingers,
                             "grasp_disp_m": float(rep.grasp_disp), "first_push": int(over[0]) if over.size else -1})
            print(f"{hand} {variant} seed {seed}: {f.parent.name}/{f.name}", file=sys.stderr, flush=True)
    return rows


def summarise(rows):
    groups = defaultdict(list)
    for r in rows:
        groups[r["hand"], r["variant"]].append(r)
    out = []
    for (hand, variant), g in sorted(groups.items()):
        held = [r for r in g if r["kind"] == "held"]
        failed = [r for r in g if r["kind"] != "held"]
        kinds = Counter(r["kind"] for r in failed)
        pushes = Counter(r["first_push"] for r in failed if r["first_push"] >= 0)
        st = {"hand": hand, "variant": variant, "grasps": len(g), "held": len(held), "failed": len(failed),
              "kinds": {k: kinds.get(k, 0) for k in KINDS},
              "fingers_held_median": float(np.median([len(r["fingers"]) for r in held])) if held else None,
              "fingers_failed_median": float(np.median([len(r["fingers"]) for r in failed])) if failed else None,
              "grasp_disp_mm_held_median": 1e3 * float(np.median([r["grasp_disp_m"] for r in held])) if held else None,
              "grasp_disp_mm_failed_median": (1e3 * float(np.median([r["grasp_disp_m"] for r in failed
                                                                    if np.isfinite(r["grasp_disp_m"])] or [np.nan]))
                                              if failed else None),
              "first_push": {str(k): v for k, v in sorted(pushes.items())},
              "finger_touch_held": dict(Counter(f for r in held for f in r["fingers"]).most_common()),
              "finger_touch_failed": dict(Counter(f for r in failed for f in r["fingers"]).most_common())}
        out.append(st)
    return out


def pictures(rows, out: Path, per_kind: int):
    from g4g_torch.viz.picture import close_cache, grasp_picture

    cache, made = {}, []
    seen = Counter()
    try:
        for r in rows:
            key = (r["hand"], r["variant"], r["kind"])
            if r["kind"] == "held" or seen[key] >= per_kind:
                continue
            p = out / "pictures" / f"{r['hand']}_{r['variant']}_{r['kind']}_{seen[key]}.png"
            grasp_picture(r["file"], r["row"], p, size=360, cache=cache)
            seen[key] += 1
            made.append({"picture": str(p.relative_to(out)), "object": r["object"], "grasp": r["grasp"],
                         "hand": r["hand"], "variant": r["variant"], "kind": r["kind"], "fingers": r["fingers"]})
    finally:
        close_cache(cache)
    return made


DIRS = ("+x", "+y", "+z", "-x", "-y", "-z")


def markdown(prov, protocol, results, pics):
    lines = ["# failure_kinds.py", "", C.provenance_md(prov), "",
             f"Protocol '{protocol}'. Kinds in % of the failed grasps; fingers: the median number of fingers "
             "(the palm counts as one) touching the object once the fingers have closed.", "",
             "| hand | variant | grasps | held | " + " | ".join(KINDS) +
             " | fingers held / failed | closing moved it, mm held / failed | first push that dislodged it |",
             "|" + " --- |" * (4 + len(KINDS) + 3)]
    for s in results:
        nf = max(s["failed"], 1)
        kinds = " | ".join(f"{100 * s['kinds'][k] / nf:.0f}" for k in KINDS)
        fp = ", ".join(f"{DIRS[int(k)]} {v}" for k, v in s["first_push"].items())

        def f(x, fmt="{:.0f}"):
            return "-" if x is None or not np.isfinite(x) else fmt.format(x)
        lines.append(f"| {s['hand']} | {s['variant']} | {s['grasps']} | {100 * s['held'] / max(s['grasps'], 1):.1f} % | "
                     f"{kinds} | {f(s['fingers_held_median'], '{:g}')} / {f(s['fingers_failed_median'], '{:g}')} | "
                     f"{f(s['grasp_disp_mm_held_median'])} / {f(s['grasp_disp_mm_failed_median'])} | {fp} |")
    if pics:
        lines += ["", "Pictures (the planned grasp):", ""]
        lines += [f"- [{p['picture']}]({p['picture']}): {p['hand']} {p['variant']}, {p['object']} grasp {p['grasp']}, "
                  f"{p['kind']}, touching after closing: {', '.join(p['fingers']) or 'nothing'}" for p in pics]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    C.add_run_arguments(ap)
    ap.add_argument("--touch", type=float, default=0.001, metavar="M",
                    help="a body touches the object within this distance (m)")
    ap.add_argument("--pictures", type=int, default=0, metavar="K", help="pictures of K grasps per kind")
    ap.add_argument("--out", default=None, help="output folder (default: --run)")
    args = ap.parse_args(argv)
    if (args.grasps is not None and args.grasps < 1) or args.pictures < 0 or not args.touch > 0:
        ap.error("--grasps >= 1, --pictures >= 0 and --touch > 0")
    prov = C.provenance("failure_kinds.py", argv)
    runs = C.select_runs(Path(args.run), args.hands, args.variants)
    rows = analyse(runs, args.protocol, args.grasps, args.touch)
    if not rows:
        raise SystemExit(f"{args.run}: no grasps to replay")
    out = Path(args.out or args.run)
    results = summarise(rows)
    pics = pictures(rows, out, args.pictures) if args.pictures else []
    keep = [{k: v for k, v in r.items() if k not in ("file",)} for r in rows]
    C.write_report(out, "failure_kinds", {"provenance": prov, "run": Path(args.run).name, "protocol": args.protocol,
                                          "touch_m": args.touch, "results": results, "pictures": pics,
                                          "grasps": keep}, markdown(prov, args.protocol, results, pics))
    return 0


if __name__ == "__main__":
    sys.exit(main())
