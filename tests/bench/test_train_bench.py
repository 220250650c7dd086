import json

import pytest
import torch

from equipose.bench.__main__ import main
from equipose.bench.train import PARTS


def test_train_profile_times_every_part_of_the_configured_model(capsys):
    args = ["train", "--json", "--experiment", "none", "--rounds", "2", "--override", "model/backbone=resnet18",
            "image_size=32", "batch_size=4", "model.channels=16", "lmax=2", "paths.data_dir=/nonexistent"]
    assert main(args) == 0
    r = json.loads(capsys.readouterr().out)
    assert (r["backbone"], r["image_size"], r["batch_size"], r["data_on_disk"]) == ("resnet18", 32, 4, False)
    assert set(r["seconds"]) == set(PARTS) and set(r["share"]) == set(PARTS) - {"data"}
    assert r["seconds"]["data"] is None  # nothing on disk: no data figure
    assert abs(sum(r["share"].values()) - 1) < 1e-9 and all(r["seconds"][k]["median"] > 0 for k in ("backbone", "mapper", "backward"))
    assert all(len(r["seconds"][k]["rounds"]) == 2 for k in set(PARTS) - {"data"})  # one value per timed step
    assert r["step_seconds"] == sum(r["seconds"][k]["median"] for k in set(PARTS) - {"data"})
    assert r["share"]["backbone"] == r["seconds"]["backbone"]["median"] / r["step_seconds"]
    assert abs(r["images_per_second"] - 4 / r["step_seconds"]) < 1e-9
    # against the limit: the SO(3) activation's operations are its separable transforms, counted
    # independently from its tables' shapes, rows n = batch × 8 channels: per direction the slot
    # product (2·S·P·N_β·n) and the α and γ Fourier products (2·N_α·F²·N_β·n, 2·N_α²·F·N_β·n)
    act = __import__("equipose.nn", fromlist=["SO3GridActivation"]).SO3GridActivation(2, 10)
    (s, p, nb), (na, f), n = act.to_slots.shape, act.modes.shape, 4 * 8
    assert r["limit"]["activation"]["gflop"] * 1e9 == 2 * 2 * nb * n * (s * p + na * f * f + na * na * f)
    assert r["matmul_gflop_per_s"] > 0 and all(v["gflop"] >= 0 for v in r["limit"].values())
    share = r["limit"]["backbone"]
    assert abs(share["share_of_rate"] - share["gflop"] / r["seconds"]["backbone"]["median"] / r["matmul_gflop_per_s"]) < 1e-9


def test_a_density_head_profiles_without_mapper_and_trunk_and_the_throughput_loop_counts_steps(capsys):
    args = ["train", "--json", "--experiment", "none", "--rounds", "2", "--seconds", "1", "--override", "method=fisher", "optimizer=adamw",
            "model/backbone=resnet18", "image_size=32", "batch_size=4", "model.channels=16", "lmax=2", "paths.data_dir=/nonexistent"]
    assert main(args) == 0
    r = json.loads(capsys.readouterr().out)
    assert all(r["seconds"][k]["rounds"] == [0.0, 0.0] for k in ("mapper", "s2_conv", "so3_conv")) and r["seconds"]["head"]["median"] > 0
    t = r["throughput"]
    assert t["steps"] >= 2 and t["images"] == 4 * t["steps"] and len(t["images_per_second"]["rounds"]) == 2  # two spells
    assert t["images_per_second"]["min"] - 1e-9 <= t["images"] / t["seconds"] <= t["images_per_second"]["max"] + 1e-9
    assert t["seconds"] >= 1.0 and r["device"] == "cpu"


def test_cuda_is_refused_by_name_where_there_is_none():
    import pytest
    import torch

    if torch.cuda.is_available():
        pytest.skip("a CUDA device is present")
    assert main(["train", "--device", "cuda", "--experiment", "none"]) == 1


def test_gpu_check_stops_at_once_without_cuda(capsys):
    import pytest
    import torch

    if torch.cuda.is_available():
        pytest.skip("a CUDA device is present")
    assert main(["gpu-check", "--json"]) == 1
    assert "make gpu-check needs a CUDA device" in capsys.readouterr().err


