"""Publish one table: ``<out>/<table>.md``, ``.csv`` and ``.png`` from its multirun folder (or
folders: a sweep and the sweeps that added seeds to some of its rows).

The markdown states what produced it — the exact command of each folder (from its
``multirun.yaml``), the git commit(s) of the jobs, the number of seeds, the wall time (the sum
over jobs of their run time, from each job folder's files, and the span from the first job's
start to the last job's end, per folder) and the machine's CPU count — then the table with the paper's
rows, and the per-seed values.
"""

from __future__ import annotations

import datetime as dt
import math
import os

from omegaconf import OmegaConf

from .aggregate import _label, _value, aggregate, format_markdown, load_folders, write_csv
from .figures import bar_chart, fewshot_curve
from .paper_tables import PAPER_TABLES, reference_rows, table_columns

__all__ = ["publish", "sweep_command"]


def sweep_command(folder: str) -> str:
    """``python train.py -m <overrides>`` (or eval.py) as the folder's ``multirun.yaml`` records it,
    without ``paths.*`` overrides (where this machine kept its data and runs: they do not change
    a result, and the folder name ignores them too)."""
    path = os.path.join(folder, "multirun.yaml")
    if not os.path.isfile(path):
        return "(no multirun.yaml in the folder)"
    cfg = OmegaConf.load(path)
    task = OmegaConf.select(cfg, "task", default="train")
    overrides = [o for o in OmegaConf.select(cfg, "hydra.overrides.task", default=[]) or []
                 if not o.lstrip("+~").startswith("paths.")]
    return " ".join([f"python {task}.py -m", *overrides])


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.2f} h ({seconds / 60:.0f} min)"


def _span(jobs: list[dict]) -> float | None:
    starts, ends = [], []
    for j in jobs:
        start = os.path.join(j["dir"], ".hydra", "config.yaml")
        end = os.path.join(j["dir"], "metrics.json")
        if j["status"] == "done" and os.path.isfile(start) and os.path.isfile(end):
            starts.append(os.path.getmtime(start))
            ends.append(os.path.getmtime(end))
    return max(ends) - min(starts) if starts else None


def _plot_metrics(table: str, rows: list[dict]) -> list[tuple[str, str]]:
    columns = table_columns(table)
    if "avg" in columns:  # the SYMSOL tables
        return [("average log-likelihood", "loglik")]
    asym = any(not math.isnan(r.get("asymmetric/median_deg", (math.nan,))[0]) for r in rows)
    if asym:
        return [("median error, non-symmetric classes (°)", "asymmetric/median_deg"),
                ("Acc@30°, non-symmetric classes", "asymmetric/acc30"), ("Acc@15°, all classes", "acc15")]
    return [("median error (°)", "median_deg"), ("Acc@30°", "acc30"), ("Acc@15°", "acc15")]


def publish(folders: str | list[str], table: str, out_dir: str, *, wandb: bool = False) -> dict:
    """Write ``<out_dir>/<table>.{md,csv,png}`` from a multirun folder, or from several (their
    jobs pooled: :func:`~equipose.report.aggregate.load_folders`); return their paths.

    With ``wandb`` the table and the figure are also logged to an offline wandb run
    (``<out_dir>/wandb``, job type ``report``).
    """
    if table not in PAPER_TABLES:
        raise ValueError(f"unknown table {table!r}; choose one of {sorted(PAPER_TABLES)}.")
    ref = PAPER_TABLES[table]
    folders = [folders] if isinstance(folders, str) else list(folders)
    jobs = load_folders(folders, per_seed=ref.get("per_seed", False))
    rows = aggregate(jobs, per_seed=ref.get("per_seed", False))
    key, series = ref["key"], ref.get("series")
    rows.sort(key=lambda r: _order(_label(r["setting"], key, series)))
    labels = [_label(r["setting"], key, series) for r in rows]
    os.makedirs(out_dir, exist_ok=True)
    paths = {ext: os.path.join(out_dir, f"{table}.{ext}") for ext in ("md", "csv", "png")}
    commits = sorted({(j.get("git_commit") or "?")[:12] + (" (with uncommitted changes)" if j.get("git_dirty") else "")
                      for j in jobs if j["status"] == "done"})
    wall = sum(r["wall_s"] for r in rows)
    # first start to last end of each folder's sweep (pooled sweeps may have run days apart)
    spans = [_span([j for j in jobs if os.path.dirname(j["dir"]) == os.path.normpath(f)]) for f in folders]
    seeds = sorted({s for r in rows for s in r["seeds"]})
    lines = [f"# {table}", "", f"{ref['caption']}.", "",
             *(f"- command: `{sweep_command(folder)}`" for folder in folders),
             f"- git commit of the jobs: {', '.join(commits) or 'n/a'}",
             f"- jobs: {sum(r['done'] for r in rows)} finished of {sum(r['jobs'] for r in rows)}, seeds {seeds}",
             f"- wall time: {_hours(wall)} summed over the jobs"
             + "".join(f"; {_hours(span)} from the first start to the last end" + (f" of {os.path.basename(os.path.normpath(f))}" if len(folders) > 1 else "")
                       for f, span in zip(folders, spans) if span)
             + f"; {os.cpu_count()} CPU cores",
             f"- written {dt.datetime.now(dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} by "
             f"`python -m equipose.report {' '.join(os.path.relpath(f) for f in folders)} --table {table} --out {os.path.relpath(out_dir)}`",
             "", format_markdown(rows, table), "", "Per-seed values (the metric the figure shows first):", ""]
    first = _plot_metrics(table, rows)[0][1]
    for lab, r in zip(labels, rows):
        lines.append(f"- {lab}: " + ", ".join(f"seed {s}: {v:.3f}" for s, v in zip(r["seeds"], r["values"].get(first, []))))
    with open(paths["md"], "w") as f:
        f.write("\n".join(lines) + "\n")
    write_csv(rows, paths["csv"], table)
    metrics = _plot_metrics(table, rows)
    if ref.get("curve"):
        fig = fewshot_curve(_curves(rows, key, series), metrics, ref["caption"], paths["png"])
    else:
        fig = bar_chart(labels, rows, metrics, reference_rows(table), ref["caption"], paths["png"], ref.get("aliases"))
    if wandb:
        _log_wandb(table, paths, out_dir)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return paths


def _order(label: str):
    """Numbers in numeric order (L, levels, views; ``3 (i2s)`` by its number, then its curve's
    name), other labels as the sweep lists them."""
    number, _, curve = label.partition(" (")
    try:
        return (0, float(number), curve)
    except ValueError:
        return (1, 0.0, "")


def _curves(rows: list[dict], key: str, series: str | None) -> dict:
    """``{curve name: [(x, row), ...]}``: x the value of ``key``, the curve the value of
    ``series`` (``ours`` where a row does not set it: the recipe's method)."""
    curves: dict = {}
    for r in rows:
        name = (_value(r["setting"], series) if series else None) or "ours"
        curves.setdefault(name, []).append((float(_value(r["setting"], key)), r))
    return curves


def _log_wandb(table: str, paths: dict, out_dir: str) -> None:
    import csv

    import wandb

    with open(paths["csv"]) as f:
        data = list(csv.reader(f))
    run = wandb.init(project="equipose", job_type="report", name=f"report-{table}", dir=out_dir, mode="offline", reinit=True)
    run.log({f"{table}/table": wandb.Table(columns=data[0], data=data[1:]), f"{table}/figure": wandb.Image(paths["png"])})
    run.finish()
