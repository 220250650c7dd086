import math

import healpy as hp
import numpy as np
import pytest
import torch

from equipose import so3

from .reference import pairwise_geodesic


@pytest.mark.parametrize("level", range(4))
def test_so3_healpix_grid_is_the_i2s_ipdf_grid(level):
    rot = so3.so3_healpix_grid(level, dtype=torch.float64)
    n = 72 * 8**level
    assert rot.shape == (n, 3, 3) and so3.so3_healpix_size(level) == n
    # independent construction: HEALPix RING centres × γ = linspace(0, 2π, 6·nside + 1)[:-1]
    nside = 2**level
    theta, phi = hp.pix2ang(nside, np.arange(12 * nside**2))
    gamma = np.linspace(0, 2 * np.pi, 6 * nside + 1)[:-1]
    alpha, beta, gam = np.tile(phi, len(gamma)), np.tile(theta, len(gamma)), np.repeat(gamma, len(phi))
    ref = so3.angles_to_matrix(*(torch.tensor(x) for x in (alpha, beta, gam)))
    assert (rot - ref).abs().max() < 1e-12
    # all distinct: the nearest other point is never closer than a fraction of the bin width
    if level <= 2:
        d = pairwise_geodesic(rot, rot)
        d.fill_diagonal_(math.inf)
        assert torch.rad2deg(d.min()) > 0.3 * so3.so3_healpix_resolution_deg(level)


def test_sizes_and_resolutions_all_levels():
    assert [so3.so3_healpix_size(r) for r in range(7)] == [72, 576, 4608, 36864, 294912, 2359296, 18874368]
    assert so3.so3_healpix_resolution_deg(5) == 1.875
    for r in range(7):
        # the nominal tilt step and the equal-volume width agree to 1.5 %
        assert abs(so3.so3_resolution_deg(so3.so3_healpix_size(r)) / so3.so3_healpix_resolution_deg(r) - 1) < 0.016
    assert abs(so3.s2_healpix_resolution_deg(2) - math.degrees(hp.nside2resol(4))) < 1e-12
    alpha, beta, gamma = so3.so3_healpix_angles(5)
    assert alpha.shape == (2359296,)


def test_s2_grid_full_and_cap():
    alpha, beta = so3.s2_healpix_grid(2)
    assert alpha.shape == (192,)
    alpha, beta = so3.s2_healpix_grid(2, max_beta=math.pi / 2)
    assert len(beta) == len(hp.query_disc(4, (0, 0, 1), math.pi / 2))
    assert (beta <= math.pi / 2).all() and len(beta) < 192
    xyz = torch.stack([torch.sin(beta) * torch.sin(alpha), torch.cos(beta), torch.sin(beta) * torch.cos(alpha)], -1)
    from e3nn import o3

    assert torch.allclose(o3.angles_to_xyz(alpha, beta), xyz, atol=1e-6)


@pytest.mark.parametrize("level", range(4))
def test_nested_children_lie_in_parent_cell(level):
    nside = 2**level
    n_gamma = 6 * nside
    pixel = torch.arange(12 * nside**2).repeat(n_gamma)
    tilt = torch.arange(n_gamma).repeat_interleave(12 * nside**2)
    child_pixel, child_tilt = so3.so3_healpix_children(level, pixel, tilt)
    assert child_pixel.shape == child_tilt.shape == (len(pixel), 8)
    a, b, g = so3.so3_healpix_nested_angles(level + 1, child_pixel, child_tilt)
    # S²: each child pixel centre lies in the parent pixel
    parent_of_child = hp.ang2pix(nside, b.flatten().numpy(), a.flatten().numpy(), nest=True)
    assert np.array_equal(parent_of_child, pixel.repeat_interleave(8).numpy())
    # tilt: τ = γ + s·α of each child lies in the parent's interval centred on its τ
    pa, pb, pg = so3.so3_healpix_nested_angles(level, pixel, tilt)
    base = pixel // 4**level
    s = ((base < 4).double() - (base >= 8).double())[:, None]
    diff = torch.remainder((g + s * a) - (pg[:, None] + s * pa[:, None]) + math.pi, 2 * math.pi) - math.pi
    step = 2 * math.pi / n_gamma
    assert ((diff >= -step / 2 - 1e-9) & (diff < step / 2 + 1e-9)).all()
    # and the children of all cells tile the finer level: each point exactly once
    flat = so3.so3_healpix_nested_to_flat(level + 1, child_pixel.flatten(), child_tilt.flatten())
    assert torch.equal(flat.sort().values, torch.arange(so3.so3_healpix_size(level + 1)))
    # cells are local in SO(3): children are within a few parent bins of their parent
    parent_rot = so3.angles_to_matrix(pa, pb, pg)[:, None]
    child_rot = so3.angles_to_matrix(a, b, g)
    assert torch.rad2deg(so3.geodesic_distance(child_rot, parent_rot)).max() < 1.5 * so3.so3_healpix_resolution_deg(level)


def test_nested_to_flat_indexes_the_same_rotations():
    level = 2
    pixel = torch.randint(0, 192, (100,))
    tilt = torch.randint(0, 24, (100,))
    a, b, g = so3.so3_healpix_nested_angles(level, pixel, tilt)
    grid = so3.so3_healpix_grid(level, dtype=torch.float64)
    got = grid[so3.so3_healpix_nested_to_flat(level, pixel, tilt)]
    assert (so3.angles_to_matrix(a, b, g) - got).abs().max() < 1e-12


