"""g4g_torch: dexterous grasp synthesis as a two-player game, in PyTorch.

Public modules
--------------
- :mod:`g4g_torch.config`    hand configuration files (point set, init, limits)
- :mod:`g4g_torch.hand`      :class:`HandModel`, batched FK to the paper's point set
- :mod:`g4g_torch.objects`   :class:`ObjectModel`, meshes, built-in objects, point clouds
- :mod:`g4g_torch.energies`  the paper's differentiable terms (psi, phi, phi_self, J, squashes)
- :mod:`g4g_torch.se3`       the se(3) exponential map
- :mod:`g4g_torch.robots_registry`  shipped hands
"""

__version__ = "0.1.0"

import logging as _logging

_logging.getLogger("g4g_torch").addHandler(_logging.NullHandler())

from . import compat as _compat  # noqa: E402  (patches pytorch-kinematics for mujoco>=3.12)

_compat.apply()
