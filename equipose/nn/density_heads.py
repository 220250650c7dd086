"""The peers' heads: IPDF, matrix Fisher and rotation Laplace, on the shared backbone.

They replace the paper's mapper → S² conv → SO(3) conv trunk: the backbone's reduced feature
map (B, C′, h, w) is averaged over space to a vector (B, C′), as the peers' ResNet heads do,
and each method maps that vector to its own raw output. Every density head gives a
log-density over SO(3) with respect to IPDF's measure (total volume π², uniform = −2 ln π), so
that log-likelihoods compare across methods, and rotations in the **network's frame**
(:mod:`equipose.data.label_frame`), like :class:`~equipose.nn.heads.PoseHead`.

- :class:`MatrixDensityHead` — ``fisher`` (Mohlin et al., NeurIPS 2020) and ``laplace`` (Yin
  et al., ICLR 2023): an MLP ``C′ → hidden → 9`` gives A (row-major); density and mode from
  :mod:`equipose.so3.matrix_distributions`.
- :class:`IPDFHead` (Murphy et al., ICML 2021, "Implicit-PDF"): the raw output is the image
  feature (B, hidden) after one linear layer; an MLP scores (feature, rotation) pairs, the
  rotation matrix's 9 entries positionally encoded with ``frequencies`` octaves
  (``[sin(2^k π r), cos(2^k π r)]``) and projected to ``hidden`` — added to the image
  projection, then ``layers`` ReLU layers of width ``hidden`` to one score. The density on a
  grid of N equal-volume cells is ``softmax(score) · N / π²``. Departure from the paper, for
  CPU scale: width 256 and 2 hidden layers (the paper's SYMSOL model: 4 × 256 after the
  first, 3 frequencies) are configurable (``hidden``, ``layers``, ``frequencies``).
"""

from __future__ import annotations

import math

import torch
from torch import nn

from equipose import so3
from equipose.so3 import check_level

from .heads import RotationHead

__all__ = ["DENSITY_HEADS", "MatrixDensityHead", "IPDFHead", "build_density_head"]

DENSITY_HEADS = ("ipdf", "fisher", "laplace")


def _pool(fmap: torch.Tensor) -> torch.Tensor:
    if fmap.dim() != 4:
        raise ValueError(f"the feature map must have shape (B, C, h, w), got {tuple(fmap.shape)}.")
    return fmap.mean(dim=(-2, -1))


def _as_sets(rotations: torch.Tensor) -> torch.Tensor:
    """Rotations (B, 3, 3) as sets of one (B, 1, 3, 3); sets (B, K, 3, 3) unchanged."""
    return rotations[:, None] if rotations.dim() == 3 else rotations


def _set_mean(log_p: torch.Tensor, n_equiv: torch.Tensor | None) -> torch.Tensor:
    """Mean (B,) of log-densities (B, K) over each set's first ``n_equiv`` members (all without)."""
    if n_equiv is None:
        return log_p.mean(dim=1)
    valid = torch.arange(log_p.shape[1], device=log_p.device)[None] < n_equiv.to(log_p.device)[:, None]
    return (log_p * valid).sum(dim=1) / valid.sum(dim=1)


