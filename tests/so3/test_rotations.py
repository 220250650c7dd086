import math

import numpy as np
import pytest
import torch
from e3nn import o3
from scipy.spatial.transform import Rotation

from equipose import so3

from .reference import edge_angles


def _rots(n=200):
    """Random rotations plus the identity, half turns and gimbal poses, float64."""
    ea, eb, eg = edge_angles()
    half_turns = so3.rotvec_to_matrix(torch.tensor([[math.pi, 0, 0], [0, math.pi, 0], [0, 0, math.pi],
                                                    [math.pi / math.sqrt(2), math.pi / math.sqrt(2), 0]],
                                                   dtype=torch.float64))
    return torch.cat([so3.random_rotations(n, dtype=torch.float64), so3.angles_to_matrix(ea, eb, eg), half_turns])


def test_quaternion_is_scalar_first_and_matches_scipy():
    rot = _rots()
    q = so3.matrix_to_quaternion(rot)
    ref = Rotation.from_matrix(rot.numpy()).as_quat(scalar_first=True)
    ref = np.where(ref[:, :1] < 0, -ref, ref)
    assert (q[:, 0] >= 0).all()
    # the sign of q is ambiguous for w = 0 (half turns): compare up to sign
    err = np.minimum(np.abs(q.numpy() - ref).max(1), np.abs(q.numpy() + ref).max(1))
    assert err.max() < 1e-12
    assert (so3.quaternion_to_matrix(q) - rot).abs().max() < 1e-12
    assert (so3.quaternion_to_matrix(-3.0 * q) - rot).abs().max() < 1e-12
    # a 90° rotation about z is (cos 45°, 0, 0, sin 45°)
    rz = so3.quaternion_to_matrix(torch.tensor([math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)]))
    assert torch.allclose(rz @ torch.tensor([1.0, 0, 0]), torch.tensor([0.0, 1, 0]), atol=1e-6)


def test_yxy_angles_match_e3nn_and_scipy():
    a, b, g = o3.rand_angles(100, dtype=torch.float64)
    rot = so3.angles_to_matrix(a, b, g)
    ref = Rotation.from_euler("YXY", torch.stack([a, b, g], -1).numpy()).as_matrix()
    assert np.abs(rot.numpy() - ref).max() < 1e-12
    a2, b2, g2 = so3.matrix_to_angles(rot)
    e3nn_angles = o3.matrix_to_angles(rot)
    for ours, theirs in zip((a2, b2, g2), e3nn_angles):
        assert (ours - theirs).abs().max() < 1e-6


def test_yxy_round_trip_exact_at_gimbal():
    rot = _rots()
    back = so3.angles_to_matrix(*so3.matrix_to_angles(rot))
    assert (back - rot).abs().max() < 1e-14
    alpha, beta, gamma = so3.matrix_to_angles(rot)
    assert (beta >= 0).all() and (beta <= math.pi).all()
    # e3nn's acos-based extraction loses about half the digits near β = 0
    ea, eb, eg = edge_angles()
    near = so3.angles_to_matrix(ea, eb, eg)
    ours = (so3.angles_to_matrix(*so3.matrix_to_angles(near)) - near).abs().max()
    theirs = (o3.angles_to_matrix(*o3.matrix_to_angles(near)) - near).abs().max()
    assert ours < 1e-14 < theirs


def test_zyz_matches_scipy():
    angles = torch.tensor(Rotation.random(100, random_state=0).as_euler("ZYZ"))
    rot = so3.euler_zyz_to_matrix(angles)
    assert np.abs(rot.numpy() - Rotation.from_euler("ZYZ", angles.numpy()).as_matrix()).max() < 1e-12
    back = so3.matrix_to_euler_zyz(rot)
    assert (so3.euler_zyz_to_matrix(back) - rot).abs().max() < 1e-12
    edge = _rots()
    assert (so3.euler_zyz_to_matrix(so3.matrix_to_euler_zyz(edge)) - edge).abs().max() < 1e-9


