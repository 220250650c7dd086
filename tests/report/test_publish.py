"""A published table: its provenance, pooled sweeps, rows in order."""

import csv

from equipose.report.__main__ import main as report
from equipose.report.load import load_jobs
from equipose.report.rows import aggregate

from .jobs import job, metrics_of, write_sweep


def test_the_published_command_leaves_out_where_the_machine_kept_data_and_runs(tmp_path):
    from equipose.report.publish import sweep_command

    (tmp_path / "multirun.yaml").write_text("task: train\nhydra:\n  overrides:\n    task:\n    - experiment=cpu_early\n"
                                            "    - paths.log_dir=/somewhere/runs\n    - +paths.extra=x\n    - sweep=loss\n"
                                            "    - loss.delta=0.5\n")
    assert sweep_command(str(tmp_path)) == "python train.py -m experiment=cpu_early sweep=loss loss.delta=0.5"


def test_publish_writes_the_table_its_provenance_and_a_figure_of_the_same_numbers(tmp_path):
    from equipose.report.publish import publish

    sweep = tmp_path / "runs" / "cpu_early-methods"
    write_sweep(sweep, [("ours", 0, metrics_of(20.0, 0.3, 18.0)), ("fisher", 0, metrics_of(40.0, 0.1, 35.0)),
                   ("ours", 1, metrics_of(24.0, 0.4, 22.0)), ("fisher", 1, metrics_of(44.0, 0.1, 39.0))])
    paths = publish(str(sweep), "methods", str(tmp_path / "results"))
    md = open(paths["md"]).read()
    assert "- command: `python train.py -m experiment=cpu_early sweep=methods`" in md
    assert "abc123def456" in md and "seeds [0, 1]" in md and "4 finished of 4" in md
    assert "0.27 h (16 min) summed over the jobs" in md  # 4 × 240 s
    assert "| ours | ours | 2/2 | 0.3500 ± 0.0707 |" in md and "| asymmetric Acc@30 | asymmetric median |" in md
    assert "| ours (ResNet-50) | paper | | 0.4220 | 0.6400 | 0.7440 | 0.7590 | 0.7670 | 15.10° | n/a | n/a |" in md
    assert "- ours: seed 0: 18.000, seed 1: 22.000" in md
    table = {r["setting"] + "/" + r["source"]: r for r in csv.DictReader(open(paths["csv"]))}
    assert float(table["fisher/ours"]["asymmetric median_mean"]) == 37.0 and table["fisher/ours"]["seeds"] == "0 1"


def test_a_table_pools_a_sweep_and_the_sweep_that_added_seeds_to_some_rows(tmp_path):
    from equipose.report.load import load_folders
    from equipose.report.publish import publish

    base, more = tmp_path / "cpu_early-methods", tmp_path / "cpu_early-methods-1a2b3c4d"
    write_sweep(base, [("ours", 0, metrics_of(20.0)), ("fisher", 0, metrics_of(40.0)), ("ours", 1, metrics_of(24.0)), ("fisher", 1, metrics_of(44.0))])
    write_sweep(more, [("ours", 2, metrics_of(28.0))])
    (more / "multirun.yaml").write_text("task: train\nhydra:\n  overrides:\n    task:\n    - experiment=cpu_early\n"
                                        "    - sweep=methods\n    - method=ours\n    - seed=2\n    - paths.log_dir=/somewhere\n")
    rows = {r.setting: r for r in aggregate(load_folders([str(base), str(more)]))}
    assert rows[("method=ours",)].seeds == [0, 1, 2] and rows[("method=ours",)].mean_std("median_deg")[0] == 24.0
    assert rows[("method=fisher",)].seeds == [0, 1]
    md = open(publish([str(base), str(more)], "methods", str(tmp_path / "results"))["md"]).read()
    assert "- command: `python train.py -m experiment=cpu_early sweep=methods`" in md
    assert "- command: `python train.py -m experiment=cpu_early sweep=methods method=ours seed=2`" in md
    assert "5 finished of 5, seeds [0, 1, 2]" in md and "| ours | ours | 3/3 |" in md
    # each sweep's own span (job n runs from 1000 + 300 n to 1240 + 300 n): 1140 s and 240 s
    assert "0.32 h (19 min) from the first start to the last end of cpu_early-methods; " \
           "0.07 h (4 min) from the first start to the last end of cpu_early-methods-1a2b3c4d" in md
    assert "- ours: seed 0: 20.000, seed 1: 24.000, seed 2: 28.000" in md  # the figure's metric: median (no asymmetric here)
    assert report([str(base), str(more), "--table", "methods"]) == 0
    assert "| ours | ours | 3/3 |" in (base / "report.md").read_text()


