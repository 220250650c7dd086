"""Verdicts decided from a published table's CSV, as the README computes them; and every claim
declared in paper_tables names a row and a metric its table has."""

import csv
import os
import statistics

import pytest

from equipose.report import paper_tables
from equipose.report.claims import better
from equipose.report.errors import ReportError
from equipose.report.paper_tables import PAPER_TABLES, table_claims, table_columns
from equipose.report.publish import publish
from equipose.report.verdicts import decide

from .sweeps import metrics, sweep


def _publish_methods(tmp_path, ours, i2s, peers=("ipdf", "fisher", "laplace")):
    jobs = [("ours", s, metrics(60.0, asym=v)) for s, v in enumerate(ours)] + [("i2s", s, metrics(60.0, asym=v)) for s, v in enumerate(i2s)]
    jobs += [(peer, s, metrics(90.0, asym=90.0 + s)) for peer in peers for s in range(2)]
    publish(str(sweep(tmp_path / "runs" / "m", jobs)), "methods", str(tmp_path / "results"), records=False)
    return {d.claim.name(d.header): d for d in decide("methods", str(tmp_path / "results"))}


def test_the_verdict_follows_the_csv_and_swapping_the_rows_flips_it(tmp_path):
    ours, i2s = [40.0, 42.0, 44.0], [50.0, 53.0, 56.0]
    decided = _publish_methods(tmp_path / "a", ours, i2s)["ours < i2s, asymmetric median"]
    assert decided.outcome.verdict == "holds"
    assert decided.outcome.gap == pytest.approx(statistics.mean(i2s) - statistics.mean(ours))
    from scipy.stats import ttest_ind

    low, high = ttest_ind(i2s, ours, equal_var=False).confidence_interval(0.95)  # Welch's, from the seeds
    assert decided.outcome.half_width == pytest.approx((high - low) / 2, rel=1e-6)
    assert decided.paper_gap == pytest.approx(15.7 - 15.1)  # the paper's ResNet-50 rows
    swapped = _publish_methods(tmp_path / "b", i2s, ours)["ours < i2s, asymmetric median"]
    assert swapped.outcome.verdict == "does not hold"


def test_claims_of_rows_the_sweep_has_not_run_yet_are_insufficient_naming_the_row(tmp_path):
    """A methods table still landing (ipdf, a method of conf/sweep/methods.yaml, not run): its
    claim is insufficient, the others are decided (a row no one declares: the test below)."""
    decided = _publish_methods(tmp_path, [40.0, 41.0], [50.0, 51.0], peers=("fisher", "laplace"))
    assert decided["ours < ipdf, asymmetric median"].outcome.verdict == "insufficient"
    assert "ipdf not run yet" in decided["ours < ipdf, asymmetric median"].outcome.why
    assert decided["ours < i2s, asymmetric median"].outcome.verdict == "holds"


def test_a_claim_naming_a_metric_its_table_lacks_is_an_error_naming_both(tmp_path, monkeypatch):
    monkeypatch.setitem(PAPER_TABLES, "loss", PAPER_TABLES["loss"].replace(claims=[better("mse", "l1", "acc7")]))
    with pytest.raises(ReportError, match=r"the claim 'mse > l1, acc7' of the table loss names the metric acc7, which the table loss"):
        decide("loss", str(tmp_path))


def test_every_declared_claim_names_its_tables_metrics_and_paper_rows():
    for table in PAPER_TABLES:
        columns = set(table_columns(table).values())
        for claim in table_claims(table):
            assert claim.metric in columns, (table, claim)
            if claim.paper is not None:
                assert set(claim.paper) <= set(PAPER_TABLES[table]["rows"]), (table, claim)


def test_the_early_tables_verdicts_follow_their_csvs():
    """results/early: each claim recomputed here from the CSV by the stated rule (the tables measured
    in the early regime; later tables, such as weights, have no early CSV)."""
    early = [t for t in PAPER_TABLES if PAPER_TABLES[t].get("claims") and os.path.exists(f"results/early/{t}.csv")]
    assert {"methods", "loss", "parametrization", "lmax", "symsol1", "symsol1_methods"} <= set(early)
    for table in early:
        rows = {r["setting"]: r for r in csv.DictReader(open(f"results/early/{table}.csv")) if r["source"] == "ours"}
        rows.update({paper: rows[ours] for ours, paper in PAPER_TABLES[table].get("aliases", {}).items()
                     if ours in rows and paper not in rows})  # a claim names the paper's row (mapper: spherical)
        for d in decide(table, "results/early"):
            a, b = d.claim.rows[0], d.outcome.against
            mean = {k: float(rows[k][f"{d.header}_mean"]) for k in (a, b)}
            n = {k: int(rows[k]["jobs_done"]) for k in (a, b)}
            if min(n.values()) < 2 and not PAPER_TABLES[table].get("yardstick"):
                assert d.outcome.verdict == "insufficient"
                continue
            sign = 1 if not d.header.endswith("median") else -1
            sign *= -1 if d.claim.kind == "worst" else 1
            gap = sign * (mean[a] - mean[b]) if d.claim.kind != "equal" else mean[a] - mean[b]
            assert d.outcome.gap == pytest.approx(gap), (table, d.claim)


