import csv
import json

import pytest

from equipose.report.__main__ import main as report
from equipose.report.aggregate import aggregate, format_markdown, load_jobs
from equipose.report.errors import ReportError


def _job(folder, n, overrides, test=None, failed=False):
    d = folder / str(n)
    d.mkdir(parents=True)
    if failed:
        (d / "failed.json").write_text(json.dumps({"error": "boom", "overrides": overrides}))
    else:
        (d / "metrics.json").write_text(json.dumps({"overrides": overrides, "test": test or {}}))


def test_mean_and_std_over_seeds_with_paper_rows(tmp_path):
    for n, (head, seed, med) in enumerate([("wigner", 0, 20.0), ("wigner", 1, 24.0), ("euler", 0, 130.0)]):
        _job(tmp_path, n, [f"model/head={head}", f"seed={seed}", "paths.data_dir=/x"],
             {"acc15": 0.6 + seed * 0.02, "acc30": 0.7, "median_deg": med})
    _job(tmp_path, 3, ["model/head=rot6d", "seed=0"], failed=True)
    rows = {r["setting"]: r for r in aggregate(load_jobs(str(tmp_path)))}
    w = rows[("model/head=wigner",)]
    assert w["done"] == 2 and w["median_deg"] == (22.0, pytest.approx(2 ** 0.5 * 2))
    assert rows[("model/head=rot6d",)]["failed"] == 1
    text = format_markdown(list(rows.values()), "parametrization")
    assert text.splitlines()[2] == "| setting | source | jobs | Acc@3 | Acc@5 | Acc@10 | Acc@15 | Acc@30 | median |"
    assert "| wigner | ours | 2/2 | n/a | n/a | n/a | 0.6100 ± 0.0141 | 0.7000 ± 0.0000 | 22.00° ± 2.83 |" in text
    assert "| wigner | paper | | n/a | n/a | n/a | 0.6807 | 0.6956 | 22.27° |" in text
    assert report([str(tmp_path), "--table", "parametrization"]) == 0 and (tmp_path / "report.csv").is_file()


def test_missing_folder(tmp_path):
    with pytest.raises(ReportError, match="none does not exist"):
        load_jobs(str(tmp_path / "none"))
    with pytest.raises(ReportError, match="no job folder with metrics.json or failed.json under"):
        load_jobs(str(tmp_path))


def test_symsol_table_has_log_likelihood_columns_per_shape(tmp_path):
    for n, (loss, tet) in enumerate([("mse", 2.0), ("dist", 4.0)]):
        test = {"loglik": tet / 2, "per_class/tet/loglik": tet, "per_class/cube/loglik": 1.0, "acc15": 0.1}
        _job(tmp_path, n, [f"loss={loss}", "experiment=symsol1"], test)
    text = format_markdown(aggregate(load_jobs(str(tmp_path))), "symsol1")
    header = text.splitlines()[2]
    assert header == "| setting | source | jobs | avg | cone | cyl | tet | cube | icosa |"
    assert "| mse | ours | 1/1 | 1.00 | n/a | n/a | 2.00 | 1.00 | n/a |" in text  # one seed: no std
    assert "| joint | paper | | 4.11 | 4.43 | 3.76 | 5.59 | 3.93 | 2.85 |" in text
    assert report([str(tmp_path), "--table", "symsol1"]) == 0
    assert (tmp_path / "report.csv").read_text().splitlines()[0].startswith("setting,source,jobs_done,jobs,seeds,avg_mean,avg_std,cone_mean")


def test_fewshot_table_has_no_reference_rows(tmp_path):
    _job(tmp_path, 0, ["dataset.datamodule.views_per_model=3"], {"acc15": 0.5, "acc30": 0.6, "median_deg": 30.0})
    text = format_markdown(aggregate(load_jobs(str(tmp_path))), "fewshot")
    assert "| 3 | ours | 1/1 | n/a | n/a | n/a | 0.5000 | 0.6000 | 30.00° |" in text
    assert "| paper |" not in text


