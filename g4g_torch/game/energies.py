"""The paper's objective and constraint terms as pure, batched, differentiable functions.

Section III-C ("Objectives and Constraints") of the paper, with batch dimension B
first everywhere. Every function takes dtype and device from its inputs; radii may
be given as tensors, arrays or lists.

=========================  ==========================================================
function                   paper
=========================  ==========================================================
:func:`psi_sphere`         Eq. ``joint_coll_avoid``: ``||p_Rk - p_On|| - r_k``
:func:`psi_ellipsoid`      Eq. ``link_coll_avoid``: ``||p_Rk1 - p_On|| + ||p_Rk2 - p_On||
                           - r_{k1,k2}`` with ``r_{k1,k2} = 2A`` (ellipsoid with foci
                           ``p_Rk1, p_Rk2``, semi-minor axis ``b``, semi-major ``A``)
:func:`psi`                all ``psi^{k,n}`` and ``psi^{k1,k2,n}`` stacked
:func:`phi`                Eq. ``collision-indicator``: ``phi = min psi`` (``phi >= 0``
                           is the collision-free constraint of Player 1 and 2)
:func:`penetration`,       measures of the violation of ``psi >= 0``
:func:`penetration_depth`
:func:`phi_self_pairs`     Eqs. ``self_joint_coll_avoid`` / ``self_link_coll_avoid``
:func:`phi_self`           Eq. ``self-collision-indicator``
:func:`J_k`, :func:`J`     Eq. ``grasp-objective``
:func:`s_R`, :func:`s_O`   Eqs. ``squash1`` / ``squash2`` (box constraints by sigmoid)
=========================  ==========================================================

Robot collision geometry: K spheres (centre ``c_k``, radius ``r_k``) and L
ellipsoids of revolution, one per link, given by their two foci ``f0, f1`` (the
link's end points) and semi-minor axis ``b``. A point ``p`` is inside ellipsoid l
when ``|p - f0| + |p - f1| < 2A`` with ``A = sqrt(b^2 + c^2)``, ``c = |f1 - f0|/2``.

Distances use a safe Euclidean norm, ``sqrt(clamp(sum of squares, min=tiny))``
(``tiny`` = smallest normal number of the dtype), so gradients are finite (zero) at
coincident points.
"""
from __future__ import annotations

import math

from typing import Optional, Sequence, Tuple, Union

import torch
from torch import Tensor

__all__ = [
    "NO_PAIRS_VALUE",
    "safe_norm",
    "psi_sphere",
    "ellipsoid_semi_major",
    "psi_ellipsoid",
    "psi",
    "psi_active",
    "psi_selected",
    "psi_pairs",
    "select_penetrating",
    "select_min",
    "J_active",
    "phi",
    "penetration",
    "penetration_depth",
    "phi_self_pairs",
    "phi_self_selected",
    "self_pair_table",
    "phi_self",
    "J_k",
    "J",
    "s_R",
    "s_R_inv",
    "s_O",
    "s_O_inv",
]

#: Value returned by :func:`phi` / :func:`phi_self` when there are no pairs at all
#: (nothing can collide, so the constraint ``>= 0`` holds with margin).
NO_PAIRS_VALUE = 1.0

TensorLike = Union[Tensor, Sequence[float], float]


def safe_norm(x: Tensor, dim: int = -1, keepdim: bool = False) -> Tensor:
    """Euclidean norm ``sqrt(clamp(sum x^2, min=tiny))``: never NaN, zero grad at 0.

    Args:
        x: (..., D, ...) tensor.
        dim: dimension to reduce.
        keepdim: keep the reduced dimension.

    Returns:
        ``x`` with ``dim`` reduced.
    """
    tiny = torch.finfo(x.dtype).tiny
    return torch.sqrt(torch.clamp((x * x).sum(dim, keepdim=keepdim), min=tiny))


def _like(value: TensorLike, ref: Tensor) -> Tensor:
    """``value`` as a tensor with the dtype and device of ``ref``."""
    return torch.as_tensor(value, dtype=ref.dtype, device=ref.device)


def _batched_points(points: Tensor, batch: int) -> Tensor:
    """(B, N, 3) view of ``points`` given as (B, N, 3) or (N, 3)."""
    return points.expand(batch, *points.shape[-2:]) if points.dim() == 2 else points


