"""results/README.md is written from its template: every number filled from a CSV (parsed back
here and compared with the CSV), the verdicts computed, the tier's columns "not yet run" until
its table exists."""

import csv
import math
import os
import re
import shutil

import pytest

from equipose.report.errors import ReportError
from equipose.report.publish import publish
from equipose.report.readme import changed_verdicts, fill, glance_table, render_readme

from .sweeps import metrics, sweep

NUMBER = re.compile(r"(−?\d+\.\d+)(?: ± (\d+\.\d+))?(°?)")


def _csv(path):
    return {r["setting"]: r for r in csv.DictReader(open(path)) if r["source"] == "ours"}


def _parse(text):
    m = NUMBER.fullmatch(text)
    assert m, text
    return float(m.group(1).replace("−", "-")), (float(m.group(2)) if m.group(2) else None), m.group(3)


def test_the_filled_numbers_are_the_csvs(tmp_path):
    cases = [("methods", "ours", "asymmetric median", 1), ("methods", "i2s", "Acc@3", 3), ("loss", "huber", "Acc@15", 3),
             ("symsol1", "mse", "avg", 2), ("seeds", "μ ± σ", "median", 1), ("lmax", "6", "asymmetric Acc@30", 3)]
    text = "\n".join(f"{{early/{t}:{row}:{col}}}" for t, row, col, _ in cases)
    filled = fill(text, "results").splitlines()
    for (table, row, col, digits), line in zip(cases, filled):
        r = _csv(f"results/early/{table}.csv")[row]
        mean, std, unit = _parse(line)
        assert mean == pytest.approx(float(r[f"{col}_mean"]), abs=0.51 * 10 ** -digits), (table, row, col, line)
        assert std == pytest.approx(float(r[f"{col}_std"]), abs=0.51 * 10 ** -digits)
        assert unit == ("°" if "median" in col else "")
    seeds = {(r["setting"], r["seed"]): float(r["asymmetric median"]) for r in csv.DictReader(open("results/early/methods.seeds.csv"))}
    one = fill("{early/methods:fisher:asymmetric median|seed 3}", "results")
    assert _parse(one)[0] == pytest.approx(seeds[("fisher", "3")], abs=0.051)
    rows = _csv("results/early/fewshot.csv")
    diff = fill("{early/fewshot:20 (ours) minus 50 (ours):asymmetric median}", "results")
    expected = float(rows["20 (ours)"]["asymmetric median_mean"]) - float(rows["50 (ours)"]["asymmetric median_mean"])
    assert _parse(diff)[0] == pytest.approx(expected, abs=0.051)
    one_seed = fill("{early/methods:ours minus fisher:asymmetric median|seed 1}", "results")
    assert _parse(one_seed)[0] == pytest.approx(seeds[("ours", "1")] - seeds[("fisher", "1")], abs=0.051)
    gap = abs(seeds[("ours", "1")] - seeds[("fisher", "1")])
    for bound in (gap - 0.5, gap + 0.5):
        judged = fill(f"{{early/methods:ours minus fisher:asymmetric median|seed 1|abs|within {bound:.2f}}}", "results")
        assert judged.endswith(f"({'within' if gap <= bound else 'more than'} {bound:.1f}°)"), judged
        said = fill(f"{{early/methods:ours minus fisher:asymmetric median|seed 1|within {bound:.2f}|says close / far}}", "results")
        assert said == ("close" if gap <= bound else "far"), (bound, said)
    with pytest.raises(ReportError, match="'within two' is not a number"):
        fill("{early/methods:ours minus fisher:asymmetric median|within two}", "results")
    with pytest.raises(ReportError, match="'says' takes two texts"):
        fill("{early/methods:ours minus fisher:asymmetric median|says close / far}", "results")
    with pytest.raises(ReportError, match=r"no seed 7 of row 'ours'"):
        fill("{early/methods:ours minus fisher:asymmetric median|seed 7}", "results")
    assert fill("{early/methods:ours:asymmetric median|n}", "results") == rows_n("results/early/methods.csv", "ours")
    assert fill("{paper/mapper:mlp (full set):median}", "results") == "14.98°"


def rows_n(path, label):
    return _csv(path)[label]["jobs_done"]


