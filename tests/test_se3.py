"""Tests for g4g_torch.util.se3 (CPU, float64 unless stated)."""
import numpy as np
import pytest
import scipy.linalg
import torch
from scipy.spatial.transform import Rotation

from g4g_torch.util.se3 import (
    SMALL_ANGLE,
    euler_xyz_to_matrix,
    matrix_to_quaternion,
    quaternion_to_matrix,
    se3_exp,
    so3_exp,
    so3_hat,
    transform_points,
)

DT = torch.float64


def _randn(gen, *shape, scale=1.0):
    return scale * torch.randn(*shape, generator=gen, dtype=DT)


def _twist_matrix(delta: np.ndarray) -> np.ndarray:
    """4x4 se(3) matrix of a twist [omega, v]."""
    w, v = delta[:3], delta[3:]
    m = np.zeros((4, 4))
    m[:3, :3] = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    m[:3, 3] = v
    return m


def _loop(fn, *batched):
    """Stack fn over B=1 slices of every argument."""
    batch = batched[0].shape[0]
    return torch.cat([fn(*(a[b : b + 1] for a in batched)) for b in range(batch)])


def _unit_quaternions(gen, n):
    q = _randn(gen, n, 4)
    return q / q.norm(dim=-1, keepdim=True)


# --------------------------------------------------------------------------- values


@pytest.mark.parametrize("scale", [1e-6, 1e-2, 0.2, 0.3, 1.0, 2.5])
def test_se3_exp_matches_expm(gen, scale):
    delta = _randn(gen, 16, 6)
    delta[:, :3] *= scale  # angle scale around / across the Taylor switch
    ours = se3_exp(delta).numpy()
    for i in range(delta.shape[0]):
        ref = scipy.linalg.expm(_twist_matrix(delta[i].numpy()))
        np.testing.assert_allclose(ours[i], ref, atol=1e-13, rtol=0)


def test_se3_exp_pure_translation_and_rotation(gen):
    delta = torch.tensor([[0.0, 0.0, 0.0, 0.1, -0.2, 0.3], [0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0]], dtype=DT)
    T = se3_exp(delta)
    expected0 = torch.eye(4, dtype=DT)
    expected0[:3, 3] = torch.tensor([0.1, -0.2, 0.3], dtype=DT)
    torch.testing.assert_close(T[0], expected0, atol=1e-15, rtol=0)
    rot_z = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], dtype=DT)
    torch.testing.assert_close(T[1, :3, :3], rot_z, atol=1e-15, rtol=0)
    torch.testing.assert_close(T[1, 3], torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=DT))


def test_se3_exp_zero_is_identity():
    T = se3_exp(torch.zeros(3, 6, dtype=DT))
    assert torch.equal(T, torch.eye(4, dtype=DT).expand(3, 4, 4))


def test_se3_exp_continuous_across_switch(gen):
    axis = _randn(gen, 1, 3)
    axis = axis / axis.norm()
    v = _randn(gen, 1, 3)
    switch = torch.tensor(SMALL_ANGLE, dtype=DT)
    angle_below = torch.nextafter(switch, torch.tensor(0.0, dtype=DT))  # Taylor branch
    below = torch.cat([axis * angle_below, v], -1)
    above = torch.cat([axis * switch * (1 + 4e-16), v], -1)  # closed-form branch
    assert (below[:, :3] ** 2).sum() < SMALL_ANGLE**2 <= (above[:, :3] ** 2).sum()
    torch.testing.assert_close(se3_exp(below), se3_exp(above), atol=1e-14, rtol=0)


def test_se3_exp_derivative_at_zero_is_generator():
    jac = torch.autograd.functional.jacobian(lambda d: se3_exp(d[None])[0], torch.zeros(6, dtype=DT))
    for i in range(6):
        e = np.zeros(6)
        e[i] = 1.0
        np.testing.assert_allclose(jac[..., i].numpy(), _twist_matrix(e), atol=1e-15)


