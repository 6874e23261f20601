#!/usr/bin/env python
"""Pool game_report.py runs and compare each game variant with a baseline, with a bootstrap
interval that respects how the grasps were made.

The grasps of one solve share one L-BFGS (one summed objective, one line search), and they start
from the same PCA-aligned pose, so they are not independent: a batch often ends in one mode (all
16 of a batch on the mug's handle, say). The interval on the difference of medians therefore
resamples whole solves, not grasps. A solve is a (robot, object, seed) key; the variants of a
run share the keys (the same objects, seeds and starts), so the resampling is paired: each
bootstrap draw picks keys with replacement and compares the variant's grasps in those keys with
the baseline's.

    python experiments/pool_reports.py RUN_DIR[=LABEL] [RUN_DIR[=LABEL] ...] [--baseline game] [--across] [--json OUT.json]

A RUN_DIR is game_report.py's ``--out`` folder (its ``grasps.csv``), or the CSV itself. With
``=LABEL``, only that run's default rows (variant ``game``) are read, as the variant LABEL: two
runs of the same objects and seeds by two versions of the code, ``OLD=before NEW``, are then
compared like two variants of one run (their solves pair on object and seed; on the object alone
when a CSV has no seed column, and then each run must be of one seed). With ``--across``, every
run's solves pair on object and seed: a run of variants only (``game_report.py --methods ""
--variants ...``) then compares with the default rows of an earlier run of the same seeds and
code. Wherever solves pair across runs, a (robot, variant) may come from one run per seed only. The
table per robot and variant: grasps and solves pooled, the median of ``--column`` (default the
normalised escape |delta / eps|), its difference from the baseline's with a 90 % interval, the
share of grasps that Player 2 escapes to a corner of the eps box (|delta / eps| within 0.1 % of
sqrt(6): the grasp blocks nothing), the 'infeasible' games and the mean seconds per grasp.
"""
import argparse
import csv
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

CORNER = math.sqrt(6.0)  #: |delta / eps| at a corner of the eps box
CORNER_REL = 1e-3  #: an escape within this fraction of CORNER counts as one to the corner
NEEDED = ("robot", "variant", "object", "status", "seconds_per_grasp")


def read_rows(sources, column, across=False):
    """Rows of the game_report CSVs in ``sources`` (folders or files), each tagged with its solve key.
    ``across``: solves pair across the files on (object, seed), as for labelled sources."""
    rows = []
    labelled = across or any(_split_label(src)[1] for src in sources)
    origin = {}  # (robot, variant, key) -> its file: where keys pair across files, one file each
    seeded = True  # labelled runs pair on (object, seed); on the object alone if a run has no seeds
    for i, src in enumerate(sources):
        src, label = _split_label(src)
        p = Path(src)
        f = p / "grasps.csv" if p.is_dir() else p
        if not f.is_file():
            raise SystemExit(f"pool_reports: {src}: no such game_report CSV (expected {f})")
        with open(f, newline="") as fh:
            data = list(csv.DictReader(fh))
        if not data:
            raise SystemExit(f"pool_reports: {f}: no rows")
        missing = [c for c in NEEDED + (column,) if c not in data[0]]
        if missing:
            raise SystemExit(f"pool_reports: {f}: missing column(s) {missing}")
        if label:
            data = [dict(r, variant=label) for r in data if r.get("variant") == "game"]
            if not data:
                raise SystemExit(f"pool_reports: {f}: no rows of the default variant 'game' to label {label!r}")
        for n, r in enumerate(data, start=2):
            try:
                value = float(r[column])
                secs = float(r["seconds_per_grasp"])
            except ValueError:
                raise SystemExit(f"pool_reports: {f}, line {n}: {column} or seconds_per_grasp is not a number") from None
            # a solve: its seed when the CSV has one, else one solve per object in each file;
            # runs of labelled sources pair across files (the same seeds, another code version)
            seed = r.get("seed") or f"file{i}"
            seeded &= bool(r.get("seed"))
            key = (r["object"], str(seed) if labelled else f"{i}:{seed}")
            if across and not r.get("seed"):
                raise SystemExit(f"pool_reports: {f}, line {n}: --across needs a seed column")
            if labelled:  # keys pair across files: two files' rows of one variant would merge
                first = origin.setdefault((r["robot"], r["variant"], key), f)
                if first != f:
                    raise SystemExit(f"pool_reports: robot {r['robot']!r}, variant {r['variant']!r}, "
                                     f"object {r['object']!r}, seed {seed} is in both {first} and {f}")
            rows.append({"robot": r["robot"], "variant": r["variant"], "key": key,
                         "status": r["status"], "value": value, "seconds": secs})
    if labelled and not seeded:  # an older CSV without seeds: each run must then hold one seed
        for r in rows:
            r["key"] = (r["key"][0], "")
    return rows


