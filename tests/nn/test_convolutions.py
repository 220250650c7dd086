"""The S² convolution's two filters: the harmonic filter (image2sphere's ``HarmonicS2Features``,
the default) reaches every harmonic direction of degree ≤ L; the spatial one (values at the 48
points of HEALPix level 1) does not at L = 6."""

import math

import pytest
import torch

from equipose import so3
from equipose.nn import S2_FILTERS, EquivariantTrunk, PosePredictor, S2Conv, rotate_s2, rotate_so3


def _parameter_to_coefficient_rank(conv: S2Conv) -> int:
    """The rank of d(harmonic coefficients) / d(parameters) of one channel pair, by autograd."""
    conv = conv.double()
    jac = torch.autograd.functional.jacobian(lambda w: _coefficients(conv, w)[0, 0], conv.weight.detach()[:1, :1].clone())
    return int(torch.linalg.matrix_rank(jac.reshape(jac.shape[0], -1)))


def _coefficients(conv: S2Conv, weight: torch.Tensor) -> torch.Tensor:
    old = conv._parameters.pop("weight")
    try:
        conv.weight = weight  # a plain tensor in the parameter's place, so that autograd sees it
        return conv.filter_coefficients(torch.float64)
    finally:
        del conv.weight
        conv.weight = old


@pytest.mark.parametrize("lmax", [2, 4, 6])
def test_the_harmonic_filter_reaches_every_harmonic_direction(lmax):
    conv = S2Conv(1, 1, lmax, filter="harmonic")
    assert _parameter_to_coefficient_rank(conv) == (lmax + 1) ** 2 == conv.reachable_rank()


def test_the_spatial_filter_misses_four_directions_at_degree_6():
    conv = S2Conv(1, 1, 6, filter="spatial")
    rank = _parameter_to_coefficient_rank(conv)
    assert rank == conv.reachable_rank() == 45 < 49
    # the directions it misses: the null space of the 48 × 49 basis, almost all of it in degree 6
    basis = so3.spherical_harmonics_alpha_beta(*so3.s2_healpix_grid(1, math.pi, dtype=torch.float64), 6)
    _, s, vh = torch.linalg.svd(basis, full_matrices=True)
    missing = vh[45:]  # (4, 49), orthonormal rows
    share_degree6 = missing[:, 36:].pow(2).sum() / missing.pow(2).sum()
    assert share_degree6 > 0.9


def test_the_harmonic_filter_starts_at_image2spheres_scale():
    torch.manual_seed(0)
    f_in, f_out, lmax = 64, 8, 6
    w = S2Conv(f_in, f_out, lmax).filter_coefficients()
    bound = math.sqrt(6.0 / (f_out * (lmax + 1) ** 2))  # kaiming-uniform, fan-in = f_out·(L+1)², gain √2
    assert w.abs().max() <= bound
    assert w.std().item() == pytest.approx(bound / math.sqrt(3), rel=0.05)
    spatial = S2Conv(f_in, f_out, lmax, filter="spatial").filter_coefficients()
    assert 8 < spatial.std().item() / w.std().item() < 20  # the spatial filter's ≈ 14× larger start


@pytest.mark.parametrize("filter", S2_FILTERS)
def test_both_filters_are_exactly_equivariant_float64(filter):
    g = so3.random_rotations((), dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    x = torch.randn(3, 5, 49, dtype=torch.float64)
    for f in (S2Conv(5, 4, 6, filter=filter).double(), EquivariantTrunk(5, 6, hidden=4, activation="norm", s2_filter=filter).double()):
        y = f(x)
        err = (f(rotate_s2(x, g)) - rotate_so3(y, g)).norm() / y.norm()
        assert err <= 1e-10


def test_the_default_is_the_harmonic_filter_and_an_unknown_one_is_refused():
    model = PosePredictor(backbone="resnet18", backbone_stages=2, image_size=32, channels=8)
    assert model.trunk.s2_conv.filter == "harmonic" and model.trunk.s2_conv.weight.shape == (8, 8, 49)
    with pytest.raises(ValueError, match=r"model.s2_filter.*\('harmonic', 'spatial'\).*'spectral'"):
        PosePredictor(backbone="resnet18", backbone_stages=2, image_size=32, channels=8, s2_filter="spectral")
