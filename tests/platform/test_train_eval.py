import json
import os
import subprocess
import sys

import pytest
from hydra.errors import ConfigCompositionException
from hydra.utils import instantiate
from omegaconf import OmegaConf
from omegaconf.errors import ValidationError

from equipose.platform.run import evaluate, load_module, train

from .conftest import TINY, compose_cfg

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
GROUPS = {
    "dataset": ["modelnet10", "modelnet10_fewshot", "modelnet10_synth", "pascal", "symsol1", "symsol2", "meshes"],
    "loss": ["mse", "l1", "huber", "cosine", "geodesic", "dist", "joint"],
    "optimizer": ["sgd", "adamw"], "scheduler": ["step", "cosine", "none"], "trainer": ["cpu", "gpu", "ddp"],
    "logger": ["wandb", "csv", "none"], "grid": ["healpix", "random", "fibonacci"],
    "model/backbone": ["resnet18", "resnet34", "resnet50", "resnet101", "vit_b_16"], "model/mapper": ["spherical", "mlp"],
    "model/head": ["wigner", "euler", "quaternion", "axis_angle", "rotmat", "rot6d"],
}


@pytest.mark.parametrize("group,choice", [(g, c) for g, cs in GROUPS.items() for c in cs])
def test_every_group_choice_composes(group, choice, tmp_path):
    cfg = compose_cfg("train", [f"{group}={choice}"], tmp_path, tmp_path)
    for key in ("dataset", "model", "loss", "grid", "optimizer", "scheduler", "trainer", "logger", "callbacks", "paths"):
        OmegaConf.to_container(cfg[key], resolve=True)  # every interpolation resolves
    assert cfg.dataset.datamodule._target_.startswith("equipose.platform.")
    instantiate(cfg.optimizer)  # a partial: needs only the parameters
    if group == "dataset":
        assert instantiate(cfg.dataset.datamodule) is not None


def test_the_design_card_command_composes(tmp_path):
    cfg = compose_cfg("train", ["dataset=pascal", "loss=huber"], tmp_path, tmp_path)
    assert cfg.dataset.name == "pascal" and cfg.loss.name == "huber" and cfg.model.backbone == "resnet50"
    assert cfg.optimizer.lr == 0.1 and cfg.optimizer.nesterov and cfg.scheduler.step_size == 30


def test_typos_and_wrong_types_fail_clearly(tmp_path):
    with pytest.raises(ConfigCompositionException, match="lmx"):
        compose_cfg("train", ["model.lmx=3"], tmp_path, tmp_path)
    with pytest.raises((ValidationError, ConfigCompositionException), match="lmax|abc"):
        compose_cfg("train", ["lmax=abc"], tmp_path, tmp_path)
    with pytest.raises((ValidationError, ConfigCompositionException), match="equivariant|maybe"):
        compose_cfg("train", ["model.equivariant=maybe"], tmp_path, tmp_path)


@pytest.mark.parametrize("overrides", [[f"model/head={h}"] for h in ("wigner", "euler", "quaternion", "axis_angle", "rotmat", "rot6d")]
                         + [[f"loss={loss}"] for loss in ("l1", "huber", "cosine", "geodesic", "dist", "joint")])
def test_fast_dev_run_train_then_eval(overrides, tiny_data, tmp_path):
    extra = ["loss.level=1"] if overrides[0] in ("loss=dist", "loss=joint") else []
    cfg = compose_cfg("train", [*TINY, *overrides, *extra], tmp_path, tiny_data)
    median = train(cfg)
    metrics = json.load(open(tmp_path / "metrics.json"))
    assert 0 <= median <= 180 and metrics["test"]["median_deg"] == median
    assert set(metrics) >= {"val", "test", "overrides", "seed", "git_commit"}
    ckpt = tmp_path / "checkpoints" / "last.ckpt"
    assert ckpt.is_file()
    if overrides == ["model/head=wigner"]:
        # the rendered set records which classes are symmetric: the class mean without them
        assert metrics["test"]["asymmetric/median_deg"] >= 0 and metrics["test"]["asymmetric/classes"]
        module = load_module(str(ckpt))
        assert module.model.head.name == "wigner"
        out = tmp_path / "eval"
        out.mkdir()
        render = [o for o in TINY if o.startswith("dataset.datamodule.render.")]
        ecfg = compose_cfg("eval", [f"ckpt_path={ckpt}", "image_size=32", "readout.level=2", "dataset.datamodule.num_workers=0",
                                    "+trainer.limit_test_batches=1", *render], out, tiny_data)
        result = evaluate(ecfg)
        assert "median_deg" in result and json.load(open(out / "metrics.json"))["test"]["median_deg"] == result["median_deg"]