def _distances(a: Tensor, b: Tensor) -> Tensor:
    """Pairwise safe distances: a (B, M, 3), b (B, N, 3) -> (B, M, N).

    Computed as ``sqrt(|a|^2 + |b|^2 - 2 a.b)`` with one fused batched matmul (``baddbmm``) and
    the same clamp as :func:`safe_norm`: about ten times faster than norms of the (B, M, N, 3)
    differences on a CPU. In float64 the cancellation error is far below a micrometre at hand
    scales. (The squared norms are matrix-vector products: a sum over a last dimension of 3 and
    elementwise arithmetic on the transposed layout of a bmm's output are several times slower.)
    """
    return torch.sqrt(_squared_distances(a, b, torch.finfo(a.dtype).tiny))


def _squared_distances(a: Tensor, b: Tensor, floor: float = 0.0) -> Tensor:
    """Pairwise squared distances a (B, M, 3), b (B, N, 3) -> (B, M, N), clamped at ``floor``:
    :func:`_distances` before its square root."""
    ones = torch.ones(a.shape[-1], dtype=a.dtype, device=a.device)
    sq = torch.baddbmm(((a * a) @ ones).unsqueeze(-1) + ((b * b) @ ones).unsqueeze(-2), a, b.transpose(-1, -2),
                       alpha=-2.0)
    return sq.clamp_min(floor)


def psi_sphere(centres: Tensor, radii: TensorLike, points: Tensor) -> Tensor:
    """Sphere clearance ``psi^{k,n} = ||c_k - p_n|| - r_k`` (Eq. joint_coll_avoid).

    Args:
        centres: (B, K, 3) robot points (sphere centres).
        radii: (K,) or (B, K) thresholds ``r_k``.
        points: (B, N, 3) object points (or (N, 3), shared).

    Returns:
        (B, K, N); negative where ``p_n`` is inside sphere k.
    """
    points = _batched_points(points, centres.shape[0])
    return _distances(centres, points) - _like(radii, centres)[..., None]


def ellipsoid_semi_major(foci: Tensor, radii: TensorLike) -> Tensor:
    """Semi-major axis ``A = sqrt(b^2 + c^2)`` with ``c = |f1 - f0| / 2``.

    Args:
        foci: (B, L, 2, 3) the two foci (link end points) of each ellipsoid.
        radii: (L,) or (B, L) semi-minor axes ``b``.

    Returns:
        (B, L).
    """
    half_focal = 0.5 * safe_norm(foci[:, :, 1] - foci[:, :, 0])
    b = _like(radii, foci)
    return torch.sqrt(b * b + half_focal * half_focal)


def psi_ellipsoid(foci: Tensor, radii: TensorLike, points: Tensor) -> Tensor:
    """Link clearance ``|p - f0| + |p - f1| - 2A`` (Eq. link_coll_avoid, r_{k1,k2} = 2A).

    Args:
        foci: (B, L, 2, 3) foci of each link ellipsoid.
        radii: (L,) or (B, L) semi-minor axes ``b``.
        points: (B, N, 3) object points (or (N, 3), shared).

    Returns:
        (B, L, N); negative where ``p_n`` is inside ellipsoid l. The value is in
        units of length but is not the Euclidean distance to the surface.
    """
    points = _batched_points(points, foci.shape[0])
    d0 = _distances(foci[:, :, 0], points)
    d1 = _distances(foci[:, :, 1], points)
    return d0 + d1 - 2.0 * ellipsoid_semi_major(foci, radii)[..., None]


def psi(
    centres: Optional[Tensor],
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    points: Tensor,
    semi_major: Optional[Tensor] = None,
) -> Tensor:
    """All robot-object clearances, spheres first (Eqs. joint/link_coll_avoid).

    Args:
        centres: (B, K, 3) sphere centres; K may be 0, or None for no spheres.
        sphere_radii: (K,) or (B, K).
        foci: (B, L, 2, 3) ellipsoid foci; L may be 0, or None for no ellipsoids.
        ellipsoid_radii: (L,) or (B, L) semi-minor axes.
        points: (B, N, 3) object points.
        semi_major: (B, L) :func:`ellipsoid_semi_major` of ``foci`` when the caller has it.

    Returns:
        (B, K*N + L*N): ``psi_sphere`` flattened (k major, n minor), then
        ``psi_ellipsoid`` flattened (l major, n minor).
    """
    K = 0 if centres is None else centres.shape[1]
    if K and foci is not None and foci.shape[1]:
        # one matmul-form distance for the centres and both foci: the same values, a third of
        # the calls
        B, L = foci.shape[:2]
        d = _distances(torch.cat([centres, foci.transpose(1, 2).reshape(B, 2 * L, 3)], 1),
                       _batched_points(points, B))  # (B, K + 2L, N): centres, every f0, every f1
        sph = d[:, :K] - _like(sphere_radii, centres)[..., None]
        A = ellipsoid_semi_major(foci, ellipsoid_radii) if semi_major is None else semi_major
        ell = d[:, K:K + L] + d[:, K + L:] - 2.0 * A[..., None]
        return torch.cat([sph.flatten(1), ell.flatten(1)], 1)
    parts = [points.new_zeros(points.shape[0], 0)]
    if centres is not None:
        parts.append(psi_sphere(centres, sphere_radii, points).flatten(1))
    if foci is not None:
        parts.append(psi_ellipsoid(foci, ellipsoid_radii, points).flatten(1))
    return torch.cat(parts, 1)


