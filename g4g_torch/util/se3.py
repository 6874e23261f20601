"""Rigid-body maps: the se(3)/so(3) exponential and rotation conversions.

The object transformation of the paper (Eq. ``obj_tsfmt``) is a twist
``delta = [omega, v]`` in se(3): ``omega`` (rad, 3) is the rotation part and
comes FIRST, ``v`` (m, 3) is the translation part. :func:`se3_exp` maps it to a
4x4 homogeneous transform ``exp(hat(delta))``.

All functions are batched (batch first), differentiable, and take their dtype and
device from their inputs. Quaternions are (w, x, y, z) throughout (MuJoCo's order; scipy's
``Rotation`` is xyzw). :func:`quaternion_to_matrix_np` and :func:`matrix_to_quaternion_np` are
the numpy forms (float64, any leading shape) of the same conversions, for numpy call sites.

Small angles
------------
The closed forms of the exponential contain ``sin(t)/t``, ``(1-cos t)/t^2`` and
``(t - sin t)/t^3`` with ``t = |omega|``. Below ``SMALL_ANGLE`` these are replaced
by their Taylor series (accurate to float64 precision there), chosen with
``torch.where`` on a "safe" angle so that neither branch yields NaN values or NaN
gradients, including at exactly ``omega = 0``. The switch sits well above 1e-4
because ``(t - sin t)/t^3`` loses precision to cancellation as ``t`` shrinks
(relative error about ``6 * eps / t^2``); at 0.25 that is ~1e-14 in float64 and
~1e-5 in float32.
"""
from __future__ import annotations

import functools

import numpy as np
import torch
from torch import Tensor

__all__ = [
    "SMALL_ANGLE",
    "so3_hat",
    "so3_exp",
    "se3_exp",
    "transform_points",
    "euler_xyz_to_matrix",
    "matrix_to_quaternion",
    "quaternion_to_matrix",
    "matrix_to_quaternion_np",
    "quaternion_to_matrix_np",
]

#: Rotation angle (rad) below which Taylor series replace the closed forms.
SMALL_ANGLE = 0.25

_N_TAYLOR = 6  # terms in x = t^2; the first dropped term is below 1e-16 at SMALL_ANGLE


def _taylor_coefficients(first_factorial: int) -> list:
    """The coefficients of ``sum_n (-x)^n / (2n + first_factorial)!``, n < _N_TAYLOR."""
    coeffs = []
    fact = 1.0
    for k in range(1, first_factorial + 2 * _N_TAYLOR):
        fact *= k
        if k >= first_factorial and (k - first_factorial) % 2 == 0:
            n = (k - first_factorial) // 2
            coeffs.append((-1.0) ** n / fact)
    return coeffs


@functools.lru_cache(maxsize=None)
def _constants(name: str, dtype, device) -> Tensor:
    """Constant tensors of this module, built once per dtype and device:

    * ``"series"`` (_N_TAYLOR, 3): the coefficients of the three series of :func:`_taylor3`;
    * ``"hat"`` (3, 9): the generators G_k of so(3), ``[omega]_x = sum_k omega_k G_k``;
    * ``"euler"`` (3, 3, 3, 3): ``base, C, S`` with ``Rx, Ry, Rz = base + cos * C + sin * S``.
    """
    if name == "series":
        out = torch.tensor([_taylor_coefficients(f) for f in (1, 2, 3)], dtype=torch.float64).t()
    elif name == "hat":
        out = torch.zeros(3, 3, 3, dtype=torch.float64)
        for k, (i, j) in enumerate(((2, 1), (0, 2), (1, 0))):
            out[k, i, j], out[k, j, i] = 1.0, -1.0
        out = out.reshape(3, 9)
    elif name == "euler":
        out = torch.zeros(3, 3, 3, 3, dtype=torch.float64)  # base, C, S
        for axis in range(3):
            i, j = [k for k in range(3) if k != axis]  # the rotated plane, in a right-handed order
            if axis == 1:
                i, j = j, i  # Ry: (z, x)
            out[0, axis, axis, axis] = 1.0
            out[1, axis, i, i] = out[1, axis, j, j] = 1.0
            out[2, axis, i, j], out[2, axis, j, i] = -1.0, 1.0
    else:
        raise KeyError(name)
    return out.to(dtype=dtype, device=device)


def _taylor3(x: Tensor) -> Tensor:
    """``sum_n (-x)^n / (2n + f)!`` for n < _N_TAYLOR and f = 1, 2, 3 at once: (..., 3), the
    series of ``sin(t)/t``, ``(1-cos t)/t^2`` and ``(t - sin t)/t^3`` with ``x = t^2``, by Horner
    steps on a stacked (..., 3) value."""
    c = _constants("series", x.dtype, x.device)
    xs = x.unsqueeze(-1)
    out = c[-1].expand(xs.shape[:-1] + (3,))
    for i in range(c.shape[0] - 2, -1, -1):
        out = torch.addcmul(c[i], out, xs)
    return out


