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
    """KEY=VALUE strings to a dict (values parsed as JSON where they are, else strings)."""
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ValueError(f"{flag} {it!r}: expected KEY=VALUE")
        k, v = it.split("=", 1)
        try:
            out[k.strip()] = json.loads(v)
        except json.JSONDecodeError:
            out[k.strip()] = v
    return out



def solver_cfg(args):
    from g4g_torch.solver import GraspSolverCfg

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
        extra = parse_options(args.solver, "--solver")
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
