"""The MuJoCo disturbance test (g4g_torch.sim.evaluate): physics with known answers, the controller, the CLI."""
import json
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest

from g4g_torch.hand.config import load_hand_config
from g4g_torch.objects import ObjectModel
from g4g_torch.hand.registry import resolve_robot_config
from g4g_torch.sim.evaluate import DIRECTIONS, PROTOCOLS, SimConfig, evaluate, get_scene, grasp_controls, simulate
from g4g_torch.sim.scene import build_scene, collision_pieces, mass_properties

pytestmark = pytest.mark.sim  # every test here runs MuJoCo

#: the protocol's push order, written out independently of the module
PUSHES = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1)]

HALF = 0.02  # cube_small is 4 cm


def _cage_hand(tmp_path, walls=("px", "nx", "py", "ny", "pz", "nz"), gap=0.0005):
    """A user hand whose base is a box cage around cube_small (walls ``gap`` from its faces) and
    one hinge finger far from the object; the MJCF has no actuator (the simulator adds one)."""
    t = 0.002
    c = HALF + gap + t / 2
    pos = {"px": (c, 0, 0), "nx": (-c, 0, 0), "py": (0, c, 0), "ny": (0, -c, 0), "pz": (0, 0, c), "nz": (0, 0, -c)}
    size = {"x": (t / 2, 0.03, 0.03), "y": (0.03, t / 2, 0.03), "z": (0.03, 0.03, t / 2)}
    geoms = "\n".join(
        f'<geom name="wall_{w}" type="box" pos="{" ".join(map(str, pos[w]))}" size="{" ".join(map(str, size[w[1]]))}"/>'
        for w in walls)
    (tmp_path / "cage.xml").write_text(textwrap.dedent(f"""\
        <mujoco model="cage">
          <worldbody>
            <body name="cage">
              {geoms}
              <body name="finger" pos="0 0 0.2">
                <joint name="f1" type="hinge" axis="0 1 0" range="-1 1" damping="0.1"/>
                <geom name="finger_c" type="capsule" fromto="0 0 0 0.03 0 0" size="0.005"/>
              </body>
            </body>
          </worldbody>
        </mujoco>
        """))
    (tmp_path / "config.yaml").write_text(textwrap.dedent("""\
        name: cage
        model: cage.xml
        spheres: [{frame: finger, radius: 0.01}]
        contacts: [{frame: finger, radius: 0.01}]
        """))
    return load_hand_config(tmp_path / "config.yaml")


def _identity_grasp(n=1, root=(0.0, 0.0, 0.0)):
    q = np.zeros((n, 8))
    q[:, :3] = root
    q[:, 3] = 1.0
    return q


@pytest.fixture(scope="module")
def barrett():
    return load_hand_config(resolve_robot_config("barrett"))


def test_defaults_are_the_protocols():
    c = SimConfig()
    assert c.protocol == "dro" and c.grasp_s == 1.0 and c.push_s == 1.0
    assert [tuple(d) for d in c.directions] == PUSHES
    assert c.for_protocol("dro") == (3.0, 0.5) and c.for_protocol("strict") == (0.3, 2.0)
    assert c.density == 500.0 and c.max_displacement_m == 0.02
    assert c.max_rotation_deg == 15.0 and c.max_penetration_m == 0.005
    assert SimConfig(protocol="strict", force_scale=5.0).for_protocol("strict") == (0.3, 5.0)
    with pytest.raises(ValueError, match="'bogus'"):
        SimConfig(protocol="bogus")


