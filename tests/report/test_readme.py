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


def test_every_number_of_the_committed_readme_is_the_rendering_of_its_template():
    committed = open("results/README.md").read()
    rendered = render_readme("results", figure=None)
    strip = lambda t: [line for line in t.splitlines() if line and not line.startswith("![")]  # noqa: E731  less the figure
    assert strip(committed) == strip(rendered)
    assert "{" not in rendered.split("```")[0]  # no placeholder left


def test_the_tier_reads_not_yet_run_until_its_table_is_published_then_its_verdict(tmp_path):
    results = tmp_path / "results"
    shutil.copytree("results/early", results / "early")
    table, _ = glance_table(str(results))
    line = next(row for row in table.splitlines() if "ours < i2s, asymmetric median" in row)
    assert line.endswith("| [**does not hold**](early/methods.md) | not yet run | not yet run | not yet run | not yet run |")
    jobs = [(m, s, metrics(60.0, asym=base + s)) for m, base in (("ours", 20.0), ("i2s", 40.0), ("ipdf", 80.0),
                                                                ("fisher", 50.0), ("laplace", 60.0)) for s in range(3)]
    publish(str(sweep(tmp_path / "runs" / "tier-methods", jobs)), "methods", str(results), records=False)
    table, _ = glance_table(str(results))
    line = next(row for row in table.splitlines() if "ours < i2s, asymmetric median" in row)
    # 40 + s against 20 + s: std 1, 3 seeds each, Welch's 95 % half-width t(0.975, 4)·√(2/3) = 2.3°;
    # each verdict links the table it was computed from
    assert line.endswith("| [**does not hold**](early/methods.md) | +20.0° ± 2.3° | [**holds**](methods.md) | not yet run | not yet run |")
    (results / "early" / "methods.md").unlink()  # a verdict whose table has no page links nothing
    assert next(row for row in glance_table(str(results))[0].splitlines()
                if "ours < i2s, asymmetric median" in row).endswith("| **does not hold** | +20.0° ± 2.3° | [**holds**](methods.md) "
                                                                    "| not yet run | not yet run |")
    assert fill("{verdict:methods:ours < i2s, asymmetric median}", str(results)) == "**holds**"
    assert fill("{verdict:loss:mse > l1, Acc@15}", str(results)) == "not yet run"
    assert fill("{loss:mse:Acc@15}", str(results)) == "not yet run"
    # a table that is not defined in a regime says so there, not "not yet run": the PASCAL3D+ stand-in
    # is a tier table only (its run names no early experiment)
    line = next(row for row in table.splitlines() if row.startswith("| pascal_methods: ours < i2s, median"))
    assert line.endswith("| not run in this regime | not run in this regime | not yet run | not yet run | not yet run | not yet run |")
    # the new defaults' column is results/harmonic/'s: a re-run there gets its own verdict, and the
    # tables measured on the new defaults only are not run on the former ones
    jobs = [(m, s, metrics(60.0, asym=base + s)) for m, base in (("ours", 45.0), ("i2s", 40.0), ("ipdf", 80.0),
                                                                ("fisher", 50.0), ("laplace", 60.0)) for s in range(3)]
    publish(str(sweep(tmp_path / "runs" / "harmonic-methods", jobs)), "methods", str(results / "harmonic"), records=False)
    table, decided = glance_table(str(results))
    line = next(row for row in table.splitlines() if "ours < i2s, asymmetric median" in row)
    assert line.endswith("| +20.0° ± 2.3° | [**holds**](methods.md) | −5.0° ± 2.3° | [**does not hold**](harmonic/methods.md) |")
    line = next(row for row in table.splitlines() if row.startswith("| convergence_methods: 42 (ours) < 42 (i2s)"))
    assert line.endswith("| not run in this regime | not run in this regime | not run in this regime | not run in this regime "
                         "| not yet run | not yet run |")
    assert fill("{verdict:harmonic/methods:ours < i2s, asymmetric median}", str(results)) == "**does not hold**"
    # a new-defaults table not re-run yet reads "not yet run" too; the early regime's tables are not landing
    assert fill("{harmonic/loss:mse:Acc@15}", str(results)) == "not yet run"
    assert fill("{verdict:harmonic/loss:mse > l1, Acc@15}", str(results)) == "not yet run"
    with pytest.raises(ReportError, match="early/pascal_methods.csv, which does not exist"):
        fill("{early/pascal_methods:ours:Acc@15}", str(results))
    text = changed_verdicts(decided[1:])
    row = next(r for r in text.splitlines() if r.startswith("| methods: ours < i2s, asymmetric median"))
    assert row.endswith("| +20.0° ± 2.3° | **holds** | −5.0° ± 2.3° | **does not hold** | yes |")


