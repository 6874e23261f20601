"""`g4g robots fit`: a config from a model file alone, and the loader's errors that say what to do."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from g4g_torch.hand.config import ConfigError, load_hand_config
from g4g_torch.hand.kinematics import ModelError, build_kinematic_tree, load_mj_model

DATA = Path(__file__).parent / "data"

#: a small three-finger gripper, the worked example of docs/hands.md (kept in step with it)
GRIPPER = """<mujoco model="gripper3">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <joint axis="0 -1 0" range="0 1.5" damping="0.1"/>
    <geom type="capsule" size="0.008" density="1000"/>
    <position kp="5" forcerange="-2 2"/>
  </default>
  <worldbody>
    <body name="palm">
      <geom name="palm_c" type="box" size="0.04 0.04 0.01"/>
      <body name="f1_prox" pos="0.03 0 0.01">
        <joint name="f1_j1"/>
        <geom fromto="0 0 0 0 0 0.04"/>
        <body name="f1_dist" pos="0 0 0.04">
          <joint name="f1_j2"/>
          <geom fromto="0 0 0 0 0 0.03"/>
        </body>
      </body>
      <body name="f2_prox" pos="-0.03 0.02 0.01" euler="0 0 3.14159">
        <joint name="f2_j1"/>
        <geom fromto="0 0 0 0 0 0.04"/>
        <body name="f2_dist" pos="0 0 0.04">
          <joint name="f2_j2"/>
          <geom fromto="0 0 0 0 0 0.03"/>
        </body>
      </body>
      <body name="f3_prox" pos="-0.03 -0.02 0.01" euler="0 0 3.14159">
        <joint name="f3_j1"/>
        <geom fromto="0 0 0 0 0 0.04"/>
        <body name="f3_dist" pos="0 0 0.04">
          <joint name="f3_j2"/>
          <geom fromto="0 0 0 0 0 0.03"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position joint="f1_j1"/><position joint="f1_j2"/><position joint="f2_j1"/>
    <position joint="f2_j2"/><position joint="f3_j1"/><position joint="f3_j2"/>
  </actuator>
