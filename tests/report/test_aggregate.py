"""Jobs of a multirun aggregated by setting: mean ± sample std over seeds, in the paper's table layout."""

import csv

import pytest

from equipose.report.__main__ import main as report
from equipose.report.aggregate import aggregate, format_markdown, load_jobs
from equipose.report.errors import ReportError

from .jobs import job, metrics_of, write_sweep


def test_mean_and_std_over_seeds_with_paper_rows(tmp_path):
    for n, (head, seed, med) in enumerate([("wigner", 0, 20.0), ("wigner", 1, 24.0), ("euler", 0, 130.0)]):
        job(tmp_path, n, [f"model/head={head}", f"seed={seed}", "paths.data_dir=/x"],
            {"acc15": 0.6 + seed * 0.02, "acc30": 0.7, "median_deg": med})
    job(tmp_path, 3, ["model/head=rot6d", "seed=0"], failed=True)
    rows = {r["setting"]: r for r in aggregate(load_jobs(str(tmp_path)))}
    w = rows[("model/head=wigner",)]
    assert w["done"] == 2 and w["median_deg"] == (22.0, pytest.approx(2 ** 0.5 * 2))
    assert rows[("model/head=rot6d",)]["failed"] == 1
    text = format_markdown(list(rows.values()), "parametrization")
    assert text.splitlines()[2] == "| setting | source | jobs | Acc@3 | Acc@5 | Acc@10 | Acc@15 | Acc@30 | median |"
    assert "| wigner | ours | 2/2 | n/a | n/a | n/a | 0.6100 ± 0.0141 | 0.7000 ± 0.0000 | 22.00° ± 2.83 |" in text
    assert "| wigner | paper | | n/a | n/a | n/a | 0.6807 | 0.6956 | 22.27° |" in text
    assert report([str(tmp_path), "--table", "parametrization"]) == 0
    table = {r["setting"] + "/" + r["source"]: r for r in csv.DictReader(open(tmp_path / "report.csv"))}
    assert (float(table["wigner/ours"]["median_mean"]), float(table["wigner/ours"]["median_std"])) == (22.0, pytest.approx(8 ** 0.5))
    assert (table["wigner/ours"]["jobs_done"], table["rot6d/ours"]["jobs"], table["wigner/paper"]["median_mean"]) == ("2", "1", "22.27")


def test_missing_folder(tmp_path):
    with pytest.raises(ReportError, match="none does not exist"):
        load_jobs(str(tmp_path / "none"))
    with pytest.raises(ReportError, match="no job folder with metrics.json or failed.json under"):
        load_jobs(str(tmp_path))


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
    from equipose.report.aggregate import write_csv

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


def test_one_seed_of_one_setting_in_two_folders_is_refused_by_name(tmp_path):
    from equipose.report.aggregate import load_folders

    a, b = tmp_path / "a", tmp_path / "b"
    write_sweep(a, [("ours", 0, metrics_of(20.0))])
    write_sweep(b, [("ours", 0, metrics_of(21.0))])
    with pytest.raises(ValueError, match=r"seed 0 of the setting method=ours is in both .*a/0 and .*b/0"):
        load_folders([str(a), str(b)])


def test_a_job_being_run_again_is_running_not_failed(tmp_path):
    """A job whose earlier attempt failed and that a process is running again (it holds the job
    folder's run lock) is reported as running; once the lock is released it reads as failed."""
    from equipose.platform.outputs import RunLock

    job(tmp_path, 0, ["seed=0"], {"acc15": 0.6, "acc30": 0.7, "median_deg": 20.0})
    job(tmp_path, 1, ["seed=1"], failed=True)
    with RunLock(str(tmp_path / "1")):
        (row,) = aggregate(load_jobs(str(tmp_path)))
        assert (row["done"], row["failed"], row["running"]) == (1, 0, 1)
        assert "| 1/2 (1 running) |" in format_markdown([row], None)
    (row,) = aggregate(load_jobs(str(tmp_path)))
    assert (row["failed"], row["running"]) == (1, 0)


def test_a_table_of_environments_has_a_row_per_recorded_environment_and_their_spread(tmp_path):
    """The cross-environment table: jobs of one setting and seed that differ only in where they
    ran are one row per environment (threads= is how a job ran, not a setting), then μ ± σ."""
    import json

    from equipose.report.aggregate import environment_label

    envs = [("AVX512", "X86_V4", 1, 30.0), ("AVX2", "X86_V4", 1, 31.0), ("DEFAULT", "X86_V2", 1, 35.0), ("AVX512", "X86_V4", 2, 32.0)]
    for n, (cap, simd, threads, med) in enumerate(envs):
        job(tmp_path, n, ["experiment=cpu_tier", "seed=0", f"threads={threads}"], metrics_of(60.0, asym=med))
        f = tmp_path / str(n) / "metrics.json"
        data = json.loads(f.read_text())
        data["environment"] = {"torch_cpu_capability": cap, "numpy_simd": simd, "torch_threads": threads}
        f.write_text(json.dumps(data))
    jobs = load_jobs(str(tmp_path))
    fields = ("torch_cpu_capability", "numpy_simd", "torch_threads")
    assert environment_label(jobs[2], fields) == "DEFAULT · X86_V2 · 1 thread"
    assert environment_label(jobs[3], fields) == "AVX512 · X86_V4 · 2 threads"
    assert environment_label({"overrides": []}, fields) == "not recorded"
    rows = aggregate(jobs, environment=fields)
    assert len(rows) == 4 and all(r["done"] == 1 for r in rows)
    text = format_markdown(rows, "spread")
    assert "| AVX2 · X86_V4 · 1 thread | ours | 1/1 |" in text
    mean, std = 32.0, (sum((m - 32.0) ** 2 for *_, m in envs) / 3) ** 0.5
    assert f"| μ ± σ | ours | 4/4 |" in text and f"{mean:.2f}° ± {std:.2f}" in text
    assert len(aggregate(jobs)) == 1  # without the environment: one setting of four runs