def test_the_paper_rows_corrected_against_the_paper():
    refs = paper_tables.reference_rows("grid_level")
    assert refs["5"] == {"acc3": 0.424, "acc5": 0.641, "acc10": 0.746, "acc15": 0.760, "acc30": 0.767, "median_deg": 14.7}
    mapper = paper_tables.reference_rows("mapper")
    assert mapper["mlp (full set)"]["median_deg"] < mapper["spherical (full set)"]["median_deg"]  # 14.98° against 15.11°
    assert PAPER_TABLES["fewshot"]["caption"].startswith("Fig. 5") and PAPER_TABLES["symsol1"]["caption"].startswith("Table 6")


def test_a_claim_on_a_paper_row_that_ours_has_not_run_yet_is_insufficient(tmp_path):
    """A table still landing (SYMSOL I with only its Wigner-D loss run): the claims on the dist and
    joint rows — rows the table declares with the paper's values — are insufficient, not an error."""
    from equipose.report.__main__ import main as report
    from equipose.report.verdicts import decide

    from .jobs import job

    runs = tmp_path / "runs"
    for n, seed in enumerate((0, 1)):
        job(runs, n, ["loss=mse", f"seed={seed}", "experiment=cpu_tier_symsol1"], {"loglik": -0.5 + seed, "acc15": 0.1})
    assert report([str(runs), "--table", "symsol1", "--out", str(tmp_path / "out")]) == 0
    decided = {d.claim.name(d.header): d.outcome for d in decide("symsol1", str(tmp_path / "out"))}
    assert decided["joint > dist, avg"].verdict == decided["dist > mse, avg"].verdict == "insufficient"
    assert "not run yet" in decided["dist > mse, avg"].why



def test_a_claim_on_a_row_of_the_sweep_not_run_yet_is_insufficient_and_a_typo_an_error(tmp_path, monkeypatch):
    """The weights table has no paper rows; its rows are the values conf/sweep/weights.yaml lists.
    With only `paper` run, the claims against `degree1_heavy` are insufficient; a claim naming a
    row that neither the paper nor the sweep has stays an error."""
    import pytest

    from equipose.report import paper_tables
    from equipose.report.__main__ import main as report
    from equipose.report.claims import better
    from equipose.report.errors import ReportError
    from equipose.report.verdicts import decide, declared_rows

    from .jobs import job

    assert declared_rows("weights") == {"paper", "wigner_d", "uniform", "degree1_heavy"}
    runs = tmp_path / "runs"
    for n, seed in enumerate((0, 1)):
        job(runs, n, ["loss.weights=paper", f"seed={seed}", "experiment=cpu_tier"],
            {"acc15": 0.5 + seed / 10, "asymmetric/median_deg": 18.0 + seed})
    assert report([str(runs), "--table", "weights", "--out", str(tmp_path / "out")]) == 0
    decided = decide("weights", str(tmp_path / "out"))
    assert {d.outcome.verdict for d in decided} == {"insufficient"} and all("degree1_heavy" in d.outcome.why for d in decided)
    claims = [better("paper", "degree_one_heavy", "acc15", paper=None)]
    monkeypatch.setitem(paper_tables.PAPER_TABLES, "weights", paper_tables.PAPER_TABLES["weights"].replace(claims=claims))
    with pytest.raises(ReportError, match="degree_one_heavy"):
        decide("weights", str(tmp_path / "out"))


def test_a_best_of_waits_for_every_row_of_its_sweep_and_follows_the_rows(tmp_path):
    """The weights table's 'paper best': with two of the sweep's four rows run it is not decided
    (it names the rows still to come); with all four it follows the numbers, and swapping the
    best row's numbers with another's flips it."""
    from .jobs import job

    def decided(values, out):
        runs = tmp_path / out / "runs"
        n = 0
        for row, medians in values.items():
            for seed, m in enumerate(medians):
                job(runs, n, [f"loss.weights={row}", f"seed={seed}", "experiment=cpu_tier"],
                    {"acc15": 0.9 - m / 100, "asymmetric/median_deg": m})
                n += 1
        from equipose.report.__main__ import main as report

        assert report([str(runs), "--table", "weights", "--out", str(tmp_path / out / "results")]) == 0
        return {d.claim.name(d.header): d.outcome for d in decide("weights", str(tmp_path / out / "results"))}

    two = decided({"paper": (10.0, 11.0), "wigner_d": (20.0, 21.0)}, "two")["paper best, asymmetric median"]
    assert two.verdict == "insufficient" and two.why == "uniform not run yet, degree1_heavy not run yet"
    # one row that beats it beyond its interval settles it, whatever the rows still to come
    beaten = decided({"paper": (20.0, 21.0), "wigner_d": (10.0, 11.0), "uniform": (5.0,)}, "beaten")
    assert beaten["paper best, asymmetric median"].verdict == "does not hold"
    assert beaten["paper best, asymmetric median"].against == "wigner_d"
    level = decided({"paper": (10.0, 12.0), "wigner_d": (11.0, 13.0)}, "level")["paper best, asymmetric median"]
    assert level.verdict == "insufficient"  # inconclusive against wigner_d, two rows to come
    # three seeds a row, 5° apart with a spread of 0.2°: every pair decided under Holm over the table's claims
    rows = {"paper": (10.0, 10.2, 10.4), "wigner_d": (20.0, 20.2, 20.4), "uniform": (15.0, 15.2, 15.4),
            "degree1_heavy": (40.0, 40.2, 40.4)}
    four = decided(rows, "four")
    assert four["paper best, asymmetric median"].verdict == "holds"
    assert four["paper best, asymmetric median"].against == "uniform" and four["paper best, asymmetric median"].gap == pytest.approx(5.0)
    assert four["paper best, Acc@15"].verdict == "holds"
    swapped = decided({**rows, "paper": rows["uniform"], "uniform": rows["paper"]}, "swapped")
    assert swapped["paper best, asymmetric median"].verdict == "does not hold"
    assert swapped["paper best, Acc@15"].verdict == "does not hold"


