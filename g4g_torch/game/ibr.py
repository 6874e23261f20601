"""Iterated best response (paper Algorithm 1), batched, with per-sample stop rules.

Round t: Player 1 answers delta^{t-1}, then Player 2 attacks x_R^t. Per sample the game stops at

* ``converged``: |delta^t| < eps (a firm grasp: Player 2 finds no escape);
* ``cycle``: delta alternates, delta^t close to delta^{t-2} and pointing away from delta^{t-1}
  (Fig. converge-analysis b);
* ``stalled``: no progress, |delta^t - delta^{t-1}| < eps' (the twist itself stopped changing).
  The paper tests the change of the norm; that stops every game whose escape jumps between
  corners of the eps box (equal norms, new directions), which is when the game is still being
  played (docs/departures.md);
* ``max_rounds``: T rounds played;
* ``infeasible``: Player 2 found no collision-free start at all: Player 1's grasp penetrates the
  object, so delta = 0 says nothing about firmness (it is not counted as converged).

The best iterate of each sample (the hand state with the smallest escape among the rounds whose
Player-1 solution is free of penetration, else the least penetrating) is what is returned.

Continuous batching (:func:`ibr_stream`): the game runs on a fixed number of slots. A slot whose
game ends gives its result back and takes the next game from a queue at the next round, so the
batch never drains while games are queued. Each game counts its own rounds, and with per-sample
players (the default ``al.inner_solver="batched"``) a game's result does not depend on when it entered or on
what shares its rounds. :func:`ibr` is the stream of one batch, all of it admitted at round 1.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, fields
from typing import Callable, Dict, List, Optional

import torch
from torch import Tensor

from g4g_torch.game.players import Player1, Player2, RobotState
from g4g_torch.game.status import RUNNING, STATUS_NAMES, Status
from g4g_torch.util.se3 import matrix_to_quaternion

__all__ = ["IBRSettings", "IBROutcome", "GameBatch", "GameEnd", "ibr", "ibr_stream", "STATUS_NAMES"]


@dataclass(frozen=True)
class IBRSettings:
    T: int = 10  #: maximum rounds
    eps: float = 1e-3  #: firm-grasp threshold on |delta|
    eps_prime: float = 1e-5  #: no-progress threshold on the change of delta
    cycle_cos: float = 0.9  #: cos(delta^t, delta^{t-2}) above this ...
    cycle_anti_cos: float = 0.0  #: ... and cos(delta^t, delta^{t-1}) below this: a cycle


@dataclass
class IBROutcome:
    omega: Tensor  #: (B, D) the best iterate
    delta: Tensor  #: (B, 6) Player 2's escape against it
    status: Tensor  #: (B,) a :class:`~g4g_torch.game.status.Status` code (index into STATUS_NAMES)
    rounds: Tensor  #: (B,) rounds played
    best_round: Tensor  #: (B,) round of the returned iterate
    delta_trace: Tensor  #: (T, B) |delta^t| per round (NaN after a sample stopped)
    log: List[Dict[str, object]] = field(default_factory=list)  #: per-round statistics


_FREE = -2  #: the status of a slot that holds no game


@dataclass
class GameBatch:
    """New games for free slots (k rows), as handed to :func:`ibr_stream` by its ``take``."""

    state: RobotState  #: k rows (any dataclass of batch-first tensors with ``pose``)
    omega0: Tensor  #: (k, D) initial omega_R
    points: Tensor  #: (k, N, 3) object points (N the same for every game of a stream)
    centre: Tensor  #: (k, 3) object centres
    keys: Tensor  #: (k,) long, the caller's ids of the games


@dataclass
class GameEnd:
    """Finished games (b rows), as handed to ``finish`` by :func:`ibr_stream`."""

    keys: Tensor  #: (b,) long, the ids given in :class:`GameBatch`
    omega: Tensor  #: (b, D) the best iterate
    delta: Tensor  #: (b, 6) Player 2's escape against it (0 where none was found)
    status: Tensor  #: (b,) Status codes
    rounds: Tensor  #: (b,) rounds played
    best_round: Tensor  #: (b,) round of the returned iterate
    trace: Tensor  #: (b, T) |delta^t| per round (NaN after the game stopped)


def _rows(state, idx: Tensor):
    """The rows ``idx`` of a dataclass of batch-first tensors (a :class:`RobotState`)."""
    return type(state)(**{f.name: getattr(state, f.name)[idx] for f in fields(state)})


def _cos(a: Tensor, b: Tensor) -> Tensor:
    return (a * b).sum(1) / (a.norm(dim=1) * b.norm(dim=1)).clamp_min(torch.finfo(a.dtype).tiny)


def ibr(p1: Player1, p2: Player2, state: RobotState, omega0: Tensor, points: Tensor, centre: Tensor,
        settings: IBRSettings = IBRSettings(), on_round: Optional[Callable[[int, Dict], None]] = None,
        nominal_tol: float = 1e-4, capacity: Optional[int] = None) -> IBROutcome:
    """Play the game for a batch.

    Args:
        p1, p2: the players.
        state: box bounds and initial rotations of the batch.
        omega0: (B, D) initial omega_R.
        points: (B, N, 3) object points; centre: (B, 3) object centre.
        on_round: called with (t, stats) after each round (e.g. a TensorBoard logger).
        nominal_tol: penetration (m) below which a Player-1 iterate counts as free of it.
        capacity: games played at once (None: all B). With fewer, a finished game's slot takes
            the next game of the batch (:func:`ibr_stream`).
    """
    B = omega0.shape[0]
    dev, dt = omega0.device, omega0.dtype
    cap = B if capacity is None else int(capacity)
    if cap < 1:
        raise ValueError(f"ibr: capacity must be >= 1, got {capacity}")
    keys = torch.arange(B, device=dev)
    nxt = [0]

    def take(k):
        lo, hi = nxt[0], min(B, nxt[0] + k)
        nxt[0] = hi
        if hi <= lo:
            return None
        r = keys[lo:hi]
        return GameBatch(_rows(state, r), omega0[r], points[r], centre[r], r)

    out = IBROutcome(omega=omega0.detach().clone(), delta=torch.zeros(B, 6, dtype=dt, device=dev),
                     status=torch.full((B,), RUNNING, dtype=torch.long, device=dev),
                     rounds=torch.zeros(B, dtype=torch.long, device=dev),
                     best_round=torch.zeros(B, dtype=torch.long, device=dev),
                     delta_trace=torch.full((settings.T, B), float("nan"), dtype=dt, device=dev))

    def finish(end: GameEnd):
        k = end.keys
        out.omega[k], out.delta[k], out.status[k] = end.omega, end.delta, end.status
        out.rounds[k], out.best_round[k] = end.rounds, end.best_round
        out.delta_trace[:, k] = end.trace.transpose(0, 1)

    def logged(t, stats):
        trace_all = torch.full((B,), float("nan"), dtype=stats["delta_norm"].dtype)
        trace_all[stats["keys"]] = stats["delta_norm"]
        stats["idx"], stats["trace_all"] = stats["keys"], trace_all
        out.log.append(stats)
        if on_round is not None:
            on_round(t, stats)

    ibr_stream(p1, p2, take, finish, cap, settings, logged, nominal_tol)
    return out


def ibr_stream(p1: Player1, p2: Player2, take: Callable[[int], Optional[GameBatch]],
               finish: Callable[[GameEnd], None], capacity: int, settings: IBRSettings = IBRSettings(),
               on_round: Optional[Callable[[int, Dict], None]] = None, nominal_tol: float = 1e-4) -> int:
    """Play games from a queue on ``capacity`` slots, refilling a slot when its game ends.

    Before each round, ``take(k)`` is asked for up to k new games (k the free slots) and returns
    a :class:`GameBatch` or None (the queue is empty: it is not asked again). Each round plays
    one best response of every running game, each at its own round t; games that stop are
    handed to ``finish`` as a :class:`GameEnd` in the round they stop (after ``on_round``), and their slots are free
    for the next round. Returns the number of rounds played.

    ``on_round(step, stats)``: per-game entries of ``stats`` are rows of the games played in
    that step, ``stats["keys"]`` their ids and ``stats["rounds"]`` their own round numbers.
    """
    C, T = int(capacity), settings.T
    slot: Dict[str, Tensor] = {}
    state_cls = None
    exhausted, step, taken, n_conv, n_cyc = False, 0, 0, 0, 0
    while True:
        # ---- refill the free slots ----
        if not exhausted:
            free = (torch.nonzero(slot["status"] != RUNNING).flatten() if slot
                    else None)
            k = C if free is None else int(free.numel())
            if k:
                nb = take(k)
                if nb is None or nb.keys.numel() == 0:
                    exhausted = True
                else:
                    n = int(nb.keys.numel())
                    if n > k:
                        raise ValueError(f"ibr_stream: take({k}) returned {n} games")
                    if not slot:
                        state_cls = type(nb.state)
                        dev, dt = nb.omega0.device, nb.omega0.dtype
                        D, N = nb.omega0.shape[1], nb.points.shape[1]
                        slot = {f"state.{f.name}": getattr(nb.state, f.name).new_zeros(
                                    (C,) + tuple(getattr(nb.state, f.name).shape[1:])) for f in fields(nb.state)}
                        slot.update(
                            omega=torch.zeros(C, D, dtype=dt, device=dev), points=torch.zeros(C, N, 3, dtype=dt, device=dev),
                            centre=torch.zeros(C, 3, dtype=dt, device=dev), keys=torch.full((C,), -1, dtype=torch.long, device=dev),
                            delta=torch.zeros(C, 6, dtype=dt, device=dev), delta_2=torch.zeros(C, 6, dtype=dt, device=dev),
                            status=torch.full((C,), _FREE, dtype=torch.long, device=dev),
                            rounds=torch.zeros(C, dtype=torch.long, device=dev), best_omega=torch.zeros(C, D, dtype=dt, device=dev),
                            best_delta=torch.zeros(C, 6, dtype=dt, device=dev), best_key=torch.zeros(C, dtype=dt, device=dev),
                            best_round=torch.zeros(C, dtype=torch.long, device=dev),
                            trace=torch.zeros(C, T, dtype=dt, device=dev))
                        free = torch.arange(C, device=dev)
                    if nb.points.shape[1:] != slot["points"].shape[1:]:
                        raise ValueError(f"ibr_stream: every game needs {slot['points'].shape[1]} object points, "
                                         f"got {nb.points.shape[1]}")
                    s = free[:n]
                    for f in fields(nb.state):
                        slot[f"state.{f.name}"][s] = getattr(nb.state, f.name)
                    slot["omega"][s] = nb.omega0.detach()
                    slot["best_omega"][s] = nb.omega0.detach()
                    slot["points"][s], slot["centre"][s], slot["keys"][s] = nb.points, nb.centre, nb.keys
                    for name in ("delta", "delta_2", "rounds", "best_round"):
                        slot[name][s] = 0
                    slot["best_delta"][s] = float("nan")
                    slot["best_key"][s] = float("inf")
                    slot["trace"][s] = float("nan")
                    slot["status"][s] = RUNNING
                    taken += n
        if not slot:
            return 0
        idx = torch.nonzero(slot["status"] == RUNNING).flatten()
        if idx.numel() == 0:
            if exhausted:
                return step
            continue
        step += 1
        t0 = time.perf_counter()
        sub = state_cls(**{f.name: slot[f"state.{f.name}"][idx] for f in fields(state_cls)})
        omega_i, pts, cen = slot["omega"][idx], slot["points"][idx], slot["centre"][idx]
        delta_i, delta2_i = slot["delta"][idx], slot["delta_2"][idx]
        t = slot["rounds"][idx] + 1  # (b,) each game's own round
        r1 = p1.solve(sub, omega_i, pts, cen, delta_i)  # Player 1 blocks the last escape (the paper)
        slot["omega"][idx] = r1.omega
        trans, rot, q = sub.pose(r1.omega)
        with torch.no_grad():
            ps = p1.hand(trans, rot, q)
            f, groups = p1.terms(sub, r1.omega, pts, cen, delta_i)
        r2 = p2.solve(p1.hand, ps, pts, cen)
        d_new = r2.delta
        n_new = d_new.norm(dim=1)
        slot["rounds"][idx] = t
        slot["trace"][idx, t - 1] = n_new
        # best iterate: penetration-free first, then smallest escape
        pen = groups["nominal"].max(dim=1).values if groups["nominal"].shape[1] else torch.zeros_like(f)
        key = n_new + (pen > nominal_tol).to(n_new.dtype) * (10.0 + pen)
        better = key < slot["best_key"][idx]
        bi = idx[better]
        slot["best_key"][bi] = key[better]
        slot["best_omega"][bi] = r1.omega[better]
        slot["best_delta"][bi] = d_new[better]
        slot["best_round"][bi] = t[better]
        # stop rules, per game at its own round
        st = torch.full_like(idx, RUNNING)
        feasible = getattr(r2, "feasible", None)
        if feasible is None:
            feasible = torch.ones_like(n_new, dtype=torch.bool)
        conv = (n_new < settings.eps) & feasible
        st[conv] = Status.CONVERGED
        st[~feasible] = Status.INFEASIBLE
        cyc = (t >= 3) & (~conv) & feasible & (_cos(d_new, delta2_i) > settings.cycle_cos) & \
              (_cos(d_new, delta_i) < settings.cycle_anti_cos)
        st[cyc & (st == RUNNING)] = Status.CYCLE
        stall = (~conv) & feasible & ((d_new - delta_i).norm(dim=1) < settings.eps_prime)
        st[stall & (st == RUNNING)] = Status.STALLED
        st[(t >= T) & (st == RUNNING)] = Status.MAX_ROUNDS
        slot["status"][idx] = st
        slot["delta_2"][idx] = delta_i
        slot["delta"][idx] = d_new
        n_conv += int((st == Status.CONVERGED).sum())
        n_cyc += int((st == Status.CYCLE).sum())
        stats = {
            "round": step,
            "active": int(idx.numel()),
            "keys": slot["keys"][idx].detach().cpu(),  #: (b,) the games played this step (the rows of the per-game entries)
            "rounds": t.detach().cpu(),  #: (b,) each game's own round
            #: (b, 7 + M) Player 1's answer this round: base xyz, quaternion wxyz, joints
            "qpos": torch.cat([trans, matrix_to_quaternion(rot), q], dim=1).detach().cpu(),
            "delta_norm": n_new.detach().cpu(),
            "J": f.detach().cpu(),
            "violation_nominal": pen.detach().cpu(),
            "violation_self": (groups["self"].max(dim=1).values if groups["self"].shape[1]
                               else torch.zeros_like(f)).detach().cpu(),
            "violation_escape": (groups["escape"][:, 0] if "escape" in groups else torch.zeros_like(f)).detach().cpu(),
            "p1_mu_norm": r1.mu_norm.detach().cpu(), "p1_rho": r1.rho.detach().cpu(),
            "p2_mu_norm": r2.mu_norm.detach().cpu(), "p2_rho": r2.rho.detach().cpu(),
            "p1_fevals": r1.fevals, "p2_fevals": r2.fevals, "p1_rescued": int(getattr(r1, "rescued", 0)),
            "frac_converged": n_conv / max(taken, 1),
            "frac_cycle": n_cyc / max(taken, 1),
            "seconds": time.perf_counter() - t0,
        }
        if on_round is not None:
            on_round(step, stats)
        ended = idx[st != RUNNING]
        if ended.numel():
            finish(GameEnd(keys=slot["keys"][ended].clone(), omega=slot["best_omega"][ended].clone(),
                           delta=torch.nan_to_num(slot["best_delta"][ended], nan=0.0), status=slot["status"][ended].clone(),
                           rounds=slot["rounds"][ended].clone(), best_round=slot["best_round"][ended].clone(),
                           trace=slot["trace"][ended].clone()))
