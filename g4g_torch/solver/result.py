"""GraspResult: the per-sample results of one solve."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List

import torch
from torch import Tensor

from g4g_torch.game.status import STATUS_NAMES

__all__ = ["GraspResult"]


@dataclass
class GraspResult:
    """Per-sample results of one solve (B grasps of one object). Tensors are on the CPU."""

    robot: str
    object_name: str
    joint_names: List[str]
    root_pos: Tensor  #: (B, 3) base translation (m)
    root_quat: Tensor  #: (B, 4) base rotation, quaternion wxyz
    joint_angles: Tensor  #: (B, M) in joint_names order
    status: List[str]  #: per sample, a name of :data:`~g4g_torch.game.status.STATUS_NAMES`: converged,
    #: cycle, stalled, max_rounds, player1 or infeasible
    rounds: Tensor  #: (B,) IBR rounds played
    delta: Tensor  #: (B, 6) Player 2's last escape against the returned grasp (NaN for player1;
    #: use :func:`certify` for an escape that does not depend on the method)
    delta_norm: Tensor  #: (B,) |delta|
    J: Tensor  #: (B,) contact objective
    violation: Dict[str, Tensor]  #: per constraint group (B,): nominal penetration (m), self (m)
    seconds: float  #: wall time of the solve
    points_seed: int  #: seed of the point clouds and the init jitter
    object_points: Tensor = field(repr=False)  #: (B, N, 3) the clouds used
    log: List[Dict[str, object]] = field(default_factory=list, repr=False)
    first_index: int = 0  #: the grasps are grasps first_index .. first_index + B - 1 of points_seed

    @property
    def num(self) -> int:
        return self.root_pos.shape[0]

    @property
    def qpos(self) -> Tensor:
        """(B, 7 + M): root xyz, quaternion wxyz, then the joints."""
        return torch.cat([self.root_pos, self.root_quat, self.joint_angles], dim=1)

    def joint_dict(self, i: int) -> Dict[str, float]:
        return {n: float(v) for n, v in zip(self.joint_names, self.joint_angles[i])}

    def status_counts(self) -> Dict[str, int]:
        return {s: self.status.count(s) for s in STATUS_NAMES if s in self.status}


