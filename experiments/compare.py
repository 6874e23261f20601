#!/usr/bin/env python
"""The game against the Player1 baseline on the CMapDataset (paper Sec. V-A), scored in MuJoCo.

For every (hand, method, object) unit, synthesises ``--grasps`` grasps from random
``--points``-point clouds (the same clouds and starts for both methods: the seed of chunk c of
object o depends on (--seed, o, c) only), runs the disturbance test of :mod:`g4g_torch.sim.evaluate`
under both protocols ('dro': D(R,O)'s, friction 3, 0.5 x mass, end displacement <= 2 cm;
'strict': friction 0.3, 2 x mass, displacement <= 2 cm and rotation <= 15 deg at every step,
penetration <= 5 mm) and writes one CSV part per unit. From the parts it builds:

- ``grasps.csv``: one row per grasp (status, rounds, escape, J, penetration, both protocols'
  success and displacement, solve and simulation seconds);
- ``per_object.csv``: per (hand, method, object) the success rate under each protocol, the
  penetration and the runtime;
- ``summary.csv`` / ``summary.json``: per hand, method and protocol the success rate (the
  proportion of successful grasps among all trials, as the paper) and SRWP; the seconds per grasp;
  ``by_status.csv``: the game's success split by IBR status;
- PNGs: ``distribution.png`` (the per-object success rates per hand and method, the paper's
  Fig. comparison a), ``srwp.png`` (Fig. comparison b), ``runtime.png``, ``by_status.png``,
  ``penetration.png``;
- a TensorBoard run under ``tb/``.

SRWP (Success Rate Winner Proportion, the paper's definition): per hand and object, the method
with the highest success rate is that object's winner; SRWP is the proportion of objects a
method wins. Ties: every tied method counts as a winner (so the SRWPs of a hand can sum to more
than 1); ``srwp_sole`` counts only outright wins and ``ties`` the tied objects.

Resumable: a unit whose part ``parts/<hand>/<method>/<object>.csv`` exists is skipped (parts are
written atomically: temporary file, fsync, rename), so an interrupted run loses only the units in
flight; a rerun with a different configuration (solver, simulation, grasps, seed) is refused.
Units run in ``--workers`` processes, one torch thread each, object by object (so a partial run
covers a prefix of the objects for every hand and method).

    python experiments/compare.py --objects ../shared/objects/cmap --grasps 100 --out runs/compare
    python experiments/compare.py --hands barrett --max-objects 3 --grasps 10 --out runs/size   # sizing
    python experiments/compare.py --report-only --out runs/compare      # rebuild the tables and plots
    python experiments/compare.py --quick --objects cube_small,mug --out runs/quick   # CI
"""
from __future__ import annotations

import argparse
import ast
import csv
import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
HANDS = ("barrett", "allegro", "shadow", "leap")
METHODS = ("game", "player1")
PROTOCOLS = ("dro", "strict")
#: --quick: fewer objects and grasps and short solves; the simulation protocol is unchanged
QUICK_SOLVER = dict(num_points=96, inner_iters=10, W1=6, W2=6, T=2)
QUICK_OBJECTS, QUICK_GRASPS = 2, 2

GRASP_FIELDS = ["hand", "method", "object", "split", "grasp", "chunk", "seed", "status", "rounds", "escape",
                "J", "violation_nominal_m", "penetration_m", "success_dro", "success_strict", "displacement_dro_m",
                "displacement_strict_m", "rotation_strict_deg", "grasp_displacement_m", "mass_kg",
                "solve_seconds_per_grasp", "sim_seconds_per_grasp", "grasp_file", "grasp_index", "commit"]


# ----------------------------------------------------------------------------- small helpers


def default_objects() -> str:
    env = os.environ.get("G4G_REFERENCE_DIR")
    base = Path(env) if env else REPO.parent / "shared"
    return str(base / "objects" / "cmap")


def run_logger(out: Path):
    """(log(msg), file handle): timestamped lines to stderr and to ``out/run.log``."""
    fh = open(out / "run.log", "a")

    def log(msg):
        line = f"{time.strftime('%H:%M:%S')} {msg}"
        print(line, file=sys.stderr, flush=True)
        fh.write(line + "\n")
        fh.flush()

    return log, fh


def git_commit() -> str:
    """HEAD, with ``+dirty-<sha256 of the diff>`` when the package has uncommitted changes."""
    try:
        run = lambda *a: subprocess.run(["git", *a], cwd=str(REPO), capture_output=True, text=True,  # noqa: E731
                                        timeout=20).stdout
        head = run("rev-parse", "HEAD").strip()
        diff = run("diff", "HEAD", "--", "g4g_torch", "robots")
        if not head:
            return "unknown"
        return head + (f"+dirty-{hashlib.sha256(diff.encode()).hexdigest()[:12]}" if diff.strip() else "")
    except Exception:
        return "unknown"


