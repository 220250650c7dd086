import math

import pytest
import torch

from equipose import so3
from equipose.nn import PoseHead
from equipose.nn.losses import DistributionLoss, JointLoss, ParametrizationLoss, WignerLoss, build_loss, sample_equivalent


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
    # block l of the flat vector has squared norm (2l+1)²: the unit-block reading ("paper") normalises
    # each to 1, so a zero prediction costs 1 per degree, L+1 = 7 in all; uniform (the default) sums
    # the M = 455 squares
    assert torch.allclose(WignerLoss(6, "mse", "paper")(zero, rot).per_sample, torch.full((6,), 7.0))
    assert torch.allclose(WignerLoss(6, "mse")(zero, rot).per_sample, torch.full((6,), 455.0))
    assert torch.allclose(WignerLoss(6, "mse", "uniform")(zero, rot).per_sample, torch.full((6,), 455.0))
    assert torch.allclose(WignerLoss(6, "mse", "wigner_d")(zero, rot).per_sample, torch.full((6,), 49.0))  # Σ (2l+1)
    assert torch.allclose(WignerLoss(6, "mse", "per_degree")(zero, rot).per_sample, torch.ones(6))
    assert torch.allclose(WignerLoss(6, "mse", "mean")(zero, rot).per_sample, torch.ones(6))
    assert torch.allclose(WignerLoss(6, "huber", "paper", delta=10.0)(zero, rot).per_sample, torch.full((6,), 3.5))
    assert torch.allclose(WignerLoss(6, "huber", delta=10.0)(zero, rot).per_sample, torch.full((6,), 227.5))
    assert torch.allclose(WignerLoss(6, "cosine", "paper")(-psi, rot).per_sample, torch.full((6,), 14.0))
    assert torch.allclose(WignerLoss(6, "cosine")(-psi, rot).per_sample, torch.full((6,), 910.0))
    assert torch.allclose(WignerLoss(6, "geodesic", "per_degree")(-psi, rot).per_sample, torch.full((6,), math.pi), atol=1e-4)
    # an explicit per-coefficient weight list selects degrees: only l = 1, on a prediction wrong only there
    pred = psi.clone()
    pred[:, 1:10] = 0
    w = [0, 1, 0, 0, 0, 0, 0]
    assert torch.allclose(WignerLoss(6, "mse", w)(pred, rot).per_sample, torch.full((6,), 9.0))
    assert torch.allclose(WignerLoss(6, "mse", "paper")(pred, rot).per_sample, torch.ones(6))
    assert torch.allclose(WignerLoss(6, "mse")(pred, rot).per_sample, torch.full((6,), 9.0))
    assert torch.allclose(WignerLoss(6, "l1", w)(pred, rot).per_sample, psi[:, 1:10].abs().sum(-1))
    # the earlier recipe's list weighted per-degree means: 8 on degree 1's mean square
    assert torch.allclose(WignerLoss(6, "mse", "degree1_heavy")(pred, rot).per_sample, torch.full((6,), 8.0))


def test_eq1_gradient_per_coefficient(rot):
    """dL/dΨ̂_lm = 2 w_l (Ψ̂_lm − Ψ_lm) / B: eq. 1 summed over the coefficients, averaged over the batch."""
    from equipose.nn.losses import degree_weights

    psi = so3.flat_wigner(rot.double(), 6)
    pred = (psi + 0.3 * torch.randn(psi.shape, generator=torch.Generator().manual_seed(1), dtype=torch.float64)).requires_grad_()
    for preset, last in (("paper", 1 / 169), ("uniform", 1.0)):
        pred.grad = None
        WignerLoss(6, "mse", preset)(pred, rot.double()).loss.backward()
        w = torch.cat([torch.full(((2 * l + 1) ** 2,), wl, dtype=torch.float64) for l, wl in enumerate(degree_weights(6, preset))])
        expected = 2 * w * (pred.detach() - psi) / psi.shape[0]
        assert torch.allclose(pred.grad, expected, rtol=1e-10, atol=1e-12)
        assert math.isclose(w[0].item(), 1.0) and math.isclose(w[-1].item(), last)


