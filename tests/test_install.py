"""A plain (non-editable) ``pip install .`` ships the robots as package data."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(not (REPO / "setup.cfg").exists(), reason="needs the source tree")
def test_plain_install_finds_robots(tmp_path):
    target = tmp_path / "site"
    src = tmp_path / "src"
    # build from a copy, so the checkout is left untouched (no build/ or egg-info)
    shutil.copytree(REPO, src, ignore=shutil.ignore_patterns(".git", "build", "*.egg-info", "__pycache__",
                                                              ".pytest_cache", "runs", "experiments"))
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                        "--no-index", "--quiet", "--target", str(target), str(src)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    code = ("import g4g_torch, pathlib; from g4g_torch.hand.registry import list_robots, robots_dir;"
            "from g4g_torch.hand.model import HandModel;"
            "assert 'site' in pathlib.Path(g4g_torch.__file__).parts, g4g_torch.__file__;"
            "names = list_robots(); print(names);"
            "[HandModel.from_name(n) for n in names]")
    env = dict(os.environ, PYTHONPATH=str(target))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    for n in ("barrett", "allegro", "shadow", "leap"):
        assert n in r.stdout
