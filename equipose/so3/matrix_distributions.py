"""Densities on SO(3) with a 3×3 matrix parameter A: matrix Fisher and rotation Laplace.

Both depend on a rotation R only through ``tr(AᵀR)`` and are built on the **proper SVD**
``A = U S Vᵀ`` with ``det U = det V = +1`` and ``S = diag(s₁, s₂, s₃)``, ``s₁ ≥ s₂ ≥ |s₃|``
(the sign of the smallest singular value is flipped when ``det A < 0``). Their mode is
``U Vᵀ`` and ``tr(S) − tr(AᵀR) ≥ 0`` vanishes there.

- **Matrix Fisher** (Mohlin, Sullivan & Bianchi, NeurIPS 2020, after Khatri & Mardia 1977):
  ``p(R) = exp(tr(AᵀR)) / c(A)``.
- **Rotation Laplace** (Yin, Wang, Wang & Chen, ICLR 2023):
  ``p(R) = exp(−√t) / (√t · F(A))`` with ``t = tr(S − AᵀR)``.

Normalising constants. With ``Q = UᵀRV`` (Haar-distributed when R is) written as a rotation by
θ about the unit axis n, ``t = 2 sin²(θ/2) · nᵀKn`` with ``K = diag(s₂+s₃, s₁+s₃, s₁+s₂)``, and
the normalised Haar measure is ``(1 − cos θ)/π dθ · dn/(4π)``. Both constants are therefore
integrals over θ ∈ [0, π] and the unit sphere, computed here by a product Gauss-Legendre rule:
θ = π x² (nodes packed towards the mode, where a concentrated density lives) and, by the
integrand's symmetry under n ↦ −n and each sign flip, one octant of the sphere in (cos φ, ψ).
In these variables the rotation-Laplace integrand ``(2/π) sin(θ/2) e^{−a sin(θ/2)} / a``
(``a = √(2 nᵀKn)``) is smooth: its 1/√t singularity at the mode cancels against the measure.
The error of the default rule (64 × 24 × 24 nodes), measured in
``tests/so3/test_matrix_distributions.py``: against scipy's adaptive quadrature of the
matrix-Fisher Bessel formula (Mohlin et al., eq. 12), |Δ log c| ≤ 2e-15 for s ≤ 300 and 9e-8 at
s = (3000, 3000, 3000); against scipy's ``tplquad`` of the rotation-Laplace normaliser over Euler
angles, |Δ log F| ≤ 2e-11 (s ≤ 4); doubling both node counts changes log F by < 1e-14 at
s = 40. Both densities integrate to 1 within 1e-4 in exponential coordinates about their mode
and within 1e-3 on the level-4 HEALPix grid where that grid resolves them.

Densities are with respect to IPDF's measure on SO(3), of total volume π² (the uniform density
is 1/π², log-density −2 ln π ≈ −2.29), so that their log-likelihoods compare with
:func:`equipose.so3.log_likelihood` of the grid distributions (the SYMSOL protocol).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import torch

from ._checks import check_rotations, check_tensor

__all__ = [
    "proper_svd", "matrix_mode",
    "matrix_fisher_log_normalizer", "matrix_fisher_log_density",
    "rotation_laplace_log_normalizer", "rotation_laplace_log_density",
]

LOG_VOLUME = 2.0 * math.log(math.pi)  # log π², the SO(3) volume of IPDF's measure


def proper_svd(a: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``A = U diag(s) Vᵀ`` with U, V rotations and ``s₁ ≥ s₂ ≥ |s₃|``.

    Parameters
    ----------
    a : torch.Tensor
        Shape (..., 3, 3).

    Returns
    -------
    u : (..., 3, 3), s : (..., 3), v : (..., 3, 3)
        Gradients flow through ``s`` (the densities' normalisers depend on A only through it);
        the sign fix of U and V is piecewise constant.
    """
    check_tensor(a, "A", (3, 3))
    work = a.float() if a.dtype in (torch.float16, torch.bfloat16) else a
    u, s, vh = torch.linalg.svd(work)
    v = vh.transpose(-1, -2)
    with torch.no_grad():  # U diag(1, 1, det U), V diag(1, 1, det V), S diag(1, 1, det U · det V)
        du, dv = torch.sign(torch.linalg.det(u)), torch.sign(torch.linalg.det(v))
        one = torch.ones_like(du)
        flip_u, flip_v = (torch.stack([one, one, d], dim=-1) for d in (du, dv))  # (..., 3)
    return u * flip_u[..., None, :], s * flip_u * flip_v, v * flip_v[..., None, :]


