"""Chunked access to the flat Wigner vectors of an SO(3) grid.

The readouts and distributions never hold the (N, M) matrix of a large grid unless the caller
passes it: they walk the grid in chunks of ``chunk_size`` rotations, so that their working
memory is ``O(chunk_size · M)`` whatever N is. A grid is given as

- an ``int``: the SO(3) HEALPix level (0..6), generated chunk by chunk from indices;
- a ``(N, 3, 3)`` tensor of rotations;
- an :class:`~equipose.so3.grids.SO3Grid`;
- a precomputed ``(N, M)`` tensor of flat Wigner vectors (the paper's way: fast, N · M floats).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Union

import torch

from ._checks import MAX_GRID_LEVEL, check_level, check_positive_int, check_rotations
from .grids import SO3Grid, _ring_s2_angles
from .rotations import angles_to_matrix
from .wigner import _flat_wigner_from_angles, flat_wigner, wigner_dim

GridSpec = Union[int, torch.Tensor, SO3Grid]


class GridWigner:
    """A grid of rotations whose flat Wigner vectors are produced in chunks.

    Parameters
    ----------
    grid : int, torch.Tensor or SO3Grid
        HEALPix level, rotations (N, 3, 3), or an SO3Grid.
    lmax : int
        Degree of the flat vectors.
    dtype, device :
        Of the produced vectors.
    grid_wigner : torch.Tensor, optional
        Precomputed (N, M) flat Wigner vectors of the grid.
    """

    def __init__(self, grid: GridSpec, lmax: int, dtype: torch.dtype, device: torch.device,
                 grid_wigner: torch.Tensor | None = None):
        self.lmax, self.dtype, self.device = lmax, dtype, device
        self.level: int | None = None
        self.rotations: torch.Tensor | None = None
        if isinstance(grid, SO3Grid):  # HEALPix grids are generated from indices, chunk by chunk
            grid = grid.level if grid.kind == "healpix" else grid.rotations
        if isinstance(grid, torch.Tensor):
            check_rotations(grid, "grid")
            if grid.dim() != 3:
                raise ValueError(f"`grid` must be rotations of shape (N, 3, 3), got {tuple(grid.shape)}.")
            self.rotations = grid
            self.size = grid.shape[0]
        else:
            self.level = check_level(grid, "grid", high=MAX_GRID_LEVEL)
            self.size = 72 * 8**self.level
        self.grid_wigner = grid_wigner
        if grid_wigner is not None:
            # shape only: a value scan of an N × M matrix (4 GiB at level 5) per call would
            # cost more than the readout itself
            if not isinstance(grid_wigner, torch.Tensor) or grid_wigner.shape[1:] != (wigner_dim(lmax),):
                raise ValueError(f"`grid_wigner` must be a tensor of shape (N, {wigner_dim(lmax)}) for lmax={lmax}.")
            if grid_wigner.shape[0] != self.size:
                raise ValueError(f"`grid_wigner` has {grid_wigner.shape[0]} rows but the grid has {self.size} rotations.")

    def rotations_at(self, index: torch.Tensor) -> torch.Tensor:
        """Rotations (..., 3, 3) of grid points by flat index."""
        if self.rotations is not None:
            return self.rotations.to(self.device)[index.to(self.device)].to(self.dtype)
        a, b, g = self._angles(index.reshape(-1).cpu())
        return angles_to_matrix(a, b, g).reshape(*index.shape, 3, 3).to(self.dtype).to(self.device)

    def _angles(self, index: torch.Tensor):
        alpha, beta = _ring_s2_angles(self.level)
        npix = alpha.shape[0]
        pix, tilt = index % npix, index // npix
        return alpha[pix], beta[pix], tilt.to(torch.float64) * (2 * math.pi / (6 * 2**self.level))

    def chunks(self, chunk_size: int) -> Iterator[tuple[int, torch.Tensor]]:
        """Yield ``(start, w)`` with ``w`` the (c, M) flat Wigner vectors of grid points
        ``start .. start + c − 1``."""
        chunk_size = check_positive_int(chunk_size, "chunk_size")
        for start in range(0, self.size, chunk_size):
            stop = min(start + chunk_size, self.size)
            if self.grid_wigner is not None:
                w = self.grid_wigner[start:stop].to(device=self.device, dtype=self.dtype)
            elif self.rotations is not None:
                w = flat_wigner(self.rotations[start:stop].to(device=self.device, dtype=self.dtype), self.lmax)
            else:
                a, b, g = (x.to(device=self.device, dtype=self.dtype) for x in self._angles(torch.arange(start, stop)))
                w = _flat_wigner_from_angles(a, b, g, self.lmax)
            yield start, w


