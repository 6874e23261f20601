"""Player 2 on cages whose answer is known, Player 1's constraint semantics, the AL solver."""
from dataclasses import replace

import pytest
import torch

from g4g_torch.game import energies as E
from g4g_torch.game.al import ALSettings, SparseViolations, augmented_lagrangian
from g4g_torch.hand.model import HandModel, PointSet
from g4g_torch.game.players import Player1, Player2, RobotState, move_object

DT = torch.float64
H = 0.02  # cube half-size (m)
R = 0.01  # cage sphere radius (m)
EPS = [0.01] * 3 + [0.005] * 3


def cube_grid(step=0.005):
    """Points on the faces of a cube of half-size H, on a grid that contains the face centres."""
    ticks = torch.arange(-H, H + 1e-12, step, dtype=DT)
    u, v = torch.meshgrid(ticks, ticks, indexing="ij")
    u, v = u.flatten(), v.flatten()
    faces = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            p = torch.zeros(u.numel(), 3, dtype=DT)
            p[:, axis] = sign * H
            others = [a for a in range(3) if a != axis]
            p[:, others[0]], p[:, others[1]] = u, v
            faces.append(p)
    return torch.unique(torch.cat(faces), dim=0)


def cage(open_face=None, gap=0.0):
    """Spheres tangent to each face at 5 points (centre and 4 off-centre), or ``gap`` (m) off
    it; optionally one face open."""
    centres = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            if open_face == (axis, sign):
                continue
            others = [a for a in range(3) if a != axis]
            for du, dv in [(0, 0), (0.01, 0.01), (0.01, -0.01), (-0.01, 0.01), (-0.01, -0.01)]:
                c = torch.zeros(3, dtype=DT)
                c[axis] = sign * (H + R + gap)
                c[others[0]], c[others[1]] = du, dv
                centres.append(c)
    c = torch.stack(centres)[None]
    return PointSet(spheres=c, sphere_radii=torch.full((c.shape[1],), R, dtype=DT),
                    foci=torch.zeros(1, 0, 2, 3, dtype=DT), ellipsoid_radii=torch.zeros(0, dtype=DT),
                    contacts=c[:, :1], contact_radii=torch.ones(1, dtype=DT))


def attack(ps, starts=16, contact_tol=0.0):
    pts = cube_grid()[None]
    p2 = Player2(EPS, ALSettings(), starts=starts, contact_tol=contact_tol)
    return p2.solve(None, ps, pts, torch.zeros(1, 3, dtype=DT)), pts


def test_closed_cage_has_no_escape():
    res, pts = attack(cage())
    assert bool(res.feasible[0])
    assert float(res.norm[0]) < 1e-3


def test_open_cage_escapes_through_the_open_face():
    res, pts = attack(cage(open_face=(0, 1.0)))
    d = res.delta[0]
    assert float(res.norm[0]) > 4e-3
    assert float(d[3]) > 1e-3  # it leaves through the open side, +x
    moved = move_object(pts, torch.zeros(1, 3, dtype=DT), res.delta)
    ps = cage(open_face=(0, 1.0))
    clearance = E.psi_sphere(ps.spheres, ps.sphere_radii, moved).min()
    assert float(clearance) >= -1e-5  # the escape is collision-free


def test_contact_tol_near_contacts_block_as_touching_ones_do():
    """A cage 1 mm off every face: with c = 0 (the paper) the cube moves freely within the gap;
    with c = 2 mm the near-contacts block every motion, and an open face still lets it out."""
    loose = cage(gap=1e-3)
    free, pts = attack(loose)
    assert float(free.norm[0]) > 4e-3
    held, _ = attack(loose, contact_tol=2e-3)
    assert bool(held.feasible[0]) and float(held.norm[0]) < 1e-3
    out, _ = attack(cage(open_face=(0, 1.0), gap=1e-3), contact_tol=2e-3)
    assert float(out.norm[0]) > 4e-3 and float(out.delta[0][3]) > 1e-3
    # no primitive ends below its floor: its nominal clearance capped at c
    ps = cage(open_face=(0, 1.0), gap=1e-3)
    moved = move_object(pts, torch.zeros(1, 3, dtype=DT), out.delta)
    floor = E.psi_sphere(ps.spheres, ps.sphere_radii, pts).amin(-1).clamp_max(2e-3)  # (1, K)
    assert torch.allclose(floor, torch.full_like(floor, 1e-3))
    assert float((E.psi_sphere(ps.spheres, ps.sphere_radii, moved).amin(-1) - floor).min()) >= -1e-5


