"""The cost-table benchmark: the two readouts alternate, each round in a fresh process; timings are not asserted."""

import json

import equipose.bench.predict as predict_bench
from equipose.bench.__main__ import main


def test_predict_bench_cli_small(capsys):
    assert main(["predict", "--json", "--frames", "2", "--backbone", "resnet18", "--image-size", "64", "--level", "2",
                 "--rounds", "1"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["grid_size"] == 4608 and r["flat"]["ms_per_frame"]["median"] > 0 and r["hierarchical"]["peak_mib"] >= 0


def test_rounds_alternate_the_readouts_and_report_medians_ranges_and_the_largest_peak(monkeypatch, capsys):
    calls, ms = [], {"flat": iter([30.0, 10.0, 20.0]), "hierarchical": iter([2.0, 5.0, 4.0])}

    class Done:
        def __init__(self, method):
            self.stdout = "noise\n" + json.dumps({"ms_per_frame": next(ms[method]), "peak_mib": 100.0 + len(calls)})

    def fake_run(cmd, **kw):
        method = "flat" if "child('flat'" in cmd[-1] else "hierarchical"
        calls.append(method)
        return Done(method)

    monkeypatch.setattr(predict_bench.subprocess, "run", fake_run)
    assert main(["predict", "--json", "--level", "2", "--rounds", "3"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert calls == ["flat", "hierarchical"] * 3
    assert r["flat"]["ms_per_frame"]["median"] == 20.0 and (r["flat"]["ms_per_frame"]["min"], r["flat"]["ms_per_frame"]["max"]) == (10.0, 30.0)
    assert r["hierarchical"]["ms_per_frame"]["median"] == 4.0 and r["speedup_hierarchical"] == 5.0
    assert r["flat"]["peak_mib"] == 105.0 and r["hierarchical"]["peak_mib"] == 106.0  # the largest round's
    assert any(w.startswith("flat.ms_per_frame: rounds range -50 % to +50 %") for w in r["warnings"])
