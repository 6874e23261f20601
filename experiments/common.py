"""What the experiment scripts share: provenance, report files, a compare run's grasps, the
paired bootstrap.

A compare run (``experiments/compare.py --out DIR``) is a folder of ``g4g generate`` runs, one
per hand, variant and seed: ``DIR/runs/<hand>/<variant>/seed_<S>/`` (its ``config.json``,
``manifest.json`` and ``grasps/<object>/chunk_<c>.npz``). The chunk seeds depend on (seed,
object, chunk) only, so the same chunk of every hand and variant starts from the same cloud and
pose: a *solve* ``(seed, object, chunk)`` is the unit the comparisons pair on.
"""
from __future__ import annotations

import datetime
import json
import os
import platform
import shlex
import subprocess
import sys
from collections import defaultdict
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CORNER = float(np.sqrt(6.0))  #: |delta / eps| at a corner of the eps box: the grasp blocks nothing
FIRM = 1e-3  #: a grasp is firm when the certificate's escape |delta| is below this


# ----------------------------------------------------------------------------- provenance


def git_commit() -> str:
    """``git rev-parse --short HEAD`` of the checkout, or "unknown"."""
    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=str(REPO), capture_output=True,
                           text=True, timeout=20)
        return r.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(script: str, argv: List[str]) -> Dict[str, object]:
    """The command line, commit, hardware, date and package version, for every report."""
    import torch

    import g4g_torch

    hw = {"processor": platform.processor() or platform.machine(), "machine": platform.machine(),
          "cpu_count": os.cpu_count(), "torch_threads": torch.get_num_threads()}
    if torch.cuda.is_available():
        hw["gpu"] = torch.cuda.get_device_name(0)
    return {"command": shlex.join(["python", f"experiments/{script}", *argv]), "commit": git_commit(),
            "hardware": hw, "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "version": g4g_torch.__version__, "python": platform.python_version(), "torch": torch.__version__}


def provenance_md(p: Dict[str, object]) -> str:
    hw = p["hardware"]
    gpu = f", {hw['gpu']}" if hw.get("gpu") else ""
    return (f"Command: `{p['command']}`  \nCommit `{p['commit']}`, g4g_torch {p['version']}, {p['date']}, "
            f"{hw['processor']} with {hw['cpu_count']} CPUs{gpu}.\n")


def write_text(path: Path, text: str):
    """Write atomically, following the umask (the package's one writer)."""
    from g4g_torch.util.files import atomic_text

    return atomic_text(path, text)


def write_report(out: Path, name: str, data: Dict[str, object], markdown: str):
    """``out/<name>.json`` and ``out/<name>.md``; returns the JSON's path."""
    out = Path(out)
    write_text(out / f"{name}.json", json.dumps(data, indent=1, default=_json_default) + "\n")
    write_text(out / f"{name}.md", markdown.rstrip() + "\n")
    print(markdown, file=sys.stdout)
    return out / f"{name}.json"


def _json_default(x):
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON-serialisable: {type(x).__name__}")


def solver_options(items, flag: str = "--solver", **fixed) -> Dict[str, object]:
    """``KEY=VALUE`` items to the GraspSolverCfg fields they set (by their option keys, dotted for
    a group's field: ``p1.rescue_scale``), checked and converted by :mod:`g4g_torch.solver.options`
    (ValueError naming the flag, key and value). ``fixed``: the fields the caller sets itself
    (``method``, ``device``), refused among the items."""
    from g4g_torch.solver.options import as_options, parse_options, solver_cfg

    opts = parse_options(items or [], flag)
    values = as_options(solver_cfg(opts, flag, **fixed))
    return {k: values[k] for k in opts}


# ----------------------------------------------------------------------------- a compare run


def run_dirs(out: Path):
    """[(hand, variant, seed, folder)] of a compare run, sorted."""
    runs = []
    for cfg in sorted(Path(out).glob("runs/*/*/seed_*/config.json")):
        d = cfg.parent
        runs.append((d.parent.parent.name, d.parent.name, int(d.name[len("seed_"):]), d))
    return runs


def grasp_rows(folder: Path) -> List[Dict[str, object]]:
    """One dict per grasp of a ``g4g generate`` run folder (its chunk files)."""
    from g4g_torch.data.schema import chunk_files, read_grasps

    rows = []
    for f in chunk_files(folder):
        d = read_grasps(f, skip=("object_points",))
        B = d["qpos"].shape[0]
        sim, cert = bool(d["sim_labelled"]), bool(d.get("certified", False))
        for i in range(B):
            r = {"object": str(d["object_id"]), "chunk": int(d["chunk_index"]), "grasp": int(d["grasp_index"][i]),
                 "row": i, "file": f, "status": str(d["status"][i]), "J": float(d["J"][i]),
                 "penetration_m": float(d["violation_nominal"][i]), "escape": float(d["escape"][i]),
                 "solve_seconds": float(d["solve_seconds"]) / B}
            if sim:
                r["sim_seconds"] = float(d["sim_seconds"]) / B
                r["success_dro"] = bool(d["sim_success_dro"][i])
                r["success_strict"] = bool(d["sim_success_strict"][i])
                r["sim_penetration_m"] = float(d["sim_penetration_m"][i])
            if cert:
                r["certificate_escape"] = float(d["certificate_escape"][i])
                r["certificate_escape_normalised"] = float(d["certificate_escape_normalised"][i])
            rows.append(r)
    return rows


def add_run_arguments(ap, protocol: bool = True):
    """The options that choose a compare run's grasps: --run, --hands, --variants, --grasps and
    (``protocol``) --protocol."""
    ap.add_argument("--run", required=True, help="a compare.py output folder")
    ap.add_argument("--hands", default=None, help="only these hands (comma-separated)")
    ap.add_argument("--variants", default=None, help="only these variants (comma-separated)")
    ap.add_argument("--grasps", type=int, default=None, help="only the first N grasps of each object")
    if protocol:
        ap.add_argument("--protocol", default="dro", choices=("dro", "strict"))


def select_runs(out: Path, hands: Optional[str], variants: Optional[str]):
    """:func:`run_dirs` of a compare run, only the comma-separated ``hands`` / ``variants`` if given;
    SystemExit naming what is not there."""
    runs = run_dirs(out)
    if not runs:
        raise SystemExit(f"{out}: no compare.py runs (runs/<hand>/<variant>/seed_<S>/config.json)")
    for name, want, i in (("--hands", hands, 0), ("--variants", variants, 1)):
        if want:
            sel = [x for x in want.split(",") if x]
            missing = sorted(set(sel) - {r[i] for r in runs})
            if missing:
                raise SystemExit(f"{name}: {', '.join(missing)} not in {out} (there: "
                                 f"{', '.join(sorted({r[i] for r in runs}))})")
            runs = [r for r in runs if r[i] in sel]
    return runs


# ----------------------------------------------------------------------------- statistics


def by_solve(rows, key: str) -> Dict[tuple, np.ndarray]:
    """{(seed, object, chunk): values of ``key``} over the rows that have it."""
    out = defaultdict(list)
    for r in rows:
        if key in r:
            out[(r["seed"], r["object"], r["chunk"])].append(float(r[key]))
    return {k: np.asarray(v) for k, v in out.items()}


def paired_interval(base: Dict[tuple, np.ndarray], other: Dict[tuple, np.ndarray], stat=np.mean,
                    draws: int = 2000, level: float = 0.9, seed: int = 0):
    """(difference, low, high, solves): ``stat(other) - stat(base)`` over the solves both have, and its
    ``level`` interval from a bootstrap that draws whole solves, the same ones for both.

    The grasps of one solve share one L-BFGS and one start pose, so they are not independent;
    resampling solves, paired, respects that."""
    keys = sorted(set(base) & set(other))
    if not keys:
        return float("nan"), float("nan"), float("nan"), 0
    b, o = [base[k] for k in keys], [other[k] for k in keys]
    diff = float(stat(np.concatenate(o)) - stat(np.concatenate(b)))
    rng = np.random.default_rng(seed)
    d = np.empty(draws)
    for i in range(draws):
        pick = rng.integers(0, len(keys), len(keys))
        d[i] = stat(np.concatenate([o[j] for j in pick])) - stat(np.concatenate([b[j] for j in pick]))
    lo, hi = np.quantile(d, [(1 - level) / 2, (1 + level) / 2])
    return diff, float(lo), float(hi), len(keys)