def test_contact_tol_must_be_non_negative():
    with pytest.raises(ValueError, match="contact_tol"):
        Player2(EPS, contact_tol=-1e-3)


def test_escape_respects_the_box():
    res, _ = attack(cage(open_face=(2, -1.0)), starts=4)
    eps = torch.tensor(EPS, dtype=DT)
    assert bool((res.delta[0].abs() <= eps + 1e-12).all())
    assert float(res.delta[0][5]) < -1e-3  # out through -z


def test_single_start_from_zero_gradient_is_why_multistart_exists():
    # the objective's gradient vanishes at delta = 0
    w = E.s_O_inv(torch.zeros(1, 6, dtype=DT), torch.tensor(EPS, dtype=DT)).requires_grad_(True)
    d = E.s_O(w, torch.tensor(EPS, dtype=DT))
    (-((d / torch.tensor(EPS, dtype=DT)) ** 2).sum()).backward()
    assert torch.allclose(w.grad, torch.zeros_like(w.grad), atol=1e-14)


def test_al_solves_a_constrained_quadratic():
    # min (x-2)^2 s.t. x <= 1 (g = relu(x - 1)), per sample with different targets
    target = torch.tensor([2.0, 0.5, 3.0], dtype=DT)

    def fn(w, idx):
        return (w[:, 0] - target[idx]) ** 2, torch.relu(w - 1.0)

    res = augmented_lagrangian(fn, torch.zeros(3, 1, dtype=DT), ALSettings(tol=1e-7, inner_iters=50))
    assert torch.allclose(res.omega[:, 0], torch.tensor([1.0, 0.5, 1.0], dtype=DT), atol=1e-5)
    assert bool((res.violation < 1e-6).all())
    # the unconstrained sample (0.5) is feasible throughout: its multiplier stays 0
    assert float(res.mu_norm[1]) == 0.0


def test_al_batched_equals_single():
    target = torch.tensor([2.0, 0.5, 3.0], dtype=DT)

    def make(t):
        return lambda w, idx: ((w[:, 0] - t[idx]) ** 2, torch.relu(w - 1.0))

    s = ALSettings(tol=1e-9, inner_iters=50)
    batch = augmented_lagrangian(make(target), torch.zeros(3, 1, dtype=DT), s)
    for i in range(3):
        one = augmented_lagrangian(make(target[i:i + 1]), torch.zeros(1, 1, dtype=DT), s)
        assert torch.allclose(one.omega, batch.omega[i:i + 1], atol=1e-6)


def test_al_sparse_violations_equal_dense():
    # min |x - t|^2 s.t. x_i <= 1 (five constraints, some active): the stand-in that lists the
    # nonzero violations (with a dense tail) gives the same L_rho, hence the same solve
    t = torch.tensor([[2.0, 0.5, 3.0, 0.0, 1.5], [0.2, 4.0, 0.3, 2.0, 0.9]], dtype=DT)

    def fn(w, idx):
        return ((w - t[idx]) ** 2).sum(1), torch.relu(w - 1.0)

    def sparse(w, idx):
        g = torch.relu(w - 1.0)
        rows, cols = torch.nonzero(g[:, :3].detach() > 0, as_tuple=True)
        return ((w - t[idx]) ** 2).sum(1), SparseViolations(rows, cols, g[rows, cols], g[:, 3:])

    s = ALSettings(tol=1e-9, inner_iters=50)
    dense = augmented_lagrangian(fn, torch.zeros(2, 5, dtype=DT), s)
    sp = augmented_lagrangian(fn, torch.zeros(2, 5, dtype=DT), s, fn_inner=sparse)
    assert torch.allclose(dense.omega, sp.omega, atol=1e-9)
    assert torch.allclose(dense.mu, sp.mu, atol=1e-6)
    assert torch.allclose(sp.omega, t.clamp(max=1.0), atol=1e-5)


