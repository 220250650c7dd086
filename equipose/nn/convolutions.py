"""Spherical and SO(3) convolutions in the harmonic domain (image2sphere's layers).

Both are e3nn ``o3.Linear`` maps whose weights are the harmonic transform of a filter sampled
on a kernel grid, so they are exactly equivariant (see :mod:`equipose.nn.irreps` for the
layout and the action of rotations):

- :class:`S2Conv` — S² signal (``f_in`` channels, ``s2_irreps(L)``) → SO(3) signal
  (``f_out`` channels, ``so3_irreps(L)``) with a globally supported filter (the paper). Two
  parametrizations of the filter (``filter``):

  - ``harmonic`` (the default; image2sphere's ``HarmonicS2Features``): the filter's (L+1)²
    spherical-harmonic coefficients per channel pair are the parameters, initialised
    kaiming-uniform on the (f_in, f_out, (L+1)²) tensor (bound √(6 / (f_out·(L+1)²))), and are
    the ``o3.Linear`` weights themselves: every harmonic direction of degree ≤ L is reachable.
  - ``spatial``: learnable values (``randn``) at the n points of a HEALPix kernel grid (level 1:
    48 points), projected onto the harmonics and scaled by 1/√n (image2sphere's
    ``S2Convolution`` / ``SpatialS2Features``). At L = 6 the 48 × 49 basis has rank 45: four
    harmonic directions, almost all of them in degree 6, cannot be expressed
    (:meth:`S2Conv.reachable_rank`). The filter of the project's earlier runs.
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

__all__ = ["S2Conv", "SO3Conv", "S2_FILTERS"]

S2_FILTERS = ("harmonic", "spatial")
"""The parametrizations of :class:`S2Conv`'s filter (``model.s2_filter``)."""


def _project(basis: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """Filter values at n kernel points (f_in, f_out, n) → its coefficients (f_in, f_out, k) in the
    basis (n, k) sampled there, scaled by 1/√n (image2sphere's convolutions)."""
    return torch.einsum("ni,xyn->xyi", basis, weight) / basis.shape[0] ** 0.5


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
        return self.linear(x, weight=_project(self.kernel_basis.to(x.dtype), self.weight.to(x.dtype)))


class S2Conv(nn.Module):
    """Convolution of S² signals with a globally supported S² filter, giving SO(3) signals.

    Parameters
    ----------
    f_in, f_out : int
        Input and output channels.
    lmax : int
        Band limit L.
    filter : {"harmonic", "spatial"}
        The filter's parameters (module docstring): its (L+1)² harmonic coefficients per
        channel pair (image2sphere's model, the default), or its values on a HEALPix kernel grid.
    kernel_level : int
        HEALPix level of the spatial filter's S² grid (``filter="spatial"`` only).
    kernel_max_beta : float
        Support of the spatial filter (radians from the pole); π = global.

    Shapes
    ------
    input (B, f_in, (L+1)²) → output (B, f_out, M), M = Σ_l (2l+1)².

    Notes
    -----
    State-dict keys: ``weight`` — (f_in, f_out, (L+1)²) harmonic coefficients, or
    (f_in, f_out, n) kernel-grid values — and the ``o3.Linear``'s (``linear.*``, no parameters).
    """

    def __init__(self, f_in: int, f_out: int, lmax: int, filter: str = "harmonic", kernel_level: int = 1,
                 kernel_max_beta: float = math.pi):
        super().__init__()
        if filter not in S2_FILTERS:
            raise ValueError(f"the S² filter (model.s2_filter) must be one of {S2_FILTERS} ('harmonic': its (L+1)² "
                             f"harmonic coefficients, as image2sphere learns them; 'spatial': values on a HEALPix "
                             f"kernel grid), got {filter!r}.")
        self.filter, self.f_in, self.f_out, self.lmax = filter, f_in, f_out, lmax
        self.linear = o3.Linear(s2_irreps(lmax), so3_irreps(lmax), f_in=f_in, f_out=f_out, internal_weights=False)
        if filter == "harmonic":
            self.register_buffer("kernel_basis", None, persistent=False)
            self.weight = nn.Parameter(torch.empty(f_in, f_out, (lmax + 1) ** 2))
            nn.init.kaiming_uniform_(self.weight)
        else:
            alpha, beta = so3.s2_healpix_grid(kernel_level, kernel_max_beta, dtype=torch.float64)
            basis = so3.spherical_harmonics_alpha_beta(alpha, beta, lmax).float()  # (n, (L+1)²)
            self.register_buffer("kernel_basis", basis, persistent=False)
            self.weight = nn.Parameter(torch.randn(f_in, f_out, basis.shape[0]))

    def filter_coefficients(self, dtype: torch.dtype | None = None) -> torch.Tensor:
        """The filter's harmonic coefficients, (f_in, f_out, (L+1)²): the ``o3.Linear`` weights."""
        dtype = dtype or self.weight.dtype
        if self.kernel_basis is None:
            return self.weight.to(dtype)
        return _project(self.kernel_basis.to(dtype), self.weight.to(dtype))

    def reachable_rank(self) -> int:
        """The rank of the map from the parameters of one channel pair to its (L+1)² harmonic
        coefficients: (L+1)² for the harmonic filter, at most the kernel grid's size (and less
        where the grid does not resolve degree L) for the spatial one."""
        n = (self.lmax + 1) ** 2
        if self.kernel_basis is None:
            return n
        return int(torch.linalg.matrix_rank(self.kernel_basis.double()))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.linear(x, weight=self.filter_coefficients(x.dtype))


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
