"""The cluster path run: a two-job sweep through submitit's local executor (hydra/launcher=local,
the launcher plugin of hydra/launcher=slurm) trains, records and reports as the basic launcher
does — each job in a submitit process of its own, its log under <sweep>/.submitit/."""

import csv
import json
import os
import statistics
import subprocess
import sys

import pytest

from .conftest import TINY

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_a_sweep_through_submitits_local_executor_trains_records_and_reports(tiny_data, tmp_path):
    sweep = tmp_path / "sweep"
    tiny = [o for o in TINY if not o.startswith("trainer.fast_dev_run")]
    cmd = [sys.executable, "train.py", "-m", "hydra/launcher=local", "seed=0,1", *tiny, "trainer.max_steps=2",
           "trainer.limit_val_batches=1", f"paths.data_dir={tiny_data}", f"hydra.sweep.dir={sweep}"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    records = [json.load(open(sweep / str(j) / "metrics.json")) for j in (0, 1)]
    assert [r["seed"] for r in records] == [0, 1] and all(r["test"]["count"] > 0 for r in records)
    assert len([d for d in os.listdir(sweep / ".submitit") if d.isdigit()]) == 2  # one submitit job each (by its id)
    report = subprocess.run([sys.executable, "-m", "equipose.report", str(sweep)], cwd=ROOT, capture_output=True, text=True,
                            timeout=300, env=env)
    assert report.returncode == 0, report.stderr[-2000:]
    row = next(csv.DictReader(open(sweep / "report.csv")))
    assert row["jobs_done"] == "2"
    assert float(row["median_mean"]) == pytest.approx(statistics.mean(r["test"]["median_deg"] for r in records), rel=1e-6)


def test_runs_readme_shows_the_folders_the_entry_points_write(tiny_data, tmp_path):
    """runs/README.md's layout lines are the folders train.py and eval.py name: composed with
    Hydra's run and sweep dirs, here resolved for a tiny run and sweep."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from omegaconf import OmegaConf

    from equipose.platform.schema import register_configs

    text = open(os.path.join(ROOT, "runs", "README.md")).read()
    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=os.path.abspath(os.path.join(ROOT, "conf")), version_base="1.3"):
        for task in ("train", "eval"):
            cfg = compose(task, overrides=["ckpt_path=x.ckpt"] if task == "eval" else [], return_hydra_config=True)
            hydra_node = OmegaConf.to_container(cfg.hydra, resolve=False)  # the folder patterns as configured
            run_dir = hydra_node["run"]["dir"].replace("${paths.log_dir}", "runs").replace("${task}", task)
            assert run_dir == "runs/%s/${name}/${now:%%Y-%%m-%%d_%%H-%%M-%%S}" % task
            assert f"runs/{task}/<name>/<YYYY-MM-DD_HH-MM-SS>/" in text
            sweep = hydra_node["sweep"]["dir"].replace("${paths.log_dir}", "runs").replace("${task}", task)
            assert sweep.startswith(f"runs/{task}/multirun/${{equipose.sweep_id:") and hydra_node["sweep"]["subdir"] == "${hydra.job.num}"
            first = sweep.split("${equipose.sweep_id:", 1)[1].split(",", 1)[0]
            # the first part of the name: the experiment for training, "default" (null) for an evaluation
            line = f"runs/{task}/multirun/<experiment>-<sweep>[-<hash>]/<n>/" if first != "null" else \
                f"runs/{task}/multirun/default-<sweep>-<hash>/<n>/"
            assert line in text