def test_al_warm_start_continues_from_multipliers():
    # min (x-2)^2 s.t. x <= 1: mu* = 2 at x* = 1. Started at x* with mu* and a grown rho, one
    # outer step suffices and the answer stays; a constraint appended since (x >= -5, inactive)
    # starts at mu = 0.
    def fn(w, idx):
        return (w[:, 0] - 2.0) ** 2, torch.cat([torch.relu(w - 1.0), torch.relu(-5.0 - w)], dim=1)

    s = ALSettings(tol=1e-7, inner_iters=50)
    cold = augmented_lagrangian(fn, torch.zeros(2, 1, dtype=DT), s)
    assert cold.mu.shape == (2, 2) and float(cold.mu[0, 1]) == 0.0
    warm = augmented_lagrangian(fn, cold.omega, s, mu0=cold.mu[:, :1], rho_init=cold.rho, min_outer=1)
    assert torch.allclose(warm.omega, cold.omega, atol=1e-6)
    assert int(warm.outer_steps.max()) < int(cold.outer_steps.min())
    assert torch.allclose(warm.mu[:, 0], torch.full((2,), 2.0, dtype=DT), atol=1e-3)
    with pytest.raises(ValueError, match="mu0"):
        augmented_lagrangian(fn, cold.omega, s, mu0=torch.zeros(2, 3, dtype=DT))


@pytest.fixture(scope="module")
def barrett():
    return HandModel.from_name("barrett", dtype=DT)


def test_player1_escape_term_semantics(barrett):
    """phi(x_R, exp(delta)) <= 0 is a min over pairs: satisfied when any primitive penetrates."""
    p1 = Player1(barrett)
    B = 1
    q = barrett.q_init[None]
    ps = barrett(torch.zeros(B, 3, dtype=DT), torch.eye(3, dtype=DT)[None], q)
    c = ps.spheres[0, 0]
    # an object point right next to sphere 0, outside it by 1 mm
    n = torch.tensor([1.0, 0, 0], dtype=DT)
    pts = (c + (ps.sphere_radii[0] + 1e-3) * n)[None, None]
    centre = pts[0].mean(0, keepdim=True)
    # moving the object 2 mm towards the sphere makes it penetrate: the escape is blocked
    toward = torch.zeros(1, 6, dtype=DT)
    toward[0, 3:] = -2e-3 * n
    away = -toward
    assert float(p1.escape_violation(ps, pts, centre, toward)) == 0.0
    assert float(p1.escape_violation(ps, pts, centre, away)) > 0.0
    # zero twist: nothing to block
    assert float(p1.escape_violation(ps, pts, centre, torch.zeros(1, 6, dtype=DT))) == 0.0
    # moving it 0.5 mm closer leaves it outside: a near-contact does not block (the paper's phi)
    assert float(p1.escape_violation(ps, pts, centre, toward / 4)) > 0.0


def test_player1_nominal_constraint_is_per_pair(barrett):
    p1 = Player1(barrett)
    lower = torch.cat([torch.full((3,), -0.1), torch.full((3,), -0.5), barrett.lower]).to(DT)[None]
    upper = torch.cat([torch.full((3,), 0.1), torch.full((3,), 0.5), barrett.upper]).to(DT)[None]
    st = RobotState(torch.eye(3, dtype=DT)[None], lower, upper)
    x = torch.cat([torch.zeros(6, dtype=DT), barrett.q_init])[None]
    ps = barrett(torch.zeros(1, 3, dtype=DT), torch.eye(3, dtype=DT)[None], barrett.q_init[None])
    pts = torch.stack([ps.spheres[0, 0], ps.spheres[0, 1]])[None]  # two points at sphere centres
    f, groups = p1.terms(st, st.omega(x), pts, pts[0].mean(0, keepdim=True), None)
    g = groups["nominal"]
    assert g.shape == (1, (barrett.K + barrett.L) * 2)
    assert int((g > 0).sum()) >= 2  # every penetrating pair is its own constraint
    assert "escape" not in groups  # the Player1 baseline has no escape term


