"""Real Wigner-D matrices and the flat Wigner-D coefficient vector.

Conventions
-----------
- Real basis of e3nn: degree-l components indexed by ``m = -l..l`` (index ``i = m + l``);
  for l = 1 the components are (x, y, z), so ``D¹(R) = R``.
- ``D^l(α, β, γ) = exp(α X_y) exp(β X_x) exp(γ X_y)``, the same matrices as
  :func:`e3nn.o3.wigner_D` for e3nn's Y-X-Y Euler angles (:func:`equipose.so3.angles_to_matrix`).
- The representation acts on the left: ``D(R₁ R₂) = D(R₁) D(R₂)``, ``D(R⁻¹) = D(R)ᵀ``, and
  spherical harmonics transform as ``Y^l(R x) = D^l(R) Y^l(x)``.
- **Flat layout** (image2sphere's ``flat_wigner``): the concatenation over ``l = 0..lmax`` of
  ``√(2l+1) · D^l(R)`` flattened row-major (row index = output component, column index =
  input component). The vector has length ``M = Σ_l (2l+1)² = (L+1)(2L+1)(2L+3)/3``
  (455 for L = 6) and squared norm M.

Implementation
--------------
e3nn builds ``D^l`` from three ``matrix_exp`` calls. Here the rotations about y are written in
closed form — in the real basis ``exp(θ X_y)`` has ``cos(mθ)`` on the diagonal and ``−sin(mθ)``
at ``(m, −m)`` — and the rotation about x is ``J exp(β X_y) Jᵀ`` with the fixed matrix
``J = D^l(R_z(−π/2))``. The middle factor is therefore one matrix product of the features
``[cos kβ, sin kβ]`` with a precomputed table, and the outer factors are elementwise products
with ``cos(mα), sin(mα)`` and ``cos(mγ), sin(mγ)``. The tables are built once per
(lmax, dtype, device) in float64 and cached.
"""

from __future__ import annotations

import functools
import math

import torch
from e3nn import o3

from ._checks import check_lmax, check_rotations, check_tensor
from .rotations import _matrix_to_angles, project_to_so3

__all__ = [
    "wigner_dim",
    "lmax_from_wigner_dim",
    "flat_wigner",
    "flat_wigner_from_angles",
    "wigner_blocks",
    "split_wigner",
    "rotation_from_wigner",
    "spherical_harmonics_alpha_beta",
]

_CHUNK = 2048  # rotations per chunk: keeps the (M, chunk) temporaries in cache
_SMALL = 256  # below this many rotations per chunk, fewer larger ops beat the blockwise loop


def wigner_dim(lmax: int) -> int:
    """Length ``M = Σ_{l=0..lmax} (2l+1)²`` of the flat Wigner vector (455 for lmax = 6)."""
    lmax = check_lmax(lmax)
    return (lmax + 1) * (2 * lmax + 1) * (2 * lmax + 3) // 3


def lmax_from_wigner_dim(dim: int, name: str = "psi") -> int:
    """Inverse of :func:`wigner_dim`; raises ``ValueError`` naming ``name`` if ``dim`` is no
    such length."""
    lmax = 0
    while wigner_dim(lmax) < dim:
        lmax += 1
    if wigner_dim(lmax) != dim:
        raise ValueError(
            f"`{name}` must have a last dimension Σ_(l≤L) (2l+1)² (1, 10, 35, 84, 165, 286, 455, ...); got {dim}."
        )
    return lmax


def _so3_generators_f64(l: int) -> torch.Tensor:
    """e3nn's real-basis generators (X_x, X_y, X_z) of degree l, built in float64, (3, d, d).

    e3nn builds them in the default dtype; float32 generators limit D to ~1e-6 accuracy.
    """
    previous = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)
    try:
        return o3.so3_generators(l).to(torch.float64)
    finally:
        torch.set_default_dtype(previous)


