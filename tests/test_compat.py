"""The pytorch-kinematics / mujoco>=3.12 compatibility shim."""
import mujoco
import numpy as np
import pytest

import g4g_torch  # noqa: F401  (applies the shim)
from g4g_torch.hand import compat

XML = """
<mujoco>
  <worldbody>
    <body name="base">
      <body name="link" pos="0 0 0.1">
        <joint name="hinge" type="hinge" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" size="0.01 0.02"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_unpatched_map_fails_on_numpy_int_keys():
    # What pytorch-kinematics builds: enum-member keys. MjModel.jnt_type holds numpy ints.
    m = mujoco.MjModel.from_xml_string(XML)
    old = {mujoco.mjtJoint.mjJNT_HINGE: "revolute", mujoco.mjtJoint.mjJNT_SLIDE: "prismatic"}
    key = m.jnt_type[0]
    assert isinstance(key, np.integer)
    try:
        hit = old[key]
    except KeyError:
        hit = None
    patched = compat._IntKeyMap({int(k): v for k, v in old.items()})
    assert patched[key] == "revolute"
    assert patched[int(mujoco.mjtJoint.mjJNT_SLIDE)] == "prismatic"
    assert key in patched
    # Document the upstream behaviour this shim exists for (it may be fixed upstream one day).
    if hit is not None:
        pytest.skip("this mujoco build hashes numpy ints like the enum; the shim is harmless")


def test_build_chain_from_mjcf_works_after_import():
    import pytorch_kinematics as pk

    assert compat.apply() is True
    chain = pk.build_chain_from_mjcf(XML)
    assert chain.get_joint_parameter_names() == ["hinge"]
