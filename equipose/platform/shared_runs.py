"""One training per setting across tables: with ``reuse_runs=true`` a job whose settings some
finished run under ``paths.log_dir`` already trained is not trained again — that run is
copied into the job's folder, and its record says where from. With ``reuse_records=true`` the
published records (``paths.records_dir``: ``results/records/<table>/<sweep>/<job>/``, committed
with the tables) are searched too, after ``paths.log_dir``: on a fresh clone, where ``runs/`` is
empty, a table's new seeds then share the rows other tables published instead of training
them again. A record holds the metrics, the configuration and the run time only, so such a copy
has no checkpoint, predictions or plots (an evaluation table's reference, which needs the
checkpoint, does not take one).

Several tables hold the same run: the default row of the methods, parametrization, loss,
mapper, lmax and equivariant tables, the weights table's ``paper`` row, the 5-trial table's
seeds, the convergence table's longest schedule and the few-shot table's full-data rows (every
view of a rendered folder, :func:`equipose.platform.outputs.comparable_config`) are, seed by
seed, one configuration.

- :func:`find_finished_run` — the finished run of a configuration under a log folder.
- :func:`copy_finished_run` — that run copied into a job's folder (``metrics.json`` with
  ``shared_from``, its predictions, plots and checkpoints; ``times.json`` its run time).

"Finished" and "the same settings" are what a re-run's skip means (:mod:`equipose.platform.ledger`):
test metrics in ``metrics.json``, and the same fingerprint or the same comparable configuration.
A run is shared only on the same data: where the job's data folder exists, a run whose record
holds another ``data_fingerprint`` is not copied (the same settings read a folder that changed).
"""

from __future__ import annotations

import glob
import json
import os
import shutil

from .outputs import LAST, METRICS, atomic_write_text, is_finished, ran_these_settings, read_record, run_times

__all__ = ["find_finished_run", "copy_finished_run", "copy_in_progress", "PATTERNS", "RECORD_PATTERN"]

# run folders under paths.log_dir: single runs (train/<name>/<time>, or a hydra.run.dir such as
# reproduce's train/<experiment>_reference) and sweep jobs (train/multirun/<sweep>/<job>)
PATTERNS = ("train/*/metrics.json", "train/*/*/metrics.json", "train/multirun/*/*/metrics.json")
# published records under paths.records_dir: <table>/<sweep folder>/<job>/metrics.json (equipose.report.records)
RECORD_PATTERN = "*/*/*/metrics.json"
COPIED = ("predictions.csv", "error_histograms.png", "degree_fit.png", "train.log", "plots", "checkpoints")
LINKED = ("predictions.csv", "checkpoints")
"""What a copy shares with its source as hard links: the files every writer replaces with a new
file (``os.replace``: checkpoints through :class:`~equipose.platform.checkpoints.AtomicCheckpointIO`,
``predictions.csv`` through :func:`~equipose.platform.outputs.atomic_write_text`), so that a later
run in the copy's folder never changes the source's. Everything else of :data:`COPIED` (figures a
later run redraws in place, the log it appends to) is copied."""
REQUIRED = ("predictions.csv", LAST)
"""What a finished run under ``runs/`` must still hold to be copied (a published record is metrics only)."""


def _is_finished(record: dict) -> bool:
    """Whether a run's record is a finished run's (:func:`~equipose.platform.outputs.is_finished`)
    with its configuration (one being written, or not one of ours, is not a candidate)."""
    return is_finished(record) and isinstance(record.get("config"), dict)


def _candidates(root: str, patterns, fingerprint: str, config: dict, exclude: str | None,
                recorded_time: bool = False, data: str | None = None) -> list[tuple]:
    """(restarted, finished at, folder) of every finished, original run of these settings under
    ``root``: finished at the modification time of its ``metrics.json``, or with
    ``recorded_time`` (published records, whose files are as old as the checkout) the end its
    ``times.json`` recorded. A run of ``runs/`` (not ``recorded_time``) that lost a file of
    :data:`REQUIRED`, a run whose record holds a ``data_fingerprint`` other than ``data`` (where
    both are known: the same settings on other data), and a ``metrics.json`` that cannot be read,
    are passed over with a line saying so."""
    found = []
    for pattern in patterns:
        for path in glob.glob(os.path.join(root, pattern)):
            folder = os.path.dirname(path)
            if exclude is not None and os.path.realpath(folder) == os.path.realpath(exclude):
                continue
            record = read_record(path)
            if not record:
                print(f"[equipose] {path} cannot be read: that run is not considered for sharing")
                continue
            if not _is_finished(record) or "shared_from" in record:
                continue
            if ran_these_settings(record, fingerprint, config):
                ran_on = record.get("data_fingerprint")
                if data is not None and ran_on is not None and ran_on != data:
                    print(f"[equipose] {folder} ran these settings on other data (data_fingerprint {ran_on}, this job's "
                          f"{data}): not copied from")
                    continue
                lost = [] if recorded_time else [name for name in REQUIRED if not os.path.isfile(os.path.join(folder, name))]
                if lost:
                    print(f"[equipose] {folder} ran these settings but has lost {', '.join(lost)}: not copied from")
                    continue
                end = run_times(folder)[1] if recorded_time else None
                found.append((bool(record.get("resumed")), os.path.getmtime(path) if end is None else end, folder))
    return found