@pytest.mark.parametrize("lmax", [2, 6])
def test_the_default_weights_train_what_the_readout_reads(lmax):
    """With the default weights, argmin over a grid of the training loss of Ψ̂ against Ψ(g) is the
    readout's argmax_g ⟨Ψ̂, Ψ(g)⟩, for any Ψ̂ (‖Ψ(g)‖² = M for every g); with the unit-block
    weights it is not."""
    gen = torch.Generator().manual_seed(2)
    grid = so3.so3_healpix_grid(2, dtype=torch.float64)  # 4 608 rotations
    psi_grid = so3.flat_wigner(grid, lmax)
    assert torch.allclose(psi_grid.pow(2).sum(-1), torch.full((len(grid),), float(so3.wigner_dim(lmax)), dtype=torch.float64))
    pred = torch.randn(16, so3.wigner_dim(lmax), generator=gen, dtype=torch.float64)
    readout = (pred @ psi_grid.T).argmax(-1)

    def loss_argmin(weights):
        loss = WignerLoss(lmax, "mse", weights)
        per = torch.stack([loss(p.expand(len(grid), -1), grid).per_sample for p in pred])  # (16, N)
        return per.argmin(-1)

    assert torch.equal(loss_argmin("uniform"), readout)
    assert WignerLoss(lmax).weights.tolist() == WignerLoss(lmax, "mse", "uniform").weights.tolist()  # the default
    assert (loss_argmin("paper") != readout).float().mean() > 0.5


def test_equivalent_sets_take_the_minimum(rot):
    other = so3.random_rotations(6, generator=torch.Generator().manual_seed(7))
    pred = so3.flat_wigner(rot, 6)
    both = torch.stack([other, rot], 1)
    assert WignerLoss(6, "mse", symmetric="set")(pred, both).loss.item() < 1e-6
    head = PoseHead("quaternion", 6)
    assert ParametrizationLoss(head, "mse", symmetric="set")(head.target(rot), both).loss.item() < 1e-10
    # the padding of a set (n_equiv) is not a member: a prediction of it is not free
    assert WignerLoss(6, "mse", symmetric="set")(pred, torch.stack([other, rot], 1), torch.full((6,), 1)).loss.item() > 1.0


def test_distribution_loss(rot):
    loss = DistributionLoss(6, level=2)
    uniform = loss(torch.zeros(6, 455), rot)
    assert torch.allclose(uniform.per_sample, torch.full((6,), math.log(4608)), atol=1e-4)
    sharp = loss(3 * so3.flat_wigner(rot, 6), rot)
    wrong = loss(3 * so3.flat_wigner(so3.random_rotations(6, generator=torch.Generator().manual_seed(9)), 6), rot)
    assert (sharp.per_sample < 0.5 * uniform.per_sample).all() and (wrong.per_sample > sharp.per_sample).all()
    # a set whose members share grid points counts each point once
    loss = DistributionLoss(6, level=2, symmetric="set")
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
    with pytest.raises(ValueError, match="loss.name"):
        WignerLoss(6, "mae")
    with pytest.raises(ValueError, match=r"lmax \+ 1 = 7 entries"):
        WignerLoss(6, "mse", [1.0, 2.0])
    with pytest.raises(ValueError, match=r"loss.weights must be one of \('uniform', 'paper'"):
        WignerLoss(6, "mse", "sqrt")
    with pytest.raises(ValueError, match="lmax = 6 only"):
        WignerLoss(4, "mse", "degree1_heavy")
    with pytest.raises(ValueError, match=r"loss.symmetric must be one of \('sample', 'set'\)"):
        build_loss("mse", PoseHead("wigner", 6), symmetric="min")
    with pytest.raises(ValueError, match="pred"):
        WignerLoss(6)(torch.zeros(6, 84), rot)
    with pytest.raises(ValueError, match="rotations"):
        WignerLoss(6)(torch.zeros(5, 455), rot)
    with pytest.raises(ValueError, match="loss"):
        build_loss("focal", PoseHead("wigner", 6))
    with pytest.raises(ValueError, match="kind"):
        build_loss("cosine", PoseHead("rot6d", 6))


def test_sampling_draws_each_member_uniformly_and_never_the_padding():
    sets = so3.random_rotations(4 * 5, generator=torch.Generator().manual_seed(3)).reshape(4, 5, 3, 3)
    n = torch.tensor([5, 3, 1, 2])
    torch.manual_seed(0)
    counts = torch.zeros(4, 5)
    for _ in range(2000):
        drawn = sample_equivalent(sets, n)
        hit = (drawn[:, None] - sets).abs().amax((-1, -2)) < 1e-7  # (4, 5)
        assert (hit.sum(1) >= 1).all()
        counts += hit.float()
    assert (counts[torch.arange(5)[None] >= n[:, None]] == 0).all()  # padding never drawn
    for b, k in enumerate(n.tolist()):
        share = counts[b, :k] / 2000
        assert torch.allclose(share, torch.full((k,), 1 / k), atol=0.04), (b, share)


