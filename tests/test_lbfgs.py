"""Tests of g4g_torch.optim.lbfgs: per-sample batched L-BFGS (float64, CPU, small problems)."""
import math

import pytest
import torch

from g4g_torch.optim import BatchedLBFGS, LBFGSCfg, LBFGSResult, batched_lbfgs

F64 = torch.float64
MODES = ("armijo",)  # the one line search (the rounds driver)


def _gen(seed):
    return torch.Generator().manual_seed(seed)


def _alone(fun, x0, cfg, idx=None):
    """Solve every row of x0 as a batch of one; returns the stacked x (B, n) and iters (B,)."""
    idx = torch.arange(x0.shape[0]) if idx is None else idx
    rs = [batched_lbfgs(fun, x0[k:k + 1], cfg, idx=idx[k:k + 1]) for k in range(x0.shape[0])]
    return torch.cat([r.x for r in rs]), torch.cat([r.iters for r in rs]), rs


# ------------------------------------------------------------------ separable quadratics


def _quadratics(B=8, n=6, seed=1):
    """Diagonal quadratics 0.5 sum_i h_ki (x_i - c_ki)^2, condition 1..1e4, scale 1e-3..1e3."""
    g = _gen(seed)
    conds = torch.logspace(0, 4, B, dtype=F64)
    scales = torch.logspace(-3, 3, B, dtype=F64)[torch.randperm(B, generator=g)]
    h = torch.stack([scales[k] * torch.logspace(0, math.log10(conds[k]), n, dtype=F64) for k in range(B)])
    c = torch.randn(B, n, generator=g, dtype=F64)
    x0 = 3 * torch.randn(B, n, generator=g, dtype=F64)

    def fun(x, idx):
        return 0.5 * (h[idx] * (x - c[idx]) ** 2).sum(-1)

    return fun, x0, c


@pytest.mark.parametrize("mode", MODES)
def test_quadratics_batch_equals_alone_and_optimum(mode):
    fun, x0, c = _quadratics()
    # the absolute f-change test would stop the flattest sample (curvature 1e-7) early: off
    cfg = LBFGSCfg(max_iter=500, tolerance_change=0.0)
    r = batched_lbfgs(fun, x0, cfg)
    assert isinstance(r, LBFGSResult)
    assert r.x.shape == x0.shape and r.f.shape == (8,) and r.iters.dtype == torch.long
    assert r.converged.all()
    xa, ia, _ = _alone(fun, x0, cfg)
    assert (r.x - xa).abs().max() <= 1e-8
    assert torch.equal(r.iters, ia)
    assert (r.x - c).abs().max() <= 1e-6
    assert torch.allclose(r.f, fun(r.x, torch.arange(8)), rtol=0, atol=1e-15)


def test_bitwise_batch_independence_float64_cpu():
    fun, x0, _ = _quadratics(B=5, n=4, seed=3)
    cfg = LBFGSCfg(max_iter=200)
    r = batched_lbfgs(fun, x0, cfg)
    xa, ia, _ = _alone(fun, x0, cfg)
    assert torch.equal(r.x, xa)
    assert torch.equal(r.iters, ia)


# ------------------------------------------------------------------ Rosenbrock


def _rosen_family(n, starts, coef):
    """Rosenbrock with per-sample coefficient a_k: sum a_k (x_{i+1} - x_i^2)^2 + (1 - x_i)^2."""

    def fun(x, idx):
        a = coef[idx].unsqueeze(-1)
        return (a * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1 - x[:, :-1]) ** 2).sum(-1)

    return fun


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("n", (2, 10))
def test_rosenbrock_optimum_alone_and_replaced_neighbours(n, mode):
    g = _gen(10 + n)
    N = 7
    if n == 2:
        starts = torch.empty(N, n, dtype=F64).uniform_(-2.0, 2.0, generator=g)
    else:  # near enough to (1, ..., 1) to stay clear of the 10-D local minimum at x_1 ~ -1
        starts = 1 + 0.5 * torch.randn(N, n, generator=g, dtype=F64)
    coef = torch.tensor([100.0, 100.0, 100.0, 100.0, 30.0, 5.0, 1000.0], dtype=F64)
    fun = _rosen_family(n, starts, coef)
    cfg = LBFGSCfg(max_iter=400)

    idx1 = torch.tensor([0, 1, 2, 3])
    r1 = batched_lbfgs(fun, starts[idx1], cfg, idx=idx1)
    assert r1.converged.all()
    assert (r1.x - 1).abs().max() <= 1e-6
    xa, ia, _ = _alone(fun, starts[idx1], cfg, idx1)
    assert (r1.x - xa).abs().max() <= 1e-12
    assert torch.equal(r1.iters, ia)

    # sample 1 (second row) with its neighbours replaced by different problems and starts
    idx2 = torch.tensor([4, 1, 5, 6])
    r2 = batched_lbfgs(fun, starts[idx2], cfg, idx=idx2)
    assert (r2.x[1] - r1.x[1]).abs().max() <= 1e-12
    assert r2.iters[1] == r1.iters[1]
    assert abs(r2.f[1] - r1.f[1]) <= 1e-12


