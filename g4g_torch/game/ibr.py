"""Iterated best response (paper Algorithm 1), batched, with per-sample stop rules.

Round t: Player 1 answers delta^{t-1}, then Player 2 attacks x_R^t. Per sample the game stops at

* ``converged``: |delta^t| < eps (a firm grasp: Player 2 finds no escape);
* ``cycle``: delta alternates, delta^t close to delta^{t-2} and pointing away from delta^{t-1}
  (Fig. converge-analysis b);
* ``stalled``: no progress, |delta^t - delta^{t-1}| < eps' (the twist itself stopped changing).
  The paper tests the change of the norm; that stops every game whose escape jumps between
  corners of the eps box (equal norms, new directions), which is when the game is still being
  played. ``stall_on_norm=True`` restores the paper's test;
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
    eps_prime: float = 1e-5  #: no-progress threshold on the change of |delta|
    cycle_cos: float = 0.9  #: cos(delta^t, delta^{t-2}) above this ...
    cycle_anti_cos: float = 0.0  #: ... and cos(delta^t, delta^{t-1}) below this: a cycle
    stall_on_norm: bool = False  #: the paper's no-progress test on | |delta^t| - |delta^{t-1}| |
    memory: int = 1  #: Player 1 blocks the escapes of this many past rounds at once (the paper: 1)
    block_candidates: int = 1  #: escapes per round Player 1 blocks: Player 2's best start only
    #: (the paper: 1), or up to this many of its starts' distinct collision-free end twists
    warm_start: bool = False  #: Player 1 starts each round from its last multipliers of the
    #: nominal and self pairs and its last penalties (the paper: mu_0 = 0, rho_0 every solve)
    warm_rho_divisor: float = 1.0  #: ... with those penalties divided by this (at least rho_0)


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
        nominal_tol: float = 1e-4, normals: Optional[Tensor] = None) -> IBROutcome:
    """Play the game for a batch.

    Args:
        p1, p2: the players.
        state: box bounds and initial rotations of the batch.
        omega0: (B, D) initial omega_R.
        points: (B, N, 3) object points; centre: (B, 3) object centre.
        on_round: called with (t, stats) after each round (e.g. a TensorBoard logger).
        nominal_tol: penetration (m) below which a Player-1 iterate counts as free of it.
        normals: (B, N, 3) the points' outward normals (zeros for interior points), for Player 1's
            ``escape_leading``; None: not used.
    """
    B = omega0.shape[0]
    dev, dt = omega0.device, omega0.dtype
    omega = omega0.detach().clone()
    delta = torch.zeros(B, 6, dtype=dt, device=dev)
    delta_2 = torch.zeros(B, 6, dtype=dt, device=dev)  # delta^{t-2}
    C = max(1, settings.block_candidates)
    memory = torch.zeros(B, max(1, settings.memory) * C, 6, dtype=dt, device=dev)  # last escapes, newest first
    status = torch.full((B,), RUNNING, dtype=torch.long, device=dev)
    rounds = torch.zeros(B, dtype=torch.long, device=dev)
    best_omega = omega.clone()
    best_delta = torch.full((B, 6), float("nan"), dtype=dt, device=dev)
    best_key = torch.full((B,), float("inf"), dtype=dt, device=dev)
    best_round = torch.zeros(B, dtype=torch.long, device=dev)
    trace = torch.full((settings.T, B), float("nan"), dtype=dt, device=dev)
    log: List[Dict[str, object]] = []
    p1_mu: Optional[Tensor] = None  # (B, P0) Player 1's multipliers of the nominal and self pairs
    p1_rho: Optional[Tensor] = None  # (B,) and its penalties, for warm starts
    p1_stiff = torch.zeros(B, dtype=torch.bool, device=dev)  # Player 1 had to rescue them last round
    for t in range(1, settings.T + 1):
        idx = torch.nonzero(status == RUNNING).flatten()
        if idx.numel() == 0:
            break
        t0 = time.perf_counter()
        sub = state.subset(idx)
        blocked = memory[idx] if settings.memory > 1 or C > 1 else delta[idx]
        kw = {}
        if settings.warm_start and p1_mu is not None:
            kw["warm"] = (p1_mu[idx], (p1_rho[idx] / settings.warm_rho_divisor).clamp_min(p1.settings.rho0))
        if normals is not None:
            kw["normals"] = normals[idx]
        if getattr(p1, "rescue_predict", False) and t > 1:
            kw["stiff"] = p1_stiff[idx]
        r1 = p1.solve(sub, omega[idx], points[idx], centre[idx], blocked, **kw)
        if getattr(r1, "stiff", None) is not None:
            p1_stiff[idx] = r1.stiff
        if settings.warm_start and getattr(r1, "mu", None) is not None:
            if p1_mu is None:
                p1_mu = torch.zeros(B, p1.num_fixed_constraints(points.shape[1]), dtype=dt, device=dev)
                p1_rho = torch.ones(B, dtype=dt, device=dev)
            p1_mu[idx] = r1.mu[:, : p1_mu.shape[1]]
            p1_rho[idx] = r1.rho
        omega[idx] = r1.omega
        trans, rot, q = sub.pose(r1.omega)
        with torch.no_grad():
            ps = p1.hand(trans, rot, q)
            f, groups = p1.terms(sub, r1.omega, points[idx], centre[idx], delta[idx])
        r2 = p2.solve(p1.hand, ps, points[idx], centre[idx])
        d_new = r2.delta
        n_new = d_new.norm(dim=1)
        n_old = delta[idx].norm(dim=1)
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
        change = (n_new - n_old).abs() if settings.stall_on_norm else (d_new - delta[idx]).norm(dim=1)
        stall = (~conv) & feasible & (change < settings.eps_prime)
        st[stall & (st == RUNNING)] = Status.STALLED
        if t == settings.T:
            st[st == RUNNING] = Status.MAX_ROUNDS
        status[idx] = st
        delta_2[idx] = delta[idx]
        delta[idx] = d_new
        if C > 1 and getattr(r2, "candidates", None) is not None:
            new = r2.candidates[:, :C]
            if new.shape[1] < C:
                new = torch.cat([new, new.new_zeros(new.shape[0], C - new.shape[1], 6)], dim=1)
        else:
            new = torch.cat([d_new.unsqueeze(1), d_new.new_zeros(d_new.shape[0], C - 1, 6)], dim=1)
        memory[idx] = torch.cat([new, memory[idx, :-C]], dim=1)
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