def atomic_write_text(path: Path, text: str):
    """Write through ``.<name>.tmp*`` in the same folder, fsync, then rename over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp", dir=str(path.parent))
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def csv_text(rows, fields) -> str:
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _fmt(r.get(k, "")) for k in fields})
    return buf.getvalue()


def _fmt(v):
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else ("-inf" if v < 0 else "nan"))
    return v


def read_csv(path: Path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def parse_kv(items):
    """['k=v', ...] -> {k: v}, v a Python literal (``True``, ``1e-3``, ``'float32'``) or JSON
    (``true``, ``null``), as ``g4g --solver`` takes it; else the string."""
    out = {}
    for item in items or ():
        k, sep, v = item.partition("=")
        if not sep or not k.strip():
            raise SystemExit(f"expected KEY=VALUE, got {item!r}")
        v = v.strip()
        try:
            out[k.strip()] = ast.literal_eval(v)
        except (ValueError, SyntaxError):
            try:
                out[k.strip()] = json.loads(v)
            except json.JSONDecodeError:
                out[k.strip()] = v
    return out


def unit_seed(seed: int, object_id: str, chunk: int) -> int:
    """Seed of chunk ``chunk`` of an object: the same for every hand and method."""
    h = hashlib.sha256(f"experiments.compare/{int(seed)}/{object_id}/{int(chunk)}".encode()).hexdigest()
    return int(h[:15], 16)


# ----------------------------------------------------------------------------- objects


def resolve_objects(objects: str, split: str = "all"):
    """[(id, source, relpath, split)] from a CMapDataset folder (its split.csv, filtered by ``split``),
    any folder of meshes, a list file, or comma-separated built-in names / mesh paths."""
    p = Path(objects)
    if p.is_dir() and (p / "split.csv").is_file():
        out = []
        for r in read_csv(p / "split.csv"):
            if split != "all" and r["split"] != split:
                continue
            out.append((r["name"], str(p / r["mesh"]), r["mesh"], r["split"]))
        if not out:
            raise SystemExit(f"--objects {objects}: no objects of split {split!r} in split.csv")
        return out
    if split != "all":
        raise SystemExit(f"--split {split}: needs a CMapDataset folder with split.csv")
    from g4g_torch.data.generate import resolve_objects as _resolve

    try:
        specs, _ = _resolve(objects)
    except ValueError as exc:
        raise SystemExit(f"--objects: {exc}") from None
    return [(s.id, s.source, s.relpath or (s.source if s.builtin else Path(s.source).name), "") for s in specs]


def load_obj(source: str, scale: float):
    import warnings

    from g4g_torch.objects import BUILTIN_OBJECTS, load_object

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_object(source, scale=1.0 if source in BUILTIN_OBJECTS else scale)


# ----------------------------------------------------------------------------- the work


def part_path(out: Path, hand: str, method: str, object_id: str, kind: str = "parts") -> Path:
    return out / kind / hand / method / f"{object_id}.csv"


def _init_worker():
    import torch

    torch.set_num_threads(1)
    os.environ.setdefault("OMP_NUM_THREADS", "1")


_SOLVERS = {}
_OBJECTS = {}


def _solver(hand, method, solver_kw):
    from g4g_torch.solver import GraspSolver, GraspSolverCfg

    key = (hand, method, json.dumps(solver_kw, sort_keys=True))
    if key not in _SOLVERS:
        _SOLVERS[key] = GraspSolver(hand, GraspSolverCfg(**{**solver_kw, "method": method}))
    return _SOLVERS[key]


def _object(oid, source, scale):
    if oid not in _OBJECTS:
        if len(_OBJECTS) >= 2:
            _OBJECTS.pop(next(iter(_OBJECTS)))
        _OBJECTS[oid] = load_obj(source, scale)
    return _OBJECTS[oid]


def solve_unit(u: dict):
    """Solve one (hand, method, object) unit in chunks; returns (solver, obj, [(chunk, seed, result, file)])."""
    from g4g_torch.data.schema import save_grasps

    solver = _solver(u["hand"], u["method"], u["solver"])
    obj = _object(u["object"], u["source"], u["scale"])
    out = Path(u["out"])
    chunks = []
    n, b = u["grasps"], u["batch"]
    for c, start in enumerate(range(0, n, b)):
        size = min(b, n - start)
        seed = unit_seed(u["seed"], u["object"], c)
        res = solver.solve(obj, num_grasps=size, seed=seed)
        rel = Path("grasps") / u["hand"] / u["method"] / u["object"] / f"chunk_{c}.npz"
        if u.get("save_grasps", True):
            save_grasps(out / rel, res, solver.hand, obj, solver.cfg)
        chunks.append((c, seed, res, rel.as_posix()))
    return solver, obj, chunks


def run_unit(u: dict) -> dict:
    """Solve, simulate under both protocols and write the unit's part. Returns a summary."""
    import torch

    from g4g_torch.sim.evaluate import SimConfig, evaluate

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    try:
        solver, obj, chunks = solve_unit(u)
        sim_cfg = SimConfig(**{"protocol": "dro", **u["sim"], "run_both": True})
        rows = []
        for c, seed, res, rel in chunks:
            qpos = res.qpos.numpy().astype(np.float64)
            ts = time.perf_counter()
            sr = evaluate(solver.hand.config, obj, qpos, sim_cfg, workers=1)
            sim_s = (time.perf_counter() - ts) / res.num
            det = sr.details
            for i in range(res.num):
                rows.append({
                    "hand": u["hand"], "method": u["method"], "object": u["object"], "split": u["split"],
                    "grasp": c * u["batch"] + i, "chunk": c, "seed": seed, "status": res.status[i],
                    "rounds": int(res.rounds[i]), "escape": float(res.delta_norm[i]), "J": float(res.J[i]),
                    "violation_nominal_m": float(res.violation["nominal"][i]),
                    "penetration_m": float(sr.penetration_m[i]),
                    "success_dro": bool(sr.success_dro[i]), "success_strict": bool(sr.success_strict[i]),
                    "displacement_dro_m": float(det["dro_disp_dro"][i]),
                    "displacement_strict_m": float(det["strict_disp_max"][i]),
                    "rotation_strict_deg": float(det["strict_rot_max"][i]),
                    "grasp_displacement_m": float(det["dro_grasp_disp"][i]), "mass_kg": sr.mass_kg,
                    "solve_seconds_per_grasp": res.seconds / res.num, "sim_seconds_per_grasp": sim_s,
                    "grasp_file": rel, "grasp_index": i, "commit": u["commit"],
                })
        atomic_write_text(part_path(Path(u["out"]), u["hand"], u["method"], u["object"]), csv_text(rows, GRASP_FIELDS))
        return {"key": (u["hand"], u["method"], u["object"]), "ok": True, "n": len(rows),
                "success_dro": float(np.mean([r["success_dro"] for r in rows])),
                "success_strict": float(np.mean([r["success_strict"] for r in rows])),
                "solve_s": float(np.mean([r["solve_seconds_per_grasp"] for r in rows])),
                "sim_s": float(np.mean([r["sim_seconds_per_grasp"] for r in rows])),
                "status": dict(Counter(r["status"] for r in rows)), "seconds": time.perf_counter() - t0}
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # recorded, the run goes on
        import traceback

        return {"key": (u["hand"], u["method"], u["object"]), "ok": False,
                "error": f"{type(exc).__name__}: {exc}", "trace": traceback.format_exc(limit=4),
                "seconds": time.perf_counter() - t0}


