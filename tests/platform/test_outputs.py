"""Nothing lost, nothing silent: one run per folder, honest skips, strict and explained
checkpoint loading, and bad values stopped before training."""

import json
import os
import subprocess
import sys

import pytest
import torch

from equipose.platform.outputs import FinishedRunError, RunLock, RunLockedError, config_differences, config_fingerprint
from equipose.platform.checkpoints import load_module
from equipose.platform.training import train

from .conftest import TINY, compose_cfg

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_the_lock_refuses_a_second_run_with_the_owner_pid(tmp_path):
    with RunLock(str(tmp_path)):
        with pytest.raises(RunLockedError, match=f"PID {os.getpid()}"):
            with RunLock(str(tmp_path)):
                pass
    with RunLock(str(tmp_path)):  # free again once the first run is over
        pass


def test_a_concurrent_train_in_the_same_folder_is_refused(tiny_data, tmp_path):
    cfg = compose_cfg("train", TINY, tmp_path, tiny_data)
    with RunLock(str(tmp_path)):
        with pytest.raises(RunLockedError, match="another run"):
            train(cfg)
    assert not (tmp_path / "metrics.json").exists()


def test_fingerprint_ignores_paths_and_names_differences():
    a = {"seed": 0, "optimizer": {"lr": 0.1}, "paths": {"output_dir": "/a"}, "skip_if_done": True, "callbacks": {"progress": 1}}
    b = {"seed": 0, "optimizer": {"lr": 0.5}, "paths": {"output_dir": "/b"}, "skip_if_done": False, "callbacks": {}}
    assert config_fingerprint(a) != config_fingerprint(b)
    assert config_differences(a, b) == {"optimizer.lr": (0.1, 0.5)}
    assert config_fingerprint(a) == config_fingerprint({**a, "paths": {"output_dir": "/c"}})


def test_rerun_skips_the_same_settings_and_refuses_others_without_touching_the_record(tiny_data, tmp_path, capsys):
    first = train(compose_cfg("train", TINY, tmp_path, tiny_data))
    record = (tmp_path / ".hydra" / "config.yaml").read_text()
    metrics = (tmp_path / "metrics.json").read_text()
    capsys.readouterr()
    assert train(compose_cfg("train", TINY, tmp_path, tiny_data)) == first
    assert "exists: skipping" in capsys.readouterr().out
    with pytest.raises(ValueError, match=r"other settings \(.*loss.name: 'mse' there, 'l1' now.*optimizer.lr: 0.1 there, 0.5 now"):
        train(compose_cfg("train", [*TINY, "optimizer.lr=0.5", "loss=l1"], tmp_path, tiny_data))
    assert (tmp_path / ".hydra" / "config.yaml").read_text() == record and (tmp_path / "metrics.json").read_text() == metrics
    # skip_if_done=false replaces it
    train(compose_cfg("train", [*TINY, "loss=l1", "skip_if_done=false"], tmp_path, tiny_data))
    assert json.load(open(tmp_path / "metrics.json"))["config"]["loss"]["name"] == "l1"


