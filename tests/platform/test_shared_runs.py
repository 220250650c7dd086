"""``reuse_runs=true``: a job whose settings a finished run under ``paths.log_dir`` trained is
that run, copied (metrics, predictions, checkpoints) with ``shared_from``; other settings train.
(Without it, the default, a job trains whatever ran elsewhere: every other training test.)"""

import json
import os
import shutil

import pytest


from equipose.platform.outputs import config_fingerprint
from equipose.platform.shared_runs import find_finished_run
from equipose.platform.training import train

from .conftest import compose_cfg
from .test_resume import STEPS

SHORT = [*STEPS, "trainer.max_steps=2"]


def _job(log, sweep, tiny_data, *extra):
    out = log / "train" / "multirun" / sweep / "0"
    out.mkdir(parents=True)
    return out, compose_cfg("train", [*SHORT, f"paths.log_dir={log}", *extra], out, tiny_data)


def test_a_job_of_finished_settings_is_that_run_copied_and_other_settings_train(tiny_data, tmp_path):
    log = tmp_path / "runs"
    first, cfg = _job(log, "tier-convergence", tiny_data)
    trained = train(cfg)
    (first / "train.log").write_text("[equipose] epoch 1/1: the source's own log\n")  # Hydra's job log (no Hydra here)
    shared, cfg = _job(log, "tier-seeds", tiny_data, "reuse_runs=true")
    result = train(cfg)
    record = json.load(open(shared / "metrics.json"))
    original = json.load(open(first / "metrics.json"))
    assert result["test"] == trained["test"] == record["test"] and record["shared_from"] == "train/multirun/tier-convergence/0"
    assert record["output_dir"] == str(shared) and record["config_fingerprint"] == original["config_fingerprint"]
    assert record["timing"] == original["timing"]  # the time it took is the original run's
    times = json.load(open(shared / "times.json"))
    assert times["start"] == os.path.getmtime(first / ".hydra" / "config.yaml") and times["end"] == os.path.getmtime(first / "metrics.json")
    assert os.path.samefile(shared / "checkpoints" / "last.ckpt", first / "checkpoints" / "last.ckpt")  # linked, not copied
    assert (shared / "predictions.csv").read_text() == (first / "predictions.csv").read_text()
    # figures a later run redraws in place are copies, never the source's files
    for name in ("error_histograms.png", "degree_fit.png"):
        assert (shared / name).read_bytes() == (first / name).read_bytes() and not os.path.samefile(shared / name, first / name)
    # no file of the copy is the source's but the checkpoints and predictions.csv (replaced, never rewritten)
    shared_files = [p.relative_to(shared) for p in shared.rglob("*") if p.is_file()]
    linked = {str(p) for p in shared_files if (first / p).is_file() and os.path.samefile(shared / p, first / p)}
    assert linked and all(p == "predictions.csv" or p.startswith("checkpoints/") for p in linked), linked
    assert (first / "train.log").read_text() in (shared / "train.log").read_text()  # the copy's log holds the source's
    (shared / "error_histograms.png").write_bytes(b"another run's figure")  # a later run in the copy's folder
    assert (first / "error_histograms.png").read_bytes() != b"another run's figure"
    (shared / "error_histograms.png").write_bytes((first / "error_histograms.png").read_bytes())
    assert (shared / ".hydra" / "config.yaml").is_file()
    assert train(cfg)["test"] == trained["test"]  # run again: a finished job of its folder, skipped
    (shared / "metrics.json").unlink()  # a copy stopped after its checkpoints: made again, not resumed from them
    assert train(cfg)["test"] == trained["test"] and "resumed" not in json.load(open(shared / "metrics.json"))
    assert json.load(open(shared / "metrics.json"))["shared_from"] == "train/multirun/tier-convergence/0"
    other, cfg = _job(log, "tier-seeds-1", tiny_data, "reuse_runs=true", "seed=1")
    train(cfg)
    assert "shared_from" not in json.load(open(other / "metrics.json"))  # another seed: trained


def _record(folder, fingerprint, resumed=None, mtime=1000.0, data_fingerprint=None):
    folder.mkdir(parents=True)
    (folder / "checkpoints").mkdir()
    (folder / "checkpoints" / "last.ckpt").write_bytes(b"weights")
    (folder / "predictions.csv").write_text("key\n")
    data = {"test": {"median_deg": 1.0}, "config": {"seed": 0}, "config_fingerprint": fingerprint}
    if data_fingerprint is not None:
        data["data_fingerprint"] = data_fingerprint
    if resumed:
        data["resumed"] = resumed
    (folder / "metrics.json").write_text(json.dumps(data))
    os.utime(folder / "metrics.json", (mtime, mtime))


