"""``g4g bench``: time the solver at its default settings."""
from __future__ import annotations

import logging

from g4g_torch.cli.common import add_solver_args, check_device, emit, set_threads, solver_cfg

logger = logging.getLogger("g4g_torch")


def _bench_worker(robot, cfg, objects, batch, seed, threads, barrier, queue, allow_large=False):
    """One bench process: warm up, wait for the others, then solve every object once."""
    import time

    import torch

    from g4g_torch.objects import load_object
    from g4g_torch.solver import GraspSolver

    try:
        torch.set_num_threads(threads)
        objs = [(name, load_object(name, allow_large=allow_large)) for name in objects]  # bad objects first
        solver = GraspSolver(robot, cfg)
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

    check_device(args.device)
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.batch < 1:
        raise ValueError(f"--batch must be >= 1, got {args.batch}")
    threads = set_threads(args.threads)
    cfg = solver_cfg(args)
    objects = args.objects.split(",")
    W = args.workers
    if W == 1:  # in this process
        q: "queue_mod.Queue" = queue_mod.Queue()
        _bench_worker(args.robot, cfg, objects, args.batch, args.seed, threads, None, q, args.allow_large)
        t_wall = None
        outs = [q.get()]
    else:  # W processes, one per core; each solves every object (seeds differ), timed together
        ctx = mp.get_context("spawn")
        barrier, q = ctx.Barrier(W + 1), ctx.Queue()
        procs = [ctx.Process(target=_bench_worker, args=(args.robot, cfg, objects, args.batch,
                                                         args.seed + 1000 * w, threads, barrier, q,
                                                         args.allow_large))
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
    emit(out, args.json, f"{out['robot']} ({cfg.method}, batch {args.batch}, {threads} threads, {W} workers): "
                          f"{out['seconds_per_grasp']:.3f} s per grasp, {out['grasps_per_second']:.2f} grasps/s")
    return 0


def register(subparsers):
    b = subparsers.add_parser("bench", help="time the solver at its default settings")
    add_solver_args(b)
    b.add_argument("--batch", type=int, default=8, help="grasps per solve")
    b.add_argument("--workers", type=int, default=1,
                   help="processes, one per core; each solves every object once (its own seeds), and "
                        "seconds_per_grasp is their wall time over all their grasps")
    b.add_argument("--objects", default="cube_small,cylinder_can,mug",
                   help="comma-separated built-in objects or mesh files")
    b.add_argument("--allow-large", action="store_true",
                   help="accept objects larger than 0.5 m (MAX_OBJECT_EXTENT); refused by default")
    b.set_defaults(func=cmd_bench)