def find_finished_run(log_dir: str, fingerprint: str, config: dict, exclude: str | None = None,
                      records_dir: str | None = None, data: str | None = None) -> str | None:
    """The folder of a finished run of ``config`` under ``log_dir`` — or, where there is none and
    ``records_dir`` is given, its published record there — or None.

    Parameters
    ----------
    log_dir : str
        ``paths.log_dir``; searched with :data:`PATTERNS`.
    fingerprint, config : str, dict
        :func:`config_fingerprint` and the resolved configuration of the job asked for.
    exclude : str, optional
        The job's own folder.
    records_dir : str, optional
        ``paths.records_dir`` (``reuse_records=true``); searched with :data:`RECORD_PATTERN`,
        only when ``log_dir`` holds no such run (a run there has its checkpoints).
    data : str, optional
        The :func:`~equipose.platform.provenance.data_fingerprint` of the data the job would
        read; a run recorded on other data is not a candidate. None (the data not there yet, e.g.
        rendered on first use): not compared.

    Returns
    -------
    str or None
        Of several, a run that was never restarted first, then the earliest finished (of records,
        by the end their ``times.json`` recorded). A copy
        (a record with ``shared_from``) is never a candidate, only the run it copies, so that
        every table that shares a run shares the same one.
    """
    found = _candidates(log_dir, PATTERNS, fingerprint, config, exclude, data=data)
    if not found and records_dir is not None:
        found = _candidates(records_dir, (RECORD_PATTERN,), fingerprint, config, exclude, recorded_time=True, data=data)
    return min(found)[2] if found else None


def _link_or_copy(src: str, dst: str) -> None:
    """A hard link (checkpoints: one file on disk for both folders; :data:`LINKED` only), or a copy."""
    if os.path.isdir(src):
        shutil.copytree(src, dst, copy_function=_link_or_copy, dirs_exist_ok=True)
        return
    if os.path.exists(dst):
        return  # copied already (an earlier attempt of this job)
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _copy(src: str, dst: str) -> None:
    if os.path.isdir(src):
        shutil.copytree(src, dst, dirs_exist_ok=True)
    elif not os.path.exists(dst):
        shutil.copy2(src, dst)


def _copy_log(src: str, dst: str) -> None:
    """The source's training log appended to the copy's own (which Hydra opened when the job
    started, and which would otherwise stay empty)."""
    marker = f"[equipose] a copy of {os.path.dirname(os.path.abspath(src))}; its training log follows\n"
    if os.path.isfile(dst):
        with open(dst, errors="replace") as f:
            if marker in f.read():
                return  # appended by an earlier attempt of this job
    with open(src, errors="replace") as f:
        text = f.read()
    with open(dst, "a") as f:
        f.write(marker + text)


def _outside(path: str, root: str) -> bool:
    """Whether ``path`` lies outside the folder ``root`` (links resolved)."""
    return os.path.relpath(os.path.realpath(path), os.path.realpath(root)).startswith("..")


def copy_in_progress(folder: str) -> bool:
    """Whether ``folder`` holds the start of a copy (:func:`copy_finished_run`'s ``times.json``,
    which no training writes into its own folder): without a finished record beside it, a job
    stopped while it was copied."""
    return os.path.isfile(os.path.join(folder, "times.json"))


def copy_finished_run(src: str, dst: str, log_dir: str, record_fields: dict, records_dir: str | None = None) -> dict:
    """Copy the finished run ``src`` into the job folder ``dst``.

    Parameters
    ----------
    src, dst : str
        The finished run's folder and the job's.
    log_dir : str
        ``shared_from`` is written relative to it (the folders move with ``runs/``).
    record_fields : dict
        Fields of the job's own ``metrics.json`` that replace the copied run's (``output_dir``,
        ``overrides``: what this job was asked as).
    records_dir : str, optional
        ``paths.records_dir``: where ``src`` is a published record under it, the copy's record
        also gains ``shared_record`` (``<table>/<sweep>/<job>``, relative to it), so that a table
        published again from copies of its own records keeps them as its own runs
        (:func:`equipose.report.records.write_records`).

    Returns
    -------
    dict
        ``{"val", "test"}`` of the copied run (what :func:`train` returns).
    """
    from lightning.pytorch.utilities.rank_zero import rank_zero_only

    with open(os.path.join(src, METRICS)) as f:
        record = json.load(f)
    if getattr(rank_zero_only, "rank", 0) != 0:  # the other processes of a multi-process run write nothing
        return {"val": record.get("val", {}), "test": record["test"]}
    # times.json first: it marks the folder as a copy in progress (a training writes none), so that
    # a copy stopped after the checkpoints is made again rather than resumed from them
    start, end = run_times(src)
    atomic_write_text(os.path.join(dst, "times.json"), json.dumps({"start": start, "end": end}))
    for name in COPIED:
        source, target = os.path.join(src, name), os.path.join(dst, name)
        if not os.path.exists(source):
            continue
        if name == "train.log":
            _copy_log(source, target)
        elif name in LINKED:
            _link_or_copy(source, target)
        else:
            _copy(source, target)
    record = {**record, **record_fields, "shared_from": os.path.relpath(src, log_dir)}
    if records_dir is not None and not _outside(src, records_dir):
        record["shared_record"] = os.path.relpath(os.path.realpath(src), os.path.realpath(records_dir))
    atomic_write_text(os.path.join(dst, METRICS), json.dumps(record, indent=2, default=str))
    print(f"[equipose] the same settings finished in {src}: copied here instead of training again "
          f"(reuse_runs=false{' reuse_records=false' if _outside(src, log_dir) else ''} trains)")
    return {"val": record.get("val", {}), "test": record["test"]}
