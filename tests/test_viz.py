"""Pictures (g4g viz), the 3-D page (g4g viz --html), the replay and its videos (g4g eval --video),
and TensorBoard images."""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")  # before any import of mujoco in this process

CHROMIUM = next((p for p in (shutil.which("chromium"), shutil.which("chromium-browser"),
                             shutil.which("google-chrome")) if p), None)
FAST = ["--points", "32", "--solver", "p1.W=2", "--solver", "al.inner_iters=3"]


def _egl_ok():
    """Whether an offscreen MuJoCo render works here (EGL)."""
    code = ("import os; os.environ.setdefault('MUJOCO_GL','egl'); import mujoco; "
            "m=mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\".1\"/></worldbody></mujoco>'); "
            "r=mujoco.Renderer(m,32,32); r.update_scene(mujoco.MjData(m)); r.render()")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=120).returncode == 0


needs_gl = pytest.mark.skipif(not _egl_ok(), reason="no offscreen OpenGL (EGL) for MuJoCo's renderer here")


@pytest.fixture(scope="module")
def grasp_file(tmp_path_factory):
    """A 3-grasp barrett / cube_small grasp file (Player 1 only, tiny settings)."""
    from g4g_torch.cli.main import main

    out = tmp_path_factory.mktemp("viz") / "g.npz"
    assert main(["grasp", "--robot", "barrett", "--object", "cube_small", "--num", "3", "--method", "player1",
                 "--certify-starts", "2", *FAST, "--out", str(out)]) == 0
    return out


def _png(path):
    import matplotlib.image as mpimg

    return mpimg.imread(str(path))


# ----------------------------------------------------------------------------- pictures


@needs_gl
def test_viz_picture_and_grid(grasp_file, tmp_path, capsys):
    import json

    from g4g_torch.cli.main import main

    png = tmp_path / "p.png"
    capsys.readouterr()
    assert main(["viz", str(grasp_file), "--index", "1", "--out", str(png), "--size", "160", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["out"] == str(png) and doc["index"] == 1
    im = _png(png)
    assert im.shape[1] >= 3 * 160 and im.shape[0] >= 160
    body = im[int(0.12 * im.shape[0]):, :, :3]
    assert np.std(body) > 0.05  # not a blank picture: a hand and an object on the background
    # an orange object is in the picture
    orange = (body[..., 0] > 0.6) & (body[..., 1] > 0.25) & (body[..., 1] < 0.65) & (body[..., 2] < 0.35)
    assert orange.sum() > 50
    sheet = tmp_path / "s.png"
    assert main(["viz", str(grasp_file), "--grid", "3", "--size", "96", "--out", str(sheet)]) == 0
    assert _png(sheet).shape[1] >= 2 * 96
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporaries left


def test_viz_bad_input_names_it(grasp_file, tmp_path, capsys):
    from g4g_torch.cli.main import main

    capsys.readouterr()
    assert main(["viz", str(grasp_file), "--index", "7", "--out", str(tmp_path / "x.png")]) == 2
    assert "out of range" in capsys.readouterr().err and not (tmp_path / "x.png").exists()
    assert main(["viz", str(grasp_file), "--out", str(tmp_path / "x.gif")]) == 2
    assert "x.gif" in capsys.readouterr().err
    assert main(["viz", str(grasp_file)]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["viz", str(grasp_file), "--html", str(tmp_path / "x.txt")]) == 2
    assert "x.txt" in capsys.readouterr().err


# ----------------------------------------------------------------------------- the 3-D page


def _page(grasp_file, tmp_path):
    from g4g_torch.cli.main import main

    html = tmp_path / "g.html"
    assert main(["viz", str(grasp_file), "--html", str(html)]) == 0
    return html


def test_html_page_holds_the_traces(grasp_file, tmp_path):
    html = _page(grasp_file, tmp_path)
    text = html.read_text(encoding="utf-8")
    assert "<script" in text and "Plotly.newPlot" in text
    assert not re.search(r"<script[^>]+src=[\"']https?://", text)  # plotly.js inlined: one self-contained file
    from g4g_torch.viz.html import grasp_figure
    from g4g_torch.viz.picture import load_items

    cache: dict = {}
    fig = grasp_figure(load_items(grasp_file, 0, 3, cache), cache)
    names = [t.name for t in fig.data]
    assert names.count("hand") == 3 and names.count("point set") == 3 and names.count("contacts") == 3
    assert any(n.startswith("object") for n in names)
    hand = next(t for t in fig.data if t.name == "hand")
    assert hand.type == "mesh3d" and len(hand.i) > 100
    assert len(fig.layout.sliders) == 1 and len(fig.layout.sliders[0].steps) == 3
    # the point set is a legend toggle: hidden until clicked
    assert next(t for t in fig.data if t.name == "point set").visible == "legendonly"
    # each slider step shows exactly one grasp's hand
    for k, step in enumerate(fig.layout.sliders[0].steps):
        vis = step.args[0]["visible"]
        shown = [i for i, t in enumerate(fig.data) if t.name == "hand" and vis[i] is True]
        assert len(shown) == 1
    for t in ("hand", "contacts", "point set"):
        assert f'"name":"{t}"' in text


@pytest.mark.slow
def test_html_page_draws_in_headless_chromium(grasp_file, tmp_path):
    if CHROMIUM is None:
        pytest.skip("no chromium / google-chrome on PATH: the page is not opened in a browser")
    html = _page(grasp_file, tmp_path)
    shot = tmp_path / "shot.png"
    r = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader",
                        "--enable-unsafe-swiftshader", "--hide-scrollbars", f"--screenshot={shot}",
                        "--window-size=900,800", "--virtual-time-budget=20000", "--enable-logging=stderr", "--v=0",
                        f"--user-data-dir={tmp_path / 'profile'}", html.resolve().as_uri()],
                       capture_output=True, text=True, timeout=300)
    log = r.stdout + r.stderr
    assert shot.is_file(), f"chromium wrote no screenshot (exit {r.returncode}):\n{log[-3000:]}"
    errors = [ln for ln in log.splitlines() if "Uncaught" in ln or
              ("CONSOLE" in ln and re.search(r"\b(Error|error)\b", ln) and "GL Driver Message" not in ln)]
    assert not errors, "console errors:\n" + "\n".join(errors)
    im = _png(shot)[..., :3]
    h, w = im.shape[:2]
    plot = im[int(0.15 * h):int(0.8 * h), int(0.2 * w):int(0.9 * w)]  # the 3-D scene, not the legend or slider
    coloured = (np.abs(plot - 1.0).max(axis=-1) > 0.1).mean()
    assert coloured > 0.02, f"the 3-D scene looks blank ({coloured:.3%} non-white pixels)"
    # the hand's blue-grey and the object's orange are both drawn
    orange = (plot[..., 0] > 0.6) & (plot[..., 2] < 0.4) & (plot[..., 0] - plot[..., 2] > 0.3)
    blue = (plot[..., 2] > plot[..., 0] + 0.05) & (plot[..., 2] > 0.3)
    assert orange.mean() > 0.001 and blue.mean() > 0.005