def test_pruning_is_exact():
    ps = cage(open_face=(0, 1.0))
    pts = cube_grid()[None]
    p2 = Player2(EPS, ALSettings(), starts=6)
    pruned = p2.prune(ps, pts, torch.zeros(1, 3, dtype=DT))
    assert pruned.shape[1] <= pts.shape[1]
    a = p2.solve(None, ps, pts, torch.zeros(1, 3, dtype=DT), prune=True)
    b = p2.solve(None, ps, pts, torch.zeros(1, 3, dtype=DT), prune=False)
    assert abs(float(a.norm[0]) - float(b.norm[0])) < 1e-4
    # a far-away cloud is pruned to (padded) nothing that matters
    far = pts + torch.tensor([1.0, 0, 0], dtype=DT)
    assert p2.prune(ps, far, torch.tensor([[1.0, 0, 0]], dtype=DT)).shape[1] == 1


def test_certificate_free_object_escapes_fully_and_penetration_is_stuck(barrett):
    from types import SimpleNamespace

    from g4g_torch.solver import certify

    q = barrett.q_init[None]
    pose = dict(root_pos=torch.zeros(1, 3, dtype=DT), root_quat=torch.tensor([[1.0, 0, 0, 0]], dtype=DT),
                joint_angles=q)
    # a small cloud far from the hand: every twist in the box is free -> the box's corner
    far = cube_grid()[None] * 0.5 + torch.tensor([1.0, 0, 0], dtype=DT)
    esc = certify(barrett, SimpleNamespace(object_points=far, **pose), starts=4)
    corner = float(torch.tensor([0.01] * 3 + [0.005] * 3).norm())
    assert abs(float(esc[0]) - corner) < 2e-3
    # a cloud through the palm: no collision-free start exists -> inf (stuck, not firm)
    ps = barrett(pose["root_pos"], torch.eye(3, dtype=DT)[None], q)
    inside = ps.spheres[0, :1] + 1e-3 * cube_grid()
    esc = certify(barrett, SimpleNamespace(object_points=inside[None], **pose), starts=4)
    assert torch.isinf(esc[0])


@pytest.mark.parametrize("select,reduce", [
    (E.select_penetrating, lambda v: torch.relu(-v).sum(1)),
    (E.select_min, lambda v: v.amin(1)),
])
def test_psi_active_equals_psi_in_value_and_gradient(select, reduce):
    g = torch.Generator().manual_seed(0)
    B, K, L, N = 3, 4, 5, 50
    c = (torch.randn(B, K, 3, generator=g, dtype=DT) * 0.03).requires_grad_()
    f = (torch.randn(B, L, 2, 3, generator=g, dtype=DT) * 0.03).requires_grad_()
    pts = (torch.randn(B, N, 3, generator=g, dtype=DT) * 0.03).requires_grad_()
    sr, er = torch.rand(K, generator=g, dtype=DT) * 0.02, torch.rand(L, generator=g, dtype=DT) * 0.01
    a = reduce(E.psi(c, sr, f, er, pts))
    b = reduce(E.psi_active(c, sr, f, er, pts, select))
    assert float(a.detach().abs().max()) > 0  # something penetrates: the test is not vacuous
    ga = torch.autograd.grad(a.sum(), (c, f, pts))
    gb = torch.autograd.grad(b.sum(), (c, f, pts))
    assert torch.allclose(a, b, atol=1e-12)
    for x, y in zip(ga, gb):
        assert torch.allclose(x, y, atol=1e-10)


def test_J_active_equals_J():
    g = torch.Generator().manual_seed(1)
    c = (torch.randn(2, 3, 3, generator=g, dtype=DT) * 0.05).requires_grad_()
    pts = torch.randn(2, 40, 3, generator=g, dtype=DT) * 0.03
    r = torch.tensor([0.001, 0.002, 0.003], dtype=DT)
    a, b = E.J(c, r, pts), E.J_active(c, r, pts)
    assert float(a.min()) > 0
    assert torch.allclose(a, b, atol=1e-14)
    assert torch.allclose(torch.autograd.grad(a.sum(), c)[0], torch.autograd.grad(b.sum(), c)[0], atol=1e-12)


