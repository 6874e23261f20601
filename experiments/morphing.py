"""The paper's extreme-case evaluation: an online grasp of an object that morphs from a water
bottle to a cylinder, a computer mouse, a Rubik's cube and an apple (Section V).

    python experiments/morphing.py --robot shadow --out DIR

writes, under DIR, per run (hand, method, timing, seed) ``<run>/metrics.json``, ``<run>/drift.png``
(the object's drift from the palm and each solve's wall time against simulated time), the
first run's ``<run>/run.mp4`` (``--video all``: every run's), TensorBoard logs under ``DIR/tb/<run>``
(the same series), and ``DIR/summary.json`` / ``DIR/summary.md`` (the metrics table over runs).

The defaults are the paper's settings: 100 meshes per 5 s transformation, the solver at 1 Hz
with the paper's parameters (GraspSolverCfg defaults), a PID at 200 Hz. Smaller runs:
``--steps 10 --segment-s 2 --solver ibr.T=2 p1.W=10 p2.W=10`` (see experiments/morphing/README.md).
The sequence uses the CMapDataset objects when ``../shared/objects/cmap`` (or ``--cmap DIR``,
or ``$G4G_CMAP_DIR``) holds them, else the built-in stand-ins; the meshes are cached
(g4g_torch.objects.morph).

Rendering needs an OpenGL context: set ``MUJOCO_GL=egl`` (or osmesa) on a headless machine.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import provenance, provenance_md, write_text  # noqa: E402


def _kv(items, flag):
    """KEY=VALUE pairs -> dict (values parsed as JSON where they parse, else strings)."""
    out = {}
    for it in items or []:
        if "=" not in it:
            raise SystemExit(f"{flag} {it!r}: expected KEY=VALUE")
        k, v = it.split("=", 1)
        try:
            out[k] = json.loads(v)
        except ValueError:
            out[k] = v
    return out


def _fmt(x):
    return "-" if x is None else f"{x:.2f}"


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", default="shadow", help="comma-separated hands (shadow, barrett, allegro, leap)")
    p.add_argument("--method", default="game", help="comma-separated: game, player1")
    p.add_argument("--seeds", default="0", help="comma-separated seeds")
    p.add_argument("--timing", default="sim", choices=["sim", "realtime", "both"],
                   help="sim: the simulation pauses while the solver runs; realtime: a target applies its "
                        "solve's wall time later (skipping ticks when slower than 1 / solve-hz)")
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--steps", type=int, default=100, help="meshes per transformation (paper: 100)")
    p.add_argument("--segment-s", type=float, default=5.0, help="seconds per transformation (paper: 5)")
    p.add_argument("--resolution", type=int, default=64, help="SDF grid cells along the longest side")
    p.add_argument("--decomposition", default="blocks", choices=["blocks", "coacd"])
    p.add_argument("--shapes", default="auto", choices=["auto", "builtin"], help="auto: CMapDataset if present")
    p.add_argument("--cmap", default=None, help="the CMapDataset folder (default ../shared/objects/cmap)")
    p.add_argument("--solve-hz", type=float, default=1.0)
    p.add_argument("--control-hz", type=float, default=200.0)
    p.add_argument("--solver", nargs="*", default=[], metavar="KEY=VALUE",
                   help="GraspSolverCfg fields of the online (warm) solves, as g4g grasp --solver takes them, "
                        "e.g. ibr.T=2 p1.W=10")
    p.add_argument("--first-solver", nargs="*", default=[], metavar="KEY=VALUE",
                   help="GraspSolverCfg fields of the first (cold) solve (default: the paper's)")
    p.add_argument("--first-candidates", type=int, default=8)
    p.add_argument("--online", nargs="*", default=[], metavar="KEY=VALUE", help="other OnlineCfg fields")
    p.add_argument("--video", default="first", choices=["first", "all", "none"])
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--size", default="640x480")
    return p.parse_args(argv)


def _plot(res, path, solve_hz, t_morph0, segment_s, nseg, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from g4g_torch.util.files import atomic_write

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    a1.plot(res.t, res.drift_m * 100, label="drift (cm)", color="C0")
    a1.axhline(2.0, color="C0", ls=":", lw=1)
    a1.set_ylabel("translation drift (cm)")
    b1 = a1.twinx()
    b1.plot(res.t, res.drift_deg, label="drift (deg)", color="C1")
    b1.axhline(15.0, color="C1", ls=":", lw=1)
    b1.set_ylabel("rotation drift (deg)")
    for k in range(nseg + 1):
        a1.axvline(t_morph0 + k * segment_s, color="0.7", lw=0.8)
    a1.set_title(title)
    a2.plot(res.solve_sim_t[:1], res.solve_wall_s[:1], "s", color="0.4", label="first (cold, offline) solve")
    a2.plot(res.solve_sim_t[1:], res.solve_wall_s[1:], "o", color="C0", label="online (warm) solves")
    a2.axhline(1.0 / solve_hz, color="r", ls="--", lw=1, label="budget (1 / solve rate)")
    a2.set_yscale("log")
    a2.set_ylabel("solve wall time (s)")
    a2.set_xlabel("simulated time (s)")
    a2.legend(loc="upper right")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110), suffix=".png")
    plt.close(fig)


def main(argv=None):
    args = parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import mujoco
    from torch.utils.tensorboard import SummaryWriter

    from g4g_torch.hand.model import HandModel
    from g4g_torch.objects.morph import default_shapes, morph_sequence
    from g4g_torch.objects.model import ObjectModel
    from g4g_torch.objects.morph import BUILTIN_SHAPES
    from g4g_torch.sim.online import OnlineCfg, run_online
    from g4g_torch.solver import GraspSolver
    from g4g_torch.solver.options import parse_options, solver_cfg
    from g4g_torch.util.files import atomic_json

    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    prov = provenance("morphing.py", sys.argv[1:] if argv is None else list(argv))
    online_kw = _kv(args.online, "--online")
    from dataclasses import fields

    bad = sorted(set(online_kw) - {f.name for f in fields(OnlineCfg)})
    if bad:
        raise SystemExit(f"--online: unknown OnlineCfg field(s) {', '.join(bad)}")
    methods = [m.strip() for m in args.method.split(",") if m.strip()]
    try:  # {method: (the online solves' config, the first solve's)}, checked before the sequence is built
        solver_kw = parse_options(args.solver, "--solver")
        first_kw = parse_options(args.first_solver, "--first-solver")
        cfgs = {m: (solver_cfg(solver_kw, "--solver", method=m), solver_cfg(first_kw, "--first-solver", method=m))
                for m in methods}
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    if args.shapes == "builtin":
        shapes, source = [ObjectModel.builtin(n, num_surface_samples=1024) for n in BUILTIN_SHAPES], "builtin"
    else:
        shapes, source = default_shapes(args.cmap)
    t0 = time.perf_counter()
    seq = morph_sequence(shapes, steps=args.steps, resolution=args.resolution, decomposition=args.decomposition,
                         verbose=True)
    print(f"morph sequence: {' -> '.join(seq.names)} ({source}), {len(seq)} meshes, "
          f"{'from the cache' if seq.from_cache else 'built'} in {time.perf_counter() - t0:.1f} s ({seq.cache_dir})")
    try:
        W, H = (int(x) for x in args.size.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--size {args.size!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    timings = ["sim", "realtime"] if args.timing == "both" else [args.timing]
    rows = []
    first_video = True
    for robot in [r.strip() for r in args.robot.split(",") if r.strip()]:
        hand = HandModel(robot)
        for method in methods:
            solver, first = (GraspSolver(hand, c) for c in cfgs[method])
            for timing in timings:
                for seed in [int(s) for s in args.seeds.split(",") if s.strip()]:
                    name = f"{robot}_{method}_{timing}_s{seed}"
                    run_dir = out / name
                    run_dir.mkdir(parents=True, exist_ok=True)
                    cfg = OnlineCfg(solve_hz=args.solve_hz, control_hz=args.control_hz, segment_s=args.segment_s,
                                    timing=timing, seed=seed, first_candidates=args.first_candidates,
                                    **online_kw)
                    writer = None
                    on_frame = None
                    want_video = args.video == "all" or (args.video == "first" and first_video)
                    if want_video:
                        import imageio

                        renderer = mujoco.Renderer  # built once the model exists (on the first frame)
                        state = {}
                        tmp_video = run_dir / ".run.tmp.mp4"
                        writer = imageio.get_writer(str(tmp_video), fps=args.fps, macro_block_size=8)

                        def on_frame(m, d, t, state=state, writer=writer):
                            if "r" not in state:
                                state["r"] = renderer(m, H, W)
                                state["cam"] = mujoco.MjvCamera()
                                state["opt"] = mujoco.MjvOption()
                            cam = state["cam"]
                            cam.lookat[:] = d.xpos[m.nbody - 1]
                            cam.distance = 0.55
                            cam.azimuth = 120 + 4.0 * t
                            cam.elevation = -20
                            state["r"].update_scene(d, cam, state["opt"])
                            writer.append_data(state["r"].render())
                    print(f"== {name}")
                    res = run_online(hand.config, seq, solver, cfg, method=method, on_frame=on_frame,
                                     frame_hz=args.fps, log=print, first_solver=first)
                    if writer is not None:
                        writer.close()
                        os.replace(tmp_video, run_dir / "run.mp4")
                        state["r"].close()
                        first_video = False
                    met = res.metrics()
                    met.update(name=name, sequence=seq.names, shapes_source=source, meshes=len(seq),
                               steps=seq.steps, resolution=seq.resolution, decomposition=seq.decomposition,
                               segment_s=args.segment_s, solver=solver_kw, first_solver=first_kw,
                               online=online_kw, provenance=prov,
                               series={"t": res.t[::10].tolist(), "drift_m": res.drift_m[::10].tolist(),
                                       "drift_deg": res.drift_deg[::10].tolist(),
                                       "penetration_m": res.penetration_m[::10].tolist(),
                                       "solve_sim_t": res.solve_sim_t, "solve_wall_s": res.solve_wall_s,
                                       "solve_status": res.solve_status, "solve_frame": res.solve_frame})
                    atomic_json(run_dir / "metrics.json", met)
                    t_morph0 = cfg.grasp_s + cfg.settle_s
                    _plot(res, run_dir / "drift.png", cfg.solve_hz, t_morph0, cfg.segment_s, len(seq.names) - 1,
                          f"{name}: held={met['held']}, max drift {met['max_drift_m'] * 100:.2f} cm / "
                          f"{met['max_drift_deg']:.1f} deg")
                    tb = SummaryWriter(log_dir=str(out / "tb" / name))
                    for k in range(0, len(res.t), 10):
                        step = int(round(res.t[k] * 1000))
                        tb.add_scalar("drift/translation_m", float(res.drift_m[k]), step)
                        tb.add_scalar("drift/rotation_deg", float(res.drift_deg[k]), step)
                        tb.add_scalar("penetration_m", float(res.penetration_m[k]), step)
                        tb.add_scalar("contacts", float(res.contacts[k]), step)
                    for ts_, w in zip(res.solve_sim_t, res.solve_wall_s):
                        tb.add_scalar("solve/wall_s", float(w), int(round(ts_ * 1000)))
                    tb.add_text("metrics", "```\n" + json.dumps({k: v for k, v in met.items()
                                                                 if k not in ("series", "provenance")},
                                                                indent=1, default=str) + "\n```")
                    tb.close()
                    rows.append({k: v for k, v in met.items() if k not in ("series",)})
                    print(f"   held={met['held']} dropped={met['dropped']} drift {met['max_drift_m'] * 100:.2f} cm "
                          f"{met['max_drift_deg']:.1f} deg, penetration {met['max_penetration_m'] * 1000:.2f} mm, "
                          f"solves {met['solves']} (online mean {_fmt(met['online_solve_wall_mean_s'])} s, "
                          f"misses {met['deadline_misses']}), regrasps {met['regrasps']}")
    atomic_json(out / "summary.json", {"provenance": prov, "runs": rows})
    head = ("| run | held | dropped | max drift (cm) | max drift (deg) | max penetration (mm) | solves | "
            "first solve (s) | online solves' wall mean / max (s) | over budget | regrasps |\n"
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n")
    lines = [f"| {r['name']} | {r['held']} | {r['dropped']} | {r['max_drift_m'] * 100:.2f} | "
             f"{r['max_drift_deg']:.1f} | {r['max_penetration_m'] * 1000:.2f} | {r['solves']} | "
             f"{r['first_solve_wall_s']:.1f} | {_fmt(r['online_solve_wall_mean_s'])} / "
             f"{_fmt(r['online_solve_wall_max_s'])} | {r['deadline_misses']} of {r['solves'] - 1} | "
             f"{r['regrasps']} |" for r in rows]
    write_text(out / "summary.md", provenance_md(prov) + "\n" + head + "\n".join(lines) + "\n")
    print(head + "\n".join(lines))


if __name__ == "__main__":
    main()
