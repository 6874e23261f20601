"""HandModel: batched forward kinematics from a robot state to the paper's point set.

A robot state is a floating-base pose (translation ``(B,3)`` and rotation ``(B,3,3)`` or a
quaternion ``(B,4)`` wxyz) plus joint angles ``(B,M)`` in :attr:`HandModel.joint_names` order,
which is the order of the joints in the model file, mimic joints left out.
"""
from __future__ import annotations

import copy
import os
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np
import torch
from torch import nn

from g4g_torch.hand.config import HandConfig, load_hand_config
from g4g_torch.hand.fk import FusedFK
from g4g_torch.hand.registry import resolve_robot_config
from g4g_torch.util.se3 import quaternion_to_matrix

__all__ = ["PointSet", "HandModel"]


@dataclass
class PointSet:
    """The hand's point set for a batch of states (world coordinates, metres).

    Attributes:
        spheres: (B, K, 3) sphere centres; radii in ``sphere_radii`` (K,).
        foci: (B, L, 2, 3) ellipsoid foci; semi-minor radii in ``ellipsoid_radii`` (L,).
        contacts: (B, K', 3) contact points; contact radii in ``contact_radii`` (K',).
    """

    spheres: torch.Tensor
    sphere_radii: torch.Tensor
    foci: torch.Tensor
    ellipsoid_radii: torch.Tensor
    contacts: torch.Tensor
    contact_radii: torch.Tensor

    @property
    def batch_size(self) -> int:
        return self.spheres.shape[0]


def _as_rotation(rot: torch.Tensor) -> torch.Tensor:
    """(B,3,3) rotation matrices, or (B,4) wxyz quaternions -> (B,3,3)."""
    if rot.dim() == 3 and rot.shape[-2:] == (3, 3):
        return rot
    if rot.dim() == 2 and rot.shape[-1] == 4:
        return quaternion_to_matrix(rot)
    raise ValueError(f"rotation must have shape (B,3,3) or (B,4) (quaternion wxyz), got {tuple(rot.shape)}")


