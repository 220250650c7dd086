"""What a run leaves in checkpoints/: nothing for debug=fdr (as Lightning's fast_dev_run), one file
for the last and the best checkpoint where they are the same step, and no old best checkpoint
under the standard name after a run that replaces another."""

import json
import os

import torch
from hydra.core.hydra_config import HydraConfig

from equipose.platform.training import train

from .conftest import TINY, compose_cfg

ONE_EPOCH = [*[o for o in TINY if not o.startswith("trainer.fast_dev_run")], "trainer.max_epochs=1",
             "trainer.limit_train_batches=2", "trainer.limit_val_batches=1", "trainer.limit_test_batches=1"]


def test_debug_fdr_writes_no_checkpoint_and_what_its_file_says(tiny_data, tmp_path):
    tiny = [o for o in TINY if not o.startswith(("trainer.fast_dev_run", "callbacks."))]
    train(compose_cfg("train", [*tiny, "debug=fdr"], tmp_path, tiny_data))
    written = set(os.listdir(tmp_path)) - {".hydra", "train.log", ".lock"}  # Hydra's files and the folder's lock
    assert written <= {"metrics.json", "predictions.csv", "degree_fit.png", "error_histograms.png"}, written
    assert "metrics.json" in written and not (tmp_path / "checkpoints").exists()
    lines = open(os.path.join(os.path.dirname(__file__), "..", "..", "conf", "debug", "fdr.yaml")).read().splitlines()
    comment = " ".join(line.lstrip("# ") for line in lines if line.startswith("#"))
    assert "no checkpoint" in comment and "no distribution plots" in comment


def test_the_last_and_the_best_checkpoint_of_one_step_are_one_file(tiny_data, tmp_path):
    train(compose_cfg("train", ONE_EPOCH, tmp_path, tiny_data))
    folder = tmp_path / "checkpoints"
    best = [f for f in os.listdir(folder) if f.startswith("epoch")]
    assert best == ["epoch000.ckpt"]  # one epoch: the best is the last step
    assert os.path.samefile(folder / "epoch000.ckpt", folder / "last.ckpt")
    assert os.stat(folder / "last.ckpt").st_nlink == 2


def test_a_run_that_replaces_another_sets_its_checkpoints_aside(tiny_data, tmp_path):
    train(compose_cfg("train", ONE_EPOCH, tmp_path, tiny_data))
    old = torch.load(tmp_path / "checkpoints" / "epoch000.ckpt", map_location="cpu", weights_only=True)["state_dict"]
    HydraConfig.instance().cfg = None
    train(compose_cfg("train", [*ONE_EPOCH, "seed=3", "skip_if_done=false"], tmp_path, tiny_data))
    assert sorted(os.listdir(tmp_path / "checkpoints")) == ["epoch000.ckpt", "last.ckpt"]  # no epoch000-v1.ckpt
    new = torch.load(tmp_path / "checkpoints" / "epoch000.ckpt", map_location="cpu", weights_only=True)["state_dict"]
    assert any(not torch.equal(new[k], old[k]) for k in old)  # the standard name holds the new run's weights
    aside = [d for d in os.listdir(tmp_path) if d.startswith("checkpoints.replaced-")]
    assert len(aside) == 1 and sorted(os.listdir(tmp_path / aside[0])) == ["epoch000.ckpt", "last.ckpt"]
    assert json.load(open(tmp_path / "metrics.json"))["seed"] == 3
