"""The grasp solver: configuration, the solve, its result and the firm-grasp certificate.

    from g4g_torch.solver import GraspSolver, GraspSolverCfg
"""
from .config import GraspSolverCfg
from .result import GraspResult
from .solver import GraspSolver
from .certificate import certify, certify_escapes

__all__ = ["GraspSolverCfg", "GraspResult", "GraspSolver", "certify", "certify_escapes"]