# ------------------------------------------------------------------ torch.optim.LBFGS


def test_matches_torch_lbfgs_on_strictly_convex_problem():
    g = _gen(5)
    n = 8
    M = torch.randn(n, n, generator=g, dtype=F64)
    A = M @ M.T / n + torch.eye(n, dtype=F64)
    bvec = torch.randn(n, generator=g, dtype=F64)
    x0 = torch.randn(1, n, generator=g, dtype=F64)

    def fun(x, idx):  # strictly convex: quadratic plus softplus
        return 0.5 * ((x @ A) * x).sum(-1) - (x * bvec).sum(-1) + torch.nn.functional.softplus(x).sum(-1)

    r = batched_lbfgs(fun, x0, LBFGSCfg(max_iter=100))
    w = x0.clone().requires_grad_(True)
    opt = torch.optim.LBFGS([w], lr=1, max_iter=100, max_eval=2000, history_size=10,
                            tolerance_grad=1e-12, tolerance_change=1e-14, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = fun(w, None).sum()
        loss.backward()
        return loss

    opt.step(closure)
    assert r.converged.all()
    assert (r.x - w.detach()).abs().max() <= 1e-8
    xs = r.x.clone().requires_grad_(True)
    (gr,) = torch.autograd.grad(fun(xs, None).sum(), xs)
    assert gr.abs().max() <= 1e-6


# ------------------------------------------------------------------ work and stops


@pytest.mark.parametrize("mode", MODES)
def test_finished_samples_are_not_evaluated(mode):
    """Row 0 (a round quadratic) finishes in two iterations, the Rosenbrock rows go on."""
    calls = []

    def fun(x, idx):
        calls.append(idx.clone())
        sphere = ((x - 2) ** 2).sum(-1)
        rosen = (100 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1 - x[:, :-1]) ** 2).sum(-1)
        return torch.where(idx == 0, sphere, rosen)

    x0 = torch.tensor([[0.0, 0.0, 0.0], [-1.2, 1.0, 1.0], [0.5, -0.5, 1.5]], dtype=F64)
    cfg = LBFGSCfg(max_iter=200)
    r = batched_lbfgs(fun, x0, cfg)
    assert r.converged.all() and r.iters[0] < r.iters[1:].min()
    assert r.fevals == len(calls)
    last0 = max(i for i, c in enumerate(calls) if (c == 0).any())
    assert last0 < len(calls) // 2
    assert all(len(c) < 3 * 1 for c in calls[last0 + 1:])
    # per sample, the batch costs exactly the evaluations of its alone-solve
    for k in range(3):
        calls_k = []

        def fun_k(x, idx):
            calls_k.append(idx.clone())
            return fun(x, idx)

        batched_lbfgs(fun_k, x0[k:k + 1], cfg, idx=torch.tensor([k]))
        del calls[-len(calls_k):]  # fun_k appended to calls too
        assert sum(int((c == k).sum()) for c in calls) == sum(len(c) for c in calls_k)


