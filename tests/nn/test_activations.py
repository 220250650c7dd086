"""SO(3) activations: the separable grid transform against the flat one and against e3nn."""

import pytest
import torch
from e3nn.nn import SO3Activation

from equipose import so3
from equipose.nn import SO3GridActivation


@pytest.mark.parametrize(("lmax", "resolution"), [(2, 3), (6, 6), (6, 10)])
def test_separable_and_flat_transforms_agree_float64_forward_and_backward(lmax, resolution):
    gen = torch.Generator().manual_seed(lmax + resolution)
    separable = SO3GridActivation(lmax, resolution, dtype=torch.float64)
    flat = SO3GridActivation(lmax, resolution, dtype=torch.float64, transform="flat")
    x = torch.randn(3, 4, so3.wigner_dim(lmax), dtype=torch.float64, generator=gen, requires_grad=True)
    nb, na, _ = separable.grid_shape
    grid = separable.to_grid(x)
    assert grid.shape == (3, 4, nb, na, na)
    # flat grid order is α-major (α, β, γ); the separable grid is (β, α, γ)
    assert (grid.transpose(2, 3).reshape(3, 4, -1) - flat.to_grid(x)).abs().max() <= 1e-12
    signal = torch.randn(3, 4, nb, na, na, dtype=torch.float64, generator=gen)
    assert (separable.from_grid(signal) - flat.from_grid(signal.transpose(2, 3).reshape(3, 4, -1))).abs().max() <= 1e-12
    y_sep, y_flat = separable(x), flat(x)
    assert (y_sep - y_flat).abs().max() <= 1e-12 * y_flat.abs().max()
    w = torch.randn(y_flat.shape, dtype=torch.float64, generator=gen)
    (g_sep,) = torch.autograd.grad((y_sep * w).sum(), x)
    (g_flat,) = torch.autograd.grad((y_flat * w).sum(), x)
    assert (g_sep - g_flat).abs().max() <= 1e-12 * g_flat.abs().max()


def test_float32_separable_matches_the_float64_reference():
    x = torch.randn(8, 16, so3.wigner_dim(6), generator=torch.Generator().manual_seed(0))
    y32 = SO3GridActivation(6, 6)(x)
    y64 = SO3GridActivation(6, 6, dtype=torch.float64, transform="flat")(x.double())
    assert (y32.double() - y64).abs().max() <= 1e-4 * y64.abs().max()


@pytest.mark.parametrize("transform", ["separable", "flat"])
def test_equals_e3nn_so3_activation(transform):
    lmax, resolution = 3, 4
    previous = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)  # both normalize2mom constants estimated in float64
    try:
        reference = SO3Activation(lmax, lmax, torch.relu, resolution)
        ours = SO3GridActivation(lmax, resolution, dtype=torch.float64, transform=transform)
    finally:
        torch.set_default_dtype(previous)
    x = torch.randn(5, so3.wigner_dim(lmax), dtype=torch.float64, generator=torch.Generator().manual_seed(3))
    assert (ours(x) - reference(x)).abs().max() <= 1e-12 * reference(x).abs().max()


def test_unknown_transform_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="unknown transform 'fft'; choose one of separable, flat"):
        SO3GridActivation(2, 3, transform="fft")
