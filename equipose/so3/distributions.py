"""Distributions over SO(3) from predicted Wigner coefficients.

The predicted distribution is the softmax of the scores ``⟨Ψ̂, flat_wigner(g)⟩`` over a grid
``{g_i}`` (the paper, after image2sphere). As density on SO(3) (IPDF's convention, total volume
π²), a grid cell of probability p has density ``p · N / π²``; a uniform distribution has
log-density ``−2 ln π ≈ −2.29`` everywhere.

The SYMSOL log-likelihood (IPDF) of a ground truth R is the log-density of the grid cell whose
point is nearest to R (:func:`equipose.so3.nearest_grid_index`), ``log(p(nearest(R)) · N / π²)``;
for a set of equivalent ground truths (symmetric objects) it is averaged over the set.
"""

from __future__ import annotations

import math

import torch

from ._checks import check_rotations
from ._grid_wigner import GridSpec, GridWigner
from .grids import nearest_grid_index
from .readout import _check_psi
from .wigner import flat_wigner

__all__ = ["grid_logits", "grid_probabilities", "grid_logsumexp", "log_likelihood"]


def grid_logits(psi: torch.Tensor, grid: GridSpec, *, chunk_size: int = 65536) -> torch.Tensor:
    """Scores ``⟨Ψ̂, flat_wigner(g)⟩`` of every grid point.

    Parameters
    ----------
    psi : torch.Tensor
        Shape (B, M).
    grid : int, (N, 3, 3) tensor or SO3Grid
        SO(3) HEALPix level or explicit rotations.

    Returns
    -------
    torch.Tensor
        Shape (B, N) — this holds B · N numbers; for large grids use
        :func:`grid_logsumexp` or the readouts, which stream over the grid.
    """
    lmax = _check_psi(psi, None)
    gw = GridWigner(grid, lmax, psi.dtype, psi.device)
    return torch.cat([psi @ w.T for _, w in gw.chunks(chunk_size)], dim=1)


def grid_probabilities(psi: torch.Tensor, grid: GridSpec, *, chunk_size: int = 65536) -> torch.Tensor:
    """Softmax of :func:`grid_logits` over the grid, shape (B, N); rows sum to 1."""
    return torch.softmax(grid_logits(psi, grid, chunk_size=chunk_size), dim=1)


def grid_logsumexp(psi: torch.Tensor, grid: GridSpec, *, chunk_size: int = 65536) -> torch.Tensor:
    """``log Σ_i exp⟨Ψ̂, D(g_i)⟩`` over the grid, streamed in chunks; shape (B,)."""
    lmax = _check_psi(psi, None)
    return _logsumexp(psi, GridWigner(grid, lmax, psi.dtype, psi.device), chunk_size)


def _logsumexp(psi: torch.Tensor, gw: GridWigner, chunk_size: int) -> torch.Tensor:
    total = psi.new_full((psi.shape[0],), -math.inf)
    for _, w in gw.chunks(chunk_size):
        total = torch.logaddexp(total, torch.logsumexp(psi @ w.T, dim=1))
    return total


def log_likelihood(
    psi: torch.Tensor, rotations: torch.Tensor, grid: GridSpec = 5, *, n_equiv: torch.Tensor | None = None,
    chunk_size: int = 65536,
) -> torch.Tensor:
    """IPDF log-likelihood of ground-truth rotations under the grid distribution of Ψ̂.

    ``log p(R) = s(nearest(R)) − logsumexp_i s(g_i) + log(N / π²)`` with
    ``s(g) = ⟨Ψ̂, flat_wigner(g)⟩``; for a set of equivalent rotations, the mean over the set.

    Parameters
    ----------
    psi : torch.Tensor
        Shape (B, M).
    rotations : torch.Tensor
        Ground truths, shape (B, 3, 3), or sets of equivalent ground truths (B, K, 3, 3).
    grid : int, (N, 3, 3) tensor or SO3Grid
        The evaluation grid (IPDF and the paper: HEALPix level 5).
    n_equiv : torch.Tensor, optional
        (B,) sizes of padded sets: only the first ``n_equiv[b]`` rotations of row b count.

    Returns
    -------
    torch.Tensor
        Shape (B,), natural log of a density on SO(3) (uniform: −2 ln π).
    """
    lmax = _check_psi(psi, None)
    check_rotations(rotations)
    if rotations.dim() == 3:
        rotations = rotations[:, None]
    if rotations.dim() != 4 or rotations.shape[0] != psi.shape[0]:
        raise ValueError(
            f"`rotations` must have shape ({psi.shape[0]}, 3, 3) or ({psi.shape[0]}, K, 3, 3) to match `psi`, "
            f"got {tuple(rotations.shape)}."
        )
    gw = GridWigner(grid, lmax, psi.dtype, psi.device)  # built (and validated) once
    grid = gw.level if gw.rotations is None else gw.rotations  # as validated by GridWigner
    idx = nearest_grid_index(rotations, grid, chunk_size=chunk_size)  # (B, K)
    nearest = gw.rotations_at(idx)  # (B, K, 3, 3)
    score = torch.einsum("bm,bkm->bk", psi, flat_wigner(nearest, lmax))
    log_z = _logsumexp(psi, gw, chunk_size)
    log_p = score - log_z[:, None] + math.log(gw.size / math.pi**2)
    if n_equiv is None:
        return log_p.mean(dim=1)
    valid = torch.arange(log_p.shape[1], device=log_p.device)[None] < n_equiv.to(log_p.device)[:, None]
    return (log_p * valid).sum(dim=1) / valid.sum(dim=1)
