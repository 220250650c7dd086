import torch

from equipose import so3
from equipose.nn import rotate_so3
from equipose.platform.module import PoseModule

MODEL = dict(backbone="resnet18", image_size=32, channels=8, lmax=4)


def _module(invert):
    return PoseModule(model=MODEL, loss={"name": "mse"}, class_names=("a",), readout={"method": "hierarchical", "level": 3},
                      invert_labels=invert)


def test_inverted_labels_train_on_the_transpose_and_predict_in_the_label_frame():
    rot = so3.random_rotations(4, generator=torch.Generator().manual_seed(0))
    batch = {"rot": rot}
    plain, inverted = _module(False), _module(True)
    assert torch.equal(plain._targets(batch), rot) and torch.equal(inverted._targets(batch), rot.transpose(-1, -2))
    psi = so3.flat_wigner(rot.transpose(-1, -2), 4)  # what a perfect inverted-label network outputs
    assert (so3.geodesic_distance(inverted.rotations(psi), rot) < torch.deg2rad(torch.tensor(7.5))).all()


def test_the_inverse_target_transforms_like_the_trunk_under_a_camera_axis_turn():
    # an in-plane image turn is g = R_y(θ) in the camera frame: labels R → g R; the trunk maps Ψ → Ψ D(g)ᵀ
    rot = so3.random_rotations(3, dtype=torch.float64)
    g = so3.rotvec_to_matrix(torch.tensor([0.0, 0.7, 0.0], dtype=torch.float64))
    target = so3.flat_wigner(rot.transpose(-1, -2), 4)
    turned = so3.flat_wigner((g @ rot).transpose(-1, -2), 4)
    assert torch.allclose(rotate_so3(target, g), turned, atol=1e-10)
    # while the plain target does not
    assert not torch.allclose(rotate_so3(so3.flat_wigner(rot, 4), g), so3.flat_wigner(g @ rot, 4), atol=1e-3)


def test_flat_readout_on_a_configured_grid_is_built_once():
    module = PoseModule(model=MODEL, loss={"name": "mse"}, class_names=("a",),
                        readout={"method": "flat", "level": 5, "grid": {"kind": "fibonacci", "size": 20000}})
    rot = so3.random_rotations(4, generator=torch.Generator().manual_seed(1))
    got = module.rotations(so3.flat_wigner(rot, 4))
    assert (torch.rad2deg(so3.geodesic_distance(got, rot)) <= so3.so3_resolution_deg(20000)).all()
    grid = module._flat_grid(torch.device("cpu"))
    module.rotations(so3.flat_wigner(rot, 4))
    assert module._flat_grid(torch.device("cpu")) is grid
