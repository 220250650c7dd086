import json

import pytest

from equipose.report.__main__ import main as report
from equipose.report.aggregate import aggregate, format_markdown, load_jobs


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
    assert "| wigner | ours | 2/2 | 0.6100 ± 0.0141 | 0.7000 ± 0.0000 | 22.00° ± 2.83 |" in text
    assert "| wigner | paper | | 0.6807 | 0.6956 | 22.27° |" in text
    assert report([str(tmp_path), "--table", "parametrization"]) == 0 and (tmp_path / "report.csv").is_file()


def test_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_jobs(str(tmp_path / "none"))
    with pytest.raises(FileNotFoundError, match="no job"):
        load_jobs(str(tmp_path))


def test_symsol_table_has_log_likelihood_columns_per_shape(tmp_path):
    for n, (loss, tet) in enumerate([("mse", 2.0), ("dist", 4.0)]):
        test = {"loglik": tet / 2, "per_class/tet/loglik": tet, "per_class/cube/loglik": 1.0, "acc15": 0.1}
        _job(tmp_path, n, [f"loss={loss}", "experiment=symsol1"], test)
    text = format_markdown(aggregate(load_jobs(str(tmp_path))), "symsol1")
    header = text.splitlines()[2]
    assert header == "| setting | source | jobs | avg | cone | cyl | tet | cube | icosa |"
    assert "| mse | ours | 1/1 | 1.00 ± 0.00 | n/a | n/a | 2.00 ± 0.00 | 1.00 ± 0.00 | n/a |" in text
    assert "| joint | paper | | 4.11 | 4.43 | 3.76 | 5.59 | 3.93 | 2.85 |" in text
    assert report([str(tmp_path), "--table", "symsol1"]) == 0
    assert (tmp_path / "report.csv").read_text().splitlines()[0].startswith("setting,source,jobs_done,jobs,avg_mean,avg_std,cone_mean")


def test_fewshot_table_has_no_reference_rows(tmp_path):
    _job(tmp_path, 0, ["dataset.datamodule.views_per_model=3"], {"acc15": 0.5, "acc30": 0.6, "median_deg": 30.0})
    text = format_markdown(aggregate(load_jobs(str(tmp_path))), "fewshot")
    assert "| 3 | ours | 1/1 | 0.5000 ± 0.0000 | 0.6000 ± 0.0000 | 30.00° ± 0.00 |" in text
    assert "| paper |" not in text
