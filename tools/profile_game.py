#!/usr/bin/env python
"""Where does a game's time go? Times Player 1 and Player 2, splits the L-BFGS inner solves by
the share of the batch still running in them, counts how Player 1's solves end (outer steps
taken, answers left inside the object), and prints the top functions.

    python tools/profile_game.py --robot barrett --object cube_small --num 8 --rounds 3 [--dtype float64]
        [--solver KEY=VALUE ...]   (GraspSolverCfg fields, dotted for a group's, as g4g grasp --solver)
"""
import argparse
import cProfile
import io
import pstats
import sys
import time


def main(argv=None) -> int:
    import torch

    from g4g_torch.game import players
    from g4g_torch.objects import load_object
    from g4g_torch.solver import GraspSolver

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="barrett")
    ap.add_argument("--object", default="cube_small")
    ap.add_argument("--num", type=int, default=8)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--method", choices=["game", "player1"], default="game")
    ap.add_argument("--dtype", choices=["float64", "float32"], default=None,
                    help="the solver's precision (default: GraspSolverCfg's, float32)")
    ap.add_argument("--top", type=int, default=12)
    ap.add_argument("--solver", action="append", metavar="KEY=VALUE", help="a GraspSolverCfg field (repeatable)")
    args = ap.parse_args(argv)
    from g4g_torch.solver.options import parse_options, solver_cfg

    try:
        fixed = {"method": args.method, "ibr.T": args.rounds}
        if args.dtype is not None:
            fixed["dtype"] = args.dtype
        cfg = solver_cfg(parse_options(args.solver, "--solver"), "--solver", **fixed)
    except ValueError as e:
        print(f"profile_game: {e}", file=sys.stderr)
        return 2
    solver = GraspSolver(args.robot, cfg)
    obj = load_object(args.object)
    solver.solve(obj, num_grasps=2, seed=999)  # warm-up: one-off import, allocation and compile costs
    # (2 grasps: torch.compile traces batch size 1 on its own)
    spent = {"Player1": 0.0, "Player2": 0.0}
    playing = [None]  # the player whose solve is running
    main_done = [False]  # Player 1's solve with its own settings has ended: a later one is a rescue

    def timed(cls, name):
        orig = cls.solve

        def wrapper(self, *a, **k):
            t0 = time.perf_counter()
            playing[0] = name
            main_done[0] = False
            try:
                return orig(self, *a, **k)
            finally:
                spent[name] += time.perf_counter() - t0
        cls.solve = wrapper

    timed(players.Player1, "Player1")
    timed(players.Player2, "Player2")
    rescues = []  # (rows, seconds) of Player 1's rescue solves
    ends = {"first": [], "rescue": []}  # per sample-solve of Player 1: (outer steps, ended inside)
    p1_solve = players.Player1._solve

    def tagged_solve(self, state, omega0, points, centre, delta, settings, *a, **k):
        rescue = main_done[0]
        t0 = time.perf_counter()
        res = None
        try:
            res = p1_solve(self, state, omega0, points, centre, delta, settings, *a, **k)
            return res
        finally:
            main_done[0] = main_done[0] or settings is self.settings
            if rescue:
                rescues.append((omega0.shape[0], time.perf_counter() - t0))
            if res is not None:  # how each sample's solve ended (after the rescue's timing; a
                # dense penetration test per solve, inside Player 1's share)
                inside = self.penetration(state, res.omega, points) > self.rescue_tol
                ends["rescue" if rescue else "first"].extend(zip(res.outer_steps.tolist(), inside.tolist()))
    players.Player1._solve = tagged_solve
    inner = []  # (player, rows, evaluations, seconds) per L-BFGS inner solve
    step = torch.optim.LBFGS.step

    def counted_step(self, closure):
        calls = [0]

        def counted():
            calls[0] += 1
            return closure()
        t0 = time.perf_counter()
        try:
            return step(self, counted)
        finally:
            inner.append((playing[0], self.param_groups[0]["params"][0].shape[0], calls[0],
                          time.perf_counter() - t0))
    torch.optim.LBFGS.step = counted_step
    prof = cProfile.Profile()
    prof.enable()
    res = solver.solve(obj, num_grasps=args.num, seed=0)
    prof.disable()
    torch.optim.LBFGS.step = step
    players.Player1._solve = p1_solve
    total = res.seconds
    stats = pstats.Stats(prof)
    backward = sum(v[2] for k, v in stats.stats.items() if "run_backward" in k[2])
    print(f"{args.robot} / {args.object} / {args.method}, {args.num} grasps, {args.rounds} rounds, {cfg.dtype}: "
          f"{total:.2f} s ({total / args.num:.3f} s per grasp); Player 1 {spent['Player1'] / total:.0%}, "
          f"Player 2 {spent['Player2'] / total:.0%}, autograd backward {backward / total:.0%}; "
          f"status {res.status_counts()}")
    full = {"Player1": args.num, "Player2": args.num * solver.cfg.p2.starts}  # P2's rows: samples x starts
    for name, lo, hi in [("<= 10 %", 0.0, 0.1), ("10-50 %", 0.1, 0.5), ("> 50 %", 0.5, 1.0)]:
        sel = [x for x in inner if lo * full[x[0]] < x[1] <= hi * full[x[0]]]
        ev, sec = sum(x[2] for x in sel), sum(x[3] for x in sel)
        print(f"inner solves with {name} of the batch running: {len(sel)}, {ev} evaluations, {sec:.2f} s "
              f"({sec / total:.0%}), {1e3 * sec / max(ev, 1):.2f} ms per evaluation")
    print(f"Player 1's rescues: {len(rescues)} solves of {sum(r for r, _ in rescues)} samples in all, "
          f"{sum(t for _, t in rescues):.2f} s ({sum(t for _, t in rescues) / total:.0%})")
    for kind, rows in ends.items():  # where Player 1's answers end, and how many outer steps they took
        if rows:
            hist = {}
            for steps, inside in rows:
                hist.setdefault(steps, [0, 0])[0] += 1
                hist[steps][1] += inside
            print(f"Player 1's {kind} solves: {len(rows)} sample-solves, {sum(i for _, i in rows)} ended more than "
                  f"{solver.player1.rescue_tol * 1e3:g} mm inside the object; by outer steps (solves, inside): "
                  + ", ".join(f"{st}: {n}/{i}" for st, (n, i) in sorted(hist.items())))
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(args.top)
    print(out.getvalue().split("\n", 4)[-1], file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