#: Slack (m) added to :func:`psi_below`'s threshold, far above the rounding of its square-free
#: forms in float64 and far below any margin it is used with: the mask may only err towards ``True``.
PSI_BELOW_SLACK = 1e-9


def psi_below(
    centres: Optional[Tensor],
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    points: Tensor,
    thresh: TensorLike,
) -> Tensor:
    """``psi(...) < thresh``, without a square root: the screening test of :mod:`g4g_torch.game.screen`.

    A sphere's ``|p - c| - r < t`` is ``u = r + t > 0`` and ``|p|^2 - 2 p.c < u^2 - |c|^2``. A
    link's ``|p - f0| + |p - f1| - 2A < t`` says that p is inside the confocal ellipsoid of
    semi-major axis ``a = A + t / 2``: with ``m`` the foci's midpoint and ``e = (f1 - f0) / 2``,
    that is ``a > |e|`` and ``|p - m|^2 - ((p - m) . e / a)^2 < a^2 - |e|^2``. For a scalar
    threshold each test is two or five passes over the (B, K or L, N) pairs, against ten with
    square roots. The threshold gets :data:`PSI_BELOW_SLACK`, so a pair at the threshold is kept
    (the mask is a superset).

    The square-free forms cancel: in float32 a squared distance of ~0.04 m^2 rounds by ~1e-8
    m^2, a micrometre on a distance of 5 mm, enough to drop pairs at the threshold. Inputs in a
    lower precision are therefore tested in float64 (the mask is the only output).

    Args:
        centres, sphere_radii, foci, ellipsoid_radii, points: as :func:`psi`.
        thresh: a scalar, or a tensor that broadcasts to psi's (B, K*N + L*N).
    Returns:
        (B, K*N + L*N) bool, in :func:`psi`'s layout.
    """
    if points.dtype != torch.float64 and points.device.type != "mps":  # MPS has no float64
        up = lambda x: x.double() if isinstance(x, Tensor) else x  # noqa: E731
        return psi_below(up(centres), up(sphere_radii), up(foci), up(ellipsoid_radii), up(points), up(thresh))
    B, N = points.shape[0], points.shape[-2]
    points = _batched_points(points, B)
    K = 0 if centres is None else centres.shape[1]
    L = 0 if foci is None else foci.shape[1]
    t = _like(thresh, points) + PSI_BELOW_SLACK
    if t.numel() == 1:  # (1, 1, 1): broadcasts over primitives and points
        ts = te = t.reshape(1, 1, 1)
    else:
        t = t.expand(B, (K + L) * N) if t.dim() == 2 else t.reshape(-1).expand(B, (K + L) * N)
        ts, te = t[:, :K * N].reshape(B, K, N), t[:, K * N:].reshape(B, L, N)
    pt = points.transpose(1, 2)  # (B, 3, N)
    p2 = (points * points).sum(-1).unsqueeze(1)  # (B, 1, N)
    parts = [torch.zeros(B, 0, dtype=torch.bool, device=points.device)]
    if K:
        u = _like(sphere_radii, centres)[..., None] + ts  # (B, K, 1) or (B, K, N)
        rhs = torch.where(u > 0, u * u - (centres * centres).sum(-1, keepdim=True), -math.inf)
        parts.append((torch.baddbmm(p2, centres, pt, alpha=-2.0) < rhs).flatten(1))
    if L:
        f0, f1 = foci[:, :, 0], foci[:, :, 1]
        m, e = 0.5 * (f0 + f1), 0.5 * (f1 - f0)  # (B, L, 3)
        a = ellipsoid_semi_major(foci, ellipsoid_radii)[..., None] + 0.5 * te  # (B, L, 1) or (B, L, N)
        e2 = (e * e).sum(-1, keepdim=True)
        m2 = (m * m).sum(-1, keepdim=True)
        ok = (a > 0) & (a * a > e2)
        d2 = torch.baddbmm(p2, m, pt, alpha=-2.0)  # |p - m|^2 - |m|^2
        if a.shape[-1] == 1:  # fold 1/a into e: one bmm gives (p - m) . e / a
            ea = e / a.clamp_min(torch.finfo(a.dtype).tiny)
            w = torch.baddbmm(-(m * ea).sum(-1, keepdim=True), ea, pt)
            rhs = torch.where(ok, a * a - e2 - m2, -math.inf)
            parts.append((d2 - w * w < rhs).flatten(1))
        else:
            w = torch.baddbmm(-(m * e).sum(-1, keepdim=True), e, pt)  # (p - m) . e
            a2 = a * a
            lhs = a2 * (d2 + m2) - w * w
            parts.append(((lhs < a2 * (a2 - e2)) & ok).flatten(1))
    return torch.cat(parts, 1)


