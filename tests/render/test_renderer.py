import numpy as np
import pytest
import trimesh
from scipy.ndimage import binary_dilation
from scipy.spatial.transform import Rotation

from equipose.render import Renderer, make_model, make_solid, normalize_vertices, project


@pytest.fixture(scope="module")
def renderers():
    return Renderer(96, "egl"), Renderer(96, "trimesh")


def _asymmetric():
    """Three blocks of different sizes: no symmetry, no parts thinner than a pixel."""
    parts = [trimesh.creation.box((1.2, 0.5, 0.4)), trimesh.creation.box((0.3, 0.8, 0.3)).apply_translation((0.45, 0.3, 0.3)),
             trimesh.creation.box((0.25, 0.25, 0.9)).apply_translation((-0.45, -0.1, 0.4))]
    return trimesh.boolean.union(parts, engine="manifold")


def test_silhouette_matches_projected_vertices(renderers):
    mesh = _asymmetric()
    for seed in range(4):
        rot = Rotation.random(random_state=seed).as_matrix()
        for r in renderers:
            mask = r.render(mesh.vertices, mesh.faces, rot)[..., 0] > 0
            pix = project(normalize_vertices(mesh.vertices) @ rot.T, 96)
            rows, cols = np.clip(pix.astype(int), 0, 95).T
            assert binary_dilation(mask, iterations=2)[rows, cols].all()  # acute tips taper below a pixel
            # the silhouette spans exactly the projected extent (to a pixel)
            r_idx, c_idx = np.nonzero(mask)
            assert abs(r_idx.min() - pix[:, 0].min()) <= 1.5 and abs(r_idx.max() + 1 - pix[:, 0].max()) <= 1.5
            assert abs(c_idx.min() - pix[:, 1].min()) <= 1.5 and abs(c_idx.max() + 1 - pix[:, 1].max()) <= 1.5


def test_camera_axes(renderers):
    # a bar along +x with a knob at its +x end: columns grow with x; then rotate x → z: rows grow
    bar = trimesh.boolean.union([trimesh.creation.box((1.6, 0.2, 0.2)),
                                 trimesh.creation.box((0.3, 0.5, 0.5)).apply_translation((0.65, 0, 0))], engine="manifold")
    for r in renderers:
        mask = r.render(bar.vertices, bar.faces, np.eye(3))[..., 0] > 0
        cols = np.nonzero(mask.any(0))[0]
        heights = mask.sum(0)
        assert heights[cols[-5:]].mean() > 2 * heights[cols[:5]].mean()  # the knob is on the right
        x_to_z = Rotation.from_euler("y", 90, degrees=True).as_matrix()  # R_y(90°) maps +x to −z
        mask = r.render(bar.vertices, bar.faces, x_to_z)[..., 0] > 0
        rows = np.nonzero(mask.any(1))[0]
        widths = mask.sum(1)
        assert widths[rows[:5]].mean() > 2 * widths[rows[-5:]].mean()  # −z is up: the knob is at the top


def test_backends_agree(renderers):
    egl, rays = renderers
    mesh = _asymmetric()
    rot = Rotation.random(random_state=7).as_matrix()
    a, b = egl.render(mesh.vertices, mesh.faces, rot), rays.render(mesh.vertices, mesh.faces, rot)
    assert ((a[..., 0] > 0) ^ (b[..., 0] > 0)).mean() < 0.01
    assert np.abs(a.astype(int) - b.astype(int)).mean() < 3


def test_deterministic_and_views(renderers):
    egl, _ = renderers
    mesh = _asymmetric()
    rots = Rotation.random(3, random_state=1).as_matrix()
    many = egl.render_views(mesh.vertices, mesh.faces, rots)
    assert many.shape == (3, 96, 96, 3)
    assert np.array_equal(many[1], egl.render(mesh.vertices, mesh.faces, rots[1]))
    assert not np.array_equal(many[0], many[1])


@pytest.mark.parametrize("name", ["tet", "cube", "icosa", "tetX", "cylO", "sphereX"])
def test_equivalent_rotations_render_identical_images(renderers, name):
    egl, _ = renderers
    v, f, colors, group = make_solid(name)
    rot = Rotation.random(random_state=3).as_matrix()
    ref = egl.render(v, f, rot, colors).astype(int)
    for s in group[1:]:
        other = egl.render(v, f, rot @ s, colors).astype(int)
        assert (np.abs(other - ref).max(-1) > 8).mean() < 0.005


def test_symmetry_group_sizes():
    sizes = {name: len(make_solid(name)[3]) for name in ("tet", "cube", "icosa", "cone", "cyl", "tetX", "cylO", "sphereX")}
    assert sizes == {"tet": 12, "cube": 24, "icosa": 60, "cone": 360, "cyl": 720, "tetX": 3, "cylO": 2, "sphereX": 4}


def test_a_marker_breaks_the_symmetry(renderers):
    egl, _ = renderers
    v, f, colors, _ = make_solid("tetX")
    full = make_solid("tet")[3]
    normal = v[:3].mean(0)  # the marked face, turned towards the camera (+y)
    rot = Rotation.align_vectors([[0.0, 1.0, 0.0]], [normal])[0].as_matrix()
    ref = egl.render(v, f, rot, colors).astype(int)
    broken = [s for s in full if not any(np.allclose(s, g) for g in make_solid("tetX")[3])]
    assert all((np.abs(egl.render(v, f, rot @ s, colors).astype(int) - ref).max(-1) > 8).mean() > 0.01 for s in broken)


def test_bad_input():
    with pytest.raises(ValueError, match="backend"):
        Renderer(32, "opengl")
