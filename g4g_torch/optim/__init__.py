"""Optimisers for batches of independent problems.

- :func:`batched_lbfgs` / :class:`BatchedLBFGS`: per-sample L-BFGS (own history, own weak-Wolfe
  line search in rounds of one batched evaluation, own stop tests), a batch-independent replacement for
  ``torch.optim.LBFGS`` on a summed batch objective. Settings in :class:`LBFGSCfg`, outcome in
  :class:`LBFGSResult`.
"""
from .lbfgs import BatchedLBFGS, LBFGSCfg, LBFGSResult, batched_lbfgs

__all__ = ["BatchedLBFGS", "LBFGSCfg", "LBFGSResult", "batched_lbfgs"]
