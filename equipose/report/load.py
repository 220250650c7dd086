"""Load the jobs of a multirun folder (or of a table's records, which have the same layout): one
dict per job folder — its ``metrics.json`` (or ``failed.json``), its status and its times. A file
that cannot be read is a :class:`~equipose.report.errors.ReportError` naming it."""

from __future__ import annotations

import json
import os

from equipose.platform.guard import FAILED
from equipose.platform.outputs import METRICS, RunLock, is_finished, run_times

from .errors import ReportError
from .rows import job_seed, job_setting

__all__ = ["load_jobs", "load_folders", "read_json", "job_wall_seconds"]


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


def load_jobs(folder: str) -> list[dict]:
    """Every ``<folder>/<n>/metrics.json`` (finished or not) and ``failed.json``, with its
    ``wall_s``, ``start`` and ``end`` (:func:`_times`) and its status: done, unfinished, failed,
    or running (a process holds the job's run lock, whatever an earlier attempt left:
    :meth:`equipose.platform.outputs.RunLock.held`).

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
        for fname, status in ((METRICS, "done"), (FAILED, "failed")):
            f = os.path.join(path, fname)
            if os.path.isfile(f):
                data = read_json(f)
                if not isinstance(data, dict):
                    raise ReportError(f"{f} holds no JSON object: re-run that job, or move its folder out of the sweep.")
                if status == "done" and not is_finished(data):
                    status = "unfinished"
                if status != "done" and RunLock(path).held():  # an attempt in progress: not (yet) failed
                    status = "running"
                start, end = _times(path) if status == "done" else (None, None)
                wall = None if start is None or end is None else max(0.0, end - start)
                jobs.append({**data, "job": name, "dir": path, "file": fname, "status": status, "wall_s": wall, "start": start,
                             "end": end})
                break
    if not jobs:
        raise ReportError(f"no job folder with {METRICS} or {FAILED} under {folder}: is it a multirun folder "
                          f"(runs/<task>/multirun/<name>) whose jobs have started?")
    return jobs


def load_folders(folders: list[str], per_seed: bool = False, environment: tuple = ()) -> list[dict]:
    """The jobs of several multirun folders of one table (:func:`load_jobs` of each): a sweep and
    the sweeps that added seeds to some of its rows. A finished (setting, seed) may come from one
    folder only: two runs of it would be averaged as two seeds. ``per_seed``, ``environment``:
    as :func:`~equipose.report.rows.job_setting`."""
    jobs, seen = [], {}
    for folder in folders:
        for job in load_jobs(folder):
            if job["status"] == "done":
                key = (job_setting(job, per_seed, environment), job_seed(job))
                if key in seen and not seen[key].startswith(os.path.join(folder, "")):
                    raise ReportError(f"seed {key[1]} of the setting {' '.join(key[0]) or '(defaults)'} is in both "
                                     f"{seen[key]} and {job['dir']}: report each (setting, seed) from one folder.")
                seen[key] = job["dir"]
            jobs.append(job)
    return jobs