def _sweep(folder, rows):
    """A finished multirun: multirun.yaml, and per job .hydra/config.yaml (start) and metrics.json (end)."""
    import os

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "multirun.yaml").write_text("task: train\nhydra:\n  overrides:\n    task:\n    - experiment=cpu_bench\n    - sweep=methods\n")
    for n, (method, seed, test) in enumerate(rows):
        _job(folder, n, [f"method={method}", f"seed={seed}"], test)
        d = folder / str(n)
        (d / ".hydra").mkdir()
        (d / ".hydra" / "config.yaml").write_text("{}")
        os.utime(d / ".hydra" / "config.yaml", (1000.0 + 300 * n, 1000.0 + 300 * n))
        os.utime(d / "metrics.json", (1240.0 + 300 * n, 1240.0 + 300 * n))  # each job 240 s
        data = json.loads((d / "metrics.json").read_text())
        (d / "metrics.json").write_text(json.dumps({**data, "git_commit": "abc123def4567890", "seed": seed}))
        os.utime(d / "metrics.json", (1240.0 + 300 * n, 1240.0 + 300 * n))


def test_the_published_command_leaves_out_where_the_machine_kept_data_and_runs(tmp_path):
    from equipose.report.publish import sweep_command

    (tmp_path / "multirun.yaml").write_text("task: train\nhydra:\n  overrides:\n    task:\n    - experiment=cpu_bench\n"
                                            "    - paths.log_dir=/somewhere/runs\n    - +paths.extra=x\n    - sweep=loss\n"
                                            "    - loss.delta=0.5\n")
    assert sweep_command(str(tmp_path)) == "python train.py -m experiment=cpu_bench sweep=loss loss.delta=0.5"


def test_the_levers_table_gives_each_row_its_minutes_per_run(tmp_path):
    import os

    for n, (lever, seconds) in enumerate([("none", 240.0), ("none", 260.0), ("batch32", 150.0)]):
        _job(tmp_path, n, [f"lever={lever}", f"seed={n}"], _test(30.0))
        d = tmp_path / str(n)
        (d / ".hydra").mkdir()
        (d / ".hydra" / "config.yaml").write_text("{}")
        os.utime(d / ".hydra" / "config.yaml", (1000.0, 1000.0))
        os.utime(d / "metrics.json", (1000.0 + seconds, 1000.0 + seconds))
    text = format_markdown(aggregate(load_jobs(str(tmp_path))), "levers")
    assert "| median | non-sym Acc@30 | non-sym median | min / run |" not in text  # no non-sym columns without them
    lines = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| ")}
    assert lines["| none"].endswith(" | 4.2 |") and lines["| batch32"].endswith(" | 2.5 |")  # (240 + 260) / 2 s, 150 s
    assert "min / run" not in format_markdown(aggregate(load_jobs(str(tmp_path))), "loss")
    from equipose.report.aggregate import write_csv

    write_csv(aggregate(load_jobs(str(tmp_path))), str(tmp_path / "t.csv"), "levers")
    table = {r["setting"]: r for r in csv.DictReader(open(tmp_path / "t.csv"))}
    assert float(table["none"]["min_per_run"]) == pytest.approx(250.0 / 60) and float(table["batch32"]["min_per_run"]) == 2.5


def _test(med, acc3=0.1, asym=None):
    out = {"acc3": acc3, "acc5": 0.2, "acc10": 0.3, "acc15": 0.4, "acc30": 0.5, "median_deg": med}
    if asym is not None:
        out.update({"asymmetric/median_deg": asym, "asymmetric/acc30": 0.55})
    return out


def test_publish_writes_the_table_its_provenance_and_a_figure_of_the_same_numbers(tmp_path):
    from equipose.report.publish import publish

    sweep = tmp_path / "runs" / "cpu_bench-methods"
    _sweep(sweep, [("ours", 0, _test(20.0, 0.3, 18.0)), ("fisher", 0, _test(40.0, 0.1, 35.0)),
                   ("ours", 1, _test(24.0, 0.4, 22.0)), ("fisher", 1, _test(44.0, 0.1, 39.0))])
    paths = publish(str(sweep), "methods", str(tmp_path / "results"))
    md = open(paths["md"]).read()
    assert "- command: `python train.py -m experiment=cpu_bench sweep=methods`" in md
    assert "abc123def456" in md and "seeds [0, 1]" in md and "4 finished of 4" in md
    assert "0.27 h (16 min) summed over the jobs" in md  # 4 × 240 s
    assert "| ours | ours | 2/2 | 0.3500 ± 0.0707 |" in md and "| non-sym Acc@30 | non-sym median |" in md
    assert "| ours (ResNet-50) | paper | | 0.4220 | 0.6400 | 0.7440 | 0.7590 | 0.7670 | 15.10° | n/a | n/a |" in md
    assert "- ours: seed 0: 18.000, seed 1: 22.000" in md
    table = {r["setting"] + "/" + r["source"]: r for r in csv.DictReader(open(paths["csv"]))}
    assert float(table["fisher/ours"]["non-sym median_mean"]) == 37.0 and table["fisher/ours"]["seeds"] == "0 1"


