"""A table's claims and the rule that turns its numbers into verdicts.

Each table of :data:`~equipose.report.paper_tables.PAPER_TABLES` declares its claims once, beside
its paper rows (``"claims": [...]``), with the constructors below:

- :func:`better` ``(a, b, metric)`` — row ``a`` is better than row ``b`` on ``metric``
  (lower is better for errors, ``*_deg``; higher for accuracies and log-likelihoods);
- :func:`level` ``(a, b, metric)`` — the two rows are level (an equality);
- :func:`best` / :func:`worst` ``(a, metric)`` — row ``a`` is the best (worst) of the table's
  rows, or of ``among``.

**The rule** (``docs/results.md`` gives it with its reasons). Each row of ours is its seeds'
values. A claim is decided by a test of the two rows it compares (the *gap*: how much better
``a`` is than ``b``, positive in the claim's direction, in the metric's units), with its two-sided
95 % interval and p-value (:mod:`equipose.report.inference`):

- **paired** where the two rows are read from the same trained runs (an evaluation table: one
  checkpoint per seed read several ways): the paired t over the per-seed differences of the seeds
  both rows have; otherwise **Welch's** interval and test of two independent samples;
- an ordering's p is that of "gap = 0"; an equality ("≈") is **Schuirmann's two one-sided tests**
  against the claim's ``margin`` (:func:`level`): p of "|gap| < margin" where that is the smaller,
  else p of "|gap| > margin" (the rows differ by more than the margin);
- "best of" (or "worst of") is an intersection–union test: it holds when it holds against every
  other row (its p the largest of the pairwise p-values, shown with that pair); it does not hold
  when one row refutes it (the smallest p of the rows ahead of it, times the number of rows
  compared, shown with that row);
- **Holm's step-down** over the table's family — every claim of the table decided in that regime —
  at family-wise α; a claim **holds** (or **does not hold**) when its Holm-adjusted p is below α
  in the direction of its gap, and is **inconclusive** otherwise;
- **seeds added after looking**: a table whose rows were run at three seeds, read, and given more
  seeds where undecided was looked at twice; α is split over the looks (Bonferroni, 0.025 each),
  whatever row the extra seeds went to. A table at its declared three seeds is tested at 0.05;
- beside each test, where a row has at most 5 seeds, the **exact permutation test** of the same
  difference (every split of the pooled seeds, or every sign pattern of the paired differences);
  a decided verdict whose exact p is not below α (at 3 against 3 seeds it cannot be: its floor is
  0.1) **rests on normality alone** and says so;
- a row with fewer than 2 seeds has no spread: **insufficient** — unless the table declares a
  ``yardstick`` (an evaluation table of one checkpoint), a row ``(table, label)`` of the same
  regime whose spread over its seeds stands in for the spread of one reading (``s_y²`` in
  Welch's ``SE²``, ``n_y − 1`` degrees of freedom). A NaN mean, or a row the table declares (a
  paper row, a value of its sweep) but has not run yet, is **insufficient** too, and stays out of
  the family; a row nothing declares is an error naming it. One exception: a "best of" that one
  run row refutes is decided whatever the rows still to run would say.

The paper's gap is the same difference on the paper's rows (``paper``: their labels; by default
the paper rows that match ours, :func:`~equipose.report.figures.matching_reference`) on
``paper_metric`` (by default ``metric`` over all classes: the paper has no "asymmetric" columns).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .errors import ReportError

__all__ = ["Claim", "Stat", "Outcome", "better", "level", "best", "worst", "evaluate", "decide_family", "lower_is_better",
           "welch_half_width", "table_alpha", "VERDICTS", "CONFIDENCE", "ALPHA", "DECLARED_SEEDS", "DEFAULT_MARGINS"]

VERDICTS = ("holds", "does not hold", "inconclusive", "insufficient")
CONFIDENCE = 0.95  # of the intervals shown beside each claim
ALPHA = 0.05  # family-wise, within a table's claims in one regime (Holm)
DECLARED_SEEDS = 3  # the seeds a row of a CPU table is declared with; more: added after looking (a second look)
# the equivalence margin of an "≈" claim that states none, by the metric's kind: degrees for the
# errors, a fraction for the accuracies, nats for the log-likelihood
DEFAULT_MARGINS = {"deg": 2.0, "acc": 0.05, "loglik": 0.5}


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
    margin : float, optional
        An equality's equivalence margin in the metric's units (default
        :data:`DEFAULT_MARGINS` by the metric's kind).
    """

    kind: str
    metric: str
    rows: tuple
    paper: tuple | None = ()
    paper_metric: str | None = None
    note: str = ""
    margin: float | None = None

    @property
    def equivalence_margin(self) -> float:
        """The margin an equality is tested against (NaN for the other kinds)."""
        if self.kind != "equal":
            return math.nan
        if self.margin is not None:
            return float(self.margin)
        kind = "deg" if self.metric.endswith("_deg") else "loglik" if "loglik" in self.metric else "acc"
        return DEFAULT_MARGINS[kind]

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
    """Rows ``a`` and ``b`` are level on ``metric``: within ``margin`` of each other (keyword;
    default :data:`DEFAULT_MARGINS`)."""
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
    from .inference import welch_from_moments

    test = welch_from_moments(0.0, a, b, confidence)
    return (test.high - test.low) / 2



