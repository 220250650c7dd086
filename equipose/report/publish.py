"""Publish one table: ``<out>/<table>.md``, ``.csv`` and ``.png`` from its multirun folder (or
folders: a sweep and the sweeps that added seeds to some of its rows).

The markdown states what produced it — the exact command of each folder (from its
``multirun.yaml``), the git commit(s) of the jobs, the number of seeds, the environment the jobs
ran on (``metrics.json["environment"]``), the wall time (the sum over jobs of their run time,
from each job folder's files, and the span from the first job's start to the last job's end, per
folder) and the machine's CPU count — then the table with the paper's rows, notes (a value that
is not a number: which job and metric), and the per-seed values. ``<table>.seeds.csv`` holds the
per-seed value of every metric, and ``records/<table>/`` the jobs' records
(:mod:`equipose.report.records`), from which :func:`publish_from_records` rebuilds the table on
any machine.
"""

from __future__ import annotations

import datetime as dt
import math
import os

from omegaconf import OmegaConf

from .load import load_folders, read_json
from .errors import ReportError
from .figures import bar_chart, fewshot_curve
from .formatting import shown_path
from .paper_tables import PAPER_TABLES, reference_rows, table_columns
from .pooling import check_labels, check_pooling, data_labels, environments
from .records import copies_own_record, folder_names, record_folders, table_records_dir, write_records
from .rendering import format_markdown, write_csv, write_seeds_csv
from .rows import Row, aggregate, job_setting, nan_notes, override_value, present_columns

__all__ = ["publish", "publish_from_records", "sweep_command"]


def sweep_command(folder: str) -> str:
    """``python train.py -m <overrides>`` (or eval.py) as the folder's ``multirun.yaml`` records it,
    without ``paths.*`` overrides (where this machine kept its data and runs: they do not change
    a result, and the folder name ignores them too); a records folder's ``sweep.json`` command."""
    recorded = os.path.join(folder, "sweep.json")
    if os.path.isfile(recorded):
        return read_json(recorded).get("command", "(not recorded)")
    path = os.path.join(folder, "multirun.yaml")
    if not os.path.isfile(path):
        return "(no multirun.yaml in the folder)"
    cfg = OmegaConf.load(path)
    task = OmegaConf.select(cfg, "task", default="train")
    overrides = [o for o in OmegaConf.select(cfg, "hydra.overrides.task", default=[]) or []
                 if not o.lstrip("+~").startswith("paths.")]
    return " ".join([f"python {task}.py -m", *overrides])


def table_rows(folders: list[str], table: str | None, allow_mixed_data: bool = False) -> tuple[list[dict], list[Row]]:
    """The jobs of ``folders`` (:func:`~equipose.report.load.load_folders`, checked by
    :func:`~equipose.report.pooling.check_pooling`) and their rows, grouped as ``table`` lays them
    out (one per seed, per recorded environment, or per setting)."""
    ref = PAPER_TABLES[table] if table else {}
    per_seed, environment = bool(ref.get("per_seed")), tuple(ref.get("environment", ()))
    jobs = load_folders(folders, per_seed=per_seed, environment=environment)
    check_pooling(jobs, lambda j: job_setting(j, per_seed, environment), allow_mixed_data,
                  row_key=(ref.get("key"), ref.get("series")))
    return jobs, aggregate(jobs, per_seed=per_seed, environment=environment)


def _is_sweep(folder: str) -> bool:
    return any(os.path.isfile(os.path.join(folder, name)) for name in ("sweep.json", "multirun.yaml"))


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.2f} h ({seconds / 60:.0f} min)"


def _span(jobs: list[dict]) -> float | None:
    """First start to last end of the finished jobs the sweep trained (their ``start`` and
    ``end``): not a shared job, whose times are those of the run it copies (days earlier, in
    another table's sweep)."""
    times = [(j["start"], j["end"]) for j in jobs if j["status"] == "done" and not j.get("shared_from")
             and j.get("start") is not None and j.get("end") is not None]
    return max(e for _, e in times) - min(s for s, _ in times) if times else None


