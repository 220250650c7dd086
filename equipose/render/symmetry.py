"""Rotational symmetry groups of the SYMSOL solids, in model coordinates.

If ``S`` maps a mesh onto itself, an object rotation R and ``R S`` give the same image, so the
equivalent labels of an image rendered with R are ``{R S : S ∈ G}``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["polyhedron_group", "axial_group"]


def _frame(a, b):
    x = a / np.linalg.norm(a)
    y = b - (b @ x) * x
    y /= np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)], axis=1)


def polyhedron_group(vertices: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """All rotations (G, 3, 3) mapping a centred vertex set onto itself (12 for a tetrahedron,
    24 for a cube, 60 for an icosahedron)."""
    v = np.asarray(vertices, dtype=np.float64)
    v = v - v.mean(0)
    v1 = v[0]
    v2 = next(w for w in v[1:] if np.linalg.norm(np.cross(v1, w)) > 1e-3 * np.linalg.norm(v1) * np.linalg.norm(w))
    base = _frame(v1, v2)
    group = []
    for w1 in v:
        if abs(np.linalg.norm(w1) - np.linalg.norm(v1)) > tol:
            continue
        for w2 in v:
            if abs(np.linalg.norm(w2) - np.linalg.norm(v2)) > tol or abs(w1 @ w2 - v1 @ v2) > tol:
                continue
            if np.linalg.norm(np.cross(w1, w2)) < 1e-9:
                continue
            r = _frame(w1, w2) @ base.T
            mapped = v @ r.T
            if np.abs(mapped[:, None] - v[None]).max(-1).min(1).max() < 1e-6 and not any(np.allclose(r, g) for g in group):
                group.append(r)
    return np.stack(group)


def axial_group(axis=(0.0, 0.0, 1.0), step_deg: float = 1.0, flip: bool = False) -> np.ndarray:
    """Rotations about ``axis`` by multiples of ``step_deg`` (IPDF's discretisation of the
    continuous symmetry of cones and cylinders), and with ``flip`` also composed with a half
    turn about a perpendicular axis: (360/step · (2 if flip)) rotations."""
    from scipy.spatial.transform import Rotation

    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    angles = np.deg2rad(np.arange(0.0, 360.0, step_deg))
    spins = Rotation.from_rotvec(angles[:, None] * axis).as_matrix()
    if not flip:
        return spins
    perp = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    half = Rotation.from_rotvec(np.pi * perp / np.linalg.norm(perp)).as_matrix()
    return np.concatenate([spins, spins @ half])
