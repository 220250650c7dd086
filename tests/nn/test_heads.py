"""The heads' protocol (rotations, density by name) and the Euler head in the paper's Z-Y-Z
convention, against scipy."""

import math

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from equipose import so3
from equipose.nn import HEADS, IPDFHead, MatrixDensityHead, PoseHead, RotationHead
from equipose.nn.heads import matrix_to_zyz, zyz_to_matrix

ROT = so3.random_rotations(64, dtype=torch.float64, generator=torch.Generator().manual_seed(11))


def test_euler_angles_are_the_papers_zyz_as_scipy_defines_them():
    # the paper's appendix: R(α, β, γ) = R_z(α) R_y(β) R_z(γ) — scipy's intrinsic "ZYZ"
    angles = torch.tensor(np.random.default_rng(0).uniform(-math.pi, math.pi, (50, 3)))
    angles[:, 1] = angles[:, 1].abs()  # β ∈ [0, π]
    expected = torch.tensor(Rotation.from_euler("ZYZ", angles.numpy()).as_matrix())
    torch.testing.assert_close(zyz_to_matrix(*angles.unbind(-1)), expected, rtol=0, atol=1e-12)
    # the head's target is scipy's decomposition of the rotation
    target = PoseHead("euler", 2).target(ROT)
    torch.testing.assert_close(target, torch.tensor(Rotation.from_matrix(ROT.numpy()).as_euler("ZYZ")), rtol=0, atol=1e-9)
    assert target.shape == (64, 3) and (target[:, 1] >= 0).all() and (target[:, 1] <= math.pi).all()


def test_euler_head_decodes_its_target_and_is_not_the_old_yxy():
    head = PoseHead("euler", 2)
    decoded = head.to_rotation(head.target(ROT))
    assert so3.geodesic_distance(decoded, ROT).max() < 1e-9
    torch.testing.assert_close(matrix_to_zyz(decoded), head.target(ROT), rtol=0, atol=1e-9)
    yxy = torch.stack(so3.matrix_to_angles(ROT), dim=-1)  # e3nn's Y-X-Y angles of the same rotations differ
    assert (head.target(ROT) - yxy).abs().max() > 0.5


@pytest.mark.parametrize("name", HEADS)
def test_every_parametrization_reads_its_target_back_through_the_protocol(name):
    head = PoseHead(name, 3).double()
    raw = (3.0 if name == "wigner" else 1.0) * head.target(ROT[:8])  # a sharp Ψ for the Wigner head
    got = head.rotations(raw, so3.Readout("hierarchical", 4))
    tolerance = math.radians(so3.so3_healpix_resolution_deg(4)) if name == "wigner" else 1e-6
    assert so3.geodesic_distance(got, ROT[:8]).max() < tolerance
    assert head.has_density is (name == "wigner")
    if name == "wigner":
        torch.testing.assert_close(head.distribution(raw, 1), so3.grid_probabilities(raw, 1))
        torch.testing.assert_close(head.log_likelihood(raw, ROT[:8], 2), so3.log_likelihood(raw, ROT[:8], 2))
        with pytest.raises(ValueError, match="Readout"):
            head.rotations(raw)
    else:
        torch.testing.assert_close(got, head.to_rotation(raw))
        with pytest.raises(ValueError, match=f"the '{name}' head regresses one rotation.*distribution"):
            head.distribution(raw, 1)
        with pytest.raises(ValueError, match=f"the '{name}' head .*log-likelihood needs a distribution"):
            head.log_likelihood(raw, ROT[:8], 1)


def test_density_heads_give_rotations_and_densities_by_the_protocol():
    torch.manual_seed(0)
    rot, sets = ROT[:3].float(), torch.stack([ROT[:3], ROT[3:6]], 1).float()  # (3, 2, 3, 3): sets of two
    n = torch.tensor([1, 2, 2])
    fisher, ipdf = MatrixDensityHead("fisher", 16), IPDFHead(16, hidden=16)
    fmap = torch.randn(3, 16, 2, 2)
    for head in (fisher, ipdf):
        assert isinstance(head, RotationHead) and head.has_density
    a = fisher(fmap)
    torch.testing.assert_close(fisher.rotations(a), so3.matrix_mode(a.reshape(3, 3, 3)))
    torch.testing.assert_close(fisher.log_likelihood(a, rot, 2), so3.matrix_fisher_log_density(a.reshape(3, 3, 3), rot))
    both = so3.matrix_fisher_log_density(a.reshape(3, 3, 3), sets)
    torch.testing.assert_close(fisher.log_likelihood(a, sets, 2, n), torch.stack([both[0, 0], both[1].mean(), both[2].mean()]))
    # IPDF: the grid log-density of the nearest cell, and the distribution its softmax on that grid
    code = ipdf(fmap)
    grid = so3.so3_healpix_grid(1)
    log_p = ipdf.grid_log_density(code, grid)
    nearest = so3.so3_healpix_nearest(rot, 1)
    torch.testing.assert_close(ipdf.log_likelihood(code, rot, 1), log_p.gather(1, nearest[:, None])[:, 0])
    torch.testing.assert_close(ipdf.distribution(code, 1), torch.softmax(log_p, dim=1))
    assert torch.equal(ipdf.rotations(code, so3.Readout("flat", 1)), grid[log_p.argmax(1)])
    with pytest.raises(ValueError, match="Readout"):
        ipdf.rotations(code)