def test_axis_angle_and_rotvec():
    rot = _rots()
    rv = so3.matrix_to_rotvec(rot)
    assert (so3.rotvec_to_matrix(rv) - rot).abs().max() < 1e-9
    ref = Rotation.from_rotvec(rv.numpy()).as_matrix()
    assert np.abs(so3.rotvec_to_matrix(rv).numpy() - ref).max() < 1e-12
    axis, angle = so3.matrix_to_axis_angle(rot)
    assert torch.allclose(axis.norm(dim=-1), torch.ones_like(angle))
    assert (angle >= 0).all() and (angle <= math.pi + 1e-12).all()
    assert (so3.axis_angle_to_matrix(axis, angle) - rot).abs().max() < 1e-9
    axis0, angle0 = so3.matrix_to_axis_angle(torch.eye(3, dtype=torch.float64))
    assert angle0 == 0 and torch.isfinite(axis0).all()


def test_rot6d_round_trip_and_gram_schmidt():
    rot = _rots()
    six = so3.matrix_to_rot6d(rot)
    assert six.shape == (rot.shape[0], 6)
    assert torch.equal(six[:, :3], rot[:, :, 0]) and torch.equal(six[:, 3:], rot[:, :, 1])
    assert (so3.rot6d_to_matrix(six) - rot).abs().max() < 1e-12
    anything = so3.rot6d_to_matrix(torch.randn(50, 6, dtype=torch.float64))
    eye = torch.eye(3, dtype=torch.float64)
    assert (anything @ anything.transpose(-1, -2) - eye).abs().max() < 1e-12
    assert torch.allclose(torch.linalg.det(anything), torch.ones(50, dtype=torch.float64))


def test_random_rotations_uniform_and_reproducible():
    gen = torch.Generator().manual_seed(3)
    rot = so3.random_rotations(20000, dtype=torch.float64, generator=gen)
    assert torch.allclose(torch.linalg.det(rot), torch.ones(20000, dtype=torch.float64))
    # Haar measure: E[R] = 0, and the rotation angle has density (1 − cos θ)/π, mean π/2 + 2/π
    assert rot.mean(0).abs().max() < 0.02
    theta = so3.geodesic_distance(rot, torch.eye(3, dtype=torch.float64))
    assert abs(theta.mean().item() - (math.pi / 2 + 2 / math.pi)) < 0.02
    again = so3.random_rotations(20000, dtype=torch.float64, generator=torch.Generator().manual_seed(3))
    assert torch.equal(rot, again)


def test_geodesic_distance_stable_near_0_and_180():
    eye = torch.eye(3, dtype=torch.float64)
    for angle in [0.0, 1e-9, 1e-6, 0.3, 2.0, math.pi - 1e-6, math.pi - 1e-9, math.pi]:
        rot = so3.rotvec_to_matrix(torch.tensor([0.0, 0.6, 0.8], dtype=torch.float64) * angle)
        got = so3.geodesic_distance(rot, eye).item()
        assert abs(got - angle) <= 1e-12 + 1e-9 * angle, (angle, got)
    r1, r2 = so3.random_rotations(100, dtype=torch.float64), so3.random_rotations(100, dtype=torch.float64)
    ref = (Rotation.from_matrix(r1.numpy()) * Rotation.from_matrix(r2.numpy()).inv()).magnitude()
    assert np.abs(so3.geodesic_distance(r1, r2).numpy() - ref).max() < 1e-12
    assert torch.allclose(so3.geodesic_distance(r1, r2), so3.geodesic_distance(r2, r1))


