"""Exact screening of primitive-point pairs, cached across evaluations.

The sparse terms re-evaluate with autograd only the pairs that carry a gradient (for
``relu(floor - psi)``: the pairs below their floor). Finding them takes the dense values of all
(B, (K+L) N) pairs, which cost more than everything else in an evaluation. :class:`PairScreen`
keeps, per row, the pairs whose value was within ``margin`` of selection at a reference state,
and a bound on how far any pair's value can have moved since (the Lipschitz bounds below). While
that bound stays below the margin, no other pair can be selected, so the cached pairs are a
superset of the selected ones and the terms built on them are exact; a row whose bound reaches
the margin is screened again at its current state.

Bounds (values in metres, ``psi`` of :mod:`g4g_torch.game.energies`):

* a sphere's ``|p - c| - r`` moves by at most ``|dc|`` when its centre moves by ``dc``;
* a link's ``|p - f0| + |p - f1| - 2A`` by at most ``|df0| + |df1| + 2 |dA|``, and
  ``2 |dA| <= |df1 - df0|``;
* for a fixed hand and moving points, every value by at most ``2 |dp|`` (twice the largest point
  displacement: each focal distance is 1-Lipschitz in the point); for points moved rigidly,
  ``p' = R (p - c) + t + c``, that displacement is at most ``|dR|_F rho + |dt|`` with ``rho`` the
  largest ``|p - c|``.
"""
from __future__ import annotations

from typing import Callable, Optional, Tuple

import torch
from torch import Tensor


__all__ = ["PairScreen", "primitive_change", "point_change", "rigid_change", "rigid_state", "check_margin"]


def check_margin(margin: Optional[float], name: str = "screen_margin") -> Optional[float]:
    """``margin`` (m) if it is None or > 0, else a ValueError naming ``name``."""
    if margin is not None and not float(margin) > 0:
        raise ValueError(f"{name} must be > 0 (m) or None, got {margin!r}")
    return margin


class PairScreen:
    """Cached candidate pairs for rows of a batch (e.g. samples, or samples x starts).

    Args:
        num_rows: rows of the whole batch (the ``idx`` passed to :meth:`pairs` index them).
        margin: a pair is a candidate when its value at the row's reference is below this (m);
            a row is screened again once its bound reaches it.
    """

    def __init__(self, num_rows: int, margin: float):
        if margin is None or not margin > 0:
            raise ValueError(f"margin must be > 0 (m), got {margin!r}")
        self.num_rows, self.margin = int(num_rows), float(margin)
        self.ref: Optional[Tensor] = None  #: (R, ...) each row's reference state
        self.has: Optional[Tensor] = None  #: (R,) bool, the row has a reference
        self.rows: Optional[Tensor] = None  #: (S,) global row of each candidate pair
        self.cols: Optional[Tensor] = None  #: (S,) its column
        self.calls = 0  #: calls of :meth:`pairs`
        self.screened = 0  #: rows screened (densely evaluated) over all calls

    def pairs(self, idx: Tensor, state: Tensor, change: Callable[[Tensor, Tensor], Tensor],
              values: Callable[[Tensor], Tensor]) -> Tuple[Tensor, Tensor]:
        """Candidate pairs of the rows ``idx``: a superset of the pairs whose value is below 0.

        Args:
            idx: (b,) long, rows of the batch, sorted and without repeats.
            state: (b, ...) the state the values depend on, for these rows now (no graph).
            change: (state (r, ...), reference (r, ...)) -> (r,) an upper bound on how far any
                pair's value of a row has moved between the two.
            values: (local rows (r,) into idx) -> (r, P) the values of all pairs of those rows at
                ``state`` (without a graph), less their floors: a pair is selected below 0. Or
                a bool (r, P): already the test ``value < margin`` (e.g.
                :func:`g4g_torch.game.energies.psi_below`, which needs no square root).
        Returns:
            (rows (S,) into idx, cols (S,)).
        """
        with torch.no_grad():
            state = state.detach()
            b, dev = idx.shape[0], idx.device
            if self.ref is None:
                self.ref = state.new_zeros((self.num_rows,) + tuple(state.shape[1:]))
                self.has = torch.zeros(self.num_rows, dtype=torch.bool, device=dev)
                self.rows = torch.zeros(0, dtype=torch.long, device=dev)
                self.cols = torch.zeros(0, dtype=torch.long, device=dev)
            self.calls += 1
            every = b == self.num_rows  # idx is sorted and unique, so then it is every row in order
            if every and bool(self.has.all()):
                stale = change(state, self.ref) >= self.margin
            else:
                stale = ~self.has[idx]
                fresh = torch.nonzero(~stale).flatten()
                if fresh.numel():
                    stale[fresh] = change(state[fresh], self.ref[idx[fresh]]) >= self.margin
            r = torch.nonzero(stale).flatten()
            if r.numel():
                g = idx[r]
                v = values(r)
                nr, nc = torch.nonzero(v if v.dtype == torch.bool else v < self.margin, as_tuple=True)
                drop = torch.zeros(self.num_rows, dtype=torch.bool, device=dev)
                drop[g] = True
                keep = ~drop[self.rows]
                self.rows = torch.cat([self.rows[keep], g[nr]])
                self.cols = torch.cat([self.cols[keep], nc])
                self.ref[g] = state[r]
                self.has[g] = True
                self.screened += int(r.numel())
            if every:
                return self.rows, self.cols
            pos = torch.full((self.num_rows,), -1, dtype=torch.long, device=dev)
            pos[idx] = torch.arange(b, device=dev)
            loc = pos[self.rows]
            mine = loc >= 0
            return loc[mine], self.cols[mine]


