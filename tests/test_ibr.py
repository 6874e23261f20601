"""Iterated best response: stop rules, classification, best iterate; solver determinism, baseline."""
from dataclasses import dataclass
from types import SimpleNamespace

import pytest
import torch

from g4g_torch.game.ibr import STATUS_NAMES, IBRSettings, ibr
from g4g_torch.objects import ObjectModel
from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg, IBRCfg, Player1Cfg, Player2Cfg

DT = torch.float64


def d(*v):
    return torch.tensor(v, dtype=DT)


A = d(0.004, 0, 0, 0.002, 0, 0)
# scripted escapes per sample, per round
SCRIPTS = {
    0: [d(0.01, 0, 0, 0, 0, 0), d(0.0005, 0, 0, 0, 0, 0)],  # converged at round 2
    1: [A, -A, A, -A],  # alternates: a cycle at round 3
    2: [A * 2, A * 2, A * 2],  # no change: stalled at round 2
    3: [d(0.01, 0, 0, 0, 0, 0), d(0, 0.002, 0, 0, 0, 0), d(0, 0, 0.009, 0, 0, 0), d(0, 0, 0, 0.003, 0, 0)],
    4: [d(0, 0, 0, 0, 0, 0)],  # Player 2 finds no collision-free start: the grasp penetrates
}


@dataclass
class FakeState:
    tag: torch.Tensor  # (B, 1): rows are carried through the game's slots

    def subset(self, idx):
        return FakeState(self.tag[idx])

    def pose(self, omega):
        B = omega.shape[0]
        return torch.zeros(B, 3, dtype=DT), torch.eye(3, dtype=DT).expand(B, 3, 3), omega


class FakeP1:
    def __init__(self):
        self.hand = lambda t, r, q: SimpleNamespace(q=q)
        self.seen_deltas = []

    def solve(self, state, omega, points, centre, delta):
        self.seen_deltas.append(delta.clone())
        return SimpleNamespace(omega=omega + 1.0, mu_norm=torch.zeros(len(omega)), rho=torch.ones(len(omega)),
                               fevals=1)

    def terms(self, state, omega, points, centre, delta):
        B = omega.shape[0]
        return torch.zeros(B, dtype=DT), {"nominal": torch.zeros(B, 1, dtype=DT), "self": torch.zeros(B, 0, dtype=DT)}


class FakeP2:
    def __init__(self):
        self.round = {}

    def solve(self, hand, ps, points, centre):
        ids = points[:, 0, 0].long().tolist()
        out = []
        for i in ids:
            r = self.round.get(i, 0)
            out.append(SCRIPTS[i][min(r, len(SCRIPTS[i]) - 1)])
            self.round[i] = r + 1
        delta = torch.stack(out)
        feasible = torch.tensor([i != 4 for i in ids])
        return SimpleNamespace(delta=delta, mu_norm=torch.zeros(len(ids)), rho=torch.ones(len(ids)), fevals=1,
                               feasible=feasible)


def run(T=4, capacity=None, on_round=None, **kw):
    B = len(SCRIPTS)
    points = torch.zeros(B, 2, 3, dtype=DT)
    points[:, 0, 0] = torch.arange(B, dtype=DT)
    p1, p2 = FakeP1(), FakeP2()
    out = ibr(p1, p2, FakeState(torch.zeros(B, 1, dtype=DT)), torch.zeros(B, 2, dtype=DT), points, torch.zeros(B, 3, dtype=DT),
              IBRSettings(T=T, **kw), on_round=on_round, capacity=capacity)
    return out, p1


def test_stop_rules_and_classification():
    out, _ = run()
    status = [STATUS_NAMES[i] for i in out.status.tolist()]
    assert status == ["converged", "cycle", "stalled", "max_rounds", "infeasible"]
    assert out.rounds.tolist() == [2, 3, 2, 4, 1]


