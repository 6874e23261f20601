"""What the subcommands share: output, threads, devices and the solver options."""
from __future__ import annotations

import json
import logging
import sys
from typing import Optional

logger = logging.getLogger("g4g_torch")


def emit(obj, as_json: bool, text: str):
    if as_json:
        sys.stdout.write(json.dumps(obj, indent=2, default=float) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
    sys.stdout.flush()


def set_threads(n: Optional[int]) -> int:
    import torch

    if n is not None:
        if n < 1:
            raise ValueError(f"--threads must be >= 1, got {n}")
        torch.set_num_threads(n)
    return torch.get_num_threads()


def parse_options(items, flag):
    """KEY=VALUE strings to a dict (:func:`g4g_torch.solver.options.parse_options`)."""
    from g4g_torch.solver.options import parse_options as parse

    return parse(items, flag)


def solver_cfg(args):
    """The GraspSolverCfg of a subcommand's solver flags (:func:`add_solver_args`): each flag sets
    its field, ``--solver KEY=VALUE`` any other (dotted for a group's field, ``p1.rescue_scale``;
    checked by :mod:`g4g_torch.solver.options`)."""
    from g4g_torch.solver.options import solver_cfg as make

    kw = dict(method=args.method, device=args.device, num_points=args.points, threads=args.threads)
    if getattr(args, "p2_starts", None):
        kw["p2.starts"] = args.p2_starts
    if getattr(args, "rounds", None):
        kw["ibr.T"] = args.rounds
    return make(parse_options(getattr(args, "solver", None), "--solver"), "--solver", **kw)


def check_device(device: str):
    import torch

    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(f"--device {device}: CUDA is not available in this torch build")


def add_solver_args(p):
    p.add_argument("--robot", required=True, help="a shipped robot's name or a config.yaml path")
    p.add_argument("--method", choices=["game", "player1"], default="game")
    p.add_argument("--device", default="cpu", help="cpu or cuda")
    p.add_argument("--points", type=int, default=512, help="object points per grasp")
    p.add_argument("--p2-starts", type=int, default=None, help="Player 2's start twists")
    p.add_argument("--rounds", type=int, default=None, help="IBR rounds T (default 10)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1,
                   help="torch CPU threads (default 1: the tensors are small, one thread is fastest)")
    p.add_argument("--solver", action="append", metavar="KEY=VALUE",
                   help="any other GraspSolverCfg field, dotted for a group's (ibr., al., p1., p2.), "
                        "e.g. p1.rescue_scale=null or dtype=float64 (repeatable)")
    p.add_argument("--json", action="store_true")