@pytest.mark.parametrize("name", ["cube_small", "cylinder_can", "mug", "cone"])
def test_mass_is_density_times_volume(tmp_path, name):
    """The simulated body's mass is 500 x the volume of the pieces it collides with."""
    obj = ObjectModel.builtin(name)
    hand = _cage_hand(tmp_path, walls=())
    scene = build_scene(hand, obj, density=500.0)
    pieces, _ = collision_pieces(obj)
    volume = sum(abs(float(p.volume)) for p in pieces)
    assert scene.mass == pytest.approx(500.0 * volume, rel=1e-9)
    assert scene.model.body_mass[scene.obj_body] == pytest.approx(500.0 * volume, rel=1e-9)
    if name == "cube_small":
        assert scene.mass == pytest.approx(500.0 * 0.04 ** 3, rel=1e-9)
    # the same solid's centre of mass and inertia (a cube's: m a^2 / 6 about every axis)
    m, v, com, inertia = mass_properties(pieces, 500.0)
    assert np.all(np.linalg.eigvalsh(inertia) > 0)
    if name == "cube_small":
        assert np.allclose(com, 0.0, atol=1e-12)
        assert np.allclose(np.diag(inertia), m * 0.04 ** 2 / 6, rtol=1e-6)
    if name == "cone":  # the centre of mass lies a quarter of the height above the base
        lo, hi = obj.bounds[0][2], obj.bounds[1][2]
        assert com[2] == pytest.approx(lo + (hi - lo) / 4, abs=2e-4)


def test_free_object_follows_f_equals_m_a(tmp_path):
    """Nobody holds the object: it moves as F = m a predicts, in the protocol's order, without turning
    (the force acts at the centre of mass; the cone's is off its bounding-box centre)."""
    obj = ObjectModel.builtin("cone")
    hand = _cage_hand(tmp_path, walls=())
    cfg = SimConfig(grasp_s=0.05, push_s=0.1)
    scene = get_scene(hand, obj, cfg)
    q = _identity_grasp(root=(0.0, 0.0, 0.5))  # the finger is far away
    for proto in ("dro", "strict"):
        fric, scale = cfg.for_protocol(proto)
        r = simulate(scene, q, q, q, fric, scale * scene.mass, cfg, record=True)
        h = cfg.timestep
        n0, n1 = int(round(cfg.grasp_s / h)), int(round(cfg.push_s / h))
        acc = np.concatenate([np.zeros((n0, 3))] + [np.tile(np.array(d, float) * scale, (n1, 1)) for d in PUSHES])
        # continuous-time prediction at the end of every step (semi-implicit Euler converges at O(h))
        t = h * np.arange(1, len(acc) + 1)
        v = np.cumsum(acc * h, axis=0)
        p_cont = np.zeros_like(v)
        for k in range(len(PUSHES)):  # piecewise-constant acceleration: exact double integral
            s = n0 + k * n1
            tau = np.clip(t - s * h, 0, n1 * h)
            p_cont += 0.5 * np.outer(tau ** 2, acc[s]) + np.outer(np.clip(t - (s + n1) * h, 0, None), acc[s] * n1 * h)
        pos = r["pos"][0, 1:] - r["pos"][0, 0]
        assert np.abs(pos - p_cont).max() < 0.02 * np.abs(p_cont).max() + 1e-6
        # velocity gained in each push: along the stated direction, magnitude scale * push_s
        ends = [n0 + k * n1 for k in range(len(PUSHES) + 1)]
        vel = np.diff(r["pos"][0], axis=0) / h
        for k, d in enumerate(PUSHES):
            dv = vel[ends[k + 1] - 1] - vel[ends[k] - 1]
            assert np.allclose(dv, np.array(d) * scale * cfg.push_s, atol=1e-6), (proto, k, dv)
        assert np.abs(pos[:n0]).max() < 1e-12  # nothing moves it before the pushes
        assert r["rot_max"][0] < 1e-6
        assert r["finite"][0]


def test_closed_cage_holds_open_cage_fails(tmp_path):
    obj = ObjectModel.builtin("cube_small")
    q = _identity_grasp()
    (tmp_path / "closed").mkdir()
    closed = evaluate(_cage_hand(tmp_path / "closed"), obj, q)
    assert closed.success_dro[0] and closed.success_strict[0] and closed.success[0]
    assert closed.displacement_m[0] < 0.002
    assert closed.penetration_m[0] == 0.0
    (tmp_path / "open").mkdir()
    opened = evaluate(_cage_hand(tmp_path / "open", walls=("nx", "py", "ny", "pz", "nz")), obj, q,
                      SimConfig(protocol="strict"))
    assert not opened.success_dro[0] and not opened.success_strict[0] and not opened.success[0]
    assert opened.displacement_m[0] > 0.1  # out of the cage through its open side


