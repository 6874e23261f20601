"""GraspSolverCfg: the paper's parameters and the measured departures, nested per part of the
solver: the game's rounds (:class:`IBRCfg`), the augmented Lagrangian both players share
(:class:`ALCfg`), and each player's own settings (:class:`Player1Cfg`, :class:`Player2Cfg`).

    cfg = GraspSolverCfg(method="game", ibr=IBRCfg(T=5), p1=Player1Cfg(rescue_scale=None))
    cfg = GraspSolverCfg().replace(**{"ibr.T": 5, "p1.rescue_scale": None})   # the same, by dotted keys

Options that were measured not to pay are not kept here switched off: they are removed, and
their studies are listed in docs/departures.md ("Options removed")."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from typing import ClassVar, Optional


from g4g_torch.game.al import ALSettings
from g4g_torch.game.screen import check_margin

__all__ = ["GraspSolverCfg", "IBRCfg", "ALCfg", "Player1Cfg", "Player2Cfg"]


def _check_at_least_one(cfg, *names):
    for k in names:
        if int(getattr(cfg, k)) < 1:
            raise ValueError(f"{cfg._prefix}{k} must be >= 1, got {getattr(cfg, k)!r}")


def _check_switches(cfg):
    for f in fields(cfg):  # a switch given as a string ('False' is truthy) is an error, not True
        if isinstance(f.default, bool) and not isinstance(getattr(cfg, f.name), bool):
            raise ValueError(f"{cfg._prefix}{f.name} must be true or false, got {getattr(cfg, f.name)!r}")


@dataclass
class IBRCfg:
    """The game's iterated best response (Algorithm 1): ``GraspSolverCfg.ibr``."""

    _prefix: ClassVar[str] = "ibr."
    T: int = 10  #: IBR rounds
    eps: float = 1e-3  #: firm-grasp threshold on |delta| (rad and m mixed, as the paper)
    eps_prime: float = 1e-5  #: no-progress threshold

    def __post_init__(self):
        _check_at_least_one(self, "T")
        _check_switches(self)


@dataclass
class ALCfg:
    """The augmented Lagrangian both players solve with: ``GraspSolverCfg.al``."""

    _prefix: ClassVar[str] = "al."
    rho0: float = 1.0
    rho_factor: float = 10.0
    rho_max: float = 1e8
    rel_improvement: float = 1e-2  #: AL stop on relative improvement of the violation
    inner_iters: int = 30  #: L-BFGS iterations per AL step
    inner_solver: str = "batched"  #: both players' inner solver: 'batched' (the default;
    #: g4g_torch.optim.batched_lbfgs, one L-BFGS per sample: a grasp does not depend on the other
    #: grasps of its batch, bitwise in float64 with ATEN_CPU_CAPABILITY=default) or 'torch' (the
    #: design's reference: torch.optim.LBFGS over the batch's summed objective, one line search,
    #: history and stop test for the batch). Measured (experiments/engine/): on the validate split,
    #: 'dro' success within one grasp in 40 of torch's on Barrett, Allegro and ShadowHand and 7.5
    #: points above on LEAP; at batch 256 6 to 7 % faster on Allegro / ShadowHand / LEAP, 50 %
    #: slower on Barrett (tools/bench_engine.py --batches 1,256, game, cube_small)
    screen_margin: Optional[float] = 3e-3  #: the sparse inner solves of both players look for the
    #: violated pairs among those within this (m) of violation at a cached state, screened again
    #: per sample once a Lipschitz bound on the change reaches it (exact: the same terms and
    #: gradients; g4g_torch.game.screen); None: among all pairs at every evaluation

    def __post_init__(self):
        _check_at_least_one(self, "inner_iters")
        if self.inner_solver not in ("batched", "torch"):
            raise ValueError(f"{self._prefix}inner_solver must be 'batched' or 'torch', got {self.inner_solver!r}")
        check_margin(self.screen_margin, f"{self._prefix}screen_margin")
        _check_switches(self)


