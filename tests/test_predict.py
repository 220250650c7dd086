"""``python -m equipose.predict`` on the probe's cases: one input that cannot be served is
reported in one line while the others are predicted.

The checkpoint is an untrained tiny model saved as Lightning saves one (its ``state_dict`` and
``hyper_parameters``): what is pinned is that predict serves every other input, and serves it
the rotation ``PoseModule.predict_rotations`` gives on the same image.
"""

import json
import os

import numpy as np
import pytest
import torch
from PIL import Image

from equipose.data.images import to_tensor
from equipose.platform.module import PoseModule
from equipose.platform.checkpoints import load_module
from equipose.predict import main as predict

TINY_MODEL = dict(backbone="resnet18", image_size=32, channels=16, lmax=2, pretrained=False)


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    torch.manual_seed(0)
    module = PoseModule(model=TINY_MODEL, loss={"name": "mse"}, class_names=("object",), readout={"level": 1})
    path = tmp_path_factory.mktemp("ckpt") / "tiny.ckpt"
    torch.save({"state_dict": module.state_dict(), "hyper_parameters": dict(module.hparams)}, path)
    return str(path)


def _images(folder, n, seed=0):
    folder.mkdir()
    rng = np.random.default_rng(seed)
    paths = []
    for i in range(n):
        paths.append(folder / f"img{i}.png")
        Image.fromarray(rng.integers(0, 256, (32, 32, 3), dtype=np.uint8)).save(paths[-1])
    return paths


def _expected(ckpt, path):
    module = load_module(ckpt).eval()
    with torch.no_grad():
        x = to_tensor(np.array(Image.open(path).convert("RGB")), 32)[None]
        return module.predict_rotations(module(x, torch.zeros(1, dtype=torch.long)))[0].double()


def _assert_prediction(ckpt, path, got):
    """``got`` (3, 3) is the image's predicted rotation: ``PoseModule.predict_rotations`` on it
    alone, or — where the untrained model's readout has exact ties (its outputs hold structural
    zeros, and a batch's float noise breaks a tie otherwise) — a rotation of the same score
    ⟨Ψ̂, D(R)⟩ on the image's own Ψ̂."""
    from equipose import so3
    from equipose.data.label_frame import label_to_network

    got = so3.project_to_so3(torch.as_tensor(got, dtype=torch.float64))  # a printed matrix is rounded to 4 decimals
    expected = _expected(ckpt, path)
    if torch.allclose(got, expected, atol=1e-4):
        return
    module = load_module(ckpt).eval()
    with torch.no_grad():
        x = to_tensor(np.array(Image.open(path).convert("RGB")), 32)[None]
        psi = module(x, torch.zeros(1, dtype=torch.long))[0].double()
    score = lambda r: float(psi @ so3.flat_wigner(label_to_network(r[None]), 2)[0])  # noqa: E731
    assert abs(score(got) - score(expected)) < 1e-3 * max(1.0, abs(score(expected))), (got, expected)


def test_an_empty_folder_in_the_list_is_reported_in_one_line_and_the_other_folders_are_predicted(ckpt, tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "notes.txt").write_text("no image here")
    good = _images(tmp_path / "good", 2)
    assert predict([str(empty), str(tmp_path / "good"), "--ckpt", ckpt, "--json", "--no-plots"]) == 1
    captured = capsys.readouterr()
    records = json.loads(captured.out)
    assert [r["image"] for r in records] == [str(p) for p in good]
    for rec, path in zip(records, good):
        _assert_prediction(ckpt, path, rec["rotation"])
    (line,) = captured.err.strip().splitlines()
    assert line.startswith(f"[equipose] folder {empty} holds no image") and "other inputs are predicted" in line


def test_only_empty_folders_is_still_a_refusal_naming_them(ckpt, tmp_path):
    (tmp_path / "a").mkdir()
    with pytest.raises(FileNotFoundError, match="folder .*a holds no image"):
        predict([str(tmp_path / "a"), "--ckpt", ckpt])