@pytest.mark.parametrize("level", [1, 2])
def test_healpix_nearest_matches_brute_force(level):
    grid = so3.so3_healpix_grid(level, dtype=torch.float64)
    near_pole = so3.angles_to_matrix(*(torch.tensor(x) for x in ([0.3, 1.0, 2.0], [1e-4, 0.0, math.pi], [0.2, -1.0, 0.5])))
    rot = torch.cat([so3.random_rotations(3000, dtype=torch.float64), near_pole, grid[:50]])
    idx = so3.so3_healpix_nearest(rot, level)
    dist = pairwise_geodesic(rot, grid)
    assert torch.allclose(dist.gather(1, idx[:, None])[:, 0], dist.min(1).values, atol=1e-7)
    assert torch.equal(idx[-50:], torch.arange(50))


def test_nearest_grid_index_is_the_geodesic_argmin_on_every_kind_of_grid():
    rot = so3.random_rotations(500, dtype=torch.float64, generator=torch.Generator().manual_seed(3))
    healpix = so3.so3_healpix_grid(1, dtype=torch.float64)
    # an explicit grid is searched exhaustively (in chunks) and agrees with the HEALPix local search
    assert torch.equal(so3.nearest_grid_index(rot, healpix, chunk_size=100), so3.nearest_grid_index(rot, 1))
    assert torch.equal(so3.nearest_grid_index(rot, so3.so3_grid("healpix", level=1, dtype=torch.float64)),
                       so3.so3_healpix_nearest(rot, 1))
    random = so3.so3_grid("random", size=700, seed=1, dtype=torch.float64)
    idx = so3.nearest_grid_index(rot[:, None], random, chunk_size=64)  # (B, 1): shapes follow the rotations
    assert idx.shape == (500, 1)
    dist = pairwise_geodesic(rot, random.rotations)
    assert torch.allclose(dist.gather(1, idx), dist.min(1, keepdim=True).values, atol=1e-9)
    with pytest.raises(ValueError, match="grid"):
        so3.nearest_grid_index(rot, torch.eye(3))
    with pytest.raises(ValueError, match="grid"):
        so3.nearest_grid_index(rot, 9)


def test_random_and_fibonacci_grids():
    fib = so3.so3_fibonacci_grid(4608, dtype=torch.float64)
    assert fib.shape == (4608, 3, 3)
    assert torch.allclose(torch.linalg.det(fib), torch.ones(4608, dtype=torch.float64))
    assert torch.equal(fib, so3.so3_fibonacci_grid(4608, dtype=torch.float64))
    rnd = so3.so3_random_grid(4608, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    # super-Fibonacci covers SO(3) more evenly than random points: smaller covering radius
    probe = so3.random_rotations(2000, dtype=torch.float64)
    cover_fib = pairwise_geodesic(probe, fib).min(1).values.max()
    cover_rnd = pairwise_geodesic(probe, rnd).min(1).values.max()
    assert cover_fib < cover_rnd
    assert torch.rad2deg(cover_fib) < 1.5 * so3.so3_resolution_deg(4608)


def test_so3_grid_dispatch():
    g = so3.so3_grid("healpix", level=1)
    assert len(g) == 576 and g.resolution_deg == 30.0 and g.level == 1
    g = so3.so3_grid("fibonacci", level=1)
    assert len(g) == 576 and abs(g.resolution_deg - so3.so3_resolution_deg(576)) < 1e-12
    a = so3.so3_grid("random", size=100, seed=1).rotations
    assert torch.equal(a, so3.so3_grid("random", size=100, seed=1).rotations)
    assert not torch.equal(a, so3.so3_grid("random", size=100, seed=2).rotations)
    with pytest.raises(ValueError, match="kind"):
        so3.so3_grid("hopf", level=1)
    with pytest.raises(ValueError, match="level"):
        so3.so3_grid("healpix")
    with pytest.raises(ValueError, match="size"):
        so3.so3_grid("random")


def test_near_identity_kernel_grids():
    a, b = so3.s2_near_identity_grid()
    assert a.shape == b.shape == (21,)
    assert (b > 0).all() and (b <= math.pi / 8 + 1e-6).all()
    a, b, g = so3.so3_near_identity_grid()
    assert a.shape == (168,)
    rot = so3.angles_to_matrix(a.double(), b.double(), g.double())
    # R e_y stays within max_beta of e_y
    tilt = torch.arccos(rot[:, 1, 1].clamp(-1, 1))
    assert (tilt <= math.pi / 8 + 1e-6).all()
    a, b, g = so3.so3_near_identity_grid(max_beta=0.1, n_alpha=5, n_beta=2, n_gamma=3)
    assert a.shape == (4 * 2 * 3,)


def test_bad_input():
    with pytest.raises(ValueError, match="level"):
        so3.so3_healpix_grid(7)
    with pytest.raises(ValueError, match="level"):
        so3.so3_healpix_grid(-1)
    with pytest.raises(ValueError, match="level"):
        so3.so3_healpix_size(2.5)
    with pytest.raises(ValueError, match="max_beta"):
        so3.s2_healpix_grid(1, max_beta=-1.0)
    with pytest.raises(ValueError, match="`n`"):
        so3.so3_fibonacci_grid(0)
    with pytest.raises(ValueError, match="n_alpha"):
        so3.so3_near_identity_grid(n_alpha=1)
    with pytest.raises(ValueError, match="rotations"):
        so3.so3_healpix_nearest(torch.randn(4, 3, 3), 2)
