"""Read the jobs of a multirun and aggregate them by setting (overrides other than the seed)."""

from __future__ import annotations

import csv
import json
import math
import os
from collections import defaultdict

from .paper_tables import PAPER_TABLES, reference_rows, table_columns

__all__ = ["load_jobs", "load_folders", "aggregate", "format_markdown", "write_csv", "job_wall_seconds"]

_IGNORED = ("paths.", "hydra.", "skip_if_done=", "resume=", "sweep_tag=")


def job_wall_seconds(folder: str) -> float | None:
    """Wall time of a finished job from its folder: ``.hydra/config.yaml`` (written when the run
    starts, after its checks) to ``metrics.json`` (written when its test ends)."""
    start, end = os.path.join(folder, ".hydra", "config.yaml"), os.path.join(folder, "metrics.json")
    if not (os.path.isfile(start) and os.path.isfile(end)):
        return None
    return max(0.0, os.path.getmtime(end) - os.path.getmtime(start))


def load_jobs(folder: str) -> list[dict]:
    """Every ``<folder>/<n>/metrics.json`` (finished or not) and ``failed.json``, with its
    ``wall_s`` (:func:`job_wall_seconds`)."""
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
                jobs.append({"job": name, "dir": path, "status": status,
                             "wall_s": job_wall_seconds(path) if status == "done" else None, **data})
                break
    if not jobs:
        raise FileNotFoundError(f"no job folder with metrics.json or failed.json under {folder}.")
    return jobs


def load_folders(folders: list[str], per_seed: bool = False) -> list[dict]:
    """The jobs of several multirun folders of one table (:func:`load_jobs` of each): a sweep and
    the sweeps that added seeds to some of its rows. A finished (setting, seed) may come from one
    folder only: two runs of it would be averaged as two seeds."""
    jobs, seen = [], {}
    for folder in folders:
        for job in load_jobs(folder):
            if job["status"] == "done":
                key = (_setting(job, per_seed), _seed(job))
                if key in seen and not seen[key].startswith(os.path.join(folder, "")):
                    raise ValueError(f"seed {key[1]} of the setting {' '.join(key[0]) or '(defaults)'} is in both "
                                     f"{seen[key]} and {job['dir']}: report each (setting, seed) from one folder.")
                seen[key] = job["dir"]
            jobs.append(job)
    return jobs


def _seed(job: dict):
    """The job's seed: its ``seed=`` override, else the ``seed`` its metrics.json records."""
    for o in job.get("overrides", []):
        if o.startswith("seed="):
            return o.split("=", 1)[1]
    return str(job.get("seed", 0))


def _setting(job: dict, per_seed: bool = False) -> tuple:
    ignored = _IGNORED if per_seed else (*_IGNORED, "seed=")
    overrides = [o for o in job.get("overrides", []) if not o.startswith(ignored)]
    if per_seed and not any(o.startswith("seed=") for o in overrides):
        overrides.append(f"seed={job.get('seed', 0)}")
    return tuple(sorted(overrides))


def _mean_std(values):
    if not values:
        return math.nan, math.nan
    m = sum(values) / len(values)
    s = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, s


def aggregate(jobs: list[dict], columns=None, per_seed: bool = False) -> list[dict]:
    """One row per setting: mean ± std (sample standard deviation) over its finished jobs
    (seeds) of each test metric in ``columns`` (metrics.json test keys; default: every column
    of every paper table), with ``values`` (the per-seed numbers) and ``wall_s`` (summed).
    ``per_seed``: one row per seed instead (the 5-trial table)."""
    if columns is None:
        columns = sorted({k for t in [None, *PAPER_TABLES] for k in table_columns(t).values()})
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for job in jobs:
        groups[_setting(job, per_seed)].append(job)
    rows = []
    for setting, members in groups.items():
        done = [j for j in members if j["status"] == "done"]
        row = {"setting": setting, "jobs": len(members), "done": len(done), "failed": sum(j["status"] == "failed" for j in members),
               "seeds": sorted(j.get("seed", 0) for j in done), "values": {},
               "wall_s": sum(j["wall_s"] or 0.0 for j in done)}
        for c in columns:
            values = [float(j["test"][c]) for j in done if c in j["test"]]
            row[c] = _mean_std(values)
            row["values"][c] = values
        rows.append(row)
    return rows


def _value(setting: tuple, key: str) -> str | None:
    """The value of the setting's ``key=`` override (``True``/``False`` as YAML spells them), or None."""
    for o in setting:
        if o.split("=")[0] == key:
            value = o.split("=", 1)[1]
            return value.lower() if value in ("True", "False") else value
    return None


def _label(setting: tuple, key: str | None, series: str | None = None) -> str:
    """The row's name: the value of its ``key`` override (booleans spelled as in YAML — Hydra
    records ``true`` as ``True`` — so that they meet the paper's rows), else all its overrides;
    with ``series`` (a table whose rows are points of several curves, e.g. the few-shot views of
    each method) the curve's value follows in parentheses: ``3 (i2s)``."""
    value = _value(setting, key) if key is not None else None
    if value is None:
        return " ".join(setting) or "(defaults)"
    curve = _value(setting, series) if series is not None else None
    return value if curve is None else f"{value} ({curve})"


