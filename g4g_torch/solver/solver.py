"""GraspSolver: the two-player game (or the Player1 baseline) for B grasps of one object.

    from g4g_torch.solver import GraspSolver, GraspSolverCfg
    solver = GraspSolver("allegro", GraspSolverCfg(method="game"))
    result = solver.solve(ObjectModel.builtin("mug"), num_grasps=16, seed=0)
"""
from __future__ import annotations

import copy
import time
from dataclasses import replace
from typing import Callable, Dict, List, Optional, Sequence, Tuple, Union

import torch

from g4g_torch.hand.model import HandModel
from g4g_torch.game.ibr import STATUS_NAMES, IBRSettings, ibr
from g4g_torch.game.init import InitSettings, back_off, grasp_clouds, init_noise, initial_poses, rotation_window
from g4g_torch.objects import ObjectModel
from g4g_torch.game.players import Player1, Player2, RobotState
from g4g_torch.util.runtime import tune_malloc
from g4g_torch.util.se3 import matrix_to_quaternion
from .config import GraspSolverCfg
from .result import GraspResult

__all__ = ["GraspSolver"]


class GraspSolver:
    """The game (or the Player1 baseline) for one hand.

    Args:
        hand: a HandModel (used as it is when its dtype and device are the config's; otherwise
            a copy is moved to them, and the caller's hand is left as it was), or a robot name /
            config path.
        cfg: solver settings.
    """

    def __init__(self, hand: Union[HandModel, str], cfg: Optional[GraspSolverCfg] = None):
        self.cfg = cfg or GraspSolverCfg()
        if self.cfg.inner_solver not in ("batched", "torch"):
            raise ValueError(f"GraspSolverCfg.inner_solver: {self.cfg.inner_solver!r} is not 'batched' or 'torch'")
        if self.cfg.tune_malloc and str(self.cfg.device).startswith("cpu"):
            tune_malloc()
        dt = getattr(torch, self.cfg.dtype)
        if isinstance(hand, HandModel):
            if hand.dtype != dt or hand.device != torch.device(self.cfg.device):
                # the caller's hand keeps its dtype and device (nn.Module.to works in place)
                hand = copy.deepcopy(hand).to(device=self.cfg.device, dtype=dt)
        else:
            hand = HandModel(hand, device=self.cfg.device, dtype=dt)
        if hand.config.palm is None:
            raise ValueError(f"{hand.config.path}: the solver needs a 'palm' section for initialisation")
        self.hand = hand
        cap = hand.config.solver.get("p1_inner_iters")
        if self.cfg.p1_inner_iters is None and cap is not None:  # the hand's default (a copy of cfg)
            self.cfg = replace(self.cfg, p1_inner_iters=min(int(cap), int(self.cfg.inner_iters)))
        self.player1 = Player1(hand, self.cfg.p1_settings(), escape_points=self.cfg.p1_escape_points,
                               escape_margin=self.cfg.p1_escape_margin, rescue_scale=self.cfg.p1_rescue_scale,
                               screen_margin=self.cfg.screen_margin)
        self.player2 = Player2(self.cfg.eps, self.cfg.p2_settings(), starts=self.cfg.p2_starts,
                               screen_margin=self.cfg.screen_margin)

    @property
    def dtype(self):
        return self.hand.dtype

    @property
    def device(self):
        return self.hand.device

    def prepare(self, obj: ObjectModel, num_grasps: int, seed: int, with_normals: bool = False,
                first_index: int = 0):
        """Object clouds, bounds and initial omega_R for a batch: (points (B, N, 3), centre (B, 3),
        state, omega0 (B, D)), and with ``with_normals`` the points' outward normals (B, N, 3) last
        (the same draws either way).

        Grasp k of the batch is grasp ``first_index + k`` of ``seed``: its cloud and its start come
        from its own generator (:func:`~g4g_torch.game.init.grasp_generator`), so they do not
        depend on the batch size."""
        cfg, hand = self.cfg, self.hand
        dt, dev = self.dtype, self.device
        clouds, gens = grasp_clouds(obj, cfg.num_points, seed, first_index, num_grasps, dtype=dt,
                                    return_normals=with_normals)
        normals = None
        if with_normals:
            points, normals = clouds[0].to(dev), clouds[1].to(dev)
        else:
            points = clouds.to(dev)
        centre, axes = obj.pca_frame()
        centre = centre.to(dtype=dt, device=dev)
        axes = axes.to(dtype=dt, device=dev)
        init = InitSettings(jitter_rotation=cfg.jitter_rotation, jitter_translation=cfg.jitter_translation)
        trans, R0, q0, approach = initial_poses(hand, points, centre, axes, init, init_noise(gens, init))
        trans = back_off(hand, trans, R0, q0, points, approach)
        B, M = num_grasps, hand.dof
        tw = hand.config.init.translation_window
        rw = rotation_window(hand, dt, dev)
        lower = torch.cat([trans - tw, (-rw).expand(B, 3), hand.lower.expand(B, M)], dim=1)
        upper = torch.cat([trans + tw, rw.expand(B, 3), hand.upper.expand(B, M)], dim=1)
        state = RobotState(R0=R0, lower=lower, upper=upper)
        x0 = torch.cat([trans, torch.zeros(B, 3, dtype=dt, device=dev), q0], dim=1)
        omega0 = state.omega(x0)
        if with_normals:
            return points, centre.expand(B, 3).contiguous(), state, omega0, normals
        return points, centre.expand(B, 3).contiguous(), state, omega0

    def solve(self, obj: ObjectModel, num_grasps: int = 8, seed: int = 0,
              on_round: Optional[Callable[[int, Dict], None]] = None, first_index: int = 0) -> GraspResult:
        """Synthesise ``num_grasps`` grasps of ``obj``: grasps ``first_index`` ..
        ``first_index + num_grasps - 1`` of ``seed``. A grasp depends on (obj, seed, its index)
        only, not on how many others share the call (with ``inner_solver='batched'``)."""
        if num_grasps < 1:
            raise ValueError(f"num_grasps must be >= 1, got {num_grasps}")
        return self.solve_units([(obj, seed, first_index, num_grasps)], on_round)[0]

    def solve_units(self, units: Sequence[Tuple[ObjectModel, int, int, int]],
                    on_round: Optional[Callable[[int, Dict], None]] = None) -> List[GraspResult]:
        """Solve several (object, seed, first_index, num) units in ONE batch: each sample carries
        its own cloud and start, so grasps of different objects share the solve. Returns one
        :class:`GraspResult` per unit (its ``seconds`` is the whole batch's wall time, its ``log``
        the whole batch's round log). A grasp is the same as in :meth:`solve` of its unit alone."""
        units = list(units)
        if not units:
            raise ValueError("solve_units: no units")
        for u in units:
            if len(u) != 4 or int(u[3]) < 1:
                raise ValueError(f"solve_units: a unit is (object, seed, first_index, num >= 1), got {u!r}")
        threads = torch.get_num_threads()
        if self.cfg.threads is not None:
            torch.set_num_threads(int(self.cfg.threads))
        try:
            return self._solve_units(units, on_round)
        finally:
            torch.set_num_threads(threads)

    def _solve_units(self, units, on_round) -> List[GraspResult]:
        t0 = time.perf_counter()
        preps = [self.prepare(obj, int(num), int(seed), first_index=int(first))
                 for obj, seed, first, num in units]
        points = torch.cat([p[0] for p in preps])
        centre = torch.cat([p[1] for p in preps])
        state = RobotState(R0=torch.cat([p[2].R0 for p in preps]), lower=torch.cat([p[2].lower for p in preps]),
                           upper=torch.cat([p[2].upper for p in preps]))
        omega0 = torch.cat([p[3] for p in preps])
        B = points.shape[0]
        if self.cfg.method == "game":
            out = ibr(self.player1, self.player2, state, omega0, points, centre,
                      IBRSettings(T=self.cfg.T, eps=self.cfg.ibr_eps, eps_prime=self.cfg.ibr_eps_prime,
                                  memory=self.cfg.p1_memory),
                      on_round=on_round)
            omega, delta = out.omega, out.delta
            status = [STATUS_NAMES[i] for i in out.status.tolist()]
            rounds, log = out.rounds, out.log
        else:
            omega = self.player1.solve(state, omega0, points, centre, None).omega
            delta = torch.full((B, 6), float("nan"), dtype=omega.dtype, device=omega.device)  # not played
            status = ["player1"] * B
            rounds = torch.ones(B, dtype=torch.long)
            log = []
        with torch.no_grad():
            trans, rot, q = state.pose(omega)
            f, groups = self.player1.terms(state, omega, points, centre, None)
        seconds = time.perf_counter() - t0
        cpu = lambda x: x.detach().cpu()  # noqa: E731
        quat = matrix_to_quaternion(rot)
        nominal = groups["nominal"].max(dim=1).values
        self_v = groups["self"].max(dim=1).values if groups["self"].shape[1] else torch.zeros_like(nominal)
        out, lo = [], 0
        for obj, seed, first, num in units:
            s = slice(lo, lo + int(num))
            lo += int(num)
            out.append(GraspResult(
                robot=self.hand.name, object_name=obj.name, joint_names=list(self.hand.joint_names),
                root_pos=cpu(trans[s]), root_quat=cpu(quat[s]), joint_angles=cpu(q[s]),
                status=status[s], rounds=cpu(rounds[s]), delta=cpu(delta[s]), delta_norm=cpu(delta[s].norm(dim=1)),
                J=cpu(f[s]), violation={"nominal": cpu(nominal[s]), "self": cpu(self_v[s])},
                seconds=seconds, points_seed=int(seed), object_points=cpu(points[s]), log=log,
                first_index=int(first)))
        return out