def _so3_coefficients(omega: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Coefficients of the so(3)/se(3) exponential.

    Args:
        omega: (..., 3) rotation vectors.

    Returns:
        ``(a, b, c)``, each (...,): ``sin t / t``, ``(1 - cos t)/t^2`` and
        ``(t - sin t)/t^3`` with ``t = |omega|``, NaN-free in value and gradient. When every
        angle is on one side of SMALL_ANGLE only that side's form is evaluated (the same values).
    """
    theta2 = (omega * omega).sum(-1)
    small = theta2 < SMALL_ANGLE**2
    n_small = int(small.sum())
    if n_small == small.numel():  # all small (Player 2's twists): the series only
        return _taylor3(theta2).unbind(-1)
    theta = torch.sqrt(torch.where(small, torch.ones_like(theta2), theta2))
    a_exact = torch.sin(theta) / theta
    half_sinc = torch.sin(0.5 * theta) / (0.5 * theta)
    b_exact = 0.5 * half_sinc * half_sinc  # (1 - cos t)/t^2 without cancellation
    c_exact = (1.0 - a_exact) / (theta * theta)
    if n_small == 0:
        return a_exact, b_exact, c_exact
    x = torch.where(small, theta2, torch.zeros_like(theta2))
    a, b, c = _taylor3(x).unbind(-1)
    return torch.where(small, a, a_exact), torch.where(small, b, b_exact), torch.where(small, c, c_exact)


def so3_hat(omega: Tensor) -> Tensor:
    """Skew-symmetric matrix ``[omega]_x`` with ``[omega]_x u = omega x u``.

    Args:
        omega: (..., 3).

    Returns:
        (..., 3, 3).
    """
    # one matmul with the generators
    return (omega @ _constants("hat", omega.dtype, omega.device)).reshape(omega.shape[:-1] + (3, 3))


def _eye_like(w: Tensor) -> Tensor:
    """Identity broadcastable against (..., 3, 3) tensor ``w``."""
    return torch.eye(3, dtype=w.dtype, device=w.device).expand_as(w)


def so3_exp(omega: Tensor) -> Tensor:
    """Rodrigues' formula ``R = I + a W + b W^2`` with ``W = hat(omega)``.

    Args:
        omega: (B, 3) rotation vectors (axis * angle, rad).

    Returns:
        (B, 3, 3) rotation matrices.
    """
    a, b, _ = _so3_coefficients(omega)
    w = so3_hat(omega)
    w2 = w @ w
    return _eye_like(w) + a[..., None, None] * w + b[..., None, None] * w2


def se3_exp(delta: Tensor) -> Tensor:
    """Exponential map of a twist, ``exp(hat(delta))``.

    ``R = I + a W + b W^2`` and ``t = (I + b W + c W^2) v``.

    Args:
        delta: (B, 6) twists ``[omega (rad, 3), v (m, 3)]``, rotation first.

    Returns:
        (B, 4, 4) homogeneous transforms.
    """
    omega, v = delta[..., :3], delta[..., 3:]
    a, b, c = _so3_coefficients(omega)
    w = so3_hat(omega)
    w2 = w @ w
    eye = _eye_like(w)
    rot = eye + a[..., None, None] * w + b[..., None, None] * w2
    jac = eye + b[..., None, None] * w + c[..., None, None] * w2
    trans = (jac @ v[..., None])[..., 0]
    top = torch.cat([rot, trans[..., None]], -1)
    bottom = torch.zeros_like(top[..., :1, :])
    bottom[..., 0, 3] = 1.0
    return torch.cat([top, bottom], -2)


def transform_points(transform: Tensor, points: Tensor) -> Tensor:
    """Apply homogeneous transforms to point sets, ``R p + t``.

    Args:
        transform: (B, 4, 4).
        points: (B, N, 3), or (N, 3) shared by every transform.

    Returns:
        (B, N, 3).
    """
    rot = transform[..., :3, :3]
    trans = transform[..., :3, 3]
    return points @ rot.transpose(-1, -2) + trans[..., None, :]


def euler_xyz_to_matrix(euler: Tensor) -> Tensor:
    """Intrinsic 'XYZ' Euler angles to rotation, ``R = Rx(a) Ry(b) Rz(c)``.

    Same convention as ``scipy.spatial.transform.Rotation.from_euler('XYZ', ...)``.

    Args:
        euler: (B, 3) angles ``(a, b, c)`` in rad.

    Returns:
        (B, 3, 3).
    """
    # the three axis rotations at once, as constant + cos * C + sin * S (B, 3, 3, 3): a few
    # large ops instead of three stacks of nine entries (a forward and backward several times
    # cheaper at small batches)
    base, cos_part, sin_part = _constants("euler", euler.dtype, euler.device)
    cs = euler.unsqueeze(-1).unsqueeze(-1)  # (B, 3, 1, 1)
    M = torch.addcmul(torch.addcmul(base, torch.cos(cs), cos_part), torch.sin(cs), sin_part)
    return M[:, 0] @ M[:, 1] @ M[:, 2]


def _safe_unit(q: Tensor) -> Tensor:
    """Normalise along the last dim with a NaN-free norm; shape kept."""
    tiny = torch.finfo(q.dtype).tiny
    return q / torch.sqrt(torch.clamp((q * q).sum(-1, keepdim=True), min=tiny))


def quaternion_to_matrix(quat: Tensor) -> Tensor:
    """Quaternion (w, x, y, z) to rotation matrix; the input is normalised first.

    Args:
        quat: (B, 4) wxyz, any non-zero norm.

    Returns:
        (B, 3, 3).
    """
    w, x, y, z = _safe_unit(quat).unbind(-1)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return torch.stack([torch.stack(r, -1) for r in rows], -2)


def _sqrt_positive_part(x: Tensor) -> Tensor:
    """``sqrt(max(x, 0))`` with zero (not infinite) gradient where ``x <= 0``."""
    pos = x > 0
    return torch.where(pos, torch.sqrt(torch.where(pos, x, torch.ones_like(x))), torch.zeros_like(x))


def matrix_to_quaternion(matrix: Tensor) -> Tensor:
    """Rotation matrix to unit quaternion (w, x, y, z) with ``w >= 0``.

    Builds the four candidate quaternions (one per largest diagonal combination)
    and keeps the best conditioned one, so it is stable for every rotation.

    Args:
        matrix: (B, 3, 3) rotation matrices.

    Returns:
        (B, 4) wxyz, unit norm, sign chosen so that ``w >= 0``.
    """
    m = matrix
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    q_abs = _sqrt_positive_part(
        torch.stack(
            [
                1 + m00 + m11 + m22,
                1 + m00 - m11 - m22,
                1 - m00 + m11 - m22,
                1 - m00 - m11 + m22,
            ],
            -1,
        )
    )
    q0, q1, q2, q3 = q_abs.unbind(-1)
    candidates = torch.stack(
        [
            torch.stack([q0 * q0, m21 - m12, m02 - m20, m10 - m01], -1),
            torch.stack([m21 - m12, q1 * q1, m10 + m01, m02 + m20], -1),
            torch.stack([m02 - m20, m10 + m01, q2 * q2, m12 + m21], -1),
            torch.stack([m10 - m01, m20 + m02, m21 + m12, q3 * q3], -1),
        ],
        -2,
    )  # (..., 4 candidates, 4 components)
    candidates = candidates / (2.0 * torch.clamp(q_abs, min=0.1)[..., None])
    best = q_abs.argmax(-1)[..., None, None].expand(*q_abs.shape[:-1], 1, 4)
    quat = _safe_unit(torch.gather(candidates, -2, best)[..., 0, :])
    sign = torch.where(quat[..., :1] < 0, -torch.ones_like(quat[..., :1]), torch.ones_like(quat[..., :1]))
    return quat * sign


def quaternion_to_matrix_np(quat) -> np.ndarray:
    """numpy :func:`quaternion_to_matrix`: (..., 4) wxyz (normalised first) -> (..., 3, 3) float64."""
    q = np.asarray(quat, dtype=np.float64)
    if q.shape[-1:] != (4,):
        raise ValueError(f"quaternions must have shape (..., 4) (wxyz), got {q.shape}")
    R = quaternion_to_matrix(torch.from_numpy(np.ascontiguousarray(q.reshape(-1, 4))))
    return R.numpy().reshape(q.shape[:-1] + (3, 3))


def matrix_to_quaternion_np(matrix) -> np.ndarray:
    """numpy :func:`matrix_to_quaternion`: (..., 3, 3) rotations -> (..., 4) unit wxyz, w >= 0, float64."""
    m = np.asarray(matrix, dtype=np.float64)
    if m.shape[-2:] != (3, 3):
        raise ValueError(f"rotation matrices must have shape (..., 3, 3), got {m.shape}")
    q = matrix_to_quaternion(torch.from_numpy(np.ascontiguousarray(m.reshape(-1, 3, 3))))
    return q.numpy().reshape(m.shape[:-2] + (4,))