def _psi_at_unified(centres, sphere_radii, foci, ellipsoid_radii, p: Tensor, b: Tensor, j: Tensor,
                    semi_major: Optional[Tensor] = None) -> Tensor:
    """:func:`_psi_at` without masks: every primitive as two foci ``F0, F1`` (a sphere's both at
    its centre), a scale ``s`` (1/2 for spheres, 1 for links) and an offset (``r`` or ``2A``):
    ``psi = s (|p - F0| + |p - F1|) - offset``. For a sphere ``(d + d) / 2 = d`` exactly, so the
    values and gradients are the per-kind formulas' own. ``semi_major``: (B, L) the links' A
    (with its graph) when the caller has it."""
    parts_f, parts_o, parts_s = [], [], []
    if centres is not None and centres.shape[1]:
        B, K = centres.shape[:2]
        parts_f.append(centres.unsqueeze(2).expand(B, K, 2, 3))
        parts_o.append(_like(sphere_radii, centres).expand(B, K))
        parts_s.append(centres.new_full((K,), 0.5))
    if foci is not None and foci.shape[1]:
        B, L = foci.shape[:2]
        parts_f.append(foci)
        parts_o.append(2.0 * (ellipsoid_semi_major(foci, ellipsoid_radii) if semi_major is None else semi_major))
        parts_s.append(foci.new_ones(L))
    F = torch.cat(parts_f, 1) if len(parts_f) > 1 else parts_f[0]
    off = torch.cat(parts_o, 1) if len(parts_o) > 1 else parts_o[0]
    scale = torch.cat(parts_s) if len(parts_s) > 1 else parts_s[0]
    KL = F.shape[1]
    flat = b * KL + j
    f = F.reshape(-1, 2, 3).index_select(0, flat)  # (S, 2, 3)
    dist = safe_norm(p.unsqueeze(1) - f)  # (S, 2)
    return scale.index_select(0, j) * (dist[:, 0] + dist[:, 1]) - off.reshape(-1).index_select(0, flat)


def _psi_at(centres, sphere_radii, foci, ellipsoid_radii, points: Optional[Tensor], b: Tensor, j: Tensor,
            n: Optional[Tensor], pair_points: Optional[Tensor] = None) -> Tensor:
    """psi of selected pairs: sample b, primitive j (spheres first, then ellipsoids), point n.

    Each pair is evaluated on its own (exact norms, no matmul form), so the autograd graph
    holds only the selected pairs. ``pair_points`` (S, 3): each pair's point itself, instead of
    ``points[b, n]`` (then ``points`` and ``n`` are not used).

    Returns:
        (S,) for index tensors b, j, n of shape (S,).
    """
    if pair_points is None:
        N = points.shape[-2]
        p = points.reshape(-1, 3).index_select(0, b * N + n) if points.is_contiguous() else points[b, n]
    else:
        p = pair_points  # (S, 3)
    if b.numel() == 0:
        return p.new_zeros(0)
    return _psi_at_unified(centres, sphere_radii, foci, ellipsoid_radii, p, b, j)


def psi_pairs(centres, sphere_radii, foci, ellipsoid_radii, points: Tensor, b: Tensor, p: Tensor) -> Tensor:
    """:func:`_psi_at` for pairs given as sample b (S,) and column p (S,) in the layout of
    :func:`psi` (primitive ``p // N``, point ``p % N``), with a graph: (S,)."""
    N = points.shape[-2]
    return _psi_at(centres, sphere_radii, foci, ellipsoid_radii, points, b, torch.div(p, N, rounding_mode="floor"),
                   p % N)


def select_penetrating(values: Tensor) -> Tensor:
    """Selector for ``relu(-psi)``: the pairs with psi < 0 (the only ones with a gradient)."""
    return values < 0


