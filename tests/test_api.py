"""The Python API (``equipose.load(checkpoint).predict(images)``): the rotation of each image is
the one ``PoseModule.predict_rotations`` and the predict CLI give; a batch gives what one image
at a time gives; paths, PIL images, arrays and tensors of one image agree; the distribution is
the module's; the example script runs."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch
from PIL import Image

import equipose
from equipose.predict import main as predict_cli

from .test_predict import _assert_prediction, _images, ckpt  # noqa: F401 — ckpt: the tiny checkpoint fixture

ROOT = os.path.join(os.path.dirname(__file__), "..")


def test_three_lines_predict_a_batch_and_it_is_the_clis_rotation(ckpt, tmp_path, capsys):
    paths = [str(p) for p in _images(tmp_path / "imgs", 5)]
    predictor = equipose.load(ckpt)
    result = predictor.predict(paths, batch_size=2)
    assert result.rotations.shape == (5, 3, 3) and result.names == paths and result.parametrization == "wigner"
    assert result.raw.shape == (5, 1 + 9 + 25)  # Ψ̂ to L = 2
    assert predict_cli([*paths, "--ckpt", ckpt, "--json", "--batch-size", "2"]) == 0
    printed = json.loads(capsys.readouterr().out)
    for rec, rot in zip(printed, result.rotations):
        assert np.allclose(rec["rotation"], rot.double().numpy(), atol=1e-6)
    for path, rot in zip(paths, result.rotations):  # and each is the module's on the image alone
        _assert_prediction(ckpt, path, rot)
    # the rotations in the other parametrizations are the same rotations
    assert torch.allclose(equipose.api.Prediction(result.rotations, result.raw, "wigner", paths).quaternions, result.quaternions)


def test_a_batch_gives_what_one_image_at_a_time_gives(ckpt, tmp_path):
    paths = [str(p) for p in _images(tmp_path / "imgs", 6, seed=3)]
    predictor = equipose.load(ckpt)
    batched = predictor.predict(paths, batch_size=4)
    single = [predictor.predict(p, batch_size=1) for p in paths]
    assert torch.allclose(batched.raw, torch.cat([s.raw for s in single]), atol=1e-5)
    for path, rot in zip(paths, batched.rotations):
        _assert_prediction(ckpt, path, rot)


def test_paths_pil_images_arrays_and_tensors_of_one_image_agree(ckpt, tmp_path):
    path = str(_images(tmp_path / "imgs", 1, seed=5)[0])
    arr = np.array(Image.open(path).convert("RGB"))
    predictor = equipose.load(ckpt)
    inputs = [path, Image.open(path), arr, torch.from_numpy(arr).permute(2, 0, 1).float() / 255, torch.from_numpy(arr).permute(2, 0, 1)]
    raws = [predictor.predict(x).raw for x in inputs]
    assert all(torch.allclose(r, raws[0], atol=1e-6) for r in raws)
    batch = torch.from_numpy(np.stack([arr, arr])).permute(0, 3, 1, 2)  # a (B, C, H, W) uint8 tensor is a batch
    assert predictor.predict(batch).rotations.shape == (2, 3, 3)
    with pytest.raises(ValueError, match=r"is not a readable image"):
        predictor.predict([str(tmp_path / "imgs")])  # a folder is not an image
    with pytest.raises(ValueError, match=r"cls='chair' is not a class of this model"):
        predictor.predict(path, cls="chair")


def test_the_distribution_is_the_modules_and_the_plot_marks_the_prediction(ckpt, tmp_path):
    from equipose.platform.plots import close, mollweide_coords

    path = str(_images(tmp_path / "imgs", 1, seed=7)[0])
    predictor = equipose.load(ckpt)
    result = predictor.predict(path, distribution=True, level=1)
    x, _ = predictor.preprocess([path])
    with torch.no_grad():
        expected, grid = predictor.module.distribution(predictor.module(x, torch.zeros(1, dtype=torch.long)), 1)
    assert torch.allclose(result.probabilities, expected, atol=1e-6) and torch.allclose(result.grid, grid)
    assert torch.allclose(result.probabilities.sum(1), torch.ones(1), atol=1e-5)
    fig = predictor.plot(result, 0, str(tmp_path / "fig.png"))
    cross = np.asarray(fig.axes[1].collections[-1].get_offsets()[0])
    lon, lat, _ = mollweide_coords(result.rotations[:1])
    assert np.allclose(cross, [lon[0], lat[0]], atol=1e-6)  # the marker sits at the predicted rotation
    close(fig)


def test_the_example_script_predicts_your_images(ckpt, tmp_path):
    paths = [str(p) for p in _images(tmp_path / "imgs", 2, seed=9)]
    done = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "predict_your_images.py"), *paths, "--ckpt", ckpt,
                           "--plots", str(tmp_path / "plots")], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    result = equipose.load(ckpt).predict(paths, batch_size=16)
    for path, rot in zip(paths, result.rotations):
        block = done.stdout.split(path, 1)[1]
        first_row = [float(v) for v in block.split("[[", 1)[1].split("]", 1)[0].split()]
        assert np.allclose(first_row, rot[0].numpy(), atol=1e-4)
    assert sorted(os.listdir(tmp_path / "plots")) == ["img0_prediction.png", "img1_prediction.png"]
