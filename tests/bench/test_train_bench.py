import json

from equipose.bench.__main__ import main
from equipose.bench.train import PARTS


def test_train_profile_times_every_part_of_the_configured_model(capsys):
    args = ["train", "--json", "--experiment", "none", "--steps", "2", "--override", "model/backbone=resnet18",
            "image_size=32", "batch_size=4", "model.channels=16", "lmax=2", "paths.data_dir=/nonexistent"]
    assert main(args) == 0
    r = json.loads(capsys.readouterr().out)
    assert (r["backbone"], r["image_size"], r["batch_size"], r["data_on_disk"]) == ("resnet18", 32, 4, False)
    assert set(r["seconds"]) == set(PARTS) and set(r["share"]) == set(PARTS) - {"data"}
    assert abs(sum(r["share"].values()) - 1) < 1e-9 and all(r["seconds"][k] > 0 for k in ("backbone", "mapper", "backward"))
    assert abs(r["images_per_second"] - 4 / r["step_seconds"]) < 1e-9


def test_a_density_head_profiles_without_mapper_and_trunk_and_the_throughput_loop_counts_steps(capsys):
    args = ["train", "--json", "--experiment", "none", "--steps", "2", "--seconds", "1", "--override", "method=fisher", "optimizer=adamw",
            "model/backbone=resnet18", "image_size=32", "batch_size=4", "model.channels=16", "lmax=2", "paths.data_dir=/nonexistent"]
    assert main(args) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["seconds"]["mapper"] == r["seconds"]["s2_conv"] == r["seconds"]["so3_conv"] == 0.0 and r["seconds"]["head"] > 0
    t = r["throughput"]
    assert t["steps"] >= 1 and t["images"] == 4 * t["steps"] and abs(t["images_per_second"] - t["images"] / t["seconds"]) < 1e-9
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