def test_best_iterate_is_the_smallest_escape():
    out, _ = run()
    # sample 3's escapes: 0.01, 0.002, 0.009, 0.003 -> round 2 is the best
    assert int(out.best_round[3]) == 2
    assert torch.allclose(out.delta[3], SCRIPTS[3][1])
    # sample 0 converged at round 2: that iterate is returned with its (tiny) escape
    assert int(out.best_round[0]) == 2
    assert float(out.delta[0].norm()) < 1e-3
    # the fake Player 1 adds 1 per round: the returned omega is the round-2 iterate
    assert torch.allclose(out.omega[3], torch.full((2,), 2.0, dtype=DT))


def test_player1_answers_the_previous_escape():
    out, p1 = run()
    # round 1 answers delta^0 = 0, round 2 answers delta^1
    assert torch.all(p1.seen_deltas[0] == 0)
    assert torch.allclose(p1.seen_deltas[1][3], SCRIPTS[3][0])


def test_stall_rule_compares_the_twists_not_their_norms():
    # the alternating sample's escapes have equal norms from round 2 on, but they are new twists:
    # it is not stalled there (the paper's test on |delta| would stop it), it plays on to a cycle
    out, _ = run()
    assert float(SCRIPTS[1][0].norm()) == float(SCRIPTS[1][1].norm())
    assert STATUS_NAMES[int(out.status[1])] == "cycle" and int(out.rounds[1]) == 3


@pytest.mark.parametrize("capacity", [1, 2, 3])
def test_refilled_slots_give_the_games_of_one_batch(capacity):
    # continuous batching: a finished game's slot takes the next game; each game keeps its own
    # round count, so its result is the one it gets in a batch of all games
    ref, _ = run()
    active, rounds = [], []
    out, _ = run(capacity=capacity, on_round=lambda t, s: (active.append(s["active"]), rounds.append(s["rounds"])))
    for name in ("status", "rounds", "best_round", "omega", "delta"):
        assert torch.equal(getattr(out, name), getattr(ref, name)), name
    assert torch.equal(torch.nan_to_num(out.delta_trace, 9.0), torch.nan_to_num(ref.delta_trace, 9.0))
    assert max(active) <= capacity
    # the slots never idle while games wait: every step but the tail plays `capacity` games
    games_rounds = int(ref.rounds.sum())
    assert sum(active) == games_rounds and len(active) < games_rounds or capacity == 1
    assert any(int(r.min()) == 1 for r in rounds[1:])  # a game entered after the first step


def test_trace_has_nan_after_stop():
    out, _ = run()
    assert torch.isnan(out.delta_trace[2, 0]) and not torch.isnan(out.delta_trace[1, 0])


# ---------------------------------------------------------------- the real solver, small settings

SMALL = dict(num_points=96, ibr=IBRCfg(T=2), al=ALCfg(inner_iters=8), p1=Player1Cfg(W=6), p2=Player2Cfg(W=6, starts=4))


@pytest.fixture(scope="module")
def cube():
    return ObjectModel.builtin("cube_small", num_surface_samples=4096)


def test_same_seed_same_result(cube):
    s = GraspSolver("barrett", GraspSolverCfg(**SMALL))
    a = s.solve(cube, num_grasps=2, seed=3)
    b = s.solve(cube, num_grasps=2, seed=3)
    assert torch.equal(a.joint_angles, b.joint_angles) and torch.equal(a.root_pos, b.root_pos)
    assert a.status == b.status
    c = s.solve(cube, num_grasps=2, seed=4)
    assert not torch.equal(a.root_pos, c.root_pos)


def test_player1_baseline(cube):
    s = GraspSolver("barrett", GraspSolverCfg(method="player1", **SMALL))
    r = s.solve(cube, num_grasps=2, seed=0)
    assert r.status == ["player1", "player1"]
    assert r.qpos.shape == (2, 7 + 8)
    assert torch.allclose(r.root_quat.norm(dim=1), torch.ones(2, dtype=r.root_quat.dtype))
    # joint angles inside the limits, by construction of the squash
    lo, hi = s.hand.lower.cpu(), s.hand.upper.cpu()
    assert bool(((r.joint_angles >= lo) & (r.joint_angles <= hi)).all())


