"""The firm-grasp certificate: Player 2 with many starts, independent of the solver run."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor

from g4g_torch.game.al import ALSettings
from g4g_torch.hand.model import HandModel
from g4g_torch.game.players import Player2
from g4g_torch.util.se3 import quaternion_to_matrix
from .result import GraspResult

__all__ = ["certify", "certify_escapes"]


def certify(hand: HandModel, result: GraspResult, starts: int = 64, eps=None, settings: Optional[ALSettings] = None,
            centre: Optional[Tensor] = None, contact_tol: float = 0.0) -> Tensor:
    """Firm-grasp certificate, independent of the solver run.

    A strong adversary (Player 2 with ``starts`` start twists) attacks each final grasp against
    the grasp's own point cloud and reports the largest collision-free escape |delta| it finds.

    ``contact_tol`` (m): Player 2's contact tolerance c (:class:`~g4g_torch.game.players.Player2`);
    0 (the paper): only touching contacts block. With c > 0, contacts within c of the object
    block too, and a collision-free grasp whose starts all end in collision has escape 0
    (delta = 0 is feasible and none larger was found).

    Returns:
        (B,) the escape |delta|; ``inf`` where no start ends collision-free (with c > 0: and the
        grasp itself penetrates), which happens when the grasp penetrates the object (such a
        grasp is stuck, not firm).
    """
    return certify_escapes(hand, result, starts, eps, settings, centre, contact_tol)[0]


def certify_escapes(hand: HandModel, result: GraspResult, starts: int = 64, eps=None,
                    settings: Optional[ALSettings] = None, centre: Optional[Tensor] = None,
                    contact_tol: float = 0.0):
    """:func:`certify`, returning both (escape |delta| (B,), escape |delta / eps| (B,)).

    The first mixes radians and metres as the paper's stop test does (the box's corner is
    0.0194 at the default eps); the second weighs each component by its box, as Player 2's
    objective does (the corner is sqrt(6) = 2.449). Both are ``inf`` for a stuck grasp.
    The attack runs in float64 whatever the hand's dtype (a float64 twin of a float32 hand is
    built from its config).
    """
    if hand.dtype != torch.float64 and hand.device.type != "mps":  # the judge runs in float64 (MPS has none)
        hand = HandModel(hand.config, device=hand.device, dtype=torch.float64, fk=hand.fk_backend)
    dt = hand.dtype
    eps = eps if eps is not None else [0.01] * 3 + [0.005] * 3
    p2 = Player2(eps, settings or ALSettings(), starts=starts, seed=12345, contact_tol=contact_tol)
    points = result.object_points.to(dtype=dt, device=hand.device)
    if centre is None:
        lo, hi = points.min(dim=1).values, points.max(dim=1).values
        centre = (lo + hi) / 2
    with torch.no_grad():
        ps = hand(result.root_pos.to(dt), quaternion_to_matrix(result.root_quat.to(dt)), result.joint_angles.to(dt))
    res = p2.solve(hand, ps, points, centre.to(dt))
    inf = torch.full_like(res.norm, float("inf"))
    esc = torch.where(res.feasible, res.norm, inf)
    esc_n = torch.where(res.feasible, res.normalised, inf)
    return esc.detach().cpu(), esc_n.detach().cpu()