def test_max_iter_stop_and_caller_idx():
    seen = set()
    data = {7: 100.0, 9: 100.0}
    coef = torch.zeros(10, dtype=F64)
    for k, v in data.items():
        coef[k] = v

    def fun(x, idx):
        seen.update(idx.tolist())
        a = coef[idx].unsqueeze(-1)
        return (a * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1 - x[:, :-1]) ** 2).sum(-1)

    x0 = torch.tensor([[-1.2, 1.0], [-1.5, 2.0]], dtype=F64)
    r = BatchedLBFGS(max_iter=3, max_eval=100)(fun, x0, torch.tensor([7, 9]))
    assert seen == {7, 9}
    assert torch.equal(r.iters, torch.tensor([3, 3]))
    assert not r.converged.any()
    assert (r.f < fun(x0, torch.tensor([7, 9]))).all()


@pytest.mark.parametrize("mode", MODES)
def test_non_finite_guard_keeps_last_finite_iterate(mode):
    """Sample 0 is nan for x_0 > 2 while its smooth part pulls towards x_0 = 3."""

    def fun(x, idx):
        q = (x[:, 0] - 3) ** 2 + (x[:, 1:] ** 2).sum(-1)
        bad = (idx == 0) & (x[:, 0] > 2)
        return torch.where(bad, torch.full_like(q, float("nan")), q)

    x0 = torch.tensor([[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [1.0, -2.0, 0.5]], dtype=F64)
    cfg = LBFGSCfg(max_iter=50)
    r = batched_lbfgs(fun, x0, cfg)
    assert torch.isfinite(r.x).all() and torch.isfinite(r.f).all()
    assert r.x[0, 0] <= 2 and r.f[0] < fun(x0[:1], torch.tensor([0]))[0]
    assert (r.x[1:] - torch.tensor([3.0, 0.0, 0.0], dtype=F64)).abs().max() <= 1e-6
    xa, _, _ = _alone(fun, x0, cfg)
    assert (r.x - xa).abs().max() <= 1e-12


def test_non_finite_start_is_returned_unchanged():
    def fun(x, idx):
        return torch.where(idx == 1, torch.full_like(x[:, 0], float("nan")), (x ** 2).sum(-1))

    x0 = torch.ones(2, 3, dtype=F64)
    r = batched_lbfgs(fun, x0)
    assert torch.equal(r.x[1], x0[1]) and r.iters[1] == 0 and not r.converged[1]
    assert r.converged[0] and r.x[0].abs().max() <= 1e-8


def test_bad_input_raises():
    fun = lambda x, idx: (x ** 2).sum(-1)  # noqa: E731
    with pytest.raises(ValueError, match="2-D"):
        batched_lbfgs(fun, torch.ones(3, dtype=F64))
    with pytest.raises(ValueError, match="2-D"):
        batched_lbfgs(fun, torch.ones(2, 3, 4, dtype=F64))
    with pytest.raises(ValueError, match="max_ls"):
        batched_lbfgs(fun, torch.ones(2, 3, dtype=F64), LBFGSCfg(max_ls=0))
    with pytest.raises(ValueError, match="shape"):
        batched_lbfgs(lambda x, idx: x, torch.ones(2, 3, dtype=F64))


def test_max_eval_caps_each_samples_evaluations():
    """A sample stops after max_eval evaluations (torch.optim.LBFGS's max_iter * 5 // 4 by
    default), so a hard sample cannot hold a batch's rounds up for long."""
    calls = []

    def fun(x, idx):
        calls.append(x.shape[0])
        return (100 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1 - x[:, :-1]) ** 2).sum(-1)

    x0 = torch.tensor([[-1.2, 1.0]], dtype=F64)
    r = batched_lbfgs(fun, x0, LBFGSCfg(max_iter=200, max_eval=12))
    assert len(calls) == r.fevals <= 12
    assert r.iters[0] < 200 and (r.f < fun(x0, None)).all()
    with pytest.raises(ValueError, match="max_eval"):
        batched_lbfgs(fun, x0, LBFGSCfg(max_eval=0))


def test_steps_grow_on_a_nearly_linear_objective():
    """A tiny linear slope into a wall far away: the step must grow by orders of magnitude (a
    backtracking-only search would creep at |g| per iteration)."""
    def fun(x, idx):
        return -1e-7 * x.sum(-1) + 1e-3 * torch.relu(x - 20.0).pow(2).sum(-1)

    r = batched_lbfgs(fun, torch.zeros(3, 2, dtype=F64), LBFGSCfg(max_iter=30))
    assert (r.x > 15).all(), r.x
