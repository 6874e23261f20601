"""Tests for g4g_torch.game.energies (CPU, float64 unless stated)."""
import math

import pytest
import torch
from torch.autograd import gradcheck

from g4g_torch.game import energies as E
from g4g_torch.util.se3 import se3_exp, transform_points

DT = torch.float64


def _randn(gen, *shape, scale=1.0):
    return scale * torch.randn(*shape, generator=gen, dtype=DT)


def _rand(gen, *shape, low=0.0, high=1.0):
    return low + (high - low) * torch.rand(*shape, generator=gen, dtype=DT)


def _req(*xs):
    return tuple(x.detach().clone().requires_grad_(True) for x in xs)


def _t(values):
    return torch.tensor(values, dtype=DT)


@pytest.fixture
def scene(gen):
    """Random robot geometry and object points, B=4, K=3, L=2, N=6."""
    return dict(
        centres=_randn(gen, 4, 3, 3, scale=0.1),
        sphere_radii=_rand(gen, 3, low=0.01, high=0.05),
        foci=_randn(gen, 4, 2, 2, 3, scale=0.1),
        ellipsoid_radii=_rand(gen, 2, low=0.01, high=0.05),
        points=_randn(gen, 4, 6, 3, scale=0.1),
    )


def _geometry(s):
    return s["centres"], s["sphere_radii"], s["foci"], s["ellipsoid_radii"], s["points"]


def _ellipsoid_x(c=0.3, b=0.4):
    """Ellipsoid with foci (+-c, 0, 0) and semi-minor axis b, B=1, L=1 (A = 0.5)."""
    return _t([[[[-c, 0.0, 0.0], [c, 0.0, 0.0]]]]), _t([b])


# ------------------------------------------------------------------ known values


def test_psi_sphere_hand_case():
    centres = _t([[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]])
    radii = _t([0.5, 0.25])
    points = _t([[[3.0, 4.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.2]]])
    expected = _t(
        [[[4.5, 0.5, -0.3], [math.sqrt(14) - 0.25, math.sqrt(2) - 0.25, math.sqrt(2 + 0.64) - 0.25]]]
    )
    out = E.psi_sphere(centres, radii, points)
    assert out.shape == (1, 2, 3)
    torch.testing.assert_close(out, expected, atol=1e-14, rtol=0)
    torch.testing.assert_close(E.psi_sphere(centres, radii[None], points[0]), expected)  # (B,K), (N,3)


def test_ellipsoid_semi_major_hand_case():
    foci, b = _ellipsoid_x()
    torch.testing.assert_close(E.ellipsoid_semi_major(foci, b), _t([[0.5]]))


def test_psi_ellipsoid_axes_centre_and_outside():
    foci, b = _ellipsoid_x()  # c = 0.3, b = 0.4, A = 0.5
    points = _t([[[0.5, 0.0, 0.0], [0.0, 0.4, 0.0], [0.0, 0.0, -0.4], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]])
    expected = _t([[[0.0, 0.0, 0.0, -2 * 0.5 + 2 * 0.3, 1.3 + 0.7 - 1.0]]])
    torch.testing.assert_close(E.psi_ellipsoid(foci, b, points), expected, atol=1e-14, rtol=0)


def test_psi_ellipsoid_surface_of_posed_ellipsoid(gen):
    """Surface samples of an ellipsoid moved by a random rigid transform give psi ~ 0."""
    c, b = 0.3, 0.1
    a = math.sqrt(b * b + c * c)
    u, v = _rand(gen, 50, high=math.pi), _rand(gen, 50, high=2 * math.pi)
    ring = b * torch.sin(u)
    local = torch.stack([a * torch.cos(u), ring * torch.cos(v), ring * torch.sin(v)], -1)
    T = se3_exp(_randn(gen, 1, 6))
    surface = transform_points(T, local)
    foci = transform_points(T, _t([[-c, 0.0, 0.0], [c, 0.0, 0.0]]))[:, None]  # (1, 1, 2, 3)
    out = E.psi_ellipsoid(foci, _t([b]), surface)
    torch.testing.assert_close(out, torch.zeros(1, 1, 50, dtype=DT), atol=1e-10, rtol=0)
    inner = transform_points(T, 0.9 * local)
    outer = transform_points(T, 1.1 * local)
    assert (E.psi_ellipsoid(foci, _t([b]), inner) < 0).all()
    assert (E.psi_ellipsoid(foci, _t([b]), outer) > 0).all()


