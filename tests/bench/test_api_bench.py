"""The API bench: images per second batched and one at a time, from interleaved rounds, the
speed-up the ratio of their medians."""

import json

import pytest


def test_api_bench_times_both_paths_and_reports_their_ratio(capsys):
    from equipose.bench.__main__ import main

    assert main(["api", "--json", "--images", "4", "--batch-size", "4", "--rounds", "2", "--backbone", "resnet18",
                 "--image-size", "32"]) == 0
    out = json.loads(capsys.readouterr().out)
    ips = out["images_per_s"]
    assert set(ips) == {"batched", "one at a time"} and all(len(v["rounds"]) == 2 for v in ips.values())
    assert out["speedup"] == pytest.approx(ips["batched"]["median"] / ips["one at a time"]["median"])
    assert main(["api", "--images", "0"]) == 1  # refused in one line
