"""From predicted Wigner coefficients Ψ̂ to rotations.

The score of a rotation R is the inner product ``⟨Ψ̂, flat_wigner(R)⟩`` — the paper's similarity,
whose softmax over a grid is the predicted distribution P(R | I) (see
:mod:`equipose.so3.distributions`). Three readouts maximise it:

- ``"flat"`` — argmax over every point of a grid (the paper: SO(3) HEALPix level 5,
  2 359 296 rotations, 1.875°), walked in chunks so that memory is bounded by ``chunk_size``.
- ``"hierarchical"`` — coarse to fine over the nested SO(3) HEALPix hierarchy
  (:func:`equipose.so3.so3_healpix_children`, cells centred on their grid points): score every
  point of ``start_level``, keep the ``top_k`` best cells, expand each into its 8 children at
  the next level, score them, keep the ``top_k`` best, and so on to ``level``; the result is
  always a point of the level-``level`` grid. Keeping several cells lets several modes
  (symmetric objects) survive to the fine levels. Cost ≈
  ``72 · 8^start_level + 8 · top_k · (level − start_level)`` scores per image instead of
  ``72 · 8^level``; with the defaults (start 2, top-k 8) it returned the flat argmax on
  99.6 % of noisy test vectors at level 5 (``python -m equipose.bench so3``). Each score is
  evaluated from Ψ̂'s (2L+1)³ Fourier coefficients in the Euler angles
  (:func:`equipose.so3.product_grid.score_coefficients`), the start level as a product of its
  sphere points and tilts: no Wigner vector is built or cached.
- ``"refine"`` — damped Newton ascent on the rotation manifold from a start rotation (by
  default the hierarchical result): ``R ← R exp(ω̂)``, with the gradient and Hessian in the Lie
  algebra computed exactly from ``D(R exp(ω̂)) = D(R) exp(Σ ω_k X_k)`` — no Euler angles, so
  nothing is singular at β = 0.

Readouts are argmax operations and run without autograd (``torch.no_grad``).
"""

from __future__ import annotations

import functools
import math

import torch

from ._checks import MAX_GRID_LEVEL, check_level, check_lmax, check_positive_int, check_rotations, check_tensor
from ._grid_wigner import GridSpec, GridWigner
from ._streams import running_argmax
from .grids import _nested_s2_angles, so3_healpix_children, so3_healpix_nested_angles
from .product_grid import _fourier_modes, _score_coefficients, _score_on_product_modes, score_at_angles
from .rotations import _angles_to_matrix
from .wigner import _so3_generators_f64, flat_wigner, lmax_from_wigner_dim, split_wigner

__all__ = ["Readout", "readout", "readout_flat", "readout_hierarchical", "hierarchical_argmax", "readout_refine",
           "READOUT_METHODS"]

READOUT_METHODS = ("flat", "hierarchical", "refine")


def _check_psi(psi: torch.Tensor, lmax: int | None) -> int:
    check_tensor(psi, "psi")
    if psi.dim() != 2:
        raise ValueError(f"`psi` must have shape (B, M), got {tuple(psi.shape)}.")
    inferred = lmax_from_wigner_dim(psi.shape[-1])
    if lmax is not None and check_lmax(lmax) != inferred:
        raise ValueError(f"`psi` has length {psi.shape[-1]}, which is lmax={inferred}, not lmax={lmax}.")
    return inferred