def test_a_claim_names_the_papers_row_which_each_regime_runs_under_its_own_label(tmp_path):
    """The mapper claims name the paper's `spherical`: the early recipe ran it as `spherical_dense`
    (every hemisphere point; the table's aliases name it the paper's row), the tier as `spherical`
    itself. Both tables are decided on their own numbers; where both labels are rows, the one
    named `spherical` is the claim's."""
    def decided(rows, out):
        jobs = [(label, seed, metrics(60.0, acc15=acc, asym=asym + seed)) for label, (asym, acc) in rows.items() for seed in range(3)]
        publish(str(sweep(tmp_path / out / "runs", jobs, key="model/mapper", command="experiment=cpu_tier sweep=mapper")),
                "mapper", str(tmp_path / out / "results"), records=False)
        return {d.claim.name(d.header): d.outcome for d in decide("mapper", str(tmp_path / out / "results"))}

    early = decided({"spherical_dense": (20.0, 0.5), "mlp": (40.0, 0.2)}, "early")
    assert early["spherical < mlp, asymmetric median"].verdict == "holds"
    assert early["spherical < mlp, asymmetric median"].gap == pytest.approx(20.0)
    tier = decided({"spherical": (40.0, 0.2), "mlp": (20.0, 0.5)}, "tier")
    assert tier["spherical < mlp, asymmetric median"].verdict == "does not hold"
    assert tier["spherical > mlp, Acc@15"].verdict == "does not hold"
    both = decided({"spherical": (40.0, 0.2), "spherical_dense": (10.0, 0.6), "mlp": (20.0, 0.5)}, "both")
    assert both["spherical < mlp, asymmetric median"].gap == pytest.approx(-20.0)


def test_a_row_whose_jobs_started_and_none_finished_is_not_called_not_run_yet(tmp_path):
    # a table published while its 42-epoch jobs ran (1 job each, none finished), beside finished rows
    lines = ["setting,source,jobs_done,jobs,seeds,asymmetric median_mean,asymmetric median_std",
             "14 (ours),ours,3,3,0 1 2,10.3,3.9", "14 (i2s),ours,3,3,0 1 2,5.8,0.4",
             "42 (ours),ours,0,1,,nan,nan", "42 (i2s),ours,0,0,,nan,nan"]
    (tmp_path / "convergence_methods.csv").write_text("\n".join(lines) + "\n")
    decided = {d.claim.name(d.header): d for d in decide("convergence_methods", str(tmp_path))}
    d = decided["42 (ours) < 42 (i2s), asymmetric median"]
    assert d.outcome.verdict == "insufficient" and d.outcome.why == "42 (ours): 0 of 1 jobs finished"
    swapped = [line.replace("42 (ours),ours,0,1", "42 (ours),ours,0,0").replace("42 (i2s),ours,0,0", "42 (i2s),ours,0,2")
               for line in lines]
    (tmp_path / "convergence_methods.csv").write_text("\n".join(swapped) + "\n")
    d = {d.claim.name(d.header): d for d in decide("convergence_methods", str(tmp_path))}["42 (ours) < 42 (i2s), asymmetric median"]
    assert d.outcome.why == "42 (ours) not run yet"  # no job at all: not run yet
    assert decided["14 (ours) < 14 (i2s), asymmetric median"].outcome.verdict == "inconclusive"


def test_a_paper_table_is_typed_reads_as_the_fields_it_sets_and_refuses_an_unknown_one():
    from equipose.report.paper_tables import PaperTable

    spec = PAPER_TABLES["methods"]
    assert isinstance(spec, PaperTable) and spec.caption == spec["caption"] and spec.run.sweep == "methods"
    assert "aliases" not in spec and spec.get("aliases", {}) == {} and "claims" in spec
    with pytest.raises(KeyError):
        spec["aliases"]
    assert dict(spec.replace(wall=True))["wall"] is True and "wall" not in spec  # a copy; the table is frozen
    with pytest.raises(TypeError, match=r"unknown PaperTable field\(s\) \['colums'\]"):
        PaperTable.of(caption="x", key="k", colums={})
