"""A batched augmented-Lagrangian solver whose inner problems L-BFGS solves.

Per-sample state is kept here: the multipliers ``mu`` (B, P), the penalties ``rho`` (B,), the
convergence masks and the last iterate of each sample. The inner solver is
``settings.inner``:

- ``"batched"`` (the default): :func:`g4g_torch.optim.batched_lbfgs`, one L-BFGS per sample
  with its own history, line search and stop test, so a sample's answer does not depend on the
  other samples of its batch;
- ``"torch"``: the design's reference, one ``torch.optim.LBFGS`` over the summed objective of
  the batch (one line search, one curvature history and one stop test shared by all samples).

For inequality constraints ``C(w) <= 0`` the caller supplies ``g = max(C, 0)`` (B, P), and

    L_rho = f + mu . g + rho / 2 * g . g                          (paper Sec. IV-A)

with ``mu_0 = 0``, ``rho_0 = 1``; after each inner solve ``mu <- mu + rho * g`` and
``rho <- rho_factor * rho`` (capped at ``rho_max``). A sample stops when its violation
``max(g)`` falls below ``tol``, when the relative improvement of the violation falls below
``rel_improvement`` (tested from outer step ``min_outer`` on: at rho = 1 the penalty is too
small against millimetre-scale violations to move them, so an early test would stop every
sample at once), or after ``max_outer`` outer steps.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Tuple

import torch
from torch import Tensor

from g4g_torch.optim.lbfgs import LBFGSCfg, batched_lbfgs

__all__ = ["ALSettings", "ALResult", "SparseViolations", "augmented_lagrangian"]


@dataclass(frozen=True)
class ALSettings:
    tol: float = 1e-5  #: violation tolerance (C_tol or phi_tol), in the constraint's units (m)
    rel_improvement: float = 1e-2  #: stop when the violation improves by less than this fraction
    max_outer: int = 100  #: W1 / W2
    rho0: float = 1.0  #: initial penalty
    rho_factor: float = 10.0  #: penalty growth per outer step
    rho_max: float = 1e8  #: numerical cap on the penalty
    inner_iters: int = 30  #: L-BFGS iterations per inner solve
    inner: str = "batched"  #: inner solver: 'batched' (per-sample L-BFGS) or 'torch' (torch.optim.LBFGS)
    history_size: int = 10  #: L-BFGS memory
    omega_clip: Optional[float] = 4.0  #: |omega| is clipped to this before each inner solve
    #: (None: never). A squashed variable driven deep into the sigmoid's tail has a vanishing
    #: gradient, and the penalty can then no longer pull it back; at 4 the sigmoid still has
    #: 1.8 % of its slope at 0 and spans 98 % of the box.
    min_outer: int = 4  #: outer steps (rho grown to rho0 * factor^(min_outer-1)) before the
    #: relative-improvement test applies, so that a still-small penalty does not stop a sample
    feasible_stop_min_outer: bool = False  #: the stop on violation < tol also waits for
    #: ``min_outer`` outer steps (the paper: a feasible sample stops at once, even when its
    #: inner solve ran out of iterations before its objective converged)
    constraint_scale: float = 1.0  #: the violations enter L_rho (and the multiplier update) in
    #: units of 1 / constraint_scale: 1e3 measures metres in millimetres, so that rho_0 = 1 is
    #: not negligible against millimetre violations. Tolerances stay in the caller's units.


@dataclass
class ALResult:
    omega: Tensor  #: (B, D) solution (the last iterate of each sample)
    f: Tensor  #: (B,) objective at the solution
    violation: Tensor  #: (B,) max constraint violation at the solution
    outer_steps: Tensor  #: (B,) outer steps taken
    mu_norm: Tensor  #: (B,) |mu| at the end
    rho: Tensor  #: (B,) penalty at the end
    fevals: int  #: objective evaluations (whole batch)
    mu: Optional[Tensor] = None  #: (B, P) multipliers at the end (to warm-start a related solve)
    rescued: int = 0  #: samples that a second, stiffer solve replaced (Player 1's rescue)
    stiff: Optional[Tensor] = None  #: (B,) bool, Player 1's ``rescue_predict``: the rows whose
    #: solve with the plain weights ended inside the object (to be solved stiff at once next time)


@dataclass
class SparseViolations:
    """Violations g (b, P) >= 0 given by their nonzero entries, for an inner stand-in.

    Columns ``[0, P - tail.shape[1])`` are zero except at the entries ``(rows, cols)``, which
    hold ``values`` (an entry listed twice counts twice: list each once); the last
    ``tail.shape[1]`` columns are the dense ``tail``. The penalty of L_rho then costs O(S)
    instead of O(b P), with the same value and gradient as the dense g.
    """

    rows: Tensor  #: (S,) long, sample of each entry (into the stand-in's sub-batch)
    cols: Tensor  #: (S,) long, column of each entry
    values: Tensor  #: (S,) the violations there
    tail: Tensor  #: (b, P_tail) dense trailing columns


ObjectiveFn = Callable[[Tensor, Tensor], Tuple[Tensor, Tensor]]


def augmented_lagrangian(fn: ObjectiveFn, omega0: Tensor, settings: ALSettings,
                         active: Optional[Tensor] = None, f_min: Optional[float] = None,
                         fn_inner: Optional[ObjectiveFn] = None,
                         on_outer: Optional[Callable[[Tensor, Tensor], None]] = None,
                         mu0: Optional[Tensor] = None, rho_init: Optional[Tensor] = None,
                         min_outer: Optional[int] = None, scale: Optional[Tensor] = None) -> ALResult:
    """Minimise f(w) subject to g(w) = 0 (g >= 0 are the clipped violations), per sample.

    Each outer step runs one L-BFGS on the samples still running only, so a few slow samples
    do not make the whole batch pay for their evaluations.

    Args:
        fn: (w (b, D), idx (b,) sample indices) -> (f (b,), g (b, P)) with g >= 0.
        omega0: (B, D) start.
        settings: tolerances and schedule.
        active: (B,) bool, samples to solve (others are returned unchanged).
        f_min: a known lower bound of f (0 for J); a sample that starts feasible at f = f_min
            has nothing to do and is skipped.
        fn_inner: a cheaper stand-in for ``fn`` inside the inner solves (same shapes, or its g
            as :class:`SparseViolations`); the multipliers, violations and stop tests always
            use ``fn``.
        on_outer: called with (w (b, D), idx (b,)) before each inner solve, e.g. to refresh
            what ``fn_inner`` restricts itself to.
        mu0: (B, P') initial multipliers of the first P' <= P constraints (the rest, and all
            by default, start at 0: the paper's mu_0); with ``rho_init`` (B,), the initial
            penalties (default ``settings.rho0``), a solve continues from the multipliers of a
            related one (a warm start; constraints appended since then start at 0).
        min_outer: overrides ``settings.min_outer`` (a warm start's penalty is already grown).
        scale: (B,) per-sample factors on ``settings.constraint_scale`` (None: 1 for all).
    Returns:
        :class:`ALResult`.
    """
    B = omega0.shape[0]
    dev, dt = omega0.device, omega0.dtype
    omega = omega0.detach().clone()
    all_idx = torch.arange(B, device=dev)
    with torch.no_grad():
        f0, g0 = fn(omega, all_idx)
    P = g0.shape[1]
    mu = torch.zeros(B, P, dtype=dt, device=dev)
    if mu0 is not None:
        if mu0.dim() != 2 or mu0.shape[0] != B or mu0.shape[1] > P:
            raise ValueError(f"mu0 must have shape ({B}, P') with P' <= {P}, got {tuple(mu0.shape)}")
        mu[:, : mu0.shape[1]] = mu0.detach().to(dtype=dt, device=dev)
    if rho_init is not None:
        rho = rho_init.detach().to(dtype=dt, device=dev).reshape(B).clone()
    else:
        rho = torch.full((B,), settings.rho0, dtype=dt, device=dev)
    m_outer = settings.min_outer if min_outer is None else int(min_outer)
    running = torch.ones(B, dtype=torch.bool, device=dev) if active is None else active.clone()
    steps = torch.zeros(B, dtype=torch.long, device=dev)
    viol = g0.max(dim=1).values if P else torch.zeros(B, dtype=dt, device=dev)
    last_f, last_v = f0.detach().clone(), viol.clone()
    fevals = 0
    cs_all = None if scale is None else scale.detach().to(dtype=dt, device=dev).reshape(B) * settings.constraint_scale
    cs = float(settings.constraint_scale)
    if f_min is not None:  # feasible and at the lower bound of f: nothing to do
        running &= ~((viol < settings.tol) & (f0 <= f_min))
    for k in range(settings.max_outer):
        idx = torch.nonzero(running).flatten()
        if idx.numel() == 0:
            break
        w0 = omega[idx]
        if settings.omega_clip is not None:
            w0 = w0.clamp(-settings.omega_clip, settings.omega_clip)
        mu_k, rho_k = mu[idx], rho[idx]
        if cs_all is not None:
            cs = cs_all[idx]
        if on_outer is not None:
            with torch.no_grad():
                on_outer(w0, idx)
        inner = fn_inner or fn

        memo = [None, None]  # the last ``rows`` object and its views: the inner solver passes the
        # same rows tensor until its active set changes, and the players cache by the idx object

        def lagrangian(w, rows):
            """L_rho (b,) of the rows ``rows`` (positions in ``idx``) at w (b, D)."""
            if memo[0] is not rows:
                memo[0], memo[1] = rows, (idx[rows], mu_k[rows], rho_k[rows], cs if cs_all is None else cs[rows])
            sub, mu_r, rho_r, cs_r = memo[1]
            f, g = inner(w, sub)
            if isinstance(g, SparseViolations):
                v = g.values * (cs_r if cs_all is None else cs_r[g.rows])
                t = g.tail * (cs_r if cs_all is None else cs_r.unsqueeze(1))
                head = P - t.shape[1]
                pen = torch.zeros_like(f).index_add(0, g.rows, mu_r[g.rows, g.cols] * v
                                                    + 0.5 * rho_r[g.rows] * v * v)
                return f + pen + (mu_r[:, head:] * t).sum(1) + 0.5 * rho_r * (t * t).sum(1)
            g = g * (cs_r if cs_all is None else cs_r.unsqueeze(1))
            return f + (mu_r * g).sum(1) + 0.5 * rho_r * (g * g).sum(1)

        if settings.inner == "batched":
            res = batched_lbfgs(lagrangian, w0, LBFGSCfg(max_iter=settings.inner_iters,
                                                         history_size=settings.history_size))
            fevals += res.fevals
            w = res.x
        elif settings.inner == "torch":
            w = w0.clone().requires_grad_(True)
            opt = torch.optim.LBFGS([w], lr=1.0, max_iter=settings.inner_iters, history_size=settings.history_size,
                                    line_search_fn="strong_wolfe", tolerance_grad=1e-12, tolerance_change=1e-14)
            rows_all = torch.arange(idx.numel(), device=dev)

            def closure():
                nonlocal fevals
                opt.zero_grad()
                loss = lagrangian(w, rows_all).sum()
                loss.backward()
                fevals += 1
                return loss

            opt.step(closure)
        else:
            raise ValueError(f"ALSettings.inner: {settings.inner!r} is not 'batched' or 'torch'")
        cs_rows = cs if cs_all is None else cs.unsqueeze(1)
        with torch.no_grad():
            w_new = w.detach()
            bad = ~torch.isfinite(w_new).all(1)
            w_new[bad] = w0[bad]
            omega[idx] = w_new
            f, g = fn(w_new, idx)
            fevals += 1
            v = g.max(dim=1).values if P else torch.zeros_like(f)
            steps[idx] += 1
            last_f[idx], last_v[idx] = f, v
            mu[idx] = mu_k + rho_k.unsqueeze(1) * (g * cs_rows)
            rho[idx] = (rho_k * settings.rho_factor).clamp(max=settings.rho_max)
            rel = (viol[idx] - v) / viol[idx].clamp_min(torch.finfo(v.dtype).tiny)
            feasible = v < settings.tol
            if settings.feasible_stop_min_outer and k + 1 < m_outer:
                feasible = feasible & (f <= (f_min if f_min is not None else -float("inf")))
            done = feasible | (steps[idx] >= settings.max_outer)
            if k + 1 >= m_outer:
                done |= rel < settings.rel_improvement
            viol[idx] = v
            running[idx[done]] = False
    return ALResult(omega=omega, f=last_f, violation=last_v, outer_steps=steps,
                    mu_norm=mu.norm(dim=1), rho=rho, fevals=fevals, mu=mu)