def run_units(units, workers: int, log, fn=run_unit):
    """Run ``fn`` over units (skipping none: the caller filters), ``workers`` processes; yields results."""
    t0 = time.perf_counter()
    done = 0
    total = len(units)

    def report(r):
        nonlocal done
        done += 1
        el = time.perf_counter() - t0
        eta = el / done * (total - done)
        h, m, o = r["key"][:3]
        if r["ok"]:
            extra = " ".join(f"{k}={r[k]:.2f}" if isinstance(r[k], float) else f"{k}={r[k]}"
                             for k in r if k not in ("key", "ok", "seconds", "n"))
            log(f"[{done}/{total}] {h} {m} {o}: n={r['n']} {extra} ({r['seconds']:.0f} s; elapsed {el:.0f} s, "
                f"ETA {eta:.0f} s)")
        else:
            log(f"[{done}/{total}] {h} {m} {o}: FAILED {r['error']}")

    if workers <= 1 or total <= 1:
        _init_worker()
        for u in units:
            r = fn(u)
            report(r)
            yield r
        return
    import multiprocessing as mp

    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_init_worker) as ex:
        futs = [ex.submit(fn, u) for u in units]
        for f in as_completed(futs):
            r = f.result()
            report(r)
            yield r


def check_config(out: Path, cfg: dict, overwrite: bool):
    """Refuse to resume a folder made with another configuration."""
    p = out / "config.json"
    if p.is_file() and not overwrite:
        old = json.loads(p.read_text())
        diff = sorted(k for k in set(old) | set(cfg) if old.get(k) != cfg.get(k))
        if diff:
            raise SystemExit(f"{p}: this folder was made with another configuration (differs in {', '.join(diff)}); "
                             f"use another --out, or --overwrite to start afresh")
    if overwrite:
        import shutil

        for d in ("parts", "grasps"):
            shutil.rmtree(out / d, ignore_errors=True)
    atomic_write_text(p, json.dumps(cfg, indent=2, sort_keys=True) + "\n")


# ----------------------------------------------------------------------------- the report


def _rate(rows, key):
    return float(np.mean([int(r[key]) for r in rows])) if rows else float("nan")


def _f(r, k):
    return float(r[k])


def collect(out: Path, hands, methods, objects):
    """All rows of the parts that exist, for the given hands, methods and object ids."""
    rows = []
    missing = []
    for o in objects:
        for h in hands:
            for m in methods:
                p = part_path(out, h, m, o)
                if p.is_file():
                    rows.extend(read_csv(p))
                else:
                    missing.append((h, m, o))
    return rows, missing