def test_plots_into_a_folder_that_cannot_be_written_still_prints_every_rotation_then_one_line(ckpt, tmp_path, capsys):
    paths = _images(tmp_path / "imgs", 2)
    blocker = tmp_path / "a_file"
    blocker.write_text("a file where the plots folder's parent should be")
    plots = blocker / "figs"  # cannot be created, for root too
    assert predict([str(tmp_path / "imgs"), "--ckpt", ckpt, "--plots", str(plots)]) == 1
    captured = capsys.readouterr()
    for path in paths:  # each image's rotation, as the table prints it
        block = captured.out.split(f"{path}\n  rotation (object-to-camera):\n", 1)[1]
        printed = [[float(v) for v in line.split()] for line in block.splitlines()[:3]]
        _assert_prediction(ckpt, path, printed)
    assert "figure:" not in captured.out and not plots.exists()
    (line,) = captured.err.strip().splitlines()
    assert line.startswith(f"[equipose] --plots {plots}: cannot write the figures there") and "--no-plots" in line


def test_json_output_with_unwritable_plots_holds_the_rotations(ckpt, tmp_path, capsys):
    (path,) = _images(tmp_path / "imgs", 1)
    (tmp_path / "f").write_text("")
    assert predict([str(path), "--ckpt", ckpt, "--json", "--plots", str(tmp_path / "f" / "x")]) == 1
    (rec,) = json.loads(capsys.readouterr().out)
    assert "plot" not in rec
    _assert_prediction(ckpt, path, rec["rotation"])


def test_the_command_line_refuses_in_one_line(ckpt, tmp_path, capsys, monkeypatch):
    import sys

    from equipose.predict import _cli

    monkeypatch.setattr(sys, "argv", ["predict", str(tmp_path / "missing.png"), "--ckpt", ckpt])
    assert _cli() == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"[equipose] error: image {tmp_path / 'missing.png'} does not exist."]


def test_images_of_one_name_in_two_folders_get_a_figure_each(ckpt, tmp_path, capsys):
    from equipose.predict import plot_names

    a = _images(tmp_path / "a", 1, seed=1)[0]
    b = _images(tmp_path / "b", 1, seed=2)[0]
    plots = tmp_path / "plots"
    assert predict([str(a), str(b), "--ckpt", ckpt, "--json", "--plots", str(plots)]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert [os.path.basename(r["plot"]) for r in recs] == ["a__img0_prediction.png", "b__img0_prediction.png"]
    assert sorted(os.listdir(plots)) == ["a__img0_prediction.png", "b__img0_prediction.png"]
    assert (plots / "a__img0_prediction.png").read_bytes() != (plots / "b__img0_prediction.png").read_bytes()
    for rec, path in zip(recs, (a, b)):  # each record is its own image's rotation
        _assert_prediction(ckpt, path, rec["rotation"])
    assert plot_names(["x/one.png", "y/two.png"]) == {"x/one.png": "one_prediction.png", "y/two.png": "two_prediction.png"}


def test_an_image_too_large_to_decode_is_one_line_and_the_others_are_predicted(ckpt, tmp_path, capsys, monkeypatch):
    """PIL refuses a file far larger than its pixel limit (a decompression bomb): that file is one
    line naming it, and the image beside it is still predicted."""
    good = _images(tmp_path / "good", 1)[0]
    huge = tmp_path / "huge.png"
    Image.fromarray(np.zeros((64, 64, 3), np.uint8)).save(huge)
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 1000)  # 64² = 4 096 > 2 × 1 000: PIL's DecompressionBombError
    assert predict([str(huge), str(good), "--ckpt", ckpt, "--json"]) == 1
    captured = capsys.readouterr()
    assert "huge.png is too large to be read as an image" in captured.err
    records = json.loads(captured.out)
    assert records[0]["image"] == str(huge) and "error" in records[0]
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 89_478_485)
    _assert_prediction(ckpt, good, records[1]["rotation"])