def test_the_changed_verdicts_are_the_claims_whose_two_regimes_disagree(tmp_path):
    results = tmp_path / "results"
    shutil.copytree("results/early", results / "early")
    _, decided = glance_table(str(results))
    early = [d for d in decided[0][1] if d.outcome is not None and d.outcome.verdict != "insufficient"]
    assert changed_verdicts(decided[:2]).startswith(f"No claim is decided in both regimes yet: {len(early)} claims are decided "
                                                    f"in the early regime only and 0 in the tier's former defaults only")
    # the tier's methods: ours 20 + s against i2s 40 + s (early: does not hold), ipdf 80 + s (early: holds)
    jobs = [(m, s, metrics(60.0, asym=base + s)) for m, base in (("ours", 20.0), ("i2s", 40.0), ("ipdf", 80.0),
                                                                ("fisher", 50.0), ("laplace", 60.0)) for s in range(3)]
    publish(str(sweep(tmp_path / "runs" / "tier-methods", jobs)), "methods", str(results), records=False)
    _, decided = glance_table(str(results))
    text = changed_verdicts(decided[:2])
    both = [(e, t) for e, t in zip(*(claims for _, claims in decided[:2]))
            if t.outcome is not None and t.outcome.verdict != "insufficient"]
    flipped = [e.claim.name(e.header) for e, t in both if e.outcome.verdict != t.outcome.verdict]
    assert "ours < i2s, asymmetric median" in flipped and "ours < ipdf, asymmetric median" not in flipped
    assert text.startswith(f"Of the {len(both)} claims decided in both regimes, {len(flipped)} changed verdict. "
                           f"{len(early) - len(both)} claims are decided in the early regime only and 0 in the tier's "
                           f"former defaults only")
    rows = {line.split(" | ")[0].removeprefix("| "): line for line in text.splitlines() if line.startswith("| methods")}
    assert rows["methods: ours < i2s, asymmetric median"].endswith(
        "| **does not hold** | +20.0° ± 2.3° | **holds** | yes |")
    assert rows["methods: ours < ipdf, asymmetric median"].endswith("| **holds** | +60.0° ± 2.3° | **holds** | — |")
    assert len(rows) == len(both)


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


def test_the_front_pages_tier_sentence_is_the_convergence_and_real_mesh_csvs():
    """README.md's paragraph on the tier quotes the 14-epoch row of results/convergence.csv, the
    μ ± σ row of results/seeds.csv and the row of results/real_meshes.csv (mean ± std as rounded
    there, and how many seeds)."""
    readme = " ".join(open("README.md").read().split())
    conv = _csv("results/convergence.csv")["14"]
    real = next(iter(_csv("results/real_meshes.csv").values()))
    m = re.search(r"asymmetric median of ([\d.]+) ± ([\d.]+)° and asymmetric Acc@15 ([\d.]+) \((\d+) seeds", readme)
    assert m, "the tier's sentence is missing from README.md"
    assert (float(m[1]), float(m[2])) == (round(float(conv["asymmetric median_mean"]), 1), round(float(conv["asymmetric median_std"]), 1))
    assert float(m[3]) == round(float(conv["asymmetric Acc@15_mean"]), 3) and m[4] == conv["jobs_done"]
    trials = _csv("results/seeds.csv")["μ ± σ"]
    m = re.search(r"over the 5-trial table's seeds, ([\d.]+) ± ([\d.]+)° with (\d+)(?: of (\d+))? seeds landed", readme)
    assert m, "the 5-trial sentence is missing from README.md"
    assert (float(m[1]), float(m[2])) == (round(float(trials["asymmetric median_mean"]), 1),
                                          round(float(trials["asymmetric median_std"]), 1))
    assert (m[3], m[4] or m[3]) == (trials["jobs_done"], trials["jobs"])
    m = re.search(r"class-mean median of ([\d.]+) ± ([\d.]+)° with Acc@15 ([\d.]+) .*?\((\d+)(?: of (\d+))? seeds", readme)
    assert m, "the real-mesh sentence is missing from README.md"
    assert (float(m[1]), float(m[2])) == (round(float(real["median_mean"]), 1), round(float(real["median_std"]), 1))
    assert float(m[3]) == round(float(real["Acc@15_mean"]), 3)
    assert (m[4], m[5] or m[4]) == (real["jobs_done"], real["jobs"])  # "2 of 3 seeds" while one runs, "3 seeds" when done


