"""Batched L-BFGS: ``B`` independent unconstrained minimisations solved side by side.

Why not ``torch.optim.LBFGS``
-----------------------------
``torch.optim.LBFGS`` optimises *one* objective. Handing it a batch of problems means summing
them into ``F(x) = sum_k f_k(x_k)``, and then every sample shares

- one line search: a single step length ``t`` for all samples, chosen so that the *sum*
  satisfies the Wolfe conditions; one badly scaled sample shrinks everybody's step;
- one curvature history: the pairs ``(s, y)`` and the scaling ``gamma = s'y / y'y`` mix all
  samples, so the quasi-Newton direction of sample ``k`` depends on the others;
- one stop test: the batch stops when the *summed* loss stops changing or the *largest*
  gradient entry over the batch is small, so samples are under- or over-solved.

A sample's answer therefore depends on which other samples share its batch. This module runs
the same algorithm (the two-loop recursion, the strong-Wolfe bracketing/zoom line search with
cubic interpolation, the stop tests of ``torch.optim.LBFGS``) *per sample*, fully vectorised:
every sample has its own history, step length, line-search state and stop test, and the only
operations that look across the batch are the ``nonzero`` calls that decide which rows still
need an evaluation. Finished samples are dropped from the working set, so they stop costing
evaluations.

Batch independence holds exactly as long as ``fun`` itself treats its rows independently
(row-wise operations; no reductions or matrix products across rows): in float64 on CPU the
result for a sample is then bitwise the one obtained by solving it alone.

Shapes: ``B`` samples in the call, ``b`` rows still active, ``n`` variables, ``m`` history pairs.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial
from typing import Callable, Optional, Tuple

import torch
from torch import Tensor

__all__ = ["LBFGSCfg", "LBFGSResult", "BatchedLBFGS", "batched_lbfgs"]

#: ``fun(x, idx) -> f``: x (b, n) with ``requires_grad``, idx (b,) long sample indices, f (b,).
Objective = Callable[[Tensor, Tensor], Tensor]

_LINE_SEARCHES = ("armijo", "strong_wolfe", "fixed")


@dataclass(frozen=True)
class LBFGSCfg:
    """Settings of :func:`batched_lbfgs`; every test and limit applies per sample.

    Attributes:
        max_iter: iterations (direction + line search) per sample.
        history_size: number ``m`` of curvature pairs ``(s, y)`` kept per sample.
        tolerance_grad: a sample stops (converged) when ``max|g| <= tolerance_grad``.
        tolerance_change: a sample stops (converged) when ``|f_k - f_{k-1}| < tolerance_change``,
            when ``max|t d| <= tolerance_change``, or when the directional derivative
            ``g'd > -tolerance_change``; the strong-Wolfe zoom also stops when its bracket is
            shorter than this (measured as ``|t_hi - t_lo| * max|d|``).
        line_search: ``"strong_wolfe"`` (per-sample bracketing + zoom with cubic interpolation,
            a port of ``torch.optim.lbfgs._strong_wolfe``) or ``"fixed"`` (all of
            ``step_scales`` in one batched call; per sample the largest step meeting strong
            Wolfe, else the largest meeting Armijo, else the one with the lowest f).
        step_scales: step lengths, relative to the initial step, tried by ``"fixed"``.
        c1: sufficient-decrease (Armijo) constant.
        c2: curvature constant of the strong Wolfe condition ``|g_t'd| <= c2 |g_0'd|``.
        max_ls: evaluations per iteration after the first trial step (``"strong_wolfe"``),
            as ``max_ls`` of ``torch.optim.lbfgs._strong_wolfe``.
    """

    max_iter: int = 30
    history_size: int = 10
    tolerance_grad: float = 1e-12
    tolerance_change: float = 1e-14
    line_search: str = "armijo"
    step_scales: tuple = (1.0, 0.5, 0.25, 0.1, 0.01)
    c1: float = 1e-4
    c2: float = 0.9
    max_ls: int = 25


@dataclass
class LBFGSResult:
    """Outcome of :func:`batched_lbfgs`, rows in the order of ``x0``.

    Attributes:
        x: (B, n) per sample the iterate with the lowest f seen (for the monotone strong-Wolfe
            search: the last accepted iterate). Always finite when ``x0`` is.
        f: (B,) ``fun`` at ``x``.
        iters: (B,) long, iterations that took a line search, per sample.
        fevals: number of batched calls of ``fun`` (each on the rows active at that moment).
        converged: (B,) bool, stopped by a tolerance test, not by ``max_iter`` or by the
            non-finite guard.
    """

    x: Tensor
    f: Tensor
    iters: Tensor
    fevals: int
    converged: Tensor


# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------


def _eval(fun: Objective, x: Tensor, idx: Tensor) -> Tuple[Tensor, Tensor]:
    """Values and gradients of ``fun`` at the rows ``x``.

    Args:
        fun: the objective, ``fun(x, idx) -> f``.
        x: (b, n) points, any grad state.
        idx: (b,) long, the caller's sample indices of the rows.

    Returns:
        f (b,) detached, g (b, n) = d f_k / d x_k, exact per row because the rows are
        independent problems: the gradient of ``f.sum()`` w.r.t. row k is that of ``f_k``.
    """
    with torch.enable_grad():
        xr = x.detach().requires_grad_(True)
        f = fun(xr, idx)
        if not isinstance(f, Tensor) or f.shape != (x.shape[0],):
            got = tuple(f.shape) if isinstance(f, Tensor) else type(f).__name__
            raise ValueError(f"fun(x, idx) must return a tensor of shape ({x.shape[0]},), got {got}")
        g = None
        if f.requires_grad:
            (g,) = torch.autograd.grad(f.sum(), xr, allow_unused=True)
        if g is None:
            g = torch.zeros_like(x)
    return f.detach(), g.detach()


def _dot(a: Tensor, b: Tensor) -> Tensor:
    """Row-wise inner product: (..., n), (..., n) -> (...)."""
    return (a * b).sum(-1)


def _sanitize(f: Tensor, g: Tensor) -> Tuple[Tensor, Tensor]:
    """Non-finite evaluations become ``f = +inf, g = 0``: never accepted, never interpolated.

    Args:
        f: (...,) values. g: (..., n) gradients.
    """
    bad = ~(torch.isfinite(f) & torch.isfinite(g).all(-1))
    f = torch.where(bad, torch.full_like(f, float("inf")), f)
    g = torch.where(bad.unsqueeze(-1), torch.zeros_like(g), g)
    return f, g


def _cubic_interpolate(x1: Tensor, f1: Tensor, g1: Tensor, x2: Tensor, f2: Tensor, g2: Tensor,
                       lo: Tensor, hi: Tensor) -> Tensor:
    """Minimiser of the cubic through (x1, f1, g1), (x2, f2, g2), clamped to [lo, hi].

    Element-wise port of ``torch.optim.lbfgs._cubic_interpolate``; all arguments (b,).
    Falls back to the midpoint of [lo, hi] when the cubic has no minimiser (as torch does) and,
    in addition, when the interpolant is not finite (e.g. an end point with f = inf).
    """
    d1 = g1 + g2 - 3 * (f1 - f2) / (x1 - x2)
    d2_square = d1 ** 2 - g1 * g2
    has_min = d2_square >= 0
    d2 = torch.where(has_min, d2_square, torch.zeros_like(d2_square)).sqrt()
    min_pos = torch.where(
        x1 <= x2,
        x2 - (x2 - x1) * ((g2 + d2 - d1) / (g2 - g1 + 2 * d2)),
        x1 - (x1 - x2) * ((g1 + d2 - d1) / (g1 - g2 + 2 * d2)),
    )
    t = torch.minimum(torch.maximum(min_pos, lo), hi)
    mid = (lo + hi) / 2.0
    return torch.where(has_min & torch.isfinite(t), t, mid)


def _two_loop(g: Tensor, S: Tensor, Y: Tensor, rho: Tensor, count: Tensor, h_diag: Tensor) -> Tensor:
    """L-BFGS direction ``d = -H g`` per sample by the two-loop recursion.

    Args:
        g: (b, n) gradients.
        S, Y: (b, m, n) steps and gradient changes, the newest pair in slot ``m - 1``; a
            sample with ``count`` pairs holds them in slots ``m - count .. m - 1``.
        rho: (b, m) ``1 / y's`` per slot.
        count: (b,) long, valid pairs per sample.
        h_diag: (b,) initial inverse-Hessian scale ``gamma = s'y / y'y`` of the newest pair.

    Returns:
        d: (b, n). Invalid slots are skipped with ``where`` (not multiplied by zero), so a
        sample's direction is computed exactly as with a history of its own length.
    """
    m = S.shape[1]
    q = g.neg()
    al = [None] * m
    for j in range(m - 1, -1, -1):
        valid = (m - j) <= count
        a = _dot(S[:, j], q) * rho[:, j]
        al[j] = a
        q = torch.where(valid.unsqueeze(-1), q - a.unsqueeze(-1) * Y[:, j], q)
    r = q * h_diag.unsqueeze(-1)
    for j in range(m):
        valid = (m - j) <= count
        be = _dot(Y[:, j], r) * rho[:, j]
        r = torch.where(valid.unsqueeze(-1), r + (al[j] - be).unsqueeze(-1) * S[:, j], r)
    return r


def _sel(mask: Tensor, a: Tensor, b: Tensor) -> Tensor:
    """``where(mask, a, b)`` with a (b,) mask broadcast over trailing dims."""
    while mask.dim() < a.dim():
        mask = mask.unsqueeze(-1)
    return torch.where(mask, a, b)


# ----------------------------------------------------------------------------------------------
# line searches
# ----------------------------------------------------------------------------------------------

_BRACKET, _ZOOM, _DONE = 0, 1, 2


def _strong_wolfe(fun: Objective, x: Tensor, idx: Tensor, t: Tensor, d: Tensor, f: Tensor, g: Tensor,
                  gtd: Tensor, search: Tensor, cfg: LBFGSCfg) -> Tuple[Tensor, Tensor, Tensor, int]:
    """Per-sample strong-Wolfe line search (bracketing, then zoom with cubic interpolation).

    A vectorised port of ``torch.optim.lbfgs._strong_wolfe``: each sample runs the same state
    machine on its own; every round evaluates, in one batched call, only the samples that still
    need a trial point.

    Args:
        fun: the objective. x: (b, n) current points. idx: (b,) caller indices.
        t: (b,) initial trial steps. d: (b, n) directions. f: (b,) f(x). g: (b, n) grad f(x).
        gtd: (b,) ``g'd`` (< 0 for searching rows). search: (b,) bool, rows to search; the
            others return ``t = 0, f, g``.
        cfg: settings (c1, c2, max_ls, tolerance_change).

    Returns:
        t (b,), f_new (b,), g_new (b, n) at ``x + t d``, and the number of batched calls.
    """
    c1, c2, max_ls, tol = cfg.c1, cfg.c2, cfg.max_ls, cfg.tolerance_change
    zero = torch.zeros_like(f)
    d_norm = d.abs().amax(-1)

    phase = torch.where(search, torch.full_like(idx, _BRACKET), torch.full_like(idx, _DONE))
    ls_iter = torch.zeros_like(idx)
    t = t.clone()
    # last evaluation at t
    f_new, g_new, gtd_new = f.clone(), g.clone(), gtd.clone()
    # previous bracketing point
    t_prev, f_prev, g_prev, gtd_prev = zero, f, g, gtd
    # bracket [b0, b1]; the answer is the low end; non-searching rows answer (0, f, g)
    b0_t, b0_f, b0_g, b0_gtd = zero, f, g, gtd
    b1_t, b1_f, b1_g, b1_gtd = zero, f, g, gtd
    low1 = torch.zeros_like(search)  # low end is b1
    insuf = torch.zeros_like(search)
    calls = 0

    while True:
        pending = phase != _DONE
        rows = pending.nonzero().squeeze(1)  # the one host sync of the round
        if rows.numel() == 0:
            break
        d_r = d.index_select(0, rows)
        x_try = x.index_select(0, rows) + t.index_select(0, rows).unsqueeze(-1) * d_r
        fe, ge = _sanitize(*_eval(fun, x_try, idx.index_select(0, rows)))
        calls += 1
        f_new = f_new.index_copy(0, rows, fe)
        g_new = g_new.index_copy(0, rows, ge)
        gtd_new = gtd_new.index_copy(0, rows, _dot(ge, d_r))

        armijo_fail = f_new > (f + c1 * t * gtd)
        was_br = pending & (phase == _BRACKET)
        was_zm = pending & (phase == _ZOOM)

        # ---------------- bracketing phase ----------------
        exh = was_br & (ls_iter >= max_ls)  # out of evaluations: bracket [0, t]
        br = was_br & ~exh
        c_a = br & (armijo_fail | ((ls_iter > 1) & (f_new >= f_prev)))
        c_w = br & ~c_a & (gtd_new.abs() <= -c2 * gtd)
        c_g = br & ~c_a & ~c_w & (gtd_new >= 0)
        cont = br & ~c_a & ~c_w & ~c_g
        to_zoom = c_a | c_g
        # b0 <- (0, f) for exh, prev for to_zoom, new for c_w; b1 <- new for exh / to_zoom
        b0_t = _sel(exh, zero, _sel(to_zoom, t_prev, _sel(c_w, t, b0_t)))
        b0_f = _sel(exh, f, _sel(to_zoom, f_prev, _sel(c_w, f_new, b0_f)))
        b0_g = _sel(exh, g, _sel(to_zoom, g_prev, _sel(c_w, g_new, b0_g)))
        b0_gtd = _sel(exh, gtd, _sel(to_zoom, gtd_prev, _sel(c_w, gtd_new, b0_gtd)))
        into1 = exh | to_zoom
        b1_t = _sel(into1, t, b1_t)
        b1_f = _sel(into1, f_new, b1_f)
        b1_g = _sel(into1, g_new, b1_g)
        b1_gtd = _sel(into1, gtd_new, b1_gtd)
        low1 = torch.where(into1, ~(b0_f <= b1_f), torch.where(c_w, torch.zeros_like(low1), low1))
        insuf = torch.where(to_zoom, torch.zeros_like(insuf), insuf)
        phase = torch.where(exh | c_w, torch.full_like(phase, _DONE),
                            torch.where(to_zoom, torch.full_like(phase, _ZOOM), phase))
        # extrapolate
        t_ext = _cubic_interpolate(t_prev, f_prev, gtd_prev, t, f_new, gtd_new,
                                   t + 0.01 * (t - t_prev), t * 10)
        t_prev = _sel(cont, t, t_prev)
        f_prev = _sel(cont, f_new, f_prev)
        g_prev = _sel(cont, g_new, g_prev)
        gtd_prev = _sel(cont, gtd_new, gtd_prev)
        t = _sel(cont, t_ext, t)
        ls_iter = ls_iter + cont.long()

        # ---------------- zoom phase: update the bracket ----------------
        lo_f = torch.where(low1, b1_f, b0_f)
        hi_upd = was_zm & (armijo_fail | (f_new >= lo_f))
        lo_upd = was_zm & ~hi_upd
        wolfe = lo_upd & (gtd_new.abs() <= -c2 * gtd)
        hi_t = torch.where(low1, b0_t, b1_t)
        lo_t = torch.where(low1, b1_t, b0_t)
        swap = lo_upd & ~wolfe & (gtd_new * (hi_t - lo_t) >= 0)  # old low becomes the high end
        # the new point goes to the high slot (hi_upd) or the low slot (lo_upd); the old low
        # goes to the high slot (swap)
        new0 = (hi_upd & low1) | (lo_upd & ~low1)
        new1 = (hi_upd & ~low1) | (lo_upd & low1)
        old_low_to0 = swap & low1  # high is b0, low is b1
        old_low_to1 = swap & ~low1
        b0_t, b1_t = (_sel(new0, t, _sel(old_low_to0, b1_t, b0_t)),
                      _sel(new1, t, _sel(old_low_to1, b0_t, b1_t)))
        b0_f, b1_f = (_sel(new0, f_new, _sel(old_low_to0, b1_f, b0_f)),
                      _sel(new1, f_new, _sel(old_low_to1, b0_f, b1_f)))
        b0_g, b1_g = (_sel(new0, g_new, _sel(old_low_to0, b1_g, b0_g)),
                      _sel(new1, g_new, _sel(old_low_to1, b0_g, b1_g)))
        b0_gtd, b1_gtd = (_sel(new0, gtd_new, _sel(old_low_to0, b1_gtd, b0_gtd)),
                          _sel(new1, gtd_new, _sel(old_low_to1, b0_gtd, b1_gtd)))
        low1 = torch.where(hi_upd, ~(b0_f <= b1_f), low1)
        phase = torch.where(wolfe, torch.full_like(phase, _DONE), phase)

        # ---------------- zoom phase: next trial point ----------------
        zs = phase == _ZOOM
        stop = zs & ((ls_iter >= max_ls) | ((b1_t - b0_t).abs() * d_norm < tol))
        sched = zs & ~stop
        phase = torch.where(stop, torch.full_like(phase, _DONE), phase)
        bmax = torch.maximum(b0_t, b1_t)
        bmin = torch.minimum(b0_t, b1_t)
        tz = _cubic_interpolate(b0_t, b0_f, b0_gtd, b1_t, b1_f, b1_gtd, bmin, bmax)
        eps = 0.1 * (bmax - bmin)
        near = torch.minimum(bmax - tz, tz - bmin) < eps
        at_edge = insuf | (tz >= bmax) | (tz <= bmin)
        move = near & at_edge
        tz = torch.where(move, torch.where((tz - bmax).abs() < (tz - bmin).abs(), bmax - eps, bmin + eps), tz)
        t = _sel(sched, tz, t)
        insuf = torch.where(sched, near & ~at_edge, insuf)
        ls_iter = ls_iter + sched.long()

    t_out = torch.where(low1, b1_t, b0_t)
    f_out = torch.where(low1, b1_f, b0_f)
    g_out = _sel(low1, b1_g, b0_g)
    return t_out, f_out, g_out, calls


def _armijo(fun: Objective, x: Tensor, idx: Tensor, t: Tensor, d: Tensor, f: Tensor, g: Tensor,
            gtd: Tensor, search: Tensor, cfg: LBFGSCfg) -> Tuple[Tensor, Tensor, Tensor, int]:
    """Per-sample backtracking line search on the sufficient-decrease (Armijo) condition.

    Every searching sample tries its step ``t``; a sample whose trial fails
    ``f(x + t d) <= f + c1 t g'd`` tries the minimiser of the quadratic through f, g'd and the
    failed value, kept within [0.1 t, 0.5 t], up to ``max_ls`` times; one that never passes
    stays put (``t = 0``). Each round evaluates, in one batched call, only the samples that
    still search. The L-BFGS step is usually accepted at once, so most iterations cost one
    call where the strong-Wolfe search (whose rounds are the most that any sample of the batch
    needs) costs several; a curvature pair with ``y's <= 1e-10`` is skipped, as always.

    Args/Returns: as :func:`_strong_wolfe`.
    """
    c1 = cfg.c1
    t = torch.where(search, t, torch.zeros_like(t))
    f_out, g_out = f.clone(), g.clone()
    todo = search.clone()
    calls = 0
    for _ in range(cfg.max_ls + 1):
        rows = todo.nonzero().squeeze(1)
        if rows.numel() == 0:
            break
        t_r = t.index_select(0, rows)
        x_try = x.index_select(0, rows) + t_r.unsqueeze(-1) * d.index_select(0, rows)
        fe, ge = _eval(fun, x_try, idx.index_select(0, rows))
        fe, ge = _sanitize(fe, ge)
        calls += 1
        f_r, gtd_r = f.index_select(0, rows), gtd.index_select(0, rows)
        ok = fe <= f_r + c1 * t_r * gtd_r
        f_out.index_copy_(0, rows, torch.where(ok, fe, f_r))
        g_out.index_copy_(0, rows, _sel(ok, ge, g.index_select(0, rows)))
        # the quadratic's minimiser from f, g'd at 0 and fe at t; within [0.1 t, 0.5 t]
        den = 2.0 * (fe - f_r - gtd_r * t_r)
        quad = torch.where(torch.isfinite(den) & (den > 0), -gtd_r * t_r * t_r / den, 0.5 * t_r)
        t_next = torch.minimum(torch.maximum(quad, 0.1 * t_r), 0.5 * t_r)
        t.index_copy_(0, rows, torch.where(ok, t_r, t_next))
        todo.index_copy_(0, rows, ~ok)
    t = torch.where(todo, torch.zeros_like(t), t)  # never passed: no step
    return t, f_out, g_out, calls


def _fixed_search(fun: Objective, x: Tensor, idx: Tensor, t: Tensor, d: Tensor, f: Tensor, g: Tensor,
                  gtd: Tensor, search: Tensor, cfg: LBFGSCfg,
                  scales: Optional[Tensor] = None) -> Tuple[Tensor, Tensor, Tensor, int]:
    """cuRobo-style line search: all of ``t * step_scales`` in one batched call.

    Per sample: the largest step meeting the strong Wolfe conditions, else the largest meeting
    Armijo, else the one with the lowest f; a sample whose every trial is non-finite stays put.

    Args/Returns: as :func:`_strong_wolfe`; the call evaluates ``b_search * len(step_scales)``
    rows (sample-major). ``scales``: (J,) ``step_scales`` as a tensor on x's device and dtype
    (made from cfg when not given).
    """
    rows = search.nonzero().squeeze(1)
    if rows.numel() == 0:
        return torch.zeros_like(t), f, g, 0
    if scales is None:
        scales = torch.as_tensor(cfg.step_scales, dtype=x.dtype, device=x.device)
    J = scales.numel()
    n = x.shape[1]
    d_r, f_r, gtd_r = d.index_select(0, rows), f.index_select(0, rows), gtd.index_select(0, rows)
    tt = t.index_select(0, rows).unsqueeze(-1) * scales  # (r, J)
    x_try = x.index_select(0, rows).unsqueeze(1) + tt.unsqueeze(-1) * d_r.unsqueeze(1)  # (r, J, n)
    fe, ge = _eval(fun, x_try.reshape(-1, n), idx.index_select(0, rows).repeat_interleave(J))
    fe, ge = _sanitize(fe.view(-1, J), ge.view(-1, J, n))
    gtd_j = _dot(ge, d_r.unsqueeze(1))  # (r, J)
    armijo = fe <= f_r.unsqueeze(-1) + cfg.c1 * tt * gtd_r.unsqueeze(-1)
    wolfe = armijo & (gtd_j.abs() <= cfg.c2 * gtd_r.abs().unsqueeze(-1))
    ninf = torch.full_like(tt, float("-inf"))
    i_w = torch.where(wolfe, tt, ninf).argmax(-1)
    i_a = torch.where(armijo, tt, ninf).argmax(-1)
    i_b = fe.argmin(-1)
    pick = torch.where(wolfe.any(-1), i_w, torch.where(armijo.any(-1), i_a, i_b)).unsqueeze(-1)
    t_sel = tt.gather(-1, pick).squeeze(-1)
    f_sel = fe.gather(-1, pick).squeeze(-1)
    g_sel = ge.gather(1, pick.unsqueeze(-1).expand(-1, 1, n)).squeeze(1)
    fin = torch.isfinite(f_sel)
    t_sel = torch.where(fin, t_sel, torch.zeros_like(t_sel))
    f_sel = torch.where(fin, f_sel, f_r)
    g_sel = _sel(fin, g_sel, g.index_select(0, rows))
    t_out = torch.zeros_like(t).index_copy(0, rows, t_sel)
    return t_out, f.index_copy(0, rows, f_sel), g.index_copy(0, rows, g_sel), 1


# ----------------------------------------------------------------------------------------------
# driver
# ----------------------------------------------------------------------------------------------


def _check(x0: Tensor, cfg: LBFGSCfg, idx: Optional[Tensor]) -> Tensor:
    if not isinstance(x0, Tensor):
        raise ValueError(f"x0 must be a torch.Tensor of shape (B, n), got {type(x0).__name__}")
    if x0.dim() != 2:
        raise ValueError(f"x0 must be 2-D (B samples, n variables), got shape {tuple(x0.shape)}")
    if not x0.is_floating_point():
        raise ValueError(f"x0 must be a floating-point tensor, got {x0.dtype}")
    if not isinstance(cfg, LBFGSCfg):
        raise ValueError(f"cfg must be an LBFGSCfg, got {type(cfg).__name__}")
    if cfg.line_search not in _LINE_SEARCHES:
        raise ValueError(f"cfg.line_search must be one of {_LINE_SEARCHES}, got {cfg.line_search!r}")
    if cfg.history_size < 1 or cfg.max_iter < 0 or cfg.max_ls < 1:
        raise ValueError("cfg needs history_size >= 1, max_iter >= 0 and max_ls >= 1, got "
                         f"{cfg.history_size}, {cfg.max_iter}, {cfg.max_ls}")
    if cfg.line_search == "fixed" and (len(cfg.step_scales) == 0 or min(cfg.step_scales) <= 0):
        raise ValueError(f"cfg.step_scales must be a non-empty tuple of positive steps, got {cfg.step_scales}")
    B = x0.shape[0]
    if idx is None:
        return torch.arange(B, device=x0.device)
    idx = torch.as_tensor(idx, device=x0.device)
    if idx.shape != (B,) or idx.dtype != torch.long:
        raise ValueError(f"idx must be a long tensor of shape ({B},), got {idx.dtype} {tuple(idx.shape)}")
    return idx


def batched_lbfgs(fun: Objective, x0: Tensor, cfg: LBFGSCfg = LBFGSCfg(),
                  idx: Optional[Tensor] = None) -> LBFGSResult:
    """Minimise ``B`` independent problems ``f_k(x_k)`` by L-BFGS, each with its own state.

    Args:
        fun: ``fun(x, idx) -> f``; x (b, n) with ``requires_grad``, idx (b,) long, the caller's
            indices of the rows (a subset of ``idx`` below, in any order), f (b,). Rows must be
            independent (f_k may depend on x_k only), so ``grad(f.sum(), x)`` is per-sample exact.
            Called only on the rows that still need an evaluation.
        x0: (B, n) starting points; any device and floating dtype (all work stays there).
        cfg: :class:`LBFGSCfg`.
        idx: (B,) long, the caller's sample indices of x0's rows (default ``arange(B)``).

    Returns:
        :class:`LBFGSResult` with x (B, n), f (B,), iters (B,), fevals, converged (B,).

    Raises:
        ValueError: x0 not a 2-D floating tensor, idx of the wrong shape, or a bad cfg.

    Algorithm per sample (as ``torch.optim.LBFGS`` with ``lr = 1``): first direction ``-g`` with
    step ``min(1, 1/|g|_1)``, later the two-loop direction with ``gamma = s'y / y'y`` and step 1;
    a pair is stored only when ``y's > 1e-10``. Host syncs: one ``nonzero`` per iteration to
    compact the active rows, plus one per line-search round.
    """
    idx = _check(x0, cfg, idx)
    if cfg.line_search == "armijo":
        return _lbfgs_armijo(fun, x0, cfg, idx)
    B, n = x0.shape
    m = cfg.history_size
    x = x0.detach().clone()
    out_x = x.clone()
    out_iters = torch.zeros(B, dtype=torch.long, device=x.device)
    out_conv = torch.zeros(B, dtype=torch.bool, device=x.device)
    if B == 0:
        return LBFGSResult(out_x, x.new_zeros(0), out_iters, 0, out_conv)
    if cfg.line_search == "strong_wolfe":
        line_search = _strong_wolfe
    elif cfg.line_search == "armijo":
        line_search = _armijo
    else:
        scales = torch.as_tensor(cfg.step_scales, dtype=x.dtype, device=x.device)
        line_search = partial(_fixed_search, scales=scales)

    f, g = _eval(fun, x, idx)
    fevals = 1
    out_f = f.clone()
    finite = torch.isfinite(f) & torch.isfinite(g).all(-1)
    conv = finite & (g.abs().amax(-1) <= cfg.tolerance_grad)
    out_conv = conv
    alive = finite & ~conv if cfg.max_iter > 0 else torch.zeros_like(conv)

    # working set: the rows still active, compacted every iteration
    keep = alive.nonzero().squeeze(1)
    pos = keep
    x, f, g, sid = x[keep], f[keep], g[keep], idx[keep]
    b = keep.numel()
    S = x.new_zeros(b, m, n)
    Y = x.new_zeros(b, m, n)
    rho = x.new_zeros(b, m)
    count = torch.zeros(b, dtype=torch.long, device=x.device)
    h_diag = x.new_ones(b)
    its = torch.zeros(b, dtype=torch.long, device=x.device)
    d = torch.zeros_like(x)
    t = x.new_zeros(b)
    g_prev = g

    for k in range(1, cfg.max_iter + 1):
        if b == 0:
            break
        # ---- direction ----
        if k == 1:
            d = g.neg()
        else:
            y = g - g_prev
            s = d * t.unsqueeze(-1)
            ys = _dot(y, s)
            upd = ys > 1e-10
            S = _sel(upd, torch.cat([S[:, 1:], s.unsqueeze(1)], 1), S)
            Y = _sel(upd, torch.cat([Y[:, 1:], y.unsqueeze(1)], 1), Y)
            rho = _sel(upd, torch.cat([rho[:, 1:], (1.0 / ys).unsqueeze(1)], 1), rho)
            count = torch.where(upd, (count + 1).clamp(max=m), count)
            h_diag = torch.where(upd, ys / _dot(y, y), h_diag)
            d = _two_loop(g, S, Y, rho, count, h_diag)
        g_prev, f_prev = g, f

        # ---- step ----
        if k == 1:
            t0 = (1.0 / g.abs().sum(-1)).clamp(max=1.0)
        else:
            t0 = torch.ones_like(f)
        gtd = _dot(g, d)
        no_descent = gtd > -cfg.tolerance_change
        bad_dir = ~torch.isfinite(gtd)
        search = ~no_descent & ~bad_dir
        t, f_new, g_new, calls = line_search(fun, x, sid, t0, d, f, g, gtd, search, cfg)
        fevals += calls
        step = t.unsqueeze(-1) * d
        x_new = x + step
        ok = torch.isfinite(f_new) & torch.isfinite(g_new).all(-1) & torch.isfinite(x_new).all(-1)
        x = _sel(ok, x_new, x)
        f = torch.where(ok, f_new, f)
        g = _sel(ok, g_new, g)
        t = torch.where(ok, t, torch.zeros_like(t))
        its = its + (search & ok).long()

        # ---- record (best f per sample) ----
        better = ok & (f <= out_f.index_select(0, pos))
        out_x.index_copy_(0, pos, _sel(better, x, out_x.index_select(0, pos)))
        out_f.index_copy_(0, pos, torch.where(better, f, out_f.index_select(0, pos)))
        out_iters.index_copy_(0, pos, its)

        # ---- per-sample stop tests ----
        conv = no_descent | (search & ok & (
            (g.abs().amax(-1) <= cfg.tolerance_grad)
            | (step.abs().amax(-1) <= cfg.tolerance_change)
            | ((f - f_prev).abs() < cfg.tolerance_change)))
        done = conv | bad_dir | ~ok | (k >= cfg.max_iter)
        out_conv.index_copy_(0, pos, conv)

        # ---- compact the working set ----
        keep = (~done).nonzero().squeeze(1)  # the per-iteration host sync
        if keep.numel() == b:
            continue
        b = keep.numel()
        pos, sid, x, f, g, g_prev, d, t = (v.index_select(0, keep) for v in (pos, sid, x, f, g, g_prev, d, t))
        S, Y, rho, count, h_diag, its = (v.index_select(0, keep) for v in (S, Y, rho, count, h_diag, its))

    return LBFGSResult(out_x, out_f, out_iters, fevals, out_conv)


def _lbfgs_armijo(fun: Objective, x0: Tensor, cfg: LBFGSCfg, idx: Tensor) -> LBFGSResult:
    """L-BFGS with a per-sample backtracking (Armijo) line search, in rounds of one batched call.

    Every round evaluates each active sample once, at its next trial point, whatever phase it
    is in: the first trial of a new iteration for one sample, a backtracking step for another.
    So a sample that needs to backtrack holds nobody up, and the number of calls is about the
    largest number of evaluations that any one sample needs (not the sum over iterations of the
    largest per iteration, as with a line search that runs to its end before the next step).
    Each sample's sequence of trial points is that of the sample solved alone.

    Per sample: first direction ``-g`` with step ``min(1, 1/|g|_1)``; later the two-loop
    direction with ``gamma = s'y / y'y`` and step 1. A trial ``x + t d`` is accepted when
    ``f(x + t d) <= f + c1 t g'd``; otherwise ``t`` becomes the minimiser of the quadratic
    through f, g'd and the failed value, within [0.1 t, 0.5 t] (at most ``max_ls`` times per
    iteration, then the sample stops). A pair (s, y) is stored when ``y's > 1e-10``.
    """
    B, n = x0.shape
    m = cfg.history_size
    dev, dt = x0.device, x0.dtype
    x = x0.detach().clone()
    f, g = _eval(fun, x, idx)
    f, g = _sanitize(f, g)
    fevals = 1
    out_x, out_f = x.clone(), f.clone()
    out_iters = torch.zeros(B, dtype=torch.long, device=dev)
    finite = torch.isfinite(f)
    out_conv = finite & (g.abs().amax(-1) <= cfg.tolerance_grad)
    alive = finite & ~out_conv if cfg.max_iter > 0 else torch.zeros_like(out_conv)
    out_f = torch.where(finite, f, torch.full_like(f, float("inf")))

    keep = alive.nonzero().squeeze(1)
    pos, sid = keep, idx.index_select(0, keep)
    x, f, g = x.index_select(0, keep), f.index_select(0, keep), g.index_select(0, keep)
    b = keep.numel()
    S = x.new_zeros(b, m, n)
    Y = x.new_zeros(b, m, n)
    rho = x.new_zeros(b, m)
    count = torch.zeros(b, dtype=torch.long, device=dev)
    h_diag = x.new_ones(b)
    its = torch.zeros(b, dtype=torch.long, device=dev)
    ls = torch.zeros(b, dtype=torch.long, device=dev)  # backtracks in the current iteration
    new_dir = torch.ones(b, dtype=torch.bool, device=dev)  # the sample starts an iteration
    d = torch.zeros_like(x)
    t = x.new_zeros(b)
    gtd = x.new_zeros(b)

    while b:
        # ---- new iterations: direction, first trial step ----
        first = new_dir & (count == 0) & (its == 0)
        d_new = torch.where(first.unsqueeze(-1), g.neg(), _two_loop(g, S, Y, rho, count, h_diag))
        d = _sel(new_dir, d_new, d)
        t0 = torch.where(first, (1.0 / g.abs().sum(-1)).clamp(max=1.0), torch.ones_like(t))
        t = torch.where(new_dir, t0, t)
        gtd = torch.where(new_dir, _dot(g, d), gtd)
        bad = new_dir & ~(gtd < -cfg.tolerance_change)  # no descent (or not finite): converged
        ls = torch.where(new_dir, torch.zeros_like(ls), ls)
        new_dir = torch.zeros_like(new_dir)

        # ---- one batched evaluation of every active sample's trial point ----
        x_try = x + t.unsqueeze(-1) * d
        fe, ge = _eval(fun, x_try, sid)
        fe, ge = _sanitize(fe, ge)
        fevals += 1
        ok = ~bad & (fe <= f + cfg.c1 * t * gtd) & torch.isfinite(x_try).all(-1)

        # accepted: the curvature pair, the new point, the stop tests
        s = x_try - x
        y = ge - g
        ys = _dot(y, s)
        upd = ok & (ys > 1e-10)
        S = _sel(upd, torch.cat([S[:, 1:], s.unsqueeze(1)], 1), S)
        Y = _sel(upd, torch.cat([Y[:, 1:], y.unsqueeze(1)], 1), Y)
        rho = _sel(upd, torch.cat([rho[:, 1:], (1.0 / ys).unsqueeze(1)], 1), rho)
        count = torch.where(upd, (count + 1).clamp(max=m), count)
        h_diag = torch.where(upd, ys / _dot(y, y), h_diag)
        f_prev = f
        x = _sel(ok, x_try, x)
        f = torch.where(ok, fe, f)
        g = _sel(ok, ge, g)
        its = its + ok.long()
        conv_ok = ok & ((g.abs().amax(-1) <= cfg.tolerance_grad)
                        | (s.abs().amax(-1) <= cfg.tolerance_change)
                        | ((f - f_prev).abs() < cfg.tolerance_change))

        # rejected: backtrack
        den = 2.0 * (fe - f - gtd * t)
        quad = torch.where(torch.isfinite(den) & (den > 0), -gtd * t * t / den, 0.5 * t)
        t = torch.where(ok, t, torch.minimum(torch.maximum(quad, 0.1 * t), 0.5 * t))
        ls = ls + (~ok).long()
        stuck = ~ok & ~bad & (ls > cfg.max_ls)

        # ---- record, stop, compact ----
        better = ok & (f <= out_f.index_select(0, pos))
        out_x.index_copy_(0, pos, _sel(better, x, out_x.index_select(0, pos)))
        out_f.index_copy_(0, pos, torch.where(better, f, out_f.index_select(0, pos)))
        out_iters.index_copy_(0, pos, its)
        conv = bad | conv_ok | stuck
        out_conv.index_copy_(0, pos, conv)
        done = conv | (ok & (its >= cfg.max_iter))
        new_dir = ok
        keep = (~done).nonzero().squeeze(1)  # the per-round host sync
        if keep.numel() == b:
            continue
        b = keep.numel()
        pos, sid, x, f, g, d, t, gtd = (v.index_select(0, keep) for v in (pos, sid, x, f, g, d, t, gtd))
        S, Y, rho, count, h_diag, its, ls, new_dir = (
            v.index_select(0, keep) for v in (S, Y, rho, count, h_diag, its, ls, new_dir))

    return LBFGSResult(out_x, out_f, out_iters, fevals, out_conv)


class BatchedLBFGS:
    """Callable wrapper holding an :class:`LBFGSCfg`; ``BatchedLBFGS(cfg)(fun, x0, idx)``.

    Convenient where a solver keeps one configured minimiser around (e.g. the inner solve of an
    augmented-Lagrangian loop); it adds nothing to :func:`batched_lbfgs`.
    """

    def __init__(self, cfg: LBFGSCfg = LBFGSCfg(), **overrides):
        if overrides:
            cfg = replace(cfg, **overrides)
        self.cfg = cfg

    def __call__(self, fun: Objective, x0: Tensor, idx: Optional[Tensor] = None) -> LBFGSResult:
        """Run :func:`batched_lbfgs` with this object's cfg. x0 (B, n), idx (B,) long."""
        return batched_lbfgs(fun, x0, self.cfg, idx)

    def __repr__(self) -> str:
        return f"BatchedLBFGS({self.cfg})"
