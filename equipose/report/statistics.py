"""The statistics of a table's rows: a recorded metric as a number, mean and sample standard
deviation over seeds. (The verdicts' intervals are :mod:`equipose.report.verdicts`'.)"""

from __future__ import annotations

import math

__all__ = ["mean_std", "as_float"]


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