def srwp(per_obj, hand, methods, protocol):
    """{method: (srwp, srwp_sole)}, ties, number of objects (those every method has)."""
    by_obj = defaultdict(dict)
    for r in per_obj:
        if r["hand"] == hand and r["method"] in methods:
            by_obj[r["object"]][r["method"]] = r[f"success_{protocol}"]
    objs = [o for o, d in by_obj.items() if all(m in d for m in methods)]
    wins = Counter()
    sole = Counter()
    ties = 0
    for o in objs:
        d = by_obj[o]
        best = max(d[m] for m in methods)
        w = [m for m in methods if d[m] >= best - 1e-12]
        for m in w:
            wins[m] += 1
        if len(w) == 1:
            sole[w[0]] += 1
        else:
            ties += 1
    n = len(objs)
    return {m: (wins[m] / n if n else float("nan"), sole[m] / n if n else float("nan")) for m in methods}, ties, n


#: failure kinds, in the order they are tested: a state gone non-finite; (strict) penetration at
#: the grasp pose; the object pushed away as if free (> 20 cm: a free object moves 25 cm in the
#: first 1 s push at 0.5 m/s^2); slipped (2-20 cm); (strict) rotated more than 15 deg only
FAILURE_KINDS = ("unstable", "penetration>5mm", "not_held>20cm", "slipped_2-20cm", "rotated>15deg")


def failure_kind(r, protocol: str) -> str:
    """The first failed criterion of a failed grasp, in the order of FAILURE_KINDS (or "" on success)."""
    if int(r[f"success_{protocol}"]):
        return ""
    d = _f(r, "displacement_dro_m" if protocol == "dro" else "displacement_strict_m")
    if not math.isfinite(d):
        return "unstable"
    if protocol == "strict" and _f(r, "penetration_m") > 0.005:
        return "penetration>5mm"
    if d > 0.2:
        return "not_held>20cm"
    if d > 0.02:
        return "slipped_2-20cm"
    return "rotated>15deg"


def failure_kinds(rows, hands, methods):
    """Per (hand, method, protocol): the failures by first failed criterion, and how many of the
    failures (and of the successes) the closing fingers had already moved more than 2 cm."""
    out = []
    for h in hands:
        for m in methods:
            rr = [r for r in rows if r["hand"] == h and r["method"] == m]
            if not rr:
                continue
            for p in PROTOCOLS:
                fails = [r for r in rr if not int(r[f"success_{p}"])]
                succ = [r for r in rr if int(r[f"success_{p}"])]
                kinds = Counter(failure_kind(r, p) for r in fails)
                row = {"hand": h, "method": m, "protocol": p, "grasps": len(rr), "failures": len(fails)}
                for k in FAILURE_KINDS:
                    row[k] = kinds.get(k, 0)
                moved = lambda sel: float(np.mean([_f(r, "grasp_displacement_m") > 0.02 for r in sel])) if sel \
                    else float("nan")  # noqa: E731
                row["failures_moved>2cm_in_grasp_phase"] = moved(fails)
                row["successes_moved>2cm_in_grasp_phase"] = moved(succ)
                out.append(row)
    return out


