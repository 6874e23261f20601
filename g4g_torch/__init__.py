"""g4g_torch: dexterous grasp synthesis as a two-player game, in PyTorch.

Public modules
--------------
- :mod:`g4g_torch.config`    hand configuration files (point set, init, limits)
- :mod:`g4g_torch.hand`      :class:`HandModel`, batched FK to the paper's point set
- :mod:`g4g_torch.objects`   :class:`ObjectModel`, meshes, built-in objects, point clouds
- :mod:`g4g_torch.energies`  the paper's differentiable terms (psi, phi, phi_self, J, squashes)
- :mod:`g4g_torch.se3`       the se(3) exponential map
- :mod:`g4g_torch.robots_registry`  shipped hands
- :mod:`g4g_torch.solver`    :class:`GraspSolver` (the game, or the Player1 baseline), :func:`certify`
- :mod:`g4g_torch.players`, :mod:`g4g_torch.ibr`, :mod:`g4g_torch.al`, :mod:`g4g_torch.init`
                             Player 1 / 2, iterated best response, the AL solver, initialisation
- :mod:`g4g_torch.losses`    :class:`GraspEnergy`, the terms as an ``nn.Module`` loss
- :mod:`g4g_torch.screen`    exact cached screening of primitive-point pairs (the sparse terms)
- :mod:`g4g_torch.runtime`   process-level allocator tuning for CPU solves
- :mod:`g4g_torch.io`, :mod:`g4g_torch.tb`, :mod:`g4g_torch.render`  files, TensorBoard, drawings
"""

__version__ = "0.1.0"

import logging as _logging

_logging.getLogger("g4g_torch").addHandler(_logging.NullHandler())

from . import compat as _compat  # noqa: E402  (patches pytorch-kinematics for mujoco>=3.12)

_compat.apply()
