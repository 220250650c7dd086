import math

import pytest
import torch

from equipose import so3
from equipose.platform.functional import asymmetric_class_mean, rotation_error_deg, summarize_errors
from equipose.platform.metrics import LogLikelihoodMetric, RotationErrorMetric


def _rot_about_y(deg):
    return so3.rotvec_to_matrix(torch.tensor([[0.0, math.radians(d), 0.0] for d in deg], dtype=torch.float64))


def test_errors_with_equivalent_sets():
    truth = _rot_about_y([0, 0])
    pred = _rot_about_y([10, 40])
    assert torch.allclose(rotation_error_deg(pred, truth), torch.tensor([10.0, 40.0], dtype=torch.float64))
    sets = torch.stack([truth, _rot_about_y([12, 35])], 1)  # (2, 2, 3, 3): second members are nearer
    assert torch.allclose(rotation_error_deg(pred, sets), torch.tensor([2.0, 5.0], dtype=torch.float64), atol=1e-9)
    # padding beyond n_equiv is ignored
    assert torch.allclose(rotation_error_deg(pred, sets, torch.tensor([1, 1])), torch.tensor([10.0, 40.0], dtype=torch.float64))


def test_summary_is_the_mean_over_classes_of_per_class_statistics():
    errors = torch.tensor([1.0, 2.0, 100.0, 4.0, 20.0, 40.0])
    classes = torch.tensor([0, 0, 0, 1, 1, 1])
    s = summarize_errors(errors, classes, ("a", "b", "c"))
    assert s["per_class/a/median_deg"] == 2.0 and s["per_class/b/median_deg"] == 20.0
    assert s["median_deg"] == 11.0 and s["global/median_deg"] == 4.0  # torch's lower median of 6 values
    assert s["acc3"] == pytest.approx((2 / 3 + 0) / 2) and s["acc30"] == pytest.approx((2 / 3 + 2 / 3) / 2)
    assert "per_class/c/median_deg" not in s and s["count"] == 6
    flips = summarize_errors(torch.tensor([149.0, 150.0, 179.0, 10.0]), torch.tensor([0, 0, 0, 1]), ("a", "b"))
    assert flips["per_class/a/flip150"] == pytest.approx(2 / 3) and flips["per_class/b/flip150"] == 0.0
    assert flips["flip150"] == pytest.approx(1 / 3) and flips["global/flip150"] == pytest.approx(0.5)


def test_metric_classes_accumulate_and_reset():
    m = RotationErrorMetric(("a", "b"))
    truth = _rot_about_y([0, 0, 0])
    m.update(_rot_about_y([5, 50, 2]).float(), truth.float(), torch.tensor([0, 1, 0]))
    m.update(_rot_about_y([8]).float(), truth[:1].float(), torch.tensor([1]))
    out = m.compute()
    assert out["per_class/a/median_deg"] == pytest.approx(2.0, abs=1e-3) and out["count"] == 4
    m.reset()
    assert m.compute()["count"] == 0
    ll = LogLikelihoodMetric(("a", "b"))
    ll.update(torch.tensor([1.0, 3.0, -2.0]), torch.tensor([0, 0, 1]))
    out = ll.compute()
    assert out["per_class/a/loglik"] == 2.0 and out["loglik"] == 0.0 and out["global/loglik"] == pytest.approx(2 / 3)


def test_asymmetric_class_mean_leaves_out_the_symmetric_and_unseen_classes():
    values = {"per_class/a/median_deg": 10.0, "per_class/a/acc30": 0.8, "per_class/b/median_deg": 170.0,
              "per_class/b/acc30": 0.0, "per_class/c/median_deg": 30.0, "per_class/c/acc30": 0.4, "median_deg": 70.0}
    out = asymmetric_class_mean(values, ("a", "b", "c", "d"), symmetric_classes=("b",))
    assert out == {"asymmetric/median_deg": 20.0, "asymmetric/acc30": pytest.approx(0.6), "asymmetric/classes": "a,c"}
    assert asymmetric_class_mean(values, ("b",), ("b",)) == {}


def test_degree_fit_is_one_for_the_truth_zero_for_nothing_and_per_degree_for_a_cut():
    from equipose.platform.functional import degree_fit

    rot = so3.random_rotations(5, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    psi = so3.flat_wigner(rot, 6)
    exact = degree_fit(psi, rot, 6)  # (B, 3, L+1): fit, cosine, residual
    assert torch.allclose(exact[:, 0], torch.ones(5, 7, dtype=torch.float64))
    assert torch.allclose(exact[:, 1], torch.ones(5, 7, dtype=torch.float64))
    assert torch.allclose(exact[:, 2], torch.zeros(5, 7, dtype=torch.float64), atol=1e-12)
    nothing = degree_fit(torch.zeros_like(psi), rot, 6)
    assert torch.allclose(nothing[:, 0], torch.zeros(5, 7, dtype=torch.float64))
    assert torch.allclose(nothing[:, 2], torch.ones(5, 7, dtype=torch.float64))
    # half of degrees ≤ 5, nothing of degree 6: the fit reads 0.5 … 0.5, 0; the cosine stays 1 where a degree is there
    cut = 0.5 * psi.clone()
    cut[:, 286:] = 0  # degree 6 starts at Σ_{l ≤ 5} (2l+1)² = 286
    values = degree_fit(cut, rot, 6)
    assert torch.allclose(values[:, 0, :6], torch.full((5, 6), 0.5, dtype=torch.float64))
    assert torch.allclose(values[:, 0, 6], torch.zeros(5, dtype=torch.float64))
    assert torch.allclose(values[:, 1, :6], torch.ones(5, 6, dtype=torch.float64))
    assert torch.allclose(values[:, 2, :6], torch.full((5, 6), 0.5, dtype=torch.float64))
    # against a projection computed independently, one block at a time from e3nn's Wigner D
    from e3nn import o3

    noisy = psi + torch.randn(psi.shape, generator=torch.Generator().manual_seed(4), dtype=torch.float64)
    l = 3
    angles = o3.matrix_to_angles(rot)
    torch.set_default_dtype(torch.float64)
    try:
        block = (7 ** 0.5) * o3.wigner_D(l, *angles).reshape(5, -1)
    finally:
        torch.set_default_dtype(torch.float32)
    start = sum((2 * k + 1) ** 2 for k in range(l))
    mine = noisy[:, start:start + 49]
    expected = (mine * block).sum(-1) / 49
    assert torch.allclose(degree_fit(noisy, rot, 6)[:, 0, l], expected, atol=1e-9)


def test_degree_fit_metric_is_a_class_mean_of_image_means():
    from equipose.platform.metrics import DegreeFitMetric

    rot = so3.random_rotations(6, generator=torch.Generator().manual_seed(5))
    psi = so3.flat_wigner(rot, 2)
    pred = psi.clone()
    pred[3:] = 0  # class 1 (items 3..5) predicts nothing, class 0 exactly
    metric = DegreeFitMetric(["a", "b", "c"], lmax=2)
    metric.update(pred[:2], rot[:2], torch.tensor([0, 0]))
    metric.update(pred[2:], rot[2:], torch.tensor([0, 1, 1, 1]))
    out = metric.compute()
    assert out["per_class/a/degree_fit_l2"] == pytest.approx(1.0) and out["per_class/b/degree_fit_l2"] == pytest.approx(0.0)
    assert "per_class/c/degree_fit_l2" not in out  # unseen classes stay out of the mean
    assert out["degree_fit_l1"] == pytest.approx(0.5) and out["global/degree_fit_l1"] == pytest.approx(0.5)
    assert out["degree_residual_l0"] == pytest.approx(0.5)
