"""Offline dashboards that hold the whole run: each job of a sweep its own wandb run (the runs
read back from their files), with the whole resolved configuration, the sweep as group, tags for
experiment, dataset and method, and a job type per entry point."""

import json
import os
import subprocess
import sys

import pytest

from .conftest import TINY
from .wandb_records import offline_runs, read_offline_run

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


@pytest.mark.parametrize("launcher", ["basic", "joblib"])
def test_each_job_of_a_sweep_has_its_own_wandb_run_holding_its_config_and_metrics(tiny_data, tmp_path, launcher):
    sweep = tmp_path / "sweep"
    tiny = [o for o in TINY if not o.startswith(("logger=", "trainer.fast_dev_run"))]
    extra = ["hydra/launcher=joblib", "hydra.launcher.n_jobs=1"] if launcher == "joblib" else []
    cmd = [sys.executable, "train.py", "-m", "logger=wandb", "seed=0,1", *tiny, "trainer.max_steps=2",
           "trainer.limit_val_batches=1", f"paths.data_dir={tiny_data}", f"hydra.sweep.dir={sweep}", *extra]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "OMP_NUM_THREADS": "1", "WANDB_SILENT": "true"})
    assert done.returncode == 0, done.stderr[-3000:]
    runs = {}
    for job, seed in (("0", 0), ("1", 1)):
        files = offline_runs(sweep / job)
        assert len(files) == 1, f"job {job}: {files}"
        run = read_offline_run(files[0])
        record = json.load(open(sweep / job / "metrics.json"))
        config = run["config"]
        assert config["seed"] == seed and config["batch_size"] == 8
        assert config["optimizer"]["lr"] == record["config"]["optimizer"]["lr"]
        assert config["experiment"] is None  # no experiment= on this command line; its tag says so
        assert config["data_fingerprint"] == record["data_fingerprint"] and config["stand_in"] is False
        assert config["model"] == record["config"]["model"]  # the whole resolved configuration
        assert run["group"] == "sweep" and run["job_type"] == "train"
        assert {"experiment:none", "dataset:modelnet10_synth", "method:ours"} <= set(run["tags"])
        assert run["history"]["test/median_deg"] == pytest.approx(record["test"]["median_deg"])
        runs[job] = run
    # each job's metrics in its own run only
    assert runs["0"]["history"]["test/median_deg"] != runs["1"]["history"]["test/median_deg"]