def test_penetration_at_the_grasp_pose(tmp_path):
    obj = ObjectModel.builtin("cube_small")
    hand = _cage_hand(tmp_path, walls=("px",), gap=0.0)
    scene = get_scene(hand, obj, SimConfig())
    from g4g_torch.sim.evaluate import penetration_depth

    q = _identity_grasp(3)
    q[1, 0] = 0.003  # the +x wall, touching the cube at 0, moves 3 mm away from it
    q[2, 0] = -0.004  # ... and 4 mm into it
    pen = penetration_depth(scene, q)
    assert pen[0] == pytest.approx(0.0, abs=1e-6)
    assert pen[1] == pytest.approx(0.0, abs=1e-6)
    assert pen[2] == pytest.approx(0.004, abs=2e-4)


def _pressing_hand(tmp_path):
    """A user hand whose hinge finger, limited by its joint's actuatorfrcrange (0.5 N m), swings onto
    the top of cube_small and pins it against a wall of the base under the cube."""
    (tmp_path / "press.xml").write_text(textwrap.dedent("""\
        <mujoco model="press">
          <worldbody>
            <body name="base">
              <geom name="floor" type="box" pos="0 0 -0.0215" size="0.03 0.03 0.001"/>
              <body name="finger" pos="-0.015 0 0.0305">
                <joint name="f1" type="hinge" axis="0 1 0" range="-1 1" actuatorfrcrange="-0.5 0.5"/>
                <geom name="finger_c" type="capsule" fromto="0 0 0 0.03 0 0" size="0.005"/>
              </body>
            </body>
          </worldbody>
        </mujoco>
        """))
    (tmp_path / "config.yaml").write_text(textwrap.dedent("""\
        name: press
        model: press.xml
        spheres: [{frame: finger, radius: 0.01}]
        contacts: [{frame: finger, radius: 0.01}]
        """))
    return load_hand_config(tmp_path / "config.yaml")


def test_simulated_pd_is_the_clamped_drive(barrett, tmp_path):
    """In the test itself (simulate): a free finger follows the PD's first-order response with the
    file's armature; a finger pressing on the object presses with its effort limit, no more."""
    cfg = SimConfig(grasp_s=0.4, push_s=0.1, directions=((1.0, 0.0, 0.0),))
    obj = ObjectModel.builtin("cube_small")
    scene = get_scene(barrett, obj, cfg)
    q = np.zeros((1, 7 + barrett.dof))
    q[0, 3] = 1.0
    q[0, 7:] = [-0.4, -1.0, -0.4, 0.4, -1.0, -0.4, -1.0, -0.4]
    q[0, :3] = (0.0, 0.0, 1.0)  # far from the object
    sq = q.copy()
    j = scene.joint_names.index("finger_1_med_joint")
    sq[0, 7 + j] -= 0.5
    r = simulate(scene, q, q, sq, 3.0, 0.0, cfg, record=True)
    a = int(np.flatnonzero(scene.act_joint == j)[0])
    h, tau = scene.model.opt.timestep, cfg.kv / cfg.kp
    for t in (0.05, 0.1, 0.2, 0.4):
        k = int(round(t / h))
        ideal = sq[0, 7 + j] + 0.5 * np.exp(-t / tau)
        assert r["act_q"][0, k, a] == pytest.approx(ideal, abs=0.01), t
    assert r["effort_ratio"][0] <= 1.0 + 1e-9  # free: the PD's own force, within the limit
    press = _pressing_hand(tmp_path)
    ps = get_scene(press, obj, cfg)
    assert ps.effort.tolist() == [0.5]  # the joint's actuatorfrcrange
    qp = _identity_grasp()
    sqp = qp.copy()
    sqp[0, 7] = 0.8  # well past the cube's top: blocked, the PD saturates
    r = simulate(ps, qp, qp, sqp, 3.0, 0.0, cfg, record=True)
    assert 0.99 < r["effort_ratio"][0] <= 1.05  # at its limit (impacts: a few per cent over)
    assert r["act_q"][0, -1, 0] < 0.6  # blocked by the cube, well short of its target


