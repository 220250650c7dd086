"""Read the jobs of a multirun and aggregate them by setting (overrides other than the seed)."""

from __future__ import annotations

import csv
import json
import math
import os
from collections import defaultdict

from .paper_tables import PAPER_TABLES, table_columns

__all__ = ["load_jobs", "aggregate", "format_markdown", "write_csv"]

_IGNORED = ("seed=", "paths.", "hydra.", "skip_if_done=")


def load_jobs(folder: str) -> list[dict]:
    """Every ``<folder>/<n>/metrics.json`` (finished or not) and ``failed.json``."""
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"multirun folder {folder} does not exist.")
    jobs = []
    for name in sorted(os.listdir(folder), key=lambda s: (len(s), s)):
        path = os.path.join(folder, name)
        if not os.path.isdir(path):
            continue
        for fname, status in (("metrics.json", "done"), ("failed.json", "failed")):
            f = os.path.join(path, fname)
            if os.path.isfile(f):
                with open(f) as fh:
                    data = json.load(fh)
                if status == "done" and "test" not in data:
                    status = "unfinished"
                jobs.append({"job": name, "status": status, **data})
                break
    if not jobs:
        raise FileNotFoundError(f"no job folder with metrics.json or failed.json under {folder}.")
    return jobs


def _setting(job: dict) -> tuple:
    return tuple(sorted(o for o in job.get("overrides", []) if not o.startswith(_IGNORED)))


def _mean_std(values):
    if not values:
        return math.nan, math.nan
    m = sum(values) / len(values)
    s = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, s


def aggregate(jobs: list[dict], columns=None) -> list[dict]:
    """One row per setting: mean ± std over its finished jobs (seeds) of each test metric in
    ``columns`` (metrics.json test keys; default: every column of every paper table)."""
    if columns is None:
        columns = sorted({k for t in [None, *PAPER_TABLES] for k in table_columns(t).values()})
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for job in jobs:
        groups[_setting(job)].append(job)
    rows = []
    for setting, members in groups.items():
        done = [j for j in members if j["status"] == "done"]
        row = {"setting": setting, "jobs": len(members), "done": len(done), "failed": sum(j["status"] == "failed" for j in members)}
        for c in columns:
            row[c] = _mean_std([float(j["test"][c]) for j in done if c in j["test"]])
        rows.append(row)
    return rows


def _label(setting: tuple, key: str | None) -> str:
    if key is not None:
        for o in setting:
            if o.split("=")[0] == key:
                return o.split("=", 1)[1]
    return " ".join(setting) or "(defaults)"


def _number(key: str, value: float, std: float | None = None) -> str:
    """Accuracies to 4 decimals, angles in degrees to 2, other figures (log-likelihoods) to 2."""
    if math.isnan(value):
        return "n/a"
    if key.endswith("deg"):
        return f"{value:.2f}°" + ("" if std is None else f" ± {std:.2f}")
    digits = 4 if key.split("/")[-1].startswith("acc") else 2
    return f"{value:.{digits}f}" + ("" if std is None else f" ± {std:.{digits}f}")


def format_markdown(rows: list[dict], table: str | None = None) -> str:
    """Markdown table of ``rows`` in the columns of ``table`` (a paper table name, see
    :data:`~equipose.report.paper_tables.PAPER_TABLES`), whose reference rows follow ours."""
    columns = table_columns(table)
    ref = PAPER_TABLES.get(table) if table else None
    key = ref["key"] if ref else None
    lines = []
    if ref:
        lines.append(f"**{ref['caption']}** — ours (mean ± std over seeds) and the paper's numbers")
        lines.append("")
    lines.append("| setting | source | jobs | " + " | ".join(columns) + " |")
    lines.append("|---|---|---|" + "---|" * len(columns))
    for r in rows:
        cells = [_number(k, *r.get(k, (math.nan, math.nan))) for k in columns.values()]
        status = f"{r['done']}/{r['jobs']}" + (f" ({r['failed']} failed)" if r["failed"] else "")
        lines.append(f"| {_label(r['setting'], key)} | ours | {status} | " + " | ".join(cells) + " |")
    if ref:
        for label, values in ref["rows"].items():
            cells = [_number(k, v) for k, v in zip(columns.values(), values)]
            lines.append(f"| {label} | paper | | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(rows: list[dict], path: str, table: str | None = None) -> None:
    """The table of :func:`format_markdown` as CSV: mean and std columns per metric."""
    columns = table_columns(table)
    ref = PAPER_TABLES.get(table) if table else None
    key = ref["key"] if ref else None
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["setting", "source", "jobs_done", "jobs", *[f"{c}_{s}" for c in columns for s in ("mean", "std")]])
        for r in rows:
            w.writerow([_label(r["setting"], key), "ours", r["done"], r["jobs"],
                        *[x for k in columns.values() for x in r.get(k, (math.nan, math.nan))]])
        if ref:
            for label, values in ref["rows"].items():
                w.writerow([label, "paper", "", "", *[x for v in values for x in (v, "")]])
