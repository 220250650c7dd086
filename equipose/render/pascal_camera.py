"""The PASCAL3D+ camera, as the release's ``project_3d.m`` defines it, for rendering.

A viewpoint is ``(azimuth, elevation, theta)`` in degrees, a ``distance`` and a pinhole camera
(``focal``, ``viewport``, principal point ``(px, py)`` in pixels). ``project_3d`` puts the camera
at ``C = d (cos e sin a, −cos e cos a, sin e)`` in the CAD frame (+z up; azimuth 0 looks at the
model's −y side, its front), maps a CAD point to PASCAL's camera frame ``X_c = R_x(−(π/2 − e))
R_z(−a) (X − C)`` (x right, y up, looking along −z), divides by depth with the scale
``viewport · focal``, rotates the image plane by θ and flips y::

    (u, v) = (px, py) + diag(1, −1) · R2(θ) · viewport · focal · (x_c, y_c) / (−z_c)

:func:`cad_to_camera` writes the same map in equipose's camera frame
(:mod:`equipose.render.camera`: column axis +x, row axis +z, looking along −y), which a
rasteriser takes as it is: the in-plane rotation and the flip become a rotation about the
optical axis, applied before the division (it commutes with it).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["cad_to_camera", "camera_to_pixels"]


def cad_to_camera(azimuth: float, elevation: float, theta: float, distance: float) -> tuple[np.ndarray, np.ndarray]:
    """The rigid map of a PASCAL3D+ viewpoint: CAD point X → ``rotation @ X + translation`` in
    equipose's camera frame.

    Parameters
    ----------
    azimuth, elevation, theta : float
        Degrees, as in the release's ``record.objects(i).viewpoint``.
    distance : float
        Camera distance from the CAD origin (CAD units).

    Returns
    -------
    rotation : (3, 3) ndarray
    translation : (3,) ndarray
        The CAD origin in the camera frame: ``(0, −distance, 0)``, on the optical axis.
    """
    a, e, t = math.radians(azimuth), math.radians(elevation), math.radians(theta)
    centre = distance * np.array([math.cos(e) * math.sin(a), -math.cos(e) * math.cos(a), math.sin(e)])
    ca, sa = math.cos(-a), math.sin(-a)
    ce, se = math.cos(-(math.pi / 2 - e)), math.sin(-(math.pi / 2 - e))
    rz = np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ce, -se], [0.0, se, ce]])
    pascal = rx @ rz  # CAD → PASCAL camera axes (x right, y up, z towards the viewer)
    ct, st = math.cos(t), math.sin(t)
    # image (u, v) = (x', −y') with (x', y') = R2(θ)(x_c, y_c); depth −z_c → equipose (x, y, z) = (x', z_c, −y')
    in_plane = np.array([[ct, -st, 0.0], [0.0, 0.0, 1.0], [-st, -ct, 0.0]])
    rotation = in_plane @ pascal
    return rotation, -rotation @ centre


def camera_to_pixels(points: np.ndarray, focal: float, viewport: float, px: float, py: float) -> np.ndarray:
    """(N, 3) points in equipose's camera frame → (N, 2) pixel coordinates ``(u, v)`` =
    (column, row) of ``project_3d`` for the principal point ``(px, py)``.

    The coordinates are continuous: pass ``(px, py)`` 0-based (pixel i spans [i, i + 1]) to get
    0-based coordinates, as the rasteriser uses; the release stores them 1-based (MATLAB), so
    a writer adds 0.5 — the centre of 0-based pixel i is i + 0.5, of 1-based pixel i + 1."""
    p = np.asarray(points, dtype=np.float64)
    depth = -p[:, 1]
    scale = focal * viewport
    return np.stack([px + scale * p[:, 0] / depth, py + scale * p[:, 2] / depth], axis=1)
