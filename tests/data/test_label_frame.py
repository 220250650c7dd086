"""The one label convention, end to end: an in-plane image turn moves labels, the network's
targets and the trunk's output exactly as equipose.data.label_frame documents."""

import math

import numpy as np
import pytest
import torch
import trimesh

from equipose import so3
from equipose.data.label_frame import label_to_network, network_to_label
from equipose.nn import EquivariantTrunk, SphericalMapper, rotate_so3
from equipose.render import Renderer

G = so3.rotvec_to_matrix(torch.tensor([0.0, math.pi / 2, 0.0], dtype=torch.float64))  # R_y(90°): an in-plane turn


def _asymmetric():
    parts = [trimesh.creation.box((1.2, 0.5, 0.4)), trimesh.creation.box((0.3, 0.8, 0.3)).apply_translation((0.45, 0.3, 0.3)),
             trimesh.creation.box((0.25, 0.25, 0.9)).apply_translation((-0.45, -0.1, 0.4))]
    return trimesh.boolean.union(parts, engine="manifold")


def test_the_two_functions_are_inverse_transposes():
    rot = so3.random_rotations(5, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    assert torch.equal(label_to_network(rot), rot.transpose(-1, -2))
    assert torch.equal(network_to_label(label_to_network(rot)), rot)


@pytest.mark.parametrize("backend", ["egl", "trimesh"])
def test_an_in_plane_turn_of_the_image_is_g_times_the_label(backend):
    # the object turned by g = R_y(90°) in the camera frame looks like the image turned by 90°
    # counter-clockwise (np.rot90): columns run along +x, rows along +z
    mesh, r = _asymmetric(), Renderer(64, backend)
    label = so3.random_rotations(1, dtype=torch.float64, generator=torch.Generator().manual_seed(3))[0]
    plain = r.render(mesh.vertices, mesh.faces, label.numpy())[..., 0] > 0
    turned = r.render(mesh.vertices, mesh.faces, (G @ label).numpy())[..., 0] > 0
    expected = np.rot90(plain, k=1)
    iou = (turned & expected).sum() / (turned | expected).sum()
    assert iou > 0.97
    wrong = np.rot90(plain, k=-1)  # the other direction does not match
    assert (turned & wrong).sum() / (turned | wrong).sum() < iou - 0.1


def test_targets_and_trunk_output_move_alike_under_the_turn():
    torch.manual_seed(0)
    lmax = 4
    # the network's target of the turned label is the target of the label rotated as the trunk rotates
    label = so3.random_rotations(3, dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    target = so3.flat_wigner(label_to_network(label), lmax)
    turned_target = so3.flat_wigner(label_to_network(G @ label), lmax)
    assert torch.allclose(rotate_so3(target, G), turned_target, atol=1e-10)
    # and the mapper + trunk (exactly equivariant activation) move their output the same way
    # when the feature map is turned by np.rot90 — the same turn as the image above
    mapper = SphericalMapper(2, (8, 8), lmax, train_subset=None).double().eval()
    trunk = EquivariantTrunk(2, lmax, hidden=4, activation="norm").double().eval()
    fmap = torch.randn(2, 2, 8, 8, dtype=torch.float64)
    with torch.no_grad():
        psi = trunk(mapper(fmap))
        psi_turned = trunk(mapper(torch.rot90(fmap, k=1, dims=(-2, -1))))
    assert torch.allclose(psi_turned, rotate_so3(psi, G), atol=1e-8 * psi.abs().max())
    # so a perfect readout of the turned output, taken back to the label frame, is g R
    psi_true = so3.flat_wigner(label_to_network(label), lmax)
    pred = network_to_label(so3.Readout("refine", 3)(rotate_so3(psi_true, G))[0])
    assert torch.rad2deg(so3.geodesic_distance(pred, G @ label)).max() < 1e-3
