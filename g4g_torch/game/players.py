"""Player 1 (the hand, problem P1-dagger) and Player 2 (the object, problem P2-dagger).

Decision variables pass through the sigmoid squashes: ``x_R = s_R(omega_R)`` (Eq. squash1)
and ``delta = s_O(omega_O)`` (Eq. squash2); each player is solved by :mod:`g4g_torch.game.al`.

Constraint semantics (the paper leaves them implicit):

* ``phi(x_R, I) >= 0`` and ``phi_self(x_R) >= 0`` hold for **every** pair: each psi >= 0 is its
  own constraint, ``g = relu(-psi)`` (one multiplier per pair).
* Player 1's ``phi(x_R, exp(delta)) <= 0`` means that **at least one** primitive penetrates the
  object moved by Player 2's delta: a hard min over pairs, ``g = relu(min psi)``. When a sample's delta is 0 (round 1 of the game, and the Player1 baseline) this term is
  dropped: with delta = 0 it would contradict ``phi(x_R, I) >= 0`` except on the boundary.
* Player 2's ``phi(x_R, exp(delta)) >= 0`` holds for every pair.
* Player 1's rescue (``rescue_scale``, the solver's default 10, not in the paper): a sample that
  ends more than ``rescue_tol`` inside the object is solved once more from its start with
  stiffer penalties, and the less penetrating answer is kept. At rho_0 = 1 a link can thread
  through the sparse cloud during the first outer step and stay there: its clearance is
  smallest, with a vanishing gradient, on its focal segment.
* Player 2 maximises ``w sum_i (delta_i / eps_i)^2``: the twist normalised by the box eps per
  component, so that radians and metres weigh alike. The weight ``w`` (default 1e-6) keeps the
  objective small against the violations (m) at rho_0 = 1, as the official code's 1e-5 weight
  does: a dominant objective drives the sigmoids into saturation at a corner of the box, where
  their gradient vanishes and the penalty can no longer pull the twist back.
* The object moves about its centre ``c``: ``p -> c + R_delta (p - c) + t_delta``, with
  ``(R_delta, t_delta) = exp(delta)`` (rotation part first in delta).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import Optional, Tuple

import torch
from torch import Tensor

from g4g_torch.game import energies as E
from g4g_torch.game.al import ALResult, ALSettings, SparseViolations, augmented_lagrangian
from g4g_torch.hand.model import HandModel, PointSet
from g4g_torch.game.screen import PairScreen, check_margin, primitive_change, rigid_change, rigid_state
from g4g_torch.util.se3 import euler_xyz_to_matrix, se3_exp

__all__ = ["RobotState", "move_object", "Player1", "Player2", "P2Result"]


@dataclass
class RobotState:
    """Box-bounded robot state ``x_R`` for a batch, parameterised by ``omega_R``.

    ``x_R = [t (3), e (3), q (M)]``: base translation (m), base rotation ``R0 @ Rxyz(e)`` (rad,
    intrinsic XYZ relative to the per-sample initial rotation ``R0``), joint angles.
    """

    R0: Tensor  #: (B, 3, 3) initial base rotation
    lower: Tensor  #: (B, 6 + M) lower bounds of x_R
    upper: Tensor  #: (B, 6 + M) upper bounds of x_R

    def x(self, omega: Tensor) -> Tensor:
        """(B, 6+M) omega_R -> (B, 6+M) x_R (Eq. squash1)."""
        return E.s_R(omega, self.lower, self.upper)

    def omega(self, x: Tensor) -> Tensor:
        return E.s_R_inv(x, self.lower, self.upper)

    def pose(self, omega: Tensor):
        """omega_R -> (trans (B,3), rot (B,3,3), q (B,M))."""
        x = self.x(omega)
        return x[:, :3], self.R0 @ euler_xyz_to_matrix(x[:, 3:6]), x[:, 6:]

    def subset(self, idx: Tensor) -> "RobotState":
        return RobotState(self.R0[idx], self.lower[idx], self.upper[idx])


#: (m) Player 2's padding points lie this far from the object's centre (see Player2.prune)
PRUNE_SENTINEL = 10.0

#: (m) added to the self pairs' screening threshold: the float32 screen's distances (matmul
#: form, world coordinates within a metre) round by well under a micrometre
SELF_SCREEN_SLACK = 1e-5


@functools.lru_cache(maxsize=256)
def _escape_index(B: int, n_esc: int, k: int, device) -> Tuple[Tensor, Tensor]:
    """(B*E,) each escape's sample, and the offset of its first point in the (B, E*k) points."""
    return (torch.arange(B, device=device).repeat_interleave(n_esc),
            torch.arange(n_esc, device=device).repeat(B) * k)


def move_object(points: Tensor, centre: Tensor, delta: Tensor) -> Tensor:
    """Apply the twist delta about the object centre.

    Args:
        points: (B, N, 3) object points at the nominal pose.
        centre: (B, 3) or (3,) the centre the rotation acts about.
        delta: (B, 6) twists [omega, v].
    Returns:
        (B, N, 3) moved points.
    """
    T = se3_exp(delta)
    c = centre.reshape(-1, 1, 3) if centre.dim() == 2 else centre.reshape(1, 1, 3)
    return (points - c) @ T[:, :3, :3].transpose(1, 2) + T[:, None, :3, 3] + c