def test_bar_chart_bars_are_the_means_and_the_diamonds_the_paper(tmp_path):
    from equipose.report.aggregate import aggregate
    from equipose.report.figures import bar_chart
    from equipose.report.paper_tables import reference_rows

    sweep = tmp_path / "s"
    _sweep(sweep, [("ours", 0, _test(20.0)), ("ours", 1, _test(30.0)), ("i2s", 0, _test(50.0))])
    rows = aggregate(load_jobs(str(sweep)))
    labels = [r["setting"][0].split("=")[1] for r in rows]
    fig = bar_chart(labels, rows, [("median", "median_deg")], reference_rows("methods"), "t", str(tmp_path / "f.png"))
    ax = fig.axes[0]
    heights = {lab: p.get_height() for lab, p in zip(labels, ax.patches)}
    assert heights == {"ours": 25.0, "i2s": 50.0}
    (diamonds,) = [line for line in ax.lines if line.get_marker() == "D"]
    assert list(diamonds.get_ydata()) == [15.1, 15.7]  # ours (ResNet-50), i2s — Klee et al.
    assert (tmp_path / "f.png").stat().st_size > 0


def test_a_boolean_sweep_meets_the_paper_rows_in_the_table_and_the_figure(tmp_path):
    from equipose.report.figures import bar_chart
    from equipose.report.paper_tables import reference_rows
    from equipose.report.publish import _label

    for n, (flag, acc15) in enumerate([("True", 0.30), ("False", 0.10)]):  # how Hydra records model.equivariant=true
        _job(tmp_path, n, [f"model.equivariant={flag}", "seed=0"], {**_test(30.0), "acc15": acc15})
    rows = aggregate(load_jobs(str(tmp_path)))
    text = format_markdown(rows, "equivariant")
    assert "| true | ours | 1/1 |" in text and "| false | ours | 1/1 |" in text and "| True |" not in text
    labels = [_label(r["setting"], "model.equivariant") for r in rows]
    fig = bar_chart(labels, rows, [("Acc@15", "acc15")], reference_rows("equivariant"), "t", str(tmp_path / "f.png"))
    (diamonds,) = [line for line in fig.axes[0].lines if line.get_marker() == "D"]
    assert list(diamonds.get_ydata()) == [0.6807, 0.1056]  # the paper's equivariant and non-equivariant rows


def test_the_recipes_spherical_mapper_meets_the_papers_spherical_row(tmp_path):
    from equipose.report.figures import bar_chart
    from equipose.report.paper_tables import PAPER_TABLES, reference_rows

    for n, (mapper, med) in enumerate([("spherical_dense", 20.0), ("mlp", 40.0)]):
        _job(tmp_path, n, [f"model/mapper={mapper}", "seed=0"], _test(med))
    rows = aggregate(load_jobs(str(tmp_path)))
    labels = [r["setting"][0].split("=")[1] for r in rows]
    fig = bar_chart(labels, rows, [("median", "median_deg")], reference_rows("mapper"), "t", str(tmp_path / "f.png"),
                    PAPER_TABLES["mapper"]["aliases"])
    (diamonds,) = [line for line in fig.axes[0].lines if line.get_marker() == "D"]
    assert list(diamonds.get_xdata()) == [0, 1] and list(diamonds.get_ydata()) == [22.27, 44.52]


