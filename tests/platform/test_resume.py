"""Resume is exact mid-epoch and at an epoch boundary: a run stopped after step 2 of 4 (or after
its first epoch) and resumed with ``ckpt_path=last`` ends with the weights and the last
validation of an uninterrupted run, and ``last.ckpt`` holds the end of fit."""

import warnings

import lightning as L
import pytest
import torch
from omegaconf import open_dict

from equipose.platform.datamodules import EpochSeededSampler
from equipose.platform.outputs import FinishedRunError
from equipose.platform.training import train

from .conftest import TINY, compose_cfg

# 4 steps of batch 4 in a 9-batch epoch (36 training images), validation every 2 steps: the
# checkpoint of step 2 lies mid-epoch
STEPS = [o for o in TINY if not o.startswith("trainer.fast_dev_run")] + [
    "trainer.max_steps=4", "trainer.val_check_interval=2", "trainer.limit_val_batches=1", "trainer.limit_test_batches=1",
    "trainer.num_sanity_val_steps=0", "batch_size=4", "optimizer=adamw", "scheduler=none", "callbacks.plots=null"]


class Stopped(RuntimeError):
    pass


class StopAtStep(L.Callback):
    """Stands for a kill: raises before the training step after ``step`` (the checkpoint of step
    ``step`` written), so that nothing after it reaches the run folder."""

    def __init__(self, step: int):
        self.step = step

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
        if trainer.global_step == self.step:
            raise Stopped(f"stopped at step {self.step}")


def _weights(path):
    return torch.load(path, map_location="cpu", weights_only=True)


def _cfg(out, tiny_data, *extra, stop=None):
    cfg = compose_cfg("train", [*STEPS, *extra], out, tiny_data)
    if stop is not None:
        with open_dict(cfg):
            cfg.callbacks.stop = {"_target_": f"{__name__}.StopAtStep", "step": stop}
    return cfg


def test_the_sampler_resumes_its_permutation_mid_epoch():
    full = list(EpochSeededSampler(20, seed=3, epoch=1))
    resumed = EpochSeededSampler(20, seed=3, epoch=1, start=8)
    assert list(resumed) == full[8:]  # the rest of the interrupted epoch
    assert list(resumed) == full  # then whole permutations again
    resumed.set_epoch(2)
    assert list(resumed) == list(EpochSeededSampler(20, seed=3, epoch=2))
    other = EpochSeededSampler(20, seed=3, epoch=1, start=8)
    other.set_epoch(2)  # a start recorded for another epoch is not applied
    assert list(other) == list(EpochSeededSampler(20, seed=3, epoch=2))


def test_a_run_stopped_mid_epoch_resumes_to_the_weights_of_an_uninterrupted_one(tiny_data, tmp_path):
    full, cut = tmp_path / "full", tmp_path / "cut"
    full.mkdir(), cut.mkdir()
    train(_cfg(full, tiny_data))
    end = _weights(full / "checkpoints" / "last.ckpt")
    assert end["global_step"] == 4  # last.ckpt holds the end of fit, not the step-2 validation's checkpoint

    with pytest.raises(Stopped):
        train(_cfg(cut, tiny_data, stop=2))
    stopped = _weights(cut / "checkpoints" / "last.ckpt")
    assert stopped["global_step"] == 2 and stopped["ModelNet10DataModule"]["train_position"] == {"epoch": 0, "start": 8}
    # a run of other settings does not continue it automatically (nor replace its record)
    record = (cut / "metrics.json").read_text()
    with pytest.raises(FinishedRunError, match=r"holds an unfinished run of other settings \(module.optimizer.lr: 0.001 there, 0.5 now; optimizer.lr: 0.001 there, 0.5 now\)"):
        train(_cfg(cut, tiny_data, "optimizer.lr=0.5", stop=2))
    assert (cut / "metrics.json").read_text() == record and _weights(cut / "checkpoints" / "last.ckpt")["global_step"] == 2
    result = train(_cfg(cut, tiny_data, "ckpt_path=last"))
    resumed = _weights(cut / "checkpoints" / "last.ckpt")
    assert resumed["global_step"] == 4
    assert resumed["state_dict"].keys() == end["state_dict"].keys()
    for key, value in end["state_dict"].items():
        assert torch.equal(resumed["state_dict"][key], value), key  # the same final weights, to the last bit
    import json

    assert result["val"] == json.load(open(full / "metrics.json"))["val"]  # the same step-4 validation