def build_report(out: Path, hands, methods, objects, meta: dict, log=print, tensorboard=True):
    """Tables, summary, plots and the TensorBoard run from the parts in ``out``."""
    rows, missing = collect(out, hands, methods, [o[0] for o in objects])
    if not rows:
        log(f"{out}: no finished units yet")
        return None
    hands = [h for h in hands if any(r["hand"] == h for r in rows)]
    split_of = {o[0]: o[3] for o in objects}
    groups = defaultdict(list)
    for r in rows:
        groups[(r["hand"], r["method"], r["object"])].append(r)
    per_obj = []
    for (h, m, o), rr in groups.items():
        pen = np.array([_f(r, "penetration_m") for r in rr])
        st = Counter(r["status"] for r in rr)
        per_obj.append({"hand": h, "method": m, "object": o, "split": split_of.get(o, ""), "n": len(rr),
                        "success_dro": _rate(rr, "success_dro"), "success_strict": _rate(rr, "success_strict"),
                        "penetration_median_mm": 1e3 * float(np.median(pen)),
                        "penetration_max_mm": 1e3 * float(np.max(pen)),
                        "solve_seconds_per_grasp": float(np.mean([_f(r, "solve_seconds_per_grasp") for r in rr])),
                        "sim_seconds_per_grasp": float(np.mean([_f(r, "sim_seconds_per_grasp") for r in rr])),
                        "status_counts": " ".join(f"{k}:{v}" for k, v in sorted(st.items()))})
    order = {o[0]: i for i, o in enumerate(objects)}
    per_obj.sort(key=lambda r: (hands.index(r["hand"]), methods.index(r["method"]), order.get(r["object"], 0)))
    po_fields = list(per_obj[0])
    atomic_write_text(out / "per_object.csv", csv_text(per_obj, po_fields))
    atomic_write_text(out / "grasps.csv", csv_text(rows, GRASP_FIELDS))

    # complete objects: every (hand, method) of the run has them -> the like-for-like set
    have = defaultdict(set)
    for r in per_obj:
        have[r["object"]].add((r["hand"], r["method"]))
    need = {(h, m) for h in hands for m in methods}
    complete_objs = [o[0] for o in objects if have[o[0]] >= need]

    summary_rows = []
    protocols = {p: {h: {} for h in hands} for p in PROTOCOLS}
    sp = {h: {} for h in hands}
    sim_sp = {h: {} for h in hands}
    srwp_out = {p: {h: {} for h in hands} for p in PROTOCOLS}
    pen_out = {h: {} for h in hands}
    for h in hands:
        for m in methods:
            rr = [r for r in rows if r["hand"] == h and r["method"] == m]
            if not rr:
                continue
            sp[h][m] = float(np.mean([_f(r, "solve_seconds_per_grasp") for r in rr]))
            sim_sp[h][m] = float(np.mean([_f(r, "sim_seconds_per_grasp") for r in rr])) / 2  # per protocol
            pen = np.array([_f(r, "penetration_m") for r in rr])
            pen_out[h][m] = {"median_mm": 1e3 * float(np.median(pen)), "mean_mm": 1e3 * float(np.mean(pen)),
                             "frac_over_5mm": float(np.mean(pen > 0.005))}
        for p in PROTOCOLS:
            w, ties, nobj = srwp(per_obj, h, [m for m in methods if sp[h].get(m) is not None], p)
            for m in methods:
                rr = [r for r in rows if r["hand"] == h and r["method"] == m]
                if not rr:
                    continue
                rate = _rate(rr, f"success_{p}")
                protocols[p][h][m] = rate
                srwp_out[p][h][m] = {"srwp": w[m][0], "srwp_sole": w[m][1], "ties": ties, "objects": nobj} \
                    if m in w else None
                summary_rows.append({"hand": h, "method": m, "protocol": p, "grasps": len(rr),
                                     "objects": len({r["object"] for r in rr}), "success_rate": rate,
                                     "per_object_mean": float(np.mean([r[f"success_{p}"] for r in per_obj
                                                                       if r["hand"] == h and r["method"] == m])),
                                     "srwp": w[m][0] if m in w else float("nan"),
                                     "srwp_sole": w[m][1] if m in w else float("nan"), "srwp_ties": ties,
                                     "penetration_median_mm": pen_out[h][m]["median_mm"],
                                     "solve_seconds_per_grasp": sp[h][m],
                                     "sim_seconds_per_grasp_per_protocol": sim_sp[h][m]})
    atomic_write_text(out / "summary.csv", csv_text(summary_rows, list(summary_rows[0])))

    status_rows = []
    for h in hands:
        for m in methods:
            rr = [r for r in rows if r["hand"] == h and r["method"] == m]
            for s, n in sorted(Counter(r["status"] for r in rr).items()):
                sel = [r for r in rr if r["status"] == s]
                status_rows.append({"hand": h, "method": m, "status": s, "n": n, "fraction": n / len(rr),
                                    "success_dro": _rate(sel, "success_dro"),
                                    "success_strict": _rate(sel, "success_strict"),
                                    "penetration_median_mm": 1e3 * float(np.median([_f(r, "penetration_m") for r in sel]))})
    atomic_write_text(out / "by_status.csv", csv_text(status_rows, list(status_rows[0])))

    fail_rows = failure_kinds(rows, hands, methods)
    if fail_rows:
        atomic_write_text(out / "failure_kinds.csv", csv_text(fail_rows, list(fail_rows[0])))

    n_obj = len({r["object"] for r in rows})
    gpo = Counter(len(v) for v in groups.values()).most_common(1)[0][0]
    summary = {
        "objects": len(complete_objs) if not missing else n_obj, "grasps_per_object": gpo,
        "protocols": protocols,
        "seconds_per_grasp": {h: sp[h].get("game", next(iter(sp[h].values()), float("nan"))) for h in hands},
        "seconds_per_grasp_by_method": sp,
        "sim_seconds_per_grasp_per_protocol": sim_sp,
        "srwp": srwp_out, "penetration": pen_out,
        "status": {h: {m: dict(Counter(r["status"] for r in rows if r["hand"] == h and r["method"] == m))
                       for m in methods} for h in hands},
        "complete": not missing, "units_done": len(groups), "units_missing": len(missing),
        "objects_complete": len(complete_objs),
        "objects_per_hand": {h: {m: len({r["object"] for r in rows if r["hand"] == h and r["method"] == m})
                                 for m in methods} for h in hands},
        **meta,
        "commits": sorted({r["commit"] for r in rows}),  # the code every row was made with
    }
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, default=_json_default) + "\n")
    plots(out, rows, per_obj, hands, methods, summary, status_rows)
    if tensorboard:
        write_tb(out / "tb", per_obj, summary_rows, status_rows, hands, methods)
    log(table(summary_rows, summary))
    return summary


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    raise TypeError(type(x))


