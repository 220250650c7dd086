import math

import pytest
import torch

from equipose import so3
from equipose.nn import MLPMapper, SphericalMapper


def test_gaussian_weights_and_shapes():
    m = SphericalMapper(16, (7, 7), lmax=6)
    assert m.n_points == 104  # HEALPix level 2 points with β ≤ 90°
    # each point's Gaussian weights sum to its taper (1 inside 75°, linear to 0 at 90°)
    alpha, beta = so3.s2_healpix_grid(2, math.pi / 2, dtype=torch.float64)
    taper = ((beta - math.pi / 2) / (math.radians(75) - math.pi / 2)).clamp(max=1)
    assert torch.allclose(m.weight.sum((0, 1)).double(), taper, atol=1e-6)
    m.eval()
    x = torch.randn(2, 16, 7, 7)
    out = m(x)
    assert out.shape == (2, 16, 49) and torch.equal(out, m(x))  # deterministic full grid in eval


def test_training_subset_is_unbiased_for_the_full_grid():
    torch.manual_seed(0)
    m = SphericalMapper(4, (7, 7), lmax=3, train_subset=20)
    x = torch.randn(1, 4, 7, 7)
    m.eval()
    full = m(x)
    m.train()
    mean = torch.stack([m(x) for _ in range(3000)]).mean(0)
    assert (mean - full).abs().max() < 0.05 * full.abs().max()
    m_sqrt = SphericalMapper(4, (7, 7), lmax=3, normalization="sqrt", eval_subset=20).eval()
    assert not torch.equal(m_sqrt(x), m_sqrt(x))  # image2sphere's random evaluation subset


def test_bilinear_reads_the_map():
    m = SphericalMapper(3, (9, 9), lmax=2, interpolation="bilinear").eval()
    const = torch.full((1, 3, 9, 9), 2.0)
    values = m.sample(const)
    assert torch.allclose(values[0, 0], 2.0 * m.taper, atol=1e-6)
    # the degree-0 coefficient of a constant signal is its mean over the points (Y_0 = 1)
    assert torch.allclose(m(const)[0, :, 0], values[0].mean(-1))


def test_mlp_mapper_shapes():
    m = MLPMapper(8, lmax=4, hidden=32)
    assert m(torch.randn(2, 8, 5, 5)).shape == (2, 8, 25)


def test_bad_input():
    with pytest.raises(ValueError, match="interpolation"):
        SphericalMapper(4, (7, 7), 3, interpolation="nearest")
    with pytest.raises(ValueError, match="normalization"):
        SphericalMapper(4, (7, 7), 3, normalization="sum")
    with pytest.raises(ValueError, match="feature_size"):
        SphericalMapper(4, (7, 7), 3)(torch.randn(1, 4, 5, 5))
