"""The same solver on CUDA: CUDA answers against CPU answers in float64 (skips without CUDA)."""
import pytest
import torch

from g4g_torch.objects import load_object
from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg, Player1Cfg

pytestmark = [pytest.mark.gpu,
              pytest.mark.skipif(not torch.cuda.is_available(), reason="CUDA is not available in this torch build")]


@pytest.mark.parametrize("inner", ["torch", "batched"])
def test_cuda_player1_terms_and_short_solve_match_the_cpu(inner):
    obj = load_object("cube_small")
    out = {}
    for dev in ("cpu", "cuda"):
        s = GraspSolver("barrett", GraspSolverCfg(method="player1", dtype="float64", device=dev,
                                                  al=ALCfg(inner_solver=inner, inner_iters=3), p1=Player1Cfg(W=1)))
        points, centre, state, omega0 = s.prepare(obj, 4, 0)
        f, groups = s.player1.terms(state, omega0, points, centre, None)
        r = s.player1.solve(state, omega0, points, centre, None)
        out[dev] = (f.cpu(), groups["nominal"].cpu(), r.omega.cpu())
    for a, b in zip(out["cpu"], out["cuda"]):
        assert torch.allclose(a, b, atol=1e-6, rtol=0), float((a - b).abs().max())
