"""The shared timing of every benchmark: interleaved rounds, medians and ranges, the warnings.

A fake clock and a fake load average stand in for the machine: nothing here depends on speed.
"""

import json
import statistics

import pytest

from equipose.bench import timing
from equipose.bench.__main__ import main


class FakeClock:
    """A clock the candidates advance by hand (each by its own next duration)."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_rounds_interleave_the_candidates_and_each_figure_is_the_median_with_the_range():
    clock, calls = FakeClock(), []
    durations = {"ours": iter([3.0, 1.0, 2.0, 9.0, 2.5]), "base": iter([10.0, 12.0, 11.0, 30.0, 10.5])}

    def candidate(name):
        def call():
            calls.append(name)
            clock.now += next(durations[name])
        return call

    t = timing.timed_rounds({"ours": candidate("ours"), "base": candidate("base")}, 5, warmup=0, clock=clock)
    assert calls == ["ours", "base"] * 5  # ours, base, ours, base, … never ours ×5 then base ×5
    assert t["ours"] == {"median": 2.5, "min": 1.0, "max": 9.0, "rounds": [3.0, 1.0, 2.0, 9.0, 2.5]}
    assert t["base"]["median"] == statistics.median([10.0, 12.0, 11.0, 30.0, 10.5]) == 11.0
    assert (t["base"]["min"], t["base"]["max"]) == (10.0, 30.0)
    assert timing.ratio(t["base"], t["ours"]) == 11.0 / 2.5  # the speed-up: ratio of medians


def test_warm_up_calls_come_first_untimed_and_sync_brackets_every_timed_call():
    clock, log = FakeClock(), []

    def a():
        log.append("a")
        clock.now += 1.0

    t = timing.timed_rounds({"a": a}, 2, warmup=1, sync=lambda: log.append("sync"), clock=clock)
    assert log == ["a", "sync", "a", "sync", "sync", "a", "sync"]
    assert t["a"]["rounds"] == [1.0, 1.0]


def test_summaries_scale_to_per_image_figures():
    s = timing.summarize([0.2, 0.1, 0.4], scale=1e3 / 4)  # seconds per batch of 4 -> ms per image
    assert s["median"] == pytest.approx(50.0) and s["min"] == pytest.approx(25.0) and s["max"] == pytest.approx(100.0)


def test_a_range_beyond_ten_percent_of_its_median_is_named_and_a_steady_one_is_not():
    result = {"wigner": {"ours_s": timing.summarize([1.0, 1.05, 0.95]),           # ±5 %
                         "e3nn_s": timing.summarize([1.0, 1.2, 0.99])},           # +20 %
              "models": [{"step": timing.summarize([2.0, 1.7, 2.1])}],            # -15 %
              "one_round": timing.summarize([5.0])}
    w = timing.spread_warnings(result)
    assert [x.split(":")[0] for x in w] == ["wigner.e3nn_s", "models[0].step"]
    assert "+20 %" in w[0] and "-15 %" in w[1]
    (line,) = timing.warning_lines(w, [])  # one line for all of them, the advice once
    assert line.startswith("2 figure(s) not steady, run again with more --rounds") and line.count("--rounds") == 1
    assert timing.spread_warnings(result, tolerance=0.25) == []


def test_the_load_average_is_judged_against_the_stated_share_of_the_cores_less_the_benchmarks_own_threads():
    loads = iter([0.4, 2.9, 3.5])  # before; after the one round; at the end — while it runs its 2 threads
    watch = timing.LoadWatch(own_threads=2, cores=2, share=0.5, getloadavg=lambda: (next(loads), 0.0, 0.0))
    with timing.watching(watch):
        timing.interleave({"a": lambda: None}, 1)
    assert watch.before == 0.4 and watch.during == [2.9, 3.5]
    # before: 0.4 ≤ 0.5 × 2 cores; while: 2.9 - 2 = 0.9 is not, 3.5 - 2 = 1.5 is beyond 1.0
    (w,) = watch.warnings()
    assert w.startswith("load average up to 3.50 while the benchmark ran (1.50 besides its own 2 threads) exceeds 50 %")
    steady = timing.LoadWatch(own_threads=2, cores=2, share=0.5, getloadavg=lambda: (2.9, 0.0, 0.0))
    steady.sample()
    assert steady.warnings() == []  # its own 2 threads are not other work


def test_a_quiet_machine_gives_no_load_warning_and_a_busy_one_is_named_before_it_starts():
    quiet = timing.LoadWatch(own_threads=2, cores=2, share=0.5, getloadavg=lambda: (0.9, 0.0, 0.0))
    with timing.watching(quiet):
        pass
    assert quiet.warnings() == []
    busy = timing.LoadWatch(own_threads=1, cores=2, share=0.5, getloadavg=lambda: (1.6, 0.0, 0.0))
    with timing.watching(busy):
        pass
    assert len(busy.warnings()) == 1 and busy.warnings()[0].startswith("load average 1.60 before the benchmark exceeds 50 % of the 2 cores")


def test_rounds_below_one_are_refused_naming_the_option(capsys):
    with pytest.raises(ValueError, match="--rounds must be at least 1"):
        timing.interleave({"a": lambda: None}, 0)
    assert main(["so3", "--rounds", "0", "--rotations", "10", "--images", "2", "--level", "0"]) == 1
    assert "--rounds must be at least 1" in capsys.readouterr().err


def test_every_speed_suite_takes_rounds():
    import argparse

    from equipose.bench.__main__ import SUITES

    for name, module in SUITES.items():
        if not getattr(module, "SPEED_SUITE", True):  # gpu-check runs the others; reductions measures stability
            continue
        p = argparse.ArgumentParser()
        module.add_arguments(p)
        assert p.parse_args(["--rounds", "7"]).rounds == 7, name


def test_the_cli_prints_the_warnings_under_the_table_and_in_the_json(monkeypatch, capsys):
    import equipose.bench.so3 as so3_bench

    def run(args):
        return {"figure": timing.summarize([1.0, 2.0, 3.0])}

    monkeypatch.setattr(so3_bench, "run", run)
    monkeypatch.setattr(so3_bench, "format_report", lambda r: "TABLE")
    monkeypatch.setattr(timing.os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert main(["so3"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == ["TABLE", "warning: 1 figure(s) not steady, run again with more --rounds on a quieter machine: "
                            "figure: rounds range -50 % to +50 % of the median (more than ±10 %)"]
    assert main(["so3", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["warnings"][0].startswith("figure: rounds range -50 %")
    assert "[equipose] warning: 1 figure(s) not steady" in captured.err