def table(summary_rows, summary) -> str:
    lines = [f"objects {summary['objects']} (units done {summary['units_done']}, missing {summary['units_missing']}), "
             f"grasps per object {summary['grasps_per_object']}",
             "| hand | method | protocol | success | SRWP (sole) | median penetration (mm) | s per grasp |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in summary_rows:
        lines.append(f"| {r['hand']} | {r['method']} | {r['protocol']} | {100 * r['success_rate']:.1f} % | "
                     f"{100 * r['srwp']:.0f} % ({100 * r['srwp_sole']:.0f} %) | {r['penetration_median_mm']:.1f} | "
                     f"{r['solve_seconds_per_grasp']:.2f} |")
    return "\n".join(lines)


COLORS = {"game": "tab:blue", "player1": "tab:orange"}


def plots(out: Path, rows, per_obj, hands, methods, summary, status_rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from g4g_torch.viz.render import save_figure_atomic

    n_desc = f"{summary['objects']} objects x {summary['grasps_per_object']} grasps"
    # (a) distribution of per-object success rates
    fig, axes = plt.subplots(1, 2, figsize=(5 + 2.2 * len(hands), 4.2), sharey=True)
    for ax, p in zip(axes, PROTOCOLS):
        pos, data, cols, labels = [], [], [], []
        for i, h in enumerate(hands):
            for j, m in enumerate(methods):
                v = [r[f"success_{p}"] * 100 for r in per_obj if r["hand"] == h and r["method"] == m]
                if not v:
                    continue
                pos.append(i * (len(methods) + 1) + j)
                data.append(v)
                cols.append(COLORS.get(m, "grey"))
        if data:
            vp = ax.violinplot(data, positions=pos, showmeans=False, showextrema=False, widths=0.85)
            for b, c in zip(vp["bodies"], cols):
                b.set_facecolor(c)
                b.set_alpha(0.35)
            ax.boxplot(data, positions=pos, widths=0.25, showfliers=False, medianprops={"color": "k"})
            for x, v, c in zip(pos, data, cols):
                ax.plot([x - 0.3, x + 0.3], [np.mean(v)] * 2, color=c, lw=2.5)
        ax.set_xticks([i * (len(methods) + 1) + (len(methods) - 1) / 2 for i in range(len(hands))])
        ax.set_xticklabels(hands)
        ax.set_title(f"protocol '{p}'")
        ax.set_ylim(-5, 105)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("per-object success rate (%)")
    for m in methods:
        axes[1].plot([], [], color=COLORS.get(m, "grey"), lw=6, alpha=0.5, label=f"{m} (bar: mean)")
    axes[1].legend(loc="lower right", fontsize=8)
    fig.suptitle(f"Per-object success rates ({n_desc})")
    fig.tight_layout()
    save_figure_atomic(fig, out / "distribution.png")
    plt.close(fig)

    # (b) SRWP
    fig, axes = plt.subplots(1, 2, figsize=(4 + 1.8 * len(hands), 3.8), sharey=True)
    wd = 0.8 / len(methods)
    for ax, p in zip(axes, PROTOCOLS):
        for j, m in enumerate(methods):
            v = [(summary["srwp"][p][h].get(m) or {}).get("srwp", np.nan) * 100 for h in hands]
            vs = [(summary["srwp"][p][h].get(m) or {}).get("srwp_sole", np.nan) * 100 for h in hands]
            x = np.arange(len(hands)) + (j - (len(methods) - 1) / 2) * wd
            ax.bar(x, v, wd, color=COLORS.get(m, "grey"), alpha=0.45, label=f"{m} (ties count)")
            ax.bar(x, vs, wd * 0.5, color=COLORS.get(m, "grey"), label=f"{m} (outright)")
        ax.set_xticks(np.arange(len(hands)))
        ax.set_xticklabels(hands)
        ax.set_title(f"SRWP, protocol '{p}'")
        ax.set_ylim(0, 105)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("objects won (%)")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    save_figure_atomic(fig, out / "srwp.png")
    plt.close(fig)

    # runtime
    fig, ax = plt.subplots(figsize=(3 + 1.5 * len(hands), 3.5))
    for j, m in enumerate(methods):
        v = [summary["seconds_per_grasp_by_method"][h].get(m, np.nan) for h in hands]
        x = np.arange(len(hands)) + (j - (len(methods) - 1) / 2) * wd
        ax.bar(x, v, wd, color=COLORS.get(m, "grey"), label=m)
        for xi, vi in zip(x, v):
            if vi == vi:
                ax.text(xi, vi, f"{vi:.2f}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(np.arange(len(hands)))
    ax.set_xticklabels(hands)
    ax.set_ylabel("solve seconds per grasp (batched)")
    ax.legend(fontsize=8)
    ax.set_title("Mean runtime per grasp")
    fig.tight_layout()
    save_figure_atomic(fig, out / "runtime.png")
    plt.close(fig)

    # success by IBR status (the game)
    sel = [r for r in status_rows if r["method"] == "game"]
    if sel:
        fig, axes = plt.subplots(1, 2, figsize=(4 + 2.0 * len(hands), 3.8), sharey=True)
        statuses = sorted({r["status"] for r in sel})
        wd2 = 0.8 / len(statuses)
        cmap = plt.get_cmap("tab10")
        for ax, p in zip(axes, PROTOCOLS):
            for j, s in enumerate(statuses):
                x = np.arange(len(hands)) + (j - (len(statuses) - 1) / 2) * wd2
                v = []
                for h in hands:
                    rr = [r for r in sel if r["hand"] == h and r["status"] == s]
                    v.append(100 * rr[0][f"success_{p}"] if rr else np.nan)
                ax.bar(x, v, wd2, color=cmap(j), label=s)
                for h, xi in zip(hands, x):
                    rr = [r for r in sel if r["hand"] == h and r["status"] == s]
                    if rr:
                        ax.text(xi, 1, f"n={rr[0]['n']}", rotation=90, ha="center", va="bottom", fontsize=6)
            ax.set_xticks(np.arange(len(hands)))
            ax.set_xticklabels(hands)
            ax.set_title(f"game: success by IBR status, '{p}'")
            ax.set_ylim(0, 105)
        axes[0].set_ylabel("success rate (%)")
        axes[1].legend(fontsize=7)
        fig.tight_layout()
        save_figure_atomic(fig, out / "by_status.png")
        plt.close(fig)

    # penetration
    fig, ax = plt.subplots(figsize=(3 + 1.8 * len(hands), 3.5))
    pos, data, cols = [], [], []
    for i, h in enumerate(hands):
        for j, m in enumerate(methods):
            v = [1e3 * _f(r, "penetration_m") for r in rows if r["hand"] == h and r["method"] == m]
            if v:
                pos.append(i * (len(methods) + 1) + j)
                data.append(v)
                cols.append(COLORS.get(m, "grey"))
    if data:
        bp = ax.boxplot(data, positions=pos, widths=0.6, patch_artist=True, showfliers=True,
                        flierprops={"markersize": 2})
        for b, c in zip(bp["boxes"], cols):
            b.set_facecolor(c)
            b.set_alpha(0.5)
    ax.axhline(5.0, color="r", ls="--", lw=1, label="strict limit 5 mm")
    ax.set_xticks([i * (len(methods) + 1) + (len(methods) - 1) / 2 for i in range(len(hands))])
    ax.set_xticklabels(hands)
    ax.set_ylabel("penetration at the grasp pose (mm)")
    ax.set_yscale("symlog", linthresh=1.0)
    for m in methods:
        ax.plot([], [], color=COLORS.get(m, "grey"), lw=6, alpha=0.5, label=m)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure_atomic(fig, out / "penetration.png")
    plt.close(fig)


def write_tb(logdir: Path, per_obj, summary_rows, status_rows, hands, methods):
    from torch.utils.tensorboard import SummaryWriter

    import shutil

    shutil.rmtree(logdir, ignore_errors=True)  # one run, rebuilt from the parts
    w = SummaryWriter(log_dir=str(logdir))
    try:
        for r in summary_rows:
            w.add_scalar(f"success_{r['protocol']}/{r['hand']}/{r['method']}", r["success_rate"], 0)
            w.add_scalar(f"srwp_{r['protocol']}/{r['hand']}/{r['method']}", r["srwp"], 0)
            if r["protocol"] == "dro":
                w.add_scalar(f"seconds_per_grasp/{r['hand']}/{r['method']}", r["solve_seconds_per_grasp"], 0)
                w.add_scalar(f"penetration_median_mm/{r['hand']}/{r['method']}", r["penetration_median_mm"], 0)
        for h in hands:
            for m in methods:
                sel = [r for r in per_obj if r["hand"] == h and r["method"] == m]
                for p in PROTOCOLS:
                    v = np.array([r[f"success_{p}"] for r in sel])
                    if v.size > 1:
                        w.add_histogram(f"per_object_success_{p}/{h}/{m}", v, 0, bins=np.linspace(0, 1, 11))
                    for i, r in enumerate(sel):  # per-object trace: step = object index
                        w.add_scalar(f"per_object_{p}/{h}/{m}", r[f"success_{p}"], i)
        for r in status_rows:
            w.add_scalar(f"status_fraction/{r['hand']}/{r['method']}/{r['status']}", r["fraction"], 0)
        w.add_text("summary", table(summary_rows, {"objects": len({r["object"] for r in per_obj}),
                                                   "units_done": len(per_obj), "units_missing": "-",
                                                   "grasps_per_object": "-"}), 0)
    finally:
        w.close()


# ----------------------------------------------------------------------------- main


def make_parser(doc=__doc__):
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--objects", default=None,
                    help="CMapDataset folder (uses its split.csv), any folder of meshes, a list file, or "
                         "comma-separated built-in names / mesh paths (default: $G4G_REFERENCE_DIR/objects/cmap, "
                         "else ../shared/objects/cmap beside the checkout)")
    ap.add_argument("--split", default="all", choices=("all", "train", "validate"))
    ap.add_argument("--max-objects", type=int, default=None, help="the first N objects only")
    ap.add_argument("--scale", type=float, default=1.0, help="mesh units -> m (CMapDataset: metres, 1.0)")
    ap.add_argument("--grasps", type=int, default=100, help="grasps per (hand, method, object) (paper: 100)")
    ap.add_argument("--batch", type=int, default=25, help="grasps per solve")
    ap.add_argument("--points", type=int, default=512, help="object points per grasp (paper: 512)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solver", nargs="*", default=[], metavar="KEY=VALUE", help="GraspSolverCfg overrides")
    ap.add_argument("--sim", nargs="*", default=[], metavar="KEY=VALUE", help="SimConfig overrides")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (one torch thread each)")
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--overwrite", action="store_true", help="discard the parts of another configuration")
    ap.add_argument("--report-only", action="store_true", help="only rebuild the tables and plots from the parts")
    ap.add_argument("--no-save-grasps", action="store_true", help="do not keep the grasp files (npz)")
    ap.add_argument("--quick", action="store_true",
                    help=f"CI: {QUICK_OBJECTS} objects, {QUICK_GRASPS} grasps, solver {QUICK_SOLVER}; "
                         f"the simulation protocol is unchanged")
    return ap


def setup(args, extra_cfg=None):
    """(objects, solver kwargs, sim kwargs, grasps, batch, config dict) from parsed args."""
    objects = resolve_objects(args.objects or default_objects(), args.split)
    solver_kw = {"num_points": args.points, **parse_kv(args.solver)}
    grasps, batch = args.grasps, args.batch
    if args.max_objects:
        objects = objects[:args.max_objects]
    if args.quick:
        objects = objects[:QUICK_OBJECTS]
        grasps = min(grasps, QUICK_GRASPS)
        solver_kw = {**solver_kw, **QUICK_SOLVER}
    batch = max(1, min(batch, grasps))
    sim_kw = parse_kv(args.sim)
    from g4g_torch.sim.evaluate import SimConfig
    from g4g_torch.solver import GraspSolverCfg

    try:
        full_solver = asdict(GraspSolverCfg(**solver_kw))
        full_sim = asdict(SimConfig(**sim_kw))
    except (TypeError, ValueError) as exc:
        raise SystemExit(f"--solver / --sim: {exc}") from None
    full_solver.pop("method")
    cfg = {"solver": json.loads(json.dumps(full_solver, default=str)), "sim": json.loads(json.dumps(full_sim, default=str)),
           "grasps": grasps, "batch": batch, "seed": args.seed, "scale": args.scale, **(extra_cfg or {})}
    return objects, solver_kw, sim_kw, grasps, batch, cfg


def main(argv=None) -> int:
    ap = make_parser()
    ap.add_argument("--hands", default="barrett,allegro,shadow,leap")
    ap.add_argument("--methods", default="game,player1")
    ap.add_argument("--order", default="object", choices=("object", "hand"),
                    help="work order: object by object (every hand), or hand by hand (in --hands order)")
    args = ap.parse_args(argv)
    hands = [h for h in args.hands.split(",") if h]
    methods = [m for m in args.methods.split(",") if m]
    for m in methods:
        if m not in METHODS:
            raise SystemExit(f"--methods: {m!r} is not one of {', '.join(METHODS)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    objects, solver_kw, sim_kw, grasps, batch, cfg = setup(args)
    log, _ = run_logger(out)

    commit = git_commit()
    meta = {"commit": commit, "seed": args.seed, "points": solver_kw["num_points"], "batch": batch,
            "hands": hands, "methods": methods, "quick": bool(args.quick),
            "objects_source": "CMapDataset split.csv" if any(o[3] for o in objects) else "listed objects",
            "split": args.split}
    if not args.report_only:
        check_config(out, cfg, args.overwrite)
        units, skipped = [], 0
        if args.order == "object":  # a partial run covers a prefix of the objects for every hand
            keys = [(o, h, m) for o in objects for h in hands for m in methods]
        else:  # hand by hand: a partial run has whole hands (and one partial hand)
            keys = [(o, h, m) for h in hands for o in objects for m in methods]
        for (oid, source, rel, split), h, m in keys:
            if part_path(out, h, m, oid).is_file():
                skipped += 1
                continue
            units.append({"hand": h, "method": m, "object": oid, "source": source, "split": split,
                          "scale": args.scale, "grasps": grasps, "batch": batch, "seed": args.seed,
                          "solver": solver_kw, "sim": sim_kw, "out": str(out), "commit": commit,
                          "save_grasps": not args.no_save_grasps})
        log(f"compare: {len(objects)} objects x {len(hands)} hands x {len(methods)} methods, {grasps} grasps each; "
            f"{skipped} units done before, {len(units)} to run on {args.workers} workers; commit {commit}")
        t0 = time.perf_counter()
        errors = []
        for r in run_units(units, args.workers, log):
            if not r["ok"]:
                errors.append({"hand": r["key"][0], "method": r["key"][1], "object": r["key"][2],
                               "error": r["error"]})
                log(r["trace"])
        if errors:
            atomic_write_text(out / "errors.json", json.dumps(errors, indent=2) + "\n")
        meta["wall_seconds_this_run"] = time.perf_counter() - t0
        meta["failed_units"] = errors
    build_report(out, hands, methods, objects, meta, log=log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
