"""The grasp solver: configuration, the solve, its result and the firm-grasp certificate.

    from g4g_torch.solver import GraspSolver, GraspSolverCfg, IBRCfg, ALCfg, Player1Cfg, Player2Cfg
"""
from .config import ALCfg, GraspSolverCfg, IBRCfg, Player1Cfg, Player2Cfg
from .result import GraspResult
from .solver import GraspSolver
from .certificate import certify, certify_escapes

__all__ = ["GraspSolverCfg", "IBRCfg", "ALCfg", "Player1Cfg", "Player2Cfg", "GraspResult", "GraspSolver",
           "certify", "certify_escapes"]
