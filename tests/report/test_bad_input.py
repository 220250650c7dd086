"""Bad input to python -m equipose.report: one line naming the file, key or option (exit 2, no
traceback), or a correct table with a note — never silent garbage."""

import json

import pytest

from equipose.report.__main__ import main as report

from .sweeps import config, metrics, sweep


def _one_line(capsys, *needles):
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for n in needles:
        assert n in err, err
    return err


def test_a_truncated_metrics_json_is_named(tmp_path, capsys):
    folder = sweep(tmp_path / "s", [("ours", 0, metrics(20.0)), ("ours", 1, metrics(22.0))])
    path = folder / "1" / "metrics.json"
    path.write_text(path.read_text()[:40])
    assert report([str(folder), "--table", "methods"]) == 2
    _one_line(capsys, f"{path} is not valid JSON", "re-run that job")


def test_an_empty_or_missing_folder_is_one_line(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert report([str(tmp_path / "empty")]) == 2
    _one_line(capsys, "no job folder with metrics.json or failed.json under", "empty")
    assert report([str(tmp_path / "nowhere"), "--table", "loss", "--out", str(tmp_path / "results")]) == 2
    _one_line(capsys, "nowhere does not exist")


def test_a_folder_it_cannot_write_is_one_line(tmp_path, capsys):
    folder = sweep(tmp_path / "s", [("ours", 0, metrics(20.0))])
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert report([str(folder), "--table", "methods", "--out", str(blocker / "results")]) == 2
    _one_line(capsys, "cannot write", "a-file", "pass --out a folder you can write")
    assert report([str(folder), "--csv", str(blocker / "r.csv")]) == 2
    _one_line(capsys, "cannot write", "--csv PATH")


def test_one_setting_and_seed_in_two_folders_is_one_line(tmp_path, capsys):
    a = sweep(tmp_path / "a", [("ours", 0, metrics(20.0))])
    b = sweep(tmp_path / "b", [("ours", 0, metrics(21.0))])
    assert report([str(a), str(b), "--table", "methods"]) == 2
    _one_line(capsys, "seed 0 of the setting method=ours is in both", "a/0", "b/0")


def test_a_nan_median_reads_n_a_with_a_note_naming_the_job_and_metric(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    folder = sweep(tmp_path / "s", [("mse", 0, metrics(20.0, asym=18.0)), ("mse", 1, metrics(22.0, asym=float("nan")))],
                   key="loss", command="experiment=cpu_early sweep=loss")
    assert report([str(folder), "--table", "loss", "--out", "results"]) == 0
    md = (tmp_path / "results" / "loss.md").read_text()
    row = next(line for line in md.splitlines() if line.startswith("| mse | ours |"))
    assert row.endswith("| n/a |") and "21.00° ± 1.41" in row  # the all-class median is still 20 and 22
    assert "- asymmetric median of the row mse is n/a: job s/1 (seed 1) recorded asymmetric/median_deg = nan in its metrics.json." in md


def test_two_recipes_refuse_to_pool_naming_the_differing_keys(tmp_path, capsys):
    a = sweep(tmp_path / "cpu_early-methods", [("ours", 0, metrics(20.0)), ("i2s", 0, metrics(30.0))])
    b = sweep(tmp_path / "cpu_early-methods-x", [("ours", 1, metrics(21.0))],
              config=lambda n, v, s: {**_cfg(a, 0), "seed": s, "image_size": 96,
                                      "dataset": {"name": "modelnet10_synth", "datamodule": {"seed": s, "render": {"models_version": 2}}}})
    assert report([str(a), str(b), "--table", "methods"]) == 2
    _one_line(capsys, "ran different recipes", "dataset.datamodule.render.models_version: (absent or its default) against 2",
               "image_size: (absent or its default) against 96", "cpu_early-methods-x")
    # the same recipe at another seed pools (the seed and what follows it are not a recipe)
    c = sweep(tmp_path / "cpu_early-methods-y", [("ours", 1, metrics(21.0))])
    assert report([str(a), str(c), "--table", "methods"]) == 0


def test_sweeps_of_other_rows_pool_though_a_row_brings_options_of_its_own(tmp_path, capsys):
    """Two folders that share no row (ours and i2s, then fisher and laplace) are compared on the
    keys both hold: a density head's own options (absent from the Wigner rows) are not a recipe,
    a value both hold and differ in is."""
    a = sweep(tmp_path / "cpu_early-methods", [("ours", 0, metrics(20.0)), ("i2s", 0, metrics(30.0))])
    heads = lambda n, v, s: {**config("method", v, s), "model": {"head_options": {"hidden": 256}}}  # noqa: E731
    b = sweep(tmp_path / "cpu_early-methods-x", [("fisher", 0, metrics(40.0)), ("laplace", 0, metrics(41.0))], config=heads)
    assert report([str(a), str(b), "--table", "methods"]) == 0
    c = sweep(tmp_path / "cpu_early-methods-y", [("fisher", 1, metrics(40.0)), ("laplace", 1, metrics(41.0))],
              config=lambda n, v, s: {**heads(n, v, s), "image_size": 96})
    capsys.readouterr()
    d = sweep(tmp_path / "cpu_early-methods-z", [("ours", 1, metrics(20.0))],
              config=lambda n, v, s: {**config("method", v, s), "image_size": 64})
    assert report([str(d), str(c), "--table", "methods"]) == 2
    _one_line(capsys, "ran different recipes", "image_size: 64 against 96")


def test_sweeps_of_other_rows_pool_though_a_rows_setting_changes_a_value_both_hold(tmp_path, capsys):
    """A method's own config group may change a key every row holds (IPDF's ``loss.samples``
    1024 against the nll loss's 4096): composing both rows from the same overrides shows it is the
    setting's, so two folders that share no row pool; a recipe key they differ in is refused."""
    from equipose.platform.compose import compose_config

    base = ["experiment=cpu_tier_symsol1", "sweep=methods", "threads=1"]
    real = lambda n, v, s: compose_config([*base, f"method={v}", f"seed={s}"])  # noqa: E731
    recorded = {"command": " ".join(base), "config": real,  # the jobs' overrides, as train.py -m records them
                "overrides": lambda n, v, s: [f"method={v}", f"seed={s}", *base]}
    ours = sweep(tmp_path / "cpu_tier_symsol1-methods", [("ours", 0, metrics(20.0)), ("fisher", 0, metrics(30.0))], **recorded)
    ipdf = sweep(tmp_path / "cpu_tier_symsol1-methods-x", [("ipdf", 0, metrics(40.0))], **recorded)
    assert _cfg(ours, 1)["loss"]["samples"] != _cfg(ipdf, 0)["loss"]["samples"]  # a value both hold, and differ in
    assert report([str(ours), str(ipdf), "--table", "symsol1_methods", "--out", str(tmp_path / "r")]) == 0
    longer = sweep(tmp_path / "cpu_tier_symsol1-methods-y", [("ipdf", 1, metrics(40.0))],
                   **{**recorded, "config": lambda n, v, s: {**real(n, v, s), "trainer": {**real(n, v, s)["trainer"], "max_epochs": 9}}})
    capsys.readouterr()
    assert report([str(ours), str(longer), "--table", "symsol1_methods", "--out", str(tmp_path / "r")]) == 2
    _one_line(capsys, "ran different recipes", "trainer.max_epochs: 7 against 9")


def test_a_table_with_a_series_pools_one_folder_per_series_value(tmp_path, capsys):
    """The few-shot table's rows are (views, method): a sweep of ours and one of i2s share no row,
    and what ``method=i2s`` sets (its head, its loss) is the row's setting, not a recipe — composed
    with both of the row's overrides, not the table's key alone; a recipe key is still refused."""
    from equipose.platform.compose import compose_config

    base = ["experiment=cpu_tier", "sweep=fewshot", "threads=1"]

    def recorded(method, **change):
        def real(n, v, s):
            cfg = compose_config([*base, f"dataset.datamodule.views_per_model={v}", f"method={method}", f"seed={s}"])
            return {**cfg, **change}
        return {"key": "dataset.datamodule.views_per_model", "command": " ".join(base), "config": real,
                "overrides": lambda n, v, s: [f"dataset.datamodule.views_per_model={v}", f"method={method}", f"seed={s}", *base]}

    ours = sweep(tmp_path / "cpu_tier-fewshot-a", [(3, 0, metrics(90.0, asym=90.0)), (5, 0, metrics(70.0, asym=70.0))],
                 **recorded("ours"))
    i2s = sweep(tmp_path / "cpu_tier-fewshot-b", [(3, 0, metrics(120.0, asym=120.0)), (5, 0, metrics(99.0, asym=99.0))],
                **recorded("i2s"))
    assert _cfg(ours, 0)["loss"]["name"] != _cfg(i2s, 0)["loss"]["name"]  # a value both hold, set by the row
    assert report([str(ours), str(i2s), "--table", "fewshot", "--out", str(tmp_path / "r")]) == 0
    assert "| 3 (i2s) | ours | 1/1 |" in (tmp_path / "r" / "fewshot.md").read_text()
    larger = sweep(tmp_path / "cpu_tier-fewshot-c", [(3, 1, metrics(120.0, asym=120.0))], **recorded("i2s", image_size=96))
    capsys.readouterr()
    assert report([str(ours), str(larger), "--table", "fewshot", "--out", str(tmp_path / "r2")]) == 2
    _one_line(capsys, "ran different recipes", "image_size: 64 against 96")


def _cfg(folder, n):
    return json.loads((folder / str(n) / "metrics.json").read_text())["config"]


def test_two_rows_of_one_label_are_refused_naming_their_overrides(tmp_path, capsys):
    folder = sweep(tmp_path / "s", [("ours", 0, metrics(20.0))])
    other = tmp_path / "s" / "1"
    other.mkdir()
    data = json.loads((folder / "0" / "metrics.json").read_text())
    (other / "metrics.json").write_text(json.dumps({**data, "overrides": ["method=ours", "seed=0", "experiment=demo"]}))
    assert report([str(folder), "--table", "methods", "--out", str(tmp_path / "results")]) == 2
    _one_line(capsys, "two rows would both read 'ours'", "experiment=demo")


def test_two_data_fingerprints_refuse_to_pool_unless_allowed_and_an_unknown_one_pools(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    prints = {0: "aaaa1111", 1: "bbbb2222", 2: None}
    record = {"data_fingerprint": lambda n, v, s: prints[n],
              "environment": lambda n, v, s: {"torch": "2.5.1", "cpu": "Xeon", "simd": "AVX2" if n else "AVX512F", "threads": 2}}
    folder = sweep(tmp_path / "s", [("mse", 0, metrics(20.0)), ("mse", 1, metrics(22.0)), ("mse", 2, metrics(24.0))],
                   key="loss", command="experiment=cpu_early sweep=loss", **record)
    assert report([str(folder), "--table", "loss", "--out", "results"]) == 2
    _one_line(capsys, "2 different data sets", "aaaa1111", "bbbb2222", "--allow-mixed-data")
    assert report([str(folder), "--table", "loss", "--out", "results", "--allow-mixed-data"]) == 0
    md = (tmp_path / "results" / "loss.md").read_text()
    assert "- environment: cpu Xeon, simd AVX512F, threads 2, torch 2.5.1 (1 job)" in md
    assert "- environment: cpu Xeon, simd AVX2, threads 2, torch 2.5.1 (2 jobs)" in md


def test_records_without_a_fingerprint_pool_with_any(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    folder = sweep(tmp_path / "s", [("mse", 0, metrics(20.0)), ("mse", 1, metrics(22.0))], key="loss",
                   command="experiment=cpu_early sweep=loss", data_fingerprint=lambda n, v, s: "aaaa1111" if n else None)
    assert report([str(folder), "--table", "loss", "--out", "results"]) == 0
    assert "- environment: not recorded (2 jobs)" in (tmp_path / "results" / "loss.md").read_text()


@pytest.mark.parametrize("argv", [["--from-records", "--table", "loss", "--out", "results"], ["--readme", "nowhere"]])
def test_nothing_to_rebuild_from_is_one_line(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    assert report(argv) == 2
    _one_line(capsys, "no records of the table loss" if "--from-records" in argv else "README.template.md cannot be read")


def test_csv_path_writes_the_csv_and_its_markdown_there_and_nothing_into_the_sweep_folder(tmp_path, capsys):
    """The fix the cannot-write message names (--csv PATH somewhere writable) works for a sweep
    folder that cannot be written: nothing is written into it."""
    folder = sweep(tmp_path / "s", [("ours", 0, metrics(20.0)), ("ours", 1, metrics(22.0))])
    before = sorted(p.name for p in folder.iterdir())
    target = tmp_path / "elsewhere" / "methods.csv"
    target.parent.mkdir()
    assert report([str(folder), "--table", "methods", "--csv", str(target)]) == 0
    assert sorted(p.name for p in folder.iterdir()) == before
    printed = capsys.readouterr().out
    assert (tmp_path / "elsewhere" / "methods.md").read_text() == printed  # the table it printed
    assert target.read_text().splitlines()[0].startswith("setting,")


def test_csv_onto_a_published_table_is_refused_as_out_is(tmp_path, capsys):
    folder = sweep(tmp_path / "s", [("ours", 0, metrics(20.0)), ("ours", 1, metrics(22.0))])
    out = tmp_path / "results"
    assert report([str(folder), "--table", "methods", "--out", str(out)]) == 0
    capsys.readouterr()
    published = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    other = sweep(tmp_path / "t", [("ours", 0, metrics(40.0)), ("ours", 1, metrics(42.0))])
    assert report([str(other), "--table", "methods", "--csv", str(out / "methods.csv")]) == 2
    _one_line(capsys, "is a published table", "methods.seeds.csv", "--out")
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == published  # nothing replaced