def _collision_violation(ps: PointSet, points: Tensor, sparse: bool = True,
                         dense: Optional[Tensor] = None) -> Tensor:
    """(B, (K+L)N) relu(-psi): one entry per primitive-point pair.

    ``sparse``: build the autograd graph for the penetrating pairs only (the same value and
    gradient, see :func:`~g4g_torch.game.energies.psi_active`).
    """
    if sparse:
        return torch.relu(-E.psi_active(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, points,
                                        E.select_penetrating, dense=dense))
    return torch.relu(-E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, points))


def _self_violation(hand: HandModel, ps: PointSet) -> Tensor:
    if hand.sphere_pairs.shape[0] + hand.ellipsoid_sphere_pairs.shape[0] == 0:
        return ps.spheres.new_zeros(ps.spheres.shape[0], 0)
    return torch.relu(-E.phi_self_pairs(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii,
                                        hand.sphere_pairs, hand.ellipsoid_sphere_pairs))


def _gather_rows(keep: Tensor) -> Optional[Tensor]:
    """(B, N) bool -> (B, N') indices of the kept columns of each row, padded with the row's
    first kept one (duplicates are harmless under a min); None when nothing would be dropped."""
    n_keep = keep.sum(1)
    n_max = max(1, int(n_keep.max()))
    if n_max >= keep.shape[1]:
        return None
    order = torch.argsort((~keep).to(torch.int8), dim=1, stable=True)[:, :n_max]
    pos = torch.arange(n_max, device=keep.device).unsqueeze(0)
    return torch.where(pos < n_keep.unsqueeze(1), order, order[:, :1])


class _SubsetCache:
    """The rows ``idx`` of fixed tensors, made once per inner solve: the augmented Lagrangian
    passes the same ``idx`` object to every evaluation of one inner solve, and a new one to the
    next (so an identity test suffices)."""

    def __init__(self, make):
        self.make, self.idx, self.value = make, None, None

    def __call__(self, idx: Tensor):
        if idx is not self.idx:
            self.idx, self.value = idx, self.make(idx)
        return self.value