def test_so3_exp_is_rotation_and_matches_se3(gen):
    omega = _randn(gen, 20, 3, scale=2.0)
    R = so3_exp(omega)
    eye = torch.eye(3, dtype=DT).expand(20, 3, 3)
    torch.testing.assert_close(R @ R.transpose(-1, -2), eye, atol=1e-13, rtol=0)
    torch.testing.assert_close(torch.linalg.det(R), torch.ones(20, dtype=DT), atol=1e-13, rtol=0)
    delta = torch.cat([omega, torch.zeros_like(omega)], -1)
    torch.testing.assert_close(se3_exp(delta)[:, :3, :3], R, atol=1e-15, rtol=0)
    ref = Rotation.from_rotvec(omega.numpy()).as_matrix()
    np.testing.assert_allclose(R.numpy(), ref, atol=1e-13)


def test_so3_hat_cross_product(gen):
    w, u = _randn(gen, 5, 3), _randn(gen, 5, 3)
    torch.testing.assert_close((so3_hat(w) @ u[..., None])[..., 0], torch.linalg.cross(w, u))


def test_transform_points_hand_case():
    T = torch.eye(4, dtype=DT).repeat(2, 1, 1)
    T[1, :3, :3] = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], dtype=DT)
    T[1, :3, 3] = torch.tensor([1.0, 2.0, 3.0], dtype=DT)
    pts = torch.tensor([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]], dtype=DT)
    out = transform_points(T, pts)
    assert out.shape == (2, 2, 3)
    torch.testing.assert_close(out[0], pts)
    expected = torch.tensor([[1.0, 3.0, 3.0], [0.0, 2.0, 4.0]], dtype=DT)
    torch.testing.assert_close(out[1], expected)
    torch.testing.assert_close(transform_points(T, pts.expand(2, 2, 3)), out)


def test_euler_matches_scipy(gen):
    euler = _randn(gen, 32, 3, scale=2.0)
    ref = Rotation.from_euler("XYZ", euler.numpy()).as_matrix()
    np.testing.assert_allclose(euler_xyz_to_matrix(euler).numpy(), ref, atol=1e-14)


def test_quaternion_to_matrix_matches_scipy(gen):
    q = _randn(gen, 32, 4)  # not normalised on purpose
    ref = Rotation.from_quat(q[:, [1, 2, 3, 0]].numpy()).as_matrix()  # scipy: xyzw
    np.testing.assert_allclose(quaternion_to_matrix(q).numpy(), ref, atol=1e-14)


def test_quaternion_round_trip(gen):
    q = _unit_quaternions(gen, 64)
    q = q * torch.sign(q[:, :1])  # canonical w >= 0
    q_back = matrix_to_quaternion(quaternion_to_matrix(q))
    torch.testing.assert_close(q_back, q, atol=1e-13, rtol=0)
    R = Rotation.random(64, random_state=1).as_matrix()
    R_t = torch.from_numpy(R)
    torch.testing.assert_close(quaternion_to_matrix(matrix_to_quaternion(R_t)), R_t, atol=1e-13, rtol=0)


def test_matrix_to_quaternion_half_turns():
    """w = 0 (180 degree) rotations, where the trace candidate is degenerate."""
    rotvecs = np.pi * np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [0.6, 0.8, 0], [0, 0.6, -0.8]])
    R = torch.from_numpy(Rotation.from_rotvec(rotvecs).as_matrix())
    q = matrix_to_quaternion(R)
    torch.testing.assert_close(q.norm(dim=-1), torch.ones(5, dtype=DT))
    torch.testing.assert_close(quaternion_to_matrix(q), R, atol=1e-13, rtol=0)
    assert (q[:, 0] >= 0).all()


def test_float32_dtype_kept(gen):
    delta = _randn(gen, 4, 6).float()
    assert se3_exp(delta).dtype == torch.float32
    assert matrix_to_quaternion(so3_exp(delta[:, :3])).dtype == torch.float32
    ref = torch.from_numpy(np.stack([scipy.linalg.expm(_twist_matrix(d)) for d in delta.double().numpy()]))
    torch.testing.assert_close(se3_exp(delta).double(), ref, atol=1e-5, rtol=0)


# ------------------------------------------------------------------ batch == loop


