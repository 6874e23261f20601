"""Player 1's posed hand as a ``torch.compile`` graph (optional: ``GraspSolverCfg.compile``).

An inner evaluation of Player 1 maps omega_R through the squash, the base rotation and the
forward kinematics to the point set, then J's nearest points, the links' semi-major axes and
each escape's arg-min pair: about a hundred small torch operations forward and backward, whose
dispatch costs more than their arithmetic at the batch sizes of the inner solves' tails. Their
shapes depend only on the batch size, so :func:`backbone` is compiled
(``torch.compile(dynamic=True)``: one graph for every batch size but 1, which is traced on its
own; one with escapes and one without). The rest of an evaluation (the cached pair screen, the
sparse pairs) stays eager: its shapes depend on the data, and the screen's dense float64 test
ran slower compiled than eager (README, "Measured: speed").

A graph whose compiling fails (for example without a C++ compiler) runs eager, after one
warning. The first calls compile (measured: up to about 25 s per hand; torch caches the kernels
on disk for later processes), so this pays off only for long runs (benchmarks, data generation).
"""
from __future__ import annotations

import warnings
from typing import Callable, Optional, Tuple

import torch
from torch import Tensor

from . import energies as E
from .hand import HandModel, PointSet

__all__ = ["backbone", "Compiled", "CompiledBackbone"]


def backbone(hand: HandModel, omega: Tensor, R0: Tensor, lower: Tensor, upper: Tensor, points: Tensor,
             moved: Optional[Tensor] = None):
    """omega_R (b, 6+M) -> (J (b,), spheres (b, K, 3), foci (b, L, 2, 3), contacts (b, K', 3),
    semi-major axes A (b, L), and, with ``moved``, each escape's arg-min pair (j, n) (b E,)).

    ``R0`` (b, 3, 3), ``lower`` / ``upper`` (b, 6+M): the samples' :class:`~g4g_torch.players.RobotState`;
    ``points`` (b, N, 3) the surface points J uses; ``moved`` (b, E, k, 3) the escapes'
    candidate points (:meth:`~g4g_torch.players.Player1._escape_argmin`)."""
    from .players import Player1, RobotState  # players imports this module

    ps = hand(*RobotState(R0, lower, upper).pose(omega))
    f = E.J_active(ps.contacts, ps.contact_radii, points)
    A = E.ellipsoid_semi_major(ps.foci, ps.ellipsoid_radii)
    if moved is None:
        return f, ps.spheres, ps.foci, ps.contacts, A
    _, j, n = Player1._escape_argmin(ps, moved, None, A)
    return f, ps.spheres, ps.foci, ps.contacts, A, j, n


class Compiled:
    """``fn`` compiled on its first call (``torch.compile(dynamic=True)``); where compiling
    fails, ``fn`` itself from then on, after one warning naming ``what``."""

    def __init__(self, fn: Callable, what: str):
        self.fn, self.what = fn, what
        self._compiled: Optional[Callable] = torch.compile(fn, dynamic=True)
        self.failed: Optional[str] = None  #: why compiling failed (None: it did not)

    def __call__(self, *args):
        if self._compiled is not None:
            try:
                with warnings.catch_warnings():  # tracing notes that it reads through lru_caches of constants
                    warnings.filterwarnings("ignore", message="Dynamo detected a call to a `functools.lru_cache`")
                    return self._compiled(*args)
            except Exception as e:  # a missing compiler or an unsupported backend: run eager
                self._compiled, self.failed = None, f"{type(e).__name__}: {e}"
                warnings.warn(f"torch.compile failed for {self.what} ({self.failed.splitlines()[0][:200]}); "
                              "it runs eager", RuntimeWarning, stacklevel=2)
        return self.fn(*args)


class CompiledBackbone:
    """:func:`backbone` of one hand, compiled (:class:`Compiled`).

    Call with (omega, R0, lower, upper, points[, moved]) as :func:`backbone`; returns
    (J (b,), PointSet, A (b, L), (j, n) or None)."""

    def __init__(self, hand: HandModel):
        self.hand = hand
        self.compiled = Compiled(backbone, f"{hand.name}'s posed hand")

    @property
    def failed(self) -> Optional[str]:
        return self.compiled.failed

    def __call__(self, omega: Tensor, R0: Tensor, lower: Tensor, upper: Tensor, points: Tensor,
                 moved: Optional[Tensor] = None) -> Tuple[Tensor, PointSet, Tensor, Optional[Tuple[Tensor, Tensor]]]:
        h = self.hand
        out = self.compiled(h, omega, R0, lower, upper, points, moved)
        f, spheres, foci, contacts, A = out[:5]
        ps = PointSet(spheres=spheres, sphere_radii=h.sphere_radii, foci=foci,
                      ellipsoid_radii=h.ellipsoid_radii, contacts=contacts, contact_radii=h.contact_radii)
        return f, ps, A, (None if moved is None else (out[5], out[6]))
