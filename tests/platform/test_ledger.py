"""The run ledger's one decision, case by case, on folders written as the platform writes them."""

import json
import os

import pytest
from omegaconf import OmegaConf

from equipose.platform.ledger import (LAST, METRICS, Decision, FolderConflictError, RunFolder, Settings, decide_training,
                                      is_finished, listed_differences)

CONFIG = {"task": "train", "seed": 0, "module": {"loss": {"name": "mse"}}}


def _cfg(log_dir, **kw):
    base = {"skip_if_done": True, "ckpt_path": None, "resume": True, "reuse_runs": False, "reuse_records": False,
            "paths": {"log_dir": str(log_dir), "records_dir": None}}
    return OmegaConf.create({**base, **kw})


def _run(folder, config=CONFIG, finished=True, checkpoint=False, predictions=False):
    """A run folder: its metrics.json (with test metrics when finished), last.ckpt, predictions."""
    os.makedirs(folder, exist_ok=True)
    record = {"config": config, "config_fingerprint": Settings(config).fingerprint, "val": {"median_deg": 9.0}}
    if finished:
        record["test"] = {"median_deg": 10.0}
    with open(os.path.join(folder, METRICS), "w") as f:
        json.dump(record, f)
    if checkpoint:
        os.makedirs(os.path.join(folder, "checkpoints"), exist_ok=True)
        open(os.path.join(folder, LAST), "wb").close()
    if predictions:
        open(os.path.join(folder, "predictions.csv"), "w").close()
    return RunFolder(str(folder))


def test_an_empty_folder_starts_afresh(tmp_path):
    d = decide_training(_cfg(tmp_path), RunFolder(str(tmp_path / "job")), Settings(CONFIG))
    assert d == Decision("fresh")


def test_a_finished_run_of_these_settings_is_skipped_with_its_results(tmp_path):
    folder = _run(tmp_path / "job")
    d = decide_training(_cfg(tmp_path), folder, Settings(CONFIG))
    assert d.action == "skip" and d.results == {"val": {"median_deg": 9.0}, "test": {"median_deg": 10.0}}


def test_a_finished_run_of_other_settings_is_refused_naming_the_key(tmp_path):
    folder = _run(tmp_path / "job")
    with pytest.raises(FolderConflictError, match=r"finished run with other settings \(seed: 0 there, 1 now\)"):
        decide_training(_cfg(tmp_path), folder, Settings({**CONFIG, "seed": 1}))
    # skip_if_done=false trains over it, from the start
    assert decide_training(_cfg(tmp_path, skip_if_done=False), folder, Settings({**CONFIG, "seed": 1})) == Decision("fresh")


def test_an_unfinished_run_resumes_with_its_settings_and_is_refused_with_others(tmp_path):
    folder = _run(tmp_path / "job", finished=False, checkpoint=True)
    d = decide_training(_cfg(tmp_path), folder, Settings(CONFIG))
    assert d == Decision("resume", checkpoint=folder.last_checkpoint)
    with pytest.raises(FolderConflictError, match=r"unfinished run of other settings \(seed: 0 there, 2 now\)"):
        decide_training(_cfg(tmp_path), folder, Settings({**CONFIG, "seed": 2}))
    # ckpt_path=last resumes it anyway; resume=false starts afresh there
    assert decide_training(_cfg(tmp_path, ckpt_path="last"), folder, Settings({**CONFIG, "seed": 2})).action == "resume"
    assert decide_training(_cfg(tmp_path, resume=False), folder, Settings({**CONFIG, "seed": 2})) == Decision("fresh")


def test_the_jobs_own_check_runs_after_the_folders_and_before_any_reuse(tmp_path):
    calls = []
    folder = _run(tmp_path / "job")
    decide_training(_cfg(tmp_path), folder, Settings(CONFIG), check=lambda: calls.append("checked"))
    assert calls == []  # a skip checks nothing more
    decide_training(_cfg(tmp_path), RunFolder(str(tmp_path / "other")), Settings(CONFIG), check=lambda: calls.append("checked"))
    assert calls == ["checked"]


