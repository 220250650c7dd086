"""Read the jobs of a multirun (or of a table's records, which have the same layout) and
aggregate them by setting (overrides other than the seed): mean ± sample standard deviation over
seeds of every metric, as markdown, CSV and a per-seed CSV. A file that cannot be read is a
:class:`~equipose.report.errors.ReportError` naming it."""

from __future__ import annotations

import csv
import fcntl
import json
import math
import os
from collections import defaultdict

from equipose.platform.outputs import HOW_A_JOB_RUNS, METRICS, run_times

from .errors import ReportError
from .formatting import table_number
from .paper_tables import PAPER_TABLES, reference_rows, table_columns

__all__ = ["load_jobs", "load_folders", "aggregate", "environment_label", "format_markdown", "write_csv", "write_seeds_csv",
           "job_wall_seconds", "read_json", "nan_notes", "row_label", "present_columns", "job_setting", "override_value"]


def _times(folder: str) -> tuple[float | None, float | None]:
    """(start, end) of a job (:func:`equipose.platform.outputs.run_times`: a record's or a shared
    copy's ``times.json``, else its files' modification times); a bad ``times.json`` is a
    :class:`ReportError` naming it."""
    try:
        return run_times(folder)
    except ValueError as e:
        raise ReportError(str(e)) from None


def job_wall_seconds(folder: str) -> float | None:
    """Wall time of a finished job from its folder (:func:`_times`: end − start)."""
    start, end = _times(folder)
    return None if start is None or end is None else max(0.0, end - start)


def read_json(path: str):
    """A JSON file, or a :class:`ReportError` naming it (a truncated ``metrics.json``: a job cut
    while writing it)."""
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise ReportError(f"{path} is not valid JSON ({e.msg}, line {e.lineno} column {e.colno}): the file was cut "
                          f"(a job stopped while writing it?); re-run that job, or move its folder out of the sweep.") from None
    except OSError as e:
        raise ReportError(f"{path} cannot be read ({e.strerror}).") from None


def job_is_running(path: str) -> bool:
    """True when a process holds the job folder's run lock (``<path>/.lock``,
    :class:`equipose.platform.outputs.RunLock`): the job is being run now."""
    lock = os.path.join(path, ".lock")
    if not os.path.isfile(lock):
        return False
    fd = os.open(lock, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)


def load_jobs(folder: str) -> list[dict]:
    """Every ``<folder>/<n>/metrics.json`` (finished or not) and ``failed.json``, with its
    ``wall_s``, ``start`` and ``end`` (:func:`_times`) and its status: done, unfinished, failed,
    or running (a process holds the job's run lock, whatever an earlier attempt left).

    Raises
    ------
    ReportError
        The folder does not exist, holds no job, or a job's file is not valid JSON.
    """
    if not os.path.isdir(folder):
        raise ReportError(f"multirun folder {folder} does not exist: pass a folder runs/<task>/multirun/<name> "
                          f"(or --from-records to rebuild from the committed records).")
    jobs = []
    for name in sorted(os.listdir(folder), key=lambda s: (len(s), s)):
        path = os.path.join(folder, name)
        if not os.path.isdir(path):
            continue
        for fname, status in ((METRICS, "done"), ("failed.json", "failed")):
            f = os.path.join(path, fname)
            if os.path.isfile(f):
                data = read_json(f)
                if not isinstance(data, dict):
                    raise ReportError(f"{f} holds no JSON object: re-run that job, or move its folder out of the sweep.")
                if status == "done" and "test" not in data:
                    status = "unfinished"
                if status != "done" and job_is_running(path):  # an attempt in progress: not (yet) failed
                    status = "running"
                start, end = _times(path) if status == "done" else (None, None)
                wall = None if start is None or end is None else max(0.0, end - start)
                jobs.append({**data, "job": name, "dir": path, "file": fname, "status": status, "wall_s": wall, "start": start,
                             "end": end})
                break
    if not jobs:
        raise ReportError(f"no job folder with metrics.json or failed.json under {folder}: is it a multirun folder "
                          f"(runs/<task>/multirun/<name>) whose jobs have started?")
    return jobs