# ----------------------------------------------------------------------------- replay and videos


@pytest.mark.slow
def test_replay_reaches_the_verdict_of_evaluate(grasp_file):
    from g4g_torch.data.evaluate import load_eval_inputs
    from g4g_torch.sim.evaluate import SimConfig, evaluate
    from g4g_torch.sim.replay import replay

    _, hand_cfg, obj, qpos = load_eval_inputs(grasp_file)
    cfg = SimConfig(grasp_s=0.3, push_s=0.2)
    res = evaluate(hand_cfg, obj, qpos[:2], cfg)
    for i in range(2):
        for proto in ("dro", "strict"):
            rep = replay(hand_cfg, obj, qpos[i], cfg, protocol=proto, every=5)
            assert rep.success == bool(getattr(res, f"success_{proto}")[i]), (i, proto)
            for k in ("disp_dro", "disp_max", "rot_max"):
                ref = float(res.details[f"{proto}_{k}"][i])
                assert np.isclose(getattr(rep, k), ref, rtol=1e-6, atol=1e-9) or (np.isinf(ref) and not rep.finite), \
                    (i, proto, k, getattr(rep, k), ref)
            n = 1 + (int(round(0.3 / cfg.timestep)) + 6 * int(round(0.2 / cfg.timestep))) // 5
            assert rep.hand_q.shape == (n, len(hand_cfg.tree.joint_names)) and rep.obj_pos.shape == (n, 3)
            assert rep.push_disp.shape == (6,) and set(np.unique(rep.phase)) <= set(range(7))
    with pytest.raises(ValueError, match="protocol"):
        replay(hand_cfg, obj, qpos[0], cfg, protocol="nope")
    with pytest.raises(ValueError, match="qpos"):
        replay(hand_cfg, obj, qpos[0][:-1], cfg)


@needs_gl
@pytest.mark.slow
def test_eval_video(grasp_file, tmp_path, capsys):
    import json

    import imageio.v2 as imageio

    from g4g_torch.cli.main import main

    capsys.readouterr()
    assert main(["eval", str(grasp_file), "--video", str(tmp_path / "v"), "--video-index", "2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    (v,) = doc["videos"]
    assert v["index"] == 2 and v["same_verdict"] and v["success"] == doc["samples"][2]["success"]
    assert len(v["push_displacement_m"]) == 6
    r = imageio.get_reader(v["video"])
    meta = r.get_meta_data()
    assert meta["fps"] == 30 and 6.5 < meta["duration"] < 7.5
    assert r.get_data(10).std() > 5  # a picture, not a blank frame
    r.close()
    assert main(["eval", str(grasp_file), "--video", str(tmp_path / "w"), "--video-index", "9"]) == 2
    assert "--video-index 9" in capsys.readouterr().err


# ----------------------------------------------------------------------------- TensorBoard images


@needs_gl
@pytest.mark.slow
def test_tensorboard_images_per_round(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from g4g_torch.cli.main import main

    tb = tmp_path / "tb"
    assert main(["grasp", "--robot", "barrett", "--object", "cube_small", "--num", "3", "--rounds", "2",
                 "--p2-starts", "2", "--certify-starts", "0", *FAST, "--tensorboard", str(tb),
                 "--tensorboard-images", "2"]) == 0
    ea = EventAccumulator(str(tb), size_guidance={"images": 0})
    ea.Reload()
    tags = ea.Tags()["images"]
    assert sorted(t.rsplit("/", 1)[1] for t in tags) == ["game_0", "game_1"]
    ev = ea.Images(tags[0])
    assert len(ev) >= 1 and ev[0].width == 256 and ev[0].encoded_image_string[:4] == b"\x89PNG"
    assert any(t.endswith("delta_norm_median") for t in ea.Tags()["scalars"])


def test_layering_of_the_new_modules():
    """sim.replay imports no viz; viz.mjscene needs no torch at import."""
    src = Path(__file__).resolve().parents[1] / "g4g_torch"
    assert "g4g_torch.viz" not in (src / "sim" / "replay.py").read_text()
    assert "import torch" not in (src / "viz" / "mjscene.py").read_text()
