#!/usr/bin/env python
"""Paired comparisons of methods and solver variants, per hand, over a set of objects.

Every (hand, variant, seed) is one run of the package's generator (:func:`g4g_torch.data.generate.generate`)
into ``OUT/runs/<hand>/<variant>/seed_<S>/``: resumable (a rerun continues where it stopped and
refuses another configuration), shardable (``--shard I/N`` in N processes, then ``--report-only``),
each grasp labelled by the disturbance test of :mod:`g4g_torch.sim.evaluate` under both protocols
('dro': D(R,O)'s; 'strict') unless ``--no-sim``, and by the firm-grasp certificate with
``--certify-starts S``. Grasp k of object o is drawn from a seed of (seed, o) and k alone, so every
hand and variant starts that grasp from the same cloud and pose.

The report (``OUT/compare.json``, ``OUT/compare.md``) gives per hand and variant the grasps,
statuses, success rates, SRWP (the paper's: the share of objects on which a variant has the
highest success rate; ties count for every tied variant), the certificate's median |delta / eps|,
the firm share (escape < 1e-3) and the share at the eps box's corner (the grasp blocks nothing),
the solve seconds per grasp, the simulation's median seconds per grasp, and each variant's difference from ``--baseline`` with a 90 %
interval from a paired bootstrap over the solves (seed, object, chunk).

    # the game against Player1 on D(R,O)'s validate objects, in simulation
    python experiments/compare.py --objects $G4G_REFERENCE_DIR/objects/cmap/validate.txt --hands barrett,allegro \\
        --grasps 10 --out runs/validate
    # a solver variant against the default game, scored by the certificate only, two seeds
    python experiments/compare.py --methods game --variant margin0 p1.escape_margin=0 --baseline game \\
        --no-sim --certify-starts 32 --grasps 16 --seeds 1000,1100 --out runs/margin0
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

DEFAULT_OBJECTS = "cube_small,cylinder_can,mug,sphere,box_flat,bottle"
PROTOCOLS = ("dro", "strict")
_NAME = re.compile(r"^[A-Za-z0-9_.+\-]+$")


def make_parser():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output folder (the runs and the report)")
    ap.add_argument("--hands", default="barrett", help="comma-separated shipped hands or config paths")
    ap.add_argument("--objects", default=DEFAULT_OBJECTS,
                    help="as g4g generate: a folder of meshes, a list file (CMapDataset's train.txt / "
                         "validate.txt), 'builtin', or comma-separated built-in names / mesh paths "
                         f"(default: {DEFAULT_OBJECTS})")
    ap.add_argument("--grasps", type=int, default=10, help="grasps per object, hand and variant")
    ap.add_argument("--batch", type=int, default=None, help="grasps per solve (default: --grasps)")
    ap.add_argument("--solve-batch", type=int, default=None, metavar="N",
                    help="solve N grasps at once across objects (g4g generate --solve-batch: continuous "
                         "batching; the same grasps as without it bitwise in float64 with ATEN_CPU_CAPABILITY=default, "
                         "else to rounding that the game amplifies)")
    ap.add_argument("--seeds", default="0", help="comma-separated seeds; the solves of all seeds are pooled")
    ap.add_argument("--methods", default="game,player1", help="the methods, each a variant of its own name")
    ap.add_argument("--variant", nargs="+", action="append", default=[], metavar=("NAME", "KEY=VALUE"),
                    help="a solver variant: NAME and GraspSolverCfg fields as --solver takes them (method=player1 "
                         "for a Player1 variant; default game); repeatable")
    ap.add_argument("--solver", action="append", metavar="KEY=VALUE", help="a GraspSolverCfg field for every "
                    "variant, dotted for a group's (ibr.T=5, p1.rescue_scale=null; repeatable)")
    ap.add_argument("--sim", action="append", metavar="KEY=VALUE", help="a SimConfig field (repeatable)")
    ap.add_argument("--no-sim", action="store_true", help="no simulation labels")
    ap.add_argument("--certify-starts", type=int, default=0, help="label each grasp with the firm-grasp "
                    "certificate, this many Player 2 starts (0: no)")
    ap.add_argument("--certify-contact-tol", type=float, default=0.0, metavar="M",
                    help="the certificate's contact tolerance (m)")
    ap.add_argument("--scale", type=float, default=1.0, help="mesh units to metres (CMapDataset: 1)")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--baseline", default=None, help="the variant the others are compared with "
                    "(default: player1 if run, else the first variant)")
    ap.add_argument("--draws", type=int, default=2000, help="bootstrap draws")
    ap.add_argument("--shard", default=None, metavar="I/N", help="only the I-th of N blocks of every run's work")
    ap.add_argument("--report-only", action="store_true", help="only rebuild the report from OUT/runs")
    return ap


def variants(args, ap):
    """{name: (method, solver options)} in order; ap.error on bad input."""
    out = {}
    try:
        common = C.solver_options(args.solver, "--solver", method="game", device=args.device)
        for m in [m for m in args.methods.split(",") if m]:
            if m not in ("game", "player1"):
                ap.error(f"--methods: {m!r} is not game or player1")
            out[m] = (m, dict(common))
        for name, *items in args.variant:
            if not _NAME.match(name) or name in out:
                ap.error(f"--variant {name}: a new name of letters, digits and _.+- is needed")
            method = [i.split("=", 1)[1] for i in items if i.startswith("method=")]
            method = method[-1] if method else "game"
            if method not in ("game", "player1"):
                ap.error(f"--variant {name} method={method}: not game or player1")
            opts = C.solver_options([i for i in items if not i.startswith("method=")], f"--variant {name}",
                                    method=method, device=args.device)
            out[name] = (method, {**common, **opts})
    except ValueError as exc:
        ap.error(str(exc))
    if not out:
        ap.error("no variants: give --methods or --variant")
    return out


def run(args, ap, prov):
    from g4g_torch.data.generate import GenerateConfig, ResumeError, generate

    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
        shard = tuple(int(x) for x in args.shard.split("/")) if args.shard else None
    except ValueError:
        ap.error(f"--seeds {args.seeds!r} / --shard {args.shard!r}: integers (I/N for --shard)")
    if not seeds:
        ap.error("--seeds: none given")
    if shard is not None and (len(shard) != 2 or not 0 <= shard[0] < shard[1]):
        ap.error(f"--shard {args.shard}: I/N with 0 <= I < N")
    from g4g_torch.data.generate import resolve_objects

    try:
        resolve_objects(args.objects)
    except ValueError as exc:
        ap.error(f"--objects: {exc}")
    sim = {}
    if args.sim:
        from g4g_torch.sim.evaluate import SimConfig
        from g4g_torch.solver.options import parse_options

        try:
            sim = parse_options(args.sim, "--sim")
            SimConfig(**sim)
        except (TypeError, ValueError) as exc:
            ap.error(f"--sim: {exc}")
    vs = variants(args, ap)
    from g4g_torch.hand.config import load_hand_config
    from g4g_torch.hand.registry import resolve_robot_config

    hands = {}
    for h in [h for h in args.hands.split(",") if h]:
        try:
            hands[h] = load_hand_config(resolve_robot_config(h)).name
        except (OSError, ValueError) as exc:
            ap.error(f"--hands {h}: {exc}")
    def gen_cfg(hand, seed, method, opts):
        return GenerateConfig(robot=hand, objects=args.objects, grasps_per_object=args.grasps,
                              batch_size=min(args.batch or args.grasps, args.grasps), seed=seed,
                              method=method, label_sim=not args.no_sim, scale=args.scale, solver=opts,
                              device=args.device, sim=sim, certify_starts=args.certify_starts,
                              certify_contact_tol=args.certify_contact_tol, solve_batch=args.solve_batch)

    if not hands:
        ap.error("--hands: none given")
    for method, opts in vs.values():  # every variant's config is valid before anything is written
        try:
            gen_cfg(next(iter(hands)), seeds[0], method, opts)
        except ValueError as exc:
            ap.error(str(exc))
    out = Path(args.out)
    log = out / "commands.json"
    made = json.loads(log.read_text()) if log.is_file() else []
    C.write_text(log, json.dumps(made + [prov], indent=1) + "\n")
    for seed in seeds:
        for hand, hand_name in hands.items():
            for name, (method, opts) in vs.items():
                try:
                    cfg = gen_cfg(hand, seed, method, opts)
                    res = generate(cfg, out / "runs" / hand_name / name / f"seed_{seed}", shard=shard,
                                   resume=True, progress=sys.stderr.isatty())
                except ResumeError as exc:
                    raise SystemExit(f"compare: {exc}") from None
                except ValueError as exc:
                    ap.error(str(exc))
                print(f"{hand} {name} seed {seed}: {res.summary()}", file=sys.stderr, flush=True)
                for f in res.failed:
                    print(f"  skipped object {f['id']}: {f['error']}", file=sys.stderr)


# ----------------------------------------------------------------------------- the report


def _rate(rows, key):
    v = [r[key] for r in rows if key in r]
    return float(np.mean(v)) if v else None


def _median(rows, key):
    v = [r[key] for r in rows if key in r]
    return float(np.median(v)) if v else None


def _overrides(solver: dict) -> dict:
    """The run's solver settings (a run config's nested ``solver`` dict) that differ from
    GraspSolverCfg's defaults, by option key (``{"p1.rescue_scale": 100.0}``). ValueError for the
    flat dict of an older version (``W1``, ``T``, ...)."""
    from g4g_torch.solver import GraspSolverCfg
    from g4g_torch.solver.options import as_options, flat_keys

    flat = flat_keys(solver)
    if flat:
        raise ValueError(f"solver config written by an older g4g_torch, flat ({flat}): rebuild this report with "
                         f"the version that made the run")
    given = {}
    for k, v in solver.items():
        for name, value in (v.items() if isinstance(v, dict) else [(None, v)]):
            given[k if name is None else f"{k}.{name}"] = value
    default = json.loads(json.dumps(as_options(GraspSolverCfg(method=solver.get("method", "game"))), default=str))
    return {k: v for k, v in given.items() if k not in ("method", "threads") and default.get(k, v) != v}


def variant_stats(rows, expected):
    st = {"grasps": len(rows), "expected": expected, "complete": len(rows) == expected,
          "objects": len({r["object"] for r in rows}),
          "solves": len({(r["seed"], r["object"], r["chunk"]) for r in rows}),
          "status_counts": dict(Counter(r["status"] for r in rows).most_common()),
          "seconds_per_grasp": _rate(rows, "solve_seconds"),
          "sim_seconds_per_grasp_median": _median(rows, "sim_seconds"),
          "penetration_median_mm": 1e3 * np.median([r["penetration_m"] for r in rows]) if rows else None}
    for p in PROTOCOLS:
        st[f"success_{p}"] = _rate(rows, f"success_{p}")
    if rows and "sim_penetration_m" in rows[0]:
        st["sim_penetration_median_mm"] = 1e3 * _median(rows, "sim_penetration_m")
    if rows and "certificate_escape" in rows[0]:
        esc = np.array([r["certificate_escape"] for r in rows])
        esc_n = np.array([r["certificate_escape_normalised"] for r in rows])
        st.update(escape_normalised_median=float(np.median(esc_n)), firm_fraction=float(np.mean(esc < C.FIRM)),
                  corner_fraction=float(np.mean(esc_n >= C.CORNER * (1 - 1e-3))))
        if "success_dro" in rows[0]:  # the firm label against the simulation
            firm = [r for r in rows if r["certificate_escape"] < C.FIRM]
            rest = [r for r in rows if r["certificate_escape"] >= C.FIRM]
            st["success_by_firm"] = {p: {"firm": _rate(firm, f"success_{p}"), "others": _rate(rest, f"success_{p}")}
                                     for p in PROTOCOLS}
    per_obj = defaultdict(list)
    for r in rows:
        per_obj[r["object"]].append(r)
    st["per_object"] = {o: {"grasps": len(rs), **{f"success_{p}": _rate(rs, f"success_{p}") for p in PROTOCOLS},
                            "escape_normalised_median": _median(rs, "certificate_escape_normalised")}
                        for o, rs in sorted(per_obj.items())}
    return st


def srwp(hand_stats, protocol):
    """{variant: {srwp, srwp_sole}} over the objects every variant has (ties count for each)."""
    names = list(hand_stats)
    objs = set.intersection(*(set(s["per_object"]) for s in hand_stats.values()))
    win, sole = Counter(), Counter()
    for o in objs:
        rates = {v: hand_stats[v]["per_object"][o][f"success_{protocol}"] for v in names}
        best = max(rates.values())
        top = [v for v in names if rates[v] == best]
        win.update(top)
        if len(top) == 1:
            sole.update(top)
    n = max(len(objs), 1)
    return {v: {"srwp": win[v] / n, "srwp_sole": sole[v] / n} for v in names}


def build_report(out: Path, baseline=None, draws=2000, prov=None):
    """The report of the runs under ``out/runs``: ``out/compare.json`` and ``out/compare.md``."""
    out = Path(out)
    runs = C.run_dirs(out)
    if not runs:
        raise SystemExit(f"{out}: no runs yet (runs/<hand>/<variant>/seed_<S>/)")
    rows, expected, settings, failed = defaultdict(list), Counter(), {}, []
    for hand, variant, seed, d in runs:
        cfg = json.loads((d / "config.json").read_text())["config"]
        got = C.grasp_rows(d)
        for r in got:
            r["seed"] = seed
            r.pop("file")
        rows[hand, variant] += got
        expected[hand, variant] += len(cfg["objects"]) * cfg["grasps_per_object"]
        try:
            overrides = _overrides(cfg["solver"])
        except ValueError as exc:
            raise SystemExit(f"{d / 'config.json'}: {exc}") from None
        settings.setdefault(variant, {"method": cfg["solver"]["method"], "solver": overrides,
                                      "sim": cfg["sim"] if cfg["label_sim"] else None,
                                      "certify": cfg.get("certify")})
        for m in sorted(d.glob("manifest*.json")):
            failed += [{"hand": hand, "variant": variant, "seed": seed, **f}
                       for f in json.loads(m.read_text()).get("failed_objects", [])]
    names = list(dict.fromkeys(v for _, v, _, _ in runs))
    if baseline is None:
        baseline = "player1" if "player1" in names else names[0]
    if baseline not in names:
        raise SystemExit(f"--baseline {baseline}: not among the variants ({', '.join(names)})")
    names = [baseline] + [v for v in names if v != baseline]
    results = {}
    for hand in dict.fromkeys(h for h, _, _, _ in runs):
        hs = {v: variant_stats(rows[hand, v], expected[hand, v]) for v in names if (hand, v) in rows}
        base = rows.get((hand, baseline), [])
        for v, st in hs.items():
            if v == baseline or not base:
                continue
            cmp = {}
            for key, stat in (("success_dro", np.mean), ("success_strict", np.mean),
                              ("certificate_escape_normalised", np.median)):
                b, o = C.by_solve(base, key), C.by_solve(rows[hand, v], key)
                if b and o:
                    diff, lo, hi, n = C.paired_interval(b, o, stat, draws)
                    cmp[key] = {"difference": diff, "interval_90": [lo, hi], "paired_solves": n}
            st["vs_baseline"] = cmp
        if len(hs) > 1 and all(s.get("success_dro") is not None for s in hs.values()):
            for p in PROTOCOLS:
                for v, w in srwp(hs, p).items():
                    hs[v][f"srwp_{p}"] = w
        results[hand] = hs
    made = out / "commands.json"
    report = {"provenance": prov, "runs_made_by": json.loads(made.read_text()) if made.is_file() else [],
              "baseline": baseline, "draws": draws,
              "interval": "90 %, paired bootstrap over solves (seed, object, chunk)",
              "variants": settings, "failed_objects": failed, "results": results}
    C.write_report(out, "compare", report, markdown(report))
    return report


def _pct(x):
    return "–" if x is None else f"{100 * x:.1f} %"


def _diff(st, key, scale=100.0, fmt="{:+.1f}"):
    c = st.get("vs_baseline", {}).get(key)
    if not c:
        return ""
    values = (scale * x + 0.0 for x in (c["difference"], *c["interval_90"]))  # + 0.0: no "-0.0"
    return (fmt + " (" + fmt + ", " + fmt + ")").format(*values)


def markdown(rep):
    lines = ["# compare.py", ""]
    if rep["provenance"]:
        lines += [C.provenance_md(rep["provenance"]), ""]
    for p in rep["runs_made_by"]:
        lines.append(f"- grasps made by `{p['command']}` (commit `{p['commit']}`, {p['date']})")
    lines += ["", f"Baseline: `{rep['baseline']}`; differences with {rep['interval']}.", ""]
    for v, s in rep["variants"].items():
        lines.append(f"- `{v}`: method {s['method']}, solver {json.dumps(s['solver']) if s['solver'] else 'defaults'}")
    for hand, hs in rep["results"].items():
        any_st = next(iter(hs.values()))
        sim, cert = any_st.get("success_dro") is not None, "escape_normalised_median" in any_st
        head = ["variant", "grasps", "statuses"]
        if sim:
            head += ["dro", "Δ dro (points)", "strict", "Δ strict (points)", "SRWP dro / strict"]
        if cert:
            head += ["median \\|δ/ε\\|", "Δ median", "firm", "at the corner"]
        head += ["s/grasp"] + (["sim s/grasp (median)", "sim penetration, mm (median)"] if sim else [])
        lines += ["", f"## {hand}", "", "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
        for v, st in hs.items():
            cells = [v, f"{st['grasps']}" + ("" if st["complete"] else f" of {st['expected']}"),
                     ", ".join(f"{k} {n}" for k, n in st["status_counts"].items())]
            if sim:
                sr = " / ".join(f"{100 * st[f'srwp_{p}']['srwp']:.0f} %" for p in PROTOCOLS) if "srwp_dro" in st else ""
                cells += [_pct(st["success_dro"]), _diff(st, "success_dro"), _pct(st["success_strict"]),
                          _diff(st, "success_strict"), sr]
            if cert:
                cells += [f"{st['escape_normalised_median']:.3f}",
                          _diff(st, "certificate_escape_normalised", 1.0, "{:+.3f}"),
                          _pct(st["firm_fraction"]), _pct(st["corner_fraction"])]
            spg = st["seconds_per_grasp"]
            cells.append("" if spg is None else f"{spg:.2f}")
            if sim:
                ss, sp = st.get("sim_seconds_per_grasp_median"), st.get("sim_penetration_median_mm")
                cells += ["" if ss is None else f"{ss:.1f}", "" if sp is None else f"{sp:.2f}"]
            lines.append("| " + " | ".join(cells) + " |")
    if rep["failed_objects"]:
        lines += ["", "Objects skipped:"] + [f"- {f['hand']} {f['variant']} seed {f['seed']}: {f['id']}: {f['error']}"
                                             for f in rep["failed_objects"]]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = make_parser()
    args = ap.parse_args(argv)
    if args.grasps < 1 or any(v is not None and v < 1 for v in (args.batch, args.solve_batch)) or args.draws < 1:
        ap.error("--grasps, --batch, --solve-batch and --draws must be >= 1")
    prov = C.provenance("compare.py", argv)
    if not args.report_only:
        run(args, ap, prov)
    build_report(Path(args.out), args.baseline, args.draws, prov)
    return 0


if __name__ == "__main__":
    sys.exit(main())