def test_fewshot_rows_name_their_method_and_the_curves_are_the_means_per_method(tmp_path):
    from equipose.report.figures import fewshot_curve
    from equipose.report.paper_tables import PAPER_TABLES
    from equipose.report.publish import _curves, publish

    key = "dataset.datamodule.views_per_model"
    jobs = [(10, "ours", 0, 60.0), (10, "i2s", 0, 50.0), (3, "ours", 0, 120.0), (3, "i2s", 0, 125.0), (3, "ours", 1, 110.0)]
    for n, (views, method, seed, med) in enumerate(jobs):
        job(tmp_path / "s", n, [f"seed={seed}", f"{key}={views}", "experiment=cpu_early", "sweep=fewshot", f"method={method}"],
             metrics_of(med))
    md = open(publish(str(tmp_path / "s"), "fewshot", str(tmp_path / "results"))["md"]).read()
    order = [line.split(" | ")[0][2:] for line in md.splitlines() if line.startswith("| ") and " | ours | " in line]
    assert order == ["3 (i2s)", "3 (ours)", "10 (i2s)", "10 (ours)"]  # by views (3 before 10), then method
    assert "| 3 (ours) | ours | 2/2 | " in md and "115.00° ± 7.07 |" in md
    rows = aggregate(load_jobs(str(tmp_path / "s")))
    curves = _curves(rows, key, PAPER_TABLES["fewshot"]["series"])
    fig = fewshot_curve(curves, [("median", "median_deg")], "t", str(tmp_path / "f.png"))
    lines = {c.get_label(): (list(c.lines[0].get_xdata()), list(c.lines[0].get_ydata())) for c in fig.axes[0].containers}
    assert lines == {"ours": ([3.0, 10.0], [115.0, 60.0]), "i2s": ([3.0, 10.0], [125.0, 50.0])}
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["3", "10"]  # the swept views label the axis


def test_a_table_names_the_jobs_that_were_restarted_and_where(tmp_path):
    import json

    from equipose.report.publish import publish

    sweep = tmp_path / "runs" / "cpu_early-methods"
    write_sweep(sweep, [("ours", 0, metrics_of(20.0, 0.3, 18.0)), ("fisher", 0, metrics_of(40.0, 0.1, 35.0))])
    record = sweep / "1" / "metrics.json"
    data = json.loads(record.read_text())
    record.write_text(json.dumps({**data, "resumed": [{"global_step": 5625, "epoch": 4, "git_commit": "f9bf471aaaaabbbb"}]}))
    md = open(publish(str(sweep), "methods", str(tmp_path / "results"))["md"]).read()
    restarted = [line for line in md.splitlines() if line.startswith("- restarted:")]
    assert restarted == ["- restarted: job 1 (method=fisher seed=0) from step 5625 (epoch 4, code f9bf471aaaaa)"]


def test_a_row_whose_only_job_is_running_says_so_among_the_per_seed_values(tmp_path):
    import json

    from equipose.platform.outputs import RunLock
    from equipose.report.publish import publish

    sweep = tmp_path / "runs" / "cpu_early-methods"
    write_sweep(sweep, [("ours", 0, metrics_of(20.0, 0.3, 18.0)), ("fisher", 0, metrics_of(40.0, 0.1, 35.0))])
    running = sweep / "1"  # fisher's job, started again: its record has no test metrics yet
    (running / "metrics.json").write_text(json.dumps({"overrides": ["method=fisher", "seed=0"], "val": {"median_deg": 50.0}}))
    with RunLock(str(running)):
        md = open(publish(str(sweep), "methods", str(tmp_path / "results"), records=False)["md"]).read()
    assert "| fisher | ours | 0/1 (1 running) |" in md
    assert "- ours: seed 0: 18.000\n- fisher: no finished job yet" in md


def test_a_job_copied_from_a_run_of_the_same_settings_is_named_with_that_run(tmp_path):
    from equipose.report.publish import publish

    from .sweeps import metrics, sweep

    jobs = [("ours", 0, metrics(20.0)), ("fisher", 0, metrics(40.0))]
    folder = sweep(tmp_path / "runs" / "cpu_tier-methods", jobs,
                   shared_from=lambda n, value, seed: "train/multirun/cpu_tier-seeds/0" if value == "ours" else None)
    md = open(publish(str(folder), "methods", str(tmp_path / "results"), records=False)["md"]).read()
    shared = [line for line in md.splitlines() if line.startswith("- shared: ")]
    assert shared == ["- shared: job 0 (method=ours seed=0 paths.data_dir=/x) is the run of train/multirun/cpu_tier-seeds/0 "
                      "(the same settings)"]