def test_the_run_found_is_a_never_restarted_one_then_the_earliest_and_never_a_copy(tmp_path):
    (tmp_path / "elsewhere").mkdir()
    log = tmp_path / "runs"
    log.symlink_to(tmp_path / "elsewhere")  # a worktree's runs/ linked to another checkout's: paths stay under log_dir
    runs = log / "train" / "multirun"
    config = {"seed": 0}
    fp = config_fingerprint(config)
    assert find_finished_run(str(log), fp, config) is None
    _record(runs / "a" / "0", fp, resumed=[{"global_step": 3}], mtime=1000.0)
    assert find_finished_run(str(log), fp, config) == str(runs / "a" / "0")
    _record(runs / "b" / "0", fp, mtime=3000.0)
    _record(runs / "c" / "0", fp, mtime=2000.0)
    assert find_finished_run(str(log), fp, config) == str(runs / "c" / "0")  # not restarted, earliest
    assert find_finished_run(str(log), fp, config, exclude=str(runs / "c" / "0")) == str(runs / "b" / "0")
    _record(log / "train" / "cpu_tier" / "2026-01-01_00-00-00", fp, mtime=500.0)  # a single run counts too
    assert find_finished_run(str(log), fp, config).endswith("2026-01-01_00-00-00")
    _record(log / "train" / "cpu_tier_reference", fp, mtime=400.0)  # and one in a folder of its own (hydra.run.dir)
    assert find_finished_run(str(log), fp, config).endswith("cpu_tier_reference")
    copy = runs / "d" / "0"
    _record(copy, fp, mtime=100.0)
    data = json.load(open(copy / "metrics.json"))
    (copy / "metrics.json").write_text(json.dumps({**data, "shared_from": "train/multirun/c/0"}))
    os.utime(copy / "metrics.json", (100.0, 100.0))
    assert not find_finished_run(str(log), fp, config).endswith("d/0")  # a copy is not a run of its own
    other = {"seed": 1}
    assert find_finished_run(str(log), config_fingerprint(other), other) is None
    (runs / "e" / "0").mkdir(parents=True)
    (runs / "e" / "0" / "metrics.json").write_text('{"val": {}, "conf')  # being written: not a candidate
    assert find_finished_run(str(log), config_fingerprint(other), other) is None


def test_a_run_that_lost_its_checkpoint_or_predictions_is_not_copied_from_and_says_so(tmp_path, capsys):
    runs = tmp_path / "runs" / "train" / "multirun"
    config = {"seed": 0}
    fp = config_fingerprint(config)
    _record(runs / "a" / "0", fp, mtime=1000.0)
    _record(runs / "b" / "0", fp, mtime=2000.0)
    (runs / "a" / "0" / "checkpoints" / "last.ckpt").unlink()
    assert find_finished_run(str(tmp_path / "runs"), fp, config) == str(runs / "b" / "0")
    assert f"{runs / 'a' / '0'} ran these settings but has lost checkpoints/last.ckpt" in capsys.readouterr().out
    (runs / "b" / "0" / "predictions.csv").unlink()
    assert find_finished_run(str(tmp_path / "runs"), fp, config) is None
    assert "has lost predictions.csv" in capsys.readouterr().out
    (runs / "c" / "0").mkdir(parents=True)
    (runs / "c" / "0" / "metrics.json").write_text("{corrupt")
    find_finished_run(str(tmp_path / "runs"), fp, config)
    assert f"{runs / 'c' / '0' / 'metrics.json'} cannot be read" in capsys.readouterr().out



def test_a_run_of_the_same_settings_on_other_data_is_not_copied_from_and_says_so(tmp_path, capsys):
    runs = tmp_path / "runs" / "train" / "multirun"
    config = {"seed": 0}
    fp = config_fingerprint(config)
    _record(runs / "a" / "0", fp, mtime=1000.0, data_fingerprint="aaaaaaaaaaaaaaaa")  # the folder before it changed
    _record(runs / "b" / "0", fp, mtime=2000.0, data_fingerprint="bbbbbbbbbbbbbbbb")
    assert find_finished_run(str(tmp_path / "runs"), fp, config, data="bbbbbbbbbbbbbbbb") == str(runs / "b" / "0")
    assert (f"{runs / 'a' / '0'} ran these settings on other data (data_fingerprint aaaaaaaaaaaaaaaa, this job's "
            f"bbbbbbbbbbbbbbbb): not copied from") in capsys.readouterr().out
    assert find_finished_run(str(tmp_path / "runs"), fp, config, data="cccccccccccccccc") is None
    # the data not there yet (rendered on first use), or a record without a fingerprint: not compared
    assert find_finished_run(str(tmp_path / "runs"), fp, config, data=None) == str(runs / "a" / "0")
    _record(runs / "c" / "0", fp, mtime=500.0)
    assert find_finished_run(str(tmp_path / "runs"), fp, config, data="cccccccccccccccc") == str(runs / "c" / "0")