def test_last_ckpt_follows_every_validation_not_only_a_new_best(tiny_data, tmp_path):
    """Lightning >= 2.6 writes ``save_last`` only beside a new best; a killed run would resume
    from its best validation and redo the steps after it. Monitoring ``epoch`` (constant within
    the one epoch) makes step 2 the best and step 4 no better: last.ckpt must still hold step 4."""
    out = tmp_path / "run"
    out.mkdir()
    with pytest.raises(Stopped):
        train(_cfg(out, tiny_data, "trainer.max_steps=8", "callbacks.checkpoint.monitor=epoch", stop=4))
    checkpoints = sorted(p.name for p in (out / "checkpoints").iterdir())
    assert checkpoints == ["epoch000.ckpt", "last.ckpt"]
    assert _weights(out / "checkpoints" / "epoch000.ckpt")["global_step"] == 2  # the best: the first validation
    last = _weights(out / "checkpoints" / "last.ckpt")
    assert last["global_step"] == 4
    assert last["ModelNet10DataModule"]["train_position"] == {"epoch": 0, "start": 16}


@pytest.mark.parametrize("workers", [0, 1])  # a new iterator per epoch; one persistent worker (the tier's)
def test_a_run_stopped_at_an_epoch_boundary_resumes_to_the_weights_of_an_uninterrupted_one(workers, tiny_data, tmp_path,
                                                                                          capsys):
    """The checkpoint of an epoch's last validation, resumed under a per-epoch schedule: Lightning
    opens that finished epoch's iterator again (a draw of the global generator), which moved every
    random grid subset of the mapper after it until the states were restored at the next epoch's
    start (``equipose.platform.resume.ExactResume``)."""
    epochs = ["trainer.max_steps=-1", "trainer.val_check_interval=1.0", "trainer.max_epochs=2",
              "trainer.limit_train_batches=3", "scheduler=cosine", f"dataset.datamodule.num_workers={workers}"]
    full, cut = tmp_path / "full", tmp_path / "cut"
    full.mkdir(), cut.mkdir()
    train(_cfg(full, tiny_data, *epochs))
    end = _weights(full / "checkpoints" / "last.ckpt")
    with pytest.raises(Stopped):
        train(_cfg(cut, tiny_data, *epochs, stop=3))
    stopped = _weights(cut / "checkpoints" / "last.ckpt")
    assert stopped["global_step"] == 3 and stopped["ModelNet10DataModule"]["train_position"] == {"epoch": 1, "start": 0}
    # last.ckpt carries the best checkpoint's record of the validation it follows: a restart knows
    # that validation's score (it was one validation behind while the best was chosen at the epoch's end)
    best = next(v for k, v in stopped["callbacks"].items() if "val/median_deg" in k)
    assert best["best_model_path"].endswith("epoch000.ckpt") and best["current_score"] is not None
    capsys.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = train(_cfg(cut, tiny_data, *epochs, "ckpt_path=last"))
    # the finished epoch Lightning reopens (and ends at once) prints no progress line, and the
    # best checkpoint does not look for a validation score at its end
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("[equipose] epoch ")]
    assert [line.split("  ")[0] for line in lines] == ["[equipose] epoch 2/2"]
    assert not [w for w in caught if "could not find the monitored key" in str(w.message)]
    import json

    record = json.load(open(cut / "metrics.json"))
    assert [(r["global_step"], r["epoch"]) for r in record["resumed"]] == [(3, 0)]  # the record says where it restarted
    assert "resumed" not in json.load(open(full / "metrics.json"))
    resumed = _weights(cut / "checkpoints" / "last.ckpt")
    assert resumed["global_step"] == end["global_step"] == 6
    assert resumed["lr_schedulers"] == end["lr_schedulers"]
    for key, value in end["state_dict"].items():
        assert torch.equal(resumed["state_dict"][key], value), key  # the same final weights, to the last bit
    assert result["val"] == json.load(open(full / "metrics.json"))["val"]