def test_player1_sparse_terms_equal_dense(barrett):
    """The sparse evaluation (graphs over penetrating pairs, escape min over the points that can
    hold it) gives Player 1 the same terms and gradient as the dense one."""
    from g4g_torch.objects import ObjectModel
    from g4g_torch.solver import GraspSolver, GraspSolverCfg

    s = GraspSolver(barrett, GraspSolverCfg(dtype="float64"))
    B = 4
    points, centre, state, omega0 = s.prepare(ObjectModel.builtin("cube_small"), B, 0)
    gen = torch.Generator().manual_seed(2)
    omega0 = omega0 + 0.3 * torch.randn(omega0.shape, generator=gen, dtype=DT)  # some penetration
    delta = torch.randn(B, 3, 6, generator=gen, dtype=DT) * torch.tensor(EPS, dtype=DT)
    out = []
    for sparse in (True, False):
        s.player1.sparse = sparse
        w = omega0.clone().requires_grad_(True)
        f, groups = s.player1.terms(state, w, points, centre, delta)
        loss = 1e3 * f.sum() + sum((v * torch.linspace(1, 2, v.shape[1], dtype=DT)).sum() for v in groups.values())
        out.append((f.detach(), {k: v.detach() for k, v in groups.items()}, torch.autograd.grad(loss, w)[0]))
    (fa, ga, da), (fb, gb, db) = out
    assert float(ga["nominal"].max()) > 0 and float(ga["escape"].max()) > 0
    assert torch.allclose(fa, fb, atol=1e-14)
    for k in ga:
        assert torch.allclose(ga[k], gb[k], atol=1e-12), k
    assert torch.allclose(da, db, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("delta,escape_points", [(False, 32), (True, 32), (True, None)])
def test_player1_sparse_solve_equals_dense(barrett, delta, escape_points):
    """Player 1's sparse inner stand-in (the penetrating nominal pairs, the colliding self pairs,
    each escape's arg-min pair) drives the same solve as the dense terms, from starts with
    penetration and self-collision."""
    from g4g_torch.objects import ObjectModel
    from g4g_torch.solver import GraspSolver, GraspSolverCfg, Player1Cfg

    s = GraspSolver(barrett, GraspSolverCfg(dtype="float64", p1=Player1Cfg(escape_points=escape_points)))
    B = 4
    points, centre, state, omega0 = s.prepare(ObjectModel.builtin("cube_small"), B, 0)
    gen = torch.Generator().manual_seed(5)
    omega0 = omega0 + 0.3 * torch.randn(omega0.shape, generator=gen, dtype=DT)
    omega0[:, 6:] = -3.0  # fingers closed hard (Barrett flexes negative): they collide with each other
    d = torch.randn(B, 6, generator=gen, dtype=DT) * torch.tensor(EPS, dtype=DT) if delta else None
    p1 = s.player1
    _, groups = p1.terms(state, omega0, points, centre, d)
    assert float(groups["self"].max()) > 0 and float(groups["nominal"].max()) > 0
    settings = ALSettings(inner_iters=6, max_outer=2, min_outer=1)
    out = []
    for sparse in (True, False):
        p1.sparse, p1.settings = sparse, settings
        out.append(p1.solve(state, omega0, points, centre, d))
    assert torch.allclose(out[0].omega, out[1].omega, atol=1e-8)
    assert torch.allclose(out[0].violation, out[1].violation, atol=1e-10)


@pytest.mark.parametrize("with_floor", [False, True])
def test_player2_sparse_violation_equals_dense(with_floor):
    """Player 2's violations and their gradient, sparse against dense, with and without the
    floors of contact_tol, at twists that make some pairs violate."""
    ps = cage(open_face=(0, 1.0), gap=1e-3)
    pts = cube_grid()[None].expand(8, -1, -1)
    gen = torch.Generator().manual_seed(4)
    delta = (torch.rand(8, 6, generator=gen, dtype=DT) * 2 - 1) * torch.tensor(EPS, dtype=DT)
    floor = None
    if with_floor:
        nominal = E.psi_sphere(ps.spheres, ps.sphere_radii, pts[:1])  # (1, K, N)
        floor = nominal.amin(-1, keepdim=True).clamp_max(2e-3).expand(8, -1, pts.shape[1]).flatten(1)
    out = []
    for sparse in (True, False):
        d = delta.clone().requires_grad_(True)
        moved = move_object(pts, torch.zeros(8, 3, dtype=DT), d)
        g = Player2(EPS, sparse=sparse).violation(ps.spheres.expand(8, -1, -1), ps.sphere_radii,
                                                  ps.foci.expand(8, -1, -1, -1), ps.ellipsoid_radii, moved, floor)
        out.append((g.detach(), torch.autograd.grad((g * g).sum() + g.sum(), d)[0]))
    assert float(out[0][0].max()) > 0
    assert torch.allclose(out[0][0], out[1][0], atol=1e-14)
    assert torch.allclose(out[0][1], out[1][1], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("inner", ["torch", "batched"])
def test_player2_sparse_equals_dense(inner):
    """With torch.optim.LBFGS the sparse inner solves take the dense ones' path. The per-grasp
    solver's line search tries steps that cross pairs the sparse solve does not see, so its two
    paths part and end at two escapes through the open face whose lengths differ by under 1 %."""
    ps = cage(open_face=(0, 1.0))
    pts = cube_grid()[None]
    res = []
    for sparse in (True, False):  # sparse: the inner solves see the violated pairs only
        p2 = Player2(EPS, ALSettings(inner=inner), starts=6, sparse=sparse)
        res.append(p2.solve(None, ps, pts, torch.zeros(1, 3, dtype=DT)))
    for r in res:
        assert bool(r.feasible[0]) and float(r.delta[0, 3]) > 3e-3  # out through +x
    if inner == "torch":
        assert torch.allclose(res[0].delta, res[1].delta, atol=1e-9)
    else:
        assert abs(float(res[0].norm[0]) / float(res[1].norm[0]) - 1) < 0.02


def test_restricted_escape_min_is_conservative(barrett):
    """Player 1's inner solves take each escape's min over the closest points only: that min is
    never below the exact one (an escape it counts as blocked is blocked), and with k = N it is
    the exact one."""
    from g4g_torch.objects import ObjectModel
    from g4g_torch.solver import GraspSolver, GraspSolverCfg

    s = GraspSolver(barrett, GraspSolverCfg(dtype="float64"))
    B = 4
    points, centre, state, omega0 = s.prepare(ObjectModel.builtin("cube_small"), B, 0)
    gen = torch.Generator().manual_seed(3)
    omega = omega0 + 0.3 * torch.randn(omega0.shape, generator=gen, dtype=DT)
    delta = torch.randn(B, 3, 6, generator=gen, dtype=DT) * torch.tensor(EPS, dtype=DT)
    ps = barrett(*state.pose(omega))
    p1 = s.player1
    exact = p1.escape_violation(ps, points, centre, delta)
    cand = p1.escape_candidates(ps, points, centre, delta, 8)
    assert cand.shape == (B, 3, 8)
    assert torch.all(p1.escape_violation_restricted(ps, points, centre, delta, cand) >= exact - 1e-15)
    full = p1.escape_candidates(ps, points, centre, delta, points.shape[1])
    assert torch.allclose(p1.escape_violation_restricted(ps, points, centre, delta, full), exact, atol=1e-14)
    # the per-evaluation part alone, from the moved candidates cached per outer step, with its gradient
    moved, has = p1.escape_moved_candidates(points, centre, delta, full)
    assert moved.shape == (B, 3, points.shape[1], 3) and has.shape == (B, 3)
    w = omega.clone().requires_grad_(True)
    ps_w = barrett(*state.pose(w))
    g_at = torch.autograd.grad(p1.escape_violation_at(ps_w, moved, has).sum(), w)[0]
    g_exact = torch.autograd.grad(p1.escape_violation(barrett(*state.pose(w)), points, centre, delta).sum(), w)[0]
    assert float(exact.max()) > 0 and float(g_exact.abs().max()) > 0  # some escape is open
    assert torch.allclose(g_at, g_exact, atol=1e-12)


def test_al_constraint_scale_reaches_the_same_solution_in_fewer_steps():
    """min (x - 2)^2 s.t. x <= 1e-3 (metres): the scaled AL weighs the violation in mm."""
    def fn(w, idx):
        return 1e-6 * (w[:, 0] - 2.0) ** 2, torch.relu(w - 1e-3)

    w0 = torch.zeros(2, 1, dtype=DT)
    plain = augmented_lagrangian(fn, w0, ALSettings(tol=1e-7, min_outer=1))
    scaled = augmented_lagrangian(fn, w0, ALSettings(tol=1e-7, min_outer=1, constraint_scale=1e3))
    assert float(scaled.violation.max()) < 1e-7
    assert abs(float(scaled.omega[0, 0]) - 1e-3) < 1e-6
    assert int(scaled.outer_steps.max()) < int(plain.outer_steps.max()) or float(plain.violation.max()) > 1e-7


def test_al_per_sample_scale():
    """``scale`` (B,) multiplies constraint_scale row by row: a uniform one is the settings' scale,
    and a mixed one gives each row its own multiplier units (min (x - 2)^2 s.t. x <= 1: at the
    solution mu * scale = 2, so the scaled row's mu is 10 times smaller)."""
    def fn(w, idx):
        return (w[:, 0] - 2.0) ** 2, torch.relu(w - 1.0)

    w0 = torch.full((2, 1), 3.0, dtype=DT)
    st = ALSettings(tol=1e-8, min_outer=100)
    uniform = augmented_lagrangian(fn, w0, st, scale=torch.full((2,), 10.0, dtype=DT))
    scaled = augmented_lagrangian(fn, w0, replace(st, constraint_scale=10.0))
    assert torch.equal(uniform.omega, scaled.omega) and torch.equal(uniform.mu, scaled.mu)
    mixed = augmented_lagrangian(fn, w0, st, scale=torch.tensor([1.0, 10.0], dtype=DT))
    assert torch.allclose(mixed.omega, torch.ones(2, 1, dtype=DT), atol=1e-6)
    assert float(mixed.mu[0, 0]) == pytest.approx(2.0, rel=1e-3)
    assert float(mixed.mu[1, 0]) == pytest.approx(0.2, rel=1e-3)


def test_al_inner_stand_in_and_outer_hook():
    calls = []

    def fn(w, idx):
        return (w[:, 0] - 1.0) ** 2, torch.relu(w - 0.5)

    def fn_inner(w, idx):  # a (here: identical) stand-in, counted
        calls.append("inner")
        return fn(w, idx)

    res = augmented_lagrangian(fn, torch.zeros(3, 1, dtype=DT), ALSettings(tol=1e-4, min_outer=100),
                               fn_inner=fn_inner, on_outer=lambda w, idx: calls.append(("outer", idx.numel())))
    assert calls and calls[0] == ("outer", 3)
    assert "inner" in calls
    assert float(res.violation.max()) < 1e-4
    assert torch.allclose(res.omega, torch.full((3, 1), 0.5, dtype=DT), atol=1e-3)


def test_player1_escape_margin_asks_for_penetration_beyond_player2s_tolerance(barrett):
    """A block that penetrates the moved object by less than the margin is not a block."""
    p1 = Player1(barrett)
    ps = barrett(torch.zeros(1, 3, dtype=DT), torch.eye(3, dtype=DT)[None], barrett.q_init[None])
    c = ps.spheres[0, 0]
    n = torch.tensor([1.0, 0, 0], dtype=DT)
    pts = (c + (ps.sphere_radii[0] + 1e-3) * n)[None, None]  # 1 mm outside sphere 0
    centre = pts[0].mean(0, keepdim=True)
    toward = torch.zeros(1, 6, dtype=DT)
    toward[0, 3:] = -(1e-3 + 5e-5) * n  # moved 50 um into the sphere
    assert float(p1.escape_violation(ps, pts, centre, toward)) == 0.0
    p1.escape_margin = 1e-4
    assert abs(float(p1.escape_violation(ps, pts, centre, toward)) - 5e-5) < 1e-9