@functools.lru_cache(maxsize=None)
def _tables_f64(lmax: int) -> dict[str, torch.Tensor]:
    """Index maps and the β table of the flat layout, float64 on the CPU."""
    m_row, m_col, row_flip, col_flip, blocks = [], [], [], [], []
    offset = 0
    for l in range(lmax + 1):
        d = 2 * l + 1
        m = torch.arange(-l, l + 1)
        idx = torch.arange(d * d).reshape(d, d) + offset
        m_row.append(m[:, None].expand(d, d).reshape(-1))
        m_col.append(m[None, :].expand(d, d).reshape(-1))
        row_flip.append(idx.flip(0).reshape(-1))
        col_flip.append(idx.flip(1).reshape(-1))
        # J = D^l(R_z(-π/2)) maps rotations about y to rotations about x.
        jmat = torch.linalg.matrix_exp(-math.pi / 2 * _so3_generators_f64(l)[2])
        # A(β) = J exp(β X_y) Jᵀ = Σ_q cos(qβ) C_q + sin(qβ) S_q
        table = torch.zeros(2 * lmax + 1, d, d, dtype=torch.float64)
        for k in range(d):
            mk = k - l
            q = abs(mk)
            table[q] += torch.outer(jmat[:, k], jmat[:, k])
            if mk != 0:
                table[lmax + q] -= math.copysign(1.0, mk) * torch.outer(jmat[:, k], jmat[:, d - 1 - k])
        blocks.append(math.sqrt(d) * table.reshape(2 * lmax + 1, d * d))
        offset += d * d
    return {
        "beta_table_t": torch.cat(blocks, dim=1).T.contiguous(),  # (M, 2L+1)
        "m_row": torch.cat(m_row) + lmax,  # (M,) index into m = -L..L
        "m_col": torch.cat(m_col) + lmax,
        "row_flip": torch.cat(row_flip),
        "col_flip": torch.cat(col_flip),
    }


@functools.lru_cache(maxsize=64)
def _tables(lmax: int, dtype: torch.dtype, device: torch.device) -> dict[str, torch.Tensor]:
    return {
        k: (v.to(device=device, dtype=dtype) if v.is_floating_point() else v.to(device))
        for k, v in _tables_f64(lmax).items()
    }


def flat_wigner_from_angles(
    alpha: torch.Tensor, beta: torch.Tensor, gamma: torch.Tensor, lmax: int
) -> torch.Tensor:
    """Flat Wigner-D vector of e3nn Y-X-Y Euler angles, ``R = R_y(α) R_x(β) R_y(γ)``.

    Parameters
    ----------
    alpha, beta, gamma : torch.Tensor
        Broadcastable tensors of shape (...), radians.
    lmax : int
        Highest degree L ≥ 0.

    Returns
    -------
    torch.Tensor
        Shape (..., M), M = Σ_{l≤L} (2l+1)², the concatenation of ``√(2l+1) D^l`` flattened
        row-major. Differentiable with respect to the angles. The result is stored
        component-major (it is a ``movedim`` view of an (M, ...) buffer, so that the grid
        matrices used by the readouts are contiguous as (M, N)); call ``.contiguous()`` where
        a batch-major layout matters.
    """
    lmax = check_lmax(lmax)
    for name, a in (("alpha", alpha), ("beta", beta), ("gamma", gamma)):
        check_tensor(a, name)
    return _flat_wigner_from_angles(alpha, beta, gamma, lmax)


def _flat_wigner_from_angles(alpha, beta, gamma, lmax):
    """:func:`flat_wigner_from_angles` without argument checks (internal hot paths)."""
    alpha, beta, gamma = torch.broadcast_tensors(alpha, beta, gamma)
    shape = alpha.shape
    t = _tables(lmax, alpha.dtype, alpha.device)
    a, b, g = alpha.reshape(-1), beta.reshape(-1), gamma.reshape(-1)
    differentiable = torch.is_grad_enabled() and (a.requires_grad or b.requires_grad or g.requires_grad)
    m_dim, n = t["beta_table_t"].shape[0], a.numel()
    if n <= _CHUNK or differentiable:
        chunks = [
            _flat_wigner_chunk(a[i : i + _CHUNK], b[i : i + _CHUNK], g[i : i + _CHUNK], lmax, t, differentiable)
            for i in range(0, n, _CHUNK)
        ]
        out = alpha.new_zeros(m_dim, 0) if not chunks else chunks[0] if len(chunks) == 1 else torch.cat(chunks, 1)
    else:  # fill one (M, n) buffer chunk by chunk: peak memory ≈ result + one chunk's temporaries
        out = alpha.new_empty(m_dim, n)
        for i in range(0, n, _CHUNK):
            out[:, i : i + _CHUNK] = _flat_wigner_chunk(a[i : i + _CHUNK], b[i : i + _CHUNK], g[i : i + _CHUNK], lmax, t, False)
    return out.reshape(m_dim, *shape).movedim(0, -1)


