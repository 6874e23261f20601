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

    hand = HandModel(args.name)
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

    hand = HandModel(args.name)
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


def _set_threads(n: Optional[int]) -> int:
    import torch

    if n is not None:
        if n < 1:
            raise ValueError(f"--threads must be >= 1, got {n}")
        torch.set_num_threads(n)
    return torch.get_num_threads()


def _solver_cfg(args):
    from .solver import GraspSolverCfg

    kw = dict(method=args.method, device=args.device, num_points=args.points, threads=args.threads)
    if getattr(args, "p2_starts", None):
        kw["p2_starts"] = args.p2_starts
    if getattr(args, "memory", None):
        kw["p1_memory"] = args.memory
    if getattr(args, "rounds", None):
        kw["T"] = args.rounds
    if getattr(args, "interior_points", None):
        kw["interior_points"] = args.interior_points
    extra = {}
    if getattr(args, "solver", None):
        from .cli_generate import _parse_options

        extra = _parse_options(args.solver, "--solver")
    known = set(GraspSolverCfg.__dataclass_fields__) - set(kw)
    bad = [k for k in extra if k not in known]
    if bad:
        raise ValueError(f"--solver {bad[0]}: not a GraspSolverCfg field to set here "
                         f"(its own flag sets it, or it does not exist); fields: {', '.join(sorted(known))}")
    if "escape_fractions" in extra and isinstance(extra["escape_fractions"], list):
        extra["escape_fractions"] = tuple(extra["escape_fractions"])
    try:
        return GraspSolverCfg(**kw, **extra)
    except (TypeError, ValueError) as e:  # a value of the wrong kind, e.g. a string for a number
        if not extra:
            raise
        given = " ".join(f"{k}={v!r}" for k, v in extra.items())
        raise ValueError(f"--solver {given}: {e}") from None


def _check_device(device: str):
    import torch

    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(f"--device {device}: CUDA is not available in this torch build")


def cmd_grasp(args) -> int:
    import numpy as np

    from . import __version__
    from .io import save_grasps
    from .objects import load_object
    from .solver import GraspSolver, certify

    _check_device(args.device)
    threads = _set_threads(args.threads)
    if args.num < 1:
        raise ValueError(f"--num must be >= 1, got {args.num}")
    if args.certify_contact_tol is not None and not args.certify_contact_tol >= 0:
        raise ValueError(f"--certify-contact-tol must be >= 0 (m), got {args.certify_contact_tol}")
    obj = load_object(args.object, scale=args.scale)
    cfg = _solver_cfg(args)
    solver = GraspSolver(args.robot, cfg)
    logger_cb = None
    if args.tensorboard:
        from .tb import RoundLogger

        logger_cb = RoundLogger(args.tensorboard, tag=f"{solver.hand.name}/{obj.name}/{cfg.method}")
    logger.info("%s: %d grasps of %s (%s, %d threads)", solver.hand.name, args.num, obj.name, cfg.method, threads)
    res = solver.solve(obj, num_grasps=args.num, seed=args.seed, on_round=logger_cb)
    if logger_cb is not None:
        logger_cb.close()
    escape = None
    cert_tol = cfg.contact_tol if args.certify_contact_tol is None else args.certify_contact_tol
    if args.certify_starts > 0:
        escape = certify(solver.hand, res, starts=args.certify_starts, contact_tol=cert_tol).numpy()
    if args.out:
        save_grasps(args.out, res, solver.hand, obj, solver.cfg, escape=escape, version=__version__,
                    escape_contact_tol=cert_tol)
        logger.info("wrote %s", args.out)
    def finite(x):
        return float(x) if np.isfinite(x) else None  # JSON has no infinity: null

    summary = {
        "robot": res.robot, "object": obj.name, "method": cfg.method, "num": res.num,
        "status_counts": res.status_counts(), "seconds": res.seconds,
        "grasps_per_second": res.num / res.seconds, "seconds_per_grasp": res.seconds / res.num,
        "escape_median": None if escape is None else finite(np.median(escape)),
        "firm_fraction": None if escape is None else float(np.mean(escape < cfg.ibr_eps)),
        "certificate_contact_tol": None if escape is None else cert_tol,
        "stuck": None if escape is None else int(np.sum(~np.isfinite(escape))),
        "samples": [{"root_pose": res.root_pos[i].tolist() + res.root_quat[i].tolist(),
                     "joint_angles": res.joint_dict(i), "status": res.status[i],
                     "escape": None if escape is None else finite(escape[i]),
                     "J": float(res.J[i]), "penetration_m": float(res.violation["nominal"][i])}
                    for i in range(res.num)],
    }
    text = (f"{res.robot} / {obj.name} / {cfg.method}: {res.num} grasps in {res.seconds:.1f} s "
            f"({res.seconds / res.num:.2f} s per grasp); status {res.status_counts()}"
            + ("" if escape is None else f"; certificate escape median {np.median(escape):.4g}, "
               f"firm {np.mean(escape < cfg.ibr_eps):.0%}"))
    _emit(summary, args.json, text)
    return 0


