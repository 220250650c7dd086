import math

import pytest
import torch

from equipose import so3
from equipose.nn import MLPMapper, SphericalMapper, rotate_s2


def _rot_y(deg: float) -> torch.Tensor:
    t = math.radians(deg)
    c, s = math.cos(t), math.sin(t)
    return torch.tensor([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]], dtype=torch.float64)


@pytest.mark.parametrize("interpolation", ["gaussian", "bilinear"])
def test_turning_the_image_a_quarter_turn_rotates_the_harmonics_about_the_viewing_axis(interpolation):
    """The mapper reads the point (x, y, z) of the hemisphere around +y at row z, column x, so
    ``rot90`` of the feature map (new[r, c] = old[c, −r]) is the signal composed with
    (x, y, z) → (−z, y, x): its coefficients are ``rotate_s2(c, R_y(+90°))`` — exactly, as the
    HEALPix grid maps onto itself under quarter turns about its pole."""
    torch.manual_seed(0)
    m = SphericalMapper(3, (9, 9), lmax=4, interpolation=interpolation).double().eval()
    batch = 2 if interpolation == "gaussian" else 1  # bilinear: batch 1 only (test below)
    x = torch.randn(batch, 3, 9, 9, dtype=torch.float64)
    c = m(x)
    for k in (1, 2, 3):
        turned = m(torch.rot90(x, k, dims=(-2, -1)))
        expected = rotate_s2(c, _rot_y(90.0 * k))
        assert torch.allclose(turned, expected, atol=1e-10), k
        assert not torch.allclose(turned, rotate_s2(c, _rot_y(-90.0 * k)), atol=1e-3) or k == 2  # the other way is not
    assert not torch.allclose(m(torch.rot90(x, 1, dims=(-2, -1))), c, atol=1e-3)  # the turn does change the output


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


def test_bilinear_maps_a_batch_item_by_item():
    m = SphericalMapper(3, (9, 9), lmax=2, interpolation="bilinear").eval()
    x = torch.randn(2, 3, 9, 9)
    assert torch.allclose(m(x), torch.cat([m(x[:1]), m(x[1:])]), atol=1e-6)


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


def test_the_mlp_mapper_sees_only_the_pooled_features_no_geometry():
    torch.manual_seed(0)
    m = MLPMapper(8, lmax=4, hidden=32)
    x = torch.randn(2, 8, 5, 5)
    out = m(x)
    assert out.shape == (2, 8, 25)
    # any rearrangement of the pixels (a turn, a shuffle) with the same channel means: the same output
    shuffled = x.flatten(2)[..., torch.randperm(25)].reshape(2, 8, 5, 5)
    assert torch.allclose(m(shuffled), out, atol=1e-6) and torch.allclose(m(torch.rot90(x, 1, (2, 3))), out, atol=1e-6)
    # and it is the MLP of those means, reshaped per channel, then the S² activation (test_mlp_mapper.py)
    assert torch.allclose(out, m.act(m.mlp(x.mean((2, 3))).reshape(2, 8, 25)), atol=1e-6)


def test_bad_input():
    with pytest.raises(ValueError, match="interpolation"):
        SphericalMapper(4, (7, 7), 3, interpolation="nearest")
    with pytest.raises(ValueError, match="normalization"):
        SphericalMapper(4, (7, 7), 3, normalization="sum")
    with pytest.raises(ValueError, match="feature_size"):
        SphericalMapper(4, (7, 7), 3)(torch.randn(1, 4, 5, 5))
