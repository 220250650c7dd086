"""A table's rows: its jobs grouped by setting (the overrides other than the seed and those that
say how a job ran), each a :class:`Row` of per-seed values and their mean ± standard deviation."""

from __future__ import annotations

import math
import os
from collections import defaultdict
from dataclasses import dataclass, field

from equipose.platform.outputs import HOW_A_JOB_RUNS

from .paper_tables import PAPER_TABLES, table_columns
from .statistics import as_float, mean_std

__all__ = ["Row", "aggregate", "trial_summary", "job_setting", "job_seed", "seed_order", "environment_label", "override_value",
           "row_label", "present_columns", "nan_notes"]


@dataclass
class Row:
    """One row of a table.

    Attributes
    ----------
    setting : tuple of str
        The row's key: its jobs' overrides less the seed (:func:`job_setting`), sorted.
    jobs, done, failed, running : int
        Its jobs, and how many of them finished, failed, or are being run now.
    seeds : list
        The seeds of the finished jobs, sorted.
    values : dict
        ``{metric key: [value per finished job]}``, in the order of ``seeds``.
    stats : dict
        ``{metric key: (mean, sample std)}`` of ``values`` (:func:`~equipose.report.statistics.mean_std`).
    wall_s : float
        The finished jobs' run times, summed (seconds).
    members : list of dict
        The finished jobs (:func:`~equipose.report.load.load_jobs`), in the order of ``seeds``.
    """

    setting: tuple
    jobs: int
    done: int
    failed: int
    running: int
    seeds: list
    values: dict
    stats: dict
    wall_s: float
    members: list = field(default_factory=list)

    def mean_std(self, key: str) -> tuple[float, float]:
        """(mean, std) of a metric, (NaN, NaN) where no finished job recorded it."""
        return self.stats.get(key, (math.nan, math.nan))

    def label(self, key: str | None, series: str | None = None) -> str:
        """The row's name in a table keyed by ``key`` (:func:`row_label`)."""
        return row_label(self.setting, key, series)

    @property
    def minutes_per_run(self) -> float:
        """Mean wall time of the finished jobs, in minutes (NaN without one)."""
        return self.wall_s / self.done / 60 if self.done else math.nan


def job_seed(job: dict) -> str:
    """The job's seed: its ``seed=`` override, else the ``seed`` its metrics.json records."""
    for o in job.get("overrides", []):
        if o.startswith("seed="):
            return o.split("=", 1)[1]
    return str(job.get("seed", 0))


def seed_order(job: dict):
    """Sort key of jobs by seed: integer seeds in numeric order, then the others by name."""
    seed = job_seed(job)
    return (0, int(seed), "") if seed.lstrip("-").isdigit() else (1, 0, seed)


def environment_label(job: dict, fields: tuple) -> str:
    """The job's environment as a row label: the values of ``fields`` of its
    ``metrics.json["environment"]`` (:func:`equipose.platform.provenance.environment`) joined by
    " · ", ``torch_threads`` as "N thread(s)"; "not recorded" for a job without one."""
    env = job.get("environment")
    if not isinstance(env, dict):
        return "not recorded"
    parts = []
    for name in fields:
        value = env.get(name)
        parts.append(f"{value} thread{'' if value == 1 else 's'}" if name == "torch_threads" else str(value))
    return " · ".join(parts)


