"""Table 1 at equal cost (equipose.report.cost): the committed page recomputes from the records,
and its equal-cost verdict is scipy's Welch test on the two rows' per-seed values."""

import csv
import glob
import json
from statistics import mean

import pytest
from scipy import stats

from equipose.report.cost import cost_rows, equal_cost


def test_the_committed_cost_table_is_the_records():
    by_key = {}
    for path in glob.glob("results/records/convergence_methods/*/*/metrics.json"):
        r = json.load(open(path))
        by_key.setdefault((r["config"]["method"], str(r["config"]["trainer"]["max_epochs"])), []).append(r)
    rows = {(r["method"], r["epochs"]): r for r in csv.DictReader(open("results/methods_cost.csv"))}
    assert set(rows) == set(by_key)
    for key, records in by_key.items():
        row = rows[key]
        assert int(row["seeds"]) == len(records)
        assert float(row["minutes_mean"]) == pytest.approx(mean(r["timing"]["fit_s"] / 60 for r in records), abs=1e-4)
        assert float(row["asymmetric median_mean"]) == pytest.approx(mean(r["test"]["asymmetric/median_deg"] for r in records),
                                                                     rel=1e-5)


def test_the_equal_cost_verdict_is_welchs_test_on_the_rows_it_names():
    rows = cost_rows("results")
    eq = equal_cost(rows)
    assert mean(eq["ours"]["minutes"]) >= mean(eq["i2s"]["minutes"])  # ours given at least the minutes
    ref = stats.ttest_ind(eq["i2s"]["asymmetric median"], eq["ours"]["asymmetric median"], equal_var=False)
    assert eq["test"].p == pytest.approx(ref.pvalue) and eq["test"].gap == pytest.approx(
        mean(eq["i2s"]["asymmetric median"]) - mean(eq["ours"]["asymmetric median"]))
    verdict = ("holds" if eq["test"].gap > 0 else "does not hold") if eq["test"].p < 0.05 else "inconclusive"
    page = open("results/methods_cost.md").read()
    assert f"**{verdict}**" in page.split("**At equal cost**", 1)[1]
