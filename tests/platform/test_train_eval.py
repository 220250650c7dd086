import math
import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest
from hydra.errors import ConfigCompositionException, InstantiationException
from hydra.utils import instantiate
from omegaconf import OmegaConf
from omegaconf.errors import ValidationError

from equipose.platform.checkpoints import load_module
from equipose.platform.evaluation import evaluate
from equipose.platform.training import train

from .conftest import TINY, compose_cfg

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
GROUPS = {
    "dataset": ["modelnet10", "modelnet10_fewshot", "modelnet10_synth", "pascal", "symsol1", "symsol2", "meshes"],
    "loss": ["mse", "l1", "huber", "cosine", "geodesic", "dist", "joint", "nll"],
    "optimizer": ["sgd", "adamw"], "scheduler": ["step", "cosine", "none"], "trainer": ["cpu", "gpu", "ddp"],
    "logger": ["wandb", "csv", "none"], "readout": ["default", "paper"], "debug": ["fdr", "overfit", "limit", "profiler"],
    "model/backbone": ["resnet18", "resnet34", "resnet50", "resnet101", "vit_b_16", "efficientnet_lite0"], "model/mapper": ["spherical", "mlp"],
    "model/head": ["wigner", "euler", "quaternion", "axis_angle", "rotmat", "rot6d", "ipdf", "fisher", "laplace"],
    "method": ["ours", "i2s", "ipdf", "fisher", "laplace"],
    "lever": ["none", "ema", "compile", "nchw", "batch32", "batch8", "activation4", "activation8"],
}


def _evaluate_tiny(ckpt, out, tiny_data, *extra):
    """eval.py on the tiny set (its test split, one batch) into ``out``; returns the test metrics."""
    out.mkdir()
    cfg = compose_cfg("eval", [f"ckpt_path={ckpt}", "image_size=32", "readout.level=2", "dataset.datamodule.num_workers=0",
                               "trainer.limit_test_batches=1", *extra], out, tiny_data)
    return evaluate(cfg)


@pytest.mark.parametrize("group,choice", [(g, c) for g, cs in GROUPS.items() for c in cs])
def test_every_group_choice_composes(group, choice, tmp_path):
    cfg = compose_cfg("train", [f"{group}={choice}"], tmp_path, tmp_path)
    for key in ("dataset", "model", "loss", "readout", "optimizer", "scheduler", "trainer", "logger", "callbacks", "paths", "module"):
        if cfg[key] is not None:  # logger=null in debug configs
            OmegaConf.to_container(cfg[key], resolve=True)  # every interpolation resolves
    assert cfg.hydra.runtime.choices[group] == choice
    assert cfg.dataset.datamodule._target_.startswith("equipose.platform.")
    optimizer = instantiate(cfg.optimizer)  # a partial: needs only the parameters
    assert optimizer.func.__name__ in ("SGD", "AdamW")
    if group == "dataset":
        dm = instantiate(cfg.dataset.datamodule)
        assert type(dm).__name__ == cfg.dataset.datamodule._target_.rsplit(".", 1)[1] and dm.batch_size == cfg.batch_size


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


@pytest.mark.parametrize("override, message", [("loss.weights=foo", r"loss.weights must be one of \('uniform', 'paper'"),
                                               ("loss.weights=[1,2]", r"lmax \+ 1 = 3 entries"),
                                               ("readout.level=-1", "readout.level")])
def test_a_bad_module_value_is_refused_before_the_data_is_rendered(override, message, tmp_path):
    data = tmp_path / "data"  # empty: a training job would render modelnet10_synth_32 here
    data.mkdir()
    cfg = compose_cfg("train", [*TINY, "lmax=2", override], tmp_path, data)
    with pytest.raises(InstantiationException) as raised:  # what train.py prints: its cause, one line
        train(cfg)
    assert isinstance(raised.value.__cause__, ValueError)
    assert re.search(message, str(raised.value.__cause__))
    assert os.listdir(data) == []


