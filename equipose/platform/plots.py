"""SO(3) distribution plots in the style of IPDF and image2sphere.

Each grid rotation R is drawn at its first two e3nn Y-X-Y Euler angles — longitude α and
latitude π/2 − β, i.e. the S² point ``R e_y``, in a Mollweide projection — coloured by the third
angle γ (a cyclic colour map, shown as a colour wheel) and sized by its probability. Ground
truths are drawn as open circles of their γ's colour, a predicted rotation as a black cross
(coloured by its γ when there is no distribution to read it from). Callers
pass grid, truths and predictions in one frame — the platform's is the label frame
(object-to-camera, :meth:`equipose.platform.PoseModule.distribution`).
"""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import torch
from matplotlib.figure import Figure

from equipose import so3

__all__ = ["plot_so3_distribution", "plot_prediction", "plot_error_histograms", "plot_degree_fit", "ERROR_BINS",
           "mollweide_coords", "close"]

ERROR_BINS = np.arange(0, 181, 10)  # degrees: 18 bins of 10°; the last holds the half turns

CMAP = "hsv"


def mollweide_coords(rotations: torch.Tensor) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plot coordinates of rotations (N, 3, 3): longitude α ∈ [−π, π), latitude π/2 − β, and
    γ / 2π ∈ [0, 1) (the colour)."""
    alpha, beta, gamma = so3.matrix_to_angles(rotations.detach().double().cpu())
    lon = torch.remainder(alpha + math.pi, 2 * math.pi) - math.pi
    return lon.numpy(), (math.pi / 2 - beta).numpy(), (torch.remainder(gamma, 2 * math.pi) / (2 * math.pi)).numpy()


def _draw(ax, probabilities, grid, truth=None, prediction=None, top: int = 2000) -> None:
    p = probabilities.detach().double().cpu()
    idx = torch.argsort(p, descending=True)[:top]
    lon, lat, tilt = mollweide_coords(grid[idx])
    size = (p[idx] / p.max()).numpy() * 200 + 1
    cmap = matplotlib.colormaps[CMAP]
    ax.scatter(lon, lat, s=size, c=cmap(tilt), linewidths=0, alpha=0.8, label="distribution")
    if truth is not None:
        tlon, tlat, ttilt = mollweide_coords(truth.reshape(-1, 3, 3))
        ax.scatter(tlon, tlat, s=300, facecolors="none", edgecolors=cmap(ttilt), linewidths=2, label="ground truth")
    if prediction is not None:
        plon, plat, ptilt = mollweide_coords(prediction.reshape(-1, 3, 3))
        ax.scatter(plon, plat, s=220, marker="x", c="black", linewidths=3, label="prediction", zorder=5)
    ax.grid(True, alpha=0.3)
    ax.set_xticklabels([])


def _colour_wheel(fig, rect) -> None:
    ax = fig.add_axes(rect, projection="polar")
    theta = np.linspace(0, 2 * np.pi, 256)
    ax.scatter(theta, np.ones_like(theta), c=matplotlib.colormaps[CMAP](theta / (2 * np.pi)), s=30, linewidths=0)
    ax.set_yticks([])
    ax.set_xticks([0, np.pi / 2, np.pi, 3 * np.pi / 2], ["0°", "90°", "180°", "270°"], fontsize=6)
    ax.set_ylim(0, 1.2)
    ax.set_title("γ", fontsize=8)
    ax.spines["polar"].set_visible(False)


def plot_so3_distribution(probabilities: torch.Tensor, grid: torch.Tensor, truth: torch.Tensor | None = None,
                          path: str | None = None, top: int = 2000, title: str | None = None,
                          prediction: torch.Tensor | None = None):
    """Plot one distribution over a grid.

    Parameters
    ----------
    probabilities : torch.Tensor
        (N,) probabilities of the grid rotations.
    grid : torch.Tensor
        (N, 3, 3) rotations, in the same frame as ``truth`` and ``prediction``.
    truth : torch.Tensor, optional
        (3, 3) or (K, 3, 3) ground truth(s): open circles.
    path : str, optional
        Where to save a PNG.
    top : int
        Only the ``top`` most probable grid points are drawn.
    prediction : torch.Tensor, optional
        (3, 3) predicted rotation: a cross.

    Returns
    -------
    matplotlib.figure.Figure
        Its first axes holds the Mollweide plot, with the distribution, truths and prediction
        as its collections 0, 1, 2 (those given).
    """
    fig = Figure(figsize=(8, 4.2))  # no pyplot state
    ax = fig.add_subplot(111, projection="mollweide")
    _draw(ax, probabilities, grid, truth, prediction, top)
    _colour_wheel(fig, [0.86, 0.05, 0.12, 0.22])
    if title:
        ax.set_title(title)
    if path is not None:
        fig.savefig(path, dpi=100, bbox_inches="tight")
    return fig


def plot_prediction(image: np.ndarray, probabilities: torch.Tensor | None, grid: torch.Tensor | None,
                    prediction: torch.Tensor, path: str | None = None, title: str | None = None, top: int = 2000):
    """The input image beside its SO(3) distribution with the predicted rotation marked.

    Parameters
    ----------
    image : np.ndarray
        (H, W) or (H, W, 3) uint8 image as given to the model.
    probabilities, grid : torch.Tensor, optional
        (N,) and (N, 3, 3) as :func:`plot_so3_distribution`; ``None`` for heads without a
        distribution (only the prediction is drawn).
    prediction : torch.Tensor
        (3, 3), the same frame as ``grid``.

    Returns
    -------
    matplotlib.figure.Figure
        Axes 0 is the image, axes 1 the Mollweide plot.
    """
    fig = Figure(figsize=(11, 4.2))
    ax_img = fig.add_axes([0.02, 0.08, 0.25, 0.84])
    ax_img.imshow(image, cmap="gray" if image.ndim == 2 else None)
    ax_img.set_axis_off()
    if title:
        ax_img.set_title(title, fontsize=9)
    ax = fig.add_axes([0.30, 0.08, 0.58, 0.84], projection="mollweide")
    if probabilities is None:
        plon, plat, ptilt = mollweide_coords(prediction.reshape(-1, 3, 3))
        ax.scatter(plon, plat, s=220, marker="x", c=[matplotlib.colormaps[CMAP](ptilt[0])], linewidths=3, label="prediction")
        ax.grid(True, alpha=0.3)
        ax.set_xticklabels([])
    else:
        _draw(ax, probabilities, grid, None, prediction, top)
    _colour_wheel(fig, [0.89, 0.06, 0.1, 0.25])
    if path is not None:
        fig.savefig(path, dpi=100, bbox_inches="tight")
    return fig


def plot_error_histograms(errors, classes, class_names, path: str | None = None, title: str | None = None):
    """Histograms of the test errors, one panel per class (bins :data:`ERROR_BINS`, degrees).

    They tell a spread of errors (a model that has not learnt a class) from a peak at 150–180°
    (half turns: a model that is, or nearly is, symmetric under a 180° rotation).

    Parameters
    ----------
    errors : array-like
        (N,) geodesic errors in degrees.
    classes : array-like
        (N,) class indices into ``class_names``.

    Returns
    -------
    matplotlib.figure.Figure
        One axes per class present, in ``class_names`` order; its bars are the counts.
    """
    errors, classes = np.asarray(errors, dtype=float), np.asarray(classes, dtype=int)
    present = [c for c in range(len(class_names)) if (classes == c).any()]
    cols = min(5, max(1, len(present)))
    rows = max(1, math.ceil(len(present) / cols))
    fig = Figure(figsize=(3.2 * cols, 2.4 * rows))
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax, c in zip(axes.flat, present):
        err = errors[classes == c]
        ax.hist(err, bins=ERROR_BINS, color="tab:blue")
        median = np.sort(err)[(len(err) - 1) // 2]  # the lower middle value, as the metrics (torch.median)
        ax.set_title(f"{class_names[c]} (median {median:.0f}°)", fontsize=9)
        ax.set_xlim(0, 180)
        ax.set_xticks([0, 45, 90, 135, 180])
    for ax in list(axes.flat)[len(present):]:
        ax.set_axis_off()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=100)
    return fig


def plot_degree_fit(values: dict, lmax: int, path: str | None = None, prefix: str = "", title: str | None = None):
    """The per-degree diagnostic of a test record (:class:`~equipose.platform.metrics.DegreeFitMetric`):
    ``fit`` and ``cosine`` (left axes, 1 = learned exactly) and ``residual`` (right axes,
    0 = exact, 1 = as far as a zero prediction) against the degree l = 0..L.

    Parameters
    ----------
    values : dict
        A test record holding ``<prefix>degree_<measure>_l<l>`` for every measure and degree.
    lmax : int
    prefix : str
        ``""`` (the mean over classes), ``"asymmetric/"`` or ``"global/"``.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes; their lines' y data are the record's values in degree order.
    """
    degrees = np.arange(lmax + 1)
    read = lambda m: np.array([values[f"{prefix}degree_{m}_l{l}"] for l in degrees], dtype=float)  # noqa: E731
    fig = Figure(figsize=(7.5, 3.0))
    left, right = fig.subplots(1, 2)
    left.plot(degrees, read("fit"), "o-", label="fit ⟨Ψ̂_l, Ψ_l⟩ / ‖Ψ_l‖²")
    left.plot(degrees, read("cosine"), "s--", label="cos ∠(Ψ̂_l, Ψ_l)")
    left.axhline(1.0, color="gray", lw=0.8)
    left.axhline(0.0, color="gray", lw=0.8)
    left.set_xlabel("degree l")
    left.legend(fontsize=8)
    right.plot(degrees, read("residual"), "o-", color="tab:red", label="‖Ψ̂_l − Ψ_l‖ / ‖Ψ_l‖")
    right.axhline(1.0, color="gray", lw=0.8)
    right.set_xlabel("degree l")
    right.set_ylim(bottom=0)
    right.legend(fontsize=8)
    for ax in (left, right):
        ax.set_xticks(degrees)
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"per-degree fit of Ψ̂ on the test set ({prefix or 'class mean'})", fontsize=10)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=100)
    return fig


def close(fig) -> None:
    """Release a figure of this module: they are matplotlib ``Figure`` objects outside pyplot's
    state, freed with their last reference; kept so that callers need not know."""
    fig.clear()
