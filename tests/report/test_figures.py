"""The figures draw the table's numbers: bars the means, diamonds the paper's rows."""
import pytest

from equipose.report.load import load_jobs
from equipose.report.rendering import format_markdown
from equipose.report.rows import aggregate

from .jobs import job, metrics_of, write_sweep


def test_bar_chart_bars_are_the_means_and_the_diamonds_the_paper(tmp_path):
    from equipose.report.figures import bar_chart
    from equipose.report.paper_tables import reference_rows

    sweep = tmp_path / "s"
    write_sweep(sweep, [("ours", 0, metrics_of(20.0)), ("ours", 1, metrics_of(30.0)), ("i2s", 0, metrics_of(50.0))])
    rows = aggregate(load_jobs(str(sweep)))
    labels = [r.setting[0].split("=")[1] for r in rows]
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
    from equipose.report.rows import row_label

    for n, (flag, acc15) in enumerate([("True", 0.30), ("False", 0.10)]):  # how Hydra records model.equivariant=true
        job(tmp_path, n, [f"model.equivariant={flag}", "seed=0"], {**metrics_of(30.0), "acc15": acc15})
    rows = aggregate(load_jobs(str(tmp_path)))
    text = format_markdown(rows, "equivariant")
    assert "| true | ours | 1/1 |" in text and "| false | ours | 1/1 |" in text and "| True |" not in text
    labels = [row_label(r.setting, "model.equivariant") for r in rows]
    fig = bar_chart(labels, rows, [("Acc@15", "acc15")], reference_rows("equivariant"), "t", str(tmp_path / "f.png"))
    (diamonds,) = [line for line in fig.axes[0].lines if line.get_marker() == "D"]
    assert list(diamonds.get_ydata()) == [0.6807, 0.1056]  # the paper's equivariant and non-equivariant rows


def test_the_recipes_spherical_mapper_meets_the_papers_spherical_row(tmp_path):
    from equipose.report.figures import bar_chart
    from equipose.report.paper_tables import PAPER_TABLES, reference_rows

    for n, (mapper, med) in enumerate([("spherical_dense", 20.0), ("mlp", 40.0)]):
        job(tmp_path, n, [f"model/mapper={mapper}", "seed=0"], metrics_of(med))
    rows = aggregate(load_jobs(str(tmp_path)))
    labels = [r.setting[0].split("=")[1] for r in rows]
    fig = bar_chart(labels, rows, [("median", "median_deg")], reference_rows("mapper"), "t", str(tmp_path / "f.png"),
                    PAPER_TABLES["mapper"]["aliases"])
    (diamonds,) = [line for line in fig.axes[0].lines if line.get_marker() == "D"]
    assert list(diamonds.get_xdata()) == [0, 1] and list(diamonds.get_ydata()) == [22.27, 44.52]


def test_the_glance_figure_puts_each_regimes_verdict_at_its_signed_holm_evidence(tmp_path):
    """One marker per regime and claim, at ±(−log10 p̃) (p̃ Holm-adjusted, the sign the claim's
    direction) on the claim's row, each regime a little apart on it and with its own marker:
    today's diamond, the former defaults' square, the early regime's circle; its colour the
    verdict's; the decision lines at −log10 0.05 and −log10 0.025."""
    import math
    import shutil

    from equipose.report.figures import _COLOURS, glance_chart
    from equipose.report.publish import publish
    from equipose.report.readme import glance_table

    from .sweeps import metrics, sweep

    results = tmp_path / "results"
    shutil.copytree("results/early", results / "early", ignore=shutil.ignore_patterns("records", "*.png"))
    jobs = [(m, s, metrics(60.0, asym=base + s)) for m, base in (("ours", 45.0), ("i2s", 40.0), ("ipdf", 80.0),
                                                                ("fisher", 50.0), ("laplace", 60.0)) for s in range(3)]
    publish(str(sweep(tmp_path / "runs" / "today-methods", jobs)), "methods", str(results), records=False)
    _, decided = glance_table(str(results))
    assert [name for name, _ in decided] == ["today", "former", "early"]
    fig = glance_chart(decided, str(tmp_path / "glance.png"))
    names = [f"{d.table}: {d.claim.name(d.header)}" for d in decided[0][1]]
    row = names.index("methods: ours < i2s, asymmetric median")
    here = [line for line in fig.axes[0].lines if len(line.get_xdata()) == 1 and abs(line.get_ydata()[0] - row) < 0.5]
    by_marker = {line.get_marker(): line for line in here}
    today, early = decided[0][1][row].outcome, decided[2][1][row].outcome
    assert set(by_marker) == {"o", "D"}  # the former defaults have no table here: no square
    # ours 45 + s against i2s 40 + s: −5.0° ± 2.3°, against the claim, decided
    assert today.verdict == "does not hold" and today.direction == "does not hold"
    assert by_marker["D"].get_xdata()[0] == pytest.approx(math.log10(today.p_adjusted))
    sign = 1 if early.direction == "holds" else -1
    assert by_marker["o"].get_xdata()[0] == pytest.approx(-sign * math.log10(early.p_adjusted))
    assert by_marker["D"].get_color() == _COLOURS["does not hold"]
    assert by_marker["D"].get_ydata()[0] < row < by_marker["o"].get_ydata()[0]
    verticals = {round(float(line.get_xdata()[0]), 4) for line in fig.axes[0].lines if len(line.get_xdata()) == 2}
    assert {round(-math.log10(a) * s, 4) for a in (0.05, 0.025) for s in (-1, 1)} <= verticals
    assert (tmp_path / "glance.png").stat().st_size > 0
