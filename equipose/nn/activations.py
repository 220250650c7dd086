"""Nonlinearities for signals on SO(3) (Fourier coefficients in ``so3_irreps(L)``).

- :class:`SO3GridActivation` — the paper's (e3nn ``SO3Activation``): synthesise the signal on
  e3nn's SO(3) quadrature grid, apply a pointwise function, analyse back. Same grid, quadrature
  and normalisation as ``e3nn.nn.SO3Activation`` (tested equal), computed by the separable
  transform of :mod:`equipose.so3.product_grid` instead of the grid's dense Wigner matrix
  (14.5× faster at resolution 10; ``transform="flat"`` keeps the dense one). It is only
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

    The grid is e3nn's product grid ``α × β × γ`` (``s2_grid`` β and α, γ = α) with e3nn's
    quadrature weights, so the result is ``e3nn.nn.SO3Activation``'s. Two exact ways of
    computing the same transforms:

    - ``transform="separable"`` (default): synthesis ``x → G[β, a, c] = Σ_m x_m K[m, β, a, c]``
      (at most four slots per coefficient, :func:`equipose.so3.product_grid_factors`), then
      ``Φ_α G Φ_γᵀ`` with the 2L+1 real Fourier modes of α and γ; analysis is its transpose
      with the quadrature weights. ``S·P·N_β + N_β·(2L+1)·N_α·(2L+1+N_α)`` multiply-adds per
      signal and direction (S = (2L+1)² slots of width P ≤ 4L) instead of ``M·N_α·N_β·N_γ``:
      17× fewer at L = 6, resolution 6, and 23× fewer at resolution 10.
    - ``transform="flat"``: the (M, grid) Wigner matrix and its weighted transpose, one matmul
      each (the reference the separable path is tested against).

    Parameters
    ----------
    lmax : int
        Band limit L of input and output.
    resolution : int
        e3nn SO(3) grid resolution: ``2·res`` values of β and ``4·res`` of α and γ.
    act : callable
        Pointwise function, normalised to unit second moment (``e3nn.math.normalize2mom``).
    dtype : torch.dtype
        Storage of the grid tables (built in float64); float64 for exactness tests.
    transform : {"separable", "flat"}
        How the grid transforms are computed (same numbers to float rounding).

    Shapes
    ------
    (..., M) → (..., M). The grid signal in between is (..., N_β, N_α, N_γ) (separable) or
    (..., N_α · N_β · N_γ) α-major (flat); ``grid_shape`` is (N_β, N_α, N_γ) for both.
    """

    TRANSFORMS = ("separable", "flat")

    def __init__(self, lmax: int, resolution: int = 10, act=torch.relu, dtype: torch.dtype = torch.float32,
                 transform: str = "separable"):
        super().__init__()
        if transform not in self.TRANSFORMS:
            raise ValueError(f"SO3GridActivation: unknown transform {transform!r}; choose one of {', '.join(self.TRANSFORMS)}.")
        nb, na = 2 * resolution, 4 * resolution
        beta, alpha = s2_grid(nb, na)
        alpha, beta = alpha.double(), beta.double()
        m = so3.wigner_dim(lmax)
        qw = (_quadrature_weights(nb // 2) * nb**2 / na**2).double()  # per β
        if transform == "flat":
            a = alpha[:, None, None].expand(na, nb, na)
            b = beta[None, :, None].expand(na, nb, na)
            g = alpha[None, None, :].expand(na, nb, na)
            wigner = so3.flat_wigner_from_angles(a, b, g, lmax).reshape(-1, m)  # (grid, M)
            weights = qw[None, :, None].expand(na, nb, na).reshape(-1)
            self.register_buffer("to_grid_matrix", (wigner / m**0.5).to(dtype).T.contiguous(), persistent=False)  # (M, grid)
            self.register_buffer("from_grid_matrix", (wigner * weights[:, None] * m**0.5).to(dtype).contiguous(), persistent=False)  # (grid, M)
        else:
            factors = so3.product_grid_factors(beta, lmax)
            modes = so3.fourier_modes(alpha, lmax)  # (N_α, 2L+1); γ takes the same values
            self.register_buffer("slot_index", factors.index.reshape(-1), persistent=False)  # (S·P,)
            self.register_buffer("to_slots", (factors.coeff / m**0.5).to(dtype).contiguous(), persistent=False)  # (S, P, N_β)
            self.register_buffer("from_slots", (factors.coeff * qw * m**0.5).to(dtype).contiguous(), persistent=False)
            self.register_buffer("modes", modes.to(dtype).contiguous(), persistent=False)  # (N_α, 2L+1)
        self.act = normalize2mom(act)
        self.lmax, self.resolution, self.transform = lmax, resolution, transform
        self.grid_shape = (nb, na, na)

    def to_grid(self, x: torch.Tensor) -> torch.Tensor:
        """Synthesis ``(..., M) → (..., N_β, N_α, N_γ)`` (separable) or ``(..., grid)`` (flat).

        The separable result is a permuted view of an (N_α, N_γ, N_β, n) buffer: every step is
        one large matmul (or a batched one over slots or α), and :meth:`from_grid` reads that
        layout back without a copy.
        """
        if self.transform == "flat":
            return x @ self.to_grid_matrix.to(x.dtype)
        lead, m = x.shape[:-1], x.shape[-1]
        (s, p, nb), (na, f) = self.to_slots.shape, self.modes.shape
        modes = self.modes.to(x.dtype)
        cols = x.reshape(-1, m).T.contiguous()  # (M, n): rows gather 10× faster than columns
        n = cols.shape[1]
        gathered = cols.index_select(0, self.slot_index).reshape(s, p, n)
        slots = torch.bmm(self.to_slots.to(x.dtype).transpose(1, 2), gathered)  # (S, N_β, n): G[a, c, β]
        alpha = (modes @ slots.reshape(f, f * nb * n)).reshape(na, f, nb * n)  # Σ_a φ_a(α)
        grid = torch.matmul(modes, alpha)  # (N_α, N_γ, N_β · n): Σ_c φ_c(γ)
        return grid.reshape(na, na, nb, *lead).permute(*range(3, 3 + len(lead)), 2, 0, 1)

    def from_grid(self, signal: torch.Tensor, scale: float = 1.0) -> torch.Tensor:
        """Analysis with the quadrature weights: ``(..., N_β, N_α, N_γ) → (..., M)`` (separable),
        ``(..., grid) → (..., M)`` (flat); the result times ``scale`` (folded into the tables)."""
        if self.transform == "flat":
            return signal @ (self.from_grid_matrix.to(signal.dtype) * scale)
        lead = signal.shape[:-3]
        (s, p, nb), (na, f) = self.from_slots.shape, self.modes.shape
        modes = self.modes.to(signal.dtype)
        k = len(lead)
        grid = signal.permute(k + 1, k + 2, k, *range(k)).reshape(na, na, -1)  # (N_α, N_γ, N_β · n)
        n = grid.shape[2] // nb
        gamma = torch.matmul(modes.T, grid)  # (N_α, 2L+1, N_β · n): Σ_γ φ_c(γ)
        slots = (modes.T @ gamma.reshape(na, f * nb * n)).reshape(s, nb, n)  # Σ_α φ_a(α)
        parts = torch.bmm(self.from_slots.to(signal.dtype) * scale, slots).reshape(s * p, n)  # (S·P, n)
        m = so3.wigner_dim(self.lmax)
        out = parts.new_zeros(m, n).index_add(0, self.slot_index, parts)  # (M, n)
        return out.T.reshape(*lead, m)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # act = normalize2mom(f) is f(·)·cst; from_grid is linear, so cst scales its small table
        # instead of every grid value.
        scale = 1.0 if self.act._is_id else self.act.cst
        return self.from_grid(self.act.f(self.to_grid(x)), scale)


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
