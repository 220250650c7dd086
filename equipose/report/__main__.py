"""``python -m equipose.report`` — aggregate sweeps into the paper's tables, publish them, and
write ``results/README.md``.

Publish a table from its sweep folder(s) (several are pooled: a sweep and the sweeps that added
seeds to some of its rows)::

    python -m equipose.report runs/train/multirun/<sweep> [<more>] --table methods --out results

writes ``results/methods.{md,csv,seeds.csv,png}`` and copies the jobs' records (metrics.json,
resolved config, run times) to ``results/records/methods/``. Rebuild a table — or, without
``--table``, every table that has records — from the records alone (another machine, no
``runs/``)::

    python -m equipose.report --from-records --table methods --out results

(also what a publish command does when none of its folders exists but the records do). Write
``results/README.md`` from ``results/README.template.md`` and the CSVs of ``results/`` (the tier)
and ``results/early/`` (the early-training regime), verdicts computed by the rule of
:mod:`equipose.report.claims`::

    python -m equipose.report --readme results

Without ``--out``: prints the table and writes ``report.md`` / ``report.csv`` into the first
folder. Bad input (a missing or empty folder, a truncated metrics.json, one (setting, seed) in
two folders, two recipes or data sets in one table, an unwritable output) is one line on stderr
and exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys

from .rendering import format_markdown, write_csv
from .errors import ReportError
from .paper_tables import PAPER_TABLES


def _tables_with_records(out: str) -> list[str]:
    from .records import record_folders

    return [t for t in PAPER_TABLES if record_folders(out, t)]


def _run(a, p) -> int:
    if a.readme:
        from .readme import write_readme

        print(f"[equipose] wrote {write_readme(a.readme)}")
        return 0
    from .publish import publish, publish_from_records, table_rows
    from .records import record_folders

    from_records = a.from_records
    if not from_records and a.out and a.table:
        if not a.folders:
            from_records = True
        elif not any(os.path.isdir(f) for f in a.folders) and record_folders(a.out, a.table):
            from_records = True
            print(f"[equipose] {', '.join(a.folders)}: not on this machine; rebuilding {a.table} from "
                  f"{os.path.join(a.out, 'records', a.table)}")
    if from_records:
        if not a.out:
            p.error("--from-records needs --out (the folder that holds records/)")
        tables = [a.table] if a.table else _tables_with_records(a.out)
        if not tables:
            raise ReportError(f"no records under {os.path.join(a.out, 'records')}: publish a table from its run folders first.")
        for table in tables:
            paths = publish_from_records(table, a.out, allow_mixed_data=a.allow_mixed_data)
            print(f"[equipose] rebuilt {', '.join(paths.values())}")
        return 0
    if not a.folders:
        p.error("give the multirun folder(s), or --from-records / --readme")
    if a.out:
        if not a.table:
            p.error("--out needs --table")
        paths = publish(a.folders, a.table, a.out, wandb=a.wandb, allow_mixed_data=a.allow_mixed_data, replace=a.replace)
        print(open(paths["md"]).read())
        print(f"[equipose] wrote {', '.join(paths.values())}")
        return 0
    _, rows = table_rows(a.folders, a.table, a.allow_mixed_data)
    text = format_markdown(rows, a.table)
    print(text)
    # --csv PATH: the CSV there and the markdown beside it (PATH with .md), nothing in the sweep folder
    csv_path = a.csv or os.path.join(a.folders[0], "report.csv")
    target = os.path.splitext(csv_path)[0] + ".md" if a.csv else os.path.join(a.folders[0], "report.md")
    stem = os.path.splitext(csv_path)[0]
    published = [p for p in (stem + ".seeds.csv", os.path.join(os.path.dirname(stem) or ".", "records", os.path.basename(stem)))
                 if os.path.exists(p)]
    if a.csv and published:  # a published table: its per-seed CSV, figure and records would no longer agree with it
        raise ReportError(f"--csv {a.csv} is a published table ({published[0]} is beside it); nothing was written. Publish it "
                          f"with --out {os.path.dirname(stem) or '.'} --table {os.path.basename(stem)} (--replace to replace its "
                          f"records), or pass --csv a path of its own.")
    try:
        with open(target, "w") as f:
            f.write(text + "\n")
        target = csv_path
        write_csv(rows, target, a.table)
    except OSError as e:
        raise ReportError(f"cannot write {target} ({e.strerror}): pass --out DIR (with --table) or --csv PATH somewhere writable.") from None
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.report", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folders", nargs="*", metavar="folder",
                   help="a multirun folder: runs/<task>/multirun/<experiment>-<sweep>; several are pooled")
    p.add_argument("--table", choices=sorted(PAPER_TABLES), help="lay out as this paper table, with its reference rows")
    p.add_argument("--csv", help="write the CSV here and the markdown beside it (PATH with .md); default: <folder>/report.csv "
                                 "and <folder>/report.md")
    p.add_argument("--replace", action="store_true",
                   help="with --out: replace the records of another sweep published under <out>/records/<table>/ "
                        "(refused without it)")
    p.add_argument("--out", help="publish <out>/<table>.md, .csv, .seeds.csv and .png and <out>/records/<table>/ (needs --table)")
    p.add_argument("--from-records", action="store_true",
                   help="rebuild the table (every table without --table) from <out>/records/ alone")
    p.add_argument("--allow-mixed-data", action="store_true",
                   help="pool jobs whose metrics.json data_fingerprint differ (refused otherwise)")
    p.add_argument("--readme", metavar="RESULTS", help="write RESULTS/README.md from RESULTS/README.template.md and the CSVs")
    p.add_argument("--wandb", action="store_true", help="with --out: log the table and figure to an offline wandb run")
    a = p.parse_args(argv)
    try:
        return _run(a, p)
    except ReportError as e:
        print(f"[equipose] error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