def _symsol1_group(name):
    import numpy as np

    from equipose.render.solids import make_solid

    return torch.from_numpy(np.ascontiguousarray(make_solid(name)[3])).float()


def _descend(loss, target_sets, steps, lr, decay=False):
    """SGD on a free Ψ̂ (B, 455); ``decay``: lr/(t+1), the Robbins–Monro steps under which SGD on
    a sampled target converges (for eq. 1 with unit weights and B = 2, the running mean of the draws)."""
    psi = torch.zeros(target_sets.shape[0], 455, requires_grad=True)
    opt = torch.optim.SGD([psi], lr=lr)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, (lambda t: 1 / (t + 1)) if decay else (lambda t: 1.0))
    for _ in range(steps):
        opt.zero_grad()
        loss(psi, target_sets).loss.backward()
        opt.step()
        sched.step()
    return psi.detach()


@pytest.mark.parametrize("name", ["cube", "cone"])
def test_sampled_targets_lead_a_free_prediction_to_the_set_mean(name):
    """Under the paper's protocol the regression optimum of a free Ψ̂ (no network) is the mean of
    flat_wigner over the set of equivalent rotations; the min-over-set loss collapses onto one."""
    torch.manual_seed(0)
    group = _symsol1_group(name)  # (G, 3, 3)
    base = so3.random_rotations(2, generator=torch.Generator().manual_seed(5))
    sets = base[:, None] @ group[None]  # (2, G, 3, 3): R S, SYMSOL's sets
    mean = so3.flat_wigner(sets, 6).mean(1)  # (2, 455)
    sampled = _descend(WignerLoss(6, "mse", "uniform"), sets, steps=1000, lr=1.0, decay=True)
    members = so3.flat_wigner(sets, 6)  # (2, G, 455), each of norm √455
    # the mean of 1000 draws is ≈ √(455 − |mean|²) / √1000 ≤ 0.7 from the set mean; a member is ≥ 10 away
    assert (sampled - mean).norm(dim=1).max() < 1.2
    assert (members - mean[:, None]).norm(dim=-1).min() > 10
    collapsed = _descend(WignerLoss(6, "mse", "uniform", symmetric="set"), sets, steps=100, lr=0.5)
    assert (collapsed[:, None] - members).norm(dim=-1).min(1).values.max() < 0.1
    assert (collapsed - mean).norm(dim=1).min() > 10


@pytest.mark.parametrize("name", ["tet", "cube", "icosa", "cone", "cyl"])
def test_the_set_mean_scores_the_papers_magnitude_and_one_member_about_minus_400(name):
    """IPDF log-likelihood at level 3 (36 864 cells) of the set-mean Ψ̂ against the set: positive
    on every SYMSOL I group (the paper's Wigner-D row averages 2.54); Ψ̂ on one member ≈ −400."""
    group = _symsol1_group(name)
    base = so3.random_rotations(2, generator=torch.Generator().manual_seed(11))
    sets = base[:, None] @ group[None]
    mean = so3.flat_wigner(sets, 6).mean(1)
    spread = so3.log_likelihood(mean, sets, 3).mean().item()
    one = so3.log_likelihood(so3.flat_wigner(sets[:, 0], 6), sets, 3).mean().item()
    assert spread > 0.5, spread
    assert -500 < one < -300, one


def test_the_reductions_of_eq1_and_a_bad_name(rot):
    """``batch_mean`` (eq. 1 per sample, batch mean), ``mean`` (PyTorch's MSELoss(): over batch ×
    coefficients) and ``sum`` (over both), against torch's own reductions of the squared error."""
    psi = so3.flat_wigner(rot, 6)
    pred = psi + 0.1 * torch.randn(psi.shape, generator=torch.Generator().manual_seed(7))
    values = {r: WignerLoss(6, "mse", "uniform", reduction=r)(pred, rot) for r in ("batch_mean", "mean", "sum")}
    assert torch.allclose(values["mean"].loss, torch.nn.MSELoss()(pred, psi), rtol=1e-5)
    assert torch.allclose(values["sum"].loss, torch.nn.MSELoss(reduction="sum")(pred, psi), rtol=1e-5)
    assert torch.allclose(values["batch_mean"].loss, (pred - psi).pow(2).sum(-1).mean(), rtol=1e-5)
    for out in values.values():  # per_sample is eq. 1 per sample whatever the reduction
        assert torch.allclose(out.per_sample, (pred - psi).pow(2).sum(-1), rtol=1e-5)
    head = PoseHead("wigner", 6)
    joint = build_loss("joint", head, reduction="mean")
    assert joint.wigner.reduction == "mean"
    with pytest.raises(ValueError, match=r"loss.reduction must be one of \('batch_mean', 'mean', 'sum'\).*'avg'"):
        WignerLoss(6, reduction="avg")
    with pytest.raises(ValueError, match=r"loss.reduction must be one of"):
        build_loss("mse", head, reduction="avg")