def table_alpha(seed_counts, declared: int = DECLARED_SEEDS, alpha: float = ALPHA) -> tuple[float, int]:
    """(α of each look, number of looks) of a table whose rows have ``seed_counts`` seeds: a row
    with more than ``declared`` seeds was given them after the table was read at ``declared``
    (a second look), and α is split over the two looks (Bonferroni)."""
    looks = 2 if any(n > declared for n in seed_counts) else 1
    return alpha / looks, looks


@dataclass
class Outcome:
    """A claim's verdict (one of :data:`VERDICTS`) and the test it rests on.

    Attributes
    ----------
    gap : float
        Positive: the claim's direction (an equality: ``a − b``); paired: the mean per-seed difference.
    half_width : float
        Of its 95 % interval, ``gap ± half_width`` (``low`` and ``high``).
    against : str or None
        The row that decides it (a "best of": the refuting row, or the weakest pair where it holds).
    p, p_adjusted : float
        The claim's two-sided p-value and its Holm-adjusted value within the table's family.
    test : str
        ``welch``, ``paired t``, ``welch (yardstick)``; an equality ``tost, <test>``.
    paired : bool
    exact_p : float
        The exact permutation p of the deciding pair (NaN where a row has more than 5 seeds, no
        per-seed values, or for an equality).
    margin : float
        An equality's margin (NaN otherwise).
    direction : str
        Where the p points: ``holds`` or ``does not hold`` (the verdict once it is below α).
    alpha : float
        The family-wise α it was decided at (0.05, or 0.025 a look where seeds were added).
    seeds : tuple of int
        The seeds of the deciding pair's rows.
    why : str
        For "insufficient".
    pairs : dict
        A "best of": ``{row: (gap, half_width, p)}`` of every pair.
    """

    verdict: str
    gap: float = math.nan
    half_width: float = math.nan
    against: str | None = None
    why: str = ""
    pairs: dict = field(default_factory=dict)
    p: float = math.nan
    p_adjusted: float = math.nan
    test: str = ""
    paired: bool = False
    exact_p: float = math.nan
    margin: float = math.nan
    direction: str = ""
    alpha: float = ALPHA
    seeds: tuple = ()
    pending: str = ""  # a "best of": rows still to run (insufficient unless a refutation is decided)

    @property
    def low(self) -> float:
        return self.gap - self.half_width

    @property
    def high(self) -> float:
        return self.gap + self.half_width

    @property
    def normality_only(self) -> bool:
        """A decided verdict that the exact permutation test does not back at α (or that has no
        exact test: an equality, a one-seed reading, more than 5 seeds a row)."""
        return self.verdict in ("holds", "does not hold") and not (self.exact_p < self.alpha)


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


EXACT_MAX_SEEDS = 5  # rows of at most this many seeds get the exact permutation test beside the t


def _compare(claim: Claim, a: str, b: str, stats: dict, samples: dict, paired: bool, spread) -> tuple:
    """(Test, exact p, seeds) of row ``a`` against ``b`` in the claim's direction (a "worst":
    ``a`` worse). Paired over the seeds both have where ``paired``; else Welch from the rows'
    moments (a one-seed row: the yardstick's spread)."""
    from .inference import exact_permutation_p, paired as paired_t, welch_from_moments

    sign = -1.0 if claim.kind == "worst" else 1.0
    # an equality's gap is a − b whichever way the metric is better
    lower = False if claim.kind == "equal" else claim.lower != (sign < 0)
    sa, sb = samples.get(a) or {}, samples.get(b) or {}
    common = sorted(set(sa) & set(sb))
    if paired and len(common) >= 2:
        x, y = [sa[k] for k in common], [sb[k] for k in common]
        test = paired_t(x, y, lower_is_better=lower)
        exact = exact_permutation_p(x, y, True) if len(common) <= EXACT_MAX_SEEDS else math.nan
        return test, exact, tuple(common)
    gap = (-1.0 if lower else 1.0) * (stats[a].mean - stats[b].mean)
    test = welch_from_moments(gap, spread(a), spread(b))
    one_seed = stats[a].n < 2 or stats[b].n < 2
    if one_seed:
        test = type(test)(*[getattr(test, f) for f in ("gap", "low", "high", "p", "dof", "se")], "welch (yardstick)")
    exact = math.nan
    if not one_seed and len(sa) >= 2 and len(sb) >= 2 and max(len(sa), len(sb)) <= EXACT_MAX_SEEDS:
        exact = exact_permutation_p(list(sa.values()), list(sb.values()), False)
    return test, exact, tuple(sorted(set(sa) | set(sb)))


