"""``g4g objects``: list the built-in objects."""
from __future__ import annotations

import logging

from g4g_torch.cli.common import emit

logger = logging.getLogger("g4g_torch")


def cmd_objects(args) -> int:
    from g4g_torch.objects import BUILTIN_OBJECTS, ObjectModel

    rows = []
    for n in BUILTIN_OBJECTS:
        o = ObjectModel.builtin(n)
        d = o.describe()
        rows.append({"name": n, "extents_m": [round(float(e), 5) for e in d["extents_m"]],
                     "volume_m3": float(d["volume_m3"]), "mass_kg": float(d["mass_kg"])})
    text = "\n".join(f"{r['name']:<14} extents {' x '.join(f'{e * 100:.1f}' for e in r['extents_m'])} cm  "
                     f"volume {r['volume_m3'] * 1e6:.1f} cm^3" for r in rows)
    emit(rows, args.json, text)
    return 0


def register(subparsers):
    o = subparsers.add_parser("objects", help="list the built-in objects")
    o.add_argument("--json", action="store_true")
    o.set_defaults(func=cmd_objects)