def test_effort_and_armature_come_from_the_hand_file():
    """The shipped hands carry D(R,O)'s effort limits as actuator forceranges and at most the
    public models' armature (Menagerie's ShadowHand 0.0002, none elsewhere); the scene uses them."""
    expect = {"barrett": {"*": 30.0}, "allegro": {"*": 10.0}, "leap": {"*": 0.95},
              "shadow": {"*": 2.0, "rh_WRJ2": 10.0, "rh_WRJ1": 30.0, "rh_THJ5": 5.0, "rh_THJ4": 3.0,
                         "rh_THJ1": 1.0}}
    for robot, table in expect.items():
        hand = load_hand_config(resolve_robot_config(robot))
        plain = mujoco.MjModel.from_xml_path(str(hand.model_path))  # what any MuJoCo user gets
        assert plain.actuator_forcelimited.all(), robot
        assert np.all(plain.dof_armature <= 0.0002 + 1e-12), robot
        scene = build_scene(hand, ObjectModel.builtin("cube_small"))
        for a, k in enumerate(scene.act_joint):
            name = scene.joint_names[k]
            assert scene.effort[a] == table.get(name, table["*"]), (robot, name)
        hand_dofs = scene.model.jnt_dofadr[[mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_JOINT, n)
                                            for n in scene.all_joint_names]]
        np.testing.assert_array_equal(np.sort(scene.model.dof_armature[hand_dofs]), np.sort(plain.dof_armature))


def test_effort_limits_match_the_dro_urdfs(reference_dir):
    """The files' limits are the efforts of D(R,O)'s URDFs (the 6 virtual joints aside)."""
    import re

    urdfs = {"barrett": "hands/barrett/dro/model.urdf", "allegro": "hands/allegro/urdf/dro_allegro_hand_left.urdf",
             "leap": "hands/leaphand/urdf/dro_leap_hand_right_extended.urdf",
             "shadow": "hands/shadowhand/urdf/dro_shadow_hand_right_extended.urdf"}
    for robot, rel in urdfs.items():
        path = reference_dir / rel
        if not path.is_file():
            pytest.skip(f"{rel} absent from the reference folder")
        text = path.read_text()
        eff = {m.group(1): float(re.search(r'effort="([^"]+)"', m.group(0)).group(1))
               for m in re.finditer(r'<joint name="([^"]+)" type="(?:revolute|continuous)".*?</joint>', text, re.S)
               if not m.group(1).startswith("virtual")}
        scene = build_scene(load_hand_config(resolve_robot_config(robot)), ObjectModel.builtin("cube_small"))
        if robot == "shadow":  # same joint names, with the rh_ prefix
            for a, k in enumerate(scene.act_joint):
                assert scene.effort[a] == eff[scene.joint_names[k].replace("rh_", "")], scene.joint_names[k]
        else:  # one limit for every joint
            assert set(eff.values()) == set(scene.effort.tolist()), robot


def test_hand_away_from_the_object_fails(barrett):
    """No hand-object contact after closing: the pushes carry the object off, under both protocols."""
    q = np.zeros((2, 7 + barrett.dof))
    q[:, 3] = 1.0
    q[:, 7:] = [barrett.init.joints.get(n, 0.0) for n in barrett.joint_names]
    q[0, :3] = (0.0, 0.0, 0.3)  # 30 cm away
    q[1, :3] = (0.25, 0.0, -0.109)  # beside the cube, fingers closing on air
    r = evaluate(barrett, ObjectModel.builtin("cube_small"), q, SimConfig(grasp_s=0.5))
    assert not r.success_dro.any() and not r.success_strict.any()
    assert np.all(r.details["dro_disp_dro"] > 0.02)


