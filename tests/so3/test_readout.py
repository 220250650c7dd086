import math

import pytest
import torch

from equipose import so3


def _deg(a, b):
    return torch.rad2deg(so3.geodesic_distance(a, b))


@pytest.fixture(scope="module")
def truth():
    rot = so3.random_rotations(48, generator=torch.Generator().manual_seed(1))
    return rot, so3.flat_wigner(rot, 6)


@pytest.mark.parametrize("level", [2, 3])
def test_flat_returns_nearest_grid_point(truth, level):
    rot, psi = truth
    got, score = so3.readout(psi, 6, "flat", level)
    grid = so3.so3_healpix_grid(level)
    nearest = grid[so3.so3_healpix_nearest(rot, level)]
    # the score of an exact vector peaks at R, so the argmax is the nearest grid point
    assert (_deg(got, nearest) < 1e-3).all()
    assert (_deg(got, rot) <= so3.so3_healpix_resolution_deg(level)).all()
    assert torch.allclose(score, (psi * so3.flat_wigner(got, 6)).sum(-1), rtol=1e-4)


def test_flat_chunking_and_precomputed_grid_agree(truth):
    _, psi = truth
    big, s1 = so3.readout_flat(psi, 2, chunk_size=100000)
    small, s2 = so3.readout_flat(psi, 2, chunk_size=97)
    gw = so3.flat_wigner(so3.so3_healpix_grid(2), 6)
    pre, s3 = so3.readout_flat(psi, 2, grid_wigner=gw, chunk_size=1000)
    explicit, s4 = so3.readout_flat(psi, so3.so3_grid("healpix", level=2))
    assert torch.equal(big, small) and torch.allclose(s1, s2)
    assert torch.allclose(big, pre, atol=1e-6) and torch.allclose(big, explicit, atol=1e-6)


@pytest.mark.parametrize("level", [3, 4])
def test_hierarchical_matches_flat(truth, level):
    rot, psi = truth
    flat, flat_score = so3.readout(psi, 6, "flat", level)
    hier, hier_score = so3.readout(psi, 6, "hierarchical", level, top_k=8, start_level=1)
    assert (_deg(hier, flat) < 1e-3).all()
    assert (_deg(hier, rot) <= so3.so3_healpix_resolution_deg(level)).all()


def test_hierarchical_under_noise_within_bin(truth):
    rot, psi = truth
    noisy = psi + 0.3 * torch.randn(psi.shape, generator=torch.Generator().manual_seed(2))
    flat, _ = so3.readout(noisy, 6, "flat", 4)
    hier, _ = so3.readout(noisy, 6, "hierarchical", 4)
    agree = (_deg(hier, flat) <= so3.so3_healpix_resolution_deg(4)).float().mean()
    assert agree >= 0.95
    assert _deg(hier, rot).median() <= so3.so3_healpix_resolution_deg(4)


def test_hierarchical_level5_exact(truth):
    rot, psi = truth
    got, _ = so3.readout(psi, 6, "hierarchical", 5)
    assert (_deg(got, rot) <= 1.875).all()
    # the result is a point of the level-5 grid
    a, b, g = so3.so3_healpix_angles(5, dtype=torch.float64)
    idx = so3.so3_healpix_nearest(got.double(), 5)
    assert (so3.geodesic_distance(so3.angles_to_matrix(a[idx], b[idx], g[idx]), got.double()) < 1e-5).all()


def test_hierarchical_keeps_several_modes():
    r1, r2 = so3.random_rotations(2, generator=torch.Generator().manual_seed(5))
    psi = (so3.flat_wigner(r1, 6) + so3.flat_wigner(r2, 6))[None]
    got, score = so3.readout(psi, 6, "hierarchical", 4, top_k=8)
    _, flat_score = so3.readout(psi, 6, "flat", 4)
    assert min(_deg(got, r1[None]).item(), _deg(got, r2[None]).item()) <= 3.75
    assert score.item() >= flat_score.item() - 1e-4


def test_refine_reaches_the_maximum(truth):
    rot, psi = truth
    got, score = so3.readout(psi.double(), 6, "refine", 3)
    assert (_deg(got, rot.double()) < 1e-4).all()
    assert torch.allclose(score, torch.full_like(score, 455.0))
    # from a start at the gimbal pose β = 0 (the identity), for a nearby truth
    near = so3.rotvec_to_matrix(torch.tensor([[0.0, 0.3, 0.0], [0.1, 0.0, 0.05]], dtype=torch.float64))
    got, _ = so3.readout_refine(so3.flat_wigner(near, 6), torch.eye(3, dtype=torch.float64).expand(2, 3, 3))
    assert (_deg(got, near) < 1e-4).all()


