"""GraspSolver: the two-player game (or the Player1 baseline) for B grasps of one object.

    from g4g_torch.solver import GraspSolver, GraspSolverCfg
    solver = GraspSolver("allegro", GraspSolverCfg(method="game"))
    result = solver.solve(ObjectModel.builtin("mug"), num_grasps=16, seed=0)
"""
from __future__ import annotations

import copy
import math
import time
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import torch

from g4g_torch.hand.model import HandModel
from g4g_torch.game.ibr import STATUS_NAMES, GameBatch, IBRSettings, ibr, ibr_stream
from g4g_torch.game.init import InitSettings, back_off, grasp_clouds, init_noise, initial_poses, rotation_window
from g4g_torch.objects import ObjectModel
from g4g_torch.game.players import Player1, Player2, RobotState
from g4g_torch.util.runtime import tune_malloc
from g4g_torch.util.se3 import matrix_to_quaternion, quaternion_to_matrix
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
        if self.cfg.p1.inner_iters is None and cap is not None:  # the hand's default (a copy of cfg)
            self.cfg = self.cfg.replace(**{"p1.inner_iters": min(int(cap), int(self.cfg.al.inner_iters))})
        p1, p2 = self.cfg.p1, self.cfg.p2
        self.player1 = Player1(hand, self.cfg.p1_settings(), escape_points=p1.escape_points,
                               escape_margin=p1.escape_margin, rescue_scale=p1.rescue_scale,
                               screen_margin=self.cfg.al.screen_margin)
        self.player2 = Player2(p2.eps, self.cfg.p2_settings(), starts=p2.starts,
                               screen_margin=self.cfg.al.screen_margin)

    def _ibr_settings(self) -> IBRSettings:
        ibr = self.cfg.ibr
        return IBRSettings(T=ibr.T, eps=ibr.eps, eps_prime=ibr.eps_prime)

    @property
    def dtype(self):
        return self.hand.dtype

    @property
    def device(self):
        return self.hand.device

    def prepare(self, obj: ObjectModel, num_grasps: int, seed: int, with_normals: bool = False,
                first_index: int = 0, init=None):
        """Object clouds, bounds and initial omega_R for a batch: (points (B, N, 3), centre (B, 3),
        state, omega0 (B, D)), and with ``with_normals`` the points' outward normals (B, N, 3) last
        (the same draws either way).

        Grasp k of the batch is grasp ``first_index + k`` of ``seed``: its cloud and its start come
        from its own generator (:func:`~g4g_torch.game.init.grasp_generator`), so they do not
        depend on the batch size.

        ``init`` (a warm start): a dict, or an object such as a :class:`GraspResult`, with
        ``root_pos`` (3,) / (B, 3), ``root_quat`` (wxyz, (4,) / (B, 4)) and ``joint_angles``
        ((M,) / (B, M), clamped into the limits), in the object's frame: the start is that
        configuration (no PCA placement, jitter or back-off), the windows centred on it (a dict
        may narrow them: ``translation_window`` m, ``rotation_window`` rad, ``joint_window`` rad
        about each joint, within its limits); None (default): the paper's initialisation."""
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
        B, M = num_grasps, hand.dof
        warm = init
        if init is not None:  # warm start from a given configuration
            start = []
            for key, n in (("root_pos", 3), ("root_quat", 4), ("joint_angles", M)):
                v = init.get(key) if isinstance(init, dict) else getattr(init, key, None)
                v = None if v is None else torch.as_tensor(v).detach().to(device=dev, dtype=dt)
                if v is None or v.shape[-1:] != (n,) or v.reshape(-1, n).shape[0] not in (1, B) or \
                        not torch.isfinite(v).all():
                    raise ValueError(f"{hand.name}: warm start init[{key!r}] must be finite with shape ({n},) or "
                                     f"({B}, {n}), got {None if v is None else tuple(v.shape)}")
                start.append(v.reshape(-1, n).expand(B, n).clone())
            trans, R0 = start[0], quaternion_to_matrix(start[1])
            q0 = torch.minimum(torch.maximum(start[2], hand.lower), hand.upper)
        else:
            init = InitSettings(jitter_rotation=cfg.jitter_rotation, jitter_translation=cfg.jitter_translation)
            trans, R0, q0, approach = initial_poses(hand, points, centre, axes, init, init_noise(gens, init))
            trans = back_off(hand, trans, R0, q0, points, approach)
        tw = hand.config.init.translation_window
        rw = rotation_window(hand, dt, dev)
        for key in ("translation_window", "rotation_window", "joint_window"):
            v = warm.get(key) if isinstance(warm, dict) else None
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{hand.name}: warm start init[{key!r}] must be a positive number or None, got {v!r}")
        if warm is not None:  # a warm start may narrow the windows (its own keys, in m and rad)
            if isinstance(warm, dict) and warm.get("translation_window") is not None:
                tw = float(warm["translation_window"])
            if isinstance(warm, dict) and warm.get("rotation_window") is not None:
                rw = torch.as_tensor(warm["rotation_window"], dtype=dt, device=dev).expand(3).clamp(max=math.pi)
        q_lo, q_hi = hand.lower.expand(B, M), hand.upper.expand(B, M)
        if isinstance(warm, dict) and warm.get("joint_window") is not None:
            jw = float(warm["joint_window"])
            q_lo = torch.maximum(q_lo, torch.minimum(q0 - jw, hand.upper - 2 * jw))
            q_hi = torch.minimum(q_hi, torch.maximum(q0 + jw, hand.lower + 2 * jw))
        lower = torch.cat([trans - tw, (-rw).expand(B, 3), q_lo], dim=1)
        upper = torch.cat([trans + tw, rw.expand(B, 3), q_hi], dim=1)
        state = RobotState(R0=R0, lower=lower, upper=upper)
        x0 = torch.cat([trans, torch.zeros(B, 3, dtype=dt, device=dev), q0], dim=1)
        omega0 = state.omega(x0)
        if with_normals:
            return points, centre.expand(B, 3).contiguous(), state, omega0, normals
        return points, centre.expand(B, 3).contiguous(), state, omega0

    def solve(self, obj: ObjectModel, num_grasps: int = 8, seed: int = 0,
              on_round: Optional[Callable[[int, Dict], None]] = None, first_index: int = 0,
              init=None) -> GraspResult:
        """Synthesise ``num_grasps`` grasps of ``obj``: grasps ``first_index`` ..
        ``first_index + num_grasps - 1`` of ``seed``. A grasp depends on (obj, seed, its index)
        only, not on how many others share the call (with the default ``al.inner_solver='batched'``).

        ``init``: warm-start every grasp from this configuration (see :meth:`prepare`), e.g. the
        previous :class:`GraspResult` or the hand's current state in the object's frame."""
        if num_grasps < 1:
            raise ValueError(f"num_grasps must be >= 1, got {num_grasps}")
        return self._with_threads(self._solve_units, [(obj, seed, first_index, num_grasps)], on_round, init)[0]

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
        return self._with_threads(self._solve_units, units, on_round)

    def _with_threads(self, fn, *args):
        """fn(*args) with torch's thread count set to ``cfg.threads`` (restored after)."""
        threads = torch.get_num_threads()
        if self.cfg.threads is not None:
            torch.set_num_threads(int(self.cfg.threads))
        try:
            return fn(*args)
        finally:
            torch.set_num_threads(threads)

    def _solve_units(self, units, on_round, init=None) -> List[GraspResult]:
        t0 = time.perf_counter()
        preps = [self.prepare(obj, int(num), int(seed), first_index=int(first), init=init)
                 for obj, seed, first, num in units]
        points = torch.cat([p[0] for p in preps])
        centre = torch.cat([p[1] for p in preps])
        state = RobotState(R0=torch.cat([p[2].R0 for p in preps]), lower=torch.cat([p[2].lower for p in preps]),
                           upper=torch.cat([p[2].upper for p in preps]))
        omega0 = torch.cat([p[3] for p in preps])
        B = points.shape[0]
        if self.cfg.method == "game":
            out = ibr(self.player1, self.player2, state, omega0, points, centre, self._ibr_settings(),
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
        seconds = time.perf_counter() - t0
        out, lo = [], 0
        for (obj, seed, first, num) in units:
            s = slice(lo, lo + int(num))
            lo += int(num)
            out.append(self._unit_result(obj, seed, first, state.subset(s), omega[s],
                                         delta[s], status[s], rounds[s], points[s], centre[s], seconds, log))
        return out

    def _unit_result(self, obj, seed, first, state, omega, delta, status, rounds, points, centre, seconds,
                     log) -> GraspResult:
        """The :class:`GraspResult` of one unit's rows (omega (b, D), delta (b, 6), status names)."""
        with torch.no_grad():
            trans, rot, q = state.pose(omega)
            f, groups = self.player1.terms(state, omega, points, centre, None)
        cpu = lambda x: x.detach().cpu()  # noqa: E731
        quat = matrix_to_quaternion(rot)
        nominal = groups["nominal"].max(dim=1).values
        self_v = groups["self"].max(dim=1).values if groups["self"].shape[1] else torch.zeros_like(nominal)
        return GraspResult(
            robot=self.hand.name, object_name=obj.name, joint_names=list(self.hand.joint_names),
            root_pos=cpu(trans), root_quat=cpu(quat), joint_angles=cpu(q),
            status=list(status), rounds=cpu(rounds), delta=cpu(delta), delta_norm=cpu(delta.norm(dim=1)),
            J=cpu(f), violation={"nominal": cpu(nominal), "self": cpu(self_v)},
            seconds=seconds, points_seed=int(seed), object_points=cpu(points), log=log,
            first_index=int(first))

    def solve_stream(self, units: Iterable[Tuple[ObjectModel, int, int, int]], capacity: int,
                     on_unit: Callable[[int, GraspResult], None],
                     on_round: Optional[Callable[[int, Dict], None]] = None) -> None:
        """Continuous batching: the games of many (object, seed, first_index, num) units on
        ``capacity`` slots. When a game ends, its slot takes the next grasp of the queue (units
        are prepared only when the queue reaches them), so the batch never drains while grasps
        wait. ``on_unit(i, result)`` is called as soon as all grasps of unit i have ended (units
        complete in any order). A grasp is the same as in :meth:`solve` of its unit alone (with the default
        ``al.inner_solver='batched'``). A result's ``seconds`` is its grasps' share of the wall time
        (each step's time split evenly over the games it played), its ``log`` is empty.

        The Player1 baseline plays no rounds: its units are solved in packs of at most
        ``capacity`` grasps (a unit is never split), each pack in one solve."""
        if isinstance(capacity, bool) or not isinstance(capacity, int) or capacity < 1:
            raise ValueError(f"solve_stream: capacity must be a positive int, got {capacity!r}")
        if self.cfg.method == "game":
            self._with_threads(self._stream_game, iter(units), capacity, on_unit, on_round)
        else:
            self._with_threads(self._stream_packs, iter(units), capacity, on_unit, on_round)

    def _stream_packs(self, units, capacity, on_unit, on_round):
        pack, size, i = [], 0, 0
        for u in units:
            if len(u) != 4 or int(u[3]) < 1:
                raise ValueError(f"solve_stream: a unit is (object, seed, first_index, num >= 1), got {u!r}")
            if pack and size + int(u[3]) > capacity:
                self._emit_pack(pack, i - len(pack), on_unit, on_round)
                pack, size = [], 0
            pack.append(u)
            size += int(u[3])
            i += 1
        if pack:
            self._emit_pack(pack, i - len(pack), on_unit, on_round)

    def _emit_pack(self, pack, first_i, on_unit, on_round):
        results = self._solve_units(pack, on_round)
        total = sum(int(u[3]) for u in pack)
        for j, (u, res) in enumerate(zip(pack, results)):
            res.seconds = res.seconds * int(u[3]) / total
            res.log = []
            on_unit(first_i + j, res)

    def _stream_game(self, units, capacity, on_unit, on_round):
        pending: Dict[int, dict] = {}  # unit index -> its prepared rows and the results so far
        queue = {"unit": None, "row": 0, "num": 0, "i": -1, "next_key": 0}
        key_unit: Dict[int, Tuple[int, int]] = {}  # game key -> (unit index, row)

        def next_unit():
            u = next(units, None)
            if u is None:
                return False
            if len(u) != 4 or int(u[3]) < 1:
                raise ValueError(f"solve_stream: a unit is (object, seed, first_index, num >= 1), got {u!r}")
            obj, seed, first, num = u[0], int(u[1]), int(u[2]), int(u[3])
            t0 = time.perf_counter()
            points, centre, state, omega0 = self.prepare(obj, num, seed, first_index=first)
            queue["i"] += 1
            dt = omega0.dtype
            pending[queue["i"]] = dict(
                unit=(obj, seed, first, num), points=points, centre=centre, state=state, omega0=omega0,
                omega=omega0.clone(), delta=torch.zeros(num, 6, dtype=dt, device=omega0.device),
                status=[None] * num, rounds=torch.zeros(num, dtype=torch.long), left=num,
                seconds=time.perf_counter() - t0)
            queue["unit"], queue["row"], queue["num"] = queue["i"], 0, num
            return True

        def take(k):
            rows = []  # (unit index, row)
            while len(rows) < k:
                if queue["unit"] is None or queue["row"] >= queue["num"]:  # (the unit may be done and gone)
                    if not next_unit():
                        break
                ui, num = queue["unit"], queue["num"]
                n = min(k - len(rows), num - queue["row"])
                rows += [(ui, r) for r in range(queue["row"], queue["row"] + n)]
                queue["row"] += n
            if not rows:
                return None
            parts = {}
            for ui, r in rows:
                parts.setdefault(ui, []).append(r)
            keys = []
            for ui, rs in parts.items():
                for r in rs:
                    key_unit[queue["next_key"]] = (ui, r)
                    keys.append(queue["next_key"])
                    queue["next_key"] += 1
            cat = lambda name: torch.cat([pending[ui][name][rs] for ui, rs in parts.items()])  # noqa: E731
            st = [pending[ui]["state"].subset(torch.tensor(rs, device=self.device)) for ui, rs in parts.items()]
            state = RobotState(R0=torch.cat([x.R0 for x in st]), lower=torch.cat([x.lower for x in st]),
                               upper=torch.cat([x.upper for x in st]))
            return GameBatch(state=state, omega0=cat("omega0"), points=cat("points"), centre=cat("centre"),
                             keys=torch.tensor(keys, dtype=torch.long, device=self.device))

        def finish(end):
            done = []
            for j, key in enumerate(end.keys.tolist()):
                ui, r = key_unit.pop(key)
                p = pending[ui]
                p["omega"][r], p["delta"][r] = end.omega[j], end.delta[j]
                p["status"][r] = STATUS_NAMES[int(end.status[j])]
                p["rounds"][r] = int(end.rounds[j])
                p["left"] -= 1
                if p["left"] == 0:
                    done.append(ui)
            for ui in done:
                p = pending.pop(ui)
                obj, seed, first, num = p["unit"]
                on_unit(ui, self._unit_result(obj, seed, first, p["state"], p["omega"], p["delta"], p["status"],
                                              p["rounds"], p["points"], p["centre"], p["seconds"], []))

        def charge(step, stats):
            share = stats["seconds"] / max(1, stats["active"])
            for key in stats["keys"].tolist():
                ui = key_unit.get(key, (None,))[0]
                if ui is not None:
                    pending[ui]["seconds"] += share
            if on_round is not None:
                on_round(step, stats)

        # on_round (the charge of a step's time) comes before the step's finished games
        ibr_stream(self.player1, self.player2, take, finish, capacity, self._ibr_settings(), on_round=charge)
