import json

import pytest

from equipose.bench.__main__ import main

# AdamW: the default recipe's SGD at lr 0.1 on eq. 1's sum diverges within 3 steps for a from-scratch
# ResNet-18 at 32² and batch 4; this test times the levers, it does not train
TINY = ["model/backbone=resnet18", "image_size=32", "model.channels=16", "lmax=2", "dataset.datamodule.num_workers=0", "optimizer=adamw",
        "dataset.datamodule.render.models_per_class=1", "dataset.datamodule.render.test_models_per_class=1",
        "dataset.datamodule.render.train_views=4", "dataset.datamodule.render.test_views=2", "batch_size=4"]


def test_each_lever_is_timed_with_its_own_recipe_against_the_first(tmp_path, capsys):
    args = ["levers", "--json", "--experiment", "none", "--levers", "none,ema", "--steps", "3", "--warmup", "1", "--rounds", "1",
            "--override", *TINY, f"paths.data_dir={tmp_path}"]
    assert main(args) == 0  # the first lever renders the missing tiny set, as train.py would
    r = json.loads(capsys.readouterr().out)
    levers = r["levers"]
    assert list(levers) == ["none", "ema"] and r["reference"] == "none"
    assert [levers[k]["batch_size"] for k in levers] == [4, 4]
    for m in levers.values():
        assert m["steps"] == 3 and m["seconds"] > 0 and m["warmup_seconds"] > 0
        assert m["images_per_second"]["rounds"] == [pytest.approx(3 * m["batch_size"] / m["seconds"])]
        assert m["ms_per_step"] == pytest.approx(1e3 * m["seconds"] / 3)
    assert levers["none"]["ratio"] == 1.0
    assert levers["ema"]["ratio"] == pytest.approx(levers["ema"]["images_per_second"]["median"]
                                                   / levers["none"]["images_per_second"]["median"])


def test_a_lever_adds_only_its_own_callbacks(tmp_path):
    from lightning.pytorch.callbacks import EMAWeightAveraging

    from equipose.bench.levers import _lever_callbacks
    from equipose.bench.train import _compose

    base = set(_compose("cpu_early", ["lever=none"]).callbacks)
    batch32 = _compose("cpu_early", ["lever=batch32"])
    assert batch32.batch_size == 32 and batch32.dataset.datamodule.batch_size == 32  # over the recipe's 16
    assert _lever_callbacks(batch32, base) == []
    (ema,) = _lever_callbacks(_compose("cpu_early", ["lever=ema"]), base)
    assert isinstance(ema, EMAWeightAveraging)


def test_an_unknown_lever_is_named_with_the_fix(capsys):
    assert main(["levers", "--levers", "none,fastest", "--steps", "1", "--override", "paths.data_dir=/nonexistent"]) == 1
    err = capsys.readouterr().err
    assert "'fastest' is not a conf/lever choice" in err


def test_a_lever_that_fails_is_reported_and_the_others_measured(monkeypatch, capsys):
    import equipose.bench.levers as levers

    def measure(cfg, base_keys, steps, warmup):
        if cfg.module.compile:
            raise RuntimeError("no C++ compiler")
        return {"batch_size": 16, "steps": steps, "seconds": 2.0, "images_per_second": 8.0 * steps, "ms_per_step": 2e3 / steps,
                "warmup_seconds": 0.5}

    monkeypatch.setattr(levers, "_measure", measure)
    assert main(["levers", "--json", "--levers", "none,compile,batch8", "--steps", "2", "--rounds", "2"]) == 0
    r = json.loads(capsys.readouterr().out)["levers"]
    assert r["compile"] == {"error": "RuntimeError('no C++ compiler')"} and r["batch8"]["ratio"] == 1.0
    assert main(["levers", "--levers", "none,compile", "--steps", "2", "--rounds", "1"]) == 0
    assert "compile        failed: RuntimeError('no C++ compiler')" in capsys.readouterr().out


def test_rounds_are_interleaved_and_the_median_round_reported(monkeypatch, capsys):
    import equipose.bench.levers as levers

    calls, speeds = [], {"none": iter([100.0, 300.0, 200.0]), "batch8": iter([50.0, 70.0, 60.0])}

    def measure(cfg, base_keys, steps, warmup):
        name = "batch8" if cfg.batch_size == 8 else "none"
        calls.append(name)
        ips = next(speeds[name])
        return {"batch_size": int(cfg.batch_size), "steps": steps, "seconds": steps * cfg.batch_size / ips,
                "images_per_second": ips, "ms_per_step": 1.0, "warmup_seconds": float(len(calls))}

    monkeypatch.setattr(levers, "_measure", measure)
    assert main(["levers", "--json", "--levers", "none,batch8", "--steps", "2", "--rounds", "3"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert calls == ["none", "batch8"] * 3 and r["rounds"] == 3
    none, batch8 = r["levers"]["none"], r["levers"]["batch8"]
    assert none["images_per_second"] == {"median": 200.0, "min": 100.0, "max": 300.0, "rounds": [100.0, 300.0, 200.0]}
    assert batch8["images_per_second"]["median"] == 60.0 and batch8["ratio"] == 0.3
    assert batch8["ratio_range"] == [0.25, 0.35]  # each lever's range over the reference's median
    assert none["warmup_seconds"] == 1.0 and batch8["warmup_seconds"] == 2.0  # the first round's
    # ±50 % around the reference's median: the figure is flagged, the steady one is not
    assert [w.split(":")[0] for w in r["warnings"] if "rounds range" in w] == ["levers.none.images_per_second",
                                                                               "levers.batch8.images_per_second"]
