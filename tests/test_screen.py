"""The cached pair screening is exact: its candidates always hold every selected pair."""
import pytest
import torch

from g4g_torch.game import energies as E
from g4g_torch.game.screen import PairScreen, point_change, primitive_change, rigid_change, rigid_state

DT = torch.float64


def scene(seed=0, B=4, K=5, L=4, N=80):
    g = torch.Generator().manual_seed(seed)
    c = torch.randn(B, K, 3, generator=g, dtype=DT) * 0.03
    f = torch.randn(B, L, 2, 3, generator=g, dtype=DT) * 0.03
    pts = torch.randn(B, N, 3, generator=g, dtype=DT) * 0.03
    sr = 0.005 + torch.rand(K, generator=g, dtype=DT) * 0.01
    er = 0.003 + torch.rand(L, generator=g, dtype=DT) * 0.005
    return g, c, f, pts, sr, er


def penalty(c, f, pts, sr, er, rows=None, cols=None):
    """sum relu(-psi)^2 over all pairs (dense) or over the listed ones."""
    if rows is None:
        return (torch.relu(-E.psi(c, sr, f, er, pts)) ** 2).sum()
    N = pts.shape[1]
    v = E._psi_at(c, sr, f, er, pts, rows, torch.div(cols, N, rounding_mode="floor"), cols % N)
    return (torch.relu(-v) ** 2).sum()


def test_moving_hand_candidates_hold_every_penetrating_pair_and_the_gradient():
    g, c, f, pts, sr, er = scene()
    B, K = c.shape[0], c.shape[1]
    screen = PairScreen(B, margin=3e-3)
    change = primitive_change(K)
    idx = torch.arange(B)
    hits = 0
    for step in range(40):
        # small steps, a large jump now and then, and a changing subset of rows
        scale = 0.02 if step % 10 == 9 else 1.5e-4
        c = c + torch.randn(c.shape, generator=g, dtype=DT) * scale
        f = f + torch.randn(f.shape, generator=g, dtype=DT) * scale
        sub = idx if step % 3 else idx[[0, 2, 3]]
        cs, fs, ps_ = c[sub], f[sub], pts[sub]
        key = torch.cat([cs, fs.flatten(1, 2)], dim=1)
        rows, cols = screen.pairs(sub, key, change, lambda r: E.psi(cs[r], sr, fs[r], er, ps_[r]))
        dense = E.psi(cs, sr, fs, er, ps_)
        br, bc = torch.nonzero(dense < 0, as_tuple=True)
        listed = set(zip(rows.tolist(), cols.tolist()))
        assert set(zip(br.tolist(), bc.tolist())) <= listed
        assert len(listed) == rows.numel()  # each pair once
        a = cs.clone().requires_grad_(), fs.clone().requires_grad_()
        b = cs.clone().requires_grad_(), fs.clone().requires_grad_()
        pa, pb = penalty(*a, ps_, sr, er), penalty(*b, ps_, sr, er, rows, cols)
        assert torch.allclose(pa, pb, rtol=1e-12, atol=1e-18)
        ga = torch.autograd.grad(pa, a, allow_unused=True)
        gb = torch.autograd.grad(pb, b, allow_unused=True)
        for x, y, ref in zip(ga, gb, a):
            x = torch.zeros_like(ref) if x is None else x
            y = torch.zeros_like(ref) if y is None else y
            assert torch.allclose(x, y, atol=1e-12)
        hits += br.numel()
    assert hits > 100  # not vacuous: pairs penetrate
    # the cache was used: far fewer rows screened than evaluated, and some were screened again
    assert B < screen.screened < 0.5 * sum(4 if s % 3 else 3 for s in range(40))


def test_moving_points_candidates_hold_every_violated_pair():
    g, c, f, pts, sr, er = scene(seed=1)
    B = c.shape[0]
    floor = torch.rand(B, (c.shape[1] + f.shape[1]) * pts.shape[1], generator=g, dtype=DT) * 2e-3
    screen = PairScreen(B, margin=2e-3)
    idx = torch.arange(B)
    moved = pts.clone()
    hits = 0
    for step in range(30):
        moved = moved + torch.randn(moved.shape, generator=g, dtype=DT) * (5e-3 if step % 8 == 7 else 2e-4)
        rows, cols = screen.pairs(idx, moved, point_change, lambda r: E.psi(c[r], sr, f[r], er, moved[r]) - floor[r])
        viol = E.psi(c, sr, f, er, moved) < floor
        br, bc = torch.nonzero(viol, as_tuple=True)
        hits += br.numel()
        assert set(zip(br.tolist(), bc.tolist())) <= set(zip(rows.tolist(), cols.tolist()))
    assert hits > 0
    assert screen.screened < 0.5 * 30 * B


def test_point_change_bounds_the_change_of_every_value():
    g, c, f, pts, sr, er = scene(seed=2)
    moved = pts + torch.randn(pts.shape, generator=g, dtype=DT) * 1e-3
    diff = (E.psi(c, sr, f, er, moved) - E.psi(c, sr, f, er, pts)).abs().amax(1)
    assert bool((diff <= point_change(moved, pts) + 1e-15).all())