def load_folders(folders: list[str], per_seed: bool = False, environment: tuple = ()) -> list[dict]:
    """The jobs of several multirun folders of one table (:func:`load_jobs` of each): a sweep and
    the sweeps that added seeds to some of its rows. A finished (setting, seed) may come from one
    folder only: two runs of it would be averaged as two seeds. ``per_seed``, ``environment``:
    as :func:`job_setting`."""
    jobs, seen = [], {}
    for folder in folders:
        for job in load_jobs(folder):
            if job["status"] == "done":
                key = (job_setting(job, per_seed, environment), _seed(job))
                if key in seen and not seen[key].startswith(os.path.join(folder, "")):
                    raise ReportError(f"seed {key[1]} of the setting {' '.join(key[0]) or '(defaults)'} is in both "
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


def _seed_order(job: dict):
    seed = _seed(job)
    return (0, int(seed), "") if seed.lstrip("-").isdigit() else (1, 0, seed)


def environment_label(job: dict, fields: tuple) -> str:
    """The job's environment as a row label: the values of ``fields`` of its
    ``metrics.json["environment"]`` (:func:`equipose.platform.provenance.environment`) joined by
    " · ", ``torch_threads`` as "N thread(s)"; "not recorded" for a job without one."""
    env = job.get("environment")
    if not isinstance(env, dict):
        return "not recorded"
    parts = []
    for field in fields:
        value = env.get(field)
        parts.append(f"{value} thread{'' if value == 1 else 's'}" if field == "torch_threads" else str(value))
    return " · ".join(parts)


def job_setting(job: dict, per_seed: bool = False, environment: tuple = ()) -> tuple:
    """A job's row key: its overrides less the seed and those that say how it ran
    (:data:`~equipose.platform.outputs.HOW_A_JOB_RUNS`), sorted. ``per_seed``: the seed kept (one
    row per seed, the 5-trial table); ``environment``: fields of the job's recorded environment
    added as an ``environment=<label>`` entry (:func:`environment_label`; one row per
    environment, the cross-environment table)."""
    ignored = HOW_A_JOB_RUNS if per_seed else (*HOW_A_JOB_RUNS, "seed=")
    overrides = [o for o in job.get("overrides", []) if not o.startswith(ignored)]
    if per_seed and not any(o.startswith("seed=") for o in overrides):
        overrides.append(f"seed={job.get('seed', 0)}")
    if environment:
        overrides.append(f"environment={environment_label(job, environment)}")
    return tuple(sorted(overrides))


def _as_float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def nan_notes(rows: list[dict], columns: dict, label) -> list[str]:
    """One line per job whose value of a column is not a number (a NaN median: the column's
    mean reads "n/a"), naming the row, the job folder, its seed and the metric."""
    notes = []
    for r in rows:
        for header, key in columns.items():
            for j in r.get("members", []):
                v = j["test"].get(key)
                if v is not None and math.isnan(_as_float(v)):
                    notes.append(f"{header} of the row {label(r)} is n/a: job {os.path.relpath(j['dir'])} (seed {_seed(j)}) "
                                 f"recorded {key} = {v!r} in its metrics.json.")
    return notes


def _mean_std(values):
    if not values:
        return math.nan, math.nan
    m = sum(values) / len(values)
    s = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, s


def aggregate(jobs: list[dict], columns=None, per_seed: bool = False, environment: tuple = ()) -> list[dict]:
    """One row per setting: mean ± std (sample standard deviation) over its finished jobs
    (seeds) of each test metric in ``columns`` (metrics.json test keys; default: every column
    of every paper table), with ``values`` (the per-seed numbers) and ``wall_s`` (summed).
    ``per_seed``: one row per seed instead (the 5-trial table); ``environment``: one row per
    recorded environment too (:func:`job_setting`)."""
    if columns is None:
        columns = sorted({k for t in [None, *PAPER_TABLES] for k in table_columns(t).values()})
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for job in jobs:
        groups[job_setting(job, per_seed, environment)].append(job)
    rows = []
    for setting, members in groups.items():
        done = sorted((j for j in members if j["status"] == "done"), key=_seed_order)  # values in the order of "seeds"
        row = {"setting": setting, "jobs": len(members), "done": len(done), "failed": sum(j["status"] == "failed" for j in members),
               "running": sum(j["status"] == "running" for j in members),
               "seeds": sorted(j.get("seed", 0) for j in done), "values": {},
               "wall_s": sum(j["wall_s"] or 0.0 for j in done)}
        row["members"] = done
        for c in columns:
            values = [_as_float(j["test"][c]) for j in done if c in j["test"]]
            row[c] = _mean_std(values)
            row["values"][c] = values
        rows.append(row)
    return rows


def override_value(setting: tuple, key: str) -> str | None:
    """The value of the setting's ``key=`` override (``True``/``False`` as YAML spells them), or None."""
    for o in setting:
        if o.split("=")[0] == key:
            value = o.split("=", 1)[1]
            return value.lower() if value in ("True", "False") else value
    return None


def row_label(setting: tuple, key: str | None, series: str | None = None) -> str:
    """The row's name: the value of its ``key`` override (booleans spelled as in YAML — Hydra
    records ``true`` as ``True`` — so that they meet the paper's rows), else all its overrides;
    with ``series`` (a table whose rows are points of several curves, e.g. the few-shot views of
    each method) the curve's value follows in parentheses: ``3 (i2s)``."""
    value = override_value(setting, key) if key is not None else None
    if value is None:
        return " ".join(setting) or "(defaults)"
    curve = override_value(setting, series) if series is not None else None
    return value if curve is None else f"{value} ({curve})"


def present_columns(rows, columns: dict) -> dict:
    """The columns, less the asymmetric class means where no job of ours recorded them (a
    release without symmetry records); a column some job recorded as NaN stays (it reads "n/a",
    with a note)."""
    return {h: k for h, k in columns.items() if not k.startswith("asymmetric/") or any(r.get("values", {}).get(k) for r in rows)}


def _minutes_per_run(row: dict) -> float:
    """Mean wall time of a row's finished jobs, in minutes (NaN without one)."""
    return row["wall_s"] / row["done"] / 60 if row["done"] else math.nan


def _with_trial_summary(rows: list[dict], ref: dict | None) -> list[dict]:
    """A per-seed table's rows (the 5-trial table) or a per-environment one's, and after them
    one ``μ ± σ`` row: the mean and sample standard deviation over those rows of each metric, as
    the paper's μ and σ rows."""
    if not (ref and (ref.get("per_seed") or ref.get("environment"))) or len(rows) < 2:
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
    Columns no row of ours has (the asymmetric class means of a release without symmetry
    records) are left out."""
    columns = present_columns(rows, table_columns(table))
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
        cells = [table_number(k, r.get(k, (math.nan, math.nan))[0],
                         r.get(k, (math.nan, math.nan))[1] if len(r.get("values", {}).get(k, [0, 0])) > 1 else None)
                 for k in columns.values()]
        status = f"{r['done']}/{r['jobs']}" + (f" ({r['failed']} failed)" if r["failed"] else "") + \
            (f" ({r['running']} running)" if r.get("running") else "")
        if wall:
            cells.append(f"{_minutes_per_run(r):.1f}" if r["done"] else "n/a")
        lines.append(f"| {row_label(r['setting'], key, series)} | ours | {status} | " + " | ".join(cells) + " |")
    for label, values in reference_rows(table).items():
        cells = [table_number(k, values.get(k, math.nan)) for k in columns.values()]
        lines.append(f"| {label} | paper | | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(rows: list[dict], path: str, table: str | None = None) -> None:
    """The table of :func:`format_markdown` as CSV: mean and std columns per metric, and the
    seeds each row averages."""
    columns = present_columns(rows, table_columns(table))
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
            w.writerow([row_label(r["setting"], key, series), "ours", r["done"], r["jobs"], " ".join(map(str, r.get("seeds", []))),
                        *[x for k in columns.values() for x in r.get(k, (math.nan, math.nan))], *minutes])
        for label, values in reference_rows(table).items():
            w.writerow([label, "paper", "", "", "", *[x for k in columns.values() for x in (values.get(k, ""), "")]])


def write_seeds_csv(rows: list[dict], path: str, table: str | None = None) -> None:
    """The per-seed values of every metric of the table, one line per finished job: ``setting``
    (the row's label), ``seed``, ``job`` (its sweep folder and job number) and one column per
    metric header (as in the table's CSV, without ``_mean``)."""
    columns = present_columns(rows, table_columns(table))
    ref = PAPER_TABLES.get(table) if table else None
    key, series = (ref["key"], ref.get("series")) if ref else (None, None)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["setting", "seed", "job", *columns])
        for r in rows:
            for j in r.get("members", []):
                job = f"{os.path.basename(os.path.dirname(j['dir']))}/{j['job']}"
                w.writerow([row_label(r["setting"], key, series), _seed(j), job,
                            *(_as_float(j["test"][k]) if k in j["test"] else "" for k in columns.values())])
