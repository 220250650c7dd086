"""Rows rendered in the paper's table layout: markdown, CSV, the levers' minutes and the μ ± σ row."""

import csv

import pytest

from equipose.report.__main__ import main as report
from equipose.report.load import load_jobs
from equipose.report.rendering import format_markdown
from equipose.report.rows import aggregate

from .jobs import job, metrics_of, write_sweep


def test_symsol_table_has_log_likelihood_columns_per_shape(tmp_path):
    for n, (loss, tet) in enumerate([("mse", 2.0), ("dist", 4.0)]):
        test = {"loglik": tet / 2, "per_class/tet/loglik": tet, "per_class/cube/loglik": 1.0, "acc15": 0.1}
        job(tmp_path, n, [f"loss={loss}", "experiment=symsol1"], test)
    text = format_markdown(aggregate(load_jobs(str(tmp_path))), "symsol1")
    header = text.splitlines()[2]
    assert header == "| setting | source | jobs | avg | cone | cyl | tet | cube | icosa |"
    assert "| mse | ours | 1/1 | 1.00 | n/a | n/a | 2.00 | 1.00 | n/a |" in text  # one seed: no std
    assert "| joint | paper | | 4.11 | 4.43 | 3.76 | 5.59 | 3.93 | 2.85 |" in text
    assert report([str(tmp_path), "--table", "symsol1"]) == 0
    assert (tmp_path / "report.csv").read_text().splitlines()[0].startswith("setting,source,jobs_done,jobs,seeds,avg_mean,avg_std,cone_mean")


def test_fewshot_table_has_no_reference_rows(tmp_path):
    job(tmp_path, 0, ["dataset.datamodule.views_per_model=3"], {"acc15": 0.5, "acc30": 0.6, "median_deg": 30.0})
    text = format_markdown(aggregate(load_jobs(str(tmp_path))), "fewshot")
    assert "| 3 | ours | 1/1 | n/a | n/a | n/a | 0.5000 | 0.6000 | 30.00° |" in text
    assert "| paper |" not in text


def test_the_levers_table_gives_each_row_its_minutes_per_run(tmp_path):
    import os

    for n, (lever, seconds) in enumerate([("none", 240.0), ("none", 260.0), ("batch32", 150.0)]):
        job(tmp_path, n, [f"lever={lever}", f"seed={n}"], metrics_of(30.0))
        d = tmp_path / str(n)
        (d / ".hydra").mkdir()
        (d / ".hydra" / "config.yaml").write_text("{}")
        os.utime(d / ".hydra" / "config.yaml", (1000.0, 1000.0))
        os.utime(d / "metrics.json", (1000.0 + seconds, 1000.0 + seconds))
    text = format_markdown(aggregate(load_jobs(str(tmp_path))), "levers")
    assert "| median | asymmetric Acc@30 | asymmetric median | min / run |" not in text  # no asymmetric columns without them
    lines = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| ")}
    assert lines["| none"].endswith(" | 4.2 |") and lines["| batch32"].endswith(" | 2.5 |")  # (240 + 260) / 2 s, 150 s
    assert "min / run" not in format_markdown(aggregate(load_jobs(str(tmp_path))), "loss")
    from equipose.report.rendering import write_csv

    write_csv(aggregate(load_jobs(str(tmp_path))), str(tmp_path / "t.csv"), "levers")
    table = {r["setting"]: r for r in csv.DictReader(open(tmp_path / "t.csv"))}
    assert float(table["none"]["min_per_run"]) == pytest.approx(250.0 / 60) and float(table["batch32"]["min_per_run"]) == 2.5


def test_the_seeds_table_has_one_row_per_seed(tmp_path):
    sweep = tmp_path / "s"
    write_sweep(sweep, [("ours", 0, metrics_of(20.0)), ("ours", 1, metrics_of(30.0))])
    assert report([str(sweep), "--table", "seeds"]) == 0
    text = (sweep / "report.md").read_text()
    assert "| 0 | ours | 1/1 |" in text and "| 1 | ours | 1/1 |" in text and "| μ | paper |" in text
    # ours summarised as the paper's μ and σ rows: mean and sample std over the trials (20°, 30°)
    assert "| μ ± σ | ours | 2/2 | 0.1000 ± 0.0000 |" in text and "| 25.00° ± 7.07 |" in text
    summary = next(r for r in csv.DictReader(open(sweep / "report.csv")) if r["setting"] == "μ ± σ")
    assert (float(summary["median_mean"]), round(float(summary["median_std"]), 4), summary["seeds"]) == (25.0, 7.0711, "0 1")
