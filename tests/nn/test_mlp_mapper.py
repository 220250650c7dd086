"""The MLP mapper is image2sphere's HarmonicS2Projector: MLP → S² harmonics → ReLU on the sphere."""

import pytest
import torch
from e3nn import o3
from e3nn.math import normalize2mom

from equipose.nn import MLPMapper


def _mapper_emitting(coeffs: torch.Tensor, **kw) -> MLPMapper:
    """An MLPMapper whose MLP outputs ``coeffs`` (C, (L+1)²) for every input."""
    c, n = coeffs.shape
    m = MLPMapper(c, lmax=int(n**0.5) - 1, hidden=4, **kw)
    last = m.mlp[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(coeffs.reshape(-1))
    return m


def test_the_s2_relu_keeps_a_positive_signal_and_zeroes_a_negative_one():
    lmax = 3
    coeffs = torch.zeros(2, (lmax + 1) ** 2)
    coeffs[0, 0], coeffs[1, 0] = 1.5, -1.5  # constant signals on the sphere, + and −
    coeffs[0, 5] = 0.1  # a small degree-2 ripple on the positive one: still positive everywhere
    out = _mapper_emitting(coeffs)(torch.randn(3, 2, 4, 4))
    gain = normalize2mom(torch.relu)(torch.ones(1)).item()  # e3nn's ReLU has unit second moment: ≈ √2
    assert out.shape == (3, 2, 16) and 1.3 < gain < 1.5
    assert torch.allclose(out[:, 0], gain * coeffs[0].expand(3, -1), atol=1e-4)
    assert out[:, 1].abs().max() < 1e-5


def test_the_s2_relu_of_a_sign_changing_signal_is_relu_on_a_grid():
    """Against an independent evaluation: the band-limited ReLU of a signal equals e3nn's
    ToS2Grid → ReLU → FromS2Grid at the same resolution."""
    torch.manual_seed(0)
    lmax = 4
    coeffs = torch.randn(3, (lmax + 1) ** 2)
    out = _mapper_emitting(coeffs)(torch.randn(1, 3, 4, 4))[0]
    to_grid = o3.ToS2Grid(lmax, 20, normalization="component")
    from_grid = o3.FromS2Grid(20, lmax, normalization="component")
    expected = from_grid(normalize2mom(torch.relu)(to_grid(coeffs)))
    assert torch.allclose(out, expected, atol=1e-4)
    assert not torch.allclose(out, coeffs, atol=1e-2)  # the activation changed it
    bare = _mapper_emitting(coeffs, s2_activation=False)(torch.randn(1, 3, 4, 4))[0]
    assert torch.allclose(bare, coeffs, atol=1e-6)


@pytest.mark.parametrize("hidden", [8, 32])
def test_the_mlp_sees_only_the_pooled_features(hidden):
    m = MLPMapper(4, lmax=2, hidden=hidden).eval()
    x = torch.randn(2, 4, 5, 5)
    shuffled = x.flatten(2)[..., torch.randperm(25)].reshape(2, 4, 5, 5)  # same per-channel means
    assert torch.allclose(m(x), m(shuffled), atol=1e-5)
