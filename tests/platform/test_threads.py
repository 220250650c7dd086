"""Threads of a job (equipose.platform.threads) and the parallel launcher that divides the cores."""

import json

import pytest
import torch

from equipose.platform.threads import apply_threads, job_threads


def test_threads_null_is_torchs_default_alone_and_the_cores_divided_among_parallel_jobs():
    assert job_threads(None, cores=8, parallel_jobs=1) is None
    assert job_threads(None, cores=8, parallel_jobs=2) == 4
    assert job_threads(None, cores=2, parallel_jobs=2) == 1
    assert job_threads(None, cores=2, parallel_jobs=4) == 1  # never 0
    assert job_threads(3, cores=8, parallel_jobs=2) == 3     # a number is taken as given


def test_threads_below_one_is_refused_naming_the_key():
    with pytest.raises(ValueError, match=r"threads=0.*threads=null"):
        job_threads(0)


def test_apply_threads_sets_torchs_intra_op_threads():
    before = torch.get_num_threads()
    try:
        assert apply_threads({"threads": 1}) == 1 and torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


@pytest.mark.slow  # ~70 s: two loky workers each import torch, Lightning and e3nn
def test_a_sweep_under_the_parallel_launcher_runs_its_jobs_with_the_cores_divided(tiny_data, tmp_path):
    """Two jobs through train.py -m hydra/launcher=parallel (Hydra's joblib launcher): each one
    trains with DataLoader workers (loky's own start method would refuse them) and records the
    torch threads it ran with: the usable cores ÷ 2."""
    import os
    import subprocess
    import sys

    from equipose.platform.threads import usable_cores

    from .conftest import TINY

    sweep = tmp_path / "sweep"
    overrides = [o for o in TINY if o != "dataset.datamodule.num_workers=0"] + ["dataset.datamodule.num_workers=1"]
    cmd = [sys.executable, "train.py", "-m", "seed=0,1", "hydra/launcher=parallel", *overrides,
           f"paths.data_dir={tiny_data}", f"hydra.sweep.dir={sweep}"]
    env = {k: v for k, v in os.environ.items() if k not in ("EQUIPOSE_SWEEP_ID", "OMP_NUM_THREADS")}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    for job in ("0", "1"):
        assert not (sweep / job / "failed.json").exists(), (sweep / job / "failed.json").read_text()
        record = json.load(open(sweep / job / "metrics.json"))
        assert record["seed"] == int(job)
        assert record["environment"]["torch_threads"] == max(1, usable_cores() // 2)