def _flat_wigner_chunk(a, b, g, lmax, t, differentiable):
    """(M, n) flat Wigner vectors of n angle triples, component-major."""
    n = a.numel()
    q = torch.arange(lmax + 1, dtype=a.dtype, device=a.device)[:, None]
    qb = q * b
    feats = torch.cat([torch.cos(qb), torch.sin(qb[1:])], dim=0)  # (2L+1, n)
    mid = t["beta_table_t"] @ feats  # (M, n): √(2l+1) J Y(β) Jᵀ per block
    m = torch.arange(-lmax, lmax + 1, dtype=a.dtype, device=a.device)[:, None]
    ma, mg = m * a, m * g  # (2L+1, n)
    # Few rotations, or a graph to record: one gather per factor (few, out-of-place ops).
    # Many rotations: blockwise in-place products with broadcast factors (no (M, n) gathers).
    gather = differentiable or n < _SMALL
    # left factor Y(α): (Y A)_ij = cos(m_i α) A_ij − sin(m_i α) A_{σ(i) j}, σ(i) = 2l − i
    left = _apply_y(mid, t["row_flip"], torch.cos(ma), -torch.sin(ma), t["m_row"], lmax, n, 1, gather)
    # right factor Y(γ): (A Y)_ij = cos(m_j γ) A_ij + sin(m_j γ) A_{i σ(j)}
    return _apply_y(left, t["col_flip"], torch.cos(mg), torch.sin(mg), t["m_col"], lmax, n, 0, gather)


def _apply_y(x, flip, cos, sin, m_index, lmax, n, axis, gather):
    """``cos_m · x + sin_m · x[flip]`` per flat position, m of its row (axis=1) or column (axis=0).

    ``cos`` and ``sin`` are (2L+1, n) tables over m = −L..L; ``m_index`` maps flat positions to
    rows of these tables.
    """
    x_flip = x.index_select(0, flip)
    if gather:
        return x * cos.index_select(0, m_index) + x_flip * sin.index_select(0, m_index)
    offset = 0
    for l in range(lmax + 1):
        d = 2 * l + 1
        rows = slice(offset, offset + d * d)
        c = cos[lmax - l : lmax + l + 1].unsqueeze(axis)  # (d, 1, n) for rows, (1, d, n) for columns
        s = sin[lmax - l : lmax + l + 1].unsqueeze(axis)
        x[rows].view(d, d, n).mul_(c).addcmul_(x_flip[rows].view(d, d, n), s)
        offset += d * d
    return x


def flat_wigner(rotations: torch.Tensor, lmax: int) -> torch.Tensor:
    """Flat Wigner-D vector of rotation matrices (image2sphere layout).

    Parameters
    ----------
    rotations : torch.Tensor
        Rotation matrices, shape (..., 3, 3), float32 or float64, any device.
    lmax : int
        Highest degree L ≥ 0.

    Returns
    -------
    torch.Tensor
        Shape (..., M), M = Σ_{l≤L} (2l+1)² (455 for L = 6): the concatenation over l of
        ``√(2l+1) · D^l(R)`` flattened row-major, in e3nn's real basis. Equals the vector built
        from :func:`e3nn.o3.wigner_D` (to 1e-10 in float64) including at β = 0 and β = π.

    Notes
    -----
    The angles are extracted with :func:`equipose.so3.matrix_to_angles` (no ``acos``). The result
    is differentiable with respect to ``rotations`` away from β ∈ {0, π}; for optimisation on
    SO(3) use the Lie-algebra derivative (see :func:`equipose.so3.readout` with ``"refine"``).
    """
    lmax = check_lmax(lmax)
    check_rotations(rotations)
    return _flat_wigner_from_angles(*_matrix_to_angles(rotations), lmax)


