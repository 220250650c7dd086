"""The benchmark CLI runs end to end (at a small level); figures are not asserted on timing."""

import json

import pytest

from equipose.bench.__main__ import main


def test_so3_bench_cli_small(capsys):
    assert main(["so3", "--json", "--rotations", "500", "--images", "16", "--level", "2", "--rounds", "2"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) >= {"wigner", "readout", "goals"}
    ro = result["readout"]
    assert ro["grid_size"] == 4608
    for method in ("flat_cached", "flat_streamed", "hierarchical"):
        b1 = ro[method]["ms_per_image_batch1"]
        assert len(b1["rounds"]) == 2 and b1["min"] <= b1["median"] <= b1["max"] and ro[method]["peak_mib_batch1"] >= 0
    w = result["wigner"]
    assert w["speedup"] == w["e3nn_s"]["median"] / w["ours_s"]["median"]  # the ratio of medians
    assert ro["speedup_hierarchical_vs_flat_cached_batch64"] == (ro["flat_cached"]["ms_per_image_batch64"]["median"]
                                                                 / ro["hierarchical"]["ms_per_image_batch64"]["median"])
    first = ro["hierarchical"]["first_call_ms_per_image_batch1"]
    assert len(first["rounds"]) == 2 and ro["speedup_hierarchical_first_call_vs_flat_cached_batch1"] == (
        ro["flat_cached"]["ms_per_image_batch1"]["median"] / first["median"])
    assert result["goals"]["hierarchical_memory_le_10mib"] == (ro["hierarchical"]["peak_mib_batch1"] <= 10)
    assert 0.0 <= ro["agreement_within_one_bin"] <= 1.0
    # exact vectors plus mild noise: both readouts land within a level-2 bin of the truth
    assert ro["median_error_deg_flat"] <= 15.0 and ro["median_error_deg_hierarchical"] <= 15.0
    assert result["wigner"]["max_abs_diff_float32"] < 1e-3


@pytest.mark.slow  # the same benchmark as test_so3_bench_cli_small, printed as a table
def test_so3_bench_cli_table(capsys):
    assert main(["so3", "--rotations", "200", "--images", "4", "--level", "1", "--rounds", "2"]) == 0
    out = capsys.readouterr().out
    assert "speedup" in out and "hierarchical" in out