@dataclass
class Player1Cfg:
    """Player 1 (the hand): ``GraspSolverCfg.p1``."""

    _prefix: ClassVar[str] = "p1."
    W: int = 100  #: Player 1's outer AL steps
    C_tol: float = 1e-5  #: Player 1's violation tolerance (m)
    inner_iters: Optional[int] = None  #: Player 1's L-BFGS iterations per AL step. None: al.inner_iters,
    #: capped at the hand config's ``solver.p1_inner_iters`` where it has one (the shipped Allegro: 20;
    #: docs/departures.md; measured at commit 15c9398); GraspSolver.cfg holds the value used
    min_outer: int = 4  #: Player 1's outer steps before the relative-improvement stop applies (at
    #: rho = 1 the penalty is too small to move millimetre violations, so an earlier test would stop
    #: every sample at once; docs/departures.md, "The augmented Lagrangian's schedule")
    escape_points: Optional[int] = 32  #: Player 1's inner solves take each escape's min over
    #: the points closest to the hand at it (conservative; the violations stay exact); None: all
    escape_margin: float = 1e-4  #: Player 1's blocks penetrate the moved object by at least this (m),
    #: beyond Player 2's tolerance p2.phi_tol (the paper: 0). Measured (experiments/game_report.py at commit 15c9398, 6
    #: objects x 3 grasps per hand, 32-start certificate): stalls 12 -> 3 of 18 on barrett, and the
    #: median escape |delta / eps| 2.437 -> 2.324 (barrett), 2.256 -> 2.182 (allegro), 2.362 -> 2.338
    #: (shadow), 2.449 -> 2.307 (leap)
    rescue_scale: Optional[float] = 10.0  #: Player 1 solves a sample that ended penetrating the
    #: object by more than 0.1 mm again from its start, with its violations weighed this many times
    #: more, and keeps the less penetrating answer; None: never (the paper). At rho_0 = 1 the penalty is weak against J, and a link can thread through the
    #: sparse cloud during the first outer step and stay there (its clearance has a stationary
    #: point on the link's axis). Measured (experiments/compare.py, D(R,O)'s 10 validate objects
    #: x 10 grasps per hand, same seeds, None -> 10): the game's 'infeasible' games 5 / 10 / 52 /
    #: 2 -> 3 / 1 / 0 / 2 % and its 'strict' success 82 / 63 / 14 / 68 -> 84 / 71 / 18 / 66 %
    #: (barrett / allegro / shadow / leap)

    def __post_init__(self):
        _check_at_least_one(self, "W")
        if self.inner_iters is not None and int(self.inner_iters) < 1:
            raise ValueError(f"{self._prefix}inner_iters must be >= 1 or None, got {self.inner_iters!r}")
        if self.rescue_scale is not None and not float(self.rescue_scale) > 0:
            raise ValueError(f"{self._prefix}rescue_scale must be > 0 or None, got {self.rescue_scale!r}")
        _check_switches(self)


@dataclass
class Player2Cfg:
    """Player 2 (the object's escape twist delta): ``GraspSolverCfg.p2``."""

    _prefix: ClassVar[str] = "p2."
    W: int = 100  #: Player 2's outer AL steps
    phi_tol: float = 1e-5  #: Player 2's violation tolerance (m)
    min_outer: int = 4  #: Player 2's outer steps before the relative-improvement stop applies
    starts: int = 4  #: Player 2's multi-start twists. Measured on 24 Player1 grasps (barrett;
    #: cube_small, cylinder_can, mug; experiments/p2_starts.py at commit 15c9398): the median escape found was
    #: 0.0187 / 0.0189 / 0.0193 / 0.0190 / 0.0190 with 1 / 2 / 4 / 8 / 64 starts, at
    #: 39 / 60 / 68 / 117 / 792 ms per grasp.
    eps_rotation: float = 0.01  #: Player 2's box on the rotation part of delta (rad)
    eps_translation: float = 0.005  #: Player 2's box on the translation part of delta (m)

    def __post_init__(self):
        _check_at_least_one(self, "W", "starts")
        _check_switches(self)

    @property
    def eps(self):
        """The box on delta, (rotation x 3, translation x 3)."""
        return [self.eps_rotation] * 3 + [self.eps_translation] * 3


#: the nested groups of GraspSolverCfg: field name -> class
GROUPS = {"ibr": IBRCfg, "al": ALCfg, "p1": Player1Cfg, "p2": Player2Cfg}


