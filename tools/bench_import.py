"""Time ``import g4g_torch`` and ``g4g --help`` in fresh interpreters (median of N runs).

    python tools/bench_import.py [--runs 7] [--json]
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time


def _time(cmd, runs):
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        out.append(time.perf_counter() - t0)
    return statistics.median(out), min(out), max(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.runs < 1:
        raise SystemExit("--runs must be >= 1")
    res = {}
    for label, cmd in [("python -c pass", [sys.executable, "-c", "pass"]),
                       ("import g4g_torch", [sys.executable, "-c", "import g4g_torch"]),
                       ("g4g --help", [sys.executable, "-m", "g4g_torch.cli", "--help"])]:
        med, lo, hi = _time(cmd, a.runs)
        res[label] = {"median_s": med, "min_s": lo, "max_s": hi}
    if a.json:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            print(f"{k:<18} median {v['median_s']:.3f} s (min {v['min_s']:.3f}, max {v['max_s']:.3f}, {a.runs} runs)")


if __name__ == "__main__":
    main()
