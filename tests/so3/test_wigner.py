import math

import pytest
import torch
from e3nn import o3

from equipose import so3

from .reference import e3nn_flat_wigner, edge_angles


def _angles(n=200):
    a, b, g = o3.rand_angles(n, dtype=torch.float64)
    ea, eb, eg = edge_angles()
    return torch.cat([a, ea]), torch.cat([b, eb]), torch.cat([g, eg])


@pytest.mark.parametrize("lmax", [0, 1, 2, 6, 8])
def test_matches_e3nn_float64(lmax):
    a, b, g = _angles()
    ref = e3nn_flat_wigner(a, b, g, lmax)
    rot = so3.angles_to_matrix(a, b, g)
    assert (so3.flat_wigner(rot, lmax) - ref).abs().max() < 1e-10
    assert (so3.flat_wigner_from_angles(a, b, g, lmax) - ref).abs().max() < 1e-10


def test_float32_within_2e5_of_float64_reference():
    a, b, g = _angles(2000)
    ref = e3nn_flat_wigner(a, b, g, 6)
    rot32 = so3.angles_to_matrix(a, b, g).float()
    ours = so3.flat_wigner(rot32, 6)
    assert ours.dtype == torch.float32
    assert (ours.double() - ref).abs().max() < 2e-5


def test_layout_and_norm():
    rot = so3.random_rotations(50, dtype=torch.float64)
    psi = so3.flat_wigner(rot, 6)
    assert psi.shape == (50, 455) == (50, so3.wigner_dim(6))
    assert torch.allclose(psi.norm(dim=-1) ** 2, torch.full((50,), 455.0, dtype=torch.float64))
    assert torch.allclose(psi[:, 0], torch.ones(50, dtype=torch.float64))
    # degree 1 block is √3 · R (e3nn: D¹(R) = R, components x, y, z)
    assert torch.allclose(psi[:, 1:10].reshape(50, 3, 3), math.sqrt(3) * rot, atol=1e-12)


def test_homomorphism_orthogonality_inverse(device):
    r1 = so3.random_rotations(40, dtype=torch.float64, device=device)
    r2 = so3.random_rotations(40, dtype=torch.float64, device=device)
    d1, d2, d12 = (so3.wigner_blocks(r, 6) for r in (r1, r2, r1 @ r2))
    dinv = so3.wigner_blocks(r1.transpose(-1, -2), 6)
    for l in range(7):
        eye = torch.eye(2 * l + 1, dtype=torch.float64, device=device)
        assert (d12[l] - d1[l] @ d2[l]).abs().max() < 1e-10
        assert (d1[l] @ d1[l].transpose(-1, -2) - eye).abs().max() < 1e-10
        assert (dinv[l] - d1[l].transpose(-1, -2)).abs().max() < 1e-10


def test_spherical_harmonics_equivariance():
    rot = so3.random_rotations(30, dtype=torch.float64)
    x = torch.nn.functional.normalize(torch.randn(30, 3, dtype=torch.float64), dim=-1)
    blocks = so3.wigner_blocks(rot, 6)
    for l in range(7):
        y = o3.spherical_harmonics(l, x, normalize=True)
        y_rot = o3.spherical_harmonics(l, (rot @ x[..., None])[..., 0], normalize=True)
        assert (y_rot - (blocks[l] @ y[..., None])[..., 0]).abs().max() < 1e-10


def test_batch_shapes_and_empty():
    rot = so3.random_rotations((2, 3, 4))
    assert so3.flat_wigner(rot, 3).shape == (2, 3, 4, 84)
    assert so3.flat_wigner(rot[0, 0, 0], 3).shape == (84,)
    assert so3.flat_wigner(torch.empty(0, 3, 3), 2).shape == (0, 35)


def test_split_and_dims():
    assert [so3.wigner_dim(l) for l in range(7)] == [1, 10, 35, 84, 165, 286, 455]
    assert so3.lmax_from_wigner_dim(455) == 6
    psi = so3.flat_wigner(so3.random_rotations(5, dtype=torch.float64), 4)
    blocks = so3.split_wigner(psi, 4)
    assert [b.shape for b in blocks] == [(5, 2 * l + 1, 2 * l + 1) for l in range(5)]
    assert torch.equal(torch.cat([b.flatten(-2) for b in blocks], -1), psi)
    with pytest.raises(ValueError, match="psi"):
        so3.split_wigner(psi, 5)
    with pytest.raises(ValueError, match="psi.*455"):
        so3.lmax_from_wigner_dim(100)


def test_rotation_from_wigner_exact_and_noisy():
    rot = so3.random_rotations(100, dtype=torch.float64)
    psi = so3.flat_wigner(rot, 6)
    assert (so3.rotation_from_wigner(psi) - rot).abs().max() < 1e-12
    noisy = so3.rotation_from_wigner(psi + 0.1 * torch.randn_like(psi))
    assert torch.rad2deg(so3.geodesic_distance(noisy, rot)).max() < 10
    assert torch.allclose(torch.linalg.det(noisy), torch.ones(100, dtype=torch.float64))


def test_differentiable_in_angles():
    a, b, g = (x[:3].clone().requires_grad_() for x in o3.rand_angles(3, dtype=torch.float64))
    assert torch.autograd.gradcheck(lambda *x: so3.flat_wigner_from_angles(*x, 3), (a, b, g))


def test_bad_input():
    rot = so3.random_rotations(2)
    with pytest.raises(ValueError, match="lmax"):
        so3.flat_wigner(rot, -1)
    with pytest.raises(ValueError, match="rotations"):
        so3.flat_wigner(torch.randn(2, 3, 4), 2)
    with pytest.raises(ValueError, match="rotations"):
        so3.flat_wigner(2 * rot, 2)
    bad = rot.clone()
    bad[0, 0, 0] = float("nan")
    with pytest.raises(ValueError, match="non-finite"):
        so3.flat_wigner(bad, 2)
    with pytest.raises(ValueError, match="psi"):
        so3.rotation_from_wigner(torch.zeros(2, 1))


@pytest.mark.parametrize("n", [10, 300, 5000])
@pytest.mark.parametrize("requires_grad", [False, True])
def test_every_code_path_matches_e3nn(n, requires_grad):
    # small batches gather, large ones use blockwise in-place products, several chunks fill
    # one buffer, and a recorded graph takes the out-of-place path
    a, b, g = o3.rand_angles(n, dtype=torch.float64)
    ref = e3nn_flat_wigner(a, b, g, 6)
    a.requires_grad_(requires_grad)
    ours = so3.flat_wigner_from_angles(a, b, g, 6)
    assert ours.requires_grad == requires_grad
    assert (ours.detach() - ref).abs().max() < 1e-10


def test_spherical_harmonics_match_e3nn():
    alpha, beta = so3.s2_healpix_grid(2, dtype=torch.float64)
    beta = torch.cat([beta, torch.tensor([0.0, math.pi], dtype=torch.float64)])
    alpha = torch.cat([alpha, torch.tensor([0.4, -1.0], dtype=torch.float64)])
    ref = o3.spherical_harmonics_alpha_beta(list(range(7)), alpha, beta, normalization="component")
    ours = so3.spherical_harmonics_alpha_beta(alpha, beta, 6)
    assert ours.shape == (len(alpha), 49)
    assert (ours - ref).abs().max() < 1e-12
