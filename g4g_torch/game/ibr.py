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
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

import torch
from torch import Tensor

from g4g_torch.game.players import Player1, Player2, RobotState
from g4g_torch.game.status import RUNNING, STATUS_NAMES, Status

__all__ = ["IBRSettings", "IBROutcome", "ibr", "STATUS_NAMES"]


@dataclass(frozen=True)
class IBRSettings:
    T: int = 10  #: maximum rounds
    eps: float = 1e-3  #: firm-grasp threshold on |delta|
    eps_prime: float = 1e-5  #: no-progress threshold on the change of delta
    cycle_cos: float = 0.9  #: cos(delta^t, delta^{t-2}) above this ...
    cycle_anti_cos: float = 0.0  #: ... and cos(delta^t, delta^{t-1}) below this: a cycle
    memory: int = 1  #: Player 1 blocks the escapes of this many past rounds at once (the paper: 1)


@dataclass
class IBROutcome:
    omega: Tensor  #: (B, D) the best iterate
    delta: Tensor  #: (B, 6) Player 2's escape against it
    status: Tensor  #: (B,) a :class:`~g4g_torch.game.status.Status` code (index into STATUS_NAMES)
    rounds: Tensor  #: (B,) rounds played
    best_round: Tensor  #: (B,) round of the returned iterate
    delta_trace: Tensor  #: (T, B) |delta^t| per round (NaN after a sample stopped)
    log: List[Dict[str, object]] = field(default_factory=list)  #: per-round statistics


def _cos(a: Tensor, b: Tensor) -> Tensor:
    return (a * b).sum(1) / (a.norm(dim=1) * b.norm(dim=1)).clamp_min(torch.finfo(a.dtype).tiny)


def ibr(p1: Player1, p2: Player2, state: RobotState, omega0: Tensor, points: Tensor, centre: Tensor,
        settings: IBRSettings = IBRSettings(), on_round: Optional[Callable[[int, Dict], None]] = None,
        nominal_tol: float = 1e-4) -> IBROutcome:
    """Play the game for a batch.

    Args:
        p1, p2: the players.
        state: box bounds and initial rotations of the batch.
        omega0: (B, D) initial omega_R.
        points: (B, N, 3) object points; centre: (B, 3) object centre.
        on_round: called with (t, stats) after each round (e.g. a TensorBoard logger).
        nominal_tol: penetration (m) below which a Player-1 iterate counts as free of it.
    """
    B = omega0.shape[0]
    dev, dt = omega0.device, omega0.dtype
    omega = omega0.detach().clone()
    delta = torch.zeros(B, 6, dtype=dt, device=dev)
    delta_2 = torch.zeros(B, 6, dtype=dt, device=dev)  # delta^{t-2}
    memory = torch.zeros(B, max(1, settings.memory), 6, dtype=dt, device=dev)  # last escapes, newest first
    status = torch.full((B,), RUNNING, dtype=torch.long, device=dev)
    rounds = torch.zeros(B, dtype=torch.long, device=dev)
    best_omega = omega.clone()
    best_delta = torch.full((B, 6), float("nan"), dtype=dt, device=dev)
    best_key = torch.full((B,), float("inf"), dtype=dt, device=dev)
    best_round = torch.zeros(B, dtype=torch.long, device=dev)
    trace = torch.full((settings.T, B), float("nan"), dtype=dt, device=dev)
    log: List[Dict[str, object]] = []
    for t in range(1, settings.T + 1):
        idx = torch.nonzero(status == RUNNING).flatten()
        if idx.numel() == 0:
            break
        t0 = time.perf_counter()
        sub = state.subset(idx)
        blocked = memory[idx] if settings.memory > 1 else delta[idx]
        r1 = p1.solve(sub, omega[idx], points[idx], centre[idx], blocked)
        omega[idx] = r1.omega
        trans, rot, q = sub.pose(r1.omega)
        with torch.no_grad():
            ps = p1.hand(trans, rot, q)
            f, groups = p1.terms(sub, r1.omega, points[idx], centre[idx], delta[idx])
        r2 = p2.solve(p1.hand, ps, points[idx], centre[idx])
        d_new = r2.delta
        n_new = d_new.norm(dim=1)
        rounds[idx] = t
        trace[t - 1, idx] = n_new
        # best iterate: penetration-free first, then smallest escape
        pen = groups["nominal"].max(dim=1).values if groups["nominal"].shape[1] else torch.zeros_like(f)
        key = n_new + (pen > nominal_tol).to(dt) * (10.0 + pen)
        better = key < best_key[idx]
        bi = idx[better]
        best_key[bi] = key[better]
        best_omega[bi] = r1.omega[better]
        best_delta[bi] = d_new[better]
        best_round[bi] = t
        # stop rules
        st = torch.full_like(idx, RUNNING)
        feasible = getattr(r2, "feasible", None)
        if feasible is None:
            feasible = torch.ones_like(n_new, dtype=torch.bool)
        conv = (n_new < settings.eps) & feasible
        st[conv] = Status.CONVERGED
        st[~feasible] = Status.INFEASIBLE
        if t >= 3:
            cyc = (~conv) & feasible & (_cos(d_new, delta_2[idx]) > settings.cycle_cos) & \
                  (_cos(d_new, delta[idx]) < settings.cycle_anti_cos)
            st[cyc & (st == RUNNING)] = Status.CYCLE
        stall = (~conv) & feasible & ((d_new - delta[idx]).norm(dim=1) < settings.eps_prime)
        st[stall & (st == RUNNING)] = Status.STALLED
        if t == settings.T:
            st[st == RUNNING] = Status.MAX_ROUNDS
        status[idx] = st
        delta_2[idx] = delta[idx]
        delta[idx] = d_new
        memory[idx] = torch.cat([d_new.unsqueeze(1), memory[idx, :-1]], dim=1)
        stats = {
            "round": t,
            "active": int(idx.numel()),
            "idx": idx.detach().cpu(),  #: (b,) the samples played this round (the rows of the per-sample entries)
            "delta_norm": n_new.detach().cpu(),
            "J": f.detach().cpu(),
            "violation_nominal": pen.detach().cpu(),
            "violation_self": (groups["self"].max(dim=1).values if groups["self"].shape[1]
                               else torch.zeros_like(f)).detach().cpu(),
            "violation_escape": (groups["escape"][:, 0] if "escape" in groups else torch.zeros_like(f)).detach().cpu(),
            "p1_mu_norm": r1.mu_norm.detach().cpu(), "p1_rho": r1.rho.detach().cpu(),
            "p2_mu_norm": r2.mu_norm.detach().cpu(), "p2_rho": r2.rho.detach().cpu(),
            "p1_fevals": r1.fevals, "p2_fevals": r2.fevals, "p1_rescued": int(getattr(r1, "rescued", 0)),
            "frac_converged": float((status == Status.CONVERGED).double().mean()),
            "frac_cycle": float((status == Status.CYCLE).double().mean()),
            "seconds": time.perf_counter() - t0,
            "trace_all": trace[t - 1].detach().cpu(),
        }
        log.append(stats)
        if on_round is not None:
            on_round(t, stats)
    return IBROutcome(omega=best_omega, delta=torch.nan_to_num(best_delta, nan=0.0), status=status, rounds=rounds,
                      best_round=best_round, delta_trace=trace, log=log)
