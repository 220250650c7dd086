"""The figures draw the table's numbers: bars the means, diamonds the paper's rows."""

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
