"""``python -m equipose.platform.refingerprint DATA FOLDER [FOLDER ...] [--dry-run]`` — bring the
records of runs on the data folder ``DATA`` to today's data fingerprint.

A record (``metrics.json``) carries the :func:`~equipose.platform.provenance.data_fingerprint`
of the data its run read, and the report refuses to pool two fingerprints into one table. When
the fingerprint's definition changed (a meshes render's ``render.json`` now counts without the
absolute ``folder`` it read the meshes from), the records written before it carry the former
hash of the same bytes, and a table of old and new runs of one data set was refused. This finds,
under each ``FOLDER`` (run folders, sweep folders, published ``records/``), every
``metrics.json`` whose ``data_fingerprint`` is :func:`~equipose.platform.provenance.former_data_fingerprint`
of ``DATA`` as it is on disk now — so its run read what ``DATA`` holds, by the former
definition — and rewrites it to today's, keeping the former value as ``data_fingerprint_former``.
Nothing else in a record changes (the line is rewritten in place, the file's layout and
modification time kept: a run's record's time is when it finished); a record of any other
fingerprint is left as it is. Prints one line per record changed.

Errors (one line naming the path, exit status 2): ``DATA`` is not a folder; ``DATA``'s two
definitions agree (no manifest with a location: nothing to bring over); a ``FOLDER`` does not
exist; a record that cannot be read as JSON.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import sys

from .outputs import METRICS, atomic_write_text
from .provenance import data_fingerprint, former_data_fingerprint

__all__ = ["refingerprint", "main"]


def refingerprint(data: str, folders: list[str], dry_run: bool = False) -> list[str]:
    """Rewrite the former data fingerprint of ``data`` to today's in every record under ``folders``.

    Parameters
    ----------
    data : str
        The data folder the runs read (a DataModule's ``root``), as it is on disk now.
    folders : list of str
        Folders searched recursively for ``metrics.json``.
    dry_run : bool
        Find the records, change nothing.

    Returns
    -------
    list of str
        The records changed (or, with ``dry_run``, that would be).

    Raises
    ------
    ValueError
        ``data`` is not a folder, its two fingerprints agree, a folder is missing, or a record is
        not JSON (the message names it).
    """
    if not os.path.isdir(data):
        raise ValueError(f"{data} is not a folder: give the data folder the runs read (e.g. data/real_meshes_64).")
    former, today = former_data_fingerprint(data), data_fingerprint(data)
    if former == today:
        raise ValueError(f"{data}: its fingerprint is {today} by both definitions (no render.json records where its "
                         f"meshes were read), so no record of it needs bringing over.")
    changed = []
    for folder in folders:
        if not os.path.isdir(folder):
            raise ValueError(f"{folder} is not a folder: give run, sweep or records folders.")
        for path in sorted(glob.glob(os.path.join(folder, "**", METRICS), recursive=True)):
            with open(path, encoding="utf-8") as f:
                text = f.read()
            try:
                record = json.loads(text)
            except ValueError as e:
                raise ValueError(f"{path} is not JSON ({e}): restore it before bringing the records over.") from None
            if not isinstance(record, dict) or record.get("data_fingerprint") != former:
                continue
            line = re.compile(r'^([ \t]*)"data_fingerprint": "' + re.escape(former) + r'"(,?)$', re.M)
            new, n = line.subn(lambda m: f'{m[1]}"data_fingerprint": "{today}",\n{m[1]}"data_fingerprint_former": "{former}"{m[2]}',
                               text)
            if n != 1 or json.loads(new) != {**record, "data_fingerprint": today, "data_fingerprint_former": former}:
                raise ValueError(f"{path}: its data_fingerprint is not on a line of its own; rewrite it by hand.")
            if not dry_run:
                stat = os.stat(path)
                atomic_write_text(path, new)
                # a run's finishing time is its record's modification time (equipose.platform.shared_runs)
                os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
            changed.append(path)
    return changed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.platform.refingerprint", description=__doc__.split("\n\n")[0])
    p.add_argument("data", help="the data folder the runs read, as it is now (e.g. data/real_meshes_64)")
    p.add_argument("folders", nargs="+", help="run, sweep or records folders, searched for metrics.json")
    p.add_argument("--dry-run", action="store_true", help="list the records that would change, change nothing")
    a = p.parse_args(argv)
    try:
        changed = refingerprint(a.data, a.folders, a.dry_run)
    except ValueError as e:
        print(f"[equipose] error: {e}", file=sys.stderr)
        return 2
    today = data_fingerprint(a.data)
    for path in changed:
        print(f"[equipose] {'would bring' if a.dry_run else 'brought'} {path} to data fingerprint {today}")
    print(f"[equipose] {len(changed)} record(s) of {a.data} {'to change' if a.dry_run else 'changed'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
