"""SO(3) distribution plots in the style of IPDF and image2sphere.

Each grid rotation R is drawn at the S² point ``R e_y`` (e3nn's pole; Mollweide projection of
longitude α and latitude π/2 − β of its Y-X-Y angles), coloured by its tilt γ (cyclic colour
map) and sized by its probability; ground truths are drawn as circles of their tilt's colour.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import torch  # noqa: E402

from equipose import so3  # noqa: E402

__all__ = ["plot_so3_distribution"]


def _coords(rotations: torch.Tensor):
    alpha, beta, gamma = so3.matrix_to_angles(rotations.double())
    lon = torch.remainder(alpha + math.pi, 2 * math.pi) - math.pi
    return lon.numpy(), (math.pi / 2 - beta).numpy(), (torch.remainder(gamma, 2 * math.pi) / (2 * math.pi)).numpy()


def plot_so3_distribution(probabilities: torch.Tensor, grid: torch.Tensor, truth: torch.Tensor | None = None,
                          path: str | None = None, top: int = 2000, title: str | None = None):
    """Plot one distribution over a grid.

    Parameters
    ----------
    probabilities : torch.Tensor
        (N,) probabilities of the grid rotations.
    grid : torch.Tensor
        (N, 3, 3) rotations.
    truth : torch.Tensor, optional
        (3, 3) or (K, 3, 3) ground truth(s).
    path : str, optional
        Where to save a PNG.
    top : int
        Only the ``top`` most probable grid points are drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    p = probabilities.detach().double().cpu()
    idx = torch.argsort(p, descending=True)[:top]
    lon, lat, tilt = _coords(grid.detach().cpu()[idx])
    size = (p[idx] / p.max()).numpy() * 200 + 1
    fig = plt.figure(figsize=(8, 4.2))
    ax = fig.add_subplot(111, projection="mollweide")
    cmap = plt.get_cmap("hsv")
    ax.scatter(lon, lat, s=size, c=cmap(tilt), linewidths=0, alpha=0.8)
    if truth is not None:
        t = truth.detach().cpu().reshape(-1, 3, 3)
        tlon, tlat, ttilt = _coords(t)
        ax.scatter(tlon, tlat, s=300, facecolors="none", edgecolors=cmap(ttilt), linewidths=2)
    ax.grid(True, alpha=0.3)
    ax.set_xticklabels([])
    if title:
        ax.set_title(title)
    if path is not None:
        fig.savefig(path, dpi=100, bbox_inches="tight")
    return fig


def close(fig) -> None:
    plt.close(fig)


