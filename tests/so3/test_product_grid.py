"""The factorised flat Wigner matrix of a product grid against flat_wigner_from_angles."""

import math

import pytest
import torch

from equipose import so3


def _dense(factors, lmax):
    """K[m, β, a, c] assembled from the slot-major tables (a scatter, independent of the
    batched path the activation uses)."""
    f = 2 * lmax + 1
    s, p, nb = factors.coeff.shape
    k = torch.zeros(so3.wigner_dim(lmax), nb, s, dtype=factors.coeff.dtype)
    for slot in range(s):
        for j in range(p):
            k[factors.index[slot, j], :, slot] += factors.coeff[slot, j]
    return k.reshape(-1, nb, f, f)


@pytest.mark.parametrize("lmax", [0, 1, 3, 6])
def test_factors_rebuild_the_flat_wigner_matrix_at_arbitrary_angles_float64(lmax):
    gen = torch.Generator().manual_seed(lmax)
    alpha = 2 * math.pi * torch.rand(5, dtype=torch.float64, generator=gen)
    beta = math.pi * torch.rand(4, dtype=torch.float64, generator=gen)
    gamma = 2 * math.pi * torch.rand(3, dtype=torch.float64, generator=gen)
    beta[0] = 0.0  # the poles too
    beta[1] = math.pi
    wigner = so3.flat_wigner_from_angles(alpha[:, None, None], beta[None, :, None], gamma[None, None, :], lmax)
    factors = so3.product_grid_factors(beta, lmax)
    rebuilt = torch.einsum("ia,mjac,kc->ijkm", so3.fourier_modes(alpha, lmax), _dense(factors, lmax), so3.fourier_modes(gamma, lmax))
    assert (rebuilt - wigner).abs().max() <= 1e-12


def test_at_most_four_slots_per_coefficient_and_a_padded_width_of_four_per_degree():
    lmax = 6
    factors = so3.product_grid_factors(torch.linspace(0.1, 3.0, 7, dtype=torch.float64), lmax)
    nonzero = factors.coeff.abs().sum(-1) > 0  # (S, P)
    per_coefficient = torch.bincount(factors.index[nonzero], minlength=so3.wigner_dim(lmax))
    assert int(per_coefficient.max()) == 4 and int(per_coefficient.min()) == 1  # the l = 0 coefficient: one slot
    assert factors.index.shape == ((2 * lmax + 1) ** 2, 4 * lmax)  # |m| = |n| = 1 slots gather l = 1..6, four signs


def test_fourier_modes_are_cosines_then_sines():
    theta = torch.tensor([0.3, 1.7], dtype=torch.float64)
    modes = so3.fourier_modes(theta, 2)
    expected = torch.stack([torch.ones(2, dtype=torch.float64), torch.cos(theta), torch.cos(2 * theta), torch.sin(theta), torch.sin(2 * theta)], 1)
    assert torch.allclose(modes, expected, atol=0, rtol=0)


def test_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="`beta` must have shape"):
        so3.product_grid_factors(torch.zeros(2, 2), 2)
    with pytest.raises(ValueError, match="theta"):
        so3.fourier_modes(torch.zeros(3, dtype=torch.long), 2)
    with pytest.raises(ValueError, match="lmax"):
        so3.product_grid_factors(torch.zeros(3), -1)


@pytest.mark.parametrize("lmax", [0, 2, 6])
def test_the_score_polynomial_is_the_inner_product_with_the_wigner_vector_float64(lmax):
    # ⟨Ψ̂, flat_wigner(α, β, γ)⟩ from Ψ̂'s (2L+1)³ Fourier coefficients, at per-image angles and on a product grid
    gen = torch.Generator().manual_seed(lmax)
    psi = torch.randn(3, so3.wigner_dim(lmax), dtype=torch.float64, generator=gen)
    coeffs = so3.score_coefficients(psi)
    assert coeffs.shape == (3, 2 * lmax + 1, 2 * lmax + 1, 2 * lmax + 1)
    a = 2 * math.pi * torch.rand(3, 40, dtype=torch.float64, generator=gen)
    b = math.pi * torch.rand(3, 40, dtype=torch.float64, generator=gen)
    g = 2 * math.pi * torch.rand(3, 40, dtype=torch.float64, generator=gen)
    b[:, 0], b[:, 1] = 0.0, math.pi  # the poles
    ref = torch.einsum("bm,bnm->bn", psi, so3.flat_wigner_from_angles(a, b, g, lmax))
    assert torch.allclose(so3.score_at_angles(coeffs, a, b, g), ref, atol=1e-11)
    pa, pb, pg = a[0, :7], b[0, :7], g[0, :5]
    grid_ref = torch.einsum("bm,ptm->bpt", psi, so3.flat_wigner_from_angles(pa[:, None], pb[:, None], pg[None, :], lmax))
    assert torch.allclose(so3.score_on_product_grid(coeffs, pa, pb, pg), grid_ref, atol=1e-11)


def test_the_score_polynomial_is_exact_at_the_rotation_of_a_wigner_vector():
    # Ψ = flat_wigner(R): the score at R is ‖Ψ‖² = M, the largest over SO(3)
    rot = so3.random_rotations(4, generator=torch.Generator().manual_seed(3)).double()
    psi = so3.flat_wigner(rot, 4)
    a, b, g = so3.matrix_to_angles(rot)
    score = so3.score_at_angles(so3.score_coefficients(psi), a[:, None], b[:, None], g[:, None])
    assert torch.allclose(score[:, 0], torch.full((4,), float(so3.wigner_dim(4)), dtype=torch.float64), atol=1e-9)


def test_the_score_refuses_a_psi_of_no_degree():
    with pytest.raises(ValueError, match="psi"):
        so3.score_coefficients(torch.zeros(2, 11))  # 1 + 9 + 1: no flat layout
    with pytest.raises(ValueError, match=r"\(B, M\)"):
        so3.score_coefficients(torch.zeros(9))