def _bench_worker(robot, cfg, objects, batch, seed, threads, barrier, queue):
    """One bench process: warm up, wait for the others, then solve every object once."""
    import time

    import torch

    from .objects import load_object
    from .solver import GraspSolver

    try:
        torch.set_num_threads(threads)
        solver = GraspSolver(robot, cfg)
        objs = [(name, load_object(name)) for name in objects]
        # warm-up: the first solve pays one-off import, allocation and compile costs (2 grasps:
        # torch.compile traces batch size 1 on its own)
        solver.solve(objs[0][1], num_grasps=2, seed=999)
    except Exception as e:  # noqa: BLE001 - reported by the parent
        if barrier is not None:
            barrier.abort()
        queue.put(("error", f"{type(e).__name__}: {e}"))
        return
    if barrier is not None:
        barrier.wait()
    per_object = {}
    for name, obj in objs:
        c0 = time.process_time()
        res = solver.solve(obj, num_grasps=batch, seed=seed)
        per_object[name] = {"seconds": res.seconds, "cpu_seconds": time.process_time() - c0, "grasps": res.num,
                            "status_counts": res.status_counts()}
        logger.info("%s: %.2f s for %d grasps", name, res.seconds, res.num)
    queue.put(("ok", {"robot": solver.hand.name, "device": str(solver.device), "objects": per_object}))


def cmd_bench(args) -> int:
    import multiprocessing as mp
    import queue as queue_mod
    import threading
    import time

    _check_device(args.device)
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.batch < 1:
        raise ValueError(f"--batch must be >= 1, got {args.batch}")
    threads = _set_threads(args.threads)
    cfg = _solver_cfg(args)
    objects = args.objects.split(",")
    W = args.workers
    if W == 1:  # in this process
        q: "queue_mod.Queue" = queue_mod.Queue()
        _bench_worker(args.robot, cfg, objects, args.batch, args.seed, threads, None, q)
        t_wall = None
        outs = [q.get()]
    else:  # W processes, one per core; each solves every object (seeds differ), timed together
        ctx = mp.get_context("spawn")
        barrier, q = ctx.Barrier(W + 1), ctx.Queue()
        procs = [ctx.Process(target=_bench_worker, args=(args.robot, cfg, objects, args.batch,
                                                         args.seed + 1000 * w, threads, barrier, q))
                 for w in range(W)]
        for p in procs:
            p.start()
        try:
            barrier.wait()
        except threading.BrokenBarrierError:
            pass
        t0 = time.perf_counter()
        outs = [q.get() for _ in procs]
        t_wall = time.perf_counter() - t0
        for p in procs:
            p.join()
    errors = [o[1] for o in outs if o[0] == "error"]
    if errors:
        raise ValueError(f"bench: {errors[0]}")
    runs = [o[1] for o in outs]
    total_n = sum(v["grasps"] for r in runs for v in r["objects"].values())
    total_s = sum(v["seconds"] for r in runs for v in r["objects"].values())
    total_cpu = sum(v["cpu_seconds"] for r in runs for v in r["objects"].values())
    wall = total_s if t_wall is None else t_wall
    per_object = {}  # summed over the workers
    for r in runs:
        for name, v in r["objects"].items():
            acc = per_object.setdefault(name, {"seconds": 0.0, "cpu_seconds": 0.0, "grasps": 0, "status_counts": {}})
            for k in ("seconds", "cpu_seconds", "grasps"):
                acc[k] += v[k]
            for st, n in v["status_counts"].items():
                acc["status_counts"][st] = acc["status_counts"].get(st, 0) + n
    out = {"robot": runs[0]["robot"], "method": cfg.method, "batch": args.batch, "threads": threads,
           "workers": W, "objects": per_object,
           "grasps": total_n, "seconds": wall,
           "grasps_per_second": total_n / wall, "seconds_per_grasp": wall / total_n,
           "cpu_seconds_per_grasp": total_cpu / total_n,
           "device": runs[0]["device"], "dtype": cfg.dtype}
    _emit(out, args.json, f"{out['robot']} ({cfg.method}, batch {args.batch}, {threads} threads, {W} workers): "
                          f"{out['seconds_per_grasp']:.3f} s per grasp, {out['grasps_per_second']:.2f} grasps/s")
    return 0


