"""Scale-out: 2-process DDP on the CPU (gloo) gives the metrics of one process; SLURM config composes."""

import json
import os
import subprocess
import sys

import pytest

from .conftest import TINY, compose_cfg

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_slurm_launcher_config_composes(tmp_path):
    cfg = compose_cfg("train", ["hydra/launcher=slurm"], tmp_path, tmp_path)
    assert cfg.hydra.launcher._target_.endswith("SlurmLauncher") and cfg.hydra.launcher.timeout_min == 1440


@pytest.mark.slow
def test_two_process_ddp_evaluation_equals_one_process(tiny_data, tmp_path):
    train_dir = tmp_path / "train"
    subprocess.run([sys.executable, "train.py", *TINY, f"paths.data_dir={tiny_data}", f"hydra.run.dir={train_dir}"],
                   cwd=ROOT, check=True, capture_output=True, timeout=600)
    ckpt = train_dir / "checkpoints" / "last.ckpt"
    common = [sys.executable, "eval.py", f"ckpt_path={ckpt}", "image_size=32", "readout.level=2", "batch_size=4",
              "dataset.datamodule.num_workers=0", f"paths.data_dir={tiny_data}",
              *[o for o in TINY if o.startswith("dataset.datamodule.render.")]]
    one, two = tmp_path / "one", tmp_path / "two"
    subprocess.run([*common, f"hydra.run.dir={one}"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    proc = subprocess.run([*common, f"hydra.run.dir={two}", "trainer=ddp", "trainer.accelerator=cpu", "trainer.devices=2",
                           "trainer.sync_batchnorm=false"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    a, b = json.load(open(one / "metrics.json"))["test"], json.load(open(two / "metrics.json"))["test"]
    assert a["count"] == b["count"] == 20  # every test image once, across both processes
    for key, value in a.items():
        assert b[key] == pytest.approx(value, abs=1e-4), key
    # the child rank wrote into the same run folder, not a second timestamped one
    assert not any(p.name != "two" for p in tmp_path.iterdir() if p.name not in ("train", "one", "two"))
