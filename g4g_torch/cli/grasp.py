"""``g4g grasp``: synthesise grasps of one object into a grasp file."""
from __future__ import annotations

import logging

from g4g_torch.cli.common import add_solver_args, check_device, emit, set_threads, solver_cfg

logger = logging.getLogger("g4g_torch")


def cmd_grasp(args) -> int:
    import numpy as np

    from g4g_torch import __version__
    from g4g_torch.data.schema import save_grasps
    from g4g_torch.objects import load_object
    from g4g_torch.solver import GraspSolver, certify_escapes

    check_device(args.device)
    threads = set_threads(args.threads)
    if args.num < 1:
        raise ValueError(f"--num must be >= 1, got {args.num}")
    if not args.certify_contact_tol >= 0:
        raise ValueError(f"--certify-contact-tol must be >= 0 (m), got {args.certify_contact_tol}")
    obj = load_object(args.object, scale=args.scale, allow_large=args.allow_large)  # before any solve
    cfg = solver_cfg(args)
    solver = GraspSolver(args.robot, cfg)
    logger_cb = None
    if args.tensorboard:
        from g4g_torch.viz.tb import RoundLogger

        if args.tensorboard_images < 0:
            raise ValueError(f"--tensorboard-images {args.tensorboard_images}: must be >= 0")
        logger_cb = RoundLogger(args.tensorboard, tag=f"{solver.hand.name}/{obj.name}/{cfg.method}",
                                images=min(args.tensorboard_images, args.num), hand_cfg=solver.hand.config, obj=obj)
    logger.info("%s: %d grasps of %s (%s, %d threads)", solver.hand.name, args.num, obj.name, cfg.method, threads)
    res = solver.solve(obj, num_grasps=args.num, seed=args.seed, on_round=logger_cb)
    if logger_cb is not None:
        logger_cb.close()
    escape = escape_n = None
    cert_tol = args.certify_contact_tol
    if args.certify_starts > 0:
        escape, escape_n = (e.numpy() for e in certify_escapes(solver.hand, res, starts=args.certify_starts,
                                                               contact_tol=cert_tol))
    if args.out:
        save_grasps(args.out, res, solver.hand, obj, solver.cfg, escape=escape, version=__version__,
                    escape_contact_tol=cert_tol, escape_normalised=escape_n)
        logger.info("wrote %s", args.out)
    def finite(x):
        return float(x) if np.isfinite(x) else None  # JSON has no infinity: null

    summary = {
        "robot": res.robot, "object": obj.name, "method": cfg.method, "num": res.num,
        "status_counts": res.status_counts(), "seconds": res.seconds,
        "grasps_per_second": res.num / res.seconds, "seconds_per_grasp": res.seconds / res.num,
        "escape_median": None if escape is None else finite(np.median(escape)),
        "firm_fraction": None if escape is None else float(np.mean(escape < cfg.ibr.eps)),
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
               f"firm {np.mean(escape < cfg.ibr.eps):.0%}"))
    emit(summary, args.json, text)
    return 0


def register(subparsers):
    g = subparsers.add_parser("grasp", help="synthesise grasps of one object")
    add_solver_args(g)
    g.add_argument("--object", required=True, help="a built-in object's name or a mesh file")
    g.add_argument("--scale", type=float, default=1.0,
                   help="scale of a mesh file to metres (0.001 for millimetres, 0.01 for centimetres)")
    g.add_argument("--allow-large", action="store_true",
                   help="grasp an object larger than 0.5 m (MAX_OBJECT_EXTENT) after --scale; refused by "
                        "default, as it is nearly always a mesh in mm or cm read as metres")
    g.add_argument("--num", type=int, default=8, help="number of grasps")
    g.add_argument("--out", default=None,
                   help="write the grasps to this grasp file: .npz (pickle-free), or .h5 for hdf5 (docs/formats.md)")
    g.add_argument("--tensorboard", default=None, help="log the game to this TensorBoard folder")
    g.add_argument("--tensorboard-images", type=int, default=2, metavar="N",
                   help="with --tensorboard: also a MuJoCo render of games 0..N-1 every round (default 2; 0: none)")
    g.add_argument("--certify-starts", type=int, default=64,
                   help="start twists of the firm-grasp certificate (0: skip it)")
    g.add_argument("--certify-contact-tol", type=float, default=0.0, metavar="M",
                   help="the certificate's contact tolerance in m (default 0: the paper's touching "
                        "contacts): contacts within it of the object block escapes")
    g.set_defaults(func=cmd_grasp)
