"""FK of every hand against mujoco.mj_kinematics on the same file, and mimic joints."""
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch

from g4g_torch.hand.checks import fk_error
from g4g_torch.hand.model import HandModel
from g4g_torch.hand.kinematics import ModelError, build_kinematic_tree, load_mj_model
from g4g_torch.hand.registry import list_robots

HERE = Path(__file__).parent
REF_CONFIGS = sorted((HERE / "configs").glob("ref_*.yaml"))


@pytest.mark.parametrize("fk", ["fused", "pk"])
@pytest.mark.parametrize("name", list_robots())
def test_fk_matches_mujoco_shipped(name, fk):
    hand = HandModel.from_name(name, fk=fk)
    err = fk_error(hand, n=1000, seed=1)
    assert err["position_m"] < 1e-5, err
    assert err["rotation_rad"] < 1e-4, err


@pytest.mark.parametrize("cfg", REF_CONFIGS, ids=[p.stem for p in REF_CONFIGS])
def test_fk_matches_mujoco_reference_models(cfg, reference_dir, monkeypatch):
    monkeypatch.setenv("G4G_REFERENCE_DIR", str(reference_dir))
    hand = HandModel.from_config(cfg)
    for fk in ("fused", "pk"):
        err = fk_error(hand, n=1000, seed=2, fk=fk)
        assert err["position_m"] < 1e-5, (fk, err)


HINGE_POS_XML = """
<mujoco>
  <worldbody>
    <body name="base">
      <body name="link" pos="0 0 0.1" quat="0.9238795 0 0.3826834 0">
        <joint name="hinge" type="hinge" pos="0.02 0.01 0.03" axis="0 1 0" range="-1.5 1.5"/>
        <geom type="sphere" size="0.01"/>
        <body name="tip" pos="0 0 0.05">
          <joint name="hinge2" type="hinge" pos="0 0 -0.01" axis="1 0 0" range="-1 1"/>
          <geom type="sphere" size="0.01"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _mj_positions(m, q):
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    return {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b): d.xpos[b].copy() for b in range(1, m.nbody)}


def test_hinge_with_pos_is_placed_correctly():
    m = mujoco.MjModel.from_xml_string(HINGE_POS_XML)
    tree = build_kinematic_tree(m, "base")
    q = np.array([0.7, -0.4])
    T = tree.chain.forward_kinematics_tensor(torch.tensor(q[tree.pk_order])[None])
    ref = _mj_positions(m, q)
    for name in ("link", "tip"):
        i = tree.chain.get_frame_indices(name)
        assert np.allclose(T[i][0, 0, :3, 3].numpy(), ref[name], atol=1e-12), name


def test_pk_own_mjcf_parser_misplaces_hinges_with_pos():
    """Why kinematics are built from the compiled model: pk's parser gets this case wrong."""
    import pytorch_kinematics as pk

    import g4g_torch.hand.kinematics  # noqa: F401 (applies the compat shim)

    m = mujoco.MjModel.from_xml_string(HINGE_POS_XML)
    chain = pk.build_chain_from_mjcf(HINGE_POS_XML, body="base").to(dtype=torch.float64)
    q = np.array([0.7, -0.4])
    fk = chain.forward_kinematics(torch.tensor(q)[None])
    ref = _mj_positions(m, q)
    assert not np.allclose(fk["tip"].get_matrix()[0, :3, 3].numpy(), ref["tip"], atol=1e-4)


def test_mimic_joint_is_honoured():
    hand = HandModel.from_config(HERE / "data" / "mimic_arm.yaml", dtype=torch.float64)
    assert hand.joint_names == ["left_joint", "left_tip_joint"]
    assert hand.tree.joint_names == ["left_joint", "left_tip_joint", "right_joint"]
    m = hand.config.mj_model
    q = np.array([0.4, 0.3])
    qpos = np.zeros(m.nq)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    qpos[m.jnt_qposadr[names.index("left_joint")]] = 0.4
    qpos[m.jnt_qposadr[names.index("left_tip_joint")]] = 0.3
    qpos[m.jnt_qposadr[names.index("right_joint")]] = -1.0 * 0.4 + 0.05
    ref = _mj_positions(m, qpos)
    T = hand.frame_transforms(torch.tensor(q)[None])
    i = hand.frame_names.index("right_tip_frame")
    assert np.allclose(T[0, i, :3, 3].numpy(), ref["right_tip_frame"], atol=1e-12)
    assert fk_error(hand, n=200)["position_m"] < 1e-10


def test_nonlinear_coupling_is_rejected(tmp_path):
    xml = """
    <mujoco><worldbody><body name="b">
      <body name="a"><joint name="j1" axis="0 1 0" range="-1 1"/><geom size="0.01"/>
        <body name="c" pos="0 0 0.05"><joint name="j2" axis="0 1 0" range="-1 1"/><geom size="0.01"/></body>
      </body></body></worldbody>
      <equality><joint joint1="j2" joint2="j1" polycoef="0 1 0.5 0 0"/></equality>
    </mujoco>"""
    p = tmp_path / "coupled.xml"
    p.write_text(xml)
    with pytest.raises(ModelError, match="j2.*nonlinear"):
        build_kinematic_tree(load_mj_model(p), "b", source=p.name)


def test_ball_joint_is_rejected(tmp_path):
    p = tmp_path / "ball.xml"
    p.write_text("""<mujoco><worldbody><body name="b"><body name="a"><joint name="j" type="ball"/>
        <geom size="0.01"/></body></body></worldbody></mujoco>""")
    with pytest.raises(ModelError, match="'j'.*free or ball"):
        build_kinematic_tree(load_mj_model(p), "b", source=p.name)


def test_unknown_format_and_missing_file(tmp_path):
    with pytest.raises(ModelError, match="not found"):
        load_mj_model(tmp_path / "none.xml")
    p = tmp_path / "hand.step"
    p.write_text("x")
    with pytest.raises(ModelError, match="unknown model format"):
        load_mj_model(p)
