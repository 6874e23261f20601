"""``g4g generate``: training data, many objects x many grasps, resumable and shardable."""
from __future__ import annotations

import sys


def _parse_shard(s: str):
    try:
        i, n = (int(x) for x in s.split("/"))
    except ValueError:
        raise ValueError(f"--shard {s!r}: expected I/N, e.g. 0/8") from None
    if n < 1 or not 0 <= i < n:
        raise ValueError(f"--shard {s!r}: need 0 <= I < N")
    return i, n


def cmd_generate(args) -> int:
    from g4g_torch.cli.common import check_device, emit, parse_options
    from g4g_torch.data.generate import GenerateConfig, generate

    check_device(args.device)
    solver = parse_options(args.solver, "--solver")
    if args.points is not None:
        solver["num_points"] = args.points
    if args.p2_starts:
        solver["p2.starts"] = args.p2_starts
    if args.rounds:
        solver["ibr.T"] = args.rounds
    if args.threads is not None:
        if args.threads < 1:
            raise ValueError(f"--threads must be >= 1, got {args.threads}")
        solver["threads"] = args.threads
    cfg = GenerateConfig(robot=args.robot, objects=args.objects, grasps_per_object=args.grasps_per_object,
                         batch_size=args.batch_size, solve_batch=args.solve_batch, seed=args.seed, method=args.method, label_sim=args.label_sim,
                         format=args.format, store_points=args.store_points, scale=args.scale, solver=solver,
                         device=args.device, sim=parse_options(args.sim, "--sim"),
                         certify_starts=args.certify_starts, certify_contact_tol=args.certify_contact_tol,
                         allow_large=args.allow_large)
    shard = _parse_shard(args.shard) if args.shard else None
    try:
        res = generate(cfg, args.out, shard=shard, resume=args.resume, ray_address=args.ray,
                       ray_tasks=args.ray_tasks, tensorboard=args.tensorboard, progress=not args.no_progress)
    except KeyboardInterrupt:
        sys.stderr.write(f"g4g generate: interrupted; the chunks written are complete: rerun with --resume "
                         f"to continue into {args.out}\n")
        return 130
    for f in res.failed:
        sys.stderr.write(f"g4g generate: skipped object {f['id']} ({f['source']}): {f['error']}\n")
    d = dict(vars(res))
    d["grasps_per_second"] = res.grasps_per_second
    emit(d, args.json, res.summary())
    return 0


def register(subparsers):
    p = subparsers.add_parser(
        "generate", help="training data: grasps of many objects into resumable chunk files",
        description="Synthesise --grasps-per-object grasps of each object into OUT/grasps/<object>/chunk_*.npz "
                    "(pickle-free) with OUT/config.json and OUT/manifest.json. Interrupted runs continue with "
                    "--resume; the same seed gives the same files whatever the sharding.")
    p.add_argument("--robot", required=True, help="a shipped robot's name or a config.yaml path")
    p.add_argument("--objects", default="builtin",
                   help="a folder of meshes (flat, or one subfolder per object as CMapDataset), 'builtin', "
                        "a comma-separated list of built-in names / mesh paths, or a text file of them")
    p.add_argument("--grasps-per-object", type=int, required=True, help="grasps per object (N)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--method", choices=["game", "player1"], default="game")
    p.add_argument("--batch-size", type=int, default=8, help="grasps per chunk file (and per solve, without --solve-batch)")
    p.add_argument("--solve-batch", type=int, default=None, metavar="N",
                   help="grasps solved at once across objects (chunks stay --batch-size): the game "
                        "runs on N slots, a finished grasp's slot taking the next one; Player1 packs "
                        "chunks into solves of at most N. Needs the default inner solver (not --solver "
                        "al.inner_solver=torch), with which the data do not depend on it")
    p.add_argument("--label-sim", action="store_true", help="label each grasp by simulation (g4g_torch.sim.evaluate)")
    p.add_argument("--sim", action="append", metavar="KEY=VALUE", help="a SimConfig field (repeatable)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--shard", default=None, metavar="I/N", help="only the I-th of N blocks of (object, chunk) units")
    p.add_argument("--resume", action="store_true", help="continue the run in --out (same config)")
    p.add_argument("--format", choices=["npz", "hdf5"], default="npz")
    p.add_argument("--store-points", action="store_true", help="also store each grasp's object point cloud")
    p.add_argument("--certify-starts", type=int, default=0,
                   help="label each grasp with the firm-grasp certificate, this many Player 2 starts (0: no)")
    p.add_argument("--certify-contact-tol", type=float, default=0.0, metavar="M",
                   help="the certificate's contact tolerance in m (0: the paper's touching contacts)")
    p.add_argument("--scale", type=float, default=1.0,
                   help="scale of mesh files to metres (0.001 for millimetres, 0.01 for centimetres)")
    p.add_argument("--allow-large", action="store_true",
                   help="grasp objects larger than 0.5 m (MAX_OBJECT_EXTENT) after --scale; by default such an "
                        "object is skipped with an error (nearly always a mesh in mm or cm read as metres)")
    p.add_argument("--device", default="cpu", help="cpu or cuda")
    p.add_argument("--points", type=int, default=None, help="object points per grasp (default 512)")
    p.add_argument("--p2-starts", type=int, default=None, help="Player 2's start twists")
    p.add_argument("--rounds", type=int, default=None, help="IBR rounds T (default 10)")
    p.add_argument("--solver", action="append", metavar="KEY=VALUE",
                   help="any other GraspSolverCfg field, dotted for a group's (ibr., al., p1., p2.), "
                        "e.g. al.inner_iters=10 (repeatable)")
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads per solve (default 1)")
    p.add_argument("--tensorboard", default=None, help="log per-chunk scalars to this TensorBoard folder")
    p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                   help="run the units as Ray tasks: alone, a local Ray instance; or an address (auto, ray://...)")
    p.add_argument("--ray-tasks", type=int, default=None, help="number of Ray tasks (default: the cluster's CPUs)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON document")
    p.set_defaults(func=cmd_generate)
