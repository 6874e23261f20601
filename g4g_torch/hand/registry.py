"""The hands shipped with g4g_torch, and resolution of robot names or config paths."""
from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import List, Optional

from g4g_torch.hand.config import ConfigError

__all__ = ["robots_dir", "list_robots", "resolve_robot_config", "reference_dir"]


def robots_dir() -> Path:
    """Folder holding the shipped hands.

    Installed (regular or editable) it is the package ``g4g_torch.robots``; from a source
    tree that was not installed it is ``robots/`` beside the package.
    """
    try:
        return Path(str(resources.files("g4g_torch.robots")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "robots"


def list_robots() -> List[str]:
    """Names of the shipped hands, sorted."""
    root = robots_dir()
    return sorted(p.name for p in root.iterdir() if (p / "config.yaml").is_file())


def resolve_robot_config(name_or_path: str | os.PathLike) -> Path:
    """A shipped robot's name, or the path of a user's config.yaml, to a config path."""
    s = str(name_or_path)
    p = Path(s)
    if p.suffix.lower() in (".yaml", ".yml") or os.sep in s or "/" in s:
        if not p.is_file():
            raise ConfigError(f"{p}: config file not found")
        return p
    cand = robots_dir() / s / "config.yaml"
    if cand.is_file():
        return cand
    raise ConfigError(f"unknown robot {s!r}; shipped robots: {', '.join(list_robots())}, "
                      "or give the path of a config.yaml")


def reference_dir() -> Optional[Path]:
    """The folder with reference hand models and datasets, or None when absent.

    ``$G4G_REFERENCE_DIR`` when set; otherwise ``shared/`` beside a source checkout.
    """
    env = os.environ.get("G4G_REFERENCE_DIR")
    if env:
        p = Path(env)
        return p if p.is_dir() else None
    here = Path(__file__).resolve().parent.parent
    for cand in (here.parent / "shared", Path.cwd().parent / "shared"):
        if cand.is_dir():
            return cand
    return None
