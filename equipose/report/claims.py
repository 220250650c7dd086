"""A table's claims and the rule that turns its numbers into verdicts.

Each table of :data:`~equipose.report.paper_tables.PAPER_TABLES` declares its claims once, beside
its paper rows (``"claims": [...]``), with the constructors below:

- :func:`better` ``(a, b, metric)`` — row ``a`` is better than row ``b`` on ``metric``
  (lower is better for errors, ``*_deg``; higher for accuracies and log-likelihoods);
- :func:`level` ``(a, b, metric)`` — the two rows are level (an equality);
- :func:`best` / :func:`worst` ``(a, metric)`` — row ``a`` is the best (worst) of the table's
  rows, or of ``among``.

**The rule.** Each row of ours is its mean ± sample standard deviation over seeds (``n`` seeds).
The *gap* of an ordering is how much better ``a`` is than ``b`` (positive: the claim's
direction), in the metric's units. Its 95 % interval over seeds is Welch's: ``gap ± t · SE``
with ``SE² = s_a²/n_a + s_b²/n_b``, ``t`` the 97.5 % quantile of Student's t with the
Welch–Satterthwaite degrees of freedom. Welch rather than a bootstrap: a row has 2 to 5 seeds,
too few for a bootstrap over seeds to have more than a handful of distinct resamples, and the
seeds, not the test images, are what varies between re-runs (every seed is scored on the same
test set). The interval's *half-width* ``t · SE`` is the claim's yardstick:

- an ordering **holds** when the interval excludes zero in the claim's direction (gap >
  half-width), **does not hold** when it excludes zero the other way (−gap > half-width), and is
  **inconclusive** when it straddles zero;
- an equality is **inconclusive** when its interval holds zero (level within the interval is what
  the seeds allow, not a proof) and **does not hold** when it excludes zero — it never "holds";
- "best of" (or "worst of") holds when it holds as an ordering against every other row, does not
  hold when it does not hold against one of them, and is inconclusive otherwise; the gap and
  interval it reports are those of the row that comes closest to refuting it: the smallest
  gap − half-width, i.e. the lowest end of the pairwise intervals (a refuting row where there
  is one);
- a row with fewer than 2 seeds has no spread: the verdict is **insufficient** — unless the table
  declares a ``yardstick`` (the evaluation tables: one checkpoint read out several ways), a row
  ``(table, label)`` of the same regime whose spread over its seeds stands in for the spread of
  one reading: the one-seed row contributes ``s_y²`` (one draw, not a mean) to ``SE²`` and
  ``n_y − 1`` degrees of freedom;
- a row whose mean is not a number (a NaN median) makes the verdict **insufficient**, and so
  does a row that the table declares (a paper row, or a value its sweep file lists) but has not
  run yet — a table still landing; a row that nothing declares is an error naming it. The one
  exception: a "best of" that does not hold against a row with a spread does not hold, whatever
  the rows still insufficient would say (one refuting row settles it).

The paper's gap is the same difference on the paper's rows (``paper``: their labels; by default
the paper rows that match ours, :func:`~equipose.report.figures.matching_reference`) on
``paper_metric`` (by default ``metric`` over all classes: the paper has no "asymmetric" columns).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .errors import ReportError

__all__ = ["Claim", "Stat", "Outcome", "better", "level", "best", "worst", "evaluate", "lower_is_better",
           "welch_half_width", "VERDICTS", "CONFIDENCE"]

VERDICTS = ("holds", "does not hold", "inconclusive", "insufficient")
CONFIDENCE = 0.95  # of the intervals the verdicts are read from


def lower_is_better(metric: str) -> bool:
    """Errors (``*_deg``) are better low; accuracies and log-likelihoods high."""
    return metric.endswith("_deg")


@dataclass(frozen=True)
class Claim:
    """One claim of a table.

    Parameters
    ----------
    kind : {"order", "equal", "best", "worst"}
    metric : str
        metrics.json test key (``asymmetric/median_deg``, ``acc15``, ``loglik``...).
    rows : tuple of str
        Row labels of ours: ``(a, b)`` for an ordering or an equality (``a`` the better one);
        ``(a, *among)`` for best / worst (``among`` empty: every other row of the table).
    paper : tuple of str or None
        The paper's row labels, in the order of ``rows``; ``()``: the rows matching ours; ``None``:
        not a paper claim (a finding of this repository, or a figure without numbers).
    paper_metric : str, optional
        The paper's column (default: ``metric`` without ``asymmetric/``).
    note : str
        Why the paper's side is what it is, where it is not plain (e.g. "plot only").
    """

    kind: str
    metric: str
    rows: tuple
    paper: tuple | None = ()
    paper_metric: str | None = None
    note: str = ""

    def __post_init__(self):
        if self.kind not in ("order", "equal", "best", "worst"):
            raise ValueError(f"claim kind {self.kind!r}: choose order, equal, best or worst.")

    @property
    def lower(self) -> bool:
        return lower_is_better(self.metric)

    def name(self, header: str | None = None) -> str:
        """``ours < i2s, asymmetric median`` (``<`` where lower is better, ``>`` where higher),
        ``mse ≈ l1, Acc@15``, ``wigner best, asymmetric median``."""
        head = header or self.metric
        a = self.rows[0]
        if self.kind == "order":
            return f"{a} {'<' if self.lower else '>'} {self.rows[1]}, {head}"
        if self.kind == "equal":
            return f"{a} ≈ {self.rows[1]}, {head}"
        among = f" of {', '.join(self.rows[1:])}" if len(self.rows) > 1 else ""
        return f"{a} {self.kind}{among}, {head}"

    def others(self, labels) -> list[str]:
        """The rows ``rows[0]`` is compared with (best / worst: ``among``, else every other row)."""
        if self.kind in ("order", "equal"):
            return [self.rows[1]]
        return list(self.rows[1:]) or [lab for lab in labels if lab != self.rows[0]]


def better(a: str, b: str, metric: str, **kw) -> Claim:
    """Row ``a`` beats row ``b`` on ``metric``."""
    return Claim("order", metric, (a, b), **kw)


def level(a: str, b: str, metric: str, **kw) -> Claim:
    """Rows ``a`` and ``b`` are level on ``metric``."""
    return Claim("equal", metric, (a, b), **kw)


def best(a: str, metric: str, among: tuple = (), **kw) -> Claim:
    """Row ``a`` is the best of ``among`` (default: every other row)."""
    return Claim("best", metric, (a, *among), **kw)


def worst(a: str, metric: str, among: tuple = (), **kw) -> Claim:
    """Row ``a`` is the worst of ``among`` (default: every other row)."""
    return Claim("worst", metric, (a, *among), **kw)


@dataclass(frozen=True)
class Stat:
    """A row of ours: mean and sample standard deviation over ``n`` seeds."""

    mean: float
    std: float
    n: int


def welch_half_width(a: tuple, b: tuple, confidence: float = CONFIDENCE) -> float:
    """Half-width of the ``confidence`` interval of a difference of two means (Welch).

    Parameters
    ----------
    a, b : (variance of the value, degrees of freedom)
        A row of n seeds: ``(s² / n, n − 1)``; a one-seed reading with a yardstick's spread over
        ``n_y`` seeds: ``(s_y², n_y − 1)``.

    Returns
    -------
    float
        ``t_{(1+confidence)/2, ν} · √(v_a + v_b)`` with the Welch–Satterthwaite
        ``ν = (v_a + v_b)² / (v_a²/ν_a + v_b²/ν_b)``; 0 when both variances are 0.
    """
    from scipy.stats import t

    (va, da), (vb, db) = a, b
    total = va + vb
    if total <= 0:
        return 0.0
    dof = total**2 / sum(v * v / d for v, d in ((va, da), (vb, db)) if v > 0)
    return float(t.ppf(0.5 + confidence / 2, dof)) * math.sqrt(total)


@dataclass
class Outcome:
    """A claim's verdict: one of :data:`VERDICTS`, the gap (positive: the claim's direction; an
    equality: ``a − b``), the half-width of its 95 % interval (Welch, over seeds), the row it was
    decided against, and ``why`` (for "insufficient"). The interval is ``gap ± half_width``."""

    verdict: str
    gap: float = math.nan
    half_width: float = math.nan
    against: str | None = None
    why: str = ""
    pairs: dict = field(default_factory=dict)


def _signed_gap(claim: Claim, a: float, b: float) -> float:
    """How much better ``a`` is than ``b`` on the claim's metric (its direction positive)."""
    return b - a if claim.lower else a - b


