"""The peers' heads (IPDF, matrix Fisher, rotation Laplace) and their NLL loss."""

import math

import pytest
import torch

from equipose import so3
from equipose.nn import DensityPredictor, IPDFHead, MatrixDensityHead, PosePredictor, build_predictor
from equipose.nn.density_heads import positional_encoding
from equipose.nn.losses import DensityNLLLoss, build_loss

FMAP = (3, 16, 2, 2)  # (B, C′, h, w)


def test_the_matrix_heads_pool_the_feature_map_and_give_nine_numbers():
    torch.manual_seed(0)
    head = MatrixDensityHead("fisher", 16)
    fmap = torch.randn(*FMAP)
    raw = head(fmap)
    assert raw.shape == (3, 9)
    torch.testing.assert_close(raw, head.mlp(fmap.mean(dim=(2, 3))))
    rot = so3.random_rotations(3, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(head.log_density(raw, rot), so3.matrix_fisher_log_density(raw.reshape(3, 3, 3), rot))
    torch.testing.assert_close(head.to_rotation(raw), so3.matrix_mode(raw.reshape(3, 3, 3)))
    laplace = MatrixDensityHead("laplace", 16)
    torch.testing.assert_close(laplace.log_density(raw, rot), so3.rotation_laplace_log_density(raw.reshape(3, 3, 3), rot))


def test_positional_encoding_layout():
    r = so3.random_rotations(2, generator=torch.Generator().manual_seed(0))
    enc = positional_encoding(r, 2)
    assert enc.shape == (2, 9 * 5)
    flat = r.flatten(-2)
    torch.testing.assert_close(enc[:, :9], flat)
    torch.testing.assert_close(enc[:, 9:18], torch.sin(math.pi * flat))
    torch.testing.assert_close(enc[:, 36:45], torch.cos(2 * math.pi * flat))


def test_ipdf_scores_shared_and_per_image_rotations_alike():
    torch.manual_seed(0)
    head = IPDFHead(16, hidden=32, layers=2, frequencies=2)
    raw = head(torch.randn(*FMAP))
    grid = so3.so3_healpix_grid(1)
    shared = head.score(raw, grid)
    per_image = head.score(raw, grid[None].expand(3, -1, -1, -1))
    assert shared.shape == (3, grid.shape[0])
    torch.testing.assert_close(shared, per_image)
    # the density on an equal-volume grid integrates to one (volume π²)
    log_p = head.grid_log_density(raw, grid, chunk_size=100)
    torch.testing.assert_close(torch.logsumexp(log_p, 1) + math.log(math.pi**2 / grid.shape[0]), torch.zeros(3), atol=1e-5, rtol=0)


def test_ipdf_hierarchical_readout_is_exhaustive_at_its_start_level_and_close_to_flat_above():
    torch.manual_seed(1)
    head = IPDFHead(16, hidden=32, layers=1, frequencies=1)
    raw = head(torch.randn(8, 16, 1, 1))
    for level in (2, 3):
        flat = head.rotations(raw, so3.Readout("flat", level))
        hier = head.rotations(raw, so3.Readout("hierarchical", level, top_k=8))
        grid = so3.so3_healpix_grid(level)
        best = head.score(raw, grid).max(1).values
        got = head.score(raw, hier[:, None])[:, 0]
        assert (got <= best + 1e-5).all()
        if level == 2:  # scored exhaustively: the flat argmax itself
            torch.testing.assert_close(hier, flat, atol=1e-5, rtol=0)
        else:  # the best of 8 children of the kept cells: within one coarse cell of the flat argmax
            assert (torch.rad2deg(so3.geodesic_distance(hier, flat, check=False)) < 2 * so3.so3_healpix_resolution_deg(2)).float().mean() >= 0.75
    with pytest.raises(ValueError, match="refine.*ipdf"):
        head.rotations(raw, so3.Readout("refine", 2))


def test_ipdf_loss_is_the_softmax_over_the_truth_and_random_rotations():
    torch.manual_seed(0)
    head = IPDFHead(16, hidden=32)
    raw = head(torch.randn(*FMAP))
    rot = so3.random_rotations(3, generator=torch.Generator().manual_seed(4))
    loss = DensityNLLLoss(head, samples=7)
    torch.manual_seed(11)
    out = loss(raw, rot)
    torch.manual_seed(11)
    noise = so3.random_rotations(3 * 7).reshape(3, 7, 3, 3)
    scores = head.score(raw, torch.cat([rot[:, None], noise], 1))
    expected = -(torch.log_softmax(scores, 1)[:, 0] + math.log(8 / math.pi**2))
    torch.testing.assert_close(out.per_sample, expected)
    out.loss.backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in head.parameters())