def _number(key: str, value: float, std: float | None = None) -> str:
    """Accuracies to 4 decimals, angles in degrees to 2, other figures (log-likelihoods) to 2."""
    if value is None or math.isnan(value):
        return "n/a"
    if key.endswith("deg"):
        return f"{value:.2f}°" + ("" if std is None else f" ± {std:.2f}")
    digits = 4 if key.split("/")[-1].startswith("acc") else 2
    return f"{value:.{digits}f}" + ("" if std is None else f" ± {std:.{digits}f}")


def _present(rows, columns: dict) -> dict:
    """The columns, less the non-symmetric class means where no row of ours has them (a release
    without symmetry records)."""
    return {h: k for h, k in columns.items()
            if not k.startswith("asymmetric/") or any(not math.isnan(r.get(k, (math.nan,))[0]) for r in rows)}


def _minutes_per_run(row: dict) -> float:
    """Mean wall time of a row's finished jobs, in minutes (NaN without one)."""
    return row["wall_s"] / row["done"] / 60 if row["done"] else math.nan


def _with_trial_summary(rows: list[dict], ref: dict | None) -> list[dict]:
    """A per-seed table's rows (the 5-trial table) and, after them, one ``μ ± σ`` row: the mean
    and sample standard deviation over those rows of each metric, as the paper's μ and σ rows."""
    if not (ref and ref.get("per_seed")) or len(rows) < 2:
        return rows
    summary = {"setting": ("μ ± σ",), "jobs": sum(r["jobs"] for r in rows), "done": sum(r["done"] for r in rows),
               "failed": sum(r["failed"] for r in rows), "seeds": sorted(s for r in rows for s in r["seeds"]), "values": {},
               "wall_s": sum(r["wall_s"] for r in rows)}
    for k in {k for r in rows for k in r["values"]}:
        values = [v for r in rows for v in r["values"][k]]
        summary[k], summary["values"][k] = _mean_std(values), values
    return [*rows, summary]


def format_markdown(rows: list[dict], table: str | None = None) -> str:
    """Markdown table of ``rows`` in the columns of ``table`` (a paper table name, see
    :data:`~equipose.report.paper_tables.PAPER_TABLES`), whose reference rows follow ours.
    Columns no row of ours has (the non-symmetric class means of a release without symmetry
    records) are left out."""
    columns = _present(rows, table_columns(table))
    ref = PAPER_TABLES.get(table) if table else None
    key, series = (ref["key"], ref.get("series")) if ref else (None, None)
    rows = _with_trial_summary(rows, ref)
    lines = []
    if ref:
        lines.append(f"**{ref['caption']}** — ours (mean ± std over seeds) and the paper's numbers")
        lines.append("")
    wall = bool(ref and ref.get("wall"))  # a column of minutes per finished run (the levers table)
    lines.append("| setting | source | jobs | " + " | ".join(columns) + " |" + (" min / run |" if wall else ""))
    lines.append("|---|---|---|" + "---|" * (len(columns) + wall))
    for r in rows:  # a standard deviation only where there are two values or more
        cells = [_number(k, r.get(k, (math.nan, math.nan))[0],
                         r.get(k, (math.nan, math.nan))[1] if len(r.get("values", {}).get(k, [0, 0])) > 1 else None)
                 for k in columns.values()]
        status = f"{r['done']}/{r['jobs']}" + (f" ({r['failed']} failed)" if r["failed"] else "")
        if wall:
            cells.append(f"{_minutes_per_run(r):.1f}" if r["done"] else "n/a")
        lines.append(f"| {_label(r['setting'], key, series)} | ours | {status} | " + " | ".join(cells) + " |")
    for label, values in reference_rows(table).items():
        cells = [_number(k, values.get(k, math.nan)) for k in columns.values()]
        lines.append(f"| {label} | paper | | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(rows: list[dict], path: str, table: str | None = None) -> None:
    """The table of :func:`format_markdown` as CSV: mean and std columns per metric, and the
    seeds each row averages."""
    columns = _present(rows, table_columns(table))
    ref = PAPER_TABLES.get(table) if table else None
    key, series = (ref["key"], ref.get("series")) if ref else (None, None)
    rows = _with_trial_summary(rows, ref)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        wall = bool(ref and ref.get("wall"))
        w.writerow(["setting", "source", "jobs_done", "jobs", "seeds", *[f"{c}_{s}" for c in columns for s in ("mean", "std")],
                    *(["min_per_run"] if wall else [])])
        for r in rows:
            minutes = [_minutes_per_run(r)] if wall else []
            w.writerow([_label(r["setting"], key, series), "ours", r["done"], r["jobs"], " ".join(map(str, r.get("seeds", []))),
                        *[x for k in columns.values() for x in r.get(k, (math.nan, math.nan))], *minutes])
        for label, values in reference_rows(table).items():
            w.writerow([label, "paper", "", "", "", *[x for k in columns.values() for x in (values.get(k, ""), "")]])
