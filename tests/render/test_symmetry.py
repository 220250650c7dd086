import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from equipose.render.symmetry import canonical_candidates, mesh_symmetries


def _contains(group, rot):
    return any(np.allclose(g, rot, atol=1e-9) for g in group)


def test_canonical_candidates_are_distinct_rotations():
    c = canonical_candidates()
    assert np.allclose(c[0], np.eye(3))
    assert np.allclose(c @ c.transpose(0, 2, 1), np.eye(3), atol=1e-12) and np.allclose(np.linalg.det(c), 1)
    # the cube group (24) and 23 turns about z by 15°·k, sharing the quarter and half turns about z
    assert len(c) == 24 + 23 - 3


def test_a_box_has_the_three_half_turns():
    box = trimesh.creation.box(extents=(2.0, 1.0, 0.5))
    group = mesh_symmetries(box.vertices, box.faces)
    assert len(group) == 4
    for axis in np.eye(3):
        assert _contains(group, Rotation.from_rotvec(np.pi * axis).as_matrix())


def test_a_cylinder_keeps_every_turn_about_its_axis():
    cyl = trimesh.creation.cylinder(radius=0.5, height=2.0, sections=96)
    group = mesh_symmetries(cyl.vertices, cyl.faces)
    # 24 turns about z (15° steps) and the 4 half turns about horizontal cube axes
    assert len(group) == 28
    assert _contains(group, Rotation.from_rotvec(np.deg2rad(45) * np.array([0, 0, 1.0])).as_matrix())


def test_an_asymmetric_assembly_has_only_the_identity():
    parts = [trimesh.creation.box(extents=(2.0, 1.0, 0.2)),
             trimesh.creation.box(extents=(0.2, 1.0, 1.0)).apply_translation((0.9, 0.0, 0.6)),
             trimesh.creation.box(extents=(0.5, 0.2, 0.5)).apply_translation((-0.5, 0.4, 0.35))]
    mesh = trimesh.util.concatenate(parts)
    group = mesh_symmetries(mesh.vertices, mesh.faces)
    assert len(group) == 1 and np.allclose(group[0], np.eye(3))


def test_the_bounded_search_keeps_exactly_the_exact_searchs_symmetries():
    """mesh_symmetries bounds its nearest-neighbour search; the symmetries it returns are those
    of the plain rule computed here with exact, unbounded nearest distances, on shapes with 1,
    4 and 28 symmetries and a near miss (the box with a small block on top, which leaves it the
    half turn about z only)."""
    from scipy.spatial import cKDTree

    box = trimesh.creation.box(extents=(2.0, 1.0, 0.5))
    near_miss = trimesh.util.concatenate([box, trimesh.creation.box(extents=(0.3, 0.3, 0.2)).apply_translation((0, 0, 0.35))])
    lopsided = trimesh.util.concatenate([box, trimesh.creation.box(extents=(0.6, 0.5, 0.4)).apply_translation((0.6, 0.2, 0.45))])
    cylinder = trimesh.creation.cylinder(radius=0.5, height=2.0, sections=96)
    sizes = []
    for mesh in (box, near_miss, lopsided, cylinder):
        v = mesh.vertices - (mesh.vertices.min(0) + mesh.vertices.max(0)) / 2
        unit = trimesh.Trimesh(v / np.linalg.norm(v, axis=1).max(), mesh.faces, process=False)
        rng = np.random.default_rng(0)  # the samples mesh_symmetries draws with its default seed
        points = np.asarray(trimesh.sample.sample_surface(unit, 2000, seed=rng)[0])
        dense = cKDTree(np.asarray(trimesh.sample.sample_surface(unit, 20000, seed=rng)[0]))
        cands = canonical_candidates()
        floor = dense.query(points)[0].mean()
        dist = np.array([max(dense.query(points @ s.T)[0].mean(), dense.query(points @ s)[0].mean()) for s in cands])
        expected = cands[dist - floor < 0.005]
        got = mesh_symmetries(mesh.vertices, mesh.faces)
        assert got.shape == expected.shape and np.array_equal(got, expected)
        sizes.append(len(got))
    assert sizes == [4, 2, 1, 28]