def test_the_seeds_table_has_one_row_per_seed(tmp_path):
    sweep = tmp_path / "s"
    _sweep(sweep, [("ours", 0, _test(20.0)), ("ours", 1, _test(30.0))])
    assert report([str(sweep), "--table", "seeds"]) == 0
    text = (sweep / "report.md").read_text()
    assert "| 0 | ours | 1/1 |" in text and "| 1 | ours | 1/1 |" in text and "| μ | paper |" in text
    # ours summarised as the paper's μ and σ rows: mean and sample std over the trials (20°, 30°)
    assert "| μ ± σ | ours | 2/2 | 0.1000 ± 0.0000 |" in text and "| 25.00° ± 7.07 |" in text
    summary = next(r for r in csv.DictReader(open(sweep / "report.csv")) if r["setting"] == "μ ± σ")
    assert (float(summary["median_mean"]), round(float(summary["median_std"]), 4), summary["seeds"]) == (25.0, 7.0711, "0 1")


def test_a_table_pools_a_sweep_and_the_sweep_that_added_seeds_to_some_rows(tmp_path):
    from equipose.report.aggregate import load_folders
    from equipose.report.publish import publish

    base, more = tmp_path / "cpu_bench-methods", tmp_path / "cpu_bench-methods-1a2b3c4d"
    _sweep(base, [("ours", 0, _test(20.0)), ("fisher", 0, _test(40.0)), ("ours", 1, _test(24.0)), ("fisher", 1, _test(44.0))])
    _sweep(more, [("ours", 2, _test(28.0))])
    (more / "multirun.yaml").write_text("task: train\nhydra:\n  overrides:\n    task:\n    - experiment=cpu_bench\n"
                                        "    - sweep=methods\n    - method=ours\n    - seed=2\n    - paths.log_dir=/somewhere\n")
    rows = {r["setting"]: r for r in aggregate(load_folders([str(base), str(more)]))}
    assert rows[("method=ours",)]["seeds"] == [0, 1, 2] and rows[("method=ours",)]["median_deg"][0] == 24.0
    assert rows[("method=fisher",)]["seeds"] == [0, 1]
    md = open(publish([str(base), str(more)], "methods", str(tmp_path / "results"))["md"]).read()
    assert "- command: `python train.py -m experiment=cpu_bench sweep=methods`" in md
    assert "- command: `python train.py -m experiment=cpu_bench sweep=methods method=ours seed=2`" in md
    assert "5 finished of 5, seeds [0, 1, 2]" in md and "| ours | ours | 3/3 |" in md
    # each sweep's own span (job n runs from 1000 + 300 n to 1240 + 300 n): 1140 s and 240 s
    assert "0.32 h (19 min) from the first start to the last end of cpu_bench-methods; " \
           "0.07 h (4 min) from the first start to the last end of cpu_bench-methods-1a2b3c4d" in md
    assert "- ours: seed 0: 20.000, seed 1: 24.000, seed 2: 28.000" in md  # the figure's metric: median (no non-sym here)
    assert report([str(base), str(more), "--table", "methods"]) == 0
    assert "| ours | ours | 3/3 |" in (base / "report.md").read_text()


def test_one_seed_of_one_setting_in_two_folders_is_refused_by_name(tmp_path):
    from equipose.report.aggregate import load_folders

    a, b = tmp_path / "a", tmp_path / "b"
    _sweep(a, [("ours", 0, _test(20.0))])
    _sweep(b, [("ours", 0, _test(21.0))])
    with pytest.raises(ValueError, match=r"seed 0 of the setting method=ours is in both .*a/0 and .*b/0"):
        load_folders([str(a), str(b)])


def test_fewshot_rows_name_their_method_and_the_curves_are_the_means_per_method(tmp_path):
    from equipose.report.figures import fewshot_curve
    from equipose.report.paper_tables import PAPER_TABLES
    from equipose.report.publish import _curves, publish

    key = "dataset.datamodule.views_per_model"
    jobs = [(10, "ours", 0, 60.0), (10, "i2s", 0, 50.0), (3, "ours", 0, 120.0), (3, "i2s", 0, 125.0), (3, "ours", 1, 110.0)]
    for n, (views, method, seed, med) in enumerate(jobs):
        _job(tmp_path / "s", n, [f"seed={seed}", f"{key}={views}", "experiment=cpu_bench", "sweep=fewshot", f"method={method}"],
             _test(med))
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
