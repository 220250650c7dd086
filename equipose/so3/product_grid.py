"""The flat Wigner vectors of a product grid of Euler angles, factorised per angle.

On a product grid ``α_i × β_j × γ_k`` (e3nn's SO(3) quadrature grid is one) the flat Wigner
matrix ``W[(i, j, k), m] = flat_wigner_from_angles(α_i, β_j, γ_k)[m]`` never has to be held:
with ``D^l(α, β, γ) = Y(α) A^l(β) Y(γ)`` (``Y`` a rotation about y, :mod:`equipose.so3.wigner`),
every entry is a sum of four products ``φ_a(α) · c(β) · φ_c(γ)`` of one real Fourier mode of α,
one β-dependent factor and one Fourier mode of γ:

.. math::

    W[(i, j, k), m] = \\sum_{a, c} Φ[i, a]\\; K[m, j, a, c]\\; Φ[k, c],

with the 2L+1 real modes ``Φ[:, a] = (1, cos θ, …, cos Lθ, sin θ, …, sin Lθ)`` (a = |m|, or L + |m|
for a sine) and ``K`` nonzero on at most four (a, c) slots per coefficient m. Synthesising
``x @ Wᵀ`` therefore costs ``4 M`` products per β (K, stored slot-major below) and two small
matmuls with Φ per β, instead of ``M · N_α · N_γ`` per β; analysis is the transpose. This is
the separable SO(3) transform (α and γ are plain Fourier series) written in e3nn's real basis.

Conventions are those of :func:`equipose.so3.flat_wigner_from_angles`: e3nn Y-X-Y Euler angles,
the flat image2sphere layout of length ``M = Σ_l (2l+1)²``.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import torch

from ._checks import check_lmax, check_tensor
from .wigner import _tables, lmax_from_wigner_dim

__all__ = ["ProductGridFactors", "fourier_modes", "product_grid_factors", "score_coefficients", "score_at_angles",
           "score_on_product_grid"]


class ProductGridFactors(NamedTuple):
    """The β factor of the flat Wigner matrix of a product grid, slot-major and padded.

    Attributes
    ----------
    index : torch.Tensor
        (S, P) long, S = (2L+1)² slots ``s = a · (2L+1) + c``: the flat coefficients m that
        reach slot s (padding entries point at m = 0 and carry a zero coefficient).
    coeff : torch.Tensor
        (S, P, N_β): ``K[index[s, p], β, s]``, the β-dependent factor of each contribution.
    """

    index: torch.Tensor
    coeff: torch.Tensor


def fourier_modes(theta: torch.Tensor, lmax: int) -> torch.Tensor:
    """The 2L+1 real Fourier modes ``(1, cos θ, …, cos Lθ, sin θ, …, sin Lθ)`` of angles θ.

    Parameters
    ----------
    theta : torch.Tensor
        Shape (n,), radians.
    lmax : int
        Highest frequency L.

    Returns
    -------
    torch.Tensor
        Shape (n, 2L+1): column k is ``cos kθ`` for k ≤ L, column L + k is ``sin kθ``.
    """
    lmax = check_lmax(lmax)
    check_tensor(theta, "theta")
    if theta.dim() != 1:
        raise ValueError(f"`theta` must have shape (n,), got {tuple(theta.shape)}.")
    return _fourier_modes(theta, lmax)


@functools.lru_cache(maxsize=64)
def _frequencies(lmax: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    return torch.arange(lmax + 1, dtype=dtype, device=device)


def _fourier_modes(theta: torch.Tensor, lmax: int) -> torch.Tensor:
    """:func:`fourier_modes` of angles of any shape (..., ) → (..., 2L+1), unchecked (hot paths)."""
    kt = theta[..., None] * _frequencies(lmax, theta.dtype, theta.device)
    return torch.cat([torch.cos(kt), torch.sin(kt[..., 1:])], dim=-1)


def product_grid_factors(beta: torch.Tensor, lmax: int) -> ProductGridFactors:
    """Slot-major β factor K of the flat Wigner matrix on ``α × β × γ`` (any α and γ).

    ``flat_wigner_from_angles(α, β_j, γ)[m] = Σ_{a,c} φ_a(α) K[m, j, a, c] φ_c(γ)`` with
    ``φ = fourier_modes``, for every α and γ; K is returned slot by slot (see
    :class:`ProductGridFactors`).

    Parameters
    ----------
    beta : torch.Tensor
        Shape (N_β,), radians; the dtype of the result (build in float64 for exactness).
    lmax : int
        Degree L of the flat layout.

    Returns
    -------
    ProductGridFactors
        ``index`` (S, P) and ``coeff`` (S, P, N_β) with S = (2L+1)², P ≤ 4 (L+1).
    """
    lmax = check_lmax(lmax)
    check_tensor(beta, "beta")
    if beta.dim() != 1:
        raise ValueError(f"`beta` must have shape (N_β,), got {tuple(beta.shape)}.")
    t = _tables(lmax, beta.dtype, beta.device)
    q = torch.arange(lmax + 1, dtype=beta.dtype, device=beta.device)[:, None]
    feats = torch.cat([torch.cos(q * beta), torch.sin(q[1:] * beta)], dim=0)  # (2L+1, N_β)
    mid = t["beta_table_t"] @ feats  # (M, N_β): √(2l+1) A^l(β), the middle factor of D^l
    m_row, m_col = t["m_row"] - lmax, t["m_col"] - lmax  # m of each coefficient's row and column
    row_flip, col_flip = t["row_flip"], t["col_flip"]
    # D_ij = cos(m_i α) cos(m_j γ) A_ij − sin(m_i α) cos(m_j γ) A_σ(i)j
    #      + cos(m_i α) sin(m_j γ) A_iσ(j) − sin(m_i α) sin(m_j γ) A_σ(i)σ(j),   σ: m → −m
    # and cos(mθ) = φ_|m|, sin(mθ) = sign(m) φ_(L+|m|).
    cos_a, sin_a = m_row.abs(), lmax + m_row.abs()
    cos_c, sin_c = m_col.abs(), lmax + m_col.abs()
    sr, sc = torch.sign(m_row).to(beta.dtype), torch.sign(m_col).to(beta.dtype)
    one = torch.ones_like(sr)
    terms = (  # (α slot, γ slot, sign, source coefficient of A)
        (cos_a, cos_c, one, torch.arange(len(m_row), device=beta.device)),
        (sin_a, cos_c, -sr, row_flip),
        (cos_a, sin_c, sc, col_flip),
        (sin_a, sin_c, -sr * sc, row_flip[col_flip]),
    )
    f = 2 * lmax + 1
    slots, sources, values = [], [], []
    for a, c, sign, source in terms:
        keep = sign != 0  # sin(0 · θ) = 0: no term
        slots.append((a * f + c)[keep])
        sources.append(torch.arange(len(m_row), device=beta.device)[keep])
        values.append(sign[keep, None] * mid[source[keep]])
    slots, sources, values = torch.cat(slots), torch.cat(sources), torch.cat(values)
    order = torch.argsort(slots, stable=True)
    slots, sources, values = slots[order], sources[order], values[order]
    counts = torch.bincount(slots, minlength=f * f)
    width = int(counts.max())
    start = torch.cumsum(counts, 0) - counts
    position = torch.arange(len(slots), device=beta.device) - start[slots]
    index = torch.zeros(f * f, width, dtype=torch.long, device=beta.device)
    coeff = torch.zeros(f * f, width, beta.numel(), dtype=beta.dtype, device=beta.device)
    index[slots, position] = sources
    coeff[slots, position] = values
    return ProductGridFactors(index, coeff)


# --- the score ⟨Ψ̂, Ψ(R)⟩ of a flat Wigner vector as a trigonometric polynomial of the Euler angles ---

@functools.lru_cache(maxsize=16)
def _score_tables(lmax: int, dtype: torch.dtype, device: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
    """``index`` (S, P) and ``coeff`` (S, P, 2L+1): slot s = (a, c) of the α and γ modes, the
    coefficients m reaching it and their weights on the 2L+1 β modes ``fourier_modes(β)``.

    Built in float64 from :func:`product_grid_factors` at the 2L+1 angles ``β_j = 2πj/(2L+1)``,
    where the β modes form an invertible (2L+1)² matrix F: K(β_j) = B F[:, j], so B = K F⁻¹.
    """
    f = 2 * lmax + 1
    beta = torch.arange(f, dtype=torch.float64) * (2 * math.pi / f)
    factors = product_grid_factors(beta, lmax)
    modes = fourier_modes(beta, lmax)  # (f, f): [j, q]
    coeff = factors.coeff @ torch.linalg.inv(modes).T.contiguous()  # (S, P, f): Σ_j K[.., j] (F⁻¹)[j, q]
    return factors.index.to(device), coeff.to(device=device, dtype=dtype)


def score_coefficients(psi: torch.Tensor) -> torch.Tensor:
    """The Fourier coefficients of ``g ↦ ⟨Ψ̂, flat_wigner(g)⟩`` in the Euler angles of g.

    For e3nn's Y-X-Y angles (α, β, γ) of g,
    ``⟨Ψ̂, flat_wigner_from_angles(α, β, γ)⟩ = Σ_{a,q,c} C[a, q, c] φ_a(α) φ_q(β) φ_c(γ)``
    with ``φ = fourier_modes`` (degree L): a score of (2L+1)³ terms at any rotation, with no
    Wigner vector built (:func:`score_at_angles`, :func:`score_on_product_grid`).

    Parameters
    ----------
    psi : torch.Tensor
        (B, M) flat Wigner vectors (image2sphere layout), M = Σ_{l≤L} (2l+1)².

    Returns
    -------
    torch.Tensor
        (B, 2L+1, 2L+1, 2L+1): C[b, a, q, c] (α mode, β mode, γ mode).
    """
    check_tensor(psi, "psi")
    if psi.dim() != 2:
        raise ValueError(f"`psi` must have shape (B, M), got {tuple(psi.shape)}.")
    return _score_coefficients(psi, lmax_from_wigner_dim(psi.shape[-1]))


def _score_coefficients(psi: torch.Tensor, lmax: int) -> torch.Tensor:
    """:func:`score_coefficients` unchecked (hot paths)."""
    f = 2 * lmax + 1
    index, coeff = _score_tables(lmax, psi.dtype, psi.device)
    c = (psi[:, index, None] * coeff).sum(2)  # (B, S = a·f + c, q): Σ_p Ψ̂[index[s, p]] coeff[s, p, q]
    return c.view(-1, f, f, f).transpose(2, 3)  # (B, a, q, c)


def score_at_angles(coeffs: torch.Tensor, alpha: torch.Tensor, beta: torch.Tensor, gamma: torch.Tensor) -> torch.Tensor:
    """The score of :func:`score_coefficients` at per-image rotations.

    Parameters
    ----------
    coeffs : torch.Tensor
        (B, F, F, F), F = 2L+1.
    alpha, beta, gamma : torch.Tensor
        (B, n) e3nn Y-X-Y angles, radians.

    Returns
    -------
    torch.Tensor
        (B, n): ``⟨Ψ̂_b, flat_wigner_from_angles(α_bi, β_bi, γ_bi)⟩``.
    """
    b, f = coeffs.shape[0], coeffs.shape[1]
    lmax = (f - 1) // 2
    n = alpha.shape[1]
    fa, fb, fc = _fourier_modes(torch.stack([alpha, beta, gamma]), lmax).unbind(0)  # (B, n, F) each
    # Σ_q C[a, q, c] φ_q(β) → (B, n, a·c) (score_coefficients' storage is (B, a, c, q): a view)
    t = torch.bmm(fb, coeffs.transpose(2, 3).reshape(b, f * f, f).transpose(1, 2))
    ac = (fa[..., :, None] * fc[..., None, :]).view(b, n, f * f)
    return (t * ac).sum(-1)


def score_on_product_grid(coeffs: torch.Tensor, alpha: torch.Tensor, beta: torch.Tensor, gamma: torch.Tensor) -> torch.Tensor:
    """The score of :func:`score_coefficients` on a product grid of sphere points × γ.

    Parameters
    ----------
    coeffs : torch.Tensor
        (B, F, F, F), F = 2L+1.
    alpha, beta : torch.Tensor
        (P,) the sphere points' angles, radians.
    gamma : torch.Tensor
        (T,) radians.

    Returns
    -------
    torch.Tensor
        (B, P, T): the score at (α_p, β_p, γ_t).
    """
    lmax = (coeffs.shape[1] - 1) // 2
    fa, fb = _fourier_modes(alpha, lmax), _fourier_modes(beta, lmax)
    sphere = (fa[:, :, None] * fb[:, None, :]).flatten(1)  # (P, a·q)
    return _score_on_product_modes(coeffs, sphere, _fourier_modes(gamma, lmax))


def _score_on_product_modes(coeffs: torch.Tensor, sphere: torch.Tensor, gamma_modes: torch.Tensor) -> torch.Tensor:
    """:func:`score_on_product_grid` from the sphere points' α·β mode products (P, F²) and the
    γ modes (T, F): (B, P, T)."""
    b, f = coeffs.shape[0], coeffs.shape[1]
    u = torch.einsum("baqc,tc->baqt", coeffs, gamma_modes).reshape(b, f * f, -1)  # (B, a·q, T)
    return sphere @ u