def primitive_change(K: int) -> Callable[[Tensor, Tensor], Tensor]:
    """The bound for a moving hand against fixed points: states (r, K + 2L, 3) hold the sphere
    centres, then each link's two foci; returns the largest change of any pair's value (r,).

    A link's semi-major axis ``A = sqrt(b^2 + c^2)``, ``c = |f1 - f0| / 2``, moves by at most
    ``|dc| <= |df1 - df0| / 2``, so its values move by at most ``|df0| + |df1| + |df1 - df0|``
    (which needs no square root of A; ``df1 - df0`` is small when the foci keep their distance)."""
    def change(now: Tensor, ref: Tensor) -> Tensor:
        r = now.shape[0]
        d = now - ref
        move = d.norm(dim=-1)  # (r, K + 2L)
        out = move[:, :K].amax(1) if K else now.new_zeros(r)
        L = (now.shape[1] - K) // 2
        if L:
            df = d[:, K:].reshape(r, L, 2, 3)
            m = move[:, K:].reshape(r, L, 2).sum(-1) + (df[:, :, 1] - df[:, :, 0]).norm(dim=-1)
            out = torch.maximum(out, m.amax(1))
        return out
    return change


def point_change(now: Tensor, ref: Tensor) -> Tensor:
    """The bound for a fixed hand against moving points (r, N, 3): ``2 max_n |dp_n|`` (r,)."""
    return 2.0 * (now - ref).norm(dim=-1).amax(1)


def rigid_state(rot: Tensor, trans: Tensor, radius: Tensor) -> Tensor:
    """(r, 13) the screening state of points moved rigidly by rotations (r, 3, 3) and
    translations (r, 3), with ``radius`` (r,) the largest distance of a row's points from the
    centre the rotation acts about (for :func:`rigid_change`)."""
    return torch.cat([rot.reshape(-1, 9), trans, radius.reshape(-1, 1)], dim=1)


def rigid_change(now: Tensor, ref: Tensor) -> Tensor:
    """The bound for a fixed hand against rigidly moved points, from :func:`rigid_state`:
    ``2 (|dR|_F rho + |dt|)`` (r,), which bounds :func:`point_change` without the points."""
    return 2.0 * ((now[:, :9] - ref[:, :9]).norm(dim=1) * now[:, 12] + (now[:, 9:12] - ref[:, 9:12]).norm(dim=1))