def test_a_job_is_not_a_copy_of_a_run_on_a_data_folder_that_changed_since(tiny_data, tmp_path):
    """The same settings read the same folder, but its content changed after the run: the job
    trains instead of copying that run (the record's data_fingerprint against the folder's now)."""
    log = tmp_path / "runs"
    first, cfg = _job(log, "tier-convergence", tiny_data)
    train(cfg)
    record = json.load(open(first / "metrics.json"))
    assert record["data_fingerprint"] is not None
    changed = {**record, "data_fingerprint": "0123456789abcdef"}  # as if the folder held other data when it ran
    (first / "metrics.json").write_text(json.dumps(changed))
    again, cfg = _job(log, "tier-seeds", tiny_data, "reuse_runs=true")
    train(cfg)
    assert "shared_from" not in json.load(open(again / "metrics.json"))
    shutil.rmtree(again.parent)
    (first / "metrics.json").write_text(json.dumps(record))  # the data it ran on: copied
    copied, cfg = _job(log, "tier-seeds", tiny_data, "reuse_runs=true")
    train(cfg)
    assert json.load(open(copied / "metrics.json"))["shared_from"] == "train/multirun/tier-convergence/0"


def test_reuse_records_copies_a_published_record_where_runs_has_none(tiny_data, tmp_path):
    """``reuse_records=true`` on a fresh clone (an empty ``runs/``): the job is the published
    record of its settings (written by the report's own :func:`write_records`), copied with its
    metrics and run time; ``reuse_runs=true`` alone trains; a run under ``runs/`` comes first."""
    from equipose.report.load import load_jobs
    from equipose.report.records import write_records

    before = tmp_path / "other_machine" / "runs"
    first, cfg = _job(before, "tier-convergence", tiny_data)
    trained = train(cfg)
    results = tmp_path / "results"
    sweep = str(first.parent)
    write_records(load_jobs(sweep), [sweep], ["python train.py -m ..."], str(results), "convergence")
    record_dir = results / "records" / "convergence" / "tier-convergence" / "0"
    published = json.load(open(record_dir / "metrics.json"))
    assert published["output_dir"] == "<output_dir>"  # scrubbed of this machine's paths
    records = f"paths.records_dir={results / 'records'}"

    log = tmp_path / "runs"  # the fresh clone's
    alone, cfg = _job(log, "tier-seeds", tiny_data, "reuse_runs=true", records)
    train(cfg)
    assert "shared_from" not in json.load(open(alone / "metrics.json"))  # records are not read without reuse_records
    shutil.rmtree(log)
    copied, cfg = _job(log, "tier-seeds", tiny_data, "reuse_records=true", records)
    result = train(cfg)
    record = json.load(open(copied / "metrics.json"))
    assert result["test"] == trained["test"] == record["test"]
    assert os.path.realpath(log / record["shared_from"]) == os.path.realpath(record_dir)
    assert record["config_fingerprint"] == published["config_fingerprint"] and record["output_dir"] == str(copied)
    assert json.load(open(copied / "times.json")) == json.load(open(record_dir / "times.json"))
    assert not (copied / "checkpoints").exists()  # a record has none

    run = log / "train" / "multirun" / "tier-convergence" / "0"  # a run of the settings under runs/: it, not the record
    shutil.copytree(first, run)
    later, cfg = _job(log, "tier-methods", tiny_data, "reuse_records=true", records)
    train(cfg)
    assert json.load(open(later / "metrics.json"))["shared_from"] == "train/multirun/tier-convergence/0"


def test_a_table_published_again_from_copies_of_its_own_records_keeps_them_as_its_own(tiny_data, tmp_path):
    """``make reproduce`` on a fresh clone: the table's sweep copies its seeds from the table's
    own records; published again, those jobs are the records as they were (no ``shared_from``
    pointing at a folder the publish replaces), still originals that the next clone can share."""
    from equipose.report.load import load_jobs
    from equipose.report.records import write_records

    first, cfg = _job(tmp_path / "other_machine" / "runs", "tier-methods-42792869", tiny_data)
    train(cfg)
    results = tmp_path / "results"
    write_records(load_jobs(str(first.parent)), [str(first.parent)], ["python train.py -m ..."], str(results), "methods")
    original = results / "records" / "methods" / "tier-methods-42792869" / "0"
    texts = {f: (original / f).read_text() for f in ("metrics.json", "config.yaml", "times.json")}
    records = f"paths.records_dir={results / 'records'}"
    copied, cfg = _job(tmp_path / "runs", "tier-methods", tiny_data, "reuse_records=true", records)
    train(cfg)
    assert json.load(open(copied / "metrics.json"))["shared_record"] == "methods/tier-methods-42792869/0"
    write_records(load_jobs(str(copied.parent)), [str(copied.parent)], ["python train.py -m ..."], str(results), "methods")
    kept = results / "records" / "methods" / "tier-methods" / "0"
    assert not original.exists() and {f: (kept / f).read_text() for f in texts} == texts
    fp = json.loads(texts["metrics.json"])["config_fingerprint"]
    config = json.loads(texts["metrics.json"])["config"]
    assert find_finished_run(str(tmp_path / "fresh"), fp, config, records_dir=str(results / "records")) == str(kept)


