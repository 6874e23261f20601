"""GraspSolver: the two-player game (or the Player1 baseline) for B grasps of one object.

    from g4g_torch.solver import GraspSolver, GraspSolverCfg
    solver = GraspSolver("allegro", GraspSolverCfg(method="game"))
    result = solver.solve(ObjectModel.builtin("mug"), num_grasps=16, seed=0)
"""
from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field, fields, replace
from typing import Callable, Dict, List, Optional, Union

import torch
from torch import Tensor

from .al import ALSettings
from .hand import HandModel
from .ibr import STATUS_NAMES, IBRSettings, ibr
from .init import InitSettings, back_off, initial_poses, rotation_window
from .objects import ObjectModel
from .players import Player1, Player2, RobotState
from .runtime import tune_malloc
from .screen import check_margin
from .se3 import matrix_to_quaternion, quaternion_to_matrix

__all__ = ["GraspSolverCfg", "GraspResult", "GraspSolver", "certify", "certify_escapes"]


@dataclass
class GraspSolverCfg:
    method: str = "game"  #: 'game' (Algorithm 1) or 'player1' (Eq. baseline-player1)
    num_points: int = 512  #: object points per grasp (N)
    interior_points: int = 0  #: extra points inside the object per grasp (0: the paper's surface
    #: cloud only). They enter the non-penetration terms, Player 2 and the escape blocks, not J:
    #: the object becomes solid, so a finger that slips through a gap of the surface cloud can no
    #: longer rest inside it (:meth:`~g4g_torch.objects.ObjectModel.interior_points`)
    T: int = 10  #: IBR rounds
    ibr_eps: float = 1e-3  #: firm-grasp threshold on |delta| (rad and m mixed, as the paper)
    ibr_eps_prime: float = 1e-5  #: no-progress threshold
    eps_rotation: float = 0.01  #: Player 2's box on the rotation part of delta (rad)
    eps_translation: float = 0.005  #: Player 2's box on the translation part of delta (m)
    C_tol: float = 1e-5  #: Player 1's violation tolerance (m)
    phi_tol: float = 1e-5  #: Player 2's violation tolerance (m)
    rel_improvement: float = 1e-2  #: AL stop on relative improvement of the violation
    W1: int = 100  #: Player 1's outer AL steps
    W2: int = 100  #: Player 2's outer AL steps
    rho0: float = 1.0
    rho_factor: float = 10.0
    rho_max: float = 1e8
    inner_iters: int = 30  #: L-BFGS iterations per AL step
    p1_inner_iters: Optional[int] = None  #: Player 1's L-BFGS iterations per AL step. None: inner_iters,
    #: capped at the hand config's ``solver.p1_inner_iters`` where it has one (the shipped Allegro: 20;
    #: README, "Per-hand solver defaults"); GraspSolver.cfg holds the value used
    p1_constraint_scale: float = 1.0  #: Player 1's violations enter L_rho in metres / this (1e3:
    #: millimetres, so that rho_0 = 1 already weighs them against J). Measured on barrett
    #: (cube_small, cylinder_can, 8 grasps each; CPU time): 1e3 with p1_min_outer=1 halves the time
    #: per grasp (player1 0.34 -> 0.18 s, game 3.4 -> 1.8 s), but the game's cruder Player-1
    #: answers then leave every escape open (6 objects: normalised escape 2.449, the box corner),
    #: so the default stays 1.
    p1_min_outer: int = 4  #: Player 1's outer steps before the relative-improvement stop applies
    p1_feasible_stop_min_outer: bool = False  #: Player 1's feasibility stop waits for p1_min_outer too
    p2_min_outer: int = 4  #: Player 2's outer steps before the relative-improvement stop applies
    p2_starts: int = 4  #: Player 2's multi-start twists. Measured on 24 Player1 grasps (barrett;
    #: cube_small, cylinder_can, mug; experiments/p2_starts.py): the median escape found was
    #: 0.0187 / 0.0189 / 0.0193 / 0.0190 / 0.0190 with 1 / 2 / 4 / 8 / 64 starts, at
    #: 39 / 60 / 68 / 117 / 792 ms per grasp.
    p2_confirm_starts: int = 0  #: Player 2 attacks a firm-grasp claim (its escape below ibr_eps
    #: on a collision-free grasp) once more with this many other starts before the game accepts it
    p1_memory: int = 1  #: past escapes Player 1 blocks at once (the paper: the last one)
    p1_block_candidates: int = 1  #: escapes per round Player 1 blocks (Player 2's best start only: 1)
    p1_escape_points: Optional[int] = 32  #: Player 1's inner solves take each escape's min over
    #: the points closest to the hand at it (conservative; the violations stay exact); None: all
    p1_escape_margin: float = 1e-4  #: Player 1's blocks penetrate the moved object by at least this (m),
    #: beyond Player 2's tolerance phi_tol (the paper: 0). Measured (experiments/game_report.py, 6
    #: objects x 3 grasps per hand, 32-start certificate): stalls 12 -> 3 of 18 on barrett, and the
    #: median escape |delta / eps| 2.437 -> 2.324 (barrett), 2.256 -> 2.182 (allegro), 2.362 -> 2.338
    #: (shadow), 2.449 -> 2.307 (leap)
    p1_escape_leading: bool = False  #: Player 1's inner solves take each escape's min over the points
    #: on its leading side only, those it moves outward by p1_escape_margin or more (a block at a
    #: trailing point is inside the nominal object; players.Player1.escape_leading); False: all
    #: points, the paper. Measured (6 objects x 16 grasps): shadow's failed blocks 32 -> 17 % and
    #: stalls 15 -> 9 of 96, but its median escape |delta / eps| 2.324 -> 2.333 (barrett 2.036 ->
    #: 2.066), so it is off by default
    p1_stiff_start: Optional[float] = None  #: Player 1's solves with nothing to block (Player1, the
    #: game's first round) first run with the violations weighed this many times more, then with
    #: the default weights from there (a continuation); None: never
    p1_axis_push: float = 0.0  #: Player 1's nominal link clearances times a factor up to 1 + this
    #: on the link's focal segment (same zero set; removes the clearance's stationary point there)
    p1_rescue_scale: Optional[float] = 10.0  #: Player 1 solves a sample that ended penetrating the
    #: object by more than 0.1 mm again from its start, with its violations weighed this many times
    #: more (p1_constraint_scale x this), and keeps the less penetrating answer; None: never (the
    #: paper). At rho_0 = 1 the penalty is weak against J, and a link can thread through the
    #: sparse cloud during the first outer step and stay there (its clearance has a stationary
    #: point on the link's axis). Measured (experiments/compare.py, D(R,O)'s 10 validate objects
    #: x 10 grasps per hand, same seeds, None -> 10): the game's 'infeasible' games 5 / 10 / 52 /
    #: 2 -> 3 / 1 / 0 / 2 % and its 'strict' success 82 / 63 / 14 / 68 -> 84 / 71 / 18 / 66 %
    #: (barrett / allegro / shadow / leap)
    p1_rescue_predict: bool = False  #: a sample that Player 1 had to rescue in a round is solved
    #: with the rescue's weights at once in the next (per-sample weights, in the same solve as the
    #: others), and rescued with the plain weights if that ends inside; the round after, plain
    #: again. Measured: Barrett's bench at batch 128 14 % faster, its escape +0.023 (-0.032, +0.077);
    #: ShadowHand's escape +0.176 (+0.038, +0.219), so it is off (README, "Measured: speed")
    p1_warm_start: bool = False  #: Player 1 starts each round from its last multipliers and penalties
    p1_warm_rho_divisor: float = 1.0  #: ... its last penalties divided by this
    contact_tol: float = 0.0  #: c (m of clearance): Player 2's twist is collision-free when each
    #: primitive's clearance to the moved object stays >= min(its clearance to the nominal one, c),
    #: and Player 1 blocks an escape by taking some primitive below that (the official code's
    #: min(d_orig, thr), per primitive); 0: >= 0, the paper's phi >= 0. With c > 0 contacts within
    #: c of the surface block motions as touching ones do. Measured (README, "Near-contacts"): at
    #: c = 3 mm the firm label predicts success in simulation, but the overall success is not higher
    screen_margin: Optional[float] = 3e-3  #: the sparse inner solves of both players look for the
    #: violated pairs among those within this (m) of violation at a cached state, screened again
    #: per sample once a Lipschitz bound on the change reaches it (exact: the same terms and
    #: gradients; g4g_torch.screen); None: among all pairs at every evaluation
    escape_fractions: tuple = (1.0,)  #: Player 1 blocks each escape at these fractions of it
    stall_on_norm: bool = False  #: the paper's no-progress test on the change of |delta|. Measured
    #: (experiments/game_report.py, 6 objects x 16 grasps): it stalls games whose escapes jump between
    #: corners of the eps box, 68 of 96 on shadow, and the median escape |delta / eps| rose 2.324 ->
    #: 2.449 (shadow) and 2.036 -> 2.143 (barrett); False tests the change of the twist itself
    escape_min: str = "hard"  #: 'hard' or 'smooth' min in Player 1's phi(x_R, exp(delta)) <= 0
    smooth_tau: float = 1e-3  #: smooth-min temperature (m)
    jitter_rotation: float = 0.2  #: init jitter (rad)
    jitter_translation: float = 0.01  #: init jitter (m)
    device: str = "cpu"
    dtype: str = "float32"  #: 'float32' or 'float64'. Measured (experiments/game_report.py, 6 objects,
    #: 288 grasps per hand on barrett, allegro, shadow, 96 on leap; 32-start float64 certificate):
    #: the median escape float64 -> float32 was 0.0177 -> 0.0178 / 0.0169 -> 0.0169 / 0.0189 ->
    #: 0.0180 / 0.0175 -> 0.0168; g4g bench (3 objects): 21 / 5 / 16 / 25 % less time per grasp
    #: (barrett / allegro / shadow / leap; README, "Measured: speed")
    threads: Optional[int] = 1  #: torch CPU threads during a solve (restored after); None: leave as is.
    #: The tensors are small, so one thread is faster than several on a CPU.
    tune_malloc: bool = True  #: on a CPU, raise glibc's mmap and trim thresholds for this process
    #: (:func:`g4g_torch.runtime.tune_malloc`) when the solver is built: freed tensors are reused
    #: instead of page-faulted in again. Measured (g4g bench, barrett, batch 32, cube_small, one
    #: worker): 0.759 -> 0.731 s per grasp (README, "Measured: speed"). False: leave it as it is
    compile: bool = False  #: Player 1's inner evaluations run the posed hand and J as one
    #: torch.compile graph (:mod:`g4g_torch.compiled`; the first solve compiles, eager where
    #: compiling fails). Measured (g4g bench, batch 128): ShadowHand 13 to 18 % less time per
    #: grasp, the games' median escape within noise of the default's (README, "Measured: speed")

    def __post_init__(self):
        if self.method not in ("game", "player1"):
            raise ValueError(f"method must be 'game' or 'player1', got {self.method!r}")
        if self.dtype not in ("float32", "float64"):
            raise ValueError(f"dtype must be 'float32' or 'float64', got {self.dtype!r}")
        for k in ("num_points", "T", "W1", "W2", "inner_iters", "p2_starts"):
            if int(getattr(self, k)) < 1:
                raise ValueError(f"{k} must be >= 1, got {getattr(self, k)!r}")
        if self.p1_inner_iters is not None and int(self.p1_inner_iters) < 1:
            raise ValueError(f"p1_inner_iters must be >= 1 or None, got {self.p1_inner_iters!r}")
        check_margin(self.screen_margin)
        if int(self.interior_points) < 0:
            raise ValueError(f"interior_points must be >= 0, got {self.interior_points!r}")
        if int(self.p2_confirm_starts) < 0:
            raise ValueError(f"p2_confirm_starts must be >= 0, got {self.p2_confirm_starts!r}")
        if not float(self.contact_tol) >= 0:
            raise ValueError(f"contact_tol must be >= 0 (m), got {self.contact_tol!r}")
        for f in fields(self):  # a switch given as a string ('False' is truthy) is an error, not True
            if isinstance(f.default, bool) and not isinstance(getattr(self, f.name), bool):
                raise ValueError(f"{f.name} must be true or false, got {getattr(self, f.name)!r}")

    @property
    def eps(self):
        return [self.eps_rotation] * 3 + [self.eps_translation] * 3

    def p1_settings(self) -> ALSettings:
        return ALSettings(tol=self.C_tol, rel_improvement=self.rel_improvement, max_outer=self.W1, rho0=self.rho0,
                          rho_factor=self.rho_factor, rho_max=self.rho_max,
                          inner_iters=self.inner_iters if self.p1_inner_iters is None else int(self.p1_inner_iters),
                          constraint_scale=self.p1_constraint_scale, min_outer=self.p1_min_outer,
                          feasible_stop_min_outer=self.p1_feasible_stop_min_outer)

    def p2_settings(self) -> ALSettings:
        return ALSettings(tol=self.phi_tol, rel_improvement=self.rel_improvement, max_outer=self.W2, rho0=self.rho0,
                          rho_factor=self.rho_factor, rho_max=self.rho_max, inner_iters=self.inner_iters,
                          min_outer=self.p2_min_outer)


