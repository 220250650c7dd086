"""Rotational symmetry groups of the SYMSOL solids, in model coordinates, and a test of which
rotations map an arbitrary mesh onto itself (which ModelNet10-like models are symmetric).

If ``S`` maps a mesh onto itself, an object rotation R and ``R S`` give the same image, so the
equivalent labels of an image rendered with R are ``{R S : S ∈ G}``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["polyhedron_group", "axial_group", "canonical_candidates", "mesh_symmetries"]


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


def canonical_candidates(step_deg: float = 15.0) -> np.ndarray:
    """Candidate symmetries of a model in a canonical pose: the 24 rotations of the cube group
    (signed axis permutations) and the turns about +z by multiples of ``step_deg``; (G, 3, 3),
    identity first, without repeats."""
    import itertools

    from scipy.spatial.transform import Rotation

    out = [np.eye(3)]
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            m = np.zeros((3, 3))
            m[range(3), perm] = signs
            if np.linalg.det(m) > 0:
                out.append(m)
    out.extend(Rotation.from_rotvec(np.deg2rad(a) * np.array([0.0, 0.0, 1.0])).as_matrix()
               for a in np.arange(step_deg, 360.0, step_deg))
    out = np.stack(out)
    first = np.unique(np.round(out, 9).reshape(len(out), 9) + 0.0, axis=0, return_index=True)[1]  # + 0.0: −0 == 0
    return out[np.sort(first)]


def mesh_symmetries(vertices: np.ndarray, faces: np.ndarray, candidates: np.ndarray | None = None,
                    tol: float = 0.005, n_points: int = 2000, n_dense: int = 20000, seed: int = 0) -> np.ndarray:
    """The candidate rotations (G, 3, 3) that map a mesh onto itself, identity included.

    The mesh is centred on its bounding-box centre and scaled to unit bounding radius.
    ``n_points`` surface samples are rotated by a candidate S, and by Sᵀ, and their mean
    distance to a dense set of ``n_dense`` samples of the unrotated surface is measured; S is a
    symmetry when both exceed the unrotated samples' own distance (the sampling noise, ~0.5–1 %
    of the radius) by less than ``tol`` (0.5 %; a drawer, a back or an arm moved elsewhere adds
    1–5 % on the ModelNet10-like models).

    Parameters
    ----------
    vertices, faces : arrays (V, 3), (F, 3)
    candidates : array (G, 3, 3), optional
        Default :func:`canonical_candidates` (models with +z up, ModelNet's pose).

    Returns
    -------
    array (S, 3, 3)
        The candidates that are symmetries, in the candidates' order; S = 1 (the identity) for
        a mesh without rotational symmetry.
    """
    import trimesh
    from scipy.spatial import cKDTree

    v = np.asarray(vertices, dtype=np.float64)
    lo, hi = v.min(0), v.max(0)
    v = v - (lo + hi) / 2
    v = v / np.linalg.norm(v, axis=1).max()
    mesh = trimesh.Trimesh(v, np.asarray(faces), process=False)
    rng = np.random.default_rng(seed)
    points = np.asarray(trimesh.sample.sample_surface(mesh, n_points, seed=rng)[0])
    dense = cKDTree(np.asarray(trimesh.sample.sample_surface(mesh, n_dense, seed=rng)[0]))
    cands = canonical_candidates() if candidates is None else np.asarray(candidates, dtype=np.float64)
    floor = dense.query(points)[0].mean()  # the sampling noise: the identity's distance
    both = np.concatenate([cands, cands.transpose(0, 2, 1)])  # S and Sᵀ
    moved = np.einsum("gij,nj->gni", both, points).reshape(2, len(cands), len(points), 3)  # (S or Sᵀ, G, n, 3)

    def mean_distance(pts, bound=np.inf):
        """(..., n, 3) → (...): the mean distance of the points to the dense samples."""
        d = dense.query(pts.reshape(-1, 3), distance_upper_bound=bound)[0]
        return np.minimum(d, bound).reshape(pts.shape[:-1]).mean(-1)

    # A search bounded at 10·tol is several times faster (a rotated sample far from the surface
    # ends the search early); its distances, clipped to the bound, are at most the true ones, so
    # a candidate it rejects is rejected, and the candidates it keeps are measured exactly.
    dist = mean_distance(moved, 10 * tol).max(0)  # (G,)
    keep = np.flatnonzero(dist - floor < tol)
    if len(keep):
        dist[keep] = mean_distance(moved[:, keep]).max(0)
    return cands[dist - floor < tol]
