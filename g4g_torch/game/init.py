"""Initialisation (paper Sec. IV and Fig. pipeline e): the palm frame on the object's PCA frame.

The palm frame (``palm`` in the hand's config) is aligned with the object frame: its origin at
the object's centre and its axes on the principal axes, by the per-hand mapping ``palm.axes``.
The palm is then backed off along its approach axis until it clears the object, and each sample
gets random jitter from a seed: a random sign pattern of the first two PCA axes (which side the
palm comes from, and which way the fingers point), a small random rotation and a small shift.

Where this fails: objects whose principal axes do not say where a hand should go, e.g. toy
airplanes (the largest axis runs along the fuselage, the wings get in the way) and pitchers
(the handle tilts the axes); near-spherical or cubic objects, whose axes are arbitrary (the
jitter then supplies the diversity).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Dict, Sequence

import torch
from torch import Tensor

from g4g_torch.hand.model import HandModel
from g4g_torch.util.se3 import so3_exp

__all__ = ["InitSettings", "grasp_seed", "grasp_generator", "grasp_clouds", "init_noise", "initial_poses", "back_off"]


@dataclass(frozen=True)
class InitSettings:
    jitter_rotation: float = 0.2  #: std of the random rotation (rad)
    jitter_translation: float = 0.01  #: std of the random shift (m)
    flip_axes: bool = True  #: random signs of PCA axes 1 and 2 per sample
    clearance: float = 0.005  #: palm-to-surface gap at the start, added to the config's standoff (m)


def grasp_seed(seed: int, index: int) -> int:
    """The seed of grasp ``index`` of a solve with ``seed``: a hash of both, so that a grasp's
    random draws (its object cloud and its start) depend on (seed, index) only, not on the batch."""
    h = hashlib.blake2b(f"g4g:{int(seed)}:{int(index)}".encode(), digest_size=8).digest()
    return int.from_bytes(h, "little") & ((1 << 63) - 1)


def grasp_generator(seed: int, index: int) -> torch.Generator:
    """A CPU generator seeded with :func:`grasp_seed` (seed, index)."""
    return torch.Generator().manual_seed(grasp_seed(seed, index))


def grasp_clouds(obj, num_points: int, seed: int, first_index: int, num: int, num_interior: int = 0,
                 dtype=torch.float32, return_normals: bool = False):
    """The clouds of grasps ``first_index .. first_index + num - 1`` of ``seed``: (num, N, 3),
    each drawn by :meth:`ObjectModel.sample_cloud` from its grasp's own generator, and the
    generators (for the grasps' other draws, :func:`init_noise`). With ``return_normals`` the
    clouds are (points, normals) pairs of (num, N, 3)."""
    gens = [grasp_generator(int(seed), int(first_index) + k) for k in range(int(num))]
    clouds = [obj.sample_cloud(int(num_points), int(num_interior), generator=g, dtype=dtype,
                               return_normals=return_normals) for g in gens]
    if return_normals:
        return (torch.stack([c[0] for c in clouds]), torch.stack([c[1] for c in clouds])), gens
    return torch.stack(clouds), gens


def init_noise(generators: Sequence[torch.Generator], settings: InitSettings) -> Dict[str, Tensor]:
    """Each sample's random draws of :func:`initial_poses`, from its own generator (so that a
    sample's start does not depend on the other samples of its batch): the signs of PCA axes
    1 and 2 ``flips`` (B, 2), the rotation jitter ``w`` (B, 3) and the shift ``shift`` (B, 3),
    float64 on the CPU, unscaled (standard normal)."""
    flips, w, shift = [], [], []
    for g in generators:
        flips.append(torch.randint(0, 2, (2,), generator=g) * 2 - 1 if settings.flip_axes
                     else torch.ones(2, dtype=torch.long))
        w.append(torch.randn(3, generator=g, dtype=torch.float64) if settings.jitter_rotation > 0
                 else torch.zeros(3, dtype=torch.float64))
        shift.append(torch.randn(3, generator=g, dtype=torch.float64) if settings.jitter_translation > 0
                     else torch.zeros(3, dtype=torch.float64))
    return {"flips": torch.stack(flips), "w": torch.stack(w), "shift": torch.stack(shift)}


def initial_poses(hand: HandModel, points: Tensor, centre: Tensor, axes: Tensor, settings: InitSettings,
                  noise: Dict[str, Tensor]):
    """Per-sample initial base poses.

    Args:
        hand: the hand (needs a ``palm`` section).
        points: (B, N, 3) object points (their extent sets the standoff).
        centre: (3,) object centre; axes: (3, 3) PCA axes as columns.
        settings: jitter.
        noise: the samples' draws, :func:`init_noise`.
    Returns:
        (trans (B,3), rot (B,3,3)) of the base, q (B, M) initial joint angles, and the approach
        direction (B, 3) in the world.
    """
    B = points.shape[0]
    dt, dev = points.dtype, points.device
    cfg = hand.config
    M = torch.tensor(cfg.palm.axis_matrix(), dtype=dt, device=dev)  # palm coords of axes laid on PCA 1..3
    a_palm = torch.tensor(cfg.palm.approach_vector(), dtype=dt, device=dev)
    A = axes.to(dt).to(dev).expand(B, 3, 3).clone()
    if settings.flip_axes:
        s = noise["flips"].to(dt).to(dev)
        A[:, :, 0] *= s[:, :1]
        A[:, :, 1] *= s[:, 1:]
        A[:, :, 2] *= (s[:, 0] * s[:, 1]).unsqueeze(1)  # stay right-handed
    R_palm = A @ M.T  # world <- palm
    if settings.jitter_rotation > 0:
        w = noise["w"].to(dt).to(dev) * settings.jitter_rotation
        R_palm = so3_exp(w) @ R_palm
    q0 = hand.q_init.to(dt).expand(B, -1).clone()
    R_bp, p_bp = hand.palm_pose(q0[:1])  # palm in base frame
    R_base = R_palm @ R_bp[0].T
    approach = R_palm @ a_palm  # world, palm -> object
    c = centre.to(dt).to(dev).expand(B, 3)
    # extent of the object towards the palm side
    h = ((c.unsqueeze(1) - points) * approach.unsqueeze(1)).sum(-1).max(dim=1).values
    back = h + cfg.init.standoff + settings.clearance
    palm_pos = c - approach * back.unsqueeze(1)
    if settings.jitter_translation > 0:
        palm_pos = palm_pos + noise["shift"].to(dt).to(dev) * settings.jitter_translation
    trans = palm_pos - (R_base @ p_bp[0].unsqueeze(-1)).squeeze(-1)
    return trans, R_base, q0, approach


def back_off(hand: HandModel, trans: Tensor, rot: Tensor, q: Tensor, points: Tensor, approach: Tensor,
             step: float = 0.01, max_steps: int = 10) -> Tensor:
    """Move each start back along its approach until its point set is free of the object.

    The palm placement only accounts for the object's extent towards the palm; fingers can
    still start inside the object (a thin object between pre-shaped fingers, say), and Player 1
    rarely recovers from a deep start. Up to ``max_steps`` steps of ``step`` metres.

    Returns:
        (B, 3) translations.
    """
    from g4g_torch.game import energies as E

    trans = trans.clone()
    with torch.no_grad():
        for _ in range(max_steps):
            ps = hand(trans, rot, q)
            pen = E.penetration_depth(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, points)
            bad = pen > 0
            if not bool(bad.any()):
                break
            trans[bad] -= step * approach[bad]
    return trans


def rotation_window(hand: HandModel, dtype, device) -> Tensor:
    """(3,) half-widths of the base rotation window (rad), at most pi."""
    w = torch.tensor(hand.config.init.rotation_window, dtype=dtype, device=device)
    return w.clamp(max=math.pi)