def test_rigid_change_bounds_the_point_change():
    """Player 2 screens from its twist alone: 2 (|dR|_F rho + |dt|) bounds 2 max |dp|."""
    from g4g_torch.game.players import move_object
    from g4g_torch.util.se3 import se3_exp

    g, c, f, pts, sr, er = scene(seed=4)
    centre = torch.randn(pts.shape[0], 3, generator=g, dtype=DT) * 0.01
    radius = (pts - centre[:, None]).norm(dim=-1).amax(1)
    eps = torch.tensor([0.01] * 3 + [0.005] * 3, dtype=DT)
    for _ in range(20):
        d0, d1 = (torch.randn(pts.shape[0], 6, generator=g, dtype=DT) * eps for _ in range(2))
        m0, m1 = move_object(pts, centre, d0), move_object(pts, centre, d1)
        T0, T1 = se3_exp(d0), se3_exp(d1)
        bound = rigid_change(rigid_state(T1[:, :3, :3], T1[:, :3, 3], radius),
                             rigid_state(T0[:, :3, :3], T0[:, :3, 3], radius))
        exact = point_change(m1, m0)
        assert bool((exact <= bound + 1e-15).all())
        assert bool((bound <= 5 * exact).all())  # and not loose


def test_primitive_change_bounds_the_change_of_every_value():
    g, c, f, pts, sr, er = scene(seed=3)
    c2 = c + torch.randn(c.shape, generator=g, dtype=DT) * 1e-3
    f2 = f + torch.randn(f.shape, generator=g, dtype=DT) * 1e-3
    diff = (E.psi(c2, sr, f2, er, pts) - E.psi(c, sr, f, er, pts)).abs().amax(1)
    K = c.shape[1]
    bound = primitive_change(K)(torch.cat([c2, f2.flatten(1, 2)], 1), torch.cat([c, f.flatten(1, 2)], 1))
    assert bool((diff <= bound + 1e-15).all())
    assert bool((diff > 0.2 * bound).all())  # and it is not loose by orders of magnitude


def test_self_pairs_move_by_at_most_three_times_the_primitive_bound():
    # Player 1's screen keeps the self pairs below 3 margins: a self pair's value moves by at
    # most 3 times primitive_change, and by more than its 1 times (so 3 is needed)
    g, c, f, _, sr, er = scene(seed=4, B=200, K=6, L=5)
    i, j = torch.triu_indices(6, 6, 1)
    sp = torch.stack([i, j], 1)
    ep = torch.cartesian_prod(torch.arange(5), torch.arange(6))
    c2 = c + torch.randn(c.shape, generator=g, dtype=DT) * 1e-3
    f2 = f + torch.randn(f.shape, generator=g, dtype=DT) * 1e-3
    diff = (E.phi_self_pairs(c2, sr, f2, er, sp, ep) - E.phi_self_pairs(c, sr, f, er, sp, ep)).abs().amax(1)
    bound = primitive_change(6)(torch.cat([c2, f2.flatten(1, 2)], 1), torch.cat([c, f.flatten(1, 2)], 1))
    assert bool((diff <= 3 * bound + 1e-15).all())
    assert float((diff / bound).max()) > 1.2


def test_margin_must_be_positive():
    with pytest.raises(ValueError, match="margin"):
        PairScreen(3, 0.0)


@pytest.mark.parametrize("robot", ["barrett", "shadow"])
def test_player1_with_the_cached_screening_equals_the_full_screening(robot):
    # the nominal pairs, screened from a cache or at every evaluation: the same solve, up to the
    # order of floating-point sums, which a solve's path amplifies (to 2.5e-5 rad on ShadowHand's
    # mug, seed 1; the terms and gradients themselves agree to rounding: the tests below)
    from g4g_torch.objects import load_object
    from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg, Player1Cfg

    out = []
    for margin in (3e-3, None):
        s = GraspSolver(robot, GraspSolverCfg(method="player1", dtype="float64", num_points=128,
                                              al=ALCfg(screen_margin=margin), p1=Player1Cfg(W=3)))
        out.append(s.solve(load_object("mug"), num_grasps=3, seed=1))
    assert torch.allclose(out[0].qpos, out[1].qpos, atol=1e-4, rtol=0)
    assert torch.allclose(out[0].J, out[1].J, rtol=1e-4)


def _lrho(f, g):
    """sum f + 1/2 |g|^2 (mu = 0, rho = 1) for dense g (b, P) or SparseViolations."""
    from g4g_torch.game.al import SparseViolations
    if isinstance(g, SparseViolations):
        return f.sum() + 0.5 * (g.values ** 2).sum() + 0.5 * (g.tail ** 2).sum()
    return f.sum() + 0.5 * (g ** 2).sum()


def _lrho_and_grad(fn, w, idx):
    """L_rho of :func:`_lrho` at w through ``fn`` (a player's terms or inner stand-in), and its gradient."""
    wr = w.clone().requires_grad_(True)
    loss = _lrho(*fn(wr, idx))
    return loss.detach(), torch.autograd.grad(loss, wr)[0]


