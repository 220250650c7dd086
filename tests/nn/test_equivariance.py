"""Equivariance of the trunk: rotating the S² input by g rotates Ψ on its inner index."""

import pytest
import torch
from e3nn.util.test import assert_equivariant

from equipose import so3
from equipose.nn import (
    EquivariantTrunk,
    NonEquivariantTrunk,
    S2Conv,
    SO3Conv,
    rotate_s2,
    rotate_so3,
    s2_irreps,
    so3_irreps,
)


def _rel_error(f, x, rotate_in, rotate_out, g):
    y = f(x)
    return ((f(rotate_in(x, g)) - rotate_out(y, g)).norm() / y.norm()).item()


@pytest.mark.parametrize("lmax", [1, 3, 6, 8])
def test_linear_parts_exactly_equivariant_float64(lmax):
    g = so3.random_rotations((), dtype=torch.float64)
    x = torch.randn(3, 5, (lmax + 1) ** 2, dtype=torch.float64)
    s2 = S2Conv(5, 4, lmax).double()
    assert _rel_error(s2, x, rotate_s2, rotate_so3, g) <= 1e-10
    so3c = SO3Conv(4, 2, lmax).double()
    z = torch.randn(3, 4, so3.wigner_dim(lmax), dtype=torch.float64)
    assert _rel_error(so3c, z, rotate_so3, rotate_so3, g) <= 1e-10
    for activation in ("none", "norm"):  # the whole trunk with a linear or an exactly equivariant activation
        trunk = EquivariantTrunk(5, lmax, hidden=4, activation=activation).double()
        assert _rel_error(trunk, x, rotate_s2, rotate_so3, g) <= 1e-10


def test_grid_activation_is_approximately_equivariant():
    g = so3.random_rotations((), dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    x = torch.randn(4, 16, 49, dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    trunk = EquivariantTrunk(16, 6, hidden=8, activation="grid_relu", activation_resolution=10).double()
    err = _rel_error(trunk, x, rotate_s2, rotate_so3, g)
    assert 1e-8 < err <= 5e-3  # not exact (aliasing), but within the default's budget


def test_non_equivariant_trunk_fails_the_check():
    g = so3.random_rotations((), dtype=torch.float64)
    x = torch.randn(3, 16, 49, dtype=torch.float64)
    trunk = NonEquivariantTrunk(16, 6).double()
    assert _rel_error(trunk, x, rotate_s2, rotate_so3, g) > 0.1


def test_e3nn_assert_equivariant_agrees():
    lmax = 3
    s2 = S2Conv(1, 1, lmax)
    assert_equivariant(lambda x: s2(x[:, None])[:, 0], irreps_in=[s2_irreps(lmax)], irreps_out=[so3_irreps(lmax)])
    so3c = SO3Conv(1, 1, lmax)
    assert_equivariant(lambda x: so3c(x[:, None])[:, 0], irreps_in=[so3_irreps(lmax)], irreps_out=[so3_irreps(lmax)])


def test_flat_wigner_transforms_on_the_inner_index():
    r = so3.random_rotations(4, dtype=torch.float64)
    g = so3.random_rotations((), dtype=torch.float64)
    assert (rotate_so3(so3.flat_wigner(r, 6), g) - so3.flat_wigner(r @ g.T, 6)).abs().max() < 1e-12