@dataclass
class GraspSolverCfg:
    _prefix: ClassVar[str] = ""
    method: str = "game"  #: 'game' (Algorithm 1) or 'player1' (Eq. baseline-player1)
    num_points: int = 512  #: object points per grasp (N)
    jitter_rotation: float = 0.2  #: init jitter (rad)
    jitter_translation: float = 0.01  #: init jitter (m)
    device: str = "cpu"
    dtype: str = "float32"  #: 'float32' or 'float64'. Measured (experiments/game_report.py at commit 15c9398, 6 objects,
    #: 288 grasps per hand on barrett, allegro, shadow, 96 on leap; 32-start float64 certificate):
    #: the median escape float64 -> float32 was 0.0177 -> 0.0178 / 0.0169 -> 0.0169 / 0.0189 ->
    #: 0.0180 / 0.0175 -> 0.0168; g4g bench (3 objects): 21 / 5 / 16 / 25 % less time per grasp
    #: (barrett / allegro / shadow / leap; docs/departures.md; commit 15c9398)
    threads: Optional[int] = 1  #: torch CPU threads during a solve (restored after); None: leave as is.
    #: The tensors are small, so one thread is faster than several on a CPU.
    tune_malloc: bool = True  #: on a CPU, raise glibc's mmap and trim thresholds for this process
    #: (:func:`g4g_torch.util.runtime.tune_malloc`) when the solver is built: freed tensors are reused
    #: instead of page-faulted in again. Measured (g4g bench, barrett, batch 32, cube_small, one
    #: worker): 0.759 -> 0.731 s per grasp (docs/departures.md; commit 15c9398). False: leave it as it is
    ibr: IBRCfg = field(default_factory=IBRCfg)  #: the game's rounds and thresholds
    al: ALCfg = field(default_factory=ALCfg)  #: both players' augmented Lagrangian
    p1: Player1Cfg = field(default_factory=Player1Cfg)  #: Player 1 (the hand)
    p2: Player2Cfg = field(default_factory=Player2Cfg)  #: Player 2 (the object's escape)

    def __post_init__(self):
        if self.method not in ("game", "player1"):
            raise ValueError(f"method must be 'game' or 'player1', got {self.method!r}")
        if self.dtype not in ("float32", "float64"):
            raise ValueError(f"dtype must be 'float32' or 'float64', got {self.dtype!r}")
        _check_at_least_one(self, "num_points")
        _check_switches(self)
        for name, cls in GROUPS.items():
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"{name} must be a {cls.__name__}, got {type(getattr(self, name)).__name__} "
                                 f"{getattr(self, name)!r} (set single fields with dotted keys: "
                                 f"GraspSolverCfg.replace(**{{'{name}.<field>': value}}))")

    def replace(self, **changes) -> "GraspSolverCfg":
        """A copy with ``changes`` applied; a key is a top-level field (``dtype``, or a whole group:
        ``p1=Player1Cfg(...)``) or a group's field, dotted (``"p1.rescue_scale"``):

            cfg.replace(**{"ibr.T": 5, "p1.rescue_scale": None, "dtype": "float64"})

        Every group is copied (the copy shares no mutable part with ``self``) and checked again.
        ValueError naming the key for one that is no field (the keys of the former flat config
        and their new names: :data:`g4g_torch.solver.options.RENAMED`)."""
        top = {f.name for f in fields(self) if f.init}
        grouped = {g: {} for g in GROUPS}
        plain = {}
        for key, value in changes.items():
            group, dot, name = key.partition(".")
            if dot and group in GROUPS and name in {f.name for f in fields(GROUPS[group]) if f.init}:
                grouped[group][name] = value
            elif not dot and key in top:
                plain[key] = value
            else:
                raise ValueError(f"{key!r} is not a GraspSolverCfg field (a group's field is dotted: "
                                 f"{', '.join(g + '.' for g in GROUPS)})")
        for g, kw in grouped.items():
            if g in plain:
                if kw:
                    raise ValueError(f"{g!r} and {g}.{next(iter(kw))!r} both given: give the group or its fields")
                continue
            plain[g] = dataclasses.replace(getattr(self, g), **kw)
        return dataclasses.replace(self, **plain)

    def p1_settings(self) -> ALSettings:
        al, p1 = self.al, self.p1
        return ALSettings(tol=p1.C_tol, rel_improvement=al.rel_improvement, max_outer=p1.W, rho0=al.rho0,
                          rho_factor=al.rho_factor, rho_max=al.rho_max,
                          inner_iters=al.inner_iters if p1.inner_iters is None else int(p1.inner_iters),
                          min_outer=p1.min_outer, inner=al.inner_solver)

    def p2_settings(self) -> ALSettings:
        al, p2 = self.al, self.p2
        return ALSettings(tol=p2.phi_tol, rel_improvement=al.rel_improvement, max_outer=p2.W, rho0=al.rho0,
                          rho_factor=al.rho_factor, rho_max=al.rho_max, inner_iters=al.inner_iters,
                          min_outer=p2.min_outer, inner=al.inner_solver)
