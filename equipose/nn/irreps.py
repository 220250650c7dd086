"""Irreps of the signals the equivariant layers carry (e3nn layout).

- A signal on S² band-limited to degree L is ``s2_irreps(L) = 1x0e + 1x1e + ... + 1xLe``:
  ``(L+1)²`` real spherical-harmonic coefficients.
- A signal on SO(3) band-limited to L is ``so3_irreps(L) = 1x0e + 3x1e + ... + (2L+1)xLe``:
  its Fourier coefficients, ``M = Σ_l (2l+1)²`` numbers laid out exactly like
  :func:`equipose.so3.flat_wigner` — block l is a (2l+1) × (2l+1) matrix flattened row-major,
  whose **row** is the e3nn multiplicity index and whose **column** is the irrep component m.

Rotations act on the **inner (column) index**: if the input of an equivariant layer is rotated
by g (S² coefficients ``c^l → D^l(g) c^l``), every block of its output becomes
``Ψ^l → Ψ^l D^l(g)ᵀ``, i.e. each row is multiplied by D^l(g). For a flat Wigner vector this is
``flat_wigner(R) → flat_wigner(R gᵀ)``.
"""

from __future__ import annotations

import torch
from e3nn import o3

from equipose import so3

__all__ = ["s2_irreps", "so3_irreps", "rotate_s2", "rotate_so3"]


def s2_irreps(lmax: int) -> o3.Irreps:
    """``1x0e + 1x1e + ... + 1x{lmax}e`` — S² harmonics up to lmax."""
    return o3.Irreps([(1, (l, 1)) for l in range(lmax + 1)])


def so3_irreps(lmax: int) -> o3.Irreps:
    """``1x0e + 3x1e + ... + (2·lmax+1)x{lmax}e`` — SO(3) Fourier coefficients up to lmax."""
    return o3.Irreps([(2 * l + 1, (l, 1)) for l in range(lmax + 1)])


def rotate_s2(coeffs: torch.Tensor, rotation: torch.Tensor) -> torch.Tensor:
    """Rotate S² coefficients (..., (L+1)²) by one rotation (3, 3): ``c^l → D^l(g) c^l``."""
    lmax = round(coeffs.shape[-1] ** 0.5) - 1
    blocks = so3.wigner_blocks(rotation.to(coeffs.dtype), lmax)
    parts = torch.split(coeffs, [2 * l + 1 for l in range(lmax + 1)], dim=-1)
    return torch.cat([p @ d.T for p, d in zip(parts, blocks)], dim=-1)


def rotate_so3(psi: torch.Tensor, rotation: torch.Tensor) -> torch.Tensor:
    """Rotate SO(3) coefficients (..., M) by one rotation (3, 3) on the inner index:
    ``Ψ^l → Ψ^l D^l(g)ᵀ``."""
    lmax = so3.lmax_from_wigner_dim(psi.shape[-1])
    blocks = so3.wigner_blocks(rotation.to(psi.dtype), lmax)
    parts = so3.split_wigner(psi, lmax)
    return torch.cat([(p @ d.T).flatten(-2) for p, d in zip(parts, blocks)], dim=-1)
