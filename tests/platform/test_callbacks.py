"""The progress line per epoch (``EpochProgressLine``): what a user sees when the output is not a terminal."""

import io
import itertools
import re

import lightning as L
import pytest
import torch
from torch import nn

from equipose.platform.callbacks import EpochProgressLine


class _Tiny(L.LightningModule):
    """One weight; records each training loss; logs val/median_deg = 10 × (epoch + 1)."""

    def __init__(self):
        super().__init__()
        self.w = nn.Parameter(torch.tensor(1.0))
        self.losses: dict[int, list[float]] = {}

    def training_step(self, batch, batch_idx):
        loss = (self.w * batch[0]).pow(2).mean()
        self.losses.setdefault(self.current_epoch, []).append(float(loss.detach()))
        return loss

    def validation_step(self, batch, batch_idx):
        pass

    def on_validation_epoch_end(self):
        self.log("val/median_deg", 10.0 * (self.current_epoch + 1))

    def configure_optimizers(self):
        return torch.optim.SGD(self.parameters(), lr=0.05)


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def _fit(callback, epochs=2):
    data = torch.utils.data.DataLoader(torch.utils.data.TensorDataset(torch.arange(1.0, 7.0)), batch_size=2)
    module = _Tiny()
    trainer = L.Trainer(max_epochs=epochs, logger=False, enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False, num_sanity_val_steps=1, callbacks=[callback])
    trainer.fit(module, data, data)
    return module


def test_one_line_per_epoch_with_the_epochs_mean_loss_and_its_validation_median():
    out = io.StringIO()  # a file or a pipe: not a terminal
    module = _fit(EpochProgressLine(stream=out))
    lines = out.getvalue().splitlines()
    assert len(lines) == 2  # one per epoch; none for the sanity check
    for epoch, line in enumerate(lines):
        mean = sum(module.losses[epoch]) / len(module.losses[epoch])  # 3 batches per epoch
        m = re.fullmatch(r"\[equipose\] epoch (\d)/2  step (\d+)  train loss ([\d.]+)  val median ([\d.]+)°  "
                         r"([\d.]+) s \(total ([\d.]+) min, about ([\d.]+) min left\)", line)
        assert m, line
        assert int(m[1]) == epoch + 1 and int(m[2]) == 3 * (epoch + 1)
        assert m[3] == f"{mean:.4f}" and float(m[4]) == 10.0 * (epoch + 1)
        # the time left: the mean epoch so far times the epochs to go (none after the last)
        assert float(m[7]) == pytest.approx(float(m[6]) / (epoch + 1) * (1 - epoch), abs=0.051)
    assert module.losses[0] != module.losses[1]  # the weights moved: the two means are of their own epochs


def test_the_time_left_is_the_mean_epoch_times_the_epochs_to_go(monkeypatch):
    # a clock that moves 90 s at every reading: the epochs take minutes, and the estimate is not 0
    clock = itertools.count(0.0, 90.0)
    monkeypatch.setattr("equipose.platform.callbacks.time.perf_counter", lambda: next(clock))
    out = io.StringIO()
    _fit(EpochProgressLine(stream=out), epochs=4)
    lines = out.getvalue().splitlines()
    assert len(lines) == 4
    for epoch, line in enumerate(lines):
        m = re.search(r"\(total ([\d.]+) min, about ([\d.]+) min left\)$", line)
        total, left = float(m[1]), float(m[2])
        assert total > 0 and left == pytest.approx(total / (epoch + 1) * (3 - epoch), abs=0.051)
    assert lines[-1].endswith("about 0.0 min left)")


def test_on_a_terminal_it_stays_quiet_unless_asked():
    quiet = _Terminal()
    _fit(EpochProgressLine(stream=quiet), epochs=1)
    assert quiet.getvalue() == ""  # the progress bar shows it there
    loud = _Terminal()
    _fit(EpochProgressLine(stream=loud, always=True), epochs=1)
    assert loud.getvalue().startswith("[equipose] epoch 1/1  step 3  train loss ")


def test_the_default_callbacks_print_it():
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    import os

    cfg = OmegaConf.load(os.path.join(os.path.dirname(__file__), "..", "..", "conf", "callbacks", "default.yaml"))
    cb = instantiate(cfg.epoch_line)
    assert isinstance(cb, EpochProgressLine) and cb.always is False
