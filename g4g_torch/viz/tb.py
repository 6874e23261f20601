"""TensorBoard logging of the game: one call per IBR round.

Per round: |delta| (median and histogram), J, each constraint group's violation, the
magnitudes of mu and rho of both players, L-BFGS function evaluations, the fractions converged
and in a cycle, and per-sample traces of |delta| for a few samples (fixed points and cycles
show as flat and zig-zag lines).
"""
from __future__ import annotations

from typing import Dict

__all__ = ["RoundLogger"]


class RoundLogger:
    """Callable for ``GraspSolver.solve(on_round=...)`` writing to a TensorBoard run folder."""

    def __init__(self, logdir, tag: str = "game", traces: int = 6, step_offset: int = 0):
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(log_dir=str(logdir))
        self.tag, self.traces, self.offset = tag, traces, step_offset

    def __call__(self, t: int, s: Dict[str, object]):
        w, p, step = self.writer, self.tag, self.offset + t
        d = s["delta_norm"].double()
        w.add_scalar(f"{p}/delta_norm_median", float(d.median()), step)
        if d.numel() > 1:
            w.add_histogram(f"{p}/delta_norm", d, step)
        w.add_scalar(f"{p}/J_mean", float(s["J"].double().mean()), step)
        for g in ("nominal", "self", "escape"):
            v = s[f"violation_{g}"].double()
            w.add_scalar(f"{p}/violation_{g}_max", float(v.max()), step)
        for k in ("p1_mu_norm", "p2_mu_norm"):
            w.add_scalar(f"{p}/{k}_mean", float(s[k].double().mean()), step)
        for k in ("p1_rho", "p2_rho"):
            w.add_scalar(f"{p}/{k}_median", float(s[k].double().median()), step)
        w.add_scalar(f"{p}/p1_fevals", float(s["p1_fevals"]), step)
        w.add_scalar(f"{p}/p2_fevals", float(s["p2_fevals"]), step)
        w.add_scalar(f"{p}/frac_converged", float(s["frac_converged"]), step)
        w.add_scalar(f"{p}/frac_cycle", float(s["frac_cycle"]), step)
        w.add_scalar(f"{p}/active", float(s["active"]), step)
        w.add_scalar(f"{p}/seconds", float(s["seconds"]), step)
        trace = s["trace_all"]
        for i in range(min(self.traces, trace.numel())):
            v = float(trace[i])
            if v == v:  # not NaN: the sample was still playing
                w.add_scalar(f"{p}/trace/sample_{i}", v, step)
        w.flush()

    def close(self):
        self.writer.close()