class Player1:
    """Player 1: min J subject to no penetration, no self-collision, and the escape blocked.

    Args:
        hand: the hand model.
        settings: AL settings (C_tol, W1, ...).
        sparse, escape_points, escape_margin: see the attributes below.
        rescue_scale, rescue_tol: re-solve, from its start and with the violations weighed
            ``rescue_scale`` times more, a sample left penetrating by more than ``rescue_tol`` m
            (None: never, the paper).
        screen_margin: see :attr:`screen_margin` (exact either way).
    """

    def __init__(self, hand: HandModel, settings: ALSettings = ALSettings(), sparse: bool = True,
                 escape_points: Optional[int] = 32, escape_margin: float = 0.0,
                 rescue_scale: Optional[float] = None, rescue_tol: float = 1e-4,
                 screen_margin: Optional[float] = 3e-3):
        self.hand, self.settings = hand, settings
        self._tables = {}  # (N, dtype, device) -> the pair columns' table (:meth:`_pair_table`)
        self.sparse = sparse  #: autograd graphs over the pairs that carry a gradient only (exact)
        self.escape_margin = float(escape_margin)  #: a block must penetrate the moved object by
        #: this much (m): phi(x_R, exp(delta)) <= -margin. Player 2 counts a twist as
        #: collision-free up to its tolerance phi_tol of penetration, and Player 1 stops within
        #: C_tol of its constraint, so with margin 0 a block can end inside that band and Player 2
        #: finds the same escape again (a stall)
        if rescue_scale is not None and not rescue_scale > 0:
            raise ValueError(f"rescue_scale must be > 0 or None, got {rescue_scale!r}")
        self.rescue_scale = rescue_scale  #: samples that end penetrating the object by more than
        #: rescue_tol (m) are solved again from their start, with the violations weighed
        #: rescue_scale times more inside L_rho (kept if that penetrates less); None: never
        self.rescue_tol = float(rescue_tol)
        self.screen_margin = check_margin(screen_margin)  #: sparse inner solves find the penetrating pairs among
        #: those within this of penetrating at a cached state (exact, :class:`~g4g_torch.game.screen.PairScreen`);
        #: None: from all pairs at every evaluation
        self.escape_points = escape_points  #: inner solves: each escape's min over this many points
        #: (the closest to the hand at that escape, refreshed per outer step); None: all points

    def terms(self, state: RobotState, omega: Tensor, points: Tensor, centre: Tensor,
              delta: Optional[Tensor]):
        """Objective and grouped violations at omega_R.

        Returns:
            J (B,), and a dict of violations: nominal (B, (K+L)N), self (B, P_self),
            escape (B, E) (with delta: one column per escape).
        """
        trans, rot, q = state.pose(omega)
        ps = self.hand(trans, rot, q)
        if not self.sparse:
            f = E.J(ps.contacts, ps.contact_radii, points)
            groups = {"nominal": _collision_violation(ps, points, False),
                      "self": _self_violation(self.hand, ps)}
            if delta is not None:
                groups["escape"] = self.escape_violation(ps, points, centre, delta)
            return f, groups
        f = E.J_active(ps.contacts, ps.contact_radii, points)
        with torch.no_grad():
            dense = E.psi(ps.spheres.detach(), ps.sphere_radii, ps.foci.detach(), ps.ellipsoid_radii, points)
        nominal = _collision_violation(ps, points, True, dense)
        groups = {"nominal": nominal, "self": _self_violation(self.hand, ps)}
        if delta is not None:
            groups["escape"] = self.escape_violation(ps, points, centre, delta, dense)
        return f, groups

    def escape_violation(self, ps: PointSet, points: Tensor, centre: Tensor, delta: Tensor,
                         dense: Optional[Tensor] = None) -> Tensor:
        """relu(phi(x_R, exp(delta)) + margin): (B, E) for delta (B, 6) or several escapes (B, E, 6).

        Zero twists (no escape to block) give zero violation. With ``dense`` (B, P), the
        nominal psi without a graph, only the points that can hold the min at the moved pose are
        evaluated: a moved point is ``|dp_n|`` from its nominal place and every psi is
        2-Lipschitz in the point (1 for spheres, 2 for the focal sums), so its value lies in
        ``m_n +- 2 |dp_n|``, with ``m_n`` the min over primitives of its nominal clearance; only
        points whose lower bound is below the smallest upper bound can matter. The value and
        gradient are exact.
        """
        if delta.dim() == 2:
            delta = delta.unsqueeze(1)
        B, n_esc = delta.shape[:2]
        N = points.shape[1]
        if dense is not None:
            with torch.no_grad():
                m = dense.reshape(B, -1, N).amin(1)  # (B, N) each point's nominal value
        out = []
        for e in range(n_esc):
            d = delta[:, e]
            has = (d.abs().sum(1) > 0).to(points.dtype)
            moved = move_object(points, centre, d)
            if dense is not None:
                with torch.no_grad():
                    disp = 2.0 * (moved - points).norm(dim=-1)  # (B, N) Lipschitz 2 bounds both kinds
                    near = m - disp <= (m + disp).amin(1, keepdim=True)  # (B, N) points that can hold the min
                    sub = _gather_rows(near)
                if sub is not None:
                    moved = torch.gather(moved, 1, sub.unsqueeze(-1).expand(-1, -1, 3))
            phi_d = E._min_pairs(E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, moved))
            out.append(torch.relu(phi_d + self.escape_margin) * has)
        return torch.stack(out, dim=1)

    def escape_candidates(self, ps: PointSet, points: Tensor, centre: Tensor, delta: Tensor, k: int) -> Tensor:
        """(B, E, k) indices of the k object points closest to the hand at each escape pose.

        Restricting the escape's min to them gives a min that is never below the true one, so
        an escape it counts as blocked is blocked (the restriction is conservative)."""
        if delta.dim() == 2:
            delta = delta.unsqueeze(1)
        B, N = points.shape[:2]
        k = min(k, N)
        out = []
        with torch.no_grad():
            for e in range(delta.shape[1]):
                moved = move_object(points, centre, delta[:, e])
                clr = E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, moved).reshape(B, -1, N).amin(1)
                out.append(clr.topk(k, dim=1, largest=False).indices)
        return torch.stack(out, dim=1)

    def escape_violation_restricted(self, ps: PointSet, points: Tensor, centre: Tensor, delta: Tensor,
                                    cand: Tensor) -> Tensor:
        """:meth:`escape_violation` with each escape's min over the points ``cand`` (B, E, k)
        only: (B, E), never below the exact violation."""
        moved, has = self.escape_moved_candidates(points, centre, delta, cand)
        return self.escape_violation_at(ps, moved, has)

    def escape_moved_candidates(self, points: Tensor, centre: Tensor, delta: Tensor,
                                cand: Tensor) -> Tuple[Tensor, Tensor]:
        """The candidate points ``cand`` (B, E, k) at each escape pose, which do not depend on
        the hand: ((B, E, k, 3) moved points, (B, E) 1 where the escape is nonzero)."""
        if delta.dim() == 2:
            delta = delta.unsqueeze(1)
        moved, has = [], []
        for e in range(delta.shape[1]):
            d = delta[:, e]
            sub = torch.gather(points, 1, cand[:, e].unsqueeze(-1).expand(-1, -1, 3))
            moved.append(move_object(sub, centre, d))
            has.append((d.abs().sum(1) > 0).to(points.dtype))
        return torch.stack(moved, dim=1), torch.stack(has, dim=1)

    @staticmethod
    def _escape_argmin(ps: PointSet, moved: Tensor,
                       semi_major: Optional[Tensor] = None) -> Tuple[Tensor, Tensor, Tensor]:
        """The arg-min pair of each escape's clearances over its moved points (B, E, k, 3),
        found without a graph: sample b, primitive j and point n into the flattened (B, E*k)
        points, each (B*E,). ``semi_major``: the links' A (B, L) if known."""
        B, n_esc, k = moved.shape[:3]
        KL = ps.spheres.shape[1] + ps.foci.shape[1]
        with torch.no_grad():
            v = E.psi(ps.spheres.detach(), ps.sphere_radii, ps.foci.detach(), ps.ellipsoid_radii,
                      moved.reshape(B, n_esc * k, 3),
                      semi_major=None if semi_major is None else semi_major.detach()).reshape(B, KL, n_esc, k)
            arg = v.transpose(1, 2).reshape(B, n_esc, KL * k).argmin(2).flatten()  # (B*E,)
            b, n0 = _escape_index(B, n_esc, k, moved.device)
            j = torch.div(arg, k, rounding_mode="floor")
            n = n0 + arg % k
        return b, j, n

    def escape_violation_at(self, ps: PointSet, moved: Tensor, has: Tensor) -> Tensor:
        """(B, E) relu(min psi + margin) over the given moved points (B, E, k, 3) of each
        escape (from :meth:`escape_moved_candidates`), zero where ``has`` (B, E) is 0. One psi
        for all escapes."""
        B, n_esc, k = moved.shape[:3]
        flat = moved.reshape(B, n_esc * k, 3)
        KL = ps.spheres.shape[1] + ps.foci.shape[1]
        if self.sparse and KL and k:
            # the hard min's value and gradient are those of its arg-min pair: find it without a
            # graph, then evaluate that pair alone with one
            b, j, n = self._escape_argmin(ps, moved)
            val = E._psi_at(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, flat, b, j, n)
            return torch.relu(val.reshape(B, n_esc) + self.escape_margin) * has
        v = E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, flat)
        v = v.reshape(B, -1, n_esc, k).transpose(1, 2).reshape(B, n_esc, -1)  # (B, E, (K+L) k)
        return torch.relu(E._min_pairs(v) + self.escape_margin) * has

    def solve(self, state: RobotState, omega0: Tensor, points: Tensor, centre: Tensor,
              delta: Optional[Tensor] = None) -> ALResult:
        """Solve P1-dagger from omega0 (B, 6+M) against object points (B, N, 3).

        ``delta`` (B, 6) is Player 2's last twist, or (B, E, 6) several past twists to block at
        once (None or zeros: the Player1 baseline).

        With ``escape_points`` set, the inner solves evaluate each escape's min over the
        ``escape_points`` object points closest to the hand at that escape (chosen afresh at
        each outer step); the violations that the multipliers and stop tests see stay exact.
        """
        if delta is not None:  # escapes that are zero for every sample have nothing to block
            d3 = delta if delta.dim() == 3 else delta.unsqueeze(1)
            d3 = d3[:, d3.abs().sum(dim=(0, 2)) > 0]
            delta = d3 if d3.shape[1] else None
        res = self._solve(state, omega0, points, centre, delta, self.settings)
        if not self.rescue_scale:
            return res
        pen = self.penetration(state, res.omega, points)
        bad = torch.nonzero(pen > self.rescue_tol).flatten()
        if bad.numel() == 0:
            return res
        # a start that ended inside the object (a link threaded through the sparse cloud while
        # the penalty was still weak) is solved again from its start with stiffer penalties
        again = self._solve(state.subset(bad), omega0[bad], points[bad], centre[bad],
                            None if delta is None else delta[bad], self._stiffer(self.rescue_scale))
        better = self.penetration(state.subset(bad), again.omega, points[bad]) < pen[bad]
        take, src = bad[better], torch.nonzero(better).flatten()
        res.omega[take], res.f[take], res.violation[take] = again.omega[src], again.f[src], again.violation[src]
        res.outer_steps[bad] += again.outer_steps
        res.rho[take], res.mu_norm[take] = again.rho[src], again.mu_norm[src]
        if res.mu is not None and again.mu is not None:
            res.mu[take] = again.mu[src]
        res.fevals += again.fevals
        res.rescued = int(take.numel())
        return res

    def _stiffer(self, factor: float) -> ALSettings:
        """This player's AL settings with the violations weighed ``factor`` times more."""
        return replace(self.settings, constraint_scale=self.settings.constraint_scale * factor)

    def penetration(self, state: RobotState, omega: Tensor, points: Tensor) -> Tensor:
        """(B,) the deepest nominal penetration max relu(-psi) (m) at omega_R, without a graph."""
        with torch.no_grad():
            ps = self.hand(*state.pose(omega))
            return E.penetration_depth(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, points)

    def _solve(self, state: RobotState, omega0: Tensor, points: Tensor, centre: Tensor,
               delta: Optional[Tensor], settings: ALSettings) -> ALResult:
        def fn(w, idx):
            d = None if delta is None else delta[idx]
            f, groups = self.terms(state.subset(idx), w, points[idx], centre[idx], d)
            return f, torch.cat(list(groups.values()), dim=1)

        k = self.escape_points
        restrict = delta is not None and bool(k) and k < points.shape[1]
        if not self.sparse and not restrict:
            return augmented_lagrangian(fn, omega0, settings, f_min=0.0)
        B = omega0.shape[0]
        on_outer = None
        if restrict:
            n_esc = delta.shape[1] if delta.dim() == 3 else 1
            cand = torch.zeros(B, n_esc, k, dtype=torch.long, device=omega0.device)

            moved = points.new_zeros(B, n_esc, k, 3)
            has = points.new_zeros(B, n_esc)

            def on_outer(w, idx):
                ps = self.hand(*state.subset(idx).pose(w))
                cand[idx] = self.escape_candidates(ps, points[idx], centre[idx], delta[idx], k)
                moved[idx], has[idx] = self.escape_moved_candidates(points[idx], centre[idx], delta[idx], cand[idx])

        screen = change = None
        if self.sparse and self.screen_margin and (delta is None or restrict):
            screen = PairScreen(B, self.screen_margin)
            change = primitive_change(self.hand.K)

        # the default path: the cached screen's pairs and the escapes' arg-mins in one evaluation
        screened = self.sparse and screen is not None and self.hand.sphere_radii.dim() == 1
        rows_of = _SubsetCache(lambda idx: (state.subset(idx), points[idx], centre[idx],
                                            moved[idx] if restrict else None, has[idx] if restrict else None))

        def fn_inner(w, idx):
            """The inner stand-in: the escapes' mins over their candidate points (with
            ``escape_points``), and, sparse, the nominal pairs as the penetrating ones only."""
            sub, P, c_i, moved_i, has_i = rows_of(idx)  # moved, has: set by on_outer for this idx
            trans, rot, q = sub.pose(w)
            ps = self.hand(trans, rot, q)
            if not self.sparse:
                f = E.J(ps.contacts, ps.contact_radii, P)
                nominal = _collision_violation(ps, P, False)
                esc = self.escape_violation_at(ps, moved_i, has_i)
                return f, torch.cat([nominal, _self_violation(self.hand, ps), esc], dim=1)
            f = E.J_active(ps.contacts, ps.contact_radii, P)
            if screened:
                return f, self._screened_violations(ps, P, idx, screen, change, moved_i, has_i)
            if screen is not None:  # the penetrating pairs among the cached candidates (exact)
                def values(r):  # the test psi < margin, without square roots
                    return E.psi_below(ps.spheres[r].detach(), ps.sphere_radii, ps.foci[r].detach(),
                                       ps.ellipsoid_radii, P[r], screen.margin)
                key = torch.cat([ps.spheres, ps.foci.flatten(1, 2)], dim=1)
                rows, cols = screen.pairs(idx, key, change, values)
                vals = E.psi_pairs(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, P, rows, cols)
                dense = None
            else:  # the nominal psi without a graph, once for the nominal terms and the escapes
                rows, cols, vals, dense = E.psi_selected(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii,
                                                         P, E.select_penetrating)
            h = self.hand  # the colliding self pairs, after the nominal pairs' columns
            sb, sp, sv = E.phi_self_selected(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii,
                                             h.sphere_pairs, h.ellipsoid_sphere_pairs)
            rows, cols = torch.cat([rows, sb]), torch.cat([cols, sp + (h.K + h.L) * P.shape[1]])
            vals = torch.cat([vals, sv])
            tail = [P.new_zeros(len(idx), 0)]
            if delta is not None:
                d = delta[idx]
                tail.append(self.escape_violation_at(ps, moved_i, has_i) if restrict
                            else self.escape_violation(ps, P, c_i, d, dense))
            return f, SparseViolations(rows, cols, torch.relu(-vals), torch.cat(tail, dim=1))

        return augmented_lagrangian(fn, omega0, settings, f_min=0.0, fn_inner=fn_inner, on_outer=on_outer)

    def _pair_table(self, N: int, radii: Tensor) -> Tuple[Tensor, Tensor, Tensor]:
        """The columns of the nominal and self-collision pairs (the layout of :meth:`terms`:
        ``(K+L) N`` nominal pairs, then the self pairs) as (primitive (C,), point (C,), offset
        (C,)): a column's value is ``psi_primitive(point) - offset``, with the points numbered in
        ``cat([object points (N), sphere centres (K)])`` (:func:`~g4g_torch.game.energies.self_pair_table`).
        Cached per N, dtype and device; ``radii`` (K,) the sphere radii."""
        key = (N, radii.dtype, radii.device)
        if key not in self._tables:
            h, dev = self.hand, radii.device
            KL = h.K + h.L
            point, prim, w = E.self_pair_table(h.K, h.sphere_pairs.to(dev), h.ellipsoid_sphere_pairs.to(dev))
            self._tables[key] = (torch.cat([torch.arange(KL, device=dev).repeat_interleave(N), prim]),
                                 torch.cat([torch.arange(N, device=dev).repeat(KL), N + point]),
                                 torch.cat([radii.new_zeros(KL * N), w.to(radii.dtype) * radii[point]]))
        return self._tables[key]

    def _screened_violations(self, ps: PointSet, P: Tensor, idx: Tensor, screen: PairScreen, change,
                             moved: Optional[Tensor], has: Optional[Tensor]) -> SparseViolations:
        """The inner stand-in's violations from the cached screen, with one exact evaluation
        for all the pairs that carry a gradient: the candidate nominal pairs, the candidate self
        pairs and each escape's arg-min pair (over the candidate points ``moved`` (b, E, k, 3),
        or None: no escape). The same values as :meth:`terms` at these pairs, within rounding.

        The screen holds both kinds of pairs. A self pair's value moves by at most 3 times the
        screen's bound on a primitive's (``|dc_i| + |dc_j|`` for two spheres; ``2 |dc_k|`` plus
        the link's ``|df0| + |df1| + 2 |dA|`` for a link and a sphere), so the self pairs below
        ``3 * margin`` (plus ``SELF_SCREEN_SLACK`` for the float32 screen's rounding) are a
        superset of the colliding ones until the row is screened again."""
        h = self.hand
        B, N = P.shape[:2]
        sp, ep = h.sphere_pairs, h.ellipsoid_sphere_pairs
        n_self = sp.shape[0] + ep.shape[0]

        def values(r):  # psi < margin without square roots, then the self pairs
            near = E.psi_below(ps.spheres[r].detach(), ps.sphere_radii, ps.foci[r].detach(),
                               ps.ellipsoid_radii, P[r], screen.margin)
            if not n_self:
                return near
            s = E._phi_self_screen(ps.spheres[r].detach(), ps.sphere_radii, ps.foci[r].detach(),
                                   ps.ellipsoid_radii, sp, ep)
            return torch.cat([near, s < 3.0 * screen.margin + SELF_SCREEN_SLACK], 1)

        key = torch.cat([ps.spheres, ps.foci.flatten(1, 2)], dim=1)
        rows, cols = screen.pairs(idx, key, change, values)
        prim, point, offset = self._pair_table(N, ps.sphere_radii)
        b, j, n = rows, prim[cols], point[cols]
        A = E.ellipsoid_semi_major(ps.foci, ps.ellipsoid_radii)  # (b, L), once
        sources = [P, ps.spheres]
        if moved is not None:
            be, je, ne = self._escape_argmin(ps, moved, A)
            sources.append(moved.reshape(B, -1, 3))
            b, j, n = torch.cat([b, be]), torch.cat([j, je]), torch.cat([n, (N + h.K) + ne])
        Q = torch.cat(sources, 1)  # (b, M, 3): every point a pair can use
        p = Q.reshape(-1, 3).index_select(0, b * Q.shape[1] + n)
        vals = E._psi_at_unified(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, p, b, j, A)
        S = rows.shape[0]
        tail = P.new_zeros(B, 0)
        if moved is not None:
            tail = torch.relu(vals[S:].reshape(B, -1) + self.escape_margin) * has
        return SparseViolations(rows, cols, torch.relu(offset[cols] - vals[:S]), tail)

