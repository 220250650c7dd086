"""Grids on S² and SO(3): HEALPix (image2sphere / IPDF), uniform random, super-Fibonacci,
and the near-identity kernel grids of image2sphere's convolutions.

Conventions
-----------
- Points on S² are e3nn angles ``(α, β)``: the unit vector
  ``(sin β sin α, cos β, sin β cos α)`` (:func:`e3nn.o3.angles_to_xyz`), so β is measured from
  the +y axis. HEALPix colatitude θ is used as β and longitude φ as α (image2sphere).
- Rotations are e3nn Y-X-Y angles ``R = R_y(α) R_x(β) R_y(γ)``; ``R e_y`` is the S² point
  ``(α, β)`` and γ is the tilt about it.
- **SO(3) HEALPix grid of level r** (image2sphere / IPDF): ``nside = 2^r``; ``(β, α)`` are the
  centres of the ``12·nside²`` HEALPix pixels in RING order; ``γ ∈ {2π j / (6·nside)}``,
  ``j = 0..6·nside−1``. Flat index ``i = j · 12·nside² + pixel``; ``N = 72 · 8^r`` rotations.
- The **nested hierarchy** used by the coarse-to-fine readout indexes a rotation by
  ``(pixel p in NESTED order, tilt j)``. Products of pixels and γ intervals are not local in
  SO(3) near the poles (at β ≈ 0, ``R ≈ R_y(α + γ)``), so cells use the tilt coordinate
  ``τ = γ + s·α`` with ``s = +1`` in the four northern base pixels (0–3), ``s = 0`` in the
  four equatorial ones (4–7) and ``s = −1`` in the southern ones (8–11, where
  ``R ≈ R_y(α − γ) R_x(π)``). The cell of ``(p, j)`` at level r is the pixel times the τ
  interval of width ``Δ_r = 2π / (6·2^r)`` centred on the point: ``[τ_pj − Δ_r/2, τ_pj + Δ_r/2)``.
  Its 8 children at level r+1 are the 4 sub-pixels ``4p + c`` times the 2 level-(r+1) tilts
  of each sub-pixel that fall in that interval (:func:`so3_healpix_children`); the children
  of all cells tile the next level exactly.
- **Resolution** (bin width, degrees): HEALPix SO(3) grids report the tilt step
  ``360° / (6·2^r) = 60° / 2^r`` (1.875° at level 5, the paper's figure); other SO(3) grids of
  N rotations report the equal-volume width ``(8π² / N)^{1/3}`` (8π² is the volume of SO(3) in
  the metric whose geodesic distance is the rotation angle; on HEALPix grids the two differ
  by 1.5%).
- **Nearest grid point** (:func:`nearest_grid_index`, the one lookup of the package): the
  geodesically nearest rotation of a grid; HEALPix levels by a local search
  (:func:`so3_healpix_nearest`), explicit grids exhaustively.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import healpy as hp
import numpy as np
import torch

from ._checks import MAX_GRID_LEVEL, MAX_HEALPIX_LEVEL, check_level, check_positive_int, check_rotations
from ._streams import running_argmax
from .rotations import _matrix_to_angles, angles_to_matrix, quaternion_to_matrix, random_rotations

__all__ = [
    "SO3Grid",
    "so3_grid",
    "s2_healpix_grid",
    "s2_healpix_resolution_deg",
    "so3_healpix_angles",
    "so3_healpix_grid",
    "so3_healpix_size",
    "so3_healpix_resolution_deg",
    "so3_resolution_deg",
    "so3_random_grid",
    "so3_fibonacci_grid",
    "s2_near_identity_grid",
    "so3_near_identity_grid",
    "so3_healpix_nested_angles",
    "so3_healpix_nested_to_flat",
    "so3_healpix_children",
    "so3_healpix_nearest",
    "nearest_grid_index",
]

GRID_KINDS = ("healpix", "random", "fibonacci")


@dataclass(frozen=True)
class SO3Grid:
    """A finite set of rotations with the metadata reports need.

    Attributes
    ----------
    rotations : torch.Tensor
        Shape (N, 3, 3).
    kind : str
        ``"healpix"``, ``"random"`` or ``"fibonacci"``.
    resolution_deg : float
        Bin width in degrees (see the module docstring for the definition per kind).
    level : int or None
        HEALPix recursion level for ``kind == "healpix"``.
    """

    rotations: torch.Tensor
    kind: str
    resolution_deg: float
    level: int | None = None

    def __len__(self) -> int:
        return self.rotations.shape[0]


def so3_grid(
    kind: str = "healpix",
    *,
    level: int | None = None,
    size: int | None = None,
    seed: int = 0,
    dtype: torch.dtype = torch.float32,
    device: torch.device | str | None = None,
) -> SO3Grid:
    """Build an SO(3) grid by name, as configured in experiments.

    Parameters
    ----------
    kind : {"healpix", "random", "fibonacci"}
    level : int, optional
        HEALPix level 0..6 (required for ``"healpix"``; for the other kinds, sets
        ``size = 72 · 8^level`` when ``size`` is not given, for like-for-like comparisons).
    size : int, optional
        Number of rotations for ``"random"`` and ``"fibonacci"``.
    seed : int
        Seed of the ``"random"`` grid.

    Returns
    -------
    SO3Grid
    """
    if kind not in GRID_KINDS:
        raise ValueError(f"`kind` must be one of {GRID_KINDS}, got {kind!r}.")
    if kind == "healpix":
        if level is None:
            raise ValueError("`level` is required for kind='healpix' (0..6).")
        if size is not None and size != so3_healpix_size(level):
            raise ValueError(f"`size` must be omitted for kind='healpix' (level {level} has {so3_healpix_size(level)}).")
        rot = so3_healpix_grid(level, dtype=dtype, device=device)
        return SO3Grid(rot, kind, so3_healpix_resolution_deg(level), level)
    if size is None:
        if level is None:
            raise ValueError(f"kind={kind!r} needs `size` (number of rotations) or `level`.")
        size = so3_healpix_size(level)
    size = check_positive_int(size, "size")
    if kind == "random":
        gen = torch.Generator().manual_seed(int(seed))
        rot = so3_random_grid(size, generator=gen, dtype=dtype).to(device)
    else:
        rot = so3_fibonacci_grid(size, dtype=dtype, device=device)
    return SO3Grid(rot, kind, so3_resolution_deg(size))


def s2_healpix_resolution_deg(level: int) -> float:
    """Mean spacing of the HEALPix S² grid of a level, ``√(4π / 12·4^r)`` in degrees."""
    level = check_level(level, high=12)
    return math.degrees(hp.nside2resol(2**level))


def s2_healpix_grid(
    level: int,
    max_beta: float = math.pi,
    *,
    dtype: torch.dtype = torch.float32,
    device: torch.device | str | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """HEALPix pixel centres on S², optionally restricted to the cap ``β ≤ max_beta``.

    As image2sphere's ``s2_healpix_grid``: pixels of ``nside = 2^level`` whose centres lie in
    the disc of radius ``max_beta`` around the pole (``healpy.query_disc``), RING order. With
    ``max_beta ≥ π`` the full sphere (``12 · 4^level`` points).

    Returns
    -------
    alpha, beta : torch.Tensor
        Each of shape (N,), e3nn S² angles (β from the +y axis).
    """
    level = check_level(level, high=12)
    if not (isinstance(max_beta, (int, float)) and max_beta > 0):
        raise ValueError(f"`max_beta` must be a positive angle in radians, got {max_beta!r}.")
    nside = 2**level
    if max_beta >= math.pi:
        pix = np.arange(hp.nside2npix(nside))
    else:
        pix = hp.query_disc(nside, vec=(0.0, 0.0, 1.0), radius=float(max_beta))
    theta, phi = hp.pix2ang(nside, pix)
    return (
        torch.as_tensor(phi, dtype=dtype, device=device),
        torch.as_tensor(theta, dtype=dtype, device=device),
    )


def so3_healpix_size(level: int) -> int:
    """Number of rotations ``72 · 8^level`` of the SO(3) HEALPix grid."""
    return 72 * 8 ** check_level(level)


def so3_healpix_resolution_deg(level: int) -> float:
    """Tilt step ``60° / 2^level`` of the SO(3) HEALPix grid (1.875° at level 5)."""
    return 60.0 / 2 ** check_level(level)


def so3_resolution_deg(n: int) -> float:
    """Equal-volume bin width ``(8π² / n)^{1/3}`` in degrees of an n-point SO(3) grid."""
    n = check_positive_int(n, "n")
    return math.degrees((8 * math.pi**2 / n) ** (1 / 3))


def so3_healpix_angles(
    level: int, *, dtype: torch.dtype = torch.float32, device: torch.device | str | None = None
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """e3nn angles of the SO(3) HEALPix grid of a level (image2sphere / IPDF definition).

    Returns
    -------
    alpha, beta, gamma : torch.Tensor
        Each of shape (N,), N = 72 · 8^level; flat index ``i = j · npix + pixel`` with
        pixel in RING order and ``γ = 2π j / (6 · 2^level)``.
    """
    level = check_level(level, high=MAX_GRID_LEVEL)
    phi, theta = _ring_s2_angles(level)
    n_gamma, npix = 6 * 2**level, phi.shape[0]
    gamma = torch.arange(n_gamma, dtype=torch.float64) * (2 * math.pi / n_gamma)
    alpha = phi.repeat(n_gamma)
    beta = theta.repeat(n_gamma)
    gamma = gamma.repeat_interleave(npix)
    return tuple(x.to(dtype=dtype, device=device) for x in (alpha, beta, gamma))


def so3_healpix_grid(
    level: int, *, dtype: torch.dtype = torch.float32, device: torch.device | str | None = None
) -> torch.Tensor:
    """Rotations of the SO(3) HEALPix grid of a level, shape (72 · 8^level, 3, 3).

    Level 0..6 gives 72, 576, 4 608, 36 864, 294 912, 2 359 296 and 18 874 368 rotations;
    order and angles as :func:`so3_healpix_angles`.
    """
    return angles_to_matrix(*so3_healpix_angles(level, dtype=torch.float64)).to(dtype=dtype, device=device)


def so3_random_grid(
    n: int,
    *,
    generator: torch.Generator | None = None,
    dtype: torch.dtype = torch.float32,
    device: torch.device | str | None = None,
) -> torch.Tensor:
    """n rotations drawn uniformly from SO(3), shape (n, 3, 3)."""
    n = check_positive_int(n, "n")
    return random_rotations(n, generator=generator, dtype=dtype, device=device)


# ψ is the real root of ψ⁴ = ψ + 4 (Alexa, "Super-Fibonacci Spirals", CVPR 2022)
_SF_PHI = math.sqrt(2.0)
_SF_PSI = 1.533751168755204288118041


def so3_fibonacci_grid(
    n: int, *, dtype: torch.dtype = torch.float32, device: torch.device | str | None = None
) -> torch.Tensor:
    """Super-Fibonacci spiral of n rotations (Alexa, CVPR 2022), shape (n, 3, 3).

    Sample i (s = i + ½) is the unit quaternion
    ``(r sin a, r cos a, R sin b, R cos b)`` with ``r = √(s/n)``, ``R = √(1 − s/n)``,
    ``a = 2πs/√2``, ``b = 2πs/ψ``: a deterministic, low-discrepancy set for any n.
    """
    n = check_positive_int(n, "n")
    s = torch.arange(n, dtype=torch.float64) + 0.5
    r, big_r = torch.sqrt(s / n), torch.sqrt(1 - s / n)
    a, b = 2 * math.pi * s / _SF_PHI, 2 * math.pi * s / _SF_PSI
    q = torch.stack([r * torch.sin(a), r * torch.cos(a), big_r * torch.sin(b), big_r * torch.cos(b)], -1)
    return quaternion_to_matrix(q).to(dtype=dtype, device=device)


def s2_near_identity_grid(
    max_beta: float = math.pi / 8, n_alpha: int = 8, n_beta: int = 3
) -> tuple[torch.Tensor, torch.Tensor]:
    """image2sphere's local S² kernel grid around the pole.

    ``β ∈ {k · max_beta / n_beta, k = 1..n_beta}`` and ``α = linspace(0, 2π, n_alpha)[:-1]``
    (image2sphere's definition: ``n_alpha − 1`` distinct azimuths), all pairs.

    Returns
    -------
    alpha, beta : torch.Tensor
        Each of shape ((n_alpha − 1) · n_beta,), float32.
    """
    n_alpha, n_beta = check_positive_int(n_alpha, "n_alpha"), check_positive_int(n_beta, "n_beta")
    if n_alpha < 2:
        raise ValueError(f"`n_alpha` must be ≥ 2 (the last of linspace(0, 2π, n_alpha) is dropped), got {n_alpha}.")
    beta = torch.arange(1, n_beta + 1, dtype=torch.float32) * max_beta / n_beta
    alpha = torch.linspace(0, 2 * math.pi, n_alpha)[:-1]
    a, b = torch.meshgrid(alpha, beta, indexing="ij")
    return a.flatten(), b.flatten()


def so3_near_identity_grid(
    max_beta: float = math.pi / 8,
    max_gamma: float = 2 * math.pi,
    n_alpha: int = 8,
    n_beta: int = 3,
    n_gamma: int | None = None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """image2sphere's local SO(3) kernel grid: rotations within ``max_beta`` of the identity.

    ``β`` and ``α`` as :func:`s2_near_identity_grid`; a pre-tilt
    ``γ' ∈ linspace(−max_gamma, max_gamma, n_gamma)`` (``n_gamma = n_alpha`` by default) and
    ``γ = γ' − α``, so that the in-plane part is measured relative to the azimuth. The paper's
    SO(3) convolution uses the defaults (π/8 = 22.5°): 7 · 3 · 8 = 168 rotations.

    Returns
    -------
    alpha, beta, gamma : torch.Tensor
        Each of shape ((n_alpha − 1) · n_beta · n_gamma,), float32.
    """
    n_alpha, n_beta = check_positive_int(n_alpha, "n_alpha"), check_positive_int(n_beta, "n_beta")
    n_gamma = n_alpha if n_gamma is None else check_positive_int(n_gamma, "n_gamma")
    if n_alpha < 2:
        raise ValueError(f"`n_alpha` must be ≥ 2 (the last of linspace(0, 2π, n_alpha) is dropped), got {n_alpha}.")
    beta = torch.arange(1, n_beta + 1, dtype=torch.float32) * max_beta / n_beta
    alpha = torch.linspace(0, 2 * math.pi, n_alpha)[:-1]
    pre_gamma = torch.linspace(-max_gamma, max_gamma, n_gamma)
    a, b, g = torch.meshgrid(alpha, beta, pre_gamma, indexing="ij")
    return a.flatten(), b.flatten(), (g - a).flatten()


@functools.lru_cache(maxsize=16)
def _ring_s2_angles(level: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(alpha, beta) of the HEALPix pixels of a level in RING order, float64."""
    nside = 2**level
    theta, phi = hp.pix2ang(nside, np.arange(hp.nside2npix(nside)))
    return torch.as_tensor(phi), torch.as_tensor(theta)


@functools.lru_cache(maxsize=16)
def _nested_s2_angles(level: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(alpha, beta, ring index) of the HEALPix pixels of a level in NESTED order, float64."""
    nside = 2**level
    pix = np.arange(hp.nside2npix(nside))
    theta, phi = hp.pix2ang(nside, pix, nest=True)
    ring = hp.nest2ring(nside, pix)
    return torch.as_tensor(phi), torch.as_tensor(theta), torch.as_tensor(ring, dtype=torch.long)


def so3_healpix_nested_angles(
    level: int, pixel: torch.Tensor, tilt: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """e3nn angles of SO(3) HEALPix grid points given by (NESTED pixel, tilt index).

    Parameters
    ----------
    level : int
        Level 0..6.
    pixel, tilt : torch.Tensor
        Integer tensors of the same shape: pixel in ``0..12·4^level − 1`` (NESTED order) and
        tilt index j in ``0..6·2^level − 1``.

    Returns
    -------
    alpha, beta, gamma : torch.Tensor
        float64, same shape and device as ``pixel``.
    """
    level = check_level(level)
    alpha, beta, _ = _nested_s2_angles(level)
    dev = pixel.device
    p = pixel.cpu()
    gamma = tilt.to(torch.float64) * (2 * math.pi / (6 * 2**level))
    return alpha[p].to(dev), beta[p].to(dev), gamma.to(dev)


def so3_healpix_nested_to_flat(level: int, pixel: torch.Tensor, tilt: torch.Tensor) -> torch.Tensor:
    """Flat index (as :func:`so3_healpix_grid`) of (NESTED pixel, tilt) grid points."""
    level = check_level(level)
    ring = _nested_s2_angles(level)[2].to(pixel.device)
    return tilt * (12 * 4**level) + ring[pixel]


def _tilt_sign(level: int, pixel: torch.Tensor) -> torch.Tensor:
    """s = +1, 0, −1 for pixels in the northern, equatorial and southern base pixels."""
    base = torch.div(pixel, 4**level, rounding_mode="floor")
    return (base < 4).to(torch.float64) - (base >= 8).to(torch.float64)


def so3_healpix_children(level: int, pixel: torch.Tensor, tilt: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The 8 children at level+1 of SO(3) HEALPix cells ``(pixel, tilt)`` of a level.

    See the module docstring for the cell definition. Child pixels are ``4p + c``
    (c = 0..3); for each, the two level-(r+1) tilts k whose coordinate
    ``τ = kΔ_{r+1} + s·α_c`` falls in the parent's interval ``[τ_pj − Δ_r/2, τ_pj + Δ_r/2)``.

    Parameters
    ----------
    level : int
        Level 0..5 of the parents.
    pixel, tilt : torch.Tensor
        Long tensors of the same shape (...), NESTED pixel and tilt index.

    Returns
    -------
    child_pixel, child_tilt : torch.Tensor
        Long tensors of shape (..., 8): pixel-major (4 sub-pixels × 2 tilts).
    """
    level = check_level(level, high=MAX_HEALPIX_LEVEL - 1)
    dev = pixel.device
    lower = _child_tilt_offsets(level).to(dev)[pixel] + (2 * tilt[..., None] - 1)  # (..., 4)
    k0 = torch.ceil(lower - 1e-9).long()
    k = torch.remainder(k0[..., None] + torch.arange(2, device=dev), 6 * 2 ** (level + 1))  # (..., 4, 2)
    child = 4 * pixel[..., None] + torch.arange(4, device=dev)
    return child[..., None].expand_as(k).flatten(-2), k.flatten(-2)


@functools.lru_cache(maxsize=16)
def _child_tilt_offsets(level: int) -> torch.Tensor:
    """(npix, 4) float64: ``s · (α_p − α_c)`` wrapped to (−π, π], in child tilt steps, for each
    parent pixel p of a level and its 4 sub-pixels c — the shift between their τ lattices."""
    alpha_parent = _nested_s2_angles(level)[0]
    pixel = torch.arange(alpha_parent.shape[0])
    alpha_child = _nested_s2_angles(level + 1)[0][4 * pixel[:, None] + torch.arange(4)]
    s = _tilt_sign(level, pixel)[:, None]
    delta = torch.remainder(s * (alpha_parent[:, None] - alpha_child) + math.pi, 2 * math.pi) - math.pi
    return delta / (2 * math.pi / (6 * 2 ** (level + 1)))


def so3_healpix_nearest(rotations: torch.Tensor, level: int) -> torch.Tensor:
    """Flat index of the SO(3) HEALPix grid point nearest to each rotation.

    The candidates are the HEALPix pixel containing ``R e_y`` and its 8 neighbours; for each
    the best tilt is exact (the trace ``tr(Gᵀ R)`` is a sinusoid in γ, so the nearest grid
    tilt to its maximiser wins). This avoids a search over all ``72 · 8^level`` points, which
    matters for log-likelihoods at level 5 with hundreds of equivalent rotations per image.

    Parameters
    ----------
    rotations : torch.Tensor
        Shape (..., 3, 3).
    level : int
        Level 0..6.

    Returns
    -------
    torch.Tensor
        Long tensor of shape (...), indices into :func:`so3_healpix_grid` (level).
    """
    level = check_level(level)
    check_rotations(rotations)
    nside = 2**level
    shape = rotations.shape[:-2]
    r = rotations.reshape(-1, 3, 3).to(torch.float64)
    alpha, beta, _ = _matrix_to_angles(r)
    theta, phi = beta.cpu().numpy(), np.mod(alpha.cpu().numpy(), 2 * np.pi)
    centre = hp.ang2pix(nside, theta, phi)  # RING
    neigh = hp.get_all_neighbours(nside, theta, phi)  # (8, n), −1 where missing
    cand = np.concatenate([centre[None], neigh], 0).T  # (n, 9)
    cand = np.where(cand < 0, centre[:, None], cand)
    c_theta, c_phi = hp.pix2ang(nside, cand)
    ca = torch.as_tensor(c_phi, device=r.device)
    cb = torch.as_tensor(c_theta, device=r.device)
    base = angles_to_matrix(ca, cb, torch.zeros_like(ca))  # (n, 9, 3, 3) = R_y(α) R_x(β)
    q = base.transpose(-1, -2) @ r[:, None]  # ≈ R_y(γ)
    g_star = torch.atan2(q[..., 0, 2] - q[..., 2, 0], q[..., 0, 0] + q[..., 2, 2])
    n_gamma = 6 * nside
    j = torch.round(g_star / (2 * math.pi / n_gamma)).long() % n_gamma
    gam = j.to(torch.float64) * (2 * math.pi / n_gamma)
    trace = torch.cos(gam) * (q[..., 0, 0] + q[..., 2, 2]) + torch.sin(gam) * (q[..., 0, 2] - q[..., 2, 0]) + q[..., 1, 1]
    best = trace.argmax(dim=1)
    pix = torch.as_tensor(cand, device=r.device).gather(1, best[:, None])[:, 0]
    jj = j.gather(1, best[:, None])[:, 0]
    return (jj * hp.nside2npix(nside) + pix).reshape(shape)


def nearest_grid_index(rotations: torch.Tensor, grid, *, chunk_size: int = 65536) -> torch.Tensor:
    """Index of the grid point nearest (geodesically) to each rotation.

    HEALPix levels (an ``int``, or an :class:`SO3Grid` of kind ``healpix``) use
    :func:`so3_healpix_nearest` (a local search); explicit grids — rotations (N, 3, 3) or any
    other :class:`SO3Grid` — are searched exhaustively in chunks of ``chunk_size`` grid points
    (``argmax tr(G Rᵀ)``, the first of equals).

    Parameters
    ----------
    rotations : torch.Tensor
        Shape (..., 3, 3).
    grid : int, (N, 3, 3) tensor or SO3Grid

    Returns
    -------
    torch.Tensor
        Long, shape (...), indices into the grid (for a level: :func:`so3_healpix_grid`).
    """
    check_rotations(rotations)
    if isinstance(grid, SO3Grid):
        grid = grid.level if grid.kind == "healpix" else grid.rotations
    if not isinstance(grid, torch.Tensor):
        return so3_healpix_nearest(rotations, check_level(grid, "grid"))
    check_rotations(grid, "grid")
    if grid.dim() != 3:
        raise ValueError(f"`grid` must be rotations of shape (N, 3, 3), got {tuple(grid.shape)}.")
    chunk_size = check_positive_int(chunk_size, "chunk_size")

    flat = rotations.reshape(-1, 9)
    g = grid.to(device=flat.device, dtype=flat.dtype).reshape(-1, 9)
    # tr(G Rᵀ) = ⟨vec G, vec R⟩ is monotone in the geodesic distance
    _, best_idx = running_argmax((start, flat @ g[start : start + chunk_size].T) for start in range(0, g.shape[0], chunk_size))
    return best_idx.reshape(rotations.shape[:-2])
