"""HandModel: shapes, batching, gradients, device/dtype, base pose, self-collision pairs."""
from pathlib import Path

import numpy as np
import pytest
import torch

from g4g_torch.hand.model import HandModel
from g4g_torch.hand.registry import list_robots

HERE = Path(__file__).parent
EXPECTED_DOF = {"barrett": 8, "allegro": 16, "shadow": 24, "leap": 16}


def toy(dtype=torch.float64, **kw):
    return HandModel.from_config(HERE / "data" / "mimic_arm.yaml", dtype=dtype, **kw)


def random_state(hand, B, seed=0):
    g = torch.Generator().manual_seed(seed)
    dt = hand.dtype
    trans = torch.randn(B, 3, generator=g, dtype=dt) * 0.1
    quat = torch.randn(B, 4, generator=g, dtype=dt)
    u = torch.rand(B, hand.dof, generator=g, dtype=dt)
    q = hand.lower + (hand.upper - hand.lower) * u
    return trans, quat, q


def test_shipped_robots_exist():
    assert set(EXPECTED_DOF) <= set(list_robots())


@pytest.mark.parametrize("name", sorted(EXPECTED_DOF))
def test_every_shipped_robot_builds(name):
    hand = HandModel.from_name(name)
    assert hand.dof == EXPECTED_DOF[name]
    assert len(hand.joint_names) == len(set(hand.joint_names)) == hand.dof
    trans, quat, q = random_state(hand, 5)
    ps = hand(trans.float(), quat.float(), q.float())
    assert ps.spheres.shape == (5, hand.K, 3)
    assert ps.foci.shape == (5, hand.L, 2, 3)
    assert ps.contacts.shape == (5, hand.Kc, 3)
    assert hand.Kc > 0 and hand.K + hand.L > 0
    assert torch.isfinite(ps.spheres).all() and torch.isfinite(ps.contacts).all()
    assert (hand.lower < hand.upper).all()
    assert ((hand.q_init >= hand.lower) & (hand.q_init <= hand.upper)).all()
    # joint order is the model file's order
    import mujoco

    m = hand.config.mj_model
    file_order = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    assert hand.joint_names == [j for j in file_order if j in hand.joint_names]
    assert hand.config.palm is not None


def test_batched_equals_loop_of_singles():
    hand = toy()
    trans, quat, q = random_state(hand, 7)
    ps = hand(trans, quat, q)
    for i in range(7):
        one = hand(trans[i:i + 1], quat[i:i + 1], q[i:i + 1])
        assert torch.allclose(one.spheres[0], ps.spheres[i], atol=1e-14)
        assert torch.allclose(one.foci[0], ps.foci[i], atol=1e-14)
        assert torch.allclose(one.contacts[0], ps.contacts[i], atol=1e-14)


@pytest.mark.parametrize("fk,analytical", [("fused", True), ("pk", False), ("pk", True)])
def test_gradcheck_forward(fk, analytical):
    hand = toy(analytical_grad=analytical, fk=fk)
    trans, quat, q = random_state(hand, 3, seed=1)

    def f(t, r, qq):
        ps = hand(t, r, qq)
        return ps.spheres, ps.foci, ps.contacts

    inputs = tuple(x.clone().requires_grad_(True) for x in (trans, quat, q))
    assert torch.autograd.gradcheck(f, inputs, eps=1e-6, atol=1e-6)


def test_gradcheck_shipped_hand_joint_angles():
    hand = HandModel.from_name("barrett", dtype=torch.float64)
    trans, quat, q = random_state(hand, 2, seed=2)
    qq = q.clone().requires_grad_(True)
    assert torch.autograd.gradcheck(lambda x: hand(trans, quat, x).contacts, (qq,), eps=1e-6, atol=1e-6)


def test_base_pose_is_applied():
    hand = toy()
    _, _, q = random_state(hand, 2)
    eye = torch.eye(3, dtype=torch.float64).expand(2, 3, 3)
    zero = torch.zeros(2, 3, dtype=torch.float64)
    ps0 = hand(zero, eye, q)
    t = torch.tensor([[0.1, -0.2, 0.3]], dtype=torch.float64).expand(2, 3)
    ang = 0.7
    Rz = torch.tensor([[np.cos(ang), -np.sin(ang), 0], [np.sin(ang), np.cos(ang), 0], [0, 0, 1]],
                      dtype=torch.float64).expand(2, 3, 3)
    ps1 = hand(t, Rz, q)
    assert torch.allclose(ps1.spheres, ps0.spheres @ Rz[0].T + t[0], atol=1e-12)
    quat = torch.tensor([[np.cos(ang / 2), 0, 0, np.sin(ang / 2)]], dtype=torch.float64).expand(2, 4)
    ps2 = hand(t, quat, q)
    assert torch.allclose(ps2.contacts, ps1.contacts, atol=1e-12)


def test_dtype_and_to():
    hand = toy(dtype=torch.float32)
    assert hand.dtype == torch.float32 and hand.sphere_radii.dtype == torch.float32
    hand = hand.to(torch.float64)
    assert hand.dtype == torch.float64 and hand.chain.dtype == torch.float64
    trans, quat, q = random_state(hand, 2)
    assert hand(trans, quat, q).spheres.dtype == torch.float64
    hand = hand.to("cpu")
    assert hand.device.type == "cpu"


