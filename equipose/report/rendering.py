"""A table's rows rendered: markdown (ours, then the paper's rows), its CSV of means and
standard deviations, and the CSV of per-seed values. Numbers are spelled by
:mod:`equipose.report.formatting`."""

from __future__ import annotations

import csv
import math
import os

from .formatting import table_number
from .paper_tables import PAPER_TABLES, reference_rows, table_columns
from .rows import Row, job_seed, present_columns, trial_summary
from .statistics import as_float

__all__ = ["format_markdown", "write_csv", "write_seeds_csv"]


def _layout(rows: list[Row], table: str | None) -> tuple[dict, str | None, str | None, bool, list[Row]]:
    """(columns, key, series, wall, rows with the trial summary) of ``table``'s layout."""
    columns = present_columns(rows, table_columns(table))
    ref = PAPER_TABLES.get(table) if table else None
    key, series = (ref["key"], ref.get("series")) if ref else (None, None)
    summarised = bool(ref and (ref.get("per_seed") or ref.get("environment")))
    return columns, key, series, bool(ref and ref.get("wall")), trial_summary(rows, summarised)


def format_markdown(rows: list[Row], table: str | None = None) -> str:
    """Markdown table of ``rows`` in the columns of ``table`` (a paper table name, see
    :data:`~equipose.report.paper_tables.PAPER_TABLES`), whose reference rows follow ours.
    Columns no row of ours has (the asymmetric class means of a release without symmetry
    records) are left out; ``wall`` tables add a column of minutes per finished run."""
    columns, key, series, wall, rows = _layout(rows, table)
    ref = PAPER_TABLES.get(table) if table else None
    lines = []
    if ref:
        lines.append(f"**{ref['caption']}** — ours (mean ± std over seeds) and the paper's numbers")
        lines.append("")
    lines.append("| setting | source | jobs | " + " | ".join(columns) + " |" + (" min / run |" if wall else ""))
    lines.append("|---|---|---|" + "---|" * (len(columns) + wall))
    for r in rows:  # a standard deviation only where there are two values or more
        cells = [table_number(k, r.mean_std(k)[0], r.mean_std(k)[1] if len(r.values.get(k, [0, 0])) > 1 else None)
                 for k in columns.values()]
        status = f"{r.done}/{r.jobs}" + (f" ({r.failed} failed)" if r.failed else "") + \
            (f" ({r.running} running)" if r.running else "")
        if wall:
            cells.append(f"{r.minutes_per_run:.1f}" if r.done else "n/a")
        lines.append(f"| {r.label(key, series)} | ours | {status} | " + " | ".join(cells) + " |")
    for label, values in reference_rows(table).items():
        cells = [table_number(k, values.get(k, math.nan)) for k in columns.values()]
        lines.append(f"| {label} | paper | | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(rows: list[Row], path: str, table: str | None = None) -> None:
    """The table of :func:`format_markdown` as CSV: mean and std columns per metric, and the
    seeds each row averages."""
    columns, key, series, wall, rows = _layout(rows, table)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["setting", "source", "jobs_done", "jobs", "seeds", *[f"{c}_{s}" for c in columns for s in ("mean", "std")],
                    *(["min_per_run"] if wall else [])])
        for r in rows:
            w.writerow([r.label(key, series), "ours", r.done, r.jobs, " ".join(map(str, r.seeds)),
                        *[x for k in columns.values() for x in r.mean_std(k)], *([r.minutes_per_run] if wall else [])])
        for label, values in reference_rows(table).items():
            w.writerow([label, "paper", "", "", "", *[x for k in columns.values() for x in (values.get(k, ""), "")]])


def write_seeds_csv(rows: list[Row], path: str, table: str | None = None) -> None:
    """The per-seed values of every metric of the table, one line per finished job: ``setting``
    (the row's label), ``seed``, ``job`` (its sweep folder and job number) and one column per
    metric header (as in the table's CSV, without ``_mean``)."""
    columns, key, series, _, _ = _layout(rows, table)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["setting", "seed", "job", *columns])
        for r in rows:
            for j in r.members:
                job = f"{os.path.basename(os.path.dirname(j['dir']))}/{j['job']}"
                w.writerow([r.label(key, series), job_seed(j), job,
                            *(as_float(j["test"][k]) if k in j["test"] else "" for k in columns.values())])
