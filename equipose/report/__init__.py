"""Reports of sweeps: the paper's tables, their verdicts and ``results/README.md``
(``python -m equipose.report --help``: :mod:`equipose.report.__main__`).

- :mod:`~equipose.report.load` — a sweep's jobs read (their records, status and times);
- :mod:`~equipose.report.rows` — the jobs grouped into :class:`~equipose.report.rows.Row` s by
  setting, and the μ ± σ row; :mod:`~equipose.report.statistics` — mean ± std over seeds;
- :mod:`~equipose.report.rendering` — rows as markdown and CSV (numbers:
  :mod:`~equipose.report.formatting`);
- :mod:`~equipose.report.paper_tables` — the paper's rows and each table's claims;
- :mod:`~equipose.report.claims` — the verdict rule; :mod:`~equipose.report.verdicts` — a
  published folder's claims decided;
- :mod:`~equipose.report.pooling` — what may be pooled into one table (one recipe, one data set);
- :mod:`~equipose.report.publish` / :mod:`~equipose.report.records` — a table written, with the
  jobs' records from which it is rebuilt on any machine;
- :mod:`~equipose.report.readme` — ``results/README.md`` from its template, every figure filled
  from a CSV; :mod:`~equipose.report.figures` — the figures.
"""

from .errors import ReportError
from .load import load_jobs
from .rendering import format_markdown
from .rows import Row, aggregate

__all__ = ["aggregate", "format_markdown", "load_jobs", "Row", "ReportError"]
