"""``g4g viz``: draw one grasp of a grasp file, a ``g4g generate`` chunk or a ``g4g generate`` output folder."""
from __future__ import annotations

import logging

from g4g_torch.cli.common import emit

logger = logging.getLogger("g4g_torch")


def cmd_viz(args) -> int:
    from g4g_torch.viz.render import draw_grasp

    if not str(args.out).lower().endswith(".png"):
        raise ValueError(f"--out {args.out}: only .png output is supported")
    draw_grasp(args.file, args.index, args.out)
    emit({"out": str(args.out), "index": args.index}, args.json, f"wrote {args.out}")
    return 0


def register(subparsers):
    v = subparsers.add_parser("viz", help="draw one grasp of a grasp file to a PNG (headless)")
    v.add_argument("file", metavar="PATH",
                   help="a grasp file (g4g grasp --out), a g4g generate chunk, or a g4g generate output folder")
    v.add_argument("--index", type=int, default=0,
                   help="which grasp (for a folder: counted over all its chunks, in sorted order)")
    v.add_argument("--out", required=True, help="output .png")
    v.add_argument("--json", action="store_true")
    v.set_defaults(func=cmd_viz)