def cmd_viz(args) -> int:
    from .render import draw_grasp

    if not str(args.out).lower().endswith(".png"):
        raise ValueError(f"--out {args.out}: only .png output is supported")
    draw_grasp(args.file, args.index, args.out)
    _emit({"out": str(args.out), "index": args.index}, args.json, f"wrote {args.out}")
    return 0


def _add_solver_args(p):
    p.add_argument("--robot", required=True, help="a shipped robot's name or a config.yaml path")
    p.add_argument("--method", choices=["game", "player1"], default="game")
    p.add_argument("--device", default="cpu", help="cpu or cuda")
    p.add_argument("--points", type=int, default=512, help="object points per grasp")
    p.add_argument("--p2-starts", type=int, default=None, help="Player 2's start twists")
    p.add_argument("--memory", type=int, default=None, help="past escapes Player 1 blocks at once")
    p.add_argument("--rounds", type=int, default=None, help="IBR rounds T (default 10)")
    p.add_argument("--interior-points", type=int, default=None,
                   help="points inside the object per grasp, for the collision terms (default 0)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1,
                   help="torch CPU threads (default 1: the tensors are small, one thread is fastest)")
    p.add_argument("--solver", action="append", metavar="KEY=VALUE",
                   help="any other GraspSolverCfg field, e.g. p1_warm_start=true (repeatable)")
    p.add_argument("--json", action="store_true")


#: modules that each add one subcommand through ``register(subparsers)``
_SUBCOMMAND_MODULES: List[str] = ["cli_generate", "cli_eval"]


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

    g = sub.add_parser("grasp", help="synthesise grasps of one object")
    _add_solver_args(g)
    g.add_argument("--object", required=True, help="a built-in object's name or a mesh file")
    g.add_argument("--scale", type=float, default=1.0, help="scale of a mesh file (to metres)")
    g.add_argument("--num", type=int, default=8, help="number of grasps")
    g.add_argument("--out", default=None, help="write the grasps to this .npz (pickle-free)")
    g.add_argument("--tensorboard", default=None, help="log the game to this TensorBoard folder")
    g.add_argument("--certify-starts", type=int, default=64,
                   help="start twists of the firm-grasp certificate (0: skip it)")
    g.add_argument("--certify-contact-tol", type=float, default=None, metavar="M",
                   help="the certificate's contact tolerance in m (default: the solver's contact_tol, "
                        "0 unless set): contacts within it of the object block escapes")
    g.set_defaults(func=cmd_grasp)

    b = sub.add_parser("bench", help="time the solver at its default settings")
    _add_solver_args(b)
    b.add_argument("--batch", type=int, default=8, help="grasps per solve")
    b.add_argument("--workers", type=int, default=1,
                   help="processes, one per core; each solves every object once (its own seeds), and "
                        "seconds_per_grasp is their wall time over all their grasps")
    b.add_argument("--objects", default="cube_small,cylinder_can,mug",
                   help="comma-separated built-in objects or mesh files")
    b.set_defaults(func=cmd_bench)

    v = sub.add_parser("viz", help="draw one grasp of a grasp file to a PNG (headless)")
    v.add_argument("file", help="a .npz written by g4g grasp --out")
    v.add_argument("--index", type=int, default=0)
    v.add_argument("--out", required=True, help="output .png")
    v.add_argument("--json", action="store_true")
    v.set_defaults(func=cmd_viz)

    o = sub.add_parser("objects", help="list the built-in objects")
    o.add_argument("--json", action="store_true")
    o.set_defaults(func=cmd_objects)
    for mod in _SUBCOMMAND_MODULES:
        import importlib

        importlib.import_module(f"{__package__}.{mod}").register(sub)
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

    errors = [ConfigError, ModelError, FileNotFoundError, ValueError]
    try:
        from .objects import ObjectError

        errors.append(ObjectError)
    except Exception:  # pragma: no cover - objects module missing its dependencies
        pass
    try:
        return int(args.func(args) or 0)
    except tuple(errors) as exc:
        if args.verbose:
            raise
        sys.stderr.write(f"g4g: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("g4g: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
