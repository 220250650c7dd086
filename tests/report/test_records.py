"""Published tables survive a change of machine: the records under results/records/<table>/
rebuild the same table without runs/."""

import json
import os
import shutil

from equipose.report.__main__ import main as report

from .sweeps import metrics, sweep


def _two_sweeps(tmp_path):
    data = str(tmp_path / "data")  # where this machine keeps the data: recorded by the job, not by the records
    kw = {"data_dir": data, "rendered_set": {"root": f"{data}/modelnet10_synth_64", "test_models_per_class": 3}}
    base = sweep(tmp_path / "runs" / "cpu_early-mapper", [("spherical_dense", 0, metrics(20.0, asym=18.0)),
                                                        ("mlp", 0, metrics(40.0, asym=35.0)),
                                                        ("spherical_dense", 1, metrics(24.0, asym=22.5)),
                                                        ("mlp", 1, metrics(44.0, asym=39.0))],
                 key="model/mapper", command="experiment=cpu_early sweep=mapper", **kw)
    more = sweep(tmp_path / "runs" / "cpu_early-mapper-1a2b", [("spherical_dense", 2, metrics(28.0, asym=26.0))],
                 key="model/mapper", command="experiment=cpu_early sweep=mapper seed=2", start=9000.0, **kw)
    return base, more