def paper_gap(claim: Claim, values: dict) -> tuple[float, str | None]:
    """The same gap on the paper's values ``{label: value}`` of ``claim.paper`` (NaN when the
    claim is not a paper claim or a value is missing), and the row it is against."""
    if claim.paper is None or not claim.paper:
        return math.nan, None
    a, *others = [values.get(p, math.nan) for p in claim.paper]
    if claim.kind == "equal":
        return a - others[0], claim.paper[1]
    gaps = [(_signed_gap(claim, a, o) * (-1 if claim.kind == "worst" else 1), p) for o, p in zip(others, claim.paper[1:])]
    gaps = [g for g in gaps if not math.isnan(g[0])]
    return min(gaps) if gaps else (math.nan, None)


def evaluate(claim: Claim, stats: dict, yardstick: Stat | None = None, header: str | None = None) -> Outcome:
    """The verdict of ``claim`` over ``stats`` (``{label: Stat}`` of the metric) by the rule of
    the module docstring. ``yardstick``: the row (std over its ``n`` seeds) whose spread stands
    in for a row of one seed; ``header``: the metric's column header (for messages).

    Raises
    ------
    ReportError
        A row the claim names is not in ``stats``.
    """
    a = claim.rows[0]
    others = claim.others(stats)
    if not others:
        return Outcome("insufficient", why=f"no row besides {a}")
    for label in (a, *others):
        if label not in stats:
            raise ReportError(f"the claim '{claim.name(header)}' names the row '{label}', which is not a row of ours "
                              f"(rows: {', '.join(stats) or 'none'}): fix the claim's rows in equipose/report/paper_tables.py.")

    def spread(label):
        """(variance of the row's value, degrees of freedom), or None without a spread."""
        s = stats[label]
        if s.n >= 2:
            return s.std**2 / s.n, s.n - 1
        if yardstick is not None and yardstick.n >= 2 and not math.isnan(yardstick.std):
            return yardstick.std**2, yardstick.n - 1
        return None

    def lacking(label):
        """Why ``label`` cannot be compared yet, or None."""
        s = stats[label]
        if s.n == 0 and math.isnan(s.mean):
            return f"{label} not run yet"
        if math.isnan(s.mean):
            return f"{label} has no value"
        if spread(label) is None:
            return f"{label} has {s.n} seed" + ("s" if s.n != 1 else "")
        return None

    missing = {label: why for label in (a, *others) if (why := lacking(label))}
    if a in missing or (missing and claim.kind not in ("best", "worst")):
        return Outcome("insufficient", why=next(iter(missing.values())))
    others = [b for b in others if b not in missing]
    sa = stats[a]
    if claim.kind == "equal":
        b = others[0]
        gap, half = sa.mean - stats[b].mean, welch_half_width(spread(a), spread(b))
        return Outcome("inconclusive" if abs(gap) <= half else "does not hold", gap, half, b)
    sign = -1 if claim.kind == "worst" else 1
    pairs = {}
    for b in others:
        gap = sign * _signed_gap(claim, sa.mean, stats[b].mean)
        half = welch_half_width(spread(a), spread(b))
        pairs[b] = (gap, half, "holds" if gap > half else "does not hold" if -gap > half else "inconclusive")
    verdicts = {p[2] for p in pairs.values()}
    if missing and "does not hold" not in verdicts:  # a best of rows not all decided yet
        return Outcome("insufficient", why=", ".join(missing.values()), pairs=pairs)
    verdict = "does not hold" if "does not hold" in verdicts else "inconclusive" if "inconclusive" in verdicts else "holds"
    against = min(pairs, key=lambda b: pairs[b][0] - pairs[b][1])  # the lowest end of the pairwise intervals
    return Outcome(verdict, pairs[against][0], pairs[against][1], against, pairs=pairs)
