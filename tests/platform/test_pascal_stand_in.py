"""The design card's ``python train.py dataset=pascal loss=huber`` and the paper's PASCAL3D+
configuration on the rendered stand-in: rendered on first use when asked for, trained and tested,
the real release never written into, a stand-in rendered otherwise refused."""

import csv
import json
import os

import numpy as np
import pytest

from equipose.data.pascal3d import PASCAL_CLASSES
from equipose.platform.training import train

from .conftest import compose_cfg

# a stand-in of 1 to 4 images per set and class (the datamodule's render settings, as the config passes them)
TINY_PASCAL = dict(pascal_train=2, pascal_val=4, imagenet_train=2, imagenet_val=1, models_per_class=1,
                   synthetic_models_per_class=1, synthetic_views_per_model=2)
TINY = ["image_size=32", "batch_size=4", "model.channels=16", "readout.level=2", "logger=none", "callbacks.progress=null",
        "callbacks.plots.level=1", "dataset.datamodule.num_workers=0", "trainer.max_steps=2",
        "trainer.limit_val_batches=1", "dataset.datamodule.stand_in=true", *[f"dataset.datamodule.render.{k}={v}" for k, v in TINY_PASCAL.items()]]


def _check_records(result, metrics, folder):
    """metrics.json is the run's result, and its global median is the median of predictions.csv's errors."""
    assert metrics["test"] == result["test"]
    with open(folder / "predictions.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == metrics["test"]["count"]
    assert {r["class"] for r in rows} == set(PASCAL_CLASSES)
    assert np.median([float(r["error_deg"]) for r in rows]) == pytest.approx(metrics["test"]["global/median_deg"], abs=1e-3)


def _classes(metrics) -> set:
    return {k.split("/")[1] for k in metrics["test"] if k.startswith("per_class/") and k.endswith("/median_deg")}


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("data")


def test_the_design_cards_command_renders_the_stand_in_then_trains_and_tests(data_dir, tmp_path):
    cfg = compose_cfg("train", ["dataset=pascal", "loss=huber", "model/backbone=resnet18", *TINY], tmp_path, data_dir)
    result = train(cfg)
    root = data_dir / "PASCAL3D+_release1.1"
    manifest = json.load(open(root / "render.json"))
    assert manifest["job"] == "pascal3d-synth" and manifest["pascal_train"] == 2
    assert (data_dir / "syn_images_cropped_bkg_overlaid" / "render.json").is_file()
    metrics = json.load(open(tmp_path / "metrics.json"))
    assert _classes(metrics) == set(PASCAL_CLASSES)  # the per-class table's 12 classes
    _check_records(result, metrics, tmp_path)


def test_a_stand_in_rendered_otherwise_is_refused_and_a_release_is_never_written_into(data_dir, tmp_path):
    # the folder of the test above holds the stand-in of TINY_PASCAL: asking for other settings names them
    cfg = compose_cfg("train", ["dataset=pascal", *TINY, "dataset.datamodule.render.pascal_val=5"], tmp_path / "a", data_dir)
    with pytest.raises(ValueError, match=r"pascal_val: 4 on disk, 5 asked"):
        train(cfg)
    # a folder with files and no render.json is a release (here a partial one): read as it is, never
    # rendered into — its missing parts are named
    release = tmp_path / "release"
    (release / "Images").mkdir(parents=True)
    cfg = compose_cfg("train", ["dataset=pascal", *TINY, f"dataset.datamodule.root={release}"], tmp_path / "b", data_dir)
    with pytest.raises(FileNotFoundError, match=r"no Annotations, Image_sets"):
        train(cfg)
    assert os.listdir(release) == ["Images"]


def test_without_the_release_the_message_says_how_to_ask_for_the_stand_in(tmp_path):
    cfg = compose_cfg("train", ["dataset=pascal", *[o for o in TINY if "stand_in" not in o]], tmp_path, tmp_path / "empty")
    with pytest.raises(FileNotFoundError, match=r"dataset\.datamodule\.stand_in=true renders a stand-in"):
        train(cfg)


def test_the_papers_pascal_configuration_trains_a_few_steps_on_the_stand_in(data_dir, tmp_path):
    # experiment=pascal_resnet101 as the paper has it (ResNet-101, SGD, the synthetic mix), smaller images and batches
    cfg = compose_cfg("train", ["experiment=pascal_resnet101", "image_size=64", "batch_size=4", "model.pretrained=false",
                                "logger=none", "callbacks.progress=null", "callbacks.plots.level=1", "readout.level=2",
                                "dataset.datamodule.num_workers=0", "trainer.max_steps=2", "trainer.limit_val_batches=1",
                                "dataset.datamodule.stand_in=true",
                                *[f"dataset.datamodule.render.{k}={v}" for k, v in TINY_PASCAL.items()]], tmp_path, data_dir)
    assert cfg.model.backbone == "resnet101" and cfg.trainer.max_epochs == 80
    assert cfg.dataset.datamodule.synthetic_ratio == 0.75 and cfg.optimizer._target_ == "torch.optim.SGD"
    result = train(cfg)
    metrics = json.load(open(tmp_path / "metrics.json"))
    assert _classes(metrics) == set(PASCAL_CLASSES)
    _check_records(result, metrics, tmp_path)


def test_a_pascal_run_repeats_to_the_digit(data_dir, tmp_path):
    """The same command twice on the stand-in, augmentation on (box jitter and flips drawn from the
    seed, the epoch and the item): the same test metrics to the last digit, and another seed not."""
    def run(folder, *extra):
        cfg = compose_cfg("train", ["dataset=pascal", "model/backbone=resnet18", *TINY, "trainer.max_steps=4", *extra],
                          tmp_path / folder, data_dir)
        assert cfg.dataset.datamodule.get("augment", True)  # the DataModule's default: on
        train(cfg)
        return json.load(open(tmp_path / folder / "metrics.json"))["test"]

    first, second = run("a"), run("b")
    assert first == second
    assert run("c", "seed=1") != first


def test_a_modelnet_run_repeats_to_the_digit(tiny_data, tmp_path):
    from .conftest import TINY as TINY_MODELNET

    def run(folder):
        cfg = compose_cfg("train", [*[o for o in TINY_MODELNET if "fast_dev_run" not in o], "trainer.max_steps=3",
                                    "trainer.limit_val_batches=1"], tmp_path / folder, tiny_data)
        train(cfg)
        return json.load(open(tmp_path / folder / "metrics.json"))["test"]

    assert run("a") == run("b")


def test_a_stand_in_checkpoint_is_evaluated_on_the_stand_in_and_named_so(data_dir, tmp_path, capsys):
    """eval.py with a bare ckpt_path reads the data the checkpoint was trained on — here the
    PASCAL3D+ stand-in, not eval.yaml's default ModelNet10-like set, which is neither read nor
    rendered — and both records name the stand-in (decided from the folder's render.json)."""
    from hydra.core.hydra_config import HydraConfig

    from equipose.platform.evaluation import evaluate

    run = tmp_path / "run"
    train(compose_cfg("train", ["dataset=pascal", "model/backbone=resnet18", *TINY], run, data_dir))
    trained = json.load(open(run / "metrics.json"))
    assert trained["data"]["stand_in"] and trained["data"]["label"] == "pascal (stand-in: pascal3d-synth)"
    HydraConfig.instance().cfg = None
    before = sorted(os.listdir(data_dir))
    (tmp_path / "eval").mkdir()
    cfg = compose_cfg("eval", [f"ckpt_path={run / 'checkpoints' / 'last.ckpt'}", "readout.level=2",
                               "dataset.datamodule.num_workers=0", "trainer.limit_test_batches=1"], tmp_path / "eval", data_dir)
    assert cfg.dataset.name == "modelnet10_synth"  # eval.yaml's default, which the record replaces
    evaluate(cfg)
    record = json.load(open(tmp_path / "eval" / "metrics.json"))
    assert record["config"]["dataset"]["name"] == "pascal" and record["data"]["stand_in"]
    assert record["data_fingerprint"] == trained["data_fingerprint"]
    assert sorted(os.listdir(data_dir)) == before  # nothing rendered
    assert "pascal (stand-in: pascal3d-synth) — a rendered stand-in" in capsys.readouterr().out
    # an image size that is not the checkpoint's is refused, naming both
    HydraConfig.instance().cfg = None
    (tmp_path / "wrong").mkdir()
    with pytest.raises(ValueError, match=r"image_size=48 does not match the checkpoint's 32"):
        evaluate(compose_cfg("eval", [f"ckpt_path={run / 'checkpoints' / 'last.ckpt'}", "image_size=48"], tmp_path / "wrong",
                             data_dir))