def split_wigner(psi: torch.Tensor, lmax: int | None = None) -> list[torch.Tensor]:
    """Split flat Wigner vectors into their per-degree blocks, as stored (scaled by √(2l+1)).

    Parameters
    ----------
    psi : torch.Tensor
        Shape (..., M).
    lmax : int, optional
        Highest degree; inferred from M when omitted, checked against it otherwise.

    Returns
    -------
    list of torch.Tensor
        Block l has shape (..., 2l+1, 2l+1) and holds ``√(2l+1) · D^l`` for a vector made by
        :func:`flat_wigner`.
    """
    check_tensor(psi, "psi")
    if psi.dim() == 0:
        raise ValueError("`psi` must have shape (..., M), got a scalar.")
    inferred = lmax_from_wigner_dim(psi.shape[-1])
    if lmax is not None and check_lmax(lmax) != inferred:
        raise ValueError(f"`psi` has length {psi.shape[-1]} = wigner_dim({inferred}), not wigner_dim({lmax}).")
    sizes = [(2 * l + 1) ** 2 for l in range(inferred + 1)]
    return [
        p.reshape(*psi.shape[:-1], 2 * l + 1, 2 * l + 1)
        for l, p in enumerate(torch.split(psi, sizes, dim=-1))
    ]


def wigner_blocks(rotations: torch.Tensor, lmax: int) -> list[torch.Tensor]:
    """Unscaled Wigner-D matrices ``D^l(R)``, shapes (..., 2l+1, 2l+1), for l = 0..lmax."""
    blocks = split_wigner(flat_wigner(rotations, lmax), lmax)
    return [b / math.sqrt(2 * l + 1) for l, b in enumerate(blocks)]


def rotation_from_wigner(psi: torch.Tensor) -> torch.Tensor:
    """Rotation closest to the degree-1 block of a flat Wigner vector.

    Since ``D¹(R) = R``, the block ``psi[..., 1:10]`` reshaped to 3×3 is ``√3 R`` for an exact
    vector; any other vector is projected onto SO(3) by SVD (scale does not matter).

    Parameters
    ----------
    psi : torch.Tensor
        Shape (..., M) with M ≥ 10 (lmax ≥ 1).

    Returns
    -------
    torch.Tensor
        Shape (..., 3, 3).
    """
    check_tensor(psi, "psi")
    if psi.dim() == 0 or psi.shape[-1] < 10:
        raise ValueError(f"`psi` must have shape (..., M) with M ≥ 10 (lmax ≥ 1), got {tuple(psi.shape)}.")
    return project_to_so3(psi[..., 1:10].reshape(*psi.shape[:-1], 3, 3))


def spherical_harmonics_alpha_beta(alpha: torch.Tensor, beta: torch.Tensor, lmax: int) -> torch.Tensor:
    """e3nn's real spherical harmonics, ``normalization="component"``, at S² angles (α, β).

    Uses ``Y^l(R e_y) = D^l(R) Y^l(e_y)`` with ``Y^l(e_y) = √(2l+1) e_{m=0}``: the harmonics are
    the middle columns of the flat Wigner blocks of ``R_y(α) R_x(β)``. Equal to
    ``e3nn.o3.spherical_harmonics_alpha_beta(range(lmax + 1), α, β, normalization="component")``
    (tested to 1e-12) without its first-call compilation.

    Parameters
    ----------
    alpha, beta : torch.Tensor
        Broadcastable (...), e3nn S² angles (β from +y).
    lmax : int

    Returns
    -------
    torch.Tensor
        Shape (..., (L+1)²), degrees concatenated, components m = −l..l.
    """
    lmax = check_lmax(lmax)
    check_tensor(alpha, "alpha")
    check_tensor(beta, "beta")
    alpha, beta = torch.broadcast_tensors(alpha, beta)
    blocks = split_wigner(_flat_wigner_from_angles(alpha, beta, torch.zeros_like(alpha), lmax), lmax)
    return torch.cat([block[..., :, l] for l, block in enumerate(blocks)], dim=-1)