def test_psi_layout_spheres_then_ellipsoids(scene):
    out = E.psi(*_geometry(scene))
    sph = E.psi_sphere(scene["centres"], scene["sphere_radii"], scene["points"])
    ell = E.psi_ellipsoid(scene["foci"], scene["ellipsoid_radii"], scene["points"])
    assert out.shape == (4, 3 * 6 + 2 * 6)
    torch.testing.assert_close(out[:, :18].reshape(4, 3, 6), sph)
    torch.testing.assert_close(out[:, 18:].reshape(4, 2, 6), ell)


def test_psi_and_phi_without_spheres_or_ellipsoids(scene):
    c, r, f, b, p = _geometry(scene)
    no_spheres = E.psi(c[:, :0], r[:0], f, b, p)
    torch.testing.assert_close(no_spheres, E.psi_ellipsoid(f, b, p).flatten(1))
    torch.testing.assert_close(E.psi(None, None, f, b, p), no_spheres)
    no_ellipsoids = E.psi(c, r, f[:, :0], b[:0], p)
    torch.testing.assert_close(no_ellipsoids, E.psi_sphere(c, r, p).flatten(1))
    torch.testing.assert_close(E.phi(c, r, None, None, p), E.psi_sphere(c, r, p).flatten(1).amin(-1))
    nothing = E.phi(None, None, None, None, p)
    torch.testing.assert_close(nothing, torch.full((4,), E.NO_PAIRS_VALUE, dtype=DT))


def test_phi_sign_inside_and_outside():
    centres = _t([[[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]]])
    radii = _t([0.5])
    foci, b = _ellipsoid_x()
    foci = (foci + _t([5.0, 0.0, 0.0])).expand(2, 1, 2, 3)  # far away link
    points = _t([[[0.2, 0.0, 0.0], [2.0, 0.0, 0.0]], [[0.6, 0.0, 0.0], [0.0, 0.7, 0.0]]])
    out = E.phi(centres, radii, foci, b, points)
    torch.testing.assert_close(out, _t([-0.3, 0.1]))
    # now a point inside the link ellipsoid only
    points_link = _t([[[5.0, 0.1, 0.0], [0.0, 3.0, 0.0]]]).expand(2, 2, 3)
    out_link = E.phi(centres, radii, foci, b, points_link)
    assert (out_link < 0).all()
    torch.testing.assert_close(out_link, E.psi_ellipsoid(foci, b, points_link)[:, 0, 0])


def test_penetration_hand_case():
    centres = _t([[[0.0, 0.0, 0.0]]])
    points = _t([[[0.2, 0.0, 0.0], [0.0, 0.4, 0.0], [2.0, 0.0, 0.0]]])
    foci, b = _ellipsoid_x()  # A = 0.5
    psi_ell = E.psi_ellipsoid(foci, b, points)[0, 0]
    expected_pen = 0.3 + 0.1 + torch.relu(-psi_ell).sum()
    torch.testing.assert_close(E.penetration(centres, _t([0.5]), foci, b, points), expected_pen[None])
    torch.testing.assert_close(E.penetration(centres, _t([0.5]), None, None, points), _t([0.4]))
    torch.testing.assert_close(E.penetration_depth(centres, _t([0.5]), None, None, points), _t([0.3]))
    free = _t([[[3.0, 0.0, 0.0]]])
    assert E.penetration(centres, _t([0.5]), foci, b, free).item() == 0.0
    assert E.penetration_depth(centres, _t([0.5]), foci, b, free).item() == 0.0


