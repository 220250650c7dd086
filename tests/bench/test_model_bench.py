"""The model benchmark CLI runs end to end at a small size; timings are not asserted."""

import json

from equipose.bench.__main__ import main


def test_model_bench_cli_small(capsys):
    argv = ["model", "--json", "--batch", "2", "--image-size", "64", "--backbones", "resnet18",
            "--rounds", "1", "--resolutions", "4", "10"]
    assert main(argv) == 0
    r = json.loads(capsys.readouterr().out)
    m = r["models"][0]
    assert m["feature_size"] == [2, 2] and m["params"]["trunk"] == 512 * 8 * 49 + 8 * 168  # the harmonic S² filter's 49 coefficients
    assert 0 < m["rest_share_of_step"] < 1
    errors = {a["resolution"]: a["relative_error"] for a in r["activation_resolution"]}
    assert errors[10] < errors[4]  # finer activation grids alias less
    for a in r["activation_resolution"]:  # the separable transform beside the flat reference, in one run
        assert a["speedup_over_flat"] == a["flat_ms_batch8"]["median"] / a["activation_ms_batch8"]["median"]
    assert r["goals"]["rest_le_15pct_of_step_resnet50"] is None
