"""Checkpoints are written atomically: a failed save leaves the previous file intact."""

import errno
import os

import pytest
import torch

from equipose.platform.checkpoints import AtomicCheckpointIO


def test_a_failed_checkpoint_save_leaves_the_previous_one_intact(tmp_path, monkeypatch):
    io, path = AtomicCheckpointIO(), tmp_path / "last.ckpt"
    io.save_checkpoint({"epoch": 1, "w": torch.ones(3)}, path)

    def disk_full(obj, f, *a, **k):
        f.write(b"half a checkpoint")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch, "save", disk_full)
    with pytest.raises(OSError, match="no space left to save .*previous checkpoint there is unchanged"):
        io.save_checkpoint({"epoch": 2, "w": torch.zeros(3)}, path)
    monkeypatch.undo()
    assert torch.load(path, weights_only=True)["epoch"] == 1
    assert sorted(os.listdir(tmp_path)) == ["last.ckpt"]  # no temporary file left behind


def test_a_checkpoint_from_before_the_harmonic_filter_loads_with_the_spatial_filter_it_was_trained_with(tmp_path):
    """A checkpoint whose model hyperparameters lack ``s2_filter`` (written before the key) holds
    a spatial S² filter's 48 kernel-grid values: it loads as trained and gives the same outputs;
    new checkpoints name their filter."""
    from equipose.platform.checkpoints import load_module
    from equipose.platform.module import PoseModule

    model = dict(backbone="resnet18", backbone_stages=2, image_size=32, channels=8, lmax=2)
    torch.manual_seed(0)
    old = PoseModule(model={**model, "s2_filter": "spatial"}, loss={"name": "mse"}, class_names=("a",), readout={"level": 1})
    hp = dict(old.hparams)
    hp["model"] = {k: v for k, v in hp["model"].items() if k != "s2_filter"}  # as the older code wrote it
    path = tmp_path / "old.ckpt"
    torch.save({"state_dict": old.state_dict(), "hyper_parameters": hp}, path)
    loaded = load_module(str(path)).eval()
    assert loaded.model.trunk.s2_conv.filter == "spatial" and loaded.model.trunk.s2_conv.weight.shape[-1] == 48
    x = torch.rand(2, 3, 32, 32)
    with torch.no_grad():
        assert torch.equal(loaded(x), old.eval()(x))
    new = PoseModule(model=model, loss={"name": "mse"}, class_names=("a",))
    assert new.hparams["model"]["s2_filter"] == "harmonic"  # written into every new checkpoint


def test_checkpoints_and_records_are_written_with_a_plain_files_mode(tmp_path):
    from equipose.platform.outputs import atomic_write_text

    umask = os.umask(0o022)
    try:
        AtomicCheckpointIO().save_checkpoint({"w": torch.ones(1)}, tmp_path / "a.ckpt")
        atomic_write_text(str(tmp_path / "metrics.json"), "{}")
    finally:
        os.umask(umask)
    assert oct((tmp_path / "a.ckpt").stat().st_mode & 0o777) == oct(0o644)
    assert oct((tmp_path / "metrics.json").stat().st_mode & 0o777) == oct(0o644)


def test_weights_of_another_shape_are_one_line_naming_the_file_and_the_tensor(tmp_path):
    from equipose.platform.checkpoints import load_module
    from equipose.platform.module import PoseModule

    model = dict(backbone="resnet18", image_size=32, channels=16, lmax=2, pretrained=False)
    module = PoseModule(model=model, loss={"name": "mse"}, class_names=("object",), readout={"level": 1})
    state = module.state_dict()
    key = next(k for k, v in state.items() if v.dim() >= 2)
    state[key] = torch.zeros(*[s + 1 for s in state[key].shape])  # one tensor of another size
    path = tmp_path / "sized.ckpt"
    torch.save({"state_dict": state, "hyper_parameters": dict(module.hparams)}, path)
    with pytest.raises(ValueError) as err:
        load_module(str(path))
    message = str(err.value)
    assert "\n" not in message and str(path) in message and key in message and "another shape" in message