def test_the_weight_schedule_moves_geometrically_at_the_final_scale():
    """scheduled_weights: the start weights (rescaled) at the first step, the final ones from the
    ramp's end on, log w_l linear in the ramp's fraction up to one factor, and the total
    Σ (2l+1)² w_l that of the final weights throughout."""
    from equipose.nn.losses import degree_weights, scheduled_weights

    start = torch.tensor(degree_weights(6, "paper"), dtype=torch.float64)
    end = torch.tensor(degree_weights(6, "uniform"), dtype=torch.float64)
    sizes = torch.tensor([(2 * l + 1) ** 2 for l in range(7)], dtype=torch.float64)
    w0 = scheduled_weights(start, end, 0.0, 0.5)
    assert torch.allclose(w0 / w0[0], start / start[0], rtol=1e-12)
    for progress in (0.5, 0.7, 1.0):
        assert torch.equal(scheduled_weights(start, end, progress, 0.5), end)
    assert torch.equal(scheduled_weights(start, end, 0.0, 0.0), end)  # no ramp: the final weights at once
    for progress in (0.0, 0.1, 0.25, 0.4):
        w = scheduled_weights(start, end, progress, 0.5)
        assert math.isclose(float((sizes * w).sum()), float((sizes * end).sum()), rel_tol=1e-12)
        s = progress / 0.5  # ratio of two degrees: (start ratio)^(1 - s) · (end ratio)^s
        expected = (start / start[0]) ** (1 - s) * (end / end[0]) ** s
        assert torch.allclose(w / w[0], expected, rtol=1e-12)
    # the high degrees gain weight monotonically along the ramp
    last = [float(scheduled_weights(start, end, p, 0.5)[6] / scheduled_weights(start, end, p, 0.5)[0]) for p in (0, .1, .2, .3, .4, .5)]
    assert last == sorted(last) and math.isclose(last[0], 1 / 169) and last[-1] == 1.0


def test_a_scheduled_loss_is_eq1_with_the_weights_of_its_progress(rot):
    """WignerLoss(weights_from=...) against eq. 1 written out with the schedule's weights, at three
    points of training; its state dict is the unscheduled loss's (checkpoints load either way)."""
    from equipose.nn.losses import degree_weights, scheduled_weights

    psi = so3.flat_wigner(rot.double(), 6)
    pred = psi + 0.3 * torch.randn(psi.shape, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    loss = WignerLoss(6, "mse", "uniform", weights_from="paper", weights_ramp=0.4)
    assert loss.scheduled and not WignerLoss(6).scheduled
    start = torch.tensor(degree_weights(6, "paper"), dtype=torch.float64)
    end = torch.tensor(degree_weights(6, "uniform"), dtype=torch.float64)
    for progress in (0.0, 0.2, 0.9):
        loss.set_progress(progress)
        w = scheduled_weights(start, end, progress, 0.4)
        per_coefficient = torch.cat([torch.full(((2 * l + 1) ** 2,), float(wl), dtype=torch.float64) for l, wl in enumerate(w)])
        expected = (per_coefficient * (pred - psi) ** 2).sum(-1)
        assert torch.allclose(loss(pred, rot.double()).per_sample, expected, rtol=1e-10)
    assert torch.allclose(loss(pred, rot.double()).per_sample, WignerLoss(6, "mse")(pred, rot.double()).per_sample)
    assert loss.state_dict().keys() == WignerLoss(6).state_dict().keys()
    WignerLoss(6).load_state_dict(loss.state_dict())
    with pytest.raises(ValueError, match="loss.weights_ramp"):
        WignerLoss(6, weights_from="paper", weights_ramp=1.5)
    with pytest.raises(ValueError, match="loss.weights_from schedules between positive weights"):
        WignerLoss(6, weights_from=[0, 1, 1, 1, 1, 1, 1])
    with pytest.raises(ValueError, match="loss.weights must be one of"):
        WignerLoss(6, weights_from="coarse")
    joint = build_loss("joint", PoseHead("wigner", 6), weights_from="paper", level=1)
    assert joint.wigner.scheduled and joint.wigner.weights_ramp == 0.5
