"""``python -m equipose.report <multirun dir> [<more dirs>] [--table NAME] [--csv PATH] [--out DIR] [--wandb]``.

Several folders pool their jobs into one table (a sweep and the sweeps that added seeds to some
of its rows). Without ``--out``: prints the table and writes ``report.md`` / ``report.csv`` into
the first folder.
With ``--out DIR`` (and ``--table``): publishes ``DIR/<table>.md``, ``.csv`` and ``.png``
(:func:`equipose.report.publish.publish`), e.g. ``--out results``.
"""

from __future__ import annotations

import argparse
import os
import sys

from .aggregate import aggregate, format_markdown, load_folders, write_csv
from .paper_tables import PAPER_TABLES


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.report", description=__doc__)
    p.add_argument("folders", nargs="+", metavar="folder",
                   help="a multirun folder: runs/<task>/multirun/<experiment>-<sweep>; several are pooled")
    p.add_argument("--table", choices=sorted(PAPER_TABLES), help="lay out as this paper table, with its reference rows")
    p.add_argument("--csv", help="also write a CSV here (default: <folder>/report.csv)")
    p.add_argument("--out", help="publish <out>/<table>.md, .csv and .png (needs --table)")
    p.add_argument("--wandb", action="store_true", help="with --out: log the table and figure to an offline wandb run")
    a = p.parse_args(argv)
    if a.out:
        if not a.table:
            p.error("--out needs --table")
        from .publish import publish

        paths = publish(a.folders, a.table, a.out, wandb=a.wandb)
        print(open(paths["md"]).read())
        print(f"[equipose] wrote {', '.join(paths.values())}")
        return 0
    per_seed = bool(a.table and PAPER_TABLES[a.table].get("per_seed"))
    rows = aggregate(load_folders(a.folders, per_seed=per_seed), per_seed=per_seed)
    text = format_markdown(rows, a.table)
    print(text)
    with open(os.path.join(a.folders[0], "report.md"), "w") as f:
        f.write(text + "\n")
    write_csv(rows, a.csv or os.path.join(a.folders[0], "report.csv"), a.table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
