"""Nonlinearities for signals on SO(3) (Fourier coefficients in ``so3_irreps(L)``).

- :class:`SO3GridActivation` — the paper's (e3nn ``SO3Activation``): synthesise the signal on
  e3nn's SO(3) quadrature grid, apply a pointwise function, analyse back. Same grid, quadrature
  and normalisation as ``e3nn.nn.SO3Activation``, but the grid's Wigner matrix is built with
  :func:`equipose.so3.flat_wigner_from_angles` (milliseconds instead of seconds). It is only
  approximately equivariant: the pointwise function creates frequencies above L that the grid
  aliases. Relative equivariance error of the paper's head against ``resolution`` is reported
  by ``python -m equipose.bench model`` (≤ 5e-3 at the default 10).
- :class:`SO3NormActivation` — exactly equivariant: each row of every block (one copy of the
  irrep l) is scaled by a function of its norm (e3nn ``NormActivation``).
"""

from __future__ import annotations

import torch
from e3nn.math import normalize2mom
from e3nn.nn import NormActivation
from e3nn.o3 import s2_grid
from e3nn.o3._s2grid import _quadrature_weights
from torch import nn

from equipose import so3

from .irreps import so3_irreps

__all__ = ["SO3GridActivation", "SO3NormActivation"]


class SO3GridActivation(nn.Module):
    """Pointwise nonlinearity on an SO(3) grid: ``from_grid(act(to_grid(x)))``.

    Parameters
    ----------
    lmax : int
        Band limit L of input and output.
    resolution : int
        e3nn SO(3) grid resolution: ``2·res`` values of β and ``4·res`` of α and γ.
    act : callable
        Pointwise function, normalised to unit second moment (``e3nn.math.normalize2mom``).
    dtype : torch.dtype
        Storage of the grid matrices (built in float64); float64 for exactness tests.

    Shapes
    ------
    (..., M) → (..., M).
    """

    def __init__(self, lmax: int, resolution: int = 10, act=torch.relu, dtype: torch.dtype = torch.float32):
        super().__init__()
        nb, na = 2 * resolution, 4 * resolution
        beta, alpha = s2_grid(nb, na)
        a = alpha[:, None, None].double().expand(na, nb, na)
        b = beta[None, :, None].double().expand(na, nb, na)
        g = alpha[None, None, :].double().expand(na, nb, na)
        wigner = so3.flat_wigner_from_angles(a, b, g, lmax).reshape(-1, so3.wigner_dim(lmax))  # (grid, M)
        qw = (_quadrature_weights(nb // 2) * nb**2 / na**2).double()  # per β
        weights = qw[None, :, None].expand(na, nb, na).reshape(-1)
        m = wigner.shape[1]
        self.register_buffer("to_grid_matrix", (wigner / m**0.5).to(dtype).T.contiguous(), persistent=False)  # (M, grid)
        self.register_buffer("from_grid_matrix", (wigner * weights[:, None] * m**0.5).to(dtype).contiguous(), persistent=False)  # (grid, M)
        self.act = normalize2mom(act)
        self.lmax, self.resolution = lmax, resolution

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        grid = x @ self.to_grid_matrix.to(x.dtype)
        return self.act(grid) @ self.from_grid_matrix.to(x.dtype)


class SO3NormActivation(nn.Module):
    """Exactly equivariant: every irrep copy v is mapped to ``v · σ(|v| + b) / |v|``.

    Parameters
    ----------
    lmax : int
        Band limit L.
    channels : int
        Number of SO(3) channels (the activation acts on (..., channels, M)).
    act : callable
        Scalar function of the norm (default sigmoid-weighted: ``torch.sigmoid``).
    """

    def __init__(self, lmax: int, act=torch.sigmoid):
        super().__init__()
        self.norm_act = NormActivation(so3_irreps(lmax), act, normalize=True, bias=True)
        self.lmax = lmax

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.norm_act(x)