def readout(
    psi: torch.Tensor,
    lmax: int | None = None,
    method: str = "hierarchical",
    level: int = 5,
    *,
    grid: GridSpec | None = None,
    grid_wigner: torch.Tensor | None = None,
    chunk_size: int = 65536,
    top_k: int = 8,
    start_level: int | None = None,
    init: torch.Tensor | None = None,
    steps: int = 10,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Rotations that maximise ``⟨Ψ̂, flat_wigner(R)⟩``, and their scores.

    Parameters
    ----------
    psi : torch.Tensor
        Predicted flat Wigner vectors, shape (B, M) (image2sphere layout,
        :func:`equipose.so3.flat_wigner`).
    lmax : int, optional
        Checked against M when given.
    method : {"flat", "hierarchical", "refine"}
        See the module docstring.
    level : int
        Target SO(3) HEALPix level 0..7 (``flat``: the grid when ``grid`` is not given; level 7 is
        151 M rotations, for the hierarchical readout).
    grid : int, (N, 3, 3) tensor or SO3Grid, optional
        ``flat`` only: any grid in place of the HEALPix level.
    grid_wigner : torch.Tensor, optional
        ``flat`` only: the grid's precomputed (N, M) Wigner vectors.
    chunk_size : int
        ``flat``: grid points scored at once (memory ``chunk_size · (M + B)`` floats).
    top_k : int
        ``hierarchical`` / ``refine``: cells kept per level (≥ 4).
    start_level : int, optional
        ``hierarchical`` / ``refine``: the level scored exhaustively (default ``min(2, level)``).
    init : torch.Tensor, optional
        ``refine``: start rotations (B, 3, 3); default the hierarchical readout.
    steps : int
        ``refine``: Newton iterations.

    Returns
    -------
    rotations : torch.Tensor
        Shape (B, 3, 3).
    scores : torch.Tensor
        Shape (B,), ``⟨Ψ̂, flat_wigner(rotations)⟩``.
    """
    lmax = _check_psi(psi, lmax)
    if method == "flat":
        return readout_flat(psi, level if grid is None else grid, grid_wigner=grid_wigner, chunk_size=chunk_size)
    if method == "hierarchical":
        return readout_hierarchical(psi, level, top_k=top_k, start_level=start_level)
    if method == "refine":
        if init is None:
            init, _ = readout_hierarchical(psi, level, top_k=top_k, start_level=start_level)
        return readout_refine(psi, init, steps=steps)
    raise ValueError(f"`method` must be one of {READOUT_METHODS}, got {method!r}.")


@torch.no_grad()
def readout_flat(
    psi: torch.Tensor,
    grid: GridSpec = 5,
    *,
    grid_wigner: torch.Tensor | None = None,
    chunk_size: int = 65536,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Argmax of ``⟨Ψ̂, D(g)⟩`` over every grid point g, chunk by chunk.

    Parameters
    ----------
    psi : torch.Tensor
        Shape (B, M).
    grid : int, (N, 3, 3) tensor or SO3Grid
        SO(3) HEALPix level or explicit rotations.
    grid_wigner : torch.Tensor, optional
        Precomputed (N, M) Wigner vectors of ``grid`` (the paper's way).
    chunk_size : int
        Grid points per chunk.

    Returns
    -------
    rotations : (B, 3, 3), scores : (B,)
    """
    lmax = _check_psi(psi, None)
    gw = GridWigner(grid, lmax, psi.dtype, psi.device, grid_wigner)
    best, best_idx = running_argmax((start, psi @ w.T) for start, w in gw.chunks(chunk_size))
    return gw.rotations_at(best_idx), best


@torch.no_grad()
def readout_hierarchical(
    psi: torch.Tensor, level: int = 5, *, top_k: int = 8, start_level: int | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """Coarse-to-fine argmax over the nested SO(3) HEALPix hierarchy.

    Parameters
    ----------
    psi : torch.Tensor
        Shape (B, M).
    level : int
        Target level 0..7; the result is a point of the level-``level`` grid.
    top_k : int
        Cells kept per level, ≥ 4 so that several modes survive.
    start_level : int, optional
        Level scored exhaustively, ≤ ``level`` (its Wigner vectors are cached); default
        ``min(2, level)``.

    Returns
    -------
    rotations : (B, 3, 3), scores : (B,)
    """
    lmax = _check_psi(psi, None)
    coeffs = _score_coefficients(psi, lmax)  # the score as a trigonometric polynomial: no Wigner vectors built

    def start(lv):
        pixel, tilt, sphere, gamma_modes = _start_tables(lv, lmax, psi.dtype, psi.device)
        scores = _score_on_product_modes(coeffs, sphere, gamma_modes)  # (B, P, T)
        return pixel, tilt, scores.transpose(1, 2).reshape(psi.shape[0], -1)  # tilt-major, as (pixel, tilt)

    def cells(lv, pixel, tilt):
        alpha, beta = _sphere_angles(lv, psi.dtype, psi.device)
        gamma = tilt.to(psi.dtype) * (2 * math.pi / (6 * 2**lv))  # as so3_healpix_nested_angles
        return score_at_angles(coeffs, alpha[pixel], beta[pixel], gamma)

    rot, score = hierarchical_argmax(start, cells, level, top_k=top_k, start_level=start_level)
    return rot.to(psi.dtype), score


@functools.lru_cache(maxsize=32)
def _sphere_angles(level: int, dtype: torch.dtype, device: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
    """(α, β) of a level's sphere pixels in NESTED order, in ``dtype`` on ``device``."""
    alpha, beta, _ = _nested_s2_angles(level)
    return alpha.to(device=device, dtype=dtype), beta.to(device=device, dtype=dtype)


@functools.lru_cache(maxsize=32)
def _start_tables(level: int, lmax: int, dtype: torch.dtype, device: torch.device):
    """Every point of a level as (pixel, tilt) (N,), tilt-major, with the product-grid modes of
    its sphere points (P, (2L+1)²) and tilts (T, 2L+1): a few hundred kB, not Wigner vectors."""
    alpha, beta, _ = _nested_s2_angles(level)
    npix, n_gamma = alpha.shape[0], 6 * 2**level
    gamma = torch.arange(n_gamma, dtype=torch.float64) * (2 * math.pi / n_gamma)
    fa, fb, fc = (_fourier_modes(x, lmax) for x in (alpha, beta, gamma))
    sphere = (fa[:, :, None] * fb[:, None, :]).flatten(1)
    pixel = torch.arange(npix).repeat(n_gamma)
    tilt = torch.arange(n_gamma).repeat_interleave(npix)
    return pixel.to(device), tilt.to(device), sphere.to(device=device, dtype=dtype), fc.to(device=device, dtype=dtype)


@torch.no_grad()
def hierarchical_argmax(score_level, score_cells, level: int = 5, *, top_k: int = 8,
                        start_level: int | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """The coarse-to-fine walk of :func:`readout_hierarchical` for any score on SO(3).

    Parameters
    ----------
    score_level : callable
        ``score_level(level) → (pixel (N,), tilt (N,), scores (B, N))``: every point of a
        level in nested indexing and its scores.
    score_cells : callable
        ``score_cells(level, pixel (B, n), tilt (B, n)) → scores (B, n)``: the scores of given
        cells, per image.
    level, top_k, start_level
        As :func:`readout_hierarchical`.

    Returns
    -------
    rotations : (B, 3, 3) float64 points of the level-``level`` grid, scores : (B,)
    """
    level = check_level(level)
    start_level = min(2, level) if start_level is None else check_level(start_level, "start_level", high=level)
    top_k = check_positive_int(top_k, "top_k")
    if top_k < 4:
        raise ValueError(f"`top_k` must be ≥ 4 so that several modes survive, got {top_k}.")
    pixel0, tilt0, scores = score_level(start_level)  # (N0,), (N0,), (B, N0)
    k = min(top_k, scores.shape[1]) if start_level < level else 1
    scores, idx = scores.topk(k, dim=1)
    pixel, tilt = pixel0[idx], tilt0[idx]  # (B, k)
    for lv in range(start_level + 1, level + 1):
        pixel, tilt = (x.flatten(1) for x in so3_healpix_children(lv - 1, pixel, tilt))  # (B, 8k)
        scores = score_cells(lv, pixel, tilt)
        kk = min(top_k, scores.shape[1]) if lv < level else 1
        scores, idx = scores.topk(kk, dim=1)
        pixel, tilt = pixel.gather(1, idx), tilt.gather(1, idx)
    a, b, g = so3_healpix_nested_angles(level, pixel[:, 0], tilt[:, 0])
    return _angles_to_matrix(a, b, g), scores[:, 0]


@functools.lru_cache(maxsize=16)
def _lie_tables(lmax: int, dtype: torch.dtype, device: torch.device):
    """Per degree: √(2l+1)·X_k (3, d, d) and √(2l+1)·sym(X_j X_k) (3, 3, d, d)."""
    gens, hess = [], []
    for l in range(lmax + 1):
        x = _so3_generators_f64(l) * math.sqrt(2 * l + 1)
        xx = torch.einsum("jab,kbc->jkac", x, x) / math.sqrt(2 * l + 1)
        gens.append(x.to(device=device, dtype=dtype))
        hess.append((0.5 * (xx + xx.transpose(0, 1))).to(device=device, dtype=dtype))
    return gens, hess, _so3_generators_f64(1).to(device=device, dtype=dtype)


@torch.no_grad()
def readout_refine(
    psi: torch.Tensor, init: torch.Tensor, *, steps: int = 10, max_step: float = 0.25
) -> tuple[torch.Tensor, torch.Tensor]:
    """Damped Newton ascent of ``f(R) = ⟨Ψ̂, flat_wigner(R)⟩`` on SO(3).

    Steps are ``R ← R exp(Σ_k ω_k X_k)`` with ``ω = −(H − λI)⁻¹ g``, where ``g_k = ∂f/∂ω_k`` and
    ``H_jk = ∂²f/∂ω_j∂ω_k`` at ω = 0 follow exactly from ``D(R exp(ω)) = D(R) exp(Σ ω_k X^l_k)``;
    λ ≥ 0 makes ``H − λI`` negative definite (a gradient step where f is not concave), the step
    is clipped to ``max_step`` radians and halved until f does not decrease.

    Parameters
    ----------
    psi : torch.Tensor
        Shape (B, M).
    init : torch.Tensor
        Start rotations, shape (B, 3, 3).
    steps : int
        Newton iterations.
    max_step : float
        Largest rotation per iteration, radians.

    Returns
    -------
    rotations : (B, 3, 3), scores : (B,)
    """
    lmax = _check_psi(psi, None)
    check_rotations(init, "init")
    if init.shape != (psi.shape[0], 3, 3):
        raise ValueError(f"`init` must have shape ({psi.shape[0]}, 3, 3) to match `psi`, got {tuple(init.shape)}.")
    steps = check_positive_int(steps, "steps")
    gens, hess, so3_basis = _lie_tables(lmax, psi.dtype, psi.device)
    psi_blocks = split_wigner(psi)
    rot = init.to(psi.dtype)
    value = (psi * flat_wigner(rot, lmax)).sum(-1)
    eye = torch.eye(3, dtype=psi.dtype, device=psi.device)
    for _ in range(steps):
        d_blocks = split_wigner(flat_wigner(rot, lmax))  # √(2l+1) D^l
        grad = psi.new_zeros(psi.shape[0], 3)
        h = psi.new_zeros(psi.shape[0], 3, 3)
        for l in range(1, lmax + 1):
            # ⟨Ψ_l, √(2l+1) D^l X⟩ = ⟨(D^l)ᵀ Ψ_l, √(2l+1) X⟩, with d_blocks carrying one √(2l+1)
            m = d_blocks[l].transpose(-1, -2) @ psi_blocks[l] / math.sqrt(2 * l + 1)
            grad = grad + torch.einsum("bij,kij->bk", m, gens[l])
            h = h + torch.einsum("bxy,jkxy->bjk", m, hess[l])
        top = torch.linalg.eigvalsh(h)[:, -1]
        lam = torch.clamp(top, min=0) + 1e-3 * value.abs().clamp_min(1.0)
        omega = -torch.linalg.solve(h - lam[:, None, None] * eye, grad[..., None])[..., 0]
        norm = omega.norm(dim=-1, keepdim=True)
        omega = omega * torch.clamp(max_step / norm.clamp_min(1e-30), max=1.0)
        accepted = torch.zeros_like(value, dtype=torch.bool)
        for _half in range(6):
            cand = rot @ torch.linalg.matrix_exp(torch.einsum("bk,kij->bij", omega, so3_basis))
            cand_value = (psi * flat_wigner(cand, lmax)).sum(-1)
            ok = (cand_value >= value) & ~accepted
            rot = torch.where(ok[:, None, None], cand, rot)
            value = torch.where(ok, cand_value, value)
            accepted |= ok
            if bool(accepted.all()):
                break
            omega = omega * 0.5
    return rot, value


class Readout:
    """One readout setting — how Ψ̂ becomes a rotation — shared by validation, test, predict,
    the plots and the benchmarks.

    Parameters
    ----------
    method : {"flat", "hierarchical", "refine"}
        ``flat``: argmax over every point of the grid (the paper: ``flat`` on ``healpix`` level
        5); ``hierarchical``: coarse to fine over the nested SO(3) HEALPix hierarchy to
        ``level``; ``refine``: hierarchical, then Newton ascent (see the module docstring).
    level : int
        SO(3) HEALPix level 0..7. For ``flat`` on a ``random`` or ``fibonacci`` grid without
        ``grid_size``, the grid has as many rotations as that HEALPix level (72 · 8^level).
    grid : {"healpix", "random", "fibonacci"}
        Grid of the ``flat`` readout; the other methods work on the HEALPix hierarchy only.
    grid_size : int, optional
        Rotations of a ``random`` / ``fibonacci`` grid (default: the HEALPix size of ``level``).
    grid_seed : int
        Seed of the ``random`` grid.
    top_k : int
        ``hierarchical`` / ``refine``: cells kept per level (≥ 4).
    refine_steps : int
        ``refine``: Newton iterations.
    cache_wigner : bool
        ``flat``: keep the grid's (N, M) Wigner matrix (the paper's way: 4.3 GB at level 5 in
        float32) instead of recomputing it chunk by chunk for every batch.
    cache_dtype : {"float32", "float16", "bfloat16"}
        Storage of that matrix: ``float16`` halves it (2.1 GB at level 5; its entries are
        bounded by √(2l+1) ≤ 3.6); scores are still computed in Ψ̂'s dtype, chunk by chunk.
    chunk_size : int
        ``flat``: grid points scored at once.

    Notes
    -----
    A readout works in the frame of Ψ̂, the network's. Rotations for users (labels, metrics,
    predictions) pass through :func:`equipose.data.label_frame.network_to_label`.
    """

    def __init__(self, method: str = "hierarchical", level: int = 5, grid: str = "healpix", grid_size: int | None = None,
                 grid_seed: int = 0, top_k: int = 8, refine_steps: int = 10, cache_wigner: bool = False,
                 cache_dtype: str = "float32", chunk_size: int = 65536):
        from .grids import GRID_KINDS

        method, grid = getattr(method, "value", method), getattr(grid, "value", grid)
        if method not in READOUT_METHODS:
            raise ValueError(f"`readout.method` must be one of {READOUT_METHODS}, got {method!r}.")
        if grid not in GRID_KINDS:
            raise ValueError(f"`readout.grid` must be one of {GRID_KINDS}, got {grid!r}.")
        self.level = check_level(level, "readout.level")
        if method == "flat" and self.level > MAX_GRID_LEVEL:
            raise ValueError(f"readout.level={self.level} with readout.method=flat scores all {72 * 8**self.level:,} rotations "
                             f"of the grid for every image; the flat readout stops at level {MAX_GRID_LEVEL}, use "
                             f"readout.method=hierarchical past it.")
        if method != "flat" and grid != "healpix":
            raise ValueError(f"readout.method={method!r} walks the SO(3) HEALPix hierarchy; readout.grid={grid!r} "
                             f"needs readout.method=flat.")
        if grid_size is not None and grid == "healpix":
            raise ValueError("`readout.grid_size` is for the random and fibonacci grids; the HEALPix grid's size "
                             "follows `readout.level`.")
        self.grid_size = None if grid_size is None else check_positive_int(grid_size, "readout.grid_size")
        self.top_k = check_positive_int(top_k, "readout.top_k")
        if self.top_k < 4:
            raise ValueError(f"`readout.top_k` must be ≥ 4 so that several modes survive, got {top_k}.")
        self.method, self.grid_kind, self.grid_seed = method, grid, int(grid_seed)
        self.refine_steps = check_positive_int(refine_steps, "readout.refine_steps")
        self.chunk_size = check_positive_int(chunk_size, "readout.chunk_size")
        self.cache_wigner = bool(cache_wigner)
        dtypes = {"float32": torch.float32, "float16": torch.float16, "bfloat16": torch.bfloat16}
        if cache_dtype not in dtypes:
            raise ValueError(f"`readout.cache_dtype` must be one of {tuple(dtypes)}, got {cache_dtype!r}.")
        self.cache_dtype, self._cache_torch_dtype = cache_dtype, dtypes[cache_dtype]
        self._grid = None  # (device, SO3Grid)
        self._wigner = None  # (device, dtype, lmax, (N, M))

    def config(self) -> dict:
        """The keyword arguments that rebuild this readout (checkpoints, metrics.json)."""
        return {"method": self.method, "level": self.level, "grid": self.grid_kind, "grid_size": self.grid_size,
                "grid_seed": self.grid_seed, "top_k": self.top_k, "refine_steps": self.refine_steps,
                "cache_wigner": self.cache_wigner, "cache_dtype": self.cache_dtype, "chunk_size": self.chunk_size}

    def __repr__(self) -> str:
        return "Readout(" + ", ".join(f"{k}={v!r}" for k, v in self.config().items()) + ")"

    def grid(self, device: torch.device | str | None = None):
        """The ``flat`` readout's grid (:class:`~equipose.so3.SO3Grid`), built once per device."""
        from .grids import so3_grid

        device = torch.device(device or "cpu")
        if self._grid is None or self._grid[0] != device:
            size = self.grid_size if self.grid_kind != "healpix" else None
            self._grid = (device, so3_grid(self.grid_kind, level=self.level, size=size, seed=self.grid_seed, device=device))
        return self._grid[1]

    def _grid_wigner(self, psi: torch.Tensor, lmax: int) -> torch.Tensor | None:
        if not self.cache_wigner:
            return None
        key = (psi.device, psi.dtype, lmax)
        if self._wigner is None or self._wigner[0] != key:
            if self.grid_kind == "healpix":  # straight from the grid's angles, chunked (no rotation matrices)
                from .grids import so3_healpix_angles
                from .wigner import flat_wigner_from_angles

                a, b, g = (x.to(psi.dtype) for x in so3_healpix_angles(self.level, device=psi.device))
                matrix = flat_wigner_from_angles(a, b, g, lmax)
            else:
                matrix = flat_wigner(self.grid(psi.device).rotations.to(psi.dtype), lmax)
            self._wigner = (key, matrix.to(self._cache_torch_dtype))
        return self._wigner[1]

    @torch.no_grad()
    def __call__(self, psi: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Rotations (B, 3, 3) maximising ``⟨Ψ̂, flat_wigner(R)⟩`` and their scores (B,).

        Parameters
        ----------
        psi : torch.Tensor
            Shape (B, M), the network's frame.
        """
        lmax = _check_psi(psi, None)
        if self.method == "flat":
            return readout_flat(psi, self.grid(psi.device), grid_wigner=self._grid_wigner(psi, lmax), chunk_size=self.chunk_size)
        rot, score = readout_hierarchical(psi, self.level, top_k=self.top_k)
        if self.method == "refine":
            rot, score = readout_refine(psi, rot, steps=self.refine_steps)
        return rot, score