@pytest.mark.parametrize("name", ["fisher", "laplace"])
def test_matrix_nll_is_minus_the_log_density_and_averages_a_set(name):
    head = MatrixDensityHead(name, 16)
    raw = torch.randn(2, 9, generator=torch.Generator().manual_seed(0)) * 3
    sets = so3.random_rotations((2, 4), generator=torch.Generator().manual_seed(1))
    out = DensityNLLLoss(head, symmetric="set")(raw, sets)
    torch.testing.assert_close(out.per_sample, -head.log_density(raw, sets).mean(1))
    # a padded set (n_equiv): the padding is masked out of the mean
    n = torch.tensor([2, 4])
    masked = DensityNLLLoss(head, symmetric="set")(raw, sets, n).per_sample
    log_p = head.log_density(raw, sets)
    torch.testing.assert_close(masked, -torch.stack([log_p[0, :2].mean(), log_p[1].mean()]))
    # the paper's protocol: one member per sample and step, so the NLL is one of the members'
    torch.manual_seed(0)
    one = DensityNLLLoss(head)(raw, sets, n).per_sample
    assert all(any(torch.isclose(one[b], -log_p[b, k], atol=1e-5) for k in range(int(n[b]))) for b in range(2))


def test_wrong_loss_for_a_head_is_named():
    head = MatrixDensityHead("fisher", 16)
    with pytest.raises(ValueError, match="loss=nll.*not loss='mse'"):
        build_loss("mse", head)
    from equipose.nn import PoseHead

    with pytest.raises(ValueError, match="loss=nll is for the density heads.*'wigner'"):
        build_loss("nll", PoseHead("wigner", 2))
    with pytest.raises(ValueError, match="density heads"):
        DensityNLLLoss(PoseHead("rot6d", 2))


@pytest.mark.parametrize("head", ["ipdf", "fisher", "laplace"])
def test_a_density_model_is_the_encoder_and_its_head_and_trains_end_to_end(head):
    torch.manual_seed(0)
    config = dict(backbone="resnet18", image_size=32, backbone_stages=2, channels=8, lmax=2, head=head,
                  head_options={"hidden": 16}, mapper="spherical", hidden=8)  # the trunk's keys are not built
    model = build_predictor(**config)
    assert isinstance(model, DensityPredictor) and model.is_density and model.head.has_density
    assert {k.split(".")[0] for k in model.state_dict()} == {"backbone", "reduce", "head"}  # the checkpoints' keys
    x = torch.randn(2, 1, 32, 32)
    raw = model(x)
    # the raw output is the head on the spatially averaged reduced feature map
    torch.testing.assert_close(raw, model.head(model.reduce(model.backbone(x))), rtol=0, atol=0)
    assert raw.shape == (2, model.head.out_dim)
    loss = build_loss("nll", model.head, samples=16)(raw, so3.random_rotations(2))
    loss.loss.backward()
    assert all(p.grad is not None for p in model.parameters())
    with pytest.raises(ValueError, match="DensityPredictor"):
        PosePredictor(backbone="resnet18", image_size=32, channels=8, lmax=2, head=head)
    with pytest.raises(ValueError, match="head_options"):
        build_predictor(**{**config, "head": "wigner"})
    with pytest.raises(ValueError, match="DensityPredictor"):
        DensityPredictor("wigner")
    with pytest.raises(TypeError, match="lmax"):
        DensityPredictor(head, lmax=2)


def test_a_non_finite_output_names_the_divergence():
    head = MatrixDensityHead("fisher", 16)
    raw = torch.full((2, 9), float("nan"))
    with pytest.raises(ValueError, match="'fisher' head's output is non-finite: training diverged"):
        DensityNLLLoss(head)(raw, so3.random_rotations(2))
    with pytest.raises(ValueError, match="`A` contains non-finite"):
        so3.matrix_mode(raw.reshape(2, 3, 3))


@pytest.mark.parametrize("name", ["ipdf", "fisher", "laplace"])
def test_each_head_learns_a_fixed_rotation_and_reads_it_out(name):
    # two fixed "images" with their rotations: NLL training must put the mode on them
    torch.manual_seed(0)
    head = IPDFHead(8, hidden=64, layers=2, frequencies=2) if name == "ipdf" else MatrixDensityHead(name, 8, hidden=32)
    loss = DensityNLLLoss(head, samples=256)
    fmap = torch.randn(2, 8, 1, 1)
    target = so3.random_rotations(2, generator=torch.Generator().manual_seed(3))
    opt = torch.optim.Adam(head.parameters(), lr=3e-3)
    # the Laplace density is singular at its mode (its NLL's ½ log t term is unbounded there), so its
    # gradient grows without bound as the mode nears the target: unclipped, where the mode ends
    # depends on the last bits of the arithmetic (2–11° over seeds and CPUs), clipped it settles
    # (≤ 1.2° over 8 seeds). IPDF's 300 steps left one of 6 seeds on the opposite mode (171°); 600 ≤ 4.7°
    clip = name == "laplace"
    for _ in range(300 if name == "fisher" else 600):
        opt.zero_grad()
        loss(head(fmap), target).loss.backward()
        if clip:
            torch.nn.utils.clip_grad_norm_(head.parameters(), 1.0)
        opt.step()
    raw = head(fmap).detach()
    rot = head.rotations(raw, so3.Readout("hierarchical", 4)) if name == "ipdf" else head.to_rotation(raw)
    err = torch.rad2deg(so3.geodesic_distance(rot, target))
    assert (err < {"ipdf": 8.0, "fisher": 2.0, "laplace": 5.0}[name]).all(), err