</mujoco>
"""


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.fixture
def gripper(tmp_path):
    return write(tmp_path / "gripper3.xml", GRIPPER)


def _capsule_sdf(P, p0, p1, r):
    u = p1 - p0
    t = np.clip((P - p0) @ u / max(float(u @ u), 1e-12), 0.0, 1.0)
    return np.linalg.norm(P - (p0 + t[:, None] * u), axis=1) - r


def _inside_any(P, prims):
    return np.any([np.linalg.norm(P - s.f0, axis=1) + np.linalg.norm(P - s.f1, axis=1) <= 2 * s.A + 1e-12
                   for s in prims], axis=0)


@pytest.mark.parametrize("length,r", [(0.0, 0.01), (0.012, 0.011), (0.0395, 0.0105), (0.0722, 0.0204)])
def test_capsule_prims_cover_the_capsule_and_stand_at_most_the_margin_outside(length, r):
    from g4g_torch.hand.fit import ROUND_MARGIN, _capsule_prims, _spheroid_surface

    rng = np.random.default_rng(0)
    p0, p1 = np.zeros(3), np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9]) * length
    prims = _capsule_prims(p0, p1, r)
    d = rng.normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    surf = p0 + rng.uniform(0, 1, (4000, 1)) * (p1 - p0) + r * d  # points on or inside the capsule
    surf = surf[_capsule_sdf(surf, p0, p1, r) > -1e-4]  # those on its surface
    assert len(surf) > 200 and _inside_any(surf * (1 - 1e-9), prims).all()
    for sp in prims:
        assert _capsule_sdf(_spheroid_surface(sp), p0, p1, r).max() <= ROUND_MARGIN + 1e-9


def test_box_prims_reach_the_faces_within_the_margin():
    from g4g_torch.hand.fit import ROUND_MARGIN, _box_prims

    half = np.array([0.031, 0.011, 0.045])  # ShadowHand's palm box
    prims = _box_prims(np.zeros(3), np.eye(3), half)
    g = np.stack(np.meshgrid(*[np.linspace(-1, 1, 9)] * 3, indexing="ij"), -1).reshape(-1, 3) * half
    on_face = g[np.isclose(np.abs(g / half), 1).any(axis=1)]
    assert _inside_any(on_face * (1 - 1e-6), prims).all()  # every face point is covered
    centre = np.array([0, 0, 0]) + np.array([0, half[1] + ROUND_MARGIN + 1e-4, 0])
    assert not _inside_any(centre[None], prims).any()  # the broad faces: at most the margin outside


def test_fit_gripper_writes_a_loadable_commented_config(gripper, tmp_path):
    from g4g_torch.hand.checks import contact_accuracy, coverage
    from g4g_torch.hand.fit import CONTACT_REACH, fit_hand
    from g4g_torch.hand.model import HandModel

    out = tmp_path / "cfg" / "config.yaml"
    res = fit_hand(gripper, out)
    text = out.read_text()
    assert text.startswith("# Point set fitted by")
    cfg = load_hand_config(out)  # loads with the ordinary loader
    assert cfg.dof == 6
    assert sorted(res.fingertips) == ["f1_dist", "f2_dist", "f3_dist"]
    assert res.palm == "palm"
    assert cfg.palm.approach == "z"  # the fingers curl over +z
    assert cfg.palm.axes[2] == "z"
    assert set(cfg.init.joints) == {f"f{i}_j{k}" for i in (1, 2, 3) for k in (1, 2)}
    assert all(0 < v < 1.5 for v in cfg.init.joints.values())
    assert len(cfg.contacts) == 4  # three pads and the palm
    assert not res.warnings  # actuators with force limits: nothing to warn about
    hand = HandModel(cfg)
    cov = coverage(hand, n=3000)
    assert cov["coverage"] >= 0.99 and cov["max_gap_m"] <= 0.003
    for row in contact_accuracy(hand)["per_contact"]:
        assert row["inside"] and 0 < row["reach_m"] <= CONTACT_REACH + 0.0001, row
    # the pads face inwards: -x in every finger's frame (finger 1 at +x, fingers 2 and 3 turned)
    for c in cfg.contacts[:3]:
        assert c.offset[0] < -0.001 and abs(c.offset[1]) < 0.002, c
    assert any("g4g robots check" in c for c in res.checklist)


def test_fit_cli_shows_progress_and_checklist(gripper, tmp_path):
    out = tmp_path / "config.yaml"
    r = subprocess.run([sys.executable, "-m", "g4g_torch.cli", "robots", "fit", str(gripper), "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout and "check:" in r.stdout and "fingertips" in r.stdout
    assert out.is_file()


def test_no_actuators_is_warned(tmp_path):
    from g4g_torch.hand.fit import fit_hand

    xml = GRIPPER.split("<actuator>")[0] + "</mujoco>\n"
    res = fit_hand(write(tmp_path / "g.xml", xml), tmp_path / "config.yaml")
    assert any("no actuators" in w for w in res.warnings), res.warnings


def test_base_with_a_joint_names_it_and_suggests_the_parent(tmp_path):
    xml = GRIPPER.replace('<body name="palm">', '<body name="arm"><geom type="sphere" size="0.01"/>'
                          '<body name="palm"><joint name="wrist" axis="1 0 0" range="-1 1"/>') \
                 .replace("  </worldbody>", "  </body></worldbody>")
    m = load_mj_model(write(tmp_path / "g.xml", xml))
    with pytest.raises(ModelError) as ei:
        build_kinematic_tree(m, "palm", source="g.xml")
    msg = str(ei.value)
    assert "'palm'" in msg and "'wrist'" in msg and "base: arm" in msg
    # via the config loader the loader's message is kept (it used to say "no such body")
    cfgp = write(tmp_path / "config.yaml", yaml.safe_dump({
        "name": "g", "model": "g.xml", "base": "palm", "spheres": [{"frame": "palm", "radius": 0.01}],
        "contacts": [{"frame": "palm", "radius": 0.01}]}))
    with pytest.raises(ConfigError) as ei:
        load_hand_config(cfgp)
    assert "wrist" in str(ei.value) and "no such body" not in str(ei.value)
    # a first body with a hinge and no parent: suggest a fixed mount
    xml2 = GRIPPER.replace('<body name="palm">', '<body name="palm"><joint name="wrist" axis="1 0 0" range="-1 1"/>')
    m2 = load_mj_model(write(tmp_path / "g2.xml", xml2))
    with pytest.raises(ModelError, match="mount"):
        build_kinematic_tree(m2, None, source="g2.xml")


def test_unknown_base_gives_the_closest_names(tmp_path, gripper):
    cfgp = write(tmp_path / "config.yaml", yaml.safe_dump({
        "name": "g", "model": gripper.name, "base": "plam", "spheres": [{"frame": "palm", "radius": 0.01}],
        "contacts": [{"frame": "palm", "radius": 0.01}]}))
    with pytest.raises(ConfigError, match="closest: palm"):
        load_hand_config(cfgp)


def test_unknown_frame_and_joint_give_the_closest_names(tmp_path, gripper):
    doc = {"name": "g", "model": gripper.name, "spheres": [{"frame": "f1_dsit", "radius": 0.01}],
           "contacts": [{"frame": "palm", "radius": 0.01}]}
    with pytest.raises(ConfigError, match="closest: f1_dist"):
        load_hand_config(write(tmp_path / "config.yaml", yaml.safe_dump(doc)))
    doc["spheres"][0]["frame"] = "f1_dist"
    doc["init"] = {"joints": {"f1_jj1": 0.1}}
    with pytest.raises(ConfigError, match="closest: f1_j1"):
        load_hand_config(write(tmp_path / "config.yaml", yaml.safe_dump(doc)))


def test_include_fragment_is_named_and_a_wrapper_shown(tmp_path):
    frag = write(tmp_path / "hand_body.xml", "<mujocoinclude><body name='palm'><geom size='0.01'/></body>"
                 "</mujocoinclude>")
    with pytest.raises(ModelError) as ei:
        load_mj_model(frag)
    msg = str(ei.value)
    assert "include fragment" in msg and "<include file=\"hand_body.xml\"/>" in msg
    # a fragment that relies on another file's default classes
    frag2 = write(tmp_path / "frag2.xml", "<mujoco><worldbody><body name='palm' childclass='hand'>"
                  "<geom size='0.01'/></body></worldbody></mujoco>")
    with pytest.raises(ModelError, match="wrap it"):
        load_mj_model(frag2)
    # an empty world
    empty = write(tmp_path / "empty.xml", "<mujoco><worldbody/></mujoco>")
    with pytest.raises(ModelError, match="no body below the world"):
        build_kinematic_tree(load_mj_model(empty), None, source="empty.xml")


def test_mjcf_joint_equality_is_a_mimic_joint(tmp_path):
    xml = GRIPPER.replace("<actuator>", '<equality><joint joint1="f1_j2" joint2="f1_j1" polycoef="0 0.5 0 0 0"/>'
                          "</equality><actuator>")
    tree = build_kinematic_tree(load_mj_model(write(tmp_path / "g.xml", xml)), None)
    assert "f1_j2" not in tree.actuated and len(tree.actuated) == 5
    k = tree.joint_names.index("f1_j2")
    assert tree.mimic_matrix[k, tree.actuated.index("f1_j1")] == pytest.approx(0.5)


def test_fixed_tendon_with_an_equality_is_a_mimic_joint(tmp_path):
    xml = GRIPPER.replace("<actuator>", '<tendon><fixed name="f1_couple"><joint joint="f1_j1" coef="1"/>'
                          '<joint joint="f1_j2" coef="-1"/></fixed></tendon>'
                          '<equality><tendon tendon1="f1_couple"/></equality><actuator>')
    tree = build_kinematic_tree(load_mj_model(write(tmp_path / "g.xml", xml)), None)
    assert "f1_j2" not in tree.actuated
    k = tree.joint_names.index("f1_j2")
    assert tree.mimic_matrix[k, tree.actuated.index("f1_j1")] == pytest.approx(1.0)  # q2 = q1
    assert not tree.warnings


def test_actuated_fixed_tendon_is_warned(tmp_path):
    from g4g_torch.hand.fit import model_warnings

    xml = GRIPPER.replace("<actuator>", '<tendon><fixed name="f1_sum"><joint joint="f1_j1" coef="1"/>'
                          '<joint joint="f1_j2" coef="1"/></fixed></tendon><actuator>'
                          '<position tendon="f1_sum" ctrlrange="0 3"/>')
    m = load_mj_model(write(tmp_path / "g.xml", xml))
    tree = build_kinematic_tree(m, None)
    assert len(tree.actuated) == 6  # a tendon coupling under actuation is not rigid: still 6 DoF ...
    w = " ".join(tree.warnings)
    assert "f1_sum" in w and "f1_j1" in w and "<equality>" in w  # ... but it is said, with the fix
    assert any("f1_sum" in x for x in model_warnings(m, tree, tmp_path / "g.xml"))


def test_urdf_mimic_joint_is_honoured():
    tree = build_kinematic_tree(load_mj_model(DATA / "mimic_arm.urdf"), None)
    assert "right_joint" not in tree.actuated and "right_joint" in tree.joint_names


def test_check_reports_the_worst_links_with_what_to_add(gripper, tmp_path):
    from g4g_torch.hand.checks import robot_check
    from g4g_torch.hand.model import HandModel

    # a poorly covered hand: only the palm and one finger
    cfgp = write(tmp_path / "config.yaml", yaml.safe_dump({
        "name": "g", "model": gripper.name, "spheres": [{"frame": "palm", "radius": 0.02}],
        "ellipsoids": [{"frames": ["f1_prox", "f1_dist"], "radius": 0.01}],
        "contacts": [{"frame": "palm", "radius": 0.01}]}))
    res = robot_check(HandModel(cfgp), fk_samples=20, coverage_samples=2000)
    assert not res["ok"]
    worst = res["links"][0]
    assert worst["coverage"] < 0.5 and worst["suggest"] is not None
    assert "worst links" in " ".join(res["failures"])
    assert any(r["link"] == "palm" for r in res["links"])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["barrett", "allegro", "shadow", "leap"])
def test_fitted_shipped_hands_cover_and_touch_as_well_as_the_shipped_configs(name, tmp_path):
    from g4g_torch.hand.checks import contact_accuracy, coverage
    from g4g_torch.hand.fit import fit_hand
    from g4g_torch.hand.model import HandModel
    from g4g_torch.hand.registry import robots_dir

    fit_hand(robots_dir() / name / f"{name}.xml", tmp_path / "config.yaml", name=name)
    fitted, shipped = HandModel(tmp_path / "config.yaml"), HandModel(name)
    cf, cs = coverage(fitted, n=4000), coverage(shipped, n=4000)
    assert cf["coverage"] >= cs["coverage"] - 1e-3, (cf, cs)
    assert cf["max_gap_m"] <= max(cs["max_gap_m"], 0.005)
    af, as_ = contact_accuracy(fitted), contact_accuracy(shipped)
    assert af["max_reach_m"] <= as_["max_reach_m"] + 1e-4, (af, as_)
    assert af["max_reach_m"] <= 0.002, af  # the fitted contacts touch within 2 mm
    assert all(r["inside"] for r in af["per_contact"])
    # every contact, the palm touch point included, reaches beyond the fitted point set itself
    from g4g_torch.hand.checks import contact_windows

    assert min(contact_windows(fitted)) > 0.0005, contact_windows(fitted)

    # what the simulated test holds, the thumb's start and the palm point, against the shipped
    # configs: D(R,O)'s held joints (it squeezes ShadowHand's knuckle abduction, which the fitter
    # holds, as it does every other hand's), the official code's opposed thumb, and the official
    # code's centring of the hand on its contacts (the shipped ShadowHand config departs from it)
    import numpy as np
    import torch

    fc, sc = fitted.config, shipped.config
    if name == "shadow":
        assert set(sc.spread_joints) <= set(fc.spread_joints)
        assert {"rh_FFJ4", "rh_MFJ4", "rh_RFJ4", "rh_LFJ4"} <= set(fc.spread_joints)
    else:
        assert set(fc.spread_joints) == set(sc.spread_joints), (fc.spread_joints, sc.spread_joints)
    thumb = {"allegro": "thj0", "leap": "th_cmc", "shadow": "rh_THJ4"}.get(name)
    if thumb is not None:
        assert abs(fc.init.joints[thumb] - sc.init.joints[thumb]) < 0.3, (thumb, fc.init.joints[thumb])
    if name != "shadow":
        gaps = []
        for hm in (fitted, shipped):
            R, p = hm.palm_pose()
            a = R[0] @ torch.as_tensor(hm.config.palm.approach_vector(), dtype=R.dtype)
            gaps.append((p[0].numpy(), a.numpy()))
        d = gaps[0][0] - gaps[1][0]
        a = gaps[1][1]
        assert np.linalg.norm(d - (d @ a) * a) < 0.012, d  # across the palm face


def _reference_models():
    from g4g_torch.hand.registry import reference_dir

    root = reference_dir()
    if root is None or not (root / "hands").is_dir():
        return []
    out = []
    for p in sorted((root / "hands").rglob("*")):
        if p.suffix.lower() == ".urdf" or (p.suffix.lower() == ".xml" and not p.name.startswith(("scene", "keyframes"))):
            out.append(p.relative_to(root))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("rel", _reference_models() or [None], ids=lambda r: str(r))
def test_reference_model_fit_check_grasp_end_to_end(rel, tmp_path, capsys):
    """fit -> check -> 2 grasps -> eval on every reference model, through the CLI's entry point
    (in this process: four interpreter start-ups per model would double the test's time)."""
    import json

    from g4g_torch.cli.main import main
    from g4g_torch.hand.registry import reference_dir

    if rel is None:
        pytest.skip("reference models absent: set $G4G_REFERENCE_DIR or put shared/ beside the checkout")
    model = reference_dir() / rel
    cfg = tmp_path / "config.yaml"

    def g4g(*argv, ok=(0,)):
        capsys.readouterr()
        rc = main([str(a) for a in argv])
        out = capsys.readouterr()
        assert rc in ok, (argv[0], rc, out.err[-3000:])
        return out.out

    g4g("robots", "fit", model, "--out", cfg, "--no-progress")
    res = json.loads(g4g("robots", "check", cfg, "--fk-samples", "50", "--coverage-samples", "3000",
                         "--no-progress", "--json", ok=(0, 1)))
    assert res["fk_max_error_m"] < 1e-5
    assert res["coverage"] >= 0.95, res["links"][:3]
    g4g("grasp", "--robot", cfg, "--object", "sphere", "--method", "player1", "--num", "2",
        "--certify-starts", "0", "--out", tmp_path / "grasps.npz")
    assert (tmp_path / "grasps.npz").is_file()
    res = json.loads(g4g("eval", tmp_path / "grasps.npz", "--only", "--json"))
    assert res["n"] == 2 and len(res["samples"]) == 2
    # the picture of a model whose base hangs below other links (a floating base in the file)
    g4g("viz", tmp_path / "grasps.npz", "--index", "0", "--out", tmp_path / "grasp.png")
    assert (tmp_path / "grasp.png").stat().st_size > 10_000


def test_union_surface_distance_ignores_faces_inside_other_geoms():
    import trimesh

    from g4g_torch.hand.geometry import union_surface_distance

    a = trimesh.creation.box(extents=[0.04, 0.04, 0.04])  # |x|, |y|, |z| <= 0.02
    b = trimesh.creation.box(extents=[0.04, 0.04, 0.04])
    b.apply_translation([0.03, 0, 0])  # overlaps a for 0.01 <= x <= 0.02
    # 1 mm from a's face at x = 0.02, which lies inside b: no surface of the union. The answer is
    # the depth in b (9 mm), a lower bound of the union's surface distance (10 mm, the z face)
    d, inside = union_surface_distance([a, b], [0.019, 0.0, 0.01])
    assert inside and d == pytest.approx(0.009, abs=1e-9)
    d, inside = union_surface_distance([a, b], [0.0, 0.0, 0.025])  # 5 mm above both
    assert not inside and d == pytest.approx(0.005, abs=1e-9)
    assert union_surface_distance([], [0, 0, 0]) == (float("inf"), False)


def test_robots_check_warns_of_a_contact_buried_in_the_point_set(tmp_path):
    """A contact whose sphere lies inside the hand's own primitives: J can never be 0."""
    import yaml

    from g4g_torch.hand.checks import contact_windows, robot_check
    from g4g_torch.hand.model import HandModel
    from g4g_torch.hand.registry import robots_dir

    src = robots_dir() / "barrett" / "config.yaml"
    cfg = yaml.safe_load(src.read_text())
    cfg["model"] = str(robots_dir() / "barrett" / cfg["model"])
    ok = HandModel("barrett")
    assert min(contact_windows(ok)) > 0.0005  # the shipped contacts reach beyond the point set
    # the palm touch point sunk 10 mm deeper: its sphere is then inside the palm's primitives
    cfg["contacts"][-1]["offset"] = [0.0, 0.0, float(cfg["contacts"][-1]["offset"][2]) - 0.010]
    p = tmp_path / "config.yaml"
    p.write_text(yaml.safe_dump(cfg))
    hand = HandModel(p)
    assert contact_windows(hand)[-1] < 0
    res = robot_check(hand, fk_samples=10, coverage_samples=500)
    assert any("inside the point set's own spheres and ellipsoids" in w and "base_link" in w for w in res["warnings"])
    assert not any("inside the point set's own" in f for f in res["failures"])
    assert not robot_check(ok, fk_samples=10, coverage_samples=500)["warnings"]
