"""The SYMSOL solids (IPDF): meshes with per-vertex colours and their symmetry groups.

SYMSOL I: ``tet``, ``cube``, ``icosa`` (finite groups of 12, 24, 60 rotations), ``cone``
(continuous about its axis) and ``cyl`` (continuous about its axis, and flips), the continuous
ones discretised at 1° as IPDF does (360 and 720 rotations). SYMSOL II adds coloured markers
that break most symmetries: ``tetX`` (one red face: 3), ``cylO`` (a red disc on the side: 2),
``sphereX`` (a red cross on a sphere: 4).
"""

from __future__ import annotations

import numpy as np
import trimesh

from .symmetry import axial_group, polyhedron_group

__all__ = ["make_solid", "SOLIDS"]

_BASE = np.array([0.75, 0.75, 0.8])
_MARK = np.array([0.9, 0.15, 0.1])


def _unshared(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Vertices duplicated per face, so that faces can carry their own colours."""
    return trimesh.Trimesh(vertices=mesh.vertices[mesh.faces].reshape(-1, 3), faces=np.arange(3 * len(mesh.faces)).reshape(-1, 3),
                           process=False)


def _tetrahedron():
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=np.float64)
    f = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    return trimesh.Trimesh(v, f, process=False)


def _colored(mesh, colors=None):
    return mesh.vertices, mesh.faces, np.tile(_BASE, (len(mesh.vertices), 1)) if colors is None else colors


def make_solid(name: str):
    """(vertices (V, 3), faces (F, 3), colours (V, 3), symmetry group (G, 3, 3))."""
    if name == "tet":
        mesh = _tetrahedron()
        return (*_colored(mesh), polyhedron_group(mesh.vertices))
    if name == "cube":
        mesh = trimesh.creation.box((1.0, 1.0, 1.0))
        return (*_colored(mesh), polyhedron_group(mesh.vertices))
    if name == "icosa":
        mesh = trimesh.creation.icosahedron()
        return (*_colored(mesh), polyhedron_group(mesh.vertices))
    if name == "cone":
        mesh = trimesh.creation.cone(radius=0.6, height=1.6, sections=96)
        mesh.apply_translation((0, 0, -0.4))  # centre of the bounding box at the origin
        return (*_colored(mesh), axial_group())
    if name == "cyl":
        mesh = trimesh.creation.cylinder(radius=0.5, height=1.4, sections=96)
        return (*_colored(mesh), axial_group(flip=True))
    if name == "tetX":
        tet = _tetrahedron()
        mesh = _unshared(tet)
        colors = np.tile(_BASE, (len(mesh.vertices), 1))
        colors[0:3] = _MARK  # face 0 = (0, 1, 2): its 3-fold axis is the only symmetry left
        full = polyhedron_group(tet.vertices)
        normal = tet.vertices[[0, 1, 2]].mean(0)
        keep = [g for g in full if np.allclose(g @ normal, normal, atol=1e-9)]
        return mesh.vertices, mesh.faces, colors, np.stack(keep)
    if name == "cylO":
        body = trimesh.creation.cylinder(radius=0.5, height=1.4, sections=96)
        disc = trimesh.creation.cylinder(radius=0.15, height=0.04, sections=32)
        disc.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0)))
        disc.apply_translation((0.5, 0, 0))
        mesh = trimesh.util.concatenate([body, disc])
        colors = np.concatenate([np.tile(_BASE, (len(body.vertices), 1)), np.tile(_MARK, (len(disc.vertices), 1))])
        half = np.diag([1.0, -1.0, -1.0])  # half turn about the disc's axis (x): maps both onto themselves
        return mesh.vertices, mesh.faces, colors, np.stack([np.eye(3), half])
    if name == "sphereX":
        ball = trimesh.creation.uv_sphere(radius=0.7, count=[32, 32])  # 32 segments about z: exactly 4-fold
        bars = [trimesh.creation.box((0.4, 0.05, 0.05)), trimesh.creation.box((0.05, 0.4, 0.05))]
        for b in bars:
            b.apply_translation((0, 0, 0.7))
        mesh = trimesh.util.concatenate([ball, *bars])
        colors = np.concatenate([np.tile(_BASE, (len(ball.vertices), 1))] + [np.tile(_MARK, (len(b.vertices), 1)) for b in bars])
        group = axial_group(axis=(0.0, 0.0, 1.0), step_deg=90.0)  # the cross at the pole is 4-fold about z
        return mesh.vertices, mesh.faces, colors, group
    raise ValueError(f"`shape` must be one of {SOLIDS}, got {name!r}.")


SOLIDS = ("tet", "cube", "icosa", "cone", "cyl", "sphereX", "cylO", "tetX")
