"""Atomic output files: a temporary file in the same folder, fsync, then a rename.

A reader never sees a half-written file, and an interrupted writer leaves at most a hidden
``.<name>.tmp*`` beside the target (:func:`stale_temporaries` finds them). The finished file has
the mode an ordinary ``open(path, "w")`` would give it (``0o666`` less the umask), not the
``0o600`` of :func:`tempfile.mkstemp`.

    from g4g_torch.util.files import atomic_json, atomic_savez, atomic_write
    atomic_savez("out/grasps.npz", {"qpos": qpos})
    atomic_json("out/summary.json", {"n": 3})
    atomic_write("out/plot.png", lambda tmp: fig.savefig(tmp), suffix=".png")

Nothing here imports torch.
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Callable, Dict, List

__all__ = ["atomic_write", "atomic_savez", "atomic_json", "atomic_text", "current_umask", "stale_temporaries"]


def current_umask() -> int:
    """The process's umask (read from /proc where it can be, else set and restored)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _temp_prefix(path: Path) -> str:
    return f".{path.name}.tmp"


def stale_temporaries(path) -> List[Path]:
    """Temporary files an interrupted :func:`atomic_write` of ``path`` left behind."""
    path = Path(path)
    if not path.parent.is_dir():
        return []
    return sorted(path.parent.glob(_temp_prefix(path) + "*"))


def atomic_write(path, write_fn: Callable[[str], None], suffix: str = "", fsync: bool = True) -> Path:
    """Write ``path`` atomically: ``write_fn(tmp)`` writes a temporary file in the same folder
    (named ``.<name>.tmp<random><suffix>``; give ``suffix`` where the writer infers the format
    from the name, e.g. ``".png"``), which is then given the umask's mode, fsynced and renamed
    over ``path``. On any error the temporary file is removed and ``path`` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(path), suffix=suffix, dir=str(path.parent))
    os.close(fd)
    try:
        write_fn(tmp)
        os.chmod(tmp, 0o666 & ~current_umask())
        if fsync:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def atomic_savez(path, arrays: Dict[str, object], compressed: bool = True) -> Path:
    """Write a dict of numpy arrays as an npz, atomically (the name is kept as given: no ``.npz``
    is appended)."""
    import numpy as np

    save = np.savez_compressed if compressed else np.savez

    def w(tmp):
        with open(tmp, "wb") as fh:
            save(fh, **arrays)

    return atomic_write(path, w, suffix=".npz")


def atomic_json(path, obj, indent: int = 1, sort_keys: bool = True, default=float) -> Path:
    """Write ``obj`` as JSON (and a final newline), atomically."""
    text = json.dumps(obj, indent=indent, sort_keys=sort_keys, default=default) + "\n"
    return atomic_text(path, text)


def atomic_text(path, text: str, encoding: str = "utf-8") -> Path:
    """Write a text file atomically."""
    def w(tmp):
        with open(tmp, "w", encoding=encoding) as fh:
            fh.write(text)

    return atomic_write(path, w)
