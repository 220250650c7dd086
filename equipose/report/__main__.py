"""``python -m equipose.report <multirun dir> [--table NAME] [--csv PATH]``."""

from __future__ import annotations

import argparse
import os
import sys

from .aggregate import aggregate, format_markdown, load_jobs, write_csv
from .paper_tables import PAPER_TABLES


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.report", description=__doc__)
    p.add_argument("folder", help="a multirun folder: runs/<task>/multirun/<timestamp>")
    p.add_argument("--table", choices=sorted(PAPER_TABLES), help="lay out as this paper table, with its reference rows")
    p.add_argument("--csv", help="also write a CSV here (default: <folder>/report.csv)")
    a = p.parse_args(argv)
    rows = aggregate(load_jobs(a.folder))
    text = format_markdown(rows, a.table)
    print(text)
    with open(os.path.join(a.folder, "report.md"), "w") as f:
        f.write(text + "\n")
    write_csv(rows, a.csv or os.path.join(a.folder, "report.csv"), a.table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
