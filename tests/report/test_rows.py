"""Jobs grouped by setting into rows: mean ± sample std over seeds, one row per environment where asked."""

import csv

import pytest

from equipose.report.__main__ import main as report
from equipose.report.load import load_jobs
from equipose.report.rendering import format_markdown
from equipose.report.rows import aggregate

from .jobs import job, metrics_of


def test_mean_and_std_over_seeds_with_paper_rows(tmp_path):
    for n, (head, seed, med) in enumerate([("wigner", 0, 20.0), ("wigner", 1, 24.0), ("euler", 0, 130.0)]):
        job(tmp_path, n, [f"model/head={head}", f"seed={seed}", "paths.data_dir=/x"],
            {"acc15": 0.6 + seed * 0.02, "acc30": 0.7, "median_deg": med})
    job(tmp_path, 3, ["model/head=rot6d", "seed=0"], failed=True)
    rows = {r.setting: r for r in aggregate(load_jobs(str(tmp_path)))}
    w = rows[("model/head=wigner",)]
    assert w.done == 2 and w.mean_std("median_deg") == (22.0, pytest.approx(2 ** 0.5 * 2))
    assert w.values["median_deg"] == [20.0, 24.0] and w.label("model/head") == "wigner"
    assert rows[("model/head=rot6d",)].failed == 1
    text = format_markdown(list(rows.values()), "parametrization")
    assert text.splitlines()[2] == "| setting | source | jobs | Acc@3 | Acc@5 | Acc@10 | Acc@15 | Acc@30 | median |"
    assert "| wigner | ours | 2/2 | n/a | n/a | n/a | 0.6100 ± 0.0141 | 0.7000 ± 0.0000 | 22.00° ± 2.83 |" in text
    assert "| wigner | paper | | n/a | n/a | n/a | 0.6807 | 0.6956 | 22.27° |" in text
    assert report([str(tmp_path), "--table", "parametrization"]) == 0
    table = {r["setting"] + "/" + r["source"]: r for r in csv.DictReader(open(tmp_path / "report.csv"))}
    assert (float(table["wigner/ours"]["median_mean"]), float(table["wigner/ours"]["median_std"])) == (22.0, pytest.approx(8 ** 0.5))
    assert (table["wigner/ours"]["jobs_done"], table["rot6d/ours"]["jobs"], table["wigner/paper"]["median_mean"]) == ("2", "1", "22.27")


def test_a_table_of_environments_has_a_row_per_recorded_environment_and_their_spread(tmp_path):
    """The cross-environment table: jobs of one setting and seed that differ only in where they
    ran are one row per environment (threads= is how a job ran, not a setting), then μ ± σ."""
    import json

    from equipose.report.rows import environment_label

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
    assert len(rows) == 4 and all(r.done == 1 for r in rows)
    text = format_markdown(rows, "spread")
    assert "| AVX2 · X86_V4 · 1 thread | ours | 1/1 |" in text
    mean, std = 32.0, (sum((m - 32.0) ** 2 for *_, m in envs) / 3) ** 0.5
    assert f"| μ ± σ | ours | 4/4 |" in text and f"{mean:.2f}° ± {std:.2f}" in text
    assert len(aggregate(jobs)) == 1  # without the environment: one setting of four runs
