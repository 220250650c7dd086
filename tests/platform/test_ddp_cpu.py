"""trainer=ddp on the CPU: SyncBatchNorm (CUDA modules only) is off unless the processes use CUDA."""

import json
import os
import subprocess
import sys

import pytest
import torch

from .conftest import TINY, compose_cfg

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_ddp_turns_sync_batchnorm_on_only_with_cuda_devices(tmp_path):
    cfg = compose_cfg("train", ["trainer=ddp"], tmp_path, tmp_path)  # accelerator=auto: CUDA where there is one
    assert cfg.trainer.sync_batchnorm is torch.cuda.is_available()
    assert compose_cfg("train", ["trainer=ddp", "trainer.accelerator=cpu"], tmp_path, tmp_path).trainer.sync_batchnorm is False
    assert compose_cfg("train", ["trainer=ddp", "trainer.accelerator=gpu"], tmp_path, tmp_path).trainer.sync_batchnorm is True
    assert compose_cfg("train", ["trainer=ddp", "trainer.sync_batchnorm=false", "trainer.accelerator=gpu"], tmp_path,
                       tmp_path).trainer.sync_batchnorm is False  # the command line still decides


@pytest.mark.slow  # two processes training on the CPU: ≈ 1–2 min
def test_ddp_trains_on_the_cpu(tiny_data, tmp_path):
    out = tmp_path / "ddp"
    cmd = [sys.executable, "train.py", *TINY, f"paths.data_dir={tiny_data}", f"hydra.run.dir={out}", "trainer=ddp",
           "trainer.accelerator=cpu", "trainer.devices=2"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.load(open(out / "metrics.json"))["test"]["count"] == 20  # every test image once, across both processes
