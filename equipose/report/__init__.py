"""Reports of sweeps: the paper's tables, their verdicts and ``results/README.md``
(``python -m equipose.report --help``: :mod:`equipose.report.__main__`).

- :mod:`~equipose.report.aggregate` — a sweep's jobs read and aggregated: mean ± std over seeds;
- :mod:`~equipose.report.paper_tables` — the paper's rows and each table's claims;
- :mod:`~equipose.report.claims` — the verdict rule; :mod:`~equipose.report.verdicts` — a
  published folder's claims decided;
- :mod:`~equipose.report.pooling` — what may be pooled into one table (one recipe, one data set);
- :mod:`~equipose.report.publish` / :mod:`~equipose.report.records` — a table written, with the
  jobs' records from which it is rebuilt on any machine;
- :mod:`~equipose.report.readme` — ``results/README.md`` from its template, every figure filled
  from a CSV; :mod:`~equipose.report.figures` — the figures.
"""

from .aggregate import aggregate, format_markdown, load_jobs
from .errors import ReportError

__all__ = ["aggregate", "format_markdown", "load_jobs", "ReportError"]
