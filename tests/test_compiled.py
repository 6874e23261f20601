"""GraspSolverCfg.compile: Player 1's posed hand as a torch.compile graph."""
import warnings

import pytest
import torch

from g4g_torch import compiled
from g4g_torch.compiled import Compiled, CompiledBackbone, backbone
from g4g_torch.objects import ObjectModel
from g4g_torch.players import Player1
from g4g_torch.solver import GraspSolver, GraspSolverCfg


@pytest.fixture(scope="module")
def scene():
    s = GraspSolver("barrett", GraspSolverCfg(dtype="float64", T=1))
    points, centre, state, omega0 = s.prepare(ObjectModel.builtin("cylinder_can"), 3, seed=4)
    g = torch.Generator().manual_seed(0)
    moved = points[:, None, :8] + 0.003 * torch.randn(3, 2, 8, 3, generator=g, dtype=points.dtype)
    return s.hand, points, state, omega0, moved


def _run(fn, scene, rows, moved=False):
    """fn's outputs (J, spheres, foci, contacts, A[, j, n]) at the rows, and d(a sum of them)/d omega."""
    hand, points, state, omega0, mv = scene
    w = omega0[rows].clone().requires_grad_(True)
    out = fn(hand, w, state.R0[rows], state.lower[rows], state.upper[rows], points[rows], mv[rows] if moved else None)
    vals = list(out[:5])
    (sum(v.sum() for v in vals) + (vals[1] ** 2).sum() + (vals[4] ** 3).sum()).backward()
    return [v.detach() for v in out], w.grad


def test_compiled_backbone_equals_eager_in_value_and_gradient(scene):
    """The compiled graph computes the eager functions' values, gradients and arg-mins (float64;
    batch size 3 with escapes, and 1 without: torch.compile traces size 1 on its own)."""
    comp = Compiled(backbone, "barrett's posed hand")
    for rows, moved in ((torch.arange(3), True), (torch.tensor([1]), False)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            c_vals, c_grad = _run(comp, scene, rows, moved)
        if comp.failed:  # then the fallback ran, and this would compare eager with eager
            pytest.skip(f"torch.compile does not work on this machine: {comp.failed.splitlines()[0][:200]}")
        e_vals, e_grad = _run(backbone, scene, rows, moved)
        assert len(c_vals) == len(e_vals) == (7 if moved else 5)
        for c, e in zip(c_vals, e_vals):
            if e.dtype == torch.long:  # the escapes' arg-min pairs
                assert torch.equal(c, e)
            else:
                assert c.shape == e.shape and torch.allclose(c, e, rtol=1e-10, atol=1e-12)
        assert torch.allclose(c_grad, e_grad, rtol=1e-9, atol=1e-11)
        assert float(e_grad.abs().max()) > 0
    # the arg-mins are Player 1's own
    hand, points, state, omega0, mv = scene
    ps = hand(*state.pose(omega0))
    _, j, n = Player1._escape_argmin(ps, mv, None)
    e_vals, _ = _run(backbone, scene, torch.arange(3), True)
    assert torch.equal(e_vals[5], j) and torch.equal(e_vals[6], n)


def test_compiled_falls_back_to_eager_with_one_warning(scene, monkeypatch):
    def broken(fn, **kw):
        def call(*a):
            raise RuntimeError("no C++ compiler found")
        return call

    monkeypatch.setattr(compiled.torch, "compile", broken)
    comp = CompiledBackbone(scene[0])
    hand, points, state, omega0, mv = scene
    with pytest.warns(RuntimeWarning, match="torch.compile failed for barrett's posed hand .*no C\\+\\+ compiler"):
        f, ps, A, arg = comp(omega0, state.R0, state.lower, state.upper, points, mv)
    assert comp.failed.startswith("RuntimeError: no C++ compiler found")
    e = backbone(hand, omega0, state.R0, state.lower, state.upper, points, mv)
    assert torch.equal(f, e[0]) and torch.equal(ps.foci, e[2]) and torch.equal(A, e[4]) and torch.equal(arg[1], e[6])
    with warnings.catch_warnings():  # warned once; later calls run eager at once
        warnings.simplefilter("error")
        comp(omega0, state.R0, state.lower, state.upper, points)


def test_solver_compile_runs_player1_inner_solves_through_the_compiled_parts(monkeypatch):
    """compile=True routes Player 1's inner evaluations through the compiled parts: with
    torch.compile replaced by the identity, the game is the default game exactly."""
    calls = {}

    def identity(fn, **kw):
        assert kw.get("dynamic") is True

        def call(*a):
            calls[fn.__name__] = calls.get(fn.__name__, 0) + 1
            return fn(*a)
        return call

    monkeypatch.setattr(compiled.torch, "compile", identity)
    can = ObjectModel.builtin("cylinder_can")
    a = GraspSolver("barrett", GraspSolverCfg(T=2, W1=6, W2=6)).solve(can, 4, seed=2)
    b = GraspSolver("barrett", GraspSolverCfg(T=2, W1=6, W2=6, compile=True)).solve(can, 4, seed=2)
    assert calls.get("backbone", 0) > 50
    assert torch.equal(a.qpos, b.qpos) and torch.equal(a.rounds, b.rounds) and a.status == b.status
    with pytest.raises(ValueError, match="compile must be true or false"):
        GraspSolverCfg(compile="yes")
