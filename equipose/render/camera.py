"""The camera convention of every rendered dataset, written down once.

- Camera frame = e3nn's axes. The camera looks along **−y** from the +y side; the image
  **column** axis is **+x** (left to right) and the image **row** axis is **+z** (top to bottom),
  so "up" in the image is −z. This is the frame of the spherical mapper, which reads the
  hemisphere y ≥ 0 at feature-map (row, column) = (z, x).
- Projection is **orthographic**: a camera-frame point (x, y, z) with |x|, |z| ≤ 1 lands at
  pixel ``column = (x + 1) / 2 · W``, ``row = (z + 1) / 2 · H``. Meshes are centred at their
  bounding-box centre and scaled into the unit ball, so every rotation stays in view.
- A label R is the **object rotation in the camera frame**: model point p is seen at
  ``p_cam = R p``. An in-plane image rotation by θ is the camera-frame rotation ``g = R_y(θ)``,
  which changes the label to ``g R``.
- Shading is Lambertian with flat face normals and one directional light from the camera side,
  above and to the left (``LIGHT``, so that faces at different angles differ in brightness),
  plus ambient: ``intensity = ambient + (1 − ambient) · max(0, n_cam · LIGHT)`` times the colour.
"""

from __future__ import annotations

import numpy as np

__all__ = ["AMBIENT", "LIGHT", "normalize_vertices", "project"]

AMBIENT = 0.25
LIGHT = np.array([-0.35, 1.0, -0.5]) / np.linalg.norm([-0.35, 1.0, -0.5])
MARGIN = 0.95  # meshes fill this fraction of the unit ball


def normalize_vertices(vertices: np.ndarray) -> np.ndarray:
    """Centre at the bounding-box centre and scale so the farthest vertex is at ``MARGIN``."""
    v = np.asarray(vertices, dtype=np.float64)
    v = v - (v.min(0) + v.max(0)) / 2
    return v * (MARGIN / np.linalg.norm(v, axis=1).max())


def project(points_cam: np.ndarray, size: int) -> np.ndarray:
    """(N, 3) camera-frame points → (N, 2) continuous pixel coordinates (row, column)."""
    return np.stack([(points_cam[:, 2] + 1) / 2 * size, (points_cam[:, 0] + 1) / 2 * size], axis=1)
