#!/usr/bin/env python
"""How often does Player 1 fail to block Player 2's escape, and why? Plays one batch of games and
checks every Player-1 answer to a nonzero escape at its end (exact terms, all points).

    python tools/p1_block_failures.py --robot shadow --object mug --num 16 [--solver p1.escape_margin=0]

Per answer: the block failed (escape violation above p1.C_tol), the hand penetrates the nominal object
(by more than 0.1 mm), and the escape's arg-min primitive is itself inside the nominal object at its
arg-min point (a trailing contact: the object moves away from it, so blocking there means staying
inside the nominal object), and the failed blocks by the escape's arg-min primitive. Prints one
JSON summary.
"""
import argparse
import json
import sys


def main(argv=None) -> int:
    import torch

    from g4g_torch.game import energies as E
    from g4g_torch.game import players
    from g4g_torch.solver.options import parse_options, solver_cfg
    from g4g_torch.objects import load_object
    from g4g_torch.solver import GraspSolver

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="shadow")
    ap.add_argument("--object", default="mug")
    ap.add_argument("--num", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solver", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    try:
        cfg = solver_cfg(parse_options(args.solver, "--solver"), "--solver")
    except ValueError as e:
        print(f"p1_block_failures: {e}", file=sys.stderr)
        return 2
    solver = GraspSolver(args.robot, cfg)
    answers = []
    orig = players.Player1.solve

    def solve(self, state, omega0, points, centre, delta=None, **kw):
        res = orig(self, state, omega0, points, centre, delta, **kw)
        if delta is not None and delta.dim() == 2 and bool((delta.abs().sum(1) > 0).any()):
            answers.append((self, state, points, centre, delta.clone(), res.omega.detach().clone()))
        return res

    players.Player1.solve = solve
    try:
        res = solver.solve(load_object(args.object), num_grasps=args.num, seed=args.seed)
    finally:
        players.Player1.solve = orig
    tol = cfg.p1.C_tol
    conf = solver.hand.config
    prim_names = [f"sphere {sp.frame}" for sp in conf.spheres] + \
        [f"link {e.frames[0]}-{e.frames[1]}" for e in conf.ellipsoids]
    by_primitive = {}  # failed blocks by the escape's arg-min primitive
    n = failed = penetrating = both = trailing = 0
    with torch.no_grad():
        for p1, state, P, c, d, omega in answers:
            _, groups = p1.terms(state, omega, P, c, d)
            ps = solver.hand(*state.pose(omega))
            B, N = P.shape[:2]
            nom = E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, P).reshape(B, -1, N)
            esc = E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii,
                        players.move_object(P, c, d)).reshape(B, -1, N)
            live = d.abs().sum(1) > 0
            fail = (groups["escape"][:, 0] > tol) & live
            pen = (-nom.flatten(1).amin(1) > 1e-4) & live
            arg = esc.flatten(1).argmin(1)
            inside = nom.flatten(1).gather(1, arg[:, None])[:, 0] < 0
            n += int(live.sum())
            failed += int(fail.sum())
            penetrating += int(pen.sum())
            both += int((fail & pen).sum())
            trailing += int((fail & inside).sum())
            for k in (arg[fail] // N).tolist():
                by_primitive[prim_names[k]] = by_primitive.get(prim_names[k], 0) + 1
    out = {"robot": args.robot, "object": args.object, "num": args.num, "solver": args.solver,
           "answers": n, "block_failed": failed, "penetrating": penetrating, "failed_and_penetrating": both,
           "failed_at_a_trailing_contact": trailing,
           "failed_by_argmin_primitive": dict(sorted(by_primitive.items(), key=lambda kv: -kv[1])),
           "status_counts": res.status_counts()}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
