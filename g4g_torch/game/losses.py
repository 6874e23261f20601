"""The paper's terms as differentiable losses for learning methods (``nn.Module``).

    loss_fn = GraspEnergy(hand)                # weights: contact, penetration, self
    terms = loss_fn(trans, rot, q, points)     # dict of (B,) tensors
    terms["total"].mean().backward()
"""
from __future__ import annotations

from typing import Dict

import torch
from torch import Tensor, nn

from g4g_torch.game import energies as E
from g4g_torch.hand.model import HandModel

__all__ = ["GraspEnergy"]


class GraspEnergy(nn.Module):
    """Per-sample J, penetration and self-penetration of predicted grasps, and their weighted sum.

    Args:
        hand: the hand model (its buffers follow ``.to()``).
        w_contact, w_penetration, w_self: weights of the terms in ``total``.
    """

    def __init__(self, hand: HandModel, w_contact: float = 1.0, w_penetration: float = 100.0,
                 w_self: float = 10.0):
        super().__init__()
        self.hand = hand
        self.w_contact, self.w_penetration, self.w_self = w_contact, w_penetration, w_self

    def forward(self, trans: Tensor, rot: Tensor, q: Tensor, points: Tensor) -> Dict[str, Tensor]:
        """Terms for a batch.

        Args:
            trans (B,3), rot (B,3,3) or (B,4) wxyz, q (B,M): robot states.
            points: (B, N, 3) object points.
        Returns:
            dict with J, penetration (sum of relu(-psi), m), self_penetration (sum over
            non-adjacent pairs, m) and total, each (B,).
        """
        ps = self.hand(trans, rot, q)
        J = E.J(ps.contacts, ps.contact_radii, points)
        pen = E.penetration(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, points)
        h = self.hand
        if h.sphere_pairs.shape[0] + h.ellipsoid_sphere_pairs.shape[0]:
            self_pen = torch.relu(-E.phi_self_pairs(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii,
                                                    h.sphere_pairs, h.ellipsoid_sphere_pairs)).sum(1)
        else:
            self_pen = torch.zeros_like(J)
        total = self.w_contact * J + self.w_penetration * pen + self.w_self * self_pen
        return {"J": J, "penetration": pen, "self_penetration": self_pen, "total": total}