def test_bad_shapes_are_reported():
    hand = toy()
    trans, quat, q = random_state(hand, 2)
    with pytest.raises(ValueError, match=r"\(B, 2\)"):
        hand(trans, quat, q[:, :1])
    with pytest.raises(ValueError, match="rotation"):
        hand(trans, quat[:, :3], q)
    with pytest.raises(ValueError, match=r"trans must be a torch.float64 tensor.*got torch.float32"):
        hand(trans.float(), quat, q)
    with pytest.raises(ValueError, match=r"q must be a torch.float64 tensor.*got ndarray"):
        hand(trans, quat, q.numpy())


def test_self_collision_pairs_skip_adjacent_primitives():
    hand = toy()
    # spheres: 0 left, 1 right, 2 left_tip. left/right are siblings (not adjacent); left/left_tip adjacent.
    pairs = {tuple(p) for p in hand.sphere_pairs.tolist()}
    assert (0, 1) in pairs and (0, 2) not in pairs and (1, 2) in pairs
    # ellipsoid 0 spans left..left_tip: adjacent to spheres 0 and 2, not to sphere 1 (right)
    ep = {tuple(p) for p in hand.ellipsoid_sphere_pairs.tolist()}
    assert (0, 1) in ep and (0, 0) not in ep and (0, 2) not in ep


def test_palm_pose():
    hand = toy()
    R, c = hand.palm_pose()
    assert R.shape == (1, 3, 3) and c.shape == (1, 3)
    assert torch.allclose(c[0], torch.tensor([0, 0, 0.05], dtype=torch.float64))


def test_grasp_energy_is_a_differentiable_loss():
    from g4g_torch.game.losses import GraspEnergy

    hand = toy()
    loss = GraspEnergy(hand)
    trans, quat, q = random_state(hand, 3, seed=5)
    pts = torch.randn(3, 40, 3, dtype=torch.float64) * 0.05
    inputs = tuple(x.clone().requires_grad_(True) for x in (trans, quat, q))
    out = loss(*inputs, pts)
    assert set(out) == {"J", "penetration", "self_penetration", "total"}
    assert all(v.shape == (3,) for v in out.values())
    assert torch.autograd.gradcheck(lambda t, r, qq: loss(t, r, qq, pts)["total"], inputs, eps=1e-6, atol=1e-5)
    loss = loss.to(torch.float32)
    assert loss.hand.dtype == torch.float32


@pytest.mark.parametrize("name", sorted(EXPECTED_DOF))
def test_palm_touch_point_reaches_3mm_beyond_the_palm(name):
    """Every shipped hand has a touch point on its palm frame whose contact radius r' reaches
    2 to 4 mm beyond the palm's own primitives along the approach axis: J can then be met
    without penetrating (a touch point buried in the palm would demand penetration)."""
    from g4g_torch.game import energies as E

    hand = HandModel.from_name(name, dtype=torch.float64)
    pal = hand.config.palm
    idx = [i for i, c in enumerate(hand.config.contacts) if c.frame == pal.frame]
    assert idx, f"{name}: no contact point on the palm frame {pal.frame!r}"
    q = hand.q_init.reshape(1, -1)
    ps = hand(torch.zeros(1, 3, dtype=torch.float64), torch.eye(3, dtype=torch.float64).unsqueeze(0), q)
    R, _ = hand.palm_pose(q)
    a = R[0] @ torch.tensor(pal.approach_vector(), dtype=torch.float64)
    s = torch.linspace(-0.01, 0.02, 3001, dtype=torch.float64)
    for i in idx:
        probe = (ps.contacts[0, i] + s[:, None] * a).unsqueeze(0)
        psi = E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, probe)
        inside = psi.reshape(-1, s.numel()).amin(0) < 0
        assert bool(inside[s.numel() // 3]), f"{name}: contact {i} is not inside the palm"
        reach = float(hand.contact_radii[i]) - float(s[inside].max())
        assert 0.002 <= reach <= 0.004, f"{name}: contact {i} reaches {1000 * reach:.1f} mm beyond the palm"


def test_tendon_equality_mimic_joint_moves_with_its_parent(tmp_path):
    """A fixed tendon held by an equality couples two joints as a mimic joint; FK follows it."""
    import yaml as _yaml

    xml = """<mujoco><compiler angle="radian"/><worldbody><body name="base"><geom size="0.01"/>
      <body name="a" pos="0 0 0.02"><joint name="ja" axis="0 1 0" range="-1 1"/><geom size="0.01"/>
        <body name="b" pos="0 0 0.03"><joint name="jb" axis="0 1 0" range="-2 2"/><geom size="0.01"/>
          <site name="tip" pos="0 0 0.03"/></body></body></body></worldbody>
      <tendon><fixed name="t"><joint joint="ja" coef="2"/><joint joint="jb" coef="-1"/></fixed></tendon>
      <equality><tendon tendon1="t"/></equality></mujoco>"""
    (tmp_path / "m.xml").write_text(xml)
    (tmp_path / "c.yaml").write_text(_yaml.safe_dump({
        "name": "m", "model": "m.xml", "spheres": [{"frame": "b", "radius": 0.01}],
        "contacts": [{"frame": "tip", "radius": 0.01}]}))
    hand = HandModel(str(tmp_path / "c.yaml"), dtype=torch.float64)
    assert hand.joint_names == ["ja"]
    T = hand.frame_transforms(torch.tensor([[0.3]], dtype=torch.float64))
    Tb = T[0, hand.frame_names.index("b")]
    # b turns by ja + jb = 0.3 + 0.6 about y in the base frame
    assert float(torch.atan2(Tb[0, 2], Tb[0, 0])) == pytest.approx(0.9, abs=1e-9)