def test_game_result_fields(cube):
    s = GraspSolver("barrett", GraspSolverCfg(**SMALL))
    r = s.solve(cube, num_grasps=2, seed=0)
    assert set(r.status) <= set(STATUS_NAMES)
    assert r.rounds.max() <= 2 and r.delta.shape == (2, 6)
    assert set(r.violation) >= {"nominal", "self"}
    assert r.seconds > 0 and r.J.shape == (2,)


def test_grasp_file_rebuilds_the_scene(cube, tmp_path):
    from g4g_torch.data.schema import load_scene, save_grasps

    s = GraspSolver("barrett", GraspSolverCfg(method="player1", **SMALL))
    r = s.solve(cube, num_grasps=2, seed=7)
    save_grasps(tmp_path / "g.npz", r, s.hand, cube, s.cfg)
    data, hand, obj, clouds = load_scene(tmp_path / "g.npz")
    assert torch.equal(clouds.to(r.object_points.dtype), r.object_points)
    assert data["qpos"].shape == (2, 15) and list(data["status"]) == r.status
    assert not list(tmp_path.glob(".tmp_*"))


def test_initial_poses_start_free_of_the_object():
    from g4g_torch.game import energies as E

    # without the back-off, all of these shadow starts begin inside the cube (thumb opposed in
    # front of the palm)
    s = GraspSolver("shadow", GraspSolverCfg(num_points=256))
    obj = ObjectModel.builtin("cube_small", num_surface_samples=8192)
    points, centre, state, omega0 = s.prepare(obj, 6, seed=0)
    trans, rot, q = state.pose(omega0)
    with torch.no_grad():
        ps = s.hand(trans, rot, q)
        pen = E.penetration_depth(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, points)
    assert bool((pen <= 1e-6).all()), pen


def test_player1_rescue_re_solves_penetrating_samples_only():
    """Samples that end inside the object are solved again from their start with stiffer
    penalties; the answer is kept only where it penetrates less, the others are untouched.

    The scene: allegro on the sphere, seed 6, where the paper's schedule lets links thread
    through the sparse cloud while rho is still 1 and stay there (2 of the 6 starts) with the
    shared torch.optim.LBFGS; the per-grasp solver ends none of them inside, so the scene uses
    the former (the rescue does not depend on the inner solver)."""
    sphere = ObjectModel.builtin("sphere")
    kw = dict(method="player1", al=ALCfg(inner_solver="torch"))
    plain = GraspSolver("allegro", GraspSolverCfg(p1=Player1Cfg(W=6, rescue_scale=None), **kw))
    rescue = GraspSolver("allegro", GraspSolverCfg(p1=Player1Cfg(W=6, rescue_scale=10.0), **kw))
    points, centre, state, omega0 = plain.prepare(sphere, 6, seed=6)
    a = plain.player1.solve(state, omega0, points, centre, None)
    b = rescue.player1.solve(state, omega0, points, centre, None)
    pen_a = plain.player1.penetration(state, a.omega, points)
    pen_b = rescue.player1.penetration(state, b.omega, points)
    assert int((pen_a > 1e-3).sum()) >= 2  # the scene has penetrating answers to rescue
    assert bool((pen_b <= pen_a).all()) and b.rescued >= 1
    assert int((pen_b > 1e-3).sum()) < int((pen_a > 1e-3).sum())
    fine = pen_a <= 1e-4
    assert torch.equal(a.omega[fine], b.omega[fine])
    with pytest.raises(ValueError, match="p1.rescue_scale must be > 0 or None, got -1.0"):
        GraspSolver("barrett", GraspSolverCfg(p1=Player1Cfg(rescue_scale=-1.0)))


def test_prepare_with_normals_gives_the_same_draws(cube):
    """GraspSolver.prepare(with_normals=True) adds the clouds' outward normals to the same draws."""
    s = GraspSolver("barrett", GraspSolverCfg(**SMALL))
    base = s.prepare(cube, 2, seed=3)
    points, centre, state, omega0, normals = s.prepare(cube, 2, seed=3, with_normals=True)
    for a, b in zip(base[:2] + base[3:], (points, centre, omega0)):
        assert torch.equal(a, b)
    _, _, face = cube.mesh.nearest.on_surface(points[0].numpy())
    assert torch.allclose(normals[0], torch.as_tensor(cube.mesh.face_normals[face], dtype=normals.dtype), atol=1e-6)


