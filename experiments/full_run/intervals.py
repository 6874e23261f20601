#!/usr/bin/env python
"""The paired intervals of the full run: game minus Player1 per hand and protocol, from the
per-grasp tables of the runs (kept in git at commit 15c9398), with the bootstrap of
``experiments/common.py`` (whole objects resampled, the same ones for both methods; 2000
draws, seed 0). Writes ``experiments/full_run/intervals.json``.

    python experiments/full_run/intervals.py
"""
import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
import common as C  # noqa: E402

COMMIT = "15c9398"
TABLES = {  # name -> (per-grasp table at COMMIT, its key for the solve, filter)
    "full_run": ("experiments/results/compare/grasps.csv", None),
    "full_run_validate": ("experiments/results/compare/grasps.csv", "validate"),
    "validate_rescue": ("experiments/results/compare_rescue_validate/grasps.csv", None),
    "force_sweep": ("experiments/results/force_sweep/sweep.csv", None),
}


def table(path):
    r = subprocess.run(["git", "show", f"{COMMIT}:{path}"], cwd=str(C.REPO), capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"git show {COMMIT}:{path}: {r.stderr.strip()} (needs the repository's history)")
    return list(csv.DictReader(io.StringIO(r.stdout)))


def paired(rows, key):
    """{hand: game - player1 of ``key``} with the interval, over the objects."""
    out = {}
    for hand in dict.fromkeys(r["hand"] for r in rows):
        sel = {m: [{"seed": 0, "object": r["object"], "chunk": 0, "v": float(r[key])}
                   for r in rows if r["hand"] == hand and r["method"] == m] for m in ("game", "player1")}
        d, lo, hi, n = C.paired_interval(C.by_solve(sel["player1"], "v"), C.by_solve(sel["game"], "v"), np.mean)
        out[hand] = {"game": float(np.mean([x["v"] for x in sel["game"]])),
                     "player1": float(np.mean([x["v"] for x in sel["player1"]])),
                     "game_minus_player1": d, "interval_90": [lo, hi], "paired_objects": n}
    return out


def main() -> int:
    res = {}
    for name, (path, split) in TABLES.items():
        rows = table(path)
        if split:
            rows = [r for r in rows if r["split"] == split]
        if name == "force_sweep":
            value = lambda r: float(r["force_scale" if r["sweep"] == "force" else "friction"])  # noqa: E731
            points = sorted({(r["sweep"], value(r)) for r in rows})
            res[name] = {f"{s} {v:g}": paired([r for r in rows if r["sweep"] == s and value(r) == v], "success")
                         for s, v in points}
        else:
            res[name] = {p: paired(rows, f"success_{p}") for p in ("dro", "strict")}
    C.write_text(HERE / "intervals.json", json.dumps({"commit_of_the_tables": COMMIT, "draws": 2000,
                                                      "level": 0.9, "results": res}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