def evaluate(claim: Claim, stats: dict, yardstick: Stat | None = None, header: str | None = None,
             samples: dict | None = None, paired: bool = False, alpha: float = ALPHA) -> Outcome:
    """The test of ``claim`` over ``stats`` (``{label: Stat}`` of the metric) by the rule of the
    module docstring, decided as a family of one at ``alpha`` (:func:`decide_family` decides a
    table's claims together).

    Parameters
    ----------
    yardstick : Stat, optional
        The row whose spread stands in for a row of one seed.
    header : str, optional
        The metric's column header (for messages).
    samples : dict, optional
        ``{label: {seed: value}}``, each row's per-seed values (for the paired and exact tests).
    paired : bool
        The rows are read from the same runs (one checkpoint per seed).

    Raises
    ------
    ReportError
        A row the claim names is not in ``stats``.
    """
    from .inference import tost

    samples = samples or {}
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
    if claim.kind in ("order", "equal"):
        b = others[0]
        test, exact, seeds = _compare(claim, a, b, stats, samples, paired, spread)
        half = (test.high - test.low) / 2
        common = dict(half_width=half, against=b, paired=test.name == "paired t", seeds=seeds)
        if claim.kind == "order":
            out = Outcome("", test.gap, p=test.p, test=test.name, exact_p=exact,
                          direction="holds" if test.gap > 0 else "does not hold", **common)
        else:
            margin = claim.equivalence_margin
            p_equivalent = tost(test, margin)
            p_apart = test.one_sided(margin, above=True) if test.gap >= 0 else test.one_sided(-margin, above=False)
            within = p_equivalent <= p_apart
            out = Outcome("", test.gap, p=p_equivalent if within else p_apart, test=f"tost, {test.name}", margin=margin,
                          direction="holds" if within else "does not hold", **common)
        return decide_family([out], alpha)[0]
    pairs, tests = {}, {}
    for b in others:
        test, exact, seeds = _compare(claim, a, b, stats, samples, paired, spread)
        tests[b] = (test, exact, seeds)
        pairs[b] = (test.gap, (test.high - test.low) / 2, test.p)
    if not pairs:
        return Outcome("insufficient", why=", ".join(missing.values()))
    ahead = [b for b in others if pairs[b][0] < 0]  # rows that beat a (a "worst": rows worse than a)
    k = len(pairs)
    if ahead:  # refuted by the strongest of them, Bonferroni over the k pairs
        against = min(ahead, key=lambda b: pairs[b][2])
        p, direction = min(1.0, k * pairs[against][2]), "does not hold"
        exact = tests[against][1] if math.isnan(tests[against][1]) else min(1.0, k * tests[against][1])
    else:  # intersection-union: holds only as strongly as its weakest pair
        against = max(pairs, key=lambda b: pairs[b][2])
        p, direction, exact = pairs[against][2], "holds", tests[against][1]
    test, _, seeds = tests[against]
    out = Outcome("", test.gap, (test.high - test.low) / 2, against, pairs=pairs, p=p, test=test.name, paired=test.name == "paired t",
                  exact_p=exact, direction=direction, seeds=seeds, pending=", ".join(missing.values()))
    return decide_family([out], alpha)[0]


def decide_family(outcomes: list, alpha: float = ALPHA) -> list:
    """The verdicts of one table's claims in one regime, Holm's step-down over those with a p
    (the insufficient ones stay out): each ``p_adjusted`` set and its verdict its ``direction``
    where that is below ``alpha``, else inconclusive (a "best of" with rows still to run:
    insufficient unless refuted). Returns the outcomes, changed in place."""
    from .inference import holm

    live = [o for o in outcomes if o.direction]
    for o, adjusted in zip(live, holm([o.p for o in live])):
        o.p_adjusted, o.alpha = adjusted, alpha
        decided = adjusted < alpha
        if o.pending and not (decided and o.direction == "does not hold"):
            o.verdict, o.why = "insufficient", o.pending
        else:
            o.verdict = o.direction if decided else "inconclusive"
    return outcomes
