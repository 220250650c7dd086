"""Matrix Fisher and rotation Laplace densities against independent references: scipy's
adaptive quadrature of the Bessel formula of the Fisher normaliser, brute-force Euler-angle
integration of the Laplace normaliser, and sums over the SO(3) HEALPix grid (Haar measure)."""

import math

import numpy as np
import pytest
import torch
from scipy import integrate, special
from scipy.spatial.transform import Rotation

from equipose import so3


def fisher_log_c_reference(s):
    """log c(S) by the 1-D formula of Mohlin et al. (eq. 12, after Lee 2018), scipy.quad, exp-scaled."""
    s1, s2, s3 = s

    def f(u):
        a, b = (s1 - s2) * (1 - u) / 2, (s1 + s2) * (1 + u) / 2
        return 0.5 * special.i0e(a) * special.i0e(b) * np.exp(s3 * u - s1 - s2 - s3 + abs(a) + abs(b))

    value, _ = integrate.quad(f, -1, 1, limit=500, epsabs=0, epsrel=1e-12)
    return math.log(value) + s1 + s2 + s3


def laplace_log_f_reference(s):
    """log F(S) by scipy.tplquad over Y-X-Y Euler angles of Q = diag-frame rotation (Haar sin β / 8π²)."""
    s = np.asarray(s, dtype=np.float64)

    def f(g, b, a):
        q = Rotation.from_euler("YXY", [a, b, g]).as_matrix()
        t = max(s.sum() - s @ np.diag(q), 1e-300)
        return math.exp(-math.sqrt(t)) / math.sqrt(t) * math.sin(b) / (8 * math.pi**2)

    value, _ = integrate.tplquad(f, 0, 2 * math.pi, 0, math.pi, 0, 2 * math.pi, epsabs=1e-9, epsrel=1e-7)
    return math.log(value)


@pytest.mark.parametrize("s", [(0.0, 0.0, 0.0), (1.0, 0.5, 0.2), (5.0, 3.0, -1.0), (30.0, 20.0, 10.0),
                               (100.0, 100.0, 100.0), (300.0, 200.0, -50.0), (3000.0, 2000.0, 1000.0)])
def test_fisher_normaliser_matches_the_bessel_formula(s):
    got = float(so3.matrix_fisher_log_normalizer(torch.tensor(s, dtype=torch.float64)))
    tol = 1e-9 if max(s) <= 300 else 1e-6
    assert abs(got - fisher_log_c_reference(s)) < tol


@pytest.mark.slow  # scipy.tplquad: 1–3 minutes per case
@pytest.mark.parametrize("s", [(1.0, 0.5, 0.2), (4.0, 2.0, -1.0)])
def test_laplace_normaliser_matches_euler_angle_quadrature(s):
    got = float(so3.rotation_laplace_log_normalizer(torch.tensor(s, dtype=torch.float64)))
    assert abs(got - laplace_log_f_reference(s)) < 1e-9


def _grid_integral(log_density, level):
    """∫ p over SO(3) with IPDF's measure (volume π²): the mean over the equal-volume HEALPix grid × π²."""
    grid = so3.so3_healpix_grid(level, dtype=torch.float64)
    return float(torch.logsumexp(log_density(grid), dim=-1).exp() / grid.shape[0] * math.pi**2)


def _around_mode_integral(log_density, mode, n_theta=160, n_dirs=3000):
    """The same integral in exponential coordinates about the mode, R = M exp(θ n̂): Haar weight
    (1 − cos θ)/π dθ · dn/4π, Gauss-Legendre in θ and a Fibonacci sphere in n; the density is
    evaluated at the rotations themselves (its trace formula, SVD and normaliser all used)."""
    x, w = np.polynomial.legendre.leggauss(n_theta)
    theta, w = (x + 1) * math.pi / 2, w * math.pi / 2
    k = np.arange(n_dirs) + 0.5
    z = 1 - 2 * k / n_dirs
    phi = math.pi * (1 + 5**0.5) * k
    n = np.stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z], -1)
    rotvec = torch.as_tensor((theta[:, None, None] * n[None]).reshape(-1, 3))
    rots = mode @ so3.rotvec_to_matrix(rotvec)
    p = log_density(rots).exp().reshape(n_theta, n_dirs).mean(1)  # mean over directions
    return float((p * torch.as_tensor((1 - np.cos(theta)) / math.pi * w)).sum() * math.pi**2)