def _assert_quoted(rows, quoted, column):
    """Each ``(mean, std, seeds)`` quoted for a row name is that row's ``column`` mean ± std as
    rounded to one decimal, and its number of finished jobs."""
    for name, (mean, std, n) in quoted.items():
        row = rows[name]
        assert (float(mean), float(std)) == (round(float(row[f"{column}_mean"]), 1),
                                             round(float(row[f"{column}_std"]), 1)), name
        assert n == row["jobs_done"], name


def test_the_front_pages_weights_sentence_is_the_real_mesh_weights_csv():
    """README.md's sentence on the degree weights at 42 epochs on the real meshes quotes the two
    42-epoch rows of results/harmonic/real_meshes_weights.csv (mean ± std as rounded there, and how
    many seeds each has)."""
    readme = " ".join(open("README.md").read().split())
    rows = _csv("results/harmonic/real_meshes_weights.csv")
    m = re.search(r"the readout's weights reach a class-mean median of ([\d.]+) ± ([\d.]+)° against the unit blocks' "
                  r"([\d.]+) ± ([\d.]+)° \((\d+) and (\d+) seeds", readme)
    assert m, "the weights sentence is missing from README.md"
    _assert_quoted(rows, {"42 (uniform)": (m[1], m[2], m[5]), "42 (paper)": (m[3], m[4], m[6])}, "median")


def test_the_front_pages_tier_weights_sentence_is_the_converged_weights_csv():
    """README.md's sentence on the degree weights on the tier at 42 epochs quotes the three rows of
    results/harmonic/converged_weights.csv (asymmetric median, mean ± std as rounded there, and
    how many seeds each has)."""
    readme = " ".join(open("README.md").read().split())
    rows = _csv("results/harmonic/converged_weights.csv")
    m = re.search(r"on the tier at 42 epochs they reach an asymmetric median of ([\d.]+) ± ([\d.]+)° against the unit "
                  r"blocks' ([\d.]+) ± ([\d.]+)° and the plain D\^l's ([\d.]+) ± ([\d.]+)° \((\d+), (\d+) and (\d+) seeds",
                  readme)
    assert m, "the tier's weights sentence is missing from README.md"
    _assert_quoted(rows, {"uniform": (m[1], m[2], m[7]), "paper": (m[3], m[4], m[8]),
                          "wigner_d": (m[5], m[6], m[9])}, "asymmetric median")


def test_the_front_pages_tier_methods_sentence_is_the_methods_csv_and_its_verdicts():
    """README.md's sentence under the results table gives the fewest seeds a row of
    results/methods.csv has, and says ours is ahead of exactly the peers for which the table's
    claim "ours < peer" (asymmetric median) holds and behind exactly those for which it does not
    hold."""
    readme = " ".join(open("README.md").read().split())
    rows = _csv("results/methods.csv")
    names = {"image2sphere": "i2s", "IPDF": "ipdf", "matrix Fisher": "fisher", "rotation Laplace": "laplace"}
    m = re.search(r"On the asymmetric median \((?:at least )?(\d+) seeds a row; .*?\), \*\*(.*?)\*\*", readme)
    assert m, "the tier's methods sentence is missing from README.md"
    assert int(m[1]) == min(int(r["jobs_done"]) for r in rows.values() if r["source"] == "ours")
    ahead = re.search(r"ours is ahead of (.*?)(?:, and| and behind|$)", m[2])
    behind = re.search(r"behind (.*?)(?: —|,|$)", m[2])
    listed = lambda text: {n for n in names if text and n in text}  # noqa: E731
    for name, row in names.items():
        verdict = fill(f"{{verdict:methods:ours < {row}, asymmetric median}}", "results")
        where = "ahead" if name in listed(ahead and ahead[1]) else "behind" if name in listed(behind and behind[1]) else "neither"
        assert where == {"**holds**": "ahead", "**does not hold**": "behind"}.get(verdict, "neither"), (name, verdict)


