"""A published table's per-job records, committed beside it so that the table survives a change
of machine (``runs/`` does not): ``<out>/records/<table>/<sweep folder>/``.

Layout of one table's records::

    records/<table>/<sweep folder name>/sweep.json     {"command": ..., "folder": ..., "position": ...}: the sweep
                                                       as run, and its place among the folders published
    records/<table>/<sweep folder name>/<job>/metrics.json   the job's metrics.json (or failed.json)
    records/<table>/<sweep folder name>/<job>/config.yaml    its resolved configuration
    records/<table>/<sweep folder name>/<job>/times.json     {"start": ..., "end": ...}: its run time

Machine paths are not kept: the job's folder, the folders its ``paths.*=`` overrides named, the
checkout it ran from, the working directory and the home directory in the copied files read
``<output_dir>``, ``<data_dir>`` (etc.), ``<root_dir>`` and ``<home>``. A records folder has the
layout of a multirun folder, so :func:`~equipose.report.load.load_jobs` reads it as one, and
the table rebuilt from it (``python -m equipose.report --from-records``) has the same CSV.

Training jobs with ``reuse_records=true`` read these records back (``paths.records_dir``,
:mod:`equipose.platform.shared_runs`): on a fresh clone a sweep's job whose settings a record
holds is that record, copied. A job so copied from the same table's own record is written back
as that record, unchanged (:func:`write_records`).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile

import yaml

from equipose.platform.guard import FAILED
from equipose.platform.outputs import METRICS

from .errors import ReportError
from .formatting import shown_path

__all__ = ["write_records", "record_folders", "folder_names", "table_records_dir", "copies_own_record"]


def table_records_dir(out_dir: str, table: str) -> str:
    """``<out_dir>/records/<table>``."""
    return os.path.join(out_dir, "records", table)


def folder_names(out_dir: str, table: str) -> list[str]:
    """The names of the sweep folders under ``<out_dir>/records/<table>`` (none where it does not
    exist; a hidden folder, a publication in progress, is not one)."""
    root = table_records_dir(out_dir, table)
    if not os.path.isdir(root):
        return []
    return [n for n in os.listdir(root) if os.path.isdir(os.path.join(root, n)) and not n.startswith(".")]


def record_folders(out_dir: str, table: str) -> list[str]:
    """The sweep folders of a table's records, in the order they were published (each
    ``sweep.json``'s ``position``; by name where a folder has none), so that the rebuilt table
    lists its rows and commands as the published one."""
    root = table_records_dir(out_dir, table)
    folders = folder_names(out_dir, table)
    lost = sorted(n for n in folders if not os.path.isfile(os.path.join(root, n, "sweep.json")))
    if lost:  # its jobs would silently leave the table (its rows' seeds and means with them)
        raise ReportError(f"{', '.join(os.path.join(root, n) for n in lost)} has no sweep.json (the sweep command, "
                          f"folder and position its jobs were published with): restore it (git checkout -- {root}) or "
                          f"publish the table again from its runs.")
    return [os.path.join(root, n) for n in sorted(folders, key=lambda n: (_position(os.path.join(root, n)), n))]


def _sweep_field(folder: str, key: str):
    """``key`` of the folder's ``sweep.json`` (None where the file, or the key, is missing or unreadable)."""
    try:
        with open(os.path.join(folder, "sweep.json")) as f:
            return json.load(f).get(key)
    except (OSError, ValueError, AttributeError):
        return None


def _position(folder: str) -> float:
    """The ``position`` a records folder's ``sweep.json`` holds (infinity where it holds none)."""
    position = _sweep_field(folder, "position")
    return position if isinstance(position, int) and not isinstance(position, bool) else float("inf")


def _recorded_output_dir(text: str) -> str | None:
    """The ``output_dir`` a job's metrics.json / failed.json recorded (the folder as the job saw
    it: another checkout or a link can differ from the folder the report reads)."""
    try:
        value = json.loads(text).get("output_dir")
    except (ValueError, AttributeError):
        return None
    return value if isinstance(value, str) and value.startswith(os.sep) else None


def _recorded_root(recorded: str, job_dir: str) -> str | None:
    """The checkout a job ran from, as it saw it: its recorded folder less the trailing path
    components it shares with the folder the report reads (``/a/runs/train/multirun/s/1`` read
    as ``/b/runs/train/multirun/s/1`` ran from ``/a``). None when nothing is left or nothing is
    shared."""
    seen, here = recorded.rstrip(os.sep).split(os.sep), os.path.abspath(job_dir).rstrip(os.sep).split(os.sep)
    shared = 0
    while shared < min(len(seen), len(here)) - 1 and seen[-1 - shared] == here[-1 - shared]:
        shared += 1
    root = os.sep.join(seen[:len(seen) - shared])
    return root if shared and root and root != os.sep else None