def test_controller_closes_towards_the_object(barrett):
    lo, hi = barrett.tree.lower, barrett.tree.upper
    q = np.zeros((2, 7 + barrett.dof))
    q[:, 3] = 1.0
    q[:, 7:] = [barrett.init.joints.get(n, 0.0) for n in barrett.joint_names]
    q[:, 2] = -0.109  # the palm (z = 0.079 in the base) 3 cm below the object's centre
    pre, sq = grasp_controls(barrett, q[:1], np.zeros(3))
    joints = barrett.joint_names
    for k, n in enumerate(joints):
        qk = q[0, 7 + k]
        if n in barrett.spread_joints:
            assert pre[0, 7 + k] == qk and sq[0, 7 + k] == qk
        elif "med" in n or "dist" in n:  # flexion is negative: these close towards the lower limit
            assert sq[0, 7 + k] == pytest.approx(qk + 0.15 * (lo[k] - qk))
            assert pre[0, 7 + k] == pytest.approx(qk + 0.25 * (hi[k] - qk))
    assert np.array_equal(pre[:, :7], q[:1, :7]) and np.array_equal(sq[:, :7], q[:1, :7])
    # an object behind the hand reverses the proximal flexion joints
    _, sq_behind = grasp_controls(barrett, q[:1], np.array([0.0, 0.0, -0.5]))
    med = [k for k, n in enumerate(joints) if "med" in n]
    assert all(sq_behind[0, 7 + k] > q[0, 7 + k] for k in med)


# ----------------------------------------------------------------------------- the command line


def _main(argv, capsys):
    from g4g_torch.cli.main import main

    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture(scope="module")
def grasp_file(tmp_path_factory):
    from g4g_torch.cli.main import main

    path = tmp_path_factory.mktemp("eval") / "F.npz"
    rc = main(["grasp", "--robot", "barrett", "--object", "cube_small", "--num", "2", "--method", "player1",
               "--certify-starts", "0", "--out", str(path)])
    assert rc == 0 and path.is_file()
    return path


def test_cli_eval_json(grasp_file):
    r = subprocess.run([sys.executable, "-m", "g4g_torch.cli", "eval", str(grasp_file), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)  # exactly one JSON document
    assert doc["n"] == 2 and doc["protocol"] == "dro"
    assert 0.0 <= doc["success_rate"] <= 1.0 and 0.0 <= doc["success_rate_strict"] <= 1.0
    assert len(doc["samples"]) == 2
    for s in doc["samples"]:
        assert isinstance(s["success"], bool)
        assert s["displacement_m"] is None or s["displacement_m"] >= 0
        assert s["penetration_m"] >= 0
    assert doc["success_rate"] == np.mean([s["success"] for s in doc["samples"]])
    assert doc["success_rate_strict"] == np.mean([s["success_strict"] for s in doc["samples"]])


def test_cli_eval_strict_text(grasp_file, capsys):
    rc, out, err = _main(["eval", str(grasp_file), "--protocol", "strict", "--force-scale", "1.0"], capsys)
    assert rc == 0, err
    assert "protocol strict (friction 0.3, 1 x mass" in out and "success_rate_strict" in out


def _one_line_error(rc, err, *needles):
    assert rc == 2
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], lines[0]