def test_a_sweeps_span_is_of_the_jobs_it_trained_not_of_the_runs_it_shares(tmp_path):
    """A shared job keeps the run time of the run it copies (summed into the rows' wall time),
    but the sweep's first-start-to-last-end is of its own trainings."""
    import json

    from equipose.report.publish import publish

    sweep = tmp_path / "cpu_early-methods"
    write_sweep(sweep, [("ours", 0, metrics_of(20.0)), ("fisher", 0, metrics_of(40.0)), ("ipdf", 0, metrics_of(50.0))])
    shared = sweep / "0"
    (shared / "metrics.json").write_text(json.dumps({**json.loads((shared / "metrics.json").read_text()),
                                                     "shared_from": "train/multirun/cpu_early-seeds/0"}))
    (shared / "times.json").write_text(json.dumps({"start": 0.0, "end": 240.0}))  # trained long before
    md = open(publish(str(sweep), "methods", str(tmp_path / "results"), records=False)["md"]).read()
    # 3 × 240 s: the shared run's time is the row's cost, and the line says how much of it is shared
    assert "0.20 h (12 min) summed over the jobs (0.07 h (4 min) of it in 1 shared job, the run time of the " \
           "run it copies); " in md
    # jobs 1 and 2 run from 1300 to 1840 s: 540 s (with the shared run's times: 1840 s)
    assert "; 0.15 h (9 min) from the first start to the last end; " in md


def test_a_copy_of_the_tables_own_record_is_not_counted_as_shared_time(tmp_path):
    """A job copied from this table's own published record (``shared_record`` naming the table:
    a fresh clone re-publishing it) is the table's own run: neither a "shared:" line nor shared
    wall time; a copy of another table's run is both."""
    import json

    from equipose.report.publish import publish

    sweep = tmp_path / "cpu_early-methods"
    write_sweep(sweep, [("ours", 0, metrics_of(20.0)), ("fisher", 0, metrics_of(40.0)), ("ipdf", 0, metrics_of(50.0))])
    for job, origin in (("0", "seeds/cpu_early-seeds/0"), ("1", "methods/cpu_early-methods/1")):
        path = sweep / job / "metrics.json"
        path.write_text(json.dumps({**json.loads(path.read_text()), "shared_from": f"../results/records/{origin}",
                                    "shared_record": origin}))
        (sweep / job / "times.json").write_text(json.dumps({"start": 0.0, "end": 240.0}))  # the copied run's times
    md = open(publish(str(sweep), "methods", str(tmp_path / "results"), records=False)["md"]).read()
    assert "0.20 h (12 min) summed over the jobs (0.07 h (4 min) of it in 1 shared job, the run time of the run it " \
           "copies)" in md
    assert [line for line in md.splitlines() if line.startswith("- shared:")] == [
        "- shared: job 0 (method=ours seed=0) is the run of ../results/records/seeds/cpu_early-seeds/0 (the same settings)"]


def test_a_table_of_a_stand_in_says_so_in_its_header(tmp_path):
    from equipose.report.publish import publish

    from .sweeps import metrics, sweep

    label = "pascal (stand-in: pascal3d-synth)"
    stand_in = sweep(tmp_path / "s", [(m, s, metrics(20.0 + s)) for m in ("ours", "i2s") for s in range(2)],
                     data={"dataset": "pascal", "stand_in": True, "label": label, "rendered": "pascal3d-synth"})
    paths = publish([str(stand_in)], "pascal_methods", str(tmp_path / "out"), records=False)
    assert f"- data: {label} (4 jobs), a rendered stand-in, not the release" in open(paths["md"]).read().splitlines()
    release = sweep(tmp_path / "r", [(m, s, metrics(20.0 + s)) for m in ("ours", "i2s") for s in range(2)],
                    data={"dataset": "pascal", "stand_in": False, "label": "pascal", "rendered": None})
    paths = publish([str(release)], "pascal_methods", str(tmp_path / "out2"), records=False)
    assert not any(line.startswith("- data:") for line in open(paths["md"]).read().splitlines())
