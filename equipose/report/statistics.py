"""The statistics of a table's rows: mean and sample standard deviation over seeds, and the
``μ ± σ`` row of the per-seed and per-environment tables. (The verdicts' intervals are
:mod:`equipose.report.verdicts`'.)"""

from __future__ import annotations

import math

__all__ = ["mean_std", "as_float", "trial_summary"]


def as_float(value) -> float:
    """A recorded metric as a float, NaN where it is none (``None``, a string)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def mean_std(values) -> tuple[float, float]:
    """(mean, sample standard deviation) of ``values``; the deviation is 0 for one value and both
    are NaN for none."""
    if not values:
        return math.nan, math.nan
    m = sum(values) / len(values)
    s = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, s


def trial_summary(rows: list, summarised: bool) -> list:
    """A per-seed table's rows (the 5-trial table) or a per-environment one's, and after them one
    ``μ ± σ`` :class:`~equipose.report.rows.Row`: the mean and sample standard deviation over
    those rows' values of each metric, as the paper's μ and σ rows. ``summarised`` false (any
    other table) or fewer than two rows: the rows as they are."""
    from .rows import Row

    if not summarised or len(rows) < 2:
        return rows
    values = {k: [v for r in rows for v in r.values.get(k, [])] for k in {k for r in rows for k in r.values}}
    summary = Row(setting=("μ ± σ",), jobs=sum(r.jobs for r in rows), done=sum(r.done for r in rows),
                  failed=sum(r.failed for r in rows), running=0, seeds=sorted(s for r in rows for s in r.seeds),
                  values=values, stats={k: mean_std(v) for k, v in values.items()}, wall_s=sum(r.wall_s for r in rows))
    return [*rows, summary]