def _scrub(text: str, job_dir: str, overrides=()) -> str:
    """``text`` with this machine's paths replaced: the folders a job's ``paths.*=`` overrides
    named (``<data_dir>``, ``<log_dir>``...), the job's folder (as read and as the job recorded
    it), the checkout it ran from (its relative paths resolved there, a checkpoint's for one:
    ``<root_dir>`` as the working directory), the working and home directories."""
    named = [(o.split("=", 1)[1], f"<{o.split('=', 1)[0].lstrip('+~').removeprefix('paths.')}>") for o in overrides
             if o.lstrip("+~").startswith("paths.") and "=" in o and o.split("=", 1)[1].startswith(os.sep)]
    recorded = _recorded_output_dir(text)
    root = _recorded_root(recorded, job_dir) if recorded else None
    pairs = [(os.path.abspath(job_dir), "<output_dir>"), *([(recorded, "<output_dir>")] if recorded else []), *named,
             *([(root, "<root_dir>")] if root else []), (os.getcwd(), "<root_dir>"), (os.path.expanduser("~"), "<home>")]
    for path, token in sorted(pairs, key=lambda p: -len(p[0])):  # the longest first: a folder inside another
        if path and path != os.sep:
            text = text.replace(json.dumps(path)[1:-1], token).replace(path, token)
    return text


def _ran_in(folder: str) -> str:
    """Where a sweep ran: a records folder (published again with new seeds) keeps the folder its
    ``sweep.json`` recorded, a run folder is shown as it is read."""
    recorded = _sweep_field(folder, "folder")
    return recorded if isinstance(recorded, str) and recorded else shown_path(folder)


def copies_own_record(job: dict, table: str) -> bool:
    """Whether ``job`` finished as a copy of one of ``table``'s own published records (its
    ``shared_record``, ``<table>/<sweep>/<job>``: :func:`equipose.platform.shared_runs.copy_finished_run`)."""
    origin = job.get("shared_record")
    return job["status"] == "done" and isinstance(origin, str) and origin.split("/")[0] == table


def _own_record(job: dict, root: str, table: str) -> str | None:
    """The folder of this table's record that ``job`` is a copy of (:func:`copies_own_record`),
    where it is still under ``root``."""
    if not copies_own_record(job, table):
        return None
    folder = os.path.normpath(os.path.join(os.path.dirname(root), job["shared_record"]))
    inside = not os.path.relpath(folder, root).startswith("..")
    return folder if inside and os.path.isfile(os.path.join(folder, METRICS)) else None


def write_records(jobs: list[dict], folders: list[str], commands: list[str], out_dir: str, table: str) -> str:
    """Replace ``<out_dir>/records/<table>`` with the records of ``jobs`` (module docstring);
    return its path. ``commands``: the sweep command of each folder. A job that is a copy of one
    of this table's own records (``shared_record``: a sweep re-run on a fresh clone with
    ``reuse_records=true``) is written as that record, unchanged, so that the table keeps its
    runs as its own (a copy of a copy would leave no original for the next clone to share)."""
    root = table_records_dir(out_dir, table)
    parent = os.path.dirname(root)
    try:
        os.makedirs(parent, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=f".{table}-", dir=parent)
    except OSError as e:
        raise ReportError(f"cannot write the records under {parent} ({e.strerror}): pass --out a folder you can write.") from None
    names = {}
    for position, (folder, command) in enumerate(zip(folders, commands)):
        name = os.path.basename(os.path.normpath(folder))
        while name in names.values():
            name += "+"
        names[os.path.normpath(folder)] = name
        os.makedirs(os.path.join(tmp, name))
        with open(os.path.join(tmp, name, "sweep.json"), "w") as f:
            json.dump({"command": command, "folder": _ran_in(folder), "position": position}, f, indent=1)
    for j in jobs:
        src = j["dir"]
        dst = os.path.join(tmp, names[os.path.normpath(os.path.dirname(src))], j["job"])
        own = _own_record(j, root, table)
        if own is not None:  # a copy of this table's own record (reuse_records=true): that record, as it was
            shutil.copytree(own, dst)
            continue
        os.makedirs(dst)
        fname = j.get("file") or (FAILED if j["status"] == "failed" else METRICS)
        with open(os.path.join(src, fname)) as f:
            text = f.read()
        with open(os.path.join(dst, fname), "w") as f:
            f.write(_scrub(text, src, j.get("overrides", ())))
        if isinstance(j.get("config"), dict):
            with open(os.path.join(dst, "config.yaml"), "w") as f:
                f.write(_scrub(yaml.safe_dump(j["config"], sort_keys=False, allow_unicode=True), src, j.get("overrides", ())))
        elif os.path.isfile(os.path.join(src, ".hydra", "config.yaml")):
            with open(os.path.join(src, ".hydra", "config.yaml")) as f:
                text = f.read()
            with open(os.path.join(dst, "config.yaml"), "w") as f:
                f.write(_scrub(text, src, j.get("overrides", ())))
        if j.get("start") is not None:
            with open(os.path.join(dst, "times.json"), "w") as f:
                json.dump({"start": j["start"], "end": j["end"]}, f)
    old = None
    if os.path.isdir(root):
        old = root + ".old"
        shutil.rmtree(old, ignore_errors=True)
        os.replace(root, old)
    os.replace(tmp, root)
    if old:
        shutil.rmtree(old, ignore_errors=True)
    return root