def test_skip_if_done_and_bad_checkpoints(tiny_data, tmp_path):
    (tmp_path / "metrics.json").write_text(json.dumps({"test": {"median_deg": 12.5}}))
    cfg = compose_cfg("train", TINY, tmp_path, tiny_data)
    assert train(cfg) == 12.5
    bad = tmp_path / "bad.ckpt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="weights_only"):
        load_module(str(bad))
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_module(str(tmp_path / "none.ckpt"))


def test_multirun_reports_a_failing_job_and_runs_the_others(tiny_data, tmp_path):
    cmd = [sys.executable, "train.py", "-m", *TINY, f"paths.data_dir={tiny_data}", f"paths.log_dir={tmp_path}",
           "model/head=rot6d,euler", "loss=cosine,mse"]  # the non-Wigner heads take mse/geodesic: cosine fails
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    jobs = sorted((tmp_path / "train" / "multirun").glob("*/*/"))
    assert len(jobs) == 4
    failed = [j for j in jobs if (j / "failed.json").is_file()]
    done = [j for j in jobs if (j / "metrics.json").is_file() and "test" in json.load(open(j / "metrics.json"))]
    assert len(failed) == 2 and len(done) == 2
    assert "cosine" in json.load(open(failed[0] / "failed.json"))["error"]
    # the report aggregates the sweep: two settings done, two failed, each reported
    from equipose.report.__main__ import main as report

    folder = jobs[0].parent
    assert report([str(folder)]) == 0
    text = (folder / "report.md").read_text()
    assert text.count("| ours |") == 4 and "1 failed" in text
    assert (folder / "report.csv").read_text().count("ours") == 4


def test_predict_cli_prints_rotations_and_plots(tiny_data, tmp_path, capsys):
    from PIL import Image

    from equipose.predict import main as predict

    cfg = compose_cfg("train", TINY, tmp_path, tiny_data)
    train(cfg)
    img = tmp_path / "view.png"
    Image.fromarray((255 * __import__("numpy").random.default_rng(0).random((32, 32))).astype("uint8")).save(img)
    capsys.readouterr()
    assert predict([str(img), "--ckpt", str(tmp_path / "checkpoints" / "last.ckpt"), "--level", "2", "--plots", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "quaternion (w, x, y, z)" in out and "Z-Y-Z" in out
    assert (tmp_path / "view_distribution.png").is_file()


def test_symsol_fast_dev_run_logs_the_log_likelihood(tmp_path):
    from equipose.render import render_symsol

    data = tmp_path / "data"
    render_symsol(str(data / "symsol"), shapes=("tet", "cone"), train_views=8, test_views=4, image_size=32, progress=False)
    out = tmp_path / "run"
    out.mkdir()
    generic = [o for o in TINY if not o.startswith("dataset.datamodule.render.")]
    cfg = compose_cfg("train", [*generic, "dataset=symsol1", "dataset.datamodule.shapes=[tet,cone]", "dataset.loglik_level=1",
                                "dataset.datamodule.val_fraction=0.25", "batch_size=4"], out, data)
    train(cfg)
    test = json.load(open(out / "metrics.json"))["test"]
    assert {"loglik", "per_class/tet/loglik", "per_class/cone/loglik", "median_deg"} <= set(test)
    assert -20 < test["loglik"] < 20