def test_the_fidelity_documents_convergence_figures_are_the_convergence_csv():
    """docs/fidelity.md's epochs row quotes results/convergence.csv: each schedule's asymmetric
    median, mean ± std as rounded there, and the number of seeds."""
    doc = " ".join(open("docs/fidelity.md").read().split())
    conv = _csv("results/convergence.csv")
    m = re.search(r"`results/convergence.md`, (\d+) seeds: asymmetric median ([\d.]+) ± ([\d.]+)° at (\d+) epochs, "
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


def test_the_tier_tables_not_yet_run_are_those_without_a_csv(tmp_path):
    from equipose.report.paper_tables import PAPER_TABLES
    from equipose.report.readme import tier_not_yet_run

    results = tmp_path / "results"
    shutil.copytree("results", results, ignore=shutil.ignore_patterns("records", "*.png"))
    tier = [t for t, ref in PAPER_TABLES.items() if "run" in ref and ref["run"].cpu_experiment and ref["run"].former_defaults]
    missing = {t for t in tier if not (results / f"{t}.csv").exists()}
    named = set(re.split(r", | and ", tier_not_yet_run(str(results)))) - {"none"}
    assert named == missing
    (results / "methods.csv").unlink()  # an unpublished table is named, first in the glance order
    assert re.split(r", | and ", tier_not_yet_run(str(results)))[0] == "methods"
    assert fill("{tier tables not yet run}", str(results)) == tier_not_yet_run(str(results))
    for t in tier:
        (results / f"{t}.csv").unlink(missing_ok=True)
        shutil.copy("results/methods.csv" if t != "methods" else "results/seeds.csv", results / f"{t}.csv")
    assert tier_not_yet_run(str(results)) == "none"
    # on the new defaults: every tier table (those first measured on them too), from results/harmonic/
    every = [t for t, ref in PAPER_TABLES.items() if "run" in ref and ref["run"].cpu_experiment]
    again = {t for t in every if not (results / "harmonic" / f"{t}.csv").exists()}
    assert again and set(re.split(r", | and ", tier_not_yet_run(str(results), "new defaults"))) == again
    assert "convergence_methods" not in again and "convergence_methods" not in tier
    assert fill("{new defaults tables not yet run}", str(results)) == tier_not_yet_run(str(results), "new defaults")


def test_the_front_pages_paper_comparison_and_convergence_state_are_the_csvs():
    """README.md says where the paper's ResNet-50 row stands among the peers' rows of
    results/methods.csv (ahead of those with a higher median, behind those with a lower one, the
    figures quoted), and what the 42-epoch row of results/convergence.csv reaches."""
    readme = " ".join(open("README.md").read().split())
    paper = {r["setting"]: float(r["median_mean"]) for r in csv.DictReader(open("results/methods.csv")) if r["source"] == "paper"}
    ours = paper.pop("ours (ResNet-50)")
    names = {"image2sphere": "i2s", "IPDF": "ipdf", "matrix Fisher": "fisher", "rotation Laplace": "laplace"}
    by_name = {n: next(v for k, v in paper.items() if k.startswith(f"{row} —")) for n, row in names.items()}
    m = re.search(r"the paper's ResNet-50 row has it ahead of (.*?) on the median and behind (.*?) \(([\d.]+)° against ([\d.]+)°", readme)
    assert m, "the paper's comparison is missing from README.md"
    ahead = {n for n in names if n in m[1]}
    behind = {n for n in names if n in m[2]}
    assert ahead == {n for n, v in by_name.items() if v > ours} and behind == {n for n, v in by_name.items() if v < ours}
    assert float(m[3]) == ours and float(m[4]) == min(by_name[n] for n in behind)
    conv = _csv("results/convergence.csv")
    m = re.search(r"42 epochs reach ([\d.]+)°", readme)
    assert m and float(m[1]) == round(float(conv["42"]["asymmetric median_mean"]), 1)
    assert float(conv["42"]["asymmetric median_mean"]) < float(conv["14"]["asymmetric median_mean"]) - 2  # "not converged"


def test_the_rerun_paragraphs_judgements_are_the_csvs():
    """results/README.md's paragraph on Table 1 re-run on the new defaults types four judgements;
    each is checked against the CSVs it summarises (results/harmonic/ against results/)."""
    text = " ".join(open("results/README.md").read().split())
    new, old = _csv("results/harmonic/methods.csv"), _csv("results/methods.csv")
    degrees, weights = _csv("results/harmonic/degree_fit.csv"), _csv("results/weights.csv")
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
    new, old, weights = (_csv(f"results/{p}.csv") for p in ("harmonic/methods", "methods", "weights"))
    value = lambda rows, row, col: float(rows[row][f"{col}_mean"])  # noqa: E731
    assert value(new, "i2s", "asymmetric median") < value(old, "i2s", "asymmetric median")
    assert value(new, "ours", "asymmetric median") > value(weights, "uniform", "asymmetric median")
    for col in ("Acc@3", "Acc@5"):
        assert value(new, "ours", col) > value(old, "ours", col) and value(new, "i2s", col) > value(old, "i2s", col)
    assert 0 < value(new, "ours", "Acc@5") - value(weights, "uniform", "Acc@5") < 0.02


def test_the_front_pages_state_sentences_are_the_csvs():
    """README.md's "every table is published on the tier" is what the tier's CSVs say, and its "Table 1
    is being re-run on the new defaults" holds while results/harmonic/methods.csv has fewer seeds than
    the tier's tables (3) for ours or i2s — with three, the sentence must say it is re-run."""
    from equipose.report.readme import tier_not_yet_run

    readme = " ".join(open("README.md").read().split())
    missing = tier_not_yet_run("results")
    if missing == "none":
        assert "Every table of `results/` is published on the tier (" in readme
    else:  # the tables still to land, named as the report names them
        assert f"Every table of `results/` is published on the tier but {missing} (" in readme
    # "still landing" while a row of the stand-in's table has fewer than the tier's 3 seeds
    pascal = _csv("results/pascal_methods.csv") if os.path.isfile("results/pascal_methods.csv") else {}
    landing = bool(pascal) and min(int(r["jobs_done"]) for r in pascal.values()) < 3
    assert ("the PASCAL3D+ stand-in's, pascal_methods, is still landing" in readme) == landing
    rerun = _csv("results/harmonic/methods.csv")
    landing = min(int(rerun[m]["jobs_done"]) for m in ("ours", "i2s")) < 3
    assert ("Table 1 is being re-run on the new defaults" in readme) == landing
    if not landing:  # the re-run's sentence: its numbers, "ahead in every seed" and the verdict are the CSVs'
        m = re.search(r"Table 1 is re-run on the new defaults at (\d) seeds .*?: ours ([\d.]+) ± ([\d.]+)°, image2sphere "
                      r"([\d.]+) ± ([\d.]+)° on the asymmetric median, image2sphere ahead in every seed (but|and) the 95 % "
                      r"interval of the gap (still holding zero|excluding zero)", readme)
        assert m, "the front page's Table 1 re-run sentence is missing"
        assert int(m[1]) == min(int(rerun[k]["jobs_done"]) for k in ("ours", "i2s"))
        for k, mean, std in (("ours", m[2], m[3]), ("i2s", m[4], m[5])):
            assert float(mean) == round(float(rerun[k]["asymmetric median_mean"]), 1)
            assert float(std) == round(float(rerun[k]["asymmetric median_std"]), 1)
        seeds = {}
        with open("results/harmonic/methods.seeds.csv", newline="") as f:
            for r in csv.DictReader(f):
                seeds.setdefault(r["setting"], {})[r["seed"]] = float(r["asymmetric median"])
        assert all(seeds["i2s"][s] < seeds["ours"][s] for s in seeds["ours"])
        verdict = fill("{verdict:harmonic/methods:ours < i2s, asymmetric median}", "results")
        # the interval's words are the verdict's: holding zero = inconclusive, excluding it = does not hold
        assert verdict == {"still holding zero": "**inconclusive**", "excluding zero": "**does not hold**"}[m[7]]
    # Table 1 at three times the tier's budget: seeds, means and stds, the gaps at 14 and 42 epochs
    # and the interval's words are convergence_methods' CSV and verdict
    conv = _csv("results/harmonic/convergence_methods.csv")
    m = re.search(r"At three times the tier's budget .*? with (\d) seeds? of ours and (\d) of image2sphere, ours "
                  r"([\d.]+) ± ([\d.]+)° and image2sphere ([\d.]+) ± ([\d.]+)°: the gap of the means (narrows|widens) from "
                  r"([\d.]+)° to ([\d.]+)° and its 95 % interval (holds zero \(inconclusive\)|excludes zero \(\w[\w ]*\))"
                  r" \(at 14 epochs, on (\d) seeds of each\)", readme)
    assert m, "the front page's sentence on Table 1 at 42 epochs is missing"
    mean = {k: float(conv[k]["asymmetric median_mean"]) for k in ("14 (ours)", "14 (i2s)", "42 (ours)", "42 (i2s)")}
    assert (int(m[1]), int(m[2])) == (int(conv["42 (ours)"]["jobs_done"]), int(conv["42 (i2s)"]["jobs_done"]))
    assert int(m[11]) == int(conv["14 (ours)"]["jobs_done"]) == int(conv["14 (i2s)"]["jobs_done"])
    for k, mu, sd in (("42 (ours)", m[3], m[4]), ("42 (i2s)", m[5], m[6])):
        assert (float(mu), float(sd)) == (round(mean[k], 1), round(float(conv[k]["asymmetric median_std"]), 1))
    gap14, gap42 = mean["14 (ours)"] - mean["14 (i2s)"], mean["42 (ours)"] - mean["42 (i2s)"]
    assert (float(m[8]), float(m[9])) == (round(gap14, 1), round(gap42, 1))
    assert m[7] == ("narrows" if abs(gap42) < abs(gap14) else "widens")
    verdict = fill("{verdict:harmonic/convergence_methods:42 (ours) < 42 (i2s), asymmetric median}", "results")
    v = verdict.strip("*")
    assert m[10] == ("holds zero (inconclusive)" if v == "inconclusive" else f"excludes zero ({v})")
    # "the tier's rule calling 14 not converged for ours": tripling moved ours' mean by more than 2°
    assert "the tier's rule calling 14 not converged for ours" not in readme or abs(mean["14 (ours)"] - mean["42 (ours)"]) > 2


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
    # against the committed results: Table 1's ours < i2s on the tier is few-shot's 50-view pair
    _, regimes = glance_table("results")
    tier = dict(regimes)["tier"]
    names = [f"{d.table}: {d.claim.name(d.header)}" for d in tier]
    fewshot = names.index("fewshot: 50 (ours) < 50 (i2s), asymmetric median")
    assert same_runs(tier)[fewshot] == (names.index("methods: ours < i2s, asymmetric median"), "all")


def test_the_stand_ins_paragraph_says_what_its_csv_does():
    """results/README.md's PASCAL3D+ stand-in paragraph: "ours ahead on the mean" on both claims'
    columns, and "intervals that hold zero" while both verdicts are inconclusive."""
    text = " ".join(open("results/README.md").read().split())
    rows = _csv("results/pascal_methods.csv")
    mean = lambda row, col: float(rows[row][f"{col}_mean"])  # noqa: E731
    ahead = mean("ours", "median") < mean("i2s", "median") and mean("ours", "Acc@15") > mean("i2s", "Acc@15")
    assert ("ours ahead on the mean, in the paper's direction" in text) == ahead
    verdicts = {fill("{verdict:pascal_methods:ours < i2s, median}", "results"),
                fill("{verdict:pascal_methods:ours > i2s, Acc@15}", "results")}
    assert ("with intervals that hold zero" in text) == (verdicts == {"**inconclusive**"})


def test_the_front_pages_tier_job_minutes_are_the_records():
    """README.md's "20–40 minutes a run on one core since the separable activation" spans the
    training time (``timing.fit_s``) of the tier jobs measured at that speed: Table 1's seeds 3 and 4
    (results/harmonic/records/methods/cpu_tier-methods-37b65465), as docs/benchmarks.md quotes them."""
    import glob
    import json

    readme = " ".join(open("README.md").read().split())
    m = re.search(r"14 epochs, (\d+)–(\d+) minutes a run on one core since the separable activation", readme)
    assert m, "the tier's run time is missing from README.md"
    minutes = [json.load(open(p))["timing"]["fit_s"] / 60
               for p in glob.glob("results/harmonic/records/methods/cpu_tier-methods-37b65465/*/metrics.json")]
    assert len(minutes) == 4
    assert int(m[1]) <= min(minutes) and max(minutes) <= int(m[2])
    assert int(m[1]) == 10 * int(min(minutes) // 10) and int(m[2]) == 10 * math.ceil(max(minutes) / 10)


def test_the_weight_schedule_paragraph_says_what_its_verdicts_and_the_default_are():
    """results/README.md: "the default stays the readout's weights" only while no verdict of the
    schedule's table holds, and while the schema's default has no schedule (loss.weights_from
    null, loss.weights uniform)."""
    from equipose.platform.schema import LossSchema

    readme = " ".join(open("results/README.md").read().split())
    assert "so the default stays the readout's weights" in readme
    verdicts = [fill("{verdict:harmonic/weight_schedule:paper < null, asymmetric median}", "results"),
                fill("{verdict:harmonic/weight_schedule:paper > null, asymmetric Acc@15}", "results")]
    assert all("holds" not in v or "does not hold" in v for v in verdicts), verdicts
    assert (LossSchema.weights_from, LossSchema.weights) == (None, "uniform")