def test_cli_eval_errors(grasp_file, tmp_path, capsys):
    rc, _, err = _main(["eval", str(tmp_path / "missing.npz")], capsys)
    _one_line_error(rc, err, "missing.npz")
    np.savez(tmp_path / "other.npz", x=np.arange(3))
    rc, _, err = _main(["eval", str(tmp_path / "other.npz")], capsys)
    _one_line_error(rc, err, "other.npz", "format")
    rc, _, err = _main(["eval", str(grasp_file), "--protocol", "gentle"], capsys)
    _one_line_error(rc, err, "'gentle'")
    rc, _, err = _main(["eval", str(grasp_file), "--workers", "0"], capsys)
    _one_line_error(rc, err, "--workers")
    with np.load(grasp_file, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    bad = dict(data, robot=np.array("no_such_robot"), robot_config=np.array("nowhere/config.yaml"))
    np.savez(tmp_path / "norobot.npz", **bad)
    rc, _, err = _main(["eval", str(tmp_path / "norobot.npz")], capsys)
    _one_line_error(rc, err, "no_such_robot", "robot_config")
    noq = {k: v for k, v in data.items() if k != "qpos"}
    np.savez(tmp_path / "noq.npz", **noq)
    rc, _, err = _main(["eval", str(tmp_path / "noq.npz")], capsys)
    _one_line_error(rc, err, "noq.npz", "'qpos'")
    (tmp_path / "notes.txt").write_text("not grasps\n")
    rc, _, err = _main(["eval", str(tmp_path / "notes.txt")], capsys)
    _one_line_error(rc, err, "notes.txt: not a g4g_torch grasp file (neither an npz nor an hdf5 file)")
    assert "pickled" not in err
    rc, _, err = _main(["eval", str(tmp_path)], capsys)  # a folder without chunks
    _one_line_error(rc, err, "no chunk files")


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """A tiny g4g generate run: 2 objects x 2 grasps, one chunk each."""
    from g4g_torch.data.generate import GenerateConfig, generate

    out = tmp_path_factory.mktemp("gen") / "run"
    generate(GenerateConfig(robot="barrett", objects="cube_small,cylinder_can", grasps_per_object=2, batch_size=2,
                            method="player1", solver={"num_points": 32, "p1.W": 2, "al.inner_iters": 3}), out,
             progress=False)
    return out


def test_cli_eval_takes_a_generate_chunk_and_a_folder(generated, capsys):
    from g4g_torch.data.schema import chunk_files

    chunks = chunk_files(generated)
    rc, out, err = _main(["eval", str(chunks[1]), "--only", "--json"], capsys)
    assert rc == 0, err
    one = json.loads(out)
    assert one["n"] == 2 and one["object"] == "cylinder_can" and [s["grasp_index"] for s in one["samples"]] == [0, 1]
    rc, out, err = _main(["eval", str(generated), "--only", "--json"], capsys)
    assert rc == 0, err
    doc = json.loads(out)
    assert doc["n"] == 4 and doc["objects"] == ["cube_small", "cylinder_can"] and doc["object"] is None
    assert [f["file"] for f in doc["files"]] == [str(c) for c in chunks] and doc["mass_kg"] is None
    assert [s["file_index"] for s in doc["samples"]] == [0, 0, 1, 1]
    assert [s["success"] for s in doc["samples"][2:]] == [s["success"] for s in one["samples"]]  # same grasps
    assert doc["success_rate"] == np.mean([s["success"] for s in doc["samples"]])
    rc, out, err = _main(["eval", str(generated), "--only"], capsys)
    assert rc == 0 and "4 grasps in 2 files" in out and "2 objects" in out


def test_cli_eval_reads_the_old_formats(tmp_path, capsys):
    from pathlib import Path

    data = Path(__file__).resolve().parent / "data"
    for name in ("grasps_v1.npz", "training_v1_chunk.npz"):  # g4g grasp and g4g generate before grasps/2
        rc, out, err = _main(["eval", str(data / name), "--only", "--json"], capsys)
        assert rc == 0, err
        assert json.loads(out)["n"] == 2 and json.loads(out)["object"] == "cube_small"


def test_workers_give_the_same_result(tmp_path):
    obj = ObjectModel.builtin("cube_small")
    hand = _cage_hand(tmp_path, walls=("nx", "ny", "nz"))
    q = _identity_grasp(4)
    q[:, 0] = [0.0, 0.01, -0.002, 0.3]
    cfg = SimConfig(grasp_s=0.1, push_s=0.1)
    a = evaluate(hand, obj, q, cfg, workers=1)
    b = evaluate(hand, obj, q, cfg, workers=2)
    assert np.array_equal(a.success_dro, b.success_dro) and np.array_equal(a.success_strict, b.success_strict)
    assert np.allclose(a.displacement_m, b.displacement_m, atol=1e-9)
    assert set(PROTOCOLS) == {"dro", "strict"} and len(DIRECTIONS) == 6


#: CoACD settings that keep a test's decomposition to about a second
FAST_COACD = {"threshold": 0.3, "resolution": 400, "preprocess_resolution": 20, "mcts_nodes": 8,
              "mcts_iterations": 20, "mcts_max_depth": 2}


def _small_torus(folder):
    import trimesh

    folder.mkdir()
    trimesh.creation.torus(major_radius=0.04, minor_radius=0.012, major_sections=16,
                           minor_sections=8).export(folder / "ring.stl")
    return ObjectModel.from_file(folder / "ring.stl")


def test_collision_pieces_sources(tmp_path):
    """Built-ins carry their pieces; pieces beside a mesh are used; a convex mesh is its hull."""
    mug = ObjectModel.builtin("mug")
    pieces, src = collision_pieces(mug)
    assert src == "pieces" and len(pieces) == len(mug.convex_pieces) == 4
    beside = tmp_path / "beside"
    beside.mkdir()
    ObjectModel.builtin("torus").mesh.export(beside / "torus.stl")
    decomposition = ObjectModel.builtin("torus").convex_pieces
    import trimesh

    trimesh.Scene(decomposition).export(beside / "coacd_allinone.obj")
    torus2 = ObjectModel.from_file(beside / "torus.stl")
    pieces, src = collision_pieces(torus2)
    assert src == "pieces" and len(pieces) == len(decomposition)
    hand = _cage_hand(tmp_path, walls=())
    scene = build_scene(hand, torus2)
    assert len(scene.obj_geoms) == len(decomposition)
    pieces, src = collision_pieces(torus2, "hull")
    assert src == "hull" and len(pieces) == 1
    with pytest.raises(Exception, match="'bogus'"):
        collision_pieces(torus2, "bogus")


def test_a_concave_user_mesh_is_decomposed_once(tmp_path, monkeypatch, caplog):
    """A user mesh without a decomposition: CoACD pieces (several), cached outside its folder and
    read back without CoACD; ``collision="hull"`` gives the hull alone."""
    import logging

    import coacd

    monkeypatch.setenv("G4G_CACHE_DIR", str(tmp_path / "cache"))
    ring = _small_torus(tmp_path / "user")
    with caplog.at_level(logging.INFO, logger="g4g_torch"):
        pieces, src = collision_pieces(ring, coacd=FAST_COACD)
    assert src == "coacd" and len(pieces) > 1
    assert "decomposing" in caplog.text and "CoACD" in caplog.text and "cached in" in caplog.text
    cached = list((tmp_path / "cache" / "coacd").glob("*.npz"))
    assert len(cached) == 1 and sorted(p.name for p in (tmp_path / "user").iterdir()) == ["ring.stl"]

    def no_coacd(*a, **k):
        raise AssertionError("CoACD called again: the cache was not read")

    monkeypatch.setattr(coacd, "run_coacd", no_coacd)
    again, src2 = collision_pieces(ObjectModel.from_file(tmp_path / "user" / "ring.stl"), coacd=FAST_COACD)
    assert src2 == "coacd" and len(again) == len(pieces)
    for a, b in zip(pieces, again):
        np.testing.assert_array_equal(a.vertices, b.vertices)
    hull, src3 = collision_pieces(ring, "hull")
    assert src3 == "hull" and len(hull) == 1
    # the scene collides through the pieces and takes its mass from them
    cfg = SimConfig(collision="decomposition", coacd=FAST_COACD)
    scene = get_scene(_cage_hand(tmp_path, walls=()), ring, cfg)
    assert scene.pieces_source == "coacd" and len(scene.obj_geoms) == len(pieces)
    assert scene.mass == pytest.approx(500.0 * sum(abs(float(p.volume)) for p in pieces), rel=1e-9)
    hull_scene = get_scene(_cage_hand(tmp_path, walls=()), ring, SimConfig(collision="hull"))
    assert hull_scene.pieces_source == "hull" and len(hull_scene.obj_geoms) == 1
    assert hull_scene.mass > scene.mass  # the hull fills the hole


def test_cmap_object_scene(reference_dir, tmp_path):
    """A CMapDataset mesh with its shipped CoACD pieces: one geom per piece, mass = 500 x volume."""
    mesh = reference_dir / "objects" / "cmap" / "contactdb" / "apple" / "apple.stl"
    if not mesh.is_file():
        pytest.skip(f"{mesh.name} absent from the reference folder")
    obj = ObjectModel.from_file(mesh)
    scene = build_scene(_cage_hand(tmp_path, walls=()), obj)
    assert scene.pieces_source == "pieces" and len(scene.obj_geoms) == len(obj.convex_pieces) > 1
    volume = sum(abs(float(p.volume)) for p in obj.convex_pieces)
    assert scene.model.body_mass[scene.obj_body] == pytest.approx(500.0 * volume, rel=1e-9)


def test_object_pose_is_undone_on_loading(generated, tmp_path):
    """A file whose grasps are in a frame where the object sits at pose T: load_eval_inputs gives them
    back in the object's frame (the wxyz conversions of g4g_torch.util.se3)."""
    from scipy.spatial.transform import Rotation

    from g4g_torch.data.schema import chunk_files, read_grasps, write_grasp_file
    from g4g_torch.data.evaluate import load_eval_inputs

    d = read_grasps(chunk_files(generated)[0])
    q = d["qpos"]
    Ro, to = Rotation.from_euler("xyz", [0.3, -0.5, 1.0]).as_matrix(), np.array([0.1, -0.2, 0.05])
    world = q.copy()
    world[:, :3] = q[:, :3] @ Ro.T + to
    world[:, 3:7] = Rotation.from_matrix(Ro @ Rotation.from_quat(q[:, [4, 5, 6, 3]]).as_matrix()).as_quat()[:, [3, 0, 1, 2]]
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = Ro, to
    write_grasp_file(tmp_path / "posed.npz", dict(d, qpos=world, object_pose=pose))
    _, _, _, back = load_eval_inputs(tmp_path / "posed.npz")
    np.testing.assert_allclose(back[:, :3], q[:, :3], atol=1e-12)
    unit = q[:, 3:7] / np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    np.testing.assert_allclose(np.abs(np.sum(back[:, 3:7] * unit, axis=1)), 1.0, atol=1e-12)  # q and -q: one rotation
    assert np.array_equal(back[:, 7:], q[:, 7:])


def test_a_base_below_a_floating_chain_is_hoisted():
    """A floating base written into the file (joints above the hand's base, as in DRO's "extended"
    URDFs) is collapsed onto the base: the top body carries the base pose, with no joint left above."""
    from g4g_torch.sim.scene import hoist_base

    xml = """<mujoco><worldbody>
      <body name="vx" pos="0.3 0 0"><joint name="x" type="slide" axis="1 0 0"/><geom size="0.01"/>
        <body name="vr" euler="0 0 90"><joint name="r" axis="0 0 1"/>
          <body name="base" pos="0 0.2 0" euler="90 0 0"><geom name="palm" size="0.02"/>
            <body name="f" pos="0 0 0.05"><joint name="j"/><geom size="0.01"/></body>
          </body></body></body></worldbody></mujoco>"""
    spec = mujoco.MjSpec.from_string(xml)
    top = hoist_base(spec, "base", "model.xml")
    assert top.name == "vx"
    top.mocap = True
    m = spec.compile()
    d = mujoco.MjData(m)
    d.mocap_pos[0] = [0.1, 0.2, 0.3]
    d.mocap_quat[0] = [0, 1, 0, 0]
    mujoco.mj_kinematics(m, d)
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "base")
    np.testing.assert_allclose(d.xpos[b], [0.1, 0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(np.abs(d.xquat[b]), [0, 1, 0, 0], atol=1e-12)
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(m.njnt)] == ["j"]
    assert m.ngeom == 2  # the chain's geom is gone; the hand's stay
    with pytest.raises(Exception, match="base body 'nope' not found"):
        hoist_base(mujoco.MjSpec.from_string(xml), "nope", "model.xml")