def _plot_metrics(table: str, rows: list[Row]) -> list[tuple[str, str]]:
    columns = table_columns(table)
    if "avg" in columns:  # the SYMSOL tables
        return [("average log-likelihood", "loglik")]
    asym = any(not math.isnan(r.mean_std("asymmetric/median_deg")[0]) for r in rows)
    if asym:
        return [("median error, asymmetric classes (°)", "asymmetric/median_deg"),
                ("Acc@30°, asymmetric classes", "asymmetric/acc30"), ("Acc@15°, all classes", "acc15")]
    return [("median error (°)", "median_deg"), ("Acc@30°", "acc30"), ("Acc@15°", "acc15")]


def restart_notes(jobs: list[dict]) -> list[str]:
    """One line per finished job whose record lists restarts (``resumed``: the step and epoch of
    each checkpoint it resumed from): its folder, its overrides and where it restarted. A job
    restarted exactly equals an uninterrupted one (equipose.platform.resume); the line says which
    rows rest on a restart all the same."""
    out = []
    for j in jobs:
        points = j.get("resumed") if j["status"] == "done" else None
        if isinstance(points, list) and points:
            where = ", ".join(f"step {p.get('global_step')} (epoch {p.get('epoch')}, code {str(p.get('git_commit') or '?')[:12]})"
                              for p in points if isinstance(p, dict))
            out.append(f"job {j['job']} ({' '.join(j.get('overrides') or [])}) from {where}")
    return out


def shared_jobs(jobs: list[dict], table: str | None = None) -> list[dict]:
    """The finished jobs copied from a run of the same settings (``reuse_runs=true``: their
    record's ``shared_from``, relative to ``paths.log_dir``) trained for another sweep. Not a copy
    of ``table``'s own published record (``shared_record``), which its records keep as the table's
    own run (:func:`~equipose.report.records.write_records`)."""
    return [j for j in jobs if j["status"] == "done" and j.get("shared_from")
            and not (table is not None and copies_own_record(j, table))]


def shared_notes(jobs: list[dict], table: str | None = None) -> list[str]:
    """One line per job of :func:`shared_jobs`: the row's seed is that run."""
    return [f"job {j['job']} ({' '.join(j.get('overrides') or [])}) is the run of {j['shared_from']} (the same settings)"
            for j in shared_jobs(jobs, table)]


