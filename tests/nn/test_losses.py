import math

import pytest
import torch

from equipose import so3
from equipose.nn import PoseHead
from equipose.nn.losses import DistributionLoss, JointLoss, ParametrizationLoss, WignerLoss, build_loss


@pytest.fixture
def rot():
    return so3.random_rotations(6, generator=torch.Generator().manual_seed(0))


@pytest.mark.parametrize("kind", ["mse", "l1", "huber", "cosine", "geodesic"])
def test_perfect_prediction_is_zero(rot, kind):
    out = WignerLoss(6, kind)(so3.flat_wigner(rot, 6), rot)
    assert out.per_sample.shape == (6,)
    assert out.loss.item() < 1e-5


def test_known_values(rot):
    psi = so3.flat_wigner(rot, 6)
    zero = torch.zeros_like(psi)
    # flat vectors have squared norm M, every degree's block mean square is 1
    assert torch.allclose(WignerLoss(6, "mse")(zero, rot).per_sample, torch.ones(6))
    assert torch.allclose(WignerLoss(6, "mse", "per_degree")(zero, rot).per_sample, torch.ones(6))
    assert torch.allclose(WignerLoss(6, "huber", delta=10.0)(zero, rot).per_sample, torch.full((6,), 0.5))
    assert torch.allclose(WignerLoss(6, "cosine")(-psi, rot).per_sample, torch.full((6,), 2.0))
    assert torch.allclose(WignerLoss(6, "geodesic", "per_degree")(-psi, rot).per_sample, torch.full((6,), math.pi), atol=1e-4)
    # an explicit weight list selects degrees: only l = 1, on a prediction wrong only there
    pred = psi.clone()
    pred[:, 1:10] = 0
    w = [0, 1, 0, 0, 0, 0, 0]
    assert torch.allclose(WignerLoss(6, "mse", w)(pred, rot).per_sample, torch.ones(6))
    assert torch.allclose(WignerLoss(6, "mse")(pred, rot).per_sample, torch.full((6,), 9 / 455))
    assert torch.allclose(WignerLoss(6, "l1", w)(pred, rot).per_sample, psi[:, 1:10].abs().mean(-1))


def test_equivalent_sets_take_the_minimum(rot):
    other = so3.random_rotations(6, generator=torch.Generator().manual_seed(7))
    pred = so3.flat_wigner(rot, 6)
    both = torch.stack([other, rot], 1)
    assert WignerLoss(6, "mse")(pred, both).loss.item() < 1e-6
    head = PoseHead("quaternion", 6)
    assert ParametrizationLoss(head, "mse")(head.target(rot), both).loss.item() < 1e-10


def test_distribution_loss(rot):
    loss = DistributionLoss(6, level=2)
    uniform = loss(torch.zeros(6, 455), rot)
    assert torch.allclose(uniform.per_sample, torch.full((6,), math.log(4608)), atol=1e-4)
    sharp = loss(3 * so3.flat_wigner(rot, 6), rot)
    wrong = loss(3 * so3.flat_wigner(so3.random_rotations(6, generator=torch.Generator().manual_seed(9)), 6), rot)
    assert (sharp.per_sample < 0.5 * uniform.per_sample).all() and (wrong.per_sample > sharp.per_sample).all()
    # a set whose members share grid points counts each point once
    same = loss(3 * so3.flat_wigner(rot, 6), torch.stack([rot, rot], 1))
    assert torch.allclose(same.per_sample, sharp.per_sample, atol=1e-5)
    # two equivalent truths: the probability of the set is higher than of either one
    other = so3.random_rotations(6, generator=torch.Generator().manual_seed(7))
    pred = 0.05 * (so3.flat_wigner(rot, 6) + so3.flat_wigner(other, 6))
    assert (loss(pred, torch.stack([rot, other], 1)).per_sample < loss(pred, rot).per_sample).all()
    sub = DistributionLoss(6, level=2, subset=100)(3 * so3.flat_wigner(rot, 6), rot)
    assert torch.isfinite(sub.per_sample).all() and (sub.per_sample < sharp.per_sample + 1e-4).all()
    # a flat prediction over 100 drawn points + the target (once, even when drawn) is uniform over them
    flat = DistributionLoss(6, level=2, subset=100)(torch.zeros(6, 455), rot).per_sample
    assert all(math.isclose(v, math.log(101), abs_tol=1e-4) or math.isclose(v, math.log(100), abs_tol=1e-4) for v in flat.tolist())


def test_joint_is_the_weighted_sum(rot):
    pred = so3.flat_wigner(rot, 6) + 0.1 * torch.randn(6, 455)
    w, d = WignerLoss(6), DistributionLoss(6, level=2)
    joint = JointLoss(w, d, weight=0.5)(pred, rot)
    assert torch.allclose(joint.per_sample, w(pred, rot).per_sample + 0.5 * d(pred, rot).per_sample)


@pytest.mark.parametrize("name", ["euler", "quaternion", "axis_angle", "rotmat", "rot6d"])
def test_parametrization_losses(rot, name):
    head = PoseHead(name, 6)
    target = head.target(rot)
    assert target.shape == (6, head.out_dim)
    assert ParametrizationLoss(head, "mse")(target, rot).loss.item() < 1e-10
    assert (so3.geodesic_distance(head.to_rotation(target), rot) < 1e-3).all()
    other = so3.random_rotations(6, generator=torch.Generator().manual_seed(7))
    geo = ParametrizationLoss(head, "geodesic")(head.target(other), rot)
    assert torch.allclose(geo.per_sample, so3.geodesic_distance(other, rot), atol=1e-3)


@pytest.mark.parametrize("name", ["mse", "l1", "huber", "cosine", "geodesic", "dist", "joint"])
def test_gradients_flow(rot, name):
    loss = build_loss(name, PoseHead("wigner", 6), level=2)
    pred = (so3.flat_wigner(rot, 6) + 0.3 * torch.randn(6, 455)).requires_grad_()
    loss(pred, rot).loss.backward()
    assert torch.isfinite(pred.grad).all() and pred.grad.abs().sum() > 0


def test_bad_input(rot):
    with pytest.raises(ValueError, match="kind"):
        WignerLoss(6, "mae")
    with pytest.raises(ValueError, match="weights"):
        WignerLoss(6, "mse", [1.0, 2.0])
    with pytest.raises(ValueError, match="weights"):
        WignerLoss(6, "mse", "sqrt")
    with pytest.raises(ValueError, match="pred"):
        WignerLoss(6)(torch.zeros(6, 84), rot)
    with pytest.raises(ValueError, match="rotations"):
        WignerLoss(6)(torch.zeros(5, 455), rot)
    with pytest.raises(ValueError, match="loss"):
        build_loss("focal", PoseHead("wigner", 6))
    with pytest.raises(ValueError, match="kind"):
        build_loss("cosine", PoseHead("rot6d", 6))