@dataclass
class GraspResult:
    """Per-sample results of one solve (B grasps of one object). Tensors are on the CPU."""

    robot: str
    object_name: str
    joint_names: List[str]
    root_pos: Tensor  #: (B, 3) base translation (m)
    root_quat: Tensor  #: (B, 4) base rotation, quaternion wxyz
    joint_angles: Tensor  #: (B, M) in joint_names order
    status: List[str]  #: per sample: converged, cycle, stalled, max_rounds, or player1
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
        self.player1 = Player1(hand, self.cfg.p1_settings(), self.cfg.escape_min, self.cfg.smooth_tau,
                               self.cfg.escape_fractions, escape_points=self.cfg.p1_escape_points,
                               escape_margin=self.cfg.p1_escape_margin,
                               surface_points=self.cfg.num_points, axis_push=self.cfg.p1_axis_push,
                               rescue_scale=self.cfg.p1_rescue_scale,
                               rescue_predict=self.cfg.p1_rescue_predict, stiff_start=self.cfg.p1_stiff_start,
                               contact_tol=self.cfg.contact_tol, screen_margin=self.cfg.screen_margin,
                               escape_leading=self.cfg.p1_escape_leading, compile=self.cfg.compile)
        self.player2 = Player2(self.cfg.eps, self.cfg.p2_settings(), starts=self.cfg.p2_starts,
                               contact_tol=self.cfg.contact_tol, confirm_starts=self.cfg.p2_confirm_starts,
                               confirm_below=self.cfg.ibr_eps, screen_margin=self.cfg.screen_margin)

    @property
    def dtype(self):
        return self.hand.dtype

    @property
    def device(self):
        return self.hand.device

    def prepare(self, obj: ObjectModel, num_grasps: int, seed: int, with_normals: bool = False):
        """Object clouds, bounds and initial omega_R for a batch: (points (B, N, 3), centre (B, 3),
        state, omega0 (B, D)), and with ``with_normals`` the points' outward normals (B, N, 3) last
        (zeros for interior points; the same draws either way)."""
        cfg, hand = self.cfg, self.hand
        dt, dev = self.dtype, self.device
        g = torch.Generator().manual_seed(int(seed))
        points = obj.sample_cloud(cfg.num_points, int(cfg.interior_points), generator=g, batch=num_grasps,
                                  dtype=dt, return_normals=with_normals)
        normals = None
        if with_normals:
            points, normals = points[0].to(dev), points[1].to(dev)
        else:
            points = points.to(dev)
        centre, axes = obj.pca_frame()
        centre = centre.to(dtype=dt, device=dev)
        axes = axes.to(dtype=dt, device=dev)
        init = InitSettings(jitter_rotation=cfg.jitter_rotation, jitter_translation=cfg.jitter_translation)
        trans, R0, q0, approach = initial_poses(hand, points, centre, axes, init, g)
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
              on_round: Optional[Callable[[int, Dict], None]] = None) -> GraspResult:
        """Synthesise ``num_grasps`` grasps of ``obj``. The same seed gives the same result."""
        if num_grasps < 1:
            raise ValueError(f"num_grasps must be >= 1, got {num_grasps}")
        threads = torch.get_num_threads()
        if self.cfg.threads is not None:
            torch.set_num_threads(int(self.cfg.threads))
        try:
            return self._solve(obj, num_grasps, seed, on_round)
        finally:
            torch.set_num_threads(threads)

    def _solve(self, obj, num_grasps, seed, on_round) -> GraspResult:
        t0 = time.perf_counter()
        lead = self.cfg.p1_escape_leading and self.cfg.method == "game"
        prep = self.prepare(obj, num_grasps, seed, with_normals=lead)
        points, centre, state, omega0 = prep[:4]
        B = num_grasps
        if self.cfg.method == "game":
            out = ibr(self.player1, self.player2, state, omega0, points, centre,
                      IBRSettings(T=self.cfg.T, eps=self.cfg.ibr_eps, eps_prime=self.cfg.ibr_eps_prime,
                                  stall_on_norm=self.cfg.stall_on_norm, memory=self.cfg.p1_memory,
                                  block_candidates=self.cfg.p1_block_candidates,
                                  warm_start=self.cfg.p1_warm_start,
                                  warm_rho_divisor=self.cfg.p1_warm_rho_divisor),
                      on_round=on_round, normals=prep[4] if lead else None)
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
        return GraspResult(
            robot=self.hand.name, object_name=obj.name, joint_names=list(self.hand.joint_names),
            root_pos=cpu(trans), root_quat=cpu(matrix_to_quaternion(rot)), joint_angles=cpu(q),
            status=status, rounds=cpu(rounds), delta=cpu(delta), delta_norm=cpu(delta.norm(dim=1)), J=cpu(f),
            violation={"nominal": cpu(groups["nominal"].max(dim=1).values),
                       "self": cpu(groups["self"].max(dim=1).values) if groups["self"].shape[1]
                       else torch.zeros(B)},
            seconds=seconds, points_seed=int(seed), object_points=cpu(points), log=log)


def certify(hand: HandModel, result: GraspResult, starts: int = 64, eps=None, settings: Optional[ALSettings] = None,
            centre: Optional[Tensor] = None, contact_tol: float = 0.0) -> Tensor:
    """Firm-grasp certificate, independent of the solver run.

    A strong adversary (Player 2 with ``starts`` start twists) attacks each final grasp against
    the grasp's own point cloud and reports the largest collision-free escape |delta| it finds.

    ``contact_tol`` (m): Player 2's contact tolerance c (:class:`~g4g_torch.players.Player2`);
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