def matrix_mode(a: torch.Tensor) -> torch.Tensor:
    """The mode ``U Vᵀ`` (..., 3, 3) of both densities (the rotation nearest to A)."""
    u, _, v = proper_svd(a)
    return u @ v.transpose(-1, -2)


@functools.lru_cache(maxsize=8)
def _rule(n_theta: int, n_sphere: int):
    """Nodes and weights of the product rule: (θ, wθ), and octant directions n (P, 3) with weights."""
    x, wx = np.polynomial.legendre.leggauss(n_theta)
    x, wx = (x + 1) / 2, wx / 2  # on [0, 1]
    theta, w_theta = math.pi * x**2, wx * 2 * math.pi * x  # θ = π x²
    c, wc = np.polynomial.legendre.leggauss(n_sphere)
    c, wc = (c + 1) / 2, wc / 2  # cos φ on [0, 1]
    p, wp = np.polynomial.legendre.leggauss(n_sphere)
    p, wp = (p + 1) * math.pi / 4, wp * math.pi / 4  # ψ on [0, π/2]
    sin_phi = np.sqrt(1 - c**2)
    n = np.stack([np.outer(sin_phi, np.cos(p)), np.outer(sin_phi, np.sin(p)), np.outer(c, np.ones_like(p))], -1).reshape(-1, 3)
    w_n = np.outer(wc, wp).reshape(-1) / (math.pi / 2)  # the octant's area is π/2: weights sum to 1
    return theta, w_theta, n, w_n


def _directional(s: torch.Tensor, n_sphere: int, n_theta: int):
    """θ nodes/weights and a = nᵀKn for every octant direction: (T,), (T,), (..., P), (P,)."""
    theta, w_theta, n, w_n = _rule(n_theta, n_sphere)
    kw = dict(dtype=s.dtype, device=s.device)
    s1, s2, s3 = s.unbind(-1)
    k = torch.stack([s2 + s3, s1 + s3, s1 + s2], dim=-1).clamp_min(0.0)  # (..., 3), ≥ 0 for proper s
    quad = k @ torch.as_tensor(n**2, **kw).T  # (..., P): nᵀKn
    return torch.as_tensor(theta, **kw), torch.as_tensor(w_theta, **kw), quad, torch.as_tensor(w_n, **kw)


def matrix_fisher_log_normalizer(s: torch.Tensor, *, n_sphere: int = 24, n_theta: int = 64) -> torch.Tensor:
    """``log c(S)``, ``c = ∫ exp(tr(S Q)) dQ`` over the normalised Haar measure.

    Parameters
    ----------
    s : torch.Tensor
        Proper singular values (..., 3) (:func:`proper_svd`).
    n_sphere, n_theta : int
        Nodes of the product Gauss-Legendre rule (module docstring).

    Returns
    -------
    torch.Tensor
        Shape (...); ``c(0) = 1`` (log 0) and ``log c ≈ tr S`` for large s.
    """
    check_tensor(s, "s", (3,))
    theta, w_theta, quad, w_n = _directional(s, n_sphere, n_theta)
    sin2 = torch.sin(theta / 2) ** 2  # (T,)
    # ∫ exp(−t) with t = 2 sin²(θ/2) nᵀKn, measure (1 − cos θ)/π = 2 sin²(θ/2)/π
    log_terms = (-2 * sin2[:, None] * quad[..., None, :]  # (..., T, P)
                 + torch.log(2 * sin2 / math.pi * w_theta)[:, None] + torch.log(w_n)[None])
    log_terms = torch.nan_to_num(log_terms, neginf=-torch.inf)  # θ = 0 node has weight 0 (never hit by Gauss nodes)
    return s.sum(-1) + torch.logsumexp(log_terms.flatten(-2), dim=-1)