def test_publish_then_delete_the_runs_then_rebuild_from_the_records_gives_the_same_table(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    base, more = _two_sweeps(tmp_path)
    out = tmp_path / "results"
    assert report([str(base), str(more), "--table", "mapper", "--out", str(out)]) == 0
    first = {ext: (out / f"mapper.{ext}").read_text() for ext in ("csv", "seeds.csv", "md")}
    records = out / "records" / "mapper"
    assert sorted(os.listdir(records)) == ["cpu_early-mapper", "cpu_early-mapper-1a2b"]
    assert sorted(os.listdir(records / "cpu_early-mapper" / "0")) == ["config.yaml", "metrics.json", "times.json"]
    for root, _, files in os.walk(records):  # no path of this machine in what is committed
        for f in files:
            assert str(tmp_path) not in open(os.path.join(root, f)).read()
    recorded = json.load(open(records / "cpu_early-mapper" / "0" / "metrics.json"))
    assert recorded["output_dir"] == "<output_dir>" and recorded["rendered_set"]["root"] == "<data_dir>/modelnet10_synth_64"
    shutil.rmtree(tmp_path / "runs")
    for ext in ("csv", "seeds.csv", "md", "png"):
        (out / f"mapper.{ext}").unlink()
    assert report(["--from-records", "--table", "mapper", "--out", str(out)]) == 0
    assert (out / "mapper.csv").read_text() == first["csv"]
    assert (out / "mapper.seeds.csv").read_text() == first["seeds.csv"]
    md = (out / "mapper.md").read_text()
    # the same provenance: commands, jobs, wall time (from the recorded run times), per-seed values
    keep = [line for line in first["md"].splitlines() if not line.startswith("- written")]
    assert [line for line in md.splitlines() if not line.startswith("- written")] == keep
    assert "0.33 h (20 min) summed over the jobs" in md  # 5 × 240 s
    assert "- written" in md and "--from-records --table mapper --out results" in md
    ran_in = json.load(open(records / "cpu_early-mapper" / "sweep.json"))["folder"]
    assert ran_in.endswith(os.path.join("runs", "cpu_early-mapper")), ran_in
    # a records folder published again beside a new sweep keeps the folder its sweep ran in
    assert report([str(records / "cpu_early-mapper"), str(records / "cpu_early-mapper-1a2b"), "--table", "mapper",
                   "--out", str(out)]) == 0
    assert json.load(open(records / "cpu_early-mapper" / "sweep.json"))["folder"] == ran_in


def test_the_rebuilt_table_keeps_the_published_order_of_folders_rows_and_commands(tmp_path, monkeypatch):
    """Published with the later-named folder first, its row (mlp) leads the table; the records
    rebuild the same CSV and the same commands in the same order, not in folder-name order."""
    monkeypatch.chdir(tmp_path)
    kw = {"key": "model/mapper", "data_dir": str(tmp_path / "data")}
    base = sweep(tmp_path / "runs" / "cpu_early-mapper-zz", [("mlp", 0, metrics(40.0, asym=35.0)),
                                                           ("spherical_dense", 0, metrics(20.0, asym=18.0))],
                 command="experiment=cpu_early sweep=mapper model/mapper=mlp,spherical_dense seed=0", **kw)
    more = sweep(tmp_path / "runs" / "cpu_early-mapper-aa", [("spherical_dense", 1, metrics(24.0, asym=22.5)),
                                                           ("mlp", 1, metrics(44.0, asym=39.0))],
                 command="experiment=cpu_early sweep=mapper model/mapper=spherical_dense,mlp seed=1", start=9000.0, **kw)
    out = tmp_path / "results"
    assert report([str(base), str(more), "--table", "mapper", "--out", str(out)]) == 0
    first = {ext: (out / f"mapper.{ext}").read_text() for ext in ("csv", "seeds.csv", "md")}
    assert first["csv"].splitlines()[1].startswith("mlp,")
    commands = [line for line in first["md"].splitlines() if line.startswith("- command:")]
    assert [c.split("seed=")[1].split()[0].rstrip("`") for c in commands] == ["0", "1"]
    positions = {n: json.load(open(out / "records" / "mapper" / n / "sweep.json"))["position"]
                 for n in ("cpu_early-mapper-zz", "cpu_early-mapper-aa")}
    assert positions == {"cpu_early-mapper-zz": 0, "cpu_early-mapper-aa": 1}
    shutil.rmtree(tmp_path / "runs")
    assert report(["--from-records", "--table", "mapper", "--out", str(out)]) == 0
    assert (out / "mapper.csv").read_text() == first["csv"]
    assert (out / "mapper.seeds.csv").read_text() == first["seeds.csv"]
    rebuilt = [line for line in (out / "mapper.md").read_text().splitlines() if line.startswith("- command:")]
    assert rebuilt == commands


def test_a_publish_command_whose_runs_are_gone_rebuilds_from_the_records(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    base, more = _two_sweeps(tmp_path)
    out = tmp_path / "results"
    assert report([str(base), str(more), "--table", "mapper", "--out", str(out)]) == 0
    csv_text = (out / "mapper.csv").read_text()
    shutil.rmtree(tmp_path / "runs")
    capsys.readouterr()
    assert report([str(base), str(more), "--table", "mapper", "--out", str(out)]) == 0
    assert "not on this machine; rebuilding mapper from" in capsys.readouterr().out
    assert (out / "mapper.csv").read_text() == csv_text


def test_the_seeds_csv_holds_every_metric_of_every_job(tmp_path, monkeypatch):
    import csv

    monkeypatch.chdir(tmp_path)
    base, more = _two_sweeps(tmp_path)
    assert report([str(base), str(more), "--table", "mapper", "--out", "results"]) == 0
    rows = list(csv.DictReader(open("results/mapper.seeds.csv")))
    assert [(r["setting"], r["seed"], r["job"]) for r in rows] == [  # the table's rows in order, each by seed
        ("spherical_dense", "0", "cpu_early-mapper/0"), ("spherical_dense", "1", "cpu_early-mapper/2"),
        ("spherical_dense", "2", "cpu_early-mapper-1a2b/0"), ("mlp", "0", "cpu_early-mapper/1"), ("mlp", "1", "cpu_early-mapper/3")]
    assert [float(r["asymmetric median"]) for r in rows] == [18.0, 22.5, 26.0, 35.0, 39.0]
    assert [float(r["median"]) for r in rows] == [20.0, 24.0, 28.0, 40.0, 44.0]
    table = {r["setting"]: r for r in csv.DictReader(open("results/mapper.csv")) if r["source"] == "ours"}
    assert float(table["spherical_dense"]["asymmetric median_mean"]) == (18.0 + 22.5 + 26.0) / 3


def test_a_job_folder_recorded_under_another_checkout_is_scrubbed_too():
    """A job that ran from another checkout (or through a link) recorded its folder as it saw
    it; the record holds <output_dir>, not that machine path."""
    from equipose.report.records import _scrub

    seen = os.path.join(os.sep, "elsewhere", "checkout", "runs", "train", "multirun", "s", "1")
    text = json.dumps({"output_dir": seen, "note": f"checkpoint at {seen}/checkpoints/last.ckpt"})
    out = json.loads(_scrub(text, os.path.join("runs", "train", "multirun", "s", "1")))
    assert out == {"output_dir": "<output_dir>", "note": "checkpoint at <output_dir>/checkpoints/last.ckpt"}


def test_a_path_under_the_checkout_a_job_ran_from_is_scrubbed_to_the_root():
    """An evaluation job run from another checkout records the checkpoint it read as an absolute
    path there; the record holds <root_dir>/..., the path relative to that checkout."""
    from equipose.report.records import _scrub

    checkout = os.path.join(os.sep, "elsewhere", "checkout")
    seen = os.path.join(checkout, "runs", "eval", "multirun", "g", "2")
    ckpt = os.path.join(checkout, "runs", "train", "multirun", "t", "2", "checkpoints", "last.ckpt")
    text = json.dumps({"output_dir": seen, "ckpt_path": ckpt, "other": os.path.join(os.sep, "elsewhere", "x")})
    out = json.loads(_scrub(text, os.path.join("runs", "eval", "multirun", "g", "2")))
    assert out["output_dir"] == "<output_dir>"
    assert out["ckpt_path"] == "<root_dir>/runs/train/multirun/t/2/checkpoints/last.ckpt"
    assert out["other"] == os.path.join(os.sep, "elsewhere", "x")  # outside the checkout: left as it is
    # a job folder read where it was recorded: no root beyond the working directory's
    here = os.path.abspath(os.path.join("runs", "eval", "multirun", "g", "2"))
    text = json.dumps({"output_dir": here, "ckpt_path": os.path.abspath("runs/t/last.ckpt")})
    assert json.loads(_scrub(text, here)) == {"output_dir": "<output_dir>", "ckpt_path": "<root_dir>/runs/t/last.ckpt"}


def test_the_committed_records_hold_no_absolute_path():
    """What results/ commits names no folder of the machine that made it: every string in every
    record (metrics.json, failed.json, sweep.json, times.json, config.yaml) is free of absolute
    paths (they read <output_dir>, <root_dir>, ...)."""
    import glob

    import yaml

    def strings(o):
        if isinstance(o, dict):
            for v in o.values():
                yield from strings(v)
        elif isinstance(o, list):
            for v in o:
                yield from strings(v)
        elif isinstance(o, str):
            yield o

    files = glob.glob("results/**/records/**/*.json", recursive=True) + glob.glob("results/**/records/**/config.yaml", recursive=True)
    assert files, "no committed records under results/"
    for f in files:
        data = json.load(open(f)) if f.endswith(".json") else yaml.safe_load(open(f))
        absolute = [s for s in strings(data) if s.startswith(os.sep) or f"={os.sep}" in s]
        assert not absolute, f"{f}: {absolute[:3]}"


def test_a_records_folder_without_its_sweep_json_is_refused_not_dropped(tmp_path, monkeypatch, capsys):
    """Its jobs would leave the rebuilt table silently (other seeds, other means): the rebuild names it."""
    monkeypatch.chdir(tmp_path)
    base, more = _two_sweeps(tmp_path)
    out = tmp_path / "results"
    assert report([str(base), str(more), "--table", "mapper", "--out", str(out)]) == 0
    csv_before = (out / "mapper.csv").read_text()
    (out / "records" / "mapper" / "cpu_early-mapper-1a2b" / "sweep.json").unlink()
    assert report(["--from-records", "--table", "mapper", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "cpu_early-mapper-1a2b has no sweep.json" in err and "git checkout" in err
    assert (out / "mapper.csv").read_text() == csv_before  # nothing rewritten


def test_publishing_over_another_sweeps_records_is_refused_without_replace(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    base, more = _two_sweeps(tmp_path)
    out = tmp_path / "results"
    assert report([str(base), "--table", "mapper", "--out", str(out)]) == 0
    md_before = (out / "mapper.md").read_text()
    assert report([str(more), "--table", "mapper", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "records/mapper/cpu_early-mapper: records of mapper published from another sweep" in err and "--replace" in err
    assert (out / "mapper.md").read_text() == md_before and (out / "records" / "mapper" / "cpu_early-mapper").is_dir()
    # both folders pool; --replace replaces
    assert report([str(base), str(more), "--table", "mapper", "--out", str(out)]) == 0
    assert report([str(more), "--table", "mapper", "--out", str(out), "--replace"]) == 0
    assert sorted(os.listdir(out / "records" / "mapper")) == ["cpu_early-mapper-1a2b"]