class _DensityHead(RotationHead):
    """A head with a density on SO(3): :meth:`grid_log_density` gives the distribution."""

    has_density = True

    def grid_log_density(self, raw: torch.Tensor, grid: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def distribution(self, raw: torch.Tensor, level: int) -> torch.Tensor:
        """The density at each point of the level's grid times the cell volume π²/N,
        renormalised (the softmax of the grid log-density), (B, N)."""
        grid = so3.so3_healpix_grid(level, device=raw.device)
        return torch.softmax(self.grid_log_density(raw, grid), dim=1)


class MatrixDensityHead(_DensityHead):
    """Feature map (B, C′, h, w) → A (B, 9), the parameter of a matrix Fisher or rotation
    Laplace density; see the module docstring.

    Parameters
    ----------
    name : {"fisher", "laplace"}
    in_channels : int
        C′.
    hidden : int
        Width of the MLP's hidden layer.
    """

    def __init__(self, name: str, in_channels: int, hidden: int = 256):
        super().__init__()
        if name not in ("fisher", "laplace"):
            raise ValueError(f"`name` must be 'fisher' or 'laplace', got {name!r}.")
        self.name, self.out_dim = name, 9
        self.mlp = nn.Sequential(nn.Linear(in_channels, hidden), nn.ReLU(), nn.Linear(hidden, 9))

    def forward(self, fmap: torch.Tensor) -> torch.Tensor:
        return self.mlp(_pool(fmap))

    @staticmethod
    def _matrix(raw: torch.Tensor) -> torch.Tensor:
        if raw.dim() != 2 or raw.shape[1] != 9:
            raise ValueError(f"the raw output must have shape (B, 9), got {tuple(raw.shape)}.")
        return raw.reshape(-1, 3, 3)

    def log_density(self, raw: torch.Tensor, rotations: torch.Tensor) -> torch.Tensor:
        """log p (B, K) of rotations (B, K, 3, 3) (or (B,) for (B, 3, 3)), network frame."""
        a = self._matrix(raw)
        if self.name == "fisher":
            return so3.matrix_fisher_log_density(a, rotations)
        return so3.rotation_laplace_log_density(a, rotations)

    def grid_log_density(self, raw: torch.Tensor, grid: torch.Tensor) -> torch.Tensor:
        """log p (B, N) at every rotation of a grid (N, 3, 3)."""
        return self.log_density(raw, grid[None].expand(raw.shape[0], -1, -1, -1))

    def to_rotation(self, raw: torch.Tensor) -> torch.Tensor:
        """The mode U Vᵀ (B, 3, 3) of the proper SVD of A."""
        return so3.matrix_mode(self._matrix(raw))

    def rotations(self, raw: torch.Tensor, readout: so3.Readout | None = None) -> torch.Tensor:
        """The mode (:meth:`to_rotation`); ``readout`` unused."""
        return self.to_rotation(raw)

    def log_likelihood(self, raw: torch.Tensor, rotations: torch.Tensor, level: int | None = None,
                       n_equiv: torch.Tensor | None = None) -> torch.Tensor:
        """The exact log-density (B,) at rotations (B, 3, 3) or sets (B, K, 3, 3) (a set's
        mean over its first ``n_equiv``); ``level`` unused."""
        return _set_mean(self.log_density(raw, _as_sets(rotations)), n_equiv)


def positional_encoding(rotations: torch.Tensor, frequencies: int) -> torch.Tensor:
    """IPDF's encoding of rotations (..., 3, 3): the 9 entries r and ``sin(2^k π r)``,
    ``cos(2^k π r)`` for k < ``frequencies``; shape (..., 9 · (1 + 2 · frequencies))."""
    r = rotations.flatten(-2)
    parts = [r]
    for k in range(frequencies):
        parts += [torch.sin(2**k * math.pi * r), torch.cos(2**k * math.pi * r)]
    return torch.cat(parts, dim=-1)


class IPDFHead(_DensityHead):
    """Implicit-PDF: feature map (B, C′, h, w) → image code (B, hidden); :meth:`score` rates
    (code, rotation) pairs; see the module docstring.

    Parameters
    ----------
    in_channels : int
        C′.
    hidden : int
        Width of the scoring MLP.
    layers : int
        ReLU layers after the first (image + rotation) one.
    frequencies : int
        Octaves of the rotation's positional encoding.
    """

    def __init__(self, in_channels: int, hidden: int = 256, layers: int = 2, frequencies: int = 3):
        super().__init__()
        if layers < 1 or frequencies < 0:
            raise ValueError(f"`layers` must be ≥ 1 and `frequencies` ≥ 0, got {layers}, {frequencies}.")
        self.name, self.out_dim, self.frequencies = "ipdf", hidden, frequencies
        self.image = nn.Linear(in_channels, hidden)
        self.rotation = nn.Linear(9 * (1 + 2 * frequencies), hidden, bias=False)
        body = []
        for _ in range(layers):
            body += [nn.ReLU(), nn.Linear(hidden, hidden)]
        self.body = nn.Sequential(*body, nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, fmap: torch.Tensor) -> torch.Tensor:
        return self.image(_pool(fmap))

    def score(self, raw: torch.Tensor, rotations: torch.Tensor) -> torch.Tensor:
        """Unnormalised log-density (B, N) of rotations (N, 3, 3), shared by the batch, or
        (B, N, 3, 3), one set per image."""
        if raw.dim() != 2 or raw.shape[1] != self.out_dim:
            raise ValueError(f"the raw output must have shape (B, {self.out_dim}), got {tuple(raw.shape)}.")
        rot = self.rotation(positional_encoding(rotations.to(raw.dtype), self.frequencies))  # (N or B N, hidden)
        h = raw[:, None, :] + (rot[None] if rot.dim() == 2 else rot)
        return self.body(h)[..., 0]

    @torch.no_grad()
    def rotations(self, raw: torch.Tensor, readout: so3.Readout | None = None) -> torch.Tensor:
        """The highest-scoring rotation (B, 3, 3), network frame, found as a
        :class:`~equipose.so3.Readout` setting says: ``flat`` scores every rotation of its grid
        (IPDF's evaluation), ``hierarchical`` walks the SO(3) HEALPix hierarchy to its level
        keeping ``top_k`` cells per level (:func:`equipose.so3.hierarchical_argmax`).
        ``refine`` is Newton ascent on Wigner scores and does not apply to IPDF."""
        if readout is None:
            raise ValueError("the ipdf head's rotation is found on an SO(3) grid: pass an equipose.so3.Readout.")
        if readout.method == "refine":
            raise ValueError("readout.method=refine ascends the Wigner-D score and does not apply to the ipdf head: "
                             "use readout.method=hierarchical or flat.")
        if readout.method == "flat":
            grid = readout.grid(raw.device).rotations.to(raw.dtype)
            step = max(1, readout.chunk_size // max(1, raw.shape[0]))  # (image, rotation) pairs scored at once ≈ chunk_size
            scores = torch.cat([self.score(raw, grid[i : i + step]) for i in range(0, grid.shape[0], step)], 1)
            return grid[scores.argmax(dim=1)]

        def at(lv, pixel, tilt):
            return so3.angles_to_matrix(*so3.so3_healpix_nested_angles(lv, pixel, tilt)).to(raw.dtype)

        def level_scores(lv):
            n = so3.so3_healpix_size(lv)
            pixel, tilt = torch.arange(n // (6 * 2**lv)).repeat(6 * 2**lv), torch.arange(6 * 2**lv).repeat_interleave(n // (6 * 2**lv))
            return pixel.to(raw.device), tilt.to(raw.device), self.score(raw, at(lv, pixel, tilt))

        rot, _ = so3.hierarchical_argmax(level_scores, lambda lv, p, t: self.score(raw, at(lv, p, t)),
                                         readout.level, top_k=readout.top_k)
        return rot.to(raw.dtype)

    def grid_log_density(self, raw: torch.Tensor, grid: torch.Tensor, chunk_size: int = 8192) -> torch.Tensor:
        """log p (B, N) on an equal-volume grid (N, 3, 3): ``log softmax(score) + log(N / π²)``."""
        scores = torch.cat([self.score(raw, grid[i : i + chunk_size]) for i in range(0, grid.shape[0], chunk_size)], 1)
        return torch.log_softmax(scores, dim=1) + math.log(grid.shape[0] / math.pi**2)

    def log_likelihood(self, raw: torch.Tensor, rotations: torch.Tensor, level: int,
                       n_equiv: torch.Tensor | None = None) -> torch.Tensor:
        """IPDF's protocol: the grid log-density (B,) of the cell of ``level`` nearest to each
        rotation (B, 3, 3), or a set's mean over its first ``n_equiv`` (B, K, 3, 3)."""
        level = check_level(level, "level")
        grid = so3.so3_healpix_grid(level, device=raw.device)
        nearest = so3.nearest_grid_index(_as_sets(rotations), level).to(raw.device)
        return _set_mean(self.grid_log_density(raw, grid).gather(1, nearest), n_equiv)


def build_density_head(name: str, in_channels: int, **options) -> nn.Module:
    """A density head by name (:data:`DENSITY_HEADS`)."""
    if name == "ipdf":
        return IPDFHead(in_channels, **options)
    if name in ("fisher", "laplace"):
        return MatrixDensityHead(name, in_channels, **options)
    raise ValueError(f"`head` must be one of {DENSITY_HEADS}, got {name!r}.")
