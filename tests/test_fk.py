"""FusedFK: the same transforms as MuJoCo and as pytorch-kinematics' evaluator, gradients, slides."""
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch

from g4g_torch.hand.checks import fk_error
from g4g_torch.hand.fk import FusedFK
from g4g_torch.hand.model import HandModel
from g4g_torch.hand.kinematics import build_kinematic_tree
from g4g_torch.hand.registry import list_robots

HERE = Path(__file__).parent

# A hinge with pos != 0, a slide with a tilted axis, a fixed body, and a branch.
SLIDE_XML = """
<mujoco>
  <worldbody>
    <body name="base">
      <body name="arm" pos="0.01 0 0.1" quat="0.9238795 0 0.3826834 0">
        <joint name="hinge" type="hinge" pos="0.02 0.01 0.03" axis="0 1 1" range="-1.5 1.5"/>
        <geom type="sphere" size="0.01"/>
        <body name="carriage" pos="0 0.02 0.05">
          <joint name="slide" type="slide" axis="1 0.5 0" range="-0.03 0.04"/>
          <geom type="sphere" size="0.01"/>
          <body name="fixed_tip" pos="0 0 0.02" quat="0.7071068 0.7071068 0 0">
            <geom type="sphere" size="0.005"/>
            <site name="tip_site" pos="0.001 0.002 0.003"/>
          </body>
        </body>
        <body name="side" pos="0.03 0 0">
          <joint name="side_hinge" type="hinge" axis="1 0 0" range="-1 1"/>
          <geom type="sphere" size="0.01"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _mj_pose(m, q, name, site=False):
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    if site:
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)
        return d.site_xmat[i].reshape(3, 3).copy(), d.site_xpos[i].copy()
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    return d.xmat[i].reshape(3, 3).copy(), d.xpos[i].copy()


def test_fused_fk_with_a_slide_a_hinge_pos_and_fixed_frames_matches_mujoco():
    m = mujoco.MjModel.from_xml_string(SLIDE_XML)
    tree = build_kinematic_tree(m, "base")
    frames = ["arm", "carriage", "fixed_tip", "tip_site", "side", "base"]
    fk = FusedFK(tree.chain, "base", frames)
    assert fk.any_slide
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = np.array([rng.uniform(*m.jnt_range[j]) for j in range(m.njnt)])
        T = fk(torch.tensor(q[tree.pk_order])[None])[0].numpy()
        for i, f in enumerate(frames):
            R, p = _mj_pose(m, q, f, site=(f == "tip_site"))
            assert np.allclose(T[i, :3, 3], p, atol=1e-12), f
            assert np.allclose(T[i, :3, :3], R, atol=1e-9), f
            assert np.allclose(T[i, 3], [0, 0, 0, 1]), f


def test_fused_fk_rejects_unknown_frames():
    m = mujoco.MjModel.from_xml_string(SLIDE_XML)
    tree = build_kinematic_tree(m, "base")
    with pytest.raises(ValueError, match="nowhere"):
        FusedFK(tree.chain, "base", ["arm", "nowhere"])


@pytest.mark.parametrize("name", list_robots())
def test_fused_fk_equals_pk_and_mujoco_on_shipped_hands(name):
    fused = HandModel.from_name(name, dtype=torch.float64)
    pk = HandModel.from_name(name, dtype=torch.float64, fk="pk")
    assert fused.fk_backend == "fused" and pk.fk_backend == "pk"
    g = torch.Generator().manual_seed(3)
    B = 6
    q = fused.lower + (fused.upper - fused.lower) * torch.rand(B, fused.dof, generator=g, dtype=torch.float64)
    trans = 0.1 * torch.randn(B, 3, generator=g, dtype=torch.float64)
    quat = torch.randn(B, 4, generator=g, dtype=torch.float64)
    # pytorch-kinematics' own evaluator differs from MuJoCo by up to ~1e-4 rad on ShadowHand's
    # frames (FusedFK: ~1e-8), and both by ~1e-9 m
    assert torch.allclose(fused.frame_transforms(q), pk.frame_transforms(q), atol=1e-6)
    a, b = fused(trans, quat, q), pk(trans, quat, q)
    for x, y in ((a.spheres, b.spheres), (a.foci, b.foci), (a.contacts, b.contacts)):
        assert torch.allclose(x, y, atol=1e-8)
    err = fk_error(fused, n=200, seed=4, fk="fused")
    assert err["position_m"] < 1e-8 and err["rotation_rad"] < 1e-6, err


def test_fused_fk_gradcheck_and_double_backward():
    hand = HandModel.from_config(HERE / "data" / "mimic_arm.yaml", dtype=torch.float64)
    g = torch.Generator().manual_seed(5)
    q = (hand.lower + (hand.upper - hand.lower) * torch.rand(3, hand.dof, generator=g, dtype=torch.float64))
    trans = torch.randn(3, 3, generator=g, dtype=torch.float64)
    quat = torch.randn(3, 4, generator=g, dtype=torch.float64)
    inputs = tuple(x.clone().requires_grad_(True) for x in (trans, quat, q))

    def f(t, r, qq):
        ps = hand(t, r, qq)
        return ps.spheres, ps.foci, ps.contacts

    assert torch.autograd.gradcheck(f, inputs, eps=1e-6, atol=1e-6)
    assert torch.autograd.gradgradcheck(lambda qq: hand(inputs[0], inputs[1], qq).contacts, (inputs[2],),
                                        eps=1e-6, atol=1e-5)
    assert torch.autograd.gradcheck(hand.frame_transforms, (inputs[2],), eps=1e-6, atol=1e-6)


def test_fk_backend_is_checked_and_moves_with_to():
    with pytest.raises(ValueError, match="fk must be 'fused' or 'pk'"):
        HandModel.from_name("barrett", fk="numpy")
    hand = HandModel.from_name("barrett", dtype=torch.float32).to(torch.float64)
    assert hand.fk._G0.dtype == torch.float64 and hand._point_map.dtype == torch.float64
    q = hand.q_init.unsqueeze(0)
    ref = HandModel.from_name("barrett", dtype=torch.float64)
    assert torch.allclose(hand.frame_transforms(q), ref.frame_transforms(q), atol=1e-12)