def select_min(values: Tensor) -> Tensor:
    """Selector for the hard min over pairs: the arg-min pair of each sample."""
    mask = torch.zeros_like(values, dtype=torch.bool)
    if values.shape[-1]:
        mask.scatter_(-1, values.argmin(-1, keepdim=True), True)
    return mask


def psi_active(
    centres: Optional[Tensor],
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    points: Tensor,
    select,
    dense: Optional[Tensor] = None,
) -> Tensor:
    """:func:`psi` with a gradient only where it can matter.

    All pairs are evaluated without autograd; the pairs that ``select(values) -> (B, P) bool``
    picks are re-evaluated exactly with autograd and put back. With a selector that picks every
    pair whose gradient reaches the caller's loss (:func:`select_penetrating` under relu(-psi),
    :func:`select_min` under the hard min), the loss and its gradient equal those of
    :func:`psi`, at the cost of one evaluation without a graph.

    Args: as in :func:`psi`, plus ``select``, and ``dense``: the values of :func:`psi` at these
        inputs when the caller has them already (no graph needed).

    Returns:
        (B, K*N + L*N), laid out as :func:`psi`.
    """
    b, p, vals, dense = psi_selected(centres, sphere_radii, foci, ellipsoid_radii, points, select, dense)
    if b.numel() == 0:
        return dense
    return dense.index_put((b, p), vals)


def psi_selected(
    centres: Optional[Tensor],
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    points: Tensor,
    select,
    dense: Optional[Tensor] = None,
):
    """The pairs that ``select`` picks, evaluated exactly with autograd (the sparse form of
    :func:`psi_active`).

    Args: as in :func:`psi_active`.

    Returns:
        ``(b, p, values, dense)``: the picked pairs' samples (S,) and columns (S,) in the layout
        of :func:`psi`, their clearances (S,) with a graph, and the values of all pairs
        (B, K*N + L*N) without one.
    """
    B = points.shape[0] if points.dim() == 3 else (centres if centres is not None else foci).shape[0]
    points = _batched_points(points, B)
    with torch.no_grad():
        if dense is None:
            dense = psi(None if centres is None else centres.detach(), sphere_radii,
                        None if foci is None else foci.detach(), ellipsoid_radii, points.detach())
        mask = select(dense)
    b, p = mask.nonzero(as_tuple=True)
    if b.numel() == 0:
        return b, p, dense.new_zeros(0), dense
    return b, p, psi_pairs(centres, sphere_radii, foci, ellipsoid_radii, points, b, p), dense


def J_active(contacts: Tensor, contact_radii: TensorLike, points: Tensor) -> Tensor:
    """:func:`J` with the nearest point of each contact found without autograd: the same
    value and gradient (the gradient of a min is that of its arg-min).

    Returns:
        (B,).
    """
    points = _batched_points(points, contacts.shape[0])
    with torch.no_grad():
        # |p|^2 - 2 c.p: the squared distance less |c|^2, which is the same for all of a
        # contact's points, so it has the same arg-min
        pd = points.detach()
        nearest = torch.baddbmm((pd * pd).sum(-1).unsqueeze(1), contacts.detach(), pd.transpose(1, 2),
                                alpha=-2.0).argmin(-1)
    p = torch.gather(points, 1, nearest.unsqueeze(-1).expand(-1, -1, 3))
    jk = torch.relu(safe_norm(contacts - p) - _like(contact_radii, contacts))
    return 0.5 * (jk * jk).sum(-1)


def _min_pairs(values: Tensor) -> Tensor:
    """(B, M) -> (B,): the min over pairs.

    With M = 0 returns ``NO_PAIRS_VALUE`` (still attached to the autograd graph).
    """
    if values.shape[-1] == 0:
        return values.sum(-1) + NO_PAIRS_VALUE
    return values.amin(-1)


def phi(
    centres: Optional[Tensor],
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    points: Tensor,
) -> Tensor:
    """Collision indicator ``phi = min psi`` (Eq. collision-indicator); ``>= 0`` is free.

    Args:
        centres, sphere_radii, foci, ellipsoid_radii, points: as in :func:`psi`.

    Returns:
        (B,). ``NO_PAIRS_VALUE`` when K*N + L*N = 0.
    """
    return _min_pairs(psi(centres, sphere_radii, foci, ellipsoid_radii, points))


def penetration(
    centres: Optional[Tensor],
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    points: Tensor,
) -> Tensor:
    """Total violation of ``psi >= 0``: ``sum over pairs of relu(-psi)``.

    Args: as in :func:`psi`.

    Returns:
        (B,); zero iff every pair is collision-free.
    """
    return torch.relu(-psi(centres, sphere_radii, foci, ellipsoid_radii, points)).sum(-1)


