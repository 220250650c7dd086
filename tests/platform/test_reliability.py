"""Determinism, resume after SIGKILL, and the non-finite loss guard."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from equipose.platform.module import NonFiniteLossError, PoseModule
from equipose.platform.training import train

from .conftest import TINY, compose_cfg

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
# three short epochs with checkpoints: no fast_dev_run (which disables them)
EPOCHS = [o for o in TINY if not o.startswith("trainer.fast_dev_run")] + [
    "trainer.max_epochs=3", "trainer.limit_train_batches=3", "trainer.limit_val_batches=1", "trainer.limit_test_batches=2",
    "optimizer=adamw", "scheduler=none", "callbacks.plots=null"]


def _test_metrics(path):
    return json.load(open(path))["test"]


def test_same_seed_same_metrics(tiny_data, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    train(compose_cfg("train", EPOCHS, a, tiny_data))
    train(compose_cfg("train", EPOCHS, b, tiny_data))
    assert _test_metrics(a / "metrics.json") == _test_metrics(b / "metrics.json")


@pytest.mark.slow  # the default suite resumes a killed sweep job (tests/platform/test_sweeps.py)
def test_resume_after_sigkill_matches_an_uninterrupted_run(tiny_data, tmp_path):
    # batch 2: enough steps per epoch for the kill to land mid-run
    slow = [o.replace("trainer.limit_train_batches=3", "trainer.limit_train_batches=15") for o in EPOCHS]
    base = [sys.executable, "train.py", *slow, "batch_size=2", "trainer.max_epochs=4", f"paths.data_dir={tiny_data}"]
    full = tmp_path / "full"
    subprocess.run([*base, f"hydra.run.dir={full}"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    killed = tmp_path / "killed"
    proc = subprocess.Popen([*base, f"hydra.run.dir={killed}"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    progress = killed / "metrics.json"  # rewritten at every validation end
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        try:
            if json.load(open(progress)).get("epoch", -1) >= 1:
                break
        except (OSError, ValueError):
            pass
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (killed / "metrics.json").is_file() or "test" not in json.load(open(killed / "metrics.json"))
    subprocess.run([*base, f"hydra.run.dir={killed}", "ckpt_path=last"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    assert _test_metrics(killed / "metrics.json") == _test_metrics(full / "metrics.json")


def test_non_finite_loss_stops_with_the_step_batch_and_terms(tiny_data, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    cfg = compose_cfg("train", TINY, tmp_path, tiny_data)
    original = PoseModule.forward

    def poisoned(self, images, cls=None):
        return original(self, images, cls) * float("nan")

    PoseModule.forward = poisoned
    try:
        with pytest.raises(NonFiniteLossError, match=r"global step 0 .*batch 0\).*dataset items \[.*\].*terms") as raised:
            train(cfg)
        # the way out it names: the reduction and the learning rate, and gradient clipping
        assert "loss.reduction=batch_mean" in str(raised.value) and "trainer.gradient_clip_val" in str(raised.value)
        # what train.py prints of it: one message, no traceback, exit status 1
        from equipose.platform.cli import one_message_errors

        def job(_):
            raise raised.value

        with pytest.raises(SystemExit) as exited:
            one_message_errors(job)(cfg)
        assert exited.value.code == 1
        err = capsys.readouterr().err
        assert "Traceback" not in err and err.startswith("[equipose] error: non-finite loss nan at global step 0")
    finally:
        PoseModule.forward = original


def _as_multirun_job(out_dir):
    from hydra.conf import HydraConf
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode
    from omegaconf import OmegaConf

    cfg = OmegaConf.create({"hydra": OmegaConf.structured(HydraConf)})
    cfg.hydra.mode, cfg.hydra.runtime.output_dir, cfg.hydra.job.num = RunMode.MULTIRUN, str(out_dir), 0
    HydraConfig.instance().set_config(cfg)


def test_a_job_that_finishes_after_a_failed_attempt_keeps_that_report_as_the_earlier_one(tmp_path):
    from equipose.platform.guard import guard_job as _guard

    from omegaconf import OmegaConf

    _as_multirun_job(tmp_path)
    cfg = OmegaConf.create({"seed": 0, "task": "train", "name": "x"})

    def fails(cfg):
        raise RuntimeError("DataLoader worker killed")

    def fails_otherwise(cfg):
        raise RuntimeError("out of memory")

    try:
        assert _guard(fails_otherwise)(cfg) is None
        assert _guard(fails)(cfg) is None  # a second failure: its own report, the first one kept beside it
        assert "worker killed" in json.loads((tmp_path / "failed.json").read_text())["error"]
        assert "out of memory" in json.loads((tmp_path / "failed.earlier.json").read_text())["error"]
        assert _guard(lambda cfg: {"test": 1.0})(cfg) == {"test": 1.0}
    finally:
        from hydra.core.hydra_config import HydraConfig

        HydraConfig.instance().cfg = None
    assert not (tmp_path / "failed.json").exists()
    assert "worker killed" in json.loads((tmp_path / "failed.earlier.json").read_text())["error"]