def publish(folders: str | list[str], table: str, out_dir: str, *, wandb: bool = False, allow_mixed_data: bool = False,
            records: bool = True, invocation: str | None = None, replace: bool = False) -> dict:
    """Write ``<out_dir>/<table>.{md,csv,seeds.csv,png}`` from a multirun folder, or from several
    (their jobs pooled: :func:`~equipose.report.load.load_folders`, checked by
    :func:`~equipose.report.pooling.check_pooling`); return their paths. With ``records`` (the
    default) the jobs' records are copied to ``<out_dir>/records/<table>/``.

    With ``wandb`` the table and the figure are also logged to an offline wandb run
    (``<out_dir>/wandb``, job type ``report``). ``invocation``: the command line to state in
    the markdown (default: the one that publishes these folders). The records of another sweep
    already published under ``<out_dir>/records/<table>/`` (a folder that is none of ``folders``
    and that no job copies) would be deleted: that is refused unless ``replace``.

    Raises
    ------
    ReportError
        Bad input (a folder that does not exist or holds no job, a truncated file, one
        (setting, seed) in two folders, two recipes or data sets, two rows of one label), records
        of another sweep in the way (without ``replace``), or an output folder that cannot be
        written.
    """
    if table not in PAPER_TABLES:
        raise ReportError(f"unknown table {table!r}; choose one of {sorted(PAPER_TABLES)}.")
    ref = PAPER_TABLES[table]
    folders = [folders] if isinstance(folders, str) else list(folders)
    jobs, rows = table_rows(folders, table, allow_mixed_data)
    if records and not replace:
        _check_no_other_records(jobs, folders, out_dir, table)
    key, series = ref["key"], ref.get("series")
    label = lambda r: r.label(key, series)  # noqa: E731
    check_labels(rows, label)
    rows.sort(key=lambda r: _order(label(r)))
    labels = [label(r) for r in rows]
    commands = [ref["command"] if "command" in ref and not _is_sweep(folder) else sweep_command(folder) for folder in folders]
    paths = {ext: os.path.join(out_dir, f"{table}.{ext}") for ext in ("md", "csv", "seeds.csv", "png")}
    commits = sorted({(j.get("git_commit") or "?")[:12] + (" (with uncommitted changes)" if j.get("git_dirty") else "")
                      for j in jobs if j["status"] == "done"})
    wall = sum(r.wall_s for r in rows)
    # a shared job's run time is that of the run it copies, trained once for another table or sweep
    shared = shared_jobs(jobs, table)
    shared_wall = sum(j["wall_s"] or 0.0 for j in shared)
    # first start to last end of each folder's sweep (pooled sweeps may have run days apart)
    spans = [_span([j for j in jobs if os.path.dirname(j["dir"]) == os.path.normpath(f)]) for f in folders]
    seeds = sorted({s for r in rows for s in r.seeds})
    columns = present_columns(rows, table_columns(table))
    notes = nan_notes(rows, columns, label)
    invocation = invocation or (f"python -m equipose.report {' '.join(shown_path(f) for f in folders)} --table {table} "
                                f"--out {shown_path(out_dir)}")
    lines = [f"# {table}", "", f"{ref['caption']}.", "",
             *(f"- command: `{command}`" for command in commands),
             f"- git commit of the jobs: {', '.join(commits) or 'n/a'}",
             f"- jobs: {sum(r.done for r in rows)} finished of {sum(r.jobs for r in rows)}, seeds {seeds}",
             *(f"- data: {label}, a rendered stand-in, not the release" for label in data_labels(jobs)),
             *(f"- environment: {env}" for env in environments(jobs)),
             *(f"- restarted: {note}" for note in restart_notes(jobs)),
             *(f"- shared: {note}" for note in shared_notes(jobs, table)),
             f"- wall time: {_hours(wall)} summed over the jobs"
             + ((f" ({_hours(shared_wall)} of it in 1 shared job, the run time of the run it copies)" if len(shared) == 1
                 else f" ({_hours(shared_wall)} of it in {len(shared)} shared jobs, the run times of the runs they copy)")
                if shared else "")
             + "".join(f"; {_hours(span)} from the first start to the last end" + (f" of {os.path.basename(os.path.normpath(f))}" if len(folders) > 1 else "")
                       for f, span in zip(folders, spans) if span)
             + f"; {os.cpu_count()} CPU cores",
             f"- written {dt.datetime.now(dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} by `{invocation}`",
             "", format_markdown(rows, table), ""]
    if notes:
        lines += ["Notes:", "", *(f"- {n}" for n in notes), ""]
    lines += ["Per-seed values (the metric the figure shows first; every metric: "
              f"[{table}.seeds.csv]({table}.seeds.csv)):", ""]
    first = _plot_metrics(table, rows)[0][1]
    for lab, r in zip(labels, rows):
        per_seed = ", ".join(f"seed {s}: {v:.3f}" for s, v in zip(r.seeds, r.values.get(first, [])))
        lines.append(f"- {lab}: " + (per_seed or "no finished job yet"))
    try:
        os.makedirs(out_dir, exist_ok=True)
        with open(paths["md"], "w") as f:
            f.write("\n".join(lines) + "\n")
        write_csv(rows, paths["csv"], table)
        write_seeds_csv(rows, paths["seeds.csv"], table)
        metrics = _plot_metrics(table, rows)
        if ref.get("curve"):  # a Figure outside pyplot's state: nothing to close
            fewshot_curve(_curves(rows, key, series), metrics, ref["caption"], paths["png"])
        else:
            bar_chart(labels, rows, metrics, reference_rows(table), ref["caption"], paths["png"], ref.get("aliases"))
    except OSError as e:
        raise ReportError(f"cannot write {e.filename or out_dir} ({e.strerror}): pass --out a folder you can write.") from None
    if records:
        paths["records"] = write_records(jobs, folders, commands, out_dir, table)
    if wandb:
        _log_wandb(table, paths, out_dir)
    return paths