def test_a_finished_run_elsewhere_is_reused_and_one_that_lost_its_files_is_not(tmp_path):
    logs = tmp_path / "runs"
    source = _run(logs / "train" / "multirun" / "sweep-a" / "0", checkpoint=True, predictions=True)
    job = RunFolder(str(logs / "train" / "multirun" / "sweep-b" / "0"))
    d = decide_training(_cfg(logs, reuse_runs=True), job, Settings(CONFIG))
    assert d.action == "reuse" and os.path.realpath(d.source) == os.path.realpath(source.path)
    assert decide_training(_cfg(logs), job, Settings(CONFIG)) == Decision("fresh")  # without reuse_runs
    os.remove(source.last_checkpoint)
    assert decide_training(_cfg(logs, reuse_runs=True), job, Settings(CONFIG)) == Decision("fresh")


def test_reuse_records_without_a_records_folder_names_the_key(tmp_path):
    with pytest.raises(ValueError, match=r"reuse_records=true needs paths.records_dir"):
        decide_training(_cfg(tmp_path, reuse_records=True), RunFolder(str(tmp_path / "job")), Settings(CONFIG))


def test_the_folder_reads_its_record_once_and_names_a_cut_one(tmp_path):
    folder = _run(tmp_path / "job", finished=False)
    assert not is_finished(folder.record) and folder.resumes == []
    with open(folder.metrics_path, "w") as f:
        f.write('{"test": {"median_deg": 1.0}, "con')
    assert folder.record["val"] == {"median_deg": 9.0}  # read once: the first reading stands
    with pytest.raises(ValueError, match=r"metrics\.json cannot be read"):
        RunFolder(folder.path).strict_record()


def test_differences_are_listed_in_one_wording():
    assert listed_differences({"seed": (0, 1), "lmax": (6, 4)}) == "seed: 0 there, 1 now; lmax: 6 there, 4 now"
    assert listed_differences({f"k{i}": (i, i + 1) for i in range(20)}, limit=2) == "k0: 0 there, 1 now; k1: 1 there, 2 now"


def test_a_decision_carries_its_settings_and_a_resume_its_earlier_restarts(tmp_path):
    folder = _run(tmp_path / "job", finished=False, checkpoint=True)
    record = json.loads(open(folder.metrics_path).read())
    record["resumed"] = [{"global_step": 7, "epoch": 0}]
    open(folder.metrics_path, "w").write(json.dumps(record))
    d = decide_training(_cfg(tmp_path), RunFolder(folder.path), Settings(CONFIG))
    assert d.action == "resume" and d.resumed == ({"global_step": 7, "epoch": 0},)
    assert d.settings.fingerprint == Settings(CONFIG).fingerprint
    assert decide_training(_cfg(tmp_path), RunFolder(str(tmp_path / "new")), Settings(CONFIG)).resumed == ()


def test_train_enters_the_ledger_three_times_before_fit(tiny_data, tmp_path, monkeypatch):
    """train(cfg) → fit: the folder, its lock, the decision. Every use training.py makes of the
    ledger (its names, the folder's attributes) is counted until Lightning's fit starts."""
    import sys

    import lightning as L

    from equipose.platform import ledger, training

    from .conftest import TINY, compose_cfg

    calls, fitting = [], []

    def from_training() -> bool:
        return sys._getframe(2).f_code.co_filename == training.__file__ and not fitting

    class Folder(ledger.RunFolder):
        def __getattribute__(self, name):
            if from_training():
                calls.append(f"folder.{name}")
            return super().__getattribute__(name)

    def folder(*args, **kw):
        calls.append("RunFolder")
        return Folder(*args, **kw)

    def decide(*args, **kw):
        calls.append("decide_training")
        return ledger.decide_training(*args, **kw)

    monkeypatch.setattr(training, "RunFolder", folder)
    monkeypatch.setattr(training, "decide_training", decide)
    fit = L.Trainer.fit
    monkeypatch.setattr(L.Trainer, "fit", lambda self, *a, **kw: (fitting.append(1), fit(self, *a, **kw))[1])
    training.train(compose_cfg("train", TINY, tmp_path, tiny_data))
    assert fitting and calls == ["RunFolder", "folder.lock", "decide_training"]