@pytest.mark.parametrize("kind", ["fisher", "laplace"])
@pytest.mark.parametrize("scale", [0.0, 0.5, 8.0, 40.0, 400.0])
def test_densities_integrate_to_one(kind, scale):
    g = torch.Generator().manual_seed(3)
    r = so3.random_rotations(dtype=torch.float64, generator=g)
    a = (r @ torch.diag(torch.tensor([1.0, 0.7, 0.4], dtype=torch.float64)) * scale)[None]
    if kind == "laplace" and scale == 0.0:
        a = a + 1e-3 * torch.eye(3, dtype=torch.float64)  # S = 0 is not a Laplace density
    fn = so3.matrix_fisher_log_density if kind == "fisher" else so3.rotation_laplace_log_density
    density = lambda rots: fn(a, rots[None])[0]  # noqa: E731
    assert abs(_around_mode_integral(density, so3.matrix_mode(a)[0]) - 1) < 1e-4
    # on the HEALPix grid, where its 3.75° (level 4) resolves the density: the Laplace density's
    # integrable 1/√t peak at the mode is not resolved by any grid once concentrated
    if scale <= 40 and not (kind == "laplace" and scale > 8):
        assert abs(_grid_integral(density, 4) - 1) < 1e-3


def test_flat_fisher_is_the_uniform_density():
    r = so3.random_rotations(5, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    lp = so3.matrix_fisher_log_density(torch.zeros(5, 3, 3, dtype=torch.float64), r)
    torch.testing.assert_close(lp, torch.full((5,), -2 * math.log(math.pi), dtype=torch.float64))


def test_hand_made_nll_values():
    # Fisher, A = 2·I at R = I: tr(AᵀR) = 6; log p = 6 − log c(2, 2, 2) − log π²
    a = 2 * torch.eye(3, dtype=torch.float64)[None]
    lp = so3.matrix_fisher_log_density(a, torch.eye(3, dtype=torch.float64)[None])
    assert abs(float(lp) - (6 - fisher_log_c_reference((2, 2, 2)) - 2 * math.log(math.pi))) < 1e-9
    # Laplace, A = I at a half turn about z: t = tr(I) − tr(R) = 3 − (−1) = 4: log p = −2 − ½ log 4 − log F − log π²,
    # F by hand: a class function (t = 3 − (1 + 2 cos θ) = 4 sin²(θ/2)) against the angle's density (1 − cos θ)/π
    half = torch.diag(torch.tensor([-1.0, -1.0, 1.0], dtype=torch.float64))[None]
    lp = so3.rotation_laplace_log_density(torch.eye(3, dtype=torch.float64)[None], half)
    f, _ = integrate.quad(lambda th: (1 - math.cos(th)) / math.pi * math.exp(-2 * math.sin(th / 2)) / (2 * math.sin(th / 2)),
                          0, math.pi, epsabs=0, epsrel=1e-12)
    expected = -2 - 0.5 * math.log(4) - math.log(f) - 2 * math.log(math.pi)
    assert abs(float(lp) - expected) < 1e-5


@pytest.mark.parametrize("negative_det", [False, True])
def test_mode_is_the_rotation_the_density_is_built_around(negative_det):
    g = torch.Generator().manual_seed(1)
    r = so3.random_rotations(4, dtype=torch.float64, generator=g)
    s = torch.tensor([5.0, 3.0, 1.0 if not negative_det else -0.5], dtype=torch.float64)
    a = r @ torch.diag(s)
    assert (torch.linalg.det(a) < 0).all() == negative_det
    u, sp, v = so3.proper_svd(a)
    assert torch.allclose(torch.linalg.det(u), torch.ones(4, dtype=torch.float64))
    assert torch.allclose(torch.linalg.det(v), torch.ones(4, dtype=torch.float64))
    torch.testing.assert_close(u @ torch.diag_embed(sp) @ v.transpose(-1, -2), a)
    torch.testing.assert_close(so3.matrix_mode(a), r)
    # and the mode maximises both densities: nothing on a grid scores higher
    grid = so3.so3_healpix_grid(2, dtype=torch.float64)[None].expand(4, -1, -1, -1)
    for fn in (so3.matrix_fisher_log_density, so3.rotation_laplace_log_density):
        at_mode = fn(a, r[:, None])[:, 0]
        assert (fn(a, grid).max(dim=1).values <= at_mode).all()


def test_gradients_reach_every_entry_of_a():
    a = torch.randn(3, 3, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(2)) * 3
    r = so3.random_rotations(3, dtype=torch.float64, generator=torch.Generator().manual_seed(5))
    for fn in (so3.matrix_fisher_log_density, so3.rotation_laplace_log_density):
        assert torch.autograd.gradcheck(lambda x: fn(x, r), (a.clone().requires_grad_(),))
        x = a.clone().requires_grad_()
        fn(x, r).sum().backward()
        assert (x.grad.abs() > 0).all()


def test_bad_shapes_are_named():
    with pytest.raises(ValueError, match="`A` must have shape \\(\\.\\.\\., 3, 3\\)"):
        so3.matrix_mode(torch.zeros(3, 4))
    with pytest.raises(ValueError, match="`rotations` must have shape \\(2, 3, 3\\)"):
        so3.matrix_fisher_log_density(torch.zeros(2, 3, 3), torch.eye(3).expand(3, 3, 3))
    with pytest.raises(ValueError, match="`s` must have shape \\(\\.\\.\\., 3\\)"):
        so3.matrix_fisher_log_normalizer(torch.zeros(2))