def _split_label(src):
    """``PATH=LABEL`` -> (PATH, LABEL); a plain path (or one that exists as given) -> (path, None)."""
    src = str(src)
    if "=" not in src or Path(src).exists():
        return src, None
    path, label = src.rsplit("=", 1)
    if not label:
        raise SystemExit(f"pool_reports: {src}: empty label after '='")
    return path, label


def paired_interval(base, other, draws, rng, level=0.9):
    """(low, high, keys) of median(other) - median(base) over a paired bootstrap of the solve keys.

    ``base`` and ``other``: {key: np.ndarray of the grasps' values}; only the keys both have.
    """
    keys = sorted(set(base) & set(other))
    if not keys:
        return float("nan"), float("nan"), 0
    diffs = np.empty(draws)
    for d in range(draws):
        pick = [keys[j] for j in rng.integers(0, len(keys), len(keys))]
        diffs[d] = (np.median(np.concatenate([other[k] for k in pick]))
                    - np.median(np.concatenate([base[k] for k in pick])))
    lo, hi = np.quantile(diffs, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi), len(keys)


def summarise(rows, baseline, draws=2000, seed=0):
    """{robot: {variant: stats}}; each variant against ``baseline`` of the same robot."""
    rng = np.random.default_rng(seed)
    out = {}
    for robot in sorted({r["robot"] for r in rows}):
        groups = {}
        for r in rows:
            if r["robot"] == robot:
                groups.setdefault(r["variant"], {}).setdefault(r["key"], []).append(r)
        if baseline not in groups:
            raise SystemExit(f"pool_reports: robot {robot!r} has no baseline variant {baseline!r} "
                             f"(variants: {sorted(groups)})")
        values = {v: {k: np.array([r["value"] for r in rs]) for k, rs in g.items()} for v, g in groups.items()}
        base_med = float(np.median(np.concatenate(list(values[baseline].values()))))
        out[robot] = {}
        for v, g in groups.items():
            allr = [r for rs in g.values() for r in rs]
            x = np.array([r["value"] for r in allr])
            med = float(np.median(x))
            st = {"grasps": len(allr), "solves": len(g), "median": med,
                  "median_minus_baseline": med - base_med,
                  "corner_fraction": float(np.mean(x >= CORNER * (1.0 - CORNER_REL))),
                  "infeasible": sum(r["status"] == "infeasible" for r in allr),
                  "seconds_per_grasp": float(np.mean([r["seconds"] for r in allr]))}
            if v != baseline:
                lo, hi, st["paired_solves"] = paired_interval(values[baseline], values[v], draws, rng)
                st["interval_90"] = [lo, hi]
            out[robot][v] = st
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="game_report.py output folders (or their grasps.csv), "
                    "each optionally =LABEL (its default rows as variant LABEL)")
    ap.add_argument("--baseline", default="game", help="the variant the others are compared with")
    ap.add_argument("--column", default="escape_normalised", help="the CSV column to compare")
    ap.add_argument("--draws", type=int, default=2000, help="bootstrap draws")
    ap.add_argument("--seed", type=int, default=0, help="the bootstrap's seed")
    ap.add_argument("--across", action="store_true", help="pair the solves across runs on object and seed "
                    "(runs of the same seeds holding different variants)")
    ap.add_argument("--json", default=None, help="also write the table as JSON here")
    args = ap.parse_args(argv)
    if args.draws < 1:
        raise SystemExit(f"pool_reports: --draws must be >= 1, got {args.draws}")
    table = summarise(read_rows(args.runs, args.column, args.across), args.baseline, args.draws, args.seed)
    print(f"| robot | variant | grasps (solves) | median {args.column} | minus {args.baseline} (90 % interval) "
          f"| at the box corner | infeasible | s/grasp |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for robot, d in table.items():
        for v, s in d.items():
            diff = "" if v == args.baseline else (f"{s['median_minus_baseline']:+.3f} "
                                                  f"({s['interval_90'][0]:+.3f}, {s['interval_90'][1]:+.3f})")
            print(f"| {robot} | {v} | {s['grasps']} ({s['solves']}) | {s['median']:.3f} | {diff} | "
                  f"{s['corner_fraction']:.0%} | {s['infeasible']} | {s['seconds_per_grasp']:.2f} |")
    if args.json:
        tmp = Path(args.json).with_name("." + Path(args.json).name + ".tmp")
        tmp.write_text(json.dumps({"runs": [str(r) for r in args.runs], "baseline": args.baseline,
                                   "column": args.column, "draws": args.draws, "results": table}, indent=2))
        os.replace(tmp, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