def test_reuse_records_without_a_records_folder_in_the_paths_config_names_the_key(tiny_data, tmp_path):
    from omegaconf import open_dict

    out, cfg = _job(tmp_path / "runs", "tier-seeds", tiny_data, "reuse_records=true")
    with open_dict(cfg):
        del cfg.paths["records_dir"]
    with pytest.raises(ValueError, match="paths.records_dir"):
        train(cfg)


def test_of_two_published_records_the_one_that_finished_first_is_found_whatever_the_files_age(tmp_path):
    """A fresh clone's record files are all as old as the checkout: records are ordered by the
    end their times.json recorded, and only where runs/ holds no run of the settings."""
    records, log = tmp_path / "results" / "records", tmp_path / "runs"
    config = {"seed": 0}
    fp = config_fingerprint(config)
    for table, end, mtime in (("weights", 2000.0, 100.0), ("convergence", 1000.0, 900.0)):
        folder = records / table / f"tier-{table}" / "0"
        _record(folder, fp, mtime=mtime)
        (folder / "times.json").write_text(json.dumps({"start": end - 500.0, "end": end}))
    assert find_finished_run(str(log), fp, config) is None  # records only when asked for
    assert find_finished_run(str(log), fp, config, records_dir=str(records)) == str(records / "convergence" / "tier-convergence" / "0")
    _record(log / "train" / "multirun" / "tier-seeds" / "0", fp, mtime=5000.0)
    assert find_finished_run(str(log), fp, config, records_dir=str(records)) == str(log / "train" / "multirun" / "tier-seeds" / "0")


def test_a_copy_interrupted_and_made_again_completes(tmp_path):
    from equipose.platform.shared_runs import copy_finished_run

    log = tmp_path / "runs"
    src, dst = log / "train" / "multirun" / "a" / "0", log / "train" / "multirun" / "b" / "0"
    (src / "checkpoints").mkdir(parents=True)
    (src / "checkpoints" / "last.ckpt").write_bytes(b"weights")
    (src / "predictions.csv").write_text("image,error\n")
    (src / "metrics.json").write_text(json.dumps({"test": {"median_deg": 3.0}, "val": {}, "overrides": ["seed=0"]}))
    (dst / "checkpoints").mkdir(parents=True)
    os.link(src / "checkpoints" / "last.ckpt", dst / "checkpoints" / "last.ckpt")  # where the first attempt stopped
    for _ in range(2):
        result = copy_finished_run(str(src), str(dst), str(log), {"overrides": ["seed=0", "sweep=seeds"]})
    assert result["test"] == {"median_deg": 3.0}
    record = json.load(open(dst / "metrics.json"))
    assert record["shared_from"] == "train/multirun/a/0" and record["overrides"] == ["seed=0", "sweep=seeds"]
    assert (dst / "predictions.csv").read_text() == "image,error\n" and (dst / "checkpoints" / "last.ckpt").read_bytes() == b"weights"


def test_the_methods_tables_ours_row_is_the_same_settings_as_the_tiers_default(tmp_path):
    """`method=ours` names the paper's method; what it sets (head, loss) is the default, so the
    methods table's `ours` job is the same settings as the tier's default run and shares it.
    Another method's differences are what it sets, not its name."""
    from equipose.platform.outputs import config_differences, config_fingerprint
    from equipose.platform.provenance import resolved_config

    from .conftest import compose_cfg

    def config(*overrides):
        return resolved_config(compose_cfg("train", ["experiment=cpu_tier", *overrides], tmp_path, tmp_path))

    default, ours, i2s = config(), config("method=ours"), config("method=i2s")
    assert ours["method"] == "ours" and default["method"] is None
    assert config_differences(default, ours) == {} and config_fingerprint(default) == config_fingerprint(ours)
    differs = config_differences(default, i2s)
    assert "method" not in differs and any(k.startswith(("module.loss", "model.head", "loss")) for k in differs), differs