@pytest.mark.parametrize("folder", ["results", "results/former"])
def test_every_number_of_the_committed_readme_is_the_rendering_of_its_template(folder):
    committed = open(f"{folder}/README.md").read()
    rendered = render_readme(folder, figure=None)
    strip = lambda t: [line for line in t.splitlines() if line and not line.startswith("![")]  # noqa: E731  less the figure
    assert strip(committed) == strip(rendered)
    assert "{" not in rendered.split("```")[0]  # no placeholder left


def test_the_committed_claims_csv_is_the_rule_applied_to_the_committed_tables():
    from equipose.report.readme import CLAIMS_COLUMNS, claims_rows

    with open("results/claims.csv", newline="") as f:
        committed = list(csv.DictReader(f))
    assert list(committed[0]) == list(CLAIMS_COLUMNS)
    assert committed == claims_rows("results")
    assert {r["regime"] for r in committed} == {"today", "former", "early"}


@pytest.mark.parametrize("placeholder, message", [
    ("{early/methods:nobody:median}", "names the row 'nobody', which results/early/methods.csv does not have"),
    ("{early/methods:ours:Acc@7}", "names the column 'Acc@7'"),
    ("{early/nope:ours:median}", "names the table 'nope'"),
    ("{early/cross_dataset:ours:median}", "early/cross_dataset.csv, which does not exist"),
    ("{verdict:early/methods:ours beats everyone}", "names no claim of the table methods"),
    ("{early/methods:ours:median|seed 9}", "no seed 9 of row 'ours'"),
])
def test_a_placeholder_naming_what_does_not_exist_is_an_error_naming_it(placeholder, message):
    with pytest.raises(ReportError, match=re.escape(message)):
        fill(placeholder, "results")


