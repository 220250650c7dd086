"""Spherical and SO(3) convolutions in the harmonic domain (image2sphere's layers).

Both are e3nn ``o3.Linear`` maps whose weights are the harmonic transform of a filter sampled
on a kernel grid, so they are exactly equivariant (see :mod:`equipose.nn.irreps` for the
layout and the action of rotations):

- :class:`S2Conv` — S² signal (``f_in`` channels, ``s2_irreps(L)``) → SO(3) signal
  (``f_out`` channels, ``so3_irreps(L)``); the filter has learnable values on a kernel grid of
  S² points, by default the whole sphere (HEALPix level 1, 48 points: a globally supported
  filter, as the paper and image2sphere).
- :class:`SO3Conv` — SO(3) → SO(3); the filter lives on rotations near the identity
  (:func:`equipose.so3.so3_near_identity_grid`, up to ``max_beta`` = 22.5° by default:
  locally supported).
"""

from __future__ import annotations

import math

import torch
from e3nn import o3
from torch import nn

from equipose import so3

from .irreps import s2_irreps, so3_irreps

__all__ = ["S2Conv", "SO3Conv"]


class _KernelConv(nn.Module):
    """An e3nn ``o3.Linear`` whose weights are a learnable filter, sampled at n kernel points,
    transformed with the fixed basis ``kernel_basis`` (n, weight size): harmonics for S²
    filters, flat Wigner vectors for SO(3) filters."""

    def __init__(self, f_in: int, f_out: int, lmax: int, kernel_basis: torch.Tensor, irreps_in, irreps_out):
        super().__init__()
        self.register_buffer("kernel_basis", kernel_basis, persistent=False)
        self.weight = nn.Parameter(torch.randn(f_in, f_out, kernel_basis.shape[0]))
        self.linear = o3.Linear(irreps_in, irreps_out, f_in=f_in, f_out=f_out, internal_weights=False)
        self.f_in, self.f_out, self.lmax = f_in, f_out, lmax

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        basis = self.kernel_basis.to(x.dtype)
        psi = torch.einsum("ni,xyn->xyi", basis, self.weight.to(x.dtype)) / basis.shape[0] ** 0.5
        return self.linear(x, weight=psi)


class S2Conv(_KernelConv):
    """Convolution of S² signals with an S² filter, giving SO(3) signals.

    Parameters
    ----------
    f_in, f_out : int
        Input and output channels.
    lmax : int
        Band limit L.
    kernel_level : int
        HEALPix level of the filter's S² grid.
    kernel_max_beta : float
        Support of the filter (radians from the pole); π = global.

    Shapes
    ------
    input (B, f_in, (L+1)²) → output (B, f_out, M), M = Σ_l (2l+1)².
    """

    def __init__(self, f_in: int, f_out: int, lmax: int, kernel_level: int = 1, kernel_max_beta: float = math.pi):
        alpha, beta = so3.s2_healpix_grid(kernel_level, kernel_max_beta, dtype=torch.float64)
        basis = so3.spherical_harmonics_alpha_beta(alpha, beta, lmax).float()  # (n, (L+1)²)
        super().__init__(f_in, f_out, lmax, basis, s2_irreps(lmax), so3_irreps(lmax))


class SO3Conv(_KernelConv):
    """Convolution of SO(3) signals with a locally supported SO(3) filter.

    Parameters
    ----------
    f_in, f_out : int
        Input and output channels.
    lmax : int
        Band limit L.
    max_beta : float
        Support of the filter: rotations whose tilt is at most ``max_beta`` (paper: π/8).
    n_alpha, n_beta : int
        Kernel grid resolution (:func:`equipose.so3.so3_near_identity_grid`).

    Shapes
    ------
    input (B, f_in, M) → output (B, f_out, M).
    """

    def __init__(self, f_in: int, f_out: int, lmax: int, max_beta: float = math.pi / 8, n_alpha: int = 8, n_beta: int = 3):
        alpha, beta, gamma = so3.so3_near_identity_grid(max_beta=max_beta, n_alpha=n_alpha, n_beta=n_beta)
        basis = so3.flat_wigner_from_angles(alpha.double(), beta.double(), gamma.double(), lmax).float().contiguous()
        super().__init__(f_in, f_out, lmax, basis, so3_irreps(lmax), so3_irreps(lmax))