def test_batch_equals_loop(gen):
    delta = _randn(gen, 7, 6)
    delta[0] = 0.0
    delta[1, :3] *= 1e-3
    pts = _randn(gen, 7, 5, 3)
    euler = _randn(gen, 7, 3)
    q = _randn(gen, 7, 4)
    R = so3_exp(delta[:, :3])
    cases = [
        (se3_exp, (delta,)),
        (so3_exp, (delta[:, :3],)),
        (transform_points, (se3_exp(delta), pts)),
        (euler_xyz_to_matrix, (euler,)),
        (quaternion_to_matrix, (q,)),
        (matrix_to_quaternion, (R,)),
    ]
    for fn, args in cases:
        torch.testing.assert_close(fn(*args), _loop(fn, *args), atol=1e-12, rtol=0, msg=fn.__name__)


# ---------------------------------------------------------------------- gradients


def _req(x):
    return x.detach().clone().requires_grad_(True)


@pytest.mark.parametrize("kind", ["random", "zero", "tiny", "small"])
def test_gradcheck_se3_exp(gen, kind):
    delta = _randn(gen, 3, 6)
    if kind == "zero":
        delta = torch.zeros(3, 6, dtype=DT)
    elif kind == "tiny":
        delta[:, :3] = 1e-9 * delta[:, :3]
    elif kind == "small":
        delta[:, :3] = 1e-2 * delta[:, :3]
    assert torch.autograd.gradcheck(se3_exp, (_req(delta),))


def test_no_nan_grad_at_zero():
    for fn, dim in [(se3_exp, 6), (so3_exp, 3)]:
        x = torch.zeros(2, dim, dtype=DT, requires_grad=True)
        (fn(x) ** 2).sum().backward()
        assert torch.isfinite(x.grad).all()
    x = torch.zeros(2, 6, dtype=torch.float32, requires_grad=True)
    se3_exp(x).sum().backward()
    assert torch.isfinite(x.grad).all()


def test_gradcheck_so3_exp_and_transform(gen):
    assert torch.autograd.gradcheck(so3_exp, (_req(_randn(gen, 3, 3)),))
    assert torch.autograd.gradcheck(so3_exp, (torch.zeros(2, 3, dtype=DT, requires_grad=True),))
    T = se3_exp(_randn(gen, 2, 6))
    assert torch.autograd.gradcheck(transform_points, (_req(T), _req(_randn(gen, 2, 4, 3))))


def test_gradcheck_euler_and_quaternions(gen):
    assert torch.autograd.gradcheck(euler_xyz_to_matrix, (_req(_randn(gen, 3, 3)),))
    assert torch.autograd.gradcheck(quaternion_to_matrix, (_req(_randn(gen, 3, 4)),))
    R = torch.from_numpy(Rotation.random(3, random_state=2).as_matrix())
    assert torch.autograd.gradcheck(matrix_to_quaternion, (_req(R),))


def test_numpy_conversions_are_the_torch_ones(gen):
    """quaternion_to_matrix_np / matrix_to_quaternion_np: the torch functions in float64, any leading
    shape, wxyz (scipy is xyzw); the sim's quat_to_mat is the same function."""
    from g4g_torch.sim.controller import quat_to_mat
    from g4g_torch.util.se3 import matrix_to_quaternion_np, quaternion_to_matrix_np

    q = _unit_quaternions(gen, 12)
    R = quaternion_to_matrix_np(q.numpy().reshape(3, 4, 4))
    assert R.shape == (3, 4, 3, 3) and R.dtype == np.float64
    np.testing.assert_array_equal(R.reshape(12, 3, 3), quaternion_to_matrix(q).numpy())
    ref = Rotation.from_quat(q[:, [1, 2, 3, 0]].numpy()).as_matrix()
    np.testing.assert_allclose(R.reshape(12, 3, 3), ref, atol=1e-14)
    np.testing.assert_array_equal(quat_to_mat(q.numpy()), R.reshape(12, 3, 3))
    back = matrix_to_quaternion_np(R)
    assert back.shape == (3, 4, 4) and np.all(back[..., 0] >= 0)
    np.testing.assert_allclose(np.abs(np.sum(back.reshape(12, 4) * q.numpy(), axis=-1)), 1.0, atol=1e-13)
    with pytest.raises(ValueError, match="wxyz"):
        quaternion_to_matrix_np(np.zeros((2, 3)))
