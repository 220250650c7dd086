"""eval.py's refusals and failures: another class list, ``ckpt_path=last``, another run's folder,
and a failing job of an evaluation sweep (reported, the others run)."""

import json
import os
import subprocess
import sys

import pytest
from hydra.core.hydra_config import HydraConfig

from equipose.platform.evaluation import evaluate
from equipose.platform.outputs import FinishedRunError
from equipose.platform.training import train

from .conftest import TINY, compose_cfg

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
RENDER = [o for o in TINY if o.startswith("dataset.datamodule.render.")]
EVAL = ["image_size=32", "readout.level=2", "dataset.datamodule.num_workers=0", "trainer.limit_test_batches=1", *RENDER]
MODELNET10 = ["bathtub", "bed", "chair", "desk", "dresser", "monitor", "night_stand", "sofa", "table", "toilet"]


@pytest.fixture(scope="module")
def embedded(tiny_data, tmp_path_factory):
    """A finished training run (folder) of a model with a class embedding (model.num_classes=10)."""
    out = tmp_path_factory.mktemp("embedded")
    train(compose_cfg("train", [*TINY, "model.num_classes=10"], out, tiny_data))
    HydraConfig.instance().cfg = None
    return out


def _eval_cfg(out, tiny_data, *extra, render=True):
    out.mkdir(exist_ok=True)
    common = EVAL if render else [o for o in EVAL if o not in RENDER]
    return compose_cfg("eval", [*common, *extra], out, tiny_data)


def test_a_class_embedding_is_evaluated_on_its_own_class_list_only(embedded, tiny_data, tmp_path):
    ckpt = embedded / "checkpoints" / "last.ckpt"
    cfg = _eval_cfg(tmp_path / "symsol", tiny_data, f"ckpt_path={ckpt}", "dataset=symsol1", render=False)
    with pytest.raises(ValueError) as err:
        evaluate(cfg)
    message = str(err.value)
    assert "\n" not in message and "class embedding" in message
    assert str(MODELNET10) in message and str(["tet", "cube", "icosa", "cone", "cyl", "sphereX", "cylO", "tetX"]) in message
    assert not os.listdir(tmp_path / "symsol")  # refused before any data or output
    subset = _eval_cfg(tmp_path / "subset", tiny_data, f"ckpt_path={ckpt}", "dataset.class_names=[bed,chair]")
    with pytest.raises(ValueError, match=r"\['bed', 'chair'\]"):
        evaluate(subset)
    # its own list: evaluated
    result = evaluate(_eval_cfg(tmp_path / "own", tiny_data, f"ckpt_path={ckpt}"))
    assert result["median_deg"] == json.load(open(tmp_path / "own" / "metrics.json"))["test"]["median_deg"]


def test_eval_ckpt_path_last_says_which_file_to_give(tiny_data, tmp_path):
    with pytest.raises(FileNotFoundError, match=r"ckpt_path=<run folder>/checkpoints/last.ckpt"):
        evaluate(_eval_cfg(tmp_path / "e", tiny_data, "ckpt_path=last"))
    with pytest.raises(FileNotFoundError, match=r"none.ckpt does not exist"):
        evaluate(_eval_cfg(tmp_path / "f", tiny_data, f"ckpt_path={tmp_path / 'none.ckpt'}"))


def test_an_evaluation_never_overwrites_another_runs_results(embedded, tiny_data, tmp_path):
    ckpt = embedded / "checkpoints" / "last.ckpt"
    record = (embedded / "metrics.json").read_text()
    predictions = (embedded / "predictions.csv").read_text()
    cfg = compose_cfg("eval", [*EVAL, f"ckpt_path={ckpt}"], embedded, tiny_data)  # into the training run's folder
    with pytest.raises(FinishedRunError, match="holds the results of a train run"):
        evaluate(cfg)
    assert (embedded / "metrics.json").read_text() == record and (embedded / "predictions.csv").read_text() == predictions
    # an evaluation of other settings in an evaluation's folder: refused too; the same one again: replaced by itself
    first = evaluate(_eval_cfg(tmp_path / "e", tiny_data, f"ckpt_path={ckpt}"))
    with pytest.raises(FinishedRunError, match="readout.method: 'hierarchical' there, 'flat' now"):
        evaluate(_eval_cfg(tmp_path / "e", tiny_data, f"ckpt_path={ckpt}", "readout.method=flat"))
    assert evaluate(_eval_cfg(tmp_path / "e", tiny_data, f"ckpt_path={ckpt}")) == first


