"""Procedural colour backgrounds for composited renders (``pascal3d-synth``)."""

from __future__ import annotations

import numpy as np

__all__ = ["background", "composite"]


def background(rng: np.random.Generator, width: int, height: int) -> np.ndarray:
    """A clutter image (height, width, 3) uint8: a two-colour gradient (sky and ground, or a
    wall), a few filled rectangles and ellipses of random colours, and pixel noise."""
    top, bottom = rng.uniform(0.1, 0.95, 3), rng.uniform(0.05, 0.8, 3)
    rows = np.linspace(0, 1, height)[:, None, None]
    img = top * (1 - rows) + bottom * rows + np.zeros((1, width, 1))
    vv, uu = np.mgrid[0:height, 0:width]
    for _ in range(int(rng.integers(2, 7))):
        colour = rng.uniform(0, 1, 3)
        cu, cv = rng.uniform(0, width), rng.uniform(0, height)
        su, sv = rng.uniform(0.05, 0.35) * width, rng.uniform(0.05, 0.35) * height
        if rng.random() < 0.5:
            inside = (np.abs(uu - cu) < su) & (np.abs(vv - cv) < sv)
        else:
            inside = ((uu - cu) / su) ** 2 + ((vv - cv) / sv) ** 2 < 1
        img[inside] = colour
    img = img + rng.normal(0, 0.03, img.shape)
    return np.clip(np.round(img * 255), 0, 255).astype(np.uint8)


def composite(rgb: np.ndarray, mask: np.ndarray, back: np.ndarray) -> np.ndarray:
    """``rgb`` where ``mask`` (H, W) is set, ``back`` elsewhere; all (H, W, 3) uint8."""
    return np.where(mask[..., None], rgb, back)