def penetration_depth(
    centres: Optional[Tensor],
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    points: Tensor,
) -> Tensor:
    """Worst violation ``relu(-phi)`` with the hard min.

    Args: as in :func:`psi`.

    Returns:
        (B,).
    """
    return torch.relu(-phi(centres, sphere_radii, foci, ellipsoid_radii, points))


def _as_pairs(pairs: Optional[Tensor], ref: Tensor) -> Tensor:
    """(P, 2) long index pairs on ``ref``'s device; None -> (0, 2)."""
    if pairs is None:
        return torch.zeros(0, 2, dtype=torch.long, device=ref.device)
    return torch.as_tensor(pairs, dtype=torch.long, device=ref.device).reshape(-1, 2)


def _sphere_sphere(centres: Tensor, radii: Tensor, pairs: Tensor) -> Tensor:
    """``||c_i - c_j|| - (r_i + r_j)`` for pairs (P, 2) -> (B, P)."""
    i, j = pairs[:, 0], pairs[:, 1]
    dist = safe_norm(centres[:, i] - centres[:, j])
    return dist - (radii.index_select(-1, i) + radii.index_select(-1, j))


def _ellipsoid_sphere(
    foci: Tensor, ellipsoid_radii: TensorLike, centres: Tensor, radii: Tensor, pairs: Tensor
) -> Tensor:
    """``|c_k - f0_l| + |c_k - f1_l| - 2A_l - 2 r_k`` for pairs (l, k) (Q, 2) -> (B, Q)."""
    l, k = pairs[:, 0], pairs[:, 1]
    f = foci[:, l]  # (B, Q, 2, 3)
    c = centres[:, k]  # (B, Q, 3)
    sum_dist = safe_norm(c - f[:, :, 0]) + safe_norm(c - f[:, :, 1])
    semi_major = ellipsoid_semi_major(foci, ellipsoid_radii).index_select(-1, l)
    return sum_dist - 2.0 * semi_major - 2.0 * radii.index_select(-1, k)


def phi_self_pairs(
    centres: Tensor,
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    sphere_pairs: Optional[Tensor],
    ellipsoid_sphere_pairs: Optional[Tensor],
) -> Tensor:
    """Self-collision clearances (Eqs. self_joint_coll_avoid / self_link_coll_avoid).

    * sphere-sphere pair ``(i, j)``: ``||c_i - c_j|| - (r_i + r_j)``;
    * ellipsoid-sphere pair ``(l, k)``: ``|c_k - f0_l| + |c_k - f1_l| - 2A_l - 2 r_k``.

    The ellipsoid term inflates the ellipsoid's focal-sum threshold by ``2 r_k``.
    This is conservative: the focal sum is 2-Lipschitz in the point, so a value
    ``>= 0`` guarantees that no point of sphere k lies inside ellipsoid l, while a
    negative value does not always mean they overlap.

    Args:
        centres: (B, K, 3) sphere centres.
        sphere_radii: (K,) or (B, K).
        foci: (B, L, 2, 3) ellipsoid foci (may be None when there are no
            ellipsoid-sphere pairs).
        ellipsoid_radii: (L,) or (B, L) semi-minor axes.
        sphere_pairs: (P, 2) long, sphere indices ``(i, j)``; None or empty for none.
        ellipsoid_sphere_pairs: (Q, 2) long, ``(ellipsoid l, sphere k)``; None or
            empty for none. Pair lists are chosen by the caller (e.g. excluding
            adjacent bodies).

    Returns:
        (B, P + Q): sphere-sphere values first, then ellipsoid-sphere values.
    """
    radii = _like(sphere_radii, centres)
    sphere_pairs = _as_pairs(sphere_pairs, centres)
    ell_pairs = _as_pairs(ellipsoid_sphere_pairs, centres)
    parts = [_sphere_sphere(centres, radii, sphere_pairs)]
    if ell_pairs.shape[0] > 0:
        parts.append(_ellipsoid_sphere(foci, ellipsoid_radii, centres, radii, ell_pairs))
    return torch.cat(parts, -1)


def self_pair_table(K: int, sphere_pairs: Tensor, ellipsoid_sphere_pairs: Tensor) -> Tuple[Tensor, Tensor, Tensor]:
    """Each self-collision pair of :func:`phi_self_pairs` as a point against a primitive:
    ``(point, prim, w)`` (P + Q,) each, with ``point`` the sphere whose centre is the point,
    ``prim`` the primitive in :func:`_psi_at_unified`'s numbering (spheres, then links at K + l)
    and ``w`` the multiple of the point's radius to subtract (1 for sphere-sphere pairs, 2 for
    ellipsoid-sphere pairs): the pair's value is ``psi_prim(c_point) - w r_point``."""
    point = torch.cat([sphere_pairs[:, 0], ellipsoid_sphere_pairs[:, 1]])
    prim = torch.cat([sphere_pairs[:, 1], K + ellipsoid_sphere_pairs[:, 0]])
    w = torch.cat([torch.ones(sphere_pairs.shape[0], dtype=torch.long, device=point.device),
                   torch.full((ellipsoid_sphere_pairs.shape[0],), 2, dtype=torch.long, device=point.device)])
    return point, prim, w