@pytest.mark.slow  # an evaluation sweep in a subprocess
def test_a_failing_job_of_an_evaluation_sweep_is_reported_and_the_other_runs(embedded, tiny_data, tmp_path):
    ckpt = embedded / "checkpoints" / "last.ckpt"
    sweep = tmp_path / "sweep"
    cmd = [sys.executable, "eval.py", "-m", f"ckpt_path={ckpt}", *[o for o in EVAL if not o.startswith("readout.level")],
           "readout.level=2,99", f"paths.data_dir={tiny_data}", f"hydra.sweep.dir={sweep}"]  # level 99 does not exist
    env = {k: v for k, v in os.environ.items() if k != "EQUIPOSE_SWEEP_ID"}
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    failed = json.load(open(sweep / "1" / "failed.json"))
    assert "readout.level" in failed["error"] and "99" in failed["error"] and "readout.level=99" in failed["overrides"]
    assert not (sweep / "1" / "metrics.json").exists()
    done = json.load(open(sweep / "0" / "metrics.json"))
    assert done["test"]["count"] > 0 and not (sweep / "0" / "failed.json").exists()
    assert "job 1 failed" in proc.stdout


def test_a_checkpoint_is_evaluated_on_the_data_it_was_trained_on(tiny_data, tmp_path):
    """A run trained on another member of the dataset family (here: its own folder, as
    experiment=cpu_tier's version 2 of the models) is evaluated there by a bare ``ckpt_path``,
    its record's root moved with the data folder; a ``dataset.*`` override still applies."""
    import shutil

    other = tiny_data / "synth_elsewhere_32"
    if not other.exists():
        shutil.copytree(tiny_data / "modelnet10_synth_32", other)
    run = tmp_path / "run"
    run.mkdir()
    train(compose_cfg("train", [*TINY, f"dataset.datamodule.root={other}"], run, tiny_data))
    HydraConfig.instance().cfg = None
    ckpt = run / "checkpoints" / "last.ckpt"
    moved = tmp_path / "moved"  # the data folder on another machine: the record's root follows it
    shutil.copytree(tiny_data, moved, ignore=shutil.ignore_patterns("modelnet10_synth_32"))
    evaluate(_eval_cfg(tmp_path / "bare", moved, f"ckpt_path={ckpt}", render=False))
    record = json.load(open(tmp_path / "bare" / "metrics.json"))
    assert record["config"]["dataset"]["datamodule"]["root"] == "<data_dir>/synth_elsewhere_32"  # moved/, this run's data_dir
    assert record["data_fingerprint"] == json.load(open(run / "metrics.json"))["data_fingerprint"]
    assert record["config"]["dataset"]["datamodule"]["num_workers"] == 0  # this command's, not the record's
    assert not (moved / "modelnet10_synth_32").exists()  # the default folder was neither read nor rendered
    chosen = _eval_cfg(tmp_path / "chosen", tiny_data, f"ckpt_path={ckpt}",
                       f"dataset.datamodule.root={tiny_data / 'modelnet10_synth_32'}", render=False)
    evaluate(chosen)
    assert json.load(open(tmp_path / "chosen" / "metrics.json"))["config"]["dataset"]["datamodule"]["root"] == \
        "<data_dir>/modelnet10_synth_32"


def test_a_training_record_whose_dataset_settings_do_not_fit_is_one_clear_error(tiny_data, tmp_path):
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    ckpt = run / "checkpoints" / "last.ckpt"
    ckpt.write_bytes(b"")  # not read: the record is checked first
    record = {"config": {"task": "train", "dataset": {"name": "modelnet10_synth", "datamodule": {"no_such_key": 1}},
                         "paths": {}}}
    (run / "metrics.json").write_text(json.dumps(record))
    from equipose.platform.evaluation import _trained_dataset

    with pytest.raises(ValueError) as err:
        _trained_dataset(_eval_cfg(tmp_path / "e", tiny_data, f"ckpt_path={ckpt}", render=False))
    message = str(err.value)
    assert "\n" not in message and str(run / "metrics.json") in message and "dataset.datamodule.root=" in message
