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
