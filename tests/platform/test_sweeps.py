"""Sweeps resume themselves: the same command writes into the same folder, skips finished jobs
and resumes an unfinished one from its own last.ckpt."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from .conftest import TINY

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
JOBS = [o for o in TINY if not o.startswith("trainer.fast_dev_run")] + [
    "trainer.max_epochs=3", "trainer.limit_train_batches=5", "trainer.limit_val_batches=1", "trainer.limit_test_batches=2",
    "batch_size=2", "optimizer=adamw", "scheduler=none", "callbacks.plots=null", "seed=0,1"]


def _command(data, log_dir):
    return [sys.executable, "train.py", "-m", *JOBS, f"paths.data_dir={data}", f"paths.log_dir={log_dir}"]


def _env():
    env = dict(os.environ)
    env.pop("EQUIPOSE_SWEEP_ID", None)
    return env


def _test_metrics(sweep, job):
    return json.load(open(sweep / str(job) / "metrics.json"))["test"]


@pytest.mark.slow  # three training sweeps in subprocesses: minutes
def test_killed_sweep_reruns_skip_the_finished_job_and_resume_the_other(tiny_data, tmp_path):
    full = tmp_path / "full"
    subprocess.run(_command(tiny_data, full), cwd=ROOT, check=True, capture_output=True, timeout=600, env=_env())
    (full_sweep,) = (full / "train" / "multirun").iterdir()

    killed = tmp_path / "killed"
    proc = subprocess.Popen(_command(tiny_data, killed), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, env=_env())
    deadline = time.time() + 300
    sweep = killed / "train" / "multirun" / full_sweep.name  # the same command: the same folder
    while time.time() < deadline and proc.poll() is None:
        try:
            if (sweep / "1" / "checkpoints" / "last.ckpt").is_file() and json.load(open(sweep / "1" / "metrics.json"))["epoch"] >= 1:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before its second job could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert "test" in json.load(open(sweep / "0" / "metrics.json"))
    assert "test" not in json.load(open(sweep / "1" / "metrics.json"))

    again = subprocess.run(_command(tiny_data, killed), cwd=ROOT, check=True, capture_output=True, text=True, timeout=600, env=_env())
    out = again.stdout + again.stderr
    assert f"{sweep / '0' / 'metrics.json'} exists: skipping" in out
    assert f"resuming from {sweep / '1' / 'checkpoints' / 'last.ckpt'}" in out
    assert sorted(p.name for p in (killed / "train" / "multirun").iterdir()) == [full_sweep.name]
    for job in (0, 1):
        assert _test_metrics(sweep, job) == _test_metrics(full_sweep, job)


@pytest.mark.slow  # a training sweep in a subprocess, then the refusal
def test_a_sweep_of_other_settings_is_refused_in_a_used_folder(tiny_data, tmp_path):
    folder = tmp_path / "sweep"
    base = [sys.executable, "train.py", "-m", *TINY, f"paths.data_dir={tiny_data}", f"paths.log_dir={tmp_path}",
            f"hydra.sweep.dir={folder}"]
    subprocess.run([*base, "seed=0"], cwd=ROOT, check=True, capture_output=True, timeout=300, env=_env())
    record = (folder / "multirun.yaml").read_text()
    metrics = (folder / "0" / "metrics.json").read_text()
    other = subprocess.run([*base, "seed=1", "loss=l1"], cwd=ROOT, capture_output=True, text=True, timeout=300, env=_env())
    assert other.returncode == 1
    lines = [line for line in other.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("[equipose] error: "), other.stderr[-2000:]  # one line, no traceback
    assert "holds a sweep of other settings" in lines[0] and "loss=l1" in lines[0] and "seed=0" in lines[0]
    assert (folder / "multirun.yaml").read_text() == record and (folder / "0" / "metrics.json").read_text() == metrics
    # (the same sweep again skips its finished jobs: test_killed_sweep_reruns_...)


@pytest.mark.slow  # a 2-job training sweep in a subprocess
def test_a_sweep_with_the_default_paths_runs_in_the_working_directory(tiny_data, tmp_path):
    # paths.root_dir is ${hydra:runtime.cwd}: the sweep folder's name resolves it before any job
    # (no paths.log_dir given, as a user types it); the run lands under <cwd>/runs
    cmd = [sys.executable, os.path.abspath(os.path.join(ROOT, "train.py")), "-m", *TINY, f"paths.data_dir={tiny_data}",
           "experiment=demo", "model/backbone=resnet18", "model.backbone_stages=2", "dataset.datamodule.normalize=none",
           "seed=0,1"]
    env = {**_env(), "PYTHONPATH": os.path.abspath(ROOT)}
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    folders = sorted((tmp_path / "runs" / "train" / "multirun").iterdir())
    assert [f.name[: len("demo-cli-")] for f in folders] == ["demo-cli-"]
    assert sorted(p.name for p in folders[0].iterdir() if p.is_dir()) == ["0", "1"]
    assert all("test" in json.load(open(folders[0] / j / "metrics.json")) for j in ("0", "1"))


@pytest.mark.slow  # a 2-job training sweep and two evaluation sweeps: ≈ 2 min
def test_an_evaluation_sweep_runs_and_each_checkpoint_has_its_own_folder(tiny_data, tmp_path):
    # train.py writes two checkpoints (two seeds); eval.py -m evaluates each under two readouts
    train = subprocess.run(_command(tiny_data, tmp_path / "t"), cwd=ROOT, capture_output=True, text=True, timeout=600, env=_env())
    assert train.returncode == 0, train.stderr[-2000:]
    (sweep,) = (tmp_path / "t" / "train" / "multirun").iterdir()
    folders = []
    for job in ("0", "1"):
        ckpt = sweep / job / "checkpoints" / "last.ckpt"
        cmd = [sys.executable, "eval.py", "-m", f"ckpt_path={ckpt}", "readout.method=flat,hierarchical", "readout.level=2",
               "image_size=32", "dataset.datamodule.num_workers=0", "trainer.limit_test_batches=1",
               f"paths.data_dir={tiny_data}", f"paths.log_dir={tmp_path / 'e'}"]
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600, env=_env())
        assert done.returncode == 0, done.stderr[-2000:]
        folders = sorted((tmp_path / "e" / "eval" / "multirun").iterdir())
        assert len(folders) == int(job) + 1 and all(f.name.startswith("default-cli-") for f in folders)
    evaluated = set()
    for folder in folders:  # each folder: both readouts of one checkpoint
        ckpts = {json.load(open(folder / n / "metrics.json"))["ckpt_path"] for n in ("0", "1")}
        assert len(ckpts) == 1 and all("median_deg" in json.load(open(folder / n / "metrics.json"))["test"] for n in ("0", "1"))
        evaluated |= ckpts
    assert evaluated == {str(sweep / j / "checkpoints" / "last.ckpt") for j in ("0", "1")}


@pytest.mark.slow  # a reproduce run of training jobs
def test_reproduce_goes_on_past_a_failing_job_and_reports_it(tiny_data, tmp_path, monkeypatch):
    # python -m equipose.reproduce runs a table's sweep, then its report: a job that fails is
    # reported in its folder (failed.json), the sweep's other jobs run, and the report follows
    import equipose.reproduce as reproduce

    sweep = tmp_path / "sweep"
    jobs = ["train.py", "-m", *TINY, f"paths.data_dir={tiny_data}", f"hydra.sweep.dir={sweep}",
            "model/head=rot6d", "loss=cosine,mse"]  # the rot6d head takes mse, not cosine: job 0 fails
    monkeypatch.setattr(reproduce, "commands", lambda table, *args, **kwargs: [jobs, ["-m", "equipose.report", str(sweep)]])
    assert reproduce.main(["methods"]) == 0
    failed = json.load(open(sweep / "0" / "failed.json"))
    assert "cosine" in failed["error"] and "loss=cosine" in failed["overrides"]
    assert "test" in json.load(open(sweep / "1" / "metrics.json")) and not (sweep / "1" / "failed.json").exists()
    assert "1 failed" in (sweep / "report.md").read_text()


def test_how_a_job_runs_does_not_make_another_sweep():
    """The sweep guard compares what a sweep computes: the same sweep run again with
    ``reuse_runs=true``, other threads or another log folder is the same sweep (its folder is
    not refused); another loss is not."""
    from omegaconf import OmegaConf

    from hydra_plugins.equipose_sweeper.guarded_sweeper import _signature

    def sig(*overrides):
        return _signature(OmegaConf.create({"task": "train", "hydra": {"overrides": {"task": list(overrides)},
                                                                        "sweeper": {"params": {"seed": "0,1"}}}}))

    first = sig("experiment=cpu_tier", "sweep=weights")
    assert sig("experiment=cpu_tier", "sweep=weights", "reuse_runs=true", "threads=1", "paths.log_dir=/x") == first
    assert sig("experiment=cpu_tier", "sweep=weights", "loss=l1") != first