def test_the_front_pages_results_table_is_the_tier_methods_csv():
    """README.md's results table quotes results/methods.csv (the tier's Table 1): each row's
    seeds, asymmetric median and Acc@30 (mean ± std, as rounded there) and the paper's median
    and Acc@30."""
    import re

    ours, paper = _csv("results/methods.csv"), {r["setting"]: r for r in csv.DictReader(open("results/methods.csv"))
                                                 if r["source"] == "paper"}
    names = {"ours (Wigner-D regression)": ("ours", "ours (ResNet-50)"), "image2sphere": ("i2s", "i2s — Klee et al. (ResNet-50)"),
             "IPDF": ("ipdf", "ipdf — Murphy et al. (ResNet-50)"), "matrix Fisher": ("fisher", "fisher — Mohlin et al. (ResNet-101)"),
             "rotation Laplace": ("laplace", "laplace — Yin et al. (ResNet-101)")}
    readme = open("README.md").read()
    assert "![the methods table on the CPU tier" in readme and "(results/methods.png)" in readme
    for name, (row, ref) in names.items():
        line = next(line for line in readme.splitlines() if line.startswith(f"| {name} |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        r, p = ours[row], paper[ref]
        assert cells[1] == r["jobs_done"], name
        med, med_std = (float(x) for x in re.findall(r"[\d.]+", cells[2]))
        acc, acc_std = (float(x) for x in re.findall(r"[\d.]+", cells[3]))
        assert (med, med_std) == (round(float(r["asymmetric median_mean"]), 1), round(float(r["asymmetric median_std"]), 1)), name
        assert (acc, acc_std) == (round(float(r["asymmetric Acc@30_mean"]), 3), round(float(r["asymmetric Acc@30_std"]), 3)), name
        assert float(cells[4].rstrip("°")) == float(p["median_mean"]) and float(cells[5]) == float(p["Acc@30_mean"]), name


def test_the_fidelity_documents_convergence_figures_are_the_convergence_csv():
    """docs/fidelity.md's epochs row quotes results/convergence.csv: each schedule's asymmetric
    median, mean ± std as rounded there, and the number of seeds."""
    doc = " ".join(open("docs/fidelity.md").read().split())
    conv = _csv("results/former/convergence.csv")
    m = re.search(r"`results/former/convergence.md`, (\d+) seeds: asymmetric median ([\d.]+) ± ([\d.]+)° at (\d+) epochs, "
                  r"([\d.]+) ± ([\d.]+)° at (\d+), ([\d.]+) ± ([\d.]+)° at (\d+)", doc)
    assert m, "the epochs row's convergence figures are missing from docs/fidelity.md"
    for i in (2, 5, 8):
        row = conv[m[i + 2]]
        assert (float(m[i]), float(m[i + 1])) == (round(float(row["asymmetric median_mean"]), 1),
                                                  round(float(row["asymmetric median_std"]), 1)), m[i + 2]
        assert row["jobs_done"] == m[1], m[i + 2]


def test_what_a_tier_table_still_lacks_is_computed_from_its_sweep_and_seeds(tmp_path):
    """{still to run:<table>|n}: the rows are the sweep file's values (methods: ours, i2s, ipdf,
    fisher, laplace), the landed seeds those of <table>.seeds.csv; the words follow both."""
    results = tmp_path / "results"
    results.mkdir()
    # ours seeds 0-2, i2s seeds 0 and 2, ipdf seed 0; fisher and laplace not run
    jobs = [("ours", 0), ("ours", 1), ("ours", 2), ("i2s", 0), ("i2s", 2), ("ipdf", 0)]
    publish(str(sweep(tmp_path / "runs" / "tier-methods", [(m, s, metrics(60.0, asym=20.0 + s)) for m, s in jobs])),
            "methods", str(results), records=False)
    assert fill("{still to run:methods|3}", str(results)) == (
        "fisher and laplace (every seed), seeds 1 and 2 of ipdf, and seed 1 of i2s")
    assert fill("{still to run:methods|1}", str(results)) == "fisher and laplace (every seed)"
    assert fill("{still to run:loss|3}", str(results)) == "every row (every seed)"  # not published
    more = [(m, s) for m in ("fisher", "laplace") for s in range(3)] + [("i2s", 1), ("ipdf", 1), ("ipdf", 2)]
    publish(str(sweep(tmp_path / "runs" / "tier-methods-2", [(m, s, metrics(60.0, asym=20.0 + s)) for m, s in jobs + more])),
            "methods", str(results), records=False)
    assert fill("{still to run:methods|3}", str(results)) == "nothing (every row has 3 seeds)"
    assert fill("{still to run:methods|4}", str(results)) == "seed 3 of every row"
    # every seed's value of a row, in seed order
    assert fill("{methods:ours:asymmetric median|seeds}", str(results)) == "20.0°, 21.0° and 22.0°"
    with pytest.raises(ReportError, match=re.escape("is not {still to run:<tier table>|<seeds>}")):
        fill("{still to run:early/methods|3}", str(results))
    # the few-shot table's rows ("20 (ours)") are not its sweep's values (20): refused, not miscounted
    shutil.copy("results/early/fewshot.csv", results / "fewshot.csv")
    with pytest.raises(ReportError, match=r"the values its sweep file lists \(3, 5, .*\) are not the rows of .*fewshot.csv"):
        fill("{still to run:fewshot|3}", str(results))


def test_the_fidelity_documents_early_figures_are_the_early_csvs():
    """docs/fidelity.md quotes frozen early tables: the readout row (results/early/readout.csv),
    the degree weights' effect (the lmax table's L = 6 row against the recipe's row of the
    levers table) and the collapsed SYMSOL I log-likelihoods — each as rounded in its CSV."""
    doc = " ".join(open("docs/fidelity.md").read().split())
    r1 = lambda x: round(float(x), 1)  # noqa: E731
    r3 = lambda x: round(float(x), 3)  # noqa: E731
    readout = _csv("results/early/readout.csv")
    m = re.search(r"asymmetric median ([\d.]+)° hierarchical against ([\d.]+)° flat", doc)
    assert m and (float(m[1]), float(m[2])) == (r1(readout["hierarchical"]["asymmetric median_mean"]),
                                                r1(readout["flat"]["asymmetric median_mean"]))
    lmax, recipe = _csv("results/early/lmax.csv")["6"], _csv("results/early/levers.csv")["none"]
    m = re.search(r"has Acc@15 ([\d.]+) ± ([\d.]+) and asymmetric median ([\d.]+) ± ([\d.]+)° against the recipe's "
                  r"([\d.]+) ± ([\d.]+) and ([\d.]+) ± ([\d.]+)° \(`results/early/levers.md`, row `none`\)", doc)
    assert m, "the degree weights' early figures are missing from docs/fidelity.md"
    for row, (acc, acc_sd, med, med_sd) in ((lmax, m.groups()[:4]), (recipe, m.groups()[4:])):
        assert (float(acc), float(acc_sd)) == (r3(row["Acc@15_mean"]), r3(row["Acc@15_std"]))
        assert (float(med), float(med_sd)) == (r1(row["asymmetric median_mean"]), r1(row["asymmetric median_std"]))
    m = re.search(r"score −([\d.]+) \(`results/early/symsol1.md`, Wigner-D loss\) and −([\d.]+) "
                  r"\(`results/early/symsol1_methods.md`, ours\)", doc)
    assert m and (-float(m[1]), -float(m[2])) == (r1(_csv("results/early/symsol1.csv")["mse"]["avg_mean"]),
                                                  r1(_csv("results/early/symsol1_methods.csv")["ours"]["avg_mean"]))


def test_the_rerun_paragraphs_judgements_are_the_csvs():
    """results/former/README.md's paragraph on Table 1 re-run on the new defaults types four
    judgements; each is checked against the CSVs it summarises (results/ against results/former/)."""
    text = " ".join(open("results/former/README.md").read().split())
    new, old = _csv("results/methods.csv"), _csv("results/former/methods.csv")
    degrees, weights = _csv("results/degree_fit.csv"), _csv("results/former/weights.csv")
    value = lambda rows, row, col: float(rows[row][f"{col}_mean"])  # noqa: E731
    assert "The new defaults sharpen both methods at the fine thresholds" in text
    assert all(value(new, m, c) > value(old, m, c) for m in ("ours", "i2s") for c in ("Acc@3", "Acc@5"))
    assert "lower both medians, and image2sphere stays ahead" in text
    assert all(value(new, m, "asymmetric median") < value(old, m, "asymmetric median") for m in ("ours", "i2s"))
    gap = lambda rows: value(rows, "ours", "asymmetric median") - value(rows, "i2s", "asymmetric median")  # noqa: E731
    assert gap(new) > 0 and gap(old) > 0
    assert "its prediction's projection on the truth falls with the degree" in text
    assert value(degrees, "ours", "fit l1") > value(degrees, "ours", "fit l3") > value(degrees, "ours", "fit l6")
    assert "ours reaches a lower median than with the harmonic filter and the same weights" in text
    assert value(weights, "uniform", "asymmetric median") < value(new, "ours", "asymmetric median")


def test_the_fidelity_documents_filter_finding_is_the_csvs():
    """docs/fidelity.md's S² filter row: i2s lower with the harmonic filter than in the published
    Table 1; ours higher than the spatial filter with the readout's weights; with those weights both
    sharper at Acc@3 and Acc@5 than the published Table 1, ours at Acc@5 sharper than the spatial
    filter with the readout's weights, by less than 0.02."""
    text = " ".join(open("docs/fidelity.md").read().split())
    assert "image2sphere trains to a lower asymmetric median with it than with the spatial filter" in text
    assert "and ours at Acc@5 a little sharper than with the spatial filter and the readout's weights (by about 0.01, under 0.02)" in text
    new, old, weights = (_csv(f"results/{p}.csv") for p in ("methods", "former/methods", "former/weights"))
    value = lambda rows, row, col: float(rows[row][f"{col}_mean"])  # noqa: E731
    assert value(new, "i2s", "asymmetric median") < value(old, "i2s", "asymmetric median")
    assert value(new, "ours", "asymmetric median") > value(weights, "uniform", "asymmetric median")
    for col in ("Acc@3", "Acc@5"):
        assert value(new, "ours", col) > value(old, "ours", col) and value(new, "i2s", col) > value(old, "i2s", col)
    assert 0 < value(new, "ours", "Acc@5") - value(weights, "uniform", "Acc@5") < 0.02


def test_claims_on_the_same_runs_are_marked_and_counted_once():
    from equipose.report.claims import Outcome, better
    from equipose.report.readme import same_runs
    from equipose.report.verdicts import Decided

    def decided(a, b, runs, table="t"):
        return Decided(table, better(a, b, "asymmetric/median_deg"), "asymmetric median", Outcome("holds", 1.0, 0.5),
                       float("nan"), None, runs)

    ours, i2s = ((0, 10.0), (1, 12.0)), ((0, 7.0), (1, 8.0))
    claims = [decided("ours", "i2s", ("asymmetric median", ours, i2s)),
              decided("50 (ours)", "50 (i2s)", ("asymmetric median", ours, i2s), "fewshot"),  # the same runs
              decided("dist", "mse", ("asymmetric median", (*ours, (2, 11.0)), i2s)),  # one more seed: shares
              decided("ours", "i2s", ("Acc@15", ours, i2s)),  # another column: another comparison
              decided("x", "y", None)]
    assert same_runs(claims) == {1: (0, "all"), 2: (0, "some")}
    # against the committed results: Table 1's ours < i2s on the former defaults is few-shot's 50-view pair
    _, regimes = glance_table("results")
    tier = dict(regimes)["former"]
    names = [f"{d.table}: {d.claim.name(d.header)}" for d in tier]
    fewshot = names.index("fewshot: 50 (ours) < 50 (i2s), asymmetric median")
    assert same_runs(tier)[fewshot] == (names.index("methods: ours < i2s, asymmetric median"), "all")


def test_the_stand_ins_paragraph_says_what_its_csv_does():
    """results/README.md's PASCAL3D+ stand-in paragraph: "ours ahead on the mean" on both claims'
    columns, and "intervals that hold zero" while both verdicts are inconclusive."""
    text = " ".join(open("results/former/README.md").read().split())
    rows = _csv("results/pascal_methods.csv")
    mean = lambda row, col: float(rows[row][f"{col}_mean"])  # noqa: E731
    ahead = mean("ours", "median") < mean("i2s", "median") and mean("ours", "Acc@15") > mean("i2s", "Acc@15")
    assert ("ours ahead on the mean, in the paper's direction" in text) == ahead
    verdicts = {fill("{verdict:pascal_methods:ours < i2s, median}", "results"),
                fill("{verdict:pascal_methods:ours > i2s, Acc@15}", "results")}
    assert ("with intervals that hold zero" in text) == (verdicts == {"**inconclusive**"})


def test_the_weight_schedule_paragraph_says_what_its_verdicts_and_the_default_are():
    """results/README.md: "the default stays the readout's weights" only while no verdict of the
    schedule's table holds, and while the schema's default has no schedule (loss.weights_from
    null, loss.weights uniform)."""
    from equipose.platform.schema import LossSchema

    readme = " ".join(open("results/former/README.md").read().split())
    assert "so the default stays the readout's weights" in readme
    verdicts = [fill("{verdict:weight_schedule:paper < null, asymmetric median}", "results"),
                fill("{verdict:weight_schedule:paper > null, asymmetric Acc@15}", "results")]
    assert all("holds" not in v or "does not hold" in v for v in verdicts), verdicts
    assert (LossSchema.weights_from, LossSchema.weights) == (None, "uniform")


def _methods_jobs(bases):
    return [(m, s, metrics(60.0, asym=base + s)) for m, base in bases.items() for s in range(3)]


PEERS = {"ipdf": 80.0, "fisher": 50.0, "laplace": 60.0}


def test_todays_glance_reads_not_yet_run_until_its_table_is_published_then_its_test_and_verdict(tmp_path):
    results = tmp_path / "results"
    shutil.copytree("results/early", results / "early")
    table, _ = glance_table(str(results))
    line = next(row for row in table.splitlines() if "ours < i2s, asymmetric median" in row)
    assert line == "| methods: ours < i2s, asymmetric median | +0.60° | not yet run | — | — | not yet run |"
    publish(str(sweep(tmp_path / "runs" / "tier-methods", _methods_jobs({"ours": 20.0, "i2s": 40.0, **PEERS}))),
            "methods", str(results), records=False)
    table, decided = glance_table(str(results))
    line = next(row for row in table.splitlines() if "ours < i2s, asymmetric median" in row)
    # 40 + s against 20 + s: std 1, 3 seeds each, Welch's 95 % half-width t(0.975, 4)·√(2/3) = 2.3°; p of
    # t = 20 / √(2/3) on 4 dof < 0.001; Holm over the table's claims keeps it; 3 against 3: the t alone
    assert line == "| methods: ours < i2s, asymmetric median | +0.60° | +20.0° ± 2.3° | welch | < 0.001 | [**holds** (t only)](methods.md) |"
    assert fill("{verdict:methods:ours < i2s, asymmetric median}", str(results)) == "**holds**"
    assert fill("{verdict:loss:mse > l1, Acc@15}", str(results)) == "not yet run"
    assert fill("{loss:mse:Acc@15}", str(results)) == "not yet run"
    # the former defaults are results/former/: their column of the change list follows their CSVs
    publish(str(sweep(tmp_path / "runs" / "former-methods", _methods_jobs({"ours": 45.0, "i2s": 40.0, **PEERS}))),
            "methods", str(results / "former"), records=False)
    _, decided = glance_table(str(results))
    by = dict(decided)
    text = changed_verdicts([("former", by["former"]), ("today", by["today"])])
    row = next(r for r in text.splitlines() if r.startswith("| methods: ours < i2s, asymmetric median"))
    assert row.endswith("| −5.0° ± 2.3° | **does not hold** | +20.0° ± 2.3° | **holds** |")
    assert "ours < fisher" not in text  # decided alike in both: counted, not listed
    assert fill("{verdict:former/methods:ours < i2s, asymmetric median}", str(results)) == "**does not hold**"
    with pytest.raises(ReportError, match="early/pascal_methods.csv, which does not exist"):
        fill("{early/pascal_methods:ours:Acc@15}", str(results))


def test_the_changed_verdicts_count_the_claims_decided_in_both_regimes(tmp_path):
    results = tmp_path / "results"
    shutil.copytree("results/early", results / "early")
    _, decided = glance_table(str(results))
    by = dict(decided)
    early = [d for d in by["early"] if d.outcome is not None and d.outcome.verdict != "insufficient"]
    assert changed_verdicts([("early", by["early"]), ("former", by["former"])]).startswith(
        f"No claim is decided in both regimes yet: {len(early)} claims are decided in early training")
    publish(str(sweep(tmp_path / "runs" / "former-methods", _methods_jobs({"ours": 20.0, "i2s": 40.0, **PEERS}))),
            "methods", str(results / "former"), records=False)
    _, decided = glance_table(str(results))
    by = dict(decided)
    both = [(e, t) for e, t in zip(by["early"], by["former"]) if t.outcome is not None and t.outcome.verdict != "insufficient"
            and e.outcome is not None and e.outcome.verdict != "insufficient"]
    flipped = [e.claim.name(e.header) for e, t in both if e.outcome.verdict != t.outcome.verdict]
    text = changed_verdicts([("early", by["early"]), ("former", by["former"])])
    assert text.startswith(f"Of the {len(both)} claims decided in both, {len(flipped)} changed verdict.")
    listed = [line.split(" | ")[0].removeprefix("| methods: ") for line in text.splitlines() if line.startswith("| methods")]
    assert listed == flipped


def test_the_rule_changes_are_the_claims_whose_verdict_differs_from_the_former_rules():
    from equipose.report.readme import rule_changes

    former = {(r["regime"], r["table"], r["claim"]): r["verdict"] for r in csv.DictReader(open("results/former_rule_verdicts.csv"))}
    now = {(r["regime"], r["table"], r["claim"]): r["verdict"] for r in csv.DictReader(open("results/claims.csv"))}
    changed = {k for k in former if k in now and now[k] != former[k]}
    text = rule_changes("results")
    rows = [line for line in text.splitlines() if line.startswith("| the ") or line.startswith("| early")]
    assert len(rows) == len(changed) > 0
    for regime, table, claim in changed:
        assert any(f"| {table}: {claim} | {former[(regime, table, claim)]} | **{now[(regime, table, claim)]}** |" in r for r in rows)


def test_the_tables_not_yet_run_today_are_those_without_a_csv(tmp_path):
    from equipose.report.paper_tables import PAPER_TABLES
    from equipose.report.readme import tier_not_yet_run

    results = tmp_path / "results"
    shutil.copytree("results", results, ignore=shutil.ignore_patterns("records", "*.png"))
    every = [t for t, ref in PAPER_TABLES.items() if "run" in ref and ref["run"].cpu_experiment]
    missing = {t for t in every if not (results / f"{t}.csv").exists()}
    assert set(re.split(r", | and ", tier_not_yet_run(str(results)))) - {"none"} == missing
    (results / "methods.csv").unlink()  # an unpublished table is named, first in the glance order
    assert re.split(r", | and ", tier_not_yet_run(str(results)))[0] == "methods"
    assert fill("{tables not yet run}", str(results)) == tier_not_yet_run(str(results))
    former = [t for t in every if PAPER_TABLES[t]["run"].former_defaults]
    gone = {t for t in former if not (results / "former" / f"{t}.csv").exists()}
    assert set(re.split(r", | and ", tier_not_yet_run(str(results), "former"))) - {"none"} == gone
    assert "convergence_methods" not in former  # measured on today's defaults only
    assert fill("{former tables not yet run}", str(results)) == tier_not_yet_run(str(results), "former")


def _claims():
    return {(r["table"], r["claim"]): r for r in csv.DictReader(open("results/claims.csv")) if r["regime"] == "today"}


def test_the_front_pages_glance_rows_are_claims_csv():
    """Each row of README.md's glance: the claim, the paper's gap as results/README.md's glance
    gives it, our gap ± the half-width of its interval as rounded there, and the verdict."""
    from equipose.report.formatting import readme_number

    readme = open("README.md").read()
    block = readme.split("## Today's claims at a glance", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in block.splitlines() if line.startswith("| ") and not line.startswith("| claim")]
    assert len(rows) >= 6
    page = open("results/README.md").read().split("## Today's claims at a glance", 1)[1].split("\n## ", 1)[0]
    full = {line.split(" | ")[0].removeprefix("| "): line for line in page.splitlines() if line.startswith("| ")}
    claims = _claims()
    for line in rows:
        name, paper, ours, verdict = (c.strip() for c in line.strip("|").split("|"))
        table, claim = name.split(": ", 1)
        r = claims[(table, claim)]
        header = claim.rsplit(", ", 1)[1]
        gap, low, high = float(r["gap"]), float(r["low"]), float(r["high"])
        assert ours == f"{readme_number(header, gap, signed=True)} ± {readme_number(header, (high - low) / 2)}", name
        assert verdict == r["verdict"] + (" (t only)" if r["normality_only"] == "yes" else ""), name
        assert paper == full[name].split(" | ")[1], name


def test_the_front_pages_reading_of_table_1_is_its_verdicts_and_csvs():
    readme = " ".join(open("README.md").read().split())
    claims = _claims()
    verdict = lambda table, claim: claims[(table, claim)]["verdict"]  # noqa: E731
    assert (f"the paper's \"ours < image2sphere\" on the median is **{verdict('methods', 'ours < i2s, asymmetric median')}**"
            in readme)
    r = claims[("methods", "ours < i2s, asymmetric median")]
    m = re.search(r"\(Welch p ([\d.]+) against the α of ([\d.]+) .*?exact permutation p ([\d.]+)\)", readme)
    assert m and (float(m[1]), float(m[2]), float(m[3])) == (round(float(r["p"]), 3), float(r["alpha"]), round(float(r["exact_p"]), 3))
    seeds = {}
    for row in csv.DictReader(open("results/methods.seeds.csv")):
        seeds.setdefault(row["setting"], []).append(float(row["asymmetric median"]))
    assert max(seeds["i2s"]) < min(seeds["ours"])  # "image2sphere is ahead in every seed"
    assert f"(\"ours > image2sphere at Acc@3\" **{verdict('methods', 'ours > i2s, Acc@3')}**)" in readme
    assert verdict("methods", "ours > i2s, Acc@3") == "does not hold"  # "not the sharper at the finest threshold" rests on it
    assert "ahead of matrix Fisher and rotation Laplace" in readme
    assert verdict("methods", "ours < fisher, asymmetric median") == verdict("methods", "ours < laplace, asymmetric median") == "holds"
    rows = _csv("results/methods.csv")
    assert float(rows["ours"]["asymmetric median_mean"]) > float(rows["i2s"]["asymmetric median_mean"])  # "behind on the mean"
    conv = _csv("results/convergence_methods.csv")
    m = re.search(r"\(\[`convergence_methods`\]\(results/convergence_methods.md\), (\d) seeds each\) ours reaches ([\d.]+) ± "
                  r"([\d.]+)° against image2sphere's ([\d.]+) ± ([\d.]+)°, where \"ours < image2sphere\" \*\*(.*?)\*\*", readme)
    assert m, "the 42-epoch sentence is missing from README.md"
    assert int(m[1]) == int(conv["42 (ours)"]["jobs_done"]) == int(conv["42 (i2s)"]["jobs_done"])
    for row, mean, std in (("42 (ours)", m[2], m[3]), ("42 (i2s)", m[4], m[5])):
        assert (float(mean), float(std)) == (round(float(conv[row]["asymmetric median_mean"]), 1),
                                             round(float(conv[row]["asymmetric median_std"]), 1))
    assert m[6] == verdict("convergence_methods", "42 (ours) < 42 (i2s), asymmetric median")
    # "has not converged at 14 epochs by the tier's own rule": tripling moved ours by more than 2°
    assert abs(float(conv["14 (ours)"]["asymmetric median_mean"]) - float(conv["42 (ours)"]["asymmetric median_mean"])) > 2


def test_the_pages_are_short():
    assert len(open("README.md").read().splitlines()) <= 150
    assert len(open("results/README.md").read().splitlines()) <= 300