def job_setting(job: dict, per_seed: bool = False, environment: tuple = ()) -> tuple:
    """A job's row key: its overrides less the seed and those that say how it ran
    (:data:`~equipose.platform.outputs.HOW_A_JOB_RUNS`), sorted; an evaluation's ``ckpt_path``
    too, which names the trained run its seed is (an evaluation sweep over several checkpoints
    reads each setting once per seed). ``per_seed``: the seed kept (one
    row per seed, the 5-trial table); ``environment``: fields of the job's recorded environment
    added as an ``environment=<label>`` entry (:func:`environment_label`; one row per
    environment, the cross-environment table)."""
    ignored = HOW_A_JOB_RUNS if per_seed else (*HOW_A_JOB_RUNS, "seed=")
    if job.get("task") == "eval" and not per_seed:  # an evaluation's checkpoint is its seed's run (eval records its seed)
        ignored = (*ignored, "ckpt_path=")
    overrides = [o for o in job.get("overrides", []) if not o.startswith(ignored)]
    if per_seed and not any(o.startswith("seed=") for o in overrides):
        overrides.append(f"seed={job.get('seed', 0)}")
    if environment:
        overrides.append(f"environment={environment_label(job, environment)}")
    return tuple(sorted(overrides))


def aggregate(jobs: list[dict], columns=None, per_seed: bool = False, environment: tuple = ()) -> list[Row]:
    """One :class:`Row` per setting, in the order the settings first appear among ``jobs``: the
    per-seed values of each test metric in ``columns`` (metrics.json test keys; default: every
    column of every paper table) over its finished jobs, and their mean ± sample std.
    ``per_seed``: one row per seed instead (the 5-trial table); ``environment``: one row per
    recorded environment too (:func:`job_setting`)."""
    if columns is None:
        columns = sorted({k for t in [None, *PAPER_TABLES] for k in table_columns(t).values()})
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for job in jobs:
        groups[job_setting(job, per_seed, environment)].append(job)
    rows = []
    for setting, members in groups.items():
        done = sorted((j for j in members if j["status"] == "done"), key=seed_order)  # values in the order of "seeds"
        values = {c: [as_float(j["test"][c]) for j in done if c in j["test"]] for c in columns}
        rows.append(Row(setting=setting, jobs=len(members), done=len(done), failed=sum(j["status"] == "failed" for j in members),
                        running=sum(j["status"] == "running" for j in members), seeds=sorted(j.get("seed", 0) for j in done),
                        values=values, stats={c: mean_std(v) for c, v in values.items()},
                        wall_s=sum(j["wall_s"] or 0.0 for j in done), members=done))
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


def present_columns(rows: list[Row], columns: dict) -> dict:
    """The columns, less the asymmetric class means where no job of ours recorded them (a
    release without symmetry records); a column some job recorded as NaN stays (it reads "n/a",
    with a note)."""
    return {h: k for h, k in columns.items() if not k.startswith("asymmetric/") or any(r.values.get(k) for r in rows)}


def nan_notes(rows: list[Row], columns: dict, label) -> list[str]:
    """One line per job whose value of a column is not a number (a NaN median: the column's
    mean reads "n/a"), naming the row, the job folder, its seed and the metric."""
    notes = []
    for r in rows:
        for header, key in columns.items():
            for j in r.members:
                v = j["test"].get(key)
                if v is not None and math.isnan(as_float(v)):
                    notes.append(f"{header} of the row {label(r)} is n/a: job {os.path.relpath(j['dir'])} (seed {job_seed(j)}) "
                                 f"recorded {key} = {v!r} in its metrics.json.")
    return notes


def trial_summary(rows: list[Row], summarised: bool) -> list[Row]:
    """A per-seed table's rows (the 5-trial table) or a per-environment one's, and after them one
    ``μ ± σ`` :class:`Row`: the mean and sample standard deviation over those rows' values of each
    metric, as the paper's μ and σ rows. ``summarised`` false (any
    other table) or fewer than two rows: the rows as they are."""
    if not summarised or len(rows) < 2:
        return rows
    values = {k: [v for r in rows for v in r.values.get(k, [])] for k in {k for r in rows for k in r.values}}
    summary = Row(setting=("μ ± σ",), jobs=sum(r.jobs for r in rows), done=sum(r.done for r in rows),
                  failed=sum(r.failed for r in rows), running=0, seeds=sorted(s for r in rows for s in r.seeds),
                  values=values, stats={k: mean_std(v) for k, v in values.items()}, wall_s=sum(r.wall_s for r in rows))
    return [*rows, summary]
