"""The data benchmark CLI runs end to end at a small size; rates are not asserted."""

import json

import pytest

from equipose.bench.__main__ import main


@pytest.mark.slow  # a benchmark run; rendering and both loaders are tested in tests/render and tests/data
def test_data_bench_cli_small(capsys):
    assert main(["data", "--json", "--image-size", "32", "--images", "20", "--items", "200", "--rounds", "2"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["items"] == 10 * 10 * 2 and set(r["load_items_per_s"]) == {"cache", "lmdb"}
    assert all(v["median"] > 0 for v in r["render_images_per_s"].values())
