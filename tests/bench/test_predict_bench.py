"""The cost-table benchmark runs end to end at a small size; timings are not asserted."""

import json

from equipose.bench.__main__ import main


def test_predict_bench_cli_small(capsys):
    assert main(["predict", "--json", "--frames", "2", "--backbone", "resnet18", "--image-size", "64", "--level", "2"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["grid_size"] == 4608 and r["flat"]["ms_per_frame"] > 0 and r["hierarchical"]["peak_mib"] >= 0