def test_refine_under_noise_improves_on_the_grid(truth):
    rot, psi = truth
    noisy = psi + 0.05 * torch.randn(psi.shape, generator=torch.Generator().manual_seed(3))
    grid_rot, grid_score = so3.readout(noisy, 6, "hierarchical", 3)
    ref_rot, ref_score = so3.readout(noisy, 6, "refine", 3)
    assert (ref_score >= grid_score - 1e-4).all()
    assert _deg(ref_rot, rot).median() < 0.5 * _deg(grid_rot, rot).median()


def test_readout_float64_and_lmax_variants():
    rot = so3.random_rotations(8, dtype=torch.float64)
    for lmax in (2, 4, 8):
        got, _ = so3.readout(so3.flat_wigner(rot, lmax), lmax, "hierarchical", 3)
        assert got.dtype == torch.float64
        assert (_deg(got, rot) <= 7.5).all()


def test_the_hierarchical_readout_reaches_level_7_within_its_resolution():
    """Level 7 (151 M rotations, 0.47°: no flat grid matrix holds it) coarse to fine: on exact
    Wigner vectors the result lies within the level's resolution of the truth, closer than level
    6 gets."""
    rot = so3.random_rotations(16, dtype=torch.float64)
    psi = so3.flat_wigner(rot, 6)
    got7, _ = so3.readout(psi, 6, "hierarchical", 7)
    got6, _ = so3.readout(psi, 6, "hierarchical", 6)
    err7, err6 = _deg(got7, rot), _deg(got6, rot)
    assert (err7 <= 60.0 / 2**7).all() and err7.mean() < err6.mean()


def test_bad_input(truth):
    _, psi = truth
    with pytest.raises(ValueError, match="method"):
        so3.readout(psi, 6, "argmax")
    with pytest.raises(ValueError, match="level"):
        so3.readout(psi, 6, "hierarchical", 8)
    with pytest.raises(ValueError, match=r"the flat readout stops at level 6, use readout.method=hierarchical"):
        so3.Readout(method="flat", level=7)
    with pytest.raises(ValueError, match="start_level"):
        so3.readout(psi, 6, "hierarchical", 2, start_level=3)
    with pytest.raises(ValueError, match="top_k"):
        so3.readout(psi, 6, "hierarchical", 3, top_k=2)
    with pytest.raises(ValueError, match="psi"):
        so3.readout(psi[:, :400], 6)
    with pytest.raises(ValueError, match="lmax"):
        so3.readout(psi, 5)
    with pytest.raises(ValueError, match="init"):
        so3.readout(psi, 6, "refine", init=torch.randn(48, 3, 3))
    with pytest.raises(ValueError, match="chunk_size"):
        so3.readout(psi, 6, "flat", 1, chunk_size=0)
    with pytest.raises(ValueError, match="non-finite"):
        so3.readout(psi * math.inf, 6)


def test_hierarchical_walk_is_the_one_over_wigner_vectors_float64():
    # the readout scores cells from Ψ̂'s Fourier coefficients; the same walk scoring explicit flat
    # Wigner vectors (an independent path) lands on the same grid points with the same scores
    from equipose.so3.grids import _nested_s2_angles

    gen = torch.Generator().manual_seed(5)
    rot = so3.random_rotations(32, generator=gen).double()
    psi = so3.flat_wigner(rot, 6) + 0.3 * torch.randn(32, so3.wigner_dim(6), dtype=torch.float64, generator=gen)

    def start(lv):
        alpha, beta, _ = _nested_s2_angles(lv)
        npix, n_gamma = alpha.shape[0], 6 * 2**lv
        pixel, tilt = torch.arange(npix).repeat(n_gamma), torch.arange(n_gamma).repeat_interleave(npix)
        a, b, g = so3.so3_healpix_nested_angles(lv, pixel, tilt)
        return pixel, tilt, psi @ so3.flat_wigner_from_angles(a, b, g, 6).T

    def cells(lv, pixel, tilt):
        a, b, g = so3.so3_healpix_nested_angles(lv, pixel, tilt)
        return torch.einsum("bm,bnm->bn", psi, so3.flat_wigner_from_angles(a, b, g, 6))

    for start_level, top_k in ((2, 8), (1, 12)):
        ref_rot, ref_score = so3.hierarchical_argmax(start, cells, 5, top_k=top_k, start_level=start_level)
        got_rot, got_score = so3.readout_hierarchical(psi, 5, top_k=top_k, start_level=start_level)
        assert torch.allclose(got_rot, ref_rot, atol=1e-12) and torch.allclose(got_score, ref_score, atol=1e-9)


def test_the_closed_form_angles_to_matrix_is_e3nns():
    from e3nn import o3

    from equipose.so3.rotations import _angles_to_matrix

    gen = torch.Generator().manual_seed(6)
    a, b, g = (torch.rand(50, dtype=torch.float64, generator=gen) * s for s in (2 * math.pi, math.pi, 2 * math.pi))
    assert torch.allclose(_angles_to_matrix(a, b, g), o3.angles_to_matrix(a, b, g), atol=1e-14)