@pytest.mark.parametrize("player,contact_tol,escape", [(2, 0.0, False), (2, 3e-3, False), (1, 0.0, False),
                                                     (1, 0.0, True)])
def test_inner_stand_ins_equal_the_dense_terms_along_a_walk(monkeypatch, player, contact_tol, escape):
    # each player's inner stand-in (cached screening, sparse pairs, the escape's arg-min pair)
    # against its dense terms at the states of a random walk with jumps: the same L_rho and
    # gradient at every step. (Player 1's escape is unrestricted here: restricted to candidate
    # points it is conservative, not equal, tested in test_players. Player 2's contact tolerance
    # is the certificate's.)
    import g4g_torch.game.players as P
    from g4g_torch.objects import load_object
    from g4g_torch.solver import GraspSolver, GraspSolverCfg, Player1Cfg

    s = GraspSolver("barrett", GraspSolverCfg(method="player1", dtype="float64", num_points=128,
                                              p1=Player1Cfg(W=2, escape_points=None)))
    s.player2.contact_tol = contact_tol
    obj = load_object("mug")
    r = s.solve(obj, num_grasps=3, seed=1)
    points, centre, state, omega0 = s.prepare(obj, 3, 1)
    caught = []

    def catch(fn, omega, settings, **kw):
        caught.append((fn, kw.get("fn_inner"), omega))
        raise StopIteration
    monkeypatch.setattr(P, "augmented_lagrangian", catch)
    with pytest.raises(StopIteration):
        if player == 2:
            s.player2.solve(s.hand, s.hand(r.qpos[:, :3], r.qpos[:, 3:7], r.qpos[:, 7:]), points, centre)
        else:
            delta = torch.tensor([[0.008, -0.006, 0.004, 0.003, -0.002, 0.004]], dtype=DT).expand(3, 6)
            s.player1.solve(state, omega0, points, centre, delta if escape else None)
    fn, fn_inner, w = caught[0]
    g = torch.Generator().manual_seed(7)
    idx = torch.arange(w.shape[0])
    violated = 0
    for step in range(40):
        w = w + torch.randn(w.shape, generator=g, dtype=DT) * (0.5 if step % 10 == 9 else 0.02)
        (la, ga), (lb, gb) = (_lrho_and_grad(f_, w, idx) for f_ in (fn_inner, fn))
        violated += int(bool((fn(w, idx)[1] > 0).any()))
        assert torch.allclose(la, lb, rtol=1e-10, atol=1e-15), step
        assert torch.allclose(ga, gb, rtol=1e-8, atol=1e-12), step
    assert violated >= 10


@pytest.mark.parametrize("robot", ["barrett", "shadow"])
def test_player1_stand_in_holds_the_colliding_self_pairs_along_a_walk(monkeypatch, robot):
    # the cached screen holds the self pairs too (below 3 times its margin): as the fingers
    # close onto each other in small steps (with noise), Player 1's inner stand-in has the dense
    # terms' L_rho and gradient at every step, with self-collision at most of them, and the
    # cache answers some of the steps without a new screen
    import g4g_torch.game.players as P
    from g4g_torch.objects import load_object
    from g4g_torch.solver import GraspSolver, GraspSolverCfg, Player1Cfg

    s = GraspSolver(robot, GraspSolverCfg(method="player1", dtype="float64", num_points=128, p1=Player1Cfg(W=2)))
    points, centre, state, omega0 = s.prepare(load_object("mug"), 3, 1)
    omega0 = omega0.clone()
    close = -1.0 if robot == "barrett" else 1.0  # Barrett's fingers flex towards their lower limits
    omega0[:, 6:] = 2.0 * close
    caught = []

    def catch(fn, omega, settings, **kw):
        caught.append((fn, kw.get("fn_inner")))
        raise StopIteration
    monkeypatch.setattr(P, "augmented_lagrangian", catch)
    screens = []
    monkeypatch.setattr(P, "PairScreen", lambda *a: screens.append(PairScreen(*a)) or screens[-1])
    with pytest.raises(StopIteration):
        s.player1.solve(state, omega0, points, centre, None)
    fn, fn_inner = caught[0]
    g = torch.Generator().manual_seed(3)
    idx = torch.arange(3)
    w, colliding = omega0, 0
    for step in range(100):
        w = w + torch.randn(w.shape, generator=g, dtype=DT) * 5e-4
        w[:, 6:] += 0.01 * close
        (la, ga), (lb, gb) = (_lrho_and_grad(f_, w, idx) for f_ in (fn_inner, fn))
        _, groups = s.player1.terms(state, w, points, centre, None)
        colliding += int(bool((groups["self"] > 0).any()))
        assert torch.allclose(la, lb, rtol=1e-10, atol=1e-15), step
        assert torch.allclose(ga, gb, rtol=1e-8, atol=1e-12), step
    assert colliding >= 30
    assert screens[0].screened < 3 * 100 // 2