@dataclass
class P2Result:
    delta: Tensor  #: (B, 6) the largest feasible escape found (zeros when none)
    norm: Tensor  #: (B,) |delta| in raw units (rad and m mixed, as the paper's stop test)
    normalised: Tensor  #: (B,) |delta / eps|, in [0, sqrt(6)]
    feasible: Tensor  #: (B,) bool, some start ended collision-free
    violation: Tensor  #: (B,) the chosen start's violation
    fevals: int
    mu_norm: Tensor
    rho: Tensor


class Player2:
    """Player 2: the largest twist |delta| < eps that keeps the object collision-free.

    The objective's gradient vanishes at delta = 0, so Player 2 starts from ``starts`` twists
    at once (a batched multi-start) and keeps the largest feasible escape.

    Args:
        eps: (6,) box on delta: rotation (rad) then translation (m).
        starts: number of start twists per sample.
        start_scale: start magnitude as a fraction of eps.
        objective_weight: w in ``-w sum (delta_i / eps_i)^2``.
        contact_tol: c (m of clearance). 0 (the paper): a twist is collision-free when every
            pair's clearance ``psi`` at the moved pose is ``>= 0``. With c > 0 each primitive k's
            clearance to the moved object must stay ``>= min(clr_k(I), c)``, with ``clr_k(I) =
            min_n psi_kn`` its clearance to the nominal object: no primitive may come within c
            of the object, and one already within c may not come closer. That is the paper's
            test on a hand whose near primitives are grown to touch the object, so
            near-contacts block motions as touching ones do and a grasp whose contacts lie
            within c of the surface can be firm (the official code's ``min(d_orig, thr)`` is
            the same idea per pair, which also blocks sliding along a face: the cloud's next
            point comes within c). The game plays with c = 0; the firm-grasp certificate
            (:func:`~g4g_torch.solver.certify`) takes any c.
        screen_margin: see :attr:`screen_margin` (exact either way).
    """

    def __init__(self, eps, settings: ALSettings = ALSettings(), starts: int = 4, start_scale: float = 0.5,
                 seed: int = 0, objective_weight: float = 1e-6, sparse: bool = True,
                 contact_tol: float = 0.0, screen_margin: Optional[float] = 3e-3):
        self.screen_margin = check_margin(screen_margin)  #: sparse inner solves find the violated pairs among those
        #: within this of violation at a cached pose of the object (exact); None: among all pairs
        if not contact_tol >= 0:
            raise ValueError(f"contact_tol must be >= 0 (m), got {contact_tol!r}")
        self.contact_tol = float(contact_tol)
        self.eps = torch.as_tensor(eps, dtype=torch.float64)
        if self.eps.shape != (6,) or not bool((self.eps > 0).all()):
            raise ValueError(f"eps must be 6 positive numbers (rad x3, m x3), got {eps!r}")
        if starts < 1:
            raise ValueError(f"starts must be >= 1, got {starts}")
        self.settings, self.starts, self.start_scale, self.seed = settings, starts, start_scale, seed
        self.objective_weight = objective_weight
        self.sparse = sparse  #: autograd graphs over the penetrating pairs only (exact)

    def start_directions(self, dtype, device) -> Tensor:
        """(S, 6) unit directions in eps-normalised space.

        With S >= 12 the 12 signed axes come first and the rest are random; with fewer starts
        all are random (seeded), so that no subset of axes is favoured.
        """
        S = self.starts
        g = torch.Generator().manual_seed(self.seed)
        dirs = []
        if S >= 12:
            dirs.append(torch.cat([torch.eye(6), -torch.eye(6)]).to(torch.float64))
        n_rand = S - (12 if S >= 12 else 0)
        if n_rand:
            r = torch.randn(n_rand, 6, generator=g, dtype=torch.float64)
            dirs.append(r / r.norm(dim=1, keepdim=True))
        return torch.cat(dirs).to(dtype=dtype, device=device)

    def reach(self, points: Tensor, centre: Tensor) -> Tensor:
        """(B,) an upper bound on how far any object point moves under |delta_i| <= eps_i (m)."""
        eps = self.eps.to(dtype=points.dtype, device=points.device)
        c = centre.reshape(-1, 1, 3) if centre.dim() == 2 else centre.reshape(1, 1, 3)
        r = (points - c).norm(dim=-1).max(dim=1).values
        return eps[:3].norm() * r + eps[3:].norm()

    def prune(self, ps: PointSet, points: Tensor, centre: Tensor) -> Tensor:
        """Keep only the object points that some twist in the box can bring into a primitive.

        A point whose clearance to every primitive exceeds :meth:`reach` stays collision-free
        for every admissible delta, so dropping it changes no constraint (it is exact). The
        kept points are padded per sample with a point far away, which no primitive can reach.

        Returns:
            (B, N', 3) points, N' <= N.
        """
        with torch.no_grad():
            clearance = E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, points)
            B, N = points.shape[:2]
            clearance = clearance.reshape(B, -1, N).min(dim=1).values  # (B, N)
            keep = clearance <= self.reach(points, centre).unsqueeze(1) + self.contact_tol + 1e-4
            keep.scatter_(1, clearance.argmin(dim=1, keepdim=True), True)  # never an empty row
            order = _gather_rows(keep)
            if order is None:
                return points
            kept = torch.gather(points, 1, order.unsqueeze(-1).expand(-1, -1, 3))
            # the padding: a point far out (PRUNE_SENTINEL m from the centre), clear of every
            # primitive for every admissible twist, so that it adds no violation whatever the
            # other samples of the batch make the padded width (a copy of a kept point would
            # count that point's violations twice)
            pad = torch.arange(kept.shape[1], device=points.device).unsqueeze(0) >= keep.sum(1, keepdim=True)
            c = centre.reshape(-1, 1, 3) if centre.dim() == 2 else centre.reshape(1, 1, 3)
            far = (c + points.new_tensor([PRUNE_SENTINEL, 0.0, 0.0])).expand(B, kept.shape[1], 3)
            return torch.where(pad.unsqueeze(-1), far, kept)

    def violation(self, spheres: Tensor, sphere_radii, foci: Tensor, ellipsoid_radii, moved: Tensor,
                  floor: Optional[Tensor] = None) -> Tensor:
        """(B, (K+L)N) Player 2's violations ``relu(floor - psi)`` at the moved points (B, N, 3);
        ``floor`` (B, (K+L)N) the pairs' floors under contact_tol (None: 0, the paper)."""
        if self.sparse:
            select = E.select_penetrating if floor is None else (lambda v: v < floor)
            v = E.psi_active(spheres, sphere_radii, foci, ellipsoid_radii, moved, select)
        else:
            v = E.psi(spheres, sphere_radii, foci, ellipsoid_radii, moved)
        return torch.relu(-v) if floor is None else torch.relu(floor - v)

    def solve(self, hand: HandModel, ps: PointSet, points: Tensor, centre: Tensor,
              prune: bool = True) -> P2Result:
        """Attack a batch of fixed hand point sets ``ps`` with object points (B, N, 3)."""
        if prune:
            points = self.prune(ps, points, centre)
        B, N, _ = points.shape
        S = self.starts
        dt, dev = points.dtype, points.device
        eps = self.eps.to(dtype=dt, device=dev)
        rep = lambda x: x.detach().repeat_interleave(S, dim=0)  # noqa: E731
        spheres, foci = rep(ps.spheres), rep(ps.foci)
        P = rep(points)
        c = rep(centre) if centre.dim() == 2 else centre
        d0 = self.start_scale * eps * self.start_directions(dt, dev).repeat(B, 1)
        omega0 = E.s_O_inv(d0, eps)
        scale = self.objective_weight
        tau = None  # (B*S, P) each pair's floor: its primitive's min(clr_k(I), c); None: 0 (the paper)
        clear = None  # (B,) the grasp itself is collision-free (then delta = 0 is feasible)
        if self.contact_tol > 0:
            with torch.no_grad():
                nominal = E.psi(ps.spheres, ps.sphere_radii, ps.foci, ps.ellipsoid_radii, points)
                if nominal.shape[1]:
                    clear = nominal.amin(1) >= -self.settings.tol
                    floor = nominal.reshape(B, -1, N).amin(2, keepdim=True).clamp_max(self.contact_tol)
                    tau = rep(floor.expand(-1, -1, N).flatten(1))

        def fn(w, idx):
            delta = E.s_O(w, eps)
            moved = move_object(P[idx], c[idx] if c.dim() == 2 else c, delta)
            g = self.violation(spheres[idx], ps.sphere_radii, foci[idx], ps.ellipsoid_radii, moved,
                               None if tau is None else tau[idx])
            return -scale * ((delta / eps) ** 2).sum(1), g

        screen = PairScreen(B * S, self.screen_margin) if self.screen_margin else None
        c_rows = c if c.dim() == 2 else c.reshape(1, 3).expand(B * S, 3)
        radius = (P - c_rows.unsqueeze(1)).norm(dim=-1).amax(1)  # (B*S,) for the screening bound
        rows_of = _SubsetCache(lambda idx: (P[idx], c_rows[idx], spheres[idx], foci[idx], radius[idx],
                                            None if tau is None else tau[idx]))

        def fn_inner(w, idx):
            """``fn`` with the violations as the violated pairs only (the same L_rho)."""
            Pi, ci, si, fi, radius_i, fl = rows_of(idx)
            delta = E.s_O(w, eps)
            if screen is not None:  # the violated pairs among the cached candidates (exact)
                T = se3_exp(delta)
                R, t = T[:, :3, :3], T[:, :3, 3]

                def values(r):
                    moved_r = (Pi[r] - ci[r, None]) @ R[r].detach().transpose(1, 2) + (t[r] + ci[r]).detach()[:, None]
                    thresh = screen.margin if fl is None else fl[r] + screen.margin
                    return E.psi_below(si[r], ps.sphere_radii, fi[r], ps.ellipsoid_radii, moved_r, thresh)
                rows, cols = screen.pairs(idx, rigid_state(R, t, radius_i), rigid_change, values)
                N_i = Pi.shape[1]
                j, n = torch.div(cols, N_i, rounding_mode="floor"), cols % N_i
                # only the selected pairs' points move with a graph
                c_sel = ci.index_select(0, rows)
                T_sel = T.index_select(0, rows)
                pc = Pi.reshape(-1, 3).index_select(0, rows * N_i + n) - c_sel
                moved = (T_sel[:, :3, :3] @ pc.unsqueeze(-1)).squeeze(-1) + T_sel[:, :3, 3] + c_sel
                v = E._psi_at(si, ps.sphere_radii, fi, ps.ellipsoid_radii, None, rows, j, None,
                              pair_points=moved)
            else:
                moved = move_object(Pi, ci, delta)
                select = E.select_penetrating if fl is None else (lambda v: v < fl)
                rows, cols, v, _ = E.psi_selected(si, ps.sphere_radii, fi, ps.ellipsoid_radii, moved, select)
            g = torch.relu(-v) if fl is None else torch.relu(fl[rows, cols] - v)
            return -scale * ((delta / eps) ** 2).sum(1), SparseViolations(rows, cols, g, Pi.new_zeros(len(idx), 0))

        res = augmented_lagrangian(fn, omega0, self.settings, fn_inner=fn_inner if self.sparse else None)
        delta = E.s_O(res.omega, eps).reshape(B, S, 6)
        viol = res.violation.reshape(B, S)
        score = ((delta / eps) ** 2).sum(-1)
        feas = viol <= self.settings.tol
        score = torch.where(feas, score, torch.full_like(score, -1.0))
        best = score.argmax(1)
        ar = torch.arange(B, device=dev)
        d = delta[ar, best]
        any_feas = feas.any(1)
        d = torch.where(any_feas.unsqueeze(1), d, torch.zeros_like(d))
        if clear is not None:  # with contact_tol, delta = 0 is feasible for a collision-free grasp
            any_feas = any_feas | clear
        return P2Result(delta=d, norm=d.norm(dim=1), normalised=(d / eps).norm(dim=1), feasible=any_feas,
                        violation=viol[ar, best], fevals=res.fevals,
                        mu_norm=res.mu_norm.reshape(B, S)[ar, best], rho=res.rho.reshape(B, S)[ar, best])
