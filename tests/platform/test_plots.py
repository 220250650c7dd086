"""Plots put the ground truth where the distribution peaks: both in the label frame."""

import math
import types

import numpy as np
import torch

from equipose import so3
from equipose.platform import callbacks as callbacks_module
from equipose.platform.callbacks import DistributionPlots
from equipose.platform.module import PoseModule
from equipose.platform.plots import close, mollweide_coords, plot_prediction, plot_so3_distribution

MODEL = dict(backbone="resnet18", image_size=32, channels=8, lmax=4)


def _labels(n, seed):
    rot = so3.random_rotations(64, generator=torch.Generator().manual_seed(seed))
    beta = so3.matrix_to_angles(rot)[1]
    return rot[(beta > 0.5) & (beta < math.pi - 0.5)][:n]  # away from the poles, where longitude is ill-defined


def _mode_and_truth(fig):
    ax = fig.axes[0]
    dist, truth = ax.collections[0], ax.collections[1]
    mode = dist.get_offsets()[int(np.argmax(dist.get_sizes()))]
    return np.asarray(mode), np.asarray(truth.get_offsets()[0])


def test_a_sharp_distribution_peaks_under_the_ground_truth_marker(tmp_path):
    module = PoseModule(model=MODEL, loss={"name": "mse"}, class_names=("a",))
    for label in _labels(3, 0):
        psi = 4 * so3.flat_wigner(label.transpose(-1, -2)[None], 4)  # sharp, network frame
        probs, grid = module.distribution(psi, 3)
        fig = plot_so3_distribution(probs[0], grid, label, str(tmp_path / "d.png"))
        mode, truth = _mode_and_truth(fig)
        close(fig)
        assert np.linalg.norm(mode - truth) < math.radians(2 * so3.so3_healpix_resolution_deg(3))
        # the same plot of the network-frame grid (the old mistake) puts the truth elsewhere
        wrong = plot_so3_distribution(probs[0], grid.transpose(-1, -2), label)
        w_mode, w_truth = _mode_and_truth(wrong)
        close(wrong)
        assert np.linalg.norm(w_mode - w_truth) > math.radians(20) or np.allclose(label, label.T, atol=0.2)


def test_the_plots_callback_draws_truth_and_distribution_in_one_frame(monkeypatch, tmp_path):
    module = PoseModule(model=MODEL, loss={"name": "mse"}, class_names=("a",))
    labels = _labels(2, 1)
    monkeypatch.setattr(module, "forward", lambda img, cls=None: 4 * so3.flat_wigner(labels.transpose(-1, -2), 4))
    drawn = []
    monkeypatch.setattr(callbacks_module, "plot_so3_distribution",
                        lambda p, g, t, path, title: drawn.append(plot_so3_distribution(p, g, t, path, title=title)) or drawn[-1])
    monkeypatch.setattr(callbacks_module, "close", lambda fig: None)
    cb = DistributionPlots(str(tmp_path), num_images=2, level=3)
    cb._batch = {"img": torch.zeros(2, 1, 32, 32), "cls": torch.zeros(2, dtype=torch.long), "rot": labels}
    trainer = types.SimpleNamespace(sanity_checking=False, is_global_zero=True, current_epoch=0, loggers=[], global_step=0)
    cb.on_validation_epoch_end(trainer, module)
    assert len(drawn) == 2 and (tmp_path / "epoch000_1.png").is_file()
    for fig in drawn:
        mode, truth = _mode_and_truth(fig)
        assert np.linalg.norm(mode - truth) < math.radians(2 * so3.so3_healpix_resolution_deg(3))
        close(fig)
    # validation by steps: two validations of one epoch keep both plots
    for step in (10, 20):
        cb.on_validation_epoch_end(types.SimpleNamespace(**{**vars(trainer), "val_check_interval": 10, "global_step": step}), module)
    assert {p.name for p in tmp_path.glob("epoch000_step*_1.png")} == {"epoch000_step10_1.png", "epoch000_step20_1.png"}


def test_prediction_figure_marks_the_prediction_at_its_euler_angles():
    label = _labels(1, 2)[0]
    grid = so3.so3_healpix_grid(2)
    probs = torch.softmax(torch.randn(len(grid)), 0)
    fig = plot_prediction(np.zeros((32, 32), np.uint8), probs, grid, label)
    ax = fig.axes[1]
    cross = np.asarray(ax.collections[-1].get_offsets()[0])
    lon, lat, _ = mollweide_coords(label[None])
    assert np.allclose(cross, [lon[0], lat[0]], atol=1e-6)
    close(fig)


def test_error_histograms_count_each_class_in_10_degree_bins():
    from equipose.platform.plots import ERROR_BINS, plot_error_histograms

    rng = np.random.default_rng(0)
    errors = np.concatenate([rng.uniform(0, 30, 40), rng.uniform(170, 180, 10), rng.uniform(0, 180, 30)])
    classes = np.array([0] * 50 + [2] * 30)
    fig = plot_error_histograms(errors, classes, ("desk", "unused", "sofa"))
    desk, sofa = fig.axes[0], fig.axes[1]
    assert [p.get_height() for p in desk.patches] == np.histogram(errors[:50], ERROR_BINS)[0].tolist()
    assert [p.get_height() for p in sofa.patches] == np.histogram(errors[50:], ERROR_BINS)[0].tolist()
    assert desk.patches[-1].get_height() == 10 and desk.get_title().startswith("desk")  # the half turns
    close(fig)


def test_the_degree_figure_draws_the_records_values_in_degree_order(tmp_path):
    from equipose.platform.plots import plot_degree_fit

    rng = np.random.default_rng(0)
    values = {f"asymmetric/degree_{m}_l{l}": float(rng.random()) for m in ("fit", "cosine", "residual") for l in range(4)}
    fig = plot_degree_fit(values, 3, str(tmp_path / "degree_fit.png"), prefix="asymmetric/")
    left, right = fig.axes
    fit, cosine = (line for line in left.get_lines() if len(line.get_xdata()) == 4)
    residual = next(line for line in right.get_lines() if len(line.get_xdata()) == 4)
    for line, m in ((fit, "fit"), (cosine, "cosine"), (residual, "residual")):
        assert list(line.get_xdata()) == [0, 1, 2, 3]
        assert np.allclose(line.get_ydata(), [values[f"asymmetric/degree_{m}_l{l}"] for l in range(4)])
    assert (tmp_path / "degree_fit.png").stat().st_size > 0