class HandModel(nn.Module):
    """A hand as the paper's point set, with batched FK from pytorch-kinematics.

    Args:
        config: a :class:`HandConfig`, a config path, or a shipped robot's name.
        device, dtype: where the tensors live.
        fk: ``"fused"`` (default): :class:`g4g_torch.hand.fk.FusedFK`, which evaluates the chain's
            structure with fixed frames folded in and plain autograd (double backward works);
            ``"pk"``: pytorch-kinematics' ``forward_kinematics_tensor``. Both give the same
            transforms (tested, and both against MuJoCo).
        analytical_grad: with ``fk="pk"``, use pytorch-kinematics' analytical FK backward. Set
            False for double-backward or gradients with respect to the chain's geometry.
    """

    def __init__(self, config: Union[HandConfig, str, os.PathLike], device: Union[str, torch.device] = "cpu",
                 dtype: torch.dtype = torch.float32, analytical_grad: bool = True, fk: str = "fused"):
        super().__init__()
        if fk not in ("fused", "pk"):
            raise ValueError(f"fk must be 'fused' or 'pk', got {fk!r}")
        if not isinstance(config, HandConfig):
            config = load_hand_config(resolve_robot_config(config))
        self.config = config
        self.name = config.name
        self.analytical_grad = analytical_grad
        self.fk_backend = fk
        tree = config.tree
        self.tree = tree
        self.chain = copy.deepcopy(tree.chain).to(dtype=dtype, device=device)
        self.joint_names: List[str] = list(tree.actuated)

        # Frames used by the point set, and each point's (frame, offset).
        used: List[str] = []

        def fidx(f: str) -> int:
            if f not in used:
                used.append(f)
            return used.index(f)

        s_f = [fidx(s.frame) for s in config.spheres]
        e_f = [(fidx(e.frames[0]), fidx(e.frames[1])) for e in config.ellipsoids]
        c_f = [fidx(c.frame) for c in config.contacts]
        if config.palm is not None:
            fidx(config.palm.frame)
        self.frame_names = used
        pk_idx = self.chain.get_frame_indices(*used)

        def t(x, dt=dtype):
            return torch.as_tensor(np.asarray(x), dtype=dt, device=device)

        point_frames = s_f + [f for pair in e_f for f in pair] + c_f
        point_offsets = ([s.offset for s in config.spheres]
                         + [o for e in config.ellipsoids for o in e.offsets]
                         + [c.offset for c in config.contacts])
        self.K, self.L, self.Kc = len(s_f), len(e_f), len(c_f)
        self.register_buffer("_pk_frame_idx", pk_idx.to(device))
        self.register_buffer("_point_frame", t(point_frames, torch.long).reshape(-1))
        self.register_buffer("_point_offset", t(point_offsets).reshape(-1, 3))
        self.fk = FusedFK(self.chain, tree.base, used, dtype=dtype, device=device)
        self.register_buffer("_point_map", self.fk.point_map(self._point_frame, self._point_offset), persistent=False)
        self.register_buffer("sphere_radii", t([s.radius for s in config.spheres]).reshape(-1))
        self.register_buffer("ellipsoid_radii", t([e.radius for e in config.ellipsoids]).reshape(-1))
        self.register_buffer("contact_radii", t([c.radius for c in config.contacts]).reshape(-1))
        self.register_buffer("lower", t(tree.lower))
        self.register_buffer("upper", t(tree.upper))
        self.register_buffer("_mimic_M", t(tree.mimic_matrix[tree.pk_order]))
        self.register_buffer("_mimic_b", t(tree.mimic_offset[tree.pk_order]))
        q0 = np.clip(np.zeros(len(self.joint_names)), tree.lower, tree.upper)
        for k, v in config.init.joints.items():
            q0[self.joint_names.index(k)] = v
        self.register_buffer("q_init", t(q0))
        sp, ep = self._self_collision_pairs()
        self.register_buffer("sphere_pairs", t(sp, torch.long).reshape(-1, 2))
        self.register_buffer("ellipsoid_sphere_pairs", t(ep, torch.long).reshape(-1, 2))

    # ------------------------------------------------------------------ construction helpers
    @classmethod
    def from_config(cls, path: Union[str, os.PathLike], **kw) -> "HandModel":
        """Build from a config.yaml path."""
        return cls(load_hand_config(path), **kw)

    @classmethod
    def from_name(cls, name: str, **kw) -> "HandModel":
        """Build a shipped hand by name (``barrett``, ``allegro``, ``shadow``, ``leap``)."""
        return cls(load_hand_config(resolve_robot_config(name)), **kw)

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def device(self) -> torch.device:
        return self.lower.device

    @property
    def dtype(self) -> torch.dtype:
        return self.lower.dtype

    def _apply(self, fn, *args, **kwargs):
        super()._apply(fn, *args, **kwargs)
        # Keep the pk chain on the same device and dtype as the buffers.
        self.chain = self.chain.to(dtype=self.lower.dtype, device=self.lower.device)
        return self

    def _self_collision_pairs(self) -> Tuple[list, list]:
        """Non-adjacent primitive pairs: sphere-sphere and ellipsoid-sphere index pairs.

        Two primitives are adjacent when a frame of one is on the same body as, or on the
        parent or child body of, a frame of the other. Config exclusions remove more pairs.
        """
        cfg, tree = self.config, self.tree
        body = tree.frame_body
        parent = tree.body_parent

        def bodies(frames: Sequence[str]) -> set:
            return {body[f] for f in frames}

        def adjacent(fa: Sequence[str], fb: Sequence[str]) -> bool:
            ba, bb = bodies(fa), bodies(fb)
            for a in ba:
                for b in bb:
                    if a == b or parent.get(a) == b or parent.get(b) == a:
                        return True
            return False

        excl = {frozenset((body[a], body[b])) for a, b in cfg.self_collision_exclude}

        def excluded(fa, fb) -> bool:
            if adjacent(fa, fb):
                return True
            return any(frozenset((body[a], body[b])) in excl for a in fa for b in fb)

        sf = [(s.frame,) for s in cfg.spheres]
        ef = [e.frames for e in cfg.ellipsoids]
        sp = [(i, j) for i in range(len(sf)) for j in range(i + 1, len(sf)) if not excluded(sf[i], sf[j])]
        ep = [(l, k) for l in range(len(ef)) for k in range(len(sf)) if not excluded(ef[l], sf[k])]
        return sp, ep

    # ------------------------------------------------------------------ kinematics
    def full_joint_vector(self, q: torch.Tensor) -> torch.Tensor:
        """(B, M) independent joints -> (B, n_chain) all chain joints (mimic joints filled in)."""
        M = self._mimic_M.T  # per-sample products (bmm): a sample's joints do not depend on its batch
        return torch.bmm(q.unsqueeze(1), M.expand(q.shape[0], *M.shape)).squeeze(1) + self._mimic_b

    def frame_transforms(self, q: torch.Tensor) -> torch.Tensor:
        """Transforms of the point-set frames in the base frame.

        Args:
            q: (B, M) joint angles.
        Returns:
            (B, F, 4, 4) for the frames in :attr:`frame_names`.
        """
        self._check_q(q)
        if self.fk_backend == "fused":
            return self.fk(self.full_joint_vector(q))
        T = self.chain.forward_kinematics_tensor(self.full_joint_vector(q), analytical_grad=self.analytical_grad)
        return T[self._pk_frame_idx].transpose(0, 1)

    def _check_state(self, **tensors):
        """ValueError naming the first of ``tensors`` that is not a tensor of the model's dtype and
        device (the cause of a failed :meth:`forward`, said in its terms rather than the FK's)."""
        for name, x in tensors.items():
            if not isinstance(x, torch.Tensor) or x.dtype != self.dtype or x.device != self.lower.device:
                got = f"{x.dtype} on {x.device}" if isinstance(x, torch.Tensor) else type(x).__name__
                raise ValueError(f"{self.name}: {name} must be a {self.dtype} tensor on {self.lower.device} (the "
                                 f"model's; HandModel.to() moves the model), got {got}") from None

    def _check_q(self, q: torch.Tensor):
        if q.dim() != 2 or q.shape[1] != self.dof:
            raise ValueError(f"{self.name}: joint angles must have shape (B, {self.dof}) in the order "
                             f"{self.joint_names}; got {tuple(q.shape)}")

    def forward(self, trans: torch.Tensor, rot: torch.Tensor, q: torch.Tensor) -> PointSet:
        """Map robot states to the point set.

        Args:
            trans: (B, 3) base translation (m).
            rot: (B, 3, 3) base rotation, or (B, 4) quaternion wxyz.
            q: (B, M) joint angles in :attr:`joint_names` order.
        Returns:
            :class:`PointSet` with spheres (B,K,3), foci (B,L,2,3), contacts (B,K',3).
        """
        try:
            dt = self.lower.dtype  # a dtype the FK would promote silently; a device it refuses (below)
            if trans.dtype is not dt or rot.dtype is not dt or q.dtype is not dt:
                self._check_state(trans=trans, rot=rot, q=q)
            R = _as_rotation(rot)
            B = q.shape[0]
            if trans.shape != (B, 3) or R.shape[0] != B:
                raise ValueError(f"{self.name}: trans must be (B,3) and rot (B,3,3) or (B,4) with B={B}; "
                                 f"got {tuple(trans.shape)} and {tuple(rot.shape)}")
            if self.fk_backend == "fused":  # the base pose is the chain's root: one product less
                self._check_q(q)
                world = self.fk.points(self.full_joint_vector(q), self._point_map,
                                       torch.cat([R, trans.unsqueeze(-1)], dim=2))  # (B,P,3)
            else:
                T = self.frame_transforms(q)  # (B,F,4,4)
                Tp = T[:, self._point_frame]  # (B,P,4,4)
                local = (Tp[..., :3, :3] @ self._point_offset.unsqueeze(-1)).squeeze(-1) + Tp[..., :3, 3]
                world = local @ R.transpose(1, 2) + trans.unsqueeze(1)
        except (RuntimeError, TypeError, AttributeError):
            self._check_state(trans=trans, rot=rot, q=q)  # off the hot path: only once something failed
            raise
        K, L = self.K, self.L
        return PointSet(spheres=world[:, :K], sphere_radii=self.sphere_radii,
                        foci=world[:, K:K + 2 * L].reshape(B, L, 2, 3), ellipsoid_radii=self.ellipsoid_radii,
                        contacts=world[:, K + 2 * L:], contact_radii=self.contact_radii)

    def palm_pose(self, q: Optional[torch.Tensor] = None) -> Tuple[torch.Tensor, torch.Tensor]:
        """Palm frame in the base frame at joint angles ``q`` (default: the init angles).

        Returns:
            (B, 3, 3) palm rotation and (B, 3) palm centre, both in the base frame.
        """
        if self.config.palm is None:
            raise ValueError(f"{self.config.path}: no 'palm' section; initialisation needs one")
        if q is None:
            q = self.q_init.unsqueeze(0)
        T = self.frame_transforms(q)[:, self.frame_names.index(self.config.palm.frame)]
        off = torch.as_tensor(self.config.palm.offset, dtype=self.dtype, device=self.device)
        return T[:, :3, :3], (T[:, :3, :3] @ off) + T[:, :3, 3]

    def extra_repr(self) -> str:
        return (f"name={self.name!r}, dof={self.dof}, spheres={self.K}, ellipsoids={self.L}, "
                f"contacts={self.Kc}, dtype={self.dtype}, device={self.device}")