def test_resume_refuses_a_corrupt_checkpoint_and_another_config(tiny_data, tmp_path):
    train(compose_cfg("train", TINY, tmp_path, tiny_data))
    done = json.load(open(tmp_path / "metrics.json"))
    done.pop("test")  # as if killed before testing
    (tmp_path / "metrics.json").write_text(json.dumps(done))
    ckpt = tmp_path / "checkpoints" / "last.ckpt"
    good = ckpt.read_bytes()
    torch.save({"state_dict": {}, "hyper_parameters": {}}, tmp_path / "checkpoints" / "epoch000.ckpt")
    ckpt.write_bytes(good[: len(good) // 3])  # truncated
    with pytest.raises(ValueError, match=r"last.ckpt cannot be read .*Other checkpoints there: epoch000.ckpt"):
        train(compose_cfg("train", TINY, tmp_path, tiny_data))
    ckpt.write_bytes(good)
    # resumed automatically only by its own settings (the record names the differing key) ...
    with pytest.raises(FinishedRunError, match=r"holds an unfinished run of other settings \(model.channels: 16 there, 8 now"):
        train(compose_cfg("train", [*TINY, "model.channels=8"], tmp_path, tiny_data))
    # ... and a checkpoint given by its path only into the configuration it was trained with
    with pytest.raises(ValueError, match=r"cannot resume .*another configuration \(model: .*'channels': 16.*'channels': 8"):
        train(compose_cfg("train", [*TINY, "model.channels=8", f"ckpt_path={ckpt}"], tmp_path, tiny_data))
    with pytest.raises(ValueError, match=r"optimizer: 'SGD' in the checkpoint, 'AdamW' now"):
        train(compose_cfg("train", [*TINY, "optimizer=adamw", f"ckpt_path={ckpt}"], tmp_path, tiny_data))


def test_strict_loading_names_the_keys(tiny_data, tmp_path):
    train(compose_cfg("train", TINY, tmp_path, tiny_data))
    ckpt = torch.load(tmp_path / "checkpoints" / "last.ckpt", weights_only=True)
    del ckpt["state_dict"]["model.reduce.weight"]
    ckpt["state_dict"]["model.extra"] = torch.zeros(1)
    torch.save(ckpt, tmp_path / "bad.ckpt")
    with pytest.raises(ValueError, match=r"missing keys \['model.reduce.weight'\], unexpected keys \['model.extra'\]"):
        load_module(str(tmp_path / "bad.ckpt"))


@pytest.mark.parametrize("override,match", [("lmax=0", "lmax"), ("image_size=0", "image_size"),
                                            ("optimizer.lr=abc", "optimizer.lr"), ("readout.level=9", "readout.level")])
def test_bad_values_stop_before_training(override, match, tiny_data, tmp_path):
    with pytest.raises(Exception, match=match):
        train(compose_cfg("train", [*TINY, override], tmp_path, tiny_data))
    assert not (tmp_path / "checkpoints").exists() and not (tmp_path / "metrics.json").exists()


def test_a_user_error_is_one_message(tmp_path):
    cmd = [sys.executable, "train.py", "dataset=pascal", "loss=huber", f"paths.data_dir={tmp_path}", f"hydra.run.dir={tmp_path / 'run'}"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr and proc.stderr.count("[equipose] error:") == 1
    assert f"{tmp_path}/PASCAL3D+_release1.1 does not exist" in proc.stderr and "dataset.datamodule.root=" in proc.stderr


def test_predict_reads_16_bit_and_transparent_images_as_their_8_bit_copies(tmp_path):
    import numpy as np
    from PIL import Image

    from equipose.predict import MIN_IMAGE_SIDE, load_image

    rng = np.random.default_rng(0)
    gray8 = rng.integers(0, 256, (40, 40), dtype=np.uint8)
    Image.fromarray(gray8.astype(np.uint16) * 257).save(tmp_path / "g16.png")  # the same picture in 16 bits
    assert Image.open(tmp_path / "g16.png").mode.startswith("I")
    assert np.array_equal(load_image(str(tmp_path / "g16.png"), "L"), gray8)
    rgb = rng.integers(0, 256, (40, 40, 3), dtype=np.uint8)
    alpha = np.zeros((40, 40), np.uint8)
    alpha[10:30, 10:30] = 255
    Image.fromarray(np.dstack([rgb, alpha]), "RGBA").save(tmp_path / "rgba.png")
    got = load_image(str(tmp_path / "rgba.png"), "RGB")
    expected = rgb * (alpha[..., None] // 255)  # composited on the black background of the rendered sets
    assert np.array_equal(got, expected)
    Image.fromarray(np.zeros((1, 1), np.uint8)).save(tmp_path / "tiny.png")
    with pytest.raises(ValueError, match=f"tiny.png is 1×1 pixels; images need at least {MIN_IMAGE_SIDE}"):
        load_image(str(tmp_path / "tiny.png"))
    (tmp_path / "cut.png").write_bytes((tmp_path / "rgba.png").read_bytes()[:200])
    with pytest.raises(ValueError, match="cut.png is not a readable image"):
        load_image(str(tmp_path / "cut.png"))


def test_an_empty_test_split_stops_before_training(tiny_data, tmp_path, monkeypatch):
    import equipose.platform.datamodules as dms

    original = dms.ModelNet10DataModule.setup

    def no_test_items(self, stage=None):
        original(self, stage)
        self.test_set = torch.utils.data.Subset(self.test_set, [])

    monkeypatch.setattr(dms.ModelNet10DataModule, "setup", no_test_items)
    with pytest.raises(ValueError, match=r"the test split of dataset modelnet10_synth \(root .*\) is empty"):
        train(compose_cfg("train", TINY, tmp_path, tiny_data))
    assert not (tmp_path / "checkpoints").exists()


def test_an_unknown_dataset_key_fails_even_with_a_plus(tiny_data, tmp_path):
    # Hydra's own hint for an unknown key is "+key=value", which bypasses the schema
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['invert_label'\] in `dataset`"):
        train(compose_cfg("train", [*TINY, "+dataset.invert_label=true"], tmp_path, tiny_data))
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['dleta'\] in `loss`"):
        train(compose_cfg("train", [*TINY, "+loss.dleta=2"], tmp_path, tiny_data))


def test_a_key_added_later_at_its_default_keeps_older_runs_the_same_settings():
    older = {"task": "train", "module": {"channels_last": False, "loss": {"name": "mse"}}, "seed": 0}
    now = {**older, "module": {**older["module"], "compile": False}}
    compiled = {**older, "module": {**older["module"], "compile": True}}
    assert config_fingerprint(now) == config_fingerprint(older)  # a finished run before module.compile existed is skipped
    assert config_fingerprint(compiled) != config_fingerprint(older)
    assert config_differences(older, compiled) == {"module.compile": ("<absent>", True)}
    nested = {**older, "dataset": {"datamodule": {"root": "x", "views_per_model": None}}}
    assert config_fingerprint(nested) == config_fingerprint({**older, "dataset": {"datamodule": {"root": "x"}}})
    few = {**older, "dataset": {"datamodule": {"root": "x", "views_per_model": 3}}}
    assert config_fingerprint(few) != config_fingerprint(nested)
    render = {"seed": 0, "train_views": 50}
    v1 = {**older, "dataset": {"datamodule": {"root": "x", "render": {**render, "models_version": 1}}}}
    v2 = {**older, "dataset": {"datamodule": {"root": "x", "render": {**render, "models_version": 2}}}}
    assert config_fingerprint(v1) == config_fingerprint({**older, "dataset": {"datamodule": {"root": "x", "render": render}}})
    assert config_differences(v1, v2) == {"dataset.datamodule.render.models_version": ("<absent>", 2)}


def test_the_weight_schedule_keys_are_compared_only_where_they_change_the_loss():
    older = {"task": "train", "seed": 0, "loss": {"name": "mse", "weights": "uniform"}}
    unscheduled = {**older, "loss": {**older["loss"], "weights_from": None, "weights_ramp": 0.5}}
    assert config_fingerprint(unscheduled) == config_fingerprint(older)  # Table 1's runs stay the default's
    # without a schedule the ramp is never read
    assert config_fingerprint({**older, "loss": {**unscheduled["loss"], "weights_ramp": 0.3}}) == config_fingerprint(older)
    scheduled = {**older, "loss": {**unscheduled["loss"], "weights_from": "paper"}}
    assert config_differences(older, scheduled) == {"loss.weights_from": ("<absent>", "paper")}
    assert config_differences(scheduled, {**older, "loss": {**scheduled["loss"], "weights_ramp": 0.3}}) == {
        "loss.weights_ramp": ("<absent>", 0.3)}  # at its default (0.5) a key added later reads as absent


def test_every_view_of_a_rendered_folder_is_the_same_settings_as_no_selection():
    # the few-shot sweep's 50-view row on a folder rendered with 50 views a model is the default's run
    base = {"task": "train", "seed": 0, "dataset": {"datamodule": {"root": "x", "render": {"train_views": 50}}}}
    every = {**base, "dataset": {"datamodule": {**base["dataset"]["datamodule"], "views_per_model": 50}}}
    fewer = {**base, "dataset": {"datamodule": {**base["dataset"]["datamodule"], "views_per_model": 20}}}
    assert config_fingerprint(every) == config_fingerprint(base) and config_differences(base, every) == {}
    assert config_differences(base, fewer) == {"dataset.datamodule.views_per_model": ("<absent>", 20)}
    # without a render record the folder's views per model are unknown: 50 stays a selection
    official = {"task": "train", "seed": 0, "dataset": {"datamodule": {"root": "x", "views_per_model": 50}}}
    assert config_differences({**official, "dataset": {"datamodule": {"root": "x"}}}, official) == {
        "dataset.datamodule.views_per_model": ("<absent>", 50)}
    assert every["dataset"]["datamodule"]["views_per_model"] == 50  # the caller's config is left as it was


def test_a_finished_run_recorded_under_an_older_fingerprint_is_still_recognised(tmp_path):
    from omegaconf import OmegaConf

    from equipose.platform.ledger import FolderConflictError, RunFolder, Settings

    config = {"task": "train", "seed": 0, "module": {"loss": {"name": "mse"}}}
    path = tmp_path / "metrics.json"
    path.write_text(json.dumps({"test": {"median_deg": 12.0}, "config": config, "config_fingerprint": "0123456789abcdef"}))
    cfg = OmegaConf.create({"skip_if_done": True})
    finished, done = RunFolder(str(tmp_path)).finished_run(cfg.skip_if_done, Settings(config))
    assert finished and done["test"] == {"median_deg": 12.0}
    other = {**config, "seed": 1}
    with pytest.raises(FolderConflictError, match=r"seed: 0 there, 1 now"):
        RunFolder(str(tmp_path)).finished_run(cfg.skip_if_done, Settings(other))


def test_the_same_settings_are_the_same_fingerprint_or_the_same_configuration():
    from equipose.platform.outputs import ran_these_settings

    config = {"task": "train", "seed": 0, "module": {"loss": {"name": "mse"}}}
    other = {**config, "seed": 1}
    assert ran_these_settings({"config_fingerprint": config_fingerprint(config)}, config_fingerprint(config), config)
    assert ran_these_settings({"config_fingerprint": "old", "config": config}, config_fingerprint(config), config)
    assert not ran_these_settings({"config_fingerprint": "old", "config": config}, config_fingerprint(other), other)
    assert not ran_these_settings({"config_fingerprint": "old"}, config_fingerprint(config), config)  # nothing to compare


def test_a_runs_times_are_its_times_json_else_its_files_modification_times(tmp_path):
    from equipose.platform.outputs import run_times
    from equipose.report.load import job_wall_seconds
    from equipose.report.errors import ReportError

    (tmp_path / ".hydra").mkdir()
    (tmp_path / ".hydra" / "config.yaml").write_text("seed: 0\n")
    assert run_times(str(tmp_path)) == (None, None)  # not finished: no metrics.json
    (tmp_path / "metrics.json").write_text("{}")
    os.utime(tmp_path / ".hydra" / "config.yaml", (1000.0, 1000.0))
    os.utime(tmp_path / "metrics.json", (4600.0, 4600.0))
    assert run_times(str(tmp_path)) == (1000.0, 4600.0)
    assert job_wall_seconds(str(tmp_path)) == 3600.0
    (tmp_path / "times.json").write_text(json.dumps({"start": 10.0, "end": 70.0}))  # a record's or a shared copy's
    assert run_times(str(tmp_path)) == (10.0, 70.0)
    assert job_wall_seconds(str(tmp_path)) == 60.0
    (tmp_path / "times.json").write_text('{"start": 10.0, "end"')  # cut while written
    with pytest.raises(ValueError, match=r"times\.json cannot be read"):
        run_times(str(tmp_path))
    with pytest.raises(ReportError, match=r"times\.json cannot be read"):
        job_wall_seconds(str(tmp_path))
    (tmp_path / "times.json").write_text(json.dumps({"start": "noon", "end": 70.0}))
    with pytest.raises(ValueError, match=r"times\.json is not"):
        run_times(str(tmp_path))


def test_a_cut_metrics_json_in_the_run_folder_is_named_not_skipped_or_overwritten(tmp_path):
    from equipose.platform.ledger import RunFolder, Settings

    path = tmp_path / "metrics.json"
    path.write_text('{"test": {"median_deg": 12.0}, "con')  # a job stopped while writing it
    config = {"task": "train", "seed": 0}
    with pytest.raises(ValueError, match=r"metrics\.json cannot be read \(JSONDecodeError.*not a run record this code wrote"):
        RunFolder(str(tmp_path)).finished_run(True, Settings(config))
    assert path.read_text().endswith('"con')


def test_how_batches_are_decoded_and_the_fused_optimizer_kernel_are_not_settings():
    older = {"task": "train", "optimizer": {"lr": 0.001}, "module": {"optimizer": {"lr": 0.001}},
             "dataset": {"datamodule": {"root": "x", "num_workers": 1}}, "seed": 0}
    now = {**older, "optimizer": {"lr": 0.001, "fused": True}, "module": {"optimizer": {"lr": 0.001, "fused": True}},
           "dataset": {"datamodule": {"root": "x", "num_workers": 1, "in_memory": True}}}
    assert config_fingerprint(now) == config_fingerprint(older) and config_differences(older, now) == {}
    assert config_fingerprint({**now, "optimizer": {"lr": 0.01, "fused": True}}) != config_fingerprint(older)


@pytest.mark.parametrize("group", ["adamw", "sgd"])
def test_the_fused_optimizers_of_conf_take_the_unfused_steps_to_float_rounding(group):
    import torch
    from hydra.utils import instantiate

    from equipose.platform.compose import compose_cfg as compose

    cfg = compose([f"optimizer={group}"])
    assert cfg.optimizer.fused is True
    gen = torch.Generator().manual_seed(0)
    start = [torch.randn(7, 5, generator=gen), torch.randn(5, generator=gen)]
    grads = [[torch.randn(p.shape, generator=gen) for p in start] for _ in range(6)]
    runs = []
    for fused in (True, False):
        params = [torch.nn.Parameter(p.clone()) for p in start]
        opt = instantiate(cfg.optimizer, fused=fused)(params)
        for g in grads:
            for p, gi in zip(params, g):
                p.grad = gi.clone()
            opt.step()
        runs.append(params)
    assert max(float((a - b).abs().max()) for a, b in zip(*runs)) <= 1e-6
    assert max(float((a - s).abs().max()) for a, s in zip(runs[0], start)) > 1e-3  # it moved


def test_how_a_job_runs_is_one_list_for_settings_overrides_and_folder_names(monkeypatch):
    """Every key of HOW_JOBS_RUN is left out of a job's settings (its config key), of a table's
    row (its override, spelled key=, key. or key/) and of a sweep's folder name; a key that says
    what a job computes is kept in all three."""
    from equipose.platform import schema
    from equipose.platform.outputs import HOW_JOBS_RUN
    from equipose.report.rows import job_setting

    def sweep_id(*args):  # a first resolution each time (the name is kept per process otherwise; undone after the test)
        monkeypatch.setenv(schema._SWEEP_ENV, "")
        return schema.sweep_id(*args)

    base = {"task": "train", "seed": 0, "loss": {"name": "mse"}}
    for key in HOW_JOBS_RUN:
        assert config_fingerprint({**base, key: "anything"}) == config_fingerprint(base), key
        spelled = {"paths": "paths.data_dir=/d", "hydra": "hydra/launcher=parallel"}.get(key, f"{key}=1")
        assert job_setting({"overrides": [spelled, "loss=huber", "seed=1"]}) == ("loss=huber",), spelled
        assert sweep_id("cpu_tier", "loss", [spelled], "train") == "cpu_tier-loss", spelled
    assert job_setting({"overrides": ["hydra.sweep.dir=x", "loss=huber"]}) == ("loss=huber",)
    assert config_fingerprint({**base, "seed": 1}) != config_fingerprint(base)
    assert sweep_id("cpu_tier", "loss", ["loss.delta=2"], "train") != "cpu_tier-loss"