def _self_at(centres: Tensor, sphere_radii: TensorLike, foci: Optional[Tensor], ellipsoid_radii: TensorLike,
             sphere_pairs: Tensor, ellipsoid_sphere_pairs: Tensor, b: Tensor, p: Tensor) -> Tensor:
    """:func:`phi_self_pairs` at the entries (sample b (S,), column p (S,)) only, with a graph
    over them alone: (S,). Each pair is a point (a sphere's centre) against a primitive, through
    :func:`_psi_at_unified`, less ``w r`` of the point's sphere (:func:`self_pair_table`); the
    same values as the dense form, within rounding."""
    radii = _like(sphere_radii, centres)
    point, prim, w = (t.index_select(0, p) for t in self_pair_table(centres.shape[1], sphere_pairs,
                                                                    ellipsoid_sphere_pairs))
    r = radii[b, point] if radii.dim() == 2 else radii.index_select(0, point)
    return _psi_at_unified(centres, radii, foci, ellipsoid_radii, centres[b, point], b, prim) - w.to(r.dtype) * r


def _phi_self_screen(centres: Tensor, sphere_radii: TensorLike, foci: Optional[Tensor], ellipsoid_radii: TensorLike,
                     sphere_pairs: Tensor, ellipsoid_sphere_pairs: Tensor) -> Tensor:
    """:func:`phi_self_pairs` (B, P + Q) from the matmul form of the distances
    (:func:`_distances`, all sphere-sphere and focus-sphere distances at once), without a graph:
    several times faster than gathering the pairs' coordinates, and within rounding of it, for
    choosing which pairs to evaluate exactly."""
    radii = _like(sphere_radii, centres)
    B = centres.shape[0]
    parts = [centres.new_zeros(B, 0)]
    if sphere_pairs.shape[0]:
        i, j = sphere_pairs[:, 0], sphere_pairs[:, 1]
        d = _distances(centres, centres)[:, i, j]
        parts.append(d - (radii[..., i] + radii[..., j]))
    if ellipsoid_sphere_pairs.shape[0]:
        l, k = ellipsoid_sphere_pairs[:, 0], ellipsoid_sphere_pairs[:, 1]
        d = _distances(foci.reshape(B, -1, 3), centres)  # (B, 2L, K): focus 2l + e of link l
        sum_dist = d[:, 2 * l, k] + d[:, 2 * l + 1, k]
        semi_major = ellipsoid_semi_major(foci, ellipsoid_radii)[:, l]
        parts.append(sum_dist - 2.0 * semi_major - 2.0 * radii[..., k])
    return torch.cat(parts, -1)


def phi_self_selected(centres: Tensor, sphere_radii: TensorLike, foci: Optional[Tensor],
                      ellipsoid_radii: TensorLike, sphere_pairs: Optional[Tensor],
                      ellipsoid_sphere_pairs: Optional[Tensor], select=None):
    """The self-collision pairs that ``select`` picks (default: the colliding ones, value < 0),
    evaluated with autograd; the sparse form of :func:`phi_self_pairs`, with the same values and
    gradients there.

    Returns:
        ``(b, p, values)``: the picked entries' samples (S,) and columns (S,) in the layout of
        :func:`phi_self_pairs`, and their clearances (S,) with a graph.
    """
    sphere_pairs, ell_pairs = _as_pairs(sphere_pairs, centres), _as_pairs(ellipsoid_sphere_pairs, centres)
    with torch.no_grad():
        dense = _phi_self_screen(centres.detach(), sphere_radii, None if foci is None else foci.detach(),
                                 ellipsoid_radii, sphere_pairs, ell_pairs)
        mask = dense < 0 if select is None else select(dense)
    b, p = mask.nonzero(as_tuple=True)
    if b.numel() == 0:
        return b, p, dense.new_zeros(0)
    return b, p, _self_at(centres, sphere_radii, foci, ellipsoid_radii, sphere_pairs, ell_pairs, b, p)