@pytest.mark.parametrize("key", ["tune_malloc"])
def test_solver_switches_must_be_booleans(key):
    """'False' as a string is truthy: a switch given as anything but a bool is an error naming it."""
    for bad in ("False", "true", 0, None):
        with pytest.raises(ValueError, match=f"{key} must be true or false, got {bad!r}"):
            GraspSolverCfg(**{key: bad})
    GraspSolverCfg(**{key: True})


def test_float32_game_runs_in_float32_and_is_deterministic(cube):
    """dtype='float32': the hand and the clouds are float32, the same seed gives the same grasps,
    the answers are penetration-free to float32 precision, and a float64 certificate attacks them."""
    from g4g_torch.hand.model import HandModel
    from g4g_torch.solver import certify

    s = GraspSolver("barrett", GraspSolverCfg(dtype="float32", **SMALL))
    assert s.hand.dtype == torch.float32
    a = s.solve(cube, num_grasps=3, seed=5)
    b = s.solve(cube, num_grasps=3, seed=5)
    assert a.object_points.dtype == torch.float32
    assert torch.equal(a.joint_angles, b.joint_angles) and a.status == b.status
    for t in (a.root_pos, a.root_quat, a.joint_angles, a.J, a.delta_norm):
        assert torch.isfinite(t).all()
    assert float(a.violation["nominal"].max()) < 1e-3
    esc = certify(s.hand, a, starts=4)  # the judge runs on a float64 copy of the hand
    assert s.hand.dtype == torch.float32
    assert esc.dtype == torch.float64 and esc.shape == (3,)
    assert torch.equal(esc, certify(HandModel("barrett", dtype=torch.float64), a, starts=4))
    assert bool((torch.isinf(esc) | ((esc >= 0) & (esc <= 0.0195))).all())  # 0.0195: the eps box's corner


def test_cosine_of_zero_twists_is_zero_in_float32():
    from g4g_torch.game.ibr import _cos

    z = torch.zeros(2, 6)
    assert torch.equal(_cos(z, z), torch.zeros(2))


def test_solver_leaves_the_callers_hand_as_it_was():
    """GraspSolver moves a copy of a hand of another dtype (nn.Module.to would work in place)."""
    from g4g_torch.hand.model import HandModel

    h = HandModel("barrett", dtype=torch.float64)
    s = GraspSolver(h, GraspSolverCfg(dtype="float32"))
    assert h.dtype == torch.float64 and s.hand.dtype == torch.float32 and s.hand is not h
    assert all(b.dtype == torch.float64 for b in h.buffers() if b.is_floating_point())
    assert GraspSolver(h, GraspSolverCfg(dtype="float64")).hand is h


def test_hand_config_caps_player1_inner_iterations():
    """GraspSolverCfg.p1.inner_iters = None takes al.inner_iters capped at the hand config's
    solver.p1_inner_iters (the shipped Allegro's 20); a value set in the cfg wins; the caller's cfg
    is not changed."""
    import dataclasses

    from g4g_torch.hand.model import HandModel

    cfg = GraspSolverCfg()
    assert GraspSolver("allegro", cfg).player1.settings.inner_iters == 20
    assert cfg.p1.inner_iters is None
    assert GraspSolver("barrett", cfg).player1.settings.inner_iters == cfg.al.inner_iters == 30
    h = HandModel("barrett")
    h.config = dataclasses.replace(h.config, solver={"p1_inner_iters": 12})
    s = GraspSolver(h, cfg)
    assert s.cfg.p1.inner_iters == 12 and s.player1.settings.inner_iters == 12
    assert cfg.p1.inner_iters is None and s.cfg.p1 is not cfg.p1 and s.cfg.al is not cfg.al
    assert s.player2.settings.inner_iters == 30  # Player 2 keeps al.inner_iters
    assert GraspSolver(h, GraspSolverCfg(al=ALCfg(inner_iters=8))).player1.settings.inner_iters == 8
    assert GraspSolver(h, GraspSolverCfg(p1=Player1Cfg(inner_iters=25))).player1.settings.inner_iters == 25