def test_project_to_so3():
    rot = so3.random_rotations(50, dtype=torch.float64)
    assert (so3.project_to_so3(rot) - rot).abs().max() < 1e-12
    m = torch.randn(50, 3, 3, dtype=torch.float64)
    proj = so3.project_to_so3(m)
    assert torch.allclose(torch.linalg.det(proj), torch.ones(50, dtype=torch.float64))
    # closest: no random rotation is nearer in Frobenius norm
    other = so3.random_rotations((200, 50), dtype=torch.float64)
    assert ((proj - m).flatten(-2).norm(dim=-1) <= (other - m).flatten(-2).norm(dim=-1) + 1e-12).all()
    reflection = torch.diag(torch.tensor([1.0, 1.0, -1.0], dtype=torch.float64))
    assert torch.linalg.det(so3.project_to_so3(reflection)) > 0


def test_float32_and_batching(device):
    rot = so3.random_rotations((4, 5), device=device)
    assert rot.shape == (4, 5, 3, 3) and rot.dtype == torch.float32
    q = so3.matrix_to_quaternion(rot)
    assert q.shape == (4, 5, 4)
    assert (so3.quaternion_to_matrix(q) - rot).abs().max() < 1e-5
    assert so3.geodesic_distance(rot, rot).abs().max() < 1e-3


def test_bad_input():
    with pytest.raises(ValueError, match="`q`"):
        so3.quaternion_to_matrix(torch.zeros(2, 4))
    with pytest.raises(ValueError, match="`q`"):
        so3.quaternion_to_matrix(torch.zeros(2, 3))
    with pytest.raises(ValueError, match="rotations"):
        so3.matrix_to_quaternion(torch.randn(2, 3, 3))
    with pytest.raises(ValueError, match="rotations"):
        so3.matrix_to_angles(torch.diag(torch.tensor([1.0, 1.0, -1.0])))
    with pytest.raises(ValueError, match="`axis`"):
        so3.axis_angle_to_matrix(torch.zeros(3), torch.tensor(1.0))
    with pytest.raises(ValueError, match="`x`"):
        so3.rot6d_to_matrix(torch.randn(5))
    with pytest.raises(ValueError, match="matrices"):
        so3.project_to_so3(torch.full((3, 3), float("inf")))
    with pytest.raises(ValueError, match="floating-point"):
        so3.matrix_to_angles(torch.eye(3, dtype=torch.long))


def test_gradients_flow_where_smooth():
    six = torch.randn(4, 6, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(so3.rot6d_to_matrix, (six,))
    m = torch.randn(4, 3, 3, dtype=torch.float64, requires_grad=True)
    target = so3.random_rotations(4, dtype=torch.float64)
    loss = so3.geodesic_distance(so3.project_to_so3(m), target).sum()
    loss.backward()
    assert torch.isfinite(m.grad).all() and m.grad.abs().sum() > 0
    rot = so3.random_rotations(3, dtype=torch.float64).requires_grad_()
    so3.flat_wigner(rot, 3).sum().backward()
    assert torch.isfinite(rot.grad).all()


def test_non_rotations_are_refused_where_rotations_are_required():
    rot = so3.random_rotations(2, generator=torch.Generator().manual_seed(0))
    for scaled in (0.2 * rot, 1.5 * rot):
        with pytest.raises(ValueError, match="r1.*rotation matrices"):
            so3.geodesic_distance(scaled, rot)
    assert torch.allclose(so3.geodesic_distance(rot, rot, check=False), torch.zeros(2), atol=1e-3)
    with pytest.raises(ValueError, match="degenerate 6D rotation at flat index 0"):
        so3.rot6d_to_matrix(torch.tensor([1.0, 0, 0, 2, 0, 0]))
    with pytest.raises(ValueError, match="degenerate"):
        so3.rot6d_to_matrix(torch.tensor([0.0, 0, 0, 0, 1, 0]))
    half = so3.geodesic_distance(rot.half(), rot[[1, 0]].half())
    assert half.dtype == torch.float16 and torch.allclose(half.float(), so3.geodesic_distance(rot, rot[[1, 0]]), atol=2e-3)
    with pytest.raises(ValueError, match="float16; rotations need float32"):
        so3.matrix_to_quaternion(rot.half())