def _check_no_other_records(jobs: list[dict], folders: list[str], out_dir: str, table: str) -> None:
    """A ``ReportError`` naming the records folders of ``table`` under ``out_dir`` that publishing
    ``folders`` would delete: those that are not one of ``folders`` (by name, or the folder
    itself), and that no job copies (``shared_record``)."""
    root = table_records_dir(out_dir, table)
    existing = set(folder_names(out_dir, table))
    kept = {os.path.basename(os.path.normpath(f)) for f in folders}
    kept |= {os.path.relpath(os.path.realpath(f), os.path.realpath(root)).split(os.sep)[0] for f in folders
             if not os.path.relpath(os.path.realpath(f), os.path.realpath(root)).startswith("..")}
    kept |= {str(j["shared_record"]).split("/")[1] for j in jobs if str(j.get("shared_record", "")).startswith(f"{table}/")}
    others = sorted(existing - kept)
    if others:
        shown = ", ".join(shown_path(os.path.join(root, n)) for n in others)
        raise ReportError(f"{shown}: records of {table} published from another sweep, which publishing "
                          f"{', '.join(shown_path(f) for f in folders)} into {shown_path(out_dir)} would delete. Pass those "
                          f"folders too to pool them, or --replace to replace them with these.")


def publish_from_records(table: str, out_dir: str, **kw) -> dict:
    """Rebuild ``<out_dir>/<table>.*`` from its committed records (``<out_dir>/records/<table>/``)
    alone: :func:`publish` of the record folders, which leaves the records as they are."""
    folders = record_folders(out_dir, table)
    if not folders:
        raise ReportError(f"no records of the table {table} under {table_records_dir(out_dir, table)}: publish it from its run "
                          f"folders first (python -m equipose.report <folders> --table {table} --out {out_dir}).")
    return publish(folders, table, out_dir, records=False,
                   invocation=f"python -m equipose.report --from-records --table {table} --out {shown_path(out_dir)}", **kw)


def _order(label: str):
    """Numbers in numeric order (L, levels, views; ``3 (i2s)`` by its number, then its curve's
    name), other labels as the sweep lists them."""
    number, _, curve = label.partition(" (")
    try:
        return (0, float(number), curve)
    except ValueError:
        return (1, 0.0, "")


def _curves(rows: list[Row], key: str, series: str | None) -> dict:
    """``{curve name: [(x, row), ...]}``: x the value of ``key``, the curve the value of
    ``series`` (``ours`` where a row does not set it: the recipe's method)."""
    curves: dict = {}
    for r in rows:
        name = (override_value(r.setting, series) if series else None) or "ours"
        curves.setdefault(name, []).append((float(override_value(r.setting, key)), r))
    return curves


def _log_wandb(table: str, paths: dict, out_dir: str) -> None:
    import csv

    import wandb

    with open(paths["csv"]) as f:
        data = list(csv.reader(f))
    run = wandb.init(project="equipose", job_type="report", name=f"report-{table}", dir=out_dir, mode="offline", reinit=True)
    run.log({f"{table}/table": wandb.Table(columns=data[0], data=data[1:]), f"{table}/figure": wandb.Image(paths["png"])})
    run.finish()