def test_the_gpu_checks_epoch_summary_reads_images_per_second_memory_and_the_loss_curve(tmp_path):
    """From a run folder as train.py writes it with logger=csv: Lightning's CSVLogger file and
    metrics.json's timing, global step, configuration and peak GPU memory."""
    import json
    import math

    from equipose.bench.gpu_check import epoch_summary

    (tmp_path / "csv" / "version_0").mkdir(parents=True)
    (tmp_path / "csv" / "version_0" / "metrics.csv").write_text(
        "epoch,step,train/loss,val/median_deg\n0,0,455.0,\n0,1,440.5,\n0,2,,97.0\n0,2,nan,\n")
    (tmp_path / "metrics.json").write_text(json.dumps({"timing": {"data_s": 1.0, "fit_s": 4.0, "test_s": 1.0}, "global_step": 3,
                                                       "config": {"batch_size": 64}, "cuda_peak_memory_mib": 5300.0,
                                                       "test": {"median_deg": 91.0}}))
    out = epoch_summary(str(tmp_path))
    assert out["images_per_s"] == 3 * 64 / 4.0 and out["cuda_peak_memory_mib"] == 5300.0
    assert out["loss_curve"][:2] == [455.0, 440.5] and math.isnan(out["loss_curve"][2]) and out["all_finite"] is False
    assert out["test_median_deg"] == 91.0


def test_a_configuration_that_does_not_compose_is_one_line(capsys):
    assert main(["train", "--experiment", "nope"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert err.startswith("[equipose] error: the configuration does not compose") and "experiment/nope" in err
    assert main(["reductions", "--case", "a:loss.reduction=avg", "--steps", "1"]) == 1
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "loss.reduction=avg" in err and "[batch_mean, mean, sum]" in err


def test_a_depthwise_backbones_backward_is_counted_as_twice_its_convolutions_not_as_dense_ones(capsys):
    """torch's counter charges EfficientNet's depthwise convolutions' backward ~20× their forward:
    the profile's backward is two forwards' worth of the convolutions plus the counted products."""
    args = ["train", "--json", "--experiment", "cpu_tier", "--rounds", "1", "--override", "paths.data_dir=/nonexistent",
            "batch_size=2"]
    assert main(args) == 0
    r = json.loads(capsys.readouterr().out)
    forward = sum(r["limit"][k]["gflop"] for k in ("backbone", "reduce", "mapper", "s2_conv", "activation", "so3_conv", "head", "loss"))
    assert forward < r["limit"]["backward"]["gflop"] < 2.5 * forward


def test_baseline_times_whole_steps_of_the_same_weights_on_the_reference_paths(capsys):
    args = ["train", "--json", "--experiment", "none", "--rounds", "2", "--baseline", "--steps-per-round", "2",
            "--override", "model/backbone=resnet18", "image_size=32", "batch_size=4", "model.channels=16", "lmax=2",
            "paths.data_dir=/nonexistent"]
    assert main(args) == 0
    b = json.loads(capsys.readouterr().out)["baseline"]
    assert b["reference_paths"] == ["activation: flat Wigner matrix", "optimizer: unfused (torch's default)"]
    assert not b["data_on_disk"]  # no data: no data path to swap
    t = b["seconds_per_step"]
    assert len(t["ours"]["rounds"]) == len(t["baseline"]["rounds"]) == 2 and b["steps_per_round"] == 2
    assert b["speedup"] == t["baseline"]["median"] / t["ours"]["median"]
    # the backbone alone, timed in the same rounds: the bound of any change after it
    assert len(b["backbone_seconds_per_step"]["rounds"]) == 2
    assert b["backbone_bound"] == t["baseline"]["median"] / b["backbone_seconds_per_step"]["median"]
    # the same weights through the two transforms: the same outputs to float32 rounding
    assert b["outputs"]["max_abs_difference"] <= 1e-5 * max(1.0, b["outputs"]["max_abs_output"])


def test_backbone_ops_count_every_convolution_of_the_backbone_once_a_pass():
    from equipose.bench.train import backbone_ops
    from equipose.nn.backbones import Backbone

    backbone = Backbone("resnet18", pretrained=False, image_size=32, stages=2).train()
    r = backbone_ops(backbone, torch.rand(2, 3, 32, 32), top=1000, steps=3)
    calls = {op["op"]: op["calls"] for op in r["ops"]}
    convs = sum(isinstance(mod, torch.nn.Conv2d) for mod in backbone.modules())
    norms = sum(isinstance(mod, torch.nn.BatchNorm2d) for mod in backbone.modules())
    assert convs > 0 and calls["aten::convolution_backward"] == convs  # one backward per convolution module
    assert calls["aten::native_batch_norm_backward"] == norms
    assert sum(op["seconds"] for op in r["ops"]) == pytest.approx(r["profiled_seconds"])
    assert sum(op["share"] for op in r["ops"]) == pytest.approx(1.0)
    top = backbone_ops(backbone, torch.rand(2, 3, 32, 32), top=3, steps=2)["ops"]
    assert len(top) == 4 and top[-1]["op"] == "other"  # the three costliest and the rest
    assert top[0]["seconds"] >= top[1]["seconds"] >= top[2]["seconds"]