def rotation_laplace_log_normalizer(s: torch.Tensor, *, n_sphere: int = 24, n_theta: int = 64,
                                    eps: float = 1e-12) -> torch.Tensor:
    """``log F(S)``, ``F = ∫ exp(−√t)/√t dQ``, ``t = tr(S − S Q)``, normalised Haar measure.

    Parameters
    ----------
    s : torch.Tensor
        Proper singular values (..., 3).

    Returns
    -------
    torch.Tensor
        Shape (...). Infinite for S = 0 (the 1/√t factor is then not integrable); finite for
        every S with at most one zero in K = (s₂+s₃, s₁+s₃, s₁+s₂).
    """
    check_tensor(s, "s", (3,))
    theta, w_theta, quad, w_n = _directional(s, n_sphere, n_theta)
    a = torch.sqrt(2 * quad.clamp_min(eps))  # (..., P)
    half = torch.sin(theta / 2)  # (T,)
    # measure 2 sin²(θ/2)/π times exp(−a sin(θ/2)) / (a sin(θ/2))  =  (2/π) sin(θ/2) e^{−a sin(θ/2)} / a
    log_terms = (-a[..., None, :] * half[:, None] - torch.log(a)[..., None, :]
                 + torch.log(2 / math.pi * half * w_theta)[:, None] + torch.log(w_n)[None])
    return torch.logsumexp(log_terms.flatten(-2), dim=-1)


def _trace_at(a: torch.Tensor, rotations: torch.Tensor) -> torch.Tensor:
    """tr(AᵀR) for A (B, 3, 3) and R (B, K, 3, 3) → (B, K)."""
    return torch.einsum("bij,bkij->bk", a, rotations)


def _check_pair(a: torch.Tensor, rotations: torch.Tensor) -> torch.Tensor:
    check_tensor(a, "A", (3, 3))
    if a.dim() != 3:
        raise ValueError(f"`A` must have shape (B, 3, 3), got {tuple(a.shape)}.")
    check_rotations(rotations)
    rots = rotations[:, None] if rotations.dim() == 3 else rotations
    if rots.dim() != 4 or rots.shape[0] != a.shape[0]:
        raise ValueError(f"`rotations` must have shape ({a.shape[0]}, 3, 3) or ({a.shape[0]}, K, 3, 3) to match `A`, "
                         f"got {tuple(rotations.shape)}.")
    return rots.to(a.dtype)


def matrix_fisher_log_density(a: torch.Tensor, rotations: torch.Tensor, **rule) -> torch.Tensor:
    """``log p(R) = tr(AᵀR) − log c(A) − log π²`` (IPDF's measure).

    Parameters
    ----------
    a : torch.Tensor
        (B, 3, 3) parameters.
    rotations : torch.Tensor
        (B, 3, 3) or (B, K, 3, 3).

    Returns
    -------
    torch.Tensor
        (B,) or (B, K), matching ``rotations``.
    """
    rots = _check_pair(a, rotations)
    _, s, _ = proper_svd(a)
    out = _trace_at(a, rots) - matrix_fisher_log_normalizer(s, **rule)[:, None] - LOG_VOLUME
    return out[:, 0] if rotations.dim() == 3 else out


def rotation_laplace_log_density(a: torch.Tensor, rotations: torch.Tensor, *, eps: float = 1e-8, **rule) -> torch.Tensor:
    """``log p(R) = −√t − ½ log t − log F(A) − log π²``, ``t = tr(S) − tr(AᵀR)`` clamped at
    ``eps`` (the density is infinite at the mode itself).

    Shapes as :func:`matrix_fisher_log_density`.
    """
    rots = _check_pair(a, rotations)
    _, s, _ = proper_svd(a)
    t = (s.sum(-1)[:, None] - _trace_at(a, rots)).clamp_min(eps)
    out = -torch.sqrt(t) - 0.5 * torch.log(t) - rotation_laplace_log_normalizer(s, **rule)[:, None] - LOG_VOLUME
    return out[:, 0] if rotations.dim() == 3 else out