def phi_self(
    centres: Tensor,
    sphere_radii: TensorLike,
    foci: Optional[Tensor],
    ellipsoid_radii: TensorLike,
    sphere_pairs: Optional[Tensor],
    ellipsoid_sphere_pairs: Optional[Tensor],
) -> Tensor:
    """Self-collision indicator ``phi_self = min psi_self`` (Eq. self-collision-indicator).

    Args:
        centres, sphere_radii, foci, ellipsoid_radii, sphere_pairs,
        ellipsoid_sphere_pairs: as in :func:`phi_self_pairs`.

    Returns:
        (B,); ``>= 0`` means no self-collision. When there are no pairs at all it is
        ``NO_PAIRS_VALUE`` (1.0) for every sample, with zero gradient.
    """
    values = phi_self_pairs(
        centres, sphere_radii, foci, ellipsoid_radii, sphere_pairs, ellipsoid_sphere_pairs
    )
    return _min_pairs(values)


def J_k(contacts: Tensor, contact_radii: TensorLike, points: Tensor) -> Tensor:
    """Per-contact term ``J_k = max(min_n ||p'_k - p_n|| - r'_k, 0)``.

    Args:
        contacts: (B, K', 3) designated robot points (fingertips).
        contact_radii: (K',) or (B, K') contact thresholds ``r'_k``.
        points: (B, N, 3) object points (or (N, 3), shared), N >= 1.

    Returns:
        (B, K').
    """
    points = _batched_points(points, contacts.shape[0])
    nearest = _distances(contacts, points).amin(-1)
    return torch.relu(nearest - _like(contact_radii, contacts))


def J(contacts: Tensor, contact_radii: TensorLike, points: Tensor) -> Tensor:
    """Grasp objective ``J = 1/2 sum_k J_k^2`` (Eq. grasp-objective).

    Args: as in :func:`J_k`.

    Returns:
        (B,); zero iff every contact point is within ``r'_k`` of some object point.
    """
    jk = J_k(contacts, contact_radii, points)
    return 0.5 * (jk * jk).sum(-1)


def s_R(omega: Tensor, lower: TensorLike, upper: TensorLike) -> Tensor:
    """Robot state squash ``x = (upper - lower) sigmoid(omega) + lower`` (Eq. squash1).

    Evaluated as ``torch.lerp(lower, upper, sigmoid(omega))`` (the same function),
    which stays within ``[lower, upper]`` under rounding when the sigmoid saturates.

    Args:
        omega: (B, D) unconstrained variables.
        lower, upper: (D,) (or broadcastable) bounds, ``lower < upper``.

    Returns:
        (B, D) in ``(lower, upper)`` (the bounds themselves once the sigmoid
        saturates in floating point).
    """
    lo, hi = _like(lower, omega), _like(upper, omega)
    weight = torch.sigmoid(omega)
    return torch.lerp(lo.expand_as(weight), hi.expand_as(weight), weight)


def s_R_inv(x: Tensor, lower: TensorLike, upper: TensorLike, clamp: float = 1e-6) -> Tensor:
    """Inverse of :func:`s_R`: ``logit((x - lower) / (upper - lower))``.

    ``x`` is first clamped into the open interval: its normalised value
    ``(x - lower) / (upper - lower)`` is clamped to ``[clamp, 1 - clamp]``.

    Args:
        x: (B, D) values.
        lower, upper: (D,) bounds.
        clamp: margin in normalised units, in (0, 0.5).

    Returns:
        (B, D) finite ``omega`` with ``s_R(omega) == x`` for x inside the margin.
    """
    lo, hi = _like(lower, x), _like(upper, x)
    unit = torch.clamp((x - lo) / (hi - lo), clamp, 1.0 - clamp)
    return torch.logit(unit)


def s_O(omega: Tensor, eps: TensorLike) -> Tensor:
    """Object twist squash ``delta = 2 eps sigmoid(omega) - eps`` (Eq. squash2).

    Args:
        omega: (B, 6) unconstrained variables.
        eps: (6,) positive twist bounds (rotation first, then translation).

    Returns:
        (B, 6) in ``(-eps, eps)``.
    """
    e = _like(eps, omega)
    return s_R(omega, -e, e)


def s_O_inv(delta: Tensor, eps: TensorLike, clamp: float = 1e-6) -> Tensor:
    """Inverse of :func:`s_O`, clamping ``delta`` into ``(-eps, eps)`` as in :func:`s_R_inv`.

    Args:
        delta: (B, 6) twists.
        eps: (6,) positive bounds.
        clamp: margin in normalised units.

    Returns:
        (B, 6).
    """
    e = _like(eps, delta)
    return s_R_inv(delta, -e, e, clamp)
