"""From an image feature map to harmonic coefficients on S² (the "spherical mapper").

:class:`SphericalMapper` (the paper, after image2sphere): the feature map is treated as the
orthographic image of a hemisphere facing the camera. Points of a HEALPix S² grid within
``max_beta`` of the +y pole (e3nn's pole) are projected orthographically: the point (x, y, z)
is read at feature-map **row coordinate z and column coordinate x**, both scaled to
``coverage`` of the map's [−1, 1] extent. Features are interpolated there — image2sphere's
learnable Gaussian weights (σ = 0.2 on the [−1, 1]² grid, each point's weights summing to 1)
or fixed bilinear sampling — tapered linearly to 0 between ``taper_beta`` (75°) and
``max_beta`` (90°), passed through a ReLU (as image2sphere), and transformed to spherical
harmonics up to L by quadrature over the points used.

Grid points used: in training a random subset of ``train_subset`` points (paper: 20) per
forward; in evaluation ``eval_subset`` (default ``None``: every point, deterministic —
image2sphere subsamples in evaluation too; set ``eval_subset=20`` to reproduce that). The
harmonic transform averages over the points used (``normalization="mean"``), so that a subset
is an unbiased estimate of the full-grid coefficients and training and evaluation agree in
scale; image2sphere divides the sum by √n instead (``normalization="sqrt"``).

:class:`MLPMapper` (the paper's "Fourier projection" ablation): global average pooling, then an
MLP that outputs the coefficients directly (no geometry).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from e3nn.nn import S2Activation

from equipose import so3

from .irreps import s2_irreps

__all__ = ["SphericalMapper", "MLPMapper", "MAPPERS", "INTERPOLATIONS"]

MAPPERS = ("spherical", "mlp")
INTERPOLATIONS = ("gaussian", "bilinear")


class SphericalMapper(nn.Module):
    """Orthographic image-to-hemisphere projection followed by a spherical-harmonic transform.

    Parameters
    ----------
    channels : int
        Feature channels C′ (kept).
    feature_size : (int, int)
        Height and width (h, w) of the feature map.
    lmax : int
        Degree L of the output harmonics.
    level : int
        HEALPix level of the S² grid (paper: 2).
    max_beta, taper_beta : float
        Hemisphere radius and start of the edge taper, radians (90°, 75°).
    interpolation : {"gaussian", "bilinear"}
    sigma, coverage : float
        Gaussian width and the fraction of the map the hemisphere covers (0.2, 0.9).
    train_subset, eval_subset : int or None
        Points used per forward in training / evaluation; ``None`` uses all.
    normalization : {"mean", "sqrt"}

    Shapes
    ------
    (B, C′, h, w) → (B, C′, (L+1)²).
    """

    def __init__(
        self,
        channels: int,
        feature_size: tuple[int, int],
        lmax: int,
        level: int = 2,
        max_beta: float = math.pi / 2,
        taper_beta: float = math.radians(75),
        interpolation: str = "gaussian",
        sigma: float = 0.2,
        coverage: float = 0.9,
        train_subset: int | None = 20,
        eval_subset: int | None = None,
        normalization: str = "mean",
    ):
        super().__init__()
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"`interpolation` must be one of {INTERPOLATIONS}, got {interpolation!r}.")
        if normalization not in ("mean", "sqrt"):
            raise ValueError(f"`normalization` must be 'mean' or 'sqrt', got {normalization!r}.")
        alpha, beta = so3.s2_healpix_grid(level, max_beta, dtype=torch.float64)
        xyz = torch.stack([torch.sin(beta) * torch.sin(alpha), torch.cos(beta), torch.sin(beta) * torch.cos(alpha)], -1)
        radius = xyz[:, [0, 2]].norm(dim=1).max()
        rows, cols = coverage * xyz[:, 2] / radius, coverage * xyz[:, 0] / radius  # in [−1, 1]
        if taper_beta < max_beta:
            taper = ((beta - max_beta) / (taper_beta - max_beta)).clamp(max=1.0)
        else:
            taper = torch.ones_like(beta)
        h, w = feature_size
        self.interpolation = interpolation
        if interpolation == "gaussian":
            gy, gx = torch.meshgrid(torch.linspace(-1, 1, h, dtype=torch.float64), torch.linspace(-1, 1, w, dtype=torch.float64), indexing="ij")
            d2 = (gy[..., None] - rows) ** 2 + (gx[..., None] - cols) ** 2  # (h, w, n)
            kernel = torch.exp(-d2 / (2 * sigma**2))
            kernel = kernel / kernel.sum((0, 1), keepdim=True)
            self.weight = nn.Parameter((kernel * taper).float())
        else:
            self.register_buffer("sample_grid", torch.stack([cols, rows], -1).float()[None, None], persistent=False)  # (1, 1, n, 2) as (x, y)
            self.register_buffer("taper", taper.float(), persistent=False)
        self.register_buffer("harmonics", so3.spherical_harmonics_alpha_beta(alpha, beta, lmax).float(), persistent=False)  # (n, (L+1)²)
        self.n_points = alpha.numel()
        self.train_subset, self.eval_subset = train_subset, eval_subset
        self.normalization = normalization
        self.channels, self.feature_size, self.lmax = channels, tuple(feature_size), lmax

    def _points(self, device) -> torch.Tensor | None:
        subset = self.train_subset if self.training else self.eval_subset
        if subset is None or subset >= self.n_points:
            return None
        return torch.randperm(self.n_points, device=device)[:subset]

    def sample(self, x: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        """Features at the grid points, (B, C′, h, w) → (B, C′, n) (after the taper and ReLU)."""
        if tuple(x.shape[-2:]) != self.feature_size:
            raise ValueError(f"feature map must be {self.feature_size}, got {tuple(x.shape[-2:])}; set `feature_size`.")
        if self.interpolation == "gaussian":
            weight = self.weight if idx is None else self.weight[..., idx]
            values = torch.einsum("bchw,hwn->bcn", x, weight.to(x.dtype))
        else:
            grid = self.sample_grid if idx is None else self.sample_grid[:, :, idx]
            taper = self.taper if idx is None else self.taper[idx]
            grid = grid.to(x.dtype).expand(x.shape[0], -1, -1, -1)  # one sampling grid per batch item
            values = F.grid_sample(x, grid, mode="bilinear", align_corners=True)[:, :, 0] * taper.to(x.dtype)
        return torch.relu(values)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        idx = self._points(x.device)
        values = self.sample(x, idx)
        y = self.harmonics if idx is None else self.harmonics[idx]
        scale = y.shape[0] if self.normalization == "mean" else y.shape[0] ** 0.5
        return torch.einsum("ni,bcn->bci", y.to(x.dtype), values) / scale


class MLPMapper(nn.Module):
    """Pooled features → MLP → S² harmonic coefficients → S² activation (paper: "Fourier
    projection"; image2sphere's ``HarmonicS2Projector``, the baseline of the mapper ablation).

    Global average pooling, ``Linear(C′, hidden)``, ReLU, ``Linear(hidden, C′·(L+1)²)``, then a
    pointwise ReLU on the sphere (:class:`e3nn.nn.S2Activation`: to a Kostelec–Rockmore grid of
    ``s2_resolution`` points per side, ReLU, back to degree L; image2sphere: 20), so that the
    mapper's output is a non-linear spherical signal as the spherical mapper's is.

    Parameters
    ----------
    channels : int
        Feature channels C′ (kept).
    lmax : int
    hidden : int
        Width of the MLP's hidden layer (image2sphere: 512).
    s2_activation : bool
        Apply the S² activation (image2sphere); ``False`` is the bare MLP.
    s2_resolution : int

    Shapes
    ------
    (B, C′, h, w) → (B, C′, (L+1)²), coefficients in e3nn's order (l, m), component normalised.
    """

    def __init__(self, channels: int, lmax: int, hidden: int = 512, s2_activation: bool = True, s2_resolution: int = 20):
        super().__init__()
        self.mlp = nn.Sequential(nn.Linear(channels, hidden), nn.ReLU(), nn.Linear(hidden, channels * (lmax + 1) ** 2))
        self.act = S2Activation(s2_irreps(lmax), torch.relu, s2_resolution) if s2_activation else nn.Identity()
        self.channels, self.lmax = channels, lmax

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        coeffs = self.mlp(x.mean(dim=(2, 3))).reshape(x.shape[0], self.channels, (self.lmax + 1) ** 2)
        return self.act(coeffs)