def test_phi_self_pairs_hand_case():
    centres = _t([[[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    radii = _t([0.1, 0.2, 0.1])
    foci, b = _ellipsoid_x()  # A = 0.5
    sphere_pairs = torch.tensor([[0, 1], [1, 2]])
    ell_pairs = torch.tensor([[0, 2]])  # (ellipsoid 0, sphere 2)
    out = E.phi_self_pairs(centres, radii, foci, b, sphere_pairs, ell_pairs)
    expected = _t([[0.5 - 0.3, math.sqrt(1.25) - 0.3, 2 * math.sqrt(0.09 + 1.0) - 1.0 - 0.2]])
    torch.testing.assert_close(out, expected, atol=1e-14, rtol=0)
    torch.testing.assert_close(E.phi_self(centres, radii, foci, b, sphere_pairs, ell_pairs), _t([0.2]))
    only_spheres = E.phi_self_pairs(centres, radii, None, None, sphere_pairs, None)
    torch.testing.assert_close(only_spheres, expected[:, :2])


def test_phi_self_no_pairs(scene):
    c, r, f, b, _ = _geometry(scene)
    empty = torch.zeros(0, 2, dtype=torch.long)
    assert E.phi_self_pairs(c, r, f, b, empty, empty).shape == (4, 0)
    out = E.phi_self(c, r, f, b, empty, None)
    torch.testing.assert_close(out, torch.full((4,), E.NO_PAIRS_VALUE, dtype=DT))
    c_req = c.clone().requires_grad_(True)
    E.phi_self(c_req, r, f, b, None, None).sum().backward()
    assert torch.equal(c_req.grad, torch.zeros_like(c))


def test_phi_self_ellipsoid_sphere_is_conservative(gen):
    """phi_self >= 0 implies no point of the sphere is inside the ellipsoid."""
    foci, b = _ellipsoid_x(c=0.3, b=0.2)
    dirs = _randn(gen, 400, 3)
    dirs = dirs / dirs.norm(dim=-1, keepdim=True)
    n_free = n_flagged = 0
    for _ in range(40):
        centre = _randn(gen, 1, 1, 3, scale=0.4)
        radius = _rand(gen, 1, low=0.05, high=0.3)
        value = E.phi_self_pairs(centre, radius, foci, b, None, torch.tensor([[0, 0]]))
        sphere_pts = centre + radius * dirs[None]
        if value.item() >= 0:
            n_free += 1
            assert (E.psi_ellipsoid(foci, b, sphere_pts) >= -1e-12).all()
        else:
            n_flagged += 1
    assert n_free > 5 and n_flagged > 5


def test_J_hand_case():
    contacts = _t([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]])
    radii = _t([0.1, 0.1])
    points = _t([[[0.0, 0.0, 0.05], [2.0, 0.0, 0.0], [1.0, 0.0, 0.5]]])
    torch.testing.assert_close(E.J_k(contacts, radii, points), _t([[0.0, 0.4]]))
    contacts = contacts.clone().requires_grad_(True)
    value = E.J(contacts, radii, points)
    torch.testing.assert_close(value, _t([0.5 * 0.4**2]))
    value.sum().backward()  # dJ/dp'_1 = J_1 * unit(p'_1 - p_nearest) = 0.4 * (0, 0, -1)
    torch.testing.assert_close(contacts.grad, _t([[[0.0, 0.0, 0.0], [0.0, 0.0, -0.4]]]))


def test_J_zero_when_all_contacts_within_radius(gen):
    points = _randn(gen, 3, 20, 3)
    idx = torch.tensor([0, 7, 13])
    contacts = points[:, idx] + _randn(gen, 3, 3, 3, scale=1e-3)
    assert torch.equal(E.J(contacts, _t([0.01, 0.01, 0.01]), points), torch.zeros(3, dtype=DT))
    assert (E.J(contacts, _t([1e-5, 1e-5, 1e-5]), points) > 0).all()


@pytest.mark.parametrize("radius", [0.0, 0.01])
def test_gradients_finite_at_zero_distance(radius):
    points = _t([[[0.1, 0.2, 0.3], [1.0, 0.0, 0.0]]])
    contacts = points[:, :1].clone().requires_grad_(True)  # exactly on an object point
    E.J(contacts, _t([radius]), points).sum().backward()
    assert torch.isfinite(contacts.grad).all()
    centres = points[:, :1].clone().requires_grad_(True)
    pts = points.clone().requires_grad_(True)
    r = _t([radius])
    (E.psi_sphere(centres, r, pts).sum() + E.phi(centres, r, None, None, pts)).backward()
    assert torch.isfinite(centres.grad).all() and torch.isfinite(pts.grad).all()
    foci = torch.stack([points[:, :1], points[:, :1]], 2).clone().requires_grad_(True)  # coincident foci
    E.psi_ellipsoid(foci, _t([0.05]), pts).sum().backward()
    assert torch.isfinite(foci.grad).all()


def test_squash_bounds_and_inverse(gen):
    lower, upper = _t([-0.3, 0.0, 1.0]), _t([0.7, 2.0, 1.5])
    huge = _t([[1e4, -1e4, 40.0], [-40.0, 1e300, -1e300]])
    x = E.s_R(huge, lower, upper)
    assert torch.isfinite(x).all() and (x >= lower).all() and (x <= upper).all()
    omega = _randn(gen, 8, 3, scale=3.0)
    x = E.s_R(omega, lower, upper)
    assert (x > lower).all() and (x < upper).all()
    torch.testing.assert_close(E.s_R_inv(x, lower, upper), omega, atol=1e-9, rtol=0)
    torch.testing.assert_close(E.s_R(torch.zeros(1, 3, dtype=DT), lower, upper), ((lower + upper) / 2)[None])
    outside = E.s_R_inv(_t([[-1.0, 5.0, 1.0]]), lower, upper)
    assert torch.isfinite(outside).all()
    torch.testing.assert_close(outside, _t([[-1.0, 1.0, -1.0]]) * math.log((1 - 1e-6) / 1e-6))


def test_s_O_bounds_and_inverse(gen):
    eps = _t([0.1, 0.1, 0.1, 0.01, 0.02, 0.03])
    omega = _randn(gen, 5, 6, scale=3.0)
    delta = E.s_O(omega, eps)
    assert (delta.abs() < eps).all()
    torch.testing.assert_close(E.s_O(torch.zeros(1, 6, dtype=DT), eps), torch.zeros(1, 6, dtype=DT))
    torch.testing.assert_close(delta, 2 * eps * torch.sigmoid(omega) - eps)
    torch.testing.assert_close(E.s_O_inv(delta, eps), omega, atol=1e-9, rtol=0)
    sat = E.s_O(_t([[1e4] * 3 + [-1e4] * 3]), eps)
    assert (sat.abs() <= eps).all()


def test_float32_and_list_radii(scene):
    c, r, f, b, p = (x.float() for x in _geometry(scene))
    out = E.phi(c, r.tolist(), f, b.tolist(), p)
    assert out.dtype == torch.float32
    torch.testing.assert_close(out.double(), E.phi(*_geometry(scene)), atol=1e-6, rtol=0)
    assert E.J(c, r, p).dtype == torch.float32
    assert E.s_R(c[:, 0], [0.0] * 3, [1.0] * 3).dtype == torch.float32


# ------------------------------------------------------------------ batch == loop


def _loop(fn, batched, shared, **kwargs):
    """Concatenate fn over B=1 slices; ``batched`` are sliced, ``shared`` appended as is."""
    batch = batched[0].shape[0]
    outs = []
    for i in range(batch):
        sliced = [a[i : i + 1] if a is not None else None for a in batched]
        outs.append(fn(*sliced, *shared, **kwargs))
    return torch.cat(outs)


def test_batch_equals_loop(scene, gen):
    c, r, f, b, p = _geometry(scene)
    sphere_pairs = torch.tensor([[0, 1], [0, 2], [1, 2]])
    ell_pairs = torch.tensor([[0, 2], [1, 0]])
    lo, hi, eps = _t([-1.0, 0.0, 2.0]), _t([1.0, 0.5, 3.0]), _t([0.1] * 6)
    cases = [
        (lambda c_, p_: E.psi_sphere(c_, r, p_), (c, p)),
        (lambda f_, p_: E.psi_ellipsoid(f_, b, p_), (f, p)),
        (lambda f_: E.ellipsoid_semi_major(f_, b), (f,)),
        (lambda c_, f_, p_: E.psi(c_, r, f_, b, p_), (c, f, p)),
        (lambda c_, f_, p_: E.phi(c_, r, f_, b, p_), (c, f, p)),
        (lambda c_, f_, p_: E.penetration(c_, r, f_, b, p_), (c, f, p)),
        (lambda c_, f_, p_: E.penetration_depth(c_, r, f_, b, p_), (c, f, p)),
        (lambda c_, f_: E.phi_self_pairs(c_, r, f_, b, sphere_pairs, ell_pairs), (c, f)),
        (lambda c_, f_: E.phi_self(c_, r, f_, b, sphere_pairs, ell_pairs), (c, f)),
        (lambda c_, p_: E.J_k(c_, r, p_), (c, p)),
        (lambda c_, p_: E.J(c_, r, p_), (c, p)),
        (lambda w: E.s_R(w, lo, hi), (_randn(gen, 4, 3),)),
        (lambda x: E.s_R_inv(x, lo, hi), (_rand(gen, 4, 3, low=0.1, high=0.4),)),
        (lambda w: E.s_O(w, eps), (_randn(gen, 4, 6),)),
        (lambda x: E.s_O_inv(x, eps), (_rand(gen, 4, 6, low=-0.05, high=0.05),)),
    ]
    for k, (fn, batched) in enumerate(cases):
        torch.testing.assert_close(fn(*batched), _loop(fn, batched, ()), atol=1e-12, rtol=0, msg=f"case {k}")


def test_batched_radii(scene):
    """(B, K) radii equal a loop over samples with (K,) radii."""
    c, _, f, _, p = _geometry(scene)
    r = torch.linspace(0.01, 0.1, 12, dtype=DT).reshape(4, 3)
    b = torch.linspace(0.01, 0.05, 8, dtype=DT).reshape(4, 2)
    full = E.psi(c, r, f, b, p)
    loop = torch.cat([E.psi(c[i : i + 1], r[i], f[i : i + 1], b[i], p[i : i + 1]) for i in range(4)])
    torch.testing.assert_close(full, loop, atol=1e-12, rtol=0)


# ---------------------------------------------------------------------- gradients


def test_gradcheck_psi_terms(scene):
    c, r, f, b, p = _geometry(scene)
    assert gradcheck(E.psi_sphere, _req(c, r, p))
    assert gradcheck(E.psi_ellipsoid, _req(f, b, p))
    assert gradcheck(E.ellipsoid_semi_major, _req(f, b))
    assert gradcheck(E.psi, _req(c, r, f, b, p))


def test_gradcheck_phi(scene):
    c, r, f, b, p = _geometry(scene)
    values = E.psi(c, r, f, b, p).sort(-1).values
    assert (values[:, 1] - values[:, 0] > 1e-4).all()  # generic: no ties at the min
    assert gradcheck(E.phi, _req(c, r, f, b, p))


def test_gradcheck_penetration(gen):
    c = _randn(gen, 2, 3, 3, scale=0.1)
    r = _t([0.08, 0.1, 0.12])
    f = _randn(gen, 2, 1, 2, 3, scale=0.1)
    b = _t([0.05])
    p = _randn(gen, 2, 6, 3, scale=0.1)
    psi_abs = E.psi(c, r, f, b, p).abs()
    assert (psi_abs > 1e-4).all() and (E.psi(c, r, f, b, p) < 0).any()
    assert gradcheck(E.penetration, _req(c, r, f, b, p))
    assert gradcheck(E.penetration_depth, _req(c, r, f, b, p))


def test_gradcheck_phi_self(scene):
    c, r, f, b, _ = _geometry(scene)
    sphere_pairs = torch.tensor([[0, 1], [0, 2], [1, 2]])
    ell_pairs = torch.tensor([[0, 2], [1, 0], [1, 1]])
    assert gradcheck(lambda *a: E.phi_self_pairs(*a, sphere_pairs, ell_pairs), _req(c, r, f, b))
    assert gradcheck(lambda *a: E.phi_self(*a, sphere_pairs, ell_pairs), _req(c, r, f, b))


def test_gradcheck_J(scene):
    c, _, _, _, p = _geometry(scene)
    r = _t([0.01, 0.05, 0.08])
    jk = E.J_k(c, r, p)
    assert (jk > 1e-4).any() and ((jk == 0) | (jk > 1e-4)).all()  # active and inactive, away from kinks
    assert gradcheck(E.J_k, _req(c, r, p))
    assert gradcheck(E.J, _req(c, r, p))


def test_gradcheck_squashes(gen):
    lo, hi, eps = _t([-1.0, 0.0, 2.0]), _t([1.0, 0.5, 3.0]), _t([0.1, 0.2, 0.3, 0.01, 0.02, 0.03])
    assert gradcheck(E.s_R, _req(_randn(gen, 4, 3), lo, hi))
    assert gradcheck(E.s_O, _req(_randn(gen, 4, 6), eps))
    assert gradcheck(E.s_R_inv, _req(_rand(gen, 4, 3, low=0.1, high=0.4), lo, hi))
    assert gradcheck(E.s_O_inv, _req(_rand(gen, 4, 6, low=-0.009, high=0.009), eps))


def test_safe_norm_small_and_zero():
    x = _t([[3e-9, 4e-9, 0.0], [3.0, 4.0, 0.0]])
    torch.testing.assert_close(E.safe_norm(x), _t([5e-9, 5.0]), atol=0, rtol=1e-14)
    zero = torch.zeros(2, 3, dtype=DT, requires_grad=True)
    out = E.safe_norm(zero)
    assert (out < 1e-100).all()
    out.sum().backward()
    assert torch.equal(zero.grad, torch.zeros_like(zero))


def test_phi_self_selected_equals_dense(gen):
    """The sparse self-collision terms: the picked entries hold the dense values, and the
    penalty over them has the dense penalty's gradient (float64 gradcheck of the pair form)."""
    B, K, L = 3, 5, 3
    centres = _randn(gen, B, K, 3, scale=0.04)
    radii = _rand(gen, K, low=0.01, high=0.03)
    foci = _randn(gen, B, L, 2, 3, scale=0.04)
    b = _rand(gen, L, low=0.005, high=0.02)
    sp = torch.tensor([[i, j] for i in range(K) for j in range(i + 1, K)])
    ep = torch.tensor([[l, k] for l in range(L) for k in range(K)])
    dense = E.phi_self_pairs(centres, radii, foci, b, sp, ep)
    torch.testing.assert_close(E._phi_self_screen(centres, radii, foci, b, sp, ep), dense, atol=1e-13, rtol=0)
    rows, cols, vals = E.phi_self_selected(centres, radii, foci, b, sp, ep)
    assert 0 < rows.numel() < dense.numel()
    assert torch.equal(torch.sort(rows * dense.shape[1] + cols).values,
                       torch.nonzero((dense < 0).flatten()).flatten())
    torch.testing.assert_close(vals, dense[rows, cols], atol=1e-15, rtol=0)
    c1, f1, c2, f2 = _req(centres, foci, centres, foci)
    torch.relu(-E.phi_self_pairs(c1, radii, f1, b, sp, ep)).square().sum().backward()
    torch.relu(-E.phi_self_selected(c2, radii, f2, b, sp, ep)[2]).square().sum().backward()
    torch.testing.assert_close(c1.grad, c2.grad, atol=1e-14, rtol=0)
    torch.testing.assert_close(f1.grad, f2.grad, atol=1e-14, rtol=0)
    assert float(c1.grad.abs().max()) > 0
    both = torch.tensor([0, 1, 2, 0]), torch.tensor([0, sp.shape[0] + 2, 3, sp.shape[0]])
    assert gradcheck(lambda c, f: E._self_at(c, radii, f, b, sp, ep, *both), _req(centres, foci))
    # per-sample radii (B, K), and no pairs at all
    rb = radii.expand(B, K)
    torch.testing.assert_close(E._self_at(centres, rb, foci, b, sp, ep, *both), dense[both])
    r0, c0, v0 = E.phi_self_selected(centres, radii, foci, b, None, None)
    assert r0.numel() == c0.numel() == v0.numel() == 0


@pytest.mark.parametrize("per_sample_radii", [False, True])
def test_psi_pairs_equal_the_dense_psi(scene, gen, per_sample_radii):
    """The per-pair form (spheres and links through one formula) holds psi's values, has the
    dense penalty's gradient, and passes a float64 gradcheck; so does the axis-push form."""
    c, r, f, b, pts = _geometry(scene)
    if per_sample_radii:
        r, b = r.expand(4, -1).clone(), b.expand(4, -1).clone()
    dense = E.psi(c, r, f, b, pts)
    B, P = dense.shape
    rows = torch.randint(0, B, (40,), generator=gen)
    cols = torch.randint(0, P, (40,), generator=gen)
    torch.testing.assert_close(E.psi_pairs(c, r, f, b, pts, rows, cols), dense[rows, cols], atol=1e-13, rtol=0)
    c1, f1, c2, f2 = _req(c, f, c, f)
    allp = torch.arange(B).repeat_interleave(P), torch.arange(P).repeat(B)
    (E.psi(c1, r, f1, b, pts) ** 2).sum().backward()
    (E.psi_pairs(c2, r, f2, b, pts, *allp) ** 2).sum().backward()
    torch.testing.assert_close(c1.grad, c2.grad, atol=1e-12, rtol=0)
    torch.testing.assert_close(f1.grad, f2.grad, atol=1e-12, rtol=0)
    assert gradcheck(lambda c_, f_, p_: E.psi_pairs(c_, r, f_, b, p_, rows, cols), _req(c, f, pts))


def test_psi_below_equals_the_psi_test_without_square_roots():
    g = torch.Generator().manual_seed(11)
    B, K, L, N = 4, 3, 5, 400
    c = 0.03 * torch.randn(B, K, 3, generator=g, dtype=torch.float64)
    r = 0.005 + 0.01 * torch.rand(K, generator=g, dtype=torch.float64)
    f = 0.03 * torch.randn(B, L, 2, 3, generator=g, dtype=torch.float64)
    f[0, 0, 1] = f[0, 0, 0]  # a link of zero length is a sphere
    er = 0.003 + 0.01 * torch.rand(L, generator=g, dtype=torch.float64)
    p = 0.04 * torch.randn(B, N, 3, generator=g, dtype=torch.float64)
    v = E.psi(c, r, f, er, p)
    for t in (0.003, 0.0, -0.002, -0.05):
        m = E.psi_below(c, r, f, er, p, t)
        assert m.dtype == torch.bool and m.shape == v.shape
        assert torch.equal(m, v < t), t
    per_pair = 0.01 * torch.rand(B, (K + L) * N, generator=g, dtype=torch.float64) - 0.005
    assert torch.equal(E.psi_below(c, r, f, er, p, per_pair), v < per_pair)
    assert torch.equal(E.psi_below(c, r, f, er, p, per_pair[0]), v < per_pair[0])
    # a pair exactly at the threshold is kept (the mask errs towards True only)
    assert E.psi_below(c, r, f, er, p, v[:, :1].clone())[:, 0].all()
    assert torch.equal(E.psi_below(None, r, f, er, p, 0.001), E.psi(None, r, f, er, p) < 0.001)
    assert torch.equal(E.psi_below(c, r, None, er, p, 0.001), E.psi(c, r, None, er, p) < 0.001)


def test_psi_below_in_float32_keeps_every_pair_below_the_threshold():
    """Float32 inputs: points 0.3 um inside the threshold of spheres 0.2 m from the origin (where
    the square-free forms in float32 drop thousands of them) are all kept, and only pairs within
    the slack of the threshold are added. Links (one focus at each sphere's centre) see the same
    points at other clearances, and the same superset test."""
    g = torch.Generator().manual_seed(12)
    B, K, N = 4, 3, 3000
    c = 0.2 + 0.05 * torch.randn(B, K, 3, generator=g, dtype=torch.float64)
    r = 0.005 + 0.01 * torch.rand(K, generator=g, dtype=torch.float64)
    f = torch.stack([c, c + 0.02 * torch.randn(B, K, 3, generator=g, dtype=torch.float64)], 2)  # links
    d = torch.randn(B, N, 3, generator=g, dtype=torch.float64)
    d = d / d.norm(dim=-1, keepdim=True)
    k = torch.randint(0, K, (N,), generator=g)
    for t in (0.003, 0.0):
        # p = c + (r + t - 3e-7) d: 0.3 um inside each sphere's threshold
        p = (c[:, k] + d * (r[k] + t - 3e-7)[None, :, None]).float()
        c32, r32, f32 = c.float(), r.float(), f.float()
        exact = E.psi(c32.double(), r32.double(), f32.double(), r32.double(), p.double())
        m = E.psi_below(c32, r32, f32, r32, p, t)
        assert m.shape == exact.shape and (exact < t).sum() >= B * N
        assert not ((exact < t) & ~m).any(), t
        assert not (m & (exact >= t + 1e-8)).any(), t