def test_checking_the_module_first_leaves_the_initial_weights_and_the_random_stream_as_they_were(
        tiny_data, tmp_path, monkeypatch):
    import lightning as L
    import torch

    from equipose.platform import training

    cfg = compose_cfg("train", TINY, tmp_path, tiny_data)
    built = []
    for check in (training._check_module, lambda cfg: None):
        monkeypatch.setattr(training, "_check_module", check)
        L.seed_everything(0)
        _, module = training.build_training(cfg)
        built.append((module.state_dict(), torch.rand(4), np.random.rand(4)))
    (weights, t, n), (weights_unchecked, t_unchecked, n_unchecked) = built
    assert weights.keys() == weights_unchecked.keys()
    assert all(torch.equal(weights[k], weights_unchecked[k]) for k in weights)
    assert torch.equal(t, t_unchecked) and np.array_equal(n, n_unchecked)


@pytest.mark.parametrize("overrides", [[f"model/head={h}"] for h in ("wigner", "euler", "quaternion", "axis_angle", "rotmat", "rot6d")]
                         + [[f"loss={loss}"] for loss in ("l1", "huber", "cosine", "geodesic", "dist", "joint")])
def test_fast_dev_run_train_then_eval(overrides, tiny_data, tmp_path):
    extra = ["loss.level=1"] if overrides[0] in ("loss=dist", "loss=joint") else []
    cfg = compose_cfg("train", [*TINY, *overrides, *extra], tmp_path, tiny_data)
    start = time.perf_counter()
    result = train(cfg)
    elapsed = time.perf_counter() - start
    metrics = json.load(open(tmp_path / "metrics.json"))
    assert metrics["test"] == result["test"] and metrics["val"] == result["val"]
    # the phases' times: each positive, together within the call's own time
    timing = metrics["timing"]
    assert set(timing) == {"data_s", "fit_s", "test_s"} and min(timing.values()) > 0
    assert sum(timing.values()) <= elapsed
    # predictions.csv holds one row per test item, and its errors give the metrics' median
    import csv

    import numpy as np

    rows = list(csv.DictReader(open(tmp_path / "predictions.csv")))
    assert len(rows) == metrics["test"]["count"] and len({r["key"] for r in rows}) == len(rows)
    errors = np.array([float(r["error_deg"]) for r in rows])
    assert (tmp_path / "error_histograms.png").is_file()  # its counts: tests/platform/test_plots.py
    lower_median = np.sort(errors)[(len(errors) - 1) // 2]  # torch's median: the lower middle value
    assert abs(lower_median - metrics["test"]["global/median_deg"]) < 1e-3
    assert set(metrics) >= {"val", "test", "overrides", "seed", "git_commit"}
    ckpt = tmp_path / "checkpoints" / "last.ckpt"
    assert ckpt.is_file()
    if overrides == ["model/head=wigner"]:
        # the environment and the data it ran on (equipose.platform.provenance), by their stable keys
        import torch

        from equipose.platform.provenance import ENVIRONMENT_KEYS, data_fingerprint

        env = metrics["environment"]
        assert set(env) == set(ENVIRONMENT_KEYS) and env["torch"] == torch.__version__ and env["numpy"] == np.__version__
        assert env["torch_threads"] == torch.get_num_threads()
        assert metrics["data_fingerprint"] == data_fingerprint(str(tiny_data / "modelnet10_synth_32"))
        # the rendered set records which classes are symmetric: the class mean without them
        assert metrics["test"]["asymmetric/median_deg"] >= 0 and metrics["test"]["asymmetric/classes"]
        module = load_module(str(ckpt))
        assert module.model.head.name == "wigner"
        out = tmp_path / "eval"
        render = [o for o in TINY if o.startswith("dataset.datamodule.render.")]
        result = _evaluate_tiny(ckpt, out, tiny_data, *render)
        assert "median_deg" in result and json.load(open(out / "metrics.json"))["test"]["median_deg"] == result["median_deg"]
        # without the render settings: the set on disk is evaluated as rendered (and recorded)
        again = tmp_path / "eval2"
        assert _evaluate_tiny(ckpt, again, tiny_data) == result
        evaluated = json.load(open(again / "metrics.json"))
        assert evaluated["rendered_set"]["test_models_per_class"] == 1
        assert evaluated["data_fingerprint"] == metrics["data_fingerprint"] and evaluated["environment"] == env
        # the per-degree diagnostic of Ψ̂ (its values: tests/platform/test_metrics.py): every measure
        # and degree, the class mean the mean of the per-class figures, the same in both evaluations
        lmax = module.model.lmax
        keys = [f"degree_{m}_l{l}" for m in ("fit", "cosine", "residual") for l in range(lmax + 1)]
        first = json.load(open(out / "metrics.json"))["test"]
        classes = [k.split("/")[1] for k in first if k.startswith("per_class/") and k.endswith("/degree_fit_l0")]
        for k in keys:
            assert abs(evaluated["test"][k] - first[k]) < 1e-9 and k in metrics["test"]
            assert abs(first[k] - np.mean([first[f"per_class/{c}/{k}"] for c in classes])) < 1e-9
        assert all(-1 <= first[f"degree_cosine_l{l}"] <= 1 for l in range(lmax + 1))
        assert (tmp_path / "degree_fit.png").is_file() and (again / "degree_fit.png").is_file()
    elif overrides == ["model/head=euler"]:
        assert not any(k.startswith("degree_") for k in metrics["test"])  # no Wigner-D output, no diagnostic
        assert not (tmp_path / "degree_fit.png").exists()


def test_skip_if_done_and_bad_checkpoints(tiny_data, tmp_path):
    # a finished run without a configuration record cannot be matched: refused, not skipped
    (tmp_path / "metrics.json").write_text(json.dumps({"test": {"median_deg": 12.5}}))
    cfg = compose_cfg("train", TINY, tmp_path, tiny_data)
    with pytest.raises(ValueError, match="without a configuration record.*skip_if_done=false"):
        train(cfg)
    bad = tmp_path / "bad.ckpt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="bad.ckpt cannot be read"):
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


def test_predict_agrees_with_the_module_and_with_eval_predictions(tiny_data, tmp_path, capsys):
    import csv

    import numpy as np
    import torch
    from PIL import Image

    from equipose.data import ModelNet10SO3
    from equipose.data.images import to_tensor
    from equipose.predict import main as predict

    cfg = compose_cfg("train", TINY, tmp_path, tiny_data)
    train(cfg)
    ckpt = str(tmp_path / "checkpoints" / "last.ckpt")
    rows = {r["key"]: r for r in csv.DictReader(open(tmp_path / "predictions.csv"))}
    test = ModelNet10SO3(str(tiny_data / "modelnet10_synth_32"), "test")
    folder = tmp_path / "images"
    folder.mkdir()
    picked = [i for i in range(len(test)) if test.key(i) in rows][:3]
    for i in picked:
        Image.fromarray(test.image(i)).save(folder / f"{test.key(i)}.png")
    capsys.readouterr()
    assert predict([str(folder), "--ckpt", ckpt, "--json", "--plots", str(tmp_path / "figs")]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert [os.path.basename(p["image"]) for p in printed] == sorted(f"{test.key(i)}.png" for i in picked)
    module = load_module(ckpt).eval()
    for rec in printed:
        key = os.path.basename(rec["image"])[: -len(".png")]
        i = next(i for i in picked if test.key(i) == key)
        with torch.no_grad():
            expected = module.predict_rotations(module(to_tensor(test.image(i), 32)[None]))[0]
        got = torch.tensor(rec["rotation"], dtype=torch.float64)
        assert torch.allclose(got, expected.double(), atol=1e-5)  # predict == PoseModule.predict_rotations
        row = torch.tensor([float(rows[key][f"r{a}{b}"]) for a in range(3) for b in range(3)]).reshape(3, 3)
        assert torch.allclose(got.float(), row, atol=1e-5)  # == the test step's predictions.csv row
        gt = torch.tensor([float(rows[key][f"g{a}{b}"]) for a in range(3) for b in range(3)]).reshape(3, 3)
        assert torch.allclose(gt, torch.from_numpy(np.asarray(test[i]["rot"])), atol=1e-5)
        assert os.path.isfile(rec["plot"])
    # the table prints the same matrix
    assert predict([str(folder / f"{test.key(picked[0])}.png"), "--ckpt", ckpt, "--no-plots"]) == 0
    out = capsys.readouterr().out
    first = next(r for r in printed if test.key(picked[0]) in r["image"])
    assert " ".join(f"{v:+.4f}" for v in first["rotation"][0]) in out


def test_predict_bad_inputs(tiny_data, tmp_path, capsys):
    from PIL import Image

    from equipose.predict import main as predict

    cfg = compose_cfg("train", TINY, tmp_path, tiny_data)
    train(cfg)
    ckpt = str(tmp_path / "checkpoints" / "last.ckpt")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileNotFoundError, match="holds no image"):
        predict([str(empty), "--ckpt", ckpt])
    with pytest.raises(FileNotFoundError, match="no file matches"):
        predict([str(tmp_path / "nothing*.png"), "--ckpt", ckpt])
    good = tmp_path / "good.png"
    Image.fromarray(np.zeros((32, 32), np.uint8) + 80).save(good)
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    with pytest.raises(ValueError, match="--cls 'unicorn' is not a class"):
        predict([str(good), "--ckpt", ckpt, "--cls", "unicorn"])
    capsys.readouterr()
    assert predict([str(bad), str(good), "--ckpt", ckpt, "--json", "--no-plots"]) == 1
    captured = capsys.readouterr()
    records = json.loads(captured.out)
    assert "bad.png" in records[0]["error"] and "rotation" in records[1] and "bad.png" in captured.err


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
    # the IPDF log-likelihood of the equivalent sets, recomputed from the module on the same test items
    import torch

    from equipose.data import Symsol, collate_symsol

    module = load_module(str(out / "checkpoints" / "last.ckpt")).eval()
    items = Symsol(str(data / "symsol"), "test", shapes=["tet", "cone"], image_size=32)
    batches = [collate_symsol([items[i] for i in range(j, min(j + 4, len(items)))]) for j in (0, 4)]  # fast_dev_run=2
    total = {}
    with torch.no_grad():
        for b in batches:
            ll = module.log_likelihood(module(b["img"]), b["rot_equiv"], 1, b["n_equiv"])
            for c, v in zip(b["cls"].tolist(), ll.tolist()):
                total.setdefault(c, []).append(v)
    per_class = [sum(v) / len(v) for v in total.values()]
    assert abs(sum(per_class) / len(per_class) - test["loglik"]) < 1e-4


# AdamW: plain SGD at lr 0.1 (the paper's) diverges on these few images from a from-scratch ResNet-18 at
# batch 4 — with eq. 1's sum the first step's gradient norm is ~240 and the eval output is ~1e4 after it.
# The paper's optimizer is exercised on its own recipes by tests/platform/test_paper_recipes.py (slow).
METHOD_TINY = {"ours": ["optimizer=adamw"], "i2s": ["loss.level=1", "optimizer=adamw"], "ipdf": ["loss.samples=16", "model.head_options.hidden=16"],
               "fisher": ["model.head_options.hidden=16"], "laplace": ["model.head_options.hidden=16"]}


# ours and i2s (the paper's two losses on one trunk) in the default suite; the peers' heads: make test-full
@pytest.mark.parametrize("method", [m if m in ("ours", "i2s") else pytest.param(m, marks=pytest.mark.slow) for m in METHOD_TINY])
def test_every_method_trains_evaluates_and_gives_a_symsol_log_likelihood(method, tiny_data, tmp_path):
    from equipose.render import render_symsol

    extra = METHOD_TINY[method]
    cfg = compose_cfg("train", [*TINY, f"method={method}", *extra], tmp_path, tiny_data)
    assert cfg.method == method
    result = train(cfg)
    assert math.isfinite(result["test"]["median_deg"])
    ckpt = tmp_path / "checkpoints" / "last.ckpt"
    module = load_module(str(ckpt))
    expected_head = {"ours": "wigner", "i2s": "wigner"}.get(method, method)
    assert module.model.head.name == expected_head
    out = tmp_path / "eval"
    result = _evaluate_tiny(ckpt, out, tiny_data, *[o for o in TINY if o.startswith("dataset.datamodule.render.")])
    assert result["median_deg"] >= 0 and json.load(open(out / "metrics.json"))["test"]["median_deg"] == result["median_deg"]
    # the SYMSOL path: a log-likelihood of the equivalent sets, logged per class
    data = tmp_path / "sym"
    render_symsol(str(data / "symsol"), shapes=("tet",), train_views=8, test_views=4, image_size=32, progress=False)
    run = tmp_path / "symsol"
    run.mkdir()
    generic = [o for o in TINY if not o.startswith("dataset.datamodule.render.")]
    scfg = compose_cfg("train", [*generic, "dataset=symsol1", "dataset.datamodule.shapes=[tet]", "dataset.loglik_level=1",
                                 "dataset.datamodule.val_fraction=0.25", "batch_size=4", f"method={method}", *extra], run, data)
    test = train(scfg)["test"]
    assert math.isfinite(test["loglik"]) and math.isfinite(test["per_class/tet/loglik"])


def test_lever_ema_tests_with_the_averaged_weights_and_saves_them_as_the_checkpoint(tiny_data, tmp_path):
    import torch

    short = [o for o in TINY if not o.startswith("trainer.fast_dev_run")]  # fast_dev_run writes no checkpoint
    cfg = compose_cfg("train", [*short, "lever=ema", "optimizer=adamw", "trainer.max_epochs=1", "trainer.limit_val_batches=1",
                                "trainer.limit_test_batches=1"], tmp_path, tiny_data)
    assert cfg.callbacks.ema.decay == 0.995
    test = train(cfg)["test"]
    ckpt = tmp_path / "checkpoints" / "last.ckpt"
    raw = torch.load(ckpt, map_location="cpu", weights_only=False)
    moved = [k for k, v in raw["current_model_state"].items()
             if v.is_floating_point() and not torch.equal(v, raw["state_dict"][k])]
    assert moved and all(k.startswith("model.") for k in moved)  # the saved weights are the average, not the last step's
    module = load_module(str(ckpt))
    for k in moved[:5]:
        torch.testing.assert_close(module.state_dict()[k], raw["state_dict"][k])
    evaluated = _evaluate_tiny(ckpt, tmp_path / "eval", tiny_data, "batch_size=8",
                               *[o for o in TINY if o.startswith("dataset.datamodule.render.")])
    assert evaluated["median_deg"] == pytest.approx(test["median_deg"], abs=1e-4)  # the test ran with the averaged weights


def test_a_regression_head_refuses_a_log_likelihood_by_name(tiny_data, tmp_path):
    cfg = compose_cfg("train", [*TINY, "model/head=rot6d"], tmp_path, tiny_data)
    train(cfg)
    module = load_module(str(tmp_path / "checkpoints" / "last.ckpt"))
    import torch

    with pytest.raises(ValueError, match="'rot6d' head regresses one rotation.*method=i2s\\|ipdf"):
        module.log_likelihood(torch.zeros(1, 6), torch.eye(3)[None], 1)


def test_a_seed_numpy_cannot_take_and_an_unknown_reduction_are_refused_by_name(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    cfg = compose_cfg("train", [*TINY, "seed=-1"], tmp_path, data)
    with pytest.raises(ValueError, match=r"`seed` must be an integer from 0 to 2³² − 1 = 4294967295 .*got -1"):
        train(cfg)
    assert os.listdir(data) == []
    with pytest.raises(ConfigCompositionException) as raised:  # Hydra's message: the key, the value, the choices
        compose_cfg("train", [*TINY, "loss.reduction=avg"], tmp_path, data)
    cause = str(raised.value.__cause__)
    assert "loss.reduction" in cause and "'avg'" in cause and "[batch_mean, mean, sum]" in cause
